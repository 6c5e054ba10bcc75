"""The data of the paper's figures (Ginot et al., Soft Matter 2022), as xarray Datasets.

Study module: its functions call the solvers (``shells``), importing them lazily inside the
functions, so that ``shells`` can import the leaf modules of ``analysis`` without a cycle.
``figures.paper`` draws these datasets and never calls the solvers; ``droploon figures``
writes each dataset as netCDF beside its PNG.

Each ``figN_data(...)`` returns one Dataset holding everything figure N draws.  Branches of
different lengths are stacked along ``point`` padded with nan (``area_stretch`` is nan there).
"""
from __future__ import annotations

import numpy as np
import xarray as xr

from .anisotropy import anisotropy_dataset, decay_length
from .scalings import saturation

__all__ = [
    "ALPHAS",
    "RHOS",
    "MODELS",
    "FIGURE_DATA",
    "paper_branches",
    "branch_formulas",
    "fig3_data",
    "fig4_data",
    "fig6_data",
    "fig7_data",
    "fig8_data",
    "fig9_data",
    "fig10_data",
]

ALPHAS = (0.1, 0.5, 1.0, 10.0)
"""elastocapillary numbers of the paper's Figs. 3, 6, 7, 10"""
RHOS = (0.1, 0.5, 0.9)
"""capillary ratios Rn/R0 of Figs. 6, 7"""
MODELS = ("gibbs", "neo-hooke", "hooke")
"""the laws of Figs. 3, 4"""
BRANCH_STRETCH_MAX = 4.0
"""lambda_A up to which the branches of Figs. 6 and 7 are traced"""


def _laws(alpha):
    import shells

    return [shells.Gibbs(alpha=alpha), shells.NeoHooke(alpha=alpha), shells.Hooke(alpha=alpha)]


def _stack(arrays) -> np.ndarray:
    """1-d arrays of different lengths as the rows of a nan-padded 2-d array."""
    arrays = [np.asarray(a, dtype=float) for a in arrays]
    out = np.full((len(arrays), max((len(a) for a in arrays), default=0)), np.nan)
    for i, a in enumerate(arrays):
        out[i, : len(a)] = a
    return out


def _branch_grid(datasets: dict, alphas, rhos, variables) -> dict:
    """Variables along ``point`` of datasets keyed by (alpha, rho) on (alpha, capillary_ratio, point)."""
    out = {}
    for name in variables:
        rows = _stack([datasets[(alpha, rho)][name].values for alpha in alphas for rho in rhos])
        out[name] = (("alpha", "capillary_ratio", "point"), rows.reshape(len(alphas), len(rhos), -1),
                     dict(next(iter(datasets.values()))[name].attrs))
    return out


def _coords(alphas=None, rhos=None) -> dict:
    coords = {}
    if alphas is not None:
        coords["alpha"] = ("alpha", np.asarray(alphas, dtype=float), {"long_name": "elastocapillary number alpha"})
    if rhos is not None:
        coords["capillary_ratio"] = ("capillary_ratio", np.asarray(rhos, dtype=float), {"long_name": "Rn/R0"})
    return coords


def _attrs(figure: str, **extra) -> dict:
    from shells import __version__

    attrs = {"figure": figure, "package_version": __version__}
    attrs.update(extra)
    return attrs


def paper_branches(alphas=ALPHAS, rhos=RHOS, stretch_max: float = BRANCH_STRETCH_MAX, progress=None) -> dict:
    """The neo-Hookean branches of Figs. 6 and 7: {(alpha, rho): branch dataset} (``progress()`` after each)."""
    import shells

    out = {}
    for alpha in alphas:
        for rho in rhos:
            out[(alpha, rho)] = shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=stretch_max).dataset
            if progress:
                progress()
    return out


def branch_formulas(branch: xr.Dataset, points: int = 400) -> xr.Dataset:
    """The spherical-sector (paper Eq. PressureDefNeedle) and sphere (Table 1) pressures of a branch's law.

    On ``points`` area stretches from the branch's smallest lambda_A (or just above the flat-disc
    bound) to its largest; attributes ``model`` and ``alpha`` name the law.
    """
    from shells import analytic
    from shells.laws import law_from_attrs

    law = law_from_attrs(branch.attrs)
    rho = float(branch.attrs["capillary_ratio"])
    area = branch.area_stretch.values
    grid = np.linspace(max(area.min(), analytic.flat_disc_area_stretch(rho) * 1.001), area.max(), points)
    return xr.Dataset(
        {"sector_pressure": ("area_stretch", analytic.sector_pressure(law, rho, grid), {"long_name": "spherical sector (Eq. PressureDefNeedle)"}),
         "sphere_pressure": ("area_stretch", analytic.sphere_pressure(law, grid), {"long_name": "sphere (Table 1)"})},
        coords={"area_stretch": ("area_stretch", grid, {"long_name": "lambda_A = A/A0"})},
        attrs={"model": law.name, "alpha": law.alpha, "capillary_ratio": rho},
    )


