"""Optional generated-C versions of CasADi functions, compiled once and cached on disk.

Nothing here is required: without a C compiler, with an unusable cache directory or with the
switch off, :func:`compiled_functions` returns the CasADi (SX) functions it was given, and the
results are the same (the generated code performs the same floating-point operations in the
same order; it is compiled without ``-march=native`` and with ``-ffp-contract=off`` so that no
fused multiply-add changes a rounding).

The switch is the environment variable ``DROPLOON_CODEGEN``:

* ``auto`` (the default): generated C where it is already cached; where it is not and a
  compiler is found, it is compiled in a detached background process at low priority (for the
  next run: this one goes on with the SX functions and is not slowed down by the compiler);
  silent;
* ``1``: generated C where a compiler is found, compiled now if it is not cached (a warning
  when it cannot be used);
* ``0``: the SX functions (CasADi's virtual machine).

The cache directory is ``$DROPLOON_CACHE_DIR``, else ``$XDG_CACHE_HOME/droploon``, else
``~/.cache/droploon``.  One shared library per function, named ``<function>-<key>.so`` with
``key`` a hash of the function (CasADi's serialisation, from which the C is generated: cheaper
to form than the C itself, ~3x), the CasADi version, the compiler (its resolved path,
size and modification time) and the flags: a changed model, CasADi or compiler gives a new
name, so a stale file is never looked up.  Beside each library, ``<same>.so.sha256`` holds the
SHA-256 of its bytes.

Safety:

* a library is compiled to a temporary file in the cache directory and moved into place with
  :func:`os.replace` (atomic on POSIX), then its checksum likewise, so a reader never sees a
  half-written file; a file is only ever replaced or deleted, never written in place, so a
  process that has a library loaded is not disturbed;
* one build per library at a time: a builder holds ``<library>.building`` (created exclusively,
  naming the building process and its host) until both renames are done; a lock whose process
  is gone (on this host), or older than :data:`_STALE_LOCK` seconds, was left by a dead build and
  is taken over.  A process that needs the library while it is being built
  waits for the lock and loads the result (two processes building the same key both end with
  the same working library), and a library without its checksum while the lock is held is a
  publication in progress, not damage.  Without the lock two builds could interleave their
  renames and leave one's library with the other's checksum (seen once in eight runs of the
  two-process test: the bytes of two builds differ, the temporary C file's name is in them);
* before a library is loaded its bytes must match its checksum (a truncated or overwritten file
  is never passed to ``dlopen``); after loading, every output must agree with the SX function
  at a fixed test input to a relative 1e-12 (NaN where the SX function gives NaN).  A file that
  fails either check is deleted and rebuilt, with a :class:`CodegenWarning`; if the rebuilt one
  fails too, the SX function is used;
* an unwritable cache directory, a failing compiler or any other error falls back to the SX
  function; nothing raises;
* a background build (``auto``) takes the same lock and publishes the same way; its result is
  checked like any cached file when a later process loads it.

:func:`source_library` does the same for hand-written C (the static condensation,
:mod:`continuation.collocation.ccondense`): keyed by the source, compiled and published the same
way; its caller loads it with :mod:`ctypes` and checks it.
"""
from __future__ import annotations

import logging
import os
import re
import warnings
from pathlib import Path
from typing import TYPE_CHECKING, Callable, Dict, List, Optional, Sequence, Tuple

import casadi as ca
import numpy as np

if TYPE_CHECKING:
    import subprocess

__all__ = ["CodegenWarning", "mode", "cache_dir", "find_compiler", "compiled_functions", "library_path", "source_library",
           "FLAGS", "SWITCH", "CACHE_VARIABLE"]

logger = logging.getLogger("continuation.codegen")

#: the environment variable of the switch ("0", "1", "auto") and of the cache directory
SWITCH = "DROPLOON_CODEGEN"
CACHE_VARIABLE = "DROPLOON_CACHE_DIR"
#: the default of the switch (chosen by measurement: docs/performance.md, "Generated C kernels")
DEFAULT = "auto"
#: compiler flags (part of the cache key): -O1 is the measured optimum of compile time against
#: speed; no -march=native (a cache may be shared by machines), no contraction into FMAs
FLAGS: Tuple[str, ...] = ("-O1", "-fPIC", "-shared", "-ffp-contract=off", "-fno-fast-math")
#: relative agreement required between a loaded library and its SX function
TOLERANCE = 1e-12
_COMPILE_TIMEOUT = 300.0
#: a background build's lock older than this (seconds) is taken to be left by a dead build
_STALE_LOCK = 600.0


