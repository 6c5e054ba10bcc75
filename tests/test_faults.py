"""Faults and bad input get a clear error or a non-zero exit, checked before the work starts where it can be."""
from __future__ import annotations

import os

import numpy as np
import pytest
import xarray as xr

import shells
from droploon.cli import main
from shells.io import write_netcdf


def _forbid_trace(monkeypatch):
    def forbidden(*args, **kwargs):
        raise AssertionError("the computation must not start")

    monkeypatch.setattr(shells, "trace", forbidden)


@pytest.mark.parametrize("argv", [
    ["trace", "--pressure-stop", "5"],
    ["trace", "--pressure-stop", "1"],
    ["trace", "--out", "/nonexistent-directory/branch.nc"],
    ["trace", "--plot", "/nonexistent-directory/branch.png"],
])
def test_bad_trace_arguments_are_refused_before_any_work(monkeypatch, capsys, argv):
    _forbid_trace(monkeypatch)
    with pytest.raises(SystemExit) as exit_info:
        main(argv + ["--quiet"])
    assert exit_info.value.code == 2
    err = capsys.readouterr().err
    assert ("--pressure-stop" in err and "(0, 1)" in err) or "does not exist" in err


def test_an_output_path_that_is_a_directory_is_refused(tmp_path, monkeypatch, capsys):
    _forbid_trace(monkeypatch)
    with pytest.raises(SystemExit):
        main(["trace", "--out", str(tmp_path), "--quiet"])
    assert "is a directory" in capsys.readouterr().err


def test_a_failed_start_returns_an_empty_branch_with_its_reasons_and_a_nonzero_exit(tmp_path, capsys):
    # alpha = 1e-7: the meridional stretch of a nearly liquid skin is determined to ~1/alpha only
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=1e-7), 0.5))
    assert tr.dataset.sizes["point"] == 0
    assert set(tr.incomplete_ends()) == {"inflation", "deflation"}
    assert "no point computed" in tr.summary() and "start_failed" in tr.summary()
    out = tmp_path / "b.nc"
    assert main(["trace", "--alpha", "1e-7", "--quiet", "--out", str(out)]) == 3
    assert "stopped short" in capsys.readouterr().err
    assert out.exists()  # what was computed (here nothing) is still written, with the reasons
    with xr.open_dataset(out) as ds:
        assert ds.attrs["inflation_stop_reason"] == "start_failed"


def test_netcdf_writes_are_atomic(tmp_path, monkeypatch):
    target = tmp_path / "branch.nc"
    write_netcdf(xr.Dataset({"x": ("p", np.arange(3.0))}), target)
    before = target.read_bytes()

    def interrupted(self, path, *args, **kwargs):
        with open(path, "wb") as handle:
            handle.write(b"partial")
        raise KeyboardInterrupt

    monkeypatch.setattr(xr.Dataset, "to_netcdf", interrupted)
    with pytest.raises(KeyboardInterrupt):
        write_netcdf(xr.Dataset({"x": ("p", np.arange(5.0))}), target)
    assert target.read_bytes() == before  # the previous file survives
    assert sorted(os.listdir(tmp_path)) == ["branch.nc"]  # and no temporary file is left behind
