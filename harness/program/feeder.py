"""The student's fragment shader on exact inputs: a vertex shader of the harness's own in place
of the student's.

The image of the whole pipeline mixes the stages: a wrong normal matrix shows as wrong
lighting. The vertex stage (``judge.vertex_stage``) names what each of the student's vertex
outputs holds; here a vertex shader is written that declares the very same outputs (names,
types, interface blocks with their block and instance names, explicit locations, ``flat`` and
``noperspective``, the same ``#version``) and writes into each the exact, correct value of its
meaning: a direction to the light unnormalized, so that interpolation is exact; a wrongly
transformed normal (or a position without M, a directional or mixed-space light vector) replaced
by the correct quantity in the space the other outputs use; ``gl_Position = P·V·M·p``. Linked
with the student's fragment shader, every render then judges the fragment stage alone.

The same program also draws a *probe* (``_harness_probe = 1``): a grid of small planar cells,
each with a chosen position, normal and distance, drawn straight to the screen, so that the
fragment shader's response can be sampled where the solids never go (faces turned away from
the light, large and small distances, directions far off the view axis). Cells are planar
patches with their screen x and y along tangents a, b with a × b = n, so that a normal rebuilt
from ``dFdx``/``dFdy`` of a position is the cell's normal.

:func:`surface` renders the harness's own G-buffer of a case (world position, normal and the
per-vertex Lambert cosine, interpolated) at the pixels the feeder's draws cover: the per-pixel
knowns of the term fit. This module takes plain data only (output name -> catalogue key): the
layer rule keeps ``judge`` out of ``program``.
"""

from __future__ import annotations

import functools
import hashlib
import math
import os
import re
import weakref
import zipfile
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path

import moderngl
import numpy as np

from harness.atomic import atomic_path
from harness.cachedir import MAX_CACHE_FILE, references_dir
from harness.program.binding import HARNESS_SCALE, Binding, Role, assign_roles
from harness.program.compile import prepare, supplied_version
from harness.program.introspect import inputs_of
from harness.program.render import Image, Renderer, Samples
from harness.safefile import open_regular
from harness.scene.suite import Camera, Instance, RenderCase
from harness.submission.glsl import Glsl, Variable, parse
from harness.submission.source import ShaderSource

PREFIX = "_harness_"  # the harness's own names are written with it; own_prefix() picks another where a student uses it
# the harness's own inputs and the roles that feed them (binding.role_value)
OWN_ROLES: dict[str, Role] = {
    f"{PREFIX}position": Role("position", note="the harness's feeder"),
    f"{PREFIX}normal": Role("normal", note="the harness's feeder"),
    f"{PREFIX}screen": Role("zero", note="the probe's screen position; zero for a solid"),
    f"{PREFIX}M": Role("model", note="the harness's feeder"),
    f"{PREFIX}V": Role("view", note="the harness's feeder"),
    f"{PREFIX}P": Role("projection", note="the harness's feeder"),
    f"{PREFIX}NW": Role("normal_matrix", ("world",), "the harness's feeder"),
    f"{PREFIX}NV": Role("normal_matrix", ("view",), "the harness's feeder"),
    f"{PREFIX}eye": Role("camera_position", ("world",), "the harness's feeder"),
    f"{PREFIX}probe": Role("zero", note="1 while the probe is drawn"),
    f"{PREFIX}which": Role("zero", note="the G-buffer pass"),
}
PROBE_SWITCH = f"{PREFIX}probe"


def own_prefix(*texts: str) -> str:
    """The prefix of the names the harness writes beside a student's code: :data:`PREFIX`, or
    ``_harness1_``, ``_harness2_``, ... where a student's source holds it. A prefix that occurs
    nowhere in the student's text cannot begin any of the student's identifiers, so no name of
    the harness's can clash with one of theirs, whatever they chose."""
    prefix, n = PREFIX, 0
    while any(prefix in t for t in texts):
        n += 1
        prefix = f"_harness{n}_"
    return prefix


def _renamed(name: str, prefix: str) -> str:
    """A harness-written name or expression with :data:`PREFIX` replaced by ``prefix`` (never a
    student's text: that may hold PREFIX itself)."""
    return name if prefix == PREFIX else name.replace(PREFIX, prefix)


