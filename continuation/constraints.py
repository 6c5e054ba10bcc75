"""Scalar constraints g(u, p) = 0 that close the square system {F = 0, g = 0}.

A constraint is any object with a method (the :class:`Constraint` protocol)

    evaluate(problem, theta, u, p, linearization) -> (value, gradient)

returning g and its gradient with respect to x = (u, p) (length n + 1).  The bordered
Newton solver of :mod:`continuation.newton` works with any of them: the pseudo-arclength
equation, a parameter value (targets, bounds), a monitor or event value, and the fold test
functions of :mod:`continuation.fold`.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Protocol, Tuple

import numpy as np

from ._typing import ArrayLike, FloatArray

if TYPE_CHECKING:
    from .problem import Linearization, Problem

__all__ = ["Constraint", "ArclengthConstraint", "ParameterValue", "ScalarValue"]


class Constraint(Protocol):
    """A scalar equation g(u, p) = 0 closing {F = 0, g = 0} (see the module docstring)."""

    def evaluate(self, problem: Problem, theta: FloatArray, u: FloatArray, p: float,
                 linearization: Linearization) -> Tuple[float, FloatArray]: ...


class ArclengthConstraint:
    """Pseudo-arclength equation ``row . (x - x_predicted) = 0`` (row = W tangent)."""

    def __init__(self, row: ArrayLike, x_predicted: ArrayLike):
        self.row: FloatArray = np.asarray(row, dtype=float)
        self.x_predicted: FloatArray = np.asarray(x_predicted, dtype=float)

    def evaluate(self, problem: Problem, theta: FloatArray, u: FloatArray, p: float,
                 linearization: Linearization) -> Tuple[float, FloatArray]:
        n = self.row.size - 1
        value = float(np.dot(self.row[:n], u - self.x_predicted[:n]) + self.row[n] * (p - self.x_predicted[n]))
        return value, self.row


class ParameterValue:
    """``p - value = 0`` (parameter targets and bounds)."""

    def __init__(self, value: float):
        self.value = float(value)

    def evaluate(self, problem: Problem, theta: FloatArray, u: FloatArray, p: float,
                 linearization: Linearization) -> Tuple[float, FloatArray]:
        gradient = np.zeros(problem.n + 1)
        gradient[-1] = 1.0
        return float(p - self.value), gradient


class ScalarValue:
    """``s(u, p) - offset = 0`` for a differentiable monitor or an event of the problem.

    Parameters
    ----------
    kind : {'monitor', 'event'}
    key : str
        Name of the monitor or event.
    offset : float
        Target value (0 for events).
    """

    def __init__(self, kind: str, key: str, offset: float = 0.0):
        self.kind, self.key, self.offset = kind, key, float(offset)

    def evaluate(self, problem: Problem, theta: FloatArray, u: FloatArray, p: float,
                 linearization: Linearization) -> Tuple[float, FloatArray]:
        values, gradients = problem.scalar_values_and_gradients(u, p, theta)
        index = problem.scalar_index(self.kind, self.key)
        return float(values[index] - self.offset), gradients[index]
