"""Static condensation of the collocation Jacobian (shells/linsolve.py) against SuperLU.

Run ``python tests/test_linsolve.py`` (or ``DROPLOON_BENCH=1 pytest -k timing -s``) for a
timing comparison with SuperLU.
"""
from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg

import continuation.collocation.condensation as linsolve
import shells
from continuation import (
    ContinuationOptions,
    ExternalProblem,
    LocateSettings,
    NewtonSettings,
    SingularMatrixError,
    continuation,
)
from continuation.collocation.condensation import CondensedFactorization, CondensedSolver, SuperLUFactorization, condensed_solver
from shells.branch import DroploonProblems
from shells.solve import Discretised

LAWS = {
    "neo-hooke": shells.NeoHooke(alpha=10),
    "compressible": shells.CompressibleNeoHooke(alpha=10),
    "gibbs": shells.Gibbs(alpha=1),
}
#: (intervals, degree, scheme); for N = 40 the reduced system is also factorised by SuperLU
CASES = [(4, 2, "radau"), (4, 3, "legendre"), (12, 4, "legendre"), (12, 5, "radau"), (40, 5, "legendre"),
         (40, 2, "radau")]


def _jacobian(law_name: str, intervals: int, degree: int, scheme: str, seed: int = 0):
    """Jacobian of the BVP near (not at) a solution: values in the CSC order of the pattern."""
    disc = Discretised(shells.Scene(LAWS[law_name], 0.5), shells.Discretisation(intervals, degree, scheme))
    sol = shells.solve(disc.scene, area_stretch=1.7, discretisation=disc.discretisation)
    rng = np.random.default_rng(seed)
    w = sol.w + 1e-6 * rng.standard_normal(sol.w.size) * (1.0 + np.abs(sol.w))
    _, jac = disc.evaluate(w, sol.theta)
    return disc, jac


def _bordered(jac, k: int, rng):
    n = jac.shape[0]
    if k == 0:
        return jac, None, None, None
    C = rng.standard_normal((n, k))
    R = rng.standard_normal((k, n)) / np.sqrt(n)
    D = rng.standard_normal((k, k))
    return sparse.bmat([[jac, C], [R, D]]).tocsc(), C, R, D


def _relative(x, reference) -> float:
    return float(np.max(np.abs(x - reference)) / np.max(np.abs(reference)))


def _backward_error(M, x, b) -> float:
    """Normwise backward error |M x - b| / (|M| |x| + |b|) (inf-norms): ~1e-16 for a stable solve."""
    M = sparse.csr_matrix(M)
    norm_m = float(abs(M).sum(axis=1).max())
    return float(np.max(np.abs(M @ x - b)) / (norm_m * np.max(np.abs(x)) + np.max(np.abs(b))))


def _agrees(M, x, reference, b, lu) -> bool:
    """Backward stable, and equal to SuperLU's solution within the condition number times eps."""
    inverse = sparse_linalg.LinearOperator(M.shape, matvec=lu.solve, rmatvec=lambda y: lu.solve(y, trans="T"), dtype=float)
    condition = sparse_linalg.onenormest(sparse.csc_matrix(M)) * sparse_linalg.onenormest(inverse)
    return _backward_error(M, x, b) < 1e-14 and _relative(x, reference) < max(1e-12, 1e-15 * condition)


@pytest.fixture(scope="module")
def jacobians():
    cache = {}

    def get(law_name, intervals, degree, scheme):
        key = (law_name, intervals, degree, scheme)
        if key not in cache:
            cache[key] = _jacobian(*key)
        return cache[key]
    return get


