"""Capillary pressure elastometry (analysis.elastometry, droploon fit): data, models, fits, uncertainties."""
import ast
import pathlib
import re

import numpy as np
import pytest

import shells
from analysis.elastometry import (
    DataError,
    PressureData,
    SmallStrainWarning,
    bootstrap,
    compare_laws,
    fit,
    profile_interval,
    read_csv,
    synthetic_data,
    write_csv,
)
from analysis.elastometry.data import control_radius_derivative, nondimensional_control
from analysis.elastometry.models import FullModel, sector_area_stretch
from droploon.cli import main

ROOT = pathlib.Path(__file__).resolve().parents[1]
GAMMA0, R0 = 0.03, 1e-3


def _write(path, text):
    path.write_text(text)
    return path


# --- data in ----------------------------------------------------------------------------------
@pytest.mark.parametrize("text,message", [
    ("volume_m3\n1e-9\n", "missing column 'pressure_Pa'"),
    ("pressure_Pa,foo\n10,1\n", "missing the deformation column"),
    ("pressure_Pa,volume_m3,area_m2\n10,1e-9,1e-6\n", "several deformation columns"),
    ("pressure_Pa,volume_m3\n10,1e-9\n12,abc\n", "row 2, column 'volume_m3': 'abc' is not a number"),
    ("pressure_Pa,volume_m3\n10,1e-9\n12,-2e-9\n", "row 2, column 'volume_m3': volume -2e-09 m^3 must be > 0"),
    ("pressure_Pa,volume_m3\n-1,1e-9\n", "row 1, column 'pressure_Pa': pressure -1.0 Pa must be > 0"),
    ("pressure_Pa,volume_m3\n10,1e-9\n11,2e-9\n10,1e-9\n", "row 3, column 'volume_m3': duplicate point (the same pressure and volume_m3 as row 1)"),
    ("pressure_Pa,volume_m3,pressure_err_Pa\n10,1e-9,0\n", "row 1, column 'pressure_err_Pa'"),
    ("pressure_Pa,volume_m3\n10,nan\n", "row 1, column 'volume_m3'"),
    ("", "the file is empty"),
])
def test_bad_files_name_the_row_and_column(tmp_path, text, message):
    with pytest.raises(DataError, match=re.escape(message)):
        read_csv(_write(tmp_path / "d.csv", text))


def test_too_few_points_for_the_parameters(tmp_path):
    data = read_csv(_write(tmp_path / "d.csv", "pressure_Pa,volume_m3\n60,4.2e-9\n70,5e-9\n75,6e-9\n"))
    with pytest.raises(DataError, match="too few points: 3 usable point"):
        fit(data, 4.2e-4, "neo-hooke", "sector")


def test_column_mapping_and_round_trip(tmp_path):
    data = read_csv(_write(tmp_path / "d.csv", "# measured\nP [Pa],V [m3],order\n60,4.2e-9,1\n70,5e-9,2\n"),
                    {"pressure_Pa": "P [Pa]", "volume_m3": "V [m3]"})
    assert data.kind == "volume" and list(data.order) == [1, 2] and data.control[1] == 5e-9
    again = read_csv(write_csv(data, tmp_path / "e.csv"))
    np.testing.assert_array_equal(again.pressure, data.pressure)
    np.testing.assert_array_equal(again.control, data.control)
    with pytest.raises(DataError, match="unknown standard column"):
        read_csv(tmp_path / "d.csv", {"pressure": "P [Pa]"})


# --- units and geometry -------------------------------------------------------------------------
def test_units_at_the_boundary():
    rn, r0 = 4.2e-4, 1.1e-3
    ref = shells.ReferenceSector(rn / r0)
    assert nondimensional_control("volume", ref.volume * r0 ** 3, r0, rn) == pytest.approx(1.0, rel=1e-14)
    assert nondimensional_control("area", ref.area * r0 ** 2, r0, rn) == pytest.approx(1.0, rel=1e-14)
    for kind, value in (("volume", 7e-9), ("area", 2e-5)):
        h = 1e-7 * r0
        fd = (nondimensional_control(kind, value, r0 + h, rn) - nondimensional_control(kind, value, r0 - h, rn)) / (2 * h)
        assert control_radius_derivative(kind, value, r0, rn) == pytest.approx(fd, rel=1e-7)


