"""Droploon branches: pseudo-arclength continuation of the pressure-deformation relation.

``shells.trace(scene)`` traces the equilibria through the reference state lambda_A = 1 by
inflation up to ``stretch_max`` and by deflation down to the critical stretch where
DeltaP_hat -> 0, with the generic engine of the ``continuation`` package.  The continuation
parameter is the prescribed area stretch (the BVP's area control); the pressure, the volume
and the apex stress are monitors.  Limit points of the pressure (the pressure maximum, a fold
under pressure control) and of the volume (folds under volume control) are located on the
augmented system by the engine.  The mesh is adapted during the continuation so that the a
posteriori error estimate of every point stays below ``tol``.

Stability (axisymmetric perturbations only; non-axisymmetric wrinkling and buckling are
outside the model):

* under volume control a state is stable iff the sign of the determinant of the
  volume-controlled Jacobian equals its sign at the reference state (which is stable: it
  minimises the energy at fixed volume); the sign changes where an eigenvalue of the second
  variation crosses zero;
* under pressure control a state is stable iff it is stable under volume control and
  dDeltaP/dV > 0 along the branch (the Schur complement of the enthalpy Hessian).
"""
from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Dict, Optional

import numpy as np

from continuation import (
    Branch,
    ContinuationOptions,
    ExternalProblem,
    LocateSettings,
    NewtonSettings,
    Problem,
    RejectSpecialPoint,
    SpecialKind,
    continuation,
    steps,
)
from continuation.collocation import prolongate
from continuation.collocation.problem import CollocationFunctions
from continuation.forked import ForkedRun, can_fork

from .algebraic import consistent_algebraic
from .collocation import adapted_nodes, compiled_bvp
from .measures import recorded_measures
from .mesh import Discretisation, graded_mesh
from .model import shape_model
from .profile import profile_on_grid
from .scene import Scene
from .solve import (
    DEFAULT_DISCRETISATION,
    Discretised,
    area_stretch_derivative,
    estimate_errors_at,
    pressure_extremum_near,
    solve_discretised,
    tension_zero_near,
)
from .table import Table

if TYPE_CHECKING:
    import xarray as xr

__all__ = ["trace", "Trace", "BranchSettings", "continue_to"]


@dataclass(frozen=True)
class BranchSettings:
    """Settings of :func:`trace` (validated).

    Attributes
    ----------
    stretch_max : float
        Inflation ends at this area stretch (located exactly).
    deflate : bool
        Also trace the deflation branch down to the critical stretch.
    stretch_values : tuple of float
        Area stretches inserted as exact points (for point-by-point comparisons).
    pressure_stop : float
        Deflation stops when DeltaP_hat (or the apex stress) falls to this value (> 0).
    tol : float
        Absolute tolerance on the estimated error of DeltaP_hat at every point.
    ds, ds_max : float
        Initial and largest continuation step (arclength in (u / sqrt(n), lambda_A)).
    adapt_every : int
        Re-equidistribute the mesh every this many steps (and whenever the error estimate
        exceeds ``tol``).
    max_intervals : int
        Upper bound of the number of mesh intervals.
    profile_points : int
        Number of s0 points of the stored profiles.
    newton_max_iter : int
        Corrector iteration limit of a continuation step (a failing corrector shrinks the step).
    """

    stretch_max: float = 4.0
    deflate: bool = True
    stretch_values: tuple = ()
    pressure_stop: float = 1e-6
    tol: float = 1e-8
    ds: float = 0.05
    ds_max: float = 0.25
    adapt_every: int = 8
    max_intervals: int = 160
    max_steps: int = 3000
    profile_points: int = 201
    newton_max_iter: int = 10

    def __post_init__(self):
        for name in ("stretch_max", "pressure_stop", "tol", "ds", "ds_max"):
            value = float(getattr(self, name))
            if not math.isfinite(value) or value <= 0:
                raise ValueError(f"{name} must be a finite number > 0, got {getattr(self, name)!r}")
            object.__setattr__(self, name, value)
        if self.stretch_max <= 1.0:
            raise ValueError(f"stretch_max must exceed 1 (the reference state), got {self.stretch_max!r}")
        object.__setattr__(self, "stretch_values", tuple(float(v) for v in self.stretch_values))
        for name in ("adapt_every", "max_intervals", "max_steps", "profile_points", "newton_max_iter"):
            value = getattr(self, name)
            if not isinstance(value, (int, np.integer)) or value < (0 if name == "adapt_every" else 2):
                raise ValueError(f"{name} must be an integer >= {0 if name == 'adapt_every' else 2}, got {value!r}")


# ---------------------------------------------------------------------------- problems
_PROBLEMS: dict = {}


def branch_events(model, pressure_stop: float) -> Dict[str, tuple]:
    """The events of a branch of ``model``: {name: (observable, value at which it fires)}."""
    events = {
        "pressure_low": ("pressure", pressure_stop),
        # the apex stress is ~ DeltaP_hat R near the critical stretch: stop only well below
        "apex_stress_low": ("apex_stress", 0.1 * pressure_stop),
        # a membrane without bending stiffness cannot carry compression (it wrinkles): the
        # branch ends where the smallest tension on the contour reaches zero
        "compression_onset": ("min_tension", 0.0),
    }
    if not model.local:
        # a uniform tension sigma vanishes only where DeltaP_hat = sigma / R does, so
        # pressure_low always ends the branch first; the compression event would only be
        # located (expensively, in vain) at the singular tension-free state beyond it
        del events["compression_onset"]
    return events


