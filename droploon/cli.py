"""The ``droploon`` command line."""
from __future__ import annotations

import os

# the systems solved here are small (a few hundred unknowns): one BLAS thread is faster than
# several competing for the cores (set before NumPy loads its BLAS; an explicit setting wins)
for _variable in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_variable, "1")

import argparse  # noqa: E402
import sys  # noqa: E402

import numpy as np  # noqa: E402


def _positive(text: str) -> float:
    value = float(text)
    if not np.isfinite(value) or value <= 0:
        raise argparse.ArgumentTypeError(f"must be a number > 0, got {text!r}")
    return value


def _positive_int(text: str) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer > 0, got {text!r}") from None
    if value <= 0:
        raise argparse.ArgumentTypeError(f"must be an integer > 0, got {text!r}")
    return value


def _pressure_stop(text: str) -> float:
    value = _positive(text)
    if value >= 1.0:
        raise argparse.ArgumentTypeError(
            f"must lie in (0, 1): deflation starts at the reference pressure DeltaP_hat = 1, got {text!r}")
    return value


def _output_path(text: str) -> str:
    """A file path that can be written (checked before any computation)."""
    from shells.io import check_writable

    try:
        check_writable(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    return text


def _ratio(text: str) -> float:
    value = float(text)
    if not (0.0 < value < 1.0):
        raise argparse.ArgumentTypeError(f"Rn/R0 must lie in (0, 1), got {text!r}")
    return value


def _law_options() -> dict:
    """{flag: [(model, ParameterSpec), ...]}: the law-specific parameters of the registered laws.

    Generated from the laws' declarations (``shells.laws.parameter``); alpha, common to every
    law, is the scene option ``--alpha``.  Laws sharing a flag share one option.
    """
    from shells.laws import LAW_NAMES, Law

    common = set(Law.parameter_names)
    options: dict = {}
    for model, cls in LAW_NAMES.items():
        for spec in cls.parameters:
            if spec.name not in common:
                options.setdefault(spec.option, []).append((model, spec))
    return options


def _dest(flag: str) -> str:
    return flag.lstrip("-").replace("-", "_")


def add_scene_arguments(parser: argparse.ArgumentParser) -> None:
    """The scene options: --model (one of the registered laws), --alpha and --rho."""
    from shells.laws import LAW_NAMES

    models = tuple(LAW_NAMES)
    parser.add_argument("--model", choices=models, default="neo-hooke", help="constitutive law of the interface (default: neo-hooke)")
    parser.add_argument("--alpha", type=_positive, default=10.0, help="elastocapillary number K/gamma0 (default: 10)")
    parser.add_argument("--rho", type=_ratio, default=0.5, help="capillary ratio Rn/R0 in (0, 1) (default: 0.5)")


def add_law_arguments(parser: argparse.ArgumentParser) -> None:
    """One option per law-specific parameter of the registered laws, from their declarations.

    Added after every other option of a sub-command, so that a law flag colliding with one
    of them is reported here.  The options default to None (not given): the law's own
    default applies, and a flag given for a model that does not have it is an error (see
    :func:`law_from_args`).
    """
    group = parser.add_argument_group("law parameters", "each applies only to the models named in its help")
    for flag, users in _law_options().items():
        text = "; ".join(
            f"{spec.description} (--model {model}, " + ("required)" if spec.default is None else f"default: {spec.default:g})")
            for model, spec in users
        )
        try:
            group.add_argument(flag, dest=_dest(flag), type=float, default=None, help=text)
        except argparse.ArgumentError as exc:
            names = ", ".join(model for model, _ in users)
            raise ValueError(
                f"the parameter flag {flag} of the law(s) {names} collides with a droploon option; "
                "give its parameter() another flag="
            ) from exc


def law_from_args(args):
    """The law of ``--model`` with ``--alpha`` and the law flags that were given (others: the law's defaults).

    Raises
    ------
    ValueError
        If a law flag was given that the chosen model does not have, or a value is out of range.
    """
    import shells

    return shells.law_from_name(args.model, args.alpha, **law_parameters_from_args(args))


def law_parameters_from_args(args) -> dict:
    """{parameter name: value} of the law flags given on the command line (checked against ``--model``)."""
    kwargs = {}
    for flag, users in _law_options().items():
        value = getattr(args, _dest(flag), None)
        if value is None:
            continue
        spec = next((spec for model, spec in users if model == args.model), None)
        if spec is None:
            owners = ", ".join(model for model, _ in users)
            raise ValueError(f"{flag} does not apply to --model {args.model} (it is a parameter of --model {owners})")
        kwargs[spec.name] = value
    return kwargs


def make_scene(args):
    import shells

    return shells.Scene(law_from_args(args), capillary_ratio=args.rho)


def cmd_solve(args) -> int:
    import shells

    scene = make_scene(args)
    control = {k: getattr(args, k) for k in ("area_stretch", "volume_stretch", "pressure") if getattr(args, k) is not None}
    if not control:
        control = {"area_stretch": 2.0}
    sol = shells.solve(scene, discretisation=shells.Discretisation(args.intervals, args.degree), **control)
    print(sol.summary())
    print(f"estimated error in DeltaP_hat: {sol.error_estimate:.2e}")
    if args.out:
        from shells.io import write_netcdf

        write_netcdf(sol.profile, args.out)
        print(f"profile written to {args.out}")
    return 0


def cmd_trace(args) -> int:
    import time

    import shells

    scene = make_scene(args)
    started = time.perf_counter()
    result = shells.trace(
        scene,
        stretch_max=args.stretch_max,
        deflate=not args.no_deflate,
        stretch_values=args.stretch_values or (),
        pressure_stop=args.pressure_stop,
        tol=args.tol,
        discretisation=shells.Discretisation(args.intervals, args.degree),
        progress=not args.quiet,
        parallel=not args.serial,
    )
    print(result.summary())
    print(f"total time {time.perf_counter() - started:.2f} s")
    from shells.io import write_netcdf

    write_netcdf(result, args.out)  # from the arrays: no xarray import
    print(f"branch written to {args.out}")
    if args.plot:
        from figures import plot_branch

        plot_branch(result.dataset, args.plot)
        print(f"plot written to {args.plot}")
    for text in result.warnings():
        print(f"droploon: warning: {text}", file=sys.stderr)
    return 3 if result.incomplete_ends() else 0


def cmd_figures(args) -> int:
    import sys
    import time

    from figures.paper import FIGURES, all_figures

    only = [name.strip() for name in args.only.split(",") if name.strip()] if args.only else None
    unknown = sorted(set(only or ()) - set(FIGURES))
    if unknown:
        raise ValueError(f"unknown figure(s) {unknown}; choose from {list(FIGURES)}")
    timings: dict = {}
    started = time.perf_counter()
    paths = all_figures(args.out, only=only, quick=args.quick, workers=args.workers, timings=timings)
    for path in paths:
        print(f"wrote {path} (and {path.with_suffix('.pdf').name}, {path.with_suffix('.nc').name})")
    print("wall time (s): " + ", ".join(f"{k} {v:.1f}" for k, v in timings.items()) + f"; total {time.perf_counter() - started:.1f}",
          file=sys.stderr)
    return 0


def cmd_sweep(args) -> int:
    import time

    import analysis
    import shells

    laws = [shells.law_from_name(args.model, alpha, **_law_kwargs(args)) for alpha in args.alpha]
    started = time.perf_counter()
    client = None
    if args.scheduler:
        try:
            from distributed import Client
        except ImportError:
            raise ValueError("--scheduler needs dask.distributed: pip install 'droploon[dask]'") from None
        client = Client(args.scheduler)
    try:
        ds = analysis.sweep(laws, args.rho, stretch_values=args.stretch_values, stretch_max=args.stretch_max,
                            deflate=not args.no_deflate, tol=args.tol, executor=client, workers=args.workers, out=args.out,
                            progress=not args.quiet, retry_failed=args.retry_failed)
    finally:
        if client is not None:
            client.close()
    status = ds.branch_status.values.astype(str)
    counts = {name: int(np.count_nonzero(status == name)) for name in ("done", "incomplete", "failed", "pending")}
    print(f"{status.size} branches ({', '.join(f'{v} {k}' for k, v in counts.items() if v)}) in {time.perf_counter() - started:.2f} s; "
          f"written to {args.out}")
    for i, alpha in enumerate(ds.alpha.values):
        for j, rho in enumerate(ds.capillary_ratio.values):
            if status[i, j] != "done":
                print(f"droploon: warning: alpha={alpha:g} rho={rho:g}: {status[i, j]}: {ds.branch_reason.values[i, j]}", file=sys.stderr)
    return 0 if counts["done"] == status.size else 3


def cmd_map(args) -> int:
    import pathlib

    import xarray as xr

    import analysis
    from figures.maps import draw_map
    from shells.io import check_writable, write_netcdf

    if _beside(args.out).resolve() == pathlib.Path(args.sweep).resolve():
        raise ValueError(f"the map's data would overwrite the sweep {args.sweep!r} (written beside --out as "
                         f"{str(_beside(args.out))!r}): choose another --out")
    check_writable(_beside(args.out))
    try:
        with xr.open_dataset(args.sweep) as ds:
            sweep = ds.load()
    except (OSError, ValueError) as exc:
        raise ValueError(f"cannot read the sweep {args.sweep!r}: {exc}") from None
    if "branch_status" not in sweep:
        raise ValueError(f"{args.sweep!r} is not a sweep (droploon sweep writes one)")
    data = analysis.map_data(sweep, args.quantity, alpha=args.alpha)
    draw_map(data, args.out)
    data_path = write_netcdf(data, _beside(args.out))
    print(f"map of {args.quantity} written to {args.out} (data: {data_path})")
    return 0


def _column_mapping(text: str) -> dict:
    """'pressure_Pa=dP,volume_m3=V' -> {'pressure_Pa': 'dP', 'volume_m3': 'V'}."""
    mapping = {}
    for item in text.split(","):
        if "=" not in item:
            raise argparse.ArgumentTypeError(f"expected STANDARD=NAME pairs, e.g. pressure_Pa=dP, got {item!r}")
        standard, name = (part.strip() for part in item.split("=", 1))
        mapping[standard] = name
    return mapping


def _row_ranges(rows) -> str:
    """[1, 2, 3, 7, 9, 10] -> '1-3, 7, 9-10'."""
    parts: list = []
    for r in sorted(rows):
        if parts and r == parts[-1][1] + 1:
            parts[-1][1] = r
        else:
            parts.append([r, r])
    return ", ".join(str(a) if a == b else f"{a}-{b}" for a, b in parts)


def cmd_fit(args) -> int:
    import pathlib

    from analysis import elastometry
    from analysis.elastometry.report import BOND_LIMIT, bond_number, fit_dataset, write_residuals_csv, write_results_csv

    out = pathlib.Path(args.out)
    if args.example:
        ex: dict = dict(elastometry.EXAMPLE)
        data = elastometry.synthetic_data(**ex)
        data.source = str(out.with_name(out.stem + "_example_data.csv"))
        elastometry.write_csv(data, data.source)
        rn = ex["rn"] if args.rn is None else args.rn
        print(f"example: {len(data)} synthetic points of the full model written to {data.source}: {ex['model']} skin, "
              f"K = {ex['K']} N/m, gamma0 = {ex['gamma0']} N/m, R0 = {ex['r0']} m, Rn = {ex['rn']} m, "
              f"lambda_A {ex['stretch_min']} -> {ex['stretch_max']} -> {ex['stretch_min']}, Gaussian noise "
              f"{ex['noise']} Pa (seed {ex['seed']})")
    else:
        if args.data is None:
            raise ValueError("give a data file (CSV) or --example")
        if args.rn is None:
            raise ValueError("give the capillary radius --rn (m)")
        data = elastometry.read_csv(args.data, args.columns)
        rn = args.rn
    result = elastometry.fit(data, rn, args.model, args.method, gamma0=args.gamma0, r0=args.r0,
                             law_parameters=law_parameters_from_args(args) or None,
                             exclude_below_critical=not args.keep_all)
    if args.profile:
        elastometry.profile_intervals(result)
    if args.bootstrap:
        elastometry.bootstrap(result, args.bootstrap, seed=args.seed)
    print(result.summary())
    bond = None
    ds = fit_dataset(result, density_difference=args.density_difference)
    if args.density_difference is not None:
        bond = bond_number(args.density_difference, result.values["gamma0"], result.values["R0"])
        per_point = ds.bond_number.values
        print(f"  Bond number Delta rho g R^2 / gamma0 = {bond:.3g} with R0, {np.min(per_point):.3g} ... "
              f"{np.max(per_point):.3g} with each point's current radius")
        if ds.attrs["gravity_rows"] != "none":
            rows = [int(r) for r in ds.attrs["gravity_rows"].split(",")]
            print(f"  WARNING: gravity is not negligible (Bo > {BOND_LIMIT}) at {len(rows)} of {len(per_point)} points, "
                  f"rows {_row_ranges(rows)}: the model neglects it (the hydrostatic pressure change over the drop is "
                  f"~Bo of the Laplace pressure)")
    finite = ds.sphere_error.values[~np.isnan(ds.sphere_error.values)]
    if finite.size:
        print(f"  validity: sphere formula error up to {finite.max():.3g}, sector formula error up to "
              f"{np.nanmax(ds.sector_error.values):.3g} (relative to the full model at the fitted parameters)")
    if "map_sphere_error" in ds:
        print(f"  validity map (equal lambda_A, rho {ds.map_capillary_ratio.values.min():.3g} ... "
              f"{ds.map_capillary_ratio.values.max():.3g}, lambda_A {ds.map_area_stretch.values.min():.3g} ... "
              f"{ds.map_area_stretch.values.max():.3g}): sphere error up to {np.nanmax(ds.map_sphere_error.values):.3g}, "
              f"sector error up to {np.nanmax(ds.map_sector_error.values):.3g}; at the fitted rho = "
              f"{ds.attrs['map_fitted_capillary_ratio']:.3g}: "
              f"{np.nanmax(ds.map_sphere_error.sel(map_capillary_ratio=ds.attrs['map_fitted_capillary_ratio']).values):.3g} "
              f"and {np.nanmax(ds.map_sector_error.sel(map_capillary_ratio=ds.attrs['map_fitted_capillary_ratio']).values):.3g}")
    write_results_csv(result, out, bond)
    residuals = out.with_name(out.stem + "_residuals.csv")
    write_residuals_csv(ds, residuals)
    netcdf = out.with_suffix(".nc")
    ds.to_netcdf(netcdf)
    written = [str(out), str(residuals), str(netcdf)]
    if args.plot:
        from figures.elastometry import draw_fit

        draw_fit(ds, args.plot)
        written.append(args.plot)
    if args.validity_plot:
        from figures.elastometry import draw_validity

        draw_validity(ds, args.validity_plot)
        written.append(args.validity_plot)
    print("wrote " + ", ".join(written))
    return 0


def _beside(path: str):
    import pathlib

    return pathlib.Path(path).with_suffix(".nc")


def _law_kwargs(args) -> dict:
    """The law flags given on the command line (see :func:`law_from_args`), for several alphas."""
    import types

    law = law_from_args(types.SimpleNamespace(**{**vars(args), "alpha": 1.0}))
    return {k: v for k, v in law.attrs().items() if k not in ("model", "alpha")}


def _values(text: str):
    """Comma-separated numbers or start:stop:count (both ends included)."""
    from analysis.sweeps import parse_values

    try:
        values = parse_values(text)
    except ValueError as exc:
        raise argparse.ArgumentTypeError(str(exc)) from None
    if not values or not all(np.isfinite(values)):
        raise argparse.ArgumentTypeError(f"expected numbers, got {text!r}")
    return values


def _positive_values(text: str):
    values = _values(text)
    if any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError(f"values must be > 0, got {text!r}")
    return values


def _ratios(text: str):
    values = _values(text)
    if not all(0.0 < v < 1.0 for v in values):
        raise argparse.ArgumentTypeError(f"Rn/R0 values must lie in (0, 1), got {text!r}")
    return values


def _workers(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1, got {text!r}")
    return value


def _stretch_list(text: str):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
    if any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError("area stretches must be > 0")
    return values


def _model_names():
    from shells.laws import LAW_NAMES

    return LAW_NAMES


def build_parser() -> argparse.ArgumentParser:
    from droploon import __version__

    parser = argparse.ArgumentParser(prog="droploon", description="Pressure-deformation relations of droploons on capillaries.")
    parser.add_argument("--version", action="version", version=f"droploon {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("solve", help="one equilibrium at a prescribed area stretch, volume stretch or pressure")
    add_scene_arguments(p)
    group = p.add_mutually_exclusive_group()
    group.add_argument("--area-stretch", type=_positive, help="A/A0 (default: 2 if no control is given)")
    group.add_argument("--volume-stretch", type=_positive, help="V/V0")
    group.add_argument("--pressure", type=float, help="DeltaP_hat = DeltaP R0 / (2 gamma0)")
    p.add_argument("--intervals", type=int, default=16, help="mesh intervals (default: 16)")
    p.add_argument("--degree", type=int, default=4, help="collocation degree (default: 4)")
    p.add_argument("--out", type=_output_path, help="write the profile (xarray/netCDF) to this file")
    add_law_arguments(p)
    p.set_defaults(func=cmd_solve)

    t = sub.add_parser(
        "trace",
        help="trace the pressure-deformation branch (the main job)",
        description="Trace DeltaP_hat(lambda_A) by pseudo-arclength continuation from the reference state: "
        "inflation up to --stretch-max and deflation down to the critical stretch where DeltaP_hat -> 0. "
        "Prints the special points, writes the branch (xarray/netCDF) and optionally a plot.",
    )
    add_scene_arguments(t)
    t.add_argument("--stretch-max", type=_positive, default=4.0, help="end of inflation, lambda_A (default: 4)")
    t.add_argument("--no-deflate", action="store_true", help="do not trace the deflation branch")
    t.add_argument("--stretch-values", type=_stretch_list, help="comma-separated lambda_A values inserted as exact points")
    t.add_argument("--pressure-stop", type=_pressure_stop, default=1e-6, help="deflation ends at this DeltaP_hat in (0, 1) (default: 1e-6)")
    t.add_argument("--tol", type=_positive, default=1e-8, help="tolerance on the error estimate of DeltaP_hat (default: 1e-8)")
    t.add_argument("--intervals", type=int, default=16, help="starting number of mesh intervals (default: 16)")
    t.add_argument("--degree", type=int, default=4, help="collocation degree (default: 4)")
    t.add_argument("--out", type=_output_path, default="branch.nc", help="output netCDF file (default: branch.nc)")
    t.add_argument("--plot", type=_output_path, help="write a plot of DeltaP_hat(lambda_A) to this PNG file")
    t.add_argument("--quiet", action="store_true", help="no progress bar")
    t.add_argument("--serial", action="store_true",
                   help="trace both branches in this process (default: the deflation in a forked process "
                        "beside the inflation, where two CPUs are available; the same numbers)")
    add_law_arguments(t)
    t.set_defaults(func=cmd_trace)

    w = sub.add_parser(
        "sweep",
        help="trace branches over alpha x Rn/R0 and collect them on exact stretch values (resumable)",
        description="One branch per (alpha, rho), traced in parallel (a local process pool, or a dask scheduler), "
        "solved at the exact --stretch-values; the sweep (xarray/netCDF, dimensions alpha, capillary_ratio, "
        "area_stretch) is written after every finished branch, and running the same command again resumes it. "
        "Lists are comma-separated values or start:stop:count ranges.",
    )
    w.add_argument("--model", choices=tuple(_model_names()), default="neo-hooke", help="constitutive law (default: neo-hooke)")
    w.add_argument("--alpha", type=_positive_values, default=[10.0], help="elastocapillary numbers, e.g. 1,10 (default: 10)")
    w.add_argument("--rho", type=_ratios, required=True, help="capillary ratios Rn/R0, e.g. 0.05:0.95:19")
    w.add_argument("--stretch-values", type=_positive_values, required=True, help="lambda_A values solved exactly, e.g. 1.1:10:40")
    w.add_argument("--stretch-max", type=_positive, help="end of inflation (default: the largest stretch value)")
    w.add_argument("--no-deflate", action="store_true", help="inflation only (no critical stretch, no stretch values below 1)")
    w.add_argument("--tol", type=_positive, default=1e-8, help="tolerance on the error estimate of DeltaP_hat (default: 1e-8)")
    w.add_argument("--out", type=_output_path, default="sweep.nc", help="output netCDF file, resumed if it exists (default: sweep.nc)")
    w.add_argument("--workers", type=_workers, help="local worker processes (default: the number of CPUs)")
    w.add_argument("--scheduler", help="address of a dask.distributed scheduler to run the branches on (needs droploon[dask])")
    w.add_argument("--retry-failed", action="store_true", help="when resuming, compute failed and incomplete branches again")
    w.add_argument("--quiet", action="store_true", help="no progress bar")
    add_law_arguments(w)
    w.set_defaults(func=cmd_sweep)

    m = sub.add_parser("map", help="draw a map over (Rn/R0, lambda_A) from a sweep (Q, sphere_error, s0_star, ...)",
                       description="Draw a quantity of a sweep over (Rn/R0, lambda_A) for one alpha: Q and Q_estimate "
                       "beside the paper's regime formulas, sphere_error (|1 - DeltaP_S/DeltaP|, masked below each "
                       "branch's critical stretch) with the sector isolines, or any variable of the sweep. The map's "
                       "data are written as netCDF beside the PNG.")
    m.add_argument("sweep", help="a sweep file (droploon sweep)")
    m.add_argument("--quantity", default="Q", help="Q (default), Q_estimate, sphere_error, s0_star, lambda_s_cap or another sweep variable")
    m.add_argument("--alpha", type=_positive, help="which alpha of the sweep (required if it has several)")
    m.add_argument("--out", type=_output_path, default="map.png", help="output PNG (default: map.png)")
    m.set_defaults(func=cmd_map)

    e = sub.add_parser(
        "fit", help="capillary pressure elastometry: fit K (G h0), gamma0 and R0 to measured pressures (SI units)",
        description="Fit the skin modulus, the interfacial tension and the reference radius to a CSV of measured "
        "pressures (pressure_Pa) and volumes (volume_m3; or area_m2, area_stretch), optional pressure_err_Pa and "
        "order, by the sphere formulas, the spherical-sector formula or the full shape equations. Writes the "
        "parameters (parameter,value,stderr,unit), the residuals per point and a netCDF dataset. See docs/elastometry.md.")
    e.add_argument("data", nargs="?", help="CSV file of measured points")
    e.add_argument("--example", action="store_true", help="fit the built-in synthetic example (parameters and noise printed)")
    e.add_argument("--rn", type=_positive, help="capillary radius Rn in m (required unless --example)")
    e.add_argument("--model", choices=tuple(_model_names()), default="neo-hooke", help="constitutive law (default: neo-hooke)")
    e.add_argument("--method", choices=("full", "sector", "sphere"), default="full", help="model (default: full)")
    e.add_argument("--gamma0", type=_positive, help="fix gamma0 (N/m) instead of fitting it")
    e.add_argument("--r0", type=_positive, help="fix R0 (m) instead of fitting it")
    e.add_argument("--columns", type=_column_mapping, help="column names of the file, e.g. pressure_Pa=dP,volume_m3=V")
    e.add_argument("--keep-all", action="store_true", help="keep points below the critical stretch (excluded by default)")
    e.add_argument("--density-difference", type=float, help="density difference in kg/m^3: report the Bond number of "
                   "every point (with its current radius) and warn where gravity cannot be neglected")
    e.add_argument("--profile", action="store_true", help="profile-likelihood 2-sigma intervals of the fitted parameters "
                   "(a few refits each; default: value +- 2 stderr)")
    e.add_argument("--bootstrap", type=_positive_int, metavar="N", help="parametric bootstrap with N replicates: "
                   "percentile 2-sigma intervals of every parameter (N refits; ~0.5-1 s each for the full model)")
    e.add_argument("--seed", type=int, default=0, help="random seed of --bootstrap (default 0)")
    e.add_argument("--plot", type=_output_path, help="write the data, the three models and the residuals to this PNG")
    e.add_argument("--validity-plot", type=_output_path, help="write the validity map of the sphere and sector formulas "
                   "over (rho, lambda_A) to this PNG")
    e.add_argument("--out", type=_output_path, default="fit.csv", help="results CSV (default: fit.csv); "
                   "the residuals go to <out>_residuals.csv and the dataset to <out>.nc")
    add_law_arguments(e)  # the law's own parameters are given, not fitted
    e.set_defaults(func=cmd_fit)

    f = sub.add_parser("figures", help="regenerate the paper's figures from the package (PNG and PDF, and the data of each as netCDF beside it)")
    f.add_argument("--out", default="figures", help="output directory (default: figures)")
    f.add_argument("--only", help="comma-separated subset, e.g. fig6,fig9 (default: all of fig3 ... fig10)")
    f.add_argument("--quick", action="store_true", help="coarse grids and fewer parameters (under 30 s; for checking, not for print)")
    f.add_argument("--workers", type=_workers, default=None, help="processes for the branches (default: 2, or fewer CPUs)")
    f.set_defaults(func=cmd_figures)
    return parser


def main(argv=None) -> int:
    """Run the command line; exit codes: 0 done, 2 bad input or failure, 3 a branch stopped short."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, RuntimeError, OSError) as exc:
        print(f"droploon: error: {exc}", file=sys.stderr)
        return 2


def run() -> None:  # pragma: no cover - the console script
    """Entry point of the ``droploon`` script: ``main()``, then exit without interpreter teardown.

    Every output file is complete and closed when a command returns; skipping the teardown of
    NumPy, CasADi, xarray and matplotlib saves 0.5-0.8 s per run.
    """
    code = main()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    run()
