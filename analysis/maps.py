"""Maps over (Rn/R0, lambda_A) from sweeps: the anisotropy parameter Q (paper Fig. 9d) and the
sphere-theory error (paper Fig. 10), beside the paper's closed forms.

Leaf module (NumPy/xarray only; never imports ``shells``).  The input is a sweep dataset
(:func:`analysis.sweep`: dimensions ``alpha``, ``capillary_ratio``, ``area_stretch``), whose
values are full solutions of the shape equations *at* the grid points (no interpolation).

The paper's closed forms (Sec. 4.2), with lambda_c = 1.47 rho^(-1/3) the saturation value of
lambda_s^cap (Eq. maximal_anisotropy) and lambda_A^dagger = lambda_c^(3/2):

* Eq. Q:              Q ~ s0* lambda_s^cap / (pi R0 sqrt(lambda_A))                  (``Q_estimate``)
* Eq. QLargeLambda:   Q = (1.47 / (2 pi)) rho^(2/3) / sqrt(lambda_A), lambda_A > lambda_A^dagger
  (Eq. Q with s0* = rho/2 and lambda_s^cap = lambda_c)
* Eq. anisotropyQuantifier:
                      Q = rho (lambda_c - 1) / (3 pi ln lambda_c) ln(lambda_A) / sqrt(lambda_A),
  1 < lambda_A < lambda_A^dagger: Eq. Q with s0* = rho/2 and the *anisotropy*
  lambda_s^cap - 1 = (lambda_c - 1) ln(lambda_A) / ln(lambda_A^dagger) in place of lambda_s^cap;
* the map of Fig. 9(d) joins the two "with a smooth interpolating function" (not given): here
  a logistic blend in ln(lambda_A) centred at lambda_A^dagger (:data:`BLEND_WIDTH`).

At lambda_A^dagger the two regime formulas differ by the factor (lambda_c - 1)/lambda_c
(0.34 at rho = 0.9 to 0.75 at rho = 0.05): the small-stretch formula uses lambda_s^cap - 1 where
Eq. Q and the large-stretch formula use lambda_s^cap (docs/errata.md).  ``paper_q_small_consistent``
is the same derivation with lambda_s^cap itself, continuous at lambda_A^dagger.
"""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from .scalings import PAPER_EXPONENT, PAPER_PREFACTOR

if TYPE_CHECKING:
    import xarray as xr

__all__ = [
    "BLEND_WIDTH",
    "paper_saturation",
    "paper_dagger",
    "paper_q_large",
    "paper_q_small",
    "paper_q_small_consistent",
    "paper_q_interpolated",
    "q_map",
    "sphere_error_map",
    "map_data",
    "MAP_QUANTITIES",
]

#: width in ln(lambda_A) of the logistic blend of the two regime formulas (our choice; the paper gives none)
BLEND_WIDTH = 0.2


def paper_saturation(rho):
    """lambda_c = 1.47 rho^(-1/3), the saturation value of lambda_s^cap (paper Eq. maximal_anisotropy)."""
    return PAPER_PREFACTOR * np.asarray(rho, dtype=float) ** PAPER_EXPONENT


def paper_dagger(rho):
    """lambda_A^dagger ~ lambda_c^(3/2) (paper, after Eq. maximal_anisotropy)."""
    return paper_saturation(rho) ** 1.5


def paper_q_large(rho, area_stretch):
    """Paper Eq. QLargeLambda: Q = (1.47/(2 pi)) rho^(2/3) lambda_A^(-1/2) (lambda_A > lambda_A^dagger)."""
    rho, area = np.asarray(rho, dtype=float), np.asarray(area_stretch, dtype=float)
    return PAPER_PREFACTOR / (2 * np.pi) * rho ** (2.0 / 3.0) / np.sqrt(area)


def paper_q_small(rho, area_stretch):
    """Paper Eq. anisotropyQuantifier: rho (lambda_c - 1)/(3 pi ln lambda_c) ln(lambda_A)/sqrt(lambda_A)."""
    rho, area = np.asarray(rho, dtype=float), np.asarray(area_stretch, dtype=float)
    cap = paper_saturation(rho)
    return rho * (cap - 1.0) / (3 * np.pi * np.log(cap)) * np.log(area) / np.sqrt(area)


