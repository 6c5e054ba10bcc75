"""Droploon branches traced by continuation (shells.trace) against independent routes."""
import numpy as np
import pytest
import xarray as xr
from scipy.optimize import brentq

import shells
from shells import analytic

PAPER_GRID = [(a, r) for a in (0.1, 0.5, 1.0, 10.0) for r in (0.1, 0.5, 0.9)]


@pytest.fixture(scope="module")
def paper_branches():
    return {(a, r): shells.trace(shells.Scene(shells.NeoHooke(alpha=a), r), stretch_max=4.0) for a, r in PAPER_GRID}


def _pressure_maximum_by_dense_solves(scene, bracket):
    """lambda_A,m as the root of d(DeltaP_hat)/d(lambda_A) from independent shells.solve calls."""
    slope = lambda area: shells.solve(scene, area_stretch=area, discretisation=shells.Discretisation(32)).sensitivity()["pressure"]
    area = brentq(slope, *bracket, xtol=1e-13, rtol=1e-14)
    return area, shells.solve(scene, area_stretch=area, discretisation=shells.Discretisation(32)).pressure


@pytest.mark.parametrize("alpha,rho", PAPER_GRID)
def test_paper_branches_reach_inflation_target_and_critical_stretch(paper_branches, alpha, rho):
    tr = paper_branches[(alpha, rho)]
    ds = tr.dataset
    assert tr.inflation.stop_reason == "parameter_bound"
    assert abs(float(ds.area_stretch.max()) - 4.0) < 1e-12
    assert tr.deflation.stop_reason == "event"
    # never into negative pressure or negative apex stress
    assert float(ds.pressure.min()) > 0 and float(ds.apex_stress.min()) > 0
    assert float(ds.pressure.min()) <= 1e-6 * (1 + 1e-9)
    # the error estimate stays within tolerance along the whole branch (as the distance from the
    # refined curve: near the critical stretch the branch is steep in (lambda_A, DeltaP_hat))
    assert float(ds.curve_error.max()) <= ds.attrs["tolerance_pressure_error"]
    # every point has an error estimate and a pressure-volume slope (+-inf at a volume fold, never nan)
    assert np.all(np.isfinite(ds.error_estimate.values))
    assert not np.any(np.isnan(ds.pressure_volume_slope.values))
    crit, crit_err = ds.attrs["critical_area_stretch"], ds.attrs["critical_area_stretch_error"]
    assert crit_err <= 1e-6
    assert crit < float(ds.area_stretch.min())
    # on a pinned capillary the critical stretch differs from the sphere value (paper: equal)
    sphere = analytic.sphere_critical_area_stretch(shells.NeoHooke(alpha=alpha))
    assert crit > sphere


@pytest.mark.parametrize("alpha,rho", [(0.1, 0.5), (10.0, 0.1), (10.0, 0.9)])
def test_critical_stretch_matches_the_independent_limit_problem(paper_branches, alpha, rho):
    ds = paper_branches[(alpha, rho)].dataset
    limit = shells.critical_state(shells.NeoHooke(alpha=alpha), rho)
    assert abs(ds.attrs["critical_area_stretch"] - limit.area_stretch) <= ds.attrs["critical_area_stretch_error"] + 2e-9


@pytest.mark.parametrize("alpha,rho", [(1.0, 0.5), (10.0, 0.1), (10.0, 0.9), (0.5, 0.9)])
def test_pressure_maximum_matches_dense_independent_solves(paper_branches, alpha, rho):
    ds = paper_branches[(alpha, rho)].dataset
    idx = [i for i, s in enumerate(ds.special.values) if s == "pressure_maximum"]
    assert len(idx) == 1
    area_m, pressure_m = float(ds.area_stretch[idx[0]]), float(ds.pressure[idx[0]])
    scene = shells.Scene(shells.NeoHooke(alpha=alpha), rho)
    dense_area, dense_pressure = _pressure_maximum_by_dense_solves(scene, (area_m * 0.9, area_m * 1.1))
    assert abs(area_m - dense_area) <= 1e-8
    assert abs(pressure_m - dense_pressure) <= 1e-8


