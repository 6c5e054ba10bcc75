"""Sparse linear algebra: LU factorisation, determinant signs and bordered matrices.

The continuation engine factorises *bordered* matrices

    [[J, C],
     [R, D]]

where ``J`` is the sparse n x n Jacobian F_u with a sparsity pattern fixed per problem and
``C`` (n x k), ``R`` (k x n), ``D`` (k x k) are dense borders (k = 1 or 2).
:class:`BorderedAssembler` precomputes the CSC index arrays of that pattern once, so that
assembling a bordered matrix is a handful of vectorised copies.  Before the LU the dense
rows are scaled by powers of two (:func:`border_row_scales`) so that SuperLU's partial
pivoting does not select them early (which would fill the factors densely); solves are
refined once and checked by their backward error, with an unscaled refactorisation as a
fallback (:class:`BorderedLU`).

The factorisation protocol
--------------------------
A problem may supply its own structured solver (``Problem(linear_solver=...)``, e.g. the
static condensation of collocation Jacobians).  It is a :class:`LinearSolver`: a callable

    linear_solver(jacobian_values, border_columns, border_rows, corner) -> Factorization

(borders all ``None`` for J alone) returning a :class:`Factorization` (``solve(rhs)``,
``determinant_sign()``, optionally ``solve_transposed(rhs)``: a
:class:`TransposableFactorization`).  :class:`CustomFactorization` adapts it to the
interface the engine uses internally, :class:`EngineFactorization`
(``solve(rhs, transpose=False)``, ``determinant_sign()``), with SuperLU as the fallback for
transposed solves.  Singular matrices raise :class:`SingularMatrixError`.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Any, Callable, Dict, Optional, Protocol, cast, runtime_checkable

import numpy as np

from ._lazy import lazy_module
from ._typing import ArrayLike, FloatArray, IntArray
from .errors import InvalidInputError, SingularMatrixError

if TYPE_CHECKING:
    import scipy.sparse as sparse
    import scipy.sparse.linalg as sparse_linalg
else:
    sparse = lazy_module("scipy.sparse")
    sparse_linalg = lazy_module("scipy.sparse.linalg")

__all__ = [
    "SingularMatrixError",
    "Factorization",
    "TransposableFactorization",
    "LinearSolver",
    "EngineFactorization",
    "BorderedAssembler",
    "BorderedLU",
    "border_row_scales",
    "superlu_factorize",
    "superlu_solve",
    "factorize",
    "solve",
    "permutation_parity",
    "lu_determinant_sign",
    "PlainLU",
    "CustomFactorization",
    "jacobian_product",
]

#: SuperLU factors (``scipy.sparse.linalg.SuperLU``; scipy is untyped)
SuperLU = Any


@runtime_checkable
class Factorization(Protocol):
    """What a :class:`LinearSolver` returns: the factors of a (bordered) matrix M.

    ``solve(rhs)`` returns x with M x = rhs (rhs and x of length n + k);
    ``determinant_sign()`` returns the sign (+1, -1, or 0) of det M.  Both may raise
    :class:`SingularMatrixError` (or :class:`numpy.linalg.LinAlgError`).
    """

    def solve(self, rhs: FloatArray) -> FloatArray: ...

    def determinant_sign(self) -> int: ...


@runtime_checkable
class TransposableFactorization(Factorization, Protocol):
    """A :class:`Factorization` that also solves M^T x = rhs (used to locate folds).

    Without ``solve_transposed`` the engine refactorises M with SuperLU for transposed solves.
    """

    def solve_transposed(self, rhs: FloatArray) -> FloatArray: ...


class LinearSolver(Protocol):
    """A structured factorisation of J_u and of the engine's bordered matrices.

    Called as ``linear_solver(jacobian_values, border_columns, border_rows, corner)`` with the
    nonzeros of J_u in the order of :attr:`continuation.Problem.jacobian_pattern` and dense
    borders of shapes (n, k), (k, n), (k, k) (all ``None`` for J_u alone, k = 0).  Returns a
    :class:`Factorization` of ``[[J_u, C], [R, D]]``; raises :class:`SingularMatrixError` for
    a singular matrix.
    """

    def __call__(self, jacobian_values: FloatArray, border_columns: Optional[FloatArray],
                 border_rows: Optional[FloatArray], corner: Optional[FloatArray]) -> Factorization: ...


class EngineFactorization(Protocol):
    """The factorisations the engine works with (:meth:`continuation.Problem.factorize`).

    ``solve(rhs, transpose=False)`` solves M x = rhs (or M^T x = rhs) and raises
    :class:`SingularMatrixError` for non-finite results; ``determinant_sign()`` is sign det M.
    """

    def solve(self, rhs: FloatArray, transpose: bool = False) -> FloatArray: ...

    def determinant_sign(self) -> int: ...


def superlu_factorize(matrix: sparse.csc_matrix, permc_spec: str = "COLAMD") -> SuperLU:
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
    if not np.isfinite(matrix.data).all():
        raise SingularMatrixError("matrix has non-finite entries")
    try:
        return sparse_linalg.splu(matrix, permc_spec=permc_spec)
    except RuntimeError as error:  # "Factor is exactly singular"
        raise SingularMatrixError(str(error)) from error


def superlu_solve(lu: SuperLU, rhs: ArrayLike, transpose: bool = False) -> FloatArray:
    """Solve with SuperLU factors (``A x = rhs`` or ``A^T x = rhs``); non-finite results raise.

    Raises
    ------
    SingularMatrixError
        If the solution is not finite (numerically singular matrix).
    """
    solution: FloatArray = lu.solve(np.ascontiguousarray(rhs, dtype=float), trans="T" if transpose else "N")
    if not np.isfinite(solution).all():
        raise SingularMatrixError("linear solve produced non-finite values")
    return solution


#: short names used inside the engine (and by earlier callers)
factorize = superlu_factorize
solve = superlu_solve


def permutation_parity(permutation: ArrayLike) -> int:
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


def lu_determinant_sign(lu: SuperLU) -> int:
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


def border_row_scales(j_values: FloatArray, row_border: FloatArray, n: int) -> FloatArray:
    """Powers of two (<= 1) by which the dense border rows are scaled before the LU.

    With partial pivoting SuperLU would otherwise pick a dense border row as pivot early (its
    entries accumulate during the elimination), creating O(n^2) fill-in.  Scaling row i by
    ``2**floor(log2(1e-3 max|J| / (n max|R_i|)))`` keeps it out of the pivot choice unless
    the J block is (nearly) singular.  Powers of two make the scaling exact.
    """
    j_max = float(np.max(np.abs(j_values))) if j_values.size else 0.0
    r_max = np.max(np.abs(row_border), axis=1) if row_border.size else np.zeros(row_border.shape[0])
    scales = np.ones(row_border.shape[0])
    if not (np.isfinite(j_max) and j_max > 0.0):
        return scales
    usable = (r_max > 0.0) & np.isfinite(r_max)
    ratio = 1e-3 * j_max / (max(n, 1) * r_max[usable])
    scales[usable] = np.minimum(1.0, 2.0 ** np.floor(np.log2(ratio)))
    return scales


class BorderedLU:
    """Solver for a bordered matrix M, factorised with scaled border rows (Ms = S M).

    When rows were scaled, every solve is followed by one step of iterative refinement on
    the unscaled system and a backward-error check.  Scaling a border row can ruin the
    pivoting when the J block is itself nearly singular (the border row is then essential);
    if the backward error exceeds ``backward_tol`` the matrix is refactorised without
    scaling (stable partial pivoting, possibly more fill) and the solve is repeated.

    Parameters
    ----------
    scaled_matrix : scipy.sparse.csc_matrix
        ``S M`` (border rows already multiplied by ``row_scales``).
    row_scales : array (k,)
        Scales of the k border rows (powers of two).
    n : int
        Size of the J block.
    permc_spec : str
    backward_tol : float
    """

    def __init__(self, scaled_matrix: sparse.csc_matrix, row_scales: FloatArray, n: int,
                 permc_spec: str = "COLAMD", backward_tol: float = 1e-11):
        self.matrix = scaled_matrix
        self.permc_spec = permc_spec
        self.backward_tol = backward_tol
        self.scales: FloatArray = np.concatenate([np.ones(n), row_scales])
        self.rescaled = bool(np.any(row_scales != 1.0))
        self.lu: SuperLU = factorize(scaled_matrix, permc_spec)
        self._norms: Dict[bool, float] = {}

    def _unscaled_product(self, x: FloatArray, transpose: bool) -> FloatArray:
        if transpose:  # M^T x = Ms^T S^-1 x
            product: FloatArray = self.matrix.T @ (x / self.scales)
            return product
        scaled: FloatArray = (self.matrix @ x) / self.scales
        return scaled

    def _unscaled_norm(self, transpose: bool) -> float:
        """Infinity norm of M (or M^T), from the CSC data without forming M."""
        if transpose not in self._norms:
            magnitude = np.abs(self.matrix.data) / self.scales[self.matrix.indices]
            if transpose:  # column sums of |M|
                sums = np.add.reduceat(magnitude, self.matrix.indptr[:-1]) if magnitude.size else magnitude
            else:
                sums = np.bincount(self.matrix.indices, weights=magnitude, minlength=self.matrix.shape[0])
            self._norms[transpose] = float(np.max(sums)) if sums.size else 0.0
        return self._norms[transpose]

    def _solve_once(self, rhs: FloatArray, transpose: bool) -> FloatArray:
        if transpose:  # M^T = Ms^T S^-1
            return self.scales * solve(self.lu, rhs, transpose=True)
        return solve(self.lu, self.scales * rhs)

    def solve(self, rhs: ArrayLike, transpose: bool = False) -> FloatArray:
        """``M x = rhs`` (or ``M^T x = rhs``).

        Raises
        ------
        SingularMatrixError
            If the solution is not finite.
        """
        rhs = np.asarray(rhs, dtype=float)
        solution = self._solve_once(rhs, transpose)
        if not self.rescaled:
            return solution
        solution = solution + self._solve_once(rhs - self._unscaled_product(solution, transpose), transpose)
        residual = rhs - self._unscaled_product(solution, transpose)
        denominator = (self._unscaled_norm(transpose) * float(np.max(np.abs(solution)))
                       + float(np.max(np.abs(rhs))))
        if denominator > 0 and float(np.max(np.abs(residual))) > self.backward_tol * denominator:
            unscaled = self.matrix.copy()
            unscaled.data = unscaled.data / self.scales[unscaled.indices]
            self.matrix, self.lu = unscaled, factorize(unscaled, self.permc_spec)
            self.scales = np.ones_like(self.scales)
            self.rescaled = False
            return self._solve_once(rhs, transpose)
        return solution

    def determinant_sign(self) -> int:
        """sign det M (positive row scales do not change it)."""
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

    def __init__(self, n: int, rows: ArrayLike, colind: ArrayLike, k: int):
        rows = np.asarray(rows, dtype=np.int32)
        colind = np.asarray(colind, dtype=np.int64)
        self.n, self.k = int(n), int(k)
        size = self.n + self.k
        counts = np.diff(colind)
        nnz = rows.size
        column_sizes = np.concatenate([counts + self.k, np.full(self.k, size, dtype=np.int64)])
        self.indptr: IntArray = np.concatenate([[0], np.cumsum(column_sizes)]).astype(np.int32)
        column_of_entry = np.repeat(np.arange(self.n), counts)
        #: positions of the nonzeros of J in the bordered data array
        self.j_positions: IntArray = self.indptr[column_of_entry] + (np.arange(nnz) - colind[column_of_entry])
        #: positions of the border rows (k x n) in the bordered data array
        self.r_positions: IntArray = (self.indptr[:self.n] + counts)[None, :] + np.arange(self.k)[:, None]
        self.c_start = int(self.indptr[self.n])
        indices = np.empty(self.indptr[-1], dtype=np.int32)
        indices[self.j_positions] = rows
        indices[self.r_positions] = (self.n + np.arange(self.k))[:, None]
        indices[self.c_start:] = np.tile(np.arange(size, dtype=np.int32), self.k)
        self.indices: IntArray = indices
        self.shape = (size, size)

    def assemble(self, j_values: FloatArray, column_border: Optional[ArrayLike] = None,
                 row_border: Optional[ArrayLike] = None, corner: Optional[ArrayLike] = None) -> sparse.csc_matrix:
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
            if column_border is None or row_border is None or corner is None:
                raise InvalidInputError(f"BorderedAssembler.assemble: the borders are required for k={self.k}")
            n, k = self.n, self.k
            data[self.r_positions] = np.reshape(row_border, (k, n))
            block = np.empty((n + k, k))
            block[:n] = np.reshape(column_border, (n, k))
            block[n:] = np.reshape(corner, (k, k))
            data[self.c_start:] = block.ravel(order="F")
        return sparse.csc_matrix((data, self.indices, self.indptr), shape=self.shape)

    def factorize(self, j_values: FloatArray, column_border: ArrayLike, row_border: ArrayLike,
                  corner: ArrayLike, permc_spec: str = "COLAMD") -> BorderedLU:
        """Assemble with scaled border rows and factorise.

        Raises
        ------
        SingularMatrixError
        """
        n, k = self.n, self.k
        rows = np.reshape(np.asarray(row_border, dtype=float), (k, n))
        block = np.reshape(np.asarray(corner, dtype=float), (k, k))
        scales = border_row_scales(j_values, rows, n)
        matrix = self.assemble(j_values, column_border, scales[:, None] * rows, scales[:, None] * block)
        return BorderedLU(matrix, scales, n, permc_spec)


class PlainLU:
    """SuperLU factors of J itself with the interface of :class:`BorderedLU`."""

    def __init__(self, matrix: sparse.csc_matrix, permc_spec: str = "COLAMD"):
        self.lu: SuperLU = factorize(matrix, permc_spec)

    def solve(self, rhs: ArrayLike, transpose: bool = False) -> FloatArray:
        return solve(self.lu, rhs, transpose)

    def determinant_sign(self) -> int:
        return lu_determinant_sign(self.lu)


class CustomFactorization:
    """Adapter of a :class:`Factorization` returned by a problem's ``linear_solver`` factory.

    The wrapped object provides ``solve(rhs)`` and ``determinant_sign()`` and optionally
    ``solve_transposed(rhs)``; without the latter, transposed solves refactorise the matrix
    with SuperLU (``fallback()`` returns such a factorisation).  Non-finite solutions and
    ``numpy.linalg.LinAlgError`` raise :class:`SingularMatrixError`.
    """

    def __init__(self, factorization: Factorization, fallback: Callable[[], EngineFactorization]):
        self.factorization = factorization
        self._fallback = fallback
        self._superlu: Optional[EngineFactorization] = None

    def solve(self, rhs: FloatArray, transpose: bool = False) -> FloatArray:
        try:
            if transpose:
                if hasattr(self.factorization, "solve_transposed"):
                    solution = self.factorization.solve_transposed(rhs)
                else:
                    if self._superlu is None:
                        self._superlu = self._fallback()
                    solution = self._superlu.solve(rhs, transpose=True)
            else:
                solution = self.factorization.solve(rhs)
        except np.linalg.LinAlgError as error:
            raise SingularMatrixError(str(error)) from error
        solution = np.asarray(solution, dtype=float)
        if not np.isfinite(solution).all():
            raise SingularMatrixError("linear solve produced non-finite values")
        return solution

    def determinant_sign(self) -> int:
        return int(self.factorization.determinant_sign())


def jacobian_product(rows: IntArray, columns: IntArray, values: FloatArray, vector: FloatArray,
                     n: int) -> FloatArray:
    """J v from the nonzeros of J (``rows``, ``columns``: coordinates of every nonzero)."""
    # (numpy's stub types a weighted bincount as integer; it is float64)
    return cast(FloatArray, np.bincount(rows, weights=values * vector[columns], minlength=n))
