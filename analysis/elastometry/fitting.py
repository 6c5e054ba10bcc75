"""Least-squares fits of (K, gamma0, R0) to measured pressures, with uncertainties and model comparison.

A study module (``shells`` inside functions only).  The fitted parameters are SI:
K [N/m] (alpha = K / gamma0), gamma0 [N/m] and R0 [m]; any of them can be fixed.  The residuals
are r_i = (DeltaP_model,i - DeltaP_i) / s_i (s_i = pressure_err_Pa, or 1 Pa if not given).  The
full model is fitted by Gauss-Newton with step halving and the exact Jacobian (implicit-function
theorem, :class:`~analysis.elastometry.models.FullModel`) in the parameters themselves in units
of their start (linear: the valley of the RSS is nearly straight there); the sphere and sector
models, closed forms costing microseconds, by ``scipy.optimize.least_squares``
(Levenberg-Marquardt, in the logarithms of the parameters, which stay positive) with finite
differences.  Starts: a grid search over alpha and a fit from each basin (:func:`fit`).

Standard errors: C = s^2 (J^T J)^-1 at the optimum, scaled by the residual variance
s^2 = sum r_i^2 / (n - p) (so that they hold whether or not the given uncertainties are right);
derived quantities (G h0, V0, alpha) by the delta method.
"""
from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass, field
from typing import Dict, List, Optional, Sequence

import numpy as np

from .data import DataError, PressureData
from .models import METHODS, FullModel, make_law, predict_simple, reference_volume_si, sector_area_stretch, sphere_area_stretch

__all__ = ["FitResult", "fit", "compare_laws", "profile_interval", "profile_intervals", "bootstrap", "FIT_PARAMETERS", "UNITS", "SmallStrainWarning"]

FIT_PARAMETERS = ("K", "gamma0", "R0")
UNITS = {"K": "N/m", "G_h0": "N/m", "gamma0": "N/m", "R0": "m", "V0": "m^3", "alpha": "1", "capillary_ratio": "1",
         "residual_rms": "Pa", "bond_number": "1"}

#: the stress measure and the reported skin modulus of each law (docs/elastometry.md)
LAW_NOTES = {
    "gibbs": "isotropic uniform tension sigma = gamma0 + K ln(A/A0) (a global law of the total area); K is the Gibbs elasticity",
    "neo-hooke": "Cauchy tensions of an incompressible neo-Hookean skin; G h0 = K/3",
    "compressible-neo-hooke": "Cauchy tensions of a compressible neo-Hookean skin (G/Lambda fixed); G h0 = K (1+2g)/(3+2g)",
    "hooke": "the paper's Hooke law: Cauchy tensions linear in the stretches, sigma = gamma0 + 2K(lambda - 1) on spheres",
    "nonlinear-hooke": "Cauchy tension of a quadratic energy in the engineering strains lambda - 1 (capsule codes), "
                       "sigma = gamma0 + 2K(1 - 1/lambda) on spheres; Y = 2K(1 - nu)",
}


class SmallStrainWarning(UserWarning):
    """The data lie in the small-strain range where the laws give the same pressures."""


