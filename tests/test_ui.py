"""The explorer driven in-process: sliders -> solver -> scene, readouts, status, curves."""

import numpy as np
import pytest

import dws_nb
from dws_nb import paper
from dws_nb.ui import PaperExplorer
from dws_nb.ui.controls import slider_limits
from dws_nb.ui.scene import ORANGE, PAPER, look_at_quaternion

JOINT_INDEX = PAPER.joint_index


@pytest.fixture
def app():
    return PaperExplorer()


def _scene_point(app, name):
    return np.asarray(app.scene._joint_pos.array[JOINT_INDEX[name]], dtype=float) / PAPER.scale + app.scene.center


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
    rod_gap = np.linalg.norm(_scene_point(app, "Rodout") - _scene_point(app, "UprightS"))
    assert rod_gap == pytest.approx(1.27, abs=0.01)  # the open joint is drawn open
    assert tuple(app.scene._joint_col.array[JOINT_INDEX["Rodout"]]) == pytest.approx(ORANGE)
    # the next change still works
    app.sliders["xRodout"].value = 1.8
    assert "OK" in app.status.value
    assert tuple(app.scene._joint_col.array[JOINT_INDEX["Rodout"]]) != pytest.approx(ORANGE)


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


def test_hardpoint_mode_shows_the_metrics_of_the_pose(hp):
    for cls in ("dws-slider-travel_mm", "dws-slider-rack_mm"):
        assert cls in (hp.travel._dom_classes + hp.rack._dom_classes)
    hp.travel.value = 20.0
    hp.rack.value = 5.0
    met = M.compute(solver.solve(hp.design, 20.0, 5.0))
    assert _value_of(hp.readout.value, "camber_deg") == f"{float(met['camber_deg']):.4g}"
    assert _value_of(hp.readout.value, "toe_deg") == f"{float(met['toe_deg']):.4g}"
    assert M.HELP["camber_deg"] in hp.readout.value  # sign rule as the row's tooltip
    pose = solver.solve(hp.design, 20.0, 5.0)
    k = HARDPOINTS.joint_index["tie_outer"]
    drawn = np.asarray(hp.scene._joint_pos.array[k], float) / HARDPOINTS.scale + hp.scene.center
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
