"""Sweeps of independent branches (analysis.sweep): exact points, files, resuming, failures, executors, merging, CLI."""
from __future__ import annotations

import concurrent.futures
import pathlib
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import xarray as xr

import analysis
import shells
from analysis.sweeps import BRANCH_VARIABLES, POINT_VARIABLES, parse_values
from droploon.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
LAWS = [shells.NeoHooke(alpha=1.0), shells.NeoHooke(alpha=10.0)]
RHOS = (0.4, 0.8)
VALUES = (1.2, 1.5)
SMALL = dict(stretch_values=VALUES, stretch_max=1.5, deflate=False, progress=False)
BOOKKEEPING = ("branch_elapsed", "branch_cpu", "branch_finished")


def serial():
    """An in-process executor (one thread: the compiled BVPs are not re-entrant)."""
    return concurrent.futures.ThreadPoolExecutor(max_workers=1)


class Counting(concurrent.futures.ThreadPoolExecutor):
    """A one-thread executor that records the branches submitted to it."""

    def __init__(self):
        super().__init__(max_workers=1)
        self.submitted = []

    def submit(self, fn, task, *args, **kwargs):
        self.submitted.append((task["alpha"], task["capillary_ratio"]))
        return super().submit(fn, task, *args, **kwargs)


def test_parse_values():
    assert parse_values("1,10") == [1.0, 10.0]
    assert parse_values("0.05:0.95:19") == pytest.approx(list(np.linspace(0.05, 0.95, 19)), abs=0)
    assert parse_values("2:2:1") == [2.0]
    for bad in ("1:2", "1:2:0", "a,b"):
        with pytest.raises(ValueError):
            parse_values(bad)


@pytest.fixture(scope="module")
def small_sweep(tmp_path_factory):
    path = tmp_path_factory.mktemp("sweep") / "sweep.nc"
    with serial() as pool:
        ds = analysis.sweep(LAWS, RHOS, executor=pool, out=path, **SMALL)
    return ds, path


def test_a_sweep_holds_the_exact_points_of_its_branches(small_sweep):
    ds, _ = small_sweep
    assert ds.pressure.dims == ("alpha", "capillary_ratio", "area_stretch") and ds.pressure_maximum.dims == ("alpha", "capillary_ratio")
    assert list(ds.area_stretch.values) == list(VALUES) and list(ds.alpha.values) == [1.0, 10.0]
    assert set(POINT_VARIABLES) | set(BRANCH_VARIABLES) <= set(ds.data_vars)
    assert all(ds[name].attrs.get("units") for name in POINT_VARIABLES)
    assert (ds.branch_status.values == "done").all()
    # the values are those of the branch at the exact stretch value, not interpolated
    branch = shells.trace(shells.Scene(shells.NeoHooke(alpha=10.0), 0.8), stretch_max=1.5, deflate=False, stretch_values=VALUES).dataset
    i = int(np.flatnonzero(branch.area_stretch.values == 1.2)[0])
    cell = ds.sel(alpha=10.0, capillary_ratio=0.8, area_stretch=1.2)
    for name in ("pressure", "s0_star", "lambda_s_cap", "Q", "error_estimate", "anisotropy_mean"):
        assert float(cell[name]) == float(branch[name][i]), name
    assert float(cell.sphere_pressure) == pytest.approx(float(shells.analytic.sphere_pressure(shells.NeoHooke(alpha=10.0), 1.2)), rel=1e-15)
    assert np.isnan(ds.critical_area_stretch.values).all()  # no deflation traced


def test_a_sweep_hands_back_its_traced_branches_on_request():
    branches: dict = {}
    with serial() as pool:
        ds = analysis.sweep(LAWS[1], RHOS[:1], executor=pool, branches=branches, **SMALL)
    assert list(branches) == [(10.0, RHOS[0])]
    branch = branches[(10.0, RHOS[0])]
    for value in VALUES:  # the sweep's cells are the branch's exact points
        i = int(np.flatnonzero(branch.area_stretch.values == value)[0])
        assert float(ds.pressure.sel(alpha=10.0, capillary_ratio=RHOS[0], area_stretch=value)) == float(branch.pressure[i])
    assert "dataset" not in ds.attrs and "r" in branch  # profiles included; nothing of it leaks into the sweep


def test_a_sweep_written_and_read_back_is_identical(small_sweep):
    ds, path = small_sweep
    with xr.open_dataset(path) as stored:
        xr.testing.assert_identical(stored.load(), ds)


