"""analysis: each function on inputs with known exact answers, and the layering rule.

No solver is called here: profiles, branches and sign sequences are made by hand, so every
expected value is computed independently of the code under test.
"""
from __future__ import annotations

import ast
import math
import pathlib
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

import analysis
from analysis import (
    anisotropy_dataset,
    anisotropy_parameter,
    critical_extrapolation,
    decay_length,
    mean_anisotropy,
    power_law_fit,
    pressure_volume_slope,
    rim_stretch,
    saturation,
    saturation_point,
    stability_flags,
    stretch_spread,
)

ROOT = pathlib.Path(__file__).resolve().parents[1]
LEAF_MODULES = ("anisotropy", "critical", "stability", "scalings", "maps")
STUDY_MODULES = ("paper", "equilibrium", "sweeps")
L0 = 1.3  # an undeformed contour length (units R0)


def rim_graded(n=41, length=L0):
    """s0 from the apex (0) to the rim (length), spacing shrinking towards the rim."""
    t = np.linspace(0.0, 1.0, n)
    return length * (1.0 - (1.0 - t) ** 2)


def profile(s0, anisotropy, length=L0):
    """(lambda_s, lambda_phi) with lambda_s/lambda_phi - 1 = anisotropy and a non-trivial lambda_phi (= 1 at the rim)."""
    lambda_phi = 1.0 + 0.4 * np.cos(0.5 * np.pi * s0 / length)
    return lambda_phi * (1.0 + anisotropy), lambda_phi


# --- s0*, the decay length --------------------------------------------------------------------

@pytest.mark.parametrize("sign", (1.0, -1.0), ids=("inflated", "deflated"))
@pytest.mark.parametrize("decay", (0.02, 0.07, 0.3))
def test_decay_length_of_an_exact_exponential_near_the_rim(decay, sign):
    s0 = rim_graded()
    near_rim = s0 > 0.8 * L0
    a = np.where(near_rim, sign * 0.8 * np.exp(-(L0 - s0) / decay), 0.05 * np.sin(s0))  # exponential only near the rim
    lambda_s, lambda_phi = profile(s0, a)
    assert decay_length(lambda_s, lambda_phi, s0) == pytest.approx(decay, rel=1e-9)


def test_decay_length_is_the_slope_at_the_rim_not_another_coefficient():
    # ln a = c + x/s0* + b x^2 (x = s0 - L0): the quadratic fit is exact; its slope at the rim is 1/s0*
    s0 = rim_graded()
    x = s0 - L0
    decay, curvature, log_rim = 0.05, 30.0, math.log(0.6)
    lambda_s, lambda_phi = profile(s0, np.exp(log_rim + x / decay + curvature * x**2))
    assert decay_length(lambda_s, lambda_phi, s0) == pytest.approx(decay, rel=1e-9)


def test_decay_length_is_nan_without_a_decaying_anisotropy():
    s0 = rim_graded()
    lambda_phi = 1.0 + 0.1 * s0
    assert np.isnan(decay_length(lambda_phi, lambda_phi, s0))  # isotropic: a = 0
    growing = 0.5 * np.exp(-s0 / 0.1)  # largest at the apex, not at the rim
    assert np.isnan(decay_length(*profile(s0, growing), s0))
    sign_change = (s0 - s0[-3]) * 10.0  # a changes sign among the last points
    assert np.isnan(decay_length(*profile(s0, sign_change), s0))


# --- mean anisotropy and spreads ----------------------------------------------------------------

def test_mean_anisotropy_of_a_linear_anisotropy_is_exact_on_any_grid():
    s0 = rim_graded()
    lambda_s, lambda_phi = profile(s0, 0.3 * s0 / L0)
    assert mean_anisotropy(lambda_s, lambda_phi, s0) == pytest.approx(0.15, abs=1e-14)


def test_mean_anisotropy_is_the_trapezoid_mean():
    # a = (s0/L0)^2 on a uniform grid: the trapezoid mean is 1/3 + h^2/6 exactly (h = spacing / L0)
    n = 51
    s0 = np.linspace(0.0, L0, n)
    h = 1.0 / (n - 1)
    lambda_s, lambda_phi = profile(s0, (s0 / L0) ** 2)
    assert mean_anisotropy(lambda_s, lambda_phi, s0) == pytest.approx(1 / 3 + h**2 / 6, abs=1e-14)


def test_stretch_spread_of_a_linear_stretch():
    # lambda = 1 + c s0/L0: mean 1 + c/2 (exact), trapezoid variance c^2 (1/12 + h^2/6) on a uniform grid
    n, c = 41, 0.8
    s0 = np.linspace(0.0, L0, n)
    h = 1.0 / (n - 1)
    assert stretch_spread(1.0 + c * s0 / L0, s0) == pytest.approx(c * math.sqrt(1 / 12 + h**2 / 6), rel=1e-13)
    assert stretch_spread(1.0 + c * s0 / L0, s0) != pytest.approx(c / math.sqrt(12), rel=1e-6)  # the grid error is kept


