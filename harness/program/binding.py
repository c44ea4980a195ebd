"""Which of the student's inputs is which: roles from name tokens, GL types and locations.

Pure functions over :class:`~harness.program.introspect.Input` lists; the values a role takes in a
given frame come from :func:`role_value`. Roles whose meaning the name cannot settle (a normal
matrix for world- or view-space lighting, a light position in world or view space, a lone
matrix called ``transform``) carry several candidate interpretations; the checker decides
between them with a calibration render. Several matrices whose names say nothing (``matA``,
``matB``, ``matC``) form one :class:`JointGroup`: calibration tries the assignments of model,
view and projection to them together. A bindings file is checked when it is read (roles and
interpretations that exist) and against the program (names it has, roles of the input's
shape: :class:`BindingsError`).
"""

from __future__ import annotations

import itertools
import math
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harness.errors import ConfigurationError, UsageError
from harness.program.introspect import Input
from harness.program.naming import path_tokens
from harness.safefile import describe_read_error, read_regular, toml_document

# ------------------------------------------------------------------ role vocabulary
# German and Spanish words where courses use them: Modell/Welt/Ansicht/Kamera/Projektion,
# modelo/mundo/vista/camara/proyeccion (identifiers are ASCII: no umlauts, no accents)
MODEL_WORDS = {"model", "world", "object", "obj", "local", "modell", "welt", "modelo", "mundo", "objeto"}
VIEW_WORDS = {"view", "camera", "cam", "eye", "lookat", "ansicht", "kamera", "vista", "camara"}
PROJ_WORDS = {
    "projection",
    "proj",
    "perspective",
    "persp",
    "clip",
    "screen",
    "ndc",
    "projektion",
    "perspektive",
    "proyeccion",
    "perspectiva",
}
LETTERS = {"m": "m", "w": "m", "v": "v", "p": "p"}
MATRIX_ROLES = {  # components -> role
    frozenset("m"): "model",
    frozenset("v"): "view",
    frozenset("p"): "projection",
    frozenset("mv"): "modelview",
    frozenset("vp"): "viewprojection",
    frozenset("mvp"): "mvp",
}
# "X_to_Y" names: spaces in pipeline order, and the matrix spanning them
ORDINAL = {
    "model": 0,
    "object": 0,
    "obj": 0,
    "local": 0,
    "world": 1,
    "view": 2,
    "camera": 2,
    "cam": 2,
    "eye": 2,
    "clip": 3,
    "screen": 3,
    "ndc": 3,
    "projection": 3,
    "proj": 3,
    "modell": 0,
    "modelo": 0,
    "objeto": 0,
    "welt": 1,
    "mundo": 1,
    "ansicht": 2,
    "kamera": 2,
    "vista": 2,
    "camara": 2,
    "projektion": 3,
    "proyeccion": 3,
}
SPAN = {
    (0, 1): "model",
    (0, 2): "modelview",
    (0, 3): "mvp",
    (1, 2): "view",
    (1, 3): "viewprojection",
    (2, 3): "projection",
}
MATRIX_CANDIDATES = ("mvp", "model", "view", "projection", "modelview", "viewprojection")
SPACE = {**{w: "m" for w in MODEL_WORDS}, **{w: "v" for w in VIEW_WORDS}, **{w: "p" for w in PROJ_WORDS}}
COLOUR_WORDS = {
    "color",
    "colour",
    "col",
    "rgb",
    "albedo",
    "diffuse",
    "kd",
    "cd",
    "base",
    "reflectance",
    "surface",
    "material",
    "tint",
    "farbe",
}
LIGHT_COLOUR_WORDS = {
    "color",
    "colour",
    "col",
    "rgb",
    "intensity",
    "irradiance",
    "radiance",
    "power",
    "el",
    "e",
    "strength",
    "energy",
    "farbe",
}
POSITION_WORDS = {
    "pos",
    "position",
    "positions",
    "loc",
    "location",
    "origin",
    "center",
    "centre",
    "p",
    "point",
    "posicion",
}
CAMERA_WORDS = {"camera", "cam", "eye", "kamera", "camara"}
LIGHT_WORDS = {"light", "lamp", "lights", "licht", "luz"}

