"""The dataset of a fit: data, fitted pressures, residuals, the three models at the fitted parameters.

``fit_dataset(result)`` is what ``droploon fit`` writes as netCDF and what
:func:`figures.elastometry.draw_fit` draws.  How good the cheap models are, twice:

* at the data points: ``sphere_error`` and ``sector_error`` are |DeltaP_model / DeltaP_full - 1|
  at every measured control (volume) for the fitted parameters;
* the *validity map* (:func:`validity_map`, variables ``map_sphere_error``,
  ``map_sector_error`` over ``map_capillary_ratio`` x ``map_area_stretch``): the same errors at
  equal lambda_A on a small grid of rho around the fitted Rn/R0 and lambda_A across the data's
  range, for the fitted law (alpha), so that one sees how far from the cheap models' range of
  validity the data lie and how that changes with the capillary.

With a density difference, the Bond number of every point, Bo_i = Delta rho g R_i^2 / gamma0 with
R_i the point's current radius (:func:`point_bond_numbers`).
"""
from __future__ import annotations

import csv
import math
import pathlib
from typing import Any, Optional

import numpy as np

from .fitting import FitResult

__all__ = ["fit_dataset", "write_results_csv", "write_residuals_csv", "bond_number", "point_bond_numbers",
           "validity_map", "BOND_LIMIT"]

#: above this Bond number the hydrostatic pressure change over the drop (~Bo of the Laplace
#: pressure) is no longer negligible against a measurement at the 1 % level
BOND_LIMIT = 0.01


def bond_number(density_difference: float, gamma0: float, r0: float, gravity: float = 9.81) -> float:
    """Bo = Delta rho g R0^2 / gamma0 (kg/m^3, N/m, m): hydrostatic over capillary pressure."""
    return density_difference * gravity * r0 ** 2 / gamma0


def point_bond_numbers(result: FitResult, density_difference: float, gravity: float = 9.81) -> np.ndarray:
    """Bo_i = Delta rho g R_i^2 / gamma0 at every point used, R_i the point's current radius (m).

    R_i is the radius of the sphere through the rim and the apex at the point's area stretch in
    the fitted model (``result.area_stretch``): the apex radius of curvature of the spherical
    cap, and its equatorial radius once the drop is past the hemisphere; R0 times
    ``shells.analytic.sector_radius(rho, lambda_A)`` (for the sphere model the whole sphere,
    R0 sqrt(lambda_A)).  It grows with the inflation: a drop can start below the gravity limit
    and end above it.
    """
    from shells import analytic

    r0 = result.values["R0"]
    stretch = np.asarray(result.area_stretch, dtype=float)
    if result.method == "sphere":
        radius = r0 * np.sqrt(stretch)
    else:
        rho = result.rn / r0
        radius = r0 * np.asarray(analytic.sector_radius(rho, np.maximum(stretch, analytic.flat_disc_area_stretch(rho)
                                                                          * (1 + 1e-12))), dtype=float)
    return density_difference * gravity * radius ** 2 / result.values["gamma0"]


