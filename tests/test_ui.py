"""The explorer driven in-process: sliders -> solver -> scene, readouts, status, curves."""

import numpy as np
import pytest

import dws_nb
from dws_nb import paper
from dws_nb.ui import PaperExplorer
from dws_nb.ui.controls import slider_limits
from dws_nb.ui.scene import DOT_REACH, ORANGE, PAPER, Dots, look_at_quaternion

JOINT_INDEX = PAPER.joint_index


@pytest.fixture
def app():
    return PaperExplorer()


def _scene_point(app, name):
    return np.asarray(app.scene.joints.xyz[JOINT_INDEX[name]], dtype=float) / PAPER.scale + app.scene.center


def test_starts_at_table2_with_the_solvers_numbers(app):
    ref = dws_nb.solve_paper()
    assert app.params() == dict(paper.BASELINE)
    for name in paper.POINTS:
        assert _scene_point(app, name) == pytest.approx(ref.points[name], abs=1e-6)  # float32 in the scene
    assert f"{ref.unknowns['beta_cuc']:.6f}" in app.readout.value
    assert "OK" in app.status.value


def test_every_table2_parameter_has_a_tagged_slider_with_its_range(app):
    for p in paper.PARAMETERS:
        s = app.sliders[p.name]
        assert f"dws-slider-{p.name}" in s._dom_classes
        assert (s.min, s.max) == slider_limits(p) and s.min <= p.baseline <= s.max
        assert s.value == p.baseline and p.help.split()[0] in s.tooltip
    assert "dws-readout" in app.readout._dom_classes and "dws-status" in app.status._dom_classes
    assert "dws-scene" in app.scene.renderer._dom_classes


def test_moving_a_slider_moves_the_scene_and_readout(app):
    app.sliders["beta"].value = -0.2
    ref = dws_nb.solve_paper(beta=-0.2)
    assert _scene_point(app, "UprightS") == pytest.approx(ref.points["UprightS"], abs=1e-6)
    assert f"{ref.unknowns['beta_lcu']:.6f}" in app.readout.value
    assert app.marker.x[0] == pytest.approx(-0.2)


def test_infeasible_setting_shows_the_message_and_a_disconnected_drawing(app):
    app.sliders["xRodout"].value = 0.2
    assert "INFEASIBLE" in app.status.value and "tie-rod loop" in app.status.value
    assert "misses by 1.27" in app.status.value
    assert app.status.value.lower().count("infeasible") == 1  # the badge, not the reason's first word again
    rod_gap = np.linalg.norm(_scene_point(app, "Rodout") - _scene_point(app, "UprightS"))
    assert rod_gap == pytest.approx(1.27, abs=0.01)  # the open joint is drawn open
    assert tuple(app.scene.joints.rgb[JOINT_INDEX["Rodout"]]) == pytest.approx(ORANGE)
    # the next change still works
    app.sliders["xRodout"].value = 1.8
    assert "OK" in app.status.value
    assert tuple(app.scene.joints.rgb[JOINT_INDEX["Rodout"]]) != pytest.approx(ORANGE)


def test_reset_restores_table2(app):
    app.sliders["xUCAout"].value = 2.3
    app.sliders["beta"].value = 0.1
    app.reset()
    assert app.params() == dict(paper.BASELINE)
    ref = dws_nb.solve_paper()
    assert _scene_point(app, "UCAout") == pytest.approx(ref.points["UCAout"], abs=1e-6)


def test_curves_show_the_feasible_range_and_shade_the_rest(app):
    y = np.asarray(app.curves.y)
    assert y.shape == (6, 181)
    shaded = np.asarray(app.shade.y) > 0
    assert np.all(np.isnan(y[:, shaded])) and not np.any(np.isnan(y[:, ~shaded]))
    b = np.asarray(app.curves.x)
    assert b[~shaded].min() < -0.4 < b[~shaded].max()


def test_picking_another_assembly_draws_it():
    rng = np.random.default_rng(5)
    for _ in range(300):  # a parameter set with two in-domain solutions, on the slider grid
        ov = {p.name: round(p.baseline + rng.uniform(-1, 1) * (p.high - p.low) * 0.04, 2) for p in paper.PARAMETERS}
        if dws_nb.solve_paper(ov).n_solutions > 1:
            break
    app = PaperExplorer()
    for n, v in ov.items():
        app.sliders[n].value = v
    r = app.result
    assert r.n_solutions > 1 and len(app.solution_picker.options) == r.n_solutions
    other = 1 - (r.chosen_index or 0)
    app.solution_picker.value = other
    assert _scene_point(app, "UprightS") == pytest.approx(r.solutions[other].points["UprightS"], abs=1e-6)
    assert "picked by hand" in app.status.value


