"""Static condensation in C: the per-interval work of :mod:`continuation.collocation.condensation`.

Optional, like the generated kernels (:mod:`continuation.collocation.codegen`, the same switch
``DROPLOON_CODEGEN``, cache and safety): the C below is compiled once per machine and loaded
with :mod:`ctypes`; without a compiler, with the switch off or while the library is being built
in the background, the NumPy / LAPACK implementation is used and the results agree to rounding.
Whether the library is used is decided once per process (its first condensed factorisation), so
that one process never mixes the two.

What it does in one call per factorisation: the LU with partial pivoting of every stage block
A_i (the algorithm of LAPACK's ``dgetf2``, which ``dgbtrf`` applies to the block-diagonal band),
X_i = A_i^-1 B_i, the Schur complement's corrections C_i X_i scattered into the dense reduced
matrix S, and LAPACK's ``dgetrf`` of S (SciPy's, called through ``scipy.linalg.cython_lapack``);
in one call per solve: the stage solves, the elimination into the reduced right-hand side,
``dgetrs`` and the back-substitution.  The band LAPACK routines spend most of their time in
per-column BLAS calls on 20 x 20 blocks and the NumPy glue around them in dispatch; this is
what the C removes (docs/performance.md, "The condensation in C").
"""
from __future__ import annotations

import ctypes
import logging
from typing import Any, Dict, Optional

import numpy as np

from .._typing import FloatArray, IntArray

__all__ = ["library", "SOURCE"]

logger = logging.getLogger("continuation.codegen")

