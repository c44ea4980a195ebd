"""Eqs. (3)-(6) read back from a student's P and V (harness/judge/host/matrices.py), and the C++
lines the messages name (source.py): matrices made by harness.scene.transforms, stored as
float32 as the framework's math library holds them."""

from __future__ import annotations

import math

import numpy as np
import pytest
from host_recordings import p_matrix, source, v_swapped, v_unnormalized

from harness.judge.host import matrices as mx
from harness.judge.host.limits import load_limits
from harness.judge.host.source import Sources
from harness.scene import transforms as tf

LIM = load_limits()
EYE, TARGET, UP = (0.5, 1.5, 4.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)


def f32(m):
    return np.asarray(m, np.float32).astype(np.float64)


@pytest.mark.parametrize("fov,w,h,near,far", [(60, 800, 600, 0.1, 100), (45, 640, 480, 1, 10), (90, 600, 800, 0.5, 20)])
def test_projection_recovered_and_rebuilt_by_eq_4(fov, w, h, near, far):
    P = f32(tf.perspective(fov, w / h, near, far))
    pr = mx.recover_projection(P)
    assert math.degrees(pr.fov) == pytest.approx(fov, rel=1e-5)
    assert pr.aspect == pytest.approx(w / h, rel=1e-5)
    assert pr.near == pytest.approx(near, rel=1e-3) and pr.far == pytest.approx(far, rel=1e-3)
    assert pr.signs == () and pr.shape_error <= LIM.matrix_zero
    assert mx.relative_difference(P, mx.rebuild_projection(pr, w / h)) <= LIM.projection_rebuild
    assert mx.degrees_as_radians(P[1, 1], LIM.degrees_match) is None or mx.nice_degrees(pr.fov, LIM.fov_whole_degree)


@pytest.mark.parametrize("deg", [45, 60, 70, 90])
def test_degrees_passed_as_radians_are_told_apart(deg):
    P = f32(p_matrix(math.tan(deg / 2), 4 / 3, 0.1, 100))
    pr = mx.recover_projection(P)
    assert mx.degrees_as_radians(P[1, 1], LIM.degrees_match) == deg
    assert not mx.nice_degrees(pr.fov, LIM.fov_whole_degree)  # 45 taken as radians: 58.3 deg


def test_integer_division_of_the_aspect():
    assert mx.integer_aspect(1.0, 800, 600, LIM.aspect)
    assert mx.integer_aspect(1.0, 1920, 1080, LIM.aspect)
    assert not mx.integer_aspect(800 / 600, 800, 600, LIM.aspect)
    assert not mx.integer_aspect(1.0, 600, 600, LIM.aspect)  # a whole aspect is right, not a mistake


def test_a_wrong_sign_is_named_by_its_entry():
    P = f32(tf.perspective(60, 4 / 3, 0.1, 100))
    P[3, 2] = 1.0
    assert mx.recover_projection(P).signs == ("P[3][2] = -1",)


def test_orientation_tells_a_missing_transpose():
    P = f32(tf.perspective(60, 4 / 3, 0.1, 100))
    V = f32(tf.look_at(EYE, TARGET, UP))
    assert mx.orientation(P, "projection", LIM.matrix_zero) == "right"
    assert mx.orientation(P.T, "projection", LIM.matrix_zero) == "transposed"
    assert mx.orientation(V, "affine", LIM.matrix_zero) == "right"
    assert mx.orientation(V.T, "affine", LIM.matrix_zero) == "transposed"
    # a rotation about the origin is its own inverse's transpose: nothing to tell
    assert mx.orientation(f32(tf.rotate_y(0.3)), "affine", LIM.matrix_zero) == "unknown"
    assert mx.orientation(P @ V, "projective", LIM.matrix_zero) == "right"
    assert mx.orientation((P @ V).T, "projective", LIM.matrix_zero) == "transposed"


def test_glsl_matrix_reads_column_major():
    M = tf.translate(1, 2, 3)
    assert np.array_equal(mx.glsl_matrix(tuple(M.T.ravel())), M)
    assert np.array_equal(mx.uploaded_matrix(tuple(M.ravel()), True), M)
    assert np.array_equal(mx.uploaded_matrix(tuple(M.ravel()), False), M.T)


def test_view_recovered_with_its_camera():
    view = mx.recover_view(f32(tf.look_at(EYE, TARGET, UP)))
    assert np.allclose(view.camera, EYE, atol=1e-5)
    assert view.orthogonality <= LIM.orthonormal and np.allclose(view.row_norms, 1, atol=LIM.orthonormal)
    assert view.det == pytest.approx(1, abs=1e-5) and view.v[1] > 0
    rebuilt = mx.rebuild_view(view, np.asarray(TARGET), mx.upright_axis(view.w))
    assert mx.relative_difference(view.matrix, rebuilt) <= 1e-5


def test_swapped_cross_product_shows_upside_down_and_unnormalized_w_long():
    swapped = mx.recover_view(f32(v_swapped(EYE, TARGET, UP)))
    assert swapped.det > 0 and float(swapped.v @ mx.upright_axis(swapped.w)) < 0
    long = mx.recover_view(f32(v_unnormalized(EYE, TARGET, UP)))
    dist = np.linalg.norm(np.subtract(EYE, TARGET))
    assert long.row_norms[0] == pytest.approx(1, abs=1e-6) and long.row_norms[2] == pytest.approx(dist, rel=1e-5)
    assert long.orthogonality <= LIM.orthonormal
    assert np.allclose(long.camera, EYE, atol=1e-4)


def test_split_of_view_projection_and_mvp():
    P = tf.perspective(50, 16 / 9, 0.5, 50)
    V = tf.look_at(EYE, TARGET, UP)
    s = mx.split_projection(f32(P @ V))
    assert s.residual <= 1e-5 and mx.relative_difference(s.projection, P) <= 1e-5
    assert mx.relative_difference(s.view, V) <= 1e-5
    cam = mx.read_camera({"mvp": f32(P @ V @ tf.rotate_y(0.4)), "model": f32(tf.rotate_y(0.4))})
    assert mx.relative_difference(cam.projection, P) <= 1e-4 and mx.relative_difference(cam.view, V) <= 1e-4


def test_sources_name_the_lines():
    src = Sources(source(aspect_expr="float(viewport_width / viewport_height)", transpose="GL_FALSE", swap="//"))
    assert str(src.aspect()) == "Renderer.cpp:18 `float(viewport_width / viewport_height)`"
    assert src.fov().line == 19 and src.cross().line == 26 and src.depth_test().line == 12
    assert src.uniform_matrix(("proj",), transpose=False).line == 33
    assert src.uniform_matrix(("model",), transpose=False).line == 35
    assert src.swap() is None
    assert src.uniform_location("model").line == 11
    cast = Sources({"main.cpp": "void f(int w, int h) {\n  float a = static_cast<float>(w / h);\n}\n"})
    assert str(cast.aspect()) == "main.cpp:2 `static_cast<float>(w / h)`"
