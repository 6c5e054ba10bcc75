"""One equilibrium of a droploon: ``shells.solve(scene, area_stretch=...)``.

Three lines::

    scene = shells.Scene(model=shells.NeoHooke(alpha=10), capillary_ratio=0.5)
    sol = shells.solve(scene, area_stretch=2.0)     # or volume_stretch=..., pressure=...
    sol.pressure, sol.profile, sol.error_estimate
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np

from continuation import DroploonError
from continuation.collocation import factorize_jacobian, newton

from .algebraic import consistent_algebraic
from .analytic import sector_radius
from .collocation import Discretised
from .mesh import Discretisation
from .scene import Scene

__all__ = ["solve", "solve_all", "Solution", "ConvergenceError", "DEFAULT_DISCRETISATION", "Discretised"]

#: default discretisation, chosen from the work-precision study (docs/performance.md): the
#: fastest (degree, intervals, mesh) reaching 1e-8 in DeltaP_hat at every point of the grid
#: alpha in {10, 1000} x rho in {0.01, 0.05, 0.5, 0.9} x lambda_A in {1.5, 4, 10, 20}
#: (worst 6.3e-9, 2.1 ms); d = 5, N = 12 is as fast on rho >= 0.05 but misses 1e-8 at rho = 0.01
DEFAULT_DISCRETISATION = Discretisation(intervals=16, degree=4, scheme="legendre", mesh="graded")


def _control_derivative(discretised, factorization) -> np.ndarray:
    """dw/d(control value): J dw = -dF/dtarget, with dF/dtarget = -1 in the control row."""
    if isinstance(factorization, Exception):
        raise factorization
    rhs = np.zeros(discretised.bvp.size)
    rhs[discretised.bvp.equation_row(0)] = 1.0  # the control is the first equation of the globals
    return factorization.solve(rhs)


def area_stretch_derivative(discretised, w: np.ndarray, area_stretch: float) -> np.ndarray:
    """dw/d(lambda_A) along the branch at the solution ``w`` (area control), shape (n,).

    The unknowns' part of the branch tangent is this times d(lambda_A)/ds, on the mesh of
    ``discretised`` (a tangent cannot be carried to another mesh by prolongation: the
    algebraic unknowns are re-solved there, which is not linear).
    """
    theta = discretised.theta("area_stretch", area_stretch)
    _, jac = discretised.evaluate(w, theta)
    return _control_derivative(discretised, factorize_jacobian(jac, discretised.linear_solver))


def _sensitivity(discretised, w, theta, factorization, pressure_only: bool = False) -> dict:
    """d(outputs)/d(control value) with a factorisation of the Jacobian at (or near) w.

    The pressure is an unknown (the first global), so its derivative is a component of dw;
    the others need the output gradients (skipped with ``pressure_only``).
    """
    bvp = discretised.bvp
    dw = _control_derivative(discretised, factorization)
    pressure = float(dw[bvp.layout.global_position("pressure")])
    if pressure_only:
        return {"pressure": pressure}
    gradient = bvp.observable_gradients(w, theta)
    out = dict(zip(bvp.observable_names, (float(v) for v in gradient @ dw)))
    out["pressure"] = pressure
    return out


def _parameter_sensitivity(discretised, w, theta, factorization, names, directions: Optional[dict] = None) -> dict:
    """d(outputs)/d(parameter) at fixed control value, for each named model parameter.

    Implicit-function theorem on the collocation system F(w, theta) = 0: J dw = -dF/dtheta_k
    (``CompiledBVP.parameter_jacobian``), then d(observable) = (dG/dw) dw + dG/dtheta_k (the
    explicit dependence, ``CompiledBVP.observable_parameter_jacobian``).  The mesh nodes (on
    t = s0/L0) are held fixed: this is the derivative of the discrete solution on its mesh.
    ``directions``, if given, receives dw/dtheta_k by name (a tangent predictor for warm starts).
    """
    if isinstance(factorization, Exception):
        raise factorization
    bvp = discretised.bvp
    slices = bvp.parameters.slices
    unknown = [name for name in names if name not in slices or name == "mesh"]
    if unknown:
        choices = [name for name in bvp.parameters.names if name != "mesh"]
        raise ValueError(f"unknown parameter(s) {unknown}; the parameters of this model are {choices}")
    columns = [slices[name].start for name in names]
    dF = bvp.parameter_jacobian(w, theta)[:, columns].full()
    dG = np.asarray(bvp.observable_parameter_jacobian(w, theta))[:, columns]
    gradient = bvp.observable_gradients(w, theta)
    position = bvp.layout.global_position("pressure")
    out = {}
    for k, name in enumerate(names):
        dw = factorization.solve(-dF[:, k])
        if directions is not None:
            directions[name] = dw
        values = dict(zip(bvp.observable_names, (float(v) for v in gradient @ dw + dG[:, k])))
        values["pressure"] = float(dw[position])
        out[name] = values
    return out


class ConvergenceError(DroploonError, RuntimeError):
    """The nonlinear solve did not converge; the message names the problem and the settings."""


@dataclass
class Solution:
    """An equilibrium of the discretised shape equations.

    Attributes
    ----------
    pressure : float
        Normalised pressure DeltaP_hat = DeltaP R0 / (2 gamma0).
    area_stretch, volume_stretch : float
        lambda_A = A/A0 and V/V0.
    apex_stress : float
        Meridional tension at the apex (units gamma0).
    converged : bool
        Newton converged to the tolerance; ``message`` says why not.
    """

    discretised: Discretised
    w: np.ndarray
    theta: np.ndarray
    control: str
    target: float
    converged: bool
    iterations: int
    message: str
    alternatives: list = field(default_factory=list)
    _outputs: dict = field(default_factory=dict, repr=False)  # set by __post_init__
    _error: Optional[float] = field(default=None, repr=False)
    _profile: object = field(default=None, repr=False)

    def __post_init__(self):
        self._outputs = self.discretised.outputs(self.w, self.theta)

    # ------------------------------------------------------------------ scalars
    @property
    def scene(self) -> Scene:
        return self.discretised.scene

    @property
    def observables(self) -> dict:
        """Every declared observable and diagnostic of the shape model by name (see :mod:`shells.model`)."""
        return dict(self._outputs)

    @property
    def pressure(self) -> float:
        return self._outputs["pressure"]

    @property
    def contour_length(self) -> float:
        """Deformed meridian length L from the apex to the rim (units R0)."""
        return self._outputs["contour_length"]

    @property
    def apex_height(self) -> float:
        """Height of the apex above the capillary plane (units R0)."""
        return self._outputs["apex_height"]

    @property
    def area_stretch(self) -> float:
        return self._outputs["area_stretch"]

    @property
    def volume_stretch(self) -> float:
        return self._outputs["volume_stretch"]

    @property
    def apex_stress(self) -> float:
        return self._outputs["apex_stress"]

    @property
    def min_tension(self) -> float:
        """Smallest meridional or circumferential tension at the collocation points (< 0: compression)."""
        return self._outputs["min_tension"]

    @property
    def first_integral_error(self) -> float:
        """max |sigma_s sin psi - DeltaP_hat r| over the collocation points (exactly 0 for the exact solution)."""
        return self._outputs["first_integral_error"]

    @property
    def error_estimate(self) -> float:
        """A posteriori estimate of the absolute error in :attr:`pressure`.

        The equilibrium is re-solved on the mesh with every interval split in two, starting
        from the interpolated solution; the estimate is |DeltaP_hat(N) - DeltaP_hat(2N)|.
        Since the scheme has order p = 2d (Gauss-Legendre), this over-estimates the true
        error by the factor 1 / (1 - 2^-p) in the asymptotic regime.  Computed on first
        access and cached.
        """
        if self._error is None:
            self._error = estimate_pressure_error(self)
        return self._error

    @property
    def profile(self):
        """xarray.Dataset over s0 (see :func:`shells.profile.profile_dataset`)."""
        if self._profile is None:
            from .profile import profile_dataset

            self._profile = profile_dataset(self)
        return self._profile

    def sensitivity(self) -> dict:
        """Derivatives of the outputs with respect to the control value (implicit function theorem).

        For area control this is d(DeltaP_hat)/d(lambda_A), d(V/V0)/d(lambda_A), ...: solve
        J dw = -dF/dtarget with the Jacobian at the solution; dF/dtarget is -1 in the control row.
        Returns a dict with keys area_stretch, volume_stretch, pressure, apex_stress.
        """
        disc = self.discretised
        _, jac = disc.evaluate(self.w, self.theta)
        return _sensitivity(disc, self.w, self.theta, factorize_jacobian(jac, disc.linear_solver))

    def parameter_names(self) -> tuple:
        """The names accepted by :meth:`parameter_sensitivity`: the law's parameters, capillary_ratio, target."""
        return tuple(self.scene.model.parameter_names) + ("capillary_ratio", "target")

    def parameter_sensitivity(self, parameters=None) -> dict:
        """Exact derivatives of the outputs with respect to the model parameters at fixed control.

        By the implicit-function theorem on the collocation system: J dw = -dF/dtheta_k with
        the Jacobian at the solution and dF/dtheta_k from the compiled BVP
        (``parameter_jacobian``), plus the explicit dependence of each observable on theta_k
        (e.g. V/V0 through V0(rho)).  The control value is held fixed: under volume control
        ``d pressure / d alpha`` is the change of DeltaP_hat at fixed V/V0.  The mesh nodes on
        t = s0/L0 are held fixed (the derivative of the discrete solution on its mesh; the graded
        mesh of ``shells.solve`` moves with rho, which changes the result at the level of the
        discretisation error only).

        Parameters
        ----------
        parameters : sequence of str, optional
            Any of :meth:`parameter_names` (default: all of them).  ``'target'`` is the control
            value itself (the same as :meth:`sensitivity`).

        Returns
        -------
        dict
            ``{parameter: {output: derivative}}`` with outputs ``pressure`` and every observable
            (``area_stretch``, ``volume_stretch``, ``apex_stress``, ...), all non-dimensional.
        """
        names = self.parameter_names() if parameters is None else tuple(parameters)
        disc = self.discretised
        _, jac = disc.evaluate(self.w, self.theta)
        factorization = factorize_jacobian(jac, disc.linear_solver)
        return _parameter_sensitivity(disc, self.w, self.theta, factorization, names)

    def summary(self) -> str:
        return (
            f"{self.scene.model.name} alpha={self.scene.model.alpha:g} rho={self.scene.capillary_ratio:g}: "
            f"lambda_A={self.area_stretch:.10g} V/V0={self.volume_stretch:.10g} DeltaP_hat={self.pressure:.12g} "
            f"({self.message}, {self.iterations} Newton iterations)"
        )


