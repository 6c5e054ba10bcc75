"""Optional generated-C kernels (continuation.collocation.codegen) and their disk cache.

Every test uses a temporary cache directory (never the user's: conftest.py also points
DROPLOON_CACHE_DIR at a temporary directory for the whole session).  A cached library must be
rebuilt, not trusted, when it is truncated, garbage, or a working library of another function
under the right name; two processes building the same key must both end with a working library;
no compiler, a failing compiler or an unusable directory fall back to the CasADi functions with
the same results.
"""
from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
import warnings
from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from continuation.collocation import codegen
from continuation.collocation.codegen import CodegenWarning, compiled_functions, library_path

needs_compiler = pytest.mark.skipif(codegen.find_compiler() is None, reason="no C compiler")
ROOT = Path(__file__).resolve().parents[1]


def toy(scale: float = 1.0) -> ca.Function:
    """A small function with a sparse Jacobian output; ``scale`` changes its body, not its signature."""
    x = ca.SX.sym("x", 3)
    p = ca.SX.sym("p")
    y = ca.vertcat(ca.sin(x[0]) * x[1] * scale, ca.exp(p * x[2]), x[0] * x[2] / p)
    return ca.Function("toy_kernel", [x, p], [y, ca.jacobian(y, x)])


ARGS = [np.array([0.3, -1.2, 0.7]), 1.7]


def values(f: ca.Function) -> list:
    return [np.asarray(ca.DM(v).full()) for v in f(*ARGS)]


def assert_same(f: ca.Function, g: ca.Function) -> None:
    for a, b in zip(values(f), values(g)):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=0)


@pytest.fixture
def cache(tmp_path, monkeypatch):
    directory = tmp_path / "cache"
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(directory))
    monkeypatch.setenv("DROPLOON_CODEGEN", "1")
    codegen.clear_memory_cache()
    yield directory
    codegen.clear_memory_cache()


def intact(path: Path) -> bool:
    return codegen._intact(path) is None


@needs_compiler
def test_a_compiled_function_is_cached_and_reproduces_the_casadi_one(cache):
    f = toy()
    (g,) = compiled_functions([f])
    assert g is not f and "external" in g.class_name().lower()
    assert_same(f, g)
    path = library_path(f)
    assert path.parent == cache and path.exists() and intact(path)
    assert sorted(p.name for p in cache.iterdir()) == [path.name, path.name + ".sha256"]  # no temporaries left
    # a changed function has another key: the old file is never looked up for it
    assert library_path(toy(2.0)) != path
    codegen.clear_memory_cache()
    mtime = path.stat().st_mtime_ns
    (h,) = compiled_functions([f])  # loaded from disk, not rebuilt
    assert path.stat().st_mtime_ns == mtime
    assert_same(f, h)


