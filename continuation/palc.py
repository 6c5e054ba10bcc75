"""Pseudo-arclength continuation: the main loop.

One step: tangent predictor -> bordered Newton corrector -> tangent at the new point
(from the LU of the corrector's last iteration, refined once, which also gives every
determinant sign) -> branch-jump guard -> event detection and location -> record ->
optional adaptation -> step-size update.

:func:`steps` returns the stepping iterator (:class:`continuation.ContinuationRun`) over the
points of a run; :func:`continuation` iterates it to the end and returns the branch.
Progress is logged to the ``continuation.palc`` logger (DEBUG: every step and retry;
INFO: special points, adaptations and the end of the branch).
"""
from __future__ import annotations

import dataclasses
import logging
import time
from typing import Dict, Generator, List, Optional, Set, Tuple

import numpy as np

from ._typing import ArrayLike, FloatArray
from .constraints import ArclengthConstraint
from .errors import InvalidInputError, InvalidOptionError, SingularMatrixError
from .events import Location, TestFunction, build_test_functions, locate
from .hooks import AdaptationTest, AdaptHook, Hooks, PointCallback, PolishHook
from .metric import ArclengthMetric, weights_for
from .newton import NewtonResult, bordered_newton, natural_newton
from .options import ContinuationOptions
from .predictor import compute_tangent, tangent_predictor
from .problem import Problem
from .results import (
    MAX_REJECTIONS,
    Branch,
    BranchPoint,
    RejectSpecialPoint,
    SpecialKind,
    SpecialLabel,
    SpecialPoint,
    StopContinuation,
    StopReason,
)
from .run import BranchRecorder, ContinuationRun
from .state import PointState
from .stepcontrol import grow_step, shrink_step, step_rejection

__all__ = ["continuation", "steps", "validate_run", "check_start"]

logger = logging.getLogger(__name__)


class _Stop(Exception):
    """Internal: end the branch with a reason and message."""

    def __init__(self, reason: StopReason, message: str):
        super().__init__(message)
        self.reason, self.message = reason, message


def validate_run(problem: Problem, options: ContinuationOptions) -> None:
    """Check that names in ``options`` exist in ``problem`` (InvalidOptionError otherwise)."""
    if not isinstance(problem, Problem):
        raise InvalidInputError(f"problem must be a continuation.Problem, got {type(problem).__name__}")
    for key in options.fold_monitors:
        if key not in problem.differentiable_monitors:
            raise InvalidOptionError(f"ContinuationOptions.fold_monitors: {key!r} is not a differentiable (CasADi) "
                                     f"monitor of {problem.name}; available: {sorted(problem.differentiable_monitors)}")
    for key in options.monitor_targets:
        if key not in problem.differentiable_monitors:
            raise InvalidOptionError(f"ContinuationOptions.monitor_targets: {key!r} is not a differentiable (CasADi) "
                                     f"monitor of {problem.name}; available: {sorted(problem.differentiable_monitors)}")
    for key in options.stop_events:
        if key not in problem.events:
            raise InvalidOptionError(f"ContinuationOptions.stop_events: {key!r} is not an event of {problem.name}; "
                                     f"available: {sorted(problem.events)}")
    if options.initial_tangent is not None and options.initial_tangent.size != problem.n + 1:
        raise InvalidOptionError(f"ContinuationOptions.initial_tangent must have n + 1 = {problem.n + 1} elements, "
                                 f"got {options.initial_tangent.size}")


def check_start(options: Optional[ContinuationOptions]) -> ContinuationOptions:
    """The options of a run (defaults for None); InvalidInputError for anything else."""
    if options is None:
        return ContinuationOptions()
    if not isinstance(options, ContinuationOptions):
        raise InvalidInputError(f"options must be a ContinuationOptions, got {type(options).__name__}")
    return options


