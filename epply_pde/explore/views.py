"""The explorer's views: Bokeh figures fed by named ColumnDataSources.

Each ``show_*`` method draws one result of :mod:`.compute` with the settings it
was computed from and the units chosen; each ``*_csv`` function writes the same
numbers for "Download CSV". The sources carry names ("reading", "P",
"kymograph", "flow", ...) that the browser tests read.
"""

from __future__ import annotations

import numpy as np
import panel as pn
from bokeh.models import (
    ColorBar,
    ColumnDataSource,
    CustomJSHover,
    CustomJSTickFormatter,
    HoverTool,
    LinearColorMapper,
    Range1d,
    SingleIntervalTicker,
    Span,
)
from bokeh.palettes import Category10_10, RdBu11, Viridis256
from bokeh.plotting import figure

from . import compute as C
from .format import DIGITS, HOVER, num, quantity

#: the views' sizes [px]: two columns of views beside the controls fit a
#: 1280 px wide window without sideways scrolling
WIDTH = 460
FIG = {"width": WIDTH, "height": 280}
TOOLS = "pan,wheel_zoom,box_zoom,reset,save"
#: the protocol snapshots P(l) can be shown at (Fig. 1b), by step kind
SNAPSHOTS = {
    "rest": "rest (start)",
    "shear": "after conditioning",
    "hold": "after training",
    "step": "after the step",
}


def colors(n: int) -> list[str]:
    """`n` line colours, Category10 repeated."""
    return [Category10_10[i % 10] for i in range(n)]


def _legend_outside(f):
    f.legend.label_text_font_size = "8pt"
    f.legend.spacing = 0
    f.legend.padding = 4
    # wide enough for "(+,+) 0.0001234": another step's label keeps the legend's
    # size, so the figure repaints without laying itself out again
    f.legend.label_width = 75
    f.add_layout(f.legend[0], "right")


def _log_time_formatter():
    # the kymograph's x axis is log10 of the time: label the decades as numbers
    return CustomJSTickFormatter(
        code="""
        const v = Math.pow(10, tick);
        if (Math.abs(tick) < 4) { return String(+v.toPrecision(2)); }
        return '1e' + Math.round(tick);
        """
    )


def _formatters(tooltips) -> dict:
    # every "{%...}" field is a printf format (HOVER: significant digits)
    out = {}
    for _, field in tooltips:
        if "{%" in field:
            out[field.split("{")[0]] = "printf"
    return out


def _hover(tooltips, renderer, **kw):
    formatters = {**_formatters(tooltips), **kw.pop("formatters", {})}
    return HoverTool(
        tooltips=tooltips, renderers=[renderer], formatters=formatters, **kw
    )


def _retip(hover: HoverTool, tooltips) -> None:
    """New tooltips (other units) for a hover tool; unchanged ones send nothing."""
    if list(map(tuple, hover.tooltips)) != list(tooltips):
        hover.tooltips = tooltips
        hover.formatters = {**hover.formatters, **_formatters(tooltips)}


def snapshot_options(s: C.Settings) -> dict[str, str]:
    """{label: key} of the states P(l) can be drawn at: protocol snapshots and
    whole decades of the reading (model time, with seconds)."""
    out = {label: key for key, label in SNAPSHOTS.items()}
    for t in C.snapshot_times(s):
        out[f"t = {num(t)} τ0 ({quantity(t * s.tau0, 's')})"] = f"t:{t!r}"
    return out


def default_snapshots(s: C.Settings) -> list[str]:
    """The P(l) times shown first: the step and up to four reading decades."""
    return ["step", *[f"t:{t!r}" for t in C.snapshot_times(s) if t >= 1][:4]]


