#!/usr/bin/env python3
"""Work-precision benchmark of the droploon solvers: time against the error in DeltaP_hat.

One command (from the repository root)::

    /work/venv/bin/python benchmarks/work_precision.py            # full run (~10-20 min)
    /work/venv/bin/python benchmarks/work_precision.py --quick    # smoke test (< 2 min)

Neo-Hookean droploon, alpha in {1, 10} x rho in {0.05, 0.5, 0.9}, lambda_A in {0.8, 1.5, 4}
(points below the critical stretch, where the sphere tension is <= 0, are skipped and listed).

1. Reference per point: shells.solve with Discretisation(160, 6), checked against the
   multiple-shooting solver (tests/reference_shooting.py, DOP853 at rtol = 1e-13; agreement to
   1e-10 relative is asserted) and against Discretisation(120, 5).  The reference error is the
   larger relative difference.
2. Per equilibrium: median time of repeated solves (after a warm-up call; the CasADi build is
   timed separately) and the relative error in DeltaP_hat, for the package's collocation
   (degree x intervals x mesh, and an adaptive solve: graded mesh, then one or two
   re-equidistributions with shells.collocation.adapt and re-solves), for shooting (rtol) and for
   scipy's solve_bvp (benchmarks/solve_bvp_reference.py, tol).
3. Per branch (lambda_A from 1 to 4): shells.trace (tol), a natural-parameter sweep of
   shells.solve warm-started with ``initial=``, and AUTO-07p (benchmarks/auto07p/run_auto.py,
   states formulation, JAC = 1) at NTST x NCOL; error at lambda_A = 1.5 and 4, time per branch
   and per step.
4. Robustness: inflation reaching lambda_A = 4, and deflation from lambda_A = 1 (ends near the
   critical stretch at positive pressure, stops early, or crosses into negative pressure /
   negative apex stress = a wrong answer).

Outputs in benchmarks/out/: work_precision.json (raw numbers, machine, date, command),
work_precision.png (error against time), work_precision.md (tables); ``--quick`` writes the
same files with the suffix ``_quick``.  AUTO-07p is optional: without it that part is skipped
with a message.
"""
from __future__ import annotations

import argparse
import math
import sys
import time
import traceback
import warnings
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402  (puts tests/ and benchmarks/auto07p/ on sys.path)
from common import OUT, fmt_err, fmt_time, measure, median, rel_err  # noqa: E402
from solve_bvp_reference import solve_bvp_equilibrium  # noqa: E402
from tqdm.auto import tqdm  # noqa: E402

import shells  # noqa: E402
import shells.collocation  # noqa: E402
from shells.collocation import compiled_bvp  # noqa: E402
from shells.solve import solve_discretised  # noqa: E402

TARGET = 1e-8            # accuracy of interest (relative error in DeltaP_hat)
REFERENCE_CHECK = 1e-10  # required agreement of the reference with the shooting solver
REFERENCE = shells.Discretisation(160, 6)
SECOND_REFERENCE = shells.Discretisation(120, 5)

FULL = dict(
    alphas=(1.0, 10.0), rhos=(0.05, 0.5, 0.9), stretches=(0.8, 1.5, 4.0),
    degrees=(2, 3, 4, 5, 6), intervals=(4, 6, 8, 12, 16, 24, 32, 48), meshes=("uniform", "graded"),
    adapt_degrees=(2, 3, 4, 5, 6), adapt_intervals=(4, 6, 8, 12, 16, 24, 32, 48), adapt_passes=2,
    shoot_rtols=(1e-6, 1e-8, 1e-10, 1e-12), bvp_tols=(1e-4, 1e-6, 1e-8, 1e-10),
    trace_tols=(1e-6, 1e-8, 1e-10), sweep_points=(50, 200),
    auto_ntst=(10, 20, 40), auto_ncol=(3, 4, 5), auto_deflate_pmin=(1e-6, 1e-9),
    repeats=5, budget=1.0, branch_repeats=3, branch_budget=3.0, auto_repeats=3, sweep_down_step=0.005,
)
QUICK = dict(
    FULL, alphas=(10.0,), rhos=(0.5,),
    degrees=(3, 4, 5), intervals=(8, 16, 32), adapt_degrees=(4,), adapt_intervals=(8, 16),
    shoot_rtols=(1e-8, 1e-12), bvp_tols=(1e-6, 1e-8), trace_tols=(1e-8,), sweep_points=(50,),
    auto_ntst=(20,), auto_ncol=(4,), auto_deflate_pmin=(1e-6,),
    repeats=2, budget=0.3, branch_repeats=1, branch_budget=1.0, auto_repeats=1,
)

PACKAGE_FAMILIES = ("collocation graded", "collocation uniform", "adaptive x1", "adaptive x2")
FAMILIES = PACKAGE_FAMILIES + ("shooting", "solve_bvp")


def log(msg: str) -> None:
    tqdm.write(msg)
    sys.stdout.flush()


def point_key(alpha, rho, lam) -> str:
    return f"alpha={alpha:g} rho={rho:g} lambda_A={lam:g}"


def scene_of(alpha, rho):
    return shells.Scene(model=shells.NeoHooke(alpha=alpha), capillary_ratio=rho)


# ============================================================================ 1. references
def references(cfg, rs):
    points, skipped = [], []
    grid = [(a, r, lam) for a in cfg["alphas"] for r in cfg["rhos"] for lam in cfg["stretches"]]
    for alpha, rho, lam in tqdm(grid, desc="1/4 references", leave=False):
        law = shells.NeoHooke(alpha=alpha)
        tension = float(law.sphere_tension_from_area(lam))
        if tension <= 0:
            skipped.append({"alpha": alpha, "rho": rho, "lambda_A": lam, "sphere_tension": tension,
                            "reason": f"sphere tension {tension:.3g} <= 0: below the critical stretch"})
            continue
        scene = scene_of(alpha, rho)
        t0 = time.perf_counter()
        fine = shells.solve(scene, area_stretch=lam, discretisation=REFERENCE)
        t1 = time.perf_counter()
        second = shells.solve(scene, area_stretch=lam, discretisation=SECOND_REFERENCE)
        t2 = time.perf_counter()
        shot = rs.shoot_equilibrium(law, rho, lam, rtol=1e-13, atol=1e-14)
        t3 = time.perf_counter()
        shoot_diff = rel_err(shot.pressure, fine.pressure) if shot.converged else math.nan
        second_diff = rel_err(second.pressure, fine.pressure)
        ok = bool(shot.converged and shoot_diff <= REFERENCE_CHECK)
        points.append({
            "key": point_key(alpha, rho, lam), "alpha": alpha, "rho": rho, "lambda_A": lam,
            "pressure": fine.pressure, "pressure_120_5": second.pressure, "pressure_shooting": shot.pressure,
            "apex_stress": fine.apex_stress, "volume_stretch": fine.volume_stretch,
            "shooting_rel_diff": shoot_diff, "second_collocation_rel_diff": second_diff,
            "reference_error": max(shoot_diff, second_diff) if ok else math.nan,
            "shooting_converged": shot.converged, "shooting_message": shot.message,
            "check_passed": ok, "times": {"160x6": t1 - t0, "120x5": t2 - t1, "shooting_1e-13": t3 - t2},
        })
    return points, skipped


