import numpy as np
import pytest
from scipy.optimize import root

import dws_nb
from dws_nb import paper

LOWS = np.array([paper.DOMAIN[n][0] for n in paper.UNKNOWNS])
HIGHS = np.array([paper.DOMAIN[n][1] for n in paper.UNKNOWNS])


def _as_vector(unknowns):
    return np.array([unknowns[n] for n in paper.UNKNOWNS])


def test_table2_is_complete_and_in_range():
    assert len(paper.PARAMETERS) == 22
    assert paper.BASELINE["beta"] == -0.4 and paper.BASELINE["xRodout"] == 1.8 and paper.BASELINE["tzcuc"] == 2.0
    for p in paper.PARAMETERS:
        assert p.low <= p.baseline <= p.high
        assert (p.low, p.high) in ((-5.0, 5.0), (-np.pi, np.pi))


def test_baseline_assembles_with_round_off_residual():
    r = dws_nb.solve_paper()
    assert r.status == "ok" and r.n_solutions >= 1
    assert r.residual < 1e-12
    for a in r.solutions:
        assert a.residual < 1e-12
        assert np.max(np.abs(paper.deqs(r.params, a.unknowns))) < 1e-12  # the literal matrix equations
        assert paper.in_domain(a.unknowns)
    assert r.chosen_index == 0
    # Reference values computed by hand for the baseline: the upper arm is nearly level
    # (the upright's top must be 1.2 from its base at Ry(-0.4) (2, 1, 0)).
    assert r.unknowns["beta_cuc"] == pytest.approx(0.0157812728, abs=1e-9)
    assert r.points["UprightL"] == pytest.approx([2 * np.cos(-0.4), 1.0, -2 * np.sin(-0.4)], abs=1e-15)
    assert np.linalg.norm(r.points["UprightU"] - r.points["UprightL"]) == pytest.approx(1.2, abs=1e-13)


def test_fast_forward_kinematics_matches_the_matrix_chain():
    r = dws_nb.solve_paper(beta=np.linspace(-0.9, 0.25, 23))
    g = paper.global_points(r.params, r.unknowns)
    for name in paper.POINTS:
        assert np.allclose(g[name], r.points[name], atol=1e-13, equal_nan=True)


def test_the_kernels_lists_of_fixed_points_and_moving_parameters_are_what_it_reads():
    # _FIXED names the points of _fixed_points; _MOVING_PARAMS the parameters _moving_points
    # reads (the array solve gathers only those where few elements have a solution)
    from dws_nb import _ops as ops
    from dws_nb.paper import kernel as k

    class Reads(dict):
        def __init__(self, *a):
            super().__init__(*a)
            self.read = set()

        def __getitem__(self, key):
            self.read.add(key)
            return super().__getitem__(key)

    p = Reads(paper.resolve_params())
    trig = (1.0, 0.0) * 3
    assert tuple(k._fixed_points(ops.SCALAR, p, trig)) == k._FIXED
    p.read.clear()
    moving = k._moving_points(ops.SCALAR, p, dict.fromkeys(paper.UNKNOWNS, 0.0), trig)
    assert p.read == set(k._MOVING_PARAMS) and len(k._MOVING_PARAMS) == len(p.read)
    assert set(moving) | set(k._FIXED) == set(paper.POINTS) and not set(moving) & set(k._FIXED)


def test_outside_assemblies_close_but_break_the_domain():
    r = dws_nb.solve_paper()
    out = r.outside()
    assert len(out) >= 1
    for a in out:
        assert a.residual < 1e-12 and not a.in_domain
        assert not paper.in_domain(a.unknowns)


def _random_params(rng, spread):
    ov = {}
    for p in paper.PARAMETERS:
        width = (p.high - p.low) * spread
        ov[p.name] = float(np.clip(p.baseline + rng.uniform(-width, width), p.low, p.high))
    return ov


