"""The plain-text verdict of `harness check`: what a student reads in a terminal.

The verdict line is :func:`harness.report.verdict.verdict`'s, as in every other report."""

from __future__ import annotations

import sys

from harness.report.verdict import verdict
from harness.result import CheckResult
from harness.status import Status
from harness.submission.source import ShaderSource


def source_context(
    src: ShaderSource | None, file: str | None, line: int | None, before: int = 1
) -> list[tuple[int, str]]:
    """The student's lines up to the reported one (compilers often report the line after a typo)."""
    if src is None or line is None or file != src.path:
        return []
    lines = src.text.splitlines()
    return [(n, lines[n - 1]) for n in range(max(1, line - before), line + 1) if n <= len(lines)]


def print_result(
    result: CheckResult,
    notes: list[str],
    vertex: ShaderSource | None,
    fragment: ShaderSource | None,
    out=sys.stdout,
    verbose: bool = False,
    report: str | None = None,
) -> None:
    w = out.write
    w(
        f"shader-harness {result.harness_version} | {result.renderer} | suite {result.suite.get('name', '?')}"
        f" ({len(result.cases)} renders)\n"
    )
    for k, v in result.sources.items():
        w(f"  {k:9s} {v}\n")
    for n in notes:
        w(f"  note: {n}\n")
    if result.errors:
        w("\nProblems\n")
        for e in result.errors:
            where = f"{e.file}:{e.line}: " if e.file and e.line else (f"{e.file}: " if e.file else "")
            w(f"  {where}{e.kind}: {e.message}\n")
            src = {"vertex": vertex, "fragment": fragment}.get(e.stage or "")
            for n, text in source_context(src, e.file, e.line):
                w(f"      {n:4d} {'>' if n == e.line else '|'} {text.rstrip()}\n")
    if result.bindings:
        w("\nBindings (role <- your name)\n")
        for b in result.bindings:
            extra = f"  {b.interpretation}" if b.interpretation else ""
            w(f"  {b.role:18s} <- {b.name} ({b.kind} {b.gl_type}){extra}\n")
    if result.fitted_scale is not None:
        w(f"\n  brightness c_d*E_L/pi found in your images: {result.fitted_scale}")
        if result.expected_scale is not None:
            w(f" (expected {result.expected_scale} for the c_d and E_L the harness set)")
        w("\n")
    if result.cases:
        failing = [c for c in result.cases if not c.passed]
        w(f"\nCases: {len(result.cases) - len(failing)} of {len(result.cases)} pass\n")
        for c in result.cases if verbose else failing:
            w(f"  {'PASS' if c.passed else 'FAIL'} {c.id:28s} {c.purpose}\n")
            for f in c.failures:
                w(f"       {f}\n")
    if result.checks:
        w("\nRubric\n")
        for ch in result.checks:
            mark = "PASS" if ch.passed else ("n/a " if not ch.assessed else "FAIL")
            w(f"  {mark} {ch.points:4.1f}/{ch.max_points:<4.1f} {ch.title}\n")
            if ch.diagnosis and not ch.passed:
                d = ch.diagnosis
                w(f"       [{d.code}] {d.message}\n")
                for e in d.evidence[:2]:
                    w(f"         evidence: {e}\n")
                w(f"       hint: {d.hint}\n")
    for n in result.not_assessed:
        w(f"  not assessed: {n}\n")
    n_pass = sum(c.passed for c in result.cases)
    v = verdict(result)
    score = f", score {result.score:g}/{result.max_score:g}" if result.max_score and not v.harness_fault else ""
    w(f"\nVerdict: {v.label} ({n_pass}/{len(result.cases)} cases passed{score})\n")
    if v.status not in (Status.PASSED, Status.FAILED):  # whose fault it is, and what to do
        w(f"  {v.line}\n")
    if report:
        w(f"Report with pictures: {report}/index.html\n")
    elif not result.passed and result.cases:
        w("For pictures of each case, add --report DIR and open DIR/index.html\n")
