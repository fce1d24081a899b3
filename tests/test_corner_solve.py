import os
import re

import numpy as np
import pytest

import dws_nb
from dws_nb.corner import design as D
from dws_nb.corner import metrics as M
from dws_nb.corner import solve as S
from dws_nb.corner import model as corner_model
from dws_nb import _ops as V
from reference import MOVING, least_squares_solver



def preset_grid(name, n_travel=41, n_rack=9):
    rng = D.PRESET_RANGES[name]
    return np.linspace(*rng["travel_mm"], n_travel), np.linspace(*rng["rack_mm"], n_rack)


# ----------------------------------------------------------------------------- invariants


@pytest.mark.parametrize("name", D.PRESETS)
def test_travel_zero_reproduces_the_design(name):
    d = dws_nb.load_preset(name)
    for pose in (S.solve(d, 0.0, 0.0), S.solve(d, np.zeros(3), np.zeros(3))):
        assert np.all(pose.status == "ok")
        for n, p in d.hardpoints.items():
            assert np.max(np.abs(pose.points[n] - p)) < 1e-10, n
        assert np.max(np.abs(pose.lca_angle_rad)) < 1e-13
        assert np.max(np.abs(pose.uca_angle_rad)) < 1e-12
        assert np.max(np.abs(pose.spin_axis - d.spin_axis)) < 1e-13


@pytest.mark.parametrize("name", D.PRESETS)
def test_presets_assemble_over_their_ranges_with_lengths_kept(name):
    d = dws_nb.load_preset(name)
    t, r = preset_grid(name)
    T, R = np.meshgrid(t, r)
    pose = S.solve(d, T, R)
    assert pose.shape == T.shape and np.all(pose.status == "ok")
    assert np.max(pose.residual_mm) < 1e-10  # every link length, rigid distance and the travel target
    P = pose.points
    dist = lambda a, b: np.linalg.norm(a - b, axis=-1)  # noqa: E731
    assert np.max(np.abs(dist(P["tie_outer"], P["tie_inner"]) - np.linalg.norm(d.tie_outer - d.tie_inner))) < 1e-10
    assert np.max(np.abs(dist(P["uca_outer"], P["lca_outer"]) - np.linalg.norm(d.uca_outer - d.lca_outer))) < 1e-10
    assert np.max(np.abs(P["wheel_center"][..., 2] - d.wheel_center[2] - T)) < 1e-9  # the travel target
    assert np.max(np.abs(P["tie_inner"][..., 1] - d.tie_inner[1] - R)) < 1e-12
    for n in ("uca_front", "uca_rear", "lca_front", "lca_rear"):
        assert np.array_equal(P[n], np.broadcast_to(getattr(d, n), T.shape + (3,)))
    assert np.allclose(np.linalg.norm(pose.spin_axis, axis=-1), 1.0, atol=1e-14)


def test_batch_equals_loop():
    d = dws_nb.load_preset("car_sla_front")
    t = np.linspace(-90.0, 90.0, 13)
    r = np.linspace(-50.0, 50.0, 13)[::-1]
    batch = S.solve(d, t, r)
    for k in range(t.size):
        one = S.solve(d, float(t[k]), float(r[k]))
        assert one.status == batch.status[k]
        for n in MOVING + ("damper_outer",):
            np.testing.assert_allclose(one.points[n], batch.points[n][k], atol=1e-11)
        assert one.lca_angle_rad == pytest.approx(batch.lca_angle_rad[k], abs=1e-14)


def test_up_sweep_equals_down_sweep_and_no_jumps():
    d = dws_nb.load_preset("fs_front")
    t = np.linspace(-30.0, 30.0, 121)
    up = S.solve(d, t, 7.5)
    down = S.solve(d, t[::-1], 7.5)
    for n in MOVING:
        assert np.array_equal(up.points[n], down.points[n][::-1])
    steps = np.linalg.norm(np.diff(up.points["tie_outer"], axis=0), axis=-1)
    assert steps.max() < 2.0 * np.median(steps)  # one branch, no jump to the other assembly


def test_shapes_broadcast_and_empty_input():
    d = dws_nb.load_preset("fs_front")
    pose = S.solve(d, np.array([[-10.0], [0.0]]), np.array([-5.0, 0.0, 5.0]))
    assert pose.shape == (2, 3) and pose.points["wheel_center"].shape == (2, 3, 3)
    assert len(pose.message) == 6 and pose.residual_mm.shape == (2, 3)
    empty = S.solve(d, np.zeros(0), 0.0)
    assert empty.shape == (0,) and empty.points["tie_outer"].shape == (0, 3)


