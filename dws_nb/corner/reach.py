"""The corner's reach at a rack: the lower-arm interval connected to the design angle on
which the linkage assembles on the design's branch and travel drives it, found exactly.

At rack ``r`` travel drives the linkage from the design position (lower-arm angle
theta = 0) outwards for as long as

1. the upper loop closes: its margin to a toggle ``m_u(theta) > 0`` (mm; it does not
   depend on the rack);
2. the tie-rod loop closes: ``m_t(theta, r) > 0``;
3. the travel rises with theta: ``vWz(theta, r) > 0``;

(at most half a turn of the lower arm, :data:`MAX_LCA_ANGLE_RAD`, each way).  The reach
is the largest interval ``[theta_lo, theta_hi]`` containing 0 on which all three hold;
every travel between the travels at its ends is met exactly once on it, and no other
travel is (at this rack, from the design position).  Each end is a root of one of the
three, found by sampling then bracketing:

- the upper loop's interval ``[E_lo, E_hi]`` about 0, on a uniform grid of theta, once per
  design;
- per rack and side, samples at ``theta = E (1 - (1 - xi)^2)``, ``xi = j / n``: uniform in
  ``sqrt(E - theta)`` near ``E``, where the pose goes like the square root of the distance
  to the upper loop's toggle, so that in ``xi`` every quantity is smooth up to ``E``;
- a sample fails where a loop does not close, the travel rate is not positive, or the
  travel did not rise from the previous sample; the first that fails brackets an end (in
  the last case the cell is sampled again, at most :data:`MAX_DEPTH` times deeper, and if
  nothing is found there the reach ends, conservatively, at the cell's start);
- a sampled local minimum of ``m_t`` or of the travel rate that could reach zero within a
  neighbouring cell (at the steeper neighbouring slope: V-shaped dips too) is refined by
  successive parabolic steps and, if it reaches zero (a loop that opens and closes again,
  or only touches its toggle, or a fold of the travel, between two samples), brackets an
  earlier end;
- the end is the root of its condition in the bracket, by Chandrupatla's method in
  ``xi`` to :data:`REACH_TOL_XI`, on the side where the condition still holds; before a
  tie-rod toggle (where the pose goes like the square root of the distance to it) the
  stretch from the last sample is sampled again, regular in that square root, for a fold.

The samples inside the reach also serve as the travel root's table of starting guesses
(:mod:`dws_nb.corner.solve`).  A reach is cached per (design, rack) in the prepared model;
many racks are computed at once, vectorised: both sides' samples are at the same angles at
every rack, so their upper loop is evaluated once per design and broadcast over the racks.
"""

from __future__ import annotations

import functools
import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .kinematics import (
    CLOSE_TOL_MM, _EXTREMUM, _HALF_TURN, _NONE, _TIE, _UPPER, _kinematics, _pose, _tie_margin, _upper_margin, _upper_pose,
)

if TYPE_CHECKING:
    from .model import _Model

Array = NDArray[np.float64]

