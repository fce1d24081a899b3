"""The pythreejs scene of the paper's ``drawSuspension``, built once and updated in place.

Colour code (paper, section 5.2): red upper arm, purple lower arm, green upright, black
tie rod; joints as dots.  Where a loop cannot close, the open joint is bridged by an
orange segment and its two ends turn orange (the paper's Figure 3c,d, made explicit).

Every link is one segment of a single ``LineSegments2`` and every joint one vertex of a
single ``Points`` object, so a pose update is one or two widget messages (BROWSER.md).
Axes are the paper's (x lateral, y longitudinal, z up); the camera's up is +z.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Mapping

import numpy as np
import pythreejs as three

RED = (1.0, 0.0, 0.0)
PURPLE = (0.5, 0.0, 0.5)
GREEN = (0.0, 0.7, 0.0)
BLACK = (0.0, 0.0, 0.0)
ORANGE = (1.0, 0.55, 0.0)

GREY = (0.35, 0.35, 0.35)
LIGHT = (0.6, 0.6, 0.6)
Colour = tuple[float, float, float]


@dataclass(frozen=True)
class Layout:
    """What a scene draws: links ``(from, to, colour)`` and joints ``(name, colour)`` by
    point name, the camera directions of the view buttons, the axis labels, and the
    factor from the model's length unit to scene units."""

    links: tuple[tuple[str, str, Colour], ...]
    joints: tuple[tuple[str, Colour], ...]
    views: dict[str, tuple[float, float, float]]
    labels: tuple[tuple[str, tuple[float, float, float]], ...]
    scale: float = 1.0
    wheel_segments: int = 0  # > 0: draw a wheel circle from "wheel_center", the spin axis and its radius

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
    views={"front": (0.0, -1.0, 0.0), "side": (1.0, 0.0, 0.0), "top": (0.0, 0.0, 1.0), "3D": (1.0, -1.4, 0.8)},
    labels=(("x lateral", (1.35, 0, 0)), ("y", (0, 1.2, 0)), ("z up", (0, 0, 1.2))),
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
    views={"front": (1.0, 0.0, 0.0), "side": (0.0, 1.0, 0.0), "top": (0.0, 0.0, 1.0), "3D": (1.3, 1.2, 0.8)},
    labels=(("x forward", (1.6, 0, 0)), ("y left", (0, 1.4, 0)), ("z up", (0, 0, 1.3))),
    scale=1.0 / 150.0,
    wheel_segments=36,
)


def look_at_quaternion(position, target, up=(0.0, 0.0, 1.0)) -> tuple[float, float, float, float]:
    """three.js quaternion ``(x, y, z, w)`` of a camera at ``position`` looking at ``target``.

    A three.js camera looks down its local -z with local +y up.
    """
    z = np.asarray(position, float) - np.asarray(target, float)
    z /= np.linalg.norm(z)
    x = np.cross(up, z)
    if np.linalg.norm(x) < 1e-9:  # looking straight along up: pick any x
        x = np.array([1.0, 0.0, 0.0])
    x /= np.linalg.norm(x)
    y = np.cross(z, x)
    R = np.column_stack([x, y, z])
    w = np.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2.0
    if w > 1e-6:
        q = ((R[2, 1] - R[1, 2]) / (4 * w), (R[0, 2] - R[2, 0]) / (4 * w), (R[1, 0] - R[0, 1]) / (4 * w), w)
    else:  # 180 degree rotation
        k = int(np.argmax(np.diag(R)))
        i, j = (k + 1) % 3, (k + 2) % 3
        s = np.sqrt(max(0.0, 1.0 + R[k, k] - R[i, i] - R[j, j])) * 2.0
        v = np.zeros(3)
        v[k] = s / 4.0
        v[i] = (R[i, k] + R[k, i]) / s
        v[j] = (R[j, k] + R[k, j]) / s
        q = (*v, (R[j, i] - R[i, j]) / s)
    return tuple(float(c) for c in q)