@pytest.mark.parametrize("rho", [0.2, 0.8])
def test_sector_area_stretch_inverts_the_sector_volume(rho):
    from shells import analytic

    ref = shells.ReferenceSector(rho)
    stretches = np.array([ref.flat_area_stretch * 1.3, ref.hemisphere_area_stretch * 1.1, 1.0, 2.5])
    volumes = analytic.sector_volume_stretch(rho, stretches) * ref.volume  # R0 = 1
    np.testing.assert_allclose(sector_area_stretch("volume", volumes, 1.0, rho), stretches, rtol=1e-11)


# --- the full model and its exact Jacobian --------------------------------------------------------
def test_full_model_jacobian_matches_central_differences():
    rn = 0.5 * R0
    data = synthetic_data("nonlinear-hooke", 2.0 * GAMMA0, GAMMA0, R0, rn, stretch_min=1.1, stretch_max=2.5, inflation=5,
                          deflation=0)
    model = FullModel("nonlinear-hooke", {}, rn, "volume", data.control)
    theta = np.array([2.0 * GAMMA0, GAMMA0, R0])
    p, jac = model.evaluate(*theta)
    np.testing.assert_allclose(p, data.pressure, rtol=1e-10)  # the volume-controlled solves reproduce the data
    for k in range(3):
        h = 1e-6 * theta[k]
        up, down = theta.copy(), theta.copy()
        up[k] += h
        down[k] -= h
        fd = (model.evaluate(*up, jacobian=False)[0] - model.evaluate(*down, jacobian=False)[0]) / (2 * h)
        np.testing.assert_allclose(jac[:, k], fd, rtol=0, atol=1e-6 * np.abs(fd).max())


# --- fits -------------------------------------------------------------------------------------------
@pytest.mark.parametrize("alpha,rho", [(0.5, 0.8), (10.0, 0.2), (10.0, 0.8)])
def test_noise_free_full_fit_recovers_the_parameters(alpha, rho):
    K, rn = alpha * GAMMA0, rho * R0
    data = synthetic_data("neo-hooke", K, GAMMA0, R0, rn, stretch_min=0.95, stretch_max=3.0, inflation=7, deflation=4)
    start = {"K": 1.03 * K, "gamma0": 0.98 * GAMMA0, "R0": 1.004 * R0}
    result = fit(data, rn, "neo-hooke", "full", start=start)
    for name, truth in (("K", K), ("gamma0", GAMMA0), ("R0", R0)):
        assert result.values[name] == pytest.approx(truth, rel=1e-6), name
    assert result.residual_rms < 1e-6 * float(np.mean(data.pressure))


def test_noise_free_fit_from_the_grid_start():
    """The default multi-start (grid over alpha, sector fits, then the full model) finds the truth."""
    data = synthetic_data(stretch_min=0.95, stretch_max=3.0, inflation=8, deflation=4)
    result = fit(data, 4.2e-4, "neo-hooke", "full")
    for name, truth in (("K", 0.3), ("gamma0", 0.03), ("R0", 1e-3)):
        assert result.values[name] == pytest.approx(truth, rel=1e-6), name
    row = {r[0]: r for r in result.table()}
    assert row["G_h0"][1] == pytest.approx(0.1, rel=1e-6) and row["G_h0"][3] == "N/m"
    assert row["V0"][1] == pytest.approx(shells.ReferenceSector(0.42).volume * 1e-9, rel=1e-5)


def test_sphere_fit_is_biased_at_large_rho_and_stretch():
    """K from the sphere formula (gamma0 and R0 known) is off by ~10 % at rho = 0.8, lambda_A -> 3, ~1 % at rho = 0.2."""
    bias = {}
    for rho, stretch_max in ((0.8, 3.0), (0.2, 1.5)):
        data = synthetic_data("neo-hooke", 0.3, GAMMA0, R0, rho * R0, stretch_min=1.05, stretch_max=stretch_max,
                              inflation=8, deflation=0)
        bias[rho] = {m: fit(data, rho * R0, "neo-hooke", m, gamma0=GAMMA0, r0=R0).values["K"] / 0.3 - 1
                     for m in ("sphere", "sector")}
    assert abs(bias[0.8]["sphere"]) > 0.05 > abs(bias[0.2]["sphere"])
    assert abs(bias[0.8]["sector"]) < abs(bias[0.8]["sphere"])  # the sector formula removes most of it
    assert abs(bias[0.2]["sphere"]) < 0.02


