"""The measures of the anisotropy zone of an equilibrium, from the solution itself (paper Sec. 4.2).

The definitions, long names and units are in :mod:`analysis.anisotropy` (``MEASURES``).  The
contour integrals (``anisotropy_mean``, ``lambda_s_std``, ``lambda_phi_std``,
``contour_length``) are declared in the shape model (:mod:`shells.model`) and integrated by the
collocation quadrature; this module computes what the unknowns of the BVP do not hold at the
rim, with exact formulas from the solution and the shape equations (no resampled profile):

* lambda_s^cap: the law inverted at the rim for the rim tension sigma_s(L0) (a state of the
  BVP) at lambda_phi = r(L0)/sin L0 = 1 (Newton with the law's derivatives by CasADi AD, started
  from the algebraic lambda_s at the last collocation point);
* a' = d(lambda_s/lambda_phi)/ds0 at the rim: z = (lambda_s, auxiliaries) solves
  F(z; sigma_s, lambda_phi) = (sigma_s^law(z, lambda_phi) - sigma_s, aux residuals) = 0, so that

      lambda_phi' = (lambda_s cos psi - lambda_phi cos s0) / sin s0     (r' = lambda_s cos psi, Eq. shape_eqn_rz)
      sigma_s'    = lambda_s cos(psi) (sigma_phi - sigma_s) / r         (Eq. shape_eqn_taus in s0)
      z'          = -F_z^-1 (F_sigma sigma_s' + F_lambda_phi lambda_phi')  (implicit function theorem)
      a'          = lambda_s'/lambda_phi - lambda_s lambda_phi'/lambda_phi^2

  with r, psi, sigma_s the rim values of the collocation solution;
* s0* = a/a' at the rim.  At the reference state (a = a' = 0 at lambda_A = 1) s0* is its limit
  lambda_A -> 1, the ratio (da/dlambda_A)/(da'/dlambda_A) along the tangent dw/dlambda_A of the
  solution (one linear solve with the Jacobian), by a central difference w +- eps dw (relative
  error O(eps^2) = 1e-10); likewise the misfit (the limit shape of a);
* the exponential misfit: a = lambda_s/lambda_phi - 1 at ``MISFIT_POINTS`` points of
  L0 - 2 s0* <= s0 <= L0 from the collocation polynomials (states; lambda_s by the law inverted
  for sigma_s, as :func:`shells.profile.profile_on_grid` does);
* Q = s0* lambda_s^cap / L and Q_estimate = s0* lambda_s^cap / (pi sqrt(lambda_A)).

Error estimates, as for the pressure: every measure is computed again on the refined solution
that :func:`shells.solve.estimate_errors_at` computes anyway (every interval halved); the
error is |q(N) - q(2N)|.  The law functions are built once per law type (a few ms).
"""
from __future__ import annotations

import math
from typing import Dict, Tuple

import casadi as ca
import numpy as np

from analysis.anisotropy import MEASURES, MISFIT_WINDOW, anisotropy_parameter, exponential_misfit, zone_parameter
from continuation.collocation import evaluate_algebraic, evaluate_states, factorize_jacobian
from continuation.collocation.codegen import compiled_functions
from continuation.collocation.kernel import Buffers

from .geometry import reference_shape

__all__ = ["zone_measures", "recorded_measures", "rim_values", "rim_anisotropy", "MISFIT_POINTS"]

#: points of the misfit window (Chebyshev points of L0 - 2 s0* <= s0 <= L0, both ends included)
MISFIT_POINTS = 9
#: step along the tangent dw/dlambda_A of the limit lambda_A -> 1
_LIMIT_STEP = 1e-5
#: below this |a(L0)| the ratio a/a' is replaced by its limit along the tangent
_LIMIT_BELOW = 1e-11

_FUNCTIONS: Dict[type, ca.Function] = {}
_MAPS: Dict[Tuple[type, int], Buffers] = {}


#: Newton steps unrolled in one call of the law function (from a guess within ~1e-2 they converge)
_UNROLLED = 6


