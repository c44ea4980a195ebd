"""The harness's own textures, one per sampler type, bound to every sampler a program reads.

The assignment's c_d is one colour; a student's fragment shader may read it from a texture
(``texture(faceTex, uv)``, the next assignment's hand-ins). Every texel of the harness's texture
is c_d (alpha 1), so such a shader is judged as for a uniform c_d, and radiometry from the texel,
whatever coordinates it samples at (the solids have none: binding.TEXCOORD). Nearest filtering
and no mipmaps: the texture is complete, and a texel is returned exactly as stored.
"""

from __future__ import annotations

import weakref

import moderngl
import numpy as np

from harness.program.binding import DIFFUSE

SIZE = 4  # texels per side: any size gives c_d; 4 keeps every sampler type's texture complete

_HELD: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # context -> {sampler type: texture}


def _texel_data(count: int) -> bytes:
    return np.tile(np.append(DIFFUSE, 1.0).astype(np.float32), count).tobytes()


def texture_for(ctx: moderngl.Context, sampler: str):
    """The harness's texture for a sampler type (sampler2D, sampler3D, samplerCube,
    sampler2DArray), made once per context."""
    held = _HELD.setdefault(ctx, {})
    if sampler not in held:
        n = SIZE
        if sampler == "sampler3D":
            tex = ctx.texture3d((n, n, n), 4, _texel_data(n**3), dtype="f4")
        elif sampler == "samplerCube":
            tex = ctx.texture_cube((n, n), 4, _texel_data(6 * n * n), dtype="f4")
        elif sampler == "sampler2DArray":
            tex = ctx.texture_array((n, n, 1), 4, _texel_data(n * n), dtype="f4")
        else:
            tex = ctx.texture((n, n), 4, _texel_data(n * n), dtype="f4")
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        held[sampler] = tex
    return held[sampler]


def bind_textures(ctx: moderngl.Context, prog: moderngl.Program, samplers) -> None:
    """Every sampler of ``samplers`` (introspect.Input, kind "sampler") given a unit of its own,
    with the harness's texture of its type bound there."""
    for unit, inp in enumerate(samplers):
        texture_for(ctx, inp.gl_type).use(unit)
        prog[inp.name].value = unit if inp.array_size <= 1 else [unit] * inp.array_size
