"""The shape equations as a CasADi orthogonal-collocation boundary-value problem.

Unknowns ``w`` (ordered interval by interval so that the Jacobian is banded with a border):

    for each interval i = 0..N-1:  Z_i = [x at tau = 0, x at tau_1..tau_d]  (n_x (d + 1))
                                   Y_i = y at tau_1..tau_d                  (n_y d)
    x at the rim                                                            (n_x)
    globals g                                                               (n_g)

The state unknowns are deviations from the reference sector (see ``shells.equations``).
Residuals: apex conditions r = z = psi = 0; per interval the collocation equations
Z C - h L0 (f - f_ref) = 0, the algebraic equations, and continuity Z D - x_next = 0; the rim condition
r = rho; the control equation; the global equations of the model (Gibbs: the tension law).

The control equation is  c_A (A/A0 - target) + c_V (V/V0 - target) + c_P (DeltaP_hat - target)
with the weights (c_A, c_V, c_P) a numeric input, so one compiled function serves area,
volume and pressure control.  All numbers (mesh nodes, law parameters, rho, control) enter
through the parameter vector ``theta``; the CasADi functions are built once per
(law type, N, degree, scheme) and cached.
"""
from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from continuation import sparse_jacobian

from .equations import reference_derivative, reference_states, shape_model
from .scheme import scheme as get_scheme

__all__ = ["CompiledBVP", "compiled_bvp", "CONTROLS", "OUTPUT_NAMES"]

CONTROLS = {"area_stretch": (1.0, 0.0, 0.0), "volume_stretch": (0.0, 1.0, 0.0), "pressure": (0.0, 0.0, 1.0)}
OUTPUT_NAMES = ("area_stretch", "volume_stretch", "pressure", "apex_stress", "first_integral_error", "min_tension")


def _reference(rho):
    """L0, A0, V0 of the reference sector as CasADi expressions of rho."""
    c = ca.sqrt(1.0 - rho ** 2)
    length = np.pi - ca.asin(rho)
    area = 2.0 * np.pi * (1.0 + c)
    volume = np.pi * (2.0 + 3.0 * c - c ** 3) / 3.0
    return length, area, volume


@dataclass
class Layout:
    """Index bookkeeping of the unknown vector (NumPy index arrays)."""

    n_x: int
    n_y: int
    n_g: int
    intervals: int
    degree: int

    @property
    def block(self) -> int:
        return self.n_x * (self.degree + 1) + self.n_y * self.degree

    @property
    def size(self) -> int:
        return self.intervals * self.block + self.n_x + self.n_g

    def states(self, w: np.ndarray):
        """State values at the interpolation nodes, shape (N, n_x, d + 1), and at the rim (n_x,)."""
        blocks = w[: self.intervals * self.block].reshape(self.intervals, self.block)
        z = blocks[:, : self.n_x * (self.degree + 1)].reshape(self.intervals, self.degree + 1, self.n_x)
        end = w[self.intervals * self.block : self.intervals * self.block + self.n_x]
        return np.transpose(z, (0, 2, 1)), end

    def algebraic(self, w: np.ndarray):
        """Algebraic values at the collocation points, shape (N, n_y, d)."""
        blocks = w[: self.intervals * self.block].reshape(self.intervals, self.block)
        y = blocks[:, self.n_x * (self.degree + 1) :].reshape(self.intervals, self.degree, self.n_y)
        return np.transpose(y, (0, 2, 1))

    def globals(self, w: np.ndarray):
        return w[-self.n_g :]

    def pack(self, z: np.ndarray, y: np.ndarray, end: np.ndarray, g: np.ndarray) -> np.ndarray:
        """Inverse of :meth:`states` / :meth:`algebraic` / :meth:`globals`."""
        zz = np.transpose(z, (0, 2, 1)).reshape(self.intervals, -1)
        yy = np.transpose(y, (0, 2, 1)).reshape(self.intervals, -1)
        return np.concatenate([np.hstack([zz, yy]).ravel(), np.asarray(end, float), np.asarray(g, float)])