# ---------------------------------------------------------------------- solving
def _check_control(area_stretch, volume_stretch, pressure):
    given = {k: v for k, v in (("area_stretch", area_stretch), ("volume_stretch", volume_stretch), ("pressure", pressure)) if v is not None}
    if len(given) != 1:
        raise ValueError("give exactly one of area_stretch=, volume_stretch= or pressure=")
    (control, target), = given.items()
    target = float(target)
    if not np.isfinite(target):
        raise ValueError(f"{control} must be finite, got {target!r}")
    return control, target


def _check_area_stretch(scene: Scene, area_stretch: float):
    flat = scene.reference.flat_area_stretch
    if area_stretch <= 0:
        raise ValueError(f"area_stretch must be > 0, got {area_stretch!r}")
    if area_stretch <= flat:
        raise ValueError(
            f"impossible area_stretch {area_stretch!r}: a surface spanning a capillary of ratio "
            f"{scene.capillary_ratio} has at least the flat-disc area, lambda_A > {flat:.6g}"
        )


def _newton(discretised: Discretised, w0, theta, tol, max_iter):
    return newton(discretised.evaluate, w0, theta, tol=tol, max_iter=max_iter, linear_solver=discretised.linear_solver)


def solve_discretised(discretised: Discretised, control: str, target: float, w0, *, tol=1e-11, max_iter=40,
                      allow_compression: bool = False) -> Solution:
    """Newton from ``w0`` for one control value; returns a Solution (possibly not converged).

    A solution with compressive tension somewhere is not converged, unless ``allow_compression``
    (for locating the onset of compression from both sides).
    """
    theta = discretised.theta(control, target)
    result = _newton(discretised, w0, theta, tol, max_iter)
    sol = Solution(discretised, result.w, theta, control, target, result.converged, result.iterations, result.message)
    tension = sol._outputs["min_tension"]
    if sol.converged and tension < 0 and not allow_compression:
        # a membrane cannot carry compression (it buckles); with positive pressure and apex
        # stress this signals an under-resolved corner near the critical stretch (a spurious
        # discrete solution) or a state beyond the critical stretch: never report it as converged
        sol.converged = False
        sol.message = (f"the discrete solution has compressive tension inside the meridian (min tension "
                       f"{tension:.3g} < 0): under-resolved near the critical stretch, or beyond it; refine the mesh "
                       f"or approach the point by continuation (shells.trace)")
    return sol


