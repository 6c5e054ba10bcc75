"""Mesh adaptation by equidistribution of a de Boor error monitor (as in COLSYS / AUTO-07p).

On each interval the collocation polynomial of degree d has a constant d-th derivative; the
jumps of that derivative between neighbouring intervals estimate the (d+1)-th derivative
theta_i, and the local error of the stage values is ~ h_i^(d+1) theta_i.  A mesh with the same
number of intervals equidistributes the monitor M = theta^(1/(d+1)); the number of intervals is
then chosen by the caller (e.g. from an a posteriori error estimate).

The functions take a *discretised* object: anything with ``bvp`` (a
:class:`~continuation.collocation.CompiledBVP`) and ``nodes`` (its mesh), see
:class:`~continuation.collocation.protocols.Discretised`.
"""
from __future__ import annotations

from math import factorial
from typing import TYPE_CHECKING, Callable, Optional, Tuple

import numpy as np

from .._typing import FloatArray
from .mesh import equidistribute

if TYPE_CHECKING:
    from .protocols import Discretised

#: an additional mesh density as a function of t (evaluated at the interval midpoints)
ExtraDensity = Callable[[FloatArray], FloatArray]

__all__ = ["derivative_jumps", "monitor_density", "adapted_nodes"]


def _leading_weights(nodes: FloatArray) -> FloatArray:
    """d! / prod_{m != k} (tau_k - tau_m): the d-th derivative of the interpolant of values v is sum_k w_k v_k."""
    n = len(nodes)
    weights = np.empty(n)
    for k in range(n):  # d + 1 nodes, not mesh points
        weights[k] = 1.0 / np.prod([nodes[k] - nodes[m] for m in range(n) if m != k])
    return weights * factorial(n - 1)


def derivative_jumps(discretised: Discretised, w: FloatArray) -> FloatArray:
    """Estimate of |d^(d+1) x / dt^(d+1)| per interval (max over scaled states), shape (N,)."""
    lay, sch = discretised.bvp.layout, discretised.bvp.scheme
    z, _ = lay.states(w)  # (N, n_x, d + 1)
    h = np.diff(discretised.nodes)
    d = sch.degree
    scale = 1.0 + np.max(np.abs(z), axis=(0, 2))  # (n_x,)
    dth = np.einsum("k,ixk->ix", _leading_weights(sch.nodes), z) / h[:, None] ** d / scale  # (N, n_x)
    jump = np.abs(np.diff(dth, axis=0)) / (0.5 * (h[1:] + h[:-1]))[:, None]  # (N - 1, n_x)
    theta = np.zeros_like(dth)
    theta[:-1] = np.maximum(theta[:-1], jump)
    theta[1:] = np.maximum(theta[1:], jump)
    jumps: FloatArray = np.max(theta, axis=1)
    return jumps


def monitor_density(discretised: Discretised, w: FloatArray, floor_fraction: float = 0.05,
                    extra_density: Optional[ExtraDensity] = None) -> Tuple[FloatArray, FloatArray]:
    """Piecewise-constant equidistribution density (t, M) on the current mesh.

    ``floor_fraction`` keeps a uniform background (a fraction of the mean density) so that
    smooth regions are not starved of intervals.  ``extra_density(t)``, if given, is added
    with the weight of the mean density (e.g. a cluster at a regular singular point).
    """
    d = discretised.bvp.scheme.degree
    theta = derivative_jumps(discretised, w)
    density = theta ** (1.0 / (d + 1))
    h = np.diff(discretised.nodes)
    mean = float(np.sum(density * h))
    density = density + floor_fraction * max(mean, 1e-12)
    if extra_density is not None:
        mid = 0.5 * (discretised.nodes[1:] + discretised.nodes[:-1])
        density = density + max(mean, 1e-12) * extra_density(mid)
    # smooth: limit the ratio of neighbouring densities (avoids abrupt interval-size jumps)
    for _ in range(2):
        density = np.maximum(density, 0.5 * np.concatenate([density[1:], [0]]))
        density = np.maximum(density, 0.5 * np.concatenate([[0], density[:-1]]))
    # sample the piecewise-constant density at interval midpoints for equidistribute()
    t = np.repeat(discretised.nodes, 2)[1:-1]
    m = np.repeat(density, 2)
    return t, m


def adapted_nodes(discretised: Discretised, w: FloatArray, intervals: Optional[int] = None,
                  extra_density: Optional[ExtraDensity] = None) -> FloatArray:
    """Nodes that equidistribute the monitor of the solution ``w`` (same N unless ``intervals``)."""
    t, m = monitor_density(discretised, w, extra_density=extra_density)
    return equidistribute((t, m), intervals or discretised.bvp.intervals)
