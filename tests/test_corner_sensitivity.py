"""Sensitivities of the corner: every analytic derivative against central differences of the
exact solver, physical invariances, shapes, NaN with reasons, the tidy table and its export."""

import dataclasses
import json

import numpy as np
import pytest

import dws_nb
from dws_nb.corner import metrics as M
from dws_nb.corner.model import model
from dws_nb.corner.sensitivity import AXES, sensitivity
from dws_nb.corner.solve import solve
from dws_nb.corner.tangents import coordinates, dual_model
from dws_nb._dual import seed

#: (travel, rack) poses per preset, inside each preset's checked range (PRESET_RANGES)
POSES = {
    "fs_front": ([-25.0, 0.0, 10.0, 28.0], [0.0, 5.0, -10.0, 20.0]),
    "paper_baseline": ([-35.0, 0.0, 20.0, 38.0], [0.0, -8.0, 5.0, 9.0]),
    "car_sla_front": ([-75.0, 0.0, 40.0, 78.0], [0.0, 50.0, -55.0, 10.0]),
}
STEP_MM = 1e-4
REL, ABS = 1e-6, 1e-9
#: Richardson fallback: central differences at these two steps (mm), combined to O(h^4)
RICHARDSON_STEPS_MM = (1e-2, 5e-3)


def _central(design, name, axis, h, travel, rack):
    out = []
    for s in (1.0, -1.0):
        p = getattr(design, name).copy()
        p[axis] += s * h
        out.append(M.compute(solve(dataclasses.replace(design, **{name: p}), travel, rack)))
    return {k: (np.asarray(out[0][k]) - np.asarray(out[1][k])) / (2.0 * h) for k in out[0].data}


def _agrees(analytic, numeric):
    err = np.abs(numeric - analytic)
    both_nan = np.isnan(analytic) & np.isnan(numeric)
    return both_nan | (err <= ABS) | (err <= REL * np.abs(analytic))


@pytest.mark.parametrize("preset", list(POSES))
def test_every_derivative_matches_central_differences_of_the_exact_solver(preset):
    """Step 1e-4 mm, rel 1e-6 or abs 1e-9.  Where that misses, it is the solver's round-off
    (~1e-13 mm, so ~1e-9 after dividing by 2e-4 mm) on large outputs (instant centres at
    metres), not the derivative: those entries are checked, to the same tolerance, against
    a Richardson-extrapolated central difference with larger steps (1e-2 and 5e-3 mm, O(h^4)
    truncation, 100x less round-off); at most 5 % of the entries need it (23 of 630 for
    paper_baseline, whose instant centres are metres away)."""
    d = dws_nb.load_preset(preset)
    travel, rack = (np.array(v) for v in POSES[preset])
    S = sensitivity(d, travel, rack)
    assert set(S) == set(M.output_keys(d)) and S.points == tuple(d.hardpoints)
    assert np.all(S.status != "infeasible")
    fallbacks = 0
    checked = 0
    for name in S.points:
        for j in range(3):
            fd = _central(d, name, j, STEP_MM, travel, rack)
            for key in S:
                an = S[key][name][:, j]
                checked += 1
                ok = _agrees(an, fd[key])
                if ok.all():
                    continue
                fallbacks += 1
                a = _central(d, name, j, RICHARDSON_STEPS_MM[0], travel, rack)[key]
                b = _central(d, name, j, RICHARDSON_STEPS_MM[1], travel, rack)[key]
                rich = (4.0 * b - a) / 3.0
                assert _agrees(an, rich).all(), (key, name, AXES[j], an, fd[key], rich)
    assert fallbacks <= 0.05 * checked, (fallbacks, checked)


@pytest.mark.parametrize("preset", list(POSES))
def test_values_are_the_solvers_outputs(preset):
    d = dws_nb.load_preset(preset)
    travel, rack = POSES[preset]
    S = sensitivity(d, travel, rack)
    ref = M.compute(solve(d, travel, rack))
    for k in ref:
        np.testing.assert_array_equal(S.metrics[k], ref[k])


@pytest.mark.parametrize("preset", list(POSES))
def test_the_differentiated_model_is_the_solvers_model(preset):
    d = dws_nb.load_preset(preset)
    m = model(d)
    names = coordinates(d)
    pts = {n: seed(getattr(d, n), 3 * len(names) + 1, 3 * i, 0) for i, n in enumerate(names)}
    dm = dual_model(m, pts)

    def flat(x):
        if isinstance(x, tuple):
            return [c for item in x for c in flat(item)]
        if isinstance(x, dict):
            return [c for key in sorted(x) for c in flat(x[key])]
        if isinstance(x, str) or x is None:
            return []
        return [float(getattr(x, "v", x))]

    fields = ["c_l", "e1_l", "e2_l", "k_l", "r_l", "c_u", "e1_u", "e2_u", "k_u", "r_u", "l_ul", "tie_inner", "l_t",
              "t_ax", "rho_t", "W0", "C0", "local", "damper", "damper_chassis"]
    for f in fields:
        got, want = flat(getattr(dm, f)), flat(getattr(m, f))
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-9, err_msg=f)


