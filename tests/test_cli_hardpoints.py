"""The hardpoint commands of dws-nb, run in-process: ``sweep --design/--preset`` and ``metrics``."""

import csv
import io
import json

import numpy as np
import pytest

import dws_nb
from dws_nb import jsonfile
from dws_nb import cli
from dws_nb.corner import design as D
from dws_nb.corner import metrics as M


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_sweep_preset_csv_matches_the_api(capsys):
    code, out, err = run(capsys, "sweep", "--preset", "fs_front", "--travel", "-30:30:10")
    assert code == 0 and err == ""
    rows = list(csv.DictReader(io.StringIO(out)))
    d = dws_nb.load_preset("fs_front")
    assert list(rows[0]) == ["travel_mm", "rack_mm", "status", *M.output_keys(d), "message"]
    assert [float(r["travel_mm"]) for r in rows] == [-30.0, -20.0, -10.0, 0.0, 10.0, 20.0, 30.0]
    assert {r["rack_mm"] for r in rows} == {"0.0"} and {r["status"] for r in rows} == {"ok"}
    api = dws_nb.sweep(d, np.linspace(-30.0, 30.0, 7))
    for k in ("camber_deg", "roll_center_z_mm", "motion_ratio", "anti_dive_pct"):
        assert [float(r[k]) for r in rows] == api[k].tolist()  # exact: shortest round-trip floats


def test_sweep_travel_by_rack_grid_json(capsys):
    code, out, _ = run(capsys, "sweep", "--preset", "car_sla_front", "--travel", "-80:80:40", "--rack",
                       "-20:20:20", "--format", "json")
    assert code == 0
    rows = json.loads(out)
    assert len(rows) == 15
    assert [r["rack_mm"] for r in rows[:5]] == [-20.0] * 5
    assert [r["travel_mm"] for r in rows[:5]] == [-80, -40, 0, 40, 80]
    assert set(rows[0]) >= {"travel_mm", "rack_mm", "status", *M.output_keys(dws_nb.load_preset("car_sla_front")), "message"}
    assert rows[7]["travel_mm"] == 0.0 and rows[7]["rack_mm"] == 0.0
    assert rows[7]["toe_deg"] == pytest.approx(0.0, abs=1e-12)


def test_sweep_rack_only_and_infeasible_rows(capsys):
    code, out, _ = run(capsys, "sweep", "--preset", "paper_baseline", "--travel", "0:0:1", "--rack=-10:10:10")
    assert code == 0
    assert [r["rack_mm"] for r in csv.DictReader(io.StringIO(out))] == ["-10.0", "0.0", "10.0"]
    code, out, _ = run(capsys, "sweep", "--preset", "paper_baseline", "--travel", "0:200:200", "--format", "json")
    rows = json.loads(out)
    assert [r["status"] for r in rows] == ["ok", "infeasible"]
    assert rows[1]["camber_deg"] is None and "out of reach" in rows[1]["message"]


def test_sweep_design_file(tmp_path, capsys):
    d = dws_nb.mirror(dws_nb.load_preset("fs_front"))
    path = tmp_path / "fs_right.json"
    dws_nb.save_design(d, path)
    code, out, _ = run(capsys, "sweep", "--design", str(path), "--travel", "-10:10:10", "--format", "json")
    assert code == 0
    rows = json.loads(out)
    left = dws_nb.sweep(dws_nb.load_preset("fs_front"), [-10.0, 0.0, 10.0])
    assert [r["camber_deg"] for r in rows] == pytest.approx(left["camber_deg"].tolist(), abs=1e-9)
    assert [r["fvic_y_mm"] for r in rows] == pytest.approx((-left["fvic_y_mm"]).tolist(), abs=1e-9)


def test_metrics_json_and_table(capsys):
    code, out, err = run(capsys, "metrics", "--preset", "car_sla_front", "--format", "json")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["design"] == "Passenger car SLA front (example)" and data["status"] == "ok"
    ref = dws_nb.design_metrics(dws_nb.load_preset("car_sla_front"))
    for k in M.output_keys(dws_nb.load_preset("car_sla_front")):
        assert data[k] == pytest.approx(ref[k], abs=1e-12), k
    code, out, _ = run(capsys, "metrics", "--preset", "paper_baseline")
    assert code == 0
    assert "status: ok" in out and "kpi_deg" in out and "-7.54" in out
    assert "anti_dive_pct" not in out  # absent without vehicle data, not zero


