"""Record, don't recompute: a branch dataset is built from what was recorded when each point was computed."""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import shells
import shells.branch as branch_module
from continuation import SpecialKind
from continuation.collocation import CompiledBVP


def test_building_the_dataset_solves_and_evaluates_nothing(monkeypatch):
    original = branch_module.branch_dataset if hasattr(branch_module, "branch_dataset") else None
    import shells.branch_data as branch_data

    build = branch_data.branch_dataset
    calls = []

    def guarded(*args, **kwargs):
        def forbidden(*a, **k):
            raise AssertionError("the dataset builder must not solve or evaluate the BVP")

        with monkeypatch.context() as m:
            m.setattr(branch_module, "solve_discretised", forbidden)
            m.setattr(branch_module, "estimate_errors_at", forbidden)
            m.setattr(branch_module, "profile_on_grid", forbidden)
            m.setattr(CompiledBVP, "output_values", forbidden)
            m.setattr(ca.Function, "__call__", forbidden)  # no CasADi evaluation either
            m.setattr(ca.Function, "call", forbidden)
            calls.append(1)
            return build(*args, **kwargs)

    monkeypatch.setattr(branch_data, "branch_dataset", guarded)
    assert original is None or original is build
    ds = shells.trace(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), stretch_max=2.0).dataset
    assert calls == [1]
    assert np.all(np.isfinite(ds.lambda_s.values)) and np.all(np.isfinite(ds.pressure_volume_slope.values))


def test_polished_special_points_carry_their_own_records():
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=10.0), 0.9), stretch_max=2.0)
    ds = tr.dataset
    i = list(ds.special.values).index("pressure_stop")
    # the exact end is re-solved under pressure control: its profile is the re-solved state's
    assert abs(float(ds.pressure[i]) - 1e-6) < 1e-15
    sol = shells.solve(shells.Scene(shells.NeoHooke(alpha=10.0), 0.9), area_stretch=float(ds.area_stretch[i]),
                       discretisation=shells.Discretisation(int(ds.intervals[i]) * 2), raise_on_failure=False)
    if sol.converged:
        assert abs(float(ds.lambda_s.values[i, -1]) - float(sol.profile.lambda_s.values[-1])) < 1e-6
    for point in tr.deflation.points:
        if point.special is not None:
            assert point.special.p == pytest.approx(point.p, abs=0.0)  # the label follows the polished point


def test_the_branch_file_written_without_xarray_reads_back_as_the_dataset(tmp_path):
    import xarray as xr

    tr = shells.trace(shells.Scene(shells.CompressibleNeoHooke(alpha=2.0), 0.6), stretch_max=1.6)
    tr.to_netcdf(tmp_path / "table.nc")  # netCDF4 only
    tr.dataset.to_netcdf(tmp_path / "xarray.nc")
    with xr.open_dataset(tmp_path / "table.nc") as a, xr.open_dataset(tmp_path / "xarray.nc") as b:
        xr.testing.assert_identical(a.load(), b.load())
        assert "area_stretch" in a.coords and a.special.dtype.kind in "OU"


def test_polished_special_points_carry_the_tangent_of_their_own_mesh():
    """A point re-solved on another mesh (pressure targets, the end at DeltaP_hat = 1e-6) has its
    monitor slopes from the tangent system there: dV/dlambda_A and dP/dlambda_A agree with an
    independent fine solve (the prolongated tangent gave dV/ds the wrong sign at the end point
    of the rho = 0.1 branches, and so a wrong stability flag)."""
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), 0.1)
    tr = shells.trace(scene, stretch_max=1.2)
    checked = 0
    for pt in tr.deflation.points:
        if not (pt.is_special(SpecialKind.TARGET, "pressure") or pt.is_special(SpecialKind.EVENT, "pressure_low")):
            continue
        fine = shells.solve(scene, area_stretch=pt.p, discretisation=shells.Discretisation(96, 5)).sensitivity()
        dv, dp = pt.monitor_slopes["volume_stretch"] / pt.tangent[-1], pt.monitor_slopes["pressure"] / pt.tangent[-1]
        assert dv > 0 and fine["volume_stretch"] > 0
        assert abs(dp - fine["pressure"]) <= 1e-5 * abs(fine["pressure"])
        # dV/dlambda_A steepens towards the critical stretch and depends on the mesh there
        assert abs(dv - fine["volume_stretch"]) <= 2e-2 * abs(fine["volume_stretch"])
        checked += 1
    assert checked >= 4
    ds = tr.dataset
    assert bool(ds.stable_pressure_control.values[0]), "the end point at DeltaP_hat = 1e-6 is stable (dP/dV > 0)"