# the solids have no texture coordinates: an attribute named for them is fed this defined
# quantity, the centre of the harness's texture (whose texels are all c_d: program.textures)
TEXCOORD = np.array([0.5, 0.5, 0.0, 1.0])
TEXCOORD_NOTE = "texture coordinates, which the solids lack: fed (0.5, 0.5), the centre of the harness's texture"
TEXTURE_NOTE = "a sampler: bound to the harness's texture, every texel c_d (the diffuse colour)"

# harness-chosen radiometry: distinct channels so a swapped or dropped channel shows
DIFFUSE = np.array([0.8, 0.6, 0.4])  # c_d
IRRADIANCE = np.array([2.4, 2.7, 3.0])  # E_L
HARNESS_SCALE = DIFFUSE / math.pi * IRRADIANCE  # c_d E_L / pi of eq. (7)
VERTEX_COLOUR = DIFFUSE


@dataclass
class Role:
    role: str  # e.g. "model", "normal_matrix", "light_position", "zero"
    interpretations: tuple[str, ...] = ("",)  # candidates; the first is the default
    note: str = ""  # how the role was found
    uncalibrated: bool = False  # ambiguous, but left at its default: over the calibration limit


@dataclass
class JointGroup:
    """Matrices whose names say nothing, decided together: each option gives every one of
    ``names`` a matrix role (model, view, projection, ...), no role twice."""

    names: tuple[str, ...]
    options: tuple[tuple[str, ...], ...]  # the first is the default
    # set by calibration: whether another option explains the calibration cases as well, and
    # the worst silhouette mismatch of the chosen option on them
    tie: bool = False
    coverage: float = math.nan


@dataclass
class Binding:
    inputs: list[Input]
    roles: dict[str, Role]  # input name -> role
    problems: list[str] = field(default_factory=list)  # binding cannot work: say why
    chosen: dict[str, str] = field(default_factory=dict)  # input name -> interpretation
    joint: list[JointGroup] = field(default_factory=list)  # unnamed matrices decided together
    # the harness cannot tell what the inputs are and no rule of naming decides it: neither a
    # pass nor the student's failure, a bindings file must say (the checker's status "error")
    needs_bindings: list[str] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # said in the result: names a class-wide bindings file skipped
    # vertex outputs no input of the fragment shader can match (capture.unread_outputs): not captured, not judged
    unread: frozenset[str] = frozenset()

    def has(self, role: str) -> bool:
        return any(r.role == role for r in self.roles.values())

    def interpretation(self, name: str) -> str:
        return self.chosen.get(name, self.roles[name].interpretations[0])

    def ambiguous(self) -> list[str]:
        return [n for n, r in self.roles.items() if len(r.interpretations) > 1]

    @property
    def expected_scale(self) -> np.ndarray | None:
        """c_d E_L / pi where the harness sets both factors, else None (the shader's constants)."""
        diffuse = self.has("diffuse_colour") or self.has("colour_attribute") or self.has("texture")
        if self.has("light_colour") and (diffuse or self.has("brdf")):
            return HARNESS_SCALE
        return None


# ------------------------------------------------------------------ attributes
def _attribute_role(inp: Input) -> Role | None:
    words = {w for part in path_tokens(inp.name) for w in part}
    if words & {"normal", "normals", "nor", "norm", "n", "nrm"}:
        return Role("normal", note="name")
    if words & {"tex", "uv", "texcoord", "st"} and inp.gl_type in ("vec2", "vec3", "vec4"):
        # before position: "texCoord" holds "coord"
        return Role("texcoord", note=TEXCOORD_NOTE)
    if words & {"pos", "position", "positions", "vertex", "vert", "vertices", "xyz", "p", "coord", "point"}:
        return Role("position", note="name")
    if words & {"color", "colour", "col", "rgb", "rgba", "albedo", "diffuse"}:
        return Role("colour_attribute", note="name: fed the harness's diffuse colour")
    if words & {"tangent", "bitangent"}:
        return Role("zero", note="not used by the assignment: fed zeros")
    return None


