"""Analytical pressure-deformation relations of spheres and spherical sectors.

Everything is non-dimensional: R0 = 1, gamma0 = 1, ``alpha = K / gamma0``.  The normalised
pressure is ``DeltaP_hat = DeltaP R0 / (2 gamma0)``, i.e. ``sigma_hat / R`` for a spherical
interface of radius R carrying the isotropic tension sigma_hat.  ``rho = Rn/R0`` lies in
(0, 1) and ``c = sqrt(1 - rho^2)``.

Three groups of functions (paper Secs. 2.2-2.3 and the annex "annex:PressDefNeedle"; the
formulas were re-derived, see docs/errata.md where they differ from the paper):

* spheres (paper Table 1): pressure, critical stretch (zero pressure), stretch and value of
  the pressure maximum; the closed forms are methods of the laws (``Law.sphere_tension``,
  ``sphere_tension_derivative``, ``sphere_critical_area_stretch``,
  ``sphere_max_pressure_area_stretch``; Gibbs, NeoHooke, Hooke and NonlinearHooke have them,
  CompressibleNeoHooke only the derivative), and a generic numerical route (CasADi automatic
  differentiation of the law + ``brentq``) is used for a law without them and as an
  independent check of the closed forms;
* spherical sectors on a capillary (paper Sec. 2.3, Eqs. GeometricalCorrection and
  PressureDefNeedle): radius, geometric correction f, pressure, critical stretch, maximum,
  volume stretch, sphere-approximation error;
* the annex relations written with the radial stretch lambda = R/R0 (paper Table 2).

The spherical-sector relations are exact for the Gibbs law (isotropic uniform tension) and
an approximation for skins pinned at the rim (shear near the capillary is neglected).
"""
from __future__ import annotations

import math
from functools import lru_cache

import casadi as ca
import numpy as np

from .geometry import ReferenceSector, check_capillary_ratio, sector_volume
from .laws import Law

__all__ = [
    "sphere_pressure",
    "sphere_tension_derivative",
    "sphere_critical_area_stretch",
    "sphere_max_pressure_area_stretch",
    "sphere_max_pressure",
    "flat_disc_area_stretch",
    "sector_radius",
    "geometric_correction",
    "sector_pressure",
    "sector_critical_area_stretch",
    "sector_max_pressure_area_stretch",
    "sector_max_pressure",
    "sector_volume_stretch",
    "sphere_error_of_sector",
    "geometric_factor",
    "annex_tension",
    "annex_hooke_first_order_tension",
    "annex_critical_radial_stretch",
]

_METHODS = ("auto", "closed", "numeric")
def brentq(*args, **kwargs):
    """scipy.optimize.brentq, imported on first use (keeps ``import shells`` light)."""
    from scipy.optimize import brentq as _brentq

    return _brentq(*args, **kwargs)


_RTOL = 4.0 * np.finfo(float).eps  # the smallest rtol brentq accepts
_XTOL = 1e-300


# ============================================================================ helpers
def _check_method(method: str) -> str:
    if method not in _METHODS:
        raise ValueError(f"method must be one of {_METHODS}, got {method!r}")
    return method


def _check_law(law) -> Law:
    if not isinstance(law, Law):
        raise TypeError(f"law must be a shells.laws.Law instance, got {type(law).__name__}")
    return law


def _area_stretch(area_stretch) -> np.ndarray:
    x = np.asarray(area_stretch, dtype=float)
    if not np.all(np.isfinite(x)) or np.any(x <= 0.0):
        raise ValueError(f"area_stretch lambda_A = A/A0 must be finite and > 0, got {area_stretch!r}")
    return x


def _rho(rho) -> np.ndarray:
    """Validate the capillary ratio (scalar or array) with the message of check_capillary_ratio."""
    r = np.asarray(rho, dtype=float)
    if r.ndim == 0:
        return np.asarray(check_capillary_ratio(float(r)))
    if not np.all(np.isfinite(r)) or np.any(r <= 0.0) or np.any(r >= 1.0):
        raise ValueError(f"capillary_ratio Rn/R0 must lie in (0, 1), got {rho!r}")
    return r


