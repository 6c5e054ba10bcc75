"""A declared boundary-value problem, the input of the collocation compiler.

A :class:`BVPModel` declares, by name, everything a collocation discretisation needs and
nothing about any particular physics:

* ``states``: differential states x(s), continuous across the mesh;
* ``algebraic``: algebraic unknowns y(s), held at the collocation points only (DAE of
  index 1, e.g. a constitutive law solved for a stretch);
* ``globals``: scalar unknowns g (eigenvalue-like: a pressure, a uniform tension, ...);
* ``parameters``: named numeric inputs (values change without rebuilding anything);
* ``length(P)``: the length of the physical domain s in [0, length] (s = length * t with
  the normalised mesh coordinate t in [0, 1]);
* ``reference(s, P)``: an optional known function x_ref(s) (and its derivative); the
  unknowns are then the deviations x - x_ref, so that x = x_ref is reproduced to rounding
  and small deviations are computed without cancellation;
* ``dynamics(v)``: dx/ds and the algebraic residuals at the collocation points;
* ``left``/``right`` conditions on the end values, ``equations`` closing the global
  unknowns (they may use the integrals);
* ``integrals``: integrands over s, integrated by the collocation quadrature (order 2d
  for Gauss-Legendre);
* ``extrema``: maxima / minima of expressions over the collocation points and the end of
  the domain (there the algebraic unknowns are extrapolated from the stages of the last
  interval; diagnostics, not differentiable);
* ``observables``: named scalar outputs from the end values, integrals and globals.

Every callable receives a *view* (:class:`StageView` inside the intervals,
:class:`EndView` for conditions, equations and observables) through which variables are
addressed by name.  The views hold CasADi symbols; the callables build expressions once,
when a discretisation is compiled.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Dict, Mapping, Optional, Sequence, Tuple, Union

from .._typing import Expression

__all__ = ["BVPModel", "StageView", "EndView", "Reference"]

#: x_ref(s) and dx_ref/ds for the states that have a reference (rows: states, columns: points)
Reference = Mapping[str, Tuple[Expression, Expression]]


class _Named:
    """Name -> row lookup shared by the views."""

    def __init__(self, names: Sequence[str], kind: str) -> None:
        self.names = tuple(names)
        self.kind = kind
        self.index = {name: i for i, name in enumerate(self.names)}

    def __call__(self, name: str) -> int:
        try:
            return self.index[name]
        except KeyError:
            raise KeyError(f"the model has no {self.kind} named {name!r} (it has {self.names})") from None


@dataclass
class StageView:
    """Values at the collocation points of one interval (CasADi rows of length d).

    Attributes
    ----------
    s : SX (1, d)
        Physical coordinate of the collocation points.
    """

    model: "BVPModel"
    s: Expression
    x: Expression  # (n_x, d), full states (deviation + reference)
    y: Expression  # (n_y, d)
    g: Expression  # (n_g,)
    p: Expression  # (n_p,)

    def state(self, name: str) -> Expression:
        return self.x[self.model.state_index(name), :]

    def algebraic(self, name: str) -> Expression:
        return self.y[self.model.algebraic_index(name), :]

    def glob(self, name: str) -> Expression:
        return self.g[self.model.global_index(name)]

    def param(self, name: str) -> Expression:
        return self.p[self.model.parameter_index(name)]

    def has(self, name: str) -> bool:
        """True if ``name`` is a state, an algebraic or a global unknown of the model."""
        m = self.model
        return name in m.states or name in m.algebraic or name in m.globals


@dataclass
class EndView:
    """End values, globals, parameters and (for equations/observables) integrals and extrema."""

    model: "BVPModel"
    left: Expression  # (n_x,) full states at s = 0
    right: Expression  # (n_x,) full states at s = length
    left_deviation: Expression  # (n_x,) the unknowns at s = 0 (deviations from the reference)
    right_deviation: Expression
    g: Expression
    p: Expression
    integrals: Dict[str, Expression] = field(default_factory=dict)
    extrema: Dict[str, Expression] = field(default_factory=dict)

    def glob(self, name: str) -> Expression:
        return self.g[self.model.global_index(name)]

    def param(self, name: str) -> Expression:
        return self.p[self.model.parameter_index(name)]

    def at_left(self, name: str, deviation: bool = False) -> Expression:
        i = self.model.state_index(name)
        return (self.left_deviation if deviation else self.left)[i]

    def at_right(self, name: str, deviation: bool = False) -> Expression:
        i = self.model.state_index(name)
        return (self.right_deviation if deviation else self.right)[i]

    def integral(self, name: str) -> Expression:
        return self.integrals[name]

    def extremum(self, name: str) -> Expression:
        return self.extrema[name]


#: an expression at the collocation points of one interval (a CasADi row), from its view
StageFunction = Callable[[StageView], Expression]
#: a scalar expression of the end values, globals, parameters, integrals and extrema
EndFunction = Callable[[EndView], Expression]
#: boundary conditions or equations: a list of expressions
Conditions = Callable[[EndView], Sequence[Expression]]
#: an integrand, or (constant factors multiplying the quadrature weights, integrand)
Integral = Union[StageFunction, Tuple[Tuple[float, ...], StageFunction]]


@dataclass(frozen=True, eq=False)
class BVPModel:
    """A boundary-value problem declared by name (see the module docstring).

    Parameters
    ----------
    name : str
        Label (e.g. the physics it describes).
    states, algebraic, globals, parameters : tuple of str
        Names of the unknowns and of the numeric parameters, in their storage order.
    length : callable P -> SX
        Length of the physical domain as an expression of the parameter vector P.
    dynamics : callable StageView -> (dict state -> SX row, list of SX rows)
        dx/ds for every state (the dict must name each state once) and the algebraic
        residuals (as many rows as algebraic unknowns).
    left, right : callable EndView -> list of SX
        Boundary conditions at s = 0 and s = length.
    equations : callable EndView -> list of SX
        Equations closing the global unknowns (after the boundary conditions).
    integrals : mapping name -> callable StageView -> SX row, or (factors, callable)
        Integrands over s; constant ``factors`` (a tuple of numbers) multiply the quadrature
        weights one after the other before the integrand (e.g. (2.0, pi) for 2 pi f).
    extrema : mapping name -> ("max" | "min", callable StageView -> SX row)
    observables : mapping name -> callable EndView -> SX
        Smooth scalar outputs (differentiated for sensitivities).
    diagnostics : mapping name -> callable EndView -> SX
        Non-smooth scalar outputs (built from extrema; never differentiated).
    reference : callable (s, P) -> mapping state -> (value, derivative), optional
    description : mapping name -> str
        Long names of the observables and diagnostics (for datasets).
    """

    name: str
    states: Tuple[str, ...]
    algebraic: Tuple[str, ...]
    globals: Tuple[str, ...]
    parameters: Tuple[str, ...]
    length: Callable[[Expression], Expression]
    dynamics: Callable[[StageView], Tuple[Mapping[str, Expression], Sequence[Expression]]]
    left: Conditions
    right: Conditions
    equations: Conditions
    integrals: Mapping[str, Integral] = field(default_factory=dict)
    extrema: Mapping[str, Tuple[str, StageFunction]] = field(default_factory=dict)
    observables: Mapping[str, EndFunction] = field(default_factory=dict)
    diagnostics: Mapping[str, EndFunction] = field(default_factory=dict)
    reference: Optional[Callable[[Expression, Expression], Reference]] = None
    description: Mapping[str, str] = field(default_factory=dict)
    #: name -> index lookups by kind (built by __post_init__; not an argument)
    _lookup: Dict[str, _Named] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for kind in ("states", "algebraic", "globals", "parameters"):
            names = tuple(getattr(self, kind))
            if len(set(names)) != len(names):
                raise ValueError(f"{self.name}: duplicate {kind} names {names}")
            object.__setattr__(self, kind, names)
        if not self.states:
            raise ValueError(f"{self.name}: a BVP needs at least one state")
        outputs = list(self.observables) + list(self.diagnostics)
        if len(set(outputs)) != len(outputs):
            raise ValueError(f"{self.name}: observables and diagnostics must have distinct names")
        for key, (op, _) in self.extrema.items():
            if op not in ("max", "min"):
                raise ValueError(f"{self.name}: extremum {key!r} must be 'max' or 'min', got {op!r}")
        object.__setattr__(self, "_lookup", {
            "state": _Named(self.states, "state"), "algebraic": _Named(self.algebraic, "algebraic unknown"),
            "global": _Named(self.globals, "global unknown"), "parameter": _Named(self.parameters, "parameter")})

    # ------------------------------------------------------------------ lookups
    def state_index(self, name: str) -> int:
        return self._lookup["state"](name)

    def algebraic_index(self, name: str) -> int:
        return self._lookup["algebraic"](name)

    def global_index(self, name: str) -> int:
        return self._lookup["global"](name)

    def parameter_index(self, name: str) -> int:
        return self._lookup["parameter"](name)

    @property
    def outputs(self) -> Tuple[str, ...]:
        """Observables then diagnostics: the order of the compiled ``outputs`` vector."""
        return tuple(self.observables) + tuple(self.diagnostics)
