"""Sparse linear algebra: LU factorisation, determinant signs and bordered matrices.

The continuation engine only ever factorises *bordered* matrices

    [[J, C],
     [R, D]]

where ``J`` is the sparse n x n Jacobian F_u with a sparsity pattern fixed per problem and
``C`` (n x k), ``R`` (k x n), ``D`` (k x k) are dense borders (k = 1 or 2).
:class:`BorderedAssembler` precomputes the CSC index arrays of that pattern once, so that
assembling a bordered matrix is a handful of vectorised copies.
"""
from __future__ import annotations

import numpy as np
import scipy.sparse as sparse
import scipy.sparse.linalg as sparse_linalg

__all__ = [
    "SingularMatrixError",
    "BorderedAssembler",
    "BorderedLU",
    "border_row_scales",
    "factorize",
    "solve",
    "permutation_parity",
    "lu_determinant_sign",
]


class SingularMatrixError(RuntimeError):
    """Raised by :func:`factorize` and :func:`solve` when a matrix is (numerically) singular."""


def factorize(matrix: sparse.csc_matrix, permc_spec: str = "COLAMD"):
    """Sparse LU factorisation with :func:`scipy.sparse.linalg.splu`.

    Parameters
    ----------
    matrix : scipy.sparse.csc_matrix
        Square matrix.
    permc_spec : str
        Column ordering passed to ``splu``.

    Returns
    -------
    scipy.sparse.linalg.SuperLU
        The factors.

    Raises
    ------
    SingularMatrixError
        If the matrix has non-finite entries or is exactly singular.
    """
    if not np.all(np.isfinite(matrix.data)):
        raise SingularMatrixError("matrix has non-finite entries")
    try:
        return sparse_linalg.splu(matrix, permc_spec=permc_spec)
    except RuntimeError as error:  # "Factor is exactly singular"
        raise SingularMatrixError(str(error)) from error


def solve(lu, rhs: np.ndarray, transpose: bool = False) -> np.ndarray:
    """Solve with LU factors (``A x = rhs`` or ``A^T x = rhs``); non-finite results raise.

    Raises
    ------
    SingularMatrixError
        If the solution is not finite (numerically singular matrix).
    """
    solution = lu.solve(np.ascontiguousarray(rhs, dtype=float), trans="T" if transpose else "N")
    if not np.all(np.isfinite(solution)):
        raise SingularMatrixError("linear solve produced non-finite values")
    return solution


def permutation_parity(permutation: np.ndarray) -> int:
    """Sign (+1 or -1) of a permutation given as an index array.

    The number of cycles is counted without a Python loop over the entries: pointer
    jumping propagates, in ceil(log2 n) vectorised rounds, the smallest index of each
    cycle to all its members; the parity is ``(-1) ** (n - number_of_cycles)``.
    """
    permutation = np.asarray(permutation, dtype=np.intp)
    size = permutation.size
    identity = np.arange(size)
    if size == 0 or np.array_equal(permutation, identity):
        return 1
    label = identity.copy()
    successor = permutation.copy()
    covered = 1
    while covered < size:
        label = np.minimum(label, label[successor])
        successor = successor[successor]
        covered *= 2
    n_cycles = int(np.count_nonzero(label == identity))
    return 1 if (size - n_cycles) % 2 == 0 else -1


def lu_determinant_sign(lu) -> int:
    """Sign of det(A) from SuperLU factors ``Pr A Pc = L U`` (L has a unit diagonal).

    Returns
    -------
    int
        +1, -1, or 0 if a pivot is exactly zero.
    """
    diagonal = lu.U.diagonal()
    if np.any(diagonal == 0.0):
        return 0
    negative = int(np.count_nonzero(diagonal < 0.0))
    sign = -1 if negative % 2 else 1
    return sign * permutation_parity(lu.perm_r) * permutation_parity(lu.perm_c)


def border_row_scales(j_values: np.ndarray, row_border: np.ndarray, n: int) -> np.ndarray:
    """Powers of two (<= 1) by which the dense border rows are scaled before the LU.

    With partial pivoting SuperLU would otherwise pick the dense row as pivot early (its
    entries accumulate during the elimination), creating O(n^2) fill-in.  Scaling row i by
    ``2**floor(log2(1e-3 max|J| / (n max|R_i|)))`` keeps it out of the pivot choice unless
    the J block is itself (nearly) singular.  Powers of two make the scaling exact.
    """
    j_max = float(np.max(np.abs(j_values))) if j_values.size else 1.0
    r_max = np.max(np.abs(row_border), axis=1)
    scales = np.ones(row_border.shape[0])
    usable = (r_max > 0.0) & np.isfinite(r_max) & (j_max > 0.0) & np.isfinite(j_max)
    ratio = 1e-3 * j_max / (max(n, 1) * r_max[usable])
    scales[usable] = np.minimum(1.0, 2.0 ** np.floor(np.log2(ratio)))
    return scales


