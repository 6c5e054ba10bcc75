"""Predictors of the pressure for given deformations: sphere, spherical sector, full shape equations.

A study module: ``shells`` is imported inside the functions only.  Every predictor takes the
SI parameters

    K       [N/m]  small-strain dilational modulus of the skin (alpha = K / gamma0)
    gamma0  [N/m]  interfacial tension of the reference state
    R0      [m]    radius of the reference (stress-free) sphere

and the capillary radius Rn [m], and returns the pressure DeltaP in Pa.  The three models:

``sphere``  (paper Table 1) the drop is a whole sphere, the capillary is ignored:
            lambda_A = (V / (4/3 pi R0^3))^(2/3) (or A / (4 pi R0^2)),
            DeltaP = (2 gamma0 / R0) sigma_hat(lambda_A) / sqrt(lambda_A).
``sector``  (paper Eq. PressureDefNeedle) the drop is a spherical sector pinned on the rim, with
            the isotropic tension of the sphere law at its area stretch:
            DeltaP = 2 gamma0 sigma_hat(lambda_A) / R; exact for Gibbs, neglects the shear near
            the rim for skins.
``full``    the axisymmetric shape equations (``shells.solve`` under volume or area control),
            exact for every law; derivatives by the implicit-function theorem
            (:meth:`shells.Solution.parameter_sensitivity`).
"""
from __future__ import annotations

from typing import Dict, List, Optional

import numpy as np

from .data import control_radius_derivative, nondimensional_control, pressure_scale, reference_area, reference_volume

__all__ = ["METHODS", "make_law", "sector_area_stretch", "sphere_area_stretch", "predict_simple", "FullModel",
           "reference_volume_si"]

METHODS = ("sphere", "sector", "full")


def make_law(model: str, alpha: float, law_parameters: Optional[Dict[str, float]] = None):
    """The shells law named ``model`` with alpha and its other (fixed) parameters."""
    import shells

    return shells.law_from_name(model, float(alpha), **dict(law_parameters or {}))


def reference_volume_si(method: str, r0, rn: float):
    """V0 in m^3: the reference sphere (sphere model) or the reference sector on the capillary."""
    r0 = np.asarray(r0, dtype=float)
    if method == "sphere":
        return 4.0 / 3.0 * np.pi * r0 ** 3
    return r0 ** 3 * reference_volume(rn / r0)


def sphere_area_stretch(kind: str, control, r0: float):
    """lambda_A of a whole sphere of reference radius R0 with the measured volume or area."""
    control = np.asarray(control, dtype=float)
    if kind == "volume":
        return (control / (4.0 / 3.0 * np.pi * r0 ** 3)) ** (2.0 / 3.0)
    if kind == "area":
        return control / (4.0 * np.pi * r0 ** 2)
    return control


def sector_area_stretch(kind: str, control, r0: float, rn: float):
    """lambda_A of the spherical sector on the rim with the measured volume (or area, or lambda_A itself).

    A sector of height h on a rim of radius rho (units R0) has V = pi h (h^2 + 3 rho^2) / 6
    (increasing in h: one real root of the cubic, by Cardano) and A = pi (h^2 + rho^2).
    """
    control = np.asarray(control, dtype=float)
    rho = rn / r0
    if kind == "area_stretch":
        return control
    if kind == "area":
        return control / (r0 ** 2 * reference_area(rho))
    v = control / r0 ** 3  # volume in units R0^3
    q = 6.0 * v / np.pi  # h^3 + 3 rho^2 h - q = 0
    p = 3.0 * rho ** 2
    root = np.sqrt(q ** 2 / 4.0 + p ** 3 / 27.0)
    h = np.cbrt(q / 2.0 + root) + np.cbrt(q / 2.0 - root)
    return np.pi * (h ** 2 + rho ** 2) / reference_area(rho)


