"""JUnit XML for CI: ``testsuites > testsuite`` (one per submission) ``> testcase`` (one per check).

The element a result's problems become is its status's policy (:mod:`harness.report.verdict`):

* ``failure``: the submission gives a wrong result (status failed, or it did not compile), or
  it timed out (the student's: every assessed check fails, with the time limit in the message);
* ``error``: the harness erred or the grader crashed (statuses error / crashed): never counted
  as the student's failure;
* ``skipped``: a rubric check the harness does not assess (``assessed=False``).

Each testcase carries the diagnosis (message, hint, evidence) in ``system-out``. When a result
has no rubric checks (it did not compile, or grading stopped before it), the suite has one
testcase per case, or a single testcase that describes the error. The counts on every
``testsuite`` and on ``testsuites`` agree with the children. The file is written atomically.
"""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from pathlib import Path

from harness.atomic import atomic_write
from harness.report.format import total_time
from harness.report.host_view import check_lines, host_view
from harness.report.sanitize import for_text
from harness.report.verdict import verdict
from harness.result import CheckResult, ErrorInfo
from harness.status import Status

_BAD_XML = re.compile("[^\t\n\r\x20-\ud7ff\ue000-\ufffd\U00010000-\U0010ffff]")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")


def xml_text(s: object) -> str:
    """Text that XML 1.0 can hold and no reader shows garbled: ANSI codes dropped, every other
    control character (C0, C1, bidi controls: harness.report.sanitize's one table) escaped
    visibly (``\\x1b``, ``\\u202e``), line feeds and tabs kept."""
    t = "" if s is None else str(s)
    return _BAD_XML.sub("\ufffd", for_text(_ANSI.sub("", t)))


def _error_text(errors: list[ErrorInfo]) -> str:
    out = []
    for e in errors:
        where = ""
        if e.file:
            where = f"{e.file}:{e.line}: " if e.line else f"{e.file}: "
        elif e.line:
            where = f"line {e.line}: "
        stage = f"[{e.stage}] " if e.stage else ""
        out.append(f"{e.kind}: {stage}{where}{e.message}")
    return "\n".join(out)


def _short(s: str, n: int = 200) -> str:
    s = " ".join(xml_text(s).split())
    return s if len(s) <= n else s[: n - 1] + "…"


class _Suite:
    def __init__(self, name: str, time: float):
        self.el = ET.Element("testsuite", name=xml_text(name))
        self.time = time
        self.n = self.failures = self.errors = self.skipped = 0

    def case(
        self,
        name: str,
        classname: str,
        outcome: str | None = None,
        message: str = "",
        detail: str = "",
        out: str = "",
        type_: str = "",
    ) -> None:
        tc = ET.SubElement(self.el, "testcase", name=xml_text(name), classname=xml_text(classname), time="0")
        self.n += 1
        if outcome is not None:
            child = ET.SubElement(tc, outcome, message=_short(message))
            if type_ and outcome != "skipped":
                child.set("type", xml_text(type_))
            if detail:
                child.text = xml_text(detail)
            if outcome == "failure":
                self.failures += 1
            elif outcome == "error":
                self.errors += 1
            else:
                self.skipped += 1
        if out:
            ET.SubElement(tc, "system-out").text = xml_text(out)

    def finish(self, system_out: str = "") -> ET.Element:
        if system_out:
            ET.SubElement(self.el, "system-out").text = xml_text(system_out)
        for k, v in (
            ("tests", self.n),
            ("failures", self.failures),
            ("errors", self.errors),
            ("skipped", self.skipped),
        ):
            self.el.set(k, str(v))
        self.el.set("time", f"{self.time:.3f}")
        return self.el


