"""The static condensation in C against NumPy's: factorisations, solves and warm traces (issue 8).

Run:  python benchmarks/condensation_c.py [--pairs 8]      (needs a C compiler; ~2 min)

1. Jacobians of a neo-Hooke solution (alpha = 1, rho = 0.5, lambda_A = 2) on N = 16, 24, 36, 54
   intervals, with zero and one border: the time of a factorisation and of a solve by both
   condensations, and how far their solutions differ (relative, max norm);
2. warm traces of AUTO's job on the four scenes of auto_ratio.py in one process, the C library
   switched on and off between passes (every condensed solver of the process), interleaved.
"""
from __future__ import annotations

import argparse
import gc
import os
import statistics
import time
import timeit

import numpy as np

os.environ.setdefault("DROPLOON_CODEGEN", "1")  # compile the library now if it is not cached

import shells  # noqa: E402
from continuation.collocation import ccondense  # noqa: E402
from continuation.collocation.condensation import CondensedSolver  # noqa: E402


def kernels() -> None:
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), 0.5)
    print("| N | borders | factorise C / NumPy (ms) | solve C / NumPy (ms) | solutions differ by |")
    print("|---|---|---|---|---|")
    for N in (16, 24, 36, 54):
        sol = shells.solve(scene, area_stretch=2.0, discretisation=shells.Discretisation(N, 4))
        disc = sol.discretised
        _, jac = disc.evaluate(sol.w, disc.theta("area_stretch", 2.0))
        c_solver, n_solver = CondensedSolver.from_bvp(disc.bvp), CondensedSolver.from_bvp(disc.bvp, compiled=False)
        n = len(sol.w)
        rng = np.random.default_rng(N)
        for k in (0, 1):
            args = (jac.data,) if k == 0 else (jac.data, rng.standard_normal(n), rng.standard_normal(n), 0.3)
            a, b = c_solver(*args), n_solver(*args)
            rhs = rng.standard_normal(n + k)
            diff = np.max(np.abs(a.solve(rhs) - b.solve(rhs))) / np.max(np.abs(b.solve(rhs)))
            times = [timeit.timeit(f, number=200) / 200 * 1e3 for f in
                     (lambda: c_solver(*args), lambda: n_solver(*args), lambda: a.solve(rhs), lambda: b.solve(rhs))]
            print(f"| {N} | {k} | {times[0]:.3f} / {times[1]:.3f} | {times[2]:.3f} / {times[3]:.3f} | {diff:.1e} |")


def traces(pairs: int) -> None:
    library = ccondense.library()
    scenes = [shells.Scene(shells.NeoHooke(alpha=a), r) for a, r in ((1, 0.5), (10, 0.5), (10, 0.9), (0.5, 0.1))]

    def run(on: bool) -> float:
        for solver in (o for o in gc.get_objects() if isinstance(o, CondensedSolver)):
            solver.library = library if on else None
            solver._plans.clear()
        started = time.perf_counter()
        for scene in scenes:
            shells.trace(scene, stretch_max=4.0, pressure_stop=0.01)
        return time.perf_counter() - started

    run(True), run(False)
    ratios = []
    for _ in range(pairs):
        c, numpy_ = run(True), run(False)
        ratios.append(c / numpy_)
        print(f"AUTO's job, four scenes: C {c:.3f} s, NumPy {numpy_:.3f} s, ratio {c / numpy_:.3f}", flush=True)
    print(f"median ratio C / NumPy: {statistics.median(ratios):.3f} (range {min(ratios):.3f}-{max(ratios):.3f})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=8)
    args = parser.parse_args()
    if ccondense.library() is None:
        print("the C condensation is not available here (no compiler, or DROPLOON_CODEGEN=0)")
        return
    kernels()
    traces(args.pairs)


if __name__ == "__main__":
    main()
