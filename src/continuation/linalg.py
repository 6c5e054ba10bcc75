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
