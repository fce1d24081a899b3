"""Exercises 1-5, on the seed paper's model: tasks and the checks of the students' answers."""

from __future__ import annotations

import itertools
import math
from functools import lru_cache
from typing import Any, Mapping

import numpy as np
from scipy.optimize import minimize_scalar

from .. import paper
from ..geometry import rotX, rotY, rotZ
from .check import CheckResult, _interval, _number, _right, _wrong

# --------------------------------------------------------------------------------------
# Exercise 1: a homogeneous transform by hand
# --------------------------------------------------------------------------------------

#: Where the student builds ``ACUCA``: the upper arm's frame -> chassis (rad, units).
TRANSFORM_TASK: Mapping[str, float] = {
    "alpha_cuc": 0.3, "beta_cuc": -0.2, "gamma_cuc": 0.5, "txcuc": 0.1, "tycuc": -0.4, "tzcuc": 2.0,
}
#: Element-wise tolerance on the student's matrix.
TRANSFORM_TOL = 1e-6

_ROT = {"X": rotX, "Y": rotY, "Z": rotZ}
_ANGLE_OF = {"X": "alpha_cuc", "Y": "beta_cuc", "Z": "gamma_cuc"}


def _rotation(order: str, task: Mapping[str, float], flip_y: bool = False) -> np.ndarray:
    """``rot(order[0]) . rot(order[1]) . rot(order[2])`` with the task's angles."""
    R = np.eye(3)
    for axis in order:
        angle = task[_ANGLE_OF[axis]] * (-1.0 if (flip_y and axis == "Y") else 1.0)
        R = R @ _ROT[axis](angle)
    return R


