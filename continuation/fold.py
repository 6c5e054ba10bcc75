"""Minimally augmented test functions for folds (limit points).

A fold of the square system ``G(x; lambda) = 0`` with respect to ``lambda`` is a point where
``A = G_x`` is singular.  With borders ``b``, ``c`` (approximate left/right null vectors)

    [[A,   b], [v]   [0]            [[A^T, c], [w]   [0]
     [c^T, 0]] [g] = [1]    and      [b^T, 0]] [h] = [1]

define the smooth test function g(x), which vanishes exactly where A is singular, with
gradient ``g_x = -w^T A_x v`` (second derivatives from CasADi AD).  Newton on
``{F = 0, g = 0}`` locates the fold.

* :class:`FoldTestFunction` - folds of F(u, p) = 0 with respect to p: A = F_u.
* :class:`MonitorFoldTestFunction` - limit points of a monitor m along the branch, i.e. folds
  of the extended problem G(u, p; mu) = (F(u, p), m(u, p) - mu) with respect to mu:
  A = [[F_u, F_p], [m_u, m_p]].  Since mu only enters through m - mu, the unknowns reduce to
  (u, p) and mu = m at the solution.

Both update the borders to the latest normalised null vectors after each evaluation.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Dict, Optional, Tuple

import numpy as np

from ._typing import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .problem import Linearization, Problem

__all__ = ["FoldTestFunction", "MonitorFoldTestFunction"]


def _unit(vector: FloatArray, fallback: FloatArray) -> FloatArray:
    norm = float(np.linalg.norm(vector))
    if not np.isfinite(norm) or norm == 0.0:
        return fallback
    unit: FloatArray = vector / norm
    return unit


class FoldTestFunction:
    """g(u, p) for folds w.r.t. p, from the bordered matrix [[F_u, b], [c^T, 0]].

    Parameters
    ----------
    b : array (n,)
        Column border; a good choice is F_p (not in the range of F_u at a regular fold).
    c : array (n,)
        Row border; a good choice is the u part of the tangent (near the null vector).
    permc_spec : str
        splu column ordering.
    """

    def __init__(self, b: ArrayLike, c: ArrayLike, permc_spec: str = "COLAMD"):
        c = np.asarray(c, dtype=float)
        self.c: FloatArray = _unit(c, np.ones(len(c)) / np.sqrt(len(c)))
        self.b: FloatArray = _unit(np.asarray(b, dtype=float), self.c)
        self.permc_spec = permc_spec
        self.null_vector: Optional[FloatArray] = None
        self.left_null_vector: Optional[FloatArray] = None

    def evaluate(self, problem: Problem, theta: FloatArray, u: FloatArray, p: float,
                 linearization: Linearization) -> Tuple[float, FloatArray]:
        n = problem.n
        lu = problem.factorize(linearization.jacobian_values, self.b, self.c, 0.0, self.permc_spec)
        unit = np.zeros(n + 1)
        unit[n] = 1.0
        direct = lu.solve(unit)
        adjoint = lu.solve(unit, transpose=True)
        v, g, w = direct[:n], float(direct[n]), adjoint[:n]
        gradient = -problem.second_derivative(u, p, theta, w, np.append(v, 0.0))
        self.null_vector, self.left_null_vector = v / np.linalg.norm(v), w / np.linalg.norm(w)
        self.c, self.b = self.null_vector, self.left_null_vector
        return g, gradient

    def extra(self) -> Dict[str, Optional[FloatArray]]:
        """Null vectors found at the last evaluation (recorded with the special point)."""
        return {"null_vector": self.null_vector, "left_null_vector": self.left_null_vector}


class MonitorFoldTestFunction:
    """g(u, p) for a limit point of monitor ``key``, from [[G_x, b], [c^T, 0]].

    Parameters
    ----------
    key : str
        Name of a differentiable monitor of the problem.
    b : array (n + 1,)
        Column border; e_{n+1} (the direction of G_mu) is a good choice.
    c : array (n + 1,)
        Row border; the tangent (the null vector of G_x at the limit point).
    permc_spec : str
        splu column ordering.
    """

    def __init__(self, key: str, b: ArrayLike, c: ArrayLike, permc_spec: str = "COLAMD"):
        self.key = key
        c = np.asarray(c, dtype=float)
        self.c: FloatArray = _unit(c, np.ones(len(c)) / np.sqrt(len(c)))
        self.b: FloatArray = _unit(np.asarray(b, dtype=float), self.c)
        self.permc_spec = permc_spec
        self.null_vector: Optional[FloatArray] = None
        self.left_null_vector: Optional[FloatArray] = None

    def evaluate(self, problem: Problem, theta: FloatArray, u: FloatArray, p: float,
                 linearization: Linearization) -> Tuple[float, FloatArray]:
        n = problem.n
        _, gradients = problem.scalar_values_and_gradients(u, p, theta)
        m_x = gradients[problem.scalar_index("monitor", self.key)]
        column_border = np.column_stack([linearization.parameter_derivative, self.b[:n]])
        row_border = np.vstack([m_x[:n], self.c[:n]])
        corner = np.array([[m_x[n], self.b[n]], [self.c[n], 0.0]])
        lu = problem.factorize(linearization.jacobian_values, column_border, row_border, corner,
                               self.permc_spec)
        unit = np.zeros(n + 2)
        unit[n + 1] = 1.0
        direct = lu.solve(unit)
        adjoint = lu.solve(unit, transpose=True)
        v, g, w = direct[:n + 1], float(direct[n + 1]), adjoint[:n + 1]
        gradient = -(problem.second_derivative(u, p, theta, w[:n], v)
                     + w[n] * problem.monitor_hessian_vector(self.key, u, p, theta, v))
        self.null_vector, self.left_null_vector = v / np.linalg.norm(v), w / np.linalg.norm(w)
        self.c, self.b = self.null_vector, self.left_null_vector
        return g, gradient

    def extra(self) -> Dict[str, Optional[FloatArray]]:
        """Null vectors (of the extended Jacobian) found at the last evaluation."""
        return {"null_vector": self.null_vector, "left_null_vector": self.left_null_vector}
