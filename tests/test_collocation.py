"""The collocation BVP against exact solutions, limits and its own refinement."""
import numpy as np
import pytest
import xarray as xr

import shells
from shells.geometry import ReferenceSector


def exact_gibbs_pressure(alpha, rho, area_stretch):
    """Spherical sector: R from A(R) = lambda_A A0 (independent of shells.guess), DeltaP_hat = sigma/R."""
    from scipy.optimize import brentq

    a0 = ReferenceSector(rho).area
    area = lambda radius: 2 * np.pi * radius ** 2 * (1 + np.sqrt(1 - (rho / radius) ** 2))
    radius = brentq(lambda x: area(x) - area_stretch * a0, rho, 100.0, xtol=1e-15, rtol=1e-15)
    return (1 + alpha * np.log(area_stretch)) / radius


@pytest.mark.parametrize("rho", [0.1, 0.5, 0.9])
@pytest.mark.parametrize("area_stretch", [0.8, 1.3, 2.0, 4.0])
def test_gibbs_is_an_exact_spherical_sector(rho, area_stretch):
    scene = shells.Scene(shells.Gibbs(alpha=0.7), capillary_ratio=rho)
    sol = shells.solve(scene, area_stretch=area_stretch)
    exact = exact_gibbs_pressure(0.7, rho, area_stretch)
    assert abs(sol.pressure - exact) <= 1e-10 * abs(exact)
    radius = (1 + 0.7 * np.log(area_stretch)) / exact
    # every profile point lies on the sphere of that radius centred on the axis, to the stage
    # order d + 1 of the collocation polynomials (lower than the order 2d of the pressure)
    def sphere_deviation(solution):
        prof = solution.profile
        return float(np.max(np.abs(np.hypot(prof.r, prof.z - radius) - radius)))

    default = shells.DEFAULT_DISCRETISATION
    finer = shells.solve(scene, area_stretch=area_stretch, discretisation=shells.Discretisation(2 * default.intervals, default.degree))
    assert sphere_deviation(sol) < 1e-6
    assert sphere_deviation(finer) < sphere_deviation(sol) / 10


LAWS = [
    shells.NeoHooke(alpha=3.0),
    shells.CompressibleNeoHooke(alpha=3.0, shear_to_lame=0.4),
    shells.Hooke(alpha=3.0),
    shells.NonlinearHooke(alpha=3.0, poisson=0.3),
    shells.Gibbs(alpha=3.0),
]


@pytest.mark.parametrize("law", LAWS, ids=lambda l: l.name)
@pytest.mark.parametrize("rho", [0.1, 0.5, 0.9])
def test_reference_state_is_the_reference_sphere(law, rho):
    sol = shells.solve(shells.Scene(law, rho), area_stretch=1.0)
    assert abs(sol.pressure - 1.0) <= 1e-12
    prof = sol.profile
    assert np.max(np.abs(prof.lambda_s - 1.0)) <= 1e-12
    assert np.max(np.abs(prof.lambda_phi - 1.0)) <= 1e-12
    assert abs(sol.volume_stretch - 1.0) <= 1e-12


def test_small_capillary_approaches_the_sphere():
    law = shells.NeoHooke(alpha=1.0)
    area_stretch = 2.0
    sphere = law.sphere_tension_from_area(area_stretch) / np.sqrt(area_stretch)
    gaps = []
    for rho in [0.04, 0.02, 0.01]:
        sol = shells.solve(shells.Scene(law, rho), area_stretch=area_stretch, discretisation=shells.Discretisation(28))
        gaps.append(abs(sol.pressure - sphere) / sphere)
    gaps = np.array(gaps)
    assert gaps[-1] < 1e-3
    assert np.all(np.diff(gaps) < 0)
    # the geometric correction makes the gap shrink like rho^2 (up to the anisotropy correction)
    orders = np.log2(gaps[:-1] / gaps[1:])
    assert np.all((orders > 1.6) & (orders < 2.4)), orders


@pytest.mark.parametrize("kind,degree", [("legendre", 2), ("legendre", 3), ("radau", 2), ("radau", 3)])
def test_mesh_refinement_shows_the_order_of_the_scheme(kind, degree):
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), capillary_ratio=0.5)
    reference = shells.solve(scene, area_stretch=1.5, discretisation=shells.Discretisation(96, 4)).pressure
    errors = []
    for n in (8, 16, 32):
        sol = shells.solve(scene, area_stretch=1.5, discretisation=shells.Discretisation(n, degree, kind))
        errors.append(abs(sol.pressure - reference))
    observed = np.log2(errors[-2] / errors[-1])
    expected = 2 * degree if kind == "legendre" else 2 * degree - 1
    assert abs(observed - expected) < 0.6, (errors, observed, expected)