def test_metrics_table_says_undefined(tmp_path, capsys):
    d = dws_nb.load_preset("fs_front")
    par = D.design_to_dict(d)
    hp = par["hardpoints"]
    hp["uca_front"], hp["uca_rear"], hp["uca_outer"] = ([150.0, 205.0, 407.0], [-150.0, 210.0, 413.0],
                                                        [0.0, 575.0, 425.0])  # LCA + 300 mm: parallel arms
    p = tmp_path / "par.json"
    p.write_text(json.dumps(par), encoding="utf-8")
    code, out, _ = run(capsys, "metrics", "--design", str(p))
    assert code == 0
    assert "undefined" in out and "front-view instant centre is at infinity" in out
    line = next(x for x in out.splitlines() if x.startswith("fvsa_mm"))
    assert "undefined" in line


@pytest.mark.parametrize("argv, words", [
    (["sweep", "--preset", "nope", "--travel", "0:1:1"], "unknown preset 'nope'; the presets are: paper_baseline"),
    (["sweep", "--design", "/nonexistent/x.json", "--travel", "0:1:1"],
     "cannot read design file '/nonexistent/x.json'"),
    (["sweep", "--preset", "fs_front"], "--travel START:STOP:STEP is required with --design/--preset"),
    (["sweep", "--preset", "fs_front", "--travel", "0:1"], "--travel must be START:STOP:STEP"),
    (["sweep", "--preset", "fs_front", "--travel", "0:1:1", "--rack", "1:0:1"], "--rack STEP must be non-zero"),
    (["sweep", "--preset", "fs_front", "--travel", "0:1:1", "--beta", "0:1:1"], "--beta and --set are for --paper"),
    (["sweep", "--paper", "--beta", "0:1:1", "--travel", "0:1:1"], "--travel and --rack are for --design/--preset"),
    (["sweep", "--paper"], "--beta START:STOP:STEP is required with --paper"),
    (["metrics", "--preset", "fsfront"], "unknown preset 'fsfront'"),
])
def test_bad_values_exit_2_with_one_line(capsys, argv, words):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("dws-nb: error:") and words in err


def test_bad_design_file_names_the_key(tmp_path, capsys):
    data = D.design_to_dict(dws_nb.load_preset("fs_front"))
    data["hardpoints"]["tie_inner"] = data["hardpoints"]["tie_outer"]
    data["units"] = "inch"
    p = tmp_path / "bad.json"
    p.write_text(json.dumps(data), encoding="utf-8")
    code, out, err = run(capsys, "metrics", "--design", str(p))
    assert code == 2 and out == "" and err.count("\n") == 1
    assert "units: must be 'mm', got 'inch'" in err and str(p) in err


def test_rows_limit(capsys, monkeypatch):
    monkeypatch.setattr(cli, "MAX_SWEEP_ROWS", 100)
    code, _, err = run(capsys, "sweep", "--preset", "fs_front", "--travel", "-30:30:1", "--rack", "-2:2:1")
    assert code == 2 and "--travel x --rack gives 305 rows; at most 100 are allowed" in err


def test_paper_sweep_still_works(capsys):
    code, out, _ = run(capsys, "sweep", "--paper", "--beta", "-0.5:-0.3:0.1")
    assert code == 0 and out.startswith("beta,status,n_solutions")


# ----------------------------------------------------------------------------- hostile files and limits


def _one_line_error(capsys, *argv) -> str:
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and err.startswith("dws-nb: error:"), (code, out, err)
    return err


