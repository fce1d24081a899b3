"""Two numeric namespaces for the exact solvers' kernels, and 3-vectors as component tuples.

The kernels are written once, in terms of Python operators and the functions of an
``ops`` namespace.  :data:`SCALAR` runs them on Python floats through :mod:`math` (one
pose in tens of microseconds, with none of numpy's per-call overhead); :data:`ARRAY`
runs the same code on numpy arrays of any shape (a million poses per call).  A 3-vector
is a tuple ``(x, y, z)`` of floats or of equally shaped arrays, so every operation is
an elementwise ufunc over contiguous arrays.
"""

from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

Vec = tuple[Any, Any, Any]


class _Scalar:
    """``ops`` on Python floats and bools."""

    sqrt = staticmethod(math.sqrt)
    sin = staticmethod(math.sin)
    cos = staticmethod(math.cos)
    atan2 = staticmethod(math.atan2)
    hypot = staticmethod(math.hypot)
    floor = staticmethod(math.floor)
    acos = staticmethod(math.acos)
    copysign = staticmethod(math.copysign)
    any = staticmethod(bool)
    amax = staticmethod(max)  # of several values: as maximum(maximum(a, b), c) ..., NaN kept where first
    is_array = False

    @staticmethod
    def clip1(x):
        """``x`` clipped to ``[-1, 1]``."""
        return -1.0 if x < -1.0 else 1.0 if x > 1.0 else x

    @staticmethod
    def cos_sin(x) -> tuple:
        """``(cos x, sin x)``."""
        return math.cos(x), math.sin(x)

    @staticmethod
    def where(cond, a, b):
        return a if cond else b

    @staticmethod
    def select(cond, a: tuple, b: tuple) -> tuple:
        """The tuple ``a`` where ``cond``, else ``b``."""
        return a if cond else b

    @staticmethod
    def maximum(a, b):
        return b if b > a else a  # as the builtin max(a, b), without its generic overhead

    @staticmethod
    def minimum(a, b):
        return b if b < a else a

    @staticmethod
    def and_(*conds):
        for c in conds:
            if not c:
                return False
        return True

    @staticmethod
    def or_(*conds):
        for c in conds:
            if c:
                return True
        return False

    @staticmethod
    def not_(cond):
        return not cond

    @staticmethod
    def div(a, b, default):
        """``a / b``, or ``default`` where ``b == 0``."""
        return a / b if b != 0.0 else default

    @staticmethod
    def argmin_valid(costs: Sequence, valids: Sequence):
        """Index of the least cost among the valid entries (0 if none is valid)."""
        best, best_cost = 0, math.inf
        for k, (c, v) in enumerate(zip(costs, valids)):
            if v and c < best_cost:
                best, best_cost = k, c
        return best

    @staticmethod
    def count(valids: Sequence):
        return sum(1 for v in valids if v)

    @staticmethod
    def stack(items: Sequence) -> np.ndarray:
        """Items (floats or bools) as an array ``(len(items), ...)``."""
        return np.array(items)

    @staticmethod
    def choose(index, options: Sequence):
        return options[index]

    @staticmethod
    def subset(mask):
        """No subsets of one value: None (see :meth:`_Array.subset`)."""
        return None

    @staticmethod
    def update(state: tuple, count, valid, new: tuple, sub) -> tuple[tuple, object]:
        """``new`` if ``valid`` and ``new[0] < state[0]``, else ``state``; and ``count + valid``."""
        return (new if valid and new[0] < state[0] else state), count + valid

    @staticmethod
    def expand(sub, values, fill=False):
        return values

    @staticmethod
    def pick(index, candidates: Sequence[tuple]) -> tuple:
        """The tuple ``candidates[index]``."""
        return candidates[index]


