"""Constitutive laws of the interface: surface tension plus an elastic skin.

All quantities are non-dimensional: lengths in units of R0, stresses (tensions, force per
deformed length) in units of the reference surface tension gamma0, so that the reference
state has sigma_s = sigma_phi = 1.  ``alpha = K / gamma0`` is the small-strain dilational
modulus of the interface in every law (paper Eq. alpha), so that all laws coincide to first
order around the reference state: sigma = 1 + alpha * (lambda_A - 1) + O((lambda_A - 1)^2).

A *local* law gives the meridional and circumferential Cauchy tensions from the two
principal stretches ``lambda_s`` (meridional, ds/ds0) and ``lambda_phi`` (circumferential,
r/r0).  Its expressions are written once and evaluate both on NumPy arrays and on CasADi
symbols; the numeric parameters (``alpha`` and any others) are passed as a vector so that a
compiled discretisation can be reused for every parameter value.

The Gibbs law is *global*: the tension is isotropic and uniform and depends on the total area
only.  The shape equations treat it separately (see ``shells.collocation``).

Declaring a law (docs/extending.md, "Adding a constitutive law") is one class:

* ``name`` (and optional ``aliases``) registers it in :data:`LAW_NAMES` when the class is
  created, so :func:`law_from_name`, datasets and the ``droploon --model`` choices know it;
* each extra numeric parameter is a field declared with :func:`parameter` (default, meaning,
  bounds, CLI flag): this builds :attr:`Law.parameters` (a tuple of :class:`ParameterSpec`),
  ``parameter_names``, the validation of ``__post_init__`` and the CLI option;
* ``stress_expr`` (local laws; plus ``n_aux``/``aux_residual``/``aux_values`` for extra
  algebraic unknowns) or ``tension`` (global laws) defines the law;
* closed forms are optional methods (:data:`CLOSED_FORMS`): ``sphere_tension``,
  ``sphere_tension_derivative``, ``sphere_critical_area_stretch``,
  ``sphere_max_pressure_area_stretch``, ``annex_tension``, ``annex_first_order_tension``,
  ``max_apex_tension``.  ``shells.analytic`` uses them when the law defines them and the
  generic numerical route (automatic differentiation of the law + root finding) otherwise.
  A subclass that redefines the stresses does not inherit its parent's closed forms.
"""
from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any, ClassVar

import casadi as ca
import numpy as np

__all__ = [
    "Law",
    "Gibbs",
    "NeoHooke",
    "CompressibleNeoHooke",
    "Hooke",
    "NonlinearHooke",
    "ParameterSpec",
    "parameter",
    "NoClosedForm",
    "CLOSED_FORMS",
    "law_from_name",
    "law_from_attrs",
    "law_class",
    "unregister_law",
    "LAW_NAMES",
]


def _is_symbolic(*xs) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in xs)


def _log(x):
    return ca.log(x) if _is_symbolic(x) else np.log(x)