class CodegenWarning(UserWarning):
    """A cached library was rejected (and rebuilt), or generated C could not be used."""


def mode() -> str:
    """The switch: ``"0"``, ``"1"`` or ``"auto"`` (from ``DROPLOON_CODEGEN``; unknown values warn, mean ``0``)."""
    value = os.environ.get(SWITCH, DEFAULT).strip().lower()
    aliases = {"": DEFAULT, "off": "0", "false": "0", "no": "0", "on": "1", "true": "1", "yes": "1"}
    value = aliases.get(value, value)
    if value not in ("0", "1", "auto"):
        warnings.warn(f"{SWITCH}={value!r} is not one of 0, 1, auto: generated C is off", CodegenWarning, stacklevel=3)
        return "0"
    return value


def cache_dir() -> Path:
    """``$DROPLOON_CACHE_DIR``, else ``$XDG_CACHE_HOME/droploon``, else ``~/.cache/droploon``."""
    explicit = os.environ.get(CACHE_VARIABLE)
    if explicit:
        return Path(explicit).expanduser()
    xdg = os.environ.get("XDG_CACHE_HOME")
    base = Path(xdg).expanduser() if xdg else Path.home() / ".cache"
    return base / "droploon"


def find_compiler() -> Optional[str]:
    """The C compiler: ``$CC``, Python's configured ``CC``, then ``cc``, ``gcc``, ``clang`` on PATH (None: none)."""
    import shutil
    import sysconfig

    candidates = [os.environ.get("CC"), sysconfig.get_config_var("CC"), "cc", "gcc", "clang"]
    for candidate in candidates:
        if not candidate:
            continue
        words = str(candidate).split()  # sysconfig's CC may carry flags ("gcc -pthread")
        found = shutil.which(words[0]) if words else None
        if found:
            return found
    return None


def _compiler_identity(compiler: str) -> str:
    path = os.path.realpath(compiler)
    try:
        st = os.stat(path)
        return f"{path}:{st.st_size}:{st.st_mtime_ns}"
    except OSError:
        return path


def _source(function: ca.Function) -> str:
    generator = ca.CodeGenerator(f"{function.name()}.c", {"with_header": False})
    generator.add(function)
    source: str = generator.dump()
    return source


def _casadi_version() -> str:
    meta = ca.CasadiMeta
    return f"{meta.version()} {meta.git_revision()}"


def _safe(name: str) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]", "_", name)[:60]


def library_path(function: ca.Function, compiler: Optional[str] = None, directory: Optional[Path] = None) -> Path:
    """Where the library of ``function`` is cached (its name carries the key).

    The key hashes the function's serialisation (the generated C is a function of it and of the
    CasADi version, also in the key), the compiler and the flags.
    """
    import hashlib

    compiler = compiler or find_compiler() or "none"
    digest = hashlib.sha256()
    for part in (function.serialize(), _casadi_version(), _compiler_identity(compiler), " ".join(FLAGS)):
        digest.update(part.encode())
        digest.update(b"\0")
    directory = cache_dir() if directory is None else directory
    return directory / f"{_safe(function.name())}-{digest.hexdigest()[:24]}.so"


def _checksum_path(path: Path) -> Path:
    return path.with_name(path.name + ".sha256")


def _file_digest(path: Path) -> str:
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


def _intact(path: Path) -> Optional[str]:
    """None if ``path`` matches its checksum, else why not."""
    try:
        expected = _checksum_path(path).read_text().strip()
    except OSError:
        return "no checksum"
    try:
        actual = _file_digest(path)
    except OSError as error:
        return f"unreadable ({error})"
    return None if actual == expected else "checksum mismatch (truncated or overwritten)"


def _test_inputs(function: ca.Function) -> Tuple[List[ca.DM], List[ca.DM]]:
    """A fixed, generic input (seeded; every entry in the first of a few ranges where all outputs
    are finite, as the same scale everywhere can leave a model's domain) and the reference outputs."""
    args: List[ca.DM] = []
    expected: List[ca.DM] = []
    for low, high in ((0.1, 0.2), (0.5, 1.5), (0.01, 0.02), (-0.2, -0.1)):
        rng = np.random.default_rng(20261218)
        args = [ca.DM(function.sparsity_in(i), rng.uniform(low, high, function.nnz_in(i))) for i in range(function.n_in())]
        expected = function.call(args)
        if all(np.isfinite(np.asarray(e.nonzeros(), dtype=float)).all() for e in expected):
            break
    return args, expected