def test_inputs_are_not_mutated():
    d = dws_nb.load_preset("fs_front")
    t = np.linspace(-10.0, 10.0, 5)
    keep = t.copy()
    S.solve(d, t, t)
    assert np.array_equal(t, keep)


def test_lca_angle_pose_matches_the_travel_pose():
    d = dws_nb.load_preset("car_sla_front")
    pose = S.solve(d, np.linspace(-80.0, 80.0, 9), 20.0)
    again = S.solve_lca_angle(d, pose.lca_angle_rad, 20.0)
    assert np.allclose(again.travel_mm, pose.travel_mm, atol=1e-9)
    for n in MOVING:
        assert np.max(np.abs(again.points[n] - pose.points[n])) < 1e-12
    # + lca angle is bump
    assert np.all(np.diff(pose.lca_angle_rad) > 0)


# ----------------------------------------------------------------------------- an independent method


@pytest.mark.parametrize("name", D.PRESETS)
def test_least_squares_rigid_body_solve_agrees_to_1e_9_mm(name):
    d = dws_nb.load_preset(name)
    t, r = preset_grid(name, n_travel=21, n_rack=3)
    solve = least_squares_solver(d)
    worst = 0.0
    for rack in r:
        pose = S.solve(d, t, rack)
        x = np.zeros(6)  # continuation outwards from the design, on its branch
        for order in (np.flatnonzero(t >= 0), np.flatnonzero(t < 0)[::-1]):
            x = np.zeros(6)
            for i in order:
                x, P, res = solve(t[i], rack, x)
                assert res < 1e-11
                ours = np.array([pose.points[n][i] for n in MOVING])
                worst = max(worst, float(np.max(np.abs(ours - P))))
    assert worst < 1e-9


# ----------------------------------------------------------------------------- failure paths


def test_bad_inputs_raise():
    d = dws_nb.load_preset("fs_front")
    with pytest.raises(ValueError, match="travel_mm must be finite"):
        S.solve(d, np.nan)
    with pytest.raises(ValueError, match="rack_mm must be a number or an array of numbers"):
        S.solve(d, 0.0, "left")
    with pytest.raises(ValueError, match="travel_mm must be a number"):
        S.solve(d, True)
    with pytest.raises(ValueError, match=r"travel_mm \(3,\) and rack_mm \(2,\) do not broadcast"):
        S.solve(d, np.zeros(3), np.zeros(2))
    with pytest.raises(ValueError, match="design must be a dws_nb Design, got dict"):
        S.solve({}, 0.0)


def _number(text, after):
    return float(re.search(after + r" (-?[0-9.e+-]+) mm", text).group(1))


@pytest.mark.parametrize("name", D.PRESETS)
def test_out_of_reach_travel_says_where_the_limit_is(name):
    d = dws_nb.load_preset(name)
    for target, sign in ((400.0, 1.0), (-400.0, -1.0)):
        r = S.solve(d, target, 0.0)
        assert r.status == "infeasible" and np.isnan(r.residual_mm)
        assert np.all(np.isnan(r.points["wheel_center"])) and np.isnan(r.lca_angle_rad)
        msg = r.message
        assert msg.startswith(f"Infeasible at travel {target:g} mm, rack 0 mm: out of reach")
        assert "toggle" in msg and ("upper loop" in msg or "tie-rod loop" in msg)
        limit = _number(msg, "limited to")
        assert _number(msg, "the target is") == pytest.approx(abs(target - limit), rel=1e-2)
        # the limit is the real one: just inside assembles, just beyond does not
        assert S.solve(d, limit - sign * 0.01, 0.0).status == "ok"
        assert S.solve(d, limit + sign * 0.01, 0.0).status == "infeasible"