def test_isotropic_and_uniform_profiles_have_zero_anisotropy_measures():
    s0 = rim_graded()
    lambda_iso = 1.0 + 0.7 * (s0 / L0) ** 3  # isotropic but not uniform (lambda_s = lambda_phi)
    assert abs(mean_anisotropy(lambda_iso, lambda_iso, s0)) <= 1e-15
    uniform = np.full_like(s0, 1.7)  # a Gibbs-like uniform stretch
    assert abs(mean_anisotropy(uniform, uniform, s0)) <= 1e-15
    assert stretch_spread(uniform, s0) <= 1e-15
    assert stretch_spread(lambda_iso, s0) > 0.1


# --- lambda_s^cap and Q -----------------------------------------------------------------------

def test_rim_stretch_is_read_at_the_capillary_not_at_the_apex():
    s0 = rim_graded()
    lambda_s = 1.2 + 1.3 * (s0 / L0) ** 4  # 1.2 at the apex, 2.5 at the rim
    assert rim_stretch(lambda_s) == pytest.approx(2.5, abs=1e-15)
    stacked = np.array([lambda_s, 2 * lambda_s])  # profiles of two points
    np.testing.assert_allclose(rim_stretch(stacked), [2.5, 5.0], atol=1e-15)


def test_Q_is_its_definition():
    # Q = s*/L with s* = s0* lambda_s^cap (ds/ds0 = lambda_s at the rim) and L = pi R0 sqrt(lambda_A), R0 = 1
    decay, cap, area = 0.07, 2.5, 3.0
    deformed_zone = decay * cap
    contour = math.pi * 1.0 * math.sqrt(area)
    assert anisotropy_parameter(decay, cap, area) == pytest.approx(deformed_zone / contour, rel=1e-14)
    assert anisotropy_parameter(decay, cap, area) == pytest.approx(0.032161, abs=1e-6)  # 0.175 / 5.4414


def _branch(areas, decays, caps, s0, alpha=10.0, rho=0.5):
    """A branch dataset by hand: anisotropy exponential at the rim, lambda_s^cap = caps (lambda_phi = 1 at the rim)."""
    lambda_s, lambda_phi = [], []
    for decay, cap in zip(decays, caps):
        a = (cap - 1.0) * np.exp(-(L0 - s0) / decay)
        ls, lp = profile(s0, a)
        lambda_s.append(ls)
        lambda_phi.append(lp)
    return xr.Dataset(
        {"lambda_s": (("point", "s0"), np.array(lambda_s)), "lambda_phi": (("point", "s0"), np.array(lambda_phi)),
         "pressure": ("point", 1.0 / np.asarray(areas))},
        coords={"area_stretch": ("point", np.asarray(areas, dtype=float)), "s0": ("s0", s0)},
        attrs={"model": "neo-hooke", "alpha": alpha, "capillary_ratio": rho, "critical_area_stretch": 0.4},
    )


def test_anisotropy_dataset_of_a_hand_made_branch():
    s0 = rim_graded()
    areas, decays, caps = [1.5, 3.0, 10.0], [0.04, 0.06, 0.09], [1.4, 2.0, 2.3]
    an = anisotropy_dataset(_branch(areas, decays, caps, s0))
    np.testing.assert_allclose(an.decay_length, decays, rtol=1e-9)
    np.testing.assert_allclose(an.rim_lambda_s, caps, rtol=1e-15)
    expected_q = [d * c / (math.pi * math.sqrt(a)) for a, d, c in zip(areas, decays, caps)]
    np.testing.assert_allclose(an.Q, expected_q, rtol=1e-9)
    np.testing.assert_allclose(an.area_stretch, areas)
    assert an.attrs["alpha"] == 10.0 and an.attrs["capillary_ratio"] == 0.5


# --- the critical-stretch extrapolation --------------------------------------------------------

def test_critical_extrapolation_is_exact_on_a_quadratic():
    quadratic = lambda p: 0.3 + 2.0 * p - 40.0 * p**2
    pressures = np.array([0.05, 0.01, 0.02, 0.004])  # any order; only the three lowest are used
    areas = quadratic(pressures)
    areas[0] += 0.1  # off the quadratic: must be ignored
    errors = np.array([1e-9, 2e-9, 5e-9, 1e-9])
    value, error = critical_extrapolation(pressures, areas, errors)
    assert value == pytest.approx(0.3, abs=1e-13)
    slope = (quadratic(0.01) - quadratic(0.004)) / (0.01 - 0.004)
    linear = quadratic(0.004) - 0.004 * slope  # the line through the two lowest pressures, at 0
    assert abs(linear - 0.3) > 1e-4  # so a linear extrapolation would be wrong here
    assert error == pytest.approx(abs(0.3 - linear) + 5e-9, rel=1e-9)


