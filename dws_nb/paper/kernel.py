"""The exact enumeration of the paper's assemblies (replacing its NSolve).

1. the lower arm is driven by ``beta``, which fixes the upright's base ``UprightL``;
2. ``UCAout`` moves on a circle about the upper arm's hinge (its local y axis), and
   ``UprightU`` must lie on the sphere of radius ``|xUprightU|`` about ``UprightL``:
   a circle/sphere intersection gives ``beta_cuc`` in closed form (two roots);
3. with the upright's x axis fixed, ``UprightS`` moves on a circle about that axis and
   must lie on the sphere of radius ``|xRodout|`` about the rod's base: a second
   circle/sphere intersection fixes the upright's rotation (two roots);
4. each of the (up to) four poses is turned into the paper's Euler angles.  ZYX has two
   representations per rotation (plus shifts by 2 pi); those inside ``cons`` are the
   solutions NSolve would return.

No iteration is involved, so every in-domain solution is found, and the residual of
the literal equations is at round-off level.  Steps 1-3 (:func:`_poses`) are written
once over an ``ops`` namespace (see :mod:`dws_nb._ops`): Python floats for one
parameter set, numpy arrays for many.  Step 4 has two consumers of the same poses:

- :func:`_solve` (what :func:`solve_paper` runs on arrays; for one parameter set it runs
  :func:`dws_nb.paper.scalar.solve`, this function written out in :mod:`math`, which a
  test holds to it bit for bit): per pose the one representation that can lie in
  ``cons`` is picked directly (``gamma_lcu`` and ``gamma_cr`` span less than
  pi, so at most one of each pair is in their range), giving at most one solution per
  pose; points and residual are computed for the chosen solution only;
- :func:`_kernel` (the plain reference, and what the per-candidate listings of
  :class:`PaperSolution` are built from): all 16 candidates, 4 per pose, each shifted
  towards the domain and tested, with :func:`_choose` choosing among them.

A test checks that the two agree on 100,000 random parameter sets and the singular cases.
"""

from __future__ import annotations

import math
from typing import Mapping, NamedTuple

import numpy as np
from numpy.typing import NDArray

from .. import _ops as V
from .._status import STATUS_INFEASIBLE, STATUS_OK, STATUS_SINGULAR
from .model import (
    CLOSE_TOL, DOMAIN, DOMAIN_TOL, GIMBAL_TOL, LENGTH_TOL, PI, POINTS, TOGGLE_TOL, TWO_PI, UNKNOWNS,
)

Array = NDArray[np.float64]

# --------------------------------------------------------------------------------------
# Steps 1-3: the poses.  Vectors are component tuples (see _ops); written out for speed.
# --------------------------------------------------------------------------------------


class _Loop(NamedTuple):
    """How one closed loop fares: gap (units, 0 if it closes), margin to a toggle
    (units), whether every angle closes it, whether the link is too short to reach."""

    gap: object
    margin: object
    free: object
    short: object


def _circle_sphere(o, c: V.Vec, e1: V.Vec, e2: V.Vec, r, s: V.Vec, R, angles: bool = True):
    """Where ``c + r (cos t e1 + sin t e2)`` meets the sphere ``|x - s| = |R|``.

    ``e1, e2`` are orthonormal.  Returns the two roots ``(t, cos t, sin t)`` for
    ``t-, t+`` (when the loop cannot close, both are the angle of nearest approach, which
    is where the loop is drawn broken) and a :class:`_Loop`.  The cosines and sines come
    from the construction (no trigonometric call); ``t`` is None unless ``angles``.
    """
    d0, d1, d2 = c[0] - s[0], c[1] - s[1], c[2] - s[2]
    A = 2.0 * r * (d0 * e1[0] + d1 * e1[1] + d2 * e1[2])
    B = 2.0 * r * (d0 * e2[0] + d1 * e2[1] + d2 * e2[2])
    base = d0 * d0 + d1 * d1 + d2 * d2 + r * r
    rho = o.hypot(A, B)
    dmin = o.sqrt(o.maximum(base - rho, 0.0))
    dmax = o.sqrt(base + rho)
    Rabs = abs(R)
    loop = _Loop(o.maximum(o.maximum(dmin - Rabs, Rabs - dmax), 0.0), o.minimum(Rabs - dmin, dmax - Rabs),
                 dmax - dmin <= TOGGLE_TOL, Rabs < dmin)
    # rho = 0: the whole circle is as far from s (r = 0, or centred on the axis through s);
    # both roots are then at mid = atan2(B, A), as the division by rho would have it
    zero = rho == 0.0
    if o.any(zero):  # rare: the selects only when some element has rho = 0
        safe = o.where(zero, 1.0, rho)
        x = o.clip1(o.where(zero, 1.0, (R * R - base) / safe))  # cos of the half angle between the roots
        cm, sm = o.where(zero, o.copysign(1.0, A), A / safe), B / safe  # cos, sin of mid = atan2(B, A)
    else:
        x = o.clip1((R * R - base) / rho)
        cm, sm = A / rho, B / rho
    sx = o.sqrt(1.0 - x * x)
    cc, ss, sc, cs = cm * x, sm * sx, sm * x, cm * sx
    t_minus = t_plus = None
    if angles:
        half, mid = o.acos(x), o.atan2(B, A)
        t_minus, t_plus = mid - half, mid + half
    return ((t_minus, cc + ss, sc - cs), (t_plus, cc - ss, sc + cs)), loop


