#!/usr/bin/env python3
"""AUTO-07p benchmark driver for the droploon shape equations.

Compiles ``droploon.f90`` against an installed AUTO-07p once, then runs AUTO's
pseudo-arclength continuation (IPS=4 boundary value problem) in the prescribed area
stretch lambda_A = PAR(1), with the pressure P = PAR(2) and the volume stretch V/V0 = PAR(5)
free, starting from the exact reference state lambda_A = 1.  Area and volume enter either as
extra ODE states (--formulation states, NDIM=7, default) or as AUTO integral conditions
(--formulation integrals, NDIM=5).  It reports (lambda_A, P, V/V0)
at AUTO's user-defined output points (UZR), the number of continuation steps, the Newton
iterations, and the wall time of the AUTO executable alone (compilation excluded; median of
a few repeats).  It can also follow the deflation branch from lambda_A = 1 downwards until
P <= p_min or AUTO stops.

Nothing here is a dependency of the droploon package, and this script never installs
anything: if AUTO-07p (or gfortran) is missing it prints how to install it and exits 0.

Usage (see README.md in this folder)::

    python benchmarks/auto07p/run_auto.py                 # the accuracy/speed check table
    python benchmarks/auto07p/run_auto.py inflate --alpha 10 --rho 0.5 --ntst 40 --ncol 4 \\
        --stretch-max 2 --uz 1.5 2.0 --jac 1
    python benchmarks/auto07p/run_auto.py deflate --alpha 1 --rho 0.5
"""
from __future__ import annotations

import argparse
import glob
import itertools
import json
import math
import os
import re
import shlex
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

HERE = Path(__file__).resolve().parent
EQUATIONS = HERE / "droploon.f90"
CONSTANTS = HERE / "c.droploon"

# Reference pressures from the droploon package's converged collocation (R0 = 1, gamma0 = 1):
# shells.solve(shells.Scene(model=shells.NeoHooke(alpha), capillary_ratio=rho), area_stretch=lambda_A)
# .pressure, whose own error estimates are 2.4e-13 (alpha = 1) and 2.9e-12 (alpha = 10).
CHECKS = [
    # (alpha, rho, lambda_A, P)
    (1.0, 0.5, 1.5, 1.0241486102988462),    # ~ 1.0241486103
    (10.0, 0.5, 2.0, 2.8605797293740975),   # ~ 2.8605797294
]

INSTALL_HINT = (
    "AUTO-07p is not available, so the AUTO benchmark is skipped.\n"
    "Install it (Debian/Ubuntu) with:  apt-get install -y auto-07p gfortran\n"
    "or point AUTO_DIR at an AUTO-07p tree containing lib/*.o and cmds/cmds.make."
)

# AUTO's point-type codes in fort.7
TYPE_NAMES = {0: "", 1: "BP", 2: "LP", 3: "HB", 4: "RG", -4: "UZ", 5: "LP", 6: "BP", 7: "PD",
              8: "TR", 9: "EP", -9: "MX"}

# The two formulations of droploon.f90, selected by NDIM: area and volume as AUTO integral
# conditions, or as extra ODE states with boundary conditions.
FORMULATIONS = {
    "integrals": {"NDIM": 5, "NBC": 5, "NINT": 2, "THU": {},
                  "unames": {1: "r", 2: "z", 3: "psi", 4: "sigma_s", 5: "s0"}},
    # THU: the area and volume states are left out of the arclength metric, so that both
    # formulations take the same steps
    "states": {"NDIM": 7, "NBC": 9, "NINT": 0, "THU": {6: 0.0, 7: 0.0},
               "unames": {1: "r", 2: "z", 3: "psi", 4: "sigma_s", 5: "s0", 6: "area", 7: "volume"}},
}

# Parameter indices in droploon.f90
PAR_LAMBDA_A, PAR_P, PAR_ALPHA, PAR_RHO, PAR_VOLUME, PAR_SIGMA_APEX, PAR_SIGMA_MIN = 1, 2, 3, 4, 5, 6, 7
ICP = [PAR_LAMBDA_A, PAR_P, PAR_VOLUME, PAR_SIGMA_APEX, PAR_SIGMA_MIN]


# ----------------------------------------------------------------------------------------
# Locating and compiling AUTO
# ----------------------------------------------------------------------------------------
@dataclass
class AutoInstall:
    auto_dir: str
    fc: str
    fflags: list
    libs: list
    version: str


