"""Where a warm trace spends its time: by package function and by native library (issue 8).

Run:  python benchmarks/where_time_goes.py [--seconds 30] [--rate 300]
      (needs py-spy: ``pip install py-spy``; otherwise it says so and exits)

Samples (py-spy, native frames included) a loop of warm traces of AUTO's job (inflation to
lambda_A = 4, deflation to DeltaP_hat = 0.01, neo-Hooke, four scenes as in auto_ratio.py) and
prints

* the share of the samples whose innermost frame is in each library: what is computation
  (OpenBLAS, the generated-C kernels, CasADi) against interpretation and dispatch (Python
  frames, NumPy's C dispatch, libc: allocation and copies);
* the inclusive share of the package's functions (the step, the point's record, the error
  estimate, the factorisations, ...).

The first is the floor a compiled corrector could reach with today's algorithms: what is left
when only the computation remains.  Results in benchmarks/out/where_time_goes.md.
"""
from __future__ import annotations

import argparse
import collections
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
LOOP = """
import time, shells
scenes = [shells.Scene(shells.NeoHooke(alpha=a), r) for a, r in ((1, 0.5), (10, 0.5), (10, 0.9), (0.5, 0.1))]
for s in scenes:
    shells.trace(s, stretch_max=4.0, pressure_stop=0.01)
start = time.perf_counter()
while time.perf_counter() - start < {seconds}:
    for s in scenes:
        shells.trace(s, stretch_max=4.0, pressure_stop=0.01)
"""
#: innermost-frame library -> category
CATEGORIES = (("openblas", "OpenBLAS (LAPACK/BLAS)"), ("casadi", "CasADi"),
              ("_multiarray", "NumPy C (dispatch, small ops)"), ("numpy", "NumPy C (dispatch, small ops)"),
              ("libpython", "Python interpreter"), ("libc", "libc/libm (allocation, copies)"),
              ("libm", "libc/libm (allocation, copies)"), ("scipy", "SciPy C"))


def _category(frame: str) -> str:
    match = re.search(r"\(([^)]*)\)", frame)
    where = match.group(1) if match else "?"
    if where.split(":")[0].endswith(".py") or "<frozen" in where:
        return "Python frames"
    if re.search(r"-[0-9a-f]{24}\.so", where):  # the generated-C cache's naming (codegen.library_path)
        return "generated-C kernels"
    for needle, name in CATEGORIES:
        if needle in where:
            return name
    return "other native"


def _name(frame: str) -> str:
    frame = re.sub(r" \(.*?(/main/|site-packages/)", " (", frame)
    return re.sub(r":\d+\)$", ")", frame)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=30.0)
    parser.add_argument("--rate", type=int, default=300)
    args = parser.parse_args()
    spy = shutil.which("py-spy")
    if spy is None:
        print("py-spy is not installed: pip install py-spy")
        return
    with tempfile.TemporaryDirectory() as tmp:
        script, raw = Path(tmp) / "loop.py", Path(tmp) / "raw.txt"
        script.write_text(LOOP.format(seconds=args.seconds))
        subprocess.run([spy, "record", "--native", "-r", str(args.rate), "-f", "raw", "-o", str(raw), "--",
                        sys.executable, str(script)], check=True, capture_output=True)
        lines = raw.read_text().splitlines()
    by_library: collections.Counter = collections.Counter()
    inclusive: collections.Counter = collections.Counter()
    total = 0
    for line in lines:
        stack, _, count = line.rpartition(" ")
        frames = stack.split(";")
        n = int(count)
        total += n
        by_library[_category(frames[-1])] += n
        for name in {_name(f) for f in frames if "/main/" in f or "(shells/" in f or "(continuation/" in f}:
            inclusive[name] += n
    out = [f"Warm traces of AUTO's job, {args.seconds:g} s sampled at {args.rate} Hz ({total} samples), "
           f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}", "",
           "| innermost frame in | share of samples |", "|---|---|"]
    out += [f"| {name} | {100 * v / total:.1f} % |" for name, v in by_library.most_common()]
    out += ["", "| package function (inclusive) | share |", "|---|---|"]
    out += [f"| `{name}` | {100 * v / total:.1f} % |" for name, v in inclusive.most_common(40)]
    text = "\n".join(out) + "\n"
    print(text)
    (HERE / "out").mkdir(exist_ok=True)
    (HERE / "out" / "where_time_goes.md").write_text(text)


if __name__ == "__main__":
    main()