def test_round_trip_and_coverage_with_noise():
    """SI data -> fit -> predicted pressures agree with the noise-free input to the noise level; 2-sigma coverage."""
    noise = 0.005 * 2 * GAMMA0 / R0
    clean = synthetic_data("neo-hooke", 0.3, GAMMA0, R0, 0.8 * R0, inflation=9, deflation=5)
    inside, total = 0, 0
    for seed in range(4):
        data = synthetic_data("neo-hooke", 0.3, GAMMA0, R0, 0.8 * R0, inflation=9, deflation=5, noise=noise, seed=seed)
        result = fit(data, 0.8 * R0, "neo-hooke", "full", start={"K": 0.3, "gamma0": GAMMA0, "R0": R0})
        if seed == 0:
            error = result.predict(clean.control) - clean.pressure
            assert np.sqrt(np.mean(error ** 2)) < noise  # the fitted curve is within the noise of the truth
            assert 0.5 * noise < result.residual_rms < 1.5 * noise
        for name, truth in (("K", 0.3), ("gamma0", GAMMA0), ("R0", R0)):
            inside += abs(result.values[name] - truth) <= 2 * result.stderr[name]
            total += 1
    assert inside >= total - 2  # 95 % expected; benchmarks/elastometry_coverage.py runs 50 seeds x 4 cases


def test_points_below_the_critical_stretch_are_excluded_with_a_message():
    data = synthetic_data("neo-hooke", 0.3, GAMMA0, R0, 0.5 * R0, stretch_min=0.95, stretch_max=2.0, inflation=6,
                          deflation=0)
    # a measured point in the wrinkling range (below lambda_A,c = 0.941 of alpha = 10): tiny pressure, smaller volume
    volume = 0.5 * float(data.control.min())
    extended = PressureData(np.append(data.pressure, 1.0), np.append(data.control, volume), "volume")
    result = fit(extended, 0.5 * R0, "neo-hooke", "sector", gamma0=GAMMA0)
    assert 7 in result.excluded and "critical stretch" in result.excluded[7]
    assert any("excluded 1 point" in m for m in result.messages)
    assert len(result.data) == 6


# --- the command line --------------------------------------------------------------------------------
def test_cli_fit_writes_results_residuals_and_dataset(tmp_path, capsys):
    import xarray as xr

    data = synthetic_data(stretch_min=1.0, stretch_max=2.5, inflation=8, deflation=0, noise=0.3, seed=2)
    path = write_csv(data, tmp_path / "data.csv")
    out = tmp_path / "res.csv"
    assert main(["fit", str(path), "--rn", "4.2e-4", "--method", "sector", "--gamma0", "0.03", "--out", str(out),
                 "--plot", str(tmp_path / "fit.png"), "--validity-plot", str(tmp_path / "validity.png"), "--profile"]) == 0
    text = capsys.readouterr().out
    assert "G_h0" in text and "(fixed)" in text and "validity" in text and "validity map" in text
    assert "(profile 2-sigma)" in text and "correlation" in text
    rows = out.read_text().splitlines()
    assert rows[0].split(",")[:4] == ["parameter", "value", "stderr", "unit"]  # required first; intervals after
    methods = {r.split(",")[0]: r.split(",")[6] for r in rows[1:]}
    assert methods["K"] == methods["R0"] == "profile" and methods["V0"] == "wald" and methods["gamma0"] == ""
    names = [r.split(",")[0] for r in rows[1:]]
    assert {"G_h0", "K", "gamma0", "R0", "V0", "residual_rms"} <= set(names)
    assert all(r.split(",")[3] for r in rows[1:])  # every row states its unit
    residuals = (tmp_path / "res_residuals.csv").read_text().splitlines()
    assert residuals[0].startswith("row [1],volume_m3 [m^3],pressure [Pa]") and len(residuals) == 9
    ds = xr.open_dataset(tmp_path / "res.nc")
    assert ds.pressure.attrs["units"] == "Pa" and ds.attrs["K_units"] == "N/m" and np.isfinite(ds.curve_full).all()
    assert ds.map_sector_error.dims == ("map_capillary_ratio", "map_area_stretch")
    assert ds.attrs["map_fitted_capillary_ratio"] in ds.map_capillary_ratio.values
    ds.close()
    assert (tmp_path / "fit.png").stat().st_size > 10_000 and (tmp_path / "validity.png").stat().st_size > 10_000


