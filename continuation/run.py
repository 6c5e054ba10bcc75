"""What every kind of run shares: recording points into a Branch, and the stepping iterator.

:class:`BranchRecorder` turns converged point states into :class:`BranchPoint` objects of a
:class:`Branch` (monitors, determinant signs, point-callback values) and keeps the run's
counters; the pseudo-arclength tracer (:mod:`continuation.palc`) and natural-parameter
continuation (:mod:`continuation.natural`) both record through it.

:class:`ContinuationRun` is the public stepping iterator returned by
:func:`continuation.steps` and :func:`continuation.natural_steps`: it yields every point of
the branch once it is final (special points in branch order before the regular point of
their step, a point replaced by an adaptation only in its adapted form), and exposes the
:class:`Branch` being built.
"""
from __future__ import annotations

from types import TracebackType
from typing import Dict, Generator, Iterator, Optional, Type

import numpy as np

from ._typing import FloatArray
from .hooks import Hooks
from .options import ContinuationOptions
from .problem import Problem
from .results import Branch, BranchPoint, SpecialLabel, StopReason
from .state import PointState

__all__ = ["BranchRecorder", "ContinuationRun", "STATISTICS"]

#: counters of :attr:`Branch.statistics`
STATISTICS = ("steps_accepted", "retries", "rejected_newton", "rejected_singular", "rejected_angle",
              "rejected_distance", "newton_iterations", "special_points", "location_failures",
              "adaptations")


class BranchRecorder:
    """Append points to a :class:`Branch` for one run.

    Parameters
    ----------
    options : ContinuationOptions
        ``fold_monitors`` decide which extended-Jacobian signs are recorded.
    hooks : Hooks
        ``point_callback`` is called for every recorded point.
    problem : Problem
    theta : array
        The problem the points solve (changed by :meth:`set_problem` after an adaptation).
    """

    def __init__(self, options: ContinuationOptions, hooks: Hooks, problem: Problem, theta: FloatArray):
        self.options = options
        self.hooks = hooks
        self.branch = Branch()
        self.statistics: Dict[str, int] = {key: 0 for key in STATISTICS}
        self.problem = problem
        self.theta = theta
        self.problem_index = 0
        self.set_problem(problem, theta)

    def set_problem(self, problem: Problem, theta: FloatArray) -> None:
        """The problem (and theta) of the next points; registered in ``branch.problems``."""
        self.problem = problem
        self.theta = theta
        known = [i for i, other in enumerate(self.branch.problems) if other is problem]
        if not known:
            self.branch.problems.append(problem)
            known = [len(self.branch.problems) - 1]
        self.problem_index = known[0]

    def record(self, state: PointState, step_size: float, special: Optional[SpecialLabel] = None) -> int:
        """Append a point to the branch (then call the point callback); returns its index.

        The callback may raise :class:`StopContinuation`; the point is then already recorded.
        """
        problem, theta = self.problem, self.theta
        monitors = problem.monitor_values(state.u, state.p, theta, state.scalar_values)
        det_sign_monitors = {
            key: state.det_sign_extended(state.scalar_gradients[problem.scalar_index("monitor", key)])
            for key in self.options.fold_monitors}
        point = BranchPoint(
            u=state.u, p=float(state.p), tangent=state.tangent, monitors=monitors,
            det_sign_jacobian=state.det_sign_jacobian, det_sign_augmented=int(state.det_sign_augmented),
            det_sign_monitors=det_sign_monitors, newton_iterations=int(state.newton_iterations),
            step_size=float(step_size), residual_norm=float(state.residual_norm), special=special,
            problem_index=self.problem_index, theta=theta.copy())
        if problem.differentiable_monitors:
            point.monitor_slopes = {
                key: float(state.scalar_gradients[problem.scalar_index("monitor", key)] @ state.tangent)
                for key in problem.differentiable_monitors}
        self.branch.points.append(point)
        callback = self.hooks.point_callback
        if callback is not None:
            values = callback(state.u, state.p, theta)  # may raise StopContinuation
            if values is not None:
                for key, value in dict(values).items():
                    if np.ndim(value) == 0:
                        point.callback_values[str(key)] = float(value)
                    else:
                        point.arrays[str(key)] = np.asarray(value)
        if special is not None and self.hooks.polish is not None:
            self.hooks.polish(point)  # may raise StopContinuation
        return len(self.branch.points) - 1

    def end(self, reason: StopReason, message: str) -> None:
        """Set the stop reason of the branch (once) and copy the counters into it."""
        if self.branch.stop_reason is None:
            self.branch.stop_reason, self.branch.stop_message = reason, message
        self.branch.statistics = dict(self.statistics)


class ContinuationRun(Iterator[BranchPoint]):
    """Iterator over the points of a continuation run, as they become final.

    Returned by :func:`continuation.steps` and :func:`continuation.natural_steps`; iterating
    it to the end performs the whole run (:func:`continuation.continuation` does exactly
    that).  Numerical failures end the iteration with a stop reason, as they end a branch.

    Attributes
    ----------
    branch : Branch
        The branch being built: every point yielded so far is in ``branch.points`` (in
        order; points of the current step may already be there before they are yielded).
        ``branch.stop_reason`` is set when the iteration ends; closing the run early
        (:meth:`close`, or leaving a ``with`` block) ends it with ``StopReason.CALLBACK``
        ("closed by the caller") and the branch then holds exactly the points yielded.

    Examples
    --------
    >>> run = continuation.steps(problem, u0, p0, options)          # doctest: +SKIP
    >>> for point in run:                                          # doctest: +SKIP
    ...     if point.special is not None and point.special.kind is SpecialKind.FOLD:
    ...         break
    >>> run.close(); run.branch.stop_reason                        # doctest: +SKIP
    <StopReason.CALLBACK: 'callback'>
    """

    def __init__(self, points: Generator[BranchPoint, None, None], branch: Branch):
        self._points = points
        self._branch = branch

    @property
    def branch(self) -> Branch:
        return self._branch

    @property
    def finished(self) -> bool:
        """True once the run has ended (``branch.stop_reason`` is set)."""
        return self._branch.stop_reason is not None

    def __iter__(self) -> ContinuationRun:
        return self

    def __next__(self) -> BranchPoint:
        return next(self._points)

    def close(self) -> None:
        """End the run now (no effect once it has ended)."""
        self._points.close()
        if self._branch.stop_reason is None:  # closed before the first point
            self._branch.stop_reason = StopReason.CALLBACK
            self._branch.stop_message = f"run closed by the caller after {len(self._branch.points)} points"

    def run(self) -> Branch:
        """Iterate to the end; returns the finished branch."""
        for _ in self._points:
            pass
        return self._branch

    def __enter__(self) -> ContinuationRun:
        return self

    def __exit__(self, kind: Optional[Type[BaseException]], error: Optional[BaseException],
                 traceback: Optional[TracebackType]) -> None:
        self.close()
