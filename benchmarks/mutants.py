"""Mutation testing: does the test suite fail when the code is wrong where it matters?

Each mutant is one small, plausible mistake (the list of issue 7 plus a few), applied to a
copy of the working tree; the copy's tests are run (``-m "not slow"``, first on the test
files most likely to catch it, then, for a survivor, on the whole fast suite) and the number
of failing tests is counted.  A mutant is *killed* when at least one test fails.

    python benchmarks/mutants.py                 # all mutants, table to benchmarks/out/mutants.md
    python benchmarks/mutants.py --only pi_in_q  # one mutant
    python benchmarks/mutants.py --full          # every mutant against the whole fast suite
    python benchmarks/mutants.py --random 20 --seed 1   # sampled operator/constant mutants

``--random N`` draws N mutation sites uniformly from the tokens of ``shells``,
``continuation`` and ``analysis`` (an arithmetic or comparison operator swapped, a numeric
literal changed) as a mutation-testing tool such as mutmut does, skipping mutants that do not
compile; each runs the whole fast suite with ``-x`` (a hang past ``--timeout`` counts as
killed).  The sample's survival rate comes with a 95 % Wilson interval.  (mutmut itself
runs every mutant of the ~10^4 sites here against a 2-minute suite: weeks on two cores.)

The copy is imported ahead of any installed (editable) droploon because pytest runs from
its root (``python -m pytest`` puts the working directory first on sys.path); the script
checks this before counting.
"""
from __future__ import annotations

import argparse
import pathlib
import re
import shutil
import subprocess
import sys
import tempfile
import time
from dataclasses import dataclass

ROOT = pathlib.Path(__file__).resolve().parents[1]
OUT = ROOT / "benchmarks" / "out"


@dataclass(frozen=True)
class Mutant:
    name: str
    description: str
    path: str
    old: str
    new: str
    tests: tuple[str, ...]  # the first files to try


MUTANTS = [
    Mutant("volume_stability_all_true", "volume-control stability flag set to all True",
           "analysis/stability.py", "stable_volume = sign == sign[reference_index]",
           "stable_volume = np.ones(sign.shape, dtype=bool)",
           ("tests/test_analysis.py", "tests/test_trace.py", "tests/test_records.py")),
    Mutant("pressure_stability_rule", "pressure-control stability equal to volume-control stability",
           "analysis/stability.py",
           "stable_pressure = stable_volume & (pressure_volume_slope(dpressure_ds, dvolume_ds) > 0)",
           "stable_pressure = stable_volume.copy()",
           ("tests/test_analysis.py", "tests/test_trace.py", "tests/test_records.py")),
    Mutant("volume_is_area", "the branch dataset's volume_stretch filled with the area stretch",
           "shells/branch_data.py", '"volume_stretch": ("point", volume,', '"volume_stretch": ("point", area,',
           ("tests/test_records.py", "tests/test_trace.py", "tests/test_baseline.py")),
    Mutant("critical_linear", "critical-stretch extrapolation linear instead of quadratic",
           "analysis/critical.py", "return float(quadratic), float(abs(quadratic - linear)",
           "return float(linear), float(abs(quadratic - linear)",
           ("tests/test_analysis.py", "tests/test_trace.py", "tests/test_baseline.py")),
    Mutant("pi_in_q", "the factor pi of Q_estimate doubled", "analysis/anisotropy.py",
           "return float(decay * lambda_s_cap / np.pi / np.sqrt(area_stretch))",
           "return float(decay * lambda_s_cap / (2.0 * np.pi) / np.sqrt(area_stretch))",
           ("tests/test_measures.py", "tests/test_analysis.py", "tests/test_maps.py")),
    Mutant("lambda_s_cap_at_apex", "lambda_s^cap from the apex tension instead of the rim's",
           "shells/measures.py", 'sigma = end[model.state_index("sigma_s")]',
           'sigma = lay.states(w)[0][model.state_index("sigma_s")]',
           ("tests/test_measures.py", "tests/test_analysis.py")),
    Mutant("s0_star_slope", "s0* from a wrong slope a' (the lambda_phi' term of a' dropped)",
           "shells/measures.py", "a_rate = z_rate[0] / lp - zs[0] * lp_rate / lp ** 2", "a_rate = z_rate[0] / lp",
           ("tests/test_measures.py", "tests/test_analysis.py")),
    Mutant("solve_out_not_written", "`droploon solve --out` does not write its file", "droploon/cli.py",
           "write_netcdf(sol.profile, args.out)", "pass", ("tests/test_cli.py",)),
    Mutant("error_estimate_scaled", "the pressure error estimate scaled by 0.2", "shells/solve.py",
           "self._error = estimate_pressure_error(self)", "self._error = 0.2 * estimate_pressure_error(self)",
           ("tests/test_collocation.py", "tests/test_second_method.py", "tests/test_observables.py")),
    Mutant("wrong_neo_hooke", "neo-Hooke tensions plus 0.3 G (lambda_s - lambda_phi)^2", "shells/laws.py",
           "            1.0 + shear * (lambda_s / lambda_phi - inv_j3),\n            1.0 + shear * (lambda_phi / lambda_s - inv_j3),",
           "            1.0 + shear * (lambda_s / lambda_phi - inv_j3 + 0.3 * (lambda_s - lambda_phi) ** 2),\n"
           "            1.0 + shear * (lambda_phi / lambda_s - inv_j3 + 0.3 * (lambda_s - lambda_phi) ** 2),",
           ("tests/test_second_method.py", "tests/test_measures.py")),
    Mutant("sector_length", "reference length L0 = pi - arccos(rho) instead of pi - arcsin(rho)",
           "shells/geometry.py", "(ops.asin(rho) if ops is ca else ops.arcsin(rho))",
           "(ops.acos(rho) if ops is ca else ops.arccos(rho))",
           ("tests/test_reference_shooting.py", "tests/test_analytic.py", "tests/test_second_method.py")),
]