def _make_vars(cmds_make: Path) -> dict:
    """FC, FFLAGS and OPT as set by AUTO's configure in cmds/cmds.make."""
    out = {}
    try:
        for line in cmds_make.read_text().splitlines():
            m = re.match(r"^\s*(FC|FFLAGS|OPT)\s*=\s*(.*)$", line)
            if m:
                out[m.group(1)] = m.group(2).strip()
    except OSError:
        pass
    return out


def _auto_version(auto_dir: str) -> str:
    dpkg = shutil.which("dpkg-query")
    if dpkg:
        try:
            res = subprocess.run([dpkg, "-W", "-f=${Version}", "auto-07p"], capture_output=True, text=True, timeout=30)
            if res.returncode == 0 and res.stdout.strip():
                return f"AUTO-07p {res.stdout.strip()} (Debian package auto-07p)"
        except (OSError, subprocess.SubprocessError):
            pass
    return f"AUTO-07p (version unknown) at {auto_dir}"


def find_auto() -> AutoInstall | None:
    """The AUTO-07p installation (AUTO_DIR, else the Debian location), or None."""
    candidates = [os.environ.get("AUTO_DIR"), "/usr/lib/auto-07p"]
    for auto_dir in candidates:
        if not auto_dir:
            continue
        libs = sorted(glob.glob(os.path.join(auto_dir, "lib", "*.o")))
        if not libs or not any(os.path.basename(p) == "main.o" for p in libs):
            continue
        mv = _make_vars(Path(auto_dir) / "cmds" / "cmds.make")
        fc = mv.get("FC", "gfortran")
        if not shutil.which(fc):
            continue
        fflags = shlex.split(mv.get("FFLAGS", "-O2 -fopenmp")) + shlex.split(mv.get("OPT", ""))
        # drop flags that only matter for reproducible Debian builds
        fflags = [f for f in fflags if not f.startswith("-ffile-prefix-map")]
        return AutoInstall(auto_dir, fc, fflags, libs, _auto_version(auto_dir))
    return None


def compile_equations(auto: AutoInstall, build_dir: str | None = None) -> Path:
    """Compile droploon.f90 and link it with AUTO's objects; return the executable path."""
    build = Path(build_dir) if build_dir else Path(tempfile.mkdtemp(prefix="droploon-auto07p-"))
    build.mkdir(parents=True, exist_ok=True)
    shutil.copy(EQUATIONS, build / "droploon.f90")
    cmds = [
        [auto.fc, *auto.fflags, "-c", "droploon.f90", "-o", "droploon.o"],
        [auto.fc, *auto.fflags, "droploon.o", "-o", "droploon.exe", *auto.libs],
    ]
    for cmd in cmds:
        res = subprocess.run(cmd, cwd=build, capture_output=True, text=True)
        if res.returncode != 0:
            raise RuntimeError(f"compilation failed: {' '.join(cmd)}\n{res.stdout}\n{res.stderr}")
    return build / "droploon.exe"


# ----------------------------------------------------------------------------------------
# Constants and output files
# ----------------------------------------------------------------------------------------
def read_constants(path: Path = CONSTANTS) -> dict:
    """Parse the simple 'KEY = value' lines of c.droploon (Python-literal values)."""
    import ast

    text = "\n".join(line.split("#", 1)[0] for line in path.read_text().splitlines())
    consts = {}
    # split on top-level commas/newlines: AUTO allows "A = 1, B = 2" on one line
    for m in re.finditer(r"(\w+)\s*=\s*(\{[^}]*\}|\[[^\]]*\]|'[^']*'|[^,\n]+)", text):
        key, raw = m.group(1), m.group(2).strip()
        try:
            consts[key] = ast.literal_eval(raw)
        except (ValueError, SyntaxError):
            consts[key] = raw
    return consts


def _fmt(value) -> str:
    if isinstance(value, str):
        return "'" + value + "'"
    if isinstance(value, bool):
        return str(int(value))
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, (list, tuple)):
        return "[" + ", ".join(_fmt(v) for v in value) + "]"
    if isinstance(value, dict):
        return "{" + ", ".join(f"{k}: {_fmt(v)}" for k, v in value.items()) + "}"
    return str(value)


def format_constants(consts: dict) -> str:
    return "".join(f"{key} = {_fmt(value)}\n" for key, value in consts.items())


_NUM = r"[-+]?\d*\.\d+(?:E?[-+]\d+)?"