def test_cli_fit_bad_file_exits_non_zero_naming_the_row(tmp_path, capsys):
    path = _write(tmp_path / "d.csv", "pressure_Pa,volume_m3\n10,1e-9\n12,x\n")
    assert main(["fit", str(path), "--rn", "4e-4"]) == 2
    assert "row 2, column 'volume_m3'" in capsys.readouterr().err
    assert main(["fit", str(path)]) == 2
    assert "--rn" in capsys.readouterr().err


# --- layering ------------------------------------------------------------------------------------------
def test_elastometry_imports_the_solvers_only_inside_functions():
    for path in sorted((ROOT / "analysis" / "elastometry").glob("*.py")):
        tree = ast.parse(path.read_text())
        top = {a.name.split(".")[0] for n in tree.body if isinstance(n, ast.Import) for a in n.names}
        top |= {n.module.split(".")[0] for n in tree.body if isinstance(n, ast.ImportFrom) and n.level == 0 and n.module}
        assert not top & {"shells", "continuation", "figures", "droploon", "scipy", "xarray"}, path.name


def test_profile_interval_matches_two_standard_errors_when_nearly_linear():
    data = synthetic_data("neo-hooke", 0.3, GAMMA0, R0, 0.5 * R0, stretch_min=1.0, stretch_max=2.0, inflation=12,
                          deflation=0, noise=0.3, seed=4)
    result = fit(data, 0.5 * R0, "neo-hooke", "sector", gamma0=GAMMA0, r0=R0)
    low, high = profile_interval(result, "K")
    K, se = result.values["K"], result.stderr["K"]
    assert low < K < high
    assert (high - low) / (4 * se) == pytest.approx(1.0, abs=0.1)  # one parameter, nearly linear: the same interval


def test_compare_laws_warns_in_the_small_strain_range():
    data = synthetic_data("neo-hooke", 0.3, GAMMA0, R0, 0.5 * R0, stretch_min=1.0, stretch_max=1.08, inflation=8,
                          deflation=0, noise=0.2, seed=5)
    with pytest.warns(SmallStrainWarning, match="cannot be told apart"):
        results = compare_laws(data, 0.5 * R0, ["neo-hooke", "gibbs", "hooke"], "sector", gamma0=GAMMA0)
    assert [r.aic for r in results] == sorted(r.aic for r in results)
    # to first order every law has the same modulus K
    moduli = [r.values["K"] for r in results]
    assert max(moduli) / min(moduli) < 1.2


@pytest.mark.slow
def test_cli_fit_example(tmp_path, capsys):
    """``droploon fit --example``: the built-in synthetic data, fitted from the grid start (~3 s)."""
    assert main(["fit", "--example", "--out", str(tmp_path / "fit.csv")]) == 0
    text = capsys.readouterr().out
    assert "K = 0.3 N/m" in text and "noise 0.5 Pa" in text
    rows = {r.split(",")[0]: r.split(",") for r in (tmp_path / "fit.csv").read_text().splitlines()[1:]}
    K, se = float(rows["K"][1]), float(rows["K"][2])
    assert abs(K - 0.3) <= 2 * se


@pytest.mark.parametrize("model,law_parameters", [
    ("gibbs", None),
    ("compressible-neo-hooke", {"shear_to_lame": 0.3}),
    ("hooke", {"shear_ratio": 0.5}),
    ("nonlinear-hooke", {"poisson": 0.3}),
])
def test_noise_free_full_fit_recovers_the_parameters_of_every_law(model, law_parameters):
    """Every law of the package, its own parameters given (not fitted): K, gamma0, R0 to 1e-6."""
    K, rn = 2.0 * GAMMA0, 0.5 * R0
    data = synthetic_data(model, K, GAMMA0, R0, rn, stretch_min=1.02, stretch_max=2.5, inflation=7, deflation=4,
                          law_parameters=law_parameters)
    start = {"K": 1.03 * K, "gamma0": 0.98 * GAMMA0, "R0": 1.004 * R0}
    # a Gibbs interface is a spherical cap with sigma = gamma0 + K ln(A/A0(R0)): gamma0 and R0
    # enter only as gamma0 - K ln A0(R0), so one of them must be given
    fixed = {"r0": R0} if model == "gibbs" else {}
    result = fit(data, rn, model, "full", start=start, law_parameters=law_parameters, **fixed)
    for name, truth in (("K", K), ("gamma0", GAMMA0), ("R0", R0)):
        assert result.values[name] == pytest.approx(truth, rel=1e-6), (model, name)
    if model == "gibbs":  # and with both free the fit says so instead of inventing standard errors
        free = fit(data, rn, model, "full", start=start)
        assert any("not identifiable" in note for note in free.messages)


