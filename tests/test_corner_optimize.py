"""Optimisation towards targets: a known answer recovered, conflicts, bounds, infeasible
moves and starts as outcomes with a status, cancel and progress, validation by name."""

import dataclasses
import json
import threading

import numpy as np
import pytest

import dws_nb
from dws_nb.corner import metrics as M
from dws_nb.corner.optimize import STATUSES, optimize, parse_bounds, parse_free, parse_targets
from dws_nb.corner.solve import solve

FS = dws_nb.load_preset("fs_front")
TRAVEL = np.linspace(-30.0, 30.0, 13)


def _toe_targets(design, racks=(0.0,)):
    t, r = np.meshgrid(TRAVEL, racks)
    toe = M.compute(solve(design, t, r))["toe_deg"]
    return [{"output": "toe_deg", "travel_mm": TRAVEL.tolist(), "rack_mm": float(rk), "value": row.tolist()}
            for rk, row in zip(racks, toe)]


def test_recovers_a_moved_tie_inner_from_the_toe_curve(tmp_path):
    offset = np.array([1.0, -1.0, 1.0]) * 8.0 / np.sqrt(3.0)
    moved = dataclasses.replace(FS, tie_inner=FS.tie_inner + offset)
    progress = []
    r = optimize(moved, _toe_targets(FS), {"tie_inner": "xyz"}, 20.0, progress=lambda k, c: progress.append((k, c)))
    assert r.status == "converged", r.message
    assert np.abs(r.design.tie_inner - FS.tie_inner).max() < 0.01
    assert r.moved == pytest.approx({"tie_inner:x": -offset[0], "tie_inner:y": -offset[1], "tie_inner:z": -offset[2]},
                                    abs=0.01)
    # the other points did not move, the result is a valid design that saves and loads
    for name in FS.hardpoints:
        if name != "tie_inner":
            assert np.array_equal(getattr(r.design, name), getattr(FS, name))
    dws_nb.save_design(r.design, tmp_path / "new.json")
    assert np.array_equal(dws_nb.load_design(tmp_path / "new.json").tie_inner, r.design.tie_inner)
    # before/after: each target's values; the cost history falls; progress saw every iteration
    assert r.deviations("before")[0] > 0.1 and r.deviations()[0] < 1e-6
    np.testing.assert_allclose(r.after[0], M.compute(solve(r.design, TRAVEL, 0.0))["toe_deg"], rtol=0, atol=1e-12)
    assert r.history[0] > 1e-3 and r.history[-1] < 1e-12 and all(np.diff(r.history) <= 0)
    assert [k for k, _ in progress] == list(range(len(progress))) and len(progress) >= len(r.history) - 1
    assert "every target met" in r.message and "cost" in r.message
    assert "toe_deg" in r.summary() and "moved tie_inner:x" in r.summary()


def test_the_fore_aft_tie_inner_needs_toe_at_other_racks_too():
    """A pure x move of tie_inner hardly changes the rack-0 toe curve (a near-null direction of
    the Jacobian); with the toe curve at three racks it is recovered as well."""
    moved = dataclasses.replace(FS, tie_inner=FS.tie_inner + [8.0, 0.0, 0.0])
    r = optimize(moved, _toe_targets(FS, (-10.0, 0.0, 10.0)), {"tie_inner": "xyz"}, 20.0)
    assert r.status == "converged" and np.abs(r.design.tie_inner - FS.tie_inner).max() < 0.01, r.message


def test_conflicting_targets_end_with_the_best_compromise():
    targets = [{"output": "camber_deg", "travel_mm": 20.0, "value": -1.9},
               {"output": "camber_deg", "travel_mm": 20.0, "value": -2.1}]
    r = optimize(FS, targets, {"uca_outer": "yz"}, 20.0)
    assert r.status == "conflict" and "cannot all be met" in r.message and "largest deviation" in r.message
    assert r.after[0] == pytest.approx(-2.0, abs=1e-6) and r.after[1] == pytest.approx(-2.0, abs=1e-6)


def test_coordinates_that_cannot_move_a_target_are_named():
    r = optimize(FS, [{"output": "camber_deg", "value": -5.0}], {"uca_outer": "y"}, 5.0)  # the design position
    assert r.status == "conflict" and "uca_outer:y do not affect" in r.message and r.moved["uca_outer:y"] == 0.0


def test_stopping_at_the_box_says_which_coordinate():
    r = optimize(FS, [{"output": "camber_deg", "travel_mm": 20.0, "value": -10.0}], {"uca_outer": "y"}, 2.0)
    assert r.status == "bound" and "uca_outer:y" in r.message and abs(r.moved["uca_outer:y"]) == pytest.approx(2.0)


def test_a_start_that_does_not_assemble_is_an_outcome():
    r = optimize(FS, [{"output": "toe_deg", "travel_mm": [0.0, 400.0], "value": 0.0}], {"tie_inner": "z"})
    assert r.status == "infeasible" and "travel 400 mm" in r.message and r.design is FS
    assert np.isnan(r.before[0][1]) and r.history and r.moved == {"tie_inner:z": 0.0}


