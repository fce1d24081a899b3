"""Axle outputs (dws_nb.axle.metrics): steering, roll centre, roll camber and roll steer."""

import math

import numpy as np
import pytest

import dws_nb
from dws_nb.axle import metrics as XM
from dws_nb.axle.model import AXLE_PRESETS
from dws_nb.corner import design as D
from dws_nb.corner import metrics as M
from dws_nb.corner.solve import solve
from test_corner_metrics import corner as plain_corner


def corner(**points):
    """test_corner_metrics' plain front-left corner (C at y = 760 mm, a 1520 mm track) with its
    tie rod level: steering arm (tie_outer about the steering axis L-U) and tie rod in z = 210 mm."""
    return plain_corner(**{"tie_inner": [120.0, 330.0, 210.0], **points})


def parallel_tie_outer():
    """tie_outer (120, y, 210) with the steering arm (its offset from the steering axis)
    parallel to the x axis in top view."""
    L, U = np.array([0.0, 700.0, 150.0]), np.array([-30.0, 660.0, 450.0])
    k = (U - L) / np.linalg.norm(U - L)
    y = L[1] + k[1] * ((120.0 - L[0]) * k[0] + (210.0 - L[2]) * k[2]) / (1.0 - k[1] ** 2)
    T = np.array([120.0, y, 210.0])
    arm = (T - L) - np.dot(T - L, k) * k
    assert abs(arm[1]) < 1e-12 and arm[0] > 100.0
    return T


def steer_from_corners(d, rack):
    """Left and right steer angles (rad, + = heads left) from the single-corner solver."""
    toe_l = M.compute(solve(d, 0.0, rack))["toe_deg"] - dws_nb.design_metrics(d)["toe_deg"]
    r = D.mirror(d)
    toe_r = M.compute(solve(r, 0.0, rack))["toe_deg"] - dws_nb.design_metrics(r)["toe_deg"]
    return -np.radians(toe_l), np.radians(toe_r)


def ackermann_by_hand(inner, outer, track, wheelbase):
    ideal = math.atan(1.0 / (1.0 / math.tan(outer) - track / wheelbase))
    return 100.0 * (inner - outer) / (ideal - outer)


def test_a_parallel_steer_axle_has_about_zero_ackermann():
    d = corner(tie_outer=parallel_tie_outer())
    ax = dws_nb.axle(d, wheelbase=1600.0)
    rack = np.array([0.5, -0.5, 1.0])
    t = dws_nb.axle_sweep(ax, rack_mm=rack)
    assert np.all(np.abs(t["ackermann_pct"]) < 3.0)
    for i, s in enumerate(rack):
        dl, dr = steer_from_corners(d, s)
        assert t["steer_deg_left"][i] == pytest.approx(math.degrees(dl), abs=1e-10)
        assert t["steer_deg_right"][i] == pytest.approx(math.degrees(dr), abs=1e-10)
        inner, outer = (dl, dr) if s > 0 else (-dr, -dl)  # + rack steers left
        assert t["ackermann_pct"][i] == pytest.approx(ackermann_by_hand(inner, outer, ax.track_mm, 1600.0), abs=1e-6)


def test_an_axle_built_on_the_ackermann_rule_gives_about_100_percent():
    """Steer angles d(s) = c1 s + c2 s^2 + ... of the left wheel, the right's -d(-s): at
    small rack cot d_o - cot d_i -> 2 c2 / c1^2, so the wheelbase T c1^2 / (2 c2) makes the
    angles follow cot d_o - cot d_i = T / l there."""
    d = corner(tie_outer=[120.0, 760.0, 210.0])
    h = 0.05
    dp, dm = steer_from_corners(d, h)[0], steer_from_corners(d, -h)[0]
    c1, c2 = (dp - dm) / (2 * h), (dp + dm) / (2 * h * h)
    track = 1520.0
    wheelbase = track * c1 ** 2 / (2 * c2)
    assert 1000.0 < wheelbase < 5000.0
    ax = dws_nb.axle(d, wheelbase=wheelbase)
    assert ax.track_mm == pytest.approx(track, abs=1e-9)
    t = dws_nb.axle_sweep(ax, rack_mm=[0.2, -0.2])
    np.testing.assert_allclose(t["ackermann_pct"], 100.0, atol=1.0)
    dl, dr = steer_from_corners(d, 0.2)
    assert t["ackermann_pct"][0] == pytest.approx(ackermann_by_hand(dl, dr, track, wheelbase), abs=1e-6)
    # the second definition agrees at the ideal geometry to first order, not in general
    assert t["ackermann_outer_pct"][0] == pytest.approx(100.0, abs=1.5)


