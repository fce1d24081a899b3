"""The pythreejs scene of the paper's ``drawSuspension``, built once and updated in place.

Colour code (paper, section 5.2): red upper arm, purple lower arm, green upright, black
tie rod; joints as dots.  Where a loop cannot close, the open joint is bridged by an
orange segment and its two ends turn orange (the paper's Figure 3c,d, made explicit).

Every link (and the tyre) is one segment of a single ``LineSegments2`` and every joint
a round dot of a second one (:class:`Dots`), so a pose update is two widget messages
(BROWSER.md) and the page compiles one shader program for both.  The floor is drawn by
us as line segments in the ground plane: no object here sets an Euler ``rotation``
(pythreejs issue 413: the front-end sends the order back lower-cased and the kernel
raises ``TraitError`` on every page load).  Axes are the
model's, the camera's up is +z.  Overlays (steering axis, instant centres, roll centre)
and the pinned "ghost" are separate objects, hidden until asked for.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pythreejs as three

from .scene_geometry import (FLOOR_LINES, floor_segments, look_at_quaternion, steering_axis_segment,
                             tyre_colors, tyre_segments)

RED = (1.0, 0.0, 0.0)
PURPLE = (0.5, 0.0, 0.5)
GREEN = (0.0, 0.7, 0.0)
BLACK = (0.0, 0.0, 0.0)
ORANGE = (1.0, 0.55, 0.0)
GREY = (0.35, 0.35, 0.35)
#: The floor's colour: a blue grey no link, joint or tyre uses (a browser test finds it by pixels).
FLOOR = "#8fa8d8"
#: ... as RGB 0..1 (the floor and the axle tab's ground grid are drawn in vertex colours).
FLOOR_RGB = tuple(int(FLOOR[k:k + 2], 16) / 255.0 for k in (1, 3, 5))
AXIS_COLOUR = (0.95, 0.6, 0.0)
IC_COLOUR = (0.0, 0.45, 0.95)
RC_COLOUR = (0.85, 0.0, 0.6)
#: Joints are dots this many px across.
JOINT_PX = 14.0
#: The ghost of a pinned pose: drawn at this opacity.
GHOST_OPACITY = 0.28
#: The top views look down from this far off the vertical (tan of the tilt): exactly
#: overhead, the orbit controls (which keep the camera's up +z) have no defined "up" and,
#: once a student has orbited, draw a broken picture.
TOP_TILT = 0.02
#: Camera field of view (deg) and the margin around the linkage when the camera is fitted.
FOV_DEG = 40.0
FIT_MARGIN = 0.9
Colour = tuple[float, float, float]


@dataclass(frozen=True)
class Layout:
    """What a scene draws: links ``(from, to, colour)`` and joints ``(name, colour)`` by
    point name, the camera directions of the view buttons, the axis labels, the factor
    from the model's length unit to scene units, and whether a tyre is drawn about
    ``"wheel_center"``; ``axis`` names the two points of the steering axis (lower, upper)."""

    links: tuple[tuple[str, str, Colour], ...]
    joints: tuple[tuple[str, Colour], ...]
    views: dict[str, tuple[float, float, float]]
    labels: tuple[tuple[str, tuple[float, float, float]], ...]
    axis: tuple[str, str]
    scale: float = 1.0
    tyre: bool = False

    @property
    def joint_index(self) -> dict[str, int]:
        return {name: k for k, (name, _) in enumerate(self.joints)}


#: The paper's drawSuspension, in its point names and axes (x lateral, y longitudinal, z up).
PAPER = Layout(
    links=(
        ("UCAinF", "UCAout", RED), ("UCAinR", "UCAout", RED),
        ("LCAinF", "LCAout", PURPLE), ("LCAinR", "LCAout", PURPLE),
        ("LCAout", "UprightL", GREEN), ("UprightL", "UprightU", GREEN),
        ("UprightL", "UprightS", GREEN), ("UprightU", "UprightS", GREEN),
        ("Rodin", "Rodout", BLACK),
        ("UCAout", "UprightU", ORANGE), ("Rodout", "UprightS", ORANGE),  # zero length once closed
    ),
    joints=(
        ("UCAinF", RED), ("UCAinR", RED), ("UCAout", RED),
        ("LCAinF", PURPLE), ("LCAinR", PURPLE), ("LCAout", PURPLE),
        ("UprightL", GREEN), ("UprightU", GREEN), ("UprightS", GREEN),
        ("Rodin", BLACK), ("Rodout", BLACK),
    ),
    views={"front": (0.0, -1.0, 0.0), "side": (1.0, 0.0, 0.0), "top": (0.0, -TOP_TILT, 1.0), "3D": (1.0, -1.4, 0.8)},
    labels=(("x lateral", (1.35, 0, 0)), ("y", (0, 1.2, 0)), ("z up", (0, 0, 1.2))),
    axis=("LCAout", "UCAout"),
)

#: A hardpoint design (ISO 8855: x forward, y left, z up; mm drawn at 1 scene unit per 150 mm).
HARDPOINTS = Layout(
    links=(
        ("uca_front", "uca_outer", RED), ("uca_rear", "uca_outer", RED),
        ("lca_front", "lca_outer", PURPLE), ("lca_rear", "lca_outer", PURPLE),
        ("lca_outer", "uca_outer", GREEN), ("lca_outer", "tie_outer", GREEN), ("uca_outer", "tie_outer", GREEN),
        ("lca_outer", "wheel_center", GREEN), ("uca_outer", "wheel_center", GREEN),
        ("tie_inner", "tie_outer", BLACK),
        ("wheel_center", "spindle_point", GREY),
    ),
    joints=(
        ("uca_front", RED), ("uca_rear", RED), ("uca_outer", RED),
        ("lca_front", PURPLE), ("lca_rear", PURPLE), ("lca_outer", PURPLE),
        ("tie_inner", BLACK), ("tie_outer", BLACK), ("wheel_center", GREY),
    ),
    views={"front": (1.0, 0.0, 0.0), "side": (0.0, 1.0, 0.0), "top": (-TOP_TILT, 0.0, 1.0), "3D": (1.3, 1.2, 0.8)},
    labels=(("x forward", (1.6, 0, 0)), ("y left", (0, 1.4, 0)), ("z up", (0, 0, 1.3))),
    axis=("lca_outer", "uca_outer"),
    scale=1.0 / 150.0,
    tyre=True,
)


def _segments(layout: Layout, points: Mapping[str, np.ndarray], tyre: tuple | None) -> np.ndarray:
    """Every drawn segment ``(n, 2, 3)`` in model units: links, then the tyre's."""
    segs = np.array([[points[a], points[b]] for a, b, _ in layout.links], dtype=float)
    if layout.tyre:
        segs = np.concatenate([segs, tyre_segments(*tyre)])
    return segs