#: The reach is searched at most this far from the design each way (rad of the lower arm):
#: half a turn.
MAX_LCA_ANGLE_RAD = math.pi
#: Sample cells per side (0 -> E) per rack: each side costs SIDE_CELLS + 2 poses.
SIDE_CELLS = 64
#: Sample cells of the upper loop's margin over [-MAX_LCA_ANGLE_RAD, MAX_LCA_ANGLE_RAD] (once per design).
UPPER_CELLS = 360
#: Cells of a stretch sampled again: from the last sample to a tie-rod toggle (for a fold
#: before it), or a cell across which the travel did not rise...
SUB_CELLS = 12
#: ... at most this deep.
MAX_DEPTH = 2
#: The travel rate at the side's end E is sampled this close to it in xi (at E itself, an
#: upper toggle, it is undefined).
XI_NEAR_END = 1e-6
#: A loop's toggle is located to this (in xi, 0..1 per arc; about 3e-16 rad times E): its
#: margin is linear there, and the travel goes like the square root of the distance to it...
REACH_TOL_XI = 1e-15
#: ... or until its margin there is below this (mm: round-off of the margin, ~1e-13 mm, ends
#: the search before the bracket does)...
MARGIN_RESOLUTION_MM = 1e-12
#: ... an extremum of the travel to this: the travel there is flat, the error in it ~1e-20 mm
#: (and the rate may touch zero tangentially, where the root finder converges only linearly).
FOLD_TOL_XI = 1e-10
#: ... or until the travel there is within this (mm) of the extremum's.
FOLD_TRAVEL_TOL_MM = 1e-12
#: Root-finding steps per end (superlinear: ~5 suffice from a sample cell; bisection from a
#: cell to REACH_TOL_XI takes ~45)...
ROOT_STEPS = 80
#: ... each at least this fraction of the tolerance from the bracket's newest point (the
#: bracket closes in one step once that point has converged).
ROOT_MIN_STEP = 0.99
#: A local minimum of a sampled condition that could reach zero is refined by at most this
#: many successive parabolic (or golden-section) steps.
DIP_STEPS = 12
#: Problems solved one by one in Python floats below this count (a numpy call costs as
#: much as ~20 scalar poses)...
SCALAR_BELOW = 12
#: ... and poses evaluated one by one below this count.
SCALAR_POSES = 16
#: Poses evaluated one by one remembered per design (:func:`_scalar_pose`); emptied when full.
POSE_MEMO = 256
#: Reaches cached per design (racks); the cache is emptied when full.
CACHE_RACKS = 4096
#: Racks whose reaches are found in one vectorised block...
RACK_BLOCK = 1024
#: ... their samples evaluated in blocks of at most this many poses (cache-sized: see
#: dws_nb.corner.model.CHUNK).
SAMPLE_BLOCK = 16384


#: (internal) the end lies somewhere inside a cell: sample it again.
_CELL = -1


def _theta(A, E, xi):
    """The lower-arm angle at ``xi`` on the arc from ``A`` (xi = 0) to ``E`` (xi = 1)."""
    return A + (E - A) * (1.0 - (1.0 - xi) * (1.0 - xi))


def _condition(o, m: _Model, kind: int, A, E, rack, xi):
    """The condition ``kind`` at ``xi`` of the arc ``A -> E``: the upper loop's margin (mm),
    the tie-rod loop's margin (mm), or the travel rate outwards, ``d travel / d xi`` times
    the sign of ``E - A`` (mm, > 0 = the travel rises with theta)."""
    th = _theta(A, E, xi)
    if kind == _UPPER:
        return _upper_margin(o, m, th)
    if kind == _TIE:
        return _tie_margin(o, m, th, rack)
    vz = _kinematics(o, m, th, rack)["vWz"] if o.is_array else _scalar_pose(m, th, rack)[1]
    return vz * (2.0 * abs(E - A) * (1.0 - xi))


def _batch(m: _Model, kind: int, A: Array, E: Array, rack: Array, step, *args: Array):
    """Run ``step(o, g, *args)`` for each problem (``g(xi)`` is its condition on its arc),
    one by one in Python floats when they are few, else vectorised; the results as arrays."""
    n = E.size
    if n == 0:
        return ()
    if n < SCALAR_BELOW:
        o = V.SCALAR
        outs = [step(o, lambda xi, i=i: _condition(o, m, kind, float(A[i]), float(E[i]), float(rack[i]), xi),
                     *(float(a[i]) for a in args)) for i in range(n)]
        return tuple(np.array(c) for c in zip(*outs))
    with np.errstate(divide="ignore", invalid="ignore"):
        return step(V.ARRAY, lambda xi: _condition(V.ARRAY, m, kind, A, E, rack, xi), *args)


def _value(o, g, x):
    return (g(x),)


