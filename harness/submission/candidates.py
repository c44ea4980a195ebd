"""What discovery finds: shader candidates, each with its stage (told by extension, section or
content), and the error that says none fits."""

from __future__ import annotations

import re
from dataclasses import dataclass, field

VERTEX = "vertex"


FRAGMENT = "fragment"


_COMMENT_START = re.compile(r"/[/*]")


# possessive quantifiers (``++``, ``*+``): a failed match gives nothing back, so a long run of
# spaces costs one pass, never one pass per split of the run
MAIN = re.compile(r"\bvoid\s++main\s*+\(")


_GL_POSITION = re.compile(r"\bgl_Position\b")


_FRAG_OUT = re.compile(
    r"\bgl_FragColor\b|\bgl_FragData\b|(?:^|[;\s)])out\s++(?:(?:highp|mediump|lowp)\s++)?vec4\b", re.M
)


class DiscoveryError(Exception):
    """No usable shader pair in the submission; the message says what was found and what to do."""

    def __init__(
        self,
        message: str,
        found: list[str] | None = None,
        file: str | None = None,
        line: int | None = None,
        stage: str | None = None,
        reason: str = "discovery",
    ):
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
    guards: tuple = ()  # cpp.Guard s: C++ conditional groups it is in that the file does not decide
    condition: str = ""  # for notes: the innermost such group, ``#ifdef OLD (Renderer.cpp:12)``

    def describe(self) -> str:
        where = f"{self.path}" + (f" (line {self.first_line})" if self.first_line != 1 else "")
        return f"{self.stage} shader {where} [{self.how}]"


@dataclass
class Found:
    candidates: list[Candidate] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    seen_files: list[str] = field(default_factory=list)
    defines: set[str] = field(default_factory=set)  # macros the hand-in's C++ files #define


def strip_comments(text: str) -> str:
    """``text`` with each comment replaced by its newlines (lines keep their numbers). One pass:
    each comment's end is searched for once, and an unterminated ``/*`` runs to the end of the
    text, as in C (a regex with a lazy ``.*?`` searched the rest of the text again from every
    ``/*``: quadratic)."""
    out: list[str] = []
    pos = 0
    while (m := _COMMENT_START.search(text, pos)) is not None:
        start = m.start()
        if text[start + 1] == "/":
            end = text.find("\n", start + 2)
            end = len(text) if end < 0 else end
        else:
            end = text.find("*/", start + 2)
            end = len(text) if end < 0 else end + 2
        out.append(text[pos:start])
        out.append("\n" * text.count("\n", start, end))
        pos = end
    out.append(text[pos:])
    return "".join(out)


def classify(text: str) -> str | None:
    """The stage a complete shader's text is for, by its content (None: not a shader with main)."""
    code = strip_comments(text)
    if not MAIN.search(code):
        return None
    if _GL_POSITION.search(code):
        return VERTEX
    if _FRAG_OUT.search(code):
        return FRAGMENT
    return None


def is_binary(data: bytes | str) -> bool:
    """Binary data, not text: a NUL or over 5 % control characters in the first 8 KiB (of the
    decoded characters for text in UTF-16/32, whose bytes hold NULs; see source.unicode_text)."""
    sample = data[:8192]
    if isinstance(sample, str):
        if "\0" in sample:
            return True
        codes = [ord(ch) for ch in sample]
    else:
        if b"\x00" in sample:
            return True
        codes = list(sample)
    if not codes:
        return False
    bad = sum(1 for b in codes if b < 9 or 13 < b < 32 or b == 127)
    return bad / len(codes) > 0.05
