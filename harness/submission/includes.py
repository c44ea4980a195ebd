"""#include expansion as a C preprocessor would do it, confined to the submission and the course's
include folders, with each line's origin kept."""

from __future__ import annotations

import os
import re
from pathlib import Path

from harness.submission.candidates import DiscoveryError
from harness.submission.limits import MAX_INCLUDE_DEPTH, MAX_SOURCE
from harness.submission.source import decode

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
) -> tuple[list[str], list[tuple[str, int]]]:
    """Lines of ``text`` with includes inlined, and (file, line) of each output line; the
    lines of ``text`` are ``first_line`` onwards, or ``line_numbers`` where given."""
    lines = text.split("\n")
    out: list[str] = []
    origin: list[tuple[str, int]] = []
    if len(_stack) > MAX_INCLUDE_DEPTH:
        raise DiscoveryError(
            f"{display}: #include nested more than {MAX_INCLUDE_DEPTH} deep",
            file=display,
            stage=stage,
            reason="include",
        )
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
        inc = hit
        if inc in _stack:
            raise DiscoveryError(
                f"{display} line {lineno}: #include {name!r} includes itself (a cycle)",
                file=display,
                line=lineno,
                stage=stage,
                reason="include",
            )
        data = inc.read_bytes()
        if len(data) > MAX_SOURCE:
            raise DiscoveryError(
                f"{display} line {lineno}: included {name!r} is over {MAX_SOURCE // 1024} KiB",
                file=display,
                line=lineno,
                stage=stage,
                reason="source-size",
            )
        sub_lines, sub_origin = inline_includes(
            decode(data), _display(inc, root, include_dirs), inc, root, include_dirs, 1, stage, _stack + (inc,)
        )
        # a #version inside an included file would be an error: keep it only at the very top
        out.extend(sub_lines)
        origin.extend(sub_origin)
    return out, origin


def insert_define(lines: list[str], origin: list[tuple[str, int]], macro: str) -> None:
    for i, line in enumerate(lines):
        if re.match(r"^\s*#\s*version\b", line):
            lines.insert(i + 1, f"#define {macro} 1")
            origin.insert(i + 1, origin[i])
            return
    lines.insert(0, f"#define {macro} 1")
    origin.insert(0, origin[0] if origin else ("", 1))
