"""Check the paper's quantitative claims on the anisotropy zone with numbers.

Run:  python benchmarks/paper_claims.py   (~3 minutes; writes benchmarks/out/paper_claims.md and
the saturation dataset benchmarks/out/paper_claims_saturation.nc)

Claims (paper Sec. 4.2):
  (a) lambda_s^cap saturates at large inflation at ~ 1.47 (Rn/R0)^(-1/3) for alpha > 1;
  (b) s0* <= Rn/2 (Eq. decaylength);
  (c) saturation sets in at lambda_A^dagger ~ (lambda_s^cap)^(3/2).
The saturation value, lambda_A^dagger and the power-law fit come from ``analysis.saturation``
(definitions in analysis/scalings.py), the anisotropy measures from ``analysis.anisotropy_dataset``.
"""
from __future__ import annotations

import pathlib

import numpy as np
from tqdm import tqdm

import analysis
import shells

OUT = pathlib.Path(__file__).parent / "out"
ALPHAS = (2.0, 10.0)
RHOS = (0.05, 0.1, 0.2, 0.5, 0.9)


def anisotropy_branches(stretch_max=60.0):
    """Anisotropy datasets of the inflation branches, in the order (alpha, rho) of ALPHAS x RHOS."""
    out = []
    for alpha in tqdm(ALPHAS, desc="alpha"):
        for rho in tqdm(RHOS, desc="rho", leave=False):
            tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=stretch_max, deflate=False, profile_points=401)
            out.append(analysis.anisotropy_dataset(tr.dataset))
    return out


def decay_bound(an):
    """(max s0*/rho over lambda_A > 1, the lambda_A where it is reached, median s0*/rho) of one branch."""
    rho = float(an.attrs["capillary_ratio"])
    area, decay = an.area_stretch.values, an.decay_length.values
    inflated = area > 1.001
    ratio = decay[inflated] / rho
    worst = int(np.nanargmax(ratio))
    return float(np.nanmax(ratio)), float(area[inflated][worst]), float(np.nanmedian(ratio))


def claims(anisotropy):
    """The table lines (markdown) and the saturation dataset from the anisotropy datasets of the branches."""
    sat = analysis.saturation(anisotropy)
    bounds = {(float(an.attrs["alpha"]), float(an.attrs["capillary_ratio"])): decay_bound(an) for an in anisotropy}
    lines = ["| alpha | rho | max lambda_s^cap | 1.47 rho^(-1/3) | at lambda_A | lambda_A^dagger (95 %) | (lambda_s^cap)^(3/2) | max s0*/rho (lambda_A > 1) | at lambda_A | median s0*/rho |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    for i, alpha in enumerate(sat.alpha.values):
        for j, rho in enumerate(sat.capillary_ratio.values):
            point = sat.isel(alpha=i, capillary_ratio=j)
            plateau = float(point.lambda_s_cap_saturation)
            mx, amx, md = bounds[(float(alpha), float(rho))]
            lines.append(f"| {alpha:g} | {rho:g} | {plateau:.4f} | {float(point.paper_saturation):.4f} | {float(point.saturation_area_stretch):.2f} | "
                         f"{float(point.dagger_area_stretch):.2f} | {plateau ** 1.5:.2f} | {mx:.3f} | {amx:.3f} | {md:.3f} |")
    for i, alpha in enumerate(sat.alpha.values):
        lines.append(f"\nalpha = {alpha:g}: least-squares fit max lambda_s^cap = {float(sat.fit_prefactor[i]):.3f} "
                     f"rho^({float(sat.fit_exponent[i]):.3f}) (paper: 1.47 rho^(-0.333))")
    return lines, sat


def main(stretch_max=60.0):
    lines, sat = claims(anisotropy_branches(stretch_max))
    OUT.mkdir(exist_ok=True)
    (OUT / "paper_claims.md").write_text("\n".join(lines) + "\n")
    sat.to_netcdf(OUT / "paper_claims_saturation.nc")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
