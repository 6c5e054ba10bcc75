"""Static condensation of the collocation Jacobian (the linear algebra of COLSYS / AUTO).

The unknowns of the collocation BVP (:mod:`continuation.collocation.compiled`) are ordered interval by
interval, ``w = [blocks (N x B), x_end (n_x), g (n_g)]`` with block i = [Z_i (n_x states at
the d + 1 nodes, node-major), Y_i (n_y algebraics at the d stages)].  The collocation and
algebraic rows of interval i (m = (n_x + n_y) d of them) involve only the states of block i
and the globals g.  Per interval they are used to eliminate the m *stage unknowns*
q_i = (Z_i at tau_1..tau_d, Y_i):

    A_i q_i + B_i (s_i, g, beta) = r_i      =>   q_i = A_i^-1 (r_i - B_i (s_i, g, beta))

(s_i: the states at tau = 0 of interval i, beta: border unknowns).  What remains is the
*reduced system* in (s_0..s_{N-1}, x_end, g, beta): the continuity rows (block bidiagonal)
and a few dense rows (boundary conditions, equations of the globals, border rows) - the Schur
complement S = D - C A^-1 B of the block diagonal A = diag(A_i).  It is factorised densely
with LAPACK (``getrf``) up to :data:`DENSE_LIMIT` unknowns and with SuperLU beyond.  Border
columns / rows (the continuation engine's bordered matrices) become extra reduced unknowns
and rows, so the bordered matrix is factorised as a whole (the plain Jacobian may be
singular, e.g. at a fold, while the bordered matrix is not).

Everything in the factorise/solve path is vectorised over the intervals: one gather of the
Jacobian nonzeros into the dense block arrays (index maps precomputed per sparsity pattern
and number of borders), one LAPACK call factorising all N stage blocks (``gbtrf`` on the
block-diagonal matrix in band storage: partial pivoting stays inside each block, and unlike
NumPy's batched inverse it keeps the factors and their determinant sign), one ``gbtrs`` for
A^-1 B, a few batched matrix products and one LU of the reduced matrix.  A solve is one
``gbtrs``, a few batched products and one solve with the reduced LU; transposed solves
(fold location) use the same factors.

Determinant sign: with the row / column reordering P_r M P_c = [[A, B], [C, D]],
``det M = sgn(P_r) sgn(P_c) prod_i det A_i det S``.

If a stage block is singular, or so ill-conditioned that the condensation would lose
accuracy, the factorisation falls back to SuperLU on the full (bordered) matrix (same
interface).  A singular reduced matrix raises :class:`continuation.SingularMatrixError`,
as SuperLU does for a singular Jacobian.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Dict, Optional, Tuple, Union, cast

import numpy as np
import numpy.typing as npt

from .._lazy import lazy_module
from .._typing import ArrayLike, FloatArray, IntArray
from ..linalg import (
    BorderedAssembler,
    BorderedLU,
    SingularMatrixError,
    SuperLU,
    lu_determinant_sign,
    permutation_parity,
    superlu_factorize,
    superlu_solve,
)
from . import ccondense

if TYPE_CHECKING:
    import scipy.linalg.lapack as lapack
    import scipy.sparse as sparse
    import scipy.sparse.linalg as sparse_linalg

    from .compiled import CompiledBVP, Layout  # compiled.py imports this module (CompiledBVP.condensed_solver)
else:
    lapack = lazy_module("scipy.linalg.lapack")
    sparse = lazy_module("scipy.sparse")
    sparse_linalg = lazy_module("scipy.sparse.linalg")

__all__ = ["CondensedSolver", "CondensedFactorization", "SuperLUFactorization", "condensed_solver",
           "DENSE_LIMIT", "SingularMatrixError"]

#: a CSC sparsity pattern (row indices, column pointers)
Pattern = Tuple[ArrayLike, ArrayLike]

#: reduced systems up to this size are factorised densely with LAPACK, larger ones with SuperLU
DENSE_LIMIT = 200
#: a pivot of the stage blocks below max|J| / BLOCK_CONDITION_LIMIT (a block singular to
#: working precision) makes the factorisation fall back to SuperLU on the full matrix.  The
#: blocks are well conditioned except at the apex, where the 1/r terms of the shape equations
#: make the first block badly row-scaled (condition numbers up to ~1e10 for N = 160, which
#: partial pivoting handles as well as SuperLU does on the full matrix)
BLOCK_CONDITION_LIMIT = 1e14


class _Structure:
    """k-independent bookkeeping: where every nonzero of J goes (validated against the layout).

    ``left_rows``: the number of rows before the first interval (the left boundary conditions).
    """

    def __init__(self, layout: Layout, pattern: Pattern, left_rows: int) -> None:
        rows, colind = (np.asarray(a, dtype=np.int64) for a in pattern)
        N, n_x, n_y, n_g, d = layout.intervals, layout.n_x, layout.n_y, layout.n_g, layout.degree
        n, B = layout.size, layout.block
        m = (n_x + n_y) * d
        R = m + n_x  # residual rows per interval
        top = int(left_rows)
        bottom = n - top - N * R
        if colind.shape != (n + 1,) or bottom < 0:
            raise ValueError("Jacobian pattern does not match the layout")
        self.N, self.n_x, self.n_g, self.m, self.n = N, n_x, n_g, m, n
        self.top, self.bottom = top, bottom
        cols = np.repeat(np.arange(n), np.diff(colind))

        # ---- rows: kind 0 local (colloc + algebraic), 1 continuity, 2 other (boundary, equations)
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
        #: original rows of the reduced system, in reduced order (left, continuity, right, equations)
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

    def __init__(self, st: _Structure, k: int, dense_limit: int, compiled: bool = False) -> None:
        self.k = k
        N, n_x, n_g, m = st.N, st.n_x, st.n_g, st.m
        self.n_r = n_r = st.n_r0 + k
        self.r = r = n_x + n_g + k  # Bloc columns: s_i, g, border columns
        self.n_d = n_d = st.n_d0 + k  # dense coupled rows incl. border rows
        self.n_c = n_c = n_x + n_d  # Call rows: continuity rows, dense rows
        self.dense = n_r <= dense_limit
        #: the C condensation (ccondense) does the work: the stage blocks (N, m, m) and Bloc (N, m, r)
        #: row-major; otherwise the stage blocks form a block-diagonal matrix, factorised as one band
        #: matrix (LAPACK gbtrf; partial pivoting cannot mix blocks), in band storage of
        #: ldab = 2 kl + ku + 1 rows, and Bloc is the (N m, r) right-hand side, column-major
        self.compiled = compiled and self.dense
        self.kl = self.ku = kl = max(m - 1, 0)
        self.ldab = ldab = 3 * kl + 1
        n_local = N * m
        stage = N * m * m if self.compiled else ldab * n_local
        self.offsets = (0, stage, stage + n_local * r, stage + n_local * r + N * n_c * m)
        oA, oB, oC, oS = self.offsets
        self.size = oS + (n_r * n_r if self.dense else 0)
        kind, i_, a_, b_ = st.kind, st.i, st.a, st.b
        dst = np.empty(kind.size, dtype=np.int64)
        sel = kind == 0
        if self.compiled:
            dst[sel] = oA + (i_[sel] * m + a_[sel]) * m + b_[sel]
        else:
            dst[sel] = oA + (i_[sel] * m + b_[sel]) * ldab + 2 * kl + a_[sel] - b_[sel]
        sel = kind == 1
        if self.compiled:
            dst[sel] = oB + (i_[sel] * m + a_[sel]) * r + b_[sel]
        else:
            dst[sel] = oB + b_[sel] * n_local + i_[sel] * m + a_[sel]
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
        n = st.n
        #: rows / columns of M in the order [local rows | reduced rows], [stage cols | reduced cols]
        self.row_perm = np.concatenate([st.local_rows.ravel(), st.red_rows, n + np.arange(k)])
        self.col_perm = np.concatenate([st.q_cols.ravel(), st.red_cols, n + np.arange(k)])
        self.row_inverse = np.argsort(self.row_perm)
        self.col_inverse = np.argsort(self.col_perm)
        self.n_local = N * m
        if self.dense:
            self.pos1, self.pos2, self.pos3 = (np.ascontiguousarray(a.ravel(), dtype=np.int64) for a in (pos1, pos2, pos3))
            self.dense_red = np.ascontiguousarray(dense_red, dtype=np.int64)
            #: addresses for the C condensation (an address costs ~3.5 us to take)
            self.addresses = tuple(a.ctypes.data for a in (self.pos1, self.pos2, self.pos3, self.dense_red))
            return
        # ---- sparse reduced matrix: the structural nonzeros and where every contribution goes
        active = np.concatenate([st.active, np.ones((N, k), dtype=bool)], axis=1)  # (N, n_c)
        self.mask1 = np.broadcast_to(active[:, :, None], pos1.shape)
        self.mask2 = np.broadcast_to(active[:, :n_x, None], pos2.shape)
        # (with an axis, numpy's stub types ndarray.any as a scalar or an array)
        dense_active = cast("npt.NDArray[np.bool_]", active[:, n_x:].any(axis=0))
        self.mask3 = np.broadcast_to(dense_active[:, None], pos3.shape)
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
        # dense rows are scaled down before SuperLU (see _ReducedSuperLU)
        dense_index = np.full(n_r, -1)
        dense_index[dense_red] = np.arange(n_d)
        slot_dense = dense_index[self.indices]
        self.slot_is_dense = slot_dense >= 0
        self.slot_dense_index = slot_dense[self.slot_is_dense]


class _ReducedDense:
    """LAPACK LU (getrf) of the dense reduced matrix."""

    def __init__(self, matrix: FloatArray, factored: Optional[IntArray] = None) -> None:
        """``factored``: the matrix holds getrf's factors already, with these 1-based pivots (the C path)."""
        if factored is not None:
            self.lu: FloatArray = matrix
            self.piv: IntArray = factored - 1  # SciPy's getrs wrapper takes them 0-based
            self.pivots = factored
            return
        lu, piv, info = lapack.dgetrf(matrix, overwrite_a=1)
        if info > 0:
            raise SingularMatrixError(f"reduced matrix is exactly singular (zero pivot {info})")
        if info < 0:  # pragma: no cover - argument error
            raise ValueError(f"illegal argument {-info} to dgetrf")
        self.lu = lu
        self.piv = piv

    def solve(self, rhs: FloatArray, transpose: bool) -> FloatArray:
        solution: FloatArray = lapack.dgetrs(self.lu, self.piv, rhs, trans=1 if transpose else 0)[0]
        return solution

    def determinant_sign(self) -> int:
        diagonal = np.diagonal(self.lu)
        if np.any(diagonal == 0.0):
            return 0
        swaps = np.count_nonzero(self.piv != np.arange(self.piv.size)) + np.count_nonzero(diagonal < 0.0)
        return -1 if swaps % 2 else 1