class DroploonProblems:
    """The continuation problems of one scene, one per number of intervals (cached).

    The residual is F(u, p, theta) with u the collocation unknowns, p = lambda_A and theta the
    BVP parameter vector of area control without its ``target`` field (the last one), which is p.
    """

    def __init__(self, scene: Scene, discretisation: Discretisation, pressure_stop: float):
        self.scene = scene
        self.base = discretisation
        self.pressure_stop = pressure_stop
        self._recent: dict = {}  # nodes (bytes) -> Discretised (see discretised)
        #: the declared shape model (names and descriptions of the observables)
        self.model = shape_model(scene.model)

    #: the tension-like unknowns (sigma_s, the uniform tension) and the pressure are weighted down in
    #: the arclength by s^2, s = max(1, |dDeltaP_hat/dlambda_A| at the reference / STRESS_RATIO):
    #: they grow like alpha, and for a stiff skin they would set every step (Hooke alpha = 1e3
    #: took 3000 steps of Delta lambda_A ~ 7e-4 to reach lambda_A = 3).  Below the ratio (alpha
    #: <~ 30) the metric is the engine's default (the baseline branches are unchanged).
    STRESS_RATIO = 30.0
    STRESS_UNKNOWNS = ("sigma_s", "tension", "pressure")

    def arclength_weights(self, start: Discretised, u0: np.ndarray):
        """The engine's ``u_weights`` for this scene: None (the default 1/n) or a callable of the problem."""
        slope = abs(float(area_stretch_derivative(start, u0, 1.0)[start.bvp.layout.global_position("pressure")]))
        scale = max(1.0, slope / self.STRESS_RATIO) if np.isfinite(slope) else 1.0
        if scale == 1.0:
            return None
        model, law, base = self.model, self.scene.model, self.base
        states = [i for i, name in enumerate(model.states) if name in self.STRESS_UNKNOWNS]
        globals_ = [i for i, name in enumerate(model.globals) if name in self.STRESS_UNKNOWNS]
        one = compiled_bvp(law, 1, base.degree, base.scheme).layout  # the per-interval block sizes

        def weights(problem) -> np.ndarray:
            intervals = (problem.n - one.n_x - one.n_g) // one.block
            lay = compiled_bvp(law, intervals, base.degree, base.scheme).layout
            z, y = np.ones((intervals, lay.n_x, lay.degree + 1)), np.ones((intervals, lay.n_y, lay.degree))
            end, g = np.ones(lay.n_x), np.ones(lay.n_g)
            z[:, states, :] = end[states] = scale
            g[globals_] = scale
            return 1.0 / (problem.n * lay.pack(z, y, end, g) ** 2)

        return weights

    def intervals_of(self, problem: Problem) -> int:
        """The number of intervals of one of :meth:`problem`'s problems (from its size)."""
        one = compiled_bvp(self.scene.model, 1, self.base.degree, self.base.scheme).layout
        return (problem.n - one.n_x - one.n_g) // one.block

    #: the Discretised of the meshes met last (a branch returns to its current mesh at every point)
    _RECENT = 8

    def discretised(self, nodes) -> Discretised:
        nodes = np.asarray(nodes, dtype=float)
        key = nodes.tobytes()
        recent = self._recent
        found = recent.get(key)
        if found is None:
            if len(recent) >= self._RECENT:
                recent.pop(next(iter(recent)))
            found = recent[key] = Discretised(self.scene, self.base.with_mesh(nodes), nodes.copy())
        return found

    def theta(self, discretised: Discretised) -> np.ndarray:
        full = discretised.theta("area_stretch", 1.0)
        target = discretised.bvp.parameters.slices["target"]
        assert target.stop == full.size, "the continuation parameter must be the last BVP parameter"
        return full[: target.start]

    def nodes(self, theta: np.ndarray) -> np.ndarray:
        """The mesh of a branch theta: the leading field, all but the model parameters (target excluded)."""
        bvp = compiled_bvp(self.scene.model, 2, self.base.degree, self.base.scheme)
        n_model = bvp.parameters.size - bvp.parameters.slices["mesh"].stop - 1
        return theta[: len(theta) - n_model]

    def problem(self, intervals: int) -> Problem:
        key = (type(self.scene.model), intervals, self.base.degree, self.base.scheme, self.pressure_stop)
        if key not in _PROBLEMS:  # shared by all traces of a law type (parameters are in theta)
            _PROBLEMS[key] = self._build(intervals)
        return _PROBLEMS[key]

    def _build(self, intervals: int) -> Problem:
        d = self.base
        bvp = compiled_bvp(self.scene.model, intervals, d.degree, d.scheme)
        # every declared observable is carried along the branch (lambda_A is the parameter itself)
        monitors = {name: name for name in bvp.observable_names if name != "area_stretch"}
        events = branch_events(self.scene.model, self.pressure_stop)
        functions = CollocationFunctions(bvp.kernel, intervals, "target", monitors, events, evaluator=bvp.block_evaluator)
        # static condensation of the collocation Jacobian for every (bordered) factorisation of
        # the engine: u is the BVP unknown vector, so J_u is the BVP Jacobian (same pattern)
        return ExternalProblem(functions, name=f"droploon N={intervals}", linear_solver=bvp.condensed_solver)