def test_a_fifo_is_refused_without_blocking(tmp_path):
    """Run in a child with a timeout: a reader that opened the FIFO would block for ever."""
    import os
    import subprocess
    import sys
    fifo = tmp_path / "design.json"
    os.mkfifo(fifo)
    p = subprocess.run([sys.executable, "-m", "dws_nb.cli", "metrics", "--design", str(fifo)],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and p.stdout == "" and p.stderr.count("\n") == 1
    assert "is a FIFO (named pipe), not a regular file" in p.stderr


@pytest.mark.parametrize("path, kind", [("/dev/zero", "a character device"), ("/dev/null", "a character device")])
def test_devices_are_refused(capsys, path, kind):
    assert f"{path}: is {kind}, not a regular file" in _one_line_error(capsys, "metrics", "--design", path)


def test_a_directory_is_refused(tmp_path, capsys):
    assert "is a directory, not a regular file" in _one_line_error(capsys, "metrics", "--design", str(tmp_path))


def test_a_file_over_the_size_limit_is_refused_unread(tmp_path, capsys):
    p = tmp_path / "big.json"
    with open(p, "wb") as f:
        f.truncate(jsonfile.MAX_DESIGN_BYTES + 1)  # sparse: no need to write it
    err = _one_line_error(capsys, "metrics", "--design", str(p))
    assert f"{jsonfile.MAX_DESIGN_BYTES + 1} bytes; a design file may have at most {jsonfile.MAX_DESIGN_BYTES}" in err


def test_deep_nesting_and_wrong_corner_types_are_one_line(tmp_path, capsys):
    p = tmp_path / "deep.json"
    p.write_text("[" * 100_000, encoding="utf-8")
    assert "nested more than 8 levels deep" in _one_line_error(capsys, "metrics", "--design", str(p))
    data = D.design_to_dict(dws_nb.load_preset("fs_front"))
    for bad in ([], {}):
        data["corner"] = bad
        p.write_text(json.dumps(data), encoding="utf-8")
        err = _one_line_error(capsys, "metrics", "--design", str(p))
        assert f"corner: must be one of 'front-left', 'front-right', 'rear-left', 'rear-right', got {bad!r}" in err


def test_a_key_with_a_line_break_still_gives_one_line(tmp_path, capsys):
    data = D.design_to_dict(dws_nb.load_preset("fs_front"))
    data["hardpoints"]["bad\nkey"] = [0.0, 0.0, 0.0]
    p = tmp_path / "nl.json"
    p.write_text(json.dumps(data), encoding="utf-8")
    assert "unknown point" in _one_line_error(capsys, "metrics", "--design", str(p))


@pytest.mark.parametrize("travel", ["1e308:1e308:1", "-1e308:-1e308:1", "1e7:1e7:1"])
def test_huge_range_bounds_are_named_without_a_warning(capsys, travel):
    err = _one_line_error(capsys, "sweep", "--preset", "fs_front", f"--travel={travel}")
    assert "--travel START must be within +/-1e+06" in err and "Warning" not in err


def test_a_streamed_sweep_equals_the_api_table(capsys, monkeypatch):
    """Blocks of 7 rows across rack values: the same text as the whole table's CSV and JSON."""
    monkeypatch.setattr(cli, "STREAM_ROWS", 7)
    d = dws_nb.load_preset("paper_baseline")
    table = dws_nb.sweep(d, np.linspace(-20.0, 60.0, 9), [-10.0, 0.0, 10.0])
    assert set(table["status"]) == {"ok", "infeasible"}
    code, out, _ = run(capsys, "sweep", "--preset", "paper_baseline", "--travel=-20:60:10", "--rack=-10:10:10")
    assert code == 0 and out == table.to_csv()
    code, out, _ = run(capsys, "sweep", "--preset", "paper_baseline", "--travel=-20:60:10", "--rack=-10:10:10",
                       "--format", "json")
    assert code == 0 and out == table.to_json() + "\n"


def test_csv_quoting_round_trips():
    from dws_nb.corner.sweep import csv_text
    msgs = np.array(["a,b", 'say "hi"', "line\nbreak", "cr\rx", "", "plain"], dtype=object)
    x = np.array([1.0, -0.0, np.nan, np.inf, 1e-300, 2.5])
    text = csv_text({"m": msgs, "x": x, "c": np.full(6, 3.0)})
    rows = list(csv.reader(io.StringIO(text, newline="")))
    assert rows[0] == ["m", "x", "c"]
    assert [r[0] for r in rows[1:]] == msgs.tolist()
    assert [r[1] for r in rows[1:]] == ["1.0", "-0.0", "", "", "1e-300", "2.5"]
    assert {r[2] for r in rows[1:]} == {"3.0"}