# ============================================================================ parameters
@dataclass(frozen=True)
class ParameterSpec:
    """Declaration of one numeric parameter of a law (made by :func:`parameter`).

    Attributes
    ----------
    name : str
        Field name, keyword of the law's constructor and key in ``attrs()``.
    default : float or None
        Default value (None: required, as ``alpha``).
    description : str
        One line for documentation and the CLI help.
    symbol : str
        Short meaning used in error messages, e.g. ``"G/Lambda"``.
    gt, ge, lt, le : float or None
        Bounds (strict ``gt``/``lt``, inclusive ``ge``/``le``); values must also be finite.
    flag : str or None
        The ``droploon`` option; default ``--`` + name with ``_`` -> ``-``.
    """

    name: str
    default: float | None
    description: str
    symbol: str = ""
    gt: float | None = None
    ge: float | None = None
    lt: float | None = None
    le: float | None = None
    flag: str | None = None

    @property
    def option(self) -> str:
        """The command-line flag of the parameter."""
        return self.flag or "--" + self.name.replace("_", "-")

    @property
    def label(self) -> str:
        return f"{self.name} ({self.symbol})" if self.symbol else self.name

    def constraint(self) -> str:
        """The admissible values in words, e.g. 'a finite number in (-1, 1)'."""
        lo = f"({self.gt:g}" if self.gt is not None else (f"[{self.ge:g}" if self.ge is not None else None)
        hi = f"{self.lt:g})" if self.lt is not None else (f"{self.le:g}]" if self.le is not None else None)
        if lo is not None and hi is not None:
            return f"a finite number in {lo}, {hi}"
        if lo is not None:
            return f"a finite number {'>' if self.gt is not None else '>='} {lo[1:]}"
        if hi is not None:
            return f"a finite number {'<' if self.lt is not None else '<='} {hi[:-1]}"
        return "a finite number"

    def admits(self, value: float) -> bool:
        return (
            math.isfinite(value)
            and (self.gt is None or value > self.gt)
            and (self.ge is None or value >= self.ge)
            and (self.lt is None or value < self.lt)
            and (self.le is None or value <= self.le)
        )

    def validate(self, value: Any) -> float:
        """``float(value)`` if admissible, else ValueError naming the parameter."""
        try:
            number = float(value)
        except (TypeError, ValueError):
            raise ValueError(f"{self.label} must be a number, got {value!r}") from None
        if not self.admits(number):
            raise ValueError(f"{self.label} must be {self.constraint()}, got {number!r}")
        return number


_SPEC_KEY = "shells.law_parameter"


def parameter(
    default: float | None = None,
    description: str = "",
    *,
    symbol: str = "",
    gt: float | None = None,
    ge: float | None = None,
    lt: float | None = None,
    le: float | None = None,
    flag: str | None = None,
) -> Any:
    """Declare a numeric parameter of a law: a dataclass field carrying a :class:`ParameterSpec`.

    Use as a class attribute of a ``@dataclass(frozen=True)`` subclass of :class:`Law`::

        poisson: float = parameter(0.5, "2D Poisson ratio of the skin", symbol="2D Poisson ratio", gt=-1, lt=1)

    The declarations, in field order after ``alpha``, give ``parameter_names`` and the order
    of :meth:`Law.parameter_vector` (i.e. of ``params`` in ``stress_expr``).  ``default=None``
    makes the parameter required.
    """
    spec = ParameterSpec("", default, description, symbol, gt, ge, lt, le, flag)
    if default is None:
        return dataclasses.field(metadata={_SPEC_KEY: spec})
    return dataclasses.field(default=default, metadata={_SPEC_KEY: spec})


class NoClosedForm(NotImplementedError, ValueError):
    """The law does not define this closed form (``shells.analytic`` then computes it numerically)."""


#: the optional closed-form methods of a law (see :meth:`Law.has_closed_form`)
CLOSED_FORMS = (
    "sphere_tension",
    "sphere_tension_derivative",
    "sphere_critical_area_stretch",
    "sphere_max_pressure_area_stretch",
    "annex_tension",
    "annex_first_order_tension",
    "max_apex_tension",
)

# ============================================================================ registry
#: registered laws by name, in the order of definition (filled when a named Law subclass is created)
LAW_NAMES: dict[str, type[Law]] = {}
_ALIASES: dict[str, str] = {}


def _normalise(name: str) -> str:
    return name.strip().lower().replace("_", "-")


def _register(cls: type[Law]) -> None:
    name = cls.name
    if not isinstance(name, str) or not name or _normalise(name) != name:
        raise TypeError(f"{cls.__qualname__}.name must be a lower-case name with hyphens (e.g. 'neo-hooke'), got {name!r}")
    aliases = tuple(_normalise(a) for a in cls.__dict__.get("aliases", ()))
    previous = LAW_NAMES.get(name)
    redefinition = previous is not None and (previous.__module__, previous.__qualname__) == (cls.__module__, cls.__qualname__)
    if redefinition:
        unregister_law(name)
    for key in (name, *aliases):
        owner_name = key if key in LAW_NAMES else _ALIASES.get(key)
        if owner_name is not None:
            owner = LAW_NAMES[owner_name]
            raise TypeError(
                f"cannot register {cls.__qualname__}: the law name {key!r} is already taken by "
                f"{owner.__module__}.{owner.__qualname__} (shells.laws.unregister_law removes it)"
            )
    LAW_NAMES[name] = cls
    for alias in aliases:
        _ALIASES[alias] = name


