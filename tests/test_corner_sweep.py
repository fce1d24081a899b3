import csv
import io
import json
import math
import sys

import numpy as np
import pytest

import dws_nb
from dws_nb.corner import design as D
from dws_nb.corner import metrics as M
from dws_nb.corner import solve as S
from dws_nb.corner.sweep import SweepTable, sweep

SWEEP_MODULE = sys.modules["dws_nb.corner.sweep"]  # the module; dws_nb.sweep is the function


def test_dws_nb_sweep_is_the_function_and_columns_are_in_order():
    assert dws_nb.sweep is sweep
    d = dws_nb.load_preset("fs_front")
    tab = dws_nb.sweep(d, travel_mm=np.linspace(-30.0, 30.0, 7), rack_mm=0.0)
    assert isinstance(tab, SweepTable) and tab.n_rows == 7
    assert list(tab) == ["travel_mm", "rack_mm", "status", *M.output_keys(d), "message"]
    assert len(tab) == len(list(tab))
    assert tab["travel_mm"].tolist() == pytest.approx([-30, -20, -10, 0, 10, 20, 30])
    assert np.all(tab["status"] == "ok") and tab["message"].tolist() == [""] * 7
    assert "7 rows" in repr(tab)


def test_grid_is_rack_major_and_equals_direct_solves():
    d = dws_nb.load_preset("car_sla_front")
    t = np.linspace(-80.0, 80.0, 5)
    r = np.array([-30.0, 0.0, 30.0])
    tab = dws_nb.sweep(d, t, r)
    assert tab.n_rows == 15
    assert tab["rack_mm"].tolist() == [-30.0] * 5 + [0.0] * 5 + [30.0] * 5
    assert tab["travel_mm"].tolist() == t.tolist() * 3
    for i in (0, 7, 14):
        one = M.compute(S.solve(d, float(tab["travel_mm"][i]), float(tab["rack_mm"][i])))
        for k in one:
            assert tab[k][i] == pytest.approx(one[k], abs=1e-10), k


def test_pairs_broadcast_and_points():
    d = dws_nb.load_preset("fs_front")
    tab = dws_nb.sweep(d, [-10.0, 0.0, 10.0], [5.0, 0.0, -5.0], grid=False, include_points=True)
    assert tab["rack_mm"].tolist() == [5.0, 0.0, -5.0]
    assert "wheel_center_z_mm" in tab and "damper_outer_x_mm" in tab
    assert tab["wheel_center_z_mm"] == pytest.approx(d.wheel_center[2] + np.array([-10.0, 0.0, 10.0]), abs=1e-9)
    assert list(tab).index("wheel_center_z_mm") > list(tab).index("wheel_rate_n_per_mm")
    assert list(tab)[-1] == "message"


def test_rates_do_not_depend_on_neighbouring_rows():
    d = dws_nb.load_preset("fs_front")
    coarse = dws_nb.sweep(d, [-30.0, 0.0, 30.0])
    single = dws_nb.sweep(d, 0.0)
    fine = dws_nb.sweep(d, np.linspace(-1.0, 1.0, 201))
    for k in ("camber_gain_deg_per_mm", "bump_steer_deg_per_mm", "motion_ratio", "roll_center_z_mm"):
        assert coarse[k][1] == single[k][0] == pytest.approx(fine[k][100], abs=1e-12)


def test_blocks_join_seamlessly():
    d = dws_nb.load_preset("fs_front")
    t = np.linspace(-30.0, 30.0, 181)
    r = np.linspace(-25.0, 25.0, 101)
    tab = dws_nb.sweep(d, t, r)
    assert tab.n_rows == 18281 > SWEEP_MODULE.BLOCK
    for i in (0, SWEEP_MODULE.BLOCK - 1, SWEEP_MODULE.BLOCK, tab.n_rows - 1):
        one = M.compute(S.solve(d, float(tab["travel_mm"][i]), float(tab["rack_mm"][i])))
        assert tab["toe_deg"][i] == pytest.approx(one["toe_deg"], abs=1e-10)
    assert np.all(tab["status"] == "ok")