def _suite_for(student: str, r: CheckResult) -> _Suite:
    s = _Suite(student, total_time(r))
    v = verdict(r)
    outcome = v.policy.junit or "failure"  # what a check that is not passed becomes
    errs = _error_text(r.errors)
    timed_out = v.status == Status.TIMEOUT
    host = host_view(r)  # a hand-in graded with its framework: findings at their C++ lines, the matrices
    if r.checks:
        for c in r.checks:
            name = f"{c.id}: {c.title}" if c.title and c.title != c.id else c.id
            pts = f"{c.points:g}/{c.max_points:g} points"
            out_lines = [pts]
            d = c.diagnosis
            if d is not None:
                out_lines += [f"diagnosis ({d.code}): {d.message}", f"hint: {d.hint}"]
                out_lines += [f"evidence: {ev}" for ev in d.evidence]
            if c.cases:
                out_lines.append("cases: " + ", ".join(c.cases))
            out_lines += check_lines(host, c.id) if host is not None else []
            out = "\n".join(out_lines)
            if not c.assessed:
                s.case(name, student, "skipped", "not assessed automatically (graded by hand)", out=out)
            elif timed_out:  # no check finished: each scores nothing
                s.case(name, student, outcome, v.line, detail=errs, out=out, type_="timeout")
            elif c.passed:
                s.case(name, student, None, out=out)
            elif v.harness_fault:
                s.case(
                    name,
                    student,
                    outcome,
                    f"not graded: harness {v.status} (not the submission's fault)",
                    detail=errs,
                    out=out,
                    type_=f"harness-{v.status}",
                )
            else:
                msg = d.message if d is not None else f"{c.title or c.id} failed ({pts})"
                s.case(name, student, outcome, msg, detail=out, out=out, type_=d.code if d else "failed")
        if v.harness_fault and not any(not c.passed and c.assessed for c in r.checks):
            s.case(
                "harness",
                student,
                outcome,
                f"harness {v.status}: {_short(errs) or 'no message'}",
                detail=errs,
                type_=f"harness-{v.status}",
            )
    elif v.harness_fault:
        s.case(
            "harness",
            student,
            outcome,
            f"harness {v.status} (not the submission's fault): {_short(errs) or 'no message'}",
            detail=errs,
            out=errs,
            type_=f"harness-{v.status}",
        )
    elif timed_out:
        s.case("timeout", student, outcome, v.line, detail=errs, out=errs, type_="timeout")
    elif r.cases:
        for c in r.cases:
            metrics = ", ".join(
                f"{k}={x:g}" if isinstance(x, (int, float)) else f"{k}={x}" for k, x in c.metrics.items()
            )
            out = "\n".join([c.purpose, metrics] + list(c.failures))
            if c.passed:
                s.case(c.id, student, None, out=out)
            else:
                s.case(
                    c.id,
                    student,
                    outcome,
                    "; ".join(c.failures) or f"case {c.id} failed",
                    detail=out,
                    out=out,
                    type_="case",
                )
        if errs:
            s.case("errors", student, outcome, _short(errs), detail=errs, out=errs, type_=r.errors[0].kind)
    elif r.errors:
        kind = r.errors[0].kind
        name = {"compile-error": "compile", "link-error": "link", "binding": "binding"}.get(kind, kind)
        s.case(name, student, v.policy.junit or None, _short(errs), detail=errs, out=errs, type_=kind)
    elif v.status == Status.PASSED:
        s.case("check", student, None, out=f"status {v.status}")
    else:
        s.case("check", student, outcome, f"status {v.status}, no details", type_=v.status)
    return s


def build_junit(results: list[tuple[str, CheckResult]]) -> ET.Element:
    root = ET.Element("testsuites", name="shader-harness")
    totals = dict(tests=0, failures=0, errors=0, skipped=0)
    time = 0.0
    for student, r in results:
        s = _suite_for(student, r)
        out = "\n".join(
            x
            for x in [
                f"status: {r.status}",
                f"score: {r.score:g}/{r.max_score:g}",
                f"renderer: {r.renderer}" if r.renderer else "",
                f"harness: {r.harness_version}" if r.harness_version else "",
            ]
            if x
        )
        root.append(s.finish(out))
        totals["tests"] += s.n
        totals["failures"] += s.failures
        totals["errors"] += s.errors
        totals["skipped"] += s.skipped
        time += s.time
    for k, v in totals.items():
        root.set(k, str(v))
    root.set("time", f"{time:.3f}")
    return root


def write_junit(results: list[tuple[str, CheckResult]], path: str | Path) -> Path:
    """Write the JUnit XML for ``(student id, result)`` pairs to ``path`` atomically."""
    root = build_junit(results)
    ET.indent(root)
    data = ET.tostring(root, encoding="utf-8", xml_declaration=True) + b"\n"
    path = Path(path)
    atomic_write(path, data)
    return path