# ============================================================================ 2. equilibria
def _record(family, label, config, pt, pressure, converged, warm, times, **extra):
    err = rel_err(pressure, pt["pressure"]) if converged else math.nan
    return dict(family=family, label=label, config=config, point=pt["key"], alpha=pt["alpha"], rho=pt["rho"],
                lambda_A=pt["lambda_A"], pressure=pressure if converged else math.nan, converged=bool(converged),
                error=err, warmup_time=warm, times=times, time=median(times),
                time_min=min(times) if times else math.nan, **extra)


def _failed(family, label, config, pt, exc):
    return dict(family=family, label=label, config=config, point=pt["key"], alpha=pt["alpha"], rho=pt["rho"],
                lambda_A=pt["lambda_A"], pressure=math.nan, converged=False, error=math.nan, warmup_time=math.nan,
                times=[], time=math.nan, message=f"{type(exc).__name__}: {exc}")


def collocation_runs(cfg, points, bar):
    records, builds = [], []
    law_any = shells.NeoHooke(alpha=1.0)
    for d in cfg["degrees"]:
        for n in cfg["intervals"]:
            t0 = time.perf_counter()
            compiled_bvp(law_any, n, d, "legendre")
            builds.append({"degree": d, "intervals": n, "build_time": time.perf_counter() - t0})
            for mesh in cfg["meshes"]:
                disc = shells.Discretisation(n, d, mesh=mesh)
                family = f"collocation {mesh}"
                config = {"degree": d, "intervals": n, "mesh": mesh}
                for pt in points:
                    scene = scene_of(pt["alpha"], pt["rho"])
                    lam = pt["lambda_A"]
                    try:
                        sol, warm, times = measure(
                            lambda: shells.solve(scene, area_stretch=lam, discretisation=disc, raise_on_failure=False),
                            cfg["repeats"], cfg["budget"])
                        records.append(_record(family, f"{mesh} d={d}", config, pt, sol.pressure, sol.converged, warm, times,
                                               iterations=sol.iterations, message=sol.message))
                    except Exception as exc:  # bad input or a crash: a failure, not an abort
                        records.append(_failed(family, f"{mesh} d={d}", config, pt, exc))
                    bar.update()
    return records, builds


def _adaptive_procedure(scene, lam, d, n, passes):
    """Graded solve, then ``passes`` x (adapt the mesh from the solution, re-solve); cumulative times per stage."""
    t0 = time.perf_counter()
    sol = shells.solve(scene, area_stretch=lam, discretisation=shells.Discretisation(n, d), raise_on_failure=False)
    stages = [(time.perf_counter() - t0, sol.pressure, sol.converged)]
    disc, w, ok = sol.discretised, sol.w, sol.converged
    for _ in range(passes):
        if not ok:
            stages.append((math.nan, math.nan, False))
            continue
        new, w0 = shells.collocation.adapt(disc, w)
        s = solve_discretised(new, "area_stretch", lam, w0)
        ok = s.converged
        stages.append((time.perf_counter() - t0, s.pressure, s.converged))
        disc, w = new, s.w
    return stages


def adaptive_runs(cfg, points, bar):
    records = []
    passes = cfg["adapt_passes"]
    for d in cfg["adapt_degrees"]:
        for n in cfg["adapt_intervals"]:
            for pt in points:
                scene = scene_of(pt["alpha"], pt["rho"])
                lam = pt["lambda_A"]
                try:
                    t0 = time.perf_counter()
                    _adaptive_procedure(scene, lam, d, n, passes)  # warm-up
                    warm = time.perf_counter() - t0
                    n_rep = max(1, min(cfg["repeats"], int(cfg["budget"] / max(warm, 1e-9))))
                    runs = [_adaptive_procedure(scene, lam, d, n, passes) for _ in range(n_rep)]
                    for k in range(1, passes + 1):
                        times = [run[k][0] for run in runs]
                        _, pressure, ok = runs[-1][k]
                        records.append(_record(f"adaptive x{k}", f"adaptive x{k} d={d}", {"degree": d, "intervals": n, "passes": k},
                                               pt, pressure, ok, warm, times))
                except Exception as exc:
                    for k in range(1, passes + 1):
                        records.append(_failed(f"adaptive x{k}", f"adaptive x{k} d={d}", {"degree": d, "intervals": n, "passes": k}, pt, exc))
                bar.update()
    return records


def shooting_runs(cfg, points, rs, bar):
    records = []
    for rtol in cfg["shoot_rtols"]:
        for pt in points:
            law = shells.NeoHooke(alpha=pt["alpha"])
            try:
                res, warm, times = measure(lambda: rs.shoot_equilibrium(law, pt["rho"], pt["lambda_A"], rtol=rtol, atol=rtol / 10),
                                           cfg["repeats"], cfg["budget"])
                records.append(_record("shooting", "shooting (DOP853)", {"rtol": rtol, "atol": rtol / 10}, pt, res.pressure,
                                       res.converged, warm, times, nfev=res.nfev, segments=res.segments,
                                       marching_steps=res.marching_steps, message=res.message))
            except Exception as exc:
                records.append(_failed("shooting", "shooting (DOP853)", {"rtol": rtol}, pt, exc))
            bar.update()
    return records


def bvp_runs(cfg, points, bar):
    records = []
    for tol in cfg["bvp_tols"]:
        for pt in points:
            law = shells.NeoHooke(alpha=pt["alpha"])
            try:
                res, warm, times = measure(lambda: solve_bvp_equilibrium(law, pt["rho"], pt["lambda_A"], tol=tol, max_time=20.0),
                                           cfg["repeats"], cfg["budget"])
                rec = _record("solve_bvp", "scipy solve_bvp", {"tol": tol}, pt, res.pressure, res.converged, warm, times,
                              nodes=res.nodes, marching_steps=res.marching_steps, message=res.message)
                rec["within_tol"] = bool(res.converged and rec["error"] <= max(tol, 10 * pt["reference_error"]))
                records.append(rec)
            except Exception as exc:
                records.append(_failed("solve_bvp", "scipy solve_bvp", {"tol": tol}, pt, exc))
            bar.update()
    return records


# ============================================================================ 3. branches
def _at(area, pressure, target):
    i = int(np.argmin(np.abs(np.asarray(area) - target)))
    return float(pressure[i]) if abs(area[i] - target) < 1e-8 else math.nan