def _lock_alpha_gamma(o, sigma, sign):
    """At gimbal lock split ``alpha + sign * gamma = sigma`` into ``(alpha, gamma)``.

    ``gamma`` is 0 when that puts ``alpha`` in ``[-pi/2, pi/2]``; otherwise the smallest
    ``|gamma|`` that does (it may then fall outside ``[-1, 1]``; the domain test says so).
    """
    excess = o.where(sigma > PI / 2, sigma - PI / 2, o.where(sigma < -PI / 2, sigma + PI / 2, 0.0))
    return sigma - excess, sign * excess


def _euler_zyx(o, R00, R10, R20, R01, R11, R21, R22):
    """The first ZYX triple ``(alpha, beta, gamma)`` of ``R = rotZ(g) rotY(b) rotX(a)``, and gimbal.

    ``beta`` is in ``[-pi/2, pi/2]``; the other triple is :func:`_other_zyx` of it.  At
    gimbal lock (``cos b = 0``) only ``alpha + gamma`` (``b = -pi/2``) or
    ``alpha - gamma`` (``b = pi/2``) is fixed; the triple returned is one valid split and
    the other triple is not a different solution (the callers drop it).
    """
    sb = -R20
    cb = o.hypot(R21, R22)
    gimbal = cb < GIMBAL_TOL
    a, b, g = o.atan2(R21, R22), o.atan2(sb, cb), o.atan2(R10, R00)
    if o.any(gimbal):  # rare: computed only when some element is at gimbal lock
        sign = o.where(sb < 0.0, 1.0, -1.0)
        a_lock, g_lock = _lock_alpha_gamma(o, o.atan2(-sign * R01, R11), sign)
        a, b, g = o.where(gimbal, a_lock, a), o.where(gimbal, -sign * (PI / 2), b), o.where(gimbal, g_lock, g)
    return (a, b, g), gimbal


def _other_zyx(a, b, g) -> tuple:
    """The second ZYX triple of the rotation that ``(a, b, g)`` represents."""
    return a + PI, PI - b, g + PI


def _rod_angles(o, d: V.Vec):
    """``(beta_cr, gamma_cr)`` with ``rot3D(0, b, g) e_x`` along ``d`` (of any length), and
    gimbal (the rod vertical, to ``GIMBAL_TOL`` of its unit direction).

    With the rod vertical, ``gamma_cr`` is free: 0 is returned and the other pair
    (:func:`_other_rod`) is not a different solution.
    """
    d0, d1, d2 = d
    horizontal = o.hypot(d0, d1)
    gimbal = horizontal <= GIMBAL_TOL * o.hypot(horizontal, d2)
    return (o.atan2(-d2, horizontal), o.where(gimbal, 0.0, o.atan2(d1, d0))), gimbal


def _other_rod(b, g) -> tuple:
    """The second ``(beta_cr, gamma_cr)`` pointing the rod the same way."""
    return PI - b, g + PI


