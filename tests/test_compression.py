"""Every law's branch ends where its physics ends: a membrane cannot carry compression (it wrinkles).

The onset of compression (the smallest tension on the contour reaching zero) is located by Newton
as an event (label ``compression_onset``); the branch stops there with the stop reason
``compression`` and reports no critical stretch.
"""
from __future__ import annotations

import numpy as np
import pytest

import shells
from droploon.cli import main


@pytest.fixture(scope="module")
def nonlinear_hooke():
    # the capsule-code Hooke law deflates into circumferential compression long before DeltaP -> 0
    return shells.trace(shells.Scene(shells.NonlinearHooke(alpha=1.0), 0.7), stretch_max=1.5)


def test_the_onset_of_compression_is_located_and_ends_the_branch(nonlinear_hooke):
    tr = nonlinear_hooke
    ds = tr.dataset
    assert ds.attrs["deflation_stop_reason"] == "compression"
    last = tr.deflation.points[-1]
    assert last.is_special("event", "compression_onset") and last.special.located
    i = int(np.argmin(ds.area_stretch.values))
    assert ds.special.values[i] == "compression_onset"
    # located where the smallest tension vanishes; nothing stored is in compression
    assert abs(float(ds.min_tension[i])) <= 1e-6
    assert float(ds.min_tension.min()) >= -1e-6
    assert np.all(ds.min_tension.values[ds.area_stretch.values > float(ds.area_stretch[i])] > 0)
    # a state in compression exists just below (the membrane equations continue into it)
    sol = shells.solve(tr.scene, area_stretch=float(ds.area_stretch[i]) * 0.99, raise_on_failure=False)
    assert sol.min_tension < 0
    assert np.isnan(ds.attrs["critical_area_stretch"]) and "compression" in ds.attrs["critical_note"]


def test_the_summary_and_the_cli_say_which_end_was_reached(nonlinear_hooke, tmp_path, capsys):
    text = nonlinear_hooke.summary()
    assert "onset of compression" in text and "no critical stretch" in text
    code = main(["trace", "--model", "nonlinear-hooke", "--alpha", "1", "--rho", "0.7", "--stretch-max", "1.5",
                 "--quiet", "--out", str(tmp_path / "b.nc")])
    assert code == 0  # compression is where the model ends, not a failure
    assert "deflation reached the onset of compression" in capsys.readouterr().out


def test_tensile_branches_do_not_stop_for_compression():
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), stretch_max=1.5)
    assert tr.dataset.attrs["deflation_stop_reason"] == "event"
    assert np.isfinite(tr.dataset.attrs["critical_area_stretch"])
    assert float(tr.dataset.min_tension.min()) > 0