@dataclass
class FitResult:
    """The outcome of :func:`fit` (SI units; see :data:`UNITS`)."""

    model: str
    method: str
    rn: float
    law_parameters: Dict[str, float]
    values: Dict[str, float]            # K, gamma0, R0 (fitted or fixed)
    fitted: List[str]                   # the names among FIT_PARAMETERS that were fitted
    covariance: np.ndarray              # of the fitted ones, in that order
    data: PressureData                  # the points used
    predicted: np.ndarray               # DeltaP [Pa] at the points used
    area_stretch: np.ndarray            # lambda_A of each point in this model
    excluded: Dict[int, str] = field(default_factory=dict)  # data row -> reason
    messages: List[str] = field(default_factory=list)
    nfev: int = 0
    seconds: float = 0.0
    weighted: bool = False
    #: parameter -> (low, high, method) from :func:`profile_intervals` or :func:`bootstrap`; the others
    #: get the Wald interval value +- 2 stderr (:meth:`interval`)
    intervals: Dict[str, tuple] = field(default_factory=dict)
    bootstrap_samples: Dict[str, np.ndarray] = field(default_factory=dict)  # parameter -> replicate values

    # ------------------------------------------------------------------ numbers
    @property
    def residuals(self) -> np.ndarray:
        """DeltaP_model - DeltaP_measured at the points used (Pa)."""
        return self.predicted - self.data.pressure

    @property
    def weights(self) -> np.ndarray:
        return 1.0 / self.data.pressure_err if self.data.pressure_err is not None else np.ones(len(self.data))

    @property
    def rss(self) -> float:
        """Sum of the squared (weighted) residuals."""
        return float(np.sum((self.residuals * self.weights) ** 2))

    @property
    def residual_rms(self) -> float:
        """Root mean square of the residuals (Pa)."""
        return float(np.sqrt(np.mean(self.residuals ** 2)))

    @property
    def n(self) -> int:
        return len(self.data)

    @property
    def k(self) -> int:
        return len(self.fitted)

    @property
    def aic(self) -> float:
        """Akaike information criterion n ln(RSS/n) + 2k (Gaussian errors of unknown variance)."""
        return self.n * math.log(max(self.rss, 1e-300) / self.n) + 2 * self.k

    @property
    def bic(self) -> float:
        """Bayesian information criterion n ln(RSS/n) + k ln n."""
        return self.n * math.log(max(self.rss, 1e-300) / self.n) + self.k * math.log(self.n)

    @property
    def stderr(self) -> Dict[str, float]:
        """Standard errors of K, gamma0, R0 (nan for fixed ones)."""
        se = np.sqrt(np.clip(np.diag(self.covariance), 0, None))
        return {name: (float(se[self.fitted.index(name)]) if name in self.fitted else math.nan) for name in FIT_PARAMETERS}

    @property
    def correlation(self) -> np.ndarray:
        """Correlation matrix of the fitted parameters (order of :attr:`fitted`)."""
        with np.errstate(invalid="ignore", divide="ignore"):
            se = np.sqrt(np.diag(self.covariance))
            return self.covariance / np.outer(se, se)

    def _gradient(self, derived: str) -> np.ndarray:
        """d(derived)/d(fitted parameters)."""
        K, g, r0 = (self.values[n] for n in FIT_PARAMETERS)
        full = {"alpha": (1 / g, -K / g ** 2, 0.0), "G_h0": (self.shear_factor, 0.0, 0.0)}
        if derived == "V0":
            h = 1e-7 * r0
            dv = (reference_volume_si(self.method, r0 + h, self.rn) - reference_volume_si(self.method, r0 - h, self.rn)) / (2 * h)
            full["V0"] = (0.0, 0.0, float(dv))
        if derived == "capillary_ratio":
            full["capillary_ratio"] = (0.0, 0.0, -self.rn / r0 ** 2)
        return np.array([full[derived][FIT_PARAMETERS.index(n)] for n in self.fitted])

    @property
    def shear_factor(self) -> float:
        """G h0 / K of the law (nan if the law has no shear modulus G h0)."""
        if self.model == "neo-hooke":
            return 1.0 / 3.0
        if self.model == "compressible-neo-hooke":
            g = self.law_parameters.get("shear_to_lame", 0.1)
            return (1.0 + 2.0 * g) / (3.0 + 2.0 * g)
        return math.nan

    def table(self) -> List[tuple]:
        """Rows (parameter, value, stderr, unit): fitted and derived parameters and the residual rms."""
        K, g, r0 = (self.values[n] for n in FIT_PARAMETERS)
        se = self.stderr
        derived = {"alpha": K / g, "V0": float(reference_volume_si(self.method, r0, self.rn)), "capillary_ratio": self.rn / r0}
        if not math.isnan(self.shear_factor):
            derived["G_h0"] = self.shear_factor * K

        def derived_se(name):
            grad = self._gradient(name)
            return float(np.sqrt(grad @ self.covariance @ grad)) if grad.size else math.nan

        rows = []
        if "G_h0" in derived:
            rows.append(("G_h0", derived["G_h0"], derived_se("G_h0"), UNITS["G_h0"]))
        rows += [(name, self.values[name], se[name], UNITS[name]) for name in FIT_PARAMETERS]
        rows += [(name, derived[name], derived_se(name), UNITS[name]) for name in ("V0", "alpha", "capillary_ratio")]
        rows.append(("residual_rms", self.residual_rms, math.nan, UNITS["residual_rms"]))
        return rows

    def interval(self, name: str, value: float, stderr: float) -> tuple:
        """(low, high, method) of a parameter: the stored profile or bootstrap interval, else value +- 2 stderr."""
        if name in self.intervals:
            return tuple(self.intervals[name])
        if not (np.isfinite(stderr) and stderr > 0):  # fixed, or not applicable
            return (math.nan, math.nan, "")
        return (value - 2.0 * stderr, value + 2.0 * stderr, "wald")

    def table_with_intervals(self) -> List[tuple]:
        """Rows (parameter, value, stderr, unit, ci_low, ci_high, ci_method): :meth:`table` with the 2-sigma intervals."""
        return [(name, value, se, unit, *self.interval(name, value, se)) for name, value, se, unit in self.table()]

    def summary(self) -> str:
        lines = [f"{self.model} skin, {self.method} model: {self.n} points, {self.k} fitted parameters "
                 f"({self.nfev} model evaluations, {self.seconds:.2f} s)"]
        fixed = set(FIT_PARAMETERS) - set(self.fitted)
        for name, value, se, unit, low, high, how in self.table_with_intervals():
            tag = " (fixed)" if name in fixed else ""
            err = "" if math.isnan(se) else f" +- {se:.3g}"
            ci = f"  [{low:.6g}, {high:.6g}] ({how} 2-sigma)" if how else ""
            lines.append(f"  {name:16s} = {value:.6g}{err} {unit}{tag}{ci}")
        if self.k > 1:
            corr = self.correlation
            lines.append("  correlation      " + " ".join(f"{n:>9s}" for n in self.fitted))
            for a, name in enumerate(self.fitted):
                lines.append(f"  {name:16s} " + " ".join(f"{corr[a, b]:9.5f}" for b in range(self.k)))
        lines.append(f"  AIC = {self.aic:.2f}, BIC = {self.bic:.2f}, lambda_A in [{np.min(self.area_stretch):.4g}, "
                     f"{np.max(self.area_stretch):.4g}]")
        lines += [f"  note: {m}" for m in self.messages]
        return "\n".join(lines)

    def predict(self, control, method: Optional[str] = None) -> np.ndarray:
        """DeltaP [Pa] of this fit's parameters at SI controls of the data's kind, by any method."""
        return predict(method or self.method, self.model, self.law_parameters, self.values, self.rn, self.data.kind, control)