# ------------------------------------------------------------------ what each meaning is, in GLSL
# the locals every feeder's main() starts with (unused ones cost nothing: the compiler drops them)
_PROLOGUE = f"""    vec4 {PREFIX}xw4 = {PREFIX}M * vec4({PREFIX}position, 1.0);
    vec3 {PREFIX}xw = {PREFIX}xw4.xyz;
    vec3 {PREFIX}xv = ({PREFIX}V * {PREFIX}xw4).xyz;
    vec3 {PREFIX}nw = {PREFIX}NW * {PREFIX}normal;
    vec3 {PREFIX}nv = {PREFIX}NV * {PREFIX}normal;
    vec4 {PREFIX}clip = {PREFIX}P * {PREFIX}V * {PREFIX}M * vec4({PREFIX}position, 1.0);
    gl_Position = {PREFIX}probe == 1 ? vec4({PREFIX}screen, 0.0, 1.0) : {PREFIX}clip;
"""
_COSINE = f"max(0.0, dot(normalize({PREFIX}nw), normalize({PREFIX}eye - {PREFIX}xw)))"

# key -> (kind, components, GLSL, space): points, directions (3), colours, scalars
MEANINGS: dict[str, tuple[str, int, str, str | None]] = {
    "position.world": ("point", 3, f"{PREFIX}xw", "world"),
    "position.view": ("point", 3, f"{PREFIX}xv", "view"),
    "position.clip": ("point", 4, f"{PREFIX}clip", None),
    "position.ndc": ("point", 3, f"{PREFIX}clip.xyz / {PREFIX}clip.w", None),
    "distance.light": ("point", 1, f"length({PREFIX}eye - {PREFIX}xw)", None),
    "depth.view": ("point", 1, f"-{PREFIX}xv.z", "view"),
    "normal.world": ("direction", 3, f"{PREFIX}nw", "world"),
    "normal.view": ("direction", 3, f"{PREFIX}nv", "view"),
    "light.world": ("direction", 3, f"{PREFIX}eye - {PREFIX}xw", "world"),
    "light.view": ("direction", 3, f"-{PREFIX}xv", "view"),
    "light.world.negated": ("direction", 3, f"{PREFIX}xw - {PREFIX}eye", "world"),
    "light.view.negated": ("direction", 3, f"{PREFIX}xv", "view"),
    "colour.lambert": ("colour", 3, _COSINE, None),
    "cosine.lambert": ("colour", 1, _COSINE, None),
}
# wrong quantities a vertex stage can hand on -> the right one, in the space the others use
_REPLACED_BY = {
    "position.object": "position",
    "normal.object": "normal",
    "normal.world.M": "normal",
    "normal.view.VM": "normal",
    "normal.world.w1": "normal",
    "normal.view.w1": "normal",
    "normal.world.inverse": "normal",
    "normal.world.transpose": "normal",
    "normal.view.inverse": "normal",
    "normal.view.noM": "normal",
    "normal.world.negated": "normal",
    "normal.view.negated": "normal",
    "light.mixed.world-minus-view": "light",
    "light.mixed.view-minus-world": "light",
    "light.directional.world": "light",
    "light.directional.view": "light",
}


@dataclass(frozen=True)
class FeedOutput:
    """One output of the student's vertex shader and what it was identified as: plain data,
    so that this module needs nothing of the judge."""

    name: str  # as GL names it: "worldNormal", "VS_OUT.normal" (block name, not instance name)
    gl_type: str
    meaning: str | None  # a vertex-stage catalogue key ("normal.world", "constant", ...); None: unidentified
    interpolation: str = "smooth"  # flat / noperspective as declared
    normalized: bool = False  # a direction the student normalized per vertex
    scale: tuple[float, ...] | None = (
        None  # colour: factor per channel (of c_d E_L/π, or of the cosine); constant: value
    )
    w: float | None = None  # a vec4 output holding a 3-vector: its w where it is the same everywhere
    why: str = ""  # unidentified: what it came closest to, in words


@dataclass(frozen=True)
class Written:
    """What the feeder writes into one output."""

    name: str
    meaning: str  # the key written
    glsl: str  # the expression
    replaced: str | None = None  # the identified key, where it was a wrong quantity replaced by `meaning`
    note: str = ""


# ------------------------------------------------------------------ the student's declarations
_QUALIFIER_WORDS = ("flat", "noperspective", "smooth", "centroid", "sample", "invariant", "precise")


@dataclass
class _Declaration:
    names: list[str]  # GL names of what it declares: "x", or "Block.member" for each member
    text: str  # the feeder's declaration
    targets: dict[str, str]  # GL name -> the lvalue the feeder assigns
    types: dict[str, str]  # GL name -> declared type
    location: int | None = None  # its explicit location (a block's own)


