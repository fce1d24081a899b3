"""Hardpoint mode: a design in mm, travel and rack sliders, the wheel, every output, curves.

One controller again: (design, travel, rack) -> :func:`dws_nb.corner.solve.solve` ->
:func:`dws_nb.corner.metrics.compute` -> scene, outputs table, status; the curves over travel are
recomputed (one :func:`dws_nb.sweep`) only when the design or the rack changes, those over
rack when the design or the travel does.

Analysis panels sit in a tab strip under the view (``self.panels``): the curves (worked on
only while their tab is shown; they catch up when it is opened again), the
sensitivity tornado (:class:`~dws_nb.ui.tornado.TornadoPanel`, recomputed after a change
only while its tab is shown; a click on a bar selects that coordinate in the nudge boxes)
and the optimiser (:class:`~dws_nb.ui.optimise_panel.OptimisePanel`, Apply goes through
:meth:`HardpointExplorer.set_design`).  Another panel plugs in with
:meth:`HardpointExplorer.add_panel`; it can read ``self.design`` and call
:meth:`HardpointExplorer.set_design` to propose a new one.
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
from .controls import Looks, PlayControl, slider, slider_row, status_html, status_widget
from .layout import WhenShown, legend_html, mode_layout, tagged
from .numfmt import fmt
from .optimise_panel import OptimisePanel
from .scene import HARDPOINTS, SuspensionScene
from .tornado import TornadoPanel

TRAVEL_RANGE_MM = (-80.0, 80.0)
RACK_RANGE_MM = (-40.0, 40.0)
#: Points of the curves over travel and over rack.
CURVE_POINTS = 41
CURVE_KEYS = ("camber_deg", "toe_deg", "caster_deg", "kpi_deg")
CURVE_COLORS = ["#d62728", "#1f77b4", "#2ca02c", "#9467bd"]
RC_KEY, RC_COLOR = "roll_center_z_mm", "#444444"
#: What the preset selector says after an upload.
UPLOADED = "{name} (uploaded)"
#: The nudge editor's title (a tornado click appends what it selected).
NUDGE_TITLE = "<b>Move a hardpoint (mm)</b>"
#: The note a design applied from the Optimise panel carries.
OPTIMISED = "Applied the optimised design (Optimise panel)."


def outputs_html(design: D.Design, met: M.Metrics) -> str:
    """The outputs table: key, value (fixed decimals of its unit), unit; the definition and
    sign rule as each row's tooltip."""
    rows = []
    for k in M.output_keys(design):
        v = float(np.asarray(met[k]))
        why = met.reasons.get(k, "") if not math.isfinite(v) else ""
        tip = html.escape(M.HELP[k] + (f" — undefined here: {why}" if why else ""), quote=True)
        rows.append(f"<tr title='{tip}'><td>{k}</td><td style='text-align:right'>{fmt(v, M.UNITS[k])}</td>"
                    f"<td>{html.escape(M.UNITS[k])}</td></tr>")
    return ("<div style='font-family:monospace;font-size:12px'><table class='dws-outputs'>"
            "<tr><th>output (hover: definition)</th><th>value</th><th>unit</th></tr>" + "".join(rows)
            + "</table></div>")


def problems(message: str) -> list[str]:
    """The core's one-line ``"source: a; b; c"`` validation message as its list of problems."""
    _, sep, rest = message.partition(": ")
    return [p for p in (rest if sep else message).split("; ") if p]


def _download_link(text: str, filename: str, mime: str, label: str) -> str:
    data = base64.b64encode(text.encode()).decode()
    return (f"<a download='{html.escape(filename, quote=True)}' href='data:{mime};base64,{data}' "
            f"class='dws-download' style='margin-right:14px'>{html.escape(label)}</a>")


def _check(label: str, tooltip: str, cls: str) -> w.Checkbox:
    return tagged(w.Checkbox(value=False, description=label, indent=False, tooltip=tooltip,
                             layout=w.Layout(width="auto")), cls)


def _finite_or(p, fallback) -> np.ndarray:
    p = np.asarray(p, float)
    return p if np.isfinite(p).all() else np.asarray(fallback, float)