def _branch_errors(rec, refs, alpha, rho, p15, p4):
    r15 = refs.get(point_key(alpha, rho, 1.5))
    r4 = refs.get(point_key(alpha, rho, 4.0))
    rec["pressure_1.5"], rec["pressure_4"] = p15, p4
    rec["error_1.5"] = rel_err(p15, r15["pressure"]) if r15 else math.nan
    rec["error_4"] = rel_err(p4, r4["pressure"]) if r4 else math.nan
    errs = [rec["error_1.5"], rec["error_4"]]
    rec["error"] = max(errs) if all(math.isfinite(e) for e in errs) else math.nan
    return rec


def _sweep(scene, grid):
    prev, pressures, last, failure = None, {}, None, None
    for lam in grid:
        sol = shells.solve(scene, area_stretch=float(lam), initial=prev, raise_on_failure=False)
        if not sol.converged:
            failure = (float(lam), sol.message)
            break
        prev, last = sol, float(lam)
        pressures[float(lam)] = sol.pressure
    return pressures, last, failure


def branch_runs(cfg, refs, drv, run_auto, bar):
    records = []
    for alpha in cfg["alphas"]:
        for rho in cfg["rhos"]:
            scene = scene_of(alpha, rho)
            base = dict(alpha=alpha, rho=rho, branch=f"alpha={alpha:g} rho={rho:g}")
            # ---- shells.trace
            for tol in cfg["trace_tols"]:
                rec = dict(base, method="shells.trace", config={"tol": tol}, label=f"shells.trace tol={tol:g}")
                try:
                    tr, warm, times = measure(lambda: shells.trace(scene, stretch_max=4.0, deflate=False, stretch_values=(1.5,), tol=tol),
                                              cfg["branch_repeats"], cfg["branch_budget"])
                    ds = tr.dataset
                    area, pressure = ds.area_stretch.values, ds.pressure.values
                    steps = len(tr.inflation.points) - 1
                    reached = bool(ds.attrs["inflation_stop_reason"] == "parameter_bound" and abs(float(area.max()) - 4.0) < 1e-9)
                    rec.update(warmup_time=warm, times=times, time=median(times), steps=steps,
                               time_per_step=median(times) / max(steps, 1), reached_4=reached,
                               max_intervals=int(ds.intervals.max()), stop=str(ds.attrs["inflation_stop_message"]))
                    _branch_errors(rec, refs, alpha, rho, _at(area, pressure, 1.5), _at(area, pressure, 4.0))
                except Exception as exc:
                    rec.update(reached_4=False, error=math.nan, time=math.nan, failure=f"{type(exc).__name__}: {exc}")
                records.append(rec)
                bar.update()
            # ---- natural-parameter sweep of shells.solve
            for n in cfg["sweep_points"]:
                grid = np.unique(np.concatenate([np.linspace(1.0, 4.0, n), [1.5]]))
                rec = dict(base, method="natural sweep", config={"points": len(grid), "discretisation": "default (16, 4, graded)"},
                           label=f"natural sweep {len(grid)} pts")
                try:
                    (pressures, last, failure), warm, times = measure(lambda: _sweep(scene, grid), cfg["branch_repeats"], cfg["branch_budget"])
                    steps = len(grid) - 1
                    rec.update(warmup_time=warm, times=times, time=median(times), steps=steps,
                               time_per_step=median(times) / steps, reached_4=last == 4.0, last_lambda_A=last,
                               failure=failure)
                    _branch_errors(rec, refs, alpha, rho, pressures.get(1.5, math.nan), pressures.get(4.0, math.nan))
                except Exception as exc:
                    rec.update(reached_4=False, error=math.nan, time=math.nan, failure=f"{type(exc).__name__}: {exc}")
                records.append(rec)
                bar.update()
            # ---- AUTO-07p
            if drv is None:
                continue
            for ntst in cfg["auto_ntst"]:
                for ncol in cfg["auto_ncol"]:
                    rec = dict(base, method="AUTO-07p", config={"NTST": ntst, "NCOL": ncol, "JAC": 1, "formulation": "states"},
                               label=f"AUTO NTST={ntst} NCOL={ncol}")
                    try:
                        res = drv.inflate(alpha, rho, ntst, ncol, stretch_max=4.0, user_points=[1.5], jac=1,
                                          repeats=cfg["auto_repeats"], formulation="states")
                        p15, p4 = run_auto.uz_at(res, 1.5), run_auto.uz_at(res, 4.0)
                        rec.update(times=res.wall_times, time=res.wall_time, auto_time=res.auto_time, steps=res.steps,
                                   newton=res.newton, time_per_step=res.time_per_step, reached_4=p4 is not None,
                                   end_type=res.end_type, last_lambda_A=res.last.lambda_A, messages=res.messages)
                        _branch_errors(rec, refs, alpha, rho, p15.P if p15 else math.nan, p4.P if p4 else math.nan)
                    except Exception as exc:
                        rec.update(reached_4=False, error=math.nan, time=math.nan, failure=f"{type(exc).__name__}: {str(exc)[:300]}")
                    records.append(rec)
                    bar.update()
    return records


# ============================================================================ 4. robustness (deflation)
NEAR = 1e-3  # |lambda_A(end) - lambda_A,c| for "ends near the critical stretch"


def _classify(any_negative: bool, lam_end, lam_c) -> str:
    if any_negative:
        return "wrong"  # crossed into negative pressure or negative apex stress
    if lam_end is not None and math.isfinite(lam_c) and abs(lam_end - lam_c) <= NEAR:
        return "critical"
    return "early"


