"""Scalings of the anisotropy zone across branches: the saturation of lambda_s^cap (paper Sec. 4.2).

Leaf module (NumPy/xarray only; never imports ``shells``).  The paper finds that the
meridional stretch at the capillary, lambda_s^cap, first increases upon inflation and
saturates beyond an area stretch lambda_A^dagger, at ~1.47 (Rn/R0)^(-1/3) for alpha > 1
(Eq. maximal_anisotropy), with lambda_A^dagger ~ (lambda_s^cap)^(3/2).

What is computed here (the definitions used by the figures and benchmarks/paper_claims.py):

- the *saturation value* is the largest lambda_s^cap over the traced inflation branch (its
  points, or the stretch values of a sweep).  ``kind`` says what it is: 'maximum' when it lies
  inside the branch (lambda_s^cap then decreases slowly: rho <= 0.5 at alpha = 10), else the value
  at the end of the branch, 'plateau' when the slope d lambda_s^cap / d ln lambda_A there is
  below ``PLATEAU_SLOPE`` (5 %) of its slope at lambda_A -> 1, 'rising' otherwise (rho = 0.9:
  the branch must go further).  Its accuracy is that of lambda_s^cap (``lambda_s_cap_error``,
  <= 1e-7) plus the spacing of the points: near a maximum the discrete maximum is low by
  ~ |y''| h^2 / 2 (<= 1e-5 relative on branch points, which lie ~0.1 apart in ln lambda_A there);
- lambda_A^dagger, where saturation "sets in".  The paper's wording is ambiguous at small rho,
  where lambda_s^cap passes through a maximum instead of levelling off, so two definitions:
  ``dagger`` (``dagger_area_stretch``): the lambda_A at which lambda_s^cap first reaches
  ``fraction`` (95 %) of the saturation value, by linear interpolation on the points up to the
  maximum; ``crossover`` (``dagger_crossover_area_stretch``): where the small-stretch law the
  paper uses, lambda_s^cap - 1 = c ln(lambda_A) (fitted through the origin by least squares on
  the points below half the rise), reaches the saturation value: exp((value - 1)/c), the
  lambda_A^dagger of the paper's two-regime formulas for Q.  Both are compared with the paper's
  (value)^(3/2);
- the power law C rho^beta is a least-squares line in log-log coordinates; its uncertainties are
  the standard errors of the two coefficients from the scatter of the points about the line
  (nan with fewer than three rho), ``fit_residual`` the rms of the relative residuals;
  ``fit_prefactor_fixed`` is C with beta fixed at the paper's -1/3 (geometric mean of
  value rho^(1/3)) and its standard error.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["SaturationPoint", "saturation_point", "power_law_fit", "PowerLawFit", "power_law_fit_with_errors", "saturation",
           "PLATEAU_SLOPE"]

PAPER_PREFACTOR = 1.47
"""the paper's prefactor: lambda_s^cap saturates at ~1.47 (Rn/R0)^(-1/3) (Eq. maximal_anisotropy)"""
PAPER_EXPONENT = -1.0 / 3.0


#: below this fraction of the initial slope d lambda_s^cap / d ln lambda_A the end of a branch is a plateau
PLATEAU_SLOPE = 0.05


class SaturationPoint(NamedTuple):
    value: float
    """the saturation value of lambda_s^cap (largest over the branch)"""
    area_stretch: float
    """lambda_A where it is reached"""
    dagger: float
    """lambda_A^dagger: where lambda_s^cap first reaches ``fraction`` of ``value``"""
    kind: str
    """'maximum' (inside the branch), 'plateau' (at the end, nearly flat there) or 'rising' (at the end, still rising)"""
    crossover: float = float("nan")
    """lambda_A^dagger as the crossover of the small-stretch law lambda_s^cap - 1 = c ln lambda_A with ``value``"""
    log_slope: float = float("nan")
    """c of the small-stretch law lambda_s^cap - 1 = c ln lambda_A"""