def _has_closed_form(law: Law, quantity: str = "sphere_critical_area_stretch") -> bool:
    """Whether the law defines the closed form ``quantity`` (a method of the law, see shells.laws.CLOSED_FORMS)."""
    return law.has_closed_form(quantity)


def _no_closed_form(law: Law) -> ValueError:
    return ValueError(f"no closed form for the law {law.name!r}; use method='numeric'")


# ----------------------------------------------------------------- tension and derivative
def _tension_derivative_closed(law: Law, x: np.ndarray):
    """d sigma_hat / d lambda_A of a sphere, the law's hand-derived closed form (None if it has none)."""
    if not law.has_closed_form("sphere_tension_derivative"):
        return None
    return law.sphere_tension_derivative(x)


@lru_cache(maxsize=64)
def _generic_function(law: Law) -> ca.Function:
    """CasADi function (x, aux) -> (sigma, d sigma/d x) of a sphere, x = lambda_A.

    Built from the law's own expressions (``Gibbs.tension`` or ``stress_expr`` with
    lambda_s = lambda_phi = sqrt(x)); auxiliary unknowns (e.g. C33) are eliminated by implicit
    differentiation of ``aux_residual``.  Independent of the hand-derived closed forms.
    """
    x = ca.SX.sym("x")
    params = [float(p) for p in law.parameter_vector()]
    n_aux = max(law.n_aux, 1)
    aux = ca.SX.sym("aux", n_aux)
    if not law.local:
        sig = law.tension(x, params)
        dsig = ca.jacobian(sig, x)
    else:
        lam = ca.sqrt(x)
        if law.n_aux:
            sig = law.stress_expr(lam, lam, params, aux)[0]
            res = ca.vertcat(*law.aux_residual(lam, lam, params, aux))
            daux_dx = -ca.solve(ca.jacobian(res, aux), ca.jacobian(res, x))
            dsig = ca.jacobian(sig, x) + ca.jacobian(sig, aux) @ daux_dx
        else:
            sig = law.stress_expr(lam, lam, params)[0]
            dsig = ca.jacobian(sig, x)
    return ca.Function("sphere_tension", [x, aux], [sig, dsig])


def _tension_and_derivative_generic(law: Law, x: np.ndarray):
    x = np.asarray(x, dtype=float)
    flat = np.atleast_1d(x).ravel()
    if law.n_aux:
        lam = np.sqrt(flat)
        aux = np.asarray(law.aux_values(lam, lam), dtype=float).reshape(law.n_aux, -1)
    else:
        aux = np.zeros((1, flat.size))
    fun = _generic_function(law)
    if flat.size == 1:
        s, d = fun(flat[0], aux[:, 0])
    else:
        s, d = fun.map(flat.size)(flat[None, :], aux)
    s = np.asarray(s, dtype=float).reshape(x.shape)
    d = np.asarray(d, dtype=float).reshape(x.shape)
    return s, d


def _tension_and_derivative(law: Law, x, method: str = "auto"):
    """(sigma_hat, d sigma_hat / d lambda_A) of a sphere at area stretch x."""
    x = np.asarray(x, dtype=float)
    if method == "numeric":
        return _tension_and_derivative_generic(law, x)
    d = _tension_derivative_closed(law, x)
    if d is None:
        if method == "closed":
            raise _no_closed_form(law)
        return _tension_and_derivative_generic(law, x)
    return np.asarray(law.sphere_tension_from_area(x), dtype=float), d


# ============================================================================ spheres
def sphere_pressure(law: Law, area_stretch):
    """Normalised pressure of a sphere, DeltaP_hat = sigma_hat(lambda_A) / sqrt(lambda_A).

    Parameters
    ----------
    law : shells.laws.Law
        Constitutive law (alpha = K/gamma0).
    area_stretch : float or array_like
        Area stretch lambda_A = A/A0 = (R/R0)^2 (> 0), any shape.

    Returns
    -------
    ndarray
        DeltaP R0 / (2 gamma0), same shape as ``area_stretch``.
    """
    # paper Eqs. NormalisedPressure and radiusStretch: DeltaP_hat = sigma_hat / lambda, lambda = lambda_A^(1/2)
    x = _area_stretch(area_stretch)
    return np.asarray(_check_law(law).sphere_tension_from_area(x), dtype=float) / np.sqrt(x)