def deflation_runs(cfg, drv, bar):
    records = []
    for alpha in cfg["alphas"]:
        for rho in cfg["rhos"]:
            law = shells.NeoHooke(alpha=alpha)
            scene = scene_of(alpha, rho)
            base = dict(alpha=alpha, rho=rho, branch=f"alpha={alpha:g} rho={rho:g}")
            try:
                t0 = time.perf_counter()
                lam_c = float(shells.critical_state(law, rho).area_stretch)
                crit_time = time.perf_counter() - t0
            except Exception as exc:  # no critical reference: classification by sign only
                lam_c, crit_time = math.nan, math.nan
                log(f"critical_state failed for {base['branch']}: {exc}")
            base.update(critical_stretch=lam_c, critical_state_time=crit_time)
            # ---- shells.trace
            rec = dict(base, method="shells.trace", config={"tol": 1e-8, "pressure_stop": 1e-6})
            try:
                t0 = time.perf_counter()
                tr = shells.trace(scene, stretch_max=1.05, deflate=True)
                rec["time"] = time.perf_counter() - t0
                ds = tr.dataset
                sel = ds.branch.values == "deflation"
                p, apex = ds.pressure.values[sel], ds.apex_stress.values[sel]
                area = ds.area_stretch.values[sel]
                min_tension = float(min(ds.sigma_s.values[sel].min(), ds.sigma_phi.values[sel].min()))
                i_end = int(np.argmin(area))
                any_negative = bool(np.any(p <= 0) or np.any(apex <= 0))
                rec.update(steps=int(sel.sum()), end_lambda_A=float(area[i_end]), end_pressure=float(p[i_end]),
                           end_apex_stress=float(apex[i_end]), min_pressure=float(p.min()), min_apex_stress=float(apex.min()),
                           min_tension_profiles=min_tension, interior_compression=min_tension < 0,
                           critical_stretch_trace=float(ds.attrs.get("critical_area_stretch", math.nan)),
                           stop=str(ds.attrs.get("deflation_stop_message")), any_negative=any_negative,
                           distance_to_critical=float(area[i_end]) - lam_c, ending=_classify(any_negative, float(area[i_end]), lam_c))
            except Exception as exc:
                rec.update(ending="failed", failure=f"{type(exc).__name__}: {exc}")
            records.append(rec)
            bar.update()
            # ---- natural sweep of shells.solve downwards
            h = cfg["sweep_down_step"]
            rec = dict(base, method="natural sweep down", config={"step": h, "discretisation": "default (16, 4, graded)"})
            try:
                t0 = time.perf_counter()
                flat = scene.reference.flat_area_stretch
                lam, prev, last, any_negative, failure, n = 1.0, None, None, False, None, 0
                while lam > max(flat * 1.01, 0.05):
                    sol = shells.solve(scene, area_stretch=lam, initial=prev, raise_on_failure=False)
                    if not sol.converged:
                        failure = {"lambda_A": lam, "message": sol.message}
                        break
                    n += 1
                    prev, last = sol, lam
                    if sol.pressure <= 0 or sol.apex_stress <= 0:
                        any_negative = True
                        break
                    lam = round(lam - h, 12)
                rec["time"] = time.perf_counter() - t0
                prof = prev.profile
                min_tension = float(min(prof.sigma_s.values.min(), prof.sigma_phi.values.min()))
                rec.update(steps=n, end_lambda_A=last, end_pressure=prev.pressure, end_apex_stress=prev.apex_stress,
                           min_tension_end=min_tension, interior_compression=min_tension < 0, failure=failure,
                           any_negative=any_negative, distance_to_critical=last - lam_c,
                           ending=_classify(any_negative, last, lam_c))
            except Exception as exc:
                rec.update(ending="failed", failure=f"{type(exc).__name__}: {exc}")
            records.append(rec)
            bar.update()
            # ---- AUTO-07p
            if drv is None:
                continue
            for p_min in cfg["auto_deflate_pmin"]:
                rec = dict(base, method="AUTO-07p", config={"NTST": 40, "NCOL": 4, "JAC": 1, "p_min": p_min})
                try:
                    res = drv.deflate(alpha, rho, ntst=40, ncol=4, p_min=p_min, jac=1, repeats=1)
                    last = res.last
                    any_negative = bool(last.P <= 0 or last.sigma_s_apex <= 0)
                    rec.update(time=res.wall_time, steps=res.steps, end_type=res.end_type, end_lambda_A=last.lambda_A,
                               end_pressure=last.P, end_apex_stress=last.sigma_s_apex, min_sigma_s_end=last.sigma_s_min,
                               interior_compression=last.sigma_s_min < 0, any_negative=any_negative,
                               distance_to_critical=last.lambda_A - lam_c, messages=res.messages,
                               ending=_classify(any_negative, last.lambda_A, lam_c))
                except Exception as exc:
                    rec.update(ending="failed", failure=f"{type(exc).__name__}: {str(exc)[:300]}")
                records.append(rec)
                bar.update()
    return records


# ============================================================================ summaries
def _config_key(rec) -> str:
    c = rec["config"]
    if "degree" in c and "mesh" in c:
        return f"d={c['degree']} N={c['intervals']} {c['mesh']}"
    if "degree" in c:
        return f"d={c['degree']} N={c['intervals']} (adapt x{c['passes']})"
    if "rtol" in c:
        return f"rtol={c['rtol']:g}"
    return f"tol={c['tol']:g}"


def fastest_per_point(records, points):
    """{point: {family: (time, config, error)}} for the fastest configuration reaching TARGET."""
    out = {}
    for pt in points:
        row = {}
        for fam in FAMILIES:
            ok = [r for r in records if r["point"] == pt["key"] and r["family"] == fam and r["converged"]
                  and math.isfinite(r["error"]) and r["error"] <= TARGET and math.isfinite(r["time"])]
            if ok:
                best = min(ok, key=lambda r: r["time"])
                row[fam] = {"time": best["time"], "config": _config_key(best), "error": best["error"]}
        pkg = [row[f]["time"] for f in PACKAGE_FAMILIES if f in row]
        row["package_fastest"] = min(pkg) if pkg else math.nan
        out[pt["key"]] = row
    return out


def uniform_settings(records, points):
    """Per family: the configuration that reaches TARGET at every grid point with the smallest max time."""
    keys = {pt["key"] for pt in points}
    out = {}
    for fam in FAMILIES:
        by_cfg = {}
        for r in records:
            if r["family"] == fam:
                by_cfg.setdefault(_config_key(r), []).append(r)
        candidates = []
        for cfg_key, recs in by_cfg.items():
            good = {r["point"] for r in recs if r["converged"] and math.isfinite(r["error"]) and r["error"] <= TARGET}
            if good >= keys:
                times = [r["time"] for r in recs]
                candidates.append({"config": cfg_key, "max_time": max(times), "median_time": median(times),
                                   "max_error": max(r["error"] for r in recs), "config_raw": recs[0]["config"]})
        out[fam] = min(candidates, key=lambda c: c["max_time"]) if candidates else None
        if out[fam]:
            out[fam]["n_candidates"] = len(candidates)
    return out


def recommended_default(records, points, target=TARGET):
    """(d, N, mesh) of the non-adaptive collocation reaching ``target`` everywhere with the smallest max time."""
    keys = {pt["key"] for pt in points}
    by_cfg = {}
    for r in records:
        if r["family"] in ("collocation graded", "collocation uniform"):
            by_cfg.setdefault(_config_key(r), []).append(r)
    rows = []
    for cfg_key, recs in by_cfg.items():
        good = {r["point"] for r in recs if r["converged"] and math.isfinite(r["error"]) and r["error"] <= target}
        rows.append({"config": cfg_key, "config_raw": recs[0]["config"], "all_reach_target": good >= keys,
                     "n_reaching": len(good & keys), "max_time": max(r["time"] for r in recs),
                     "max_error": max((r["error"] for r in recs), key=lambda e: e if math.isfinite(e) else math.inf)})
    ok = sorted([r for r in rows if r["all_reach_target"]], key=lambda r: r["max_time"])
    d = shells.DEFAULT_DISCRETISATION
    current = next((r for r in rows if r["config"] == f"d={d.degree} N={d.intervals} {d.mesh}"), None)
    return {"target": target, "best": ok[0] if ok else None, "ranking": ok[:8], "current_default": current,
            "current_default_name": f"d={d.degree} N={d.intervals} {d.mesh}"}


