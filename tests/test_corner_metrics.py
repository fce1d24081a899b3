import dataclasses
import math

import numpy as np
import pytest

import dws_nb
from dws_nb.corner import design as D
from dws_nb.corner import metrics as M
from dws_nb.corner import solve as S


def corner(**points):
    """A plain left corner; keyword points override."""
    base = dict(
        name="simple", loaded_radius=300.0,
        lca_front=[200.0, 300.0, 140.0], lca_rear=[-200.0, 300.0, 160.0], lca_outer=[0.0, 700.0, 150.0],
        uca_front=[150.0, 420.0, 430.0], uca_rear=[-200.0, 420.0, 440.0], uca_outer=[-30.0, 660.0, 450.0],
        tie_inner=[120.0, 330.0, 200.0], tie_outer=[120.0, 690.0, 210.0],
        wheel_center=[0.0, 760.0, 300.0], spindle_point=[0.0, 700.0, 300.0],
    )
    base.update(points)
    return D.Design(**base)


def test_hand_computed_static_steering_axis_outputs():
    """L = (0, 700, 150), U = (-30, 660, 450): L->U = (-30, -40, 300); the wheel upright, r = 300,
    W = (0, 760, 300), so C = (0, 760, 0) and the ground is z = 0."""
    m = dws_nb.design_metrics(corner())
    assert m["camber_deg"] == pytest.approx(0.0, abs=1e-12) and m["toe_deg"] == pytest.approx(0.0, abs=1e-12)
    assert m["caster_deg"] == pytest.approx(math.degrees(math.atan(30 / 300)), abs=1e-12)  # 5.7106
    assert m["kpi_deg"] == pytest.approx(math.degrees(math.atan(40 / 300)), abs=1e-12)  # 7.5946
    # G = L + (0 - 150)/300 (L->U) = (15, 720, 0); A_w = L + (300 - 150)/300 (L->U) = (-15, 680, 300)
    assert m["scrub_radius_mm"] == pytest.approx(760 - 720, abs=1e-10)  # G inboard of C: +
    assert m["caster_offset_ground_mm"] == pytest.approx(15.0, abs=1e-10)  # G ahead of C: +
    assert m["mechanical_trail_mm"] == pytest.approx(15.0 * math.cos(math.atan(0.1)), abs=1e-10)  # 14.9256
    assert m["kingpin_offset_wc_mm"] == pytest.approx(760 - 680, abs=1e-10)
    assert m["hub_offset_mm"] == pytest.approx(0.0 - -15.0, abs=1e-10)  # W ahead of the axis: +
    assert m["track_change_mm"] == pytest.approx(0.0, abs=1e-12)
    assert m["wheelbase_change_mm"] == pytest.approx(0.0, abs=1e-12)
    # zero camber and toe put C in the planes x = W_x and y = W_y: there the kinematic roll
    # centre is on the line C -> FVIC and anti-dive's slope is that of C -> SVIC
    C = S.solve(corner()).contact_patch
    assert C == pytest.approx([0.0, 760.0, 0.0], abs=1e-12)
    rc = C[2] - C[1] * (m["fvic_z_mm"] - C[2]) / (m["fvic_y_mm"] - C[1])
    assert m["roll_center_z_mm"] == pytest.approx(rc, abs=1e-9)
    d = dataclasses.replace(corner(), vehicle=D.Vehicle(wheelbase=2000.0, cg_height=500.0, front_brake_fraction=0.6))
    slope = (m["svic_z_mm"] - C[2]) / (C[0] - m["svic_x_mm"])
    assert dws_nb.design_metrics(d)["anti_dive_pct"] == pytest.approx(100.0 * 0.6 * 2000.0 / 500.0 * slope, abs=1e-9)


def test_hand_computed_camber_toe_and_contact_patch():
    # spin axis turned: toe-in 2 deg (front of the wheel towards the centreline) and camber -3 deg
    toe, camber = math.radians(2.0), math.radians(-3.0)
    a = np.array([math.sin(toe) * math.cos(camber), math.cos(toe) * math.cos(camber), -math.sin(camber)])
    W = np.array([0.0, 760.0, 300.0])
    d = corner(spindle_point=W - 60.0 * a)
    m = dws_nb.design_metrics(d)
    assert m["camber_deg"] == pytest.approx(-3.0, abs=1e-12)
    assert m["toe_deg"] == pytest.approx(2.0, abs=1e-12)
    pose = S.solve(d)
    down = np.array([0, 0, -1.0]) + a[2] * a
    assert pose.contact_patch == pytest.approx(W + 300.0 * down / np.linalg.norm(down), abs=1e-12)
    r = dws_nb.design_metrics(D.mirror(d))  # the same wheel on the right: same camber and toe
    assert r["camber_deg"] == pytest.approx(-3.0, abs=1e-12) and r["toe_deg"] == pytest.approx(2.0, abs=1e-12)