def sphere_tension_derivative(law: Law, area_stretch, method: str = "auto"):
    """Slope d sigma_hat / d lambda_A of the isotropic tension of a sphere.

    Parameters
    ----------
    law : shells.laws.Law
    area_stretch : float or array_like
        lambda_A (> 0), any shape.
    method : {'auto', 'closed', 'numeric'}
        'closed': the law's hand-derived ``law.sphere_tension_derivative`` (Gibbs alpha/x,
        NeoHooke alpha x^-4, Hooke alpha x^-1/2, NonlinearHooke alpha x^-3/2,
        CompressibleNeoHooke by implicit differentiation of C33);
        'numeric': CasADi automatic differentiation of the law's expressions;
        'auto': closed when available.

    Returns
    -------
    ndarray
        d sigma_hat / d lambda_A (units of gamma0), same shape as ``area_stretch``.
    """
    x = _area_stretch(area_stretch)
    return _tension_and_derivative(_check_law(law), x, _check_method(method))[1]


def _closed_sphere_critical(law: Law) -> float:
    if not law.has_closed_form("sphere_critical_area_stretch"):
        raise _no_closed_form(law)
    return float(law.sphere_critical_area_stretch())


def _closed_sphere_max(law: Law) -> float:
    if not law.has_closed_form("sphere_max_pressure_area_stretch"):
        raise _no_closed_form(law)
    return float(law.sphere_max_pressure_area_stretch())


def _numeric_critical(law: Law, method: str) -> float:
    """Largest lambda_A < 1 where sigma_hat changes sign (sigma(1) = 1 > 0; steps down by halves).

    An exactly vanishing tension is not taken as a root (Hooke with alpha = 1/2 has
    sigma = sqrt(lambda_A), which rounds to 0 for lambda_A < 1e-32).  nan if no sign change is
    found above 1e-300.
    """
    def sigma(x):
        return float(_tension_and_derivative(law, np.asarray(x), method)[0])

    hi = 1.0  # the last point with sigma > 0
    lo = 1.0
    for _ in range(1000):
        lo *= 0.5
        if lo < 1e-300:
            break
        s_lo = sigma(lo)
        if np.isnan(s_lo):
            break
        if s_lo < 0.0:  # an exact 0 is not a sign change (e.g. Hooke, alpha = 1/2, rounding)
            return float(brentq(sigma, lo, hi, xtol=_XTOL, rtol=_RTOL, maxiter=500))
        if s_lo > 0.0:
            hi = lo
    return math.nan


def _slope_numerator(law: Law, rho: float, x, method: str):
    """h(x), of the sign of d(DeltaP_hat)/d lambda_A for a sector (rho = 0: the sphere).

    DeltaP_hat = sigma(x)/R(x), R = a/sqrt(2a - rho^2), a = (1 + c) x, so
    dDeltaP/dx = (1 + c) h / (R^2 (2a - rho^2)^(3/2)) with
    h = sigma'(x) x (2a - rho^2) - sigma(x) (a - rho^2).
    For rho = 0, h = 2x (2x sigma' - sigma).
    """
    sig, dsig = _tension_and_derivative(law, x, method)
    c = math.sqrt(1.0 - rho * rho)
    a = (1.0 + c) * np.asarray(x, dtype=float)
    return dsig * x * (2.0 * a - rho * rho) - sig * (a - rho * rho)


def _pressure_any(law: Law, rho: float, x):
    if rho == 0.0:
        return sphere_pressure(law, x)
    return sector_pressure(law, rho, x)


