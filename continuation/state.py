"""The internal state of one converged point, with what event detection needs."""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ._typing import FloatArray
from .problem import Linearization

__all__ = ["PointState"]


@dataclass
class PointState:
    """A converged point of the branch as seen by the engine (not stored in results).

    Attributes
    ----------
    u, p : array (n,), float
    tangent : array (n + 1,)
        Unit tangent in the arclength metric, oriented along the branch.
    det_sign_augmented : int
        sign det [[F_u, F_p], [(W t)^T]].
    linearization : Linearization
        F, J_u, F_p at the point.
    scalar_values, scalar_gradients : arrays (k,), (k, n + 1)
        Differentiable monitors and events (order ``Problem.scalar_names``) and their
        gradients with respect to x = (u, p).
    newton_iterations : int
    residual_norm : float
    """

    u: FloatArray
    p: float
    tangent: FloatArray
    det_sign_augmented: int
    linearization: Linearization
    scalar_values: FloatArray
    scalar_gradients: FloatArray
    newton_iterations: int
    residual_norm: float

    @property
    def x(self) -> FloatArray:
        """(u, p) as one vector."""
        return np.append(self.u, self.p)

    @property
    def det_sign_jacobian(self) -> int:
        """sign det F_u = det_sign_augmented * sign(t_p)."""
        return int(self.det_sign_augmented * np.sign(self.tangent[-1]))

    def det_sign_extended(self, gradient: FloatArray) -> int:
        """sign det [[F_u, F_p], [gradient^T]] = det_sign_augmented * sign(gradient . t)."""
        return int(self.det_sign_augmented * np.sign(np.dot(gradient, self.tangent)))