def test_equal_parallel_arms_keep_camber_constant_and_the_ic_is_at_infinity():
    """A parallelogram in front view with a vertical steering axis: the upright translates in
    front view, whatever the tie rod does, so camber never changes."""
    a = np.array([0.0, math.cos(math.radians(1.5)), math.sin(math.radians(1.5))])  # camber -1.5 deg
    d = corner(lca_front=[200.0, 300.0, 150.0], lca_rear=[-200.0, 300.0, 150.0], lca_outer=[0.0, 700.0, 150.0],
               uca_front=[150.0, 300.0, 450.0], uca_rear=[-200.0, 300.0, 450.0], uca_outer=[0.0, 700.0, 450.0],
               spindle_point=np.array([0.0, 760.0, 300.0]) - 60.0 * a)
    t = np.linspace(-60.0, 60.0, 25)
    tab = dws_nb.sweep(d, t, [-20.0, 0.0, 20.0])
    assert np.all(tab["status"] == "ok")
    assert np.max(np.abs(tab["camber_deg"] + 1.5)) < 1e-12
    assert np.max(np.abs(tab["camber_gain_deg_per_mm"])) < 1e-13
    assert np.max(np.abs(tab["kpi_deg"])) < 1e-12
    for k in ("fvic_y_mm", "fvic_z_mm", "fvsa_mm", "roll_center_planes_z_mm"):
        assert np.all(np.isnan(tab[k])), k
    assert "front-view instant centre is at infinity" in tab.reasons["fvsa_mm"]
    assert "arm planes are parallel" in tab.reasons["roll_center_planes_z_mm"]
    assert "fvic_y_mm, fvic_z_mm, fvsa_mm undefined: the front-view instant centre is at infinity" in tab["message"][0]
    rows = tab.rows()
    assert rows[0]["fvsa_mm"] is None and rows[0]["status"] == "ok"  # null in JSON, never a huge number


def test_three_link_parallelogram_keeps_camber_and_toe_constant():
    """Arms and tie rod all equal and parallel in a spatial parallelogram with an inclined
    steering axis: the upright only translates."""
    lf, lr, L = np.array([200.0, 300.0, 140.0]), np.array([-200.0, 300.0, 160.0]), np.array([0.0, 700.0, 150.0])
    off_u = np.array([-30.0, -40.0, 300.0])  # U - L = uca_front - lca_front = uca_rear - lca_rear
    T = np.array([120.0, 690.0, 210.0])
    k = (lr - lf) / np.linalg.norm(lr - lf)
    c = lf + np.dot(L - lf, k) * k  # the centre of L's circle
    d = corner(uca_front=lf + off_u, uca_rear=lr + off_u, uca_outer=L + off_u, tie_outer=T, tie_inner=c + (T - L))
    tab = dws_nb.sweep(d, np.linspace(-60.0, 60.0, 13), 0.0)
    assert np.all(tab["status"] == "ok")
    assert np.max(np.abs(tab["camber_deg"])) < 1e-11 and np.max(np.abs(tab["toe_deg"])) < 1e-11
    assert np.max(np.abs(tab["bump_steer_deg_per_mm"])) < 1e-12
    assert np.max(np.abs(tab["kpi_deg"] - math.degrees(math.atan(40 / 300)))) < 1e-11


def planar_corner(tie_dz=0.0):
    """Both arm axes along x: the upright's bump motion is a rotation about the line through the
    front-view IC parallel to x.  The tie rod lies in the plane x = 70 and points at that IC."""
    lf, lr, L = np.array([150.0, 200.0, 100.0]), np.array([-150.0, 200.0, 100.0]), np.array([0.0, 600.0, 120.0])
    uf, ur, U = np.array([150.0, 280.0, 330.0]), np.array([-150.0, 280.0, 330.0]), np.array([0.0, 570.0, 380.0])
    # front-view IC: where the lines lca pivot -> L and uca pivot -> U cross (YZ)
    p, q = L[1:] - lf[1:], U[1:] - uf[1:]
    s = np.linalg.solve(np.array([p, -q]).T, uf[1:] - lf[1:])
    ic = lf[1:] + s[0] * p
    T = np.array([70.0, 580.0, 200.0])
    u = (ic - T[1:]) / np.linalg.norm(ic - T[1:])
    tie_inner = np.r_[70.0, T[1:] + 350.0 * u] + [0.0, 0.0, tie_dz]
    return corner(lca_front=lf, lca_rear=lr, lca_outer=L, uca_front=uf, uca_rear=ur, uca_outer=U, tie_outer=T,
                  tie_inner=tie_inner, wheel_center=[0.0, 640.0, 260.0], spindle_point=[0.0, 590.0, 260.0],
                  loaded_radius=260.0), ic