def test_cli_fit_takes_the_law_flags(tmp_path, capsys):
    data = synthetic_data("nonlinear-hooke", 0.06, GAMMA0, R0, 0.5 * R0, stretch_min=1.02, stretch_max=2.0,
                          inflation=6, deflation=0, law_parameters={"poisson": 0.3})
    path = write_csv(data, tmp_path / "nlh.csv")
    argv = ["fit", str(path), "--rn", "5e-4", "--model", "nonlinear-hooke", "--method", "sector", "--out", str(tmp_path / "f.csv")]
    assert main(argv + ["--poisson", "0.3"]) == 0
    assert main(argv + ["--shear-to-lame", "0.3"]) == 2  # a flag of another law: named error
    assert "--shear-to-lame does not apply to --model nonlinear-hooke" in capsys.readouterr().err


# --- speed: the start and the Gauss-Newton iteration (counts, not seconds: deterministic) ----------------
@pytest.mark.slow
def test_full_fit_finds_the_lower_basin_in_few_evaluations():
    """Seed 3 of the example has two basins along the valley (RSS 56.92 at K = 0.235 N/m, 58.6 at K = 0.058 N/m).

    The built-in start (sector fits from the grid's basins, screened by the full model's predicted
    Gauss-Newton step) must land in the lower one, and Gauss-Newton in linear parameters must
    converge in a handful of evaluations (16 and 23 in logarithmic parameters from the older
    multi-basin start, which ended in the upper basin).
    """
    data = synthetic_data(noise=0.5, seed=3)
    result = fit(data, 4.2e-4, "neo-hooke", "full")
    assert result.rss < 56.93 and result.values["K"] == pytest.approx(0.2352, rel=2e-3)
    assert result.nfev <= 6
    off = fit(data, 4.2e-4, "neo-hooke", "full", start={"K": 0.306, "gamma0": 0.0294, "R0": 1.005e-3})
    assert off.nfev <= 7 and off.rss < 56.93
    # converged to a small fraction of the standard errors: both runs agree within 0.05 sigma
    for name in ("K", "gamma0", "R0"):
        assert abs(off.values[name] - result.values[name]) < 0.05 * result.stderr[name], name


# --- uncertainty: intervals and correlations in the outputs ------------------------------------------------
def test_bootstrap_matches_the_linearised_standard_error_in_a_nearly_linear_fit(tmp_path):
    data = synthetic_data("neo-hooke", 0.3, GAMMA0, R0, 0.5 * R0, stretch_min=1.0, stretch_max=2.0, inflation=12,
                          deflation=0, noise=0.3, seed=4)
    result = fit(data, 0.5 * R0, "neo-hooke", "sector", gamma0=GAMMA0, r0=R0)
    samples = bootstrap(result, 300, seed=1)
    se = result.stderr["K"]
    assert np.std(samples["K"], ddof=1) == pytest.approx(se, rel=0.15)  # one parameter, nearly linear
    low, high, how = result.interval("K", result.values["K"], se)
    assert how == "bootstrap 300" and low < result.values["K"] < high
    assert (high - low) / (4 * se) == pytest.approx(1.0, rel=0.2)
    assert "gamma0" not in result.intervals  # fixed: no interval