def saturation_point(area_stretch, lambda_s_cap, fraction: float = 0.95) -> SaturationPoint:
    """Saturation of lambda_s^cap along one branch (see the module docstring for the definitions).

    ``area_stretch`` and ``lambda_s_cap`` are values at the points of the branch in branch order
    (a branch dataset orders its points by increasing lambda_A); non-finite points are ignored.
    """
    area = np.asarray(area_stretch, dtype=float)
    cap = np.asarray(lambda_s_cap, dtype=float)
    if area.shape != cap.shape or area.ndim != 1:
        raise ValueError("area_stretch and lambda_s_cap must be 1-d arrays of the same length")
    keep = np.isfinite(area) & np.isfinite(cap)
    if not np.any(keep):
        return SaturationPoint(float("nan"), float("nan"), float("nan"), "none")
    area, cap = area[keep], cap[keep]
    peak = int(np.argmax(cap))
    value = float(np.max(cap))
    dagger = float(np.interp(fraction * value, cap[: peak + 1], area[: peak + 1]))
    log_area = np.log(area)
    rising = (area > 1.0) & (np.arange(len(area)) <= peak) & (cap - 1.0 <= 0.5 * (value - 1.0))
    slope = float(np.sum(log_area[rising] * (cap[rising] - 1.0)) / np.sum(log_area[rising] ** 2)) if np.any(rising) else float("nan")
    crossover = float(np.exp((value - 1.0) / slope)) if slope > 0 else float("nan")
    if peak < len(cap) - 1:
        kind = "maximum"
    else:
        end_slope = (cap[-1] - cap[-2]) / (log_area[-1] - log_area[-2]) if len(cap) >= 2 else float("nan")
        kind = "plateau" if np.isfinite(slope) and end_slope <= PLATEAU_SLOPE * slope else "rising"
    return SaturationPoint(value, float(area[peak]), dagger, kind, crossover, slope)


def power_law_fit(x, y) -> tuple[float, float]:
    """(C, beta) of the least-squares fit y = C x^beta in log-log coordinates."""
    exponent, log_prefactor = np.polyfit(np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float)), 1)
    return float(np.exp(log_prefactor)), float(exponent)


class PowerLawFit(NamedTuple):
    prefactor: float
    prefactor_error: float
    """standard error of C (from that of ln C)"""
    exponent: float
    exponent_error: float
    residual: float
    """rms of the relative residuals ln(y / (C x^beta))"""
    fixed_prefactor: float
    """C with the exponent fixed at the paper's -1/3"""
    fixed_prefactor_error: float


def power_law_fit_with_errors(x, y, fixed_exponent: float = PAPER_EXPONENT) -> PowerLawFit:
    """The fit y = C x^beta with the standard errors of C and beta (nan below three points)."""
    lx, ly = np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float))
    n = len(lx)
    nan = float("nan")
    if n < 2:
        return PowerLawFit(nan, nan, nan, nan, nan, nan, nan)
    design = np.vstack([lx, np.ones(n)]).T
    coeffs, *_ = np.linalg.lstsq(design, ly, rcond=None)
    residuals = ly - design @ coeffs
    prefactor, exponent = float(np.exp(coeffs[1])), float(coeffs[0])
    fixed = ly - fixed_exponent * lx
    fixed_prefactor = float(np.exp(np.mean(fixed)))
    if n < 3:
        return PowerLawFit(prefactor, nan, exponent, nan, 0.0, fixed_prefactor, nan)
    sigma2 = float(residuals @ residuals) / (n - 2)
    cov = sigma2 * np.linalg.inv(design.T @ design)
    return PowerLawFit(prefactor, prefactor * float(np.sqrt(cov[1, 1])), exponent, float(np.sqrt(cov[0, 0])),
                       float(np.sqrt(np.mean(residuals ** 2))), fixed_prefactor,
                       fixed_prefactor * float(np.std(fixed, ddof=1) / np.sqrt(n)))


def _curves(branches) -> dict:
    """{(alpha, rho): (area_stretch, lambda_s_cap)} from a sweep or an iterable of branch / anisotropy datasets."""
    import xarray as xr

    if isinstance(branches, xr.Dataset):
        if "area_stretch" in branches.dims and "lambda_s_cap" in branches:  # a sweep
            area = branches.area_stretch.values
            return {(float(a), float(r)): (area, branches.lambda_s_cap.sel(alpha=a, capillary_ratio=r).values)
                    for a in branches.alpha.values for r in branches.capillary_ratio.values}
        branches = [branches]
    found = {}
    for ds in branches:
        key = (float(ds.attrs["alpha"]), float(ds.attrs["capillary_ratio"]))
        cap = ds["lambda_s_cap"] if "lambda_s_cap" in ds else ds["rim_lambda_s"]
        area = ds.area_stretch.values
        inflation = area >= 1.0  # the inflation branch (a branch dataset is ordered by lambda_A)
        found[key] = (area[inflation], cap.values[inflation])
    return found