def _assign_attributes(attrs: list[Input], roles: dict[str, Role]) -> list[str]:
    unknown = []
    for a in attrs:
        r = _attribute_role(a)
        if r:
            roles[a.name] = r
        else:
            unknown.append(a)
    vec = [a for a in unknown if a.gl_type in ("vec3", "vec4")]
    if not any(r.role == "position" for r in roles.values()):
        # by location: ANCHORS: position sits at location 0 whenever a layout is given
        cand = [a for a in vec if a.location == 0] or (vec if len(vec) == 1 else [])
        if cand:
            roles[cand[0].name] = Role("position", note="location 0 / only vector attribute")
            vec.remove(cand[0])
    if not any(r.role == "normal" for r in roles.values()) and len(vec) == 1:
        roles[vec[0].name] = Role("normal", note="the only other vector attribute")
        vec.clear()
    for a in unknown:
        roles.setdefault(a.name, Role("zero", note="unrecognised attribute: fed zeros"))
    if not any(r.role == "position" for r in roles.values()):
        names = ", ".join(f"{a.name} ({a.gl_type})" for a in attrs) or "none"
        return [f"no position attribute found among the active attributes: {names}"]
    return []


# ------------------------------------------------------------------ uniforms
def _spaces(words: list[str]) -> list[str]:
    comps = []
    for w in words:
        if w in SPACE:
            comps.append(SPACE[w])
        elif len(w) <= 4 and w and set(w) <= set(LETTERS):  # MVP, PVM, MV, VP, WVP
            comps.extend(LETTERS[c] for c in w)
    return comps


def _matrix_role(parts: list[list[str]], gl_type: str) -> Role | None:
    last = parts[-1] if parts else []
    words = last if _spaces(last) or {"normal", "normals"} & set(last) else [w for p in parts for w in p]
    ws = set(words)
    inverse = bool(ws & {"inv", "inverse"})
    transposed = bool(ws & {"transpose", "trans", "tr", "it"})
    if ws & {"normal", "normals"} or (inverse and transposed) or "it" in ws:
        if "to" in words:  # normal_model_to_world / normal_object_to_view
            dst = {ORDINAL.get(w) for w in words[words.index("to") + 1 :]}
            if 1 in dst:
                return Role("normal_matrix", ("world",), "name: to world")
            if 2 in dst:
                return Role("normal_matrix", ("view",), "name: to view")
        comps = set(_spaces(words))
        if comps == {"m"}:
            return Role("normal_matrix", ("world",), "name: of the model matrix")
        if comps == {"m", "v"}:
            return Role("normal_matrix", ("view",), "name: of the model-view matrix")
        return Role("normal_matrix", ("world", "view"), "name: meaning decided by calibration")
    if "to" in words:  # vertex_world_to_clip, model_to_world, object_to_view
        i = words.index("to")
        src = [ORDINAL[w] for w in words[:i] if w in ORDINAL]
        dst = [ORDINAL[w] for w in words[i + 1 :] if w in ORDINAL]
        role = SPAN.get((min(src), max(dst))) if src and dst else None
        if role:
            return Role(("inverse_" if inverse else "") + role, note="name: from-to spaces")
    if set(words) - {"matrix", "mat", "matriz", "transform"} <= CAMERA_WORDS and set(words) & CAMERA_WORDS:
        # "camera" means the view matrix in some courses, projection times view in others
        return Role("matrix", ("view", "viewprojection"), "name: view or view-projection, decided by calibration")
    comps = frozenset(_spaces(words))
    role = MATRIX_ROLES.get(comps)
    if role:
        return Role(("inverse_" if inverse else "") + role, note="name")
    return None


def matrix_role_of_name(name: str) -> str | None:
    """The matrix role a name gives a mat4 (``u_view`` -> ``view``), or None: for a name the
    program does not use (an inactive uniform says what the student meant by the others)."""
    r = _matrix_role(path_tokens(name), "mat4")
    return r.role if r is not None and r.role in MATRIX_CANDIDATES else None


