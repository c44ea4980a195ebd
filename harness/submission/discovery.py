"""Find the student's vertex and fragment shader inside a submission.

Students hand in shaders as files named by stage (``.vert``/``.frag``, ``.vs``/``.fs``,
``.vsh``/``.fsh``), as ``.glsl``/``.shader`` files whose stage only the content tells
(``gl_Position`` means vertex), as both stages in one file (``#shader vertex`` /
``#shader fragment`` sections, ``#type vertex``, or ``// vertex`` / ``// fragment`` marker
lines), or embedded in C++ sources as raw string literals (``R"(...)"``, ``R"glsl(...)glsl"``) or as
adjacent ordinary string literals (``"#version 330 core\n" "void main()\n" ...``).
When several candidates are found, a preference decides (by default: a path containing
``task3``, then the shortest path) and the choice is reported in the notes.

``#include "..."`` and ``#include <...>`` are inlined from the submission and from the
configured include folders (the course framework's); the returned
:class:`~harness.submission.source.ShaderSource` maps every line back to the file and line it came from.
"""
from __future__ import annotations

import bisect
import itertools
import os
import re
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from harness.submission.source import ShaderSource, decode
from harness.submission.unpack import DEFAULT_LIMITS, Limits, UnpackError, unpack

VERTEX, FRAGMENT = "vertex", "fragment"
STAGE_EXTENSIONS = {".vert": VERTEX, ".vs": VERTEX, ".vsh": VERTEX,
                    ".frag": FRAGMENT, ".fs": FRAGMENT, ".fsh": FRAGMENT}
GENERIC_EXTENSIONS = {".glsl", ".shader"}
CPP_EXTENSIONS = {".cpp", ".cc", ".cxx", ".c++", ".c", ".h", ".hpp", ".hh", ".hxx", ".inl", ".ipp"}
DEFAULT_PREFERENCE = ("task3",)
MAX_SOURCE = 256 * 1024  # bytes per stage after includes are inlined
MAX_INCLUDE_DEPTH = 32
MAX_EMBEDDED = 16  # shaders taken from one C++ file (a pair is chosen among all pairs: keep it small)
_SKIP_DIRS = {".git", "__MACOSX", "build", "cmake-build-debug", "cmake-build-release", "out", ".vs", ".idea"}
_INCLUDE_SUFFIXES = ("", ".glsl", ".h", ".inc", ".glslinc", ".hlsli")

_COMMENT = re.compile(r"//[^\n]*|/\*.*?\*/", re.S)
_MAIN = re.compile(r"\bvoid\s+main\s*\(")
_GL_POSITION = re.compile(r"\bgl_Position\b")
_FRAG_OUT = re.compile(r"\bgl_FragColor\b|\bgl_FragData\b|(?:^|[;\s)])out\s+(?:(?:highp|mediump|lowp)\s+)?vec4\b", re.M)
# where a C++ comment, raw string, string or character literal may begin
_CPP_START = re.compile(r'//|/\*|\'|(?<![A-Za-z0-9_])(?:u8|u|U|L)?(R?)"')
_RAW_OPEN = re.compile(r'([^\s()\\"]{0,16})\(')
_STRING = re.compile(r'"((?:[^"\\\n]|\\.)*)"', re.DOTALL)
_CHAR = re.compile(r"'(?:[^'\\\n]|\\.)*'")
_ESCAPE = re.compile(r"\\(?:([0-7]{1,3})|x([0-9A-Fa-f]+)|u([0-9A-Fa-f]{4})|U([0-9A-Fa-f]{8})|(\n)|(.))", re.DOTALL)
_SIMPLE_ESCAPES = {"n": "\n", "t": "\t", "r": "\r", "a": "\a", "b": "\b", "f": "\f", "v": "\v"}
_SECTION = re.compile(r"^[ \t]*(?:#[ \t]*(?:shader|type)[ \t]+(vertex|fragment|pixel)\b"
                      r"|//+[ \t]*(?:-+|=+|#+)?[ \t]*(vertex|fragment)(?:[ \t]+shader)?[ \t]*(?:-+|=+|#+)?[ \t]*$)",
                      re.I | re.M)
