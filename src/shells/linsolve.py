"""Static condensation of the collocation Jacobian (the linear algebra of COLSYS / AUTO).

The unknowns of the collocation BVP (:mod:`shells.collocation`) are ordered interval by
interval, ``w = [blocks (N x B), x_end (n_x), g (n_g)]`` with block i = [Z_i (n_x states at
the d + 1 nodes, node-major), Y_i (n_y algebraics at the d stages)].  The collocation and
algebraic rows of interval i (m = (n_x + n_y) d of them) involve only the states of block i
and the globals g.  Per interval they are used to eliminate the m *stage unknowns*
q_i = (Z_i at tau_1..tau_d, Y_i):

    A_i q_i + B_i (s_i, g, beta) = r_i      =>   q_i = A_i^-1 (r_i - B_i (s_i, g, beta))

(s_i: the states at tau = 0 of interval i, beta: border unknowns).  What remains is the
*reduced system* in (s_0..s_{N-1}, x_end, g, beta): the continuity rows (block bidiagonal)
and a few dense rows (apex, rim, control, global residuals, border rows) - the Schur
complement S = D - C A^-1 B of the block diagonal A = diag(A_i).  It is factorised densely
with LAPACK (``getrf``) up to :data:`DENSE_LIMIT` unknowns and with SuperLU beyond.  Border
columns / rows (the continuation engine's bordered matrices) become extra reduced unknowns
and rows, so the bordered matrix is factorised as a whole (the plain Jacobian may be
singular, e.g. at a fold, while the bordered matrix is not).

Everything in the factorise/solve path is vectorised over the intervals: one gather of the
Jacobian nonzeros into the dense block arrays (index maps precomputed per sparsity pattern
and number of borders), one batched inverse of the N stage blocks, a few batched matrix
products and one LU of the reduced matrix.

Determinant sign: with the row / column reordering P_r M P_c = [[A, B], [C, D]],
``det M = sgn(P_r) sgn(P_c) prod_i det A_i det S``.

If a stage block is singular, or so ill-conditioned that the condensation would lose
accuracy, the factorisation falls back to SuperLU on the full (bordered) matrix (same
interface).  A singular reduced matrix raises :class:`continuation.linalg.SingularMatrixError`,
as SuperLU does for a singular Jacobian.
"""
from __future__ import annotations

from typing import Dict, Optional

import numpy as np
import scipy.linalg.lapack as lapack
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg

from continuation.linalg import (BorderedAssembler, SingularMatrixError, factorize as superlu_factorize,
                                 lu_determinant_sign, permutation_parity, solve as superlu_solve)

__all__ = ["CondensedSolver", "CondensedFactorization", "SuperLUFactorization", "condensed_solver",
           "DENSE_LIMIT", "SingularMatrixError"]

#: reduced systems up to this size are factorised densely with LAPACK, larger ones with SuperLU
DENSE_LIMIT = 160
#: a stage block whose 1-norm condition estimate exceeds this makes the factorisation fall
#: back to SuperLU on the full matrix (the condensation would amplify rounding errors)
BLOCK_CONDITION_LIMIT = 1e10
#: number of apex conditions (rows before the first interval), see shells.collocation
APEX_ROWS = 3