def _layout(items: Sequence[tuple[str, str | None]]) -> str:
    """``layout(location = N[, component = K])`` of a declaration as preprocessed; "" where none."""
    kept = []
    for key, value in items:
        if key in ("location", "component"):
            if value is None or not value.isdigit():
                raise ValueError(f"layout({key} = {value}): not a number the harness can read")
            kept.append(f"{key} = {value}")
    return f"layout({', '.join(kept)}) " if kept else ""


def _location(items: Sequence[tuple[str, str | None]]) -> int | None:
    found = [v for k, v in items if k == "location"]
    return int(found[-1]) if found and found[-1] is not None and found[-1].isdigit() else None


def _declarations(g: Glsl, legacy: bool = False) -> list[_Declaration]:
    """Every output the vertex shader declares (its parse: macros expanded), rewritten for the
    feeder; ``legacy`` (GLSL 1.10/1.20): ``varying``, without interpolation qualifiers."""
    out = "varying" if legacy else "out"
    words = tuple(w for w in _QUALIFIER_WORDS if not (legacy and w in ("flat", "noperspective", "smooth")))

    def _quals(qualifiers: Sequence[str]) -> str:
        return "".join(w + " " for w in qualifiers if w in words)

    found: list[_Declaration] = []
    blocks: dict[str, list[Variable]] = {}
    for v in g.outputs:
        if v.block is None:
            found.append(
                _Declaration(
                    [v.name],
                    f"{_layout(v.layout)}{_quals(v.qualifiers)}{out} {v.gl_type} {v.declarator}{v.array};",
                    {v.name: v.name},
                    {v.name: v.gl_type},
                    _location(v.layout),
                )
            )
            continue
        if v.block.startswith("gl_"):
            continue  # a redeclared gl_PerVertex: the feeder writes gl_Position itself
        if v.block_array:
            raise ValueError(f"{v.block}: an array of interface blocks is not supported")
        if v.block not in blocks:
            blocks[v.block] = []
            found.append(_Declaration([], v.block, {}, {}))  # filled below, in source order
        blocks[v.block].append(v)
    for d in found:
        members = blocks.get(d.text) if not d.names else None
        if not members:
            continue
        first = members[0]
        lines = [f"{_layout(first.block_layout)}{_quals(first.block_qualifiers)}{out} {first.block} {{"]
        for m in members:
            member = f"{_layout(m.member_layout)}{_quals(m.member_qualifiers)}{m.gl_type} {m.declarator}{m.array};"
            lines.append(f"    {member}")
            d.names.append(m.name)
            d.targets[m.name] = m.lvalue
            d.types[m.name] = m.gl_type
        lines.append(f"}}{' ' + first.instance if first.instance else ''};")
        d.text, d.location = "\n".join(lines), _location(first.block_layout)
    return found


# ------------------------------------------------------------------ expressions
def _float(v: float) -> str:
    s = f"{float(v):.9g}"
    return s if any(ch in s for ch in ".en") else s + ".0"


def _vector(values: Sequence[float], n: int, integer: bool = False) -> str:
    vals = list(values)[:n] + [0.0] * max(0, n - len(values))
    if integer:
        parts = [str(int(round(v))) for v in vals]
        return parts[0] if n == 1 else f"ivec{n}({', '.join(parts)})"
    parts = [_float(v) for v in vals]
    return parts[0] if n == 1 else f"vec{n}({', '.join(parts)})"


def _components(gl_type: str) -> int | None:
    if gl_type in ("float", "int", "uint", "bool"):
        return 1
    m = re.fullmatch(r"[iub]?vec([234])", gl_type)
    return int(m.group(1)) if m else None


def _space_of_others(outputs: Sequence[FeedOutput]) -> str:
    """The space a replaced quantity is written in: that of the outputs identified as right
    positions, else normals, else light directions; world where none says."""
    for prefix in ("position.", "normal.", "light.", "depth."):
        spaces = {MEANINGS[o.meaning][3] for o in outputs if o.meaning in MEANINGS and o.meaning.startswith(prefix)}
        spaces.discard(None)
        if len(spaces) == 1:
            return spaces.pop()
        if spaces:
            return "world"
    return "world"