def test_infeasible_rows_carry_status_message_and_nan():
    d = dws_nb.load_preset("fs_front")
    tab = dws_nb.sweep(d, [0.0, 400.0], [0.0])
    assert tab["status"].tolist() == ["ok", "infeasible"]
    assert math.isnan(tab["camber_deg"][1]) and math.isfinite(tab["camber_deg"][0])
    assert tab["message"][0] == ""
    assert tab["message"][1].startswith("Infeasible at travel 400 mm, rack 0 mm: out of reach")


def test_csv_and_json_export():
    d = dws_nb.load_preset("paper_baseline")
    tab = dws_nb.sweep(d, [-20.0, 0.0, 200.0])
    rows = list(csv.DictReader(io.StringIO(tab.to_csv())))
    assert list(rows[0]) == list(tab)
    assert [r["status"] for r in rows] == ["ok", "ok", "infeasible"]
    assert rows[2]["camber_deg"] == "" and rows[2]["message"].startswith("Infeasible")  # NaN is empty
    assert float(rows[0]["kpi_deg"]) == tab["kpi_deg"][0]  # shortest round-trip floats
    data = json.loads(tab.to_json())
    assert isinstance(data, list) and len(data) == 3 and list(data[0]) == list(tab)
    assert data[2]["camber_deg"] is None and data[2]["status"] == "infeasible"  # NaN is null
    assert data[1]["camber_deg"] == pytest.approx(0.0, abs=1e-12)
    assert data == tab.rows()


def test_bad_sweep_inputs():
    d = dws_nb.load_preset("fs_front")
    with pytest.raises(ValueError, match="travel_mm must be a number or a 1-D sequence of numbers"):
        sweep(d, np.zeros((2, 2)))
    with pytest.raises(ValueError, match="rack_mm must be finite"):
        sweep(d, 0.0, [0.0, np.inf])
    with pytest.raises(ValueError, match="design must be a dws_nb Design"):
        sweep("fs_front", 0.0)
    with pytest.raises(ValueError, match=r"travel_mm \(3,\) and rack_mm \(2,\) do not broadcast"):
        sweep(d, np.zeros(3), np.zeros(2), grid=False)


def test_row_limit(monkeypatch):
    monkeypatch.setattr(SWEEP_MODULE, "MAX_ROWS", 10)
    d = dws_nb.load_preset("fs_front")
    with pytest.raises(ValueError, match="the sweep would have 12 rows; at most 10 are allowed"):
        sweep(d, np.zeros(4), np.zeros(3))


def test_undefined_outputs_are_explained_per_row():
    d = dws_nb.load_preset("paper_baseline")
    t = np.linspace(-40.0, 40.0, 81)
    tab = dws_nb.sweep(d, t, np.linspace(-10.0, 10.0, 21))
    nan = np.isnan(tab["svsa_mm"]) & (tab["status"] == "ok")
    assert nan.any()  # the paper's arms are parallel in side view; the SVIC crosses infinity
    assert all("svic_x_mm, svic_z_mm, svsa_mm undefined: the side-view instant centre is at infinity" in m
               for m in tab["message"][nan])
    assert "svsa_mm" in tab.reasons
    finite = np.abs(tab["svsa_mm"][~nan])
    assert finite.max() <= 1e6 + 1e3  # never a huge number: beyond 1 km it is "at infinity"
    assert D.PRESET_RANGES["paper_baseline"]["travel_mm"] == (-40.0, 40.0)


def test_one_block_and_many_blocks_give_the_same_table(monkeypatch):
    """A sweep of one block takes its outputs as the columns; in blocks of 7 rows they are
    copied block by block: the same table, bit for bit, messages included."""
    d = dws_nb.load_preset("fs_front")
    t, r = np.linspace(-30.0, 400.0, 23), [0.0, 12.5]
    one = dws_nb.sweep(d, t, r)
    monkeypatch.setattr(SWEEP_MODULE, "BLOCK", 7)
    many = dws_nb.sweep(d, t, r)
    assert list(one) == list(many) and "infeasible" in one["status"]
    for k in one:
        a, b = one[k], many[k]
        assert a.dtype == b.dtype and (np.array_equal(a, b, equal_nan=True) if a.dtype.kind == "f"
                                       else np.array_equal(a, b)), k
