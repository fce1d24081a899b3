"""Rotations and homogeneous transforms of the seed paper (section 3.1-3.2).

Every function broadcasts over leading axes: an angle may be a scalar or an array
of any shape, and the result has that shape followed by ``(3, 3)`` or ``(4, 4)``.
One function serves one pose or a million.

Frame naming follows pytransform3d: ``A2B`` maps coordinates expressed in frame A
into frame B.  The paper's transforms (``ACUCA`` and friends) map a component's
local frame into the chassis frame, so in this notation they are ``local2chassis``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "as_finite",
    "as_vectors",
    "rotX",
    "rotY",
    "rotZ",
    "rot3D",
    "rot3DZXY",
    "homogeneous",
    "invert_transform",
    "transform_points",
    "unit",
]

Array = NDArray[np.float64]


def as_vectors(points: ArrayLike, name: str = "points") -> Array:
    """Return ``points`` as a float array of shape ``(..., 3)``, or raise ``ValueError``."""
    p = np.asarray(points, dtype=np.float64)
    if p.ndim == 0 or p.shape[-1] != 3:
        raise ValueError(f"{name} must have shape (..., 3), got {p.shape}")
    return p


def as_finite(value: ArrayLike, label: str) -> Array:
    """``value`` as a float array of finite numbers, or ``ValueError`` naming ``label``.

    Booleans are refused: ``True`` is not a length or an angle.
    """
    if isinstance(value, (bool, np.bool_)) or (isinstance(value, np.ndarray) and value.dtype == bool):
        raise ValueError(f"{label} must be a number, got a boolean {value!r}")
    try:
        a = np.asarray(value, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(f"{label} must be a number or an array of numbers, got {value!r}") from None
    if not np.all(np.isfinite(a)):
        raise ValueError(f"{label} must be finite, got {value!r}")
    return a


def _axis_rotation(angle: ArrayLike, i: int, j: int, sign: float) -> Array:
    a = np.asarray(angle, dtype=np.float64)
    c, s = np.cos(a), np.sin(a)
    R = np.zeros(a.shape + (3, 3))
    k = 3 - i - j
    R[..., k, k] = 1.0
    R[..., i, i] = c
    R[..., j, j] = c
    R[..., i, j] = -sign * s
    R[..., j, i] = sign * s
    return R


def rotX(alpha: ArrayLike) -> Array:
    """Rotation about x by ``alpha`` (rad), as printed in the paper: ``(..., 3, 3)``."""
    return _axis_rotation(alpha, 1, 2, 1.0)


def rotY(beta: ArrayLike) -> Array:
    """Rotation about y by ``beta`` (rad): ``[[c, 0, s], [0, 1, 0], [-s, 0, c]]``."""
    return _axis_rotation(beta, 0, 2, -1.0)


def rotZ(gamma: ArrayLike) -> Array:
    """Rotation about z by ``gamma`` (rad), as printed in the paper: ``(..., 3, 3)``."""
    return _axis_rotation(gamma, 0, 1, 1.0)


def rot3D(alpha: ArrayLike, beta: ArrayLike, gamma: ArrayLike) -> Array:
    """The paper's ZYX composite ``rotZ(gamma) . rotY(beta) . rotX(alpha)``."""
    return rotZ(gamma) @ rotY(beta) @ rotX(alpha)


def rot3DZXY(alpha: ArrayLike, beta: ArrayLike, gamma: ArrayLike) -> Array:
    """The paper's ZXY composite ``rotZ(gamma) . rotX(alpha) . rotY(beta)``."""
    return rotZ(gamma) @ rotX(alpha) @ rotY(beta)


def homogeneous(rot: ArrayLike, trans: ArrayLike) -> Array:
    """Assemble ``[[rot, trans], [0 0 0 1]]`` from ``(..., 3, 3)`` and ``(..., 3)``."""
    R = np.asarray(rot, dtype=np.float64)
    if R.shape[-2:] != (3, 3):
        raise ValueError(f"rot must have shape (..., 3, 3), got {R.shape}")
    t = as_vectors(trans, "trans")
    shape = np.broadcast_shapes(R.shape[:-2], t.shape[:-1])
    A = np.zeros(shape + (4, 4))
    A[..., :3, :3] = R
    A[..., :3, 3] = t
    A[..., 3, 3] = 1.0
    return A


def invert_transform(A2B: ArrayLike) -> Array:
    """Inverse of rigid transforms ``(..., 4, 4)``: ``[[R^T, -R^T t], [0, 1]]``."""
    A = np.asarray(A2B, dtype=np.float64)
    if A.shape[-2:] != (4, 4):
        raise ValueError(f"A2B must have shape (..., 4, 4), got {A.shape}")
    Rt = np.swapaxes(A[..., :3, :3], -1, -2)
    return homogeneous(Rt, -(Rt @ A[..., :3, 3, np.newaxis])[..., 0])


def transform_points(A2B: ArrayLike, points_in_A: ArrayLike) -> Array:
    """Map points ``(..., 3)`` from frame A into frame B with ``A2B`` ``(..., 4, 4)``.

    Equivalent to the paper's ``Most[A . {x, y, z, 1}]``.
    """
    A = np.asarray(A2B, dtype=np.float64)
    if A.shape[-2:] != (4, 4):
        raise ValueError(f"A2B must have shape (..., 4, 4), got {A.shape}")
    p = as_vectors(points_in_A, "points_in_A")
    return (A[..., :3, :3] @ p[..., np.newaxis])[..., 0] + A[..., :3, 3]


def unit(v: ArrayLike, tiny: float = 1e-300) -> Array:
    """Normalise vectors ``(..., 3)``; a zero vector stays zero (no division by zero)."""
    v = as_vectors(v, "v")
    n = np.linalg.norm(v, axis=-1, keepdims=True)
    return v / np.maximum(n, tiny)
