"""Tensions of the shipped laws derived in the tests from their strain energies, not from shells.laws.

A second route for the tests of ``shells.laws`` and ``shells.analytic``: each law is written
here from its physical definition (an energy per reference area, or the surface energy of
the Gibbs law), and tensions are obtained by numerical differentiation (central differences
with one Richardson step, error ~1e-11 relative), so that a wrong closed form or a wrong
``stress_expr`` in the package disagrees with it.  Units: gamma0 = 1, R0 = 1, alpha = K/gamma0.

* hyperelastic skins (neo-Hooke, compressible neo-Hooke, nonlinear Hooke): the Cauchy tension
  is sigma_s = 1 + (1/lambda_phi) dW/dlambda_s (force per deformed length);
* the paper's Hooke law is geometrically linear: sigma_s = 1 + dW/de_s of the 2D linear-elastic
  energy W = K/2 (e_s + e_phi)^2 + mu/2 (e_s - e_phi)^2, e = lambda - 1;
* Gibbs: the surface energy E(A) = A + alpha (A ln(A/A0) - A) of the whole interface,
  sigma = dE/dA (uniform and isotropic).
"""
from __future__ import annotations

import math

import numpy as np
from scipy.optimize import brentq


def derivative(f, t: float, rel_step: float = 1e-3, scale: float = 0.0) -> float:
    """df/dt by central differences with one Richardson extrapolation (error O(h^4)).

    The step is rel_step * max(|t|, scale) (``scale`` for arguments near 0, e.g. strains).
    """
    h = rel_step * max(abs(t), scale)
    d1 = (f(t + h) - f(t - h)) / (2.0 * h)
    d2 = (f(t + 0.5 * h) - f(t - 0.5 * h)) / h
    return (4.0 * d2 - d1) / 3.0


# ----------------------------------------------------------------- energies per reference area
def w_neo_hooke(alpha, ls, lp):
    """Incompressible neo-Hookean membrane, G h0 = alpha/3: W = G h0/2 (ls^2 + lp^2 + (ls lp)^-2 - 3)."""
    return alpha / 6.0 * (ls ** 2 + lp ** 2 + (ls * lp) ** -2 - 3.0)


def thickness_c33(g, ls, lp):
    """C33 minimising the compressible neo-Hookean energy (plane stress), by root finding."""
    if g == 0.0:
        return 1.0 / (ls * lp) ** 2

    def stationarity(c):  # d/dC33 of [C33/2 - ln J + (ln J)^2/(2g)], J = ls lp sqrt(C33)
        return c - 1.0 + math.log(ls * lp * math.sqrt(c)) / g

    return brentq(stationarity, 1e-300, 1e6, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)


def w_compressible_neo_hooke(alpha, g, ls, lp):
    """W = h0 [G/2 (I1 - 3) - G ln J + Lambda/2 (ln J)^2] at the plane-stress C33, g = G/Lambda.

    G h0 = alpha (1 + 2g)/(3 + 2g) makes the small-strain dilational modulus alpha (docs/errata.md (f)).
    """
    gh = alpha * (1.0 + 2.0 * g) / (3.0 + 2.0 * g)
    c33 = thickness_c33(g, ls, lp)
    if g == 0.0:
        return gh / 2.0 * (ls ** 2 + lp ** 2 + c33 - 3.0)
    log_j = math.log(ls * lp * math.sqrt(c33))
    return gh * (0.5 * (ls ** 2 + lp ** 2 + c33 - 3.0) - log_j + log_j ** 2 / (2.0 * g))


def w_nonlinear_hooke(alpha, nu, ls, lp):
    """W = Y/(2(1 - nu^2)) (e_s^2 + 2 nu e_s e_phi + e_phi^2) with K = Y/(2(1 - nu)) = alpha."""
    es, ep = ls - 1.0, lp - 1.0
    return alpha / (1.0 + nu) * (es ** 2 + 2.0 * nu * es * ep + ep ** 2)


def w_linear(alpha, shear_ratio, es, ep):
    """2D linear-elastic energy with dilational modulus K = alpha and shear modulus mu = shear_ratio alpha."""
    return alpha / 2.0 * (es + ep) ** 2 + shear_ratio * alpha / 2.0 * (es - ep) ** 2


def gibbs_surface_energy(alpha, area_stretch):
    """E(A)/A0 of a Gibbs interface, dE/dA = 1 + alpha ln(A/A0)."""
    x = area_stretch
    return x + alpha * (x * math.log(x) - x)


# ----------------------------------------------------------------- tensions
def tensions(law, ls: float, lp: float) -> tuple[float, float]:
    """(sigma_s, sigma_phi) of ``law`` (a shells law instance, read for its name and parameters only)."""
    name, alpha = law.name, law.alpha
    if name == "gibbs":
        s = derivative(lambda x: gibbs_surface_energy(alpha, x), ls * lp)
        return s, s
    if name == "hooke":
        r = law.shear_ratio
        return (1.0 + derivative(lambda e: w_linear(alpha, r, e, lp - 1.0), ls - 1.0, scale=1.0),
                1.0 + derivative(lambda e: w_linear(alpha, r, ls - 1.0, e), lp - 1.0, scale=1.0))
    if name == "neo-hooke":
        def w(a, b):
            return w_neo_hooke(alpha, a, b)
    elif name == "compressible-neo-hooke":
        def w(a, b):
            return w_compressible_neo_hooke(alpha, law.shear_to_lame, a, b)
    elif name == "nonlinear-hooke":
        def w(a, b):
            return w_nonlinear_hooke(alpha, law.poisson, a, b)
    else:
        raise KeyError(f"no strain energy for {name!r} in tests/law_energies.py")
    return (1.0 + derivative(lambda a: w(a, lp), ls) / lp,
            1.0 + derivative(lambda b: w(ls, b), lp) / ls)


def sphere_tension(law, area_stretch: float) -> float:
    """Isotropic tension of a sphere of area stretch x, from the energy."""
    lam = math.sqrt(area_stretch)
    return tensions(law, lam, lam)[0]


def sphere_tension_slope(law, area_stretch: float) -> float:
    """d sigma / d lambda_A of a sphere, differentiating the energy-derived tension again."""
    return derivative(lambda x: sphere_tension(law, x), area_stretch, rel_step=2e-3)