def _written(o: FeedOutput, space: str) -> Written:
    """The feeder's value for one identified output: raises ValueError (the reason) where it has none."""
    comps = _components(o.gl_type)
    if comps is None:
        raise ValueError(f"{o.name}: a {o.gl_type} output, which the feeder cannot write")
    integer = o.gl_type.startswith(("int", "uint", "ivec", "uvec"))
    if o.meaning == "constant":
        value = tuple(o.scale or ())
        if not value:
            raise ValueError(f"{o.name}: a constant without its value")
        return Written(o.name, "constant", _vector(value, comps, integer))
    key, replaced = o.meaning, None
    if key in _REPLACED_BY:
        replaced, key = key, f"{_REPLACED_BY[key]}.{space}"
    if key not in MEANINGS:
        raise ValueError(f"{o.name}: identified as {o.meaning!r}, which the feeder has no expression for")
    kind, width, glsl, _ = MEANINGS[key]
    note = ""
    if kind == "direction" and key.startswith("normal.") and o.normalized:
        glsl = f"normalize({glsl})"  # as the student: a face's normal is the same at its vertices
    elif kind == "direction" and o.normalized:
        note = "normalized per vertex by the student; written unnormalized, so that interpolation is exact"
    if kind == "colour":
        factor = np.asarray(o.scale if o.scale else (1.0,) * width, float)
        if key == "colour.lambert":
            factor = factor * HARNESS_SCALE
        glsl = f"{_vector(factor, width)} * {glsl}"
    if integer:
        raise ValueError(f"{o.name}: an integer output identified as {key}")
    if comps == width:
        return Written(o.name, key, glsl, replaced, note)
    if comps == 4 and width == 3:
        w = o.w if o.w is not None else (1.0 if kind == "point" else 0.0)
        if o.w is None:
            note = (note + "; " if note else "") + f"its w varies in the student's output: written as {_float(w)}"
        return Written(o.name, key, f"vec4({glsl}, {_float(w)})", replaced, note)
    raise ValueError(f"{o.name}: a {o.gl_type} output identified as {key} ({width} components)")


# ------------------------------------------------------------------ the program
def _fragment_reads(g: Glsl) -> tuple[set[str], set[int]]:
    """GL names (``Block.member`` for a block's members) and locations of the fragment shader's inputs."""
    names: set[str] = set()
    locations: set[int] = set()
    for v in g.inputs:
        names.add(v.name)
        loc = _location(v.block_layout if v.block else v.layout)
        if loc is not None:
            locations.add(loc)
    return names, locations


@dataclass
class Feeder:
    """The harness's vertex shader linked with the student's fragment shader."""

    renderer: Renderer
    program: moderngl.Program
    binding: Binding
    vertex_text: str
    written: list[Written]
    space: str  # world / view: where replaced quantities were written
    notes: list[str] = field(default_factory=list)
    prefix: str = PREFIX  # of the harness's own names in this program (own_prefix)

    def render(self, case: RenderCase) -> Image:
        """One case, the fragment shader on exact inputs (the solids as a render draws them)."""
        return self.renderer.render(self.program, self.binding, case)

    def render_at(self, case: RenderCase, rows: np.ndarray, cols: np.ndarray) -> Samples:
        """:meth:`render` at some pixels only (rows top-down)."""
        return self.renderer.render_at(self.program, self.binding, case, rows, cols)

    def render_probe(self, probe: Probe, values: dict | None = None) -> Samples:
        """The probe at its own pixels; ``values``: uniforms set to these instead of their roles'."""
        arrays = {_renamed(k, self.prefix): v for k, v in probe.arrays.items()}
        return self.renderer.render_arrays(  # type: ignore[return-value]  # read at ``at``: Samples
            self.program,
            self.binding,
            probe.case,
            arrays,
            extra={**(values or {}), _renamed(PROBE_SWITCH, self.prefix): 1},
            at=(probe.rows, probe.cols),
        )

    @property
    def normals_unit(self) -> bool:
        """Whether no normal reaches the fragment shader with a length other than 1: every
        normal written is normalized per vertex, or none is written (rebuilt from dFdx)."""
        return all(w.glsl.startswith("normalize(") for w in self.written if w.meaning.startswith("normal."))

    def release(self) -> None:
        self.program.release()