def test_view_buttons_point_the_camera_at_the_linkage(app):
    for name in ("front", "side", "top", "3D"):
        app.view_buttons.value = name
        q = np.array(app.scene.camera.quaternion)
        assert np.linalg.norm(q) == pytest.approx(1.0)
        # the camera's -z axis (three.js view direction) points from its position to the origin
        x, y, z, w = q
        minus_z = -np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
        pos = np.array(app.scene.camera.position)
        assert minus_z == pytest.approx(-pos / np.linalg.norm(pos), abs=1e-9)


def test_look_at_handles_looking_down_the_up_axis():
    q = look_at_quaternion((0, 0, 5), (0, 0, 0))
    assert np.linalg.norm(q) == pytest.approx(1.0)


# ---- hardpoint mode ------------------------------------------------------------------

import base64  # noqa: E402
import datetime  # noqa: E402
import json  # noqa: E402
import re  # noqa: E402

from dws_nb.corner import design as D  # noqa: E402
from dws_nb.corner import metrics as M  # noqa: E402
from dws_nb.corner import solve as solver  # noqa: E402
from dws_nb.ui import Explorer  # noqa: E402
from dws_nb.ui.scene import HARDPOINTS  # noqa: E402


@pytest.fixture
def hp():
    e = Explorer()
    assert e.hardpoint is None  # built only when its tab is opened
    e.tabs.selected_index = 1
    return e.hardpoint


def _upload(name, payload: bytes):
    return ({"name": name, "type": "application/json", "size": len(payload), "content": memoryview(payload),
             "last_modified": datetime.datetime(2026, 1, 1, tzinfo=datetime.timezone.utc)},)


def _value_of(readout_html, key):
    m = re.search(rf"<td>{key}</td><td style='text-align:right'>([^<]+)</td>", readout_html)
    return m.group(1)


from dws_nb.ui.numfmt import fmt  # noqa: E402


def test_hardpoint_mode_shows_the_metrics_of_the_pose(hp):
    for cls in ("dws-slider-travel_mm", "dws-slider-rack_mm"):
        assert cls in (hp.travel._dom_classes + hp.rack._dom_classes)
    hp.travel.value = 20.0
    hp.rack.value = 5.0
    met = M.compute(solver.solve(hp.design, 20.0, 5.0))
    assert _value_of(hp.readout.value, "camber_deg") == f"{float(met['camber_deg']):.3f}"
    assert _value_of(hp.readout.value, "toe_deg") == f"{float(met['toe_deg']):.3f}"
    assert _value_of(hp.readout.value, "scrub_radius_mm") == f"{float(met['scrub_radius_mm']):.2f}"
    assert M.HELP["camber_deg"] in hp.readout.value  # sign rule as the row's tooltip
    pose = solver.solve(hp.design, 20.0, 5.0)
    k = HARDPOINTS.joint_index["tie_outer"]
    drawn = np.asarray(hp.scene.joints.xyz[k], float) / HARDPOINTS.scale + hp.scene.center
    assert drawn == pytest.approx(pose.points["tie_outer"], abs=1e-3)


def test_curves_follow_the_design_and_the_marker_the_slider(hp):
    from dws_nb.corner.sweep import sweep
    table = sweep(hp.design, travel_mm=np.asarray(hp.lines_travel[0].x), rack_mm=0.0)
    angles, rc = hp.lines_travel
    assert np.asarray(angles.y)[0] == pytest.approx(table["camber_deg"], nan_ok=True)
    assert np.asarray(rc.y) == pytest.approx(table["roll_center_z_mm"], nan_ok=True)
    hp.travel.value = 10.0
    assert hp.mark_travel.x[0] == 10.0


def test_a_bad_upload_is_rejected_and_the_design_kept(hp):
    before = hp.design
    hp.upload.value = _upload("broken.json", b'{"name": "x", "units": "inch"}')
    assert hp.design is before
    assert "broken.json was not loaded" in hp.status.value and "units" in hp.status.value
    hp.upload.value = _upload("notjson.json", b"{nope")
    assert hp.design is before and "notjson.json was not loaded" in hp.status.value


def test_a_good_upload_replaces_the_design(hp):
    data = D.design_to_dict(D.load_preset("car_sla_front"))
    data["name"] = "my car"
    hp.upload.value = _upload("car.json", json.dumps(data).encode())
    assert hp.design.name == "my car" and "Loaded car.json" in hp.status.value


def test_nudging_a_hardpoint_makes_a_new_design_or_says_why_not(hp):
    hp.point.value = "tie_inner"
    z0 = hp.design.tie_inner[2]
    hp.coords[2].value = z0 + 4.0
    assert hp.design.tie_inner[2] == pytest.approx(z0 + 4.0)
    before = hp.design
    hp.point.value = "uca_rear"
    front = hp.design.uca_front
    for box, c in zip(hp.coords, front):  # make the two UCA pivots coincide
        box.value = float(c)
    assert "not applied" in hp.status.value
    assert not np.allclose(hp.design.uca_rear, front)  # the last, degenerate move was not applied
    assert hp.design is not before  # the earlier, valid moves were


