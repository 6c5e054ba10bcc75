"""The paper's figures (Ginot et al., Soft Matter 2022), drawn from datasets.

Each ``figN(data, path=None)`` draws the dataset of :func:`analysis.paper.figN_data` and
returns the figure; with ``path`` it writes the PNG and the dataset as netCDF beside it
(``figN.nc``).  This module never calls the solvers: ``all_figures(directory)`` gets the
data through :mod:`analysis.paper` and draws them with a progress bar (``droploon figures``).
Figure numbers follow the paper; Surface Evolver data (crosses in the paper) are not
reproduced (no Surface Evolver here), the shape equations take their place.
"""
from __future__ import annotations

import pathlib

import numpy as np

from analysis.paper import ALPHAS, FIGURE_DATA, RHOS

from .style import AREA_LABEL, PRESSURE_LABEL, plt

__all__ = ["fig3", "fig4", "fig6", "fig7", "fig8", "fig9", "fig10", "all_figures", "FIGURES", "ALPHAS", "RHOS"]

LAW_STYLES = {"gibbs": ("Gibbs", "tab:blue", "-"), "neo-hooke": ("neo-Hooke", "tab:red", "--"), "hooke": ("Hooke", "tab:green", ":")}


def _save(fig, data, path):
    """Write the PNG and the figure's dataset (netCDF, same name) and close the figure."""
    if path is not None:
        path = pathlib.Path(path)
        fig.savefig(path, dpi=120)
        data.to_netcdf(path.with_suffix(".nc"))
        plt.close(fig)
    return fig


def _branch(data, i_alpha, i_rho, *names):
    """The points of one branch of a stacked figure dataset (nan padding removed)."""
    sel = data.isel(alpha=i_alpha, capillary_ratio=i_rho)
    keep = np.isfinite(sel.area_stretch.values)
    return [sel[name].values[keep] for name in names]


def fig3(data, path=None):
    """Normalised pressure of spheres vs lambda_A for Gibbs, neo-Hooke, Hooke at four alpha."""
    alphas = data.alpha.values
    fig, axes = plt.subplots(1, len(alphas), figsize=(15, 3.8), constrained_layout=True, sharey=False)
    grid = data.area_stretch.values
    for k, (ax, alpha) in enumerate(zip(axes, alphas)):
        for m, model in enumerate(data.model.values):
            name, colour, style = LAW_STYLES[model]
            ax.plot(grid, data.pressure.values[k, m], style, color=colour, label=name)
        ax.axhline(0, color="gray", lw=0.5)
        ax.set_title(rf"$\alpha$ = {alpha:g}")
        ax.set_xlabel(AREA_LABEL)
        ax.set_ylim(-1, max(2.0, 2 * alpha + 0.5) if alpha < 5 else 2.2 * alpha)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(PRESSURE_LABEL)
    axes[0].legend()
    fig.suptitle("Fig. 3: spherical droploons (paper Table 1, corrected Hooke row)")
    return _save(fig, data, path)


def fig4(data, path=None):
    """Critical stretch, stretch at maximum pressure and maximum pressure vs alpha (spheres)."""
    alphas = data.alpha.values
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), constrained_layout=True)
    for m, model in enumerate(data.model.values):
        name, colour, style = LAW_STYLES[model]
        axes[0].plot(alphas, data.critical_area_stretch.values[m], style, color=colour, label=name)
        axes[1].plot(alphas, data.max_pressure_area_stretch.values[m], style, color=colour, label=name)
        axes[2].plot(alphas, data.max_pressure.values[m], style, color=colour, label=name)
    for ax, label in zip(axes, (r"critical stretch $\lambda_{A,c}$", r"stretch at maximum pressure $\lambda_{A,m}$", r"$\Delta\hat P(\lambda_{A,m})$")):
        ax.set_xscale("log")
        ax.set_xlabel(r"elastocapillary number $\alpha$")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[1].set_yscale("log")
    axes[2].set_yscale("log")
    axes[0].legend()
    fig.suptitle("Fig. 4: characteristic features of spherical droploons")
    return _save(fig, data, path)


