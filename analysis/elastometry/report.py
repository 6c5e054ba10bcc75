"""The dataset of a fit: data, fitted pressures, residuals, the three models at the fitted parameters.

``fit_dataset(result)`` is what ``droploon fit`` writes as netCDF and what
:func:`figures.elastometry.draw_fit` draws.  The *validity map* of the cheap models is part of
it: ``sphere_error`` and ``sector_error`` are |DeltaP_model / DeltaP_full - 1| at every point for
the fitted parameters, i.e. how far the sphere and sector formulas are from the shape
equations over the data's (rho, lambda_A) range.
"""
from __future__ import annotations

import csv
import math
import pathlib
from typing import Optional

import numpy as np

from .fitting import FitResult

__all__ = ["fit_dataset", "write_results_csv", "write_residuals_csv", "bond_number"]


def bond_number(density_difference: float, gamma0: float, r0: float, gravity: float = 9.81) -> float:
    """Bo = Delta rho g R0^2 / gamma0 (kg/m^3, N/m, m): hydrostatic over capillary pressure."""
    return density_difference * gravity * r0 ** 2 / gamma0


def _models_at(result: FitResult, control) -> dict:
    out = {}
    for method in ("sphere", "sector", "full"):
        try:
            out[method] = result.predict(control, method)
        except Exception:  # e.g. a point outside the range of the full model
            out[method] = np.full(np.shape(control), np.nan)
    return out


def fit_dataset(result: FitResult, curve_points: int = 60, density_difference: Optional[float] = None):
    """xarray.Dataset of a fit (SI units in the ``units`` attributes)."""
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
    if density_difference is not None:
        ds.attrs["bond_number"] = bond_number(density_difference, result.values["gamma0"], result.values["R0"])
    return ds


def write_results_csv(result: FitResult, path, bond: Optional[float] = None) -> pathlib.Path:
    """One row per parameter: parameter,value,stderr,unit (nan stderr: fixed or not applicable)."""
    path = pathlib.Path(path)
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(["parameter", "value", "stderr", "unit"])
        for name, value, se, unit in result.table():
            writer.writerow([name, repr(float(value)), repr(float(se)), unit])
        if bond is not None:
            writer.writerow(["bond_number", repr(float(bond)), repr(math.nan), "1"])
    return path


def write_residuals_csv(dataset, path) -> pathlib.Path:
    """One row per point used: row, control, measured and fitted pressure, residual, lambda_A, model errors."""
    path = pathlib.Path(path)
    names = ["row", "control", "pressure", "pressure_fit", "residual", "area_stretch", "sphere_error", "sector_error"]
    header = [f"{n} [{dataset[n].attrs.get('units', '1')}]" if n != "control" else
              f"{dataset.control.attrs['long_name']} [{dataset.control.attrs['units']}]" for n in names]
    with path.open("w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(header)
        for k in range(dataset.sizes["point"]):
            writer.writerow([repr(float(dataset[n].values[k])) if n != "row" else int(dataset[n].values[k]) for n in names])
    return path
