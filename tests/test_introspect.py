"""What introspection reads of a uniform block through its own GL queries (program/glcalls.py):
offsets, strides, row_major, array sizes and names, as GL's std140 layout rules fix them."""

from __future__ import annotations

from harness.program.introspect import inputs_of

LONG = "w" * 300  # longer than any fixed name buffer would be

VERTEX = f"""#version 330 core
in vec3 position;
layout(std140) uniform Camera {{
    layout(row_major) mat4 view;
    vec3 eye;
    float weights[3];
    mat4x3 m43;
    float {LONG};
}} cam;
uniform mat4 model;
out vec3 v;
void main() {{
    vec4 p = cam.view * model * vec4(position, 1.0);
    v = cam.eye * (cam.weights[0] + cam.weights[1] + cam.weights[2] + cam.{LONG}) + cam.m43 * p;
    gl_Position = p;
}}
"""
FRAGMENT = """#version 330 core
in vec3 v;
out vec4 colour;
void main() { colour = vec4(v, 1.0); }
"""


def test_block_members_with_their_std140_layout(renderer):
    renderer.make_current()
    prog = renderer.ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)
    try:
        inputs = {i.name: i for i in inputs_of(prog)}
    finally:
        prog.release()
    assert inputs["position"].kind == "attribute" and inputs["model"].kind == "uniform"
    members = {n.removeprefix("Camera."): i for n, i in inputs.items() if i.kind == "block-member"}
    assert set(members) == {"view", "eye", "weights", "m43", LONG}
    assert all(i.block == "Camera" for i in members.values())
    view, eye, weights, m43, long = (members[k] for k in ("view", "eye", "weights", "m43", LONG))
    assert (view.gl_type, view.offset, view.matrix_stride, view.row_major) == ("mat4", 0, 16, True)
    assert (eye.gl_type, eye.offset, eye.row_major) == ("vec3", 64, False)
    assert (weights.gl_type, weights.offset, weights.array_size, weights.array_stride) == ("float", 80, 3, 16)
    assert (m43.gl_type, m43.offset, m43.matrix_stride, m43.row_major) == ("mat4x3", 128, 16, False)
    assert (long.gl_type, long.offset) == ("float", 192)