class _ReducedSuperLU:
    """SuperLU of the sparse reduced matrix with the dense rows scaled down by powers of two.

    Partial pivoting on a dense row (control, global residuals, border rows) would fill the
    factors densely; scaled by ``2**floor(log2(1e-3 max|S_sparse| / (n max|S_i|)))`` it is
    only chosen when essential (as in :func:`continuation.linalg.border_row_scales`).  Each
    solve is checked by its backward error on the unscaled matrix, refined once if needed,
    and the matrix is refactorised unscaled if that does not suffice.
    """

    backward_tol = 1e-12

    def __init__(self, plan: _Plan, data: FloatArray, permc_spec: str) -> None:
        self.plan, self.permc_spec = plan, permc_spec
        shape = (plan.n_r, plan.n_r)
        self.matrix = sparse.csc_matrix((data, plan.indices, plan.indptr), shape=shape)
        magnitude = np.abs(data)
        sparse_max = float(np.max(magnitude[~plan.slot_is_dense])) if magnitude.size else 0.0
        dense_max = np.zeros(plan.n_d)
        np.maximum.at(dense_max, plan.slot_dense_index, magnitude[plan.slot_is_dense])
        row_scales = np.ones(plan.n_r)
        usable = dense_max > 0.0
        if sparse_max > 0.0 and np.any(usable):
            ratio = 1e-3 * sparse_max / (plan.n_r * dense_max[usable])
            row_scales[plan.dense_red[usable]] = np.minimum(1.0, 2.0 ** np.floor(np.log2(ratio)))
        self.scaled = bool(np.any(row_scales != 1.0))
        self.row_scales = row_scales
        if self.scaled:
            scaled = data.copy()
            scaled[plan.slot_is_dense] *= row_scales[plan.dense_red[plan.slot_dense_index]]
            self.lu: SuperLU = self._factor(sparse.csc_matrix((scaled, plan.indices, plan.indptr), shape=shape))
        else:
            self.lu = self._factor(self.matrix)
        self._norms: Dict[bool, float] = {}

    def _factor(self, matrix: sparse.csc_matrix) -> SuperLU:
        try:
            return sparse_linalg.splu(matrix, permc_spec=self.permc_spec)
        except RuntimeError as error:  # "Factor is exactly singular"
            raise SingularMatrixError(str(error)) from error

    def _once(self, rhs: FloatArray, transpose: bool) -> FloatArray:
        if transpose:  # S^T = Ss^T D^-1
            scaled: FloatArray = self.row_scales[:, None] * self.lu.solve(np.ascontiguousarray(rhs), trans="T")
            return scaled
        solution: FloatArray = self.lu.solve(np.ascontiguousarray(self.row_scales[:, None] * rhs))
        return solution

    def _backward_error(self, rhs: FloatArray, x: FloatArray, transpose: bool) -> Tuple[float, FloatArray]:
        matrix = self.matrix.T if transpose else self.matrix
        if transpose not in self._norms:  # infinity norm of S (or S^T) from the CSC data
            magnitude = np.abs(self.matrix.data)
            sums = (np.add.reduceat(magnitude, self.plan.indptr[:-1]) if transpose
                    else np.bincount(self.plan.indices, weights=magnitude, minlength=self.plan.n_r))
            self._norms[transpose] = float(np.max(sums))
        residual: FloatArray = rhs - matrix @ x
        denominator = self._norms[transpose] * float(np.max(np.abs(x))) + float(np.max(np.abs(rhs)))
        return float(np.max(np.abs(residual))) / denominator if denominator > 0 else 0.0, residual

    def solve(self, rhs: FloatArray, transpose: bool) -> FloatArray:
        x = self._once(rhs, transpose)
        if not self.scaled:
            return x
        error, residual = self._backward_error(rhs, x, transpose)
        if error <= self.backward_tol:
            return x
        x = x + self._once(residual, transpose)
        error, _ = self._backward_error(rhs, x, transpose)
        if error <= self.backward_tol or not np.isfinite(x).all():
            return x
        # the scaling spoilt the pivoting (a dense row is essential): refactorise unscaled
        self.lu, self.scaled = self._factor(self.matrix), False
        self.row_scales = np.ones(self.plan.n_r)
        return self._once(rhs, transpose)

    def determinant_sign(self) -> int:
        return lu_determinant_sign(self.lu)  # positive row scales do not change the sign