def _disagreement(reference: ca.Function, candidate: ca.Function) -> Optional[str]:
    """None if ``candidate`` reproduces ``reference`` at the test input, else a description."""
    if (candidate.n_in(), candidate.n_out()) != (reference.n_in(), reference.n_out()):
        return "a different signature"
    for i in range(reference.n_in()):
        if candidate.sparsity_in(i) != reference.sparsity_in(i):
            return f"input {i} has a different sparsity"
    for i in range(reference.n_out()):
        if candidate.sparsity_out(i) != reference.sparsity_out(i):
            return f"output {i} has a different sparsity"
    args, expected = _test_inputs(reference)
    actual = candidate.call(args)
    for i, (e, a) in enumerate(zip(expected, actual)):
        e_nz = np.asarray(e.nonzeros(), dtype=float)
        a_nz = np.asarray(a.nonzeros(), dtype=float)
        scale = max(1.0, float(np.max(np.abs(e_nz[np.isfinite(e_nz)]), initial=0.0)))
        if not np.array_equal(np.isnan(e_nz), np.isnan(a_nz)):
            return f"output {i}: NaN at other entries"
        finite = ~np.isnan(e_nz)
        with np.errstate(invalid="ignore"):
            bad = ~(np.abs(a_nz[finite] - e_nz[finite]) <= TOLERANCE * np.maximum(np.abs(e_nz[finite]), scale))
        bad &= ~(a_nz[finite] == e_nz[finite])  # equal infinities
        if bad.any():
            return f"output {i} differs by up to {float(np.max(np.abs(a_nz[finite] - e_nz[finite]))):.3g}"
    return None


def _load(path: Path, reference: ca.Function) -> Tuple[Optional[ca.Function], Optional[str]]:
    """(the validated external function, None) or (None, why it was rejected); None, None: no file."""
    if not path.exists():
        return None, None
    problem = _intact(path)
    if problem is not None:
        return None, problem
    try:
        candidate = ca.external(reference.name(), str(path))
    except Exception as error:  # casadi raises RuntimeError for dlopen / dlsym failures
        return None, f"does not load ({str(error).strip().splitlines()[-1] if str(error).strip() else error})"
    problem = _disagreement(reference, candidate)
    if problem is not None:
        del candidate
        return None, f"disagrees with the CasADi function: {problem}"
    return candidate, None


def _remove(path: Path) -> None:
    for p in (path, _checksum_path(path)):
        try:
            p.unlink()
        except OSError:
            pass


class _Build:
    """One compiler process writing a temporary library beside its cache path (its caller holds the
    library's build lock, which :meth:`close` releases)."""

    def __init__(self, compiler: str, source: str, path: Path) -> None:
        import subprocess
        import tempfile

        self.path = path
        path.parent.mkdir(parents=True, exist_ok=True)
        self.temporaries: List[Path] = []
        fd, c_file = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp.c")
        self.temporaries.append(Path(c_file))
        with os.fdopen(fd, "w") as handle:
            handle.write(source)
        fd, so_file = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp.so")
        os.close(fd)
        self.library = Path(so_file)
        self.temporaries.append(self.library)
        self.process: Optional[subprocess.Popen[bytes]] = subprocess.Popen(
            [compiler, *FLAGS, c_file, "-o", so_file], stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE, stderr=subprocess.PIPE)

    def finish(self) -> Optional[str]:
        """Wait for the compiler; on success move the library, then its checksum, into place. None or an error."""
        import subprocess
        import tempfile

        assert self.process is not None
        try:
            try:
                _, err = self.process.communicate(timeout=_COMPILE_TIMEOUT)
            except subprocess.TimeoutExpired:
                return "the compiler timed out"
            if self.process.returncode != 0:
                return f"the compiler failed ({err.decode(errors='replace').strip()[-300:]})"
            digest = _file_digest(self.library)
            fd, checksum = tempfile.mkstemp(dir=self.path.parent, prefix=f".{self.path.stem}.", suffix=".tmp.sha256")
            self.temporaries.append(Path(checksum))
            with os.fdopen(fd, "w") as handle:
                handle.write(digest + "\n")
            os.chmod(self.library, 0o755)  # not mkstemp's 0600: a cache may be shared
            os.chmod(checksum, 0o644)
            # the library first: a checksum in place never describes a file still to come
            os.replace(self.library, self.path)
            os.replace(checksum, _checksum_path(self.path))
            return None
        except OSError as error:
            return f"could not write the cache ({error})"
        finally:
            self.close()

    def close(self) -> None:
        """Stop the compiler if it still runs, remove the temporary files and release the build lock."""
        if self.process is not None:
            if self.process.poll() is None:
                self.process.kill()
            self.process.communicate()
            self.process = None
        for tmp in self.temporaries:
            try:
                tmp.unlink()
            except OSError:
                pass
        _remove_quietly(_lock_path(self.path))


