"""The declared shape model of a droploon: the axisymmetric shape equations in s0 (paper Sec. 3.2).

:func:`shape_model` turns a law into a :class:`continuation.collocation.BVPModel` that holds
only what the law needs:

* states ``r, z, psi`` (and ``sigma_s`` for a local law);
* algebraic unknowns ``lambda_s`` (and the law's auxiliary unknowns, e.g. ``c33``) for a local
  law, where the law is inverted at the collocation points;
* globals ``pressure`` (and, for a global law such as Gibbs, the uniform ``tension`` and the
  uniform gauge stretch ``lambda_s``);
* parameters: the law's parameters, ``capillary_ratio`` rho = Rn/R0, and the control:
  weights of area, volume and pressure control and the target value.

With DP = 2 DeltaP_hat (pressure in units gamma0/R0), lambda_s = ds/ds0 and
lambda_phi = r/r0(s0), r0 = sin s0, the dynamics are written once for every law
(Eqs. shape_eqn_rz, shape_eqn_psi, shape_eqn_taus, reparametrised by ds = lambda_s ds0):

    dr/ds0       = lambda_s cos psi
    dz/ds0       = lambda_s sin psi
    dpsi/ds0     = lambda_s (DP - sigma_phi sin(psi)/r) / sigma_s
    dsigma_s/ds0 = lambda_s cos(psi)/r (sigma_phi - sigma_s)      (local laws only)

with the apex conditions r = z = psi = 0 and the rim condition r(L0) = rho.  What differs
between laws is only what the law supplies (:class:`LocalTension`, :class:`UniformTension`):
the stretches and tensions at the collocation points, the algebraic residuals and any
equations of its global unknowns.  For a uniform tension sigma_s = sigma_phi, the last
equation is identically zero and sigma_s is not a state.

The states r, z, psi are discretised as deviations from the reference sector (``reference``),
so lambda_A = 1 is the exact discrete solution.  The apex s0 = 0 is a regular singular point:
the collocation points are interior (or right end) points, so the singular terms sin(psi)/r
and cos(psi)/r are never evaluated there.

Observables (declared here, computed by the compiled BVP, carried along branches):
``area_stretch`` A/A0, ``volume_stretch`` V/V0, ``pressure`` DeltaP_hat, ``apex_stress``,
``contour_length`` (deformed meridian length L), ``apex_height`` (height of the apex above
the capillary plane), ``anisotropy_mean``; diagnostics ``first_integral_error``,
``min_tension``, ``lambda_s_std`` and ``lambda_phi_std``.

The anisotropy measures (paper Sec. 4.2, Fig. anisotropy_area_stretch: the mean
<lambda_s/lambda_phi> and the spreads std_s) are integrals over the undeformed contour with
uniform weight in s0, integrated by the collocation quadrature (order 2d for Gauss-Legendre):

    anisotropy_mean = (1/L0) int_0^L0 (lambda_s/lambda_phi - 1) ds0
    lambda_s_std    = sqrt(<(lambda_s - 1)^2> - <lambda_s - 1>^2),  <f> = (1/L0) int_0^L0 f ds0

(likewise lambda_phi_std); the shift by 1 makes them exact near the reference state, where
the stretches are 1 + O(lambda_A - 1).  For a global law (Gibbs) they are taken in the
isotropic gauge (``measure_stretches`` below), where lambda_s/lambda_phi = 1 exactly.  The
rim quantities (lambda_s^cap, the decay length s0*, Q) need values the unknowns do not hold
at the rim: see :mod:`shells.measures`.
"""
from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import Dict, List, Protocol, Tuple, Type

import casadi as ca
import numpy as np

from continuation._typing import Expression
from continuation.collocation import BVPModel, EndView, StageView
from continuation.collocation.model import EndFunction, Reference, StageFunction

from .geometry import reference_area, reference_length, reference_shape, reference_volume
from .laws import Law

__all__ = ["shape_model", "CONTROLS", "control_parameters", "LocalTension", "UniformTension", "LawInterface", "aux_names"]

#: control weights (area, volume, pressure) of the control equation
#: c_A (A/A0 - target) + c_V (V/V0 - target) + c_P (DeltaP_hat - target) = 0
CONTROLS = {"area_stretch": (1.0, 0.0, 0.0), "volume_stretch": (0.0, 1.0, 0.0), "pressure": (0.0, 0.0, 1.0)}
CONTROL_PARAMETERS = ("control_area", "control_volume", "control_pressure", "target")


