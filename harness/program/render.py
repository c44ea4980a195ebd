"""Headless rendering of a student's program over one render case (moderngl, EGL).

Float32 colour and float32 depth are read back; the depth test is on, face culling off, no
multisampling. Coverage comes from the depth buffer (students set alpha freely).
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import dataclass, replace

import numpy as np

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
import moderngl  # noqa: E402

from harness.errors import EnvironmentProblem  # noqa: E402
from harness.program.binding import Binding, Frame, role_value  # noqa: E402
from harness.program.budget import RENDER, RenderBudget, charged  # noqa: E402
from harness.program.introspect import Input, block_sizes  # noqa: E402
from harness.program.textures import bind_textures  # noqa: E402
from harness.scene.solids import solid  # noqa: E402
from harness.scene.suite import RenderCase  # noqa: E402


@dataclass
class Image:
    colour: np.ndarray  # (H, W, 3) float32, rows top-down
    depth: np.ndarray  # (H, W) float32 window depth, 1.0 where nothing was drawn
    coverage: np.ndarray  # (H, W) bool


@dataclass
class Samples:
    """A render read at some pixels only (:meth:`Renderer.render_at`)."""

    colour: np.ndarray  # (n, 3) float32, as :attr:`Image.colour` holds them at those pixels
    covered: np.ndarray  # (n,) bool, as :attr:`Image.coverage`


def _finite(colour: np.ndarray) -> np.ndarray:
    """Colour with NaN as 0 and infinities as +-1e3 (a student's shader can write them)."""
    if np.isfinite(colour).all():  # the usual case: nan_to_num copies and scans three times
        return colour
    return np.nan_to_num(colour, nan=0.0, posinf=1e3, neginf=-1e3)


# Where EGL and Mesa look for a device: set to somewhere without one, no context can be made.
_GL_ENVIRONMENT = (
    "__EGL_VENDOR_LIBRARY_DIRS",
    "__EGL_VENDOR_LIBRARY_FILENAMES",
    "EGL_PLATFORM",
    "LIBGL_DRIVERS_PATH",
    "GALLIUM_DRIVER",
    "MESA_LOADER_DRIVER_OVERRIDE",
    "MESA_GL_VERSION_OVERRIDE",
    "GLCONTEXT_LINUX_LIBEGL",
    "GLCONTEXT_DEVICE_INDEX",
)
SYSTEM_PACKAGES = "libegl1, libgl1-mesa-dri and libegl-mesa0"  # what scripts/system-packages.sh installs


class GLUnavailable(EnvironmentProblem):
    """No OpenGL 3.3 core context through EGL on this machine: its graphics libraries, not the
    student's program."""


def create_context() -> moderngl.Context:
    """A headless OpenGL 3.3 context (EGL), or GLUnavailable saying in one line what to install:
    with no EGL vendor library, EGL finds 0 devices; without Mesa's driver, eglInitialize fails."""
    try:
        return moderngl.create_standalone_context(backend="egl", require=330)
    except MemoryError:
        raise
    except Exception as e:
        raise GLUnavailable(_no_context(e)) from None


def _no_context(e: Exception) -> str:
    detail = " ".join(str(e).split()) or type(e).__name__
    detail = detail if len(detail) <= 100 else detail[:97] + "..."
    said = (
        f"no OpenGL 3.3 context through EGL on this machine ({detail}): install the system packages "
        f"{SYSTEM_PACKAGES} (scripts/system-packages.sh installs them)"
    )
    odd = [name for name in _GL_ENVIRONMENT if os.environ.get(name)]
    if odd:
        said += f", or unset {', '.join(odd)}"
    limit = _address_space_limit()
    if limit is not None and limit < 1.5 * 2**30:
        said += f", or give the grading more than its memory limit of {limit / 2**30:.2g} GiB"
    return said


def _address_space_limit() -> int | None:
    try:
        import resource

        soft = resource.getrlimit(resource.RLIMIT_AS)[0]
    except (ImportError, OSError, ValueError):
        return None
    return None if soft == resource.RLIM_INFINITY else soft


def renderer_string(ctx: moderngl.Context) -> str:
    info = ctx.info
    return f"{info.get('GL_RENDERER', '?')} / {info.get('GL_VERSION', '?')}"


def _fit(value, inp: Input) -> np.ndarray:
    """A role's value cut to the input's GLSL shape, as float32 in the layout GL reads."""
    shape = inp.matrix_shape
    if shape is not None:
        cols, rows = shape
        return np.asarray(value, dtype=np.float32)[:rows, :cols]  # row-major (rows, cols)
    v = np.atleast_1d(np.asarray(value, dtype=np.float32))
    n = inp.components
    return np.concatenate([v, np.zeros(max(0, n - v.size), np.float32)])[:n]


def _default_block_bytes(value: np.ndarray, inp: Input) -> bytes:
    data = (value.T if inp.matrix_shape else value).astype(np.float32).tobytes()  # column-major
    if inp.gl_type in ("int", "bool") or inp.gl_type.startswith(("ivec", "bvec")):
        data = value.astype(np.int32).tobytes()
    elif inp.gl_type.startswith("uvec") or inp.gl_type == "uint":
        data = value.astype(np.uint32).tobytes()
    if inp.array_size > 1:  # first element set, the rest zero
        data += bytes(len(data) * (inp.array_size - 1))
    return data


def _write_block_member(buf: bytearray, value: np.ndarray, inp: Input) -> None:
    shape = inp.matrix_shape
    if shape is None:
        raw = value.astype(np.float32).tobytes()
        buf[inp.offset : inp.offset + len(raw)] = raw
        return
    # row_major: each row is stored at a matrix stride; otherwise each column
    vectors = value if inp.row_major else value.T
    for k, vec in enumerate(vectors):
        raw = np.ascontiguousarray(vec, dtype=np.float32).tobytes()
        at = inp.offset + k * inp.matrix_stride
        buf[at : at + len(raw)] = raw


_MAX_VALUES = 50_000  # cached input values per Renderer (a suite's 40 cases need about 1,000)


class Renderer:
    """One GL context with framebuffers and solid meshes kept between submissions."""

    def __init__(self, ctx: moderngl.Context | None = None):
        self.ctx = ctx or create_context()
        self.renderer = renderer_string(self.ctx)
        self._fbos: dict[tuple[int, int], moderngl.Framebuffer] = {}
        self._read_bufs: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}  # (w, h) -> colour, depth
        self._meshes: dict[str, dict[str, moderngl.Buffer]] = {}
        self._values: dict[tuple, tuple] = {}  # (case id, instance, role, ...) -> (case, value, bytes)
        # each case's draw (render, render_at, capture) charged to it where set: the judge sets it
        # for a check; render_arrays (the fragment probes) is not charged, as its triangles are not
        # a case's, and a check's case renders have charged the same fragment shader before it
        self.budget: RenderBudget | None = None

    def _fbo(self, w: int, h: int) -> moderngl.Framebuffer:
        """Float RGB colour where the driver renders to it, else RGBA (GL does not require RGB32F
        to be renderable): reading RGB back from RGB is a copy, from RGBA a conversion per pixel
        (llvmpipe: 0.02 against 0.09 ms for 256x256). Alpha is never read."""
        if (w, h) not in self._fbos:
            depth = self.ctx.depth_renderbuffer((w, h))
            colour = self.ctx.renderbuffer((w, h), components=3, dtype="f4")
            try:
                self._fbos[(w, h)] = self.ctx.framebuffer([colour], depth)
            except moderngl.Error:  # incomplete: RGB is not renderable here
                colour.release()
                colour = self.ctx.renderbuffer((w, h), components=4, dtype="f4")
                self._fbos[(w, h)] = self.ctx.framebuffer([colour], depth)
        return self._fbos[(w, h)]

    def _read_back(self, fbo: moderngl.Framebuffer, case: RenderCase) -> tuple[np.ndarray, np.ndarray]:
        """Float colour and depth, rows bottom-up as GL has them, in buffers kept per size (a
        fresh buffer per read was a megabyte of new pages each time): valid until the next read.
        RGB only: GL drops alpha (3x faster than dropping it here)."""
        w, h = case.width, case.height
        if (w, h) not in self._read_bufs:
            self._read_bufs[(w, h)] = (np.empty((h, w, 3), np.float32), np.empty((h, w), np.float32))
        colour_buf, depth_buf = self._read_bufs[(w, h)]
        fbo.read_into(colour_buf, components=3, dtype="f4")
        fbo.read_into(depth_buf, components=1, attachment=-1, dtype="f4")
        return colour_buf, depth_buf

    def _read(self, fbo: moderngl.Framebuffer, case: RenderCase) -> Image:
        """The image, copied flipped to top-down from the kept buffers: the only copy a render
        needs (0.45 against 0.7 ms a render with a fresh buffer)."""
        colour_buf, depth_buf = self._read_back(fbo, case)
        colour = _finite(colour_buf[::-1].copy())
        depth = depth_buf[::-1].copy()
        return Image(colour, depth, depth < 1.0)

    def _read_at(self, fbo: moderngl.Framebuffer, case: RenderCase, rows: np.ndarray, cols: np.ndarray) -> Samples:
        """:meth:`_read`'s values at (rows top-down, cols), gathered from the kept buffers
        without the whole image's copies."""
        colour_buf, depth_buf = self._read_back(fbo, case)
        up = case.height - 1 - np.asarray(rows)
        return Samples(_finite(colour_buf[up, cols]), depth_buf[up, cols] < 1.0)

    def _mesh(self, name: str) -> dict[str, moderngl.Buffer]:
        if name not in self._meshes:
            s = solid(name)
            n = len(s.positions)
            nrm4 = np.concatenate([s.normals, np.zeros((n, 1), np.float32)], axis=1)  # w = 0
            self._meshes[name] = {
                "position3": self.ctx.buffer(s.positions.tobytes()),
                "normal3": self.ctx.buffer(s.normals.tobytes()),
                "normal4": self.ctx.buffer(nrm4.tobytes()),
                "count": n,
            }
        return self._meshes[name]

    def _vao(self, prog: moderngl.Program, binding: Binding, solid_name: str, keep: list):
        mesh = self._mesh(solid_name)
        n = mesh["count"]
        content = []
        for inp in binding.inputs:
            if inp.kind != "attribute":
                continue
            role = binding.roles[inp.name].role
            comps = inp.components
            kind = "i" if inp.gl_type.startswith(("int", "ivec", "uint", "uvec")) else "f"
            if role == "position":
                content.append((mesh["position3"], "3f", inp.name))
            elif role == "normal":
                content.append((mesh["normal4" if comps == 4 else "normal3"], f"{min(comps, 4)}f", inp.name))
            else:
                value = role_value(role, "", None) if role in ("colour_attribute", "texcoord") else None
                row = np.zeros(comps, np.float32) if value is None else _fit(value, inp)
                data = np.tile(row.astype(np.int32 if kind == "i" else np.float32), (n, 1))
                buf = self.ctx.buffer(data.tobytes())
                keep.append(buf)
                content.append((buf, f"{comps}{kind}", inp.name))
        return self.ctx.vertex_array(prog, content, mode=moderngl.TRIANGLES), n

    def _value(
        self, case: RenderCase, index: int, role: str, interp: str, inp: Input
    ) -> tuple[np.ndarray | None, bytes | None]:
        """A role's value for one instance of ``case``, cut to ``inp``'s shape, and the bytes a
        plain uniform is written: the same for every program and every render of the case, so
        made once per Renderer (a check sets some 300 instances' inputs; their matrices, inverses
        and conversions were a tenth of its time). Entries hold their case, so its id is not
        reused while they live."""
        key = (id(case), index, role, interp, inp.kind, inp.gl_type, inp.matrix_shape, inp.components, inp.array_size)
        hit = self._values.get(key)
        if hit is not None and hit[0] is case:
            return hit[1], hit[2]
        inst, cam = case.instances[index], case.camera
        frame = Frame(
            inst.model,
            case.view,
            case.projection,
            np.asarray(cam.eye, float),
            np.asarray(cam.target, float),
            case.width,
            case.height,
            cam.near,
            cam.far,
        )
        value = role_value(role, interp, frame)
        raw = None
        if value is None and inp.kind != "block-member":
            # a program keeps its uniforms: an earlier render's value must go
            value = np.zeros((4, 4) if inp.matrix_shape else 4)
        if value is not None:
            value = _fit(value, inp)
            value.flags.writeable = False
            if inp.kind != "block-member":
                raw = _default_block_bytes(value, inp)
        if len(self._values) >= _MAX_VALUES:  # cases made for one render (render_arrays) pile up
            self._values.clear()
        self._values[key] = (case, value, raw)
        return value, raw

    def make_current(self) -> None:
        """This context current: another one (a second Renderer in the process, as a command run
        in-process makes) would otherwise receive this one's calls, with names it does not know."""
        self.ctx.__enter__()

    def _target(self, case: RenderCase) -> moderngl.Framebuffer:
        """The case's framebuffer, bound and cleared, with the render state every draw uses."""
        self.make_current()
        ctx = self.ctx
        fbo = self._fbo(case.width, case.height)
        fbo.use()
        ctx.viewport = (0, 0, case.width, case.height)
        ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
        ctx.enable(moderngl.DEPTH_TEST)
        ctx.depth_func = "<"
        fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
        return fbo

    def render(
        self,
        prog: moderngl.Program,
        binding: Binding,
        case: RenderCase,
        chosen: dict[str, str] | None = None,
        extra: dict[str, int] | None = None,
    ) -> Image:

        def draw() -> Image:
            with self._drawn(prog, binding, case, chosen, extra) as fbo:
                return self._read(fbo, case)

        return charged(self.budget, RENDER, prog, case, draw)

    def render_at(
        self,
        prog: moderngl.Program,
        binding: Binding,
        case: RenderCase,
        rows: np.ndarray,
        cols: np.ndarray,
        chosen: dict[str, str] | None = None,
        extra: dict[str, int] | None = None,
    ) -> Samples:
        """:meth:`render` read only at some pixels (rows top-down), the same values: the fragment
        stage reads 400 pixels of each case (0.3 ms a render less)."""

        def draw() -> Samples:
            with self._drawn(prog, binding, case, chosen, extra) as fbo:
                return self._read_at(fbo, case, rows, cols)

        return charged(self.budget, RENDER, prog, case, draw)

    @contextmanager
    def _drawn(
        self,
        prog: moderngl.Program,
        binding: Binding,
        case: RenderCase,
        chosen: dict[str, str] | None,
        extra: dict[str, int] | None,
    ) -> Iterator[moderngl.Framebuffer]:
        """Every instance of ``case`` drawn; the framebuffer, to be read while its buffers live."""
        fbo = self._target(case)
        with self.instances(prog, binding, case, chosen, extra) as each:
            for _, vao, n in each:
                vao.render(vertices=n)
            yield fbo

    def render_arrays(
        self,
        prog: moderngl.Program,
        binding: Binding,
        case: RenderCase,
        arrays: dict[str, np.ndarray],
        chosen: dict[str, str] | None = None,
        extra: dict[str, int] | None = None,
        at: tuple[np.ndarray, np.ndarray] | None = None,
    ) -> Image | Samples:
        """Triangles of the harness's own vertex data instead of a solid: ``arrays`` maps an
        attribute name to its (N, c) float32 values per vertex (names the program does not use
        are left out). Framebuffer, state, uniforms and blocks are those of a render of
        ``case``'s first instance, so a probe of the fragment shader (chosen inputs per vertex)
        sees exactly what a render would set. :meth:`render` is unchanged by it. Read only at
        ``at`` (rows top-down, cols) where given, as :meth:`render_at`."""
        ctx = self.ctx
        fbo = self._target(case)
        first = replace(case, instances=case.instances[:1])
        buffers: list[moderngl.Buffer] = []
        try:
            content, count = [], 0
            for name, values in arrays.items():
                if name not in prog:
                    continue
                data = np.ascontiguousarray(values, np.float32)
                data = data.reshape(len(data), -1)
                buffers.append(ctx.buffer(data.tobytes()))
                content.append((buffers[-1], f"{data.shape[1]}f", name))
                count = len(data)
            with self.instances(prog, binding, first, chosen, extra) as each:
                for _ in each:  # the first instance's uniforms and blocks are set now
                    vao = ctx.vertex_array(prog, content, mode=moderngl.TRIANGLES)
                    try:
                        vao.render(vertices=count)
                    finally:
                        vao.release()
                return self._read(fbo, case) if at is None else self._read_at(fbo, case, *at)
        finally:
            for buf in buffers:
                buf.release()

    @contextmanager
    def instances(
        self,
        prog: moderngl.Program,
        binding: Binding,
        case: RenderCase,
        chosen: dict[str, str] | None = None,
        extra: dict[str, int] | None = None,
    ) -> Iterator[Iterator[tuple[int, moderngl.VertexArray, int]]]:
        """Every instance of ``case`` with its uniforms, blocks and attributes set as a render
        sets them: yields (index, vertex array, vertex count) to draw, one instance at a time.

        :meth:`render` draws them; transform feedback (``capture``) records them, so that the
        vertex stage is judged on exactly the inputs the image was made from. The buffers live
        until the ``with`` block ends."""
        ctx = self.ctx  # current: made so by its callers (_target, capture)
        chosen = {**binding.chosen, **(chosen or {})}
        blocks = block_sizes(prog)
        block_bufs = {}
        for k, (bname, size) in enumerate(sorted(blocks.items())):
            prog[bname].binding = k
            block_bufs[bname] = ctx.buffer(reserve=max(size, 16))
            block_bufs[bname].bind_to_uniform_block(k)
        samplers = [i for i in binding.inputs if i.kind == "sampler"]
        if samplers:
            bind_textures(ctx, prog, samplers)
        extra = extra or {}
        for name, value in extra.items():
            if name in prog:
                prog[name].value = value
        keep: list = []

        def each() -> Iterator[tuple[int, moderngl.VertexArray, int]]:
            for index, inst in enumerate(case.instances):
                staged = {b: bytearray(s) for b, s in blocks.items()}
                for inp in binding.inputs:
                    if inp.kind in ("attribute", "sampler"):
                        continue
                    if inp.name in extra:
                        continue
                    role = binding.roles[inp.name]
                    value, raw = self._value(case, index, role.role, chosen.get(inp.name, role.interpretations[0]), inp)
                    if value is None:
                        continue  # a block member: block buffers start from zero bytes every draw
                    if inp.kind == "block-member":
                        _write_block_member(staged[inp.block], value, inp)
                    else:
                        prog[inp.name].write(raw)
                for b, data in staged.items():
                    block_bufs[b].write(bytes(data))
                vao, n = self._vao(prog, binding, inst.solid, keep)
                try:
                    yield index, vao, n
                finally:
                    vao.release()

        try:
            yield each()
        finally:
            for buf in list(block_bufs.values()) + keep:
                buf.release()