class Views:
    """The four views of the page, and the (+,+)/(-,+) difference."""

    def __init__(self):
        self._reading_figures()
        self._state_figures()
        self._flow_figure()

    # ------------------------------------------------------------- building
    def _reading_figures(self):
        # the reading sigma(t) after each step, Fig. 1d; dashed: the mirror
        self.reading = ColumnDataSource(
            {"xs": [], "ys": [], "ys_log": [], "color": [], "label": [], "dash": []},
            name="reading",
        )
        self.reading_data = ColumnDataSource({"x": [], "y": []}, name="reading_data")
        self.diff = ColumnDataSource(
            {"xs": [], "ys": [], "color": [], "label": []}, name="difference"
        )
        tips = [("", "@label"), ("t", f"$x{{{HOVER}}}"), ("σ", f"$y{{{HOVER}}}")]
        self.reading_hovers = []
        self.f_log = figure(
            x_axis_type="log", y_axis_type="log", tools=TOOLS, title="reading", **FIG
        )
        self.f_lin = figure(x_axis_type="log", tools=TOOLS, title="reading", **FIG)
        for f, col in ((self.f_log, "ys_log"), (self.f_lin, "ys")):
            r = f.multi_line(
                "xs",
                col,
                source=self.reading,
                line_color="color",
                line_width=2,
                line_dash="dash",
                legend_field="label",
            )
            f.scatter(
                "x",
                "y",
                source=self.reading_data,
                color="black",
                size=4,
                legend_label="data",
            )
            hover = _hover(tips, r, line_policy="nearest")
            f.add_tools(hover)
            self.reading_hovers.append(hover)
            _legend_outside(f)
        self.f_log.y_range = Range1d(1e-3, 1.0)
        self.f_lin.visible = False
        self.f_diff = figure(
            x_axis_type="log", tools=TOOLS, title="difference", width=WIDTH, height=200
        )
        r = self.f_diff.multi_line(
            "xs",
            "ys",
            source=self.diff,
            line_color="color",
            line_width=2,
            legend_field="label",
        )
        tips = [("step", "@label"), ("t", f"$x{{{HOVER}}}"), ("Δσ", f"$y{{{HOVER}}}")]
        self.diff_hover = _hover(tips, r, line_policy="nearest")
        self.f_diff.add_tools(self.diff_hover)
        _legend_outside(self.f_diff)
        self.f_diff.visible = False

    def _state_figures(self):
        # P(l) at chosen times (Fig. 1b, 3c) and the well r(l) beside it
        self.p = ColumnDataSource(
            {"xs": [], "ys": [], "color": [], "label": []}, name="P"
        )
        self.f_p = figure(
            tools=TOOLS,
            title="P(l)",
            width=290,
            height=280,
            x_axis_label="l",
            name="P_figure",
        )
        self.f_p.x_range = Range1d(-3, 3)
        r = self.f_p.multi_line(
            "xs",
            "ys",
            source=self.p,
            line_color="color",
            line_width=2,
            legend_field="label",
        )
        tips = [("", "@label"), ("l", f"$x{{{HOVER}}}"), ("P", f"$y{{{HOVER}}}")]
        self.f_p.add_tools(_hover(tips, r, line_policy="nearest"))
        self.f_p.legend.label_text_font_size = "8pt"
        self.f_p.legend.location = "top_left"
        self.f_p.legend.background_fill_alpha = 0.5
        self.well = ColumnDataSource({"x": [], "r": []}, name="well")
        self.f_r = figure(
            tools=TOOLS,
            y_axis_type="log",
            title="well r(l)",
            width=WIDTH - 290,
            height=280,
            x_range=self.f_p.x_range,
            x_axis_label="l",
        )
        r = self.f_r.line("x", "r", source=self.well, line_width=2, color="#555")
        tips = [("l", f"$x{{{HOVER}}}"), ("r", f"@r{{{HOVER}}}")]
        self.f_r.add_tools(_hover(tips, r, mode="vline"))

        # the kymograph of P or dP/dln t (Fig. 3b, d); x is log10 of the time
        self.kymo = ColumnDataSource(
            {"image": [], "x": [], "y": [], "dw": [], "dh": []}, name="kymograph"
        )
        self.kymo_mapper = LinearColorMapper(palette=Viridis256, low=0, high=1)
        self.f_k = figure(
            tools=TOOLS,
            title="kymograph",
            width=WIDTH,
            height=280,
            x_axis_label="t",
            y_axis_label="l",
            x_range=Range1d(-3, 4),
            y_range=Range1d(-3, 3),
        )
        r = self.f_k.image(
            image="image",
            x="x",
            y="y",
            dw="dw",
            dh="dh",
            source=self.kymo,
            color_mapper=self.kymo_mapper,
        )
        self.f_k.xaxis.formatter = _log_time_formatter()
        self.f_k.xaxis.ticker = SingleIntervalTicker(interval=1)
        self.f_k.add_layout(ColorBar(color_mapper=self.kymo_mapper, width=8), "right")
        pow10 = CustomJSHover(
            code=f"return String(+Math.pow(10, value).toPrecision({DIGITS}))"
        )
        tips = [("t", "$x{custom}"), ("l", f"$y{{{HOVER}}}"),
                ("value", f"@image{{{HOVER}}}")]  # fmt: skip
        self.kymo_hover = _hover(tips, r, formatters={"$x": pow10})
        self.f_k.add_tools(self.kymo_hover)

    def _flow_figure(self):
        # the flow curve with its Herschel-Bulkley fit (Fig. 2)
        self.flow = ColumnDataSource({"x": [], "y": []}, name="flow")
        self.hb = ColumnDataSource({"x": [], "y": []}, name="hb")
        self.flow_data = ColumnDataSource({"x": [], "y": []}, name="flow_data")
        self.f_f = figure(
            x_axis_type="log",
            y_axis_type="log",
            tools=TOOLS,
            title="flow curve",
            **FIG,
        )
        r = self.f_f.line(
            "x", "y", source=self.flow, line_width=2, legend_label="EP-PLY (exact)"
        )
        self.f_f.line(
            "x",
            "y",
            source=self.hb,
            line_dash="dashed",
            color="#d62728",
            line_width=2,
            legend_label="Herschel-Bulkley fit",
        )
        self.f_f.scatter(
            "x", "y", source=self.flow_data, color="black", size=5, legend_label="data"
        )
        self.rate_mark = Span(
            location=1.0, dimension="height", line_dash="dotted", line_color="#999"
        )
        self.f_f.add_layout(self.rate_mark)
        tips = [("γ̇", f"@x{{{HOVER}}}"), ("σ", f"@y{{{HOVER}}}")]
        self.flow_hover = _hover(tips, r, mode="vline")
        self.f_f.add_tools(self.flow_hover)
        self.f_f.legend.location = "top_left"
        self.f_f.legend.label_text_font_size = "8pt"
        self.hb_text = pn.pane.HTML("", width=WIDTH, styles={"font-size": "12px"})

    # -------------------------------------------------------------- drawing
    def set_log_reading(self, log: bool) -> None:
        """Show the reading on log (`log`) or linear stress axes."""
        self.f_log.visible = log
        self.f_lin.visible = not log

    def show_reading(self, r: C.Reading, s: C.Settings, u: C.Units) -> None:
        """Draw the reading of every step (and the mirror, the difference) in
        the units `u`, titled with the settings `s`."""
        t = r.times * u.time
        xs, ys, ylog, cols, labels, dashes = [], [], [], [], [], []
        palette = colors(len(r.steps))
        for k, (step, row) in enumerate(zip(r.steps, r.stress)):
            rows = [(row, r.notation, "solid")]
            if r.mirrored is not None:
                rows.append((r.mirrored[k], r.mirror_notation, "dashed"))
            for values, notation, dash in rows:
                y = values * u.stress
                xs.append(t)
                ys.append(y)
                ylog.append(np.where(y > 0, y, np.nan))
                cols.append(palette[k])
                labels.append(f"{notation} {num(step)}")
                dashes.append(dash)
        self.reading.data = {
            "xs": xs,
            "ys": ys,
            "ys_log": ylog,
            "color": cols,
            "label": labels,
            "dash": dashes,
        }
        finite = [float(np.nanmax(y)) for y in ylog if np.isfinite(y).any()]
        top = max(finite, default=1.0)
        self.f_log.y_range.start, self.f_log.y_range.end = 1e-3 * top, 3 * top
        material = ", ".join(f"{k}={num(v)}" for k, v in s.material)
        tips = [("", "@label"), (u.time_label, f"$x{{{HOVER}}}"),
                (u.stress_label, f"$y{{{HOVER}}}")]  # fmt: skip
        for f, hover in zip((self.f_log, self.f_lin), self.reading_hovers):
            f.xaxis.axis_label = u.time_label
            f.yaxis.axis_label = u.stress_label
            f.title.text = (
                f"reading {r.notation} after each step ({s.well}, {material})"
            )
            _retip(hover, tips)
        if r.mirrored is None:
            self.f_diff.visible = False
            return
        d = (r.stress - r.mirrored) * u.stress
        self.diff.data = {
            "xs": [t] * len(r.steps),
            "ys": list(d),
            "color": palette,
            "label": [num(x) for x in r.steps],
        }
        _retip(self.diff_hover, [("step", "@label"), (u.time_label, f"$x{{{HOVER}}}"),
                                 ("Δ" + u.stress_label, f"$y{{{HOVER}}}")])  # fmt: skip
        self.f_diff.title.text = f"difference σ{r.notation} − σ{r.mirror_notation}"
        self.f_diff.xaxis.axis_label = u.time_label
        self.f_diff.yaxis.axis_label = "Δ" + u.stress_label
        self.f_diff.visible = True

    def show_flow(self, f: C.FlowCurve, s: C.Settings, u: C.Units) -> None:
        """Draw the flow curve, its Herschel-Bulkley fit and the conditioning
        rate of `s`, in the units `u`."""
        self.flow.data = {"x": f.rates * u.rate, "y": f.stress * u.stress}
        physical = u.time != 1.0 or u.stress != 1.0
        if f.hb is not None:
            g = f.rates[f.rates >= f.fit_from]
            self.hb.data = {"x": g * u.rate, "y": f.hb(g) * u.stress}
            k = f.hb.k * u.stress / u.rate**f.hb.n
            unit, kunit = ("Pa", "Pa sⁿ") if physical else ("", "")
            self.hb_text.object = (
                f"Herschel-Bulkley: σ<sub>y</sub> = "
                f"{quantity(f.hb.sigma_y * u.stress, unit)}, k = {quantity(k, kunit)}"
                f", n = {num(f.hb.n, 3)}; rms log residual "
                f"{num(f.hb.rms_log_residual, 2)} ({f.hb_message})"
            )
        else:
            self.hb.data = {"x": [], "y": []}
            self.hb_text.object = f.hb_message
        self.f_f.title.text = f"flow curve, exact steady state ({s.well})"
        self.rate_mark.location = s.rate * u.rate if s.direction != "none" else None
        self.f_f.xaxis.axis_label = u.rate_label
        self.f_f.yaxis.axis_label = u.stress_label
        _retip(self.flow_hover, [(u.rate_label, f"@x{{{HOVER}}}"),
                                 (u.stress_label, f"@y{{{HOVER}}}")])  # fmt: skip

    def show_states(
        self, st: C.States, u: C.Units, selection: list[str] | None, field: str
    ) -> None:
        """Draw P(l) at the `selection` (snapshot kinds or ``t:<time>`` keys),
        the well, and the kymograph of `field` ("P" or "∂P/∂ln t")."""
        xs, ys, labels = [], [], []
        snaps = {kind: (label, x, p) for kind, label, x, p in st.snapshots}
        for key in selection or []:
            if key in snaps:
                label, x, p = snaps[key]
                xs.append(x)
                ys.append(p)
                labels.append(SNAPSHOTS.get(key, label))
            elif key.startswith("t:"):
                i = int(np.argmin(np.abs(np.log(st.times / float(key[2:])))))
                xs.append(st.x)
                ys.append(st.P[i])
                labels.append(f"t = {quantity(st.times[i] * u.time, u.time_unit)}")
        self.p.data = {"xs": xs, "ys": ys, "color": colors(len(xs)), "label": labels}
        self.f_p.title.text = f"P(l), step {num(st.step)} ({st.cells} cells)"
        self.f_p.x_range.start, self.f_p.x_range.end = float(st.x[0]), float(st.x[-1])
        self.well.data = {"x": st.x, "r": np.where(st.rate > 0, st.rate, np.nan)}
        values = st.P if field == "P" else st.dlnt
        lt = np.log10(st.times * u.time)
        dlt = (lt[-1] - lt[0]) / max(len(lt) - 1, 1)
        dl = float(st.x[1] - st.x[0])
        self.kymo.data = {
            "image": [np.ascontiguousarray(values.T)],
            "x": [lt[0] - dlt / 2],
            "y": [st.x[0] - dl / 2],
            "dw": [lt[-1] - lt[0] + dlt],
            "dh": [len(st.x) * dl],
        }
        m = self.kymo_mapper
        if field == "P":
            m.palette, m.low, m.high = Viridis256, 0.0, float(values.max())
        else:
            top = float(np.abs(values).max()) or 1.0
            m.palette, m.low, m.high = tuple(reversed(RdBu11)), -top, top
        name = "P" if field == "P" else "∂P/∂ln t"
        self.f_k.title.text = f"kymograph of {name}, step {num(st.step)}"
        self.f_k.xaxis.axis_label = u.time_label
        _retip(self.kymo_hover, [(u.time_label, "$x{custom}"), ("l", f"$y{{{HOVER}}}"),
                                 (name, f"@image{{{HOVER}}}")])  # fmt: skip
        self.f_k.x_range.start, self.f_k.x_range.end = lt[0] - dlt / 2, lt[-1] + dlt / 2
        self.f_k.y_range.start, self.f_k.y_range.end = float(st.x[0]), float(st.x[-1])

    def show_data(
        self, kind: str, d: C.Measured | None, s: C.Settings, u: C.Units
    ) -> None:
        """A measured curve (SI) over the model's, in the units shown."""
        src = self.reading_data if kind == "reading" else self.flow_data
        if d is None:
            src.data = {"x": [], "y": []}
            return
        y = d.y / s.stress_scale * u.stress
        if kind == "reading":
            x = d.x / s.tau0 * u.time
            if d.quantity == "modulus":
                y = y * s.focus_step  # G(t) drawn as the stress of the step shown
        else:
            x = d.x * s.tau0 / s.strain_scale * u.rate
        src.data = {"x": x, "y": y}