def test_a_finished_sweep_is_not_recomputed(small_sweep):
    ds, path = small_sweep
    pool = Counting()
    with pool:
        again = analysis.sweep(LAWS, RHOS, executor=pool, out=path, **SMALL)
    assert pool.submitted == []
    xr.testing.assert_identical(again, ds)
    with pytest.raises(ValueError, match="other capillary_ratio"):
        analysis.sweep(LAWS, (0.4,), executor=serial(), out=path, **SMALL)
    with pytest.raises(ValueError, match="stretch_max"):
        analysis.sweep(LAWS, RHOS, executor=serial(), out=path, **{**SMALL, "stretch_max": 1.6})


KILLED = """
import concurrent.futures, os, signal, sys, threading
import analysis.sweeps as sweeps
import analysis, shells

out = sys.argv[1]
written = threading.Semaphore(0)
write = sweeps._Store.write

def counted(self):  # count the writes of the sweep (each one after a finished branch)
    write(self)
    written.release()

sweeps._Store.write = counted

class KillAfterTwo(concurrent.futures.ThreadPoolExecutor):
    def submit(self, fn, task):
        def run(task):
            if task["capillary_ratio"] == {third}:
                # the third branch: once the first two are written, die as from SIGKILL
                assert written.acquire(timeout=120) and written.acquire(timeout=120)
                os.kill(os.getpid(), signal.SIGKILL)
            return fn(task)
        return super().submit(run, task)

with KillAfterTwo(max_workers=1) as pool:
    analysis.sweep([shells.NeoHooke(alpha=1.0)], {rhos}, stretch_values={values}, stretch_max=1.5, deflate=False,
                   progress=False, executor=pool, out=out)
"""


