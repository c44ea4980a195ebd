"""The C++ lexer (tree-sitter-cpp, held to the standard's rules): every literal form the standard
allows, as the compiler reads it, in one pass however ill-formed; real files' shaders found."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import zipfile
from pathlib import Path

import pytest
from helpers import ROOT, SHADERS

from harness.submission import cpp
from harness.submission.discovery import find_candidates, load_submission
from harness.submission.source import ShaderSource

VERT = "#version 330 core\nin vec3 p;\nvoid main() { gl_Position = vec4(p, 1.0); }\n"
FRAG = "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n"
REAL = Path(__file__).parent / "real_cpp"


def kinds(text):
    return [(kind, body) for kind, _, _, body, _ in cpp.literals(text)]


def joined(text):
    """Each run of adjacent literals as the one string the compiler makes of it."""
    return ["".join(piece for piece, _ in run) for run in cpp.string_runs(text, cpp.literals(text))]


def test_literals_kinds_and_bodies():
    text = (
        '// a "comment"\n'
        'const char* a = R"(raw "quoted")";\n'
        'const char* b = R"glsl(x )" y)glsl";\n'
        '/* R"( not a raw string */\n'
        'const char* c = "plain \\"s\\"";\n'
        "char q = '\"';\n"
    )
    assert kinds(text) == [
        ("comment", ""),
        ("raw", 'raw "quoted"'),
        ("raw", 'x )" y'),
        ("comment", ""),
        ("string", 'plain \\"s\\"'),
    ]


@pytest.mark.parametrize(
    "delim",
    ['""', '"', "glsl", "'", "a\"b'c", "::", "-->", "{}[]#<>%:;.?*+-/^&|~!=,", "_x1"[:3], "0123456789abcdef"],
    ids=lambda d: repr(d),
)
def test_raw_string_with_any_legal_delimiter(delim):
    """A d-char is any basic source character but space, ( ) \\ and controls, 16 at most; ``""``
    (``R\"\"\"(...)\"\"\"``) is the 2016 hand-in's. tree-sitter-cpp 0.23 refuses 16 characters."""
    delim = delim[:16]
    text = f'const char* vs = R"{delim}({VERT}){delim}";\nconst char* after = "x";\n'
    assert kinds(text) == [("raw", VERT), ("string", "x")]


@pytest.mark.parametrize(
    "delim, why",
    [
        ("0123456789abcdefg", "17 characters"),
        ("a b", None),
        ("a\\b", None),
        ("a)b", "')'"),
        ("a@b", "'@'"),
        ("é", "'é'"),
        ("a\tb", None),
        ("a\x01b", "'\\x01'"),
    ],
    ids=["17-chars", "space", "backslash", "paren", "at", "non-basic", "tab", "control"],
)
def test_an_illegal_delimiter_is_not_a_raw_string(delim, why):
    text = f'const char* vs = R"{delim}({VERT}){delim}";\n'
    got = cpp.read(text)
    assert [lit for lit in got.literals if lit.kind == "raw"] == []
    assert not any(VERT in "".join(p for p, _ in run) for run in cpp.string_runs(text, got.literals))
    if why:
        assert any("not allowed in C++" in n and why in n for n in got.notes), got.notes


def test_a_raw_string_closes_at_its_own_delimiter_after_its_opening():
    text = 'x = ")a\\""; y = R"a(body)b" still)a"; z = R"b(two)b";'
    assert [b for k, b in kinds(text) if k == "raw"] == ['body)b" still', "two"]


def test_raw_string_with_a_closing_of_another_delimiter_inside():
    text = 'auto s = R"x(a )" b )y" c)x"; auto t = "after";'
    assert kinds(text) == [("raw", 'a )" b )y" c'), ("string", "after")]


@pytest.mark.parametrize("prefix", ["", "u8", "u", "U", "L"])
def test_prefixes_on_raw_and_ordinary_literals(prefix):
    text = f'auto a = {prefix}R"({VERT})";\nauto b = {prefix}"{FRAG.encode("unicode_escape").decode()}";\n'
    assert joined(text) == [VERT, FRAG]


def test_unclosed_raw_string_runs_to_the_end_as_the_compiler_reads_it():
    text = 'R"x(never closed\nconst char* s = "after";\nR"x(\n'
    got = cpp.read(text)
    assert got.literals == [] and not got.complete
    assert got.notes == [
        'line 1: the raw string R"x( is never closed by )x" (the compiler rejects the file); '
        "the rest of the file is inside it"
    ]


def test_many_unclosed_raw_strings_are_linear():
    """32,000 unclosed ``R"delim(`` with distinct delimiters (277 kB): the first is never closed,
    so the rest of the file is its text (the shader after them too, as the compiler reads it).
    Hand-written scanning: 0.07 s; the lexer: see the commit."""
    openers = "".join(f'R"d{i}(\n' for i in range(32_000))
    text = openers + 'const char* vs = R"glsl(' + VERT + ')glsl";\n'
    t0 = time.perf_counter()
    got = cpp.read(text)
    print(f"cpp.read, 32,000 unclosed raw strings, {len(text) // 1000} kB: {time.perf_counter() - t0:.3f} s")
    assert got.literals == [] and "never closed" in got.notes[0]


def test_adjacent_literals_mixed_raw_and_ordinary_with_comments_and_splices_between():
    text = (
        'const char* vs = "#version 330 core\\n"  // the version\n'
        '    /* then */ R"(in vec3 p;\n)" \\\n'
        '    u8"void main() { gl_Position = vec4(p, 1.0); }\\n";\n'
    )
    assert joined(text) == [VERT]


def test_code_or_a_char_literal_between_literals_starts_a_new_run():
    assert joined('a = "x" "y"; b = "z"; c = "p" \'q\' "r";') == ["xy", "z", "p", "r"]


def test_escapes_decoded_as_the_compiler_does():
    text = r'auto s = "a\n\t\"\\\'\?\101\x41\u00e9\U0001F600\0z";'
    assert joined(text) == ["a\n\t\"\\'?AAé😀\0z"]


def test_a_hex_escape_takes_every_hex_digit_after_it():
    """As in C++: ``"\\x20330"`` is one escape (out of range for char), so students end the literal
    (``"\\x20" "330"``) to stop it."""
    assert joined(r'auto s = "\x41BC"; auto t = "\x41" "BC";') == ["\u41bc", "ABC"]


def test_line_splice_inside_an_ordinary_literal_and_kept_in_a_raw_one():
    text = 'auto s = "ab\\\ncd"; auto r = R"(ab\\\ncd)";'
    assert joined(text) == ["abcd", "ab\\\ncd"]


def test_a_splice_continues_a_line_comment():
    text = '// a comment \\\n"still the comment"\nauto s = "code";'
    assert kinds(text) == [("comment", ""), ("string", "code")]


def test_trigraph_like_sequences_are_kept():
    """C++17 removed trigraphs and MSVC never applied them by default: ``??/`` stays three characters."""
    assert joined('auto s = "a??/n??="; auto r = R"(??/)";') == ["a??/n??=", "??/"]


def test_literals_in_define_bodies_one_line_spliced_and_a_raw_string_over_lines():
    text = (
        '#define VS "#version 330 core\\n" \\\n'
        '    "in vec3 p;\\nvoid main() { gl_Position = vec4(p, 1.0); }\\n"\n'
        '#define FS R"(' + FRAG + ')"\n'
        'const char* other = "x";\n'
    )
    assert joined(text) == [VERT, FRAG, "x"]


def test_literals_of_two_defines_are_not_joined():
    assert joined('#define A "x"\n#define B "y"\n') == ["x", "y"]


def test_a_stringizing_macro_is_named_not_expanded():
    """``#define GLSL(x) #x`` needs the preprocessor, which the harness does not run; the note says
    what to hand in instead."""
    text = "#define GLSL(src) #src\nconst char* vs = GLSL(void main() { gl_Position = vec4(0.0); });\n"
    assert cpp.read(text).stringizing == [("GLSL", 1)]
    assert cpp.read("#define CAT(a, b) a ## b\n#define S(...) #__VA_ARGS__\n").stringizing == [("S", 2)]


def test_non_ascii_text_keeps_character_offsets():
    text = '// é ü 😀\nconst char* s = R"(é)"; const char* t = "ü";'
    got = cpp.read(text)
    for lit in got.literals[1:]:
        assert text[lit.at : lit.at + len(lit.body)] == lit.body
    assert [lit.body for lit in got.literals] == ["", "é", "ü"]


def test_unterminated_comment_runs_to_the_end():
    assert [k for k, _ in kinds('const char* s = "a"; /* R"(x)" "b"')] == ["string", "comment"]


def test_line_counter():
    text = "a\nb\nc\nd"
    line_of = cpp.LineCounter(text)
    assert [line_of(o) for o in (0, 2, 4, 6)] == [1, 2, 3, 4]
    assert line_of(2) == 2  # going back starts over


def test_glsl_lines_map_to_the_cpp_lines(tmp_path):
    """Each GLSL line maps to the C++ line its first character is on: raw strings line by line,
    adjacent literals literal by literal, a splice moving on one line."""
    cpp_text = (
        "// header\n"  # 1
        'const char* vs = R"""(#version 330 core\n'  # 2
        "in vec3 p;\n"  # 3
        'void main() { gl_Position = vec4(p, 1.0); })""";\n'  # 4
        "const char* fs =\n"  # 5
        '  "#version 330 core\\n"   // 6\n'
        '  "out vec4 c;\\nvoid main() \\\n'  # 7
        '{ c = vec4(1.0); }\\n";\n'  # 8
    )
    (tmp_path / "main.cpp").write_text(cpp_text)
    found = find_candidates(tmp_path)
    v, f = sorted(found.candidates, key=lambda c: c.stage, reverse=True)
    assert v.stage == "vertex" and v.how == "raw string" and v.first_line == 2 and v.line_numbers is None
    assert f.how == "string literals" and f.line_numbers == [6, 7, 7, 8]
    assert f.text == "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n"


def test_budget_stops_a_file_the_parser_would_take_minutes_on(tmp_path):
    """1 MB of ``a<`` took tree-sitter 17 s (GLR stacks); the step budget stops it with a note,
    and the hand-in's other files are still read."""
    (tmp_path / "a.cpp").write_text('const char* s = "x";\nint x = ' + "a<" * 500_000 + ";\n")
    (tmp_path / "b.cpp").write_text(f'const char* v = R"({VERT})"; const char* f = R"({FRAG})";\n')
    found = find_candidates(tmp_path)
    assert [c.path for c in found.candidates] == ["b.cpp", "b.cpp"]
    assert any(n.startswith("a.cpp read as C++, line 1: reading it as C++ took more than") for n in found.notes)


def _real_pairs():
    return {
        "levox": [REAL / "hansielneff-levox/src/shader_source.h"],
        "graphics-net": sorted((REAL / "trmcnealy-Graphics.NET/runtime.Graphics.NET/glsl_shaders").glob("chart_*.hpp")),
        "theabyss": [REAL / "Pikby-TheAbyss/Linux/shaders.h"],
    }


# the shaders as the compiler makes them of each real file, written out by hand from the files
REAL_EXPECTED = {
    "levox": (
        "\n#version 330 core\nlayout (location = 0) in vec3 aPos;\n\nuniform mat4 model;\nuniform mat4 view;\n"
        "uniform mat4 projection;\n\nvoid main()\n{\n"
        "    gl_Position = projection * view * model * vec4(aPos, 1.0f);\n}\n",
        "\n#version 330 core\nout vec4 FragColor;\n\nvoid main()\n{\n"
        "    FragColor = vec4(1.0f, 0.5f, 0.2f, 1.0f);\n} \n",
    ),
    "graphics-net": (
        "\n#version 330\n\nuniform mat4 transform;\n\nin vec3 point;\n\nvoid main(void)\n{\n"
        "   gl_Position = transform * vec4(point.xyz, 1);\n}\n",
        "\n#version 330\n\nuniform vec4 color;\n\nout vec4 outputColor;\n\nvoid main(void)\n{\n"
        "   outputColor = color;\n}\n",
    ),
    "theabyss": (
        "#version 330 core\nlayout (location = 0) in vec3 position;\nvoid main()\n{\n"
        "gl_Position = vec4(position.x, position.y, position.z, 1.0);\n}",
        "#version 330 core\nout vec4 color;\nvoid main()\n{\ncolor = vec4(1.0f, 0.5f, 0.2f, 1.0f);\n}\n",
    ),
}


def _course_zip(tmp_path, files):
    """A hand-in as the course wants it: rtg/source/task3/<file>."""
    z = tmp_path / "handin.zip"
    with zipfile.ZipFile(z, "w") as zf:
        for f in files:
            zf.writestr(f"rtg/source/task3/{f.name}", f.read_bytes())
    return z


@pytest.mark.parametrize("name", sorted(REAL_EXPECTED))
def test_real_files_give_exactly_their_shaders(tmp_path, name):
    v, f, _ = load_submission(_course_zip(tmp_path, _real_pairs()[name]))
    assert (v.text, f.text) == REAL_EXPECTED[name]
    assert v.path.startswith("rtg/source/task3/") and f.path.startswith("rtg/source/task3/")


@pytest.mark.parametrize("name", sorted(REAL_EXPECTED))
def test_a_real_hand_in_is_graded_like_its_extracted_pair(tmp_path, checker, name):
    """The ZIP's verdict equals that of the extracted shaders checked as files (these shaders were
    written for other programs, so the verdict is a failure: what matters is that it is the same)."""
    v, f, _ = load_submission(_course_zip(tmp_path, _real_pairs()[name]))
    from_zip = checker.check(v, f)
    vert, frag = REAL_EXPECTED[name]
    (tmp_path / "task3.vert").write_text(vert)
    (tmp_path / "task3.frag").write_text(frag)
    as_files = checker.check(
        ShaderSource.from_file(tmp_path / "task3.vert"), ShaderSource.from_file(tmp_path / "task3.frag")
    )
    assert (from_zip.status, from_zip.score, from_zip.max_score) == (
        as_files.status,
        as_files.score,
        as_files.max_score,
    )
    assert [(c.id, c.passed) for c in from_zip.checks] == [(c.id, c.passed) for c in as_files.checks]
    assert [e.message for e in from_zip.errors] == [e.message for e in as_files.errors]


@pytest.mark.slow
def test_harness_check_grades_a_2016_style_hand_in_with_triple_quote_raw_strings(tmp_path):
    """The issue's hand-in: the reference pair in ``R\"\"\"(...)\"\"\"`` in rtg/source/task3/Renderer.cpp
    (it said "found no shader files at all", 0/20); a compile error names the C++ line."""
    ref_v = (SHADERS / "reference/task3.vert").read_text()
    ref_f = (SHADERS / "reference/task3.frag").read_text()
    renderer = (
        '#include "Renderer.h"\n\nnamespace\n{\n'
        f'\tconst char* vs_source = R"""({ref_v})""";\n\n'
        f'\tconst char* fs_source = R"""({ref_f})""";\n}}\n\nvoid Renderer::render() {{}}\n'
    )
    z = tmp_path / "handin.zip"
    with zipfile.ZipFile(z, "w") as zf:
        zf.writestr("rtg/source/task3/Renderer.cpp", renderer)
        zf.writestr("rtg/source/task3/Renderer.h", "#pragma once\nclass Renderer { public: void render(); };\n")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    p = subprocess.run(
        [sys.executable, "-m", "harness", "check", str(z), "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=300,
    )
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["passed"] and doc["score"] == doc["max_score"] == 20
    broken = renderer.replace("void main()", "float broken = undefined_name;\nvoid main()", 1)
    with zipfile.ZipFile(z, "w") as zf:
        zf.writestr("rtg/source/task3/Renderer.cpp", broken)
    p = subprocess.run(
        [sys.executable, "-m", "harness", "check", str(z), "--json"],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env=env,
        timeout=300,
    )
    doc = json.loads(p.stdout)
    line = broken.split("\n").index(next(x for x in broken.split("\n") if "undefined_name" in x)) + 1
    assert p.returncode == 1 and doc["errors"][0]["file"] == "rtg/source/task3/Renderer.cpp"
    assert doc["errors"][0]["line"] == line, doc["errors"]


# ---------------------------------------------------------------- conditional groups


def bodies(text):
    return [(lit.body, [(g.directive, g.want) for g in lit.guards]) for lit in cpp.read(text).literals]


@pytest.mark.parametrize(
    "opening, live",
    [
        ("#if 0", False),
        ("#if false", False),
        ("#if 1", True),
        ("#if true", True),
        ("# if (0)", False),
        ("#if 0 // old", False),
        ("#if 1 && 0", False),
        ("#if 0 || 2 > 1", True),
        ("#if !1", False),
        ("#define NEW\n#ifdef NEW", True),
        ("#define NEW\n#ifndef NEW", False),
        ("#define NEW\n#undef NEW\n#ifdef NEW", False),
        ("#define V 2\n#if V >= 3", False),
        ("#define V 3\n#if defined(V) && V >= 3", True),
        ("#undef OLD\n#if defined OLD", False),
        ("#if \\\n0", False),
    ],
)
def test_a_branch_the_file_decides_is_kept_or_dropped(opening, live):
    text = f'{opening}\nauto a = "in";\n#else\nauto b = "else";\n#endif\nauto c = "after";\n'
    assert bodies(text) == ([("in", [])] if live else [("else", [])]) + [("after", [])]


def test_an_elif_chain_takes_the_first_true_branch_only():
    text = '#if 0\n"a"\n#elif 1\n"b"\n#elif 1\n"c"\n#else\n"d"\n#endif\n'
    assert bodies(text) == [("b", [])]


def test_nested_groups_inside_a_dead_one_are_dead():
    text = '#if 0\n#if 1\n"a"\n#else\n"b"\n#endif\n"c"\n#else\n"d"\n#endif\n'
    assert bodies(text) == [("d", [])]


def test_an_undecided_branch_keeps_its_guards():
    text = '#ifdef OLD\n"a"\n#elif defined(GL2)\n"b"\n#else\n"c"\n#endif\n"d"\n'
    assert bodies(text) == [
        ("a", [("#ifdef OLD", True)]),
        ("b", [("#ifdef OLD", False), ("#elif defined(GL2)", True)]),
        ("c", [("#ifdef OLD", False), ("#elif defined(GL2)", False)]),
        ("d", []),
    ]


def test_an_undecided_expression_is_evaluated_under_the_hand_ins_defines():
    (g,) = cpp.read('#if defined(A) && !defined(B)\n"x"\n#endif\n').literals[0].guards
    assert cpp.evaluate(g.expr) is None
    assert cpp.evaluate(g.expr, {"A"}) == 1 and cpp.evaluate(g.expr, {"A", "B"}) == 0
    (h,) = cpp.read('#if __has_include(<x.h>)\n"x"\n#endif\n').literals[0].guards
    assert cpp.evaluate(h.expr, {"A"}) is None  # not evaluated here: undecidable


def test_a_define_in_an_undecided_branch_leaves_the_macro_undecided():
    text = '#ifdef DEBUG\n#define NEW\n#endif\n#ifdef NEW\n"a"\n#endif\n'
    ((body, guards),) = bodies(text)
    assert guards == [("#ifdef NEW", True)]
    assert cpp.read(text).defines == {"NEW"}


def test_directives_inside_raw_strings_and_comments_are_not_the_files():
    text = 'auto s = R"(\n#if 0\n)";\n/*\n#if 0\n*/\nauto t = "live";\n'
    assert [b for b, _ in bodies(text)] == ["\n#if 0\n", "", "live"]  # the raw string, the comment, "live"


def test_unbalanced_directives_do_not_raise():
    assert bodies('#endif\n#else\n"a"\n#if 0\n"b"\n') == [("a", [])]


# ---------------------------------------------------------------- line splices (translation phase 2)


@pytest.mark.parametrize(
    "opener, closer",
    [
        ('R\\\n"(', ')"'),
        ('u\\\n8R"(', ')"'),
        ('u8\\\nR"(', ')"'),
        ('L\\\nR\\\n"glsl(', ')glsl"'),
    ],
    ids=["R-splice-quote", "u-splice-8", "u8-splice-R", "two-splices"],
)
def test_a_splice_in_a_raw_strings_prefix_is_removed(opener, closer):
    text = f"const char* vs = {opener}{VERT}{closer};\n"
    assert joined(text) == [VERT]


def test_a_splice_inside_a_raw_string_is_kept_verbatim():
    text = 'auto s = R"(a\\\nb)";\n'
    assert joined(text) == ["a\\\nb"]


def test_a_splice_does_not_close_a_raw_string_early():
    """``)\\<newline>"`` inside a raw string is not its end (the splice is kept there)."""
    text = 'auto s = R"(a)\\\n")";\nauto t = "x";\n'
    assert joined(text) == ['a)\\\n"', "x"]


def test_a_splice_in_a_delimiter_makes_it_illegal():
    got = cpp.read('auto s = R"gl\\\nsl(x)gl\\\nsl";\n')
    assert [lit.kind for lit in got.literals if lit.kind == "raw"] == []
    assert "line splice" in got.notes[0]


def test_splices_between_adjacent_literals_and_inside_an_escape():
    """Phase 2 before escapes: ``\\\\<newline>n`` is ``\\n`` (a backslash and n), ``\\\\<newline>41``
    the octal escape ``\\41`` (!), ``\\x4\\<newline>2`` the hex escape ``\\x42`` (B)."""
    text = 'auto s = "#version 330 core\\\\\n\\n" \\\n  "x\\\\\n41" "\\x4\\\n2" "\\\nok";\n'
    assert joined(text) == ["#version 330 core\\nx!Bok"]


def test_lines_after_splices_are_the_files_lines(tmp_path):
    cpp_text = (
        "// a \\\n"  # 1: a line comment spliced on to line 2
        "still the comment\n"  # 2
        "const char* vs = R\\\n"  # 3
        '"(#version 330 core\n'  # 4
        "in vec3 p;\n"  # 5
        'void main() { gl_Position = vec4(p, 1.0); })";\n'  # 6
        "const char* fs = \\\n"  # 7
        '"#version 330 core\\n" \\\n'  # 8
        '"out vec4 c;\\nvoid main() { c = vec4(1.0); }\\n";\n'  # 9
    )
    (tmp_path / "main.cpp").write_text(cpp_text)
    v, f = sorted(find_candidates(tmp_path).candidates, key=lambda c: c.stage, reverse=True)
    assert (v.how, v.first_line, v.text) == ("raw string", 4, VERT.rstrip("\n"))
    assert f.how == "string literals" and f.line_numbers == [8, 9, 9, 9]


def test_many_splices_are_linear():
    text = "int x = 1; \\\n" * 50_000 + f'const char* vs = R"({VERT})";\n'
    t0 = time.perf_counter()
    got = cpp.read(text)
    print(f"cpp.read, 50,000 splices: {time.perf_counter() - t0:.3f} s")
    assert [lit.body for lit in got.literals] == [VERT]
