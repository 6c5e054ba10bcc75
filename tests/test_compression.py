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
    # the onset is resolved: on the mesh with every interval halved the smallest tension there is
    # within 1e-4 of the apex tension of zero (it was -8e-3 of it while the rim was left out)
    from shells.collocation import Discretised
    from shells.solve import DEFAULT_DISCRETISATION, estimate_errors_at

    nodes = np.asarray(last.arrays["mesh"])
    disc = Discretised(tr.scene, DEFAULT_DISCRETISATION.with_mesh(nodes), nodes)
    refined = estimate_errors_at(disc, last.u, last.p)["refined_outputs"]
    assert abs(refined["min_tension"]) <= 1e-4 * abs(refined["apex_stress"])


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


def test_the_rim_is_part_of_the_smallest_tension():
    """The capsule-code Hooke law at alpha = 0.1 on a wide capillary goes into compression at the rim.

    The smallest tension was taken over the collocation points only (Gauss points exclude the
    ends): the rim's circumferential tension went negative unnoticed and the branch deflated to
    DeltaP_hat = 1e-6.  Now the rim counts, the onset is found there, and no
    stored profile (which includes the rim) is compressed beyond the accuracy of the onset.
    """
    tr = shells.trace(shells.Scene(shells.NonlinearHooke(alpha=0.1), 0.95), stretch_max=1.2)
    ds = tr.dataset
    assert ds.attrs["deflation_stop_reason"] == "compression" and ds.special.values[0] == "compression_onset"
    i = int(np.argmin(ds.area_stretch.values))
    sigma_phi = ds.sigma_phi.values[i]
    assert int(np.nanargmin(sigma_phi)) == sigma_phi.size - 1  # the smallest tension sits at the rim
    scale = float(ds.apex_stress[i])
    assert float(np.nanmin(ds.sigma_phi.values)) >= -5e-5 * scale and float(np.nanmin(ds.sigma_s.values)) > 0
    assert float(ds.pressure.min()) > 1e-3  # it stopped long before DeltaP_hat -> 0


@pytest.mark.slow
def test_a_compression_onset_the_refined_mesh_does_not_confirm_is_rejected(monkeypatch):
    """Neo-Hooke alpha = 1e3, rho = 0.5 stays in tension down to DeltaP_hat -> 0.

    On a 16-interval mesh one deflation step near the critical stretch crossed min tension = 0
    (lambda_A = 0.99903, DeltaP_hat = 0.028) where the solution on the mesh with every interval
    halved has min tension 0.025 (0.88 of the apex tension): the branch used to end there as
    "compression" with no critical stretch.  The onset is now rejected, the mesh refined, the
    step retried, and the branch reaches DeltaP_hat = 1e-6 at the critical stretch of the
    independent limit problem.  (The spurious crossing happens with the engine's default
    arclength metric; the stress-scaled one of stiff scenes takes other steps, so the default is
    forced here to exercise the rejection, and the scaled one is checked after.)
    """
    from shells.branch import DroploonProblems

    law = shells.NeoHooke(alpha=1e3)
    with monkeypatch.context() as patch:
        patch.setattr(DroploonProblems, "STRESS_RATIO", np.inf)  # the default metric (weights 1/n)
        tr = shells.trace(shells.Scene(law, 0.5), stretch_max=1.2)
    ds = tr.dataset
    assert tr.deflation.statistics.get("rejected_special", 0) >= 1
    assert ds.attrs["deflation_stop_reason"] == "event" and ds.special.values[0] == "pressure_stop"
    assert float(ds.min_tension.min()) > 0
    limit = shells.critical_state(law, 0.5).area_stretch
    assert abs(ds.attrs["critical_area_stretch"] - limit) <= ds.attrs["critical_area_stretch_error"] + 1e-9
    scaled = shells.trace(shells.Scene(law, 0.5), stretch_max=1.2).dataset
    assert scaled.special.values[0] == "pressure_stop"
    assert abs(scaled.attrs["critical_area_stretch"] - limit) <= scaled.attrs["critical_area_stretch_error"] + 1e-9


def test_an_onset_that_cannot_be_confirmed_is_rejected():
    """Neo-Hooke alpha = 1e-2, rho = 0.5 near its tension-free end: the smallest tension (~0.4
    DeltaP_hat) crossed zero on 16 intervals at DeltaP_hat = 1.6e-6, where the refined problem
    could not be solved to confirm it; the branch ended there as "compression" with no critical
    stretch.  An unconfirmable onset is now rejected like an unconfirmed one: the branch reaches
    DeltaP_hat = 1e-6 and the critical stretch of the independent limit problem."""
    law = shells.NeoHooke(alpha=1e-2)
    tr = shells.trace(shells.Scene(law, 0.5))
    ds = tr.dataset
    assert tr.deflation.statistics.get("rejected_special", 0) >= 1
    assert ds.special.values[0] == "pressure_stop" and not tr.warnings()
    limit = shells.critical_state(law, 0.5).area_stretch
    assert abs(ds.attrs["critical_area_stretch"] - limit) <= ds.attrs["critical_area_stretch_error"] + 1e-9
