"""Axle mode: both corners and the body, heave, roll and rack sliders (with play), the
rolled ground, the axle's roll centre, readouts and curves.

One controller, :meth:`AxleExplorer.update`: (axle, heave, roll, rack) ->
:func:`dws_nb.axle.sweep.axle_sweep` (one row) -> scene, readout, status; the curves
(Ackermann over rack; roll-centre migration and camber to the ground over roll) are one
sweep each, recomputed only when what they depend on changes.  The chassis is held still
and the ground rolls, as in the core (CONVENTIONS.md, "Axle motions").

The scene is drawn here with a small helper of its own, in the line-segment style of
:mod:`dws_nb.ui.scene` (one ``LineSegments2`` for every link, wheel, the ground grid and
the roll-centre lines; one ``Dots`` for the joints): no object sets an Euler
``rotation`` (pythreejs issue 413), the camera is placed by a quaternion.
"""

from __future__ import annotations

import html
import math
import traceback

import bqplot as bq
import ipywidgets as w
import numpy as np
import pythreejs as three

from ..axle import metrics as XM
from ..axle.model import AXLE_PRESETS, load_axle_preset
from ..axle.solve import solve_axle
from ..axle.sweep import axle_sweep
from .controls import Looks, PlayControl, slider, slider_row, status_html, status_widget
from .layout import mode_layout, tagged
from .numfmt import fmt
from .scene import FLOOR_RGB, GREY, HARDPOINTS, ORANGE, Dots
from .scene_geometry import look_at_quaternion, tyre_colors, tyre_segments

#: Slider ranges and steps (mm, deg).
HEAVE_RANGE_MM = (-40.0, 40.0)
ROLL_RANGE_DEG = (-4.0, 4.0)
RACK_RANGE_MM = (-40.0, 40.0)
STEPS = {"heave_mm": 0.5, "roll_deg": 0.05, "rack_mm": 0.5}
#: Points of each curve.
CURVE_POINTS = 41
#: Scene units per mm.
SCALE = 1.0 / 400.0
#: The ground grid: lines along x and across the track, half-length beyond the wheels (mm).
GROUND_LINES = 9
GROUND_MARGIN_MM = 300.0
GROUND_HALF_LENGTH_MM = 600.0
#: Camera directions of the view buttons (ISO axes), and the camera's distance (scene units).
VIEWS = {"front": (1.0, 0.0, 0.0), "rear": (-1.0, 0.0, 0.0), "top": (0.0, 0.0, 1.0), "3D": (1.4, 0.9, 0.7)}
CAMERA_DISTANCE = 8.0

#: Each corner's links and joints: the hardpoint layout's, without the spin-axis stub.
_CORNER_LINKS = tuple(link for link in HARDPOINTS.links if "spindle_point" not in link)
#: The body: the chassis frame through both corners' inner pivots.
_BODY_LINKS = (("uca_front", "uca_front"), ("uca_rear", "uca_rear"), ("lca_front", "lca_front"),
               ("lca_rear", "lca_rear"), ("tie_inner", "tie_inner"))
_BODY_SIDE_LINKS = (("uca_front", "lca_front"), ("uca_rear", "lca_rear"), ("uca_front", "uca_rear"),
                    ("lca_front", "lca_rear"))
_JOINTS = HARDPOINTS.joints
#: Readout rows: (column, label).
READOUT = (("travel_mm_left", "travel left"), ("travel_mm_right", "travel right"), ("body_roll_deg", "body roll"),
           ("steer_deg_left", "steer left"), ("steer_deg_right", "steer right"), ("ackermann_pct", "Ackermann"),
           ("ackermann_outer_pct", "Ackermann (outer)"), ("turning_radius_mm", "turning radius"),
           ("roll_center_y_mm", "roll centre y"), ("roll_center_z_mm", "roll centre z"),
           ("roll_center_height_mm", "roll centre height"), ("camber_ground_deg_left", "camber to ground L"),
           ("camber_ground_deg_right", "camber to ground R"), ("roll_camber_deg_per_deg_left", "roll camber L"),
           ("roll_camber_deg_per_deg_right", "roll camber R"), ("roll_steer_deg_per_deg_left", "roll steer L"),
           ("roll_steer_deg_per_deg_right", "roll steer R"), ("track_change_mm", "track change"),
           ("anti_dive_pct_left", "anti-dive"), ("anti_squat_pct_left", "anti-squat"),
           ("anti_lift_pct_left", "anti-lift"))