def check_transform(A: Any) -> CheckResult:
    """Check a hand-built ``ACUCA`` (4x4) at :data:`TRANSFORM_TASK` against the paper's.

    The paper's ``ACUCA = H(rot3DZXY(alpha, beta, gamma), [tx, ty, tz])`` with
    ``rot3DZXY = rotZ(gamma) . rotX(alpha) . rotY(beta)``.  A wrong answer is compared
    with the usual slips (another rotation order, the transpose, rotY's sign, the
    translation in the bottom row or missing, degrees) and the message names the one found.
    """
    if A is None or A is Ellipsis:
        return _wrong("no matrix yet: build A as a 4x4 numpy array.", "start from rotX, rotY, rotZ as printed "
                      "in the paper, multiply them in the order of rot3DZXY, then put the translation in "
                      "the last column.")
    try:
        M = np.asarray(A, dtype=np.float64)
    except (TypeError, ValueError):
        return _wrong(f"A must be a 4x4 array of numbers, got {type(A).__name__}.", "use np.array(...).")
    if M.shape != (4, 4):
        return _wrong(f"A must have shape (4, 4), got {M.shape}.",
                      "a homogeneous transform is [[R, t], [0, 0, 0, 1]] with R 3x3 and t a column of 3.")
    if not np.all(np.isfinite(M)):
        return _wrong("A contains NaN or infinity.", "check every entry.")
    t = TRANSFORM_TASK
    ref = paper.ACUCA(t["alpha_cuc"], t["beta_cuc"], t["gamma_cuc"], t["txcuc"], t["tycuc"], t["tzcuc"])
    if np.allclose(M, ref, rtol=0.0, atol=TRANSFORM_TOL):
        return _right("your matrix equals dws_nb.paper.ACUCA at the task's values: rotZ(gamma).rotX(alpha)."
                      "rotY(beta) in the top-left 3x3 block (the ZXY order the paper uses for the upper arm), "
                      "the pivot UCAinF's position in the last column, and [0, 0, 0, 1] below, so "
                      "A @ [x, y, z, 1] maps a point of the arm into the chassis frame.")
    R, trans = M[:3, :3], M[:3, 3]
    R_ref, t_ref = ref[:3, :3], ref[:3, 3]
    close = lambda a, b: np.allclose(a, b, rtol=0.0, atol=TRANSFORM_TOL)  # noqa: E731
    if not close(M[3], [0.0, 0.0, 0.0, 1.0]):
        if close(M[3, :3], t_ref) or close(M.T, ref):
            return _wrong("the translation is in the bottom row: you built the transpose of the paper's layout.",
                          "the paper acts on column vectors [x, y, z, 1]: R is the top-left 3x3 block, "
                          "t the last column, and the bottom row is [0, 0, 0, 1].")
        return _wrong(f"the bottom row is {np.round(M[3], 4).tolist()}, not [0, 0, 0, 1].",
                      "a homogeneous transform's last row is always [0, 0, 0, 1].")
    if close(R, R_ref):
        if close(trans, 0.0):
            return _wrong("the rotation is right but the translation is missing.",
                          "put [txcuc, tycuc, tzcuc] in the last column: the arm's frame sits at its front pivot.")
        if close(trans, -t_ref):
            return _wrong("the rotation is right but the translation has the wrong sign.",
                          "the last column is the position of the arm frame's origin in the chassis, +[tx, ty, tz].")
        if close(trans, -(R_ref.T @ t_ref)) or close(trans, R_ref @ t_ref):
            return _wrong("the rotation is right but the translation was rotated.",
                          "in [[R, t], [0, 1]] the translation is not multiplied by R: it is [tx, ty, tz].")
        return _wrong(f"the rotation is right but the translation {np.round(trans, 4).tolist()} is not.",
                      "the last column is [txcuc, tycuc, tzcuc] of the task.")
    if close(R, R_ref.T):
        return _wrong("your rotation block is the transpose (the inverse) of the paper's: it maps chassis to arm.",
                      "the paper's ACUCA maps the arm's frame into the chassis; check the sign of each sin term "
                      "against rotX, rotY, rotZ as printed.")
    for order in ("".join(p) for p in itertools.permutations("ZXY")):
        if order != "ZXY" and close(R, _rotation(order, t)):
            return _wrong(f"your rotation is rot{order[0]}.rot{order[1]}.rot{order[2]}: the right rotations "
                          "multiplied in the wrong order.",
                          "the upper arm uses rot3DZXY = rotZ(gamma) . rotX(alpha) . rotY(beta); "
                          "matrix products do not commute.")
    if close(R, _rotation("ZXY", t, flip_y=True)):
        return _wrong("the order is right but rotY has the wrong sign of its sin terms.",
                      "the paper's rotY(beta) is [[cos, 0, sin], [0, 1, 0], [-sin, 0, cos]]: "
                      "sin is + in the first row, unlike rotX and rotZ.")
    deg = {k: (math.degrees(v) if k in _ANGLE_OF.values() else v) for k, v in t.items()}
    if close(R, _rotation("ZXY", deg)):
        return _wrong("you used the angles in degrees.",
                      "numpy's sin and cos take radians; the task's angles are already in radians.")
    if not close(R.T @ R, np.eye(3)):
        return _wrong("your 3x3 block is not a rotation (R^T R is not the identity).",
                      "each of rotX, rotY, rotZ has cos on two diagonal entries, 1 on the third and "
                      "+-sin off the diagonal; a product of rotations is a rotation.")
    return _wrong("your 3x3 block is a rotation, but not rotZ(gamma).rotX(alpha).rotY(beta) at the task's angles.",
                  "check which angle goes with which axis: alpha_cuc about x, beta_cuc about y, gamma_cuc about z.")


# --------------------------------------------------------------------------------------
# Interval exercises (2 and 3): where does the linkage assemble?
# --------------------------------------------------------------------------------------

#: Exercise 2: beta (rad) with every other parameter at Table 2.  Tolerance on each end (rad).
BETA_RANGE_TASK: Mapping[str, Any] = {"parameter": "beta", "params": {}, "tol": 0.01, "unit": "rad"}
#: Exercise 3: xRodout (units, the positive lengths) at Table 2 (beta = -0.4).
TIE_ROD_TASK: Mapping[str, Any] = {"parameter": "xRodout", "params": {}, "tol": 0.01, "unit": "units"}
#: Grid and bisection that locate the ends of an interval (exact to ~1e-10).
_SCAN_POINTS = 4001
_BISECT_STEPS = 50
#: How far outside an end the solver is asked why it fails (in units of the task tolerance).
_WHY_OFFSET = 2.0


def _assembles(name: str, value: float, params: Mapping[str, float]) -> bool:
    return bool(paper.solve_paper(dict(params), **{name: value}).ok)