def test_tie_rod_on_the_instant_axis_gives_no_bump_steer_to_first_order():
    d, ic = planar_corner()
    m = dws_nb.design_metrics(d)
    assert abs(m["bump_steer_deg_per_mm"]) < 1e-14
    toe = dws_nb.sweep(d, [-2.0, -1.0, 1.0, 2.0])["toe_deg"]
    assert np.max(np.abs(toe)) < 1e-4  # second order only: toe(2 h) ~ 4 toe(h)
    assert toe[3] / toe[2] == pytest.approx(4.0, rel=0.1) and toe[0] / toe[1] == pytest.approx(4.0, rel=0.1)
    # the velocity pole is the arm lines' IC, so the two roll centres agree
    assert m["fvic_y_mm"] == pytest.approx(ic[0], abs=1e-8) and m["fvic_z_mm"] == pytest.approx(ic[1], abs=1e-8)
    assert m["roll_center_z_mm"] == pytest.approx(m["roll_center_planes_z_mm"], abs=1e-9)
    off, _ = planar_corner(tie_dz=5.0)  # off the axis: bump steer of first order
    assert abs(dws_nb.design_metrics(off)["bump_steer_deg_per_mm"]) > 1e-3


@pytest.mark.parametrize("name", ["fs_front", "car_sla_front"])
def test_tie_rod_through_the_arm_plane_axis_makes_the_motion_a_rotation_about_it(name):
    """In 3D: with the tie rod's line crossing the arm-plane instant axis, the upright's bump
    motion is the rotation about that axis, so the velocity pole (kinematic IC) is the arm-plane
    IC and the kinematic roll centre is the geometric one."""
    d = dws_nb.load_preset(name)
    nu = np.cross(d.uca_rear - d.uca_front, d.uca_outer - d.uca_front)
    nl = np.cross(d.lca_rear - d.lca_front, d.lca_outer - d.lca_front)
    x = d.tie_outer[0]
    A = np.array([[nu[1], nu[2]], [nl[1], nl[2]]])
    y, z = np.linalg.solve(A, [nu @ d.uca_front - nu[0] * x, nl @ d.lca_front - nl[0] * x])
    Q = np.array([x, y, z])  # on both arm planes
    u = (Q - d.tie_outer) / np.linalg.norm(Q - d.tie_outer)
    e = dataclasses.replace(d, tie_inner=d.tie_outer + np.linalg.norm(d.tie_outer - d.tie_inner) * u)
    m = dws_nb.design_metrics(e)
    assert m["roll_center_z_mm"] == pytest.approx(m["roll_center_planes_z_mm"], abs=1e-8)
    assert dws_nb.design_metrics(d)["roll_center_z_mm"] != pytest.approx(m["roll_center_planes_z_mm"], abs=1e-3)


@pytest.mark.parametrize("name", D.PRESETS)
def test_mirror_symmetry(name):
    left = dws_nb.load_preset(name)
    right = D.mirror(left)
    rng = D.PRESET_RANGES[name]
    t = np.linspace(*rng["travel_mm"], 9)
    r = np.linspace(*rng["rack_mm"], 5)
    L = dws_nb.sweep(left, t, r)
    R = dws_nb.sweep(right, t, -r)  # the rack moving outboard on both sides
    for k in M.output_keys(left):
        want = -L[k] if k == "fvic_y_mm" else L[k]  # absolute y flips; every other output is side-relative
        np.testing.assert_allclose(R[k], want, atol=1e-9, rtol=1e-12, equal_nan=True, err_msg=k)


