"""What every ``epply`` command shares: the parser, the material and accuracy
options, output checks and one-line errors and notes.

Library modules never import this package; the commands call the library.
"""

from __future__ import annotations

import argparse
import math
import re
import sys

from ..accuracy import LEVELS, resolve

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing (~5 ms)

if TYPE_CHECKING:
    import os
    from collections.abc import Iterable, Sequence

    import numpy as np
    from numpy.typing import ArrayLike

    from ..model import EPPLY

# numpy, file output, the model and the wells (numba) are imported by the
# functions that use them: `epply --help` and `epply materials` start without them

WELL_OPTIONS = ("nu", "eps", "tau", "width")


class CLIError(Exception):
    """An input error reported as one line."""


def note(message: str) -> None:
    """Print one line on stderr, e.g. that an old spelling is deprecated."""
    print(f"epply: note: {message}", file=sys.stderr)


# a negative number in any notation a person types: -0.01, -1e-2, -1E+3, -inf, -nan
_NEGATIVE_NUMBER = re.compile(
    r"^-(?:(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|inf|infinity|nan)$", re.IGNORECASE
)


class DefaultsFormatter(argparse.HelpFormatter):
    """Help that states every default: "(default: X)" after each option that has
    one and does not say it already (flags that are off by default, and options
    whose absence means "not given", stay as they are)."""

    def _get_help_string(self, action):
        text = action.help or ""
        d = action.default
        if (
            "(default" in text
            or d is None
            or d is False
            or d == []
            or d is argparse.SUPPRESS
            or not action.option_strings
        ):
            return text
        return f"{text} (default: {d})"


class Parser(argparse.ArgumentParser):
    """One-line errors, and negative numbers read as values in every notation
    (argparse itself only recognises -1 and -0.01, so '--rate -1e-2' would fail);
    every default stated in the help (:class:`DefaultsFormatter`)."""

    def __init__(self, *args, **kwargs):
        kwargs.setdefault("formatter_class", DefaultsFormatter)
        super().__init__(*args, **kwargs)
        self._negative_number_matcher = _NEGATIVE_NUMBER

    def error(self, message: str):  # one line, no usage dump
        """Raise :class:`CLIError` with argparse's message: one line, no usage dump."""
        raise CLIError(message)


class _Renamed(argparse.Action):
    """An old flag that still works for one release, with a note on stderr."""

    def __init__(self, option_strings, dest, new, **kwargs):
        self.new = new
        super().__init__(option_strings, dest, **kwargs)

    def __call__(self, parser, namespace, values, option_string=None):
        note(f"{option_string} is now {self.new}; the old spelling goes in 0.3")
        setattr(namespace, self.dest, values)


# ------------------------------------------------------------------- material


def add_model_options(p: argparse.ArgumentParser) -> None:
    """The material flags (``--well`` and its parameters, in model units)."""
    g = p.add_argument_group("material (model units)")
    g.add_argument("--well", default="power_law", help="registered well name")
    g.add_argument(
        "--nu", type=float, help="power-law incline (power_law; default: the well's, 2)"
    )
    g.add_argument(
        "--eps", type=float, help="background fluidity (default: the well's, 0)"
    )
    g.add_argument(
        "--tau",
        type=float,
        help="yield time outside the well (top_hat, smoothed; default: the well's, 1)",
    )
    g.add_argument(
        "--width", type=float, help="edge width (smoothed; default: the well's, 0.05)"
    )
    g.add_argument(
        "--param",
        action="append",
        default=[],
        metavar="NAME=VALUE",
        help="a parameter of a plugin well",
    )
    g.add_argument(
        "--l0", type=float, required=True, help="post-hop width l0 (0: rebirth at 0)"
    )
    g.add_argument("--l-y", dest="l_y", type=float, default=1.0, help="yield strain")
    g.add_argument("--modulus", type=float, default=1.0, help="elastic modulus G")
    g.add_argument(
        "--alpha",
        type=float,
        default=0.0,
        help="mechanical noise alpha (diffusivity alpha*Y; HL: top_hat, --l0 0)",
    )


def model_from_args(args: argparse.Namespace) -> EPPLY:
    """Build the model from parsed options, checking them against the well."""
    from ..model import EPPLY
    from ..wells import available_wells, well_parameters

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
    alpha = getattr(args, "alpha", 0.0)
    try:
        return EPPLY.from_params(
            args.well, l0=args.l0, l_y=args.l_y, modulus=args.modulus, alpha=alpha,
            **params,
        )  # fmt: skip
    except ValueError as err:
        raise CLIError(str(err)) from None


# ------------------------------------------------------------------- accuracy


def add_accuracy_options(
    p: argparse.ArgumentParser, default: str | None = "default"
) -> None:
    """``--accuracy LEVEL`` and ``--rtol`` (``--preset`` still works, with a note)."""
    g = p.add_argument_group("accuracy")
    levels = ", ".join(LEVELS)
    # None: the scene's own level (epply run, epply sweep)
    stated = "" if default else " (default: the scene's [run] accuracy)"
    g.add_argument(
        "--accuracy", default=default, metavar="LEVEL", help=f"one of {levels}{stated}"
    )
    g.add_argument(
        "--preset",
        dest="accuracy",
        action=_Renamed,
        new="--accuracy",
        help=argparse.SUPPRESS,
    )
    g.add_argument(
        "--rtol",
        type=float,
        help="override the level's step tolerance (default: the level's)",
    )


