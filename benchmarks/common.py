"""Shared helpers of the benchmarks: paths, timing, machine information, JSON, the external solvers.

Nothing here is part of the package.  The shooting solver lives in ``tests/`` and the AUTO-07p
driver in ``benchmarks/auto07p/``; both are imported by putting their folders on sys.path.
"""
from __future__ import annotations

import datetime as _dt
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
OUT = HERE / "out"

for _p in (ROOT / "tests", HERE / "auto07p", HERE):
    if str(_p) not in sys.path:
        sys.path.insert(0, str(_p))


# ---------------------------------------------------------------------------- timing
def measure(fn, repeats: int, budget: float = 2.0):
    """Warm-up call, then up to ``repeats`` timed calls (fewer if they would exceed ``budget`` s).

    Returns (result of the last call, warm-up time, list of timed durations).  At least one
    timed call is always made.
    """
    t0 = time.perf_counter()
    out = fn()
    warm = time.perf_counter() - t0
    n = max(1, min(int(repeats), int(budget / max(warm, 1e-9))))
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return out, warm, times


def median(values):
    values = [v for v in values if v is not None and math.isfinite(v)]
    return statistics.median(values) if values else math.nan


def rel_err(value, reference):
    if value is None or reference is None:
        return math.nan
    value, reference = float(value), float(reference)
    if not (math.isfinite(value) and math.isfinite(reference)):
        return math.nan
    return abs(value - reference) / abs(reference)


# ---------------------------------------------------------------------------- machine
def _cpu_model() -> str:
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.lower().startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def _version(module: str):
    try:
        mod = __import__(module)
        return getattr(mod, "__version__", "unknown")
    except Exception:  # pragma: no cover - optional
        return None


def machine_info() -> dict:
    info = {
        "date": _dt.datetime.now().astimezone().isoformat(timespec="seconds"),
        "command": " ".join([Path(sys.executable).as_posix()] + sys.argv),
        "cwd": os.getcwd(),
        "platform": platform.platform(),
        "machine": platform.machine(),
        "processor": _cpu_model(),
        "cpu_count": os.cpu_count(),
        "python": sys.version.split()[0],
        "python_implementation": platform.python_implementation(),
        "versions": {m: _version(m) for m in ("numpy", "scipy", "casadi", "xarray", "matplotlib", "shells", "droploon")},
        "env_threads": {k: os.environ.get(k) for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")},
    }
    try:
        info["loadavg_start"] = os.getloadavg()
    except OSError:
        pass
    try:  # the gfortran used by AUTO, if any (information only)
        res = subprocess.run(["gfortran", "--version"], capture_output=True, text=True, timeout=10)
        info["gfortran"] = res.stdout.splitlines()[0] if res.returncode == 0 else None
    except (OSError, subprocess.SubprocessError):
        info["gfortran"] = None
    return info


# ---------------------------------------------------------------------------- JSON
def _jsonable(obj):
    if isinstance(obj, dict):
        return {str(k): _jsonable(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_jsonable(v) for v in obj]
    if isinstance(obj, (np.floating, float)):
        v = float(obj)
        return v if math.isfinite(v) else None
    if isinstance(obj, (np.integer,)):
        return int(obj)
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.ndarray):
        return _jsonable(obj.tolist())
    if isinstance(obj, Path):
        return str(obj)
    return obj


def write_json(path: Path, data) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps(_jsonable(data), indent=1))


# ---------------------------------------------------------------------------- external solvers
def shooting():
    """tests/reference_shooting.py (multiple shooting with scipy's DOP853)."""
    import reference_shooting

    return reference_shooting


def auto_driver():
    """(run_auto module, AutoDroploon) or (run_auto or None, reason string) when AUTO-07p is unusable."""
    try:
        import run_auto
    except Exception as exc:  # pragma: no cover - the folder is part of the repo
        return None, f"benchmarks/auto07p/run_auto.py could not be imported: {exc}"
    auto = run_auto.find_auto()
    if auto is None:
        return run_auto, "AUTO-07p not found (" + run_auto.INSTALL_HINT.splitlines()[1].strip() + ")"
    try:
        t0 = time.perf_counter()
        drv = run_auto.AutoDroploon(auto)
        drv.compile_time = time.perf_counter() - t0
    except Exception as exc:
        return run_auto, f"AUTO-07p found but the equations did not compile: {str(exc).splitlines()[0]}"
    return run_auto, drv


def fmt_time(seconds) -> str:
    if seconds is None or not math.isfinite(seconds):
        return "–"
    if seconds < 1e-3:
        return f"{seconds * 1e6:.0f} µs"
    if seconds < 1.0:
        return f"{seconds * 1e3:.3g} ms"
    return f"{seconds:.3g} s"


def fmt_err(err) -> str:
    if err is None or not math.isfinite(err):
        return "–"
    return f"{err:.1e}"
