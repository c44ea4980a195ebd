"""Transform feedback: what the student's vertex shader hands on, vertex by vertex.

The image of the whole pipeline cannot tell a wrong normal from a wrong light; the vertex
shader's own outputs can. The vertex shader is linked alone with transform feedback of
``gl_Position`` and every output (interface-block members as ``Block.member``), fed exactly the
inputs a render feeds (:meth:`~harness.program.render.Renderer.instances`), and each solid's
vertices are drawn as points. Facts this relies on (measured on llvmpipe, ``ANCHORS.md``): a
program without a fragment shader discards rasterization; without a bound framebuffer a
surfaceless EGL context fails the draw with ``GL_INVALID_FRAMEBUFFER_OPERATION`` and the buffer
silently stays as it was, so a framebuffer is bound and ``ctx.error`` checked.

Which outputs exist is asked of a *separable* link of the same shader: an ordinary vertex-only
link drops every output but ``gl_Position`` (nothing reads them), a separable one keeps them.
moderngl cannot ask, so a few GL functions are called through ctypes (:class:`_GL`).
"""

from __future__ import annotations

import ctypes
import time
import weakref
from collections.abc import Sequence
from dataclasses import dataclass, field
from functools import cache

import moderngl
import numpy as np

from harness.program import glcalls
from harness.program.binding import Binding, assign_roles
from harness.program.budget import VERTEX, RenderTooSlow, charged
from harness.program.compile import prepare
from harness.program.glcalls import GLUnavailable
from harness.program.introspect import GL_TYPES, Input, inputs_of
from harness.program.render import Renderer
from harness.program.source_checks import declared_outputs
from harness.scene.solids import solid
from harness.scene.suite import RenderCase
from harness.submission.glsl import Glsl, parse, syntax
from harness.submission.source import ShaderSource

# what transform feedback writes for each scalar type; anything else is skipped with a note
_DTYPES = {"float": "f4", "vec": "f4", "mat": "f4", "int": "i4", "ivec": "i4", "uint": "u4", "uvec": "u4"}
_SENTINEL = 0xFFFFFFFF  # a NaN pattern the buffer is filled with: rows still holding it were never written
# one 1x1 framebuffer per renderer, never released: moderngl rebinds the framebuffer bound
# before, and a released one left bound makes the next framebuffer's creation GL_INVALID_OPERATION
_FRAMEBUFFERS: weakref.WeakKeyDictionary[Renderer, moderngl.Framebuffer] = weakref.WeakKeyDictionary()


class CaptureError(Exception):
    """The vertex shader's outputs cannot be captured; the message says why, in words."""


@dataclass(frozen=True)
class Output:
    """One captured vertex output."""

    name: str  # as transform feedback names it: "worldNormal", "VS_OUT.normal", "gl_Position"
    gl_type: str  # GLSL type: "vec3", "mat3", "int", ...
    components: int  # values per vertex; a matrix flattened column by column, as GL stores it
    interpolation: str = "smooth"  # "flat" or "noperspective" where the source says so

    @property
    def flat(self) -> bool:
        return self.interpolation == "flat"


@dataclass
class InstanceCapture:
    """One instance of a case: what was fed and what came out, per vertex."""

    solid: str
    model: np.ndarray  # (4, 4) M of this instance, float64
    positions: np.ndarray  # (N, 3) float64: the object-space positions fed (float32 values)
    normals: np.ndarray  # (N, 3) float64: the object-space normals fed (w = 0 for a vec4 attribute)
    outputs: dict[str, np.ndarray]  # output name -> (N, components) float64
    # gl_ClipDistance / gl_CullDistance -> (N, size) float64, where the shader writes them: what
    # clips or culls the triangles (vertices i, i+1, i+2 are one triangle), kept apart from the outputs
    distances: dict[str, np.ndarray] = field(default_factory=dict)


@dataclass
class CaseCapture:
    case: RenderCase
    instances: list[InstanceCapture]


@dataclass
class Capture:
    """Every case's capture, or the reason there is none (never an exception into the checker)."""

    outputs: dict[str, Output] = field(default_factory=dict)  # gl_Position first, then source order
    cases: dict[str, CaseCapture] | None = None  # by case id; None where nothing could be captured
    reason: str = ""  # why cases is None
    notes: list[str] = field(default_factory=list)  # outputs skipped, inputs fed by a fresh role
    seconds: float = 0.0

    @property
    def ok(self) -> bool:
        return self.cases is not None


