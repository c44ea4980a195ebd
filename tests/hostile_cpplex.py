"""Hostile and careless C++ hand-ins (issue 24, "the course's own hand-in format is not read"):
every literal form the standard allows, in a ZIP as the course wants it (rtg/source/task3/), and
the ill-formed ones, each with the verdict it must get."""

from __future__ import annotations

import random

from hostile_corpus import REF_FRAG, REF_VERT, Hostile, _write, zip_of

V, F = REF_VERT.decode(), REF_FRAG.decode()


def _esc(glsl: str) -> str:
    """GLSL as the body of one ordinary literal."""
    return glsl.replace("\\", "\\\\").replace('"', '\\"').replace("\n", "\\n")


def _lines(glsl: str, prefix: str = "") -> str:
    """GLSL as adjacent ordinary literals, one per line (LearnOpenGL style)."""
    return "\n".join(f'    {prefix}"{_esc(line)}\\n"' for line in glsl.split("\n")[:-1])


def _renderer(vs: str, fs: str, before: str = "", after: str = "") -> bytes:
    return (
        f'#include "Renderer.h"\n{before}\nnamespace\n{{\n\tconst char* vs_source = {vs};\n\n'
        f"\tconst char* fs_source = {fs};\n}}\n{after}\nvoid Renderer::render() {{}}\n"
    ).encode()


def _handin(student: str, renderer: bytes, **extra: bytes) -> object:
    files = {"rtg/source/task3/Renderer.cpp": renderer, "rtg/source/task3/Renderer.h": b"#pragma once\n"}
    files.update({f"rtg/source/task3/{k.replace('_', '.')}": v for k, v in extra.items()})
    return _write(f"{student}.zip", zip_of(files))


def _raw(delim: str, prefix: str = "") -> bytes:
    return _renderer(f'{prefix}R"{delim}({V}){delim}"', f'{prefix}R"{delim}({F}){delim}"')


D16 = "0123456789abcdef"
_FILLER = "// " + "x" * 76 + "\n"


def _near_cap() -> bytes:
    """The shaders, then comments of random hex (a ZIP of repeated lines is refused as a bomb) up to
    just under the 4 MiB that discovery reads of a C++ file."""
    rnd = random.Random(24)
    shaders = _raw("glsl")
    lines = 4 * 2**20 // 80 - len(shaders) // 80 - 2
    return shaders + "".join(f"// {rnd.randbytes(38).hex()}\n" for _ in range(lines)).encode()


