"""Where a fragment shader writes its colour: the statement a finding about the colour names
("your colour does not depend on the light: task3.frag:20 overwrites it"), read from the front
end's parse (:mod:`harness.submission.statements`)."""

from __future__ import annotations

from dataclasses import dataclass

from harness.submission.source import ShaderSource
from harness.submission.statements import Span, colour_overwritten, colour_writer, reader_of


@dataclass(frozen=True)
class ColourWrite:
    file: str
    line: int
    excerpt: str  # the statement, whitespace collapsed, cut short
    overwrites: bool  # a plain assignment after another write of the same output

    def where(self) -> str:
        return f"{self.file}:{self.line} `{self.excerpt}`"


def _of(span: Span | None, overwrites: bool = False) -> ColourWrite | None:
    return None if span is None else ColourWrite(span.file, span.line, span.excerpt, overwrites)


def colour_write(fragment: ShaderSource) -> ColourWrite | None:
    """The last statement (in source order) that writes the colour output, or None where none
    is found (no colour written in a function, or only through a function's out parameter)."""
    return _of(colour_writer(fragment), colour_overwritten(fragment))


def first_use(fragment: ShaderSource, name: str) -> ColourWrite | None:
    """The first statement in a function of ``fragment`` that reads ``name`` (a uniform)."""
    return _of(reader_of(fragment, name))
