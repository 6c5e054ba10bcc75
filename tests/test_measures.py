"""The anisotropy-zone measures (analysis.measures, shells.measures; paper Sec. 4.2).

- s0* and a' from the shape equations at the rim against a meridian integrated independently
  from the same rim state, and the exponential misfit on an exact exponential;
- isotropic states (Gibbs, lambda_A = 1) give zero anisotropy to round-off;
- s0*, lambda_s^cap and the contour means converge at the order of the scheme;
- the measures agree with the independent shooting solver (tests/reference_shooting.py);
- the same variables, with units, along ``point`` in traced branch datasets.
"""
from __future__ import annotations

import math

import numpy as np
import pytest
from reference_shooting import shoot_equilibrium
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

import analysis
import shells
from analysis.anisotropy import MEASURES, exponential_misfit
from shells.measures import rim_anisotropy

LOCAL_LAWS = [shells.NeoHooke(alpha=10.0), shells.CompressibleNeoHooke(alpha=2.0, shear_to_lame=0.3),
              shells.Hooke(alpha=1.0), shells.NonlinearHooke(alpha=1.0, poisson=0.4)]


# --- the rim formulas on hand-made states --------------------------------------------------------

def _meridian_from_the_rim(law, rho, lambda_s_rim, psi_rim, dp, span):
    """Integrate the shape equations (in s0) backwards from a hand-made rim state; a(s0) on [L0 - span, L0].

    Independent of shells.measures: lambda_s is found by root finding on the law at every step.
    """
    length = math.pi - math.asin(rho)
    sigma_rim = float(law.stresses(lambda_s_rim, 1.0)[0])

    def stretch(sigma, lp):
        return brentq(lambda ls: float(law.stresses(ls, lp)[0]) - sigma, 0.2, 20.0, xtol=1e-15, rtol=1e-15)

    def rhs(s0, y):
        r, psi, sigma = y
        lp = r / math.sin(s0)
        ls = stretch(sigma, lp)
        sigma_phi = float(law.stresses(ls, lp)[1])
        return [ls * math.cos(psi), ls * (dp - sigma_phi * math.sin(psi) / r) / sigma, ls * math.cos(psi) * (sigma_phi - sigma) / r]

    sol = solve_ivp(rhs, (length, length - span), [rho, psi_rim, sigma_rim], method="DOP853", rtol=1e-13, atol=1e-14, dense_output=True)
    assert sol.success

    def anisotropy(s0):
        r, _, sigma = sol.sol(s0)
        lp = r / np.sin(s0)
        return np.array([stretch(s, l) for s, l in zip(sigma, lp)]) / lp - 1.0

    return length, sigma_rim, anisotropy


@pytest.mark.parametrize("law", LOCAL_LAWS[:2], ids=lambda law: law.name)
@pytest.mark.parametrize("lambda_s_rim", (1.6, 0.93), ids=("inflated", "deflated"))
def test_rim_slope_from_the_shape_equations_matches_an_integrated_meridian(law, lambda_s_rim):
    rho, psi_rim, dp = 0.4, 2.9 + 0.3 * (lambda_s_rim > 1), 2.5
    length, sigma_rim, anisotropy = _meridian_from_the_rim(law, rho, lambda_s_rim, psi_rim, dp, span=0.05)
    rim = rim_anisotropy(law, np.array([sigma_rim]), 1.0, psi_rim, rho, length, guess=np.array([1.0]))
    assert float(rim["lambda_s"][0]) == pytest.approx(lambda_s_rim, rel=1e-14)
    # the logarithmic derivative of the integrated a at the rim: derivative of the interpolating polynomial
    h = 0.0025 * (1.0 - np.cos(np.linspace(0.0, np.pi, 11)))  # Chebyshev points of [L0 - 0.005, L0]
    slope = np.polynomial.Polynomial.fit(-h, anisotropy(length - h), 10).deriv()(0.0)
    assert float(rim["anisotropy_slope"][0]) == pytest.approx(slope, rel=1e-8)
    s0_star = float(rim["anisotropy"][0] / rim["anisotropy_slope"][0])
    assert s0_star == pytest.approx((lambda_s_rim - 1.0) / slope, rel=1e-8)


