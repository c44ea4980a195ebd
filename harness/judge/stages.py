"""Each stage of the student's pipeline judged on what it computes (issue 12): the vertex stage.

The checker calls :func:`vertex_evidence` once, after calibration: the vertex shader is
captured by transform feedback (:mod:`harness.program.capture`) on the rubric's diagnosis cases
and on the cases of the checks it decides, with the render's own inputs, and each output is
identified (:mod:`harness.judge.vertex_stage`). The rubric (:func:`harness.judge.rubric.grade`)
then takes from it, by family:

* ``geometry`` (transform): gl_Position against P·V·M·p at every vertex, exactly; which product
  it equals names the mistake;
* ``normals``: the normal output a correctly transformed normal (in world or view space, or in
  object space where M is left out of every output: the transform check's mistake), else its
  mistake code; a normal the fragment shader must normalize stays open to the images;
* a ``shading`` check that owns no mistake (model-matrix): the outputs follow M in every frame
  and instance captured, whatever its mistakes (those belong to transform).

Lambert, point light and radiometry are still judged by the images (the fragment stage on
exact inputs is to come). Where the vertex stage has a mistake of its own (family geometry or
normals), :meth:`VertexEvidence.explain` refits the diagnosis's lighting hypotheses on buffers
drawn the way the student's vertex shader draws (its gl_Position, its normal): what is left is
the fragment shader's. Correct under that vertex stage: the shading checks failed only as its
consequence and keep their points; one known mistake: its own check alone is charged; nothing
explains: they keep today's verdict (conservative); nothing of the shading visible: they are
left to the TA. Where capture fails, the images decide everything, as before, and the result
says so.
"""

from __future__ import annotations

import itertools
import math
import time
import weakref
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.judge.rubric_data import SHADED_FAMILIES, Rubric, RubricCheck, load_catalogue, load_rubric
from harness.judge.vertex_stage import CATALOGUE, OutputVerdict, VertexStage, identify
from harness.program.binding import Binding, assign_roles
from harness.program.capture import capture
from harness.program.introspect import inputs_of
from harness.program.render import Renderer
from harness.result import CheckResult, Diagnosis
from harness.scene.suite import RenderCase, Suite
from harness.submission.source import ShaderSource

if TYPE_CHECKING:
    from harness.judge.diagnosis import Diagnoser, Given
    from harness.program.capture import Capture
    from harness.program.render import Image

# the lighting fit under the student's vertex stage says something only where its shading is
# seen: this many one-face pixels over the diagnosis cases, this fraction of them lit by eq. (7)
MIN_PIXELS = 500
MIN_LIT = 0.2

# readings of the ambiguous inputs tried against the vertex outputs (settle_readings), at most
MAX_READINGS = 16
SETTLED_ROLES = ("light_position", "camera_position", "normal_matrix")
# meanings an unidentified output is fed as, at most (one fragment stage each, 0.15-0.25 s on
# llvmpipe; the three fixtures vx-* take the first): a failing check's cost stays bounded
MAX_MEANINGS = 3

# the codes of the vertex stage's mistakes that excuse the shading checks they make fail
FORGIVING_FAMILIES = ("geometry", "normals")

# ------------------------------------------------------------------ the student's vertex stage, redrawn
# The outputs of glsl/hypothesis.vert (so hypothesis.frag shows each), drawn with the student's
# own gl_Position: any product of P, V, M (each transposed or not), or a fixed matrix of its own.
REDRAW_VERT = """#version 330 core
in vec3 position;
in vec3 normal;
uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
uniform vec3 eye_world;
uniform ivec3 factors;  // gl_Position = F(x) F(y) F(z) p: 0 I, 1 P, 2 P^T, 3 V, 4 V^T, 5 M, 6 M^T
uniform int fixed_on;   // 1: own_matrix V M p, 2: own_matrix M p, 3: own_matrix p (a matrix of the student's own)
uniform mat4 own_matrix;
uniform int model_on;   // 0: the outputs leave M out (object space), as the student's do
out vec3 world_pos;
out vec3 view_pos;
out vec3 object_normal;
out vec3 model_normal;
out vec3 point_normal;
out vec3 world_normal;
out float vertex_lambert;

mat4 factor(int k) {
    if (k == 1) return projection;
    if (k == 2) return transpose(projection);
    if (k == 3) return view;
    if (k == 4) return transpose(view);
    if (k == 5) return model;
    if (k == 6) return transpose(model);
    return mat4(1.0);
}

void main() {
    mat4 M = model_on == 0 ? mat4(1.0) : model;
    vec4 p = vec4(position, 1.0);
    mat3 N = transpose(inverse(mat3(M)));
    world_pos = (M * p).xyz;
    view_pos = (view * M * p).xyz;
    object_normal = normal;
    model_normal = mat3(M) * normal;
    point_normal = (M * vec4(normal, 1.0)).xyz;
    world_normal = N * normal;
    vertex_lambert = max(dot(normalize(world_normal), normalize(eye_world - world_pos)), 0.0);
    if (fixed_on == 1) gl_Position = own_matrix * view * model * p;
    else if (fixed_on == 2) gl_Position = own_matrix * model * p;
    else if (fixed_on == 3) gl_Position = own_matrix * p;
    else gl_Position = factor(factors.x) * factor(factors.y) * factor(factors.z) * p;
}
"""
_FACTOR = {"P": 1, "Pᵀ": 2, "V": 3, "Vᵀ": 4, "M": 5, "Mᵀ": 6}
_FIXED_OF = {"V·M·p": 1, "M·p": 2, "p": 3}
# the hypothesis buffer (glsl/hypothesis.frag ``quantity``) each identified normal equals, as a
# world-space direction (V is a rotation: a view-space normal lights as its world twin), and its sign
_NORMAL_BUFFER = {
    "normal.world": ("world_normal", 1.0),
    "normal.view": ("world_normal", 1.0),
    "normal.object": ("object_normal", 1.0),
    "normal.view.noM": ("object_normal", 1.0),
    "normal.world.M": ("model_normal", 1.0),
    "normal.view.VM": ("model_normal", 1.0),
    "normal.world.w1": ("point_normal", 1.0),
    "normal.world.negated": ("world_normal", -1.0),
    "normal.view.negated": ("world_normal", -1.0),
}
_QUANTITY = {"world_pos": 0, "view_pos": 1, "object_normal": 2, "model_normal": 3, "point_normal": 4}
_QUANTITY |= {"world_normal": 5, "vertex_lambert": 6}
_PROGRAMS: weakref.WeakKeyDictionary[Renderer, tuple[Any, Binding]] = weakref.WeakKeyDictionary()


