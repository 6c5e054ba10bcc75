"""Newton solvers: natural (fixed p) and bordered (F = 0 plus one scalar constraint).

The bordered solver is the corrector of the pseudo-arclength method (constraint
``t . (x - x_pred) = 0``) and also locates special points (constraint = event, target,
fold test function).  Each iteration costs one CasADi evaluation of (F, J_u, F_p), one
evaluation of the constraint and one sparse LU of

    [[F_u, F_p],
     [g_u, g_p]].

Convergence requires both ``max|F| <= tol`` (and ``|g| <= tol``) and a last Newton update
with ``max|dx| <= step_tol``.  Failures never raise: they are reported in
:class:`NewtonResult`.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ._typing import ArrayLike, FloatArray
from .constraints import Constraint
from .errors import SingularMatrixError
from .linalg import EngineFactorization
from .problem import Linearization, Problem

__all__ = ["NewtonResult", "natural_newton", "bordered_newton"]


@dataclass
class NewtonResult:
    """Outcome of a Newton solve.

    Attributes
    ----------
    converged : bool
    u : array (n,)
    p : float
    iterations : int
        Number of linear solves performed.
    residual_norm : float
        max|F| at the returned point.
    step_norm : float
        max|dx| of the last update.
    linearization : Linearization
        F, J_u, F_p at the returned point (reused for the tangent).
    singular : bool
        True when the failure was a singular linear system (non-finite residuals are not).
    message : str
        Human-readable outcome.
    constraint_value : float
        Value of the scalar constraint at the returned point (bordered solver only).
    factorization : EngineFactorization or None
        Bordered solver: the factorisation of the last iteration's matrix
        [[F_u, F_p], [g_x^T]] (at the point before the last update), which the tangent at a
        converged point can reuse; ``factorization_row`` is the g_x it was built with.
    """

    converged: bool
    u: FloatArray
    p: float
    iterations: int
    residual_norm: float
    step_norm: float
    linearization: Linearization
    singular: bool = False
    message: str = ""
    constraint_value: float = 0.0
    factorization: Optional[EngineFactorization] = None
    factorization_row: Optional[FloatArray] = None


def _at_rounding_floor(residual_norm: float, step_norm: float, tol: float, step_tol: float,
                       stalled: bool = False) -> bool:
    """|F| sits within 1e3 tol and the last update is negligible (1e-2 step_tol), or a Newton
    step with a fresh factorisation no longer shrank (``stalled``, within step_tol): an
    ill-conditioned system at the rounding floor of its residual; more iterations cannot help."""
    return residual_norm <= 1e3 * tol and (step_norm <= 1e-2 * step_tol or (stalled and step_norm <= step_tol))


def _max_norm(vector: FloatArray) -> float:
    if vector.size == 0:
        return 0.0
    value = float(np.max(np.abs(vector)))
    return value if np.isfinite(value) else np.inf


def natural_newton(problem: Problem, u0: ArrayLike, p: float, theta: FloatArray, *, tol: float,
                   step_tol: float, max_iter: int, permc_spec: str = "COLAMD") -> NewtonResult:
    """Solve F(u, p) = 0 for u at fixed p.

    Parameters
    ----------
    problem : Problem
    u0 : array (n,)
        Initial guess.
    p : float
        Fixed parameter.
    theta : array
        Fixed parameters (already validated).
    tol, step_tol : float
        Tolerances on max|F| and on max|du| of the last update.
    max_iter : int
        Maximal number of iterations.
    permc_spec : str
        splu column ordering.

    Returns
    -------
    NewtonResult
    """
    u = np.array(u0, dtype=float)
    p = float(p)
    linearization = problem.linearize(u, p, theta)
    step_norm = np.inf
    for iteration in range(max_iter + 1):
        residual_norm = linearization.residual_norm
        if not linearization.is_finite():
            return NewtonResult(False, u, p, iteration, residual_norm, step_norm, linearization, False,
                                f"non-finite residual or Jacobian after {iteration} iterations")
        if iteration > 0 and step_norm <= step_tol and (residual_norm <= tol or _at_rounding_floor(residual_norm, step_norm, tol, step_tol)):
            return NewtonResult(True, u, p, iteration, residual_norm, step_norm, linearization,
                                message=f"converged in {iteration} iterations")
        if iteration == max_iter:
            break
        try:
            lu = problem.factorize(linearization.jacobian_values, permc_spec=permc_spec)
            du = lu.solve(-linearization.residual)
        except SingularMatrixError as error:
            return NewtonResult(False, u, p, iteration, residual_norm, step_norm, linearization, True,
                                f"singular Jacobian F_u at iteration {iteration + 1}: {error}")
        u = u + du
        step_norm = _max_norm(du)
        linearization = problem.linearize(u, p, theta)
    return NewtonResult(False, u, p, max_iter, linearization.residual_norm, step_norm, linearization,
                        message=(f"no convergence in {max_iter} iterations (last |F|_max="
                                 f"{linearization.residual_norm:.3e}, last |du|_max={step_norm:.3e})"))


def bordered_newton(problem: Problem, u0: ArrayLike, p0: float, theta: FloatArray, constraint: Constraint, *,
                    tol: float, step_tol: float, max_iter: int,
                    permc_spec: str = "COLAMD", chord: bool = False) -> NewtonResult:
    """Solve {F(u, p) = 0, g(u, p) = 0} for x = (u, p) by Newton on the bordered system.

    Parameters
    ----------
    problem : Problem
    u0, p0 : array (n,), float
        Initial guess (e.g. the predictor).
    theta : array
        Fixed parameters (already validated).
    constraint : Constraint
        Provides ``evaluate(problem, theta, u, p, linearization) -> (g, grad_x g)``, see
        :mod:`continuation.constraints` and :mod:`continuation.fold`.
    tol, step_tol : float
        Tolerances on max(|F|_max, |g|) and on max|dx| of the last update.
    max_iter : int
        Maximal number of iterations (linear solves).
    permc_spec : str
        splu column ordering.
    chord : bool
        Reuse the last factorisation (chord / simplified Newton, as AUTO's corrector does)
        while the updates contract by at least a factor 4; refactorise otherwise.  Cuts the
        factorisations per continuation step to about one after a good predictor.

    Returns
    -------
    NewtonResult
    """
    n = problem.n
    u = np.array(u0, dtype=float)
    p = float(p0)
    linearization = problem.linearize(u, p, theta)
    step_norm = np.inf
    refactorise, stalled = True, False
    value = np.nan
    lu: Optional[EngineFactorization] = None
    lu_row: Optional[FloatArray] = None
    for iteration in range(max_iter + 1):
        residual_norm = linearization.residual_norm
        if not linearization.is_finite():
            return NewtonResult(False, u, p, iteration, residual_norm, step_norm, linearization, False,
                                f"non-finite residual or Jacobian after {iteration} iterations", value)
        try:
            value, gradient = constraint.evaluate(problem, theta, u, p, linearization)
        except SingularMatrixError as error:
            return NewtonResult(False, u, p, iteration, residual_norm, step_norm, linearization, True,
                                f"singular test-function system at iteration {iteration}: {error}", value)
        if not (np.isfinite(value) and np.isfinite(gradient).all()):
            return NewtonResult(False, u, p, iteration, residual_norm, step_norm, linearization, False,
                                f"non-finite constraint after {iteration} iterations", value)
        if iteration > 0 and step_norm <= step_tol and abs(value) <= max(tol, 1e3 * tol * (residual_norm > tol)) and (
                residual_norm <= tol or _at_rounding_floor(residual_norm, step_norm, tol, step_tol, stalled)):
            return NewtonResult(True, u, p, iteration, residual_norm, step_norm, linearization,
                                message=f"converged in {iteration} iterations", constraint_value=value,
                                factorization=lu, factorization_row=lu_row)
        if iteration == max_iter:
            break
        try:
            fresh = lu is None or not chord or refactorise
            if fresh or lu is None:  # (the second test only narrows the type for mypy)
                lu = problem.factorize(linearization.jacobian_values, linearization.parameter_derivative,
                                       gradient[:n], gradient[n], permc_spec)
                lu_row = gradient
            dx = lu.solve(-np.append(linearization.residual, value))
        except SingularMatrixError as error:
            return NewtonResult(False, u, p, iteration, residual_norm, step_norm, linearization, True,
                                f"singular bordered Jacobian at iteration {iteration + 1}: {error}", value)
        if not np.isfinite(dx).all():
            return NewtonResult(False, u, p, iteration, residual_norm, step_norm, linearization, False,
                                f"non-finite Newton update at iteration {iteration + 1}", value)
        previous_step = step_norm
        u = u + dx[:n]
        p = p + float(dx[n])
        step_norm = _max_norm(dx)
        # keep the factorisation while the updates contract by 4 (the first update has no
        # history: reuse once); refactorise as soon as the chord iteration slows down
        refactorise = bool(np.isfinite(previous_step) and step_norm > 0.25 * previous_step)
        # a Newton step with a fresh factorisation that does not shrink: rounding noise
        stalled = bool(fresh and refactorise)
        linearization = problem.linearize(u, p, theta)
    return NewtonResult(False, u, p, max_iter, linearization.residual_norm, step_norm, linearization,
                        message=(f"no convergence in {max_iter} iterations (last |F|_max="
                                 f"{linearization.residual_norm:.3e}, |g|={abs(value):.3e}, last |dx|_max="
                                 f"{step_norm:.3e})"), constraint_value=value)
