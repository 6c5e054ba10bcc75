"""Stretch anisotropy near the capillary (paper Sec. 4.2, Figs. anisotropy_area_stretch, decayDetails, Q).

Leaf module (NumPy/xarray only; never imports ``shells``).  Two parts:

*The measures of a solution* (:data:`MEASURES`): their definitions, long names and units, the
formulas that combine them (:func:`zone_parameter` Q, :func:`anisotropy_parameter` Q_estimate,
:func:`exponential_misfit`) and :func:`measures_dataset`.  The numbers themselves are computed
from the solution by the solver layer -- the integrals by the collocation quadrature of the
declared shape model (``shells.model``), the rim values from the shape equations at the rim
(``shells.measures``) -- and recorded with every branch point; ``analysis.measures(solution)``
returns them for one equilibrium.  With a = lambda_s/lambda_phi - 1 (the stretch anisotropy)
and L0 = pi - arcsin(Rn/R0) the undeformed meridian length:

======================  =====  ==================================================================
lambda_s_cap            1      lambda_s^cap = lambda_s(L0), the law inverted for the rim tension at
                               lambda_phi = 1 (= max lambda_s/lambda_phi, paper Eq. maximal_anisotropy)
anisotropy_rim_slope    1/R0   a' = da/ds0 at s0 = L0, from the shape equations (Eqs. shape_eqn_taus,
                               shape_eqn_rz) and the law's partial derivatives
s0_star                 R0     s0* = a / a' at s0 = L0: the decay length of a ~ a(L0) exp(-(L0 - s0)/s0*)
                               from its logarithmic derivative at the capillary (paper Fig. decayDetails);
                               at lambda_A = 1 (a = 0) its limit, the ratio of the derivatives along
                               the branch
anisotropy_mean         1      (1/L0) int_0^L0 (lambda_s/lambda_phi - 1) ds0
lambda_s_std            1      sqrt((1/L0) int (lambda_s - <lambda_s>)^2 ds0), <.> the mean over s0
lambda_phi_std          1      the same for lambda_phi
contour_length          R0     L = int_0^L0 lambda_s ds0, the deformed meridian length
Q                       1      s*/L with s* = s0* lambda_s^cap (paper Eq. Q, first form)
Q_estimate              1      s0* lambda_s^cap / (pi R0 sqrt(lambda_A)) (paper Eq. Q with L ~ pi R0 sqrt(lambda_A))
exponential_misfit      1      max |a - a(L0) exp(-(L0 - s0)/s0*)| / |a(L0)| over L0 - 2 s0* <= s0 <= L0:
                               0 if a decays exactly exponentially near the rim
======================  =====  ==================================================================

Each has an error estimate ``<name>_error`` = |q(N) - q(2N)|, the difference to the solution on
the mesh with every interval halved (as for the pressure).  For a global law (Gibbs: an
isotropic fluid interface) the measures are those of the isotropic gauge: a = 0 identically,
lambda_s^cap = 1, a' = 0, and s0*, Q, Q_estimate and the misfit are undefined (nan).

*Profile functions* (:func:`mean_anisotropy`, :func:`stretch_spread`, :func:`rim_stretch`,
:func:`decay_length`, :func:`anisotropy_dataset`) take profile variables over s0 (NumPy arrays
or the ``s0`` dimension of an xarray object) and return plain numbers.  They are for profiles
of other origin (measured, or another solver): trapezoid means converge as O(h^2) in the
profile grid (5e-4 relative on the 201-point branch grid) and the quadratic fit of ln|a| for
s0* as O(h^2) in the spacing of the last points (0.1-11 % off at alpha = 10).  On branch
datasets :func:`anisotropy_dataset` uses the recorded measures when the branch has them.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "MEASURES",
    "measure_attrs",
    "error_attrs",
    "zone_parameter",
    "exponential_misfit",
    "measures_dataset",
    "MISFIT_WINDOW",
    "mean_anisotropy",
    "stretch_spread",
    "rim_stretch",
    "decay_length",
    "anisotropy_parameter",
    "anisotropy_dataset",
]


#: name -> (long name, units) of the measures of a solution (see the module docstring)
MEASURES = {
    "lambda_s_cap": ("meridional stretch at the capillary lambda_s^cap = lambda_s(s0 = L0), lambda_phi = 1 there", "1"),
    "anisotropy_rim_slope": ("a' = d(lambda_s/lambda_phi)/ds0 at the rim, from the shape equations", "1/R0"),
    "s0_star": ("decay length s0* = a/a' of the anisotropy a = lambda_s/lambda_phi - 1 at the rim (undeformed arclength)", "R0"),
    "anisotropy_mean": ("mean stretch anisotropy (1/L0) int_0^L0 (lambda_s/lambda_phi - 1) ds0", "1"),
    "lambda_s_std": ("standard deviation of lambda_s over s0 in [0, L0] (uniform weight)", "1"),
    "lambda_phi_std": ("standard deviation of lambda_phi over s0 in [0, L0] (uniform weight)", "1"),
    "contour_length": ("deformed meridian length L from the apex to the rim", "R0"),
    "Q": ("anisotropy parameter Q = s0* lambda_s^cap / L (paper Eq. Q, s*/L)", "1"),
    "Q_estimate": ("paper Eq. Q: s0* lambda_s^cap / (pi R0 sqrt(lambda_A))", "1"),
    "exponential_misfit": ("max |a - a(L0) exp(-(L0 - s0)/s0*)| / |a(L0)| over L0 - 2 s0* <= s0 <= L0 (0: exactly exponential)", "1"),
}
#: the misfit window near the rim in units of s0*
MISFIT_WINDOW = 2.0


def measure_attrs(name: str) -> dict:
    """The attributes (long_name, units) of a measure."""
    long_name, units = MEASURES[name]
    return {"long_name": long_name, "units": units}


def error_attrs(name: str) -> dict:
    """The attributes of the error estimate ``<name>_error`` of a measure."""
    return {"long_name": f"error estimate of {name}: |q(N) - q(2N)| on the mesh with every interval halved",
            "units": MEASURES[name][1]}


def zone_parameter(s0_star, lambda_s_cap, contour_length):
    """Q = s*/L with s* = s0* lambda_s^cap (ds/ds0 = lambda_s at the rim; paper Eq. Q, first form)."""
    return np.asarray(s0_star) * np.asarray(lambda_s_cap) / np.asarray(contour_length)


def exponential_misfit(s0, anisotropy, rim_s0: float, s0_star: float, rim_anisotropy: float) -> float:
    """max |a - a_rim exp(-(rim_s0 - s0)/s0*)| / |a_rim| over the given points (0 for an exact exponential).

    ``s0``, ``anisotropy``: a = lambda_s/lambda_phi - 1 at points of the window near the rim
    (e.g. ``rim_s0 - MISFIT_WINDOW s0* <= s0 <= rim_s0``).  nan when s0* is not positive and finite
    or a_rim = 0.
    """
    if not (np.isfinite(s0_star) and s0_star > 0 and np.isfinite(rim_anisotropy) and rim_anisotropy != 0):
        return float("nan")
    s0 = np.asarray(s0, dtype=float)
    model = rim_anisotropy * np.exp(-(rim_s0 - s0) / s0_star)
    return float(np.max(np.abs(np.asarray(anisotropy) - model)) / abs(rim_anisotropy))


def measures_dataset(values, extra=None, attrs=None) -> xr.Dataset:
    """A Dataset of scalars from recorded values: every measure of :data:`MEASURES` and its ``_error``.

    ``values`` maps names to numbers (missing measures are nan); ``extra`` maps further names to
    (value, attrs) pairs (pressure, area stretch, ...).
    """
    import xarray as xr

    data = {}
    for name in MEASURES:
        data[name] = ((), float(values.get(name, np.nan)), measure_attrs(name))
        data[f"{name}_error"] = ((), float(values.get(f"{name}_error", np.nan)), error_attrs(name))
    for name, (value, meta) in (extra or {}).items():
        data[name] = ((), value, dict(meta))
    return xr.Dataset(data, attrs=dict(attrs or {}))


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


#: the names of :func:`anisotropy_dataset` and the recorded measures they are taken from
RECORDED = {"mean_anisotropy": "anisotropy_mean", "std_lambda_s": "lambda_s_std", "std_lambda_phi": "lambda_phi_std",
            "rim_lambda_s": "lambda_s_cap", "decay_length": "s0_star", "Q": "Q_estimate"}


def anisotropy_dataset(branch: xr.Dataset) -> xr.Dataset:
    """Anisotropy measures at every point of a branch dataset (dimension ``point``).

    A traced branch records the measures computed from each solution (:data:`MEASURES`); they
    are used when present (attribute ``source = 'recorded'``).  Otherwise (a branch of other
    origin) they are computed from the profiles by the profile functions of this module
    (``source = 'profiles'``; trapezoid means, O(h^2) in the profile grid).
    """
    import xarray as xr

    if all(name in branch for name in RECORDED.values()):
        ds = xr.Dataset({k: ("point", branch[v].values, {"long_name": MEASURES[v][0], "units": MEASURES[v][1]}) for k, v in RECORDED.items()},
                        coords={"area_stretch": branch.area_stretch})
        ds.attrs.update({k: branch.attrs[k] for k in ("model", "alpha", "capillary_ratio") if k in branch.attrs}, source="recorded")
        return ds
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
    ds.attrs.update({k: branch.attrs[k] for k in ("model", "alpha", "capillary_ratio") if k in branch.attrs}, source="profiles")
    return ds