def _colors(layout: Layout) -> np.ndarray:
    colours = np.array([(c, c) for *_, c in layout.links], dtype=np.float32)
    return np.concatenate([colours, tyre_colors()]) if layout.tyre else colours


def joint_colors(layout: Layout, broken: tuple = ()) -> np.ndarray:
    colors = np.array([c for _, c in layout.joints], dtype=np.float32)
    index = layout.joint_index
    for a, b, *_ in broken:
        colors[index[a]] = ORANGE
        colors[index[b]] = ORANGE
    return colors


def _lines(positions: np.ndarray, colour_pairs: np.ndarray, width: float, opacity: float = 1.0):
    geometry = three.LineSegmentsGeometry(positions=positions, colors=colour_pairs)
    mesh = three.LineSegments2(geometry, three.LineMaterial(linewidth=width, vertexColors="VertexColors",
                                                            transparent=opacity < 1.0, opacity=opacity))
    mesh.frustumCulled = False
    return geometry, mesh


#: A dot is two segments this short (scene units) from its point, in two directions no
#: preset view looks along: a wide line's round end caps draw a disc, whatever the view
#: (a segment seen end-on has no on-screen direction and is not drawn; the other one is).
DOT_REACH = 1e-3
_DOT_DIRS = DOT_REACH * np.array([[1.0, 2.0, 3.0], [3.0, -1.0, 2.0]]) / np.sqrt(14.0)


class Dots:
    """Points drawn as round dots ``px`` across: the links' ``LineSegments2`` shader (one
    program fewer to compile at page load than a ``Points`` object) and a move is one
    message (a ``BufferAttribute`` sends its version back to the kernel after each)."""

    def __init__(self, xyz: np.ndarray, rgb: np.ndarray, px: float):
        self.geometry, self.mesh = _lines(self._segments(xyz), self._pairs(rgb), px)

    @staticmethod
    def _segments(xyz) -> np.ndarray:
        p = np.asarray(xyz, np.float32)[:, None, None, :]
        return np.concatenate([np.broadcast_to(p, (len(p), 2, 1, 3)), p + _DOT_DIRS[None, :, None, :]],
                              axis=2).reshape(-1, 2, 3).astype(np.float32)

    @staticmethod
    def _pairs(rgb) -> np.ndarray:
        return np.repeat(np.asarray(rgb, np.float32), 4, axis=0).reshape(-1, 2, 3)

    @property
    def xyz(self) -> np.ndarray:
        """The dots' points (scene units), one row each."""
        return np.asarray(self.geometry.positions, np.float32)[::2, 0]

    @property
    def rgb(self) -> np.ndarray:
        """The dots' colours (0..1), one row each."""
        return np.asarray(self.geometry.colors, np.float32)[::2, 0]

    def move(self, xyz) -> None:
        self.geometry.positions = self._segments(xyz)

    def paint(self, rgb) -> None:
        self.geometry.colors = self._pairs(rgb)


