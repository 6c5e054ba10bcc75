"""The paper's figures (Ginot et al., Soft Matter 2022), drawn from datasets.

Each ``figN(data, path=None)`` draws the dataset of :mod:`analysis.paper` (``FIGURE_DATA``)
and returns the figure; with ``path`` (``figN.png``) it writes the PNG, a PDF and the dataset
as netCDF beside it (``figN.pdf``, ``figN.nc``).  This module never calls the solvers:
``all_figures(directory)`` gets the data through :class:`analysis.paper.PaperData` and draws
them with a progress bar (``droploon figures``).  Figure numbers follow the paper; Surface
Evolver data (crosses in the paper) are not reproduced (no Surface Evolver here), the shape
equations take their place.  What each figure shows beside the paper: docs/figures.md.
"""
from __future__ import annotations

import pathlib
import sys
import time

import numpy as np
from matplotlib.collections import LineCollection
from matplotlib.colors import LogNorm, TwoSlopeNorm
from matplotlib.lines import Line2D
from matplotlib.ticker import FixedLocator, FuncFormatter, LogLocator, NullFormatter

from analysis.paper import ALPHAS, FIGURE_DATA, FULL, QUICK, RHOS, PaperData

from .style import (
    AREA_LABEL,
    COLUMN_WIDTH,
    CRITICAL_MARKER,
    PAGE_WIDTH,
    PRESSURE_LABEL,
    RHO_LABEL,
    alpha_colour,
    alpha_style,
    plot_stability,
    plt,
    rho_colour,
    smooth_curve,
)

__all__ = ["fig3", "fig4", "fig5", "fig6", "fig7", "fig8", "fig9", "fig10", "all_figures", "FIGURES", "ALPHAS", "RHOS"]

LAW_STYLES = {"gibbs": ("Gibbs", "tab:blue", "--"), "neo-hooke": ("neo-Hooke", "black", "-"), "hooke": ("Hooke", "tab:green", ":")}
PLAIN = FuncFormatter(lambda v, _: f"{v:g}")
"""tick labels 0.5, 1, 2, 10 (not 10^0) on log axes"""


def _plain_log(ax, axis="x", subs=(1.0, 2.0, 5.0)):
    """Log axis with ticks at 1, 2, 5 x 10^k labelled plainly."""
    target = ax.xaxis if axis == "x" else ax.yaxis
    target.set_major_locator(LogLocator(base=10, subs=subs))
    target.set_major_formatter(PLAIN)
    target.set_minor_formatter(NullFormatter())


def _save(fig, data, path):
    """Write the PNG, the PDF and the figure's dataset (netCDF, same name) and close the figure."""
    if path is not None:
        path = pathlib.Path(path)
        fig.savefig(path)
        fig.set_layout_engine("none")  # keep the layout of the PNG: computed once
        fig.savefig(path.with_suffix(".pdf"))
        data.to_netcdf(path.with_suffix(".nc"))
        plt.close(fig)
    return fig


def _branch(data, i_alpha, i_rho, *names):
    """The points of one branch of a stacked figure dataset (nan padding removed)."""
    sel = data.isel(alpha=i_alpha, capillary_ratio=i_rho)
    keep = np.isfinite(sel.area_stretch.values)
    return [sel[name].values[keep] for name in names]


def _alpha_rho_handles(alphas, rhos):
    """Legend entries: colours of Rn/R0, line styles of alpha."""
    handles = [Line2D([], [], color=rho_colour(r), label=rf"$R_n/R_0$ = {r:g}") for r in rhos]
    return handles + [Line2D([], [], color="0.3", ls=alpha_style(a), label=rf"$\alpha$ = {a:g}") for a in alphas]


