"""Hardpoint mode: a design in mm, travel and rack sliders, the wheel, every output, curves.

One controller again: (design, travel, rack) -> :func:`dws_nb.corner.solve.solve` ->
:func:`dws_nb.corner.metrics.compute` -> scene, outputs table, status; curves over travel and
rack are recomputed (one :func:`dws_nb.sweep`) only when the design or the rack changes.
"""

from __future__ import annotations

import base64
import html
import math
import traceback

import bqplot as bq
import ipywidgets as w
import numpy as np

from ..corner import design as D
from ..corner import metrics as M
from ..corner.result import CornerPose
from ..corner.solve import solve
from ..corner.sweep import sweep
from .controls import status_html
from .scene import HARDPOINTS, SuspensionScene

TRAVEL_RANGE_MM = (-80.0, 80.0)
RACK_RANGE_MM = (-40.0, 40.0)
#: Points of the curves over travel and over rack.
CURVE_POINTS = 41
CURVE_KEYS = ("camber_deg", "toe_deg", "caster_deg", "kpi_deg")
CURVE_COLORS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd"]
RC_KEY, RC_COLOR = "roll_center_z_mm", "#444444"
def _fmt(v: float) -> str:
    return "—" if not math.isfinite(v) else f"{v:.4g}" if abs(v) < 1e4 else f"{v:.0f}"


def outputs_html(design: D.Design, met: M.Metrics) -> str:
    """The outputs table: key, value, unit; the sign rule as each row's tooltip."""
    rows = []
    for k in M.output_keys(design):
        v = float(np.asarray(met[k]))
        why = met.reasons.get(k, "") if not math.isfinite(v) else ""
        tip = html.escape(M.HELP[k] + (f" — undefined here: {why}" if why else ""), quote=True)
        rows.append(f"<tr title='{tip}'><td>{k}</td><td style='text-align:right'>{_fmt(v)}</td>"
                    f"<td>{html.escape(M.UNITS[k])}</td></tr>")
    return ("<div style='font-family:monospace;font-size:12px'><table class='dws-outputs'>"
            "<tr><th>output</th><th>value</th><th>unit</th></tr>" + "".join(rows) + "</table></div>")


def _download_link(text: str, filename: str, mime: str, label: str) -> str:
    data = base64.b64encode(text.encode()).decode()
    return (f"<a download='{html.escape(filename, quote=True)}' href='data:{mime};base64,{data}' "
            f"class='dws-download' style='margin-right:14px'>{html.escape(label)}</a>")