def _redraw_program(renderer: Renderer):
    if renderer not in _PROGRAMS:
        from harness.judge.diagnosis import GLSL
        from harness.program.compile import build_program

        prog = build_program(
            renderer.ctx,
            ShaderSource(REDRAW_VERT, "stages-redraw.vert"),
            ShaderSource.from_file(GLSL / "hypothesis.frag"),
        )
        zero = {n: "zero" for n in ("factors", "fixed_on", "own_matrix", "model_on", "quantity")}
        binding = assign_roles(inputs_of(prog), {"eye_world": "camera_position:world", **zero})
        _PROGRAMS[renderer] = (prog, binding)
    return _PROGRAMS[renderer]


@dataclass(frozen=True)
class Redraw:
    """How the harness redraws the student's vertex stage: gl_Position's product, M in the outputs
    or not, and which normal they hand on."""

    factors: tuple[int, int, int] = (1, 3, 5)
    fixed_on: int = 0
    fixed: tuple[float, ...] = ()  # column-major, as GL reads it
    model_on: int = 1
    normal: str = "world_normal"
    sign: float = 1.0
    words: str = ""
    per_vertex: bool = False  # a colour output: the Lambert-per-vertex buffer is drawn too

    def given(self, renderer: Renderer, normalized: bool = True) -> Given:
        from harness.judge.diagnosis import Given

        names = ("world_pos", self.normal) + (("vertex_lambert",) if self.per_vertex else ())
        extra = {"factors": self.factors, "fixed_on": self.fixed_on, "model_on": self.model_on}
        if self.fixed:
            extra["own_matrix"] = self.fixed

        def buffers(case: RenderCase) -> dict[str, np.ndarray]:
            prog, binding = _redraw_program(renderer)
            out: dict[str, np.ndarray] = {}
            for name in dict.fromkeys(names):
                im = renderer.render(prog, binding, case, extra={**extra, "quantity": _QUANTITY[name]})
                out[name] = im.colour.astype(np.float64)
                out["coverage"] = im.coverage
            V = case.view  # view_pos = V (M p): one render fewer
            out["view_pos"] = out["world_pos"] @ V[:3, :3].T + V[:3, 3]
            return out

        key = (self.factors, self.fixed_on, self.fixed, self.model_on, self.normal, self.per_vertex)
        return Given(key, buffers, self.normal, self.sign, normalized)


def redraw_of(stage: VertexStage) -> Redraw | None:
    """The vertex stage as the harness can redraw it, or None where it cannot (gl_Position or
    the normal not identified as anything it draws, M in some outputs and not in others)."""
    pos = stage.position
    if pos is None or not pos.identified or not pos.quantity:
        return None
    fixed_on, fixed, factors = 0, (), (1, 3, 5)
    if pos.quantity.startswith("product:K·"):
        fixed_on = _FIXED_OF.get(pos.quantity.removeprefix("product:K·"), 0)
        if not fixed_on or pos.fixed is None:
            return None
        fixed = tuple(float(x) for x in np.asarray(pos.fixed, np.float64).T.ravel())
    elif pos.quantity.startswith("product:"):
        tokens = pos.quantity.removeprefix("product:").split("·")[:-1]
        if any(t not in _FACTOR for t in tokens) or len(tokens) > 3:
            return None
        codes = [_FACTOR[t] for t in tokens] + [0] * (3 - len(tokens))
        factors = (codes[0], codes[1], codes[2])
    elif pos.quantity != "position.clip":  # scaled per vertex: interpolation the harness cannot redraw
        return None
    kept = ("position.world", "position.view", "position.object")
    positions = [o.quantity for o in stage.outputs if o.quantity in kept]
    if "position.object" in positions and len(set(positions)) > 1:
        return None
    model_on = 0 if positions and positions[0] == "position.object" else 1
    kinds = {o.quantity for o in stage.normals}
    if len(kinds) > 1:
        return None
    normal, sign = "world_normal", 1.0
    if kinds:
        found = _NORMAL_BUFFER.get(next(iter(kinds)))
        if found is None:
            return None
        normal, sign = found
        if model_on == 0:  # M left out everywhere: every normal buffer is the object normal
            if normal != "object_normal":
                return None
            normal = "world_normal"
    shown = [pos.meaning.split(":")[0]] + [f"{n.name} as {n.meaning}" for n in stage.normals]
    per_vertex = any(o.quantity in ("colour.lambert", "cosine.lambert") for o in stage.outputs)
    return Redraw(factors, fixed_on, fixed, model_on, normal, sign, "; ".join(shown), per_vertex)