@pytest.mark.parametrize("k", [0, 1, 2])
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("law_name", sorted(LAWS))
def test_solves_agree_with_superlu(jacobians, law_name, case, k):
    disc, jac = jacobians(law_name, *case)
    rng = np.random.default_rng(k + 10 * case[0])
    M, C, R, D = _bordered(jac, k, rng)
    solver = condensed_solver(disc.bvp)
    assert solver is not None
    reference = sparse_linalg.splu(M)
    b = rng.standard_normal(M.shape[0])
    B = rng.standard_normal((M.shape[0], 3))  # several right-hand sides
    solvers = [solver] + ([CondensedSolver.from_bvp(disc.bvp, dense_limit=0)] if case[0] >= 40 else [])
    for solver in solvers:
        factorization = solver.factorize(jac.data, C, R, D)
        assert isinstance(factorization, CondensedFactorization)
        assert factorization.plan.dense == (factorization.plan.n_r <= solver.dense_limit)
        assert _agrees(M, factorization.solve(b), reference.solve(b), b, reference)
        assert _agrees(M.T, factorization.solve_transposed(b), reference.solve(b, trans="T"), b, sparse_linalg.splu(sparse.csc_matrix(M.T)))
        for column in range(B.shape[1]):
            assert _agrees(M, factorization.solve(B)[:, column], reference.solve(B)[:, column], B[:, column], reference)
        assert factorization.solve(B).shape == B.shape


@pytest.mark.parametrize("dense_limit", [0, 10 ** 6])
def test_dense_and_sparse_reduced_systems_agree(jacobians, dense_limit):
    disc, jac = jacobians("neo-hooke", 12, 4, "legendre")
    rng = np.random.default_rng(3)
    M, C, R, D = _bordered(jac, 1, rng)
    factorization = CondensedSolver.from_bvp(disc.bvp, dense_limit=dense_limit).factorize(jac.data, C, R, D)
    assert factorization.plan.dense == bool(dense_limit)
    b = rng.standard_normal(M.shape[0])
    x = factorization.solve(b)
    assert _relative(x, sparse_linalg.splu(M).solve(b)) < 1e-12
    assert factorization.determinant_sign() == np.linalg.slogdet(M.toarray())[0]


@pytest.mark.parametrize("k", [0, 1, 2])
@pytest.mark.parametrize("case", [c for c in CASES if c[0] <= 12] + [(40, 5, "legendre")])
@pytest.mark.parametrize("law_name", sorted(LAWS))
def test_determinant_sign_matches_slogdet(jacobians, law_name, case, k):
    disc, jac = jacobians(law_name, *case)
    rng = np.random.default_rng(7 + k)
    for _ in range(3):  # random borders (of either determinant sign)
        M, C, R, D = _bordered(jac, k, rng)
        sign = condensed_solver(disc.bvp).factorize(jac.data, C, R, D).determinant_sign()
        assert sign == np.linalg.slogdet(M.toarray())[0]


def _pressure_fold(intervals: int = 12):
    """The droploon at its pressure maximum and the pressure-controlled Jacobian there (singular)."""
    scene = shells.Scene(shells.NeoHooke(alpha=10), 0.5)
    base = shells.Discretisation(intervals)
    problems = DroploonProblems(scene, base, 1e-6)
    start = Discretised(scene, base)
    options = ContinuationOptions(ds=0.05, ds_max=0.1, p_max=2.5, fold_monitors=("pressure",),
                                  permc_spec="NATURAL", newton=NewtonSettings(step_tol=1e-10),
                                  locate=LocateSettings(step_tol=1e-10))
    branch = continuation(problems.problem(intervals), start.guess(1.0), 1.0, options, theta=problems.theta(start))
    fold, = [s for s in branch.special_points if s.kind == "fold" and s.name == "pressure"]
    pressure = fold.monitors["pressure"]
    _, jac = start.evaluate(fold.u, start.theta("pressure", pressure))
    return start, jac, fold, branch


