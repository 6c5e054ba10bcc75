"""Results of a continuation run: points, special points, the branch and why it ended."""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from enum import Enum
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Sequence, Union

import numpy as np

from ._typing import FloatArray, IntArray

if TYPE_CHECKING:
    import xarray

    from .problem import Problem

__all__ = ["StopReason", "StopContinuation", "SpecialKind", "SpecialLabel", "SpecialPoint", "BranchPoint",
           "Branch", "SPECIAL_KINDS"]


class SpecialKind(str, Enum):
    """Kinds of special points (a ``str`` enum: ``SpecialKind.FOLD == "fold"``)."""

    FOLD = "fold"                  #: limit point of p (name 'p') or of a fold monitor (its name)
    EVENT = "event"                #: zero of a problem event (the event name)
    TARGET = "target"              #: a p or monitor value of the options (name 'p' or the monitor)
    BRANCH_POINT = "branch_point"  #: sign change of det [[F_u, F_p], [t^T]] (name 'branch_point')
    BOUND = "bound"                #: p_min or p_max reached (name 'p_min' / 'p_max')

    def __str__(self) -> str:
        return self.value


#: Kinds of special points (their string values).
SPECIAL_KINDS = tuple(kind.value for kind in SpecialKind)


class StopReason(str, Enum):
    """Why a branch ended (AUTO-style distinct end codes); the details are in
    :attr:`Branch.stop_message`."""

    MAX_STEPS = "max_steps"                  #: options.max_steps accepted steps done
    PARAMETER_BOUND = "parameter_bound"      #: left [p_min, p_max]; the bound is the last point
    EVENT = "event"                          #: a stop event was reached; it is the last point
    STEP_TOO_SMALL = "step_too_small"        #: corrector/guard failed at ds_min
    SINGULAR = "singular"                    #: singular Jacobian, cannot continue
    CALLBACK = "callback"                    #: a user callable raised StopContinuation
    TARGET_REACHED = "target_reached"        #: all targets reached (stop_at_targets) / sweep done
    START_FAILED = "start_failed"            #: no convergence at the starting parameter
    ADAPTATION_FAILED = "adaptation_failed"  #: no convergence after an adaptation

    def __str__(self) -> str:
        return self.value


class StopContinuation(Exception):
    """Raise from a user callable (point_callback, adapt, needs_adaptation) to end the branch
    with :attr:`StopReason.CALLBACK`; the exception message becomes the stop message."""


class RejectSpecialPoint(Exception):
    """Raise from the ``polish`` hook when a located special point is an artefact of the
    discretisation (a finer one does not confirm it).

    The engine drops the special points recorded in that step, calls the ``adapt`` hook at the
    step's start (the hook should refine: the one raising knows what it rejected), and retries
    the step with a shorter arclength step.  After :data:`MAX_REJECTIONS` rejections in a row
    the branch ends with :attr:`StopReason.CALLBACK` and the message of the last one.
    """


#: rejections of special points in a row (no accepted step between them) before the branch ends
MAX_REJECTIONS = 4


@dataclass(frozen=True)
class SpecialLabel:
    """What a special point is, where it was located and how precisely (immutable).

    ``BranchPoint.special`` is a ``SpecialLabel`` for special points and ``None`` for
    regular points; test it by its fields (:meth:`matches`), not by its :attr:`label` string.

    Attributes
    ----------
    kind : SpecialKind
    name : str
        'p' or the monitor name for folds and targets, the event name for events,
        'branch_point' for branch points, 'p_min' / 'p_max' for bounds.
    value : float or None
        The target value (targets) or the bound (bounds); None otherwise.
    p : float
        Parameter at which the point was located.
    arclength : float
        Arclength offset of the point from the previous regular point of the branch.
    residual_norm : float
        max|F| at the located point.
    located : bool
        False if the location failed (the point is then the best available solution, e.g.
        the end of the bisection bracket; ``SpecialPoint.message`` says why).
    """

    kind: SpecialKind
    name: str
    value: Optional[float] = None
    p: float = math.nan
    arclength: float = math.nan
    residual_norm: float = math.nan
    located: bool = True

    def __post_init__(self) -> None:
        object.__setattr__(self, "kind", SpecialKind(self.kind))

    @property
    def label(self) -> str:
        """'kind:name', with '=value' for targets ('target:pressure=0.01', 'fold:p', 'bound:p_max')."""
        if self.kind is SpecialKind.TARGET and self.value is not None:
            return f"{self.kind.value}:{self.name}={self.value:g}"
        return f"{self.kind.value}:{self.name}"

    def matches(self, kind: Union[SpecialKind, str], name: Optional[str] = None) -> bool:
        """True for this kind (and name, when given); ``kind`` may be given by its value ('fold')."""
        return self.kind == kind and (name is None or self.name == name)

    def __str__(self) -> str:
        return self.label