def unregister_law(name: str) -> type[Law]:
    """Remove a law (and its aliases) from the registry; returns its class."""
    key = _normalise(name)
    key = _ALIASES.get(key, key)
    if key not in LAW_NAMES:
        raise ValueError(f"unknown model {name!r}; choose one of {sorted(LAW_NAMES)}")
    cls = LAW_NAMES.pop(key)
    for alias in [a for a, target in _ALIASES.items() if target == key]:
        del _ALIASES[alias]
    return cls


def law_class(name: str) -> type[Law]:
    """The law class registered under ``name`` or one of its aliases (case, '_' and '-' ignored)."""
    key = _normalise(name)
    key = _ALIASES.get(key, key)
    if key not in LAW_NAMES:
        raise ValueError(f"unknown model {name!r}; choose one of {sorted(LAW_NAMES)}")
    return LAW_NAMES[key]


def law_from_name(name: str, alpha: float, **kwargs) -> Law:
    """Build a law from its name (``'neo-hooke'``, ``'gibbs'``, ...) and parameters."""
    cls = law_class(name)
    try:
        return cls(alpha=alpha, **kwargs)
    except TypeError as exc:
        raise ValueError(f"bad parameters for model {cls.name!r}: {exc}") from None


def law_from_attrs(attrs) -> Law:
    """Rebuild a law from :meth:`Law.attrs` (e.g. a dataset's attributes; other keys are ignored)."""
    cls = law_class(str(attrs["model"]))
    params = {n: attrs[n] for n in cls.parameter_names if n in attrs}
    if "alpha" not in params:
        raise ValueError(f"attrs of model {cls.name!r} have no 'alpha'")
    return law_from_name(cls.name, **params)


def _own_parameters(cls: type) -> tuple[ParameterSpec, ...]:
    """The ParameterSpecs declared in the body of ``cls`` (fields made by :func:`parameter`)."""
    own = []
    for attr, value in list(cls.__dict__.items()):
        if isinstance(value, dataclasses.Field) and _SPEC_KEY in value.metadata:
            spec = dataclasses.replace(value.metadata[_SPEC_KEY], name=attr)
            if spec.default is not None and not spec.admits(float(spec.default)):
                raise TypeError(f"{cls.__qualname__}: the default of {attr} violates its bounds ({spec.constraint()})")
            own.append(spec)
    return tuple(own)


def _all_parameters(cls: type) -> tuple[ParameterSpec, ...]:
    specs: dict[str, ParameterSpec] = {}
    for base in reversed(cls.__mro__):
        for spec in base.__dict__.get("_own_parameters", ()):
            specs[spec.name] = spec  # a redeclaration keeps its place (as dataclass fields do)
    return tuple(specs.values())