def build_feeder(
    renderer: Renderer,
    vertex: ShaderSource,
    fragment: ShaderSource,
    outputs: Sequence[FeedOutput],
    binding: Binding,
) -> tuple[Feeder | None, str]:
    """The feeder for ``vertex``'s outputs as identified (``outputs``), linked with ``fragment``
    and bound with the student's ``binding`` (roles and calibrated choices of the fragment's
    inputs). Returns (feeder, "") or (None, why): an output the fragment shader reads that was
    not identified, a declaration the feeder cannot reproduce, a link error."""
    try:
        text, written, space, notes = feeder_source(vertex, fragment, outputs)
    except ValueError as e:
        return None, str(e)
    renderer.make_current()
    ctx = renderer.ctx
    try:
        prog = ctx.program(vertex_shader=text, fragment_shader=prepare(fragment, "fragment").text)
    except moderngl.Error as e:
        return None, "the fragment shader does not link with the harness's vertex shader: " + " ".join(str(e).split())[
            :400
        ]
    prefix = own_prefix(prepare(vertex, "vertex").text, prepare(fragment, "fragment").text)
    own_roles = {_renamed(k, prefix): r for k, r in OWN_ROLES.items()}
    try:
        inputs = inputs_of(prog)
        roles: dict[str, Role] = {}
        fresh = None
        for inp in inputs:
            if inp.name in own_roles:
                roles[inp.name] = own_roles[inp.name]
            elif inp.name in binding.roles:
                roles[inp.name] = binding.roles[inp.name]
            else:
                fresh = fresh or assign_roles(inputs)
                roles[inp.name] = fresh.roles[inp.name]
                notes.append(f"{inp.name}: not an input of the student's program; fed as {roles[inp.name].role}")
        chosen = {k: v for k, v in binding.chosen.items() if k in roles}
        own = Binding(inputs, roles, [], chosen)
    except Exception:
        prog.release()
        raise
    return Feeder(renderer, prog, own, text, written, space, notes, prefix), ""


def feeder_source(
    vertex: ShaderSource, fragment: ShaderSource, outputs: Sequence[FeedOutput]
) -> tuple[str, list[Written], str, list[str]]:
    """The feeder's GLSL, what it writes into each output, the space of replaced quantities and
    notes; raises ValueError with the reason where no feeder can be written."""
    text = prepare(vertex, "vertex").text
    prefix = own_prefix(text, prepare(fragment, "fragment").text)
    g = parse(vertex, "vertex")
    number = g.version if g.version is not None else f"{supplied_version(vertex, 'vertex')} core"
    version = f"#version {number}"
    extensions = g.extensions
    digits = number.split()[0] if number.split() else ""
    legacy = digits.isdigit() and int(digits) < 130 and "es" not in number.split()  # GLSL 1.10/1.20
    decls = _declarations(g, legacy)
    by_name = {o.name: o for o in outputs}
    reads, read_locations = _fragment_reads(parse(fragment, "fragment"))
    space = _space_of_others([o for o in outputs if o.meaning])
    written: list[Written] = []
    notes: list[str] = []
    lines, assigns = [], []
    for d in decls:
        lines.append(d.text)
        for gl in d.names:
            o = by_name.get(gl)
            read = gl in reads or (d.location is not None and d.location in read_locations)
            if o is None or o.meaning is None:
                if read:
                    why = f" (closest: {o.why})" if o is not None and o.why else ""
                    what = "was not identified" if o is not None else "was not captured"
                    raise ValueError(f"{gl} {what}{why}: the fragment shader reads it, so it cannot be fed exactly")
                notes.append(f"{gl}: not read by the fragment shader; left unwritten")
                continue
            if d.types[gl] != o.gl_type:
                raise ValueError(f"{gl}: declared {d.types[gl]}, but GL reports {o.gl_type}")
            w = _written(o, space)
            w = replace(w, glsl=_renamed(w.glsl, prefix))
            written.append(w)
            assigns.append(f"    {d.targets[gl]} = {w.glsl};")
            if w.note:
                notes.append(f"{gl}: {w.note}")
    declared = {g for d in decls for g in d.names}
    missing = [o.name for o in outputs if o.name not in declared and o.name in reads]
    if missing:
        raise ValueError(f"cannot find the declaration of {', '.join(missing)} in the vertex shader's source")
    notes += [
        f"{o.name}: declared where the harness cannot see it; not fed"
        for o in outputs
        if o.name not in declared and o.name not in reads
    ]
    attribute = "attribute" if legacy else "in"
    own = [
        f"{attribute} vec3 {PREFIX}position;",
        f"{attribute} vec3 {PREFIX}normal;",
        f"{attribute} vec2 {PREFIX}screen;",
        f"uniform mat4 {PREFIX}M;",
        f"uniform mat4 {PREFIX}V;",
        f"uniform mat4 {PREFIX}P;",
        f"uniform mat3 {PREFIX}NW;",
        f"uniform mat3 {PREFIX}NV;",
        f"uniform vec3 {PREFIX}eye;",
        f"uniform int {PREFIX}probe;",
    ]
    header = [version, *extensions, *(_renamed(h, prefix) for h in own)]
    prologue = _renamed(_PROLOGUE.rstrip("\n"), prefix)
    source = "\n".join([*header, *lines, "void main()", "{", prologue, *assigns, "}", ""])
    return source, written, space, notes