def test_rack_beyond_reach_says_the_tie_rod_misses_by_how_much():
    d = dws_nb.load_preset("fs_front")
    r = S.solve(d, 0.0, 400.0)
    assert r.status == "infeasible"
    assert "the tie-rod loop (the tie rod, 335.6 mm long, to the steering arm) cannot close" in r.message
    gap = float(re.search(r"misses by ([0-9.e+]+) mm", r.message).group(1))
    # by hand: with the arms at the design (the first guess for travel 0), tie_outer can only
    # turn about the axis L-U; sample that circle and compare with the tie rod's length
    L, U, T = d.lca_outer, d.uca_outer, d.tie_outer
    e = (U - L) / np.linalg.norm(U - L)
    c = L + np.dot(T - L, e) * e
    g = T - c
    h = np.cross(e, g)
    phi = np.linspace(0.0, 2 * np.pi, 400001)
    circle = c + np.cos(phi)[:, None] * g + np.sin(phi)[:, None] * h
    dists = np.linalg.norm(circle - (d.tie_inner + [0.0, 400.0, 0.0]), axis=1)
    length = np.linalg.norm(T - d.tie_inner)
    expected = max(dists.min() - length, length - dists.max())
    assert gap == pytest.approx(expected, rel=2e-3)


def test_the_two_loops_that_cannot_close_are_named():
    d = dws_nb.load_preset("paper_baseline")
    upper = S.solve_lca_angle(d, -0.75)
    assert upper.status == "infeasible"
    assert upper.message.startswith("Infeasible at lower-arm angle -0.75 rad, rack 0 mm: the upper loop (the upright, "
                                    "120.0 mm between its ball joints, to the upper arm) cannot close; it misses by")
    tie = S.solve_lca_angle(d, 2.6)
    assert tie.status == "infeasible" and "the tie-rod loop (the tie rod, 180.0 mm long" in tie.message


def test_toggle_is_singular_with_undefined_rates():
    d = dws_nb.load_preset("paper_baseline")
    lo, hi = -0.6, -0.75  # assembles at lo, the upper loop cannot close at hi
    assert S.solve_lca_angle(d, lo).status == "ok" and S.solve_lca_angle(d, hi).status == "infeasible"
    for _ in range(80):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if S.solve_lca_angle(d, mid).status == "infeasible" else (mid, hi)
    r = S.solve_lca_angle(d, lo)
    assert r.status == "singular"
    assert "the upper loop is at a toggle" in r.message and "rates per mm of travel are undefined" in r.message
    assert r.residual_mm < 1e-9
    out = M.compute(r)  # the metrics of a singular pose: angles defined, rates NaN with the reason
    assert np.isnan(out["camber_gain_deg_per_mm"]) and np.isnan(out["fvic_y_mm"])
    assert np.isfinite(out["camber_deg"]) and np.isfinite(out["kpi_deg"])
    assert "rates per mm of travel are undefined at a toggle" in out.reasons["camber_gain_deg_per_mm"]


def test_prepared_models_do_not_outlive_their_design():
    import gc
    import weakref

    d = D.mirror(dws_nb.load_preset("fs_front"))
    S.solve(d, 1.0)
    ref = weakref.ref(d)
    assert d in corner_model._MODELS
    del d
    gc.collect()
    assert ref() is None


def _connected_reach(d, rack, sign, step=2e-5):
    """Independently: scan the lower arm's angle from the design outwards at this rack and
    return the travel where the linkage first stops closing or the travel first turns back."""
    theta = np.arange(0.0, sign * 3.2, sign * step)
    p = S.solve_lca_angle(d, theta, rack)
    stop = np.flatnonzero(~p.ok)
    t = p.travel_mm[: stop[0] if stop.size else theta.size]
    back = np.flatnonzero(np.diff(t) * sign <= 0.0)
    return t[: back[0] + 1 if back.size else t.size][-1]


@pytest.mark.parametrize("name, rack", [("paper_baseline", -20.0), ("paper_baseline", 20.0), ("fs_front", 40.0),
                                        ("car_sla_front", -40.0)])
def test_reach_is_the_part_of_the_branch_connected_to_the_design(name, rack):
    """Where the travel folds (turns back, or a loop opens and closes again) the solver stays
    on the part connected to the design: the limit it reports is the first one outwards."""
    d = dws_nb.load_preset(name)
    for sign in (1.0, -1.0):
        msg = S.solve(d, sign * 1000.0, rack).message
        limit = float(re.search(r"(?:limited to|beyond travel) (-?[0-9.]+) mm", msg).group(1))
        assert limit == pytest.approx(_connected_reach(d, rack, sign), abs=0.5)  # sqrt-steep near toggles
    if name == "paper_baseline" and rack < 0:
        # the paper's corner at rack -20: the tie-rod loop opens at 51.36 mm and closes again
        # further on, where the travel reaches 55.8 mm; 53 mm is out of reach on the design's part
        r = S.solve(d, [51.0, 53.0], rack)
        assert r.status.tolist() == ["ok", "infeasible"]
        assert "limited to 51.359 mm" in r.message[1]
        assert r.lca_angle_rad[0] < 0.4


