"""Classroom exercises: the checks accept right answers, reject wrong ones with a useful
message, and every student and teacher notebook runs headless."""

import sys
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

import dws_nb
from dws_nb import exercises as ex
from dws_nb import paper
from dws_nb.geometry import homogeneous, rot3D, rot3DZXY

from notebook_harness import cell_text, execute

ROOT = Path(__file__).resolve().parent.parent
EXERCISES = ROOT / "notebooks" / "exercises"
STUDENT = sorted(EXERCISES.glob("*.ipynb"))
TEACHER = sorted((EXERCISES / "solutions").glob("*.ipynb"))


def _wrong(result, *words):
    """A rejection: not ok, says so, gives a hint, and names what is wrong."""
    assert not result.ok and not bool(result)
    assert str(result).startswith("NOT YET.") and result.hint
    for w in words:
        assert w.lower() in (result.message + " " + result.hint).lower(), (w, str(result))


# ---- independent references (not the module's own helpers) --------------------------


def _edge(name, inside, outside, **params):
    """Bisect the boundary of assembly between an assembling and a failing value."""
    f = lambda v: 1.0 if dws_nb.solve_paper(params, **{name: v}).ok else -1.0  # noqa: E731
    return brentq(f, inside, outside, xtol=1e-9)


BETA_LO = _edge("beta", -0.4, -1.2)
BETA_HI = _edge("beta", -0.4, 0.6)
ROD_LO = _edge("xRodout", 1.8, 1.0)
ROD_HI = _edge("xRodout", 1.8, 3.0)


def test_interval_references_match_the_solver_on_a_fine_grid():
    grid = np.linspace(-np.pi, np.pi, 62_832)
    ok = dws_nb.solve_paper(beta=grid).ok
    inside = grid[ok & (grid > -1.5) & (grid < 1.0)]
    assert inside.min() == pytest.approx(BETA_LO, abs=2e-4) and inside.max() == pytest.approx(BETA_HI, abs=2e-4)
    assert np.all(ok[(grid >= BETA_LO + 1e-4) & (grid <= BETA_HI - 1e-4)])
    assert -0.95 < BETA_LO < -0.9 and 0.25 < BETA_HI < 0.3


# ---- exercise 1: the homogeneous transform ------------------------------------------

T = ex.TRANSFORM_TASK
R_REF = rot3DZXY(T["alpha_cuc"], T["beta_cuc"], T["gamma_cuc"])
T_REF = np.array([T["txcuc"], T["tycuc"], T["tzcuc"]])


def test_transform_accepts_the_paper_matrix_built_by_hand():
    a, b, g = T["alpha_cuc"], T["beta_cuc"], T["gamma_cuc"]
    rx = np.array([[1, 0, 0], [0, np.cos(a), -np.sin(a)], [0, np.sin(a), np.cos(a)]])
    ry = np.array([[np.cos(b), 0, np.sin(b)], [0, 1, 0], [-np.sin(b), 0, np.cos(b)]])
    rz = np.array([[np.cos(g), -np.sin(g), 0], [np.sin(g), np.cos(g), 0], [0, 0, 1]])
    A = np.eye(4)
    A[:3, :3], A[:3, 3] = rz @ rx @ ry, T_REF
    r = ex.check_transform(A)
    assert r.ok and bool(r) and str(r).startswith("RIGHT.") and "ZXY" in r.message
    assert ex.check_transform(A.tolist()).ok  # nested lists are fine too


@pytest.mark.parametrize("make, words", [
    (lambda: homogeneous(rot3D(T["alpha_cuc"], T["beta_cuc"], T["gamma_cuc"]), T_REF), ["wrong order", "rotZ.rotY.rotX"]),
    (lambda: homogeneous(R_REF, T_REF).T, ["bottom row", "transpose"]),
    (lambda: homogeneous(R_REF.T, T_REF), ["transpose", "inverse"]),
    (lambda: homogeneous(R_REF, np.zeros(3)), ["translation is missing"]),
    (lambda: homogeneous(R_REF, -T_REF), ["wrong sign"]),
    (lambda: homogeneous(rot3DZXY(T["alpha_cuc"], -T["beta_cuc"], T["gamma_cuc"]), T_REF), ["rotY", "sign"]),
    (lambda: homogeneous(rot3DZXY(*np.degrees([T["alpha_cuc"], T["beta_cuc"], T["gamma_cuc"]])), T_REF),
     ["degrees"]),
    (lambda: homogeneous(2 * R_REF, T_REF), ["not a rotation"]),
    (lambda: np.eye(4), ["rotation", "angle"]),
    (lambda: np.eye(3), ["shape (4, 4)"]),
    (lambda: None, ["no matrix yet"]),
    (lambda: "abc", ["4x4"]),
])
def test_transform_rejects_the_usual_slips_by_name(make, words):
    _wrong(ex.check_transform(make()), *words)


# ---- exercise 2: the beta range -----------------------------------------------------