def control_parameters(control: str, target: float) -> Dict[str, float]:
    """The control parameters by name for a control ('area_stretch', 'volume_stretch', 'pressure')."""
    if control not in CONTROLS:
        raise ValueError(f"control must be one of {tuple(CONTROLS)}, got {control!r}")
    weights = CONTROLS[control]
    return dict(zip(CONTROL_PARAMETERS, (*weights, float(target))))


@dataclass(frozen=True)
class Stage:
    """What a law supplies at the collocation points (CasADi rows)."""

    lambda_s: Expression
    lambda_phi: Expression
    sigma_s: Expression  # the meridional tension entering the shape equations
    sigma_phi: Expression
    residuals: List[Expression]  # algebraic residuals (one per algebraic unknown)


class LawInterface(Protocol):
    """How a law enters the shape equations (:class:`LocalTension`, :class:`UniformTension`)."""

    law: Law
    #: the unknowns the law adds to the shape model
    states: Tuple[str, ...]
    algebraic: Tuple[str, ...]
    globals: Tuple[str, ...]

    def stage(self, v: StageView, law_params: Expression) -> Stage:
        """Stretches, tensions and algebraic residuals at the collocation points."""
        ...

    def apex_stress(self, e: EndView) -> Expression:
        ...

    def equations(self, e: EndView, area_stretch: Expression, law_params: Expression) -> List[Expression]:
        """Equations of the law's global unknowns."""
        ...


class LocalTension:
    """A local law: sigma_s is a state, lambda_s (and auxiliaries) algebraic unknowns.

    The algebraic equation sigma_s(lambda_s, lambda_phi) = sigma_s (state) inverts the law
    for lambda_s at the collocation points; auxiliary unknowns (e.g. C33 of a compressible
    skin) add the law's own residuals.
    """

    def __init__(self, law: Law) -> None:
        self.law = law
        self.states: Tuple[str, ...] = ("sigma_s",)
        self.aux_names = aux_names(law)
        self.algebraic: Tuple[str, ...] = ("lambda_s",) + self.aux_names
        self.globals: Tuple[str, ...] = ()

    def stage(self, v: StageView, law_params: Expression) -> Stage:
        lambda_s = v.algebraic("lambda_s")
        lambda_phi = v.state("r") / ca.sin(v.s)
        aux = [v.algebraic(name) for name in self.aux_names] or None
        sigma_s_law, sigma_phi = self.law.stress_expr(lambda_s, lambda_phi, law_params, aux)
        sigma_s = v.state("sigma_s")
        residuals = [sigma_s_law - sigma_s]  # the law inverted for lambda_s
        if aux is not None:
            residuals += self.law.aux_residual(lambda_s, lambda_phi, law_params, aux)
        return Stage(lambda_s, lambda_phi, sigma_s, sigma_phi, residuals)

    def apex_stress(self, e: EndView) -> Expression:
        return e.at_left("sigma_s")

    def equations(self, e: EndView, area_stretch: Expression, law_params: Expression) -> List[Expression]:
        return []


class UniformTension:
    """A global law (Gibbs): one uniform isotropic tension, a function of the total area.

    A fluid interface has no material points, so the parametrisation is a gauge: the stretch
    lambda_s = ds/ds0 is taken uniform (a global unknown).  The exact solution is a
    spherical sector.
    """

    def __init__(self, law: Law) -> None:
        self.law = law
        self.states: Tuple[str, ...] = ()
        self.algebraic: Tuple[str, ...] = ()
        self.globals: Tuple[str, ...] = ("tension", "lambda_s")

    def stage(self, v: StageView, law_params: Expression) -> Stage:
        tension = v.glob("tension")
        lambda_s = v.glob("lambda_s")
        lambda_phi = v.state("r") / ca.sin(v.s)
        return Stage(lambda_s, lambda_phi, tension, tension, [])

    def apex_stress(self, e: EndView) -> Expression:
        return e.glob("tension")

    def equations(self, e: EndView, area_stretch: Expression, law_params: Expression) -> List[Expression]:
        return [e.glob("tension") - self.law.tension(area_stretch, law_params)]


def aux_names(law: Law) -> Tuple[str, ...]:
    """Names of the law's auxiliary algebraic unknowns (declared by the law, else aux0, aux1, ...)."""
    names = tuple(law.aux_names)
    return names if len(names) == law.n_aux else tuple(f"aux{k}" for k in range(law.n_aux))


def _interface(law: Law) -> LawInterface:
    return LocalTension(law) if law.local else UniformTension(law)