def _vector_role(parts: list[list[str]], inp: Input) -> Role | None:
    words = [w for p in parts for w in p]
    ws = set(words)
    t = inp.gl_type
    if t in ("float", "int") and inp.array_size == 1:
        if ws & {"pi"}:
            return Role("pi", note="name")
        if ws & {"shininess", "gloss", "ambient", "specular", "spec"}:
            return Role("zero", note="not part of eq. (7): fed zero")
        if ws & {"time", "t", "elapsed", "seconds", "frame", "angle"}:
            return Role("zero", note="time: the harness animates through the model matrix, fed 0")
        if "aspect" in ws:
            return Role("aspect", note="name")
        if ws & {"near", "znear"}:
            return Role("near", note="name")
        if ws & {"far", "zfar"}:
            return Role("far", note="name")
        if ws & LIGHT_WORDS and ws & LIGHT_COLOUR_WORDS:
            return Role("light_intensity", note="name: scalar E_L")
        return None
    if t == "vec2":
        if ws & {"resolution", "viewport", "screen", "size", "res", "window"}:
            return Role("viewport", note="name")
        return None
    if t not in ("vec3", "vec4"):
        return None
    if ws & {"ambient", "specular", "spec", "emissive", "emission"}:
        # not part of eq. (7): zero, as a Lambert-only application would set it
        return Role("zero", note="not part of eq. (7): fed zero")
    light = bool(ws & LIGHT_WORDS) or words[:1] == ["l"] and len(words) > 1
    if light:
        if ws & {"dir", "direction", "vector", "vec"}:
            return Role("light_direction", ("world", "view"), "name: a directional light")
        if ws & (LIGHT_COLOUR_WORDS | {"diffuse"}):
            return Role("light_colour", note="name: E_L")
        if ws & POSITION_WORDS or len(ws - LIGHT_WORDS - {"world", "view", "eye", "u"}) == 0:
            if ws & ({"view", "ansicht", "vista"} | CAMERA_WORDS):
                return Role("light_position", ("view", "world"), "name: view space first")
            if ws & {"world", "welt", "mundo"}:
                return Role("light_position", ("world",), "name: world space")
            return Role("light_position", ("world", "view"), "name: space decided by calibration")
    if ws & {"e", "el"} and (ws & {"l"} or "el" in ws) and len(ws) <= 2:
        return Role("light_colour", note="name: E_L")
    if ws & (VIEW_WORDS | {"viewer"}) - {"lookat"} and (ws & POSITION_WORDS or ws <= CAMERA_WORDS):
        return Role("camera_position", ("world", "view"), "name: space decided by calibration")
    if ws & {"brdf", "fr"} or (ws >= {"f", "r"} and len(ws) == 2):
        return Role("brdf", note="name: c_d/pi")
    if ws & COLOUR_WORDS or ws & {"cd", "c"} and len(ws) <= 2 and ("d" in ws or "cd" in ws):
        return Role("diffuse_colour", note="name: c_d")
    return None


# Matrix roles a program's matrices make up together. Where names say nothing, what is left of
# a set once the named matrices are taken is tried in every order by calibration (3! = 6 for
# model, view and projection); sets with the combined matrices cost a few renders more.
MATRIX_SETS = (
    ("model", "view", "projection"),
    ("modelview", "projection"),
    ("model", "viewprojection"),
    ("mvp", "model"),
    ("mvp", "modelview"),
    ("mvp", "model", "view"),
)
MAX_JOINT_OPTIONS = 24  # each costs one render per calibration case


def _joint_options(named: set[str], count: int) -> tuple[tuple[str, ...], ...]:
    """Every assignment of ``count`` unnamed matrices that completes a set of MATRIX_SETS with
    the ``named`` matrix roles, the sets in their order and each in every order."""
    out: dict[tuple[str, ...], None] = {}
    for full in MATRIX_SETS:
        if not named <= set(full):
            continue
        rest = [r for r in full if r not in named]
        if len(rest) == count:
            out.update(dict.fromkeys(itertools.permutations(rest)))
    return tuple(out)[:MAX_JOINT_OPTIONS]


def _apply_overrides(inputs: list[Input], overrides: dict[str, str], missing: str) -> tuple[dict[str, Role], list[str]]:
    """The roles a bindings file gives, checked against the program: an input it names must be
    one the program has (``missing="ignore"``: a class-wide file, names a program lacks are
    skipped and said), and its role must fit the input's GL type and kind."""
    by_name = {i.name: i for i in inputs}
    roles: dict[str, Role] = {}
    notes: list[str] = []
    absent = [n for n in overrides if n not in by_name]
    if absent and missing != "ignore":
        listed = ", ".join(f"{i.name} ({i.gl_type} {i.kind})" for i in inputs) or "none"
        raise BindingsError(
            f"the bindings file names {', '.join(repr(n) for n in absent)}, which the program does "
            f"not have (or does not use: GL drops inputs that do not change the result); its inputs "
            f"are {listed}. Fix the name, or remove it from the bindings file"
        )
    if absent:
        notes.append(f"bindings file: {', '.join(absent)} not in this program, skipped")
    for name, spec in overrides.items():
        inp = by_name.get(name)
        if inp is None:
            continue
        role, _, interp = spec.partition(":")
        check_spec(name, spec)
        why = shape_problem(role, interp, inp)
        if why:
            raise BindingsError(
                f"the bindings file maps {name!r} ({inp.gl_type} {inp.kind}) to {spec!r}, but {why}; "
                f"map it to a role of its shape ({', '.join(roles_for(inp))})"
            )
        roles[name] = Role(role, (interp,) if interp else INTERPRETATIONS.get(role, ("",)), "bindings file")
    return roles, notes


