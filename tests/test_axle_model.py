"""The axle value, its file format and presets (dws_nb.axle.model)."""

import dataclasses
import json

import numpy as np
import pytest

import dws_nb
from dws_nb import jsonfile
from dws_nb.axle import model as AM
from dws_nb.corner import design as D


def test_presets_load_as_axles_of_two_mirrored_corners():
    for name in AM.AXLE_PRESETS:
        ax = dws_nb.load_axle_preset(name)
        assert isinstance(ax, dws_nb.Axle) and ax.left.side == 1 and ax.right.side == -1
        for p in D.POINT_NAMES:  # the right corner is the left one's mirror
            assert getattr(ax.right, p) == pytest.approx(getattr(ax.left, p) * [1, -1, 1], abs=0)
        c = ax.design_contact_patches
        assert ax.track_mm == pytest.approx(c[0, 1] - c[1, 1], abs=1e-9)
    assert dws_nb.load_axle_preset("fs_front_axle").steered
    rear = dws_nb.load_axle_preset("fs_rear_axle")
    assert rear.position == "rear" and not rear.steered and rear.left.corner == "rear-left"
    assert rear.right.corner == "rear-right" and rear.vehicle.rear_drive_fraction == 1.0
    assert rear.right.vehicle.cg_height == 300.0 and rear.right.vehicle.spring_rate_n_per_mm == 40.0


def test_axle_mirrors_by_default_and_the_vehicle_data_replaces_the_corners():
    fs = dws_nb.load_preset("fs_front")
    ax = dws_nb.axle(fs, cg_height=320.0)
    assert ax.name == f"{fs.name} axle" and ax.right.corner == "front-right"
    for d in ax.corners:
        assert d.vehicle.cg_height == 320.0 and d.vehicle.wheelbase == fs.vehicle.wheelbase
        assert d.vehicle.spring_rate_n_per_mm == fs.vehicle.spring_rate_n_per_mm
    assert ax.vehicle.cg_height == 320.0 and ax.vehicle.spring_rate_n_per_mm is None
    assert fs.vehicle.cg_height == 300.0  # the corner itself is a value: untouched


def test_an_asymmetric_axle_keeps_the_given_right_corner():
    fs = dws_nb.load_preset("fs_front")
    right = dataclasses.replace(D.mirror(fs), tie_inner=[65.0, -230.0, 131.0])
    ax = dws_nb.axle(fs, right)
    assert ax.right is right


@pytest.mark.parametrize("left, right, words", [
    ("front-right", None, "left: must be a left corner"),
    ("front-left", "front-left", "right: must be a right corner"),
    ("front-left", "rear-right", "cannot share an axle"),
])
def test_corners_of_the_wrong_side_or_axle_are_named(left, right, words):
    fs = dws_nb.load_preset("fs_front")
    l = fs if left == "front-left" else D.mirror(fs)
    r = None if right is None else dataclasses.replace(fs if right == "front-left" else D.mirror(fs), corner=right)
    with pytest.raises(ValueError, match=words):
        dws_nb.axle(l, r)


def test_bad_vehicle_data_is_named():
    fs = dws_nb.load_preset("fs_front")
    with pytest.raises(ValueError, match="vehicle.rear_drive_fraction: must be between 0 and 1"):
        dws_nb.axle(fs, rear_drive_fraction=1.5)
    with pytest.raises(ValueError, match="left must be a dws_nb Design"):
        dws_nb.axle("fs_front")


def _write(tmp_path, data, name="axle.json"):
    p = tmp_path / name
    p.write_text(json.dumps(data), encoding="utf-8")
    return p


def test_a_file_may_name_a_preset_embed_a_design_or_reference_a_design_file(tmp_path):
    fs = dws_nb.load_preset("fs_front")
    D.save_design(D.mirror(fs), tmp_path / "right.json")
    data = {"units": "mm", "axes": "ISO8855", "left": D.design_to_dict(fs), "right": "right.json",
            "vehicle": {"wheelbase": 1600.0}}
    ax = dws_nb.load_axle(_write(tmp_path, data))
    assert ax.left.wheel_center == pytest.approx(fs.wheel_center, abs=0)
    assert ax.right.corner == "front-right" and ax.vehicle.wheelbase == 1600.0 and ax.right.vehicle.wheelbase == 1600.0
    by_name = dws_nb.load_axle(_write(tmp_path, {"units": "mm", "axes": "ISO8855", "left": "fs_front"}, "b.json"))
    assert by_name.left is fs and by_name.right.corner == "front-right"


