"""The xarray.Dataset of a traced droploon branch (dimensions ``point`` and ``s0``)."""
from __future__ import annotations

import json
from typing import TYPE_CHECKING, Dict, List, Mapping, Tuple

import numpy as np

from analysis.anisotropy import MEASURES, error_attrs, measure_attrs
from analysis.critical import critical_extrapolation
from analysis.stability import pressure_volume_slope, stability_flags
from continuation import SpecialKind
from continuation._typing import FloatArray

from .mesh import graded_mesh
from .profile import PROFILE_DESCRIPTIONS, PROFILE_UNITS
from .table import Table, Variable

if TYPE_CHECKING:
    from continuation import Branch, BranchPoint

    from .branch import BranchSettings, DroploonProblems  # branch.py imports this module (on first use)
    from .scene import Scene

#: the points of a trace in the order of the dataset: (branch name, index in the branch, point)
Ordered = List[Tuple[str, int, "BranchPoint"]]

__all__ = ["branch_dataset", "critical_extrapolation"]

PROFILE_VARIABLES = ("r", "z", "psi", "lambda_s", "lambda_phi", "sigma_s", "sigma_phi")
#: units of the shape model's observables (lengths in R0, tensions in gamma0)
OBSERVABLE_UNITS = {"contour_length": "R0", "apex_height": "R0", "apex_stress": "gamma0"}
SPECIAL_NAMES = {
    (SpecialKind.FOLD, "pressure"): "pressure_fold",
    (SpecialKind.FOLD, "volume_stretch"): "volume_fold",
    (SpecialKind.FOLD, "p"): "area_fold",
    (SpecialKind.EVENT, "pressure_low"): "pressure_stop",
    (SpecialKind.EVENT, "apex_stress_low"): "apex_stress_stop",
    (SpecialKind.EVENT, "compression_onset"): "compression_onset",
    (SpecialKind.BOUND, "p_max"): "stretch_max",
    (SpecialKind.BOUND, "p_min"): "flat_disc_bound",
    (SpecialKind.BRANCH_POINT, "branch_point"): "branch_point",
}


def _points(branches: Mapping[str, Branch]) -> Ordered:
    """(branch name, index, point) ordered by increasing lambda_A: deflation reversed, then inflation."""
    ordered: Ordered = []
    if "deflation" in branches:
        defl = branches["deflation"].points
        ordered += [("deflation", i, defl[i]) for i in range(len(defl) - 1, 0, -1)]
    infl = branches["inflation"].points
    ordered += [("inflation", i, pt) for i, pt in enumerate(infl)]
    return ordered


def _label(point: BranchPoint, pressure_neighbours: Tuple[float, float]) -> str:
    special = point.special
    if not special:
        return ""
    name = SPECIAL_NAMES.get((special.kind, special.name))
    if name == "pressure_fold":
        lo, hi = pressure_neighbours
        return "pressure_maximum" if point.monitors["pressure"] >= max(lo, hi) else "pressure_minimum"
    if name is not None:
        return name
    if special.kind is SpecialKind.TARGET:
        return f"{'area_stretch' if special.name == 'p' else special.name}={special.value:g}"
    return special.label