def _numeric_max(law: Law, rho: float, lower: float, method: str) -> float:
    """lambda_A of the global interior maximum of DeltaP_hat on (lower, infinity).

    ``lower`` is the critical stretch (sigma = 0) or the flat disc (R infinite) where the
    pressure vanishes and increases; 0 (a sphere without critical stretch) gives nan.  Sign
    changes (+ to -) of the slope numerator h are bracketed on a logarithmic grid of
    lambda_A - lower up to 1e8 and refined by brentq; strict maxima only.
    Returns nan when no interior maximum exists or when the supremum is approached at the
    end of the grid (pressure still increasing).
    """
    if not lower > 0.0:
        # a sphere whose tension never vanishes: sigma(0+) >= 0, so DeltaP = sigma/sqrt(x) has
        # its supremum at lambda_A -> 0 (or is constant: Hooke, alpha = 1/2) -> no maximum
        return math.nan
    x_end = 1e8
    xs = lower + np.geomspace(lower * 1e-9, x_end, 1200)
    h = _slope_numerator(law, rho, xs, method)

    def hfun(x):
        return float(_slope_numerator(law, rho, np.asarray(x), method))

    best_x, best_p = math.nan, -math.inf
    idx = np.nonzero((h[:-1] > 0.0) & (h[1:] <= 0.0))[0]
    for i in idx:
        xm = xs[i + 1] if h[i + 1] == 0.0 else brentq(hfun, xs[i], xs[i + 1], xtol=_XTOL, rtol=_RTOL, maxiter=500)
        p = float(_pressure_any(law, rho, xm))
        # a strict maximum: above the neighbouring grid points by more than rounding (this
        # rejects sign changes of h that are rounding noise of a constant pressure, e.g.
        # Hooke with alpha = 1/2, where DeltaP = 1 identically)
        neighbours = _pressure_any(law, rho, xs[np.array([max(int(i) - 1, 0), min(int(i) + 2, xs.size - 1)])])
        if p - float(np.max(neighbours)) <= 64.0 * np.finfo(float).eps * abs(p):
            continue
        if p > best_p:
            best_x, best_p = float(xm), p
    if h[-1] > 0.0 and float(_pressure_any(law, rho, xs[-1])) >= best_p:
        return math.nan  # the pressure keeps increasing: supremum at infinity, no maximum
    return best_x


def sphere_critical_area_stretch(law: Law, method: str = "auto") -> float:
    """Critical area stretch lambda_A,c of a sphere, where the pressure (and the tension) vanish.

    Parameters
    ----------
    law : shells.laws.Law
    method : {'auto', 'closed', 'numeric'}
        'closed' (``law.sphere_critical_area_stretch()``: Gibbs exp(-1/alpha); NeoHooke
        (alpha/(alpha+3))^(1/3); Hooke (1 - 1/(2 alpha))^2 for alpha > 1/2; NonlinearHooke
        (2 alpha/(1 + 2 alpha))^2),
        'numeric' (brentq on sigma_hat(lambda_A), the largest root below 1), or 'auto'.

    Returns
    -------
    float
        lambda_A,c (dimensionless) in (0, 1), or math.nan when the tension never vanishes
        (Hooke with alpha <= 1/2).
    """
    # paper Table 1, column "Critical stretch" (Hooke row re-derived from Eq. HookeTension)
    law, method = _check_law(law), _check_method(method)
    if method == "numeric" or (method == "auto" and not _has_closed_form(law, "sphere_critical_area_stretch")):
        return _numeric_critical(law, "numeric" if method == "numeric" else "auto")
    return _closed_sphere_critical(law)


