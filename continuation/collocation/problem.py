"""A collocation BVP as a continuation problem, evaluated from the per-(model, degree) kernels.

:class:`CollocationFunctions` gives everything the continuation engine asks of a problem --
F, the nonzeros of J_u and F_p, monitor and event values with their gradients, the second
derivatives needed to locate folds -- for F(u, p; theta) = 0 where u are the BVP unknowns,
p is one named model parameter (the continuation parameter) and theta = [mesh nodes, the other
model parameters in their declared order].  Nothing is compiled per mesh size: the kernels of
:mod:`continuation.collocation.kernel` are mapped over the intervals and the chain rule through
the integrals is applied with NumPy.  Wrap it in :class:`continuation.ExternalProblem`.

Second derivatives.  With the interval rows F_i = res(z_i) (z_i the interval's unknowns and the
parameters) and the dense rows G(y, I) (y: end states, globals, parameters; I = sum_i ints(z_i)),

    sum_r w_r grad^2 F_r v = sum_i E_i^T grad^2(omega_i^T res + mu^T ints)(z_i) v_i
                             + E_y^T [G_yy v_y + G_yI v_I] + J_I^T [G_Iy v_y + G_II v_I],

where G is weighted by the dense-row weights, mu = dG/dI, v_I = J_I v and J_I = dI/dx.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Dict, Mapping, Optional, Tuple

import numpy as np

from .._typing import FloatArray
from .compiled import ParameterLayout
from .kernel import BlockEvaluator, Buffers, Kernel

if TYPE_CHECKING:
    import scipy.sparse as sps

__all__ = ["CollocationFunctions"]


class _Point:
    """Everything evaluated at one (u, p, theta), reused by linearize and the scalar gradients."""

    __slots__ = ("key", "F", "J", "F_p", "dIdw", "dIdp", "obs", "obs_grad", "rows_local", "I", "E",
                 "params", "blocks", "x_end", "g", "nodes")

    #: (p, u bytes, theta bytes): the point these values belong to
    key: Tuple[float, bytes, bytes]
    F: FloatArray  # (n,)
    J: sps.csc_matrix  # J_u (n, n), the pattern of BlockEvaluator.pattern
    F_p: FloatArray  # (n,)
    dIdw: FloatArray  # (K, n): the integrals' gradient with respect to u
    dIdp: FloatArray  # (K,): ... and to p
    obs: FloatArray  # (n_obs,)
    obs_grad: FloatArray  # (n_obs, n + 1): the observables' gradients with respect to x = (u, p)
    rows_local: FloatArray  # (n_dense, 2 n_x + n_g + K): the dense rows' Jacobian in the ends' variables
    I: FloatArray  # (K,) integrals
    E: FloatArray  # (n_E,) extrema
    params: FloatArray  # (n_p,) the model's parameters, p included
    blocks: FloatArray  # (N, B) views of u
    x_end: FloatArray  # (n_x,)
    g: FloatArray  # (n_g,)
    nodes: FloatArray  # (N + 1,)


class CollocationFunctions:
    """The engine-side functions of a declared BVP on N intervals (see the module docstring).

    Parameters
    ----------
    kern : Kernel
    intervals : int
    parameter : str
        The model parameter that is the continuation parameter p.
    monitors : mapping name -> observable name
        Monitors: observables of the model.
    events : mapping name -> (observable or extremum name, offset)
        Events g = observable - offset.  An event on an extremum (the smallest tension over the
        collocation points, say) is piecewise smooth: its gradient is that of the active point,
        which Newton location handles where the active point does not switch at the root.
    """

    def __init__(self, kern: Kernel, intervals: int, parameter: str, monitors: Mapping[str, str],
                 events: Optional[Mapping[str, Tuple[str, float]]] = None,
                 evaluator: Optional[BlockEvaluator] = None) -> None:
        self.kernel = k = kern
        # an evaluator may be shared (e.g. with the compiled BVP): every use reads its buffers
        # right after its own evaluation
        self.evaluator = ev = evaluator if evaluator is not None else BlockEvaluator(kern, intervals)
        model = k.model
        self.N = N = int(intervals)
        self.n = ev.n
        self.parameter_index = model.parameter_index(parameter)
        self.theta_layout = ParameterLayout([("mesh", N + 1)] + [(name, 1) for name in model.parameters if name != parameter])
        self.n_theta = self.theta_layout.size
        self.jacobian_pattern = ev.pattern
        observables = tuple(model.observables)
        extrema = tuple(model.extrema)
        self.monitor_names = tuple(monitors)
        self.event_names = tuple(events or {})
        # scalar j = quantity[index_j] - offset_j over quantities (observables..., extrema...)
        def index(name: str) -> int:
            if name in observables:
                return observables.index(name)
            if name in extrema:
                return len(observables) + extrema.index(name)
            raise ValueError(f"{model.name}: no observable or extremum named {name!r}")

        self._scalar_obs = np.array([index(o) for o in monitors.values()]
                                    + [index(o) for o, _ in (events or {}).values()], dtype=int)
        self._scalar_offsets = np.array([0.0] * len(monitors) + [float(c) for _, c in (events or {}).values()])
        self._monitor_obs = {name: observables.index(o) for name, o in monitors.items()}
        self.hvp = Buffers(k.interval_hvp.map("mapped_hvp", "serial", N, [4, 5, 7], []))
        self.ends_hvp = Buffers(k.ends_hvp)
        self._last: Optional[_Point] = None

    # ------------------------------------------------------------------ evaluation
    def parameters(self, p: float, theta: FloatArray) -> Tuple[FloatArray, FloatArray]:
        """Mesh nodes and the model's parameter vector (p inserted at its place)."""
        nodes = theta[: self.N + 1]
        rest = theta[self.N + 1:]
        k = self.parameter_index
        return nodes, np.concatenate([rest[:k], [p], rest[k:]])

    def _evaluate(self, u: FloatArray, p: float, theta: FloatArray) -> _Point:
        key = (float(p), u.tobytes(), theta.tobytes())
        if self._last is not None and self._last.key == key:
            return self._last
        k, ev, N, n = self.kernel, self.evaluator, self.N, self.n
        nodes, params = self.parameters(p, theta)
        F, J = ev(u, np.concatenate([nodes, params]))
        pt = _Point()
        pt.key, pt.F, pt.J = key, F, J
        pt.nodes, pt.params = nodes, params
        B, n_x, n_g, K = k.B, k.n_x, k.n_g, k.K
        pt.blocks, pt.x_end, pt.g = u[:N * B].reshape(N, B), u[N * B:N * B + n_x], u[n - n_g:]
        outs = ev.mapped.outputs
        jints = outs[3].reshape(N, B + n_g, K)
        jres_p = outs[5].reshape(N, k.n_p, k.R)  # interval-major, column-major (R, n_p)
        jints_p = outs[6].reshape(N, k.n_p, K)
        kp = self.parameter_index
        dIdw = np.zeros((K, n))
        dIdw[:, :N * B] = jints[:, :B, :].reshape(N * B, K).T
        dIdw[:, ev.g_cols] += jints[:, B:, :].sum(axis=0).T
        dIdp = jints_p[:, kp, :].sum(axis=0)  # (K,)
        pt.dIdw, pt.dIdp = dIdw, dIdp
        pt.I = ev.ends.inputs[4].copy()
        pt.E = ev.ends.inputs[5].copy()
        e_out = ev.ends.outputs
        n_rows = len(e_out[0])
        rows_local = e_out[1].reshape(-1, n_rows).T.copy()
        rows_p = e_out[5].reshape(-1, n_rows).T[:, kp]
        obs = e_out[2].copy()
        obs_local = e_out[3].reshape(-1, k.n_obs).T if k.n_obs else np.zeros((0, 2 * n_x + n_g + K))
        obs_p = e_out[6].reshape(-1, k.n_obs).T[:, kp] if k.n_obs else np.zeros(0)
        pt.rows_local = rows_local
        # F_p: the interval rows' own dependence, and the dense rows (directly and through I)
        F_p = np.zeros(n)
        F_p[ev.top:ev.top + N * k.R] = jres_p[:, kp, :].ravel()
        F_p[ev.dense_rows] = rows_p + rows_local[:, 2 * n_x + n_g:] @ dIdp
        pt.F_p = F_p
        # gradients of the observables with respect to x = (u, p)
        grad = np.zeros((k.n_obs, n + 1))
        grad[:, :n_x] += obs_local[:, :n_x]
        grad[:, N * B:N * B + n_x] += obs_local[:, n_x:2 * n_x]
        grad[:, ev.g_cols] += obs_local[:, 2 * n_x:2 * n_x + n_g]
        grad[:, :n] += obs_local[:, 2 * n_x + n_g:] @ dIdw
        grad[:, n] = obs_p + obs_local[:, 2 * n_x + n_g:] @ dIdp
        # extrema (piecewise smooth): the active interval's value and derivative
        if k.E:
            ext = outs[4].reshape(N, k.E)
            jext = outs[7].reshape(N, k.C, k.E)
            ext_values, ext_grad = np.empty(k.E), np.zeros((k.E, n + 1))
            for q, (op, _) in enumerate(k.model.extrema.values()):
                i = int(np.argmax(ext[:, q]) if op == "max" else np.argmin(ext[:, q]))
                ext_values[q] = ext[i, q]
                np.add.at(ext_grad[q], ev._interval_cols[i], jext[i, :, q])
            obs, grad = np.concatenate([obs, ext_values]), np.vstack([grad, ext_grad])
        pt.obs, pt.obs_grad = obs, grad
        self._last = pt
        return pt

    def linearize(self, u: FloatArray, p: float, theta: FloatArray) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """F (n,), the nonzeros of J_u in the order of :attr:`jacobian_pattern`, F_p (n,)."""
        pt = self._evaluate(u, p, theta)
        return pt.F, pt.J.data, pt.F_p

    def residual(self, u: FloatArray, p: float, theta: FloatArray) -> FloatArray:
        """F only (no derivative work), unless the point was evaluated in full already."""
        key = (float(p), u.tobytes(), theta.tobytes())
        if self._last is not None and self._last.key == key:
            return self._last.F
        nodes, params = self.parameters(p, theta)
        return self.evaluator.residual(u, np.concatenate([nodes, params]))

    def scalars(self, u: FloatArray, p: float, theta: FloatArray) -> Tuple[FloatArray, FloatArray]:
        """Values and gradients (k, n + 1) of the monitors then the events."""
        pt = self._evaluate(u, p, theta)
        return pt.obs[self._scalar_obs] - self._scalar_offsets, pt.obs_grad[self._scalar_obs]

    def outputs(self, u: FloatArray, p: float, theta: FloatArray) -> Dict[str, float]:
        """Observables and diagnostics by name."""
        pt = self._evaluate(u, p, theta)
        names = self.kernel.model.outputs
        diag = self.evaluator.ends.outputs[4]
        return dict(zip(names, [float(v) for v in np.concatenate([pt.obs[:self.kernel.n_obs], diag])]))

    # ------------------------------------------------------------------ second derivatives
    def _hessian_vector(self, pt: _Point, v: FloatArray, w_rows_interval: FloatArray, w_dense: FloatArray,
                        w_obs: FloatArray) -> FloatArray:
        k, ev, N, n = self.kernel, self.evaluator, self.N, self.n
        B, n_x, n_g, n_p = k.B, k.n_x, k.n_g, k.n_p
        kp = self.parameter_index
        v_u, v_p = v[:n], float(v[n])
        v_P = np.zeros(n_p)
        v_P[kp] = v_p
        v_I = pt.dIdw @ v_u + pt.dIdp * v_p
        # ends: (x_left, x_right, g, params, I)
        inputs = self.ends_hvp.inputs
        inputs[0][:] = pt.blocks[0, :n_x]
        inputs[1][:] = pt.x_end
        inputs[2][:] = pt.g
        inputs[3][:] = pt.params
        inputs[4][:] = pt.I
        inputs[5][:] = pt.E
        inputs[6][:] = w_dense
        inputs[7][:] = w_obs
        inputs[8][:] = np.concatenate([v_u[:n_x], v_u[N * B:N * B + n_x], v_u[n - n_g:], v_P, v_I])
        self.ends_hvp()
        h_e, grad_e = self.ends_hvp.outputs
        o = 2 * n_x + n_g
        mu = grad_e[o + n_p:]
        out = np.zeros(n + 1)
        out[:n_x] += h_e[:n_x]
        out[N * B:N * B + n_x] += h_e[n_x:2 * n_x]
        out[n - n_g:n] += h_e[2 * n_x:o]
        out[n] += h_e[o + kp]
        h_I = h_e[o + n_p:]
        out[:n] += pt.dIdw.T @ h_I
        out[n] += float(pt.dIdp @ h_I)
        # intervals: grad^2(omega_i^T res + mu^T ints) v_i
        a = self.hvp.inputs
        a[0][:] = pt.blocks.ravel()
        nxt = a[1].reshape(N, n_x)
        nxt[:-1] = pt.blocks[1:, :n_x]
        nxt[-1] = pt.x_end
        a[2][:] = pt.nodes[:N]
        a[3][:] = pt.nodes[1:] - pt.nodes[:N]
        a[4][:] = pt.g
        a[5][:] = pt.params
        a[6][:] = w_rows_interval
        a[7][:] = mu
        vz = a[8].reshape(N, k.C + n_p)
        vz[:, :k.C] = v_u[ev._interval_cols]
        vz[:, k.C:] = v_P
        self.hvp()
        per = self.hvp.outputs[0].reshape(N, k.C + n_p)
        np.add.at(out, ev._interval_cols.ravel(), per[:, :k.C].ravel())
        out[n] += per[:, k.C + kp].sum()
        return out

    def second_derivative(self, u: FloatArray, p: float, theta: FloatArray, w: FloatArray, v: FloatArray) -> FloatArray:
        """grad_x (w^T F_x v) = sum_r w_r grad^2 F_r v, x = (u, p): w (n,), v (n + 1,)."""
        pt = self._evaluate(u, p, theta)
        ev = self.evaluator
        w_int = w[ev.top:ev.top + self.N * self.kernel.R]
        return self._hessian_vector(pt, v, w_int, w[ev.dense_rows], np.zeros(self.kernel.n_obs))

    def monitor_hessian_vector(self, key: str, u: FloatArray, p: float, theta: FloatArray, v: FloatArray) -> FloatArray:
        """Hessian of monitor ``key`` with respect to x = (u, p) times v."""
        pt = self._evaluate(u, p, theta)
        w_obs = np.zeros(self.kernel.n_obs)
        w_obs[self._monitor_obs[key]] = 1.0  # monitors are observables (smooth)
        n_dense = len(self.evaluator.dense_rows)
        return self._hessian_vector(pt, v, np.zeros(self.N * self.kernel.R), np.zeros(n_dense), w_obs)
