"""Orthogonal-collocation schemes: nodes, derivative, end-point and quadrature weights.

On an interval of unit length a state is the polynomial of degree ``d`` through the start
value (tau = 0) and the values at the ``d`` collocation points tau_1..tau_d (Gauss-Legendre
or Radau IIA).  The coefficients come from ``casadi.collocation_points`` and
``casadi.collocation_coeff``.  Gauss-Legendre collocation of degree d has order 2d at the
mesh points (superconvergence), Radau order 2d - 1; the stage values have order d + 1.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Tuple

import casadi as ca
import numpy as np

from .._typing import ArrayLike, FloatArray

__all__ = ["CollocationScheme", "SCHEMES"]

SCHEMES = ("legendre", "radau")


@dataclass(frozen=True)
class CollocationScheme:
    """Collocation on the unit interval.

    Attributes
    ----------
    degree : int
        Number of collocation points d (polynomial degree of the states), 1 <= d <= 9.
    kind : str
        ``'legendre'`` (Gauss-Legendre, order 2d) or ``'radau'`` (Radau IIA, order 2d - 1).
    """

    degree: int = 4
    kind: str = "legendre"
    tau: FloatArray = field(init=False, repr=False, compare=False)
    derivative: FloatArray = field(init=False, repr=False, compare=False)
    end: FloatArray = field(init=False, repr=False, compare=False)
    weights: FloatArray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not (isinstance(self.degree, (int, np.integer)) and 1 <= int(self.degree) <= 9):
            raise ValueError(f"collocation degree must be an integer in [1, 9], got {self.degree!r}")
        if self.kind not in SCHEMES:
            raise ValueError(f"collocation scheme must be one of {SCHEMES}, got {self.kind!r}")
        tau = np.array(ca.collocation_points(int(self.degree), self.kind), dtype=float)
        c, d, b = ca.collocation_coeff(list(tau))
        object.__setattr__(self, "tau", tau)
        # dPi/dt at tau_j = sum_l Z_l C[l, j] (unit interval); Z = [X_0, X_1..X_d]
        object.__setattr__(self, "derivative", np.array(c, dtype=float))
        object.__setattr__(self, "end", np.array(d, dtype=float).ravel())
        object.__setattr__(self, "weights", np.array(b, dtype=float).ravel())

    @property
    def order(self) -> int:
        """Nominal order of convergence of the mesh values and global unknowns."""
        return 2 * self.degree if self.kind == "legendre" else 2 * self.degree - 1

    @property
    def nodes(self) -> FloatArray:
        """Interpolation nodes [0, tau_1, ..., tau_d], shape (d + 1,)."""
        return np.concatenate([[0.0], self.tau])

    def interpolation_matrix(self, x: ArrayLike) -> FloatArray:
        """Lagrange basis on :attr:`nodes` evaluated at points ``x`` in [0, 1], shape (len(x), d + 1)."""
        return _lagrange_matrix(tuple(self.nodes), np.atleast_1d(np.asarray(x, dtype=float)))

    def stage_interpolation_matrix(self, x: ArrayLike) -> FloatArray:
        """Lagrange basis on the collocation points tau_1..tau_d (for algebraic unknowns), shape (len(x), d)."""
        return _lagrange_matrix(tuple(self.tau), np.atleast_1d(np.asarray(x, dtype=float)))


_LAGRANGE_CACHE: "dict[tuple[object, ...], FloatArray]" = {}


def _lagrange_matrix(nodes: Tuple[float, ...], x: FloatArray) -> FloatArray:
    """Lagrange basis matrix, cached by (nodes, x): the same evaluation points recur every step
    (profile grids, error-estimate meshes); the result is read-only."""
    key = (nodes, x.shape, x.tobytes())
    cached = _LAGRANGE_CACHE.get(key)
    if cached is None:
        if len(_LAGRANGE_CACHE) >= 512:
            _LAGRANGE_CACHE.clear()
        cached = _LAGRANGE_CACHE[key] = _lagrange_basis(nodes, x)
        cached.setflags(write=False)
    return cached


def _lagrange_basis(nodes: Tuple[float, ...], x: FloatArray) -> FloatArray:
    """l_j(x) = prod_{m != j} (x - x_m) / (x_j - x_m), shape (len(x), n): one broadcast and one
    product over m, in order (the factor m = j is 1: the same rounding as the product term by term)."""
    points = np.asarray(nodes)
    n = len(points)
    denominators = points[:, None] - points[None, :]
    diagonal = np.arange(n)
    denominators[diagonal, diagonal] = 1.0
    factors = (x[:, None, None] - points[None, None, :]) / denominators[None, :, :]  # (M, j, m)
    factors[:, diagonal, diagonal] = 1.0
    out: FloatArray = np.multiply.reduce(factors, axis=2)
    return out


@lru_cache(maxsize=None)
def scheme(degree: int, kind: str) -> CollocationScheme:
    """Cached :class:`CollocationScheme`."""
    return CollocationScheme(int(degree), kind)
