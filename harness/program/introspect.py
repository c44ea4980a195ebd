"""What a linked program asks for: active attributes, uniforms and uniform-block members.

moderngl gives attribute and default-block uniform locations; uniform-block member offsets,
strides and ``row_major`` flags from three GL queries on the same (current) context
(:mod:`harness.program.glcalls`).
"""

from __future__ import annotations

import ctypes
import functools
from dataclasses import dataclass

import moderngl

from harness.program import glcalls

GL_TYPES = {
    0x1404: "int",
    0x8B53: "ivec2",
    0x8B54: "ivec3",
    0x8B55: "ivec4",
    0x1405: "uint",
    0x8DC6: "uvec2",
    0x8DC7: "uvec3",
    0x8DC8: "uvec4",
    0x1406: "float",
    0x8B50: "vec2",
    0x8B51: "vec3",
    0x8B52: "vec4",
    0x8B56: "bool",
    0x8B57: "bvec2",
    0x8B58: "bvec3",
    0x8B59: "bvec4",
    0x8B5A: "mat2",
    0x8B5B: "mat3",
    0x8B5C: "mat4",
    0x8B65: "mat2x3",
    0x8B66: "mat2x4",
    0x8B67: "mat3x2",
    0x8B68: "mat3x4",
    0x8B69: "mat4x2",
    0x8B6A: "mat4x3",
    0x140A: "double",
}


@dataclass(frozen=True)
class Input:
    """One thing the program reads that the harness must feed."""

    name: str  # as GL reports it, without a trailing "[0]"
    kind: str  # attribute / uniform / block-member
    gl_type: str
    location: int = -1
    array_size: int = 1
    block: str | None = None
    offset: int = -1
    array_stride: int = 0
    matrix_stride: int = 0
    row_major: bool = False

    @property
    def components(self) -> int:
        t = self.gl_type
        if t.startswith("mat"):
            c, r = (int(t[3]), int(t[-1])) if "x" in t else (int(t[3]),) * 2
            return c * r
        return int(t[-1]) if t[-1].isdigit() else 1

    @property
    def matrix_shape(self) -> tuple[int, int] | None:
        """(columns, rows) of a GLSL matrix type: mat4x3 has 4 columns of 3 rows."""
        t = self.gl_type
        if not t.startswith("mat"):
            return None
        return (int(t[3]), int(t[-1])) if "x" in t else (int(t[3]),) * 2


# samplers the harness binds to a texture of its own (program.textures); other sampler types
# (shadow, integer, buffer samplers) are left unbound
SAMPLER_TYPES = {0x8B5E: "sampler2D", 0x8B5F: "sampler3D", 0x8B60: "samplerCube", 0x8DC1: "sampler2DArray"}

GL_ACTIVE_UNIFORMS, GL_ACTIVE_UNIFORM_MAX_LENGTH = 0x8B86, 0x8B87
GL_UNIFORM_BLOCK_INDEX, GL_UNIFORM_OFFSET, GL_UNIFORM_ARRAY_STRIDE = 0x8A3A, 0x8A3B, 0x8A3C
GL_UNIFORM_MATRIX_STRIDE, GL_UNIFORM_IS_ROW_MAJOR = 0x8A3D, 0x8A3E


@functools.cache
def _queries() -> tuple:
    """glGetProgramiv, glGetActiveUniform, glGetActiveUniformsiv (:mod:`harness.program.glcalls`)."""
    u, i, p = ctypes.c_uint, ctypes.c_int, ctypes.POINTER
    return (
        glcalls.function("glGetProgramiv", None, u, u, p(i)),
        glcalls.function("glGetActiveUniform", None, u, u, i, p(i), p(i), p(u), ctypes.c_char_p),
        glcalls.function("glGetActiveUniformsiv", None, u, i, p(u), u, p(i)),
    )


def _block_members(prog: moderngl.Program) -> list[Input]:
    get_program_iv, get_active_uniform, get_active_uniforms_iv = _queries()
    glo = prog.glo
    value = ctypes.c_int(0)

    def program(pname: int) -> int:
        get_program_iv(glo, pname, ctypes.byref(value))
        return value.value

    def uniform(i: int, pname: int) -> int:
        get_active_uniforms_iv(glo, 1, ctypes.byref(ctypes.c_uint(i)), pname, ctypes.byref(value))
        return value.value

    block_names = {prog[k].index: k for k in prog if isinstance(prog[k], moderngl.UniformBlock)}
    name_size = max(program(GL_ACTIVE_UNIFORM_MAX_LENGTH), 1)
    name_buf = ctypes.create_string_buffer(name_size)
    length, size, typ = ctypes.c_int(), ctypes.c_int(), ctypes.c_uint()
    out = []
    for i in range(program(GL_ACTIVE_UNIFORMS)):
        block = uniform(i, GL_UNIFORM_BLOCK_INDEX)
        if block < 0:
            continue
        get_active_uniform(glo, i, name_size, ctypes.byref(length), ctypes.byref(size), ctypes.byref(typ), name_buf)
        name = name_buf.raw[: length.value].decode("utf-8", "replace")
        out.append(
            Input(
                name=name[:-3] if name.endswith("[0]") else name,
                kind="block-member",
                gl_type=GL_TYPES.get(typ.value, hex(typ.value)),
                array_size=size.value,
                block=block_names.get(block, str(block)),
                offset=uniform(i, GL_UNIFORM_OFFSET),
                array_stride=uniform(i, GL_UNIFORM_ARRAY_STRIDE),
                matrix_stride=uniform(i, GL_UNIFORM_MATRIX_STRIDE),
                row_major=bool(uniform(i, GL_UNIFORM_IS_ROW_MAJOR)),
            )
        )
    return out


def inputs_of(prog: moderngl.Program) -> list[Input]:
    items: list[Input] = []
    has_blocks = False
    for name in prog:
        m = prog[name]
        if isinstance(m, moderngl.Attribute):
            if name.startswith("gl_"):
                continue
            items.append(Input(name, "attribute", GL_TYPES.get(m.gl_type, hex(m.gl_type)), m.location, m.array_length))
        elif isinstance(m, moderngl.Uniform):
            if m.gl_type in SAMPLER_TYPES:  # bound to the harness's own texture (program.textures)
                items.append(Input(name, "sampler", SAMPLER_TYPES[m.gl_type], m.location, m.array_length))
                continue
            if m.gl_type not in GL_TYPES:  # images, other samplers: not ours to feed
                continue
            items.append(Input(name, "uniform", GL_TYPES[m.gl_type], m.location, m.array_length))
        elif isinstance(m, moderngl.UniformBlock):
            has_blocks = True
    if has_blocks:
        items.extend(_block_members(prog))
    return items


def block_sizes(prog: moderngl.Program) -> dict[str, int]:
    return {name: prog[name].size for name in prog if isinstance(prog[name], moderngl.UniformBlock)}