def _area_guess_for_volume(scene: Scene, volume_stretch: float) -> float:
    from scipy.optimize import brentq

    from .geometry import sector_volume

    ref = scene.reference
    flat = ref.flat_area_stretch

    def f(log_area):
        area = np.exp(log_area)
        radius = float(sector_radius(ref.rho, area))
        larger = area >= ref.hemisphere_area_stretch
        return sector_volume(radius, ref.rho, larger) / ref.volume - volume_stretch

    lo, hi = np.log(flat * (1 + 1e-9)), np.log(1e4)
    if volume_stretch <= 0:
        raise ValueError(f"volume_stretch must be > 0, got {volume_stretch!r}")
    if f(hi) < 0:
        raise ValueError(f"volume_stretch {volume_stretch!r} is beyond the supported range (lambda_A < 1e4)")
    return float(np.exp(brentq(f, lo, hi, xtol=1e-14)))


def _pressure_brackets(discretised: Discretised, pressure: float, area_max: float = 20.0, ratio: float = 1.04):
    """Scan the area-controlled branch from lambda_A = 1 both ways for sign changes of DeltaP_hat - pressure.

    A natural-parameter sweep with warm starts; returns a list of (w_a, lambda_a, w_b, lambda_b)
    pairs of neighbouring equilibria that bracket the requested pressure.  A pressure maximum
    (or minimum) met on the way is located exactly (:func:`_pressure_extremum`): a pressure just
    below it is crossed twice between two scan points, once on each side of the extremum.
    """
    ref = discretised.scene.reference
    brackets = []
    for direction in (+1, -1):
        area, w = 1.0, discretised.guess(1.0)
        history: list = []  # (w, lambda_A, pressure) of the last scan points
        while True:
            sol = solve_discretised(discretised, "area_stretch", area, w, tol=1e-10, max_iter=25)
            if not sol.converged or sol.pressure <= 0 or sol.apex_stress <= 0:
                break
            history = (history + [(sol.w, area, sol.pressure)])[-3:]
            if len(history) >= 2 and (history[-2][2] - pressure) * (sol.pressure - pressure) <= 0:
                brackets.append((history[-2][0], history[-2][1], sol.w, area))
            elif len(history) == 3 and (history[1][2] - history[0][2]) * (history[1][2] - history[2][2]) > 0:
                extremum = _pressure_extremum(discretised, history)
                if extremum is not None:
                    w_m, area_m, pressure_m = extremum
                    if (history[0][2] - pressure) * (pressure_m - pressure) <= 0:
                        brackets.append((history[0][0], history[0][1], w_m, area_m))
                    if (pressure_m - pressure) * (sol.pressure - pressure) <= 0:
                        brackets.append((w_m, area_m, sol.w, area))
            w = sol.w
            area = area * ratio ** direction
            if area > area_max or area <= ref.flat_area_stretch * 1.001:
                break
    return brackets