# ------------------------------------------------------------------ the capture's copy of the source
def without_xfb(text: str) -> str:
    """``text`` without its transform-feedback qualifiers (``xfb_buffer``, ``xfb_offset``,
    ``xfb_stride``), line for line. A program whose shader declares an xfb layout captures by it
    and ignores the varyings the harness asks for (GL 4.4, ARB_enhanced_layouts), so the
    capture would read its own layout from a buffer written by the student's; the qualifiers
    change nothing else a render does. A default ``layout(xfb_...) out;`` goes whole.

    Rewritten by the byte ranges of the parse's ``layout(...)`` nodes (tree-sitter-glsl, the
    front end's parser); a macro's body (``#define X layout(xfb_offset = 0)``) is parsed and
    rewritten the same way, since the compiler expands it where it is used."""
    data = text.encode("utf-8")
    edits: list[tuple[int, int, bytes]] = []
    stack = [syntax(text).root_node]
    while stack:
        n = stack.pop()
        if n.type == "preproc_arg" and b"xfb_" in n.text.lower():  # type: ignore[union-attr]
            body = data[n.start_byte : n.end_byte].decode("utf-8", "replace")
            edits.append((n.start_byte, n.end_byte, without_xfb(body).encode("utf-8")))
            continue
        if n.type == "layout_specification":
            edit = _layout_without_xfb(n, data)
            if edit is not None:
                edits.append(edit)
            continue
        stack.extend(n.children)
    if not edits:
        return text
    out, at = [], 0
    for start, end, new in sorted(edits):
        out += [data[at:start], new]
        at = end
    return b"".join([*out, data[at:]]).decode("utf-8")


def _layout_without_xfb(spec, data: bytes) -> tuple[int, int, bytes] | None:
    """(start, end, replacement) of one ``layout(...)`` without its xfb items; None where it has none."""
    quals = [c for c in spec.named_children if c.type == "layout_qualifiers"]
    items = [q for qs in quals for q in qs.named_children if q.type == "qualifier"]
    key = lambda q: data[q.start_byte : q.end_byte].decode("utf-8", "replace").strip().lower()  # noqa: E731
    kept = [q for q in items if not key(q).startswith("xfb_")]
    if len(kept) == len(items):
        return None
    start, end = spec.start_byte, spec.end_byte
    if not kept:  # a default "layout(xfb_...) out;": the declaration goes whole
        after = []
        sibling = spec.next_sibling
        while sibling is not None and len(after) < 2:
            after.append(sibling)
            sibling = sibling.next_sibling
        if len(after) == 2 and after[0].type == "out" and after[1].text.strip() == b";":
            end = after[1].end_byte
    newlines = b"\n" * data.count(b"\n", start, end)
    if kept:
        joined = b",".join(data[q.start_byte : q.end_byte] for q in kept)
        return start, end, b"layout(" + joined + b")" + newlines
    return start, end, b" " + newlines


# ------------------------------------------------------------------ which outputs there are
def _interpolation(g: Glsl, name: str) -> str:
    """``flat``/``noperspective`` of an output, from its declaration in the parse (GL cannot say)."""
    v = g.variable(name)
    return v.interpolation if v is not None else "smooth"


# GL enums of the output query (GL 4.3 program interface query; llvmpipe has GL 4.5)
_VERTEX_SHADER, _COMPILE_STATUS, _LINK_STATUS, _INFO_LOG_LENGTH = 0x8B31, 0x8B81, 0x8B82, 0x8B84
_PROGRAM_SEPARABLE, _PROGRAM_OUTPUT, _ACTIVE_RESOURCES = 0x8258, 0x92E4, 0x92F5
_TYPE, _ARRAY_SIZE, _NAME_LENGTH = 0x92FA, 0x92FB, 0x92F9
_MAX_INTERLEAVED_COMPONENTS = 0x8C8A
_MAX_VERTEX_OUTPUT_COMPONENTS = 0x9122