def readout_html(table, row: int = 0) -> str:
    """The readout: the axle outputs of one table row, key, value, unit; the sign rule as
    each row's tooltip."""
    rows = []
    for key, label in READOUT:
        if key not in table:
            continue
        v = float(table[key][row])
        base = key.removesuffix("_left") if key.startswith("anti_") else key
        unit = XM.UNITS.get(key, "%")
        tip = html.escape(XM.HELP.get(key, f"{base}: the corners' (CONVENTIONS.md), left side"), quote=True)
        rows.append(f"<tr title='{tip}'><td>{label}</td><td class='dws-{key}' style='text-align:right'>{fmt(v, unit)}</td>"
                    f"<td>{html.escape(unit)}</td></tr>")
    return ("<div style='font-family:monospace;font-size:12px'><table class='dws-axle-outputs'>"
            "<tr><th>output</th><th>value</th><th>unit</th></tr>" + "".join(rows) + "</table></div>")


def _segments(pose, i: int) -> tuple[np.ndarray, np.ndarray]:
    """Segments ``(n, 2, 3)`` (mm) of the drawing of row ``i`` and their colours ``(n, 2, 3)``."""
    sides = (pose.left.points, pose.right.points)
    segs, cols = [], []
    for pts in sides:
        for a, b, c in _CORNER_LINKS:
            segs.append((pts[a][i], pts[b][i]))
            cols.append(c)
    for a, b in _BODY_LINKS:
        segs.append((sides[0][a][i], sides[1][b][i]))
        cols.append(GREY)
    for pts in sides:
        for a, b in _BODY_SIDE_LINKS:
            segs.append((pts[a][i], pts[b][i]))
            cols.append(GREY)
    cols = np.repeat(np.asarray(cols, dtype=np.float32)[:, None, :], 2, axis=1)
    segs, cols = [np.asarray(segs, dtype=float)], [cols]
    for corner, d in zip((pose.left, pose.right), pose.axle.corners):
        segs.append(tyre_segments(corner.points["wheel_center"][i], corner.spin_axis[i], d.loaded_radius,
                                  corner.contact_patch[i]))
        cols.append(tyre_colors())
    segs.append(np.asarray(_ground(pose, i), dtype=float))
    cols.append(np.full((2 * GROUND_LINES, 2, 3), FLOOR_RGB, dtype=np.float32))
    return np.concatenate(segs), np.concatenate(cols)


def _ground(pose, i: int) -> list:
    """The rolled ground plane as a grid of segments through the contact patches' midpoint."""
    cl, cr = pose.left.contact_patch[i], pose.right.contact_patch[i]
    mid = 0.5 * (cl + cr)
    psi = float(pose.body_roll_rad[i])
    across = np.array([0.0, math.cos(psi), -math.sin(psi)])  # in the ground plane, towards +y
    along = np.array([1.0, 0.0, 0.0])
    half = 0.5 * float(np.linalg.norm(cl - cr)) + GROUND_MARGIN_MM
    out = []
    for s in np.linspace(-1.0, 1.0, GROUND_LINES):
        out.append((mid + s * half * across - GROUND_HALF_LENGTH_MM * along,
                    mid + s * half * across + GROUND_HALF_LENGTH_MM * along))
        out.append((mid + s * GROUND_HALF_LENGTH_MM * along - half * across,
                    mid + s * GROUND_HALF_LENGTH_MM * along + half * across))
    return out


