"""``dws-nb axle``, run in-process."""

import csv
import io
import json

import numpy as np
import pytest

import dws_nb
from dws_nb import cli
from dws_nb.axle.model import axle_to_dict


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_preset_roll_sweep_csv_matches_the_api(capsys):
    code, out, err = run(capsys, "axle", "--preset", "fs_front_axle", "--roll", "-2:2:1")
    assert code == 0 and err == ""
    rows = list(csv.DictReader(io.StringIO(out)))
    api = dws_nb.axle_sweep(dws_nb.load_axle_preset("fs_front_axle"), roll_deg=np.linspace(-2.0, 2.0, 5))
    assert list(rows[0]) == list(api)
    assert [float(r["roll_deg"]) for r in rows] == [-2.0, -1.0, 0.0, 1.0, 2.0]
    assert [float(r["roll_center_y_mm"]) for r in rows] == pytest.approx(api["roll_center_y_mm"].tolist(), abs=0)
    assert rows[2]["ackermann_pct"] == ""  # straight ahead: undefined, empty in CSV


def test_axle_file_heave_by_rack_grid_json(tmp_path, capsys):
    path = tmp_path / "axle.json"
    path.write_text(json.dumps(axle_to_dict(dws_nb.load_axle_preset("car_sla_front_axle"))), encoding="utf-8")
    code, out, _ = run(capsys, "axle", "--axle", str(path), "--heave", "-20:20:20", "--rack=-30:30:30",
                       "--format", "json")
    assert code == 0
    rows = json.loads(out)
    assert len(rows) == 9 and [r["rack_mm"] for r in rows[:3]] == [-30.0] * 3
    assert [r["heave_mm"] for r in rows[:3]] == [-20.0, 0.0, 20.0]
    assert rows[4]["ackermann_pct"] is None and rows[0]["turning_radius_mm"] > 0.0


@pytest.mark.parametrize("argv, words", [
    (("axle", "--preset", "nope"), "unknown axle preset 'nope'"),
    (("axle", "--preset", "fs_front_axle", "--roll", "1:2"), "--roll must be START:STOP:STEP"),
    (("axle", "--preset", "fs_front_axle", "--roll", "-95:95:190"), "roll_deg must be between -90 and 90"),
    (("axle", "--axle", "/no/such/axle.json"), "cannot read axle file"),
    (("axle", "--preset", "fs_front_axle", "--heave", "0:1000:0.001", "--rack", "0:1000:0.001"), "at most"),
])
def test_bad_values_are_one_line_errors_naming_them(capsys, argv, words):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and words in err and err.startswith("dws-nb: error:")
