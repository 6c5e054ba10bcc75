"""Factorisation + one solve: SuperLU against the static condensation of the collocation Jacobian.

    python benchmarks/bench_linsolve.py

(Moved out of tests/test_linsolve.py, where it was a test that was always skipped.)
"""
from __future__ import annotations

import pathlib
import sys
import time

import numpy as np
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg

sys.path.insert(0, str(pathlib.Path(__file__).resolve().parents[1] / "tests"))
from test_linsolve import _jacobian  # noqa: E402

from continuation.collocation.condensation import condensed_solver  # noqa: E402


def timing_table(intervals=(8, 12, 16, 32, 64, 128), degree: int = 4, repeat: float = 0.3) -> str:
    """Factorisation + one solve, SuperLU vs static condensation (neo-Hooke, plain and k = 1)."""
    from continuation.linalg import BorderedAssembler

    def best(function):
        function()
        count, start = 0, time.perf_counter()
        while time.perf_counter() - start < repeat:
            function()
            count += 1
        per = max(count // 5, 3)
        times = []
        for _ in range(5):
            start = time.perf_counter()
            for _ in range(per):
                function()
            times.append((time.perf_counter() - start) / per)
        return 1e6 * min(times)

    lines = [f"{'N':>4} {'n':>5} | {'SuperLU':>8} {'condensed':>9} {'ratio':>6} | "
             f"{'SuperLU k=1':>11} {'condensed':>9} {'ratio':>6}   (microseconds, factorise + solve)"]
    rng = np.random.default_rng(0)
    for n_intervals in intervals:
        disc, jac = _jacobian("neo-hooke", n_intervals, degree, "legendre")
        n = jac.shape[0]
        rows, colind = disc.bvp.jacobian_pattern
        values = jac.data.copy()
        solver = condensed_solver(disc.bvp)
        column = np.zeros(n)
        column[n - 2] = -1.0
        row = rng.standard_normal(n) / np.sqrt(n)
        b, b1 = rng.standard_normal(n), rng.standard_normal(n + 1)
        assembler = BorderedAssembler(n, rows, colind, 1)
        times = [
            best(lambda: sparse_linalg.splu(sparse.csc_matrix((values, rows, colind), shape=(n, n)),
                                            permc_spec="NATURAL").solve(b)),
            best(lambda: solver.factorize(values).solve(b)),
            best(lambda: assembler.factorize(values, column, row, 0.3, "NATURAL").solve(b1)),
            best(lambda: solver.factorize(values, column, row, 0.3).solve(b1)),
        ]
        lines.append(f"{n_intervals:4d} {n:5d} | {times[0]:8.1f} {times[1]:9.1f} {times[0] / times[1]:6.2f} | "
                     f"{times[2]:11.1f} {times[3]:9.1f} {times[2] / times[3]:6.2f}")
    return "\n".join(lines)


if __name__ == "__main__":
    print(timing_table())
