"""The critical state on a pinned capillary: the limit DeltaP -> 0+ of the deflation branch.

On a free sphere the pressure vanishes where the skin becomes stress-free, at the isotropic
stretch lambda_c with sigma(lambda_c, lambda_c) = 0 (paper Table 1).  On a capillary the rim
holds lambda_phi = 1, so the skin cannot be stress-free there and the paper's claim that the
critical shape is a stress-free spherical sector cannot hold.  The numerical branch (see
docs/critical-stretch.md) shows what happens instead as DeltaP -> 0+: the axial force balance
sigma_s sin(psi) = DeltaP r / 2 forces sigma_s -> 0 wherever sin(psi) != 0, so

* the bulk s0 in [0, s_j] becomes stress-free: lambda_s = lambda_phi = lambda_c, i.e. the
  reference sphere scaled by lambda_c (radius lambda_c);
* the rim region s0 in [s_j, L0] becomes a *flat* annular collar (sin psi = 0, psi = 0: it
  points radially outwards in the plane of the rim) that carries a finite meridional tension;
  it obeys the in-plane equilibrium d sigma_s/ds0 = lambda_s (sigma_phi - sigma_s)/r with
  dr/ds0 = lambda_s;
* the two meet at a corner (the limit of a boundary layer of vanishing width) where the
  traction is continuous: sigma_s(s_j) = 0 and r(s_j) = lambda_c sin(s_j).

The junction s_j is fixed by the rim condition r(L0) = rho (a one-parameter shooting problem
for a regular ODE), and the critical area stretch follows in closed form from the cap and the
annulus: lambda_A,c = [2 pi lambda_c^2 (1 - cos s_j) + pi (rho^2 - r_j^2)] / A0.

This gives lambda_A,c independently of the continuation of the singular branch; the two agree
to ~1e-12 (tests/test_critical.py).  Only local laws with a stress-free isotropic stretch
(lambda_c < 1) have such a state.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .algebraic import invert_meridional_stretch
from .geometry import ReferenceSector
from .laws import Law

__all__ = ["CriticalState", "critical_state", "stress_free_stretch"]


@dataclass(frozen=True)
class CriticalState:
    """The limit DeltaP -> 0+ of the deflation branch on a capillary.

    Attributes
    ----------
    area_stretch, volume_stretch : float
        lambda_A,c and V/V0 of the limit shape.
    stress_free_stretch : float
        lambda_c, the isotropic stretch of the stress-free bulk.
    junction : float
        s0 = s_j where the bulk sphere meets the flat collar.
    collar_inner_radius : float
        r_j = lambda_c sin(s_j), the radius of the corner.
    rim_lambda_s, rim_sigma_s : float
        Meridional stretch and tension of the collar at the rim.
    """

    area_stretch: float
    volume_stretch: float
    stress_free_stretch: float
    junction: float
    collar_inner_radius: float
    rim_lambda_s: float
    rim_sigma_s: float
    capillary_ratio: float

    @property
    def collar_length(self) -> float:
        """Undeformed length L0 - s_j of the collar."""
        return float(np.pi - np.arcsin(self.capillary_ratio) - self.junction)


def stress_free_stretch(law: Law) -> float:
    """Radial stretch lambda_c < 1 at which the isotropic tension vanishes."""
    from scipy.optimize import brentq

    if not law.local:
        raise TypeError("the Gibbs law has no local stress-free state: its sector stays spherical (exact formulas in shells.analytic)")
    f = lambda lam: float(law.sphere_tension(lam))
    lo = 1e-3
    if f(lo) >= 0 or f(1.0) <= 0:
        raise ValueError(f"the {law.name} law with alpha = {law.alpha:g} has no stress-free compressed state (no critical stretch)")
    return brentq(f, lo, 1.0, xtol=1e-15, rtol=1e-15)


def _collar_rhs(law: Law):
    def rhs(s0, y):
        r, sigma_s = y
        lambda_phi = r / np.sin(s0)
        lambda_s = float(invert_meridional_stretch(law, np.array([sigma_s]), np.array([lambda_phi]))[0])
        sigma_phi = float(law.stresses(np.array(lambda_s), np.array(lambda_phi))[1])
        return [lambda_s, lambda_s * (sigma_phi - sigma_s) / r]

    return rhs


def critical_state(law: Law, rho: float, *, rtol: float = 1e-12, scan: int = 80) -> CriticalState:
    """Solve the limit problem for lambda_A,c on a capillary of ratio rho (see the module docstring).

    Raises
    ------
    ValueError
        If the law has no stress-free state or no junction satisfies the rim condition.
    """
    from scipy.integrate import solve_ivp
    from scipy.optimize import brentq

    ref = ReferenceSector(rho)
    lam_c = stress_free_stretch(law)
    length = ref.length
    rhs = _collar_rhs(law)

    def integrate(junction):
        y0 = [lam_c * np.sin(junction), 0.0]
        return solve_ivp(rhs, (junction, length), y0, method="DOP853", rtol=rtol, atol=rtol * 1e-2)

    def mismatch(junction):
        sol = integrate(junction)
        return sol.y[0, -1] - rho if sol.success else np.nan

    # the collar is short: scan the junction from the rim inwards, geometrically in L0 - s_j
    gaps = np.geomspace(1e-6, length * (1 - 1e-6), scan)
    values = np.array([mismatch(length - g) for g in gaps])
    sign_change = np.nonzero(np.isfinite(values[:-1]) & np.isfinite(values[1:]) & (np.sign(values[:-1]) != np.sign(values[1:])))[0]
    if len(sign_change) == 0:
        raise ValueError(f"no critical collar found for {law.name} alpha = {law.alpha:g}, rho = {rho:g}")
    k = sign_change[0]
    junction = brentq(mismatch, length - gaps[k + 1], length - gaps[k], xtol=1e-15, rtol=1e-15)
    sol = integrate(junction)
    r_j = lam_c * np.sin(junction)
    cap_area = 2.0 * np.pi * lam_c ** 2 * (1.0 - np.cos(junction))
    area = cap_area + np.pi * (rho ** 2 - r_j ** 2)
    height = lam_c * (1.0 - np.cos(junction))  # cap of the sphere of radius lam_c, closed at its opening
    volume = np.pi * height ** 2 * (3.0 * lam_c - height) / 3.0
    rim_sigma = float(sol.y[1, -1])
    rim_ls = float(invert_meridional_stretch(law, np.array([rim_sigma]), np.array([1.0]))[0])
    return CriticalState(area / ref.area, volume / ref.volume, lam_c, junction, r_j, rim_ls, rim_sigma, rho)
