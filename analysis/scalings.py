"""Scalings of the anisotropy zone across branches: the saturation of lambda_s^cap (paper Sec. 4.2).

Leaf module (NumPy/xarray only; never imports ``shells``).  The paper finds that the
meridional stretch at the capillary, lambda_s^cap, first increases upon inflation and
saturates beyond an area stretch lambda_A^dagger, at ~1.47 (Rn/R0)^(-1/3) for alpha > 1
(Eq. maximal_anisotropy), with lambda_A^dagger ~ (lambda_s^cap)^(3/2).

What is computed here (the definitions used by the figures and benchmarks/paper_claims.py):

- the *saturation value* is the largest lambda_s^cap over the traced branch.  It is a true
  maximum when it lies inside the branch (lambda_s^cap then decreases slowly: rho <= 0.5),
  else the value at the end of the branch (still rising there: rho = 0.9); ``kind`` says which;
- lambda_A^dagger is the lambda_A at which lambda_s^cap first reaches ``fraction`` (95 %) of
  that value, by linear interpolation on the points up to the maximum (which must rise
  monotonically there);
- the power law C rho^beta is a least-squares line in log-log coordinates.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["SaturationPoint", "saturation_point", "power_law_fit", "saturation"]

PAPER_PREFACTOR = 1.47
"""the paper's prefactor: lambda_s^cap saturates at ~1.47 (Rn/R0)^(-1/3) (Eq. maximal_anisotropy)"""
PAPER_EXPONENT = -1.0 / 3.0


class SaturationPoint(NamedTuple):
    value: float
    """the saturation value of lambda_s^cap (largest over the branch)"""
    area_stretch: float
    """lambda_A where it is reached"""
    dagger: float
    """lambda_A^dagger: where lambda_s^cap first reaches ``fraction`` of ``value``"""
    kind: str
    """'maximum' (inside the branch) or 'end' (at the last point: still rising there)"""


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
    return SaturationPoint(value, float(area[peak]), dagger, "maximum" if peak < len(cap) - 1 else "end")


def power_law_fit(x, y) -> tuple[float, float]:
    """(C, beta) of the least-squares fit y = C x^beta in log-log coordinates."""
    exponent, log_prefactor = np.polyfit(np.log(np.asarray(x, dtype=float)), np.log(np.asarray(y, dtype=float)), 1)
    return float(np.exp(log_prefactor)), float(exponent)


def saturation(anisotropy, fraction: float = 0.95) -> xr.Dataset:
    """Saturation of lambda_s^cap per (alpha, rho) and its power-law fit across rho per alpha.

    ``anisotropy``: an iterable of anisotropy datasets (:func:`analysis.anisotropy_dataset` of
    branch datasets; variable ``rim_lambda_s`` along ``point``, attributes ``alpha`` and
    ``capillary_ratio``).  Returns a dataset with dimensions ``alpha`` and ``capillary_ratio``
    (nan where no branch was given) and the fit along ``alpha`` (from at least two rho).
    """
    import xarray as xr

    found = {}
    for an in anisotropy:
        key = (float(an.attrs["alpha"]), float(an.attrs["capillary_ratio"]))
        found[key] = saturation_point(an.area_stretch.values, an.rim_lambda_s.values, fraction)
    alphas = sorted({a for a, _ in found})
    rhos = sorted({r for _, r in found})
    shape = (len(alphas), len(rhos))
    fields = {name: np.full(shape, np.nan) for name in ("value", "area_stretch", "dagger")}
    kind = np.full(shape, "none", dtype=object)
    for (alpha, rho), point in found.items():
        i, j = alphas.index(alpha), rhos.index(rho)
        for name in fields:
            fields[name][i, j] = getattr(point, name)
        kind[i, j] = point.kind
    prefactor, exponent = np.full(len(alphas), np.nan), np.full(len(alphas), np.nan)
    for i in range(len(alphas)):
        ok = np.isfinite(fields["value"][i])
        if np.count_nonzero(ok) >= 2:
            prefactor[i], exponent[i] = power_law_fit(np.array(rhos)[ok], fields["value"][i][ok])
    dims = ("alpha", "capillary_ratio")
    rho_values = np.array(rhos)
    return xr.Dataset(
        {
            "lambda_s_cap_saturation": (dims, fields["value"], {"long_name": "saturation value of lambda_s^cap (largest over the branch)", "units": "1"}),
            "saturation_area_stretch": (dims, fields["area_stretch"], {"long_name": "lambda_A where lambda_s^cap is largest", "units": "1"}),
            "dagger_area_stretch": (dims, fields["dagger"], {"long_name": f"lambda_A^dagger: lambda_A where lambda_s^cap first reaches {fraction:g} of its saturation value", "units": "1"}),
            "saturation_kind": (dims, kind, {"long_name": "'maximum' inside the branch or 'end' of the branch (still rising)"}),
            "fit_prefactor": ("alpha", prefactor, {"long_name": "C of the least-squares fit lambda_s^cap = C rho^beta over rho"}),
            "fit_exponent": ("alpha", exponent, {"long_name": "beta of the least-squares fit lambda_s^cap = C rho^beta over rho"}),
            "paper_saturation": ("capillary_ratio", PAPER_PREFACTOR * rho_values ** PAPER_EXPONENT, {"long_name": "paper Eq. maximal_anisotropy: 1.47 rho^(-1/3)"}),
        },
        coords={"alpha": ("alpha", np.array(alphas), {"long_name": "elastocapillary number"}),
                "capillary_ratio": ("capillary_ratio", rho_values, {"long_name": "Rn/R0"})},
        attrs={"saturation_fraction": fraction},
    )