def test_bordered_system_at_the_pressure_maximum():
    """Under pressure control J is singular at the pressure maximum; the bordered matrix is not."""
    disc, jac, fold, _ = _pressure_fold()
    n = jac.shape[0]
    dense = jac.toarray()
    singular_values = np.linalg.svd(dense, compute_uv=False)
    assert singular_values[-1] < 1e-8 * singular_values[0]  # J (numerically) singular
    _, _, vt = np.linalg.svd(dense)
    control = np.zeros(n)
    control[n - 2] = -1.0  # dF/dtarget: -e_control (the column of the continuation parameter)
    rng = np.random.default_rng(2)
    second_column, second_row = rng.standard_normal(n), rng.standard_normal(n) / np.sqrt(n)
    for C, R in ((control, vt[-1]), (np.column_stack([control, second_column]), np.vstack([vt[-1], second_row]))):
        C = C.reshape(n, -1)
        k = C.shape[1]
        R = R.reshape(k, n)
        D = np.zeros((k, k))
        M = np.block([[dense, C], [R, D]])
        assert np.linalg.cond(M) < 1e9
        factorization = condensed_solver(disc.bvp).factorize(jac.data, C, R, D)
        assert isinstance(factorization, CondensedFactorization)
        b = np.random.default_rng(k).standard_normal(n + k)
        x = factorization.solve(b)
        assert _relative(x, np.linalg.solve(M, b)) < 1e-10
        assert np.max(np.abs(M @ x - b)) < 1e-12 * np.abs(M).max() * np.max(np.abs(x))
        y = factorization.solve_transposed(b)
        assert _relative(y, np.linalg.solve(M.T, b)) < 1e-10
        assert factorization.determinant_sign() == np.linalg.slogdet(M)[0]


def test_singular_jacobian_made_regular_by_its_borders(jacobians):
    """J with a zero (reduced) column is exactly singular; a border row closes it."""
    disc, jac = jacobians("neo-hooke", 12, 4, "legendre")
    n = jac.shape[0]
    jac = jac.copy()
    g_column = n - 1  # the pressure
    jac.data[jac.indptr[g_column]:jac.indptr[g_column + 1]] = 0.0
    solver = condensed_solver(disc.bvp)
    with pytest.raises(SingularMatrixError):
        solver.factorize(jac.data).solve(np.ones(n))
    rng = np.random.default_rng(5)
    C = rng.standard_normal((n, 1))
    R = np.zeros((1, n))
    R[0, g_column] = 1.0
    M = sparse.bmat([[jac, C], [R, np.zeros((1, 1))]]).tocsc()
    b = rng.standard_normal(n + 1)
    factorization = solver.factorize(jac.data, C, R, 0.0)
    assert _relative(factorization.solve(b), sparse_linalg.splu(M).solve(b)) < 1e-12
    assert factorization.determinant_sign() == np.linalg.slogdet(M.toarray())[0]


def test_singular_stage_block_falls_back_to_superlu(jacobians, monkeypatch):
    disc, jac = jacobians("neo-hooke", 12, 4, "legendre")
    n = jac.shape[0]
    rng = np.random.default_rng(11)
    M, C, R, D = _bordered(jac, 1, rng)
    b = rng.standard_normal(n + 1)
    monkeypatch.setattr(linsolve, "BLOCK_CONDITION_LIMIT", 0.0)  # every block counts as singular
    factorization = condensed_solver(disc.bvp).factorize(jac.data, C, R, D)
    assert isinstance(factorization, SuperLUFactorization)
    assert _relative(factorization.solve(b), sparse_linalg.splu(M).solve(b)) < 1e-11
    assert _relative(factorization.solve_transposed(b), sparse_linalg.splu(M).solve(b, trans="T")) < 1e-11
    assert factorization.determinant_sign() == np.linalg.slogdet(M.toarray())[0]


def test_exactly_singular_stage_block_falls_back(jacobians):
    """A zero stage column makes a stage block (and J) singular: the fallback reports it."""
    disc, jac = jacobians("neo-hooke", 12, 4, "legendre")
    jac = jac.copy()
    stage_column = disc.bvp.layout.block + disc.bvp.layout.n_x + 2  # interval 1, a stage unknown
    jac.data[jac.indptr[stage_column]:jac.indptr[stage_column + 1]] = 0.0
    with pytest.raises(SingularMatrixError):
        condensed_solver(disc.bvp).factorize(jac.data)


