"""The critical stretch lambda_A,c: extrapolation of lambda_A(DeltaP_hat) to DeltaP_hat = 0.

Leaf module (NumPy only): ``shells`` calls it when it builds a branch dataset; it never
imports ``shells``.  See docs/critical-stretch.md for why the extrapolation is done from
exact low-pressure points of the deflation rather than read off the branch.
"""
from __future__ import annotations

import numpy as np

__all__ = ["critical_extrapolation"]


def critical_extrapolation(pressures, areas, area_errors) -> tuple[float, float]:
    """lambda_A at DeltaP_hat = 0 from points near it: quadratic (or linear) extrapolation in DeltaP_hat.

    ``pressures`` and ``areas`` are DeltaP_hat and lambda_A at points near the critical stretch
    (any order; the three of lowest pressure are used), ``area_errors`` the discretisation
    error estimates of lambda_A at those points.  With three or more points the value is the
    quadratic through the three lowest pressures evaluated at DeltaP_hat = 0, else the line
    through the two lowest.

    Returns (value, error estimate): the error is the difference between the extrapolations
    of the two highest degrees (quadratic and linear; with two points, linear and the
    lowest-pressure point itself) plus the largest of ``area_errors`` (all of them, also those
    of points beyond the three used); (nan, nan) from fewer than two points.
    """
    order = np.argsort(pressures)
    p, a = np.asarray(pressures)[order][:3], np.asarray(areas)[order][:3]
    if len(p) < 2:
        return float("nan"), float("nan")
    linear = np.polyval(np.polyfit(p[:2], a[:2], 1), 0.0)
    if len(p) >= 3:
        quadratic = np.polyval(np.polyfit(p, a, 2), 0.0)
        return float(quadratic), float(abs(quadratic - linear) + np.max(area_errors))
    return float(linear), float(abs(a[0] - linear) + np.max(area_errors))
