"""The second method's own constitutive laws and reference geometry (nothing from ``shells``).

``tests/reference_shooting.py`` must not share the package's laws or geometry: a wrong
``stress_expr`` or a wrong reference sector would then pass both methods.  Here every local
law is written from its strain energy per reference area W(lambda_s, lambda_phi) (the same
definitions as ``tests/law_energies.py``), and the tensions are derived by hand from it;
``tests/test_reference_shooting.py`` checks them against numerical differentiation of the
energies.  A shells law instance is read for its ``name`` and parameter values only.
Units: gamma0 = 1, R0 = 1, alpha = K/gamma0.

Hyperelastic skins have the Cauchy tensions (force per deformed length)
sigma_s = 1 + (1/lambda_phi) dW/dlambda_s, sigma_phi = 1 + (1/lambda_s) dW/dlambda_phi:

* neo-Hooke, W = (alpha/6) (ls^2 + lp^2 + (ls lp)^-2 - 3) (G h0 = alpha/3):
  dW/dls = (alpha/3) (ls - ls^-3 lp^-2), so sigma_s = 1 + (alpha/3) (ls/lp - (ls lp)^-3);
* compressible neo-Hooke, W = G h0 [(ls^2 + lp^2 + c - 3)/2 - ln J + (ln J)^2/(2g)] with
  J = ls lp sqrt(c), g = G/Lambda, G h0 = alpha (1 + 2g)/(3 + 2g), at the plane-stress c = C33
  that makes W stationary: dW/dc = 0 <=> c - 1 + ln(J)/g = 0.  By stationarity dW/dls is the
  partial derivative at fixed c: G h0 (ls - 1/ls + ln(J)/(g ls)) = G h0 (ls^2 - c)/ls, so
  sigma_s = 1 + G h0 (ls^2 - c)/(ls lp).  With D = ls lp, c solves
  f(c, D) = c - 1 + (ln D + ln(c)/2)/g = 0 and dc/dD = -2c / (D (2 g c + 1)); g = 0 gives
  c = D^-2 (neo-Hooke);
* nonlinear Hooke, W = alpha/(1 + nu) (e_s^2 + 2 nu e_s e_phi + e_phi^2), e = lambda - 1:
  sigma_s = 1 + 2 alpha (e_s + nu e_phi) / ((1 + nu) lp);
* the paper's Hooke law is geometrically linear, sigma_s = 1 + dW/de_s of
  W = (alpha/2) (e_s + e_phi)^2 + (mu/2) (e_s - e_phi)^2, mu = shear_ratio alpha:
  sigma_s = 1 + alpha (e_s + e_phi) + mu (e_s - e_phi).

The expressions use only arithmetic (and a thickness stretch passed in for the compressible
law), so they accept Python floats, complex numbers (complex-step derivatives) and arrays.

Reference geometry: the unit sphere cut by the capillary of radius rho, the larger cap
(the apex opposite the capillary), r0 = sin s0, s0 in [0, L0], L0 = pi - arcsin(rho);
A0 = 2 pi h0 and V0 = pi h0^2 (3 - h0)/3 with the cap height h0 = 1 + sqrt(1 - rho^2).
"""
from __future__ import annotations

import math

import numpy as np

LOCAL_LAWS = ("neo-hooke", "compressible-neo-hooke", "nonlinear-hooke", "hooke")


def plane_stress_c33(g: float, det_f):
    """The thickness stretch c = C33 solving c - 1 + (ln D + ln(c)/2)/g = 0, D = ls lp (real, arrays).

    Newton in u = ln c: f(u) = e^u - 1 + (ln D + u/2)/g is convex and increasing, and
    f >= 0 at u0 = max(0, -2 ln D), so Newton from u0 decreases monotonically to the root.
    """
    det_f = np.asarray(det_f, dtype=float)
    log_d = np.log(det_f)
    if g == 0.0:
        return np.exp(-2.0 * log_d)
    u = np.maximum(0.0, -2.0 * log_d)
    for _ in range(100):
        f = np.exp(u) - 1.0 + (log_d + 0.5 * u) / g
        step = f / (np.exp(u) + 0.5 / g)
        u = u - step
        if np.all(np.abs(step) <= 1e-15 * np.maximum(1.0, np.abs(u))):
            break
    return np.exp(u)