_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*(?:"([^"\n]+)"|<([^>\n]+)>)[^\n]*$', re.M)
_INCLUDE_EXT = re.compile(r"^[ \t]*#[ \t]*extension[ \t]+(GL_GOOGLE_include_directive|GL_ARB_shading_language_include)\b.*$", re.M)


class DiscoveryError(Exception):
    """No usable shader pair in the submission; the message says what was found and what to do."""

    def __init__(self, message: str, found: list[str] | None = None, file: str | None = None,
                 line: int | None = None, stage: str | None = None, reason: str = "discovery"):
        super().__init__(message)
        self.found = found or []
        self.file, self.line, self.stage, self.reason = file, line, stage, reason


@dataclass
class Candidate:
    stage: str
    path: str  # relative to the submission root, '/' separated
    text: str  # this stage's text only
    first_line: int = 1  # line in ``path`` of the first line of ``text``
    how: str = "extension"  # extension / content / section / raw string / define
    define: str | None = None  # a macro to #define after #version (#ifdef VERTEX style)
    kind_rank: int = 0  # 0 shader file, 1 shader file sniffed by content, 2 embedded in C++
    too_large: int = 0  # size in bytes when over the cap (text not read)
    binary: bool = False  # a stage-named file that holds binary data
    line_numbers: list[int] | None = None  # line in ``path`` of each line of ``text``, where not consecutive

    def describe(self) -> str:
        where = f"{self.path}" + (f" (line {self.first_line})" if self.first_line != 1 else "")
        return f"{self.stage} shader {where} [{self.how}]"


@dataclass
class _Found:
    candidates: list[Candidate] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seen_files: list[str] = field(default_factory=list)


def _strip_comments(text: str) -> str:
    return _COMMENT.sub(lambda m: "\n" * m.group(0).count("\n"), text)


def classify(text: str) -> str | None:
    """The stage a complete shader's text is for, by its content (None: not a shader with main)."""
    code = _strip_comments(text)
    if not _MAIN.search(code):
        return None
    if _GL_POSITION.search(code):
        return VERTEX
    if _FRAG_OUT.search(code):
        return FRAGMENT
    return None


def is_binary(data: bytes) -> bool:
    if b"\x00" in data[:8192]:
        return True
    sample = data[:8192]
    if not sample:
        return False
    bad = sum(1 for b in sample if b < 9 or 13 < b < 32 or b == 127)
    return bad / len(sample) > 0.05


def _sections(text: str) -> list[tuple[str, int, int]]:
    """``#shader vertex`` style sections: (stage, first line of body, end line exclusive)."""
    marks = []
    for m in _SECTION.finditer(text):
        stage = (m.group(1) or m.group(2)).lower()
        stage = FRAGMENT if stage == "pixel" else stage
        marks.append((stage, text.count("\n", 0, m.start()) + 1))
    if {s for s, _ in marks} != {VERTEX, FRAGMENT}:
        return []
    total = text.count("\n") + 1
    out = []
    for i, (stage, line) in enumerate(marks):
        end = marks[i + 1][1] if i + 1 < len(marks) else total + 1
        out.append((stage, line + 1, end))
    return out


_IFDEF = re.compile(r"^[ \t]*#[ \t]*(?:ifdef|if[ \t]+defined[ \t]*\(?)[ \t]*(VERTEX(?:_SHADER)?|FRAGMENT(?:_SHADER)?|"
                    r"VERT(?:EX)?_STAGE|FRAG(?:MENT)?_STAGE)\b", re.M)