class _Array:
    """``ops`` on numpy arrays (all of one broadcast shape)."""

    sqrt = staticmethod(np.sqrt)
    sin = staticmethod(np.sin)
    cos = staticmethod(np.cos)
    atan2 = staticmethod(np.arctan2)
    floor = staticmethod(np.floor)
    acos = staticmethod(np.arccos)
    copysign = staticmethod(np.copysign)
    maximum = staticmethod(np.maximum)
    minimum = staticmethod(np.minimum)
    where = staticmethod(np.where)
    not_ = staticmethod(np.logical_not)
    is_array = True

    @staticmethod
    def any(x) -> bool:
        """Whether any element holds (``ndarray.any``: a third of ``np.any``'s time on small
        arrays); a Python bool or number (from scalar parameters) as ``bool``."""
        return bool(x.any()) if isinstance(x, (np.ndarray, np.generic)) else bool(x)

    @staticmethod
    def hypot(x, y):
        """``sqrt(x**2 + y**2)``: a tenth of ``np.hypot``'s time; the kernels' values are far
        from overflow (and an underflowed square only rounds a tiny length to zero)."""
        return np.sqrt(x * x + y * y)

    @staticmethod
    def clip1(x):
        """``x`` clipped to ``[-1, 1]`` (``np.clip``'s values in a third of its time)."""
        return np.minimum(np.maximum(x, -1.0), 1.0)

    @staticmethod
    def cos_sin(x) -> tuple:
        """``(cos x, sin x)`` from one tangent of the half angle ``t``: ``cos x = (1 - t^2) / (1 + t^2)``,
        ``sin x = 2 t / (1 + t^2)``.  numpy's float64 ``sin`` and ``cos`` are scalar library calls
        (about 10 ns an element here) and its ``tan`` a vectorised one (2 ns): this is a third of the
        time of the two, within 2.3e-16 of them (measured for |x| up to 1e6; ``tests/test_ops.py``).
        A Python float (a parameter shared by every element) is taken as :data:`SCALAR` does."""
        if not isinstance(x, np.ndarray):
            return _Scalar.cos_sin(x)
        t = np.tan(x * 0.5)
        tt = t * t
        d = 1.0 + tt
        return (1.0 - tt) / d, (t + t) / d

    @staticmethod
    def amax(first, *more):
        """Elementwise maximum of several arrays."""
        for x in more:
            first = np.maximum(first, x)
        return first

    @staticmethod
    def select(cond, a: tuple, b: tuple) -> tuple:
        """Per element, the tuple ``a`` where ``cond``, else ``b``, component by component
        (``a`` or ``b`` as they are, without a copy, where ``cond`` is uniform: the common
        case in a sweep)."""
        if not isinstance(cond, np.ndarray):
            return a if cond else b
        if cond.all():
            return a
        if not cond.any():
            return b
        return tuple(np.where(cond, x, y) for x, y in zip(a, b))

    @staticmethod
    def and_(*conds):
        out = conds[0]
        for c in conds[1:]:
            out = out & c
        return out

    @staticmethod
    def or_(*conds):
        out = conds[0]
        for c in conds[1:]:
            out = out | c
        return out

    @staticmethod
    def div(a, b, default):
        """``a / b``, or ``default`` where ``b == 0``; ``a / b`` as it is where no divisor
        is 0 (the common case: the same values in a third of the time)."""
        zero = b == 0.0
        if isinstance(zero, np.ndarray) and not zero.any():
            return a / b
        return np.where(zero, default, a / np.where(zero, 1.0, b))

    @staticmethod
    def argmin_valid(costs: Sequence, valids: Sequence):
        best = np.where(valids[0], costs[0], np.inf)
        index = np.zeros(np.shape(best), dtype=np.int64)
        for k in range(1, len(costs)):
            better = valids[k] & (costs[k] < best)
            best = np.where(better, costs[k], best)
            index[better] = k
        return index

    @staticmethod
    def count(valids: Sequence):
        return np.sum(np.broadcast_arrays(*valids), axis=0)

    @staticmethod
    def stack(items: Sequence) -> np.ndarray:
        """Items (arrays, or scalars that broadcast) as an array ``(len(items), ...)``."""
        return np.array(np.broadcast_arrays(*items))

    @staticmethod
    def choose(index, options: Sequence):
        return np.choose(index, np.broadcast_arrays(*options))

    # Subsets: the rest of a computation run on the elements that can use it, when they are
    # few (a subset is ``(index, size)``: the elements' indices in the full arrays, their size).

    @staticmethod
    def subset(mask):
        """The subset where ``mask`` (a 1-D array, as in the solvers' blocks) holds, or None
        when it is not worth gathering: for more than ``SUBSET_FRACTION`` of the elements,
        or for a mask that is not 1-D."""
        if not isinstance(mask, np.ndarray) or mask.ndim != 1 or np.count_nonzero(mask) > SUBSET_FRACTION * mask.size:
            return None  # (counting is a tenth of the time of listing the indices)
        return np.flatnonzero(mask), mask.size

    @staticmethod
    def take(sub, values: Sequence) -> tuple:
        """``values`` at the subset's elements (those that broadcast, scalars and arrays of
        one element, as they are)."""
        index, size = sub
        return tuple(v[index] if isinstance(v, np.ndarray) and v.shape == (size,) else v for v in values)

    @staticmethod
    def expand(sub, values, fill=False):
        """``values`` of a subset (or a scalar) as a full-size array, ``fill`` elsewhere."""
        if sub is None:
            return values
        index, size = sub
        full = np.full(size, fill, dtype=np.result_type(values, fill))
        full[index] = values
        return full

    @staticmethod
    def update(state, count, valid, new: tuple, sub) -> tuple[list, np.ndarray]:
        """Per element, ``new`` replaces ``state`` where ``valid`` and ``new[0] < state[0]``, and
        ``valid`` is added to ``count``; ``valid`` and ``new`` hold the elements of the subset
        ``sub`` (all elements for None).  The first call makes full-size arrays of a state of
        scalars (the initial state); later calls update those arrays in place and return them."""
        if sub is None and not any(isinstance(v, np.ndarray) for v in (valid, state[0], *new)):
            # every value is one for all elements (all parameters broadcast): as for one element
            return _Scalar.update(state, count, valid, new, sub)
        if not isinstance(state[0], np.ndarray):
            size = sub[1] if sub is not None else next(v.size for v in (valid, *new) if isinstance(v, np.ndarray))
            state = [np.full(size, y, dtype=np.result_type(x, y)) for x, y in zip(new, state)]
            count = np.full(size, count, dtype=np.int64)
        if sub is None:
            better = valid & (new[0] < state[0])
            count += valid
            if not better.any():
                return state, count
            at = pick = ... if better.all() else np.flatnonzero(better)
        else:
            index = sub[0]
            pick = valid & (new[0] < state[0][index])
            at = index[pick]
            count[index] += valid
        for x, y in zip(new, state):
            y[at] = x[pick] if isinstance(x, np.ndarray) else x
        return state, count

    @staticmethod
    def pick(index, candidates: Sequence[tuple]) -> tuple:
        """Per element, the tuple ``candidates[index]``, component by component."""
        return tuple(np.choose(index, np.broadcast_arrays(*(c[j] for c in candidates)))
                     for j in range(len(candidates[0])))


