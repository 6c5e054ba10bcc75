"""Structural types of the collocation layer (typing only: nothing here runs).

:func:`~continuation.collocation.interpolate.evaluate_states`,
:func:`~continuation.collocation.interpolate.prolongate`,
:func:`~continuation.collocation.adapt.adapted_nodes` and their helpers take *discretised*
objects: anything with a compiled BVP and its mesh (e.g. ``shells.collocation.Discretised``).
The members are read-only properties so that plain attributes, dataclass fields (frozen or
not) and properties all satisfy the protocol.
"""
from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

from .._typing import FloatArray

if TYPE_CHECKING:  # compiled.py imports the modules that use this protocol
    from .compiled import CompiledBVP

__all__ = ["Discretised"]


class Discretised(Protocol):
    """A compiled collocation BVP bound to a mesh."""

    @property
    def bvp(self) -> CompiledBVP:
        """The compiled BVP (its layout and scheme describe the unknown vector)."""
        ...

    @property
    def nodes(self) -> FloatArray:
        """The mesh on t in [0, 1]: ``bvp.intervals + 1`` increasing nodes from 0 to 1."""
        ...
