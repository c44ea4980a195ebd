"""The plain-text verdict of `harness check`: what a student reads in a terminal.

The verdict line is :func:`harness.report.verdict.verdict`'s, as in every other report. Every
value is printed through :func:`harness.report.sanitize.for_terminal` (a log or a hint of several
lines line by line, each indented), so a file name, a source line or a compiler message cannot
forge a line of the output or send escape sequences to the terminal."""

from __future__ import annotations

import sys

from harness.report.format import exact_brightness, exact_cases_line, listed, source_where, term_tail
from harness.report.host_view import host_lines, host_view
from harness.report.sanitize import for_terminal as t
from harness.report.sanitize import terminal_lines
from harness.report.verdict import verdict
from harness.result import CheckResult, ErrorInfo
from harness.status import Status
from harness.submission.source import ShaderSource


def source_context(
    src: ShaderSource | None, file: str | None, line: int | None, before: int = 1
) -> list[tuple[int, str]]:
    """The student's lines up to the reported one (compilers often report the line after a typo)."""
    if src is None or line is None or file != src.path:
        return []
    lines = src.text.split("\n")  # as the compiler counts (ShaderSource made every line break \n)
    return [(n, lines[n - 1]) for n in range(max(1, line - before), line + 1) if n <= len(lines)]


# error kinds whose message may be a log of several lines (the driver's, a crashed process's)
LOG_KINDS = frozenset({"compile-error", "link-error", "harness", "timeout", "crashed"})


def error_lines(e: ErrorInfo) -> list[str]:
    """``file:line: kind: message`` as terminal lines, escaped: a log (:data:`LOG_KINDS`) line by
    line, any other message as one line, so a newline in a file name it names shows as ``\\n``."""
    where = f"{t(e.file)}:{e.line}: " if e.file and e.line else (f"{t(e.file)}: " if e.file else "")
    lines = terminal_lines(e.message) if e.kind in LOG_KINDS else [t(e.message)]
    return [f"{where}{t(e.kind)}: {lines[0]}", *lines[1:]]


def _block(first: str, text: object, indent: str) -> str:
    """``first`` followed by ``text``, its further lines under ``indent``: terminal lines, escaped."""
    lines = terminal_lines(text)
    return "".join(f"{first if i == 0 else indent}{ln}\n" for i, ln in enumerate(lines))


MARKS = {True: "✓", False: "✗", None: "·"}  # right, wrong, not judged (a constant, unidentified)


def vertex_stage_lines(result: CheckResult) -> list[str]:
    """The section "What your vertex shader hands on": gl_Position and each output, one line
    each with its meaning and ✓/✗ (``result.stages["vertex"]``), then the notes; escaped."""
    stage = (result.stages or {}).get("vertex")
    if not isinstance(stage, dict):
        return []
    lines = ["", "What your vertex shader hands on"]
    if stage.get("fallback"):
        lines.append(f"  {t(stage['fallback'])}")
    outputs = ([stage["position"]] if isinstance(stage.get("position"), dict) else []) + [
        o for o in listed(stage.get("outputs")) if isinstance(o, dict)
    ]
    for o in outputs:
        lines.append(f"  {_mark(o.get('correct'))} {t(o.get('name') or '?')}: {t(o.get('meaning') or '')}")
        where = source_where(o.get("source"))
        if where:
            lines.append(f"      at {t(where)}: {t(o['source'].get('excerpt') or '')}")
        if o.get("departure"):
            lines.append(f"      {t(o['departure'])}")
    lines += [f"  note: {t(n)}" for n in listed(stage.get("notes"))]
    return lines if len(lines) > 2 else []


def _mark(correct: object) -> str:
    return MARKS[correct] if correct is True or correct is False else MARKS[None]


def fragment_stage_lines(result: CheckResult) -> list[str]:
    """The section "What your fragment shader computes" (``result.stages["fragment"]``): why the
    images decided, if they did; the shader's response term by term with ✓/✗/·, ``(minor)`` or
    the check it is charged to; how many cases eq. (7) explains on exact inputs; the notes.
    Escaped; no lines where the result holds no fragment stage."""
    stage = (result.stages or {}).get("fragment")
    if not isinstance(stage, dict):
        return []
    lines = ["", "What your fragment shader computes"]
    fallback, reason = stage.get("fallback"), stage.get("reason")
    if fallback:
        lines.append(f"  {t(fallback)}")
    if reason and reason != fallback:
        lines.append(f"  {t(reason)}")
    for term in listed(stage.get("terms")):
        if not isinstance(term, dict):
            continue
        tail = term_tail(term)
        words = term.get("words") or term.get("term") or "?"
        lines.append(f"  {_mark(term.get('correct'))} {t(words)}" + (f"  {t(tail)}" if tail else ""))
    cases = exact_cases_line(stage)
    if cases:
        lines.append(f"  {cases}")
    source = next((x.get("source") for x in listed(stage.get("terms")) if isinstance(x, dict)), None)
    if source_where(source):
        lines.append(f"  your colour is written at {t(source_where(source))}: {t(source.get('excerpt') or '')}")
    lines += [f"  note: {t(n)}" for n in listed(stage.get("notes"))]
    return lines if len(lines) > 2 else []


