"""The explorer's own controls: a typed number with a (log) slider, the pane
that shows the package's message beside a control, and the status line.

A change of any of them is cheap in the browser: they change text, never the
page's layout (Bokeh lays the whole page out again when a pane is shown,
hidden or restyled, which costs more than the computation it would announce).
"""

from __future__ import annotations

import math
from collections.abc import Callable

import panel as pn

from . import compute as C
from .format import rounded

__all__ = ["Message", "NumberControl", "Status", "nice"]

ERROR_STYLE = {"color": "#b00020", "font-size": "12px"}
INPUT_WIDTH = 120
SLIDER_WIDTH = 150
#: one control's width: the typed box and the slider beside it, with margins
CONTROL_WIDTH = INPUT_WIDTH + SLIDER_WIDTH + 20


def nice(x: float) -> float:
    """Three significant digits: what a log slider position stands for."""
    return float(f"{x:.3g}")


class Message:
    """The package's one-line message beside a control (hidden when empty).

    Args:
        name: names the pane for tests and CSS (``.message-<name>``)
        width: the pane's width [px]
    """

    def __init__(self, name: str, width: int = CONTROL_WIDTH):
        self.view = pn.pane.HTML(
            "",
            styles=ERROR_STYLE,
            margin=(0, 8),
            visible=False,
            width=width,
            css_classes=[f"message-{name}"],
        )

    def show(self, message: str) -> None:
        """Show `message` (empty: hide the pane); unchanged text costs nothing."""
        if message != self.view.object:
            self.view.object = message
        if self.view.visible != bool(message):
            self.view.visible = bool(message)


class NumberControl:
    """A number typed or slid (a log slider for log parameters) with its message.

    Typed values may leave the slider's range, and are not checked here: the
    package decides what is valid and its message appears below the control.

    Args:
        param: what the number is (name, label, range, unit)
        value: the value shown first
        on_change: called with ``(value, final)``: `final` is False while the
            slider is being dragged and True when it is let go, for a slider key
            press and for a typed value
        label: the label (default: the parameter's, with its unit)
    """

    def __init__(
        self,
        param: C.Param,
        value: float,
        on_change: Callable[[float, bool], None],
        label: str | None = None,
    ):
        self.param = param
        self._on_change = on_change
        self._sync = False
        if param.log:
            lo, hi, step = math.log10(param.low), math.log10(param.high), 0.01
        else:
            lo, hi = param.low, param.high
            step = 10 ** math.floor(math.log10((hi - lo) / 100))
        self._lo, self._hi = lo, hi
        name = label or param.label + (f" [{param.unit}]" if param.unit else "")
        self.input = pn.widgets.FloatInput(
            name=name,
            value=rounded(value),
            width=INPUT_WIDTH,
            margin=(2, 5),
            css_classes=[f"input-{param.name}"],
        )
        self.slider = pn.widgets.FloatSlider(
            start=lo,
            end=hi,
            step=step,
            value=self._position(value),
            show_value=False,
            width=SLIDER_WIDTH,
            margin=(24, 5, 0, 5),
            name="",
            css_classes=[f"slider-{param.name}"],
        )
        self.message = Message(param.name)
        self.input.param.watch(self._typed, "value")
        self.slider.param.watch(self._slid, "value")
        self.slider.param.watch(self._released, "value_throttled")
        self.view = pn.Column(
            pn.Row(self.input, self.slider), self.message.view, margin=0
        )

    def set_css(self, name: str) -> None:
        """Name the input, slider and message (e.g. per step) for tests and CSS."""
        self.input.css_classes = [f"input-{name}"]
        self.slider.css_classes = [f"slider-{name}"]
        self.message.view.css_classes = [f"message-{name}"]

    def _position(self, value) -> float:
        if value is None or not math.isfinite(value):
            return self._lo
        if self.param.log:
            x = math.log10(value) if value > 0 else self._lo
        else:
            x = value
        return min(max(x, self._lo), self._hi)

    def _value_at(self, position: float) -> float:
        return nice(10**position) if self.param.log else float(f"{position:.6g}")

    def _slid(self, event) -> None:
        if self._sync:
            return
        value = self._value_at(event.new)
        self._quietly(self.input, value)
        self._on_change(value, False)

    def _released(self, event) -> None:
        if self._sync or event.new is None:
            return
        self._on_change(self._value_at(event.new), True)

    def _typed(self, event) -> None:
        if self._sync or event.new is None:
            return
        self._quietly(self.slider, self._position(float(event.new)))
        self._on_change(float(event.new), True)

    def _quietly(self, widget, value) -> None:
        self._sync = True
        try:
            widget.value = value
        finally:
            self._sync = False

    def set(self, value: float) -> None:
        """Show `value` at its significant digits without reporting a change (the
        settings keep every digit)."""
        self._quietly(self.input, rounded(value))
        self._quietly(self.slider, self._position(value))

    def show(self, message: str) -> None:
        """Show the package's message below the control (empty: none)."""
        self.message.show(message)


SPIN_CSS = """
.spin { display: inline-block; width: 10px; height: 10px; margin-right: 6px;
        border: 2px solid #ccc; border-top-color: #1f77b4; border-radius: 50%;
        animation: epply-spin 0.8s linear infinite; vertical-align: -1px; }
@keyframes epply-spin { to { transform: rotate(360deg); } }
"""


class Status:
    """The status line beside the page's title: what is being computed, how
    long the last change took, or that a setting was refused.

    It carries ``data-job`` (the newest change) and ``data-idle`` (whether every
    view is up to date) for tests waiting for the page; its spinner is a CSS
    animation inside the text, so that showing it lays nothing out again.
    """

    def __init__(self):
        self.view = pn.pane.HTML(
            "",
            width=330,
            height=22,
            margin=(12, 5),
            styles={"font-size": "12px", "white-space": "nowrap"},
            stylesheets=[SPIN_CSS],
            css_classes=["status"],
        )

    def show(
        self, job: int, text: str, *, idle: bool = False, busy: bool = False
    ) -> None:
        """Show `text` for the change `job` (`busy`: with the spinner)."""
        spin = "<span class='spin'></span>" if busy else ""
        html = f"<span data-job='{job}' data-idle='{int(idle)}'>{spin}{text}</span>"
        if html != self.view.object:
            self.view.object = html

    def took(self, job: int, what: str, seconds: float, *, idle: bool) -> None:
        """Report that `what` was updated `seconds` after the change."""
        self.show(job, f"{what} updated in {1e3 * seconds:.0f} ms", idle=idle)
