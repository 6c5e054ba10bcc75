"""Continuation speed: engine step time, a 200-point branch, the twelve paper branches.

Run:  python benchmarks/bench_continuation.py   (~2 minutes; writes benchmarks/out/bench_continuation.{json,md})

Measured in one run (ratios are what matter on a shared machine):
1. one continuation step of the engine on the droploon problem (predictor, corrector, fold
   and event checks; no per-point error estimate, no adaptation), alpha = 10, rho = 0.5;
2. a 200-point branch (lambda_A from 1 to 4 with a fixed step) by the engine, by a
   natural-parameter sweep of warm-started ``shells.solve`` calls on the same lambda_A values,
   and by scipy's solve_bvp on a subset of them (scaled to 200);
3. ``shells.trace`` with its per-point error estimates and mesh adaptation: per point, and the
   twelve paper branches (alpha in {0.1, 0.5, 1, 10} x rho in {0.1, 0.5, 0.9}) inflation to 4,
   with and without the deflation to the critical stretch.
"""
from __future__ import annotations

import json
import pathlib
import statistics
import sys
import time

import numpy as np

HERE = pathlib.Path(__file__).parent
sys.path.insert(0, str(HERE))

from common import machine_info  # noqa: E402

import shells  # noqa: E402
from continuation import ContinuationOptions, LocateSettings, NewtonSettings, SpecialKind, continuation  # noqa: E402
from shells.branch import DroploonProblems  # noqa: E402
from shells.solve import Discretised, solve_discretised  # noqa: E402

OUT = HERE / "out"


def engine_branch(scene, ds, stretch_max=4.0, discretisation=None):
    disc = discretisation or shells.DEFAULT_DISCRETISATION
    problems = DroploonProblems(scene, disc, 1e-6)
    start = Discretised(scene, disc)
    problem = problems.problem(disc.intervals)
    options = ContinuationOptions(ds=ds, ds_max=ds, ds_min=1e-8, p_max=stretch_max, max_steps=100000,
                                  fold_monitors=("pressure", "volume_stretch"), permc_spec="NATURAL",
                                  newton=NewtonSettings(tol=1e-9, step_tol=1e-9), locate=LocateSettings(step_tol=1e-9))
    started = time.perf_counter()
    branch = continuation(problem, start.guess(1.0), 1.0, options, theta=problems.theta(start))
    return branch, time.perf_counter() - started


def engine_adaptive_branch(scene, discretisation, stretch_max=4.0):
    """The engine alone with its adaptive step (as AUTO runs), exact points at lambda_A = 1.5 and 4."""
    problems = DroploonProblems(scene, discretisation, 1e-6)
    start = Discretised(scene, discretisation)
    problem = problems.problem(discretisation.intervals)
    options = ContinuationOptions(ds=0.05, ds_max=0.25, ds_min=1e-8, p_max=stretch_max, p_targets=(1.5,),
                                  fold_monitors=("pressure", "volume_stretch"), permc_spec="NATURAL",
                                  newton=NewtonSettings(tol=1e-9, step_tol=1e-9), locate=LocateSettings(step_tol=1e-9))
    started = time.perf_counter()
    branch = continuation(problem, start.guess(1.0), 1.0, options, theta=problems.theta(start))
    elapsed = time.perf_counter() - started
    values = {round(pt.p, 9): pt.monitors["pressure"] for pt in branch.points
              if pt.is_special(SpecialKind.TARGET, "p") or pt.is_special(SpecialKind.BOUND, "p_max")}
    return branch, elapsed, values


def natural_sweep(scene, areas):
    disc = Discretised(scene, shells.DEFAULT_DISCRETISATION)
    w = disc.guess(areas[0])
    started = time.perf_counter()
    pressures = []
    for area in areas:
        sol = solve_discretised(disc, "area_stretch", float(area), w)
        w = sol.w
        pressures.append(sol.pressure)
    return np.array(pressures), time.perf_counter() - started