def sphere_max_pressure_area_stretch(law: Law, method: str = "auto") -> float:
    """Area stretch lambda_A,m of the pressure maximum of a sphere.

    Parameters
    ----------
    law : shells.laws.Law
    method : {'auto', 'closed', 'numeric'}
        'closed' (``law.sphere_max_pressure_area_stretch()``: Gibbs exp(2 - 1/alpha); NeoHooke
        (7 alpha/(alpha+3))^(1/3); Hooke: none; NonlinearHooke (4 alpha/(1 + 2 alpha))^2), 'numeric' (brentq on the root of
        d(DeltaP_hat)/d lambda_A, i.e. of 2 lambda_A sigma' - sigma, with the derivative by
        automatic differentiation), or 'auto'.

    Returns
    -------
    float
        lambda_A,m (dimensionless), or math.nan when the pressure has no maximum (Hooke: the
        pressure is monotonic, tending to 2 alpha).
    """
    # paper Table 1, column "Stretch at maximum pressure"
    law, method = _check_law(law), _check_method(method)
    if method == "numeric" or (method == "auto" and not _has_closed_form(law, "sphere_max_pressure_area_stretch")):
        m = "numeric" if method == "numeric" else "auto"
        crit = _numeric_critical(law, m)
        return _numeric_max(law, 0.0, 0.0 if math.isnan(crit) else crit, m)
    return _closed_sphere_max(law)


def sphere_max_pressure(law: Law, method: str = "auto") -> float:
    """Maximum normalised pressure DeltaP_hat of a sphere (math.nan when there is none).

    Parameters
    ----------
    law : shells.laws.Law
    method : {'auto', 'closed', 'numeric'}
        How lambda_A,m is found (see :func:`sphere_max_pressure_area_stretch`).

    Returns
    -------
    float
        max DeltaP R0/(2 gamma0); e.g. Gibbs 2 alpha exp(1/(2 alpha) - 1).
    """
    xm = sphere_max_pressure_area_stretch(law, method)
    return math.nan if math.isnan(xm) else float(sphere_pressure(law, xm))


# ============================================================================ sectors
def flat_disc_area_stretch(rho):
    """Area stretch of the flat disc spanning the rim, rho^2 / (2 (1 + c)) (R -> infinity).

    Parameters
    ----------
    rho : float or array_like
        Capillary ratio Rn/R0 in (0, 1).

    Returns
    -------
    ndarray
        pi rho^2 / A0, same shape as ``rho``.
    """
    r = _rho(rho)
    return r ** 2 / (2.0 * (1.0 + np.sqrt(1.0 - r ** 2)))


def sector_radius(rho, area_stretch):
    """Radius R/R0 of the spherical sector on the rim rho with area lambda_A A0.

    Solving A = 2 pi R^2 (1 +- sqrt(1 - rho^2/R^2)) = lambda_A 2 pi (1 + c) for R gives, for
    both signs, R = a / sqrt(2a - rho^2) with a = lambda_A (1 + c): the '+' branch (larger than
    a hemisphere) is a >= rho^2, the '-' branch rho^2/2 < a < rho^2; R is minimal (= rho) at
    the hemisphere a = rho^2 and diverges at the flat disc a = rho^2/2.

    Parameters
    ----------
    rho : float or array_like
        Capillary ratio Rn/R0 in (0, 1).
    area_stretch : float or array_like
        lambda_A = A/A0, broadcast with ``rho``; must exceed the flat-disc stretch
        rho^2 / (2 (1 + c)).

    Returns
    -------
    ndarray
        R/R0 (dimensionless), the broadcast shape.

    Raises
    ------
    ValueError
        If lambda_A is at or below the flat-disc stretch (no spherical sector has that area).
    """
    # paper Eq. GeometricalCorrection: lambda = R/R0 = lambda_A (1 + c) / sqrt(2 lambda_A (1 + c) - rho^2)
    r = _rho(rho)
    x = _area_stretch(area_stretch)
    c = np.sqrt(1.0 - r ** 2)
    a = x * (1.0 + c)
    disc = 2.0 * a - r ** 2
    if np.any(disc <= 8.0 * np.finfo(float).eps * r ** 2):  # at the flat disc up to rounding
        raise ValueError(
            "area_stretch must exceed the flat-disc stretch rho^2/(2(1+sqrt(1-rho^2))) "
            f"(a spherical sector on the rim cannot have a smaller area), got {area_stretch!r} "
            f"for rho={rho!r}"
        )
    return a / np.sqrt(disc)