# ---------------------------------------------------------------------------- hooks
#: arrays with which a point traced in a forked child carries its refined solution to the parent,
#: which computes the point's profile and measures from it (and removes them)
DEFERRED = ("deferred_refined_mesh", "deferred_refined_w")


def _solve_carried(candidate: Discretised, control: str, target: float, start: np.ndarray, max_iter: int):
    """Newton on another mesh from a solution carried there (prolongated), to 1e-11.

    Near a tension-free state the carried algebraic unknowns leave residuals Newton cannot
    descend from: where it fails, again with them re-solved from the states
    (:func:`shells.algebraic.consistent_algebraic`).
    """
    sol = solve_discretised(candidate, control, target, start, tol=1e-11, max_iter=max_iter)
    if not sol.converged:
        sol = solve_discretised(candidate, control, target, consistent_algebraic(candidate, start), tol=1e-11,
                                max_iter=max_iter)
    return sol


class _MeshController:
    """Point callback (error estimate) and mesh adaptation for one branch."""

    def __init__(self, problems: DroploonProblems, settings: BranchSettings, progress=None, deferred: bool = False):
        self.problems = problems
        self.settings = settings
        #: leave the profile and the measures of every point to another process (:data:`DEFERRED`)
        self.deferred = deferred
        self.last_error = 0.0
        self.progress = progress
        #: (mesh, u, refined solution) of the last point whose refined problem was solved
        self._last_refined: Optional[tuple] = None
        #: lambda_A of the point before the last recorded one (a special point's step start)
        self._step_start = 1.0
        self._last_p = 1.0
        #: set when a rejected special point asks the next adaptation to refine
        self._refine_next = False
        ref = problems.scene.reference
        #: normalised arclengths of the recorded profiles (graded towards the rim)
        self.profile_grid = graded_mesh(settings.profile_points - 1, ref.rho, ref.length)

    def _profile(self, disc, u) -> dict:
        """The profile of a point on the common grid, recorded with it (``BranchPoint.arrays``)."""
        return {f"profile_{name}": values for name, values in profile_on_grid(disc, u, self.profile_grid).items()}

    def _records(self, disc, u, p: float, errors: dict) -> dict:
        """What a point records beyond its errors: its profile (arrays) and measures (scalars).

        Deferred: instead, the refined solution they are computed from (:data:`DEFERRED`), for
        :meth:`complete_deferred` in another process.
        """
        if self.deferred:
            refined = errors.get("refined")
            return {DEFERRED[0]: refined[0].nodes.copy() if refined is not None else np.zeros(0),
                    DEFERRED[1]: refined[1].copy() if refined is not None else np.zeros(0)}
        return self._measured(disc, u, p, errors)

    def _measured(self, disc, u, p: float, errors: dict) -> dict:
        """The profile and lambda_s^cap, s0*, Q, ... with their errors (shells.measures)."""
        return {**self._profile(disc, u), **recorded_measures(disc, u, p, errors)}

    def deferred_records(self, mesh, u, p: float, refined_mesh, refined_w) -> dict:
        """The records :meth:`_records` deferred, from the point and its refined solution (the same numbers)."""
        problems = self.problems
        disc = problems.discretised(mesh)
        errors: dict = {"outputs": disc.outputs(u, disc.theta("area_stretch", p)), "refined": None,
                        "refined_outputs": None}
        if len(refined_w):
            fine = problems.discretised(refined_mesh)
            errors["refined"] = (fine, refined_w)
            errors["refined_outputs"] = fine.outputs(refined_w, fine.theta("area_stretch", p))
        return self._measured(disc, u, p, errors)

    def complete_deferred(self, point, records: Optional[dict] = None) -> None:
        """Record in ``point`` what a deferred controller left out (``records``: computed already)."""
        if DEFERRED[0] not in point.arrays:
            return
        refined_mesh, refined_w = point.arrays.pop(DEFERRED[0]), point.arrays.pop(DEFERRED[1])
        if records is None:
            records = self.deferred_records(point.arrays["mesh"], point.u, point.p, refined_mesh, refined_w)
        for key, value in records.items():  # in the order the point callback records them
            if np.ndim(value) == 0:
                point.callback_values[key] = float(value)
            else:
                point.arrays[key] = np.asarray(value)

    #: relative part of the apex-stress tolerance (the apex is reported and must keep its sign)
    apex_rtol = 1e-4

    def _worst(self, errors: dict, apex_stress: float) -> float:
        """Errors in units of their tolerances: DeltaP_hat (absolute tol), apex stress (tol + apex_rtol |apex|)."""
        tol = self.settings.tol
        return max(errors["curve"] / tol, errors["apex_stress"] / (tol + self.apex_rtol * abs(apex_stress)))

    def _refined_start(self, disc, u):
        """A start for the refined problem at ``u``: the last point's refined solution moved by the change of u.

        None unless the last estimated point lies on the same mesh (then the refined meshes coincide).
        """
        last = self._last_refined
        if last is None or not np.array_equal(last[0], disc.nodes):
            return None
        _, u_last, w_fine_last = last
        return lambda fine: w_fine_last + disc.prolongate(u - u_last, fine)

    def point_callback(self, u, p, theta):
        self._step_start, self._last_p = self._last_p, float(p)
        disc = self.problems.discretised(self.problems.nodes(theta))
        errors = estimate_errors_at(disc, u, p, fine_start=self._refined_start(disc, u))
        if errors.get("refined") is not None:  # carried along the branch (see _refined_start)
            self._last_refined = (disc.nodes.copy(), u.copy(), errors["refined"][1])
        outputs = errors.get("outputs") or disc.outputs(u, disc.theta("area_stretch", p))
        self.last_error = self._worst(errors, outputs["apex_stress"])
        if outputs["min_tension"] < -self.settings.tol:
            # compression inside the meridian with positive pressure: an under-resolved corner
            # near the critical stretch (a spurious discrete state): force a refinement
            self.last_error = np.inf
        if self.progress is not None:
            self.progress(p)
        return {
            "error_estimate": errors["pressure"],
            "curve_error": errors["curve"],
            "area_stretch_error": errors["area_stretch"],
            "apex_stress_error": errors["apex_stress"],
            "volume_error": errors["volume_stretch"],
            "min_tension": outputs["min_tension"],
            "intervals": float(len(disc.nodes) - 1),
            "mesh": disc.nodes.copy(),  # the mesh is data carried with the point
            **self._records(disc, u, p, errors),
        }

    #: adapt when the estimated error exceeds this fraction of tol, down to ADAPT_TARGET: the
    #: margin keeps the next points (and the special points located on this mesh) within tol
    ADAPT_TRIGGER = 0.3
    ADAPT_TARGET = 0.1

    def needs_adaptation(self, u, p, theta):
        return not (self.last_error <= self.ADAPT_TRIGGER)

    def adapt(self, u, p, tangent, theta):
        problems = self.problems
        current = problems.discretised(problems.nodes(theta))
        intervals = len(current.nodes) - 1
        if self._refine_next:  # asked by a rejected special point (see _confirm_onset)
            self._refine_next = False
            intervals = min(self.settings.max_intervals, int(math.ceil(1.5 * intervals)))
        disc, w = current, u
        for _ in range(8):
            nodes = adapted_nodes(disc, w, intervals)
            candidate = problems.discretised(nodes)
            start = prolongate(disc, w, candidate)
            sol = _solve_carried(candidate, "area_stretch", p, start, max_iter=25)
            if not sol.converged:
                if intervals >= self.settings.max_intervals:
                    return None
                intervals = min(self.settings.max_intervals, int(math.ceil(1.5 * intervals)))
                continue
            error = self._worst(estimate_errors_at(candidate, sol.w, p), sol.apex_stress)
            disc, w = candidate, sol.w
            if error <= self.ADAPT_TARGET or intervals >= self.settings.max_intervals:
                break
            intervals = min(self.settings.max_intervals, int(math.ceil(1.5 * intervals)))
        self.last_error = 0.0
        tangent_u = prolongate(current, tangent[:-1], disc)
        return problems.problem(len(disc.nodes) - 1), w, tangent_u, problems.theta(disc)

    def polish(self, point, control: str, target: float, refine: bool = True) -> bool:
        """Re-solve a recorded point whose error estimate exceeds tol on adapted meshes, in place.

        Special points are located on the mesh of the step that found them; this brings their
        error within tol.  ``control``/``target`` say what defines the point (e.g. a pressure
        target is re-solved under pressure control; ``"pressure_extremum"`` re-locates a pressure
        fold near lambda_A = ``target``).  Returns True if the point was updated.
        """
        problems = self.problems
        disc = problems.discretised(problems.nodes(point.theta))
        w, intervals = point.u, len(disc.nodes) - 1
        best = None
        for _ in range(6):
            if refine:
                intervals = min(self.settings.max_intervals, int(math.ceil(1.5 * intervals)))
            refine = True
            candidate = problems.discretised(adapted_nodes(disc, w, intervals))
            start = prolongate(disc, w, candidate)
            if control == "pressure_extremum":  # a pressure fold: located again on the new mesh
                trial = pressure_extremum_near(candidate, start, target)
            elif control == "compression_onset":  # min tension = 0: located again on the new mesh
                trial = tension_zero_near(candidate, start, target, toward=self._step_start)
            else:
                trial = _solve_carried(candidate, control, target, start, max_iter=40)
            if trial is None or not trial.converged:
                continue  # try a finer mesh from the last good solution
            disc, w, sol = candidate, trial.w, trial
            errors = estimate_errors_at(disc, w, sol.area_stretch)
            best = errors
            located = control != "compression_onset" or self._onset_resolved(errors, sol.apex_stress)
            if (self._worst(errors, sol.apex_stress) <= 1.0 and located) or intervals >= self.settings.max_intervals:
                break
        if best is None:
            return False
        point.u, point.theta, point.p = w, problems.theta(disc), sol.area_stretch
        point.monitors = {name: sol.observables[name] for name in point.monitors}
        point.callback_values = dict(
            point.callback_values,
            error_estimate=errors["pressure"], curve_error=errors["curve"], area_stretch_error=errors["area_stretch"],
            apex_stress_error=errors["apex_stress"], volume_error=errors["volume_stretch"], intervals=float(intervals),
            min_tension=float(sol.min_tension),
        )
        records = self._records(disc, w, sol.area_stretch, errors)
        point.callback_values.update({key: float(v) for key, v in records.items() if np.ndim(v) == 0})
        # the tangent on the new mesh from the tangent system there (not prolongated: the
        # algebraic unknowns' part would be wrong, and with it e.g. dV/ds and the stability flags)
        slope_p = float(point.tangent[-1])
        point.tangent = np.append(area_stretch_derivative(disc, w, sol.area_stretch) * slope_p, slope_p)
        # what depends on the solution is recorded again for the polished point
        point.arrays.update({key: v for key, v in records.items() if np.ndim(v) != 0}, mesh=disc.nodes.copy())
        slopes = dict(zip(disc.bvp.observable_names,
                          disc.bvp.observable_gradients(w, np.append(point.theta, point.p)) @ point.tangent[:-1]))
        point.monitor_slopes = {name: float(slopes[name]) for name in point.monitor_slopes}
        point.special = dataclasses.replace(point.special, p=float(point.p))
        return True

    #: a compression onset whose refined solution has a smallest tension above this fraction of
    #: the apex tension is not confirmed: an under-resolved mesh crossed zero spuriously
    ONSET_CONFIRM = 1e-2
    #: a located onset is accepted when the refined solution's smallest tension is within this
    #: fraction of the apex tension of zero (else it is located again on finer meshes)
    ONSET_TOL = 1e-4

    def _onset_resolved(self, errors: dict, apex_stress: float) -> bool:
        refined = errors.get("refined_outputs")
        return refined is not None and abs(refined["min_tension"]) <= self.ONSET_TOL * abs(apex_stress)

    def _confirm_onset(self, point) -> dict:
        """Reject a compression onset that the refined mesh does not confirm (the engine then refines and retries).

        Near the critical stretch of a stiff skin (neo-Hooke alpha = 1e3) the smallest tension
        on a coarse mesh can cross zero where the resolved solution is in tension throughout.
        Returns the point's error estimates (:func:`shells.solve.estimate_errors_at`).
        """
        disc = self.problems.discretised(self.problems.nodes(point.theta))
        errors = estimate_errors_at(disc, point.u, point.p, fine_start=self._refined_start(disc, point.u))
        refined = errors.get("refined_outputs")
        if len(disc.nodes) - 1 >= self.settings.max_intervals:
            return errors  # nothing finer to try: kept as located
        if refined is None:  # the refined problem was not solved: unconfirmed, refine and retry
            self._refine_next = True
            raise RejectSpecialPoint(f"compression onset at lambda_A = {point.p:.10g} could not be confirmed: "
                                     f"the problem with every interval halved was not solved there")
        apex = abs(float(refined["apex_stress"]))
        if refined["min_tension"] > self.ONSET_CONFIRM * apex:
            self._refine_next = True
            raise RejectSpecialPoint(
                f"compression onset at lambda_A = {point.p:.10g} not confirmed: the smallest tension is "
                f"{refined['min_tension']:.3e} (apex {apex:.3e}) on the mesh with every interval halved")
        return errors

    def polish_special(self, point) -> None:
        """Engine hook: bring a special point whose error estimate exceeds tol within it (see :meth:`polish`)."""
        settings = self.settings
        if point.is_special(SpecialKind.EVENT, "compression_onset"):
            errors = self._confirm_onset(point)  # may raise RejectSpecialPoint
            if not self._onset_resolved(errors, errors["outputs"]["apex_stress"] if errors.get("outputs") else 1.0):
                self.polish(point, "compression_onset", point.p)
                return
        exact_stop = point.is_special(SpecialKind.EVENT, "pressure_low")  # pin the end exactly at DeltaP_hat = pressure_stop
        if point.callback_values.get("curve_error", 0.0) <= settings.tol and not exact_stop:
            return
        if exact_stop:
            self.polish(point, "pressure", settings.pressure_stop, refine=False)
        elif point.is_special(SpecialKind.TARGET, "pressure"):
            self.polish(point, "pressure", point.monitors["pressure"])
        elif point.is_special(SpecialKind.FOLD, "pressure"):
            self.polish(point, "pressure_extremum", point.p)
        elif (point.is_special(SpecialKind.TARGET, "p") or point.is_special(SpecialKind.BOUND)
              or point.is_special(SpecialKind.EVENT, "compression_onset")):  # (onset resolved, error > tol)
            self.polish(point, "area_stretch", point.p)