class _Overlay:
    """Segments plus points in one colour, an optional drawing: its objects are made (and
    added to the scene) the first time it is shown, so a page that never shows it has no
    widget models for it; while hidden, new data stays in Python."""

    def __init__(self, n_segments: int, n_points: int, colour: Colour):
        self.colour = colour
        self.segments = np.zeros((n_segments, 2, 3))
        self.points = np.zeros((n_points, 3))
        self.lines = self.dots = None  # the segments' mesh and the points' Dots, once shown

    @property
    def visible(self) -> bool:
        return self.lines is not None and self.lines.visible

    def set(self, segments, points, center, scale) -> None:
        """New data (model units); sent to the front-end only while shown."""
        self.segments, self.points = np.asarray(segments, float), np.asarray(points, float)
        if self.visible:
            self._send(center, scale)

    def show(self, on: bool, center, scale, scene: three.Scene) -> None:
        if on and self.lines is None:
            self.geometry, self.lines = _lines(self._scene(center, scale), np.full(
                self.segments.shape, self.colour, np.float32), 3.0)
            self.dots = Dots((self.points - center) * scale, np.full(self.points.shape, self.colour), 12.0)
            scene.children = (*scene.children, self.lines, self.dots.mesh)
        elif on:
            self._send(center, scale)
        if self.lines is not None:
            self.lines.visible = self.dots.mesh.visible = bool(on)

    def _scene(self, center, scale) -> np.ndarray:
        return ((self.segments - center) * scale).astype(np.float32)

    def _send(self, center, scale) -> None:
        self.geometry.positions = self._scene(center, scale)
        self.dots.move((self.points - center) * scale)


