"""Generated C kernels (DROPLOON_CODEGEN) against CasADi's SX virtual machine.

Run:  python benchmarks/bench_codegen.py [--pairs 2]   (~2-3 minutes; writes benchmarks/out/bench_codegen.{json,md})

Measured in one run, in a temporary cache directory (never the user's):
1. the build of each law's kernels (degree 4, Gauss-Legendre) with an empty cache: SX only,
   SX + C generation + compilation (one compiler process per kernel, concurrently), and with
   the cache warm (checksum, dlopen, the check against the SX function);
2. one mapped evaluation of each kernel (neo-Hooke) at N = 16, 36, 54 intervals, SX and C;
3. the twelve paper branches (alpha in {0.1, 0.5, 1, 10} x rho in {0.1, 0.5, 0.9}, inflation to 4
   and deflation to DeltaP_hat = 1e-6) in a fresh process each, codegen off and on (warm cache)
   alternately, after one warm-up branch in the same process.
"""
from __future__ import annotations

import argparse
import json
import os
import pathlib
import subprocess
import sys
import tempfile
import time

import numpy as np

HERE = pathlib.Path(__file__).parent
ROOT = HERE.parent
OUT = HERE / "out"
sys.path.insert(0, str(HERE))

from common import machine_info  # noqa: E402

TWELVE = """
import time, shells
shells.trace(shells.Scene(shells.NeoHooke(alpha=10.0), 0.5), stretch_max=2.0, deflate=False)  # warm-up: builds
started, cpu = time.perf_counter(), time.process_time()
points = 0
for alpha in (0.1, 0.5, 1.0, 10.0):
    for rho in (0.1, 0.5, 0.9):
        points += shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=4.0).dataset.sizes["point"]
print(time.perf_counter() - started, time.process_time() - cpu, points)
"""


def builds(cache: str) -> list:
    import shells
    from continuation.collocation import codegen
    from continuation.collocation.kernel import Kernel
    from shells.model import shape_model

    laws = [shells.Gibbs(alpha=1.0), shells.NeoHooke(alpha=10.0), shells.CompressibleNeoHooke(alpha=10.0),
            shells.Hooke(alpha=10.0), shells.NonlinearHooke(alpha=10.0)]
    rows = []
    for law in laws:
        model = shape_model(law)
        times = {}
        for label, setting in (("sx", "0"), ("c_cold", "1"), ("c_warm", "1")):
            os.environ["DROPLOON_CODEGEN"] = setting
            codegen.clear_memory_cache()
            started = time.perf_counter()
            k = Kernel(model, 4, "legendre")
            times[label] = time.perf_counter() - started
            if label == "c_cold":
                assert k.generated == ("interval", "interval_values", "interval_hvp"), k.generated
        size = sum(p.stat().st_size for p in pathlib.Path(cache).glob("*.so"))
        source = sum(len(codegen._source(k.sx[name])) for name in k.sx)
        rows.append({"law": type(law).__name__, **times, "c_source_kB": source / 1e3, "cache_kB_total": size / 1e3})
    os.environ["DROPLOON_CODEGEN"] = "0"
    return rows


def evaluations() -> list:
    import shells
    from continuation.collocation.kernel import Buffers, Kernel
    from shells.model import shape_model

    os.environ["DROPLOON_CODEGEN"] = "1"
    k = Kernel(shape_model(shells.NeoHooke(alpha=10.0)), 4, "legendre")
    os.environ["DROPLOON_CODEGEN"] = "0"
    rows = []
    for name in ("interval", "interval_values", "interval_hvp"):
        extra = [4, 5, 7] if name == "interval_hvp" else [4, 5]
        for N in (16, 36, 54):
            row = {"kernel": name, "N": N}
            for label, f in (("sx", k.sx[name]), ("c", getattr(k, name))):
                b = Buffers(f.map("m", "serial", N, extra, []))
                rng = np.random.default_rng(0)
                for a in b.inputs:
                    a[:] = rng.uniform(0.1, 0.2, a.size)
                b()
                repeats = 300
                started = time.perf_counter()
                for _ in range(repeats):
                    b()
                row[f"{label}_ms"] = 1e3 * (time.perf_counter() - started) / repeats
            rows.append(row)
    return rows


def twelve(cache: str, pairs: int) -> list:
    rows = []
    for i in range(pairs):
        for setting in ("0", "1"):
            env = dict(os.environ, DROPLOON_CODEGEN=setting, DROPLOON_CACHE_DIR=cache,
                       PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
            out = subprocess.run([sys.executable, "-c", TWELVE], env=env, capture_output=True, text=True, check=True).stdout
            seconds, cpu, points = out.split()
            rows.append({"pair": i, "codegen": setting, "time_s": float(seconds), "cpu_s": float(cpu), "points": int(points)})
            print(rows[-1], flush=True)
    return rows


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--pairs", type=int, default=2, help="twelve-branch runs per setting (interleaved)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="droploon-bench-cache-") as cache:
        os.environ["DROPLOON_CACHE_DIR"] = cache
        results = {"command": "python benchmarks/bench_codegen.py " + " ".join(sys.argv[1:]), "machine": machine_info(),
                   "load_before": os.getloadavg()[0]}
        print("building", flush=True)
        results["builds"] = builds(cache)
        results["evaluations"] = evaluations()
        results["twelve_branches"] = twelve(cache, args.pairs)
        results["load_after"] = os.getloadavg()[0]
    OUT.mkdir(exist_ok=True)
    (OUT / "bench_codegen.json").write_text(json.dumps(results, indent=2, default=float))
    lines = [f"Command: `{results['command']}`; load {results['load_before']:.1f} before, {results['load_after']:.1f} after", "",
             "| law | SX build (s) | SX + C, empty cache (s) | SX + C, warm cache (s) | C source (kB) |", "|---|---|---|---|---|"]
    lines += [f"| {r['law']} | {r['sx']:.3f} | {r['c_cold']:.2f} | {r['c_warm']:.3f} | {r['c_source_kB']:.0f} |"
              for r in results["builds"]]
    lines += ["", "| kernel | N | SX (ms) | C (ms) | SX / C |", "|---|---|---|---|---|"]
    lines += [f"| {r['kernel']} | {r['N']} | {r['sx_ms']:.3f} | {r['c_ms']:.3f} | {r['sx_ms'] / r['c_ms']:.1f} |"
              for r in results["evaluations"]]
    lines += ["", "| pair | codegen | twelve branches, wall (s) | CPU (s) | points |", "|---|---|---|---|---|"]
    lines += [f"| {r['pair']} | {r['codegen']} | {r['time_s']:.2f} | {r['cpu_s']:.2f} | {r['points']} |"
              for r in results["twelve_branches"]]
    on = {r["pair"]: r for r in results["twelve_branches"] if r["codegen"] == "1"}
    off = {r["pair"]: r for r in results["twelve_branches"] if r["codegen"] == "0"}
    for key in ("time_s", "cpu_s"):
        ratios = sorted(on[i][key] / off[i][key] for i in on)
        lines.append(f"\non/off {key[:-2]} per pair: {', '.join(f'{x:.2f}' for x in ratios)} (median {float(np.median(ratios)):.2f})")
    (OUT / "bench_codegen.md").write_text("\n".join(lines) + "\n")
    print("\n".join(lines))


if __name__ == "__main__":
    main()