class _Poses(NamedTuple):
    """What :func:`_poses` finds.

    ``loop_U``: the upper loop; ``has_arm``: whether the upright has a steering arm;
    ``roots``: per upper-loop root ``i`` a tuple ``(b, inside, closes, loop_S, sub)`` -
    ``beta_cuc`` shifted towards its domain, whether it is inside, whether the upper loop
    assembles there (closes, and is not the repeat of a double root), the tie-rod loop it
    leads to, and None, or (arrays, with ``skip``) the subset ``(index, size)`` of the
    elements that can use the root, which alone the tie-rod loop and the root's poses
    then hold - or None where skipped; ``poses``: per pose a tuple
    ``(i, j, closes, up, gimbal_up, rod)`` - the upper-loop and tie-rod-loop roots,
    whether the pose assembles (closes both loops, not a repeat), the first Euler triple
    of the upright, whether it is at gimbal lock, and the rod's direction (a vector along
    it, from Rodin; :func:`_rod_angles` gives its angles, the consumers' step).
    """

    loop_U: _Loop
    has_arm: object
    roots: list
    poses: list
    trig: tuple  # cos and sin of alpha_cuc, gamma_cuc and beta, for the forward kinematics


#: Below this a vector's length is taken as zero when it is normalised (units).
_TINY = 1e-300


def _poses(o, p: Mapping, skip: bool = False) -> _Poses:
    """Steps 1-3 for parameters ``p``: the (up to) four poses, in the order ``(i, j)``.

    ``skip`` leaves out what cannot be a solution for any element: a root whose
    ``beta_cuc`` is outside the domain or whose upper loop does not assemble, and a pose
    that does not assemble.  (For arrays this pays where neighbouring elements agree, as
    in a sweep.)
    """
    beta = p["beta"]
    cb, sb = o.cos_sin(beta)
    # The upright's base, carried by the lower arm (ACLCA(0, beta, 0, 0, 0, 0)).
    txl = p["txlcu"]
    P_L = (txl * cb, p["tylcu"], -txl * sb)

    # Upper loop: UCAout = t + yUCAout e2 + xUCAout (cos b e1 - sin b e3), with e the
    # columns of rotZ(gamma_cuc) rotX(alpha_cuc), must be |xUprightU| from UprightL.
    ca, sa = o.cos_sin(p["alpha_cuc"])
    cg, sg = o.cos_sin(p["gamma_cuc"])
    e1, e2, e3 = (cg, sg, 0.0), (-sg * ca, cg * ca, sa), (sg * sa, -cg * sa, ca)
    xU, xUU, yU = p["xUCAout"], p["xUprightU"], p["yUCAout"]
    c_U = (yU * e2[0] + p["txcuc"], yU * e2[1] + p["tycuc"], yU * e2[2] + p["tzcuc"])
    roots_U, loop_U = _circle_sphere(o, c_U, e1, (-e3[0], -e3[1], -e3[2]), xU, P_L, xUU)

    yS, zS = p["yUprightS"], p["zUprightS"]
    rho_S = o.hypot(yS, zS)
    out = _Poses(loop_U, rho_S > LENGTH_TOL, [None, None], [], (ca, sa, cg, sg, cb, sb))
    closes_U = loop_U.gap <= CLOSE_TOL
    if skip and not o.any(closes_U):
        return out
    distinct_U = loop_U.margin > TOGGLE_TOL
    sign_u = o.where(xUU < 0.0, -1.0, 1.0)
    xS, xR = p["xUprightS"], p["xRodout"]
    cos_l, sin_l = o.div(yS, rho_S, 1.0), o.div(zS, rho_S, 0.0)
    sign_r = o.where(xR < 0.0, -1.0, 1.0)
    # what a root's work reads besides the root itself, in the order _root takes it
    shared = (xU, *c_U, e1[0], e1[1], *e3, *P_L, sign_u, xS, rho_S, p["txcr"], p["tycr"], p["tzcr"], xR,
              cos_l, sin_l, sign_r, cb, sb)
    for i, (b, cos_b, sin_b) in enumerate(roots_U):
        b = b - TWO_PI * o.floor((b - _LOWS[0]) * _INV_TWO_PI)  # as _represent does
        b_in = b <= _HIGHS[0]
        pose_U = (closes_U & distinct_U) if i else closes_U
        sub = None
        if skip:
            use = b_in & pose_U
            if not o.any(use):
                continue
            sub = o.subset(use)  # arrays: the elements that can use this root, when they are few
        args = (pose_U, cos_b, sin_b, *shared)
        loop_S, poses = _root(o, skip, *(args if sub is None else o.take(sub, args)))
        out.roots[i] = (b, b_in, pose_U, loop_S, sub)
        out.poses.extend((i, *pose) for pose in poses)
    return out


