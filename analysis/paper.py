"""The data of the paper's figures (Ginot et al., Soft Matter 2022), as xarray Datasets.

Study module: its functions call the solvers (``shells``), importing them lazily inside the
functions, so that ``shells`` can import the leaf modules of ``analysis`` without a cycle.
``figures.paper`` draws these datasets and never calls the solvers; ``droploon figures``
writes each dataset as netCDF beside its PNG.

Each ``figN_data(...)`` returns one Dataset holding everything figure N draws.  Branches of
different lengths are stacked along ``point`` padded with nan (``area_stretch`` is nan there).

The figures share three computations, made once per run by :class:`PaperData` (lazily, on one
process pool): the twelve neo-Hookean branches of Figs. 6-7 (``paper_branches``), a sweep over
(alpha, Rn/R0) solved at exact stretch values (Fig. 10, the numerical points of Fig. 3 and the
capillary points of Fig. 4) and an inflation sweep at alpha = 10 (Fig. 9, lambda_A^dagger of
Fig. 8).  :data:`FULL` and :data:`QUICK` are their grids.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable, Dict, Optional, Tuple

import numpy as np
import xarray as xr

from .anisotropy import anisotropy_dataset
from .maps import paper_saturation, q_map, sphere_error_map
from .scalings import saturation

__all__ = [
    "Grids",
    "FULL",
    "QUICK",
    "PaperData",
    "ALPHAS",
    "RHOS",
    "MODELS",
    "FIGURE_DATA",
    "paper_branches",
    "branch_formulas",
    "fig3_data",
    "fig4_data",
    "fig5_data",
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


def _trace_branch(task: Tuple[float, float, float]) -> xr.Dataset:
    """One neo-Hookean branch (alpha, rho, stretch_max) traced in and out (picklable, for a process pool)."""
    import shells

    alpha, rho, stretch_max = task
    return shells.trace(shells.Scene(shells.NeoHooke(alpha=alpha), rho), stretch_max=stretch_max).dataset


def paper_branches(alphas=ALPHAS, rhos=RHOS, stretch_max: float = BRANCH_STRETCH_MAX, progress=None, executor=None) -> dict:
    """The neo-Hookean branches of Figs. 6 and 7: {(alpha, rho): branch dataset} (``progress()`` after each).

    ``executor``: a ``concurrent.futures`` executor to trace them on (default: in this process).
    """
    tasks = [(float(alpha), float(rho), float(stretch_max)) for alpha in alphas for rho in rhos]
    results = executor.map(_trace_branch, tasks) if executor is not None else map(_trace_branch, tasks)
    out = {}
    for task, ds in zip(tasks, results):
        out[task[:2]] = ds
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


@dataclasses.dataclass(frozen=True)
class Grids:
    """The parameters and grids of one set of the paper's figures (:data:`FULL` or :data:`QUICK`)."""

    name: str
    alphas: Tuple[float, ...]
    """alpha of Figs. 6, 7 and 10 (and the numerical points of Figs. 3, 4)"""
    rhos: Tuple[float, ...]
    """Rn/R0 of the branches of Figs. 6, 7"""
    branch_stretch_max: float
    sphere_points: int
    """stretches of the sphere curves of Fig. 3"""
    sphere_alphas: int
    """alphas (log-spaced over 1e-2 ... 1e2) of the sphere curves of Fig. 4"""
    map_rhos: Tuple[float, ...]
    """Rn/R0 of the sweep of Fig. 10 (its smallest gives the numerical points of Fig. 3)"""
    map_stretches: Tuple[float, ...]
    """lambda_A solved exactly on every branch of Fig. 10 (the branches go to ``branch_stretch_max``)"""
    zone_rhos: Tuple[float, ...]
    """Rn/R0 of the alpha = 10 inflation sweep of Figs. 8, 9"""
    zone_stretches: Tuple[float, ...]
    zone_stretch_max: float
    profile_rhos: Tuple[float, ...] = (0.1, 0.5, 0.9)
    """Rn/R0 of the profiles of Figs. 5, 8 (those of Fig. 8 must be among ``zone_rhos``)"""
    shape_stretches: Tuple[float, ...] = (0.8, 1.0, 2.0)
    """lambda_A of the shapes of Fig. 5 (the paper's)"""
    capillary_rhos: Tuple[float, ...] = (0.1, 0.5, 0.9)
    """Rn/R0 of the capillary points of Fig. 4 (among ``map_rhos``)"""


