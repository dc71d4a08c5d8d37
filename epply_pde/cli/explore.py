"""``epply explore``: the explorer in the browser (the optional extra ``explore``)."""

from __future__ import annotations

from .common import CLIError

TYPE_CHECKING = False  # typing.TYPE_CHECKING without importing typing

if TYPE_CHECKING:
    import argparse

EXTRA_HINT = 'pip install "epply-pde[explore]"'


def cmd_explore(args: argparse.Namespace) -> int:
    """``epply explore``: serve the explorer on ``--port`` until Ctrl-C."""
    if not 0 <= args.port <= 65535:
        raise CLIError(f"--port {args.port} must be between 0 and 65535")
    try:
        from ..explore.app import serve
    except ImportError as err:
        raise CLIError(
            f"epply explore needs the explore extra ({err.name or err} is missing): "
            f"{EXTRA_HINT}"
        ) from None

    def ready(url: str):
        """Say where the explorer is served."""
        print(f"epply explore: serving {url} (Ctrl-C stops it)", flush=True)

    try:
        serve(args.port, open_browser=not args.no_browser, ready=ready)
    except KeyboardInterrupt:
        return 0
    except OSError as err:  # e.g. the port is taken
        msg = f"cannot serve on 127.0.0.1:{args.port}: {err.strerror or err}"
        raise CLIError(msg) from None
    return 0


def add_commands(sub: argparse._SubParsersAction) -> None:
    """Register ``explore``."""
    p = sub.add_parser(
        "explore",
        help="explore the residual stress probe in the browser (local server)",
    )
    p.add_argument("--port", type=int, default=5006, help="port on 127.0.0.1")
    p.add_argument(
        "--no-browser",
        dest="no_browser",
        action="store_true",
        help="do not open a browser; print the address only",
    )
    p.set_defaults(func=cmd_explore)