def saturation(branches, fraction: float = 0.95, rho_range=(0.0, 1.0)) -> xr.Dataset:
    """Saturation of lambda_s^cap per (alpha, rho) and its power-law fit across rho per alpha.

    ``branches``: a sweep dataset (:func:`analysis.sweep`; ``lambda_s_cap`` on the stretch values),
    or an iterable of branch datasets (``lambda_s_cap`` along ``point``) or of anisotropy datasets
    (:func:`analysis.anisotropy_dataset`, ``rim_lambda_s``), each with attributes ``alpha`` and
    ``capillary_ratio``.  Returns a dataset with dimensions ``alpha`` and ``capillary_ratio``
    (nan where no branch was given) and the fit along ``alpha`` over the rho in ``rho_range``
    (from at least two rho).  Definitions: the module docstring.
    """
    found = {key: saturation_point(area, cap, fraction) for key, (area, cap) in _curves(branches).items()}
    alphas = sorted({a for a, _ in found})
    rhos = sorted({r for _, r in found})
    shape = (len(alphas), len(rhos))
    fields = {name: np.full(shape, np.nan) for name in ("value", "area_stretch", "dagger", "crossover", "log_slope")}
    kind = np.full(shape, "none", dtype=object)
    for (alpha, rho), point in found.items():
        i, j = alphas.index(alpha), rhos.index(rho)
        for name in fields:
            fields[name][i, j] = getattr(point, name)
        kind[i, j] = point.kind
    rho_values = np.array(rhos)
    in_range = (rho_values >= rho_range[0]) & (rho_values <= rho_range[1])
    fits = []
    for i in range(len(alphas)):
        ok = np.isfinite(fields["value"][i]) & in_range
        fits.append(power_law_fit_with_errors(rho_values[ok], fields["value"][i][ok]) if np.count_nonzero(ok) >= 2
                    else PowerLawFit(*([np.nan] * 7)))
    fit = {name: np.array([getattr(f, name) for f in fits], dtype=float) for name in PowerLawFit._fields}
    dims = ("alpha", "capillary_ratio")
    import xarray as xr

    return xr.Dataset(
        {
            "lambda_s_cap_saturation": (dims, fields["value"], {"long_name": "saturation value of lambda_s^cap (largest over the branch)", "units": "1"}),
            "saturation_area_stretch": (dims, fields["area_stretch"], {"long_name": "lambda_A where lambda_s^cap is largest", "units": "1"}),
            "dagger_area_stretch": (dims, fields["dagger"], {"long_name": f"lambda_A^dagger: lambda_A where lambda_s^cap first reaches {fraction:g} of its saturation value", "units": "1"}),
            "dagger_crossover_area_stretch": (dims, fields["crossover"], {"long_name": "lambda_A^dagger as the crossover exp((saturation - 1)/c) of the small-stretch law lambda_s^cap - 1 = c ln lambda_A", "units": "1"}),
            "small_stretch_slope": (dims, fields["log_slope"], {"long_name": "c of lambda_s^cap - 1 = c ln lambda_A (least squares through the origin, points below half the rise)", "units": "1"}),
            "paper_dagger_area_stretch": (dims, fields["value"] ** 1.5, {"long_name": "the paper's lambda_A^dagger ~ (lambda_s^cap saturation)^(3/2)", "units": "1"}),
            "saturation_kind": (dims, kind, {"long_name": "'maximum' inside the branch, 'plateau' or 'rising' at its end"}),
            "fit_prefactor": ("alpha", fit["prefactor"], {"long_name": "C of the least-squares fit lambda_s^cap = C rho^beta over rho"}),
            "fit_prefactor_error": ("alpha", fit["prefactor_error"], {"long_name": "standard error of C"}),
            "fit_exponent": ("alpha", fit["exponent"], {"long_name": "beta of the least-squares fit lambda_s^cap = C rho^beta over rho"}),
            "fit_exponent_error": ("alpha", fit["exponent_error"], {"long_name": "standard error of beta"}),
            "fit_residual": ("alpha", fit["residual"], {"long_name": "rms relative residual of the fit"}),
            "fit_prefactor_fixed": ("alpha", fit["fixed_prefactor"], {"long_name": "C of lambda_s^cap = C rho^(-1/3) (exponent fixed at the paper's)"}),
            "fit_prefactor_fixed_error": ("alpha", fit["fixed_prefactor_error"], {"long_name": "standard error of the fixed-exponent C"}),
            "paper_saturation": ("capillary_ratio", PAPER_PREFACTOR * rho_values ** PAPER_EXPONENT, {"long_name": "paper Eq. maximal_anisotropy: 1.47 rho^(-1/3)"}),
        },
        coords={"alpha": ("alpha", np.array(alphas), {"long_name": "elastocapillary number"}),
                "capillary_ratio": ("capillary_ratio", rho_values, {"long_name": "Rn/R0"})},
        attrs={"saturation_fraction": fraction, "fit_rho_min": float(rho_range[0]), "fit_rho_max": float(rho_range[1])},
    )
