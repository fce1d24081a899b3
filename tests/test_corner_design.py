import dataclasses
import json
import os

import numpy as np
import pytest

import dws_nb
from dws_nb import jsonfile
from dws_nb.corner import design as D
from dws_nb.corner import from_paper as FP


def preset_dict(name="fs_front"):
    return json.loads(D.preset_path(name).read_text(encoding="utf-8"))


def write(tmp_path, data, name="d.json"):
    p = tmp_path / name
    p.write_text(json.dumps(data) if not isinstance(data, str) else data, encoding="utf-8")
    return p


# ----------------------------------------------------------------------------- values


def test_presets_load_and_are_values():
    for name in D.PRESETS:
        d = dws_nb.load_preset(name)
        assert isinstance(d, D.Design) and d.corner == "front-left" and d.side == 1
        for n, p in d.hardpoints.items():
            assert p.shape == (3,) and p.dtype == np.float64 and not p.flags.writeable
        with pytest.raises(dataclasses.FrozenInstanceError):
            d.name = "x"
        with pytest.raises(ValueError):
            d.uca_outer[0] = 1.0  # read-only arrays
    fs = dws_nb.load_preset("fs_front")
    assert fs.has_damper and fs.damper_outer_on == "lca" and fs.vehicle.spring_rate_n_per_mm == 35.0
    paper = dws_nb.load_preset("paper_baseline")
    assert not paper.has_damper and not paper.vehicle.has_anti_dive_data


def test_unknown_preset_is_named():
    with pytest.raises(ValueError, match="unknown preset 'nope'; the presets are: paper_baseline"):
        dws_nb.load_preset("nope")


def test_load_save_round_trip_is_exact(tmp_path):
    for name in D.PRESETS:
        d = dws_nb.load_preset(name)
        p = tmp_path / f"{name}.json"
        dws_nb.save_design(d, p)
        again = dws_nb.load_design(p)
        assert D.design_to_dict(again) == D.design_to_dict(d)
        for n in d.hardpoints:
            assert np.array_equal(getattr(again, n), getattr(d, n))  # floats kept exactly
    assert not [f for f in os.listdir(tmp_path) if f.endswith(".tmp")]


def test_save_is_atomic(tmp_path, monkeypatch):
    d = dws_nb.load_preset("fs_front")
    p = tmp_path / "keep.json"
    p.write_text("old content", encoding="utf-8")

    def boom(src, dst):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", boom)
    with pytest.raises(OSError, match="disk full"):
        dws_nb.save_design(d, p)
    assert p.read_text(encoding="utf-8") == "old content"  # the old file untouched
    assert os.listdir(tmp_path) == ["keep.json"]  # and no temporary file left behind


def test_replace_revalidates_and_does_not_mutate():
    d = dws_nb.load_preset("fs_front")
    e = dataclasses.replace(d, uca_outer=[-18.0, 548.0, 345.0])
    assert e.uca_outer[2] == 345.0 and d.uca_outer[2] == 340.0
    with pytest.raises(ValueError, match="hardpoints.uca_rear: coincides with uca_front"):
        dataclasses.replace(d, uca_rear=d.uca_front)


def test_mirror_flips_y_and_the_corner():
    d = dws_nb.load_preset("car_sla_front")
    r = dws_nb.mirror(d)
    assert r.corner == "front-right" and r.side == -1
    for n, p in d.hardpoints.items():
        assert np.array_equal(getattr(r, n), p * [1, -1, 1])
    back = dws_nb.mirror(r)
    assert back.corner == "front-left"
    assert D.design_to_dict(back) == D.design_to_dict(d)
    assert r.spin_axis[1] < 0  # outboard is -y on the right


# ----------------------------------------------------------------------------- rejection


def _mutate(fn):
    data = preset_dict()
    fn(data)
    return data