def branch_dataset(scene: Scene, settings: BranchSettings, problems: DroploonProblems,
                   branches: Mapping[str, Branch]) -> Table:
    """The branch as a :class:`~shells.table.Table` (``.to_xarray()`` for the Dataset); builds from records only."""

    from ._version import __version__

    ordered = _points(branches)
    n = len(ordered)
    area = np.array([pt.p for _, _, pt in ordered])
    pressure = np.array([pt.monitors["pressure"] for _, _, pt in ordered])
    volume = np.array([pt.monitors["volume_stretch"] for _, _, pt in ordered])
    apex = np.array([pt.monitors["apex_stress"] for _, _, pt in ordered])
    error = np.array([pt.callback_values.get("error_estimate", np.nan) for _, _, pt in ordered])
    curve_error = np.array([pt.callback_values.get("curve_error", np.nan) for _, _, pt in ordered])
    area_error = np.array([pt.callback_values.get("area_stretch_error", np.nan) for _, _, pt in ordered])
    apex_error = np.array([pt.callback_values.get("apex_stress_error", np.nan) for _, _, pt in ordered])
    volume_error = np.array([pt.callback_values.get("volume_error", np.nan) for _, _, pt in ordered])
    min_tension = np.array([pt.callback_values.get("min_tension", np.nan) for _, _, pt in ordered])
    step = np.array([pt.step_size for _, _, pt in ordered])
    intervals = np.array([len(pt.arrays["mesh"]) - 1 for _, _, pt in ordered], dtype=int)
    vol_sign = np.array([pt.det_sign_monitors.get("volume_stretch", 0) for _, _, pt in ordered])
    # dDeltaP/ds and dV/ds along the tangent, recorded with every point
    derivs = np.array([(pt.monitor_slopes["pressure"], pt.monitor_slopes["volume_stretch"]) for _, _, pt in ordered],
                      dtype=float).reshape(n, 2)
    stiffness = pressure_volume_slope(derivs[:, 0], derivs[:, 1])  # dDeltaP_hat / d(V/V0) along the branch
    reference_index = next((i for i, (name, idx, _) in enumerate(ordered) if name == "inflation" and idx == 0), None)
    if reference_index is None:  # no point at all (the start failed): nothing is known to be stable
        stable_volume = stable_pressure = np.zeros(n, dtype=bool)
    else:
        # located folds are marginal: their slope (or determinant) sign is rounding noise
        fold_pressure = np.array([pt.is_special(SpecialKind.FOLD, "pressure") for _, _, pt in ordered], dtype=bool)
        fold_volume = np.array([pt.is_special(SpecialKind.FOLD, "volume_stretch") for _, _, pt in ordered], dtype=bool)
        stable_volume, stable_pressure = stability_flags(vol_sign, derivs[:, 0], derivs[:, 1], reference_index,
                                                         marginal_pressure=fold_pressure, marginal_volume=fold_volume)
    labels = []
    for i, (_, _, pt) in enumerate(ordered):
        lo = pressure[max(i - 1, 0)]
        hi = pressure[min(i + 1, n - 1)]
        labels.append(_label(pt, (lo, hi)))
    if reference_index is not None:
        labels[reference_index] = labels[reference_index] or "reference"
    branch_name = np.array([name for name, _, _ in ordered])

    # profiles on a common s0 grid (graded towards the rim), recorded with every point
    ref = scene.reference
    t_grid = graded_mesh(settings.profile_points - 1, ref.rho, ref.length)
    profiles = {name: np.array([pt.arrays[f"profile_{name}"] for _, _, pt in ordered]).reshape(n, len(t_grid))
                for name in PROFILE_VARIABLES}

    data_vars: Dict[str, Variable] = {
        "pressure": ("point", pressure, {"long_name": "normalised pressure DeltaP R0 / (2 gamma0)", "units": "1"}),
        "volume_stretch": ("point", volume, {"long_name": "V/V0", "units": "1"}),
        "apex_stress": ("point", apex, {"long_name": "meridional tension at the apex", "units": "gamma0"}),
        "error_estimate": ("point", error, {"long_name": "a posteriori error estimate of pressure at fixed lambda_A (|P(N) - P(2N)|)", "units": "1"}),
        "curve_error": ("point", curve_error, {"long_name": "distance from the refined (lambda_A, pressure) curve: error_estimate / sqrt(1 + (dP/dlambda_A)^2)", "units": "1"}),
        "area_stretch_error": ("point", area_error, {"long_name": "error estimate of lambda_A at fixed pressure", "units": "1"}),
        "apex_stress_error": ("point", apex_error, {"long_name": "error estimate of the apex stress at fixed lambda_A", "units": "gamma0"}),
        "volume_stretch_error": ("point", volume_error, {"long_name": "error estimate of V/V0 at fixed lambda_A", "units": "1"}),
        "min_tension": ("point", min_tension, {"long_name": "smallest tension at the collocation points (< 0: compression)", "units": "gamma0"}),
        "intervals": ("point", intervals, {"long_name": "mesh intervals of the point"}),
        "step_size": ("point", step, {"long_name": "continuation arclength step from the previous point of its branch (towards the reference)"}),
        "pressure_volume_slope": ("point", stiffness, {"long_name": "dDeltaP_hat/d(V/V0) along the branch"}),
        "stable_pressure_control": ("point", stable_pressure.astype(np.int8), {"long_name": "stable under pressure control (axisymmetric)", "flag_values": "0 1"}),
        "stable_volume_control": ("point", stable_volume.astype(np.int8), {"long_name": "stable under volume control (axisymmetric)", "flag_values": "0 1"}),
        "special": ("point", np.array(labels, dtype=object), {"long_name": "special point label ('' for regular points)"}),
        "branch": ("point", branch_name.astype(object), {"long_name": "inflation or deflation from the reference state"}),
    }
    # the other observables declared by the shape model, carried along the branch as monitors
    description = problems.model.description
    for name in ordered[0][2].monitors if ordered else ():
        if name not in data_vars:
            values = np.array([pt.monitors[name] for _, _, pt in ordered])
            data_vars[name] = ("point", values, {"long_name": description.get(name, name), "units": OBSERVABLE_UNITS.get(name, "1")})
    # the measures of the anisotropy zone and their errors (analysis.anisotropy.MEASURES), as recorded
    for key, attrs in [item for name in MEASURES for item in ((name, measure_attrs(name)), (f"{name}_error", error_attrs(name)))]:
        values = np.array([pt.callback_values.get(key, pt.monitors.get(key, np.nan)) for _, _, pt in ordered], dtype=float)
        data_vars[key] = ("point", values, attrs)
    for name in PROFILE_VARIABLES:
        data_vars[name] = (("point", "s0"), profiles[name], {"units": PROFILE_UNITS[name], "long_name": PROFILE_DESCRIPTIONS[name]})
    coords: Dict[str, Variable] = {
        "area_stretch": ("point", area, {"long_name": "lambda_A = A/A0", "units": "1"}),
        "s0": ("s0", ref.length * t_grid, {"long_name": "undeformed arclength from the apex", "units": "R0"}),
    }
    ds = Table(data_vars, coords, {})
    ds.attrs.update(scene.attrs())
    disc_attrs = problems.base.attrs()
    ds.attrs.update({f"discretisation_{k}": v for k, v in disc_attrs.items()})
    ds.attrs.update(
        tolerance_pressure_error=settings.tol,
        pressure_stop=settings.pressure_stop,
        stretch_max=settings.stretch_max,
        package_version=__version__,
        stability_note="axisymmetric perturbations only; non-axisymmetric wrinkling/buckling is not modelled",
        special_points=json.dumps([{"label": labels[i], "area_stretch": float(area[i]), "pressure": float(pressure[i])} for i in range(n) if labels[i]]),
    )
    compressed = np.nonzero(min_tension < -settings.tol)[0]
    if len(compressed):
        ds.attrs["compression_note"] = (
            f"{len(compressed)} points have compressive tension on the meridian (min {float(np.nanmin(min_tension)):.3g}, "
            f"lambda_A in [{float(area[compressed].min()):.8g}, {float(area[compressed].max()):.8g}]): solutions of the "
            f"membrane shape equations that persist under mesh refinement; a real skin would wrinkle there")
    for name, br in branches.items():
        compression = bool(br.points) and br.points[-1].is_special(SpecialKind.EVENT, "compression_onset")
        # a branch that ends at the onset of compression ends where the membrane model does
        ds.attrs[f"{name}_stop_reason"] = "compression" if compression else str(br.stop_reason)
        ds.attrs[f"{name}_stop_message"] = br.stop_message
        ds.attrs[f"{name}_steps"] = len(br.points)
    _add_critical(ds, branches, derivs, ordered)
    return ds