class _Structure:
    """k-independent bookkeeping: where every nonzero of J goes (validated against the layout)."""

    def __init__(self, layout, pattern, apex_rows: int = APEX_ROWS):
        rows, colind = (np.asarray(a, dtype=np.int64) for a in pattern)
        N, n_x, n_y, n_g, d = layout.intervals, layout.n_x, layout.n_y, layout.n_g, layout.degree
        n, B = layout.size, layout.block
        m = (n_x + n_y) * d
        R = m + n_x  # residual rows per interval
        top = int(apex_rows)
        bottom = n - top - N * R
        if colind.shape != (n + 1,) or bottom < 0:
            raise ValueError("Jacobian pattern does not match the layout")
        self.N, self.n_x, self.n_g, self.m, self.n = N, n_x, n_g, m, n
        self.top, self.bottom = top, bottom
        cols = np.repeat(np.arange(n), np.diff(colind))

        # ---- rows: kind 0 local (colloc + algebraic), 1 continuity, 2 other (apex, rim, ...)
        row_kind = np.full(n, 2)
        row_interval = np.full(n, -1)
        row_offset = np.zeros(n, dtype=np.int64)
        interval_rows = np.arange(N * R)
        row_kind[top:top + N * R] = np.where(interval_rows % R < m, 0, 1)
        row_interval[top:top + N * R] = interval_rows // R
        row_offset[top:top + N * R] = np.where(interval_rows % R < m, interval_rows % R, interval_rows % R - m)
        self.local_rows = top + (np.arange(N)[:, None] * R + np.arange(m)[None, :])  # (N, m)
        cont_rows = top + (np.arange(N)[:, None] * R + m + np.arange(n_x)[None, :])  # (N, n_x)
        other_rows = np.concatenate([np.arange(top), np.arange(top + N * R, n)])
        #: original rows of the reduced system, in reduced order (apex, continuity, rim, ...)
        self.red_rows = np.concatenate([np.arange(top), cont_rows.ravel(), np.arange(top + N * R, n)])
        self.n_r0 = self.red_rows.size
        red_row_of = np.full(n, -1)
        red_row_of[self.red_rows] = np.arange(self.n_r0)

        # ---- columns: kind 0 stage (q), 1 node-0 state (s_i, x_end = s_N), 2 global
        col_kind = np.full(n, 2)
        col_interval = np.full(n, -1)
        col_offset = np.zeros(n, dtype=np.int64)
        block_cols = np.arange(N * B)
        col_kind[:N * B] = np.where(block_cols % B < n_x, 1, 0)
        col_interval[:N * B] = block_cols // B
        col_offset[:N * B] = np.where(block_cols % B < n_x, block_cols % B, block_cols % B - n_x)
        col_kind[N * B:N * B + n_x] = 1
        col_interval[N * B:N * B + n_x] = N
        col_offset[N * B:N * B + n_x] = np.arange(n_x)
        col_offset[N * B + n_x:] = np.arange(n_g)
        self.q_cols = np.arange(N)[:, None] * B + n_x + np.arange(m)[None, :]  # (N, m)
        s_cols = np.concatenate([(np.arange(N)[:, None] * B + np.arange(n_x)[None, :]).ravel(),
                                 N * B + np.arange(n_x)])
        self.red_cols = np.concatenate([s_cols, N * B + n_x + np.arange(n_g)])
        red_col_of = np.full(n, -1)
        red_col_of[self.red_cols] = np.arange(self.red_cols.size)
        if self.red_cols.size != self.n_r0:
            raise ValueError("Jacobian pattern does not match the layout (reduced system not square)")

        rk, ck = row_kind[rows], col_kind[cols]
        ri, ci = row_interval[rows], col_interval[cols]
        ro, co = row_offset[rows], col_offset[cols]
        nnz = rows.size
        # dense rows coupled to the stage unknowns (through quadratures): other rows with q entries
        coupled = np.zeros(n, dtype=bool)
        coupled[rows[(rk == 2) & (ck == 0)]] = True
        self.dense_rows = other_rows[coupled[other_rows]]  # original indices, increasing
        self.n_d0 = self.dense_rows.size
        dense_of = np.full(n, -1)
        dense_of[self.dense_rows] = np.arange(self.n_d0)
        #: reduced-row positions of the coupled dense rows
        self.dense_red = red_row_of[self.dense_rows]

        kind = np.full(nnz, -1)  # 0: A, 1: Bloc, 2: Call, 3: S
        i_ = np.zeros(nnz, dtype=np.int64)
        a_ = np.zeros(nnz, dtype=np.int64)
        b_ = np.zeros(nnz, dtype=np.int64)
        sel = (rk == 0) & (ck == 0) & (ri == ci)
        kind[sel], i_[sel], a_[sel], b_[sel] = 0, ri[sel], ro[sel], co[sel]
        sel = (rk == 0) & (ck == 1) & (ri == ci)
        kind[sel], i_[sel], a_[sel], b_[sel] = 1, ri[sel], ro[sel], co[sel]
        sel = (rk == 0) & (ck == 2)
        kind[sel], i_[sel], a_[sel], b_[sel] = 1, ri[sel], ro[sel], n_x + co[sel]
        sel = (rk == 1) & (ck == 0) & (ri == ci)
        kind[sel], i_[sel], a_[sel], b_[sel] = 2, ri[sel], ro[sel], co[sel]
        sel = (rk == 2) & (ck == 0)
        kind[sel], i_[sel], a_[sel], b_[sel] = 2, ci[sel], n_x + dense_of[rows[sel]], co[sel]
        sel = (rk != 0) & (ck != 0)
        kind[sel], a_[sel], b_[sel] = 3, red_row_of[rows[sel]], red_col_of[cols[sel]]
        if np.any(kind < 0):
            bad = np.nonzero(kind < 0)[0][0]
            raise ValueError(f"Jacobian entry ({rows[bad]}, {cols[bad]}) does not fit the interval structure "
                             f"required by the static condensation")
        self.kind, self.i, self.a, self.b = kind, i_, a_, b_
        #: structural activity of the Call rows: (N, n_x + n_d0), for the sparse reduced matrix
        active = np.zeros((N, n_x + self.n_d0), dtype=bool)
        active[i_[kind == 2], a_[kind == 2]] = True
        self.active = active
        # sign of the row / column reordering P_r M P_c = [[A, B], [C, D]] (borders stay last)
        self.parity = (permutation_parity(np.concatenate([self.local_rows.ravel(), self.red_rows]))
                       * permutation_parity(np.concatenate([self.q_cols.ravel(), self.red_cols])))
        self.pattern = (rows, colind)


