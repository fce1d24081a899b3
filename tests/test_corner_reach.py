"""The reach's pieces (dws_nb.corner.reach) on their own: the bracketed root finder, and the
ends it finds on random designs checked against the conditions themselves.  The reach as a
whole (exact against an independent scan, many racks against one) is checked in
test_corner_solve.py."""

import math

import numpy as np
import pytest

from dws_nb import _ops as V
from dws_nb.corner import design as D
from dws_nb.corner import kinematics as K
from dws_nb.corner import reach as RE
from test_corner_solve import _fresh, _random_designs


def _bisect(g, a, b, steps=200):
    """Plain bisection of ``g`` on ``[a, b]`` with ``g(a) > 0 >= g(b)``: the last point where ``g > 0``."""
    for _ in range(steps):
        mid = 0.5 * (a + b)
        if mid in (a, b):
            break
        a, b = (mid, b) if g(mid) > 0.0 else (a, mid)
    return a


#: Test functions on [0, 1], positive at 0, not at 1, with the shapes the reach meets: a
#: smooth root, a margin next to a toggle (linear, then square-root-like), the rate of a
#: fold beside a tie-rod toggle (1 / sqrt), a root at an end, and a flat (cubic) root.
FUNCTIONS = {
    "smooth": lambda x: math.cos(3.0 * x) - 0.3,
    "toggle": lambda x: math.sqrt(max(0.8 - x, 0.0)) - 0.1,
    "fold_by_toggle": lambda x: 0.2 - 1.0 / math.sqrt(1.0 + 1e-9 - x) * x,
    "root_at_end": lambda x: 1.0 - x,
    "flat": lambda x: (0.37 - x) ** 3,
}
#: Steps allowed on each (Illinois regula falsi, before, took 20 for "toggle" and ran out of
#: its 80 steps on "flat", 1e-9 from the root).
MAX_CALLS = {"smooth": 10, "toggle": 14, "fold_by_toggle": 10, "root_at_end": 2, "flat": 60}


@pytest.mark.parametrize("name", FUNCTIONS)
def test_root_brackets_the_root_to_the_tolerance_in_few_steps(name):
    """On each test function, in Python floats and as arrays: the returned point lies where
    the function is positive, within the tolerance of the bisected root; scalar and array
    agree to the tolerance; and it takes few steps (:data:`MAX_CALLS`; a triple root, where
    the interpolation is only linear, the most)."""
    g = FUNCTIONS[name]
    tol = 1e-15
    calls = []

    def counted(x):
        calls.append(x)
        return g(x)

    x, gx = RE._root(V.SCALAR, counted, 0.0, 1.0, g(0.0), g(1.0), tol, 0.0)
    ref = _bisect(g, 0.0, 1.0)
    assert gx == g(x) and gx > 0.0
    assert abs(x - ref) <= 2.0 * tol + 4.0 * math.ulp(ref), (x, ref)
    assert len(calls) <= MAX_CALLS[name]
    garr = np.vectorize(g, otypes=[float])
    xs = np.array([0.0, 0.0])
    with np.errstate(divide="ignore", invalid="ignore"):
        xa, ga = RE._root(V.ARRAY, garr, xs, xs + 1.0, garr(xs), garr(xs + 1.0), tol, 0.0)
    assert np.all(np.abs(xa - x) <= 2.0 * tol + 4.0 * math.ulp(ref)) and np.all(ga > 0.0)


def test_rows_that_are_done_keep_their_root_while_others_go_on():
    """Array rows of different difficulty: each row's root is the one it gets alone."""
    fs = list(FUNCTIONS.values())
    n = len(fs)

    def g(x):
        return np.array([fs[i](float(v)) for i, v in enumerate(x)])

    a, b = np.zeros(n), np.ones(n)
    with np.errstate(divide="ignore", invalid="ignore"):
        xa, ga = RE._root(V.ARRAY, g, a, b, g(a), g(b), 1e-15, 0.0)
    for i, f in enumerate(fs):
        x, gx = RE._root(V.SCALAR, f, 0.0, 1.0, f(0.0), f(1.0), 1e-15, 0.0)
        assert xa[i] == x and ga[i] == gx, i