def _root(o, g, a, b, ga, gb, tol=REACH_TOL_XI, gtol=MARGIN_RESOLUTION_MM, wtol=0.0):
    """A root of ``g`` between ``a`` and ``b`` where ``ga > 0 >= gb``: the point on the
    side where ``g > 0`` within ``tol`` of it (or where ``g <= gtol``, or ``g |b - a| <=
    wtol``), and ``g`` there.

    Chandrupatla's method: a secant step from the bracket first, then inverse quadratic
    interpolation through the last three points where they justify it (else bisection),
    each step at least :data:`ROOT_MIN_STEP` of the tolerance inside the bracket, so that it
    closes once one end has converged (and crosses ``g``'s round-off, where the interpolation
    points at the newest point, in few steps).  Rows that are done keep their bracket while
    the others go on."""
    x1, f1, x2, f2, x3, f3 = b, gb, a, ga, a, ga  # x1 the newest point, x2 the bracket's other end
    t = o.div(gb, gb - ga, 0.5)  # secant: the fraction of the way from x1 to x2
    done = False
    xp, fp = a, ga
    for _ in range(ROOT_STEPS):
        tlim = o.minimum(o.div(ROOT_MIN_STEP * tol, abs(x2 - x1), 0.5), 0.5)
        t = o.minimum(o.maximum(t, tlim), 1.0 - tlim)
        xt = x1 + t * (x2 - x1)
        ft = g(xt)
        same = (ft > 0.0) == (f1 > 0.0)  # xt replaces x1 as the bracket's end on its side
        new = (xt, ft, o.where(same, x2, x1), o.where(same, f2, f1), o.where(same, x1, x2), o.where(same, f1, f2))
        x1, f1, x2, f2, x3, f3 = o.select(done, (x1, f1, x2, f2, x3, f3), new)
        pos = f1 > 0.0
        xp, fp = o.where(pos, x1, x2), o.where(pos, f1, f2)
        width = abs(x2 - x1)
        done = o.or_(done, width <= tol, fp <= gtol, fp * width <= wtol)
        if (done.all() if o.is_array else done):
            break
        # inverse quadratic interpolation where the three points are close enough to a line
        xi = o.div(x1 - x2, x3 - x2, math.nan)
        phi = o.div(f1 - f2, f3 - f2, math.nan)
        iqi = o.and_(phi * phi < xi, (1.0 - phi) * (1.0 - phi) < 1.0 - xi)
        q = o.div(f1, f2 - f1, 0.0) * o.div(f3, f2 - f3, 0.0) \
            + o.div(x3 - x1, x2 - x1, 0.0) * o.div(f1, f3 - f1, 0.0) * o.div(f2, f3 - f2, 0.0)
        t = o.where(iqi, q, 0.5)
    return xp, fp


def _root_fold(o, g, a, b, ga, gb):
    """:func:`_root` for an extremum of the travel: ``g`` is d travel / d xi, so the
    travel at the root differs from that at ``a`` by about ``g |b - a|``."""
    return _root(o, g, a, b, ga, gb, FOLD_TOL_XI, 0.0, FOLD_TRAVEL_TOL_MM)


def _dip(o, g, a, x, b, fa, fx, fb, floor=0.0):
    """Successive parabolic steps towards the minimum of ``g`` bracketed by ``a < x < b``
    (``fx <= fa, fb``), stopping where ``g <= floor``: (found, where)."""
    found = fx <= floor
    for _ in range(DIP_STEPS):
        p, q = (x - a) * (fx - fb), (x - b) * (fx - fa)
        u = x - 0.5 * o.div((x - a) * p - (x - b) * q, p - q, math.nan)
        gold = o.where(x - a > b - x, x - 0.381966 * (x - a), x + 0.381966 * (b - x))
        u = o.where(o.and_(u > a, u < b, abs(u - x) > REACH_TOL_XI), u, gold)
        fu = g(u)
        found_now = o.and_(o.not_(found), fu <= floor)
        # keep the bracket around the lowest point
        better = fu < fx
        left = u < x
        a2 = o.where(better, o.where(left, a, x), o.where(left, u, a))
        b2 = o.where(better, o.where(left, x, b), o.where(left, b, u))
        fa2 = o.where(better, o.where(left, fa, fx), o.where(left, fu, fa))
        fb2 = o.where(better, o.where(left, fx, fb), o.where(left, fb, fu))
        x, fx = o.where(better, u, x), o.where(better, fu, fx)
        a, b, fa, fb = a2, b2, fa2, fb2
        found = o.or_(found, found_now)
        if (found.all() if o.is_array else found):
            break
    return found, x


