"""The compute jobs of one session: what a change computes, where, and in which
order its results are drawn.

A change of the controls (:meth:`Jobs.request`) is dispatched on the next tick,
so that the changes of one message (a slider key press moves the slider's value
and its "let go" value) make one job. The settings are checked first, on the
event loop (:func:`.compute.validate`, well under a millisecond): a refused
setting shows its message at once and computes nothing. Then each compute lane
(:data:`COMPUTE_LANES`) runs its stages in its worker process:

- "reading": the reading of every step, with the session's trained states;
- "views": the flow curve, P(l) and the kymograph, then the residuals against
  the dropped data.

A stage whose result the session already holds (:attr:`.state.SessionState.
results`) is drawn without asking the worker. An idle lane starts on the newest
settings; a busy one is marked pending and restarts on the newest settings when
it finishes; a lane whose job was overtaken skips its remaining stages; and a
result older than the one shown is never drawn.

While a slider is dragged the job is a *draft* (:func:`.compute.draft_accuracy`,
no residuals); letting it go computes at the accuracy chosen. A draft looks up
the refined result first, so a slider dragged back shows refined views.
"""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Callable, Hashable
from typing import Any

from panel.io import hold

from . import compute as C
from . import workers
from .display import Display
from .state import SessionState
from .widgets import Status

__all__ = ["BUSY_AFTER_MS", "COMPUTE_LANES", "Job", "Jobs", "Stage", "lane_stages"]

#: a change slower than this shows the spinner [ms]
BUSY_AFTER_MS = 300
#: the lanes every change runs (the "data" lane reads dropped files)
COMPUTE_LANES = ("reading", "views")
REFUSED = (
    "<span style='color:#b00020'>not updated: the package refused a setting (its "
    "message is beside the control)</span>"
)


@dataclasses.dataclass(frozen=True)
class Job:
    """One change to compute.

    Attributes:
        gen: its number (newer changes, higher numbers)
        settings: the settings it computes
        data: the measured curves to compare with, ``(kind, id, Measured)``
        started: when the change was made (``time.perf_counter()`` [s])
        draft: a slider is being dragged: a coarser, quicker result
    """

    gen: int
    settings: C.Settings
    data: tuple
    started: float
    draft: bool


@dataclasses.dataclass(frozen=True)
class Stage:
    """One result of a job: its name, what it depends on, how to compute it.

    Attributes:
        name: "reading", "flow", "states", "fit_reading" or "fit_flow"
        key: what the result depends on (the session keeps it under this key)
        fn, args, kwargs: the call that computes it, in a worker process
        also: a key whose result serves as well (a draft's refined result)
    """

    name: str
    key: Hashable
    fn: Callable
    args: tuple
    kwargs: dict = dataclasses.field(default_factory=dict)
    also: Hashable | None = None


def lane_stages(lane: str, job: Job) -> list[Stage]:
    """The stages a lane computes for `job`, in order."""
    s, draft = job.settings, job.draft

    def keyed(name, key):  # a draft's own key, and the refined one it can use
        return (name, key, draft), ((name, key, False) if draft else None)

    if lane == "reading":
        key, also = keyed("reading", C.reading_key(s))
        return [Stage("reading", key, C.reading_job, (s, draft), also=also)]
    key, also = keyed("states", C.states_key(s))
    stages = [  # P(l) first: the flow curve is quicker, and arrives with it
        Stage("states", key, C.states, (s,), {"draft": draft}, also=also),
        Stage("flow", ("flow", C.flow_key(s)), C.flow, (s,)),
    ]
    if draft:
        return stages  # the residuals when the slider is let go
    scales = (s.tau0, s.stress_scale, s.strain_scale)
    for kind, ident, d in job.data:
        base = C.states_key(s) if kind == "reading" else C.flow_key(s)
        key = ("fit", kind, ident, base, scales)
        stages.append(Stage(f"fit_{kind}", key, C.residual, (s, d)))
    return stages


