"""Where the cold start of the main job goes: `droploon trace --out x.nc` in a fresh process (issue 8).

Run:  python benchmarks/cold_start.py [--repeats 5]      (~30 s)

Two measurements, each in fresh processes:

* the wall time of the command itself (``subprocess``, no profiler), median of the repeats, as
  it runs by default (the deflation in a forked process beside the inflation) and with
  ``--serial``, and of ``python -c "import shells"``;
* a breakdown from a profiled run with ``--serial`` (so that one profile sees all the work) (cProfile inside the fresh process: it slows Python-heavy
  parts by ~1.3-1.5x, so the shares matter, not the sums): start-up imports (before the
  command runs), kernel builds (CasADi functions per law type and degree), the continuation
  steps, the per-point error estimates, measures and profiles, the table/summary and the
  netCDF write, and the lazy imports met on the way (scipy, netCDF4).

The phases are found by function name, so this script follows the package's layout; it prints
what it could not find.  Results in benchmarks/out/cold_start.md.
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

OUT = Path(__file__).parent / "out"

#: phase -> (file suffix, function name) whose cumulative time is the phase
PHASES = {
    "kernel builds": ("continuation/collocation/kernel.py", "__init__"),
    "continuation (everything below)": ("continuation/palc.py", "continuation"),
    "  steps (predictor, corrector, step control)": ("continuation/palc.py", "step"),
    "  point callback (all per-point records)": ("shells/branch.py", "point_callback"),
    "    2N error estimates": ("shells/solve.py", "estimate_errors_at"),
    "    measures (lambda_s^cap, s0*, Q, ...)": ("shells/measures.py", "recorded_measures"),
    "    profiles on the common grid": ("shells/branch.py", "_profile"),
    "  mesh adaptation": ("shells/branch.py", "adapt"),
    "table and summary": ("shells/branch.py", "summary"),
    "netCDF write": ("shells/io.py", "write_netcdf"),
}

PROFILED = r"""
import cProfile, pstats, sys, time, json, os
t0 = time.perf_counter()
from droploon import cli
t_import = time.perf_counter() - t0
profile = cProfile.Profile()
profile.enable()
try:
    cli.main(["trace", "--quiet", "--serial", "--out", sys.argv[1]])  # serial: the profile sees all the work
except SystemExit:
    pass
profile.disable()
total = time.perf_counter() - t0
stats = pstats.Stats(profile).stats
rows = {}
for (file, line, name), (cc, nc, tt, ct, callers) in stats.items():
    rows.setdefault(f"{file}:{name}", 0.0)
    rows[f"{file}:{name}"] = max(rows[f"{file}:{name}"], ct)
imports = sum(ct for (file, line, name), (cc, nc, tt, ct, callers) in stats.items()
              if name == "_find_and_load" and file.startswith("<frozen"))
json.dump({"startup_imports": t_import, "total": total, "lazy_imports": imports, "functions": rows}, open(sys.argv[2], "w"))
"""


def _wall(command, repeats: int) -> list:
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        times.append(time.perf_counter() - t0)
    return times


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeats", type=int, default=5)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "branch.nc")
        trace, serial, imports = [], [], []
        for _ in range(args.repeats):  # interleaved
            trace += _wall(["droploon", "trace", "--quiet", "--out", out], 1)
            serial += _wall(["droploon", "trace", "--quiet", "--serial", "--out", out], 1)
            imports += _wall([sys.executable, "-c", "import shells"], 1)
        report = os.path.join(tmp, "profile.json")
        subprocess.run([sys.executable, "-c", PROFILED, out, report], check=True, stdout=subprocess.DEVNULL)
        data = json.load(open(report))
    functions = data["functions"]
    lines = [f"`droploon trace --quiet --out x.nc` wall time: median {statistics.median(trace):.2f} s "
             f"(min {min(trace):.2f}, n = {len(trace)}); with `--serial` {statistics.median(serial):.2f} s "
             f"(min {min(serial):.2f}); `python -c \"import shells\"`: median "
             f"{statistics.median(imports):.3f} s (min {min(imports):.3f}); {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
             f"load {os.getloadavg()[0]:.1f}", "",
             f"Profiled run (`--serial`, cProfile, in-process total {data['total']:.2f} s):", "",
             "| phase | s |", "|---|---|",
             f"| start-up imports (before the command runs, unprofiled) | {data['startup_imports']:.2f} |",
             f"| lazy imports met during the run (scipy, netCDF4, ...) | {data['lazy_imports']:.2f} |"]
    for phase, (suffix, name) in PHASES.items():
        found = [value for key, value in functions.items() if key.endswith(f"{suffix}:{name}")]
        lines.append(f"| {phase} | {max(found):.2f} |" if found else f"| {phase} | (not found: {suffix}:{name}) |")
    text = "\n".join(lines)
    OUT.mkdir(exist_ok=True)
    (OUT / "cold_start.md").write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