class CompiledBVP:
    """CasADi functions of the collocation BVP for one law type and discretisation structure.

    Functions (all take ``w`` of size :attr:`size` and ``theta``):

    * ``residual(w, theta) -> F`` (size n)
    * ``residual_jacobian(w, theta) -> (F, J)`` with J sparse n x n
    * ``outputs(w, theta) -> [A/A0, V/V0, DeltaP_hat, apex stress, max first-integral error]``
    * ``parameter_jacobian(w, theta) -> dF/dtheta`` (for sensitivities)
    """

    def __init__(self, law, intervals: int, degree: int, kind: str):
        self.model = shape_model(law)
        self.scheme = get_scheme(degree, kind)
        self.intervals = int(intervals)
        m = self.model
        self.layout = Layout(m.n_states, m.n_algebraic, m.n_globals, self.intervals, self.scheme.degree)
        self.n_law_params = m.n_law_params
        # theta = [mesh nodes (N + 1), law params, rho, control weights (3), target]
        self.theta_size = self.intervals + 1 + self.n_law_params + 1 + 3 + 1
        self._build()

    # ------------------------------------------------------------------ parameters
    def theta(self, nodes, law_params, rho, control: str, target: float) -> np.ndarray:
        nodes = np.asarray(nodes, dtype=float)
        if nodes.shape != (self.intervals + 1,):
            raise ValueError(f"mesh has {nodes.size} nodes, the compiled BVP expects {self.intervals + 1}")
        if control not in CONTROLS:
            raise ValueError(f"control must be one of {tuple(CONTROLS)}, got {control!r}")
        return np.concatenate([nodes, np.asarray(law_params, float), [rho], CONTROLS[control], [target]])

    @property
    def size(self) -> int:
        return self.layout.size

    # ------------------------------------------------------------------ build
    def _interval_function(self):
        m, sch = self.model, self.scheme
        n_x, n_y, n_g, d = m.n_states, m.n_algebraic, m.n_globals, sch.degree
        block = ca.SX.sym("block", self.layout.block)
        z = ca.reshape(block[: n_x * (d + 1)], n_x, d + 1)  # column j: states at node j
        y = ca.reshape(block[n_x * (d + 1) :], n_y, d)  # column j: algebraics at tau_j
        x_next = ca.SX.sym("x_next", n_x)
        t0 = ca.SX.sym("t0")
        h = ca.SX.sym("h")
        g = ca.SX.sym("g", n_g)
        params = ca.SX.sym("params", m.n_law_params)
        rho = ca.SX.sym("rho")
        length, _, _ = _reference(rho)
        s0 = length * (t0 + h * ca.DM(sch.tau).T)  # 1 x d
        # states are deviations from the reference sector; the model sees the full states
        xc = z[:, 1:] + reference_states(s0, n_x)
        f, alg = m.dynamics(xc, y, g, s0, params)
        colloc = ca.mtimes(z, ca.DM(sch.derivative)) - h * length * (f - reference_derivative(s0, n_x))
        continuity = ca.mtimes(z, ca.DM(sch.end)) - x_next
        lambda_s = m.stretch(xc, y, g)
        r, psi = xc[0, :], xc[2, :]
        w_quad = h * length * ca.DM(sch.weights).T
        # area and volume as their deviations from the reference (exact integrals A0, V0
        # added later), so that the reference state is reproduced to rounding
        r0 = ca.sin(s0)
        area = ca.sum2(w_quad * 2.0 * np.pi * (r * lambda_s - r0))
        volume = ca.sum2(w_quad * np.pi * (r ** 2 * lambda_s * ca.sin(psi) - r0 ** 3))
        first_integral = ca.mmax(ca.fabs(m.sigma_s(xc, y, g) * ca.sin(psi) - g[0] * r))  # sigma_s sin psi = DP r / 2
        residual = ca.vertcat(ca.vec(colloc), ca.vec(alg), continuity)
        return ca.Function(
            "interval",
            [block, x_next, t0, h, g, params, rho],
            [residual, area, volume, first_integral, m.min_tension(xc, y, g, s0, params)],
        )

    def _build(self):
        lay, m = self.layout, self.model
        n_x, d, n = lay.n_x, lay.degree, self.intervals
        w = ca.SX.sym("w", lay.size)
        theta = ca.SX.sym("theta", self.theta_size)
        nodes = theta[: n + 1]
        k = n + 1
        params = theta[k : k + self.n_law_params]
        k += self.n_law_params
        rho = theta[k]
        weights = theta[k + 1 : k + 4]
        target = theta[k + 4]

        blocks = ca.reshape(w[: n * lay.block], lay.block, n)
        z_all = blocks[: n_x * (d + 1), :]
        x_end = w[n * lay.block : n * lay.block + n_x]
        g = w[n * lay.block + n_x :]
        x_start = z_all[:n_x, :]  # state at tau = 0 of each interval
        x_next = ca.horzcat(x_start[:, 1:], x_end)
        t0 = nodes[:n].T
        h = (nodes[1:] - nodes[:n]).T

        mapped = self._interval_function().map(n)
        res, area_i, vol_i, fi_i, tension_i = mapped(blocks, x_next, t0, h, g, params, rho)

        _, area0, volume0 = _reference(rho)
        area_stretch = 1.0 + ca.sum2(area_i) / area0
        volume_stretch = 1.0 + ca.sum2(vol_i) / volume0
        pressure = g[0]
        control = (
            weights[0] * (area_stretch - target)
            + weights[1] * (volume_stretch - target)
            + weights[2] * (pressure - target)
        )
        apex = z_all[:3, 0]  # r, z, psi at the apex (deviations = values there)
        rim = x_end[0]  # r - sin(L0) = r - rho at the rim
        residual = ca.vertcat(
            apex,
            ca.vec(res),
            rim,
            control,
            m.global_residuals(area_stretch, g, params),
        )
        outputs = ca.vertcat(area_stretch, volume_stretch, pressure, m.apex_stress(z_all[:, 0], g), ca.mmax(fi_i), ca.mmin(tension_i))
        jac = sparse_jacobian(residual, w)
        self.residual = ca.Function("residual", [w, theta], [residual])
        self.residual_jacobian = ca.Function("residual_jacobian", [w, theta], [residual, jac])
        self.outputs = ca.Function("outputs", [w, theta], [outputs])
        self.outputs_jacobian = ca.Function("outputs_jacobian", [w, theta], [sparse_jacobian(outputs[:4], w, min_dense=0)])
        sp = jac.sparsity()
        self.jacobian_pattern = (np.array(sp.row(), dtype=np.int32), np.array(sp.colind(), dtype=np.int32))
        self.symbols = (w, theta, residual, outputs)
        self._parameter_jacobian = None

    @property
    def parameter_jacobian(self) -> ca.Function:
        """dF/dtheta (w, theta) -> sparse (n, n_theta), built on first use (for sensitivities)."""
        if self._parameter_jacobian is None:
            w, theta, residual, _ = self.symbols
            self._parameter_jacobian = ca.Function("parameter_jacobian", [w, theta], [ca.jacobian(residual, theta)])
        return self._parameter_jacobian


_CACHE: dict = {}


def compiled_bvp(law, intervals: int, degree: int, kind: str) -> CompiledBVP:
    """The cached :class:`CompiledBVP` for the law's *type* and the discretisation structure.

    Parameter values are inputs, so every law of one type shares the compiled functions.
    """
    key = (type(law), int(intervals), int(degree), kind)
    if key not in _CACHE:
        _CACHE[key] = CompiledBVP(law, intervals, degree, kind)
    return _CACHE[key]