# ---------------------------------------------------------------------------------------- Fig. 3
def fig3(data, path=None):
    """Normalised pressure of spheres vs lambda_A for Gibbs, neo-Hooke, Hooke at four alpha (DeltaP_hat >= 0 only).

    Numerical points: the neo-Hookean shape equations on the smallest capillary of the sweep.
    """
    alphas = data.alpha.values
    fig, axes = plt.subplots(1, len(alphas), figsize=(PAGE_WIDTH, 2.0), constrained_layout=True)
    grid = data.area_stretch.values
    for k, (ax, alpha) in enumerate(zip(np.atleast_1d(axes), alphas)):
        top = 0.0
        for m, model in enumerate(data.model.values):
            name, colour, style = LAW_STYLES[str(model)]
            p = data.pressure.values[k, m]
            shown = np.where(p >= 0, p, np.nan)  # the paper stays out of the buckling range DeltaP < 0
            ax.plot(grid, shown, style, color=colour, label=name)
            top = max(top, float(np.nanmax(np.where(grid <= 3.0, shown, np.nan))))
        if "numerical_pressure" in data:
            p = data.numerical_pressure.values[k]
            ok = np.isfinite(p) & (p >= 0)
            if ok.any():
                rho = data.attrs["numerical_capillary_ratio"]
                ax.plot(data.numerical_area_stretch.values[ok], p[ok], "o", mfc="none", color="tab:red", ms=3,
                        label=rf"shape eqs., $R_n/R_0$ = {rho:g}")
        ax.set(title=rf"$\alpha$ = {alpha:g}", xlabel=AREA_LABEL, xlim=(grid[0], grid[-1]), ylim=(0, 1.1 * top))
        ax.grid(alpha=0.3)
    np.atleast_1d(axes)[0].set_ylabel(PRESSURE_LABEL)
    handles, labels = np.atleast_1d(axes)[-1].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), frameon=False)
    return _save(fig, data, path)


# ---------------------------------------------------------------------------------------- Fig. 4
FIG4_LIMITS = {"max_pressure_area_stretch": (0.1, 10.0), "max_pressure": (0.8, 30.0)}
"""y ranges of panels (b), (c): those of neo-Hooke; the Gibbs values leave them (1e-43 ... 1e19 over alpha)"""


def fig4(data, path=None):
    """Critical stretch, stretch at maximum pressure and maximum pressure vs alpha (spheres; points: on capillaries)."""
    alphas = data.alpha.values
    fig, axes = plt.subplots(1, 3, figsize=(PAGE_WIDTH, 2.2), constrained_layout=True)
    names = ("critical_area_stretch", "max_pressure_area_stretch", "max_pressure")
    labels = (r"$\lambda_{A,c}$", r"$\lambda_{A,m}$", r"$\Delta\hat P(\lambda_{A,m})$")
    for m, model in enumerate(data.model.values):
        name, colour, style = LAW_STYLES[str(model)]
        for ax, var in zip(axes, names):
            ax.plot(alphas, data[var].values[m], style, color=colour, label=name)
    if "capillary_critical_area_stretch" in data:
        markers = dict(zip(data.capillary_ratio.values, ("o", "s", "^")))
        for i, rho in enumerate(data.capillary_ratio.values):
            for ax, var in zip(axes, names):
                ax.plot(data.capillary_alpha.values, data[f"capillary_{var}"].values[i], markers.get(rho, "o"), mfc="none",
                        color=rho_colour(rho), ms=4, label=rf"neo-Hooke, $R_n/R_0$ = {rho:g}")
    for ax, label, var in zip(axes, labels, names):
        ax.set_xscale("log")
        _plain_log(ax, "x", subs=(1.0,))
        ax.set(xlabel=r"$\alpha$", ylabel=label, xlim=(alphas.min(), alphas.max()))
        ax.grid(alpha=0.3)
        if var in FIG4_LIMITS:
            ax.set_yscale("log")
            ax.set_ylim(*FIG4_LIMITS[var])
            _plain_log(ax, "y")
    axes[0].set_ylim(0, 1.02)
    axes[1].axhline(1.0, color="0.6", lw=0.6)
    axes[1].text(0.03, 0.04, r"Gibbs: $\lambda_{A,m} = e^{2 - 1/\alpha}$" "\n" r"($10^{-43}$ at $\alpha$ = 0.01)", transform=axes[1].transAxes,
                 fontsize=6, color="tab:blue")
    gibbs = data.max_pressure.sel(model="gibbs").values
    axes[2].text(0.03, 0.96, rf"Gibbs: {np.nanmax(gibbs):.1e} at $\alpha$ = {alphas[int(np.nanargmax(gibbs))]:g}", transform=axes[2].transAxes,
                 fontsize=6, color="tab:blue", va="top")
    for ax, tag in zip(axes, "abc"):
        ax.set_title(f"({tag})", loc="left")
    handles, labels = axes[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=len(labels), frameon=False)
    return _save(fig, data, path)


