import csv
import io
import json

import numpy as np
import pytest

import dws_nb
from dws_nb import cli, paper


def run(capsys, *argv):
    code = cli.main(list(argv))
    out, err = capsys.readouterr()
    return code, out, err


def test_solve_json_has_the_conventions_keys(capsys):
    code, out, err = run(capsys, "solve", "--format", "json", "--all", "--outside")
    assert code == 0 and err == ""
    data = json.loads(out)
    assert data["status"] == "ok"
    assert set(data["unknowns"]) == set(paper.UNKNOWNS)
    assert set(data["points"]) == set(paper.POINTS)
    assert len(data["solutions"]) == data["n_solutions"] >= 1
    assert data["outside"] and all(not a["in_domain"] for a in data["outside"])
    ref = dws_nb.solve_paper()
    assert data["unknowns"]["beta_cuc"] == pytest.approx(ref.unknowns["beta_cuc"], abs=1e-15)


def test_solve_set_and_table(capsys):
    code, out, _ = run(capsys, "solve", "--set", "xRodout=1.7", "--set", "beta=-0.3")
    assert code == 0
    assert "status: ok" in out and "beta_cuc" in out and "Rodout" in out


def test_infeasible_solve_prints_null_not_nan(capsys):
    code, out, _ = run(capsys, "solve", "--set", "xRodout=0.2", "--format", "json")
    assert code == 0
    data = json.loads(out)
    assert data["status"] == "infeasible" and "tie-rod loop" in data["message"]
    assert data["unknowns"]["beta_cr"] is None and data["residual"] is None
    assert data["points"]["UprightS"] == [None, None, None]


def test_sweep_csv_has_one_row_per_beta(capsys):
    code, out, _ = run(capsys, "sweep", "--paper", "--beta", "-1.0:0.4:0.1", "--set", "xRodout=1.8")
    assert code == 0
    rows = list(csv.DictReader(io.StringIO(out)))
    assert len(rows) == 15
    assert rows[0]["beta"] == "-1.0" and rows[-1]["beta"] == "0.4"
    statuses = {r["status"] for r in rows}
    assert statuses == {"ok", "infeasible"}
    bad = [r for r in rows if r["status"] == "infeasible"]
    assert all(r["beta_cuc"] == "" and r["UCAout_x"] == "" for r in bad)  # undefined is empty
    good = [r for r in rows if r["status"] == "ok"]
    assert all(float(r["residual"]) < 1e-10 for r in good)
    for r in good:
        ref = dws_nb.solve_paper(beta=float(r["beta"]))
        assert float(r["UprightS_z"]) == pytest.approx(ref.points["UprightS"][2], abs=1e-12)


def test_sweep_json(capsys):
    code, out, _ = run(capsys, "sweep", "--paper", "--beta=-0.5:-0.3:0.1", "--format", "json")
    assert code == 0
    rows = json.loads(out)
    assert [r["beta"] for r in rows] == pytest.approx([-0.5, -0.4, -0.3])
    assert {"status", "n_solutions", *paper.UNKNOWNS, "points"} <= set(rows[0])


@pytest.mark.parametrize("argv, words", [
    (["solve", "--set", "nosuch=1"], "unknown parameter 'nosuch'"),
    (["solve", "--set", "beta=abc"], "--set beta needs a number"),
    (["solve", "--set", "beta"], "--set takes NAME=VALUE"),
    (["solve", "--set", "beta=inf"], "must be finite"),
    (["sweep", "--paper", "--beta", "0:1"], "--beta must be START:STOP:STEP"),
    (["sweep", "--paper", "--beta", "0:1:0"], "STEP must be non-zero"),
    (["sweep", "--paper", "--beta", "1:0:0.1"], "STEP must be non-zero and go from START towards STOP"),
    (["sweep", "--paper", "--beta", "0:1:0.1", "--set", "beta=0"], "beta is swept by --beta"),
])
def test_bad_values_exit_nonzero_with_one_line_naming_them(capsys, argv, words):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == ""
    assert err.count("\n") == 1 and err.startswith("dws-nb: error:") and words in err


def test_parse_range_includes_stop():
    assert np.allclose(cli.parse_range("0:1:0.25", "x"), [0, 0.25, 0.5, 0.75, 1.0])
    assert np.allclose(cli.parse_range("1:0:-0.5", "x"), [1.0, 0.5, 0.0])


def test_absurd_ranges_are_refused_in_one_line(capsys):
    code, out, err = run(capsys, "sweep", "--paper", "--beta", "0:1e308:1e-308")
    assert code == 2 and out == "" and err.count("\n") == 1 and "--beta gives more than" in err


def test_paper_solve_reports_the_steering_axis(capsys):
    from dws_nb.corner.from_paper import steering_axis_from_paper
    code, out, _ = run(capsys, "solve", "--format", "json")
    axis = json.loads(out)["steering_axis"]
    ref = steering_axis_from_paper(dws_nb.solve_paper())
    assert axis["kpi_deg"] == pytest.approx(float(ref["kpi_deg"])) and set(axis) == {"caster_deg", "kpi_deg"}


def test_a_streamed_paper_sweep_keeps_the_branch_across_blocks(capsys, monkeypatch):
    """Blocks of 5 rows: the rows of paper.sweep_paper, the branch carried over each block's edge."""
    monkeypatch.setattr(cli, "STREAM_ROWS", 5)
    beta = cli.parse_range("-1.2:0.8:0.05", "--beta")
    code, out, err = run(capsys, "sweep", "--paper", "--beta=-1.2:0.8:0.05", "--set", "xRodout=1.75")
    assert code == 0 and err == ""
    rows = list(csv.DictReader(io.StringIO(out)))
    ref = paper.sweep_paper(beta, {"xRodout": 1.75})
    assert len(rows) == len(ref) == beta.size
    assert {r["status"] for r in rows} == {"ok", "infeasible"}
    for row, r in zip(rows, ref):
        assert row["status"] == r.status and int(row["n_solutions"]) == r.n_solutions
        for n in paper.UNKNOWNS:
            assert (row[n] == "") == (not r.ok)
            assert not r.ok or float(row[n]) == pytest.approx(r.unknowns[n], abs=1e-12)
    code, out, _ = run(capsys, "sweep", "--paper", "--beta=-1.2:0.8:0.05", "--set", "xRodout=1.75", "--format", "json")
    data = json.loads(out)
    assert [d["status"] for d in data] == [r.status for r in ref]
    for d, r in zip(data, ref):
        want = r.points["UprightS"].tolist() if r.ok else [None] * 3
        assert d["points"]["UprightS"] == (pytest.approx(want, abs=1e-12) if r.ok else want)


@pytest.mark.parametrize("argv, words", [
    (["solve", "--set", "xUCAout=1e308"], "parameter 'xUCAout' must be within +/-1e+06"),
    (["solve", "--set", "beta=1e400"], "must be finite"),
    (["solve", "--set", "beta=5e-324"], "must be 0 or at least 1e-100 in magnitude"),
    (["sweep", "--paper", "--beta", "1e308:1e308:1"], "--beta START must be within +/-1e+06"),
    (["sweep", "--paper", "--beta", "0:1:0.5", "--set", "xRodout=1e9"], "parameter 'xRodout' must be within"),
])
def test_hostile_numbers_exit_2_with_one_line(capsys, argv, words):
    code, out, err = run(capsys, *argv)
    assert code == 2 and out == "" and err.count("\n") == 1 and words in err, err