def test_beta_range_accepts_the_exact_ends_within_tolerance():
    for lo, hi in [(BETA_LO, BETA_HI), (BETA_LO + 0.009, BETA_HI - 0.009), (BETA_LO - 0.009, BETA_HI + 0.009)]:
        r = ex.check_beta_range(lo, hi)
        assert r.ok, str(r)
    # the message explains both ends: the domain below (beta_lcu > 0), the upper loop above
    assert "beta_lcu" in r.message and "upper loop" in r.message and f"{BETA_LO:.4f}" in r.message


@pytest.mark.parametrize("lo, hi, words", [
    (-0.5, None, ["no answer yet"]),
    (-0.5, BETA_HI, ["starts at -0.5000", "already assembles", "lower the low end"]),
    (-1.0, BETA_HI, ["starts at -1.0000", "does not assemble", "beta_lcu", "raise the low end"]),
    (BETA_LO, 0.5, ["ends at 0.5000", "upper loop", "too short", "lower the high end"]),
    (BETA_LO, 0.0, ["still assembles", "raise the high end"]),
    (0.2, -0.9, ["must not exceed"]),
    (float("nan"), 0.2, ["not a finite number"]),
    ("low", 0.2, ["must be a number"]),
])
def test_beta_range_rejects_wrong_ends_and_says_why(lo, hi, words):
    _wrong(ex.check_beta_range(lo, hi), *words)


# ---- exercise 3: the tie rod -------------------------------------------------------


def test_tie_rod_range_accepts_and_explains_reach_and_domain():
    r = ex.check_tie_rod_range(ROD_LO + 0.005, ROD_HI - 0.005)
    assert r.ok, str(r)
    assert "too short" in r.message and "domain" in r.message and "alpha_lcu" in r.message
    # the reach limits quoted are those of the geometry: just below the low end the gap is tiny
    gap = dws_nb.solve_paper(xRodout=ROD_LO - 1e-3).message
    assert "too short" in gap and 1.4 < ROD_LO < 1.5 and 2.3 < ROD_HI < 2.4


@pytest.mark.parametrize("lo, hi, words", [
    (1.0, ROD_HI, ["does not assemble", "too short", "raise the low end"]),
    (ROD_LO, 2.42, ["does not assemble", "outside the paper's domain", "lower the high end"]),
    (1.6, 2.2, ["already assembles", "still assembles"]),
    (-ROD_HI, -ROD_LO, ["mirror", "positive"]),
    (..., ..., ["no answer yet"]),
])
def test_tie_rod_range_rejects_wrong_ends_and_says_why(lo, hi, words):
    _wrong(ex.check_tie_rod_range(lo, hi), *words)


# ---- exercise 4: camber gain -------------------------------------------------------


def _camber(points):
    d = points["UprightU"] - points["UprightL"]
    return np.degrees(np.arctan2(d[0], d[2]))  # deliberately in degrees here, converted below


def _gain(xUCAout, h=1e-4):
    beta = ex.CAMBER_TASK["beta"]
    rows = dws_nb.sweep_paper(np.array([beta - h, beta, beta + h]), xUCAout=xUCAout)
    assert all(r.status == "ok" for r in rows)
    return np.radians(_camber(rows[2].points) - _camber(rows[0].points)) / (2 * h)


def test_camber_gain_accepts_a_students_central_difference():
    g0, g1 = _gain(2.0), _gain(1.4)
    assert g0 < 0 and g1 < 0 and abs(g1) > abs(g0)
    r = ex.check_camber_gain(g0, g1)
    assert r.ok, str(r)
    assert "negative" in r.message and "bump" in r.message
    assert ex.check_camber_gain(g0 * 1.02, g1 * 0.98).ok  # within 3 %


@pytest.mark.parametrize("scale, words", [
    (-1.0, ["wrong sign"]),
    (np.degrees(1.0), ["degrees"]),
    (0.0, ["zero"]),
    (0.5, ["right sign", "times the right value"]),
])
def test_camber_gain_rejects_the_usual_slips(scale, words):
    g0, g1 = _gain(2.0), _gain(1.4)
    _wrong(ex.check_camber_gain(g0 * scale, g1 * scale), *words)


def test_camber_gain_names_the_wrong_arm_and_placeholders():
    g0, g1 = _gain(2.0), _gain(1.4)
    r = ex.check_camber_gain(g1, g0)  # swapped
    _wrong(r, "xUCAout = 2.0", "xUCAout = 1.4")
    _wrong(ex.check_camber_gain(None, g1), "no answer yet for the gain at xUCAout = 2.0")


# ---- exercise 5: bump steer ---------------------------------------------------------


def test_bump_steer_accepts_the_scanned_optimum_and_rejects_table2():
    grid = np.linspace(1.0, 1.6, 121)
    spreads = np.array([ex.steer_spread(z)[0] for z in grid])
    z_best = grid[np.nanargmin(spreads)]
    assert 1.2 < z_best < 1.45 and np.nanmin(spreads) < 0.05
    r = ex.check_bump_steer(z_best)
    assert r.ok, str(r)
    assert "tzcr" in r.message and "arc" in r.message
    _wrong(ex.check_bump_steer(paper.BASELINE["tzcr"]), "still varies", "raise tzcr")
    _wrong(ex.check_bump_steer(1.55), "lower tzcr")
    _wrong(ex.check_bump_steer(0.5), "does not assemble", "too short")
    _wrong(ex.check_bump_steer(None), "no answer yet")


