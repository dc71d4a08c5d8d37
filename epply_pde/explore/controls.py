"""The explorer's controls: every widget of the left-hand column, built from a
session's settings, and the package's messages beside them.

A widget reports what the user did to the session's :class:`Handlers` (wired
once, :meth:`Controls.wire`); setting widgets from the settings (another
material, another well) is done :meth:`~Controls.quietly`, reporting nothing.
"""

from __future__ import annotations

import contextlib
import functools
from collections.abc import Iterator
from typing import Protocol

import panel as pn

from . import compute as C
from .format import num
from .state import SessionState
from .widgets import CONTROL_WIDTH, Message, NumberControl, Status

__all__ = ["MESSAGES", "SMALL", "Controls", "Handlers"]

SMALL = {"font-size": "12px"}
#: the messages that do not belong to a numeric control
MESSAGES = (
    "material_name",
    "well",
    "steps",
    "direction",
    "accuracy",
    "data_reading",
    "data_flow",
    "export",
)


class Handlers(Protocol):
    """What the controls report (see :class:`~.callbacks.Callbacks`)."""

    def number(self, name: str, value: float, final: bool) -> None:
        """A numeric control `name` moved (`final`: not while dragging)."""

    def step(self, index: int, value: float, final: bool) -> None:
        """The strain of step `index` moved."""

    def add_step(self) -> None:
        """The "+ step" button was pressed."""

    def remove_step(self) -> None:
        """The "− step" button was pressed."""

    def focus(self, index: int) -> None:
        """Another step is shown in detail."""

    def material(self, name: str) -> None:
        """Another material to start from."""

    def well(self, name: str) -> None:
        """Another well."""

    def choice(self, field: str, value: object) -> None:
        """The direction, accuracy or mirror changed."""

    def units(self, which: str) -> None:
        """Physical or model units."""

    def redraw(self, what: str) -> None:
        """A choice of display only ("yaxis" or "states")."""


