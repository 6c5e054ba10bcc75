"""Droploon meshes on t = s0 / L0 in [0, 1] (0: apex, 1: rim) and the discretisation settings.

Generic mesh tools (uniform meshes, equidistribution) live in :mod:`continuation.collocation.mesh`;
this module adds what the physics asks for: a grading towards the anisotropy boundary layer at
the rim and a cluster at the apex.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Union

import numpy as np

from continuation.collocation.mesh import check_mesh, equidistribute, uniform_mesh
from continuation.collocation.scheme import SCHEMES

__all__ = ["Discretisation", "uniform_mesh", "graded_mesh", "equidistribute", "rim_layer_width"]


def rim_layer_width(rho: float, length: float) -> float:
    """Width of the anisotropy boundary layer at the rim in normalised arclength t.

    The paper finds s0* <= Rn/2 (Eq. decaylength); the layer is resolved if the mesh is
    fine over a few s0*.  Returned as a fraction of L0.
    """
    return min(0.5, 0.5 * rho / length)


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
            object.__setattr__(self, "mesh", check_mesh(self.mesh, self.intervals))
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