def test_downloads_hold_the_sweep_csv_and_the_design_json(hp):
    links = re.findall(r"href='data:([^;]+);base64,([^']+)'", hp.downloads.value)
    kinds = dict(links)
    csv_text = base64.b64decode(kinds["text/csv"]).decode()
    assert csv_text.splitlines()[0].startswith("travel_mm,rack_mm,status,camber_deg")
    design = D.design_from_dict(json.loads(base64.b64decode(kinds["application/json"])))
    assert np.allclose(design.uca_outer, hp.design.uca_outer)


def test_an_upload_with_a_repeated_key_is_rejected_like_a_file(hp):
    before = hp.design
    text = D.design_json(before).replace('"name": ', '"name": "a", "name": ', 1)
    hp.upload.value = _upload("twice.json", text.encode())
    assert hp.design is before and "twice.json was not loaded" in hp.status.value
    with pytest.raises(ValueError):
        D.design_from_json(text, "twice.json")


def test_reload_preset_throws_away_edits(hp):
    hp.point.value = "tie_inner"
    hp.coords[2].value = hp.coords[2].value + 3.0
    assert not np.allclose(hp.design.tie_inner, D.load_preset(hp.preset.value).tie_inner)
    hp.reload.click()
    assert np.allclose(hp.design.tie_inner, D.load_preset(hp.preset.value).tie_inner)


def test_paper_readout_shows_the_steering_axis(app):
    from dws_nb.corner.from_paper import steering_axis_from_paper
    kpi = float(steering_axis_from_paper(dws_nb.solve_paper())["kpi_deg"])
    assert f"kpi_deg {kpi:.3f}" in app.readout.value


# ---- numbers a student can read ------------------------------------------------------

def test_fixed_decimals_per_unit_and_no_negative_zero():
    assert fmt(-6.362e-15, "deg") == "0.000" and fmt(7.105e-15, "mm") == "0.00"
    assert fmt(-0.0004, "deg") == "0.000" and fmt(-0.0006, "deg") == "-0.001"
    assert fmt(1.23456789, "units") == "1.2346" and fmt(2.5, "mm") == "2.50"
    assert fmt(float("nan"), "deg") == "—" and fmt(float("inf"), "mm") == "—"
    with pytest.raises(ValueError, match="unit must be one of"):
        fmt(1.0, "furlong")


def test_no_number_in_a_readout_shows_noise_or_negative_zero(app, hp):
    for text in (app.readout.value, hp.readout.value):
        numbers = re.findall(r">(-?\d+\.\d+)<", text)
        assert numbers and not [n for n in numbers if re.fullmatch(r"-0\.0+", n)]
        no_residual = re.sub(r"residual[^<]*<b[^>]*>[^<]*", "", text)  # the residual is in e-notation on purpose
        assert not re.search(r"\de[-+]\d", no_residual)  # no 1e-15 anywhere else
    assert "wheelbase_change_mm</td><td style='text-align:right'>0.00<" in hp.readout.value


# ---- controls --------------------------------------------------------------------------

from dws_nb.ui import controls as C  # noqa: E402


def test_every_slider_row_keeps_a_200px_track_and_a_reset(app):
    assert C.SLIDER_MIN_PX - C.LABEL_PX - C.VALUE_BOX_PX >= 200
    for p in paper.PARAMETERS:
        s = app.sliders[p.name]
        assert s.layout.min_width == f"{C.SLIDER_MIN_PX}px" and s.readout and s.layout.width == "auto"
    s = app.sliders["xUCAout"]
    s.value = 2.5
    row = next(r for sec in app.sections for r in sec.body.children if getattr(r, "children", ())[:1] == (s,))
    row.children[1].click()  # its own reset
    assert s.value == 2.0 and app.params() == dict(paper.BASELINE)
    css = C.baseline_ticks_css(app.sliders, dict(paper.BASELINE))
    assert ".dws-slider-beta .noUi-target::after{left:calc(43.63% - 1px)}" in css  # (-0.4 + 3.14) / 6.28


def test_sections_open_together(app):
    for sec in app.sections:
        sec.header.value = True
    assert all(sec.body.layout.display == "flex" for sec in app.sections)
    app.sections[2].header.value = False
    assert app.sections[2].body.layout.display == "none" and app.sections[3].body.layout.display == "flex"


def test_play_steps_the_slider_and_follows_a_move(app):
    play, beta = app.play.play, app.sliders["beta"]
    play.value = C.PLAY_FRAMES
    assert beta.value == pytest.approx(beta.max) and app.params()["beta"] == pytest.approx(3.14)
    play.value = 0
    assert beta.value == pytest.approx(beta.min)
    beta.value = 0.0
    assert play.value == round(C.PLAY_FRAMES * (0.0 - beta.min) / (beta.max - beta.min))
    app.play.speed.value = 4.0
    assert play.interval == round(C.PLAY_INTERVAL_MS / 4) and play.show_repeat and not play.repeat
    assert "dws-play-beta" in app.play.widget._dom_classes