# ------------------------------------------------------------------ the probe
PROBE_CELL = 8  # pixels per cell side: even, so that no 2x2 derivative quad straddles two cells
PROBE_SIZE = (512, 256)
# two pixels per cell, one in each of its triangles (u > v and u < v), offsets within the cell
PROBE_PIXELS = ((2, 5), (5, 2))


@dataclass
class Probe:
    """A grid of planar cells with chosen positions and normals, and what is known at each
    sampled pixel (world space; the light is at the probe camera's eye)."""

    case: RenderCase
    arrays: dict[str, np.ndarray]  # attribute -> (6 cells, c) per-vertex data
    rows: np.ndarray  # (S,) pixel rows (top-down) of the samples
    cols: np.ndarray
    x: np.ndarray  # (S, 3) world position at the pixel centre
    n: np.ndarray  # (S, 3) unit normal
    eye: np.ndarray  # (3,)
    target: np.ndarray
    gouraud: np.ndarray  # (S,) the per-vertex Lambert cosine as the rasterizer interpolates it


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _cosine(n: np.ndarray, x: np.ndarray, eye: np.ndarray) -> np.ndarray:
    return np.maximum(0.0, np.sum(_unit(n) * _unit(eye - x), axis=-1))


@functools.cache
def make_probe(seed: int = 3) -> Probe:
    """The probe: positions spread over a 55° cone in front of an off-axis camera at distances
    0.5 to 8, normals at every angle to the light (12 % turned away, 20 % within 15° of it, for
    the specular lobes), each cell a patch 10 % of its distance across. Made once per process
    (4 ms; every student's is the same), its arrays read-only."""
    W, H = PROBE_SIZE
    nx, ny = W // PROBE_CELL, H // PROBE_CELL
    k = nx * ny
    rng = np.random.default_rng(seed)
    camera = Camera((1.2, 0.8, 3.0), (0.1, -0.1, 0.2), (0.0, 1.0, 0.0), 50.0, 0.05, 50.0)
    eye, target = np.array(camera.eye), np.array(camera.target)
    axis = _unit(target - eye)
    # directions from the eye, uniform over a cone of 55°
    cos_max = math.cos(math.radians(55.0))
    ct = 1.0 - rng.random(k) * (1.0 - cos_max)
    phi = rng.random(k) * 2 * math.pi
    t1 = _unit(np.cross(axis, [0.0, 1.0, 0.0]))
    t2 = np.cross(t1, axis)
    st = np.sqrt(1 - ct**2)
    u = ct[:, None] * axis + st[:, None] * (np.cos(phi)[:, None] * t1 + np.sin(phi)[:, None] * t2)
    r = np.exp(rng.uniform(math.log(0.5), math.log(8.0), k))
    centre = eye + r[:, None] * u
    l = -u
    kind = rng.random(k)
    c = np.where(
        kind < 0.12,
        rng.uniform(-1.0, -0.05, k),
        np.where(kind < 0.32, np.cos(np.radians(rng.uniform(0.0, 15.0, k))), rng.uniform(0.02, 1.0, k)),
    )
    helper = _unit(np.cross(l, rng.normal(size=(k, 3))))
    n = c[:, None] * l + np.sqrt(1 - c**2)[:, None] * helper
    n = _unit(n)
    a = _unit(np.cross(n, rng.normal(size=(k, 3))))
    b = np.cross(n, a)  # a × b = n
    half = 0.05 * r  # half the cell's side
    # corners (u, v) in {0, 1}^2; two triangles (00, 10, 11) and (00, 11, 01)
    corners = {(i, j): centre + half[:, None] * ((2 * i - 1) * a + (2 * j - 1) * b) for i in (0, 1) for j in (0, 1)}
    gx, gy = np.meshgrid(np.arange(nx), np.arange(ny))
    gx, gy = gx.ravel(), gy.ravel()
    x0, y0 = -1 + 2 * gx * PROBE_CELL / W, -1 + 2 * gy * PROBE_CELL / H
    dx, dy = 2 * PROBE_CELL / W, 2 * PROBE_CELL / H
    order = [(0, 0), (1, 0), (1, 1), (0, 0), (1, 1), (0, 1)]
    pos = np.stack([corners[o] for o in order], axis=1).reshape(-1, 3)
    scr = np.stack([np.stack([x0 + i * dx, y0 + j * dy], axis=1) for i, j in order], axis=1).reshape(-1, 2)
    nrm = np.repeat(n, 6, axis=0)
    arrays = {
        f"{PREFIX}position": pos.astype(np.float32),
        f"{PREFIX}normal": nrm.astype(np.float32),
        f"{PREFIX}screen": scr.astype(np.float32),
    }
    # the samples: float32 positions as fed, interpolated affinely (w = 1)
    fed = {o: corners[o].astype(np.float32).astype(np.float64) for o in corners}
    n64 = nrm[::6].astype(np.float32).astype(np.float64)
    per_vertex = {o: _cosine(n64, fed[o], eye) for o in fed}
    rows, cols, xs, ns, gs = [], [], [], [], []
    for ox, oy in PROBE_PIXELS:
        uu, vv = (ox + 0.5) / PROBE_CELL, (oy + 0.5) / PROBE_CELL
        x = fed[(0, 0)] + uu * (fed[(1, 0)] - fed[(0, 0)]) + vv * (fed[(0, 1)] - fed[(0, 0)])
        f00, f10, f01, f11 = (per_vertex[o] for o in ((0, 0), (1, 0), (0, 1), (1, 1)))
        g = f00 + uu * (f10 - f00) + vv * (f11 - f10) if uu >= vv else f00 + uu * (f11 - f01) + vv * (f01 - f00)
        px, py = gx * PROBE_CELL + ox, gy * PROBE_CELL + oy
        rows.append(H - 1 - py)
        cols.append(px)
        xs.append(x)
        ns.append(n64)
        gs.append(g)
    case = RenderCase(
        "probe", "the fragment shader on chosen inputs", "probe", 0, W, H, camera, (Instance("cube", np.eye(4)),)
    )
    probe = Probe(
        case,
        arrays,
        np.concatenate(rows),
        np.concatenate(cols),
        np.concatenate(xs),
        _unit(np.concatenate(ns)),
        eye,
        target,
        np.concatenate(gs),
    )
    for a in (*arrays.values(), probe.rows, probe.cols, probe.x, probe.n, eye, target, probe.gouraud):
        a.flags.writeable = False
    return probe


