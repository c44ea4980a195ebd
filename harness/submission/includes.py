"""#include expansion as a C preprocessor would do it, confined to the submission and the course's
include folders, with each line's origin kept."""

from __future__ import annotations

import os
import re
from pathlib import Path

from harness.submission.candidates import DiscoveryError
from harness.submission.limits import MAX_INCLUDE_DEPTH, MAX_SOURCE
from harness.submission.source import decode
from harness.submission.unpack import open_regular

_INCLUDE_SUFFIXES = ("", ".glsl", ".h", ".inc", ".glslinc", ".hlsli")


_INCLUDE = re.compile(r'^[ \t]*#[ \t]*include[ \t]*(?:"([^"\n]+)"|<([^>\n]+)>)[^\n]*$', re.M)


_INCLUDE_EXT = re.compile(
    r"^[ \t]*#[ \t]*extension[ \t]+(GL_GOOGLE_include_directive|GL_ARB_shading_language_include)\b.*$", re.M
)


def _resolve_include(name: str, quoted: bool, current: Path, root: Path, include_dirs: list[Path]) -> Path | None:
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


# The work of one stage's includes is bounded by what they read: each inclusion counts its file's
# bytes anew, and at least _INCLUSION_COST (the cost of resolving and entering a file), against a
# budget of _INCLUDED_FACTOR times the size cap: at most 4,096 inclusions at the default cap.
_INCLUDED_FACTOR = 4


_INCLUSION_COST = 256


class _Work:
    """What one stage's expansion has done so far, shared by every level of it: the output's size
    (checked against the cap while expanding, not afterwards: 22 files each including the next
    twice would be 4 million copies), the bytes read through includes (each inclusion counted,
    so that includes that make little output are bounded too), the files on the include stack,
    and each file resolved and read once."""

    def __init__(self, top: str, stage: str | None, max_source: int, stack: tuple):
        self.top, self.stage, self.max_source = top, stage, max_source
        self.what = f"the {stage} shader {top}" if stage else top
        self.out = 0  # bytes of output, a newline counted after every line
        self.included = 0  # bytes of included text gone through, once per inclusion
        self.budget = _INCLUDED_FACTOR * max_source
        self.active = {str(p) for p in stack}  # real paths being expanded (a cycle is one of them again)
        self.files: dict[str, tuple[str, list[str], int]] = {}  # real path: (display, lines, bytes)
        self.found: dict[tuple[str, bool, str], Path | None] = {}  # (name, quoted, including file): file

    def add(self, line: str) -> None:
        self.out += (len(line) if line.isascii() else len(line.encode("utf-8"))) + 1
        if self.out - 1 > self.max_source:
            raise DiscoveryError(
                f"{self.what} is over {self.max_source // 1024} KiB with its includes, "
                f"more than the limit of {self.max_source // 1024} KiB per stage",
                file=self.top,
                stage=self.stage,
                reason="source-size",
            )

    def include(self, size: int, display: str, lineno: int, name: str) -> None:
        self.included += max(size, _INCLUSION_COST)
        if self.included > self.budget:
            raise DiscoveryError(
                f"{self.what} includes more than {self.budget // 1024} KiB of files in all "
                f"(at {display} line {lineno}, #include {name!r}: files included over and over, "
                f"each inclusion counted as {_INCLUSION_COST} bytes at least); the limit is "
                f"{self.max_source // 1024} KiB per stage with its includes",
                file=self.top,
                stage=self.stage,
                reason="source-size",
            )


def inline_includes(
    text: str,
    display: str,
    file: Path | None,
    root: Path,
    include_dirs: list[Path],
    first_line: int = 1,
    stage: str | None = None,
    _stack: tuple = (),
    line_numbers: list[int] | None = None,
    max_source: int = MAX_SOURCE,
) -> tuple[list[str], list[tuple[str, int]]]:
    """Lines of ``text`` with includes inlined, and (file, line) of each output line; the
    lines of ``text`` are ``first_line`` onwards, or ``line_numbers`` where given; ``_stack``:
    the real paths of the files being expanded (``file``'s, to find an include of itself).

    DiscoveryError (reason "source-size", naming ``display``) as soon as the output passes
    ``max_source`` bytes or the included files gone through pass four times that, so the work
    is bounded however the includes nest; reason "include" for a missing include, a cycle, or
    nesting deeper than MAX_INCLUDE_DEPTH."""
    work = _Work(display, stage, max_source, _stack)
    out: list[str] = []
    origin: list[tuple[str, int]] = []
    here = file if file is not None else root / display
    lines = text.split("\n")
    _expand(lines, display, here, root, include_dirs, first_line, stage, len(_stack), line_numbers, work, out, origin)
    return out, origin