class _Blocks:
    """LU factors of the block-diagonal stage matrix A = diag(A_i) (LAPACK gbtrf, band storage)."""

    __slots__ = ("lu", "piv", "kl", "n_local")

    def __init__(self, lu: FloatArray, piv: IntArray, kl: int, n_local: int) -> None:
        self.lu, self.piv, self.kl, self.n_local = lu, piv, kl, n_local

    def solve(self, rhs: FloatArray, transpose: bool = False) -> FloatArray:
        """A^-1 rhs (or A^-T rhs) for rhs of shape (N m, p)."""
        solution: FloatArray = lapack.dgbtrs(self.lu, self.kl, self.kl, rhs, self.piv, trans=1 if transpose else 0)[0]
        return solution

    def determinant_sign(self) -> int:
        diagonal = self.lu[2 * self.kl]
        if np.any(diagonal == 0.0):
            return 0
        swaps = np.count_nonzero(self.piv != np.arange(self.n_local)) + np.count_nonzero(diagonal < 0.0)
        return -1 if swaps % 2 else 1


class _CBlocks:
    """LU factors of the stage blocks from the C condensation: A (N, m, m) row-major, pivots (N, m)."""

    __slots__ = ("library", "lu", "piv")

    def __init__(self, library: "ccondense.Library", lu: FloatArray, piv: IntArray) -> None:
        self.library, self.lu, self.piv = library, lu, piv

    def solve(self, rhs: FloatArray, transpose: bool = False) -> FloatArray:
        """A^-1 rhs (or A^-T rhs) for rhs of shape (N m, p)."""
        return self.library.blocks_solve(self.lu, self.piv, rhs, transpose)

    def determinant_sign(self) -> int:
        diagonal = np.diagonal(self.lu, axis1=1, axis2=2)
        if np.any(diagonal == 0.0):
            return 0
        swaps = np.count_nonzero(self.piv != np.arange(self.piv.shape[1])) + np.count_nonzero(diagonal < 0.0)
        return -1 if swaps % 2 else 1