# ============================================================================ base class
@dataclass(frozen=True)
class Law:
    """Base class of constitutive laws.

    Subclasses are frozen dataclasses; a subclass with its own ``name`` is registered.

    Attributes
    ----------
    alpha : float
        Elastocapillary number K/gamma0 (> 0), the small-strain dilational modulus.
    """

    alpha: float = parameter(
        None, "elastocapillary number K/gamma0, the small-strain dilational modulus",
        symbol="elastocapillary number K/gamma0", gt=0.0,
    )
    name: ClassVar[str] = "law"
    #: other names accepted by law_from_name (normalised: case, '_' and '-' are ignored)
    aliases: ClassVar[tuple[str, ...]] = ()
    #: True when the tension depends on the local stretches (False for Gibbs).
    local: ClassVar[bool] = True
    #: number of extra algebraic unknowns per collocation point (e.g. C33 for finite G/Lambda)
    n_aux: ClassVar[int] = 0
    #: names of the auxiliary unknowns in the shape model (default aux0, aux1, ...)
    aux_names: ClassVar[tuple[str, ...]] = ()
    #: the declared parameters (alpha first), built from the parameter() fields
    parameters: ClassVar[tuple[ParameterSpec, ...]] = ()
    #: names of the numeric parameters, in the order of :meth:`parameter_vector`
    parameter_names: ClassVar[tuple[str, ...]] = ("alpha",)
    _own_parameters: ClassVar[tuple[ParameterSpec, ...]] = ()
    _fields_checked: ClassVar[bool] = False

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        stated = cls.__dict__.get("parameter_names")
        if "parameters" in cls.__dict__:
            raise TypeError(f"{cls.__qualname__}: parameters are declared as fields with shells.laws.parameter(...)")
        cls._own_parameters = _own_parameters(cls)
        cls.parameters = _all_parameters(cls)
        cls.parameter_names = tuple(p.name for p in cls.parameters)
        if stated is not None and tuple(stated) != cls.parameter_names:
            raise TypeError(
                f"{cls.__qualname__}: parameter_names {tuple(stated)} differ from the fields declared with "
                f"shells.laws.parameter(...) {cls.parameter_names}; declare each parameter with parameter() "
                "(parameter_names is derived from them)"
            )
        if any(k in cls.__dict__ for k in ("stress_expr", "tension", "aux_residual", "aux_values")):
            # the stresses are redefined here: closed forms inherited from a parent no longer apply
            for hook in CLOSED_FORMS:
                if hook not in cls.__dict__ and getattr(cls, hook) is not getattr(Law, hook):
                    setattr(cls, hook, getattr(Law, hook))
        if "name" in cls.__dict__:
            if cls.local and cls.stress_expr is Law.stress_expr:
                raise TypeError(f"the local law {cls.__qualname__} must define stress_expr(lambda_s, lambda_phi, params, aux)")
            if not cls.local and cls.tension is Law.tension:
                raise TypeError(f"the global law {cls.__qualname__} must define tension(area_stretch, params)")
            if cls.n_aux and (cls.aux_residual is Law.aux_residual or cls.aux_values is Law.aux_values):
                raise TypeError(f"{cls.__qualname__} has n_aux = {cls.n_aux}: it must define aux_residual and aux_values")
            _register(cls)

    def __post_init__(self):
        cls = type(self)
        if not cls.__dict__.get("_fields_checked"):
            fields = {f.name for f in dataclasses.fields(self)}
            missing = [n for n in cls.parameter_names if n not in fields]
            if missing:
                raise TypeError(f"{cls.__qualname__}: parameters {missing} are not fields; decorate the class with @dataclass(frozen=True)")
            undeclared = sorted(fields - set(cls.parameter_names))
            if undeclared:
                raise TypeError(f"{cls.__qualname__}: fields {undeclared} must be declared with shells.laws.parameter(...)")
            cls._fields_checked = True
        for spec in cls.parameters:
            object.__setattr__(self, spec.name, spec.validate(getattr(self, spec.name)))

    # ----------------------------------------------------------------- parameters
    def parameter_vector(self) -> np.ndarray:
        """Numeric parameters, shape (len(parameter_names),)."""
        return np.array([getattr(self, n) for n in self.parameter_names], dtype=float)

    def attrs(self) -> dict:
        """Metadata for datasets: the law name and its parameters."""
        out: dict[str, Any] = {"model": self.name}
        out.update({n: float(getattr(self, n)) for n in self.parameter_names})
        return out

    # ----------------------------------------------------------------- definition of the law
    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        """Tensions (sigma_s, sigma_phi) from the stretches; NumPy or CasADi expressions (local laws)."""
        raise NotImplementedError(f"{type(self).__qualname__} defines no stress_expr")

    def tension(self, area_stretch, params=None):
        """Uniform tension from the area stretch; NumPy or CasADi expressions (global laws only)."""
        raise TypeError(f"the {self.name} law is local: its tensions are stress_expr(lambda_s, lambda_phi, params, aux)")

    def aux_residual(self, lambda_s, lambda_phi, params, aux):
        """Residuals defining the auxiliary unknowns (empty for most laws)."""
        return []

    def aux_guess(self, lambda_s, lambda_phi):
        """A starting value of the auxiliary unknowns, shape (n_aux, ...)."""
        return self.aux_values(lambda_s, lambda_phi)

    def aux_values(self, lambda_s, lambda_phi):
        """Exact auxiliary values for given stretches (NumPy), shape (n_aux, ...)."""
        return np.zeros((0,) + np.shape(lambda_s))

    def stresses(self, lambda_s, lambda_phi):
        """Numeric tensions (sigma_s, sigma_phi) for array-like stretches."""
        ls = np.asarray(lambda_s, dtype=float)
        lp = np.asarray(lambda_phi, dtype=float)
        aux = self.aux_values(ls, lp) if self.n_aux else None
        return self.stress_expr(ls, lp, self.parameter_vector(), aux)

    def sphere_tension_from_area(self, area_stretch):
        """Isotropic tension sigma_hat as a function of the area stretch lambda_A = A/A0."""
        return self.sphere_tension(np.sqrt(np.asarray(area_stretch, dtype=float)))

    # ----------------------------------------------------------------- closed forms (optional)
    @classmethod
    def has_closed_form(cls, quantity: str) -> bool:
        """True when the law defines the closed form ``quantity`` (one of :data:`CLOSED_FORMS`)."""
        if quantity not in CLOSED_FORMS:
            raise ValueError(f"unknown closed form {quantity!r}; choose one of {CLOSED_FORMS}")
        return getattr(cls, quantity) is not getattr(Law, quantity)

    def _no_closed_form(self, quantity: str) -> NoClosedForm:
        return NoClosedForm(f"no closed form of {quantity} for the law {self.name!r}; use shells.analytic (method='numeric')")

    def sphere_tension(self, radial_stretch):
        """Isotropic tension sigma_hat of a sphere stretched by lambda = R/R0.

        Generic: the law's stresses at lambda_s = lambda_phi = lambda (``tension(lambda^2)`` for
        a global law); laws override it with their closed form.
        """
        lam = np.asarray(radial_stretch, dtype=float)
        if not self.local:
            return self.tension(lam ** 2)
        return self.stresses(lam, lam)[0]

    def sphere_tension_derivative(self, area_stretch):
        """Closed form of d sigma_hat / d lambda_A of a sphere (NumPy, any shape)."""
        raise self._no_closed_form("sphere_tension_derivative")

    def sphere_critical_area_stretch(self) -> float:
        """Closed form of the sphere critical area stretch (sigma_hat = 0); nan when it does not exist."""
        raise self._no_closed_form("sphere_critical_area_stretch")

    def sphere_max_pressure_area_stretch(self) -> float:
        """Closed form of the area stretch of the sphere pressure maximum; nan when there is none."""
        raise self._no_closed_form("sphere_max_pressure_area_stretch")

    def annex_tension(self, radial_stretch, xi):
        """Tension of a spherical sector of radius lambda = R/R0 and geometric factor xi (lambda_A = lambda^2 xi).

        Generic: ``sphere_tension_from_area(lambda^2 xi)``; laws override it with the paper's
        annex form (Table 2).
        """
        lam = np.asarray(radial_stretch, dtype=float)
        return np.asarray(self.sphere_tension_from_area(lam ** 2 * xi), dtype=float)

    def annex_first_order_tension(self, radial_stretch, xi):
        """The paper's first-order sector tension sigma_sphere(lambda) + alpha (xi - 1) lambda (Hooke only)."""
        raise self._no_closed_form("annex_first_order_tension (the paper's first-order form, Hooke law only)")

    def max_apex_tension(self) -> float:
        """Supremum of the isotropic tension over all stretches (np.inf if unbounded or unknown)."""
        return np.inf