def _pressure_extremum(discretised: Discretised, history: list, max_iter: int = 30):
    """The state where dDeltaP_hat/dlambda_A = 0 between the outer two of three scan points.

    Secant iterations on the slope (implicit-function theorem, :meth:`Solution.sensitivity`),
    kept inside the bracket; returns (w, lambda_A, DeltaP_hat) or None.
    """
    (w_a, a, _), _, (w_b, b, _) = history
    lo, hi = (a, b) if a < b else (b, a)
    w = history[1][0]

    def slope_at(area, start):
        sol = solve_discretised(discretised, "area_stretch", area, start, tol=1e-12, max_iter=25)
        return (sol.sensitivity()["pressure"], sol) if sol.converged else (float("nan"), sol)

    s_lo, sol_lo = slope_at(lo, w)
    s_hi, sol_hi = slope_at(hi, w)
    if not (np.isfinite(s_lo) and np.isfinite(s_hi)) or s_lo * s_hi > 0:
        return None
    best = sol_lo
    for _ in range(max_iter):
        x = hi - s_hi * (hi - lo) / (s_hi - s_lo) if s_hi != s_lo else 0.5 * (lo + hi)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        s_x, best = slope_at(x, best.w)
        if not np.isfinite(s_x):
            return None
        if abs(s_x) <= 1e-13 or hi - lo <= 1e-13 * hi:
            break
        if s_x * s_lo > 0:
            lo, s_lo = x, s_x
        else:
            hi, s_hi = x, s_x
    return best.w, best.area_stretch, best.pressure


