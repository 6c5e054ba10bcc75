"""The paper's figures, regenerated from the package (Ginot et al., Soft Matter 2022).

Each ``figN(path, ...)`` computes what it needs with ``shells``/``analysis`` and writes a PNG.
``all_figures(directory)`` runs them all with a progress bar (``droploon figures``).
Figure numbers follow the paper; Surface Evolver data (crosses in the paper) are not
reproduced (no Surface Evolver here), the shape equations take their place.
"""
from __future__ import annotations

import pathlib

import numpy as np

from .style import AREA_LABEL, PRESSURE_LABEL, plt

__all__ = ["fig3", "fig4", "fig6", "fig7", "fig8", "fig9", "fig10", "all_figures", "FIGURES"]

ALPHAS = (0.1, 0.5, 1.0, 10.0)
RHOS = (0.1, 0.5, 0.9)
LAW_STYLES = {"gibbs": ("Gibbs", "tab:blue", "-"), "neo-hooke": ("neo-Hooke", "tab:red", "--"), "hooke": ("Hooke", "tab:green", ":")}


def _laws(alpha):
    import shells

    return [shells.Gibbs(alpha=alpha), shells.NeoHooke(alpha=alpha), shells.Hooke(alpha=alpha)]


def _save(fig, path):
    fig.savefig(path, dpi=120)
    plt.close(fig)


def fig3(path):
    """Normalised pressure of spheres vs lambda_A for Gibbs, neo-Hooke, Hooke at four alpha."""
    from shells import analytic

    fig, axes = plt.subplots(1, 4, figsize=(15, 3.8), constrained_layout=True, sharey=False)
    grid = np.linspace(0.3, 4.0, 600)
    for ax, alpha in zip(axes, ALPHAS):
        for law in _laws(alpha):
            name, colour, style = LAW_STYLES[law.name]
            ax.plot(grid, analytic.sphere_pressure(law, grid), style, color=colour, label=name)
        ax.axhline(0, color="gray", lw=0.5)
        ax.set_title(rf"$\alpha$ = {alpha:g}")
        ax.set_xlabel(AREA_LABEL)
        ax.set_ylim(-1, max(2.0, 2 * alpha + 0.5) if alpha < 5 else 2.2 * alpha)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel(PRESSURE_LABEL)
    axes[0].legend()
    fig.suptitle("Fig. 3: spherical droploons (paper Table 1, corrected Hooke row)")
    _save(fig, path)


def fig4(path):
    """Critical stretch, stretch at maximum pressure and maximum pressure vs alpha (spheres)."""
    import shells
    from shells import analytic

    alphas = np.logspace(-2, 2, 200)
    fig, axes = plt.subplots(1, 3, figsize=(14, 3.8), constrained_layout=True)
    for cls in (shells.Gibbs, shells.NeoHooke, shells.Hooke):
        laws = [cls(alpha=a) for a in alphas]
        name, colour, style = LAW_STYLES[laws[0].name]
        axes[0].plot(alphas, [analytic.sphere_critical_area_stretch(l) for l in laws], style, color=colour, label=name)
        axes[1].plot(alphas, [analytic.sphere_max_pressure_area_stretch(l) for l in laws], style, color=colour, label=name)
        axes[2].plot(alphas, [analytic.sphere_max_pressure(l) for l in laws], style, color=colour, label=name)
    for ax, label in zip(axes, (r"critical stretch $\lambda_{A,c}$", r"stretch at maximum pressure $\lambda_{A,m}$", r"$\Delta\hat P(\lambda_{A,m})$")):
        ax.set_xscale("log")
        ax.set_xlabel(r"elastocapillary number $\alpha$")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
    axes[1].set_yscale("log")
    axes[2].set_yscale("log")
    axes[0].legend()
    fig.suptitle("Fig. 4: characteristic features of spherical droploons")
    _save(fig, path)


def _branches(progress=None, stretch_max=4.0):
    import shells

    out = {}
    for alpha in ALPHAS:
        for rho in RHOS:
            out[(alpha, rho)] = shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=stretch_max).dataset
            if progress:
                progress()
    return out


def fig6(path, branches):
    """Neo-Hookean droploons on capillaries: shape equations vs sector and sphere formulas."""
    import shells
    from shells import analytic

    fig, axes = plt.subplots(len(RHOS), len(ALPHAS), figsize=(16, 10), constrained_layout=True)
    for i, rho in enumerate(RHOS):
        for j, alpha in enumerate(ALPHAS):
            ax = axes[i, j]
            ds = branches[(alpha, rho)]
            law = shells.NeoHooke(alpha=alpha)
            grid = np.linspace(float(ds.area_stretch.min()), 4.0, 300)
            ax.plot(ds.area_stretch, ds.pressure, "o", ms=3, mfc="none", color="tab:blue", label="shape equations")
            ax.plot(grid, analytic.sector_pressure(law, rho, grid), "-", color="tab:red", label="spherical sector")
            ax.plot(grid, analytic.sphere_pressure(law, grid), "-", color="gray", lw=0.8, label="sphere")
            ax.set_title(rf"$\alpha$ = {alpha:g}, $R_n/R_0$ = {rho:g}", fontsize=9)
            ax.grid(alpha=0.3)
            if i == len(RHOS) - 1:
                ax.set_xlabel(AREA_LABEL)
            if j == 0:
                ax.set_ylabel(PRESSURE_LABEL)
    axes[0, 0].legend(fontsize=8)
    fig.suptitle("Fig. 6: pressure-deformation relations of neo-Hookean droploons on capillaries")
    _save(fig, path)


