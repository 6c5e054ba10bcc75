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
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

import casadi as ca
import numpy as np

__all__ = [
    "Law",
    "Gibbs",
    "NeoHooke",
    "CompressibleNeoHooke",
    "Hooke",
    "NonlinearHooke",
    "law_from_name",
    "LAW_NAMES",
]


def _is_symbolic(*xs) -> bool:
    return any(isinstance(x, (ca.SX, ca.MX, ca.DM)) for x in xs)


def _log(x):
    return ca.log(x) if _is_symbolic(x) else np.log(x)


def _check_positive(name: str, value: float) -> float:
    value = float(value)
    if not np.isfinite(value) or value <= 0.0:
        raise ValueError(f"{name} must be a finite number > 0, got {value!r}")
    return value


@dataclass(frozen=True)
class Law:
    """Base class of constitutive laws.

    Attributes
    ----------
    alpha : float
        Elastocapillary number K/gamma0 (> 0), the small-strain dilational modulus.
    """

    alpha: float
    name: ClassVar[str] = "law"
    #: True when the tension depends on the local stretches (False for Gibbs).
    local: ClassVar[bool] = True
    #: number of extra algebraic unknowns per collocation point (e.g. C33 for finite G/Lambda)
    n_aux: ClassVar[int] = 0
    #: names of the numeric parameters, in the order of :meth:`parameter_vector`
    parameter_names: ClassVar[tuple[str, ...]] = ("alpha",)

    def __post_init__(self):
        object.__setattr__(self, "alpha", _check_positive("alpha (elastocapillary number K/gamma0)", self.alpha))

    # ----------------------------------------------------------------- parameters
    def parameter_vector(self) -> np.ndarray:
        """Numeric parameters, shape (len(parameter_names),)."""
        return np.array([getattr(self, n) for n in self.parameter_names], dtype=float)

    def attrs(self) -> dict:
        """Metadata for datasets: the law name and its parameters."""
        out = {"model": self.name}
        out.update({n: float(getattr(self, n)) for n in self.parameter_names})
        return out

    # ----------------------------------------------------------------- local stresses
    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        """Tensions (sigma_s, sigma_phi) from the stretches; NumPy or CasADi expressions."""
        raise NotImplementedError

    def aux_residual(self, lambda_s, lambda_phi, params, aux):
        """Residuals defining the auxiliary unknowns (empty for most laws)."""
        return []

    def aux_guess(self, lambda_s, lambda_phi):
        """A starting value of the auxiliary unknowns, shape (n_aux, ...)."""
        return np.zeros((0,) + np.shape(lambda_s))

    def aux_values(self, lambda_s, lambda_phi):
        """Exact auxiliary values for given stretches (NumPy)."""
        return self.aux_guess(lambda_s, lambda_phi)

    def stresses(self, lambda_s, lambda_phi):
        """Numeric tensions (sigma_s, sigma_phi) for array-like stretches."""
        ls = np.asarray(lambda_s, dtype=float)
        lp = np.asarray(lambda_phi, dtype=float)
        aux = self.aux_values(ls, lp) if self.n_aux else None
        return self.stress_expr(ls, lp, self.parameter_vector(), aux)

    # ----------------------------------------------------------------- spheres
    def sphere_tension(self, radial_stretch):
        """Isotropic tension sigma_hat of a sphere stretched by lambda = R/R0."""
        lam = np.asarray(radial_stretch, dtype=float)
        return self.stresses(lam, lam)[0]

    def sphere_tension_from_area(self, area_stretch):
        """Isotropic tension sigma_hat as a function of the area stretch lambda_A = A/A0."""
        return self.sphere_tension(np.sqrt(np.asarray(area_stretch, dtype=float)))

    def max_apex_tension(self) -> float:
        """Supremum of the isotropic tension over all stretches (np.inf if unbounded)."""
        return np.inf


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

    def sphere_tension(self, radial_stretch):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + 2.0 * self.alpha * np.log(lam)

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

    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        shear = params[0] / 3.0  # G h0 / gamma0
        inv_j3 = 1.0 / (lambda_s * lambda_phi) ** 3
        return (
            1.0 + shear * (lambda_s / lambda_phi - inv_j3),
            1.0 + shear * (lambda_phi / lambda_s - inv_j3),
        )

    def sphere_tension(self, radial_stretch):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + self.alpha / 3.0 * (1.0 - lam ** -6.0)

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
    C33 is an extra algebraic unknown in the shape equations.
    """

    shear_to_lame: float = 0.1
    name: ClassVar[str] = "compressible-neo-hooke"
    n_aux: ClassVar[int] = 1
    parameter_names: ClassVar[tuple[str, ...]] = ("alpha", "shear_to_lame")

    def __post_init__(self):
        super().__post_init__()
        g = float(self.shear_to_lame)
        if not np.isfinite(g) or g < 0.0:
            raise ValueError(f"shear_to_lame (G/Lambda) must be >= 0, got {g!r}")
        object.__setattr__(self, "shear_to_lame", g)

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

    shear_ratio: float = 1.0 / 3.0
    name: ClassVar[str] = "hooke"
    parameter_names: ClassVar[tuple[str, ...]] = ("alpha", "shear_ratio")

    def __post_init__(self):
        super().__post_init__()
        object.__setattr__(self, "shear_ratio", _check_positive("shear_ratio (mu/K)", self.shear_ratio))

    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        k, mu = params[0], params[0] * params[1]
        es, ep = lambda_s - 1.0, lambda_phi - 1.0
        return 1.0 + (k + mu) * es + (k - mu) * ep, 1.0 + (k + mu) * ep + (k - mu) * es

    def sphere_tension(self, radial_stretch):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + 2.0 * self.alpha * (lam - 1.0)


@dataclass(frozen=True)
class NonlinearHooke(Law):
    """Hookean skin of the capsule-elastometry shape-equation codes (Knoche et al. 2013).

    sigma_s = 1 + Y/(1 - nu^2) (1/lambda_phi) ((lambda_s - 1) + nu (lambda_phi - 1)), s <-> phi,
    the Cauchy tension of W = Y/(2(1-nu^2)) (e_s^2 + 2 nu e_s e_phi + e_phi^2), e = lambda - 1.
    With K = Y / (2 (1 - nu)) = alpha, a sphere has sigma = 1 + 2 alpha (1 - 1/lambda).
    """

    poisson: float = 0.5
    name: ClassVar[str] = "nonlinear-hooke"
    parameter_names: ClassVar[tuple[str, ...]] = ("alpha", "poisson")

    def __post_init__(self):
        super().__post_init__()
        nu = float(self.poisson)
        if not (-1.0 < nu < 1.0):
            raise ValueError(f"poisson (2D Poisson ratio) must lie in (-1, 1), got {nu!r}")
        object.__setattr__(self, "poisson", nu)

    def stress_expr(self, lambda_s, lambda_phi, params, aux=None):
        alpha, nu = params[0], params[1]
        c = 2.0 * alpha / (1.0 + nu)  # Y / (1 - nu^2)
        es, ep = lambda_s - 1.0, lambda_phi - 1.0
        return 1.0 + c / lambda_phi * (es + nu * ep), 1.0 + c / lambda_s * (ep + nu * es)

    def sphere_tension(self, radial_stretch):
        lam = np.asarray(radial_stretch, dtype=float)
        return 1.0 + 2.0 * self.alpha * (1.0 - 1.0 / lam)

    def max_apex_tension(self) -> float:
        return 1.0 + 2.0 * self.alpha


LAW_NAMES = {
    cls.name: cls for cls in (Gibbs, NeoHooke, CompressibleNeoHooke, Hooke, NonlinearHooke)
}


def law_from_name(name: str, alpha: float, **kwargs) -> Law:
    """Build a law from its name (``'neo-hooke'``, ``'gibbs'``, ...) and parameters."""
    key = name.strip().lower().replace("_", "-")
    aliases = {"neohooke": "neo-hooke", "nh": "neo-hooke", "compressible-neohooke": "compressible-neo-hooke"}
    key = aliases.get(key, key)
    if key not in LAW_NAMES:
        raise ValueError(f"unknown model {name!r}; choose one of {sorted(LAW_NAMES)}")
    try:
        return LAW_NAMES[key](alpha=alpha, **kwargs)
    except TypeError as exc:
        raise ValueError(f"bad parameters for model {key!r}: {exc}") from None