def test_non_finite_entries_raise(jacobians):
    disc, jac = jacobians("gibbs", 12, 4, "legendre")
    values = jac.data.copy()
    values[5] = np.nan
    with pytest.raises(SingularMatrixError):
        condensed_solver(disc.bvp).factorize(values)
    n = jac.shape[0]
    with pytest.raises(SingularMatrixError):
        condensed_solver(disc.bvp).factorize(jac.data, np.full(n, np.inf), np.ones(n), 0.0)


def test_pattern_outside_the_interval_structure_is_rejected(jacobians):
    disc, jac = jacobians("neo-hooke", 4, 3, "legendre")
    n = jac.shape[0]
    coo = jac.tocoo()
    rows = np.append(coo.row, 3)  # a collocation row of interval 0 ...
    cols = np.append(coo.col, n - 3)  # ... coupled to the rim state
    bad = sparse.csc_matrix((np.ones(rows.size), (rows, cols)), shape=(n, n))
    bad.sort_indices()
    with pytest.raises(ValueError, match="interval structure"):
        CondensedSolver(disc.bvp.layout, (bad.indices, bad.indptr), left_rows=3)


def test_engine_uses_the_solver_and_finds_the_same_fold():
    """The droploon continuation with the condensed solver and with SuperLU agree."""
    _, _, fold, branch = _pressure_fold()
    scene = shells.Scene(shells.NeoHooke(alpha=10), 0.5)
    base = shells.Discretisation(12)
    problems = DroploonProblems(scene, base, 1e-6)
    problem = problems.problem(12)
    assert isinstance(problem.linear_solver, CondensedSolver)
    calls = []
    plain = ExternalProblem(problem.functions, name="superlu")

    class NoTransposed:  # a factory whose factorisations lack solve_transposed
        def __init__(self, solver):
            self.solver = solver

        def __call__(self, *args):
            calls.append(len(args))
            factorization = self.solver(*args)
            return type("F", (), {"solve": staticmethod(factorization.solve),
                                  "determinant_sign": staticmethod(factorization.determinant_sign)})()

    custom = ExternalProblem(problem.functions, name="custom", linear_solver=NoTransposed(problem.linear_solver))
    start = Discretised(scene, base)
    options = ContinuationOptions(ds=0.05, ds_max=0.1, p_max=2.5, fold_monitors=("pressure",),
                                  permc_spec="NATURAL", newton=NewtonSettings(step_tol=1e-10),
                                  locate=LocateSettings(step_tol=1e-10))
    for other in (plain, custom):
        result = continuation(other, start.guess(1.0), 1.0, options, theta=problems.theta(start))
        other_fold, = [s for s in result.special_points if s.kind == "fold" and s.name == "pressure"]
        assert abs(other_fold.p - fold.p) < 1e-11
        assert abs(other_fold.monitors["pressure"] - fold.monitors["pressure"]) < 1e-11
        assert len(result.points) == len(branch.points)
        np.testing.assert_array_equal([p.label for p in result.points], [p.label for p in branch.points])
    assert calls  # the custom factory was used


def test_shells_solve_uses_the_condensed_solver():
    scene = shells.Scene(shells.NeoHooke(alpha=10), 0.5)
    sol = shells.solve(scene, area_stretch=2.0)
    assert isinstance(sol.discretised.linear_solver, CondensedSolver)
    assert sol.discretised.linear_solver is condensed_solver(sol.discretised.bvp)  # cached per BVP
    from continuation.collocation import newton

    superlu = newton(sol.discretised.evaluate, sol.discretised.guess(2.0), sol.theta, tol=1e-11, max_iter=40)
    assert superlu.converged and sol.converged
    assert np.max(np.abs(superlu.w - sol.w)) < 1e-10
