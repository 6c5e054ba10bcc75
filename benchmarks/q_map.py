"""Benchmark: the Q map (paper Fig. 9d) of one alpha from full solutions, 1 vs 2 workers, time vs grid size.

    python benchmarks/q_map.py              # ~2-3 min on the 2-core machine

The map is ``analysis.sweep`` over rho x lambda_A (inflation only: the map needs no
deflation) with the stretch values solved exactly on every branch, followed by
``analysis.q_map``.  Runs with 1 and 2 workers are interleaved (2, 1, 2, 1) so that drifts of the
shared machine hit both alike; the speed-up is the ratio within each pair.  Writes
``benchmarks/out/q_map.md``, ``q_map.json`` and the map of the full grid ``qmap_alpha10.nc``.
"""
from __future__ import annotations

import json
import os
import time

import numpy as np
from common import OUT

import analysis
import shells

ALPHA = 10.0
GRIDS = [(5, 10), (10, 20), (19, 40)]  # (rho values, lambda_A values)


def grid(n_rho: int, n_area: int):
    return np.linspace(0.05, 0.95, n_rho), np.linspace(1.1, 10.0, n_area)


def run(n_rho: int, n_area: int, workers: int):
    rhos, areas = grid(n_rho, n_area)
    started, cpu = time.perf_counter(), time.process_time()
    sweep = analysis.sweep([shells.NeoHooke(alpha=ALPHA)], rhos, stretch_values=areas, stretch_max=10.0, deflate=False,
                           workers=workers, progress=False)
    qmap = analysis.q_map(sweep)
    wall = time.perf_counter() - started
    done = int((sweep.branch_status.values == "done").sum())
    return {"rho": n_rho, "lambda_A": n_area, "workers": workers, "wall_s": wall, "parent_cpu_s": time.process_time() - cpu,
            "branch_s_total": float(np.nansum(sweep.branch_elapsed.values)), "branch_cpu_total": float(np.nansum(sweep.branch_cpu.values)),
            "load_average": os.getloadavg()[0], "branches_done": done,
            "max_Q_error": float(np.nanmax(sweep.Q_error.values)), "finite": int(np.isfinite(qmap.Q.values).sum())}, qmap


def main() -> None:
    OUT.mkdir(exist_ok=True)
    results = []
    full = None
    for workers in (2, 1, 2, 1):  # interleaved
        record, qmap = run(19, 40, workers)
        results.append(record)
        full = qmap
        print(record, flush=True)
    for n_rho, n_area in GRIDS[:-1]:
        for workers in (2, 1):
            record, _ = run(n_rho, n_area, workers)
            results.append(record)
            print(record, flush=True)
    from shells.io import write_netcdf

    write_netcdf(full, OUT / "qmap_alpha10.nc")
    pairs = [(results[i], results[i + 1]) for i in (0, 2)]
    lines = [
        f"# Q map benchmark (alpha = {ALPHA:g}, neo-Hooke, inflation to lambda_A = 10, tol 1e-8)",
        "",
        f"machine: {os.cpu_count()} CPUs; runs interleaved 2, 1, 2, 1 workers on the 19 x 40 grid",
        "",
        "| grid (rho x lambda_A) | workers | wall (s) | sum of branch wall times (s) | sum of branch CPU times (s) | load average after | max Q error estimate |",
        "|---|---|---|---|---|---|---|",
    ]
    for r in results:
        lines.append(f"| {r['rho']} x {r['lambda_A']} | {r['workers']} | {r['wall_s']:.2f} | {r['branch_s_total']:.2f} | "
                     f"{r['branch_cpu_total']:.2f} | {r['load_average']:.1f} | {r['max_Q_error']:.1e} |")
    lines += ["", "speed-up 1 -> 2 workers (same pair): " + ", ".join(f"{a['wall_s'] and b['wall_s'] / a['wall_s']:.2f}" for a, b in pairs)]
    (OUT / "q_map.md").write_text("\n".join(lines) + "\n")
    (OUT / "q_map.json").write_text(json.dumps(results, indent=1))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