def _crossing_fraction(test: TestFunction, previous: PointState, new: PointState) -> float:
    """Where along the step the test function's zero lies, by linear interpolation (in [0, 1])."""
    a, b = test.value(previous), test.value(new)
    return float(np.clip(a / (a - b), 0.0, 1.0)) if a != b else 0.5


class _Tracer:
    """State of one continuation run (problem may change through adaptation)."""

    def __init__(self, problem: Problem, theta: FloatArray, options: ContinuationOptions, hooks: Hooks):
        self.options = options
        self.hooks = hooks
        self.recorder = BranchRecorder(options, hooks, problem, theta)
        self.branch = self.recorder.branch
        self.statistics = self.recorder.statistics
        self.timing: Dict[str, float] = {"start": 0.0, "steps": 0.0, "location": 0.0, "adaptation": 0.0}
        self.targets_reached: Set[str] = set()
        self.problem = problem
        self.theta = theta
        self.metric = ArclengthMetric(problem.n, weights_for(options.u_weights, problem), options.p_weight)
        self.tests: List[TestFunction] = []
        self.target_names: Set[str] = set()
        self._set_problem(problem, theta)

    # ------------------------------------------------------------------ problem
    def _set_problem(self, problem: Problem, theta: FloatArray) -> None:
        self.problem = problem
        self.theta = theta
        self.metric = ArclengthMetric(problem.n, weights_for(self.options.u_weights, problem), self.options.p_weight)
        self.tests = build_test_functions(problem, self.options)
        self.target_names = {t.label for t in self.tests if t.kind is SpecialKind.TARGET}
        self.recorder.set_problem(problem, theta)

    # ------------------------------------------------------------------ states
    def make_state(self, result: NewtonResult, border_row: FloatArray, orientation: int = 1) -> PointState:
        """PointState from a converged solve; raises SingularMatrixError if no tangent."""
        reuse = None
        if result.factorization is not None and result.factorization_row is not None and \
                np.array_equal(result.factorization_row, border_row):
            reuse = result.factorization  # the corrector's last bordered matrix (AUTO's trick)
        tangent = compute_tangent(self.problem, result.linearization, border_row, self.metric,
                                  self.options.permc_spec, orientation, factorization=reuse)
        values, gradients = self.problem.scalar_values_and_gradients(result.u, result.p, self.theta)
        return PointState(result.u, result.p, tangent.tangent, tangent.det_sign_augmented,
                          result.linearization, values, gradients, result.iterations, result.residual_norm)

    def complete_state(self, previous: PointState, result: NewtonResult) -> Optional[PointState]:
        """State of a located point, tangent oriented along ``previous.tangent``."""
        try:
            return self.make_state(result, self.metric.row(previous.tangent))
        except SingularMatrixError:
            return None

    def correct(self, previous: PointState, ds: float, max_iter: int) -> Tuple[NewtonResult, FloatArray]:
        """Predictor + pseudo-arclength corrector; returns (NewtonResult, x_predicted)."""
        u_predicted, p_predicted = tangent_predictor(previous.u, previous.p, previous.tangent, ds)
        x_predicted = np.append(u_predicted, p_predicted)
        constraint = ArclengthConstraint(self.metric.row(previous.tangent), x_predicted)
        settings = self.options.newton
        result = bordered_newton(self.problem, u_predicted, p_predicted, self.theta, constraint,
                                 tol=settings.tol, step_tol=settings.step_tol, max_iter=max_iter,
                                 permc_spec=self.options.permc_spec, chord=settings.chord)
        return result, x_predicted

    def trial_state(self, previous: PointState, s: float) -> Optional[PointState]:
        """Corrected point at arclength ``s`` from ``previous`` (bisection), or None."""
        result, _ = self.correct(previous, s, max(self.options.newton.max_iter, self.options.locate.max_iter))
        if not result.converged:
            return None
        return self.complete_state(previous, result)

    # ------------------------------------------------------------------ recording
    def record(self, state: PointState, step_size: float, special: Optional[SpecialLabel] = None) -> int:
        """Append a point to the branch; returns its index."""
        return self.recorder.record(state, step_size, special)

    def record_special(self, location: Location) -> Optional[StopReason]:
        """Insert a located special point; returns a stop reason if it ends the branch."""
        test, state = location.test, location.state
        label = SpecialLabel(kind=test.kind, name=test.name, value=test.target, p=float(state.p),
                             arclength=float(location.arclength), residual_norm=float(state.residual_norm),
                             located=location.located)
        index = self.record(state, location.arclength, label)
        point = self.branch.points[index]
        self.branch.special_points.append(SpecialPoint(
            special=label, index=index, u=state.u, p=float(state.p), monitors=dict(point.monitors),
            tangent=state.tangent, message=location.message, newton_iterations=location.iterations,
            extra=location.extra))
        self.statistics["special_points"] += 1
        if not location.located:
            self.statistics["location_failures"] += 1
        logger.info("special point %s at p=%.10g (%s)", label.label, state.p, location.message)
        if test.stop_reason is not None:
            return test.stop_reason
        if test.kind is SpecialKind.TARGET and self.options.stop_at_targets:
            self.targets_reached.add(test.label)
            if self.targets_reached >= self.target_names:
                return StopReason.TARGET_REACHED
        return None

    # ------------------------------------------------------------------ start
    def start(self, u0: FloatArray, p0: float, direction: int) -> PointState:
        options = self.options
        settings = options.newton
        result = natural_newton(self.problem, u0, p0, self.theta, tol=settings.tol,
                                step_tol=settings.step_tol, max_iter=options.start_max_iter,
                                permc_spec=options.permc_spec)
        n = self.problem.n
        if options.initial_tangent is not None:
            border = self.metric.row(self.metric.normalize(options.initial_tangent))
        else:
            border = np.zeros(n + 1)
            border[n] = 1.0
        if not result.converged and result.singular and options.initial_tangent is not None:
            # F_u singular at p0 (e.g. starting on a fold): converge on the hyperplane through
            # (u0, p0) orthogonal to the supplied tangent instead of at fixed p
            constraint = ArclengthConstraint(border, np.append(u0, p0))
            result = bordered_newton(self.problem, u0, p0, self.theta, constraint, tol=settings.tol,
                                     step_tol=settings.step_tol, max_iter=options.start_max_iter,
                                     permc_spec=options.permc_spec)
        if not result.converged:
            if result.singular:
                raise _Stop(StopReason.SINGULAR, f"Newton at fixed p0={p0:.10g} failed: {result.message}; "
                                                 "F_u is singular: supply options.initial_tangent")
            raise _Stop(StopReason.START_FAILED, f"Newton at fixed p0={p0:.10g} failed: {result.message}")
        try:
            state = self.make_state(result, border, direction)
        except SingularMatrixError as error:
            raise _Stop(StopReason.SINGULAR, f"cannot compute the initial tangent at p0={p0:.10g} ({error}); "
                                             "F_u is singular: supply options.initial_tangent")
        if options.initial_tangent is None and abs(state.tangent[-1]) < 1e-8:
            raise _Stop(StopReason.SINGULAR, f"dp/ds = {state.tangent[-1]:.2e} ~ 0 at p0={p0:.10g} (F_u nearly "
                                             "singular): supply options.initial_tangent")
        return state

    # ------------------------------------------------------------------ one step
    def step(self, previous: PointState, ds: float) -> Tuple[PointState, float]:
        """Accepted (state, ds_used) after retries; raises _Stop at ds_min."""
        options = self.options
        while True:
            result, x_predicted = self.correct(previous, ds, options.newton.max_iter)
            self.statistics["newton_iterations"] += result.iterations
            failure: Optional[str] = None
            kind = "newton"
            if result.converged:
                try:
                    state = self.make_state(result, self.metric.row(previous.tangent))
                except SingularMatrixError as error:
                    failure, kind = f"singular augmented Jacobian at the corrected point ({error})", "singular"
                else:
                    failure = step_rejection(previous.tangent, state.tangent, x_predicted, state.x, ds,
                                             self.metric, options)
                    if failure is None:
                        return state, ds
                    kind = "angle" if failure.startswith("angle") else "distance"
            else:
                failure, kind = result.message, ("singular" if result.singular else "newton")
            self.statistics[f"rejected_{kind}"] += 1
            new_ds = shrink_step(ds, options)
            if new_ds is None:
                reason = StopReason.SINGULAR if kind == "singular" else StopReason.STEP_TOO_SMALL
                raise _Stop(reason, (
                    f"step rejected at ds_min={options.ds_min:g} from p={previous.p:.10g}: {failure} "
                    f"(last residual |F|_max={result.residual_norm:.3e}, {result.iterations} Newton iterations)"))
            self.statistics["retries"] += 1
            logger.debug("retry ds=%.3e: %s", new_ds, failure)
            ds = new_ds

    def special_points(self, previous: PointState, new: PointState, ds: float) -> List[Location]:
        """Detect and locate all special points between two consecutive points, in order.

        When one step crosses several (e.g. pressure targets 1e-2 ... 1e-6 in one step near a
        limit), they are located nearest first, and each search starts from the last point
        already located before its zero (the test function keeps its sign from ``previous``
        up to there): a tighter bracket than the whole step, where a strongly curved test
        function would send the augmented Newton elsewhere.
        """
        detected = [test for test in self.tests if test.detected(previous, new)]
        detected.sort(key=lambda test: _crossing_fraction(test, previous, new))
        locations: List[Location] = []
        anchors = [(0.0, previous)]  # located points inside the step, by arclength
        for test in detected:
            start_s, start = 0.0, previous
            side = test.value(previous) > 0.0
            for s_anchor, anchor in anchors:
                value = test.value(anchor)
                # strictly on the start's side (a zero at the anchor itself, e.g. a bound that
                # coincides with a target, is located from the step's start as before)
                if value != 0.0 and (value > 0.0) == side and s_anchor > start_s and test.detected(anchor, new):
                    start_s, start = s_anchor, anchor
            location = locate(test, start, new, ds - start_s, self, self.options)
            if start_s:  # never before the anchor it was located from (keeps the order of the points)
                location = dataclasses.replace(location, arclength=start_s + max(location.arclength, 0.0))
            locations.append(location)
            if location.located:
                anchors.append((location.arclength, location.state))
        return sorted(locations, key=lambda location: location.arclength)

    # ------------------------------------------------------------------ adaptation
    def maybe_adapt(self, state: PointState, n_steps: int) -> PointState:
        options, hooks = self.options, self.hooks
        if hooks.adapt is None:
            return state
        due = options.adapt_every > 0 and n_steps % options.adapt_every == 0
        if not due and hooks.needs_adaptation is not None:
            due = bool(hooks.needs_adaptation(state.u, state.p, self.theta))
        if not due:
            return state
        return self.adapt(state)

    def adapt(self, state: PointState) -> PointState:
        """Replace the problem by the adapt hook's at ``state`` (the last recorded point) and re-converge."""
        options, hooks = self.options, self.hooks
        if hooks.adapt is None:
            return state
        clock = time.perf_counter()
        output = hooks.adapt(state.u.copy(), state.p, state.tangent.copy(), self.theta.copy())
        if output is None:
            self.timing["adaptation"] += time.perf_counter() - clock
            return state
        try:
            new_problem, returned_u, returned_tangent_u, returned_theta = output
        except (TypeError, ValueError):
            raise InvalidInputError("the adapt hook must return None or (problem, u, tangent_u, theta)")
        validate_run(new_problem, options)
        if set(new_problem.monitor_names) != set(self.problem.monitor_names) or \
                set(new_problem.event_names) != set(self.problem.event_names):
            raise InvalidInputError("the adapt hook returned a problem with different monitor or event names")
        new_theta = new_problem.check_theta(returned_theta)
        new_u = new_problem.check_u(returned_u, "u returned by the adapt hook")
        old_tangent = state.tangent
        old_n = self.problem.n
        self._set_problem(new_problem, new_theta)
        n = new_problem.n
        guess: Optional[FloatArray] = None
        if returned_tangent_u is not None:
            new_tangent_u = np.asarray(returned_tangent_u, dtype=float).ravel()
            if new_tangent_u.size != n:
                raise InvalidInputError(f"tangent_u returned by the adapt hook must have {n} elements")
            guess = self.metric.normalize(np.append(new_tangent_u, old_tangent[-1]))
            border, orientation = self.metric.row(guess), 1
        else:
            border = np.zeros(n + 1)
            border[n] = 1.0
            orientation = -1 if old_tangent[-1] < 0 else 1
        settings = options.newton
        result = natural_newton(new_problem, new_u, state.p, new_theta, tol=settings.tol,
                                step_tol=settings.step_tol, max_iter=options.start_max_iter,
                                permc_spec=options.permc_spec)
        if not result.converged and guess is not None:  # e.g. at a fold: keep the arclength constraint
            constraint = ArclengthConstraint(border, np.append(new_u, state.p))
            result = bordered_newton(new_problem, new_u, state.p, new_theta, constraint,
                                     tol=settings.tol, step_tol=settings.step_tol,
                                     max_iter=options.start_max_iter, permc_spec=options.permc_spec)
        if not result.converged:
            raise _Stop(StopReason.ADAPTATION_FAILED,
                        f"no convergence on the adapted problem at p={state.p:.10g}: {result.message}")
        try:
            new_state = self.make_state(result, border, orientation)
        except SingularMatrixError as error:
            raise _Stop(StopReason.ADAPTATION_FAILED, f"no tangent on the adapted problem at p={state.p:.10g} "
                                                      f"({error}); return tangent_u from the adapt hook")
        last = self.branch.points.pop()
        self.record(new_state, last.step_size, last.special)
        self.statistics["adaptations"] += 1
        self.timing["adaptation"] += time.perf_counter() - clock
        logger.info("adapted at p=%.10g: n %d -> %d", state.p, old_n, n)
        return new_state

    # ------------------------------------------------------------------ run
    def iterate(self, u0: FloatArray, p0: float, direction: int) -> Generator[BranchPoint, None, None]:
        """The run, yielding every point of the branch once it is final."""
        options = self.options
        points = self.branch.points
        yielded = 0
        clock_total = time.perf_counter()
        try:
            try:
                try:
                    state = self.start(u0, p0, direction)
                    self.record(state, 0.0)
                    self.timing["start"] = time.perf_counter() - clock_total
                    while yielded < len(points):
                        yielded += 1
                        yield points[yielded - 1]
                    ds = options.ds
                    n_steps = rejections = 0
                    while True:
                        if n_steps >= options.max_steps:
                            raise _Stop(StopReason.MAX_STEPS, f"max_steps={options.max_steps} accepted steps done")
                        clock = time.perf_counter()
                        new, ds_used = self.step(state, ds)
                        n_steps += 1
                        self.statistics["steps_accepted"] = n_steps
                        self.timing["steps"] += time.perf_counter() - clock
                        clock = time.perf_counter()
                        locations = self.special_points(state, new, ds_used)
                        self.timing["location"] += time.perf_counter() - clock
                        failed = [loc for loc in locations if not loc.located]
                        if failed and ds_used * options.ds_shrink >= options.ds_min:
                            # a special point inside the step could not be located: the step may
                            # have crossed a singular point or jumped; retry with a shorter step
                            self.statistics["rejected_location"] = self.statistics.get("rejected_location", 0) + 1
                            self.statistics["retries"] += 1
                            n_steps -= 1
                            ds = ds_used * options.ds_shrink
                            continue
                        recorded, specials = len(points), len(self.branch.special_points)
                        try:
                            for location in locations:
                                reason = self.record_special(location)
                                if reason is not None:
                                    raise _Stop(reason, f"{location.test.kind.value} {location.test.name!r} reached "
                                                        f"at p={location.state.p:.10g}")
                        except RejectSpecialPoint as rejection:
                            # the polish hook did not confirm a special point: refine at the step's
                            # start and retry the step (the point is not kept)
                            del points[recorded:], self.branch.special_points[specials:]
                            rejections += 1
                            self.statistics["rejected_special"] = self.statistics.get("rejected_special", 0) + 1
                            self.statistics["retries"] += 1
                            if rejections > MAX_REJECTIONS or self.hooks.adapt is None:
                                raise _Stop(StopReason.CALLBACK, f"special point rejected {rejections} times in a row "
                                                                 f"at p={state.p:.10g}: {rejection}")
                            state = self.adapt(state)
                            n_steps -= 1
                            ds = max(ds_used * options.ds_shrink, options.ds_min)
                            continue
                        if locations:  # special points kept: a later rejection counts afresh
                            rejections = 0
                        self.record(new, ds_used)
                        logger.debug("step %5d  p=%.10g  ds=%.3e  newton=%d  |F|=%.2e", n_steps, new.p, ds_used,
                                     new.newton_iterations, new.residual_norm)
                        iterations = new.newton_iterations
                        state = self.maybe_adapt(new, n_steps)
                        while yielded < len(points):
                            yielded += 1
                            yield points[yielded - 1]
                        ds = grow_step(ds_used, iterations, options)
                except StopContinuation as stop:
                    raise _Stop(StopReason.CALLBACK, str(stop) or "stopped by a user callback")
            except _Stop as stop:
                self._finish(stop.reason, stop.message, clock_total)
        except GeneratorExit:  # the caller closed the run: the branch ends at the last point it received
            del points[yielded:]
            self.branch.special_points = [sp for sp in self.branch.special_points if sp.index < yielded]
            self._finish(StopReason.CALLBACK, f"run closed by the caller after {len(points)} points", clock_total)
            raise
        while yielded < len(points):
            yielded += 1
            yield points[yielded - 1]

    def _finish(self, reason: StopReason, message: str, clock_total: float) -> None:
        self.recorder.end(reason, message)
        total = time.perf_counter() - clock_total
        self.timing["total"] = total
        steps_done = max(self.statistics["steps_accepted"], 1)
        self.timing["per_step"] = (total - self.timing["start"]) / steps_done
        self.branch.timing = dict(self.timing)
        logger.info("branch ended after %d points: %s (%s)", len(self.branch.points), reason.value, message)

    def run(self, u0: FloatArray, p0: float, direction: int) -> Branch:
        """The whole run (what :func:`continuation` returns)."""
        for _ in self.iterate(u0, p0, direction):
            pass
        return self.branch