SUBMISSIONS: list[Hostile] = [
    # the hand-in, and every legal raw-string delimiter and prefix
    Hostile(
        'cpp: R"""( delimiter "" (2016 hand-in)', _handin("cpp-triple-quote", _raw('""')), "cpp-triple-quote", "passed"
    ),
    Hostile('cpp: R""( delimiter "', _handin("cpp-quote-delim", _raw('"')), "cpp-quote-delim", "passed"),
    Hostile("cpp: 16-character delimiter", _handin("cpp-delim-16", _raw(D16)), "cpp-delim-16", "passed"),
    Hostile(
        "cpp: punctuation delimiter", _handin("cpp-delim-punct", _raw("{}[]#<>%:;.?*+-/")), "cpp-delim-punct", "passed"
    ),
    Hostile(
        "cpp: quote and apostrophe delimiter", _handin("cpp-delim-quotes", _raw("'\"'=")), "cpp-delim-quotes", "passed"
    ),
    *(
        Hostile(f"cpp: {p}R raw strings", _handin(f"cpp-raw-{p}", _raw("glsl", p)), f"cpp-raw-{p}", "passed")
        for p in ("u8", "u", "U", "L")
    ),
    # ordinary literals, adjacent, mixed, prefixed, spliced, commented, escaped
    Hostile(
        "cpp: adjacent literals", _handin("cpp-adjacent", _renderer(_lines(V), _lines(F))), "cpp-adjacent", "passed"
    ),
    Hostile(
        "cpp: u8 adjacent literals",
        _handin("cpp-adjacent-u8", _renderer(_lines(V, "u8"), _lines(F, "u8"))),
        "cpp-adjacent-u8",
        "passed",
    ),
    Hostile(
        "cpp: ordinary then raw, adjacent",
        _handin(
            "cpp-mixed", _renderer('"#version 330 core\\n" R"(' + V.split("\n", 1)[1] + ')"', '"" R"(' + F + ')" ""')
        ),
        "cpp-mixed",
        "passed",
    ),
    Hostile(
        "cpp: comments between adjacent literals",
        _handin("cpp-comments-between", _renderer(_lines(V).replace("\n", " // c\n /* d */ "), _lines(F))),
        "cpp-comments-between",
        "passed",
    ),
    Hostile(
        "cpp: line splices inside and between literals",
        _handin(
            "cpp-splices",
            _renderer(_lines(V).replace("\n", " \\\n"), '"' + _esc(F).replace("void main", "void \\\nmain") + '"'),
        ),
        "cpp-splices",
        "passed",
    ),
    Hostile(
        "cpp: escapes (\\t, octal, hex, universal names)",
        _handin(
            "cpp-escapes",
            _renderer(
                '"' + _esc(V).replace(" ", '\\x20" "') + '"',  # "\x20330" would be one escape, as in C++
                '"' + _esc(F).replace("    ", "\\t").replace(" = ", "\\u0020=\\040") + '"',
            ),
        ),
        "cpp-escapes",
        "passed",
    ),
    Hostile(
        "cpp: trailing \\0 as glShaderSource reads it",
        _handin("cpp-nul-escape", _renderer(_lines(V) + ' "\\0"', _lines(F) + ' "\\0 junk after the end"')),
        "cpp-nul-escape",
        "passed",
    ),
    # the preprocessor's part
    Hostile(
        "cpp: #define of a raw string over many lines",
        _handin("cpp-define-raw", _renderer("VS", "FS", before=f'#define VS R"({V})"\n#define FS R"glsl({F})glsl"\n')),
        "cpp-define-raw",
        "passed",
    ),
    Hostile(
        "cpp: #define of spliced adjacent literals",
        _handin(
            "cpp-define-lines",
            _renderer(
                "VS",
                "FS",
                before="#define VS \\\n"
                + _lines(V).replace("\n", " \\\n")
                + "\n#define FS \\\n"
                + _lines(F).replace("\n", " \\\n")
                + "\n",
            ),
        ),
        "cpp-define-lines",
        "passed",
    ),
    Hostile(
        "cpp: stringizing macro",
        _handin(
            "cpp-stringize",
            _renderer(
                "GLSL(" + V.split("\n", 1)[1] + ")",
                "GLSL(" + F.split("\n", 1)[1] + ")",
                before='#define GLSL(src) "#version 330 core\\n" #src\n',
            ),
        ),
        "cpp-stringize",
        "failed",
        "runs no preprocessor",
    ),
    # encodings and line ends
    Hostile("cpp: CRLF", _handin("cpp-crlf", _raw('""').replace(b"\n", b"\r\n")), "cpp-crlf", "passed"),
    Hostile("cpp: UTF-8 BOM", _handin("cpp-bom", b"\xef\xbb\xbf" + _raw('""')), "cpp-bom", "passed"),
    Hostile(
        "cpp: Latin-1 comment",
        _handin("cpp-latin1", "// Schöne Grüße, café\n".encode("latin-1") + _raw("glsl")),
        "cpp-latin1",
        "passed",
    ),
    Hostile(
        "cpp: trigraph-like sequences",
        _handin("cpp-trigraphs", _raw("glsl").replace(b"void main()", b"// ??/ ??= ??( ??!\nvoid main()", 1)),
        "cpp-trigraphs",
        "passed",
    ),
    Hostile(
        'cpp: )" and )x" inside a raw string',
        _handin("cpp-other-close", _raw("glsl").replace(b"void main()", b'// )" and )x" and )gls"\nvoid main()', 1)),
        "cpp-other-close",
        "passed",
    ),
    Hostile(
        "cpp: a NUL byte in a comment after 8 KiB",
        _handin("cpp-nul-byte", (_FILLER * 120).encode() + b"// \x00\n" + _raw("glsl")),
        "cpp-nul-byte",
        "passed",
    ),
    # limits
    Hostile(
        "cpp: a file near the 4 MiB read cap",
        _handin("cpp-near-cap", _near_cap()),
        "cpp-near-cap",
        "passed",
    ),
    Hostile(
        "cpp: 20 raw strings of 16-character delimiters after the shaders",
        _handin(
            "cpp-restarts",
            _raw(D16)
            + b"".join(b'const char* x%d = R"%s(x)%s";\n' % (i, D16.encode(), D16.encode()) for i in range(20)),
        ),
        "cpp-restarts",
        "passed",
    ),
    Hostile(
        "cpp: 1 MB of a< beside the shaders",
        _handin("cpp-glr", _raw("glsl"), Noise_cpp=b'const char* s = "x";\nint x = ' + b"a<" * 500_000 + b";\n"),
        "cpp-glr",
        "passed",
    ),
    Hostile(
        "cpp: 20,000 #defines of literals",
        _handin("cpp-defines", b"".join(b'#define S%d "s"\n' % i for i in range(20_000)) + _raw("glsl")),
        "cpp-defines",
        "passed",
    ),
    Hostile(
        "cpp: 100,000 unclosed parentheses before the shaders",
        _handin("cpp-parens", b"int y = " + b"(" * 100_000 + b";\n" + _raw("glsl")),
        "cpp-parens",
        "passed",
    ),
    # ill-formed: not a shader, said so
    Hostile(
        "cpp: 17-character delimiter",
        _handin("cpp-delim-17", _raw(D16 + "g")),
        "cpp-delim-17",
        "failed",
        "17 characters",
    ),
    Hostile(
        "cpp: delimiter with a space",
        _handin("cpp-delim-space", _raw("a b")),
        "cpp-delim-space",
        "failed",
        "not allowed in C++",
    ),
    Hostile(
        "cpp: delimiter with a backslash",
        _handin("cpp-delim-backslash", _raw("a\\b")),
        "cpp-delim-backslash",
        "failed",
        "not allowed in C++",
    ),
    Hostile(
        "cpp: delimiter with )",
        _handin("cpp-delim-paren", _raw("a)b")),
        "cpp-delim-paren",
        "failed",
        "not allowed in C++",
    ),
    Hostile(
        "cpp: delimiter with @", _handin("cpp-delim-at", _raw("a@b")), "cpp-delim-at", "failed", "not allowed in C++"
    ),
    Hostile(
        "cpp: unclosed raw string",
        _handin("cpp-unclosed-raw", _renderer(f'R"glsl({V}', f'R"({F})"')),
        "cpp-unclosed-raw",
        "failed",
        "never closed",
    ),
    Hostile(
        "cpp: unclosed comment before the shaders",
        _handin(
            "cpp-unclosed-comment",
            _raw("glsl", "").replace(b'#include "Renderer.h"\n', b'#include "Renderer.h"\n/* todo\n', 1),
        ),
        "cpp-unclosed-comment",
        "failed",
        "never closed by */",
    ),
]
