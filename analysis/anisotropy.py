"""Stretch anisotropy near the capillary (paper Sec. 4.2, Figs. anisotropy_area_stretch, decayDetails, Q).

All functions take profile variables over the undeformed arclength s0 (NumPy arrays, or the
``s0`` dimension of an xarray object) and return plain numbers; :func:`anisotropy_dataset`
applies them to every point of a branch dataset.  Leaf module (NumPy/xarray only; never
imports ``shells``).
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "mean_anisotropy",
    "stretch_spread",
    "rim_stretch",
    "decay_length",
    "anisotropy_parameter",
    "anisotropy_dataset",
]


def _trapezoid_mean(values, s0):
    return float(np.trapezoid(values, s0) / (s0[-1] - s0[0]))


def mean_anisotropy(lambda_s, lambda_phi, s0) -> float:
    """<lambda_s / lambda_phi> - 1, the mean over the undeformed contour (paper Fig. anisotropy a, b)."""
    return _trapezoid_mean(np.asarray(lambda_s) / np.asarray(lambda_phi), np.asarray(s0)) - 1.0


def stretch_spread(stretch, s0) -> float:
    """std_s of a stretch along the undeformed contour (paper Fig. anisotropy c, d)."""
    s0 = np.asarray(s0)
    mean = _trapezoid_mean(stretch, s0)
    return float(np.sqrt(_trapezoid_mean((np.asarray(stretch) - mean) ** 2, s0)))


def rim_stretch(lambda_s):
    """lambda_s^cap: the meridional stretch at the capillary (= max lambda_s/lambda_phi there, lambda_phi = 1).

    The capillary is the last value along s0 (the profile runs from the apex, s0 = 0, to the
    rim, s0 = L0): a float for one profile, an array for profiles stacked along leading axes.
    """
    cap = np.asarray(lambda_s, dtype=float)[..., -1]
    return float(cap) if cap.ndim == 0 else cap


def decay_length(lambda_s, lambda_phi, s0, points: int = 5) -> float:
    """s0*: decay length of the anisotropy a = lambda_s/lambda_phi - 1 away from the rim.

    The paper defines it from the logarithmic derivative of a at the capillary: with
    a ~ a_rim exp(-(L0 - s0)/s0*), s0* = 1 / (d ln|a| / ds0) at s0 = L0.  The derivative is the
    slope of a quadratic least-squares fit of ln|a| through the last ``points`` profile points,
    evaluated at the rim (use a profile grid graded towards the rim).  Returns nan where a does
    not keep one sign there (e.g. at lambda_A = 1, a = 0).
    """
    s0 = np.asarray(s0, dtype=float)
    a = np.asarray(lambda_s) / np.asarray(lambda_phi) - 1.0
    mask = np.zeros_like(s0, dtype=bool)
    mask[-points:] = True
    with np.errstate(divide="ignore", invalid="ignore"):
        log_a = np.log(np.abs(a[mask]))
    if not np.all(np.isfinite(log_a)) or np.any(np.sign(a[mask]) != np.sign(a[-1])):
        return float("nan")
    coeffs = np.polyfit(s0[mask] - s0[-1], log_a, 2)
    slope = coeffs[1]  # derivative at the rim
    return float(1.0 / slope) if slope > 0 else float("nan")


def anisotropy_parameter(decay, lambda_s_cap, area_stretch) -> float:
    """Q = s0* lambda_s^cap / (pi R0) lambda_A^(-1/2) (paper Eq. Q)."""
    return float(decay * lambda_s_cap / np.pi / np.sqrt(area_stretch))


def anisotropy_dataset(branch: xr.Dataset) -> xr.Dataset:
    """Anisotropy measures at every point of a branch dataset (dimension ``point``)."""
    import xarray as xr

    s0 = branch.s0.values
    out: dict[str, list] = {name: [] for name in ("mean_anisotropy", "std_lambda_s", "std_lambda_phi", "rim_lambda_s", "decay_length", "Q")}
    for i in range(branch.sizes["point"]):
        ls, lp = branch.lambda_s.values[i], branch.lambda_phi.values[i]
        decay = decay_length(ls, lp, s0)
        cap = rim_stretch(ls)
        out["mean_anisotropy"].append(mean_anisotropy(ls, lp, s0))
        out["std_lambda_s"].append(stretch_spread(ls, s0))
        out["std_lambda_phi"].append(stretch_spread(lp, s0))
        out["rim_lambda_s"].append(cap)
        out["decay_length"].append(decay)
        out["Q"].append(anisotropy_parameter(decay, cap, float(branch.area_stretch[i])))
    long_names = {
        "mean_anisotropy": "<lambda_s/lambda_phi> - 1 along the contour",
        "std_lambda_s": "std of lambda_s along the contour",
        "std_lambda_phi": "std of lambda_phi along the contour",
        "rim_lambda_s": "lambda_s at the capillary (lambda_s^cap)",
        "decay_length": "s0*, decay length of lambda_s/lambda_phi - 1 at the capillary (units R0)",
        "Q": "anisotropy parameter Q = s0* lambda_s^cap / (pi R0 sqrt(lambda_A))",
    }
    ds = xr.Dataset(
        {k: ("point", np.array(v), {"long_name": long_names[k]}) for k, v in out.items()},
        coords={"area_stretch": branch.area_stretch},
    )
    ds.attrs.update({k: branch.attrs[k] for k in ("model", "alpha", "capillary_ratio") if k in branch.attrs})
    return ds
