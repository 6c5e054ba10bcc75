"""Options of the pseudo-arclength continuation engine.

All numerical knobs live in one validated dataclass, :class:`ContinuationOptions`.
Validation happens in ``__post_init__`` so that a bad option fails immediately with a
``ValueError`` whose message names the option.  Checks that need the problem (names of
monitors and events, the length of ``initial_tangent``) are done by
:func:`continuation.palc.continuation` when the run starts.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Mapping, Optional, Sequence

import numpy as np

__all__ = ["ContinuationOptions", "PERMC_SPECS"]

#: Column orderings accepted by :func:`scipy.sparse.linalg.splu`.
PERMC_SPECS = ("NATURAL", "MMD_ATA", "MMD_AT_PLUS_A", "COLAMD")


def _fail(name: str, requirement: str, value: Any) -> None:
    raise ValueError(f"ContinuationOptions.{name} {requirement}, got {value!r}")


def _check_positive(name: str, value: Any) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        _fail(name, "must be a positive number", value)
    if not math.isfinite(number) or number <= 0.0:
        _fail(name, "must be a positive finite number", value)
    return number


def _check_int(name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        _fail(name, f"must be an integer >= {minimum}", value)
    if value < minimum:
        _fail(name, f"must be an integer >= {minimum}", value)
    return int(value)


def _check_callable(name: str, value: Any) -> None:
    if value is not None and not callable(value):
        _fail(name, "must be callable or None", value)


def _check_finite_values(name: str, values: Any) -> tuple:
    try:
        numbers = tuple(float(v) for v in np.atleast_1d(np.asarray(values, dtype=float)))
    except (TypeError, ValueError):
        _fail(name, "must be a sequence of finite numbers", values)
    if not all(math.isfinite(v) for v in numbers):
        _fail(name, "must contain finite numbers only", values)
    return numbers


@dataclass(frozen=True)
class ContinuationOptions:
    """Numerical options of :func:`continuation` and :func:`natural_continuation`.

    Parameters
    ----------
    ds : float
        Initial arclength step (in the weighted arclength, see ``u_weights``).
    ds_min, ds_max : float
        Smallest and largest step.  A step that fails at ``ds_min`` ends the branch with
        ``StopReason.STEP_TOO_SMALL`` (or ``SINGULAR``).
    ds_growth : float
        Factor (>= 1) applied to ``ds`` after an easy corrector convergence.
    ds_shrink : float
        Factor in (0, 1) applied to ``ds`` after a rejected step.
    easy_newton_iterations : int
        The step grows when the corrector converged in at most this many iterations.
    max_steps : int
        Maximal number of accepted continuation steps (located special points are extra).
    p_min, p_max : float
        Parameter window.  Leaving it locates the boundary exactly and stops the branch
        (``StopReason.PARAMETER_BOUND``).
    newton_tol : float
        Corrector tolerance on the max-norm of the residual (and of constraint rows).
    newton_step_tol : float
        Corrector tolerance on the max-norm of the last Newton update.  Both tests must hold.
    newton_max_iter : int
        Maximal number of corrector iterations (linear solves) per step.
    start_max_iter : int
        Maximal number of Newton iterations for the initial solve at fixed ``p0`` and for the
        re-convergence after an adaptation.
    locate_tol, locate_max_iter : float, int
        Tolerance and iteration limit of the augmented Newton solves that locate folds,
        events, targets and bounds.
    bisection_tol : float
        Arclength bracket width at which the bisection (branch points, and the fallback
        when an augmented Newton fails) stops.
    bisection_max_iter : int
        Iteration limit of that bisection.
    max_angle : float
        Largest admissible angle, in degrees, between consecutive tangents; larger angles
        reject the step (branch-jump guard).
    max_step_ratio : float
        Largest admissible distance between predictor and corrected point, as a fraction
        of ``ds`` (branch-jump guard).
    u_weights : None, float or array
        Weights of the u components in the arclength inner product
        ``<a, b> = sum(u_weights * a_u * b_u) + p_weight * a_p * b_p``.
        ``None`` means ``1 / n`` (the u part is then a mean square and does not swamp p);
        a float is a uniform weight; an array must have length n (after an adaptation that
        changes n, an array of the wrong length falls back to ``1 / n``).
    p_weight : float
        Weight of p in the arclength inner product.
    initial_tangent : None or array of length n + 1
        Approximate initial tangent (u part then p).  Needed when F_u is singular at the
        start (dp/ds = 0).  The initial tangent is oriented along
        ``direction * initial_tangent``.
    detect_folds : bool
        Detect and locate folds with respect to p (sign change of dp/ds).
    detect_branch_points : bool
        Detect and locate branch points (sign change of det [[F_u, F_p], [t^T]]).
    fold_monitors : sequence of str
        Names of differentiable monitors whose limit points along the branch are detected
        and located (sign change of dm/ds).  Their extended-Jacobian determinant signs are
        recorded at every point.
    stop_events : set of str
        Names of problem events that end the branch (``StopReason.EVENT``).
    p_targets : sequence of float
        Parameter values inserted as exact points of the branch.
    monitor_targets : mapping str -> sequence of float
        Monitor values inserted as exact points of the branch.
    stop_at_targets : bool
        End the branch (``StopReason.TARGET_REACHED``) once every target value has been
        reached at least once.
    adapt : None or callable
        ``adapt(u, p, tangent, theta)`` with ``tangent`` of length n + 1; returns ``None`` or
        ``(problem, u, tangent_u, theta)`` (``tangent_u`` may be ``None``).  The engine
        re-converges at fixed p on the returned problem and continues.
    adapt_every : int
        Call ``adapt`` every this many accepted steps (0: never periodically).
    needs_adaptation : None or callable
        ``needs_adaptation(u, p, theta) -> bool``; when it returns True after an accepted step
        ``adapt`` is called.
    point_callback : None or callable
        ``point_callback(u, p, theta) -> dict[str, float] | None`` recorded with every point.
        Any user callable may raise :class:`continuation.StopContinuation` to end the branch
        (``StopReason.CALLBACK``).
    permc_spec : str
        Column ordering of ``scipy.sparse.linalg.splu`` (fixed for a run).
    chord : bool
        Corrector reuses its factorisation while the Newton updates contract (chord method,
        as in AUTO-07p); special points are always located with full Newton.
    verbose : bool
        Print one line per accepted step.

    Notes
    -----
    The dataclass is frozen; use :meth:`replace` (or ``dataclasses.replace``) to derive
    modified options, which are validated again.
    """

    ds: float = 0.01
    ds_min: float = 1e-8
    ds_max: float = 0.1
    ds_growth: float = 1.5
    ds_shrink: float = 0.5
    easy_newton_iterations: int = 3
    max_steps: int = 1000
    p_min: float = -math.inf
    p_max: float = math.inf
    newton_tol: float = 1e-10
    newton_step_tol: float = 1e-8
    newton_max_iter: int = 10
    start_max_iter: int = 50
    locate_tol: float = 1e-10
    locate_max_iter: int = 25
    bisection_tol: float = 1e-10
    bisection_max_iter: int = 80
    max_angle: float = 30.0
    max_step_ratio: float = 0.5
    u_weights: Any = None
    p_weight: float = 1.0
    initial_tangent: Optional[Sequence[float]] = None
    detect_folds: bool = True
    detect_branch_points: bool = True
    fold_monitors: Sequence[str] = ()
    stop_events: Any = frozenset()
    p_targets: Sequence[float] = ()
    monitor_targets: Mapping[str, Sequence[float]] = field(default_factory=dict)
    stop_at_targets: bool = False
    adapt: Optional[Callable] = None
    adapt_every: int = 0
    needs_adaptation: Optional[Callable] = None
    point_callback: Optional[Callable] = None
    permc_spec: str = "COLAMD"
    chord: bool = True
    verbose: bool = False

    def __post_init__(self) -> None:
        # frozen dataclass: normalised values are stored with object.__setattr__
        object.__setattr__(self, "ds", _check_positive("ds", self.ds))
        object.__setattr__(self, "ds_min", _check_positive("ds_min", self.ds_min))
        object.__setattr__(self, "ds_max", _check_positive("ds_max", self.ds_max))
        if self.ds_min > self.ds_max:
            _fail("ds_min", f"must not exceed ds_max={self.ds_max!r}", self.ds_min)
        if not (self.ds_min <= self.ds <= self.ds_max):
            _fail("ds", f"must lie in [ds_min, ds_max] = [{self.ds_min!r}, {self.ds_max!r}]", self.ds)
        object.__setattr__(self, "ds_growth", _check_positive("ds_growth", self.ds_growth))
        if self.ds_growth < 1.0:
            _fail("ds_growth", "must be >= 1", self.ds_growth)
        object.__setattr__(self, "ds_shrink", _check_positive("ds_shrink", self.ds_shrink))
        if self.ds_shrink >= 1.0:
            _fail("ds_shrink", "must lie in (0, 1)", self.ds_shrink)
        object.__setattr__(self, "easy_newton_iterations",
                           _check_int("easy_newton_iterations", self.easy_newton_iterations, 0))
        object.__setattr__(self, "max_steps", _check_int("max_steps", self.max_steps, 0))

        for name in ("p_min", "p_max"):
            value = getattr(self, name)
            try:
                value = float(value)
            except (TypeError, ValueError):
                _fail(name, "must be a number (or +-inf)", getattr(self, name))
            if math.isnan(value):
                _fail(name, "must not be NaN", value)
            object.__setattr__(self, name, value)
        if not self.p_min < self.p_max:
            _fail("p_min", f"must be smaller than p_max={self.p_max!r}", self.p_min)

        for name in ("newton_tol", "newton_step_tol", "locate_tol", "bisection_tol"):
            object.__setattr__(self, name, _check_positive(name, getattr(self, name)))
        for name in ("newton_max_iter", "start_max_iter", "locate_max_iter", "bisection_max_iter"):
            object.__setattr__(self, name, _check_int(name, getattr(self, name), 1))

        object.__setattr__(self, "max_angle", _check_positive("max_angle", self.max_angle))
        if self.max_angle > 180.0:
            _fail("max_angle", "must be an angle in degrees in (0, 180]", self.max_angle)
        object.__setattr__(self, "max_step_ratio", _check_positive("max_step_ratio", self.max_step_ratio))

        if self.u_weights is not None:
            weights = np.asarray(self.u_weights, dtype=float)
            if weights.ndim > 1 or weights.size == 0 or not np.all(np.isfinite(weights)) or np.any(weights <= 0):
                _fail("u_weights", "must be None, a positive float or a 1-D array of positive floats",
                      self.u_weights)
            object.__setattr__(self, "u_weights", float(weights) if weights.ndim == 0 else weights.copy())
        object.__setattr__(self, "p_weight", _check_positive("p_weight", self.p_weight))

        if self.initial_tangent is not None:
            tangent = np.asarray(self.initial_tangent, dtype=float)
            if tangent.ndim != 1 or tangent.size < 2 or not np.all(np.isfinite(tangent)) \
                    or not np.any(tangent != 0.0):
                _fail("initial_tangent", "must be a finite nonzero 1-D array of length n + 1",
                      self.initial_tangent)
            object.__setattr__(self, "initial_tangent", tangent.copy())

        for name in ("detect_folds", "detect_branch_points", "stop_at_targets", "verbose", "chord"):
            if not isinstance(getattr(self, name), (bool, np.bool_)):
                _fail(name, "must be a bool", getattr(self, name))
            object.__setattr__(self, name, bool(getattr(self, name)))

        if isinstance(self.fold_monitors, str):
            object.__setattr__(self, "fold_monitors", (self.fold_monitors,))
        try:
            object.__setattr__(self, "fold_monitors", tuple(self.fold_monitors))
        except TypeError:
            _fail("fold_monitors", "must be a sequence of monitor names", self.fold_monitors)
        if not all(isinstance(name, str) for name in self.fold_monitors):
            _fail("fold_monitors", "must contain monitor names (str)", self.fold_monitors)

        if isinstance(self.stop_events, str):
            object.__setattr__(self, "stop_events", {self.stop_events})
        try:
            object.__setattr__(self, "stop_events", frozenset(self.stop_events))
        except TypeError:
            _fail("stop_events", "must be a set of event names", self.stop_events)
        if not all(isinstance(name, str) for name in self.stop_events):
            _fail("stop_events", "must contain event names (str)", self.stop_events)

        object.__setattr__(self, "p_targets", _check_finite_values("p_targets", self.p_targets))
        if not isinstance(self.monitor_targets, Mapping):
            _fail("monitor_targets", "must be a mapping monitor name -> sequence of values",
                  self.monitor_targets)
        targets = {}
        for name, values in self.monitor_targets.items():
            if not isinstance(name, str):
                _fail("monitor_targets", "keys must be monitor names (str)", name)
            targets[name] = _check_finite_values(f"monitor_targets[{name!r}]", values)
        object.__setattr__(self, "monitor_targets", targets)

        _check_callable("adapt", self.adapt)
        _check_callable("needs_adaptation", self.needs_adaptation)
        _check_callable("point_callback", self.point_callback)
        object.__setattr__(self, "adapt_every", _check_int("adapt_every", self.adapt_every, 0))
        if self.adapt is None and (self.adapt_every > 0 or self.needs_adaptation is not None):
            _fail("adapt", "must be given when adapt_every > 0 or needs_adaptation is set", self.adapt)

        if self.permc_spec not in PERMC_SPECS:
            _fail("permc_spec", f"must be one of {PERMC_SPECS}", self.permc_spec)

    def replace(self, **changes) -> "ContinuationOptions":
        """A validated copy with some options changed (the options are immutable)."""
        return dataclasses.replace(self, **changes)

    @property
    def cos_max_angle(self) -> float:
        """Cosine of ``max_angle`` (the tangent-angle test compares cosines)."""
        return math.cos(math.radians(self.max_angle))
