"""Natural-parameter continuation: Newton at fixed p over a list of parameter values.

Cheap and simple (for benchmarks and for sweeps far from folds).  Each point uses the
tangent predictor u(p_next) ~ u + (p_next - p) du/dp, with du/dp = -F_u^{-1} F_p from the
LU of F_u at the converged point (which also gives sign det F_u).  No event location.
"""
from __future__ import annotations

import time
from typing import Optional

import numpy as np

from .linalg import SingularMatrixError
from .newton import natural_newton
from .options import ContinuationOptions
from .palc import _Tracer, validate_run
from .problem import Problem
from .results import Branch, StopContinuation, StopReason
from .state import PointState

__all__ = ["natural_continuation"]


def natural_continuation(problem: Problem, u0, p_values, options: Optional[ContinuationOptions] = None,
                         theta=None) -> Branch:
    """Solve F(u, p) = 0 at each of ``p_values`` in turn, starting from ``u0``.

    Parameters
    ----------
    problem : Problem
    u0 : array (n,)
        Approximate solution at ``p_values[0]``.
    p_values : sequence of float
        Parameter values, visited in the given order.
    options : ContinuationOptions, optional
        Uses the Newton tolerances, ``newton_max_iter`` (``start_max_iter`` for the first
        point), ``permc_spec``, ``point_callback`` and the fold-monitor list (for the
        determinant signs).
    theta : array, optional

    Returns
    -------
    Branch
        ``stop_reason`` is TARGET_REACHED when every value was solved, otherwise
        START_FAILED, STEP_TOO_SMALL (Newton failure), SINGULAR or CALLBACK.
    """
    options = ContinuationOptions() if options is None else options
    validate_run(problem, options)
    p_values = np.asarray(p_values, dtype=float).ravel()
    if p_values.size == 0 or not np.all(np.isfinite(p_values)):
        raise ValueError("p_values must be a non-empty sequence of finite numbers")
    u = problem.check_u(u0)
    theta = problem.check_theta(theta)
    tracer = _Tracer(problem, theta, options)
    branch = tracer.branch
    n = problem.n
    clock_total = time.perf_counter()
    du_dp = np.zeros(n)
    direction = 1.0
    branch.stop_reason, branch.stop_message = StopReason.TARGET_REACHED, f"all {p_values.size} values solved"
    try:
        for index, p in enumerate(p_values):
            guess = u if index == 0 else u + (p - p_values[index - 1]) * du_dp
            max_iter = options.start_max_iter if index == 0 else options.newton_max_iter
            result = natural_newton(problem, guess, p, theta, tol=options.newton_tol,
                                    step_tol=options.newton_step_tol, max_iter=max_iter,
                                    permc_spec=options.permc_spec)
            tracer.statistics["newton_iterations"] += result.iterations
            if not result.converged:
                reason = StopReason.START_FAILED if index == 0 else (
                    StopReason.SINGULAR if result.singular else StopReason.STEP_TOO_SMALL)
                branch.stop_reason, branch.stop_message = reason, f"Newton failed at p={p:.10g}: {result.message}"
                break
            linearization = result.linearization
            try:
                lu = problem.factorize(linearization.jacobian_values, permc_spec=options.permc_spec)
                du_dp = lu.solve(-linearization.parameter_derivative)
            except SingularMatrixError as error:
                branch.stop_reason, branch.stop_message = StopReason.SINGULAR, f"F_u singular at p={p:.10g}: {error}"
                break
            det_sign_jacobian = lu.determinant_sign()
            if index + 1 < p_values.size and p_values[index + 1] != p:
                direction = np.sign(p_values[index + 1] - p)
            tangent = direction * tracer.metric.normalize(np.append(du_dp, 1.0))
            values, gradients = problem.scalar_values_and_gradients(result.u, result.p, theta)
            state = PointState(result.u, result.p, tangent, int(det_sign_jacobian * np.sign(tangent[-1])),
                               linearization, values, gradients, result.iterations, result.residual_norm)
            step = 0.0 if index == 0 else abs(p - p_values[index - 1])
            tracer.record(state, step)
            tracer.statistics["steps_accepted"] = index
            u = result.u
    except StopContinuation as stop:
        branch.stop_reason, branch.stop_message = StopReason.CALLBACK, str(stop) or "stopped by a user callback"
    total = time.perf_counter() - clock_total
    branch.statistics = dict(tracer.statistics)
    branch.timing = {"total": total, "per_step": total / max(len(branch.points), 1)}
    return branch