def pressure_extremum_near(discretised: Discretised, w: np.ndarray, area_stretch: float, width: float = 1e-2):
    """The solution at the pressure extremum of ``discretised`` within lambda_A (1 +- width), or None.

    For re-locating a pressure fold found on another mesh (``w``: a start near it); the
    extremum is bracketed by the slopes at the ends and located by :func:`_pressure_extremum`.
    """
    h = width * area_stretch
    found = _pressure_extremum(discretised, [(w, area_stretch - h, None), (w, area_stretch, None), (w, area_stretch + h, None)])
    if found is None:
        return None
    w_found, area, _ = found
    return solve_discretised(discretised, "area_stretch", area, w_found, tol=1e-11, max_iter=40)


def tension_zero_near(discretised: Discretised, w: np.ndarray, area_stretch: float, toward: float,
                      tol: float = 1e-12):
    """The solution where the smallest tension vanishes (the onset of compression) near ``area_stretch``, or None.

    For re-locating a compression onset found on another mesh (``w``: a start near it).  The
    zero is bracketed by steps growing from ``area_stretch``: towards ``toward`` (the side where
    the contour is in tension, e.g. the start of the continuation step) if the smallest tension
    is negative here, away from it if positive; then located by the Illinois method on
    lambda_A -> min tension, each evaluation a solve warm-started from the nearest one.
    """
    def at(lam, start):
        sol = solve_discretised(discretised, "area_stretch", lam, start, tol=1e-11, max_iter=40, allow_compression=True)
        return sol if sol.converged else None

    here = at(area_stretch, w)
    if here is None or abs(here.min_tension) <= tol:
        return here
    side = np.sign(toward - area_stretch) * (1.0 if here.min_tension < 0 else -1.0)
    h = max(1e-4 * abs(toward - area_stretch), 1e-12)
    near, far = here, None
    for _ in range(12):
        trial = at(near.area_stretch + side * h, near.w)
        if trial is None:
            return None
        if np.sign(trial.min_tension) != np.sign(here.min_tension):
            far = trial
            break
        near, h = trial, 4.0 * h
    if far is None:
        return None
    fa, fb = near.min_tension, far.min_tension
    for _ in range(60):
        lam = (near.area_stretch * fb - far.area_stretch * fa) / (fb - fa)
        trial = at(lam, near.w if abs(lam - near.area_stretch) < abs(lam - far.area_stretch) else far.w)
        if trial is None:
            return None
        fm = trial.min_tension
        if abs(fm) <= tol or abs(far.area_stretch - near.area_stretch) <= 1e-15 * abs(lam):
            return trial
        if np.sign(fm) == np.sign(fb):
            far, fb = trial, fm
            fa *= 0.5  # Illinois: the end that stays is weighted down
        else:
            near, fa = trial, fm
    return trial


