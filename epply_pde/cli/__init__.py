"""The ``epply`` command line.

Every subcommand validates its input and fails with a one-line message and a
non-zero exit status, without a traceback. Outputs are written atomically. The
commands live by role: :mod:`.simulate` (flow-curve, rsp, startup, creep, saos,
laos), :mod:`.scenes` (run, materials, sweep), :mod:`.fit` and :mod:`.inspection`
(the steps of a data file); :mod:`.common` holds what they share, and
:mod:`.datasource` how a fit command reads its step of a file. Library modules
never import this package.
"""

from __future__ import annotations

import os
import sys
import warnings

from .common import CLIError, Parser, note

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    from collections.abc import Sequence

__all__ = ["CLIError", "build_parser", "main"]


def build_parser() -> Parser:
    """The ``epply`` parser with every subcommand registered (imports no heavy
    module)."""
    from . import explore, fit, fit_kinds, inspection, scenes, simulate

    parser = Parser(
        prog="epply",
        description="Simulate and fit the EP-PLY model of soft glassy materials.",
    )
    sub = parser.add_subparsers(dest="command", parser_class=Parser)
    sub.required = True
    simulate.add_commands(sub)
    scenes.add_commands(sub)
    fit_kinds.add_commands(*fit.add_commands(sub))
    inspection.add_commands(sub)
    explore.add_commands(sub)
    return parser


def _one_line_warning(message, category, filename, lineno, file=None, line=None):
    note(" ".join(str(message).split()))


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``epply`` on `argv` (default: ``sys.argv[1:]``) and return the exit status:
    0 on success, 2 on a bad input (one line on stderr), 130 on Ctrl-C."""
    parser = build_parser()
    old = warnings.showwarning
    warnings.showwarning = _one_line_warning  # library notes as one line on stderr
    try:
        args = parser.parse_args(argv)
        return args.func(args)
    except (CLIError, ValueError, TypeError, OSError, RuntimeError) as err:
        print(f"epply: error: {one_line(err)}", file=sys.stderr)
        for line in getattr(err, "choices", ()):  # the steps to choose from
            print(line, file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("epply: interrupted", file=sys.stderr)
        return 130
    except Exception as err:  # a bug: still one line (EPPLY_TRACEBACK=1 shows it)
        if os.environ.get("EPPLY_TRACEBACK"):
            raise
        print(
            f"epply: error: internal error ({type(err).__name__}: {one_line(err)}); "
            "please report it with the command (EPPLY_TRACEBACK=1 shows where)",
            file=sys.stderr,
        )
        return 2
    finally:
        warnings.showwarning = old


def one_line(err: BaseException) -> str:
    """The message of `err` on one line (some libraries, h5py among them, put
    newlines in theirs)."""
    return " ".join(str(err).split()) or type(err).__name__


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