# ------------------------------------------------------------------ clip and cull distances
CLIP_CODE = "clip-distance"  # diagnoses.toml; rubric.toml says which check owns it
# a position output without M beside a gl_Position with it: the light vector's spaces are mixed
POSITION_CODE = "mixed-spaces"


def clipped_words(capture: Capture | None) -> str:
    """What the captured clip and cull distances remove, in words; "" where they remove nothing
    (or none is written). Measured on llvmpipe (tests/test_capture.py): a clip distance below 0,
    NaN or infinite at a vertex clips, enabled or not; 0 and +0 keep the triangle."""
    if capture is None or not capture.ok:
        return ""
    clip = cull = triangles = 0
    cases: set[str] = set()
    for cid, cc in capture.cases.items():
        for inst in cc.instances:
            if not inst.distances:
                continue
            n = len(inst.positions) // 3
            triangles += n
            for name, values in inst.distances.items():
                bad = ~(np.isfinite(values[: 3 * n]) & (values[: 3 * n] >= 0.0))
                per = bad.reshape(n, 3, -1)
                hit = per.any(axis=(1, 2)) if name == "gl_ClipDistance" else per.all(axis=1).any(axis=1)
                if hit.any():
                    cases.add(cid)
                if name == "gl_ClipDistance":
                    clip += int(hit.sum())
                else:
                    cull += int(hit.sum())
    parts = []
    if clip:
        parts.append(f"gl_ClipDistance is below 0 (or not a number) at vertices of {clip} of {triangles} triangles")
    if cull:
        parts.append(f"gl_CullDistance is below 0 at all three vertices of {cull} of {triangles} triangles")
    if not parts:
        return ""
    return f"{' and '.join(parts)} in {len(cases)} cases: they are clipped or culled, wholly or in part"


# ------------------------------------------------------------------ decisions
@dataclass
class Decision:
    """A check decided by the vertex stage."""

    passed: bool
    why: str  # in words, for the result's notes
    diagnosis: Diagnosis | None = None  # where it fails
    # the images may still charge it, for what the vertex stage cannot see: a right normal
    # handed on unnormalized is right only if the fragment shader normalizes it
    open: bool = False


@dataclass
class ShadingUnderVertex:
    """The lighting hypotheses fitted under the student's own vertex stage."""

    given: str  # what was taken as the student's, in words
    visible: bool  # enough of the shading is seen to judge it
    explained: bool
    diagnosis: Diagnosis | None = None  # the fragment shader's mistake (None: eq. 7 explains)
    scale: list[float] | None = None  # the brightness eq. (7) fits under it, where it explains
    normalization: bool = False  # the normal taken unnormalized: explained, it is a mistake too

    @property
    def unseen(self) -> str:
        """Why the shading cannot be judged from the images, in words ("" where it can)."""
        if self.visible:
            return ""
        if self.given.startswith("your gl_Position"):
            return self.given
        return f"with your vertex shader as it is ({self.given}) too little of the shading is lit and visible"


def _diagnosis(code: str, evidence: list[str], score: float | None = None, message: str | None = None) -> Diagnosis:
    entry = load_catalogue().get(code)
    return Diagnosis(code, message or entry.message, entry.hint, [e for e in evidence if e], score)