def geometric_correction(rho, area_stretch):
    """Geometric correction f with R/R0 = lambda = sqrt(lambda_A) f (paper Eq. GeometricalCorrection).

    f = (1 + c) / sqrt(2 (1 + c) - rho^2 / lambda_A); f(lambda_A = 1) = 1, f -> 1 as rho -> 0.

    Parameters
    ----------
    rho : float or array_like
        Capillary ratio Rn/R0 in (0, 1).
    area_stretch : float or array_like
        lambda_A above the flat-disc stretch, broadcast with ``rho``.

    Returns
    -------
    ndarray
        f (dimensionless), the broadcast shape.
    """
    x = _area_stretch(area_stretch)
    return sector_radius(rho, x) / np.sqrt(x)


def sector_pressure(law: Law, rho, area_stretch):
    """Normalised pressure of a spherical sector on a capillary, sigma_hat(lambda_A) / R.

    Exact for the Gibbs law (isotropic uniform tension); for pinned skins it neglects the
    shear near the rim (an approximation, paper Sec. 2.3).

    Parameters
    ----------
    law : shells.laws.Law
    rho : float or array_like
        Capillary ratio Rn/R0 in (0, 1).
    area_stretch : float or array_like
        lambda_A above the flat-disc stretch, broadcast with ``rho``.

    Returns
    -------
    ndarray
        DeltaP R0/(2 gamma0) = DeltaP_S / f, the broadcast shape.
    """
    # paper Eq. PressureDefNeedle: DeltaP_hat = sigma_hat(lambda_A)/lambda = DeltaP_S f^-1
    x = _area_stretch(area_stretch)
    return np.asarray(_check_law(law).sphere_tension_from_area(x), dtype=float) / sector_radius(rho, x)


def sector_critical_area_stretch(law: Law, rho: float, method: str = "auto") -> float:
    """Area stretch at which the sector pressure vanishes on deflation.

    DeltaP_hat = sigma_hat(lambda_A)/R vanishes where sigma_hat does (the sphere critical
    stretch lambda_A,c, independent of rho), provided that stretch is a spherical sector, i.e.
    lies above the flat-disc stretch lambda_flat = rho^2/(2(1 + c)).  Otherwise the tension is
    still positive when the sector flattens and the pressure vanishes through the curvature
    (R -> infinity) at lambda_flat.  Hence max(lambda_A,c, lambda_flat), with lambda_flat when
    the tension never vanishes (Hooke, alpha <= 1/2).  Note that lambda_flat is a limit (the
    sector functions reject it) and that below the hemisphere stretch rho^2/(1 + c) the sector
    is smaller than a hemisphere.

    Parameters
    ----------
    law : shells.laws.Law
    rho : float
        Capillary ratio Rn/R0 in (0, 1).
    method : {'auto', 'closed', 'numeric'}
        Passed to :func:`sphere_critical_area_stretch`.

    Returns
    -------
    float
        lambda_A (dimensionless).
    """
    rho = check_capillary_ratio(rho)
    crit = sphere_critical_area_stretch(law, method)
    flat = float(flat_disc_area_stretch(rho))
    return flat if (math.isnan(crit) or crit <= flat) else crit


def sector_max_pressure_area_stretch(law: Law, rho: float, method: str = "auto") -> float:
    """Area stretch of the (global) pressure maximum of a spherical sector on a capillary.

    Root of d(sigma/R)/d lambda_A, i.e. of h = sigma' x (2a - rho^2) - sigma (a - rho^2) with
    a = (1 + c) x, bracketed on a grid above the sector critical stretch and refined by brentq
    (relative accuracy ~1e-15).  When h has several + to - sign changes (e.g. a local maximum
    near the hemisphere for large rho) the one with the largest pressure is returned.

    Parameters
    ----------
    law : shells.laws.Law
    rho : float
        Capillary ratio Rn/R0 in (0, 1).
    method : {'auto', 'closed', 'numeric'}
        How d sigma/d lambda_A is computed (see :func:`sphere_tension_derivative`).

    Returns
    -------
    float
        lambda_A of the maximum, or math.nan when the pressure has no interior maximum (it
        increases towards its supremum at lambda_A -> infinity).
    """
    law, method = _check_law(law), _check_method(method)
    rho = check_capillary_ratio(rho)
    lower = sector_critical_area_stretch(law, rho, "numeric" if method == "numeric" else "auto")
    return _numeric_max(law, rho, lower, method)


