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
import stat
import tempfile
from pathlib import Path

from harness.submission import cpp
from harness.submission.candidates import (
    FRAGMENT,
    MAIN,
    VERTEX,
    Candidate,
    DiscoveryError,
    Found,
    classify,
    is_binary,
    strip_comments,
)
from harness.submission.includes import inline_includes, insert_define
from harness.submission.limits import MAX_EMBEDDED, MAX_SOURCE
from harness.submission.pairing import DEFAULT_PREFERENCE, choose_pair
from harness.submission.source import ShaderSource, decode, unicode_text
from harness.submission.unpack import DEFAULT_LIMITS, Limits, UnpackError, open_regular, special_file_note, unpack

STAGE_EXTENSIONS = {
    ".vert": VERTEX,
    ".vs": VERTEX,
    ".vsh": VERTEX,
    ".frag": FRAGMENT,
    ".fs": FRAGMENT,
    ".fsh": FRAGMENT,
}
GENERIC_EXTENSIONS = {".glsl", ".shader"}
CPP_EXTENSIONS = {".cpp", ".cc", ".cxx", ".c++", ".c", ".h", ".hpp", ".hh", ".hxx", ".inl", ".ipp"}
_SKIP_DIRS = {".git", "__MACOSX", "build", "cmake-build-debug", "cmake-build-release", "out", ".vs", ".idea"}

# Possessive quantifiers (``*+``, ``++``) and no two space runs side by side: a line that almost
# matches fails in one pass (``//[ \t]*(?:-+)?[ \t]*`` tried every split of a run of spaces).
_SECTION = re.compile(
    r"^[ \t]*+(?:#[ \t]*+(?:shader|type)[ \t]++(vertex|fragment|pixel)\b"
    r"|//++[ \t]*+(?:(?:-++|=++|#++)[ \t]*+)?(vertex|fragment)(?:[ \t]++shader)?[ \t]*+(?:(?:-++|=++|#++)[ \t]*+)?$)",
    re.I | re.M,
)


def _sections(text: str) -> list[tuple[str, int, int]]:
    """``#shader vertex`` style sections: (stage, first line of body, end line exclusive)."""
    marks = []
    line_of = cpp.LineCounter(text)  # counted on from the last mark: a count from the start each time was quadratic
    for m in _SECTION.finditer(text):
        stage = (m.group(1) or m.group(2)).lower()
        stage = FRAGMENT if stage == "pixel" else stage
        marks.append((stage, line_of(m.start())))
    if {s for s, _ in marks} != {VERTEX, FRAGMENT}:
        return []
    total = text.count("\n") + 1
    out = []
    for i, (stage, line) in enumerate(marks):
        end = marks[i + 1][1] if i + 1 < len(marks) else total + 1
        out.append((stage, line + 1, end))
    return out


_IFDEF = re.compile(
    r"^[ \t]*+#[ \t]*+(?:ifdef|if[ \t]++defined[ \t]*+\(?)[ \t]*+(VERTEX(?:_SHADER)?|FRAGMENT(?:_SHADER)?|"
    r"VERT(?:EX)?_STAGE|FRAG(?:MENT)?_STAGE)\b",
    re.M,
)


def _from_shader_file(rel: str, text: str, ext: str, found: Found) -> None:
    lines = text.split("\n")
    secs = _sections(text) if ext not in STAGE_EXTENSIONS else []
    if secs:
        if len(secs) > MAX_EMBEDDED:
            found.notes.append(f"{rel} holds {len(secs)} shader sections; only the first {MAX_EMBEDDED} are considered")
        for stage, start, end in secs[:MAX_EMBEDDED]:
            body = "\n".join(lines[start - 1 : end - 1])
            found.candidates.append(Candidate(stage, rel, body, start, "section", kind_rank=0))
        return
    if ext not in STAGE_EXTENSIONS:
        macros = sorted({m.group(1) for m in _IFDEF.finditer(text)})
        vmac = [m for m in macros if m.startswith("VERT")]
        fmac = [m for m in macros if m.startswith("FRAG")]
        if vmac and fmac and MAIN.search(strip_comments(text)):
            found.candidates.append(Candidate(VERTEX, rel, text, 1, f"#define {vmac[0]}", vmac[0], 0))
            found.candidates.append(Candidate(FRAGMENT, rel, text, 1, f"#define {fmac[0]}", fmac[0], 0))
            return
    if ext in STAGE_EXTENSIONS:
        found.candidates.append(Candidate(STAGE_EXTENSIONS[ext], rel, text, 1, "extension", kind_rank=0))
        return
    stage = classify(text)
    if stage:
        found.candidates.append(Candidate(stage, rel, text, 1, "content", kind_rank=1))