def solve(
    scene: Scene,
    *,
    area_stretch: float = None,
    volume_stretch: float = None,
    pressure: float = None,
    discretisation: Discretisation = None,
    tol: float = 1e-11,
    max_iter: int = 40,
    initial: Solution = None,
    raise_on_failure: bool = True,
    continue_from_reference: bool = True,
) -> Solution:
    """Solve the shape equations for one equilibrium.

    Parameters
    ----------
    scene : Scene
        Law and capillary ratio.
    area_stretch, volume_stretch, pressure : float
        Exactly one: lambda_A = A/A0, V/V0, or DeltaP_hat.  Under pressure control there may
        be several equilibria (below the pressure maximum, one on each side of it): the one
        closest to the reference state (smallest |ln lambda_A|) is returned, the others are
        in ``sol.alternatives`` and a warning says so.
    discretisation : Discretisation, optional
        Mesh and collocation settings (default :data:`DEFAULT_DISCRETISATION`).
    tol : float
        Newton tolerance on the scaled step and the residual.
    initial : Solution, optional
        A nearby solution (same discretisation) to start from instead of the sector guess.
    continue_from_reference : bool
        If Newton from the built-in guess fails (area or volume control), follow the branch from
        the reference state to the target with the continuation engine and polish there
        (default True; near the critical stretch the guess is poor although the state exists).

    Raises
    ------
    ValueError
        Bad input (impossible stretch, several controls, ...).
    ConvergenceError
        Newton did not converge (unless ``raise_on_failure=False``).
    """
    control, target = _check_control(area_stretch, volume_stretch, pressure)
    discretised = Discretised(scene, discretisation or DEFAULT_DISCRETISATION)
    if control == "pressure":
        return _solve_pressure(discretised, target, tol, max_iter, initial, raise_on_failure)
    if control == "area_stretch":
        _check_area_stretch(scene, target)
        guess_area = target
    else:
        guess_area = _area_guess_for_volume(scene, target)
    w0 = initial.w if initial is not None else discretised.guess(guess_area)
    sol = solve_discretised(discretised, control, target, w0, tol=tol, max_iter=max_iter)
    if not sol.converged and initial is None and continue_from_reference:
        sol = _solve_by_continuation(discretised, control, target, tol, max_iter, sol)
    return _finish(sol, raise_on_failure)


def _solve_by_continuation(discretised: Discretised, control: str, target: float, tol: float, max_iter: int,
                           failed: Solution) -> Solution:
    """Newton from the sector guess failed: follow the branch from the reference state to the target.

    The built-in guess is poor near the critical stretch (the shape is a scaled sphere with a
    flat collar, far from a spherical sector) even where the state exists.  The engine continues
    from lambda_A = 1 with mesh adaptation (:func:`shells.branch.continue_to`); the state found
    is then solved on the requested discretisation from there, and returned on the continuation's
    adapted mesh when the requested mesh cannot resolve it.  ``failed`` is returned, its message
    extended, if the branch ends before the target (the state does not exist on it).
    """
    from .branch import continue_to

    adapted, w = continue_to(discretised.scene, control, target, discretised.discretisation)
    if adapted is None:
        failed.message += f"; continuation from the reference state: {w}"
        return failed
    requested = solve_discretised(discretised, control, target, adapted.prolongate(w, discretised), tol=tol,
                                  max_iter=max_iter)
    if requested.converged and estimate_pressure_error(requested) <= 1e-8:
        requested.message = "converged (by continuation from the reference state)"
        return requested
    sol = solve_discretised(adapted, control, target, w, tol=tol, max_iter=max_iter)
    sol.message = (f"{sol.message} on the adapted mesh of the continuation from the reference state "
                   f"({len(adapted.nodes) - 1} intervals; the requested discretisation does not resolve this state)")
    return sol


def _compression_hint(sol: Solution) -> str:
    """Explain a failure below the critical stretch, where no tensile equilibrium exists."""
    if sol.control != "area_stretch":
        return ""
    law = sol.scene.model
    if law.sphere_tension_from_area(sol.target) > 0:
        return ""
    from scipy.optimize import brentq

    critical = brentq(lambda a: float(law.sphere_tension_from_area(a)), sol.target, 1.0, xtol=1e-12)
    return (
        f" The area stretch lies below the critical stretch (lambda_A,c ~ {critical:.6g} for the sphere), "
        f"where DeltaP_hat = 0: the skin would be in compression and buckle, which the axisymmetric "
        f"membrane model does not describe."
    )


def _finish(sol: Solution, raise_on_failure: bool) -> Solution:
    if not sol.converged and raise_on_failure:
        raise ConvergenceError(
            f"no equilibrium found for {sol.control} = {sol.target:g} "
            f"({sol.scene.model.name}, alpha = {sol.scene.model.alpha:g}, rho = {sol.scene.capillary_ratio:g}): "
            f"{sol.message}.{_compression_hint(sol)} Approach the point by continuation "
            f"(shells.trace) or refine the discretisation."
        )
    return sol


