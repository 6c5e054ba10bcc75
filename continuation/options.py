"""Options of the pseudo-arclength continuation engine.

All numerical knobs live in validated frozen dataclasses of numbers and flags:
:class:`ContinuationOptions` for a run, with two nested :class:`NewtonSettings` (the
corrector, ``options.newton``, and the location of special points, ``options.locate``).
Callables (point callback, adaptation) are not options: they are keyword arguments of
:func:`continuation.continuation` and :func:`continuation.steps`.

Validation happens in ``__post_init__`` so that a bad option fails immediately with an
:class:`~continuation.InvalidOptionError` (a ``ValueError``) whose message names the option,
e.g. ``ContinuationOptions.newton.tol must be a positive finite number, got 0.0``.  Checks
that need the problem (names of monitors and events, the length of ``initial_tangent``) are
done when the run starts.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from typing import Any, Callable, Collection, Dict, Mapping, NoReturn, Optional, Sequence, Tuple, Union

import numpy as np

from ._typing import ArrayLike, FloatArray
from .errors import InvalidOptionError

__all__ = ["ContinuationOptions", "NewtonSettings", "LocateSettings", "PERMC_SPECS"]

#: Column orderings accepted by :func:`scipy.sparse.linalg.splu`.
PERMC_SPECS = ("NATURAL", "MMD_ATA", "MMD_AT_PLUS_A", "COLAMD")


def _fail(owner: str, name: str, requirement: str, value: Any) -> NoReturn:
    raise InvalidOptionError(f"{owner}.{name} {requirement}, got {value!r}")


def _check_positive(owner: str, name: str, value: Any) -> float:
    try:
        number = float(value)
    except (TypeError, ValueError):
        _fail(owner, name, "must be a positive number", value)
    if not math.isfinite(number) or number <= 0.0:
        _fail(owner, name, "must be a positive finite number", value)
    return number


def _check_int(owner: str, name: str, value: Any, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)):
        _fail(owner, name, f"must be an integer >= {minimum}", value)
    if value < minimum:
        _fail(owner, name, f"must be an integer >= {minimum}", value)
    return int(value)


def _check_bool(owner: str, name: str, value: Any) -> bool:
    if not isinstance(value, (bool, np.bool_)):
        _fail(owner, name, "must be a bool", value)
    return bool(value)


def _check_finite_values(owner: str, name: str, values: Any) -> Tuple[float, ...]:
    try:
        numbers = tuple(float(v) for v in np.atleast_1d(np.asarray(values, dtype=float)))
    except (TypeError, ValueError):
        _fail(owner, name, "must be a sequence of finite numbers", values)
    if not all(math.isfinite(v) for v in numbers):
        _fail(owner, name, "must contain finite numbers only", values)
    return numbers


@dataclass(frozen=True)
class NewtonSettings:
    """Settings of a Newton iteration of the engine (validated, immutable).

    The defaults are those of the corrector, ``ContinuationOptions.newton`` (which also
    gives the tolerances of the start at fixed p0 and of the re-convergence after an
    adaptation).  :class:`LocateSettings` has the defaults of ``ContinuationOptions.locate``
    (the augmented Newton solves that locate folds, events, targets and bounds).

    Parameters
    ----------
    tol : float
        Tolerance on the max-norm of the residual (and of the constraint row).
    step_tol : float
        Tolerance on the max-norm of the last Newton update.  Both tests must hold (or the
        update must be below ``1e-2 step_tol`` with the residual within ``1e3 tol``: the
        rounding floor of an ill-conditioned system).
    max_iter : int
        Iteration limit (linear solves) of one solve.
    chord : bool
        Reuse the factorisation while the Newton updates contract by at least 4 (chord
        method, as in AUTO-07p); refactorise otherwise.

    Raises
    ------
    InvalidOptionError
        Naming the field, e.g. ``NewtonSettings.tol must be a positive finite number``
        (``ContinuationOptions.newton.tol ...`` when given as a mapping to the options).
    """

    tol: float = 1e-10
    step_tol: float = 1e-8
    max_iter: int = 10
    chord: bool = True

    def __post_init__(self) -> None:
        owner = type(self).__name__
        object.__setattr__(self, "tol", _check_positive(owner, "tol", self.tol))
        object.__setattr__(self, "step_tol", _check_positive(owner, "step_tol", self.step_tol))
        object.__setattr__(self, "max_iter", _check_int(owner, "max_iter", self.max_iter, 1))
        object.__setattr__(self, "chord", _check_bool(owner, "chord", self.chord))

    def replace(self, **changes: Any) -> NewtonSettings:
        """A validated copy with some fields changed."""
        return dataclasses.replace(self, **changes)


@dataclass(frozen=True)
class LocateSettings(NewtonSettings):
    """:class:`NewtonSettings` with the defaults of ``ContinuationOptions.locate``: full Newton
    (no chord) and up to 25 iterations for the augmented systems that locate special points."""

    tol: float = 1e-10
    step_tol: float = 1e-8
    max_iter: int = 25
    chord: bool = False


def _newton_field(name: str, value: Any, default: NewtonSettings) -> NewtonSettings:
    """Validate ``ContinuationOptions.<name>``: NewtonSettings, or a mapping of fields changed from
    ``default``."""
    if isinstance(value, NewtonSettings):
        return value
    if isinstance(value, Mapping):
        known = {f.name for f in dataclasses.fields(NewtonSettings)}
        unknown = sorted(set(value) - known)
        if unknown:
            _fail("ContinuationOptions", name, f"has no field(s) {unknown} (fields: {sorted(known)})", dict(value))
        try:
            return default.replace(**value)
        except InvalidOptionError as error:
            message = str(error).replace(f"{type(default).__name__}.", f"ContinuationOptions.{name}.", 1)
            raise InvalidOptionError(message) from None
    _fail("ContinuationOptions", name, f"must be a {type(default).__name__} (or a mapping of its fields)", value)


@dataclass(frozen=True)
class ContinuationOptions:
    """Numerical options of :func:`continuation`, :func:`steps` and :func:`natural_continuation`.

    Numbers and flags only; the callables of a run (``point_callback``, ``adapt``,
    ``needs_adaptation``) are keyword arguments of :func:`continuation` / :func:`steps`.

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
        The step grows when the corrector converged in at most this many iterations (two
        more with the chord corrector, which converges linearly).
    max_steps : int
        Maximal number of accepted continuation steps (located special points are extra).
    p_min, p_max : float
        Parameter window.  Leaving it locates the boundary exactly and stops the branch
        (``StopReason.PARAMETER_BOUND``).
    newton : NewtonSettings
        The corrector: tolerances on max|F| (and the arclength row) and on the last update,
        iteration limit per step, chord method.  Default ``NewtonSettings()``
        (``tol=1e-10, step_tol=1e-8, max_iter=10, chord=True``).  A mapping of fields to
        change from the default is accepted (``newton={"tol": 1e-9}``).
    start_max_iter : int
        Iteration limit of the Newton solves at fixed p (with the tolerances of ``newton``):
        the initial solve at ``p0`` and the re-convergence after an adaptation.
    locate : NewtonSettings
        The augmented Newton solves that locate folds, events, targets and bounds.  Default
        ``LocateSettings()`` (``tol=1e-10, step_tol=1e-8, max_iter=25, chord=False``); a
        mapping of fields to change from it is accepted.  The bisection trials (branch
        points, failed augmented solves) use the corrector with
        ``max(newton.max_iter, locate.max_iter)`` iterations.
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
        changes n, an array of the wrong length falls back to ``1 / n``); a callable
        ``u_weights(problem) -> array (n,)`` gives the weights of every problem the run meets
        (it follows adaptations that change the unknowns).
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
    adapt_every : int
        Call the ``adapt`` hook every this many accepted steps (0: never periodically).
    permc_spec : str
        Column ordering of ``scipy.sparse.linalg.splu`` (fixed for a run).

    Notes
    -----
    The dataclass is frozen; use :meth:`replace` (or ``dataclasses.replace``) to derive
    modified options, which are validated again.  Progress is reported through the
    ``logging`` loggers ``continuation.palc`` and ``continuation.natural`` (one DEBUG line
    per step, INFO for special points and the end of a branch).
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
    newton: NewtonSettings = field(default_factory=NewtonSettings)
    start_max_iter: int = 50
    locate: NewtonSettings = field(default_factory=LocateSettings)
    bisection_tol: float = 1e-10
    bisection_max_iter: int = 80
    max_angle: float = 30.0
    max_step_ratio: float = 0.5
    u_weights: Union[None, float, FloatArray, Callable[[Any], ArrayLike]] = None
    p_weight: float = 1.0
    initial_tangent: Optional[FloatArray] = None
    detect_folds: bool = True
    detect_branch_points: bool = True
    fold_monitors: Sequence[str] = ()
    stop_events: Collection[str] = frozenset()
    p_targets: Sequence[float] = ()
    monitor_targets: Mapping[str, Sequence[float]] = field(default_factory=dict)
    stop_at_targets: bool = False
    adapt_every: int = 0
    permc_spec: str = "COLAMD"

    def __post_init__(self) -> None:
        # frozen dataclass: normalised values are stored with object.__setattr__
        owner = "ContinuationOptions"

        def store(name: str, value: Any) -> None:
            object.__setattr__(self, name, value)

        store("ds", _check_positive(owner, "ds", self.ds))
        store("ds_min", _check_positive(owner, "ds_min", self.ds_min))
        store("ds_max", _check_positive(owner, "ds_max", self.ds_max))
        if self.ds_min > self.ds_max:
            _fail(owner, "ds_min", f"must not exceed ds_max={self.ds_max!r}", self.ds_min)
        if not (self.ds_min <= self.ds <= self.ds_max):
            _fail(owner, "ds", f"must lie in [ds_min, ds_max] = [{self.ds_min!r}, {self.ds_max!r}]", self.ds)
        store("ds_growth", _check_positive(owner, "ds_growth", self.ds_growth))
        if self.ds_growth < 1.0:
            _fail(owner, "ds_growth", "must be >= 1", self.ds_growth)
        store("ds_shrink", _check_positive(owner, "ds_shrink", self.ds_shrink))
        if self.ds_shrink >= 1.0:
            _fail(owner, "ds_shrink", "must lie in (0, 1)", self.ds_shrink)
        store("easy_newton_iterations", _check_int(owner, "easy_newton_iterations", self.easy_newton_iterations, 0))
        store("max_steps", _check_int(owner, "max_steps", self.max_steps, 0))

        for name in ("p_min", "p_max"):
            raw = getattr(self, name)
            try:
                value = float(raw)
            except (TypeError, ValueError):
                _fail(owner, name, "must be a number (or +-inf)", raw)
            if math.isnan(value):
                _fail(owner, name, "must not be NaN", value)
            store(name, value)
        if not self.p_min < self.p_max:
            _fail(owner, "p_min", f"must be smaller than p_max={self.p_max!r}", self.p_min)

        store("newton", _newton_field("newton", self.newton, NewtonSettings()))
        store("locate", _newton_field("locate", self.locate, LocateSettings()))
        store("bisection_tol", _check_positive(owner, "bisection_tol", self.bisection_tol))
        for name in ("start_max_iter", "bisection_max_iter"):
            store(name, _check_int(owner, name, getattr(self, name), 1))

        store("max_angle", _check_positive(owner, "max_angle", self.max_angle))
        if self.max_angle > 180.0:
            _fail(owner, "max_angle", "must be an angle in degrees in (0, 180]", self.max_angle)
        store("max_step_ratio", _check_positive(owner, "max_step_ratio", self.max_step_ratio))

        if self.u_weights is not None and not callable(self.u_weights):
            weights = np.asarray(self.u_weights, dtype=float)
            if weights.ndim > 1 or weights.size == 0 or not np.all(np.isfinite(weights)) or np.any(weights <= 0):
                _fail(owner, "u_weights", "must be None, a positive float or a 1-D array of positive floats",
                      self.u_weights)
            store("u_weights", float(weights) if weights.ndim == 0 else weights.copy())
        store("p_weight", _check_positive(owner, "p_weight", self.p_weight))

        if self.initial_tangent is not None:
            tangent = np.asarray(self.initial_tangent, dtype=float)
            if tangent.ndim != 1 or tangent.size < 2 or not np.all(np.isfinite(tangent)) \
                    or not np.any(tangent != 0.0):
                _fail(owner, "initial_tangent", "must be a finite nonzero 1-D array of length n + 1",
                      self.initial_tangent)
            store("initial_tangent", tangent.copy())

        for name in ("detect_folds", "detect_branch_points", "stop_at_targets"):
            store(name, _check_bool(owner, name, getattr(self, name)))

        monitors: Any = self.fold_monitors
        if isinstance(monitors, str):
            monitors = (monitors,)
        try:
            monitors = tuple(monitors)
        except TypeError:
            _fail(owner, "fold_monitors", "must be a sequence of monitor names", self.fold_monitors)
        if not all(isinstance(name, str) for name in monitors):
            _fail(owner, "fold_monitors", "must contain monitor names (str)", self.fold_monitors)
        store("fold_monitors", monitors)

        events: Any = self.stop_events
        if isinstance(events, str):
            events = {events}
        try:
            events = frozenset(events)
        except TypeError:
            _fail(owner, "stop_events", "must be a set of event names", self.stop_events)
        if not all(isinstance(name, str) for name in events):
            _fail(owner, "stop_events", "must contain event names (str)", self.stop_events)
        store("stop_events", events)

        store("p_targets", _check_finite_values(owner, "p_targets", self.p_targets))
        if not isinstance(self.monitor_targets, Mapping):
            _fail(owner, "monitor_targets", "must be a mapping monitor name -> sequence of values",
                  self.monitor_targets)
        targets: Dict[str, Tuple[float, ...]] = {}
        for name, values in self.monitor_targets.items():
            if not isinstance(name, str):
                _fail(owner, "monitor_targets", "keys must be monitor names (str)", name)
            targets[name] = _check_finite_values(owner, f"monitor_targets[{name!r}]", values)
        store("monitor_targets", targets)

        store("adapt_every", _check_int(owner, "adapt_every", self.adapt_every, 0))
        if self.permc_spec not in PERMC_SPECS:
            _fail(owner, "permc_spec", f"must be one of {PERMC_SPECS}", self.permc_spec)

    def replace(self, **changes: Any) -> ContinuationOptions:
        """A validated copy with some options changed (the options are immutable)."""
        return dataclasses.replace(self, **changes)

    @property
    def cos_max_angle(self) -> float:
        """Cosine of ``max_angle`` (the tangent-angle test compares cosines)."""
        return math.cos(math.radians(self.max_angle))
