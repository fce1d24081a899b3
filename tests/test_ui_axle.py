"""The axle mode driven in-process: sliders and play -> axle solver -> scene, readout, curves."""

import inspect
import re

import numpy as np
import pythreejs as three
import pytest

import dws_nb
from dws_nb.axle import metrics as XM
from dws_nb.axle.solve import solve_axle
from dws_nb.ui import axle_mode
from dws_nb.ui.axle_mode import AxleExplorer, _JOINTS
from dws_nb.ui.numfmt import fmt


@pytest.fixture(scope="module")
def app():
    return AxleExplorer()


def _drawn(app, side: int, name: str) -> np.ndarray:
    k = side * len(_JOINTS) + [n for n, _ in _JOINTS].index(name)
    return app.scene.to_mm(app.scene.joints.xyz[k])


def _drawn_rc(app) -> np.ndarray:
    return app.scene.to_mm(app.scene.joints.xyz[-1])


def _value(app, key):
    return re.search(rf"class='dws-{key}' style='text-align:right'>([^<]+)<", app.readout.value).group(1)


def _shown(table, key):
    """How the readout must show ``key`` of row 0: the fixed decimals of its unit."""
    return fmt(float(table[key][0]), XM.UNITS[key])


def test_sliders_and_play_controls_are_tagged(app):
    for name, s in (("heave_mm", app.heave), ("roll_deg", app.roll), ("rack_mm", app.rack)):
        assert f"dws-slider-{name}" in s._dom_classes
    for name, play in app.plays.items():
        assert f"dws-play-{name}" in play.widget._dom_classes
    assert "dws-scene" in app.scene.renderer._dom_classes and "dws-mode-axle" in app.widget._dom_classes


def test_the_scene_draws_both_corners_at_the_solvers_pose(app):
    app.roll.value, app.rack.value, app.heave.value = 1.5, 10.0, -5.0
    pose = solve_axle(app.axle, -5.0, 1.5, 10.0)
    for side, corner in ((0, pose.left), (1, pose.right)):
        for name in ("uca_outer", "tie_outer", "wheel_center", "tie_inner"):
            assert _drawn(app, side, name) == pytest.approx(corner.points[name][0], abs=1e-3)  # float32 scene
    t = dws_nb.axle_sweep(app.axle, -5.0, 1.5, 10.0)
    z0 = float(np.mean(app.axle.design_contact_patches[:, 2]))
    assert _drawn_rc(app)[1:] == pytest.approx([t["roll_center_y_mm"][0], t["roll_center_z_mm"][0] + z0], abs=1e-3)
    assert _value(app, "roll_center_y_mm") == _shown(t, "roll_center_y_mm")
    assert _value(app, "ackermann_pct") == _shown(t, "ackermann_pct") != "—"
    assert "OK" in app.status.value and "At heave -5 mm, roll 1.5 deg, rack 10 mm: " in app.status.value


def test_the_roll_centre_moves_with_the_roll(app):
    app.rack.value, app.heave.value = 0.0, 0.0
    app.roll.value = -2.0
    a = _drawn_rc(app)
    app.roll.value = 2.0
    b = _drawn_rc(app)
    assert a[1] == pytest.approx(-b[1], abs=1e-2) and abs(a[1]) > 50.0


def test_play_drives_the_slider_and_the_pose(app):
    play_roll, play_rack = app.plays["roll_deg"].play, app.plays["rack_mm"].play
    play_roll.value = 0  # the first frame: the slider's minimum
    assert app.roll.value == pytest.approx(app.roll.min)
    frames = play_roll.max
    play_roll.value = frames // 2
    assert app.roll.value == pytest.approx(0.0, abs=1e-12)
    play_rack.value = play_rack.max
    assert app.rack.value == pytest.approx(app.rack.max)
    t = dws_nb.axle_sweep(app.axle, 0.0, 0.0, app.rack.max)
    assert _value(app, "steer_deg_left") == _shown(t, "steer_deg_left")
    app.rack.value = 0.0  # back to rack 0 for the next tests
    assert play_rack.value == frames // 2  # a move puts the play head there