class HardpointExplorer:
    """Hardpoint mode of the explorer."""

    def __init__(self, preset: str = "fs_front", width: int = 720, height: int = 540):
        self.design = D.load_preset(preset)
        self.preset = tagged(w.Dropdown(options=list(D.PRESETS), value=preset, description="Design",
                                        style={"description_width": "52px"}, layout=w.Layout(width="100%")),
                             "dws-preset")
        self.reload = w.Button(description="Reload preset", tooltip="Throw away edits and uploads: the "
                               "selected preset as shipped", layout=w.Layout(width="auto"))
        self.upload = tagged(w.FileUpload(accept=".json", multiple=False, description="Upload design (JSON)",
                                          layout=w.Layout(width="auto")), "dws-upload")
        looks = Looks()
        self.travel = slider("travel_mm", "travel", 0.0, *TRAVEL_RANGE_MM, 0.5, ".1f",
                             "Wheel-centre vertical displacement from design, + = bump (mm); design: 0", looks)
        self.rack = slider("rack_mm", "rack", 0.0, *RACK_RANGE_MM, 0.5, ".1f",
                           "tie_inner displacement along y from design, + = towards +y (left) (mm); design: 0", looks)
        self.point = tagged(w.Dropdown(options=list(D.POINT_NAMES), value="tie_inner", description="Hardpoint",
                                       style={"description_width": "70px"}, layout=w.Layout(width="100%")),
                            "dws-nudge-point")
        self.coords = [tagged(w.FloatText(description=c, step=1.0, layout=w.Layout(width="auto", flex="1 1 0",
                                                                                   min_width="90px"),
                                          style={"description_width": "14px"}), f"dws-nudge-{c}") for c in "xyz"]
        self.nudge_title = tagged(w.HTML(NUDGE_TITLE), "dws-nudge-title")
        self.status = status_widget()
        self.readout = tagged(w.HTML(), "dws-readout")
        self.downloads = w.HTML()
        self.view_buttons = tagged(w.ToggleButtons(options=list(HARDPOINTS.views), value="3D",
                                                   style={"button_width": "56px"}), "dws-views")
        self.toggles = {
            "axis": _check("steering axis", "KPI / caster line lca_outer -> uca_outer, to the ground", "dws-show-axis"),
            "ic": _check("instant centres", "Front- and side-view instant centres (blue) and the swing arms to the "
                                            "contact patch; at the patch when at infinity", "dws-show-ic"),
            "rc": _check("roll centre", "Kinematic roll centre (magenta) on the centreline y = 0", "dws-show-rc")}
        self.pin_button = tagged(w.ToggleButton(value=False, description="Pin as reference",
                                                tooltip="Keep this pose drawn as a ghost and its curves dashed",
                                                layout=w.Layout(width="auto")), "dws-pin")
        pose = solve(self.design)
        self.scene = SuspensionScene(pose.points, HARDPOINTS, width, height, tyre=self._tyre(pose),
                                     ground_z=float(pose.contact_patch[2]))
        self._build_curves()
        self._filling = False
        self._version = 0  # bumped with every new design; the curves' cache keys use it
        self._travel_key = self._rack_key = None
        self._travel_table = (None, None)  # (key, the sweep over travel at that design and rack)
        self._downloads_key = None  # the design and rack of the download links
        self._fill_coords()

        self.travel.observe(lambda _: self.update(), names="value")
        self.rack.observe(lambda _: self.update(), names="value")
        # the play heads follow the sliders after the controller ran (their messages go last)
        self.plays = {"travel_mm": PlayControl(self.travel, "travel_mm"), "rack_mm": PlayControl(self.rack, "rack_mm")}
        self.preset.observe(self._on_preset, names="value")
        self.reload.on_click(lambda _: self._load_preset(self._preset_name))
        self.upload.observe(self._on_upload, names="value")
        self.point.observe(lambda _: self._fill_coords(), names="value")
        for box in self.coords:
            box.observe(self._on_nudge, names="value")
        self.view_buttons.observe(lambda ch: self.scene.view(ch["new"]), names="value")
        for name, box in self.toggles.items():
            box.observe(lambda ch, name=name: self.scene.show_overlay(name, ch["new"]), names="value")
        self.pin_button.observe(lambda ch: self.pin(ch["new"]), names="value")
        self._preset_name = preset
        self._solved: tuple | None = None
        self.panels = tagged(w.Tab(children=[self.curves_panel], titles=("Curves",)), "dws-panels")
        self._curves = WhenShown(self.panels, 0, self._update_curves)  # no chart work while another panel is shown
        self.tornado = TornadoPanel(lambda: self.design, self.pose, self.select_coordinate)
        self.optimiser = OptimisePanel(lambda: self.design, lambda d: self.set_design(d, OPTIMISED))
        self._sensitivity = WhenShown(self.panels, self.add_panel("Sensitivity", self.tornado.widget),
                                      self.tornado.refresh)
        self.add_panel("Optimise", self.optimiser.widget)
        self.update()

        controls = [self.preset, w.HBox([self.reload, self.upload], layout=w.Layout(flex_flow="row wrap")),
                    w.HTML("<b>Travel and steer (mm)</b>"),
                    slider_row(self.travel, 0.0, "design", looks), self.plays["travel_mm"].widget,
                    slider_row(self.rack, 0.0, "design", looks), self.plays["rack_mm"].widget,
                    self.nudge_title, self.point,
                    w.HBox(self.coords, layout=w.Layout(width="100%")), self.downloads]
        bar = w.HBox([self.view_buttons, *self.toggles.values(), self.pin_button],
                     layout=w.Layout(flex_flow="row wrap", align_items="center"))
        self.widget = mode_layout("Hardpoints (mm): a design, its wheel and every output", self.status,
                                  controls=controls, view=[bar, self.scene.renderer], readout=self.readout,
                                  bottom=[self.panels])
        self.widget.add_class("dws-mode-hardpoint")

    def add_panel(self, title: str, widget: w.Widget) -> int:
        """Add an analysis panel (a tab under the view); returns its index."""
        self.panels.children = (*self.panels.children, widget)
        self.panels.set_title(len(self.panels.children) - 1, title)
        return len(self.panels.children) - 1

    def pose(self) -> tuple[float, float]:
        """The pose on screen: ``(travel_mm, rack_mm)``."""
        return float(self.travel.value), float(self.rack.value)

    def select_coordinate(self, point: str, axis: str) -> None:
        """Select ``point``'s ``axis`` ("x", "y" or "z") in the nudge boxes (a tornado bar's click)."""
        if point not in self.point.options:  # a damper point: the editor lists the design's points
            self.point.options = list(self.design.hardpoints)
        self.point.value = point
        for box, c in zip(self.coords, "xyz"):
            (box.add_class if c == axis else box.remove_class)("dws-nudge-selected")
        self.nudge_title.value = (f"{NUDGE_TITLE} <span class='dws-nudge-picked' style='color:#7a4b00'>"
                                  f"selected: {html.escape(point)} {axis}</span>")

    # ---- helpers --------------------------------------------------------------------
    def _tyre(self, pose: CornerPose):
        return (pose.points["wheel_center"], pose.spin_axis, self.design.loaded_radius, pose.contact_patch)

    def _build_curves(self) -> None:
        def figure(xlabel: str, title: str, cls: str):
            xs, ys, rc_scale = bq.LinearScale(), bq.LinearScale(), bq.LinearScale()
            marks = []
            for dashed in (True, False):  # the pinned reference (dashed) under the live curves
                style = {"line_style": "dashed", "opacities": [0.7] * 4, "visible": False} if dashed else {}
                angles = bq.Lines(x=np.zeros(CURVE_POINTS), y=np.zeros((len(CURVE_KEYS), CURVE_POINTS)),
                                  scales={"x": xs, "y": ys}, colors=CURVE_COLORS, labels=list(CURVE_KEYS), **style)
                rc = bq.Lines(x=np.zeros(CURVE_POINTS), y=np.zeros(CURVE_POINTS), scales={"x": xs, "y": rc_scale},
                              colors=[RC_COLOR], labels=[RC_KEY], line_style="dashed" if dashed else "dash_dotted",
                              visible=not dashed)
                marks.append((angles, rc))
            marker = bq.Lines(x=[0.0, 0.0], y=[0.0, 0.0], scales={"x": xs, "y": ys}, colors=["#555555"],
                              line_style="dashed")
            fig = bq.Figure(marks=[*marks[0], *marks[1], marker], title=title,
                            axes=[bq.Axis(scale=xs, label=xlabel), bq.Axis(scale=ys, side="left", label="angle (deg)"),
                                  bq.Axis(scale=rc_scale, side="right", label="roll centre (mm)", grid_lines="none")],
                            fig_margin={"top": 36, "bottom": 40, "left": 55, "right": 55},
                            layout=w.Layout(width="auto", height="290px", min_width="0"))
            tagged(fig, cls, "dws-curves")
            return fig, marks[1], marks[0], marker

        self.fig_travel, self.lines_travel, self.ref_travel, self.mark_travel = figure(
            "travel (mm)", "over travel", "dws-curves-travel")
        self.fig_rack, self.lines_rack, self.ref_rack, self.mark_rack = figure(
            "rack (mm)", "over rack (steer)", "dws-curves-rack")
        key = legend_html([*CURVE_KEYS, f"{RC_KEY} (right axis, -.-)"], [*CURVE_COLORS, RC_COLOR], dashed_note=True)
        self.curves_panel = w.VBox([w.HTML(key), tagged(w.Box([self.fig_travel, self.fig_rack]), "dws-figures")])

    def _fill_coords(self) -> None:
        self._filling = True
        try:
            for box, c in zip(self.coords, getattr(self.design, self.point.value)):
                box.value = float(c)
        finally:
            self._filling = False

    def set_design(self, design: D.Design, note: str = "") -> None:
        """Show ``design`` (from a preset, an upload, an edit or a plugged-in panel)."""
        self.design = design
        self._version += 1
        if not set(self.point.options) <= set(design.hardpoints):  # damper points, and this design has none
            self.point.options = list(D.POINT_NAMES)
        self._fill_coords()
        self.optimiser.follow(design)
        pose = solve(design, *self.pose())
        if pose.ok:
            self.scene.fit(pose.points, self._tyre(pose), ground_z=float(solve(design).contact_patch[2]))
        self.update(note)

    def pin(self, on: bool) -> None:
        """Pin (or unpin) the pose and curves on screen as the reference to compare with."""
        self.scene.pin(on)
        self._update_curves()  # the live curves up to date, even while their panel is hidden
        for live, ref in ((self.lines_travel, self.ref_travel), (self.lines_rack, self.ref_rack)):
            for a, b in zip(live, ref):
                with b.hold_sync():
                    if on:
                        b.x, b.y = a.x, a.y
                    b.visible = bool(on and a.visible)

    # ---- events ---------------------------------------------------------------------
    def _on_preset(self, change) -> None:
        if change["new"] in D.PRESETS and not self._filling:
            self._load_preset(change["new"])

    def _load_preset(self, name: str) -> None:
        self._preset_name = name
        self._show_in_selector(name)
        self.set_design(D.load_preset(name), f"Loaded preset {name}.")

    def _show_in_selector(self, label: str) -> None:
        self._filling = True
        try:
            self.preset.options = list(D.PRESETS) + ([] if label in D.PRESETS else [label])
            self.preset.value = label
        finally:
            self._filling = False

    def _on_upload(self, change) -> None:
        files = change["new"]
        if not files:
            return
        f = files[0]
        name = f.get("name", "upload")
        try:
            design = D.design_from_json(bytes(f["content"]).decode("utf-8"), source=name)
        except (ValueError, UnicodeDecodeError) as exc:  # UnicodeDecodeError is a ValueError too
            found = problems(str(exc))
            head = f"{name} was not loaded, the current design is kept: "
            text = head + (found[0] if len(found) == 1 else f"{len(found)} problems, the first: {found[0]}")
            self.status.value = status_html("error", text, found if len(found) > 1 else ())
            return
        self._show_in_selector(UPLOADED.format(name=design.name or name))
        self.set_design(design, f"Loaded {name}.")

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
        self.set_design(design)

    # ---- controller -----------------------------------------------------------------
    def update(self, note: str = "") -> None:
        """Solve the pose, refresh scene, outputs, status and curves; never raises."""
        try:
            travel, rack = self.pose()
            if not note and self._solved == (self._version, travel, rack):
                return  # a page echoing a value back is no change
            pose = solve(self.design, travel, rack)
            met = M.compute(pose)
            # the numbers first: the front-end handles messages in order, and the table is
            # what a student reads while dragging; then the drawing, then the curves
            self.readout.value = outputs_html(self.design, met)
            text = pose.message + ("" if pose.ok else " The drawing keeps the last pose that assembled.")
            extra = met.note() if pose.ok else ""
            self.status.value = status_html(pose.status, " ".join(t for t in (note, text, extra) if t))
            if pose.ok:
                self.scene.show(pose.points, tyre=self._tyre(pose))
                self._overlays(pose, met)
            self._curves()
            self._sensitivity()
            self._update_downloads()
            self._solved = (self._version, travel, rack)
        except Exception:  # the UI boundary: keep the app alive and say what happened
            self.status.value = status_html("error", "internal error, the app keeps running: "
                                             + traceback.format_exc(limit=1).strip().splitlines()[-1])

    def _overlays(self, pose: CornerPose, met: M.Metrics) -> None:
        """Instant centres and roll centre of the pose; one at infinity is drawn at the patch."""
        C, W = pose.contact_patch, pose.points["wheel_center"]
        v = {k: float(np.asarray(met[k])) for k in ("fvic_y_mm", "fvic_z_mm", "svic_x_mm", "svic_z_mm", RC_KEY)}
        fvic = _finite_or((W[0], v["fvic_y_mm"], v["fvic_z_mm"]), C)
        svic = _finite_or((v["svic_x_mm"], W[1], v["svic_z_mm"]), C)
        rc = _finite_or((W[0], 0.0, self.scene.ground_z + v[RC_KEY]), C)
        self.scene.set_overlay("ic", [[C, fvic], [C, svic]], [fvic, svic])
        self.scene.set_overlay("rc", [[C, rc]], [rc])

    def _sweep_over_travel(self):
        """The sweep over travel at the current rack (the curves over travel and the CSV
        download), computed once per design and rack."""
        key = (self._version, float(self.rack.value))
        if self._travel_table[0] != key:
            t = np.linspace(*TRAVEL_RANGE_MM, CURVE_POINTS)
            self._travel_table = (key, sweep(self.design, travel_mm=t, rack_mm=key[1]))
        return self._travel_table[1]

    def _update_curves(self) -> None:
        """The markers to the pose; a chart recomputed when what it depends on changed (the
        curves over travel on design and rack, those over rack on design and travel).

        What a student watches goes first (the front-end handles messages in order): the
        marker of a chart that stays, then a chart recomputed."""
        travel, rack = self.pose()
        travel_stale = (self._version, rack) != self._travel_key
        rack_stale = (self._version, travel) != self._rack_key
        if not travel_stale:
            _set_marker(self.lines_travel[0], self.mark_travel, travel)
        if not rack_stale:
            _set_marker(self.lines_rack[0], self.mark_rack, rack)
        if rack_stale:
            r = np.linspace(*RACK_RANGE_MM, CURVE_POINTS)
            _set_lines(self.lines_rack, r, sweep(self.design, travel_mm=travel, rack_mm=r))
            _set_marker(self.lines_rack[0], self.mark_rack, rack)
            self._rack_key = (self._version, travel)
        if travel_stale:
            _set_lines(self.lines_travel, np.linspace(*TRAVEL_RANGE_MM, CURVE_POINTS), self._sweep_over_travel())
            _set_marker(self.lines_travel[0], self.mark_travel, travel)
            self._travel_key = (self._version, rack)

    def _update_downloads(self) -> None:
        """The download links (a sweep's CSV, tens of kB: sent last) for the design and rack."""
        table = self._sweep_over_travel()
        if self._downloads_key == self._travel_table[0]:
            return
        self.downloads.value = (_download_link(table.to_csv(), "sweep.csv", "text/csv", "Download sweep (CSV)")
                                + _download_link(D.design_json(self.design), "design.json", "application/json",
                                                 "Download design (JSON)"))
        self._downloads_key = self._travel_table[0]


def _set_marker(angles: bq.Lines, marker: bq.Lines, x: float) -> None:
    """The dashed vertical line at ``x`` over the height of the chart's angle curves."""
    y = np.asarray(angles.y, dtype=float)
    lo, hi = (float(np.nanmin(y)), float(np.nanmax(y))) if np.isfinite(y).any() else (-1.0, 1.0)
    with marker.hold_sync():
        marker.x, marker.y = [x, x], [lo, hi]


def _set_lines(marks: tuple[bq.Lines, bq.Lines], x: np.ndarray, table) -> None:
    for lines, y in zip(marks, (np.array([table[k] for k in CURVE_KEYS]), np.asarray(table[RC_KEY]))):
        with lines.hold_sync():
            lines.visible = bool(np.isfinite(y).any())  # an all-NaN line is an invalid SVG path
            lines.x = x
            lines.y = y if lines.visible else np.zeros_like(y)
