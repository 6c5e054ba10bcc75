"""Tangent computation and the tangent predictor.

The tangent t = (t_u, t_p) spans the null space of [F_u, F_p].  It is obtained from the
bordered system

    [[F_u, F_p],      [0]
     [  r^T   ]] z  = [1]

with r = W t_previous (or e_p, or W t_initial at the start), which also orients it
(<t_previous, z>_W = 1 > 0 carries the direction through folds).  The LU factors give the
sign of det [[F_u, F_p], [r^T]]; by linearity in the last row

    det [[F_u, F_p], [q^T]] = (q . t) det [[F_u, F_p], [(W t)^T]]      for every q,

so the signs of det F_u (q = e_p) and of the extended Jacobian of a monitor
(q = grad m) follow from that single factorisation: sign det F_u = s * sign(t_p) and
sign det [[F_u, F_p], [m_x]] = s * sign(dm/ds), with s = sign det [[F_u, F_p], [(W t)^T]].

After a pseudo-arclength corrector the bordered matrix of its last iteration (same border
row r, F_u and F_p one Newton update before the converged point) can be reused, as in AUTO:
the solve is followed by one step of iterative refinement with the matrix at the converged
point, which makes the tangent exact up to O(|dx|^2) (dx: the last Newton update).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Optional, Tuple

import numpy as np

from ._typing import FloatArray
from .linalg import EngineFactorization
from .metric import ArclengthMetric
from .problem import Linearization, Problem

__all__ = ["TangentResult", "compute_tangent", "tangent_predictor"]


@dataclass
class TangentResult:
    """Unit tangent (in the arclength metric) and determinant sign of the augmented Jacobian.

    Attributes
    ----------
    tangent : array (n + 1,)
    det_sign_augmented : int
        sign det [[F_u, F_p], [(W t)^T]] for the oriented tangent t.
    """

    tangent: FloatArray
    det_sign_augmented: int


def compute_tangent(problem: Problem, linearization: Linearization, border_row: FloatArray,
                    metric: ArclengthMetric, permc_spec: str = "COLAMD",
                    orientation: int = 1,
                    factorization: Optional[EngineFactorization] = None) -> TangentResult:
    """Null vector of [F_u, F_p] bordered by ``border_row``, normalised in ``metric``.

    Parameters
    ----------
    problem : Problem
    linearization : Linearization
        F_u and F_p at the point.
    border_row : array (n + 1,)
        Row r closing the system; the result satisfies sign(r . t) = ``orientation``.
    metric : ArclengthMetric
    permc_spec : str
    orientation : {+1, -1}
    factorization : object, optional
        Factorisation of [[F_u', F_p'], [r^T]] with F_u', F_p' close to those of
        ``linearization`` (the corrector's last iteration); reused with one refinement step
        instead of a new factorisation.

    Returns
    -------
    TangentResult

    Raises
    ------
    SingularMatrixError
        When the bordered matrix is singular (e.g. at a branch point).
    """
    n = problem.n
    unit = np.zeros(n + 1)
    unit[n] = 1.0
    lu: EngineFactorization
    if factorization is not None:
        lu = factorization
        z = lu.solve(unit)
        # one refinement step with the bordered matrix at the point itself
        product = np.append(problem.jacobian_product(linearization.jacobian_values, z[:n])
                            + linearization.parameter_derivative * z[n], np.dot(border_row, z))
        z = z + lu.solve(unit - product)
    else:
        lu = problem.factorize(linearization.jacobian_values, linearization.parameter_derivative,
                               border_row[:n], border_row[n], permc_spec)
        z = lu.solve(unit)
    tangent = orientation * metric.normalize(z)
    # r . z = 1 > 0, hence sign(r . t) = orientation and, by linearity in the last row,
    # sign det [[F_u, F_p], [(W t)^T]] = sign det [[F_u, F_p], [r^T]] * orientation.
    return TangentResult(tangent, lu.determinant_sign() * orientation)


def tangent_predictor(u: FloatArray, p: float, tangent: FloatArray, ds: float) -> Tuple[FloatArray, float]:
    """Euler predictor ``x + ds * t``; returns (u_predicted, p_predicted)."""
    n = u.size
    return u + ds * tangent[:n], float(p + ds * tangent[n])