# ----------------------------------------------------------------- the CSVs


def reading_csv(r: C.Reading, s: C.Settings, u: C.Units) -> dict:
    """The reading's columns: time, then the stress of each step (and mirror)."""
    cols = {"time": r.times * u.time}
    for step, row in zip(r.steps, r.stress):
        cols[f"stress{r.notation} step {step:g}"] = row * u.stress
    if r.mirrored is not None:
        for step, row in zip(r.steps, r.mirrored):
            cols[f"stress{r.mirror_notation} step {step:g}"] = row * u.stress
    return cols


def states_csv(st: C.States, shown: dict) -> dict:
    """P(l) as shown (`shown`: the P source's data) on the run's grid, and r(l)."""
    cols = {"l": st.x, "well_rate": st.rate}
    for label, x, y in zip(shown["label"], shown["xs"], shown["ys"]):
        cols[f"P ({label})"] = np.interp(st.x, x, y, left=0.0, right=0.0)
    return cols


def kymograph_csv(st: C.States, u: C.Units) -> dict:
    """The kymograph in long form: time, l, P, dP/d ln t (one row per cell)."""
    tt, xx = np.meshgrid(st.times * u.time, st.x, indexing="ij")
    return {"time": tt, "l": xx, "P": st.P, "dP_dlnt": st.dlnt}


def flow_csv(f: C.FlowCurve, u: C.Units) -> dict:
    """The flow curve's columns: rate, stress and the Herschel-Bulkley fit."""
    cols = {"shear_rate": f.rates * u.rate, "stress": f.stress * u.stress}
    if f.hb is not None:
        cols["hb_fit"] = f.hb(f.rates) * u.stress
    return cols