def solve_all(scene: Scene, *, pressure: float, discretisation: Discretisation = None, tol: float = 1e-11, max_iter: int = 40) -> list:
    """All equilibria at a prescribed pressure on the branch through the reference state, sorted by lambda_A.

    The branch is swept in lambda_A from 1 (up to lambda_A = 20 and down to the critical
    stretch); every bracketed crossing of the pressure is then solved under pressure control.
    """
    if not pressure > 0:
        raise ValueError(
            f"pressure DeltaP_hat must be > 0, got {pressure!r}: on a capillary the pressure falls to 0 at the "
            f"critical stretch, where the skin is stress-free; below it the skin would be in compression "
            f"(it wrinkles), which the membrane model does not describe")
    discretised = Discretised(scene, discretisation or DEFAULT_DISCRETISATION)
    found: list = []
    for w_a, area_a, w_b, area_b in _pressure_brackets(discretised, pressure):
        # start from the bracket end whose pressure is closer (near an extremum the midpoint of the
        # unknowns is a poor guess)
        sol = solve_discretised(discretised, "pressure", pressure, 0.5 * (w_a + w_b), tol=tol, max_iter=max_iter)
        if not sol.converged:
            for start in (w_a, w_b):
                sol = solve_discretised(discretised, "pressure", pressure, start, tol=tol, max_iter=max_iter)
                if sol.converged:
                    break
        if sol.converged and not any(abs(sol.area_stretch - s.area_stretch) < 1e-8 for s in found):
            found.append(sol)
    return sorted(found, key=lambda s: s.area_stretch)


def _solve_pressure(discretised, target, tol, max_iter, initial, raise_on_failure):
    if initial is not None:
        sol = solve_discretised(discretised, "pressure", target, initial.w, tol=tol, max_iter=max_iter)
        return _finish(sol, raise_on_failure)
    found = solve_all(discretised.scene, pressure=target, discretisation=discretised.discretisation, tol=tol, max_iter=max_iter)
    if not found:
        raise ConvergenceError(
            f"no equilibrium found at pressure DeltaP_hat = {target:g} ({discretised.scene.model.name}, "
            f"alpha = {discretised.scene.model.alpha:g}, rho = {discretised.scene.capillary_ratio:g}): the pressure "
            f"exceeds the maximum pressure of the branch through the reference state (scanned from the critical "
            f"stretch to lambda_A = 20); trace the branch (shells.trace) to see its range"
        )
    found.sort(key=lambda s: abs(np.log(s.area_stretch)))
    best, others = found[0], found[1:]
    best.alternatives = others
    if others:
        warnings.warn(
            f"{len(found)} equilibria at DeltaP_hat = {target:g} (lambda_A = "
            + ", ".join(f"{s.area_stretch:.6g}" for s in sorted(found, key=lambda s: s.area_stretch))
            + f"); returning lambda_A = {best.area_stretch:.6g}, the others are in sol.alternatives",
            stacklevel=3,
        )
    return best


def estimate_pressure_error(sol: Solution) -> float:
    """A posteriori error of ``sol.pressure`` at the area stretch of ``sol`` (see :func:`estimate_errors_at`).

    Whatever the control of ``sol``, the estimate is the error of the pressure-deformation
    relation at this deformation (under pressure control the pressure itself is exact by
    construction and the error sits in lambda_A).
    """
    return estimate_errors_at(sol.discretised, sol.w, sol.area_stretch)["pressure"]