def test_no_in_domain_solution_escapes_the_exact_solver():
    """A plain scipy root solve of the literal equations from many starts never finds an
    in-domain solution that the exact enumeration missed."""
    rng = np.random.default_rng(20261213)
    found_by_scipy = 0
    for trial in range(80):
        ov = _random_params(rng, 0.04 if trial % 3 else 0.12)
        res = dws_nb.solve_paper(**ov)
        exact = np.array([_as_vector(a.unknowns) for a in res.solutions]).reshape(-1, 6)
        for a in res.solutions:
            assert a.residual < 1e-10
        P = paper.resolve_params(**ov)

        def F(x):
            return paper.deqs(P, dict(zip(paper.UNKNOWNS, x)))

        for _ in range(20):
            sol = root(F, rng.uniform(LOWS, HIGHS), method="hybr")
            if not (sol.success and np.max(np.abs(F(sol.x))) < 1e-9):
                continue
            x = LOWS + np.mod(sol.x - LOWS, 2 * np.pi)
            if np.all(x <= HIGHS + 1e-9):
                found_by_scipy += 1
                assert exact.size and np.min(np.max(np.abs(exact - x), axis=1)) < 1e-6, (ov, x, exact)
    assert found_by_scipy > 60  # the cross-check really ran into solutions


def test_several_solutions_are_all_returned():
    rng = np.random.default_rng(5)
    counts = []
    for _ in range(150):
        r = dws_nb.solve_paper(**_random_params(rng, 0.04))
        counts.append(r.n_solutions)
        assert len(r.solutions) == r.n_solutions
        if r.n_solutions > 1:
            vecs = np.array([_as_vector(a.unknowns) for a in r.solutions])
            d = np.linalg.norm(vecs[:, None] - vecs[None], axis=-1) + np.eye(len(vecs))
            assert d.min() > 1e-9  # distinct
    assert max(counts) >= 2


def test_link_lengths_and_hinge_points_are_preserved_over_a_sweep():
    beta = np.linspace(-0.9, 0.25, 200)
    r = dws_nb.solve_paper(beta=beta)
    assert np.all(r.status == "ok")
    P = r.points
    dist = lambda a, b: np.linalg.norm(P[a] - P[b], axis=-1)  # noqa: E731
    assert np.allclose(dist("UCAout", "UCAinF"), np.hypot(2.0, 1.0), atol=1e-12)
    assert np.allclose(dist("UCAout", "UCAinR"), np.hypot(2.0, 1.0), atol=1e-12)
    assert np.allclose(dist("UprightU", "UprightL"), 1.2, atol=1e-12)
    assert np.allclose(dist("UprightS", "UprightL"), np.linalg.norm([0.6, 0.5, 0.0]), atol=1e-12)
    assert np.allclose(dist("UprightS", "UprightU"), np.linalg.norm([0.6, 0.5, 0.0]), atol=1e-12)
    assert np.allclose(dist("Rodout", "Rodin"), 1.8, atol=1e-12)
    for name in ("UCAinF", "UCAinR", "LCAinF", "LCAinR", "Rodin"):  # on the hinge axes / chassis
        assert np.ptp(P[name], axis=0) == pytest.approx(np.zeros(3), abs=1e-15)
    assert np.max(r.residual) < 1e-12


def test_batch_equals_loop():
    beta = np.linspace(-1.2, 0.6, 41)
    batch = dws_nb.solve_paper(beta=beta, xRodout=1.7)
    for k, b in enumerate(beta):
        one = dws_nb.solve_paper(beta=float(b), xRodout=1.7)
        assert one.status == batch.status[k]
        assert one.n_solutions == batch.n_solutions[k]
        np.testing.assert_allclose(_as_vector(one.unknowns), [batch.unknowns[n][k] for n in paper.UNKNOWNS],
                                   atol=1e-14)
        np.testing.assert_allclose(one.points["UprightS"], batch.points["UprightS"][k], atol=1e-14)
    assert set(batch.status) == {"ok", "infeasible"}


def test_any_parameter_can_be_an_array_and_shapes_broadcast():
    r = dws_nb.solve_paper(beta=np.array([[-0.4], [-0.3]]), xRodout=np.array([1.7, 1.8, 1.9]))
    assert r.shape == (2, 3)
    assert r.points["UCAout"].shape == (2, 3, 3)
    assert r.all_unknowns.shape == (2, 3, 16, 6)
    assert len(r.message) == 6


def _two_solutions():
    """A random parameter set (seeded) with at least two in-domain solutions, and its solve."""
    rng = np.random.default_rng(5)
    for _ in range(300):
        ov = _random_params(rng, 0.04)
        r = dws_nb.solve_paper(**ov)
        if r.n_solutions > 1:
            return ov, r
    pytest.fail("no parameter set with two in-domain solutions")