def _separable_fits(g: Glsl, limit: int) -> None:
    """Refuse (CaptureError) a shader whose separable link could take the process down.

    A separable link keeps every output, read or not; Mesa 22.3.6 packs arrays of float, vec2,
    vec3 and int outputs and crashes (SIGSEGV in the link) once they hold more than 256
    components: ``out float e[257]``, ``vec2 e[129]``, ``float a[200]; float b[57]``, ``out B {
    float e[300]; }`` crash, ``float e[256]``, ``vec4 e[257]``, ``mat4 e[65]`` and 300 scalar
    outputs give a link error (measured in subprocesses). Past GL_MAX_VERTEX_OUTPUT_COMPONENTS
    (128 on llvmpipe) the link fails in any case, so nothing is lost by not linking; the build gate
    (:func:`~harness.program.source_checks.too_many_outputs`) fails such a pair before it gets here,
    and this is for what it cannot read (a size it cannot evaluate)."""
    declared = declared_outputs(g)
    unknown = [d.name for d in declared if d.size is None]
    if unknown:
        raise CaptureError(f"cannot tell the size of the output array {unknown[0]}: its outputs are not captured")
    total = sum(d.components or 0 for d in declared)
    if total > limit:
        raise CaptureError(
            f"the vertex shader's outputs take {total} components, more than a vertex shader hands on "
            f"({limit}, GL_MAX_VERTEX_OUTPUT_COMPONENTS): its outputs are not captured"
        )


class _GL:
    """The dozen GL entry points the output query needs (:mod:`harness.program.glcalls`)."""

    def __init__(self):
        u, i, p_i, s = ctypes.c_uint, ctypes.c_int, ctypes.POINTER(ctypes.c_int), ctypes.c_char_p

        def fn(gl_name: str, restype, *argtypes):
            try:
                return glcalls.function(gl_name, restype, *argtypes)
            except GLUnavailable:
                raise CaptureError(
                    f"{gl_name} is not available: cannot ask which outputs the vertex shader has"
                ) from None

        self.CreateShader = fn("glCreateShader", u, u)
        self.ShaderSource = fn("glShaderSource", None, u, i, ctypes.POINTER(s), p_i)
        self.CompileShader = fn("glCompileShader", None, u)
        self.GetShaderiv = fn("glGetShaderiv", None, u, u, p_i)
        self.GetShaderInfoLog = fn("glGetShaderInfoLog", None, u, i, p_i, s)
        self.CreateProgram = fn("glCreateProgram", u)
        self.ProgramParameteri = fn("glProgramParameteri", None, u, u, i)
        self.AttachShader = fn("glAttachShader", None, u, u)
        self.LinkProgram = fn("glLinkProgram", None, u)
        self.GetProgramiv = fn("glGetProgramiv", None, u, u, p_i)
        self.GetProgramInfoLog = fn("glGetProgramInfoLog", None, u, i, p_i, s)
        self.GetProgramInterfaceiv = fn("glGetProgramInterfaceiv", None, u, u, u, p_i)
        self.GetProgramResourceiv = fn("glGetProgramResourceiv", None, u, u, u, i, ctypes.POINTER(u), i, p_i, p_i)
        self.GetProgramResourceName = fn("glGetProgramResourceName", None, u, u, u, i, p_i, s)
        self.GetIntegerv = fn("glGetIntegerv", None, u, p_i)
        self.GetTransformFeedbackVarying = fn(
            "glGetTransformFeedbackVarying", None, u, u, i, p_i, p_i, ctypes.POINTER(u), s
        )
        self.DeleteProgram = fn("glDeleteProgram", None, u)
        self.DeleteShader = fn("glDeleteShader", None, u)

    def integer(self, pname: int) -> int:
        v = ctypes.c_int(0)
        self.GetIntegerv(pname, ctypes.byref(v))
        return v.value

    def log(self, getiv, getlog, obj: int) -> str:
        n = ctypes.c_int(0)
        getiv(obj, _INFO_LOG_LENGTH, ctypes.byref(n))
        buf = ctypes.create_string_buffer(max(1, n.value))
        getlog(obj, len(buf), None, buf)
        return _text(buf.value)


@cache
def _gl() -> _GL:
    return _GL()


