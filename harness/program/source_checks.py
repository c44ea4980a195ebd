"""What the compiler here would take but the course's setting cannot run, found in the source.

* Compatibility built-ins (``gl_ModelViewMatrix``, ``gl_NormalMatrix``, ``gl_Vertex``, ...):
  Mesa compiles ``#version 120`` with them in a core-profile context, where nothing sets them
  (they read as zero). The harness does not bind them: the assignment's framework creates a
  core-profile context (no glMatrixMode, glLoadMatrix or glVertexPointer there) and asks for
  matrices in uniforms ("Use uniform variables to pass information such as matrices"), so a
  shader that reads them fails the build gate with one "core profile" message, instead of
  being judged half (its vertex stage unreadable, its fragment stage passing).
* A local array of 65,536 or more values: llvmpipe's LLVM 15 crashes compiling it without its
  optimization passes (``GALLIVM_PERF=nopt``, harness/__init__.py; SelectionDAG counts an
  array's elements in 16 bits): ``float a[65535]`` and ``vec4 a[16383]`` draw, ``float
  a[65536]``, ``vec4 a[16384]`` and ``mat4 a[4096]`` take the grading process down with
  SIGSEGV (measured with Mesa 22.3.6). With the passes it compiles, in 47 s for 100,000
  floats, and on a GPU it is 400 KB of slow scratch memory for every pixel: a compile error
  with a message either way.

The scan reads the text without comments; an array size it cannot evaluate (a size from an
expression of other constants) is left to the compiler.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from harness.result import ErrorInfo
from harness.submission.source import ShaderSource

# built-in state a fixed-function application sets, and the vertex attributes it feeds
_STATE = (
    r"gl_(?:ModelViewProjectionMatrix|ModelViewMatrix|ProjectionMatrix|TextureMatrix|NormalMatrix)\w*",
    r"gl_NormalScale",
    r"gl_(?:LightSource|LightModel|FrontMaterial|BackMaterial|FrontLightProduct|BackLightProduct)",
    r"gl_(?:FrontLightModelProduct|BackLightModelProduct|ClipPlane|Fog|Point|EyePlane\w|ObjectPlane\w)\b",
)
_ATTRIBUTES = (r"gl_(?:Vertex|Normal|Color|SecondaryColor|FogCoord|MultiTexCoord\d)\b",)
_COMPAT = {
    "vertex": re.compile(r"\b(?:" + "|".join(_STATE + _ATTRIBUTES) + r")"),
    "fragment": re.compile(r"\b(?:" + "|".join(_STATE) + r")"),
}
_COMMENT = re.compile(r"//[^\n]*|/\*.*?(?:\*/|\Z)", re.S)
ARRAY_LIMIT = 65536  # values in one array: the crash measured above
_COMPONENTS = {"float": 1, "int": 1, "uint": 1, "bool": 1, "double": 1}
for _n in (2, 3, 4):
    for _p in ("", "i", "u", "b", "d"):
        _COMPONENTS[f"{_p}vec{_n}"] = _n
    _COMPONENTS[f"mat{_n}"] = _COMPONENTS[f"dmat{_n}"] = _n * _n
    for _m in (2, 3, 4):
        _COMPONENTS[f"mat{_n}x{_m}"] = _COMPONENTS[f"dmat{_n}x{_m}"] = _n * _m
_TYPE = "|".join(sorted(_COMPONENTS, key=len, reverse=True))
# "float a[N]", "float a[N], b[M]" (first only), "float[N] a"
_ARRAY = re.compile(rf"\b({_TYPE})\s*(?:\[\s*(\w+)\s*\]\s*(\w+)|(\w+)\s*\[\s*(\w+)\s*\])")
_CONST = re.compile(
    r"(?:\bconst\s+(?:int|uint)\s+(\w+)\s*=\s*(\d+)u?\s*;|#\s*define\s+(\w+)\s+\(?(\d+)u?\)?\s*$)", re.M
)
_EXTERNAL = re.compile(r"\b(?:uniform|buffer|in|out|attribute|varying|shared)\b")


@dataclass(frozen=True)
class _Text:
    """The source with comments blanked (newlines kept, so line numbers hold)."""

    code: str

    @classmethod
    def of(cls, src: ShaderSource) -> _Text:
        return cls(_COMMENT.sub(lambda m: "\n" * m.group(0).count("\n") + " ", src.text))

    def line(self, pos: int) -> int:
        return self.code.count("\n", 0, pos) + 1


def code_before_version(text: str, version_at: int) -> bool:
    """Whether anything but blank space and comments precedes ``#version`` at ``version_at``."""
    return bool(_COMMENT.sub(" ", text[:version_at]).strip())