def sector_max_pressure(law: Law, rho: float, method: str = "auto") -> float:
    """Maximum normalised pressure of a spherical sector on a capillary (nan if none).

    Parameters
    ----------
    law : shells.laws.Law
    rho : float
        Capillary ratio Rn/R0 in (0, 1).
    method : {'auto', 'closed', 'numeric'}
        See :func:`sector_max_pressure_area_stretch`.

    Returns
    -------
    float
        max DeltaP R0/(2 gamma0).
    """
    xm = sector_max_pressure_area_stretch(law, rho, method)
    return math.nan if math.isnan(xm) else float(sector_pressure(law, rho, xm))


def sector_volume_stretch(rho, area_stretch):
    """Volume stretch V/V0 of the spherical sector of area lambda_A A0 on the rim rho.

    Uses the sector radius (either side of the hemisphere) and
    :func:`shells.geometry.sector_volume` (volume between the cap and the rim plane).

    Parameters
    ----------
    rho : float
        Capillary ratio Rn/R0 in (0, 1).
    area_stretch : float or array_like
        lambda_A above the flat-disc stretch, any shape.

    Returns
    -------
    ndarray
        V/V0 (dimensionless), same shape as ``area_stretch``; tends to 0 at the flat disc.
    """
    ref = ReferenceSector(check_capillary_ratio(rho))
    x = _area_stretch(area_stretch)
    radius = sector_radius(ref.rho, x)
    larger = x >= ref.hemisphere_area_stretch
    big = sector_volume(radius, ref.rho, larger_than_hemisphere=True)
    small = sector_volume(radius, ref.rho, larger_than_hemisphere=False)
    return np.where(larger, big, small) / ref.volume


def sphere_error_of_sector(rho, area_stretch):
    """Relative error |1 - DeltaP_S/DeltaP| = |1 - f| of the sphere formula for a sector.

    Parameters
    ----------
    rho : float or array_like
        Capillary ratio Rn/R0 in (0, 1).
    area_stretch : float or array_like
        lambda_A above the flat-disc stretch, broadcast with ``rho``.

    Returns
    -------
    ndarray
        Dimensionless, independent of the law and of alpha; ~ rho^2 |1/lambda_A - 1| / 8 for
        small rho.
    """
    # paper Eq. ErrorHeatMapSpherical
    return np.abs(1.0 - geometric_correction(rho, area_stretch))


# ============================================================================ annex
def _F(x, larger_than_hemisphere=True):
    sign = 1.0 if larger_than_hemisphere else -1.0
    return 1.0 + sign * np.sqrt(1.0 - x ** 2)


def geometric_factor(rho, radius, larger_than_hemisphere: bool = True):
    """Geometric factor xi = F(rho/R) / F(rho/R0), so that lambda_A = lambda^2 xi.

    A = 2 pi R^2 F(rho/R) with F(x) = 1 + sqrt(1 - x^2) for a sector larger than a
    hemisphere (1 - sqrt for a smaller one; the paper's annex Eq. interfacialarea prints the
    '-' sign for the larger sector, see docs/errata.md).  The reference sector is larger than
    a hemisphere, hence always F(rho) = 1 + c in the denominator.

    Parameters
    ----------
    rho : float or array_like
        Capillary ratio Rn/R0 in (0, 1).
    radius : float or array_like
        Sector radius R/R0 = radial stretch lambda (>= rho), broadcast with ``rho``.
    larger_than_hemisphere : bool
        Branch of the deformed sector.

    Returns
    -------
    ndarray
        xi (dimensionless), the broadcast shape.
    """
    # paper annex Eqs. interfacialarea (with the sign corrected) and GeomFactor
    r = _rho(rho)
    radius = np.asarray(radius, dtype=float)
    if not np.all(np.isfinite(radius)) or np.any(radius < r):
        raise ValueError(f"radius R/R0 must be finite and >= rho (the rim radius), got {radius!r}")
    return _F(r / radius, larger_than_hemisphere) / _F(r, True)