# ---------------------------------------------------------------------- prediction
def predict(method: str, model: str, law_parameters, values: Dict[str, float], rn: float, kind: str, control) -> np.ndarray:
    """DeltaP [Pa] at the given controls for parameters ``values`` (K, gamma0, R0)."""
    K, g, r0 = (float(values[n]) for n in FIT_PARAMETERS)
    if method == "full":
        return FullModel(model, law_parameters, rn, kind, control).evaluate(K, g, r0, jacobian=False)[0]
    return predict_simple(method, model, law_parameters, K, g, r0, rn, kind, control)


def _area_stretch(method: str, kind: str, control, r0: float, rn: float) -> np.ndarray:
    if method == "sphere":
        return np.asarray(sphere_area_stretch(kind, control, r0))
    return np.asarray(sector_area_stretch(kind, control, r0, rn))


def _grid_starts(data: PressureData, model, law_parameters, rn, fixed, method, basins: int = 4) -> List[Dict[str, float]]:
    """Starting points: the local minima of the profile of the RSS over alpha.

    For each alpha of a geometric grid (0.05 ... 300) the RSS is minimised over a fine grid of R0
    with gamma0 by linear least squares (the pressure is proportional to gamma0 at fixed alpha and
    R0); the local minima of that profile over alpha (the laws have several basins: a liquid drop
    passing the hemisphere mimics the pressure maximum of a skin) are returned, best first.
    """
    simple = "sphere" if method == "sphere" else "sector"
    if "R0" in fixed:
        radii = np.array([fixed["R0"]])
    elif data.kind == "area_stretch":  # R0 enters through rho = Rn/R0 only
        radii = rn * np.geomspace(1.05, 20.0, 120)
    else:
        size = (3 * data.control / (4 * np.pi)) ** (1 / 3) if data.kind == "volume" else np.sqrt(data.control / (4 * np.pi))
        radii = np.geomspace(0.5 * np.min(size), 1.5 * np.max(size), 160)
        radii = radii[radii > rn * 1.02]
        if radii.size == 0:
            radii = np.array([rn * 1.2])
    w = 1.0 / data.pressure_err if data.pressure_err is not None else np.ones(len(data))
    if "K" in fixed and "gamma0" in fixed:
        alphas = np.array([fixed["K"] / fixed["gamma0"]])
    else:
        alphas = np.geomspace(0.05, 300, 31)
    profile: List[tuple] = []
    for alpha in alphas:
        try:  # every radius at once (the closed forms broadcast over R0 x points)
            units = np.asarray(predict_simple(simple, model, law_parameters, alpha, 1.0, radii[:, None], rn, data.kind,
                                              data.control[None, :]), dtype=np.float64).reshape(radii.size, len(data))
        except ValueError:  # one radius outside the model's range: one at a time
            units = np.full((radii.size, len(data)), np.nan)
            for k, r0 in enumerate(radii):
                try:
                    units[k] = predict_simple(simple, model, law_parameters, alpha, 1.0, r0, rn, data.kind, data.control)
                except ValueError:
                    continue
        with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
            if "gamma0" in fixed:
                g = np.full(radii.size, fixed["gamma0"])
            elif "K" in fixed:
                g = np.full(radii.size, fixed["K"] / alpha)
            else:  # linear least squares for gamma0 at each radius
                denom = np.sum((w * units) ** 2, axis=1)
                g = np.where(denom > 0, np.sum(w ** 2 * units * data.pressure, axis=1) / denom, -1.0)
            rss = np.sum((w * (g[:, None] * units - data.pressure)) ** 2, axis=1)
        ok = np.isfinite(rss) & np.all(np.isfinite(units), axis=1) & (g > 0)
        if not ok.any():
            profile.append((math.inf, None))
            continue
        k = int(np.argmin(np.where(ok, rss, np.inf)))
        profile.append((float(rss[k]), {"K": float(alpha * g[k]), "gamma0": float(g[k]), "R0": float(radii[k])}))
    values = np.array([p[0] for p in profile])
    if not np.isfinite(values).any():
        raise DataError(f"{data.source}: no starting point found: the {simple} model gives no positive pressures for these data")
    padded = np.concatenate([[np.inf], values, [np.inf]])
    minima = [k for k in range(len(values)) if np.isfinite(values[k]) and values[k] <= padded[k] and values[k] <= padded[k + 2]]
    minima.sort(key=lambda k: values[k])
    return [{**profile[k][1], **fixed} for k in minima[:basins]]


def _critical_exclusion(data: PressureData, model, law_parameters, rn, values, method):
    """Rows below the critical stretch (DeltaP -> 0, the wrinkling range) for the parameters ``values``."""
    from shells import analytic

    K, g, r0 = (values[n] for n in FIT_PARAMETERS)
    law = make_law(model, K / g, law_parameters)
    rho = rn / r0
    if method == "sphere":
        critical = analytic.sphere_critical_area_stretch(law)
        stretch = _area_stretch("sphere", data.kind, data.control, r0, rn)
    elif method == "sector":
        critical = analytic.sector_critical_area_stretch(law, rho)
        stretch = _area_stretch("sector", data.kind, data.control, r0, rn)
    else:  # the pinned capillary: lambda_A,c exceeds the sphere value by 1e-6 ... 1.2e-3 (docs/critical-stretch.md)
        critical = analytic.sector_critical_area_stretch(law, rho) * (1.0 + 2e-3)
        stretch = _area_stretch("sector", data.kind, data.control, r0, rn)
    if not np.isfinite(critical):
        return np.ones(len(data), bool), math.nan
    return np.asarray(stretch) > critical * (1.0 + 1e-3), float(critical)


