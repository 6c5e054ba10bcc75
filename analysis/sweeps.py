"""Sweeps of independent droploon branches, through any ``concurrent.futures``-style executor.

``analysis.sweep(models, capillary_ratios, stretch_values=..., stretch_max=...)`` traces one
branch per (alpha, Rn/R0) (``shells.trace`` with the stretch values inserted as exact points)
and returns one :class:`xarray.Dataset` with dimensions ``alpha``, ``capillary_ratio`` and
``area_stretch``:

* along all three: ``pressure``, ``volume_stretch``, ``error_estimate`` and every measure of
  :data:`analysis.anisotropy.MEASURES` with its ``_error``, solved *at* the stretch values (nan
  where the branch has no such point: beyond the critical stretch or past a failure), and the
  closed forms ``sphere_pressure`` (Table 1) and ``sector_pressure`` (Eq. PressureDefNeedle);
* along (alpha, capillary_ratio), the branch's own special points: ``pressure_maximum`` and
  ``pressure_maximum_area_stretch``, ``critical_area_stretch`` (+ ``_error``; needs
  deflation), the largest ``lambda_s_cap`` over all points of the inflation branch
  (``lambda_s_cap_max``, and where), the largest s0* on inflation and on deflation
  (``s0_star_max_inflation``, ``s0_star_max_deflation`` and where), and the bookkeeping
  ``branch_status`` ('done', 'incomplete', 'failed', 'pending'), ``branch_reason``,
  ``branch_elapsed`` (wall, s), ``branch_cpu`` (s), ``branch_points``.

Executors: the default is a local :class:`concurrent.futures.ProcessPoolExecutor` with
``workers`` processes; any object with ``submit`` returning ``concurrent.futures.Future``\\ s
works (a ``ThreadPoolExecutor`` with one worker runs in-process), and a
``dask.distributed.Client`` is accepted as is (its ``get_executor()`` is used; the workers
must have droploon installed).

Resumable: with ``out=path`` the dataset is written atomically (``shells.io.write_netcdf``)
after every finished branch; a sweep started again with the same arguments and ``out`` reads
it and computes only the branches that are not finished ('failed' ones too with
``retry_failed=True``).  A failing branch is recorded with its reason; it never loses the
others.  :func:`merge_sweeps` combines sweeps (datasets or files) in one call.

Study module: ``shells`` is imported inside the functions (in the workers).
"""
from __future__ import annotations

import concurrent.futures
import datetime
import json
import os
import pathlib
import time
from typing import Any, Dict, Iterable, List, Optional, Sequence

import numpy as np
import xarray as xr

from .anisotropy import MEASURES, error_attrs, measure_attrs

__all__ = ["sweep", "merge_sweeps", "POINT_VARIABLES", "BRANCH_VARIABLES", "STATUS_ORDER", "parse_values"]