#: niceness of the background build (it must not slow down the run that started it).  It stays in
#: this session: with the kernel's autogroup scheduling a new session would be a new group, and
#: the niceness would then not lower its share against this process
_BACKGROUND_NICE = 19
#: the background build (stdlib only, run with ``python -I -S``: it must not depend on how this
#: process found the package, and starts fast): argv = compiler, the number of flags, the flags,
#: then (C file, library path, lock file) per library.  Each is compiled into a temporary file,
#: its checksum written, both moved into place as _Build does; its C file and lock are removed.
_BACKGROUND = """
import hashlib, os, subprocess, sys, tempfile
try:
    os.nice(%d)
except Exception:  # no os.nice (Windows) or not permitted
    pass
compiler, count = sys.argv[1], int(sys.argv[2])
flags, jobs = sys.argv[3:3 + count], sys.argv[3 + count:]
for c_file, target, lock in zip(jobs[0::3], jobs[1::3], jobs[2::3]):
    try:
        directory = os.path.dirname(target)
        fd, library = tempfile.mkstemp(dir=directory, prefix=".bg.", suffix=".tmp.so")
        os.close(fd)
        try:
            done = subprocess.run([compiler, *flags, c_file, "-o", library], stdin=subprocess.DEVNULL,
                                  stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, timeout=%r)
            if done.returncode == 0:
                with open(library, "rb") as handle:
                    digest = hashlib.sha256(handle.read()).hexdigest()
                fd, checksum = tempfile.mkstemp(dir=directory, prefix=".bg.", suffix=".tmp.sha256")
                with os.fdopen(fd, "w") as handle:
                    handle.write(digest + "\\n")
                os.chmod(library, 0o755)
                os.chmod(checksum, 0o644)
                os.replace(library, target)
                os.replace(checksum, target + ".sha256")
        finally:
            for leftover in (library, c_file):
                try:
                    os.unlink(leftover)
                except OSError:
                    pass
    except Exception:
        pass
    finally:
        try:
            os.unlink(lock)
        except OSError:
            pass
""" % (_BACKGROUND_NICE, _COMPILE_TIMEOUT)


def _lock_path(path: Path) -> Path:
    return path.with_name(path.name + ".building")


def _holder(pid: int) -> str:
    """What a lock file says: the building process, ``<host> <pid>``."""
    import socket

    return f"{socket.gethostname()} {pid}\n"


def _set_lock_holder(lock: Path, pid: int) -> None:
    """Name ``pid`` (on this host) as the process building under ``lock``."""
    try:
        lock.write_text(_holder(pid))
    except OSError:
        pass


def _stale(lock: Path) -> bool:
    """True if ``lock`` was left by a build that is gone: its process (on this host) no longer
    exists, or it is older than :data:`_STALE_LOCK` seconds (a holder on another host, or none named)."""
    import socket
    import time

    try:
        if time.time() - lock.stat().st_mtime > _STALE_LOCK:
            return True
        host, pid = lock.read_text().split()
    except (OSError, ValueError):  # gone, or not written yet: not stale
        return False
    if host != socket.gethostname():
        return False
    try:
        os.kill(int(pid), 0)
    except ProcessLookupError:
        return True
    except (OSError, ValueError):  # exists under another user, or unreadable: alive
        return False
    return False


def _take_lock(lock: Path) -> bool:
    """Create ``lock`` exclusively, naming this process (taking over a stale one); False if
    another build holds it."""
    for _ in range(2):
        try:
            fd = os.open(lock, os.O_CREAT | os.O_EXCL | os.O_WRONLY, 0o644)
        except FileExistsError:
            if not _stale(lock):
                return False
            _remove_quietly(lock)  # left by a build that died: take it over
            continue
        with os.fdopen(fd, "w") as handle:
            handle.write(_holder(os.getpid()))
        return True
    return False