def _round(values) -> Tuple[float, ...]:
    return tuple(float(v) for v in np.round(np.asarray(values, dtype=float), 4))


FULL = Grids(
    name="full", alphas=ALPHAS, rhos=RHOS, branch_stretch_max=BRANCH_STRETCH_MAX, sphere_points=600, sphere_alphas=200,
    map_rhos=(0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9),
    map_stretches=_round(np.concatenate([np.arange(0.30, 0.99, 0.04), np.arange(1.05, 2.0, 0.1), np.arange(2.0, 3.01, 0.25)])),
    zone_rhos=(0.05, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9), zone_stretches=_round(np.geomspace(1.02, 30.0, 30)), zone_stretch_max=30.0,
)
"""the figures as published (``droploon figures``)"""
QUICK = Grids(
    name="quick", alphas=(0.1, 10.0), rhos=(0.5, 0.9), branch_stretch_max=3.0, sphere_points=200, sphere_alphas=40,
    map_rhos=(0.5, 0.9), map_stretches=(0.35, 0.6, 0.8, 0.95, 1.1, 1.5, 2.0, 3.0),
    zone_rhos=(0.1, 0.5, 0.9), zone_stretches=_round(np.geomspace(1.05, 10.0, 8)), zone_stretch_max=10.0,
)
"""coarse grids (``droploon figures --quick``, the tests)"""


#: the shared computations each figure needs (:class:`PaperData`)
NEEDS = {"fig3": ("capillary",), "fig4": ("capillary",), "fig5": (), "fig6": ("capillary",), "fig7": ("capillary",),
         "fig8": ("zone",), "fig9": ("zone",), "fig10": ("capillary",)}


