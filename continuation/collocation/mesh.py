"""Meshes on the normalised coordinate t in [0, 1]: uniform meshes and equidistribution.

A mesh is an increasing array of N + 1 nodes from 0 to 1.  Its node positions are numeric
inputs of the compiled CasADi functions, so a mesh with the same number of intervals can be
moved (graded, adapted) without rebuilding anything.
"""
from __future__ import annotations

from typing import Callable, Tuple, Union

import numpy as np

from .._typing import ArrayLike, FloatArray

__all__ = ["uniform_mesh", "equidistribute", "check_mesh"]

#: a mesh density: a function of t, or its values (t, M) at increasing sample points
Density = Union[Callable[[FloatArray], ArrayLike], Tuple[ArrayLike, ArrayLike]]


def uniform_mesh(intervals: int) -> FloatArray:
    """N + 1 equally spaced nodes on [0, 1]."""
    return np.linspace(0.0, 1.0, int(intervals) + 1)


def equidistribute(density: Density, intervals: int, samples: int = 4001) -> FloatArray:
    """Nodes that equidistribute a positive ``density(t)`` on [0, 1] (N + 1 nodes).

    Parameters
    ----------
    density : callable or (t, values) tuple
        Mesh density; the interval lengths are inversely proportional to it.
    intervals : int
        Number of intervals N.
    """
    if callable(density):
        t = np.linspace(0.0, 1.0, samples)
        m = np.asarray(density(t), dtype=float)
    else:
        t, m = (np.asarray(a, dtype=float) for a in density)
    if np.any(~np.isfinite(m)) or np.any(m <= 0):
        raise ValueError("mesh density must be finite and positive")
    cumulative = np.concatenate([[0.0], np.cumsum(0.5 * (m[1:] + m[:-1]) * np.diff(t))])
    targets = np.linspace(0.0, cumulative[-1], int(intervals) + 1)
    nodes = np.interp(targets, cumulative, t)
    nodes[0], nodes[-1] = 0.0, 1.0
    return nodes


def check_mesh(nodes: ArrayLike, intervals: int) -> FloatArray:
    """Validate N + 1 strictly increasing nodes from 0 to 1; returns them as floats."""
    nodes = np.asarray(nodes, dtype=float)
    if nodes.shape != (intervals + 1,):
        raise ValueError(f"mesh must have intervals + 1 = {intervals + 1} nodes, got shape {nodes.shape}")
    if abs(nodes[0]) > 1e-14 or abs(nodes[-1] - 1.0) > 1e-14 or np.any(np.diff(nodes) <= 0):
        raise ValueError("mesh nodes must increase strictly from 0 to 1")
    return nodes