def compatibility_builtins(src: ShaderSource, stage: str) -> list[ErrorInfo]:
    text = _Text.of(src)
    found = list(_COMPAT[stage].finditer(text.code))
    if not found:
        return []
    first = found[0]
    names = sorted({m.group(0) for m in found})
    file, line = src.origin(text.line(first.start()))
    return [
        ErrorInfo(
            "core-profile",
            f"{', '.join(names)}: built-in{'s' if len(names) > 1 else ''} of old OpenGL's compatibility "
            "profile, which the assignment's core-profile framework does not set; pass your matrices as "
            "uniforms and your vertex data as `in` attributes",
            file,
            line,
            stage,
        )
    ]


def huge_arrays(src: ShaderSource, stage: str) -> list[ErrorInfo]:
    text = _Text.of(src)
    consts = {}
    for m in _CONST.finditer(text.code):
        name, value = (m.group(1), m.group(2)) if m.group(1) else (m.group(3), m.group(4))
        consts[name] = int(value)
    errors = []
    for m in _ARRAY.finditer(text.code):
        line_start = text.code.rfind("\n", 0, m.start()) + 1
        statement_start = max(text.code.rfind(";", 0, m.start()), text.code.rfind("{", 0, m.start()), line_start - 1)
        if _EXTERNAL.search(text.code[statement_start + 1 : m.start()]):
            continue  # uniform, buffer and interface arrays: the linker judges their size
        gl_type = m.group(1)
        size_text, name = (m.group(2), m.group(3)) if m.group(2) else (m.group(5), m.group(4))
        size = int(size_text.rstrip("uU")) if size_text.rstrip("uU").isdigit() else consts.get(size_text)
        if size is None:
            continue
        values = size * _COMPONENTS[gl_type]
        if values >= ARRAY_LIMIT:
            file, line = src.origin(text.line(m.start()))
            errors.append(
                ErrorInfo(
                    "compile-error",
                    f"the array {name} holds {values:,} values ({gl_type}[{size}]), "
                    f"{values * 4 // 1024:,} KB for every {'vertex' if stage == 'vertex' else 'pixel'}: "
                    f"the grading driver cannot compile an array of {ARRAY_LIMIT:,} values or more, "
                    "and on a GPU it would live in slow memory; keep arrays small (eq. 7 needs none)",
                    file,
                    line,
                    stage,
                )
            )
    return errors


# ------------------------------------------------------------------ the vertex shader's outputs
# GL_MAX_VARYING_COMPONENTS and GL_MAX_VERTEX_OUTPUT_COMPONENTS of llvmpipe (Mesa 22.3.6), and
# of the desktop GPUs a course's lab has (NVIDIA and AMD report 128 too; GL 3.3 guarantees 60/64).
# GL 3.3 core, sec. 2.11.6: "all components of any varying variable written by a vertex shader
# ... count against this limit ... [a program] may fail to link, unless device-dependent
# optimizations are able to make the program fit". Mesa links `out float extra[1000]` read at one
# element because it drops the elements never read; another driver need not.
OUTPUT_COMPONENTS = 128
_QUALIFIER = r"(?:(?:flat|smooth|noperspective|centroid|sample|invariant|precise|highp|mediump|lowp)\s+)*"
_DIMS = r"((?:\[[^\]\[;]*\]\s*)*)"  # "[4]", "[N][2]", "[K * 2]" (read as unknown), ""
_OUT_VAR = re.compile(rf"\bout\s+{_QUALIFIER}({_TYPE})\s*{_DIMS}([^;{{}}]*);")
_OUT_BLOCK = re.compile(rf"\bout\s+(\w+)\s*\{{([^{{}}]*)\}}\s*(\w+)?\s*{_DIMS};")
_MEMBER = re.compile(rf"{_QUALIFIER}({_TYPE})\s*{_DIMS}([^;]*);")
_DECLARATOR = re.compile(rf"\s*(\w+)\s*{_DIMS}")