@pytest.mark.parametrize(
    "alpha,rho,area_stretch,intervals",
    [(1.0, 0.5, 1.5, 6), (10.0, 0.5, 2.0, 8), (10.0, 0.1, 3.0, 10), (0.1, 0.9, 0.8, 6), (10.0, 0.9, 4.0, 8)],
)
def test_error_estimate_is_within_a_factor_ten_of_the_true_error(alpha, rho, area_stretch, intervals):
    scene = shells.Scene(shells.NeoHooke(alpha=alpha), capillary_ratio=rho)
    sol = shells.solve(scene, area_stretch=area_stretch, discretisation=shells.Discretisation(intervals, 3))
    reference = shells.solve(scene, area_stretch=area_stretch, discretisation=shells.Discretisation(64, 5)).pressure
    true_error = abs(sol.pressure - reference)
    assert true_error > 1e-12  # the coarse solve is visibly inexact, so the test means something
    ratio = sol.error_estimate / true_error
    assert 0.1 <= ratio <= 10.0, ratio


def test_volume_and_pressure_control_find_the_area_controlled_equilibrium():
    scene = shells.Scene(shells.NeoHooke(alpha=10.0), capillary_ratio=0.5)
    by_area = shells.solve(scene, area_stretch=2.0)
    by_volume = shells.solve(scene, volume_stretch=by_area.volume_stretch)
    assert abs(by_volume.area_stretch - 2.0) < 1e-10
    assert abs(by_volume.pressure - by_area.pressure) < 1e-10
    with pytest.warns(UserWarning, match="equilibria at DeltaP_hat"):
        by_pressure = shells.solve(scene, pressure=by_area.pressure)
    candidates = [by_pressure] + by_pressure.alternatives
    assert min(abs(s.area_stretch - 2.0) for s in candidates) < 1e-9
    assert len(candidates) == 2  # below the pressure maximum: one on each side of it


def test_profile_dataset_is_complete_and_round_trips(tmp_path):
    scene = shells.Scene(shells.NeoHooke(alpha=10.0), capillary_ratio=0.5)
    sol = shells.solve(scene, area_stretch=2.0)
    prof = sol.profile
    for name in ("r", "z", "psi", "lambda_s", "lambda_phi", "sigma_s", "sigma_phi"):
        assert name in prof and prof[name].dims == ("s0",)
    assert abs(float(prof.r[-1]) - 0.5) < 1e-12
    assert abs(float(prof.lambda_phi[-1]) - 1.0) < 1e-12
    assert abs(float(prof.lambda_s[0] - prof.lambda_phi[0])) < 1e-12  # isotropic apex
    assert abs(float(prof.sigma_s[0]) - sol.apex_stress) < 1e-14
    # meridional stretch rises at the rim on inflation (the capillary acts as a rigid inclusion)
    assert float(prof.lambda_s[-1]) > float(prof.lambda_s[0])
    # the constitutive law holds pointwise
    sigma_s, sigma_phi = scene.model.stresses(prof.lambda_s.values, prof.lambda_phi.values)
    assert np.max(np.abs(sigma_s - prof.sigma_s.values)) < 1e-9
    path = tmp_path / "profile.nc"
    prof.to_netcdf(path)
    back = xr.open_dataset(path)
    xr.testing.assert_allclose(back, prof)
    back.close()


def test_first_integral_of_axial_force_balance_holds():
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), capillary_ratio=0.5)
    coarse = shells.solve(scene, area_stretch=2.5, discretisation=shells.Discretisation(8))
    fine = shells.solve(scene, area_stretch=2.5, discretisation=shells.Discretisation(32))
    assert fine.first_integral_error < 1e-7
    assert fine.first_integral_error < coarse.first_integral_error / 20  # stage order d + 1 = 5


def test_compressible_skin_tends_to_the_incompressible_one():
    gaps = []
    ref = shells.solve(shells.Scene(shells.NeoHooke(alpha=2.0), 0.5), area_stretch=2.0).pressure
    for g in (0.1, 0.01, 0.001):
        sol = shells.solve(shells.Scene(shells.CompressibleNeoHooke(alpha=2.0, shear_to_lame=g), 0.5), area_stretch=2.0)
        gaps.append(abs(sol.pressure - ref))
    assert gaps[0] > 1e-4  # compressibility matters at G/Lambda = 0.1
    assert gaps[1] < gaps[0] / 5 and gaps[2] < gaps[1] / 5