#: variables along (alpha, capillary_ratio, area_stretch) with their attributes
POINT_VARIABLES: Dict[str, dict] = {
    "pressure": {"long_name": "normalised pressure DeltaP R0 / (2 gamma0) from the shape equations", "units": "1"},
    "volume_stretch": {"long_name": "V/V0", "units": "1"},
    "error_estimate": {"long_name": "a posteriori error estimate of pressure at fixed lambda_A (|P(N) - P(2N)|)", "units": "1"},
    **{key: attrs for name in MEASURES for key, attrs in ((name, measure_attrs(name)), (f"{name}_error", error_attrs(name)))},
    "sphere_pressure": {"long_name": "DeltaP_hat of the sphere law at the same lambda_A (paper Table 1)", "units": "1"},
    "sector_pressure": {"long_name": "DeltaP_hat of the spherical sector (paper Eq. PressureDefNeedle)", "units": "1"},
}
#: variables along (alpha, capillary_ratio): the special points of each branch and its bookkeeping
BRANCH_VARIABLES: Dict[str, dict] = {
    "pressure_maximum": {"long_name": "largest pressure of the branch (the pressure maximum, a fold under pressure control)", "units": "1"},
    "pressure_maximum_area_stretch": {"long_name": "lambda_A at the pressure maximum", "units": "1"},
    "critical_area_stretch": {"long_name": "lambda_A,c of the branch: DeltaP_hat -> 0 (extrapolated from the deflation)", "units": "1"},
    "critical_area_stretch_error": {"long_name": "error estimate of critical_area_stretch", "units": "1"},
    "lambda_s_cap_max": {"long_name": "largest lambda_s^cap over the points of the inflation branch", "units": "1"},
    "lambda_s_cap_max_area_stretch": {"long_name": "lambda_A of lambda_s_cap_max", "units": "1"},
    "s0_star_max_inflation": {"long_name": "largest s0* over the points with lambda_A >= 1", "units": "R0"},
    "s0_star_max_inflation_area_stretch": {"long_name": "lambda_A of s0_star_max_inflation", "units": "1"},
    "s0_star_max_deflation": {"long_name": "largest s0* over the points with lambda_A <= 1", "units": "R0"},
    "s0_star_max_deflation_area_stretch": {"long_name": "lambda_A of s0_star_max_deflation", "units": "1"},
    "branch_elapsed": {"long_name": "wall time of the branch", "units": "s"},
    "branch_cpu": {"long_name": "CPU time of the branch (its worker process or thread)", "units": "s"},
    "branch_points": {"long_name": "number of points of the traced branch", "units": "1"},
}
STRING_VARIABLES = {
    "branch_status": "'done', 'incomplete' (stopped short of an end: values up to there), 'failed' or 'pending'",
    "branch_reason": "why a branch is incomplete or failed ('' when done)",
    "branch_finished": "UTC time the branch finished (ISO 8601; '' if pending)",
}
#: preference of cells when sweeps are merged (first wins)
STATUS_ORDER = ("done", "incomplete", "failed", "pending")


def parse_values(text: str) -> List[float]:
    """Comma-separated values or a ``start:stop:count`` range (both ends included, like numpy.linspace)."""
    text = text.strip()
    if ":" in text:
        parts = text.split(":")
        if len(parts) != 3:
            raise ValueError(f"a range is start:stop:count, got {text!r}")
        start, stop = float(parts[0]), float(parts[1])
        count = int(parts[2])
        if count < 1:
            raise ValueError(f"the count of a range must be >= 1, got {text!r}")
        return [float(v) for v in np.linspace(start, stop, count)]
    return [float(v) for v in text.split(",") if v.strip()]


# ---------------------------------------------------------------------------- the work of one branch
def _law_key(law) -> dict:
    """The law's attributes without alpha (equal for every branch of a sweep)."""
    return {k: v for k, v in law.attrs().items() if k != "alpha"}


def _run_branch(task: dict) -> dict:
    """Trace one branch and extract what the sweep keeps (runs in a worker; picklable in and out)."""
    started, cpu = time.perf_counter(), time.thread_time()
    values = np.asarray(task["stretch_values"], dtype=float)
    out: Dict[str, Any] = {"alpha": task["alpha"], "capillary_ratio": task["capillary_ratio"],
                           "points": {name: np.full(len(values), np.nan) for name in POINT_VARIABLES},
                           "branch": {name: np.nan for name in BRANCH_VARIABLES}, "status": "failed", "reason": ""}
    try:
        import shells
        from shells import analytic
        from shells.laws import law_from_attrs

        law = law_from_attrs({**task["law"], "alpha": task["alpha"]})
        rho = task["capillary_ratio"]
        scene = shells.Scene(law, rho)
        above = values > analytic.flat_disc_area_stretch(rho)
        with np.errstate(all="ignore"):
            out["points"]["sphere_pressure"][above] = analytic.sphere_pressure(law, values[above])
            out["points"]["sector_pressure"][above] = analytic.sector_pressure(law, rho, values[above])
        result = shells.trace(scene, stretch_max=task["stretch_max"], deflate=task["deflate"], stretch_values=tuple(values[above]),
                              tol=task["tol"], **task["settings"])
        ds = result.dataset
        _extract(ds, values, out)
        if task.get("keep_dataset"):
            out["dataset"] = ds
        incomplete = result.incomplete_ends()
        out["status"] = "incomplete" if incomplete else "done"
        out["reason"] = "; ".join(f"{name} stopped short: {why}" for name, why in incomplete.items())
        if ds.sizes["point"] == 0:
            out["status"] = "failed"
            out["reason"] = out["reason"] or "no point computed"
    except Exception as exc:  # the branch fails, the sweep goes on
        out["status"], out["reason"] = "failed", f"{type(exc).__name__}: {exc}"
    out["branch"]["branch_elapsed"] = time.perf_counter() - started
    out["branch"]["branch_cpu"] = time.thread_time() - cpu
    out["finished"] = datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds")
    return out