def _add_critical(ds: Table, branches: Mapping[str, Branch], derivs: FloatArray, ordered: Ordered) -> None:
    """lambda_A,c by extrapolation to DeltaP_hat = 0 from the exact low-pressure points of the deflation."""
    if "deflation" not in branches:
        return
    defl = branches["deflation"]
    if defl.points and defl.points[-1].is_special(SpecialKind.EVENT, "compression_onset"):
        ds.attrs["critical_area_stretch"] = float("nan")
        ds.attrs["critical_area_stretch_error"] = float("nan")
        ds.attrs["critical_note"] = (
            f"deflation ended at the onset of compression (lambda_A = {defl.points[-1].p:.10g}, DeltaP_hat = "
            f"{defl.points[-1].monitors['pressure']:.3g}) before DeltaP_hat -> 0: below it the skin would wrinkle, "
            "which the axisymmetric membrane model does not describe; no critical stretch is reported")
        return
    reached = str(defl.stop_reason) == "event" and defl.points and defl.points[-1].is_special(SpecialKind.EVENT, "pressure_low")
    picks = [i for i, (name, _, pt) in enumerate(ordered)
             if name == "deflation" and (pt.is_special(SpecialKind.TARGET, "pressure") or pt.is_special(SpecialKind.EVENT, "pressure_low"))]
    if len(picks) < 2:
        ds.attrs["critical_area_stretch"] = float("nan")
        ds.attrs["critical_area_stretch_error"] = float("nan")
        ds.attrs["critical_note"] = f"deflation did not approach DeltaP_hat = 0: {defl.stop_reason} ({defl.stop_message})"
        return
    finite = [i for i in picks if np.isfinite(ds["area_stretch_error"][i])]
    if len(finite) >= 2:
        picks = finite  # points whose error estimate failed cannot vouch for the extrapolation
    pressures = ds["pressure"][picks]
    areas = ds["area_stretch"][picks]
    area_errors = np.nan_to_num(ds["area_stretch_error"][picks], nan=np.inf)
    value, error = critical_extrapolation(pressures, areas, area_errors)
    if not reached:
        # stopped before pressure_stop: the extrapolation is from farther away; its error
        # estimate (difference of two extrapolations) says how much that costs
        error = max(error, abs(value - areas[np.argmin(pressures)]))
    ds.attrs["critical_area_stretch"] = value
    ds.attrs["critical_area_stretch_error"] = error
    ds.attrs["critical_note"] = (
        "lambda_A at DeltaP_hat = 0 by quadratic extrapolation in DeltaP_hat from the exact points "
        + ", ".join(f"{p:.0e}" for p in sorted(pressures, reverse=True))
        + ("" if reached else f"; deflation stopped early at DeltaP_hat = {float(np.min(ds['pressure'])):.2e}: "
           f"{defl.stop_reason} ({defl.stop_message})")
    )
