"""The kernel-evaluated continuation problem equals the CasADi-differentiated one.

Branches are traced on :class:`continuation.ExternalProblem` objects whose F, J_u, F_p, monitor and
event gradients and fold second derivatives come from per-(law type, degree) kernels by the chain
rule (continuation/collocation/problem.py).  Here every one of them is compared, at a perturbed
state, with a :class:`continuation.Problem` that CasADi differentiates on the expanded graph.
"""
from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

import shells
from continuation import ExternalProblem, Problem
from continuation.collocation import compiled_bvp
from continuation.collocation.problem import CollocationFunctions
from shells.collocation import Discretised
from shells.model import shape_model

LAWS = [shells.NeoHooke(alpha=10.0), shells.Gibbs(alpha=1.0), shells.CompressibleNeoHooke(alpha=2.0),
        shells.NonlinearHooke(alpha=1.0, poisson=0.3)]


def _pair(law, intervals=10):
    model = shape_model(law)
    expanded = compiled_bvp(model, intervals, 4, "legendre", key=("expanded", type(law)), backend="expanded")
    kernel_bvp = compiled_bvp(model, intervals, 4, "legendre", key=type(law))
    monitors = {name: name for name in kernel_bvp.observable_names if name != "area_stretch"}
    events = {"pressure_low": ("pressure", 1e-3)}
    u = ca.SX.sym("u", expanded.size)
    p = ca.SX.sym("p")
    theta = ca.SX.sym("theta", expanded.theta_size - 1)
    full = ca.vertcat(theta, p)
    outputs = dict(zip(expanded.output_names, ca.vertsplit(expanded.outputs(u, full))))
    scalar = lambda name, expr: ca.Function(name, [u, p, theta], [expr])
    reference = Problem(ca.Function("F", [u, p, theta], [expanded.residual(u, full)]),
                        monitors={name: scalar(name, outputs[name]) for name in monitors},
                        events={"pressure_low": scalar("pressure_low", outputs["pressure"] - 1e-3)})
    external = ExternalProblem(CollocationFunctions(kernel_bvp.kernel, intervals, "target", monitors, events))
    return reference, external


@pytest.mark.parametrize("law", LAWS, ids=lambda law: law.name)
def test_every_engine_function_agrees_with_casadi_differentiation(law):
    reference, external = _pair(law)
    rng = np.random.default_rng(3)
    scene = shells.Scene(law, 0.6)
    disc = Discretised(scene, shells.Discretisation(10))
    theta = disc.theta("area_stretch", 1.7)[:-1]
    u = disc.guess(1.7) * (1.0 + 1e-2 * rng.normal(size=disc.bvp.size))
    p = 1.7
    assert np.array_equal(reference.jacobian_pattern[0], external.jacobian_pattern[0])
    assert np.array_equal(reference.jacobian_pattern[1], external.jacobian_pattern[1])
    a, b = reference.linearize(u, p, theta), external.linearize(u, p, theta)
    scale = 1.0 + np.max(np.abs(a.jacobian_values))
    assert np.max(np.abs(a.residual - b.residual)) <= 1e-14 * (1 + np.max(np.abs(a.residual)))
    assert np.max(np.abs(a.jacobian_values - b.jacobian_values)) <= 1e-14 * scale
    assert np.max(np.abs(a.parameter_derivative - b.parameter_derivative)) <= 1e-14
    assert reference.scalar_names == external.scalar_names
    (va, ga), (vb, gb) = reference.scalar_values_and_gradients(u, p, theta), external.scalar_values_and_gradients(u, p, theta)
    assert np.max(np.abs(va - vb)) <= 1e-14 and np.max(np.abs(ga - gb)) <= 1e-13
    w, v = rng.normal(size=reference.n), rng.normal(size=reference.n + 1)
    ha, hb = reference.second_derivative(u, p, theta, w, v), external.second_derivative(u, p, theta, w, v)
    assert np.max(np.abs(ha - hb)) <= 1e-12 * (1 + np.max(np.abs(ha)))
    for key in reference.differentiable_monitors:
        ma = reference.monitor_hessian_vector(key, u, p, theta, v)
        mb = external.monitor_hessian_vector(key, u, p, theta, v)
        assert np.max(np.abs(ma - mb)) <= 1e-12 * (1 + np.max(np.abs(ma))), key


def test_events_on_an_extremum_have_the_active_points_gradient():
    law = shells.NeoHooke(alpha=3.0)
    bvp = compiled_bvp(shape_model(law), 8, 4, "legendre", key=type(law))
    functions = CollocationFunctions(bvp.kernel, 8, "target", {}, {"compression_onset": ("min_tension", 0.0)})
    disc = Discretised(shells.Scene(law, 0.5), shells.Discretisation(8))
    theta = disc.theta("area_stretch", 0.95)[:-1]
    u = disc.guess(0.95) * (1.0 + 1e-3 * np.sin(np.arange(disc.bvp.size)))
    values, gradients = functions.scalars(u, 0.95, theta)
    assert values[0] == pytest.approx(disc.outputs(u, disc.theta("area_stretch", 0.95))["min_tension"], abs=1e-15)
    direction = np.random.default_rng(0).normal(size=u.size)
    h = 1e-7
    up = functions.scalars(u + h * direction, 0.95, theta)[0][0]
    down = functions.scalars(u - h * direction, 0.95, theta)[0][0]
    assert (up - down) / (2 * h) == pytest.approx(gradients[0, :-1] @ direction, rel=1e-5)


def test_block_jacobians_share_a_read_only_structure():
    """Every Jacobian of a block evaluator shares the template's index arrays: they must be read-only."""
    sol = shells.solve(shells.Scene(shells.NeoHooke(alpha=1.0), 0.5), area_stretch=1.5)
    disc = sol.discretised
    _, jac = disc.evaluate(sol.w, disc.theta("area_stretch", 1.5))
    _, other = disc.evaluate(sol.w * 1.0001, disc.theta("area_stretch", 1.5))
    assert jac.indices is other.indices and jac.data is not other.data
    with pytest.raises(ValueError):
        jac.indices[0] = 1
    dense = jac.toarray()
    np.testing.assert_allclose(jac @ np.ones(jac.shape[1]), dense @ np.ones(jac.shape[1]), rtol=1e-13, atol=1e-10)
    copy = jac.copy()
    copy.indices[0] = copy.indices[0]  # a copy owns writable arrays
