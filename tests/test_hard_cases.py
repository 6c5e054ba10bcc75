"""Hard cases: each either converges to the stated tolerance (checked independently) or fails
with a named reason; never a wrong answer reported as converged.

A longer version of this suite is benchmarks/hard_cases.py.
"""
import numpy as np
import pytest
import scipy.sparse.linalg as spla

import shells
from continuation import SpecialKind


def condition_estimate(discretised, w, theta):
    """1-norm condition number estimate of the collocation Jacobian (Hager/Higham via onenormest)."""
    _, jac = discretised.evaluate(w, theta)
    lu = spla.splu(jac.tocsc())
    inverse = spla.LinearOperator(jac.shape, matvec=lu.solve, rmatvec=lambda x: lu.solve(x, trans="T"), dtype=float)
    return spla.onenormest(jac) * spla.onenormest(inverse)


@pytest.mark.parametrize("alpha", [1e-3, 1e-1, 1.0, 10.0, 1e3])
@pytest.mark.parametrize("rho", [0.01, 0.5, 0.9])
@pytest.mark.parametrize("area_stretch", [3.0, 10.0])
def test_cold_start_far_from_the_reference(alpha, rho, area_stretch):
    """No continuation: Newton from the spherical-sector guess straight at a large stretch."""
    scene = shells.Scene(shells.NeoHooke(alpha=alpha), rho)
    sol = shells.solve(scene, area_stretch=area_stretch)
    assert sol.converged
    estimate = sol.error_estimate
    independent = shells.solve(scene, area_stretch=area_stretch, discretisation=shells.Discretisation(48, 5)).pressure
    # the estimate is honest: the independent fine solve lies within it (up to its own error)
    assert abs(sol.pressure - independent) <= 2.0 * estimate + 1e-12 * abs(independent)
    assert estimate <= 1e-8 * max(1.0, abs(sol.pressure))


@pytest.mark.parametrize("rho", [0.01, 0.02, 0.05])
def test_small_capillaries_inflated_to_twenty(rho):
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=10.0), rho), stretch_max=20.0, deflate=False, stretch_values=(10.0,))
    ds = tr.dataset
    assert tr.inflation.stop_reason == "parameter_bound"
    assert float(ds.curve_error.max()) <= 1e-8
    i10 = list(ds.special.values).index("area_stretch=10")
    check = shells.solve(shells.Scene(shells.NeoHooke(alpha=10.0), rho), area_stretch=10.0, discretisation=shells.Discretisation(48, 5))
    assert abs(float(ds.pressure[i10]) - check.pressure) <= 1e-8


def test_approach_to_the_critical_stretch_is_tracked_and_conditioned_as_expected():
    scene = shells.Scene(shells.NeoHooke(alpha=10.0), 0.5)
    tr = shells.trace(scene, stretch_max=1.01)
    ds = tr.dataset
    assert float(ds.pressure.min()) <= 1e-6
    # the problem degenerates as DeltaP_hat -> 0: the condition number grows, the mesh refines,
    # and the error estimates stay finite and within tolerance
    from shells.branch import DroploonProblems

    problems = DroploonProblems(scene, shells.DEFAULT_DISCRETISATION, 1e-6)
    conds = {}
    for pt in tr.deflation.points:
        if pt.label in ("target:pressure=0.01", "target:pressure=0.0001", "event:pressure_low"):
            disc = problems.discretised(problems.nodes(pt.theta))
            conds[pt.label] = condition_estimate(disc, pt.u, disc.theta("area_stretch", pt.p))
    assert conds["event:pressure_low"] > 100 * conds["target:pressure=0.01"]
    low = ds.pressure.values < 1e-3
    assert np.all(np.isfinite(ds.curve_error.values[low]))
    assert float(ds.curve_error.values[low].max()) <= 1e-8
    assert int(ds.intervals.values[low].max()) > int(ds.intervals.values[~low].min())