def _wait_for_unlock(lock: Path, timeout: float = _COMPILE_TIMEOUT) -> None:
    """Wait while another process holds ``lock`` (a stale lock is removed)."""
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline and lock.exists():
        if _stale(lock):
            _remove_quietly(lock)
            return
        time.sleep(0.02)


def _lock_or_load(path: Path, reference: ca.Function) -> Optional[ca.Function]:
    """Take the build lock of ``path`` (None: the caller builds, then releases it), or the library
    another process built while this one waited for its lock."""
    lock = _lock_path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    while not _take_lock(lock):
        _wait_for_unlock(lock)
        loaded, _ = _load(path, reference)
        if loaded is not None:
            return loaded
    return None


def _runs_python(executable: Optional[str]) -> bool:
    """True if ``executable`` is a Python interpreter that can run the background build."""
    import sys

    return bool(executable) and not getattr(sys, "frozen", False) and \
        os.path.basename(str(executable)).lower().startswith(("python", "pypy"))


def _start_background_builds(compiler: str, jobs: Sequence[Tuple[str, Path]]) -> Dict[Path, str]:
    """Start one detached, lowest-priority process building the (source, path) jobs in turn.

    Returns why a job was not started, by path (a job another process is building is skipped).
    """
    import subprocess
    import sys
    import tempfile

    skipped: Dict[Path, str] = {}
    arguments: List[str] = []
    locks: List[Path] = []
    if not _runs_python(sys.executable):  # e.g. an application embedding Python, or a frozen one
        return {path: "no Python interpreter to compile it in the background" for _, path in jobs}
    try:
        for source, path in jobs:
            path.parent.mkdir(parents=True, exist_ok=True)
            lock = _lock_path(path)
            if not _take_lock(lock):
                skipped[path] = "another process is compiling it"
                continue
            locks.append(lock)
            fd, c_file = tempfile.mkstemp(dir=path.parent, prefix=f".{path.stem}.", suffix=".tmp.c")
            with os.fdopen(fd, "w") as handle:
                handle.write(source)
            arguments += [c_file, str(path), str(lock)]
        if arguments:
            # its own process group (an interrupt of this command does not reach it), same session
            group = {"process_group": 0} if sys.version_info >= (3, 11) and os.name == "posix" else {}
            builder = subprocess.Popen([sys.executable, "-I", "-S", "-c", _BACKGROUND, compiler, str(len(FLAGS)),
                                        *FLAGS, *arguments], stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                                       stderr=subprocess.DEVNULL, close_fds=True, **group)  # type: ignore[call-overload]
            for lock in locks:  # the builder holds them now (a killed one leaves them stale at once)
                _set_lock_holder(lock, builder.pid)
    except OSError as error:
        for lock in locks:
            _remove_quietly(lock)
        for c_file in arguments[0::3]:
            _remove_quietly(Path(c_file))
        return {path: f"cannot compile into {path.parent} ({error})" for _, path in jobs}
    return skipped


