"""Starting points for Newton: the spherical-sector approximation (paper Sec. 2.3).

For a given area stretch the deformed shape is taken as the spherical sector of the same
area on the rim, with the reference meridian mapped uniformly onto it (lambda_s = L / L0);
the tensions follow from the law at these stretches, so that the algebraic equations hold
exactly.  For Gibbs this is the exact solution up to discretisation error.
"""
from __future__ import annotations

import numpy as np

from .analytic import sector_radius
from .equations import GibbsShapeModel, reference_states_numpy

__all__ = ["sector_guess", "sector_shape"]


def sector_shape(rho: float, area_stretch: float, length: float):
    """Radius, uniform stretch L/L0 and rim angle of the sector with area stretch lambda_A."""
    radius = float(sector_radius(rho, area_stretch))
    larger = area_stretch >= rho ** 2 / (1.0 + np.sqrt(1.0 - rho ** 2))
    half_angle = np.arcsin(min(1.0, rho / radius))
    psi_rim = np.pi - half_angle if larger else half_angle
    return radius, radius * psi_rim / length, psi_rim


def sector_guess(bvp, law, rho: float, nodes: np.ndarray, area_stretch: float) -> np.ndarray:
    """Unknown vector of ``bvp`` for the spherical sector of area stretch ``area_stretch``."""
    lay, sch = bvp.layout, bvp.scheme
    length = np.pi - np.arcsin(rho)
    radius, lambda_s, psi_rim = sector_shape(rho, area_stretch, length)
    h = np.diff(nodes)
    t_nodes = nodes[:-1, None] + h[:, None] * sch.nodes[None, :]  # (N, d + 1)
    s0 = length * t_nodes
    psi = lambda_s * s0 / radius
    r = radius * np.sin(psi)
    z = radius * (1.0 - np.cos(psi))
    end_psi = lambda_s * length / radius
    # the unknowns are deviations from the reference sector
    ref = reference_states_numpy(s0, 3)
    r, z, psi = r - ref[0], z - ref[1], psi - ref[2]
    end = [0.0, radius * (1.0 - np.cos(end_psi)) - (1.0 - np.cos(length)), end_psi - length]
    if isinstance(bvp.model, GibbsShapeModel):
        tension = 1.0 + law.alpha * np.log(area_stretch)
        states = np.stack([r, z, psi], axis=1)
        g = [tension / radius, tension, lambda_s]
        return lay.pack(states, np.zeros((lay.intervals, 0, lay.degree)), end, g)
    # local law: tensions from the law at the guessed stretches (lambda_phi -> lambda_s at the apex)
    with np.errstate(invalid="ignore", divide="ignore"):
        lambda_phi = np.where(s0 > 0, (r + ref[0]) / np.sin(s0), lambda_s)
    ls = np.full_like(r, lambda_s)
    sigma_s, _ = law.stresses(ls, lambda_phi)
    states = np.stack([r, z, psi, sigma_s], axis=1)
    sigma_end = law.stresses(np.array(lambda_s), np.array(1.0))[0]
    end.append(float(sigma_end))
    stage_ls = ls[:, 1:]
    algebraic = [stage_ls]
    if law.n_aux:
        algebraic += list(law.aux_values(stage_ls, lambda_phi[:, 1:]))
    y = np.stack(algebraic, axis=1)
    sigma_apex = law.sphere_tension(lambda_s)
    pressure = float(sigma_apex / radius)
    return lay.pack(states, y, np.array(end), [pressure])