def test_deflation_past_the_hemisphere_for_a_wide_capillary():
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=0.1), 0.9), stretch_max=1.5)
    ds = tr.dataset
    hemisphere = shells.ReferenceSector(0.9).hemisphere_area_stretch
    assert float(ds.area_stretch.min()) < hemisphere  # smaller than a hemisphere at the end
    assert float(ds.psi.values[np.argmin(ds.area_stretch.values), -1]) < np.pi / 2
    assert float(ds.pressure.min()) <= 1e-6 and float(ds.pressure.min()) > 0
    assert ds.attrs["critical_area_stretch_error"] <= 1e-6


def test_gibbs_on_a_wide_capillary_ends_at_the_flat_disc():
    from shells import analytic

    law = shells.Gibbs(alpha=0.1)
    tr = shells.trace(shells.Scene(law, 0.9), stretch_max=1.5)
    ds = tr.dataset
    flat = analytic.flat_disc_area_stretch(0.9)
    assert abs(ds.attrs["critical_area_stretch"] - flat) <= 1e-9  # DeltaP -> 0 with positive tension
    assert float(ds.apex_stress.min()) > 0.8


@pytest.mark.slow
@pytest.mark.parametrize("alpha", [1e-3, 1e3])
def test_extreme_elastocapillary_numbers(alpha):
    law = shells.NeoHooke(alpha=alpha)
    tr = shells.trace(shells.Scene(law, 0.5), stretch_max=4.0)
    ds = tr.dataset
    assert tr.inflation.stop_reason == "parameter_bound"
    # never a wrong answer: positive pressure and apex stress everywhere, errors within tolerance
    assert float(ds.pressure.min()) > 0 and float(ds.apex_stress.min()) > 0
    assert float(ds.curve_error.max()) <= 1e-8
    # the deflation reaches DeltaP_hat = 1e-6, and the critical stretch it reports brackets the
    # independent limit problem
    assert str(tr.deflation.stop_reason) in ("event", "step_too_small", "adaptation_failed")
    assert float(ds.min_tension.min()) >= -1e-6
    # (alpha = 1e3 used to end in a compression onset that a finer mesh does not confirm:
    # test_compression.py::test_a_compression_onset_the_refined_mesh_does_not_confirm_is_rejected)
    assert ds.attrs["deflation_stop_reason"] == "event" and ds.special.values[0] == "pressure_stop"
    limit = shells.critical_state(law, 0.5).area_stretch
    assert abs(ds.attrs["critical_area_stretch"] - limit) <= ds.attrs["critical_area_stretch_error"] + 1e-9


def test_stretch_below_the_critical_stretch_fails_with_a_named_reason():
    for alpha, area in [(10.0, 0.9), (1.0, 0.6), (1e3, 0.998)]:
        with pytest.raises(shells.ConvergenceError, match="critical stretch"):
            shells.solve(shells.Scene(shells.NeoHooke(alpha=alpha), 0.5), area_stretch=area)


# --- every law at the corners of (alpha, rho) (the whole grid: benchmarks/hard_cases.py) ---------
EVERY_LAW = ("gibbs", "neo-hooke", "compressible-neo-hooke", "hooke", "nonlinear-hooke")
#: measured gaps, reported by Trace.warnings() and in the issue notes (not hidden)
#: cases with a known gap: a strict xfail each (closed gaps are removed; none open today.  The last,
#: neo-Hooke alpha = 1e-2, rho = 0.02, had no error estimate at the 7 points with DeltaP_hat < 1e-5
#: until the refined solution was carried along the branch: test_refined_problem_carried_along_the_branch)
KNOWN_GAPS: dict = {}