# ---------------------------------------------------------------------------- result
@dataclass
class Trace:
    """A traced droploon branch: the dataset and the raw engine branches.

    Attributes
    ----------
    dataset : xarray.Dataset
        Dimension ``point`` (ordered by increasing lambda_A from the deflation end to the
        inflation end) and ``s0`` for the profiles; see :func:`branch_dataset`.  Built on
        first access from :attr:`table`.
    table : shells.table.Table
        The same data as NumPy arrays (what the command line writes, without xarray).
    inflation, deflation : continuation.Branch
        The two engine branches from the reference state (deflation may be None).
    """

    scene: Scene
    settings: BranchSettings
    table: Table
    inflation: Branch
    deflation: Optional[Branch] = None
    elapsed: float = 0.0
    _dataset: Optional["xr.Dataset"] = field(default=None, repr=False)

    @property
    def dataset(self) -> "xr.Dataset":
        if self._dataset is None:
            self._dataset = self.table.to_xarray()
        return self._dataset

    def to_netcdf(self, path) -> None:
        """Write the branch to a netCDF file (what ``dataset.to_netcdf`` writes; needs no xarray)."""
        self.table.to_netcdf(path)

    @property
    def special_points(self) -> list:
        t = self.table
        return [(str(lbl), float(t["area_stretch"][i]), float(t["pressure"][i])) for i, lbl in enumerate(t["special"]) if lbl]

    #: stop reasons that end a branch where it was asked to end (the target, a stop event, a bound)
    COMPLETE_STOPS = ("parameter_bound", "event", "target_reached")

    def incomplete_ends(self) -> dict:
        """{'inflation'/'deflation': 'reason (message)'} for the branches that stopped short of their end."""
        out = {}
        for name, branch in (("inflation", self.inflation), ("deflation", self.deflation)):
            if branch is not None and str(branch.stop_reason) not in self.COMPLETE_STOPS:
                out[name] = f"{branch.stop_reason} ({branch.stop_message})"
        return out

    #: what the end of a deflation means, by its last special point
    DEFLATION_ENDS = {
        "pressure_stop": "DeltaP_hat -> 0: the stress-free critical stretch (extrapolated below)",
        "apex_stress_stop": "the apex stress -> 0 with DeltaP_hat: the critical stretch (extrapolated below)",
        "flat_disc_bound": "the flat disc spanning the capillary",
        "compression_onset": "the onset of compression (the skin would wrinkle): the end of the membrane model",
    }

    def warnings(self) -> list:
        """What a reader of the results must know: short ends, compression, failed error estimates."""
        ds, out = self.table, []
        for name, reason in self.incomplete_ends().items():
            out.append(f"the {name} stopped short of its requested end: {reason}")
        errors = ds["error_estimate"]
        bad = int(np.count_nonzero(~np.isfinite(errors)))
        if bad:
            out.append(f"{bad} point(s) have no finite error estimate (the refined solve failed there)")
        tol = ds.attrs.get("tolerance_pressure_error", np.nan)
        curve = np.nan_to_num(ds["curve_error"], nan=0.0)
        over = np.flatnonzero(curve > tol)
        if over.size:
            labels = [str(ds["special"][i]) or f"lambda_A={float(ds['area_stretch'][i]):.6g}" for i in over[:3]]
            out.append(f"{over.size} point(s) miss the tolerance {tol:g} (worst error estimate {float(curve.max()):.1e}, at "
                       + ", ".join(labels) + "): refine with a smaller tol or a finer discretisation")
        if "compression_note" in ds.attrs:
            out.append(ds.attrs["compression_note"])
        return out

    def summary(self) -> str:
        ds = self.table
        head = f"{self.scene.model.name} alpha={self.scene.model.alpha:g} rho={self.scene.capillary_ratio:g}: "
        area = ds["area_stretch"]
        if area.size == 0:
            lines = [head + f"no point computed in {self.elapsed:.2f} s"]
        else:
            lines = [
                head + f"{area.size} points in {self.elapsed:.2f} s, lambda_A in [{float(area.min()):.6g}, "
                f"{float(area.max()):.6g}], max error estimate {float(np.nanmax(ds['error_estimate'])):.1e}",
            ]
        for label, area_value, pressure in self.special_points:
            lines.append(f"  {label:<28s} lambda_A = {area_value:.10f}  DeltaP_hat = {pressure:.10f}")
        critical = ds.attrs.get("critical_area_stretch", float("nan"))
        if np.isfinite(critical):
            lines.append(
                f"  critical stretch (DeltaP_hat -> 0): lambda_A,c = {critical:.10f} "
                f"+- {ds.attrs['critical_area_stretch_error']:.1e}"
            )
        elif "critical_note" in ds.attrs:
            lines.append(f"  no critical stretch: {ds.attrs['critical_note']}")
        lines.append(f"  inflation: {ds.attrs['inflation_stop_reason']} ({ds.attrs['inflation_stop_message']})")
        if self.deflation is not None:
            lines.append(f"  deflation: {ds.attrs['deflation_stop_reason']} ({ds.attrs['deflation_stop_message']})")
            labels = [str(lbl) for lbl in ds["special"]]
            end = labels[0] if labels and ds["branch"][0] == "deflation" else ""
            if end in self.DEFLATION_ENDS:
                lines.append(f"  deflation reached {self.DEFLATION_ENDS[end]}")
        lines += [f"  warning: {text}" for text in self.warnings()]
        return "\n".join(lines)