def _from_cpp(rel: str, text: str, found: Found, budget: cpp.Budget) -> None:
    if '"' not in text and "define" not in text:
        return  # no literal, no macro another file's #ifdef could test
    before = len(found.candidates)
    read = cpp.read(text, budget)
    for run in cpp.runs(text, read.literals):
        if run.raw_alone:
            body = "".join(piece for piece, _ in run.pieces)
            if (stage := classify(body)) is not None:
                found.candidates.append(
                    Candidate(stage, rel, body, run.pieces[0][1], "raw string", kind_rank=2, guards=run.guards)
                )
        else:
            _from_string_run(rel, run.pieces, found, run.guards)
    mine = len(found.candidates) - before  # this file's (looking through all candidates for each file was quadratic)
    if mine > MAX_EMBEDDED:
        del found.candidates[before + MAX_EMBEDDED :]
        found.notes.append(f"{rel} holds {mine} embedded shaders; only the first {MAX_EMBEDDED} are considered")
    found.notes.extend(f"{rel} read as C++, {note}" for note in read.notes)
    found.defines |= read.defines
    if not mine:
        for macro, line in read.stringizing[:1]:
            found.notes.append(
                f"{rel} read as C++, line {line}: the macro {macro} turns its argument into a string (#); "
                "a shader written as its argument is not read (the harness runs no preprocessor): keep each "
                'shader in a raw string R"(...)" or in .vert/.frag files'
            )


def _from_string_run(rel: str, run: list[tuple[str, int]], found: Found, guards: tuple = ()) -> None:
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
    found.candidates.append(
        Candidate(stage, rel, body, lines[0], "string literals", kind_rank=2, line_numbers=lines, guards=guards)
    )


def find_candidates(root: str | Path, max_source: int = MAX_SOURCE) -> Found:
    """Every vertex and fragment shader candidate under ``root`` (sorted walk, no symlinks; a FIFO,
    socket or device is skipped with a note and never opened)."""
    root = Path(root)
    found = Found()
    budget = cpp.Budget()  # parser steps for all of this hand-in's C++ files
    for dirpath, dirnames, filenames in os.walk(root, followlinks=False):
        dirnames[:] = sorted(d for d in dirnames if d not in _SKIP_DIRS and not d.startswith("."))
        for name in sorted(filenames):
            if name.startswith("._") or name == ".DS_Store":
                continue
            full = Path(dirpath) / name
            try:
                st = os.lstat(full)
            except OSError:
                continue  # gone since the walk listed it
            if stat.S_ISLNK(st.st_mode):
                continue
            rel = full.relative_to(root).as_posix()
            if (note := special_file_note(rel, st.st_mode)) is not None:
                found.notes.append(note)  # opening a FIFO would wait for a writer forever
                continue
            ext = full.suffix.lower()
            if ext not in STAGE_EXTENSIONS and ext not in GENERIC_EXTENSIONS and ext not in CPP_EXTENSIONS:
                continue
            size = st.st_size
            if ext in STAGE_EXTENSIONS and size > max_source:
                found.candidates.append(Candidate(STAGE_EXTENSIONS[ext], rel, "", 1, "extension", too_large=size))
                continue
            try:
                with open_regular(full) as f:
                    data = f.read(max(max_source, 4 * 2**20) + 1)
            except OSError as e:  # swapped for something else since the lstat
                found.notes.append(f"{rel} cannot be read ({e.strerror or e}); skipped")
                continue
            wide = unicode_text(data)  # UTF-16/32 (its bytes hold NULs) or a BOM: told before the binary check
            binary = is_binary(data if wide is None else wide)
            if ext in STAGE_EXTENSIONS or ext in GENERIC_EXTENSIONS:
                found.seen_files.append(rel)
                if binary:
                    if ext in STAGE_EXTENSIONS:
                        found.candidates.append(Candidate(STAGE_EXTENSIONS[ext], rel, "", 1, "extension", binary=True))
                    else:
                        found.notes.append(f"{rel} is not text (binary data); ignored")
                    continue
                if len(data) > max_source:
                    found.notes.append(
                        f"{rel} is over {max_source // 1024} KiB; only a shader up to that size is graded"
                    )
                _from_shader_file(rel, decode(data), ext, found)
            elif not binary:
                _from_cpp(rel, decode(data), found, budget)
    _rank_conditional(found)
    return found