@pytest.mark.slow
@pytest.mark.parametrize("name", EVERY_LAW)
@pytest.mark.parametrize("alpha", [1e-2, 10.0])
@pytest.mark.parametrize("rho", [0.02, 0.95])
def test_every_law_ends_where_its_physics_ends(name, alpha, rho, request):
    """Inflation to 2 and deflation to a physical end: DeltaP_hat -> 0, compression onset, or the flat disc."""
    from shells.laws import law_from_name

    if (name, alpha, rho) in KNOWN_GAPS:  # strict: the day it passes, the gap is closed and this must go
        request.node.add_marker(pytest.mark.xfail(strict=True, reason=KNOWN_GAPS[(name, alpha, rho)]))

    scene = shells.Scene(law_from_name(name, alpha), rho)
    tr = shells.trace(scene, stretch_max=2.0)
    ds = tr.dataset
    assert tr.inflation.stop_reason == "parameter_bound"
    last = tr.deflation.points[-1]
    ends = {"pressure_low", "apex_stress_low", "compression_onset"}
    flat = str(tr.deflation.stop_reason) == "parameter_bound" and last.p <= 1.001 * scene.reference.flat_area_stretch
    assert flat or any(last.is_special(SpecialKind.EVENT, e) for e in ends), tr.deflation.stop_message
    # never a compressed state stored, never a negative pressure, every point with an error estimate
    assert float(ds.min_tension.min()) >= -1e-6
    assert float(ds.pressure.min()) > 0.0
    assert np.all(np.isfinite(ds.error_estimate.values))
    # the tolerance is met, or the miss is reported
    tol = ds.attrs["tolerance_pressure_error"]
    if float(ds.curve_error.max()) > tol:
        assert any("miss the tolerance" in w for w in tr.warnings())
    # a critical stretch only from a branch that reached DeltaP_hat -> 0, above every stored point
    crit = ds.attrs["critical_area_stretch"]
    if last.is_special(SpecialKind.EVENT, "pressure_low"):
        error = ds.attrs["critical_area_stretch_error"]
        assert crit < float(ds.area_stretch.min()) + error and error < 1e-6
    else:
        assert np.isnan(crit)


@pytest.mark.slow
def test_a_pressure_maximum_found_on_a_coarse_mesh_is_located_again_within_tolerance():
    """Hooke, alpha = 0.1, rho = 0.02: the pressure maximum (past the hemisphere, DeltaP_hat = 40.5)
    is found on the 16-interval mesh of its step with an error 1.9e-6; the polish hook re-locates
    the fold on adapted meshes until its error estimate is within tol."""
    scene = shells.Scene(shells.Hooke(alpha=0.1), 0.02)
    tr = shells.trace(scene, stretch_max=1.5)
    ds = tr.dataset
    i = list(ds.special.values).index("pressure_maximum")
    tol = ds.attrs["tolerance_pressure_error"]
    assert float(ds.curve_error[i]) <= tol
    fine = shells.solve(scene, area_stretch=float(ds.area_stretch[i]), discretisation=shells.Discretisation(96, 6))
    assert abs(float(ds.pressure[i]) - fine.pressure) <= 2 * tol
    # it is the maximum of the fine solution too (before the polish the fine slope there was -0.015)
    assert abs(fine.sensitivity()["pressure"]) < 1e-3
    assert not tr.warnings()