def _float(tok: str) -> float:
    # AUTO writes 1.7976+308 (no 'E') when the exponent has three digits
    tok = tok.strip()
    if "E" not in tok.upper():
        m = re.match(r"^([-+]?\d*\.\d+)([-+]\d+)$", tok)
        if m:
            return float(m.group(1) + "E" + m.group(2))
    return float(tok)


def parse_fort7(path: Path, icp: list) -> list:
    """Points of the bifurcation-diagram file: dicts with pt, ty, lab and the ICP parameters."""
    points = []
    for line in path.read_text().splitlines():
        tok = line.split()
        if len(tok) < 5 or tok[0] == "0":
            continue
        try:
            br, pt, ty, lab = (int(t) for t in tok[:4])
            vals = [_float(t) for t in tok[4:]]
        except ValueError:
            continue
        # columns: PAR(ICP(1)), L2-NORM, MAX U(1..k), PAR(ICP(2)), ..., PAR(ICP(end))
        point = {"br": br, "pt": abs(pt), "ty": TYPE_NAMES.get(ty, str(ty)), "lab": lab,
                 "l2norm": vals[1]}
        point[f"PAR({icp[0]})"] = vals[0]
        for k, idx in enumerate(icp[1:]):
            point[f"PAR({idx})"] = vals[len(vals) - (len(icp) - 1) + k]
        points.append(point)
    return points


def parse_pvls_log(path: Path) -> list:
    """Full-precision (lambda_A, P, V/V0, sigma_s apex, min sigma_s) of every PVLS call."""
    if not path.exists():
        return []
    rows = []
    for line in path.read_text().splitlines():
        try:
            rows.append(tuple(_float(t) for t in line.split()))
        except ValueError:
            continue
    return rows


def _refine(point: dict, log: list) -> dict:
    """Replace the 11-digit fort.7 values of a point by the matching full-precision PVLS record."""
    lam, p = point[f"PAR({PAR_LAMBDA_A})"], point[f"PAR({PAR_P})"]
    match = [r for r in log if abs(r[0] - lam) <= 1e-9 * abs(lam) + 1e-300 and abs(r[1] - p) <= 1e-9 * abs(p) + 1e-300]
    if not match:
        return point
    # several records round to the same 11 digits only if they are the same solution (AUTO
    # calls PVLS twice per point) or successive iterates of a location; the last is final
    r = match[-1]
    point = dict(point)
    for idx, v in zip((PAR_LAMBDA_A, PAR_P, PAR_VOLUME, PAR_SIGMA_APEX, PAR_SIGMA_MIN), r):
        point[f"PAR({idx})"] = v
    point["full_precision"] = True
    return point


def newton_iterations(fort9: Path) -> int:
    total = 0
    for line in fort9.read_text(errors="replace").splitlines():
        m = re.search(r"Iterations\s*:\s*(\d+)", line)
        if m:
            total += int(m.group(1))
    return total


# ----------------------------------------------------------------------------------------
# Runs
# ----------------------------------------------------------------------------------------
@dataclass
class Point:
    lambda_A: float
    P: float
    V_over_V0: float
    sigma_s_apex: float
    sigma_s_min: float
    type: str
    label: int
    pt: int


@dataclass
class RunResult:
    alpha: float
    rho: float
    ntst: int
    ncol: int
    jac: int
    formulation: str         # 'integrals' (NDIM=5, NINT=2) or 'states' (NDIM=7, NINT=0)
    uz: list                 # Point at each UZ (user) point, in order
    last: Point              # last converged point of the branch
    end_type: str            # type of AUTO's final point: UZ (UZSTOP), EP, MX (no convergence), ...
    steps: int               # continuation steps (points after the start point)
    newton: int              # Newton iterations summed over the run (fort.9)
    wall_time: float         # median wall time of the AUTO executable, s
    wall_times: list         # all repeats
    auto_time: float         # AUTO's own 'Total Time' (median), s
    messages: list = field(default_factory=list)   # AUTO's notes on stdout (no convergence, ...)

    @property
    def time_per_step(self) -> float:
        return self.wall_time / max(self.steps, 1)


def _to_point(p: dict) -> Point:
    return Point(p[f"PAR({PAR_LAMBDA_A})"], p[f"PAR({PAR_P})"], p[f"PAR({PAR_VOLUME})"],
                 p[f"PAR({PAR_SIGMA_APEX})"], p[f"PAR({PAR_SIGMA_MIN})"], p["ty"], p["lab"], p["pt"])