def branch_summary(records):
    out = {}
    for r in records:
        out.setdefault(r["label"], []).append(r)
    rows = []
    for label, recs in out.items():
        errs = [r.get("error", math.nan) for r in recs]
        rows.append({"label": label, "method": recs[0]["method"], "config": recs[0]["config"], "branches": len(recs),
                     "reached_4": sum(bool(r.get("reached_4")) for r in recs),
                     "median_time": median([r.get("time", math.nan) for r in recs]),
                     "max_time": max([r.get("time", math.nan) for r in recs]),
                     "median_steps": median([r.get("steps", math.nan) for r in recs]),
                     "median_time_per_step": median([r.get("time_per_step", math.nan) for r in recs]),
                     "max_error": max(errs) if all(math.isfinite(e) for e in errs) else math.nan})
    return rows


def robustness_summary(branch_recs, deflation_recs):
    inflation = {}
    for r in branch_recs:
        d = inflation.setdefault(r["label"], {"method": r["method"], "branches": 0, "reached_4": 0, "stopped_early": 0})
        d["branches"] += 1
        d["reached_4" if r.get("reached_4") else "stopped_early"] += 1
    deflation = {}
    for r in deflation_recs:
        c = r["config"]
        label = r["method"] + (f" (NTST=40 NCOL=4 p_min={c['p_min']:g})" if r["method"] == "AUTO-07p" else
                               f" (step {c['step']:g})" if "step" in c else " (tol=1e-8, pressure_stop=1e-6)")
        d = deflation.setdefault(label, {"method": r["method"], "branches": 0, "critical": 0, "early": 0, "wrong": 0,
                                         "failed": 0, "interior_compression": 0})
        d["branches"] += 1
        d[r["ending"]] += 1
        d["interior_compression"] += bool(r.get("interior_compression"))
    return {"inflation": inflation, "deflation": deflation}