def _gauss_newton(residual, jacobian, u0, max_iter: int = 40, tol: float = 1e-10, max_nfev: int = 80,
                  se_tol: float = 1e-2):
    """Gauss-Newton with the exact Jacobian and step halving (the full model).

    ``residual(u) -> r`` (raises outside the range of the model) and ``jacobian(u) -> J`` at the
    point of the last ``residual`` call, so that a rejected trial step costs the solves only and
    an accepted one adds the sensitivities.  The step is the least-squares solution of
    J du = -r (SVD, robust to the strong correlation of K, gamma0 and R0), halved until the RSS
    decreases (starting from twice the last accepted fraction, at most 1); once a trial point is
    rejected, the curvature its residual shows gives a second-order path (geodesic acceleration),
    tried at the same fraction and then halved along.  Converged when the
    step is below ``tol``, when the decrease the linear model predicts is at the rounding level
    of the RSS, or when the step is below ``se_tol`` standard errors in the metric of the fit,
    ||J du|| <= se_tol s with s^2 = RSS/(n - p), i.e. the chi^2 would drop by less than
    ``se_tol``^2 (statistically converged: with a nonzero residual Gauss-Newton converges only
    linearly, and the remaining steps would move the parameters by a negligible fraction of
    their uncertainty in every direction, the well-determined combinations included).  Returns
    (u, evaluations, message).
    """
    u = np.asarray(u0, dtype=float)
    r = residual(u)
    J = jacobian(u)
    rss = float(r @ r)
    nfev = 1
    dof = max(len(r) - len(u), 1)
    t_last = 1.0
    for _ in range(max_iter):
        if nfev >= max_nfev:
            return u, nfev, f"Gauss-Newton stopped after {nfev} model evaluations (a flat valley of the RSS)"
        step = np.linalg.lstsq(J, -r, rcond=1e-10)[0]  # a direction at the rounding level is left alone
        predicted = rss - float(np.sum((r + J @ step) ** 2))
        if predicted <= 1e-12 * rss or float(np.max(np.abs(step))) < tol or predicted <= se_tol ** 2 * rss / dof:
            return u, nfev, ""
        t = min(1.0, 2.0 * t_last)  # in a curved valley the last accepted fraction is a better first guess than 1
        acceleration = None  # d^2u/dt^2 of the path through the valley, once a rejected trial has shown its curvature
        for _halving in range(12):
            trial = u + t * step if acceleration is None else u + t * step + 0.5 * t * t * acceleration
            try:
                r_new = residual(trial)
                rss_new = float(r_new @ r_new)
            except Exception:  # outside the range of the model: shorten the step
                rss_new = math.inf
            nfev += 1
            if rss_new < rss:
                break
            if acceleration is None and np.isfinite(rss_new) and nfev < max_nfev:
                # a curved valley: the rejected residual shows the curvature along the step,
                # r(u + t du) - (r + t J du) = (t^2/2) r'' + ..., and the path u + t du + (t^2/2) a with
                # J a = -r'' (geodesic acceleration, Transtrum & Sethna) follows the valley; try it at this t,
                # then halve along it
                acceleration = 2.0 / (t * t) * np.linalg.lstsq(J, -(r_new - r - t * (J @ step)), rcond=1e-10)[0]
                continue
            t *= 0.5
        else:
            return u, nfev, "no decrease of the residual along the Gauss-Newton step"
        u, r, rss, t_last = trial, r_new, rss_new, t
        J = jacobian(u)
    return u, nfev, f"Gauss-Newton stopped after {max_iter} iterations"


