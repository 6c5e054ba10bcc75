"""The static condensation in C (continuation.collocation.ccondense) against the NumPy/LAPACK one.

The C library is optional: it is compiled here into a temporary cache (DROPLOON_CODEGEN=1) and
the tests are skipped without a compiler.  The suite itself runs with an empty cache, so the
rest of it uses the NumPy path; a subprocess traces a branch with the library in use.
"""
from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg

import shells
from continuation import SingularMatrixError
from continuation.collocation import ccondense, codegen
from continuation.collocation.condensation import CondensedFactorization, CondensedSolver, SuperLUFactorization
from shells.solve import Discretised

pytestmark = pytest.mark.skipif(codegen.find_compiler() is None, reason="no C compiler")
ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("DROPLOON_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setenv("DROPLOON_CODEGEN", "1")
    return tmp_path / "cache"


@pytest.fixture
def library(cache):
    path = codegen.source_library("condense", ccondense.SOURCE)
    assert path is not None and path.exists()
    lib = ccondense.Library(ctypes.CDLL(str(path)))
    assert ccondense._check(lib) is None
    return lib


def _jacobian(law, intervals: int, degree: int, scheme: str, seed: int = 0):
    disc = Discretised(shells.Scene(law, 0.5), shells.Discretisation(intervals, degree, scheme))
    sol = shells.solve(disc.scene, area_stretch=1.7, discretisation=disc.discretisation)
    rng = np.random.default_rng(seed)
    w = sol.w + 1e-6 * rng.standard_normal(sol.w.size) * (1.0 + np.abs(sol.w))
    _, jac = disc.evaluate(w, sol.theta)
    return disc, jac


def _solvers(disc, library):
    bvp = disc.bvp
    c_solver = CondensedSolver.from_bvp(bvp)
    c_solver.library = library
    c_solver._plans.clear()
    return c_solver, CondensedSolver.from_bvp(bvp, compiled=False)


#: every law with one discretisation, every discretisation with one law (the product adds nothing)
LAW_CASES = [(shells.NeoHooke(alpha=10), (4, 2, "radau")), (shells.NeoHooke(alpha=10), (12, 4, "legendre")),
             (shells.NeoHooke(alpha=10), (16, 5, "radau")), (shells.NeoHooke(alpha=10), (40, 2, "radau")),
             (shells.CompressibleNeoHooke(alpha=10), (12, 4, "legendre")), (shells.Gibbs(alpha=1), (12, 4, "legendre"))]


@pytest.mark.parametrize("law, case", LAW_CASES, ids=lambda v: getattr(v, "name", None) or "-".join(map(str, v)))
@pytest.mark.parametrize("k", [0, 1, 2])
def test_the_c_condensation_solves_as_the_numpy_one_and_superlu(library, law, case, k):
    disc, jac = _jacobian(law, *case)
    c_solver, n_solver = _solvers(disc, library)
    n = jac.shape[0]
    rng = np.random.default_rng(k)
    borders = () if k == 0 else (rng.standard_normal((n, k)), rng.standard_normal((k, n)) / np.sqrt(n), rng.standard_normal((k, k)))
    c_lu, n_lu = c_solver(jac.data, *borders), n_solver(jac.data, *borders)
    assert isinstance(c_lu, CondensedFactorization) and c_lu.plan.compiled
    assert not n_lu.plan.compiled
    full = jac.toarray()
    if k:
        full = np.block([[full, borders[0]], [borders[1], borders[2]]])
    rhs = rng.standard_normal((n + k, 3))
    reference = sparse_linalg.splu(sparse.csc_matrix(full)).solve(rhs)
    for got in (c_lu.solve(rhs), np.column_stack([c_lu.solve(rhs[:, j]) for j in range(3)])):
        assert np.max(np.abs(got - n_lu.solve(rhs))) <= 1e-10 * np.max(np.abs(reference))
        assert np.max(np.abs(got - reference)) <= 1e-9 * np.max(np.abs(reference))
    transposed = c_lu.solve_transposed(rhs[:, 0])
    np.testing.assert_allclose(full.T @ transposed, rhs[:, 0], atol=1e-9 * np.max(np.abs(rhs)))
    assert c_lu.determinant_sign() == n_lu.determinant_sign() == int(np.sign(np.linalg.slogdet(full)[0]))


def test_an_ill_conditioned_stage_block_falls_back_to_superlu_in_c_too(library, monkeypatch):
    import continuation.collocation.condensation as condensation

    disc, jac = _jacobian(shells.NeoHooke(alpha=10), 12, 4, "legendre")
    c_solver, _ = _solvers(disc, library)
    n = jac.shape[0]
    rng = np.random.default_rng(11)
    C, R, D = rng.standard_normal((n, 1)), rng.standard_normal((1, n)) / np.sqrt(n), rng.standard_normal((1, 1))
    monkeypatch.setattr(condensation, "BLOCK_CONDITION_LIMIT", 0.0)  # every block counts as singular
    lu = c_solver(jac.data, C, R, D)
    assert isinstance(lu, SuperLUFactorization)
    full = np.block([[jac.toarray(), C], [R, D]])
    b = rng.standard_normal(n + 1)
    np.testing.assert_allclose(full @ lu.solve(b), b, atol=1e-9 * np.max(np.abs(b)))


def test_an_exactly_singular_stage_block_is_reported_in_c_too(library):
    """A zero stage column makes a stage block (and J) singular: the C path stops at the zero
    pivot, falls back, and the fallback reports it."""
    disc, jac = _jacobian(shells.NeoHooke(alpha=10), 12, 4, "legendre")
    c_solver, _ = _solvers(disc, library)
    jac = jac.copy()
    stage_column = disc.bvp.layout.block + disc.bvp.layout.n_x + 2  # interval 1, a stage unknown
    jac.data[jac.indptr[stage_column]:jac.indptr[stage_column + 1]] = 0.0
    with pytest.raises(SingularMatrixError):
        c_solver(jac.data)


def test_the_library_is_cached_and_a_corrupt_one_rebuilt(cache):
    path = codegen.source_library("condense", ccondense.SOURCE)
    assert path is not None and path.exists()
    mtime = path.stat().st_mtime_ns
    assert codegen.source_library("condense", ccondense.SOURCE) == path and path.stat().st_mtime_ns == mtime
    path.write_bytes(b"not a library")  # damaged: its checksum no longer matches
    with pytest.warns(codegen.CodegenWarning, match="deleted and rebuilt"):
        again = codegen.source_library("condense", ccondense.SOURCE)
    assert again == path and ccondense._check(ccondense.Library(ctypes.CDLL(str(path)))) is None


def test_switch_off_or_no_compiler_means_no_library(cache, monkeypatch):
    monkeypatch.setenv("DROPLOON_CODEGEN", "0")
    assert codegen.source_library("condense", ccondense.SOURCE) is None
    monkeypatch.setenv("DROPLOON_CODEGEN", "1")
    monkeypatch.setattr(codegen, "find_compiler", lambda: None)
    assert codegen.source_library("condense", ccondense.SOURCE) is None


def test_auto_builds_in_the_background_for_the_next_process(cache, monkeypatch):
    monkeypatch.setenv("DROPLOON_CODEGEN", "auto")
    assert codegen.source_library("condense", ccondense.SOURCE) is None  # not cached: built in the background
    deadline = time.monotonic() + 120
    found = None
    while time.monotonic() < deadline and found is None:
        time.sleep(0.2)
        found = codegen.source_library("condense", ccondense.SOURCE)
    assert found is not None and found.exists()


def test_a_branch_traced_with_the_c_condensation_is_the_numpy_one(tmp_path):
    """A process that uses the library (DROPLOON_CODEGEN=1) traces the same branch: the same special
    points, to the polishing tolerance (1e-11), and every point within the corrector's tolerance
    (|F| <= 1e-10, updates <= 1e-8; seen: <= 1e-11).  The two LU orders differ only in rounding,
    and so may the kernels (generated C in the subprocess)."""
    script = (
        "import json, shells\n"
        "from continuation.collocation import ccondense\n"
        "tr = shells.trace(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), stretch_max=3.0, pressure_stop=1e-3)\n"
        "t = tr.table\n"
        "print(json.dumps({'used': ccondense.library() is not None, 'special': [str(s) for s in t['special']],"
        " 'area': [float(v) for v in t['area_stretch']], 'pressure': [float(v) for v in t['pressure']]}))\n"
    )
    env = dict(os.environ, DROPLOON_CODEGEN="1", PYTHONPATH=str(ROOT))
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, env=env, timeout=600, cwd=tmp_path)
    assert done.returncode == 0, done.stderr[-2000:]
    compiled = json.loads(done.stdout.strip().splitlines()[-1])
    assert compiled["used"]
    reference = shells.trace(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), stretch_max=3.0, pressure_stop=1e-3).table
    labels = [str(s) for s in reference["special"]]
    assert compiled["special"] == labels
    special = np.array([bool(label) for label in labels])
    for key, name in (("area", "area_stretch"), ("pressure", "pressure")):
        got, want = np.asarray(compiled[key]), np.asarray(reference[name], dtype=float)
        np.testing.assert_allclose(got[special], want[special], rtol=1e-11, atol=1e-13)
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)