# ---------------------------------------------------------------------------------------- Fig. 5
def fig5(data, path=None):
    """Contours (r, z) of neo-Hookean droploons at several lambda_A (columns) for a few Rn/R0 (rows), coloured by lambda_s/lambda_phi."""
    rhos, areas = data.capillary_ratio.values, data.area_stretch.values
    ratio = data.stretch_ratio.values
    finite = ratio[np.isfinite(ratio)]
    norm = TwoSlopeNorm(vcenter=1.0, vmin=min(float(finite.min()), 0.999), vmax=max(float(finite.max()), 1.001))
    fig, axes = plt.subplots(len(rhos), len(areas), figsize=(COLUMN_WIDTH * 1.4, COLUMN_WIDTH * 1.55), sharex=True, sharey=True,
                             constrained_layout=True, squeeze=False)
    zmax = float(np.nanmax(data.z.values))
    rmax = float(np.nanmax(data.r.values))
    line = None
    for i, rho in enumerate(rhos):
        for j, area in enumerate(areas):
            ax = axes[i, j]
            sel = data.isel(capillary_ratio=i, area_stretch=j)
            keep = np.isfinite(sel.r.values)
            r, z, q = sel.r.values[keep], sel.z.values[keep], sel.stretch_ratio.values[keep]
            for sign in (1.0, -1.0):
                pts = np.column_stack([sign * r, z])
                segs = np.stack([pts[:-1], pts[1:]], axis=1)
                line = LineCollection(segs, cmap="coolwarm", norm=norm, linewidths=2.4)
                line.set_array(0.5 * (q[:-1] + q[1:]))
                ax.add_collection(line)
            rim = z[-1]
            for sign in (1.0, -1.0):  # the capillary: a tube of outer radius Rn above the rim
                ax.fill_between([sign * rho, sign * (rho - 0.06)], rim, zmax + 0.6, color="0.55", lw=0)
            ax.set_aspect("equal")
            ax.set(xlim=(-1.05 * rmax, 1.05 * rmax), ylim=(-0.1, zmax + 0.6))
            ax.tick_params(length=2)
            if i == 0:
                ax.set_title(rf"$\lambda_A$ = {area:g}")
            if j == 0:
                ax.set_ylabel(rf"$R_n/R_0$ = {rho:g}" "\n" r"$z/R_0$")
            if i == len(rhos) - 1:
                ax.set_xlabel(r"$r/R_0$")
            ax.text(0.03, 0.03, rf"$\Delta\hat P$ = {float(sel.pressure):.3g}", transform=ax.transAxes, fontsize=6)
    fig.colorbar(line, ax=axes, label=r"$\lambda_s/\lambda_\phi$", shrink=0.6)
    fig.suptitle(rf"neo-Hookean droploons, $\alpha$ = {data.attrs['alpha']:g}", fontsize=8)
    return _save(fig, data, path)