def test_turning_radius_by_hand():
    """Outer front wheel: its contact patch, and its turning centre on the rear axle line
    x = x_front - wheelbase, the line along its spin axis's ground projection through C."""
    ax = dws_nb.load_axle_preset("car_sla_front_axle")
    t = dws_nb.axle_sweep(ax, rack_mm=-40.0)  # a rear-steer car: - rack turns left, the right wheel outside
    R = float(t["turning_radius_mm"][0])
    pose = solve(ax.right, 0.0, -40.0)
    C, a = pose.contact_patch, pose.spin_axis
    out = np.array([a[0], a[1]]) / math.hypot(a[0], a[1])  # outboard, towards -y
    centre = C[:2] - R * out  # R inboard of C, towards the centre of the turn
    assert centre[0] == pytest.approx(0.0 - 2700.0, abs=1e-6)  # on the rear axle line
    # and by hand: R = (C_x - x_rear) / sin(d_o)
    d_o = math.radians(t["steer_deg_right"][0])
    assert R == pytest.approx((C[0] + 2700.0) / math.sin(d_o), rel=1e-12)
    assert 8000.0 < R < 11000.0 and t["steer_deg_right"][0] > 0 and t["steer_deg_left"][0] > 0


@pytest.mark.parametrize("name", AXLE_PRESETS)
def test_the_roll_centre_of_a_symmetric_axle_at_zero_roll_is_the_corners(name):
    ax = dws_nb.load_axle_preset(name)
    h = np.array([-15.0, 0.0, 10.0])
    t = dws_nb.axle_sweep(ax, heave_mm=h)
    corner_rc = dws_nb.sweep(ax.left, h)["roll_center_z_mm"]
    np.testing.assert_allclose(t["roll_center_y_mm"], 0.0, atol=1e-9)
    np.testing.assert_allclose(t["roll_center_z_mm"], corner_rc, atol=1e-9)


def test_the_roll_centre_migrates_sideways_under_roll():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    t = dws_nb.axle_sweep(ax, roll_deg=[-1.5, 1.5])
    y = t["roll_center_y_mm"]
    assert abs(y[0]) > 50.0 and y[0] == pytest.approx(-y[1], abs=1e-8)
    assert t["roll_center_z_mm"][0] == pytest.approx(t["roll_center_z_mm"][1], abs=1e-8)
    # it lies on both contact patches' front-view velocity normals
    from dws_nb.axle.solve import solve_axle
    pose = solve_axle(ax, 0.0, 1.5, 0.0)
    for side in (pose.left, pose.right):
        v = M.contact_rates(side)["contact_point"][0]
        C = side.contact_patch[0]
        z_rc = t["roll_center_z_mm"][1] + float(np.mean(ax.design_contact_patches[:, 2]))
        assert (y[1] - C[1]) * v[1] + (z_rc - C[2]) * v[2] == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("name, heave, rack", [("fs_front_axle", 0.0, 0.0), ("car_sla_front_axle", 20.0, 25.0),
                                               ("fs_rear_axle", -10.0, 0.0), ("paper_baseline_axle", 5.0, -5.0)])