def test_curves_show_ackermann_over_rack_and_roll_centre_and_camber_over_roll(app):
    app.heave.value, app.rack.value, app.roll.value = 0.0, 0.0, 0.5
    r = np.linspace(*axle_mode.RACK_RANGE_MM, axle_mode.CURVE_POINTS)
    want = dws_nb.axle_sweep(app.axle, 0.0, 0.5, r)["ackermann_pct"]
    np.testing.assert_allclose(np.atleast_2d(app.lines_rack.y)[0], want, equal_nan=True)
    p = np.linspace(*axle_mode.ROLL_RANGE_DEG, axle_mode.CURVE_POINTS)
    t = dws_nb.axle_sweep(app.axle, 0.0, p, 0.0)
    np.testing.assert_allclose(np.asarray(app.lines_rc.y)[0], t["roll_center_y_mm"])
    np.testing.assert_allclose(np.asarray(app.lines_rc.y)[1], t["roll_center_z_mm"])
    np.testing.assert_allclose(np.asarray(app.lines_camber.y)[1], t["camber_ground_deg_right"])
    assert list(app.mark_rc.x) == [0.5, 0.5] and list(app.mark_rack.x) == [0.0, 0.0]


def test_a_rear_axle_has_no_rack_and_an_unreachable_roll_keeps_the_drawing():
    app = AxleExplorer("paper_baseline_axle")
    app.heave.value = 40.0
    before = _drawn(app, 0, "tie_outer")
    app.rack.value = -40.0  # the paper's tie rod cannot reach: the left tie-rod loop opens
    assert "INFEASIBLE" in app.status.value and "left corner: Infeasible" in app.status.value
    assert "drawing keeps the last pose" in app.status.value
    assert _drawn(app, 0, "tie_outer") == pytest.approx(before, abs=1e-3)
    app.rack.value = -20.0  # and the next change works
    assert "OK" in app.status.value
    app.preset.value = "fs_rear_axle"
    assert app.rack.disabled and app.plays["rack_mm"].play.disabled and "not steered" in app.status.value
    assert not bool(app.lines_rack.visible)  # no Ackermann on a rear axle
    assert "anti-squat" in app.readout.value


def test_no_object_sets_an_euler_rotation(app):
    """pythreejs issue 413: Euler rotation traits break the view; the camera uses a quaternion."""
    assert ".rotation" not in inspect.getsource(axle_mode)
    objs = [app.scene.scene, app.scene.camera, *app.scene.scene.children]
    for o in objs:
        if isinstance(o, three.Object3D):
            assert tuple(o.rotation)[:3] == (0.0, 0.0, 0.0), o
    for name in axle_mode.VIEWS:
        app.view_buttons.value = name
        assert np.linalg.norm(app.scene.camera.quaternion) == pytest.approx(1.0)


@pytest.mark.parametrize("roll", [0.0, 3.0, -2.5])
def test_the_floor_is_the_rolled_ground_under_both_tyres(app, roll):
    """Every ground line lies in the plane of both contact patches and the x axis (the rolled
    ground of the core), and the linkage is above it."""
    app.heave.value, app.rack.value, app.roll.value = 0.0, 0.0, roll
    pose = solve_axle(app.axle, 0.0, roll, 0.0)
    cl, cr = pose.left.contact_patch[0], pose.right.contact_patch[0]
    n = np.cross([1.0, 0.0, 0.0], cr - cl)
    n /= np.linalg.norm(n)
    k = 2 * axle_mode.GROUND_LINES
    segs = app.scene.to_mm(app.scene.links.positions[-(2 + k):-2]).reshape(-1, 3)  # before the two roll-centre lines
    colours = np.asarray(app.scene.links.colors[-(2 + k):-2]).reshape(-1, 3)
    assert colours == pytest.approx(np.tile(axle_mode.FLOOR_RGB, (2 * k, 1)), abs=1e-6)
    assert (segs - cl) @ n == pytest.approx(np.zeros(2 * k), abs=0.05)  # float32 scene, mm
    assert np.ptp(segs[:, 0]) > 1000.0 and np.ptp((segs - cl) @ (cr - cl)) > 0  # a field, not a line
    joints = app.scene.to_mm(app.scene.joints.xyz[:-1])
    assert ((joints - cl) @ n).min() > 0.0 if n[2] > 0 else ((joints - cl) @ n).max() < 0.0
    app.roll.value = 0.0


def test_no_number_shows_noise_or_negative_zero(app):
    app.heave.value, app.rack.value, app.roll.value = 0.0, 0.0, 0.0
    values = re.findall(r"text-align:right'>([^<]+)<", app.readout.value)
    assert values and not [v for v in values if "e-" in v or v.startswith("-0") and float(v) == 0.0]
    assert _value(app, "roll_center_y_mm") == "0.00"  # a symmetric axle at zero roll: on the centreline