def test_a_value_echoed_with_float_noise_is_no_change(app):
    before = app.result
    app.sliders["beta"].value = -0.4 + 1e-13
    assert app.result is before  # not solved again, so the message stays the neutral rule's
    assert "neutral" in app.status.value and "previous" not in app.status.value


def test_a_long_message_wraps_and_a_list_is_shown_on_demand():
    html_ = C.status_html("error", "x" * 500, ["a: missing", "b: bad"])
    assert "white-space:normal" in html_ and "<details" in html_ and "show all 2" in html_
    assert "<li>a: missing</li>" in html_ and "<details" not in C.status_html("ok", "fine")


# ---- scene: a floor, a tyre, overlays, ghost, camera fit -------------------------------------

import pythreejs as three  # noqa: E402

from dws_nb.ui.scene_geometry import PATCH_LENGTH_FRACTION, TYRE_WIDTH_FRACTION, tyre_segments  # noqa: E402


def _objects(obj):
    yield obj
    for c in getattr(obj, "children", ()):
        yield from _objects(c)


@pytest.mark.parametrize("mode", ["paper", "hardpoint"])
def test_no_object_sets_an_euler_rotation_and_the_floor_lies_flat(app, hp, mode):
    scene = app.scene if mode == "paper" else hp.scene
    objects = list(_objects(scene.scene))
    assert not [o for o in objects if isinstance(o, three.GridHelper)]
    assert all(tuple(o.rotation) == (0.0, 0.0, 0.0, "XYZ") for o in objects if hasattr(o, "rotation"))
    floor = np.asarray(scene._floor_pos.array, float)
    z = (scene.ground_z - scene.center[2]) * scene.layout.scale
    assert floor[:, 2] == pytest.approx(z, abs=1e-5)  # every floor line in the ground plane
    joints = np.asarray(scene.joints.xyz, float)
    assert joints[:, 2].min() >= z - 1e-5  # and under the linkage
    assert np.ptp(floor[:, 0]) > np.ptp(joints[:, 0]) and np.ptp(floor[:, 1]) > np.ptp(joints[:, 1])


def test_joints_are_dots_of_the_links_shader_seen_from_every_view():
    """Each joint is two very short segments from its point (a wide line's round end caps
    draw a disc), in directions no view of either layout looks along, so one is drawn in
    every view; colours per joint; no ``Points`` (its own shader program) in any scene."""
    xyz = np.array([[0.0, 0.0, 0.0], [1.5, -2.0, 0.25]])
    dots = Dots(xyz, [ORANGE, (0.0, 0.0, 1.0)], 14.0)
    segs = np.asarray(dots.geometry.positions, float)
    assert segs.shape == (4, 2, 3) and dots.xyz == pytest.approx(xyz)
    assert segs[:, 0] == pytest.approx(np.repeat(xyz, 2, 0))
    reach = segs[:, 1] - segs[:, 0]
    assert np.linalg.norm(reach, axis=1) == pytest.approx(np.full(4, DOT_REACH), rel=1e-3)  # float32
    for view in (*PAPER.views.values(), *HARDPOINTS.views.values()):
        d = np.asarray(view) / np.linalg.norm(view)
        assert np.linalg.norm(np.cross(reach[:2] / DOT_REACH, d), axis=1).max() > 0.5  # seen side-on enough
    assert tuple(dots.rgb[0]) == pytest.approx(ORANGE) and np.asarray(dots.geometry.colors).shape == (4, 2, 3)
    dots.move(xyz + 1.0)
    assert dots.xyz == pytest.approx(xyz + 1.0)
    dots.paint([(0.0, 1.0, 0.0)] * 2)
    assert dots.rgb == pytest.approx(np.array([[0.0, 1.0, 0.0]] * 2))
    assert dots.mesh.material.linewidth == 14.0 and dots.mesh.frustumCulled is False


@pytest.mark.parametrize("mode", ["paper", "hardpoint"])
def test_no_scene_draws_points(app, hp, mode):
    scene = app.scene if mode == "paper" else hp.scene
    assert not [o for o in _objects(scene.scene) if isinstance(o, three.Points)]


def test_the_tyre_has_its_radius_width_and_contact_patch():
    centre, axis, r = np.array([10.0, 700.0, 260.0]), np.array([0.0, 1.0, 0.0]), 260.0
    segs = tyre_segments(centre, axis, r, np.array([10.0, 700.0, 0.0]))
    ends = segs[:-4].reshape(-1, 3)  # the tyre without its contact patch
    lateral = (ends - centre) @ axis
    radial = np.linalg.norm((ends - centre) - np.outer(lateral, axis), axis=1)
    assert radial.max() == pytest.approx(r) and np.ptp(lateral) == pytest.approx(TYRE_WIDTH_FRACTION * r)
    patch = segs[-4:].reshape(-1, 3)
    assert patch[:, 2] == pytest.approx(0.0) and np.ptp(patch[:, 0]) == pytest.approx(PATCH_LENGTH_FRACTION * r)