Law._own_parameters = tuple(
    dataclasses.replace(f.metadata[_SPEC_KEY], name=f.name) for f in dataclasses.fields(Law) if _SPEC_KEY in f.metadata
)
Law.parameters = _all_parameters(Law)
Law.parameter_names = tuple(p.name for p in Law.parameters)

# ============================================================================ laws
@dataclass(frozen=True)
class Gibbs(Law):
    """Gibbs elasticity: isotropic uniform tension sigma = 1 + alpha ln(A/A0) (paper Eq. GibbsND).

    A global coupling: the tension depends on the total area only; the shape is a spherical
    sector on a capillary (an exact solution of the shape equations).
    """

    name: ClassVar[str] = "gibbs"
    local: ClassVar[bool] = False

    def tension(self, area_stretch, params=None):
        alpha = self.alpha if params is None else params[0]
        return 1.0 + alpha * _log(area_stretch)

    def stresses(self, lambda_s, lambda_phi):
        raise TypeError("the Gibbs law is not local: use Gibbs.tension(area_stretch)")

    # closed forms (paper Table 1 row "Gibbs", annex Eq. GibbsNeedle)
    def sphere_tension(self, radial_stretch):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + 2.0 * self.alpha * np.log(lam)

    def sphere_tension_derivative(self, area_stretch):  # sigma = 1 + alpha ln x
        return self.alpha / area_stretch

    def sphere_critical_area_stretch(self) -> float:  # 1 + alpha ln x = 0
        return math.exp(-1.0 / self.alpha)

    def sphere_max_pressure_area_stretch(self) -> float:
        # d/dx[(1 + alpha ln x) x^-1/2] = 0 -> 1 + alpha ln x = 2 alpha
        return math.exp(2.0 - 1.0 / self.alpha)

    def annex_tension(self, radial_stretch, xi):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + 2.0 * self.alpha * np.log(lam) + self.alpha * np.log(xi)

    def max_apex_tension(self) -> float:
        return np.inf