def test_outputs_absent_without_their_data():
    paper = dws_nb.load_preset("paper_baseline")
    keys = M.output_keys(paper)
    assert "anti_dive_pct" not in keys and "damper_length_mm" not in keys and "wheel_rate_n_per_mm" not in keys
    assert set(dws_nb.design_metrics(paper)) == set(keys)
    fs = dws_nb.load_preset("fs_front")
    rear_only = ("anti_squat_pct", "anti_lift_pct")
    assert M.output_keys(fs) == tuple(k for k in M.OUTPUT_KEYS if k not in rear_only)  # CONVENTIONS' order
    no_spring = dataclasses.replace(fs, vehicle=D.Vehicle(wheelbase=1550.0, cg_height=300.0, front_brake_fraction=0.6))
    assert "wheel_rate_n_per_mm" not in M.output_keys(no_spring) and "motion_ratio" in M.output_keys(no_spring)


def test_axis_parallel_to_the_ground_is_undefined_with_a_reason():
    d = corner(uca_front=[150.0, 300.0, 200.0], uca_rear=[-150.0, 300.0, 200.0], uca_outer=[0.0, 450.0, 300.0],
               lca_front=[150.0, 200.0, 100.0], lca_rear=[-150.0, 200.0, 100.0], lca_outer=[0.0, 600.0, 300.0],
               tie_inner=[100.0, 250.0, 250.0], tie_outer=[100.0, 550.0, 300.0], wheel_center=[0.0, 650.0, 250.0],
               spindle_point=[0.0, 600.0, 250.0], loaded_radius=250.0)
    m = dws_nb.design_metrics(d)
    for k in ("scrub_radius_mm", "kingpin_offset_wc_mm", "caster_offset_ground_mm", "mechanical_trail_mm",
              "hub_offset_mm"):
        assert math.isnan(m[k]) and "steering axis is parallel to the ground" in m.reasons[k]
    assert m["kpi_deg"] == pytest.approx(90.0)
    assert "scrub_radius_mm, kingpin_offset_wc_mm" in m.note()


# ----------------------------------------------------------------------------- rates


def upright_frame(P):
    """Origin and rows (e, g, h) of the upright frame from solved points (..., 3)."""
    L, U, T = P["lca_outer"], P["uca_outer"], P["tie_outer"]
    e = (U - L) / np.linalg.norm(U - L, axis=-1, keepdims=True)
    q = T - L
    q = q - np.sum(q * e, axis=-1, keepdims=True) * e
    g = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return L, np.stack([e, g, np.cross(e, g)], axis=-2)


def fd_velocity(d, travel, rack, point, h=1e-3):
    """Central difference (step h mm of travel) of the upright-fixed point at ``point``."""
    L0, F0 = upright_frame(S.solve(d, travel, rack).points)
    q = np.einsum("...ij,...j->...i", F0, point - L0)
    out = []
    for s in (h, -h):
        L, F = upright_frame(S.solve(d, travel + s, rack).points)
        out.append(L + np.einsum("...ji,...j->...i", F, q))
    return (out[0] - out[1]) / (2 * h)


def pole(P1, v1, P2, v2, i, j):
    """Velocity pole of a planar rigid motion from two points' (components i, j) velocities."""
    A = np.array([[v1[i], v1[j]], [v2[i], v2[j]]])
    b = np.array([v1[i] * P1[i] + v1[j] * P1[j], v2[i] * P2[i] + v2[j] * P2[j]])
    return np.linalg.solve(A, b)


