"""Dual numbers: each operation's tangent against the calculus, mixing with floats and arrays."""

import math

import numpy as np
import pytest

from dws_nb._dual import DUAL, Dual, seed, tangent, value


def _d(v, dv):
    return Dual(np.asarray(v, dtype=float), np.asarray(dv, dtype=float))


def test_arithmetic_and_functions_follow_the_chain_rule():
    x, y = seed([0.7, -1.3], 2, 0, 0)
    cases = [
        (x + 2.0 * y, [1.0, 2.0]), (3.0 - x * y, [1.3, -0.7]), (x / y, [1 / -1.3, -0.7 / 1.3 ** 2]),
        (2.0 / x, [-2.0 / 0.49, 0.0]), (-abs(y), [0.0, 1.0]), (DUAL.sqrt(x), [0.5 / math.sqrt(0.7), 0.0]),
        (DUAL.sin(x), [math.cos(0.7), 0.0]), (DUAL.cos(y), [0.0, -math.sin(-1.3)]),
        (DUAL.atan2(y, x), [1.3 / (0.49 + 1.69), 0.7 / (0.49 + 1.69)]),
        (DUAL.hypot(x, y), [0.7 / math.hypot(0.7, 1.3), -1.3 / math.hypot(0.7, 1.3)]),
        (DUAL.maximum(x, y), [1.0, 0.0]), (DUAL.minimum(x, y), [0.0, 1.0]),
        (DUAL.div(1.0, x, 0.0), [-1 / 0.49, 0.0]), (DUAL.where(False, x, y), [0.0, 1.0]),
    ]
    for r, want in cases:
        np.testing.assert_allclose(r.d, want, rtol=1e-14, atol=1e-15)
    assert value(DUAL.cos(y)) == math.cos(-1.3) and tangent(3.0) == 0.0


def test_arrays_broadcast_over_poses_and_numpy_scalars_defer():
    t = _d([0.1, 0.2, 0.3], np.eye(3)[:, :])  # three directions over three poses
    c = Dual(2.0, np.array([[1.0], [0.0], [0.0]]))  # a pose-independent quantity
    r = np.float64(3.0) * (t * c) + np.array([1.0, 1.0, 1.0])
    assert isinstance(r, Dual) and r.d.shape == (3, 3)
    np.testing.assert_allclose(r.d, 3.0 * (np.eye(3) * 2.0 + np.array([[0.1, 0.2, 0.3], [0, 0, 0], [0, 0, 0]])))
    z = DUAL.div(t, _d([0.0, 1.0, 2.0], np.zeros((3, 3))), math.nan)
    assert np.isnan(z.v[0]) and z.v[2] == pytest.approx(0.15) and z.d[0, 0] == 0.0  # a constant default
    assert (t <= 0.2).tolist() == [True, True, False] and (t > c).tolist() == [False] * 3


def test_float_of_a_dual_is_refused():
    with pytest.raises(TypeError, match="drop its derivatives"):
        float(Dual(1.0, np.ones(2)))
