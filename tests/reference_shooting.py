"""Independent reference solver: shooting from the apex for a droploon on a capillary.

This is the *second method* kept in the test suite to check the collocation solver of
``shells``.  It integrates the axisymmetric shape equations of an elastic skin with surface
tension (paper Sec. 3.2, Eqs. shape_eqn_rz, shape_eqn_psi, shape_eqn_taus, written in the
undeformed arclength s0 with ds/ds0 = lambda_s) from the apex to the rim with an explicit
Runge-Kutta method (scipy's DOP853), and shoots on the two apex/pressure unknowns, as the
paper did.  It shares no numerical code with the collocation solver: it only uses the
constitutive-law objects (``stress_expr`` / ``aux_values``) and the reference geometry.

Non-dimensional units: R0 = 1, gamma0 = 1.  Reference shape r0 = sin s0, s0 in [0, L0],
L0 = pi - arcsin(rho).  The unknowns of the shooting are the apex stretch lambda0
(lambda_s = lambda_phi = lambda0 at the isotropic apex) and DP = 2 DeltaP_hat, the pressure
difference in units gamma0/R0; the two conditions are r(L0) = rho and A/A0 = lambda_A.

Shape equations in s0 (' = d/ds0, ls = lambda_s, lp = lambda_phi = r/r0)::

    r'       = ls cos psi                                    (shape_eqn_rz)
    z'       = ls sin psi                                    (shape_eqn_rz)
    psi'     = ls (DP - sigma_phi sin(psi)/r) / sigma_s      (shape_eqn_psi)
    sigma_s' = ls cos(psi) (sigma_phi - sigma_s) / r         (shape_eqn_taus)

First integral (axial force balance on the cap cut at s0).  With the equations above,
(sigma_s r sin psi)' = sigma_s' r sin psi + sigma_s r' sin psi + sigma_s r cos(psi) psi'
= ls cos psi [(sigma_phi - sigma_s) sin psi + sigma_s sin psi + DP r - sigma_phi sin psi]
= DP r r' = (DP r^2 / 2)', and r = 0 at the apex, hence

    sigma_s sin psi = DP r / 2          along every regular solution.          (FI)

It is not imposed; its violation measures the integration error.

State variables
---------------
Near the apex r and psi vanish like s0, and the regular solution is a one-parameter family
(lambda0 at fixed DP) embedded among singular modes: the linearisation at s0 -> 0 has the
modes s0^k with k = 0 (a change of lambda0) and k = -2.  An *absolute* error d in r (or
psi) at s0 = s therefore acts as a relative error d/s in lambda0.  To make the absolute
tolerance ``atol`` act as a relative one there, the integrated state is the O(1) set

    y = (lp = r / sin s0,  w = psi / s0,  ls,  z,  A,  V)

with A = 2 pi int r ls ds0 and V = int pi r^2 dz = pi int r^2 ls sin(psi) ds0 carried as
quadratures (they do not feed back).  sigma_s is not a state: the equation for sigma_s is
turned into one for ls by implicit differentiation of sigma_s(ls, lp),

    ls' = (sigma_s' - d(sigma_s)/d(lp) lp') / d(sigma_s)/d(ls),
    lp' = (ls cos psi - lp cos s0) / sin s0,

with the partial derivatives obtained by complex-step differentiation of the law's plain
arithmetic ``stress_expr`` (exact to rounding).  For the compressible neo-Hooke law the
thickness stretch C33(D), D = det C = (ls lp)^2, is differentiated analytically from its
defining equation ln(C33 D) = 2 g (1 - C33) (paper Eq. JC332): dC33/dD = -C33 / (D (1 + 2 g C33)).
All these laws have d(sigma_s)/d(ls) > 0, so the inversion is regular.

Apex series
-----------
The regular solution has r, psi odd and z, ls, lp, sigma even in s0.  Writing
ls = a + l2 s^2, lp = a + p2 s^2, psi = b1 s + b3 s^3 (a = lambda0) and sigma_1 = d(sigma_s)/d(ls),
sigma_2 = d(sigma_s)/d(lp), tau_1 = d(sigma_phi)/d(ls), tau_2 = d(sigma_phi)/d(lp) at (a, a),
sigma0 = sigma_s(a, a) = sigma_phi(a, a):

* (FI) at O(s):            b1 = DP a / (2 sigma0)
* r = lp sin s0 and r' = ls cos psi at O(s^2):   l2 = 3 p2 - (a/2)(1 - b1^2)
* sigma_s' equation at O(s): 2 S2 = T2 - S2 with S2 = sigma_1 l2 + sigma_2 p2,
  T2 = tau_1 l2 + tau_2 p2, which with the previous line gives
  p2 = (3 sigma_1 - tau_1) a (1 - b1^2) / (2 (9 sigma_1 - 3 tau_1 - tau_2 + 3 sigma_2))
* (FI) at O(s^3):          b3 = b1^3/6 + (DP (p2 - a/6)/2 - S2 b1) / sigma0
* z = a b1 s^2/2 + (l2 b1 + a (b3 - b1^3/6)) s^4/4,
  A = 2 pi (a^2 s^2/2 + a (l2 + p2 - a/6) s^4/4),  V = pi a^3 b1 s^4 / 4   (+ O(s^6)).

(The psi equation at O(s^2) is then satisfied identically; ``tests/test_reference_shooting``
checks the series against the ODE right-hand side.)  The integration starts at s0 = eps with
this series, whose truncation error in the O(1) state is O(eps^4): with the default
eps = 1e-4 it is ~1e-16 (times coefficients of order one), far below the 1e-12 integration
tolerance, while the round-off of the 0/0 forms (lp', w', sin(psi)/r, (sigma_phi - sigma_s)/r),
~1e-16/s0 per unit s0, integrates to ~1e-16 ln(L0/eps).  The start is not a burden for the
explicit integrator: the solution stays on the regular (smooth) branch, the stiff singular
mode (eigenvalue -2/s0) only limits the step to a few times s0, so steps grow geometrically
from eps.  The result is checked to be independent of eps in the tests.

Root finding: multiple shooting
-------------------------------
Plain shooting from the apex (the paper's method) is ill-conditioned when the skin is stiff
compared with the tension (alpha / sigma large): elastic perturbations of the sphere grow
roughly like exp(nu s0) with nu^2 ~ alpha / sigma, so that e.g. at alpha = 10,
lambda_A = 0.975, rho = 0.5 d r(L0)/d lambda0 ~ 1e4 and Newton's basin shrinks to ~1e-6.
For small rho the singular modes of the (removed) south pole, ~ (pi - s0)^-2, amplify the
rim condition by ~1/rho^2 as well.  The solver therefore uses multiple shooting with M
segments of equal length in s0 (``segments``, default 8; M = 1 is plain shooting):

* segment 0 starts from the apex series at s0 = eps with the unknowns (lambda0, DP);
* segments 1 .. M-2 start at their left node from unknown states (lp, w, ls) and integrate
  forwards;
* segment M-1 starts at the rim, where lp = 1 (r = rho), from the unknowns (ls, w), and
  integrates *backwards*, so that the south-pole modes decay;
* the conditions are continuity of (lp, w, ls) at the M-1 interior nodes and the total area
  A/A0 = lambda_A (the quadratures are summed over the segments):
  3M - 2 equations for 3M - 2 unknowns.

The system is solved by a damped Newton method with a forward-difference Jacobian (relative
step 1e-7; each segment depends only on its own start state and on DP, so a Jacobian costs
about four integrations of the whole meridian; the error of the difference quotient, ~1e-7
truncation + ~1e-5 integration noise, only turns quadratic convergence into a linear rate
of ~1e-5).  The start is the spherical-sector approximation (a sector of radius R through the
rim, covered with uniform meridional stretch).  If Newton fails from it, the solver marches in
ln(lambda_A) from the exact reference state lambda_A = 1 (lambda0 = 1, DeltaP_hat = 1) with a
secant predictor and adaptive steps (natural continuation).

Compressive states
------------------
When the sphere tension at lambda_A is <= 0 (e.g. neo-Hooke with alpha = 10 at
lambda_A < (1 + 3/alpha)^(-1/3) = 0.916), the skin is compressed.  The tension-free state
cannot be crossed by a regular solution (by (FI), DP = 0 forces sigma_s sin psi = 0), equilibria
are not unique there (different starts converge to different shapes), and the paper excludes
them (sigma_s(0) > 0).  The solver does not march into that regime and flags compressive
solutions with ``min_tension < 0``; they are not reference solutions.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Callable, Optional

import numpy as np
from scipy.integrate import solve_ivp

from shells.geometry import ReferenceSector
from shells.laws import CompressibleNeoHooke, Law

__all__ = ["ShootingResult", "shoot_equilibrium", "sector_guess", "DEFAULT_APEX_OFFSET"]

#: s0 at which the integration starts from the apex series (see module docstring)
DEFAULT_APEX_OFFSET = 1e-4
#: complex-step increment; any tiny value works since there is no subtractive cancellation
_CSTEP = 1e-30
_TWO_PI = 2.0 * math.pi


# ============================================================================ results
@dataclass
class ShootingResult:
    """Outcome of :func:`shoot_equilibrium`.

    Attributes
    ----------
    pressure : DeltaP_hat = DeltaP R0 / (2 gamma0) (= 1 in the reference state).
    apex_stretch : lambda0 = lambda_s = lambda_phi at the apex.
    apex_stress : sigma_s = sigma_phi at the apex.
    volume_stretch : V / V0, V the volume between the skin and the rim plane.
    rim_lambda_s, rim_psi : lambda_s and the tangent angle psi at the rim s0 = L0.
    first_integral_error : max over the dense output of |sigma_s sin psi - DP r / 2| (Eq. FI).
    nfev : total number of right-hand-side evaluations (all integrations).
    converged : True when Newton converged (and the final integration reached the rim).
    message : how it ended.
    area_stretch, capillary_ratio : the problem solved.
    residual : max |F| of the shooting conditions at the solution.
    newton_iterations : Newton iterations of the final solve.
    marching_steps : number of natural-continuation steps in lambda_A that were needed
        (0 when Newton converged from the initial guess).
    min_tension : min over the meridian of min(sigma_s, sigma_phi); < 0 flags a compressive
        (non-unique, non-reference) state.
    segments : number of shooting segments used.
    profile : callable s0 -> dict of arrays (s0, r, z, psi, lambda_s, lambda_phi, sigma_s,
        sigma_phi) on 0 <= s0 <= L0 (apex series below the start offset), or None.
    """

    pressure: float
    apex_stretch: float
    apex_stress: float
    volume_stretch: float
    rim_lambda_s: float
    rim_psi: float
    first_integral_error: float
    nfev: int
    converged: bool
    message: str
    area_stretch: float = math.nan
    capillary_ratio: float = math.nan
    residual: float = math.nan
    newton_iterations: int = 0
    marching_steps: int = 0
    min_tension: float = math.nan
    segments: int = 0
    profile: Optional[Callable[[np.ndarray], dict]] = field(default=None, repr=False, compare=False)


# ============================================================================ constitutive law
class _Constitutive:
    """Scalar tensions and their partial derivatives (complex step) for a local law."""

    def __init__(self, law: Law):
        if not getattr(law, "local", True):
            raise TypeError(
                f"{type(law).__name__} is not a local law: the Gibbs droploon is an exact "
                "spherical sector, there is nothing to shoot"
            )
        self.law = law
        # plain Python floats: stress_expr then runs on Python (complex) scalars, fast
        self.params = [float(p) for p in law.parameter_vector()]
        if law.n_aux == 0:
            self._aux = None
        elif isinstance(law, CompressibleNeoHooke):
            self._aux = self._c33
        else:  # pragma: no cover - no such law yet
            raise NotImplementedError(f"auxiliary unknowns of {type(law).__name__} are not supported")

    def _c33(self, ls: float, lp: float, ls_c, lp_c):
        """C33 at complex stretches, exact to first order in the imaginary part.

        The real value comes from the law (Lambert W); the imaginary part is the analytic
        derivative dC33/dD = -C33 / (D (1 + 2 g C33)) of ln(C33 D) = 2 g (1 - C33), D = det C.
        """
        c33 = float(self.law.aux_values(ls, lp)[0])
        g = self.law.shear_to_lame
        det_c = (ls * lp) ** 2
        dc_dd = -c33 / (det_c * (1.0 + 2.0 * g * c33))
        d_imag = ((ls_c * lp_c) ** 2).imag
        return [complex(c33, dc_dd * d_imag)]

    def stress(self, ls: float, lp: float):
        """(sigma_s, sigma_phi) at real stretches."""
        aux = None
        if self._aux is not None:
            aux = [float(self.law.aux_values(ls, lp)[0])]
        ss, sp = self.law.stress_expr(ls, lp, self.params, aux)
        return float(ss), float(sp)

    def tangent(self, ls: float, lp: float):
        """sigma_s, sigma_phi and d sigma_s/d ls, d sigma_s/d lp, d sigma_phi/d ls, d sigma_phi/d lp."""
        h = _CSTEP
        ls_c, lp_c = complex(ls, h), complex(lp, h)
        aux_1 = aux_2 = None
        if self._aux is not None:
            aux_1 = self._aux(ls, lp, ls_c, lp)
            aux_2 = self._aux(ls, lp, ls, lp_c)
        ss_1, sp_1 = self.law.stress_expr(ls_c, lp, self.params, aux_1)
        ss_2, sp_2 = self.law.stress_expr(ls, lp_c, self.params, aux_2)
        return (ss_1.real, sp_1.real, ss_1.imag / h, ss_2.imag / h, sp_1.imag / h, sp_2.imag / h)


# ============================================================================ apex series
@dataclass(frozen=True)
class _ApexSeries:
    """Taylor coefficients of the regular solution at the apex (module docstring)."""

    a: float
    dp: float
    sigma0: float
    b1: float
    b3: float
    l2: float
    p2: float

    @classmethod
    def build(cls, cons: _Constitutive, a: float, dp: float) -> "_ApexSeries":
        ss, sp, s1, s2, t1, t2 = cons.tangent(a, a)
        if abs(ss - sp) > 1e-12 * max(1.0, abs(ss)):
            raise ValueError("the law is not isotropic at the apex: sigma_s(a, a) != sigma_phi(a, a)")
        if not abs(ss) > 1e-12:
            raise FloatingPointError("zero apex tension: the shape equations are singular")
        b1 = dp * a / (2.0 * ss)
        p2 = (3.0 * s1 - t1) * a * (1.0 - b1 ** 2) / (2.0 * (9.0 * s1 - 3.0 * t1 - t2 + 3.0 * s2))
        l2 = 3.0 * p2 - 0.5 * a * (1.0 - b1 ** 2)
        s2_coef = s1 * l2 + s2 * p2
        b3 = b1 ** 3 / 6.0 + (0.5 * dp * (p2 - a / 6.0) - s2_coef * b1) / ss
        return cls(a=a, dp=dp, sigma0=ss, b1=b1, b3=b3, l2=l2, p2=p2)

    def state(self, s):
        """The integrated state (lp, w, ls, z, A, V) at s0 = s (arrays allowed)."""
        a, b1, b3, l2, p2 = self.a, self.b1, self.b3, self.l2, self.p2
        s = np.asarray(s, dtype=float)
        s2, s4 = s ** 2, s ** 4
        lp = a + p2 * s2
        w = b1 + b3 * s2
        ls = a + l2 * s2
        z = 0.5 * a * b1 * s2 + 0.25 * (l2 * b1 + a * (b3 - b1 ** 3 / 6.0)) * s4
        area = _TWO_PI * (0.5 * a * a * s2 + 0.25 * a * (l2 + p2 - a / 6.0) * s4)
        vol = 0.25 * math.pi * a ** 3 * b1 * s4
        return np.array([lp, w, ls, z, area, vol])


# ============================================================================ shape equations
class _ShapeODE:
    """Right-hand side of the shape equations in the state y = (lp, w, ls, z, A, V)."""

    def __init__(self, cons: _Constitutive, sector: ReferenceSector):
        self.cons = cons
        self.sector = sector

    def rhs(self, s0, y, dp):
        lp, w, ls = float(y[0]), float(y[1]), float(y[2])
        sn, cs = math.sin(s0), math.cos(s0)
        psi = s0 * w
        sin_psi, cos_psi = math.sin(psi), math.cos(psi)
        r = lp * sn
        ss, sp, dss_dls, dss_dlp, _, _ = self.cons.tangent(ls, lp)
        dr = ls * cos_psi                                   # Eq. shape_eqn_rz
        dlp = (dr - lp * cs) / sn                           # lambda_phi = r / sin s0
        dpsi = ls * (dp - sp * sin_psi / r) / ss            # Eq. shape_eqn_psi
        dw = (dpsi - w) / s0                                # w = psi / s0
        dss = dr * (sp - ss) / r                            # Eq. shape_eqn_taus
        dls = (dss - dss_dlp * dlp) / dss_dls               # implicit d/ds0 of sigma_s(ls, lp)
        return [dlp, dw, dls, ls * sin_psi, _TWO_PI * r * ls, math.pi * r * r * ls * sin_psi]

    def events(self):
        """Terminal events for leaving the physical domain (the shot is then a failure)."""
        cons = self.cons

        def tension_zero(s0, y, *_):  # sigma_s = 0 makes psi' singular
            return cons.stress(float(y[2]), float(y[0]))[0]

        def lambda_phi_zero(s0, y, *_):  # the meridian hits the axis
            return y[0]

        def lambda_s_zero(s0, y, *_):
            return y[2]

        def runaway(s0, y, *_):  # unphysical stretches: stop before overflow
            return 1e3 - max(abs(y[0]), abs(y[2]), abs(y[1]))

        evs = [tension_zero, lambda_phi_zero, lambda_s_zero, runaway]
        for ev in evs:
            ev.terminal = True
        return evs