@pytest.mark.parametrize("name", D.PRESETS)
def test_rates_against_central_differences_of_the_exact_solver(name):
    d = dws_nb.load_preset(name)
    h = 1e-3  # mm: truncation ~ h^2 f''' ~ 1e-9, round-off ~ 1e-13 / h = 1e-10
    t = np.linspace(*D.PRESET_RANGES[name]["travel_mm"], 7)
    for rack in (D.PRESET_RANGES[name]["rack_mm"][0], 0.0):
        m0 = M.compute(S.solve(d, t, rack))
        mp, mm = M.compute(S.solve(d, t + h, rack)), M.compute(S.solve(d, t - h, rack))
        fd = lambda k: (mp[k] - mm[k]) / (2 * h)  # noqa: E731
        np.testing.assert_allclose(m0["camber_gain_deg_per_mm"], fd("camber_deg"), atol=1e-8)
        np.testing.assert_allclose(m0["bump_steer_deg_per_mm"], fd("toe_deg"), atol=1e-8)
        if d.has_damper:
            np.testing.assert_allclose(m0["motion_ratio"], -fd("damper_length_mm"), atol=1e-8)
            np.testing.assert_allclose(m0["wheel_rate_n_per_mm"],
                                       d.vehicle.spring_rate_n_per_mm * m0["motion_ratio"] ** 2)
        assert np.all(np.isfinite(fd("track_change_mm")))
    # velocity poles and roll centre from finite-difference velocities of upright-fixed points
    for travel, rack in ((0.0, 0.0), (t[1], 5.0), (t[-2], -5.0)):
        pose = S.solve(d, travel, rack)
        m = M.compute(pose)
        C, W = pose.contact_patch, pose.points["wheel_center"]
        vC = fd_velocity(d, travel, rack, C)
        z_g = S.model(d).C0[2]
        assert m["roll_center_z_mm"] == pytest.approx(C[2] + C[1] * vC[1] / vC[2] - z_g, abs=1e-5)
        P2 = W + [0.0, 0.0, 100.0]
        fv = pole(W, fd_velocity(d, travel, rack, W), P2, fd_velocity(d, travel, rack, P2), 1, 2)
        assert [m["fvic_y_mm"], m["fvic_z_mm"]] == pytest.approx(fv, rel=1e-6, abs=1e-4)
        if np.isfinite(m["svic_x_mm"]):
            P3 = W + [100.0, 0.0, 0.0]
            sv = pole(W, fd_velocity(d, travel, rack, W), P3, fd_velocity(d, travel, rack, P3), 0, 2)
            assert [m["svic_x_mm"], m["svic_z_mm"]] == pytest.approx(sv, rel=1e-5, abs=1e-3)
        if "anti_dive_pct" in m:
            veh = d.vehicle
            want = 100.0 * veh.front_brake_fraction * veh.wheelbase / veh.cg_height * vC[0] / vC[2]
            assert m["anti_dive_pct"] == pytest.approx(want, abs=1e-5)


@pytest.mark.parametrize("name", D.PRESETS)
def test_the_outputs_agree_with_each_other(name):
    d = dws_nb.load_preset(name)
    t = np.linspace(*D.PRESET_RANGES[name]["travel_mm"], 9)
    pose = S.solve(d, t, 3.0)
    m = M.compute(pose)
    C = pose.contact_patch
    z_g = S.model(d).C0[2]
    # (in 3D, with camber and toe, C is off the planes x = W_x and y = W_y of the instant centres,
    # so the roll centre and anti-dive are only close to the lines through them: checked exactly
    # for a corner with C in those planes in test_hand_computed_static_steering_axis_outputs)
    rc = C[:, 2] + (0.0 - C[:, 1]) * (m["fvic_z_mm"] - C[:, 2]) / (m["fvic_y_mm"] - C[:, 1]) - z_g
    np.testing.assert_allclose(m["roll_center_z_mm"], rc, atol=0.5)
    # swing arms: distances with their signs
    np.testing.assert_allclose(np.abs(m["fvsa_mm"]), np.hypot(m["fvic_y_mm"] - C[:, 1], m["fvic_z_mm"] - C[:, 2]))
    np.testing.assert_allclose(m["mechanical_trail_mm"],
                               m["caster_offset_ground_mm"] * np.cos(np.radians(m["caster_deg"])))
    if name != "paper_baseline":  # the real corners: IC inboard of and behind the wheel
        assert np.all(m["fvsa_mm"] > 0) and np.all(m["fvic_y_mm"] < C[:, 1])
        assert np.all(m["svsa_mm"] > 0) and np.all(m["svic_x_mm"] < C[:, 0])
        assert np.all(np.diff(m["camber_deg"]) < 0)  # camber goes negative in bump
        assert np.all(m["motion_ratio"] > 0)


def test_scalar_equals_array():
    d = dws_nb.load_preset("fs_front")
    t = np.array([-25.0, -3.0, 0.0, 17.0])
    batch = M.compute(S.solve(d, t, 4.0))
    for k, x in enumerate(t):
        one = M.compute(S.solve(d, float(x), 4.0))
        for key in batch:
            assert one[key] == pytest.approx(batch[key][k], abs=1e-10, nan_ok=True), key


def test_infeasible_pose_gives_nan_outputs():
    d = dws_nb.load_preset("fs_front")
    m = M.compute(S.solve(d, 500.0))
    assert all(math.isnan(v) for v in m.values())
    mm = M.compute(S.solve(d, [0.0, 500.0]))
    assert all(np.isfinite(v[0]) and np.isnan(v[1]) for v in mm.values())