def fig7(path, branches):
    """Stretch anisotropy and inhomogeneity along the branches (mean lambda_s/lambda_phi - 1, std of the stretches)."""
    import analysis

    fig, axes = plt.subplots(2, 2, figsize=(12, 8), constrained_layout=True)
    colours = dict(zip(RHOS, ("tab:blue", "tab:orange", "tab:green")))
    styles = dict(zip(ALPHAS, (":", "-.", "--", "-")))
    for (alpha, rho), ds in branches.items():
        an = analysis.anisotropy_dataset(ds)
        ax = axes[0, 0] if alpha <= 0.5 else axes[0, 1]
        kw = dict(color=colours[rho], ls=styles[alpha], label=rf"$\alpha$={alpha:g}, $\rho$={rho:g}")
        ax.plot(an.area_stretch, an.mean_anisotropy, **kw)
        axes[1, 0].plot(an.area_stretch, an.std_lambda_s, **kw)
        axes[1, 1].plot(an.area_stretch, an.std_lambda_phi, **kw)
        crit = ds.attrs.get("critical_area_stretch")
        if crit is not None and np.isfinite(crit):
            ax.plot([crit], [0.0], "D", color="tab:red", ms=5)
    titles = (r"$\langle\lambda_s/\lambda_\phi\rangle - 1$, $\alpha \leq 0.5$", r"$\langle\lambda_s/\lambda_\phi\rangle - 1$, $\alpha > 0.5$",
              r"std$_s(\lambda_s)$", r"std$_s(\lambda_\phi)$")
    for ax, title in zip(axes.ravel(), titles):
        ax.set_title(title)
        ax.set_xlabel(AREA_LABEL)
        ax.grid(alpha=0.3)
    axes[0, 1].legend(fontsize=7, ncol=2)
    fig.suptitle("Fig. 7: stretch anisotropy and inhomogeneity (red diamonds: critical stretches)")
    _save(fig, path)


def fig8(path, rhos=(0.1, 0.5, 0.9), stretches=(1.5, 3.0, 10.0)):
    """Stretch profiles of alpha = 10 droploons: lambda_s, lambda_phi, s vs s0 and the anisotropy zone."""
    import analysis
    import shells

    fig, axes = plt.subplots(1, 4, figsize=(17, 4), constrained_layout=True)
    for rho, colour in zip(rhos, ("tab:blue", "tab:orange", "tab:green")):
        scene = shells.Scene(shells.NeoHooke(alpha=10.0), rho)
        for area, style in zip(stretches, (":", "--", "-")):
            prof = shells.solve(scene, area_stretch=area, discretisation=shells.Discretisation(32)).profile
            x = prof.s0 / scene.reference.length
            label = rf"$\rho$={rho:g}, $\lambda_A$={area:g}"
            axes[0].plot(x, prof.lambda_s, style, color=colour, label=label)
            axes[1].plot(x, prof.lambda_phi, style, color=colour)
            axes[2].plot(x, prof.s / prof.s[-1], style, color=colour)
            aniso = prof.lambda_s / prof.lambda_phi - 1
            axes[3].semilogy(x, np.abs(aniso), style, color=colour)
            decay = analysis.decay_length(prof.lambda_s.values, prof.lambda_phi.values, prof.s0.values)
            axes[3].plot([1 - decay / scene.reference.length], [abs(float(aniso[-1])) / np.e], "o", color=colour)
    for ax, title in zip(axes, (r"$\lambda_s$", r"$\lambda_\phi$", r"$s/L$", r"$|\lambda_s/\lambda_\phi - 1|$ (dots: $s_0^*$)")):
        ax.set_xlabel(r"$s_0/L_0$")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[3].set_ylim(1e-5, 5)
    axes[0].legend(fontsize=7)
    fig.suptitle(r"Fig. 8: stretch anisotropy of $\alpha$ = 10 droploons")
    _save(fig, path)


