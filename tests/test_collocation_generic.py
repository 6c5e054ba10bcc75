"""The generic collocation layer (continuation.collocation) on textbook BVPs of its own.

It knows nothing about droploons: these tests declare small models with exact solutions
(a linear oscillator, the Dirichlet eigenvalue problem y'' + lambda y = 0, an index-1 DAE with
a reference function and an integral) and check exactness, the order of convergence of
Gauss-Legendre (2d) and Radau (2d - 1) collocation, static condensation against SuperLU,
named parameters and the error messages of ill-posed declarations.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from continuation.collocation import BVPModel, CompiledBVP, compiled_bvp, evaluate_states, newton, prolongate, uniform_mesh


class Grid:
    """A compiled BVP bound to a mesh (what the interpolation helpers take)."""

    def __init__(self, bvp: CompiledBVP, nodes: np.ndarray):
        self.bvp, self.nodes = bvp, nodes


def oscillator(length: float = np.pi / 2) -> BVPModel:
    """y'' = -k^2 y, y(0) = 0, y(L) = sin(k L): exact solution y = sin(k s); parameter k."""
    return BVPModel(
        name="oscillator",
        states=("y", "dy"), algebraic=(), globals=(), parameters=("k",),
        length=lambda p: length,
        dynamics=lambda v: ({"y": v.state("dy"), "dy": -v.param("k") ** 2 * v.state("y")}, []),
        left=lambda e: [e.at_left("y")],
        right=lambda e: [e.at_right("y") - ca.sin(e.param("k") * length)],
        equations=lambda e: [],
        integrals={"area": lambda v: v.state("y")},
        observables={"slope_at_left": lambda e: e.at_left("dy"), "area": lambda e: e.integral("area")},
    )


def eigenproblem() -> BVPModel:
    """y'' + lambda y = 0 on [0, 1], y(0) = y(1) = 0, y'(0) = 1: lambda = pi^2 (a global unknown)."""
    return BVPModel(
        name="dirichlet eigenvalue",
        states=("y", "dy"), algebraic=(), globals=("eigenvalue",), parameters=(),
        length=lambda p: 1.0,
        dynamics=lambda v: ({"y": v.state("dy"), "dy": -v.glob("eigenvalue") * v.state("y")}, []),
        left=lambda e: [e.at_left("y"), e.at_left("dy") - 1.0],
        right=lambda e: [e.at_right("y")],
        equations=lambda e: [],
        observables={"eigenvalue": lambda e: e.glob("eigenvalue")},
        extrema={"peak": ("max", lambda v: v.state("y"))},
        diagnostics={"peak": lambda e: e.extremum("peak")},
    )


def dae_with_reference() -> BVPModel:
    """x' = y with the algebraic equation y = a cos(s), x(0) = 0: x = a sin s, stored as x - sin s."""
    return BVPModel(
        name="index-1 DAE",
        states=("x",), algebraic=("y",), globals=(), parameters=("a",),
        length=lambda p: 2.0,
        reference=lambda s, p: {"x": (ca.sin(s), ca.cos(s))},
        dynamics=lambda v: ({"x": v.algebraic("y")}, [v.algebraic("y") - v.param("a") * ca.cos(v.s)]),
        left=lambda e: [e.at_left("x", deviation=True)],
        right=lambda e: [],
        equations=lambda e: [],
        integrals={"mean": ((0.5,), lambda v: v.state("x"))},
        observables={"x_end": lambda e: e.at_right("x"), "mean": lambda e: e.integral("mean")},
    )


OSCILLATOR, EIGENPROBLEM, DAE = oscillator(), eigenproblem(), dae_with_reference()


def solve(model: BVPModel, intervals: int, degree: int = 3, kind: str = "legendre", values=None,
          linear_solver: bool = True, w0=None):
    bvp = compiled_bvp(model, intervals, degree, kind)
    nodes = uniform_mesh(intervals)
    theta = bvp.theta(nodes, values or {})
    guess = np.zeros(bvp.size) if w0 is None else w0
    if "eigenvalue" in model.globals:  # y = s (1 - s): a zero guess makes dF/d(eigenvalue) vanish
        t = nodes[:-1, None] + np.diff(nodes)[:, None] * bvp.scheme.nodes[None, :]
        z = np.stack([t * (1 - t), 1 - 2 * t], axis=1)
        guess = bvp.layout.pack(z, np.zeros((intervals, 0, degree)), np.array([0.0, -1.0]), [9.0])
    result = newton(bvp.evaluator, guess, theta, tol=1e-13,
                    linear_solver=bvp.condensed_solver if linear_solver else None)
    assert result.converged, result.message
    return bvp, nodes, theta, result.w


def test_oscillator_end_slope_converges_at_order_2d_for_gauss_legendre():
    errors = []
    for n in (2, 4, 8):
        bvp, _, theta, w = solve(OSCILLATOR, n, degree=2, values={"k": 1.0})
        errors.append(abs(bvp.output_values(w, theta)["slope_at_left"] - 1.0))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 3.6), orders  # nominal order 2d = 4