class HardpointExplorer:
    """Hardpoint mode of the explorer."""

    def __init__(self, preset: str = "fs_front", width: int = 640, height: int = 460):
        self.design = D.load_preset(preset)
        self.preset = w.Dropdown(options=list(D.PRESETS), value=preset, description="Preset")
        self.reload = w.Button(description="Reload preset", icon="undo",
                               tooltip="Throw away edits and uploads: the selected preset as shipped")
        self.upload = w.FileUpload(accept=".json", multiple=False, description="Upload design")
        self.upload.add_class("dws-upload")
        self.travel = w.FloatSlider(value=0.0, min=TRAVEL_RANGE_MM[0], max=TRAVEL_RANGE_MM[1], step=0.5,
                                    description="travel mm", continuous_update=True,
                                    tooltip="Wheel-centre vertical displacement from design, + = bump (mm)",
                                    style={"description_width": "72px"}, layout=w.Layout(width="330px"))
        self.travel.add_class("dws-slider-travel_mm")
        self.rack = w.FloatSlider(value=0.0, min=RACK_RANGE_MM[0], max=RACK_RANGE_MM[1], step=0.5,
                                  description="rack mm", continuous_update=True,
                                  tooltip="tie_inner displacement along y from design, + = towards +y (left) (mm)",
                                  style={"description_width": "72px"}, layout=w.Layout(width="330px"))
        self.rack.add_class("dws-slider-rack_mm")
        self.point = w.Dropdown(options=list(D.POINT_NAMES), value="tie_inner", description="Hardpoint")
        self.coords = [w.FloatText(description=c, step=1.0, layout=w.Layout(width="160px"),
                                   style={"description_width": "20px"}) for c in "xyz"]
        for c, box in zip("xyz", self.coords):
            box.add_class(f"dws-nudge-{c}")
        self.status = w.HTML()
        self.status.add_class("dws-status")
        self.readout = w.HTML()
        self.readout.add_class("dws-readout")
        self.downloads = w.HTML()
        self.view_buttons = w.ToggleButtons(options=list(HARDPOINTS.views), value="3D", description="View",
                                            style={"button_width": "60px"})
        pose = solve(self.design)
        self.scene = SuspensionScene(pose.points, HARDPOINTS, width, height, wheel=self._wheel(pose),
                                     ground_z=float(pose.contact_patch[2]))
        self._build_curves()
        self._filling = False
        self._version = 0  # bumped with every new design; the curves' cache keys use it
        self._travel_key = self._rack_key = None
        self._fill_coords()

        self.travel.observe(lambda _: self.update(), names="value")
        self.rack.observe(lambda _: self.update(), names="value")
        self.preset.observe(lambda ch: self._load_preset(ch["new"]), names="value")
        self.reload.on_click(lambda _: self._load_preset(self.preset.value))
        self.upload.observe(self._on_upload, names="value")
        self.point.observe(lambda _: self._fill_coords(), names="value")
        for box in self.coords:
            box.observe(self._on_nudge, names="value")
        self.view_buttons.observe(lambda ch: self.scene.view(ch["new"]), names="value")
        self.update()

        left = w.VBox([self.preset, w.HBox([self.reload, self.upload]), self.travel, self.rack,
                       w.HTML("<b>Move a hardpoint (mm)</b>"), self.point, *self.coords, self.downloads],
                      layout=w.Layout(width="360px"))
        right = w.VBox([self.status, self.view_buttons, self.scene.renderer, w.HBox([self.fig_travel, self.fig_rack])])
        self.widget = w.HBox([left, right, self.readout])
        self.widget.add_class("dws-mode-hardpoint")

    # ---- helpers --------------------------------------------------------------------
    def _wheel(self, pose: CornerPose):
        return (pose.points["wheel_center"], pose.spin_axis, self.design.loaded_radius)

    def _build_curves(self) -> None:
        def figure(xlabel: str, title: str, cls: str):
            xs, ys = bq.LinearScale(), bq.LinearScale()
            lines = bq.Lines(x=np.zeros(CURVE_POINTS), y=np.zeros((len(CURVE_KEYS), CURVE_POINTS)),
                             scales={"x": xs, "y": ys}, colors=CURVE_COLORS, labels=list(CURVE_KEYS),
                             display_legend=True)
            rc_scale = bq.LinearScale()
            rc = bq.Lines(x=np.zeros(CURVE_POINTS), y=np.zeros(CURVE_POINTS), scales={"x": xs, "y": rc_scale},
                          colors=[RC_COLOR], labels=[RC_KEY], display_legend=True, line_style="dash_dotted")
            marker = bq.Lines(x=[0.0, 0.0], y=[0.0, 0.0], scales={"x": xs, "y": ys}, colors=["#555555"],
                              line_style="dashed")
            fig = bq.Figure(marks=[lines, rc, marker], title=title,
                            axes=[bq.Axis(scale=xs, label=xlabel), bq.Axis(scale=ys, side="left", label="deg"),
                                  bq.Axis(scale=rc_scale, side="right", label="roll centre (mm)", grid_lines="none")],
                            fig_margin={"top": 40, "bottom": 40, "left": 50, "right": 50},
                            layout=w.Layout(width="440px", height="290px"))
            fig.add_class(cls)
            return fig, (lines, rc), marker

        self.fig_travel, self.lines_travel, self.mark_travel = figure("travel (mm)", "over travel", "dws-curves-travel")
        self.fig_rack, self.lines_rack, self.mark_rack = figure("rack (mm)", "over rack (steer)", "dws-curves-rack")

    def _fill_coords(self) -> None:
        self._filling = True
        try:
            for box, c in zip(self.coords, getattr(self.design, self.point.value)):
                box.value = float(c)
        finally:
            self._filling = False

    def _set_design(self, design: D.Design, note: str = "") -> None:
        self.design = design
        self._version += 1
        self._fill_coords()
        self.update(note)

    # ---- events ---------------------------------------------------------------------
    def _load_preset(self, name: str) -> None:
        self._set_design(D.load_preset(name), f"Loaded preset {name}.")

    def _on_upload(self, change) -> None:
        files = change["new"]
        if not files:
            return
        f = files[0]
        name = f.get("name", "upload")
        try:
            design = D.design_from_json(bytes(f["content"]).decode("utf-8"), source=name)
        except (ValueError, UnicodeDecodeError) as exc:  # UnicodeDecodeError is a ValueError too
            self.status.value = status_html("error", f"{name} was not loaded, the current design is kept: {exc}")
            return
        self._set_design(design, f"Loaded {name}.")

    def _on_nudge(self, change) -> None:
        if self._filling:
            return
        data = D.design_to_dict(self.design)
        data["hardpoints"][self.point.value] = [float(b.value) for b in self.coords]
        try:
            design = D.design_from_dict(data, source="edited design")
        except ValueError as exc:
            self._fill_coords()
            self.status.value = status_html("error", f"That move was not applied: {exc}")
            return
        self._set_design(design)

    # ---- controller -----------------------------------------------------------------
    def update(self, note: str = "") -> None:
        """Solve the pose, refresh scene, outputs, status and curves; never raises."""
        try:
            pose = solve(self.design, float(self.travel.value), float(self.rack.value))
            met = M.compute(pose)
            if pose.ok:
                self.scene.show(pose.points, wheel=self._wheel(pose))
            text = pose.message + ("" if pose.ok else " The drawing keeps the last pose that assembled.")
            extra = met.note() if pose.ok else ""
            self.status.value = status_html(pose.status, " ".join(t for t in (note, text, extra) if t))
            self.readout.value = outputs_html(self.design, met)
            self._update_curves()
        except Exception:  # the UI boundary: keep the app alive and say what happened
            self.status.value = status_html("error", "internal error, the app keeps running: "
                                             + traceback.format_exc(limit=1).strip().splitlines()[-1])

    def _update_curves(self) -> None:
        travel, rack = float(self.travel.value), float(self.rack.value)
        if (self._version, rack) != self._travel_key:  # the curves over travel depend on design and rack
            t = np.linspace(*TRAVEL_RANGE_MM, CURVE_POINTS)
            table = sweep(self.design, travel_mm=t, rack_mm=rack)
            _set_lines(self.lines_travel, t, table)
            self.downloads.value = (
                _download_link(table.to_csv(), "sweep.csv", "text/csv", "Download sweep (CSV)")
                + _download_link(D.design_json(self.design), "design.json", "application/json",
                                 "Download design (JSON)"))
            self._travel_key = (self._version, rack)
        if (self._version, travel) != self._rack_key:  # and those over rack on design and travel
            r = np.linspace(*RACK_RANGE_MM, CURVE_POINTS)
            _set_lines(self.lines_rack, r, sweep(self.design, travel_mm=travel, rack_mm=r))
            self._rack_key = (self._version, travel)
        for (lines, _), marker, x in ((self.lines_travel, self.mark_travel, travel),
                                      (self.lines_rack, self.mark_rack, rack)):
            y = np.asarray(lines.y, dtype=float)
            lo, hi = (float(np.nanmin(y)), float(np.nanmax(y))) if np.isfinite(y).any() else (-1.0, 1.0)
            marker.x, marker.y = [x, x], [lo, hi]


def _set_lines(marks: tuple[bq.Lines, bq.Lines], x: np.ndarray, table) -> None:
    for lines, y in zip(marks, (np.array([table[k] for k in CURVE_KEYS]), np.asarray(table[RC_KEY]))):
        with lines.hold_sync():
            lines.visible = bool(np.isfinite(y).any())  # an all-NaN line is an invalid SVG path
            lines.x = x
            lines.y = y if lines.visible else np.zeros_like(y)
