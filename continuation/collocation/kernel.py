"""Block evaluation of a collocation BVP: CasADi kernels built once per (model, degree, scheme).

The fully expanded CasADi graph of :class:`~continuation.collocation.compiled.CompiledBVP` is
rebuilt (and differentiated) for every number of intervals N met, which costs 0.1-1 s per N.
Here the work is split at the interval boundary instead:

* ``interval``: one interval's residual rows, their dense Jacobian with respect to the
  interval's unknowns (its block, the next node's states, the globals), the interval's
  contribution to every integral with its gradient, and the extrema -- built once;
* ``ends``: the boundary conditions, the equations of the globals and the observables as
  functions of the end states, the globals, the parameters and the integrals, with their
  Jacobians -- built once.

For any N the interval kernel is mapped over the intervals (a CasADi ``map``: no new graph)
and the sparse Jacobian is assembled with NumPy from the block Jacobians through index maps
computed once per N (the chain rule through the integrals for the dense rows).  The result is
the same F and J as the expanded graph up to rounding.

The mapped kernels (``interval``, ``interval_values``, ``interval_hvp``) may run as generated C
(:mod:`.codegen`, switched by ``DROPLOON_CODEGEN``; the same results bit for bit); the SX
functions stay in :attr:`Kernel.sx`.
"""
from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING, Hashable, List, Optional, Tuple

import casadi as ca
import numpy as np
import numpy.typing as npt

from .._lazy import lazy_module
from .._typing import ArrayLike, FloatArray, IntArray
from .model import BVPModel, EndView
from .scheme import scheme as get_scheme

if TYPE_CHECKING:
    import scipy.sparse as sps
else:
    sps = lazy_module("scipy.sparse")

__all__ = ["Kernel", "kernel", "BlockEvaluator", "Buffers"]


class Buffers:
    """Zero-copy evaluation of a CasADi Function: inputs and outputs are preallocated arrays.

    Dense matrices are stored column-major by CasADi: ``inputs[i]`` / ``outputs[i]`` are flat
    arrays of ``nnz`` entries in that order.  Not re-entrant.
    """

    def __init__(self, function: ca.Function) -> None:
        self.function = function
        self.inputs: List[FloatArray] = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self.outputs: List[FloatArray] = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        self._buffer, self._trigger = function.buffer()
        # third-party stubs: casadi's declares a ``size`` argument that its SWIG wrapper rejects
        # (call-arg), numpy's gives ndarray ``__buffer__`` only for Python >= 3.12 (arg-type)
        for i, array in enumerate(self.inputs):
            self._buffer.set_arg(i, memoryview(array))  # type: ignore[call-arg, arg-type]
        for i, array in enumerate(self.outputs):
            self._buffer.set_res(i, memoryview(array))  # type: ignore[call-arg, arg-type]

    def __call__(self) -> None:
        self._trigger()


