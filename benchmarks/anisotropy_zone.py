"""The paper's claims on the anisotropy zone (Sec. 4.2), checked with sweeps of full solutions.

    python benchmarks/anisotropy_zone.py [--quick]     # ~5-10 min on the 2-core machine (resumable)

1. Saturation of lambda_s^cap (Eq. maximal_anisotropy, 1.47 rho^(-1/3)) and lambda_A^dagger:
   alpha in {2, 10}, rho in {0.05, 0.1, 0.2, 0.5, 0.9}, inflation to lambda_A = 60 on 121
   log-spaced exact stretch values; ``analysis.saturation`` (both daggers, fit with errors).
2. The bound s0* <= Rn/2 (Eq. decaylength) over every alpha in {0.1, 0.5, 1, 2, 10, 100},
   rho in {0.05, 0.1, 0.2, 0.5, 0.9}, on inflation (to lambda_A = 10) and deflation (to the
   critical stretch): the largest s0*/(rho/2) over all points of each branch (the sweep's
   ``s0_star_max_inflation/deflation``), including the limit lambda_A -> 1.
3. The Q map of Fig. 9(d) (alpha = 10): Q, Q_estimate and Q_excess from full solutions beside
   the paper's regime formulas: maxima over lambda_A per rho and where.
4. The sphere-error map of Fig. 10 at exact points, masked below each branch's critical stretch.

Sweeps are written to benchmarks/out/zone_*.nc (resumed when run again); the tables to
benchmarks/out/anisotropy_zone.md.
"""
from __future__ import annotations

import argparse

import numpy as np
from common import OUT

import analysis
import shells

RHOS = (0.05, 0.1, 0.2, 0.5, 0.9)


def sweep(name, alphas, rhos, values, stretch_max, deflate, workers):
    return analysis.sweep([shells.NeoHooke(alpha=a) for a in alphas], rhos, stretch_values=values, stretch_max=stretch_max,
                          deflate=deflate, workers=workers, out=OUT / f"zone_{name}.nc", progress=True)