def test_exponential_misfit_of_an_exact_exponential_is_zero_and_of_another_decay_is_not():
    length, decay = 2.5, 0.07
    s0 = length - 2 * decay * np.linspace(0, 1, 13)
    exact = 0.8 * np.exp(-(length - s0) / decay)
    assert exponential_misfit(s0, exact, length, decay, 0.8) <= 1e-15
    assert exponential_misfit(s0, -exact, length, decay, -0.8) <= 1e-15  # deflation: a < 0
    gaussian = 0.8 * np.exp(-((length - s0) / decay) - 3 * ((length - s0) / decay) ** 2)
    assert exponential_misfit(s0, gaussian, length, decay, 0.8) > 0.1
    assert math.isnan(exponential_misfit(s0, exact, length, -decay, 0.8))


def test_decay_length_of_an_exact_exponential_profile_to_1e_6():
    # the profile function (for profiles of other origin) on a hand-made exact exponential near the rim
    length, decay = 2.0, 0.05
    s0 = length * (1.0 - (1.0 - np.linspace(0, 1, 201)) ** 2)
    lambda_phi = 1.0 + 0.3 * np.cos(0.5 * np.pi * s0 / length)
    a = np.where(s0 > length - 10 * decay, 0.6 * np.exp(-(length - s0) / decay), 0.0)
    assert analysis.decay_length(lambda_phi * (1 + a), lambda_phi, s0) == pytest.approx(decay, rel=1e-6)


# --- isotropic states ---------------------------------------------------------------------------

ANISOTROPY = ("anisotropy_mean", "anisotropy_rim_slope")


@pytest.mark.parametrize("rho", (0.2, 0.8))
@pytest.mark.parametrize("area", (0.8, 1.0, 2.0, 4.0))
def test_gibbs_has_no_anisotropy(rho, area):
    m = analysis.measures(shells.solve(shells.Scene(shells.Gibbs(alpha=1.0), rho), area_stretch=area))
    assert float(m.anisotropy_mean) == 0.0 and float(m.anisotropy_rim_slope) == 0.0
    assert float(m.lambda_s_cap) == 1.0  # isotropic, lambda_phi = 1 at the rim
    assert float(m.lambda_s_std) == pytest.approx(float(m.lambda_phi_std), abs=1e-15)  # isotropic gauge
    for name in ("s0_star", "Q", "Q_estimate", "exponential_misfit"):  # no anisotropy zone
        assert np.isnan(float(m[name]))


@pytest.mark.parametrize("law", LOCAL_LAWS, ids=lambda law: law.name)
def test_reference_state_has_no_anisotropy_and_s0_star_is_its_limit(law):
    scene = shells.Scene(law, 0.5)
    m = analysis.measures(shells.solve(scene, area_stretch=1.0))
    for name in ("anisotropy_mean", "anisotropy_rim_slope", "lambda_s_std", "lambda_phi_std"):
        assert abs(float(m[name])) <= 1e-12, name  # round-off of the discrete reference state (~1e-14)
    assert abs(float(m.lambda_s_cap) - 1.0) <= 1e-12
    # s0* at lambda_A = 1 is the limit lambda_A -> 1 (a/a' of the linearised problem)
    side = [float(analysis.measures(shells.solve(scene, area_stretch=1.0 + h)).s0_star) for h in (1e-5, -1e-5)]
    assert float(m.s0_star) == pytest.approx(0.5 * sum(side), rel=1e-8)  # the mean of both sides is O(h^2) off
    assert 0 < float(m.s0_star) < 0.25


# --- convergence and accuracy --------------------------------------------------------------------

