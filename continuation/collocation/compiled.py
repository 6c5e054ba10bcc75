"""Orthogonal collocation of a declared :class:`~continuation.collocation.model.BVPModel`.

Unknowns ``w`` (ordered interval by interval so that the Jacobian is banded with a border):

    for each interval i = 0..N-1:  Z_i = [x at tau = 0, x at tau_1..tau_d]  (n_x (d + 1))
                                   Y_i = y at tau_1..tau_d                  (n_y d)
    x at the right end                                                      (n_x)
    globals g                                                               (n_g)

The states are stored as deviations from the model's reference x_ref(s) (zero if it has
none).  Residual rows, in blocks addressed by name (:attr:`CompiledBVP.rows`):

    "left"       the left boundary conditions
    "intervals"  per interval: collocation Z C - h L (f - f_ref) (n_x d), algebraic
                 residuals (n_y d), continuity Z D - x_next (n_x)
    "right"      the right boundary conditions
    "equations"  the equations of the global unknowns

All numbers enter through the parameter vector ``theta`` (:class:`ParameterLayout`): the
mesh nodes on t in [0, 1] and the model's parameters.  The CasADi functions are built once
per (model, N, degree, scheme): moving the mesh or changing a parameter costs no rebuild.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Dict, Hashable, Mapping, Optional, Sequence, Tuple

import casadi as ca
import numpy as np

from .._typing import ArrayLike, Expression, FloatArray, IntArray
from ..sparse_ad import sparse_jacobian
from .model import BVPModel, EndView, StageView
from .scheme import CollocationScheme
from .scheme import scheme as get_scheme

if TYPE_CHECKING:  # imported on first use only at run time (kernel and condensation import this module)
    from .condensation import CondensedSolver
    from .kernel import BlockEvaluator, Kernel
    from .newton import Evaluator

__all__ = ["CompiledBVP", "Layout", "ParameterLayout", "compiled_bvp", "BACKENDS"]

#: how the discretised functions are evaluated: "kernel" (per-(model, degree) kernels mapped over
#: the intervals, nothing built per mesh size) or "expanded" (one CasADi graph per mesh size)
BACKENDS = ("kernel", "expanded")


class ParameterLayout:
    """Named slices of a parameter vector: the one place that knows the order.

    Parameters
    ----------
    fields : sequence of (name, size)
    """

    def __init__(self, fields: Sequence[Tuple[str, int]]) -> None:
        self.fields = tuple((str(name), int(size)) for name, size in fields)
        self.slices: Dict[str, slice] = {}
        start = 0
        for name, size in self.fields:
            if name in self.slices:
                raise ValueError(f"duplicate parameter field {name!r}")
            self.slices[name] = slice(start, start + size)
            start += size
        self.size = start

    @property
    def names(self) -> Tuple[str, ...]:
        return tuple(name for name, _ in self.fields)

    def pack(self, values: Mapping[str, ArrayLike]) -> FloatArray:
        """The vector from a mapping name -> value(s); every field must be given."""
        missing = [name for name in self.slices if name not in values]
        if missing:
            raise ValueError(f"missing parameter values {missing}")
        out = np.empty(self.size)
        for name, sl in self.slices.items():
            value = np.asarray(values[name], dtype=float).ravel()
            if value.size != sl.stop - sl.start:
                raise ValueError(f"parameter {name!r} needs {sl.stop - sl.start} values, got {value.size}")
            out[sl] = value
        return out

    def get(self, vector: ArrayLike, name: str) -> FloatArray:
        """The values of one field (a view)."""
        return np.asarray(vector)[self.slices[name]]

    def unpack(self, vector: ArrayLike) -> Dict[str, FloatArray]:
        return {name: self.get(vector, name) for name in self.slices}

    def symbols(self, vector: Expression) -> Dict[str, Expression]:
        """Named slices of a CasADi symbol of size :attr:`size`."""
        return {name: vector[sl] for name, sl in self.slices.items()}


@dataclass
class Layout:
    """Index bookkeeping of the unknown vector (NumPy views by name)."""

    model: BVPModel
    intervals: int
    degree: int

    @property
    def n_x(self) -> int:
        return len(self.model.states)

    @property
    def n_y(self) -> int:
        return len(self.model.algebraic)

    @property
    def n_g(self) -> int:
        return len(self.model.globals)

    @property
    def block(self) -> int:
        return self.n_x * (self.degree + 1) + self.n_y * self.degree

    @property
    def size(self) -> int:
        return self.intervals * self.block + self.n_x + self.n_g

    def states(self, w: FloatArray) -> Tuple[FloatArray, FloatArray]:
        """State unknowns at the interpolation nodes, shape (N, n_x, d + 1), and at the right end (n_x,)."""
        blocks = w[: self.intervals * self.block].reshape(self.intervals, self.block)
        z = blocks[:, : self.n_x * (self.degree + 1)].reshape(self.intervals, self.degree + 1, self.n_x)
        end = w[self.intervals * self.block: self.intervals * self.block + self.n_x]
        return np.transpose(z, (0, 2, 1)), end

    def algebraic(self, w: FloatArray) -> FloatArray:
        """Algebraic unknowns at the collocation points, shape (N, n_y, d)."""
        blocks = w[: self.intervals * self.block].reshape(self.intervals, self.block)
        y = blocks[:, self.n_x * (self.degree + 1):].reshape(self.intervals, self.degree, self.n_y)
        return np.transpose(y, (0, 2, 1))

    def globals(self, w: FloatArray) -> FloatArray:
        return w[self.size - self.n_g:]

    def glob(self, w: FloatArray, name: str) -> float:
        """One global unknown by name."""
        return float(self.globals(w)[self.model.global_index(name)])

    def global_position(self, name: str) -> int:
        """Index of a global unknown in w."""
        return self.size - self.n_g + self.model.global_index(name)

    def pack(self, z: FloatArray, y: FloatArray, end: ArrayLike, g: ArrayLike) -> FloatArray:
        """Inverse of :meth:`states` / :meth:`algebraic` / :meth:`globals`."""
        zz = np.transpose(z, (0, 2, 1)).reshape(self.intervals, -1)
        yy = np.transpose(y, (0, 2, 1)).reshape(self.intervals, -1)
        return np.concatenate([np.hstack([zz, yy]).ravel(), np.asarray(end, float), np.asarray(g, float)])


def reference_rows(model: BVPModel, s: Expression, params: Expression) -> Tuple[Expression, Expression]:
    """x_ref(s) and dx_ref/ds as (n_x, m) CasADi matrices (zero rows for states without one)."""
    reference = model.reference(s, params) if model.reference is not None else {}
    unknown = set(reference) - set(model.states)
    if unknown:
        raise ValueError(f"{model.name}: reference for unknown states {sorted(unknown)}")
    zeros = ca.DM.zeros(1, s.shape[1])
    values = [reference[name][0] if name in reference else zeros for name in model.states]
    derivatives = [reference[name][1] if name in reference else zeros for name in model.states]
    return ca.vertcat(*values), ca.vertcat(*derivatives)


def interval_function(m: BVPModel, sch: CollocationScheme) -> ca.Function:
    """One interval: (block, x_next, t0, h, g, params) -> (residual rows, integrals..., extrema...)."""
    lay = Layout(m, 1, sch.degree)
    n_x, n_y, n_g, d = lay.n_x, lay.n_y, lay.n_g, sch.degree
    block = ca.SX.sym("block", lay.block)
    z = ca.reshape(block[: n_x * (d + 1)], n_x, d + 1)  # column j: states at node j
    y = ca.reshape(block[n_x * (d + 1):], n_y, d)  # column j: algebraics at tau_j
    x_next = ca.SX.sym("x_next", n_x)
    t0 = ca.SX.sym("t0")
    h = ca.SX.sym("h")
    g = ca.SX.sym("g", n_g)
    params = ca.SX.sym("params", len(m.parameters))
    length = m.length(params)
    s = length * (t0 + h * ca.DM(sch.tau).T)  # 1 x d
    ref, ref_derivative = reference_rows(m, s, params)
    view = StageView(m, s, z[:, 1:] + ref, y, g, params)
    rates, algebraic = m.dynamics(view)
    if set(rates) != set(m.states) or len(rates) != n_x:
        raise ValueError(f"{m.name}: dynamics must give d/ds of every state {m.states}, got {tuple(rates)}")
    f = ca.vertcat(*[rates[name] for name in m.states])
    if len(algebraic) != n_y:
        raise ValueError(f"{m.name}: dynamics must give {n_y} algebraic residuals, got {len(algebraic)}")
    colloc = ca.mtimes(z, ca.DM(sch.derivative)) - h * length * (f - ref_derivative)
    continuity = ca.mtimes(z, ca.DM(sch.end)) - x_next
    residual = ca.vertcat(ca.vec(colloc), ca.vec(ca.vertcat(*algebraic)) if n_y else ca.SX(0, 1), continuity)
    w_quad = h * length * ca.DM(sch.weights).T
    integrals = []
    for integral in m.integrals.values():
        factors, integrand = integral if isinstance(integral, tuple) else ((), integral)
        weights = w_quad
        for factor in factors:  # constant factors scale the quadrature weights, in order
            weights = weights * factor
        integrals.append(ca.sum2(weights * integrand(view)))
    # extrema over the collocation points and, in the last interval, the end of the domain t = 1
    # (where e.g. a tension may be smallest; Gauss points exclude it): the states there, the
    # algebraic unknowns extrapolated from the stages (degree d - 1, error O(h^d))
    s_end = length * (t0 + h)
    ref_end, _ = reference_rows(m, ca.reshape(s_end, 1, 1), params)
    y_end = ca.mtimes(y, ca.DM(_extrapolation_to_end(sch.tau))) if n_y else ca.SX(0, 1)
    end_view = StageView(m, s_end, x_next + ref_end, y_end, g, params)
    last = t0 + h >= 1.0 - 1e-9  # the mesh nodes lie on t in [0, 1]
    extrema = []
    for op, expr in m.extrema.values():
        reduce = ca.mmax if op == "max" else ca.mmin
        stages = expr(view)
        extrema.append(ca.if_else(last, reduce(ca.horzcat(stages, expr(end_view))), reduce(stages)))
    return ca.Function("interval", [block, x_next, t0, h, g, params], [residual, *integrals, *extrema])


def _extrapolation_to_end(tau: FloatArray) -> FloatArray:
    """Weights l_j(1) of the Lagrange polynomials through the collocation points tau_j, shape (d,)."""
    d = len(tau)
    return np.array([np.prod([(1.0 - tau[k]) / (tau[j] - tau[k]) for k in range(d) if k != j]) for j in range(d)])


class CompiledBVP:
    """CasADi functions of the collocation discretisation of one model on N intervals.

    Functions (all take ``w`` of size :attr:`size` and ``theta`` of :attr:`parameters`):

    * ``residual(w, theta) -> F`` (size n)
    * ``residual_jacobian(w, theta) -> (F, J)`` with J sparse n x n (pattern
      :attr:`jacobian_pattern`)
    * ``outputs(w, theta)`` -> the model's observables then diagnostics (:attr:`output_names`)
    * ``outputs_jacobian(w, theta)`` -> d(observables)/dw (dense rows)
    * ``parameter_jacobian(w, theta)`` -> dF/dtheta (built on first use)
    * ``observable_parameter_jacobian(w, theta)`` -> d(observables)/dtheta at fixed w (built on first use)
    """

    # the CasADi functions of the expanded graph: instance attributes set by _build, which
    # __getattr__ calls on first access for the kernel backend
    residual: ca.Function
    residual_jacobian: ca.Function
    outputs: ca.Function
    outputs_jacobian: ca.Function
    _symbols: Tuple[Expression, Expression, Expression]  # (w, theta, residual)
    #: residual rows by block name ("left", "intervals", "right", "equations")
    rows: Dict[str, slice]
    #: the CSC pattern (row indices, column pointers) of J
    jacobian_pattern: Tuple[IntArray, IntArray]
    # the kernel backend only
    kernel: Kernel
    block_evaluator: BlockEvaluator

    def __init__(self, model: BVPModel, intervals: int, degree: int, kind: str, backend: str = "kernel",
                 key: Optional[Hashable] = None) -> None:
        self.model = model
        self.scheme: CollocationScheme = get_scheme(degree, kind)
        self.intervals = int(intervals)
        if self.intervals < 1:
            raise ValueError(f"intervals must be >= 1, got {intervals!r}")
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        self.backend = backend
        self.layout = Layout(model, self.intervals, self.scheme.degree)
        self.parameters = ParameterLayout([("mesh", self.intervals + 1)] + [(name, 1) for name in model.parameters])
        self.output_names = model.outputs
        self.observable_names = tuple(model.observables)
        if backend == "expanded":
            self._build()
        else:
            from .kernel import BlockEvaluator, kernel

            self.kernel = kernel(model, self.scheme.degree, kind, key)
            self.block_evaluator = BlockEvaluator(self.kernel, self.intervals)
            self.jacobian_pattern = self.block_evaluator.pattern
            k, n, block_rows = self.kernel, self.intervals, self.kernel.R
            self.rows = {
                "left": slice(0, k.n_left),
                "intervals": slice(k.n_left, k.n_left + n * block_rows),
                "right": slice(k.n_left + n * block_rows, k.n_left + n * block_rows + k.n_right),
                "equations": slice(self.layout.size - k.n_eq, self.layout.size),
            }
            if k.n_left + n * block_rows + k.n_right + k.n_eq != self.layout.size:
                raise ValueError(f"{model.name}: {k.n_left} left + {k.n_right} right conditions + {k.n_eq} equations "
                                 f"do not close the system ({self.layout.size} unknowns)")

    def __getattr__(self, name: str) -> object:
        # the CasADi functions of the expanded graph (residual, residual_jacobian, outputs,
        # outputs_jacobian) are built on first use only: the kernel backend does not need them
        if name in ("residual", "residual_jacobian", "outputs", "outputs_jacobian", "_symbols") and name not in self.__dict__:
            self._build()
            return self.__dict__[name]
        raise AttributeError(name)

    @property
    def size(self) -> int:
        return self.layout.size

    @property
    def theta_size(self) -> int:
        return self.parameters.size

    def theta(self, nodes: ArrayLike, values: Mapping[str, float]) -> FloatArray:
        """The parameter vector from mesh nodes and the model parameters by name."""
        nodes = np.asarray(nodes, dtype=float)
        if nodes.shape != (self.intervals + 1,):
            raise ValueError(f"mesh has {nodes.size} nodes, the compiled BVP expects {self.intervals + 1}")
        return self.parameters.pack({"mesh": nodes, **values})

    def nodes(self, theta: FloatArray) -> FloatArray:
        return self.parameters.get(theta, "mesh")

    # ------------------------------------------------------------------ build
    def _interval_function(self) -> ca.Function:
        return interval_function(self.model, self.scheme)

    def _build(self) -> None:
        lay, m = self.layout, self.model
        n_x, d, n = lay.n_x, lay.degree, self.intervals
        w = ca.SX.sym("w", lay.size)
        theta = ca.SX.sym("theta", self.theta_size)
        named = self.parameters.symbols(theta)
        nodes = named["mesh"]
        params = ca.vertcat(*[named[name] for name in m.parameters]) if m.parameters else ca.SX(0, 1)

        blocks = ca.reshape(w[: n * lay.block], lay.block, n)
        z_all = blocks[: n_x * (d + 1), :]
        x_end = w[n * lay.block: n * lay.block + n_x]
        g = w[n * lay.block + n_x:]
        x_start = z_all[:n_x, :]  # states at tau = 0 of each interval
        x_next = ca.horzcat(x_start[:, 1:], x_end)
        t0 = nodes[:n].T
        h = (nodes[1:] - nodes[:n]).T

        mapped = self._interval_function().map(n)
        res, *per_interval = mapped.call([blocks, x_next, t0, h, g, params])
        n_int = len(m.integrals)
        integrals = {name: ca.sum2(v) for name, v in zip(m.integrals, per_interval[:n_int])}
        extrema = {name: (ca.mmax if op == "max" else ca.mmin)(v)
                   for (name, (op, _)), v in zip(m.extrema.items(), per_interval[n_int:])}

        length = m.length(params)
        left_ref, _ = reference_rows(m, ca.SX.zeros(1, 1), params)
        right_ref, _ = reference_rows(m, ca.reshape(length, 1, 1), params)
        left_dev = z_all[:n_x, 0]  # the states at tau = 0 of the first interval
        view = EndView(m, left_dev + left_ref, x_end + right_ref, left_dev, x_end, g, params, integrals, extrema)
        left, right, equations = (ca.vertcat(*rows) if len(rows) else ca.SX(0, 1)
                                  for rows in (m.left(view), m.right(view), m.equations(view)))
        residual = ca.vertcat(left, ca.vec(res), right, equations)
        if residual.numel() != lay.size:
            raise ValueError(f"{m.name}: {left.numel()} left + {right.numel()} right conditions + "
                             f"{equations.numel()} equations do not close the system "
                             f"({residual.numel()} residuals for {lay.size} unknowns)")
        block_rows = (lay.n_x + lay.n_y) * d + n_x
        self.rows = {
            "left": slice(0, left.numel()),
            "intervals": slice(left.numel(), left.numel() + n * block_rows),
            "right": slice(left.numel() + n * block_rows, left.numel() + n * block_rows + right.numel()),
            "equations": slice(lay.size - equations.numel(), lay.size),
        }
        observables = [fn(view) for fn in m.observables.values()]
        diagnostics = [fn(view) for fn in m.diagnostics.values()]
        outputs = ca.vertcat(*observables, *diagnostics)
        jac = sparse_jacobian(residual, w)
        if self.backend == "kernel":  # the kernel's Jacobian pattern and row blocks are authoritative
            assert residual.numel() == lay.size
            self.__dict__["residual"] = ca.Function("residual", [w, theta], [residual])
            self.__dict__["residual_jacobian"] = ca.Function("residual_jacobian", [w, theta], [residual, jac])
            self.__dict__["outputs"] = ca.Function("outputs", [w, theta], [outputs])
            self.__dict__["outputs_jacobian"] = ca.Function(
                "outputs_jacobian", [w, theta], [sparse_jacobian(ca.vertcat(*observables), w, min_dense=0)])
            self.__dict__["_symbols"] = (w, theta, residual)
            return
        self.residual = ca.Function("residual", [w, theta], [residual])
        self.residual_jacobian = ca.Function("residual_jacobian", [w, theta], [residual, jac])
        self.outputs = ca.Function("outputs", [w, theta], [outputs])
        self.outputs_jacobian = ca.Function(
            "outputs_jacobian", [w, theta], [sparse_jacobian(ca.vertcat(*observables), w, min_dense=0)])
        sp = jac.sparsity()
        self.jacobian_pattern = (np.array(sp.row(), dtype=np.int32), np.array(sp.colind(), dtype=np.int32))
        self._symbols = (w, theta, residual)

    def equation_row(self, index: int) -> int:
        """Row of the ``index``-th equation of the global unknowns in the residual."""
        start: int = self.rows["equations"].start
        return start + index

    @cached_property
    def parameter_jacobian(self) -> ca.Function:
        """dF/dtheta (w, theta) -> sparse (n, n_theta) (for sensitivities)."""
        w, theta, residual = self._symbols
        return ca.Function("parameter_jacobian", [w, theta], [ca.jacobian(residual, theta)])

    @cached_property
    def observable_parameter_jacobian(self) -> ca.Function:
        """d(observables)/dtheta at fixed w: (w, theta) -> dense (number of observables, n_theta).

        The explicit dependence of the observables on the parameters (e.g. V/V0 through V0(rho)
        and the quadrature weights through the mesh); with :attr:`parameter_jacobian` it gives the
        total derivative of an observable along the solution by the implicit-function theorem.
        """
        w, theta, _ = self._symbols
        observables = self.outputs(w, theta)[: len(self.observable_names)]
        return ca.Function("observable_parameter_jacobian", [w, theta], [ca.densify(ca.jacobian(observables, theta))])

    @cached_property
    def evaluator(self) -> Evaluator:
        """The buffered (F, J) evaluator of this BVP (one per compiled BVP; not re-entrant)."""
        if self.backend == "kernel":
            return self.block_evaluator
        from .newton import SparseEvaluator

        return SparseEvaluator(self.residual_jacobian, self.jacobian_pattern, self.size, self.theta_size)

    @cached_property
    def condensed_solver(self) -> Optional[CondensedSolver]:
        """The static-condensation factorisation of this BVP's Jacobian (None: use SuperLU)."""
        from .condensation import CondensedSolver

        try:
            return CondensedSolver.from_bvp(self)
        except ValueError:
            return None

    def output_values(self, w: FloatArray, theta: FloatArray) -> Dict[str, float]:
        """Observables and diagnostics by name."""
        if self.backend == "kernel":
            values = self.block_evaluator.outputs(w, theta)
        else:
            values = np.asarray(self.outputs(w, theta), dtype=float).ravel()
        return dict(zip(self.output_names, (float(v) for v in values)))

    def observable_gradients(self, w: FloatArray, theta: FloatArray) -> FloatArray:
        """d(observables)/dw at (w, theta), shape (number of observables, n)."""
        if self.backend == "kernel":
            return self.block_evaluator.observable_gradients(w, theta)
        return np.asarray(self.outputs_jacobian(w, theta).full())


_CACHE: Dict[Tuple[Hashable, int, int, str, str], CompiledBVP] = {}


def compiled_bvp(model: BVPModel, intervals: int, degree: int, kind: str, key: Optional[Hashable] = None,
                 backend: str = "kernel") -> CompiledBVP:
    """The cached :class:`CompiledBVP` of a model and discretisation structure.

    ``key`` identifies the model structure (default: the model object itself); models that
    differ only in parameter values share their compiled functions.
    """
    cache_key = (model if key is None else key, int(intervals), int(degree), kind, backend)
    if cache_key not in _CACHE:
        _CACHE[cache_key] = CompiledBVP(model, intervals, degree, kind, backend=backend, key=key)
    return _CACHE[cache_key]
