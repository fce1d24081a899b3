"""The scalar math kernel (dws_nb.paper.scalar) against the ops kernel on floats, bit for bit."""

import math

import numpy as np

import dws_nb
from dws_nb import _ops, paper
from dws_nb.paper import kernel, scalar
from paper_cases import singular_cases

LOWS = np.array([paper.DOMAIN[n][0] for n in paper.UNKNOWNS])
HIGHS = np.array([paper.DOMAIN[n][1] for n in paper.UNKNOWNS])


def _same(a, b) -> bool:
    """Equal values of equal types, -0.0 told from 0.0, any NaN equal to any NaN, recursively.

    A NaN's sign bit is not compared: it is not reproducible (the same expressions on NaN
    unknowns gave NaNs of either sign once other tests had run, presumably as which of two
    NaN operands a product returns depends on how the interpreter's float code was run).
    """
    if isinstance(a, float):
        if a != a:
            return type(b) is float and b != b
        return type(b) is float and a == b and math.copysign(1.0, a) == math.copysign(1.0, b)
    if isinstance(a, (tuple, list)):
        return type(a) is type(b) and len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    if isinstance(a, dict):
        return list(a) == list(b) and all(_same(a[k], b[k]) for k in a)
    return type(a) is type(b) and a == b


def _assert_same(p: dict, ref: tuple) -> dict:
    want = kernel._solve(_ops.SCALAR, p, ref)
    got = scalar.solve(p, ref)
    assert list(got) == list(want)
    for key in want:
        assert _same(got[key], want[key]), (key, p, ref, got[key], want[key])
    return got


