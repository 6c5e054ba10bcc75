"""The profile of an equilibrium as an xarray.Dataset over the undeformed arclength s0."""
from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from continuation.collocation import evaluate_algebraic, evaluate_states

from .algebraic import invert_meridional_stretch
from .geometry import reference_shape

if TYPE_CHECKING:
    import xarray as xr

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


def bracketed_root(f, lo: float, hi: float, xtol: float = 1e-15, max_iter: int = 200) -> float:
    """The root of a continuous scalar f with f(lo) < 0 < f(hi): secant steps kept inside a shrinking bracket.

    (Regula falsi with the Illinois modification, bisection when it stalls; NumPy-free and
    scipy-free: the profile of every branch point needs one, and importing scipy.optimize
    costs more than a whole branch.)
    """
    f_lo, f_hi = f(lo), f(hi)
    side = 0
    for _ in range(max_iter):
        if hi - lo <= xtol * max(1.0, abs(lo)):
            break
        x = (lo * f_hi - hi * f_lo) / (f_hi - f_lo) if f_hi != f_lo else 0.5 * (lo + hi)
        if not lo < x < hi:
            x = 0.5 * (lo + hi)
        fx = f(x)
        if fx == 0.0:
            return x
        if fx < 0:
            lo, f_lo = x, fx
            if side == -1:
                f_hi *= 0.5  # Illinois: the retained end is halved after two steps on one side
            side = -1
        else:
            hi, f_hi = x, fx
            if side == 1:
                f_lo *= 0.5
            side = 1
    return 0.5 * (lo + hi)


def _apex_stretch(discretised, w) -> float:
    """lambda_s = lambda_phi at the apex, where the stretch is isotropic.

    The law is inverted for the apex tension; where that is ill-conditioned or impossible
    (the neo-Hookean tension saturates at 1 + alpha/3 for large stretch, and the apex node
    value carries the discretisation error) the stage polynomial of lambda_s is extrapolated
    to s0 = 0 instead.
    """
    law = discretised.scene.model
    m = discretised.bvp.model
    extrapolated = float(evaluate_algebraic(discretised, w, np.array([0.0]))[m.algebraic_index("lambda_s"), 0])
    tension = float(discretised.bvp.layout.states(w)[0][0, m.state_index("sigma_s"), 0])
    f = lambda lam: float(law.sphere_tension(lam)) - tension
    lo, hi = 0.5 * extrapolated, 2.0 * extrapolated
    if f(lo) < 0 < f(hi):
        inverted = bracketed_root(f, lo, hi, xtol=1e-15)
        if abs(inverted - extrapolated) < 1e-3 * extrapolated:
            return inverted
    return extrapolated


def full_states(discretised, w: np.ndarray, s0_stage: np.ndarray) -> tuple:
    """States by name (deviations plus the reference sector) at the stages (N, d), the apex and the rim."""
    lay, m = discretised.bvp.layout, discretised.bvp.model
    length = discretised.scene.reference.length
    z, end = lay.states(w)
    ref_stage, ref_rim = reference_shape(s0_stage), reference_shape(np.array(length))
    stage, apex, rim = {}, {}, {}
    for i, name in enumerate(m.states):
        stage[name] = z[:, i, 1:] + (ref_stage[name][0] if name in ref_stage else 0.0)
        rim[name] = end[i] + (ref_rim[name][0] if name in ref_rim else 0.0)
        apex[name] = z[0, i, 0]  # the reference vanishes at the apex (r = z = psi = 0)
    return stage, apex, rim