# ----------------------------------------------------------------------------- the reach, checked independently

#: Random designs for the reach check (the issue's fuzz run used 200: DWS_REACH_DESIGNS=200).
REACH_DESIGNS = int(os.environ.get("DWS_REACH_DESIGNS", "20"))
#: Their seed (DWS_REACH_SEED for another draw).
REACH_SEED = int(os.environ.get("DWS_REACH_SEED", "9"))
#: Racks of the check, as fractions of each preset's rack range.
REACH_RACKS = (-1.5, -0.5, 0.0, 0.75, 1.5)
#: The independent scan's step in the lower arm's angle (rad).
SCAN_STEP = 1e-4


def _random_designs(n, seed=REACH_SEED):
    """The presets' hardpoints each moved by up to 30 mm (seeded); designs that fail to load are skipped."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        name = D.PRESETS[i % len(D.PRESETS)]
        data = D.design_to_dict(dws_nb.load_preset(name))
        data["hardpoints"] = {k: (np.asarray(v) + rng.uniform(-30.0, 30.0, 3)).tolist()
                              for k, v in data["hardpoints"].items()}
        try:
            out.append((name, D.design_from_dict(data, source=f"random {i}")))
        except ValueError:
            continue
    return out


def _scan_reach(d, rack):
    """Independently of the solver's reach: scan the lower arm's angle from the design outwards
    each way with solve_lca_angle; the connected run ends at the first sample that does not
    assemble or where the travel stops rising; a loop's end is then bisected on whether the pose
    assembles.  Returns ((theta_lo, travel_lo), (theta_hi, travel_hi)) or None (empty)."""
    ends = []
    for sign in (1.0, -1.0):
        theta = np.arange(0.0, sign * np.pi, sign * SCAN_STEP)
        p = S.solve_lca_angle(d, theta, rack)
        ok, t = p.ok, p.travel_mm
        if not ok[0]:
            return None
        stop = np.flatnonzero(~ok)
        n = stop[0] if stop.size else theta.size
        back = np.flatnonzero(np.diff(t[:n]) * sign <= 0.0)
        if back.size:  # the travel turns back about this sample
            a, b = theta[max(back[0] - 1, 0)], theta[min(back[0] + 1, n - 1)]
        elif not stop.size:
            a = b = theta[-1]
        else:  # a loop stops closing: bisect on whether the pose assembles
            a, bad = theta[n - 1], theta[n]
            for _ in range(45):
                mid = 0.5 * (a + bad)
                a, bad = (mid, bad) if S.solve_lca_angle(d, mid, rack).ok else (a, mid)
            a, b = theta[max(n - 2, 0)], a
        # the travel may still turn back in the last cells: its extremum there, by golden section
        height = lambda x: np.nan_to_num(sign * S.solve_lca_angle(d, x, rack).travel_mm, nan=-np.inf)  # noqa: E731
        lo, hi = a, b
        for _ in range(60):
            x1, x2 = hi - 0.618034 * (hi - lo), lo + 0.618034 * (hi - lo)
            lo, hi = (lo, x2) if height(x1) >= height(x2) else (x1, hi)
        top = max((b, lo, hi), key=height)
        ends.append((top, S.solve_lca_angle(d, top, rack).travel_mm))
    (th_hi, t_hi), (th_lo, t_lo) = ends
    return (th_lo, t_lo), (th_hi, t_hi)


def test_every_travel_of_the_reach_is_solved_and_none_beyond():
    """REACH_DESIGNS random designs x 5 racks: every travel inside the independently scanned
    reach (also within 1e-3 mm of its ends) is solved on it (residual <= 1e-6 mm), every travel
    beyond it (by 1e-3 mm or more) is infeasible with a message that does not claim a loop
    misses where it closes."""
    designs = _random_designs(REACH_DESIGNS)
    assert len(designs) >= REACH_DESIGNS // 2
    checked = outside = 0
    failures = []
    for name, d in designs:
        rack_max = D.PRESET_RANGES[name]["rack_mm"][1]
        for frac in REACH_RACKS:
            rack = frac * rack_max
            case = f"{d.name} (random), rack {rack} mm"
            ref = _scan_reach(d, rack)
            if ref is None:
                r = S.solve(d, np.array([0.0, 10.0, -10.0]), rack)
                if r.ok.any():
                    failures.append(f"{case}: nothing assembles at the design angle, yet {r.status}")
                outside += 3
                continue
            (th_lo, t_lo), (th_hi, t_hi) = ref
            span = t_hi - t_lo
            if span < 1e-6:  # the design angle is an extremum of the travel at this rack (to round-off)
                continue
            inner = np.concatenate([t_lo + span * np.array([0.01, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99]),
                                    [t_lo + 1e-3, t_hi - 1e-3]])
            inner = inner[(inner > t_lo) & (inner < t_hi)]
            p = S.solve(d, inner, rack)
            near_end = (inner - t_lo < 0.01 * span) | (t_hi - inner < 0.01 * span)
            inside = (p.lca_angle_rad >= th_lo - 1e-9) & (p.lca_angle_rad <= th_hi + 1e-9)
            bad = ~p.ok | ((p.status != "ok") & ~near_end) | ~(p.residual_mm <= 1e-6) | ~inside
            failures += [f"{case}: travel {t} in [{t_lo}, {t_hi}]: {msg}" for t, msg in
                         zip(inner[bad], np.array(p.message, dtype=object)[bad])]
            beyond = np.array([t_hi + 1e-3, t_hi + 5.0, t_lo - 1e-3, t_lo - 5.0])
            q = S.solve(d, beyond, rack)
            failures += [f"{case}: travel {t} beyond [{t_lo}, {t_hi}] assembles" for t in beyond[q.ok]]
            failures += [f"{case}: {msg}" for msg in q.message if "misses by" in msg and "design angle" not in msg]
            checked += inner.size
            outside += beyond.size
    print(f"reach check: {len(designs)} designs, {len(REACH_RACKS)} racks, {checked} travels inside, "
          f"{outside} beyond, {len(failures)} failures")
    assert not failures, "\n".join(failures[:20])


def _angles(msg, before):
    return [float(x) for x in re.search(before + r" (-?[0-9.]+)(?: and (-?[0-9.]+))? rad", msg).groups() if x]


def test_a_travel_beyond_a_gap_is_not_connected_and_the_message_says_where():
    """The paper's corner at rack -20: the tie-rod loop opens at 51.36 mm of travel and closes
    again further on, where the design's assembly meets 53 mm: not connected, and the message's
    angles are true (checked with the closed-form pose at given angles)."""
    d = dws_nb.load_preset("paper_baseline")
    r = S.solve(d, 53.0, -20.0)
    assert r.status == "infeasible" and "misses by" not in r.message
    assert r.message.startswith("Infeasible at travel 53 mm, rack -20 mm: not connected to the design position")
    a, b = _angles(r.message, "does not assemble between lower-arm angles")
    (theta,) = _angles(r.message, "at a lower-arm angle of about")
    at = lambda x: S.solve_lca_angle(d, x, -20.0)  # noqa: E731
    assert at(a - 1e-4).status == "ok" and at(b + 1e-4).status == "ok"
    assert not at(np.linspace(a + 1e-4, b - 1e-4, 200)).ok.any()
    assert b < theta and at(theta).travel_mm == pytest.approx(53.0, abs=0.5)
    assert "limited to 51.359 mm" in r.message and "the tie-rod loop reaches a toggle" in r.message


def test_a_travel_beyond_a_fold_is_not_connected_and_the_message_says_where():
    """A random design (the paper's corner moved) whose travel at rack 0 turns back at 59.5 mm and
    meets 60 mm again beyond that fold, the linkage assembling all the way."""
    d = _random_designs(13)[12][1]
    r = S.solve(d, 60.0, 0.0)
    assert r.status == "infeasible"
    (fold,) = _angles(r.message, "the travel turns back at lower-arm angle")
    (theta,) = _angles(r.message, "at a lower-arm angle of about")
    limit = _number(r.message, "limited to")
    at = lambda x: S.solve_lca_angle(d, x, 0.0)  # noqa: E731
    path = at(np.linspace(fold, theta, 400))
    assert path.ok.all()  # assembles all the way from the fold to where it meets 60 mm
    assert path.travel_mm.max() == pytest.approx(60.0, abs=0.5) and path.travel_mm.min() < limit - 0.1
    assert at(fold).travel_mm == pytest.approx(limit, abs=1e-3)
    assert at(fold - 1e-3).travel_mm < limit and at(fold + 1e-3).travel_mm < limit  # a maximum
    assert S.solve(d, limit - 1e-3, 0.0).status == "ok"


def test_issue9_reproducer_d0001_assembles_where_the_old_search_stopped_short():
    """The paper_baseline preset with hardpoints moved by up to 30 mm (shared/repro/d0001):
    the old travel search stopped at lower-arm angle 0.2073 rad and said "beyond travel
    29.139 mm the tie-rod loop cannot close"; the pose exists (closed form at 0.21817 rad)."""
    from pathlib import Path

    d = dws_nb.load_design(Path(__file__).parent / "data" / "d0001_paper_baseline.json")
    direct = S.solve_lca_angle(d, 0.21816538, 10.0)
    assert direct.status == "ok" and float(direct.travel_mm) == pytest.approx(30.0, abs=1e-5)
    pose = dws_nb.solve_corner(d, travel_mm=30.0, rack_mm=10.0)
    assert pose.status == "ok", pose.message
    assert pose.residual_mm <= 1e-6
    assert float(pose.lca_angle_rad) == pytest.approx(0.21816538, abs=1e-6)
    # every travel between the design and the reach's end at this rack assembles
    t = np.linspace(0.0, 30.0, 61)
    many = dws_nb.solve_corner(d, travel_mm=t, rack_mm=10.0)
    assert np.all(many.status == "ok") and np.nanmax(many.residual_mm) <= 1e-6


# ----------------------------------------------------------------------------- the reach over many racks


def _fresh(d):
    m = corner_model.model(d)
    m.reaches.clear()
    m.samples.clear()
    return m


def test_reach_over_many_racks_equals_the_reach_rack_by_rack():
    """Random designs (those of the reach check) at 40 random racks each (up to 1.5 times
    the preset's range, some beyond where the tie rod reaches): the reach of all racks in
    one vectorised call equals each rack's reach found on its own, with a fresh model cache
    (the ends' roots then run one by one in Python floats, not as arrays, and stop at their
    own tolerance): the same kinds (or, where the travel's fold is at the tie-rod toggle
    itself, either name for that end) and samples; a toggle's angle to 1e-12 rad, a fold's to
    1e-6 rad (the travel is flat there), the ends' travels to 1e-5 mm (at a toggle, and at a
    fold next to one, the pose goes like the square root of the distance to the toggle: a
    last-digit difference in a sine there moves it by ~1e-6 mm)."""
    from dws_nb.corner import kinematics as K
    from dws_nb.corner import reach as RE

    rng = np.random.default_rng(21)
    compared = 0
    for name, d in _random_designs(12):
        rack_max = D.PRESET_RANGES[name]["rack_mm"][1]
        racks = rng.uniform(-1.5 * rack_max, 1.5 * rack_max, 40)
        m = _fresh(d)
        together = RE.reach(m, racks)
        for i, rack in enumerate(racks.tolist()):
            m = _fresh(d)
            alone = RE.reach_at(m, rack)
            for key in ("empty", "empty_kind"):
                assert alone[key] == together[key][i], (d.name, rack, key)
            tols = {"gap0": 1e-9}
            for side in ("lo", "hi"):
                kind = alone[f"kind_{side}"]
                if together[f"kind_{side}"][i] != kind:  # only a fold at the tie-rod toggle itself, either name
                    assert {kind, together[f"kind_{side}"][i]} == {K._TIE, K._EXTREMUM}, (d.name, rack, side)
                    assert abs(together[f"theta_{side}"][i] - alone[f"theta_{side}"]) <= 1e-12, (d.name, rack, side)
                tols[f"theta_{side}"] = 1e-6 if kind == K._EXTREMUM else 1e-12
                tols[f"travel_{side}"] = 1e-5
            tols["knot_theta"] = max(tols["theta_lo"], tols["theta_hi"])
            tols["knot_travel"] = max(tols["travel_lo"], tols["travel_hi"])
            for key, tol in tols.items():
                np.testing.assert_allclose(together[key][i], alone[key], rtol=0, atol=tol,
                                           err_msg=f"{d.name}, rack {rack}: {key}")
            inside = (alone["knot_theta"] != alone["theta_lo"]) & (alone["knot_theta"] != alone["theta_hi"])
            np.testing.assert_allclose(together["knot_slope"][i][inside], alone["knot_slope"][inside], rtol=1e-9,
                                       atol=1e-12)  # (the ends' slopes: 0 at a toggle, undefined at a fold)
            compared += 1
    assert compared >= 200


def test_the_shared_upper_loop_gives_the_kinematics_at_each_sample():
    """The reach's side samples broadcast one upper loop per design over the racks: bit for
    bit the kinematics evaluated at each (angle, rack) on its own."""
    from dws_nb.corner import kinematics as K
    from dws_nb.corner import reach as RE
    from dws_nb import _ops as V

    d = dws_nb.load_preset("paper_baseline")
    m = _fresh(d)
    racks = np.linspace(-30.0, 30.0, 7)
    th, mt, vz, gu, tr = RE._side_samples(m, racks)
    rows = np.concatenate([racks, racks])
    with np.errstate(divide="ignore", invalid="ignore"):
        k = K._kinematics(V.ARRAY, m, th.reshape(-1), np.repeat(rows, th.shape[1]))
    assert np.array_equal(mt.reshape(-1), k["margin_t"], equal_nan=True)
    assert np.array_equal(vz.reshape(-1), k["vWz"], equal_nan=True)
    assert np.array_equal(gu.reshape(-1), k["gap_u"], equal_nan=True)
    assert np.array_equal(tr.reshape(-1), k["W"][2] - m.W0[2], equal_nan=True)


def test_random_poses_each_at_its_own_rack_equal_a_loop():
    """300 random (travel, rack) pairs, every rack distinct (a reach each, found together):
    the batch equals one scalar solve per pair (status, angle, points)."""
    d = dws_nb.load_preset("car_sla_front")
    rng = np.random.default_rng(5)
    t, r = rng.uniform(-250.0, 250.0, 300), rng.uniform(-90.0, 90.0, 300)
    _fresh(d)
    batch = S.solve(d, t, r)
    assert 0 < np.count_nonzero(batch.ok) < t.size  # some beyond the reach
    for k in range(0, t.size, 3):
        one = S.solve(d, float(t[k]), float(r[k]))
        assert one.status == batch.status[k] and one.message == batch.message[k]
        assert one.lca_angle_rad == pytest.approx(batch.lca_angle_rad[k], abs=1e-13, nan_ok=True)
        for n in MOVING:
            np.testing.assert_allclose(one.points[n], batch.points[n][k], atol=1e-11)


def test_more_racks_than_the_cache_holds_solve_again_the_same(monkeypatch):
    """More distinct racks than the cache of reaches holds, solved twice, and again with some
    of them cached: the same results each time (the cache used to be emptied under a call's
    feet, and the second call failed with a KeyError)."""
    from dws_nb.corner import reach as RE

    monkeypatch.setattr(RE, "CACHE_RACKS", 50)
    d = dws_nb.load_preset("fs_front")
    m = _fresh(d)
    racks = np.linspace(-40.0, 40.0, 120)
    first = S.solve(d, 5.0, racks)
    assert len(m.reaches) <= RE.CACHE_RACKS
    for order in (slice(None), slice(None, None, -1)):  # again, and again in reverse order
        again = S.solve(d, 5.0, racks[order])
        assert np.array_equal(again.status, first.status[order])
        assert np.array_equal(again.lca_angle_rad, first.lca_angle_rad[order], equal_nan=True)
    mixed = np.concatenate([racks[:30], np.linspace(41.0, 60.0, 40)])  # some cached, some not
    both = S.solve(d, 5.0, mixed)
    assert np.array_equal(both.lca_angle_rad[:30], first.lca_angle_rad[:30], equal_nan=True)
    assert [both.message[i] for i in range(30)] == [first.message[i] for i in range(30)]


# ----------------------------------------------------------------------------- shortcuts of a block


def _bits(a, b):
    a, b = np.asarray(a), np.asarray(b)
    return a.shape == b.shape and np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b))


