"""Roles from the names real students use (../shared/ANCHORS.md), by general rules."""

from __future__ import annotations

import itertools

import pytest

from harness.errors import UsageError
from harness.program.binding import BindingsError, Frame, assign_roles, load_bindings_file, role_value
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


def test_three_unrecognised_matrices_are_calibrated_together():
    """matA/matB/matC: not the student's failure; the six orders of model, view and projection
    (and MVP with model and view) are what calibration tries."""
    b = assign_roles([a("aPos"), u("matA"), u("matB"), u("matC")])
    assert not b.problems and not b.needs_bindings
    (group,) = b.joint
    assert group.names == ("matA", "matB", "matC")
    assert set(itertools.permutations(("model", "view", "projection"))) <= set(group.options)
    assert group.options[0] == ("model", "view", "projection") and len(group.options) == 12
    assert {b.roles[n].role for n in group.names} == {"matrix"}
    assert set(b.ambiguous()) == {"matA", "matB", "matC"}


def test_unrecognised_matrices_beside_named_ones_complete_the_set():
    b = assign_roles([a("aPos"), u("projection"), u("x"), u("y")])
    assert b.joint[0].options == (("model", "view"), ("view", "model"))
    two = assign_roles([a("aPos"), u("x"), u("y")])  # P*V*M in two: modelview and projection, ...
    assert ("modelview", "projection") in two.joint[0].options and ("mvp", "model") in two.joint[0].options


def test_too_many_unrecognised_matrices_need_a_bindings_file_not_a_failure():
    b = assign_roles([a("aPos"), u("a"), u("b"), u("c"), u("d")])
    assert not b.problems and not b.joint  # not the student's failure: nothing to calibrate
    (msg,) = b.needs_bindings
    assert "a (mat4), b (mat4), c (mat4), d (mat4)" in msg and "needs a bindings file" in msg


@pytest.mark.parametrize(
    "name, role",
    [
        ("uModell", "model"),
        ("modellMatrix", "model"),
        ("u_welt", "model"),
        ("ansicht", "view"),
        ("uAnsichtsMatrix", "view"),
        ("projektion", "projection"),
        ("uProjektionsmatrix", "projection"),
        ("modellAnsicht", "modelview"),
        ("modellansichtprojektion", "mvp"),
        ("matrizModelo", "model"),
        ("u_vista", "view"),
        ("proyeccion", "projection"),
        ("modeloVistaProyeccion", "mvp"),
    ],
)
def test_german_and_spanish_matrix_names(name, role):
    assert assign_roles([a("aPos"), u(name)]).roles[name].role == role


def test_german_light_and_colour_names():
    b = assign_roles(
        [a("position"), u("uModell"), u("lichtPosition", "vec3"), u("lichtFarbe", "vec3"), u("diffusFarbe", "vec3")]
    )
    assert b.roles["lichtPosition"].role == "light_position"
    assert b.roles["lichtFarbe"].role == "light_colour" and b.roles["diffusFarbe"].role == "diffuse_colour"


def test_compound_splitting_backs_off_and_stays_linear():
    import time

    assert tokens("modellansichtprojektion") == ["modell", "ansicht", "projektion"]
    assert tokens("modelviewprojection") == ["model", "view", "projection"]
    t = time.perf_counter()
    tokens("to" * 20000)
    assert time.perf_counter() - t < 2


# ------------------------------------------------------------------ bindings files
INPUTS = [
    a("position", location=0),
    a("normal", location=1),
    u("model"),
    u("view"),
    u("projection"),
    u("lightPosition", "vec3"),
]


def test_a_bindings_file_naming_an_input_the_program_lacks_is_a_configuration_error():
    with pytest.raises(BindingsError) as e:
        assign_roles(INPUTS, {"noSuchUniform": "model"}, missing="error")
    msg = str(e.value)
    assert isinstance(e.value, UsageError)  # exit 2 in check; "error", not the student's failure, in a batch
    assert "'noSuchUniform', which the program does not have" in msg
    assert "its inputs are position (vec3 attribute), normal (vec3 attribute), model (mat4 uniform)" in msg


def test_a_class_wide_bindings_file_skips_names_a_program_lacks():
    b = assign_roles(INPUTS, {"noSuchUniform": "model", "lightPosition": "light_position:view"})
    assert b.roles["lightPosition"].interpretations == ("view",)
    assert b.notes == ["bindings file: noSuchUniform not in this program, skipped"]


@pytest.mark.parametrize(
    "name, spec, fragment",
    [
        ("model", "light_position", "'light_position' is not a matrix, and model is a mat4"),
        ("lightPosition", "model", "'model' is a matrix (mat4 or mat3), and lightPosition is a vec3"),
        ("lightPosition", "position", "'position' is a vertex attribute"),
        ("position", "model", "an attribute takes one of"),
        ("lightPosition", "pi", "'pi' is a float"),
    ],
)
def test_a_bindings_role_of_the_wrong_shape_is_refused(name, spec, fragment):
    with pytest.raises(BindingsError) as e:
        assign_roles(INPUTS, {name: spec})
    msg = str(e.value)
    assert f"maps {name!r}" in msg and repr(spec) in msg and fragment in msg and "a role of its shape" in msg


def _bindings(tmp_path, data: bytes):
    p = tmp_path / "b.toml"
    p.write_bytes(data)
    return p


@pytest.mark.parametrize(
    "data, fragment",
    [
        (b'[bindings]\nmodel = "\xff\xfe"\n', "not UTF-8 text"),
        (b"[bindings]\nlightPosition = 'light_position:mars'\n", "'mars' is not an interpretation of 'light_position'"),
        (b"[bindings]\nmodel = 'model:world'\n", "the role 'model' takes no interpretation"),
        (b"[bindings]\nmodel = 'teapot'\n", "unknown role 'teapot'"),
        (b"[bindings]\nmodel = 3\n", "the role must be a string"),
        (b"[bindings\n", "not valid TOML"),
        (b"model = 'model'\n", "needs a [bindings] table"),
        (b"[bindings]\nmodel = 'model'\n[extra]\nx = 1\n", "unknown key 'extra'"),
    ],
)
def test_bindings_file_mistakes_are_usage_errors_naming_the_file(tmp_path, data, fragment):
    p = _bindings(tmp_path, data)
    with pytest.raises(UsageError) as e:
        load_bindings_file(p)
    assert str(e.value).startswith(str(p)) and fragment in str(e.value), str(e.value)


def test_a_bindings_file_that_is_a_folder(tmp_path):
    with pytest.raises(UsageError, match="is a folder, not a bindings file"):
        load_bindings_file(tmp_path)


def test_bindings_file_interpretations_and_dotted_names(tmp_path):
    p = _bindings(tmp_path, b"[bindings]\nuLight = 'light_position:view'\ncamera.V = 'view'\nm = 'matrix:mvp'\n")
    assert load_bindings_file(p) == {"uLight": "light_position:view", "camera.V": "view", "m": "matrix:mvp"}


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