@lru_cache(maxsize=None)
def _feasible_interval(name: str, params_key: tuple, around: float) -> tuple[float, float]:
    """The interval of ``name`` around ``around`` in which the linkage assembles."""
    params = dict(params_key)
    p = paper.PARAMETER_BY_NAME[name]
    grid = np.linspace(p.low, p.high, _SCAN_POINTS)
    ok = np.asarray(paper.solve_paper(params, **{name: grid}).ok)
    k = int(np.argmin(abs(grid - around)))
    if not ok[k]:
        raise ValueError(f"the linkage does not assemble at {name} = {around}")
    i = k
    while i > 0 and ok[i - 1]:
        i -= 1
    j = k
    while j < grid.size - 1 and ok[j + 1]:
        j += 1

    def edge(inside: float, outside: float) -> float:
        for _ in range(_BISECT_STEPS):
            mid = 0.5 * (inside + outside)
            inside, outside = (mid, outside) if _assembles(name, mid, params) else (inside, mid)
        return inside

    low = grid[i] if i == 0 else edge(grid[i], grid[i - 1])
    high = grid[j] if j == grid.size - 1 else edge(grid[j], grid[j + 1])
    return float(low), float(high)


def _why(name: str, value: float, params: Mapping[str, float]) -> str:
    return paper.solve_paper(dict(params), **{name: value}).message


def _check_interval(task: Mapping[str, Any], low: Any, high: Any, what: str, around: float) -> CheckResult:
    got, bad = _interval(low, high)
    if bad is not None:
        return bad
    lo, hi = got
    name, tol, unit, params = task["parameter"], task["tol"], task["unit"], task["params"]
    ref_lo, ref_hi = _feasible_interval(name, tuple(sorted(params.items())), around)
    step = _WHY_OFFSET * tol
    why_lo = _why(name, ref_lo - step, params)
    why_hi = _why(name, ref_hi + step, params)
    if abs(lo - ref_lo) <= tol and abs(hi - ref_hi) <= tol:
        return _right(f"{what} assembles for {ref_lo:.4f} <= {name} <= {ref_hi:.4f} {unit} (within {tol} of your "
                      f"ends). Just below the low end the solver says: \"{why_lo}\" Just above the high end: "
                      f"\"{why_hi}\"")
    problems, hints = [], []
    if lo < ref_lo - tol:
        problems.append(f"your range starts at {lo:.4f}, but at {name} = {lo:.4f} the linkage does not assemble: "
                        f"\"{_why(name, lo, params)}\"")
        hints.append("raise the low end")
    elif lo > ref_lo + tol:
        witness = 0.5 * (lo + ref_lo)
        problems.append(f"your range starts at {lo:.4f}, but the linkage already assembles at {name} = "
                        f"{witness:.4f} (status {paper.solve_paper(dict(params), **{name: witness}).status}); "
                        "it still closes further down")
        hints.append("lower the low end until solve_paper stops saying 'ok'")
    if hi > ref_hi + tol:
        problems.append(f"your range ends at {hi:.4f}, but at {name} = {hi:.4f} the linkage does not assemble: "
                        f"\"{_why(name, hi, params)}\"")
        hints.append("lower the high end")
    elif hi < ref_hi - tol:
        witness = 0.5 * (hi + ref_hi)
        problems.append(f"your range ends at {hi:.4f}, but the linkage still assembles at {name} = {witness:.4f} "
                        f"(status {paper.solve_paper(dict(params), **{name: witness}).status}); it closes further up")
        hints.append("raise the high end until solve_paper stops saying 'ok'")
    hint = ("; ".join(hints) + f". Scan {name} on a grid finer than {tol} {unit} with "
            f"dws_nb.solve_paper({name}=np.linspace(...)).ok and read off where it changes.")
    text = "; ".join(problems)
    return _wrong(text if text.endswith(('.', '."')) else text + ".", hint)


def check_beta_range(low: Any, high: Any) -> CheckResult:
    """Check the interval of ``beta`` (rad) in which the Table 2 linkage assembles.

    Right when both ends are within ``BETA_RANGE_TASK["tol"]`` (0.01 rad) of the exact
    ends (the interval around Table 2's beta = -0.4).  The message quotes what stops the
    linkage just beyond each end (a loop that cannot close, or angles outside ``cons``).
    """
    return _check_interval(BETA_RANGE_TASK, low, high, "The Table 2 linkage", paper.BASELINE["beta"])


