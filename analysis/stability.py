"""Axisymmetric stability of the points of a branch under volume and pressure control.

Leaf module (NumPy only): ``shells`` calls it when it builds a branch dataset; it never
imports ``shells``.

Rules (axisymmetric perturbations only; wrinkling and buckling are not modelled):

- **volume control**: a point is stable iff the sign of the volume-monitor extended
  determinant (the Jacobian of the equilibrium equations bordered by the volume constraint)
  equals its sign at the reference state, which is stable.  The sign changes where a real
  eigenvalue of the volume-controlled problem crosses zero (a volume fold or a branch point);
- **pressure control**: a point is stable iff it is stable under volume control and the
  pressure rises with the volume along the branch, dDeltaP_hat/d(V/V0) > 0 (the pressure
  maximum is where pressure control loses stability).

"Stable" means strictly stable.  At a located fold the relevant eigenvalue is zero: the point is
*marginal*, and the sign of its computed slope (or determinant) is rounding noise.  Points given
as marginal are therefore reported not stable under that control, deterministically.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

__all__ = ["Stability", "pressure_volume_slope", "stability_flags"]


class Stability(NamedTuple):
    """Boolean flags per point (arrays of the shape of the inputs)."""

    volume_control: np.ndarray
    pressure_control: np.ndarray


def pressure_volume_slope(dpressure_ds, dvolume_ds) -> np.ndarray:
    """dDeltaP_hat/d(V/V0) along a branch from the derivatives along its tangent (any common scale).

    +-inf where the volume does not change (a volume fold), nan where neither changes.
    """
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.asarray(dpressure_ds, dtype=float) / np.asarray(dvolume_ds, dtype=float)


def stability_flags(volume_det_sign, dpressure_ds, dvolume_ds, reference_index: int,
                    marginal_pressure=None, marginal_volume=None) -> Stability:
    """Stability under volume and pressure control at every point of a branch.

    ``volume_det_sign``: sign (+1, -1; 0 if unknown) of the volume-monitor extended determinant
    at each point; ``dpressure_ds``, ``dvolume_ds``: dDeltaP_hat/ds and d(V/V0)/ds along the
    branch tangent; ``reference_index``: the index of the (stable) reference state.  A point
    where dV/ds = 0 and dDeltaP/ds > 0 counts as rising (the slope is +inf); where the slope is
    nan the point is not stable under pressure control.  ``marginal_pressure`` /
    ``marginal_volume`` (boolean masks, optional): located pressure folds / volume folds, where
    the control is marginal (reported not stable).
    """
    sign = np.asarray(volume_det_sign)
    stable_volume = sign == sign[reference_index]
    if marginal_volume is not None:
        stable_volume = stable_volume & ~np.asarray(marginal_volume, dtype=bool)
    stable_pressure = stable_volume & (pressure_volume_slope(dpressure_ds, dvolume_ds) > 0)
    if marginal_pressure is not None:
        stable_pressure = stable_pressure & ~np.asarray(marginal_pressure, dtype=bool)
    return Stability(stable_volume, stable_pressure)
