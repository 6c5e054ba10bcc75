"""Evaluation of collocation solutions between mesh points and transfer between meshes.

The functions take *discretised* objects: anything with ``bvp`` (a
:class:`~continuation.collocation.CompiledBVP`) and ``nodes`` (its mesh on [0, 1]), see
:class:`~continuation.collocation.protocols.Discretised`.
"""
from __future__ import annotations

from functools import lru_cache
from typing import TYPE_CHECKING, Tuple

import numpy as np

from .._typing import ArrayLike, FloatArray, IntArray

if TYPE_CHECKING:
    from .protocols import Discretised

__all__ = ["locate", "evaluate_states", "evaluate_algebraic", "prolongate"]


def locate(nodes: FloatArray, t: ArrayLike) -> Tuple[IntArray, FloatArray]:
    """Interval index and local coordinate tau in [0, 1] of points t in [0, 1]."""
    t = np.asarray(t, dtype=float)
    index = np.clip(np.searchsorted(nodes, t, side="right") - 1, 0, len(nodes) - 2)
    h = nodes[index + 1] - nodes[index]
    return index, (t - nodes[index]) / h


def evaluate_states(discretised: Discretised, w: FloatArray, t: ArrayLike) -> FloatArray:
    """States at normalised arclengths t, shape (n_x, len(t)) (degree-d polynomials per interval)."""
    lay, sch = discretised.bvp.layout, discretised.bvp.scheme
    z, _ = lay.states(w)  # (N, n_x, d + 1)
    index, tau = locate(discretised.nodes, t)
    basis = sch.interpolation_matrix(tau)  # (M, d + 1)
    states: FloatArray = np.einsum("mk,mxk->xm", basis, z[index])
    return states


def evaluate_algebraic(discretised: Discretised, w: FloatArray, t: ArrayLike) -> FloatArray:
    """Algebraic unknowns at t from the degree d - 1 polynomial through the stage values, shape (n_y, len(t))."""
    lay, sch = discretised.bvp.layout, discretised.bvp.scheme
    y = lay.algebraic(w)  # (N, n_y, d)
    index, tau = locate(discretised.nodes, t)
    basis = sch.stage_interpolation_matrix(tau)
    algebraic: FloatArray = np.einsum("mk,mxk->xm", basis, y[index])
    return algebraic


@lru_cache(maxsize=32)
def _halving_matrices(degree: int, kind: str) -> Tuple[FloatArray, FloatArray, FloatArray]:
    """Interpolation matrices from one interval to its two halves (node and stage values).

    Returns (states (2 (d+1), d+1), end (d+1,), algebraic (2 d, d)): rows are the fine nodes
    [0, tau] / 2 and (1 + [0, tau]) / 2 of the two halves, columns the coarse nodes.
    """
    from .scheme import scheme

    sch = scheme(degree, kind)
    node_points = np.concatenate([0.5 * sch.nodes, 0.5 + 0.5 * sch.nodes])
    stage_points = np.concatenate([0.5 * sch.tau, 0.5 + 0.5 * sch.tau])
    return sch.interpolation_matrix(node_points), sch.interpolation_matrix(np.array([1.0]))[0], sch.stage_interpolation_matrix(stage_points)


def _prolongate_halved(coarse: Discretised, w: FloatArray, fine: Discretised) -> FloatArray:
    """prolongate() when ``fine`` splits every interval of ``coarse`` in two: constant local matrices."""
    lay_c, lay_f = coarse.bvp.layout, fine.bvp.layout
    states_m, end_m, alg_m = _halving_matrices(lay_c.degree, coarse.bvp.scheme.kind)
    z, _ = lay_c.states(w)  # (N, n_x, d + 1)
    zf = np.einsum("pk,ixk->ipx", states_m, z)  # (N, 2 (d+1), n_x)
    zf = zf.reshape(lay_c.intervals, 2, lay_c.degree + 1, lay_c.n_x).reshape(lay_f.intervals, lay_c.degree + 1, lay_c.n_x)
    end = z[-1] @ end_m
    if lay_f.n_y:
        y = lay_c.algebraic(w)
        yf = np.einsum("pk,ixk->ipx", alg_m, y).reshape(lay_f.intervals, lay_c.degree, lay_c.n_y).transpose(0, 2, 1)
    else:
        yf = np.zeros((lay_f.intervals, 0, lay_f.degree))
    return lay_f.pack(zf.transpose(0, 2, 1), yf, end, lay_c.globals(w))


def prolongate(coarse: Discretised, w: FloatArray, fine: Discretised) -> FloatArray:
    """Unknown vector of ``fine`` interpolating the solution ``w`` of ``coarse`` (same law)."""
    lay_f, sch_f = fine.bvp.layout, fine.bvp.scheme
    if (lay_f.intervals == 2 * coarse.bvp.layout.intervals and sch_f is coarse.bvp.scheme
            and np.array_equal(fine.nodes[::2], coarse.nodes)
            and np.max(np.abs(fine.nodes[1::2] - 0.5 * (coarse.nodes[1:] + coarse.nodes[:-1]))) <= 1e-15):
        return _prolongate_halved(coarse, w, fine)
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