def _from_shader_file(rel: str, text: str, ext: str, found: _Found) -> None:
    lines = text.split("\n")
    secs = _sections(text) if ext not in STAGE_EXTENSIONS else []
    if secs:
        for stage, start, end in secs:
            body = "\n".join(lines[start - 1:end - 1])
            found.candidates.append(Candidate(stage, rel, body, start, "section", kind_rank=0))
        return
    if ext not in STAGE_EXTENSIONS:
        macros = sorted({m.group(1) for m in _IFDEF.finditer(text)})
        vmac = [m for m in macros if m.startswith("VERT")]
        fmac = [m for m in macros if m.startswith("FRAG")]
        if vmac and fmac and _MAIN.search(_strip_comments(text)):
            found.candidates.append(Candidate(VERTEX, rel, text, 1, f"#define {vmac[0]}", vmac[0], 0))
            found.candidates.append(Candidate(FRAGMENT, rel, text, 1, f"#define {fmac[0]}", fmac[0], 0))
            return
    if ext in STAGE_EXTENSIONS:
        found.candidates.append(Candidate(STAGE_EXTENSIONS[ext], rel, text, 1, "extension", kind_rank=0))
        return
    stage = classify(text)
    if stage:
        found.candidates.append(Candidate(stage, rel, text, 1, "content", kind_rank=1))


def _from_cpp(rel: str, text: str, found: _Found) -> None:
    if '"' not in text:
        return
    literals = list(_cpp_literals(text))
    line_of = _LineCounter(text)
    for kind, _, _, body, at in literals:
        stage = classify(body) if kind == "raw" else None
        if stage is not None:
            found.candidates.append(Candidate(stage, rel, body, line_of(at), "raw string", kind_rank=2))
    for run in _string_runs(text, literals):
        _from_string_run(rel, run, found)
    mine = [c for c in found.candidates if c.path == rel]
    if len(mine) > MAX_EMBEDDED:
        drop = {id(c) for c in mine[MAX_EMBEDDED:]}
        found.candidates = [c for c in found.candidates if id(c) not in drop]
        found.notes.append(f"{rel} holds {len(mine)} embedded shaders; only the first {MAX_EMBEDDED} are considered")


def _unescape(body: str) -> str:
    """A C string literal's characters (escapes decoded; a backslash-newline joins lines)."""
    def one(m: re.Match) -> str:
        octal, hexa, u4, u8, newline, other = m.groups()
        if newline:
            return ""
        if octal or hexa or u4 or u8:
            code = int(octal, 8) if octal else int(hexa or u4 or u8, 16)
            return chr(code) if code <= 0x10FFFF else "\ufffd"
        return _SIMPLE_ESCAPES.get(other, other)
    return _ESCAPE.sub(one, body)


def _cpp_literals(text: str):
    """The comments, raw strings and ordinary string literals of C++ source: (kind, start, end,
    body, where the body starts). Linear in the text: each closing delimiter is searched for once, and
    an unterminated literal (ill-formed C++) ends at its line's end."""
    pos, unclosed = 0, set()
    while (m := _CPP_START.search(text, pos)) is not None:
        tok, start = m.group(0), m.start()
        if tok in ("//", "/*"):
            end = text.find("\n" if tok == "//" else "*/", m.end())
            pos = len(text) if end < 0 else end + (0 if tok == "//" else 2)
            yield "comment", start, pos, "", start
            continue
        if m.group(1):  # R"delimiter( ... )delimiter"
            d = _RAW_OPEN.match(text, m.end())
            close = -1 if d is None or d.group(1) in unclosed else text.find(")" + d.group(1) + '"', d.end())
            if close >= 0:
                pos = close + len(d.group(1)) + 2
                yield "raw", start, pos, text[d.end():close], d.end()
                continue
            if d is not None:
                unclosed.add(d.group(1))
            pos = m.end()
            continue
        lit = (_CHAR if tok == "'" else _STRING).match(text, m.end() - 1)
        if lit is None:  # unterminated: go on at the next line
            end = text.find("\n", m.end())
            pos = len(text) if end < 0 else end
            continue
        pos = lit.end()
        if tok != "'":
            yield "string", start, pos, lit.group(1), lit.start(1)


