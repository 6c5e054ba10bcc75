"""The continuation problem: a residual F(u, p[, theta]) = 0 and its derived functions.

:class:`Problem` wraps a CasADi ``Function`` and builds, once, with algorithmic
differentiation:

* ``F``, the nonzeros of ``J_u = dF/du`` (fixed sparsity pattern) and ``F_p = dF/dp`` in a
  single function (the hot path of every Newton iteration);
* values and gradients with respect to ``x = (u, p)`` of all differentiable monitors and of
  the events;
* the directional second derivative ``grad_x (w^T F_x v)`` needed to locate folds, and
  (lazily, per monitor) Hessian-vector products of monitors for monitor folds.

Every function is evaluated through CasADi's buffer interface (no DM conversions).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Dict, List, Mapping, Optional, Protocol, Tuple, Union, cast

import casadi as ca
import numpy as np

from ._lazy import lazy_module
from ._typing import ArrayLike, Expression, FloatArray, IntArray
from .errors import InvalidInputError, SingularMatrixError
from .linalg import (
    BorderedAssembler,
    CustomFactorization,
    EngineFactorization,
    LinearSolver,
    PlainLU,
    jacobian_product,
)
from .sparse_ad import sparse_jacobian

if TYPE_CHECKING:
    import scipy.sparse as sparse
else:
    sparse = lazy_module("scipy.sparse")

__all__ = ["Problem", "Linearization", "RESERVED_NAMES", "MonitorLike", "RecordedMonitor"]

#: Names that monitors, events and point-callback values must not use (dataset variables).
RESERVED_NAMES = frozenset({
    "p", "point", "special", "step_size", "newton_iterations", "residual_norm",
    "det_sign_jacobian", "det_sign_augmented", "n_unknowns", "problem_index", "arclength",
})

#: a monitor that is only recorded (not differentiable): ``f(u, p) -> float``
RecordedMonitor = Callable[[FloatArray, float], float]
#: a monitor: a CasADi Function (differentiable) or a plain callable (recorded only)
MonitorLike = Union[ca.Function, RecordedMonitor]


class _FunctionBuffer(Protocol):
    """CasADi's FunctionBuffer as called from Python: SWIG derives the byte size from the buffer
    (the stub shipped with CasADi lists it as a third argument)."""

    def set_arg(self, i: int, a: memoryview, /) -> None: ...

    def set_res(self, i: int, a: memoryview, /) -> None: ...


class _BufferedFunction:
    """Evaluate a CasADi Function with dense inputs/outputs through preallocated buffers."""

    def __init__(self, function: ca.Function):
        self.function = function
        self._inputs: List[FloatArray] = [np.zeros(function.nnz_in(i)) for i in range(function.n_in())]
        self._outputs: List[FloatArray] = [np.zeros(function.nnz_out(i)) for i in range(function.n_out())]
        raw, self._evaluate = function.buffer()
        buffer = cast(_FunctionBuffer, raw)
        for i, array in enumerate(self._inputs):
            buffer.set_arg(i, array.data)
        for i, array in enumerate(self._outputs):
            buffer.set_res(i, array.data)
        self._buffer = raw  # keep alive

    def __call__(self, *arguments: Union[float, ArrayLike]) -> List[FloatArray]:
        for target, value in zip(self._inputs, arguments):
            target[...] = value
        self._evaluate()
        return [array.copy() for array in self._outputs]


@dataclass
class Linearization:
    """Residual and first derivatives at one point.

    Attributes
    ----------
    residual : array (n,)
        F(u, p).
    jacobian_values : array (nnz,)
        Nonzeros of J_u in CSC order of :attr:`Problem.jacobian_pattern`.
    parameter_derivative : array (n,)
        F_p(u, p).
    """

    residual: FloatArray
    jacobian_values: FloatArray
    parameter_derivative: FloatArray

    @property
    def residual_norm(self) -> float:
        """Max-norm of the residual (inf if not finite)."""
        if self.residual.size == 0:
            return 0.0
        value = float(np.max(np.abs(self.residual)))
        return value if np.isfinite(value) else np.inf

    def is_finite(self) -> bool:
        """True when residual and derivatives are all finite."""
        return bool(np.isfinite(self.residual).all() and np.isfinite(self.jacobian_values).all()
                    and np.isfinite(self.parameter_derivative).all())


class LazyLinearization(Linearization):
    """A :class:`Linearization` whose derivatives are evaluated on first access.

    A chord iteration of the corrector reuses its factorisation and needs only F: problems whose
    residual is much cheaper than their Jacobian (:class:`continuation.ExternalProblem`) hand
    out this, and the Jacobian is computed only if the corrector refactorises or the tangent
    needs it.  ``load()`` returns (F, J_u nonzeros, F_p); F from it replaces nothing (the
    residual given is the same value).
    """

    def __init__(self, residual: FloatArray, load: Callable[[], Tuple[FloatArray, FloatArray, FloatArray]]):
        self.residual = residual
        self._load = load
        self._derivatives: Optional[Tuple[FloatArray, FloatArray]] = None

    def _loaded(self) -> Tuple[FloatArray, FloatArray]:
        if self._derivatives is None:
            _, jacobian_values, parameter_derivative = self._load()
            self._derivatives = (jacobian_values, parameter_derivative)
        return self._derivatives

    @property
    def jacobian_values(self) -> FloatArray:  # type: ignore[override]  # a field made lazy
        return self._loaded()[0]

    @property
    def parameter_derivative(self) -> FloatArray:  # type: ignore[override]  # a field made lazy
        return self._loaded()[1]

    def is_finite(self) -> bool:
        """True when the residual and the derivatives evaluated so far are all finite."""
        if not np.isfinite(self.residual).all():
            return False
        if self._derivatives is None:
            return True
        return bool(np.isfinite(self._derivatives[0]).all() and np.isfinite(self._derivatives[1]).all())


def _check_function(name: str, function: ca.Function, n: int, n_theta: Optional[int],
                    scalar: bool) -> None:
    if function.n_in() not in (2, 3):
        raise InvalidInputError(f"{name} must have inputs (u, p) or (u, p, theta), got {function.n_in()} inputs")
    if function.n_in() == 3 and n_theta is None:
        raise InvalidInputError(f"{name} takes theta but the residual does not")
    if function.numel_in(0) != n:
        raise InvalidInputError(f"{name}: input u must have {n} elements, got {function.numel_in(0)}")
    if function.numel_in(1) != 1:
        raise InvalidInputError(f"{name}: input p must be a scalar, got {function.numel_in(1)} elements")
    if function.n_in() == 3 and function.numel_in(2) != n_theta:
        raise InvalidInputError(f"{name}: input theta must have {n_theta} elements, got {function.numel_in(2)}")
    for i in range(function.n_in()):
        if not function.sparsity_in(i).is_dense():
            raise InvalidInputError(f"{name}: input {i} must be dense")
    if function.n_out() < 1:
        raise InvalidInputError(f"{name} must have at least one output")
    if scalar and function.numel_out(0) != 1:
        raise InvalidInputError(f"{name} must return a scalar, got {function.numel_out(0)} elements")


class Problem:
    """A residual F(u, p[, theta]) = 0 for continuation in the scalar parameter p.

    Parameters
    ----------
    residual : casadi.Function
        Inputs ``(u, p)`` or ``(u, p, theta)`` (dense; u with n elements, p scalar, theta a
        vector of fixed numeric parameters), first output F with n elements.
    monitors : mapping str -> casadi.Function or callable, optional
        Scalar quantities recorded at every point.  CasADi functions (inputs as the
        residual, with or without theta) are differentiable and can be used for targets and
        monitor folds; plain callables ``f(u, p) -> float`` are only recorded.
    events : mapping str -> casadi.Function, optional
        Scalar functions g(u, p[, theta]) whose zeros along the branch are located exactly.
    theta : array, optional
        Default value of theta (required at run time if the residual takes theta).
    name : str
        Label used in messages.
    linear_solver : LinearSolver, optional
        Structured factorisation of J_u and of the bordered matrices of the engine (the
        :class:`continuation.LinearSolver` protocol), called as
        ``linear_solver(jacobian_values, border_columns, border_rows, corner)`` with the
        nonzeros of J_u in the order of :attr:`jacobian_pattern` and dense borders of shapes
        (n, k), (k, n), (k, k) (all None for J_u alone).  It returns a
        :class:`continuation.Factorization`: ``solve(rhs)`` (rhs of shape (n + k,)),
        ``determinant_sign()`` (sign of the determinant of the whole bordered matrix) and
        optionally ``solve_transposed(rhs)`` (otherwise transposed solves use SuperLU); it
        raises :class:`continuation.SingularMatrixError` for a singular matrix.  Default:
        SuperLU on the assembled sparse matrix.  The attribute of the same name may be
        replaced after construction (e.g. by a solver built from :attr:`jacobian_pattern`).

    Raises
    ------
    InvalidInputError
        (a ValueError) on inconsistent sizes, non-CasADi residual or events, or reserved names.

    Notes
    -----
    All derived CasADi functions are built once here; pass a new ``Problem`` (for example
    from an adaptation hook) when the discretisation changes.
    """

    def __init__(self, residual: ca.Function, monitors: Optional[Mapping[str, MonitorLike]] = None,
                 events: Optional[Mapping[str, ca.Function]] = None, theta: Optional[ArrayLike] = None,
                 name: str = "problem", linear_solver: Optional[LinearSolver] = None):
        if not isinstance(residual, ca.Function):
            raise InvalidInputError(f"residual must be a casadi.Function, got {type(residual).__name__}")
        if linear_solver is not None and not callable(linear_solver):
            raise InvalidInputError(f"linear_solver must be callable or None, got {type(linear_solver).__name__}")
        self.linear_solver: Optional[LinearSolver] = linear_solver
        self.name = str(name)
        self.n = int(residual.numel_in(0))
        if self.n < 1:
            raise InvalidInputError("residual: input u must have at least one element")
        self.has_theta = residual.n_in() == 3
        self.n_theta = int(residual.numel_in(2)) if self.has_theta else 0
        _check_function("residual", residual, self.n, self.n_theta if self.has_theta else None, scalar=False)
        if residual.numel_out(0) != self.n:
            raise InvalidInputError(
                f"residual output F must have n={self.n} elements (square system), got {residual.numel_out(0)}")
        self.residual_function = residual
        self.theta: Optional[FloatArray] = None
        if theta is not None:
            self.theta = self.check_theta(theta)

        monitor_map: Dict[str, MonitorLike] = dict(monitors or {})
        event_map: Dict[str, ca.Function] = dict(events or {})
        for kind, names in (("monitor", list(monitor_map)), ("event", list(event_map))):
            for key in names:
                if not isinstance(key, str) or not key:
                    raise InvalidInputError(f"{kind} names must be non-empty strings, got {key!r}")
                if key in RESERVED_NAMES:
                    raise InvalidInputError(f"{kind} name {key!r} is reserved (reserved: {sorted(RESERVED_NAMES)})")
        theta_size = self.n_theta if self.has_theta else None
        self.differentiable_monitors: Dict[str, ca.Function] = {}
        self.recorded_monitors: Dict[str, RecordedMonitor] = {}
        for key, monitor in monitor_map.items():
            if isinstance(monitor, ca.Function):
                _check_function(f"monitor {key!r}", monitor, self.n, theta_size, scalar=True)
                self.differentiable_monitors[key] = monitor
            elif callable(monitor):
                self.recorded_monitors[key] = monitor
            else:
                raise InvalidInputError(f"monitor {key!r} must be a casadi.Function or a callable")
        for key, event in event_map.items():
            if not isinstance(event, ca.Function):
                raise InvalidInputError(f"event {key!r} must be a casadi.Function g(u, p[, theta])")
            _check_function(f"event {key!r}", event, self.n, theta_size, scalar=True)
        self.events: Dict[str, ca.Function] = event_map
        self.monitor_names: Tuple[str, ...] = tuple(monitor_map)
        self.event_names: Tuple[str, ...] = tuple(event_map)
        #: order of the differentiable scalars (monitors then events) in scalar_values_and_gradients
        self.scalar_names: Tuple[Tuple[str, str], ...] = tuple(
            ("monitor", k) for k in self.differentiable_monitors) + tuple(("event", k) for k in self.events)
        self._build()

    # ------------------------------------------------------------------ construction
    def _symbols(self, symbol_type: Any) -> Tuple[Expression, Expression, Expression]:
        u = symbol_type.sym("u", self.n)
        p = symbol_type.sym("p")
        theta = symbol_type.sym("theta", self.n_theta)
        return u, p, theta

    def _apply(self, function: ca.Function, u: Expression, p: Expression, theta: Expression) -> Expression:
        arguments = [u, p, theta] if function.n_in() == 3 else [u, p]
        shape = function.size_in(0)
        arguments[0] = ca.reshape(u, shape[0], shape[1])
        return ca.densify(ca.vec(function.call(arguments)[0]))

    def _build(self) -> None:
        try:
            self._build_with(ca.SX)
        except Exception:  # residual not expandable to SX: use MX graphs
            self._build_with(ca.MX)

    def _build_with(self, symbol_type: Any) -> None:
        u, p, theta = self._symbols(symbol_type)
        inputs = [u, p, theta] if self.has_theta else [u, p]
        F = self._apply(self.residual_function, u, p, theta)
        J = sparse_jacobian(F, u)
        sparsity = J.sparsity()
        self.jacobian_pattern: Tuple[IntArray, IntArray] = (np.array(sparsity.row(), dtype=np.int32),
                                                            np.array(sparsity.colind(), dtype=np.int64))
        self.nnz = int(sparsity.nnz())
        self._nonzero_columns: IntArray = np.repeat(np.arange(self.n), np.diff(self.jacobian_pattern[1]))
        F_p = ca.densify(ca.jacobian(F, p))
        self._linearize = _BufferedFunction(ca.Function("linearize", inputs, [F, J.nz[:], F_p]))
        self._residual = _BufferedFunction(ca.Function("residual", inputs, [F]))

        # functions of x = (u, p)
        x = symbol_type.sym("x", self.n + 1)
        ux, px = x[:self.n], x[self.n]
        x_inputs = [x, theta] if self.has_theta else [x]
        Fx = self._apply(self.residual_function, ux, px, theta)
        w = symbol_type.sym("w", self.n)
        v = symbol_type.sym("v", self.n + 1)
        wFxv = ca.dot(w, ca.jtimes(Fx, x, v))
        self._second_derivative = _BufferedFunction(
            ca.Function("second_derivative", x_inputs + [w, v], [ca.densify(ca.gradient(wFxv, x))]))

        self._scalar_expressions: Dict[Tuple[str, str], Expression] = {}
        for kind, key in self.scalar_names:
            function = self.differentiable_monitors[key] if kind == "monitor" else self.events[key]
            self._scalar_expressions[(kind, key)] = self._apply(function, ux, px, theta)
        self._scalars: Optional[_BufferedFunction] = None
        if self.scalar_names:
            values = ca.vertcat(*[self._scalar_expressions[k] for k in self.scalar_names])
            gradients = ca.densify(ca.jacobian(values, x).T)
            self._scalars = _BufferedFunction(ca.Function("scalars", x_inputs, [values, gradients]))
        self._x_symbols: Tuple[Expression, Expression, Expression, List[Expression]] = (x, theta, v, x_inputs)
        self._hessian_vector: Dict[str, _BufferedFunction] = {}
        self._assemblers: Dict[int, BorderedAssembler] = {}

    # ------------------------------------------------------------------ validation
    def check_theta(self, theta: Optional[ArrayLike]) -> FloatArray:
        """Return theta as a float array of the right size, or raise InvalidInputError."""
        if not self.has_theta:
            if theta is not None and np.size(theta) != 0:
                raise InvalidInputError(f"{self.name}: the residual takes no theta, got {np.size(theta)} values")
            return np.zeros(0)
        if theta is None:
            default: Optional[FloatArray] = getattr(self, "theta", None)
            if default is None:
                raise InvalidInputError(f"{self.name}: theta ({self.n_theta} values) is required")
            return default
        values = np.asarray(theta, dtype=float).ravel()
        if values.size != self.n_theta:
            raise InvalidInputError(f"{self.name}: theta must have {self.n_theta} elements, got {values.size}")
        if not np.isfinite(values).all():
            raise InvalidInputError(f"{self.name}: theta must be finite")
        return values

    def check_u(self, u: ArrayLike, label: str = "u0") -> FloatArray:
        """Return u as a float array of length n, or raise InvalidInputError."""
        values = np.asarray(u, dtype=float).ravel()
        if values.size != self.n:
            raise InvalidInputError(f"{label} must have n={self.n} elements for {self.name}, got {values.size}")
        if not np.isfinite(values).all():
            raise InvalidInputError(f"{label} must be finite")
        return values

    # ------------------------------------------------------------------ evaluation
    def _arguments(self, theta: FloatArray) -> Tuple[FloatArray, ...]:
        return (theta,) if self.has_theta else ()

    def residual(self, u: ArrayLike, p: float, theta: Optional[ArrayLike] = None) -> FloatArray:
        """F(u, p; theta) as an array of length n."""
        checked = self.check_theta(theta)
        return self._residual(u, p, *self._arguments(checked))[0]

    def linearize(self, u: FloatArray, p: float, theta: FloatArray) -> Linearization:
        """F, nonzeros of J_u and F_p at (u, p) in one CasADi call (theta already checked)."""
        F, J, F_p = self._linearize(u, p, *self._arguments(theta))
        return Linearization(F, J, F_p)

    def jacobian_matrix(self, jacobian_values: FloatArray) -> sparse.csc_matrix:
        """J_u as a CSC matrix with the fixed pattern from its nonzeros."""
        rows, colind = self.jacobian_pattern
        return sparse.csc_matrix((jacobian_values, rows, colind), shape=(self.n, self.n))

    def jacobian(self, u: ArrayLike, p: float, theta: Optional[ArrayLike] = None) -> sparse.csc_matrix:
        """J_u(u, p; theta) as a scipy.sparse.csc_matrix (fixed sparsity pattern)."""
        checked = self.check_theta(theta)
        return self.jacobian_matrix(self.linearize(np.asarray(u, dtype=float), p, checked).jacobian_values)

    def scalar_values_and_gradients(self, u: FloatArray, p: float,
                                    theta: FloatArray) -> Tuple[FloatArray, FloatArray]:
        """Values (k,) and gradients w.r.t. x = (u, p) (k, n + 1) of the differentiable scalars.

        The order is :attr:`scalar_names` (differentiable monitors, then events).
        """
        if self._scalars is None:
            return np.zeros(0), np.zeros((0, self.n + 1))
        values, gradients = self._scalars(np.append(u, p), *self._arguments(theta))
        return values, gradients.reshape(len(self.scalar_names), self.n + 1)

    def scalar_index(self, kind: str, key: str) -> int:
        """Position of monitor/event ``key`` in :meth:`scalar_values_and_gradients`."""
        return self.scalar_names.index((kind, key))

    def monitor_values(self, u: FloatArray, p: float, theta: FloatArray,
                       scalar_values: Optional[FloatArray] = None) -> Dict[str, float]:
        """All monitors at (u, p): differentiable ones (optionally from precomputed values) and
        plain callables."""
        if scalar_values is None:
            scalar_values, _ = self.scalar_values_and_gradients(u, p, theta)
        values = {}
        for key in self.monitor_names:
            if key in self.differentiable_monitors:
                values[key] = float(scalar_values[self.scalar_index("monitor", key)])
            else:
                values[key] = float(self.recorded_monitors[key](u, p))
        return values

    def second_derivative(self, u: FloatArray, p: float, theta: FloatArray, w: FloatArray,
                          v: FloatArray) -> FloatArray:
        """grad_x (w^T F_x(x) v) with x = (u, p): w of length n, v of length n + 1."""
        return self._second_derivative(np.append(u, p), *self._arguments(theta), w, v)[0]

    def monitor_hessian_vector(self, key: str, u: FloatArray, p: float, theta: FloatArray,
                               v: FloatArray) -> FloatArray:
        """Hessian of monitor ``key`` w.r.t. x = (u, p) times v (built on first use)."""
        if key not in self._hessian_vector:
            x, _, v_symbol, x_inputs = self._x_symbols
            m = self._scalar_expressions[("monitor", key)]
            hv = ca.densify(ca.jtimes(ca.gradient(m, x), x, v_symbol))
            self._hessian_vector[key] = _BufferedFunction(
                ca.Function(f"hessian_vector_{key}", x_inputs + [v_symbol], [hv]))
        return self._hessian_vector[key](np.append(u, p), *self._arguments(theta), v)[0]

    def jacobian_product(self, jacobian_values: FloatArray, vector: ArrayLike) -> FloatArray:
        """J_u v from the nonzeros of J_u."""
        return jacobian_product(self.jacobian_pattern[0], self._nonzero_columns, jacobian_values,
                                np.asarray(vector, dtype=float), self.n)

    def factorize(self, jacobian_values: FloatArray, column_border: Optional[ArrayLike] = None,
                  row_border: Optional[ArrayLike] = None, corner: Optional[ArrayLike] = None,
                  permc_spec: str = "COLAMD") -> EngineFactorization:
        """Factorise J_u, or ``[[J_u, C], [R, D]]`` with dense borders (k = 1 or 2).

        Uses :attr:`linear_solver` when the problem has one, SuperLU otherwise.

        Parameters
        ----------
        jacobian_values : array (nnz,)
            Nonzeros of J_u in the order of :attr:`jacobian_pattern`.
        column_border : array (n, k) or (n,), optional
        row_border : array (k, n) or (n,), optional
        corner : array (k, k) or scalar, optional
        permc_spec : str
            SuperLU column ordering.

        Returns
        -------
        EngineFactorization
            ``solve(rhs, transpose=False)`` and ``determinant_sign()``.

        Raises
        ------
        SingularMatrixError
        """
        columns: Optional[FloatArray] = None
        rows: Optional[FloatArray] = None
        block: Optional[FloatArray] = None
        if column_border is None:
            k = 0
        else:
            columns = np.asarray(column_border, dtype=float).reshape(self.n, -1)
            k = columns.shape[1]
            rows = np.asarray(row_border, dtype=float).reshape(k, self.n)
            block = np.asarray(corner, dtype=float).reshape(k, k)

        def superlu() -> EngineFactorization:
            if k == 0 or columns is None or rows is None or block is None:
                return PlainLU(self.jacobian_matrix(jacobian_values), permc_spec)
            return self.bordered_assembler(k).factorize(jacobian_values, columns, rows, block, permc_spec)

        if self.linear_solver is None:
            return superlu()
        try:
            factorization = self.linear_solver(jacobian_values, columns, rows, block)
        except np.linalg.LinAlgError as error:
            raise SingularMatrixError(str(error)) from error
        return CustomFactorization(factorization, superlu)

    def bordered_assembler(self, k: int) -> BorderedAssembler:
        """Cached assembler of ``[[J_u, C], [R, D]]`` with k border rows/columns."""
        if k not in self._assemblers:
            rows, colind = self.jacobian_pattern
            self._assemblers[k] = BorderedAssembler(self.n, rows, colind, k)
        return self._assemblers[k]

    def __repr__(self) -> str:
        return (f"Problem(name={self.name!r}, n={self.n}, nnz(J_u)={self.nnz}, n_theta={self.n_theta}, "
                f"monitors={list(self.monitor_names)}, events={list(self.event_names)})")
