"""Hostile hand-ins for issue 24, item 6 (verdicts, first half): loops that never end, in every
form and either stage; local arrays of several sizes around the driver's limit; code before
``#version``; every compatibility built-in. Each must get its own verdict and message, never a
pass, a crash or a timeout (the draw budget stops a loop after two renders)."""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from budget_shaders import ENDLESS_FRAG, ENDLESS_VERT, HEAVY_FRAG, HEAVY_VERT, REF_FRAG, REF_VERT, frag_with, vert_with  # noqa: E402
from hostile_corpus import Hostile, _write, course_zip  # noqa: E402


def _pair(name: str, vert: str, frag: str, status: str, fragment: str) -> Hostile:
    student = f"v1-{name}"
    return Hostile(name, _write(f"{student}.zip", course_zip(vert.encode(), frag.encode())), student, status, fragment)


TOO_SLOW = "too-slow: a shader takes far too long"  # the row's message: the diagnosis (its evidence: the reports)
SUBMISSIONS: list[Hostile] = []
SUBMISSIONS += [_pair(n, REF_VERT, frag_with(c), "failed", TOO_SLOW) for n, c in ENDLESS_FRAG.items()]
SUBMISSIONS += [_pair(n, vert_with(c), REF_FRAG, "failed", TOO_SLOW) for n, c in ENDLESS_VERT.items()]
SUBMISSIONS.append(_pair("heavy-but-correct", HEAVY_VERT, HEAVY_FRAG, "passed", ""))


def _array(decl: str, top: str = "") -> str:
    """The reference fragment shader with a local array ``big`` declared (``top``: lines before
    main) and used with an index the compiler cannot know, so that it is not optimized away."""
    use = (
        "    big[int(gl_FragCoord.x) % 8] = big[3];\n    L_o.x += 0.0 * float(big[int(gl_FragCoord.y) % 8] == big[3]);"
    )
    frag = frag_with(use).replace("void main()\n{\n", "void main()\n{\n    " + decl + "\n", 1)
    return frag.replace("void main()\n{\n", top + "void main()\n{\n", 1) if top else frag


_BIG = "compile-error"  # the array's size and line: tests/test_compile.py
for name, decl, top, fragment in [
    ("array-100000", "float big[100000];", "", _BIG),
    ("array-65536", "float big[65536];", "", _BIG),
    ("array-vec4-20000", "vec4 big[20000];", "", _BIG),
    ("array-mat4-5000", "mat4 big[5000];", "", _BIG),
    ("array-sized-by-const", "float big[M];", "const int M = 131072;\n", _BIG),
    ("array-sized-by-define", "int big[N];", "#define N 80000\n", _BIG),
    # 65,535 floats compile, but 256 KB per pixel make a render 274 times the reference's (render_budget.py)
    ("array-65535", "float big[65535];", "", TOO_SLOW),
    ("array-4096", "float big[4096];", "", None),
    ("array-1000", "float big[1000];", "", None),
]:
    SUBMISSIONS.append(_pair(name, REF_VERT, _array(decl, top), "failed" if fragment else "passed", fragment or ""))

_VERSION = "compile-error"  # Mesa's "#version must appear on the first line" at the line: tests/test_compile.py
for name, before in [
    ("declaration-before-version", "float x;\n"),
    ("define-before-version", "#define PI 3.14159\n"),
    ("semicolon-before-version", "// task 3\n;\n"),
    ("precision-before-version", "precision highp float;\n"),
    ("word-before-version", "task3\n"),
]:
    SUBMISSIONS.append(_pair(name, before + REF_VERT, REF_FRAG, "failed", _VERSION))
SUBMISSIONS.append(_pair("code-before-version-frag", REF_VERT, "uniform float t;\n" + REF_FRAG, "failed", _VERSION))
SUBMISSIONS.append(
    _pair("comments-before-version", "\n// name: A. Student\n/* task 3 */\n" + REF_VERT, REF_FRAG, "passed", "")
)

_COMPAT_V = """#version 120
attribute vec3 position;
attribute vec3 normal;
uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
uniform mat3 normalMatrix;
varying vec3 worldPosition;
varying vec3 worldNormal;
void main() {
    vec4 p = model * vec4(position, 1.0);
    worldPosition = p.xyz;
    worldNormal = normalMatrix * normal;
    gl_Position = projection * view * p;
    EXTRA
}
"""
_COMPAT_F = (
    REF_FRAG.replace("#version 330 core", "#version 120")
    .replace("in vec3", "varying vec3")
    .replace("out vec4 fragColor;", "")
    .replace("fragColor =", "gl_FragColor =")
)
for builtin, extra in [
    ("gl_ModelViewMatrix", "gl_Position = gl_ProjectionMatrix * gl_ModelViewMatrix * vec4(position, 1.0);"),
    ("gl_ModelViewProjectionMatrix", "gl_Position = gl_ModelViewProjectionMatrix * vec4(position, 1.0);"),
    ("gl_ProjectionMatrix", "gl_Position = gl_ProjectionMatrix * view * p;"),
    ("gl_NormalMatrix", "worldNormal = gl_NormalMatrix * normal;"),
    ("gl_Vertex", "gl_Position = projection * view * model * gl_Vertex;"),
    ("gl_Normal", "worldNormal = mat3(model) * gl_Normal;"),
]:
    SUBMISSIONS.append(
        _pair(f"compat-{builtin}", _COMPAT_V.replace("EXTRA", extra), _COMPAT_F, "failed", "core-profile")
    )
SUBMISSIONS.append(_pair("compat-none", _COMPAT_V.replace("EXTRA", ""), _COMPAT_F, "passed", ""))