def _values(law, rho, area, intervals, degree):
    sol = shells.solve(shells.Scene(law, rho), area_stretch=area,
                       discretisation=shells.Discretisation(intervals, degree, mesh="uniform"))
    return analysis.measures(sol)


@pytest.mark.parametrize("degree", (2, 3))
def test_measures_converge_at_the_order_of_the_scheme(degree):
    law, rho, area = shells.NeoHooke(alpha=1.0), 0.6, 2.0
    exact = _values(law, rho, area, 64, 6)
    names = ("s0_star", "lambda_s_cap", "anisotropy_mean", "lambda_s_std", "Q")
    errors = {n: [] for n in names}
    for intervals in (8, 16, 32):
        m = _values(law, rho, area, intervals, degree)
        for n in names:
            errors[n].append(abs(float(m[n]) - float(exact[n])))
    order = 2 * degree  # Gauss-Legendre: node values and quadrature
    for n in names:
        observed = math.log2(errors[n][1] / errors[n][2])
        assert order - 0.6 <= observed <= order + 1.0, (n, errors[n], observed)


def _shooting_measures(law, rho, area):
    """The measures from the shooting solution (dense output, composite Gauss-Legendre, polynomial fit at the rim)."""
    ref = shoot_equilibrium(law, rho, area)
    assert ref.converged, ref.message
    length = math.pi - math.asin(rho)
    x, wq = np.polynomial.legendre.leggauss(20)
    nodes = length * (1.0 - (1.0 - np.linspace(0.0, 1.0, 81)) ** 3)  # graded towards the rim
    a, b = nodes[:-1, None], nodes[1:, None]
    s0 = (0.5 * (b - a) * (x + 1) + a).ravel()
    weights = (0.5 * (b - a) * wq).ravel() / length
    prof = ref.profile(s0)
    ls, lp = prof["lambda_s"], prof["lambda_phi"]
    mean = lambda f: float(weights @ f)
    cap = ref.rim_lambda_s
    # a at the rim, then its slope from the interpolating polynomial over [L0 - s0*/2, L0]
    guess = float(analysis.decay_length(*(ref.profile(np.linspace(length - 0.01, length, 5))[k] for k in ("lambda_s", "lambda_phi")),
                                        np.linspace(length - 0.01, length, 5)))
    h = 0.5 * guess * (1 - np.cos(np.linspace(0, np.pi, 40))) / 2
    near = ref.profile(length - h)
    slope = np.polynomial.Chebyshev.fit(-h, near["lambda_s"] / near["lambda_phi"] - 1.0, 12).deriv()(0.0)
    contour = mean(ls) * length
    s0_star = (cap - 1.0) / slope
    return {
        "lambda_s_cap": cap, "s0_star": s0_star, "anisotropy_rim_slope": slope,
        "anisotropy_mean": mean(ls / lp - 1.0),
        "lambda_s_std": math.sqrt(mean((ls - mean(ls)) ** 2)), "lambda_phi_std": math.sqrt(mean((lp - mean(lp)) ** 2)),
        "contour_length": contour, "Q": s0_star * cap / contour, "Q_estimate": s0_star * cap / (math.pi * math.sqrt(area)),
    }


@pytest.mark.slow
@pytest.mark.parametrize("law,rho,area", [(shells.NeoHooke(alpha=10.0), 0.1, 2.0), (shells.NeoHooke(alpha=1.0), 0.5, 1.05),
                                          (shells.NeoHooke(alpha=10.0), 0.9, 4.0),
                                          (shells.CompressibleNeoHooke(alpha=2.0, shear_to_lame=0.3), 0.3, 3.0)],
                         ids=("nh10-0.1-2", "nh1-0.5-1.05", "nh10-0.9-4", "cnh2-0.3-3"))
