"""Evaluation of collocation solutions between mesh points and transfer between meshes."""
from __future__ import annotations

import numpy as np

__all__ = ["locate", "evaluate_states", "evaluate_algebraic", "prolongate"]


def locate(nodes: np.ndarray, t: np.ndarray):
    """Interval index and local coordinate tau in [0, 1] of points t in [0, 1]."""
    t = np.asarray(t, dtype=float)
    index = np.clip(np.searchsorted(nodes, t, side="right") - 1, 0, len(nodes) - 2)
    h = nodes[index + 1] - nodes[index]
    return index, (t - nodes[index]) / h


def evaluate_states(discretised, w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """States at normalised arclengths t, shape (n_x, len(t)) (degree-d polynomials per interval)."""
    lay, sch = discretised.bvp.layout, discretised.bvp.scheme
    z, _ = lay.states(w)  # (N, n_x, d + 1)
    index, tau = locate(discretised.nodes, t)
    basis = sch.interpolation_matrix(tau)  # (M, d + 1)
    return np.einsum("mk,mxk->xm", basis, z[index])


def evaluate_algebraic(discretised, w: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Algebraic unknowns at t from the degree d - 1 polynomial through the stage values, shape (n_y, len(t))."""
    lay, sch = discretised.bvp.layout, discretised.bvp.scheme
    y = lay.algebraic(w)  # (N, n_y, d)
    index, tau = locate(discretised.nodes, t)
    basis = sch.stage_interpolation_matrix(tau)
    return np.einsum("mk,mxk->xm", basis, y[index])


def prolongate(coarse, w: np.ndarray, fine) -> np.ndarray:
    """Unknown vector of ``fine`` interpolating the solution ``w`` of ``coarse`` (same law)."""
    lay_f, sch_f = fine.bvp.layout, fine.bvp.scheme
    h = np.diff(fine.nodes)
    t_nodes = (fine.nodes[:-1, None] + h[:, None] * sch_f.nodes[None, :]).ravel()
    states = evaluate_states(coarse, w, t_nodes)  # (n_x, N (d+1))
    z = states.T.reshape(lay_f.intervals, lay_f.degree + 1, lay_f.n_x).transpose(0, 2, 1)
    end = evaluate_states(coarse, w, np.array([1.0]))[:, 0]
    t_stages = (fine.nodes[:-1, None] + h[:, None] * sch_f.tau[None, :]).ravel()
    if lay_f.n_y:
        alg = evaluate_algebraic(coarse, w, t_stages)
        y = alg.T.reshape(lay_f.intervals, lay_f.degree, lay_f.n_y).transpose(0, 2, 1)
    else:
        y = np.zeros((lay_f.intervals, 0, lay_f.degree))
    return lay_f.pack(z, y, end, coarse.bvp.layout.globals(w))