class PaperData:
    """The computations the figures share, made once (on one process pool) and kept.

    ``grids``: :data:`FULL` or :data:`QUICK`; ``workers``: processes of the pool (default 2, or
    the number of CPUs if fewer); ``executor``: an existing ``concurrent.futures`` executor
    instead.  Two computations: ``capillary_sweep`` (neo-Hooke over ``alphas`` x ``map_rhos``
    at the exact ``map_stretches``, deflation to the critical stretch; its branch datasets at
    ``rhos`` are ``branches``) and ``zone_sweep`` (alpha = 10 inflation over ``zone_rhos``).
    :meth:`prefetch` starts those the given figures need, concurrently on the same pool (each in
    a thread of this process that only waits), so that no worker idles between them.  Use as a
    context manager (or call :meth:`close`) to shut the pool down.
    """

    def __init__(self, grids: Grids = FULL, workers: Optional[int] = None, executor=None):
        if not set(grids.rhos) <= set(grids.map_rhos):
            raise ValueError("the rhos of Figs. 6, 7 must be among map_rhos (their branches come from the capillary sweep)")
        if not set(grids.profile_rhos) <= set(grids.zone_rhos):
            raise ValueError("the profile rhos of Fig. 8 must be among zone_rhos (lambda_A^dagger comes from the zone sweep)")
        self.grids = grids
        self._workers = workers
        self._executor = executor
        self._owned: Any = None
        self._threads: Any = None
        self._futures: Dict[str, Any] = {}
        self.elapsed: Dict[str, float] = {}
        """wall time of each shared computation (s)"""
        self.cpu: Dict[str, float] = {}
        """CPU time of each shared computation: the sum over its branches (s)"""

    @property
    def executor(self):
        if self._executor is None:
            import concurrent.futures
            import os

            workers = self._workers or min(2, os.cpu_count() or 1)
            self._owned = self._executor = concurrent.futures.ProcessPoolExecutor(max_workers=workers)
            # start the workers now, while this process has one thread: the two sweeps submit
            # from two threads, and a worker forked while the other thread holds a CasADi lock
            # inherits the lock taken and deadlocks (seen: droploon figures hung in GenSX.sym)
            self._executor.submit(os.getpid).result()
        return self._executor

    def close(self) -> None:
        if self._threads is not None:
            self._threads.shutdown(wait=True, cancel_futures=True)
            self._threads = None
        if self._owned is not None:
            self._owned.shutdown(wait=True, cancel_futures=True)
            self._owned = self._executor = None

    def __enter__(self) -> "PaperData":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def prefetch(self, names) -> None:
        """Start the shared computations figures ``names`` need (returns at once)."""
        for name in names:
            for computation in NEEDS[name]:
                self._future(computation)

    def _future(self, computation: str):
        if computation not in self._futures:
            import concurrent.futures

            executor = self.executor  # created here, not in two threads at once
            if self._threads is None:
                self._threads = concurrent.futures.ThreadPoolExecutor(max_workers=len(set(sum(NEEDS.values(), ()))))
            compute = {"capillary": self._capillary, "zone": self._zone}[computation]
            self._futures[computation] = self._threads.submit(self._timed, computation, compute, executor)
        return self._futures[computation]

    def _timed(self, name, compute, executor):
        import time

        started = time.perf_counter()
        try:
            return compute(executor)
        finally:
            self.elapsed[name] = time.perf_counter() - started

    def _capillary(self, executor):
        import shells

        from .sweeps import sweep

        g = self.grids
        branches: dict = {}
        data = sweep([shells.NeoHooke(alpha=a) for a in g.alphas], g.map_rhos, stretch_values=g.map_stretches,
                     stretch_max=g.branch_stretch_max, executor=executor, progress=False, branches=branches)
        self.cpu["capillary"] = float(data.branch_cpu.sum())
        return data, branches

    def _zone(self, executor):
        import shells

        from .sweeps import sweep

        g = self.grids
        data = sweep(shells.NeoHooke(alpha=10.0), g.zone_rhos, stretch_values=g.zone_stretches, stretch_max=g.zone_stretch_max,
                     deflate=False, executor=executor, progress=False)
        self.cpu["zone"] = float(data.branch_cpu.sum())
        return data

    @property
    def capillary_sweep(self) -> xr.Dataset:
        """Neo-Hookean sweep over (alphas, map_rhos) at the exact stretches ``map_stretches`` (Figs. 3, 4, 10)."""
        return self._future("capillary").result()[0]

    @property
    def branches(self) -> dict:
        """The neo-Hookean branches of Figs. 6, 7, {(alpha, rho): branch dataset} (from the capillary sweep)."""
        kept = self._future("capillary").result()[1]
        return {(float(a), float(r)): kept[(float(a), float(r))] for a in self.grids.alphas for r in self.grids.rhos}

    @property
    def zone_sweep(self) -> xr.Dataset:
        """Neo-Hookean alpha = 10 inflation sweep over ``zone_rhos`` at ``zone_stretches`` (Figs. 8, 9)."""
        return self._future("zone").result()

    def data(self, name: str) -> xr.Dataset:
        """The dataset of figure ``name`` ('fig3' ... 'fig10')."""
        return FIGURE_DATA[name](self)


def _grid_attrs(grids: Grids) -> dict:
    return {"grids": grids.name}