@dataclass
class VertexEvidence:
    """What the vertex stage computes, and the rubric decisions it supports."""

    stage: VertexStage
    cases: tuple[str, ...]
    rubric: Rubric
    capture_seconds: float = 0.0
    capture: Capture | None = field(default=None, repr=False)  # what was captured: the fragment stage's feeder reads it
    notes: list[str] = field(default_factory=list)  # the grading's own notes (fallback, redraw)
    shading: ShadingUnderVertex | None = None  # set by explain()
    # unidentified outputs fed to the fragment shader as the quantity their use allows, under
    # which it computes eq. (7) (fed_as): name -> catalogue key; each is charged once, to the
    # check that owns its meaning (normals for a normal, point light for a position or light)
    fed_as: dict[str, str] = field(default_factory=dict)
    unidentified: dict[str, OutputVerdict] = field(default_factory=dict)  # fed_as's outputs as captured
    _clipped: str | None = field(default=None, repr=False)  # clipped's words, once asked

    @property
    def ok(self) -> bool:
        return self.stage.position is not None

    def note(self, text: str) -> None:
        if text not in self.notes:
            self.notes.append(text)

    @property
    def fallback(self) -> str:
        """Why the images decide every check, or "" where the vertex stage decides its own."""
        if self.ok:
            return ""
        why = self.stage.reason or "nothing captured"
        return f"the vertex stage could not be captured ({why}): every check is judged by the images"

    # ---------------------------------------------------------- what the outputs say
    @property
    def _positions(self) -> list[OutputVerdict]:
        keep = ("position.world", "position.view", "position.object")
        return [o for o in self.stage.outputs if o.quantity in keep]

    @property
    def model_left_out(self) -> bool:
        """M left out of every position output and of gl_Position: an object-space normal is then
        consistent, the pipeline drawn with M = I (transform's mistake, model-ignored). Where
        gl_Position applies M, an object-space output is a mistake of its own: the normal's
        (normals) or the position's (the direction to the light: point light)."""
        ps = self._positions
        pos = self.stage.position
        gl_without_m = pos is not None and "model-ignored" in pos.mistakes
        # no position output at all (a directional light needs none): gl_Position alone decides
        return gl_without_m and all(o.quantity == "position.object" for o in ps)

    @property
    def wrong_positions(self) -> list[OutputVerdict]:
        """Position outputs in object space beside a gl_Position that applies M: the fragment
        shader's direction to the (world-space) light is then made from the wrong point."""
        pos = self.stage.position
        if pos is None or not pos.correct:
            return []
        return [o for o in self._positions if o.quantity == "position.object"]

    def light_vector(self, check: RubricCheck) -> Decision | None:
        """A position handed on without M, charged to the check that owns the light vector
        (mixed-spaces: point light), once; None where the outputs give it no such mistake."""
        if POSITION_CODE not in check.codes:
            return None
        fed = self._fed_as_decision(("position.", "light."), "positions and directions to the light")
        if fed is not None:
            return fed
        wrong = self.wrong_positions
        if not wrong:
            return None
        o = wrong[0]
        evidence = [
            f"your vertex shader hands on {o.line()} (every vertex of {len(self.cases)} cases), "
            "while gl_Position applies M: the light at the camera is a world-space point"
        ]
        message = (
            f"The position handed on ({o.name}) is in object space (M not applied), so the direction to the light "
            "at the camera is made from a point in another coordinate system."
        )
        return Decision(False, o.line(), _diagnosis(POSITION_CODE, evidence, message=message))

    @property
    def wrong_normals(self) -> list[OutputVerdict]:
        return [
            n
            for n in self.stage.normals
            if n.correct is False and not (n.quantity == "normal.object" and self.model_left_out)
        ]

    @property
    def clipped(self) -> str:
        """What the vertex shader's gl_ClipDistance / gl_CullDistance remove, in words ("" where
        nothing): a triangle with a distance below 0 (or not a number) at a vertex is clipped,
        wholly or in part, one with a cull distance below 0 at all three vertices culled."""
        if self._clipped is None:
            self._clipped = clipped_words(self.capture)
        return self._clipped

    @property
    def codes(self) -> tuple[str, ...]:
        """The vertex stage's mistakes that make the shading checks fail as a consequence:
        gl_Position's, and the normal's (the families of :data:`FORGIVING_FAMILIES`)."""
        if not self.ok:
            return ()
        own = self.rubric.codes(*FORGIVING_FAMILIES)
        found = list(self.stage.position.mistakes) + [m for n in self.wrong_normals for m in n.mistakes]
        if self.clipped:
            found.append(CLIP_CODE)
        kept = [c for c in found if c in own] + ([POSITION_CODE] if self.wrong_positions else [])
        return tuple(dict.fromkeys(kept))

    @property
    def unnormalized_normal(self) -> bool:
        """A right normal handed on unnormalized: the fragment shader must normalize it."""
        ns = self.stage.normals
        return bool(ns) and not self.wrong_normals and any(n.normalized is False for n in ns)

    def transform(self) -> Decision | None:
        pos = self.stage.position
        if pos is None:
            return None
        if pos.correct and self.clipped:
            evidence = [f"your vertex shader's {pos.line()}, but {self.clipped} (transform feedback)"]
            return Decision(False, self.clipped, _diagnosis(CLIP_CODE, evidence))
        if pos.correct:
            return Decision(True, f"gl_Position is {pos.meaning} at every vertex captured")
        evidence = [f"your vertex shader's {pos.line()} (transform feedback, every vertex of {len(self.cases)} cases)"]
        if pos.mistakes:
            return Decision(False, pos.line(), _diagnosis(pos.mistakes[0], evidence))
        return Decision(False, pos.line())  # no known product: the images' diagnosis names it

    def _fed_as_decision(self, prefixes: tuple[str, ...], owner: str) -> Decision | None:
        """An unidentified output fed as ``fed_as`` says, charged to its meaning's check."""
        for o in self.unidentified.values():
            key = self.fed_as[o.name]
            if not key.startswith(prefixes):
                continue
            words = next((e.words for e in CATALOGUE if e.key == key), key)
            evidence = [
                f"your vertex shader hands on {o.line()} (every vertex of {len(self.cases)} cases)",
                f"fed {words} in its place, your fragment shader computes eq. (7) on exact inputs: only {o.name} "
                "is wrong",
            ]
            message = (
                f"{o.name} is none of the {owner} the harness knows (closest: {o.closest}); with {words} in its place "
                "your fragment shader computes eq. (7), so the mistake is in what your vertex shader hands on."
            )
            return Decision(False, o.line(), _diagnosis("unexplained", evidence, message=message))
        return None

    def normals(self) -> Decision | None:
        if not self.ok:
            return None
        fed = self._fed_as_decision(("normal.",), "normals")
        if fed is not None:
            return fed
        wrong = self.wrong_normals
        if wrong:
            n = wrong[0]
            code = n.mistakes[0] if n.mistakes else "unexplained"
            evidence = [f"your vertex shader hands on {n.line()} (every vertex of {len(self.cases)} cases)"]
            return Decision(False, n.line(), _diagnosis(code, evidence))
        right = [n for n in self.stage.normals if n.correct or n.quantity == "normal.object"]
        if right:
            return Decision(True, "; ".join(n.line() for n in right), open=any(n.normalized is False for n in right))
        gouraud = [o for o in self.stage.outputs if o.quantity in ("colour.lambert", "cosine.lambert")]
        if gouraud:  # eq. (7) per vertex equals the harness's only with the right normals
            return Decision(True, f"{gouraud[0].name}: Lambert per vertex with the right normals")
        return None  # no normal handed on (rebuilt in the fragment shader): the images decide

    def follows_model(self) -> Decision | None:
        """M followed in every frame and instance captured: gl_Position is a known product, or
        an output a known function of M (whatever its mistakes: they are transform's)."""
        if not self.ok:
            return None
        pos = self.stage.position
        if pos.identified:
            return Decision(True, f"gl_Position is {pos.meaning.split(':')[0]} in every frame and instance captured")
        moving = [o for o in self.stage.outputs if (o.quantity or "").startswith(("position.", "normal."))]
        if moving:
            return Decision(True, f"{moving[0].name} is {moving[0].meaning} in every frame and instance captured")
        return None

    def decision(self, check: RubricCheck) -> Decision | None:
        """The vertex stage's decision of a check, by its family; None: the images decide."""
        if check.family == "geometry":
            return self.transform()
        if check.family == "normals":
            return self.normals()
        if check.family == "shading" and not check.codes:
            return self.follows_model()
        if check.family == "shading":
            return self.light_vector(check)
        return None

    # ---------------------------------------------------------- an unidentified output, by its use
    def meanings(self) -> list[tuple[VertexEvidence, str, str]]:
        """Where one output (gl_Position identified) is unidentified, this evidence with it taken as
        each quantity its use allows, the closest kind first: (evidence, name, catalogue key)."""
        if not self.ok or not self.stage.position.identified:
            return []
        unknown = [o for o in self.stage.outputs if not o.identified]
        if len(unknown) != 1 or not unknown[0].gl_type.startswith("vec") or unknown[0].gl_type == "vec2":
            return []
        o = unknown[0]
        closest = next((e for e in CATALOGUE if e.words == o.closest), None)
        # a quantity another output already hands on is not this one's meaning; a direction's
        # kinds (normal, light) first where it came closest to a direction, the space of the
        # outputs identified as right first
        present = {(v.quantity or "").split(".")[0] for v in self.stage.outputs if v.identified}
        kinds = [k for k in ("normal", "light", "position") if k not in present]
        direction = closest is not None and closest.kind == "direction"
        kinds.sort(key=lambda k: (k == "position") == direction)
        right = [v.space for v in self.stage.outputs if v.identified and v.correct and v.space]
        spaces = (
            ["view", "world"] if (right[:1] or [closest.space if closest else None]) == ["view"] else ["world", "view"]
        )
        out = []
        for kind in kinds:
            for space in spaces:
                key = f"{kind}.{space}"
                entry = next(e for e in CATALOGUE if e.key == key)
                taken = replace(o, identified=True, meaning=entry.words, correct=True, quantity=key, space=space)
                stage = replace(self.stage, outputs=[taken if v is o else v for v in self.stage.outputs])
                taken_as = replace(self, stage=stage, fed_as={o.name: key}, unidentified={o.name: o})
                taken_as.notes = list(self.notes)
                out.append((taken_as, o.name, key))
        return out[:MAX_MEANINGS]

    # ---------------------------------------------------------- the shading, under this vertex stage
    def diagnose(
        self,
        diagnoser: Diagnoser,
        result: CheckResult,
        binding: Binding,
        images: dict[str, Image],
        vertex: ShaderSource | None,
    ) -> tuple[Diagnosis, bool]:
        """:func:`harness.judge.diagnosis.diagnose`, then the shading under this vertex stage
        (:meth:`explain`). Where the vertex stage's only mistake is its normal, and it can be
        redrawn, the lighting hypotheses are fitted once, under it: the normal's mistake is
        known exactly, and the normals diagnosis is the vertex stage's."""
        from harness.judge.diagnosis import diagnose

        normals = self.normals()
        known = normals is not None and not normals.passed and normals.diagnosis is not None
        if known and set(self.codes) <= set(self.rubric.codes("normals")):
            if not self._shading_fails(result):
                return normals.diagnosis, True  # nothing else fails: nothing else to explain
            if redraw_of(self.stage):
                self.explain(diagnoser, result, images)
                if self.shading is not None:
                    return normals.diagnosis, True
        diagnosis, explained = diagnose(diagnoser, result, binding, images, vertex)
        self.explain(diagnoser, result, images, diagnosis, explained)
        return diagnosis, explained

    def _shading_fails(self, result: CheckResult) -> bool:
        """A shading-family check the vertex stage does not decide (or leaves open) fails."""
        specs = {c.id: c for c in self.rubric.checks}
        shaded = self.rubric.ids(*SHADED_FAMILIES)
        for c in result.checks:
            if c.id in shaded and not c.passed and c.assessed and c.id in specs:
                d = self.decision(specs[c.id])
                if d is None or d.open:
                    return True
        return False

    def explain(
        self,
        diagnoser: Diagnoser,
        result: CheckResult,
        images: dict[str, Image],
        diagnosis: Diagnosis | None = None,
        explained: bool = False,
    ) -> None:
        """Fit the lighting hypotheses under the student's own vertex stage where it has a
        mistake of its own (or hands on a normal the fragment shader must normalize and the
        plain diagnosis explains nothing), so that the rubric charges only the fragment
        shader's mistakes to the shading checks."""
        if self.shading is not None or not self.ok or diagnoser is None or not self._shading_fails(result):
            return  # fitted already, nothing captured, or nothing left to explain
        pos = self.stage.position
        if not pos.correct and not any(images[c.id].coverage.any() for c in diagnoser.cases):
            self.shading = ShadingUnderVertex("your gl_Position draws nothing in any case", False, False)
            self.note("your gl_Position draws nothing in any case: the shading cannot be seen")
            return
        if self.codes:
            redraw = redraw_of(self.stage)
            if redraw is None:
                self.note(
                    "the harness cannot redraw your vertex stage (its gl_Position or normal is not one it "
                    "can draw): the shading checks are judged by the images as they are"
                )
                return
            given, words = redraw.given(diagnoser.renderer), redraw.words
        elif self.unnormalized_normal and not explained:
            # a right normal the fragment shader may forget to normalize, beside another mistake
            from harness.judge.diagnosis import Given

            given = Given(("unnormalized",), diagnoser.buffers, "world_normal", 1.0, False, shared=True)
            s = self._fit(diagnoser, images, given, "your normal as handed on, left unnormalized")
            if s.visible and s.explained:
                s.normalization = True
                self.shading = s
                what = s.diagnosis.code if s.diagnosis else "that alone"
                self.note(f"the shading is explained by {what} with your normal left unnormalized")
            return
        else:
            return
        self.shading = self._fit(diagnoser, images, given, words)
        s = self.shading
        if not s.visible:
            self.note(f"under your vertex stage ({words}) too little of the shading is visible to judge it")
        elif s.explained:
            what = s.diagnosis.code if s.diagnosis else "eq. (7) as written"
            self.note(f"under your vertex stage ({words}) the shading is explained by {what}")
        else:
            self.note(f"under your vertex stage ({words}) no known mistake explains the shading")

    def _fit(self, diagnoser: Diagnoser, images: dict[str, Image], given: Given, words: str) -> ShadingUnderVertex:
        suite = diagnoser.suite
        diagnoser.fit_lights(images, given)
        hyps = diagnoser.lighting(images, suite.threshold("shading_tolerance"), given)
        correct = next((h for h in hyps if h.code == "correct"), None)
        if correct is None or correct.pixels < MIN_PIXELS or correct.lit < MIN_LIT:
            return ShadingUnderVertex(words, False, False)
        wrong = [h for h in hyps if h.code != "correct"]
        limit = suite.threshold("explain_shading")
        head = f"with your vertex stage taken as it is ({words})"
        if correct.score <= limit and not (wrong and wrong[0].score < correct.score):
            return ShadingUnderVertex(words, True, True, None, list(correct.scale) if correct.scale else None)
        if wrong and wrong[0].score <= limit:
            best = wrong[0]
            evidence = [
                f"{head}, a render with this mistake leaves {best.score:.2%} of pixels unexplained "
                f"(eq. 7 as written: {correct.score:.2%})"
            ]
            if best.code == "light-position":
                evidence.append(
                    "best-fitting fixed light position: "
                    + np.array2string(diagnoser.fitted_light, precision=1, separator=", ")
                )
            found = _diagnosis(best.code, evidence, best.score)
            found.scale = list(best.scale) if best.scale else None
            return ShadingUnderVertex(words, True, True, found, found.scale)
        closest = wrong[0] if wrong else None
        evidence = [
            f"{head}, the shading still differs from eq. (7): {correct.score:.2%} of pixels unexplained",
            f"closest known mistake: {closest.code} ({closest.score:.2%} of pixels unexplained)" if closest else "",
        ]
        return ShadingUnderVertex(words, True, False, _diagnosis("unexplained", evidence, correct.score))

    # ---------------------------------------------------------- the result's record
    def to_json(self, decided: dict[str, Decision] | None = None) -> dict[str, Any]:
        st = self.stage
        out: dict[str, Any] = {
            "cases": list(self.cases),
            "position": _verdict_json(st.position, len(self.cases)) if st.position else None,
            "outputs": [_verdict_json(self.unidentified.get(v.name, v), len(self.cases)) for v in st.outputs],
            "notes": list(st.notes) + list(self.notes),
            "fallback": self.fallback,
            "seconds": round(self.capture_seconds + st.seconds, 4),
        }
        if decided:
            out["decides"] = {k: {"passed": d.passed, "why": d.why} for k, d in decided.items()}
        if self.fed_as:
            out["fed_as"] = dict(self.fed_as)
        if self.shading is not None:
            s = self.shading
            out["shading"] = {
                "given": s.given,
                "visible": s.visible,
                "explained": s.explained,
                "code": s.diagnosis.code if s.diagnosis else None,
                "scale": s.scale,
            }
        return out


