"""Tests of the generic pseudo-arclength continuation engine (continuation)."""
from __future__ import annotations

import json

import casadi as ca
import numpy as np
import pytest
import scipy.sparse as sparse
from scipy.optimize import brentq

from continuation import (
    ContinuationOptions,
    InvalidOptionError,
    NewtonSettings,
    Problem,
    StopContinuation,
    StopReason,
    continuation,
    natural_continuation,
)
from continuation.linalg import BorderedAssembler, factorize, lu_determinant_sign, permutation_parity
from continuation.metric import ArclengthMetric

# Continuous Bratu fold (u'' + p e^u = 0, u(0) = u(1) = 0).  Exact solutions
# u = -2 ln(cosh((x - 1/2) q / 2) / cosh(q / 4)) with q = sqrt(2 p) cosh(q / 4); the fold is at
# q tanh(q / 4) = 4, where u(1/2) = 2 ln cosh(q / 4) = 1.18684...
P_FOLD = 3.51383071912
Q_FOLD = brentq(lambda q: q * np.tanh(q / 4) - 4, 1.0, 10.0)
U_MID_FOLD = 2.0 * np.log(np.cosh(Q_FOLD / 4.0))


def bratu_problem(n: int, with_event: bool = False) -> Problem:
    """Second-order finite differences on n interior points (n odd: u(1/2) is a node).

    The residual is multiplied by h^2 so that it is O(1): F_i = u_{i-1} - 2 u_i + u_{i+1} + h^2 p e^{u_i}.
    """
    u = ca.SX.sym("u", n)
    p = ca.SX.sym("p")
    h = 1.0 / (n + 1)
    padded = ca.vertcat(0, u, 0)
    residual = padded[2:] - 2 * padded[1:-1] + padded[:-2] + h ** 2 * p * ca.exp(u)
    u_mid = ca.Function("u_mid", [u, p], [u[n // 2]])
    events = {"u_mid_half": ca.Function("e", [u, p], [u[n // 2] - 0.5])} if with_event else None
    monitors = {"u_mid": u_mid, "u_max_py": lambda uu, pp: float(np.max(uu))}
    return Problem(ca.Function("bratu", [u, p], [residual]), monitors=monitors, events=events,
                   name=f"bratu{n}")


def scalar_problem(expression_builder, monitors=None, events=None):
    x = ca.SX.sym("x")
    p = ca.SX.sym("p")
    return Problem(ca.Function("F", [x, p], [expression_builder(x, p)]), monitors=monitors, events=events)


def bratu_options(**overrides):
    settings = dict(ds=0.1, ds_max=0.3, max_steps=200, p_min=0.0, p_max=4.0)
    settings.update(overrides)
    return ContinuationOptions(**settings)


# ---------------------------------------------------------------------------- linear algebra
def test_permutation_parity_matches_cycle_count():
    rng = np.random.default_rng(0)
    for size in (1, 2, 3, 7, 50, 257):
        for _ in range(5):
            perm = rng.permutation(size)
            seen, cycles = np.zeros(size, bool), 0
            for start in range(size):  # reference: explicit cycle walk (test only)
                if not seen[start]:
                    cycles += 1
                    j = start
                    while not seen[j]:
                        seen[j] = True
                        j = perm[j]
            assert permutation_parity(perm) == (1 if (size - cycles) % 2 == 0 else -1)


def test_lu_determinant_sign_matches_dense():
    rng = np.random.default_rng(1)
    signs = set()
    for trial in range(20):
        n = 30
        matrix = sparse.random(n, n, density=0.15, random_state=trial, format="csc") + sparse.eye(n) * rng.normal()
        dense = matrix.toarray()
        expected = int(np.sign(np.linalg.det(dense)))
        for spec in ("COLAMD", "NATURAL", "MMD_AT_PLUS_A"):
            assert lu_determinant_sign(factorize(matrix.tocsc(), spec)) == expected
        signs.add(expected)
    assert signs == {-1, 1}


@pytest.mark.parametrize("k", [1, 2])
def test_bordered_assembler_and_scaled_lu(k):
    rng = np.random.default_rng(2)
    n = 40
    J = (sparse.random(n, n, density=0.1, random_state=3) + 3 * sparse.eye(n)).tocsc()
    J.sort_indices()
    assembler = BorderedAssembler(n, J.indices, J.indptr, k)
    C, R, D = rng.normal(size=(n, k)), rng.normal(size=(k, n)), rng.normal(size=(k, k))
    dense = np.block([[J.toarray(), C], [R, D]])
    assert np.array_equal(assembler.assemble(J.data, C, R, D).toarray(), dense)
    lu = assembler.factorize(J.data, C, 1e3 * R, 1e3 * D)  # large border rows are scaled down
    dense[n:] *= 1e3
    rhs = rng.normal(size=n + k)
    assert np.allclose(lu.solve(rhs), np.linalg.solve(dense, rhs), rtol=1e-10, atol=1e-12)
    assert np.allclose(lu.solve(rhs, transpose=True), np.linalg.solve(dense.T, rhs), rtol=1e-10, atol=1e-12)
    assert lu.determinant_sign() == np.sign(np.linalg.det(dense))


def test_bordered_lu_accurate_for_nearly_singular_blocks_and_fallback():
    rng = np.random.default_rng(5)
    checked = 0
    for trial in range(120):
        n = int(rng.integers(1, 25))
        left, _ = np.linalg.qr(rng.normal(size=(n, n)))
        right, _ = np.linalg.qr(rng.normal(size=(n, n)))
        singular_values = np.exp(rng.uniform(-2, 2, size=n))
        singular_values[-1] = 10.0 ** rng.uniform(-18, -6)  # J nearly singular (as at a fold)
        J_dense = (left * singular_values) @ right.T * 10.0 ** rng.uniform(-8, 8)
        C, R = rng.normal(size=n) * 10.0 ** rng.uniform(-4, 4), rng.normal(size=n) * 10.0 ** rng.uniform(-4, 4)
        D = float(rng.normal()) * int(rng.integers(0, 2))
        M = np.block([[J_dense, C[:, None]], [R[None, :], np.array([[D]])]])
        if np.linalg.cond(M) > 1e8:
            continue
        J = sparse.csc_matrix(J_dense)
        assembler = BorderedAssembler(n, J.indices, J.indptr, 1)
        rhs = rng.normal(size=n + 1)
        for backward_tol in (1e-11, 0.0):  # 0.0 forces the unscaled refactorisation
            lu = assembler.factorize(J.data, C, R, D)
            lu.backward_tol = backward_tol
            for transpose in (False, True):
                reference = np.linalg.solve(M.T if transpose else M, rhs)
                error = np.max(np.abs(lu.solve(rhs, transpose) - reference)) / np.max(np.abs(reference))
                assert error < 1e-7, (trial, backward_tol, transpose, error)
            assert lu.determinant_sign() == np.sign(np.linalg.det(M))
        checked += 1
    assert checked > 50


# ---------------------------------------------------------------------------- problem / AD
def test_problem_derivatives_match_finite_differences():
    n = 9
    problem = bratu_problem(n)
    rng = np.random.default_rng(4)
    u, p, theta = rng.normal(size=n) * 0.3, 1.7, np.zeros(0)
    lin = problem.linearize(u, p, theta)
    J = problem.jacobian_matrix(lin.jacobian_values)
    assert isinstance(J, sparse.csc_matrix) and J.nnz == 3 * n - 2
    eps = 1e-6
    fd = np.column_stack([(problem.residual(u + eps * e, p) - problem.residual(u - eps * e, p)) / (2 * eps)
                          for e in np.eye(n)])
    assert np.allclose(J.toarray(), fd, atol=1e-8)
    assert np.allclose(lin.parameter_derivative,
                       (problem.residual(u, p + eps) - problem.residual(u, p - eps)) / (2 * eps), atol=1e-8)
    # grad_x (w^T F_x v) against finite differences of w^T F_x(x) v
    w, v = rng.normal(size=n), rng.normal(size=n + 1)

    def wFxv(x):
        l = problem.linearize(x[:n], x[n], theta)
        return w @ (problem.jacobian_matrix(l.jacobian_values) @ v[:n] + l.parameter_derivative * v[n])
    x0 = np.append(u, p)
    fd2 = np.array([(wFxv(x0 + eps * e) - wFxv(x0 - eps * e)) / (2 * eps) for e in np.eye(n + 1)])
    assert np.allclose(problem.second_derivative(u, p, theta, w, v), fd2, atol=1e-6)
    values, gradients = problem.scalar_values_and_gradients(u, p, theta)
    assert values[0] == pytest.approx(u[n // 2]) and gradients[0, n // 2] == 1.0 and gradients[0].sum() == 1.0
    assert np.allclose(problem.monitor_hessian_vector("u_mid", u, p, theta, v), 0.0)


def test_mx_residual_fallback_gives_same_fold():
    class MXProblem(Problem):  # force the MX code path (used when F cannot be expanded to SX)
        def _build(self):
            self._build_with(ca.MX)

    n = 31
    sx = bratu_problem(n)
    mx = MXProblem(sx.residual_function, monitors={"u_mid": sx.differentiable_monitors["u_mid"]})
    folds = [continuation(problem, np.zeros(n), 0.0, bratu_options(max_steps=25)).folds[0].p
             for problem in (sx, mx)]
    assert folds[0] == pytest.approx(folds[1], abs=1e-12)


# ---------------------------------------------------------------------------- Bratu
def _bratu_branch(n, **overrides):
    problem = bratu_problem(n)
    branch = continuation(problem, np.zeros(n), 0.0, bratu_options(**overrides))
    return problem, branch


def test_bratu_fold_located_and_second_order_convergent():
    folds = {}
    for n in (99, 199):
        problem, branch = _bratu_branch(n, max_steps=60)
        assert len(branch.folds) == 1, branch
        fold = branch.folds[0]
        assert fold.located, fold.message
        h = 1.0 / (n + 1)
        # FD truncation error O(h^2): the discrete fold is p* - C h^2 with C ~ 1.8
        assert abs(fold.p - P_FOLD) < 3.0 * h ** 2
        assert fold.p < P_FOLD
        # F = 0 and null-vector condition F_u v = 0 at the located fold
        assert np.max(np.abs(problem.residual(fold.u, fold.p))) < 1e-10
        J = problem.jacobian(fold.u, fold.p)
        v = fold.extra["null_vector"]
        assert np.linalg.norm(v) == pytest.approx(1.0)
        assert np.max(np.abs(J @ v)) < 1e-10
        assert np.linalg.svd(J.toarray(), compute_uv=False)[-1] < 1e-10
        assert abs(fold.tangent[-1]) < 1e-8  # dp/ds = 0 at the fold
        # the fold is stored in the branch at its index and F_u changes sign there
        assert branch.p[fold.index] == fold.p and branch.labels[fold.index] == "fold:p"
        signs = branch.det_sign_jacobian
        assert signs[fold.index - 1] == -signs[fold.index + 1]
        assert fold.monitors["u_mid"] == pytest.approx(U_MID_FOLD, abs=1e-3)
        assert not branch.branch_points
        folds[n] = fold.p
    error_coarse, error_fine = P_FOLD - folds[99], P_FOLD - folds[199]
    assert error_coarse / error_fine == pytest.approx(((199 + 1) / (99 + 1)) ** 2, rel=0.02)
    richardson = (4.0 * folds[199] - folds[99]) / 3.0
    assert abs(richardson - P_FOLD) < 1e-6 < abs(folds[199] - P_FOLD)


def test_bratu_continues_through_fold_without_jumping():
    n = 99
    problem, branch = _bratu_branch(n, max_steps=80)
    u_mid = branch.monitors["u_mid"]
    fold = branch.folds[0]
    # u(1/2) is a parameter along the Bratu branch: strictly increasing, never jumping back
    assert np.all(np.diff(u_mid) > 0)
    assert u_mid[-1] > 1.3868 and u_mid[-1] > fold.monitors["u_mid"] + 1.0
    assert branch.p[-1] < fold.p - 0.5  # on the upper branch p decreases again
    metric = ArclengthMetric(n)
    gaps = [metric.norm(np.append(u1, p1) - np.append(u0, p0))
            for u0, p0, u1, p1 in zip(branch.u[:-1], branch.p[:-1], branch.u[1:], branch.p[1:])]
    assert max(gaps) <= 1.01 * 0.3  # chord <= arclength step <= ds_max
    assert branch.stop_reason is StopReason.MAX_STEPS
    assert all(b == branch.det_sign_augmented[0] for b in branch.det_sign_augmented)
    # the plain-callable monitor is recorded (u > 0 so max = u_mid at the centre)
    assert np.allclose(branch.monitors["u_max_py"], u_mid)


def test_determinant_signs_match_dense_determinants():
    n = 15
    problem = bratu_problem(n)
    branch = continuation(problem, np.zeros(n), 0.0, bratu_options(max_steps=30, fold_monitors=["u_mid"]))
    metric = ArclengthMetric(n)
    for point in branch.points:
        if point.special:
            continue
        lin = problem.linearize(point.u, point.p, np.zeros(0))
        J = problem.jacobian_matrix(lin.jacobian_values).toarray()
        Fx = np.column_stack([J, lin.parameter_derivative])
        assert point.det_sign_jacobian == np.sign(np.linalg.det(J))
        assert point.det_sign_augmented == np.sign(np.linalg.det(np.vstack([Fx, metric.row(point.tangent)])))
        m_x = problem.scalar_values_and_gradients(point.u, point.p, np.zeros(0))[1][0]
        assert point.det_sign_monitors["u_mid"] == np.sign(np.linalg.det(np.vstack([Fx, m_x])))
    assert set(branch.det_sign_jacobian) == {-1, 1}


# ---------------------------------------------------------------------------- simple geometry
@pytest.mark.parametrize("direction", [1, -1])
def test_circle_two_folds_and_around(direction):
    problem = scalar_problem(lambda x, p: x ** 2 + p ** 2 - 1)
    branch = continuation(problem, [1.02], 0.0, ContinuationOptions(ds=0.1, ds_max=0.1, max_steps=70),
                          direction=direction)
    folds = branch.folds
    assert len(folds) >= 2
    assert folds[0].p == pytest.approx(direction * 1.0, abs=1e-12)
    assert folds[1].p == pytest.approx(-direction * 1.0, abs=1e-12)
    for fold in folds:
        assert abs(fold.u[0]) < 1e-12 and fold.located
    x = np.array([u[0] for u in branch.u])
    assert x.min() < -0.99 and x[-1] > 0.5  # went around the circle and came back
    assert np.all(np.abs(x ** 2 + branch.p ** 2 - 1) < 1e-10)
    assert branch.p[1] * direction > 0
    assert not branch.branch_points


def test_angle_guard_limits_the_turn_between_tangents():
    radius = 0.1  # ds = ds_max = radius would turn the tangent by 57 degrees per step
    problem = scalar_problem(lambda x, p: x ** 2 + p ** 2 - radius ** 2)
    options = ContinuationOptions(ds=0.1, ds_max=0.1, max_steps=40, max_angle=30.0)
    branch = continuation(problem, [radius], 0.0, options)
    assert branch.statistics["rejected_angle"] >= 1
    metric = ArclengthMetric(1)
    regular = [pt for pt in branch.points if not pt.special]
    angles = [np.degrees(np.arccos(np.clip(metric.dot(a.tangent, b.tangent), -1, 1)))
              for a, b in zip(regular[:-1], regular[1:])]
    assert max(angles) <= 30.0 and len(branch.folds) >= 2


def test_monitor_fold_located():
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    m = ca.Function("m", [x, p], [p - p ** 3])
    problem = scalar_problem(lambda x, p: x - p, monitors={"m": m})
    branch = continuation(problem, [0.0], 0.0, ContinuationOptions(ds=0.05, max_steps=30, fold_monitors=["m"]))
    folds = branch.special_points_of_kind("fold", "m")
    assert len(folds) == 1 and not branch.folds
    fold = folds[0]
    assert fold.p == pytest.approx(1 / np.sqrt(3), abs=1e-12)
    assert fold.monitors["m"] == pytest.approx(2 / (3 * np.sqrt(3)), abs=1e-14)
    signs = branch.det_sign_monitors["m"]
    assert signs[fold.index - 1] == -signs[fold.index + 1]


def test_pitchfork_branch_point_detected():
    problem = scalar_problem(lambda x, p: x ** 3 - p * x)
    branch = continuation(problem, [0.0], -1.0, ContinuationOptions(ds=0.1, max_steps=100, p_max=1.0))
    assert len(branch.branch_points) == 1
    bp = branch.branch_points[0]
    assert bp.located and abs(bp.p) < 1e-9 and abs(bp.u[0]) < 1e-12
    assert not branch.folds
    assert branch.stop_reason is StopReason.PARAMETER_BOUND
    assert branch.p[-1] == pytest.approx(1.0, abs=1e-14) and branch.labels[-1] == "bound:p_max"
    aug = branch.det_sign_augmented
    assert aug[bp.index - 1] == -aug[bp.index + 1]


def test_two_dimensional_branch_point():
    # F = (u1^3 - p u1 + u1 u2^2, u2 - p u1): trivial branch u = 0 loses stability at p = 0
    u, p = ca.SX.sym("u", 2), ca.SX.sym("p")
    residual = ca.vertcat(u[0] ** 3 - p * u[0] + u[0] * u[1] ** 2, u[1] - 0.5 * p * u[0] + 2 * u[1] ** 3)
    problem = Problem(ca.Function("F", [u, p], [residual]))
    branch = continuation(problem, [0.0, 0.0], -0.5, ContinuationOptions(ds=0.07, max_steps=20, p_max=0.6))
    assert len(branch.branch_points) == 1 and abs(branch.branch_points[0].p) < 1e-9


# ---------------------------------------------------------------------------- events and targets
def test_events_and_targets_located_exactly():
    n = 49
    problem = bratu_problem(n, with_event=True)
    options = bratu_options(max_steps=80, p_targets=[1.0, 2.0, 3.0], monitor_targets={"u_mid": [2.0]})
    branch = continuation(problem, np.zeros(n), 0.0, options)
    events = branch.special_points_of_kind("event", "u_mid_half")
    assert len(events) == 1
    event = events[0]
    assert abs(event.monitors["u_mid"] - 0.5) < 1e-10
    assert np.max(np.abs(problem.residual(event.u, event.p))) < 1e-10
    for value in (1.0, 2.0, 3.0):  # on the lower and the upper branch
        hits = branch.special_points_of_kind("target", "p", value)
        assert len(hits) == 2
        for hit in hits:
            assert hit.p == pytest.approx(value, abs=1e-13)
            assert np.max(np.abs(problem.residual(hit.u, hit.p))) < 1e-10
    hits = branch.special_points_of_kind("target", "u_mid", 2.0)
    assert len(hits) == 1 and abs(hits[0].monitors["u_mid"] - 2.0) < 1e-10
    # inserted as points of the branch, in order along the branch
    indices = [sp.index for sp in branch.special_points]
    assert indices == sorted(indices)
    for sp in branch.special_points:
        assert branch.p[sp.index] == sp.p and branch.labels[sp.index] == sp.label
        assert branch.special[sp.index] is sp.special
    assert np.all(np.diff(branch.monitors["u_mid"]) > 0)
    assert branch.stop_reason is StopReason.MAX_STEPS


def test_event_with_theta_and_stop_event():
    x, p, th = ca.SX.sym("x"), ca.SX.sym("p"), ca.SX.sym("theta")
    half = ca.Function("half", [x, p], [x - 0.5])
    problem = Problem(ca.Function("F", [x, p, th], [x - th * p]), events={"half": half}, theta=[2.0])
    branch = continuation(problem, [0.0], 0.0, ContinuationOptions(ds=0.1, max_steps=12))
    (event,) = branch.special_points_of_kind("event", "half")
    assert event.p == pytest.approx(0.25, abs=1e-15) and event.u[0] == pytest.approx(0.5, abs=1e-15)
    assert branch.stop_reason is StopReason.MAX_STEPS
    # theta changed between runs; the branch stops at the event
    branch = continuation(problem, [0.0], 0.0, ContinuationOptions(ds=0.1, max_steps=12, stop_events={"half"}),
                          theta=[3.0])
    assert branch.stop_reason is StopReason.EVENT
    assert branch.p[-1] == pytest.approx(1 / 6, abs=1e-15) and branch.labels[-1] == "event:half"
    assert np.all(branch.p <= 1 / 6 + 1e-15)


# ---------------------------------------------------------------------------- robustness
def test_step_shrinks_and_recovers_with_tiny_newton_limit():
    n = 49
    problem = bratu_problem(n)
    options = bratu_options(ds=0.3, ds_max=0.3, newton=NewtonSettings(max_iter=2), p_targets=[2.0],
                            stop_at_targets=True)
    branch = continuation(problem, np.zeros(n), 0.0, options)
    assert branch.stop_reason is StopReason.TARGET_REACHED
    assert branch.p[-1] == pytest.approx(2.0, abs=1e-13)
    assert branch.statistics["retries"] >= 1 and branch.statistics["rejected_newton"] >= 1
    assert np.all(branch.newton_iterations[1:-1] <= 2)
    assert min(branch.step_size[1:-1]) < 0.3


@pytest.mark.parametrize("kind", ["sqrt", "wall"])
def test_unrecoverable_problem_stops_without_raising(kind):
    if kind == "sqrt":  # solutions end at p = 1; NaN residual beyond
        problem = scalar_problem(lambda x, p: x - ca.sqrt(1 - p))
        u0 = [1.0]
    else:  # NaN residual for p > 0.5 on a regular branch
        problem = scalar_problem(lambda x, p: ca.if_else(p > 0.5, np.nan, x - p))
        u0 = [0.0]
    branch = continuation(problem, u0, 0.0, ContinuationOptions(ds=0.1, max_steps=200, ds_min=1e-6))
    assert branch.stop_reason in (StopReason.STEP_TOO_SMALL, StopReason.SINGULAR)
    assert "ds_min" in branch.stop_message and "residual" in branch.stop_message
    assert len(branch) >= 3
    limit = 1.0 if kind == "sqrt" else 0.5
    assert np.all(branch.p <= limit) and branch.p[-1] > limit - 1e-3


def test_start_failure_and_singular_start_are_reported():
    problem = scalar_problem(lambda x, p: x ** 2 + 1 + 0 * p)  # no real solution
    branch = continuation(problem, [0.3], 0.0, ContinuationOptions(start_max_iter=5))
    assert branch.stop_reason is StopReason.START_FAILED and len(branch) == 0
    circle = scalar_problem(lambda x, p: x ** 2 + p ** 2 - 1)
    branch = continuation(circle, [0.0], 1.0, ContinuationOptions(max_steps=5))  # starts on the fold
    assert branch.stop_reason is StopReason.SINGULAR and "initial_tangent" in branch.stop_message
    branch = continuation(circle, [0.0], 1.0, ContinuationOptions(ds=0.1, max_steps=5, initial_tangent=[1.0, 0.0]))
    assert branch.stop_reason is StopReason.MAX_STEPS and branch.u[1][0] > 0 and branch.p[1] < 1


# ---------------------------------------------------------------------------- adaptation and hooks
def _refine(n_fine):
    def adapt(u, p, tangent, theta):
        n = u.size
        if n == n_fine:
            return None
        x_coarse = np.linspace(0, 1, n + 2)[1:-1]
        x_fine = np.linspace(0, 1, n_fine + 2)[1:-1]
        interp = lambda values: np.interp(x_fine, np.r_[0, x_coarse, 1], np.r_[0, values, 0])
        return bratu_problem(n_fine), interp(u), interp(tangent[:n]) * np.sqrt(n_fine / n), theta
    return adapt


def test_adaptation_changes_the_problem_and_continues():
    n_coarse, n_fine = 31, 63
    options = bratu_options(max_steps=40, adapt_every=5)
    branch = continuation(bratu_problem(n_coarse), np.zeros(n_coarse), 0.0, options, adapt=_refine(n_fine))
    sizes = branch.n_unknowns
    assert sizes[0] == n_coarse and sizes[-1] == n_fine and set(sizes) == {n_coarse, n_fine}
    assert branch.statistics["adaptations"] == 1 and len(branch.problems) == 2
    assert branch.points[-1].problem_index == 1
    _, reference = _bratu_branch(n_fine, max_steps=40)
    assert branch.folds[0].p == pytest.approx(reference.folds[0].p, abs=1e-10)
    assert branch.folds[0].u.size == n_fine
    assert np.all(np.diff(branch.monitors["u_mid"]) > 0)


def test_needs_adaptation_hook_and_callback_stop():
    calls = []

    def needs(u, p, theta):
        calls.append(p)
        return p > 1.0

    branch = continuation(bratu_problem(21), np.zeros(21), 0.0, bratu_options(max_steps=40), adapt=_refine(41),
                          needs_adaptation=needs)
    assert branch.statistics["adaptations"] == 1 and branch.n_unknowns[-1] == 41
    assert len(calls) == 40

    def callback(u, p, theta):
        if p > 2.0:
            raise StopContinuation("enough")
        return {"energy": float(np.sum(u ** 2)), "p_twice": 2 * p}

    branch = continuation(bratu_problem(21), np.zeros(21), 0.0, bratu_options(), point_callback=callback)
    assert branch.stop_reason is StopReason.CALLBACK and branch.stop_message == "enough"
    values = branch.callback_values
    assert np.allclose(values["p_twice"][:-1], 2 * branch.p[:-1]) and np.isnan(values["p_twice"][-1])
    assert branch.p[-1] > 2.0 and np.all(branch.p[:-1] <= 2.0)


def test_to_dataset():
    n = 21
    branch = continuation(bratu_problem(n), np.zeros(n), 0.0,
                          bratu_options(max_steps=30, p_targets=[1.0], fold_monitors=["u_mid"]),
                          point_callback=lambda u, p, th: {"error": 1e-3 * p})
    ds = branch.to_dataset()
    assert ds.sizes["point"] == len(branch)
    for name in ("p", "u_mid", "u_max_py", "det_sign_jacobian", "det_sign_augmented", "det_sign_fold_u_mid",
                 "step_size", "newton_iterations", "special", "error"):
        assert name in ds
    assert np.array_equal(ds["p"].values, branch.p)
    assert ds["special"].values[branch.folds[0].index] == "fold:p"
    assert ds.attrs["stop_reason"] == "max_steps"
    specials = json.loads(ds.attrs["special_points"])
    assert [s["kind"] for s in specials] == [sp.kind for sp in branch.special_points]
    assert json.loads(ds.attrs["statistics"])["steps_accepted"] == 30


def test_natural_continuation_matches_pseudo_arclength():
    n = 49
    problem = bratu_problem(n)
    p_values = np.linspace(0.0, 3.0, 13)
    natural = natural_continuation(problem, np.zeros(n), p_values)
    assert natural.stop_reason is StopReason.TARGET_REACHED and np.array_equal(natural.p, p_values)
    palc = continuation(problem, np.zeros(n), 0.0, bratu_options(max_steps=20, p_targets=[3.0],
                                                                  stop_at_targets=True))
    assert np.allclose(natural.u[-1], palc.u[-1], atol=1e-10)
    assert np.all(natural.det_sign_jacobian == natural.det_sign_jacobian[0])
    beyond = natural_continuation(problem, np.zeros(n), np.linspace(3.0, 3.6, 7))
    assert beyond.stop_reason in (StopReason.STEP_TOO_SMALL, StopReason.SINGULAR)
    assert beyond.p[-1] < P_FOLD


# ---------------------------------------------------------------------------- validation
@pytest.mark.parametrize("options, name", [
    (dict(ds=-0.1), "ds"),
    (dict(ds_min=0.0), "ds_min"),
    (dict(ds=1.0, ds_max=0.5), "ds"),
    (dict(ds_min=1.0, ds_max=0.5, ds=0.7), "ds_min"),
    (dict(ds_growth=0.5), "ds_growth"),
    (dict(ds_shrink=1.5), "ds_shrink"),
    (dict(max_steps=-1), "max_steps"),
    (dict(max_steps=2.5), "max_steps"),
    (dict(p_min=2.0, p_max=1.0), "p_min"),
    (dict(newton={"tol": 0.0}), r"newton\.tol"),
    (dict(newton={"max_iter": 0}), r"newton\.max_iter"),
    (dict(locate={"step_tol": -1.0}), r"locate\.step_tol"),
    (dict(newton={"chord": "yes"}), r"newton\.chord"),
    (dict(newton={"iterations": 3}), "newton"),
    (dict(newton=1e-9), "newton"),
    (dict(start_max_iter=0), "start_max_iter"),
    (dict(max_angle=270.0), "max_angle"),
    (dict(max_step_ratio=-1.0), "max_step_ratio"),
    (dict(u_weights=[1.0, -1.0]), "u_weights"),
    (dict(p_weight=np.inf), "p_weight"),
    (dict(initial_tangent=[0.0, 0.0]), "initial_tangent"),
    (dict(p_targets=[1.0, np.nan]), "p_targets"),
    (dict(monitor_targets={"m": [np.inf]}), "monitor_targets"),
    (dict(permc_spec="AMD"), "permc_spec"),
    (dict(detect_folds="yes"), "detect_folds"),
])
def test_bad_options_raise_value_error_naming_the_option(options, name):
    with pytest.raises(InvalidOptionError, match=rf"ContinuationOptions\.{name}\b"):
        ContinuationOptions(**options)


def test_options_are_immutable_and_replace_revalidates():
    import dataclasses

    options = ContinuationOptions(ds=0.05, stop_events="e", fold_monitors="m")
    assert options.stop_events == frozenset({"e"}) and options.fold_monitors == ("m",)
    with pytest.raises(dataclasses.FrozenInstanceError):
        options.ds = 1.0
    assert options.replace(ds=0.02).ds == 0.02 and options.ds == 0.05
    with pytest.raises(ValueError, match=r"ContinuationOptions\.ds_max"):
        options.replace(ds_max=-1.0)


def test_invalid_inputs_raise_value_error():
    problem = bratu_problem(9, with_event=True)
    with pytest.raises(ValueError, match="u0 must have n=9"):
        continuation(problem, np.zeros(8), 0.0)
    with pytest.raises(ValueError, match="direction"):
        continuation(problem, np.zeros(9), 0.0, direction=0)
    with pytest.raises(ValueError, match="outside"):
        continuation(problem, np.zeros(9), 5.0, ContinuationOptions(p_max=4.0))
    with pytest.raises(ValueError, match="stop_events"):
        continuation(problem, np.zeros(9), 0.0, ContinuationOptions(stop_events={"nope"}))
    with pytest.raises(ValueError, match="fold_monitors"):
        continuation(problem, np.zeros(9), 0.0, ContinuationOptions(fold_monitors=["u_max_py"]))
    with pytest.raises(ValueError, match="initial_tangent"):
        continuation(problem, np.zeros(9), 0.0, ContinuationOptions(initial_tangent=[1.0, 0.0]))
    x, p, th = ca.SX.sym("x", 2), ca.SX.sym("p"), ca.SX.sym("th", 3)
    with pytest.raises(ValueError, match="square"):
        Problem(ca.Function("F", [x, p], [x[0]]))
    with pytest.raises(ValueError, match="reserved"):
        Problem(ca.Function("F", [x, p], [x]), monitors={"p": ca.Function("m", [x, p], [p])})
    with pytest.raises(ValueError, match="scalar"):
        Problem(ca.Function("F", [x, p], [x]), monitors={"m": ca.Function("m", [x, p], [x])})
    with_theta = Problem(ca.Function("F", [x, p, th], [x - th[:2]]))
    with pytest.raises(ValueError, match="theta"):
        continuation(with_theta, np.zeros(2), 0.0)
    with pytest.raises(ValueError, match="theta must have 3"):
        continuation(with_theta, np.zeros(2), 0.0, theta=[1.0])
    with pytest.raises(ValueError, match="casadi.Function"):
        Problem(lambda u, p: u)


# ---------------------------------------------------------------------------- the public contract
def test_public_api_is_importable_and_errors_share_one_base():
    import continuation as engine
    import continuation.linalg as linalg

    for name in engine.__all__:
        assert getattr(engine, name) is not None, name
    assert linalg.SingularMatrixError is engine.SingularMatrixError  # the old import path still works
    assert issubclass(engine.SingularMatrixError, (engine.DroploonError, RuntimeError))
    for error in (engine.InvalidOptionError, engine.InvalidInputError):
        assert issubclass(error, engine.DroploonError) and issubclass(error, ValueError)
    with pytest.raises(engine.DroploonError):
        engine.superlu_factorize(sparse.csc_matrix(np.zeros((2, 2))))
    with pytest.raises(engine.InvalidInputError, match="u0 must have n=9"):
        continuation(bratu_problem(9), np.zeros(8), 0.0)


def test_special_points_are_typed_on_bratu():
    from continuation import SpecialKind, SpecialLabel

    n = 49
    problem = bratu_problem(n, with_event=True)
    options = bratu_options(max_steps=80, p_targets=[1.0], monitor_targets={"u_mid": [2.0]})
    branch = continuation(problem, np.zeros(n), 0.0, options)
    (fold,) = branch.folds
    label = fold.special
    assert isinstance(label, SpecialLabel) and label.kind is SpecialKind.FOLD and label.name == "p"
    assert label.value is None and label.located and label.label == "fold:p" and str(label) == "fold:p"
    assert label.p == fold.p and 0.0 < label.arclength <= 0.3 and label.residual_norm < 1e-10
    point = branch.points[fold.index]
    assert point.special is label and point.label == "fold:p"
    assert point.is_special(SpecialKind.FOLD, "p") and point.is_special("fold") and not point.is_special(SpecialKind.EVENT)
    targets = branch.special_points_of_kind(SpecialKind.TARGET, "p")
    assert [t.value for t in targets] == [1.0, 1.0] and {t.label for t in targets} == {"target:p=1"}
    (monitor_target,) = branch.special_points_of_kind(SpecialKind.TARGET, "u_mid", 2.0)
    assert monitor_target.special.label == "target:u_mid=2" and monitor_target.value == 2.0
    (event,) = branch.special_points_of_kind(SpecialKind.EVENT)
    assert event.name == "u_mid_half" and event.value is None and event.label == "event:u_mid_half"
    regular = [pt for pt in branch.points if pt.special is None]
    assert regular and all(pt.label == "" and not pt.is_special() for pt in regular)
    assert len(regular) + len(branch.special_points) == len(branch)
    assert branch.labels == [pt.label for pt in branch.points]
    with pytest.raises(Exception):  # frozen
        label.name = "q"  # type: ignore[misc]
    summary = fold.summary()
    assert summary["kind"] == "fold" and summary["label"] == "fold:p" and json.dumps(summary)


@pytest.mark.parametrize("direction", [1, -1])
def test_special_points_are_typed_on_the_circle(direction):
    from continuation import SpecialKind

    problem = scalar_problem(lambda x, p: x ** 2 + p ** 2 - 1)
    options = ContinuationOptions(ds=0.1, ds_max=0.1, max_steps=70, p_max=0.95 if direction > 0 else 2.0)
    branch = continuation(problem, [1.02], 0.0, options, direction=direction)
    kinds = [(sp.kind, sp.name) for sp in branch.special_points]
    if direction > 0:  # p_max = 0.95 before the fold at p = 1
        assert kinds == [(SpecialKind.BOUND, "p_max")] and branch.special_points[0].value == 0.95
        assert branch.points[-1].label == "bound:p_max" and branch.stop_reason is StopReason.PARAMETER_BOUND
    else:
        assert kinds[:2] == [(SpecialKind.FOLD, "p"), (SpecialKind.FOLD, "p")]
        assert [round(sp.p, 12) for sp in branch.folds[:2]] == [-1.0, 1.0]
        assert all(sp.special.kind == "fold" for sp in branch.folds)  # a str enum


def _same_points(a, b):
    assert len(a) == len(b)
    for x, y in zip(a, b):
        assert x.label == y.label and x.special == y.special
        assert x.p == y.p and np.array_equal(x.u, y.u) and np.array_equal(x.tangent, y.tangent)
        assert x.monitors == y.monitors and x.callback_values == y.callback_values
        assert x.step_size == y.step_size and x.problem_index == y.problem_index


def test_steps_yields_the_points_of_continuation():
    from continuation import ContinuationRun, steps

    n_coarse, n_fine = 31, 63
    options = bratu_options(max_steps=40, adapt_every=5, p_targets=[2.0], monitor_targets={"u_mid": [1.5]})
    hooks = dict(adapt=_refine(n_fine), point_callback=lambda u, p, th: {"p2": 2 * p})
    branch = continuation(bratu_problem(n_coarse), np.zeros(n_coarse), 0.0, options, **hooks)
    run = steps(bratu_problem(n_coarse), np.zeros(n_coarse), 0.0, options, **hooks)
    assert isinstance(run, ContinuationRun) and not run.finished and len(run.branch) == 0  # lazy
    points = []
    for point in run:
        assert run.branch.points[len(points)] is point  # every yielded point is final, in order
        points.append(point)
    assert run.finished and run.branch.stop_reason is branch.stop_reason is StopReason.MAX_STEPS
    assert points == run.branch.points
    assert run.branch.statistics == branch.statistics and branch.statistics["adaptations"] == 1
    _same_points(points, branch.points)
    assert [sp.label for sp in run.branch.special_points] == [sp.label for sp in branch.special_points]
    assert {"fold:p", "target:p=2", "target:u_mid=1.5"} <= set(branch.labels)


def test_steps_can_stop_early_and_runs_to_the_stop_point():
    from continuation import SpecialKind, steps

    n = 21
    received = []
    with steps(bratu_problem(n), np.zeros(n), 0.0, bratu_options()) as run:
        for point in run:
            received.append(point)
            if point.is_special(SpecialKind.FOLD):
                break
    assert run.branch.stop_reason is StopReason.CALLBACK and "closed by the caller" in run.branch.stop_message
    assert run.branch.points == received and received[-1].is_special(SpecialKind.FOLD)
    assert [sp.index for sp in run.branch.special_points] == [len(received) - 1] and run.branch.timing["total"] > 0
    assert list(run) == []  # a closed run yields nothing more
    unstarted = steps(bratu_problem(n), np.zeros(n), 0.0, bratu_options())
    unstarted.close()
    assert unstarted.branch.stop_reason is StopReason.CALLBACK and len(unstarted.branch) == 0
    # a stop event is the last point yielded
    x, p = ca.SX.sym("x"), ca.SX.sym("p")
    problem = Problem(ca.Function("F", [x, p], [x - 2 * p]), events={"half": ca.Function("h", [x, p], [x - 0.5])})
    run = steps(problem, [0.0], 0.0, ContinuationOptions(ds=0.1, max_steps=12, stop_events={"half"}))
    points = list(run)
    assert points[-1].label == "event:half" and run.branch.stop_reason is StopReason.EVENT
    assert points == run.branch.points


def test_natural_steps_yields_the_points_of_natural_continuation():
    from continuation import natural_steps

    n = 49
    problem = bratu_problem(n)
    p_values = np.linspace(0.0, 3.0, 7)
    branch = natural_continuation(problem, np.zeros(n), p_values)
    run = natural_steps(problem, np.zeros(n), p_values)
    assert not run.finished
    points = list(run)
    assert run.branch.stop_reason is StopReason.TARGET_REACHED and points == run.branch.points
    _same_points(points, branch.points)

    def stop_late(u, p, theta):
        if p > 1.2:
            raise StopContinuation("late")
        return None

    run = natural_steps(problem, np.zeros(n), p_values, point_callback=stop_late)
    points = list(run)
    assert run.branch.stop_reason is StopReason.CALLBACK and points == run.branch.points and points[-1].p > 1.2


def test_hooks_are_arguments_not_options():
    from continuation import InvalidOptionError

    n = 21
    problem = bratu_problem(n)
    for name in ("point_callback", "adapt", "needs_adaptation", "verbose", "newton_tol", "chord"):
        with pytest.raises(TypeError, match=name):
            ContinuationOptions(**{name: None})
    with pytest.raises(InvalidOptionError, match="point_callback must be callable"):
        continuation(problem, np.zeros(n), 0.0, point_callback=3)
    with pytest.raises(InvalidOptionError, match=r"adapt must be given when ContinuationOptions\.adapt_every"):
        continuation(problem, np.zeros(n), 0.0, ContinuationOptions(adapt_every=3))
    with pytest.raises(InvalidOptionError, match="adapt must be given"):
        continuation(problem, np.zeros(n), 0.0, needs_adaptation=lambda u, p, th: False)
    with pytest.raises(InvalidOptionError, match="adapt must be callable"):
        continuation(problem, np.zeros(n), 0.0, adapt="refine")
    calls = []
    branch = continuation(problem, np.zeros(n), 0.0, bratu_options(max_steps=5),
                          point_callback=lambda u, p, th: calls.append(p) or {"p": p})
    assert calls == list(branch.p) and np.array_equal(branch.callback_values["p"], branch.p)


def test_nested_newton_settings_validate_and_are_used():
    from continuation import InvalidOptionError, LocateSettings

    assert ContinuationOptions().newton == NewtonSettings() == NewtonSettings(1e-10, 1e-8, 10, True)
    assert ContinuationOptions().locate == LocateSettings() == LocateSettings(1e-10, 1e-8, 25, False)
    assert ContinuationOptions(newton={"tol": 1e-9}).newton == NewtonSettings(tol=1e-9)  # changes from the default
    assert ContinuationOptions(locate={"step_tol": 1e-9}).locate == LocateSettings(step_tol=1e-9)
    assert NewtonSettings().replace(max_iter=3).max_iter == 3
    for build, message in ((lambda: NewtonSettings(tol=0.0), r"NewtonSettings\.tol must be a positive"),
                           (lambda: NewtonSettings(max_iter=1.5), r"NewtonSettings\.max_iter must be an integer"),
                           (lambda: LocateSettings(step_tol=np.nan), r"LocateSettings\.step_tol"),
                           (lambda: NewtonSettings(chord=1), r"NewtonSettings\.chord must be a bool"),
                           (lambda: NewtonSettings().replace(tol=-1.0), r"NewtonSettings\.tol")):
        with pytest.raises(InvalidOptionError, match=message):
            build()
    # options.locate drives the augmented Newton: one iteration cannot locate the fold, which
    # then falls back to bisection on the arclength
    n = 21
    problem = bratu_problem(n)
    exact = continuation(problem, np.zeros(n), 0.0, bratu_options(max_steps=25)).folds[0]
    assert "augmented Newton" in exact.message and exact.newton_iterations > 1
    fallback = continuation(problem, np.zeros(n), 0.0, bratu_options(max_steps=25, locate={"max_iter": 1})).folds[0]
    assert "augmented Newton failed" in fallback.message and "bisection" in fallback.message
    assert fallback.p == pytest.approx(exact.p, abs=1e-8)


def test_progress_is_logged_not_printed(caplog, capsys):
    import logging

    n = 21
    with caplog.at_level(logging.DEBUG, logger="continuation"):
        branch = continuation(bratu_problem(n), np.zeros(n), 0.0, bratu_options(max_steps=25))
    assert capsys.readouterr().out == ""
    records = [r for r in caplog.records if r.name == "continuation.palc"]
    steps_logged = [r for r in records if r.levelno == logging.DEBUG and r.getMessage().startswith("step")]
    assert len(steps_logged) == branch.statistics["steps_accepted"] == 25
    specials = [r.getMessage() for r in records if r.levelno == logging.INFO and "special point" in r.getMessage()]
    assert specials == [f"special point fold:p at p={branch.folds[0].p:.10g} ({branch.folds[0].message})"]
    assert records[-1].levelno == logging.INFO and "max_steps" in records[-1].getMessage()
    caplog.clear()
    with caplog.at_level(logging.INFO, logger="continuation"):
        continuation(bratu_problem(n), np.zeros(n), 0.0, bratu_options(max_steps=25))
    assert not [r for r in caplog.records if r.levelno < logging.INFO]


def test_factorisation_protocol_with_a_custom_linear_solver():
    from continuation import Factorization, TransposableFactorization

    class Dense:  # a Factorization without solve_transposed: the engine uses SuperLU for M^T
        def __init__(self, matrix):
            self.matrix = matrix

        def solve(self, rhs):
            return np.linalg.solve(self.matrix, rhs)

        def determinant_sign(self):
            return int(np.sign(np.linalg.det(self.matrix)))

    n = 21
    reference = bratu_problem(n)
    rows, colind = reference.jacobian_pattern
    made = []

    def dense_solver(jacobian_values, border_columns, border_rows, corner):
        J = sparse.csc_matrix((jacobian_values, rows, colind), shape=(n, n)).toarray()
        if border_columns is None:
            made.append(Dense(J))
        else:
            made.append(Dense(np.block([[J, border_columns], [border_rows, corner]])))
        return made[-1]

    custom = Problem(reference.residual_function, monitors=reference.differentiable_monitors, linear_solver=dense_solver)
    options = bratu_options(max_steps=25)
    fold = continuation(custom, np.zeros(n), 0.0, options).folds[0]
    assert made and isinstance(made[0], Factorization) and not isinstance(made[0], TransposableFactorization)
    assert fold.p == pytest.approx(continuation(reference, np.zeros(n), 0.0, options).folds[0].p, abs=1e-11)


# ---------------------------------------------------------------------------- rejected special points
def test_a_special_point_the_polish_hook_rejects_is_dropped_and_the_step_retried_on_a_finer_problem():
    """RejectSpecialPoint: the engine drops the point, adapts at the step's start and retries."""
    from continuation import RejectSpecialPoint

    adapted, polished = [], []

    def adapt(u, p, tangent, theta):
        adapted.append((u.size, p))
        refined = _refine(41)(u, p, tangent, theta)
        return None if refined is None else (bratu_problem(41, with_event=True), *refined[1:])

    def polish(point):
        if point.special.name == "u_mid_half":
            polished.append(point.u.size)
            if point.u.size == 21:  # "not confirmed on the coarse problem"
                raise RejectSpecialPoint("not confirmed on 21 points")

    options = bratu_options(max_steps=60)
    branch = continuation(bratu_problem(21, with_event=True), np.zeros(21), 0.0, options, adapt=adapt, polish=polish)
    events = [pt for pt in branch.points if pt.special is not None and pt.special.name == "u_mid_half"]
    assert polished == [21, 41]  # rejected once on the coarse problem, kept on the refined one
    assert len(events) == 1 and events[0].u.size == 41
    assert branch.statistics["rejected_special"] == 1 and len(adapted) == 1
    assert adapted[0][1] < events[0].p  # refined at the start of the step that had crossed the event
    reference = continuation(bratu_problem(41, with_event=True), np.zeros(41), 0.0, options)
    (expected,) = [pt for pt in reference.points if pt.special is not None and pt.special.name == "u_mid_half"]
    assert events[0].p == pytest.approx(expected.p, abs=1e-9)
    upto = next(i for i, pt in enumerate(branch.points) if pt is events[0])
    assert np.all(np.diff([pt.p for pt in branch.points[:upto + 1]]) > 0)  # no point of the dropped step left


def test_a_special_point_rejected_again_and_again_ends_the_branch_with_the_reason():
    from continuation import RejectSpecialPoint
    from continuation.results import MAX_REJECTIONS

    def polish(point):
        if point.special.name == "u_mid_half":
            raise RejectSpecialPoint("never confirmed")

    branch = continuation(bratu_problem(21, with_event=True), np.zeros(21), 0.0, bratu_options(max_steps=60),
                          adapt=lambda u, p, tangent, theta: None, polish=polish)
    assert branch.stop_reason is StopReason.CALLBACK and "never confirmed" in branch.stop_message
    assert branch.statistics["rejected_special"] == MAX_REJECTIONS + 1
    assert not any(pt.special is not None and pt.special.name == "u_mid_half" for pt in branch.points)


def test_callable_arclength_weights_follow_the_problem_through_an_adaptation():
    seen = []

    def weights(problem):
        seen.append(problem.n)
        return np.full(problem.n, 1.0 / problem.n)

    options = bratu_options(max_steps=40, adapt_every=5, u_weights=weights)
    branch = continuation(bratu_problem(31), np.zeros(31), 0.0, options, adapt=_refine(63))
    assert seen[0] == 31 and 63 in seen
    # the same weights as the default 1/n: the same branch
    default = continuation(bratu_problem(31), np.zeros(31), 0.0, bratu_options(max_steps=40, adapt_every=5),
                           adapt=_refine(63))
    assert np.allclose(branch.p, default.p, rtol=0, atol=1e-13)
    with pytest.raises(ValueError, match="positive"):
        continuation(bratu_problem(31), np.zeros(31), 0.0,
                     bratu_options(max_steps=5, u_weights=lambda problem: -np.ones(problem.n)))


def test_the_rounding_floor_rule_of_the_corrector():
    """At |F| within 1e3 tol: a negligible update, or a fresh Newton step that stopped shrinking."""
    from continuation.newton import _at_rounding_floor

    tol = step_tol = 1e-9
    assert _at_rounding_floor(1e-8, 1e-12, tol, step_tol)  # negligible update
    assert not _at_rounding_floor(1e-8, 2e-11, tol, step_tol)  # an update of noise size alone is not enough
    assert _at_rounding_floor(1e-8, 2e-11, tol, step_tol, stalled=True)  # ... unless a fresh step stalled there
    assert not _at_rounding_floor(1e-8, 1e-8, tol, step_tol, stalled=True)  # not while the update exceeds step_tol
    assert not _at_rounding_floor(1e-5, 1e-12, tol, step_tol, stalled=True)  # never far above tol