def paper_q_small_consistent(rho, area_stretch):
    """The small-stretch regime derived as the paper does but with lambda_s^cap itself in Eq. Q.

    s0* = rho/2 and lambda_s^cap = 1 + (lambda_c - 1) ln(lambda_A)/ln(lambda_A^dagger):
    Q = rho (1 + (lambda_c - 1) ln(lambda_A) / (1.5 ln lambda_c)) / (2 pi sqrt(lambda_A)),
    equal to Eq. QLargeLambda at lambda_A^dagger.
    """
    rho, area = np.asarray(rho, dtype=float), np.asarray(area_stretch, dtype=float)
    cap = paper_saturation(rho)
    return rho * (1.0 + (cap - 1.0) * np.log(area) / (1.5 * np.log(cap))) / (2 * np.pi * np.sqrt(area))


def _blend(rho, area, small, large, width):
    weight = 1.0 / (1.0 + np.exp(-(np.log(area) - np.log(paper_dagger(rho))) / width))
    return (1.0 - weight) * small + weight * large


def paper_q_interpolated(rho, area_stretch, width: float = BLEND_WIDTH, consistent: bool = False):
    """The two regime formulas joined by a logistic blend in ln(lambda_A) centred at lambda_A^dagger.

    ``consistent=True`` blends :func:`paper_q_small_consistent` instead of Eq. anisotropyQuantifier.
    """
    rho, area = np.broadcast_arrays(np.asarray(rho, dtype=float), np.asarray(area_stretch, dtype=float))
    small = (paper_q_small_consistent if consistent else paper_q_small)(rho, area)
    return _blend(rho, area, small, paper_q_large(rho, area), width)


def _select_alpha(sweep: xr.Dataset, alpha):
    if "alpha" not in sweep.dims:
        return sweep
    if alpha is None:
        if sweep.sizes["alpha"] != 1:
            listed = ", ".join(f"{a:g}" for a in sweep.alpha.values)
            raise ValueError(f"the sweep has several alpha ({listed}): choose one (alpha=..., droploon map --alpha)")
        return sweep.isel(alpha=0)
    return sweep.sel(alpha=float(alpha))


def q_map(sweep: xr.Dataset, alpha=None) -> xr.Dataset:
    """The Q map of one alpha over (capillary_ratio, area_stretch) with the paper's closed forms beside it.

    Variables: ``Q`` and ``Q_estimate`` (full solutions at the grid points, and their errors),
    ``Q_excess`` = s0* (lambda_s^cap - 1) / L (Eq. Q with the anisotropy in place of
    lambda_s^cap, as the paper's small-stretch formula has it), ``paper_q_small``,
    ``paper_q_large``, ``paper_q_interpolated``, ``paper_q_small_consistent``,
    ``paper_q_interpolated_consistent``, ``paper_dagger_area_stretch`` (along capillary_ratio).
    nan where the sweep has no solution.
    """
    import xarray as xr

    ds = _select_alpha(sweep, alpha)
    rho, area = xr.broadcast(ds.capillary_ratio, ds.area_stretch)
    rho_v, area_v = rho.values, area.values
    dims = rho.dims
    out = {
        "Q": ds.Q, "Q_error": ds.Q_error, "Q_estimate": ds.Q_estimate, "Q_estimate_error": ds.Q_estimate_error,
        "Q_excess": (ds.s0_star * (ds.lambda_s_cap - 1.0) / ds.contour_length).assign_attrs(
            long_name="s0* (lambda_s^cap - 1) / L: Eq. Q with the anisotropy lambda_s^cap - 1 in place of lambda_s^cap", units="1"),
        "paper_q_small": (dims, paper_q_small(rho_v, area_v), {"long_name": "paper Eq. anisotropyQuantifier (lambda_A < lambda_A^dagger)", "units": "1"}),
        "paper_q_large": (dims, paper_q_large(rho_v, area_v), {"long_name": "paper Eq. QLargeLambda (lambda_A > lambda_A^dagger)", "units": "1"}),
        "paper_q_interpolated": (dims, paper_q_interpolated(rho_v, area_v), {
            "long_name": f"the two regime formulas blended logistically in ln(lambda_A) at lambda_A^dagger (width {BLEND_WIDTH})", "units": "1"}),
        "paper_q_small_consistent": (dims, paper_q_small_consistent(rho_v, area_v), {
            "long_name": "small-stretch regime with lambda_s^cap (not lambda_s^cap - 1) in Eq. Q", "units": "1"}),
        "paper_q_interpolated_consistent": (dims, paper_q_interpolated(rho_v, area_v, consistent=True), {
            "long_name": "consistent small-stretch regime blended with Eq. QLargeLambda", "units": "1"}),
        "paper_dagger_area_stretch": ("capillary_ratio", paper_dagger(ds.capillary_ratio.values), {
            "long_name": "paper lambda_A^dagger = (1.47 rho^(-1/3))^(3/2)", "units": "1"}),
    }
    attrs = {k: v for k, v in sweep.attrs.items() if k in ("model", "package_version")}
    if "alpha" in ds.coords:
        attrs["alpha"] = float(ds.alpha)
    attrs["blend_width"] = BLEND_WIDTH
    return xr.Dataset(out, attrs=attrs).drop_vars("alpha", errors="ignore")