def test_parameters_broadcast_with_a_previous_per_element_choose_per_element():
    # every parameter one value (stride-0 views), the preference not: each element's choice
    # follows its own row, as a scalar solve with that row does
    ov, r = _two_solutions()
    rows = np.array([_as_vector(a.unknowns) for a in r.solutions] + [[np.nan] * 6])
    views = {k: np.broadcast_to(v, (len(rows),)) for k, v in ov.items()}
    got = dws_nb.solve_paper(**views, previous=rows)
    for j, row in enumerate(rows):
        one = dws_nb.solve_paper(**ov, previous=dict(zip(paper.UNKNOWNS, row)))
        assert got.status[j] == one.status
        assert np.array(_as_vector({k: v[j] for k, v in got.unknowns.items()})) == pytest.approx(
            _as_vector(one.unknowns), abs=1e-12)


def test_continuity_follows_the_previous_solution():
    ov, r = _two_solutions()
    sols = r.solutions
    for a in sols:
        again = dws_nb.solve_paper(**ov, previous=a.unknowns)
        assert again.rule == "continuity"
        assert _as_vector(again.unknowns) == pytest.approx(_as_vector(a.unknowns), abs=1e-12)
    # without a previous solution the rule is the documented one: nearest to all-zero angles
    norms = [np.linalg.norm(_as_vector(a.unknowns)) for a in sols]
    assert _as_vector(r.unknowns) == pytest.approx(_as_vector(sols[int(np.argmin(norms))].unknowns))


def test_sweep_keeps_one_branch():
    rows = dws_nb.sweep_paper(np.linspace(-0.9, 0.25, 60))
    u = np.array([_as_vector(r.unknowns) for r in rows])
    assert np.max(np.abs(np.diff(u, axis=0))) < 0.1  # no jump between neighbouring rows


@pytest.mark.parametrize("overrides, words", [
    ({"xUprightU": 5.0}, ["upper loop", "too long", "misses by 0.79"]),
    ({"xUprightU": 0.1}, ["upper loop", "too short"]),
    ({"xRodout": 0.2}, ["tie-rod loop", "too short", "misses by 1.27"]),
    ({"xUCAout": 1.99, "yUCAout": 0.85, "yUCAinR": 1.56, "alpha_cuc": -0.1, "gamma_cuc": -0.63, "xLCAout": 1.82,
      "yLCAout": 1.23, "yLCAinR": 2.49, "txlcu": 2.29, "tylcu": 0.74, "xUprightU": 1.35, "xUprightS": 0.36,
      "yUprightS": 0.75, "zUprightS": -0.03, "xRodout": 2.06, "txcuc": 0.77, "tycuc": 0.28, "tzcuc": 2.7,
      "txcr": 0.35, "tycr": 1.9, "tzcr": 1.4, "beta": 0.12}, ["closes only at beta_cuc", "1.009", "outside"]),
    ({"xUCAout": 2.16, "yUCAout": 0.85, "yUCAinR": 1.95, "alpha_cuc": 0.16, "gamma_cuc": 0.58, "xLCAout": 1.92,
      "yLCAout": 0.93, "yLCAinR": 2.3, "txlcu": 1.73, "tylcu": 0.91, "xUprightU": 1.46, "xUprightS": 0.77,
      "yUprightS": 0.53, "zUprightS": 0.2, "xRodout": 0.95, "txcuc": 0.31, "tycuc": -0.29, "tzcuc": 1.5,
      "txcr": 0.38, "tycr": 2.21, "tzcr": 0.87, "beta": -0.72}, ["both loops close", "gamma_lcu", "outside"]),
])
def test_infeasible_inputs_say_which_loop_and_by_how_much(overrides, words):
    r = dws_nb.solve_paper(**overrides)
    assert r.status == "infeasible" and r.n_solutions == 0
    assert np.isnan(r.residual) and all(np.isnan(v) for v in r.unknowns.values())
    assert np.all(np.isnan(r.points["UCAout"]))
    for w in words:
        assert w in r.message
    assert r.solutions == ()