class _LineCounter:
    """The line of each of a series of increasing offsets into a text, counted on from the last
    (a line count from the start for each would be quadratic in a file of many literals)."""

    def __init__(self, text: str):
        self.text, self.pos, self.line = text, 0, 1

    def __call__(self, offset: int) -> int:
        if offset < self.pos:
            self.pos, self.line = 0, 1
        self.line += self.text.count("\n", self.pos, offset)
        self.pos = offset
        return self.line


def _string_runs(text: str, literals: list) -> list[list[tuple[str, int]]]:
    """Runs of adjacent ordinary string literals (only spaces and comments between them), each
    literal as (its decoded characters, its line in ``text``)."""
    runs: list[list[tuple[str, int]]] = []
    current: list[tuple[str, int]] = []
    end, line_of = 0, _LineCounter(text)
    for kind, start, stop, body, _ in literals:
        if kind == "raw" or text[end:start].strip():
            current = []  # code or a raw string between literals: a new run begins
        end = stop
        if kind == "string":
            if not current:
                runs.append(current)
            current.append((_unescape(body), line_of(start)))
    return runs


def _from_string_run(rel: str, run: list[tuple[str, int]], found: _Found) -> None:
    """One shader held in adjacent string literals, LearnOpenGL style; each of its lines
    mapped to the C++ line of the literal it starts in."""
    run = [(piece, line) for piece, line in run if piece]
    starts = list(itertools.accumulate((len(piece) for piece, _ in run[:-1]), initial=0))
    body = "".join(piece for piece, _ in run).split("\0", 1)[0]  # glShaderSource stops at a NUL
    stage = classify(body)
    if stage is None:
        return
    offsets = [0] + [m.end() for m in re.finditer("\n", body)]
    lines = [run[bisect.bisect_right(starts, o) - 1][1] for o in offsets]
    found.candidates.append(Candidate(stage, rel, body, lines[0], "string literals", kind_rank=2,
                                      line_numbers=lines))


def find_candidates(root: str | Path, max_source: int = MAX_SOURCE) -> _Found:
    """Every vertex and fragment shader candidate under ``root`` (sorted walk, no symlinks)."""
    root = Path(root)
    found = _Found()
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        dirnames[:] = sorted(d for d in dirnames if d not in _SKIP_DIRS and not d.startswith("."))
        for name in sorted(filenames):
            if name.startswith("._") or name == ".DS_Store":
                continue
            full = Path(dirpath) / name
            if full.is_symlink():
                continue
            rel = full.relative_to(root).as_posix()
            ext = full.suffix.lower()
            if ext not in STAGE_EXTENSIONS and ext not in GENERIC_EXTENSIONS and ext not in CPP_EXTENSIONS:
                continue
            size = full.stat().st_size
            if ext in STAGE_EXTENSIONS and size > max_source:
                found.candidates.append(Candidate(STAGE_EXTENSIONS[ext], rel, "", 1, "extension",
                                                  too_large=size))
                continue
            with open(full, "rb") as f:
                data = f.read(max(max_source, 4 * 2**20) + 1)
            if ext in STAGE_EXTENSIONS or ext in GENERIC_EXTENSIONS:
                found.seen_files.append(rel)
                if is_binary(data):
                    if ext in STAGE_EXTENSIONS:
                        found.candidates.append(Candidate(STAGE_EXTENSIONS[ext], rel, "", 1, "extension",
                                                          binary=True))
                    else:
                        found.notes.append(f"{rel} is not text (binary data); ignored")
                    continue
                if len(data) > max_source:
                    found.notes.append(f"{rel} is over {max_source // 1024} KiB; only a shader up to that "
                                       "size is graded")
                _from_shader_file(rel, decode(data), ext, found)
            elif not is_binary(data):
                _from_cpp(rel, decode(data), found)
    return found