def test_steering_axis_helper():
    out = M.steering_axis([[0.0, 700.0, 150.0]], [[-30.0, 660.0, 450.0]])
    assert out["caster_deg"][0] == pytest.approx(5.710593137499643)
    assert out["kpi_deg"][0] == pytest.approx(7.594643368591445)
    right = M.steering_axis([0.0, -700.0, 150.0], [-30.0, -660.0, 450.0], side=-1)
    assert right["kpi_deg"] == pytest.approx(7.594643368591445)
    with pytest.raises(ValueError, match=r"must have shape \(\.\.\., 3\)"):
        M.steering_axis([1.0, 2.0], [1.0, 2.0, 3.0])


# ---- rear corners: a toe link fixed to the chassis, anti-squat and anti-lift -------------------


def _rear():
    """The shipped FS rear corner (rear-left, vehicle data: RWD, front brake fraction 0.65)."""
    return dws_nb.load_axle_preset("fs_rear_axle").left


def _upright_point_velocity(d, p0, travel, step=1e-3):
    """Central-difference velocity per mm of travel of the upright-fixed point that is at
    ``p0`` at the design position, from the exact solver's lca_outer, uca_outer, tie_outer."""
    def frame(pts):
        L, U, T = (pts[n] for n in ("lca_outer", "uca_outer", "tie_outer"))
        e = (U - L) / np.linalg.norm(U - L)
        g = T - L - np.dot(T - L, e) * e
        g /= np.linalg.norm(g)
        return L, np.array([e, g, np.cross(e, g)])
    L0, F0 = frame({n: getattr(d, n) for n in ("lca_outer", "uca_outer", "tie_outer")})
    local = F0 @ (np.asarray(p0) - L0)
    at = []
    for t in (travel - step, travel + step):
        L, F = frame(S.solve(d, t).points)
        at.append(L + F.T @ local)
    return (at[1] - at[0]) / (2 * step)


def test_a_rear_corners_toe_link_does_not_move_with_the_rack():
    d = _rear()
    assert d.is_rear and d.axle == "rear" and not dws_nb.load_preset("fs_front").is_rear
    t = np.linspace(-30.0, 30.0, 7)
    p0, p1 = S.solve(d, t, 0.0), S.solve(d, t, 25.0)
    assert np.all(p1.ok) and np.nanmax(p1.residual_mm) < 1e-9
    for name, v in p0.points.items():
        np.testing.assert_array_equal(p1.points[name], v, err_msg=name)
    assert np.all(p1.points["tie_inner"] == d.tie_inner)
    front = dws_nb.load_preset("fs_front")
    assert S.solve(front, 0.0, 5.0).points["tie_inner"][1] == pytest.approx(front.tie_inner[1] + 5.0, abs=1e-12)


def test_mirror_keeps_a_rear_corner_rear():
    d = _rear()
    r = D.mirror(d)
    assert r.corner == "rear-right" and D.mirror(r).corner == "rear-left"
    assert dws_nb.design_metrics(r)["anti_squat_pct"] == pytest.approx(dws_nb.design_metrics(d)["anti_squat_pct"],
                                                                        abs=1e-9)


def test_rear_outputs_are_present_only_with_their_data():
    d = _rear()
    keys = M.output_keys(d)
    assert "anti_squat_pct" in keys and "anti_lift_pct" in keys and "anti_dive_pct" not in keys
    assert "anti_squat_pct" not in M.output_keys(dws_nb.load_preset("fs_front"))
    no_drive = dataclasses.replace(d, vehicle=D.Vehicle(wheelbase=1550.0, cg_height=300.0, front_brake_fraction=0.6))
    assert "anti_squat_pct" not in M.output_keys(no_drive) and "anti_lift_pct" in M.output_keys(no_drive)
    assert "anti_lift_pct" not in M.output_keys(dataclasses.replace(d, vehicle=D.Vehicle()))
    with pytest.raises(ValueError, match="vehicle.rear_drive_fraction: must be between 0 and 1"):
        D.Vehicle(rear_drive_fraction=-0.1)


