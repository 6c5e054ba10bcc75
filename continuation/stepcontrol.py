"""Adaptive arclength step control and the branch-jump guard."""
from __future__ import annotations

from typing import Optional

import numpy as np

from ._typing import FloatArray
from .metric import ArclengthMetric
from .options import ContinuationOptions

__all__ = ["grow_step", "shrink_step", "step_rejection"]


def grow_step(ds: float, newton_iterations: int, options: ContinuationOptions) -> float:
    """Next step after an accepted one: grow by ``ds_growth`` after an easy convergence.

    Parameters
    ----------
    ds : float
        Step just accepted.
    newton_iterations : int
        Corrector iterations it needed.
    options : ContinuationOptions
    """
    # the chord corrector converges linearly: it needs about two more (cheap) iterations for the
    # same closeness of the predictor as full Newton
    easy = options.easy_newton_iterations + (2 if options.newton.chord else 0)
    if newton_iterations <= easy:
        ds *= options.ds_growth
    return float(min(ds, options.ds_max))


def shrink_step(ds: float, options: ContinuationOptions) -> Optional[float]:
    """Step to retry with after a rejection, or None when ``ds`` was already ``ds_min``."""
    if ds <= options.ds_min * (1.0 + 1e-12):
        return None
    return float(max(ds * options.ds_shrink, options.ds_min))


def step_rejection(tangent_old: FloatArray, tangent_new: FloatArray, x_predicted: FloatArray,
                   x_corrected: FloatArray, ds: float, metric: ArclengthMetric,
                   options: ContinuationOptions) -> Optional[str]:
    """Branch-jump guard: reason to reject a converged step, or None to accept it.

    A step is rejected when the angle between consecutive (unit) tangents exceeds
    ``max_angle`` or when the corrector moved the point farther than ``max_step_ratio * ds``
    from the predictor.
    """
    cosine = metric.dot(tangent_old, tangent_new)
    if cosine < options.cos_max_angle:
        angle = np.degrees(np.arccos(np.clip(cosine, -1.0, 1.0)))
        return f"angle between tangents {angle:.1f} deg > max_angle={options.max_angle:g}"
    distance = metric.norm(x_corrected - x_predicted)
    if distance > options.max_step_ratio * ds:
        return (f"corrector moved the point by {distance / ds:.2f} ds > max_step_ratio="
                f"{options.max_step_ratio:g}")
    return None