def _root(o, skip, pose_U, cos_b, sin_b, xU, c0, c1, c2, e10, e11, e30, e31, e32, L0, L1, L2, sign_u, xS, rho_S,
          t0, t1, t2, xR, cos_l, sin_l, sign_r, cb, sb) -> tuple[_Loop, list]:
    """Step 3 for one upper-loop root (see :func:`_poses`): its tie-rod loop and its poses
    ``(j, closes, up, gimbal_up, rod)``."""
    s1, s3 = xU * cos_b, -xU * sin_b
    w0 = c0 + s1 * e10 + s3 * e30 - L0
    w1 = c1 + s1 * e11 + s3 * e31 - L1
    w2 = c2 + s3 * e32 - L2
    k = sign_u / o.maximum(o.sqrt(w0 * w0 + w1 * w1 + w2 * w2), _TINY)
    u0, u1, u2 = w0 * k, w1 * k, w2 * k  # the upright's x axis
    h0, h1, h2 = o.select(abs(u1) < 0.9, (u2, 0.0, -u0), (0.0, -u2, u1))  # a helper axis, not along u
    k = 1.0 / o.maximum(o.sqrt(h0 * h0 + h1 * h1 + h2 * h2), _TINY)
    pv = (h0 * k, h1 * k, h2 * k)
    qv = (u1 * pv[2] - u2 * pv[1], u2 * pv[0] - u0 * pv[2], u0 * pv[1] - u1 * pv[0])
    c_S = (L0 + xS * u0, L1 + xS * u1, L2 + xS * u2)
    roots_S, loop_S = _circle_sphere(o, c_S, pv, qv, rho_S, (t0, t1, t2), xR, angles=False)
    closes_S = pose_U & (loop_S.gap <= CLOSE_TOL)
    # rotY(beta)^T of u, pv, qv: the upright's axes in the lower arm's frame
    ul0, ul2 = u0 * cb - u2 * sb, u0 * sb + u2 * cb
    pl0, pl2 = pv[0] * cb - pv[2] * sb, pv[0] * sb + pv[2] * cb
    ql0, ql2 = qv[0] * cb - qv[2] * sb, qv[0] * sb + qv[2] * cb
    poses = []
    for j, (_, cph, sph) in enumerate(roots_S):
        pose = (closes_S & (loop_S.margin > TOGGLE_TOL)) if j else closes_S
        if skip and not o.any(pose):
            continue
        # The steering arm points along g1 = cos phi pv + sin phi qv; the upright's y
        # and z columns are g1 and u x g1 turned back by the arm's angle l.
        c2, s2 = cos_l * cph + sin_l * sph, cos_l * sph - sin_l * cph
        # R_u = rotY(beta)^T R_g, the upright in the lower arm's frame (entries used)
        up, gimbal_up = _euler_zyx(o, ul0, u1, ul2, c2 * pl0 + s2 * ql0, c2 * pv[1] + s2 * qv[1],
                                   c2 * pl2 + s2 * ql2, c2 * ql2 - s2 * pl2)
        rc, rs = rho_S * cph, rho_S * sph
        r0 = rc * pv[0] + rs * qv[0] + c_S[0] - t0  # UprightS - Rodin
        r1 = rc * pv[1] + rs * qv[1] + c_S[1] - t1
        r2 = rc * pv[2] + rs * qv[2] + c_S[2] - t2
        poses.append((j, pose, up, gimbal_up, (sign_r * r0, sign_r * r1, sign_r * r2)))
    return loop_S, poses


_LOWS = tuple(DOMAIN[n][0] - DOMAIN_TOL for n in UNKNOWNS)
#: Upper bounds (with the tolerance), None for the unknowns whose range is a full turn.
_HIGHS = tuple(None if DOMAIN[n][1] - DOMAIN[n][0] >= TWO_PI else DOMAIN[n][1] + DOMAIN_TOL for n in UNKNOWNS)
_FULL_TURN = {n for n, high in zip(UNKNOWNS, _HIGHS) if high is None}
_INV_TWO_PI = 1.0 / TWO_PI
#: Per first unknown ``at``: ``(low, high, index)`` of it and the unknowns after it.
_BOUNDS = [tuple(zip(_LOWS[at:], _HIGHS[at:], range(at, 6))) for at in range(6)]