@pytest.mark.parametrize("travel", [0.0, 17.0, -22.0])
def test_anti_squat_and_anti_lift_against_central_differences(travel):
    """Milliken: anti-squat (chassis-mounted differential) from the wheel centre's side-view
    path, anti-lift (outboard brakes) from the upright-fixed point at the contact patch;
    + = the wheel moves rearward in bump (the side-view IC ahead of and above the point)."""
    d = _rear()
    v = d.vehicle
    pose = S.solve(d, travel)
    m = M.compute(pose)
    vW = _upright_point_velocity(d, S.solve(d, 0.0).points["wheel_center"], travel) if travel == 0.0 else None
    if travel == 0.0:  # the wheel centre at design is the upright-fixed point W
        assert m["anti_squat_pct"] == pytest.approx(-100.0 * v.rear_drive_fraction * v.wheelbase / v.cg_height
                                                    * vW[0] / vW[2], abs=1e-6)
    C0 = S.solve(d, 0.0).contact_patch
    vC = _upright_point_velocity(d, C0, 0.0)
    m0 = dws_nb.design_metrics(d)
    assert m0["anti_lift_pct"] == pytest.approx(-100.0 * (1.0 - v.front_brake_fraction) * v.wheelbase / v.cg_height
                                                * vC[0] / vC[2], abs=1e-6)
    assert m0["anti_squat_pct"] > 0.0 and m0["anti_lift_pct"] > 0.0  # the FS rear: IC ahead of and above W
    assert math.isfinite(m["anti_squat_pct"]) and math.isfinite(m["anti_lift_pct"])


def test_ic_on_the_milliken_line_gives_100_percent_anti_squat():
    """The side-view IC on the line from the wheel centre rising as cg_height / wheelbase (the
    line to the point at cg height above the front axle, heights taken from the wheel
    centre): 100 % anti-squat for rear-wheel drive with a chassis-mounted differential."""
    d = _rear()
    W = d.wheel_center
    m = dws_nb.design_metrics(d)
    vW = _upright_point_velocity(d, W, 0.0)  # the side-view IC lies on W's side-view velocity normal
    slope = -vW[0] / vW[2]
    assert (m["svic_z_mm"] - W[2]) / (m["svic_x_mm"] - W[0]) == pytest.approx(slope, rel=1e-6)
    wheelbase = 1550.0
    e = dataclasses.replace(d, vehicle=D.Vehicle(wheelbase=wheelbase, cg_height=wheelbase * slope,
                                                 front_brake_fraction=0.6, rear_drive_fraction=1.0))
    assert dws_nb.design_metrics(e)["anti_squat_pct"] == pytest.approx(100.0, abs=1e-5)
    half = dataclasses.replace(e, vehicle=dataclasses.replace(e.vehicle, rear_drive_fraction=0.5))
    assert dws_nb.design_metrics(half)["anti_squat_pct"] == pytest.approx(50.0, abs=1e-5)


def test_contact_rates_against_central_differences():
    d = dws_nb.load_preset("car_sla_front")
    t, r, h = np.array([-60.0, 0.0, 45.0]), np.array([20.0, 0.0, -35.0]), 1e-4
    rates = M.contact_rates(S.solve(d, t, r))
    fd = (S.solve(d, t + h, r).contact_patch - S.solve(d, t - h, r).contact_patch) / (2 * h)
    np.testing.assert_allclose(rates["contact_patch"], fd, atol=1e-8)
    C = S.solve(d, 0.0).contact_patch
    np.testing.assert_allclose(rates["contact_point"][1], _upright_point_velocity(d, C, 0.0), atol=1e-8)
    scalar = M.contact_rates(S.solve(d, 45.0, -35.0))
    np.testing.assert_allclose(scalar["contact_patch"], rates["contact_patch"][2], atol=1e-12)


def test_outputs_of_assembled_poses_do_not_depend_on_failures_beside_them():
    """compute() takes the values as they are when every element is ok, and masks them per
    element otherwise: the ok elements' outputs and flags are the same either way."""
    d = dws_nb.load_preset("fs_front")
    t = np.array([-25.0, -3.0, 0.0, 17.0])
    alone = M.compute(S.solve(d, t, 4.0))
    mixed = M.compute(S.solve(d, np.append(t, 500.0), 4.0))
    assert not np.asarray(alone.status_code).any() and mixed.status_code[-1] != 0
    for key in alone:
        assert np.array_equal(alone[key], mixed[key][:-1]), key
        assert alone[key].shape == t.shape and alone[key].flags.writeable and np.isnan(mixed[key][-1])
    assert np.array_equal(alone.flags, mixed.flags[:-1])