def annex_tension(law: Law, rho, radial_stretch, hooke_first_order: bool = False):
    """Tension sigma_hat of a sector larger than a hemisphere, as a function of lambda = R/R0.

    ``law.annex_tension(lambda, xi)``, the law's closed form where it has one:

    Gibbs:     1 + 2 alpha ln lambda + alpha ln xi              (annex Eq. GibbsNeedle)
    NeoHooke:  1 + alpha/3 (1 - lambda^-6 xi^-3)                 (annex Eq. NeoHookeNeedleAnnexe1)
    Hooke:     1 + 2 alpha (lambda sqrt(xi) - 1)                 (exact sector form), or with
               ``hooke_first_order`` the paper's sigma_sphere(lambda) + alpha (xi - 1) lambda
               (annex Eq. HookeNeedleAnnexe3, Table 2), see :func:`annex_hooke_first_order_tension`
    otherwise: law.sphere_tension_from_area(lambda^2 xi).

    Parameters
    ----------
    law : shells.laws.Law
    rho : float or array_like
        Capillary ratio Rn/R0 in (0, 1).
    radial_stretch : float or array_like
        lambda = R/R0 >= rho, broadcast with ``rho``.
    hooke_first_order : bool
        Only for Hooke: use the paper's first-order form.

    Returns
    -------
    ndarray
        sigma_hat (units of gamma0); the pressure is sigma_hat / lambda.
    """
    law = _check_law(law)
    lam = np.asarray(radial_stretch, dtype=float)
    xi = geometric_factor(rho, lam)
    if hooke_first_order:
        return annex_hooke_first_order_tension(law, rho, lam)
    return law.annex_tension(lam, xi)


def annex_hooke_first_order_tension(law: Law, rho, radial_stretch):
    """The paper's first-order Hooke sector tension sigma_sphere(lambda) + alpha (xi - 1) lambda.

    Differs from the exact 1 + 2 alpha (lambda sqrt(xi) - 1) by -alpha lambda (xi - 1)^2 / 4
    + O((xi - 1)^3) (annex Eq. HookeNeedleAnnexe3, Table 2 row "Hooke").

    Parameters
    ----------
    law : shells.laws.Law
        A law with the closed form ``annex_first_order_tension`` (the Hooke law).
    rho : float or array_like
        Capillary ratio Rn/R0 in (0, 1).
    radial_stretch : float or array_like
        lambda = R/R0 >= rho.

    Returns
    -------
    ndarray
        sigma_hat (units of gamma0).
    """
    if not _check_law(law).has_closed_form("annex_first_order_tension"):
        raise ValueError(f"the first-order annex form applies to the Hooke law only, not to {law.name!r}")
    lam = np.asarray(radial_stretch, dtype=float)
    xi = geometric_factor(rho, lam)
    return law.annex_first_order_tension(lam, xi)


def annex_critical_radial_stretch(law: Law, rho: float, method: str = "auto") -> float:
    """Critical radial stretch lambda_c = R_c/R0 of the sector on a capillary (paper Table 2).

    sector_radius(rho, lambda_A,c) with the sphere critical area stretch lambda_A,c, i.e.
    (1 + c) lambda_A,c / sqrt(2 (1 + c) lambda_A,c - rho^2).  When lambda_A,c does not exceed
    the flat-disc stretch (or does not exist) the pressure vanishes only as the sector
    flattens and math.inf is returned.

    Parameters
    ----------
    law : shells.laws.Law
    rho : float
        Capillary ratio Rn/R0 in (0, 1).
    method : {'auto', 'closed', 'numeric'}
        Passed to :func:`sphere_critical_area_stretch`.

    Returns
    -------
    float
        R_c / R0 (dimensionless) or math.inf.
    """
    rho = check_capillary_ratio(rho)
    crit = sphere_critical_area_stretch(law, method)
    if math.isnan(crit) or crit <= float(flat_disc_area_stretch(rho)):
        return math.inf
    return float(sector_radius(rho, crit))