def test_critical_extrapolation_from_two_points_is_linear():
    value, error = critical_extrapolation([0.02, 0.01], [0.52, 0.51], [1e-9, 3e-9])
    assert value == pytest.approx(0.50, abs=1e-14)
    assert error == pytest.approx(abs(0.51 - 0.50) + 3e-9, rel=1e-9)
    assert all(np.isnan(critical_extrapolation([0.01], [0.5], [0.0])))


# --- stability --------------------------------------------------------------------------------

def test_stability_flags_on_a_sign_sequence_with_a_volume_unstable_stretch():
    # reference at index 2; the determinant changes sign at two volume folds (points 3, 4 unstable)
    sign = np.array([1, 1, 1, -1, -1, 1, 1])
    dp_ds = np.array([1.0, 2.0, 1.0, 1.0, -1.0, -1.0, 0.0])
    dv_ds = np.array([1.0, 1.0, 0.0, 1.0, 1.0, 1.0, 0.0])
    volume, pressure = stability_flags(sign, dp_ds, dv_ds, 2)
    np.testing.assert_array_equal(volume, [True, True, True, False, False, True, True])
    # point 3 rises (dP/dV > 0) but is volume-unstable; point 2 has dV/ds = 0 (slope +inf); point 6 nan
    np.testing.assert_array_equal(pressure, [True, True, True, False, False, False, False])
    # stability is relative to the reference's sign, not to a fixed sign
    flipped = stability_flags(-sign, dp_ds, dv_ds, 2)
    np.testing.assert_array_equal(flipped.volume_control, volume)
    np.testing.assert_array_equal(flipped.pressure_control, pressure)
    # a reference on the other side of the folds makes the others unstable
    np.testing.assert_array_equal(stability_flags(sign, dp_ds, dv_ds, 3).volume_control, [False] * 3 + [True] * 2 + [False] * 2)


def test_pressure_control_needs_the_pressure_to_rise_with_the_volume():
    sign = np.ones(4)
    dp_ds = np.array([1.0, -1.0, 1.0, -1.0])
    dv_ds = np.array([1.0, 1.0, -1.0, -1.0])  # along the branch V may go either way: only the ratio counts
    np.testing.assert_array_equal(stability_flags(sign, dp_ds, dv_ds, 0).pressure_control, [True, False, False, True])
    np.testing.assert_array_equal(pressure_volume_slope(dp_ds, dv_ds), [1.0, -1.0, -1.0, 1.0])


# --- saturation of lambda_s^cap ----------------------------------------------------------------

def _rise_and_fall(top, area):
    """lambda_s^cap rising linearly from 1 (lambda_A = 1) to ``top`` (lambda_A = 5), then falling by 10 % of the rise."""
    rise = 1.0 + (top - 1.0) * (area - 1.0) / 4.0
    fall = top - 0.1 * (top - 1.0) * (area - 5.0) / 5.0
    return np.where(area <= 5.0, rise, fall)


def test_saturation_point_of_a_curve_with_a_maximum():
    area = np.linspace(1.0, 10.0, 91)
    cap = _rise_and_fall(2.0, area)
    point = saturation_point(area, cap)
    assert point.value == pytest.approx(2.0, abs=1e-14)
    assert point.area_stretch == pytest.approx(5.0, abs=1e-14)
    assert point.dagger == pytest.approx(1.0 + 4.0 * (0.95 * 2.0 - 1.0), abs=1e-12)  # 4.6 on the rising line
    assert point.kind == "maximum"
    assert saturation_point(area, cap, fraction=0.5).dagger == pytest.approx(1.0, abs=1e-12)  # 0.5 * 2 = 1 at lambda_A = 1


def test_saturation_point_of_a_curve_still_rising_and_with_gaps():
    area = np.linspace(1.0, 4.0, 31)
    cap = 1.0 + 0.2 * (area - 1.0)
    cap[7] = np.nan  # a failed point is ignored
    point = saturation_point(area, cap)
    assert point.kind == "rising" and point.value == pytest.approx(1.6) and point.area_stretch == 4.0
    assert point.dagger == pytest.approx(1.0 + (0.95 * 1.6 - 1.0) / 0.2, abs=1e-12)