def test_measures_agree_with_the_shooting_solver(law, rho, area):
    reference = _shooting_measures(law, rho, area)
    m = analysis.measures(shells.solve(shells.Scene(law, rho), area_stretch=area, discretisation=shells.Discretisation(48)))
    for name, value in reference.items():
        got, estimate = float(m[name]), float(m[f"{name}_error"])
        assert abs(got - value) <= 1e-7 * abs(value), (name, got, value)
        assert estimate <= 1e-7 * abs(value), name  # and the estimate says so


def test_error_estimates_bound_the_error_of_a_coarse_solution():
    law, rho, area = shells.NeoHooke(alpha=10.0), 0.5, 3.0
    fine = analysis.measures(shells.solve(shells.Scene(law, rho), area_stretch=area, discretisation=shells.Discretisation(96)))
    coarse = analysis.measures(shells.solve(shells.Scene(law, rho), area_stretch=area, discretisation=shells.Discretisation(10)))
    for name in ("lambda_s_cap", "s0_star", "anisotropy_mean", "lambda_s_std", "lambda_phi_std", "contour_length", "Q", "Q_estimate"):
        error, estimate = abs(float(coarse[name]) - float(fine[name])), float(coarse[f"{name}_error"])
        assert 0.3 * estimate <= error <= 3.0 * estimate or error < 1e-12, (name, error, estimate)


def test_measures_dataset_has_long_names_units_and_errors():
    sol = shells.solve(shells.Scene(shells.NeoHooke(alpha=10.0), 0.5), area_stretch=2.0)
    m = analysis.measures(sol)
    for name, (long_name, units) in MEASURES.items():
        assert m[name].attrs == {"long_name": long_name, "units": units} and m[name].ndim == 0
        assert m[f"{name}_error"].attrs["units"] == units and np.isfinite(float(m[f"{name}_error"]))
    assert m.s0_star.attrs["units"] == "R0" and m.anisotropy_rim_slope.attrs["units"] == "1/R0"
    assert float(m.pressure) == sol.pressure and float(m.error_estimate) == sol.error_estimate
    assert float(m.Q) == pytest.approx(float(m.s0_star * m.lambda_s_cap / m.contour_length), rel=1e-15)
    assert float(m.Q_estimate) == pytest.approx(float(m.s0_star * m.lambda_s_cap) / (math.pi * math.sqrt(2.0)), rel=1e-15)
    assert float(m.contour_length) == sol.contour_length
    assert 0 < float(m.exponential_misfit) < 0.3  # a decays nearly exponentially near the rim


def test_branch_datasets_carry_the_measures_recorded_with_every_point():
    scene = shells.Scene(shells.NeoHooke(alpha=10.0), 0.5)
    ds = shells.trace(scene, stretch_max=2.0, stretch_values=(1.5,)).dataset
    for name, (long_name, units) in MEASURES.items():
        assert ds[name].dims == ("point",) and ds[name].attrs["units"] == units and ds[name].attrs["long_name"] == long_name
        assert ds[f"{name}_error"].dims == ("point",)
    finite = ds.area_stretch.values != 1.0
    assert np.all(np.isfinite(ds.s0_star.values)) and np.all(ds.s0_star.values > 0)
    assert np.all(ds.s0_star_error.values < 1e-6) and np.all(ds.lambda_s_cap_error.values[finite] < 1e-7)
    # lambda_s^cap is the rim value of the recorded profile; s0* at lambda_A = 1.5 is that of a solve there
    np.testing.assert_allclose(ds.lambda_s_cap.values, ds.lambda_s.values[:, -1], rtol=1e-12)
    i = list(ds.special.values).index("area_stretch=1.5")
    m = analysis.measures(shells.solve(scene, area_stretch=1.5, discretisation=shells.Discretisation(48)))
    for name in ("s0_star", "lambda_s_cap", "Q", "anisotropy_mean", "lambda_s_std"):
        assert float(ds[name][i]) == pytest.approx(float(m[name]), rel=1e-6), name
    reference = list(ds.special.values).index("reference")
    assert abs(float(ds.anisotropy_mean[reference])) < 1e-13 and np.isfinite(float(ds.s0_star[reference]))