@pytest.mark.parametrize("name", D.PRESETS)
def test_ground_plane_offsets_equal_the_full_dot_products_bit_for_bit(name, monkeypatch):
    """metrics._dot_xy drops the zero z term of the horizontal directions' dot products: the
    offsets equal those of the full three-component product, bit for bit (sign of zero too),
    over the preset's grid and beyond its reach (NaN rows)."""
    from dws_nb import _ops as V

    d = dws_nb.load_preset(name)
    rng = D.PRESET_RANGES[name]
    t, r = np.linspace(*rng["travel_mm"], 31) * 1.5, np.linspace(*rng["rack_mm"], 7)
    poses = [S.solve(d, *np.meshgrid(t, r)), S.solve(d, 12.5, 3.0), S.solve(d, 0.0, 0.0)]
    keys = ("scrub_radius_mm", "kingpin_offset_wc_mm", "caster_offset_ground_mm", "mechanical_trail_mm",
            "hub_offset_mm")
    got = [M.compute(p) for p in poses]
    monkeypatch.setattr(M, "_dot_xy", lambda a, h: V.dot(a, (h[0], h[1], 0.0)))
    want = [M.compute(p) for p in poses]
    for g, w in zip(got, want):
        for k in keys:
            a, b = np.asarray(g[k]), np.asarray(w[k])
            assert np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b)), k


def _masked_quotient_designs():
    a = np.array([0.0, math.cos(math.radians(1.5)), math.sin(math.radians(1.5))])
    parallel = corner(lca_front=[200.0, 300.0, 150.0], lca_rear=[-200.0, 300.0, 150.0], lca_outer=[0.0, 700.0, 150.0],
                      uca_front=[150.0, 300.0, 450.0], uca_rear=[-200.0, 300.0, 450.0], uca_outer=[0.0, 700.0, 450.0],
                      spindle_point=np.array([0.0, 760.0, 300.0]) - 60.0 * a)
    flat = corner(uca_front=[150.0, 300.0, 200.0], uca_rear=[-150.0, 300.0, 200.0], uca_outer=[0.0, 450.0, 300.0],
                  lca_front=[150.0, 200.0, 100.0], lca_rear=[-150.0, 200.0, 100.0], lca_outer=[0.0, 600.0, 300.0],
                  tie_inner=[100.0, 250.0, 250.0], tie_outer=[100.0, 550.0, 300.0], wheel_center=[0.0, 650.0, 250.0],
                  spindle_point=[0.0, 600.0, 250.0], loaded_radius=250.0)
    return [parallel, flat, planar_corner()[0], *(dws_nb.load_preset(n) for n in D.PRESETS)]


@pytest.mark.parametrize("i", range(6))
def test_masked_quotients_equal_the_guarded_division_bit_for_bit(i, monkeypatch):
    """metrics._ratio divides plainly on arrays where a zero divisor's output is masked (NaN
    with its flag): the outputs and flags equal those of the guarded ``ops.div``, bit for bit,
    with instant centres at infinity (parallel arms), a flat steering axis, and infeasible rows."""
    d = _masked_quotient_designs()[i]
    t = np.linspace(-80.0, 80.0, 33) * 4.0  # beyond the reach too (NaN rows)
    poses = [S.solve(d, *(g.ravel() for g in np.meshgrid(t, [-20.0, 0.0, 20.0]))), S.solve(d, 0.0, 0.0)]
    got = [M.compute(p) for p in poses]
    monkeypatch.setattr(M, "_ratio", lambda o, a, b: o.div(a, b, math.nan))
    want = [M.compute(p) for p in poses]
    for g, w in zip(got, want):
        assert np.array_equal(np.asarray(g.flags), np.asarray(w.flags))
        assert g.reasons == w.reasons
        for k in w:
            a, b = np.asarray(g[k]), np.asarray(w[k])
            assert np.array_equal(a, b, equal_nan=True) and np.array_equal(np.signbit(a), np.signbit(b)), k
            assert not np.isinf(a).any(), k  # a plain quotient's inf never leaks past its mask


def test_reasons_and_notes_of_a_two_dimensional_pose_grid_are_those_of_its_rows():
    """``compute`` takes poses of any shape (``solve(d, T2d, R2d)``): the reasons are the union
    over every element (it raised TypeError on a 2-D grid), each element's note its own."""
    d = _masked_quotient_designs()[0]  # parallel arms: the instant centre at infinity
    T, R = np.meshgrid([-20.0, 0.0, 300.0], [-10.0, 10.0], indexing="ij")  # 300 mm: beyond the reach
    grid = M.compute(S.solve(d, T, R))
    flat = M.compute(S.solve(d, T.ravel(), R.ravel()))
    assert grid.reasons == flat.reasons and "fvsa_mm" in grid.reasons
    for i, index in enumerate(np.ndindex(T.shape)):
        assert grid.note(index) == flat.note((i,))
    assert M.compute(S.solve(d, 0.0, 0.0)).reasons == flat.reasons  # one pose (0-d flags)
