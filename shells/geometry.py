"""Reference geometry: the spherical sector of radius R0 = 1 cut by a capillary of radius rho.

The undeformed drop is a sphere of radius 1 from which a cap of base radius rho = Rn/R0 is
removed; the remaining sector is larger than a hemisphere.  It is parametrised by the
undeformed arclength s0 from the apex (opposite to the capillary) to the rim:
r0 = sin s0, z0 = 1 - cos s0, psi0 = s0, for 0 <= s0 <= L0 = pi - arcsin(rho).
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

__all__ = ["check_capillary_ratio", "ReferenceSector", "sector_area", "sector_volume",
           "reference_cos_rim", "reference_length", "reference_area", "reference_volume", "reference_shape"]


def _ops(x):
    """The math module for x: CasADi for symbols, NumPy for numbers."""
    return ca if isinstance(x, (ca.SX, ca.MX, ca.DM)) else np


# the reference sector, written once for numbers and CasADi symbols of rho
def reference_cos_rim(rho):
    """sqrt(1 - rho^2) = -cos(L0)."""
    return _ops(rho).sqrt(1.0 - rho ** 2)


def reference_length(rho):
    """Undeformed meridian length L0 = pi - arcsin(rho)."""
    ops = _ops(rho)
    return np.pi - (ops.asin(rho) if ops is ca else ops.arcsin(rho))


def reference_area(rho):
    """A0 = 2 pi (1 + sqrt(1 - rho^2))."""
    return 2.0 * np.pi * (1.0 + reference_cos_rim(rho))


def reference_volume(rho):
    """V0 = pi (2 + 3c - c^3) / 3 with c = sqrt(1 - rho^2)."""
    c = reference_cos_rim(rho)
    return np.pi * (2.0 + 3.0 * c - c ** 3) / 3.0


def reference_shape(s0):
    """(r0, z0, psi0) and their s0-derivatives on the reference sphere: (sin, 1 - cos, s0), (cos, sin, 1)."""
    ops = _ops(s0)
    one = ca.DM.ones(1, s0.shape[1]) if ops is ca else np.ones_like(s0)
    return {"r": (ops.sin(s0), ops.cos(s0)), "z": (1.0 - ops.cos(s0), ops.sin(s0)), "psi": (s0, one)}


def check_capillary_ratio(rho: float) -> float:
    """Validate rho = Rn/R0, which must lie in the open interval (0, 1)."""
    rho = float(rho)
    if not np.isfinite(rho) or not (0.0 < rho < 1.0):
        raise ValueError(f"capillary_ratio Rn/R0 must lie in (0, 1), got {rho!r}")
    return rho


def sector_area(radius, rho, larger_than_hemisphere=True):
    """Area of a spherical sector of given radius on a rim of radius rho (paper Eq. interfacialarea01).

    A = 2 pi R^2 (1 +- sqrt(1 - (rho/R)^2)), '+' for a sector larger than a hemisphere.
    """
    radius = np.asarray(radius, dtype=float)
    root = np.sqrt(1.0 - (rho / radius) ** 2)
    sign = 1.0 if larger_than_hemisphere else -1.0
    return 2.0 * np.pi * radius ** 2 * (1.0 + sign * root)


def sector_volume(radius, rho, larger_than_hemisphere=True):
    """Volume enclosed by a spherical sector and the plane of its rim: pi h^2 (3R - h) / 3."""
    radius = np.asarray(radius, dtype=float)
    sign = 1.0 if larger_than_hemisphere else -1.0
    height = radius * (1.0 + sign * np.sqrt(1.0 - (rho / radius) ** 2))
    return np.pi * height ** 2 * (3.0 * radius - height) / 3.0


@dataclass(frozen=True)
class ReferenceSector:
    """The undeformed spherical sector for capillary ratio ``rho`` (R0 = 1)."""

    rho: float

    def __post_init__(self):
        object.__setattr__(self, "rho", check_capillary_ratio(self.rho))

    @property
    def cos_rim(self) -> float:
        """sqrt(1 - rho^2) = -cos(L0)."""
        return float(reference_cos_rim(self.rho))

    @property
    def length(self) -> float:
        """Undeformed meridian length L0 = pi - arcsin(rho)."""
        return float(reference_length(self.rho))

    @property
    def area(self) -> float:
        """A0 = 2 pi (1 + sqrt(1 - rho^2))."""
        return float(reference_area(self.rho))

    @property
    def volume(self) -> float:
        """V0 = pi (2 + 3c - c^3) / 3 with c = sqrt(1 - rho^2)."""
        return float(reference_volume(self.rho))

    @property
    def hemisphere_area_stretch(self) -> float:
        """lambda_A at which a spherical sector on the rim is a hemisphere: rho^2 / (1 + c)."""
        return self.rho ** 2 / (1.0 + self.cos_rim)

    @property
    def flat_area_stretch(self) -> float:
        """lambda_A of the flat disc spanning the rim: rho^2 / (2 (1 + c))."""
        return self.rho ** 2 / (2.0 * (1.0 + self.cos_rim))

    def r0(self, s0):
        return np.sin(s0)

    def z0(self, s0):
        return 1.0 - np.cos(s0)
