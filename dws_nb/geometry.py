"""Rotations and homogeneous transforms of the seed paper (section 3.1-3.2).

Every function broadcasts over leading axes: an angle may be a scalar or an array
of any shape, and the result has that shape followed by ``(3, 3)`` or ``(4, 4)``.
One function serves one pose or a million.

Frame naming follows pytransform3d: ``A2B`` maps coordinates expressed in frame A
into frame B.  The paper's transforms (``ACUCA`` and friends) map a component's
local frame into the chassis frame, so in this notation they are ``local2chassis``.
"""

from __future__ import annotations

import math
from typing import Mapping

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "MAX_ELEMENTS",
    "MAX_MAGNITUDE",
    "MAX_NDIM",
    "MIN_MAGNITUDE",
    "as_finite",
    "broadcast_shape",
    "check_shape",
    "short_repr",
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


#: The largest magnitude of a number the public entries accept, in the entry's own unit
#: (mm for the corner, rad for angles, the paper's units for its lengths).  Table 2 spans
#: +/-5 units and +/-pi rad, a car's corner some hundreds of mm; beyond 1e6 a number is no
#: length or angle of a suspension, and the solvers' squares and products of inputs (up
#: to 1e12 here) stay far from float overflow (1.8e308).
MAX_MAGNITUDE = 1e6
#: The smallest non-zero magnitude accepted.  No length or angle is that small, and the
#: solvers multiply inputs into divisors: two inputs below it could leave a divisor under
#: 1e-300 whose quotient overflows (subnormal numbers, below 2.2e-308, would on their own).
MIN_MAGNITUDE = 1e-100
#: The most elements an input array, or the broadcast of several inputs, may have.  It is
#: checked on the shape before anything of that shape is allocated: a solve keeps some 50
#: floats per element (about 4 GB at this limit), so larger requests would exhaust memory.
MAX_ELEMENTS = 10_000_000
#: The most dimensions an input array, or a broadcast, may have.  The solvers add up to two
#: axes of their own ((..., 3) points, (..., 4, 4) transforms) and several numpy routines
#: stop at 32 dimensions.
MAX_NDIM = 16

_REAL_KINDS = "iuf"  # numpy dtype kinds of real numbers: signed, unsigned integers, floats


def short_repr(value: object, width: int = 80) -> str:
    """``repr(value)`` cut to ``width`` characters (arrays as lists), for error messages."""
    try:
        text = repr(value.tolist() if isinstance(value, np.ndarray) and value.size <= 100 else value)
    except Exception:  # a hostile __repr__ must not replace the message it is quoted in
        text = f"<{type(value).__name__}>"
    return text if len(text) <= width else text[:width - 3] + "..."


def _not_real(value: object) -> str | None:
    """Why ``value`` (not an ndarray) is no real number or sequence of them, or None."""
    if isinstance(value, (bool, np.bool_)):
        return f"must be a number, got a boolean {value!r}"
    if isinstance(value, (str, bytes, bytearray, np.str_, np.bytes_)):
        return f"must be a number or an array of numbers, got a string {short_repr(value)}"
    if isinstance(value, (complex, np.complexfloating)):
        return f"must be a real number or an array of real numbers, got a complex number {value!r}"
    return None


#: Why :data:`MAX_MAGNITUDE` bounds a number, quoted in the error.
MAGNITUDE_REASON = "dws_nb.geometry.MAX_MAGNITUDE: no length or angle of a suspension is larger"