@dataclass
class SpecialPoint:
    """A located special point (also stored as a point of the branch at ``index``).

    Attributes
    ----------
    special : SpecialLabel
        Kind, name, target value, location and precision (also ``points[index].special``).
    index : int
        Index of the point in the branch.
    u : array
    p : float
    monitors : dict
    tangent : array (n + 1,)
    message : str
        How the point was located (or why the location failed).
    newton_iterations : int
        Iterations of the locating solve (or number of bisection trials).
    extra : dict
        Kind-specific data, e.g. null vectors at a fold.
    """

    special: SpecialLabel
    index: int
    u: FloatArray
    p: float
    monitors: Dict[str, float]
    tangent: FloatArray
    message: str = ""
    newton_iterations: int = 0
    extra: Dict[str, Any] = field(default_factory=dict)

    @property
    def kind(self) -> SpecialKind:
        return self.special.kind

    @property
    def name(self) -> str:
        """'p' or the monitor name (folds, targets), the event name, 'branch_point', 'p_min' / 'p_max'."""
        return self.special.name

    @property
    def value(self) -> Optional[float]:
        """Target value (targets), bound (bounds), else None."""
        return self.special.value

    @property
    def located(self) -> bool:
        return self.special.located

    @property
    def residual_norm(self) -> float:
        """max|F| at the point."""
        return self.special.residual_norm

    @property
    def label(self) -> str:
        """'kind:name' ('kind:name=value' for targets)."""
        return self.special.label

    def summary(self) -> Dict[str, Any]:
        """JSON-friendly summary (no arrays)."""
        return {"kind": self.kind.value, "name": self.name, "value": self.value, "label": self.label,
                "index": int(self.index), "p": float(self.p), "located": bool(self.located),
                "message": self.message, "residual_norm": float(self.residual_norm),
                "monitors": {k: float(v) for k, v in self.monitors.items()}}


@dataclass
class BranchPoint:
    """One point of a branch (regular or special).

    Attributes
    ----------
    u : array (n,)
        n may differ between points after an adaptation.
    p : float
    tangent : array (n + 1,)
        Unit tangent in the arclength metric, oriented along the branch.
    monitors : dict str -> float
    det_sign_jacobian : int
        sign det F_u.
    det_sign_augmented : int
        sign det [[F_u, F_p], [t^T]] (changes at branch points, not at folds).
    det_sign_monitors : dict str -> int
        sign det [[F_u, F_p], [m_u, m_p]] for every fold monitor m.
    newton_iterations : int
    step_size : float
        Arclength step that produced the point (for a special point: its arclength offset
        from the previous regular point).
    residual_norm : float
    callback_values : dict str -> float
        Scalar values returned by the ``point_callback`` hook.
    arrays : dict str -> array
        Array values returned by the ``point_callback`` hook (e.g. a profile).
    monitor_slopes : dict str -> float
        d(monitor)/ds along the unit tangent, for every differentiable monitor.
    special : SpecialLabel or None
        None for a regular point, else what the special point is (kind, name, value, ...).
    problem_index : int
        Index into :attr:`Branch.problems` of the problem the point solves.
    theta : array
    """

    u: FloatArray
    p: float
    tangent: FloatArray
    monitors: Dict[str, float]
    det_sign_jacobian: int
    det_sign_augmented: int
    det_sign_monitors: Dict[str, int]
    newton_iterations: int
    step_size: float
    residual_norm: float
    callback_values: Dict[str, float] = field(default_factory=dict)
    special: Optional[SpecialLabel] = None
    problem_index: int = 0
    theta: Optional[FloatArray] = None
    arrays: Dict[str, FloatArray] = field(default_factory=dict)
    monitor_slopes: Dict[str, float] = field(default_factory=dict)

    @property
    def label(self) -> str:
        """'' for a regular point, else the special point's label ('fold:p', 'target:p=2', ...)."""
        return "" if self.special is None else self.special.label

    def is_special(self, kind: Union[SpecialKind, str, None] = None, name: Optional[str] = None) -> bool:
        """True for a special point (of this kind, and name, when given)."""
        if self.special is None:
            return False
        return kind is None or self.special.matches(kind, name)