@needs_compiler
@pytest.mark.parametrize("damage", ["truncated", "garbage with its checksum", "garbage without checksum"])
def test_a_corrupt_cache_file_is_rebuilt_not_trusted(cache, tmp_path, damage, monkeypatch):
    f = toy()
    # a good library built in another directory (loaded by this process there, so the damaged
    # copy below is a file this process has never mapped)
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(tmp_path / "elsewhere"))
    compiled_functions([f])
    good = library_path(f)
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(cache))
    target = library_path(f)
    cache.mkdir()
    data = good.read_bytes()
    if damage == "truncated":
        target.write_bytes(data[: len(data) // 2])
        (cache / (target.name + ".sha256")).write_text((good.parent / (good.name + ".sha256")).read_text())
    else:
        garbage = bytes(np.random.default_rng(1).integers(0, 256, len(data), dtype=np.uint8))
        target.write_bytes(garbage)
        if damage == "garbage with its checksum":  # passes the checksum: dlopen must refuse it
            import hashlib

            (cache / (target.name + ".sha256")).write_text(hashlib.sha256(garbage).hexdigest())
    with pytest.warns(CodegenWarning, match="deleted and rebuilt"):
        (g,) = compiled_functions([f])
    assert g is not f
    assert_same(f, g)
    assert intact(target) and target.read_bytes() != data[: len(data) // 2]


@needs_compiler
def test_a_stale_library_under_the_right_name_is_rebuilt(cache, tmp_path, monkeypatch):
    f, other = toy(1.0), toy(3.0)  # same name and signature, other values
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(tmp_path / "elsewhere"))
    (o,) = compiled_functions([other])
    assert not np.allclose(values(o)[0], values(f)[0])
    stale = library_path(other)
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(cache))
    target = library_path(f)
    cache.mkdir()
    target.write_bytes(stale.read_bytes())  # a working library with a valid checksum, of another function
    (cache / (target.name + ".sha256")).write_text((stale.parent / (stale.name + ".sha256")).read_text())
    assert intact(target)
    with pytest.warns(CodegenWarning, match="disagrees with the CasADi function"):
        (g,) = compiled_functions([f])
    assert g is not f
    assert_same(f, g)
    assert intact(target) and target.read_bytes() != stale.read_bytes()


BUILDER = textwrap.dedent("""
    import os, sys, time
    sys.path.insert(0, {root!r})
    import numpy as np
    from test_codegen import toy, values
    from continuation.collocation.codegen import compiled_functions
    while not os.path.exists({go!r}):
        time.sleep(0.001)
    f = toy()
    (g,) = compiled_functions([f])
    assert g is not f, "not compiled"
    print(repr(float(values(g)[0][0, 0])))
""")


@needs_compiler
def test_two_processes_building_the_same_key_both_get_a_working_library(cache, tmp_path):
    go = tmp_path / "go"
    script = BUILDER.format(root=str(ROOT / "tests"), go=str(go))
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), str(ROOT / "tests"), os.environ.get("PYTHONPATH", "")]))
    processes = [subprocess.Popen([sys.executable, "-c", script], env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                  text=True) for _ in range(2)]
    time.sleep(0.5)  # both are imported and waiting
    go.touch()
    outputs = [p.communicate(timeout=120) for p in processes]
    for p, (out, err) in zip(processes, outputs):
        assert p.returncode == 0, err
        assert float(out.strip()) == pytest.approx(float(values(toy())[0][0, 0]), rel=1e-15)
    path = library_path(toy())
    assert intact(path)
    assert sorted(p.name for p in cache.iterdir()) == [path.name, path.name + ".sha256"]


def test_without_a_compiler_the_casadi_function_is_used(cache, monkeypatch):
    monkeypatch.setattr(codegen, "find_compiler", lambda: None)
    f = toy()
    with pytest.warns(CodegenWarning, match="no C compiler"):
        (g,) = compiled_functions([f])
    assert g is f
    monkeypatch.setenv("DROPLOON_CODEGEN", "auto")  # auto: silently
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        (g,) = compiled_functions([f])
    assert g is f
    assert not cache.exists()


def test_an_unusable_cache_directory_falls_back_without_error(tmp_path, monkeypatch):
    blocker = tmp_path / "a_file"
    blocker.write_text("not a directory")
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(blocker / "cache"))  # cannot be created, even by root
    monkeypatch.setenv("DROPLOON_CODEGEN", "1")
    f = toy()
    with pytest.warns(CodegenWarning, match="cannot compile"):
        (g,) = compiled_functions([f])
    assert g is f


def test_a_failing_compiler_falls_back(cache, monkeypatch):
    false = subprocess.run(["sh", "-c", "command -v false"], capture_output=True, text=True).stdout.strip()
    monkeypatch.setattr(codegen, "find_compiler", lambda: false)
    f = toy()
    with pytest.warns(CodegenWarning, match="compiler failed"):
        (g,) = compiled_functions([f])
    assert g is f
    assert [p.name for p in cache.iterdir()] == []  # its temporaries are removed


def test_the_switch(monkeypatch, tmp_path):
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(tmp_path / "cache"))
    f = toy()
    for off in ("0", "off", "false"):
        monkeypatch.setenv("DROPLOON_CODEGEN", off)
        assert codegen.mode() == "0" and compiled_functions([f])[0] is f
    monkeypatch.setenv("DROPLOON_CODEGEN", "")
    assert codegen.mode() == codegen.DEFAULT == "auto"
    monkeypatch.delenv("DROPLOON_CODEGEN")
    assert codegen.mode() == "auto"
    monkeypatch.setenv("DROPLOON_CODEGEN", "sometimes")
    with pytest.warns(CodegenWarning, match="not one of"):
        assert codegen.mode() == "0"
    assert not (tmp_path / "cache").exists()


