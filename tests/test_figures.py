"""figures draw datasets produced by analysis; each figure's dataset is written as netCDF beside its PNG and PDF.

Fast: Figs. 6/7 from hand-made branch datasets, the branch plot.  Every figure of the paper in
``--quick`` mode (``all_figures(quick=True)``, ~20-40 s): the files exist, every stored dataset
holds finite values in the expected ranges, and map values at grid points equal independent
``shells.solve`` calls.
"""
from __future__ import annotations

import numpy as np
import pytest
import xarray as xr

from analysis import paper as studies
from figures import paper as drawing

L0 = 1.2


def _branch(alpha, rho, n):
    """A hand-made branch dataset with n points (lengths differ between branches)."""
    area = np.linspace(0.6, 4.0, n)
    s0 = L0 * (1 - (1 - np.linspace(0, 1, 21)) ** 2)
    a = np.outer(area - 1.0, np.exp(-(L0 - s0) / (0.3 * rho)))
    lambda_phi = np.ones_like(a) + 0.1 * np.sin(s0)
    return xr.Dataset(
        {"pressure": ("point", 2 * alpha * (1 - 1 / area)), "lambda_s": (("point", "s0"), lambda_phi * (1 + a)),
         "lambda_phi": (("point", "s0"), lambda_phi), "stable_pressure_control": ("point", area < 2.0)},
        coords={"area_stretch": ("point", area), "s0": ("s0", s0)},
        attrs={"model": "neo-hooke", "alpha": alpha, "capillary_ratio": rho, "critical_area_stretch": np.nan if rho == 0.9 else 0.7},
    )


@pytest.fixture(scope="module")
def branches():
    return {(alpha, rho): _branch(alpha, rho, 20 + 3 * i + j)
            for i, alpha in enumerate(studies.ALPHAS) for j, rho in enumerate(studies.RHOS)}


def test_branch_figures_stack_branches_of_different_lengths(branches, tmp_path):
    data6 = studies.fig6_data(branches)
    data7 = studies.fig7_data(branches)
    for data in (data6, data7):
        assert data.area_stretch.dims == ("alpha", "capillary_ratio", "point")
        for (alpha, rho), ds in branches.items():
            sel = data.sel(alpha=alpha, capillary_ratio=rho).area_stretch.values
            n = ds.sizes["point"]
            np.testing.assert_array_equal(sel[:n], ds.area_stretch.values)
            assert np.all(np.isnan(sel[n:]))  # padding
    sel = data7.sel(alpha=10.0, capillary_ratio=0.5)
    keep = np.isfinite(sel.area_stretch.values)
    from analysis import anisotropy_dataset

    np.testing.assert_array_equal(sel.mean_anisotropy.values[keep], anisotropy_dataset(branches[(10.0, 0.5)]).mean_anisotropy.values)
    assert np.isnan(float(data7.critical_area_stretch.sel(alpha=1.0, capillary_ratio=0.9)))
    # the diamonds sit at the deflation end of the computed curve, not at 0
    end = float(data7.end_mean_anisotropy.sel(alpha=1.0, capillary_ratio=0.5))
    assert end == float(anisotropy_dataset(branches[(1.0, 0.5)]).mean_anisotropy[0]) and end != 0.0
    assert np.isnan(float(data7.end_mean_anisotropy.sel(alpha=1.0, capillary_ratio=0.9)))
    np.testing.assert_array_equal(data6.stable_pressure_control.sel(alpha=1.0, capillary_ratio=0.5).values[:5], 1.0)
    curves = data6.sel(alpha=1.0, capillary_ratio=0.5)
    assert float(curves.curve_area_stretch[0]) == 0.6 and float(curves.curve_area_stretch[-1]) == 4.0
    for name, data in (("fig6", data6), ("fig7", data7)):
        getattr(drawing, name)(data, tmp_path / f"{name}.png")
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000 and (tmp_path / f"{name}.pdf").stat().st_size > 5_000
        back = xr.open_dataset(tmp_path / f"{name}.nc")
        xr.testing.assert_identical(back.load(), data)
        back.close()


def test_sphere_curves_pass_through_the_reference_state():
    reference = studies.fig3_data(area_stretch=[0.8, 1.0, 2.0]).pressure.sel(area_stretch=1.0)
    np.testing.assert_allclose(reference, 1.0, rtol=1e-12)