@pytest.mark.parametrize("preset", list(POSES))
def test_moving_a_pivot_along_its_own_hinge_axis_changes_nothing(preset):
    d = dws_nb.load_preset(preset)
    travel, rack = POSES[preset]
    S = sensitivity(d, travel, rack)
    axes = {}
    for arm in ("uca", "lca"):
        k = getattr(d, f"{arm}_rear") - getattr(d, f"{arm}_front")
        axes[f"{arm}_front"] = axes[f"{arm}_rear"] = k / np.linalg.norm(k)
    axes["spindle_point"] = d.spin_axis  # the spin axis keeps its line
    for key in S:
        scale = max(1.0, float(np.nanmax(np.abs(S.matrix(key)))))
        for name, k in axes.items():
            along = S[key][name] @ k
            assert np.all(np.abs(along[np.isfinite(along)]) <= 1e-9 * scale), (key, name, along)


@pytest.mark.parametrize("preset", list(POSES))
def test_moving_the_whole_design_rigidly_changes_only_absolute_positions(preset):
    """Up by 1 mm (ground too): no angle, gain, length or height above ground changes; the
    instant centres' absolute z rise by 1.  Forward by 1 mm: only the side-view IC's x."""
    d = dws_nb.load_preset(preset)
    travel, rack = POSES[preset]
    S = sensitivity(d, travel, rack)
    moves = {2: {"fvic_z_mm", "svic_z_mm"}, 0: {"svic_x_mm"}}
    for axis, absolute in moves.items():
        for key in S:
            total = sum(S[key][name][..., axis] for name in S.points)
            want = 1.0 if key in absolute else 0.0
            scale = max(1.0, float(np.nanmax(np.abs(S.matrix(key)))))
            finite = np.isfinite(total)
            assert finite.any() or key in S.reasons
            assert np.all(np.abs(total[finite] - want) <= 1e-9 * scale), (key, AXES[axis], total)


def test_shapes_broadcast_like_solve_and_grid_like_sweep():
    d = dws_nb.load_preset("fs_front")
    S = sensitivity(d, np.zeros((2, 3)), [0.0, 1.0, 2.0])
    assert S.shape == (2, 3) and S["camber_deg"]["tie_inner"].shape == (2, 3, 3)
    assert S.matrix("toe_deg").shape == (2, 3, 12, 3)
    one = sensitivity(d, 10.0, 5.0)
    assert one.shape == () and one["toe_deg"]["tie_inner"].shape == (3,)
    g = sensitivity(d, [-10.0, 0.0, 10.0], [0.0, 5.0], grid=True)
    assert g.shape == (2, 3)
    np.testing.assert_allclose(g["toe_deg"]["tie_inner"][1, 0], one["toe_deg"]["tie_inner"] * 0 +
                               sensitivity(d, -10.0, 5.0)["toe_deg"]["tie_inner"], rtol=0, atol=1e-15)
    assert np.array_equal(g.travel_mm[1], [-10.0, 0.0, 10.0]) and np.array_equal(g.rack_mm[:, 0], [0.0, 5.0])


def test_a_design_without_damper_has_no_damper_outputs_or_points():
    d = dws_nb.load_preset("paper_baseline")
    S = sensitivity(d, 0.0)
    assert "motion_ratio" not in S and "damper_outer" not in S.points and len(S.points) == 10
    with pytest.raises(KeyError, match="motion_ratio"):
        S["motion_ratio"]


def test_damper_points_move_only_the_damper_outputs():
    d = dws_nb.load_preset("fs_front")
    S = sensitivity(d, [-20.0, 15.0])
    for key in S:
        for name in ("damper_chassis", "damper_outer"):
            v = S[key][name]
            if key in ("damper_length_mm", "motion_ratio", "wheel_rate_n_per_mm"):
                assert np.abs(v).max() > 1e-4
            else:
                assert np.all(v == 0.0)