def accuracy_from_args(args: argparse.Namespace) -> tuple[str | None, float | None]:
    """Validated (accuracy level, rtol) of the accuracy flags (None: not given)."""
    level = args.accuracy
    if level is not None and level not in LEVELS:
        raise CLIError(
            f"--accuracy {level!r}: use one of {', '.join(LEVELS)} (an accuracy "
            "level; the paper's materials are run as `epply run NAME`)"
        )
    if args.rtol is not None and not (math.isfinite(args.rtol) and args.rtol > 0):
        raise CLIError(f"--rtol {args.rtol!r} must be a positive number, e.g. 1e-5")
    if args.rtol is not None:
        try:
            resolve(level or "default", rtol=args.rtol)
        except ValueError as e:
            raise CLIError(f"--rtol: {e}") from None
    return level, args.rtol


def add_run_options(p: argparse.ArgumentParser) -> None:
    """The accuracy flags and the outputs of a simulating command (``--csv``,
    ``--plot``, ``--force``, ``--progress``)."""
    add_accuracy_options(p)
    g = p.add_argument_group("output")
    g.add_argument("--csv", required=True, help="output CSV")
    g.add_argument("--plot", help="optional PNG")
    g.add_argument("--force", action="store_true", help="overwrite existing outputs")
    g.add_argument("--progress", action="store_true", help="show a progress bar")


def run_kwargs(args: argparse.Namespace) -> dict:
    """The options of Protocol.run that the accuracy and progress flags give."""
    from ..accuracy import resolve

    level, rtol = accuracy_from_args(args)
    out: dict[str, object] = {"accuracy": resolve(level, rtol=rtol)}
    if getattr(args, "progress", False):
        out["tracker"] = "progress"
    return out


# -------------------------------------------------------------------- helpers


def positive_rates(values: Iterable[float], name: str = "--rates") -> np.ndarray:
    """`values` as a float array, checked finite and nonzero (the flag `name` in
    the error)."""
    import numpy as np

    rates = np.asarray(values, float)
    if not np.all(np.isfinite(rates)):
        raise CLIError(f"{name} must be finite numbers, got {list(values)}")
    if np.any(rates == 0):
        raise CLIError(f"{name} must not contain 0 (there is no sheared steady state)")
    return rates


def increasing_times(values: Iterable[float], name: str = "--times") -> np.ndarray:
    """`values` as a float array, checked positive, finite and strictly
    increasing (the flag `name` in the error)."""
    import numpy as np

    t = np.asarray(values, float)
    if not np.all(np.isfinite(t)) or np.any(t <= 0):
        raise CLIError(f"{name} must be positive finite numbers")
    if np.any(np.diff(t) <= 0):
        raise CLIError(f"{name} must be strictly increasing")
    return t


FIGURES = ("plot", "kymograph", "corner")
"""The output flags that name an image: their format is checked before a run."""


def check_outputs(
    args: argparse.Namespace,
    *names,
    paths: Iterable[str | os.PathLike[str]] = (),
    folder: str | os.PathLike[str] | None = None,
    nbytes: float = 0.0,
) -> None:
    """Check every output a command writes, before it computes anything.

    The one check of every writing command (simulations, ``run``, ``sweep`` and
    the fits): each file named by the flags `names` (and each of `paths`) may be
    written (it exists only with ``--force``; its folder exists or can be made,
    and a file can really be created there: read-only folders and file systems
    are found now), a figure has an image format matplotlib writes, an output
    `folder` can be written, and the file system has room for `nbytes` (what is
    known of the outputs' size) and a margin.

    Raises:
        CLIError: one line naming the output, what is wrong and the fix
    """
    from pathlib import Path

    from .. import atomic

    force = getattr(args, "force", False)
    targets = [(f"--{n}", getattr(args, n, None)) for n in names]
    targets += [("output", p) for p in paths]
    try:
        for flag, path in targets:
            if not path:
                continue
            atomic.check_writable(path, force=force, probe=True)
            if flag.lstrip("-") in FIGURES:
                atomic.figure_format(path, flag)
        if folder is not None:
            atomic.check_folder_writable(folder)
        files = [Path(p).parent for _, p in targets if p]
        where = Path(folder) if folder is not None else (files[0] if files else None)
        if where is not None:
            atomic.check_space(where, nbytes)
    except (ValueError, OSError) as e:
        raise CLIError(str(e)) from None


def write_table(
    args: argparse.Namespace, header: Sequence[str], columns: Sequence[ArrayLike]
) -> None:
    """Write `columns` (equal lengths) under `header` to ``args.csv``, atomically
    (``args.force`` to overwrite)."""
    import numpy as np

    from .. import atomic

    atomic.write_csv(
        args.csv,
        header,
        zip(*[np.asarray(c).tolist() for c in columns]),
        force=args.force,
    )