def assign_roles(inputs: list[Input], overrides: dict[str, str] | None = None, missing: str = "ignore") -> Binding:
    """Roles for the program's inputs: the ``overrides`` first (a bindings file's, checked
    against the program: :class:`BindingsError` for a role of the wrong shape, and with
    ``missing="error"``, as the checker gives a student's bindings file, for a name the program
    lacks; otherwise such names are skipped and said in ``notes``), then by name, type and
    location."""
    problems: list[str] = []
    roles, notes = _apply_overrides(inputs, dict(overrides or {}), missing)
    attrs = [i for i in inputs if i.kind == "attribute" and i.name not in roles]
    problems += _assign_attributes(attrs, roles)
    unknown_mats = []
    for inp in inputs:
        if inp.kind == "attribute" or inp.name in roles:
            continue
        if inp.kind == "sampler":
            roles[inp.name] = Role("texture", note=TEXTURE_NOTE)
            continue
        parts = path_tokens(inp.name)
        if inp.kind == "block-member" and inp.block:
            parts = path_tokens(inp.block) + parts if len(parts) == 1 and not parts[0] else parts
        r = None
        if inp.gl_type.startswith("mat"):
            r = _matrix_role(parts, inp.gl_type)
            if r is None and inp.gl_type in ("mat3",):
                r = Role("normal_matrix", ("world", "view"), "a mat3: taken as the normal matrix")
            if r is None:
                unknown_mats.append(inp)
                continue
        else:
            r = _vector_role(parts, inp)
        if r is None and inp.gl_type in ("float", "bool", "vec2", "vec3", "vec4"):
            # a factor, switch or offset the name does not explain: 1 or 0, whichever renders
            # eq. (7); 1 first, so that several factors of one product start out switched on
            r = Role("unknown", ("one", "zero"), "not recognised: 1 or 0, decided by calibration")
        roles[inp.name] = r or Role("zero", note="not recognised: fed zeros")
    has_matrix = any(r.role in MATRIX_CANDIDATES or r.role == "matrix" for r in roles.values())
    binding = Binding(list(inputs), roles, problems)
    if len(unknown_mats) == 1:
        # one matrix the name does not explain: calibration tries what it could be
        extra = ("normal_matrix/world", "normal_matrix/view", "identity") if has_matrix else ()
        roles[unknown_mats[0].name] = Role(
            "matrix", MATRIX_CANDIDATES + extra, "name not recognised: meaning decided by calibration"
        )
    elif unknown_mats:
        names = tuple(m.name for m in unknown_mats)
        named = {r.role for r in roles.values() if r.role in MATRIX_CANDIDATES}
        options = _joint_options(named, len(names))
        listed = ", ".join(f"{m.name} ({m.gl_type})" for m in unknown_mats)
        if options:
            # which is which, decided by calibration over the assignments (3! = 6 for M, V, P)
            binding.joint.append(JointGroup(names, options))
            for k, n in enumerate(names):
                seen = tuple(dict.fromkeys(o[k] for o in options))
                roles[n] = Role("matrix", seen, "name not recognised: which matrix is which decided by calibration")
        else:
            for m in unknown_mats:
                roles[m.name] = Role("identity", note="not recognised: fed the identity")
            binding.needs_bindings.append(
                f"cannot tell which matrix is which: {listed}; no set of model, view and projection "
                "matrices (or MVP, model-view, view-projection) fits them beside the named ones, so "
                "calibration has nothing to try: the check needs a bindings file (--bindings FILE) that maps each "
                f'to its role, e.g. [bindings] {names[0]} = "model"'
            )
    binding.notes = notes
    return binding