def _program_outputs(text: str, g: Glsl) -> list[tuple[str, str, int]]:
    """(name, GLSL type, array size) of every output of the vertex shader ``text`` (``g``: its parse).

    A separable link keeps outputs no later stage reads (GL 4.1 program interface query)."""
    gl = _gl()
    _separable_fits(g, gl.integer(_MAX_VERTEX_OUTPUT_COMPONENTS))
    sh = gl.CreateShader(_VERTEX_SHADER)
    glo = gl.CreateProgram()
    ok = ctypes.c_int(0)
    try:
        src = ctypes.c_char_p(text.encode("utf-8"))
        gl.ShaderSource(sh, 1, ctypes.byref(src), None)
        gl.CompileShader(sh)
        gl.GetShaderiv(sh, _COMPILE_STATUS, ctypes.byref(ok))
        if not ok.value:
            log = gl.log(gl.GetShaderiv, gl.GetShaderInfoLog, sh)
            raise CaptureError(f"the vertex shader does not compile on its own: {log}")
        gl.ProgramParameteri(glo, _PROGRAM_SEPARABLE, 1)
        gl.AttachShader(glo, sh)
        gl.LinkProgram(glo)
        gl.GetProgramiv(glo, _LINK_STATUS, ctypes.byref(ok))
        if not ok.value:
            log = gl.log(gl.GetProgramiv, gl.GetProgramInfoLog, glo)
            raise CaptureError(f"the vertex shader does not link on its own: {log}")
        n = ctypes.c_int(0)
        gl.GetProgramInterfaceiv(glo, _PROGRAM_OUTPUT, _ACTIVE_RESOURCES, ctypes.byref(n))
        props = (ctypes.c_uint * 3)(_TYPE, _ARRAY_SIZE, _NAME_LENGTH)
        found = []
        for k in range(n.value):
            vals = (ctypes.c_int * 3)()
            gl.GetProgramResourceiv(glo, _PROGRAM_OUTPUT, k, 3, props, 3, None, vals)
            buf = ctypes.create_string_buffer(max(1, vals[2]))
            gl.GetProgramResourceName(glo, _PROGRAM_OUTPUT, k, len(buf), None, buf)
            name = buf.value.decode("ascii", "replace")
            found.append((name, GL_TYPES.get(vals[0], hex(vals[0])), vals[1]))
        return found
    finally:
        gl.DeleteProgram(glo)
        gl.DeleteShader(sh)


def _text(log) -> str:
    s = log.decode("utf-8", "replace") if isinstance(log, bytes) else str(log)
    return " ".join(s.split())[:500] or "no message from the driver"


def _dtype(gl_type: str) -> str | None:
    base = gl_type.rstrip("0123456789x")  # "vec3" -> "vec", "mat4x3" -> "mat" (GL's type name, not the source)
    return _DTYPES.get(base)


def unread_outputs(vertex: ShaderSource, fragment: ShaderSource) -> frozenset[str]:
    """The vertex shader's outputs that no input of the fragment shader can match, as GL matches
    them (by name, by location, by block name): a TA does not judge what nothing reads (a glTF
    viewer's ``vNormal = aNormal`` beside the view-space normal it shades with). Kept where in
    doubt: any output once either side places its varyings by location."""
    v, f = parse(vertex, "vertex"), parse(fragment, "fragment")
    if any(dict(x.layout).get("location") is not None for x in [*v.outputs, *f.inputs]):
        return frozenset()
    names = {x.name for x in f.inputs}
    blocks = {x.block for x in f.inputs if x.block}
    return frozenset(o.name for o in v.outputs if o.name not in names and not (o.block and o.block in blocks))


def _plan(text: str, g: Glsl, notes: list[str], unread: frozenset[str] = frozenset()) -> list[Output]:
    """The outputs to capture, gl_Position first; arrays and unsupported types skipped with a note
    (the clip and cull distances are captured apart: :func:`_distances`), and ``unread`` ones."""
    outputs: list[Output] = []
    for name, gl_type, size in _program_outputs(text, g):
        if name.startswith(DISTANCES):
            continue
        if name in unread:
            notes.append(f"{name}: no input of your fragment shader reads it: not judged")
            continue
        if size > 1 or name.endswith("]") or "[" in name:
            notes.append(f"{name.removesuffix('[0]')}: an array output ({size} elements), not captured")
            continue
        if _dtype(gl_type) is None:
            notes.append(f"{name}: a {gl_type} output, not captured")
            continue
        comps = Input(name, "output", gl_type).components
        interp = "smooth" if name.startswith("gl_") else _interpolation(g, name)
        outputs.append(Output(name, gl_type, comps, interp))
    outputs.sort(key=lambda o: o.name != "gl_Position")  # stable: the rest keep GL's order
    if not outputs or outputs[0].name != "gl_Position":
        raise CaptureError("the vertex shader does not write gl_Position")
    return outputs


def _groups(outputs: list[Output], limit: int) -> list[list[Output]]:
    """Outputs split so that each program captures at most ``limit`` interleaved components."""
    groups: list[list[Output]] = [[]]
    used = 0
    for o in outputs:
        if o.components > limit:
            raise CaptureError(f"{o.name} ({o.gl_type}) has more components than transform feedback captures")
        if used + o.components > limit:
            groups.append([])
            used = 0
        groups[-1].append(o)
        used += o.components
    return groups


