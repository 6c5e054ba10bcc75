"""Hard-case stability suite, long version (the fast one is tests/test_hard_cases.py).

Run:  python benchmarks/hard_cases.py   (~5-10 minutes; writes benchmarks/out/hard_cases.md)

For every case it records how the computation ended: converged within tolerance (with the
independent check it passed), or failed with a named reason, and whether anything reported
as converged was wrong (must be zero).
"""
from __future__ import annotations

import pathlib
import time
import traceback

import numpy as np
from tqdm import tqdm

import shells
from continuation import SpecialKind
from shells.laws import law_from_name

OUT = pathlib.Path(__file__).parent / "out"


def cold_start(alpha, rho, area):
    scene = shells.Scene(shells.NeoHooke(alpha=alpha), rho)
    try:
        sol = shells.solve(scene, area_stretch=area)
    except shells.ConvergenceError as exc:
        return "named failure", str(exc)[:120]
    fine = shells.solve(scene, area_stretch=area, discretisation=shells.Discretisation(64, 5)).pressure
    est = sol.error_estimate
    wrong = abs(sol.pressure - fine) > 2 * est + 1e-12 * abs(fine)
    return ("WRONG" if wrong else "converged"), f"P={sol.pressure:.10g} est={est:.1e} true={abs(sol.pressure - fine):.1e}"


def branch(alpha, rho, stretch_max):
    law = shells.NeoHooke(alpha=alpha)
    started = time.perf_counter()
    tr = shells.trace(shells.Scene(law, rho), stretch_max=stretch_max)
    ds = tr.dataset
    wrong = bool(np.any(ds.pressure.values <= 0) or np.any(ds.apex_stress.values <= 0))
    crit, err = ds.attrs.get("critical_area_stretch", np.nan), ds.attrs.get("critical_area_stretch_error", np.nan)
    try:
        limit = shells.critical_state(law, rho).area_stretch
        if np.isfinite(crit) and np.isfinite(err):  # a NaN/inf estimate claims nothing
            wrong |= not abs(crit - limit) <= err + 1e-9
    except ValueError:
        limit = np.nan
    reached = tr.deflation.points[-1].is_special(SpecialKind.EVENT, "pressure_low")
    status = "WRONG" if wrong else ("converged" if reached else f"stopped: {tr.deflation.stop_reason} ({tr.deflation.points[-1].label or 'regular point'})")
    return status, (f"{ds.sizes['point']} pts {time.perf_counter() - started:.1f}s, max curve error {float(ds.curve_error.max()):.1e}, "
                    f"min P {float(ds.pressure.min()):.1e}, lambda_A,c {crit:.10f} +- {err:.1e} (limit {limit:.10f}), N max {int(ds.intervals.max())}")


#: laws of the every-law suite (issue 8): a default-parameter instance of each at a given alpha
LAWS = ("gibbs", "neo-hooke", "compressible-neo-hooke", "hooke", "nonlinear-hooke")


def law_branch(name, alpha, rho, stretch_max=4.0):
    """Trace one branch of any law; physical end, no compressed point, finite error estimates."""
    law = law_from_name(name, alpha)
    started = time.perf_counter()
    tr = shells.trace(shells.Scene(law, rho), stretch_max=stretch_max)
    ds = tr.dataset
    min_tension = float(ds.min_tension.min())
    bad_errors = int(np.count_nonzero(~np.isfinite(ds.error_estimate.values)))
    wrong = min_tension < -1e-6 or float(ds.curve_error.max()) > 1e-6
    ends = f"inflation {tr.inflation.stop_reason}, deflation {tr.deflation.stop_reason}"
    # the flat disc is the physical end of a deflation without a critical stretch (as in tests/test_hard_cases.py)
    flat = str(tr.deflation.stop_reason) == "parameter_bound" and tr.deflation.points[-1].p <= 1.001 * tr.scene.reference.flat_area_stretch
    physical = (tr.deflation.stop_reason in ("event", "compression") or flat) and \
        tr.inflation.stop_reason in ("parameter_bound", "event", "compression")
    status = "WRONG" if wrong else ("converged" if physical and not bad_errors else f"stopped: {ends}")
    crit = ds.attrs.get("critical_area_stretch", np.nan)
    return status, (f"{ends}; {ds.sizes['point']} pts {time.perf_counter() - started:.1f}s, min tension {min_tension:.1e}, "
                    f"max curve error {float(ds.curve_error.max()):.1e}, non-finite estimates {bad_errors}, "
                    f"min P {float(ds.pressure.min()):.1e}, lambda_A,c {crit:.6g}, last label {tr.deflation.points[-1].label!r}")


def main():
    cases = []
    for name in LAWS:
        for alpha in (1e-2, 1e-1, 1, 10, 1e2, 1e3):
            for rho in (0.02, 0.1, 0.5, 0.95):
                cases.append((f"{name} branch to 4 and down", (name, alpha, rho), law_branch))
    for alpha in (1e-3, 1e-2, 1e-1, 1, 10, 1e2, 1e3):
        for rho in (0.01, 0.02, 0.05, 0.5, 0.9):
            for area in (3.0, 10.0, 20.0):
                cases.append(("cold start", (alpha, rho, area), cold_start))
    for alpha in (1e-3, 1e-1, 1, 10, 1e2, 1e3):
        for rho in (0.01, 0.05, 0.5, 0.9):
            cases.append(("branch to 10 and to the critical stretch", (alpha, rho, 10.0), branch))
    rows = []
    for kind, args, fn in tqdm(cases, desc="hard cases"):
        try:
            status, detail = fn(*args)
        except Exception as exc:  # an unexpected exception is a failure of the package: record it
            status, detail = "EXCEPTION", f"{type(exc).__name__}: {exc}"[:200] + " " + traceback.format_exc(limit=1)[-120:]
        rows.append((kind, args, status, detail))
    counts = {}
    for _, _, status, _ in rows:
        counts[status.split(":")[0]] = counts.get(status.split(":")[0], 0) + 1
    lines = ["| case | (alpha, rho, lambda_A) | status | detail |", "|---|---|---|---|"]
    lines += [f"| {k} | {a} | {s} | {d} |" for k, a, s, d in rows]
    lines += ["", "Counts: " + ", ".join(f"{k}: {v}" for k, v in sorted(counts.items()))]
    OUT.mkdir(exist_ok=True)
    (OUT / "hard_cases.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines[-1:]))
    if counts.get("WRONG", 0):
        raise SystemExit("a wrong answer was reported as converged")


if __name__ == "__main__":
    main()
