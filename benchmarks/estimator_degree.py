"""A cheaper error estimate? Degree d against d + 1 on the same mesh, against the 2N estimate (issue 8).

Run:  python benchmarks/estimator_degree.py      (~1 min)

At states of four neo-Hookean scenes (from near the critical stretch to lambda_A = 4, on 16 and
36 intervals of degree 4): the true error of DeltaP_hat (against a 160 x 6 solve), the 2N
estimate (``shells.solve.estimate_errors_at``: one Newton step on the mesh with every interval
halved, plus its slope solve) and the degree estimate (one Newton step of the degree d + 1
problem on the same mesh from the interpolated solution), with the time of each (median of 20
calls after a warm-up; generated C where cached: run twice for a fair comparison, the first run
builds the degree-5 kernels in the background).  The true error is only meaningful above ~1e-11
(the reference's own Newton tolerance).  Results in benchmarks/out/estimator_degree.md.
"""
from __future__ import annotations

import statistics
import time
from pathlib import Path

import numpy as np

import shells
from continuation.collocation import factorize_jacobian
from shells.collocation import Discretised
from shells.mesh import Discretisation
from shells.solve import estimate_errors_at

OUT = Path(__file__).parent / "out"
CASES = ((10.0, 0.5, (0.92, 0.95, 1.5, 3.0)), (1.0, 0.1, (0.7, 0.9, 2.0, 4.0)), (0.5, 0.9, (0.6, 1.2, 3.5)),
         (1e-2, 0.5, (0.5, 2.0)))


def degree_estimate(disc, w, area_stretch):
    """|DeltaP_hat(d) - DeltaP_hat(d + 1)| on the same mesh (one Newton step from the interpolation)."""
    coarse = disc.outputs(w, disc.theta("area_stretch", area_stretch))
    d = disc.discretisation
    high = Discretised(disc.scene, Discretisation(d.intervals, d.degree + 1, d.scheme, disc.nodes), disc.nodes)
    w0 = disc.prolongate(w, high)
    theta = high.theta("area_stretch", area_stretch)
    f0, jac = high.evaluate(w0, theta)
    w1 = w0 + factorize_jacobian(jac, high.linear_solver).solve(-f0)
    _, outputs = high.residual_and_outputs(w1, theta)
    return abs(coarse["pressure"] - outputs["pressure"])


def _timed(fn, repeats=20):
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main() -> None:
    lines = ["| alpha | rho | lambda_A | N | true error | 2N estimate (ratio) | degree estimate (ratio) | 2N (ms) | degree (ms) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for alpha, rho, stretches in CASES:
        scene = shells.Scene(shells.NeoHooke(alpha=alpha), rho)
        for area in stretches:
            reference = shells.solve(scene, area_stretch=area, discretisation=shells.Discretisation(160, 6)).pressure
            for intervals in (16, 36):
                sol = shells.solve(scene, area_stretch=area, discretisation=shells.Discretisation(intervals, 4))
                disc, w = sol.discretised, sol.w
                true = abs(sol.pressure - reference)
                e2n = estimate_errors_at(disc, w, area)["pressure"]
                edeg = degree_estimate(disc, w, area)
                t2n = _timed(lambda: estimate_errors_at(disc, w, area))
                tdeg = _timed(lambda: degree_estimate(disc, w, area))
                lines.append(f"| {alpha:g} | {rho:g} | {area:g} | {intervals} | {true:.2e} | {e2n:.2e} ({e2n / true:.2f}) | "
                             f"{edeg:.2e} ({edeg / true:.2f}) | {1e3 * t2n:.2f} | {1e3 * tdeg:.2f} |")
                print(lines[-1], flush=True)
    ratios = [float(row.split("|")[9]) / float(row.split("|")[8]) for row in lines[2:]]
    lines += ["", f"degree / 2N time: median {np.median(ratios):.2f} (min {min(ratios):.2f}, max {max(ratios):.2f}); "
              f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}"]
    OUT.mkdir(exist_ok=True)
    (OUT / "estimator_degree.md").write_text("\n".join(lines) + "\n")
    print(lines[-1])


if __name__ == "__main__":
    main()