def test_moves_that_break_the_linkage_are_rejected_not_fatal():
    """Pulling toe far beyond what the tie rod can give: huge box, the tie rod loop stops
    closing (or the design degenerates) along the way; the run ends on an assembling design."""
    r = optimize(FS, [{"output": "toe_deg", "travel_mm": [-25.0, 25.0], "value": 60.0}], {"tie_inner": "y"}, 500.0)
    assert r.status in STATUSES and r.status != "infeasible", r.message
    assert np.all(np.isfinite(r.after[0])) and np.all(solve(r.design, [-25.0, 25.0]).ok)


def test_cancel_stops_with_the_best_design_so_far():
    stop = threading.Event()
    moved = dataclasses.replace(FS, tie_inner=FS.tie_inner + [0.0, 0.0, 8.0])

    def progress(k, cost):
        if k == 2:
            stop.set()

    r = optimize(moved, _toe_targets(FS), {"tie_inner": "xyz"}, progress=progress, cancel=stop)
    assert r.status == "cancelled" and "cancelled after" in r.message
    assert len(r.history) == 3 and r.cost == pytest.approx(r.history[-1])
    assert 0.0 < np.abs(r.design.tie_inner - FS.tie_inner).max() < 8.0


def test_targets_from_a_json_file(tmp_path):
    f = tmp_path / "t.json"
    f.write_text(json.dumps({"targets": [{"output": "bump_steer_deg_per_mm", "travel_mm": [-10, 0, 10],
                                          "value": 0, "weight": 2, "tol": 1e-3}]}))
    (t,) = parse_targets(str(f), FS)
    assert t.output == "bump_steer_deg_per_mm" and t.value.shape == (3,) and t.weight == 2.0 and t.tol == 1e-3
    f.write_text(json.dumps([{"output": "toe_deg", "value": 0}]))
    assert parse_targets(f, FS)[0].travel_mm.shape == ()
    f.write_text("[{")
    with pytest.raises(ValueError, match="not valid JSON"):
        parse_targets(f, FS)
    with pytest.raises(ValueError, match="cannot read targets file"):
        parse_targets(tmp_path / "none.json", FS)
    f.write_text(json.dumps({"goals": []}))
    with pytest.raises(ValueError, match="holds a list of targets"):
        parse_targets(f, FS)


@pytest.mark.parametrize("targets, words", [
    ([], "the list is empty"),
    ({"output": "toe_deg"}, "must be a list"),
    ([{"value": 0}], r"targets\[0\]\.output: missing"),
    ([{"output": "toe_deg"}], r"targets\[0\]\.value: missing"),
    ([{"output": "toe", "value": 0}], r"targets\[0\]\.output: 'toe' is not an output.*toe_deg"),
    ([{"output": "toe_deg", "value": 0, "speed": 1}], r"targets\[0\]\.speed: unknown key"),
    ([{"output": "toe_deg", "value": "zero"}], r"targets\[0\]\.value: must be a number"),
    ([{"output": "toe_deg", "value": [0, 1], "travel_mm": [0, 1, 2]}], "must have one length"),
    ([{"output": "toe_deg", "value": 0, "weight": -1}], r"weight: must be one positive number"),
    ([{"output": "toe_deg", "value": 0, "travel_mm": [0, float("nan")]}], "travel_mm: must be finite"),
    ([{"output": "toe_deg", "value": 0}, {"output": "motion_ratio", "value": 1.0, "rack_mm": []}],
     r"targets\[1\]\.rack_mm: must not be empty"),
    (["toe"], r"targets\[0\]: must be an object"),
])
def test_bad_targets_are_named(targets, words):
    with pytest.raises(ValueError, match=words):
        optimize(FS, targets, {"tie_inner": "z"})


def test_free_and_bounds_are_checked_by_name():
    assert parse_free({"tie_inner": "xz", "uca_outer": "y"}, FS) == (("tie_inner", 0), ("tie_inner", 2),
                                                                       ("uca_outer", 1))
    assert parse_free(["tie_inner:z"], FS) == (("tie_inner", 2),)
    with pytest.raises(ValueError, match="unknown hardpoint 'tie'"):
        parse_free({"tie": "z"}, FS)
    with pytest.raises(ValueError, match="free.tie_inner: axes must be letters"):
        parse_free({"tie_inner": "w"}, FS)
    with pytest.raises(ValueError, match="given twice"):
        parse_free({"tie_inner": "zz"}, FS)
    with pytest.raises(ValueError, match="POINT:AXES"):
        parse_free(["tie_inner"], FS)
    with pytest.raises(ValueError, match="no coordinate is free"):
        parse_free({}, FS)
    with pytest.raises(ValueError, match="damper_chassis"):  # no damper in this preset
        parse_free({"damper_chassis": "z"}, dws_nb.load_preset("paper_baseline"))
    free = parse_free({"tie_inner": "xz", "uca_outer": "y"}, FS)
    assert parse_bounds({"tie_inner": 5.0, "tie_inner:z": 1.0}, free).tolist() == [5.0, 1.0, 20.0]
    assert parse_bounds(3, free).tolist() == [3.0] * 3
    with pytest.raises(ValueError, match="bounds_mm.uca_front: not a free point"):
        parse_bounds({"uca_front": 1.0}, free)
    with pytest.raises(ValueError, match="bounds_mm: must be one positive number"):
        parse_bounds(0.0, free)
    with pytest.raises(ValueError, match="design must be a dws_nb Design"):
        optimize("fs_front", [{"output": "toe_deg", "value": 0}], {"tie_inner": "z"})


def test_public_api():
    assert dws_nb.optimize is optimize