def test_results_csv_has_intervals_and_correlations_after_the_required_columns(tmp_path):
    import csv

    from analysis.elastometry.report import write_results_csv

    data = synthetic_data(stretch_min=1.0, stretch_max=2.5, inflation=10, deflation=0, noise=0.3, seed=2)
    result = fit(data, 4.2e-4, "neo-hooke", "sector", gamma0=GAMMA0)
    rows = list(csv.reader(write_results_csv(result, tmp_path / "r.csv").open()))
    assert rows[0][:4] == ["parameter", "value", "stderr", "unit"]
    assert rows[0][4:] == ["ci_low", "ci_high", "ci_method", "corr_K", "corr_R0"]
    table = {r[0]: r for r in rows[1:]}
    value, se = float(table["K"][1]), float(table["K"][2])
    assert table["K"][6] == "wald" and float(table["K"][4]) == pytest.approx(value - 2 * se, rel=1e-12)
    assert float(table["K"][7]) == pytest.approx(1.0) and abs(float(table["K"][8])) < 1  # corr(K, K), corr(K, R0)
    assert float(table["K"][8]) == pytest.approx(float(table["R0"][7]), rel=1e-12)  # symmetric
    assert table["gamma0"][6] == "" and table["gamma0"][4] == "nan"  # fixed


# --- the validity map ---------------------------------------------------------------------------------------
def test_validity_map_sector_formula_is_exact_for_gibbs_and_covers_the_data():
    """For a Gibbs interface the droploon is a spherical cap: the sector formula is exact, the sphere one is not."""
    from analysis.elastometry.report import validity_map
    from shells import analytic

    rho = 0.5
    data = synthetic_data("gibbs", 2 * GAMMA0, GAMMA0, R0, rho * R0, stretch_min=1.05, stretch_max=2.2, inflation=6,
                          deflation=0)
    result = fit(data, rho * R0, "gibbs", "sector", gamma0=GAMMA0, r0=R0)
    vm = validity_map(result, rhos=3, stretches=5)
    lam, rhos = vm.map_area_stretch.values, vm.map_capillary_ratio.values
    assert rho in rhos and lam.min() == pytest.approx(result.area_stretch.min()) and lam.max() == pytest.approx(
        result.area_stretch.max())
    assert np.isfinite(vm.map_sector_error.values).all()
    assert np.nanmax(vm.map_sector_error.values) < 1e-7  # the shape equations solved on each branch = the cap
    law = shells.law_from_name("gibbs", 2.0)
    expected = np.abs(analytic.sphere_pressure(law, lam)[None, :] / analytic.sector_pressure(law, rhos[:, None],
                                                                                                lam[None, :]) - 1)
    np.testing.assert_allclose(vm.map_sphere_error.values, expected, rtol=1e-6, atol=1e-9)
    assert np.nanmax(vm.map_sphere_error.values) > 0.01


# --- the Bond number of every point ---------------------------------------------------------------------------
def test_point_bond_numbers_use_the_current_radius_and_the_cli_names_the_rows(tmp_path, capsys):
    from analysis.elastometry.report import point_bond_numbers

    rn = 0.5 * R0
    data = synthetic_data("neo-hooke", 0.3, GAMMA0, R0, rn, stretch_min=1.0, stretch_max=2.5, inflation=8, deflation=0)
    result = fit(data, rn, "neo-hooke", "sector", gamma0=GAMMA0, r0=R0)
    # the cap of the measured volume on the rim, independently: V = pi h (h^2 + 3 Rn^2)/6, R = (h^2 + Rn^2)/(2h)
    h = np.array([np.roots([np.pi / 6, 0.0, np.pi * rn ** 2 / 2, -v]).real.max() for v in data.control])
    radius = (h ** 2 + rn ** 2) / (2 * h)
    np.testing.assert_allclose(point_bond_numbers(result, 50.0), 50.0 * 9.81 * radius ** 2 / GAMMA0, rtol=1e-8)
    # a density difference at which only the largest drops pass Bo = 0.01
    delta = 0.01 * GAMMA0 / (9.81 * np.sort(radius ** 2)[-3])
    path = write_csv(data, tmp_path / "d.csv")
    assert main(["fit", str(path), "--rn", str(rn), "--method", "sector", "--gamma0", str(GAMMA0), "--r0", str(R0),
                 "--density-difference", repr(float(delta) * 1.000001), "--out", str(tmp_path / "f.csv")]) == 0
    text = capsys.readouterr().out
    assert "gravity is not negligible (Bo > 0.01) at 3 of 8 points, rows 6-8" in text
    header = (tmp_path / "f_residuals.csv").read_text().splitlines()[0]
    assert header.endswith("bond_number [1]")
