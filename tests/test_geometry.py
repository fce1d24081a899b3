import numpy as np
import pytest

from dws_nb import geometry as g


def _angles(shape, seed=7):
    return np.random.default_rng(seed).uniform(-np.pi, np.pi, size=shape)


@pytest.mark.parametrize("rot", [g.rotX, g.rotY, g.rotZ])
def test_axis_rotations_are_proper_orthonormal(rot):
    R = rot(_angles((50,)))
    assert np.allclose(R @ np.swapaxes(R, -1, -2), np.eye(3), atol=1e-14)
    assert np.allclose(np.linalg.det(R), 1.0, atol=1e-14)


def test_axis_rotations_match_the_paper_printout():
    a = 0.3
    c, s = np.cos(a), np.sin(a)
    assert np.allclose(g.rotX(a), [[1, 0, 0], [0, c, -s], [0, s, c]])
    assert np.allclose(g.rotY(a), [[c, 0, s], [0, 1, 0], [-s, 0, c]])
    assert np.allclose(g.rotZ(a), [[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_composites_are_the_papers_products():
    a, b, c = _angles((3,))
    assert np.allclose(g.rot3D(a, b, c), g.rotZ(c) @ g.rotY(b) @ g.rotX(a))
    assert np.allclose(g.rot3DZXY(a, b, c), g.rotZ(c) @ g.rotX(a) @ g.rotY(b))
    assert not np.allclose(g.rot3D(a, b, c), g.rot3DZXY(a, b, c))


def test_batch_matches_loop():
    angles = _angles((4, 5, 3))
    loop = np.array([[g.rot3D(*a) for a in row] for row in angles])
    assert np.allclose(g.rot3D(*np.moveaxis(angles, -1, 0)), loop, atol=1e-15)


def test_transform_then_inverse_is_identity():
    angles = _angles((20, 3), seed=1)
    t = np.random.default_rng(2).normal(size=(20, 3))
    A = g.homogeneous(g.rot3DZXY(*angles.T), t)
    assert np.allclose(A @ g.invert_transform(A), np.eye(4), atol=1e-14)
    p = np.random.default_rng(3).normal(size=(20, 3))
    back = g.transform_points(g.invert_transform(A), g.transform_points(A, p))
    assert np.allclose(back, p, atol=1e-14)


def test_transform_points_equals_homogeneous_product():
    A = g.homogeneous(g.rot3D(0.1, 0.2, 0.3), [1.0, 2.0, 3.0])
    p = np.array([0.5, -1.0, 2.0])
    assert np.allclose(g.transform_points(A, p), (A @ np.append(p, 1.0))[:3])


def test_bad_shapes_are_rejected_with_the_shape():
    with pytest.raises(ValueError, match=r"points_in_A must have shape \(\.\.\., 3\), got \(2,\)"):
        g.transform_points(np.eye(4), [1.0, 2.0])
    with pytest.raises(ValueError, match=r"A2B must have shape \(\.\.\., 4, 4\), got \(3, 3\)"):
        g.transform_points(np.eye(3), [1.0, 2.0, 3.0])
    with pytest.raises(ValueError, match="rot must have shape"):
        g.homogeneous(np.eye(2), [0.0, 0.0, 0.0])


def test_unit_keeps_zero_vectors_zero():
    assert np.array_equal(g.unit([[0.0, 0.0, 0.0], [3.0, 0.0, 4.0]]), [[0, 0, 0], [0.6, 0, 0.8]])


# ----------------------------------------------------------------------------- the number door


@pytest.mark.parametrize("value", [0, 1, -3, 2.5, np.float32(1.5), np.int8(-4), np.uint64(7), [1, 2.0], np.arange(4),
                                   np.zeros((2, 3), np.float16), -1e6, 1e6, 0.0, -0.0, g.MIN_MAGNITUDE, -1e-100])
def test_the_door_accepts_real_numbers(value):
    a = g.as_finite(value, "x")
    assert a.dtype == np.float64 and a.shape == np.shape(value)
    assert np.array_equal(a, np.asarray(value, dtype=np.float64))


def test_the_door_does_not_copy_a_float_array():
    a = np.linspace(0, 1, 5)
    assert g.as_finite(a, "x") is a


@pytest.mark.parametrize("value, words", [
    (True, "x must be a number, got a boolean True"),
    (np.bool_(False), "got a boolean"),
    (np.array([True, False]), "got a boolean array"),
    ("1", "got a string '1'"),
    (b"1", "got a string b'1'"),
    (bytearray(b"1"), "got a string"),
    (np.str_("2"), "got a string"),
    (1 + 0j, "got a complex number"),
    (np.array([1 + 0j]), "got an array of complex128"),
    (np.datetime64("2020"), "got an array of datetime64"),
    (np.timedelta64(1, "s"), "got an array of timedelta64"),
    (None, "got None"),
    ({}, "got {}"),
    (object(), "must be a number or an array of numbers, got <object object"),
    ([[1], [1, 2]], "must be a number or an array of numbers, got [[1], [1, 2]]"),
    ([1, "2"], "got an array of <U21"),
    ([1, None], "got None"),
    (np.nan, "x must be finite, got nan"),
    ([0.0, -np.inf], "x must be finite"),
    (1e6 * (1 + 1e-15), "x must be within +/-1e+06"),
    (10**400, "got an integer too large for a float"),
    ([1, 10**400], "got an integer too large for a float"),
    (np.array([np.iinfo(np.int64).min]), "x must be within +/-1e+06 (dws_nb.geometry.MAX_MAGNITUDE"),
    (5e-324, "x must be 0 or at least 1e-100 in magnitude (dws_nb.geometry.MIN_MAGNITUDE"),
    (np.array([1.0, -9.9e-101]), "x must be 0 or at least 1e-100 in magnitude"),
    (2.2250738585072014e-308, "x must be 0 or at least 1e-100"),
    (np.zeros((1,) * 17), "x has 17 dimensions; at most 16 are accepted"),
])
def test_the_door_refuses_what_is_not_a_real_number_naming_it(value, words):
    with pytest.raises(ValueError) as exc:
        g.as_finite(value, "x")
    assert words in str(exc.value)


def test_the_door_options():
    assert np.isnan(g.as_finite([np.nan, 1.0], "p", allow_nan=True)[0])
    with pytest.raises(ValueError, match="p must be finite"):
        g.as_finite([np.nan, np.inf], "p", allow_nan=True)
    with pytest.raises(ValueError, match=r"y must be within \+/-10 \(because\), got 11"):
        g.as_finite(11, "y", limit=10, reason="because")


def test_a_huge_array_is_refused_by_its_shape(monkeypatch):
    monkeypatch.setattr(g, "MAX_ELEMENTS", 10)
    with pytest.raises(ValueError, match=r"x has shape \(11,\), 11 elements; at most 10 are accepted"):
        g.as_finite(np.zeros(11), "x")


def test_broadcast_shape_checks_before_allocating():
    assert g.broadcast_shape({"a": (3, 1), "b": (4,)}) == (3, 4)
    assert g.broadcast_shape({"a": (), "b": ()}) == ()
    with pytest.raises(ValueError, match=r"a \(3,\) and b \(2,\) do not broadcast"):
        g.broadcast_shape({"a": (3,), "b": (2,)})
    with pytest.raises(ValueError, match=r"a \(3,\), b \(2,\) and c \(\) do not broadcast"):
        g.broadcast_shape({"a": (3,), "b": (2,), "c": ()})
    with pytest.raises(ValueError, match=r"the broadcast of a \(100000, 1\) and b \(1, 100000\) has shape"):
        g.broadcast_shape({"a": (10**5, 1), "b": (1, 10**5)})
    with pytest.raises(ValueError, match="has 17 dimensions"):
        g.broadcast_shape({"a": (1,) * 17})


def test_short_repr_survives_a_hostile_repr():
    class Bad:
        def __repr__(self):
            raise RuntimeError("no")
    assert g.short_repr(Bad()) == "<Bad>"
    assert len(g.short_repr("x" * 1000)) == 80