ROLE_INTERPRETATIONS = {
    "normal_matrix": ("world", "view"),
    "light_position": ("world", "view"),
    "camera_position": ("world", "view"),
    "light_direction": ("world", "view"),
}
KNOWN_ROLES = {
    "position",
    "normal",
    "colour_attribute",
    "zero",
    "identity",
    "model",
    "view",
    "projection",
    "modelview",
    "viewprojection",
    "mvp",
    "normal_matrix",
    "camera_position",
    "light_position",
    "light_direction",
    "light_colour",
    "light_intensity",
    "diffuse_colour",
    "brdf",
    "pi",
    "aspect",
    "near",
    "far",
    "viewport",
    "matrix",
    "unknown",
    "texcoord",
    "texture",
} | {f"inverse_{r}" for r in MATRIX_CANDIDATES}


# the interpretations a bindings file may give a role ("role:interpretation"); roles not listed take none
INTERPRETATIONS = {
    **ROLE_INTERPRETATIONS,
    "matrix": MATRIX_CANDIDATES + ("normal_matrix/world", "normal_matrix/view", "identity"),
    "unknown": ("one", "zero"),
}
_MATRIX_ROLES = (
    {"identity", "normal_matrix", "matrix"} | set(MATRIX_CANDIDATES) | {f"inverse_{r}" for r in MATRIX_CANDIDATES}
)
_VECTOR_ROLES = {"camera_position", "light_position", "light_direction", "light_colour", "diffuse_colour", "brdf"}
_SCALAR_ROLES = {"light_intensity", "pi", "aspect", "near", "far"}
_ATTRIBUTE_ROLES = {"position", "normal", "colour_attribute", "texcoord", "zero"}


class BindingsError(ConfigurationError):
    """A bindings file that does not fit the program it is applied to (an input it lacks, a role
    of the wrong shape): the TA's to fix, found only once the program is linked."""


def check_spec(name: str, spec: object, where: str = "the bindings file") -> None:
    """One ``name = "role[:interpretation]"`` entry; raises UsageError saying what to write."""
    if not isinstance(spec, str):
        raise UsageError(
            f"{where}: {name} = {spec!r}: the role must be a string, "
            f'e.g. {name} = "model" or {name} = "light_position:world"'
        )
    role, colon, interp = spec.partition(":")
    if role not in KNOWN_ROLES:
        raise UsageError(
            f"{where}: {name} = {spec!r}: unknown role {role!r}; known roles: {', '.join(sorted(KNOWN_ROLES))}"
        )
    choices = INTERPRETATIONS.get(role, ())
    if colon and not choices:
        raise UsageError(
            f'{where}: {name} = {spec!r}: the role {role!r} takes no interpretation; write {name} = "{role}"'
        )
    if colon and interp not in choices:
        raise UsageError(
            f"{where}: {name} = {spec!r}: {interp!r} is not an interpretation of {role!r}; write one of "
            + ", ".join(f'"{role}:{c}"' for c in choices)
        )


def shape_problem(role: str, interp: str, inp: Input) -> str | None:
    """Why ``role`` cannot feed ``inp`` (its GL type or kind), or None where it fits."""
    t = inp.gl_type
    if (inp.kind == "sampler") != (role == "texture"):
        return f"a sampler takes the role 'texture', and only a sampler does ({inp.name} is a {t} {inp.kind})"
    if inp.kind == "attribute" and role not in _ATTRIBUTE_ROLES:
        return f"an attribute takes one of {', '.join(sorted(_ATTRIBUTE_ROLES))}, not a uniform's role"
    if role in ("position", "normal") and inp.kind != "attribute":
        return f"{role!r} is a vertex attribute, and {inp.name} is a {inp.kind}"
    if role in _MATRIX_ROLES and not t.startswith("mat"):
        return f"{role!r} is a matrix (mat4 or mat3), and {inp.name} is a {t}"
    if role not in _MATRIX_ROLES and role != "zero" and t.startswith("mat"):
        return f"{role!r} is not a matrix, and {inp.name} is a {t}"
    if role in _VECTOR_ROLES | {"position", "normal", "colour_attribute"} and t not in ("vec3", "vec4"):
        return f"{role!r} is a vec3 or vec4, and {inp.name} is a {t}"
    if role in _SCALAR_ROLES and t != "float":
        return f"{role!r} is a float, and {inp.name} is a {t}"
    if role == "viewport" and t not in ("vec2", "ivec2", "uvec2"):
        return f"'viewport' is a vec2 (width, height), and {inp.name} is a {t}"
    return None