def _represent(o, angles: tuple, at: int, ref: tuple) -> tuple[tuple, object, object]:
    """Shift ``angles`` (the unknowns ``UNKNOWNS[at:]``) by ``2 pi k`` into ``[low, low + 2 pi)``;
    returns them, whether all are inside their domains, and their squared distance to the
    matching entries of ``ref`` (all six reference angles)."""
    floor, vals, inside, cost = o.floor, [], True, 0.0
    for v, (low, high, k) in zip(angles, _BOUNDS[at]):
        v = v - TWO_PI * floor((v - low) * _INV_TWO_PI)
        if high is not None:
            inside = inside & (v <= high)
        vals.append(v)
        d = _less(v, ref[k])
        cost = cost + d * d
    return tuple(vals), inside, cost


def _less(v, r):
    """``v - r``: ``v`` itself for a reference of the Python float 0 (the neutral rule, in
    every element), where the subtraction would give the same bits (``v - 0.0`` is ``v``, and
    a square does not see a zero's sign), for arrays without the elementwise call."""
    return v if type(r) is float and r == 0.0 else v - r


# --------------------------------------------------------------------------------------
# Step 4, fast: the one representation per pose that can be in the domain
# --------------------------------------------------------------------------------------

_G_LCU = (_LOWS[UNKNOWNS.index("gamma_lcu")], _HIGHS[UNKNOWNS.index("gamma_lcu")])
_G_CR = (_LOWS[UNKNOWNS.index("gamma_cr")], _HIGHS[UNKNOWNS.index("gamma_cr")])
_NAN6 = (math.nan,) * 6


def _solve(o, p: Mapping, ref: tuple) -> dict:
    """The chosen solution for parameters ``p`` (Python floats or arrays) and reference ``ref``.

    Per pose, ``gamma_lcu`` of the upright's first Euler triple decides which triple can
    be in the domain (if the first's ``gamma`` is in ``[-1, 1]`` the second's, shifted by
    pi, is not; if it is not, only the second can be), and ``gamma_cr`` likewise for the
    rod; that one candidate is shifted and tested exactly as :func:`_kernel` does, so
    values, costs and the choice agree bit for bit.  Returns what :func:`_finish` does,
    plus (Python floats only) ``"found"``: every in-domain solution in enumeration order
    as ``(k, unknowns, toggle, gimbal)``.
    """
    g = _poses(o, p, skip=True)
    toggle_U = g.loop_U.margin <= TOGGLE_TOL
    # the choice so far: cost, candidate number k, six unknowns, gimbal, tie-rod margin
    state = (math.inf, 0, *_NAN6, False, math.inf)
    n_sol, found = 0, []
    for i, j, closes, up, gimbal_up, rod_dir in g.poses:
        b, b_in, _, loop_S, sub = g.roots[i]
        r = ref
        if sub is not None:  # the pose holds only the elements sub of the root's
            b, b_in, *r = o.take(sub, (b, b_in, *ref))
        m = (up[2] < _G_LCU[0]) | (up[2] > _G_LCU[1])  # only the second triple can be inside
        vals_up, in_up, cost_up = _represent(o, o.select(m, _other_zyx(*up), up), 1, r)
        valid = closes & b_in & in_up & o.not_(m & gimbal_up)
        if not o.any(valid):  # the rod's angles are not needed
            continue
        margin_S = loop_S.margin
        few = o.subset(valid)
        if few is not None:  # the rod's part only where the upright is inside the domain
            t = o.take(few, (*rod_dir, *vals_up, *r, valid, b, cost_up, m, gimbal_up, margin_S))
            rod_dir, vals_up, r, (valid, b, cost_up, m, gimbal_up, margin_S) = t[:3], t[3:6], t[6:12], t[12:]
            sub = few if sub is None else (sub[0][few[0]], sub[1])
        rod, gimbal_rod = _rod_angles(o, rod_dir)
        n = (rod[1] < _G_CR[0]) | (rod[1] > _G_CR[1])
        vals_rod, in_rod, cost_rod = _represent(o, o.select(n, _other_rod(*rod), rod), 4, r)
        valid = valid & in_rod & o.not_(n & gimbal_rod)
        if not o.any(valid):
            continue
        d = _less(b, r[0])
        cost = (d * d + cost_up) + cost_rod
        k = (i * 2 + j) * 4 + m * 2 + n
        gimbal = gimbal_up | gimbal_rod
        state, n_sol = o.update(state, n_sol, valid, (cost, k, b, *vals_up, *vals_rod, gimbal, margin_S), sub)
        if not o.is_array and valid:  # one parameter set: list the solution
            found.append((k, (b, *vals_up, *vals_rod), toggle_U or margin_S <= TOGGLE_TOL, gimbal))
    out = _finish(o, p, g, n_sol, state[1], state[2:8], state[8], _singular(o, p, g, state[9]), gather=True)
    out["found"] = found
    return out