def fig6(data, path=None):
    """Neo-Hookean droploons on capillaries: shape equations vs sector and sphere formulas."""
    alphas, rhos = data.alpha.values, data.capillary_ratio.values
    fig, axes = plt.subplots(len(rhos), len(alphas), figsize=(16, 10), constrained_layout=True)
    for i, rho in enumerate(rhos):
        for j, alpha in enumerate(alphas):
            ax = axes[i, j]
            area, pressure = _branch(data, j, i, "area_stretch", "pressure")
            curves = data.isel(alpha=j, capillary_ratio=i)
            grid = curves.curve_area_stretch.values
            ax.plot(area, pressure, "o", ms=3, mfc="none", color="tab:blue", label="shape equations")
            ax.plot(grid, curves.sector_pressure.values, "-", color="tab:red", label="spherical sector")
            ax.plot(grid, curves.sphere_pressure.values, "-", color="gray", lw=0.8, label="sphere")
            ax.set_title(rf"$\alpha$ = {alpha:g}, $R_n/R_0$ = {rho:g}", fontsize=9)
            ax.grid(alpha=0.3)
            if i == len(rhos) - 1:
                ax.set_xlabel(AREA_LABEL)
            if j == 0:
                ax.set_ylabel(PRESSURE_LABEL)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Fig. 6: pressure-deformation relations of neo-Hookean droploons on capillaries")
    return _save(fig, data, path)


def fig7(data, path=None):
    """Stretch anisotropy and inhomogeneity along the branches (mean lambda_s/lambda_phi - 1, std of the stretches)."""
    alphas, rhos = data.alpha.values, data.capillary_ratio.values
    fig, axes = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)
    colours = dict(zip(rhos, ("tab:blue", "tab:orange", "tab:green")))
    styles = dict(zip(alphas, (":", "-.", "--", "-")))
    for j, alpha in enumerate(alphas):
        for i, rho in enumerate(rhos):
            area, mean, std_s, std_phi = _branch(data, j, i, "area_stretch", "mean_anisotropy", "std_lambda_s", "std_lambda_phi")
            ax = axes[0, 0] if alpha <= 0.5 else axes[0, 1]
            kw = dict(color=colours[rho], ls=styles[alpha], label=rf"$\alpha$={alpha:g}, $\rho$={rho:g}")
            ax.plot(area, mean, **kw)
            axes[1, 0].plot(area, std_s, **kw)
            axes[1, 1].plot(area, std_phi, **kw)
            crit = float(data.critical_area_stretch.values[j, i])
            if np.isfinite(crit):
                ax.plot([crit], [0.0], "D", color="tab:red", ms=5)
    titles = (r"$\langle\lambda_s/\lambda_\phi\rangle - 1$, $\alpha \leq 0.5$", r"$\langle\lambda_s/\lambda_\phi\rangle - 1$, $\alpha > 0.5$",
              r"std$_s(\lambda_s)$", r"std$_s(\lambda_\phi)$")
    for ax, title in zip(axes.ravel(), titles):
        ax.set_title(title)
        ax.set_xlabel(AREA_LABEL)
        ax.grid(alpha=0.3)
    axes[0, 1].legend(fontsize=7, ncol=2)
    fig.suptitle("Fig. 7: stretch anisotropy and inhomogeneity (red diamonds: critical stretches)")
    return _save(fig, data, path)


def fig8(data, path=None):
    """Stretch profiles of alpha = 10 droploons: lambda_s, lambda_phi, s vs s0 and the anisotropy zone."""
    fig, axes = plt.subplots(1, 4, figsize=(17, 4), constrained_layout=True)
    for i, (rho, colour) in enumerate(zip(data.capillary_ratio.values, ("tab:blue", "tab:orange", "tab:green"))):
        length = float(data.reference_length.values[i])
        for k, (area, style) in enumerate(zip(data.area_stretch.values, (":", "--", "-"))):
            prof = data.isel(capillary_ratio=i, area_stretch=k)
            keep = np.isfinite(prof.s0.values)
            s0, s, aniso = prof.s0.values[keep], prof.s.values[keep], prof.anisotropy.values[keep]
            x = s0 / length
            label = rf"$\rho$={rho:g}, $\lambda_A$={area:g}"
            axes[0].plot(x, prof.lambda_s.values[keep], style, color=colour, label=label)
            axes[1].plot(x, prof.lambda_phi.values[keep], style, color=colour)
            axes[2].plot(x, s / s[-1], style, color=colour)
            axes[3].semilogy(x, np.abs(aniso), style, color=colour)
            decay = float(prof.decay_length)
            axes[3].plot([1 - decay / length], [abs(float(aniso[-1])) / np.e], "o", color=colour)
    for ax, title in zip(axes, (r"$\lambda_s$", r"$\lambda_\phi$", r"$s/L$", r"$|\lambda_s/\lambda_\phi - 1|$ (dots: $s_0^*$)")):
        ax.set_xlabel(r"$s_0/L_0$")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[3].set_ylim(1e-5, 5)
    axes[0].legend(fontsize=7)
    fig.suptitle(rf"Fig. 8: stretch anisotropy of $\alpha$ = {data.attrs['alpha']:g} droploons")
    return _save(fig, data, path)


