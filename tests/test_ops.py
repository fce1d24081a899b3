"""The numeric namespaces of dws_nb._ops: the array functions against their plain definitions."""

import math

import numpy as np

from dws_nb import _ops


def test_cos_sin_of_arrays_is_within_an_ulp_of_numpys_cos_and_sin():
    rng = np.random.default_rng(11)
    special = [0.0, -0.0, math.pi, -math.pi, math.pi / 2, -math.pi / 2, 2 * math.pi, 1e-300, 5e-324, 1e6, -1e6,
               3 * math.pi, 1e6 * math.pi]
    for spread in (math.pi, 10.0, 1e3, 1e6):
        x = np.concatenate([rng.uniform(-spread, spread, 100_000), special])
        c, s = _ops.ARRAY.cos_sin(x)
        assert np.max(np.abs(c - np.cos(x))) <= 2.3e-16 and np.max(np.abs(s - np.sin(x))) <= 2.3e-16
        assert np.max(np.abs(c * c + s * s - 1.0)) <= 5e-16
    c, s = _ops.ARRAY.cos_sin(np.array([0.0, -0.0]))
    assert c.tolist() == [1.0, 1.0] and s.tolist() == [0.0, 0.0]
    assert np.isnan(_ops.ARRAY.cos_sin(np.array([np.nan]))).all()


def test_cos_sin_of_one_value_is_maths():
    for x in (0.3, -2.0, 1e6):
        assert _ops.SCALAR.cos_sin(x) == (math.cos(x), math.sin(x)) == _ops.ARRAY.cos_sin(x)


def test_update_keeps_the_least_valid_cost_and_counts_as_a_loop_does():
    rng = np.random.default_rng(5)
    n = 1000
    state, count = (math.inf, 0, math.nan, False), 0
    want_state = [np.full(n, math.inf), np.zeros(n, np.int64), np.full(n, math.nan), np.zeros(n, bool)]
    want_count = np.zeros(n, np.int64)
    for k in range(1, 9):
        fraction = (0.0, 1.0, 0.3)[k % 3]
        valid = rng.uniform(size=n) < fraction
        cost, value, flag = rng.uniform(size=n), rng.uniform(size=n), rng.uniform(size=n) < 0.5
        sub = _ops.ARRAY.subset(rng.uniform(size=n) < 0.3) if k > 4 else None
        if sub is None:
            state, count = _ops.ARRAY.update(state, count, valid, (cost, k, value, flag), None)
            at = np.arange(n)
        else:
            at = sub[0]
            state, count = _ops.ARRAY.update(state, count, valid[at], (cost[at], k, value[at], flag[at]), sub)
        for j in at:  # the plain loop, element by element
            if valid[j]:
                want_count[j] += 1
                if cost[j] < want_state[0][j]:
                    for column, v in zip(want_state, (cost[j], k, value[j], flag[j])):
                        column[j] = v
    for got, want in zip(state, want_state):
        np.testing.assert_array_equal(got, want)
    np.testing.assert_array_equal(count, want_count)
    assert state[1].dtype == np.int64 and state[3].dtype == np.bool_


def test_update_of_values_shared_by_every_element_stays_scalar():
    state, count = _ops.ARRAY.update((math.inf, 0), 0, True, (2.0, 3), None)
    assert state == (2.0, 3) and count == 1
    state, count = _ops.ARRAY.update(state, count, True, (5.0, 4), None)
    assert state == (2.0, 3) and count == 2


def test_div_is_the_plain_where_definition_bit_for_bit_with_or_without_zero_divisors():
    rng = np.random.default_rng(7)
    a = rng.normal(size=200)
    for b in (rng.normal(size=200), np.where(rng.uniform(size=200) < 0.1, 0.0, rng.normal(size=200)),
              np.array([0.0, -0.0, np.nan, np.inf, 1e-310, -2.0])):
        for num in (a[:b.size], 1.0, a[:1]):
            for default in (0.0, 0.5, math.nan):
                with np.errstate(invalid="ignore", over="ignore"):
                    got = _ops.ARRAY.div(num, b, default)
                    want = np.where(b == 0.0, default, num / np.where(b == 0.0, 1.0, b))
                assert got.shape == want.shape and got.dtype == want.dtype
                assert np.array_equal(got.view(np.int64), want.view(np.int64))  # the same bits, NaNs and zeros' signs too
    assert _ops.ARRAY.div(1.0, 0.0, 0.5) == 0.5 and _ops.ARRAY.div(1.0, 4.0, 0.5) == 0.25  # parameters shared by all


def test_any_of_arrays_and_of_values_shared_by_every_element():
    for x, want in ((np.array([False, True]), True), (np.zeros((2, 3), bool), False), (np.bool_(True), True),
                    (True, True), (False, False), (0.0, False), (2.5, True)):
        got = _ops.ARRAY.any(x)
        assert got is want