def predict_simple(method: str, model: str, law_parameters, K: float, gamma0: float, r0, rn: float, kind: str,
                   control) -> np.ndarray:
    """DeltaP in Pa of the sphere or sector model (vectorised over the points; R0 may be an array broadcast with them)."""
    from shells import analytic

    law = make_law(model, K / gamma0, law_parameters)
    scale = pressure_scale(gamma0, r0)
    if method == "sphere":
        return scale * np.asarray(analytic.sphere_pressure(law, sphere_area_stretch(kind, control, r0)))
    if method == "sector":
        rho = rn / r0
        x = sector_area_stretch(kind, control, r0, rn)
        flat = analytic.flat_disc_area_stretch(rho)
        x = np.maximum(x, flat * (1.0 + 1e-12))  # a volume > 0 is always above the flat disc
        return scale * np.asarray(analytic.sector_pressure(law, rho, x))
    raise ValueError(f"method must be 'sphere' or 'sector' here, got {method!r}")


class FullModel:
    """The full shape equations for a set of measured points, warm-started point to point.

    ``evaluate(K, gamma0, R0)`` solves every point (each from its own state of the previous
    evaluation, or from its neighbour's on the first) and returns the pressures in Pa and their
    exact derivatives with respect to (K, gamma0, R0) by the chain rule from the
    non-dimensional sensitivities d DeltaP_hat / d(alpha, rho, control).
    """

    def __init__(self, model: str, law_parameters, rn: float, kind: str, control, discretisation=None):
        self.model = model
        self.law_parameters = dict(law_parameters or {})
        self.rn = float(rn)
        self.kind = kind
        self.control = np.asarray(control, dtype=float)
        self.discretisation = discretisation
        self._states: List[Optional[np.ndarray]] = [None] * self.control.size
        # per point: (alpha, rho, target) of the last state and dw/d(alpha, rho, target) there
        self._tangents: List[Optional[tuple]] = [None] * self.control.size
        self.solves = 0
        self._last: Optional[tuple] = None  # ((K, gamma0, R0), solutions) of the last evaluation
        self.area_stretch = np.full(self.control.size, np.nan)
        self.volume_stretch = np.full(self.control.size, np.nan)

    @property
    def control_name(self) -> str:
        return "volume_stretch" if self.kind == "volume" else "area_stretch"

    def _discretised(self, K: float, gamma0: float, r0: float):
        import shells
        from shells.solve import DEFAULT_DISCRETISATION, Discretised

        scene = shells.Scene(make_law(self.model, K / gamma0, self.law_parameters), capillary_ratio=self.rn / r0)
        return Discretised(scene, self.discretisation or DEFAULT_DISCRETISATION)

    def solutions(self, K: float, gamma0: float, r0: float, raise_on_failure: bool = True) -> list:
        """The equilibria at every point (None where none was found, unless ``raise_on_failure``)."""
        import shells
        from shells.solve import solve_discretised

        disc = self._discretised(K, gamma0, r0)
        targets = nondimensional_control(self.kind, self.control, r0, self.rn)
        # visit the points from the one closest to the reference state outwards (neighbour warm starts)
        order = np.argsort(targets)
        start = int(np.argmin(np.abs(np.log(targets[order]))))
        visit = list(order[start:]) + list(order[:start][::-1])
        out: list = [None] * len(targets)
        previous = before = None
        for rank, i in enumerate(visit):
            if rank == len(order) - start:  # turning back to the deflation side: restart from the first point
                previous, before = out[visit[0]], None
            secant = None  # on a first pass: the line through the last two solutions, extended to this control
            if previous is not None and before is not None and previous.target != before.target:
                secant = previous.w + (previous.w - before.w) * ((float(targets[i]) - previous.target)
                                                                 / (previous.target - before.target))
            candidates = [w for w in (self._predicted(i, K / gamma0, self.rn / r0, float(targets[i])), self._states[i],
                                      secant, None if previous is None else previous.w) if w is not None]
            sol = None
            for w0 in candidates:
                trial = solve_discretised(disc, self.control_name, float(targets[i]), w0)
                self.solves += 1
                if trial.converged:
                    sol = trial
                    break
            if sol is None:
                control: Dict[str, float] = {self.control_name: float(targets[i])}
                sol = shells.solve(disc.scene, discretisation=disc.discretisation, raise_on_failure=False,
                                   **control)  # type: ignore[arg-type]
                self.solves += 1
                if not sol.converged or sol.discretised.nodes.shape != disc.nodes.shape:
                    if raise_on_failure:
                        raise shells.ConvergenceError(f"point {i}: {sol.message}")
                    continue
            self._states[i] = sol.w
            out[i] = sol
            previous, before = sol, previous
            self.area_stretch[i] = sol.area_stretch
            self.volume_stretch[i] = sol.volume_stretch
        if all(s is not None for s in out):  # kept for evaluate / jacobian at the same parameters
            self._last = ((float(K), float(gamma0), float(r0)), out)
        return out

    def _predicted(self, i: int, alpha: float, rho: float, target: float) -> Optional[np.ndarray]:
        """The tangent predictor w + dw/d(alpha, rho, target) . (change) from the last Jacobian at point i."""
        tangent = self._tangents[i]
        if tangent is None:
            return None
        (a0, r0, t0), w, (da, dr, dt) = tangent
        return w + da * (alpha - a0) + dr * (rho - r0) + dt * (target - t0)

    def evaluate(self, K: float, gamma0: float, r0: float, jacobian: bool = True):
        """(DeltaP [Pa], dDeltaP/d(K, gamma0, R0) [Pa/(N/m), Pa/(N/m), Pa/m]) at every point.

        The solutions (and the Jacobian, once computed) of the last parameters are kept: an
        evaluation without ``jacobian`` followed by :meth:`jacobian` at the same parameters (an
        accepted trial step) costs the solves once.
        """
        key = (float(K), float(gamma0), float(r0))
        if self._last is not None and self._last[0] == key:  # the parameters of the last evaluation: its solutions
            sols = self._last[1]
        else:
            sols = self.solutions(K, gamma0, r0)  # raises if a point has no equilibrium
        p_hat = np.array([s.pressure for s in sols])
        if not jacobian:
            return pressure_scale(gamma0, r0) * p_hat, None
        return pressure_scale(gamma0, r0) * p_hat, self.jacobian(K, gamma0, r0)

    def jacobian(self, K: float, gamma0: float, r0: float) -> np.ndarray:
        """dDeltaP/d(K, gamma0, R0) at every point (solving first unless the last evaluation was at these parameters)."""
        from continuation.collocation import factorize_jacobian

        key = (float(K), float(gamma0), float(r0))
        if self._last is None or self._last[0] != key:
            self.evaluate(K, gamma0, r0, jacobian=False)
        assert self._last is not None
        if len(self._last) > 2:
            return self._last[2]
        sols = self._last[1]
        scale = pressure_scale(gamma0, r0)
        alpha, rho = K / gamma0, self.rn / r0
        p_hat = np.array([s.pressure for s in sols])
        dt_dr0 = control_radius_derivative(self.kind, self.control, r0, self.rn)
        jac = np.empty((len(sols), 3))
        names = ("alpha", "capillary_ratio", "target")
        for i, s in enumerate(sols):
            # the implicit-function theorem on F(w, theta) = 0 for the pressure alone (a global unknown):
            # J dw = -dF/dtheta_k (what shells.Solution.parameter_sensitivity does for every observable)
            disc = s.discretised
            bvp = disc.bvp
            _, J = disc.evaluate(s.w, s.theta)
            lu = factorize_jacobian(J, disc.linear_solver)
            if isinstance(lu, Exception):
                raise lu
            slices = bvp.parameters.slices
            dF = bvp.parameter_jacobian(s.w, s.theta)[:, [slices[n].start for n in names]].full()
            directions = tuple(lu.solve(-dF[:, k]) for k in range(3))
            self._tangents[i] = ((alpha, rho, float(s.target)), s.w, directions)
            position = bvp.layout.global_position("pressure")
            pa, pr, pt = (float(d[position]) for d in directions)
            jac[i, 0] = scale * pa / gamma0
            jac[i, 1] = 2.0 / r0 * p_hat[i] - scale * pa * alpha / gamma0
            jac[i, 2] = -scale / r0 * p_hat[i] + scale * (pr * (-rho / r0) + pt * dt_dr0[i])
        self._last = (key, sols, jac)
        return jac