# ---------------------------------------------------------------------------- tracing
def stop_events(model, direction: int) -> frozenset:
    """The events that end a branch of ``model`` in ``direction`` (only those its problem declares)."""
    return STOP_EVENTS[direction] & frozenset(branch_events(model, 1.0))


def _options(settings: BranchSettings, direction: int, flat: float, model, u_weights=None) -> ContinuationOptions:
    targets = tuple(v for v in settings.stretch_values if (v - 1.0) * direction > 0)
    common: Dict[str, Any] = dict(
        u_weights=u_weights,
        ds=settings.ds,
        ds_max=settings.ds_max,
        ds_min=1e-10,
        max_steps=settings.max_steps,
        newton=NewtonSettings(tol=1e-9, step_tol=1e-9, max_iter=settings.newton_max_iter),
        locate=LocateSettings(step_tol=1e-9),
        fold_monitors=("pressure", "volume_stretch"),
        p_targets=targets,
        stop_events=stop_events(model, direction),
        adapt_every=settings.adapt_every,
        permc_spec="NATURAL",
    )
    if direction > 0:
        return ContinuationOptions(p_max=settings.stretch_max, **common)
    pressure_targets = [v for v in (1e-2, 1e-3, 1e-4, 1e-5) if v > 3 * settings.pressure_stop]
    return ContinuationOptions(
        p_min=flat * (1.0 + 1e-9),
        monitor_targets={"pressure": pressure_targets},
        **common,
    )