def _singular(o, p: Mapping, g: _Poses, margin_S):
    """Whether a found solution is singular: a loop closes at every angle (the upper loop,
    or the tie-rod loop of an in-domain root where the upper loop assembles), the upright
    has no length or no steering arm, or a loop (the chosen root's tie-rod loop) is at a
    toggle.  ``margin_S`` is the chosen root's tie-rod margin."""
    free_S = [o.expand(sub, loop_S.free) & inside & closes for _, inside, closes, loop_S, sub in filter(None, g.roots)]
    return o.or_(g.loop_U.free, *free_S, o.not_(g.has_arm), abs(p["xUprightU"]) <= LENGTH_TOL,
                 g.loop_U.margin <= TOGGLE_TOL, margin_S <= TOGGLE_TOL)


def _finish(o, p: Mapping, g: _Poses, n_sol, chosen, values: tuple, gimbal, singular, gather: bool = False) -> dict:
    """The result of a choice among ``g``'s poses: status, unknowns (``values``, NaN where
    none is found), points and residual.  ``gather``: for arrays, compute the points that move with the
    unknowns only where a solution was found, if that is a small subset (the same values)."""
    found = n_sol > 0
    unknowns = dict(zip(UNKNOWNS, values))
    sub = o.subset(found) if gather else None
    if sub is None:
        pts = _forward(o, p, unknowns, g.trig)
        residual = _residual(o, pts)
    else:  # few elements found a solution: the points that move with the unknowns only there (NaN elsewhere)
        taken = o.take(sub, [*(p[n] for n in _MOVING_PARAMS), *unknowns.values(), *g.trig])
        moving = _moving_points(o, dict(zip(_MOVING_PARAMS, taken)), dict(zip(UNKNOWNS, taken[len(_MOVING_PARAMS):])),
                                taken[-6:])
        residual = o.expand(sub, _residual(o, moving), np.nan)
        pts = {**_fixed_points(o, p, g.trig), **{n: tuple(o.expand(sub, x, np.nan) for x in v)
                                                     for n, v in moving.items()}}
        pts = {n: pts[n] for n in POINTS}
    return {"status": o.where(found, o.where(singular, STATUS_SINGULAR, STATUS_OK), STATUS_INFEASIBLE),
            "unknowns": unknowns, "n_solutions": n_sol, "chosen": chosen, "points": pts,
            "residual": residual, "angles_unique": o.not_(gimbal & found)}


# --------------------------------------------------------------------------------------
# Step 4, reference: every candidate
# --------------------------------------------------------------------------------------


def _kernel(o, p: Mapping, ref: tuple) -> dict:
    """Enumerate every assembly candidate of the paper's linkage for parameters ``p``.

    Candidates are numbered ``k = ((i * 2 + j) * 2 + m) * 2 + n`` over the upper-loop
    root ``i``, the tie-rod-loop root ``j``, the upright's Euler representation ``m``
    and the rod's ``n``.  Returns the candidates' unknowns (shifted towards the domain),
    whether each closes both loops (and is not a repeat), whether it is inside the
    domain, its squared distance to ``ref``, and the loops' diagnostics.
    """
    g = _poses(o, p)
    cands, closes, inside, costs, gimbals = [], [], [], [], []
    for i, _, pose, up, gimbal_up, rod_dir in g.poses:
        b, b_in, _, _, _ = g.roots[i]
        rod, gimbal_rod = _rod_angles(o, rod_dir)
        gimbals.append(gimbal_up | gimbal_rod)
        d = b - ref[0]
        cost_b = d * d
        ups = [_represent(o, t, 1, ref) for t in (up, _other_zyx(*up))]
        rods = [_represent(o, t, 4, ref) for t in (rod, _other_rod(*rod))]
        for m, (vals_up, in_up, cost_up) in enumerate(ups):
            rep_up = (pose & o.not_(gimbal_up)) if m else pose
            cost_up = cost_b + cost_up
            for n, (vals_rod, in_rod, cost_rod) in enumerate(rods):
                cands.append((b, *vals_up, *vals_rod))
                closes.append((rep_up & o.not_(gimbal_rod)) if n else rep_up)
                inside.append(b_in & in_up & in_rod)
                costs.append(cost_up + cost_rod)
    return {"ops": o, "cands": cands, "closes": closes, "inside": inside, "costs": costs,
            "loop_U": g.loop_U, "loops_S": [r[3] for r in g.roots], "gimbals": gimbals,
            "has_arm": g.has_arm, "poses": g}