SOURCE = r"""
#include <math.h>
#include <stdlib.h>
#include <string.h>

typedef void (*getrf_t)(int *, int *, double *, int *, int *, int *);
typedef void (*getrs_t)(char *, int *, int *, double *, int *, int *, double *, int *, int *);

/* LU of a row-major m x m block in place with partial pivoting (dgetf2: the first largest
   |entry| of the column, row swap, the column scaled by the pivot's reciprocal, rank-one
   update).  piv[j]: the row swapped with row j.  Returns the smallest |pivot| (0: singular). */
static double block_lu(int m, double *a, int *piv) {
    double smallest = INFINITY;
    for (int j = 0; j < m; ++j) {
        int p = j;
        double big = fabs(a[j * m + j]);
        for (int i = j + 1; i < m; ++i) {
            double v = fabs(a[i * m + j]);
            if (v > big) { big = v; p = i; }
        }
        piv[j] = p;
        if (big < smallest) smallest = big;
        if (big == 0.0) continue;
        if (p != j)
            for (int c = 0; c < m; ++c) { double t = a[j * m + c]; a[j * m + c] = a[p * m + c]; a[p * m + c] = t; }
        double inverse = 1.0 / a[j * m + j];
        for (int i = j + 1; i < m; ++i) {
            double l = a[i * m + j] * inverse;
            a[i * m + j] = l;
            if (l != 0.0)
                for (int c = j + 1; c < m; ++c) a[i * m + c] -= l * a[j * m + c];
        }
    }
    return smallest;
}

/* b (m x p, row-major) <- A^-1 b with the factors of block_lu */
static void block_solve(int m, int p, const double *lu, const int *piv, double *b) {
    for (int j = 0; j < m; ++j)
        if (piv[j] != j)
            for (int c = 0; c < p; ++c) { double t = b[j * p + c]; b[j * p + c] = b[piv[j] * p + c]; b[piv[j] * p + c] = t; }
    for (int i = 1; i < m; ++i)
        for (int k = 0; k < i; ++k) {
            double l = lu[i * m + k];
            if (l != 0.0)
                for (int c = 0; c < p; ++c) b[i * p + c] -= l * b[k * p + c];
        }
    for (int i = m - 1; i >= 0; --i) {
        for (int k = i + 1; k < m; ++k) {
            double u = lu[i * m + k];
            if (u != 0.0)
                for (int c = 0; c < p; ++c) b[i * p + c] -= u * b[k * p + c];
        }
        double d = lu[i * m + i];
        for (int c = 0; c < p; ++c) b[i * p + c] /= d;
    }
}

/* b (m x p) <- A^-T b: U^T z = b, L^T y = z, then the swaps in reverse order */
static void block_solve_t(int m, int p, const double *lu, const int *piv, double *b) {
    for (int i = 0; i < m; ++i) {
        for (int k = 0; k < i; ++k) {
            double u = lu[k * m + i];
            if (u != 0.0)
                for (int c = 0; c < p; ++c) b[i * p + c] -= u * b[k * p + c];
        }
        double d = lu[i * m + i];
        for (int c = 0; c < p; ++c) b[i * p + c] /= d;
    }
    for (int i = m - 2; i >= 0; --i)
        for (int k = i + 1; k < m; ++k) {
            double l = lu[k * m + i];
            if (l != 0.0)
                for (int c = 0; c < p; ++c) b[i * p + c] -= l * b[k * p + c];
        }
    for (int j = m - 1; j >= 0; --j)
        if (piv[j] != j)
            for (int c = 0; c < p; ++c) { double t = b[j * p + c]; b[j * p + c] = b[piv[j] * p + c]; b[piv[j] * p + c] = t; }
}

/* The stage blocks A (N, m, m) factorised in place (piv (N, m)), X = A^-1 Bloc in place in
   X (N, m, r), the corrections C X (C: (N, nc, m)) subtracted from the column-major n_r x n_r
   reduced matrix S at pos1 ((N, nc, nx): columns of s_i), pos2 ((N, nx, r - nx): continuity
   rows, global and border columns) and, summed over the intervals, pos3 ((nc - nx, r - nx)),
   then S factorised by getrf (ipiv, 1-based).  smallest[0]: the smallest stage pivot.
   Returns 0, -1 for a zero stage pivot (nothing after it done), or getrf's info. */
int condense_factor(int N, int m, int r, int nc, int nx, int nr, double *A, int *piv, double *X,
                    const double *C, double *S, const long *pos1, const long *pos2, const long *pos3,
                    int *ipiv, void *getrf, double *smallest) {
    double least = INFINITY;
    int ng = r - nx;
    double *corr = (double *)malloc(sizeof(double) * (size_t)nc * (size_t)r);
    double *sums = (double *)calloc((size_t)(nc > nx ? nc - nx : 1) * (size_t)(ng > 0 ? ng : 1), sizeof(double));
    if (!corr || !sums) { free(corr); free(sums); return -2; }
    for (int i = 0; i < N; ++i) {
        double *a = A + (size_t)i * m * m, *x = X + (size_t)i * m * r;
        const double *c = C + (size_t)i * nc * m;
        double s = block_lu(m, a, piv + (size_t)i * m);
        if (s < least) least = s;
        if (s == 0.0) { smallest[0] = 0.0; free(corr); free(sums); return -1; }
        block_solve(m, r, a, piv + (size_t)i * m, x);
        for (int row = 0; row < nc; ++row)
            for (int col = 0; col < r; ++col) {
                double t = 0.0;
                for (int k = 0; k < m; ++k) t += c[row * m + k] * x[k * r + col];
                corr[row * r + col] = t;
            }
        for (int row = 0; row < nc; ++row)
            for (int col = 0; col < nx; ++col) S[pos1[((size_t)i * nc + row) * nx + col]] -= corr[row * r + col];
        for (int row = 0; row < nx; ++row)
            for (int col = nx; col < r; ++col) S[pos2[((size_t)i * nx + row) * ng + col - nx]] -= corr[row * r + col];
        for (int row = nx; row < nc; ++row)
            for (int col = nx; col < r; ++col) sums[(row - nx) * ng + col - nx] += corr[row * r + col];
    }
    for (int row = nx; row < nc; ++row)
        for (int col = nx; col < r; ++col) S[pos3[(row - nx) * ng + col - nx]] -= sums[(row - nx) * ng + col - nx];
    free(corr);
    free(sums);
    smallest[0] = least;
    int info = 0;
    ((getrf_t)getrf)(&nr, &nr, S, &nr, ipiv, &info);
    return info;
}

/* x = M^-1 b for the factors of condense_factor: b1 (N, m, p) the local rows (overwritten by
   x1), b2 (n_r, p) row-major the reduced rows (overwritten by x2); top: the left boundary rows
   before the continuity rows of the reduced system; dense (nd): the reduced positions of the
   dense coupled rows.  Returns getrs's info. */
int condense_solve(int N, int m, int r, int nc, int nx, int nr, int p, const double *A, const int *piv,
                   const double *X, const double *C, double *S, int *ipiv, void *getrs, int top,
                   const long *dense, int nd, double *b1, double *b2) {
    int ng = r - nx;
    double *t = (double *)malloc(sizeof(double) * (size_t)nc * (size_t)p);
    double *work = (double *)malloc(sizeof(double) * (size_t)nr * (size_t)p);
    if (!t || !work) { free(t); free(work); return -2; }
    for (int i = 0; i < N; ++i) {
        double *y = b1 + (size_t)i * m * p;
        const double *c = C + (size_t)i * nc * m;
        block_solve(m, p, A + (size_t)i * m * m, piv + (size_t)i * m, y);
        for (int row = 0; row < nc; ++row)
            for (int col = 0; col < p; ++col) {
                double s = 0.0;
                for (int k = 0; k < m; ++k) s += c[row * m + k] * y[k * p + col];
                t[row * p + col] = s;
            }
        for (int row = 0; row < nx; ++row)
            for (int col = 0; col < p; ++col) b2[((size_t)top + (size_t)i * nx + row) * p + col] -= t[row * p + col];
        for (int d = 0; d < nd; ++d)
            for (int col = 0; col < p; ++col) b2[(size_t)dense[d] * p + col] -= t[(nx + d) * p + col];
    }
    for (int row = 0; row < nr; ++row)  /* column-major for getrs */
        for (int col = 0; col < p; ++col) work[(size_t)col * nr + row] = b2[(size_t)row * p + col];
    int info = 0;
    char trans = 'N';
    ((getrs_t)getrs)(&trans, &nr, &p, S, &nr, ipiv, work, &nr, &info);
    for (int row = 0; row < nr; ++row)
        for (int col = 0; col < p; ++col) b2[(size_t)row * p + col] = work[(size_t)col * nr + row];
    const double *g = b2 + (size_t)(N + 1) * nx * p;  /* x2 of the globals and borders */
    for (int i = 0; i < N; ++i) {
        double *y = b1 + (size_t)i * m * p;
        const double *x = X + (size_t)i * m * r;
        const double *s = b2 + (size_t)i * nx * p;
        for (int row = 0; row < m; ++row)
            for (int col = 0; col < p; ++col) {
                double v = 0.0;
                for (int k = 0; k < nx; ++k) v += x[row * r + k] * s[k * p + col];
                for (int k = 0; k < ng; ++k) v += x[row * r + nx + k] * g[k * p + col];
                y[row * p + col] -= v;
            }
    }
    free(t);
    free(work);
    return info;
}

/* b (N, m, p) <- A^-1 b (transpose = 0) or A^-T b (transpose = 1), block by block */
void blocks_solve(int N, int m, int p, const double *A, const int *piv, double *b, int transpose) {
    for (int i = 0; i < N; ++i) {
        if (transpose) block_solve_t(m, p, A + (size_t)i * m * m, piv + (size_t)i * m, b + (size_t)i * m * p);
        else block_solve(m, p, A + (size_t)i * m * m, piv + (size_t)i * m, b + (size_t)i * m * p);
    }
}
"""