class Branch:
    """A continuation branch: all accepted (and inserted special) points plus the stop reason.

    Attributes
    ----------
    points : list of BranchPoint
    special_points : list of SpecialPoint
    stop_reason : StopReason
    stop_message : str
    statistics : dict
        Counters: 'steps_accepted', 'retries' (step-size reductions), 'rejected_newton',
        'rejected_singular', 'rejected_angle', 'rejected_distance' (rejections by cause),
        'newton_iterations' (corrector iterations, all attempts), 'special_points',
        'location_failures', 'adaptations'.
    timing : dict
        Wall-clock seconds: 'total', 'start', 'steps', 'location', 'adaptation', 'per_step'.
    problems : list of Problem
        Problems the points solve (more than one after adaptations).
    """

    def __init__(self, problems: Optional[Sequence[Problem]] = None):
        self.points: List[BranchPoint] = []
        self.special_points: List[SpecialPoint] = []
        self.stop_reason: Optional[StopReason] = None
        self.stop_message: str = ""
        self.statistics: Dict[str, float] = {}
        self.timing: Dict[str, float] = {}
        self.problems: List[Problem] = list(problems or [])

    # ------------------------------------------------------------------ arrays
    def __len__(self) -> int:
        return len(self.points)

    @property
    def p(self) -> FloatArray:
        """Parameter at every point."""
        return np.array([point.p for point in self.points], dtype=float)

    @property
    def u(self) -> List[FloatArray]:
        """u at every point (a list: lengths may differ after adaptations)."""
        return [point.u for point in self.points]

    @property
    def tangents(self) -> List[FloatArray]:
        """Unit tangent at every point (list of arrays of length n + 1)."""
        return [point.tangent for point in self.points]

    @property
    def monitors(self) -> Dict[str, FloatArray]:
        """Monitor name -> array over points."""
        names = list(self.points[0].monitors) if self.points else []
        return {name: np.array([pt.monitors.get(name, np.nan) for pt in self.points]) for name in names}

    @property
    def callback_values(self) -> Dict[str, FloatArray]:
        """point_callback key -> array over points (NaN where missing)."""
        names: List[str] = []
        for point in self.points:
            names += [key for key in point.callback_values if key not in names]
        return {name: np.array([pt.callback_values.get(name, np.nan) for pt in self.points], dtype=float)
                for name in names}

    @property
    def det_sign_jacobian(self) -> IntArray:
        """sign det F_u at every point."""
        return np.array([point.det_sign_jacobian for point in self.points], dtype=int)

    @property
    def det_sign_augmented(self) -> IntArray:
        """sign det [[F_u, F_p], [t^T]] at every point."""
        return np.array([point.det_sign_augmented for point in self.points], dtype=int)

    @property
    def det_sign_monitors(self) -> Dict[str, IntArray]:
        """Fold monitor -> sign det [[F_u, F_p], [m_u, m_p]] over points."""
        names = list(self.points[0].det_sign_monitors) if self.points else []
        return {name: np.array([pt.det_sign_monitors.get(name, 0) for pt in self.points], dtype=int)
                for name in names}

    @property
    def newton_iterations(self) -> IntArray:
        return np.array([point.newton_iterations for point in self.points], dtype=int)

    @property
    def step_size(self) -> FloatArray:
        return np.array([point.step_size for point in self.points], dtype=float)

    @property
    def residual_norm(self) -> FloatArray:
        return np.array([point.residual_norm for point in self.points], dtype=float)

    @property
    def special(self) -> List[Optional[SpecialLabel]]:
        """``BranchPoint.special`` at every point (None for regular points)."""
        return [point.special for point in self.points]

    @property
    def labels(self) -> List[str]:
        """'' for regular points, the label ('fold:p', 'target:p=2', ...) for special points."""
        return [point.label for point in self.points]

    @property
    def n_unknowns(self) -> IntArray:
        return np.array([point.u.size for point in self.points], dtype=int)

    def special_points_of_kind(self, kind: Union[SpecialKind, str], name: Optional[str] = None,
                               value: Optional[float] = None) -> List[SpecialPoint]:
        """Special points of a kind (and optionally a name and a target value), in branch order."""
        return [sp for sp in self.special_points if sp.special.matches(kind, name)
                and (value is None or sp.value == value)]

    @property
    def folds(self) -> List[SpecialPoint]:
        """Folds with respect to p (kind 'fold', name 'p')."""
        return self.special_points_of_kind(SpecialKind.FOLD, "p")

    @property
    def branch_points(self) -> List[SpecialPoint]:
        return self.special_points_of_kind(SpecialKind.BRANCH_POINT)

    # ------------------------------------------------------------------ export
    def to_dataset(self) -> xarray.Dataset:
        """xarray.Dataset with dimension ``point``.

        Variables: ``p``, one per monitor, ``det_sign_jacobian``, ``det_sign_augmented``,
        ``det_sign_fold_<monitor>``, ``step_size``, ``newton_iterations``, ``residual_norm``,
        ``n_unknowns``, ``problem_index``, ``special`` (the label string, '' for regular
        points), and the point-callback values
        (prefixed ``callback_`` on a name clash).  Attributes: ``stop_reason``,
        ``stop_message``, ``special_points`` (JSON list), ``statistics`` and ``timing`` (JSON).
        """
        import xarray as xr

        variables: Dict[str, Any] = {
            "p": ("point", self.p),
            "det_sign_jacobian": ("point", self.det_sign_jacobian.astype(np.int8)),
            "det_sign_augmented": ("point", self.det_sign_augmented.astype(np.int8)),
            "step_size": ("point", self.step_size),
            "newton_iterations": ("point", self.newton_iterations),
            "residual_norm": ("point", self.residual_norm),
            "n_unknowns": ("point", self.n_unknowns),
            "problem_index": ("point", np.array([pt.problem_index for pt in self.points], dtype=int)),
            "special": ("point", np.array(self.labels, dtype=str)),
        }
        for name, values in self.monitors.items():
            variables[name] = ("point", values)
        for name, signs in self.det_sign_monitors.items():
            variables[f"det_sign_fold_{name}"] = ("point", signs.astype(np.int8))
        for name, values in self.callback_values.items():
            key = name if name not in variables else f"callback_{name}"
            variables[key] = ("point", values)
        attrs = {
            "stop_reason": str(self.stop_reason) if self.stop_reason is not None else "",
            "stop_message": self.stop_message,
            "special_points": json.dumps([sp.summary() for sp in self.special_points]),
            "statistics": json.dumps(self.statistics),
            "timing": json.dumps(self.timing),
        }
        return xr.Dataset(variables, coords={"point": np.arange(len(self.points))}, attrs=attrs)

    def __repr__(self) -> str:
        kinds = ", ".join(sp.label for sp in self.special_points)
        return (f"Branch({len(self.points)} points, p in [{np.min(self.p) if self.points else np.nan:.6g}, "
                f"{np.max(self.p) if self.points else np.nan:.6g}], special=[{kinds}], "
                f"stop={self.stop_reason}: {self.stop_message})")
