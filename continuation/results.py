"""Results of a continuation run: points, special points, the branch and why it ended."""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from enum import Enum
from typing import Dict, List, Optional

import numpy as np

__all__ = ["StopReason", "StopContinuation", "SpecialPoint", "BranchPoint", "Branch", "SPECIAL_KINDS"]

#: Kinds of special points.
SPECIAL_KINDS = ("fold", "event", "target", "branch_point", "bound")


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


@dataclass
class SpecialPoint:
    """A located special point (also stored as a point of the branch at ``index``).

    Attributes
    ----------
    kind : str
        One of 'fold', 'event', 'target', 'branch_point', 'bound'.
    name : str
        'p' or the monitor name for folds, the event name, 'p=value' / 'monitor=value' for
        targets, 'branch_point', 'p_min' / 'p_max'.
    index : int
        Index of the point in the branch.
    u : array
    p : float
    monitors : dict
    tangent : array (n + 1,)
    residual_norm : float
        max|F| at the point.
    located : bool
        False if the location failed (``message`` says why; the point is then the best
        available solution, e.g. the end of the bisection bracket).
    message : str
    newton_iterations : int
        Iterations of the locating solve (or number of bisection trials).
    extra : dict
        Kind-specific data, e.g. null vectors at a fold.
    """

    kind: str
    name: str
    index: int
    u: np.ndarray
    p: float
    monitors: Dict[str, float]
    tangent: np.ndarray
    residual_norm: float
    located: bool = True
    message: str = ""
    newton_iterations: int = 0
    extra: dict = field(default_factory=dict)

    @property
    def label(self) -> str:
        """'kind:name'."""
        return f"{self.kind}:{self.name}"

    def summary(self) -> dict:
        """JSON-friendly summary (no arrays)."""
        return {"kind": self.kind, "name": self.name, "index": int(self.index), "p": float(self.p),
                "located": bool(self.located), "message": self.message,
                "residual_norm": float(self.residual_norm),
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
        Values returned by ``options.point_callback``.
    special : str
        '' for a regular point, else 'kind:name' of the special point.
    problem_index : int
        Index into :attr:`Branch.problems` of the problem the point solves.
    theta : array
    """

    u: np.ndarray
    p: float
    tangent: np.ndarray
    monitors: Dict[str, float]
    det_sign_jacobian: int
    det_sign_augmented: int
    det_sign_monitors: Dict[str, int]
    newton_iterations: int
    step_size: float
    residual_norm: float
    callback_values: Dict[str, float] = field(default_factory=dict)
    special: str = ""
    problem_index: int = 0
    theta: Optional[np.ndarray] = None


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

    def __init__(self, problems=None):
        self.points: List[BranchPoint] = []
        self.special_points: List[SpecialPoint] = []
        self.stop_reason: Optional[StopReason] = None
        self.stop_message: str = ""
        self.statistics: Dict[str, float] = {}
        self.timing: Dict[str, float] = {}
        self.problems = list(problems or [])

    # ------------------------------------------------------------------ arrays
    def __len__(self) -> int:
        return len(self.points)

    @property
    def p(self) -> np.ndarray:
        """Parameter at every point."""
        return np.array([point.p for point in self.points], dtype=float)

    @property
    def u(self) -> List[np.ndarray]:
        """u at every point (a list: lengths may differ after adaptations)."""
        return [point.u for point in self.points]

    @property
    def tangents(self) -> List[np.ndarray]:
        """Unit tangent at every point (list of arrays of length n + 1)."""
        return [point.tangent for point in self.points]

    @property
    def monitors(self) -> Dict[str, np.ndarray]:
        """Monitor name -> array over points."""
        names = list(self.points[0].monitors) if self.points else []
        return {name: np.array([pt.monitors.get(name, np.nan) for pt in self.points]) for name in names}

    @property
    def callback_values(self) -> Dict[str, np.ndarray]:
        """point_callback key -> array over points (NaN where missing)."""
        names: List[str] = []
        for point in self.points:
            names += [key for key in point.callback_values if key not in names]
        return {name: np.array([pt.callback_values.get(name, np.nan) for pt in self.points], dtype=float)
                for name in names}

    @property
    def det_sign_jacobian(self) -> np.ndarray:
        """sign det F_u at every point."""
        return np.array([point.det_sign_jacobian for point in self.points], dtype=int)

    @property
    def det_sign_augmented(self) -> np.ndarray:
        """sign det [[F_u, F_p], [t^T]] at every point."""
        return np.array([point.det_sign_augmented for point in self.points], dtype=int)

    @property
    def det_sign_monitors(self) -> Dict[str, np.ndarray]:
        """Fold monitor -> sign det [[F_u, F_p], [m_u, m_p]] over points."""
        names = list(self.points[0].det_sign_monitors) if self.points else []
        return {name: np.array([pt.det_sign_monitors.get(name, 0) for pt in self.points], dtype=int)
                for name in names}

    @property
    def newton_iterations(self) -> np.ndarray:
        return np.array([point.newton_iterations for point in self.points], dtype=int)

    @property
    def step_size(self) -> np.ndarray:
        return np.array([point.step_size for point in self.points], dtype=float)

    @property
    def residual_norm(self) -> np.ndarray:
        return np.array([point.residual_norm for point in self.points], dtype=float)

    @property
    def special(self) -> np.ndarray:
        """'' for regular points, 'kind:name' for special points."""
        return np.array([point.special for point in self.points], dtype=object)

    @property
    def n_unknowns(self) -> np.ndarray:
        return np.array([point.u.size for point in self.points], dtype=int)

    def special_points_of_kind(self, kind: str, name: Optional[str] = None) -> List[SpecialPoint]:
        """Special points of a kind (and optionally a name), in branch order."""
        return [sp for sp in self.special_points if sp.kind == kind and (name is None or sp.name == name)]

    @property
    def folds(self) -> List[SpecialPoint]:
        """Folds with respect to p (kind 'fold', name 'p')."""
        return self.special_points_of_kind("fold", "p")

    @property
    def branch_points(self) -> List[SpecialPoint]:
        return self.special_points_of_kind("branch_point")

    # ------------------------------------------------------------------ export
    def to_dataset(self):
        """xarray.Dataset with dimension ``point``.

        Variables: ``p``, one per monitor, ``det_sign_jacobian``, ``det_sign_augmented``,
        ``det_sign_fold_<monitor>``, ``step_size``, ``newton_iterations``, ``residual_norm``,
        ``n_unknowns``, ``problem_index``, ``special`` (string), and the point-callback values
        (prefixed ``callback_`` on a name clash).  Attributes: ``stop_reason``,
        ``stop_message``, ``special_points`` (JSON list), ``statistics`` and ``timing`` (JSON).
        """
        import xarray as xr

        variables = {
            "p": ("point", self.p),
            "det_sign_jacobian": ("point", self.det_sign_jacobian.astype(np.int8)),
            "det_sign_augmented": ("point", self.det_sign_augmented.astype(np.int8)),
            "step_size": ("point", self.step_size),
            "newton_iterations": ("point", self.newton_iterations),
            "residual_norm": ("point", self.residual_norm),
            "n_unknowns": ("point", self.n_unknowns),
            "problem_index": ("point", np.array([pt.problem_index for pt in self.points], dtype=int)),
            "special": ("point", np.array([pt.special for pt in self.points], dtype=str)),
        }
        for name, values in self.monitors.items():
            variables[name] = ("point", values)
        for name, values in self.det_sign_monitors.items():
            variables[f"det_sign_fold_{name}"] = ("point", values.astype(np.int8))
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
