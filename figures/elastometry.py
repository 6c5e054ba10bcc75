"""The figure of a pressure-volume fit (``droploon fit --plot``): drawn from :func:`analysis.elastometry.report.fit_dataset`.

Top: the measured pressures and the sphere, sector and full models at the fitted parameters;
bottom: the residuals (measured - fitted) in Pa.  Presentation only: nothing here solves.
"""
from __future__ import annotations

import pathlib

import numpy as np

from .style import plt

__all__ = ["draw_fit"]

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