def _extract(ds: xr.Dataset, values: np.ndarray, out: dict) -> None:
    """The exact stretch points and the special points of a branch dataset (no evaluation)."""
    area = ds.area_stretch.values
    points, branch = out["points"], out["branch"]
    for k, value in enumerate(values):
        hits = np.nonzero(area == value)[0]
        if len(hits):
            i = int(hits[0])
            for name in POINT_VARIABLES:
                if name in ds and name not in ("sphere_pressure", "sector_pressure"):
                    points[name][k] = float(ds[name].values[i])
    if not np.isfinite(points["pressure"]).any() and ds.sizes["point"] == 0:
        return
    labels = [str(s) for s in ds.special.values]
    maxima = [i for i, label in enumerate(labels) if label == "pressure_maximum"]
    if maxima:
        i = max(maxima, key=lambda j: float(ds.pressure[j]))
        branch["pressure_maximum"], branch["pressure_maximum_area_stretch"] = float(ds.pressure[i]), float(area[i])
    branch["critical_area_stretch"] = float(ds.attrs.get("critical_area_stretch", np.nan))
    branch["critical_area_stretch_error"] = float(ds.attrs.get("critical_area_stretch_error", np.nan))
    inflation = area >= 1.0
    if np.any(inflation):
        cap = np.where(inflation, ds.lambda_s_cap.values, -np.inf)
        i = int(np.argmax(cap))
        branch["lambda_s_cap_max"], branch["lambda_s_cap_max_area_stretch"] = float(cap[i]), float(area[i])
    s0_star = ds.s0_star.values
    for side, mask in (("inflation", area >= 1.0), ("deflation", area <= 1.0)):
        ok = mask & np.isfinite(s0_star)
        if np.any(ok):
            i = int(np.flatnonzero(ok)[np.argmax(s0_star[ok])])
            branch[f"s0_star_max_{side}"], branch[f"s0_star_max_{side}_area_stretch"] = float(s0_star[i]), float(area[i])
    branch["branch_points"] = float(ds.sizes["point"])