class ReferenceLaw:
    """Tensions (sigma_s, sigma_phi) of a local law, from the module's hand derivations."""

    def __init__(self, law):
        self.name = law.name
        if self.name not in LOCAL_LAWS:
            raise TypeError(f"no reference tensions for the law {self.name!r} (local laws: {LOCAL_LAWS})")
        self.alpha = float(law.alpha)
        self.g = float(getattr(law, "shear_to_lame", 0.0))
        self.nu = float(getattr(law, "poisson", 0.0))
        self.shear_ratio = float(getattr(law, "shear_ratio", 0.0))

    @property
    def needs_thickness(self) -> bool:
        return self.name == "compressible-neo-hooke"

    def thickness(self, ls, lp):
        """C33 at real stretches (compressible neo-Hooke only)."""
        return plane_stress_c33(self.g, np.asarray(ls) * np.asarray(lp))

    def thickness_complex(self, ls: float, lp: float, ls_c, lp_c) -> complex:
        """C33 at complex stretches, exact to first order in the imaginary part (dc/dD)."""
        c = float(self.thickness(ls, lp))
        d = ls * lp
        dc_dd = -2.0 * c / (d * (2.0 * self.g * c + 1.0))
        return complex(c, dc_dd * (ls_c * lp_c).imag)

    def tensions(self, ls, lp, c33=None):
        """(sigma_s, sigma_phi); ``c33`` for the compressible law (computed when omitted, real only)."""
        a = self.alpha
        if self.name == "neo-hooke":
            inv3 = (ls * lp) ** -3
            return 1.0 + a / 3.0 * (ls / lp - inv3), 1.0 + a / 3.0 * (lp / ls - inv3)
        if self.name == "compressible-neo-hooke":
            c = self.thickness(ls, lp) if c33 is None else c33
            gh = a * (1.0 + 2.0 * self.g) / (3.0 + 2.0 * self.g)
            d = ls * lp
            return 1.0 + gh * (ls * ls - c) / d, 1.0 + gh * (lp * lp - c) / d
        es, ep = ls - 1.0, lp - 1.0
        if self.name == "nonlinear-hooke":
            k = 2.0 * a / (1.0 + self.nu)
            return 1.0 + k * (es + self.nu * ep) / lp, 1.0 + k * (ep + self.nu * es) / ls
        mu = self.shear_ratio * a  # hooke
        return 1.0 + a * (es + ep) + mu * (es - ep), 1.0 + a * (es + ep) + mu * (ep - es)

    def sphere_tension(self, area_stretch: float) -> float:
        """Isotropic tension of a sphere of area stretch lambda_A (ls = lp = sqrt(lambda_A))."""
        lam = math.sqrt(area_stretch)
        return float(self.tensions(lam, lam)[0])


class ReferenceCap:
    """The reference shape: the unit sphere's larger cap cut by the capillary of radius rho."""

    def __init__(self, rho: float):
        rho = float(rho)
        if not 0.0 < rho < 1.0:
            raise ValueError(f"rho must lie in (0, 1), got {rho!r}")
        self.rho = rho
        self.cos_rim = math.sqrt(1.0 - rho * rho)  # cos of the rim's angle from the south pole
        self.length = math.pi - math.asin(rho)
        height = 1.0 + self.cos_rim
        self.area = 2.0 * math.pi * height
        self.volume = math.pi * height ** 2 * (3.0 - height) / 3.0
        self.flat_area_stretch = rho * rho / (2.0 * height)  # a flat disc of radius rho over A0


def cap_volume(radius: float, rho: float, larger: bool) -> float:
    """Volume between a sphere of radius R through the rim circle of radius rho and the rim plane."""
    height = radius + math.copysign(math.sqrt(radius * radius - rho * rho), 1.0 if larger else -1.0)
    return math.pi * height ** 2 * (3.0 * radius - height) / 3.0
