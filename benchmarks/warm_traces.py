"""Warm traces, timed in one process: for A/B comparisons of two source trees with farm-bench.

Run:  python benchmarks/warm_traces.py [--job auto|twelve] [--repeats N]

* ``auto``: AUTO's job (inflation to lambda_A = 4, deflation to DeltaP_hat = 0.01), neo-Hooke,
  the four scenes of auto_ratio.py;
* ``twelve``: the twelve paper branches (alpha in {0.1, 0.5, 1, 10} x rho in {0.1, 0.5, 0.9}),
  inflation to 4 and deflation to DeltaP_hat = 1e-6.

One warm-up pass (kernels built), then ``repeats`` timed passes; prints the package's path, the
time of each pass and the number of points.  Interleave two trees with::

    farm-bench -n 5 --timeout 1200 --vs "sh -c 'PYTHONPATH=<old tree> exec python warm_traces.py'" \\
        -- sh -c 'PYTHONPATH=<new tree> exec python warm_traces.py'

(run from outside both trees: a tree in the working directory shadows PYTHONPATH).
"""
from __future__ import annotations

import argparse
import time

import shells

JOBS = {
    "auto": ([(1.0, 0.5), (10.0, 0.5), (10.0, 0.9), (0.5, 0.1)], 0.01),
    "twelve": ([(a, r) for a in (0.1, 0.5, 1.0, 10.0) for r in (0.1, 0.5, 0.9)], 1e-6),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--job", choices=sorted(JOBS), default="auto")
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    cases, pressure_stop = JOBS[args.job]
    scenes = [shells.Scene(shells.NeoHooke(alpha=a), r) for a, r in cases]

    def run():
        started, points = time.perf_counter(), 0
        for scene in scenes:
            points += shells.trace(scene, stretch_max=4.0, pressure_stop=pressure_stop).dataset.sizes["point"]
        return time.perf_counter() - started, points

    run()
    for _ in range(args.repeats):
        elapsed, points = run()
        print(f"{shells.__file__} {args.job}: {elapsed:.3f} s, {points} points", flush=True)


if __name__ == "__main__":
    main()
