"""Record the numbers the package gives before the core redesign (issue 7), as a JSON fixture.

Run once from the repository root:  python tests/baseline/make_baseline.py
tests/test_baseline.py checks that the package still gives these numbers (<= 1e-12).
"""
from __future__ import annotations

import json
import pathlib
import warnings

import numpy as np

import shells

OUT = pathlib.Path(__file__).with_name("baseline.json")
PAPER_GRID = [(a, r) for a in (0.1, 0.5, 1.0, 10.0) for r in (0.1, 0.5, 0.9)]
SAMPLE_STRETCHES = (1.5, 2.0, 3.0)
LAWS = {
    "gibbs": lambda: shells.Gibbs(alpha=1.0),
    "neo-hooke": lambda: shells.NeoHooke(alpha=10.0),
    "compressible-neo-hooke": lambda: shells.CompressibleNeoHooke(alpha=2.0, shear_to_lame=0.3),
    "hooke": lambda: shells.Hooke(alpha=1.0),
    "nonlinear-hooke": lambda: shells.NonlinearHooke(alpha=1.0, poisson=0.4),
}


def branch_record(alpha: float, rho: float) -> dict:
    tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=4.0, stretch_values=SAMPLE_STRETCHES)
    ds = tr.dataset
    special = [str(s) for s in ds.special.values]
    keys = ("area_stretch", "pressure", "volume_stretch", "apex_stress", "error_estimate",
            "stable_pressure_control", "stable_volume_control")
    return {
        "alpha": alpha, "rho": rho,
        "special": special,
        **{k: [float(v) for v in ds[k].values] for k in keys},
        "lambda_s_rim": [float(v) for v in ds.lambda_s.values[:, -1]],
        "critical_area_stretch": float(ds.attrs["critical_area_stretch"]),
        "critical_area_stretch_error": float(ds.attrs["critical_area_stretch_error"]),
        "inflation_stop_reason": ds.attrs["inflation_stop_reason"],
        "deflation_stop_reason": ds.attrs["deflation_stop_reason"],
    }


def solve_records() -> list:
    out = []
    for name, make in LAWS.items():
        for rho in (0.2, 0.7):
            scene = shells.Scene(make(), rho)
            for control, value in (("area_stretch", 1.3), ("area_stretch", 3.0), ("volume_stretch", 2.0)):
                sol = shells.solve(scene, **{control: value})
                out.append({
                    "model": name, "rho": rho, "control": control, "value": value,
                    "pressure": sol.pressure, "area_stretch": sol.area_stretch, "volume_stretch": sol.volume_stretch,
                    "apex_stress": sol.apex_stress, "error_estimate": sol.error_estimate,
                    "lambda_s_rim": float(sol.profile.lambda_s.values[-1]),
                    "sigma_phi_mid": float(sol.profile.sigma_phi.values[len(sol.profile.s0) // 2]),
                })
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), 0.5)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sol = shells.solve(scene, pressure=1.05)
    out.append({"model": "neo-hooke-alpha1", "rho": 0.5, "control": "pressure", "value": 1.05,
                "pressure": sol.pressure, "area_stretch": sol.area_stretch, "volume_stretch": sol.volume_stretch,
                "apex_stress": sol.apex_stress, "error_estimate": sol.error_estimate,
                "alternatives": [s.area_stretch for s in sol.alternatives]})
    return out


def main() -> None:
    record = {
        "note": "numbers of droploon before the core redesign (commit recorded below); see tests/test_baseline.py",
        "branches": [branch_record(a, r) for a, r in PAPER_GRID],
        "solves": solve_records(),
    }
    OUT.write_text(json.dumps(record, indent=1))
    print(f"wrote {OUT} ({OUT.stat().st_size} bytes)")


if __name__ == "__main__":
    np.seterr(all="ignore")
    main()