@pytest.mark.parametrize("name", D.PRESETS)
def test_a_block_with_every_target_inside_equals_one_with_an_out_of_reach_element(name):
    """The block without gathers (every target inside its reach) gives, bit for bit, what the
    general path (gathers of the elements inside) gives for the same elements."""
    d = dws_nb.load_preset(name)
    m = corner_model.model(d)
    t = np.linspace(*D.PRESET_RANGES[name]["travel_mm"], 41)
    for rack in (np.zeros(t.size), np.linspace(*D.PRESET_RANGES[name]["rack_mm"], t.size)):
        inside = S.solve_flat(m, t, rack)
        assert np.all(inside.ok)
        mixed = S.solve_flat(m, np.append(t, 1e4), np.append(rack, rack[-1]))
        assert mixed.status[-1] == "infeasible"
        for key in ("theta", "theta_met", "converged", "fail", "reach", "gap", "limit_theta", "singular"):
            assert _bits(inside._info[key], mixed._info[key][:-1]), key
        for n, p in inside.points.items():
            assert _bits(p, mixed.points[n][:-1]), n
        assert _bits(inside.residual_mm, mixed.residual_mm[:-1])


def test_the_guess_without_folds_equals_the_general_inverse_element_by_element():
    """The array guess returns the Hermite inverse directly where no slope is undefined; the
    scalar path (which always takes the general expression) gives the same bits, and so it
    does next to a fold (a NaN slope)."""
    rng = np.random.default_rng(5)
    n = 200
    T0 = rng.uniform(-10, 10, n)
    T1 = T0 + rng.uniform(0.0, 2.0, n)
    th0 = rng.uniform(-1, 1, n)
    th1 = th0 + rng.uniform(0.0, 0.1, n)
    s0, s1 = rng.uniform(0.001, 0.1, n), rng.uniform(0.001, 0.1, n)
    travel = T0 + rng.uniform(-0.1, 1.1, n) * (T1 - T0)
    T1[:5] = T0[:5]  # clamped knots beyond an end: a cell of no height
    for slopes in ((s0, s1), (np.where(np.arange(n) % 7 == 0, np.nan, s0), np.where(np.arange(n) % 5 == 0, np.nan, s1))):
        with np.errstate(divide="ignore", invalid="ignore"):
            got = S._guess(V.ARRAY, travel, T0, T1, th0, th1, *slopes)
        want = [S._guess(V.SCALAR, *(float(v[i]) for v in (travel, T0, T1, th0, th1, *slopes))) for i in range(n)]
        assert _bits(got, want)