def _pref_key(path: str, preference: tuple[str, ...]) -> tuple:
    low = path.lower()
    return tuple(0 if p.lower() in low else 1 for p in preference)


def _pair_key(v: Candidate, f: Candidate, preference: tuple[str, ...]) -> tuple:
    pv, pf = _pref_key(v.path, preference), _pref_key(f.path, preference)
    pref = tuple(a + b for a, b in zip(pv, pf))
    vdir, fdir = v.path.rpartition("/")[0], f.path.rpartition("/")[0]
    vstem, fstem = Path(v.path).stem, Path(f.path).stem
    if v.path == f.path:
        together = 0
    elif vdir == fdir and vstem == fstem:
        together = 0
    elif vdir == fdir:
        together = 1
    else:
        together = 2
    return (pref, max(v.kind_rank, f.kind_rank), together, len(v.path) + len(f.path))


def choose_pair(found: _Found, preference: tuple[str, ...] | str | None = DEFAULT_PREFERENCE
                ) -> tuple[Candidate, Candidate, list[str]]:
    """The vertex/fragment pair the preference picks; DiscoveryError when missing or ambiguous."""
    if preference is None:
        preference = DEFAULT_PREFERENCE
    if isinstance(preference, str):
        preference = tuple(p for p in preference.split(",") if p)
    preference = tuple(preference)
    verts = [c for c in found.candidates if c.stage == VERTEX]
    frags = [c for c in found.candidates if c.stage == FRAGMENT]
    listing = [c.describe() for c in found.candidates]
    if not verts or not frags:
        missing = " and ".join(s for s, cs in ((VERTEX, verts), (FRAGMENT, frags)) if not cs)
        if found.candidates:
            what = "found only: " + "; ".join(listing)
        elif found.seen_files:
            what = "found shader-like files but none with a main(): " + ", ".join(found.seen_files[:10])
        else:
            what = "found no shader files at all"
        extra = [n for n in found.notes if "nested archive" in n]
        raise DiscoveryError(
            f"no {missing} shader in the submission ({what}). Hand in the vertex and fragment shader "
            "as files ending in .vert and .frag (e.g. rtg/assets/shaders/task3/task3.vert and "
            "task3.frag)" + (". " + "; ".join(extra) if extra else ""), listing)
    pairs = sorted(((v, f) for v in verts for f in frags),
                   key=lambda p: (_pair_key(p[0], p[1], preference), p[0].path, p[0].first_line,
                                  p[1].path, p[1].first_line))
    best = pairs[0]
    key = _pair_key(*best, preference)
    ties = [p for p in pairs[1:] if _pair_key(*p, preference) == key
            and {p[0].path, p[1].path} != {best[0].path, best[1].path}]
    if ties:
        options = [f"{best[0].path} + {best[1].path}"] + [f"{v.path} + {f.path}" for v, f in ties[:5]]
        raise DiscoveryError(
            "the submission holds several equally likely shader pairs: " + "; ".join(options) +
            ". Remove the ones that are not task 3, or grade with --prefer SUBSTRING naming the folder "
            "to use", listing, reason="ambiguous")
    notes = list(found.notes)
    for c in best:
        others = [x for x in (verts if c.stage == VERTEX else frags) if x is not c]
        how = {"extension": "", "content": " (stage told by its content)", "section": " (a section of a "
               "two-stage file)", "raw string": " (a raw string literal in C++ source)",
               "string literals": " (string literals in C++ source)"}.get(c.how, f" ({c.how})")
        line = f" line {c.first_line}" if c.first_line != 1 else ""
        msg = f"{c.stage} shader: {c.path}{line}{how}"
        if others:
            msg += (f"; chosen over {len(others)} other candidate(s) (" +
                    ", ".join(o.path + (f" line {o.first_line}" if o.first_line != 1 else "") for o in others[:4]) +
                    (", ..." if len(others) > 4 else "") +
                    f") by preference: path containing {' / '.join(repr(p) for p in preference)}, then "
                    "own shader files, then one folder, then the shortest path")
        notes.append(msg)
    return best[0], best[1], notes