def validity_map(result: FitResult, rhos: int = 5, stretches: int = 12) -> Any:
    """|DeltaP_sphere/DeltaP_full - 1| and |DeltaP_sector/DeltaP_full - 1| over (rho, lambda_A), at equal lambda_A.

    For the fitted law (alpha = K/gamma0 and the law's own parameters) on a small grid: ``rhos``
    capillary ratios from rho_fit/2 to 1.5 rho_fit (within (0.02, 0.95), rho_fit = Rn/R0
    included) and ``stretches`` area stretches across the range of the data's lambda_A.  The
    full model is solved along each rho's branch, from lambda_A = 1 outwards, each point
    warm-started from the previous one (no cold solves); points beyond the critical stretch or
    where the branch is lost are nan.  Returns an xarray.Dataset (dims ``map_capillary_ratio``,
    ``map_area_stretch``) with ``map_pressure_full`` (DeltaP_hat), ``map_sphere_error``,
    ``map_sector_error``, and the data's (rho, lambda_A) as attributes.
    """
    import xarray as xr

    import shells
    from shells import analytic

    from .models import make_law

    law = make_law(result.model, result.values["K"] / result.values["gamma0"], result.law_parameters)
    rho_fit = result.rn / result.values["R0"]
    lo_rho, hi_rho = max(0.02, 0.5 * rho_fit), min(0.95, 1.5 * rho_fit)
    grid_rho = np.unique(np.concatenate([np.linspace(lo_rho, hi_rho, max(rhos - 1, 1)), [rho_fit]]))
    lam = np.asarray(result.area_stretch, dtype=float)
    lam = lam[np.isfinite(lam)]
    lo, hi = (float(np.min(lam)), float(np.max(lam))) if lam.size else (1.0, 2.0)
    grid_lam = np.geomspace(lo, hi, stretches)
    full = np.full((grid_rho.size, grid_lam.size), np.nan)
    for a, rho in enumerate(grid_rho):
        scene = shells.Scene(law, capillary_ratio=float(rho))
        up = [k for k in range(grid_lam.size) if grid_lam[k] >= 1.0]
        down = [k for k in range(grid_lam.size - 1, -1, -1) if grid_lam[k] < 1.0]
        for side in (up, down):  # the branch through the reference state, both ways
            previous = None
            for k in side:
                try:
                    sol = shells.solve(scene, area_stretch=float(grid_lam[k]), initial=previous, raise_on_failure=False)
                except ValueError:  # below the flat disc of this capillary
                    break
                if not sol.converged:
                    break  # the branch ends (critical stretch) or is lost: nan beyond
                full[a, k] = sol.pressure
                previous = sol
    sphere = np.asarray(analytic.sphere_pressure(law, grid_lam), dtype=float)[None, :]
    flat = np.asarray(analytic.flat_disc_area_stretch(grid_rho), dtype=float)[:, None]
    with np.errstate(invalid="ignore", divide="ignore"):
        sector = np.where(grid_lam[None, :] > flat,
                          np.asarray(analytic.sector_pressure(law, grid_rho[:, None],
                                                              np.maximum(grid_lam[None, :], flat * (1 + 1e-12)))), np.nan)
        sphere_error = np.abs(sphere / full - 1.0)
        sector_error = np.abs(sector / full - 1.0)
    dims = ("map_capillary_ratio", "map_area_stretch")
    return xr.Dataset(
        {"map_pressure_full": (dims, full, {"long_name": "DeltaP_hat of the shape equations", "units": "1"}),
         "map_sphere_error": (dims, sphere_error, {"long_name": "|DeltaP_sphere/DeltaP_full - 1| at equal lambda_A "
                                                               "(fitted law)", "units": "1"}),
         "map_sector_error": (dims, sector_error, {"long_name": "|DeltaP_sector/DeltaP_full - 1| at equal lambda_A "
                                                               "(fitted law)", "units": "1"})},
        coords={"map_capillary_ratio": ("map_capillary_ratio", grid_rho, {"long_name": "Rn/R0", "units": "1"}),
                "map_area_stretch": ("map_area_stretch", grid_lam, {"long_name": "lambda_A = A/A0", "units": "1"})},
        attrs={"map_fitted_capillary_ratio": rho_fit, "map_alpha": law.alpha,
               "map_data_area_stretch_min": lo, "map_data_area_stretch_max": hi},
    )


def _models_at(result: FitResult, control) -> dict:
    out = {}
    for method in ("sphere", "sector", "full"):
        try:
            out[method] = result.predict(control, method)
        except Exception:  # e.g. a point outside the range of the full model
            out[method] = np.full(np.shape(control), np.nan)
    return out