def test_overlays_show_the_steering_axis_instant_and_roll_centres(hp):
    hp.toggles["axis"].value = hp.toggles["ic"].value = hp.toggles["rc"].value = True
    hp.travel.value = 10.0
    pose = solver.solve(hp.design, 10.0, 0.0)
    met = M.compute(pose)
    axis = hp.scene.overlays["axis"]
    start, end = axis.segments[0]
    assert start[2] == pytest.approx(hp.scene.ground_z)  # from the ground ...
    k = pose.points["uca_outer"] - pose.points["lca_outer"]
    assert np.cross(end - start, k) == pytest.approx(np.zeros(3), abs=1e-6)  # ... along L -> U
    fvic, svic = hp.scene.overlays["ic"].points
    assert fvic[1:] == pytest.approx([float(met["fvic_y_mm"]), float(met["fvic_z_mm"])])
    assert svic[[0, 2]] == pytest.approx([float(met["svic_x_mm"]), float(met["svic_z_mm"])])
    rc = hp.scene.overlays["rc"].points[0]
    assert rc[1] == 0.0 and rc[2] - hp.scene.ground_z == pytest.approx(float(met["roll_center_z_mm"]))
    assert hp.scene.overlays["rc"].lines.visible and hp.scene.overlays["ic"].dots.mesh.visible
    sent = np.asarray(hp.scene.overlays["rc"].dots.xyz, float)[0] / HARDPOINTS.scale + hp.scene.center
    assert sent == pytest.approx(rc, abs=1e-2)


def _in_view(scene, points) -> bool:
    """All ``points`` (model units) inside the camera's field of view."""
    x, y, z, w = scene.camera.quaternion
    R = np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
                  [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
                  [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]])
    cam = (np.asarray(points, float) - scene.center) * scene.layout.scale - np.array(scene.camera.position)
    local = cam @ R  # camera frame: looks down -z
    t = np.tan(np.radians(scene.camera.fov) / 2)
    depth = -local[:, 2]
    return bool(np.all(depth > 0) and np.all(np.abs(local[:, 1]) < t * depth)
                and np.all(np.abs(local[:, 0]) < t * scene.camera.aspect * depth))


def test_the_camera_is_fitted_again_when_the_design_changes(hp):
    hp.preset.value = "car_sla_front"
    pose = solver.solve(hp.design)
    assert hp.design.name == D.load_preset("car_sla_front").name
    for view in ("3D", "front", "side", "top"):
        hp.view_buttons.value = view
        assert _in_view(hp.scene, [pose.points[n] for n, _ in HARDPOINTS.joints]), view
    drawn = np.asarray(hp.scene.joints.xyz, float) / HARDPOINTS.scale + hp.scene.center
    assert drawn == pytest.approx(np.array([pose.points[n] for n, _ in HARDPOINTS.joints]), abs=1e-2)


def test_the_pinned_curves_are_made_when_first_pinned_under_the_live_ones():
    fresh = PaperExplorer()
    assert fresh.reference is None and fresh.figure.marks == [fresh.shade, fresh.curves, fresh.marker]
    fresh.pin_button.value = True
    assert fresh.figure.marks == [fresh.shade, fresh.reference, fresh.curves, fresh.marker]
    assert fresh.reference.scales == fresh.curves.scales and fresh.reference.visible
    fresh.pin_button.value = False
    assert not fresh.reference.visible and len(fresh.figure.marks) == 4


def test_pin_keeps_a_ghost_and_dashed_curves_in_both_tabs(app, hp):
    app.pin_button.value = True
    ghost = np.asarray(app.scene.ghost.positions).copy()
    assert app.scene.ghost_mesh.visible and np.array_equal(ghost, np.asarray(app.scene.links.positions))
    assert app.reference.visible and app.reference.line_style == "dashed"
    assert np.array_equal(np.asarray(app.reference.y), np.asarray(app.curves.y), equal_nan=True)
    app.sliders["xUCAout"].value = 2.3
    assert np.array_equal(np.asarray(app.scene.ghost.positions), ghost)  # the reference stays
    assert not np.array_equal(np.asarray(app.reference.y), np.asarray(app.curves.y), equal_nan=True)
    app.pin_button.value = False
    assert not app.scene.ghost_mesh.visible and not app.reference.visible
    hp.pin_button.value = True
    pinned = np.asarray(hp.ref_travel[0].y).copy()
    hp.rack.value = 10.0
    assert hp.scene.ghost_mesh.visible and np.array_equal(np.asarray(hp.ref_travel[0].y), pinned)
    assert not np.allclose(np.asarray(hp.lines_travel[0].y), pinned)


# ---- hardpoint tab: the selector, upload errors, panels; the explorer's modes ----------------

