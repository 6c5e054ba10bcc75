"""The figures of a pressure-volume fit, drawn from :func:`analysis.elastometry.report.fit_dataset`.

``draw_fit`` (``droploon fit --plot``): top, the measured pressures and the sphere, sector and
full models at the fitted parameters; bottom, the residuals (measured - fitted) in Pa.
``draw_validity`` (``droploon fit --validity-plot``): the validity map, the relative error of
the sphere and of the sector formula against the full model over (lambda_A, rho), with the
data's range marked.  Presentation only: nothing here solves.
"""
from __future__ import annotations

import pathlib

import numpy as np

from .style import plt

__all__ = ["draw_fit", "draw_validity"]

_STYLES = {"sphere": (":", "tab:green"), "sector": ("--", "tab:orange"), "full": ("-", "tab:blue")}
_SCALES = {"m^3": (1e9, "mm$^3$"), "m^2": (1e6, "mm$^2$"), "1": (1.0, "1")}


def draw_fit(ds, path=None):
    """Draw the fit dataset; with ``path``, write the PNG."""
    factor, unit = _SCALES.get(ds.control.attrs["units"], (1.0, ds.control.attrs["units"]))
    label = {"volume_m3": "volume V", "area_m2": "area A", "area_stretch": r"area stretch $\lambda_A$"}.get(
        ds.control.attrs["long_name"], ds.control.attrs["long_name"])
    fig, (top, bottom) = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True, constrained_layout=True,
                                      gridspec_kw={"height_ratios": [3, 1.3]})
    x = ds.control.values * factor
    if "pressure_err" in ds:
        top.errorbar(x, ds.pressure.values, yerr=ds.pressure_err.values, fmt="o", ms=3, color="black", label="data")
    else:
        top.plot(x, ds.pressure.values, "o", ms=3, color="black", label="data")
    for method, (style, colour) in _STYLES.items():
        name = f"curve_{method}"
        if name in ds and np.isfinite(ds[name].values).any():
            tag = " (fitted)" if method == ds.attrs["method"] else ""
            top.plot(ds.curve_control.values * factor, ds[name].values, style, color=colour, label=f"{method} model{tag}")
    top.set_ylabel(r"pressure $\Delta P$ [Pa]")
    top.grid(True, alpha=0.3)
    top.legend(fontsize=8)
    top.set_title(f"{ds.attrs['model']} skin, {ds.attrs['method']} fit: K = {ds.attrs['K']:.4g} N/m, "
                  f"$\\gamma_0$ = {ds.attrs['gamma0']:.4g} N/m, $R_0$ = {ds.attrs['R0'] * 1e3:.4g} mm", fontsize=9)
    bottom.axhline(0.0, color="0.5", lw=0.8)
    bottom.plot(x, ds.residual.values, "o", ms=3, color="black")
    bottom.set_ylabel("residual [Pa]")
    bottom.set_xlabel(f"{label} [{unit}]")
    bottom.grid(True, alpha=0.3)
    if path is not None:
        fig.savefig(pathlib.Path(path), dpi=120)
        plt.close(fig)
    return fig


def draw_validity(ds, path=None):
    """Draw the validity map of a fit dataset (``map_sphere_error``, ``map_sector_error``); with ``path``, write the PNG."""
    from matplotlib.colors import LogNorm
    from matplotlib.ticker import ScalarFormatter

    if "map_sphere_error" not in ds:
        raise ValueError("the dataset has no validity map (fit_dataset(..., validity=True))")
    lam = ds.map_area_stretch.values
    rho = ds.map_capillary_ratio.values
    fig, axes = plt.subplots(1, 2, figsize=(9.6, 4.0), sharey=True, constrained_layout=True)
    values = np.concatenate([ds.map_sphere_error.values.ravel(), ds.map_sector_error.values.ravel()])
    finite = values[np.isfinite(values) & (values > 0)]
    norm = LogNorm(vmin=max(float(finite.min()), 1e-5), vmax=float(finite.max())) if finite.size else None
    mesh = None
    for ax, name, title in ((axes[0], "map_sphere_error", "sphere formula"), (axes[1], "map_sector_error", "sector formula")):
        mesh = ax.pcolormesh(lam, rho, np.ma.masked_invalid(ds[name].values), norm=norm, cmap="viridis", shading="nearest")
        if np.isfinite(ds[name].values).sum() >= 4:
            ax.contour(lam, rho, np.ma.masked_invalid(ds[name].values), levels=[0.001, 0.01, 0.05], colors="white",
                       linewidths=0.8)
        fitted = ds.attrs["map_fitted_capillary_ratio"]
        ax.plot([ds.attrs["map_data_area_stretch_min"], ds.attrs["map_data_area_stretch_max"]], [fitted, fitted], "r-",
                lw=2, label="the data (fitted Rn/R0)")
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(ScalarFormatter())
        ax.xaxis.set_minor_formatter(ScalarFormatter())
        ax.set_xlabel(r"area stretch $\lambda_A$")
        ax.set_title(f"{title}: |$\\Delta P$/$\\Delta P_{{full}}$ - 1|", fontsize=9)
    axes[0].set_ylabel(r"$R_n/R_0$")
    axes[0].legend(fontsize=8, loc="upper left")
    if mesh is not None:
        fig.colorbar(mesh, ax=list(axes), label="relative error (contours 0.1 %, 1 %, 5 %)")
    fig.suptitle(f"validity of the cheap models for the fitted {ds.attrs['model']} skin (alpha = {ds.attrs['map_alpha']:.3g})",
                 fontsize=10)
    if path is not None:
        fig.savefig(pathlib.Path(path), dpi=120)
        plt.close(fig)
    return fig