class BorderedLU:
    """LU factors of a bordered matrix M whose border rows were scaled: S M = L U (permuted).

    Solves with M and M^T and gives sign det M (S > 0 does not change it).
    """

    def __init__(self, lu, row_scales: np.ndarray, n: int):
        self.lu = lu
        self.scales = np.concatenate([np.ones(n), row_scales])

    def solve(self, rhs: np.ndarray, transpose: bool = False) -> np.ndarray:
        """``M x = rhs`` (or ``M^T x = rhs``)."""
        if transpose:
            return self.scales * solve(self.lu, rhs, transpose=True)
        return solve(self.lu, self.scales * rhs)

    def determinant_sign(self) -> int:
        """sign det M."""
        return lu_determinant_sign(self.lu)


class BorderedAssembler:
    """Assemble ``[[J, C], [R, D]]`` in CSC form for a fixed sparsity pattern of ``J``.

    Parameters
    ----------
    n : int
        Size of the square block ``J``.
    rows, colind : array of int
        CSC pattern of ``J`` (row indices and column pointers, as CasADi stores it).
    k : int
        Number of border rows/columns (0 gives ``J`` itself).
    """

    def __init__(self, n: int, rows: np.ndarray, colind: np.ndarray, k: int):
        rows = np.asarray(rows, dtype=np.int32)
        colind = np.asarray(colind, dtype=np.int64)
        self.n, self.k = int(n), int(k)
        size = self.n + self.k
        counts = np.diff(colind)
        nnz = rows.size
        column_sizes = np.concatenate([counts + self.k, np.full(self.k, size, dtype=np.int64)])
        self.indptr = np.concatenate([[0], np.cumsum(column_sizes)]).astype(np.int32)
        column_of_entry = np.repeat(np.arange(self.n), counts)
        #: positions of the nonzeros of J in the bordered data array
        self.j_positions = self.indptr[column_of_entry] + (np.arange(nnz) - colind[column_of_entry])
        #: positions of the border rows (k x n) in the bordered data array
        self.r_positions = (self.indptr[:self.n] + counts)[None, :] + np.arange(self.k)[:, None]
        self.c_start = int(self.indptr[self.n])
        indices = np.empty(self.indptr[-1], dtype=np.int32)
        indices[self.j_positions] = rows
        indices[self.r_positions] = (self.n + np.arange(self.k))[:, None]
        indices[self.c_start:] = np.tile(np.arange(size, dtype=np.int32), self.k)
        self.indices = indices
        self.shape = (size, size)

    def assemble(self, j_values: np.ndarray, column_border=None, row_border=None,
                 corner=None) -> sparse.csc_matrix:
        """Return the bordered matrix.

        Parameters
        ----------
        j_values : array (nnz,)
            Nonzeros of ``J`` in CSC order.
        column_border : array (n, k) or (n,) when k = 1
        row_border : array (k, n) or (n,) when k = 1
        corner : array (k, k) or scalar when k = 1
        """
        data = np.empty(self.indptr[-1], dtype=float)
        data[self.j_positions] = j_values
        if self.k:
            n, k = self.n, self.k
            data[self.r_positions] = np.reshape(row_border, (k, n))
            block = np.empty((n + k, k))
            block[:n] = np.reshape(column_border, (n, k))
            block[n:] = np.reshape(corner, (k, k))
            data[self.c_start:] = block.ravel(order="F")
        return sparse.csc_matrix((data, self.indices, self.indptr), shape=self.shape)

    def factorize(self, j_values: np.ndarray, column_border, row_border, corner,
                  permc_spec: str = "COLAMD") -> BorderedLU:
        """Assemble with scaled border rows and factorise.

        Raises
        ------
        SingularMatrixError
        """
        n, k = self.n, self.k
        row_border = np.reshape(np.asarray(row_border, dtype=float), (k, n))
        corner = np.reshape(np.asarray(corner, dtype=float), (k, k))
        scales = border_row_scales(j_values, row_border, n)
        matrix = self.assemble(j_values, column_border, scales[:, None] * row_border, scales[:, None] * corner)
        return BorderedLU(factorize(matrix, permc_spec), scales, n)