def as_finite(value: ArrayLike, label: str, *, limit: float = MAX_MAGNITUDE, reason: str = MAGNITUDE_REASON,
              allow_nan: bool = False) -> Array:
    """The one door for numbers: ``value`` as a float array, or ``ValueError`` naming ``label``.

    Accepted: Python and numpy integers and floats, and (nested) sequences or arrays of
    them, each finite, zero or at least :data:`MIN_MAGNITUDE` in magnitude and at most
    ``limit`` in magnitude (default :data:`MAX_MAGNITUDE`; ``reason`` says why in the
    error), with at most :data:`MAX_ELEMENTS` elements and :data:`MAX_NDIM` dimensions.
    Refused: booleans (``True`` is not a length or an angle), strings and bytes (no silent
    parsing), complex numbers (no silently dropped imaginary part), dates, other objects.
    With ``allow_nan`` a NaN passes (it means "no value", e.g. a failed solve's unknowns).

    Returns
    -------
    Array
        ``float64``, the shape of ``value`` (0-d for a number); a float64 array passed in
        is returned as is, not copied.
    """
    if type(value) is float or type(value) is int:  # the common case, kept fast
        if -limit <= value <= limit and not 0 < abs(value) < MIN_MAGNITUDE:
            return np.asarray(float(value))
    else:
        why = _not_real(value)
        if why is not None:
            raise ValueError(f"{label} {why}")
    if isinstance(value, np.ndarray):
        a = value
    else:
        try:
            a = np.asarray(value)
        except Exception:  # ragged or too deep nesting, a hostile __array__ ...
            raise ValueError(f"{label} must be a number or an array of numbers, got {short_repr(value)}") from None
    kind = a.dtype.kind
    if kind == "b":
        raise ValueError(f"{label} must be a number, got a boolean array {short_repr(a)}")
    if kind not in _REAL_KINDS + "O":
        raise ValueError(f"{label} must be a real number or an array of real numbers, got an array of {a.dtype} "
                         f"{short_repr(a)}")
    check_shape(a.shape, label)
    if kind == "O":  # Python objects: integers beyond int64, or anything else
        items = list(a.flat)
        for v in items:
            why = _not_real(v)
            if why is None and not isinstance(v, (int, float, np.integer, np.floating)):
                why = f"must be a number or an array of numbers, got {short_repr(v)}"
            if why is not None:
                raise ValueError(f"{label} {why}")
        try:
            a = np.array([float(v) for v in items], dtype=np.float64).reshape(a.shape)
        except OverflowError:
            raise ValueError(f"{label} must be within +/-{limit:g} ({reason}), got an integer too large for a float"
                             ) from None
    if kind == "f" and a.dtype.itemsize < 8:
        a = a.astype(np.float64)  # exact; compared in its own type the limit would overflow float16
    if kind in "fO" and not np.isfinite(a).all():
        if not allow_nan or np.isinf(a).any():
            raise ValueError(f"{label} must be finite, got {short_repr(value)}")
    too_big = (a > limit) | (a < -limit)  # no abs(): abs of the most negative integer overflows
    if too_big.any():
        raise ValueError(f"{label} must be within +/-{limit:g} ({reason}), got {a[too_big].flat[0]:.6g}")
    if kind in "fO":
        tiny = (a != 0.0) & (np.abs(a) < MIN_MAGNITUDE)
        if tiny.any():
            raise ValueError(f"{label} must be 0 or at least {MIN_MAGNITUDE:g} in magnitude (dws_nb.geometry."
                             f"MIN_MAGNITUDE: no length or angle is smaller), got {float(a[tiny].flat[0])!r}")
    return a if a.dtype == np.float64 else a.astype(np.float64)


def check_shape(shape: tuple, label: str) -> tuple:
    """``shape`` itself, or ``ValueError`` naming ``label`` when it exceeds :data:`MAX_NDIM`
    dimensions or :data:`MAX_ELEMENTS` elements (checked before anything is allocated)."""
    if len(shape) > MAX_NDIM:
        raise ValueError(f"{label} has {len(shape)} dimensions; at most {MAX_NDIM} are accepted "
                         "(dws_nb.geometry.MAX_NDIM)")
    size = math.prod(shape)
    if size > MAX_ELEMENTS:
        raise ValueError(f"{label} has shape {shape}, {size} elements; at most {MAX_ELEMENTS} are accepted "
                         "(dws_nb.geometry.MAX_ELEMENTS: a solve keeps some 50 floats per element)")
    return shape


def broadcast_shape(shapes: Mapping[str, tuple]) -> tuple:
    """The shape inputs of the given shapes (name -> shape) broadcast to, checked by
    :func:`check_shape` before anything is allocated; ``ValueError`` naming them if they do
    not broadcast or the result is too large."""
    try:
        shape = np.broadcast_shapes(*shapes.values())
    except ValueError:
        raise ValueError(f"{_names(shapes)} do not broadcast") from None
    return check_shape(shape, f"the broadcast of {_names(shapes)}") if shape else shape


def _names(shapes: Mapping[str, tuple]) -> str:
    items = [f"{n} {s}" for n, s in shapes.items()]
    return items[0] if len(items) == 1 else ", ".join(items[:-1]) + " and " + items[-1]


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