def fig9(data, path=None):
    """Anisotropy zone: s0*/rho, saturation of lambda_s^cap vs rho (paper: 1.47 rho^-1/3), and lambda_s^cap."""
    rhos = data.capillary_ratio.values
    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2), constrained_layout=True)
    for i, rho in enumerate(rhos):
        sel = data.isel(capillary_ratio=i)
        area = sel.area_stretch.values
        inflated = area > 1.001  # also drops the nan padding
        axes[0].plot(area[inflated], sel.decay_length.values[inflated] / rho, label=rf"$\rho$ = {rho:g}")
        axes[2].plot(area[inflated], sel.rim_lambda_s.values[inflated], label=rf"$\rho$ = {rho:g}")
    axes[1].loglog(rhos, data.lambda_s_cap_saturation.values, "o", label="shape equations (max over $\\lambda_A$)")
    axes[1].loglog(rhos, data.paper_saturation.values, "-", label=r"paper: $1.47\,\rho^{-1/3}$")
    axes[0].axhline(0.5, color="k", ls="--", label=r"paper bound $s_0^* \leq R_n/2$")
    axes[0].set(xlabel=AREA_LABEL, ylabel=r"$s_0^*/R_n$", title="decay length of the anisotropy")
    axes[1].set(xlabel=r"$R_n/R_0$", ylabel=r"saturated $\lambda_s^{cap}$", title="saturation at the capillary")
    axes[2].set(xlabel=AREA_LABEL, ylabel=r"$\lambda_s^{cap}$", title=rf"$\lambda_s^{{cap}}$ vs inflation ($\alpha$ = {data.attrs['alpha']:g})")
    axes[2].set_xscale("log")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 9: the anisotropy zone at the capillary")
    return _save(fig, data, path)


def fig10(data, path=None):
    """Relative error |1 - DeltaP_S/DeltaP| of the sphere law, over (rho, lambda_A), with the sector isolines |1 - f|."""
    alphas, rhos, areas = data.alpha.values, data.capillary_ratio.values, data.area_stretch.values
    fig, axes = plt.subplots(1, len(alphas), figsize=(17, 4), constrained_layout=True)
    iso = data.sector_error.values
    for k, (ax, alpha) in enumerate(zip(axes, alphas)):
        error = data.sphere_error.values[k]
        mesh = ax.pcolormesh(areas, rhos, np.log10(np.maximum(error, 1e-6)), vmin=-4, vmax=0, cmap="viridis", shading="nearest")
        cs = ax.contour(areas, rhos, iso, levels=[0.001, 0.01, 0.1], colors="white", linewidths=1)
        ax.clabel(cs, fmt={0.001: "0.1%", 0.01: "1%", 0.1: "10%"}, fontsize=7)
        ax.axvspan(areas[0], float(data.sphere_critical_area_stretch.values[k]), color="gray", alpha=0.5)
        ax.set(title=rf"$\alpha$ = {alpha:g}", xlabel=AREA_LABEL, ylabel=r"$R_n/R_0$")
    fig.colorbar(mesh, ax=axes, label=r"$\log_{10}|1 - \Delta\hat P_S/\Delta\hat P|$")
    fig.suptitle("Fig. 10: error of the sphere law for droploons on capillaries (white: sector isolines |1 - f|)")
    return _save(fig, data, path)


FIGURES = ("fig3", "fig4", "fig6", "fig7", "fig8", "fig9", "fig10")
BRANCH_FIGURES = ("fig6", "fig7")
"""figures drawn from the same twelve branches (traced once)"""


def all_figures(directory, only=None):
    """Write every figure (or those in ``only``) to ``directory`` as PNG + netCDF; returns the PNG paths."""
    from tqdm.auto import tqdm

    from analysis.paper import paper_branches

    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    wanted = [f for f in FIGURES if only is None or f in only]
    paths = []
    need_branches = bool(set(BRANCH_FIGURES) & set(wanted))
    bar = tqdm(total=len(wanted) + (len(ALPHAS) * len(RHOS) if need_branches else 0), desc="figures")
    branches = paper_branches(progress=lambda: bar.update(1)) if need_branches else None
    for name in wanted:
        path = directory / f"{name}.png"
        data = FIGURE_DATA[name](branches) if name in BRANCH_FIGURES else FIGURE_DATA[name]()
        globals()[name](data, path)
        paths.append(path)
        bar.update(1)
    bar.close()
    return paths