def test_toggle_is_singular_not_a_crash():
    # bisect on beta to the end of the baseline's travel, where the upper loop toggles
    lo, hi = 0.25, 0.4
    assert dws_nb.solve_paper(beta=lo).status == "ok" and dws_nb.solve_paper(beta=hi).status == "infeasible"
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if dws_nb.solve_paper(beta=mid).status == "infeasible" else (mid, hi)
    r = dws_nb.solve_paper(beta=lo)
    assert r.status == "singular"
    assert "toggle" in r.message and "upper loop" in r.message
    assert r.residual < 1e-10
    assert dws_nb.solve_paper(beta=lo - 1e-3).n_solutions == 2 * r.n_solutions  # the two roots merged


def test_steering_point_on_the_upright_axis_is_singular_when_it_closes():
    p = paper.resolve_params(yUprightS=0.0, zUprightS=0.0)
    c_S = dws_nb.solve_paper(yUprightS=0.0, zUprightS=0.0, xRodout=9.0)  # the loop cannot close
    assert c_S.status == "infeasible"
    base = dws_nb.solve_paper()
    u = (base.points["UprightU"] - base.points["UprightL"]) / 1.2
    S = base.points["UprightL"] + p["xUprightS"] * u
    length = float(np.linalg.norm(S - base.points["Rodin"]))
    r = dws_nb.solve_paper(yUprightS=0.0, zUprightS=0.0, xRodout=length)
    assert r.status == "singular" and "own axis" in r.message
    assert r.residual < 1e-9


def test_gimbal_lock_returns_the_pose_and_says_so():
    # beta = 0 puts the upright's base at (2, 1, 0) right under UCAout (2, 1, 2) at
    # beta_cuc = 0: with xUprightU = 2 the upright is vertical, beta_lcu = -pi/2.
    r = dws_nb.solve_paper(beta=0.0, xUprightU=2.0)
    assert r.status == "ok"
    assert not r.angles_unique and "gimbal lock" in r.message
    assert r.unknowns["beta_lcu"] == pytest.approx(-np.pi / 2, abs=1e-9)
    for a in r.solutions:
        assert a.residual < 1e-12 and a.gimbal
        assert np.max(np.abs(paper.deqs(r.params, a.unknowns))) < 1e-12


def test_zero_length_upright_is_reported():
    r = dws_nb.solve_paper(xUprightU=0.0)
    assert r.status in ("infeasible", "singular")
    assert "xUprightU" in r.message


@pytest.mark.parametrize("kwargs, match", [
    ({"bogus": 1.0}, "unknown parameter 'bogus'"),
    ({"beta": float("nan")}, "parameter 'beta' must be finite"),
    ({"xRodout": "long"}, "parameter 'xRodout' must be a number"),
    ({"beta": np.zeros(3), "xRodout": np.ones(4)}, "do not broadcast"),
    ({"previous": [0.0, 1.0]}, r"previous must have shape \(\.\.\., 6\)"),
    ({"previous": {"beta_cuc": 0.0}}, "previous must name all six unknowns"),
])
def test_bad_input_raises_a_clear_value_error(kwargs, match):
    with pytest.raises(ValueError, match=match):
        dws_nb.solve_paper(**kwargs)


def test_per_solution_lists_refuse_array_input_with_a_hint():
    r = dws_nb.solve_paper(beta=np.array([-0.4, -0.3]))
    with pytest.raises(ValueError, match="n_solutions"):
        r.solutions


def test_inputs_are_not_mutated():
    beta = np.linspace(-0.5, 0.0, 5)
    keep = beta.copy()
    params = {"xRodout": 1.8}
    dws_nb.solve_paper(params, beta=beta)
    assert np.array_equal(beta, keep) and params == {"xRodout": 1.8}


def test_booleans_are_not_numbers():
    with pytest.raises(ValueError, match="parameter 'beta' must be a number, got a boolean"):
        dws_nb.solve_paper(beta=True)
    with pytest.raises(ValueError, match="'xRodout' must be a number, got a boolean"):
        dws_nb.solve_paper(xRodout=np.array([True, False]))


def test_a_previous_of_the_wrong_shape_is_named():
    with pytest.raises(ValueError, match=r"previous must broadcast to the parameters' shape \(2,\)"):
        dws_nb.solve_paper(beta=np.array([-0.4, -0.3]), previous=np.zeros((3, 6)))


# ---- the fast chooser against the plain 16-candidate reference ------------------------

