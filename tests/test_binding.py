"""Roles from the names real students use (../shared/ANCHORS.md), by general rules."""

from __future__ import annotations

import pytest

from harness.program.binding import Frame, assign_roles, role_value
from harness.program.introspect import Input
from harness.program.naming import tokens


def u(name, t="mat4", kind="uniform", **kw):
    return Input(name, kind, t, **kw)


def a(name, t="vec3", location=-1):
    return Input(name, "attribute", t, location)


@pytest.mark.parametrize(
    "name",
    [
        "position",
        "aPos",
        "vertex",
        "in_position",
        "in_Vertex",
        "vPosition",
        "vertexPosition_modelspace",
        "a_Position",
        "VertexPosition",
    ],
)
def test_position_attribute_names(name):
    b = assign_roles([a(name), a("somethingElse", location=3)])
    assert b.roles[name].role == "position"


@pytest.mark.parametrize(
    "name",
    ["normal", "aNormal", "in_normal", "in_normals", "vNormal", "vertexNormal_modelspace", "a_Normal", "normalIn"],
)
def test_normal_attribute_names(name):
    b = assign_roles([a("aPos", location=0), a(name, location=2)])
    assert b.roles[name].role == "normal"


def test_unnamed_attributes_fall_back_to_locations():
    b = assign_roles([a("q", location=0), a("r", location=1), a("t", "vec2", location=2)])
    assert (b.roles["q"].role, b.roles["r"].role, b.roles["t"].role) == ("position", "normal", "zero")
    assert not b.problems


def test_no_position_attribute_says_what_was_found():
    b = assign_roles([a("q", "vec2", location=1), a("r", "vec2", location=2)])
    assert b.problems and "q (vec2)" in b.problems[0] and "r (vec2)" in b.problems[0]


@pytest.mark.parametrize(
    "name, role",
    [
        ("model", "model"),
        ("M", "model"),
        ("u_model", "model"),
        ("gWorld", "model"),
        ("vertex_model_to_world", "model"),
        ("view", "view"),
        ("V", "view"),
        ("camera.V", "view"),
        ("projection", "projection"),
        ("P", "projection"),
        ("camera.P", "projection"),
        ("uProjectionMatrix", "projection"),
        ("ModelView", "modelview"),
        ("modelViewMatrix", "modelview"),
        ("MV", "modelview"),
        ("u_view_projection", "viewprojection"),
        ("vertex_world_to_clip", "viewprojection"),
        ("MVP", "mvp"),
        ("PVM", "mvp"),
        ("object.PVM", "mvp"),
        ("worldViewProj", "mvp"),
        ("inverseView", "inverse_view"),
    ],
)
def test_matrix_names(name, role):
    assert assign_roles([a("aPos"), u(name)]).roles[name].role == role


@pytest.mark.parametrize(
    "name, t, interp",
    [
        ("normalMatrix", "mat3", ("world", "view")),
        ("NormalMatrix", "mat4", ("world", "view")),
        ("normal_model_to_world", "mat3", ("world",)),
        ("u_ModelInvTr", "mat4", ("world",)),
        ("modelInverseTranspose", "mat3", ("world",)),
    ],
)
def test_normal_matrix_names_and_ambiguity(name, t, interp):
    r = assign_roles([a("aPos"), u("MVP"), u(name, t)]).roles[name]
    assert r.role == "normal_matrix" and r.interpretations == interp


@pytest.mark.parametrize(
    "name, t, role",
    [
        ("lightPos", "vec3", "light_position"),
        ("light_position", "vec3", "light_position"),
        ("LightPosition", "vec4", "light_position"),
        ("light.position", "vec3", "light_position"),
        ("viewPos", "vec3", "camera_position"),
        ("u_cam_pos", "vec3", "camera_position"),
        ("camera_position", "vec3", "camera_position"),
        ("color", "vec3", "diffuse_colour"),
        ("objectColor", "vec3", "diffuse_colour"),
        ("albedo", "vec3", "diffuse_colour"),
        ("u_color", "vec4", "diffuse_colour"),
        ("Kd", "vec3", "diffuse_colour"),
        ("lightColor", "vec3", "light_colour"),
        ("LightRGB", "vec3", "light_colour"),
        ("E_L", "vec3", "light_colour"),
        ("f_r", "vec3", "brdf"),
        ("PI", "float", "pi"),
        ("iTime", "float", "zero"),
        ("u_resolution", "vec2", "viewport"),
    ],
)
def test_vector_names(name, t, role):
    assert assign_roles([a("aPos"), u("MVP"), u(name, t)]).roles[name].role == role