# ---------------------------------------------------------------------------------------- Fig. 6
def fig6(data, path=None):
    """Neo-Hookean droploons on capillaries: shape equations (unstable under pressure control: dashed) vs sector and sphere."""
    alphas, rhos = data.alpha.values, data.capillary_ratio.values
    fig, axes = plt.subplots(len(rhos), len(alphas), figsize=(PAGE_WIDTH, 1.55 * len(rhos) + 0.5), constrained_layout=True, squeeze=False)
    for i, rho in enumerate(rhos):
        for j, alpha in enumerate(alphas):
            ax = axes[i, j]
            area, pressure = _branch(data, j, i, "area_stretch", "pressure")
            stable = (_branch(data, j, i, "stable_pressure_control")[0] > 0.5) if "stable_pressure_control" in data else np.ones(area.size, bool)
            curves = data.isel(alpha=j, capillary_ratio=i)
            grid = curves.curve_area_stretch.values
            ax.plot(grid, curves.sphere_pressure.values, "-", color="0.6", lw=0.8)
            ax.plot(grid, curves.sector_pressure.values, "-", color="tab:red", lw=0.9)
            plot_stability(ax, area, pressure, stable, alpha_colour(alpha), lw=0.9)
            pick = np.unique(np.linspace(0, area.size - 1, min(area.size, 25)).astype(int))
            ax.plot(area[pick], pressure[pick], "o", ms=2.5, mfc="none", color=alpha_colour(alpha), mew=0.7)
            top = float(np.nanmax(pressure))
            ax.set_ylim(0, 1.15 * top)
            ax.set_xlim(0.95 * float(np.nanmin(area)), float(np.nanmax(area)) * 1.02)
            ax.grid(alpha=0.3)
            ax.text(0.97, 0.06, rf"$\alpha$ = {alpha:g}, $R_n/R_0$ = {rho:g}", transform=ax.transAxes, ha="right", fontsize=6.5)
            if i == len(rhos) - 1:
                ax.set_xlabel(AREA_LABEL)
            if j == 0:
                ax.set_ylabel(PRESSURE_LABEL)
    handles = [Line2D([], [], color="0.2", marker="o", mfc="none", ms=3, label="shape equations, stable under pressure control"),
               Line2D([], [], color="0.2", ls="--", label="shape equations, unstable under pressure control"),
               Line2D([], [], color="tab:red", label="spherical sector, Eq. (PressureDefNeedle)"),
               Line2D([], [], color="0.6", label="sphere, Table 1")]
    fig.legend(handles=handles, loc="outside lower center", ncol=2, fontsize=6.5, frameon=False)
    return _save(fig, data, path)


# ---------------------------------------------------------------------------------------- Fig. 7
def fig7(data, path=None):
    """Stretch anisotropy and inhomogeneity along the branches; red diamonds: lambda_A,c at the ends of the computed curves."""
    alphas, rhos = data.alpha.values, data.capillary_ratio.values
    fig, axes = plt.subplots(2, 2, figsize=(PAGE_WIDTH, 4.4), constrained_layout=True)
    panels = {"a": axes[0, 0], "b": axes[0, 1], "c": axes[1, 0], "d": axes[1, 1]}
    for j, alpha in enumerate(alphas):
        for i, rho in enumerate(rhos):
            area, mean, std_s, std_phi = _branch(data, j, i, "area_stretch", "mean_anisotropy", "std_lambda_s", "std_lambda_phi")
            top = panels["a"] if alpha <= 0.5 else panels["b"]
            kw = dict(color=rho_colour(rho), ls=alpha_style(alpha))
            for ax, y in ((top, mean), (panels["c"], std_s), (panels["d"], std_phi)):
                ax.plot(*smooth_curve(area, y), **kw)
            crit = float(data.critical_area_stretch.values[j, i])
            if np.isfinite(crit):
                for ax, name in ((top, "mean_anisotropy"), (panels["c"], "std_lambda_s"), (panels["d"], "std_lambda_phi")):
                    ax.plot([crit], [float(data[f"end_{name}"].values[j, i])], **CRITICAL_MARKER)
    labels = {"a": (r"$\langle\lambda_s/\lambda_\phi\rangle - 1$", r"(a) $\alpha \leq 0.5$"),
              "b": (r"$\langle\lambda_s/\lambda_\phi\rangle - 1$", r"(b) $\alpha > 0.5$"),
              "c": (r"std$_s(\lambda_s)$", "(c)"), "d": (r"std$_s(\lambda_\phi)$", "(d)")}
    for key, ax in panels.items():
        ax.set(xlabel=AREA_LABEL, ylabel=labels[key][0])
        ax.set_title(labels[key][1], loc="left")
        ax.axhline(0, color="0.6", lw=0.5)
        ax.grid(alpha=0.3)
    small, large = [a for a in alphas if a <= 0.5], [a for a in alphas if a > 0.5]
    crit_handle = Line2D([], [], label=r"$\lambda_{A,c}$ (end of the curve)", **CRITICAL_MARKER)
    for ax, group in ((panels["a"], small), (panels["b"], large)):
        if group:
            ax.legend(handles=_alpha_rho_handles(group, rhos) + [crit_handle], loc="best", ncol=2)
    panels["c"].legend(handles=[Line2D([], [], color="0.3", ls=alpha_style(a), label=rf"$\alpha$ = {a:g}") for a in alphas],
                       loc="upper center")
    return _save(fig, data, path)