def _choose(o, p: Mapping, k: dict) -> dict:
    """The reference choice among :func:`_kernel`'s candidates: what :func:`_solve` returns."""
    valid = [c & i for c, i in zip(k["closes"], k["inside"])]
    chosen = o.argmin_valid(k["costs"], valid)
    margin_S = o.choose(chosen // 8, [loop.margin for loop in k["loops_S"]])
    n_sol = o.count(valid)
    values = o.select(n_sol > 0, o.pick(chosen, k["cands"]), _NAN6)
    return _finish(o, p, k["poses"], n_sol, chosen, values, o.choose(chosen // 4, k["gimbals"]),
                   _singular(o, p, k["poses"], margin_S))


def _candidates(k: dict) -> tuple[Array, NDArray[np.bool_]]:
    """A kernel's candidates as arrays: unknowns ``S + (16, 6)`` and in-domain solutions ``S + (16,)``."""
    stack = k["ops"].stack
    cands = np.moveaxis(np.array([stack(c) for c in k["cands"]], dtype=np.float64), (0, 1), (-2, -1))
    return cands, np.moveaxis(stack(k["closes"]) & stack(k["inside"]), 0, -1)


# --------------------------------------------------------------------------------------
# Forward kinematics and the residual of the literal equations
# --------------------------------------------------------------------------------------


def _zyx_matrix(o, a, b, g) -> tuple:
    """Rows of ``rot3D(a, b, g) = rotZ(g) rotY(b) rotX(a)`` in components."""
    (ca, sa), (cb, sb), (cg, sg) = o.cos_sin(a), o.cos_sin(b), o.cos_sin(g)
    return ((cg * cb, cg * sb * sa - sg * ca, cg * sb * ca + sg * sa),
            (sg * cb, sg * sb * sa + cg * ca, sg * sb * ca - cg * sa),
            (-sb, cb * sa, cb * ca))


def _apply(R: tuple, v: V.Vec, t: V.Vec = (0.0, 0.0, 0.0)) -> V.Vec:
    """``R v + t`` for ``R`` given as rows of components."""
    (a, b, c), (d, e, f), (g, h, i) = R
    return (a * v[0] + b * v[1] + c * v[2] + t[0], d * v[0] + e * v[1] + f * v[2] + t[1],
            g * v[0] + h * v[1] + i * v[2] + t[2])


def _forward(o, p: Mapping, u: Mapping, trig: tuple | None = None) -> dict[str, V.Vec]:
    """The paper's global points (section 3.4) from the six unknowns, in components.

    The same chain as :func:`global_points`, written out for speed; a test checks that
    the two agree.  ``trig``: cos and sin of ``alpha_cuc``, ``gamma_cuc`` and ``beta``
    (``(ca, sa, cg, sg, cb, sb)``) if already known.
    """
    trig = trig or (*o.cos_sin(p["alpha_cuc"]), *o.cos_sin(p["gamma_cuc"]), *o.cos_sin(p["beta"]))
    pts = {**_fixed_points(o, p, trig), **_moving_points(o, p, u, trig)}
    return {n: pts[n] for n in POINTS}


def _fixed_points(o, p: Mapping, trig: tuple) -> dict[str, V.Vec]:
    """The points that do not move with the unknowns (the chassis' and the lower arm's);
    ``trig`` as :func:`_forward` takes it."""
    cB, sB = trig[4:]
    return {"UCAinF": (p["txcuc"], p["tycuc"], p["tzcuc"]), "LCAinF": (0.0, 0.0, 0.0),
            "LCAinR": (0.0, p["yLCAinR"], 0.0), "LCAout": (p["xLCAout"] * cB, p["yLCAout"], -p["xLCAout"] * sB),
            "UprightL": (p["txlcu"] * cB, p["tylcu"], -p["txlcu"] * sB), "Rodin": (p["txcr"], p["tycr"], p["tzcr"])}


#: The points :func:`_fixed_points` gives (functions of the parameters alone).
_FIXED = ("UCAinF", "LCAinF", "LCAinR", "LCAout", "UprightL", "Rodin")
#: The parameters :func:`_moving_points` reads (besides the cosines and sines it is given).
_MOVING_PARAMS = ("txcuc", "tycuc", "tzcuc", "xUCAout", "yUCAout", "yUCAinR", "txlcu", "tylcu", "xUprightU",
                  "xRodout", "xUprightS", "yUprightS", "zUprightS", "txcr", "tycr", "tzcr")


def _moving_points(o, p: Mapping, u: Mapping, trig: tuple) -> dict[str, V.Vec]:
    """The points that move with the unknowns: the upper arm's outer ones, the upright's
    (but its base) and the rod's outer end; ``trig`` as :func:`_forward` takes it."""
    ca, sa, cg, sg, cB, sB = trig
    cb, sb = o.cos_sin(u["beta_cuc"])
    # ACUCA's rotation rot3DZXY = rotZ(g) rotX(a) rotY(b): its x and y columns (the
    # upper arm's points have z = 0; UCAinR keeps the x column's 0 * entries, so that it
    # is NaN with the unknowns, as the matrix product is)
    x_uca = (cg * cb - sg * sa * sb, sg * cb + cg * sa * sb, -ca * sb)
    y_uca = (-sg * ca, cg * ca, sa)
    t_uca = (p["txcuc"], p["tycuc"], p["tzcuc"])
    xU, yU, yR = p["xUCAout"], p["yUCAout"], p["yUCAinR"]
    # ACLCA(0, beta, 0, 0, 0, 0) is rotY(beta), with (cB, sB) above
    (a0, a1, a2), r1, (c0, c1, c2) = _zyx_matrix(o, u["alpha_lcu"], u["beta_lcu"], u["gamma_lcu"])
    # ACUpright = ACLCA(0, beta, 0, 0, 0, 0) . ALCUpright(a, b, g, txlcu, tylcu, 0)
    R_cu = ((cB * a0 + sB * c0, cB * a1 + sB * c1, cB * a2 + sB * c2), r1,
            (cB * c0 - sB * a0, cB * c1 - sB * a1, cB * c2 - sB * a2))
    t_cu = (p["txlcu"] * cB, p["tylcu"], -p["txlcu"] * sB)
    xUU, xR = p["xUprightU"], p["xRodout"]
    # the rod's x axis, the first column of rot3D(0, beta_cr, gamma_cr)
    cbr, sbr = o.cos_sin(u["beta_cr"])
    cgr, sgr = o.cos_sin(u["gamma_cr"])
    t_cr = (p["txcr"], p["tycr"], p["tzcr"])
    return {
        "UCAinR": V.add(V.comb(0.0, x_uca, yR, y_uca), t_uca),
        "UCAout": V.add(V.comb(xU, x_uca, yU, y_uca), t_uca),
        "UprightU": (R_cu[0][0] * xUU + t_cu[0], r1[0] * xUU + t_cu[1], R_cu[2][0] * xUU + t_cu[2]),
        "UprightS": _apply(R_cu, (p["xUprightS"], p["yUprightS"], p["zUprightS"]), t_cu),
        "Rodout": (cgr * cbr * xR + t_cr[0], sgr * cbr * xR + t_cr[1], -sbr * xR + t_cr[2]),
    }


def _residual(o, pts: Mapping[str, V.Vec]):
    """Max |equation| over equationsU and equationsS (units)."""
    (u0, u1, u2), (a0, a1, a2) = pts["UprightU"], pts["UCAout"]
    (s0, s1, s2), (r0, r1, r2) = pts["UprightS"], pts["Rodout"]
    return o.amax(abs(u0 - a0), abs(u1 - a1), abs(u2 - a2), abs(s0 - r0), abs(s1 - r1), abs(s2 - r2))


def _principal(angle):
    """Shift angles into ``(-pi, pi]``."""
    return PI - (PI - np.asarray(angle)) % TWO_PI