def roles_for(inp: Input) -> list[str]:
    """The roles a bindings file may give an input of this type and kind."""
    return sorted(r for r in KNOWN_ROLES if shape_problem(r, "", inp) is None)


# A bindings file lists a program's inputs (the example: 7 lines, 300 bytes); 64 KiB is some
# 200 times that, and bounds what a hostile file costs to read and parse.
MAX_BINDINGS_FILE = 64 * 1024
# An input's name as GLSL spells it: an identifier, a block member (camera.V), an array element
# (lights[0].position); at most MAX_NAME_PARTS parts and MAX_NAME characters.
_INPUT_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*(?:\[[0-9]+\])*")
MAX_NAME_PARTS = 16
MAX_NAME = 256


def load_bindings_file(path: str | Path) -> dict[str, str]:
    """TOML ``[bindings]`` table: input name -> role, or role:interpretation. Everything that can
    be checked without the program is checked here (UsageError naming the file, the entry and
    what to write); what depends on the program is checked by :func:`assign_roles`. Only a
    regular file of at most :data:`MAX_BINDINGS_FILE` bytes is read (a FIFO would wait forever)."""
    p = Path(path)
    try:
        data = read_regular(p, MAX_BINDINGS_FILE, follow=True)
    except FileNotFoundError:
        raise UsageError(f"{p}: bindings file not found") from None
    except IsADirectoryError:
        raise UsageError(
            f"{p}: is a folder, not a bindings file; give a TOML file such as\n{BINDINGS_EXAMPLE}"
        ) from None
    except OSError as e:
        raise UsageError(f"{p}: {describe_read_error(e, 'bindings file')}") from None
    doc = toml_document(data, p, "bindings file", UsageError)
    table = doc.get("bindings")
    if not isinstance(table, dict):
        raise UsageError(f"{p}: needs a [bindings] table, e.g.\n{BINDINGS_EXAMPLE}")
    extra = [k for k in doc if k != "bindings"]
    if extra:
        raise UsageError(
            f"{p}: unknown key {_shown_key(extra[0])} beside [bindings]; put every input under [bindings], "
            f"e.g.\n{BINDINGS_EXAMPLE}"
        )
    flat: dict[str, object] = {}
    # a dotted key (camera.V = "view") is a nested table: flattened without recursion, each part
    # checked, so that no depth of nesting can exhaust the stack
    stack = [((), iter(table.items()))]  # in the file's order, as a recursive walk would go
    while stack:
        prefix, items = stack[-1]
        item = next(items, None)
        if item is None:
            stack.pop()
            continue
        parts = (*prefix, item[0])
        _check_name(parts, p)
        if isinstance(item[1], dict):
            stack.append((parts, iter(item[1].items())))
        else:
            flat[".".join(parts)] = item[1]
    for name, spec in flat.items():
        check_spec(name, spec, str(p))
    return {k: str(v) for k, v in flat.items()}


def _shown_key(key: str, n: int = 60) -> str:
    """A key of a hostile file as a message shows it: escaped (repr), and cut."""
    shown = repr(key)
    return shown if len(shown) <= n else shown[: n - 3] + "..."


def _check_name(parts: tuple[str, ...], path: Path) -> None:
    name = ".".join(parts)
    if len(parts) > MAX_NAME_PARTS or len(name) > MAX_NAME:
        raise UsageError(
            f"{path}: [bindings] key {_shown_key(name)} has {len(parts)} dotted parts and {len(name)} characters, "
            f"more than an input's name has (at most {MAX_NAME_PARTS} parts, {MAX_NAME} characters); "
            'name each input as the shader does, e.g. uLight = "light_position:world" or camera.V = "view"'
        )
    bad = next((k for k in parts if not _INPUT_NAME.fullmatch(k)), None)
    if bad is not None:
        raise UsageError(
            f"{path}: [bindings] key {_shown_key(name)}: {_shown_key(bad)} is not a GLSL name (letters, digits "
            "and _, not starting with a digit, optionally [N]); name each input as the shader does, "
            'e.g. uLight = "light_position:world" or camera.V = "view"'
        )


