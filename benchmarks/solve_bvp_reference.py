"""A third, independent solver for one droploon equilibrium: ``scipy.integrate.solve_bvp``.

Used by ``benchmarks/work_precision.py`` as the "general-purpose BVP code" baseline.  It shares
no numerical code with the package's collocation (``shells``) or with the shooting solver
(``tests/reference_shooting.py``): it only uses the constitutive-law object
(``law.stress_expr``) and the reference geometry (``shells.geometry.ReferenceSector``).

Formulation (non-dimensional, R0 = gamma0 = 1, ' = d/ds0, P = DeltaP_hat, DP = 2 P)
---------------------------------------------------------------------------------------
States on s0 in [eps, L0], L0 = pi - arcsin(rho):

    y = (r, z, psi, sigma_s, q),   q = A / (lambda_A A0)

    r'       = ls cos psi
    z'       = ls sin psi
    psi'     = ls (DP - sigma_phi sin(psi)/r) / sigma_s
    sigma_s' = ls cos(psi) (sigma_phi - sigma_s) / r
    q'       = 2 pi r ls / (lambda_A A0)      (area as an extra state, scaled to [0, 1])

with lambda_phi = r / sin s0 and lambda_s = ls(sigma_s, lambda_phi) the root of
sigma_s(ls, lambda_phi) = sigma_s, found by a vectorised, safeguarded Newton iteration (the
laws of ``shells`` are increasing and concave in ls; the derivative comes from a complex step
of ``law.stress_expr``, exact to rounding).

Unknown parameters p = (P, a), a = lambda_s = lambda_phi at the (isotropic) apex.

Boundary conditions (5 states + 2 parameters = 7):

* at s0 = eps: y(eps) = the regular apex series with parameters (a, DP) (5 conditions);
* at the rim:  r(L0) = rho and q(L0) = 1 (2 conditions).

The area state is scaled to O(1): unscaled, A(L0) = lambda_A A0 reaches ~50 (rho = 0.05,
lambda_A = 4), and the rounding of its differences on short intervals, ~50 eps_mach / h, is
then read by solve_bvp as a collocation residual, so that at tol = 1e-10 the mesh refinement
chased its own rounding near the rim until max_nodes.

The apex s0 = 0 is a regular singular point (sin(psi)/r and (sigma_phi - sigma_s)/r are 0/0);
solve_bvp's ``S y / x`` singular term does not fit these nonlinear quotients, so the
integration starts at eps with the regular series (r, psi odd, the rest even in s0):

    ls = a + l2 s^2,  lambda_phi = a + p2 s^2,  psi = b1 s + b3 s^3
    b1 = DP a / (2 sigma0)                          (first integral sigma_s sin psi = DP r/2)
    p2 = (3 s1 - t1) a (1 - b1^2) / (2 (9 s1 - 3 t1 - t2 + 3 s2))
    l2 = 3 p2 - (a/2) (1 - b1^2)
    b3 = b1^3/6 + (DP (p2 - a/6)/2 - (s1 l2 + s2 p2) b1) / sigma0
    z  = a b1 s^2/2 + (l2 b1 + a (b3 - b1^3/6)) s^4/4
    A  = 2 pi (a^2 s^2/2 + a (l2 + p2 - a/6) s^4/4)
    sigma_s = sigma0 + (s1 l2 + s2 p2) s^2

where sigma0 = sigma_s(a, a), s1, s2 = d sigma_s / d(ls, lambda_phi) and t1, t2 =
d sigma_phi / d(ls, lambda_phi) at (a, a).  The truncation error is O(eps^4) relative
(1e-16 for the default eps = 1e-4).

Initial guess: the spherical sector through the rim with area lambda_A A0, covered with
uniform meridional stretch, tension from the law on that sector, P = sigma_sphere(lambda_A)/R.
If solve_bvp fails from it, the solver marches in ln(lambda_A) from the exact reference state
(lambda_A = 1: the unit sphere, P = a = 1), re-using each solution as the next guess.

Only laws without auxiliary unknowns (neo-Hooke, Hooke, nonlinear Hooke) are supported.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_bvp

from shells.geometry import ReferenceSector

__all__ = ["BVPResult", "solve_bvp_equilibrium", "DEFAULT_EPS"]

DEFAULT_EPS = 1e-4
_H = 1e-30  # complex step
_TWO_PI = 2.0 * math.pi


@dataclass
class BVPResult:
    pressure: float
    apex_stretch: float
    converged: bool
    message: str
    nodes: int = 0
    marching_steps: int = 0
    bvp_calls: int = 0
    max_rms_residual: float = math.nan
    area_stretch: float = math.nan
    capillary_ratio: float = math.nan
    tol: float = math.nan
    elapsed: float = 0.0
    sol: object = field(default=None, repr=False)


class _Law:
    """Vectorised tensions, complex-step tangents and the inversion ls(sigma_s, lambda_phi)."""

    def __init__(self, law):
        if not getattr(law, "local", True) or getattr(law, "n_aux", 0):
            raise TypeError(f"{type(law).__name__} is not supported by this solve_bvp formulation")
        self.law = law
        self.params = np.asarray(law.parameter_vector(), dtype=float)

    def stress(self, ls, lp):
        return self.law.stress_expr(ls, lp, self.params, None)

    def tangent(self, ls, lp):
        """sigma_s, sigma_phi, d sigma_s/d ls, d sigma_s/d lp, d sigma_phi/d ls, d sigma_phi/d lp."""
        ss1, sp1 = self.law.stress_expr(ls + 1j * _H, lp + 0j, self.params, None)
        ss2, sp2 = self.law.stress_expr(ls + 0j, lp + 1j * _H, self.params, None)
        return (np.real(ss1), np.real(sp1), np.imag(ss1) / _H, np.imag(ss2) / _H,
                np.imag(sp1) / _H, np.imag(sp2) / _H)

    def lambda_s(self, sigma, lp, start=None, max_iter=60):
        """ls with sigma_s(ls, lp) = sigma (vectorised, safeguarded Newton)."""
        sigma = np.asarray(sigma, dtype=float)
        lp = np.maximum(np.asarray(lp, dtype=float), 1e-12)
        ls = np.array(lp if start is None else start, dtype=float, copy=True)
        ls = np.where(np.isfinite(ls) & (ls > 0), ls, lp)
        for _ in range(max_iter):
            ss, _ = self.law.stress_expr(ls + 1j * _H, lp + 0j, self.params, None)
            f = np.real(ss) - sigma
            df = np.imag(ss) / _H
            new = ls - f / df
            new = np.where(new > 0.2 * ls, new, 0.2 * ls)  # stay positive
            new = np.where(new < 5.0 * ls, new, 5.0 * ls)
            done = np.all(np.abs(new - ls) <= 1e-15 * np.abs(ls) + 1e-300)
            ls = new
            if done:
                break
        return ls


class _Problem:
    def __init__(self, law, rho: float, area_stretch: float, eps: float):
        self.law = _Law(law)
        self.sector = ReferenceSector(rho)
        self.rho = self.sector.rho
        self.length = self.sector.length
        self.area_target = float(area_stretch) * self.sector.area
        self.area_scale = _TWO_PI / self.area_target   # q = A / (lambda_A A0)
        self.eps = float(eps)
        self._ls_cache = None

    # ------------------------------------------------------------------ ODE
    def _stretches(self, x, y):
        r, sigma = y[0], y[3]
        lp = r / np.sin(x)
        start = None
        if self._ls_cache is not None and self._ls_cache.shape == lp.shape:
            start = self._ls_cache
        ls = self.law.lambda_s(sigma, lp, start)
        self._ls_cache = ls
        return ls, lp

    def fun(self, x, y, p):
        r, psi, ss = y[0], y[2], y[3]
        P = p[0]
        ls, lp = self._stretches(x, y)
        _, sp = self.law.stress(ls, lp)
        r_safe = np.where(np.abs(r) > 1e-300, r, 1e-300)
        cos_psi, sin_psi = np.cos(psi), np.sin(psi)
        return np.vstack([
            ls * cos_psi,
            ls * sin_psi,
            ls * (2.0 * P - sp * sin_psi / r_safe) / ss,
            ls * cos_psi * (sp - ss) / r_safe,
            self.area_scale * r_safe * ls,
        ])

    # ------------------------------------------------------------------ apex series
    def series(self, a, P, s):
        ss, sp, s1, s2, t1, t2 = self.law.tangent(np.asarray(a, dtype=float), np.asarray(a, dtype=float))
        ss, s1, s2, t1, t2 = (float(v) for v in (ss, s1, s2, t1, t2))
        dp = 2.0 * P
        b1 = dp * a / (2.0 * ss)
        p2 = (3.0 * s1 - t1) * a * (1.0 - b1 ** 2) / (2.0 * (9.0 * s1 - 3.0 * t1 - t2 + 3.0 * s2))
        l2 = 3.0 * p2 - 0.5 * a * (1.0 - b1 ** 2)
        S2 = s1 * l2 + s2 * p2
        b3 = b1 ** 3 / 6.0 + (0.5 * dp * (p2 - a / 6.0) - S2 * b1) / ss
        s2_, s4 = s * s, s ** 4
        lp = a + p2 * s2_
        return np.array([
            lp * math.sin(s),
            0.5 * a * b1 * s2_ + 0.25 * (l2 * b1 + a * (b3 - b1 ** 3 / 6.0)) * s4,
            b1 * s + b3 * s ** 3,
            ss + S2 * s2_,
            self.area_scale * (0.5 * a * a * s2_ + 0.25 * a * (l2 + p2 - a / 6.0) * s4),
        ])

    def bc(self, ya, yb, p):
        P, a = float(p[0]), float(p[1])
        if not (a > 0 and np.isfinite(a) and np.isfinite(P)):
            return np.full(7, 1e3)
        try:
            apex = self.series(a, P, self.eps)
        except (ZeroDivisionError, FloatingPointError):
            return np.full(7, 1e3)
        return np.concatenate([ya - apex, [yb[0] - self.rho, yb[4] - 1.0]])

    # ------------------------------------------------------------------ guesses
    def mesh(self, n: int = 41) -> np.ndarray:
        # uniform plus a few geometric points at the apex (the start offset) and at the rim
        x = np.linspace(self.eps, self.length, n)
        apex = self.eps * np.geomspace(1.0, 0.5 * (x[1] - self.eps) / self.eps + 1.0, 6)[1:-1]
        rim = self.length - np.geomspace(0.25 * self.rho, 0.01 * self.rho, 6)
        return np.unique(np.concatenate([x, apex, rim[rim > x[-2]]]))

    def sector_guess(self, area_stretch: float, x: np.ndarray):
        rho, c = self.rho, self.sector.cos_rim
        big = area_stretch * (1.0 + c)
        if 2.0 * big - rho ** 2 <= 0:
            raise ValueError("area stretch below the flat disc")
        radius = big / math.sqrt(2.0 * big - rho ** 2)
        larger = radius ** 2 <= big
        angle = math.asin(min(1.0, rho / radius))
        theta = math.pi - angle if larger else angle
        w = theta / self.length
        psi = w * x
        r = radius * np.sin(psi)
        ls = np.full_like(x, radius * w)
        lp = r / np.sin(x)
        ss, _ = self.law.stress(ls, lp)
        y = np.vstack([r, radius * (1.0 - np.cos(psi)), psi, ss, self.area_scale * radius ** 2 * (1.0 - np.cos(psi))])
        sigma_sphere = float(self.law.law.sphere_tension_from_area(area_stretch))
        return y, np.array([sigma_sphere / radius, radius * w])

    def reference_guess(self, x: np.ndarray):
        """The exact reference state lambda_A = 1 (unit sphere, P = a = 1)."""
        y = np.vstack([np.sin(x), 1.0 - np.cos(x), x, np.ones_like(x), self.area_scale * (1.0 - np.cos(x))])
        return y, np.array([1.0, 1.0])


def _run(problem: _Problem, x, y, p, tol, max_nodes):
    problem._ls_cache = None
    return solve_bvp(problem.fun, problem.bc, x, y, p=p, tol=tol, bc_tol=tol, max_nodes=max_nodes, verbose=0)


def solve_bvp_equilibrium(law, rho: float, area_stretch: float, *, tol: float = 1e-8,
                          eps: float = DEFAULT_EPS, max_nodes: int = 200_000,
                          march: bool = True, max_time: float = 60.0) -> BVPResult:
    """Equilibrium at prescribed area stretch with scipy's solve_bvp (see the module docstring).

    ``tol`` is solve_bvp's tolerance on the relative collocation residual (and the boundary
    conditions).  ``max_time`` (s) bounds the fallback marching.  Returns a BVPResult; ``converged`` False (and NaN numbers) when it failed.
    """
    started = time.perf_counter()
    problem = _Problem(law, rho, area_stretch, eps)
    x = problem.mesh()
    calls = 0
    with np.errstate(all="ignore"):
        y0, p0 = problem.sector_guess(float(area_stretch), x)
        res = _run(problem, x, y0, p0, tol, max_nodes)
        calls += 1
        marching = 0
        message = res.message
        # marching cannot help when the mesh refinement itself fails (max_nodes)
        if not res.success and march and res.status != 1:
            # natural continuation in t = ln(lambda_A) from the exact reference state
            first = res.message
            t_end, t = math.log(area_stretch), 0.0
            dt = math.copysign(min(0.2, abs(t_end)), t_end)
            ref = _Problem(law, rho, 1.0, eps)
            xg, (yg, pg), scale_g = (x,) + (ref.reference_guess(x),) + (ref.area_scale,)
            ok = False
            while abs(dt) >= 1e-3 and time.perf_counter() - started < max_time:
                t_new = t_end if abs(t_end - t) <= abs(dt) * 1.0000001 else t + dt
                step_problem = _Problem(law, rho, math.exp(t_new), eps)
                yg_step = yg.copy()
                yg_step[4] *= step_problem.area_scale / scale_g  # q = A / (lambda_A A0)
                r = _run(step_problem, xg, yg_step, pg, tol if t_new == t_end else max(tol, 1e-6), max_nodes)
                calls += 1
                if r.success:
                    marching += 1
                    t, xg, yg, pg, scale_g = t_new, r.x, r.y, r.p, step_problem.area_scale
                    if t == t_end:
                        res, ok, problem = r, True, step_problem
                        break
                    dt = math.copysign(min(1.5 * abs(dt), 0.4), t_end)
                else:
                    dt *= 0.5
            message = (f"converged after {marching} marching steps (direct: {first})" if ok
                       else f"failed: direct: {first}; marching stopped at lambda_A={math.exp(t):.6g}")
    elapsed = time.perf_counter() - started
    if not res.success:
        return BVPResult(math.nan, math.nan, False, message, len(res.x), marching, calls,
                         float(np.max(res.rms_residuals)) if res.rms_residuals is not None else math.nan,
                         float(area_stretch), problem.rho, tol, elapsed)
    return BVPResult(float(res.p[0]), float(res.p[1]), True, message, len(res.x), marching, calls,
                     float(np.max(res.rms_residuals)), float(area_stretch), problem.rho, tol, elapsed, res)


if __name__ == "__main__":  # a quick self-check
    import argparse

    import shells

    ap = argparse.ArgumentParser(description="solve_bvp equilibrium of a neo-Hookean droploon")
    ap.add_argument("--alpha", type=float, default=10.0)
    ap.add_argument("--rho", type=float, default=0.5)
    ap.add_argument("--area-stretch", type=float, default=2.0)
    ap.add_argument("--tol", type=float, nargs="*", default=[1e-4, 1e-6, 1e-8, 1e-10])
    args = ap.parse_args()
    law = shells.NeoHooke(alpha=args.alpha)
    ref = shells.solve(shells.Scene(model=law, capillary_ratio=args.rho), area_stretch=args.area_stretch,
                       discretisation=shells.Discretisation(64, 6)).pressure
    for tol in args.tol:
        r = solve_bvp_equilibrium(law, args.rho, args.area_stretch, tol=tol)
        err = abs(r.pressure - ref) / abs(ref) if r.converged else math.nan
        print(f"tol={tol:.0e}: P={r.pressure:.15g} rel. error {err:.2e} nodes={r.nodes} "
              f"time={r.elapsed * 1e3:.1f} ms ({r.message})")