class Controls:
    """The widgets of one session's controls.

    Args:
        state: the session (its settings give the first values)
    """

    def __init__(self, state: SessionState):
        self.state = state
        self._handlers: Handlers | None = None
        self._quiet = False
        self._well_names: list[str] = []
        self.messages = {name: Message(name) for name in MESSAGES}
        self.number: dict[str, NumberControl] = {}
        self.step_controls: list[NumberControl] = []
        self._material_widgets()
        self._protocol_widgets()
        self._display_widgets()
        self.status = Status()

    # ------------------------------------------------------------- building
    def _material_widgets(self) -> None:
        s = self.state.settings
        self.w_material = pn.widgets.Select(
            name="start from material",
            options=list(C.materials()),
            value=s.material_name,
            width=CONTROL_WIDTH,
        )
        self.w_well = pn.widgets.Select(
            name="well r(l) (registered wells, plugins included)",
            options=C.wells(),
            value=s.well,
            width=CONTROL_WIDTH,
        )
        self.well_box = pn.Column(margin=0)
        fixed = (
            *C.MATERIAL_PARAMETERS,
            *C.SCALE_PARAMETERS,
            *C.PROTOCOL_PARAMETERS,
            *C.READING_PARAMETERS,
        )
        for p in fixed:
            self._number(p)
        self.rebuild_well()
        self.sigma_y = pn.pane.HTML("", width=CONTROL_WIDTH, styles=SMALL)

    def _protocol_widgets(self) -> None:
        s = self.state.settings
        self.w_direction = pn.widgets.RadioButtonGroup(
            options=list(C.DIRECTIONS), value=s.direction, width=200
        )
        self.steps_box = pn.Column(margin=0)
        self.w_add = pn.widgets.Button(name="+ step", width=70)
        self.w_remove = pn.widgets.Button(name="− step", width=70)
        self.w_focus = pn.widgets.Select(name="step shown in detail", width=130)
        self.rebuild_steps()
        self.protocol_text = pn.pane.HTML("", width=CONTROL_WIDTH, styles=SMALL)

    def _display_widgets(self) -> None:
        s = self.state.settings
        self.w_accuracy = pn.widgets.RadioButtonGroup(
            options=list(C.ACCURACY_LEVELS), value=s.accuracy, width=150
        )
        self.w_units = pn.widgets.RadioButtonGroup(
            options=list(C.UNITS), value=self.state.units, width=150
        )
        self.w_mirror = pn.widgets.Checkbox(
            name="(+,+)/(−,+): add the opposite conditioning and the difference",
            value=s.mirror,
            width=CONTROL_WIDTH,
            css_classes=["mirror"],
        )
        self.w_yaxis = pn.widgets.RadioButtonGroup(
            options=["log σ", "linear σ"], value="log σ", width=150
        )
        self.w_snap = pn.widgets.MultiChoice(name="P(l) at", width=450)
        self.w_kymo = pn.widgets.RadioButtonGroup(
            options=["P", "∂P/∂ln t"], value="P", width=150
        )

    def _number(self, p: C.Param, box: pn.Column | None = None) -> NumberControl:
        on_change = functools.partial(self._emit, "number", p.name)
        ctl = NumberControl(p, self.state.value(p.name), on_change)
        self.number[p.name] = ctl
        if box is not None:
            box.append(ctl.view)
        return ctl

    # --------------------------------------------------------------- wiring
    def wire(self, handlers: Handlers) -> None:
        """Report every change of a widget to `handlers` (once)."""
        self._handlers = handlers
        emit = self._emit
        watch = [
            (self.w_material, lambda e: emit("material", e.new)),
            (self.w_well, lambda e: emit("well", e.new)),
            (self.w_direction, lambda e: emit("choice", "direction", e.new)),
            (self.w_accuracy, lambda e: emit("choice", "accuracy", e.new)),
            (self.w_mirror, lambda e: emit("choice", "mirror", e.new)),
            (self.w_units, lambda e: emit("units", e.new)),
            (self.w_yaxis, lambda e: emit("redraw", "yaxis")),
            (self.w_snap, lambda e: emit("redraw", "states")),
            (self.w_kymo, lambda e: emit("redraw", "states")),
            (self.w_focus, lambda e: e.new is not None and emit("focus", int(e.new))),
        ]
        for widget, fn in watch:
            widget.param.watch(fn, "value")
        self.w_add.on_click(lambda _: emit("add_step"))
        self.w_remove.on_click(lambda _: emit("remove_step"))

    def _emit(self, method: str, *args) -> None:
        if not self._quiet and self._handlers is not None:
            getattr(self._handlers, method)(*args)

    @contextlib.contextmanager
    def quietly(self) -> Iterator[None]:
        """Set widgets from the settings without reporting the changes."""
        quiet, self._quiet = self._quiet, True
        try:
            yield
        finally:
            self._quiet = quiet

    # ------------------------------------------------------------ rebuilding
    def rebuild_well(self) -> None:
        """The controls of the well's own parameters (another well)."""
        for name in self._well_names:
            self.number.pop(name, None)
        self.well_box.clear()
        try:
            params = C.well_controls(self.state.settings.well)
        except C.ExploreError as err:
            self.messages["well"].show(str(err))
            return
        self._well_names = [p.name for p in params]
        for p in params:
            self._number(p, self.well_box)

    def rebuild_steps(self) -> None:
        """A control per step strain, and the choice of the step shown."""
        s = self.state.settings
        self.steps_box.clear()
        self.step_controls = []
        for i, x in enumerate(s.steps):
            ctl = NumberControl(
                C.STEP_PARAMETER,
                x,
                functools.partial(self._emit, "step", i),
                label=f"step {i + 1} strain",
            )
            ctl.set_css(f"step-{i}")
            self.step_controls.append(ctl)
            self.steps_box.append(ctl.view)
        with self.quietly():
            self.w_focus.options = {num(x): i for i, x in enumerate(s.steps)}
            self.w_focus.value = min(s.focus, len(s.steps) - 1)

    def show_settings(self) -> None:
        """Every widget from the settings (another material was chosen)."""
        s = self.state.settings
        with self.quietly():
            self.w_well.value = s.well
            self.w_direction.value = s.direction
            self.rebuild_well()
            for name, ctl in self.number.items():
                ctl.set(self.state.value(name))
            self.rebuild_steps()
            self.w_snap.value = []

    # -------------------------------------------------------------- messages
    def _target(self, field: str | None):
        if field == "steps" and self.step_controls:
            last = min(self.state.last_step, len(self.step_controls) - 1)
            return self.step_controls[last]
        return self.number.get(field) or self.messages.get(field)

    def show_error(self, err: C.ExploreError) -> None:
        """The package's message beside the control it names (else beside the
        one changed last, else beside "Export scene")."""
        self.clear_errors()
        target = self._target(err.field) or self._target(self.state.last_field)
        (target or self.messages["export"]).show(str(err))

    def clear_errors(self) -> None:
        """Hide every message but those about dropped data."""
        for ctl in (*self.number.values(), *self.step_controls):
            ctl.show("")
        for name, m in self.messages.items():
            if not name.startswith("data_"):
                m.show("")
