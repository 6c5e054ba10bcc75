"""Starting points for Newton: the spherical-sector approximation (paper Sec. 2.3).

For a given area stretch the deformed shape is taken as the spherical sector of the same
area on the rim, with the reference meridian mapped uniformly onto it (lambda_s = L / L0);
the tensions follow from the law at these stretches, so that the algebraic equations hold
exactly.  For Gibbs this is the exact solution up to discretisation error.
"""
from __future__ import annotations

import numpy as np

from .analytic import sector_radius
from .geometry import reference_length, reference_shape

__all__ = ["sector_guess", "sector_shape"]


def sector_shape(rho: float, area_stretch: float, length: float):
    """Radius, uniform stretch L/L0 and rim angle of the sector with area stretch lambda_A."""
    radius = float(sector_radius(rho, area_stretch))
    larger = area_stretch >= rho ** 2 / (1.0 + np.sqrt(1.0 - rho ** 2))
    half_angle = np.arcsin(min(1.0, rho / radius))
    psi_rim = np.pi - half_angle if larger else half_angle
    return radius, radius * psi_rim / length, psi_rim


def _pack(bvp, states: dict, end: dict, algebraic: dict, globals_: dict) -> np.ndarray:
    """The unknown vector from arrays by name (states (N, d + 1), algebraic (N, d))."""
    lay, m = bvp.layout, bvp.model
    z = np.stack([states[name] for name in m.states], axis=1)
    y = (np.stack([algebraic[name] for name in m.algebraic], axis=1) if m.algebraic
         else np.zeros((lay.intervals, 0, lay.degree)))
    return lay.pack(z, y, np.array([end[name] for name in m.states]), [globals_[name] for name in m.globals])


def sector_guess(bvp, law, rho: float, nodes: np.ndarray, area_stretch: float) -> np.ndarray:
    """Unknown vector of ``bvp`` for the spherical sector of area stretch ``area_stretch``."""
    sch = bvp.scheme
    length = float(reference_length(rho))
    radius, lambda_s, psi_rim = sector_shape(rho, area_stretch, length)
    h = np.diff(nodes)
    t_nodes = nodes[:-1, None] + h[:, None] * sch.nodes[None, :]  # (N, d + 1)
    s0 = length * t_nodes
    psi = lambda_s * s0 / radius
    r = radius * np.sin(psi)
    z = radius * (1.0 - np.cos(psi))
    end_psi = lambda_s * length / radius
    # the unknowns are deviations from the reference sector
    ref = reference_shape(s0)
    states = {"r": r - ref["r"][0], "z": z - ref["z"][0], "psi": psi - ref["psi"][0]}
    end = {"r": 0.0, "z": radius * (1.0 - np.cos(end_psi)) - (1.0 - np.cos(length)), "psi": end_psi - length}
    if not law.local:  # a uniform tension: the exact sector
        tension = float(law.tension(area_stretch))
        return _pack(bvp, states, end, {}, {"pressure": tension / radius, "tension": tension, "lambda_s": lambda_s})
    # local law: tensions from the law at the guessed stretches (lambda_phi -> lambda_s at the apex)
    with np.errstate(invalid="ignore", divide="ignore"):
        lambda_phi = np.where(s0 > 0, (states["r"] + ref["r"][0]) / np.sin(s0), lambda_s)
    ls = np.full_like(r, lambda_s)
    states["sigma_s"], _ = law.stresses(ls, lambda_phi)
    end["sigma_s"] = float(law.stresses(np.array(lambda_s), np.array(1.0))[0])
    stage_ls = ls[:, 1:]
    algebraic = {"lambda_s": stage_ls}
    if law.n_aux:
        from .model import aux_names

        algebraic.update(zip(aux_names(law), law.aux_values(stage_ls, lambda_phi[:, 1:])))
    pressure = float(law.sphere_tension(lambda_s) / radius)
    return _pack(bvp, states, end, algebraic, {"pressure": pressure})
