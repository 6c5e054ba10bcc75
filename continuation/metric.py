"""The weighted inner product that defines the arclength (Keller's theta-weighting)."""
from __future__ import annotations

from typing import Any, Callable, Optional, Union

import numpy as np

from ._typing import ArrayLike, FloatArray

__all__ = ["ArclengthMetric", "weights_for"]


class ArclengthMetric:
    """Inner product ``<a, b> = sum(u_weights * a_u * b_u) + p_weight * a_p * b_p`` on (u, p).

    Parameters
    ----------
    n : int
        Number of unknowns u.
    u_weights : None, float or array (n,)
        ``None`` gives ``1 / n`` for every component, so that the u part is a mean square
        and p is not swamped when n is large.  An array of the wrong length (possible after
        an adaptation) also falls back to ``1 / n``.
    p_weight : float
        Weight of the parameter.
    """

    def __init__(self, n: int, u_weights: Optional[Union[float, ArrayLike]] = None, p_weight: float = 1.0):
        self.n = int(n)
        if u_weights is None or (np.ndim(u_weights) == 1 and np.size(u_weights) != self.n):
            weights = np.full(self.n, 1.0 / self.n)
        else:
            weights = np.broadcast_to(np.asarray(u_weights, dtype=float), (self.n,)).copy()
        self.weights: FloatArray = np.append(weights, float(p_weight))

    def dot(self, a: FloatArray, b: FloatArray) -> float:
        """Weighted inner product of two vectors of length n + 1."""
        return float(np.dot(self.weights * a, b))

    def norm(self, a: FloatArray) -> float:
        """Weighted norm of a vector of length n + 1."""
        return float(np.sqrt(max(self.dot(a, a), 0.0)))

    def normalize(self, a: FloatArray) -> FloatArray:
        """``a / norm(a)``."""
        normalized: FloatArray = a / self.norm(a)
        return normalized

    def row(self, tangent: FloatArray) -> FloatArray:
        """The linear form ``x -> <tangent, x>`` as a row vector (W tangent)."""
        row: FloatArray = self.weights * tangent
        return row


def weights_for(u_weights: Union[None, float, ArrayLike, Callable[[Any], ArrayLike]],
                problem: Any) -> Union[None, float, ArrayLike]:
    """The u weights of ``problem``: ``u_weights(problem)`` if it is callable, else ``u_weights``.

    A callable follows the problem through adaptations that change its unknowns (it is called
    for every problem the run meets); its result must be a positive array of length
    ``problem.n`` (or a positive float).
    """
    if not callable(u_weights):
        return u_weights
    weights = np.asarray(u_weights(problem), dtype=float)
    if weights.ndim > 1 or (weights.ndim == 1 and weights.size != problem.n) or not np.all(np.isfinite(weights)) \
            or np.any(weights <= 0):
        raise ValueError(f"u_weights({problem!r}) must return a positive float or {problem.n} positive floats")
    return weights