BINDINGS_EXAMPLE = """[bindings]
aVertex = "position"
aNrm = "normal"
uObj = "model"
uCam = "view"
uLens = "projection"
uLight = "light_position:world"   # or light_position:view
uNM = "normal_matrix:view"        # inverse transpose of V*M (world: of M)"""


# ------------------------------------------------------------------ values
@dataclass
class Frame:
    """Everything a role's value can depend on, for one instance of one case."""

    M: np.ndarray
    V: np.ndarray
    P: np.ndarray
    eye: np.ndarray
    target: np.ndarray
    width: int
    height: int
    near: float
    far: float


def _matrix(frame: Frame, role: str) -> np.ndarray:
    M, V, P = frame.M, frame.V, frame.P
    inverse = role.startswith("inverse_")
    base = role.removeprefix("inverse_")
    m = {"model": M, "view": V, "projection": P, "modelview": V @ M, "viewprojection": P @ V, "mvp": P @ V @ M}[base]
    return np.linalg.inv(m) if inverse else m


def role_value(role: str, interp: str, frame: Frame) -> np.ndarray | float | None:
    """The value the harness gives an input of this role; None: leave at zero."""
    if role == "matrix":  # a calibrated guess: "view", "normal_matrix/world", ...
        role, _, interp = interp.partition("/")
    if role.removeprefix("inverse_") in MATRIX_CANDIDATES:
        return _matrix(frame, role)
    if role == "identity":
        return np.eye(4)
    if role == "unknown":
        return np.ones(4) if interp == "one" else None
    if role == "normal_matrix":
        base = frame.M if interp == "world" else frame.V @ frame.M
        out = np.eye(4)
        out[:3, :3] = np.linalg.inv(base[:3, :3]).T
        return out
    if role in ("camera_position", "light_position"):
        return np.append(frame.eye if interp == "world" else np.zeros(3), 1.0)
    if role == "light_direction":  # towards the light, from the scene's centre
        d = frame.eye - frame.target
        d = d / np.linalg.norm(d)
        return np.append(d if interp == "world" else frame.V[:3, :3] @ d, 0.0)
    if role == "light_colour":
        return np.append(IRRADIANCE, 1.0)
    if role == "light_intensity":
        return float(IRRADIANCE.mean())
    if role in ("diffuse_colour", "colour_attribute", "texture"):
        return np.append(DIFFUSE, 1.0)
    if role == "texcoord":
        return TEXCOORD
    if role == "brdf":
        return np.append(DIFFUSE / math.pi, 1.0)
    if role == "pi":
        return math.pi
    if role == "aspect":
        return frame.width / frame.height
    if role == "near":
        return frame.near
    if role == "far":
        return frame.far
    if role == "viewport":
        return np.array([frame.width, frame.height], dtype=np.float64)
    return None


DESCRIPTIONS = {
    ("normal_matrix", "world"): "inverse transpose of M (world-space lighting)",
    ("normal_matrix", "view"): "inverse transpose of V*M (view-space lighting)",
    ("light_position", "world"): "camera position in world coordinates",
    ("light_position", "view"): "camera position in view coordinates (the origin)",
    ("camera_position", "world"): "camera position in world coordinates",
    ("camera_position", "view"): "camera position in view coordinates (the origin)",
    ("light_direction", "world"): "unit vector towards the camera, world coordinates",
    ("light_direction", "view"): "unit vector towards the camera, view coordinates",
    ("unknown", "zero"): "not recognised: fed 0",
    ("unknown", "one"): "not recognised: fed 1",
    ("texture", ""): TEXTURE_NOTE,
    ("texcoord", ""): TEXCOORD_NOTE,
}


def describe(role: Role, interp: str) -> str:
    text = DESCRIPTIONS.get((role.role, interp), "")
    if role.role == "matrix":
        base, _, space = interp.partition("/")
        text = DESCRIPTIONS.get((base, space)) or f"taken as the {interp} matrix"
    if len(role.interpretations) > 1:
        text += " (chosen by calibration)"
    if role.uncalibrated:
        text = (text or role.note) + UNCALIBRATED
    return text or role.note


UNCALIBRATED = " (its neutral value, not calibrated: too many unnamed inputs)"
