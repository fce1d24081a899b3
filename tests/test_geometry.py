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
