"""The errors raised by the droploon packages.

Every error raised by ``continuation`` (and, as they are ported, by the packages above it)
derives from :class:`DroploonError`, so that ``except DroploonError`` catches all of them.
Each error also derives from the built-in exception that describes it, so that existing
``except ValueError`` / ``except RuntimeError`` clauses keep working:

=====================  =====================================  ===============================
error                  built-in base                          raised for
=====================  =====================================  ===============================
DroploonError          Exception                              (base only)
SingularMatrixError    RuntimeError                           a numerically singular matrix
InvalidInputError      ValueError                             a bad argument (sizes, names)
InvalidOptionError     ValueError (via InvalidInputError)     a bad option value or hook
=====================  =====================================  ===============================

Numerical failures of a continuation run are *not* raised: they end the branch with a
:class:`continuation.StopReason`.
"""
from __future__ import annotations

__all__ = ["DroploonError", "SingularMatrixError", "InvalidInputError", "InvalidOptionError"]


class DroploonError(Exception):
    """Base of every error raised by the droploon packages."""


class SingularMatrixError(DroploonError, RuntimeError):
    """A matrix is (numerically) singular: raised by factorisations and solves.

    A problem's ``linear_solver`` must raise it (or :class:`numpy.linalg.LinAlgError`, which
    the engine converts) for a singular matrix.
    """


class InvalidInputError(DroploonError, ValueError):
    """An argument is invalid (wrong size, non-finite, unknown name); the message names it."""


class InvalidOptionError(InvalidInputError):
    """An option is invalid; the message names it (e.g. ``ContinuationOptions.newton.tol``)."""
