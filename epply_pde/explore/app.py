"""The explorer's page: one :class:`Explorer` per browser session, and the server.

An Explorer is composed of one object per role, each in its module:

- :class:`~.state.SessionState`: the settings, the data, the session's caches;
- :class:`~.controls.Controls`: the widgets; :func:`.layout.page` places them;
- :class:`~.callbacks.Callbacks`: what a change of a control does;
- :class:`~.jobs.Jobs`: what a change computes, in the worker processes of
  :mod:`.workers`, and in which order its results are drawn;
- :class:`~.display.Display` and :class:`~.views.Views`: the drawing;
- :class:`~.uploads.Uploads` and :class:`~.exports.Exports`: data in and out.

Every number comes from :mod:`.compute`. The server's event loop only moves
widgets and arrays, so the page answers while the package computes.

Why Panel (HoloViz, on Bokeh): a maintained PyData library whose pages are plain
Python served by a local Tornado server, with every script shipped in the wheels
(no CDN, no JavaScript build); Bokeh brings log axes, images, hover tooltips and
sources that send only the arrays that changed; Panel adds the form widgets
(typed numbers, a file drop zone, downloads) and the sessions. Streamlit reruns
the whole script on every change; Dash needs a callback graph and Plotly;
ipywidgets needs a Jupyter server.
"""

from __future__ import annotations

import signal
import threading
from collections.abc import Callable
from typing import Any

import panel as pn

from . import compute as C
from . import layout, workers
from .callbacks import Callbacks
from .controls import Controls
from .display import Display
from .exports import Exports
from .jobs import Jobs
from .state import SessionState
from .uploads import Uploads
from .views import Views

__all__ = ["Explorer", "app", "serve"]


class Explorer:
    """One browser session: its state, controls, views, jobs, data in and out.

    Args:
        doc: the session's Bokeh document (default: Panel's current one)
    """

    def __init__(self, doc: Any = None):
        self.doc = pn.state.curdoc if doc is None else doc
        self.state = SessionState()
        self.views = Views()
        self.controls = Controls(self.state)
        self.display = Display(self.state, self.views, self.controls)
        self.exports = Exports(self.state, self.display, self.controls)
        self.display.on_reading.append(self.exports.name_scene)
        self.jobs = Jobs(
            self.state, self.display, self.controls.status, self.doc, self._refusal
        )
        self.callbacks = Callbacks(self.state, self.controls, self.display, self.jobs)
        self.controls.wire(self.callbacks)
        self.uploads = Uploads(
            self.state, self.controls, self.display, self.jobs, self.doc
        )
        self.page = layout.page(self.controls, self.views, self.uploads, self.exports)
        self.jobs.request()

    def _refusal(self, err: C.ExploreError | None) -> None:
        """The package refused a setting (None: it accepts them again)."""
        if err is None:
            self.controls.clear_errors()
        else:
            self.controls.show_error(err)
        self.exports.set_enabled(err is None)


def app() -> pn.Column:
    """The page of one browser session."""
    pn.extension("filedropper")
    return Explorer().page


def serve(
    port: int = 5006,
    *,
    open_browser: bool = True,
    address: str = "127.0.0.1",
    ready: Callable[[str], None] | None = None,
) -> None:
    """Serve the explorer on `address`:`port` until interrupted (Ctrl-C, SIGTERM).

    Args:
        port: the port (0: any free one)
        open_browser: open the page in the default browser
        address: the interface (the local machine only, by default)
        ready: called with the page's address once the port is bound

    Raises:
        OSError: if the port cannot be bound (checked before anything starts)
    """
    server = pn.serve(
        {"/": app},
        port=port,
        address=address,
        websocket_origin=[f"127.0.0.1:{port}", f"localhost:{port}"],
        show=False,
        start=False,
        title="epply explore",
        verbose=False,
    )  # binds the port now: a taken port fails before the workers start
    loop = server.io_loop
    if ready is not None:
        ready(f"http://{address}:{server.port}/")
    previous = signal.signal(
        signal.SIGTERM, lambda *_: loop.add_callback_from_signal(loop.stop)
    )
    # the workers start (and compile) while the server already answers
    threading.Thread(
        target=workers.warm_up, name="epply-explore-warm-up", daemon=True
    ).start()
    try:
        server.start()
        if open_browser:
            loop.add_callback(server.show, "/")
        loop.start()
    finally:
        signal.signal(signal.SIGTERM, previous)
        server.stop()
        workers.reset_all()
