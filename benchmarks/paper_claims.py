"""Check the paper's quantitative claims on the anisotropy zone with numbers.

Run:  python benchmarks/paper_claims.py   (~3 minutes; writes benchmarks/out/paper_claims.md)

Claims (paper Sec. 4.2):
  (a) lambda_s^cap saturates at large inflation at ~ 1.47 (Rn/R0)^(-1/3) for alpha > 1;
  (b) s0* <= Rn/2 (Eq. decaylength);
  (c) saturation sets in at lambda_A^dagger ~ (lambda_s^cap)^(3/2).
"""
from __future__ import annotations

import pathlib

import numpy as np
from tqdm import tqdm

import analysis
import shells

OUT = pathlib.Path(__file__).parent / "out"
RHOS = (0.05, 0.1, 0.2, 0.5, 0.9)


def main(stretch_max=60.0):
    rows, plateaus = [], {}
    for alpha in tqdm((2.0, 10.0), desc="alpha"):
        for rho in tqdm(RHOS, desc="rho", leave=False):
            tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=stretch_max, deflate=False, profile_points=401)
            an = analysis.anisotropy_dataset(tr.dataset)
            area, cap, decay = an.area_stretch.values, an.rim_lambda_s.values, an.decay_length.values
            plateau = float(np.max(cap))
            dagger = float(np.interp(0.95 * plateau, cap[: np.argmax(cap) + 1], area[: np.argmax(cap) + 1]))
            inflated = area > 1.001
            ratio = decay[inflated] / rho
            worst = int(np.nanargmax(ratio))
            plateaus[(alpha, rho)] = plateau
            rows.append((alpha, rho, plateau, 1.47 * rho ** (-1 / 3), float(area[np.argmax(cap)]), dagger, plateau ** 1.5,
                         float(np.nanmax(ratio)), float(area[inflated][worst]), float(np.nanmedian(ratio))))
    lines = ["| alpha | rho | max lambda_s^cap | 1.47 rho^(-1/3) | at lambda_A | lambda_A^dagger (95 %) | (lambda_s^cap)^(3/2) | max s0*/rho (lambda_A > 1) | at lambda_A | median s0*/rho |",
             "|---|---|---|---|---|---|---|---|---|---|"]
    lines += [f"| {a:g} | {r:g} | {p:.4f} | {pp:.4f} | {am:.2f} | {ad:.2f} | {c32:.2f} | {mx:.3f} | {amx:.3f} | {md:.3f} |" for a, r, p, pp, am, ad, c32, mx, amx, md in rows]
    for alpha in (2.0, 10.0):
        rho = np.array(RHOS)
        cap = np.array([plateaus[(alpha, r)] for r in RHOS])
        b, log_c = np.polyfit(np.log(rho), np.log(cap), 1)
        lines.append(f"\nalpha = {alpha:g}: least-squares fit max lambda_s^cap = {np.exp(log_c):.3f} rho^({b:.3f}) (paper: 1.47 rho^(-0.333))")
    OUT.mkdir(exist_ok=True)
    (OUT / "paper_claims.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