def main():
    scene = shells.Scene(shells.NeoHooke(alpha=10.0), 0.5)
    results = {"machine": machine_info(), "command": "python benchmarks/bench_continuation.py"}
    engine_branch(scene, 0.05)  # warm-up: builds the CasADi functions
    # 1-2: a branch with ~200 points
    ds = 0.0162
    runs = [engine_branch(scene, ds) for _ in range(5)]
    branch, _ = runs[0]
    n_points = len(branch.points)
    engine_time = statistics.median(t for _, t in runs)
    per_step = engine_time / (n_points - 1)
    areas = branch.p
    sweep_times = [natural_sweep(scene, areas)[1] for _ in range(3)]
    sweep_pressures, _ = natural_sweep(scene, areas)
    engine_pressures = branch.monitors["pressure"]
    results["engine"] = {"points": n_points, "branch_time_s": engine_time, "per_step_ms": 1e3 * per_step,
                         "newton_iterations_per_step": branch.statistics["newton_iterations"] / (n_points - 1)}
    results["natural_sweep"] = {"points": n_points, "time_s": statistics.median(sweep_times),
                                "max_pressure_difference_to_engine": float(np.max(np.abs(sweep_pressures - engine_pressures)))}
    try:
        from solve_bvp_reference import solve_bvp_equilibrium

        subset = areas[:: max(1, n_points // 20)]
        started = time.perf_counter()
        bvp = [solve_bvp_equilibrium(scene.model, 0.5, float(a), tol=1e-8) for a in subset]
        bvp_time = (time.perf_counter() - started) * n_points / len(subset)
        ok = sum(r.converged for r in bvp)
        results["solve_bvp"] = {"points_solved": len(subset), "converged": ok, "time_scaled_to_branch_s": bvp_time}
    except Exception as exc:  # benchmark must not die on the baseline
        results["solve_bvp"] = {"error": repr(exc)}
    # engine with adaptive steps vs AUTO-07p on the same branch (error at lambda_A = 1.5 and 4)
    adaptive = {}
    for label, disc in (("d=4 N=8", shells.Discretisation(8, 4)), ("d=4 N=16 (default)", shells.DEFAULT_DISCRETISATION)):
        engine_adaptive_branch(scene, disc)
        runs = [engine_adaptive_branch(scene, disc) for _ in range(5)]
        branch, _, values = runs[0]
        elapsed = statistics.median(r[1] for r in runs)
        refs = {a: shells.solve(scene, area_stretch=a, discretisation=shells.Discretisation(120, 6)).pressure for a in (1.5, 4.0)}
        error = max(abs(values[round(a, 9)] - refs[a]) / refs[a] for a in refs)
        adaptive[label] = {"points": len(branch.points), "time_s": elapsed, "per_step_ms": 1e3 * elapsed / (len(branch.points) - 1), "max_rel_error": error}
    results["engine_adaptive"] = adaptive
    auto_json = OUT / "work_precision.json"
    if auto_json.exists():
        results["auto_reference"] = "see benchmarks/out/work_precision.md section 3 for AUTO-07p on the same branch"
    # 3: shells.trace, paper branches
    started = time.perf_counter()
    tr = shells.trace(scene, stretch_max=4.0, deflate=False)
    trace_time = time.perf_counter() - started
    results["trace_default_scene_inflation"] = {"points": tr.dataset.sizes["point"], "time_s": trace_time,
                                                "per_point_ms": 1e3 * trace_time / tr.dataset.sizes["point"]}
    grid = [(a, r) for a in (0.1, 0.5, 1.0, 10.0) for r in (0.1, 0.5, 0.9)]
    for deflate in (False, True):
        started = time.perf_counter()
        points = 0
        for alpha, rho in grid:
            points += shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=4.0, deflate=deflate).dataset.sizes["point"]
        results[f"twelve_branches_deflate_{deflate}"] = {"time_s": time.perf_counter() - started, "points": points}
    OUT.mkdir(exist_ok=True)
    (OUT / "bench_continuation.json").write_text(json.dumps(results, indent=2, default=float))
    e, n = results["engine"], results["natural_sweep"]
    lines = [
        f"Command: `{results['command']}`; machine: {results['machine'].get('cpu', '?')}, {results['machine'].get('cpus', '?')} CPUs",
        "",
        "| measurement | value |",
        "|---|---|",
        f"| engine: points of the branch lambda_A 1 -> 4 (fixed step) | {e['points']} |",
        f"| engine: time per step (predictor, corrector, fold/event checks) | {e['per_step_ms']:.2f} ms |",
        f"| engine: Newton iterations per step | {e['newton_iterations_per_step']:.2f} |",
        f"| engine: {e['points']}-point branch | {e['branch_time_s'] * 1e3:.0f} ms |",
        f"| natural sweep of shells.solve on the same lambda_A | {n['time_s'] * 1e3:.0f} ms ({n['time_s'] / e['branch_time_s']:.1f}x the engine) |",
    ]
    if "time_scaled_to_branch_s" in results["solve_bvp"]:
        b = results["solve_bvp"]
        lines.append(f"| scipy solve_bvp on the same points (scaled from {b['points_solved']}, {b['converged']} converged) | "
                     f"{b['time_scaled_to_branch_s']:.1f} s ({b['time_scaled_to_branch_s'] / e['branch_time_s']:.0f}x the engine) |")
    for label, a in results["engine_adaptive"].items():
        lines.append(f"| engine, adaptive step (ds <= 0.25), {label}: branch 1 -> 4 | {a['time_s'] * 1e3:.1f} ms, {a['points']} points, "
                     f"{a['per_step_ms']:.2f} ms/step, max rel. error at lambda_A = 1.5, 4: {a['max_rel_error']:.1e} |")
    t = results["trace_default_scene_inflation"]
    lines += [
        f"| shells.trace (error estimate + adaptation at every point), inflation 1 -> 4 | {t['time_s'] * 1e3:.0f} ms, {t['points']} points, {t['per_point_ms']:.1f} ms/point |",
        f"| twelve paper branches, inflation to 4 | {results['twelve_branches_deflate_False']['time_s']:.2f} s ({results['twelve_branches_deflate_False']['points']} points) |",
        f"| twelve paper branches, inflation to 4 and deflation to DeltaP_hat = 1e-6 | {results['twelve_branches_deflate_True']['time_s']:.2f} s ({results['twelve_branches_deflate_True']['points']} points) |",
    ]
    (OUT / "bench_continuation.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