def _tie_rod_reach(params: Mapping[str, float]) -> tuple[float, float]:
    """Shortest and longest distance from Rodin to the circle UprightS sweeps about the
    upright's axis at the chosen pose (units): the tie rod's length must lie between them."""
    r = paper.solve_paper(dict(params))
    P = r.points
    L, U, S = P["UprightL"], P["UprightU"], P["UprightS"]
    a = (U - L) / np.linalg.norm(U - L)
    c = L + np.dot(S - L, a) * a
    rho = float(np.linalg.norm(S - c))
    rodin = np.array([r.params["txcr"], r.params["tycr"], r.params["tzcr"]])
    d = rodin - c
    h = float(np.dot(d, a))
    q = float(np.linalg.norm(d - h * a))
    return math.hypot(h, q - rho), math.hypot(h, q + rho)


def check_tie_rod_range(low: Any, high: Any) -> CheckResult:
    """Check the interval of positive ``xRodout`` (units) that lets Table 2 assemble.

    Right when both ends are within ``TIE_ROD_TASK["tol"]`` (0.01 units) of the exact ends.
    The message explains each end: the tie rod must be at least the shortest distance from
    its inner joint to the circle the steering point UprightS can take about the upright's
    axis, and at most the longest, unless the paper's angle domain cuts in first.
    """
    got, bad = _interval(low, high)
    if bad is not None:
        return bad
    task = TIE_ROD_TASK
    ref_lo, ref_hi = _feasible_interval("xRodout", tuple(sorted(task["params"].items())), paper.BASELINE["xRodout"])
    lo, hi = got
    if hi < 0 and abs(-hi - ref_lo) <= task["tol"] and abs(-lo - ref_hi) <= task["tol"]:
        return _wrong("that is the mirror image of the answer: a negative xRodout puts Rodout on the other side "
                      "of Rodin along the rod's x axis, and the rod turned by pi reaches the same points, "
                      "so the negative range mirrors the positive one.",
                      "the exercise asks for the positive lengths.")
    result = _check_interval(task, lo, hi, "The tie-rod loop at Table 2", paper.BASELINE["xRodout"])
    if not result.ok:
        return result
    dmin, dmax = _tie_rod_reach(task["params"])
    why = (f" Why: at beta = {paper.BASELINE['beta']} the upper loop already fixes the upright's axis, so "
           f"UprightS can only turn on a circle about that axis; Rodin is between {dmin:.4f} and {dmax:.4f} units "
           "from the points of that circle, so a tie rod shorter than the first cannot reach it.")
    if ref_hi < dmax - task["tol"]:
        why += (f" A rod up to {dmax:.4f} would still reach, but beyond {ref_hi:.4f} the upright must turn so "
                "far that its angles leave the paper's domain (cons): the high end is set by the domain, not "
                "by the rod's reach.")
    else:
        why += " A rod longer than the second cannot be folded onto it."
    return _right(result.message + why)


# --------------------------------------------------------------------------------------
# Exercise 4: camber gain
# --------------------------------------------------------------------------------------

#: d(camber)/d(beta) at ``beta`` for two upper arm lengths (units), the rest at Table 2.
CAMBER_TASK: Mapping[str, Any] = {"beta": -0.4, "lengths": (2.0, 1.4), "rel_tol": 0.03, "abs_tol": 0.01}
#: Central-difference step of the reference derivative (rad).
_CAMBER_STEP = 1e-5


def upright_camber(points: Mapping[str, Any]) -> Any:
    """Camber of the upright in the paper's front view (rad): the angle of UprightL -> UprightU
    to the vertical z in the x-z plane, ``atan2(dx, dz)``; **+ = top (U) outboard of L** (x is
    lateral outboard).  ``points`` maps point names to ``(..., 3)`` (paper axes)."""
    d = np.asarray(points["UprightU"]) - np.asarray(points["UprightL"])
    return np.arctan2(d[..., 0], d[..., 2])


def _side_view_angle(points: Mapping[str, Any]) -> Any:
    d = np.asarray(points["UprightU"]) - np.asarray(points["UprightL"])
    return np.arctan2(d[..., 1], d[..., 2])


@lru_cache(maxsize=None)
def _camber_gain(xUCAout: float, beta: float, angle: str = "front") -> float:
    f = upright_camber if angle == "front" else _side_view_angle
    base = paper.solve_paper(xUCAout=xUCAout, beta=beta)
    h = _CAMBER_STEP
    plus = paper.solve_paper(xUCAout=xUCAout, beta=beta + h, previous=base.unknowns)
    minus = paper.solve_paper(xUCAout=xUCAout, beta=beta - h, previous=base.unknowns)
    return float((f(plus.points) - f(minus.points)) / (2.0 * h))