def _rc_segments(pose, i: int, rc: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The two contact-patch normals to the roll centre ``rc`` (mm), NaN-free."""
    if not np.all(np.isfinite(rc)):
        rc = 0.5 * (pose.left.contact_patch[i] + pose.right.contact_patch[i])
    segs = np.array([(pose.left.contact_patch[i], rc), (pose.right.contact_patch[i], rc)], dtype=float)
    return segs, np.full((2, 2, 3), ORANGE, dtype=np.float32)


class AxleScene:
    """The 3D view of an axle pose: built once, updated in place by :meth:`show`."""

    def __init__(self, pose, rc: np.ndarray, width: int, height: int):
        segs, cols = self._all(pose, rc)
        self.center = np.mean(segs.reshape(-1, 3), axis=0)
        self.links = three.LineSegmentsGeometry(positions=self._scene(segs), colors=cols)
        self.link_mesh = three.LineSegments2(self.links, three.LineMaterial(linewidth=4, vertexColors="VertexColors"))
        self.link_mesh.frustumCulled = False
        self.joints = Dots(self._scene(self._joints(pose, rc)), [c for _, c in _JOINTS] * 2 + [ORANGE], 12.0)
        self.camera = three.PerspectiveCamera(fov=40, aspect=width / height, near=0.05, far=200, up=(0, 0, 1))
        self.controls = three.OrbitControls(controlling=self.camera, target=(0.0, 0.0, 0.0))
        self.scene = three.Scene(children=[self.link_mesh, self.joints.mesh, self.camera,
                                           three.AmbientLight(intensity=0.9)], background="#f7f7f7")
        self.renderer = three.Renderer(camera=self.camera, scene=self.scene, controls=[self.controls],
                                       width=width, height=height, antialias=True)
        self.renderer.add_class("dws-scene")
        self.renderer.add_class("dws-scene-axle")
        self.view("3D")

    @staticmethod
    def _all(pose, rc):
        segs, cols = _segments(pose, 0)
        rs, rcol = _rc_segments(pose, 0, rc)
        return np.concatenate([segs, rs]), np.concatenate([cols, rcol])

    @staticmethod
    def _joints(pose, rc) -> np.ndarray:
        pts = [side.points[n][0] for side in (pose.left, pose.right) for n, _ in _JOINTS]
        c = rc if np.all(np.isfinite(rc)) else 0.5 * (pose.left.contact_patch[0] + pose.right.contact_patch[0])
        return np.array(pts + [c], dtype=float)

    def _scene(self, mm: np.ndarray) -> np.ndarray:
        return ((mm - self.center) * SCALE).astype(np.float32)

    def to_mm(self, scene_points) -> np.ndarray:
        """Scene coordinates back to mm (for checks)."""
        return np.asarray(scene_points, dtype=float) / SCALE + self.center

    def view(self, name: str) -> None:
        d = np.asarray(VIEWS[name], float)
        position = CAMERA_DISTANCE * d / np.linalg.norm(d)
        up = (1.0, 0.0, 0.0) if name == "top" else (0.0, 0.0, 1.0)
        with self.camera.hold_sync():
            self.camera.position = tuple(float(c) for c in position)
            self.camera.quaternion = look_at_quaternion(position, (0.0, 0.0, 0.0), up)
        self.controls.target = (0.0, 0.0, 0.0)

    def show(self, pose, rc: np.ndarray) -> None:
        """Move the drawing to row 0 of ``pose`` with the roll centre at ``rc`` (mm, body axes)."""
        segs, _ = self._all(pose, rc)
        self.links.positions = self._scene(segs)
        self.joints.move(self._scene(self._joints(pose, rc)))


def _figure(xlabel: str, ylabel: str, labels: list[str], colors: list[str], cls: str, title: str):
    xs, ys = bq.LinearScale(), bq.LinearScale()
    lines = bq.Lines(x=np.zeros(CURVE_POINTS), y=np.zeros((len(labels), CURVE_POINTS)), scales={"x": xs, "y": ys},
                     colors=colors, labels=labels, display_legend=True)
    marker = bq.Lines(x=[0.0, 0.0], y=[0.0, 0.0], scales={"x": xs, "y": ys}, colors=["#555555"], line_style="dashed")
    fig = bq.Figure(marks=[lines, marker], title=title,
                    axes=[bq.Axis(scale=xs, label=xlabel), bq.Axis(scale=ys, side="left", label=ylabel)],
                    fig_margin={"top": 40, "bottom": 40, "left": 55, "right": 20},
                    layout=w.Layout(width="auto", height="260px", min_width="0"))
    tagged(fig, cls, "dws-curves")
    return fig, lines, marker


def _set(lines: bq.Lines, x: np.ndarray, y: np.ndarray) -> None:
    y = np.atleast_2d(np.asarray(y, dtype=float))
    with lines.hold_sync():
        lines.visible = bool(np.isfinite(y).any())  # an all-NaN line is an invalid SVG path
        lines.x = x
        lines.y = y if lines.visible else np.zeros_like(y)


class AxleExplorer:
    """Axle mode: an axle preset, heave, roll and rack sliders (roll and rack with play),
    both corners with the body on the rolled ground, the roll centre, readouts, curves."""

    def __init__(self, preset: str = "fs_front_axle", width: int = 600, height: int = 440):
        self.axle = load_axle_preset(preset)
        self.preset = tagged(w.Dropdown(options=list(AXLE_PRESETS), value=preset, description="Axle",
                                        style={"description_width": "52px"}, layout=w.Layout(width="100%")),
                             "dws-preset")
        looks = Looks()
        self.heave = slider("heave_mm", "heave mm", 0.0, *HEAVE_RANGE_MM, STEPS["heave_mm"], ".1f",
                            "Mean wheel travel, + = both wheels up (mm); design: 0", looks)
        self.roll = slider("roll_deg", "roll deg", 0.0, *ROLL_RANGE_DEG, STEPS["roll_deg"], ".2f",
                           "Body roll relative to the ground, + = left side up (ISO 8855, deg); design: 0", looks)
        self.rack = slider("rack_mm", "rack mm", 0.0, *RACK_RANGE_MM, STEPS["rack_mm"], ".1f",
                           "Rack travel, + = both tie_inner points towards +y (left) (mm); design: 0", looks)
        self.plays = {"roll_deg": PlayControl(self.roll, "roll_deg"), "rack_mm": PlayControl(self.rack, "rack_mm")}
        self.status = status_widget()
        self.readout = tagged(w.HTML(), "dws-readout")
        self.view_buttons = tagged(w.ToggleButtons(options=list(VIEWS), value="3D", style={"button_width": "56px"}),
                                   "dws-views")
        self.table = axle_sweep(self.axle)
        self.scene = AxleScene(solve_axle(self.axle), self._rc(self.table), width, height)
        self.fig_rack, self.lines_rack, self.mark_rack = _figure(
            "rack (mm)", "%", ["ackermann_pct"], ["#1f77b4"], "dws-curves-ackermann", "Ackermann over rack")
        self.fig_rc, self.lines_rc, self.mark_rc = _figure(
            "roll (deg)", "mm", ["roll_center_y_mm", "roll_center_z_mm"], ["#d62728", "#444444"],
            "dws-curves-roll-centre", "roll centre over roll")
        self.fig_camber, self.lines_camber, self.mark_camber = _figure(
            "roll (deg)", "deg", ["camber_ground_deg_left", "camber_ground_deg_right"], ["#2ca02c", "#9467bd"],
            "dws-curves-roll-camber", "camber to the ground over roll")
        self._rack_key = self._roll_key = None
        for s in (self.heave, self.roll, self.rack):
            s.observe(lambda _: self.update(), names="value")
        self.preset.observe(lambda ch: self._load(ch["new"]), names="value")
        self.view_buttons.observe(lambda ch: self.scene.view(ch["new"]), names="value")
        self._load(preset)
        self.widget = tagged(mode_layout(
            "Axle: both corners, the body on the rolled ground, the roll centre", self.status,
            controls=[self.preset, w.HTML("<b>Body motion and steer</b>"),
                      slider_row(self.heave, 0.0, "design", looks),
                      slider_row(self.roll, 0.0, "design", looks), self.plays["roll_deg"].widget,
                      slider_row(self.rack, 0.0, "design", looks), self.plays["rack_mm"].widget],
            view=[self.view_buttons, self.scene.renderer], readout=self.readout,
            bottom=[tagged(w.Box([self.fig_rack, self.fig_rc, self.fig_camber]), "dws-figures")]), "dws-mode-axle")

    # ---- helpers --------------------------------------------------------------------
    def _rc(self, table) -> np.ndarray:
        """The roll centre of row 0 in body axes (mm)."""
        z0 = float(np.mean(self.axle.design_contact_patches[:, 2]))
        return np.array([0.0, float(table["roll_center_y_mm"][0]), float(table["roll_center_z_mm"][0]) + z0])

    def _load(self, name: str) -> None:
        self.axle = load_axle_preset(name)
        play = self.plays["rack_mm"]
        self.rack.disabled = play.play.disabled = play.speed.disabled = not self.axle.steered
        if not self.axle.steered:
            self.rack.value = 0.0
        self._rack_key = self._roll_key = None
        self.update(f"Loaded axle {name} ({self.axle.position}, "
                    f"{'steered' if self.axle.steered else 'toe links, not steered'}).")

    # ---- controller -----------------------------------------------------------------
    def update(self, note: str = "") -> None:
        """Solve the pose, refresh scene, readout, status and curves; never raises."""
        try:
            h, phi, rack = float(self.heave.value), float(self.roll.value), float(self.rack.value)
            table = axle_sweep(self.axle, h, phi, rack)
            pose = table.poses[0]
            ok = table["status"][0] != "infeasible"
            if ok:
                self.scene.show(pose, self._rc(table))
                self.table = table
            text = f"At heave {h:g} mm, roll {phi:g} deg, rack {rack:g} mm: " + (table["message"][0] or "assembles.")
            if not ok:
                text += " The drawing keeps the last pose that assembled."
            self.readout.value = readout_html(table)  # the numbers first (the front-end keeps the order)
            self.status.value = status_html(str(table["status"][0]), " ".join(t for t in (note, text) if t))
            self._update_curves(h, phi, rack)
        except Exception:  # the UI boundary: keep the app alive and say what happened
            self.status.value = status_html("error", "internal error, the app keeps running: "
                                             + traceback.format_exc(limit=1).strip().splitlines()[-1])

    def _update_curves(self, h: float, phi: float, rack: float) -> None:
        ax = self.axle
        if (ax, h, phi) != self._rack_key:
            r = np.linspace(*RACK_RANGE_MM, CURVE_POINTS)
            t = axle_sweep(ax, h, phi, r) if ax.steered else None
            y = t["ackermann_pct"] if t is not None and "ackermann_pct" in t else np.full(CURVE_POINTS, np.nan)
            _set(self.lines_rack, r, y)
            self._rack_key = (ax, h, phi)
        if (ax, h, rack) != self._roll_key:
            p = np.linspace(*ROLL_RANGE_DEG, CURVE_POINTS)
            t = axle_sweep(ax, h, p, rack)
            _set(self.lines_rc, p, [t["roll_center_y_mm"], t["roll_center_z_mm"]])
            _set(self.lines_camber, p, [t["camber_ground_deg_left"], t["camber_ground_deg_right"]])
            self._roll_key = (ax, h, rack)
        for lines, marker, x in ((self.lines_rack, self.mark_rack, rack), (self.lines_rc, self.mark_rc, phi),
                                 (self.lines_camber, self.mark_camber, phi)):
            y = np.asarray(lines.y, dtype=float)
            lo, hi = (float(np.nanmin(y)), float(np.nanmax(y))) if lines.visible and np.isfinite(y).any() else (-1, 1)
            marker.x, marker.y = [x, x], [lo, hi]