def fig3_data(alphas=ALPHAS, area_stretch=None) -> xr.Dataset:
    """Fig. 3: DeltaP_hat(lambda_A) of spheres (paper Table 1, corrected Hooke row) for Gibbs, neo-Hooke, Hooke."""
    from shells import analytic

    grid = np.linspace(0.3, 4.0, 600) if area_stretch is None else np.asarray(area_stretch, dtype=float)
    pressure = np.array([[analytic.sphere_pressure(law, grid) for law in _laws(alpha)] for alpha in alphas])
    return xr.Dataset(
        {"pressure": (("alpha", "model", "area_stretch"), pressure, {"long_name": "normalised pressure DeltaP R0 / (2 gamma0) of a sphere"})},
        coords={**_coords(alphas), "model": ("model", np.array(MODELS, dtype=object)),
                "area_stretch": ("area_stretch", grid, {"long_name": "lambda_A = A/A0"})},
        attrs=_attrs("fig3"),
    )


def fig4_data(alphas=None) -> xr.Dataset:
    """Fig. 4: critical stretch, stretch at the pressure maximum and the maximum pressure of spheres vs alpha."""
    import shells
    from shells import analytic

    alphas = np.logspace(-2, 2, 200) if alphas is None else np.asarray(alphas, dtype=float)
    values: dict[str, list] = {"critical_area_stretch": [], "max_pressure_area_stretch": [], "max_pressure": []}
    for cls in (shells.Gibbs, shells.NeoHooke, shells.Hooke):
        laws = [cls(alpha=a) for a in alphas]
        values["critical_area_stretch"].append([analytic.sphere_critical_area_stretch(law) for law in laws])
        values["max_pressure_area_stretch"].append([analytic.sphere_max_pressure_area_stretch(law) for law in laws])
        values["max_pressure"].append([analytic.sphere_max_pressure(law) for law in laws])
    long_names = {"critical_area_stretch": "lambda_A,c: DeltaP_hat = 0 (sphere)",
                  "max_pressure_area_stretch": "lambda_A,m: stretch at the pressure maximum (sphere)",
                  "max_pressure": "DeltaP_hat(lambda_A,m)"}
    return xr.Dataset(
        {k: (("model", "alpha"), np.array(v, dtype=float), {"long_name": long_names[k]}) for k, v in values.items()},
        coords={"model": ("model", np.array(MODELS, dtype=object)), **_coords(alphas)},
        attrs=_attrs("fig4"),
    )


def fig6_data(branches=None, alphas=ALPHAS, rhos=RHOS, stretch_max: float = BRANCH_STRETCH_MAX, points: int = 300) -> xr.Dataset:
    """Fig. 6: neo-Hookean branches (shape equations) beside the spherical-sector and sphere formulas.

    ``branches``: {(alpha, rho): branch dataset} as from :func:`paper_branches` (traced if None).
    The formulas are evaluated on ``points`` stretches from each branch's smallest lambda_A to
    ``stretch_max``.
    """
    import shells
    from shells import analytic

    branches = paper_branches(alphas, rhos, stretch_max) if branches is None else branches
    data = _branch_grid(branches, alphas, rhos, ("area_stretch", "pressure"))
    grids, sector, sphere = [], [], []
    for alpha in alphas:
        law = shells.NeoHooke(alpha=alpha)
        for rho in rhos:
            grid = np.linspace(float(branches[(alpha, rho)].area_stretch.min()), stretch_max, points)
            grids.append(grid)
            sector.append(analytic.sector_pressure(law, rho, grid))
            sphere.append(analytic.sphere_pressure(law, grid))
    dims = ("alpha", "capillary_ratio", "curve_point")
    shape = (len(alphas), len(rhos), points)
    data["curve_area_stretch"] = (dims, np.reshape(grids, shape), {"long_name": "lambda_A of the formula curves"})
    data["sector_pressure"] = (dims, np.reshape(sector, shape), {"long_name": "spherical sector (Eq. PressureDefNeedle)"})
    data["sphere_pressure"] = (dims, np.reshape(sphere, shape), {"long_name": "sphere (Table 1)"})
    return xr.Dataset(data, coords=_coords(alphas, rhos), attrs=_attrs("fig6", model="neo-hooke"))


