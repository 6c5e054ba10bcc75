"""Events: test functions evaluated at every point, sign-change detection and exact location.

Every special point is an *event* in the BifurcationKit sense: a scalar test function of
the point state whose sign change between two consecutive points triggers a location.

========================  =================================  ==============================
kind / name               test function                      location
========================  =================================  ==============================
fold / 'p'                dp/ds = t_p                        Newton on {F = 0, g_fold = 0}
fold / monitor m          dm/ds = m_x . t                    Newton on {F = 0, g_m = 0}
event / name              g(u, p)                            Newton on {F = 0, g = 0}
target / 'p', value v     p - v                              Newton on {F = 0, p - v = 0}
target / m, value v       m(u, p) - v                        Newton on {F = 0, m - v = 0}
branch_point              sign det [[F_u, F_p], [t^T]]       bisection on the arclength
bound / 'p_min', 'p_max'  p - bound                          Newton on {F = 0, p - b = 0}
========================  =================================  ==============================

``g_fold`` and ``g_m`` are the minimally augmented test functions of
:mod:`continuation.fold`.  When an augmented Newton fails (or converges outside the step)
the location falls back to bisection on the arclength, with full corrector convergence at
every trial point.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Callable, Dict, List, Optional, Protocol

import numpy as np

from ._typing import FloatArray
from .constraints import Constraint, ParameterValue, ScalarValue
from .fold import FoldTestFunction, MonitorFoldTestFunction
from .metric import ArclengthMetric
from .newton import NewtonResult, bordered_newton
from .options import ContinuationOptions
from .problem import Problem
from .results import SpecialKind, StopReason
from .state import PointState

__all__ = ["TestFunction", "Location", "LocationContext", "build_test_functions", "sign_changed", "locate"]

#: ``make_constraint(previous, new, fraction) -> constraint`` of an augmented Newton solve
ConstraintFactory = Callable[[PointState, PointState, float], Constraint]


@dataclass
class TestFunction:
    """A scalar function of the point state whose sign changes mark a special point.

    Attributes
    ----------
    kind : SpecialKind
    name : str
        Name of the special point (see the module table: 'p', a monitor, an event, ...).
    value : callable
        ``value(state) -> float``.
    make_constraint : callable or None
        ``make_constraint(previous, new, fraction) -> constraint`` for the augmented Newton
        (fraction in [0, 1] locates the linear-interpolation guess); None means bisection.
    stop_reason : StopReason or None
        If set, the branch ends at this special point.
    crossed : callable
        ``crossed(previous_value, new_value) -> bool``; default :func:`sign_changed`.
    target : float or None
        The target value (targets) or the bound (bounds).
    """

    __test__ = False  # not a pytest test class

    kind: SpecialKind
    name: str
    value: Callable[[PointState], float]
    make_constraint: Optional[ConstraintFactory] = None
    stop_reason: Optional[StopReason] = None
    crossed: Optional[Callable[[float, float], bool]] = None
    target: Optional[float] = None

    @property
    def label(self) -> str:
        """The label of the special points it finds ('kind:name', 'target:name=value')."""
        if self.kind is SpecialKind.TARGET and self.target is not None:
            return f"{self.kind.value}:{self.name}={self.target:g}"
        return f"{self.kind.value}:{self.name}"

    def detected(self, previous: PointState, new: PointState) -> bool:
        """True when the special point lies between ``previous`` and ``new``."""
        crossed = sign_changed if self.crossed is None else self.crossed
        return crossed(self.value(previous), self.value(new))


@dataclass
class Location:
    """Result of locating one special point between two consecutive points.

    Attributes
    ----------
    test : TestFunction
    state : PointState
        The located point (or the best available one when ``located`` is False).
    arclength : float
        Arclength offset of the point from the previous regular point.
    located : bool
    message : str
    iterations : int
    extra : dict
    """

    test: TestFunction
    state: PointState
    arclength: float
    located: bool
    message: str
    iterations: int
    extra: Dict[str, Any] = field(default_factory=dict)


class LocationContext(Protocol):
    """What :func:`locate` needs from the run (the tracer of :mod:`continuation.palc`)."""

    problem: Problem
    theta: FloatArray
    metric: ArclengthMetric

    def complete_state(self, previous: PointState, result: NewtonResult) -> Optional[PointState]: ...

    def trial_state(self, previous: PointState, s: float) -> Optional[PointState]: ...


def sign_changed(previous: float, new: float) -> bool:
    """True when the test function changed sign from ``previous`` (nonzero) to ``new``.

    An exact zero at the new point counts as a change; a zero at the previous point does
    not (it was reported at the step before).
    """
    if not (np.isfinite(previous) and np.isfinite(new)) or previous == 0.0:
        return False
    return new == 0.0 or (previous > 0.0) != (new > 0.0)


def _interpolate(previous: FloatArray, new: FloatArray, fraction: float) -> FloatArray:
    result: FloatArray = (1.0 - fraction) * previous + fraction * new
    return result


def _fold_test(n: int, permc: str) -> TestFunction:
    def make_fold(previous: PointState, new: PointState, fraction: float) -> Constraint:
        b = _interpolate(previous.linearization.parameter_derivative,
                         new.linearization.parameter_derivative, fraction)
        c = _interpolate(previous.tangent[:n], new.tangent[:n], fraction)
        return FoldTestFunction(b, c, permc)

    def dp_ds(state: PointState) -> float:
        return float(state.tangent[-1])

    return TestFunction(SpecialKind.FOLD, "p", dp_ds, make_fold)


def _monitor_fold_test(problem: Problem, key: str, permc: str) -> TestFunction:
    n = problem.n
    index = problem.scalar_index("monitor", key)

    def make_monitor_fold(previous: PointState, new: PointState, fraction: float) -> Constraint:
        b = np.zeros(n + 1)
        b[n] = 1.0
        c = _interpolate(previous.tangent, new.tangent, fraction)
        return MonitorFoldTestFunction(key, b, c, permc)

    def dm_ds(state: PointState) -> float:
        return float(np.dot(state.scalar_gradients[index], state.tangent))

    return TestFunction(SpecialKind.FOLD, key, dm_ds, make_monitor_fold)


def _event_test(problem: Problem, key: str, stop: bool) -> TestFunction:
    index = problem.scalar_index("event", key)

    def event_value(state: PointState) -> float:
        return float(state.scalar_values[index])

    def make_event(previous: PointState, new: PointState, fraction: float) -> Constraint:
        return ScalarValue("event", key)

    return TestFunction(SpecialKind.EVENT, key, event_value, make_event, StopReason.EVENT if stop else None)


def _p_target_test(value: float) -> TestFunction:
    def distance(state: PointState) -> float:
        return state.p - value

    def make_target(previous: PointState, new: PointState, fraction: float) -> Constraint:
        return ParameterValue(value)

    return TestFunction(SpecialKind.TARGET, "p", distance, make_target, target=value)


def _monitor_target_test(problem: Problem, key: str, value: float) -> TestFunction:
    index = problem.scalar_index("monitor", key)

    def distance(state: PointState) -> float:
        return float(state.scalar_values[index] - value)

    def make_target(previous: PointState, new: PointState, fraction: float) -> Constraint:
        return ScalarValue("monitor", key, value)

    return TestFunction(SpecialKind.TARGET, key, distance, make_target, target=value)


def _bound_test(name: str, bound: float, lower: bool) -> TestFunction:
    def distance(state: PointState) -> float:
        return state.p - bound

    def make_bound(previous: PointState, new: PointState, fraction: float) -> Constraint:
        return ParameterValue(bound)

    # detected as soon as the new point lies outside (also when starting on a bound)
    def outside(previous_value: float, new_value: float) -> bool:
        return new_value < 0.0 if lower else new_value > 0.0

    return TestFunction(SpecialKind.BOUND, name, distance, make_bound, StopReason.PARAMETER_BOUND, outside,
                        target=bound)


def build_test_functions(problem: Problem, options: ContinuationOptions) -> List[TestFunction]:
    """All test functions for a run on ``problem`` (rebuilt after an adaptation)."""
    permc = options.permc_spec
    tests: List[TestFunction] = []
    if options.detect_folds:
        tests.append(_fold_test(problem.n, permc))
    for key in options.fold_monitors:
        tests.append(_monitor_fold_test(problem, key, permc))
    if options.detect_branch_points:
        def augmented_sign(state: PointState) -> float:
            return float(state.det_sign_augmented)
        tests.append(TestFunction(SpecialKind.BRANCH_POINT, "branch_point", augmented_sign))
    for key in problem.event_names:
        tests.append(_event_test(problem, key, key in options.stop_events))
    for value in options.p_targets:
        tests.append(_p_target_test(value))
    for key, values in options.monitor_targets.items():
        for value in values:
            tests.append(_monitor_target_test(problem, key, value))
    for name, bound, lower in (("p_min", options.p_min, True), ("p_max", options.p_max, False)):
        if np.isfinite(bound):
            tests.append(_bound_test(name, bound, lower))
    return tests


def _bisect(test: TestFunction, previous: PointState, new: PointState, ds: float, context: LocationContext,
            options: ContinuationOptions, reason: str = "") -> Location:
    """Bisection on the arclength s in (0, ds) with a full corrector at each trial point."""
    low, high = 0.0, float(ds)
    value_low = test.value(previous)
    state_low, state_high = previous, new
    iterations = 0
    while high - low > options.bisection_tol and iterations < options.bisection_max_iter:
        iterations += 1
        middle = 0.5 * (low + high)
        trial = context.trial_state(previous, middle)
        if trial is None:  # e.g. exactly singular at the special point: nudge once
            middle = low + 0.4999 * (high - low)
            trial = context.trial_state(previous, middle)
        if trial is None:
            break
        value = test.value(trial)
        if value == 0.0:
            return Location(test, trial, middle, True, f"{reason}test function exactly zero (bisection)",
                            iterations)
        if (value > 0.0) == (value_low > 0.0):
            low, value_low, state_low = middle, value, trial
        else:
            high, state_high = middle, trial
    converged = high - low <= options.bisection_tol
    if converged:
        middle = 0.5 * (low + high)
        trial = context.trial_state(previous, middle)
        if trial is not None:
            return Location(test, trial, middle, True,
                            f"{reason}located by bisection on the arclength (bracket {high - low:.1e})",
                            iterations + 1)
    # best available: the bracket end with the smaller |test function|
    use_low = abs(test.value(state_low)) <= abs(test.value(state_high)) and state_low is not previous
    state, s = (state_low, low) if use_low else (state_high, high)
    message = (f"{reason}bisection stopped with bracket {high - low:.1e} after {iterations} trials"
               + ("" if converged else " (corrector failed or iteration limit reached)"))
    return Location(test, state, s, converged, message, iterations)


def locate(test: TestFunction, previous: PointState, new: PointState, ds: float, context: LocationContext,
           options: ContinuationOptions) -> Location:
    """Locate the zero of ``test`` between two consecutive points.

    Parameters
    ----------
    test : TestFunction
    previous, new : PointState
        Consecutive points between which the test function changed sign.
    ds : float
        Arclength step from ``previous`` to ``new``.
    context : LocationContext
        Provides ``problem``, ``theta``, ``metric``, ``complete_state(previous, result)``
        (builds a PointState from a converged NewtonResult) and ``trial_state(previous, s)``
        (corrected point at arclength s from ``previous``, or None).
    options : ContinuationOptions

    Returns
    -------
    Location
    """
    if test.make_constraint is None:
        return _bisect(test, previous, new, ds, context, options)
    value_previous, value_new = test.value(previous), test.value(new)
    fraction = float(np.clip(value_previous / (value_previous - value_new), 0.0, 1.0)) \
        if value_previous != value_new else 0.5
    guess = _interpolate(previous.x, new.x, fraction)
    constraint = test.make_constraint(previous, new, fraction)
    n = context.problem.n
    settings = options.locate
    result = bordered_newton(context.problem, guess[:n], guess[n], context.theta, constraint,
                             tol=settings.tol, step_tol=settings.step_tol, max_iter=settings.max_iter,
                             permc_spec=options.permc_spec, chord=settings.chord)
    if result.converged:
        state = context.complete_state(previous, result)
        if state is not None:
            s = context.metric.dot(previous.tangent, state.x - previous.x)
            slack = 0.1 * ds
            if -slack <= s <= ds + slack:
                extra_of = getattr(constraint, "extra", None)
                extra: Dict[str, Any] = extra_of() if extra_of is not None else {}
                return Location(test, state, float(s), True,
                                f"located by augmented Newton ({result.iterations} iterations)",
                                result.iterations, extra)
            reason = f"augmented Newton converged outside the step (s={s:.3g}, ds={ds:.3g}); "
        else:
            reason = "tangent singular at the augmented-Newton solution; "
    else:
        reason = f"augmented Newton failed: {result.message}; "
    return _bisect(test, previous, new, ds, context, options, reason)