# ---------------------------------------------------------------- includes

def _resolve_include(name: str, quoted: bool, current: Path, root: Path,
                     include_dirs: list[Path]) -> Path | None:
    """The file an include names, searched as a C preprocessor would; None when absent.

    Only files inside the submission or an include folder qualify: '..' or an absolute path
    cannot reach anything else.
    """
    bases = ([current.parent, root] + include_dirs) if quoted else (include_dirs + [current.parent, root])
    tops = [Path(os.path.realpath(t)) for t in [root] + include_dirs]
    for base in bases:
        for suffix in _INCLUDE_SUFFIXES:
            real = Path(os.path.realpath(base / (name + suffix)))
            if any(_within(real, t) for t in tops) and real.is_file():
                return real
    return None


def _within(p: Path, top: Path) -> bool:
    return p == top or top in p.parents


def _display(path: Path, root: Path, include_dirs: list[Path]) -> str:
    r = Path(os.path.realpath(root))
    if _within(path, r):
        return path.relative_to(r).as_posix()
    for d in include_dirs:
        dr = Path(os.path.realpath(d))
        if _within(path, dr):
            return (Path(str(d)) / path.relative_to(dr)).as_posix()
    return path.as_posix()


def inline_includes(text: str, display: str, file: Path | None, root: Path, include_dirs: list[Path],
                    first_line: int = 1, stage: str | None = None, _stack: tuple = (),
                    line_numbers: list[int] | None = None) -> tuple[list[str], list[tuple[str, int]]]:
    """Lines of ``text`` with includes inlined, and (file, line) of each output line; the
    lines of ``text`` are ``first_line`` onwards, or ``line_numbers`` where given."""
    lines = text.split("\n")
    out: list[str] = []
    origin: list[tuple[str, int]] = []
    if len(_stack) > MAX_INCLUDE_DEPTH:
        raise DiscoveryError(f"{display}: #include nested more than {MAX_INCLUDE_DEPTH} deep", file=display,
                             stage=stage, reason="include")
    for i, line in enumerate(lines):
        lineno = line_numbers[i] if line_numbers else first_line + i
        m = _INCLUDE.match(line) if "include" in line else None
        if m is None:
            if "extension" in line and _INCLUDE_EXT.match(line):
                line = "// " + line.strip() + "  (includes inlined by the harness)"
            out.append(line)
            origin.append((display, lineno))
            continue
        name = m.group(1) or m.group(2)
        here = file if file is not None else root / display
        hit = _resolve_include(name, m.group(1) is not None, here, root, include_dirs)
        if hit is None:
            where = "the submission" + (" or the include folder " + ", ".join(str(d) for d in include_dirs)
                                        if include_dirs else "")
            raise DiscoveryError(
                f"{display} line {lineno}: #include {m.group(0).split('include', 1)[1].strip()} is not in {where}; "
                "hand in the included file with the shaders"
                + ("" if include_dirs else " (or grade with --include-dir pointing at the course framework's "
                   "shader folder)"), file=display, line=lineno, stage=stage, reason="include")
        inc = hit
        if inc in _stack:
            raise DiscoveryError(f"{display} line {lineno}: #include {name!r} includes itself (a cycle)",
                                 file=display, line=lineno, stage=stage, reason="include")
        data = inc.read_bytes()
        if len(data) > MAX_SOURCE:
            raise DiscoveryError(f"{display} line {lineno}: included {name!r} is over {MAX_SOURCE // 1024} KiB",
                                 file=display, line=lineno, stage=stage, reason="source-size")
        sub_lines, sub_origin = inline_includes(decode(data), _display(inc, root, include_dirs), inc, root,
                                                include_dirs, 1, stage, _stack + (inc,))
        # a #version inside an included file would be an error: keep it only at the very top
        out.extend(sub_lines)
        origin.extend(sub_origin)
    return out, origin


