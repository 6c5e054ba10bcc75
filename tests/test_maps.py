"""The maps of sweeps (analysis.maps) and the saturation across branches, on hand-made sweeps with exact answers."""
from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr

from analysis import q_map, saturation, sphere_error_map
from analysis.maps import (
    paper_dagger,
    paper_q_interpolated,
    paper_q_large,
    paper_q_small,
    paper_q_small_consistent,
    paper_saturation,
)
from analysis.scalings import power_law_fit_with_errors

RHOS = np.array([0.1, 0.5, 0.9])
AREAS = np.array([0.8, 1.0, 1.5, 3.0, 6.0])


def hand_made_sweep(alphas=(10.0,)):
    shape = (len(alphas), len(RHOS), len(AREAS))
    rho = RHOS[None, :, None] * np.ones(shape)
    area = AREAS[None, None, :] * np.ones(shape)
    s0_star, cap, length = 0.4 * rho, 1.0 + 0.2 * np.log(area), math.pi * np.sqrt(area) * 1.1
    data = {
        "s0_star": s0_star, "lambda_s_cap": cap, "contour_length": length,
        "Q": s0_star * cap / length, "Q_estimate": s0_star * cap / (math.pi * np.sqrt(area)),
        "Q_error": np.full(shape, 1e-12), "Q_estimate_error": np.full(shape, 1e-12),
        "pressure": 1.0 / np.sqrt(area), "sphere_pressure": 1.01 / np.sqrt(area), "sector_pressure": 1.02 / np.sqrt(area),
    }
    dims = ("alpha", "capillary_ratio", "area_stretch")
    ds = xr.Dataset({k: (dims, v) for k, v in data.items()},
                    coords={"alpha": list(alphas), "capillary_ratio": RHOS, "area_stretch": AREAS})
    ds["critical_area_stretch"] = (("alpha", "capillary_ratio"), np.full(shape[:2], 0.9))
    return ds


def test_paper_regime_formulas_jump_by_the_anisotropy_factor_at_dagger():
    cap = paper_saturation(RHOS)
    dagger = paper_dagger(RHOS)
    np.testing.assert_allclose(cap, 1.47 * RHOS ** (-1 / 3), rtol=1e-15)
    np.testing.assert_allclose(paper_q_small(RHOS, dagger) / paper_q_large(RHOS, dagger), (cap - 1) / cap, rtol=1e-12)
    np.testing.assert_allclose(paper_q_small_consistent(RHOS, dagger), paper_q_large(RHOS, dagger), rtol=1e-12)
    assert np.all(paper_q_small(RHOS, 1.0) == 0.0)
    np.testing.assert_allclose(paper_q_small_consistent(RHOS, 1.0), RHOS / (2 * math.pi), rtol=1e-15)
    # Eq. QLargeLambda is Eq. Q with s0* = rho/2 and lambda_s^cap = 1.47 rho^(-1/3)
    np.testing.assert_allclose(paper_q_large(RHOS, 4.0), 0.5 * RHOS * cap / (math.pi * 2.0), rtol=1e-14)
    # the blend lies between the two regimes and follows the large one far above dagger
    areas = np.exp(np.linspace(0.01, 6.0, 50))
    for rho in RHOS:
        blended, small, large = paper_q_interpolated(rho, areas), paper_q_small(rho, areas), paper_q_large(rho, areas)
        assert np.all(blended >= np.minimum(small, large) - 1e-15) and np.all(blended <= np.maximum(small, large) + 1e-15)
        assert paper_q_interpolated(rho, 1e6) == pytest.approx(float(paper_q_large(rho, 1e6)), rel=1e-9)


def test_q_map_of_a_hand_made_sweep():
    sweep = hand_made_sweep()
    m = q_map(sweep)
    assert m.Q.dims == ("capillary_ratio", "area_stretch")
    xr.testing.assert_equal(m.Q, sweep.Q.isel(alpha=0, drop=True))
    expected = (sweep.s0_star * (sweep.lambda_s_cap - 1) / sweep.contour_length).isel(alpha=0, drop=True)
    np.testing.assert_allclose(m.Q_excess.values, expected.values, rtol=1e-15)
    np.testing.assert_allclose(m.paper_q_large.sel(capillary_ratio=0.5).values, paper_q_large(0.5, AREAS), rtol=1e-15)
    with pytest.raises(ValueError, match="several alpha"):
        q_map(hand_made_sweep((1.0, 10.0)))
    assert float(q_map(hand_made_sweep((1.0, 10.0)), alpha=10.0).attrs["alpha"]) == 10.0