def _screen_starts(data: PressureData, model, law_parameters, rn, fixed, guesses, nodes: int = 10):
    """The most promising start of a full-model fit among ``guesses`` (cheap-model fits), and the predictions.

    The cheap models hardly determine the third parameter (for neo-Hooke the sector formula
    depends on gamma0 + K/3 and K A0(R0)^3 only: an exactly flat valley), so their fits from
    different basins lie along a valley on which the full model's RSS differs.  For each guess
    the Gauss-Newton step of the full model is computed on all points and the guess whose step
    the linear model predicts to reach the lowest RSS is returned (the RSS at the guess itself is
    a poor guide: the full model shifts the well-determined combinations too).  To keep this
    cheap the full model is solved at ``nodes`` Chebyshev nodes in ln(control) across the data
    only, and its difference from the sector model (pressures and Jacobian, smooth in the
    control) is interpolated to the points: the sector model at every point plus that
    correction (its error, ~1e-4 of the pressures, is far below what separates the basins).
    Returns (best guess, predicted RSS of each guess).
    """
    from scipy.interpolate import BarycentricInterpolator

    names = [n for n in FIT_PARAMETERS if n not in fixed]
    cols = [FIT_PARAMETERS.index(n) for n in names]
    weights = 1.0 / data.pressure_err if data.pressure_err is not None else np.ones(len(data))
    x = np.log(data.control)
    if len(data) > nodes + 2:
        lo, hi = float(np.min(x)), float(np.max(x))
        at = lo + (hi - lo) * (1.0 + np.cos(np.pi * np.arange(nodes) / (nodes - 1))) / 2.0
    else:
        at = x

    def simple(values, control):
        p = predict_simple("sector", model, law_parameters, values["K"], values["gamma0"], values["R0"], rn, data.kind,
                           control)
        jac = np.zeros((np.size(control), 3))
        for k in cols:  # central differences: closed forms
            h = 1e-6 * values[FIT_PARAMETERS[k]]
            up, down = dict(values), dict(values)
            up[FIT_PARAMETERS[k]] += h
            down[FIT_PARAMETERS[k]] -= h
            jac[:, k] = (predict_simple("sector", model, law_parameters, up["K"], up["gamma0"], up["R0"], rn, data.kind,
                                        control)
                         - predict_simple("sector", model, law_parameters, down["K"], down["gamma0"], down["R0"], rn,
                                          data.kind, control)) / (2 * h)
        return np.asarray(p, dtype=float), jac

    predictions = []
    for guess in guesses:
        try:
            full = FullModel(model, law_parameters, rn, data.kind, np.exp(at))
            p_full, jac_full = full.evaluate(guess["K"], guess["gamma0"], guess["R0"])
            if at is x:
                p, jac = p_full, jac_full
            else:
                p_sector, jac_sector = simple(guess, np.exp(at))
                p, jac = simple(guess, data.control)
                p = p + BarycentricInterpolator(at, p_full - p_sector)(x)
                jac = jac + BarycentricInterpolator(at, jac_full - jac_sector)(x)
        except Exception:  # no equilibrium somewhere at this guess
            predictions.append(math.inf)
            continue
        r = (p - data.pressure) * weights
        J = jac[:, cols] * np.array([guess[n] for n in names])[None, :] * weights[:, None]
        step = np.linalg.lstsq(J, -r, rcond=1e-14)[0]
        predictions.append(float(np.sum((r + J @ step) ** 2)))
    best = int(np.argmin(predictions))
    return guesses[best], predictions