def test_round_trip_through_the_file_format_is_exact(tmp_path):
    ax = dws_nb.load_axle_preset("fs_rear_axle")
    back = dws_nb.load_axle(_write(tmp_path, AM.axle_to_dict(ax)))
    assert back.name == ax.name and back.vehicle.rear_drive_fraction == 1.0
    for a, b in zip(ax.corners, back.corners):
        assert D.design_to_dict(a) == D.design_to_dict(b)


@pytest.mark.parametrize("change, words", [
    ({"wheels": 4}, "wheels: unknown key"),
    ({"units": "m"}, "units: must be 'mm'"),
    ({"axes": "SAE"}, "axes: must be 'ISO8855'"),
    ({"left": None}, "left: must be a design object, a corner preset's name"),
    ({"left": "no_such_corner"}, "left: unknown preset 'no_such_corner'"),
    ({"left": "missing.json"}, "left: cannot read design file"),
    ({"right": "fs_front"}, "right: must be a right corner"),
    ({"vehicle": {"cg_height": -1.0}}, "vehicle.cg_height: must be positive"),
    ({"vehicle": {"spring_rate_n_per_mm": 30.0}}, "vehicle.spring_rate_n_per_mm: unknown key"),
    ({"name": 3}, "name: must be a string"),
])
def test_bad_files_are_rejected_naming_the_key(tmp_path, change, words):
    data = {"units": "mm", "axes": "ISO8855", "left": "fs_front", **change}
    with pytest.raises(ValueError, match=words):
        dws_nb.load_axle(_write(tmp_path, data))


def test_every_problem_is_reported_at_once_and_an_embedded_design_names_its_key(tmp_path):
    left = D.design_to_dict(dws_nb.load_preset("fs_front"))
    left["hardpoints"]["uca_outer"] = [1.0, 2.0]
    data = {"axes": "ISO8855", "left": left, "vehicle": {"wheelbase": "long"}}
    with pytest.raises(ValueError) as info:
        dws_nb.load_axle(_write(tmp_path, data))
    text = str(info.value)
    assert "units: missing" in text and "vehicle.wheelbase: must be a number" in text
    assert "left: hardpoints.uca_outer: must be three numbers" in text
    with pytest.raises(ValueError, match="missing"):
        dws_nb.load_axle(_write(tmp_path, {"units": "mm", "axes": "ISO8855"}))


def test_bad_json_and_unknown_presets(tmp_path):
    p = tmp_path / "a.json"
    p.write_text('{"units": "mm", "units": "mm"}', encoding="utf-8")
    with pytest.raises(ValueError, match="units: duplicate key"):
        dws_nb.load_axle(p)
    p.write_text('{"units": NaN', encoding="utf-8")
    with pytest.raises(ValueError, match="not valid JSON"):
        dws_nb.load_axle(p)
    with pytest.raises(ValueError, match="unknown axle preset 'x'; the axle presets are: fs_front_axle"):
        dws_nb.load_axle_preset("x")
    with pytest.raises(ValueError, match="an axle must be a JSON object"):
        AM.axle_from_dict([1, 2])


def test_the_axle_is_a_validated_value():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    with pytest.raises(dataclasses.FrozenInstanceError):
        ax.name = "x"
    with pytest.raises(ValueError, match="a spring rate belongs to each corner"):
        dataclasses.replace(ax, vehicle=D.Vehicle(spring_rate_n_per_mm=3.0))
    with pytest.raises(ValueError, match="right: must be a Design"):
        dataclasses.replace(ax, right=np.zeros(3))


def test_axle_files_are_read_like_design_files_fifo_directory_depth_bom(tmp_path):
    import os

    fifo = tmp_path / "axle.fifo"
    os.mkfifo(fifo)
    with pytest.raises(ValueError, match="is a FIFO"):  # refused before it is opened: never blocks
        dws_nb.load_axle(fifo)
    with pytest.raises(ValueError, match="is a directory"):
        dws_nb.load_axle(tmp_path)
    deep = tmp_path / "deep.json"
    deep.write_text("[" * 100_000, encoding="utf-8")
    with pytest.raises(ValueError, match="nested more than"):
        dws_nb.load_axle(deep)
    bom = tmp_path / "bom.json"
    bom.write_text("\ufeff{}", encoding="utf-8")
    with pytest.raises(ValueError, match="byte order mark"):
        dws_nb.load_axle(bom)
    big = tmp_path / "big.json"
    big.write_text(" " * (jsonfile.MAX_DESIGN_BYTES + 1), encoding="utf-8")
    with pytest.raises(ValueError, match="at most"):
        dws_nb.load_axle(big)