def _build(law) -> ca.Function:
    """The law function of a local law: Newton for lambda_s (and aux), then a and a' (scalar inputs)."""
    n_params = len(type(law).parameter_names)
    z = ca.SX.sym("z", 1 + law.n_aux)  # lambda_s, auxiliaries
    sigma, lp, psi, r, s0 = (ca.SX.sym(name) for name in ("sigma_s", "lambda_phi", "psi", "r", "s0"))
    params = ca.SX.sym("params", n_params)

    def residual_of(zz):
        ls = zz[0]
        aux = [zz[1 + k] for k in range(law.n_aux)] or None
        sig_s, sig_phi = law.stress_expr(ls, lp, params, aux)
        res = ca.vertcat(sig_s - sigma, *(law.aux_residual(ls, lp, params, aux) if aux else []))
        return res, sig_phi

    step = ca.Function("step", [z, sigma, lp, params], [z - ca.solve(ca.jacobian(residual_of(z)[0], z), residual_of(z)[0])])
    zk = z
    for _ in range(_UNROLLED):
        zk = step(zk, sigma, lp, params)
    residual, sig_phi = residual_of(zk)
    ls = zk[0]
    zs = ca.SX.sym("zs", 1 + law.n_aux)  # the rates at the converged point, by the implicit function theorem
    res_s, sig_phi_s = residual_of(zs)
    f_z = ca.jacobian(res_s, zs)
    lp_rate = (zs[0] * ca.cos(psi) - lp * ca.cos(s0)) / ca.sin(s0)
    sigma_rate = zs[0] * ca.cos(psi) * (sig_phi_s - sigma) / r
    z_rate = -ca.solve(f_z, ca.jacobian(res_s, sigma) * sigma_rate + ca.jacobian(res_s, lp) * lp_rate)
    a_rate = z_rate[0] / lp - zs[0] * lp_rate / lp ** 2
    rates = ca.Function("rates", [zs, sigma, lp, psi, r, s0, params], [a_rate, z_rate[0], lp_rate])
    a_rate, ls_rate, lp_rate = rates(zk, sigma, lp, psi, r, s0, params)
    # one output (rows: z, residual, a, a', lambda_s', lambda_phi'): one conversion per call
    return ca.Function("rim_anisotropy", [z, sigma, lp, psi, r, s0, params],
                       [ca.vertcat(zk, residual, ls / lp - 1.0, a_rate, ls_rate, lp_rate)])


def _mapped(law, n: int) -> Buffers:
    """The law function mapped over n points (the law parameters shared), with preallocated buffers.

    Generated C where available (:func:`continuation.collocation.codegen.compiled_functions`, the
    same values bit for bit); buffers shared by every call for this law type and n (one thread).
    """
    key = (type(law), n)
    if key not in _MAPS:
        if type(law) not in _FUNCTIONS:
            _FUNCTIONS[type(law)] = compiled_functions([_build(law)])[0]
        _MAPS[key] = Buffers(_FUNCTIONS[type(law)].map("rim_anisotropy_map", "serial", n, [6], []))
    return _MAPS[key]


def rim_anisotropy(law, sigma_s, lambda_phi, psi, r, s0, guess=None, *, max_calls: int = 5) -> dict:
    """lambda_s, a = lambda_s/lambda_phi - 1 and a' = da/ds0 at points of a meridian (vectorised).

    Parameters
    ----------
    law : a local law
    sigma_s, lambda_phi, psi, r, s0 : arrays of one shape
        Meridional tension, circumferential stretch, tangent angle, radius and undeformed
        arclength at the points (the rim: s0 = L0, r = rho, lambda_phi = 1).
    guess : array, optional
        Starting lambda_s (e.g. the algebraic unknown at the nearest collocation point), or rows
        (lambda_s, auxiliaries); default lambda_phi.

    Returns
    -------
    dict of arrays: ``lambda_s``, ``anisotropy`` (a), ``anisotropy_slope`` (a'),
    ``lambda_s_slope`` (lambda_s'), ``lambda_phi_slope`` (lambda_phi'), and ``aux`` (the law's
    auxiliary unknowns, shape (n_aux,) + the points' shape).  nan where the inversion does not
    converge (residual of the law above 1e-12).
    """
    sigma_s, lambda_phi, psi, r, s0 = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (sigma_s, lambda_phi, psi, r, s0)))
    shape, n = sigma_s.shape, sigma_s.size
    rows = [np.asarray(v, dtype=float).reshape(1, n) for v in (sigma_s, lambda_phi, psi, r, s0)]
    z = np.asarray(lambda_phi if guess is None else guess, dtype=float).reshape(-1, n)
    if z.shape[0] == 1 and law.n_aux:
        z = np.vstack([z, np.asarray(law.aux_values(z[0], rows[1][0]), dtype=float).reshape(law.n_aux, n)])
    function = _mapped(law, n)
    inputs = function.inputs  # column-major: (1 + n_aux, n) is (n, 1 + n_aux) row-major
    for buffer, row in zip(inputs[1:6], rows):
        buffer[:] = row[0]
    inputs[6][:] = law.parameter_vector()
    m = z.shape[0]
    for _ in range(max_calls):
        inputs[0][:] = z.T.ravel()
        function()
        values = function.outputs[0].reshape(n, -1).T
        z, residual = values[:m].copy(), values[m:2 * m]
        converged = (np.abs(residual) <= 1e-12 * np.maximum(1.0, np.abs(rows[0]))).all(axis=0) & np.isfinite(z[0])
        if converged.all():
            break
    a, a_rate, ls_rate, lp_rate = values[2 * m:]
    out = {"lambda_s": z[0].copy(), "anisotropy": a.copy(), "anisotropy_slope": a_rate.copy(),
           "lambda_s_slope": ls_rate.copy(), "lambda_phi_slope": lp_rate.copy()}
    for values in out.values():
        values[~converged] = np.nan
    result = {key: values.reshape(shape) for key, values in out.items()}
    aux = z[1:].copy()
    aux[:, ~converged] = np.nan
    result["aux"] = aux.reshape((law.n_aux,) + shape)  # the law's auxiliary unknowns (rows)
    return result


