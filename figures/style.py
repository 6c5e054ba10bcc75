"""Shared plotting conventions (labels, colours, sizes) for the paper's figures.

Sizes are those of a two-column paper (Soft Matter): one column is 3.3 in (8.4 cm) wide, the
full page 7.0 in (17.8 cm); fonts are 8 pt.  Colours are fixed per elastocapillary number
alpha (:func:`alpha_colour`) and per capillary ratio Rn/R0 (:func:`rho_colour`) across all
figures.  Under pressure control the stable part of a pressure-deformation curve is drawn
solid, the unstable part dashed (:func:`plot_stability`).
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # figures are written to files; no display needed

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

COLUMN_WIDTH = 3.3
"""inches: one column of a two-column paper"""
PAGE_WIDTH = 7.0
"""inches: the full width of a two-column paper"""

plt.rcParams.update({
    "font.size": 8, "axes.labelsize": 8, "axes.titlesize": 8, "legend.fontsize": 6.5, "xtick.labelsize": 7,
    "ytick.labelsize": 7, "lines.linewidth": 1.2, "lines.markersize": 3.5, "legend.framealpha": 0.85,
    "legend.handlelength": 2.2, "savefig.dpi": 200, "figure.dpi": 100, "axes.grid": False,
})

PRESSURE_LABEL = r"$\Delta\hat P$"
AREA_LABEL = r"$\lambda_A$"
RHO_LABEL = r"$R_n/R_0$"
ALPHA_LABEL = r"$\alpha$"
SPECIAL_MARKERS = {
    "pressure_maximum": ("v", "tab:red", "pressure maximum"),
    "pressure_stop": ("D", "tab:red", r"critical stretch ($\Delta\hat P\to 0$)"),
    "reference": ("o", "black", "reference state"),
    "volume_fold": ("s", "tab:orange", "volume fold"),
    "branch_point": ("X", "tab:brown", "branch point"),
}
CRITICAL_MARKER = {"marker": "D", "color": "tab:red", "ms": 4, "ls": "none", "zorder": 6}
"""the critical stretch lambda_A,c (red diamonds, as in the paper)"""

_ALPHA_COLOURS = {0.1: "#1b9e77", 0.5: "#d95f02", 1.0: "#7570b3", 10.0: "#e7298a"}
_ALPHA_STYLES = {0.1: ":", 0.5: "-.", 1.0: "--", 10.0: "-"}


def alpha_colour(alpha: float):
    """The colour of an elastocapillary number (the paper's four fixed; others on a log colour scale)."""
    for key, colour in _ALPHA_COLOURS.items():
        if np.isclose(alpha, key):
            return colour
    return plt.cm.cividis(float(np.clip((np.log10(alpha) + 2) / 4, 0, 1)))


def alpha_style(alpha: float) -> str:
    """The line style of an elastocapillary number in figures where colour is used for Rn/R0."""
    for key, style in _ALPHA_STYLES.items():
        if np.isclose(alpha, key):
            return style
    return "-"


def rho_colour(rho: float):
    """The colour of a capillary ratio Rn/R0 in (0, 1) (viridis, the same in every figure)."""
    return plt.cm.viridis(0.9 * (1.0 - float(rho)))


def new_axes(figsize=(COLUMN_WIDTH, 2.5)):
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    ax.grid(True, alpha=0.3)
    return fig, ax


def runs(mask):
    """(start, stop) index ranges of the maximal runs of equal values of a boolean array."""
    mask = np.asarray(mask, dtype=bool)
    if mask.size == 0:
        return []
    edges = np.flatnonzero(np.diff(mask.astype(int))) + 1
    starts = np.concatenate([[0], edges])
    stops = np.concatenate([edges, [mask.size]])
    return list(zip(starts.tolist(), stops.tolist()))


def smooth_curve(x, y, per_interval: int = 8):
    """A smooth curve through the points (x, y): monotone cubic (PCHIP) in the chord length.

    Points of a branch lie on the curve exactly; between them the cubic avoids the kinks of a
    polyline without overshoot.  Fewer than three points are returned as they are.
    """
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if x.size < 3:
        return x, y
    scale_x = max(np.ptp(x), 1e-300)
    scale_y = max(np.ptp(y), 1e-300)
    chord = np.concatenate([[0.0], np.cumsum(np.hypot(np.diff(x) / scale_x, np.diff(y) / scale_y))])
    keep = np.concatenate([[True], np.diff(chord) > 0])
    chord, x, y = chord[keep], x[keep], y[keep]
    if x.size < 3:
        return x, y
    from scipy.interpolate import PchipInterpolator

    t = np.concatenate([np.linspace(chord[i], chord[i + 1], per_interval, endpoint=False) for i in range(len(chord) - 1)] + [chord[-1:]])
    return PchipInterpolator(chord, x)(t), PchipInterpolator(chord, y)(t)


def plot_stability(ax, x, y, stable, colour, label=None, smooth=True, lw=None, unstable_label=None):
    """Draw y(x) solid where ``stable`` (under pressure control), dashed elsewhere.

    Neighbouring runs share their end point, so the curve is continuous.  ``label`` goes to the
    first stable run, ``unstable_label`` to the first unstable one.
    """
    x, y, stable = np.asarray(x, dtype=float), np.asarray(y, dtype=float), np.asarray(stable, dtype=bool)
    labelled = {True: False, False: False}
    for start, stop in runs(stable):
        flag = bool(stable[start])
        lo, hi = start, min(stop + 1, x.size)
        xs, ys = (smooth_curve(x[lo:hi], y[lo:hi]) if smooth else (x[lo:hi], y[lo:hi]))
        text = label if flag else unstable_label
        ax.plot(xs, ys, "-" if flag else "--", color=colour, lw=lw,
                label=text if (text and not labelled[flag]) else None)
        labelled[flag] = labelled[flag] or bool(text)