def test_branch_plot_formulas_come_from_analysis(branches):
    formulas = studies.branch_formulas(branches[(1.0, 0.5)])
    assert formulas.attrs["model"] == "neo-hooke" and formulas.attrs["alpha"] == 1.0
    assert formulas.sizes["area_stretch"] == 400 and float(formulas.area_stretch.max()) == 4.0
    assert np.all(np.isfinite(formulas.sphere_pressure))


def test_stability_runs_share_their_end_points():
    from figures.style import runs

    assert runs([True, True, False, False, False, True]) == [(0, 2), (2, 5), (5, 6)]
    assert runs([]) == [] and runs([False]) == [(0, 1)]


# ---------------------------------------------------------------------------- every figure, quick
@pytest.fixture(scope="module")
def quick(tmp_path_factory):
    directory = tmp_path_factory.mktemp("figures")
    timings: dict = {}
    paths = drawing.all_figures(directory, quick=True, workers=2, progress=False, timings=timings)
    data = {}
    for path in paths:
        with xr.open_dataset(path.with_suffix(".nc")) as ds:
            data[path.stem] = ds.load()
    return directory, paths, data, timings


def test_quick_writes_every_figure(quick):
    directory, paths, data, timings = quick
    assert sorted(p.stem for p in paths) == sorted(drawing.FIGURES)
    assert set(drawing.FIGURES) == {f"fig{n}" for n in range(3, 11)}
    for name in drawing.FIGURES:
        for suffix, size in ((".png", 20_000), (".pdf", 5_000), (".nc", 1_000)):
            assert (directory / f"{name}{suffix}").stat().st_size > size, (name, suffix)
        assert data[name].attrs["grids"] == "quick" and data[name].attrs["figure"] == name
        assert timings[f"{name}:draw"] > 0 and timings[f"{name}:data"] >= 0


def test_quick_sphere_figures(quick):
    fig3, fig4 = quick[2]["fig3"], quick[2]["fig4"]
    assert np.all(np.isfinite(fig3.pressure))
    # numerical points: neo-Hooke on the smallest capillary of the sweep (quick: Rn/R0 = 0.5), near the sphere law
    import shells

    rho = fig3.attrs["numerical_capillary_ratio"]
    assert rho == min(studies.QUICK.map_rhos)
    points = fig3.numerical_pressure.sel(alpha=[a for a in studies.QUICK.alphas])
    sphere = studies.fig3_data(studies.QUICK.alphas, fig3.numerical_area_stretch.values).pressure.sel(model="neo-hooke")
    ok = np.isfinite(points.values)
    assert ok.sum() >= 10
    assert np.all(np.abs(points.values[ok] - sphere.values[ok]) < 0.1)
    exact = shells.solve(shells.Scene(shells.NeoHooke(alpha=10.0), rho), area_stretch=1.5).pressure
    np.testing.assert_allclose(float(fig3.numerical_pressure.sel(alpha=10.0, numerical_area_stretch=1.5)), exact, rtol=1e-9)
    assert np.all(np.isnan(fig3.numerical_pressure.sel(alpha=0.5)))  # not in the quick sweep
    crit = fig4.critical_area_stretch.sel(model="neo-hooke").values
    assert np.all((crit > 0) & (crit < 1))
    # on a capillary the critical stretch lies slightly above the sphere's (docs/critical-stretch.md)
    sphere_crit = studies.fig4_data(fig4.capillary_alpha.values).critical_area_stretch.sel(model="neo-hooke").values
    shift = fig4.capillary_critical_area_stretch.values - sphere_crit
    assert np.all((shift > 0) & (shift < 3e-3))
    assert np.all((fig4.capillary_max_pressure.values > 1.0) & (fig4.capillary_max_pressure.values < 4.0))


def test_quick_shapes(quick):
    fig5 = quick[2]["fig5"]
    for rho in fig5.capillary_ratio.values:
        for area in fig5.area_stretch.values:
            sel = fig5.sel(capillary_ratio=rho, area_stretch=area)
            r, z, q = (sel[name].values[np.isfinite(sel.r.values)] for name in ("r", "z", "stretch_ratio"))
            assert r[0] == 0 and abs(r[-1] - rho) < 1e-9 and z[0] == 0  # apex on the axis, rim on the capillary
            assert np.all(np.isfinite(q)) and np.all(q > 0)
            if area == 1.0:  # the reference state is stress-free and isotropic
                np.testing.assert_allclose(q, 1.0, atol=1e-8)
                assert abs(float(sel.pressure) - 1.0) < 1e-8