class Kernel:
    """The per-(model, degree, scheme) CasADi functions (see the module docstring)."""

    def __init__(self, model: BVPModel, degree: int, kind: str) -> None:
        from .compiled import Layout, interval_function, reference_rows

        self.model = model
        self.scheme = get_scheme(degree, kind)
        lay = Layout(model, 1, self.scheme.degree)
        self.n_x, self.n_y, self.n_g, self.B = lay.n_x, lay.n_y, lay.n_g, lay.block
        self.n_p = len(model.parameters)
        self.K, self.E = len(model.integrals), len(model.extrema)
        base = interval_function(model, self.scheme)
        block = ca.SX.sym("block", self.B)
        x_next = ca.SX.sym("x_next", self.n_x)
        t0, h = ca.SX.sym("t0"), ca.SX.sym("h")
        g = ca.SX.sym("g", self.n_g)
        params = ca.SX.sym("params", self.n_p)
        outs = base.call([block, x_next, t0, h, g, params])
        res, integrals, extrema = outs[0], outs[1:1 + self.K], outs[1 + self.K:]
        ints = ca.vertcat(*integrals) if integrals else ca.SX(0, 1)
        ext = ca.vertcat(*extrema) if extrema else ca.SX(0, 1)
        unknowns = ca.vertcat(block, x_next, g)
        self.R = res.numel()
        self.C = unknowns.numel()
        jac_res = ca.jacobian(res, unknowns)
        jac_int = ca.jacobian(ints, ca.vertcat(block, g))
        self.res_pattern = jac_res.sparsity()
        self.int_pattern = jac_int.sparsity()
        # values only (residual rows, integrals, extrema): what a residual evaluation needs
        self.interval_values = ca.Function("interval_values", [block, x_next, t0, h, g, params], [res, ints, ext])
        self.interval = ca.Function(
            "interval_kernel", [block, x_next, t0, h, g, params],
            [res, jac_res, ints, ca.densify(jac_int), ext,  # jac_res: its structural nonzeros only
             ca.densify(ca.jacobian(res, params)), ca.densify(ca.jacobian(ints, params)),
             ca.densify(ca.jacobian(ext, unknowns))])  # extrema: the derivative of the active point
        # second derivatives: grad_z (grad(omega^T res + mu^T ints) . v) over z = (block, x_next, g, params)
        omega, mu = ca.SX.sym("omega", self.R), ca.SX.sym("mu", self.K)
        z = ca.vertcat(unknowns, params)
        v = ca.SX.sym("v", z.numel())
        weighted = ca.dot(omega, res) + (ca.dot(mu, ints) if self.K else 0)
        directional = ca.dot(ca.gradient(weighted, z), v)
        self.interval_hvp = ca.Function(
            "interval_hvp", [block, x_next, t0, h, g, params, omega, mu, v], [ca.densify(ca.gradient(directional, z))])
        # ---- ends
        n_x = self.n_x
        xl, xr = ca.SX.sym("x_left", n_x), ca.SX.sym("x_right", n_x)
        I_sym, E_sym = ca.SX.sym("I", self.K), ca.SX.sym("E", self.E)
        length = model.length(params)
        left_ref, _ = reference_rows(model, ca.SX.zeros(1, 1), params)
        right_ref, _ = reference_rows(model, ca.reshape(length, 1, 1), params)
        view = EndView(model, xl + left_ref, xr + right_ref, xl, xr, g, params,
                       dict(zip(model.integrals, ca.vertsplit(I_sym))) if self.K else {},
                       dict(zip(model.extrema, ca.vertsplit(E_sym))) if self.E else {})
        left, right, eqs = (ca.vertcat(*rows) if len(rows) else ca.SX(0, 1)
                            for rows in (model.left(view), model.right(view), model.equations(view)))
        self.n_left, self.n_right, self.n_eq = left.numel(), right.numel(), eqs.numel()
        rows = ca.vertcat(left, right, eqs)
        if ca.depends_on(rows, E_sym) if self.E else False:
            raise ValueError(f"{model.name}: boundary conditions and equations must not use extrema (not differentiable)")
        obs = ca.vertcat(*[fn(view) for fn in model.observables.values()]) if model.observables else ca.SX(0, 1)
        diag = ca.vertcat(*[fn(view) for fn in model.diagnostics.values()]) if model.diagnostics else ca.SX(0, 1)
        self.n_obs = obs.numel()
        #: the ends' local variables y = (x_left, x_right, g) and the integrals I
        local = ca.vertcat(xl, xr, g, I_sym)
        self.ends_values = ca.Function("ends_values", [xl, xr, g, params, I_sym, E_sym], [rows, obs, diag])
        self.ends = ca.Function(
            "ends_kernel", [xl, xr, g, params, I_sym, E_sym],
            [rows, ca.densify(ca.jacobian(rows, local)), obs, ca.densify(ca.jacobian(obs, local)), diag,
             ca.densify(ca.jacobian(rows, params)), ca.densify(ca.jacobian(obs, params))])
        self.rows_pattern = ca.jacobian(rows, local).sparsity()
        # second derivatives of w_rows^T rows + w_obs^T obs over (x_left, x_right, g, params, I)
        w_rows, w_obs = ca.SX.sym("w_rows", rows.numel()), ca.SX.sym("w_obs", self.n_obs)
        e = ca.vertcat(xl, xr, g, params, I_sym)
        v_e = ca.SX.sym("v_e", e.numel())
        weighted_ends = ca.dot(w_rows, rows) + (ca.dot(w_obs, obs) if self.n_obs else 0)
        gradient_e = ca.gradient(weighted_ends, e)
        self.ends_hvp = ca.Function(
            "ends_hvp", [xl, xr, g, params, I_sym, E_sym, w_rows, w_obs, v_e],
            [ca.densify(ca.gradient(ca.dot(gradient_e, v_e), e)), ca.densify(gradient_e)])
        # ---- optional generated C for the mapped (hot) kernels; the ends cost microseconds
        #: the CasADi (SX) functions, whatever runs (the reference of the generated C)
        self.sx = {"interval": self.interval, "interval_values": self.interval_values, "interval_hvp": self.interval_hvp}
        from .codegen import compiled_functions  # not at import: `import shells` stays light

        names = tuple(self.sx)
        functions = compiled_functions([self.sx[name] for name in names])  # the SX ones unless switched on
        self.interval, self.interval_values, self.interval_hvp = functions
        #: names of the kernels that run as generated C (empty: all are SX)
        self.generated: Tuple[str, ...] = tuple(name for name, f in zip(names, functions) if f is not self.sx[name])


