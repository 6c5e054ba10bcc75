"""The axisymmetric shape equations of a droploon in undeformed arclength s0 (paper Sec. 3.2).

A *shape model* declares the unknowns that a law needs and nothing else:

* differential states ``x`` along s0;
* algebraic unknowns ``y`` at the collocation points (where the constitutive law must be
  inverted: lambda_s for a local law, plus C33 for a compressible skin);
* global unknowns ``g`` (the pressure, and for Gibbs the uniform tension and stretch).

With DP = 2 DeltaP_hat (pressure in units gamma0/R0), lambda_s = ds/ds0 and
lambda_phi = r/r0(s0), r0 = sin s0, the equations are (Eqs. shape_eqn_rz, shape_eqn_psi,
shape_eqn_taus, reparametrised by ds = lambda_s ds0):

    dr/ds0       = lambda_s cos psi
    dz/ds0       = lambda_s sin psi
    dpsi/ds0     = lambda_s (DP - sigma_phi sin(psi)/r) / sigma_s
    dsigma_s/ds0 = lambda_s cos(psi)/r (sigma_phi - sigma_s)

with the apex conditions r = z = psi = 0 and the rim condition r(L0) = rho.

The discretised states of r, z and psi are their *deviations from the reference sector*,
r - sin s0, z - (1 - cos s0) and psi - s0 (the functions ``full_states`` /
``reference_derivative`` convert).  The reference state lambda_A = 1 is then the exact
discrete solution (all deviations are the zero polynomial), and small deformations are
computed without cancellation against the O(1) reference shape.  The apex
(s0 = 0) is a regular singular point: the collocation points of Gauss-Legendre and Radau
schemes are interior or right end points, so the singular terms sin(psi)/r and
cos(psi)/r are never evaluated at s0 = 0, and the three apex conditions select the regular
solution (r, psi odd and z, sigma_s even in s0).  The measured order of convergence is
checked in the tests.
"""
from __future__ import annotations

import casadi as ca
import numpy as np

from .laws import Gibbs, Law

__all__ = ["LocalShapeModel", "GibbsShapeModel", "shape_model", "reference_states", "reference_derivative"]


def reference_states(s0, n_states):
    """(r0, z0, psi0[, 0...]) of the reference sphere at s0 (rows), for n_states rows."""
    ref = [ca.sin(s0), 1.0 - ca.cos(s0), s0]
    return ca.vertcat(*ref, *[ca.DM.zeros(1, s0.shape[1]) for _ in range(n_states - 3)])


def reference_derivative(s0, n_states):
    """d/ds0 of :func:`reference_states`."""
    ref = [ca.cos(s0), ca.sin(s0), ca.DM.ones(1, s0.shape[1])]
    return ca.vertcat(*ref, *[ca.DM.zeros(1, s0.shape[1]) for _ in range(n_states - 3)])


def reference_states_numpy(s0, n_states):
    """NumPy version of :func:`reference_states`, shape (n_states,) + s0.shape."""
    s0 = np.asarray(s0, dtype=float)
    rows = [np.sin(s0), 1.0 - np.cos(s0), s0] + [np.zeros_like(s0)] * (n_states - 3)
    return np.stack(rows)

TWO_PI = 2.0 * np.pi