@lru_cache(maxsize=None)
def _shape_model(law_type: Type[Law], law: Law) -> BVPModel:
    interface = _interface(law)
    n_law = len(law_type.parameter_names)
    parameters = tuple(law_type.parameter_names) + ("capillary_ratio",) + CONTROL_PARAMETERS
    index = {name: i for i, name in enumerate(parameters)}

    def law_params(p: Expression) -> Expression:
        return p[:n_law]  # the law's parameters lead, in the law's order

    def rho(p: Expression) -> Expression:
        return p[index["capillary_ratio"]]

    def stage(v: StageView) -> Stage:
        return interface.stage(v, law_params(v.p))

    def dynamics(v: StageView) -> Tuple[Dict[str, Expression], List[Expression]]:
        t = stage(v)
        r, psi = v.state("r"), v.state("psi")
        dp = 2.0 * v.glob("pressure")
        cos_psi, sin_psi = ca.cos(psi), ca.sin(psi)
        ls, sigma_s, sigma_phi = t.lambda_s, t.sigma_s, t.sigma_phi
        rates = {
            "r": ls * cos_psi,
            "z": ls * sin_psi,
            "psi": ls * (dp - sigma_phi * sin_psi / r) / sigma_s,
        }
        if "sigma_s" in interface.states:
            rates["sigma_s"] = ls * cos_psi / r * (sigma_phi - sigma_s)
        return rates, t.residuals

    def area_stretch(e: EndView) -> Expression:
        return 1.0 + e.integral("area") / reference_area(rho(e.p))

    def volume_stretch(e: EndView) -> Expression:
        return 1.0 + e.integral("volume") / reference_volume(rho(e.p))

    def equations(e: EndView) -> List[Expression]:
        target = e.param("target")
        control = (e.param("control_area") * (area_stretch(e) - target)
                   + e.param("control_volume") * (volume_stretch(e) - target)
                   + e.param("control_pressure") * (e.glob("pressure") - target))
        return [control] + interface.equations(e, area_stretch(e), law_params(e.p))

    # area and volume as deviations from the reference (A0, V0 are added exactly), so that the
    # reference state is reproduced to rounding
    def area(v: StageView) -> Expression:  # dA = 2 pi r ds = 2 pi r lambda_s ds0, minus the reference 2 pi r0 ds0
        return v.state("r") * stage(v).lambda_s - ca.sin(v.s)

    def volume(v: StageView) -> Expression:  # dV = pi r^2 sin(psi) ds, minus the reference
        r = v.state("r")
        return r ** 2 * stage(v).lambda_s * ca.sin(v.state("psi")) - ca.sin(v.s) ** 3

    def contour_length(v: StageView) -> Expression:
        ls = stage(v).lambda_s
        return ls * ca.DM.ones(1, v.s.shape[1]) if ls.shape[1] == 1 else ls

    def measure_stretches(v: StageView) -> Tuple[Expression, Expression]:
        """(lambda_s, lambda_phi) of the anisotropy measures at the collocation points.

        A local law: the material stretches.  A global law (Gibbs): a fluid interface has no
        material points and its parametrisation is a gauge; the measures use the isotropic
        (conformal) gauge, the map of the reference sector onto the deformed sector of radius
        R = tension / DeltaP_hat with lambda_s = lambda_phi everywhere:
        tan(theta/2) = k tan(s0/2), lambda = R k (1 + t^2) / (1 + k^2 t^2), t = tan(s0/2), with k
        fixed by the rim polar angle theta_rim = lambda_s^gauge L0 / R (lambda = 1 at the rim).
        """
        t = stage(v)
        if "sigma_s" in interface.states:
            return t.lambda_s, t.lambda_phi
        radius = v.glob("tension") / v.glob("pressure")
        half_rim = reference_length(rho(v.p)) / 2.0
        k = ca.tan(v.glob("lambda_s") * half_rim / radius) / ca.tan(half_rim)
        tt = ca.tan(v.s / 2.0)
        iso = radius * k * (1.0 + tt ** 2) / (1.0 + (k * tt) ** 2)
        return iso, iso

    def anisotropy(v: StageView) -> Expression:  # a = lambda_s / lambda_phi - 1
        ls, lp = measure_stretches(v)
        return ls / lp - 1.0

    def deviation(which: int, power: int) -> StageFunction:  # (lambda - 1)^power of lambda_s (0) or lambda_phi (1)
        return lambda v: (measure_stretches(v)[which] - 1.0) ** power

    def mean(e: EndView, name: str) -> Expression:  # uniform weight in s0 over [0, L0]
        return e.integral(name) / reference_length(rho(e.p))

    def spread(which: str) -> EndFunction:  # std = sqrt(<(l - 1)^2> - <l - 1>^2): shifted by 1, exact at the reference
        return lambda e: ca.sqrt(ca.fmax(mean(e, f"{which}_deviation_squared") - mean(e, f"{which}_deviation") ** 2, 0.0))

    def first_integral(v: StageView) -> Expression:  # sigma_s sin psi = DP r / 2
        t = stage(v)
        sigma_s = t.sigma_s * ca.SX.ones(1, v.s.shape[1]) if t.sigma_s.shape[1] == 1 else t.sigma_s
        return ca.fabs(sigma_s * ca.sin(v.state("psi")) - v.glob("pressure") * v.state("r"))

    def tensions(v: StageView) -> Expression:
        t = stage(v)
        if "sigma_s" in interface.states:
            return ca.horzcat(v.state("sigma_s"), t.sigma_phi)
        return t.sigma_s

    def reference(s0: Expression, p: Expression) -> Reference:
        return reference_shape(s0)

    return BVPModel(
        name=f"droploon shape equations ({law_type.name})",
        states=("r", "z", "psi") + interface.states,
        algebraic=interface.algebraic,
        globals=("pressure",) + interface.globals,
        parameters=parameters,
        length=lambda p: reference_length(rho(p)),
        reference=reference,
        dynamics=dynamics,
        left=lambda e: [e.at_left(name, deviation=True) for name in ("r", "z", "psi")],  # apex on the axis
        right=lambda e: [e.at_right("r", deviation=True)],  # r(L0) - sin L0 = r - rho = 0 at the rim
        equations=equations,
        integrals={"area": ((2.0, np.pi), area), "volume": ((np.pi,), volume), "contour_length": contour_length,
                   # the anisotropy measures of paper Sec. 4.2 (Fig. anisotropy_area_stretch)
                   "anisotropy": anisotropy,
                   "lambda_s_deviation": deviation(0, 1), "lambda_s_deviation_squared": deviation(0, 2),
                   "lambda_phi_deviation": deviation(1, 1), "lambda_phi_deviation_squared": deviation(1, 2)},
        extrema={"first_integral_error": ("max", first_integral), "min_tension": ("min", tensions)},
        observables={
            "area_stretch": area_stretch,
            "volume_stretch": volume_stretch,
            "pressure": lambda e: e.glob("pressure"),
            "apex_stress": interface.apex_stress,
            "contour_length": lambda e: e.integral("contour_length"),
            "apex_height": lambda e: e.at_right("z") - e.at_left("z"),
            "anisotropy_mean": lambda e: mean(e, "anisotropy"),
        },
        diagnostics={
            "first_integral_error": lambda e: e.extremum("first_integral_error"),
            "min_tension": lambda e: e.extremum("min_tension"),
            # sqrt is not differentiable at 0 (a sphere): diagnostics, never differentiated
            "lambda_s_std": spread("lambda_s"),
            "lambda_phi_std": spread("lambda_phi"),
        },
        description={
            "area_stretch": "lambda_A = A/A0",
            "volume_stretch": "V/V0",
            "pressure": "normalised pressure DeltaP R0 / (2 gamma0)",
            "apex_stress": "meridional tension at the apex",
            "contour_length": "deformed meridian length L from the apex to the rim",
            "apex_height": "height of the apex above the capillary plane",
            "first_integral_error": "max |sigma_s sin psi - DeltaP_hat r| over the collocation points",
            "min_tension": "smallest tension at the collocation points and the rim (< 0: compression)",
            "anisotropy_mean": "mean stretch anisotropy (1/L0) int_0^L0 (lambda_s/lambda_phi - 1) ds0",
            "lambda_s_std": "standard deviation of lambda_s over s0 in [0, L0] (uniform weight)",
            "lambda_phi_std": "standard deviation of lambda_phi over s0 in [0, L0] (uniform weight)",
        },
    )


def shape_model(law: Law) -> BVPModel:
    """The declared shape model a law needs (structure only: parameter values are inputs).

    Every law of one type shares the model (and its compiled discretisations).
    """
    # mypy false positive (arg-type): a class is hashable, but mypy checks type[Law] against
    # Hashable with the instances' __hash__ (an unbound method, so the signatures differ)
    return _shape_model(type(law), _representative(type(law), law))  # type: ignore[arg-type]


_REPRESENTATIVES: Dict[Type[Law], Law] = {}


def _representative(law_type: Type[Law], law: Law) -> Law:
    """One instance per law type: its expressions take their numbers from the parameter vector."""
    return _REPRESENTATIVES.setdefault(law_type, law)