def test_an_uploaded_design_shows_its_name_in_the_selector(hp):
    data = D.design_to_dict(D.load_preset("car_sla_front"))
    data["name"] = "my car"
    hp.upload.value = _upload("car.json", json.dumps(data).encode())
    assert hp.preset.value == "my car (uploaded)" and hp.preset.options[-1] == "my car (uploaded)"
    hp.preset.value = "fs_front"  # back to a preset: its design
    assert hp.design.name == D.load_preset("fs_front").name and "(uploaded)" not in hp.preset.options


def test_upload_errors_give_a_summary_and_the_whole_list(hp):
    hp.upload.value = _upload("broken.json", b'{"name": "x", "units": "inch"}')
    status = hp.status.value
    assert "broken.json was not loaded, the current design is kept: 5 problems, the first: axes: missing" in status
    assert "show all 5" in status and "<li>units: must be &#x27;mm&#x27;" in status
    hp.upload.value = _upload("notjson.json", b"{nope")
    assert "notjson.json was not loaded" in hp.status.value and "<details" not in hp.status.value


def test_a_panel_and_a_mode_plug_in():
    e = Explorer()
    assert e.tabs.titles == ("Paper model", "Hardpoints (mm)", "Axle")
    k = e.add_mode("Mine", lambda width, height: type("Mine", (), {"widget": w.HTML("my view")})())
    assert e.tabs.titles[k] == "Mine" and e.modes[k] is None
    e.tabs.selected_index = k
    assert e.tabs.children[k].value == "my view"
    e.tabs.selected_index = 1
    assert e.hardpoint.add_panel("Mine", w.HTML("mine")) == 3
    assert e.hardpoint.panels.titles == ("Curves", "Sensitivity", "Optimise", "Mine")


def test_the_axle_tab_is_built_when_opened_in_the_shared_layout():
    from dws_nb.ui.axle_mode import AxleExplorer

    e = Explorer()
    assert e.axle is None
    e.tabs.selected_index = 2
    assert isinstance(e.axle, AxleExplorer) and e.tabs.children[2] is e.axle.widget
    classes = {c for wid in _widgets(e.axle.widget) for c in getattr(wid, "_dom_classes", ())}
    assert {"dws-app", "dws-row", "dws-controls", "dws-view", "dws-bottom", "dws-readout", "dws-status",
            "dws-slider-roll_deg", "dws-play-roll_deg", "dws-play-rack_mm", "dws-curves"} <= classes


def _widgets(root):
    yield root
    for c in getattr(root, "children", ()):
        if isinstance(c, w.Widget):
            yield from _widgets(c)


# ---- hardpoint tab: the sensitivity and optimise panels -----------------------------------

def _click_bar(chart, i):
    """What bqplot's front end sends when bar ``i`` is clicked."""
    chart.bars._handle_custom_msgs(chart.bars, {"event": "element_click", "data": {"index": i, "x": "", "y": 0.0}})


def test_the_tornado_follows_the_pose_only_while_shown_and_a_click_selects_the_coordinate(hp):
    t = hp.tornado
    assert hp.panels.titles[1] == "Sensitivity" and t.output.value == "bump_steer_deg_per_mm"
    shown = list(t.chart.bars.y)
    hp.travel.value, hp.rack.value = 20.0, 6.0
    assert hp._sensitivity.stale and list(t.chart.bars.y) == shown  # hidden: not recomputed
    hp.panels.selected_index = 1
    S = dws_nb.sensitivity(hp.design, 20.0, 6.0)
    want = S.ranked("bump_steer_deg_per_mm", (), 10)
    assert list(t.chart.bars.x) == [f"{p} {a}" for p, a, _ in want] and "travel 20 mm, rack 6 mm" in t.note.value
    hp.travel.value = -10.0  # shown: recomputed with every change
    assert list(t.chart.bars.y) == [v for *_, v in dws_nb.sensitivity(hp.design, -10.0, 6.0).ranked(
        "bump_steer_deg_per_mm", (), 10)]
    k = next(i for i, (p, _, _) in enumerate(t.rows) if p != hp.point.value)
    point, axis, _ = t.rows[k]
    _click_bar(t.chart, k)
    assert hp.point.value == point and f"selected: {point} {axis}" in hp.nudge_title.value
    box = hp.coords["xyz".index(axis)]
    assert "dws-nudge-selected" in box._dom_classes
    assert [b for b in hp.coords if "dws-nudge-selected" in b._dom_classes] == [box]
    assert box.value == pytest.approx(getattr(hp.design, point)["xyz".index(axis)])
    box.value += 1.0  # the student nudges it
    assert getattr(hp.design, point)["xyz".index(axis)] == pytest.approx(box.value)
    # a new design redraws the shown chart
    hp.preset.value = "car_sla_front"
    want = dws_nb.sensitivity(hp.design, -10.0, 6.0).ranked("bump_steer_deg_per_mm", (), 10)
    assert list(t.chart.bars.x) == [f"{p} {a}" for p, a, _ in want]