class AutoDroploon:
    """Compiled droploon equations plus AUTO; compile once, run many times."""

    def __init__(self, auto: AutoInstall | None = None, build_dir: str | None = None, threads: int = 1):
        self.auto = auto or find_auto()
        if self.auto is None:
            raise RuntimeError(INSTALL_HINT)
        self.exe = compile_equations(self.auto, build_dir)
        self.build = self.exe.parent
        self.threads = threads
        self.base = read_constants()
        self._count = 0

    def constants(self, formulation: str = "states", **overrides) -> dict:
        c = dict(self.base)
        c.update(FORMULATIONS[formulation])
        c.update(overrides)
        return c

    def run_once(self, consts: dict, alpha: float, rho: float, timeout: float = 600.0):
        """One AUTO run in a fresh directory; returns (points, wall time, AUTO time, stdout, dir)."""
        self._count += 1
        rundir = self.build / f"run{self._count:04d}"
        rundir.mkdir()
        (rundir / "fort.2").write_text(format_constants(consts))
        (rundir / "droploon.par").write_text(f"{alpha!r} {rho!r}\n")
        env = dict(os.environ, OMP_NUM_THREADS=str(self.threads))
        t0 = time.perf_counter()
        res = subprocess.run([str(self.exe)], cwd=rundir, env=env, capture_output=True, text=True,
                             timeout=timeout, stdin=subprocess.DEVNULL)
        wall = time.perf_counter() - t0
        if res.returncode != 0 or not (rundir / "fort.7").exists():
            raise RuntimeError(f"AUTO failed (exit {res.returncode}) in {rundir}:\n{res.stdout}\n{res.stderr}")
        m = re.search(r"Total Time\s+(" + _NUM + ")", res.stdout)
        auto_time = _float(m.group(1)) if m else math.nan
        points = parse_fort7(rundir / "fort.7", list(consts["ICP"]))
        log = parse_pvls_log(rundir / "droploon_pvls.dat")
        points = [_refine(p, log) if p["ty"] in ("UZ", "EP", "MX") else p for p in points]
        return points, wall, auto_time, res.stdout, rundir

    def run(self, consts: dict, alpha: float, rho: float, repeats: int = 3) -> RunResult:
        walls, autos, first = [], [], None
        flipped = False
        # AUTO picks the sign of the starting direction itself; DS > 0 is meant to increase
        # lambda_A.  Check on a first run and flip DS if AUTO went the other way.
        points, _, _, _, rundir = self.run_once(consts, alpha, rho)
        lam = [p[f"PAR({PAR_LAMBDA_A})"] for p in points]
        if len(lam) > 1 and (lam[1] - lam[0]) * consts["DS"] < 0:
            consts = dict(consts, DS=-consts["DS"])
            flipped = True
        shutil.rmtree(rundir, ignore_errors=True)
        for _ in range(max(repeats, 1)):
            points, wall, auto_time, stdout, rundir = self.run_once(consts, alpha, rho)
            walls.append(wall)
            autos.append(auto_time)
            if first is None:
                first = (points, stdout, rundir)
            elif [p["PAR(2)"] for p in points] != [p["PAR(2)"] for p in first[0]]:
                raise RuntimeError("AUTO gave different branches on repeated runs")
            else:
                shutil.rmtree(rundir, ignore_errors=True)
        points, stdout, rundir = first
        if not points:
            raise RuntimeError(f"AUTO produced no points in {rundir}:\n{stdout}")
        messages = [line.strip() for line in stdout.splitlines()
                    if line.strip() and not re.match(r"^(BR|\d|Total Time)", line.strip())]
        notes = {}
        for line in (rundir / "fort.9").read_text(errors="replace").splitlines():
            if "NOTE:" in line:
                note = line.split("NOTE:", 1)[1].strip()
                notes[note] = notes.get(note, 0) + 1
        messages += [f"{n} (x{k}, fort.9)" for n, k in notes.items()]
        if flipped:
            messages.append("AUTO started in the opposite direction: the sign of DS was flipped")
        uz = [_to_point(p) for p in points if p["ty"] == "UZ"]
        # an MX line repeats the parameters of the last converged point: it is not a step
        converged = [p for p in points if p["ty"] != "MX"]
        formulation = "states" if consts["NDIM"] >= 7 else "integrals"
        return RunResult(alpha, rho, consts["NTST"], consts["NCOL"], consts["JAC"], formulation, uz,
                         _to_point(converged[-1]),
                         points[-1]["ty"] or "regular", converged[-1]["pt"] - 1, newton_iterations(rundir / "fort.9"),
                         statistics.median(walls), walls, statistics.median(autos), messages)

    # ---- the two experiments ------------------------------------------------------------
    def inflate(self, alpha: float, rho: float, ntst: int = 40, ncol: int = 4, stretch_max: float = 2.0,
                user_points=(1.5, 2.0), jac: int = 0, repeats: int = 3, formulation: str = "states",
                **extra) -> RunResult:
        """Continue from lambda_A = 1 up to stretch_max, with UZ output at user_points."""
        if stretch_max <= 1.0:
            raise ValueError("stretch_max must exceed 1 (use deflate for lambda_A < 1)")
        below = sorted({float(u) for u in user_points if 1.0 < u < stretch_max})
        dropped = [u for u in user_points if not 1.0 < u <= stretch_max]
        if dropped:
            print(f"warning: user points outside (1, stretch_max] ignored: {dropped}", file=sys.stderr)
        consts = self.constants(formulation, NTST=int(ntst), NCOL=int(ncol), JAC=int(jac), DS=abs(extra.pop("DS", self.base.get("DS", 0.01))),
                                UZR={PAR_LAMBDA_A: below} if below else {}, UZSTOP={PAR_LAMBDA_A: float(stretch_max)},
                                **extra)
        consts.pop("RL0", None)
        return self.run(consts, alpha, rho, repeats)

    def deflate(self, alpha: float, rho: float, ntst: int = 40, ncol: int = 4, p_min: float = 1e-3,
                lambda_min: float = 0.05, jac: int = 0, repeats: int = 1, nmx: int = 5000,
                formulation: str = "states", **extra) -> RunResult:
        """Continue from lambda_A = 1 downwards until P <= p_min, lambda_A <= lambda_min or AUTO stops."""
        consts = self.constants(formulation, NTST=int(ntst), NCOL=int(ncol), JAC=int(jac), DS=-abs(extra.pop("DS", self.base.get("DS", 0.01))),
                                UZR={}, UZSTOP={PAR_P: float(p_min)}, RL0=float(lambda_min), NMX=int(nmx), **extra)
        return self.run(consts, alpha, rho, repeats)