def _remove_quietly(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


#: validated external functions loaded by this process, by library path
_LOADED: Dict[str, ca.Function] = {}


def clear_memory_cache() -> None:
    """Forget the libraries loaded by this process (they are looked up on disk again)."""
    _LOADED.clear()


def compiled_functions(functions: Sequence[ca.Function], *, enabled: Optional[bool] = None) -> List[ca.Function]:
    """The generated-C replacements of ``functions`` where possible, else the functions themselves.

    Missing libraries are compiled concurrently (one compiler process each).  ``enabled``
    overrides the switch (None: ``DROPLOON_CODEGEN``).
    """
    setting = mode()
    loud = setting == "1" or enabled is True
    if not (setting != "0" if enabled is None else enabled) or not functions:
        return list(functions)
    wait = setting == "1" or enabled is True  # auto: missing libraries are built in the background

    def tell(message: str) -> None:
        if loud:
            warnings.warn(message, CodegenWarning, stacklevel=4)
        else:
            logger.info(message)

    try:
        return _compiled(functions, tell, wait)
    except Exception as error:  # never required: any failure leaves the CasADi functions in use
        tell(f"generated C failed ({type(error).__name__}: {error}); the CasADi functions are used")
        return list(functions)


def source_library(name: str, source: str) -> Optional[Path]:
    """The cached shared library compiled from the C ``source`` (hand-written, not generated).

    The same switch, cache, lock and checksums as the generated kernels: ``auto`` returns it if
    it is cached and intact, else starts its build in the background and returns None (this
    process goes on without it); ``1`` compiles it now if needed; ``0``, no compiler or any
    failure: None.  The key hashes the source, the compiler and the flags.  The caller loads
    and checks the library (a file that fails its checksum is deleted and rebuilt).
    """
    import hashlib

    setting = mode()
    compiler = find_compiler()
    if setting == "0" or compiler is None:
        return None
    digest = hashlib.sha256()
    for part in (source, _compiler_identity(compiler), " ".join(FLAGS)):
        digest.update(part.encode())
        digest.update(b"\0")
    path = cache_dir() / f"{_safe(name)}-{digest.hexdigest()[:24]}.so"
    lock = _lock_path(path)
    try:
        if setting == "1":
            _wait_for_unlock(lock)
        if path.exists():
            problem = _intact(path)
            if problem is None:
                return path
            if not lock.exists():
                warnings.warn(f"C library cache: {path} {problem}; deleted and rebuilt", CodegenWarning, stacklevel=2)
                _remove(path)
        if setting != "1":
            _start_background_builds(compiler, [(source, path)])
            return None
        path.parent.mkdir(parents=True, exist_ok=True)
        while not _take_lock(lock):  # another process builds it: wait, then take what it built
            _wait_for_unlock(lock)
            if path.exists() and _intact(path) is None:
                return path
        try:
            build = _Build(compiler, source, path)
        except OSError:
            _remove_quietly(lock)
            raise
        problem = build.finish()  # (releases the lock)
        if problem is not None:
            warnings.warn(f"C library {name}: {problem}", CodegenWarning, stacklevel=2)
            return None
        return path
    except OSError as error:
        logger.info("C library %s: %s", name, error)
        return None


def _compiled(functions: Sequence[ca.Function], tell: Callable[[str], None], wait: bool = True) -> List[ca.Function]:
    result = list(functions)
    compiler = find_compiler()
    if compiler is None:
        tell("no C compiler found: generated C is off, the CasADi functions are used")
        return result
    directory = cache_dir()
    paths = [library_path(f, compiler, directory) for f in functions]
    pending: List[int] = []
    for i, (f, path) in enumerate(zip(functions, paths)):
        if str(path) in _LOADED:
            result[i] = _LOADED[str(path)]
            continue
        if wait:  # a build in progress (its two renames) is waited for, never taken for damage
            _wait_for_unlock(_lock_path(path))
        loaded, problem = _load(path, f)
        if loaded is not None:
            _LOADED[str(path)] = result[i] = loaded
            continue
        if problem is not None and not _lock_path(path).exists():
            warnings.warn(f"generated C cache: {path} {problem}; deleted and rebuilt", CodegenWarning, stacklevel=4)
            _remove(path)
        pending.append(i)
    if not pending:
        return result
    if not wait:
        skipped = _start_background_builds(compiler, [(_source(functions[i]), paths[i]) for i in pending])
        for i in pending:
            tell(f"generated C for {functions[i].name()}: {skipped.get(paths[i], 'compiling in the background')} "
                 f"into {paths[i]}; the CasADi function is used in this process")
        return result
    builds: List[Tuple[int, _Build]] = []
    try:
        for i in pending:
            try:
                other = _lock_or_load(paths[i], functions[i])  # one builder per library at a time
                if other is not None:  # built by another process while this one waited
                    _LOADED[str(paths[i])] = result[i] = other
                    continue
                builds.append((i, _Build(compiler, _source(functions[i]), paths[i])))
            except OSError as error:
                _remove_quietly(_lock_path(paths[i]))
                tell(f"generated C: cannot compile into {directory} ({error}); the CasADi function is used")
        for i, build in builds:
            problem = build.finish()
            if problem is not None:
                tell(f"generated C for {functions[i].name()}: {problem}; the CasADi function is used")
                continue
            loaded, problem = _load(paths[i], functions[i])
            if loaded is None:
                warnings.warn(f"generated C cache: the rebuilt {paths[i]} {problem or 'vanished'}; "
                              "the CasADi function is used", CodegenWarning, stacklevel=4)
                continue
            _LOADED[str(paths[i])] = result[i] = loaded
    finally:
        for _, build in builds:
            build.close()
    return result