def _checked_start(problem: Problem, u0: ArrayLike, p0: float, options: ContinuationOptions,
                   theta: Optional[ArrayLike], direction: int) -> Tuple[FloatArray, float, FloatArray]:
    validate_run(problem, options)
    if direction not in (1, -1):
        raise InvalidInputError(f"direction must be +1 or -1, got {direction!r}")
    try:
        p_start = float(p0)
    except (TypeError, ValueError):
        raise InvalidInputError(f"p0 must be a number, got {p0!r}")
    if not np.isfinite(p_start):
        raise InvalidInputError(f"p0 must be finite, got {p0!r}")
    if not options.p_min <= p_start <= options.p_max:
        raise InvalidInputError(
            f"p0={p0!r} lies outside [p_min, p_max] = [{options.p_min!r}, {options.p_max!r}]")
    return problem.check_u(u0), p_start, problem.check_theta(theta)


def steps(problem: Problem, u0: ArrayLike, p0: float, options: Optional[ContinuationOptions] = None,
          theta: Optional[ArrayLike] = None, direction: int = 1, *,
          point_callback: Optional[PointCallback] = None, adapt: Optional[AdaptHook] = None,
          needs_adaptation: Optional[AdaptationTest] = None, polish: Optional[PolishHook] = None) -> ContinuationRun:
    """Pseudo-arclength continuation as an iterator over the points of the branch.

    Same arguments and the same points as :func:`continuation`, which iterates this to the
    end.  The inputs are validated here (before the first point); the run itself starts
    with the first ``next()``.

    Returns
    -------
    ContinuationRun
        Yields every :class:`BranchPoint` of the branch in order, once it is final (special
        points before the regular point of their step; after an adaptation, the adapted
        point).  ``run.branch`` is the branch being built; its ``stop_reason`` is set when
        the iteration ends (or ``StopReason.CALLBACK`` when the run is closed early).

    Raises
    ------
    InvalidInputError, InvalidOptionError
        (ValueErrors) for invalid inputs, as :func:`continuation`.
    """
    options = check_start(options)
    hooks = Hooks(point_callback=point_callback, adapt=adapt, needs_adaptation=needs_adaptation, polish=polish)
    hooks.check(options)
    u_start, p_start, theta_values = _checked_start(problem, u0, p0, options, theta, direction)
    tracer = _Tracer(problem, theta_values, options, hooks)
    return ContinuationRun(tracer.iterate(u_start, p_start, int(direction)), tracer.branch)