BAD_FILES = [
    (lambda d: d.update(colour="red"), "colour: unknown key"),
    (lambda d: d.pop("hardpoints"), "hardpoints: missing"),
    (lambda d: d["hardpoints"].pop("tie_outer"), "hardpoints.tie_outer: missing"),
    (lambda d: d["hardpoints"].update(ball="x"), "hardpoints.ball: unknown point"),
    (lambda d: d.update(units="in"), "units: must be 'mm', got 'in'"),
    (lambda d: d.update(axes="SAE"), "axes: must be 'ISO8855'"),
    (lambda d: d.update(corner="middle-left"),
     "corner: must be one of 'front-left', 'front-right', 'rear-left', 'rear-right', got 'middle-left'"),
    (lambda d: d["hardpoints"].update(uca_outer=[1.0, 2.0]), "hardpoints.uca_outer: must be three numbers"),
    (lambda d: d["hardpoints"].update(uca_outer=[1.0, "a", 2.0]), "hardpoints.uca_outer: must be three finite"),
    (lambda d: d["hardpoints"].update(uca_outer=[1.0, True, 2.0]), "hardpoints.uca_outer: must be three finite"),
    (lambda d: d["tire"].pop("loaded_radius"), "tire.loaded_radius: missing"),
    (lambda d: d["tire"].update(loaded_radius=-5), "tire.loaded_radius: must be positive"),
    (lambda d: d["tire"].update(width=200), "tire.width: unknown key"),
    (lambda d: d["vehicle"].update(mass=300), "vehicle.mass: unknown key"),
    (lambda d: d["vehicle"].update(front_brake_fraction=1.5), "vehicle.front_brake_fraction: must be between 0 and 1"),
    (lambda d: d["vehicle"].update(wheelbase=0), "vehicle.wheelbase: must be positive"),
    (lambda d: d.update(damper_outer_on="frame"), "damper_outer_on: must be one of 'lca', 'uca', 'upright'"),
    (lambda d: d["hardpoints"].pop("damper_chassis"), "hardpoints.damper_chassis: missing; a damper needs both"),
    (lambda d: d.update(name=5), "name: must be a string"),
    # degenerate geometry
    (lambda d: d["hardpoints"].update(lca_rear=d["hardpoints"]["lca_front"]),
     "hardpoints.lca_rear: coincides with lca_front (0 mm apart): the lower arm's pivot axis is undefined"),
    (lambda d: d["hardpoints"].update(tie_inner=d["hardpoints"]["tie_outer"]), "the tie rod has zero length"),
    (lambda d: d["hardpoints"].update(uca_outer=d["hardpoints"]["lca_outer"]), "the upright has zero length"),
    (lambda d: d["hardpoints"].update(spindle_point=d["hardpoints"]["wheel_center"]), "the spin axis is undefined"),
    (lambda d: d["hardpoints"].update(damper_outer=d["hardpoints"]["damper_chassis"]), "the damper has zero length"),
    (lambda d: d["hardpoints"].update(uca_outer=[(a + b) / 2 for a, b in zip(d["hardpoints"]["uca_front"],
                                                                              d["hardpoints"]["uca_rear"])]),
     "hardpoints.uca_outer: lies on the upper arm's pivot axis"),
    (lambda d: d["hardpoints"].update(tie_outer=[-9.0, 561.5, 232.5]),
     "hardpoints.tie_outer: lies on the steering axis lca_outer-uca_outer"),
    (lambda d: d["hardpoints"].update(spindle_point=[50.0, 610.0, 255.0]),
     "hardpoints.spindle_point: the spin axis wheel_center->spindle_point has no lateral"),
    (lambda d: d["hardpoints"].update(wheel_center=[0.0, -610.0, 255.0], spindle_point=[0.0, -560.0, 254.1]),
     "hardpoints.wheel_center: y must be > 0 for a front-left corner"),
]


@pytest.mark.parametrize("change, words", BAD_FILES)
def test_bad_files_are_rejected_whole_naming_the_key(tmp_path, change, words):
    p = write(tmp_path, _mutate(change))
    with pytest.raises(ValueError) as exc:
        dws_nb.load_design(p)
    assert words in str(exc.value)
    assert str(p) in str(exc.value) and "\n" not in str(exc.value)