#: events that end a branch: compression in both directions, low pressure on deflation
STOP_EVENTS = {+1: frozenset({"compression_onset"}),
               -1: frozenset({"pressure_low", "apex_stress_low", "compression_onset"})}


def trace(
    scene: Scene,
    *,
    stretch_max: float = 4.0,
    deflate: bool = True,
    stretch_values=(),
    pressure_stop: float = 1e-6,
    tol: float = 1e-8,
    discretisation: Discretisation = None,
    progress: bool = False,
    parallel: bool = False,
    **settings,
) -> Trace:
    """Trace the pressure-deformation branch of a droploon through its reference state.

    Parameters
    ----------
    scene : Scene
    stretch_max : float
        End of inflation (lambda_A, default 4).
    deflate : bool
        Also deflate down to the critical stretch (default True).
    stretch_values : sequence of float
        lambda_A values inserted as exact points.
    pressure_stop : float
        Deflation ends at DeltaP_hat = pressure_stop (> 0); the critical stretch (DeltaP_hat = 0)
        is then extrapolated from the exact points DeltaP_hat in {1e-3, 1e-4, 1e-5, pressure_stop}.
    tol : float
        Tolerance on the error estimate of DeltaP_hat at every point (mesh adaptation).
    discretisation : Discretisation, optional
        Starting discretisation (default :data:`shells.DEFAULT_DISCRETISATION`).
    progress : bool
        Show a progress bar (tqdm) over lambda_A.
    parallel : bool
        Trace the deflation in a forked process while this one traces the inflation (the two
        branches are independent; the results are the same bit for bit).  Used where the
        platform forks (Linux), two CPUs are available and this process may have children
        (not a daemonic pool worker); otherwise, or if the child fails, both run here.  Off by
        default: a library call should not fork behind its caller's back (``droploon trace``
        switches it on).
    **settings
        Further :class:`BranchSettings` fields (ds, ds_max, adapt_every, max_intervals, ...).

    Returns
    -------
    Trace
        Never raises for numerical failure: each branch end has a stop reason.
    """
    checked = BranchSettings(
        stretch_max=stretch_max, deflate=deflate, stretch_values=tuple(stretch_values),
        pressure_stop=pressure_stop, tol=tol, **settings,
    )
    with _single_blas_thread():
        return _trace(scene, checked, discretisation, progress, parallel)