def _copy_tree(dest: pathlib.Path) -> None:
    files = subprocess.run(["git", "ls-files", "-co", "--exclude-standard"], cwd=ROOT, check=True,
                           capture_output=True, text=True).stdout.split()
    for name in files:
        src = ROOT / name
        if src.is_file():
            target = dest / name
            target.parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src, target)


def _apply(tree: pathlib.Path, mutant: Mutant) -> None:
    path = tree / mutant.path
    text = path.read_text()
    count = text.count(mutant.old)
    if count < 1:
        raise SystemExit(f"mutant {mutant.name}: the text to mutate is not in {mutant.path} (code changed?)")
    path.write_text(text.replace(mutant.old, mutant.new))


def _pytest(tree: pathlib.Path, targets, stop_first: bool = False) -> tuple[int, int, str]:
    """(failed, passed, tail) of ``python -m pytest targets -m 'not slow'`` in ``tree``."""
    cmd = [sys.executable, "-m", "pytest", *targets, "-q", "-rfE", "-m", "not slow", "-p", "no:cacheprovider"]
    if stop_first:
        cmd.append("-x")
    try:
        proc = subprocess.run(cmd, cwd=tree, capture_output=True, text=True, timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        return 1, 0, f"timed out after {TIMEOUT:.0f} s"
    lines = proc.stdout.strip().splitlines()
    failing = [line for line in lines if line.startswith(("FAILED ", "ERROR "))]
    tail = failing[0] if failing else (lines[-1] if lines else proc.stderr[-300:])
    failed = len(failing)
    passed = sum(int(n) for n in re.findall(r"(\d+) passed", proc.stdout))
    if proc.returncode != 0 and failed == 0:  # collection error, crash: the mutant broke the suite
        failed = 1
    return failed, passed, tail


def _check_shadowing(tree: pathlib.Path) -> None:
    out = subprocess.run([sys.executable, "-c", "import shells, analysis; print(shells.__file__)"], cwd=tree,
                         capture_output=True, text=True, check=True).stdout.strip()
    if not out.startswith(str(tree)):
        raise SystemExit(f"the copy does not shadow the installed package (shells from {out})")


TIMEOUT = 900.0


def run(mutants, full: bool, stop_first: bool = False) -> list[dict]:
    rows = []
    for mutant in mutants:
        with tempfile.TemporaryDirectory(prefix="droploon-mutant-") as tmp:
            tree = pathlib.Path(tmp)
            _copy_tree(tree)
            _check_shadowing(tree)
            _apply(tree, mutant)
            started = time.perf_counter()
            failed, passed, tail = _pytest(tree, ["tests"] if full else list(mutant.tests), stop_first)
            scope = "fast suite" if full else "targeted files"
            if failed == 0 and not full:
                failed, passed, tail = _pytest(tree, ["tests"])
                scope = "fast suite"
            rows.append({"name": mutant.name, "description": mutant.description, "failed": failed,
                         "scope": scope, "seconds": time.perf_counter() - started, "tail": tail})
            print(f"{mutant.name:28s} {'killed' if failed else 'SURVIVED':8s} {failed:4d} failing ({scope}) "
                  f"{rows[-1]['seconds']:.0f} s", flush=True)
    return rows


SWAPS = {"+": "-", "-": "+", "*": "/", "/": "*", "<": "<=", "<=": "<", ">": ">=", ">=": ">", "==": "!=",
         "!=": "==", "**": "*"}


def _sites(packages=("shells", "continuation", "analysis")):
    """(path, line, col, old, new) of every operator and number token of the packages' code."""
    import io
    import tokenize

    out = []
    for package in packages:
        for path in sorted((ROOT / package).rglob("*.py")):
            rel = str(path.relative_to(ROOT))
            for tok in tokenize.generate_tokens(io.StringIO(path.read_text()).readline):
                if tok.type == tokenize.OP and tok.string in SWAPS:
                    out.append((rel, tok.start[0], tok.start[1], tok.string, SWAPS[tok.string]))
                elif tok.type == tokenize.NUMBER and not tok.string.endswith("j"):
                    value = tok.string
                    new = "2" if value in ("0", "0.0") else ("0" if value in ("1", "1.0") else f"({value} + 1)")
                    out.append((rel, tok.start[0], tok.start[1], value, new))
    return out


def random_mutants(count: int, seed: int) -> list[Mutant]:
    """``count`` compiling single-token mutants drawn uniformly (seeded) from :func:`_sites`."""
    import ast
    import random

    sites = _sites()
    rng = random.Random(seed)
    chosen: list[Mutant] = []
    while len(chosen) < count:
        rel, line, col, old, new = sites[rng.randrange(len(sites))]
        lines = (ROOT / rel).read_text().splitlines(keepends=True)
        text = lines[line - 1]
        mutated_line = text[:col] + new + text[col + len(old):]
        try:
            ast.parse("".join(lines[: line - 1] + [mutated_line] + lines[line:]))
        except SyntaxError:
            continue
        chosen.append(Mutant(f"{rel}:{line}:{col}", f"`{rel}:{line}` `{old}` -> `{new}`: `{text.strip()[:70]}`",
                             rel, text, mutated_line, ("tests",)))
    return chosen


def wilson(k: int, n: int, z: float = 1.96) -> tuple[float, float]:
    """95 % Wilson score interval of a binomial proportion k/n."""
    if n == 0:
        return 0.0, 1.0
    p = k / n
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * ((p * (1 - p) / n + z * z / (4 * n * n)) ** 0.5) / (1 + z * z / n)
    return max(0.0, centre - half), min(1.0, centre + half)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", help="comma-separated mutant names")
    parser.add_argument("--full", action="store_true", help="run the whole fast suite for every mutant")
    parser.add_argument("--random", type=int, default=0, help="sample this many operator/constant mutants instead")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--timeout", type=float, default=900.0, help="seconds per mutant before it counts as killed")
    args = parser.parse_args()
    global TIMEOUT
    TIMEOUT = args.timeout
    chosen = random_mutants(args.random, args.seed) if args.random else MUTANTS
    if args.only:
        names = set(args.only.split(","))
        chosen = [m for m in MUTANTS if m.name in names]
        if len(chosen) != len(names):
            raise SystemExit(f"unknown mutants: {sorted(names - {m.name for m in MUTANTS})}")
    rows = run(chosen, args.full or bool(args.random), stop_first=bool(args.random))
    killed = sum(1 for r in rows if r["failed"])
    OUT.mkdir(parents=True, exist_ok=True)
    lines = ["| mutant | failing tests | where counted |", "|---|---|---|"]
    lines += [f"| {r['description']} | {r['failed']} | {r['scope']} |" for r in rows]
    low, high = wilson(len(rows) - killed, len(rows))
    lines.append(f"\n{killed} of {len(rows)} mutants killed (survival rate {1 - killed / len(rows):.0%}, "
                 f"95 % interval {low:.0%}-{high:.0%}).")
    name = f"mutants_random_seed{args.seed}.md" if args.random else "mutants.md"
    (OUT / name).write_text("\n".join(lines) + "\n")
    print(lines[-1].strip())
    return 0 if killed == len(rows) else 1


if __name__ == "__main__":
    sys.exit(main())
