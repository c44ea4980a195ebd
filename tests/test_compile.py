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
