"""Pointwise inversion of a local constitutive law: lambda_s (and aux) from sigma_s and lambda_phi.

Used to report the stretches where the collocation unknowns do not hold them (the apex, the
rim, arbitrary output points).  The law is monotone in lambda_s for every law shipped here,
so a safeguarded vectorised Newton iteration in log(lambda_s) converges from the isotropic
guess.
"""
from __future__ import annotations

import numpy as np

__all__ = ["invert_meridional_stretch"]


def invert_meridional_stretch(law, sigma_s, lambda_phi, *, tol=1e-14, max_iter=60, initial=None):
    """Solve sigma_s(lambda_s, lambda_phi) = sigma_s for lambda_s (NumPy arrays, same shape).

    ``initial`` (same shape, > 0) starts the iteration (default: lambda_phi).

    Raises
    ------
    ArithmeticError
        If the iteration does not converge (e.g. a tension the law cannot reach).
    """
    sigma_s = np.asarray(sigma_s, dtype=float)
    lambda_phi = np.broadcast_to(np.asarray(lambda_phi, dtype=float), sigma_s.shape)
    start = lambda_phi if initial is None else np.broadcast_to(np.asarray(initial, dtype=float), sigma_s.shape)
    log_ls = np.log(np.clip(start, 1e-6, None)).copy()
    step_h = 1e-7
    for _ in range(max_iter):
        ls = np.exp(log_ls)
        f = law.stresses(ls, lambda_phi)[0] - sigma_s
        fp = (law.stresses(ls * np.exp(step_h), lambda_phi)[0] - law.stresses(ls * np.exp(-step_h), lambda_phi)[0]) / (2 * step_h)
        with np.errstate(divide="ignore", invalid="ignore"):
            delta = np.where(fp > 0, -f / fp, 0.0)
        delta = np.clip(delta, -0.5, 0.5)
        log_ls = log_ls + delta
        if np.all(np.abs(delta) < tol * 10) or np.all(np.abs(f) <= tol * (1 + np.abs(sigma_s))):
            ls = np.exp(log_ls)
            return ls
    residual = np.max(np.abs(law.stresses(np.exp(log_ls), lambda_phi)[0] - sigma_s))
    if residual > 1e-9:
        raise ArithmeticError(f"could not invert the {law.name} law for lambda_s (residual {residual:.2e})")
    return np.exp(log_ls)
