import math

import numpy as np
import pytest

from harness.scene import transforms as tf


def test_seed_example_model_matrix():
    # M = T(1,2,3) R_y(pi/6), computed by hand from sec. 3.1.3
    c, s = math.sqrt(3) / 2, 0.5
    expected = np.array([[c, 0, s, 1], [0, 1, 0, 2], [-s, 0, c, 3], [0, 0, 0, 1]])
    M = tf.translate(1, 2, 3) @ tf.rotate_y(math.pi / 6)
    np.testing.assert_allclose(M, expected, atol=1e-12)
    # the object's local origin lands at (1,2,3); its local x axis turns towards -z
    np.testing.assert_allclose(M @ [0, 0, 0, 1], [1, 2, 3, 1])
    np.testing.assert_allclose(M @ [1, 0, 0, 0], [c, 0, -s, 0], atol=1e-12)


def test_perspective_eq4_by_hand():
    P = tf.perspective(90.0, 2.0, 1.0, 3.0)  # tan(45) = 1
    expected = np.array([[0.5, 0, 0, 0], [0, 1, 0, 0], [0, 0, -2, -3], [0, 0, -1, 0]])
    np.testing.assert_allclose(P, expected, atol=1e-12)
    # near plane maps to NDC z = -1, far plane to +1
    for z, ndc in ((-1.0, -1.0), (-3.0, 1.0)):
        p = P @ [0, 0, z, 1]
        assert p[2] / p[3] == pytest.approx(ndc)


def test_look_at_eq5_6_by_hand():
    np.testing.assert_allclose(tf.look_at([0, 0, 5], [0, 0, 0], [0, 1, 0]), tf.translate(0, 0, -5), atol=1e-12)
    V = tf.look_at([1, 0, 0], [0, 0, 0], [0, 1, 0])
    # u = up x w = (0,0,-1), v = w x u = (0,1,0), w = (1,0,0)
    expected = np.array([[0, 0, -1, 0], [0, 1, 0, 0], [1, 0, 0, -1], [0, 0, 0, 1]])
    np.testing.assert_allclose(V, expected, atol=1e-12)
    # the camera sits at the view-space origin and the target lies on -z
    np.testing.assert_allclose(V @ [1, 0, 0, 1], [0, 0, 0, 1], atol=1e-12)
    np.testing.assert_allclose(V @ [0, 0, 0, 1], [0, 0, -1, 1], atol=1e-12)


def test_rotations_are_right_handed():
    np.testing.assert_allclose(tf.rotate_z(math.pi / 2) @ [1, 0, 0, 0], [0, 1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(tf.rotate_x(math.pi / 2) @ [0, 1, 0, 0], [0, 0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(tf.rotate_y(math.pi / 2) @ [0, 0, 1, 0], [1, 0, 0, 0], atol=1e-12)


def test_normal_matrix_is_inverse_transpose():
    N = tf.normal_matrix(tf.scale(2.0, 1.0, 1.0))
    np.testing.assert_allclose(N, np.diag([0.5, 1, 1]))
    M = tf.rotate_y(0.3) @ tf.scale(1.7, 0.5, 1.0) @ tf.rotate_x(0.4)
    # a tangent t of a surface with normal n stays perpendicular: (N n) . (M t) = 0
    n, t = np.array([0, 0, 1.0]), np.array([1.0, 1.0, 0])
    assert (tf.normal_matrix(M) @ n) @ (M[:3, :3] @ t) == pytest.approx(0, abs=1e-12)
    assert (M[:3, :3] @ n) @ (M[:3, :3] @ t) != pytest.approx(0, abs=1e-3)  # M itself would not


@pytest.mark.parametrize(
    "call",
    [
        lambda: tf.look_at([0, 5, 0], [0, 0, 0], [0, 1, 0]),  # up collinear with view direction
        lambda: tf.look_at([1, 1, 1], [1, 1, 1], [0, 1, 0]),  # eye == target
        lambda: tf.aspect_ratio(0, 240),  # zero-size viewport
        lambda: tf.perspective(45, 1.0, 0.0, 10),  # near <= 0
        lambda: tf.perspective(45, 1.0, 2.0, 2.0),  # far <= near
        lambda: tf.perspective(180, 1.0, 1.0, 2.0),
    ],
)
def test_degenerate_cameras_are_errors(call):
    with pytest.raises(tf.DegenerateCamera):
        call()


def test_aspect_ratio_is_not_integer_division():
    assert tf.aspect_ratio(320, 240) == pytest.approx(4 / 3)


def test_gl_bytes_column_major():
    M = np.arange(16, dtype=float).reshape(4, 4)
    col = np.frombuffer(tf.gl_bytes(M), np.float32)
    assert col[:4].tolist() == [0, 4, 8, 12]  # first column first
    assert np.frombuffer(tf.gl_bytes(M, row_major=True), np.float32)[:4].tolist() == [0, 1, 2, 3]
