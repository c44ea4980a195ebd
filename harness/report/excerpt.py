"""Compile errors beside the student's source: which lines to show, each message under its line."""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass

from harness.report.sanitize import clean
from harness.result import ErrorInfo

SOURCE_CONTEXT = 3  # lines shown either side of an error line
SHORT_SOURCE = 40  # a shader this short is shown whole


@dataclass
class SourceRow:
    kind: str  # "line", "note" (an error message under its line) or "gap" (lines left out)
    number: int = 0
    text: str = ""
    hit: bool = False  # a line an error points at


def where(e: ErrorInfo) -> str:
    """Where an error points, as a prefix ("fragment shader, task3.frag:9: "), or ""."""
    bits = []
    if e.stage:
        bits.append(f"{e.stage} shader")
    if e.file:
        bits.append(os.path.basename(str(e.file)) + (f":{e.line}" if e.line else ""))
    elif e.line:
        bits.append(f"line {e.line}")
    return (", ".join(bits) + ": ") if bits else ""


def source_rows(text: str, errs: Iterable[ErrorInfo]) -> list[SourceRow]:
    """The source around the error lines, each error's message directly under its line."""
    lines = clean(text).expandtabs(4).splitlines() or [""]
    msgs: dict[int, list[str]] = {}
    for e in errs:
        ln = int(e.line) if e.line else 0
        ln = min(max(ln, 1), len(lines))
        msgs.setdefault(ln, []).append(e.message)
    show: set[int] = set()
    for ln in msgs:
        show.update(range(max(1, ln - SOURCE_CONTEXT), min(len(lines), ln + SOURCE_CONTEXT) + 1))
    if len(lines) <= SHORT_SOURCE:
        show = set(range(1, len(lines) + 1))
    rows: list[SourceRow] = []
    prev = 0
    for ln in sorted(show):
        if ln > prev + 1:
            rows.append(SourceRow("gap"))
        rows.append(SourceRow("line", ln, lines[ln - 1], ln in msgs))
        rows += [SourceRow("note", ln, m) for m in msgs.get(ln, [])]
        prev = ln
    if prev < len(lines):
        rows.append(SourceRow("gap"))
    return rows