class CondensedFactorization:
    """LU of a (bordered) collocation matrix M by static condensation (see the module docstring).

    Methods ``solve(rhs)``, ``solve_transposed(rhs)`` for rhs of shape (n + k,) or
    (n + k, p), and ``determinant_sign()``.
    """

    def __init__(self, solver: CondensedSolver, plan: _Plan, blocks: Union[_Blocks, _CBlocks], X: FloatArray,
                 Call: FloatArray, reduced: _Reduced) -> None:
        self.solver, self.plan = solver, plan
        self._blocks, self._X, self._Call = blocks, X, Call
        self._reduced = reduced
        self._sign: Optional[int] = None
        #: addresses and sizes for the C solve (set by the C factorisation)
        self.c_arguments: Tuple[Tuple[int, ...], Tuple[int, ...]] = ((), ())
        self.shape = (solver.n + plan.k,) * 2

    def _matrix_rhs(self, rhs: ArrayLike, permutation: IntArray) -> Tuple[FloatArray, bool]:
        b = np.asarray(rhs, dtype=float)
        if b.shape[0] != self.shape[0] or b.ndim > 2:
            raise ValueError(f"rhs must have shape ({self.shape[0]},) or ({self.shape[0]}, p), got {b.shape}")
        vector = b.ndim == 1
        return b.reshape(b.shape[0], -1)[permutation], vector

    def solve(self, rhs: ArrayLike) -> FloatArray:
        """x with M x = rhs.

        Raises
        ------
        SingularMatrixError
            If the solution is not finite.
        """
        st, plan = self.solver.structure, self.plan
        N, n_x, n_local = st.N, st.n_x, plan.n_local
        b, vector = self._matrix_rhs(rhs, plan.row_perm)  # [local rows | reduced rows], a copy
        p = b.shape[1]
        blocks = self._blocks
        if isinstance(blocks, _CBlocks):  # one call: b becomes [x1 | x2]
            sizes, arrays = self.c_arguments
            address = b.ctypes.data
            info = blocks.library.solve(*sizes, p, *arrays, address, address + 8 * n_local * p)
            if info != 0:  # pragma: no cover - argument error or no memory
                raise ValueError(f"C condensation solve failed (info {info})")
            x = b[plan.col_inverse]
            if not np.isfinite(x).all():
                raise SingularMatrixError("linear solve produced non-finite values")
            return x[:, 0] if vector else x
        y1 = blocks.solve(b[:n_local]).reshape(N, st.m, p)  # A^-1 b1
        t = self._Call @ y1  # C A^-1 b1, by interval
        b2 = b[n_local:]
        b2[plan.cont_slice] -= t[:, :n_x].reshape(N * n_x, p)
        b2[plan.dense_red] -= t[:, n_x:].sum(axis=0)
        x2 = self._reduced.solve(b2, False)
        X = self._X
        x1 = y1 - X[:, :, :n_x] @ x2[:N * n_x].reshape(N, n_x, p) - X[:, :, n_x:] @ x2[(N + 1) * n_x:]
        x = np.concatenate([x1.reshape(n_local, p), x2])[plan.col_inverse]
        if not np.isfinite(x).all():
            raise SingularMatrixError("linear solve produced non-finite values")
        return x[:, 0] if vector else x

    def solve_transposed(self, rhs: ArrayLike) -> FloatArray:
        """y with M^T y = rhs.

        Raises
        ------
        SingularMatrixError
            If the solution is not finite.
        """
        st, plan = self.solver.structure, self.plan
        N, n_x, n_local = st.N, st.n_x, plan.n_local
        c, vector = self._matrix_rhs(rhs, plan.col_perm)  # [stage cols | reduced cols]
        p = c.shape[1]
        c1 = c[:n_local].reshape(N, st.m, p)
        u = np.swapaxes(self._X, 1, 2) @ c1  # B^T A^-T c1 by interval: (s_i, gamma) parts
        c2 = c[n_local:]
        c2[:N * n_x] -= u[:, :n_x].reshape(N * n_x, p)
        c2[(N + 1) * n_x:] -= u[:, n_x:].sum(axis=0)
        y2 = self._reduced.solve(c2, True)
        Call_T = np.swapaxes(self._Call, 1, 2)
        w = Call_T[:, :, :n_x] @ y2[plan.cont_slice].reshape(N, n_x, p) + Call_T[:, :, n_x:] @ y2[plan.dense_red]
        y1 = self._blocks.solve((c1 - w).reshape(n_local, p), transpose=True)
        y = np.concatenate([y1, y2])[plan.row_inverse]
        if not np.isfinite(y).all():
            raise SingularMatrixError("linear solve produced non-finite values")
        return y[:, 0] if vector else y

    def determinant_sign(self) -> int:
        """sign det M: (sign of the reordering) prod_i sign det A_i * sign det S (0 for a zero pivot)."""
        if self._sign is None:
            self._sign = int(self.solver.structure.parity * self._blocks.determinant_sign()
                             * self._reduced.determinant_sign())
        return self._sign


