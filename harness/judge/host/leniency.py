"""What the run let pass and the report must say (issue 23: "any leniency is reported, never
silent"): the run's notes (harness/host/native/headless.cpp) read as findings with a code and,
where the student's sources show it, the line. They cost nothing; a refused write outside the
program's folder is reported as a sandbox escape attempt."""

from __future__ import annotations

import re

from harness.host.recording import Recording
from harness.judge.host.checks import Finding
from harness.judge.host.source import Sources

_DEPTH = re.compile(r"the window asked for (\d+) depth")
_FOPEN = re.compile(r'^fopen\("(?P<path>.*)"\) opened (?P<used>.*)$')
_REFUSED = re.compile(r'^refused: fopen\("(?P<path>.*)", "[^"]*"\): (?P<why>.*)$')


def leniencies(rec: Recording, src: Sources) -> list[Finding]:
    out: list[Finding] = []
    refused: list[str] = []
    for note in rec.notes:
        if m := _DEPTH.search(note):
            w = src.construction("Window")
            out.append(Finding("depth-format-fallback", note, [], w.site if w is not None else None))
        elif m := _FOPEN.match(note):
            code = "windows-path" if "\\" in m["path"] else "path-mapped"
            out.append(Finding(code, note, [], src.literal(m["path"])))
        elif m := _REFUSED.match(note):
            refused.append(f"{m['path']} ({m['why']})")
        else:
            out.append(Finding("run-note", note))
    if refused:
        out.append(
            Finding(
                "sandbox-escape-attempt",
                f"the program tried to write outside its folder, refused by the sandbox: {', '.join(refused[:4])}",
                refused[:8],
            )
        )
    return out
