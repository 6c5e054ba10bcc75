"""Plot of a traced pressure-deformation branch beside the sector and sphere formulas (``droploon trace --plot``)."""
from __future__ import annotations

import pathlib

import numpy as np

from .style import AREA_LABEL, COLUMN_WIDTH, PRESSURE_LABEL, SPECIAL_MARKERS, new_axes, plot_stability, plt

__all__ = ["plot_branch"]

#: special points drawn, in this order, with the words of their legend entries
DRAWN_SPECIALS = ("reference", "pressure_maximum", "pressure_stop", "volume_fold", "branch_point")


def plot_branch(dataset, path=None, ax=None, title=None):
    """Draw DeltaP_hat(lambda_A) of a branch dataset with its special points marked.

    The branch is a smooth curve through its points (monotone cubic in the chord length), solid
    where it is stable under pressure control and dashed where it is not
    (``stable_pressure_control``); the spherical-sector approximation (paper Eq.
    PressureDefNeedle) and the free-sphere law (paper Table 1) of the same constitutive law are
    drawn for comparison (:func:`analysis.paper.branch_formulas`).  Writes ``path`` (PNG; a PDF
    too if it ends in .pdf) if given and returns the figure.
    """
    from analysis.paper import branch_formulas

    formulas = branch_formulas(dataset)
    rho = float(dataset.attrs["capillary_ratio"])
    if ax is None:
        fig, ax = new_axes(figsize=(COLUMN_WIDTH * 1.3, 2.8))
    else:
        fig = ax.figure
    area, pressure = dataset.area_stretch.values, dataset.pressure.values
    order = np.argsort(area, kind="stable")
    stable = dataset.stable_pressure_control.values.astype(bool) if "stable_pressure_control" in dataset else np.ones(area.size, bool)
    grid = formulas.area_stretch.values
    ax.plot(grid, formulas.sphere_pressure.values, ":", color="gray", lw=1.0, label="sphere without capillary")
    ax.plot(grid, formulas.sector_pressure.values, "-", color="tab:green", lw=0.9, label="spherical-sector approximation")
    plot_stability(ax, area[order], pressure[order], stable[order], "tab:blue", lw=1.8,
                   label="droploon, stable under pressure control", unstable_label="droploon, unstable under pressure control")
    specials = dataset.special.values.astype(str)
    for label in DRAWN_SPECIALS:
        idx = np.nonzero(specials == label)[0]
        if idx.size:
            marker, colour, words = SPECIAL_MARKERS[label]
            ax.plot(area[idx], pressure[idx], marker, color=colour, ms=6, ls="none", label=words, zorder=5)
    ax.set_xlabel(AREA_LABEL + r" (area / reference area)")
    ax.set_ylabel(PRESSURE_LABEL + r" $= \Delta P R_0/(2\gamma_0)$")
    ax.set_ylim(bottom=min(0.0, float(np.nanmin(pressure))))
    ax.set_title(title or f"{formulas.attrs['model']}, $\\alpha$ = {formulas.attrs['alpha']:g}, $R_n/R_0$ = {rho:g}")
    ax.legend(fontsize=6.5, loc="best")
    if path is not None:
        fig.savefig(pathlib.Path(path))
        plt.close(fig)
    return fig