# ------------------------------------------------------------------ the harness's G-buffer
_SURFACE_VS = f"""#version 330 core
in vec3 {PREFIX}position;
in vec3 {PREFIX}normal;
uniform mat4 {PREFIX}M;
uniform mat4 {PREFIX}V;
uniform mat4 {PREFIX}P;
uniform mat3 {PREFIX}NW;
uniform vec3 {PREFIX}eye;
out vec3 {PREFIX}x;
out vec3 {PREFIX}n;
out float {PREFIX}g;
void main()
{{
    vec3 {PREFIX}xw = ({PREFIX}M * vec4({PREFIX}position, 1.0)).xyz;
    vec3 {PREFIX}nw = {PREFIX}NW * {PREFIX}normal;
    {PREFIX}x = {PREFIX}xw;
    {PREFIX}n = {PREFIX}nw;
    {PREFIX}g = {_COSINE};
    gl_Position = {PREFIX}P * {PREFIX}V * {PREFIX}M * vec4({PREFIX}position, 1.0);
}}
"""
_SURFACE_FS = f"""#version 330 core
in vec3 {PREFIX}x;
in vec3 {PREFIX}n;
in float {PREFIX}g;
uniform int {PREFIX}which;
out vec4 {PREFIX}out;
void main()
{{
    {PREFIX}out = {PREFIX}which == 0 ? vec4({PREFIX}x, 1.0)
        : {PREFIX}which == 1 ? vec4({PREFIX}n, 1.0) : vec4({PREFIX}g, 0.0, 0.0, 1.0);
}}
"""
SURFACE_SAMPLES = 400  # pixels per case the term fit reads: spread over the inner pixels of every face