# ============================================================================ outputs
def plot(path: Path, records, points, skipped, cfg):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    cols = [(a, r) for a in cfg["alphas"] for r in cfg["rhos"]]
    rows = list(cfg["stretches"])
    fig, axes = plt.subplots(len(rows), len(cols), figsize=(3.6 * len(cols) + 1.5, 3.1 * len(rows) + 1.2),
                             squeeze=False, sharex=True, sharey=True)
    degrees = sorted(set(cfg["degrees"]) | set(cfg["adapt_degrees"]))
    cmap = plt.get_cmap("viridis")
    color = {d: cmap(i / max(len(degrees) - 1, 1) * 0.9) for i, d in enumerate(degrees)}
    styles = {"collocation graded": ("-", "o"), "collocation uniform": ("--", "x"), f"adaptive x{cfg['adapt_passes']}": (":", "^")}
    floor = 1e-16
    by_point = {}
    for r in records:
        by_point.setdefault(r["point"], []).append(r)
    for i, lam in enumerate(rows):
        for j, (alpha, rho) in enumerate(cols):
            ax = axes[i][j]
            key = point_key(alpha, rho, lam)
            ax.set_title(f"α={alpha:g}, ρ={rho:g}, λ_A={lam:g}", fontsize=9)
            ax.grid(True, which="major", alpha=0.3)
            if key not in by_point:
                ax.text(0.5, 0.5, "skipped:\nbelow the critical stretch\n(sphere tension ≤ 0)", transform=ax.transAxes,
                        ha="center", va="center", fontsize=8, color="0.4")
                continue
            recs = by_point[key]
            ref = next(p for p in points if p["key"] == key)
            ax.axhspan(floor, max(ref["reference_error"], floor), color="0.85", zorder=0)
            ax.axhline(TARGET, color="0.5", lw=0.7, ls="-.")
            for fam, (ls, mk) in styles.items():
                for d in degrees:
                    rs_ = sorted([r for r in recs if r["family"] == fam and r["config"]["degree"] == d and r["converged"]],
                                 key=lambda r: r["config"]["intervals"])
                    if rs_:
                        main = fam == "collocation graded"
                        ax.plot([r["time"] * 1e3 for r in rs_], [max(r["error"], floor) for r in rs_], ls=ls, marker=mk,
                                ms=3 if main else 2.5, lw=1.3 if main else 0.8, alpha=1.0 if main else 0.55, color=color[d])
            for fam, col, mk in (("shooting", "tab:red", "s"), ("solve_bvp", "tab:orange", "D")):
                rs_ = sorted([r for r in recs if r["family"] == fam and r["converged"]],
                             key=lambda r: -r["config"].get("rtol", r["config"].get("tol", 0.0)))  # in tolerance order
                if rs_:
                    ax.plot([r["time"] * 1e3 for r in rs_], [max(r["error"], floor) for r in rs_], ls="-", marker=mk, ms=4,
                            lw=1.2, color=col)
            ax.set_xscale("log")
            ax.set_yscale("log")
    for ax in axes[-1]:
        ax.set_xlabel("time per equilibrium [ms]")
    for row in axes:
        row[0].set_ylabel("relative error in ΔP̂")
    handles = [Line2D([], [], color=color[d], lw=2, label=f"degree d={d}") for d in degrees]
    handles += [Line2D([], [], color="k", ls=ls, marker=mk, label=fam + (" (N varies)" if "adapt" not in fam else " (start N varies)"))
                for fam, (ls, mk) in styles.items()]
    handles += [Line2D([], [], color="tab:red", marker="s", label="shooting, DOP853 (rtol 1e-6…1e-12)"),
                Line2D([], [], color="tab:orange", marker="D", label="scipy solve_bvp (tol 1e-4…1e-10)"),
                Line2D([], [], color="0.5", ls="-.", label=f"target {TARGET:g}"),
                Line2D([], [], color="0.85", lw=6, label="below the reference error")]
    ncol = 6 if len(cols) > 2 else 2
    fig_h = fig.get_size_inches()[1]
    bottom = (0.25 * math.ceil(len(handles) / ncol) + 0.5) / fig_h
    fig.legend(handles=handles, loc="lower center", ncol=ncol, fontsize=8, frameon=False)
    fig.suptitle("Neo-Hookean droploon, one equilibrium: error against time\n"
                 "(median time after a warm-up call; CasADi build excluded)", fontsize=10)
    fig.tight_layout(rect=(0, bottom, 1, 1 - 0.6 / fig_h))
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def markdown(data) -> str:
    L = []
    m = data["machine"]
    L.append(f"# Work-precision benchmark ({'quick' if data['quick'] else 'full'} run)\n")
    L.append(f"Command: `{m['command']}`  \nDate: {m['date']}  \nMachine: {m['processor']}, {m['cpu_count']} CPUs, "
             f"{m['platform']}, Python {m['python']}; load average at start {m.get('loadavg_start')}, at end "
             f"{data.get('loadavg_end')}  \nWall time of the whole run: {data['wall_time']:.0f} s\n")
    L.append("Error = |ΔP̂ − ΔP̂_ref| / ΔP̂_ref. Times are medians of repeated calls after a warm-up call (CasADi build "
             f"excluded, listed separately). Target accuracy: {TARGET:g}.\n")
    if data["skipped"]:
        L.append("**Skipped points** (below the critical stretch, no tensile equilibrium): " +
                 ", ".join(f"α={s['alpha']:g} ρ={s['rho']:g} λ_A={s['lambda_A']:g} (sphere tension {s['sphere_tension']:.3f})"
                           for s in data["skipped"]) + "\n")
    # references
    L.append("## 1. References\n")
    L.append("`shells.solve(..., Discretisation(160, 6))`, checked against shooting (DOP853, rtol 1e-13, must agree to "
             f"{REFERENCE_CHECK:g}) and `Discretisation(120, 5)`.\n")
    L.append("| point | ΔP̂_ref | vs shooting | vs (120, 5) | reference error | check |\n|---|---|---|---|---|---|")
    for p in data["references"]:
        L.append(f"| {p['key']} | {p['pressure']:.15f} | {fmt_err(p['shooting_rel_diff'])} | {fmt_err(p['second_collocation_rel_diff'])} | "
                 f"{fmt_err(p['reference_error'])} | {'ok' if p['check_passed'] else '**FAILED**'} |")
    L.append("")
    # fastest per point
    L.append(f"## 2. One equilibrium: fastest configuration reaching error ≤ {TARGET:g}\n")
    L.append("Per grid point: time [configuration] and, in parentheses, the ratio to the package's fastest "
             "(the best of its graded, uniform and adaptive collocation). '–': no configuration reached the target.\n")
    hdr = "| point | " + " | ".join(FAMILIES) + " |"
    L.append(hdr + "\n|" + "---|" * (len(FAMILIES) + 1))
    for key, row in data["fastest_per_point"].items():
        cells = []
        for fam in FAMILIES:
            c = row.get(fam)
            if c is None:
                cells.append("–")
            else:
                ratio = c["time"] / row["package_fastest"] if math.isfinite(row["package_fastest"]) else math.nan
                cells.append(f"{fmt_time(c['time'])} [{c['config']}] ({ratio:.2g}×)")
        L.append(f"| {key} | " + " | ".join(cells) + " |")
    L.append("")
    L.append(f"### One setting for the whole grid (reaches {TARGET:g} at every point; smallest max-over-grid time)\n")
    uni = data["uniform_settings"]
    pkg = [uni[f]["max_time"] for f in PACKAGE_FAMILIES if uni.get(f)]
    pkg_best = min(pkg) if pkg else math.nan
    L.append("| method | setting | max time | median time | max error | ratio to the package's best (max time) |\n|---|---|---|---|---|---|")
    for fam in FAMILIES:
        u = uni.get(fam)
        if u is None:
            L.append(f"| {fam} | none reaches {TARGET:g} everywhere | – | – | – | – |")
        else:
            L.append(f"| {fam} | {u['config']} | {fmt_time(u['max_time'])} | {fmt_time(u['median_time'])} | {fmt_err(u['max_error'])} | "
                     f"{u['max_time'] / pkg_best:.3g}× |")
    L.append("")
    rec = data["recommended_default"]
    if rec["best"]:
        b = rec["best"]
        L.append(f"**Recommended default** (fastest (d, N, mesh) reaching {TARGET:g} at every grid point): "
                 f"**{b['config']}**, max time {fmt_time(b['max_time'])}, max error {fmt_err(b['max_error'])}.  ")
    else:
        L.append(f"**No (d, N, mesh) reaches {TARGET:g} at every grid point.**  ")
    cur = rec["current_default"]
    if cur:
        L.append(f"Current `shells.DEFAULT_DISCRETISATION` ({rec['current_default_name']}): reaches the target at "
                 f"{cur['n_reaching']}/{len(data['references'])} points, max time {fmt_time(cur['max_time'])}, max error {fmt_err(cur['max_error'])}.\n")
    else:
        L.append(f"Current default ({rec['current_default_name']}) is not in the measured set.\n")
    if rec["ranking"]:
        L.append("Runners-up: " + "; ".join(f"{r['config']} ({fmt_time(r['max_time'])})" for r in rec["ranking"][1:6]) + "\n")
    m10 = data.get("recommended_default_margin10", {}).get("best")
    if m10:
        L.append(f"With a 10x safety margin (error <= {TARGET / 10:g} at every point): **{m10['config']}**, max time "
                 f"{fmt_time(m10['max_time'])}, max error {fmt_err(m10['max_error'])}. Runners-up: "
                 + "; ".join(f"{r['config']} ({fmt_time(r['max_time'])})" for r in data["recommended_default_margin10"]["ranking"][1:4]) + "\n")
    L.append("Timing noise: the machine is shared (see the load average above); differences below ~15% between "
             "configurations are not significant.\n")
    # builds
    b = data["builds"]
    if b:
        L.append("Build (CasADi functions, once per (N, d), shared by all scenes of a law type): " +
                 ", ".join(f"d={x['degree']} N={x['intervals']}: {fmt_time(x['build_time'])}" for x in b
                           if x["intervals"] in (8, 16, 48)) + f"; total {fmt_time(sum(x['build_time'] for x in b))}.\n")
    # solve_bvp tolerance check
    bvp = [r for r in data["equilibria"] if r["family"] == "solve_bvp"]
    bad = [r for r in bvp if not r.get("within_tol")]
    L.append(f"solve_bvp reproduces the reference within its tol at {len(bvp) - len(bad)}/{len(bvp)} (point, tol) runs" +
             (": failures " + "; ".join(f"{r['point']} tol={r['config']['tol']:g}: "
                                         f"{'error ' + fmt_err(r['error']) if r['converged'] else r.get('message', 'failed')}"
                                         for r in bad) if bad else "") + ".\n")
    fails = {}
    for r in data["equilibria"]:
        if not r["converged"]:
            fails[r["family"]] = fails.get(r["family"], 0) + 1
    totals = {}
    for r in data["equilibria"]:
        totals[r["family"]] = totals.get(r["family"], 0) + 1
    L.append("Non-converged runs per method (of all configurations x points): " +
             ", ".join(f"{f}: {fails.get(f, 0)}/{totals.get(f, 0)}" for f in FAMILIES if f in totals) + ".\n")
    # branches
    L.append("## 3. Branches: λ_A from 1 to 4 (inflation)\n")
    if data.get("auto_status"):
        L.append(f"AUTO-07p: {data['auto_status']}\n")
    L.append("Medians over the (α, ρ) branches; error = max relative error of ΔP̂ at λ_A = 1.5 and 4 over the branches.\n")
    L.append("| method | branches reaching 4 | median time per branch | max time | median steps | median time per step | max error |\n|---|---|---|---|---|---|---|")
    for r in data["branch_summary"]:
        L.append(f"| {r['label']} | {r['reached_4']}/{r['branches']} | {fmt_time(r['median_time'])} | {fmt_time(r['max_time'])} | "
                 f"{r['median_steps']:.0f} | {fmt_time(r['median_time_per_step'])} | {fmt_err(r['max_error'])} |")
    L.append("")
    L.append("### Per branch: shells.trace (tol 1e-8) against the fastest AUTO-07p run reaching the same accuracy\n")
    L.append("| branch | trace time | steps | per step | error | fastest AUTO with error ≤ 1e-8 (or ≤ the trace's, if larger) | AUTO time | steps | per step | error | time ratio trace/AUTO | per-step ratio |\n|---|---|---|---|---|---|---|---|---|---|---|---|")
    for row in data["branch_vs_auto"]:
        t, a = row["trace"], row.get("auto")
        tr_cells = f"{fmt_time(t.get('time'))} | {t.get('steps', '–')} | {fmt_time(t.get('time_per_step'))} | {fmt_err(t.get('error'))}"
        if a:
            L.append(f"| {row['branch']} | {tr_cells} | {a['label']} | {fmt_time(a['time'])} | {a['steps']} | {fmt_time(a['time_per_step'])} | "
                     f"{fmt_err(a['error'])} | {t.get('time', math.nan) / a['time']:.2g} | {t.get('time_per_step', math.nan) / a['time_per_step']:.2g} |")
        else:
            L.append(f"| {row['branch']} | {tr_cells} | – | – | – | – | – | – | – |")
    L.append("")
    if data.get("trace_setup_time") is not None:
        L.append(f"shells.trace times include its per-call setup (continuation problem built from the cached CasADi BVP, "
                 f"{fmt_time(data['trace_setup_time'])} measured separately) and the a posteriori error estimate (a 2N "
                 "re-solve) at every point; AUTO times are the executable's wall time (compilation "
                 f"{fmt_time(data.get('auto_compile_time'))} excluded).\n")
    # robustness
    L.append("## 4. Robustness\n")
    L.append("Inflation to λ_A = 4:\n\n| method | reached 4 | stopped early |\n|---|---|---|")
    for label, d in data["robustness"]["inflation"].items():
        L.append(f"| {label} | {d['reached_4']}/{d['branches']} | {d['stopped_early']} |")
    L.append("")
    L.append(f"Deflation from λ_A = 1: 'critical' = ends at positive pressure and positive apex stress within {NEAR:g} of "
             "λ_A,c (`shells.critical_state`); 'early' = stops further away; 'wrong' = a converged point with ΔP̂ ≤ 0 or "
             "apex stress ≤ 0; 'interior compression' = the last point has min σ < 0 somewhere on the meridian "
             "(reported, not counted as wrong).\n")
    L.append("| method | critical | early | wrong | failed | interior compression |\n|---|---|---|---|---|---|")
    for label, d in data["robustness"]["deflation"].items():
        wrong = f"**{d['wrong']}**" if d["wrong"] else "0"
        L.append(f"| {label} | {d['critical']}/{d['branches']} | {d['early']} | {wrong} | {d['failed']} | {d['interior_compression']} |")
    L.append("")
    L.append("min σ: over the stored profiles of all deflation points for shells.trace, of the last point otherwise "
             "(AUTO: min σ_s over its mesh).\n")
    L.append("| branch | method | end λ_A | end − λ_A,c | end ΔP̂ | end apex stress | min σ | ending |\n|---|---|---|---|---|---|---|---|")
    for r in data["deflation"]:
        c = r["config"]
        label = r["method"] + (f" p_min={c['p_min']:g}" if "p_min" in c else "")
        mins = r.get("min_tension_profiles", r.get("min_tension_end", r.get("min_sigma_s_end")))
        L.append(f"| {r['branch']} | {label} | {r.get('end_lambda_A', math.nan):.10g} | {r.get('distance_to_critical', math.nan):+.2e} | "
                 f"{r.get('end_pressure', math.nan):.3e} | {r.get('end_apex_stress', math.nan):.3e} | "
                 f"{(mins if mins is not None else math.nan):.2e} | {r['ending']} |")
    L.append("")
    wrong = data["package_wrong_endings"]
    if wrong:
        L.append(f"**WARNING: shells.trace ended {wrong} deflation branch(es) with a wrong answer (negative pressure or apex stress).**\n")
    else:
        L.append("shells.trace: zero wrong-answer endings on deflation.\n")
    if data.get("errors"):
        L.append("## Failures of the benchmark itself\n")
        for e in data["errors"]:
            L.append(f"- {e}")
    return "\n".join(L) + "\n"