def test_a_damper_point_bar_opens_it_in_the_editor_and_a_design_without_dampers_still_works(hp):
    hp.panels.selected_index = 1
    hp.tornado.output.value = "motion_ratio"
    k = next(i for i, (p, _, _) in enumerate(hp.tornado.rows) if p.startswith("damper_"))
    point, axis, _ = hp.tornado.rows[k]
    _click_bar(hp.tornado.chart, k)
    assert hp.point.value == point and hp.coords[0].value == getattr(hp.design, point)[0]
    hp.preset.value = "paper_baseline"  # no damper points: the editor falls back to the others
    assert hp.point.value in D.POINT_NAMES and tuple(hp.point.options) == D.POINT_NAMES and "OK" in hp.status.value
    assert "motion_ratio" not in hp.tornado.output.options


def test_optimise_apply_sets_the_design_with_a_note_and_discard_keeps_it(hp):
    from dws_nb.ui.hardpoint_mode import OPTIMISED

    o = hp.optimiser
    assert hp.panels.titles[2] == "Optimise"
    start = hp.design
    o.set_free({"tie_inner": "z"})
    o.run_button.click()
    assert o.wait(60) and o.result is not None
    o.discard_button.click()
    assert hp.design is start
    o.run_button.click()
    assert o.wait(60)
    new = o.result.design
    o.apply_button.click()
    assert hp.design is new and OPTIMISED in hp.status.value
    assert hp.coords[2].value == pytest.approx(new.tie_inner[2]) or hp.point.value != "tie_inner"
    bump = [float(v) for v in dws_nb.sweep(new, travel_mm=[-30.0, 0.0, 30.0])["bump_steer_deg_per_mm"]]
    before = [float(v) for v in dws_nb.sweep(start, travel_mm=[-30.0, 0.0, 30.0])["bump_steer_deg_per_mm"]]
    assert np.abs(bump).sum() < np.abs(before).sum()  # the applied design has less bump steer
    # a design with other hardpoints: the panel offers those
    hp.preset.value = "paper_baseline"
    assert ("damper_chassis", "x") in o.free and not o.free[("damper_chassis", "x")].value
    assert len(o.free_box.children) == len(hp.design.hardpoints)
    assert o.rows[0].output.options == M.output_keys(hp.design)


def _core_reason(design, point, xyz) -> str:
    """The core's own refusal of ``point`` at ``xyz`` (the design file's validation)."""
    data = D.design_to_dict(design)
    data["hardpoints"][point] = [float(c) for c in xyz]
    with pytest.raises(ValueError) as refused:
        D.design_from_dict(data, source="edited design")
    return str(refused.value)


@pytest.mark.parametrize("y, why", [(1_000_000.0, "MAX_COORDINATE_MM"), (6_000.0, "mm from wheel_center")])
def test_a_coordinate_far_away_is_refused_with_the_cores_reason(hp, y, why):
    """1,000,000 mm is beyond any coordinate; 6,000 mm beyond 5 m from the wheel centre."""
    hp.point.value = "tie_outer"
    before = hp.design
    reason = _core_reason(before, "tie_outer", [before.tie_outer[0], y, before.tie_outer[2]])
    assert why in reason
    hp.coords[1].value = y
    assert hp.design is before
    status = html.unescape(hp.status.value)
    assert "ERROR" in status and "That move was not applied" in status
    assert reason.split(", got")[0] in status  # the core's reason, word for word
    assert hp.coords[1].value == pytest.approx(before.tie_outer[1])  # the box shows the kept design
    hp.coords[1].value = before.tie_outer[1] + 2.0  # and the next move works
    assert hp.design.tie_outer[1] == pytest.approx(before.tie_outer[1] + 2.0)


# ---- paper tab: the sensitivity panel -------------------------------------------------------

def test_the_paper_tornado_focuses_the_clicked_parameters_slider(app):
    assert app.analysis.titles == ("Curves", "Sensitivity") and app.tornado is None  # built when opened
    app.sliders["beta"].value = -0.2
    assert app._sensitivity.stale
    app.analysis.selected_index = 1
    t = app.tornado
    assert app.analysis.children[1] is t.widget
    app.sliders["beta"].value = -0.3  # shown: follows the sliders
    assert list(t.chart.bars.y) == [v for _, v in dws_nb.paper_sensitivity(app.params()).ranked("camber", 10)]
    t.quantity.value = "beta_cr"
    k = next(i for i, (n, _) in enumerate(t.rows) if paper.PARAMETER_BY_NAME[n].group not in ("motion", "upper arm"))
    name = t.rows[k][0]
    section = next(s for s in app.sections if s.title == paper.PARAMETER_BY_NAME[name].group)
    assert not section.header.value
    _click_bar(t.chart, k)
    assert section.header.value and section.body.layout.display == "flex"
    assert [n for n, r in app.rows.items() if "dws-focus" in r._dom_classes] == [name]
    assert app.sliders[name] in app.rows[name].children


