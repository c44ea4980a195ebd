"""Students' files as they come: CRLF, BOM, Latin-1, blank lines before #version, no #version."""

from __future__ import annotations

import pytest

from harness.program.compile import BuildError, build_program, prepare
from harness.submission.source import ShaderSource

FRAG = "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n"
VERT = "void main() {\n    gl_Position = vec4(0.0, 0.0, 0.0, 1.0);\n}\n"


def build(renderer, vert_bytes: bytes, frag_bytes: bytes = FRAG.encode()):
    return build_program(
        renderer.ctx, ShaderSource.from_bytes(vert_bytes, "s.vert"), ShaderSource.from_bytes(frag_bytes, "s.frag")
    )


@pytest.mark.parametrize(
    "data",
    [
        b"\xef\xbb\xbf#version 330 core\r\n" + VERT.replace("\n", "\r\n").encode(),  # BOM + CRLF
        b"\n\n// a comment first\n#version 330 core\n" + VERT.encode(),  # blank lines before #version
        b"#version 330 core\n// K\xfcrzeste L\xf6sung\n" + VERT.encode(),  # Latin-1 comment
        VERT.encode(),  # no #version at all
    ],
)
def test_accepts_what_students_hand_in(renderer, data):
    build(renderer, data).release()


@pytest.mark.parametrize(
    "prefix, line",
    [
        ("#version 330 core\n", 3),
        ("", 2),  # the harness adds #version and a #line directive
        ("\n\n\n#version 330 core\n", 6),  # #version moved up, numbering kept
        ("\xef\xbb\xbf#version 330 core\r\n", 3),
    ],
)
def test_errors_keep_the_students_line_numbers(renderer, prefix, line):
    text = prefix + "void main() {\n    gl_Position = vec4(0.0) +;\n}\n"
    with pytest.raises(BuildError) as e:
        build(renderer, text.encode("utf-8").replace(b"\xc3\xaf\xc2\xbb\xc2\xbf", b"\xef\xbb\xbf"))
    err = e.value.errors[0]
    assert (err.kind, err.file, err.line, err.stage) == ("compile-error", "s.vert", line, "vertex")


def test_link_errors_are_link_errors(renderer):
    vert = b"#version 330 core\nout vec4 n;\nvoid main() { n = vec4(1); gl_Position = vec4(0); }\n"
    frag = b"#version 330 core\nin vec3 n;\nout vec4 c;\nvoid main() { c = vec4(n, 1); }\n"
    with pytest.raises(BuildError) as e:
        build(renderer, vert, frag)
    assert e.value.errors[0].kind == "link-error"
    assert any("vec4" in x.message and "vec3" in x.message for x in e.value.errors)


def test_prepare_leaves_a_first_line_version_alone():
    src = ShaderSource("#version 450\nvoid main(){}\n", "x")
    assert prepare(src).text == src.text


# ---- what the course's compiler rejects, or the course's setting cannot run (issue 24, item 6)
REF_V = (ROOT_SHADERS := __import__("helpers").SHADERS / "reference" / "task3.vert").read_text()
REF_F = (ROOT_SHADERS.parent / "task3.frag").read_text()


@pytest.mark.parametrize(
    "before, line",
    [
        ("float x;\n", 2),  # a declaration
        ("#define N 3\n", 2),  # a directive
        ("// a comment\n;\n", 3),  # a stray ';' after a comment
        ("precision mediump float;\n\n", 3),  # GLSL ES habit
        ("#extension GL_ARB_separate_shader_objects : enable\n", 2),
    ],
)
def test_code_before_version_is_the_compilers_error_at_the_students_line(renderer, before, line):
    with pytest.raises(BuildError) as e:
        build(renderer, (before + REF_V).encode(), REF_F.encode())
    err = e.value.errors[0]
    assert (err.kind, err.file, err.line, err.stage) == ("compile-error", "s.vert", line, "vertex")
    assert "#version must appear on the first line" in err.message


@pytest.mark.parametrize("before", ["\n\n", "// c\n/* a\n block */\n", "   \t\n"])
def test_blank_lines_and_comments_before_version_still_build(renderer, before):
    build(renderer, (before + REF_V).encode(), REF_F.encode()).release()


COMPAT_V = """#version 120
attribute vec3 position;
attribute vec3 normal;
varying vec3 worldPosition;
varying vec3 worldNormal;
uniform mat4 model, view, projection;
void main() {
    worldPosition = (model * vec4(position, 1.0)).xyz;
    worldNormal = mat3(model) * normal;
    gl_Position = EXPR;
}
"""
COMPAT_F = """#version 120
varying vec3 worldPosition;
varying vec3 worldNormal;
void main() { gl_FragColor = vec4(normalize(worldNormal), 1.0); }
"""