def saturation_table(quick: bool, workers: int) -> list:
    values = np.exp(np.linspace(np.log(1.01), np.log(30.0 if quick else 60.0), 61 if quick else 121))
    ds = sweep("saturation" + ("_quick" if quick else ""), (2.0, 10.0), RHOS, values, float(values[-1]), False, workers)
    sat = analysis.saturation(ds)
    lines = ["## 1. Saturation of lambda_s^cap", "",
             "| alpha | rho | saturation | kind | 1.47 rho^(-1/3) | at lambda_A | dagger (95 %) | dagger (crossover) | (saturation)^(3/2) | c |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for a in sat.alpha.values:
        for r in sat.capillary_ratio.values:
            c = sat.sel(alpha=a, capillary_ratio=r)
            lines.append(f"| {a:g} | {r:g} | {float(c.lambda_s_cap_saturation):.4f} | {str(c.saturation_kind.values)} | "
                         f"{float(c.paper_saturation):.4f} | {float(c.saturation_area_stretch):.2f} | {float(c.dagger_area_stretch):.2f} | "
                         f"{float(c.dagger_crossover_area_stretch):.2f} | {float(c.paper_dagger_area_stretch):.2f} | {float(c.small_stretch_slope):.3f} |")
    lines += ["", "| alpha | fit C | +- | beta | +- | rms residual | C at beta = -1/3 | +- | rho range |", "|---|---|---|---|---|---|---|---|---|"]
    for rng in ((0.0, 1.0), (0.0, 0.5)):
        s = analysis.saturation(ds, rho_range=rng)
        for a in s.alpha.values:
            c = s.sel(alpha=a)
            lines.append(f"| {a:g} | {float(c.fit_prefactor):.3f} | {float(c.fit_prefactor_error):.3f} | {float(c.fit_exponent):.3f} | "
                         f"{float(c.fit_exponent_error):.3f} | {float(c.fit_residual):.3f} | {float(c.fit_prefactor_fixed):.3f} | "
                         f"{float(c.fit_prefactor_fixed_error):.3f} | {rng[0]:g}-{rng[1]:g} |")
    lines.append(f"\nmax error estimate of lambda_s^cap on these branches: {float(np.nanmax(ds.lambda_s_cap_error.values)):.1e}")
    return lines


def bound_table(quick: bool, workers: int) -> list:
    alphas = (0.1, 1.0, 10.0) if quick else (0.1, 0.5, 1.0, 2.0, 10.0, 100.0)
    values = np.array([0.95, 1.05, 1.5, 3.0, 10.0])
    ds = sweep("bound" + ("_quick" if quick else ""), alphas, RHOS, values, 10.0, True, workers)
    rho = ds.capillary_ratio
    lines = ["## 2. The bound s0* <= Rn/2: largest s0*/(rho/2) over each branch (and where)", "",
             "| alpha | rho | inflation | at lambda_A | deflation | at lambda_A | lambda_A,c | status |", "|---|---|---|---|---|---|---|---|"]
    infl = ds.s0_star_max_inflation / (rho / 2)
    defl = ds.s0_star_max_deflation / (rho / 2)
    for a in ds.alpha.values:
        for r in ds.capillary_ratio.values:
            c = dict(alpha=a, capillary_ratio=r)
            lines.append(f"| {a:g} | {r:g} | {float(infl.sel(**c)):.3f} | {float(ds.s0_star_max_inflation_area_stretch.sel(**c)):.4g} | "
                         f"{float(defl.sel(**c)):.3f} | {float(ds.s0_star_max_deflation_area_stretch.sel(**c)):.6g} | "
                         f"{float(ds.critical_area_stretch.sel(**c)):.6g} | {str(ds.branch_status.sel(**c).values)} |")
    at_one = ds.s0_star.sel(area_stretch=1.05) / (rho / 2)
    lines += ["", f"largest over all: inflation {float(infl.max()):.3f}, deflation {float(defl.max()):.3f}; "
              f"at lambda_A = 1.05: {float(at_one.min()):.3f}-{float(at_one.max()):.3f}"]
    return lines


def q_table(workers: int) -> list:
    path = OUT / "qmap_alpha10.nc"
    if path.exists():
        import xarray as xr

        with xr.open_dataset(path) as q:
            qmap = q.load()
    else:
        rhos, areas = np.linspace(0.05, 0.95, 19), np.linspace(1.1, 10.0, 40)
        ds = sweep("qmap", (10.0,), rhos, areas, 10.0, False, workers)
        qmap = analysis.q_map(ds)
    lines = ["## 3. The Q map (alpha = 10): maxima over lambda_A in [1.1, 10] per rho (value @ lambda_A)", "",
             "| rho | Q | Q_estimate (Eq. Q) | Q_excess | paper interpolated | paper small @ dagger | paper large @ dagger | paper dagger |",
             "|---|---|---|---|---|---|---|---|"]
    areas = qmap.area_stretch.values
    for r in qmap.capillary_ratio.values[::3]:
        c = qmap.sel(capillary_ratio=r)
        cells = []
        for name in ("Q", "Q_estimate", "Q_excess", "paper_q_interpolated"):
            v = c[name].values
            i = int(np.nanargmax(v))
            cells.append(f"{v[i]:.3f} @ {areas[i]:.2f}")
        dagger = float(c.paper_dagger_area_stretch)
        small = float(analysis.paper_q_small(r, dagger))
        large = float(analysis.paper_q_large(r, dagger))
        lines.append(f"| {r:.2f} | " + " | ".join(cells) + f" | {small:.3f} | {large:.3f} | {dagger:.2f} |")
    lines += ["", f"overall maxima: Q {float(qmap.Q.max()):.3f}, Q_estimate {float(qmap.Q_estimate.max()):.3f}, "
              f"paper interpolated {float(qmap.paper_q_interpolated.max()):.3f}, Q_excess {float(qmap.Q_excess.max()):.3f}; "
              f"max error estimate of Q {float(qmap.Q_error.max()):.1e}"]
    return lines


def sphere_table(quick: bool, workers: int) -> list:
    alphas = (0.1, 10.0) if quick else (0.1, 0.5, 1.0, 10.0)
    rhos = np.linspace(0.05, 0.95, 5 if quick else 10)
    values = np.linspace(0.5, 3.0, 11 if quick else 26)
    ds = sweep("sphere" + ("_quick" if quick else ""), alphas, rhos, values, 3.0, True, workers)
    err = analysis.sphere_error_map(ds)
    lines = ["## 4. Sphere-law error |1 - DeltaP_S/DeltaP| at exact points (masked below the branch's lambda_A,c)", "",
             "| alpha | max over rho < 0.2, lambda_A in [1, 3] | max over rho <= 0.5, lambda_A in [1, 1.1] | max over all | masked points |",
             "|---|---|---|---|---|"]
    for a in ds.alpha.values:
        e = err.sphere_error.sel(alpha=a)
        small = e.where((e.capillary_ratio < 0.2) & (e.area_stretch >= 1.0)).max()
        near = e.where((e.capillary_ratio <= 0.5) & (e.area_stretch >= 1.0) & (e.area_stretch <= 1.1)).max()
        masked = int((e.area_stretch <= ds.critical_area_stretch.sel(alpha=a)).sum())
        lines.append(f"| {a:g} | {float(small):.2e} | {float(near):.2e} | {float(e.max()):.2e} | {masked} |")
    return lines


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--only", default="1,2,3,4")
    args = parser.parse_args()
    OUT.mkdir(exist_ok=True)
    only = set(args.only.split(","))
    lines = ["# The anisotropy zone: the paper's claims with numbers (benchmarks/anisotropy_zone.py)", ""]
    if "1" in only:
        lines += saturation_table(args.quick, args.workers) + [""]
    if "2" in only:
        lines += bound_table(args.quick, args.workers) + [""]
    if "3" in only:
        lines += q_table(args.workers) + [""]
    if "4" in only:
        lines += sphere_table(args.quick, args.workers) + [""]
    name = "anisotropy_zone" + ("_quick" if args.quick else "") + ("" if only == {"1", "2", "3", "4"} else "_" + "".join(sorted(only)))
    (OUT / f"{name}.md").write_text("\n".join(lines))
    print("\n".join(lines))


if __name__ == "__main__":
    main()
