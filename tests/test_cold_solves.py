"""No refusal of an existing state: cold solves where Newton from the sector guess fails.

Near the critical stretch the equilibrium is a scaled sphere with a flat collar, far from the
spherical-sector guess; ``shells.solve`` then continues from the reference state with the engine
and polishes (``shells.branch.continue_to``).  States that do not exist are still refused by name.
"""
from __future__ import annotations

import numpy as np
import pytest

import shells

PAPER_GRID = [(a, r) for a in (0.1, 0.5, 1.0, 10.0) for r in (0.1, 0.5, 0.9)]


@pytest.mark.slow
@pytest.mark.parametrize("alpha,rho", PAPER_GRID)
def test_cold_solves_return_the_branch_state_from_near_the_critical_stretch_to_lambda_10(alpha, rho):
    scene = shells.Scene(shells.NeoHooke(alpha=alpha), rho)
    critical = shells.trace(scene, stretch_max=1.1).dataset.attrs["critical_area_stretch"]
    stretches = (critical + 1e-3, 0.5 * (1.0 + critical), 2.0, 10.0)
    ds = shells.trace(scene, stretch_max=10.0, stretch_values=stretches).dataset
    labels = list(ds.special.values)
    for value in stretches:
        i = next(k for k, lbl in enumerate(labels) if lbl == f"area_stretch={value:g}")
        # the same state: to 1e-9 beyond the discretisation errors of the two solutions (the branch
        # adapts its mesh, a solve keeps the requested one), counted at ten times their estimates,
        # the accuracy asked of the error estimates
        pressure_tol = 1e-9 + 10.0 * float(ds.error_estimate[i])
        area_tol = 1e-9 + 10.0 * float(ds.area_stretch_error[i])
        sol = shells.solve(scene, area_stretch=float(ds.area_stretch[i]))  # raises if refused
        assert abs(sol.pressure - float(ds.pressure[i])) <= pressure_tol + 10.0 * sol.error_estimate, value
        assert sol.min_tension > 0
        sol = shells.solve(scene, volume_stretch=float(ds.volume_stretch[i]))
        slopes = sol.sensitivity()  # d/dV at fixed V: dP/dlambda_A = (dP/dV) / (dlambda_A/dV)
        area_error = sol.error_estimate * abs(slopes["area_stretch"] / slopes["pressure"])
        # the branch point's own volume error moves the volume it is solved at
        area_error += float(ds.volume_stretch_error[i]) * abs(slopes["area_stretch"])
        assert abs(sol.area_stretch - float(ds.area_stretch[i])) <= area_tol + 10.0 * area_error, value
        assert sol.min_tension > 0


def test_the_issues_example_is_solved_and_matches_the_branch():
    scene = shells.Scene(shells.NeoHooke(alpha=10), capillary_ratio=0.9)
    sol = shells.solve(scene, area_stretch=0.93)  # refused before: damping fell below 1/64
    ds = shells.trace(scene, stretch_max=1.2, stretch_values=(0.93,)).dataset
    i = list(ds.special.values).index("area_stretch=0.93")
    assert abs(sol.pressure - float(ds.pressure[i])) <= 1e-9
    assert "continuation" in sol.message


def test_states_below_the_critical_stretch_are_still_refused_by_name():
    scene = shells.Scene(shells.NeoHooke(alpha=10), capillary_ratio=0.9)
    with pytest.raises(shells.ConvergenceError, match="critical stretch") as info:
        shells.solve(scene, area_stretch=0.9)
    assert "continuation from the reference state" in str(info.value)
    assert np.isfinite(shells.solve(scene, area_stretch=0.93).pressure)


@pytest.mark.parametrize("gap", [4e-7, 1e-5, 3.6e-4])
def test_pressures_just_below_the_maximum_have_both_equilibria(gap):
    scene = shells.Scene(shells.NeoHooke(alpha=0.5), 0.5)
    ds = shells.trace(scene, stretch_max=1.5, deflate=False).dataset
    i = list(ds.special.values).index("pressure_maximum")
    maximum, at = float(ds.pressure[i]), float(ds.area_stretch[i])
    found = shells.solve_all(scene, pressure=maximum - gap)
    assert len(found) == 2  # refused before within 4e-7 ... 3.6e-4 of the maximum
    low, high = found
    assert low.area_stretch < at < high.area_stretch
    for sol in found:  # the same states as area-controlled solves
        check = shells.solve(scene, area_stretch=sol.area_stretch)
        assert abs(check.pressure - (maximum - gap)) <= 1e-10


def test_pressures_that_have_no_equilibrium_are_refused_by_name():
    scene = shells.Scene(shells.NeoHooke(alpha=0.5), 0.5)
    with pytest.raises(shells.ConvergenceError, match="exceeds the maximum pressure"):
        shells.solve(scene, pressure=1.01)
    for value in (0.0, -0.1):
        with pytest.raises(ValueError, match="must be > 0"):
            shells.solve(scene, pressure=value)
