"""Warm speed of shells.trace against AUTO-07p on AUTO's job, several scenes, one run (issue 8).

Run:  python benchmarks/auto_ratio.py [--repeats 5]      (~1-2 min; needs auto-07p and gfortran,
      otherwise it says how to install them and exits)

The job (issue 8, item 2): from the reference state, inflation to lambda_A = 4 and deflation to
DeltaP_hat = 0.01, neo-Hookean skin.

* ``shells.trace(scene, stretch_max=4, pressure_stop=0.01)`` with the default tolerance
  (curve error <= 1e-8 at every point, an a posteriori estimate at every point and every
  measure recorded), in this process, after one warm-up call (kernels built);
* AUTO-07p (benchmarks/auto07p/run_auto.py), NTST = 20, NCOL = 4, JAC = 1 (analytic
  Jacobian), area and volume as ODE states: an inflation run to lambda_A = 4 plus a deflation
  run to P <= 0.01; the wall time of the two executables (compilation excluded).

The two are interleaved repeat by repeat (the machine is shared and noisy) and the ratio is
that of the medians.  The accuracy of both is reported at lambda_A = 4 against a reference
solve (Discretisation(64, 6), its own estimate printed).  Results in benchmarks/out/auto_ratio.md.
"""
from __future__ import annotations

import argparse
import statistics
import time

import common  # noqa: F401  (puts benchmarks/auto07p on sys.path)
import run_auto

import shells

SCENES = ((1.0, 0.5), (10.0, 0.5), (10.0, 0.9), (0.5, 0.1))
PRESSURE_STOP = 0.01


def _trace(scene):
    return shells.trace(scene, stretch_max=4.0, pressure_stop=PRESSURE_STOP, progress=False)


def _auto(drv, alpha, rho):
    up = drv.inflate(alpha, rho, ntst=20, ncol=4, stretch_max=4.0, user_points=[], jac=1, repeats=1)
    down = drv.deflate(alpha, rho, ntst=20, ncol=4, p_min=PRESSURE_STOP, jac=1, repeats=1)
    return up, down


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    if run_auto.find_auto() is None:
        print(run_auto.INSTALL_HINT)
        return
    drv = run_auto.AutoDroploon()
    rows = []
    for alpha, rho in SCENES:
        scene = shells.Scene(shells.NeoHooke(alpha=alpha), rho)
        tr = _trace(scene)  # warm-up: kernels built
        up, down = _auto(drv, alpha, rho)
        trace_times, auto_times = [], []
        for _ in range(args.repeats):
            t0 = time.perf_counter()
            tr = _trace(scene)
            trace_times.append(time.perf_counter() - t0)
            up, down = _auto(drv, alpha, rho)
            auto_times.append(up.wall_time + down.wall_time)
        ref = shells.solve(scene, area_stretch=4.0, discretisation=shells.Discretisation(64, 6))
        ds = tr.dataset
        at4 = abs(float(ds.area_stretch.values[-1]) - 4.0) < 1e-9
        trace_error = abs(float(ds.pressure.values[-1]) - ref.pressure) if at4 else float("nan")
        auto_error = abs(up.last.P - ref.pressure) if abs(up.last.lambda_A - 4.0) < 1e-6 else float("nan")
        t, a = statistics.median(trace_times), statistics.median(auto_times)
        rows.append(dict(
            scene=f"alpha={alpha:g} rho={rho:g}", trace=t, auto=a, ratio=t / a,
            trace_points=ds.sizes["point"], auto_steps=up.steps + down.steps,
            trace_error=trace_error, trace_estimate=float(ds.curve_error.max()), auto_error=auto_error,
            ref_estimate=ref.error_estimate, trace_end=float(ds.pressure.values[0]), auto_end=down.last.P))
        print(rows[-1], flush=True)
    lines = [f"AUTO's job: inflation to 4 and deflation to DeltaP_hat = {PRESSURE_STOP:g}; medians of "
             f"{args.repeats} interleaved repeats; {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}", "",
             "| scene | shells.trace (ms) | points | AUTO 20x4 JAC=1 (ms) | steps | trace/AUTO | trace error at 4 | "
             "max curve-error estimate | AUTO error at 4 |", "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['scene']} | {1e3 * r['trace']:.0f} | {r['trace_points']} | {1e3 * r['auto']:.0f} | {r['auto_steps']} "
                     f"| {r['ratio']:.2f} | {r['trace_error']:.1e} | {r['trace_estimate']:.1e} | {r['auto_error']:.1e} |")
    text = "\n".join(lines)
    common.OUT.mkdir(exist_ok=True)
    (common.OUT / "auto_ratio.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