def test_several_problems_are_all_reported(tmp_path):
    def change(d):
        d.update(units="cm", colour=1)
        d["hardpoints"].pop("uca_front")

    msg = str(pytest.raises(ValueError, dws_nb.load_design, write(tmp_path, _mutate(change))).value)
    assert "colour: unknown key" in msg and "units: must be 'mm'" in msg and "hardpoints.uca_front: missing" in msg


def test_non_finite_numbers_and_bad_json(tmp_path):
    text = D.preset_path("fs_front").read_text(encoding="utf-8").replace("610.0", "NaN", 1)
    with pytest.raises(ValueError, match=r"hardpoints.wheel_center: must be three finite numbers"):
        dws_nb.load_design(write(tmp_path, text))
    with pytest.raises(ValueError, match=r"not valid JSON: .* at line 1 column"):
        dws_nb.load_design(write(tmp_path, '{"units": "mm",'))
    with pytest.raises(ValueError, match="units: duplicate key"):
        dws_nb.load_design(write(tmp_path, '{"units": "mm", "units": "mm"}'))
    with pytest.raises(ValueError, match="a design must be a JSON object, got list"):
        dws_nb.load_design(write(tmp_path, "[1, 2]"))
    with pytest.raises(FileNotFoundError):
        dws_nb.load_design(tmp_path / "missing.json")


def test_toggle_at_the_design_position_is_rejected():
    d = dws_nb.load_preset("fs_front")
    L, U = d.lca_outer, d.uca_outer
    # move the upper arm's pivots so the arm's outer joint moves along the upright axis's normal:
    # put the upper arm's hinge on the line through U parallel to the upright -> tangent _|_ (U - L)
    e = (U - L) / np.linalg.norm(U - L)
    front = U - 250.0 * e + [120.0, 0.0, 0.0]
    rear = U - 250.0 * e + [-120.0, 0.0, 0.0]
    with pytest.raises(ValueError, match="the upper arm is at a toggle at the design position"):
        dataclasses.replace(d, uca_front=front, uca_rear=rear)


def test_lower_arm_vertical_cannot_drive_travel():
    d = dws_nb.load_preset("fs_front")
    with pytest.raises(ValueError, match="hardpoints.lca_outer: the lower arm's outer joint does not move vertically"):
        dataclasses.replace(d, lca_outer=[0.0, 207.5, 500.0])


# ----------------------------------------------------------------------------- the paper's model


def test_paper_baseline_preset_is_the_paper_pose_scaled():
    r = dws_nb.solve_paper()
    d = dws_nb.load_preset("paper_baseline")
    assert FP.PAPER_UNIT_MM == 100.0
    hp = FP.hardpoints_from_paper(r)
    for name, paper_name in FP.PAPER_POINT_MAP.items():
        p = r.points[paper_name]
        assert hp[name] == pytest.approx(100.0 * np.array([-p[1], p[0], p[2]]), abs=1e-12)
        assert getattr(d, name) == pytest.approx(hp[name], abs=1e-12)
    # the wheel added to the paper's upright is carried by it: at the baseline it is the preset's
    assert hp["wheel_center"] == pytest.approx(d.wheel_center, abs=1e-12)
    assert hp["spindle_point"] == pytest.approx(d.spindle_point, abs=1e-12)