_INT, _PTR, _LONG = ctypes.c_int, ctypes.c_void_p, ctypes.c_long


def _lapack_pointer(name: str) -> int:
    """Address of SciPy's LAPACK routine ``name`` (its Cython export, a C function)."""
    import scipy.linalg.cython_lapack as cython_lapack

    capsule = cython_lapack.__pyx_capi__[name]
    get_name = ctypes.pythonapi.PyCapsule_GetName
    get_name.restype, get_name.argtypes = ctypes.c_char_p, [ctypes.py_object]
    get_pointer = ctypes.pythonapi.PyCapsule_GetPointer
    get_pointer.restype, get_pointer.argtypes = ctypes.c_void_p, [ctypes.py_object, ctypes.c_char_p]
    address = get_pointer(capsule, get_name(capsule))
    if not address:
        raise OSError(f"no address for LAPACK {name}")
    return int(address)


class Library:
    """The loaded C condensation with the addresses of SciPy's dgetrf / dgetrs."""

    def __init__(self, cdll: Any) -> None:
        self.cdll = cdll
        self.factor = cdll.condense_factor
        self.factor.restype = _INT
        self.factor.argtypes = [_INT] * 6 + [_PTR] * 9 + [_PTR, _PTR]
        self.solve = cdll.condense_solve
        self.solve.restype = _INT
        self.solve.argtypes = [_INT] * 7 + [_PTR] * 7 + [_INT, _PTR, _INT, _PTR, _PTR]
        self.blocks = cdll.blocks_solve
        self.blocks.restype = None
        self.blocks.argtypes = [_INT] * 3 + [_PTR] * 3 + [_INT]
        self.getrf, self.getrs = _lapack_pointer("dgetrf"), _lapack_pointer("dgetrs")

    def blocks_solve(self, lu: FloatArray, piv: IntArray, rhs: FloatArray, transpose: bool) -> FloatArray:
        """A^-1 rhs or A^-T rhs for rhs (N m, p) (a new array)."""
        N, m = piv.shape
        out = np.array(rhs, dtype=float, order="C")
        p = out.shape[1] if out.ndim == 2 else 1
        self.blocks(N, m, p, lu.ctypes.data, piv.ctypes.data, out.ctypes.data, int(transpose))
        return out


