"""The harness's own textures, one per sampler type, bound to every sampler a program reads.

The assignment's c_d is one colour; a student's fragment shader may read it from a texture
(``texture(faceTex, uv)``, the next assignment's hand-ins). Every texel of the harness's texture
is c_d (alpha 1), so such a shader is judged as for a uniform c_d, and radiometry from the texel,
whatever coordinates it samples at (the solids have none: binding.TEXCOORD). Nearest filtering
and no mipmaps: the texture is complete, and a texel is returned exactly as stored.

Within :func:`pattern` a 2D sampler reads a known pattern instead: texel (i, j) holds c_d times
((i + ½)/N, (j + ½)/N, 1), so that the colour divided by its uniform-texel value gives the
coordinates the shader sampled at (judge.fragment_stage says which they are).
"""

from __future__ import annotations

import weakref
from collections.abc import Iterator
from contextlib import contextmanager

import moderngl
import numpy as np

from harness.program.binding import DIFFUSE

SIZE = 4  # texels per side: any size gives c_d; 4 keeps every sampler type's texture complete

_HELD: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()  # context -> {sampler type: texture}
PATTERN_SIZE = 64  # texels per side of the pattern: coordinates read to 1/64
_PATTERN = "pattern"  # the key of the pattern texture in _HELD's dictionaries
_ON: weakref.WeakSet = weakref.WeakSet()  # contexts drawing with the pattern now


def _pattern_texture(ctx: moderngl.Context):
    held = _HELD.setdefault(ctx, {})
    if _PATTERN not in held:
        n = PATTERN_SIZE
        c = (np.arange(n) + 0.5) / n
        s, t = np.meshgrid(c, c)  # rows are t
        texels = np.stack([s, t, np.ones_like(s)], axis=-1) * DIFFUSE
        data = np.concatenate([texels, np.ones((n, n, 1))], axis=-1).astype(np.float32)
        tex = ctx.texture((n, n), 4, data.tobytes(), dtype="f4")
        tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
        held[_PATTERN] = tex
    return held[_PATTERN]


@contextmanager
def pattern(ctx: moderngl.Context) -> Iterator[None]:
    """Draws within bind every sampler2D to the pattern texture."""
    _ON.add(ctx)
    try:
        yield
    finally:
        _ON.discard(ctx)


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
        on = ctx in _ON and inp.gl_type == "sampler2D"
        (_pattern_texture(ctx) if on else texture_for(ctx, inp.gl_type)).use(unit)
        prog[inp.name].value = unit if inp.array_size <= 1 else [unit] * inp.array_size
