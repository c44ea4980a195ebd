"""Compile and link a student's pair, with every message mapped to the student's own lines.

The compiler sees a normalised text: ``#version`` first (added as ``330 core`` when missing,
moved up when blank lines or comments precede it), then a ``#line`` directive so that Mesa's
``0:LINE(COL)`` numbers stay the student's. Code before ``#version`` (a declaration, a
``#define``, a stray ``;``) is handed over as it is: every GLSL compiler rejects it ("#version
must appear on the first line"), so the student gets that error at their own line. Before
compiling, :mod:`harness.program.source_checks` refuses what the course's setting cannot run
(compatibility built-ins, arrays too large for the driver), with its own message.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import moderngl

from harness.program.source_checks import code_before_version, compatibility_builtins, huge_arrays, too_many_outputs
from harness.result import ErrorInfo
from harness.submission.source import ShaderSource

DEFAULT_VERSION = "#version 330 core"
_VERSION = re.compile(r"^[ \t]*#[ \t]*version\b.*$", re.M)
# Mesa: "0:12(5): error: ..."; NVIDIA: "0(12) : error C0000: ..."; others "ERROR: 0:12: ..."
_MESSAGE = re.compile(r"(?:ERROR:\s*)?(\d+)[:(](\d+)\)?(?:\((\d+)\))?\s*:\s*(error|warning)?:?\s*(.*)", re.I)


class BuildError(Exception):
    def __init__(self, errors: list[ErrorInfo]):
        super().__init__("; ".join(e.message for e in errors))
        self.errors = errors


@dataclass
class Prepared:
    text: str  # what the compiler gets
    source: ShaderSource
    shift: int  # compiler line = student line + shift, for lines before any #line we add


def prepare(src: ShaderSource) -> Prepared:
    """Put ``#version`` first and keep the student's line numbers with ``#line``."""
    text = src.text
    m = _VERSION.search(text)
    if m is None:
        return Prepared(f"{DEFAULT_VERSION}\n#line 1\n{text}", src, 0)
    before = text[: m.start()]
    version_line = before.count("\n") + 1
    if version_line == 1 or code_before_version(text, m.start()):
        return Prepared(text, src, 0)
    # drop what precedes #version (blank lines, comments) but keep the line count
    after = text[m.end() :]
    return Prepared(f"{m.group(0).strip()}\n#line {version_line + 1}{after}", src, 0)


def parse_log(log: str, stage_sources: dict[str, ShaderSource], kind: str) -> list[ErrorInfo]:
    """Turn a GL info log into errors with the student's file and line."""
    errors: list[ErrorInfo] = []
    stage = None
    for raw in log.splitlines():
        line = raw.strip()
        if not line or set(line) <= {"="}:
            continue
        if line in ("vertex_shader", "fragment_shader", "geometry_shader"):
            stage = line.split("_")[0]
            continue
        if line == "Program":  # moderngl's heading for the linker's log
            stage = None
            continue
        if line.startswith("GLSL Compiler failed") or line.startswith("GLSL Linker failed"):
            continue
        m = _MESSAGE.match(line)
        if m and stage in stage_sources:
            lineno = int(m.group(2))
            file, student_line = stage_sources[stage].origin(lineno)
            errors.append(ErrorInfo(kind, m.group(5).strip() or line, file, student_line, stage))
        else:
            src = stage_sources.get(stage) if stage else None
            errors.append(ErrorInfo(kind, re.sub(r"^error:\s*", "", line), src.path if src else None, None, stage))
    if not errors:
        errors.append(ErrorInfo(kind, log.strip() or f"{kind} with no message from the driver"))
    return errors


def build_program(ctx: moderngl.Context, vertex: ShaderSource, fragment: ShaderSource) -> moderngl.Program:
    """Compile and link; raise :class:`BuildError` with mapped messages on failure."""
    refused = [e for stage, src in (("vertex", vertex), ("fragment", fragment)) for e in huge_arrays(src, stage)]
    refused = refused or too_many_outputs(vertex)
    if not refused:
        refused = compatibility_builtins(vertex, "vertex") + compatibility_builtins(fragment, "fragment")
    v, f = prepare(vertex), prepare(fragment)
    if refused:
        try:  # what the compiler says comes first: a shader that does not compile is that
            ctx.program(vertex_shader=v.text, fragment_shader=f.text).release()
        except moderngl.Error:
            pass
        else:
            raise BuildError(refused)
    try:
        return ctx.program(vertex_shader=v.text, fragment_shader=f.text)
    except moderngl.Error as e:
        msg = str(e)
        kind = "link-error" if "Linker" in msg or "link" in msg.lower().split("\n", 1)[0] else "compile-error"
        raise BuildError(parse_log(msg, {"vertex": vertex, "fragment": fragment}, kind)) from None