# ---------------------------------------------------------------------------------------- Fig. 8
def fig8(data, path=None):
    """Stretch profiles of alpha = 10 droploons at lambda_A below/above/far above lambda_A^dagger; dots: s0*, diamonds: 1.47 rho^(-1/3)."""
    fig, axes = plt.subplots(2, 2, figsize=(PAGE_WIDTH, 4.4), constrained_layout=True)
    ax_s, ax_phi, ax_arc, ax_an = axes.ravel()
    styles = dict(zip(data.stretch.values, (":", "--", "-")))
    for i, rho in enumerate(data.capillary_ratio.values):
        colour = rho_colour(rho)
        length = float(data.reference_length.values[i])
        for k, kind in enumerate(data.stretch.values):
            prof = data.isel(capillary_ratio=i, stretch=k)
            keep = np.isfinite(prof.s0.values)
            s0, s, aniso = prof.s0.values[keep], prof.s.values[keep], prof.anisotropy.values[keep]
            x = s0 / length
            ys = (prof.lambda_s.values[keep], prof.lambda_phi.values[keep], s / s[-1], np.abs(aniso))
            x_star = 1.0 - float(prof.s0_star) / length
            for ax, y in zip((ax_s, ax_phi, ax_arc, ax_an), ys):
                ax.plot(x, y, styles[kind], color=colour)
                if np.isfinite(x_star) and 0 <= x_star <= 1:
                    ax.plot([x_star], [np.interp(x_star, x, y)], "o", color=colour, ms=3.5, zorder=5)
        saturated = float(data.paper_saturation.values[i])
        ax_s.plot([1.0], [saturated], "D", color="tab:red", ms=4, zorder=6, clip_on=False)
        ax_an.plot([1.0], [saturated - 1.0], "D", color="tab:red", ms=4, zorder=6, clip_on=False)
    ax_an.set_yscale("log")
    ax_an.set_ylim(1e-4, None)
    for ax in (ax_s, ax_phi):  # the apex stretches reach 14: log scale keeps the rim readable
        ax.set_yscale("log")
        _plain_log(ax, "y", subs=(1.0, 1.5, 2.0, 3.0, 5.0, 7.0))
    titles = ((ax_s, r"$\lambda_s$", "(a)"), (ax_phi, r"$\lambda_\phi$", "(b)"), (ax_arc, r"$s/L$", "(c)"),
              (ax_an, r"$|\lambda_s/\lambda_\phi - 1|$", "(d)"))
    for ax, ylabel, tag in titles:
        ax.set(xlabel=r"$s_0/L_0$", ylabel=ylabel, xlim=(0, 1.02))
        ax.set_title(tag, loc="left")
        ax.grid(alpha=0.3)
    ax_arc.plot([0, 1], [0, 1], color="0.6", lw=0.5)
    handles = [Line2D([], [], color=rho_colour(r), label=rf"$R_n/R_0$ = {r:g}: " + ", ".join(
        f"{a:.3g}" for a in data.area_stretch.values[i])) for i, r in enumerate(data.capillary_ratio.values)]
    handles += [Line2D([], [], color="0.3", ls=styles[k], label=lab) for k, lab in zip(
        data.stretch.values, (r"$\lambda_A = (\lambda_A^\dagger)^{1/2} < \lambda_A^\dagger$", r"$\lambda_A = 1.5\,\lambda_A^\dagger$",
                              r"$\lambda_A = 5\,\lambda_A^\dagger \gg \lambda_A^\dagger$"))]
    handles += [Line2D([], [], marker="o", color="0.3", ls="none", label=r"$s_0^*$ (from the rim)"),
                Line2D([], [], marker="D", color="tab:red", ls="none", label=r"$1.47\,(R_n/R_0)^{-1/3}$")]
    fig.legend(handles=handles, loc="outside lower center", ncol=4, fontsize=6, frameon=False)
    fig.suptitle(r"$\alpha$ = " + f"{data.attrs['alpha']:g}; " + r"$\lambda_A^\dagger$ = " + ", ".join(
        f"{d:.3g}" for d in data.dagger_area_stretch.values) + r" for $R_n/R_0$ = " + ", ".join(
        f"{r:g}" for r in data.capillary_ratio.values), fontsize=7)
    return _save(fig, data, path)


