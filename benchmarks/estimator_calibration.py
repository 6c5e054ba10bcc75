"""How close is the per-point error estimate to the true error?  (issue 8, over the hard-case suite)

Run:  python benchmarks/estimator_calibration.py [--quick] [--points 10]
      (full: the 120 branches of benchmarks/hard_cases.py, ~15-25 min; --quick: 20 of them)

For every branch of the every-law hard-case grid (5 laws x alpha in {1e-2 .. 1e3} x rho in
{0.02, 0.1, 0.5, 0.95}, inflation to lambda_A = 4 and deflation to the branch's physical end)
it takes up to ``--points`` recorded points spread along the branch (special points included)
and compares, at the point's area stretch,

* the recorded estimate ``error_estimate`` = |DeltaP_hat(N) - DeltaP_hat(2N)| (one Newton step
  on the mesh with every interval halved, :func:`shells.solve.estimate_errors_at`), with
* the true error |DeltaP_hat(N) - DeltaP_hat_ref|, DeltaP_hat_ref from a solve on a mesh of 4N
  intervals equidistributed for the solution (the same degree: its own error is ~4^-8 of the
  N one's), converged to 1e-13; the reference is accepted only if its own 2N estimate is below
  5 % of the true error being measured (else the point is reported as "no reference").

Points whose true error is below ``FLOOR`` (1e-13: the solver tolerance, where both numbers are
rounding noise) are counted apart.  The ratio estimate / true error is reported as a
distribution, with the fraction inside [0.1, 10] (the issue's requirement: within 10x) and the
worst points.  Results in benchmarks/out/estimator_calibration.{json,md}.
"""
from __future__ import annotations

import argparse
import json
import pathlib
import time

import numpy as np
from tqdm import tqdm

import shells
from shells.collocation import Discretised, adapted_nodes
from shells.laws import law_from_name
from shells.solve import DEFAULT_DISCRETISATION, estimate_errors_at, solve_discretised

OUT = pathlib.Path(__file__).parent / "out"
LAWS = ("gibbs", "neo-hooke", "compressible-neo-hooke", "hooke", "nonlinear-hooke")
ALPHAS = (1e-2, 1e-1, 1.0, 10.0, 1e2, 1e3)
RHOS = (0.02, 0.1, 0.5, 0.95)
QUICK = [(law, a, r) for law in LAWS for a, r in ((0.1, 0.5), (10.0, 0.95), (1e3, 0.1), (1.0, 0.02))]
#: true errors below this are rounding noise of the solves (tol 1e-12 .. 1e-13)
FLOOR = 1e-13


def _points(trace, count: int):
    """Up to ``count`` recorded points spread along both branches, every special point included."""
    points = [pt for branch in (trace.deflation, trace.inflation) if branch is not None for pt in branch.points]
    special = [pt for pt in points if pt.special is not None]
    regular = [pt for pt in points if pt.special is None]
    pick = np.unique(np.linspace(0, len(regular) - 1, max(count - len(special), 2)).round().astype(int))
    return special + [regular[i] for i in pick if i < len(regular)]


def _reference(scene, disc: Discretised, u: np.ndarray, area: float):
    """(pressure, own estimate) on a mesh of 4N equidistributed intervals, or None."""
    nodes = adapted_nodes(disc, u, 4 * (len(disc.nodes) - 1))
    fine = Discretised(scene, DEFAULT_DISCRETISATION.with_mesh(nodes), nodes)
    sol = solve_discretised(fine, "area_stretch", area, disc.prolongate(u, fine), tol=1e-13, max_iter=40)
    if not sol.converged:
        return None
    return sol.pressure, estimate_errors_at(fine, sol.w, area)["pressure"]


def calibrate(name: str, alpha: float, rho: float, count: int) -> list:
    scene = shells.Scene(law_from_name(name, alpha), rho)
    trace = shells.trace(scene)
    rows = []
    for pt in _points(trace, count):
        nodes = np.asarray(pt.arrays["mesh"])
        disc = Discretised(scene, DEFAULT_DISCRETISATION.with_mesh(nodes), nodes)
        estimate = float(pt.callback_values.get("error_estimate", np.nan))
        pressure = float(disc.outputs(pt.u, disc.theta("area_stretch", pt.p))["pressure"])
        ref = _reference(scene, disc, pt.u, pt.p)
        row = {"law": name, "alpha": alpha, "rho": rho, "area_stretch": float(pt.p), "label": pt.special.label if pt.special is not None else "",
               "intervals": len(nodes) - 1, "estimate": estimate}
        if ref is None:
            row["status"] = "no reference"
        else:
            true = abs(pressure - ref[0])
            row.update(true=true, reference_estimate=ref[1])
            if not np.isfinite(estimate):
                row["status"] = "no estimate"
            elif true < FLOOR:
                row["status"] = "below floor"
            elif not ref[1] <= 0.05 * true:
                row["status"] = "no reference"
            else:
                row["status"], row["ratio"] = "measured", estimate / true
        rows.append(row)
    return rows


def summary(rows: list) -> str:
    ratios = np.array([r["ratio"] for r in rows if r["status"] == "measured"])
    counts = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    lines = [f"points: {len(rows)} (" + ", ".join(f"{k} {v}" for k, v in sorted(counts.items())) + ")"]
    if ratios.size:
        q = np.quantile(ratios, [0.0, 0.05, 0.5, 0.95, 1.0])
        inside = np.mean((ratios >= 0.1) & (ratios <= 10.0))
        lines.append("estimate / true error: min {:.3g}, 5 % {:.3g}, median {:.3g}, 95 % {:.3g}, max {:.3g}".format(*q))
        lines.append(f"within [0.1, 10]: {inside:.3f} ({int(round(inside * ratios.size))} of {ratios.size}); "
                     f"below 0.1 (underestimates): {int(np.sum(ratios < 0.1))}; above 10: {int(np.sum(ratios > 10))}")
        worst = sorted((r for r in rows if r["status"] == "measured"), key=lambda r: abs(np.log(r["ratio"])))[-8:]
        lines += ["", "| law | alpha | rho | lambda_A | label | N | estimate | true error | ratio |", "|---|---|---|---|---|---|---|---|---|"]
        lines += [f"| {r['law']} | {r['alpha']:g} | {r['rho']:g} | {r['area_stretch']:.6g} | {r['label']} | {r['intervals']} "
                  f"| {r['estimate']:.2e} | {r['true']:.2e} | {r['ratio']:.3g} |" for r in reversed(worst)]
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="20 branches instead of 120")
    parser.add_argument("--points", type=int, default=10, help="points per branch (special points added)")
    args = parser.parse_args()
    cases = QUICK if args.quick else [(law, a, r) for law in LAWS for a in ALPHAS for r in RHOS]
    rows, started = [], time.perf_counter()
    for case in tqdm(cases, desc="branches"):
        try:
            rows += calibrate(*case, count=args.points)
        except Exception as exc:  # recorded, not hidden: a failing branch is a finding
            rows.append({"law": case[0], "alpha": case[1], "rho": case[2], "status": f"exception {type(exc).__name__}"})
    text = summary(rows) + f"\n\n{len(cases)} branches, {time.perf_counter() - started:.0f} s"
    OUT.mkdir(exist_ok=True)
    stem = "estimator_calibration" + ("_quick" if args.quick else "")
    (OUT / f"{stem}.json").write_text(json.dumps(rows, indent=1, default=float))
    (OUT / f"{stem}.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
