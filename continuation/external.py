"""A continuation problem whose derivatives are supplied by the caller.

:class:`Problem` differentiates a CasADi residual itself, which costs a graph expansion and
several AD passes per problem.  A structured residual (a collocation BVP mapped over its
intervals, see :mod:`continuation.collocation.problem`) knows its derivatives block by block;
:class:`ExternalProblem` lets the engine use them through the same interface.  The functions
object must provide (NumPy arrays throughout; x = (u, p)):

* ``n``, ``n_theta``, ``jacobian_pattern`` (rows, colind of the CSC pattern of J_u);
* ``monitor_names``, ``event_names``: names of the differentiable monitors and the events;
* ``linearize(u, p, theta) -> (F, J_u nonzeros, F_p)``, ``residual(u, p, theta) -> F``;
* ``scalars(u, p, theta) -> (values (k,), gradients (k, n + 1))``: the monitors then the events;
* ``second_derivative(u, p, theta, w, v) -> grad_x (w^T F_x v)`` (length n + 1);
* ``monitor_hessian_vector(key, u, p, theta, v) -> Hessian of monitor key times v``.
"""
from __future__ import annotations

from typing import Any, Dict, Optional, Tuple

import numpy as np

from ._typing import ArrayLike, FloatArray
from .errors import InvalidInputError
from .linalg import LinearSolver
from .problem import RESERVED_NAMES, LazyLinearization, Linearization, Problem

__all__ = ["ExternalProblem"]


class ExternalProblem(Problem):
    """A :class:`Problem` evaluated by a functions object (see the module docstring).

    Parameters
    ----------
    functions : object
        Provides the evaluations listed in the module docstring.
    theta : array, optional
        Default theta.
    name : str
    linear_solver : callable, optional
        As for :class:`Problem`.
    """

    def __init__(self, functions: Any, theta: Optional[ArrayLike] = None, name: str = "problem",
                 linear_solver: Optional[LinearSolver] = None):
        if linear_solver is not None and not callable(linear_solver):
            raise InvalidInputError(f"linear_solver must be callable or None, got {type(linear_solver).__name__}")
        self.functions = functions
        self.linear_solver = linear_solver
        self.name = str(name)
        self.n = int(functions.n)
        self.has_theta = int(functions.n_theta) > 0
        self.n_theta = int(functions.n_theta)
        self.theta = None
        if theta is not None:
            self.theta = self.check_theta(theta)
        for key in tuple(functions.monitor_names) + tuple(functions.event_names):
            if key in RESERVED_NAMES:
                raise InvalidInputError(f"name {key!r} is reserved (reserved: {sorted(RESERVED_NAMES)})")
        rows, colind = functions.jacobian_pattern
        self.jacobian_pattern = (np.asarray(rows, dtype=np.int32), np.asarray(colind, dtype=np.int64))
        self.nnz = int(self.jacobian_pattern[0].size)
        self._nonzero_columns = np.repeat(np.arange(self.n), np.diff(self.jacobian_pattern[1]))
        # names only: the engine looks monitors and events up by name
        self.differentiable_monitors: Dict[str, Any] = {key: None for key in functions.monitor_names}
        self.recorded_monitors = {}
        self.events: Dict[str, Any] = {key: None for key in functions.event_names}
        self.monitor_names = tuple(functions.monitor_names)
        self.event_names = tuple(functions.event_names)
        self.scalar_names = (tuple(("monitor", k) for k in self.monitor_names)
                             + tuple(("event", k) for k in self.event_names))
        self._assemblers = {}

    def residual(self, u: ArrayLike, p: float, theta: Optional[ArrayLike] = None) -> FloatArray:
        checked = self.check_theta(theta)
        return np.asarray(self.functions.residual(np.asarray(u, dtype=float), float(p), checked), dtype=float).copy()

    def linearize(self, u: FloatArray, p: float, theta: FloatArray) -> Linearization:
        """F now, J_u and F_p when first used (a chord iteration needs F only)."""
        u_at, p_at, theta_at = u.copy(), float(p), theta.copy()
        F = np.asarray(self.functions.residual(u_at, p_at, theta_at), dtype=float).copy()

        def load() -> Tuple[FloatArray, FloatArray, FloatArray]:
            _, J, F_p = self.functions.linearize(u_at, p_at, theta_at)
            return F, J.copy(), F_p.copy()

        return LazyLinearization(F, load)

    def scalar_values_and_gradients(self, u: FloatArray, p: float, theta: FloatArray) -> Tuple[FloatArray, FloatArray]:
        values, gradients = self.functions.scalars(u, float(p), theta)
        return np.asarray(values, dtype=float), np.asarray(gradients, dtype=float).reshape(len(self.scalar_names), self.n + 1)

    def second_derivative(self, u: FloatArray, p: float, theta: FloatArray, w: FloatArray, v: FloatArray) -> FloatArray:
        return np.asarray(self.functions.second_derivative(u, float(p), theta, w, v), dtype=float)

    def monitor_hessian_vector(self, key: str, u: FloatArray, p: float, theta: FloatArray, v: FloatArray) -> FloatArray:
        return np.asarray(self.functions.monitor_hessian_vector(key, u, float(p), theta, v), dtype=float)

    def __repr__(self) -> str:
        return (f"ExternalProblem(name={self.name!r}, n={self.n}, nnz(J_u)={self.nnz}, n_theta={self.n_theta}, "
                f"monitors={list(self.monitor_names)}, events={list(self.event_names)})")
