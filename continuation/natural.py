"""Natural-parameter continuation: Newton at fixed p over a list of parameter values.

Cheap and simple (for benchmarks and for sweeps far from folds).  Each point uses the
tangent predictor u(p_next) ~ u + (p_next - p) du/dp, with du/dp = -F_u^{-1} F_p from the
LU of F_u at the converged point (which also gives sign det F_u).  No event location.

:func:`natural_steps` is the stepping iterator (a :class:`continuation.ContinuationRun`);
:func:`natural_continuation` iterates it to the end.  Progress is logged to the
``continuation.natural`` logger.
"""
from __future__ import annotations

import logging
import time
from typing import Generator, Optional

import numpy as np

from ._typing import ArrayLike, FloatArray
from .errors import InvalidInputError, SingularMatrixError
from .hooks import Hooks, PointCallback
from .metric import ArclengthMetric, weights_for
from .newton import natural_newton
from .options import ContinuationOptions
from .palc import check_start, validate_run
from .problem import Problem
from .results import Branch, BranchPoint, StopContinuation, StopReason
from .run import BranchRecorder, ContinuationRun
from .state import PointState

__all__ = ["natural_continuation", "natural_steps"]

logger = logging.getLogger(__name__)


def _iterate(recorder: BranchRecorder, u0: FloatArray, p_values: FloatArray,
             options: ContinuationOptions) -> Generator[BranchPoint, None, None]:
    problem, theta, branch = recorder.problem, recorder.theta, recorder.branch
    metric = ArclengthMetric(problem.n, weights_for(options.u_weights, problem), options.p_weight)
    settings = options.newton
    clock_total = time.perf_counter()
    u = u0
    du_dp = np.zeros(problem.n)
    direction = 1.0
    reason, message = StopReason.TARGET_REACHED, f"all {p_values.size} values solved"

    def finish() -> None:
        recorder.end(reason, message)
        total = time.perf_counter() - clock_total
        branch.timing = {"total": total, "per_step": total / max(len(branch.points), 1)}
        logger.info("natural continuation ended after %d points: %s (%s)", len(branch.points), reason.value, message)

    try:
        try:
            for index, p in enumerate(p_values):
                guess = u if index == 0 else u + (p - p_values[index - 1]) * du_dp
                max_iter = options.start_max_iter if index == 0 else settings.max_iter
                result = natural_newton(problem, guess, p, theta, tol=settings.tol, step_tol=settings.step_tol,
                                        max_iter=max_iter, permc_spec=options.permc_spec)
                recorder.statistics["newton_iterations"] += result.iterations
                if not result.converged:
                    reason = StopReason.START_FAILED if index == 0 else (
                        StopReason.SINGULAR if result.singular else StopReason.STEP_TOO_SMALL)
                    message = f"Newton failed at p={p:.10g}: {result.message}"
                    break
                linearization = result.linearization
                try:
                    lu = problem.factorize(linearization.jacobian_values, permc_spec=options.permc_spec)
                    du_dp = lu.solve(-linearization.parameter_derivative)
                except SingularMatrixError as error:
                    reason, message = StopReason.SINGULAR, f"F_u singular at p={p:.10g}: {error}"
                    break
                det_sign_jacobian = lu.determinant_sign()
                if index + 1 < p_values.size and p_values[index + 1] != p:
                    direction = np.sign(p_values[index + 1] - p)
                tangent = direction * metric.normalize(np.append(du_dp, 1.0))
                values, gradients = problem.scalar_values_and_gradients(result.u, result.p, theta)
                state = PointState(result.u, result.p, tangent, int(det_sign_jacobian * np.sign(tangent[-1])),
                                   linearization, values, gradients, result.iterations, result.residual_norm)
                step = 0.0 if index == 0 else abs(p - p_values[index - 1])
                recorder.record(state, step)
                recorder.statistics["steps_accepted"] = index
                logger.debug("point %5d  p=%.10g  newton=%d  |F|=%.2e", index, result.p, result.iterations,
                             result.residual_norm)
                u = result.u
                yield branch.points[-1]
        except StopContinuation as stop:
            reason, message = StopReason.CALLBACK, str(stop) or "stopped by a user callback"
    except GeneratorExit:
        reason, message = StopReason.CALLBACK, f"run closed by the caller after {len(branch.points)} points"
        finish()
        raise
    finish()
    if reason is StopReason.CALLBACK and branch.points:
        yield branch.points[-1]  # recorded before its callback stopped the run


def natural_steps(problem: Problem, u0: ArrayLike, p_values: ArrayLike,
                  options: Optional[ContinuationOptions] = None, theta: Optional[ArrayLike] = None, *,
                  point_callback: Optional[PointCallback] = None) -> ContinuationRun:
    """Natural-parameter continuation as an iterator over the points (see :func:`natural_continuation`)."""
    options = check_start(options)
    validate_run(problem, options)
    values = np.asarray(p_values, dtype=float).ravel()
    if values.size == 0 or not np.all(np.isfinite(values)):
        raise InvalidInputError("p_values must be a non-empty sequence of finite numbers")
    u = problem.check_u(u0)
    theta_values = problem.check_theta(theta)
    recorder = BranchRecorder(options, Hooks(point_callback=point_callback), problem, theta_values)
    return ContinuationRun(_iterate(recorder, u, values, options), recorder.branch)


def natural_continuation(problem: Problem, u0: ArrayLike, p_values: ArrayLike,
                         options: Optional[ContinuationOptions] = None, theta: Optional[ArrayLike] = None, *,
                         point_callback: Optional[PointCallback] = None) -> Branch:
    """Solve F(u, p) = 0 at each of ``p_values`` in turn, starting from ``u0``.

    Parameters
    ----------
    problem : Problem
    u0 : array (n,)
        Approximate solution at ``p_values[0]``.
    p_values : sequence of float
        Parameter values, visited in the given order.
    options : ContinuationOptions, optional
        Uses ``options.newton`` (tolerances; ``max_iter`` per point, ``start_max_iter`` for
        the first point), ``permc_spec`` and the fold-monitor list (for the determinant
        signs).
    theta : array, optional
    point_callback : callable, optional
        ``point_callback(u, p, theta) -> dict[str, float] | None`` for every point (may raise
        :class:`continuation.StopContinuation`).

    Returns
    -------
    Branch
        ``stop_reason`` is TARGET_REACHED when every value was solved, otherwise
        START_FAILED, STEP_TOO_SMALL (Newton failure), SINGULAR or CALLBACK.
    """
    return natural_steps(problem, u0, p_values, options, theta, point_callback=point_callback).run()