@pytest.mark.parametrize(
    "expr",
    [
        "gl_ModelViewProjectionMatrix * vec4(position, 1.0)",
        "gl_ProjectionMatrix * gl_ModelViewMatrix * vec4(position, 1.0)",
        "projection * view * model * gl_Vertex",
        "projection * vec4(gl_NormalMatrix * normal, 1.0)",
        "projection * view * model * vec4(gl_Normal, 1.0)",
        "gl_ModelViewMatrixInverseTranspose * vec4(position, 1.0)",
        "projection * view * model * gl_MultiTexCoord0",
    ],
)
def test_compatibility_builtins_fail_the_gate_with_the_core_profile_message(renderer, expr):
    with pytest.raises(BuildError) as e:
        build(renderer, COMPAT_V.replace("EXPR", expr).encode(), COMPAT_F.encode())
    err = e.value.errors[0]
    assert (err.kind, err.file, err.line, err.stage) == ("core-profile", "s.vert", 10, "vertex")
    assert "uniforms" in err.message and "compatibility" in err.message


def test_a_compatibility_builtin_in_a_comment_is_not_one(renderer):
    text = COMPAT_V.replace("EXPR", "projection * view * model * /* not gl_ModelViewMatrix */ vec4(position, 1.0)")
    text = text.replace("void main", "// gl_Vertex, gl_NormalMatrix: old habits\nvoid main")
    build(renderer, text.encode(), COMPAT_F.encode()).release()


def _with_array(decl: str) -> str:
    return REF_F.replace(
        "void main()\n{\n",
        decl + "\nvoid main()\n{\n" if decl.startswith("const") else "void main()\n{\n    " + decl + "\n",
        1,
    )


@pytest.mark.parametrize(
    "decl, values",
    [
        ("float big[100000];", 100_000),
        ("float big[65536];", 65_536),
        ("vec4 big[16384];", 65_536),
        ("mat4 big[4096];", 65_536),
        ("float[70000] big;", 70_000),
        ("int big[100000u];", 100_000),
    ],
)
def test_an_array_the_driver_cannot_compile_is_a_compile_error_with_its_size(renderer, decl, values):
    with pytest.raises(BuildError) as e:
        build(renderer, REF_V.encode(), _with_array(decl).encode())
    err = e.value.errors[0]
    assert (err.kind, err.file, err.line, err.stage) == ("compile-error", "s.frag", 20, "fragment")
    assert f"{values:,} values" in err.message


def test_an_array_sized_by_a_constant_is_measured(renderer):
    frag = REF_F.replace("void main()\n{\n", "const int N = 200000;\nvoid main()\n{\n    float big[N];\n", 1)
    with pytest.raises(BuildError) as e:
        build(renderer, REF_V.encode(), frag.encode())
    assert "200,000 values" in e.value.errors[0].message and e.value.errors[0].line == 21


@pytest.mark.parametrize("decl", ["float a[65535];", "vec4 a[16383];", "mat4 a[4095];", "float a[8];"])
def test_arrays_below_the_limit_build(renderer, decl):
    build(renderer, REF_V.encode(), _with_array(decl).encode()).release()


# a file without #version that needs 4.20: a uniform block at an explicit binding
_BINDING_FRAG = """layout(std140, binding = 2) uniform Light { vec4 colour; };
out vec4 c;
void main() { c = colour; }
"""


def test_a_file_without_version_is_compiled_at_the_lowest_version_its_features_need(renderer):
    from harness.program.compile import version_notes

    vert, frag = ShaderSource(VERT, "s.vert"), ShaderSource(_BINDING_FRAG, "s.frag")
    assert prepare(frag, "fragment").text.startswith("#version 420 core\n#line 1\n")
    assert prepare(vert, "vertex").text.startswith("#version 330 core\n")  # nothing in it needs more
    build_program(renderer.ctx, vert, frag).release()
    (note,) = version_notes(vert, frag)
    assert "s.frag has no #version" in note and "#version 420 core" in note and "layout(binding = 2) (s.frag:1)" in note


def test_a_compile_error_says_the_version_the_harness_supplied(renderer):
    with pytest.raises(BuildError) as e:
        build(renderer, b"void main() {\n    gl_Position = vec4(0.0) +;\n}\n")
    first = e.value.errors[0]
    assert first.line == 2 and "the file has no #version: the harness supplied #version 330 core" in first.message
    with pytest.raises(BuildError) as e:  # a file with its own #version: nothing said about versions
        build(renderer, b"#version 330 core\nvoid main() {\n    gl_Position = vec4(0.0) +;\n}\n")
    assert "#version" not in e.value.errors[0].message


