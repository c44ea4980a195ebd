"""Gradescope ``results.json`` (the autograder's output file).

Top level: ``score``, ``execution_time``, ``output``, ``visibility``, ``stdout_visibility`` and
``tests[]`` (each ``name``, ``score``, ``max_score``, ``status`` passed/failed, ``output``,
``tags``, ``visibility``). The top-level score is the sum of the tests' scores.

What a status means is its policy (:mod:`harness.report.verdict`). It is always writable: with
``result=None`` (grading died part-way) or a result whose status is error / crashed, the score
is 0 and the output says it is a harness problem and to contact the TA; no test blames the
student, and none carries points the student could lose (``max_score`` 0), so a later regrade
replaces it. A time-out is the student's: every check scores 0 of its points, and the output
names the time limit and its usual cause. Written atomically.
"""

from __future__ import annotations

import json
import math
import os
import sys
from pathlib import Path
from typing import Any

from harness.atomic import atomic_write
from harness.report.host_view import check_lines, host_view
from harness.report.sanitize import for_text
from harness.report.verdict import verdict
from harness.result import CheckResult
from harness.status import HARNESS_PROBLEM, Status

VISIBILITY = "visible"
STDOUT_VISIBILITY = "hidden"


def _num(v: Any) -> float:
    try:
        f = float(v)
    except (TypeError, ValueError):
        return 0.0
    return f if math.isfinite(f) else 0.0


def _round(v: float) -> float:
    r = round(v, 4)
    return int(r) if r == int(r) else r


def _total_time(r: CheckResult | None) -> float:
    if r is None or not r.timings:
        return 0.0
    if "total" in r.timings:
        return _num(r.timings["total"])
    return sum(_num(v) for v in r.timings.values())


def _errors_text(r: CheckResult) -> str:
    lines = []
    for e in r.errors:
        where = (
            f"{os.path.basename(e.file)}:{e.line}: " if e.file and e.line else (f"line {e.line}: " if e.line else "")
        )
        lines.append(f"{where}{e.message}")
    return "\n".join(lines)