def test_quick_branch_figures(quick):
    fig6, fig7 = quick[2]["fig6"], quick[2]["fig7"]
    assert np.all(np.nan_to_num(fig6.pressure.values, nan=1.0) > 0)
    for alpha in fig6.alpha.values:
        for rho in fig6.capillary_ratio.values:
            sel = fig6.sel(alpha=alpha, capillary_ratio=rho)
            keep = np.isfinite(sel.area_stretch.values)
            pressure, stable = sel.pressure.values[keep], sel.stable_pressure_control.values[keep] > 0.5
            peak = int(np.argmax(pressure))
            assert stable[:peak].all() and not stable[peak + 1:].any()  # unstable beyond the pressure maximum
    crit, end = fig7.critical_area_stretch.values, fig7.end_area_stretch.values
    assert np.all(np.isfinite(crit)) and np.all(np.abs(end - crit) < 1e-3)
    # the curve ends away from 0 at the critical stretch (the collar, docs/critical-stretch.md)
    assert float(fig7.end_mean_anisotropy.sel(alpha=0.1, capillary_ratio=0.9)) < -0.1


def test_quick_anisotropy_zone(quick):
    fig8, fig9 = quick[2]["fig8"], quick[2]["fig9"]
    area, dagger = fig8.area_stretch.values, fig8.dagger_area_stretch.values
    assert np.all(area[:, 0] < dagger) and np.all(area[:, 1] > dagger) and np.all(area[:, 2] >= np.minimum(3 * dagger, 30))
    rhos = fig8.capillary_ratio.values
    assert np.all((fig8.s0_star.values > 0) & (fig8.s0_star.values < 0.5 * rhos[:, None]))
    rim = fig8.lambda_phi.values[..., -1]  # rows are padded: the rim is the last finite value
    for i in range(rim.shape[0]):
        for k in range(rim.shape[1]):
            row = fig8.lambda_phi.values[i, k]
            np.testing.assert_allclose(row[np.isfinite(row)][-1], 1.0, atol=1e-9)
    sat = fig9.lambda_s_cap_saturation.values
    assert np.all((sat > 1.0) & (np.abs(sat / (1.47 * fig9.capillary_ratio.values ** (-1 / 3)) - 1) < 0.1))
    q = fig9.Q.values
    assert np.isfinite(q).all() and np.all((q > 0) & (q < 0.3))
    np.testing.assert_allclose(fig9.paper_formula_dagger_area_stretch.values, (1.47 * fig9.capillary_ratio.values ** (-1 / 3)) ** 1.5)


def test_quick_maps_match_independent_solves(quick):
    import analysis
    import shells
    from shells import analytic

    fig9, fig10 = quick[2]["fig9"], quick[2]["fig10"]
    for rho, area in ((0.5, float(fig9.area_stretch[3])), (0.9, float(fig9.area_stretch[-1]))):
        sol = shells.solve(shells.Scene(shells.NeoHooke(alpha=10.0), rho), area_stretch=area)
        m = analysis.measures(sol)
        stored = fig9.sel(capillary_ratio=rho, area_stretch=area)
        np.testing.assert_allclose(float(stored.Q), float(m.Q), rtol=1e-6)
        np.testing.assert_allclose(float(stored.lambda_s_cap), float(m.lambda_s_cap), rtol=1e-7)
    for alpha, rho, area in ((0.1, 0.9, 0.6), (10.0, 0.5, 2.0), (10.0, 0.9, 1.1)):
        law = shells.NeoHooke(alpha=alpha)
        pressure = shells.solve(shells.Scene(law, rho), area_stretch=area).pressure
        expected = abs(1 - analytic.sphere_pressure(law, area) / pressure)
        np.testing.assert_allclose(float(fig10.sphere_error.sel(alpha=alpha, capillary_ratio=rho, area_stretch=area)), expected, rtol=1e-7)
    # masked (grey) below each branch's own critical stretch, finite above it
    error, crit = fig10.sphere_error, fig10.critical_area_stretch
    below = fig10.area_stretch <= crit
    assert bool(error.where(below).isnull().all()) and int((~below).sum()) > 0
    assert bool(np.isfinite(error.where(~below)).sum() == (~below).sum())
    assert float(error.max()) < 1.0 and float(error.min()) >= 0