@pytest.mark.parametrize("rho", [0.1, 0.5, 0.9])
def test_gibbs_branch_is_the_exact_spherical_sector(rho):
    law = shells.Gibbs(alpha=1.0)
    tr = shells.trace(shells.Scene(law, rho), stretch_max=4.0)
    ds = tr.dataset
    exact = analytic.sector_pressure(law, rho, ds.area_stretch.values)
    assert np.max(np.abs(ds.pressure.values - exact)) <= 1e-9
    i = list(ds.special.values).index("pressure_maximum")
    assert abs(float(ds.area_stretch[i]) - analytic.sector_max_pressure_area_stretch(law, rho)) <= 1e-9
    assert abs(float(ds.pressure[i]) - analytic.sector_max_pressure(law, rho)) <= 1e-9
    assert abs(ds.attrs["critical_area_stretch"] - analytic.sector_critical_area_stretch(law, rho)) <= 1e-9


def _no_jumps(trace):
    """Consecutive points are close in the solution norm: as far apart as the continuation step.

    The distance is the engine's arclength norm sqrt(sum(w du^2) + dlambda_A^2) between
    consecutive accepted points on the same mesh (w: the weights of the trace, 1/n unless the
    scene's stress scale weights the tensions down, shells.branch.DroploonProblems); a jump to
    another branch would move the solution much farther than the step that produced the point.
    """
    from shells.branch import DroploonProblems
    from shells.collocation import Discretised
    from shells.solve import DEFAULT_DISCRETISATION

    start = Discretised(trace.scene, DEFAULT_DISCRETISATION)
    problems = DroploonProblems(trace.scene, DEFAULT_DISCRETISATION, trace.settings.pressure_stop)
    weights = problems.arclength_weights(start, start.guess(1.0))
    ratios = []
    for branch in (trace.inflation, trace.deflation):
        if branch is None:
            continue
        pts = branch.points
        for a, b in zip(pts[:-1], pts[1:]):
            if len(a.u) != len(b.u) or not np.array_equal(a.theta, b.theta) or b.step_size <= 0:
                continue  # the mesh changed between the points (adaptation)
            w = weights(branch.problems[b.problem_index]) if weights is not None else 1.0 / len(b.u)
            dist = np.sqrt(np.sum(w * (b.u - a.u) ** 2) + (b.p - a.p) ** 2)
            ratios.append(dist / b.step_size)
    ratios = np.array(ratios)
    return bool(np.all(ratios < 2.0)), ratios, None


@pytest.mark.parametrize(
    "alpha,rho,stretch_max",
    [(10.0, 0.9, 10.0), (10.0, 0.02, 10.0), (0.01, 0.5, 4.0), (100.0, 0.5, 4.0)],
)
def test_hard_cases_without_branch_jumps(alpha, rho, stretch_max):
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=stretch_max, deflate=(alpha != 10.0 or rho != 0.02))
    ds = tr.dataset
    assert tr.inflation.stop_reason == "parameter_bound"
    assert abs(float(ds.area_stretch.max()) - stretch_max) < 1e-12
    ok, ratios, _ = _no_jumps(tr)
    assert ok, ratios.max()
    assert float(ds.curve_error.max()) <= 1e-8
    assert np.all(ds.pressure.values > 0)


def test_small_capillary_needs_and_gets_mesh_adaptation():
    # start from a mesh that cannot resolve the rim layer: adaptation must refine it
    coarse = shells.Discretisation(8, mesh="uniform")
    scene = shells.Scene(shells.NeoHooke(alpha=10.0), 0.02)
    assert shells.solve(scene, area_stretch=4.0, discretisation=coarse).error_estimate > 1e-6
    tr = shells.trace(scene, stretch_max=10.0, deflate=False, discretisation=coarse)
    ds = tr.dataset
    assert int(ds.intervals.max()) > 8  # the mesh was refined on the way
    assert tr.inflation.statistics["adaptations"] > 0
    assert float(ds.curve_error.max()) <= 1e-8


def test_dataset_has_the_documented_content_and_round_trips(tmp_path, paper_branches):
    ds = paper_branches[(10.0, 0.5)].dataset
    for name in ("area_stretch", "volume_stretch", "pressure", "apex_stress", "error_estimate",
                 "stable_pressure_control", "stable_volume_control", "special", "r", "lambda_s", "sigma_phi"):
        assert name in ds.variables
    assert ds.r.dims == ("point", "s0")
    for key in ("model", "alpha", "capillary_ratio", "package_version", "tolerance_pressure_error", "discretisation_degree"):
        assert key in ds.attrs
    path = tmp_path / "branch.nc"
    ds.to_netcdf(path)
    back = xr.open_dataset(path)
    xr.testing.assert_allclose(back[["pressure", "r"]], ds[["pressure", "r"]])
    assert list(back.special.values) == list(ds.special.values)
    back.close()


