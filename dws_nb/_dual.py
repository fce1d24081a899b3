"""Forward-mode dual numbers for the closed-form kernels: exact first derivatives.

A :class:`Dual` carries a value ``v`` (a float or an array of shape ``S``) and its
tangents ``d``, an array ``(n,) + S`` (or ``(n,) + (1,) * len(S)`` for a quantity that does
not vary over the poses): the derivatives of ``v`` along ``n`` directions at once.  The
arithmetic operators and the functions of :data:`DUAL` (an ``ops`` namespace like those
of :mod:`dws_nb._ops`) propagate tangents by the chain rule, so a kernel written once
over ``ops`` (``_kinematics``, ``_values``, the paper's ``_forward``) yields its
derivatives exactly, with no step and no noise.  A kernel that already computes a
velocity analytically yields, this way, that velocity's derivatives too: the mixed
second derivatives a gain (d/d travel) needs.

Comparisons compare values (the branch taken is that of the value); where a branch
picks a constant the tangent is zero; ``maximum``/``minimum`` follow the larger/smaller
value.  ``float()`` of a Dual is refused (it would drop the tangents silently).
"""

from __future__ import annotations

import numpy as np

from . import _ops

__all__ = ["Dual", "DUAL", "value", "tangent", "seed"]


def value(x):
    """The value of ``x`` (``x`` itself when it is not a Dual)."""
    return x.v if type(x) is Dual else x


def tangent(x):
    """The tangents of ``x`` (0.0 when it is not a Dual: it does not vary)."""
    return x.d if type(x) is Dual else 0.0


class Dual:
    """A value with its tangents along ``n`` directions (see the module docstring)."""

    __slots__ = ("v", "d")
    __array_ufunc__ = None  # numpy scalars and arrays on the left defer to our reflected ops

    def __init__(self, v, d):
        self.v = v
        self.d = d

    def __repr__(self) -> str:
        return f"Dual({self.v!r}, d{np.shape(self.d)})"

    def __float__(self):
        raise TypeError("float() of a Dual would drop its derivatives")

    def __add__(self, b):
        if type(b) is Dual:
            return Dual(self.v + b.v, self.d + b.d)
        return Dual(self.v + b, self.d)

    __radd__ = __add__

    def __sub__(self, b):
        if type(b) is Dual:
            return Dual(self.v - b.v, self.d - b.d)
        return Dual(self.v - b, self.d)

    def __rsub__(self, b):
        return Dual(b - self.v, -self.d)

    def __mul__(self, b):
        if type(b) is Dual:
            t = self.d * b.v
            u = b.d * self.v
            if t.shape == u.shape:  # the common case: add in place, one temporary less
                t += u
                return Dual(self.v * b.v, t)
            return Dual(self.v * b.v, t + u)
        return Dual(self.v * b, self.d * b)

    __rmul__ = __mul__

    def __truediv__(self, b):
        if type(b) is Dual:
            q = self.v / b.v
            return Dual(q, (self.d - b.d * q) / b.v)
        return Dual(self.v / b, self.d / b)

    def __rtruediv__(self, b):
        q = b / self.v
        return Dual(q, self.d * (-q / self.v))

    def __neg__(self):
        return Dual(-self.v, -self.d)

    def __abs__(self):
        return Dual(abs(self.v), self.d * np.sign(self.v))

    def __lt__(self, b):
        return self.v < value(b)

    def __le__(self, b):
        return self.v <= value(b)

    def __gt__(self, b):
        return self.v > value(b)

    def __ge__(self, b):
        return self.v >= value(b)


class _DualOps:
    """``ops`` over Duals (and plain numbers/arrays mixed in), elementwise as numpy."""

    is_array = True

    @staticmethod
    def sqrt(x):
        if type(x) is not Dual:
            return np.sqrt(x)
        s = np.sqrt(x.v)
        return Dual(s, x.d * (0.5 / s))

    @staticmethod
    def sin(x):
        if type(x) is not Dual:
            return np.sin(x)
        return Dual(np.sin(x.v), x.d * np.cos(x.v))

    @staticmethod
    def cos(x):
        if type(x) is not Dual:
            return np.cos(x)
        return Dual(np.cos(x.v), x.d * -np.sin(x.v))

    @classmethod
    def cos_sin(cls, x) -> tuple:
        return cls.cos(x), cls.sin(x)

    @staticmethod
    def atan2(y, x):
        if type(y) is not Dual and type(x) is not Dual:
            return np.arctan2(y, x)
        yv, xv = value(y), value(x)
        r2 = xv * xv + yv * yv
        return Dual(np.arctan2(yv, xv), (tangent(y) * xv - tangent(x) * yv) / r2)

    @staticmethod
    def hypot(a, b):
        if type(a) is not Dual and type(b) is not Dual:
            return np.hypot(a, b)
        av, bv = value(a), value(b)
        h = np.hypot(av, bv)
        return Dual(h, (tangent(a) * av + tangent(b) * bv) / h)

    @staticmethod
    def where(cond, a, b):
        if type(a) is not Dual and type(b) is not Dual:
            return np.where(cond, a, b)
        da, db = tangent(a), tangent(b)
        return Dual(np.where(cond, value(a), value(b)), np.where(cond, da, db))

    @classmethod
    def maximum(cls, a, b):
        return cls.where(value(a) >= value(b), a, b)

    @classmethod
    def minimum(cls, a, b):
        return cls.where(value(a) <= value(b), a, b)

    @classmethod
    def div(cls, a, b, default):
        """``a / b``, or ``default`` where the value of ``b`` is 0."""
        zero = value(b) == 0.0
        safe = cls.where(zero, 1.0, b)
        return cls.where(zero, default, a / safe)

    # conditions are plain boolean arrays (comparisons compare values): numpy's own
    not_ = staticmethod(_ops.ARRAY.not_)
    and_ = staticmethod(_ops.ARRAY.and_)
    or_ = staticmethod(_ops.ARRAY.or_)


DUAL = _DualOps()


def seed(values, n: int, first: int, ndim: int) -> tuple[Dual, ...]:
    """The Duals of independent variables ``values`` (floats, or arrays of ``ndim``
    dimensions), directions ``first``, ``first + 1``, ... of ``n``; their tangents are
    shaped ``(n,) + (1,) * ndim`` so they broadcast over poses of ``ndim`` dimensions."""
    out = []
    for j, v in enumerate(values):
        d = np.zeros((n,) + (1,) * ndim)
        d[first + j] = 1.0
        out.append(Dual(np.asarray(v, dtype=np.float64) if np.ndim(v) else float(v), d))
    return tuple(out)
