"""Reference geometry: the spherical sector of radius R0 = 1 cut by a capillary of radius rho.

The undeformed drop is a sphere of radius 1 from which a cap of base radius rho = Rn/R0 is
removed; the remaining sector is larger than a hemisphere.  It is parametrised by the
undeformed arclength s0 from the apex (opposite to the capillary) to the rim:
r0 = sin s0, z0 = 1 - cos s0, psi0 = s0, for 0 <= s0 <= L0 = pi - arcsin(rho).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

__all__ = ["check_capillary_ratio", "ReferenceSector", "sector_area", "sector_volume"]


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
        return float(np.sqrt(1.0 - self.rho ** 2))

    @property
    def length(self) -> float:
        """Undeformed meridian length L0 = pi - arcsin(rho)."""
        return float(np.pi - np.arcsin(self.rho))

    @property
    def area(self) -> float:
        """A0 = 2 pi (1 + sqrt(1 - rho^2))."""
        return float(2.0 * np.pi * (1.0 + self.cos_rim))

    @property
    def volume(self) -> float:
        """V0 = pi (2 + 3c - c^3) / 3 with c = sqrt(1 - rho^2)."""
        c = self.cos_rim
        return float(np.pi * (2.0 + 3.0 * c - c ** 3) / 3.0)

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
