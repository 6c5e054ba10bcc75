"""Damped Newton iteration on a sparse (collocation) system F(w, theta) = 0.

The residual and its sparse Jacobian come from one CasADi call; the Jacobian is factorised
by static condensation (:class:`continuation.collocation.condensation.CondensedSolver`, when given) or by SuperLU
(``scipy.sparse.linalg.splu``) with its sparsity pattern fixed once per compiled BVP.  Damping follows the affine-invariant natural monotonicity test of Deuflhard (the
simplified Newton correction with the old factorisation must shrink), as in scipy's
``solve_bvp``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable, Optional, Protocol, Tuple, Union

import casadi as ca
import numpy as np

from .._lazy import lazy_module
from .._typing import ArrayLike, FloatArray, IntArray
from ..errors import SingularMatrixError
from ..linalg import Factorization

if TYPE_CHECKING:
    import scipy.sparse as sps
    import scipy.sparse.linalg as spla
else:
    sps = lazy_module("scipy.sparse")
    spla = lazy_module("scipy.sparse.linalg")

__all__ = ["NewtonResult", "SparseEvaluator", "newton", "factorize_jacobian"]

#: what :func:`newton` iterates on: (w, theta) -> (F, J), J a ``scipy.sparse.csc_matrix``
Evaluator = Callable[[FloatArray, FloatArray], Tuple[FloatArray, "sps.csc_matrix"]]
#: a structured factorisation of J from its nonzeros (e.g. a ``CondensedSolver``)
StructuredSolver = Callable[[FloatArray], Factorization]


class JacobianLU(Protocol):
    """The factors returned by :func:`factorize_jacobian`: ``solve(rhs)`` (SuperLU or :class:`_Solve`)."""

    def solve(self, rhs: FloatArray) -> FloatArray: ...


#: :func:`factorize_jacobian`: the factors, or the exception raised for a singular Jacobian
FactorizeResult = Union[JacobianLU, SingularMatrixError, np.linalg.LinAlgError, RuntimeError]


class SparseEvaluator:
    """Evaluate (F, J) of a CasADi function (w, theta) -> (F, J) as NumPy / SciPy CSC.

    Uses CasADi's zero-copy buffer interface (no DM conversions); the CSC index arrays are
    computed once.  Not re-entrant: one evaluator per thread.
    """

    def __init__(self, function: ca.Function, pattern: Tuple[IntArray, IntArray], size: int, theta_size: int) -> None:
        self.function = function
        self.row, self.colind = pattern
        self.size = size
        self._w = np.zeros(size)
        self._theta = np.zeros(theta_size)
        self._f = np.zeros(size)
        self._jac = np.zeros(len(self.row))
        self._buffer, self._trigger = function.buffer()
        # third-party stubs: casadi's declares a ``size`` argument that its SWIG wrapper rejects
        # (call-arg), numpy's gives ndarray ``__buffer__`` only for Python >= 3.12 (arg-type)
        self._buffer.set_arg(0, memoryview(self._w))  # type: ignore[call-arg, arg-type]
        self._buffer.set_arg(1, memoryview(self._theta))  # type: ignore[call-arg, arg-type]
        self._buffer.set_res(0, memoryview(self._f))  # type: ignore[call-arg, arg-type]
        self._buffer.set_res(1, memoryview(self._jac))  # type: ignore[call-arg, arg-type]
        # a validated CSC template: copying it with new values skips SciPy's format checks
        self._template = sps.csc_matrix((np.zeros(len(self.row)), self.row, self.colind), shape=(size, size))

    def __call__(self, w: ArrayLike, theta: ArrayLike) -> Tuple[FloatArray, sps.csc_matrix]:
        self._w[:] = w
        self._theta[:] = theta
        self._trigger()
        j = self._template.copy()
        j.data[:] = self._jac
        return self._f.copy(), j


@dataclass
class NewtonResult:
    """Outcome of :func:`newton`: the last iterate, whether it converged and why not."""

    w: FloatArray
    converged: bool
    iterations: int
    residual_norm: float
    step_norm: float
    message: str
    lu: Optional[JacobianLU] = None


class _Solve:
    """Solve with a factorisation; a non-finite or failed solve gives NaNs (as SuperLU's would)."""

    def __init__(self, factorization: Factorization) -> None:
        self.factorization = factorization

    def solve(self, rhs: FloatArray) -> FloatArray:
        try:
            return self.factorization.solve(rhs)
        except (SingularMatrixError, np.linalg.LinAlgError):
            return np.full(np.shape(rhs), np.nan)


def factorize_jacobian(j: sps.csc_matrix, linear_solver: Optional[StructuredSolver] = None) -> FactorizeResult:
    """LU of the Jacobian (condensed when a solver is given), or the exception if singular.

    Returns an object with ``solve(rhs)`` (NaNs if that solve fails), or the
    :class:`~continuation.linalg.SingularMatrixError` / ``RuntimeError`` raised.
    """
    if linear_solver is not None:
        try:
            return _Solve(linear_solver(j.data))  # nonzeros in the CSC order of the pattern
        except (SingularMatrixError, np.linalg.LinAlgError) as exc:
            return exc
    try:
        factors: JacobianLU = spla.splu(j, permc_spec="NATURAL")  # the unknowns are already in banded order
        return factors
    except RuntimeError as exc:  # "Factor is exactly singular"
        return exc


def newton(evaluate: Evaluator, w0: ArrayLike, theta: FloatArray, *, tol: float = 1e-11, max_iter: int = 30,
           min_damping: float = 1.0 / 64, scale: Optional[ArrayLike] = None,
           linear_solver: Optional[StructuredSolver] = None) -> NewtonResult:
    """Solve F(w, theta) = 0 by damped Newton.

    Parameters
    ----------
    evaluate : callable (w, theta) -> (F, J)
        Residual (n,) and sparse Jacobian (n, n).
    w0 : ndarray (n,)
        Starting point.
    tol : float
        Convergence when the max-norm of the (scaled) Newton step and of the residual are
        both below ``tol``.
    scale : ndarray (n,), optional
        Typical magnitudes of the unknowns for the step norm (default: 1 + |w0|).
    linear_solver : callable, optional
        ``linear_solver(jacobian_values) -> factorisation`` with ``solve(rhs)``, e.g. a
        :class:`~continuation.collocation.condensation.CondensedSolver` of the compiled BVP (the values are the
        nonzeros of J in the order of its fixed CSC pattern); default SuperLU.

    Returns
    -------
    NewtonResult
        ``converged`` is False with a message naming the failure (singular Jacobian,
        non-finite residual, damping below ``min_damping``, iteration limit).
    """
    w = np.array(w0, dtype=float)
    scale = 1.0 + np.abs(w) if scale is None else np.asarray(scale, dtype=float)
    f, j = evaluate(w, theta)
    if not np.isfinite(f).all():
        return NewtonResult(w, False, 0, np.inf, np.inf, "residual is not finite at the starting point")
    step_norm = np.inf
    previous_step = np.inf
    lu = None
    for it in range(1, max_iter + 1):
        lu = factorize_jacobian(j, linear_solver)
        if isinstance(lu, Exception):
            return NewtonResult(w, False, it, float(np.max(np.abs(f))), step_norm, f"singular Jacobian ({lu})")
        dx = lu.solve(-f)
        step_norm = float(np.max(np.abs(dx) / scale))
        if not np.isfinite(step_norm):
            return NewtonResult(w, False, it, float(np.max(np.abs(f))), step_norm, "Newton step is not finite")
        damping = 1.0
        while True:
            w_trial = w + damping * dx
            f_trial, j_trial = evaluate(w_trial, theta)
            if np.isfinite(f_trial).all():
                if damping == 1.0 and step_norm < 1e-3:
                    break  # quadratic regime: accept the full step
                simplified = lu.solve(-f_trial)
                if np.isfinite(simplified).all() and np.max(np.abs(simplified) / scale) <= (1.0 - damping / 4.0) * step_norm:
                    break
            damping *= 0.5
            if damping < min_damping:
                return NewtonResult(
                    w, False, it, float(np.max(np.abs(f))), step_norm,
                    f"damping fell below {min_damping} (no descent from this starting point)",
                )
        w, f, j = w_trial, f_trial, j_trial
        residual_norm = float(np.max(np.abs(f)))
        if damping * step_norm <= tol and residual_norm <= 1e3 * tol:
            return NewtonResult(w, True, it, residual_norm, damping * step_norm, "converged", lu)
        if damping == 1.0 and step_norm <= 1e3 * tol and step_norm > 0.25 * previous_step:
            # full steps no longer shrink quadratically: the iteration sits at the rounding
            # floor of an ill-conditioned system, within 1e3 tol of the solution
            return NewtonResult(w, True, it, residual_norm, step_norm, "converged (rounding floor)", lu)
        previous_step = damping * step_norm
    return NewtonResult(w, False, max_iter, float(np.max(np.abs(f))), step_norm, f"no convergence in {max_iter} iterations")
