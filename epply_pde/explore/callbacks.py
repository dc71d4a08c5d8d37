"""What the page does when a control changes: new settings, then a job.

:class:`Callbacks` is the session's :class:`~.controls.Handlers`: each method
takes one user action, updates the session's settings (rebuilding the controls
it changes: the well's parameters, the steps) and asks the jobs to compute, or,
for a change of display only (units, the P(l) times), redraws what it holds.
"""

from __future__ import annotations

from . import compute as C
from .controls import Controls
from .display import Display
from .jobs import Jobs
from .state import SessionState
from .widgets import nice

__all__ = ["Callbacks"]


class Callbacks:
    """The handlers of one session's controls.

    Args:
        state: the session's settings
        controls: the widgets (rebuilt for another well or another step)
        display: redraws for a change of display only
        jobs: computes the settings
    """

    def __init__(
        self, state: SessionState, controls: Controls, display: Display, jobs: Jobs
    ):
        self.state = state
        self.controls = controls
        self.display = display
        self.jobs = jobs

    def change(self, field: str, final: bool = True, **changes) -> None:
        """A control changed: take the new settings and compute them."""
        self.state.last_field = field
        if changes:
            self.state.settings = self.state.settings.replace(**changes)
        self.jobs.request(final)

    # -------------------------------------------------------------- numbers
    def number(self, name: str, value: float, final: bool) -> None:
        """A material parameter, a scale or a protocol setting was typed or slid."""
        self.change(name, final, **{name: value})

    def step(self, index: int, value: float, final: bool) -> None:
        """The strain of step `index` was typed or slid."""
        steps = list(self.state.settings.steps)
        steps[index] = value
        self.state.last_step = index
        self.change("steps", final, steps=tuple(steps))

    def add_step(self) -> None:
        """One more step, three times the last (at most 1)."""
        steps = list(self.state.settings.steps)
        steps.append(nice(min(1.0, 3 * steps[-1])) if steps else 0.01)
        self.state.settings = self.state.settings.replace(steps=tuple(steps))
        self.controls.rebuild_steps()
        self.change("steps")

    def remove_step(self) -> None:
        """One step fewer (one stays)."""
        s = self.state.settings
        if len(s.steps) <= 1:
            return
        steps = s.steps[:-1]
        self.state.settings = s.replace(steps=steps, focus=min(s.focus, len(steps) - 1))
        self.controls.rebuild_steps()
        self.change("steps")

    def focus(self, index: int) -> None:
        """Another step is shown in detail (P(l), kymograph, export, data)."""
        self.change("steps", focus=index)

    # ------------------------------------------------------------- choices
    def material(self, name: str) -> None:
        """Start from another shipped material: every control from its scene."""
        try:
            s = C.material_settings(name, accuracy=self.state.settings.accuracy)
        except C.ExploreError as err:
            self.controls.messages["material_name"].show(str(err))
            return
        self.state.settings = s.replace(mirror=self.state.settings.mirror)
        self.controls.show_settings()
        self.change("material_name")

    def well(self, name: str) -> None:
        """Another well: its parameters at its defaults, l0 kept."""
        try:
            params = C.well_controls(name)
        except C.ExploreError as err:
            self.controls.messages["well"].show(str(err))
            return
        own = {p.name for p in C.MATERIAL_PARAMETERS}
        kept = {k: v for k, v in self.state.settings.params.items() if k in own}
        material = {**{p.name: p.default for p in params}, **kept}
        self.state.settings = self.state.settings.replace(
            well=name, material=tuple(material.items())
        )
        self.controls.rebuild_well()
        self.change("well")

    def choice(self, field: str, value: object) -> None:
        """The direction, the accuracy or the mirror changed."""
        self.change(field, **{field: value})

    # ------------------------------------------------------------- display
    def units(self, which: str) -> None:
        """Physical or model units: every view drawn again from what it holds."""
        self.state.units = which
        self.display.redraw()

    def redraw(self, what: str) -> None:
        """A choice of display: the reading's y axis, or the P(l) times and the
        kymograph's quantity (`what`: "yaxis" or "states")."""
        if what == "yaxis":
            self.display.views.set_log_reading(
                self.controls.w_yaxis.value.startswith("log")
            )
        else:
            self.display.draw(what)
