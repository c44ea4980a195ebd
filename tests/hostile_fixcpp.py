"""Hostile C++ and shader hand-ins of the three classes the red team broke (issue 24): shaders in
conditional groups (dead ones, undecided ones beside live ones), Unicode encodings other than
UTF-8 (Visual Studio's "Unicode" is UTF-16 LE with a BOM), and line splices where the standard
removes them (prefixes, between literals) or keeps them (inside raw strings). Each old shader has
the matrix-order mistake, so grading the wrong one fails the row."""

from __future__ import annotations

from hostile_corpus import REF_FRAG, REF_VERT, Hostile, _write, zip_of
from hostile_cpplex import _handin, _lines, _renderer

V, F = REF_VERT.decode(), REF_FRAG.decode()
OLD = V.replace("projection * view * p_world", "view * projection * p_world")
assert OLD != V
V_ES = V.replace("void main", "#ifdef GL_ES\nprecision highp float;\n#endif\nvoid main", 1)
LIVE = f'const char* vs_source = R"({V})";\nconst char* fs_source = R"({F})";\n'


def _old(name: str = "vs_old") -> str:
    return f'const char* {name} = R"({OLD})";\n'


def _plain(cpp: str) -> bytes:
    return f'#include "Renderer.h"\n{cpp}void Renderer::render() {{}}\n'.encode()


def _utf16_pair(student: str, codec: str, bom: bytes) -> object:
    files = {
        "rtg/assets/shaders/task3/task3.vert": bom + V.replace("\n", "\r\n").encode(codec),
        "rtg/assets/shaders/task3/task3.frag": bom + F.encode(codec),
    }
    return _write(f"{student}.zip", zip_of(files))


SUBMISSIONS: list[Hostile] = [
    # conditional groups
    Hostile(
        "fixcpp: #if 0 old shader after the live one",
        _handin("fixcpp-if0-after", _plain(LIVE + "#if 0\n" + _old("vs_source") + "#endif\n")),
        "fixcpp-if0-after",
        "passed",
    ),
    Hostile(
        "fixcpp: #if false, spliced directive",
        _handin("fixcpp-if-false", _plain("#if \\\nfalse\n" + _old("vs_source") + "#endif\n" + LIVE)),
        "fixcpp-if-false",
        "passed",
    ),
    Hostile(
        "fixcpp: #if 1 new #else old",
        _handin("fixcpp-if1-else", _plain(f"#if 1\n{LIVE}#else\n{_old()}#endif\n")),
        "fixcpp-if1-else",
        "passed",
    ),
    Hostile(
        "fixcpp: #ifdef of a macro defined nowhere, new shader in #else",
        _handin("fixcpp-ifdef-else", _plain(f"#ifdef OLD_SHADER\n{_old('vs_source')}#else\n{LIVE}#endif\n")),
        "fixcpp-ifdef-else",
        "passed",
    ),
    Hostile(
        "fixcpp: #ifdef of a macro the header defines",
        _handin(
            "fixcpp-ifdef-header",
            _plain(f"#ifdef USE_NEW\n{LIVE}#else\n{_old('vs_source')}#endif\n"),
            Renderer_h=b"#pragma once\n#define USE_NEW\n",
        ),
        "fixcpp-ifdef-header",
        "passed",
    ),
    Hostile(
        "fixcpp: #undef then #ifdef",
        _handin("fixcpp-undef", _plain(f"#define OLD\n#undef OLD\n#ifdef OLD\n{_old('vs_source')}#endif\n{LIVE}")),
        "fixcpp-undef",
        "passed",
    ),
    Hostile(
        "fixcpp: #if 1 inside #if 0",
        _handin("fixcpp-nested", _plain(f"#if 0\n#if 1\n{_old('vs_source')}#endif\n#endif\n{LIVE}")),
        "fixcpp-nested",
        "passed",
    ),
    Hostile(
        "fixcpp: #elif 1 after #if 0",
        _handin("fixcpp-elif", _plain(f"#if 0\n{_old('vs_source')}#elif 1\n{LIVE}#else\n{_old('x')}#endif\n")),
        "fixcpp-elif",
        "passed",
    ),
    Hostile(
        "fixcpp: GLSL's own #ifdef inside a raw string is not the file's",
        _handin(
            "fixcpp-glsl-ifdef",
            _renderer(
                f'R"({V_ES})"',
                f'R"({F})"',
            ),
        ),
        "fixcpp-glsl-ifdef",
        "passed",
    ),
    Hostile(
        "fixcpp: every shader under #if 0",
        _handin("fixcpp-all-dead", _plain("#if 0\n" + LIVE + "#endif\n")),
        "fixcpp-all-dead",
        "failed",
        "no vertex and fragment shader",
    ),
    # encodings
    Hostile(
        "fixcpp: C++ in UTF-16 BE with a BOM",
        _handin("fixcpp-utf16be", b"\xfe\xff" + _plain(LIVE).decode().encode("utf-16-be")),
        "fixcpp-utf16be",
        "passed",
    ),
    Hostile(
        "fixcpp: C++ in UTF-16 LE without a BOM, CRLF",
        _handin("fixcpp-utf16-nobom", _plain(LIVE).decode().replace("\n", "\r\n").encode("utf-16-le")),
        "fixcpp-utf16-nobom",
        "passed",
    ),
    Hostile(
        "fixcpp: C++ in UTF-8 with a BOM",
        _handin("fixcpp-utf8-bom", b"\xef\xbb\xbf" + _plain(LIVE)),
        "fixcpp-utf8-bom",
        "passed",
    ),
    Hostile(
        "fixcpp: .vert/.frag in UTF-16 LE with a BOM",
        _utf16_pair("fixcpp-glsl-utf16le", "utf-16-le", b"\xff\xfe"),
        "fixcpp-glsl-utf16le",
        "passed",
    ),
    Hostile(
        "fixcpp: .vert/.frag in UTF-32 BE with a BOM",
        _utf16_pair("fixcpp-glsl-utf32be", "utf-32-be", b"\x00\x00\xfe\xff"),
        "fixcpp-glsl-utf32be",
        "passed",
    ),
    Hostile(
        "fixcpp: UTF-16 C++ holding U+0000 stays binary",
        _handin("fixcpp-utf16-nul", ("\0" + _plain(LIVE).decode()).encode("utf-16-le")),
        "fixcpp-utf16-nul",
        "failed",
        "found no shader files",
    ),
    # line splices
    Hostile(
        "fixcpp: splice inside the prefix u8\\<newline>R",
        _handin("fixcpp-splice-u8", _renderer(f'u8\\\nR"({V})"', f'u\\\n8R"({F})"')),
        "fixcpp-splice-u8",
        "passed",
    ),
    Hostile(
        "fixcpp: splices between adjacent literals",
        _handin("fixcpp-splice-lines", _renderer(_lines(V).replace("\n", " \\\n"), _lines(F))),
        "fixcpp-splice-lines",
        "passed",
    ),
    Hostile(
        "fixcpp: splice in a raw string's delimiter",
        _handin("fixcpp-splice-delim", _renderer(f'R"gl\\\nsl({V})gl\\\nsl"', f'R"({F})"')),
        "fixcpp-splice-delim",
        "failed",
        "line splice",
    ),
    Hostile(
        "fixcpp: 50,000 line splices before the shaders",
        _handin("fixcpp-splices", b"int x = 1; \\\n" * 50_000 + _plain(LIVE)),
        "fixcpp-splices",
        "passed",
    ),
]