def test_roll_camber_and_roll_steer_against_central_differences_of_the_sweep(name, heave, rack):
    ax = dws_nb.load_axle_preset(name)
    step = 1e-3
    centres = np.array([-1.5, 0.0, 1.0])
    t = dws_nb.axle_sweep(ax, heave_mm=heave, roll_deg=centres, rack_mm=rack)
    lo = dws_nb.axle_sweep(ax, heave_mm=heave, roll_deg=centres - step, rack_mm=rack)
    hi = dws_nb.axle_sweep(ax, heave_mm=heave, roll_deg=centres + step, rack_mm=rack)
    for side in ("left", "right"):
        fd = (hi[f"camber_ground_deg_{side}"] - lo[f"camber_ground_deg_{side}"]) / (2 * step)
        np.testing.assert_allclose(t[f"roll_camber_deg_per_deg_{side}"], fd, atol=1e-6)
        fd = (hi[f"toe_deg_{side}"] - lo[f"toe_deg_{side}"]) / (2 * step)
        np.testing.assert_allclose(t[f"roll_steer_deg_per_deg_{side}"], fd, atol=1e-6)
    # camber relative to the ground: the body's roll adds to the wheel's lean
    np.testing.assert_allclose(t["camber_ground_deg_left"], t["camber_deg_left"] - t["body_roll_deg"], atol=1e-12)
    np.testing.assert_allclose(t["camber_ground_deg_right"], t["camber_deg_right"] + t["body_roll_deg"], atol=1e-12)


def test_heave_table_is_the_corner_sweeps_mirrored():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    h = np.linspace(-20.0, 20.0, 9)
    t = dws_nb.axle_sweep(ax, heave_mm=h)
    left, right = dws_nb.sweep(ax.left, h), dws_nb.sweep(ax.right, h)
    for k in M.output_keys(ax.left):
        np.testing.assert_array_equal(t[f"{k}_left"], left[k], err_msg=k)
        np.testing.assert_array_equal(t[f"{k}_right"], right[k], err_msg=k)
        want = -left[k] if k == "fvic_y_mm" else left[k]
        np.testing.assert_allclose(t[f"{k}_right"], want, atol=1e-9, err_msg=k)
    np.testing.assert_array_equal(t["travel_mm_left"], h)
    np.testing.assert_allclose(t["track_change_mm"], 2.0 * left["track_change_mm"], atol=1e-9)


def test_outputs_absent_without_their_data_and_undefined_with_a_reason():
    rear = dws_nb.load_axle_preset("fs_rear_axle")
    keys = XM.axle_output_keys(rear)
    assert "steer_deg_left" not in keys and "ackermann_pct" not in keys and "roll_center_z_mm" in keys
    paper = dws_nb.load_axle_preset("paper_baseline_axle")  # no vehicle data: no wheelbase
    assert "steer_deg_left" in XM.axle_output_keys(paper) and "ackermann_pct" not in XM.axle_output_keys(paper)
    t = dws_nb.axle_sweep(dws_nb.load_axle_preset("fs_front_axle"), roll_deg=[0.0, 1.0])
    assert np.isnan(t["ackermann_pct"]).all() and np.isnan(t["turning_radius_mm"]).all()
    assert "the axle does not turn" in t["message"][0] and "the axle does not turn" in t["message"][1]
    assert "ackermann_pct" in t.reasons
    rt = dws_nb.axle_sweep(rear, roll_deg=1.0)
    assert "anti_squat_pct_left" in rt and "anti_lift_pct_right" in rt and "anti_dive_pct_left" not in rt


def test_the_classic_rule_with_a_sliding_rack_gives_far_less_than_100_percent():
    """Steering arms on the lines from the rear axle's centre through the kingpins, tie rods
    straight across to a sliding rack: the tie rods' top-view angle change cancels much of
    the arms' (about 37 % here, as the issue says "about 40 %")."""
    L, U = np.array([0.0, 700.0, 150.0]), np.array([-30.0, 660.0, 450.0])
    K = L + (60.0 / 300.0) * (U - L)  # the steering axis at the arm's height, z = 210 mm
    wheelbase = 1600.0
    T = K + np.array([120.0, 120.0 * K[1] / (K[0] + wheelbase), 0.0])
    d = corner(tie_outer=list(T), tie_inner=[T[0], 330.0, 210.0])
    t = dws_nb.axle_sweep(dws_nb.axle(d, wheelbase=wheelbase), rack_mm=[1.0, 5.0])
    assert np.all((t["ackermann_pct"] > 30.0) & (t["ackermann_pct"] < 45.0))