def _verdict_json(v: OutputVerdict, n_cases: int) -> dict[str, Any]:
    evidence = []
    if v.identified:
        evidence.append(f"equal at every vertex of the {n_cases} cases captured (largest deviation {v.residual:.1e})")
        if v.also:
            evidence.append("these cases cannot tell it from: " + "; ".join(v.also))
    else:
        evidence.append(f"closest: {v.closest}, off by {v.residual:.2g}")
        if v.cases_off:
            more = f" and {len(v.cases_off) - 6} more" if len(v.cases_off) > 6 else ""
            evidence.append("off in " + ", ".join(v.cases_off[:6]) + more)
    return {
        "name": v.name,
        "type": v.gl_type,
        "meaning": v.meaning if v.identified else f"unidentified (closest: {v.closest})",
        "correct": v.correct,
        "identified": v.identified,
        "quantity": v.quantity,
        "mistakes": list(v.mistakes),
        "normalized": v.normalized,
        "line": v.line(),
        "evidence": evidence,
    }


def capture_cases(suite: Suite) -> list[RenderCase]:
    """The rubric's diagnosis cases (non-uniform scale, translation, off-axis cameras: what the
    identification needs) and the cases of the checks the vertex stage decides, in suite order."""
    rubric = load_rubric(suite)
    wanted = set(rubric.diagnosis_cases)
    for check in rubric.checks:
        if check.family == "normals" or (check.family == "shading" and not check.codes):
            if check.cases != "all":
                wanted |= set(check.cases)
    return [c for c in suite.cases if c.id in wanted or c.group in wanted] or list(suite.cases)