@lru_cache(maxsize=None)
def _kernel(key: Hashable, model: BVPModel, degree: int, kind: str) -> Kernel:
    return Kernel(model, degree, kind)


def kernel(model: BVPModel, degree: int, kind: str, key: Optional[Hashable] = None) -> Kernel:
    """The cached :class:`Kernel` (``key`` identifies the model structure, default the model)."""
    return _kernel(model if key is None else key, model, int(degree), kind)


class BlockEvaluator:
    """(F, J) of the collocation BVP on N intervals from the mapped kernels.

    Same call signature and results as :class:`~continuation.collocation.newton.SparseEvaluator`
    on the expanded graph: ``evaluate(w, theta) -> (F, J)`` with J a SciPy CSC matrix of the
    fixed pattern :attr:`pattern`.
    """

    def __init__(self, kern: Kernel, intervals: int) -> None:
        self.kernel = k = kern
        self.N = N = int(intervals)
        # the globals and parameters are shared by all intervals (not repeated)
        self.mapped = Buffers(k.interval.map("mapped_interval", "serial", N, [4, 5], []))
        self.ends = Buffers(k.ends)
        # residual-only evaluation (chord iterations, checks, outputs): no Jacobian work
        self.mapped_values = Buffers(k.interval_values.map("mapped_values", "serial", N, [4, 5], []))
        self.ends_values = Buffers(k.ends_values)
        n_x, B, n_g = k.n_x, k.B, k.n_g
        self.n = n = N * B + n_x + n_g
        self.top = k.n_left
        self.g_cols = np.arange(n - n_g, n)
        # ---- columns of every interval's unknowns [block, x_next, g] in w
        block_cols = np.arange(N)[:, None] * B + np.arange(B)[None, :]
        next_cols = np.where(np.arange(N)[:, None] < N - 1, (np.arange(N)[:, None] + 1) * B + np.arange(n_x)[None, :],
                             N * B + np.arange(n_x)[None, :])
        interval_cols = np.concatenate([block_cols, next_cols, np.broadcast_to(self.g_cols, (N, n_g))], axis=1)  # (N, C)
        # structural nonzeros of the interval rows (the kernel's pattern, for every interval)
        rp = k.res_pattern
        r_rows = np.array(rp.row(), dtype=np.int64)
        r_cols = np.repeat(np.arange(k.C), np.diff(np.array(rp.colind())))
        rows_i = self.top + np.arange(N)[:, None] * k.R + r_rows[None, :]  # (N, nnz_r)
        cols_i = interval_cols[:, r_cols]
        self._res_select = (r_rows, r_cols)  # positions in the dense (R, C) block Jacobian
        # dense rows (left, right, equations): all columns they can reach
        n_dense = k.n_left + k.n_right + k.n_eq
        dense_row_ids = np.concatenate([np.arange(k.n_left), n - k.n_eq - k.n_right + np.arange(k.n_right),
                                        n - k.n_eq + np.arange(k.n_eq)])
        self.dense_rows = dense_row_ids
        dense_pattern = self._dense_pattern(n_dense)
        d_rows, d_cols = np.nonzero(dense_pattern)
        all_rows = np.concatenate([rows_i.ravel(), dense_row_ids[d_rows]])
        all_cols = np.concatenate([cols_i.ravel(), d_cols])
        order = np.lexsort((all_rows, all_cols))  # CSC: by column, then row
        self._order = order
        self._dense_select = (d_rows, d_cols)
        self.pattern: Tuple[IntArray, IntArray] = (all_rows[order].astype(np.int32),
                        np.searchsorted(all_cols[order], np.arange(n + 1)).astype(np.int32))
        self._template = sps.csc_matrix((np.zeros(len(order)), self.pattern[0], self.pattern[1]), shape=(n, n))
        self._template.has_sorted_indices = True  # (checked once here, a flag on every copy)
        self._template.indices.setflags(write=False)
        self._template.indptr.setflags(write=False)
        self._interval_cols = interval_cols
        self._block_cols = block_cols
        # quadrature gradients: columns [block, g] of every interval
        self._int_cols = np.concatenate([block_cols, np.broadcast_to(self.g_cols, (N, n_g))], axis=1)

    def _dense_pattern(self, n_dense: int) -> npt.NDArray[np.bool_]:
        """Structural pattern (n_dense, n) of the boundary and equation rows (chain rule through I)."""
        k, N, n = self.kernel, self.N, self.n
        rp = np.array(ca.DM(k.rows_pattern, 1).full(), dtype=bool)  # (n_dense, 2 n_x + n_g + K)
        n_x, n_g = k.n_x, k.n_g
        out = np.zeros((n_dense, n), dtype=bool)
        out[:, :n_x] |= rp[:, :n_x]  # x_left: the states at tau = 0 of interval 0
        out[:, N * k.B:N * k.B + n_x] |= rp[:, n_x:2 * n_x]
        out[:, self.g_cols] |= rp[:, 2 * n_x:2 * n_x + n_g]
        if k.K:
            ip = np.array(ca.DM(k.int_pattern, 1).full(), dtype=bool)  # (K, B + n_g)
            reach = np.zeros((k.K, n), dtype=bool)
            block_cols = np.arange(N)[:, None] * k.B + np.arange(k.B)[None, :]
            for q in range(k.K):  # K integrals (a handful), vectorised over intervals
                reach[q, block_cols[:, ip[q, :k.B]].ravel()] = True
                reach[q, self.g_cols[ip[q, k.B:]]] = True
            uses = rp[:, 2 * n_x + n_g:]  # (n_dense, K)
            out |= (uses.astype(int) @ reach.astype(int)) > 0
        return out

    def __call__(self, w: ArrayLike, theta: FloatArray) -> Tuple[FloatArray, sps.csc_matrix]:
        k, N, n = self.kernel, self.N, self.n
        n_x, B, n_g = k.n_x, k.B, k.n_g
        w = np.asarray(w, dtype=float)
        nodes = theta[:N + 1]
        params = theta[N + 1:]
        blocks = w[:N * B].reshape(N, B)
        x_end = w[N * B:N * B + n_x]
        g = w[n - n_g:]
        # mapped inputs, column-major: blocks (B, N) is w's block part as it is stored
        a_block, a_next, a_t0, a_h, a_g, a_p = self.mapped.inputs
        a_block[:] = w[:N * B]
        nxt = a_next.reshape(N, n_x)
        nxt[:-1] = blocks[1:, :n_x]
        nxt[-1] = x_end
        a_t0[:] = nodes[:N]
        a_h[:] = nodes[1:] - nodes[:N]
        a_g[:] = g
        a_p[:] = params
        self.mapped()
        res, jres, ints, jints, ext = self.mapped.outputs[:5]
        # the nonzeros of each interval's residual Jacobian, in the CSC order of its pattern
        jres = jres.reshape(N, -1)
        F = np.empty(n)
        F[self.top:self.top + N * k.R] = res
        I = ints.reshape(N, k.K).sum(axis=0)
        ext = ext.reshape(N, k.E)
        E = np.array([ext[:, q].max() if op == "max" else ext[:, q].min()
                      for q, (op, _) in enumerate(k.model.extrema.values())])
        e_xl, e_xr, e_g, e_p, e_I, e_E = self.ends.inputs
        e_xl[:] = blocks[0, :n_x]
        e_xr[:] = x_end
        e_g[:] = g
        e_p[:] = params
        e_I[:] = I
        e_E[:] = E
        self.ends()
        rows = self.ends.outputs[0]
        jrows = self.ends.outputs[1].reshape(-1, len(rows)).T  # column-major (n_rows, n_local)
        F[self.dense_rows] = rows
        # dense rows: local columns, then through the integrals
        dense = np.zeros((len(rows), n))
        dense[:, :n_x] += jrows[:, :n_x]
        dense[:, N * B:N * B + n_x] += jrows[:, n_x:2 * n_x]
        dense[:, self.g_cols] += jrows[:, 2 * n_x:2 * n_x + n_g]
        if k.K:
            jints = jints.reshape(N, B + n_g, k.K)  # interval-major, column-major (B + n_g, K)
            dIdw = np.zeros((k.K, n))
            dIdw[:, :N * B] = jints[:, :B, :].reshape(N * B, k.K).T
            dIdw[:, self.g_cols] += jints[:, B:, :].sum(axis=0).T
            dense += jrows[:, 2 * n_x + n_g:] @ dIdw
        values = np.concatenate([jres.ravel(), dense[self._dense_select]])
        return F, self._jacobian(values[self._order])

    def _jacobian(self, data: FloatArray) -> sps.csc_matrix:
        """A CSC matrix of the fixed pattern with nonzeros ``data``, without SciPy's format checks.

        The index arrays are the template's, shared by every matrix and read-only (an in-place
        change of the structure raises instead of corrupting the others); 14 us against 80 us
        for ``copy()`` and the data assignment.
        """
        J = sps.csc_matrix.__new__(sps.csc_matrix)
        J.__dict__.update(self._template.__dict__)
        J.data = data
        return J

    def _observables(self, w: ArrayLike, theta: FloatArray) -> None:
        self(w, theta)  # the mapped interval kernel and the ends kernel at (w, theta)

    def values(self, w: ArrayLike, theta: FloatArray) -> Tuple[FloatArray, FloatArray, FloatArray]:
        """F (n,), the observables and the diagnostics at (w, theta), without any derivative."""
        k, N, n = self.kernel, self.N, self.n
        n_x, B, n_g = k.n_x, k.B, k.n_g
        w = np.asarray(w, dtype=float)
        nodes, params = theta[:N + 1], theta[N + 1:]
        blocks = w[:N * B].reshape(N, B)
        x_end, g = w[N * B:N * B + n_x], w[n - n_g:]
        a_block, a_next, a_t0, a_h, a_g, a_p = self.mapped_values.inputs
        a_block[:] = w[:N * B]
        nxt = a_next.reshape(N, n_x)
        nxt[:-1] = blocks[1:, :n_x]
        nxt[-1] = x_end
        a_t0[:] = nodes[:N]
        a_h[:] = nodes[1:] - nodes[:N]
        a_g[:] = g
        a_p[:] = params
        self.mapped_values()
        res, ints, ext = self.mapped_values.outputs
        F = np.empty(n)
        F[self.top:self.top + N * k.R] = res
        e = self.ends_values.inputs
        e[0][:] = blocks[0, :n_x]
        e[1][:] = x_end
        e[2][:] = g
        e[3][:] = params
        e[4][:] = ints.reshape(N, k.K).sum(axis=0)
        ext = ext.reshape(N, k.E)
        e[5][:] = [ext[:, q].max() if op == "max" else ext[:, q].min() for q, (op, _) in enumerate(k.model.extrema.values())]
        self.ends_values()
        rows, obs, diag = self.ends_values.outputs
        F[self.dense_rows] = rows
        return F, obs.copy(), diag.copy()

    def residual(self, w: ArrayLike, theta: FloatArray) -> FloatArray:
        """F (n,) at (w, theta), without the Jacobian."""
        return self.values(w, theta)[0]

    def outputs(self, w: ArrayLike, theta: FloatArray) -> FloatArray:
        """The observables then the diagnostics at (w, theta)."""
        _, obs, diag = self.values(w, theta)
        return np.concatenate([obs, diag])

    def observable_gradients(self, w: ArrayLike, theta: FloatArray) -> FloatArray:
        """d(observables)/dw, shape (n_obs, n): through the end states, the globals and the integrals."""
        self._observables(w, theta)
        k, N, n = self.kernel, self.N, self.n
        n_x, B, n_g, K = k.n_x, k.B, k.n_g, k.K
        obs_local = self.ends.outputs[3].reshape(-1, k.n_obs).T
        grad = np.zeros((k.n_obs, n))
        grad[:, :n_x] += obs_local[:, :n_x]
        grad[:, N * B:N * B + n_x] += obs_local[:, n_x:2 * n_x]
        grad[:, self.g_cols] += obs_local[:, 2 * n_x:2 * n_x + n_g]
        if K:
            jints = self.mapped.outputs[3].reshape(N, B + n_g, K)
            dIdw = np.zeros((K, n))
            dIdw[:, :N * B] = jints[:, :B, :].reshape(N * B, K).T
            dIdw[:, self.g_cols] += jints[:, B:, :].sum(axis=0).T
            grad += obs_local[:, 2 * n_x + n_g:] @ dIdw
        return grad