def sphere_error_map(sweep: xr.Dataset) -> xr.Dataset:
    """|1 - DeltaP_S/DeltaP| of the sphere law (paper Eq. ErrorHeatMap) at the grid points of a sweep.

    DeltaP from the shape equations at each (alpha, rho, lambda_A) (exact points of the traced
    branch), DeltaP_S the sphere formula (Table 1).  Masked (nan) below each branch's own
    critical stretch (``critical_area_stretch``, where DeltaP -> 0) and wherever the branch has
    no solution.  ``sector_error`` = |1 - f| (Eq. ErrorHeatMapSpherical) from the spherical-sector
    relation, alpha-independent, defined above the flat-disc stretch.
    """
    import xarray as xr

    error = np.abs(1.0 - sweep.sphere_pressure / sweep.pressure)
    below = sweep.area_stretch <= sweep.critical_area_stretch
    error = error.where(~below)
    sector = np.abs(1.0 - sweep.sphere_pressure / sweep.sector_pressure)
    if "alpha" in sector.dims:
        sector = sector.isel(alpha=0, drop=True)
    return xr.Dataset(
        {"sphere_error": error.assign_attrs(long_name="|1 - DeltaP_S/DeltaP|: sphere law vs shape equations at the exact points", units="1"),
         "sector_error": sector.assign_attrs(long_name="|1 - f| of the spherical-sector correction (Eq. ErrorHeatMapSpherical)", units="1"),
         "critical_area_stretch": sweep.critical_area_stretch},
        attrs={k: v for k, v in sweep.attrs.items() if k in ("model", "package_version")},
    )


#: quantities ``droploon map`` draws: name -> how to get the map of one alpha from a sweep
MAP_QUANTITIES = ("Q", "Q_estimate", "sphere_error", "s0_star", "lambda_s_cap", "anisotropy_mean", "lambda_s_std",
                  "lambda_phi_std", "exponential_misfit", "pressure")


def map_data(sweep: xr.Dataset, quantity: str, alpha=None) -> xr.Dataset:
    """The data of a map of ``quantity`` over (capillary_ratio, area_stretch) for one alpha.

    ``Q``/``Q_estimate``: :func:`q_map`; ``sphere_error``: :func:`sphere_error_map`; any other
    variable of the sweep along the three dimensions: that variable (and its error).
    """
    if quantity in ("Q", "Q_estimate"):
        data = q_map(sweep, alpha)
    elif quantity == "sphere_error" or (quantity in sweep and sweep[quantity].ndim == 3):
        if quantity == "sphere_error":
            full = sphere_error_map(sweep)
            ds = _select_alpha(full[["sphere_error", "critical_area_stretch"]], alpha).assign(sector_error=full.sector_error)
        else:
            ds = _select_alpha(sweep, alpha)
            ds = ds[[quantity] + ([f"{quantity}_error"] if f"{quantity}_error" in ds else [])]
        data = ds.drop_vars("alpha", errors="ignore")
        data.attrs = {k: v for k, v in sweep.attrs.items() if k in ("model", "package_version")}
        if "alpha" in ds.coords:
            data.attrs["alpha"] = float(ds.alpha)
    else:
        raise ValueError(f"unknown map quantity {quantity!r}; choose from {MAP_QUANTITIES} or a variable of the sweep")
    data.attrs["quantity"] = quantity
    return data
