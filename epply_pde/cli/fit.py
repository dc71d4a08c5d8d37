"""Fitting commands: ``epply fit flow-curve`` and ``epply fit relaxation``; the
other data kinds and joint fits are in :mod:`.fit_kinds`."""

from __future__ import annotations

import argparse
import math

from . import datasource
from .common import (
    CLIError,
    accuracy_from_args,
    add_accuracy_options,
    check_outputs,
    note,
)

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (~5 ms)

if TYPE_CHECKING:
    from typing import Any

    from ..fitting import FitOptions


def _parse_fix(items):
    out = {}
    for item in items or ():
        name, sep, value = item.partition("=")
        if not sep:
            raise CLIError(f"--fix {item!r} must look like NAME=VALUE")
        try:
            out[name.strip()] = float(value)
        except ValueError:
            raise CLIError(f"--fix {item!r}: {value!r} is not a number") from None
    return out


def _print(line: str) -> None:
    print(line, flush=True)


def _posterior_paths(args) -> dict:
    """The posterior's output files: samples CSV and corner PNG (beside the JSON
    unless given)."""
    from pathlib import Path

    if not args.posterior:
        return {}
    stem = Path(args.json)
    return {
        "samples": args.samples or str(stem.with_suffix(".samples.csv")),
        "corner": args.corner or str(stem.with_suffix(".corner.png")),
    }


def _check_outputs(args) -> None:
    check_outputs(args, "json", "plot", "corner", paths=_posterior_paths(args).values())
    if not args.posterior and (args.samples or args.corner):
        raise CLIError("--samples and --corner need --posterior")


def command_record(args: argparse.Namespace) -> dict:
    """The command's own options as parsed (defaults included), for the JSON."""
    out = {}
    for k, v in sorted(vars(args).items()):
        if callable(v):
            continue
        out[k] = v if isinstance(v, (str, int, float, bool, type(None))) else str(v)
    return out


def _write_outputs(args, result, title):
    import dataclasses

    from .. import atomic
    from ..plotting import _pyplot

    options = {**(result.options or {}), "command": command_record(args)}
    result = dataclasses.replace(result, options=options)

    paths = _posterior_paths(args)
    figures = []
    if paths and result.posterior is not None:
        from ..fitting.plot import corner_plot

        header, rows = result.posterior.table()
        atomic.write_csv(paths["samples"], header, rows.tolist(), force=args.force)
        post = dataclasses.replace(result.posterior, files=paths)
        result = dataclasses.replace(result, posterior=post)
        figures.append((paths["corner"], lambda: corner_plot(post)))
    atomic.write_text(args.json, result.to_json(), force=args.force)
    if args.plot:
        figures.insert(0, (args.plot, lambda: result.plot(title=title)))
    for path, make in figures:
        fig = make()
        try:
            atomic.save_figure(fig, path, force=args.force)
        finally:
            _pyplot().close(fig)


def _source(data) -> dict:
    return {
        "path": data.path,
        "sample": data.sample,
        "columns": list(data.columns),
        "units": list(data.units),
        "assumed_units": list(data.assumed_units),
        "dropped_lines": list(data.dropped_lines),
        "dropped": [
            {"line": n, "reason": r}
            for n, r in zip(data.dropped_lines, data.drop_reasons, strict=True)
        ],
        **datasource.source(data),
    }


def fit_options(args: argparse.Namespace) -> FitOptions:
    """The one FitOptions of a fit command's flags (every ``epply fit`` command
    takes the same names with the same meanings; what a flag leaves out is the
    FitOptions default, which the help states)."""
    from ..fitting import FitOptions

    more: dict[str, Any] = {}
    if hasattr(args, "accuracy"):
        from ..accuracy import resolve

        level, rtol = accuracy_from_args(args)
        more["accuracy"] = resolve(level, rtol=rtol) if rtol else level
    if getattr(args, "compare_nu", None) is not None:
        more["compare_nu"] = args.compare_nu
    nu = getattr(args, "nu", None)
    try:
        return FitOptions(
            well=args.well, fixed=_parse_fix(args.fix), solvent=_solvent(args),
            nu="auto" if nu is None else nu, starts=args.starts, screen=args.screen,
            seed=args.seed, progress=_print, **more,
        )  # fmt: skip
    except ValueError as err:
        raise CLIError(str(err)) from None


def _solvent(args):
    """ "compare", True or False from --solvent (and the old --eta-s): the one
    meaning of FitOptions.solvent, for every kind."""
    if args.eta_s:
        note("--eta-s is now --solvent yes (the default compares both); the old "
             "spelling goes in 0.3")  # fmt: skip
        return True
    return {"compare": "compare", "yes": True, "no": False}[args.solvent]