def _check(lib: Library) -> Optional[str]:
    """None if the library solves random block systems as NumPy does (to 1e-12), else why not."""
    rng = np.random.default_rng(20261223)
    N, m, p = 3, 5, 2
    blocks = rng.standard_normal((N, m, m)) + 4.0 * np.eye(m)
    rhs = rng.standard_normal((N, m, p))
    lu, piv = blocks.copy(), np.zeros((N, m), dtype=np.int32)
    # factor the blocks alone: a 1 x 1 reduced system with no coupling (r = nx = 1, nc = 1)
    X = np.zeros((N, m, 1))
    C = np.zeros((N, 1, m))
    S = np.ones((1, 1), order="F")
    pos = np.zeros(N, dtype=np.int64)
    ipiv = np.zeros(1, dtype=np.int32)
    smallest = np.zeros(1)
    info = lib.factor(N, m, 1, 1, 1, 1, lu.ctypes.data, piv.ctypes.data, X.ctypes.data, C.ctypes.data,
                      S.ctypes.data, pos.ctypes.data, pos.ctypes.data, pos.ctypes.data, ipiv.ctypes.data,
                      lib.getrf, smallest.ctypes.data)
    if info != 0:
        return f"factorisation info {info}"
    for transpose in (False, True):
        got = lib.blocks_solve(lu, piv, rhs.reshape(N * m, p), transpose).reshape(N, m, p)
        want = np.linalg.solve(np.swapaxes(blocks, 1, 2) if transpose else blocks, rhs)
        if not np.allclose(got, want, rtol=1e-12, atol=1e-12):
            return f"block solves differ from NumPy's by {float(np.max(np.abs(got - want))):.2e}"
    return None


_STATE: Dict[str, Optional["Library"]] = {}


def library() -> Optional[Library]:
    """The C condensation, or None (decided at the first call of the process; see the module)."""
    if "library" not in _STATE:
        _STATE["library"] = _load()
    lib: Optional[Library] = _STATE["library"]
    return lib


def _load() -> Optional[Library]:
    from .codegen import source_library

    try:
        path = source_library("condense", SOURCE)
        if path is None:
            return None
        lib = Library(ctypes.CDLL(str(path)))
        problem = _check(lib)
        if problem is not None:
            logger.warning("the C condensation %s %s; NumPy's is used", path, problem)
            return None
        return lib
    except Exception as error:  # never required
        logger.info("the C condensation is not used (%s: %s)", type(error).__name__, error)
        return None