class Jobs:
    """The compute jobs of one session (see the module).

    Args:
        state: the session: its settings, data and caches
        display: draws the results
        status: the status line
        doc: the session's Bokeh document (its event loop's callbacks)
        on_refusal: called with the package's refusal of a setting, and with
            None when a result shows the settings are accepted again
    """

    def __init__(
        self,
        state: SessionState,
        display: Display,
        status: Status,
        doc: Any,
        on_refusal: Callable[[C.ExploreError | None], None],
    ):
        self.state = state
        self.display = display
        self.status = status
        self.doc = doc
        self.on_refusal = on_refusal
        self.gen = 0  # the newest change
        self.draft = False  # whether the newest change is a draft
        self.error: C.ExploreError | None = None
        self.running = dict.fromkeys(COMPUTE_LANES, False)
        self.pending = dict.fromkeys(COMPUTE_LANES, False)
        self.shown: dict[str, int] = {}  # stage -> the job it came from
        self._scheduled = False
        self._final = False
        self._requested_at = time.perf_counter()

    # ------------------------------------------------------------ requests
    def request(self, final: bool = True) -> None:
        """The settings changed (`final`: not a slider being dragged): compute
        them, once per tick whatever the number of changes."""
        self._final = self._final or final
        if not self._scheduled:
            self._scheduled = True
            self._requested_at = time.perf_counter()
            self.doc.add_next_tick_callback(self._dispatch)

    def _dispatch(self) -> None:
        with hold(self.doc):  # what a change draws goes in one message
            self._dispatch_held()

    def _dispatch_held(self) -> None:
        self._scheduled = False
        self.draft, self._final = not self._final, False
        self.gen += 1
        try:
            C.validate(self.state.settings)
        except C.ExploreError as err:
            self._refuse(err)
            return
        gen = self.gen
        self.doc.add_timeout_callback(functools.partial(self._busy, gen), BUSY_AFTER_MS)
        for lane in COMPUTE_LANES:
            self._kick(lane)

    def _kick(self, lane: str) -> None:
        if self.running[lane]:
            self.pending[lane] = True
            return
        self.running[lane], self.pending[lane] = True, False
        st = self.state
        data = tuple((k, st.data_ids[k], d) for k, d in st.data.items())
        job = Job(self.gen, st.settings, data, self._requested_at, self.draft)
        self._next(lane, job, 0)

    # -------------------------------------------------------------- stages
    def _next(self, lane: str, job: Job, i: int) -> None:
        """Stage `i` of a job: drawn from the session's results, or computed."""
        stages = lane_stages(lane, job)
        while i < len(stages) and (i == 0 or job.gen == self.gen):
            stage = stages[i]
            results = self.state.results
            held = results.get(stage.also) if stage.also is not None else None
            held = held if held is not None else results.get(stage.key)
            if held is None:
                self._submit(lane, job, i, stage)
                return
            self._apply(job, stage.name, held)
            i += 1
        self._lane_done(lane)  # finished, or overtaken: the next job redoes it

    def _submit(self, lane: str, job: Job, i: int, stage: Stage) -> None:
        args = stage.args
        if stage.name == "reading":  # the session's trained states travel along
            args = (*args, self.state.probe_states)
        try:
            future = workers.worker(lane).submit(stage.fn, *args, **stage.kwargs)
        except RuntimeError as err:  # a broken pool: start a new one next time
            workers.reset_worker(lane)
            self._apply(job, "error", C.ExploreError(f"worker failed: {err}"))
            self._lane_done(lane)
            return
        done = functools.partial(self._stage_done, lane, job, i, stage)
        future.add_done_callback(
            lambda f: self.doc.add_next_tick_callback(functools.partial(done, f))
        )

    def _stage_done(self, lane: str, job: Job, i: int, stage: Stage, future) -> None:
        """On the event loop: keep and draw a stage's result, then go on."""
        with hold(self.doc):  # a view's changes go in one message: one repaint
            self._stage_done_held(lane, job, i, stage, future)

    def _stage_done_held(self, lane, job, i, stage, future) -> None:
        try:
            result = future.result()
        except C.ExploreError as err:
            if not stage.name.startswith("fit_"):
                self._apply(job, "error", err)
                self._lane_done(lane)
                return
            result = (None, str(err))  # the data's own message, beside the data
        except Exception as err:  # a crashed worker: the session lives on
            workers.reset_worker(lane)
            self._apply(job, "error", C.ExploreError(f"internal error: {err!r}"))
            self._lane_done(lane)
            return
        if stage.name == "reading":
            result, self.state.probe_states = result
        if stage.name.startswith("fit_"):
            result = (stage.args[1], *result)
        self.state.results.put(stage.key, result)
        self._apply(job, stage.name, result)
        self._next(lane, job, i + 1)

    def _lane_done(self, lane: str) -> None:
        self.running[lane] = False
        if self.pending[lane]:
            self._kick(lane)
        elif not any(self.running.values()) and self.error is None:
            what = "draft views" if self.draft else "all views"
            seconds = time.perf_counter() - self._requested_at
            self.status.took(self.gen, what, seconds, idle=True)

    def _busy(self, gen: int) -> None:
        if gen == self.gen and any(self.running.values()):
            self.status.show(gen, "working…", busy=True)

    # ------------------------------------------------------------- drawing
    def _apply(self, job: Job, stage: str, payload: Any) -> None:
        """Draw one stage unless a newer result of it (or an error) is shown."""
        gen = job.gen
        newest = max(self.shown.values(), default=0) if stage == "error" else 0
        if gen < max(self.shown.get(stage, 0), self.shown.get("error", 0), newest):
            return  # an older job's result: never drawn over a newer one
        self.shown[stage] = gen
        if stage == "error":
            self._refuse(payload)
            return
        if stage == "reading":  # the settings are accepted: no message stays
            self.error = None
            self.on_refusal(None)
        self.display.show(stage, job.settings, payload)
        if stage == "reading" and gen == self.gen:
            seconds = time.perf_counter() - job.started
            self.status.took(gen, "reading", seconds, idle=False)

    def _refuse(self, err: C.ExploreError) -> None:
        self.error = err
        self.shown["error"] = self.gen
        self.on_refusal(err)
        self.status.show(self.gen, REFUSED, idle=True)