class SuperLUFactorization:
    """The same interface on SuperLU factors of the full (bordered) matrix (the fallback)."""

    def __init__(self, lu: Union[BorderedLU, SuperLU], n_total: int) -> None:
        self._lu = lu  # continuation.linalg.BorderedLU (k > 0) or SuperLU (k = 0)
        self.shape = (n_total, n_total)

    def solve(self, rhs: ArrayLike) -> FloatArray:
        if hasattr(self._lu, "scales"):
            return self._lu.solve(rhs)
        return superlu_solve(self._lu, rhs)

    def solve_transposed(self, rhs: ArrayLike) -> FloatArray:
        if hasattr(self._lu, "scales"):
            return self._lu.solve(rhs, transpose=True)
        return superlu_solve(self._lu, rhs, transpose=True)

    def determinant_sign(self) -> int:
        return self._lu.determinant_sign() if hasattr(self._lu, "scales") else lu_determinant_sign(self._lu)


#: the reduced-system factors of a CondensedFactorization
_Reduced = Union[_ReducedDense, _ReducedSuperLU]
#: what CondensedSolver.factorize returns (both are linalg.TransposableFactorization)
CondensedFactorizationLike = Union[CondensedFactorization, SuperLUFactorization]


class CondensedSolver:
    """Factorise (bordered) Jacobians of one compiled collocation BVP by static condensation.

    Parameters
    ----------
    layout : continuation.collocation.Layout
        Index bookkeeping of the unknowns.
    pattern : (rows, colind)
        CSC pattern of J (``CompiledBVP.jacobian_pattern``); the values passed to
        :meth:`factorize` are the nonzeros in this order.
    left_rows : int
        Number of residual rows before the first interval (``CompiledBVP.rows["left"]``).
    dense_limit : int
        Largest reduced system factorised densely (LAPACK); larger ones use SuperLU.
    permc_spec : str
        Column ordering of SuperLU for large reduced systems and for the fallback.

    Raises
    ------
    ValueError
        If the pattern has entries outside the interval structure (e.g. a collocation row
        coupled to another interval).

    Notes
    -----
    An instance is also the factory expected by ``continuation.Problem(linear_solver=...)``:
    ``solver(jacobian_values, border_columns, border_rows, corner)``.
    """

    def __init__(self, layout: Layout, pattern: Pattern, *, left_rows: int, dense_limit: int = DENSE_LIMIT,
                 permc_spec: str = "NATURAL", compiled: Optional[bool] = None) -> None:
        self.layout = layout
        self.structure = _Structure(layout, pattern, left_rows)
        self.n = layout.size
        self.dense_limit = int(dense_limit)
        self.permc_spec = permc_spec
        #: the C condensation (:mod:`continuation.collocation.ccondense`) for dense reduced systems;
        #: ``compiled=None``: where it is available (decided once per process), False: never
        self.library = None if compiled is False else ccondense.library()
        self._plans: Dict[int, _Plan] = {}
        self._assemblers: Dict[int, BorderedAssembler] = {}

    @classmethod
    def from_bvp(cls, bvp: CompiledBVP, **kwargs: Any) -> CondensedSolver:
        """Solver for the Jacobian pattern of a :class:`continuation.collocation.CompiledBVP`."""
        return cls(bvp.layout, bvp.jacobian_pattern, left_rows=bvp.rows["left"].stop, **kwargs)

    def matches(self, pattern: Pattern) -> bool:
        """True when ``pattern`` (rows, colind) is the pattern this solver was built for."""
        rows, colind = self.structure.pattern
        return np.array_equal(rows, pattern[0]) and np.array_equal(colind, pattern[1])

    def plan(self, k: int) -> _Plan:
        """Index maps for k borders (built on first use)."""
        if k not in self._plans:
            self._plans[k] = _Plan(self.structure, k, self.dense_limit, compiled=self.library is not None)
        return self._plans[k]

    def __call__(self, jacobian_values: ArrayLike, border_columns: Optional[ArrayLike] = None,
                 border_rows: Optional[ArrayLike] = None, corner: Optional[ArrayLike] = None) -> CondensedFactorizationLike:
        return self.factorize(jacobian_values, border_columns, border_rows, corner)

    def factorize(self, jacobian_values: ArrayLike, border_columns: Optional[ArrayLike] = None,
                  border_rows: Optional[ArrayLike] = None, corner: Optional[ArrayLike] = None) -> CondensedFactorizationLike:
        """Factorise M = [[J, border_columns], [border_rows, corner]] (or J without borders).

        Parameters
        ----------
        jacobian_values : array (nnz,)
            Nonzeros of J in the CSC order of the pattern.
        border_columns : array (n, k) or (n,), optional
        border_rows : array (k, n) or (n,), optional
        corner : array (k, k) or scalar, optional

        Returns
        -------
        CondensedFactorization, or SuperLUFactorization when a stage block is singular or
        ill-conditioned.

        Raises
        ------
        SingularMatrixError
            Non-finite entries, or a singular reduced matrix.
        """
        values = np.asarray(jacobian_values, dtype=float)
        st, n = self.structure, self.n
        if border_columns is None:
            k = 0
            border_rows = corner = None  # (ignored without border columns)
        else:
            border_columns = np.asarray(border_columns, dtype=float).reshape(n, -1)
            k = border_columns.shape[1]
            border_rows = np.asarray(border_rows, dtype=float).reshape(k, n)
            corner = np.asarray(corner, dtype=float).reshape(k, k)
            if not (np.isfinite(border_columns).all() and np.isfinite(border_rows).all()
                    and np.isfinite(corner).all()):
                raise SingularMatrixError("matrix has non-finite entries")
        largest = float(np.max(np.abs(values))) if values.size else 0.0
        if not np.isfinite(largest):
            raise SingularMatrixError("matrix has non-finite entries")
        plan = self.plan(k)
        N, n_x, m = st.N, st.n_x, st.m
        r, n_c, n_r, n_r0, n_local = plan.r, plan.n_c, plan.n_r, st.n_r0, plan.n_local
        oA, oB, oC, oS = plan.offsets
        buffer = np.zeros(plan.size + 1)  # (+ 1: where the C condensation leaves its smallest pivot)
        if plan.dense:
            buffer[plan.dst] = values
        else:
            buffer[plan.dst_blocks] = values[plan.src_blocks]
        if plan.compiled:
            return self._factorize_compiled(plan, buffer, values, largest, border_columns, border_rows, corner)
        band = buffer[oA:oB].reshape((plan.ldab, n_local), order="F")
        Bloc = buffer[oB:oC].reshape((n_local, r), order="F")
        Call = buffer[oC:oS].reshape(N, n_c, m)
        if k:
            assert border_columns is not None and border_rows is not None  # (k > 0: the borders are arrays)
            Bloc.reshape(N, m, r)[:, :, r - k:] = border_columns[st.local_rows]
            Call[:, n_c - k:, :] = np.swapaxes(border_rows[:, st.q_cols], 0, 1)
        lu, piv, info = lapack.dgbtrf(band, plan.kl, plan.ku, overwrite_ab=1)
        if info < 0:  # pragma: no cover - argument error
            raise ValueError(f"illegal argument {-info} to dgbtrf")
        # partial pivoting: a pivot below 1/BLOCK_CONDITION_LIMIT of the largest Jacobian entry
        # flags a (nearly) singular stage block, for which the condensation would be inaccurate
        if info > 0 or not float(np.min(np.abs(lu[2 * plan.kl]))) * BLOCK_CONDITION_LIMIT > largest:
            return self._fallback(values, border_columns, border_rows, corner, k)
        blocks = _Blocks(lu, piv, plan.kl, n_local)
        X = blocks.solve(Bloc).reshape(N, m, r)  # A^-1 B by interval
        correction = Call @ X  # C A^-1 B by interval: (N, n_c, r)
        if plan.dense:
            S = buffer[oS:plan.size].reshape((n_r, n_r), order="F")
            if k:
                assert border_columns is not None and border_rows is not None and corner is not None
                S[:n_r0, n_r0:] = border_columns[st.red_rows]
                S[n_r0:, :n_r0] = border_rows[:, st.red_cols]
                S[n_r0:, n_r0:] = corner
            flat = buffer[oS:plan.size]
            flat[plan.pos1] -= correction[:, :, :n_x].ravel()
            flat[plan.pos2] -= correction[:, :n_x, n_x:].ravel()
            flat[plan.pos3] -= correction[:, n_x:, n_x:].sum(axis=0).ravel()
            reduced: _Reduced = _ReducedDense(S)
        else:
            parts = [values[plan.src_S]]
            if k:
                assert border_columns is not None and border_rows is not None and corner is not None
                parts += [border_columns[st.red_rows].ravel(), border_rows[:, st.red_cols].ravel(), corner.ravel()]
            parts += [-correction[:, :, :n_x][plan.mask1], -correction[:, :n_x, n_x:][plan.mask2],
                      -np.broadcast_to(correction[:, n_x:, n_x:].sum(axis=0), plan.mask3.shape)[plan.mask3]]
            # (numpy's stub types a weighted bincount as integer; it is float64)
            data = cast(FloatArray, np.bincount(plan.slots, weights=np.concatenate(parts), minlength=plan.nnz))
            reduced = _ReducedSuperLU(plan, data, self.permc_spec)
        return CondensedFactorization(self, plan, blocks, X, Call, reduced)

    def _factorize_compiled(self, plan: _Plan, buffer: FloatArray, values: FloatArray, largest: float,
                            border_columns: Optional[FloatArray], border_rows: Optional[FloatArray],
                            corner: Optional[FloatArray]) -> CondensedFactorizationLike:
        """factorize() for a dense reduced system by the C condensation (one call after the gather)."""
        st, k = self.structure, plan.k
        N, n_x, m = st.N, st.n_x, st.m
        r, n_c, n_r, n_r0 = plan.r, plan.n_c, plan.n_r, st.n_r0
        oA, oB, oC, oS = plan.offsets
        A = buffer[oA:oB].reshape(N, m, m)
        X = buffer[oB:oC].reshape(N, m, r)  # Bloc, then A^-1 Bloc
        Call = buffer[oC:oS].reshape(N, n_c, m)
        S = buffer[oS:plan.size].reshape((n_r, n_r), order="F")
        if k:
            assert border_columns is not None and border_rows is not None and corner is not None
            X[:, :, r - k:] = border_columns[st.local_rows]
            Call[:, n_c - k:, :] = np.swapaxes(border_rows[:, st.q_cols], 0, 1)
            S[:n_r0, n_r0:] = border_columns[st.red_rows]
            S[n_r0:, :n_r0] = border_rows[:, st.red_cols]
            S[n_r0:, n_r0:] = corner
        lib = self.library
        assert lib is not None
        integers = np.empty(N * m + n_r, dtype=np.int32)  # the stage pivots, then the reduced ones
        piv, pivots = integers[:N * m].reshape(N, m), integers[N * m:]
        base, ints = buffer.ctypes.data, integers.ctypes.data  # (the arrays are views of these two)
        pos1, pos2, pos3, _ = plan.addresses
        info = lib.factor(N, m, r, n_c, n_x, n_r, base + 8 * oA, ints, base + 8 * oB, base + 8 * oC, base + 8 * oS,
                          pos1, pos2, pos3, ints + 4 * N * m, lib.getrf, base + 8 * plan.size)
        smallest = float(buffer[plan.size])
        # as in the band path: a stage pivot below 1/BLOCK_CONDITION_LIMIT of the largest entry
        if info == -1 or not smallest * BLOCK_CONDITION_LIMIT > largest:
            return self._fallback(values, border_columns, border_rows, corner, k)
        if info > 0:
            raise SingularMatrixError(f"reduced matrix is exactly singular (zero pivot {info})")
        if info < 0:  # pragma: no cover - argument error or no memory
            raise ValueError(f"C condensation failed (info {info})")
        factorization = CondensedFactorization(self, plan, _CBlocks(lib, A, piv), X, Call, _ReducedDense(S, factored=pivots))
        # the fixed arguments of the C solve (condense_solve's sizes before p, its factors after)
        factorization.c_arguments = ((N, m, r, n_c, n_x, n_r),
                                     (base + 8 * oA, ints, base + 8 * oB, base + 8 * oC, base + 8 * oS, ints + 4 * N * m,
                                      lib.getrs, st.top, plan.addresses[3], plan.n_d))
        return factorization

    # ------------------------------------------------------------------ fallback
    def _fallback(self, values: FloatArray, border_columns: Optional[FloatArray], border_rows: Optional[FloatArray],
                  corner: Optional[FloatArray], k: int) -> SuperLUFactorization:
        """SuperLU on the full matrix (a stage block is singular or ill-conditioned)."""
        rows, colind = self.structure.pattern
        if k == 0:
            matrix = sparse.csc_matrix((values, rows, colind), shape=(self.n, self.n))
            return SuperLUFactorization(superlu_factorize(matrix, self.permc_spec), self.n)
        assert border_columns is not None and border_rows is not None and corner is not None  # (k > 0)
        if k not in self._assemblers:
            self._assemblers[k] = BorderedAssembler(self.n, rows, colind, k)
        lu = self._assemblers[k].factorize(values, border_columns, border_rows, corner, self.permc_spec)
        return SuperLUFactorization(lu, self.n + k)


def condensed_solver(bvp: CompiledBVP) -> Optional[CondensedSolver]:
    """The :class:`CondensedSolver` of a compiled BVP (built once by the BVP; None: use SuperLU)."""
    return bvp.condensed_solver