@functools.lru_cache(maxsize=None)
def _upper_grid() -> tuple[Array, tuple, Array, Array]:
    """The upper loop's samples (:data:`UPPER_CELLS` cells over +-:data:`MAX_LCA_ANGLE_RAD`,
    the design angle 0 among them), and per side outwards from 0 (rows: to +, then to -):
    its end, the samples' columns and their ``xi`` on the arc 0 -> end (read-only arrays,
    the same for every design)."""
    th = np.linspace(-MAX_LCA_ANGLE_RAD, MAX_LCA_ANGLE_RAD, UPPER_CELLS + 1)
    i0 = UPPER_CELLS // 2
    th[i0] = 0.0
    ends = (MAX_LCA_ANGLE_RAD, -MAX_LCA_ANGLE_RAD)
    cols = np.array([np.arange(i0, UPPER_CELLS + 1), np.arange(i0, -1, -1)])
    xi = 1.0 - np.sqrt(np.clip(1.0 - th[cols] / np.array(ends)[:, None], 0.0, 1.0))  # each side's xi of its samples
    for a in (th, cols, xi):
        a.setflags(write=False)
    return th, ends, cols, xi


def upper_run(m: _Model) -> tuple[float, float, int, int]:
    """The upper loop's interval about the design angle: ``(E_lo, E_hi, kind_lo, kind_hi)``,
    each end the upper loop's toggle (``_UPPER``) or the half turn (``_HALF_TURN``)."""
    th, sides, cols, xis = _upper_grid()
    F = _upper_margin(V.ARRAY, m, th)[cols]  # both sides, outwards
    n = F.shape[1]
    ok = F > 0.0
    firsts = np.where(ok.all(axis=1), n, np.argmin(ok, axis=1))
    rows, js = _dip_candidates(F, firsts)
    ends = []
    o = V.SCALAR
    for side, (E, first) in enumerate(zip(sides, firsts.tolist())):
        f, xi = F[side], xis[side]
        g = lambda x, E=E: _condition(o, m, _UPPER, 0.0, E, 0.0, x)  # noqa: E731
        for j in js[rows == side].tolist() if rows.size else ():
            found, x = _dip(o, g, *(float(v) for v in (xi[j - 1], xi[j], xi[j + 1], f[j - 1], f[j], f[j + 1])),
                            MARGIN_RESOLUTION_MM)
            if found:
                first, xb, gb = j, x, g(x)
                break
        else:
            if first < n:
                xb, gb = float(xi[first]), float(f[first])
        if first == n:
            ends.append((E, _HALF_TURN))
            continue
        xe = xb if gb > 0.0 else _root(o, g, float(xi[first - 1]), xb, float(f[first - 1]), gb)[0]
        ends.append((float(_theta(0.0, E, xe)), _UPPER))
    (e_hi, k_hi), (e_lo, k_lo) = ends
    return e_lo, e_hi, k_lo, k_hi


def _dip_candidates(f: Array, first) -> tuple[Array, ...]:
    """The samples (``(..., rows, columns)``) that are a local minimum before the first
    failing one (``first`` per row) and could dip to zero in a neighbouring cell: with at
    most the steeper neighbouring slope, ``2 f_j < max(f_j-1, f_j+1)`` (a sharp, V-shaped
    dip too); their indices (the columns last)."""
    fa, fm, fb = f[..., :-2], f[..., 1:-1], f[..., 2:]
    cand = (fm <= fa) & (fm <= fb)
    if not cand.any():  # (monotone samples, the common case: nothing more to look at)
        return np.nonzero(cand[..., :0])
    cand &= (2.0 * fm < np.maximum(fa, fb)) & (_COLUMNS[2:f.shape[-1]] < np.reshape(first, (-1, 1)))
    *rows, j = np.nonzero(cand)
    return (*rows, j + 1)


#: Column numbers (read-only).
_COLUMNS = np.arange(max(UPPER_CELLS, SIDE_CELLS) + 2)
_COLUMNS.setflags(write=False)


