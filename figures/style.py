"""Shared plotting conventions (labels, colours) for the paper's figures."""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")  # figures are written to files; no display needed

import matplotlib.pyplot as plt  # noqa: E402

PRESSURE_LABEL = r"$\Delta\hat P = \Delta P\,R_0/(2\gamma_0)$"
AREA_LABEL = r"area stretch $\lambda_A = A/A_0$"
SPECIAL_MARKERS = {
    "pressure_maximum": ("v", "tab:red", "pressure maximum"),
    "pressure_stop": ("*", "tab:purple", r"$\Delta\hat P\to 0$ (critical stretch)"),
    "reference": ("o", "black", "reference state"),
    "volume_fold": ("s", "tab:orange", "volume fold"),
    "branch_point": ("X", "tab:brown", "branch point"),
}


def new_axes(figsize=(6.0, 4.2)):
    fig, ax = plt.subplots(figsize=figsize, constrained_layout=True)
    ax.grid(True, alpha=0.3)
    return fig, ax
