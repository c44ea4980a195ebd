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

Both read the front end's parse (:mod:`harness.submission.glsl`: glslang's preprocessor, then
tree-sitter-glsl), so a macro, a comment or a disabled ``#if`` branch reads as the compiler reads
it; an array size it cannot evaluate (a function of constants) is left to the compiler.
"""

from __future__ import annotations

from dataclasses import dataclass

from harness.result import ErrorInfo
from harness.submission.glsl import Glsl, parse
from harness.submission.source import ShaderSource

# built-in state a fixed-function application sets (a name, or the start of a family of names:
# gl_ModelViewMatrixInverseTranspose, gl_EyePlaneS), and the vertex attributes it feeds
_STATE_NAMES = frozenset({"gl_NormalScale", "gl_LightSource", "gl_LightModel", "gl_FrontMaterial", "gl_BackMaterial"})
_STATE_NAMES |= {"gl_FrontLightProduct", "gl_BackLightProduct", "gl_FrontLightModelProduct"}
_STATE_NAMES |= {"gl_BackLightModelProduct", "gl_ClipPlane", "gl_Fog", "gl_Point"}
_STATE_FAMILIES = ("gl_ModelViewProjectionMatrix", "gl_ModelViewMatrix", "gl_ProjectionMatrix", "gl_TextureMatrix")
_STATE_FAMILIES += ("gl_NormalMatrix", "gl_EyePlane", "gl_ObjectPlane")
_ATTRIBUTE_NAMES = frozenset({"gl_Vertex", "gl_Normal", "gl_Color", "gl_SecondaryColor", "gl_FogCoord"})
_ATTRIBUTE_NAMES |= {f"gl_MultiTexCoord{i}" for i in range(10)}
ARRAY_LIMIT = 65536  # values in one array: the crash measured above
_COMPONENTS = {"float": 1, "int": 1, "uint": 1, "bool": 1, "double": 1}
for _n in (2, 3, 4):
    for _p in ("", "i", "u", "b", "d"):
        _COMPONENTS[f"{_p}vec{_n}"] = _n
    _COMPONENTS[f"mat{_n}"] = _COMPONENTS[f"dmat{_n}"] = _n * _n
    for _m in (2, 3, 4):
        _COMPONENTS[f"mat{_n}x{_m}"] = _COMPONENTS[f"dmat{_n}x{_m}"] = _n * _m
_EXTERNAL = frozenset({"uniform", "buffer", "in", "out", "attribute", "varying", "shared"})


def _compatibility(name: str, stage: str) -> bool:
    if name in _STATE_NAMES or name.startswith(_STATE_FAMILIES):
        return True
    return stage == "vertex" and name in _ATTRIBUTE_NAMES


def compatibility_builtins(src: ShaderSource, stage: str) -> list[ErrorInfo]:
    """The compatibility built-ins the shader uses (its parse's identifiers: macros expanded,
    comments and disabled branches gone), one error at the first."""
    found = [(name, line) for name, line in parse(src, stage).identifiers if _compatibility(name, stage)]
    if not found:
        return []
    names = sorted({name for name, _ in found})
    file, line = src.origin(found[0][1])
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
    """Every array the driver cannot compile (:data:`ARRAY_LIMIT`), from the parse: sizes by
    literal, constant or macro (expanded by the preprocessor); an array whose size the front end
    cannot evaluate is left to the compiler. Uniform, buffer and interface arrays are the linker's."""
    errors = []
    for a in parse(src, stage).arrays:
        if a.storage in _EXTERNAL or a.elements is None or a.gl_type not in _COMPONENTS:
            continue
        values = a.elements * _COMPONENTS[a.gl_type]
        if values >= ARRAY_LIMIT:
            file, line = src.origin(a.line)
            errors.append(
                ErrorInfo(
                    "compile-error",
                    f"the array {a.name} holds {values:,} values ({a.gl_type}[{a.elements}]), "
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


@dataclass(frozen=True)
class Declared:
    """One output the vertex shader's source declares (a block's member as ``Block.member``)."""

    name: str
    gl_type: str
    size: int | None  # elements (1: not an array); None where the source's size cannot be read
    line: int  # where it is declared, a line of src.text

    @property
    def components(self) -> int | None:
        n = _COMPONENTS.get(self.gl_type)  # a struct output: its members are not counted (as before)
        return None if self.size is None or n is None else self.size * n


def declared_outputs(g: Glsl) -> list[Declared]:
    """The user-defined outputs the vertex shader's parse declares, arrays at their full size (a
    block's members times the block's array; built-ins ``gl_*`` and ``gl_PerVertex`` left out:
    they are not varyings)."""
    found = []
    for v in g.outputs:
        if v.block is not None and v.block.startswith("gl_"):
            continue
        inner, outer = g.elements(v.array), g.elements(v.block_array)
        size = None if inner is None or outer is None else inner * outer
        found.append(Declared(v.name, v.gl_type, size, v.line))
    return found


def too_many_outputs(src: ShaderSource) -> list[ErrorInfo]:
    """The vertex shader's outputs past :data:`OUTPUT_COMPONENTS`: the link error the course's
    driver may give, and what took Mesa's separable link down (harness/program/capture.py)."""
    outputs = declared_outputs(parse(src, "vertex"))
    total = sum(d.components or 0 for d in outputs)
    if total <= OUTPUT_COMPONENTS:
        return []
    biggest = max(outputs, key=lambda d: d.components or 0)
    file, line = src.origin(biggest.line)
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