# ---------------------------------------------------------------------------------------- Fig. 9
def fig9(data, path=None):
    """The anisotropy zone (alpha = 10): s0*/Rn, the saturation of lambda_s^cap vs rho, lambda_s^cap(lambda_A), and the Q map."""
    rhos, areas = data.capillary_ratio.values, data.area_stretch.values
    fig, axes = plt.subplots(2, 2, figsize=(PAGE_WIDTH, 5.0), constrained_layout=True)
    ax_a, ax_b, ax_c, ax_d = axes.ravel()
    for i, rho in enumerate(rhos):
        sel = data.isel(capillary_ratio=i)
        colour = rho_colour(rho)
        ok = np.isfinite(sel.s0_star.values)
        ax_a.plot(areas[ok], sel.s0_star.values[ok] / rho, "-o", ms=2, color=colour, label=rf"{rho:g}")
        ok = np.isfinite(sel.lambda_s_cap.values)
        ax_c.plot(areas[ok], sel.lambda_s_cap.values[ok], "-o", ms=2, color=colour)
        dagger = float(sel.dagger_area_stretch)
        if np.isfinite(dagger):
            ax_c.plot([dagger], [np.interp(dagger, areas[ok], sel.lambda_s_cap.values[ok])], **{**CRITICAL_MARKER, "color": colour,
                                                                                              "mec": "black", "mew": 0.5})
    ax_a.axhline(0.5, color="k", ls="--", lw=0.8)
    ax_a.text(0.98, 0.49, r"paper's bound $s_0^* \leq R_n/2$", transform=ax_a.get_yaxis_transform(), ha="right", va="top", fontsize=6.5)
    ax_a.set(xlabel=AREA_LABEL, ylabel=r"$s_0^*/R_n$", xscale="log", ylim=(0, 0.6))
    ax_a.legend(title=RHO_LABEL, ncol=4, loc="lower left", fontsize=6, title_fontsize=6.5)
    sat = data.lambda_s_cap_saturation.values
    ax_b.plot(rhos, sat, "o", color="black", mfc="none", label=r"largest $\lambda_s^{cap}$ (shape equations)")
    fine = np.geomspace(rhos.min(), rhos.max(), 50)
    ax_b.plot(fine, 1.47 * fine ** (-1.0 / 3.0), "-", color="tab:red", label=r"paper: $1.47\,(R_n/R_0)^{-1/3}$")
    c, beta = data.attrs["fit_prefactor"], data.attrs["fit_exponent"]
    if np.isfinite(c):
        ax_b.plot(fine, c * fine ** beta, "--", color="0.4",
                  label=rf"fit: ${c:.2f}\,(R_n/R_0)^{{{beta:.2f}}}$")
    ax_b.set(xlabel=RHO_LABEL, ylabel=r"saturated $\lambda_s^{cap}$", xscale="log", yscale="log")
    ax_b.legend(loc="upper right")
    ax_c.set(xlabel=AREA_LABEL, ylabel=r"$\lambda_s^{cap}$", xscale="log")
    ax_c.plot([], [], **{**CRITICAL_MARKER, "color": "white", "mec": "black", "mew": 0.5},
              label=rf"$\lambda_A^\dagger$: {data.attrs['saturation_fraction']:g} of the saturation")
    ax_c.legend(loc="lower right")
    for ax in (ax_a, ax_b, ax_c):
        _plain_log(ax, "x")
        ax.grid(alpha=0.3)
    ticks = [t for t in (1.25, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0) if np.nanmin(sat) * 0.9 <= t <= np.nanmax(sat) * 1.1]
    ax_b.yaxis.set_major_locator(FixedLocator(ticks))
    ax_b.yaxis.set_major_formatter(PLAIN)
    ax_b.yaxis.set_minor_formatter(NullFormatter())
    # (d) the Q map: colour = full solutions, black lines = the paper's interpolated regime formulas
    q = data.Q.transpose("capillary_ratio", "area_stretch").values
    paper = data.paper_q_interpolated.transpose("capillary_ratio", "area_stretch").values
    finite = q[np.isfinite(q)]
    levels = np.round(np.linspace(0.0, float(finite.max()) if finite.size else 0.1, 8), 3)
    cf = ax_d.contourf(areas, rhos, np.ma.masked_invalid(q), levels=levels, cmap="viridis")
    cs = ax_d.contour(areas, rhos, paper, levels=levels[1:-1], colors="black", linewidths=0.7)
    ax_d.clabel(cs, fontsize=6, fmt="%.3g")
    ax_d.plot(data.dagger_area_stretch.values, rhos, "D-", color="white", mec="black", ms=3, lw=0.8)
    ax_d.plot(data.paper_formula_dagger_area_stretch.values, rhos, ":", color="tab:red", lw=1.2)
    fig.colorbar(cf, ax=ax_d, label=r"$Q$ (shape equations)")
    ax_d.set(xlabel=AREA_LABEL, ylabel=RHO_LABEL, xscale="log", xlim=(areas.min(), areas.max()))
    _plain_log(ax_d, "x")
    fig.legend(handles=[Line2D([], [], color="black", lw=0.7, label="(d) paper's Q: Eqs. (QLargeLambda), (anisotropyQuantifier) blended"),
                        Line2D([], [], color="white", mec="black", marker="D", ms=3, lw=0.8, label=r"(c, d) $\lambda_A^\dagger$ (computed)"),
                        Line2D([], [], color="tab:red", ls=":", label=r"(d) paper's $\lambda_A^\dagger = (1.47 (R_n/R_0)^{-1/3})^{3/2}$")],
               loc="outside lower center", ncol=3, fontsize=6, frameon=False)
    for ax, tag in zip((ax_a, ax_b, ax_c, ax_d), "abcd"):
        ax.set_title(f"({tag})", loc="left")
    return _save(fig, data, path)