class LocalShapeModel:
    """Shape equations for a local constitutive law (neo-Hooke, Hooke, ...).

    States x = (r, z, psi, sigma_s); algebraic y = (lambda_s, aux...); globals g = (DeltaP_hat,).
    """

    state_names = ("r", "z", "psi", "sigma_s")
    global_names = ("pressure",)

    def __init__(self, law: Law):
        law_type = type(law)
        self.law_type = law_type
        # the law's expressions take their numbers from the parameter vector, so any instance
        # of the type builds the same symbolic model
        self._law = law
        self.algebraic_names = ("lambda_s",) + tuple(f"aux{k}" for k in range(law_type.n_aux))
        self.n_law_params = len(law_type.parameter_names)

    # structural sizes
    @property
    def n_states(self) -> int:
        return len(self.state_names)

    @property
    def n_algebraic(self) -> int:
        return len(self.algebraic_names)

    @property
    def n_globals(self) -> int:
        return len(self.global_names)

    n_global_residuals = 0

    def tensions(self, x, y, s0, params):
        r = x[0, :]
        lambda_s = y[0, :]
        lambda_phi = r / ca.sin(s0)
        aux = [y[1 + k, :] for k in range(self.law_type.n_aux)] or None
        sigma_s, sigma_phi = self._law.stress_expr(lambda_s, lambda_phi, params, aux)
        return lambda_s, lambda_phi, sigma_s, sigma_phi, aux

    def dynamics(self, x, y, g, s0, params):
        """d x / d s0 and the algebraic residuals at the collocation points (rows: variables)."""
        r, psi, sigma_state = x[0, :], x[2, :], x[3, :]
        dp = 2.0 * g[0]
        lambda_s, lambda_phi, sigma_s, sigma_phi, aux = self.tensions(x, y, s0, params)
        cos_psi, sin_psi = ca.cos(psi), ca.sin(psi)
        rhs = ca.vertcat(
            lambda_s * cos_psi,
            lambda_s * sin_psi,
            lambda_s * (dp - sigma_phi * sin_psi / r) / sigma_state,
            lambda_s * cos_psi / r * (sigma_phi - sigma_state),
        )
        alg = [sigma_s - sigma_state]  # the law inverted for lambda_s
        if aux is not None:
            alg += self._law.aux_residual(lambda_s, lambda_phi, params, aux)
        return rhs, ca.vertcat(*alg)

    def stretch(self, x, y, g):
        return y[0, :]

    def min_tension(self, x, y, g, s0, params):
        """Smallest of sigma_s and sigma_phi over the given points (negative: compression)."""
        _, _, _, sigma_phi, _ = self.tensions(x, y, s0, params)
        return ca.fmin(ca.mmin(x[3, :]), ca.mmin(sigma_phi))

    def sigma_s(self, x, y, g):
        return x[3, :]

    def apex_stress(self, x0, g):
        return x0[3]

    def global_residuals(self, area_stretch, g, params):
        return ca.SX(0, 1)


class GibbsShapeModel:
    """Shape equations for the Gibbs law: uniform isotropic tension sigma = 1 + alpha ln(A/A0).

    A fluid interface has no material points, so the parametrisation is a gauge: the stretch
    lambda_s = ds/ds0 is taken uniform (a global unknown).  States x = (r, z, psi); no
    algebraic unknowns; globals g = (DeltaP_hat, sigma, lambda_s).  The exact solution is a
    spherical sector.
    """

    state_names = ("r", "z", "psi")
    algebraic_names: tuple = ()
    global_names = ("pressure", "tension", "lambda_s")
    law_type = Gibbs
    n_law_params = 1
    n_global_residuals = 1

    n_states = 3
    n_algebraic = 0
    n_globals = 3

    def dynamics(self, x, y, g, s0, params):
        r, psi = x[0, :], x[2, :]
        dp, sigma, lambda_s = 2.0 * g[0], g[1], g[2]
        cos_psi, sin_psi = ca.cos(psi), ca.sin(psi)
        rhs = ca.vertcat(
            lambda_s * cos_psi,
            lambda_s * sin_psi,
            lambda_s * (dp - sigma * sin_psi / r) / sigma,
        )
        return rhs, ca.SX(0, x.shape[1])

    def stretch(self, x, y, g):
        return g[2] * ca.SX.ones(1, x.shape[1])

    def min_tension(self, x, y, g, s0, params):
        return g[1]

    def sigma_s(self, x, y, g):
        return g[1] * ca.SX.ones(1, x.shape[1])

    def apex_stress(self, x0, g):
        return g[1]

    def global_residuals(self, area_stretch, g, params):
        return g[1] - (1.0 + params[0] * ca.log(area_stretch))


def shape_model(law: Law):
    """The shape model a law needs (structure only; parameter values are inputs)."""
    if isinstance(law, Gibbs):
        return GibbsShapeModel()
    return LocalShapeModel(law)