#: the threadpoolctl controller of the BLAS libraries loaded (built once: a scan of the loaded
#: shared libraries costs ~1 ms, paid by every trace of a sweep before)
_BLAS_CONTROLLER: list = []


def _single_blas_thread():
    """One BLAS thread while tracing: the factorised systems are small, threads only compete.

    SciPy carries its own BLAS, loaded with scipy.linalg: it must be loaded before the limit is
    set, or the limit does not reach it.  The controller is built at the first trace; a BLAS
    library loaded after it (none of the package's own) is not limited.
    """
    import scipy.linalg.lapack  # noqa: F401

    if not _BLAS_CONTROLLER:
        from threadpoolctl import ThreadpoolController

        _BLAS_CONTROLLER.append(ThreadpoolController())
    return _BLAS_CONTROLLER[0].limit(limits=1, user_api="blas")


def _trace(scene: Scene, settings: BranchSettings, discretisation, progress, parallel: bool = False) -> Trace:
    started = time.perf_counter()
    base = discretisation or DEFAULT_DISCRETISATION
    problems = DroploonProblems(scene, base, settings.pressure_stop)
    start = Discretised(scene, base)
    u0 = start.guess(1.0)
    weights = problems.arclength_weights(start, u0)
    flat = scene.reference.flat_area_stretch

    def run(direction: int, report=None, emit=None) -> Branch:
        """One branch; with ``emit`` (in a forked child) the points' profiles and measures are
        left to the parent: every point, once final, is emitted with what they need."""
        controller = _MeshController(problems, settings, report, deferred=emit is not None)
        options = _options(settings, direction, flat, scene.model, weights)
        arguments = (problems.problem(len(start.nodes) - 1), u0, 1.0, options)
        hooks: Dict[str, Any] = dict(
            theta=problems.theta(start), direction=direction, point_callback=controller.point_callback,
            adapt=controller.adapt, needs_adaptation=controller.needs_adaptation, polish=controller.polish_special)
        if emit is None:
            return continuation(*arguments, **hooks)
        points = steps(*arguments, **hooks)
        for index, point in enumerate(points):
            if DEFERRED[0] in point.arrays:
                emit((index, point.p, point.u, point.arrays["mesh"], point.arrays[DEFERRED[0]], point.arrays[DEFERRED[1]]))
        return points.branch

    # the deflation in a forked child, forked before the progress bar exists (tqdm's monitor thread)
    child = None
    if parallel and settings.deflate and can_fork():
        child = ForkedRun(lambda report, emit: run(-1, report, emit), problems.intervals_of, problems.problem,
                          progress=bool(progress))
    bar = _progress_bar(progress, settings)
    report = bar.update if bar else None
    if child is not None:
        branches = _trace_beside(child, run, problems, settings, report)
    else:
        branches = {"inflation": run(+1, report)}
        if settings.deflate:
            branches["deflation"] = run(-1, report)
    if bar:
        bar.close()
    from .branch_data import branch_dataset

    table = branch_dataset(scene, settings, problems, branches)
    return Trace(scene, settings, table, branches["inflation"], branches.get("deflation"), time.perf_counter() - started)