from dws_nb import _ops  # noqa: E402
from dws_nb.paper import kernel as _kernel_mod  # noqa: E402
from dws_nb.paper import solve as _solve_mod  # noqa: E402
from paper_cases import singular_cases  # noqa: E402


def _reference_choice(o, params, ref):
    """The plain reference: every one of the 16 candidates enumerated, tested, chosen."""
    return _kernel_mod._choose(o, params, _kernel_mod._kernel(o, params, ref))


def _random_arrays(rng, n):
    """``n`` random parameter sets around the baseline, a third each at spreads 5%, 15%, 50%."""
    spread = np.repeat([0.05, 0.15, 0.5], -(-n // 3))[:n]
    out = {}
    for p in paper.PARAMETERS:
        out[p.name] = np.clip(p.baseline + rng.uniform(-1, 1, n) * (p.high - p.low) * spread, p.low, p.high)
    return out


def _assert_same_choice(fast, ref, unknowns_fast=None):
    for key in ("status", "n_solutions", "chosen", "angles_unique"):
        np.testing.assert_array_equal(fast[key], ref[key], err_msg=key)
    for name in paper.UNKNOWNS:
        got = fast["unknowns"][name] if unknowns_fast is None else unknowns_fast[name]
        np.testing.assert_allclose(got, ref["unknowns"][name], atol=1e-12, rtol=0, err_msg=name)
    np.testing.assert_allclose(fast["residual"], ref["residual"], atol=1e-14, rtol=0)


def test_fast_choice_agrees_with_the_full_enumeration_on_100000_random_sets():
    rng = np.random.default_rng(20261215)
    n = 100_000
    P = _random_arrays(rng, n)
    # half chosen by continuity from a random previous solution, half by the neutral rule
    prev = np.where(np.arange(n)[:, None] % 2 == 0, rng.uniform(LOWS, HIGHS, (n, 6)), 0.0)
    ref = _reference_choice(_ops.ARRAY, P, tuple(prev[:, j] for j in range(6)))
    r = dws_nb.solve_paper(P, previous=prev)  # blocks on threads, as users run it
    fast = {"status": r.status_code, "n_solutions": r.n_solutions, "chosen": r._chosen,
            "angles_unique": r.angles_unique, "unknowns": r.unknowns, "residual": r.residual}
    _assert_same_choice(fast, ref)
    for name in paper.POINTS:
        want = np.stack(np.broadcast_arrays(*ref["points"][name], np.zeros(n))[:3], axis=-1)
        np.testing.assert_allclose(r.points[name], want, atol=1e-14, rtol=0)
    counts = np.bincount(r.n_solutions)
    assert counts[0] > 1000 and counts[1] > 1000 and counts[2] > 100  # the cases are all exercised
    assert set(np.unique(r.status_code)) >= {0, 1}  # ok and infeasible (singular needs exact cases, below)
    assert np.nanmax(r.residual) < 1e-10
    # one parameter set at a time (the scalar path): the same choice, and the same solutions listed
    for k in range(0, n, 97):
        one = {name: float(v[k]) for name, v in P.items()}
        got = dws_nb.solve_paper(one, previous=prev[k])
        want = _kernel_mod._kernel(_ops.SCALAR, one, tuple(float(x) for x in prev[k]))
        want_choice = _kernel_mod._choose(_ops.SCALAR, one, want)
        assert got.status_code == want_choice["status"] and got.n_solutions == want_choice["n_solutions"]
        assert got._chosen == want_choice["chosen"] and got.angles_unique == want_choice["angles_unique"]
        listed = [c for c, closes, inside in zip(want["cands"], want["closes"], want["inside"]) if closes and inside]
        assert [tuple(a.unknowns.values()) for a in got.solutions] == listed
        if got.n_solutions:
            assert got.residual == want_choice["residual"]
            assert got.chosen_index == int(np.count_nonzero(got.valid[: got._chosen]))


def test_fast_choice_agrees_with_the_full_enumeration_on_the_singular_cases():
    cases = singular_cases() + [{"beta": 0.0, "xUprightU": 2.0, "previous": np.full(6, 0.3)}]
    statuses = set()
    for case in cases:
        case = dict(case)
        previous = case.pop("previous", None)
        P = paper.resolve_params(**case)
        ref = tuple(float(x) for x in previous) if previous is not None else (0.0,) * 6
        got = dws_nb.solve_paper(P, previous=previous)
        want = _reference_choice(_ops.SCALAR, P, ref)
        fast = {"status": got.status_code, "n_solutions": got.n_solutions, "chosen": got._chosen,
                "angles_unique": got.angles_unique, "residual": got.residual}
        _assert_same_choice(fast, want, got.unknowns)
        statuses.add(got.status)
        # the same cases as arrays (constant parameters broadcast, and as full copies)
        arr = paper.resolve_params(**{**case, "beta": np.full(3, P["beta"])})
        for params in (arr, {n: np.array(v) for n, v in arr.items()}):
            many = dws_nb.solve_paper(params, previous=previous)
            ref_arr = _reference_choice(_ops.ARRAY, {n: np.array(v) for n, v in arr.items()},
                                        tuple(np.full(3, x) for x in ref))
            fast = {"status": many.status_code, "n_solutions": many.n_solutions, "chosen": many._chosen,
                    "angles_unique": many.angles_unique, "unknowns": many.unknowns, "residual": many.residual}
            _assert_same_choice(fast, ref_arr)
            assert many.status[0] == got.status
    assert {"singular", "ok"} <= statuses


def test_n_solutions_of_arrays_is_int64_counting_the_in_domain_candidates():
    r = dws_nb.solve_paper(beta=np.linspace(-1.2, 0.6, 3000))
    assert r.n_solutions.dtype == np.int64  # 0-4, but a user's r.n_solutions * 100 must not wrap
    np.testing.assert_array_equal(r.n_solutions, np.count_nonzero(r.valid, axis=-1))
    assert {0, 1, 2} <= set(np.unique(r.n_solutions).tolist()) <= {0, 1, 2, 3, 4}


def test_a_neutral_reference_of_floats_gives_the_bits_of_one_of_zero_arrays():
    # the kernel skips subtracting a reference of the float 0.0; arrays of zeros are subtracted
    P = _random_arrays(np.random.default_rng(11), 3000)
    P["beta"] = np.linspace(-1.2, 0.6, 3000)
    floats = _kernel_mod._solve(_ops.ARRAY, P, (0.0,) * 6)
    zeros = _kernel_mod._solve(_ops.ARRAY, P, tuple(np.zeros(3000) for _ in range(6)))
    for key in ("status", "n_solutions", "chosen", "residual", "angles_unique"):
        np.testing.assert_array_equal(floats[key], zeros[key], err_msg=key)
    for name in paper.UNKNOWNS:
        np.testing.assert_array_equal(floats["unknowns"][name], zeros["unknowns"][name], err_msg=name)


def test_blocks_and_threads_do_not_change_the_result(monkeypatch):
    rng = np.random.default_rng(7)
    P = _random_arrays(rng, 5000)
    P["beta"] = np.linspace(-1.2, 0.6, 5000)  # a sweep, so whole blocks skip poses
    whole = dws_nb.solve_paper(P)
    monkeypatch.setattr(_solve_mod, "CHUNK", 256)
    for workers in (1, 2):
        monkeypatch.setattr(_solve_mod, "WORKERS", workers)
        blocks = dws_nb.solve_paper(P)
        np.testing.assert_array_equal(blocks.status_code, whole.status_code)
        np.testing.assert_array_equal(blocks.n_solutions, whole.n_solutions)
        for name in paper.UNKNOWNS:
            np.testing.assert_array_equal(blocks.unknowns[name], whole.unknowns[name])
        np.testing.assert_array_equal(blocks.points["UprightS"], whole.points["UprightS"])
# ----------------------------------------------------------------------------- hostile input (issue 9)


@pytest.mark.parametrize("params", ["abc", [("beta", 0.1)], 5, True, [], 0, np.zeros(3)])
def test_params_must_be_a_mapping(params):
    with pytest.raises(TypeError, match="params must be a mapping of Table 2 names to values"):
        dws_nb.solve_paper(params)
    with pytest.raises(TypeError, match="params must be a mapping"):
        dws_nb.track_paper([0.0, 0.1], params)


@pytest.mark.parametrize("value, words", [
    (10**400, "must be within +/-1e+06"),
    (-10**400, "must be within +/-1e+06"),
    (1e308, "must be within +/-1e+06"),
    ("1.8", "must be a number or an array of numbers, got a string '1.8'"),
    (b"1", "got a string b'1'"),
    (np.array(["1.0"]), "got an array of <U3"),
    (np.datetime64("2020-01-01"), "got an array of datetime64"),
    (np.complex128(0.1 + 5j), "got a complex number"),
    ([1.0, 2j], "got an array of complex128"),
    (np.array([1.0, None], dtype=object), "got None"),
    (5e-324, "must be 0 or at least 1e-100 in magnitude"),
    (2.2250738585072014e-308, "must be 0 or at least 1e-100 in magnitude"),
    (np.zeros((1,) * 33), "has 33 dimensions; at most 16"),
])
def test_every_parameter_takes_real_numbers_only(value, words):
    import re
    for name in ("beta", "xUCAout", "tzcr"):
        with pytest.raises(ValueError, match=re.escape(f"parameter {name!r} ") + ".*" + re.escape(words)):
            dws_nb.solve_paper(**{name: value})
        with pytest.raises(ValueError, match=re.escape(words)):
            dws_nb.solve_paper({name: value})


def test_a_broadcast_too_large_is_refused_before_allocating():
    with pytest.raises(ValueError, match=r"has shape \(100000, 100000\), 10000000000 elements; at most 10000000"):
        dws_nb.solve_paper(beta=np.zeros((10**5, 1)), xRodout=np.ones((1, 10**5)))


@pytest.mark.parametrize("value", [1e308, 1e200, 1e154, -1e308, np.inf, 10**400])
def test_a_huge_previous_is_refused_never_a_changed_status(value):
    with pytest.raises(ValueError, match=r"previous (must be within|must be finite)"):
        dws_nb.solve_paper(previous=np.full(6, value))
    with pytest.raises(ValueError, match=r"previous\['beta_cuc'\] must be"):
        dws_nb.solve_paper(previous=dict(zip(paper.UNKNOWNS, [value] + [0.0] * 5)))


def test_a_finite_previous_changes_only_the_choice():
    """Over random Table 2 sets and random finite previous values (up to the limit): the
    status and the solution count are those without previous, and the chosen solution is
    one of the solutions."""
    rng = np.random.default_rng(9)
    for _ in range(200):
        ov = {"beta": float(rng.uniform(-1.2, 0.6)), "xRodout": float(rng.uniform(1.4, 2.2))}
        ref = dws_nb.solve_paper(**ov)
        prev = rng.choice([1.0, 1e3, 1e6]) * rng.uniform(-1, 1, 6)
        prev[rng.random(6) < 0.2] = np.nan  # NaN: no preference
        r = dws_nb.solve_paper(**ov, previous=prev)
        assert (r.status, r.n_solutions) == (ref.status, ref.n_solutions)
        if r.n_solutions:
            chosen = np.array([r.unknowns[n] for n in paper.UNKNOWNS])
            assert min(np.max(np.abs(chosen - [a.unknowns[n] for n in paper.UNKNOWNS])) for a in ref.solutions) < 1e-12
    arr = dws_nb.solve_paper(beta=np.linspace(-1, 0.5, 50), previous=np.full((50, 6), 1e6))
    assert np.array_equal(arr.n_solutions, dws_nb.solve_paper(beta=np.linspace(-1, 0.5, 50)).n_solutions)


@pytest.mark.parametrize("previous, words", [
    (np.zeros((2, 6)), r"previous must be six values \(shape \(6,\)\) for scalar parameters, got shape \(2, 6\)"),
    (np.full(6, 0.1 + 1j), "previous must be a real number or an array of real numbers"),
    ({**dict.fromkeys(paper.UNKNOWNS, 0.0), "beta_cr": [0.0, 1.0]},
     r"previous\['beta_cr'\] must be one number for scalar parameters, got shape \(2,\)"),
    ({**dict.fromkeys(paper.UNKNOWNS, 0.0), "gamma_cr": "0"}, r"previous\['gamma_cr'\] must be a number"),
    (np.array([True] * 6), "previous must be a number, got a boolean"),
])
def test_a_misshapen_or_non_numeric_previous_is_named(previous, words):
    with pytest.raises(ValueError, match=words):
        dws_nb.solve_paper(previous=previous)


def test_sweeps_take_the_same_door():
    with pytest.raises(ValueError, match="beta must be within"):
        dws_nb.sweep_paper([10**400])
    with pytest.raises(ValueError, match="beta must be a number, got a boolean"):
        dws_nb.sweep_paper([True])
    with pytest.raises(ValueError, match="beta must be a 1-D sequence"):
        dws_nb.track_paper(0.1)
    with pytest.raises(ValueError, match="previous must be within"):
        dws_nb.track_paper([0.0, 0.1], previous=np.full(6, 1e300))
    with pytest.raises(ValueError, match=r"only beta is swept: the other parameters must be scalars, got arrays"):
        dws_nb.track_paper([0.0, 0.1], xRodout=np.ones((3, 1)))
    with pytest.raises(ValueError, match=r"only beta is swept"):
        dws_nb.sweep_paper([0.0, 0.1], {"xRodout": np.ones(2)})
    tracked, counts = dws_nb.track_paper(np.array([], dtype=np.float64))
    assert tracked.shape == (0, 6) and counts.shape == (0,)


def test_subsets_do_not_change_the_result(monkeypatch):
    """Gathering the elements that can use a root (or that found a solution) gives the
    same bits as computing every element (dws_nb._ops.SUBSET_FRACTION)."""
    rng = np.random.default_rng(8)
    P = _random_arrays(rng, 20_000)
    prev = rng.uniform(LOWS, HIGHS, (20_000, 6))
    results = []
    for fraction in (0.0, 0.5, 1.0):  # never, when few, always
        monkeypatch.setattr(_ops, "SUBSET_FRACTION", fraction)
        results.append(dws_nb.solve_paper(P, previous=prev))
    for r in results[1:]:
        for attr in ("status_code", "n_solutions", "_chosen", "residual", "angles_unique"):
            np.testing.assert_array_equal(getattr(r, attr), getattr(results[0], attr), err_msg=attr)
        for name in paper.UNKNOWNS:
            np.testing.assert_array_equal(r.unknowns[name], results[0].unknowns[name], err_msg=name)
        for name in paper.POINTS:
            np.testing.assert_array_equal(r.points[name], results[0].points[name], err_msg=name)


def test_points_of_scalar_parameters_are_one_value_broadcast_and_equal_per_element_ones():
    beta = np.linspace(-1.2, 0.6, 70_000)  # above PARALLEL_MIN: the worker processes' path too
    sweep = dws_nb.solve_paper(beta=beta, xRodout=1.7)
    copies = dws_nb.solve_paper({n: np.array(v) for n, v in paper.resolve_params(beta=beta, xRodout=1.7).items()})
    p = sweep.params
    constant = {"UCAinF": (p["txcuc"][0], p["tycuc"][0], p["tzcuc"][0]), "LCAinF": (0.0, 0.0, 0.0),
                "LCAinR": (0.0, p["yLCAinR"][0], 0.0), "Rodin": (p["txcr"][0], p["tycr"][0], p["tzcr"][0])}
    for name in paper.POINTS:
        got = sweep.points[name]
        assert got.shape == beta.shape + (3,) and got.dtype == np.float64
        np.testing.assert_array_equal(got, copies.points[name])  # the same bits as arrays of their own
        if name in constant:
            assert not got.flags.writeable and got.strides[0] == 0
            np.testing.assert_array_equal(got[0], constant[name])
        else:
            assert copies.points[name].strides[0] != 0
    # every parameter an array: only LCAinF, the lower arm's hinge at the origin, is one value
    assert [n for n in paper.POINTS if copies.points[n].strides[0] == 0] == ["LCAinF"]


def test_params_then_overrides_each_name_checked_once_where_it_first_appears():
    got = paper.resolve_params({"beta": 0.1, "xRodout": 1.7}, beta=0.2, tzcr=0.9)
    assert (got["beta"], got["xRodout"], got["tzcr"]) == (0.2, 1.7, 0.9)
    with pytest.raises(ValueError, match="unknown parameter 'nope'"):
        paper.resolve_params({"beta": 0.1, "nope": 1.0}, other=2.0)
    with pytest.raises(ValueError, match="unknown parameter 'other'"):
        paper.resolve_params({"beta": 0.1}, other=2.0)
    # of two refused values the first in Table 2 is named, wherever each was given
    with pytest.raises(ValueError, match="parameter 'xUCAout'"):
        paper.resolve_params({"beta": np.nan}, xUCAout=np.inf)