def fig7_data(branches=None, alphas=ALPHAS, rhos=RHOS, stretch_max: float = BRANCH_STRETCH_MAX) -> xr.Dataset:
    """Fig. 7: mean anisotropy <lambda_s/lambda_phi> - 1 and the spreads of the stretches along the branches.

    ``branches`` as for :func:`fig6_data`; ``critical_area_stretch`` is each branch's lambda_A,c
    (nan where the deflation did not approach DeltaP_hat = 0).
    """
    branches = paper_branches(alphas, rhos, stretch_max) if branches is None else branches
    anisotropy = {key: anisotropy_dataset(ds).reset_coords("area_stretch") for key, ds in branches.items()}
    names = ("area_stretch", "mean_anisotropy", "std_lambda_s", "std_lambda_phi", "rim_lambda_s", "decay_length", "Q")
    data = _branch_grid(anisotropy, alphas, rhos, names)
    critical = [[branches[(alpha, rho)].attrs.get("critical_area_stretch", np.nan) for rho in rhos] for alpha in alphas]
    data["critical_area_stretch"] = (("alpha", "capillary_ratio"), np.array(critical, dtype=float),
                                     {"long_name": "lambda_A,c by extrapolation to DeltaP_hat = 0"})
    return xr.Dataset(data, coords=_coords(alphas, rhos), attrs=_attrs("fig7", model="neo-hooke"))


def fig8_data(rhos=(0.1, 0.5, 0.9), stretches=(1.5, 3.0, 10.0), alpha: float = 10.0, intervals: int = 32) -> xr.Dataset:
    """Fig. 8: stretch profiles over s0 of neo-Hookean droploons and the decay length s0* of the anisotropy.

    One solve per (rho, lambda_A) on ``intervals`` mesh intervals; profiles at the apex, the
    collocation points and the rim, stacked along ``profile_point`` (nan-padded).
    """
    import shells

    fields: dict[str, list] = {name: [] for name in ("s0", "lambda_s", "lambda_phi", "s", "anisotropy")}
    decay: list[float] = []
    length: list[float] = []
    for rho in rhos:
        scene = shells.Scene(shells.NeoHooke(alpha=alpha), rho)
        length.append(scene.reference.length)
        for area in stretches:
            prof = shells.solve(scene, area_stretch=area, discretisation=shells.Discretisation(intervals)).profile
            for name in ("s0", "lambda_s", "lambda_phi", "s"):
                fields[name].append(prof[name].values)
            fields["anisotropy"].append((prof.lambda_s / prof.lambda_phi - 1).values)
            decay.append(decay_length(prof.lambda_s.values, prof.lambda_phi.values, prof.s0.values))
    dims = ("capillary_ratio", "area_stretch", "profile_point")
    long_names = {"s0": "undeformed arclength from the apex (units R0)", "lambda_s": "meridional stretch",
                  "lambda_phi": "azimuthal stretch", "s": "deformed arclength from the apex (units R0)",
                  "anisotropy": "lambda_s/lambda_phi - 1"}
    data: dict[str, tuple] = {name: (dims, _stack(v).reshape(len(rhos), len(stretches), -1), {"long_name": long_names[name]}) for name, v in fields.items()}
    data["decay_length"] = (dims[:2], np.reshape(decay, (len(rhos), len(stretches))), {"long_name": "s0*, decay length of the anisotropy at the capillary (units R0)"})
    data["reference_length"] = ("capillary_ratio", np.array(length), {"long_name": "L0, undeformed contour length (units R0)"})
    coords = {**_coords(rhos=rhos), "area_stretch": ("area_stretch", np.asarray(stretches, dtype=float), {"long_name": "lambda_A = A/A0"})}
    return xr.Dataset(data, coords=coords, attrs=_attrs("fig8", model="neo-hooke", alpha=float(alpha), intervals=int(intervals)))