import html  # noqa: E402


import ipywidgets as w  # noqa: E402


# ---- serving -------------------------------------------------------------------------------

import subprocess  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

from dws_nb import cli  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent


def test_the_notebook_has_one_source_inside_the_package():
    shipped = cli.explorer_notebook()
    assert shipped == cli.UI_DIR / "app" / "DWS_Explorer.ipynb"
    assert (ROOT / "notebooks" / "DWS_Explorer.ipynb").resolve() == shipped.resolve()  # the repo's is a link
    assert not [p for p in shipped.parent.iterdir() if p.suffix == ".py"]  # the kernel's cwd shadows no module
    with pytest.raises(cli.UsageError, match="not found"):
        cli.explorer_notebook("/nowhere.ipynb")


def test_serve_preheats_culls_and_uses_the_offline_template():
    args = cli._parser().parse_args(["serve", "--port", "9999", "--cull-idle", "30"])
    cmd, env = cli.serve_command(cli.explorer_notebook(), args)
    assert "--VoilaConfiguration.preheat_kernel=True" in cmd and "--template=dws" in cmd
    assert '--VoilaKernelManager.kernel_pools_config={"default": {"pool_size": 1}}' in cmd
    assert "--MappingKernelManager.cull_idle_timeout=30" in cmd and "--MappingKernelManager.cull_connected=False" in cmd
    assert f"--VoilaKernelManager.fill_delay={cli.SERVE_FILL_DELAY_S:g}" in cmd  # the next kernel waits for the page
    template = Path(env["JUPYTER_PATH"].split(":")[0]) / "voila" / "templates" / "dws" / "index.html.j2"
    assert template.is_file() and "https://" not in template.read_text()  # links nothing outside
    for bad in (["--pool-size", "-1"], ["--cull-idle", "0"], ["--fill-delay", "-1"], ["--fill-delay", "nan"]):
        with pytest.raises(cli.UsageError):
            cli.serve_command(cli.explorer_notebook(), cli._parser().parse_args(["serve", *bad]))
    assert cli.main(["serve", "--notebook", "/nowhere.ipynb"]) == 2


def test_serve_preloads_the_scripts_the_page_asks_for(tmp_path):
    """The recorded scripts are files of this installation (after an upgrade of Voila or a
    widget library, record them again: ``python benchmarks/bench_app.py --record-preload``),
    they reach the page template, and a script of another version is left out, not asked for."""
    recorded = json.loads(cli.PRELOAD_LIST.read_text())["scripts"]
    assert recorded and cli.preload_scripts() == recorded, "stale list: run benchmarks/bench_app.py --record-preload"
    assert any(s.startswith("voila/labextensions/jupyter-threejs/") for s in recorded)
    cmd, env = cli.serve_command(cli.explorer_notebook(), cli._parser().parse_args(["serve"]))
    resources = next(c for c in cmd if c.startswith("--VoilaConfiguration.resources="))
    assert json.loads(resources.partition("=")[2]) == {"preload": recorded}
    template = Path(env["JUPYTER_PATH"].split(":")[0]) / "voila" / "templates" / "dws" / "index.html.j2"
    assert "resources.preload" in template.read_text() and "index.css" not in template.read_text().split("#}")[-1]
    other = tmp_path / "preload.json"
    other.write_text(json.dumps({"scripts": ["voila/static/0000.voila.js", "voila/labextensions/nowhere/static/1.js",
                                             recorded[0]]}))
    assert cli.preload_scripts(other) == [recorded[0]]


def test_the_wheel_ships_the_notebook_and_template(tmp_path):
    """``pip install dws_nb[app]`` then ``dws-nb serve`` outside the repository: the wheel
    holds the notebook and the page template, and the installed cli finds them."""
    subprocess.run([sys.executable, "-m", "pip", "wheel", "-q", "--no-deps", str(ROOT), "-w", str(tmp_path)],
                   check=True, capture_output=True, timeout=300)
    wheel = next(tmp_path.glob("dws_nb-*.whl"))
    target = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target), str(wheel)],
                   check=True, capture_output=True, timeout=300)
    code = ("from dws_nb import cli; a = cli._parser().parse_args(['serve']); nb = cli.explorer_notebook(); "
            "cmd, env = cli.serve_command(nb, a); print(nb); print(env['JUPYTER_PATH'].split(':')[0])")
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, check=True,
                         env={"PYTHONPATH": str(target), "PATH": "/usr/bin:/bin"}).stdout.split()
    nb, jupyter = Path(out[0]), Path(out[1])
    assert nb.is_relative_to(target) and nb.read_bytes() == (ROOT / "notebooks" / "DWS_Explorer.ipynb").read_bytes()
    assert (jupyter / "voila" / "templates" / "dws" / "index.html.j2").is_file() and jupyter.is_relative_to(target)