def fig3_data(alphas=ALPHAS, area_stretch=None, sweep: xr.Dataset = None) -> xr.Dataset:
    """Fig. 3: DeltaP_hat(lambda_A) of spheres (Gibbs, neo-Hooke, Hooke) at four alpha, and numerical points.

    ``pressure``: the closed forms of paper Table 1 (Hooke row corrected, docs/errata.md) on
    ``area_stretch``; ``critical_area_stretch``: where each vanishes (nan: never).  With a sweep
    (:func:`analysis.sweep` of neo-Hookean branches), ``numerical_pressure``: the shape equations
    at its smallest Rn/R0 (the closest to a free sphere; no Surface Evolver here) at its exact
    stretch values, for the alphas the sweep has (nan for the others).
    """
    from shells import analytic

    grid = np.linspace(0.3, 4.0, 600) if area_stretch is None else np.asarray(area_stretch, dtype=float)
    laws = [_laws(alpha) for alpha in alphas]
    pressure = np.array([[analytic.sphere_pressure(law, grid) for law in row] for row in laws])
    critical = np.array([[analytic.sphere_critical_area_stretch(law) for law in row] for row in laws], dtype=float)
    ds = xr.Dataset(
        {"pressure": (("alpha", "model", "area_stretch"), pressure, {"long_name": "normalised pressure DeltaP R0 / (2 gamma0) of a sphere"}),
         "critical_area_stretch": (("alpha", "model"), critical, {"long_name": "lambda_A,c of the sphere (DeltaP_hat = 0; nan: none)"})},
        coords={**_coords(alphas), "model": ("model", np.array(MODELS, dtype=object)),
                "area_stretch": ("area_stretch", grid, {"long_name": "lambda_A = A/A0"})},
        attrs=_attrs("fig3"),
    )
    if sweep is not None:
        rho = float(sweep.capillary_ratio.min())
        cells = sweep.pressure.sel(capillary_ratio=rho).reindex(alpha=np.asarray(alphas, dtype=float))
        ds["numerical_pressure"] = (("alpha", "numerical_area_stretch"), cells.values,
                                    {"long_name": f"neo-Hooke, shape equations on a capillary Rn/R0 = {rho:g} (exact points)"})
        ds = ds.assign_coords(numerical_area_stretch=("numerical_area_stretch", sweep.area_stretch.values, {"long_name": "lambda_A"}))
        ds.attrs["numerical_capillary_ratio"] = rho
    return ds


def fig4_data(alphas=None, sweep: xr.Dataset = None, rhos=(0.1, 0.5, 0.9)) -> xr.Dataset:
    """Fig. 4: critical stretch, stretch at the pressure maximum and the maximum pressure vs alpha.

    Spheres (closed forms, ``model`` x ``alpha``) and, with a neo-Hookean sweep, the same features
    of the full solutions on capillaries ``rhos`` (``capillary_*`` over ``capillary_ratio`` x
    ``capillary_alpha``: the branch's critical stretch and its located pressure maximum).
    """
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
    ds = xr.Dataset(
        {k: (("model", "alpha"), np.array(v, dtype=float), {"long_name": long_names[k]}) for k, v in values.items()},
        coords={"model": ("model", np.array(MODELS, dtype=object)), **_coords(alphas)},
        attrs=_attrs("fig4"),
    )
    if sweep is not None:
        rhos = [float(r) for r in rhos if np.any(np.isclose(sweep.capillary_ratio.values, r))]
        cells = sweep.sel(capillary_ratio=rhos)
        for name, source in (("critical_area_stretch", "critical_area_stretch"), ("max_pressure_area_stretch", "pressure_maximum_area_stretch"),
                             ("max_pressure", "pressure_maximum")):
            ds[f"capillary_{name}"] = (("capillary_ratio", "capillary_alpha"), cells[source].transpose("capillary_ratio", "alpha").values,
                                       {"long_name": f"{long_names[name].split(':')[0]} of neo-Hookean droploons on capillaries (shape equations)"})
        ds = ds.assign_coords(capillary_ratio=("capillary_ratio", np.array(rhos), {"long_name": "Rn/R0"}),
                              capillary_alpha=("capillary_alpha", sweep.alpha.values, {"long_name": "alpha of the capillary points"}))
    return ds


