"""Meshes on the normalised undeformed arclength t = s0 / L0 in [0, 1] and the discretisation settings.

A mesh is an increasing array of N + 1 nodes from 0 (apex) to 1 (rim).  Its node positions
are *numeric inputs* of the compiled CasADi functions, so a mesh with the same number of
intervals can be moved (graded, adapted) without rebuilding anything.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Union

import numpy as np

from .scheme import SCHEMES

__all__ = ["Discretisation", "uniform_mesh", "graded_mesh", "equidistribute", "rim_layer_width"]


def uniform_mesh(intervals: int) -> np.ndarray:
    """N + 1 equally spaced nodes on [0, 1]."""
    return np.linspace(0.0, 1.0, int(intervals) + 1)


def rim_layer_width(rho: float, length: float) -> float:
    """Width of the anisotropy boundary layer at the rim in normalised arclength t.

    The paper finds s0* <= Rn/2 (Eq. decaylength); the layer is resolved if the mesh is
    fine over a few s0*.  Returned as a fraction of L0.
    """
    return min(0.5, 0.5 * rho / length)


def equidistribute(density, intervals: int, samples: int = 4001) -> np.ndarray:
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


def apex_density(t, fraction: float = 0.25, width: float = 0.005):
    """A density cluster at the apex holding ~``fraction`` of the intervals (relative to a unit background).

    The apex is a regular singular point of the shape equations where the node values
    converge at order 4 only (instead of 2d): a few geometrically small intervals there make
    the apex stress as accurate as the rest.  ``width`` is in units of t = s0/L0.
    """
    c = fraction / (1.0 - fraction) / np.log1p(1.0 / width)
    return c / (np.asarray(t) + width)


def graded_mesh(intervals: int, rho: float, length: float, rim_fraction: float = 0.55) -> np.ndarray:
    """Cached :func:`_graded_mesh` (a copy: callers may modify it)."""
    return _graded_mesh(int(intervals), float(rho), float(length), float(rim_fraction)).copy()


@lru_cache(maxsize=256)
def _graded_mesh(intervals: int, rho: float, length: float, rim_fraction: float) -> np.ndarray:
    """A mesh graded geometrically towards the rim (anisotropy boundary layer) and the apex.

    Density M(x) = 1 + c / (x + w) in the undeformed distance x = L0 - s0 from the rim, with
    w = rho / 4 (the layer scale; the paper's decay length is s0* <= rho/2): equidistributing M
    gives interval lengths growing geometrically away from the rim, as the adaptive meshes do.
    ``c`` is chosen so that a fraction ``rim_fraction`` of the intervals lies in the graded part.
    A small cluster at the apex is added (:func:`apex_density`).
    """
    w = 0.25 * rho
    c = rim_fraction / (1.0 - rim_fraction) * length / np.log1p(length / w)
    base = lambda t: 1.0 + c / ((1.0 - t) * length + w)
    total = 1.0 + c * np.log1p(length / w) / length  # mean of base over t in [0, 1]
    return equidistribute(lambda t: base(t) + total * apex_density(t), intervals, samples=20001)


MeshSpec = Union[str, np.ndarray]


@dataclass(frozen=True)
class Discretisation:
    """How the shape equations are discretised.

    Attributes
    ----------
    intervals : int
        Number of mesh intervals N (>= 2).
    degree : int
        Collocation degree d (points per interval).
    scheme : str
        ``'legendre'`` or ``'radau'``.
    mesh : str or array
        ``'graded'`` (refined at the rim, default), ``'uniform'``, or N + 1 nodes on [0, 1].
    """

    intervals: int = 16
    degree: int = 4
    scheme: str = "legendre"
    mesh: MeshSpec = "graded"

    def __post_init__(self):
        if not (isinstance(self.intervals, (int, np.integer)) and self.intervals >= 2):
            raise ValueError(f"intervals must be an integer >= 2, got {self.intervals!r}")
        if self.scheme not in SCHEMES:
            raise ValueError(f"scheme must be one of {SCHEMES}, got {self.scheme!r}")
        if not isinstance(self.mesh, str):
            nodes = np.asarray(self.mesh, dtype=float)
            if nodes.shape != (self.intervals + 1,):
                raise ValueError(f"mesh must have intervals + 1 = {self.intervals + 1} nodes, got shape {nodes.shape}")
            if abs(nodes[0]) > 1e-14 or abs(nodes[-1] - 1.0) > 1e-14 or np.any(np.diff(nodes) <= 0):
                raise ValueError("mesh nodes must increase strictly from 0 to 1")
            object.__setattr__(self, "mesh", nodes)
        elif self.mesh not in ("graded", "uniform"):
            raise ValueError(f"mesh must be 'graded', 'uniform' or an array of nodes, got {self.mesh!r}")

    def nodes(self, rho: float, length: float) -> np.ndarray:
        """Mesh nodes on [0, 1] for capillary ratio rho and meridian length L0."""
        if isinstance(self.mesh, np.ndarray):
            return self.mesh.copy()
        if self.mesh == "uniform":
            return uniform_mesh(self.intervals)
        return graded_mesh(self.intervals, rho, length)

    def with_mesh(self, nodes) -> "Discretisation":
        nodes = np.asarray(nodes, dtype=float)
        return Discretisation(len(nodes) - 1, self.degree, self.scheme, nodes)

    def attrs(self) -> dict:
        return {
            "intervals": int(self.intervals),
            "degree": int(self.degree),
            "scheme": self.scheme,
            "mesh": self.mesh if isinstance(self.mesh, str) else "explicit",
        }
