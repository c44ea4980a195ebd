"""Where a fragment shader writes its colour: the statement a finding about the colour names.

"Your colour does not depend on the light: task3.frag:20 overwrites it" needs the statement
that last writes the colour output. This is the one lookup of it, kept small and textual
(comments blanked, line numbers kept) until the parsed-GLSL front end replaces it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from harness.submission.source import ShaderSource

_COMMENT = re.compile(r"/\*.*?\*/|//[^\n]*", re.S)
_OUTPUT = re.compile(r"\bout\s+(?:(?:highp|mediump|lowp)\s+)?(?:vec[34]|float)\s+(\w+)\s*(?:\[[^\]]*\])?\s*;")
_LEGACY = ("gl_FragColor", "gl_FragData")


@dataclass(frozen=True)
class ColourWrite:
    file: str
    line: int
    excerpt: str  # the statement, whitespace collapsed, cut to 90 characters
    overwrites: bool  # a plain assignment after another write of the same output

    def where(self) -> str:
        return f"{self.file}:{self.line} `{self.excerpt}`"


def _blank(match: re.Match) -> str:
    return re.sub(r"[^\n]", " ", match.group(0))


def colour_write(fragment: ShaderSource) -> ColourWrite | None:
    """The last statement (in source order) that writes the colour output, or None where none
    is found (no ``out`` colour, or written only through a function's out parameter)."""
    text = _COMMENT.sub(_blank, fragment.text)
    names = [m.group(1) for m in _OUTPUT.finditer(text)] or [n for n in _LEGACY if n in text]
    if not names:
        return None
    target = "|".join(map(re.escape, names))
    writes = list(re.finditer(rf"\b(?:{target})\b\s*(?:\.\w+|\[[^\]]*\])?\s*([-+*/]?=)(?!=)", text))
    if not writes:
        return None
    last = writes[-1]
    end = text.find(";", last.end())
    statement = " ".join(text[last.start() : end + 1 if end >= 0 else len(text)].split())
    rhs = text[last.end() : end if end >= 0 else len(text)]
    plain = last.group(1) == "=" and "." not in text[last.start() : last.start(1)]
    overwrites = len(writes) > 1 and plain and not re.search(rf"\b(?:{target})\b", rhs)
    file, line = fragment.origin(text.count("\n", 0, last.start()) + 1)
    return ColourWrite(file, line, statement if len(statement) <= 90 else statement[:87] + "...", overwrites)


def first_use(fragment: ShaderSource, name: str) -> ColourWrite | None:
    """The first statement in ``fragment`` that reads ``name`` (a uniform), its declaration
    left out (``overwrites`` always False); None where none is found."""
    text = _COMMENT.sub(_blank, fragment.text)
    for m in re.finditer(rf"\b{re.escape(name)}\b", text):
        start = max(text.rfind(";", 0, m.start()), text.rfind("{", 0, m.start()), text.rfind("}", 0, m.start())) + 1
        end = text.find(";", m.end())
        statement = " ".join(text[start : end + 1 if end >= 0 else len(text)].split())
        if re.match(r"(?:layout\s*\([^)]*\)\s*)?uniform\b", statement):
            continue
        file, line = fragment.origin(text.count("\n", 0, m.start()) + 1)
        return ColourWrite(file, line, statement if len(statement) <= 90 else statement[:87] + "...", False)
    return None