def fig5_data(alpha: float = 0.5, rhos=(0.1, 0.5, 0.9), stretches=(0.8, 1.0, 2.0)) -> xr.Dataset:
    """Fig. 5: contours (r, z) of neo-Hookean droploons at several lambda_A for a few Rn/R0 (paper: alpha = 0.5).

    One solve per (rho, lambda_A); the profile (apex to rim, stacked along ``profile_point``,
    nan-padded) with the stretch ratio lambda_s/lambda_phi, and the pressure of each shape.
    """
    import shells

    fields: dict[str, list] = {name: [] for name in ("r", "z", "stretch_ratio", "s0")}
    pressure = []
    for rho in rhos:
        scene = shells.Scene(shells.NeoHooke(alpha=alpha), float(rho))
        for area in stretches:
            sol = shells.solve(scene, area_stretch=float(area))
            prof = sol.profile
            fields["r"].append(prof.r.values)
            fields["z"].append(prof.z.values)
            fields["s0"].append(prof.s0.values)
            fields["stretch_ratio"].append((prof.lambda_s / prof.lambda_phi).values)
            pressure.append(sol.pressure)
    dims = ("capillary_ratio", "area_stretch", "profile_point")
    long_names = {"r": "distance from the axis (units R0)", "z": "height above the apex (units R0; the rim is at the top)",
                  "stretch_ratio": "lambda_s/lambda_phi", "s0": "undeformed arclength from the apex (units R0)"}
    shape = (len(rhos), len(stretches), -1)
    data: Dict[str, Any] = {name: (dims, _stack(v).reshape(shape), {"long_name": long_names[name]}) for name, v in fields.items()}
    data["pressure"] = (dims[:2], np.reshape(pressure, shape[:2]), {"long_name": "DeltaP_hat of the shape"})
    coords = {**_coords(rhos=rhos), "area_stretch": ("area_stretch", np.asarray(stretches, dtype=float), {"long_name": "lambda_A = A/A0"})}
    return xr.Dataset(data, coords=coords, attrs=_attrs("fig5", model="neo-hooke", alpha=float(alpha)))