def test_the_tyre_at_the_design_position_depends_only_on_the_wheel():
    """At travel 0, rack 0 the pose is the design: camber depends only on the spin axis."""
    S = sensitivity(dws_nb.load_preset("fs_front"), 0.0)
    for name in S.points:
        if name not in ("wheel_center", "spindle_point"):
            assert np.abs(S["camber_deg"][name]).max() < 1e-12, name
    a = S["camber_deg"]["spindle_point"]
    assert np.abs(a + S["camber_deg"]["wheel_center"]).max() < 1e-12 and abs(a[2]) > 0.5


def test_infeasible_poses_are_nan_with_the_solvers_message():
    d = dws_nb.load_preset("fs_front")
    S = sensitivity(d, [0.0, 400.0])
    assert list(S.status) == ["ok", "infeasible"]
    for key in S:
        assert np.all(np.isnan(S.matrix(key)[1])) and np.all(np.isfinite(S.matrix(key)[0]))
    rows = S.table(["toe_deg"], ["tie_inner"]).rows()
    assert rows[3]["value"] is None and rows[3]["message"].startswith("Infeasible at travel 400 mm")
    assert rows[0]["value"] is not None and rows[0]["message"] == ""


def test_undefined_outputs_are_nan_with_their_reason():
    d = dws_nb.load_preset("paper_baseline")  # its side-view IC goes to infinity below -15 mm
    S = sensitivity(d, -30.0)
    assert np.isnan(S.metrics["svic_x_mm"]) and np.all(np.isnan(S["svic_x_mm"]["uca_outer"]))
    assert "side-view" in S.reasons["svic_x_mm"]
    row = S.table(["svic_x_mm"], ["uca_outer"]).rows()[0]
    assert row["value"] is None and "side-view instant centre is at infinity" in row["message"]


def test_table_is_tidy_and_exports_csv_and_json():
    d = dws_nb.load_preset("fs_front")
    S = sensitivity(d, [-10.0, 10.0], 2.0)
    t = S.table(["camber_deg", "bump_steer_deg_per_mm"], ["tie_inner", "uca_outer"])
    assert list(t) == ["travel_mm", "rack_mm", "output", "unit", "point", "axis", "value", "message"]
    assert t.n_rows == 2 * 2 * 2 * 3
    rows = json.loads(t.to_json())
    r = rows[2 * 2 * 3 + 2 * 3 + 3 + 2]  # pose 1, bump steer, uca_outer, z
    assert (r["travel_mm"], r["output"], r["point"], r["axis"], r["unit"]) == \
        (10.0, "bump_steer_deg_per_mm", "uca_outer", "z", "deg/mm/mm")
    assert r["value"] == S["bump_steer_deg_per_mm"]["uca_outer"][1, 2]
    lines = t.to_csv().splitlines()
    assert lines[0] == "travel_mm,rack_mm,output,unit,point,axis,value,message" and len(lines) == 25
    assert float(lines[1].split(",")[6]) == S["camber_deg"]["tie_inner"][0, 0]
    full = S.table()
    assert full.n_rows == 2 * len(S) * len(S.points) * 3
    with pytest.raises(ValueError, match="unknown output 'camber'"):
        S.table(["camber"])
    with pytest.raises(ValueError, match="unknown point 'tie_in'.*tie_inner"):
        S.table(points=["tie_in"])


def test_ranked_orders_by_magnitude_with_sign():
    S = sensitivity(dws_nb.load_preset("fs_front"), [0.0, 20.0])
    top = S.ranked("bump_steer_deg_per_mm", (1,))
    assert len(top) == 10 and [abs(v) for _, _, v in top] == sorted((abs(v) for _, _, v in top), reverse=True)
    p, a, v = top[0]
    assert v == S["bump_steer_deg_per_mm"][p][1, AXES.index(a)]
    assert len(S.ranked("toe_deg", (0,), n=None)) == 36
    with pytest.raises(ValueError, match="one pose"):
        S.ranked("toe_deg")


def test_bad_input_is_refused_by_name():
    d = dws_nb.load_preset("fs_front")
    with pytest.raises(ValueError, match="design must be a dws_nb Design"):
        sensitivity({"name": "x"})
    with pytest.raises(ValueError, match="travel_mm must be finite"):
        sensitivity(d, [0.0, np.nan])
    with pytest.raises(ValueError, match="rack_mm must be a number"):
        sensitivity(d, 0.0, "a")
    with pytest.raises(ValueError, match="do not broadcast"):
        sensitivity(d, [0.0, 1.0], [0.0, 1.0, 2.0])
    with pytest.raises(ValueError, match="1-D"):
        sensitivity(d, np.zeros((2, 2)), 0.0, grid=True)


def test_public_api():
    assert dws_nb.sensitivity is sensitivity
