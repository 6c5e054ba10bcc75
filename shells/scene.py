"""A scene: what a droploon problem is made of, and nothing more.

A scene holds the constitutive law and the geometry (capillary ratio rho = Rn/R0).  The
boundary-value problem is generated from it and contains only the unknowns and equations
these need (e.g. no C33 unknown for an incompressible skin, no local stretch for Gibbs).
Gravity is not modelled (Bo = 0), as in the paper.
"""
from __future__ import annotations

from dataclasses import dataclass

from .geometry import ReferenceSector, check_capillary_ratio
from .laws import Law

__all__ = ["Scene"]


@dataclass(frozen=True)
class Scene:
    """A droploon on a capillary.

    Parameters
    ----------
    model : shells.Law
        The constitutive law of the interface (e.g. ``shells.NeoHooke(alpha=10)``).
    capillary_ratio : float
        rho = Rn/R0 in (0, 1): capillary radius over reference drop radius.
    """

    model: Law
    capillary_ratio: float = 0.5

    def __post_init__(self):
        if not isinstance(self.model, Law):
            raise TypeError(f"model must be a shells law (e.g. shells.NeoHooke(alpha=1)), got {self.model!r}")
        object.__setattr__(self, "capillary_ratio", check_capillary_ratio(self.capillary_ratio))

    @property
    def reference(self) -> ReferenceSector:
        return ReferenceSector(self.capillary_ratio)

    @property
    def shape_model(self):
        """The declared shape model of this scene (:func:`shells.model.shape_model`): only what it needs."""
        from .model import shape_model

        return shape_model(self.model)

    def attrs(self) -> dict:
        """Metadata for datasets."""
        out = self.model.attrs()
        out["capillary_ratio"] = self.capillary_ratio
        return out