def estimate_errors_at(discretised: Discretised, w: np.ndarray, area_stretch: float,
                       fine_start: Optional[Callable[[Discretised], np.ndarray]] = None) -> dict:
    """A posteriori errors of an equilibrium from a solve on the mesh with every interval split in two.

    Returns a dict with
    ``pressure``, ``volume_stretch``, ``apex_stress``: |q(N) - q(2N)| at fixed area stretch;
    ``slope``: dDeltaP_hat/dlambda_A at the solution (implicit function theorem);
    ``area_stretch``: the error of lambda_A at fixed pressure, pressure error / |slope|;
    ``curve``: the distance of the point from the refined pressure-deformation curve,
    pressure error / sqrt(1 + slope^2) -- the meaningful measure where the branch is nearly
    vertical in (lambda_A, DeltaP_hat) (near the critical stretch, near the flat disc).

    The 2N problem starts from the interpolated ``w``, whose distance to the 2N solution is of
    the size of the error being estimated; one Newton step leaves a remainder quadratic in that
    distance, so a single step is used when it reduces the residual by 1e3 (else a full damped
    solve).  For a scheme of order p the estimate exceeds the true error of the N solution by
    1/(1 - 2^-p) in the asymptotic regime.  If the area-controlled refined problem cannot be
    solved (ill-conditioned where the branch is vertical), the refined problem is solved at the
    same pressure and the difference in lambda_A is converted with the slope.  All values are
    nan if both fail.

    ``fine_start(fine)``, if given, returns another starting point for the refined problem
    (the refined solution of a neighbouring point on the branch carried along it), tried when
    the interpolated ``w`` does not lead to the refined solution: near a tension-free state
    (DeltaP_hat -> 0 on small capillaries) the interpolated polynomials leave residuals of
    O(10) on the refined mesh and Newton does not converge from them.
    """
    theta = discretised.theta("area_stretch", area_stretch)
    coarse = discretised.outputs(w, theta)
    fine = discretised.refined()
    w0 = discretised.prolongate(w, fine)
    theta_fine = fine.theta("area_stretch", area_stretch)
    names = ("pressure", "volume_stretch", "apex_stress")
    f0, jac = fine.evaluate(w0, theta_fine)
    lu = factorize_jacobian(jac, fine.linear_solver)
    fine_outputs, slopes, refined = None, None, None
    if not isinstance(lu, Exception):
        w1 = w0 + lu.solve(-f0)
        f1, w1_outputs = fine.residual_and_outputs(w1, theta_fine)  # no Jacobian needed here
        if np.all(np.isfinite(f1)) and np.max(np.abs(f1)) <= max(1e-2 * np.max(np.abs(f0)), 1e-9):
            fine_outputs, refined = w1_outputs, (fine, w1)
            slopes = _sensitivity(fine, w0, theta_fine, lu, pressure_only=True)
    if fine_outputs is None:
        starts = [lambda: w0] + ([lambda: fine_start(fine)] if fine_start is not None else [])
        starts.append(lambda: consistent_algebraic(fine, w0))  # the algebraic unknowns re-solved from the states
        for start in starts:
            fine_sol = solve_discretised(fine, "area_stretch", area_stretch, start(), tol=1e-12, max_iter=20)
            if fine_sol.converged:
                fine_outputs, refined = fine_sol._outputs, (fine, fine_sol.w)
                break
    if slopes is None:
        try:
            _, jac_coarse = discretised.evaluate(w, theta)
            slopes = _sensitivity(discretised, w, theta, factorize_jacobian(jac_coarse, discretised.linear_solver))
        except Exception:  # singular: no slope, no estimate
            return {name: float("nan") for name in names + ("slope", "area_stretch", "curve")}
    slope = float(slopes["pressure"])
    if fine_outputs is not None:
        errors = {name: abs(coarse[name] - fine_outputs[name]) for name in names}
    else:
        if "volume_stretch" not in slopes:
            _, jac_coarse = discretised.evaluate(w, theta)
            slopes = _sensitivity(discretised, w, theta, factorize_jacobian(jac_coarse, discretised.linear_solver))
        fine_sol = solve_discretised(fine, "pressure", coarse["pressure"], w0, tol=1e-12, max_iter=20)
        if not fine_sol.converged:
            return {name: float("nan") for name in names + ("slope", "area_stretch", "curve")}
        shift = fine_sol.area_stretch - area_stretch
        errors = {
            "pressure": abs(slope * shift),
            "volume_stretch": abs(coarse["volume_stretch"] - fine_sol.volume_stretch + slopes["volume_stretch"] * shift),
            "apex_stress": abs(coarse["apex_stress"] - fine_sol.apex_stress + slopes["apex_stress"] * shift),
        }
    errors["slope"] = slope
    errors["area_stretch"] = errors["pressure"] / abs(slope) if slope != 0 else float("inf")
    errors["curve"] = errors["pressure"] / float(np.hypot(1.0, slope))
    errors["outputs"] = coarse  # the outputs of w itself (apex stress, min tension, ...)
    # the refined solution at the same area stretch (None if only the pressure-controlled one was found)
    errors["refined"], errors["refined_outputs"] = refined, fine_outputs
    return errors