def test_the_cache_directory(monkeypatch, tmp_path):
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(tmp_path / "explicit"))
    assert codegen.cache_dir() == tmp_path / "explicit"
    monkeypatch.delenv("DROPLOON_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert codegen.cache_dir() == tmp_path / "xdg" / "droploon"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert codegen.cache_dir() == tmp_path / "home" / ".cache" / "droploon"


def _kernel_pair(monkeypatch, setting):
    """The neo-Hookean kernels as SX and under ``setting``, and a solution (w, theta) to evaluate them at."""
    import shells
    from continuation.collocation.kernel import Kernel

    sol = shells.solve(shells.Scene(model=shells.NeoHooke(alpha=10), capillary_ratio=0.5), area_stretch=2.0)
    bvp = sol.discretised.bvp
    monkeypatch.setenv("DROPLOON_CODEGEN", "0")
    reference = Kernel(bvp.model, bvp.scheme.degree, bvp.scheme.kind)
    monkeypatch.setenv("DROPLOON_CODEGEN", setting)
    candidate = Kernel(bvp.model, bvp.scheme.degree, bvp.scheme.kind)
    return reference, candidate, (bvp.intervals, sol.w, sol.theta)


def _compare_evaluators(reference, candidate, point):
    from continuation.collocation.kernel import BlockEvaluator

    N, w, theta = point
    a, b = BlockEvaluator(reference, N), BlockEvaluator(candidate, N)
    w = w * (1 + 1e-3 * np.random.default_rng(3).standard_normal(w.size))  # off the solution: F != 0
    (F1, J1), (F2, J2) = a(w, theta), b(w, theta)
    F1v, F2v = a.values(w, theta), b.values(w, theta)
    assert np.isfinite(F1).all() and np.abs(F1).max() > 1e-6 and np.isfinite(J1.data).all()
    # the same operations in the same order: bit for bit
    assert np.array_equal(F1, F2) and np.array_equal(J1.data, J2.data)
    assert all(np.array_equal(x, y) for x, y in zip(F1v, F2v))


@needs_compiler
def test_generated_kernels_reproduce_the_casadi_kernels_bit_for_bit(cache, monkeypatch):
    reference, candidate, point = _kernel_pair(monkeypatch, "1")
    assert reference.generated == ()
    assert candidate.generated == ("interval", "interval_values", "interval_hvp")
    _compare_evaluators(reference, candidate, point)
    # the second-derivative kernel too, mapped as the continuation problem maps it
    f, g = reference.interval_hvp, candidate.interval_hvp
    rng = np.random.default_rng(4)
    args = [rng.uniform(0.1, 0.2, f.size_in(i)) for i in range(f.n_in())]
    expected = np.asarray(f(*args))
    assert np.isfinite(expected).all() and np.abs(expected).max() > 0
    assert np.array_equal(expected, np.asarray(g(*args)))


def test_no_compiler_gives_the_casadi_kernels(cache, monkeypatch):
    monkeypatch.setattr(codegen, "find_compiler", lambda: None)
    reference, candidate, point = _kernel_pair(monkeypatch, "auto")
    assert candidate.generated == ()
    assert candidate.interval is candidate.sx["interval"]
    _compare_evaluators(reference, candidate, point)


@pytest.fixture
def auto_cache(cache, monkeypatch):
    """The empty cache of ``cache`` under the default switch (auto: builds in the background)."""
    monkeypatch.setenv("DROPLOON_CODEGEN", "auto")
    return cache


def _wait_for(path: Path, timeout: float = 120.0) -> bool:
    """Wait for a background build: its library and checksum in place and its lock gone."""
    deadline = time.monotonic() + timeout
    lock = codegen._lock_path(path)
    while time.monotonic() < deadline:
        if path.exists() and Path(str(path) + ".sha256").exists() and not lock.exists():
            return True
        time.sleep(0.05)
    return False


@needs_compiler
def test_auto_builds_in_the_background_and_the_next_process_loads_it(auto_cache):
    cache = auto_cache
    f = toy(5.0)
    started = time.perf_counter()
    (g,) = compiled_functions([f])
    assert g is f, "auto compiles for the next run: this one goes on with the CasADi function"
    assert time.perf_counter() - started < 2.0  # it did not wait for the compiler
    path = library_path(f)
    (again,) = compiled_functions([f])  # a second request while it builds starts no second build
    assert again is f
    assert _wait_for(path), f"no library from the background build: {sorted(p.name for p in cache.iterdir())}"
    assert intact(path)
    assert sorted(p.name for p in cache.iterdir()) == [path.name, path.name + ".sha256"]  # no temporaries left
    codegen.clear_memory_cache()  # as a new process: found in the cache, validated, used
    (h,) = compiled_functions([f])
    assert h is not f and "external" in h.class_name().lower()
    assert_same(f, h)


@needs_compiler
def test_a_background_build_holds_a_lock_and_a_stale_lock_is_taken_over(auto_cache):
    cache = auto_cache
    f = toy(6.0)
    path = library_path(f)
    cache.mkdir()
    lock = codegen._lock_path(path)
    lock.touch()  # another process is building it: no second build
    compiled_functions([f])
    time.sleep(1.0)
    assert not path.exists() and lock.exists()
    old = time.time() - 2 * codegen._STALE_LOCK  # a lock left by a build that died long ago
    os.utime(lock, (old, old))
    compiled_functions([f])
    assert _wait_for(path) and intact(path)


def test_a_failing_background_compiler_leaves_nothing_behind(auto_cache, monkeypatch):
    cache = auto_cache
    false = subprocess.run(["sh", "-c", "command -v false"], capture_output=True, text=True).stdout.strip()
    monkeypatch.setattr(codegen, "find_compiler", lambda: false)
    f = toy(7.0)
    assert compiled_functions([f])[0] is f
    lock = codegen._lock_path(library_path(f))
    deadline = time.monotonic() + 60
    while (lock.exists() or any(cache.iterdir())) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert sorted(p.name for p in cache.iterdir()) == []  # no library, no temporaries, no lock


@needs_compiler
def test_a_build_in_progress_elsewhere_is_waited_for_not_taken_for_damage(cache, tmp_path, monkeypatch):
    import threading

    f = toy(8.0)
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(tmp_path / "elsewhere"))
    compiled_functions([f])  # the other process's build, done in another directory
    built = library_path(f)
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(cache))
    codegen.clear_memory_cache()
    path = library_path(f)
    cache.mkdir()
    lock = codegen._lock_path(path)
    lock.touch()  # the other process holds the lock: it has renamed its library, not yet its checksum
    path.write_bytes(built.read_bytes())
    out = []
    waiter = threading.Thread(target=lambda: out.append(compiled_functions([f])[0]))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no "deleted and rebuilt": a publication in progress is not damage
        waiter.start()
        time.sleep(0.5)
        assert waiter.is_alive() and path.exists()  # waiting, nothing deleted
        Path(str(path) + ".sha256").write_text(Path(str(built) + ".sha256").read_text())  # the checksum
        mtime = path.stat().st_mtime_ns
        lock.unlink()  # published
        waiter.join(timeout=120)
    assert out and out[0] is not f
    assert_same(f, out[0])
    assert path.stat().st_mtime_ns == mtime  # loaded, not built again