def fig9_data(rhos=(0.05, 0.1, 0.2, 0.5, 0.9), stretch_max: float = 30.0, alpha: float = 10.0, profile_points: int = 401) -> xr.Dataset:
    """Fig. 9: s0*, lambda_s^cap along inflation branches and the saturation of lambda_s^cap vs rho.

    Inflation branches (no deflation) to ``stretch_max``; the saturation value, its kind and
    lambda_A^dagger come from :func:`analysis.saturation`, the paper's 1.47 rho^(-1/3) beside it.
    """
    import shells

    anisotropy = {}
    for rho in rhos:
        ds = shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=stretch_max, deflate=False,
                          profile_points=profile_points).dataset
        anisotropy[(alpha, rho)] = anisotropy_dataset(ds)
    stacked = _branch_grid({k: v.reset_coords("area_stretch") for k, v in anisotropy.items()}, (alpha,), rhos,
                           ("area_stretch", "mean_anisotropy", "rim_lambda_s", "decay_length", "Q"))
    data = xr.Dataset(stacked, coords=_coords((alpha,), rhos)).isel(alpha=0, drop=True)
    sat = saturation(anisotropy.values()).isel(alpha=0, drop=True).sel(capillary_ratio=list(rhos))
    data = data.merge(sat.drop_vars(["fit_prefactor", "fit_exponent"]))
    data.attrs = _attrs("fig9", model="neo-hooke", alpha=float(alpha), saturation_fraction=sat.attrs["saturation_fraction"],
                        fit_prefactor=float(sat.fit_prefactor), fit_exponent=float(sat.fit_exponent))
    return data


def fig10_data(alphas=ALPHAS, rhos=None, stretch_max: float = 3.0, area_stretch=None) -> xr.Dataset:
    """Fig. 10: |1 - DeltaP_S/DeltaP| of the sphere law over (rho, lambda_A), and the sector isolines |1 - f|.

    DeltaP from neo-Hookean branches traced to ``stretch_max``, linearly interpolated between
    their points (nan outside a branch); ``sector_error`` is |1 - f| of the spherical-sector
    correction (alpha-independent), evaluated at least 1 % above the flat-disc stretch.
    """
    import shells
    from shells import analytic

    rhos = np.linspace(0.05, 0.95, 10) if rhos is None else np.asarray(rhos, dtype=float)
    areas = np.linspace(0.5, stretch_max, 120) if area_stretch is None else np.asarray(area_stretch, dtype=float)
    error = np.full((len(alphas), len(rhos), len(areas)), np.nan)
    critical = []
    for k, alpha in enumerate(alphas):
        law = shells.NeoHooke(alpha=alpha)
        for i, rho in enumerate(rhos):
            ds = shells.trace(shells.Scene(law, float(rho)), stretch_max=stretch_max).dataset
            a, p = ds.area_stretch.values, ds.pressure.values
            valid = (areas >= a.min()) & (areas <= a.max())
            pressure = np.interp(areas[valid], a, p)
            error[k, i, valid] = np.abs(1 - analytic.sphere_pressure(law, areas[valid]) / pressure)
        critical.append(analytic.sphere_critical_area_stretch(law))
    rr, aa = np.meshgrid(rhos, areas, indexing="ij")
    iso = np.abs(1 - analytic.geometric_correction(rr, np.maximum(aa, analytic.flat_disc_area_stretch(rr) * 1.01)))
    return xr.Dataset(
        {"sphere_error": (("alpha", "capillary_ratio", "area_stretch"), error, {"long_name": "|1 - DeltaP_S/DeltaP| (sphere law vs shape equations)"}),
         "sector_error": (("capillary_ratio", "area_stretch"), iso, {"long_name": "|1 - f| of the spherical-sector correction"}),
         "sphere_critical_area_stretch": ("alpha", np.array(critical, dtype=float), {"long_name": "lambda_A,c of the sphere"})},
        coords={**_coords(alphas, rhos), "area_stretch": ("area_stretch", areas, {"long_name": "lambda_A = A/A0"})},
        attrs=_attrs("fig10", model="neo-hooke", interpolation="linear between branch points"),
    )


FIGURE_DATA = {
    "fig3": fig3_data,
    "fig4": fig4_data,
    "fig6": fig6_data,
    "fig7": fig7_data,
    "fig8": fig8_data,
    "fig9": fig9_data,
    "fig10": fig10_data,
}
"""figure name -> its data function"""
