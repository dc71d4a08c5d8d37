"""The ``epply`` command line.

Every subcommand validates its input and fails with a one-line message and a
non-zero exit status, without a traceback. Outputs are written atomically.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from . import io
from .model import EPPLY
from .wells import available_wells, well_parameters

WELL_OPTIONS = ("nu", "eps", "tau", "width")


class CLIError(Exception):
    """An input error reported as one line."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise CLIError(message)


def _add_model_options(p: argparse.ArgumentParser) -> None:
    g = p.add_argument_group("material (model units)")
    g.add_argument("--well", default="power_law", help="registered well name")
    g.add_argument("--nu", type=float, help="power-law incline (power_law)")
    g.add_argument("--eps", type=float, help="background fluidity")
    g.add_argument("--tau", type=float, help="yield time outside the well (top_hat)")
    g.add_argument("--width", type=float, help="edge width (smoothed)")
    g.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of a plugin well",
    )
    g.add_argument("--l0", type=float, required=True, help="post-hop width l0")
    g.add_argument("--l-y", dest="l_y", type=float, default=1.0, help="yield strain")
    g.add_argument("--modulus", type=float, default=1.0, help="elastic modulus G")


def model_from_args(args) -> EPPLY:
    """Build the model from parsed options, checking them against the well."""
    if args.well not in available_wells():
        known = ", ".join(available_wells())
        raise CLIError(f"unknown well {args.well!r}; known wells are: {known}")
    accepted = well_parameters(args.well)
    params = {}
    for name in WELL_OPTIONS:
        value = getattr(args, name)
        if value is None:
            continue
        if name not in accepted:
            raise CLIError(
                f"--{name} does not apply to well {args.well!r}; its parameters are "
                f"{', '.join(accepted)}"
            )
        params[name] = value
    for item in args.param:
        name, sep, value = item.partition("=")
        if not sep:
            raise CLIError(f"--param {item!r} must look like NAME=VALUE")
        try:
            params[name] = float(value)
        except ValueError:
            raise CLIError(f"--param {item!r}: {value!r} is not a number") from None
    return EPPLY.from_params(
        args.well, l0=args.l0, l_y=args.l_y, modulus=args.modulus, **params
    )


def _positive_rates(values) -> np.ndarray:
    rates = np.asarray(values, float)
    if not np.all(np.isfinite(rates)):
        raise CLIError(f"--rates must be finite numbers, got {list(values)}")
    if np.any(rates == 0):
        raise CLIError("--rates must not contain 0 (there is no sheared steady state)")
    return rates


def cmd_flow_curve(args) -> int:
    from .steady import flow_curve

    model = model_from_args(args)
    rates = _positive_rates(args.rates)
    io.check_writable(args.csv, force=args.force)
    stress = flow_curve(model, rates)
    io.write_csv(
        args.csv,
        ["shear_rate", "stress"],
        zip(rates.tolist(), stress.tolist()),
        force=args.force,
    )
    if args.plot:
        from .plotting import plot_flow_curve

        fig = plot_flow_curve(rates, stress, model)
        io.save_figure(fig, args.plot, force=args.force)
    for g, s in zip(rates, stress):
        print(f"{g:.6g},{s:.12g}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="epply",
        description="Simulate and fit the EP-PLY model of soft glassy materials.",
    )
    sub = parser.add_subparsers(dest="command", parser_class=_Parser)
    sub.required = True

    p = sub.add_parser("flow-curve", help="exact steady flow curve")
    _add_model_options(p)
    p.add_argument("--rates", type=float, nargs="+", required=True)
    p.add_argument("--csv", required=True, help="output CSV: shear_rate,stress")
    p.add_argument("--plot", help="optional PNG of the flow curve")
    p.add_argument("--force", action="store_true", help="overwrite outputs")
    p.set_defaults(func=cmd_flow_curve)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except (CLIError, ValueError, TypeError, OSError, RuntimeError) as err:
        print(f"epply: error: {err}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("epply: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