DISTANCES = ("gl_ClipDistance", "gl_CullDistance")


def _distances(ctx: moderngl.Context, text: str, g: Glsl) -> list[Output]:
    """The clip and cull distances the vertex shader ``text`` writes, each one output of as many
    floats as its array has: they decide which triangles are drawn at all (llvmpipe clips by
    every clip distance written, enabled or not). Mesa reports both as one packed output, so each
    is asked for by a link that captures it (and fails where the shader does not write it). Mesa
    22 cannot capture gl_CullDistance at all ("undeclared"): there the images decide (a check
    whose cases fail passes only where a finding accounts for them, judge/rubric.py)."""
    if not any(name.startswith(DISTANCES) for name, _, _ in _program_outputs(text, g)):
        return []
    found = []
    for name in DISTANCES:
        try:
            prog = ctx.program(vertex_shader=text, varyings=[name])
        except moderngl.Error:
            continue  # not written: GL refuses to capture it
        try:
            size, kind = ctypes.c_int(0), ctypes.c_uint(0)
            buf = ctypes.create_string_buffer(64)
            _gl().GetTransformFeedbackVarying(prog.glo, 0, len(buf), None, ctypes.byref(size), ctypes.byref(kind), buf)
        finally:
            prog.release()
        if size.value > 0:
            found.append(Output(name, "float", size.value))
    return found


# ------------------------------------------------------------------ the capture program
@cache
def _fed(name: str) -> tuple[np.ndarray, np.ndarray]:
    """A solid's positions and normals as the render feeds them (float32), in float64; read-only,
    shared by every capture."""
    s = solid(name)
    p, n = s.positions.astype(np.float64), s.normals.astype(np.float64)
    p.flags.writeable = n.flags.writeable = False
    return p, n


def _capture_binding(prog: moderngl.Program, binding: Binding, notes: list[str]) -> Binding:
    """The render's binding for the inputs of ``prog``, with its roles and chosen interpretations.

    A vertex-only link can keep inputs the full program dropped (an output no fragment shader
    reads); those get the role their name gives them, and a note."""
    inputs = inputs_of(prog)
    fresh = None
    roles = {}
    for inp in inputs:
        if inp.name in binding.roles:
            roles[inp.name] = binding.roles[inp.name]
            continue
        if fresh is None:
            fresh = assign_roles(inputs)
        roles[inp.name] = fresh.roles[inp.name]
        note = f"{inp.name}: read only for outputs the fragment shader ignores; fed as {fresh.roles[inp.name].role}"
        if note not in notes:
            notes.append(note)
    return Binding(inputs, roles, [], dict(binding.chosen))


@dataclass
class _Part:
    prog: moderngl.Program
    binding: Binding
    outputs: list[Output]
    offsets: list[int]  # byte offset of each output in a captured vertex
    stride: int  # bytes per captured vertex


