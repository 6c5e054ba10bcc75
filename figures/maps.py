"""Maps over (Rn/R0, lambda_A) drawn from the datasets of :func:`analysis.map_data` (``droploon map``).

Presentation only: the data come from a sweep (full solutions at the grid points) through
:mod:`analysis.maps`; nothing here solves.
"""
from __future__ import annotations

import pathlib

import numpy as np

from .style import AREA_LABEL, plt

__all__ = ["draw_map"]

LOG_QUANTITIES = ("sphere_error", "exponential_misfit")


def draw_map(data, path=None):
    """Draw ``data[data.attrs['quantity']]`` over (capillary_ratio, area_stretch); with ``path``, write the PNG.

    Q and Q_estimate: colour = full solutions, black contours = the same levels of the paper's
    interpolated regime formulas (``paper_q_interpolated``), dotted line = the paper's
    lambda_A^dagger.  sphere_error: log10 colour scale, white contours = |1 - f| of the sector.
    """
    quantity = data.attrs["quantity"]
    values = data[quantity].transpose("capillary_ratio", "area_stretch").values
    rhos, areas = data.capillary_ratio.values, data.area_stretch.values
    fig, ax = plt.subplots(figsize=(6.4, 4.6), constrained_layout=True)
    label = data[quantity].attrs.get("long_name", quantity)
    if quantity in LOG_QUANTITIES:
        shown = np.log10(np.where(values > 0, values, np.nan))
        label = f"log10 {quantity}"
    else:
        shown = values
    finite = shown[np.isfinite(shown)]
    mesh = ax.pcolormesh(areas, rhos, np.ma.masked_invalid(shown), shading="nearest", cmap="viridis",
                         vmin=finite.min() if finite.size else None, vmax=finite.max() if finite.size else None)
    fig.colorbar(mesh, ax=ax, label=label if len(label) < 60 else quantity)
    if quantity in ("Q", "Q_estimate") and "paper_q_interpolated" in data:
        levels = np.linspace(*np.nanpercentile(values, [5, 95]), 6) if np.isfinite(values).any() else 6
        paper = data.paper_q_interpolated.transpose("capillary_ratio", "area_stretch").values
        cs = ax.contour(areas, rhos, paper, levels=levels, colors="black", linewidths=0.8)
        ax.clabel(cs, fontsize=7, fmt="%.3f")
        cs2 = ax.contour(areas, rhos, np.ma.masked_invalid(values), levels=levels, colors="white", linewidths=0.8, linestyles="--")
        ax.clabel(cs2, fontsize=7, fmt="%.3f")
        ax.plot(data.paper_dagger_area_stretch.values, rhos, ":", color="tab:red", label=r"paper $\lambda_A^\dagger$")
        ax.legend(fontsize=8, loc="upper right")
        ax.set_title(f"{quantity} (white dashed) vs the paper's regime formulas (black)", fontsize=9)
    elif quantity == "sphere_error" and "sector_error" in data:
        iso = data.sector_error.transpose("capillary_ratio", "area_stretch").values
        cs = ax.contour(areas, rhos, iso, levels=[0.001, 0.01, 0.1], colors="white", linewidths=1)
        ax.clabel(cs, fmt={0.001: "0.1%", 0.01: "1%", 0.1: "10%"}, fontsize=7)
        ax.set_title("|1 - DeltaP_S/DeltaP| (grey: below the branch's critical stretch)", fontsize=9)
        ax.set_facecolor("0.8")
    else:
        ax.set_title(quantity, fontsize=9)
    alpha = data.attrs.get("alpha")
    ax.set(xlabel=AREA_LABEL, ylabel=r"$R_n/R_0$")
    if areas.max() > areas.min() and rhos.max() > rhos.min():
        ax.set(xlim=(areas.min(), areas.max()), ylim=(rhos.min(), rhos.max()))
    if alpha is not None:
        ax.text(0.01, 0.01, rf"$\alpha$ = {alpha:g}", transform=ax.transAxes, fontsize=8, color="white")
    if path is not None:
        fig.savefig(pathlib.Path(path), dpi=120)
        plt.close(fig)
    return fig