def vertex_evidence(
    renderer: Renderer, vertex: ShaderSource, binding: Binding, suite: Suite, result: CheckResult | None = None
) -> VertexEvidence:
    """Capture and identify the vertex stage (the binding calibrated); recorded in
    ``result.stages["vertex"]``. Never raises: where capture fails the evidence says why, and
    every check falls back to the images."""
    rubric = load_rubric(suite)
    cases = capture_cases(suite)
    t0 = time.perf_counter()
    cap = capture(renderer, vertex, binding, cases)
    seconds = time.perf_counter() - t0
    try:
        stage = identify(cap)
    except Exception as e:  # an identification surprise must not take the check down
        stage = VertexStage(None, [], (), list(cap.notes), f"identification failed: {type(e).__name__}: {e}")
    evidence = VertexEvidence(stage, tuple(c.id for c in cases) if cap.ok else (), rubric, seconds, cap)
    if result is not None:
        result.stages["vertex"] = evidence.to_json()
    return evidence


def _misread(stage: VertexStage) -> tuple[int, int, int]:
    """(outputs unidentified, outputs wrong, spaces mixed): lower is a better reading. A reading
    that names every output (a known mistake included) beats one that leaves one unnamed;
    gl_Position counts; a normal and a light direction each right in a space of its own are mixed."""
    outputs = ([stage.position] if stage.position is not None else []) + list(stage.outputs)
    spaces = {o.space for o in stage.outputs if o.correct and o.space}
    return sum(not o.identified for o in outputs), sum(o.correct is False for o in outputs), max(len(spaces) - 1, 0)