def test_the_scalar_kernel_is_the_ops_kernel_bit_for_bit_on_100000_random_sets():
    rng = np.random.default_rng(20261216)
    n = 100_000
    spread = np.repeat([0.05, 0.15, 0.5], -(-n // 3))[:n]
    P = {q.name: np.clip(q.baseline + rng.uniform(-1, 1, n) * (q.high - q.low) * spread, q.low, q.high)
         for q in paper.PARAMETERS}
    prev = np.where(np.arange(n)[:, None] % 2 == 0, rng.uniform(LOWS, HIGHS, (n, 6)), 0.0)
    P_rows = [dict(zip(P, row)) for row in np.column_stack(list(P.values())).tolist()]
    refs = [tuple(row) for row in prev.tolist()]
    statuses, counts = set(), set()
    for p, ref in zip(P_rows, refs):
        got = _assert_same(p, ref)
        statuses.add(got["status"])
        counts.add(got["n_solutions"])
    assert statuses == {0, 1} and {0, 1, 2} <= counts  # singular ones need exact cases (below)


def test_the_scalar_kernel_is_the_ops_kernel_bit_for_bit_on_the_singular_cases():
    cases = singular_cases() + [
        {"yUprightS": 0.0, "zUprightS": 0.0},
        {"xUCAout": 0.0},  # the upper circle is a point
        {"xRodout": 0.0}, {"xRodout": -1.8}, {"xUprightU": -1.2},  # signed lengths
        {"xRodout": 0.2},  # the tie-rod loop cannot close
        {"tzcr": 0.0, "tycr": 0.0, "txcr": 0.0, "xUprightS": 0.0},
    ]
    refs = [(0.0,) * 6, (0.3,) * 6, (-0.5, 1.5, -3.0, 1.0, 3.0, -1.0)]
    statuses = set()
    for case in cases:
        for ref in refs:
            statuses.add(_assert_same(paper.resolve_params(**case), ref)["status"])
    # every parameter at 0 and at its limits, one at a time: the degenerate branches
    for q in paper.PARAMETERS:
        for value in (0.0, q.low, q.high, -q.baseline):
            for ref in refs[:2]:
                statuses.add(_assert_same(paper.resolve_params(**{q.name: value}), ref)["status"])
    assert statuses == {0, 1, 2}


def test_solve_paper_runs_the_scalar_kernel_for_one_parameter_set():
    p = paper.resolve_params(beta=-0.3, xRodout=1.7)
    r = dws_nb.solve_paper(p, previous=np.full(6, 0.1))
    want = scalar.solve(p, (0.1,) * 6)
    assert r.status_code == want["status"] and r._chosen == want["chosen"] and r.residual == want["residual"]
    assert [a.unknowns for a in r.solutions] == [dict(zip(paper.UNKNOWNS, v)) for _, v, _, _ in want["found"]]
    assert all(np.array_equal(r.points[n], want["points"][n]) for n in paper.POINTS)


def test_every_listed_solution_has_the_points_of_the_ops_forward_kinematics():
    r = dws_nb.solve_paper(beta=-0.85)
    assert r.n_solutions == 2
    for a in r.solutions:
        pts = kernel._forward(_ops.SCALAR, r.params, a.unknowns)
        assert a.residual == kernel._residual(_ops.SCALAR, pts)
        assert all(np.array_equal(a.points[n], pts[n]) for n in paper.POINTS)


def test_results_made_without_init_are_the_dataclasses_init_makes():
    import dataclasses
    from dws_nb.paper.result import Assembly, PaperSolution, _made

    r = dws_nb.solve_paper(beta=-0.85)  # two solutions: the chosen one and another
    for a in r.solutions:
        fields = {f.name: getattr(a, f.name) for f in dataclasses.fields(Assembly)}
        assert vars(a) == vars(Assembly(**fields)) and type(a) is Assembly
    fields = {f.name: getattr(r, f.name) for f in dataclasses.fields(PaperSolution)}
    made, init = _made(PaperSolution, **fields), PaperSolution(**fields)
    assert vars(made) == vars(init) and type(made) is PaperSolution
    with np.testing.assert_raises(dataclasses.FrozenInstanceError):
        made.rule = "other"


def test_the_points_read_from_the_flat_tuple_are_the_kernels_points_read_only():
    for beta in (-0.85, -0.4, 0.9):  # two solutions, one, none (NaN points)
        r = dws_nb.solve_paper(beta=beta)
        want = kernel._solve(_ops.SCALAR, r.params, (0.0,) * 6)["points"]
        assert list(r.points) == list(paper.POINTS)
        for n in paper.POINTS:
            got = r.points[n]
            assert got.shape == (3,) and got.dtype == np.float64 and not got.flags.writeable
            assert _same(tuple(got.tolist()), want[n])
        for a in r.solutions:  # the other solutions' points, packed the same way
            pts = kernel._forward(_ops.SCALAR, r.params, a.unknowns)
            assert all(_same(tuple(a.points[n].tolist()), pts[n]) and not a.points[n].flags.writeable
                       for n in paper.POINTS)


def test_the_fast_check_of_a_previous_dict_takes_what_the_full_check_takes():
    from dws_nb.paper.solve import _plain_angles, _preference

    rng = np.random.default_rng(5)
    specials = [0.0, -0.0, math.nan, 1e-101, -1e-101, 1e-100, 1e6, -1e6, 1e6 + 1, -math.inf, math.inf, 3, True,
                np.float64(0.2), None, "0.1"]
    for _ in range(3000):
        values = [float(v) for v in rng.uniform(-4, 4, 6)]
        for j in np.flatnonzero(rng.random(6) < 0.3):
            values[j] = specials[rng.integers(len(specials))]
        previous = dict(zip(paper.UNKNOWNS, values))
        if rng.random() < 0.05:
            del previous[paper.UNKNOWNS[rng.integers(6)]]
        got = _plain_angles(previous)
        if got is None:  # the long way: every value of a dict of plain floats the door takes is fast
            assert not all(type(previous.get(n)) is float and (abs(previous[n]) <= 1e6 or previous[n] != previous[n])
                           and not 0 < abs(previous[n]) < 1e-100 for n in paper.UNKNOWNS)
            continue
        want = tuple(_preference(previous[n], (), n) for n in paper.UNKNOWNS)
        assert _same(got, want)
