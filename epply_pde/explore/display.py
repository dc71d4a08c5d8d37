"""Drawing one session's results: the views, the texts beside them, and the
refusals.

:meth:`Display.show` keeps the newest result of each stage ("reading", "flow",
"states", "fit_reading", "fit_flow") with the settings it was computed for, and
draws it only if its view would change: a result drawn again (the same result,
units and choices) sends nothing to the browser.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from . import compute as C
from .controls import Controls
from .format import num
from .state import SessionState
from .views import Views, default_snapshots, snapshot_options

__all__ = ["STAGES", "Display"]

#: the stages of a change, each with its view
STAGES = ("reading", "flow", "states", "fit_reading", "fit_flow")
ERROR_COLOR = "#b00020"


class Display:
    """Draws a session's results into its views and texts.

    Args:
        state: the session (units, data)
        views: the figures
        controls: the texts beside the controls and the messages
    """

    def __init__(self, state: SessionState, views: Views, controls: Controls):
        self.state = state
        self.views = views
        self.controls = controls
        self.fit_text: dict[str, Any] = {}  # set by the uploads
        self.last: dict[str, tuple[C.Settings, Any]] = {}  # stage -> shown
        self._drawn: dict[str, tuple] = {}  # stage -> (result, what it shows)
        #: called with the settings of every reading drawn (e.g. the export's name)
        self.on_reading: list[Callable[[C.Settings], None]] = []

    def show(self, stage: str, s: C.Settings, result: Any) -> None:
        """Keep `result` (computed for `s`) as the stage's newest, and draw it
        if its view would change."""
        self.last[stage] = (s, result)
        self.draw(stage)

    def draw(self, stage: str, *, force: bool = False) -> None:
        """Draw the stage's newest result (if any) unless it is drawn already."""
        if stage not in self.last:
            return
        s, result = self.last[stage]
        key = self._shows(stage, s)
        drawn = self._drawn.get(stage)
        if not force and drawn is not None and drawn[0] is result and drawn[1] == key:
            return
        self._drawn[stage] = (result, key)
        u = self.state.unit_factors(s)
        c = self.controls
        if stage == "reading":
            self.views.show_reading(result, s, u)
            self.describe(s)
        elif stage == "flow":
            self.views.show_flow(result, s, u)
        elif stage == "states":
            self.views.show_states(result, u, c.w_snap.value, c.w_kymo.value)
        else:
            self._show_fit(stage.removeprefix("fit_"), s, result)

    def _shows(self, stage: str, s: C.Settings) -> tuple:
        """What a stage's view shows besides the result: units and choices."""
        u = self.state.unit_factors(s)
        c = self.controls
        if stage == "reading":
            return (s, u)
        if stage == "flow":
            return (u, s.rate, s.direction)
        if stage == "states":
            return (u, tuple(c.w_snap.value), c.w_kymo.value)
        return (s, u)

    def redraw(self, *stages: str) -> None:
        """Draw `stages` again (another unit or choice) from what they hold."""
        for stage in stages or STAGES:
            self.draw(stage)

    def describe(self, s: C.Settings) -> None:
        """The exported scene's protocol, the yield stress, the P(l) choices."""
        c = self.controls
        steps = " → ".join(C.protocol_text(s))
        c.protocol_text.object = f"exported scene: {steps}"  # unchanged: not sent
        c.sigma_y.object = C.sigma_y_text(s)
        options = snapshot_options(s)
        keep = [k for k in c.w_snap.value if k in options.values()]
        if list(c.w_snap.options) != list(options):
            c.w_snap.options = options
        if keep != list(c.w_snap.value) or not keep:
            c.w_snap.value = keep or default_snapshots(s)
        for hook in self.on_reading:
            hook(s)

    def _show_fit(self, kind: str, s: C.Settings, fit: tuple) -> None:
        d, sim, rms = fit
        self.views.show_data(kind, d, s, self.state.unit_factors(s))
        text = self.fit_text[kind]
        if sim is None:
            text.object = f"<span style='color:{ERROR_COLOR}'>{rms}</span>"
            return
        what = "the flow curve"
        if kind == "reading":
            what = f"the step {num(s.focus_step)}"
        text.object = (
            f"{d.name}: {len(d.x)} points; rms log residual against {what}: "
            f"<b class='rms'>{num(rms)}</b>" + (f"<br>{d.note}" if d.note else "")
        )

    def forget_data(self, kind: str) -> None:
        """Clear a dropped curve from its view and text (refused or replaced)."""
        self.last.pop(f"fit_{kind}", None)
        self._drawn.pop(f"fit_{kind}", None)
        self.fit_text[kind].object = ""
        s = self.state.settings
        self.views.show_data(kind, None, s, self.state.unit_factors(s))