def test_radau_converges_at_order_2d_minus_1():
    errors = []
    for n in (4, 8, 16):
        bvp, _, theta, w = solve(OSCILLATOR, n, degree=2, kind="radau", values={"k": 1.0})
        errors.append(abs(bvp.output_values(w, theta)["slope_at_left"] - 1.0))
    orders = np.log2(np.array(errors[:-1]) / np.array(errors[1:]))
    assert np.all(orders > 2.6) and np.all(orders < 3.6), orders  # nominal 2d - 1 = 3


def test_integral_is_a_high_order_quadrature_of_the_solution():
    bvp, _, theta, w = solve(OSCILLATOR, 8, degree=4, values={"k": 1.0})
    assert abs(bvp.output_values(w, theta)["area"] - 1.0) < 1e-12  # integral of sin over [0, pi/2]


def test_parameters_change_without_rebuilding():
    first = solve(OSCILLATOR, 8, degree=4, values={"k": 1.0})[0]
    bvp, _, theta, w = solve(OSCILLATOR, 8, degree=4, values={"k": 1.5})
    assert bvp is first  # one compilation per (model, N, degree, scheme)
    exact_slope = 1.5  # y = sin(1.5 s)
    assert abs(bvp.output_values(w, theta)["slope_at_left"] - exact_slope) < 1e-8


def test_global_unknown_eigenvalue_is_pi_squared():
    bvp, _, theta, w = solve(EIGENPROBLEM, 8, degree=4)
    out = bvp.output_values(w, theta)
    assert abs(out["eigenvalue"] - np.pi ** 2) < 1e-9
    # y = sin(pi s)/pi: its maximum over the collocation points lies just below the true one
    assert 1.0 / np.pi - 1e-3 < out["peak"] <= 1.0 / np.pi + 1e-12


def test_reference_function_is_reproduced_exactly_and_algebraic_unknowns_converge():
    bvp, nodes, theta, w = solve(DAE, 4, degree=3, values={"a": 1.0})
    # a = 1: the solution is the reference itself, every unknown deviation vanishes
    z, end = bvp.layout.states(w)
    assert np.max(np.abs(z)) < 1e-15 and np.max(np.abs(end)) < 1e-15
    bvp, nodes, theta, w = solve(DAE, 8, degree=3, values={"a": 1.5})
    out = bvp.output_values(w, theta)
    assert abs(out["x_end"] - 1.5 * np.sin(2.0)) < 1e-10
    assert abs(out["mean"] - 0.5 * 1.5 * (1.0 - np.cos(2.0))) < 1e-8  # stage values: order d + 1
    x = evaluate_states(Grid(bvp, nodes), w, np.linspace(0, 1, 7))[0] + np.sin(2.0 * np.linspace(0, 1, 7))
    assert np.max(np.abs(x - 1.5 * np.sin(2.0 * np.linspace(0, 1, 7)))) < 1e-6  # between nodes: order d + 1


def test_condensation_and_superlu_give_the_same_solution():
    a = solve(EIGENPROBLEM, 12, degree=3, linear_solver=True)
    b = solve(EIGENPROBLEM, 12, degree=3, linear_solver=False)
    assert a[0].condensed_solver is not None
    assert np.max(np.abs(a[3] - b[3])) < 1e-12


def test_prolongation_to_the_halved_mesh_is_exact_for_the_polynomials():
    bvp, nodes, theta, w = solve(OSCILLATOR, 4, degree=3, values={"k": 1.0})
    fine = compiled_bvp(OSCILLATOR, 8, 3, "legendre")
    fine_nodes = uniform_mesh(8)
    w_fine = prolongate(Grid(bvp, nodes), w, Grid(fine, fine_nodes))
    t = np.linspace(0, 1, 13)
    coarse_values = evaluate_states(Grid(bvp, nodes), w, t)
    fine_values = evaluate_states(Grid(fine, fine_nodes), w_fine, t)
    assert np.max(np.abs(coarse_values - fine_values)) < 1e-14


def test_declarations_that_do_not_close_the_system_are_refused_by_name():
    model = BVPModel(
        name="missing condition", states=("y", "dy"), algebraic=(), globals=(), parameters=(),
        length=lambda p: 1.0,
        dynamics=lambda v: ({"y": v.state("dy"), "dy": -v.state("y")}, []),
        left=lambda e: [e.at_left("y")], right=lambda e: [], equations=lambda e: [])
    with pytest.raises(ValueError, match="do not close the system"):
        CompiledBVP(model, 4, 2, "legendre")
    incomplete = BVPModel(
        name="missing rate", states=("y", "dy"), algebraic=(), globals=(), parameters=(),
        length=lambda p: 1.0, dynamics=lambda v: ({"y": v.state("dy")}, []),
        left=lambda e: [e.at_left("y")], right=lambda e: [e.at_right("y")], equations=lambda e: [])
    with pytest.raises(ValueError, match="d/ds of every state"):
        CompiledBVP(incomplete, 4, 2, "legendre")
    with pytest.raises(KeyError, match="no state named 'v'"):
        incomplete.state_index("v")
    with pytest.raises(ValueError, match="duplicate states"):
        BVPModel(name="dup", states=("y", "y"), algebraic=(), globals=(), parameters=(), length=lambda p: 1.0,
                 dynamics=lambda v: ({}, []), left=lambda e: [], right=lambda e: [], equations=lambda e: [])