#: :meth:`_Array.subset` gathers a subset of at most this fraction of the elements (beyond
#: it, gathering costs more than the skipped work; tuned with benchmarks/bench_paper.py).
SUBSET_FRACTION = 0.5

SCALAR = _Scalar()
ARRAY = _Array()


def add(a: Vec, b: Vec) -> Vec:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2])


def sub(a: Vec, b: Vec) -> Vec:
    return (a[0] - b[0], a[1] - b[1], a[2] - b[2])


def scale(s, a: Vec) -> Vec:
    return (s * a[0], s * a[1], s * a[2])


def axpy(s, a: Vec, b: Vec) -> Vec:
    """``s a + b``."""
    return (s * a[0] + b[0], s * a[1] + b[1], s * a[2] + b[2])


def comb(s, a: Vec, t, b: Vec) -> Vec:
    """``s a + t b``."""
    return (s * a[0] + t * b[0], s * a[1] + t * b[1], s * a[2] + t * b[2])


def dot(a: Vec, b: Vec):
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def cross(a: Vec, b: Vec) -> Vec:
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def norm(o, a: Vec):
    return o.sqrt(dot(a, a))


def unit(o, a: Vec) -> Vec:
    """``a / |a|``; a zero vector stays zero."""
    n = norm(o, a)
    inv = o.div(1.0, n, 0.0)
    return (a[0] * inv, a[1] * inv, a[2] * inv)
