"""What the page writes: the scene of its settings, and each view as a CSV.

"Export scene" writes the settings as a scene file that ``epply run`` repeats;
"Download CSV" under a view writes the numbers it shows, every digit, with the
units and the settings in comment lines.
"""

from __future__ import annotations

import functools
import io

import panel as pn

from . import compute as C
from .controls import Controls
from .display import Display
from .state import SessionState
from .views import flow_csv, kymograph_csv, reading_csv, states_csv

__all__ = ["CSV_VIEWS", "Exports"]

#: the views with a CSV, and the stage each shows
CSV_VIEWS = {"reading": "reading", "P": "states", "kymograph": "states",
             "flow_curve": "flow"}  # fmt: skip


class Exports:
    """The export button and the CSV downloads of one session.

    Args:
        state: the settings exported
        display: the results the views show
        controls: the message beside "Export scene"
    """

    def __init__(self, state: SessionState, display: Display, controls: Controls):
        self.state, self.display, self.controls = state, display, controls
        self.w_export = pn.widgets.FileDownload(
            callback=self.scene_file,
            filename="scene.toml",
            label="Export scene",
            button_type="primary",
            width=150,
            css_classes=["export-scene"],
        )
        self.downloads = {
            name: pn.widgets.FileDownload(
                callback=functools.partial(self.csv_file, name),
                filename=f"{name}.csv",
                label="Download CSV",
                width=130,
                button_type="light",
                css_classes=[f"csv-{name}"],
            )
            for name in CSV_VIEWS
        }

    def name_scene(self, s: C.Settings) -> None:
        """Name the exported file after the settings' scene."""
        self.w_export.filename = f"{C.scene_data(s)['scene']['name']}.toml"

    def set_enabled(self, enabled: bool) -> None:
        """Offer the export only for settings the package accepts."""
        self.w_export.disabled = not enabled

    def scene_file(self) -> io.StringIO:
        """The scene file of the settings (a comment saying why, if refused)."""
        try:
            return io.StringIO(C.scene_toml(self.state.settings))
        except C.ExploreError as err:
            self.controls.messages["export"].show(str(err))
            return io.StringIO(f"# not exported: {err}\n")

    def csv_file(self, name: str) -> io.StringIO:
        """The CSV of the view `name` (one of :data:`CSV_VIEWS`)."""
        stage = CSV_VIEWS[name]
        if stage not in self.display.last:
            return io.StringIO("# nothing computed yet\n")
        s, result = self.display.last[stage]
        u = self.state.unit_factors(s)
        cols = {
            "reading": lambda: reading_csv(result, s, u),
            "P": lambda: states_csv(result, self.display.views.p.data),
            "kymograph": lambda: kymograph_csv(result, u),
            "flow_curve": lambda: flow_csv(result, u),
        }[name]()
        note = [
            f"epply explore, {self.state.units} units ({u.time_label}, "
            f"{u.stress_label})",
            f"settings: {s!r}",
        ]
        return io.StringIO(C.csv_text(cols, comments=note))