def branch_vs_auto(branch_recs):
    rows = []
    branches = sorted({r["branch"] for r in branch_recs}, key=lambda b: [r["branch"] for r in branch_recs].index(b))
    for b in branches:
        recs = [r for r in branch_recs if r["branch"] == b]
        trace = next((r for r in recs if r["method"] == "shells.trace" and r["config"]["tol"] == 1e-8), None) or {}
        target = max(trace.get("error", math.nan), TARGET) if math.isfinite(trace.get("error", math.nan)) else TARGET
        autos = [r for r in recs if r["method"] == "AUTO-07p" and math.isfinite(r.get("error", math.nan)) and r["error"] <= target]
        best = min(autos, key=lambda r: r["time"]) if autos else None
        rows.append({"branch": b, "trace": trace, "auto": best})
    return rows


# ============================================================================ main
def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--quick", action="store_true", help="reduced set for smoke testing (< 2 min)")
    ap.add_argument("--no-auto", action="store_true", help="skip AUTO-07p even if it is installed")
    ap.add_argument("--out", default=str(OUT), help="output folder (default benchmarks/out)")
    args = ap.parse_args(argv)
    cfg = QUICK if args.quick else FULL
    started = time.perf_counter()
    suffix = "_quick" if args.quick else ""
    out = Path(args.out)
    paths = {k: out / f"work_precision{suffix}.{k}" for k in ("json", "png", "md")}
    warnings.simplefilter("ignore")  # solver warnings would drown the progress bars; failures are recorded
    data = {"quick": args.quick, "machine": common.machine_info(), "settings": cfg, "target": TARGET, "errors": []}

    rs = common.shooting()
    log(f"droploon work-precision benchmark ({'quick' if args.quick else 'full'}); {data['machine']['processor']}, "
        f"{data['machine']['cpu_count']} CPUs")

    # ---- 1. references
    points, skipped = references(cfg, rs)
    data["references"], data["skipped"] = points, skipped
    for s in skipped:
        log(f"skipped alpha={s['alpha']:g} rho={s['rho']:g} lambda_A={s['lambda_A']:g}: {s['reason']}")
    bad = [p for p in points if not p["check_passed"]]
    for p in points:
        log(f"reference {p['key']}: DeltaP_hat={p['pressure']:.15f}  shooting diff {fmt_err(p['shooting_rel_diff'])}  "
            f"(120,5) diff {fmt_err(p['second_collocation_rel_diff'])}  {'ok' if p['check_passed'] else 'FAILED'}")
    if bad:
        common.write_json(paths["json"], data)
        raise AssertionError("reference check failed (collocation vs shooting > 1e-10 relative) at: "
                             + ", ".join(f"{p['key']} ({fmt_err(p['shooting_rel_diff'])}: {p['shooting_message']})" for p in bad))
    refs = {p["key"]: p for p in points}

    # ---- AUTO
    drv, run_auto = None, None
    if args.no_auto:
        data["auto_status"] = "skipped (--no-auto)"
    else:
        run_auto, drv_or_reason = common.auto_driver()
        if isinstance(drv_or_reason, str):
            data["auto_status"] = f"skipped: {drv_or_reason}"
            log(f"AUTO-07p {data['auto_status']}")
        else:
            drv = drv_or_reason
            data["auto_status"] = f"{drv.auto.version}, compiled with {drv.auto.fc} {' '.join(drv.auto.fflags)} in {drv.compile_time:.2f} s"
            data["auto_compile_time"] = drv.compile_time
            data["auto"] = {"version": drv.auto.version, "fc": drv.auto.fc, "fflags": drv.auto.fflags}

    try:
        # ---- 2. equilibria
        n_coll = len(cfg["degrees"]) * len(cfg["intervals"]) * len(cfg["meshes"]) * len(points)
        n_adapt = len(cfg["adapt_degrees"]) * len(cfg["adapt_intervals"]) * len(points)
        n_other = (len(cfg["shoot_rtols"]) + len(cfg["bvp_tols"])) * len(points)
        with tqdm(total=n_coll + n_adapt + n_other, desc="2/4 equilibria", unit="solve") as bar:
            coll, builds = collocation_runs(cfg, points, bar)
            adapt = adaptive_runs(cfg, points, bar)
            shoot = shooting_runs(cfg, points, rs, bar)
            bvp = bvp_runs(cfg, points, bar)
        data["equilibria"] = coll + adapt + shoot + bvp
        data["builds"] = builds

        # ---- 3. branches
        n_branches = len(cfg["alphas"]) * len(cfg["rhos"])
        per = len(cfg["trace_tols"]) + len(cfg["sweep_points"]) + (len(cfg["auto_ntst"]) * len(cfg["auto_ncol"]) if drv else 0)
        with tqdm(total=n_branches * per, desc="3/4 branches", unit="branch") as bar:
            data["branches"] = branch_runs(cfg, refs, drv, run_auto, bar)
        from shells.branch import DroploonProblems

        t0 = time.perf_counter()
        DroploonProblems(scene_of(1.0, 0.5), shells.DEFAULT_DISCRETISATION, 1e-6).problem(shells.DEFAULT_DISCRETISATION.intervals)
        data["trace_setup_time"] = time.perf_counter() - t0

        # ---- 4. robustness
        per = 2 + (len(cfg["auto_deflate_pmin"]) if drv else 0)
        with tqdm(total=n_branches * per, desc="4/4 deflation", unit="branch") as bar:
            data["deflation"] = deflation_runs(cfg, drv, bar)
    except Exception as exc:  # keep what was measured
        data["errors"].append(f"{type(exc).__name__}: {exc}")
        data["errors"].append(traceback.format_exc())
        log(traceback.format_exc())
    finally:
        if drv is not None:
            import shutil

            shutil.rmtree(drv.build, ignore_errors=True)

    # ---- summaries and outputs
    eq = data.get("equilibria", [])
    data["fastest_per_point"] = fastest_per_point(eq, points)
    data["uniform_settings"] = uniform_settings(eq, points)
    data["recommended_default"] = recommended_default(eq, points)
    data["recommended_default_margin10"] = recommended_default(eq, points, TARGET / 10)
    data["branch_summary"] = branch_summary(data.get("branches", []))
    data["branch_vs_auto"] = branch_vs_auto(data.get("branches", []))
    data["robustness"] = robustness_summary(data.get("branches", []), data.get("deflation", []))
    data["package_wrong_endings"] = sum(1 for r in data.get("deflation", []) if r["method"] == "shells.trace" and r["ending"] == "wrong")
    data["package_failed_endings"] = sum(1 for r in data.get("deflation", []) if r["method"] == "shells.trace" and r["ending"] == "failed")
    try:
        data["loadavg_end"] = __import__("os").getloadavg()
    except OSError:
        pass
    data["wall_time"] = time.perf_counter() - started
    common.write_json(paths["json"], data)
    try:
        plot(paths["png"], eq, points, skipped, cfg)
    except Exception as exc:
        data["errors"].append(f"plot failed: {type(exc).__name__}: {exc}")
        log(traceback.format_exc())
    md = markdown(data)
    paths["md"].write_text(md)
    common.write_json(paths["json"], data)

    # ---- console
    rec = data["recommended_default"]
    print()
    print(md)
    if rec["best"]:
        print(f"Recommended default (fastest (d, N, mesh) reaching {TARGET:g} in DeltaP_hat at every grid point): "
              f"{rec['best']['config']}  (max time over the grid {fmt_time(rec['best']['max_time'])}, "
              f"max error {fmt_err(rec['best']['max_error'])})")
        m10 = data["recommended_default_margin10"]["best"]
        if m10:
            print(f"  with a 10x margin ({TARGET / 10:g} everywhere): {m10['config']}  (max time {fmt_time(m10['max_time'])})")
    else:
        print(f"No (d, N, mesh) reaches {TARGET:g} at every grid point")
    if data["package_wrong_endings"]:
        print("!" * 80)
        print(f"!!! shells.trace: {data['package_wrong_endings']} deflation branch(es) ended with a WRONG ANSWER "
              "(negative pressure or negative apex stress) -- see the robustness table")
        print("!" * 80)
    print(f"wrote {paths['json']}, {paths['png']}, {paths['md']} in {data['wall_time']:.0f} s")
    return 1 if (data["errors"] or data["package_wrong_endings"]) else 0


if __name__ == "__main__":
    sys.exit(main())