def test_steer_is_a_heading_about_z_that_a_rack_move_changes():
    base = ex.upright_steer(dws_nb.solve_paper().points)
    moved = ex.upright_steer(dws_nb.solve_paper(tycr=2.05).points)
    assert np.isfinite(base) and abs(moved - base) > 1e-3
    many = dws_nb.solve_paper(beta=np.array([-0.5, -0.4]))
    assert ex.upright_steer(many.points)[1] == pytest.approx(base)  # broadcasts over poses


# ---- the notebooks ------------------------------------------------------------------


def test_there_are_five_exercises_each_with_a_teachers_version():
    assert len(STUDENT) >= 5
    assert [p.name for p in TEACHER] == [p.name for p in STUDENT]


def _check_cells(nb):
    cells = [c for c in nb.cells if "check" in c.metadata.get("tags", [])]
    assert cells, "every exercise ends with a tagged check cell"
    return cells


@pytest.mark.parametrize("path", STUDENT + TEACHER, ids=lambda p: str(p.relative_to(EXERCISES)))
def test_notebook_runs_headless_and_its_check_answers(path):
    import nbformat

    clean = nbformat.read(path, as_version=4)
    assert all(c.cell_type != "code" or (not c.outputs and c.execution_count is None) for c in clean.cells), \
        "notebooks are stored without outputs"
    nb, python = execute(path)
    assert Path(python).resolve() == Path(sys.executable).resolve()
    verdicts = [cell_text(c) for c in _check_cells(nb)]
    teacher = path.parent.name == "solutions"
    for v in verdicts:
        assert v.startswith("RIGHT." if teacher else "NOT YET."), v


@pytest.mark.parametrize("path", STUDENT, ids=lambda p: p.name)
def test_teachers_version_differs_from_the_students_only_in_the_answer_cells(path):
    import nbformat

    student = nbformat.read(path, as_version=4).cells
    teacher = nbformat.read(EXERCISES / "solutions" / path.name, as_version=4).cells[1:]  # after the banner
    assert len(student) == len(teacher)
    for s, t in zip(student, teacher):
        tags = s.metadata.get("tags", [])
        assert tags == t.metadata.get("tags", [])
        if "answer" in tags:
            assert "TODO" in s.source and "TODO" not in t.source
        else:
            assert s.source == t.source


# ---- exercise 6: sensitivity (hardpoint model) ---------------------------------------


def _bump_steer_20(dz):
    """Independent of the check: the corner re-solved with tie_inner moved up by dz (mm)."""
    import dataclasses

    d = dws_nb.load_preset("fs_front")
    moved = dataclasses.replace(d, tie_inner=d.tie_inner + np.array([0.0, 0.0, dz]))
    return float(dws_nb.sweep(moved, 20.0)["bump_steer_deg_per_mm"][0])


def test_sensitivity_accepts_a_central_difference_and_the_first_order_move():
    h = 0.1
    g = (_bump_steer_20(h) - _bump_steer_20(-h)) / (2 * h)
    move = -_bump_steer_20(0.0) / g
    assert g < 0 and move > 0
    r = ex.check_sensitivity(g, move)
    assert r.ok, str(r)
    assert "first-order move" in r.message and "99." in r.message and "up" in r.message
    assert abs(_bump_steer_20(move)) < 0.01 * abs(_bump_steer_20(0.0))  # what the message claims, independently


@pytest.mark.parametrize("scale_g, scale_m, words", [
    (-1.0, 1.0, ["wrong sign"]),
    (2.0, 1.0, ["2.00 times", "2 h"]),
    (1.3, 1.0, ["is not bump_steer_deg_per_mm"]),
    (1.0, -1.0, ["wrong way"]),
    (1.0, 0.5, ["does not cancel"]),
])
def test_sensitivity_rejects_the_usual_slips(scale_g, scale_m, words):
    h = 0.1
    g = (_bump_steer_20(h) - _bump_steer_20(-h)) / (2 * h)
    move = -_bump_steer_20(0.0) / g
    _wrong(ex.check_sensitivity(g * scale_g, move * scale_m), *words)


def test_sensitivity_names_toe_instead_of_bump_steer_and_placeholders():
    import dataclasses

    d = dws_nb.load_preset("fs_front")
    toe = [float(dws_nb.sweep(dataclasses.replace(d, tie_inner=d.tie_inner + [0.0, 0.0, s * 0.1]), 20.0)["toe_deg"][0])
           for s in (1, -1)]
    _wrong(ex.check_sensitivity((toe[0] - toe[1]) / 0.2, 1.0), "derivative of toe_deg")
    _wrong(ex.check_sensitivity(None, None), "no answer yet for the derivative")