# ---------------------------------------------------------------------------------------- Fig. 10
def fig10(data, path=None):
    """|1 - DeltaP_S/DeltaP| of the sphere law from exact solves on the grid; grey: below each branch's lambda_A,c."""
    alphas, rhos, areas = data.alpha.values, data.capillary_ratio.values, data.area_stretch.values
    fig, axes = plt.subplots(1, len(alphas), figsize=(PAGE_WIDTH, 2.3), constrained_layout=True, sharey=True, squeeze=False)
    axes = axes[0]
    iso = data.sector_error_fine.transpose("fine_capillary_ratio", "fine_area_stretch").values
    fine_r, fine_a = data.fine_capillary_ratio.values, data.fine_area_stretch.values
    norm = LogNorm(vmin=1e-4, vmax=1.0)
    mesh = None
    for k, (ax, alpha) in enumerate(zip(axes, alphas)):
        error = data.sphere_error.isel(alpha=k).transpose("capillary_ratio", "area_stretch").values
        critical = data.grey_area_stretch.isel(alpha=k).values if "grey_area_stretch" in data else data.critical_area_stretch.isel(alpha=k).values
        ax.set_facecolor("white")  # white: no solution (none in these grids)
        mesh = ax.pcolormesh(areas, rhos, np.ma.masked_invalid(np.clip(error, 1e-4, 1.0)), norm=norm, cmap="magma_r", shading="nearest")
        ok = np.isfinite(critical)
        ax.fill_betweenx(rhos[ok], areas.min() - 1, critical[ok], color="0.72", lw=0, zorder=2)
        ax.plot(critical[ok], rhos[ok], color="0.3", lw=0.8, zorder=3)
        cs = ax.contour(fine_a, fine_r, iso, levels=[0.001, 0.01, 0.1], colors="tab:cyan", linewidths=0.8, zorder=4)
        ax.clabel(cs, fmt={0.001: "0.1%", 0.01: "1%", 0.1: "10%"}, fontsize=5.5)
        ax.set(title=rf"$\alpha$ = {alpha:g}", xlabel=AREA_LABEL, xlim=(areas.min(), areas.max()), ylim=(rhos.min(), rhos.max()))
    axes[0].set_ylabel(RHO_LABEL)
    fig.colorbar(mesh, ax=list(axes), label=r"$|1 - \Delta\hat P_S/\Delta\hat P|$", fraction=0.05)
    return _save(fig, data, path)


