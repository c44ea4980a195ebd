"""The C++ scanner: comments, raw strings and string literals, in one pass however ill-formed."""

from __future__ import annotations

import time

from harness.submission import cpp

VERT = "#version 330 core\nin vec3 p;\nvoid main() { gl_Position = vec4(p, 1.0); }\n"


def test_literals_kinds_and_bodies():
    text = (
        '// a "comment"\n'
        'const char* a = R"(raw "quoted")";\n'
        'const char* b = R"glsl(x )" y)glsl";\n'
        '/* R"( not a raw string */\n'
        'const char* c = "plain \\"s\\"";\n'
        "char q = '\"';\n"
    )
    got = [(kind, body) for kind, _, _, body, _ in cpp.literals(text)]
    assert got == [
        ("comment", ""),
        ("raw", 'raw "quoted"'),
        ("raw", 'x )" y'),
        ("comment", ""),
        ("string", 'plain \\"s\\"'),
    ]


def test_unclosed_raw_string_is_not_a_literal():
    text = 'R"x(never closed\nconst char* s = "after";\nR"x(\n'
    got = [(kind, body) for kind, _, _, body, _ in cpp.literals(text)]
    assert got == [("string", "after")]


def test_a_raw_string_closes_at_its_own_delimiter_after_its_opening():
    text = ')a" R"a(body)b" still)a" R"b(two)b"'
    got = [(kind, body) for kind, _, _, body, _ in cpp.literals(text)]
    assert got == [("raw", 'body)b" still'), ("raw", "two")]


def test_many_unclosed_raw_strings_are_linear():
    """32,000 unclosed ``R"delim(`` with distinct delimiters (277 kB): each searched the rest of
    the text for its own closing (2.8 s; 8,000 in 70 kB: 0.3 s). A shader after them is found."""
    openers = "".join(f'R"d{i}(\n' for i in range(32_000))
    text = openers + 'const char* vs = R"glsl(' + VERT + ')glsl";\n'
    assert len(openers) > 270_000
    t0 = time.perf_counter()
    got = [(kind, body) for kind, _, _, body, _ in cpp.literals(text)]
    dt = time.perf_counter() - t0
    print(f"cpp.literals, 32,000 unclosed raw strings, {len(text) // 1000} kB: {dt:.2f} s")
    assert got == [("raw", VERT)]


def test_unterminated_comment_runs_to_the_end():
    got = [kind for kind, *_ in cpp.literals('const char* s = "a"; /* R"(x)" "b"')]
    assert got == ["string", "comment"]


def test_line_counter():
    text = "a\nb\nc\nd"
    line_of = cpp.LineCounter(text)
    assert [line_of(o) for o in (0, 2, 4, 6)] == [1, 2, 3, 4]
    assert line_of(2) == 2  # going back starts over