def fit_dataset(result: FitResult, curve_points: int = 60, density_difference: Optional[float] = None,
                validity: bool = True):
    """xarray.Dataset of a fit (SI units in the ``units`` attributes), with the validity map unless ``validity`` is False."""
    import xarray as xr

    data = result.data
    control_unit = data.control_unit
    at_points = _models_at(result, data.control)
    lo, hi = float(np.min(data.control)), float(np.max(data.control))
    curve = np.linspace(lo, hi, curve_points)
    curves = _models_at(result, curve)
    full = at_points["full"]
    ds = xr.Dataset(
        {
            "control": ("point", data.control, {"long_name": data.control_column, "units": control_unit}),
            "pressure": ("point", data.pressure, {"long_name": "measured pressure DeltaP", "units": "Pa"}),
            "pressure_fit": ("point", result.predicted, {"long_name": f"fitted pressure ({result.method} model)", "units": "Pa"}),
            "residual": ("point", data.pressure - result.predicted, {"long_name": "measured - fitted pressure", "units": "Pa"}),
            "area_stretch": ("point", result.area_stretch, {"long_name": f"lambda_A = A/A0 ({result.method} model)", "units": "1"}),
            "row": ("point", data.rows, {"long_name": "data row in the source", "units": "1"}),
            "sphere_error": ("point", np.abs(at_points["sphere"] / full - 1.0),
                             {"long_name": "|DeltaP_sphere/DeltaP_full - 1| at the fitted parameters", "units": "1"}),
            "sector_error": ("point", np.abs(at_points["sector"] / full - 1.0),
                             {"long_name": "|DeltaP_sector/DeltaP_full - 1| at the fitted parameters", "units": "1"}),
            "curve_control": ("curve", curve, {"long_name": data.control_column, "units": control_unit}),
            **{f"curve_{m}": ("curve", curves[m], {"long_name": f"DeltaP of the {m} model at the fitted parameters",
                                                   "units": "Pa"}) for m in curves},
        },
        attrs={"model": result.model, "method": result.method, "capillary_radius_m": result.rn, "source": data.source,
               "control_kind": data.kind, "aic": result.aic, "bic": result.bic, "residual_rms_Pa": result.residual_rms,
               "excluded_rows": ",".join(str(r) for r in sorted(result.excluded)) or "none",
               "notes": " | ".join(result.messages) or "none"},
    )
    if data.pressure_err is not None:
        ds["pressure_err"] = ("point", data.pressure_err, {"long_name": "pressure uncertainty", "units": "Pa"})
    for name, value, se, unit in result.table():
        ds.attrs[name] = value
        ds.attrs[f"{name}_stderr"] = se
        ds.attrs[f"{name}_units"] = unit
    if result.k > 1:
        ds["correlation"] = (("parameter", "parameter_2"), result.correlation,
                             {"long_name": "correlation of the fitted parameters", "units": "1"})
        ds = ds.assign_coords(parameter=("parameter", list(result.fitted)), parameter_2=("parameter_2", list(result.fitted)))
    for name, _value, _se, _unit, low, high, how in result.table_with_intervals():
        if how:
            ds.attrs[f"{name}_ci_low"] = low
            ds.attrs[f"{name}_ci_high"] = high
            ds.attrs[f"{name}_ci_method"] = how
    if density_difference is not None:
        ds.attrs["density_difference_kg_m3"] = density_difference
        ds.attrs["bond_number"] = bond_number(density_difference, result.values["gamma0"], result.values["R0"])
        bond = point_bond_numbers(result, density_difference)
        ds["bond_number"] = ("point", bond, {"long_name": "Bond number Delta rho g R_i^2 / gamma0 with the point's current "
                                                          "radius R_i", "units": "1"})
        ds.attrs["bond_number_max"] = float(np.max(bond)) if bond.size else math.nan
        ds.attrs["gravity_rows"] = ",".join(str(int(r)) for r in data.rows[bond > BOND_LIMIT]) or "none"
    if validity:
        try:
            validity_ds = validity_map(result)
            ds = ds.merge(validity_ds)
            ds.attrs.update(validity_ds.attrs)
        except Exception as exc:  # the map is a diagnostic: its failure does not lose the fit
            ds.attrs["validity_map"] = f"not computed: {exc}"
    return ds


def write_results_csv(result: FitResult, path, bond: Optional[float] = None) -> pathlib.Path:
    """One row per parameter: parameter,value,stderr,unit, then ci_low,ci_high,ci_method (the 2-sigma interval:
    'wald' = value +- 2 stderr, 'profile' or 'bootstrap N') and corr_<p> (correlation with each fitted p).

    nan stderr / interval: fixed or not applicable.
    """
    path = pathlib.Path(path)
    corr = result.correlation if result.k else np.zeros((0, 0))
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["parameter", "value", "stderr", "unit", "ci_low", "ci_high", "ci_method"]
                        + [f"corr_{n}" for n in result.fitted])
        for name, value, se, unit, low, high, how in result.table_with_intervals():
            row = [name, repr(float(value)), repr(float(se)), unit, repr(float(low)), repr(float(high)), how]
            if name in result.fitted:
                row += [repr(float(c)) for c in corr[result.fitted.index(name)]]
            else:
                row += [repr(math.nan)] * result.k
            writer.writerow(row)
        if bond is not None:
            writer.writerow(["bond_number", repr(float(bond)), repr(math.nan), "1", repr(math.nan), repr(math.nan), ""]
                            + [repr(math.nan)] * result.k)
    return path


def write_residuals_csv(dataset, path) -> pathlib.Path:
    """One row per point used: row, control, measured and fitted pressure, residual, lambda_A, model errors."""
    path = pathlib.Path(path)
    names = ["row", "control", "pressure", "pressure_fit", "residual", "area_stretch", "sphere_error", "sector_error"]
    if "bond_number" in dataset:
        names.append("bond_number")
    header = [f"{n} [{dataset[n].attrs.get('units', '1')}]" if n != "control" else
              f"{dataset.control.attrs['long_name']} [{dataset.control.attrs['units']}]" for n in names]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for k in range(dataset.sizes["point"]):
            writer.writerow([repr(float(dataset[n].values[k])) if n != "row" else int(dataset[n].values[k]) for n in names])
    return path
