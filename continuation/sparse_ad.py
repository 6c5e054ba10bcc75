"""Sparse Jacobians of residuals with a few dense rows (integral constraints, borders).

CasADi's graph colouring treats a Jacobian as one problem: a single dense row (an integral
condition) makes every column conflict in forward mode and the cost grows like n^2.  Here the
rows are split by density: the sparse rows are differentiated together (few colours) and the
dense rows separately (reverse mode: one sweep per row), then the rows are put back in order.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from ._typing import Expression

__all__ = ["sparse_jacobian"]


def sparse_jacobian(expression: Expression, variables: Expression, dense_fraction: float = 0.05,
                    min_dense: int = 32) -> Expression:
    """Jacobian of ``expression`` (column) with respect to ``variables``, same result as ``ca.jacobian``.

    Rows whose pattern has more than ``max(min_dense, dense_fraction * n)`` nonzeros are
    differentiated separately.

    Parameters
    ----------
    expression : casadi.SX or casadi.MX
        Column vector of m expressions.
    variables : casadi.SX or casadi.MX
        Column vector of n symbols.
    dense_fraction, min_dense : float, int
        A row is dense when it has more than ``max(min_dense, dense_fraction * n)`` nonzeros.

    Returns
    -------
    casadi.SX or casadi.MX
        The m x n sparse Jacobian (same pattern and values as ``casadi.jacobian``).
    """
    n = variables.numel()
    pattern = ca.jacobian_sparsity(expression, variables)
    counts = np.diff(np.array(pattern.T.colind()))  # nonzeros per row
    dense = np.nonzero(counts > max(min_dense, dense_fraction * n))[0]
    if len(dense) == 0:
        return ca.jacobian(expression, variables)
    sparse_rows = np.setdiff1d(np.arange(expression.numel()), dense)
    blocks = []
    if len(sparse_rows):
        blocks.append(ca.jacobian(expression[sparse_rows.tolist()], variables))
    blocks += [ca.jacobian(expression[int(r)], variables) for r in dense]  # one reverse sweep each
    stacked = ca.vertcat(*blocks)
    order = np.concatenate([sparse_rows, dense])
    inverse = np.empty_like(order)
    inverse[order] = np.arange(len(order))
    return stacked[inverse.tolist(), :]
