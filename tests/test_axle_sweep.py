"""Axle sweep tables (dws_nb.axle.sweep): columns, grid order, export, presets over their ranges."""

import csv
import io
import json

import numpy as np
import pytest

import dws_nb
from dws_nb.axle.metrics import axle_output_keys
from dws_nb.axle.model import AXLE_PRESET_RANGES, AXLE_PRESETS
from dws_nb.axle.sweep import corner_columns
from dws_nb.corner import metrics as M


def test_columns_inputs_axle_outputs_then_each_corner_output_per_side():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    t = dws_nb.axle_sweep(ax, heave_mm=[-5.0, 5.0], roll_deg=[0.0, 1.0], rack_mm=[-10.0, 0.0, 10.0])
    keys = list(t)
    assert keys[:4] == ["heave_mm", "roll_deg", "rack_mm", "status"] and keys[-1] == "message"
    assert keys[4:4 + len(axle_output_keys(ax))] == list(axle_output_keys(ax))
    per_side = keys[4 + len(axle_output_keys(ax)):-1]
    assert per_side == [c for c, _, _ in corner_columns(ax)]
    assert per_side[:2] == ["camber_deg_left", "camber_deg_right"]
    assert len(per_side) == 2 * len(M.output_keys(ax.left))
    assert t.n_rows == 12 and repr(t).startswith("AxleTable(")
    # rack-major, then roll, then heave
    assert t["rack_mm"].tolist() == [-10.0] * 4 + [0.0] * 4 + [10.0] * 4
    assert t["roll_deg"].tolist()[:4] == [0.0, 0.0, 1.0, 1.0]
    assert t["heave_mm"].tolist()[:4] == [-5.0, 5.0, -5.0, 5.0]


def test_element_wise_mode_and_bad_inputs():
    ax = dws_nb.load_axle_preset("fs_front_axle")
    t = dws_nb.axle_sweep(ax, heave_mm=[0.0, 5.0], roll_deg=[1.0, -1.0], rack_mm=3.0, grid=False)
    assert t.n_rows == 2 and t["rack_mm"].tolist() == [3.0, 3.0]
    with pytest.raises(ValueError, match="do not broadcast"):
        dws_nb.axle_sweep(ax, heave_mm=[0.0, 1.0], roll_deg=[1.0, 2.0, 3.0], grid=False)
    with pytest.raises(ValueError, match="roll_deg must be a number or a 1-D sequence"):
        dws_nb.axle_sweep(ax, roll_deg=[[1.0]])
    with pytest.raises(ValueError, match="ax must be a dws_nb Axle"):
        dws_nb.axle_sweep(ax.left)
    with pytest.raises(ValueError, match="rack_mm must be finite"):
        dws_nb.axle_sweep(ax, rack_mm=np.inf)


def test_csv_and_json_export():
    ax = dws_nb.load_axle_preset("fs_rear_axle")
    t = dws_nb.axle_sweep(ax, roll_deg=[-1.0, 0.0, 1.0])
    rows = list(csv.DictReader(io.StringIO(t.to_csv())))
    assert len(rows) == 3 and float(rows[2]["travel_mm_left"]) == t["travel_mm_left"][2]
    data = json.loads(t.to_json())
    assert data[1]["roll_deg"] == 0.0 and data[1]["status"] == "ok" and data[1]["message"] == ""
    assert data[0]["anti_squat_pct_left"] == pytest.approx(t["anti_squat_pct_left"][0], abs=0)


@pytest.mark.parametrize("name", AXLE_PRESETS)
def test_every_preset_assembles_over_its_checked_ranges(name):
    rng = AXLE_PRESET_RANGES[name]
    t = dws_nb.axle_sweep(dws_nb.load_axle_preset(name), heave_mm=np.linspace(*rng["heave_mm"], 5),
                          roll_deg=np.linspace(*rng["roll_deg"], 5), rack_mm=np.linspace(*rng["rack_mm"], 3))
    assert np.all(t["status"] == "ok"), name
    assert np.all(np.isfinite(t["roll_center_z_mm"])) and np.all(np.isfinite(t["roll_camber_deg_per_deg_left"]))


def test_an_infeasible_row_says_why_and_the_others_are_unaffected():
    ax = dws_nb.load_axle_preset("paper_baseline_axle")
    t = dws_nb.axle_sweep(ax, heave_mm=[0.0, 150.0])
    assert t["status"].tolist() == ["ok", "infeasible"]
    assert "left corner: Infeasible at travel 150 mm" in t["message"][1]
    assert np.isnan(t["camber_deg_left"][1]) and np.isnan(t["roll_center_z_mm"][1])
    assert t["camber_deg_left"][0] == pytest.approx(dws_nb.design_metrics(ax.left)["camber_deg"], abs=1e-12)