def build_results(result: CheckResult | None, error: str | None = None) -> dict[str, Any]:
    """The results.json document (a dict)."""
    tests: list[dict[str, Any]] = []
    v = verdict(result)
    harness_problem = result is None or v.harness_fault
    if harness_problem:
        what = "The grading process crashed" if v.status == Status.CRASHED else "The autograder failed"
        detail = error or (_errors_text(result) if result is not None else "") or "no details"
        out = (
            f"{what}: {HARNESS_PROBLEM}. This is not a result for your shaders and costs you "
            f"no points; your TA will regrade it.\n\nDetails for the TA: {detail}"
        )
        tests.append(
            {
                "name": "Autograder problem (not your fault — tell your TA)",
                "score": 0,
                "max_score": 0,
                "status": "failed",
                "output": out,
                "tags": ["harness"],
                "visibility": "visible",
            }
        )
        top = out
    elif v.status == Status.TIMEOUT:  # the student's: nothing finished, nothing scores
        detail = _errors_text(result)
        out = v.line + (f"\n\n{detail}" if detail else "")
        assessed = [c for c in result.checks if c.assessed]
        for c in assessed:
            tests.append(
                {
                    "name": c.title or c.id,
                    "score": 0,
                    "max_score": _round(_num(c.max_points)),
                    "status": "failed",
                    "output": out,
                    "tags": [c.id],
                    "visibility": "visible",
                }
            )
        if not assessed:
            tests.append(
                {
                    "name": "Shaders finish within the time limit",
                    "score": 0,
                    "max_score": _round(_num(result.max_score)),
                    "status": "failed",
                    "output": out,
                    "tags": ["timeout"],
                    "visibility": "visible",
                }
            )
        top = detail
    elif result.checks:
        host = host_view(result)  # a hand-in graded with its framework: findings at their C++ lines, the matrices
        for c in result.checks:
            if not c.assessed:
                continue  # graded by hand; listed in the top-level output
            lines = []
            if c.passed:
                lines.append("Passed.")
            elif c.diagnosis is not None:
                lines.append(c.diagnosis.message)
                if c.diagnosis.hint:
                    lines.append(f"Hint: {c.diagnosis.hint}")
                lines += [f"- {ev}" for ev in c.diagnosis.evidence]
            else:
                lines.append("Failed.")
            lines += [f"Note: {n}" for n in c.notes]  # a minor deviation and its cost, or why the renders differ
            if c.cases:
                lines.append("Cases: " + ", ".join(c.cases))
            extra = check_lines(host, c.id) if host is not None else []
            lines += [""] + extra if extra else []
            tests.append(
                {
                    "name": c.title or c.id,
                    "score": _round(_num(c.points)),
                    "max_score": _round(_num(c.max_points)),
                    "status": "passed" if c.passed else "failed",
                    "output": "\n".join(lines),
                    "tags": [c.id],
                    "visibility": "visible",
                }
            )
        top = ""
        if result.errors:
            top = _errors_text(result)
    else:  # did not compile / link / bind: a real result for the student
        kind = result.errors[0].kind if result.errors else "check"
        name = {
            "compile-error": "Shaders compile",
            "link-error": "Shaders link",
            "binding": "Shader inputs found",
            "discovery": "Shader files found",
            "usage": "Shader files usable",
        }.get(kind, "Check")
        text = _errors_text(result) or f"status {result.status}"
        tests.append(
            {
                "name": name,
                "score": _round(_num(result.score)),
                "max_score": _round(_num(result.max_score)),
                "status": "passed" if v.status == Status.PASSED else "failed",
                "output": text,
                "tags": [kind],
                "visibility": "visible",
            }
        )
        top = text

    score = _round(sum(_num(t["score"]) for t in tests))
    if (
        result is not None
        and not harness_problem
        and v.status != Status.TIMEOUT
        and abs(score - _num(result.score)) > 1e-6
    ):
        print(
            f"gradescope: warning: sum of test scores {score} differs from the result's score "
            f"{result.score}; reporting {score}",
            file=sys.stderr,
        )
    if result is not None and not harness_problem:
        said = v.line if v.status in (Status.PASSED, Status.TIMEOUT) else "Some checks fail; see below."
        head = f"Score: {score:g} / {_num(result.max_score):g}. {said}"
        d = result.main_diagnosis
        if d is not None:
            head += f"\n\n{d.message}\nHint: {d.hint}"
        if result.not_assessed:
            head += "\n\nNot assessed automatically (your TA grades these): " + ", ".join(result.not_assessed)
        top = head + (f"\n\n{top}" if top else "")
    return {
        "score": score,
        "execution_time": _round(_total_time(result)),
        "output": top,
        "visibility": VISIBILITY,
        "stdout_visibility": STDOUT_VISIBILITY,
        "tests": tests,
    }


def write_results_json(result: CheckResult | None, path: str | Path, error: str | None = None) -> Path:
    """Write Gradescope's results.json to ``path`` atomically; never raises for a bad result."""
    try:
        doc = build_results(result, error)
    except Exception as ex:  # a malformed result is itself a harness problem
        doc = build_results(
            None, f"{error + '; ' if error else ''}could not summarize the result: {type(ex).__name__}: {ex}"
        )
    path = Path(path)
    doc = _escaped(doc)
    data = json.dumps(doc, indent=2, ensure_ascii=False, allow_nan=False).encode("utf-8") + b"\n"
    atomic_write(path, data)
    return path


def _escaped(value: Any) -> Any:
    """Every text of the document with its control characters escaped visibly (a student's file
    name with an ESC or a right-to-left override shows as ``\\x1b``, ``\\u202e`` on Gradescope's
    page: harness.report.sanitize's one policy), line feeds and tabs kept."""
    if isinstance(value, str):
        return for_text(value)
    if isinstance(value, dict):
        return {k: _escaped(v) for k, v in value.items()}
    if isinstance(value, list):
        return [_escaped(v) for v in value]
    return value