@dataclass(frozen=True)
class NeoHooke(Law):
    """Incompressible neo-Hookean skin on a liquid interface (the paper's shape-equation law).

    sigma_{s,phi} = 1 + G h0 (lambda_{s,phi}/lambda_{phi,s} - 1/(lambda_s lambda_phi)^3),
    with G h0 = alpha / 3 (paper Eqs. alphaNH, NeoHookeTension and Sec. 3.2 with
    C33 = 1/det C).
    """

    name: ClassVar[str] = "neo-hooke"
    aliases: ClassVar[tuple[str, ...]] = ("neohooke", "nh")

    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        shear = params[0] / 3.0  # G h0 / gamma0
        inv_j3 = 1.0 / (lambda_s * lambda_phi) ** 3
        return (
            1.0 + shear * (lambda_s / lambda_phi - inv_j3),
            1.0 + shear * (lambda_phi / lambda_s - inv_j3),
        )

    # closed forms (paper Table 1 row "Neo-Hooke", annex Eq. NeoHookeNeedleAnnexe1)
    def sphere_tension(self, radial_stretch):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + self.alpha / 3.0 * (1.0 - lam ** -6.0)

    def sphere_tension_derivative(self, area_stretch):  # sigma = 1 + alpha/3 (1 - x^-3)
        return self.alpha * area_stretch ** -4.0

    def sphere_critical_area_stretch(self) -> float:  # 1 + alpha/3 (1 - x^-3) = 0
        a = self.alpha
        return (a / (a + 3.0)) ** (1.0 / 3.0)

    def sphere_max_pressure_area_stretch(self) -> float:
        # alpha x^-3 - (1 + alpha/3)/2 + alpha/6 x^-3 = 0
        a = self.alpha
        return (7.0 * a / (a + 3.0)) ** (1.0 / 3.0)

    def annex_tension(self, radial_stretch, xi):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + self.alpha / 3.0 * (1.0 - lam ** -6.0 * xi ** -3.0)

    def max_apex_tension(self) -> float:
        return 1.0 + self.alpha / 3.0