def test_paper_pose_gives_caster_and_kpi_with_the_same_definitions():
    betas = np.linspace(-0.8, 0.2, 11)
    rs = dws_nb.solve_paper(beta=betas)
    sa = FP.steering_axis_from_paper(rs)
    assert sa["caster_deg"].shape == (11,)
    for k, b in enumerate(betas):
        r = dws_nb.solve_paper(beta=float(b))
        d = dws_nb.design_from_paper(r)
        m = dws_nb.design_metrics(d)
        assert m["caster_deg"] == pytest.approx(sa["caster_deg"][k], abs=1e-12)
        assert m["kpi_deg"] == pytest.approx(sa["kpi_deg"][k], abs=1e-12)
        # by hand: L -> U in paper axes is (dx, dy, dz); caster = atan2(-dx_iso, dz) = atan2(dy_paper, dz),
        # kpi = atan2(-dy_iso, dz) = atan2(-dx_paper, dz)
        k_paper = r.points["UprightU"] - r.points["UprightL"]
        assert m["caster_deg"] == pytest.approx(np.degrees(np.arctan2(k_paper[1], k_paper[2])), abs=1e-12)
        assert m["kpi_deg"] == pytest.approx(np.degrees(np.arctan2(-k_paper[0], k_paper[2])), abs=1e-12)
    base = dws_nb.design_metrics(dws_nb.load_preset("paper_baseline"))
    assert base["kpi_deg"] == pytest.approx(-7.5480, abs=1e-4)  # the paper's upright leans outboard at the top
    assert base["caster_deg"] == pytest.approx(0.0, abs=1e-12)  # both joints at paper y = 1


def test_paper_pose_that_does_not_assemble():
    r = dws_nb.solve_paper(xRodout=0.2)
    with pytest.raises(ValueError, match="did not assemble: Infeasible: the tie-rod loop"):
        dws_nb.design_from_paper(r)
    assert np.isnan(FP.steering_axis_from_paper(r)["kpi_deg"])


def test_save_keeps_permissions_and_writes_one_point_per_line(tmp_path):
    d = dws_nb.load_preset("fs_front")
    new = tmp_path / "new.json"
    dws_nb.save_design(d, new)
    assert new.stat().st_mode & 0o777 == D.NEW_FILE_MODE
    assert '    "uca_front": [110.0, 255.0, 287.0],' in new.read_text(encoding="utf-8").splitlines()
    old = tmp_path / "old.json"
    old.write_text("{}", encoding="utf-8")
    old.chmod(0o600)
    dws_nb.save_design(d, old)
    assert old.stat().st_mode & 0o777 == 0o600
    assert D.preset_path("fs_front").read_text(encoding="utf-8") == D.design_json(d)  # presets are save_design's


def test_non_utf8_file(tmp_path):
    p = tmp_path / "latin1.json"
    p.write_bytes(b'{"name": "\xe9"}')
    with pytest.raises(ValueError, match="not UTF-8 text"):
        dws_nb.load_design(p)


def test_a_design_the_solver_cannot_move_is_rejected_at_load():
    """Validation runs the solver's own check, so a loaded design never fails every solve."""
    data = D.design_to_dict(D.load_preset("fs_front"))
    # the upper arm's hinge axis almost along the arm (its outer joint 0.3 mm off the axis): it pins the arm
    data["hardpoints"]["uca_rear"] = [204.564819, 37.940485, 247.723264]
    with pytest.raises(ValueError, match="edited: the linkage moves less than"):
        D.design_from_dict(data, source="edited")


def test_an_integer_too_large_for_a_float_is_a_clear_error(tmp_path):
    data = D.design_to_dict(D.load_preset("fs_front"))
    text = D.design_json(D.load_preset("fs_front")).replace('"loaded_radius": 255.0', '"loaded_radius": 1' + "0" * 400)
    assert text != D.design_json(D.load_preset("fs_front"))
    f = tmp_path / "big.json"
    f.write_text(text)
    with pytest.raises(ValueError, match=r"tire.loaded_radius: must be within \+/-5000 .*an integer too large"):
        D.load_design(f)
    assert data  # the preset itself is untouched


# ----------------------------------------------------------------------------- hostile files and limits


def _error(tmp_path, data) -> str:
    with pytest.raises(ValueError) as exc:
        dws_nb.load_design(write(tmp_path, data))
    msg = str(exc.value)
    assert "\n" not in msg
    return msg