def _trace_beside(child: ForkedRun, run, problems: DroploonProblems, settings: BranchSettings, report) -> Dict[str, Branch]:
    """The inflation here while ``child`` traces the deflation; this process then records the
    child's points (their profiles and measures) as they come, and traces the deflation itself
    if the child fails."""

    def report_both(p: float) -> None:  # this branch's progress, then the child's (its pipe read)
        if report is not None:
            report(p)
        child.poll(report)

    try:
        inflation = run(+1, report_both)
    except BaseException:
        child.cancel()
        raise
    completer = _MeshController(problems, settings)
    computed: Dict[int, tuple] = {}

    def complete(item) -> None:
        index, p, u, mesh, refined_mesh, refined_w = item
        computed[index] = (p, u, refined_w, completer.deferred_records(mesh, u, p, refined_mesh, refined_w))
        problems.problem(len(mesh) - 1)  # built now (cached): the branch's problems are rebuilt from it

    deflation = child.result(report, idle=_prefetch_writers, on_item=complete)
    if deflation is None:  # the child failed (or its result could not be read): traced here
        return {"inflation": inflation, "deflation": run(-1, report)}
    for index, point in enumerate(deflation.points):
        done = computed.get(index)
        unchanged = (done is not None and DEFERRED[1] in point.arrays and done[0] == point.p
                     and np.array_equal(done[1], point.u) and np.array_equal(done[2], point.arrays[DEFERRED[1]]))
        # a point replaced after it was emitted (not seen in practice) is recorded from scratch
        completer.complete_deferred(point, done[3] if unchanged and done is not None else None)
    return {"inflation": inflation, "deflation": deflation}


def continue_to(scene: Scene, control: str, target: float, discretisation: Discretisation = None,
                tol: float = 1e-8):
    """Continue from the reference state to ``control = target`` (area or volume stretch) with the engine.

    What :func:`shells.solve` does when Newton from its built-in guess fails: the branch through
    the reference state is followed (mesh adaptation within ``tol``, the stop events of a trace:
    low pressure, compression onset) until the target is located exactly.  Returns the
    ``Discretised`` of the target point's (adapted) mesh and its unknowns, or None with the
    reason when the branch ends first (the state does not exist on it, e.g. below the critical
    stretch).
    """
    base = discretisation or DEFAULT_DISCRETISATION
    direction = 1 if target > 1.0 else -1
    stretch_max = max(2.0 * target, 1.5) if control == "area_stretch" else 1e4
    settings = BranchSettings(stretch_max=stretch_max, tol=tol)
    problems = DroploonProblems(scene, base, settings.pressure_stop)
    start = Discretised(scene, base)
    u0 = start.guess(1.0)
    options = _options(settings, direction, scene.reference.flat_area_stretch, scene.model,
                       problems.arclength_weights(start, u0))
    if control == "area_stretch":
        options = options.replace(p_targets=(float(target),), monitor_targets={}, stop_at_targets=True)
    elif control == "volume_stretch":
        options = options.replace(p_targets=(), monitor_targets={"volume_stretch": (float(target),)},
                                  stop_at_targets=True)
    else:
        raise ValueError(f"continue_to: control must be 'area_stretch' or 'volume_stretch', got {control!r}")
    controller = _MeshController(problems, settings)
    with _single_blas_thread():
        branch = continuation(
            problems.problem(len(start.nodes) - 1), u0, 1.0, options, theta=problems.theta(start),
            direction=direction, point_callback=controller.point_callback, adapt=controller.adapt,
            needs_adaptation=controller.needs_adaptation, polish=controller.polish_special)
    kind, name = (SpecialKind.TARGET, "p") if control == "area_stretch" else (SpecialKind.TARGET, "volume_stretch")
    hits = [pt for pt in branch.points if pt.is_special(kind, name)]
    if not hits:
        return None, f"the branch from the reference state ended first: {branch.stop_reason} ({branch.stop_message})"
    point = hits[0]
    return problems.discretised(point.arrays["mesh"]), point.u


def _prefetch_writers() -> None:
    """What writes a trace (netCDF4, 0.05 s to import): imported while this process waits for its child."""
    import netCDF4  # noqa: F401


def _progress_bar(progress, settings):
    if not progress:
        return None
    from tqdm.auto import tqdm

    class _Bar:
        def __init__(self):
            self.bar = tqdm(total=1000, desc="tracing", unit="‰", leave=False)
            self.position = 0

        def update(self, area_stretch):
            # inflation fills the first half, deflation the second
            if area_stretch >= 1.0:
                frac = 0.5 * min(1.0, math.log(area_stretch) / math.log(settings.stretch_max))
            else:
                frac = 0.5 + 0.5 * min(1.0, (1.0 - area_stretch) / 0.8)
            new = int(1000 * frac)
            if new > self.position:
                self.bar.update(new - self.position)
                self.position = new

        def close(self):
            self.bar.close()

    return _Bar()