# kind_rank of a shader in a C++ conditional group the file does not decide: below every shader
# outside one (2); the branch the hand-in's own #defines suggest (a macro assumed defined iff some
# file of the hand-in #defines it) above the others
LIKELY_BRANCH, UNLIKELY_BRANCH = 3, 4


def _rank_conditional(found: Found) -> None:
    for c in found.candidates:
        if not c.guards:
            continue
        values = [cpp.evaluate(g.expr, found.defines) for g in c.guards]
        likely = all(v is not None and bool(v) == g.want for v, g in zip(values, c.guards))
        c.kind_rank = LIKELY_BRANCH if likely else UNLIKELY_BRANCH
        g = c.guards[-1]
        c.condition = f"the branch {'' if g.want else 'after '}{g.directive} ({c.path}:{g.line})"


# ---------------------------------------------------------------- includes


def to_source(
    c: Candidate, root: Path, include_dirs: list[Path] | None = None, max_source: int = MAX_SOURCE
) -> ShaderSource:
    """The candidate as a ShaderSource with includes inlined and a line map to its origins."""
    include_dirs = [Path(d) for d in (include_dirs or [])]
    if c.too_large:
        raise DiscoveryError(
            f"the {c.stage} shader {c.path} is {c.too_large // 1024} KiB, more than the "
            f"limit of {max_source // 1024} KiB per stage; hand in the shader source only",
            file=c.path,
            stage=c.stage,
            reason="source-size",
        )
    if c.binary:
        raise DiscoveryError(
            f"the {c.stage} shader {c.path} is not text (binary data); hand in the GLSL source file",
            file=c.path,
            stage=c.stage,
            reason="binary",
        )
    file = root / c.path
    lines, origin = inline_includes(
        c.text,
        c.path,
        file,
        root,
        include_dirs,
        c.first_line,
        c.stage,
        (Path(os.path.realpath(file)),),
        c.line_numbers,
        max_source=max_source,
    )
    if c.define:
        insert_define(lines, origin, c.define)
    text = "\n".join(lines)
    size = len(text.encode("utf-8"))
    if size > max_source:
        raise DiscoveryError(
            f"the {c.stage} shader {c.path} is {size // 1024} KiB with its includes, more "
            f"than the limit of {max_source // 1024} KiB per stage",
            file=c.path,
            stage=c.stage,
            reason="source-size",
        )
    identity = all(o == (c.path, n + 1) for n, o in enumerate(origin))
    return ShaderSource(text, c.path, None if identity else origin)


def discover(
    root: str | Path,
    preference=DEFAULT_PREFERENCE,
    include_dirs=None,
    max_source: int = MAX_SOURCE,
    unpack_notes: list[str] | None = None,
) -> tuple[ShaderSource, ShaderSource, list[str]]:
    """The shader pair in an unpacked submission folder (``unpack_notes``: what unpacking
    skipped, named in the error when no pair is found; not repeated in the returned notes)."""
    root = Path(root)
    found = find_candidates(root, max_source)
    found.notes = list(unpack_notes or []) + found.notes
    v, f, notes = choose_pair(found, preference)
    notes = [n for n in notes if n not in (unpack_notes or [])]
    return to_source(v, root, include_dirs, max_source), to_source(f, root, include_dirs, max_source), notes


def load_submission(
    path: str | Path,
    workdir: str | Path | None = None,
    preference=DEFAULT_PREFERENCE,
    include_dirs=None,
    limits: Limits = DEFAULT_LIMITS,
    max_source: int = MAX_SOURCE,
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