class CaptureProgram:
    """The student's vertex shader linked alone, capturing all its outputs (one program, or a
    few where the outputs exceed what one transform feedback captures)."""

    def __init__(self, renderer: Renderer, vertex: ShaderSource, binding: Binding):
        self.renderer = renderer
        ctx = renderer.ctx
        self.notes: list[str] = []
        text = without_xfb(prepare(vertex, "vertex").text)
        g = parse(vertex, "vertex")
        outputs = _plan(text, g, self.notes, binding.unread)
        limit = _gl().integer(_MAX_INTERLEAVED_COMPONENTS)
        self.outputs = {o.name: o for o in outputs}
        self._parts: list[_Part] = []
        if renderer not in _FRAMEBUFFERS:  # the trap: no framebuffer bound, nothing captured
            _FRAMEBUFFERS[renderer] = ctx.simple_framebuffer((1, 1))
        self._fbo = _FRAMEBUFFERS[renderer]
        self._buffers: dict[int, moderngl.Buffer] = {}
        try:
            distances = _distances(ctx, text, g)
            for group in _groups(outputs, limit) + ([distances] if distances else []):
                try:
                    prog = ctx.program(vertex_shader=text, varyings=[o.name for o in group])
                except moderngl.Error as e:
                    raise CaptureError(
                        f"cannot link the vertex shader for transform feedback: {_text(str(e))}"
                    ) from None
                sizes = [o.components * 4 for o in group]
                offsets = [int(x) for x in np.cumsum([0] + sizes[:-1])]
                self._parts.append(_Part(prog, _capture_binding(prog, binding, self.notes), group, offsets, sum(sizes)))
        except BaseException:
            self.release()
            raise

    def _buffer(self, part: int, size: int) -> moderngl.Buffer:
        buf = self._buffers.get(part)
        if buf is None or buf.size < size:
            if buf is not None:
                buf.release()
            buf = self._buffers[part] = self.renderer.ctx.buffer(reserve=max(size, 1024))
        return buf

    def capture(self, case: RenderCase, chosen: dict[str, str] | None = None) -> CaseCapture:
        """Every instance of ``case`` through the vertex shader, with the render's inputs."""
        ctx = self.renderer.ctx
        fed = [_fed(inst.solid) for inst in case.instances]
        counts = [len(p) for p, _ in fed]
        rows = np.cumsum([0] + counts)
        values: list[dict[str, np.ndarray]] = [{} for _ in fed]
        distances: list[dict[str, np.ndarray]] = [{} for _ in fed]
        _ = ctx.error  # an error left by earlier work is not this capture's
        self._fbo.use()
        for k, part in enumerate(self._parts):
            total = int(rows[-1]) * part.stride
            buf = self._buffer(k, total)
            buf.write(b"\xff" * total)

            def draw(part=part, buf=buf, total=total) -> bytes:
                with self.renderer.instances(part.prog, part.binding, case, chosen) as each:
                    for i, vao, n in each:
                        vao.transform(buf, mode=moderngl.POINTS, vertices=n, buffer_offset=int(rows[i]) * part.stride)
                    return buf.read(size=total)

            raw = charged(self.renderer.budget, VERTEX, part.prog, case, draw)
            error = ctx.error
            if error != "GL_NO_ERROR":
                raise CaptureError(f"transform feedback failed in case {case.id}: {error}")
            words = np.frombuffer(raw, np.uint32).reshape(int(rows[-1]), part.stride // 4)
            as_float = words.view(np.float32).astype(np.float64)  # the usual case: one conversion
            for o, off in zip(part.outputs, part.offsets):
                cols = slice(off // 4, off // 4 + o.components)
                if o.name in DISTANCES:
                    for i in range(len(fed)):
                        distances[i][o.name] = as_float[rows[i] : rows[i + 1], cols]
                    continue
                if o.name == "gl_Position":
                    written = np.any(words[:, cols] != _SENTINEL, axis=1)
                    unwritten = [i for i in range(len(fed)) if not written[rows[i] : rows[i + 1]].any()]
                    if unwritten:
                        raise CaptureError(f"transform feedback wrote nothing in case {case.id}")
                kind = _dtype(o.gl_type)
                block = as_float[:, cols] if kind == "f4" else words[:, cols].view(kind).astype(np.float64)
                for i in range(len(fed)):
                    values[i][o.name] = block[rows[i] : rows[i + 1]]
        instances = [
            InstanceCapture(inst.solid, np.asarray(inst.model, np.float64), p, nrm, values[i], distances[i])
            for i, (inst, (p, nrm)) in enumerate(zip(case.instances, fed))
        ]
        return CaseCapture(case, instances)

    def release(self) -> None:
        for part in self._parts:
            part.prog.release()
        for buf in self._buffers.values():
            buf.release()
        self._parts, self._buffers = [], {}


def capture(
    renderer: Renderer,
    vertex: ShaderSource,
    binding: Binding,
    cases: Sequence[RenderCase],
    chosen: dict[str, str] | None = None,
) -> Capture:
    """What the vertex shader outputs for every instance of ``cases``, fed as a render feeds it
    (``binding`` and its calibrated choices). Never raises: a shader whose outputs cannot be
    captured gives ``cases=None`` and the reason, and the checker falls back to the images."""
    t0 = time.perf_counter()
    result = Capture()
    renderer.make_current()
    ctx = renderer.ctx
    _ = ctx.error  # an error left by earlier work is not this capture's
    program = None
    try:
        program = CaptureProgram(renderer, vertex, binding)
        result.outputs, result.notes = program.outputs, program.notes
        result.cases = {c.id: program.capture(c, chosen) for c in cases}
    except CaptureError as e:
        result.cases, result.reason = None, str(e)
    except RenderTooSlow:  # the student's shader is too slow: the check stops, not only the capture
        raise
    except Exception as e:  # a driver or binding surprise must not take the check down
        result.cases, result.reason = None, f"capture failed: {type(e).__name__}: {_text(str(e))}"
    finally:
        if program is not None:
            program.release()
        _ = ctx.error
    result.seconds = time.perf_counter() - t0
    return result