def fit(data: PressureData, rn: float, model: str = "neo-hooke", method: str = "full", *, gamma0: Optional[float] = None,
        r0: Optional[float] = None, K: Optional[float] = None, law_parameters: Optional[Dict[str, float]] = None,
        exclude_below_critical: bool = True, start: Optional[Dict[str, float]] = None, tol: float = 1e-10,
        basins: int = 4, max_nfev: int = 80) -> FitResult:
    """Fit the skin modulus K, the tension gamma0 and the reference radius R0 to measured pressures.

    Parameters
    ----------
    data : PressureData
        Points in SI units (:func:`~analysis.elastometry.data.read_csv`).
    rn : float
        Capillary radius Rn (m).
    model : str
        A law of ``shells.LAW_NAMES`` (its other parameters fixed by ``law_parameters``).
    method : {'full', 'sector', 'sphere'}
    gamma0, r0, K : float, optional
        Fix this parameter (N/m, m, N/m) instead of fitting it.
    exclude_below_critical : bool
        Drop points below the critical stretch of the starting estimate (a message lists them).
    start : dict, optional
        Starting values of K, gamma0, R0.  Default: a grid search over alpha (R0 on a fine grid,
        gamma0 by linear least squares), a fit from each local minimum of its profile, the best
        returned; for 'full' these are sector fits, screened by :func:`_screen_starts`, and one
        full fit runs from the most promising.
    basins : int
        How many sector fits (the best by RSS) are screened as starts of the full fit.
    max_nfev : int
        Budget of full-model evaluations of the Gauss-Newton iteration.

    Returns
    -------
    FitResult
    """
    from scipy.optimize import least_squares

    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if not (np.isfinite(rn) and rn > 0):
        raise ValueError(f"the capillary radius Rn must be a number > 0 (m), got {rn!r}")
    law_parameters = dict(law_parameters or {})
    make_law(model, 1.0, law_parameters)  # an unknown model or parameter fails here, by name
    fixed = {name: float(v) for name, v in (("K", K), ("gamma0", gamma0), ("R0", r0)) if v is not None}
    for name, v in fixed.items():
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"fixed {name} must be a number > 0 ({UNITS[name]}), got {v!r}")
    if "R0" in fixed and fixed["R0"] <= rn:
        raise ValueError(f"R0 = {fixed['R0']!r} m must exceed the capillary radius Rn = {rn!r} m")
    names = [n for n in FIT_PARAMETERS if n not in fixed]
    if data.kind == "area_stretch" and not ({"R0", "gamma0"} & set(fixed)):
        raise DataError("with area_stretch data the pressures fix only gamma0 / R0: give R0 (--r0) or gamma0 (--gamma0)")
    if len(data) <= len(names):
        raise DataError(f"{data.source}: too few points: {len(data)} usable point(s) for {len(names)} fitted parameters "
                        f"({', '.join(names)}); need at least {len(names) + 1}")
    t_start = time.perf_counter()
    messages: List[str] = []
    excluded: Dict[int, str] = {}
    if start is None and method == "full":  # sector fits from the basins of the grid, one full fit from the best
        firsts = []
        for guess in _grid_starts(data, model, law_parameters, rn, fixed, method):
            try:
                firsts.append(fit(data, rn, model, "sector", gamma0=gamma0, r0=r0, K=K, law_parameters=law_parameters,
                                  exclude_below_critical=exclude_below_critical, start=guess, tol=1e-10))
            except Exception:  # a basin where the sector fit fails is skipped
                continue
        if not firsts:
            raise DataError(f"{data.source}: the sector-model fits that start the full fit all failed")
        firsts.sort(key=lambda r: r.rss)
        guesses = [dict(f.values) for f in firsts[:basins]]
        if len(guesses) > 1:
            kept = np.ones(len(data), bool)  # the points every guess keeps (the critical exclusion depends on it)
            for f in firsts[:basins]:
                kept &= ~np.isin(data.rows, list(f.excluded))
            choice, predicted = _screen_starts(data.subset(kept), model, law_parameters, rn, fixed, guesses)
        else:
            choice, predicted = guesses[0], [math.nan]
        best = fit(data, rn, model, method, gamma0=gamma0, r0=r0, K=K, law_parameters=law_parameters,
                   exclude_below_critical=exclude_below_critical, start=choice, tol=tol, max_nfev=max_nfev)
        best.seconds = time.perf_counter() - t_start
        if len(guesses) > 1:
            best.messages.append(
                f"started from the best of {len(guesses)} sector fits from the basins of a grid search over alpha "
                f"(alpha = {', '.join(format(g['K'] / g['gamma0'], '.3g') for g in guesses)}; RSS that one "
                f"full-model Gauss-Newton step from each is predicted to reach: {', '.join(format(v, '.4g') for v in predicted)})")
        return best
    if start is None:  # multi-start: one fit from each basin of the grid search, the best is kept
        candidates = []
        failure = ""
        for guess in _grid_starts(data, model, law_parameters, rn, fixed, method):
            try:
                candidates.append(fit(data, rn, model, method, gamma0=gamma0, r0=r0, K=K, law_parameters=law_parameters,
                                      exclude_below_critical=exclude_below_critical, start=guess, tol=tol,
                                      max_nfev=max_nfev))
            except Exception as exc:
                failure = str(exc)
        if not candidates:
            raise DataError(f"{data.source}: the {method}-model fit failed from every starting point ({failure})")
        best = min(candidates, key=lambda r: r.rss)
        best.seconds = time.perf_counter() - t_start
        if len(candidates) > 1:
            best.messages.append(f"best of {len(candidates)} fits from the basins of a grid search over alpha "
                                 f"(RSS {', '.join(format(c.rss, '.4g') for c in candidates)})")
        return best
    start = {**start, **fixed}
    if exclude_below_critical:
        keep, critical = _critical_exclusion(data, model, law_parameters, rn, start, method)
        if not keep.all():
            rows = [int(r) for r in data.rows[~keep]]
            what = "lambda_A"
            for row in rows:
                excluded[row] = f"below the critical stretch ({what}_c = {critical:.6g}): the wrinkling range"
            data = data.subset(keep)
    if excluded:
        messages.append(f"excluded {len(excluded)} point(s) below the critical stretch, where the skin wrinkles and the "
                        f"membrane model does not apply (rows {sorted(excluded)}; keep them with exclude_below_critical=False)")
    if len(data) <= len(names):
        raise DataError(f"{data.source}: too few points: {len(data)} usable point(s) for {len(names)} fitted parameters "
                        f"({', '.join(names)}); need at least {len(names) + 1}")
    weights = 1.0 / data.pressure_err if data.pressure_err is not None else np.ones(len(data))
    full = FullModel(model, law_parameters, rn, data.kind, data.control) if method == "full" else None
    if full is not None:  # points where the full model has no equilibrium are excluded before fitting
        sols = full.solutions(start["K"], start["gamma0"], start["R0"], raise_on_failure=False)
        bad = [i for i, s in enumerate(sols) if s is None]
        if bad:
            for i in bad:
                excluded[int(data.rows[i])] = "no equilibrium of the full model at the starting parameters"
            messages.append(f"excluded rows {[int(data.rows[i]) for i in bad]}: no equilibrium of the full model at the start")
            data = data.subset(np.array([s is not None for s in sols]))
            weights = 1.0 / data.pressure_err if data.pressure_err is not None else np.ones(len(data))
            full = FullModel(model, law_parameters, rn, data.kind, data.control)
    cache: Dict[bytes, tuple] = {}

    # the unknowns are the logarithms of the parameters (they stay positive; a relative step)
    def params(u):
        values = dict(fixed)
        with np.errstate(over="ignore", under="ignore"):
            values.update({n: float(np.exp(min(x, 700.0))) for n, x in zip(names, u)})
        return values

    def evaluate(u, jacobian):
        key = np.asarray(u).tobytes()
        if key in cache and (cache[key][1] is not None or not jacobian):
            return cache[key]
        v = params(u)
        p, jac = predict_simple(method, model, law_parameters, v["K"], v["gamma0"], v["R0"], rn, data.kind,
                                data.control), None
        cache.clear()
        cache[key] = (p, jac)
        return p, jac

    def residual(u):
        try:
            p, _ = evaluate(u, False)
        except Exception:  # a trial step outside the range of the model: a large residual rejects it
            return np.full(len(data), 1e6 * max(1.0, float(np.max(data.pressure * weights))))
        return (p - data.pressure) * weights

    if full is not None:
        # the unknowns of the full fit are the parameters in units of their start (linear, not logarithmic:
        # along the valley of the RSS gamma0 + K/3 is nearly constant, a straight line in K and gamma0 but a
        # strongly curved one in their logarithms, on which Gauss-Newton crawls)
        unit = np.array([start[n] for n in names], dtype=float)

        def linear(u):
            values = dict(fixed)
            values.update({n: float(x) for n, x in zip(names, u * unit)})
            return values

        def residual_full(u):
            v = linear(u)
            if min(v.values()) <= 0 or v["R0"] <= rn:
                raise ValueError("outside the range of the parameters")
            p, _ = full.evaluate(v["K"], v["gamma0"], v["R0"], jacobian=False)
            return (p - data.pressure) * weights

        def jacobian_full(u):
            v = linear(u)
            jac = full.jacobian(v["K"], v["gamma0"], v["R0"])
            return jac[:, [FIT_PARAMETERS.index(n) for n in names]] * unit[None, :] * weights[:, None]

        x, nfev, stop = _gauss_newton(residual_full, jacobian_full, np.ones(len(names)), tol=tol, max_nfev=max_nfev)
        success = not stop
        values = linear(x)
        predicted, _ = full.evaluate(values["K"], values["gamma0"], values["R0"], jacobian=False)  # reused if last
        jac = full.jacobian(values["K"], values["gamma0"], values["R0"])
    else:
        u0 = np.log([start[n] for n in names])
        result = least_squares(residual, u0, jac="3-point", method="lm", ftol=tol, xtol=tol, gtol=tol, max_nfev=400)
        x, nfev, success, stop = result.x, int(result.nfev), bool(result.success), str(result.message)
        values = params(x)
        predicted, jac = (predict_simple(method, model, law_parameters, values["K"], values["gamma0"], values["R0"], rn,
                                         data.kind, data.control), None)
    if jac is None:  # the simple models: the Jacobian in the parameters by central differences
        jac = np.zeros((len(data), 3))
        for k, name in enumerate(FIT_PARAMETERS):
            if name in names:
                h = 1e-6 * values[name]
                up, down = dict(values), dict(values)
                up[name] += h
                down[name] -= h
                jac[:, k] = (predict(method, model, law_parameters, up, rn, data.kind, data.control)
                             - predict(method, model, law_parameters, down, rn, data.kind, data.control)) / (2 * h)
    J = jac[:, [FIT_PARAMETERS.index(n) for n in names]] * weights[:, None]
    r = (predicted - data.pressure) * weights
    dof = len(data) - len(names)
    s2 = float(r @ r) / dof
    scaled = J * np.array([values[n] for n in names])[None, :]  # relative changes of the parameters
    singular = np.linalg.svd(scaled, compute_uv=False) if scaled.size else np.ones(1)
    try:
        if not singular[-1] > 1e-9 * singular[0]:  # a combination at the rounding level of the solves: none
            raise np.linalg.LinAlgError("singular")
        covariance = s2 * np.linalg.inv(J.T @ J)
    except np.linalg.LinAlgError:
        covariance = np.full((len(names), len(names)), np.nan)
        messages.append("the parameters are not identifiable from these data (singular J^T J): no standard errors")
    if np.all(np.isfinite(covariance)) and len(names) > 1 and np.all(np.diag(covariance) > 0):
        se = np.sqrt(np.diag(covariance))
        corr = covariance / np.outer(se, se)
        pairs = [(names[a], names[b]) for a in range(len(names)) for b in range(a + 1, len(names)) if abs(corr[a, b]) > 0.999]
        if pairs:
            messages.append(f"the {method} model hardly separates {', '.join(f'{a} and {b}' for a, b in pairs)} (correlation "
                            f"> 0.999): their standard errors are large; fix gamma0 (--gamma0) or R0 (--r0) if known"
                            + ("" if method == "full" else ", or use the full model"))
    if not success:
        messages.append(f"the least-squares solver stopped: {stop}")
    stretch = (full.area_stretch.copy() if full is not None
               else _area_stretch(method, data.kind, data.control, values["R0"], rn))
    return FitResult(model, method, float(rn), law_parameters, values, names, covariance, data, np.asarray(predicted),
                     np.asarray(stretch), excluded, messages, int(nfev), time.perf_counter() - t_start,
                     data.pressure_err is not None)


