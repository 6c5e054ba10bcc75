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
    return shells.law_from_name(args.model, args.alpha, **kwargs)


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
    from figures.paper import FIGURES, all_figures

    only = args.only.split(",") if args.only else None
    unknown = sorted(set(only or ()) - set(FIGURES))
    if unknown:
        raise ValueError(f"unknown figure(s) {unknown}; choose from {list(FIGURES)}")
    for path in all_figures(args.out, only=only):
        print(f"wrote {path}")
    return 0


def _stretch_list(text: str):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected comma-separated numbers, got {text!r}")
    if any(v <= 0 for v in values):
        raise argparse.ArgumentTypeError("area stretches must be > 0")
    return values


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
    add_law_arguments(t)
    t.set_defaults(func=cmd_trace)

    f = sub.add_parser("figures", help="regenerate the paper's figures from the package (PNG, and the data of each as netCDF beside it)")
    f.add_argument("--out", default="figures", help="output directory (default: figures)")
    f.add_argument("--only", help="comma-separated subset, e.g. fig3,fig6 (default: all)")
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