@pytest.mark.parametrize("model,values,intervals", [(OSCILLATOR, {"k": 1.0}, 5), (EIGENPROBLEM, {}, 7), (DAE, {"a": 1.3}, 6)],
                         ids=["oscillator", "eigenproblem", "dae"])
def test_block_evaluator_matches_the_expanded_graph(model, values, intervals):
    """The kernels mapped over the intervals give the expanded graph's F and J (same pattern) to rounding."""
    from continuation.collocation.kernel import BlockEvaluator, kernel

    bvp = compiled_bvp(model, intervals, 3, "legendre")
    theta = bvp.theta(np.sort(np.r_[0.0, np.random.default_rng(1).uniform(0, 1, intervals - 1), 1.0]), values)
    w = np.random.default_rng(2).normal(size=bvp.size)
    F0, J0 = bvp.evaluator(w, theta)
    evaluator = BlockEvaluator(kernel(model, 3, "legendre"), intervals)
    F, J = evaluator(w, theta)
    assert np.array_equal(J.indptr, J0.indptr) and np.array_equal(J.indices, J0.indices)
    assert np.max(np.abs(F - F0)) <= 1e-14 * (1 + np.max(np.abs(F0)))
    assert np.max(np.abs(J.data - J0.data)) <= 1e-14 * (1 + np.max(np.abs(J0.data)))


def test_bracketed_root_finds_roots_to_the_requested_tolerance():
    from shells.profile import bracketed_root

    assert abs(bracketed_root(lambda x: x ** 3 - 2.0, 0.0, 2.0) - 2.0 ** (1 / 3)) < 4e-16
    assert abs(bracketed_root(lambda x: np.tanh(50.0 * (x - 0.3)), 0.0, 1.0) - 0.3) < 4e-16  # steep: bisection steps
    assert abs(bracketed_root(lambda x: np.exp(x) - 1e-3, -20.0, 5.0) - np.log(1e-3)) < 1e-14


@pytest.mark.parametrize("kind,degree", [("legendre", 1), ("legendre", 2), ("legendre", 3), ("radau", 2)])
def test_the_declared_order_of_a_scheme_is_the_observed_one(kind, degree):
    """scheme(d, kind).order (documents and calibrates the error estimates) against measured convergence:
    the eigenvalue (a global unknown) for Gauss-Legendre, the end slope of the oscillator for Radau
    (the oscillator's slope is superconvergent under Gauss-Legendre, the eigenproblem does not
    converge from zero under Radau)."""
    from continuation.collocation import scheme

    errors = []
    for n in (4, 8):
        if kind == "legendre":
            bvp, _, theta, w = solve(EIGENPROBLEM, n, degree=degree, kind=kind)
            errors.append(abs(bvp.output_values(w, theta)["eigenvalue"] - np.pi ** 2))
        else:
            bvp, _, theta, w = solve(OSCILLATOR, n, degree=degree, kind=kind, values={"k": 1.0})
            errors.append(abs(bvp.output_values(w, theta)["slope_at_left"] - 1.0))
    observed = np.log2(errors[0] / errors[1])
    assert abs(observed - scheme(degree, kind).order) < 0.5, (observed, scheme(degree, kind).order)


@pytest.mark.parametrize("degree", [1, 3, 4, 6])
def test_lagrange_basis_interpolates_polynomials_and_keeps_the_rounding_of_the_product(degree):
    """The broadcast Lagrange basis: l_j(x_k) = delta_jk, polynomials of degree <= d reproduced, and
    the same bits as the product taken term by term (the loop it replaced)."""
    from continuation.collocation.scheme import _lagrange_basis, scheme

    sch = scheme(degree, "legendre")
    for nodes in (tuple(sch.nodes), tuple(sch.tau)):
        points = np.asarray(nodes)
        x = np.random.default_rng(degree).uniform(0.0, 1.0, 37)
        basis = _lagrange_basis(nodes, x)
        np.testing.assert_allclose(_lagrange_basis(nodes, points), np.eye(len(points)), atol=1e-13)
        for power in range(len(points)):
            np.testing.assert_allclose(basis @ points ** power, x ** power, atol=1e-12)
        looped = np.ones((len(x), len(points)))
        for j in range(len(points)):
            for m in range(len(points)):
                if m != j:
                    looped[:, j] *= (x - points[m]) / (points[j] - points[m])
        assert np.array_equal(basis, looped)