def _posterior(args):
    """False, or the PosteriorOptions of the posterior flags."""
    from ..fitting import PosteriorOptions

    if not args.posterior:
        return False
    pool = None
    if args.jobs > 1:
        import multiprocessing

        pool = multiprocessing.get_context("spawn").Pool(args.jobs)
    try:
        return PosteriorOptions(
            walkers=args.walkers,
            steps=args.steps,
            noise=args.noise,
            seed=args.seed,
            pool=pool,
        )
    except ValueError as err:
        raise CLIError(str(err)) from None


def _close(post) -> None:
    if post and post.pool is not None:
        post.pool.close()
        post.pool.join()


def cmd_fit_flow_curve(args: argparse.Namespace) -> int:
    """``epply fit flow-curve``: read, fit, write the JSON (and the plot)."""
    from ..fitting import fit_flow_curve

    _check_outputs(args)
    options = fit_options(args)
    data = datasource.read("flow_curve", args, rate_column=args.rate_column,
                           stress_column=args.stress_column,
                           sample_column=args.sample_column)  # fmt: skip
    label = f" [{data.sample}]" if data.sample else ""
    _print(
        f"{data.path}{label}: {len(data.rates)} points, "
        f"{data.rates.min():.3g} to {data.rates.max():.3g} 1/s"
        + (f"; {len(data.dropped_lines)} rows dropped" if data.dropped_lines else "")
    )
    for line in data.dropped_rows():
        _print(f"  dropped {line}")
    post = _posterior(args)
    try:
        result = fit_flow_curve(
            data.rates,
            data.stress,
            options=options,
            posterior=post,
            source=_source(data),
        )
    finally:
        _close(post)
    _write_outputs(args, result, f"{data.path}{label}")
    _print(result.summary())
    return 0


def cmd_fit_relaxation(args: argparse.Namespace) -> int:
    """``epply fit relaxation``: read, fit, write the JSON (and the plot)."""
    from ..datafiles import read_flow_curve
    from ..fitting import fit_relaxation

    _check_outputs(args)
    for flag in ("step", "rate", "t_train", "nu"):
        v = getattr(args, flag)
        if v is not None and not math.isfinite(v):
            name = flag.replace("_", "-")
            raise CLIError(f"--{name} {v!r} must be a finite number")
    if args.t_train is not None and args.t_train < 0:
        raise CLIError(f"--t-train {args.t_train:g} must be >= 0 (seconds)")
    if args.t_train and not args.rate:
        msg = "--t-train needs --rate (the conditioning rate before training, 1/s)"
        raise CLIError(msg)
    if args.step == 0:
        raise CLIError("--step 0 gives no reading; give the step strain (0.01 = 1 %)")
    if args.kind == "stress" and args.step is None:
        msg = "--kind stress needs --step-strain (the step strain; 0.01 = 1 %)"
        raise CLIError(msg)
    from ..protocols import ResidualStressProbe

    options = fit_options(args)
    data = datasource.read("relaxation", args, time_column=args.time_column,
                           value_column=args.value_column, kind=args.kind)  # fmt: skip
    if data.kind == "stress" and args.step is None:
        msg = (
            f"{data.path}: column {data.columns[1]!r} is a stress; give the step "
            "strain with --step-strain (or --kind modulus if it is G(t))"
        )
        raise CLIError(msg)
    source = _source(data)
    flow = None
    if args.flow_curve:
        fc = read_flow_curve(
            args.flow_curve,
            rate_column=args.rate_column,
            stress_column=args.stress_column,
            sample=args.flow_sample,
        )
        flow = (fc.rates, fc.stress)
        source["flow_curve"] = _source(fc)
    probe = ResidualStressProbe(
        args.rate or 0.0, args.t_train or 0.0, args.step, float(data.times[-1])
    )
    from ..fitting.readings import describe_probe

    label = f" [{data.sample}]" if data.sample else ""
    _print(
        f"{data.path}{label}: {len(data.times)} points ({data.kind}), "
        f"{data.times[0]:.3g} to {data.times[-1]:.3g} s; {describe_probe(probe)}"
        + (f"; {len(data.dropped_lines)} rows dropped" if data.dropped_lines else "")
    )
    for read in (data, fc) if args.flow_curve else (data,):
        for line in read.dropped_rows():
            _print(f"  dropped {read.path} {line}")
    post = _posterior(args)
    try:
        result = fit_relaxation(
            data.times,
            data.values,
            kind=data.kind,
            probe=probe,
            flow_curve=flow,
            options=options,
            posterior=post,
            source=source,
        )
    finally:
        _close(post)
    _write_outputs(args, result, f"{data.path}{label}")
    _print(result.summary())
    return 0


def add_commands(subparsers: argparse._SubParsersAction):
    """Register ``epply fit flow-curve`` and ``epply fit relaxation``.

    Returns:
        (the ``epply fit`` subparsers, the function adding the shared options),
        for :func:`.fit_kinds.add_commands` to register the other data kinds
    """
    fit = subparsers.add_parser("fit", help="fit EP-PLY to measured data")
    sub = fit.add_subparsers(dest="fit_command", parser_class=type(fit))
    sub.required = True
    _add_flow_curve(sub)
    _add_relaxation(sub)
    return sub, add_fit_options


