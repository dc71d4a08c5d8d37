"""One explorer session in-process, without a browser or a server: the roles of
:class:`epply_pde.explore.app.Explorer` composed as the page composes them, on a
Bokeh document whose callbacks this test runs, with the worker processes
replaced by an executor that computes at once (:class:`Inline`).

What the browser tests cannot see cheaply: which computations a change starts
(a draft while a slider is dragged, none for a result the session holds), that
two sessions share no result, and that bad input shows one line beside its
control before anything is computed.
"""

from __future__ import annotations

import collections
from concurrent.futures import Future

import pytest

pytest.importorskip(
    "panel", reason="the explore extra is missing: pip install '.[explore]'"
)

from bokeh.document import Document

from epply_pde.explore import app, jobs, workers
from epply_pde.explore import compute as C
from epply_pde.explore.measured import MAX_BYTES


class Doc(Document):
    """A Bokeh document that keeps its next-tick callbacks for :meth:`run`."""

    def __init__(self):
        super().__init__()
        self.ticks = []

    def add_next_tick_callback(self, callback):
        self.ticks.append(callback)

    def add_timeout_callback(self, callback, timeout_milliseconds):
        return None  # the spinner's timer: not needed here

    def add_periodic_callback(self, callback, period_milliseconds):
        return callback

    def remove_periodic_callback(self, callback):
        return None

    def run(self):
        """Run the callbacks (and those they add) until none is left."""
        while self.ticks:
            self.ticks.pop(0)()


class Inline:
    """An executor computing at once, counting the calls by function name."""

    def __init__(self, calls):
        self.calls = calls

    def submit(self, fn, *args, **kwargs):
        self.calls.append((fn.__name__, args, kwargs))
        future = Future()
        try:
            future.set_result(fn(*args, **kwargs))
        except Exception as err:  # as a worker process hands it back
            future.set_exception(err)
        return future


@pytest.fixture
def calls(monkeypatch):
    """What the session submitted to its "workers", in order."""
    made = []
    monkeypatch.setattr(workers, "worker", lambda lane: Inline(made))
    return made


def session():
    doc = Doc()
    return app.Explorer(doc), doc


def names(calls):
    return collections.Counter(name for name, _, _ in calls)


def test_bad_input_shows_one_line_beside_its_control_and_computes_nothing(calls):
    ex, doc = session()
    ex.callbacks.number("l0", float("nan"), True)
    doc.run()
    shown = ex.controls.number["l0"].message.view
    want = "l0=nan is not finite; give a finite number"
    assert shown.visible and shown.object == want
    assert calls == [] and "refused" in ex.controls.status.view.object
    ex.callbacks.number("l0", 0.8, True)
    ex.callbacks.step(2, float("inf"), True)
    doc.run()
    assert not shown.visible
    step = ex.controls.step_controls[2].message.view
    assert step.visible and step.object == (
        "step 3 strain inf: give a finite, non-zero number"
    )
    # a dropped file above the limit: refused before it is read
    ex.uploads.accept("reading", "big.csv", b"0" * (MAX_BYTES + 1))
    message = ex.controls.messages["data_reading"].view
    assert message.visible and "\n" not in message.object
    assert message.object.startswith("big.csv is 20 MB, above the explorer's limit")
    assert "reading" not in ex.state.data and calls == []


def test_dragging_computes_drafts_the_release_refines_and_results_are_kept(calls):
    ex, doc = session()
    doc.run()  # the first page: refined
    assert names(calls) == {"reading_job": 1, "states": 1, "flow": 1}
    assert all(not c[2].get("draft", False) for c in calls if c[0] == "states")
    calls.clear()
    ex.callbacks.number("l0", 0.7, False)  # dragged
    doc.run()
    assert names(calls) == {"reading_job": 1, "states": 1, "flow": 1}
    reading = next(args for name, args, _ in calls if name == "reading_job")
    states = next(kw for name, _, kw in calls if name == "states")
    assert reading[1] is True and states == {"draft": True}
    assert "draft views" in ex.controls.status.view.object
    calls.clear()
    ex.callbacks.number("l0", 0.7, True)  # let go: refined, the flow curve held
    doc.run()
    assert names(calls) == {"reading_job": 1, "states": 1}
    assert next(args for name, args, _ in calls if name == "reading_job")[1] is False
    assert "all views" in ex.controls.status.view.object
    # moved back: drawn from the session's results, nothing computed
    first = ex.display.last["reading"][1]
    calls.clear()
    ex.callbacks.number("l0", 0.8, True)
    doc.run()
    assert calls == [] and ex.display.last["reading"][1] is not first
    ex.callbacks.number("l0", 0.7, True)
    doc.run()
    assert calls == [] and ex.display.last["reading"][1] is first
    ex.callbacks.number("tau0", 5.0, True)  # a physical scale: model units held
    doc.run()
    assert calls == [] and ex.display.last["reading"][1] is first


def test_two_sessions_share_no_result(calls):
    a, doc_a = session()
    doc_a.run()
    b, doc_b = session()
    assert a.state.results is not b.state.results
    assert a.state.probe_states is not b.state.probe_states
    calls.clear()
    doc_b.run()  # the same settings as session a's: b computes its own
    assert names(calls) == {"reading_job": 1, "states": 1, "flow": 1}
    assert a.display.last["reading"][1] is not b.display.last["reading"][1]
    assert jobs.COMPUTE_LANES == ("reading", "views")


def test_a_crashed_computation_is_one_line_and_the_session_lives_on(calls, monkeypatch):
    ex, doc = session()

    def broken(*args, **kwargs):
        raise ZeroDivisionError("division by zero")

    for name in ("reading_job", "states", "flow"):
        monkeypatch.setattr(C, name, broken)
    monkeypatch.setattr(workers, "reset_worker", lambda lane: None)
    doc.run()
    text = ex.controls.status.view.object
    assert "refused" in text
    shown = [m.view.object for m in ex.controls.messages.values() if m.view.visible]
    assert shown == ["internal error: ZeroDivisionError('division by zero')"]
