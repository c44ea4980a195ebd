"""Recordings of a student's C++ program built in Python, for the host judge's tests: the
matrices made by harness.scene.transforms (or with one planted mistake), the uploads and what
GLSL sees as the contract's recorder gives them, and frames rendered by a real GLSL program on
moderngl with exactly those uniforms (as the student's program would have drawn them)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from harness.host.recording import (
    GL_FLOAT,
    GL_UNSIGNED_SHORT,
    CompiledShader,
    Draw,
    Frame,
    LinkedProgram,
    Recording,
    UniformUpload,
    UniformValue,
    VertexAttrib,
)
from harness.scene import transforms as tf
from harness.scene.solids import solid

GL_TRIANGLES, GL_FLOAT_MAT4, GL_FLOAT_VEC3 = 4, 0x8B5C, 0x8B51
GL_COLOR_BUFFER_BIT, GL_DEPTH_BUFFER_BIT = 0x4000, 0x100
VERTEX = """#version 330
in vec3 position;
in vec3 normal;
uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
out vec3 n;
void main() { n = normal; gl_Position = projection * view * model * vec4(position, 1.0); }
"""
FRAGMENT = """#version 330
in vec3 n;
out vec4 colour;
void main() { colour = vec4(vec3(0.8, 0.6, 0.4) * (0.6 + 0.4 * abs(n.y)), 1.0); }
"""
LOCATIONS = {"model": 0, "view": 1, "projection": 2}
EYE, TARGET, UP = (0.5, 1.5, 4.0), (0.0, 0.0, 0.0), (0.0, 1.0, 0.0)

# The student's Renderer.cpp as the tests' messages name it: line numbers are asserted
SOURCE = """#include "Renderer.h"
#include <cmath>

Renderer::Renderer(GL::platform::Window& window) : window(window)
{
\tglGenBuffers(1, &vbo);
\tglBindBuffer(GL_ARRAY_BUFFER, vbo);
\tglBufferData(GL_ARRAY_BUFFER, sizeof(vertices), vertices, GL_STATIC_DRAW);
\tglGenVertexArrays(1, &vao);
\tglVertexAttribPointer(0, 3, GL_FLOAT, GL_FALSE, 24, 0);
\tmodel_loc = glGetUniformLocation(program, "{model_name}");
\tglEnable(GL_DEPTH_TEST);
}

void Renderer::resize(int width, int height)
{
\tviewport_width = width; viewport_height = height;
\tfloat aspect = {aspect_expr};
\tfloat t = std::tan(fov * 0.5f);
\tproj = math::float4x4(1.0f / (aspect * t), 0, 0, 0, 0, 1.0f / t, 0, 0, 0, 0, a, b, 0, 0, -1, 0);
}

void Renderer::camera()
{
\tmath::float3 w = normalize(eye - lookat);
\tmath::float3 u = normalize(cross(up, w));
\tmath::float3 v = cross(w, u);
}