def profile_interval(result: FitResult, parameter: str = "K", level: float = 4.0, max_iter: int = 30) -> tuple:
    """Profile-likelihood interval of one fitted parameter: where n ln(RSS(theta)/RSS_min) = ``level``.

    ``level`` = 4 is the likelihood-ratio equivalent of +-2 sigma (chi^2 with one degree of
    freedom).  Each side is found by the secant method on the statistic, refitting the other
    parameters at every trial value (warm-started from the optimum).  Returns (low, high) in
    the parameter's units.
    """
    from scipy.optimize import brentq

    if parameter not in result.fitted:
        raise ValueError(f"{parameter!r} was not fitted (fitted: {result.fitted})")
    best = result.values[parameter]
    se = result.stderr[parameter]
    fixed = {n: result.values[n] for n in FIT_PARAMETERS if n not in result.fitted}
    kwargs = {"K": fixed.get("K"), "gamma0": fixed.get("gamma0"), "r0": fixed.get("R0")}
    key = {"K": "K", "gamma0": "gamma0", "R0": "r0"}[parameter]

    def statistic(value):
        trial = fit(result.data, result.rn, result.model, result.method, law_parameters=result.law_parameters,
                    exclude_below_critical=False, start=result.values, **{**kwargs, key: value})
        return result.n * math.log(trial.rss / result.rss) - level

    ends = []
    for sign in (-1.0, 1.0):
        step = 2.0 * se if np.isfinite(se) and se > 0 else 0.05 * best
        far = best + sign * step
        while statistic(far) < 0:
            step *= 2.0
            far = best + sign * step
            if far <= 0 or step > 10 * best:
                raise ValueError(f"the profile of {parameter} does not reach the level {level} on this side")
        lo, hi = sorted((best, far))
        ends.append(brentq(statistic, lo, hi, xtol=1e-6 * best, maxiter=max_iter))
    return float(ends[0]), float(ends[1])


