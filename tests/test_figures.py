"""figures draw datasets produced by analysis; each figure's dataset is written as netCDF beside its PNG.

Fast: the sphere figures (closed forms) and Figs. 6/7 from hand-made branch datasets; the
figures that trace branches are exercised by `droploon figures` (the paper's full set).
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
         "lambda_phi": (("point", "s0"), lambda_phi)},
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
    curves = data6.sel(alpha=1.0, capillary_ratio=0.5)
    assert float(curves.curve_area_stretch[0]) == 0.6 and float(curves.curve_area_stretch[-1]) == 4.0
    for name, data in (("fig6", data6), ("fig7", data7)):
        getattr(drawing, name)(data, tmp_path / f"{name}.png")
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000
        back = xr.open_dataset(tmp_path / f"{name}.nc")
        xr.testing.assert_identical(back.load(), data)
        back.close()


def test_all_figures_writes_png_and_netcdf(tmp_path):
    paths = drawing.all_figures(tmp_path, only=["fig3", "fig4"])
    assert [p.name for p in paths] == ["fig3.png", "fig4.png"]
    fig3 = xr.open_dataset(tmp_path / "fig3.nc")
    assert fig3.pressure.dims == ("alpha", "model", "area_stretch")
    assert list(fig3.model.values) == ["gibbs", "neo-hooke", "hooke"]
    assert fig3.sizes["area_stretch"] == 600 and np.all(np.isfinite(fig3.pressure))
    fig3.close()
    # every sphere passes through the reference state: DeltaP_hat(1) = 1
    reference = studies.fig3_data(area_stretch=[0.8, 1.0, 2.0]).pressure.sel(area_stretch=1.0)
    np.testing.assert_allclose(reference, 1.0, rtol=1e-12)
    fig4 = xr.open_dataset(tmp_path / "fig4.nc")
    assert fig4.critical_area_stretch.dims == ("model", "alpha") and fig4.sizes["alpha"] == 200
    assert np.all(np.isfinite(fig4.max_pressure.sel(model="neo-hooke")))
    fig4.close()


def test_branch_plot_formulas_come_from_analysis(branches):
    formulas = studies.branch_formulas(branches[(1.0, 0.5)])
    assert formulas.attrs["model"] == "neo-hooke" and formulas.attrs["alpha"] == 1.0
    assert formulas.sizes["area_stretch"] == 400 and float(formulas.area_stretch.max()) == 4.0
    assert np.all(np.isfinite(formulas.sphere_pressure))