@dataclass
class Surface:
    """What the harness knows at sampled pixels of a case, as its own draw of the solids covers them."""

    coverage: np.ndarray  # (H, W) bool
    rows: np.ndarray  # (S,) sampled inner pixels: their 3x3 neighbourhood is one face
    cols: np.ndarray
    x: np.ndarray  # (S, 3) world position
    n: np.ndarray  # (S, 3) unit world normal
    n_length: np.ndarray  # (S,) |M^-T n| before normalizing (the fed normal's length)
    gouraud: np.ndarray  # (S,) the per-vertex Lambert cosine, interpolated


_SURFACES: weakref.WeakKeyDictionary[Renderer, dict] = weakref.WeakKeyDictionary()


def _surface_program(renderer: Renderer) -> tuple[moderngl.Program, Binding]:
    held = _SURFACES.setdefault(renderer, {})
    if "program" not in held:
        prog = renderer.ctx.program(vertex_shader=_SURFACE_VS, fragment_shader=_SURFACE_FS)
        inputs = inputs_of(prog)
        held["program"] = (prog, Binding(inputs, {i.name: OWN_ROLES[i.name] for i in inputs}))
    return held["program"]


def surface(renderer: Renderer, case: RenderCase, samples: int = SURFACE_SAMPLES) -> Surface:
    """The harness's G-buffer of ``case`` at up to ``samples`` inner pixels (kept per renderer
    and case: the same for every student)."""
    held = _SURFACES.setdefault(renderer, {})
    key = (case.content_hash(), samples)
    if key in held:
        return held[key]
    stored = _surface_file(renderer, key)
    found = _read_surface(stored)
    if found is not None:
        held[key] = found
        return found
    prog, binding = _surface_program(renderer)
    x, n, g = (renderer.render(prog, binding, case, extra={f"{PREFIX}which": k}) for k in range(3))
    cov = x.coverage
    H, W = cov.shape
    # inner pixels: the 3x3 neighbourhood covered and of one face (one normal)
    nn = n.colour.astype(np.float64)
    pad = np.pad(nn, ((1, 1), (1, 1), (0, 0)), mode="edge")
    cpad = np.pad(cov, 1, constant_values=False)
    inner = cov.copy()
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            shifted = pad[1 + dy : 1 + dy + H, 1 + dx : 1 + dx + W]
            inner &= cpad[1 + dy : 1 + dy + H, 1 + dx : 1 + dx + W]
            inner &= np.all(np.abs(shifted - nn) <= 1e-6 * np.maximum(1.0, np.abs(nn)), axis=2)
    flat = np.flatnonzero(inner)
    if len(flat) > samples:
        flat = flat[np.linspace(0, len(flat) - 1, samples).round().astype(int)]
    rows, cols = np.divmod(flat, W)
    raw_n = nn[rows, cols]
    length = np.linalg.norm(raw_n, axis=1)
    found = Surface(
        cov,
        rows,
        cols,
        x.colour[rows, cols].astype(np.float64),
        raw_n / np.maximum(length, 1e-30)[:, None],
        length,
        g.colour[rows, cols, 0].astype(np.float64),
    )
    held[key] = found
    _write_surface(stored, found)
    return found


# ------------------------------------------------------------------ G-buffers kept on disk
# A G-buffer is the same for every student: the first check of a process would render three per
# shading case (about 0.1 s per case on llvmpipe) without them. Keyed by the case, the sampling,
# the renderer (rasterization may differ between drivers) and the G-buffer shaders.
def _surface_file(renderer: Renderer, key: tuple) -> Path:
    text = "\n".join(map(str, (*key, renderer.renderer, _SURFACE_VS, _SURFACE_FS)))
    return references_dir() / "surfaces" / f"{hashlib.sha256(text.encode()).hexdigest()[:32]}.npz"


def _read_surface(path: Path) -> Surface | None:
    """A kept G-buffer, only from a regular file (not a link, a FIFO or a device) of at most
    the cache's cap; None where there is none to use."""
    try:
        with open_regular(path) as f:
            if os.fstat(f.fileno()).st_size > MAX_CACHE_FILE:
                return None
            with np.load(f) as z:
                return Surface(*(z[k] for k in Surface.__dataclass_fields__))
    except (OSError, KeyError, ValueError, EOFError, zipfile.BadZipFile):  # missing, partial or from another version
        return None


def _write_surface(path: Path, found: Surface) -> None:
    try:
        with atomic_path(path, ".npz", own=True) as tmp:
            with open(tmp, "wb") as f:
                np.savez(f, **{k: getattr(found, k) for k in Surface.__dataclass_fields__})
    except OSError:  # a read-only cache: computed again next time
        pass