# ---------------------------------------------------------------------------- the store
class _Store:
    """The sweep's arrays, filled as branches finish, and the file they are written to."""

    def __init__(self, alphas, rhos, values, attrs: dict, out: Optional[pathlib.Path]):
        self.alphas, self.rhos, self.values = list(alphas), list(rhos), np.asarray(values, dtype=float)
        shape = (len(self.alphas), len(self.rhos))
        self.points = {name: np.full(shape + (len(self.values),), np.nan) for name in POINT_VARIABLES}
        self.branch = {name: np.full(shape, np.nan) for name in BRANCH_VARIABLES}
        self.strings = {name: np.full(shape, "", dtype=object) for name in STRING_VARIABLES}
        self.strings["branch_status"][:] = "pending"
        self.attrs = attrs
        self.out = out

    def index(self, alpha: float, rho: float):
        return self.alphas.index(alpha), self.rhos.index(rho)

    def status(self, alpha: float, rho: float) -> str:
        return str(self.strings["branch_status"][self.index(alpha, rho)])

    def add(self, result: dict) -> None:
        i, j = self.index(result["alpha"], result["capillary_ratio"])
        for name, values in result["points"].items():
            self.points[name][i, j] = values
        for name, value in result["branch"].items():
            self.branch[name][i, j] = value
        self.strings["branch_status"][i, j] = result["status"]
        self.strings["branch_reason"][i, j] = result["reason"]
        self.strings["branch_finished"][i, j] = result.get("finished", "")

    def load(self, ds: xr.Dataset) -> None:
        for name in POINT_VARIABLES:
            self.points[name][...] = ds[name].values
        for name in BRANCH_VARIABLES:
            self.branch[name][...] = ds[name].values
        for name in STRING_VARIABLES:
            self.strings[name][...] = ds[name].values.astype(str).astype(object)

    def dataset(self) -> xr.Dataset:
        dims3, dims2 = ("alpha", "capillary_ratio", "area_stretch"), ("alpha", "capillary_ratio")
        data: Dict[str, Any] = {name: (dims3, values, dict(POINT_VARIABLES[name])) for name, values in self.points.items()}
        data.update({name: (dims2, values, dict(BRANCH_VARIABLES[name])) for name, values in self.branch.items()})
        data.update({name: (dims2, values.astype(str).astype(object), {"long_name": STRING_VARIABLES[name]})
                     for name, values in self.strings.items()})
        coords = {
            "alpha": ("alpha", np.array(self.alphas, dtype=float), {"long_name": "elastocapillary number K/gamma0", "units": "1"}),
            "capillary_ratio": ("capillary_ratio", np.array(self.rhos, dtype=float), {"long_name": "Rn/R0", "units": "1"}),
            "area_stretch": ("area_stretch", self.values.copy(), {"long_name": "lambda_A = A/A0 (exact points of the branches)", "units": "1"}),
        }
        return xr.Dataset(data, coords=coords, attrs=dict(self.attrs))

    def write(self) -> None:
        if self.out is not None:
            from shells.io import write_netcdf

            write_netcdf(self.dataset(), self.out)


def _attrs(law, stretch_max, deflate, tol, settings) -> dict:
    from shells import __version__

    attrs: Dict[str, Any] = {f"law_{k}" if k != "model" else k: v for k, v in _law_key(law).items()}
    attrs.update(stretch_max=float(stretch_max), deflate=int(bool(deflate)), tolerance_pressure_error=float(tol),
                 trace_settings=json.dumps(settings, sort_keys=True), package_version=__version__,
                 note="values solved at the exact stretch values of each branch (shells.trace stretch_values); nan: no such "
                      "point on the branch (below its critical stretch, beyond a failure, or below the flat disc)")
    return attrs


def _check_resumable(stored: xr.Dataset, store: _Store) -> None:
    fresh = store.dataset()
    for coord in ("alpha", "capillary_ratio", "area_stretch"):
        if not np.array_equal(stored[coord].values, fresh[coord].values):
            raise ValueError(f"{store.out} holds a sweep over other {coord} values; resume with the same arguments, "
                             f"or write to another file and combine them with analysis.merge_sweeps")
    for key in ("model", "stretch_max", "deflate", "tolerance_pressure_error", "trace_settings") + tuple(
            k for k in fresh.attrs if k.startswith("law_")):
        if str(stored.attrs.get(key)) != str(fresh.attrs.get(key)):
            raise ValueError(f"{store.out} holds a sweep with {key} = {stored.attrs.get(key)!r}, not {fresh.attrs.get(key)!r}; "
                             f"resume with the same arguments or write to another file")


def _executor(executor, workers: Optional[int]):
    """(executor, owned): a concurrent.futures executor; a dask Client is wrapped by its get_executor()."""
    if executor is None:
        return concurrent.futures.ProcessPoolExecutor(max_workers=workers or os.cpu_count() or 1), True
    if hasattr(executor, "get_executor") and not isinstance(executor, concurrent.futures.Executor):
        return executor.get_executor(), False  # dask.distributed.Client
    if not hasattr(executor, "submit"):
        raise TypeError(f"executor must have submit() (a concurrent.futures.Executor or a dask Client), got {executor!r}")
    return executor, False