def profile_intervals(result: FitResult, parameters: Optional[Sequence[str]] = None) -> Dict[str, tuple]:
    """Profile-likelihood 2-sigma intervals of the fitted parameters, stored in ``result.intervals``.

    One :func:`profile_interval` per parameter (each a few refits of the others: for the full
    model about 3 s a parameter on the 50 points of the example with gamma0 fixed).  A side where the profile does not reach the
    level is reported as nan.  Returns {parameter: (low, high, 'profile')}.
    """
    out = {}
    for name in parameters or result.fitted:
        try:
            low, high = profile_interval(result, name)
        except (ValueError, RuntimeError, DataError) as exc:
            result.messages.append(f"no profile-likelihood interval of {name}: {exc}")
            low = high = math.nan
        out[name] = (low, high, "profile")
    result.intervals.update(out)
    return out


def bootstrap(result: FitResult, replicates: int = 100, seed: Optional[int] = 0) -> Dict[str, np.ndarray]:
    """Parametric bootstrap: percentile 2-sigma intervals and standard deviations of every parameter.

    ``replicates`` synthetic data sets are the fitted pressures plus Gaussian noise of the fit's
    residual scale (s / w_i at point i, s^2 = RSS/(n - p), w_i the weights), each refitted by
    the same model from the fitted values; the 2.275 % and 97.725 % quantiles of each
    parameter (the fitted ones and the derived G h0, V0, alpha, rho) are stored in
    ``result.intervals`` as (low, high, 'bootstrap N').  A replicate whose fit fails is dropped
    (counted in a message).  Cost: ``replicates`` fits from a converged start (for the full
    model ~0.5-1 s each on 50 points; the closed forms take milliseconds).  Returns
    {parameter: the replicate values}.
    """
    rng = np.random.default_rng(seed)
    dof = max(result.n - result.k, 1)
    scale = math.sqrt(result.rss / dof) / result.weights
    fixed = {n: result.values[n] for n in FIT_PARAMETERS if n not in result.fitted}
    samples: Dict[str, list] = {}
    failed = 0
    for _ in range(replicates):
        noisy = PressureData(result.predicted + rng.normal(0.0, 1.0, result.n) * scale, result.data.control,
                             result.data.kind, result.data.pressure_err, result.data.order, result.data.rows,
                             f"bootstrap replicate of {result.data.source}")
        try:
            again = fit(noisy, result.rn, result.model, result.method, law_parameters=result.law_parameters,
                        exclude_below_critical=False, start=dict(result.values), K=fixed.get("K"),
                        gamma0=fixed.get("gamma0"), r0=fixed.get("R0"))
        except Exception:  # a replicate without a fit
            failed += 1
            continue
        for name, value, *_ in again.table():
            samples.setdefault(name, []).append(value)
    out = {name: np.asarray(v) for name, v in samples.items()}
    fitted_or_derived = {name for name, _, se, *_ in result.table() if np.isfinite(se) and se > 0}
    for name in fitted_or_derived & set(out):
        if out[name].size >= 2:
            low, high = np.quantile(out[name], [0.02275, 0.97725])
            result.intervals[name] = (float(low), float(high), f"bootstrap {out[name].size}")
    result.messages.append(f"parametric bootstrap: {replicates - failed} of {replicates} replicates refitted"
                           + (f" ({failed} failed)" if failed else ""))
    result.bootstrap_samples = out
    return out


def compare_laws(data: PressureData, rn: float, models: Optional[Sequence[str]] = None, method: str = "full",
                 **kwargs) -> List[FitResult]:
    """Fit every law (default: all registered) and sort by AIC; warn where they cannot be told apart.

    The warning (:class:`SmallStrainWarning`) is raised when the largest area strain
    |lambda_A - 1| of the data is below 0.1, or when the two best laws differ by less than 2 in
    AIC: to first order in the strain all laws are the same (sigma = gamma0 + K (lambda_A - 1)),
    so only data at large strain discriminate them (the paper's conclusion).
    """
    import shells

    results = []
    for name in models or tuple(shells.LAW_NAMES):
        try:
            results.append(fit(data, rn, name, method, **kwargs))
        except Exception as exc:  # a law that cannot describe the data is reported, not fatal
            warnings.warn(f"the {name} fit failed: {exc}", stacklevel=2)
    results.sort(key=lambda r: r.aic)
    if results:
        strain = float(np.max(np.abs(np.concatenate([r.area_stretch for r in results]) - 1.0)))
        close = len(results) > 1 and results[1].aic - results[0].aic < 2.0
        if strain < 0.1 or close:
            warnings.warn(
                f"the laws cannot be told apart from these data (largest area strain |lambda_A - 1| = {strain:.3g}; "
                f"AIC of the two best: {results[0].model} {results[0].aic:.2f}, "
                f"{results[1].model + ' ' + format(results[1].aic, '.2f') if len(results) > 1 else '-'}): at small strain "
                f"every law gives sigma = gamma0 + K (lambda_A - 1); the modulus K is still determined", SmallStrainWarning,
                stacklevel=2)
    return results
