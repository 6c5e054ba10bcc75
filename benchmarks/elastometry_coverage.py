"""Coverage of the full-model fit's 2-sigma intervals, and the time of each model (docs/elastometry.md).

For alpha in {0.5, 10} x rho in {0.2, 0.8} (gamma0 = 0.03 N/m, R0 = 1 mm, K = alpha gamma0,
Rn = rho R0), synthetic data of the full model (inflation from lambda_A = 0.95 to 3 across the
pressure maximum, then deflation) with Gaussian noise of 0.5 % of 2 gamma0 / R0 are fitted by
``analysis.elastometry.fit`` (method full, the default multi-start) for ``--seeds`` seeds; the
fraction of (seed, parameter) pairs whose |fitted - true| <= 2 stderr is the coverage (expected
~95 % for Gaussian errors).  Also times one fit of each model on 50 points.

    python benchmarks/elastometry_coverage.py --seeds 50 [--points 30] [--start default|truth]

Writes benchmarks/out/elastometry_coverage.json.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from analysis.elastometry import fit, synthetic_data  # noqa: E402

OUT = Path(__file__).resolve().parent / "out"
GAMMA0, R0 = 0.03, 1e-3


def one(alpha, rho, seed, points, start_at_truth):
    K, rn = alpha * GAMMA0, rho * R0
    noise = 0.005 * 2 * GAMMA0 / R0
    n_up = int(round(points * 0.6))
    data = synthetic_data("neo-hooke", K, GAMMA0, R0, rn, inflation=n_up, deflation=points - n_up, noise=noise, seed=seed)
    start = {"K": K, "gamma0": GAMMA0, "R0": R0} if start_at_truth else None
    t = time.perf_counter()
    result = fit(data, rn, "neo-hooke", "full", start=start)
    seconds = time.perf_counter() - t
    truth = {"K": K, "gamma0": GAMMA0, "R0": R0}
    inside = {n: bool(abs(result.values[n] - truth[n]) <= 2 * result.stderr[n]) for n in truth}
    return {"alpha": alpha, "rho": rho, "seed": seed, "seconds": seconds, "nfev": result.nfev, "inside": inside,
            "relative_error": {n: result.values[n] / truth[n] - 1 for n in truth},
            "relative_stderr": {n: result.stderr[n] / truth[n] for n in truth}, "n": result.n}


def timings():
    data = synthetic_data(noise=0.5, seed=3)
    out = {}
    for method in ("sphere", "sector", "full"):
        fit(data, 4.2e-4, "neo-hooke", method)  # warm-up (compiles the full model)
        t = time.perf_counter()
        r = fit(data, 4.2e-4, "neo-hooke", method)
        out[method] = {"seconds": time.perf_counter() - t, "nfev": r.nfev, "points": r.n}
        if method == "full":
            t = time.perf_counter()
            r2 = fit(data, 4.2e-4, "neo-hooke", method, start=dict(r.values))
            out["full_from_converged_start"] = {"seconds": time.perf_counter() - t, "nfev": r2.nfev}
            start = {"K": 0.3 * 1.02, "gamma0": 0.03 * 0.98, "R0": 1e-3 * 1.005}
            t = time.perf_counter()
            r3 = fit(data, 4.2e-4, "neo-hooke", method, start=start)
            out["full_from_start_2pc_off"] = {"seconds": time.perf_counter() - t, "nfev": r3.nfev}
    return out


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--seeds", type=int, default=50)
    parser.add_argument("--points", type=int, default=30)
    parser.add_argument("--start", choices=("default", "truth"), default="default")
    parser.add_argument("--no-timings", action="store_true")
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    report = {"seeds": args.seeds, "points": args.points, "start": args.start, "cases": []}
    if not args.no_timings:
        report["timings_50_points"] = timings()
        print("timings", json.dumps(report["timings_50_points"]), flush=True)
    for alpha in (0.5, 10.0):
        for rho in (0.2, 0.8):
            runs = []
            for seed in range(args.seeds):
                try:
                    runs.append(one(alpha, rho, seed, args.points, args.start == "truth"))
                except Exception as exc:  # a failed fit counts as not covered
                    runs.append({"alpha": alpha, "rho": rho, "seed": seed, "error": str(exc)})
            ok = [r for r in runs if "inside" in r]
            pairs = [v for r in ok for v in r["inside"].values()]
            coverage = sum(pairs) / (3 * len(runs))
            case = {"alpha": alpha, "rho": rho, "coverage_2sigma": coverage, "failed": len(runs) - len(ok),
                    "mean_seconds": float(np.mean([r["seconds"] for r in ok])) if ok else None,
                    "per_parameter": {n: sum(r["inside"][n] for r in ok) / len(runs) for n in ("K", "gamma0", "R0")},
                    "median_relative_stderr": {n: float(np.median([r["relative_stderr"][n] for r in ok]))
                                               for n in ("K", "gamma0", "R0")} if ok else None,
                    "runs": runs}
            report["cases"].append(case)
            print(f"alpha={alpha} rho={rho}: coverage {coverage:.3f} per parameter {case['per_parameter']} "
                  f"failed {case['failed']} mean {case['mean_seconds']} s", flush=True)
            (OUT / "elastometry_coverage.json").write_text(json.dumps(report, indent=1))
    pairs = [v for c in report["cases"] for r in c["runs"] if "inside" in r for v in r["inside"].values()]
    total = sum(len(c["runs"]) for c in report["cases"]) * 3
    report["coverage_2sigma"] = sum(pairs) / total
    print(f"overall coverage of the 2-sigma intervals: {report['coverage_2sigma']:.3f} ({sum(pairs)}/{total})")
    (OUT / "elastometry_coverage.json").write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
