"""The critical stretch on a pinned capillary: continuation (shells.trace) vs the limit problem.

Run:  python benchmarks/critical_table.py   (about 1 minute; writes benchmarks/out/critical_table.md)
"""
from __future__ import annotations

import pathlib
import time

from tqdm import tqdm

import shells
from shells import analytic

OUT = pathlib.Path(__file__).parent / "out"


def main():
    rows = []
    grid = [(a, r) for a in (0.1, 0.5, 1.0, 10.0) for r in (0.1, 0.5, 0.9)]
    for alpha, rho in tqdm(grid, desc="critical stretches"):
        law = shells.NeoHooke(alpha=alpha)
        started = time.perf_counter()
        ds = shells.trace(shells.Scene(law, rho), stretch_max=1.01).dataset
        elapsed = time.perf_counter() - started
        limit = shells.critical_state(law, rho)
        crit, err = ds.attrs["critical_area_stretch"], ds.attrs["critical_area_stretch_error"]
        rows.append((alpha, rho, crit, err, limit.area_stretch, abs(crit - limit.area_stretch),
                     analytic.sphere_critical_area_stretch(law), limit.collar_length, elapsed))
    lines = [
        "| alpha | rho | lambda_A,c (continuation) | error estimate | lambda_A,c (limit problem) | difference | sphere value | collar length | trace time (s) |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    lines += [f"| {a:g} | {r:g} | {c:.10f} | {e:.1e} | {l:.10f} | {d:.1e} | {s:.10f} | {cl:.4f} | {t:.1f} |" for a, r, c, e, l, d, s, cl, t in rows]
    OUT.mkdir(exist_ok=True)
    (OUT / "critical_table.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