def fig6_data(branches=None, alphas=ALPHAS, rhos=RHOS, stretch_max: float = BRANCH_STRETCH_MAX, points: int = 300) -> xr.Dataset:
    """Fig. 6: neo-Hookean branches (shape equations) beside the spherical-sector and sphere formulas.

    ``branches``: {(alpha, rho): branch dataset} as from :func:`paper_branches` (traced if None),
    with their stability under pressure control (``stable_pressure_control``, 1/0).  The
    formulas are evaluated on ``points`` stretches from each branch's smallest lambda_A to
    ``stretch_max``.
    """
    import shells
    from shells import analytic

    branches = paper_branches(alphas, rhos, stretch_max) if branches is None else branches
    names = ["area_stretch", "pressure"] + (["stable_pressure_control"] if all("stable_pressure_control" in b for b in branches.values()) else [])
    data = _branch_grid(branches, alphas, rhos, names)
    grids, sector, sphere = [], [], []
    for alpha in alphas:
        law = shells.NeoHooke(alpha=alpha)
        for rho in rhos:
            grid = np.linspace(max(float(branches[(alpha, rho)].area_stretch.min()), analytic.flat_disc_area_stretch(rho) * 1.001),
                               stretch_max, points)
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
    (nan where the deflation did not approach DeltaP_hat = 0), and ``end_*`` the values at the
    deflation end of the computed curve (DeltaP_hat = pressure_stop, where the red diamonds go:
    the anisotropy there is not 0, docs/critical-stretch.md).
    """
    branches = paper_branches(alphas, rhos, stretch_max) if branches is None else branches
    anisotropy = {key: anisotropy_dataset(ds).reset_coords("area_stretch") for key, ds in branches.items()}
    names = ("area_stretch", "mean_anisotropy", "std_lambda_s", "std_lambda_phi", "rim_lambda_s", "decay_length", "Q")
    data = _branch_grid(anisotropy, alphas, rhos, names)
    critical = np.array([[branches[(alpha, rho)].attrs.get("critical_area_stretch", np.nan) for rho in rhos] for alpha in alphas], dtype=float)
    dims2 = ("alpha", "capillary_ratio")
    data["critical_area_stretch"] = (dims2, critical, {"long_name": "lambda_A,c by extrapolation to DeltaP_hat = 0"})
    for name in ("area_stretch", "mean_anisotropy", "std_lambda_s", "std_lambda_phi"):
        ends = np.full(critical.shape, np.nan)
        for i, alpha in enumerate(alphas):
            for j, rho in enumerate(rhos):
                ds = anisotropy[(alpha, rho)]
                if np.isfinite(critical[i, j]) and ds.sizes["point"]:
                    ends[i, j] = float(ds[name].values[int(np.argmin(ds.area_stretch.values))])
        data[f"end_{name}"] = (dims2, ends, {"long_name": f"{name} at the deflation end of the branch (nan: no critical stretch)"})
    return xr.Dataset(data, coords=_coords(alphas, rhos), attrs=_attrs("fig7", model="neo-hooke"))


#: Fig. 8: lambda_A relative to lambda_A^dagger: below (its square root), above (1.5x) and far above (5x)
FIG8_STRETCHES = {"below": ("power", 0.5), "above": ("times", 1.5), "far_above": ("times", 5.0)}
FIG8_STRETCH_MAX = 30.0


def fig8_data(sweep: xr.Dataset, rhos=(0.1, 0.5, 0.9), alpha: float = 10.0) -> xr.Dataset:
    """Fig. 8: stretch profiles over s0 at lambda_A below, above and far above lambda_A^dagger, and s0*.

    lambda_A^dagger of each rho from the saturation of lambda_s^cap on the alpha = 10 inflation
    ``sweep`` (:func:`analysis.saturation`, ``dagger_area_stretch``); the three stretches are
    sqrt(lambda_A^dagger), 1.5 and 5 lambda_A^dagger (at most 30).  One solve each; s0* and
    lambda_s^cap from :func:`analysis.measures`; profiles stacked along ``profile_point``.
    """
    import shells

    from .equilibrium import measures

    sat = saturation(sweep).sel(alpha=float(alpha))
    fields: dict[str, list] = {name: [] for name in ("s0", "lambda_s", "lambda_phi", "s", "anisotropy")}
    scalars: dict[str, list] = {name: [] for name in ("area_stretch", "s0_star", "lambda_s_cap", "pressure")}
    length, dagger = [], []
    for rho in rhos:
        scene = shells.Scene(shells.NeoHooke(alpha=alpha), float(rho))
        length.append(scene.reference.length)
        d = float(sat.dagger_area_stretch.sel(capillary_ratio=float(rho)))
        dagger.append(d)
        for how, factor in FIG8_STRETCHES.values():
            area = min(d ** factor if how == "power" else d * factor, FIG8_STRETCH_MAX)
            sol = shells.solve(scene, area_stretch=float(area))
            prof = sol.profile
            for name in ("s0", "lambda_s", "lambda_phi", "s"):
                fields[name].append(prof[name].values)
            fields["anisotropy"].append((prof.lambda_s / prof.lambda_phi - 1).values)
            m = measures(sol)
            scalars["area_stretch"].append(sol.area_stretch)
            scalars["s0_star"].append(float(m.s0_star))
            scalars["lambda_s_cap"].append(float(m.lambda_s_cap))
            scalars["pressure"].append(sol.pressure)
    dims = ("capillary_ratio", "stretch", "profile_point")
    long_names = {"s0": "undeformed arclength from the apex (units R0)", "lambda_s": "meridional stretch",
                  "lambda_phi": "azimuthal stretch", "s": "deformed arclength from the apex (units R0)",
                  "anisotropy": "lambda_s/lambda_phi - 1"}
    shape = (len(rhos), len(FIG8_STRETCHES), -1)
    data: Dict[str, Any] = {name: (dims, _stack(v).reshape(shape), {"long_name": long_names[name]}) for name, v in fields.items()}
    scalar_names = {"area_stretch": "lambda_A of the profile", "s0_star": "s0*, decay length of the anisotropy at the capillary (units R0)",
                    "lambda_s_cap": "lambda_s at the capillary", "pressure": "DeltaP_hat"}
    for name, v in scalars.items():
        data[name] = (dims[:2], np.reshape(v, shape[:2]), {"long_name": scalar_names[name]})
    data["reference_length"] = ("capillary_ratio", np.array(length), {"long_name": "L0, undeformed contour length (units R0)"})
    data["dagger_area_stretch"] = ("capillary_ratio", np.array(dagger), {"long_name": "lambda_A^dagger from the saturation of lambda_s^cap (alpha = 10 sweep)"})
    data["paper_saturation"] = ("capillary_ratio", paper_saturation(rhos), {"long_name": "paper Eq. maximal_anisotropy: 1.47 rho^(-1/3)"})
    coords = {**_coords(rhos=rhos), "stretch": ("stretch", np.array(list(FIG8_STRETCHES), dtype=object),
                                                {"long_name": "lambda_A relative to lambda_A^dagger: sqrt, 1.5x, 5x"})}
    return xr.Dataset(data, coords=coords, attrs=_attrs("fig8", model="neo-hooke", alpha=float(alpha)))


def fig9_data(sweep: xr.Dataset, alpha: float = 10.0) -> xr.Dataset:
    """Fig. 9: s0*, lambda_s^cap on the alpha = 10 inflation sweep, the saturation vs rho and the Q map (d).

    (a, c): ``s0_star``, ``lambda_s_cap`` of the sweep (exact points); (b): the saturation
    (:func:`analysis.saturation`) with the paper's 1.47 rho^(-1/3) and a power-law fit; (d):
    :func:`analysis.q_map` (Q of the full solutions beside the paper's regime formulas).
    """
    cells = sweep.sel(alpha=float(alpha))
    data = xr.Dataset({name: cells[name] for name in ("s0_star", "s0_star_error", "lambda_s_cap", "lambda_s_cap_error", "pressure")})
    data = data.drop_vars("alpha", errors="ignore")
    sat = saturation(sweep).sel(alpha=float(alpha)).drop_vars("alpha")
    qmap = q_map(sweep, alpha=alpha)
    data = data.merge(sat.drop_vars([v for v in sat.data_vars if str(v).startswith("fit_")] + ["paper_dagger_area_stretch"]))
    data = data.merge(qmap.rename(paper_dagger_area_stretch="paper_formula_dagger_area_stretch"))
    data.attrs = _attrs("fig9", model="neo-hooke", alpha=float(alpha), saturation_fraction=sat.attrs["saturation_fraction"],
                        fit_prefactor=float(sat.fit_prefactor), fit_prefactor_error=float(sat.fit_prefactor_error),
                        fit_exponent=float(sat.fit_exponent), fit_exponent_error=float(sat.fit_exponent_error),
                        blend_width=qmap.attrs["blend_width"])
    return data


def fig10_data(sweep: xr.Dataset, fine: int = 200) -> xr.Dataset:
    """Fig. 10: |1 - DeltaP_S/DeltaP| of the sphere law from exact solves at the grid points of a neo-Hookean sweep.

    :func:`analysis.sphere_error_map`: masked below each branch's own critical stretch; the
    sector isolines |1 - f| (``sector_error`` on the grid, ``sector_error_fine`` on ``fine`` x
    ``fine`` points for drawing them); ``pressure`` and ``sphere_pressure`` kept for checking.
    """
    import shells
    from shells import analytic

    data = sphere_error_map(sweep)
    data["pressure"] = sweep.pressure
    data["sphere_pressure"] = sweep.sphere_pressure
    critical = [analytic.sphere_critical_area_stretch(shells.NeoHooke(alpha=float(a))) for a in sweep.alpha.values]
    data["sphere_critical_area_stretch"] = ("alpha", np.array(critical, dtype=float), {"long_name": "lambda_A,c of the sphere"})
    branch_critical = sweep.critical_area_stretch.values
    grey = np.where(np.isfinite(branch_critical), branch_critical, np.asarray(critical, dtype=float)[:, None])
    data["grey_area_stretch"] = (("alpha", "capillary_ratio"), grey, {
        "long_name": "upper end of the grey band: the branch's lambda_A,c, or the sphere's where the branch reports none "
                     "(its deflation ended at the onset of compression, within 1e-5 above it)"})
    data["branch_status"] = sweep.branch_status
    data["branch_reason"] = sweep.branch_reason
    data["flat_disc_area_stretch"] = ("capillary_ratio", analytic.flat_disc_area_stretch(sweep.capillary_ratio.values),
                                      {"long_name": "lambda_A of the flat disc (the sector formula needs more)"})
    fine_r = np.linspace(float(sweep.capillary_ratio.min()), float(sweep.capillary_ratio.max()), fine)
    fine_a = np.linspace(float(sweep.area_stretch.min()), float(sweep.area_stretch.max()), fine)
    rr, aa = np.meshgrid(fine_r, fine_a, indexing="ij")
    above = aa > analytic.flat_disc_area_stretch(rr)
    iso = np.full(rr.shape, np.nan)
    with np.errstate(all="ignore"):
        iso[above] = np.abs(1.0 - analytic.geometric_correction(rr[above], aa[above]))
    data["sector_error_fine"] = (("fine_capillary_ratio", "fine_area_stretch"), iso,
                                 {"long_name": "|1 - f| of the spherical-sector correction on a fine grid (the isolines)"})
    data = data.assign_coords(fine_capillary_ratio=("fine_capillary_ratio", fine_r, {"long_name": "Rn/R0"}),
                              fine_area_stretch=("fine_area_stretch", fine_a, {"long_name": "lambda_A"}))
    data.attrs.update(_attrs("fig10", model="neo-hooke", source="exact solves at the grid points (analysis.sweep stretch_values)"))
    return data


def _fig(name: str, make: Callable[["PaperData"], xr.Dataset]) -> Callable[["PaperData"], xr.Dataset]:
    def data(source: "PaperData") -> xr.Dataset:
        ds = make(source)
        ds.attrs.update(_grid_attrs(source.grids))
        return ds
    data.__name__ = f"{name}_data"
    return data


FIGURE_DATA: Dict[str, Callable[[PaperData], xr.Dataset]] = {
    "fig3": _fig("fig3", lambda p: fig3_data(ALPHAS, np.linspace(0.3, 4.0, p.grids.sphere_points), p.capillary_sweep)),
    "fig4": _fig("fig4", lambda p: fig4_data(np.logspace(-2, 2, p.grids.sphere_alphas), p.capillary_sweep, p.grids.capillary_rhos)),
    "fig5": _fig("fig5", lambda p: fig5_data(0.5, p.grids.profile_rhos, p.grids.shape_stretches)),
    "fig6": _fig("fig6", lambda p: fig6_data(p.branches, p.grids.alphas, p.grids.rhos, p.grids.branch_stretch_max)),
    "fig7": _fig("fig7", lambda p: fig7_data(p.branches, p.grids.alphas, p.grids.rhos, p.grids.branch_stretch_max)),
    "fig8": _fig("fig8", lambda p: fig8_data(p.zone_sweep, p.grids.profile_rhos)),
    "fig9": _fig("fig9", lambda p: fig9_data(p.zone_sweep)),
    "fig10": _fig("fig10", lambda p: fig10_data(p.capillary_sweep)),
}
"""figure name -> the function of a :class:`PaperData` that makes its dataset"""