def settle_readings(
    renderer: Renderer,
    vertex: ShaderSource,
    binding: Binding,
    suite: Suite,
    evidence: VertexEvidence,
    result: CheckResult | None = None,
) -> VertexEvidence:
    """Where calibration's reading of ambiguous inputs (a light position's space, a normal
    matrix's) leaves a vertex output wrong or unidentified, the reading under which the outputs
    are right: what the vertex shader computes decides what image error alone could not (a
    Processing-style eye-space ``lightPosition``). The better reading is adopted in
    ``binding.chosen`` and its evidence returned; else ``evidence`` as it was."""
    if not evidence.ok or _misread(evidence.stage) == (0, 0, 0):
        return evidence
    settled = _settle_ambiguous(renderer, vertex, binding, suite, evidence, result)
    if _misread(settled.stage) == (0, 0, 0):
        return settled
    return _settle_matrices(renderer, vertex, binding, suite, settled, result)


# matrices a name binds that another reading may fit: the factors each gives, in order tried
MATRIX_READINGS = {
    "view": frozenset("V"),
    "modelview": frozenset("VM"),
    "model": frozenset("M"),
    "mvp": frozenset("PVM"),
    "viewprojection": frozenset("PV"),
}


def _settle_matrices(
    renderer: Renderer,
    vertex: ShaderSource,
    binding: Binding,
    suite: Suite,
    evidence: VertexEvidence,
    result: CheckResult | None,
) -> VertexEvidence:
    """Where an output is wrong under the name-based reading of a matrix (a composite
    ``u_To_camera_space`` bound as the view matrix by its name), the other readings (view,
    model-view, model, MVP, view-projection) tried one matrix at a time: the one under which every
    output is identified and right is adopted, and said. A reading never gives a factor another
    active matrix already supplies (a model-view beside a model matrix would apply M twice), a
    bindings file's role is kept, and a stage left wrong under every reading keeps the name's (a
    forgotten M stays the student's: under view as model-view its object-space outputs are wrong)."""
    from harness.program.binding import Role

    named = [
        n
        for n, r in binding.roles.items()
        if r.role in MATRIX_READINGS and len(r.interpretations) == 1 and r.note.startswith("name")
    ]
    if not named:
        return evidence
    declared = _declared_matrices(vertex, binding)
    cases = capture_cases(suite)
    for name in named:
        current = binding.roles[name].role
        active = [MATRIX_READINGS.get(r.role, frozenset()) for n, r in binding.roles.items() if n != name]
        others = set().union(*active, *declared)
        for reading, factors in MATRIX_READINGS.items():
            # no factor of the reading may come from another matrix, active or only declared
            if reading == current or factors & others:
                continue
            trial = replace(binding, roles={**binding.roles, name: Role(reading, note=binding.roles[name].note)})
            cap = capture(renderer, vertex, trial, cases, dict(binding.chosen))
            if not cap.ok:
                continue
            stage = identify(cap)
            if stage.position is None or _misread(stage) != (0, 0, 0):
                continue
            words = f"{name} read as the {reading} matrix (by its name: {current}): under it every output is right"
            binding.roles[name] = Role(reading, note=f"name read as {current}; the vertex outputs read it as {reading}")
            settled = VertexEvidence(stage, evidence.cases, evidence.rubric, evidence.capture_seconds, cap)
            settled.notes = [*evidence.notes]
            settled.note(f"your inputs read as the vertex outputs make sense: {words}")
            if result is not None:
                result.stages["vertex"] = settled.to_json()
            return settled
    return evidence