def sweep(
    models,
    capillary_ratios: Iterable[float],
    stretch_values: Sequence[float] = (),
    stretch_max: float = None,
    *,
    deflate: bool = True,
    tol: float = 1e-8,
    executor=None,
    workers: int = None,
    out=None,
    progress: bool = True,
    retry_failed: bool = False,
    branches: Optional[dict] = None,
    **trace_settings,
) -> xr.Dataset:
    """Trace independent branches over (alpha, Rn/R0) and collect them on the exact stretch values.

    Parameters
    ----------
    models : Law or sequence of Law
        Laws of one type with the same parameters except ``alpha`` (one branch per alpha and rho).
    capillary_ratios : sequence of float
        Rn/R0 values.
    stretch_values : sequence of float
        lambda_A values solved exactly on every branch (the ``area_stretch`` dimension); values
        below 1 need ``deflate``.
    stretch_max : float, optional
        End of inflation (default: the largest stretch value; must exceed 1).
    deflate : bool
        Also trace deflation to the critical stretch (needed for ``critical_area_stretch`` and
        for stretch values below 1).
    tol : float
        Tolerance of the pressure error estimate of every point (``shells.trace``).
    executor : concurrent.futures.Executor or dask.distributed.Client, optional
        Where branches run (default: a local process pool with ``workers`` processes).
    workers : int, optional
        Processes of the default pool (default: the number of CPUs).
    out : path, optional
        netCDF file written after every finished branch; an existing file of the same sweep is
        resumed (finished branches are not recomputed).
    progress : bool
        Show a progress bar (tqdm) over the branches.
    retry_failed : bool
        When resuming, compute the failed and incomplete branches again.
    branches : dict, optional
        If given, receives the traced branch datasets, {(alpha, rho): dataset} (of the branches
        computed in this call; resumed ones are not traced again), e.g. to draw them.
    **trace_settings
        Further ``shells.trace`` settings (ds_max, max_intervals, ...), the same for every branch.

    Returns
    -------
    xarray.Dataset (see the module docstring); it round-trips through netCDF.
    """
    laws = [models] if hasattr(models, "alpha") else list(models)
    if not laws:
        raise ValueError("give at least one model")
    kinds = {json.dumps(_law_key(law), sort_keys=True) for law in laws}
    if len(kinds) != 1:
        raise ValueError(f"a sweep is over alpha of one law: the models differ in more than alpha ({sorted(kinds)})")
    alphas = sorted({float(law.alpha) for law in laws})
    if len(alphas) != len(laws):
        raise ValueError("the models repeat an alpha")
    rhos = sorted({float(r) for r in capillary_ratios})
    if not rhos or not all(0.0 < r < 1.0 for r in rhos):
        raise ValueError(f"capillary_ratios must lie in (0, 1), got {list(capillary_ratios)}")
    values = np.array(sorted({float(v) for v in stretch_values}), dtype=float)
    if values.size == 0:
        raise ValueError("give at least one stretch value")
    if not np.all(np.isfinite(values)) or np.any(values <= 0):
        raise ValueError("stretch values must be finite and > 0")
    if stretch_max is None:
        stretch_max = float(values.max())
    stretch_max = float(stretch_max)
    if not stretch_max > 1.0:
        raise ValueError(f"stretch_max must exceed 1 (give it when every stretch value is <= 1), got {stretch_max!r}")
    if np.any(values > stretch_max):
        raise ValueError(f"stretch values above stretch_max = {stretch_max:g}: {values[values > stretch_max].tolist()}")
    if np.any(values < 1.0) and not deflate:
        raise ValueError("stretch values below 1 need deflate=True")
    law_key = _law_key(laws[0])
    settings = dict(sorted(trace_settings.items()))
    path = None if out is None else pathlib.Path(out)
    if path is not None:
        from shells.io import check_writable

        check_writable(path)
    store = _Store(alphas, rhos, values, _attrs(laws[0], stretch_max, deflate, tol, settings), path)
    if path is not None and path.exists():
        with xr.open_dataset(path) as stored:
            stored = stored.load()
        _check_resumable(stored, store)
        store.load(stored)
    redo = ("pending", "failed", "incomplete") if retry_failed else ("pending",)
    tasks = [{"alpha": a, "capillary_ratio": r, "law": law_key, "stretch_values": values.tolist(), "stretch_max": stretch_max,
              "deflate": bool(deflate), "tol": float(tol), "settings": settings, "keep_dataset": branches is not None}
             for a in alphas for r in rhos if store.status(a, r) in redo]
    if tasks:
        _run(tasks, store, executor, workers, progress, branches)
    elif path is not None and not path.exists():
        store.write()
    return store.dataset()