def profile_arrays(sol) -> dict:
    """Profile values at the apex, the collocation points and the rim (NumPy arrays)."""
    disc = sol.discretised
    lay, sch, model = disc.bvp.layout, disc.bvp.scheme, disc.bvp.model
    law, ref = sol.scene.model, sol.scene.reference
    length = ref.length
    y = lay.algebraic(sol.w)
    h = np.diff(disc.nodes)
    s0_stage = length * (disc.nodes[:-1, None] + h[:, None] * sch.tau[None, :])
    stage, apex, end = full_states(disc, sol.w, s0_stage)
    uniform = not law.local
    if uniform:
        ls_apex = ls_rim = lay.glob(sol.w, "lambda_s")
        tension = lay.glob(sol.w, "tension")
        ls_stage = np.full(s0_stage.shape, ls_apex)
        sig_stage = np.full(s0_stage.shape, tension)
        sig_apex = sig_rim = tension
    else:
        ls_stage = y[:, model.algebraic_index("lambda_s"), :]
        sig_stage = stage["sigma_s"]
        sig_apex, sig_rim = apex["sigma_s"], end["sigma_s"]
        ls_apex = _apex_stretch(disc, sol.w)
        ls_rim = float(invert_meridional_stretch(law, np.array([sig_rim]), np.array([1.0]))[0])
    s0 = np.concatenate([[0.0], s0_stage.ravel(), [length]])
    r = np.concatenate([[0.0], stage["r"].ravel(), [end["r"]]])
    lambda_s = np.concatenate([[ls_apex], ls_stage.ravel(), [ls_rim]])
    with np.errstate(invalid="ignore", divide="ignore"):
        lambda_phi = np.where(s0 > 0, r / np.sin(s0), ls_apex)
    lambda_phi[-1] = end["r"] / ref.rho
    if uniform:
        sigma_s = sigma_phi = np.full_like(s0, sig_apex)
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
        "z": np.concatenate([[0.0], stage["z"].ravel(), [end["z"]]]),
        "psi": np.concatenate([[0.0], stage["psi"].ravel(), [end["psi"]]]),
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
    import xarray as xr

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


def _inverted(law, sigma_s, lambda_phi, psi, r, s0, interpolated) -> np.ndarray:
    """lambda_s of a local law at points off the apex: the law inverted for the state sigma_s.

    By the law's compiled function (:func:`shells.measures.rim_anisotropy`: Newton with exact
    derivatives, generated C where available) from the interpolated algebraic unknowns; where it
    does not converge, by the NumPy iteration (:func:`shells.algebraic.invert_meridional_stretch`);
    where that fails too (e.g. a linear law pushed to lambda_s <= 0), the interpolation is kept.
    """
    from .measures import rim_anisotropy  # (measures is heavier; profile is imported by solve)

    start = np.clip(interpolated, 1e-3, None)
    lambda_s = np.asarray(rim_anisotropy(law, sigma_s, lambda_phi, psi, r, s0, guess=start)["lambda_s"], dtype=float)
    failed = ~np.isfinite(lambda_s)
    if failed.any():
        try:
            lambda_s[failed] = invert_meridional_stretch(law, sigma_s[failed], lambda_phi[failed], initial=start[failed])
        except ArithmeticError:
            lambda_s[failed] = interpolated[failed]
    return lambda_s


def profile_on_grid(discretised, w: np.ndarray, t: np.ndarray) -> dict:
    """Profile variables at normalised arclengths t in [0, 1] (NumPy arrays of len(t)).

    States come from the collocation polynomials; lambda_s is obtained by inverting the law
    pointwise (isotropic at the apex t = 0); for Gibbs the uniform gauge stretch is used.
    """
    law, ref = discretised.scene.model, discretised.scene.reference
    model, lay = discretised.bvp.model, discretised.bvp.layout
    s0 = ref.length * np.asarray(t, dtype=float)
    x = evaluate_states(discretised, w, t)
    shape = reference_shape(s0)
    r, z, psi = (x[model.state_index(name)] + shape[name][0] for name in ("r", "z", "psi"))
    apex = s0 == 0.0
    with np.errstate(invalid="ignore", divide="ignore"):
        lambda_phi = r / np.sin(s0)
    if not law.local:
        lambda_s = np.full_like(s0, lay.glob(w, "lambda_s"))
        lambda_phi[apex] = lay.glob(w, "lambda_s")
        sigma_s = sigma_phi = np.full_like(s0, lay.glob(w, "tension"))
    else:
        sigma_s = x[model.state_index("sigma_s")]
        lambda_s = np.empty_like(s0)
        if np.any(apex):
            lambda_s[apex] = _apex_stretch(discretised, w)
            lambda_phi[apex] = lambda_s[apex]
        interpolated = evaluate_algebraic(discretised, w, np.asarray(t)[~apex])[model.algebraic_index("lambda_s")]
        inner = ~apex
        lambda_s[inner] = _inverted(law, sigma_s[inner], lambda_phi[inner], psi[inner], r[inner], s0[inner], interpolated)
        sigma_phi = law.stresses(lambda_s, lambda_phi)[1]
    return {"r": r, "z": z, "psi": psi, "lambda_s": lambda_s, "lambda_phi": lambda_phi, "sigma_s": sigma_s, "sigma_phi": sigma_phi}