def _insert_define(lines: list[str], origin: list[tuple[str, int]], macro: str) -> None:
    for i, line in enumerate(lines):
        if re.match(r"^\s*#\s*version\b", line):
            lines.insert(i + 1, f"#define {macro} 1")
            origin.insert(i + 1, origin[i])
            return
    lines.insert(0, f"#define {macro} 1")
    origin.insert(0, origin[0] if origin else ("", 1))


def to_source(c: Candidate, root: Path, include_dirs: list[Path] | None = None,
              max_source: int = MAX_SOURCE) -> ShaderSource:
    """The candidate as a ShaderSource with includes inlined and a line map to its origins."""
    include_dirs = [Path(d) for d in (include_dirs or [])]
    if c.too_large:
        raise DiscoveryError(f"the {c.stage} shader {c.path} is {c.too_large // 1024} KiB, more than the "
                             f"limit of {max_source // 1024} KiB per stage; hand in the shader source only",
                             file=c.path, stage=c.stage, reason="source-size")
    if c.binary:
        raise DiscoveryError(f"the {c.stage} shader {c.path} is not text (binary data); hand in the GLSL "
                             "source file", file=c.path, stage=c.stage, reason="binary")
    file = root / c.path
    lines, origin = inline_includes(c.text, c.path, file, root, include_dirs, c.first_line, c.stage,
                                    (Path(os.path.realpath(file)),), c.line_numbers)
    if c.define:
        _insert_define(lines, origin, c.define)
    text = "\n".join(lines)
    size = len(text.encode("utf-8"))
    if size > max_source:
        raise DiscoveryError(f"the {c.stage} shader {c.path} is {size // 1024} KiB with its includes, more "
                             f"than the limit of {max_source // 1024} KiB per stage", file=c.path,
                             stage=c.stage, reason="source-size")
    identity = all(o == (c.path, n + 1) for n, o in enumerate(origin))
    return ShaderSource(text, c.path, None if identity else origin)


def discover(root: str | Path, preference=DEFAULT_PREFERENCE, include_dirs=None,
             max_source: int = MAX_SOURCE, unpack_notes: list[str] | None = None
             ) -> tuple[ShaderSource, ShaderSource, list[str]]:
    """The shader pair in an unpacked submission folder (``unpack_notes``: what unpacking
    skipped, named in the error when no pair is found; not repeated in the returned notes)."""
    root = Path(root)
    found = find_candidates(root, max_source)
    found.notes = list(unpack_notes or []) + found.notes
    v, f, notes = choose_pair(found, preference)
    notes = [n for n in notes if n not in (unpack_notes or [])]
    return to_source(v, root, include_dirs, max_source), to_source(f, root, include_dirs, max_source), notes


def load_submission(path: str | Path, workdir: str | Path | None = None, preference=DEFAULT_PREFERENCE,
                    include_dirs=None, limits: Limits = DEFAULT_LIMITS, max_source: int = MAX_SOURCE
                    ) -> tuple[ShaderSource, ShaderSource, list[str]]:
    """Unpack a submission (ZIP, folder or single file) into ``workdir`` and find its shader pair.

    Raises DiscoveryError (also for archives that cannot be unpacked safely) with a message
    that says what was found and what to do. ``workdir`` should be an empty folder; with
    None a temporary folder is used and removed (the sources are read into memory).
    """
    if workdir is None:
        with tempfile.TemporaryDirectory(prefix="harness-sub-") as tmp:
            return load_submission(path, tmp, preference, include_dirs, limits, max_source)
    workdir = Path(workdir)
    try:
        notes = unpack(path, workdir, limits)
    except UnpackError as e:
        raise DiscoveryError(f"{Path(path).name}: {e}", reason=e.reason) from None
    v, f, more = discover(workdir, preference, include_dirs, max_source, notes)
    return v, f, notes + more