@functools.lru_cache(maxsize=None)
def _xi(n: int) -> Array:
    """The samples of an arc in ``n`` cells (``xi`` = 0 .. 1), then one just inside its end
    (read-only: one array per ``n``)."""
    xi = np.append(np.linspace(0.0, 1.0, n + 1), 1.0 - XI_NEAR_END)
    xi.setflags(write=False)
    return xi


def _side_samples(m: _Model, racks: Array) -> tuple[Array, ...]:
    """The samples of both sides' arcs (0 -> E_hi, then 0 -> E_lo, :data:`SIDE_CELLS`
    cells) at each of ``racks``, as rows ``2 x racks``: angles, tie-rod margins, travel rates,
    upper gaps and travels.  The sides' angles are the same at every rack, and so is their
    upper loop (:func:`~dws_nb.corner.kinematics._upper_pose`): it is prepared once per
    design and broadcast over the racks, in cache-sized blocks of racks."""
    up = m.samples.get("sides")
    if up is None:
        e_lo, e_hi = m.upper[:2]
        th = _theta(0.0, np.array([[e_hi], [e_lo]]), _xi(SIDE_CELLS)[None, :])
        with np.errstate(divide="ignore", invalid="ignore"):
            pose = _upper_pose(V.ARRAY, m, th[:, None, :])  # (side, 1, sample): broadcast over racks
        up = m.samples["sides"] = (th, pose)
    th, pose = up
    nr, ns = racks.size, th.shape[1]
    step = max(1, SAMPLE_BLOCK // (2 * ns))
    blocks = []
    with np.errstate(divide="ignore", invalid="ignore"):
        for lo in range(0, nr, step):
            k = _pose(V.ARRAY, m, pose, racks[None, lo:lo + step, None])
            blocks.append((k["margin_t"], k["vWz"], k["W"][2]))  # (side, racks of the block, sample)
    mt, vz, wz = (b[0] if len(blocks) == 1 else np.concatenate(b, axis=1) for b in zip(*blocks))
    gu = np.repeat(pose["gap_u"], nr, axis=1)
    return tuple(np.reshape(a, (2 * nr, ns)) for a in (np.repeat(th, nr, axis=0), mt, vz, gu, wz - m.W0[2]))


def _arc(m: _Model, A: Array, E: Array, kind_E: Array, racks: Array, n: int, depth: int = 0,
         sides: bool = False) -> dict:
    """Per row, where travel stops driving the linkage outwards on the arc ``A -> E``
    (``A`` assembles with the travel rising; at ``E`` the reach ends by ``kind_E`` if not
    before), from ``n + 1`` samples: the end's angle and kind, and the samples (angles,
    travels, rates, the first that fails).

    A sample fails where a loop does not close, the travel rate is not positive, or the
    travel did not rise from the previous sample (then something lies inside that cell: it
    is sampled again, at most :data:`MAX_DEPTH` times deeper; if still nothing is found,
    the reach ends, conservatively, at the cell's start).  ``sides``: the rows are both
    sides' arcs at each rack (:func:`_side_samples`, ``n`` = :data:`SIDE_CELLS`)."""
    nr = racks.size
    xi = _xi(n)
    if sides:
        th, mt, vz, gu, tr = _side_samples(m, racks[:nr // 2])
    else:
        th = _theta(A[:, None], E[:, None], xi[None, :])
        mt, vz, gu, tr = (np.reshape(v, th.shape) for v in _poses(m, th.reshape(-1), np.repeat(racks, xi.size)))
    fv = vz * (2.0 * np.abs(E - A)[:, None] * (1.0 - xi[None, :]))
    fv[:, n] = fv[:, n + 1]  # at E itself (a toggle) the rate is undefined: just inside it
    mt, vz, gu, tr, fv, th = mt[:, :-1], vz[:, :-1], gu[:, :-1], tr[:, :-1], fv[:, :-1], th[:, :-1]
    xi = xi[:-1]
    closed = (gu <= CLOSE_TOL_MM) & (mt > 0.0)
    closed[:, n] |= kind_E == _TIE  # an arc ending at a tie-rod toggle: its margin is 0 at E
    ok = closed & (fv > 0.0)
    ok[:, 1:] &= (tr[:, 1:] - tr[:, :-1]) * np.sign(E - A)[:, None] > 0.0  # the travel rose from the sample before
    first = np.argmin(ok, axis=1)
    rows = np.arange(nr)
    first[ok[rows, first]] = n + 1  # (every sample is fine)
    # a loop that opens and closes again (or touches its toggle), or a fold, between two
    # samples before the first failure
    c, rc, jc = _dip_candidates(np.array((mt, fv)), first)
    # every sample of every row is fine: each ends at E by kind_E (but a cell sampled again goes
    # on below, as the cell branch takes it, so that its end does not depend on the other rows)
    if not c.size and first.min() > n and not (kind_E == _CELL).any():
        return {"theta": _theta(A, E, np.ones(nr)), "kind": np.array(kind_E), "empty": np.zeros(nr, bool),
                "first": first, "th": th, "tr": tr, "vz": vz, "mt": mt, "gu": gu}
    fc = np.minimum(first, n)
    kind = np.where(first > n, kind_E, np.where(~(mt[rows, fc] > 0.0), _TIE, np.where(
        gu[rows, fc] > CLOSE_TOL_MM, _UPPER, np.where(fv[rows, fc] > 0.0, _CELL, _EXTREMUM))))
    a, b = xi[np.maximum(fc - 1, 0)], xi[fc]
    val = {_TIE: mt, _EXTREMUM: fv}
    prev = np.maximum(fc - 1, 0)
    ga = np.where(kind == _TIE, mt[rows, prev], fv[rows, prev])
    gb = np.where(kind == _TIE, mt[rows, fc], fv[rows, fc])
    for ci, (ck, floor) in enumerate(((_TIE, MARGIN_RESOLUTION_MM), (_EXTREMUM, 0.0)) if c.size else ()):
        r, j = rc[c == ci], jc[c == ci]
        if r.size:
            f = val[ck]
            found, x = _batch(m, ck, A[r], E[r], racks[r], _dip, xi[j - 1], xi[j], xi[j + 1],
                              f[r, j - 1], f[r, j], f[r, j + 1], np.full(r.size, floor))
            for ri, ji, xx in zip(r[found], j[found], x[found]):  # the earliest per row
                if ji < first[ri]:
                    first[ri], kind[ri], a[ri], b[ri], ga[ri] = ji, ck, xi[ji - 1], xx, f[ri, ji - 1]
                    gb[ri] = _condition(V.SCALAR, m, ck, float(A[ri]), float(E[ri]), float(racks[ri]), float(xx))
    # the ends: roots of their conditions in the brackets (a margin that only touches zero,
    # to its resolution, ends it there)
    xe = np.ones(nr)
    empty = first == 0
    fc = np.minimum(first, n)
    live = (first <= n) & ~empty
    ends = np.flatnonzero(live)
    for ck in sorted(set(kind[ends].tolist())):  # (_TIE, _UPPER, _EXTREMUM)
        sel = ends[kind[ends] == ck]
        if ck == _UPPER:  # (the arc lies inside the upper loop's interval: only at round-off)
            args = (m, ck, A[sel], E[sel], racks[sel])
            ga[sel], gb[sel] = _batch(*args, _value, a[sel])[0], _batch(*args, _value, b[sel])[0]
        touch = gb[sel] > 0.0
        if touch.any():
            xe[sel[touch]] = b[sel[touch]]
            sel = sel[~touch]
        xe[sel] = _batch(m, ck, A[sel], E[sel], racks[sel], _root_fold if ck == _EXTREMUM else _root, a[sel], b[sel],
                         ga[sel], gb[sel])[0]
    xe[empty] = 0.0
    th_end = _theta(A, E, xe)
    cell = np.flatnonzero(kind == _CELL)
    if cell.size:  # the travel did not rise across a cell although both its samples are fine
        th_end[cell], kind[cell] = th[cell, fc[cell] - 1], _EXTREMUM  # unless found inside:
        if depth < MAX_DEPTH:
            sub = _arc(m, th[cell, fc[cell] - 1], th[cell, fc[cell]], np.full(cell.size, _CELL), racks[cell],
                       SUB_CELLS, depth + 1)
            hit = sub["kind"] != _CELL
            th_end[cell[hit]], kind[cell[hit]] = sub["theta"][hit], sub["kind"][hit]
    tie = np.flatnonzero(live & (kind == _TIE))
    if tie.size and depth < MAX_DEPTH:
        # near a tie-rod toggle the pose goes like the square root of the distance to it: the
        # travel may turn back (and again) between the last sample and it; sample that stretch
        # again, regular in the square root, for a fold first
        start = th[tie, np.maximum(first[tie] - 1, 0)]
        sub = _arc(m, start, th_end[tie], np.full(tie.size, _TIE), racks[tie], SUB_CELLS, depth + 1)
        th_end[tie], kind[tie] = sub["theta"], sub["kind"]
    return {"theta": th_end, "kind": kind, "empty": empty, "first": first, "th": th, "tr": tr, "vz": vz,
            "mt": mt, "gu": gu}


def _poses(m: _Model, theta: Array, racks: Array) -> tuple[Array, Array, Array, Array]:
    """The tie-rod loop's margin (mm), the travel rate d travel / d theta (mm/rad), the upper
    loop's gap (mm) and the travel (mm) at these angles and racks (1-D): one by one in Python
    floats when they are few (below :data:`SCALAR_POSES`), else vectorised."""
    if theta.size < SCALAR_POSES:
        poses = [_scalar_pose(m, t, r) for t, r in zip(theta.tolist(), racks.tolist())]
        return tuple(np.array([p[j] for p in poses]) for j in range(4))
    with np.errstate(divide="ignore", invalid="ignore"):
        k = _kinematics(V.ARRAY, m, theta, racks)
    return k["margin_t"], k["vWz"], k["gap_u"], k["W"][2] - m.W0[2]


def _scalar_pose(m: _Model, theta: float, rack: float) -> tuple[float, float, float, float]:
    """:func:`_poses` at one angle and rack, in Python floats, remembered per model (at most
    :data:`POSE_MEMO` of them): an arc's end is where its root or its stretch sampled again
    last evaluated the pose, and :func:`_sides` needs it there once more."""
    memo = m.samples.setdefault("poses", {})
    got = memo.get((theta, rack))
    if got is None:
        k = _kinematics(V.SCALAR, m, theta, rack)
        got = (k["margin_t"], k["vWz"], k["gap_u"], k["W"][2] - m.W0[2])
        if len(memo) >= POSE_MEMO:
            memo.clear()
        memo[(theta, rack)] = got
    return got


def _sides(m: _Model, racks: Array) -> dict:
    """Both sides of the reach (0 -> E_hi, then 0 -> E_lo) at each rack, as rows ``2 x racks``:
    the end (theta, kind, travel) and the samples up to it (theta, travel, d theta / d
    travel), clamped to the end beyond it."""
    n = SIDE_CELLS
    e_lo, e_hi, k_lo, k_hi = m.upper
    nr = racks.size
    racks2 = np.concatenate([racks, racks])
    E = np.repeat([e_hi, e_lo], nr)
    arc = _arc(m, np.zeros(2 * nr), E, np.repeat([k_hi, k_lo], nr), racks2, n, sides=True)
    th_end, kind, empty, first = arc["theta"], arc["kind"], arc["empty"], arc["first"]
    _, vz_end, _, tr_end = _poses(m, th_end, racks2)
    slope_end = np.where(kind == _HALF_TURN, 1.0 / vz_end, np.where(kind == _EXTREMUM, np.nan, 0.0))
    # the samples up to the end, the end repeated beyond it
    last = np.where(first > n, n, first)
    keep = (np.arange(n + 1)[None, :] < last[:, None]) & ((arc["th"] - th_end[:, None]) * E[:, None] < 0.0)
    with np.errstate(divide="ignore"):
        slope = 1.0 / arc["vz"]
    mt0, gu0 = arc["mt"][:, 0], arc["gu"][:, 0]
    return {"theta": th_end, "kind": np.where(empty, _NONE, kind), "travel": np.where(empty, np.nan, tr_end),
            "knot_theta": np.where(keep, arc["th"], th_end[:, None]),
            "knot_travel": np.where(keep, arc["tr"], tr_end[:, None]),
            "knot_slope": np.where(keep, slope, slope_end[:, None]),
            "empty": empty, "gap0": np.where(gu0 > CLOSE_TOL_MM, gu0, np.maximum(-mt0, 0.0)),
            "empty_kind": np.where(gu0 > CLOSE_TOL_MM, _UPPER, np.where(~(mt0 > 0.0), _TIE, _EXTREMUM))}


#: The keys of one rack's reach (see :func:`reach`).
_ROW_KEYS = ("theta_lo", "theta_hi", "travel_lo", "travel_hi", "kind_lo", "kind_hi", "empty", "empty_kind", "gap0",
             "knot_theta", "knot_travel", "knot_slope")


def _compute(m: _Model, racks: Array) -> dict:
    """The reach at each of ``racks`` (1-D), vectorised: arrays with a leading rack axis."""
    both = _sides(m, racks)
    nr = racks.size
    hi, lo = slice(None, nr), slice(nr, None)  # the rows of each side
    out = {f"{k}_{side}": both[k][rows] for k in ("theta", "travel", "kind") for side, rows in (("lo", lo), ("hi", hi))}
    out.update({k: both[k][hi] for k in ("empty", "empty_kind", "gap0")})
    for k in ("knot_theta", "knot_travel", "knot_slope"):  # the low side outwards-in, without its design sample
        out[k] = np.concatenate([both[k][nr:, :0:-1], both[k][hi]], axis=1)
    return out


def reach(m: _Model, racks: Array) -> dict:
    """The reach at each of ``racks`` (1-D, mm), from the model's cache or computed
    (vectorised) and cached: a dict of arrays with a leading rack axis,

    ``theta_lo, theta_hi`` : the ends (rad of the lower arm), ``travel_lo, travel_hi``
    their travels (mm; NaN where the reach is empty), ``kind_lo, kind_hi`` what ends it
    (``_UPPER``/``_TIE`` toggle, ``_EXTREMUM`` of the travel, ``_HALF_TURN``), ``empty``
    where the linkage does not assemble, or travel does not drive it, at the design angle
    (``empty_kind`` says which, ``gap0`` by how much a loop misses there, mm), and the
    samples ``knot_theta, knot_travel, knot_slope`` (d theta / d travel) ``(racks, K)``, in
    increasing theta and travel, clamped to the ends.
    """
    cache = m.reaches
    keys = racks.tolist()
    unique = list(dict.fromkeys(keys))
    missing = [r for r in unique if r not in cache]
    if not missing:
        got = [cache[r] for r in keys]
        return {k: np.array([g[k] for g in got]) for k in _ROW_KEYS}
    cached = [r for r in unique if r in cache]
    blocks = [_compute(m, np.array(missing[lo:lo + RACK_BLOCK])) for lo in range(0, len(missing), RACK_BLOCK)]
    parts = blocks + ([{k: np.array([cache[r][k] for r in cached]) for k in _ROW_KEYS}] if cached else [])
    if len(parts) == 1 and len(keys) == len(missing):  # distinct new racks, one block: its rows, in order
        out = parts[0]
    else:
        where = {r: i for i, r in enumerate(missing + cached)}
        sel = np.array([where[r] for r in keys], dtype=np.intp)
        out = {k: np.concatenate([p[k] for p in parts])[sel] for k in _ROW_KEYS}
    # cache the new racks' rows, at most CACHE_RACKS of them (the cache is emptied when full)
    if len(cache) + len(missing) > CACHE_RACKS:
        cache.clear()
    for b, rows in enumerate(blocks[:-(-CACHE_RACKS // RACK_BLOCK)]):
        for i, r in enumerate(missing[b * RACK_BLOCK:min((b + 1) * RACK_BLOCK, CACHE_RACKS)]):
            cache[r] = {k: rows[k][i] for k in _ROW_KEYS}
    return out


def reach_at(m: _Model, rack: float) -> dict:
    """:func:`reach` at one rack: the row (floats, ints and 1-D arrays), cached."""
    row = m.reaches.get(rack)
    if row is None:
        reach(m, np.array([rack]))
        row = m.reaches[rack]
    return row