def rim_values(discretised, w: np.ndarray) -> dict:
    """lambda_s^cap, a(L0) and a'(L0) of a collocation solution (floats).

    A global law (Gibbs) is isotropic: lambda_s^cap = lambda_phi^cap = 1, a = a' = 0.
    """
    law, ref = discretised.scene.model, discretised.scene.reference
    if not law.local:
        return {"lambda_s_cap": 1.0, "anisotropy": 0.0, "anisotropy_rim_slope": 0.0}
    lay, model = discretised.bvp.layout, discretised.bvp.model
    length = ref.length
    _, end = lay.states(w)
    shape = reference_shape(np.array([length]))
    r = end[model.state_index("r")] + float(shape["r"][0][0])
    psi = end[model.state_index("psi")] + float(shape["psi"][0][0])
    sigma = end[model.state_index("sigma_s")]
    guess = lay.algebraic(w)[-1, :, -1]  # lambda_s (and aux) at the last collocation point
    lambda_phi = r / math.sin(length)
    rim = rim_anisotropy(law, sigma, lambda_phi, psi, r, length, guess=guess.reshape(-1, 1))
    return {"lambda_s_cap": float(rim["lambda_s"]), "anisotropy": float(rim["anisotropy"]),
            "anisotropy_rim_slope": float(rim["anisotropy_slope"])}


def _window(discretised, s0_star: float) -> np.ndarray:
    """Normalised arclengths of the misfit window (Chebyshev points, rim included)."""
    length = discretised.scene.reference.length
    x = 0.5 * (1.0 - np.cos(np.linspace(0.0, np.pi, MISFIT_POINTS)))
    width = min(MISFIT_WINDOW * s0_star, 0.999 * length)  # the window stops short of the apex
    return (length - width * (1.0 - x)) / length