@dataclass(frozen=True)
class CompressibleNeoHooke(Law):
    """Compressible neo-Hookean skin under plane stress with finite G/Lambda (paper App. A.2).

    W_2D = (G h0 / 2) (tr C + C33 + (G/Lambda) C33^2), where the thickness stretch C33 solves
    ln(C33 det C) = 2 (G/Lambda) (1 - C33)  (paper Eq. JC332; C33 = W(.)/(2G/Lambda) with
    Lambert's W).  Tensions: sigma_{s,phi} = 1 + G h0 (lambda_{s,phi}/lambda_{phi,s}
    - C33 / (lambda_s lambda_phi)).  The skin shear modulus is fixed by the small-strain
    dilational modulus alpha: G h0 = alpha (1 + 2 g) / (3 + 2 g) with g = G/Lambda
    (derivation in docs/errata.md); g -> 0 is the incompressible :class:`NeoHooke`.
    C33 is an extra algebraic unknown in the shape equations.  No closed form of the sphere
    critical stretch or maximum: ``shells.analytic`` computes them numerically.
    """

    shear_to_lame: float = parameter(0.1, "G/Lambda of the compressible neo-Hooke skin", symbol="G/Lambda", ge=0.0)
    name: ClassVar[str] = "compressible-neo-hooke"
    aliases: ClassVar[tuple[str, ...]] = ("compressible-neohooke",)
    n_aux: ClassVar[int] = 1
    aux_names: ClassVar[tuple[str, ...]] = ("c33",)

    @staticmethod
    def skin_shear(alpha, g):
        """G h0 / gamma0 for dilational modulus alpha and G/Lambda = g."""
        return alpha * (1.0 + 2.0 * g) / (3.0 + 2.0 * g)

    def thickness_c33(self, det_c):
        """C33 as a function of det C (NumPy), by Lambert's W (paper App. A.2)."""
        from scipy.special import lambertw

        det_c = np.asarray(det_c, dtype=float)
        g = self.shear_to_lame
        if g == 0.0:
            return 1.0 / det_c
        # C33 = W(2 g e^{2g} / D) / (2 g)  (overflows only for det C < ~1e-300)
        arg = 2.0 * g * np.exp(2.0 * g) / det_c
        return np.real(lambertw(arg)) / (2.0 * g)

    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        alpha, g = params[0], params[1]
        shear = self.skin_shear(alpha, g)
        if aux is None:
            raise ValueError("the compressible neo-Hooke law needs the thickness stretch C33 (aux) for its tensions")
        c33 = aux[0]
        j = lambda_s * lambda_phi
        return (
            1.0 + shear * (lambda_s / lambda_phi - c33 / j),
            1.0 + shear * (lambda_phi / lambda_s - c33 / j),
        )

    def aux_residual(self, lambda_s, lambda_phi, params, aux):
        g = params[1]
        c33 = aux[0]
        return [_log(c33) + 2.0 * _log(lambda_s * lambda_phi) - 2.0 * g * (1.0 - c33)]

    def aux_values(self, lambda_s, lambda_phi):
        det_c = (np.asarray(lambda_s) * np.asarray(lambda_phi)) ** 2
        return self.thickness_c33(det_c)[None, ...]

    aux_guess = aux_values

    # closed forms
    def sphere_tension_derivative(self, area_stretch):
        # sigma = 1 + G h0 (1 - C33/x), with ln C33 + 2 ln x = 2 g (1 - C33) (det C = x^2);
        # implicit differentiation: dC33/dx = -2 C33 / (x (1 + 2 g C33)).
        x = area_stretch
        g = self.shear_to_lame
        shear = self.skin_shear(self.alpha, g)
        c33 = self.thickness_c33(x ** 2)
        return shear * c33 / x ** 2 * (1.0 + 2.0 / (1.0 + 2.0 * g * c33))

    def max_apex_tension(self) -> float:
        return 1.0 + self.skin_shear(self.alpha, self.shear_to_lame)