def test_a_hardpoint_beyond_5_m_of_the_wheel_centre_is_refused_with_the_distance(tmp_path):
    data = preset_dict("fs_front")
    w = data["hardpoints"]["wheel_center"]
    data["hardpoints"]["damper_chassis"] = [w[0], w[1], w[2] + 5000.5]
    msg = _error(tmp_path, data)
    assert "hardpoints.damper_chassis: 5000.5 mm from wheel_center; at most 5000 mm is accepted" in msg
    assert "MAX_HARDPOINT_DISTANCE_MM" in msg
    data["hardpoints"]["damper_chassis"] = [w[0], w[1], w[2] + 4999.0]  # inside the rule: a design
    assert D.design_from_dict(data).damper_chassis[2] == w[2] + 4999.0


@pytest.mark.parametrize("value", [1e20, 1e17, -2e5, 1e308])
def test_coordinates_beyond_the_absolute_limit_are_refused(tmp_path, value):
    """The issue's 1e20 mm design loaded and its "ok" rows changed link lengths by 9.57 mm."""
    data = preset_dict("paper_baseline")
    data["hardpoints"]["uca_front"][0] = value
    msg = _error(tmp_path, data)
    assert "hardpoints.uca_front: must be three finite numbers [x, y, z] in mm, each within +/-100000" in msg
    assert "MAX_COORDINATE_MM" in msg


def test_moving_the_whole_design_far_away_is_refused_by_the_absolute_limit():
    d = dws_nb.load_preset("fs_front")
    far = {n: p + [2e5, 0.0, 0.0] for n, p in d.hardpoints.items()}
    with pytest.raises(ValueError, match=r"hardpoints.wheel_center: must be three finite numbers .* within \+/-100000"):
        dataclasses.replace(d, **far)
    near = {n: p + [9e4, 0.0, 0.0] for n, p in d.hardpoints.items()}  # 90 m ahead: still a design
    moved = dataclasses.replace(d, **near)
    assert dws_nb.design_metrics(moved)["camber_deg"] == pytest.approx(dws_nb.design_metrics(d)["camber_deg"],
                                                                      abs=1e-9)


@pytest.mark.parametrize("corner", [[], {}, 1, None, True, ["front-left"]])
def test_corner_of_the_wrong_type_is_one_clear_error(tmp_path, corner):
    data = preset_dict()
    data["corner"] = corner
    assert f"corner: must be one of 'front-left', 'front-right', 'rear-left', 'rear-right', got {corner!r}" in _error(tmp_path, data)


@pytest.mark.parametrize("key, value, words", [
    ("damper_outer_on", [], "damper_outer_on: must be one of 'lca', 'uca', 'upright', got []"),
    ("damper_outer_on", {"a": 1}, "damper_outer_on: must be one of"),
    ("units", ["mm"], "units: must be 'mm', got ['mm']"),
    ("axes", {}, "axes: must be 'ISO8855'"),
    ("name", ["x"], "name: must be a string"),
    ("hardpoints", [], "hardpoints: must be an object"),
    ("tire", [1], "tire: must be an object"),
    ("vehicle", "fast", "vehicle: must be an object"),
])
def test_every_top_level_key_is_type_checked(tmp_path, key, value, words):
    data = preset_dict()
    data[key] = value
    assert words in _error(tmp_path, data)


@pytest.mark.parametrize("text, words", [
    ("[" * 100_000, "nested more than 8 levels deep"),
    ("{" * 9, "nested more than 8 levels deep"),
    ('{"name": "' + "[" * 50 + '"}', "units: missing"),  # brackets inside a string do not count
    ("\ufeff{}", "byte order mark"),
    ("", "not valid JSON"),
    ('{"units": "mm"', "not valid JSON"),
    ('{"units": 1' + "0" * 5000 + "}", "Exceeds the limit"),  # Python's int-string limit, as one error
])
def test_hostile_texts_are_one_clear_error(tmp_path, text, words):
    assert words in _error(tmp_path, text)


def test_oversize_text_is_refused_before_parsing():
    with pytest.raises(ValueError, match=f"a design file may have at most {jsonfile.MAX_DESIGN_BYTES}"):
        D.design_from_json(" " * (jsonfile.MAX_DESIGN_BYTES + 1))
    with pytest.raises(TypeError, match="the design text must be a str, got bytes"):
        D.design_from_json(b"{}")


