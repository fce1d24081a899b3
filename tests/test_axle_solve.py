"""Axle motions (dws_nb.axle.solve): heave, body roll on the rolled ground plane, rack."""

import math

import numpy as np
import pytest
from scipy.optimize import brentq

import dws_nb
from dws_nb.axle.model import AXLE_PRESET_RANGES, AXLE_PRESETS
from dws_nb.axle.solve import PLANE_TOL_MM, solve_axle
from dws_nb.corner import design as D
from dws_nb.corner.solve import solve


def test_heave_is_each_corner_at_that_travel_exactly():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    h = np.linspace(-20.0, 20.0, 9)
    p = solve_axle(ax, h, 0.0, 0.0)
    left, right = solve(ax.left, h), solve(D.mirror(ax.left), h)
    for name in left.points:
        np.testing.assert_array_equal(p.left.points[name], left.points[name])
        np.testing.assert_array_equal(p.right.points[name], right.points[name])
        np.testing.assert_allclose(p.right.points[name], left.points[name] * [1, -1, 1], atol=1e-9)
    assert np.all(p.left.travel_mm == h) and np.all(p.right.travel_mm == h)
    assert np.all(p.body_roll_rad == 0.0) and np.all(p.status == "ok")


@pytest.mark.parametrize("name", AXLE_PRESETS)
def test_both_contact_patches_lie_on_the_rolled_ground_plane(name):
    rng = AXLE_PRESET_RANGES[name]
    h = np.linspace(*rng["heave_mm"], 5)
    phi = np.linspace(*rng["roll_deg"], 7)
    rack = np.linspace(*rng["rack_mm"], 3)
    H, P, R = (a.reshape(-1) for a in np.meshgrid(h, phi, rack, indexing="ij"))
    p = solve_axle(dws_nb.load_axle_preset(name), H, P, R)
    assert np.all(p.status == "ok"), name
    cl, cr = p.left.contact_patch, p.right.contact_patch
    n = p.ground_normal
    mid = 0.5 * (cl + cr)
    for c in (cl, cr):  # each patch's distance from the plane through their midpoint
        assert np.max(np.abs(np.sum(n * (c - mid), axis=-1))) <= 0.5 * PLANE_TOL_MM
    np.testing.assert_allclose(0.5 * (p.left.travel_mm + p.right.travel_mm), H, atol=1e-12)
    np.testing.assert_allclose(p.body_roll_rad, p.roll_ref_rad + np.radians(P), atol=0)
    assert np.max(p.plane_residual_mm) <= 0.5 * PLANE_TOL_MM
    assert np.max(np.maximum(p.left.residual_mm, p.right.residual_mm)) < 1e-9


def test_roll_of_a_symmetric_axle_is_exact_on_the_iso_rolled_plane_not_small_angle():
    ax = dws_nb.load_axle_preset("car_sla_front_axle")
    phi = np.array([-4.0, -1.0, 0.0, 2.5, 4.0])
    p = solve_axle(ax, 10.0, phi, 0.0)
    assert p.roll_ref_rad == pytest.approx(np.zeros(5), abs=1e-15)  # a level ground at rack 0
    a = np.radians(phi)
    n = np.stack([np.zeros(5), np.sin(a), np.cos(a)], axis=-1)  # the ground rolled by -phi in body axes
    d = p.left.contact_patch - p.right.contact_patch
    assert np.max(np.abs(np.sum(n * d, axis=-1))) <= PLANE_TOL_MM
    # + roll lifts the left side: the left wheel droops, the right one bumps
    assert p.left.travel_mm[-1] < 10.0 < p.right.travel_mm[-1]
    small = 10.0 - 0.5 * ax.track_mm * math.tan(a[-1])
    assert abs(p.left.travel_mm[-1] - small) > 0.05  # not the small-angle travel


def test_roll_plus_phi_on_one_side_is_roll_minus_phi_on_the_other_mirrored():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    phi = np.linspace(0.25, 2.0, 8)
    plus, minus = solve_axle(ax, 5.0, phi, 0.0), solve_axle(ax, 5.0, -phi, 0.0)
    np.testing.assert_allclose(plus.left.travel_mm, minus.right.travel_mm, atol=1e-9)
    for name in plus.left.points:
        np.testing.assert_allclose(plus.left.points[name], minus.right.points[name] * [1, -1, 1], atol=1e-8)


def test_a_second_method_brentq_on_the_left_travel():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    h, phi, rack = 8.0, 1.5, 6.0
    ref = solve(ax.left, h, rack).contact_patch - solve(ax.right, h, rack).contact_patch
    psi = math.atan2(-ref[2], ref[1]) + math.radians(phi)
    n = np.array([0.0, math.sin(psi), math.cos(psi)])

    def gap(t_left):
        cl, cr = solve(ax.left, t_left, rack).contact_patch, solve(ax.right, 2 * h - t_left, rack).contact_patch
        return float(n @ (cl - cr))

    t = brentq(gap, h - 30.0, h, xtol=1e-13)
    p = solve_axle(ax, h, phi, rack)
    assert p.left.travel_mm[0] == pytest.approx(t, abs=1e-9)
    assert p.body_roll_rad[0] == pytest.approx(psi, abs=1e-15)


def test_rows_are_solved_on_their_own():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    h, phi, rack = np.array([-10.0, 0.0, 15.0]), np.array([1.5, -2.0, 0.5]), np.array([10.0, -20.0, 0.0])
    batch = solve_axle(ax, h, phi, rack)
    for i in range(3):
        one = solve_axle(ax, h[i], phi[i], rack[i])
        assert one.left.travel_mm[0] == pytest.approx(batch.left.travel_mm[i], abs=1e-9)


def test_rack_moves_nothing_on_a_rear_axle():
    ax = dws_nb.load_axle_preset("fs_rear_axle")
    a, b = solve_axle(ax, 5.0, [0.0, 1.5], 0.0), solve_axle(ax, 5.0, [0.0, 1.5], 20.0)
    for name in a.left.points:
        np.testing.assert_array_equal(a.left.points[name], b.left.points[name])
        np.testing.assert_array_equal(a.right.points[name], b.right.points[name])


def test_a_roll_beyond_the_wheels_reach_is_infeasible_with_the_reason():
    ax = dws_nb.load_axle_preset("paper_baseline_axle")
    p = solve_axle(ax, 0.0, [1.0, 30.0], 0.0)
    assert list(p.status) == ["ok", "infeasible"]
    text = p.message_at(1)
    assert "the roll of 30 deg at heave 0 mm is beyond the wheels' reach" in text and "mm apart across it" in text
    assert p.message_at(0) == ""
    # the corners are kept at the last travels that assembled, still short of the plane
    assert p.left.ok[1] and p.right.ok[1] and p.plane_residual_mm[1] > 1.0


@pytest.mark.parametrize("kwargs, words", [
    ({"roll_deg": 95.0}, "roll_deg must be between -90 and 90"),
    ({"heave_mm": float("nan")}, "heave_mm must be finite"),
    ({"rack_mm": [1.0, 2.0], "heave_mm": [1.0, 2.0, 3.0]}, "do not broadcast"),
    ({"roll_deg": True}, "roll_deg must be a number"),
])
def test_bad_inputs_are_named(kwargs, words):
    with pytest.raises(ValueError, match=words):
        solve_axle(dws_nb.load_axle_preset("fs_front_axle"), **kwargs)
    with pytest.raises(ValueError, match="ax must be a dws_nb Axle"):
        solve_axle(dws_nb.load_preset("fs_front"))