def test_stability_flags_follow_the_pressure_maximum(paper_branches):
    ds = paper_branches[(10.0, 0.5)].dataset
    i_max = list(ds.special.values).index("pressure_maximum")
    area = ds.area_stretch.values
    stable_p = ds.stable_pressure_control.values.astype(bool)
    stable_v = ds.stable_volume_control.values.astype(bool)
    # before the maximum the droploon is stable under pressure control, after it only under volume control
    assert np.all(stable_p[(area > 0.95) & (area < area[i_max] * 0.99)])
    assert not np.any(stable_p[area > area[i_max] * 1.01])
    assert np.all(stable_v)


def test_a_branch_that_cannot_go_on_stops_with_a_reason():
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), stretch_max=50.0, deflate=False, max_steps=5)
    assert tr.inflation.stop_reason == "max_steps"
    regular = [s for s in tr.dataset.special.values if s in ("", "reference")]
    assert len(regular) == 6  # the reference and 5 accepted steps (special points come on top)
    # Hooke with alpha < 1/2 has no critical stretch: deflation ends at the flat-disc bound or fails cleanly
    tr = shells.trace(shells.Scene(shells.Hooke(alpha=0.3), 0.5), stretch_max=1.5, max_steps=400)
    assert str(tr.deflation.stop_reason) in {"parameter_bound", "step_too_small", "max_steps", "event"}
    attrs = tr.dataset.attrs
    if np.isnan(attrs["critical_area_stretch"]):  # no critical stretch: the note says why, with the stop reason
        assert str(tr.deflation.stop_reason) in attrs["critical_note"] or "compression" in attrs["critical_note"]
    else:  # a critical stretch is only reported from points at positive pressure above it
        assert attrs["critical_area_stretch"] < float(tr.dataset.area_stretch.min())
        assert float(tr.dataset.pressure.min()) > 0


def test_a_failing_corrector_shrinks_the_step_and_recovers():
    scene = shells.Scene(shells.NeoHooke(alpha=10.0), 0.5)
    reference = shells.trace(scene, stretch_max=4.0, deflate=False).dataset
    tr = shells.trace(scene, stretch_max=4.0, deflate=False, newton_max_iter=2, ds=0.5, ds_max=1.0)
    assert tr.inflation.statistics["rejected_newton"] > 0 and tr.inflation.statistics["retries"] > 0
    assert tr.inflation.stop_reason == "parameter_bound"
    i = list(tr.dataset.special.values).index("pressure_maximum")
    j = list(reference.special.values).index("pressure_maximum")
    assert abs(float(tr.dataset.pressure[i]) - float(reference.pressure[j])) < 1e-9


def test_bad_settings_raise():
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), 0.5)
    with pytest.raises(ValueError, match="stretch_max"):
        shells.trace(scene, stretch_max=0.5)
    with pytest.raises(ValueError, match="pressure_stop"):
        shells.trace(scene, pressure_stop=-1.0)
    with pytest.raises(ValueError, match="tol"):
        shells.trace(scene, tol=0.0)


def test_targets_crossed_in_one_step_are_located_from_each_other():
    """Near lambda_A,c of a Gibbs droploon one deflation step crosses the pressure targets 1e-2 ... 1e-6
    at once; each is located from the one before it (not from the step's start, from where the
    augmented Newton went astray: 15 rejected steps and ~10 s before)."""
    tr = shells.trace(shells.Scene(shells.Gibbs(alpha=10.0), 0.5), stretch_max=1.5)
    assert tr.deflation.statistics.get("rejected_location", 0) == 0
    specials = [p for p in tr.deflation.points if p.special is not None]
    pressures = [p.monitors["pressure"] for p in specials if p.label.startswith(("target:pressure", "event:pressure_low"))]
    assert pressures == sorted(pressures, reverse=True) and len(pressures) == 5
    assert abs(tr.dataset.attrs["critical_area_stretch"] - np.exp(-1.0 / 10.0)) < 1e-10


def test_a_stretch_value_at_the_bound_is_recorded_with_the_bound():
    """A target in lambda_A that coincides with stretch_max: both special points, the target first."""
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=10.0), 0.5), stretch_max=10.0, stretch_values=(2.0, 10.0), deflate=False)
    labels = [str(label) for label in tr.dataset.special.values if label]
    assert labels[-2:] == ["area_stretch=10", "stretch_max"]
