"""The profile of an equilibrium as an xarray.Dataset over the undeformed arclength s0."""
from __future__ import annotations

import numpy as np
import xarray as xr

from .algebraic import invert_meridional_stretch
from .equations import GibbsShapeModel, reference_states_numpy

__all__ = ["profile_dataset", "stage_integration_matrix", "profile_arrays"]

PROFILE_UNITS = {
    "r": "R0",
    "z": "R0",
    "psi": "rad",
    "lambda_s": "1",
    "lambda_phi": "1",
    "sigma_s": "gamma0",
    "sigma_phi": "gamma0",
    "s": "R0",
    "r0": "R0",
    "z0": "R0",
}
PROFILE_DESCRIPTIONS = {
    "r": "radial coordinate of the deformed meridian",
    "z": "axial coordinate of the deformed meridian (apex at z = 0)",
    "psi": "tangent angle of the meridian",
    "lambda_s": "meridional stretch ds/ds0",
    "lambda_phi": "circumferential stretch r/r0",
    "sigma_s": "meridional tension",
    "sigma_phi": "circumferential tension",
    "s": "deformed arclength from the apex",
    "r0": "radial coordinate of the reference sphere",
    "z0": "axial coordinate of the reference sphere",
}


def stage_integration_matrix(scheme) -> np.ndarray:
    """a[j, k] = integral over [0, tau_j] of the k-th stage Lagrange polynomial, shape (d, d)."""
    x, wq = np.polynomial.legendre.leggauss(24)
    out = np.empty((scheme.degree, scheme.degree))
    for j, tj in enumerate(scheme.tau):  # loop over the d stages
        pts = 0.5 * tj * (x + 1.0)
        out[j] = 0.5 * tj * wq @ scheme.stage_interpolation_matrix(pts)
    return out


def _apex_stretch(discretised, w) -> float:
    """lambda_s = lambda_phi at the apex, where the stretch is isotropic.

    The law is inverted for the apex tension; where that is ill-conditioned or impossible
    (the neo-Hookean tension saturates at 1 + alpha/3 for large stretch, and the apex node
    value carries the discretisation error) the stage polynomial of lambda_s is extrapolated
    to s0 = 0 instead.
    """
    from scipy.optimize import brentq

    from .interpolate import evaluate_algebraic

    law = discretised.scene.model
    extrapolated = float(evaluate_algebraic(discretised, w, np.array([0.0]))[0, 0])
    tension = float(discretised.bvp.layout.states(w)[0][0, 3, 0])
    f = lambda lam: float(law.sphere_tension(lam)) - tension
    lo, hi = 0.5 * extrapolated, 2.0 * extrapolated
    if f(lo) < 0 < f(hi):
        inverted = brentq(f, lo, hi, xtol=1e-15)
        if abs(inverted - extrapolated) < 1e-3 * extrapolated:
            return inverted
    return extrapolated


def profile_arrays(sol) -> dict:
    """Profile values at the apex, the collocation points and the rim (NumPy arrays)."""
    disc = sol.discretised
    lay, sch, model = disc.bvp.layout, disc.bvp.scheme, disc.bvp.model
    law, ref = sol.scene.model, sol.scene.reference
    length = ref.length
    z, end = lay.states(sol.w)
    y = lay.algebraic(sol.w)
    g = lay.globals(sol.w)
    h = np.diff(disc.nodes)
    s0_stage = length * (disc.nodes[:-1, None] + h[:, None] * sch.tau[None, :])
    stage = z[:, :, 1:].copy()  # (N, n_x, d), deviations from the reference for r, z, psi
    stage[:, :3, :] += np.transpose(reference_states_numpy(s0_stage, 3), (1, 0, 2))
    end = end.copy()
    end[:3] += reference_states_numpy(np.array(length), 3)
    if isinstance(model, GibbsShapeModel):
        ls_stage = np.full(s0_stage.shape, g[2])
        sig_stage = np.full(s0_stage.shape, g[1])
        ls_apex = ls_rim = g[2]
        sig_apex = sig_rim = g[1]
    else:
        ls_stage = y[:, 0, :]
        sig_stage = stage[:, 3, :]
        sig_apex, sig_rim = z[0, 3, 0], end[3]
        ls_apex = _apex_stretch(disc, sol.w)
        ls_rim = float(invert_meridional_stretch(law, np.array([sig_rim]), np.array([1.0]))[0])
    s0 = np.concatenate([[0.0], s0_stage.ravel(), [length]])
    r = np.concatenate([[0.0], stage[:, 0, :].ravel(), [end[0]]])
    lambda_s = np.concatenate([[ls_apex], ls_stage.ravel(), [ls_rim]])
    with np.errstate(invalid="ignore", divide="ignore"):
        lambda_phi = np.where(s0 > 0, r / np.sin(s0), ls_apex)
    lambda_phi[-1] = end[0] / ref.rho
    if isinstance(model, GibbsShapeModel):
        sigma_s = sigma_phi = np.full_like(s0, g[1])
    else:
        sigma_s = np.concatenate([[sig_apex], sig_stage.ravel(), [sig_rim]])
        sigma_phi = law.stresses(lambda_s, lambda_phi)[1]
    # deformed arclength: exact integral of the stage polynomial of lambda_s
    a = stage_integration_matrix(sch)
    totals = h * length * (ls_stage @ sch.weights)
    starts = np.concatenate([[0.0], np.cumsum(totals)])
    s_stage = starts[:-1, None] + h[:, None] * length * (ls_stage @ a.T)
    s = np.concatenate([[0.0], s_stage.ravel(), [starts[-1]]])
    return {
        "s0": s0,
        "r": r,
        "z": np.concatenate([[0.0], stage[:, 1, :].ravel(), [end[1]]]),
        "psi": np.concatenate([[0.0], stage[:, 2, :].ravel(), [end[2]]]),
        "lambda_s": lambda_s,
        "lambda_phi": lambda_phi,
        "sigma_s": sigma_s,
        "sigma_phi": sigma_phi,
        "s": s,
        "r0": np.sin(s0),
        "z0": 1.0 - np.cos(s0),
    }


