"""Pure geometry of the 3D view (numpy only): camera orientation, floor, tyre, steering axis.

Everything is in the caller's model units and frame (z up) unless it says "scene".
"""

from __future__ import annotations

import numpy as np

#: Lines of the floor grid in each direction (a fixed count: the floor's buffer never
#: changes size when the camera is re-fitted).
FLOOR_LINES = 21
#: Segments of each circle of the tyre, cross lines over its tread.
TYRE_CIRCLE_SEGMENTS = 36
TYRE_CROSS_LINES = 12
#: Tyre section width and rim radius as fractions of the loaded radius (a typical
#: passenger / FS tyre: 205/55 R16 is 0.66 and 0.64, a 10" FS tyre about 0.8 and 0.55).
TYRE_WIDTH_FRACTION = 0.72
RIM_RADIUS_FRACTION = 0.6
#: Contact patch length as a fraction of the loaded radius (about 150 mm on a 300 mm tyre).
PATCH_LENGTH_FRACTION = 0.5
#: How far past the upper joint the steering axis line is drawn, as a fraction of L -> U.
AXIS_OVERSHOOT = 0.35
#: Below this |z| of the unit axis direction the steering axis does not reach the ground.
FLAT_AXIS_SINE = 1e-9
TREAD = (0.15, 0.15, 0.15)
RIM = (0.6, 0.6, 0.6)
PATCH = (0.0, 0.35, 0.75)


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


def floor_segments(half_size: float, z: float) -> np.ndarray:
    """The floor grid ``(2 * FLOOR_LINES, 2, 3)``: lines along x and y in the plane ``z``,
    over the square ``[-half_size, half_size]^2`` (scene units, centred under the camera target)."""
    t = np.linspace(-half_size, half_size, FLOOR_LINES)
    along_x = np.stack([np.stack([np.full_like(t, -half_size), t], 1), np.stack([np.full_like(t, half_size), t], 1)], 1)
    along_y = along_x[..., ::-1]
    xy = np.concatenate([along_x, along_y])
    return np.concatenate([xy, np.full(xy.shape[:2] + (1,), z)], axis=2)


def circle(center, axis, radius: float, n: int = TYRE_CIRCLE_SEGMENTS) -> np.ndarray:
    """``n + 1`` points ``(n + 1, 3)`` around the circle of ``radius`` about ``center`` normal to ``axis``
    (first point repeated last)."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    helper = np.array([0.0, 0.0, 1.0]) if abs(a[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    u = np.cross(a, helper)
    u /= np.linalg.norm(u)
    v = np.cross(a, u)
    t = np.linspace(0.0, 2 * np.pi, n + 1)
    return np.asarray(center, float) + radius * (np.cos(t)[:, None] * u + np.sin(t)[:, None] * v)


def _ring(points: np.ndarray) -> np.ndarray:
    return np.stack([points[:-1], points[1:]], axis=1)


def tyre_segments(center, axis, radius: float, contact) -> np.ndarray:
    """The tyre as segments ``(n, 2, 3)``: two tread circles, two rim circles, cross lines
    over the tread, and the contact patch as a rectangle on the ground at ``contact``."""
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    half = 0.5 * TYRE_WIDTH_FRACTION * radius
    c = np.asarray(center, float)
    tread = [circle(c + s * half * a, a, radius) for s in (-1.0, 1.0)]
    rims = [circle(c + s * half * a, a, RIM_RADIUS_FRACTION * radius) for s in (-1.0, 1.0)]
    k = np.linspace(0, TYRE_CIRCLE_SEGMENTS, TYRE_CROSS_LINES, endpoint=False).astype(int)
    cross = np.stack([tread[0][k], tread[1][k]], axis=1)
    lateral = np.array([a[0], a[1], 0.0])
    lateral = lateral / np.linalg.norm(lateral) if np.linalg.norm(lateral) > FLAT_AXIS_SINE else np.array([0, 1.0, 0])
    heading = np.cross(lateral, [0.0, 0.0, 1.0])
    p, hl, hw = np.asarray(contact, float), 0.5 * PATCH_LENGTH_FRACTION * radius, half
    corners = [p + sl * hl * heading + sw * hw * lateral for sl, sw in ((1, 1), (1, -1), (-1, -1), (-1, 1), (1, 1))]
    return np.concatenate([*map(_ring, tread), *map(_ring, rims), cross, _ring(np.array(corners))])


def tyre_colors() -> np.ndarray:
    """Colour pairs ``(n, 2, 3)`` matching :func:`tyre_segments`."""
    n = TYRE_CIRCLE_SEGMENTS
    rows = [TREAD] * (2 * n) + [RIM] * (2 * n) + [TREAD] * TYRE_CROSS_LINES + [PATCH] * 4
    return np.repeat(np.array(rows, dtype=np.float32)[:, None, :], 2, axis=1)


def steering_axis_segment(lower, upper, ground_z: float) -> np.ndarray:
    """The steering axis ``(2, 3)``: from where the line ``lower -> upper`` meets the ground
    ``z = ground_z`` to a little past ``upper``; from ``lower`` when it never meets it."""
    lo, up = np.asarray(lower, float), np.asarray(upper, float)
    k = up - lo
    norm = np.linalg.norm(k)
    start = lo if norm == 0.0 or abs(k[2]) <= FLAT_AXIS_SINE * norm else lo + (ground_z - lo[2]) / k[2] * k
    return np.array([start, up + AXIS_OVERSHOOT * k])