def add_fit_options(p: argparse.ArgumentParser, data: bool = True) -> None:
    """Add the options every ``epply fit`` command shares (with `data`: the data
    file, its curve and its step) and the posterior's."""
    if data:
        p.add_argument(
            "data", help="data file (CSV, TSV, TRIOS, RheoCompass text, .xlsx)"
        )
        p.add_argument("--sample", help="the curve to fit when the file holds several")
        datasource.add_step_option(p)
    p.add_argument("--json", required=True, help="output JSON of the fit")
    p.add_argument("--plot", help="optional PNG: data, fit and residuals")
    p.add_argument("--well", default="power_law", help="the well")
    p.add_argument(
        "--fix", action="append", metavar="NAME=VALUE",
        help="hold a parameter fixed, e.g. --fix nu=2 (repeatable)",
    )  # fmt: skip
    p.add_argument(
        "--nu", type=float,
        help="the well's power-law incline (default: auto: fitted where a flow "
        "curve is among the curves, its shape fixes it; else held at 2, the "
        "paper's value)",
    )  # fmt: skip
    p.add_argument("--starts", type=int, default=3, help="starting points polished")
    p.add_argument(
        "--screen", type=int,
        help="candidates screened for the starts (default: 12 with a flow "
        "curve, 8 for a conditioned probe, 16 for other time-stepped curves, "
        "24 for the others)",
    )  # fmt: skip
    p.add_argument("--seed", type=int, default=0, help="seed of the candidates")
    p.add_argument(
        "--solvent", choices=("compare", "yes", "no"), default="compare",
        help="the solvent term eta_s*rate (a flow curve, a start-up; "
        "eta_s*omega in G''): compare fits without and with it where a curve "
        "sees it and keep the lower BIC, yes: fit it, no: eta_s = 0 (--fix "
        "eta_s=V holds a known viscosity)",
    )  # fmt: skip
    p.add_argument("--eta-s", action="store_true", help=argparse.SUPPRESS)
    p.add_argument("--force", action="store_true", help="overwrite outputs")
    _posterior_options(p)


def _posterior_options(p: argparse.ArgumentParser) -> None:
    """Add the options of the posterior sampling (emcee)."""
    g = p.add_argument_group("posterior (emcee)")
    g.add_argument("--posterior", action="store_true",
                   help="sample the posterior (log-normal errors, bounds as "
                   "priors)")  # fmt: skip
    g.add_argument("--samples", help="CSV of the samples (default: beside --json)")
    g.add_argument("--corner", help="corner plot PNG (default: beside --json)")
    g.add_argument(
        "--walkers", type=int,
        help="emcee walkers (default: max(24, 4 x the free parameters))",
    )  # fmt: skip
    g.add_argument("--steps", type=int, default=400, help="steps per walker")
    g.add_argument(
        "--noise",
        type=float,
        help="the data's log-normal sigma if known (default: fitted)",
    )
    g.add_argument("--jobs", type=int, default=1,
                   help="processes for the walkers")  # fmt: skip


def _add_flow_curve(sub: argparse._SubParsersAction) -> None:
    """Register ``epply fit flow-curve``."""
    p = sub.add_parser(
        "flow-curve", help="fit a steady flow curve (and Herschel-Bulkley)"
    )
    add_fit_options(p)
    p.add_argument("--rate-column", help="name or number of the shear-rate column")
    p.add_argument("--stress-column", help="name or number of the stress column")
    p.add_argument("--sample-column", help="the column telling curves apart")
    p.add_argument(
        "--compare-nu", type=float, metavar="NU",
        help="also fit each variant with nu held at NU; BIC chooses",
    )  # fmt: skip
    p.set_defaults(func=cmd_fit_flow_curve)


def _add_relaxation(sub: argparse._SubParsersAction) -> None:
    """Register ``epply fit relaxation``."""
    p = sub.add_parser("relaxation", help="fit a stress relaxation or G(t) curve")
    add_fit_options(p)
    p.add_argument("--time-column", help="name or number of the time column")
    p.add_argument("--value-column", help="name or number of the stress/G(t) column")
    p.add_argument("--kind", choices=("stress", "modulus"), help="what the values are")
    datasource.add_step_strain(p, "step strain (0.01 = 1 %%); default unknown")
    p.add_argument("--rate", type=float, help="conditioning rate [1/s]; default: none")
    p.add_argument("--t-train", dest="t_train", type=float, help="training time [s]")
    p.add_argument("--flow-curve", help="a flow curve of the same material: joint fit")
    p.add_argument("--flow-sample", help="the curve to use in the --flow-curve file")
    p.add_argument("--rate-column", help="shear-rate column of --flow-curve")
    p.add_argument("--stress-column", help="stress column of --flow-curve")
    add_accuracy_options(p, default="fast")
    p.set_defaults(func=cmd_fit_relaxation)