def wheel_circle(center, axis, radius: float, n: int) -> np.ndarray:
    """``n`` segments ``(n, 2, 3)`` of the circle of ``radius`` about ``center`` normal to ``axis``."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(a, helper)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    t = np.linspace(0.0, 2 * np.pi, n + 1)
    ring = np.asarray(center, float) + radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)
    return np.stack([ring[:-1], ring[1:]], axis=1)


def link_positions(layout: Layout, points: Mapping[str, np.ndarray], center: np.ndarray,
                   wheel: tuple | None = None) -> np.ndarray:
    """Segment end points ``(n, 2, 3)`` (float32, scene units), shifted by ``-center``."""
    segs = np.array([[points[a], points[b]] for a, b, _ in layout.links], dtype=float)
    if layout.wheel_segments:
        segs = np.concatenate([segs, wheel_circle(*wheel, layout.wheel_segments)]) if wheel is not None else \
            np.concatenate([segs, np.repeat(segs[-1:], layout.wheel_segments, axis=0)])
    return ((segs - center) * layout.scale).astype(np.float32)


def link_colors(layout: Layout) -> np.ndarray:
    colours = [(c, c) for *_, c in layout.links] + [(LIGHT, LIGHT)] * layout.wheel_segments
    return np.array(colours, dtype=np.float32)


def joint_positions(layout: Layout, points: Mapping[str, np.ndarray], center: np.ndarray) -> np.ndarray:
    return ((np.array([points[n] for n, _ in layout.joints], dtype=float) - center) * layout.scale).astype(np.float32)


def joint_colors(layout: Layout, broken: tuple = ()) -> np.ndarray:
    colors = np.array([c for _, c in layout.joints], dtype=np.float32)
    index = layout.joint_index
    for a, b, *_ in broken:
        colors[index[a]] = ORANGE
        colors[index[b]] = ORANGE
    return colors


class SuspensionScene:
    """The 3D view: one renderer, one scene, updated in place by :meth:`show`."""

    def __init__(self, points: Mapping[str, np.ndarray], layout: Layout = PAPER, width: int = 640,
                 height: int = 480, wheel: tuple | None = None, ground_z: float | None = None):
        """``wheel`` is ``(centre, spin axis, radius)`` for layouts that draw one; the ground
        grid is at ``ground_z`` (model units), else under the lowest joint."""
        self.layout = layout
        # Centre the drawing on the starting pose so the default camera target (the
        # origin) is the linkage: camera calls made from Python are lost in Voila.
        self.center = np.mean([points[n] for n, _ in layout.joints], axis=0)
        self.links = three.LineSegmentsGeometry(positions=link_positions(layout, points, self.center, wheel),
                                                colors=link_colors(layout))
        self.link_mesh = three.LineSegments2(self.links, three.LineMaterial(linewidth=5, vertexColors="VertexColors"))
        self.link_mesh.frustumCulled = False
        self._joint_pos = three.BufferAttribute(array=joint_positions(layout, points, self.center))
        self._joint_col = three.BufferAttribute(array=joint_colors(layout))
        self._broken: tuple = ()
        self.joints = three.Points(
            three.BufferGeometry(attributes={"position": self._joint_pos, "color": self._joint_col}),
            three.PointsMaterial(size=14, sizeAttenuation=False, vertexColors="VertexColors"))
        self.joints.frustumCulled = False

        origin = -self.center * layout.scale
        if ground_z is None:
            ground_z = min(float(points[n][2]) for n, _ in layout.joints)
        grid = three.GridHelper(8, 16, "#9a9a9a", "#d0d0d0")
        grid.rotation = (np.pi / 2, 0.0, 0.0, "XYZ")  # three.js grids lie in XZ; ours in XY
        grid.position = (0.0, 0.0, float((ground_z - self.center[2]) * layout.scale))
        axes = three.AxesHelper(1.0)
        axes.position = tuple(float(c) for c in origin)
        labels = [self._label(text, tuple(origin + np.asarray(d))) for text, d in layout.labels]

        self.camera = three.PerspectiveCamera(fov=40, aspect=width / height, near=0.05, far=200, up=(0, 0, 1))
        self.controls = three.OrbitControls(controlling=self.camera, target=(0.0, 0.0, 0.0))
        self.scene = three.Scene(
            children=[self.link_mesh, self.joints, grid, axes, *labels, self.camera,
                      three.AmbientLight(intensity=0.9), three.HemisphereLight(intensity=0.4)],
            background="#f7f7f7")
        self.renderer = three.Renderer(camera=self.camera, scene=self.scene, controls=[self.controls],
                                       width=width, height=height, antialias=True)
        self.renderer.add_class("dws-scene")
        self.view("3D")

    @staticmethod
    def _label(text: str, position) -> three.Sprite:
        sprite = three.Sprite(three.SpriteMaterial(
            map=three.TextTexture(string=text, color="#333333", size=48, squareTexture=False),
            transparent=True, depthTest=False))
        sprite.scale = (0.6, 0.15, 1.0)
        sprite.position = tuple(float(c) for c in position)
        return sprite

    def view(self, name: str, distance: float = 7.0) -> None:
        """Put the camera on one of the layout's views, looking at the linkage."""
        d = np.asarray(self.layout.views[name], float)
        position = distance * d / np.linalg.norm(d)
        up = (0.0, 1.0, 0.0) if name == "top" else (0.0, 0.0, 1.0)
        with self.camera.hold_sync():
            self.camera.position = tuple(float(c) for c in position)
            self.camera.quaternion = look_at_quaternion(position, (0.0, 0.0, 0.0), up)
        self.controls.target = (0.0, 0.0, 0.0)

    def show(self, points: Mapping[str, np.ndarray], broken: tuple = (), wheel: tuple | None = None) -> None:
        """Move the linkage to ``points``; ``broken`` joints (pairs of names) turn orange."""
        self.links.positions = link_positions(self.layout, points, self.center, wheel)
        self._joint_pos.array = joint_positions(self.layout, points, self.center)
        names = tuple((a, b) for a, b, *_ in broken)
        if names != self._broken:
            self._joint_col.array = joint_colors(self.layout, broken)
            self._broken = names