def test_power_law_fit_recovers_an_exact_power_law():
    rho = np.array([0.05, 0.1, 0.2, 0.5, 0.9])
    prefactor, exponent = power_law_fit(rho, 1.47 * rho ** (-1 / 3))
    assert prefactor == pytest.approx(1.47, rel=1e-12) and exponent == pytest.approx(-1 / 3, rel=1e-12)


def test_saturation_across_branches():
    area = np.linspace(1.0, 10.0, 91)
    rhos = (0.1, 0.5, 0.9)
    datasets = []
    for alpha in (2.0, 10.0):
        for rho in rhos:
            if alpha == 2.0 and rho == 0.9:
                continue  # a branch not given: nan
            top = 1.47 * rho ** (-1 / 3) * (1.001 if alpha == 2.0 else 1.0)
            datasets.append(xr.Dataset({"rim_lambda_s": ("point", _rise_and_fall(top, area))},
                                       coords={"area_stretch": ("point", area)}, attrs={"alpha": alpha, "capillary_ratio": rho}))
    sat = saturation(datasets)
    assert sat.lambda_s_cap_saturation.dims == ("alpha", "capillary_ratio")
    np.testing.assert_allclose(sat.lambda_s_cap_saturation.sel(alpha=10.0), 1.47 * np.array(rhos) ** (-1 / 3), rtol=1e-14)
    assert np.isnan(float(sat.lambda_s_cap_saturation.sel(alpha=2.0, capillary_ratio=0.9)))
    assert str(sat.saturation_kind.sel(alpha=10.0, capillary_ratio=0.5).item()) == "maximum"
    np.testing.assert_allclose(sat.saturation_area_stretch.sel(alpha=10.0), 5.0)
    top = 1.47 * 0.5 ** (-1 / 3)
    assert float(sat.dagger_area_stretch.sel(alpha=10.0, capillary_ratio=0.5)) == pytest.approx(1 + 4 * (0.95 * top - 1) / (top - 1), abs=1e-12)
    assert float(sat.fit_prefactor.sel(alpha=10.0)) == pytest.approx(1.47, rel=1e-12)
    assert float(sat.fit_exponent.sel(alpha=10.0)) == pytest.approx(-1 / 3, rel=1e-12)
    assert float(sat.fit_prefactor.sel(alpha=2.0)) == pytest.approx(1.47 * 1.001, rel=1e-12)  # fitted over the two rho given
    np.testing.assert_allclose(sat.paper_saturation, 1.47 * np.array(rhos) ** (-1 / 3), rtol=1e-15)


# --- the layering rule (docs/architecture.md) --------------------------------------------------

def _imports(path, top_level_only):
    tree = ast.parse(path.read_text())
    nodes = tree.body if top_level_only else ast.walk(tree)
    names = set()
    for node in nodes:
        if isinstance(node, ast.Import):
            names |= {alias.name.split(".")[0] for alias in node.names}
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module.split(".")[0])
    return names


@pytest.mark.parametrize("module", LEAF_MODULES)
def test_leaf_modules_never_import_the_solvers(module):
    assert not _imports(ROOT / "analysis" / f"{module}.py", top_level_only=False) & {"shells", "continuation", "figures", "droploon"}


@pytest.mark.parametrize("module", STUDY_MODULES)
def test_study_modules_import_the_solvers_only_inside_functions(module):
    assert "shells" not in _imports(ROOT / "analysis" / f"{module}.py", top_level_only=True)


@pytest.mark.parametrize("path", sorted((ROOT / "figures").glob("*.py")), ids=lambda p: p.name)
def test_figures_never_import_the_solvers(path):
    assert not _imports(path, top_level_only=False) & {"shells", "continuation"}


def test_importing_analysis_and_figures_loads_no_solver():
    code = "import sys, analysis, figures, figures.paper; assert analysis.paper.FIGURE_DATA; print('shells' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True)
    assert out.stdout.strip() == "False"


def test_study_modules_are_loaded_on_access_only():
    assert analysis.paper.__name__ == "analysis.paper"
    with pytest.raises(AttributeError):
        analysis.no_such_thing


def test_marginal_points_are_reported_not_stable_whatever_the_rounding_of_their_slope():
    from analysis.stability import stability_flags

    sign = np.array([1, 1, 1, 1])
    dp = np.array([1.0, 1e-17, -1e-17, -1.0])  # a located maximum at index 1 or 2: rounding decides the sign
    dv = np.ones(4)
    plain = stability_flags(sign, dp, dv, 0)
    assert list(plain.pressure_control) == [True, True, False, False]
    marginal = stability_flags(sign, dp, dv, 0, marginal_pressure=np.array([False, True, False, False]))
    assert list(marginal.pressure_control) == [True, False, False, False]
    assert list(stability_flags(sign, dp, dv, 0, marginal_volume=np.array([False, False, True, False])).volume_control) == [True, True, False, True]
