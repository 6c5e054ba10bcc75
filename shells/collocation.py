"""The droploon shape model discretised by collocation: a scene bound to a mesh.

:func:`compiled_bvp` compiles the declared shape model of a law (:func:`shells.model.shape_model`)
with the generic collocation layer (:mod:`continuation.collocation`), once per
(law type, intervals, degree, scheme); :class:`Discretised` binds a scene and a mesh to it and
provides what the solvers need: the parameter vector of a control, the sector starting guess,
the outputs by name, the refined mesh of the error estimates and the transfer between meshes.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Dict, Optional, Tuple

import numpy as np

from continuation._typing import ArrayLike, FloatArray
from continuation.collocation import CompiledBVP
from continuation.collocation import adapted_nodes as _adapted_nodes
from continuation.collocation import compiled_bvp as _compiled_bvp
from continuation.collocation import prolongate as _prolongate

from .laws import Law
from .mesh import Discretisation, apex_density
from .model import CONTROLS, control_parameters, shape_model
from .scene import Scene

if TYPE_CHECKING:
    from continuation.collocation.condensation import CondensedSolver
    from continuation.collocation.newton import Evaluator

__all__ = ["compiled_bvp", "Discretised", "CONTROLS", "adapted_nodes", "adapt"]


def compiled_bvp(law: Law, intervals: int, degree: int, kind: str) -> CompiledBVP:
    """The cached compiled shape model for the law's *type* and the discretisation structure.

    Parameter values are inputs, so every law of one type shares the compiled functions.
    """
    # mypy false positive (arg-type): a class is hashable, but mypy checks type[Law] against
    # Hashable with the instances' __hash__ (an unbound method, so the signatures differ)
    return _compiled_bvp(shape_model(law), intervals, degree, kind, key=type(law))  # type: ignore[arg-type]


@dataclass
class Discretised:
    """A scene bound to a discretisation: the compiled BVP, its mesh, evaluator and linear solver."""

    scene: Scene
    discretisation: Discretisation
    # None (the default): the discretisation's mesh.  Typed as what it is after __post_init__
    # (an array, as the methods and continuation.collocation.protocols.Discretised need)
    nodes: FloatArray = field(default=None)  # type: ignore[arg-type]

    def __post_init__(self) -> None:
        ref = self.scene.reference
        if self.nodes is None:
            self.nodes = self.discretisation.nodes(ref.rho, ref.length)
        d = self.discretisation
        self.bvp: CompiledBVP = compiled_bvp(self.scene.model, d.intervals, d.degree, d.scheme)
        #: buffered (F, J) evaluator of the compiled BVP (returns copies: safe to share in one thread)
        self.evaluate: Evaluator = self.bvp.evaluator
        #: static condensation of the Jacobian (None: SuperLU)
        self.linear_solver: Optional[CondensedSolver] = self.bvp.condensed_solver

    def parameter_values(self, control: str, target: float) -> Dict[str, float]:
        """The model parameters by name: the law's, the capillary ratio and the control."""
        law = self.scene.model
        values = dict(zip(law.parameter_names, law.parameter_vector()))
        values["capillary_ratio"] = self.scene.capillary_ratio
        values.update(control_parameters(control, target))
        return values

    def theta(self, control: str, target: float) -> FloatArray:
        return self.bvp.theta(self.nodes, self.parameter_values(control, target))

    def guess(self, area_stretch: float) -> FloatArray:
        from .guess import sector_guess

        return sector_guess(self.bvp, self.scene.model, self.scene.capillary_ratio, self.nodes, area_stretch)

    def outputs(self, w: FloatArray, theta: FloatArray) -> Dict[str, float]:
        """Observables and diagnostics of the model by name (see :mod:`shells.model`)."""
        return self.bvp.output_values(w, theta)

    def residual_and_outputs(self, w: np.ndarray, theta: np.ndarray):
        """F and the outputs by name in one evaluation without derivatives."""
        if self.bvp.backend != "kernel":
            return self.evaluate(w, theta)[0], self.outputs(w, theta)
        F, observables, diagnostics = self.bvp.block_evaluator.values(w, theta)
        values = np.concatenate([observables, diagnostics])
        return F, dict(zip(self.bvp.output_names, (float(v) for v in values)))

    def with_nodes(self, nodes: ArrayLike) -> "Discretised":
        """The same scene on another mesh (any number of intervals)."""
        nodes = np.asarray(nodes, dtype=float)
        return Discretised(self.scene, self.discretisation.with_mesh(nodes), nodes)

    def refined(self) -> "Discretised":
        """The same scene with every mesh interval split in two (built once per instance)."""
        cached: Optional["Discretised"] = self.__dict__.get("_refined")
        if cached is None or not np.array_equal(cached.nodes[::2], self.nodes):  # (nodes reassigned)
            mid = 0.5 * (self.nodes[1:] + self.nodes[:-1])
            cached = self.__dict__["_refined"] = self.with_nodes(np.sort(np.concatenate([self.nodes, mid])))
        return cached

    def prolongate(self, w: FloatArray, fine: "Discretised") -> FloatArray:
        """Evaluate the collocation polynomials of ``w`` at the unknowns of another mesh."""
        return _prolongate(self, w, fine)


def adapted_nodes(discretised: Discretised, w: FloatArray, intervals: Optional[int] = None) -> FloatArray:
    """De Boor equidistribution of the solution's monitor, with the apex cluster of the shape equations.

    The apex is a regular singular point where the node values converge at order 4 only: a small
    geometric cluster there (its weight follows the mean density) keeps the apex stress accurate.
    """
    return _adapted_nodes(discretised, w, intervals, extra_density=apex_density)


def adapt(discretised: Discretised, w: FloatArray, intervals: Optional[int] = None) -> Tuple[Discretised, FloatArray]:
    """A new Discretised on the adapted mesh and the solution interpolated onto it."""
    new = discretised.with_nodes(adapted_nodes(discretised, w, intervals))
    return new, discretised.prolongate(w, new)