def test_sphere_error_map_is_masked_below_the_branch_critical_stretch():
    e = sphere_error_map(hand_made_sweep())
    values = e.sphere_error.isel(alpha=0).values
    assert np.isnan(values[:, AREAS <= 0.9]).all()
    np.testing.assert_allclose(values[:, AREAS > 0.9], 0.01, rtol=1e-12)  # |1 - 1.01|
    np.testing.assert_allclose(e.sector_error.values, abs(1 - 1.01 / 1.02), rtol=1e-12)


def test_power_law_fit_with_uncertainties():
    rho = np.array([0.05, 0.1, 0.2, 0.5, 0.9])
    exact = power_law_fit_with_errors(rho, 1.47 * rho ** (-1 / 3))
    assert exact.prefactor == pytest.approx(1.47, rel=1e-12) and exact.exponent == pytest.approx(-1 / 3, rel=1e-12)
    assert exact.prefactor_error < 1e-12 and exact.exponent_error < 1e-12 and exact.fixed_prefactor == pytest.approx(1.47, rel=1e-12)
    noise = np.array([1.01, 0.99, 1.0, 1.02, 0.98])
    noisy = power_law_fit_with_errors(rho, 1.47 * rho ** (-1 / 3) * noise)
    # the standard error of the slope from the residuals (textbook formula)
    lx, ly = np.log(rho), np.log(1.47 * rho ** (-1 / 3) * noise)
    slope, intercept = np.polyfit(lx, ly, 1)
    resid = ly - (slope * lx + intercept)
    se = math.sqrt(resid @ resid / 3 / np.sum((lx - lx.mean()) ** 2))
    assert noisy.exponent_error == pytest.approx(se, rel=1e-10) and noisy.exponent == pytest.approx(slope, rel=1e-12)
    assert math.isnan(power_law_fit_with_errors(rho[:2], rho[:2]).exponent_error)


def test_saturation_of_a_sweep_with_kinds_and_both_daggers():
    areas = np.exp(np.linspace(0.0, np.log(40.0), 121))
    top = {0.1: 2.5, 0.5: 1.8, 0.9: 1.5}
    caps = []
    for rho in RHOS:
        rise = 1.0 + 0.5 * np.log(areas)  # lambda_s^cap - 1 = c ln lambda_A, c = 0.5
        if rho == 0.9:
            cap = np.minimum(rise, top[rho] + 0.001 * np.log(areas))  # a plateau still creeping up at the end
        elif rho == 0.5:
            cap = np.minimum(rise, top[rho] + 0.3 * np.log(areas / 40.0) ** 0)  # flat: plateau
            cap = np.where(areas > 20, cap + 0.05 * np.log(areas / 20), cap)  # rising again at the end
        else:
            cap = np.minimum(rise, top[rho] - 0.05 * np.log(areas / np.exp((top[rho] - 1) / 0.5)) ** 2)  # a maximum
        caps.append(cap)
    sweep = xr.Dataset({"lambda_s_cap": (("alpha", "capillary_ratio", "area_stretch"), np.array(caps)[None])},
                       coords={"alpha": [10.0], "capillary_ratio": RHOS, "area_stretch": areas})
    sat = saturation(sweep).isel(alpha=0)
    kinds = [str(k) for k in sat.saturation_kind.values]
    assert kinds == ["maximum", "rising", "plateau"]
    crossover = sat.dagger_crossover_area_stretch.sel(capillary_ratio=0.1)
    assert float(crossover) == pytest.approx(math.exp((float(sat.lambda_s_cap_saturation.sel(capillary_ratio=0.1)) - 1) / 0.5), rel=1e-9)
    assert float(sat.small_stretch_slope.sel(capillary_ratio=0.1)) == pytest.approx(0.5, rel=1e-12)
    np.testing.assert_allclose(sat.paper_dagger_area_stretch.values, sat.lambda_s_cap_saturation.values ** 1.5, rtol=1e-15)
    assert np.all(sat.dagger_area_stretch.values < sat.dagger_crossover_area_stretch.values)
    assert np.isfinite(float(sat.fit_prefactor_error)) and np.isfinite(float(sat.fit_exponent_error))