def _check_one_gain(value: Any, length: float) -> CheckResult:
    task = CAMBER_TASK
    name = f"the gain at xUCAout = {length}"
    g, bad = _number(value, name)
    if bad is not None:
        return bad
    ref = _camber_gain(length, task["beta"])
    tol = max(task["abs_tol"], task["rel_tol"] * abs(ref))
    if abs(g - ref) <= tol:
        return _right(f"{name} is {ref:.4f} rad/rad (yours {g:.4f}).")
    if abs(g - math.degrees(ref)) <= math.degrees(tol):
        return _wrong(f"{name}: your {g:.4f} is the right value in degrees per radian.",
                      "measure both angles in radians: the gain is then rad/rad.")
    if abs(g + ref) <= tol:
        return _wrong(f"{name}: your {g:.4f} has the right size but the wrong sign.",
                      "camber is + when the top (UprightU) is outboard (+x) of the base (UprightL); "
                      "atan2(dx, dz) with d = UprightU - UprightL, then (camber(beta + h) - camber(beta - h)) / 2h.")
    if abs(g) <= task["abs_tol"]:
        return _wrong(f"{name}: your {g:.4f} is (almost) zero, but camber does change with beta here.",
                      "evaluate camber at two different betas (beta - h and beta + h) and divide the "
                      "difference by 2h; make sure the two solves really used the two betas.")
    side = _camber_gain(length, task["beta"], "side")
    if abs(side) > 2 * task["abs_tol"] and abs(g - side) <= max(task["abs_tol"], task["rel_tol"] * abs(side)):
        return _wrong(f"{name}: your {g:.4f} is the gain of the side-view (y-z) inclination.",
                      "the front view is the x-z plane (y is longitudinal in the paper's frame): use dx, not dy.")
    if g * ref < 0:
        return _wrong(f"{name}: your {g:.4f} has the wrong sign and size.",
                      "as beta increases the lower arm's outer joint goes down (rebound); work out whether the "
                      "upright's top then moves inboard or outboard, and check your camber's sign rule.")
    return _wrong(f"{name}: your {g:.4f} has the right sign but is {g / ref:.2f} times the right value.",
                  "use a central difference with a small step (about 1e-4 rad) and keep the other parameters "
                  "at Table 2; pass previous= so both solves stay on the same assembly.")


def check_camber_gain(gain_table2: Any, gain_short: Any) -> CheckResult:
    """Check d(camber)/d(beta) (rad/rad) at ``CAMBER_TASK["beta"]`` for the two upper arm
    lengths ``CAMBER_TASK["lengths"]`` (Table 2's 2.0, then a shorter 1.4).

    Camber is :func:`upright_camber` (front view x-z, + = top outboard).  Each value is
    right within 3 % (at least 0.01 rad/rad).  The message names the usual slips: degrees,
    the sign rule, the side view instead of the front view, a rough difference step.
    """
    lengths = CAMBER_TASK["lengths"]
    results = [_check_one_gain(v, L) for v, L in zip((gain_table2, gain_short), lengths)]
    if not all(results):
        bad = [r for r in results if not r.ok]
        return _wrong(" ".join(r.message for r in bad), " ".join(dict.fromkeys(r.hint for r in bad)))
    g0, g1 = (_camber_gain(L, CAMBER_TASK["beta"]) for L in lengths)
    return _right(
        f"both gains are right: {g0:.4f} at xUCAout = {lengths[0]} and {g1:.4f} at {lengths[1]} rad/rad. "
        "They are negative: beta decreasing lifts the lower arm's outer joint (bump), and the upright's top then "
        "moves outboard relative to its base, so camber (+ = top outboard) grows in bump. With the shorter upper arm "
        f"camber changes {abs(g1 / g0):.2f} times as fast: the two arms' outer joints swing on arcs of different "
        "radii, and the upright's inclination follows the difference of their sideways motions. That is the "
        "short-long arm designer's lever. Try a few more lengths: the gain depends on the arms' angles too, so it "
        "is not monotonic in xUCAout (its magnitude is smallest between these two lengths).")


# --------------------------------------------------------------------------------------
# Exercise 5: bump steer
# --------------------------------------------------------------------------------------

#: Tune ``tzcr`` (units) so the steer varies least over ``beta`` in ``betas`` (rad),
#: with ``params`` changed from Table 2 (the steering arm raised).
BUMP_STEER_TASK: Mapping[str, Any] = {
    "params": {"xUprightS": 0.8}, "parameter": "tzcr", "betas": (-0.7, 0.1), "n": 41,
    "tol": 0.02, "spread_tol": 0.01,
}
#: Bounds of the reference optimisation (units), inside which the linkage assembles.
_BUMP_SEARCH = (1.0, 1.6)