@pytest.mark.parametrize(
    "kwargs,match",
    [
        (dict(alpha=0.0), "alpha"),
        (dict(alpha=-1.0), "alpha"),
        (dict(alpha=float("nan")), "alpha"),
    ],
)
def test_bad_law_parameters_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        shells.NeoHooke(**kwargs)


@pytest.mark.parametrize("rho", [0.0, 1.0, -0.2, 1.5, float("nan")])
def test_bad_capillary_ratio_raises(rho):
    with pytest.raises(ValueError, match="capillary_ratio"):
        shells.Scene(shells.NeoHooke(alpha=1.0), capillary_ratio=rho)


def test_bad_controls_raise():
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), capillary_ratio=0.5)
    with pytest.raises(ValueError, match="area_stretch must be > 0"):
        shells.solve(scene, area_stretch=-1.0)
    with pytest.raises(ValueError, match="flat-disc"):
        shells.solve(scene, area_stretch=0.05)
    with pytest.raises(ValueError, match="exactly one"):
        shells.solve(scene, area_stretch=1.2, pressure=1.0)
    with pytest.raises(ValueError, match="exactly one"):
        shells.solve(scene)


def test_non_convergence_raises_a_named_error():
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), capillary_ratio=0.5)
    with pytest.raises(shells.ConvergenceError, match="area_stretch = 3"):
        shells.solve(scene, area_stretch=3.0, max_iter=1, continue_from_reference=False)
    sol = shells.solve(scene, area_stretch=3.0, max_iter=1, raise_on_failure=False, continue_from_reference=False)
    assert not sol.converged and "iterations" in sol.message
    # by default the state is reached by continuation from the reference state instead
    assert shells.solve(scene, area_stretch=3.0, max_iter=1).converged


def test_stretch_beyond_the_critical_stretch_is_refused_clearly():
    scene = shells.Scene(shells.NeoHooke(alpha=10.0), capillary_ratio=0.5)
    with pytest.raises(shells.ConvergenceError, match="critical stretch"):
        shells.solve(scene, area_stretch=0.9)


def test_pressure_above_the_maximum_has_no_solution():
    scene = shells.Scene(shells.NeoHooke(alpha=1.0), capillary_ratio=0.5)
    with pytest.raises(shells.ConvergenceError, match="maximum pressure"):
        shells.solve(scene, pressure=50.0)


@pytest.mark.parametrize("law", [shells.NeoHooke(alpha=1.0), shells.CompressibleNeoHooke(alpha=2.0, shear_to_lame=0.3),
                                 shells.NonlinearHooke(alpha=1.0, poisson=0.4)], ids=lambda law: law.name)
def test_consistent_algebraic_unknowns_are_restored_from_the_states(law):
    """shells.algebraic.consistent_algebraic re-solves lambda_s (and the auxiliaries) from the states:
    a solution's algebraic unknowns, perturbed, come back; its states and globals are untouched."""
    from shells.algebraic import consistent_algebraic

    sol = shells.solve(shells.Scene(law, 0.5), area_stretch=1.6)
    disc, w = sol.discretised, sol.w
    lay = disc.bvp.layout
    z, end = lay.states(w)
    y = lay.algebraic(w)
    rng = np.random.default_rng(3)
    perturbed = lay.pack(z, y * (1.0 + 1e-2 * rng.standard_normal(y.shape)), end, lay.globals(w))
    restored = consistent_algebraic(disc, perturbed)
    np.testing.assert_allclose(lay.algebraic(restored), y, rtol=1e-10, atol=1e-12)
    np.testing.assert_array_equal(lay.states(restored)[0], z)
    np.testing.assert_array_equal(lay.globals(restored), lay.globals(w))
    residual = disc.residual_and_outputs(restored, sol.theta)[0]
    assert np.max(np.abs(residual)) < 1e-9 < np.max(np.abs(disc.residual_and_outputs(perturbed, sol.theta)[0]))


def test_consistent_algebraic_leaves_a_global_law_alone():
    from shells.algebraic import consistent_algebraic

    sol = shells.solve(shells.Scene(shells.Gibbs(alpha=1.0), 0.5), area_stretch=1.6)
    assert consistent_algebraic(sol.discretised, sol.w) is sol.w
