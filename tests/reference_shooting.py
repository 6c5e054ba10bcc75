"""Independent reference solver: shooting from the apex for a droploon on a capillary.

This is the *second method* kept in the test suite to check the collocation solver of
``shells``.  It integrates the axisymmetric shape equations of an elastic skin with surface
tension (paper Sec. 3.2, Eqs. shape_eqn_rz, shape_eqn_psi, shape_eqn_taus, written in the
undeformed arclength s0 with ds/ds0 = lambda_s) from the apex to the rim with an explicit
Runge-Kutta method (scipy's DOP853) and shoots on the apex stretch and the pressure, as the
paper did, here with multiple shooting for robustness (see "Root finding").  It shares no
code with the package: its laws (derived from the strain energies) and its reference cap are
its own (``tests/reference_laws.py``); a shells law instance is read for its name and
parameter values only.

Non-dimensional units: R0 = 1, gamma0 = 1.  Reference shape r0 = sin s0, s0 in [0, L0],
L0 = pi - arcsin(rho).  The physical unknowns of the shooting are the apex stretch lambda0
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

with the partial derivatives obtained by complex-step differentiation of the plain
arithmetic tensions of ``tests/reference_laws.py`` (exact to rounding).  For the compressible neo-Hooke law the
thickness stretch C33(D), D = ls lp, is differentiated analytically from its defining
(stationarity) equation C33 - 1 + ln(D sqrt(C33))/g = 0: dC33/dD = -2 C33 / (D (2 g C33 + 1)).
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
lambda_A = 0.975, rho = 0.5 d r(L0)/d lambda0 ~ 2e4 and the Jacobian already changes by 20%
over a step 1e-5 in lambda0 (Newton fails from the sector guess).
For small rho the singular modes of the (removed) south pole, ~ (pi - s0)^-2, amplify the
rim condition by ~1/rho^2 as well.  The solver therefore uses multiple shooting with M
segments of equal length in s0 (``segments``; M = 1 is plain shooting).  By default
M = max(8, ceil(nu L0 / 2)) <= 64 with nu^2 = d(sigma_s)/d(ls) / |sigma| at the sphere of the
same area, so that the growth over one segment stays ~e^2 (the estimate of nu matches the
measured growth within ~10% for neo-Hooke at alpha = 10):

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
from reference_laws import ReferenceCap, ReferenceLaw, cap_volume
from scipy.integrate import solve_ivp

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
    """Scalar tensions and their partial derivatives (complex step) for a local law.

    The tensions are the second method's own (``tests/reference_laws.py``, derived from the
    strain energies), not the package's ``stress_expr``.
    """

    def __init__(self, law):
        if not getattr(law, "local", True):
            raise TypeError(
                f"{type(law).__name__} is not a local law: the Gibbs droploon is an exact "
                "spherical sector, there is nothing to shoot"
            )
        self.law = ReferenceLaw(law)

    def stress(self, ls: float, lp: float):
        """(sigma_s, sigma_phi) at real stretches."""
        ss, sp = self.law.tensions(ls, lp)
        return float(ss), float(sp)

    def tangent(self, ls: float, lp: float):
        """sigma_s, sigma_phi and d sigma_s/d ls, d sigma_s/d lp, d sigma_phi/d ls, d sigma_phi/d lp."""
        h = _CSTEP
        ls_c, lp_c = complex(ls, h), complex(lp, h)
        aux_1 = aux_2 = None
        if self.law.needs_thickness:
            aux_1 = self.law.thickness_complex(ls, lp, ls_c, lp)
            aux_2 = self.law.thickness_complex(ls, lp, ls, lp_c)
        ss_1, sp_1 = self.law.tensions(ls_c, lp, aux_1)
        ss_2, sp_2 = self.law.tensions(ls, lp_c, aux_2)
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

    def __init__(self, cons: _Constitutive, sector: ReferenceCap):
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


# ============================================================================ multiple shooting
class _MultipleShooter:
    """Segments, unknown vector and residual of the multiple-shooting problem.

    Unknowns x = (lambda0, DP, [lp, w, ls at nodes 1 .. M-2], [ls, w at the rim]) (the two
    bracketed groups only for M >= 2); see the module docstring.
    """

    def __init__(self, law, rho: float, rtol: float, atol: float, eps: float, segments: int,
                 max_nfev: int):
        self.cons = _Constitutive(law)
        self.sector = ReferenceCap(rho)
        self.ode = _ShapeODE(self.cons, self.sector)
        self.events = self.ode.events()
        self.rtol, self.atol, self.eps = float(rtol), float(atol), float(eps)
        self.m = int(segments)
        if self.m < 1:
            raise ValueError(f"segments must be >= 1, got {segments!r}")
        self.length = self.sector.length
        self.nodes = np.linspace(0.0, self.length, self.m + 1)
        if not (0.0 < self.eps < min(0.01, 0.1 * self.nodes[1])):
            raise ValueError(f"apex offset must lie in (0, min(0.01, L0/(10 M))), got {eps!r}")
        self.n = 2 if self.m == 1 else 3 * self.m - 2
        # x-indices each segment depends on (DP = x[1] enters every segment)
        self.deps = [[0, 1]]
        for k in range(1, self.m - 1):
            j = 2 + 3 * (k - 1)
            self.deps.append([1, j, j + 1, j + 2])
        if self.m >= 2:
            self.deps.append([1, self.n - 2, self.n - 1])
        self.nfev = 0
        self.max_nfev = int(max_nfev)

    @property
    def exhausted(self) -> bool:
        """True once the budget of right-hand-side evaluations is spent."""
        return self.nfev > self.max_nfev

    # ------------------------------------------------------------------ layout
    def vector(self, a: float, dp: float, state_at) -> np.ndarray:
        """Unknown vector from (lambda0, DP) and a guess state_at(s0) -> (lp, w, ls)."""
        x = np.empty(self.n)
        x[0], x[1] = a, dp
        for k in range(1, self.m - 1):
            j = 2 + 3 * (k - 1)
            x[j:j + 3] = state_at(self.nodes[k])
        if self.m >= 2:
            _, w, ls = state_at(self.length)
            x[-2], x[-1] = ls, w
        return x

    def _start(self, k: int, x):
        """(s_start, s_end, y0, series or None) of segment k."""
        m, nodes = self.m, self.nodes
        if k == 0:
            series = _ApexSeries.build(self.cons, float(x[0]), float(x[1]))
            end = nodes[1] if m > 1 else self.length
            return self.eps, end, series.state(self.eps), series
        if k < m - 1:
            j = 2 + 3 * (k - 1)
            return nodes[k], nodes[k + 1], np.array([x[j], x[j + 1], x[j + 2], 0.0, 0.0, 0.0]), None
        # rim segment: lp = 1 (r = rho), integrated backwards to the last interior node
        return self.length, nodes[m - 1], np.array([1.0, x[-1], x[-2], 0.0, 0.0, 0.0]), None

    def run(self, k: int, x, dense: bool = False):
        """Integrate segment k; returns (sol, series) or (None, reason)."""
        if self.exhausted:
            return None, f"budget of {self.max_nfev} right-hand-side evaluations exhausted"
        if not np.all(np.isfinite(x)) or x[0] <= 0.0:
            return None, f"invalid unknowns (lambda0={x[0]!r})"
        try:
            t0, t1, y0, series = self._start(k, x)
        except (FloatingPointError, ZeroDivisionError) as exc:
            return None, str(exc)
        try:
            with np.errstate(all="raise"):
                sol = solve_ivp(
                    self.ode.rhs, (t0, t1), y0, method="DOP853", args=(float(x[1]),),
                    rtol=self.rtol, atol=self.atol, events=self.events, dense_output=dense,
                )
        except (ZeroDivisionError, FloatingPointError, OverflowError, ValueError) as exc:
            return None, f"integration of segment {k} failed: {exc}"
        self.nfev += sol.nfev
        if sol.status != 0:
            return None, (f"segment {k} stopped at s0={float(sol.t[-1]):.6g} "
                          f"(status {sol.status}: {sol.message})")
        return sol, series

    def _assemble(self, x, ends, area_stretch: float) -> np.ndarray:
        """Residual from the end states of the segments."""
        m, area0 = self.m, self.sector.area
        if m == 1:
            return np.array([ends[0][0] - 1.0, ends[0][4] / area0 - area_stretch])
        parts = []
        for k in range(1, m - 1):  # continuity at the anchors of the forward segments
            j = 2 + 3 * (k - 1)
            parts.append(ends[k - 1][:3] - x[j:j + 3])
        parts.append(ends[m - 2][:3] - ends[m - 1][:3])  # meeting point of the rim segment
        area = sum(ends[k][4] for k in range(m - 1)) - ends[m - 1][4]  # rim segment runs backwards
        parts.append([area / area0 - area_stretch])
        return np.concatenate(parts)

    def evaluate(self, x, area_stretch: float, only=None, base_ends=None):
        """Residual F(x); recompute only the segments in ``only`` (others from base_ends)."""
        ends = list(base_ends) if base_ends is not None else [None] * self.m
        for k in (range(self.m) if only is None else only):
            sol, info = self.run(k, x)
            if sol is None:
                return None, info
            ends[k] = sol.y[:, -1]
        return self._assemble(x, ends, area_stretch), ends

    def jacobian(self, x, area_stretch: float, f, ends, fd_step: float):
        """Forward-difference Jacobian, recomputing only the segments that depend on x_j."""
        jac = np.empty((self.n, self.n))
        for j in range(self.n):
            segs = [k for k in range(self.m) if j in self.deps[k]]
            h = fd_step * max(1.0, abs(x[j]))
            fp = None
            for step in (h, -h):  # the other side if the shot fails
                xp = x.copy()
                xp[j] += step
                fp, info = self.evaluate(xp, area_stretch, only=segs, base_ends=ends)
                if fp is not None:
                    jac[:, j] = (fp - f) / step
                    break
            if fp is None:
                return None, f"Jacobian shot failed: {info}"
        return jac, None


# ============================================================================ Newton
def _newton(shooter: _MultipleShooter, area_stretch: float, x0, *, maxiter: int = 40,
            xtol: float = 1e-10, ftol: float = 1e-7, fd_step: float = 1e-7):
    """Damped Newton on F(x) = 0 with a forward-difference Jacobian.

    Converged when a full Newton step is below xtol (relative) and |F| < ftol (sanity); the
    solution is then accurate to ~ xtol * (Jacobian error ~1e-5) plus the integration noise.
    Returns (x, |F|_max, converged, iterations, message).
    """
    x = np.array(x0, dtype=float)
    f, ends = shooter.evaluate(x, area_stretch)
    if f is None:
        return x, math.inf, False, 0, f"initial shot failed: {ends}"
    for it in range(1, maxiter + 1):
        norm_f = float(np.max(np.abs(f)))
        jac, info = shooter.jacobian(x, area_stretch, f, ends, fd_step)
        if jac is None:
            return x, norm_f, False, it, info
        try:
            dx = np.linalg.solve(jac, -f)
        except np.linalg.LinAlgError:
            return x, norm_f, False, it, "singular Jacobian"
        scale = np.maximum(1.0, np.abs(x))
        theta, accepted, info = 1.0, False, ""
        while theta >= 1.0 / 256.0:
            x_new = x + theta * dx
            f_new, ends_new = shooter.evaluate(x_new, area_stretch)
            if f_new is not None:
                norm_new = float(np.max(np.abs(f_new)))
                # sufficient decrease, or a step so small that |F| is at the integration-noise
                # floor and cannot judge it
                tiny = np.all(np.abs(theta * dx) <= 1e3 * xtol * scale)
                if norm_new <= (1.0 - 0.25 * theta) * norm_f or tiny:
                    accepted = True
                    break
            else:
                info = ends_new
            theta *= 0.5
        if not accepted:
            return x, norm_f, False, it, f"line search failed {info}".strip()
        x, f, ends = x_new, f_new, ends_new
        if theta == 1.0 and np.all(np.abs(dx) <= xtol * scale):
            # the last step is the error estimate of x; |F| is only a sanity check
            norm_f = float(np.max(np.abs(f)))
            if norm_f < ftol:
                return x, norm_f, True, it, "converged"
            return x, norm_f, False, it, f"Newton stalled with |F| = {norm_f:.3g}"
    return x, float(np.max(np.abs(f))), False, maxiter, "maximum number of Newton iterations"


# ============================================================================ guesses
def _sector_shape(rho: float, area_stretch: float):
    """Spherical sector through the rim with area lambda_A A0: (R, rim angle, larger?).

    R = lambda_A (1 + c) / sqrt(2 lambda_A (1 + c) - rho^2), c = sqrt(1 - rho^2), from
    2 pi R^2 (1 +- sqrt(1 - rho^2/R^2)) = lambda_A A0 ('+' iff R^2 <= lambda_A (1 + c)).
    """
    sector = ReferenceCap(rho)
    big = area_stretch * (1.0 + sector.cos_rim)
    if 2.0 * big - rho ** 2 <= 0.0:
        raise ValueError(f"area_stretch {area_stretch} is below that of the flat disc "
                         f"({sector.flat_area_stretch:.6g})")
    radius = big / math.sqrt(2.0 * big - rho ** 2)
    larger = radius ** 2 <= big
    angle = math.asin(min(1.0, rho / radius))
    return radius, (math.pi - angle if larger else angle), larger


def sector_guess(law, rho: float, area_stretch: float):
    """Spherical-sector approximation (lambda0, DeltaP_hat, V/V0) of the equilibrium.

    Sector of radius R through the rim with area lambda_A A0 (:func:`_sector_shape`), isotropic
    tension sigma_sphere(lambda_A) (the reference law's), DeltaP_hat = sigma / R;
    apex stretch R Theta / L0 of the sector covered with uniform meridional stretch (Theta
    the rim angle), close to sqrt(lambda_A).
    """
    sector = ReferenceCap(rho)
    radius, theta_rim, larger = _sector_shape(sector.rho, area_stretch)
    sigma = ReferenceLaw(law).sphere_tension(area_stretch)
    vol = cap_volume(radius, sector.rho, larger) / sector.volume
    return radius * theta_rim / sector.length, sigma / radius, vol


def _auto_segments(law, rho: float, area_stretch: float, growth: float = 2.0) -> int:
    """M = max(8, ceil(nu L0 / growth)) <= 64, nu^2 = d(sigma_s)/d(ls) / |sigma| at the sphere."""
    lam = math.sqrt(area_stretch)
    sigma, _, dss_dls, _, _, _ = _Constitutive(law).tangent(lam, lam)
    nu = math.sqrt(abs(dss_dls) / max(abs(sigma), 1e-12))
    return int(min(64, max(8, math.ceil(nu * ReferenceCap(rho).length / growth))))


def _sector_state(rho: float, area_stretch: float):
    """Guess state_at(s0) -> (lp, w, ls) of the sector with uniform meridional stretch."""
    length = ReferenceCap(rho).length
    radius, theta_rim, _ = _sector_shape(rho, area_stretch)
    w = theta_rim / length  # psi = theta = w s0

    def state_at(s0):
        return radius * math.sin(w * s0) / math.sin(s0), w, radius * w

    return state_at


def _profile_state(result: "ShootingResult"):
    """Guess state_at(s0) -> (lp, w, ls) from a previous solution."""
    def state_at(s0):
        p = result.profile(s0)
        return float(p["lambda_phi"][0]), float(p["psi"][0] / s0), float(p["lambda_s"][0])

    return state_at


# ============================================================================ public API
def shoot_equilibrium(law, rho: float, area_stretch: float, *, rtol: float = 1e-12,
                      atol: float = 1e-13, guess=None, segments: Optional[int] = None,
                      apex_offset: float = DEFAULT_APEX_OFFSET,
                      max_nfev: int = 1_000_000) -> ShootingResult:
    """Equilibrium of a droploon on a capillary at prescribed area stretch, by shooting.

    Parameters
    ----------
    law : a local constitutive law of ``shells.laws`` (not Gibbs: TypeError).
    rho : capillary ratio Rn/R0 in (0, 1).
    area_stretch : lambda_A = A/A0 (above the flat-disc value).
    rtol, atol : tolerances of the DOP853 integration (state variables are O(1)).
    guess : optional start: a :class:`ShootingResult` at the same rho (its whole profile is
        used), or (apex_stretch, pressure) with pressure = DeltaP_hat; default: the
        spherical-sector approximation.
    segments : number of shooting segments M (1 = plain shooting from the apex, as in the
        paper); default: from the stiffness estimate nu (module docstring).
    max_nfev : budget of right-hand-side evaluations (a typical solve needs ~2e4); the solve
        fails cleanly when it is spent (only near the tension-free state).
    apex_offset : s0 at which the integration starts from the apex series.

    Returns
    -------
    ShootingResult; when it failed, ``converged`` is False, the numbers are NaN and
    ``message`` says why.
    """
    if not getattr(law, "local", True):
        raise TypeError(
            f"{type(law).__name__} is not a local law: its droploon is an exact spherical sector"
        )
    area_stretch = float(area_stretch)
    if not (np.isfinite(area_stretch) and area_stretch > 0.0):
        raise ValueError(f"area_stretch must be > 0, got {area_stretch!r}")
    if segments is None:
        segments = _auto_segments(law, rho, area_stretch)
    shooter = _MultipleShooter(law, rho, rtol, atol, apex_offset, segments, max_nfev)
    rho = shooter.sector.rho
    sector_state = _sector_state(rho, area_stretch)

    # ---- initial guess, x = (lambda0, DP = 2 DeltaP_hat, node states)
    if isinstance(guess, ShootingResult):
        if guess.profile is None or not math.isclose(guess.capillary_ratio, rho, rel_tol=1e-14):
            raise ValueError("a ShootingResult guess must have a profile and the same rho")
        x0 = shooter.vector(guess.apex_stretch, 2.0 * guess.pressure, _profile_state(guess))
    elif guess is not None:
        x0 = shooter.vector(float(guess[0]), 2.0 * float(guess[1]), sector_state)
    else:
        a_g, p_g, _ = sector_guess(law, rho, area_stretch)
        x0 = shooter.vector(a_g, 2.0 * p_g, sector_state)

    compressive = ReferenceLaw(law).sphere_tension(area_stretch) <= 0.0
    # compressive states are not reference solutions: do not insist (see module docstring)
    x, res, ok, iters, msg = _newton(shooter, area_stretch, x0, maxiter=15 if compressive else 40)
    marching = 0
    if not ok:
        first_msg = msg
        if compressive:
            # the tension-free state separates this regime from lambda_A = 1: no marching
            msg = (f"failed: direct Newton: {first_msg}; compressive regime (sphere tension "
                   f"<= 0 at lambda_A={area_stretch:g}), not reachable by marching")
        else:
            # ---- natural continuation in t = ln(lambda_A) from the exact reference state
            t_end = math.log(area_stretch)
            t = 0.0
            ref = shooter.vector(1.0, 2.0, lambda s0: (1.0, 1.0, 1.0))
            xs = [(0.0, ref)]
            dt = math.copysign(min(0.1, abs(t_end)), t_end)
            while abs(dt) >= 1e-4 and not shooter.exhausted:
                t_new = t_end if abs(t_end - t) <= abs(dt) * 1.0000001 else t + dt
                if len(xs) >= 2:  # secant predictor
                    (t1, x1), (t2, x2) = xs[-2], xs[-1]
                    pred = x2 + (x2 - x1) * (t_new - t2) / (t2 - t1)
                else:
                    pred = xs[-1][1]
                x, res, ok_step, iters, msg = _newton(shooter, math.exp(t_new), pred)
                if ok_step:
                    marching += 1
                    t = t_new
                    xs.append((t, x))
                    if t == t_end:
                        ok = True
                        break
                    dt = math.copysign(min(1.5 * abs(dt), 0.25), t_end)
                else:
                    dt *= 0.5
            if ok:
                msg = f"converged after {marching} marching steps in lambda_A (direct Newton: {first_msg})"
            else:
                msg = (f"failed: direct Newton: {first_msg}; marching stopped at "
                       f"lambda_A={math.exp(t):.6g}: {msg}")

    m, nodes, length = shooter.m, shooter.nodes, shooter.length
    if not ok:  # no numbers: a failed solve must not be mistaken for a reference value
        nan = math.nan
        return ShootingResult(nan, nan, nan, nan, nan, nan, nan, shooter.nfev, False, msg,
                              area_stretch, rho, res, iters, marching, nan, m)

    # ---- final integration of every segment with dense output
    sols, series = [], None
    for k in range(m):
        sol, extra = shooter.run(k, x, dense=True)
        if sol is None:  # pragma: no cover - the same shots succeeded inside Newton
            nan = math.nan
            return ShootingResult(nan, nan, nan, nan, nan, nan, nan, shooter.nfev, False,
                                  f"{msg}; final shot failed: {extra}", area_stretch, rho, res,
                                  iters, marching, nan, m)
        sols.append(sol)
        if k == 0:
            series = extra
    a, dp = float(x[0]), float(x[1])
    ends = [sol.y[:, -1] for sol in sols]
    # z offsets: segment 0 carries the absolute z (apex series), forward segments start at 0,
    # the rim segment starts at 0 on the rim and must meet the forward z at the last node
    z_off = [0.0] * m
    for k in range(1, m):
        z_end_prev = z_off[k - 1] + ends[k - 1][3]
        z_off[k] = z_end_prev if k < m - 1 else z_end_prev - ends[k][3]
    if m >= 2:
        volume = sum(e[5] for e in ends[:-1]) - ends[-1][5]
        rim_ls, rim_w = float(x[-2]), float(x[-1])
    else:
        volume = ends[0][5]
        rim_ls, rim_w = float(ends[0][2]), float(ends[0][1])
    eps = shooter.eps
    law_ = ReferenceLaw(law)

    def profile(s0):
        s0 = np.atleast_1d(np.asarray(s0, dtype=float))
        if np.any(s0 < 0.0) or np.any(s0 > length * (1.0 + 1e-14)):
            raise ValueError("s0 outside [0, L0]")
        y = np.empty((6, s0.size))
        seg = np.clip(np.searchsorted(nodes, s0, side="right") - 1, 0, m - 1)
        inner = s0 < eps
        for k in range(m):
            mask = (seg == k) & ~inner
            if np.any(mask):
                y[:, mask] = sols[k].sol(s0[mask])
                y[3, mask] += z_off[k]
        if np.any(inner):
            y[:, inner] = series.state(s0[inner])
        lp, w, ls, z = y[0], y[1], y[2], y[3]
        ss, sp = law_.tensions(ls, lp)
        return {"s0": s0, "r": lp * np.sin(s0), "z": z, "psi": s0 * w, "lambda_s": ls,
                "lambda_phi": lp, "sigma_s": np.asarray(ss, dtype=float),
                "sigma_phi": np.asarray(sp, dtype=float)}

    grid = np.unique(np.concatenate([np.linspace(eps, length, 4001), nodes[1:]]
                                    + [sol.t for sol in sols]))
    prof = profile(grid)
    fi_err = float(np.max(np.abs(prof["sigma_s"] * np.sin(prof["psi"]) - 0.5 * dp * prof["r"])))
    min_tension = float(min(prof["sigma_s"].min(), prof["sigma_phi"].min(), series.sigma0))
    if min_tension < 0.0:
        msg += "; compressive state (min tension < 0): not unique, not a reference solution"
    return ShootingResult(
        pressure=0.5 * dp,
        apex_stretch=a,
        apex_stress=series.sigma0,
        volume_stretch=float(volume / shooter.sector.volume),
        rim_lambda_s=rim_ls,
        rim_psi=float(length * rim_w),
        first_integral_error=fi_err,
        nfev=shooter.nfev,
        converged=bool(ok),
        message=msg,
        area_stretch=area_stretch,
        capillary_ratio=rho,
        residual=res,
        newton_iterations=iters,
        marching_steps=marching,
        min_tension=min_tension,
        segments=m,
        profile=profile,
    )