def test_unrecognised_matrices_are_a_binding_problem_with_advice():
    b = assign_roles([a("aPos"), u("a"), u("b"), u("c")])
    assert b.problems and "a (mat4), b (mat4), c (mat4)" in b.problems[0] and "bindings file" in b.problems[0]


def test_a_lone_unknown_matrix_is_calibrated():
    r = assign_roles([a("aPos"), u("transform")]).roles["transform"]
    assert r.role == "matrix" and "mvp" in r.interpretations


def test_bindings_override_names():
    b = assign_roles([a("aPos"), u("a"), u("b"), u("c")], {"a": "model", "b": "view", "c": "projection"})
    assert not b.problems and b.roles["c"].role == "projection"


def test_tokens_split_camel_case_compounds_and_prefixes():
    assert tokens("u_ModelInvTr") == ["model", "inv", "tr"]
    assert tokens("modelviewprojection") == ["model", "view", "projection"]
    assert tokens("aPos") == ["pos"]


def test_values_follow_the_interpretation():
    import numpy as np

    from harness.scene import transforms as tf

    M = tf.translate(1, 0, 0) @ tf.scale(2, 1, 1)
    V = tf.look_at([0, 0, 5], [0, 0, 0], [0, 1, 0])
    f = Frame(M, V, tf.perspective(45, 1, 1, 10), np.array([0, 0, 5.0]), np.zeros(3), 64, 64, 1, 10)
    np.testing.assert_allclose(role_value("normal_matrix", "world", f)[:3, :3], np.diag([0.5, 1, 1]))
    np.testing.assert_allclose(role_value("light_position", "view", f)[:3], 0)
    np.testing.assert_allclose(role_value("light_position", "world", f)[:3], [0, 0, 5])
    np.testing.assert_allclose(role_value("mvp", "", f), f.P @ V @ M)


@pytest.mark.parametrize(
    "name, t, role",
    [
        ("light.diffuse", "vec3", "light_colour"),
        ("material.diffuse", "vec3", "diffuse_colour"),
        ("light.ambient", "vec3", "zero"),
        ("material.specular", "vec3", "zero"),
        ("shininess", "float", "zero"),
        ("uNMatrix", "mat3", "normal_matrix"),
        ("uMVMatrix", "mat4", "modelview"),
        ("uPMatrix", "mat4", "projection"),
        ("modelViewProjectionMatrix", "mat4", "mvp"),
        ("lightPosition_worldspace", "vec3", "light_position"),
    ],
)
def test_more_course_and_tutorial_names(name, t, role):
    assert assign_roles([a("aVertexPosition"), u("MVP"), u(name, t)]).roles[name].role == role


def test_camera_named_matrix_is_calibrated_between_view_and_view_projection():
    r = assign_roles([a("vert"), u("model"), u("camera")]).roles["camera"]
    assert r.role == "matrix" and set(r.interpretations) == {"view", "viewprojection"}


def test_inflected_words_count_as_their_stem():
    assert tokens("uPointLightingLocation") == ["point", "light", "location"]
    assert tokens("modelMatrices") == ["model", "matrix"]
    b = assign_roles(
        [a("aVertexPosition"), u("uMVMatrix"), u("uPointLightingLocation", "vec3"), u("uPointLightingColor", "vec3")]
    )
    assert b.roles["uPointLightingLocation"].role == "light_position"
    assert b.roles["uPointLightingColor"].role == "light_colour"