def continuation(problem: Problem, u0: ArrayLike, p0: float, options: Optional[ContinuationOptions] = None,
                 theta: Optional[ArrayLike] = None, direction: int = 1, *,
                 point_callback: Optional[PointCallback] = None, adapt: Optional[AdaptHook] = None,
                 needs_adaptation: Optional[AdaptationTest] = None, polish: Optional[PolishHook] = None) -> Branch:
    """Trace a branch of F(u, p; theta) = 0 by pseudo-arclength continuation.

    Parameters
    ----------
    problem : Problem
    u0 : array (n,)
        Approximate solution at ``p0`` (first converged by Newton at fixed p0).
    p0 : float
        Starting parameter, inside [p_min, p_max].
    options : ContinuationOptions, optional
    theta : array, optional
        Fixed parameters (default: ``problem.theta``).
    direction : {+1, -1}
        Initial sign of dp/ds (or of the projection on ``options.initial_tangent``).
    point_callback : callable, optional
        ``point_callback(u, p, theta) -> dict[str, float | array] | None``, called for every
        recorded point; scalars are stored in ``BranchPoint.callback_values``, arrays in
        ``BranchPoint.arrays``.
    adapt : callable, optional
        ``adapt(u, p, tangent, theta)`` with ``tangent`` of length n + 1; returns ``None`` or
        ``(problem, u, tangent_u, theta)`` (``tangent_u`` may be ``None``).  The engine
        re-converges at fixed p on the returned problem and continues.  Called every
        ``options.adapt_every`` accepted steps and whenever ``needs_adaptation`` says so.
    needs_adaptation : callable, optional
        ``needs_adaptation(u, p, theta) -> bool``, asked after every accepted step.
    polish : callable, optional
        ``polish(point)`` for every special point once recorded: may improve the recorded point
        in place (e.g. re-solve it on a finer mesh); the run continues from its own state.

    Any of the callables may raise :class:`continuation.StopContinuation` to end the branch
    (``StopReason.CALLBACK``).

    Returns
    -------
    Branch
        Never raises for numerical failures: see ``branch.stop_reason`` / ``stop_message``.

    Raises
    ------
    InvalidInputError, InvalidOptionError
        (both ValueErrors) for invalid inputs (sizes, names, options, hooks, direction).
    """
    return steps(problem, u0, p0, options, theta, direction, point_callback=point_callback, adapt=adapt,
                 needs_adaptation=needs_adaptation, polish=polish).run()