def _run(tasks: List[dict], store: _Store, executor, workers, progress: bool, branches: Optional[dict] = None) -> None:
    pool, owned = _executor(executor, min(workers or os.cpu_count() or 1, len(tasks)) if executor is None else workers)
    bar = None
    try:
        futures = {pool.submit(_run_branch, task): task for task in tasks}
        if progress:
            from tqdm.auto import tqdm

            bar = tqdm(total=len(tasks), desc="branches", unit="branch")
        for future in concurrent.futures.as_completed(futures):
            task = futures[future]
            try:
                result = future.result()
            except Exception as exc:  # the worker died (e.g. a broken process pool): this branch failed
                result = {"alpha": task["alpha"], "capillary_ratio": task["capillary_ratio"], "points": {}, "branch": {},
                          "status": "failed", "reason": f"worker failed: {type(exc).__name__}: {exc}"}
            dataset = result.pop("dataset", None)
            if branches is not None and dataset is not None:
                branches[(task["alpha"], task["capillary_ratio"])] = dataset
            store.add(result)
            store.write()
            if bar is not None:
                bar.set_postfix_str(f"alpha={task['alpha']:g} rho={task['capillary_ratio']:g}: {result['status']}", refresh=False)
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()
        if owned:
            pool.shutdown(wait=True, cancel_futures=True)


# ---------------------------------------------------------------------------- merging
def merge_sweeps(*sweeps) -> xr.Dataset:
    """One sweep from several (datasets or netCDF paths) of the same law and settings.

    The coordinates are the union of theirs; a cell (alpha, rho) is taken from the first sweep
    that has it in the best state ('done' before 'incomplete', 'failed', 'pending'); stretch
    values a sweep does not have are nan in its cells.
    """
    datasets = []
    for item in sweeps:
        if isinstance(item, (str, os.PathLike)):
            with xr.open_dataset(item) as ds:
                item = ds.load()
        datasets.append(item)
    if not datasets:
        raise ValueError("give at least one sweep")
    base = datasets[0]
    for ds in datasets[1:]:
        for key in ("model", "stretch_max", "deflate", "tolerance_pressure_error", "trace_settings") + tuple(
                k for k in base.attrs if k.startswith("law_")):
            if str(ds.attrs.get(key)) != str(base.attrs.get(key)):
                raise ValueError(f"cannot merge sweeps with different {key}: {base.attrs.get(key)!r} and {ds.attrs.get(key)!r}")
    alphas = sorted(set().union(*(ds.alpha.values.tolist() for ds in datasets)))
    rhos = sorted(set().union(*(ds.capillary_ratio.values.tolist() for ds in datasets)))
    values = sorted(set().union(*(ds.area_stretch.values.tolist() for ds in datasets)))
    store = _Store(alphas, rhos, values, dict(base.attrs), None)
    rank = {status: k for k, status in enumerate(STATUS_ORDER)}
    best = np.full((len(alphas), len(rhos)), len(STATUS_ORDER))
    for ds in datasets:
        full = ds.reindex(area_stretch=values)
        for a in ds.alpha.values.tolist():
            for r in ds.capillary_ratio.values.tolist():
                cell = full.sel(alpha=a, capillary_ratio=r)
                status = str(cell.branch_status.values)
                i, j = store.index(a, r)
                if rank.get(status, len(STATUS_ORDER)) < best[i, j]:
                    best[i, j] = rank[status]
                    for name in POINT_VARIABLES:
                        store.points[name][i, j] = cell[name].values
                    for name in BRANCH_VARIABLES:
                        store.branch[name][i, j] = float(cell[name].values)
                    for name in STRING_VARIABLES:
                        store.strings[name][i, j] = str(cell[name].values)
    return store.dataset()