# ----------------------------------------------------------------------------------------
# Reporting
# ----------------------------------------------------------------------------------------
def uz_at(result: RunResult, target: float) -> Point | None:
    near = [p for p in result.uz if abs(p.lambda_A - target) < 1e-6]
    return near[0] if near else None


def check_table(drv: AutoDroploon, ntsts=(10, 20, 40, 80), ncols=(3, 4, 5), jacs=(0, 1), repeats: int = 3,
                stretch_max: float = 2.0, formulations=("integrals", "states")):
    rows = []
    for formulation, jac, ntst, ncol in itertools.product(formulations, jacs, ntsts, ncols):
        row = {"formulation": formulation, "JAC": jac, "NTST": ntst, "NCOL": ncol}
        for k, (alpha, rho, lam, p_ref) in enumerate(CHECKS):
            try:
                res = drv.inflate(alpha, rho, ntst, ncol, stretch_max, [lam], jac=jac, repeats=repeats,
                                  formulation=formulation)
            except RuntimeError as exc:  # report, do not abort the table
                row[f"case{k}"] = {"alpha": alpha, "error": str(exc).splitlines()[0]}
                continue
            p = uz_at(res, lam)
            row[f"case{k}"] = {
                "alpha": alpha, "rho": rho, "lambda_A": lam, "steps": res.steps, "newton": res.newton,
                "wall_time": res.wall_time, "auto_time": res.auto_time, "time_per_step": res.time_per_step,
                "lambda_A_uz": p.lambda_A if p else None, "P": p.P if p else None,
                "V_over_V0": p.V_over_V0 if p else None,
                "P_error": (p.P - p_ref) if p else None, "end": res.end_type, "messages": res.messages,
            }
        rows.append(row)
        print(_row_text(row), flush=True)
    return rows


