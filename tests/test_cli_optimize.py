"""``dws-nb optimize``, run in-process: progress on stderr, before/after table on stdout, the
moved design written, exit codes (0 met, 1 another outcome, 2 one line on a usage error)."""

import json

import numpy as np
import pytest

import dws_nb
from dws_nb import cli

TRAVEL = list(range(-30, 31, 5))


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def targets(tmp_path):
    f = tmp_path / "targets.json"
    f.write_text(json.dumps([{"output": "bump_steer_deg_per_mm", "travel_mm": TRAVEL, "value": 0, "tol": 2e-4}]))
    return f


def test_optimize_kills_bump_steer_and_writes_the_design(capsys, tmp_path, targets):
    out_file = tmp_path / "new.json"
    code, out, err = run(capsys, "optimize", "--preset", "fs_front", "--targets", str(targets),
                         "--free", "tie_inner:yz", "--bounds", "40", "--out", str(out_file))
    assert code == 0, out + err
    assert "optimize: iteration   0" in err and "\r" not in err and err.endswith("\n")  # a log, not a terminal: a line per iteration
    assert "status: converged" in out and "bump_steer_deg_per_mm" in out and "moved tie_inner:y:" in out
    new = dws_nb.load_design(out_file)
    api = dws_nb.optimize(dws_nb.load_preset("fs_front"), str(targets), {"tie_inner": "yz"}, 40.0)
    assert np.array_equal(new.tie_inner, api.design.tie_inner)
    bs = dws_nb.sweep(new, np.array(TRAVEL, float))["bump_steer_deg_per_mm"]
    assert np.abs(bs).max() <= 2e-4


def test_an_unmet_outcome_exits_1_and_still_writes_a_valid_design(capsys, tmp_path):
    f = tmp_path / "t.json"
    f.write_text(json.dumps([{"output": "camber_deg", "travel_mm": 20, "value": -10}]))
    code, out, _ = run(capsys, "optimize", "--preset", "fs_front", "--targets", str(f), "--free", "uca_outer:y",
                       "--bounds", "2", "--out", str(tmp_path / "n.json"))
    assert code == 1 and "status: bound" in out
    assert dws_nb.load_design(tmp_path / "n.json").uca_outer[1] == pytest.approx(
        dws_nb.load_preset("fs_front").uca_outer[1] - 2.0)


@pytest.mark.parametrize("extra, words", [
    (["--free", "tie:z"], "unknown hardpoint 'tie'"),
    (["--free", "tie_inner:w"], "axes must be letters"),
    (["--free", "tie_inner:z", "--bounds", "-1"], "bounds_mm: must be one positive number"),
    (["--free", "tie_inner:z", "--targets", "missing.json"], "cannot read targets file"),
])
def test_usage_errors_are_one_line_and_exit_2(capsys, tmp_path, targets, extra, words):
    argv = ["optimize", "--preset", "fs_front", "--targets", str(targets), "--out", str(tmp_path / "o.json")]
    code, out, err = run(capsys, *argv, *extra)
    assert code == 2 and out == "" and words in err
    assert err.startswith("dws-nb: error:") and err.count("\n") == 1
    assert not (tmp_path / "o.json").exists()


def test_bad_target_and_out_folder_are_named(capsys, tmp_path):
    f = tmp_path / "t.json"
    f.write_text(json.dumps([{"output": "camber", "value": 0}]))
    code, _, err = run(capsys, "optimize", "--preset", "fs_front", "--targets", str(f), "--free", "tie_inner:z",
                       "--out", str(tmp_path / "o.json"))
    assert code == 2 and "targets[0].output: 'camber' is not an output" in err
    code, _, err = run(capsys, "optimize", "--preset", "fs_front", "--targets", str(f), "--free", "tie_inner:z",
                       "--out", str(tmp_path / "nowhere" / "o.json"))
    assert code == 2 and "does not exist" in err
