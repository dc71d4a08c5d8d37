"""Where everything goes on the page: the controls in four cards on the left,
the four views in two columns beside them.

The widths add up to less than 1280 px (the controls' column, 2 x
:data:`.views.WIDTH` and the margins), so that the page does not scroll
sideways in a 1280 px wide window (the browser test checks it).
"""

from __future__ import annotations

import panel as pn

from . import compute as C
from .controls import SMALL, Controls
from .exports import Exports
from .measured import MAX_BYTES, size_text
from .uploads import Uploads
from .views import Views
from .widgets import CONTROL_WIDTH

__all__ = ["CARD_WIDTH", "page"]

CARD_WIDTH = CONTROL_WIDTH + 20


def _card(title: str, *items) -> pn.Card:
    return pn.Card(*items, title=title, width=CARD_WIDTH, collapsible=False)


def _label(text: str) -> pn.pane.HTML:
    return pn.pane.HTML(text, margin=(0, 5), styles=SMALL)


def _material(c: Controls) -> pn.Card:
    n = c.number
    return _card(
        "Material",
        c.w_material,
        c.messages["material_name"].view,
        c.w_well,
        c.messages["well"].view,
        c.well_box,
        *(n[p.name].view for p in C.MATERIAL_PARAMETERS),
        *(n[p.name].view for p in C.SCALE_PARAMETERS),
        c.sigma_y,
    )


def _protocol(c: Controls) -> pn.Card:
    return _card(
        "Protocol",
        _label("conditioning direction: (+,+), (−,+) or none (0,+)"),
        c.w_direction,
        c.messages["direction"].view,
        *(c.number[p.name].view for p in C.PROTOCOL_PARAMETERS),
        c.steps_box,
        c.messages["steps"].view,
        pn.Row(c.w_add, c.w_remove, c.w_focus),
        c.protocol_text,
    )


def _reading(c: Controls) -> pn.Card:
    return _card(
        "Reading and display",
        *(c.number[p.name].view for p in C.READING_PARAMETERS),
        pn.Row(pn.pane.HTML("accuracy", width=70), c.w_accuracy),
        c.messages["accuracy"].view,
        pn.Row(pn.pane.HTML("units", width=70), c.w_units),
        c.w_mirror,
    )


def _data(c: Controls, uploads: Uploads, exports: Exports) -> pn.Card:
    limit = f"files up to {size_text(MAX_BYTES)}"
    return _card(
        "Data in and out",
        _label(f"drop a measured reading (time, stress or G(t)); {limit}"),
        uploads.droppers["reading"],
        c.messages["data_reading"].view,
        uploads.fit_text["reading"],
        _label(f"drop a measured flow curve (rate, stress); {limit}"),
        uploads.droppers["flow"],
        c.messages["data_flow"].view,
        uploads.fit_text["flow"],
        exports.w_export,
        c.messages["export"].view,
    )


def _views(c: Controls, v: Views, exports: Exports) -> pn.Column:
    d = exports.downloads
    reading = pn.Column(
        pn.Row(c.w_yaxis, d["reading"]),
        pn.pane.Bokeh(v.f_log),
        pn.pane.Bokeh(v.f_lin),
        pn.pane.Bokeh(v.f_diff),
    )
    states = pn.Column(
        c.w_snap, pn.Row(pn.pane.Bokeh(v.f_p), pn.pane.Bokeh(v.f_r)), d["P"]
    )
    kymograph = pn.Column(pn.Row(c.w_kymo, d["kymograph"]), pn.pane.Bokeh(v.f_k))
    flow = pn.Column(d["flow_curve"], pn.pane.Bokeh(v.f_f), v.hb_text)
    return pn.Column(pn.Row(reading, states), pn.Row(kymograph, flow))


def page(c: Controls, views: Views, uploads: Uploads, exports: Exports) -> pn.Column:
    """The page of one session, from its controls, views, uploads and exports."""
    header = pn.Row(
        pn.pane.HTML(
            "<b>EP-PLY residual stress probe explorer</b>: conditioning, "
            "training, step, reading [Owens 2025]",
            margin=(12, 10),
            styles={"font-size": "15px"},
        ),
        c.status.view,
    )
    controls = pn.Column(
        _material(c), _protocol(c), _reading(c), _data(c, uploads, exports)
    )
    return pn.Column(header, pn.Row(controls, _views(c, views, exports)))