def _window_anisotropy(discretised, w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """a = lambda_s/lambda_phi - 1 at normalised arclengths t > 0 from the collocation polynomials.

    The states come from the degree-d polynomials, lambda_s from the law inverted for the
    state sigma_s (started from the interpolated algebraic unknowns), as in
    :func:`shells.profile.profile_on_grid`.
    """
    model, law = discretised.bvp.model, discretised.scene.model
    s0 = discretised.scene.reference.length * t
    x = evaluate_states(discretised, w, t)
    shape = reference_shape(s0)
    r = x[model.state_index("r")] + shape["r"][0]
    psi = x[model.state_index("psi")] + shape["psi"][0]
    guess = evaluate_algebraic(discretised, w, t)
    rim = rim_anisotropy(law, x[model.state_index("sigma_s")], r / np.sin(s0), psi, r, s0, guess=guess)
    return rim["anisotropy"]


def _tangent(discretised, w: np.ndarray, area_stretch: float):
    """dw/dlambda_A at a solution under area control (None if the Jacobian is singular)."""
    theta = discretised.theta("area_stretch", area_stretch)
    _, jac = discretised.evaluate(w, theta)
    lu = factorize_jacobian(jac, discretised.linear_solver)
    if isinstance(lu, Exception):
        return None
    rhs = np.zeros(len(w))
    rhs[discretised.bvp.equation_row(0)] = 1.0
    dw = lu.solve(rhs)
    return dw if np.all(np.isfinite(dw)) else None


def _decay(discretised, w: np.ndarray, area_stretch: float, rim: dict) -> Tuple[float, float]:
    """(s0*, exponential misfit); the limit along the tangent where a(L0) vanishes (lambda_A = 1)."""
    a, slope = rim["anisotropy"], rim["anisotropy_rim_slope"]
    if abs(a) > _LIMIT_BELOW:
        s0_star = a / slope if slope != 0 else float("nan")
        if not (np.isfinite(s0_star) and s0_star > 0):
            return s0_star, float("nan")
        t = _window(discretised, s0_star)
        profile = _window_anisotropy(discretised, w, t)
        length = discretised.scene.reference.length
        return s0_star, exponential_misfit(length * t, profile, length, s0_star, a)
    dw = _tangent(discretised, w, area_stretch)
    if dw is None:
        return float("nan"), float("nan")
    eps = _LIMIT_STEP / max(1.0, float(np.max(np.abs(dw))))
    plus, minus = rim_values(discretised, w + eps * dw), rim_values(discretised, w - eps * dw)
    da = plus["anisotropy"] - minus["anisotropy"]
    dslope = plus["anisotropy_rim_slope"] - minus["anisotropy_rim_slope"]
    s0_star = da / dslope if dslope != 0 else float("nan")
    if not (np.isfinite(s0_star) and s0_star > 0):
        return s0_star, float("nan")
    t = _window(discretised, s0_star)
    profile = _window_anisotropy(discretised, w + eps * dw, t) - _window_anisotropy(discretised, w - eps * dw, t)
    length = discretised.scene.reference.length
    return s0_star, exponential_misfit(length * t, profile, length, s0_star, da)


def _measures(discretised, w: np.ndarray, area_stretch: float, outputs: dict) -> dict:
    rim = rim_values(discretised, w)
    out = {name: float(outputs[name]) for name in ("anisotropy_mean", "lambda_s_std", "lambda_phi_std", "contour_length")}
    out["lambda_s_cap"] = rim["lambda_s_cap"]
    out["anisotropy_rim_slope"] = rim["anisotropy_rim_slope"]
    if discretised.scene.model.local:
        out["s0_star"], out["exponential_misfit"] = _decay(discretised, w, area_stretch, rim)
    else:  # isotropic: no anisotropy zone
        out["s0_star"] = out["exponential_misfit"] = float("nan")
    out["Q"] = float(zone_parameter(out["s0_star"], out["lambda_s_cap"], out["contour_length"]))
    out["Q_estimate"] = anisotropy_parameter(out["s0_star"], out["lambda_s_cap"], area_stretch)
    return out


def zone_measures(discretised, w: np.ndarray, area_stretch: float, errors: dict = None) -> dict:
    """Every measure of :data:`analysis.anisotropy.MEASURES` of a solution and its error estimate.

    Parameters
    ----------
    discretised, w : the solution (its mesh and unknowns) at area stretch ``area_stretch``
    errors : dict, optional
        What :func:`shells.solve.estimate_errors_at` returned for this solution (its
        ``outputs``, ``refined`` and ``refined_outputs`` are re-used); computed if not given.

    Returns
    -------
    dict name -> float with every measure and ``<name>_error`` = |q(N) - q(2N)| (nan when the
    refined problem could not be solved at this area stretch).
    """
    if errors is None:
        from .solve import estimate_errors_at

        errors = estimate_errors_at(discretised, w, area_stretch)
    outputs = errors.get("outputs") or discretised.outputs(w, discretised.theta("area_stretch", area_stretch))
    coarse = _measures(discretised, w, area_stretch, outputs)
    refined = errors.get("refined")
    fine = _measures(refined[0], refined[1], area_stretch, errors["refined_outputs"]) if refined is not None else {}
    out = dict(coarse)
    for name in MEASURES:
        out[f"{name}_error"] = abs(coarse[name] - fine.get(name, float("nan")))
    return out


def recorded_measures(discretised, w: np.ndarray, area_stretch: float, errors: dict = None) -> dict:
    """:func:`zone_measures` without the values the branch carries as monitors (the model's observables).

    What the point callback of :mod:`shells.branch` records with every point (their errors are kept).
    """
    observables = discretised.bvp.model.observables
    return {key: value for key, value in zone_measures(discretised, w, area_stretch, errors).items() if key not in observables}