class _Plan:
    """Index maps for one number k of borders."""

    def __init__(self, st: _Structure, k: int, dense_limit: int):
        self.k = k
        N, n_x, n_g, m = st.N, st.n_x, st.n_g, st.m
        self.n_r = n_r = st.n_r0 + k
        self.r = r = n_x + n_g + k  # Bloc columns: s_i, g, border columns
        self.n_d = n_d = st.n_d0 + k  # dense coupled rows incl. border rows
        self.n_c = n_c = n_x + n_d  # Call rows: continuity rows, dense rows
        self.dense = n_r <= dense_limit
        self.offsets = (0, N * m * m, N * m * m + N * m * r, N * m * m + N * m * r + N * n_c * m)
        oA, oB, oC, oS = self.offsets
        self.size = oS + (n_r * n_r if self.dense else 0)
        kind, i_, a_, b_ = st.kind, st.i, st.a, st.b
        dst = np.empty(kind.size, dtype=np.int64)
        sel = kind == 0
        dst[sel] = oA + (i_[sel] * m + a_[sel]) * m + b_[sel]
        sel = kind == 1
        dst[sel] = oB + (i_[sel] * m + a_[sel]) * r + b_[sel]
        sel = kind == 2
        dst[sel] = oC + (i_[sel] * n_c + a_[sel]) * m + b_[sel]
        sel = kind == 3
        s_pos = b_[sel] * n_r + a_[sel]  # column-major position in S
        if self.dense:
            dst[sel] = oS + s_pos
            self.dst = dst
        else:
            keep = ~sel
            self.src_blocks, self.dst_blocks = np.nonzero(keep)[0], dst[keep]
            self.src_S = np.nonzero(sel)[0]
        # reduced positions of the Call rows and Bloc columns of every interval
        dense_red = np.concatenate([st.dense_red, st.n_r0 + np.arange(k)])
        self.dense_red = dense_red
        row_map = np.empty((N, n_c), dtype=np.int64)
        row_map[:, :n_x] = st.top + np.arange(N)[:, None] * n_x + np.arange(n_x)[None, :]
        row_map[:, n_x:] = dense_red[None, :]
        col_map = np.empty((N, r), dtype=np.int64)
        col_map[:, :n_x] = np.arange(N)[:, None] * n_x + np.arange(n_x)[None, :]
        col_map[:, n_x:] = (N + 1) * n_x + np.arange(n_g + k)[None, :]
        pos1 = col_map[:, None, :n_x] * n_r + row_map[:, :, None]  # (N, n_c, n_x): unique
        pos2 = col_map[:, None, n_x:] * n_r + row_map[:, :n_x, None]  # (N, n_x, n_g + k): unique
        pos3 = col_map[0, None, n_x:] * n_r + dense_red[:, None]  # (n_d, n_g + k): summed over i
        self.cont_slice = slice(st.top, st.top + N * n_x)
        if self.dense:
            self.pos1, self.pos2, self.pos3 = pos1.ravel(), pos2.ravel(), pos3.ravel()
            return
        # ---- sparse reduced matrix: the structural nonzeros and where every contribution goes
        active = np.concatenate([st.active, np.ones((N, k), dtype=bool)], axis=1)  # (N, n_c)
        self.mask1 = np.broadcast_to(active[:, :, None], pos1.shape)
        self.mask2 = np.broadcast_to(active[:, :n_x, None], pos2.shape)
        self.mask3 = np.broadcast_to(active[:, n_x:].any(axis=0)[:, None], pos3.shape)
        n_r0 = st.n_r0
        border_cols = (n_r0 + np.arange(k))[None, :] * n_r + np.arange(n_r0)[:, None]  # S[:n_r0, n_r0:]
        border_rows = np.arange(n_r0)[None, :] * n_r + (n_r0 + np.arange(k))[:, None]  # S[n_r0:, :n_r0]
        corner = (n_r0 + np.arange(k))[None, :] * n_r + (n_r0 + np.arange(k))[:, None]
        positions = np.concatenate([s_pos, border_cols.ravel(), border_rows.ravel(), corner.ravel(),
                                    pos1[self.mask1], pos2[self.mask2], pos3[self.mask3]])
        unique, self.slots = np.unique(positions, return_inverse=True)
        self.nnz = unique.size
        self.indices = (unique % n_r).astype(np.int32)
        self.indptr = np.searchsorted(unique // n_r, np.arange(n_r + 1)).astype(np.int32)


def _superlu_solve(lu, rhs, trans):
    solution = lu.solve(np.ascontiguousarray(rhs), trans=trans)
    return solution


class CondensedFactorization:
    """LU of a (bordered) collocation matrix by static condensation (see the module docstring).

    Methods ``solve(rhs)``, ``solve_transposed(rhs)`` for rhs of shape (n + k,) or
    (n + k, p), and ``determinant_sign()``.
    """

    def __init__(self, solver: "CondensedSolver", plan: _Plan, inverse, X, Call, A, reduced, parity):
        self.solver, self.plan = solver, plan
        self._inverse, self._X, self._Call, self._A = inverse, X, Call, A
        self._reduced = reduced  # ('dense', lu, piv) or ('sparse', SuperLU)
        self._parity = parity
        self._sign = None
        self.shape = (solver.n + plan.k,) * 2

    # ------------------------------------------------------------------ solves
    def _reduced_solve(self, rhs, transpose: bool):
        if self._reduced[0] == "dense":
            x, info = lapack.dgetrs(self._reduced[1], self._reduced[2], rhs, trans=1 if transpose else 0)
            return x
        return _superlu_solve(self._reduced[1], rhs, "T" if transpose else "N")

    def solve(self, rhs):
        """x with M x = rhs."""
        st, plan = self.solver.structure, self.plan
        b = np.asarray(rhs, dtype=float)
        vector = b.ndim == 1
        b = b.reshape(b.shape[0], -1)
        if b.shape[0] != self.shape[0]:
            raise ValueError(f"rhs must have {self.shape[0]} rows, got {b.shape[0]}")
        N, n_x = st.N, st.n_x
        y1 = self._inverse @ b[st.local_rows]  # (N, m, p)
        t = self._Call @ y1  # (N, n_c, p)
        b2 = b[self.solver.red_rows[plan.k]]  # (n_r, p), a copy
        b2[plan.cont_slice] -= t[:, :n_x].reshape(N * n_x, -1)
        b2[plan.dense_red] -= t[:, n_x:].sum(axis=0)
        x2 = self._reduced_solve(b2, False)
        X = self._X
        x1 = y1 - X[:, :, :n_x] @ x2[:N * n_x].reshape(N, n_x, -1) - X[:, :, n_x:] @ x2[(N + 1) * n_x:]
        x = np.empty_like(b)
        x[st.q_cols.ravel()] = x1.reshape(-1, b.shape[1])
        x[self.solver.red_cols[plan.k]] = x2
        if not np.all(np.isfinite(x)):
            raise SingularMatrixError("linear solve produced non-finite values")
        return x[:, 0] if vector else x

    def solve_transposed(self, rhs):
        """y with M^T y = rhs."""
        st, plan = self.solver.structure, self.plan
        c = np.asarray(rhs, dtype=float)
        vector = c.ndim == 1
        c = c.reshape(c.shape[0], -1)
        if c.shape[0] != self.shape[0]:
            raise ValueError(f"rhs must have {self.shape[0]} rows, got {c.shape[0]}")
        N, n_x = st.N, st.n_x
        c1 = c[st.q_cols]  # (N, m, p)
        u = np.swapaxes(self._X, 1, 2) @ c1  # (N, r, p) = B^T A^-T c1
        c2 = c[self.solver.red_cols[plan.k]]
        c2[:N * n_x] -= u[:, :n_x].reshape(N * n_x, -1)
        c2[(N + 1) * n_x:] -= u[:, n_x:].sum(axis=0)
        y2 = self._reduced_solve(c2, True)
        Call_T = np.swapaxes(self._Call, 1, 2)  # (N, m, n_c)
        w = Call_T[:, :, :n_x] @ y2[plan.cont_slice].reshape(N, n_x, -1) + Call_T[:, :, n_x:] @ y2[plan.dense_red]
        y1 = np.swapaxes(self._inverse, 1, 2) @ (c1 - w)
        y = np.empty_like(c)
        y[st.local_rows.ravel()] = y1.reshape(-1, c.shape[1])
        y[self.solver.red_rows[plan.k]] = y2
        if not np.all(np.isfinite(y)):
            raise SingularMatrixError("linear solve produced non-finite values")
        return y[:, 0] if vector else y

    # ------------------------------------------------------------------ determinant
    def determinant_sign(self) -> int:
        """sign det M (+1 or -1; 0 for an exactly zero pivot)."""
        if self._sign is None:
            signs, _ = np.linalg.slogdet(self._A)
            blocks = -1 if np.count_nonzero(signs < 0) % 2 else 1
            if np.any(signs == 0):
                blocks = 0
            if self._reduced[0] == "dense":
                lu, piv = self._reduced[1], self._reduced[2]
                diagonal = np.diagonal(lu)
                if np.any(diagonal == 0.0):
                    reduced = 0
                else:
                    swaps = np.count_nonzero(piv != np.arange(piv.size)) + np.count_nonzero(diagonal < 0)
                    reduced = -1 if swaps % 2 else 1
            else:
                reduced = lu_determinant_sign(self._reduced[1])
            self._sign = int(self._parity * blocks * reduced)
        return self._sign


class SuperLUFactorization:
    """The same interface on SuperLU factors of the full (bordered) matrix (fallback)."""

    def __init__(self, lu, n_total: int):
        self._lu = lu  # BorderedLU (k > 0) or SuperLU (k = 0)
        self.shape = (n_total, n_total)

    def solve(self, rhs):
        if hasattr(self._lu, "scales"):
            return self._lu.solve(rhs)
        return superlu_solve(self._lu, rhs)

    def solve_transposed(self, rhs):
        if hasattr(self._lu, "scales"):
            return self._lu.solve(rhs, transpose=True)
        return superlu_solve(self._lu, rhs, transpose=True)

    def determinant_sign(self) -> int:
        return self._lu.determinant_sign() if hasattr(self._lu, "scales") else lu_determinant_sign(self._lu)


class CondensedSolver:
    """Factorise (bordered) Jacobians of one compiled collocation BVP by static condensation.

    Parameters
    ----------
    layout : shells.collocation.Layout
        Index bookkeeping of the unknowns.
    pattern : (rows, colind)
        CSC pattern of J (``CompiledBVP.jacobian_pattern``); the values passed to
        :meth:`factorize` are the nonzeros in this order.
    dense_limit : int
        Largest reduced system factorised densely (LAPACK); larger ones use SuperLU.
    permc_spec : str
        Column ordering of SuperLU for large reduced systems and for the fallback.

    Raises
    ------
    ValueError
        If the pattern has entries outside the interval structure (e.g. a collocation row
        coupled to another interval).
    """

    def __init__(self, layout, pattern, *, dense_limit: int = DENSE_LIMIT, permc_spec: str = "NATURAL",
                 apex_rows: int = APEX_ROWS):
        self.layout = layout
        self.structure = _Structure(layout, pattern, apex_rows)
        self.n = layout.size
        self.dense_limit = int(dense_limit)
        self.permc_spec = permc_spec
        self._plans: Dict[int, _Plan] = {}
        self._assemblers: Dict[int, BorderedAssembler] = {}
        self.red_rows: Dict[int, np.ndarray] = {}
        self.red_cols: Dict[int, np.ndarray] = {}

    @classmethod
    def from_bvp(cls, bvp, **kwargs) -> "CondensedSolver":
        return cls(bvp.layout, bvp.jacobian_pattern, **kwargs)

    def plan(self, k: int) -> _Plan:
        if k not in self._plans:
            st = self.structure
            self._plans[k] = _Plan(st, k, self.dense_limit)
            self.red_rows[k] = np.concatenate([st.red_rows, self.n + np.arange(k)])
            self.red_cols[k] = np.concatenate([st.red_cols, self.n + np.arange(k)])
        return self._plans[k]

    def __call__(self, jacobian_values, border_columns=None, border_rows=None, corner=None):
        return self.factorize(jacobian_values, border_columns, border_rows, corner)

    def factorize(self, jacobian_values, border_columns=None, border_rows=None, corner=None):
        """Factorise M = [[J, border_columns], [border_rows, corner]] (or J when no borders).

        Parameters
        ----------
        jacobian_values : array (nnz,)
            Nonzeros of J in the CSC order of the pattern.
        border_columns : array (n, k) or (n,), optional
        border_rows : array (k, n) or (n,), optional
        corner : array (k, k) or scalar, optional

        Returns
        -------
        CondensedFactorization (or SuperLUFactorization when a stage block is singular or
        ill-conditioned)

        Raises
        ------
        SingularMatrixError
            Non-finite entries, or a singular reduced matrix.
        """
        values = np.asarray(jacobian_values, dtype=float)
        st = self.structure
        n = self.n
        if border_columns is None:
            k = 0
        else:
            border_columns = np.asarray(border_columns, dtype=float).reshape(n, -1)
            k = border_columns.shape[1]
            border_rows = np.asarray(border_rows, dtype=float).reshape(k, n)
            corner = np.asarray(corner, dtype=float).reshape(k, k)
        if not (np.all(np.isfinite(values)) and (k == 0 or (np.all(np.isfinite(border_columns))
                                                            and np.all(np.isfinite(border_rows))
                                                            and np.all(np.isfinite(corner))))):
            raise SingularMatrixError("matrix has non-finite entries")
        plan = self.plan(k)
        N, n_x, m = st.N, st.n_x, st.m
        r, n_c, n_r, n_r0 = plan.r, plan.n_c, plan.n_r, st.n_r0
        oA, oB, oC, oS = plan.offsets
        buffer = np.zeros(plan.size)
        if plan.dense:
            buffer[plan.dst] = values
        else:
            buffer[plan.dst_blocks] = values[plan.src_blocks]
        A = buffer[oA:oB].reshape(N, m, m)
        Bloc = buffer[oB:oC].reshape(N, m, r)
        Call = buffer[oC:oS].reshape(N, n_c, m)
        if k:
            Bloc[:, :, r - k:] = border_columns[st.local_rows]
            Call[:, n_c - k:, :] = np.swapaxes(border_rows[:, st.q_cols], 0, 1)
        try:
            inverse = np.linalg.inv(A)
        except np.linalg.LinAlgError:
            return self._fallback(values, border_columns, border_rows, corner, k)
        condition = np.abs(A).sum(axis=1).max(axis=1) * np.abs(inverse).sum(axis=1).max(axis=1)
        if not (np.all(np.isfinite(condition)) and condition.max() <= BLOCK_CONDITION_LIMIT):
            return self._fallback(values, border_columns, border_rows, corner, k)
        X = inverse @ Bloc  # (N, m, r)
        correction = Call @ X  # (N, n_c, r)
        if plan.dense:
            S = buffer[oS:].reshape((n_r, n_r), order="F")
            if k:
                S[:n_r0, n_r0:] = border_columns[st.red_rows]
                S[n_r0:, :n_r0] = border_rows[:, st.red_cols]
                S[n_r0:, n_r0:] = corner
            flat = buffer[oS:]
            flat[plan.pos1] -= correction[:, :, :n_x].ravel()
            flat[plan.pos2] -= correction[:, :n_x, n_x:].ravel()
            flat[plan.pos3] -= correction[:, n_x:, n_x:].sum(axis=0).ravel()
            lu, piv, info = lapack.dgetrf(S, overwrite_a=1)
            if info > 0:
                raise SingularMatrixError(f"reduced matrix is exactly singular (zero pivot {info})")
            if info < 0:
                raise ValueError(f"illegal argument {-info} to dgetrf")
            reduced = ("dense", lu, piv)
        else:
            parts = [values[plan.src_S]]
            if k:
                parts += [border_columns[st.red_rows].ravel(), border_rows[:, st.red_cols].ravel(), corner.ravel()]
            parts += [-correction[:, :, :n_x][plan.mask1], -correction[:, :n_x, n_x:][plan.mask2],
                      -np.broadcast_to(correction[:, n_x:, n_x:].sum(axis=0), plan.mask3.shape)[plan.mask3]]
            data = np.bincount(plan.slots, weights=np.concatenate(parts), minlength=plan.nnz)
            matrix = sparse.csc_matrix((data, plan.indices, plan.indptr), shape=(n_r, n_r))
            try:
                lu = sparse_linalg.splu(matrix, permc_spec=self.permc_spec)
            except RuntimeError as error:
                raise SingularMatrixError(str(error)) from error
            reduced = ("sparse", lu)
        return CondensedFactorization(self, plan, inverse, X, Call, A, reduced, st.parity)

    # ------------------------------------------------------------------ fallback
    def _fallback(self, values, border_columns, border_rows, corner, k):
        rows, colind = self.structure.pattern
        if k == 0:
            matrix = sparse.csc_matrix((values, rows, colind), shape=(self.n, self.n))
            return SuperLUFactorization(superlu_factorize(matrix, self.permc_spec), self.n)
        if k not in self._assemblers:
            self._assemblers[k] = BorderedAssembler(self.n, rows, colind, k)
        lu = self._assemblers[k].factorize(values, border_columns, border_rows, corner, self.permc_spec)
        return SuperLUFactorization(lu, self.n + k)


def condensed_solver(bvp) -> Optional[CondensedSolver]:
    """The :class:`CondensedSolver` of a compiled BVP, built once and cached on it (None if the
    pattern does not have the interval structure)."""
    solver = getattr(bvp, "_condensed_solver", False)
    if solver is False:
        try:
            solver = CondensedSolver.from_bvp(bvp)
        except ValueError:
            solver = None
        bvp._condensed_solver = solver
    return solver