class SuspensionScene:
    """The 3D view: one renderer, one scene, updated in place by :meth:`show`."""

    def __init__(self, points: Mapping[str, np.ndarray], layout: Layout = PAPER, width: int = 720,
                 height: int = 540, tyre: tuple | None = None, ground_z: float | None = None):
        """``tyre`` is ``(wheel centre, spin axis, loaded radius, contact patch)`` for layouts
        that draw one (model units); the floor is at ``ground_z``, else under the lowest joint."""
        self.layout = layout
        self.view_name = "3D"
        self._fit_frame(points, tyre, ground_z)
        self._points, self._tyre, self._broken = dict(points), tyre, ()
        self.links, self.link_mesh = _lines(self._scene(_segments(layout, points, tyre)), _colors(layout), 5.0)
        self.joints = Dots(self._joints(points), joint_colors(layout), JOINT_PX)
        self._ghost_model = _segments(layout, points, tyre)
        self.ghost = self.ghost_mesh = None  # made when first pinned
        self.overlays = {"axis": _Overlay(1, 1, AXIS_COLOUR), "ic": _Overlay(2, 2, IC_COLOUR),
                         "rc": _Overlay(1, 1, RC_COLOUR)}

        # the floor in vertex colours: the axes' shader program (each distinct program costs a slow
        # compile in a software renderer at page load: 5 programs were 4)
        self._floor_pos = three.BufferAttribute(array=self._floor())
        floor_rgb = np.tile(np.array(FLOOR_RGB, np.float32), (len(self._floor_pos.array), 1))
        floor = three.LineSegments(three.BufferGeometry(attributes={
            "position": self._floor_pos, "color": three.BufferAttribute(array=floor_rgb)}),
            three.LineBasicMaterial(vertexColors="VertexColors"))
        floor.frustumCulled = False
        self.axes = three.AxesHelper(1.0)
        self.labels = [self._label(text) for text, _ in layout.labels]
        self._place_helpers()

        self.camera = three.PerspectiveCamera(fov=FOV_DEG, aspect=width / height, near=0.05, far=400, up=(0, 0, 1))
        self.controls = three.OrbitControls(controlling=self.camera, target=(0.0, 0.0, 0.0))
        self.scene = three.Scene(
            children=[floor, self.link_mesh, self.joints.mesh, self.axes, *self.labels,
                      self.camera, three.AmbientLight(intensity=0.9), three.HemisphereLight(intensity=0.4)],
            background="#f7f7f7")
        self.renderer = three.Renderer(camera=self.camera, scene=self.scene, controls=[self.controls],
                                       width=width, height=height, antialias=True)
        self.renderer.add_class("dws-scene")
        self.view("3D")

    # ---- frame: centre, size, ground ------------------------------------------------
    def _fit_frame(self, points, tyre, ground_z) -> None:
        pts = np.array([points[n] for n, _ in self.layout.joints], dtype=float)
        self.center = pts.mean(axis=0)
        reach = np.linalg.norm(pts - self.center, axis=1).max()
        if tyre is not None:
            reach = max(reach, np.linalg.norm(tyre[0] - self.center) + tyre[2])
        self.radius = max(float(reach) * self.layout.scale, 0.5)  # scene units
        self.ground_z = float(pts[:, 2].min() if ground_z is None else ground_z)

    def _scene(self, model_xyz) -> np.ndarray:
        return ((np.asarray(model_xyz, float) - self.center) * self.layout.scale).astype(np.float32)

    def _joints(self, points) -> np.ndarray:
        return self._scene([points[n] for n, _ in self.layout.joints])

    def _floor(self) -> np.ndarray:
        z = (self.ground_z - self.center[2]) * self.layout.scale
        return floor_segments(1.6 * self.radius, z).reshape(-1, 3).astype(np.float32)

    def _place_helpers(self) -> None:
        origin = -self.center * self.layout.scale
        self.axes.position = tuple(float(c) for c in origin)
        for sprite, (_, d) in zip(self.labels, self.layout.labels):
            sprite.position = tuple(float(c) for c in origin + np.asarray(d))

    @staticmethod
    def _label(text: str) -> three.Sprite:
        sprite = three.Sprite(three.SpriteMaterial(
            map=three.TextTexture(string=text, color="#333333", size=48, squareTexture=False),
            transparent=True, depthTest=False))
        sprite.scale = (0.6, 0.15, 1.0)
        return sprite

    def fit(self, points: Mapping[str, np.ndarray], tyre: tuple | None = None, ground_z: float | None = None) -> None:
        """Re-centre the drawing, floor and camera on a new linkage (a new design)."""
        self._fit_frame(points, tyre, ground_z)
        self._floor_pos.array = self._floor()
        self._place_helpers()
        if self.ghost is not None:
            self.ghost.positions = self._scene(self._ghost_model)
        for ov in self.overlays.values():
            if ov.visible:
                ov.show(True, self.center, self.layout.scale, self.scene)
        self.show(points, self._broken, tyre)
        self.view(self.view_name)

    # ---- camera ---------------------------------------------------------------------
    def view(self, name: str) -> None:
        """Put the camera on one of the layout's views, the whole linkage in the picture."""
        self.view_name = name
        d = np.asarray(self.layout.views[name], float)
        distance = FIT_MARGIN * self.radius / np.sin(np.radians(FOV_DEG) / 2)
        position = distance * d / np.linalg.norm(d)
        with self.camera.hold_sync():
            self.camera.position = tuple(float(c) for c in position)
            self.camera.quaternion = look_at_quaternion(position, (0.0, 0.0, 0.0), (0.0, 0.0, 1.0))
        self.controls.target = (0.0, 0.0, 0.0)

    # ---- drawing --------------------------------------------------------------------
    def show(self, points: Mapping[str, np.ndarray], broken: tuple = (), tyre: tuple | None = None) -> None:
        """Move the linkage to ``points``; ``broken`` joints (pairs of names) turn orange."""
        self._points, self._tyre = dict(points), tyre
        self.links.positions = self._scene(_segments(self.layout, points, tyre))
        self.joints.move(self._joints(points))
        names = tuple((a, b) for a, b, *_ in broken)
        if names != self._broken:
            self.joints.paint(joint_colors(self.layout, broken))
            self._broken = names
        low, high = (points[n] for n in self.layout.axis)
        seg = steering_axis_segment(low, high, self.ground_z)
        self.overlays["axis"].set(seg[None], seg[:1], self.center, self.layout.scale)

    def show_overlay(self, name: str, on: bool) -> None:
        """Show or hide an overlay: ``"axis"`` (steering axis to the ground), ``"ic"``, ``"rc"``."""
        self.overlays[name].show(on, self.center, self.layout.scale, self.scene)

    def set_overlay(self, name: str, segments, points) -> None:
        """New data for the ``"ic"`` or ``"rc"`` overlay (model units)."""
        self.overlays[name].set(segments, points, self.center, self.layout.scale)

    def pin(self, on: bool) -> None:
        """Keep (or drop) the pose on screen now as a translucent ghost."""
        if on:
            self._ghost_model = _segments(self.layout, self._points, self._tyre)
            if self.ghost is None:
                self.ghost, self.ghost_mesh = _lines(self._scene(self._ghost_model), _colors(self.layout), 3.0,
                                                     GHOST_OPACITY)
                self.scene.children = (*self.scene.children, self.ghost_mesh)
            else:
                self.ghost.positions = self._scene(self._ghost_model)
        if self.ghost_mesh is not None:
            self.ghost_mesh.visible = bool(on)


__all__ = ["FLOOR_LINES", "HARDPOINTS", "PAPER", "Dots", "Layout", "SuspensionScene", "joint_colors",
           "look_at_quaternion"]