def test_the_ends_found_on_random_designs_are_roots_of_their_conditions():
    """Random designs (those of the reach check) at several racks: at every end of the reach
    that a loop's toggle makes, the loop closes with a margin above zero at the end (or to
    its resolution) and not a little beyond it; at every fold, the travel at the end is the
    largest (or smallest) of a fine scan about it, to 1e-9 mm."""
    checked = {K._TIE: 0, K._UPPER: 0, K._EXTREMUM: 0}
    for name, d in _random_designs(30):
        rack_max = D.PRESET_RANGES[name]["rack_mm"][1]
        m = _fresh(d)
        for frac in (-1.2, -0.4, 0.0, 0.6, 1.2):
            rack = frac * rack_max
            row = RE.reach_at(m, rack)
            if row["empty"]:
                continue
            for side, sign in (("lo", -1.0), ("hi", 1.0)):
                kind, th = int(row[f"kind_{side}"]), float(row[f"theta_{side}"])
                case = (d.name, rack, side)
                if kind in (K._TIE, K._UPPER):
                    margin = (lambda t: K._tie_margin(V.SCALAR, m, t, rack)) if kind == K._TIE else \
                        (lambda t: K._upper_margin(V.SCALAR, m, t))
                    assert margin(th) > 0.0 or abs(margin(th)) <= 1e-9, case
                    assert not margin(th + sign * 1e-9) > 1e-9, case
                elif kind == K._EXTREMUM:
                    travel = lambda t: K._kinematics(V.SCALAR, m, t, rack)["W"][2]  # noqa: E731
                    scan = [travel(th + sign * s) for s in np.linspace(-1e-4, 1e-4, 201)
                            if K._kinematics(V.SCALAR, m, th + sign * s, rack)["feasible"]]
                    best = max(scan) if sign > 0 else min(scan)
                    assert sign * (best - travel(th)) <= 1e-9, case
                else:
                    continue
                checked[kind] += 1
    assert min(checked.values()) >= 5, checked


def test_remembered_poses_are_the_poses_and_leave_every_reach_as_without_them(monkeypatch):
    """Random designs (those of the reach check) at several racks, one rack at a time (the
    ends' roots and the stretches sampled again run in Python floats, their poses remembered
    per model): every remembered pose is what the kernel gives there, and each reach equals,
    bit for bit, the reach found with nothing remembered."""
    def plain(m, theta, rack):
        k = K._kinematics(V.SCALAR, m, theta, rack)
        return k["margin_t"], k["vWz"], k["gap_u"], k["W"][2] - m.W0[2]

    def reaches(designs):  # each design's reaches at three racks, and its model
        for name, d in designs:
            m = _fresh(d)
            rows = [RE.reach_at(m, frac * D.PRESET_RANGES[name]["rack_mm"][1]) for frac in (-1.2, 0.0, 0.6)]
            yield m, [{k: np.array(row[k]) for k in RE._ROW_KEYS} for row in rows]

    designs = _random_designs(12)
    found = []
    for m, rows in reaches(designs):
        found.extend(rows)
        memo = m.samples["poses"]
        assert 0 < len(memo) <= RE.POSE_MEMO
        for (theta, rack), pose in memo.items():
            assert pose == plain(m, theta, rack)
    monkeypatch.setattr(RE, "_scalar_pose", plain)
    got = []
    for m, rows in reaches(designs):
        got.extend(rows)
        assert "poses" not in m.samples
    for g, w in zip(got, found):
        for k in RE._ROW_KEYS:
            assert g[k].dtype == w[k].dtype and np.array_equal(g[k], w[k], equal_nan=True), k
            if g[k].dtype == np.float64:
                assert np.array_equal(np.nan_to_num(g[k]).view(np.int64), np.nan_to_num(w[k]).view(np.int64)), k
