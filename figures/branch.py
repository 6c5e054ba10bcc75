"""Plot of a traced pressure-deformation branch beside the sector and sphere formulas."""
from __future__ import annotations

import numpy as np

from .style import AREA_LABEL, PRESSURE_LABEL, SPECIAL_MARKERS, new_axes, plt

__all__ = ["plot_branch"]


def plot_branch(dataset, path=None, ax=None, title=None):
    """Draw DeltaP_hat(lambda_A) of a branch dataset with its special points marked.

    The spherical-sector approximation (paper Eq. PressureDefNeedle) and the free-sphere law
    (paper Table 1) of the same constitutive law are drawn for comparison
    (:func:`analysis.paper.branch_formulas`).  Writes ``path``
    (PNG) if given and returns the figure.
    """
    from analysis.paper import branch_formulas

    formulas = branch_formulas(dataset)
    rho = float(dataset.attrs["capillary_ratio"])
    if ax is None:
        fig, ax = new_axes()
    else:
        fig = ax.figure
    area = dataset.area_stretch.values
    ax.plot(area, dataset.pressure.values, "-", color="tab:blue", lw=2, label="shape equations (droploon)")
    grid = formulas.area_stretch.values
    ax.plot(grid, formulas.sector_pressure.values, "--", color="tab:green", label="spherical sector (Eq. PressureDefNeedle)")
    ax.plot(grid, formulas.sphere_pressure.values, ":", color="gray", label="sphere (Table 1)")
    for label in np.unique([s for s in dataset.special.values if s]):
        marker = SPECIAL_MARKERS.get(label)
        if marker is None:
            continue
        idx = np.nonzero(dataset.special.values == label)[0]
        ax.plot(area[idx], dataset.pressure.values[idx], marker[0], color=marker[1], ms=9, label=marker[2], zorder=5)
    ax.set_xlabel(AREA_LABEL)
    ax.set_ylabel(PRESSURE_LABEL)
    ax.set_title(title or f"{formulas.attrs['model']}, $\\alpha$ = {formulas.attrs['alpha']:g}, $R_n/R_0$ = {rho:g}")
    ax.legend(fontsize=8, loc="best")
    if path is not None:
        fig.savefig(path, dpi=130)
        plt.close(fig)
    return fig