def print_result(
    result: CheckResult,
    notes: list[str],
    vertex: ShaderSource | None,
    fragment: ShaderSource | None,
    out=None,
    verbose: bool = False,
    report: str | None = None,
) -> None:
    w = (out if out is not None else sys.stdout).write  # bound when called: a redirected stdout is used
    w(
        f"shader-harness {t(result.harness_version)} | {t(result.renderer)} | suite {t(result.suite.get('name', '?'))}"
        f" ({len(result.cases)} renders)\n"
    )
    for k, v in result.sources.items():
        w(f"  {t(k):9s} {t(v)}\n")
    for n in notes:
        w(f"  note: {t(n)}\n")
    if result.errors:
        w("\nProblems\n")
        for e in result.errors:
            first, *more = error_lines(e)
            w(f"  {first}\n" + "".join(f"    {ln}\n" for ln in more))
            src = {"vertex": vertex, "fragment": fragment}.get(e.stage or "")
            for n, text in source_context(src, e.file, e.line):
                shown = t(text.rstrip(" \t"), tabsize=4)  # tabs as spaces, every control escaped
                w(f"      {n:4d} {'>' if n == e.line else '|'} {shown}\n")
    if result.bindings:
        w("\nBindings (role <- your name)\n")
        for b in result.bindings:
            extra = f"  {t(b.interpretation)}" if b.interpretation else ""
            w(f"  {t(b.role):18s} <- {t(b.name)} ({t(b.kind)} {t(b.gl_type)}){extra}\n")
    exact = exact_brightness(result)
    if exact is not None:  # one factor per report: the exact one
        w(f"\n  brightness c_d*E_L/pi of your fragment shader on exact inputs: {t(exact)}")
        w(f" (expected {t(result.expected_scale)} for the c_d and E_L the harness set)\n")
    elif result.fitted_scale is not None:
        w(f"\n  brightness c_d*E_L/pi found in your images: {t(result.fitted_scale)}")
        if result.expected_scale is not None:
            w(f" (expected {t(result.expected_scale)} for the c_d and E_L the harness set)")
        w("\n")
    for line in vertex_stage_lines(result) + fragment_stage_lines(result):
        w(line + "\n")
    for line in host_lines(host_view(result)):  # a hand-in graded with its framework
        w(t(line) + "\n")
    if result.cases:
        failing = [c for c in result.cases if not c.passed]
        w(f"\nCases: {len(result.cases) - len(failing)} of {len(result.cases)} pass\n")
        for c in result.cases if verbose else failing:
            w(f"  {'PASS' if c.passed else 'FAIL'} {t(c.id):28s} {t(c.purpose)}\n")
            for f in c.failures:
                w(f"       {t(f)}\n")
    if result.checks:
        w("\nRubric\n")
        for ch in result.checks:
            mark = "n/a " if not ch.assessed else ("PASS" if ch.passed else "FAIL")
            w(f"  {mark} {ch.points:4.1f}/{ch.max_points:<4.1f} {t(ch.title)}\n")
            if ch.diagnosis and not ch.passed:
                d = ch.diagnosis
                w(_block(f"       [{t(d.code)}] ", d.message, "       "))
                if getattr(d, "file", None) and getattr(d, "line", None):
                    w(f"         at {t(d.file)}:{d.line}: {t(d.excerpt or '')}\n")
                for e in d.evidence[:2]:
                    w(f"         evidence: {t(e)}\n")
                w(_block("       hint: ", d.hint, "       "))
            sources = listed(getattr(ch, "note_sources", None))
            for i, n in enumerate(listed(getattr(ch, "notes", None))):
                where = source_where(sources[i]) if i < len(sources) else ""
                w(f"       note: {t(n)}" + (f" ({t(where)})" if where else "") + "\n")
    for n in result.not_assessed:
        w(f"  not assessed: {t(n)}\n")
    n_pass = sum(c.passed for c in result.cases)
    v = verdict(result)
    score = f", score {result.score:g}/{result.max_score:g}" if result.max_score and not v.harness_fault else ""
    w(f"\nVerdict: {t(v.label)} ({n_pass}/{len(result.cases)} cases passed{score})\n")
    if v.status not in (Status.PASSED, Status.FAILED):  # whose fault it is, and what to do
        w(_block("  ", v.line, "  "))
    if report:
        w(f"Report with pictures: {t(report)}/index.html\n")
    elif not result.passed and result.cases:
        w("For pictures of each case, add --report DIR and open DIR/index.html\n")