def _draw(name: str, data, path):
    """Draw and write one figure (runs in a worker of the pool); returns its wall and CPU times (s)."""
    started, cpu = time.perf_counter(), time.process_time()
    DRAW[name](data, path)
    return time.perf_counter() - started, time.process_time() - cpu


FIGURES = ("fig5", "fig3", "fig4", "fig6", "fig7", "fig10", "fig8", "fig9")
"""in the order they are made (fig5 needs no shared computation)"""
DRAW = {"fig3": fig3, "fig4": fig4, "fig5": fig5, "fig6": fig6, "fig7": fig7, "fig8": fig8, "fig9": fig9, "fig10": fig10}


def all_figures(directory, only=None, quick: bool = False, workers=None, progress: bool = True, timings=None):
    """Write every figure (or those in ``only``) to ``directory`` as PNG, PDF and netCDF; returns the PNG paths.

    ``quick``: the coarse grids :data:`analysis.paper.QUICK`.  The shared computations start at
    once on the pool; each figure's data is made here as soon as its share is ready, and drawn
    in the pool.  ``timings``: a dict that receives the wall times (s) ``figN:data`` (waiting
    for the shared computations included), ``figN:draw`` (in a worker) and ``shared:capillary``,
    ``shared:zone``, and the CPU times ``figN:draw_cpu``, ``shared:capillary_cpu`` (sum over
    the branches), ``shared:zone_cpu``.  The progress bar (tqdm, on stderr) names the step under way.
    """
    from tqdm.auto import tqdm

    unknown = sorted(set(only or ()) - set(FIGURES))
    if unknown:
        raise ValueError(f"unknown figure(s) {unknown}; choose from {list(FIGURES)}")
    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    wanted = [f for f in FIGURES if only is None or f in only]
    paths = [directory / f"{name}.png" for name in wanted]
    bar = tqdm(total=2 * len(wanted), desc="figures", unit="step", file=sys.stderr, disable=not progress)
    with PaperData(QUICK if quick else FULL, workers=workers) as source:
        source.prefetch(wanted)
        drawings = {}
        for name, path in zip(wanted, paths):  # data in this process (waiting for the pool), drawing in the pool
            bar.set_postfix_str(f"data of {name}")
            started = time.perf_counter()
            data = source.data(name)
            if timings is not None:
                timings[f"{name}:data"] = time.perf_counter() - started
            drawings[name] = source.executor.submit(_draw, name, data, path)
            bar.update(1)
        for name, future in drawings.items():
            bar.set_postfix_str(f"drawing {name}")
            elapsed, cpu = future.result()
            if timings is not None:
                timings[f"{name}:draw"] = elapsed
                timings[f"{name}:draw_cpu"] = cpu
            bar.update(1)
        if timings is not None:
            timings.update({f"shared:{k}": v for k, v in source.elapsed.items()})
            timings.update({f"shared:{k}_cpu": v for k, v in source.cpu.items()})
    bar.close()
    assert set(DRAW) == set(FIGURE_DATA)
    return paths
