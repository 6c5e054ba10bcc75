"""Wall time of each elastometry model on 50 points (docs/performance.md, "Capillary pressure elastometry").

The data: ``synthetic_data(noise=0.5, seed=S)`` (50 points of the full model: neo-Hookean skin,
alpha = 10, Rn/R0 = 0.42, lambda_A 0.95 -> 3 -> 0.95, 0.5 Pa noise; seed 1 is the built-in
example of ``droploon fit --example``).  Each row is the median of ``--repeats`` fits in this
process after one warm-up fit (which compiles the shape equations); three fitted parameters
(K, gamma0, R0) unless stated.  One core: OPENBLAS_NUM_THREADS=1.

    python benchmarks/elastometry_timing.py [--seeds 1,3] [--repeats 3] [--json out.json]

It uses only the public ``analysis.elastometry.fit`` so that it runs unchanged against an older
checkout (PYTHONPATH=old/checkout python benchmarks/elastometry_timing.py) for before/after ratios.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
if not os.environ.get("PYTHONPATH"):
    sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from analysis.elastometry import fit, synthetic_data  # noqa: E402

RN = 4.2e-4
TRUTH = {"K": 0.3, "gamma0": 0.03, "R0": 1e-3}


def rows(seed: int):
    data = synthetic_data(noise=0.5, seed=seed)
    off = {"K": 0.3 * 1.02, "gamma0": 0.03 * 0.98, "R0": 1e-3 * 1.005}
    converged = fit(data, RN, "neo-hooke", "full")  # warm-up, and the converged values
    return [
        ("sphere, built-in start", lambda: fit(data, RN, "neo-hooke", "sphere")),
        ("sector, built-in start", lambda: fit(data, RN, "neo-hooke", "sector")),
        ("full, built-in start", lambda: fit(data, RN, "neo-hooke", "full")),
        ("full, start 2 % off (K +2 %, gamma0 -2 %, R0 +0.5 %)", lambda: fit(data, RN, "neo-hooke", "full", start=off)),
        ("full, start at the converged values", lambda: fit(data, RN, "neo-hooke", "full", start=dict(converged.values))),
        ("full, gamma0 fixed (2 parameters), built-in start", lambda: fit(data, RN, "neo-hooke", "full", gamma0=0.03)),
    ]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", default="1,3")
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--json")
    args = parser.parse_args()
    out = []
    for seed in (int(s) for s in args.seeds.split(",")):
        for name, run in rows(seed):
            times, result = [], None
            for _ in range(args.repeats):
                t = time.perf_counter()
                result = run()
                times.append(time.perf_counter() - t)
            row = {"seed": seed, "case": name, "median_s": statistics.median(times), "min_s": min(times),
                   "max_s": max(times), "nfev": result.nfev, "rss": result.rss,
                   "K": result.values["K"], "gamma0": result.values["gamma0"], "R0": result.values["R0"]}
            out.append(row)
            print(f"seed {seed} | {name} | {row['median_s']:.2f} s (min {row['min_s']:.2f}, max {row['max_s']:.2f}) | "
                  f"{row['nfev']} evaluations | RSS {row['rss']:.4f} | K {row['K']:.4g}", flush=True)
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