@dataclass(frozen=True)
class Declared:
    """One output the vertex shader's source declares (a block's member as ``Block.member``)."""

    name: str
    gl_type: str
    size: int | None  # elements (1: not an array); None where the source's size cannot be read
    pos: int  # where it is declared, in the text without comments

    @property
    def components(self) -> int | None:
        return None if self.size is None else self.size * _COMPONENTS[self.gl_type]


def _size(dims: str | None, consts: dict[str, int]) -> int | None:
    """Elements of ``[a][b]...`` (1 for none); None where a size is not a number or a known constant."""
    total = 1
    for inner in re.findall(r"\[([^\]]*)\]", dims or ""):
        inner = inner.strip().rstrip("uU")
        value = int(inner) if inner.isdigit() else consts.get(inner)
        if value is None:
            return None
        total *= value
    return total


def _declarators(gl_type: str, dims: str | None, rest: str, consts, prefix: str, pos: int) -> list[Declared]:
    """``a, b[2] = ..., c`` after a type: one :class:`Declared` each (initializers skipped)."""
    found = []
    depth, piece, pieces = 0, "", []
    for ch in rest:
        depth += (ch in "([") - (ch in ")]")
        if ch == "," and depth == 0:
            pieces.append(piece)
            piece = ""
        else:
            piece += ch
    for p in [*pieces, piece]:
        d = _DECLARATOR.match(p.split("=", 1)[0])
        if not d:
            continue
        outer, inner = _size(dims, consts), _size(d.group(2), consts)
        size = None if outer is None or inner is None else outer * inner
        found.append(Declared(prefix + d.group(1), gl_type, size, pos))
    return found


def declared_outputs(text: str) -> list[Declared]:
    """The user-defined outputs a vertex shader's ``text`` declares, arrays at their full size
    (built-ins ``gl_*`` and the ``gl_PerVertex`` block left out: they are not varyings)."""
    code = _COMMENT.sub(lambda m: "\n" * m.group(0).count("\n") + " ", text)
    consts = {}
    for m in _CONST.finditer(code):
        name, value = (m.group(1), m.group(2)) if m.group(1) else (m.group(3), m.group(4))
        consts[name] = int(value)
    found: list[Declared] = []
    for m in _OUT_BLOCK.finditer(code):
        if m.group(1).startswith("gl_"):
            continue
        count = _size(m.group(4), consts)
        for member in _MEMBER.finditer(m.group(2)):
            for d in _declarators(
                member.group(1), member.group(2), member.group(3), consts, m.group(1) + ".", m.start()
            ):
                size = None if d.size is None or count is None else d.size * count
                found.append(Declared(d.name, d.gl_type, size, d.pos))
    for m in _OUT_VAR.finditer(code):
        found += [
            d
            for d in _declarators(m.group(1), m.group(2), m.group(3), consts, "", m.start())
            if not d.name.startswith("gl_")
        ]
    return sorted(found, key=lambda d: d.pos)


def too_many_outputs(src: ShaderSource) -> list[ErrorInfo]:
    """The vertex shader's outputs past :data:`OUTPUT_COMPONENTS`: the link error the course's
    driver may give, and what took Mesa's separable link down (harness/program/capture.py)."""
    text = _Text.of(src)
    outputs = declared_outputs(src.text)
    total = sum(d.components or 0 for d in outputs)
    if total <= OUTPUT_COMPONENTS:
        return []
    biggest = max(outputs, key=lambda d: d.components or 0)
    file, line = src.origin(text.line(biggest.pos))
    shape = f"{biggest.gl_type}[{biggest.size}]" if (biggest.size or 1) > 1 else biggest.gl_type
    return [
        ErrorInfo(
            "link-error",
            f"the vertex shader's outputs take {total:,} components ({biggest.name}: {shape} alone "
            f"takes {biggest.components:,}), more than the {OUTPUT_COMPONENTS} a vertex shader may hand "
            "on (GL_MAX_VARYING_COMPONENTS): a driver may refuse to link it; hand on only what the "
            "fragment shader needs (eq. 7 needs a position and a normal)",
            file,
            line,
            "vertex",
        )
    ]