def test_refined_problem_carried_along_the_branch():
    """Near a tension-free state the error estimate's refined problem is continued along the branch.

    Neo-Hooke alpha = 1e-2 on a capillary of rho = 0.02: within 1.4e-7 of the critical stretch
    (DeltaP_hat < 1e-5, tensions ~1e-7) the interpolated solution leaves residuals of O(10) on
    the refined mesh and Newton fails from it; the last point's refined solution, moved by the
    change of u, converges.  Every point gets a finite estimate, and the estimates of the last
    points agree with the true error within 10x: the reference is a solve on one fixed mesh of
    4 x 54 equidistributed intervals carried along the last points the same way (Newton from
    the interpolated solution fails there too; where the carried start fails as well, the start
    with its algebraic unknowns re-solved from the states, shells.algebraic.consistent_algebraic).
    """
    from shells.algebraic import consistent_algebraic
    from shells.collocation import Discretised, adapted_nodes
    from shells.solve import DEFAULT_DISCRETISATION, solve_discretised

    scene = shells.Scene(shells.NeoHooke(alpha=1e-2), 0.02)
    tr = shells.trace(scene, stretch_max=1.2)
    ds = tr.dataset
    assert np.all(np.isfinite(ds.error_estimate.values))
    assert float(ds.pressure.min()) <= 1.0001e-6  # the deflation reached the tension-free end

    def on_mesh(pt):
        nodes = np.asarray(pt.arrays["mesh"])
        return Discretised(scene, DEFAULT_DISCRETISATION.with_mesh(nodes), nodes)

    points = tr.deflation.points[-14:]
    first = on_mesh(points[0])
    fine_nodes = adapted_nodes(first, points[0].u, 4 * 54)
    fine = Discretised(scene, DEFAULT_DISCRETISATION.with_mesh(fine_nodes), fine_nodes)
    reference, moved_from, checked = None, None, 0
    for pt in points:
        disc = on_mesh(pt)
        here = disc.prolongate(pt.u, fine)
        start = here if reference is None else reference + (here - moved_from)
        sol = solve_discretised(fine, "area_stretch", pt.p, start, tol=1e-12, max_iter=40)
        if not sol.converged:  # the algebraic unknowns re-solved from the states (the start only: Newton decides)
            sol = solve_discretised(fine, "area_stretch", pt.p, consistent_algebraic(fine, start), tol=1e-12, max_iter=40)
        if not sol.converged:  # (rounding can stall it above tol: that point is not checked)
            continue
        reference, moved_from = sol.w, here
        pressure = disc.outputs(pt.u, disc.theta("area_stretch", pt.p))["pressure"]
        true, estimate = abs(pressure - sol.pressure), pt.callback_values["error_estimate"]
        if pressure < 1e-5 and true > 1e-13:  # the points that had no estimate before
            assert 0.1 * true <= estimate <= 10.0 * true, (pt.p, estimate, true)
            checked += 1
    assert checked >= 5


@pytest.mark.slow
def test_a_stiff_deflation_reaches_its_end_at_the_rounding_floor():
    """Compressible neo-Hooke alpha = 1e3, rho = 0.5: within 1e-9 of the critical stretch the
    tensions are ~1e-6 and the shape equations divide by them, so the residual has a rounding
    floor of ~1.5e-8 (above the corrector's tol 1e-9) while Newton's updates are noise of
    ~2e-11.  The corrector used to reject every step there (step_too_small); a Newton step with a
    fresh factorisation that no longer shrinks is now recognised as the rounding floor.
    """
    law = shells.CompressibleNeoHooke(alpha=1e3)
    tr = shells.trace(shells.Scene(law, 0.5), stretch_max=1.2)
    ds = tr.dataset
    assert ds.attrs["deflation_stop_reason"] == "event" and ds.special.values[0] == "pressure_stop"
    assert float(ds.curve_error.max()) <= 1e-8 and float(ds.min_tension.min()) > 0
    limit = shells.critical_state(law, 0.5).area_stretch
    assert abs(ds.attrs["critical_area_stretch"] - limit) <= ds.attrs["critical_area_stretch_error"] + 1e-9


@pytest.mark.slow
def test_a_stiff_hookean_skin_is_traced_to_both_ends():
    """Hooke alpha = 1e3: the tensions and the pressure grow like alpha; with the engine's default
    arclength weights they set every step (3000 steps reached lambda_A = 3.06).  The scene's stress
    scale weights them down (shells.branch.DroploonProblems.arclength_weights): inflation to 4 and
    deflation to DeltaP_hat = 1e-6 in a few hundred points, within tolerance."""
    law = shells.Hooke(alpha=1e3)
    tr = shells.trace(shells.Scene(law, 0.5))
    ds = tr.dataset
    assert tr.inflation.stop_reason == "parameter_bound" and abs(float(ds.area_stretch.max()) - 4.0) < 1e-12
    assert ds.special.values[0] == "pressure_stop" and ds.sizes["point"] < 400
    assert float(ds.curve_error.max()) <= 1e-8 and float(ds.min_tension.min()) > 0
    from test_trace import _no_jumps

    _, ratios, _ = _no_jumps(tr)
    assert np.all(ratios < 2.0), ratios.max()
    limit = shells.critical_state(law, 0.5).area_stretch
    assert abs(ds.attrs["critical_area_stretch"] - limit) <= ds.attrs["critical_area_stretch_error"] + 1e-9