@dataclass(frozen=True)
class Hooke(Law):
    """The paper's linear (Hookean) skin: sigma = 1 + 2 alpha (lambda - 1) for spheres (Eq. HookeTension).

    Anisotropic form (2D linear elasticity with dilational modulus K = alpha and shear
    modulus mu = shear_ratio * alpha):
    sigma_s = 1 + (K + mu)(lambda_s - 1) + (K - mu)(lambda_phi - 1), and s <-> phi.
    The default shear_ratio = 1/3 is the small-strain limit of the incompressible neo-Hookean
    skin (K = 3 G h0, mu = G h0).  Not to be confused with :class:`NonlinearHooke`.
    """

    shear_ratio: float = parameter(1.0 / 3.0, "shear-to-dilational modulus ratio mu/K of the Hookean skin", symbol="mu/K", gt=0.0)
    name: ClassVar[str] = "hooke"

    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        k, mu = params[0], params[0] * params[1]
        es, ep = lambda_s - 1.0, lambda_phi - 1.0
        return 1.0 + (k + mu) * es + (k - mu) * ep, 1.0 + (k + mu) * ep + (k - mu) * es

    # closed forms (paper Eq. HookeTension; Table 1 row "Hooke" re-derived, docs/errata.md (a))
    def sphere_tension(self, radial_stretch):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + 2.0 * self.alpha * (lam - 1.0)

    def sphere_tension_derivative(self, area_stretch):  # sigma = 1 + 2 alpha (sqrt x - 1)
        return self.alpha / np.sqrt(area_stretch)

    def sphere_critical_area_stretch(self) -> float:  # 1 + 2 alpha (sqrt x - 1) = 0, needs alpha > 1/2
        a = self.alpha
        return (1.0 - 0.5 / a) ** 2 if a > 0.5 else math.nan

    def sphere_max_pressure_area_stretch(self) -> float:  # DeltaP = 2 alpha + (1 - 2 alpha)/sqrt(x): monotonic
        return math.nan

    def annex_tension(self, radial_stretch, xi):  # exact sector form (docs/errata.md (d))
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + 2.0 * self.alpha * (lam * np.sqrt(xi) - 1.0)

    def annex_first_order_tension(self, radial_stretch, xi):  # annex Eq. HookeNeedleAnnexe3, Table 2
        lam = np.asarray(radial_stretch, dtype=float)
        return np.asarray(self.sphere_tension(lam), dtype=float) + self.alpha * (xi - 1.0) * lam


@dataclass(frozen=True)
class NonlinearHooke(Law):
    """Hookean skin of the capsule-elastometry shape-equation codes (Knoche et al. 2013).

    sigma_s = 1 + Y/(1 - nu^2) (1/lambda_phi) ((lambda_s - 1) + nu (lambda_phi - 1)), s <-> phi,
    the Cauchy tension of W = Y/(2(1-nu^2)) (e_s^2 + 2 nu e_s e_phi + e_phi^2), e = lambda - 1.
    With K = Y / (2 (1 - nu)) = alpha, a sphere has sigma = 1 + 2 alpha (1 - 1/lambda).
    """

    poisson: float = parameter(0.5, "2D Poisson ratio of the nonlinear Hooke skin", symbol="2D Poisson ratio", gt=-1.0, lt=1.0)
    name: ClassVar[str] = "nonlinear-hooke"

    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        alpha, nu = params[0], params[1]
        c = 2.0 * alpha / (1.0 + nu)  # Y / (1 - nu^2)
        es, ep = lambda_s - 1.0, lambda_phi - 1.0
        return 1.0 + c / lambda_phi * (es + nu * ep), 1.0 + c / lambda_s * (ep + nu * es)

    # closed forms (not in the paper; docs/errata.md (a))
    def sphere_tension(self, radial_stretch):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + 2.0 * self.alpha * (1.0 - 1.0 / lam)

    def sphere_tension_derivative(self, area_stretch):  # sigma = 1 + 2 alpha (1 - x^-1/2)
        return self.alpha * area_stretch ** -1.5

    def sphere_critical_area_stretch(self) -> float:  # 1 + 2 alpha (1 - 1/lambda) = 0 -> lambda = 2 alpha/(1 + 2 alpha)
        a = self.alpha
        return (2.0 * a / (1.0 + 2.0 * a)) ** 2

    def sphere_max_pressure_area_stretch(self) -> float:
        # DeltaP = (1 + 2a)/lambda - 2a/lambda^2 -> lambda = 4a/(1 + 2a)
        a = self.alpha
        return (4.0 * a / (1.0 + 2.0 * a)) ** 2

    def max_apex_tension(self) -> float:
        return 1.0 + 2.0 * self.alpha
