"""The core redesign keeps every number: values recorded before it (tests/baseline/make_baseline.py).

For the twelve paper branches (neo-Hooke, alpha in {0.1, 0.5, 1, 10}, rho in {0.1, 0.5, 0.9}) the
pressure maxima, critical stretches and the exact sample points (lambda_A = 1.5, 2, 3, 4, the
reference state and the pressure targets of the deflation) agree to <= 1e-12; so do single
solves of every law under area, volume and pressure control.

The redesign (issue 7) kept every number bitwise.  The kernel evaluation of the collocation
system (issue 8: kernels built once per law type and degree and mapped over the intervals)
changes Jacobian entries at the rounding level (1e-17); a solve converged to its Newton
tolerance moves within that tolerance.  The points of the deflation that are re-solved under
pressure control (``pressure=...`` targets and ``pressure_stop``, Newton tolerance 1e-11) are
therefore compared to :data:`POLISH_TOL` in the quantities they do not fix (volume, apex
stress); measured: <= 8.2e-12.  Everything else still agrees to <= 1.5e-13.
"""
from __future__ import annotations

import json
import pathlib
import warnings

import numpy as np
import pytest

import shells

BASELINE = json.loads((pathlib.Path(__file__).parent / "baseline" / "baseline.json").read_text())
TOL = 1e-12
#: the Newton tolerance (1e-11) of the pressure-controlled re-solve of the deflation's exact points
POLISH_TOL = 1e-11
SAMPLE_PREFIXES = ("area_stretch=", "pressure=", "stretch_max", "reference", "pressure_maximum", "pressure_stop")
LAWS = {
    "gibbs": lambda: shells.Gibbs(alpha=1.0),
    "neo-hooke": lambda: shells.NeoHooke(alpha=10.0),
    "compressible-neo-hooke": lambda: shells.CompressibleNeoHooke(alpha=2.0, shear_to_lame=0.3),
    "hooke": lambda: shells.Hooke(alpha=1.0),
    "nonlinear-hooke": lambda: shells.NonlinearHooke(alpha=1.0, poisson=0.4),
}


def _close(a: float, b: float, tol: float = TOL) -> bool:
    return abs(a - b) <= tol * max(1.0, abs(b))


@pytest.fixture(scope="module")
def traced():
    out = {}
    for rec in BASELINE["branches"]:
        scene = shells.Scene(shells.NeoHooke(alpha=rec["alpha"]), rec["rho"])
        out[(rec["alpha"], rec["rho"])] = shells.trace(scene, stretch_max=4.0, stretch_values=(1.5, 2.0, 3.0)).dataset
    return out


@pytest.mark.parametrize("rec", BASELINE["branches"], ids=lambda r: f"alpha={r['alpha']}-rho={r['rho']}")
def test_paper_branch_numbers_are_kept(traced, rec):
    ds = traced[(rec["alpha"], rec["rho"])]
    labels = [str(s) for s in ds.special.values]
    old = {lbl: i for i, lbl in enumerate(rec["special"]) if lbl.startswith(SAMPLE_PREFIXES)}
    new = {lbl: i for i, lbl in enumerate(labels) if lbl.startswith(SAMPLE_PREFIXES)}
    assert set(new) == set(old)
    for label, i_old in old.items():
        i = new[label]
        polished = label.startswith(("pressure=", "pressure_stop"))
        for key in ("area_stretch", "pressure", "volume_stretch", "apex_stress"):
            tol = POLISH_TOL if polished and key in ("volume_stretch", "apex_stress") else TOL
            assert _close(float(ds[key].values[i]), rec[key][i_old], tol), (label, key, float(ds[key].values[i]), rec[key][i_old])
        assert _close(float(ds.lambda_s.values[i, -1]), rec["lambda_s_rim"][i_old]), (label, "lambda_s at the rim")
    assert _close(ds.attrs["critical_area_stretch"], rec["critical_area_stretch"])
    assert ds.attrs["inflation_stop_reason"] == rec["inflation_stop_reason"]
    assert ds.attrs["deflation_stop_reason"] == rec["deflation_stop_reason"]
    for key in ("stable_pressure_control", "stable_volume_control"):
        flags_old = {lbl: rec[key][i] for lbl, i in old.items()}
        flags_new = {lbl: int(ds[key].values[i]) for lbl, i in new.items()}
        # the pressure maximum is marginal under pressure control: recorded before as the sign of a
        # rounding-level slope (1 on 4 of the 12 branches), now reported not stable by definition
        flags_old["pressure_maximum"] = 0 if key == "stable_pressure_control" else flags_old["pressure_maximum"]
        # the end point at DeltaP_hat = pressure_stop is re-solved on another mesh; its tangent was
        # prolongated there (wrong dV/ds: 'unstable' on the three rho = 0.1 branches with alpha <= 1),
        # it now comes from the tangent system on its own mesh: the flag of its neighbour on the branch
        if "pressure_stop" in flags_old and "pressure=1e-05" in flags_old:
            flags_old["pressure_stop"] = flags_old["pressure=1e-05"]
        assert flags_new == flags_old, key


@pytest.mark.parametrize("rec", [r for r in BASELINE["solves"] if r["control"] != "pressure"],
                         ids=lambda r: f"{r['model']}-rho={r['rho']}-{r['control']}={r['value']}")
def test_single_solves_are_kept(rec):
    scene = shells.Scene(LAWS[rec["model"]](), rec["rho"])
    sol = shells.solve(scene, **{rec["control"]: rec["value"]})
    for key in ("pressure", "area_stretch", "volume_stretch", "apex_stress"):
        assert _close(getattr(sol, key), rec[key]), key
    assert _close(float(sol.profile.lambda_s.values[-1]), rec["lambda_s_rim"], 1e-11)
    assert _close(float(sol.profile.sigma_phi.values[len(sol.profile.s0) // 2]), rec["sigma_phi_mid"], 1e-11)
    # the error estimate is a difference of two solutions: its own rounding is ~1e-15 absolute
    assert abs(sol.error_estimate - rec["error_estimate"]) <= 1e-13 + 1e-6 * rec["error_estimate"]


def test_pressure_controlled_solve_is_kept():
    (rec,) = [r for r in BASELINE["solves"] if r["control"] == "pressure"]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = shells.solve(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), pressure=rec["value"])
    assert _close(sol.area_stretch, rec["area_stretch"])
    assert np.allclose([s.area_stretch for s in sol.alternatives], rec["alternatives"], rtol=TOL, atol=0)