def test_a_file_without_version_that_fails_is_tried_at_higher_versions(renderer):
    """A function the front end does not list (textureQueryLevels, GLSL 4.30) still builds: at the
    lowest version that compiles it, found by bisection."""
    frag = "uniform sampler2D t;\nout vec4 c;\nvoid main() { c = vec4(float(textureQueryLevels(t))); }\n"
    vert, fs = ShaderSource(VERT, "s.vert"), ShaderSource(frag, "q.frag")
    try:
        build_program(renderer.ctx, vert, fs).release()
    except BuildError as e:
        pytest.fail(f"not retried at the version asked for: {e}")
    from harness.program.compile import version_notes

    (note,) = version_notes(vert, fs)
    assert "q.frag has no #version" in note and "#version 430 core, the lowest at which it compiles" in note


# ---- issue 25 item 6: the checks read the front end's parse, not the text
def test_a_compatibility_builtin_behind_a_macro_is_found_at_its_use(renderer):
    text = COMPAT_V.replace("EXPR", "MVP * vec4(position, 1.0)").replace(
        "varying vec3 worldNormal;\n", "varying vec3 worldNormal;\n#define MVP gl_ModelViewProjectionMatrix\n"
    )
    with pytest.raises(BuildError) as e:
        build(renderer, text.encode(), COMPAT_F.encode())
    err = e.value.errors[0]
    assert (err.kind, err.line) == ("core-profile", 11) and "gl_ModelViewProjectionMatrix" in err.message


def test_a_compatibility_builtin_in_a_disabled_branch_is_not_one(renderer):
    text = COMPAT_V.replace("EXPR", "projection * view * model * vec4(position, 1.0)").replace(
        "void main", "#if 0\nuniform mat4 old = gl_ModelViewMatrix;\n#endif\nvoid main"
    )
    build(renderer, text.encode(), COMPAT_F.encode()).release()


def test_an_array_sized_by_an_expression_of_constants_is_measured(renderer):
    frag = REF_F.replace("void main()\n{\n", "const int K = 300;\nvoid main()\n{\n    float big[K * (K + 1)];\n", 1)
    with pytest.raises(BuildError) as e:
        build(renderer, REF_V.encode(), frag.encode())
    assert "90,300 values" in e.value.errors[0].message and e.value.errors[0].line == 21


@pytest.mark.parametrize(
    "before",
    ["/* #version 100\n */\n", "// #version 100\n", "\n# version 330 core\n"],
)
def test_version_is_read_from_the_parse(renderer, before):
    vert = before + REF_V if not before.endswith("core\n") else before + REF_V.split("\n", 1)[1]
    src = ShaderSource(vert, "s.vert")
    assert prepare(src).text.split("\n")[0].replace(" ", "") == "#version330core"
    build(renderer, vert.encode(), REF_F.encode()).release()


# ---- issue 25 item 6: glslang, the standard compiler, beside Mesa
_ES_V = """#version 300 es
in vec3 position;
uniform mat4 model, view, projection;
void main() { gl_Position = projection * view * model * vec4(position, 1.0); }
"""
_ES_F = """#version 300 es
precision mediump float;
uniform sampler2D tex;
out vec4 colour;
void main() {
    colour = LOOKUP(tex, vec2(0.5));
}
"""


def test_a_builtin_the_declared_version_removed_fails_the_build_at_its_line(renderer):
    with pytest.raises(BuildError) as e:
        build(renderer, _ES_V.encode(), _ES_F.replace("LOOKUP", "texture2D").encode())
    err = e.value.errors[0]
    assert (err.kind, err.file, err.line, err.stage) == ("compile-error", "s.frag", 6, "fragment")
    assert "'texture2D'" in err.message and "Mesa" in err.message and "#version 300 es" in err.message


def test_the_same_pair_with_texture_builds(renderer):
    build(renderer, _ES_V.encode(), _ES_F.replace("LOOKUP", "texture").encode()).release()


@pytest.mark.parametrize(
    "message, costs",
    [
        ("'texture2D' : no matching overloaded function found", True),
        ("'gl_FragColor' : undeclared identifier", True),
        ("'view' : undeclared identifier", False),  # the student's own name: Mesa would say so too
        ("'texture2D' : wrong operand types", False),
        ("'' :  syntax error, unexpected VEC3", False),
    ],
)
def test_only_a_removed_builtin_costs_the_build(message, costs):
    from harness.program.compile import _removed_name

    assert (_removed_name(message) is not None) == costs