def _declared_matrices(vertex: ShaderSource, binding: Binding) -> list[frozenset[str]]:
    """The factors named by the vertex shader's mat4 uniforms the program does not take as
    inputs (an inactive ``u_view`` beside ``u_model``: the student meant M, and forgot V), read
    from the front end's parse."""
    from harness.program.binding import matrix_role_of_name
    from harness.submission.glsl import parse

    out = []
    for v in parse(vertex, "vertex").uniforms:
        if not v.gl_type.startswith("mat4") or v.name in binding.roles or v.name.startswith("gl_"):
            continue
        role = matrix_role_of_name(v.declarator or v.name)
        if role in MATRIX_READINGS:
            out.append(MATRIX_READINGS[role])
    return out


LIGHT_ROLES = ("light_position", "light_direction", "camera_position")


def _settle_ambiguous(
    renderer: Renderer,
    vertex: ShaderSource,
    binding: Binding,
    suite: Suite,
    evidence: VertexEvidence,
    result: CheckResult | None = None,
) -> VertexEvidence:
    """settle_readings over the inputs with several readings (points, normal matrices)."""
    joint = {n for g in binding.joint for n in g.names}
    # the readings of what the outputs are made of: points and normal matrices (a matrix of
    # gl_Position's product, once gl_Position is right, stays as calibration read it)
    keep = () if evidence.stage.position.correct is False else SETTLED_ROLES
    names = [n for n in binding.ambiguous() if n not in joint and (not keep or binding.roles[n].role in keep)]
    points = [n for n in names if binding.roles[n].role in ("light_position", "camera_position")]
    groups = ([points] if points else []) + [[n] for n in names if n not in points]
    options = [[(c,) * len(g) for c in binding.roles[g[0]].interpretations] for g in groups]
    if not groups or math.prod(len(o) for o in options) > MAX_READINGS:
        return evidence
    now = {n: binding.interpretation(n) for n in names}
    cases = capture_cases(suite)
    best, best_score = None, _misread(evidence.stage)
    for combo in itertools.product(*options):
        chosen = {n: c for g, choice in zip(groups, combo) for n, c in zip(g, choice)}
        if chosen == now:
            continue
        cap = capture(renderer, vertex, binding, cases, {**binding.chosen, **chosen})
        if not cap.ok:
            continue
        stage = identify(cap)
        if stage.position is not None and _misread(stage) < best_score:
            best, best_score = (chosen, stage, cap), _misread(stage)
    if best is None:
        return evidence
    chosen, stage, cap = best
    spaces = {c for n, c in chosen.items() if c != now[n]}
    if len(spaces) == 1 and spaces <= {"world", "view"}:
        # the lighting's other inputs in the space the outputs were read in: calibration chose
        # them together (uLightDirection, read by the fragment shader only, with uNormalMatrix)
        space = next(iter(spaces))
        for n in binding.ambiguous():
            if n not in chosen and n not in joint and binding.roles[n].role in LIGHT_ROLES:
                if space in binding.roles[n].interpretations and binding.interpretation(n) != space:
                    now[n], chosen[n] = binding.interpretation(n), space
    binding.chosen.update(chosen)
    settled = VertexEvidence(stage, evidence.cases, evidence.rubric, evidence.capture_seconds, cap)
    changed = ", ".join(f"{n} as {c} (calibration: {now[n]})" for n, c in chosen.items() if c != now[n])
    settled.note(f"your inputs read as the vertex outputs make sense: {changed}")
    if result is not None:
        result.stages["vertex"] = settled.to_json()
    return settled