def test_load_design_refuses_what_is_not_a_regular_file(tmp_path):
    fifo = tmp_path / "fifo.json"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="is a FIFO"):  # checked before opening: does not block
        dws_nb.load_design(fifo)
    with pytest.raises(ValueError, match="is a directory"):
        dws_nb.load_design(tmp_path)
    with pytest.raises(ValueError, match="is a character device"):
        dws_nb.load_design("/dev/zero")


@pytest.mark.parametrize("value, words", [
    (1e308, "tire.loaded_radius: must be within +/-5000"),
    (True, "tire.loaded_radius: must be a number, got True"),
    ("279", "tire.loaded_radius: must be a number, got '279'"),
])
def test_loaded_radius_is_checked(tmp_path, value, words):
    data = preset_dict()
    data["tire"]["loaded_radius"] = value
    assert words in _error(tmp_path, data)


def test_an_edit_the_solver_cannot_move_is_refused_like_a_file():
    """dataclasses.replace runs the solver's own check too: no Design value fails every solve."""
    d = dws_nb.load_preset("fs_front")
    with pytest.raises(ValueError, match="invalid design: the linkage moves less than"):
        dataclasses.replace(d, uca_rear=[204.564819, 37.940485, 247.723264])
    with pytest.raises(ValueError, match=r"invalid design: damper_outer_on: must be one of .* got \['lca'\]"):
        dataclasses.replace(d, damper_outer_on=np.array(["lca"]))


#: Point values for the fast path's check: plain ones it takes, and every other kind, which
#: the number door decides (accepting some, refusing the rest with its message).
POINT_VALUES = [
    [1.0, -2.5, 3.0], (1.0, 2, -0.0), [0, 0, 0], np.array([1.0, 2.0, 3.0]), np.array([1.0, 2.0, 3.0])[::-1],
    [1e5, -1e5, 99999.99], [1e-100, -1e-100, 0.0], [1e-101, 0.0, 0.0], [1e5 + 1e-9, 0.0, 0.0], [10**6, 0, 0],
    [10**400, 0, 0], [np.nan, 0.0, 0.0], [np.inf, 0.0, 0.0], [True, 0.0, 0.0], [np.float64(1.0), 2.0, 3.0],
    np.array([1, 2, 3]), np.array([1.0, 2.0, 3.0], dtype=np.float32), np.array([[1.0, 2.0, 3.0]]), [1.0, 2.0],
    [1.0, 2.0, "3"], [1.0, 2.0, None], [1.0, 2.0, 1 + 2j], "1,2,3", None, np.array([1.0, np.nan, 3.0]),
]


@pytest.mark.parametrize("value", POINT_VALUES, ids=range(len(POINT_VALUES)))
def test_the_fast_path_for_plain_points_agrees_with_the_number_door(value, monkeypatch):
    """A plainly valid point skips the per-coordinate number door; any value gives the same
    point (bit for bit) or the same refusal as through the door alone."""
    errors = []
    got = D._point(value, "hardpoints.uca_front", errors)
    monkeypatch.setattr(D, "_plain_point", lambda value: None)
    door_errors = []
    door = D._point(value, "hardpoints.uca_front", door_errors)
    assert errors == door_errors
    assert (got is None) == (door is None)
    if got is not None:
        assert got.dtype == np.float64 and not got.flags.writeable
        assert got.tobytes() == door.tobytes()  # -0.0 kept as -0.0


def test_the_fast_path_takes_what_files_and_edits_give():
    assert D._plain_point([1.0, -2.5, 3]) == [1.0, -2.5, 3.0]  # JSON numbers
    assert D._plain_point(np.array([1.0, 2.0, 3.0])) == [1.0, 2.0, 3.0]  # a design's own points, replaced
    for value in ([True, 0.0, 0.0], [np.nan, 0.0, 0.0], np.array([1, 2, 3]), [1e-101, 0.0, 0.0], [1.0, 2.0]):
        assert D._plain_point(value) is None  # the door decides