def _row_text(row) -> str:
    parts = [f"{row['formulation']:9s} JAC={row['JAC']} NTST={row['NTST']:3d} NCOL={row['NCOL']}"]
    for k in range(len(CHECKS)):
        c = row.get(f"case{k}", {})
        if "error" in c or not c:
            parts.append(f"alpha={c.get('alpha')}: FAILED {c.get('error', '')}")
            continue
        err = "n/a" if c["P_error"] is None else f"{c['P_error']:+.2e}"
        parts.append(f"alpha={c['alpha']:g}: steps={c['steps']:3d} newton={c['newton']:4d} "
                     f"t={c['wall_time'] * 1e3:7.1f} ms ({c['time_per_step'] * 1e3:5.2f} ms/step) dP={err}")
    return " | ".join(parts)


def markdown_table(rows) -> str:
    head = ("| area/volume | JAC | NTST | NCOL | steps (a=1 / a=10) | wall time per run, ms (a=1 / a=10) | "
            "ms per step (a=1 / a=10) | P error at a=1, lA=1.5 | P error at a=10, lA=2 |\n"
            "|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in rows:
        c0, c1 = r.get("case0", {}), r.get("case1", {})

        def g(c, key, fmt):
            v = c.get(key)
            return "fail" if v is None else fmt.format(v)

        lines.append(f"| {r['formulation']} | {r['JAC']} | {r['NTST']} | {r['NCOL']} | {g(c0, 'steps', '{}')} / {g(c1, 'steps', '{}')} | "
                     f"{_ms(c0)} / {_ms(c1)} | "
                     f"{_ms(c0, 'time_per_step', 2)} / {_ms(c1, 'time_per_step', 2)} | "
                     f"{g(c0, 'P_error', '{:+.1e}')} | {g(c1, 'P_error', '{:+.1e}')} |")
    return head + "\n".join(lines) + "\n"


def _ms(c, key="wall_time", digits=1) -> str:
    v = c.get(key)
    return "fail" if v is None else f"{v * 1e3:.{digits}f}"


def _print_run(res: RunResult, what: str):
    print(f"{what}: alpha={res.alpha:g} rho={res.rho:g} NTST={res.ntst} NCOL={res.ncol} JAC={res.jac} "
          f"area/volume as {res.formulation}")
    for p in res.uz:
        print(f"  UZ  lambda_A={p.lambda_A:.16g}  P={p.P:.16g}  V/V0={p.V_over_V0:.16g}")
    p = res.last
    print(f"  last converged point ({p.type or 'regular'}; AUTO ended with {res.end_type}): lambda_A={p.lambda_A:.10f}  P={p.P:.10e}  V/V0={p.V_over_V0:.10f}  "
          f"sigma_s(apex)={p.sigma_s_apex:.6g}  min sigma_s={p.sigma_s_min:.6g}")
    print(f"  steps={res.steps}  Newton iterations={res.newton}  wall time={res.wall_time * 1e3:.1f} ms "
          f"(median of {len(res.wall_times)}; AUTO's own timer {res.auto_time * 1e3:.1f} ms)  "
          f"{res.time_per_step * 1e3:.3f} ms/step")
    for m in res.messages:
        print(f"  AUTO: {m}")


def critical_reference(alpha: float, rho: float):
    """lambda_A,c from the droploon package, if it is importable (optional, for comparison only)."""
    try:
        import shells  # noqa: WPS433 (optional)

        return shells.critical_state(shells.NeoHooke(alpha=alpha), rho).area_stretch
    except Exception:  # package absent or failing: the benchmark does not depend on it
        return None


def _print_deflation(res: RunResult, p_min: float, lambda_min: float):
    _print_run(res, "deflation")
    print(f"  stopped because: {_deflation_reason(res, p_min, lambda_min)}")
    lam_c = critical_reference(res.alpha, res.rho)
    if lam_c is not None:
        print(f"  critical stretch lambda_A,c = {lam_c:.10f} (droploon package, limit P -> 0+); "
              f"last AUTO point - lambda_A,c = {res.last.lambda_A - lam_c:+.2e}")


def _deflation_reason(res: RunResult, p_min: float, lambda_min: float) -> str:
    p = res.last
    if p.type == "UZ" and p.P <= p_min * (1 + 1e-6):
        return f"reached P = p_min = {p_min:g} (UZSTOP)"
    if p.lambda_A <= lambda_min * (1 + 1e-6):
        return f"reached lambda_A = RL0 = {lambda_min:g}"
    if res.end_type == "MX":
        return "AUTO stopped: no convergence at the minimum step size (MX)"
    return f"AUTO stopped with point type '{p.type}' (NMX reached or step control)"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd")
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--alpha", type=float, default=10.0)
    common.add_argument("--rho", type=float, default=0.5)
    common.add_argument("--ntst", type=int, default=40)
    common.add_argument("--ncol", type=int, default=4)
    common.add_argument("--jac", type=int, choices=(0, 1), default=0, help="0: AUTO's finite differences, 1: analytic")
    common.add_argument("--formulation", choices=tuple(FORMULATIONS), default="states",
                        help="area and volume as ODE 'states' (NDIM=7, default) or AUTO 'integrals' (NDIM=5)")
    common.add_argument("--repeats", type=int, default=3)
    common.add_argument("--threads", type=int, default=1, help="OMP_NUM_THREADS for AUTO (default 1)")
    common.add_argument("--build-dir", default=None, help="where to compile and run (default: a temp dir)")
    common.add_argument("--keep", action="store_true", help="keep the build/run directory")
    common.add_argument("--json", default=None, help="write the results as JSON to this file")
    pi = sub.add_parser("inflate", parents=[common], help="continue from lambda_A = 1 up to --stretch-max")
    pi.add_argument("--stretch-max", type=float, default=2.0)
    pi.add_argument("--uz", type=float, nargs="*", default=[1.5, 2.0])
    pd = sub.add_parser("deflate", parents=[common], help="continue from lambda_A = 1 downwards")
    pd.add_argument("--p-min", type=float, default=1e-3)
    pd.add_argument("--lambda-min", type=float, default=0.05)
    pc = sub.add_parser("check", parents=[common], help="the accuracy/speed table (default command)")
    pc.add_argument("--ntsts", type=int, nargs="*", default=[10, 20, 40, 80])
    pc.add_argument("--ncols", type=int, nargs="*", default=[3, 4, 5])
    pc.add_argument("--jacs", type=int, nargs="*", default=[0, 1])
    pc.add_argument("--formulations", nargs="*", choices=tuple(FORMULATIONS), default=list(FORMULATIONS))
    pc.add_argument("--no-deflate", action="store_true")
    pc.add_argument("--p-min", type=float, default=1e-9)
    pc.add_argument("--lambda-min", type=float, default=0.05)
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] not in ("inflate", "deflate", "check", "-h", "--help"):
        argv = ["check", *argv]
    args = ap.parse_args(argv)

    auto = find_auto()
    if auto is None:
        print(INSTALL_HINT)
        return 0
    print(f"{auto.version}; equations compiled with {auto.fc} {' '.join(auto.fflags)} and linked with "
          f"{os.path.join(auto.auto_dir, 'lib', '*.o')}; OMP_NUM_THREADS={args.threads}", flush=True)
    drv = AutoDroploon(auto, args.build_dir, threads=args.threads)
    out = {"auto": asdict(auto)}
    try:
        if args.cmd == "inflate":
            res = drv.inflate(args.alpha, args.rho, args.ntst, args.ncol, args.stretch_max, args.uz, args.jac, args.repeats,
                              formulation=args.formulation)
            _print_run(res, "inflation")
            out["inflate"] = asdict(res)
        elif args.cmd == "deflate":
            res = drv.deflate(args.alpha, args.rho, args.ntst, args.ncol, args.p_min, args.lambda_min, args.jac,
                              args.repeats, formulation=args.formulation)
            _print_deflation(res, args.p_min, args.lambda_min)
            out["deflate"] = asdict(res)
        else:
            rows = check_table(drv, args.ntsts, args.ncols, args.jacs, args.repeats, formulations=args.formulations)
            print()
            print(markdown_table(rows))
            out["check"] = rows
            if not args.no_deflate:
                out["deflate"] = []
                for alpha, rho, _, _ in CHECKS:
                    res = drv.deflate(alpha, rho, args.ntst, args.ncol, args.p_min, args.lambda_min, jac=args.jac,
                                      repeats=args.repeats, formulation=args.formulation)
                    _print_deflation(res, args.p_min, args.lambda_min)
                    out["deflate"].append(asdict(res))
    finally:
        if not args.keep and args.build_dir is None:
            shutil.rmtree(drv.build, ignore_errors=True)
        elif args.keep:
            print(f"build/run directory kept: {drv.build}")
    if args.json:
        Path(args.json).write_text(json.dumps(out, indent=1, default=str))
    return 0


if __name__ == "__main__":
    sys.exit(main())