def test_no_background_build_without_a_python_interpreter(auto_cache, monkeypatch):
    monkeypatch.setattr(sys, "executable", "/opt/some-app/bin/app")  # Python embedded in an application
    f = toy(9.0)
    assert compiled_functions([f])[0] is f
    assert not auto_cache.exists() or sorted(p.name for p in auto_cache.iterdir()) == []  # nothing started


@needs_compiler
@pytest.mark.parametrize("setting", ["1", "auto"])
def test_a_lock_left_by_a_build_that_died_is_taken_over_at_once(cache, monkeypatch, setting):
    monkeypatch.setenv("DROPLOON_CODEGEN", setting)
    f = toy(10.0 if setting == "1" else 11.0)
    path = library_path(f)
    cache.mkdir()
    gone = subprocess.Popen(["true"])
    gone.wait()  # its process id names no process any more
    lock = codegen._lock_path(path)
    codegen._set_lock_holder(lock, gone.pid)
    started = time.monotonic()
    (g,) = compiled_functions([f])
    if setting == "1":  # compiled now, without waiting for the dead build
        assert g is not f and time.monotonic() - started < 60
    else:  # a background build started at once
        assert g is f and _wait_for(path)
    assert intact(path) and not lock.exists()
    # a lock naming a live process on this host is respected
    codegen._set_lock_holder(lock, os.getpid())
    assert not codegen._stale(lock)
    lock.unlink()