def fig9(path, rhos=(0.05, 0.1, 0.2, 0.5, 0.9), stretch_max=30.0):
    """Anisotropy zone: s0*/rho, saturation of lambda_s^cap vs rho (paper: 1.47 rho^-1/3), and Q."""
    import analysis
    import shells

    fig, axes = plt.subplots(1, 3, figsize=(16, 4.2), constrained_layout=True)
    plateaus = []
    for rho in rhos:
        ds = shells.trace(shells.Scene(shells.NeoHooke(alpha=10.0), rho), stretch_max=stretch_max, deflate=False, profile_points=401).dataset
        an = analysis.anisotropy_dataset(ds)
        inflated = an.area_stretch.values > 1.001
        axes[0].plot(an.area_stretch[inflated], an.decay_length[inflated] / rho, label=rf"$\rho$ = {rho:g}")
        axes[2].plot(an.area_stretch[inflated], an.rim_lambda_s[inflated], label=rf"$\rho$ = {rho:g}")
        plateaus.append(float(an.rim_lambda_s.max()))
    rho = np.array(rhos)
    axes[1].loglog(rho, plateaus, "o", label="shape equations (max over $\\lambda_A$)")
    axes[1].loglog(rho, 1.47 * rho ** (-1 / 3), "-", label=r"paper: $1.47\,\rho^{-1/3}$")
    axes[0].axhline(0.5, color="k", ls="--", label=r"paper bound $s_0^* \leq R_n/2$")
    axes[0].set(xlabel=AREA_LABEL, ylabel=r"$s_0^*/R_n$", title="decay length of the anisotropy")
    axes[1].set(xlabel=r"$R_n/R_0$", ylabel=r"saturated $\lambda_s^{cap}$", title="saturation at the capillary")
    axes[2].set(xlabel=AREA_LABEL, ylabel=r"$\lambda_s^{cap}$", title=r"$\lambda_s^{cap}$ vs inflation ($\alpha$ = 10)")
    axes[2].set_xscale("log")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8)
    fig.suptitle("Fig. 9: the anisotropy zone at the capillary")
    _save(fig, path)


def fig10(path, branches_by_alpha=None, rhos=np.linspace(0.05, 0.95, 10), stretch_max=3.0):
    """Relative error |1 - DeltaP_S/DeltaP| of the sphere law, over (rho, lambda_A), with the sector isolines |1 - f|."""
    import shells
    from shells import analytic

    fig, axes = plt.subplots(1, len(ALPHAS), figsize=(17, 4), constrained_layout=True)
    areas = np.linspace(0.5, stretch_max, 120)
    for ax, alpha in zip(axes, ALPHAS):
        law = shells.NeoHooke(alpha=alpha)
        error = np.full((len(rhos), len(areas)), np.nan)
        for i, rho in enumerate(rhos):
            ds = shells.trace(shells.Scene(law, float(rho)), stretch_max=stretch_max).dataset
            a, p = ds.area_stretch.values, ds.pressure.values
            valid = (areas >= a.min()) & (areas <= a.max())
            pressure = np.interp(areas[valid], a, p)
            error[i, valid] = np.abs(1 - analytic.sphere_pressure(law, areas[valid]) / pressure)
        mesh = ax.pcolormesh(areas, rhos, np.log10(np.maximum(error, 1e-6)), vmin=-4, vmax=0, cmap="viridis", shading="nearest")
        rr, aa = np.meshgrid(rhos, areas, indexing="ij")
        iso = np.abs(1 - analytic.geometric_correction(rr, np.maximum(aa, analytic.flat_disc_area_stretch(rr) * 1.01)))
        cs = ax.contour(areas, rhos, iso, levels=[0.001, 0.01, 0.1], colors="white", linewidths=1)
        ax.clabel(cs, fmt={0.001: "0.1%", 0.01: "1%", 0.1: "10%"}, fontsize=7)
        crit = analytic.sphere_critical_area_stretch(law)
        ax.axvspan(areas[0], crit, color="gray", alpha=0.5)
        ax.set(title=rf"$\alpha$ = {alpha:g}", xlabel=AREA_LABEL, ylabel=r"$R_n/R_0$")
    fig.colorbar(mesh, ax=axes, label=r"$\log_{10}|1 - \Delta\hat P_S/\Delta\hat P|$")
    fig.suptitle("Fig. 10: error of the sphere law for droploons on capillaries (white: sector isolines |1 - f|)")
    _save(fig, path)


FIGURES = ("fig3", "fig4", "fig6", "fig7", "fig8", "fig9", "fig10")


def all_figures(directory, only=None):
    """Write every figure (or those in ``only``) to ``directory``; returns the paths."""
    from tqdm.auto import tqdm

    directory = pathlib.Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    wanted = [f for f in FIGURES if only is None or f in only]
    paths = []
    bar = tqdm(total=len(wanted) + (len(ALPHAS) * len(RHOS) if {"fig6", "fig7"} & set(wanted) else 0), desc="figures")
    branches = _branches(progress=lambda: bar.update(1)) if {"fig6", "fig7"} & set(wanted) else None
    for name in wanted:
        path = directory / f"{name}.png"
        function = globals()[name]
        if name in ("fig6", "fig7"):
            function(path, branches)
        else:
            function(path)
        paths.append(path)
        bar.update(1)
    bar.close()
    return paths