def test_the_status_without_a_singular_pose_equals_the_general_choice():
    d = dws_nb.load_preset("fs_front")
    m = corner_model.model(d)
    theta = np.linspace(-0.3, 0.3, 50)
    k = S._kinematics(V.ARRAY, m, theta, np.zeros(theta.size), full=True)
    conv = np.arange(theta.size) % 3 != 0
    code, kind = S._status(V.ARRAY, k, conv)
    assert not np.any(np.asarray(kind)) and np.array_equal(code, np.where(conv, 0, 1))
    for i in range(theta.size):  # against the scalar path, which always takes the general choice
        ki = {n: float(k[n][i]) for n in ("margin_u", "margin_t", "vWz")}
        c, s = S._status(V.SCALAR, ki, bool(conv[i]))
        assert (c, s) == (code[i], kind[i])


@pytest.mark.parametrize("name", D.PRESETS)
def test_cells_at_the_ends_of_the_reach_in_a_block_equal_a_loop_and_leave_the_others_alone(name):
    """A block whose cells touch no end of the reach skips the ends' steps (None); a block with
    targets in the end cells takes them: each element equals its scalar solve bit for bit, and
    the interior elements do not change when end-cell targets join their block."""
    d = dws_nb.load_preset(name)
    m = corner_model.model(d)
    R = corner_model.reach_at(m, 0.0)
    lo, hi = float(R["travel_lo"]), float(R["travel_hi"])
    KT = R["knot_travel"]
    inner = np.linspace(float(KT[2]), float(KT[-3]), 9)
    ends = np.array([lo + 1e-7 * (hi - lo), lo + 0.3 * (KT[1] - lo), hi - 0.3 * (hi - KT[-2]), hi - 1e-7 * (hi - lo)])
    alone = S.solve_flat(m, inner, np.zeros(inner.size))
    both = S.solve_flat(m, np.concatenate([inner, ends]), np.zeros(inner.size + ends.size))
    assert _bits(alone._info["theta"], both._info["theta"][:inner.size])
    for i, t in enumerate(np.concatenate([inner, ends])):
        one = S.solve(d, float(t), 0.0)
        assert one.status == both.status[i]
        assert _bits(one._info["theta"], both._info["theta"][i]), (i, t)