void Renderer::render()
{
\tglClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
\tglUniformMatrix4fv(proj_loc, 1, {transpose}, &proj._11);
\tglUniformMatrix4fv(view_loc, 1, {transpose}, &view._11);
\tglUniformMatrix4fv(model_loc, 1, {transpose}, &model._11);
\tglDrawArrays(GL_TRIANGLES, 0, 36);
\t{swap}
}
"""
LINES = {
    "aspect": 18,
    "fov": 19,
    "projection": 20,
    "w": 25,
    "cross": 26,
    "uniform_location": 11,
    "depth": 12,
    "proj_upload": 33,
    "swap": 37,
}


def source(**kw) -> dict[str, str]:
    values = {
        "model_name": "model",
        "aspect_expr": "float(viewport_width) / viewport_height",
        "transpose": "GL_TRUE",
        "swap": "context.swapBuffers();",
    }
    values.update(kw)
    text = SOURCE
    for k, v in values.items():
        text = text.replace("{" + k + "}", v)
    return {"Renderer.cpp": text, "Renderer.h": "#pragma once\nclass Renderer {};\n"}


def p_matrix(tan_half: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Eq. (4) written out from tan(beta/2), as a student's C++ computes it."""
    return np.array(
        [
            [1 / (aspect * tan_half), 0, 0, 0],
            [0, 1 / tan_half, 0, 0],
            [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
            [0, 0, -1, 0],
        ]
    )


def v_swapped(eye, target, up) -> np.ndarray:
    """Eqs. (5)-(6) with u = w x v_up (the cross product's factors swapped)."""
    eye, target, up = (np.asarray(x, float) for x in (eye, target, up))
    w = (eye - target) / np.linalg.norm(eye - target)
    u = np.cross(w, up)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    V = np.eye(4)
    V[0, :3], V[1, :3], V[2, :3] = u, v, w
    V[:3, 3] = [-eye @ u, -eye @ v, -eye @ w]
    return V


def v_unnormalized(eye, target, up) -> np.ndarray:
    """Eqs. (5)-(6) with w = p_camera - p_lookat left unnormalized."""
    eye, target, up = (np.asarray(x, float) for x in (eye, target, up))
    w = eye - target
    u = np.cross(up, w)
    u /= np.linalg.norm(u)
    v = np.cross(w, u)
    V = np.eye(4)
    V[0, :3], V[1, :3], V[2, :3] = u, v, w
    V[:3, 3] = [-eye @ u, -eye @ v, -eye @ w]
    return V


@dataclass
class Student:
    """What a student's program computes; each field one of the ways it can go wrong."""

    fov_deg: float = 60.0
    degrees_as_radians: bool = False
    integer_aspect: bool = False
    near: float = 0.1
    far: float = 100.0
    sign_p22: bool = False  # P[2][2] = +(f+n)/(f-n)
    view: str = "right"  # "right", "swapped", "unnormalized"
    animated: bool = True
    instances: int = 1
    transpose: bool = True  # glUniformMatrix4fv(..., GL_TRUE, ...)
    depth_test: bool = True
    depth_bits: int = 24
    swap: bool = True
    model_name: str = "model"  # the name C++ asks glGetUniformLocation for
    index_count: int | None = None  # glDrawElements with this count over a 36-index buffer
    frames: int = 4
    size: tuple[int, int] = (800, 600)
    resize: tuple[int, tuple[int, int]] | None = (2, (600, 600))
    new_buffers_each_frame: bool = False
    sources: dict[str, str] = field(default_factory=source)

    def projection(self, w: int, h: int) -> np.ndarray:
        a = float(w // h) if self.integer_aspect else w / h
        beta = self.fov_deg if self.degrees_as_radians else math.radians(self.fov_deg)
        P = p_matrix(math.tan(beta / 2), a, self.near, self.far)
        if self.sign_p22:
            P[2, 2] = -P[2, 2]
        return P

    def view_matrix(self) -> np.ndarray:
        return {"right": tf.look_at, "swapped": v_swapped, "unnormalized": v_unnormalized}[self.view](EYE, TARGET, UP)

    def model(self, frame: int, instance: int) -> np.ndarray:
        t = frame / 60.0
        spin = tf.rotate_y(1.5 * t) if self.animated else np.eye(4)
        if self.instances == 1:
            return spin
        return tf.translate(-1.2 + 2.4 * instance / (self.instances - 1), 0, 0) @ spin @ tf.scale(0.5)


def _f32(m: np.ndarray) -> np.ndarray:
    return np.asarray(m, np.float32).astype(np.float64)


class FrameMaker:
    """The student's GLSL program on moderngl: frames as the program would have presented them."""

    def __init__(self):
        from harness.program.render import create_context

        self.ctx = create_context()
        self.prog = self.ctx.program(vertex_shader=VERTEX, fragment_shader=FRAGMENT)

    def frame(self, w, h, draws, vertices: np.ndarray, depth_test: bool, depth_bits: int):
        import moderngl

        ctx = self.ctx
        ctx.__enter__()
        colour = ctx.renderbuffer((w, h), components=4)
        depth = ctx.depth_renderbuffer((w, h)) if depth_bits else None
        fbo = ctx.framebuffer([colour], depth)
        buf = ctx.buffer(vertices.astype(np.float32).tobytes())
        vao = ctx.vertex_array(self.prog, [(buf, "3f 3f", "position", "normal")])
        try:
            fbo.use()
            ctx.viewport = (0, 0, w, h)
            fbo.clear(0.1, 0.1, 0.1, 1.0, depth=1.0)
            ctx.disable(moderngl.CULL_FACE)
            if depth_test and depth_bits:
                ctx.enable(moderngl.DEPTH_TEST)
            else:
                ctx.disable(moderngl.DEPTH_TEST)
            for uniforms, count in draws:
                for name, value in uniforms.items():
                    self.prog[name].write(np.asarray(value, np.float32).tobytes())
                vao.render(vertices=count)
            rgba = np.frombuffer(fbo.read(components=4), np.uint8).reshape(h, w, 4)[::-1].copy()
            d = None
            if depth_bits:
                d = np.frombuffer(fbo.read(components=1, attachment=-1, dtype="f4"), np.float32).reshape(h, w)[::-1]
                d = d.copy()
            return rgba, d
        finally:
            for o in (vao, buf, fbo, colour) + ((depth,) if depth else ()):
                o.release()


_MAKER: list[FrameMaker] = []


def maker() -> FrameMaker:
    if not _MAKER:
        _MAKER.append(FrameMaker())
    return _MAKER[0]


def record(s: Student, with_frames: bool = True) -> Recording:
    """The Recording the recorder would give for the program ``s`` describes."""
    cube = solid("cube")
    inter = np.hstack([cube.positions, cube.normals]).astype(np.float32)  # 36 vertices, 24 bytes each
    vbytes = inter.tobytes()
    n_vertices = len(inter)
    unique_ids = np.arange(n_vertices, dtype=np.uint16)
    ebytes = unique_ids.tobytes()
    names_seen = {"model": 0, "view": 1, "projection": 2}
    model_found = s.model_name == "model"
    frames, uploads = [], []
    w, h = s.size
    resizes = [(0, w, h)]
    for f in range(s.frames):
        if s.resize and f == s.resize[0]:
            w, h = s.resize[1]
            resizes.append((f, w, h))
        base = 10 * f if s.new_buffers_each_frame else 0
        vbo, ebo, vao = 1 + base, 2 + base, 3 + base
        P, V = _f32(s.projection(w, h)), _f32(s.view_matrix())
        draws, gl_draws = [], []
        for i in range(s.instances):
            M = _f32(s.model(f, i))
            meant = {"projection": P, "view": V, "model": M}
            seen = {}
            for name, m in meant.items():
                if name == "model" and not model_found:
                    seen[name] = np.zeros((4, 4))
                    uploads.append(UniformUpload(f, 7, -1, "glUniformMatrix4fv", s.transpose, 1, tuple(m.ravel())))
                    continue
                uploads.append(
                    UniformUpload(f, 7, LOCATIONS[name], "glUniformMatrix4fv", s.transpose, 1, tuple(m.ravel()))
                )
                seen[name] = m if s.transpose else m.T  # row-major memory read as column-major
            uniforms = {
                name: UniformValue(name, names_seen[name], GL_FLOAT_MAT4, 1, tuple(seen[name].T.ravel()))
                for name in ("model", "view", "projection")
            }
            indexed = s.index_count is not None
            count = s.index_count if indexed else n_vertices
            attrs = (
                VertexAttrib("position", 0, True, 3, GL_FLOAT, False, 24, 0, vbo, 0),
                VertexAttrib("normal", 1, True, 3, GL_FLOAT, False, 24, 12, vbo, 0),
            )
            draws.append(
                Draw(
                    f,
                    i,
                    "glDrawElements" if indexed else "glDrawArrays",
                    GL_TRIANGLES,
                    0,
                    count,
                    1,
                    GL_UNSIGNED_SHORT if indexed else None,
                    0,
                    7,
                    vao,
                    uniforms,
                    attrs,
                    ebo if indexed else 0,
                    s.depth_test,
                    0x201,
                    True,
                    False,
                    (0, 0, w, h),
                    {vbo: vbytes, **({ebo: ebytes} if indexed else {})},
                )
            )
            gl_draws.append(({k: v.T.ravel() for k, v in seen.items()}, min(count, n_vertices)))
        if with_frames:
            rgba, depth = maker().frame(w, h, gl_draws, inter, s.depth_test, s.depth_bits)
        else:
            rgba, depth = np.zeros((h, w, 4), np.uint8), (np.ones((h, w), np.float32) if s.depth_bits else None)
        frames.append(Frame(f, w, h, s.swap, (GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT,), rgba, depth, tuple(draws)))
    sizes = {}
    for fr in frames:
        for d in fr.draws:
            sizes[d.attributes[0].buffer] = len(vbytes)
            if d.element_buffer:
                sizes[d.element_buffer] = len(ebytes)
    return Recording(
        "exited",
        0,
        None,
        "",
        s.depth_bits,
        (3, 3),
        tuple(frames),
        tuple(resizes),
        (CompiledShader(5, "vertex", VERTEX, True, ""), CompiledShader(6, "fragment", FRAGMENT, True, "")),
        (LinkedProgram(7, (5, 6), True, ""),),
        ((7, "projection", 2), (7, "view", 1), (7, s.model_name, 0 if model_found else -1)),
        tuple(uploads),
        sizes,
        (),
        1 / 60,
        (),
    )


def student(**kw) -> Student:
    """A Student with the sources its mistake would have."""
    s = Student(**{k: v for k, v in kw.items() if k != "sources"})
    src = {}
    if s.integer_aspect:
        src["aspect_expr"] = "float(viewport_width / viewport_height)"
    if not s.transpose:
        src["transpose"] = "GL_FALSE"
    if not s.swap:
        src["swap"] = "// display"
    if s.model_name != "model":
        src["model_name"] = s.model_name
    return replace(s, sources=source(**src))
