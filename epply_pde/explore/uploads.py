"""Measured curves dropped on the page.

A file above :data:`.measured.MAX_BYTES` is refused before anything is read: in
the browser, which does not send it (the drop zone says "File is too large"),
and again here, in one line beside the drop zone. An accepted file is read by
the package's readers in the "data" worker process, so that reading, whose cost
grows with the file, never holds up the event loop that serves every session;
the text below the drop zone shows its progress (the size and the seconds
spent) until the curve is read. The comparison with the model then runs in the
"views" lane, as part of every job.
"""

from __future__ import annotations

import functools
import os
import time
from typing import Any

import panel as pn

from . import compute as C
from . import workers
from .controls import SMALL, Controls
from .display import Display
from .jobs import Jobs
from .measured import MAX_BYTES, check_size, size_text
from .state import SessionState
from .widgets import CONTROL_WIDTH

__all__ = ["KINDS", "PROGRESS_MS", "Uploads"]

#: the curves the page compares: a reading, a flow curve
KINDS = ("reading", "flow")
#: how often the progress of a read is shown [ms]
PROGRESS_MS = 500


class Uploads:
    """The drop zones of one session and the reading of what is dropped.

    Args:
        state: keeps the curves read
        controls: the messages beside the drop zones
        display: the texts below them and the curves drawn
        jobs: compares a curve read with the model
        doc: the session's Bokeh document (its event loop's callbacks)
    """

    def __init__(
        self,
        state: SessionState,
        controls: Controls,
        display: Display,
        jobs: Jobs,
        doc: Any,
    ):
        self.state, self.controls, self.display = state, controls, display
        self.jobs, self.doc = jobs, doc
        self.droppers = {
            kind: pn.widgets.FileDropper(
                multiple=False,
                width=CONTROL_WIDTH,
                height=70,
                max_file_size=f"{MAX_BYTES // 1_000_000}MB",
                css_classes=[f"drop-{kind}"],
            )
            for kind in KINDS
        }
        for kind, w in self.droppers.items():
            w.param.watch(functools.partial(self._dropped, kind), "value")
        self.fit_text = {
            k: pn.pane.HTML(
                "", width=CONTROL_WIDTH, styles=SMALL, css_classes=[f"fit-{k}"]
            )
            for k in KINDS
        }
        display.fit_text = self.fit_text
        self._tokens = dict.fromkeys(KINDS, 0)  # the newest file of each kind
        self._progress: dict[str, Any] = {}

    @property
    def busy(self) -> bool:
        """Whether a file is being read."""
        return bool(self._progress)

    def _dropped(self, kind: str, event) -> None:
        if event.new:
            filename, content = next(iter(event.new.items()))
            self.accept(kind, filename, content)

    def accept(self, kind: str, filename: str, content: bytes | str) -> None:
        """Read a dropped file in the "data" worker (refused above the limit)."""
        if isinstance(content, str):  # Panel decodes text/* files
            content = content.encode()
        try:
            check_size(filename, len(content))
        except C.ExploreError as err:
            self._refuse(kind, err)
            return
        self.controls.messages[f"data_{kind}"].show("")
        self._tokens[kind] += 1
        token = self._tokens[kind]
        self._show_progress(kind, os.path.basename(filename), len(content))
        try:
            future = workers.worker("data").submit(
                C.read_measured, filename, content, kind
            )
        except RuntimeError as err:  # a broken pool: start a new one next time
            workers.reset_worker("data")
            self._refuse(kind, C.ExploreError(f"worker failed: {err}"))
            return
        done = functools.partial(self._read, kind, token)
        future.add_done_callback(
            lambda f: self.doc.add_next_tick_callback(functools.partial(done, f))
        )

    def _read(self, kind: str, token: int, future) -> None:
        """On the event loop: keep the curve read and compare it with the model."""
        if token != self._tokens[kind]:
            return  # a newer file of this kind was dropped meanwhile
        self._stop_progress(kind)
        try:
            d = future.result()
        except C.ExploreError as err:
            self._refuse(kind, err)
            return
        except Exception as err:  # a crashed worker: the session lives on
            workers.reset_worker("data")
            self._refuse(kind, C.ExploreError(f"could not read the file: {err!r}"))
            return
        self.state.set_data(kind, d)
        self.fit_text[
            kind
        ].object = f"{d.name}: {len(d.x)} points; comparing with the model…"
        self.jobs.request()

    def _refuse(self, kind: str, err: C.ExploreError) -> None:
        self._tokens[kind] += 1  # a file still being read is not shown after this
        self._stop_progress(kind)
        self.controls.messages[f"data_{kind}"].show(str(err))
        self.state.set_data(kind, None)
        self.display.forget_data(kind)

    # ------------------------------------------------------------- progress
    def _show_progress(self, kind: str, name: str, nbytes: int) -> None:
        self._stop_progress(kind)
        started = time.perf_counter()
        text = self.fit_text[kind]

        def tick():
            spent = time.perf_counter() - started
            text.object = f"reading {name} ({size_text(nbytes)})… {spent:.0f} s"

        tick()
        self._progress[kind] = self.doc.add_periodic_callback(tick, PROGRESS_MS)

    def _stop_progress(self, kind: str) -> None:
        callback = self._progress.pop(kind, None)
        if callback is not None:
            self.doc.remove_periodic_callback(callback)