def _expand(
    lines: list[str],
    display: str,
    here: Path,
    root: Path,
    include_dirs: list[Path],
    first_line: int,
    stage: str | None,
    depth: int,
    line_numbers: list[int] | None,
    work: _Work,
    out: list[str],
    origin: list[tuple[str, int]],
) -> None:
    if depth > MAX_INCLUDE_DEPTH:
        raise DiscoveryError(
            f"{display}: #include nested more than {MAX_INCLUDE_DEPTH} deep",
            file=display,
            stage=stage,
            reason="include",
        )
    here_key = str(here)
    for i, line in enumerate(lines):
        lineno = line_numbers[i] if line_numbers else first_line + i
        m = _INCLUDE.match(line) if "include" in line else None
        if m is None:
            if "extension" in line and _INCLUDE_EXT.match(line):
                line = "// " + line.strip() + "  (includes inlined by the harness)"
            work.add(line)
            out.append(line)
            origin.append((display, lineno))
            continue
        name, quoted = m.group(1) or m.group(2), m.group(1) is not None
        key = (name, quoted, here_key)
        if key not in work.found:
            work.found[key] = _resolve_include(name, quoted, here, root, include_dirs)
        inc = work.found[key]
        if inc is None:
            where = "the submission" + (
                " or the include folder " + ", ".join(str(d) for d in include_dirs) if include_dirs else ""
            )
            raise DiscoveryError(
                f"{display} line {lineno}: #include {m.group(0).split('include', 1)[1].strip()} is not in {where}; "
                "hand in the included file with the shaders"
                + (
                    ""
                    if include_dirs
                    else " (or grade with --include-dir pointing at the course framework's shader folder)"
                ),
                file=display,
                line=lineno,
                stage=stage,
                reason="include",
            )
        inc_key = str(inc)
        if inc_key in work.active:
            raise DiscoveryError(
                f"{display} line {lineno}: #include {name!r} includes itself (a cycle)",
                file=display,
                line=lineno,
                stage=stage,
                reason="include",
            )
        if inc_key not in work.files:
            work.files[inc_key] = _read_include(inc, name, display, lineno, stage, root, include_dirs, work.max_source)
        inc_display, inc_lines, size = work.files[inc_key]
        work.include(size, display, lineno, name)
        # a #version inside an included file would be an error: keep it only at the very top
        work.active.add(inc_key)
        _expand(inc_lines, inc_display, inc, root, include_dirs, 1, stage, depth + 1, None, work, out, origin)
        work.active.discard(inc_key)


def _read_include(
    inc: Path, name: str, display: str, lineno: int, stage: str | None, root: Path, include_dirs: list[Path], cap: int
) -> tuple[str, list[str], int]:
    """An included file as (display name, lines, size in bytes), read once, never more than the cap."""
    try:
        with open_regular(inc) as f:  # _resolve_include found a regular file: never a FIFO
            data = f.read(cap + 1)
    except OSError as e:
        raise DiscoveryError(
            f"{display} line {lineno}: included {name!r} cannot be read ({e.strerror or e})",
            file=display,
            line=lineno,
            stage=stage,
            reason="include",
        ) from None
    if len(data) > cap:
        raise DiscoveryError(
            f"{display} line {lineno}: included {name!r} is over {cap // 1024} KiB",
            file=display,
            line=lineno,
            stage=stage,
            reason="source-size",
        )
    return _display(inc, root, include_dirs), decode(data).split("\n"), len(data)


def insert_define(lines: list[str], origin: list[tuple[str, int]], macro: str) -> None:
    for i, line in enumerate(lines):
        if re.match(r"^\s*#\s*version\b", line):
            lines.insert(i + 1, f"#define {macro} 1")
            origin.insert(i + 1, origin[i])
            return
    lines.insert(0, f"#define {macro} 1")
    origin.insert(0, origin[0] if origin else ("", 1))