@pytest.mark.slow
def test_a_sweep_killed_half_way_resumes_without_recomputing_finished_branches(tmp_path):
    rhos = (0.3, 0.5, 0.7, 0.9)
    path = tmp_path / "killed.nc"
    script = textwrap.dedent(KILLED).format(third=rhos[2], rhos=rhos, values=VALUES)
    run = subprocess.run([sys.executable, "-c", script, str(path)], cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert run.returncode == -9, run.stderr  # killed by SIGKILL
    with xr.open_dataset(path) as ds:
        before = ds.load()
    assert list(before.branch_status.values[0]) == ["done", "done", "pending", "pending"]
    pool = Counting()
    with pool:
        after = analysis.sweep([shells.NeoHooke(alpha=1.0)], rhos, executor=pool, out=path, **SMALL)
    assert sorted(pool.submitted) == [(1.0, 0.7), (1.0, 0.9)]  # only the unfinished ones
    assert (after.branch_status.values == "done").all()
    finished = before.isel(capillary_ratio=[0, 1])
    xr.testing.assert_identical(after.isel(capillary_ratio=[0, 1]), finished)  # kept as they were, timestamps included


def test_a_failing_branch_is_reported_and_the_others_are_kept(monkeypatch):
    real = shells.trace

    def flaky(scene, **kwargs):
        if scene.capillary_ratio == 0.8 and scene.model.alpha == 10.0:
            raise RuntimeError("the solver exploded")
        return real(scene, **kwargs)

    monkeypatch.setattr(shells, "trace", flaky)
    with serial() as pool:
        ds = analysis.sweep(LAWS, RHOS, executor=pool, **SMALL)
    status = ds.branch_status.sel(alpha=10.0, capillary_ratio=0.8)
    assert str(status.values) == "failed"
    assert str(ds.branch_reason.sel(alpha=10.0, capillary_ratio=0.8).values) == "RuntimeError: the solver exploded"
    assert np.isnan(ds.pressure.sel(alpha=10.0, capillary_ratio=0.8).values).all()
    others = ds.branch_status.values != "failed"
    assert others.sum() == 3 and (ds.branch_status.values[others] == "done").all()
    assert np.isfinite(ds.pressure.values[others]).all()


def test_a_branch_that_stops_short_is_incomplete_with_its_reason():
    with serial() as pool:
        ds = analysis.sweep([shells.NeoHooke(alpha=1.0)], (0.5,), stretch_values=(1.02, 1.5), stretch_max=1.5, deflate=False,
                            progress=False, executor=pool, max_steps=3)
    assert str(ds.branch_status.values[0, 0]) == "incomplete"
    assert "max_steps" in str(ds.branch_reason.values[0, 0])
    assert np.isfinite(float(ds.pressure[0, 0].sel(area_stretch=1.02))) and np.isnan(float(ds.pressure[0, 0].sel(area_stretch=1.5)))


def test_merging_sweeps_is_one_call(small_sweep, tmp_path):
    full, path = small_sweep
    with serial() as pool:
        part = analysis.sweep([LAWS[0]], RHOS, executor=pool, out=tmp_path / "a.nc", **SMALL)
    merged = analysis.merge_sweeps(tmp_path / "a.nc", full.sel(alpha=[10.0]))
    data = [name for name in merged.data_vars if name not in BOOKKEEPING]
    xr.testing.assert_identical(merged[data], full[data])
    # a done cell wins over a failed one, wherever it comes from
    failed = part.copy(deep=True)
    failed["branch_status"][:] = "failed"
    failed["pressure"][:] = np.nan
    again = analysis.merge_sweeps(failed, part)
    xr.testing.assert_identical(again[data], part[data])
    # more stretch values in one sweep: the union, nan where a sweep has none
    wider = analysis.merge_sweeps(part, full.sel(alpha=[10.0], area_stretch=[1.5]).assign_coords(area_stretch=[1.4]))
    assert list(wider.area_stretch.values) == [1.2, 1.4, 1.5] and np.isnan(wider.pressure.sel(alpha=1.0, area_stretch=1.4)).all()


@pytest.mark.slow
def test_the_default_process_pool_gives_the_same_sweep(small_sweep):
    full, _ = small_sweep
    ds = analysis.sweep(LAWS, RHOS, workers=2, **SMALL)
    data = [name for name in ds.data_vars if name not in BOOKKEEPING]
    xr.testing.assert_identical(ds[data], full[data])


@pytest.mark.slow
def test_a_dask_local_cluster_is_a_drop_in(small_sweep):
    distributed = pytest.importorskip("distributed")
    full, _ = small_sweep
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            ds = analysis.sweep(LAWS, RHOS, executor=client, **SMALL)
    data = [name for name in ds.data_vars if name not in BOOKKEEPING]
    xr.testing.assert_identical(ds[data], full[data])


@pytest.mark.slow
def test_cli_sweep_and_map(tmp_path, capsys):
    out = tmp_path / "sweep.nc"
    code = main(["sweep", "--model", "neo-hooke", "--alpha", "10", "--rho", "0.4:0.8:2", "--stretch-values", "1.2,1.5",
                 "--stretch-max", "1.5", "--no-deflate", "--out", str(out), "--workers", "1", "--quiet"])
    assert code == 0 and out.exists()
    assert "2 branches (2 done)" in capsys.readouterr().out
    for quantity in ("Q", "Q_estimate", "sphere_error", "s0_star", "lambda_s_cap"):
        png = tmp_path / f"{quantity}.png"
        assert main(["map", str(out), "--quantity", quantity, "--out", str(png)]) == 0
        assert png.stat().st_size > 1000 and png.with_suffix(".nc").exists()
    assert main(["map", str(out), "--quantity", "Q", "--out", str(out.with_suffix(".png"))]) == 2  # would overwrite the sweep
    assert "overwrite the sweep" in capsys.readouterr().err
    assert main(["map", str(out), "--quantity", "nonsense", "--out", str(tmp_path / "x.png")]) == 2
    with pytest.raises(SystemExit):
        main(["sweep", "--rho", "0.4:0.8", "--stretch-values", "1.2", "--out", str(tmp_path / "y.nc")])


def test_sweep_arguments_are_checked():
    with pytest.raises(ValueError, match="more than alpha"):
        analysis.sweep([shells.NeoHooke(alpha=1.0), shells.Hooke(alpha=2.0)], RHOS, **SMALL)
    with pytest.raises(ValueError, match="capillary_ratios"):
        analysis.sweep(LAWS, (0.0, 0.5), **SMALL)
    with pytest.raises(ValueError, match="deflate"):
        analysis.sweep(LAWS, RHOS, stretch_values=(0.9, 1.2), stretch_max=1.5, deflate=False, progress=False)
    with pytest.raises(ValueError, match="above stretch_max"):
        analysis.sweep(LAWS, RHOS, stretch_values=(1.2, 2.0), stretch_max=1.5, progress=False)
    start = time.perf_counter()
    with pytest.raises(ValueError):
        analysis.sweep(LAWS, RHOS, stretch_values=(), progress=False)
    assert time.perf_counter() - start < 1.0  # checked before any work