def upright_steer(points: Mapping[str, Any]) -> Any:
    """Steer angle of the upright (rad): the heading, about the vertical z, of the steering
    arm, i.e. of UprightS's offset from the upright's L -> U axis, projected on the x-y
    plane: ``atan2(s_y, s_x)``; **+ = counter-clockwise seen from above** (from +z)."""
    L = np.asarray(points["UprightL"])
    a = np.asarray(points["UprightU"]) - L
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    s = np.asarray(points["UprightS"]) - L
    s = s - np.sum(s * a, axis=-1, keepdims=True) * a
    return np.arctan2(s[..., 1], s[..., 0])


def _betas() -> np.ndarray:
    t = BUMP_STEER_TASK
    return np.linspace(t["betas"][0], t["betas"][1], t["n"])


def steer_spread(tzcr: float, params: Mapping[str, float] | None = None) -> tuple[float, str]:
    """Max minus min of :func:`upright_steer` (rad) over the task's beta range, on the branch
    followed from its first beta, with ``tzcr`` and ``params`` (default: the task's).

    Returns ``(spread, why)``: NaN and the solver's message where the linkage does not
    assemble somewhere in the range, else ``(spread, "")``.
    """
    params = dict(BUMP_STEER_TASK["params"] if params is None else params, tzcr=float(tzcr))
    betas = _betas()
    tracked, counts = paper.track_paper(betas, params)
    if np.any(counts == 0):
        k = int(np.flatnonzero(counts == 0)[0])
        return math.nan, (f"at beta = {betas[k]:.3f}: " + paper.solve_paper(params, beta=float(betas[k])).message)
    r = paper.solve_paper(params, beta=betas, previous=tracked)
    return float(np.ptp(upright_steer(r.points))), ""


@lru_cache(maxsize=None)
def _bump_optimum() -> tuple[float, float]:
    res = minimize_scalar(lambda z: steer_spread(z)[0], bounds=_BUMP_SEARCH, method="bounded",
                          options={"xatol": 1e-6})
    return float(res.x), float(res.fun)


def check_bump_steer(tzcr: Any) -> CheckResult:
    """Check a tie rod inner height ``tzcr`` (units) that minimises the bump steer of
    :data:`BUMP_STEER_TASK`: the spread of :func:`upright_steer` over beta in [-0.7, 0.1].

    Right when ``tzcr`` is within 0.02 units of scipy's optimum, or its spread is within
    0.01 rad of the optimal spread.
    """
    task = BUMP_STEER_TASK
    z, bad = _number(tzcr, "tzcr")
    if bad is not None:
        return bad
    z_opt, s_opt = _bump_optimum()
    spread, why = steer_spread(z)
    if math.isnan(spread):
        return _wrong(f"with tzcr = {z:.4f} the linkage does not assemble over the whole range, {why}",
                      "stay where the linkage assembles for every beta of the range; the baseline 1.0 does.")
    deg = math.degrees
    if abs(z - z_opt) <= task["tol"] or spread <= s_opt + task["spread_tol"]:
        return _right(f"tzcr = {z:.4f} gives a steer spread of {spread:.4f} rad ({deg(spread):.2f} deg) over the "
                      f"range; the optimum is tzcr = {z_opt:.4f} with {s_opt:.4f} rad ({deg(s_opt):.2f} deg), down "
                      f"from {steer_spread(paper.BASELINE['tzcr'])[0]:.3f} rad at Table 2's tzcr = "
                      f"{paper.BASELINE['tzcr']}. Raising the steering arm (xUprightS = 0.8) raised the arc its end "
                      "follows; the tie rod's inner joint must rise with it so the rod swings on nearly the same "
                      "arc and neither pushes nor pulls the steering arm as the wheel moves.")
    direction = "raise" if z < z_opt else "lower"
    return _wrong(f"with tzcr = {z:.4f} the steer still varies by {spread:.4f} rad ({deg(spread):.2f} deg) over the "
                  f"range; a better tzcr brings that below {s_opt + task['spread_tol']:.3f} rad.",
                  f"{direction} tzcr: plot upright_steer against beta, or scan tzcr and watch steer_spread fall.")