def profile_dataset(sol) -> xr.Dataset:
    """xarray.Dataset with dimension ``s0`` and the variables of :data:`PROFILE_UNITS`."""
    arrays = profile_arrays(sol)
    s0 = arrays.pop("s0")
    data_vars = {
        name: ("s0", values, {"units": PROFILE_UNITS[name], "long_name": PROFILE_DESCRIPTIONS[name]})
        for name, values in arrays.items()
    }
    ds = xr.Dataset(data_vars, coords={"s0": ("s0", s0, {"units": "R0", "long_name": "undeformed arclength from the apex"})})
    ds.attrs.update(sol.scene.attrs())
    ds.attrs.update({k: v for k, v in sol.discretised.discretisation.attrs().items()})
    ds.attrs.update(
        pressure=sol.pressure,
        area_stretch=sol.area_stretch,
        volume_stretch=sol.volume_stretch,
        points="apex, collocation points, rim",
    )
    return ds


def profile_on_grid(discretised, w: np.ndarray, t: np.ndarray) -> dict:
    """Profile variables at normalised arclengths t in [0, 1] (NumPy arrays of len(t)).

    States come from the collocation polynomials; lambda_s is obtained by inverting the law
    pointwise (isotropic at the apex t = 0); for Gibbs the uniform gauge stretch is used.
    """
    from .interpolate import evaluate_states

    law, ref = discretised.scene.model, discretised.scene.reference
    model = discretised.bvp.model
    g = discretised.bvp.layout.globals(w)
    s0 = ref.length * np.asarray(t, dtype=float)
    x = evaluate_states(discretised, w, t)
    x[:3] += reference_states_numpy(s0, 3)
    r, z, psi = x[0], x[1], x[2]
    apex = s0 == 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        lambda_phi = r / np.sin(s0)
    if isinstance(model, GibbsShapeModel):
        lambda_s = np.full_like(s0, g[2])
        lambda_phi[apex] = g[2]
        sigma_s = sigma_phi = np.full_like(s0, g[1])
    else:
        sigma_s = x[3]
        lambda_s = np.empty_like(s0)
        if np.any(apex):
            lambda_s[apex] = _apex_stretch(discretised, w)
            lambda_phi[apex] = lambda_s[apex]
        from .interpolate import evaluate_algebraic

        interpolated = evaluate_algebraic(discretised, w, np.asarray(t)[~apex])[0]
        try:  # the law inverted for the state sigma_s, from the interpolated algebraic unknowns
            lambda_s[~apex] = invert_meridional_stretch(law, sigma_s[~apex], lambda_phi[~apex], initial=np.clip(interpolated, 1e-3, None))
        except ArithmeticError:  # e.g. a linear law pushed to lambda_s <= 0: keep the interpolation
            lambda_s[~apex] = interpolated
        sigma_phi = law.stresses(lambda_s, lambda_phi)[1]
    return {"r": r, "z": z, "psi": psi, "lambda_s": lambda_s, "lambda_phi": lambda_phi, "sigma_s": sigma_s, "sigma_phi": sigma_phi}
