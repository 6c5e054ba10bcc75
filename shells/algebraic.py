"""Pointwise inversion of a local constitutive law: lambda_s (and aux) from sigma_s and lambda_phi.

Used to report the stretches where the collocation unknowns do not hold them (the apex, the
rim, arbitrary output points).  The law is monotone in lambda_s for every law shipped here,
so a safeguarded vectorised Newton iteration in log(lambda_s) converges from the isotropic
guess.
"""
from __future__ import annotations

import numpy as np

__all__ = ["invert_meridional_stretch", "consistent_algebraic"]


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


def consistent_algebraic(discretised, w: np.ndarray) -> np.ndarray:
    """``w`` with its algebraic unknowns (lambda_s and the law's auxiliaries) re-solved from its states.

    At every collocation point the law is inverted for the state sigma_s at lambda_phi = r / sin s0
    (:func:`shells.measures.rim_anisotropy`, from the algebraic unknowns of ``w``); where it does not
    converge the unknowns of ``w`` are kept.  A solution prolongated to another mesh carries
    algebraic unknowns interpolated by polynomials of degree d - 1, which near a tension-free
    state (sigma_s -> 0, where lambda_s depends steeply on sigma_s) leave residuals of O(1) that
    Newton cannot descend from; the states interpolate well.  Global laws have no algebraic unknowns.
    """
    from .geometry import reference_shape
    from .measures import rim_anisotropy

    law = discretised.scene.model
    if not law.local:
        return w
    bvp, ref = discretised.bvp, discretised.scene.reference
    lay, model, sch = bvp.layout, bvp.model, bvp.scheme
    nodes = np.asarray(discretised.nodes, dtype=float)
    z, end = lay.states(w)  # (N, n_x, d + 1): the nodes 0, tau_1..tau_d of every interval
    y = lay.algebraic(w)  # (N, n_y, d)
    s0 = ref.length * (nodes[:-1, None] + np.diff(nodes)[:, None] * sch.tau[None, :])  # (N, d)
    shape = reference_shape(s0)
    r = z[:, model.state_index("r"), 1:] + shape["r"][0]
    psi = z[:, model.state_index("psi"), 1:] + shape["psi"][0]
    sigma = z[:, model.state_index("sigma_s"), 1:]
    rows = [model.algebraic_index("lambda_s")] + [model.algebraic_index(name) for name in law.aux_names]
    guess = np.stack([y[:, i, :] for i in rows])  # (1 + n_aux, N, d)
    solved = rim_anisotropy(law, sigma, r / np.sin(s0), psi, r, s0, guess=guess.reshape(len(rows), -1))
    values = np.concatenate([solved["lambda_s"][None], solved["aux"]])  # (1 + n_aux, N, d)
    ok = np.isfinite(values).all(axis=0)
    y = y.copy()
    for k, i in enumerate(rows):
        y[:, i, :] = np.where(ok, values[k], y[:, i, :])
    return lay.pack(z, y, end, lay.globals(w))
