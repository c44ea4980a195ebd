"""What a result's status means to a reader, from :mod:`harness.status`'s policy alone.

The terminal, the HTML report, the class index, JUnit and Gradescope all ask :func:`verdict`,
so they cannot disagree: a harness error or a crashed grader is never the student's (no points
lost, "not your fault, tell your TA", JUnit ``<error>``); a time-out is the student's failure
(JUnit ``<failure>``, no points), said with the time limit and what usually causes it.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from harness.result import CheckResult, ErrorInfo
from harness.status import HARNESS_PROBLEM, Policy, Status

# an error's kind that stands for a status (the rest are the student's, or a compile log)
_KIND_STATUS = {
    "harness": Status.ERROR,
    "configuration": Status.ERROR,  # the TA's to fix (a bindings file, which matrix is which)
    "crashed": Status.CRASHED,
    "timeout": Status.TIMEOUT,
}
_LIMIT = re.compile(r"(\d+(?:\.\d+)?)\s*(ms|s|sec|seconds?|min|minutes?)\b")


@dataclass(frozen=True)
class Verdict:
    status: Status
    css: str  # pass / fail / error: the colour of a badge, banner or row
    line: str  # one line that says what happened and what to do

    @property
    def policy(self) -> Policy:
        return self.status.policy

    @property
    def label(self) -> str:
        return self.policy.label

    @property
    def harness_fault(self) -> bool:
        """Not the student's doing: no score is shown and no points are lost."""
        return self.policy.harness_fault


def status_of(result: CheckResult | None) -> Status:
    """The result's status; a missing result, or one whose ``passed`` contradicts a pass or a
    failure, is a harness problem (never a pass, never the student's failure)."""
    if result is None:
        return Status.ERROR
    st = Status.of(result.status)
    if st in (Status.PASSED, Status.FAILED) and (st == Status.PASSED) != bool(result.passed):
        return Status.ERROR
    return st


def css_of(status: Status) -> str:
    p = status.policy
    return "error" if p.harness_fault else ("fail" if p.junit else "pass")


def verdict(result: CheckResult | None) -> Verdict:
    """The css class, label (via ``.label``) and one-line explanation of a result."""
    st = status_of(result)
    return Verdict(st, css_of(st), _line(st, result))


def kind_is_harness_fault(kind: str) -> bool:
    """Whether an error of this kind is the harness's (harness, crashed), not the student's."""
    st = _KIND_STATUS.get(kind)
    return st is not None and st.harness_fault


def time_limit(errors: list[ErrorInfo]) -> str | None:
    """The time limit a time-out's message names ("60 s"), if it names one."""
    ordered = [e for e in errors if e.kind == "timeout"] + [e for e in errors if e.kind != "timeout"]
    for e in ordered:
        m = _LIMIT.search(str(e.message or ""))
        if m:
            return f"{m.group(1)} {m.group(2)}"
    return None


def timeout_line(errors: list[ErrorInfo]) -> str:
    limit = time_limit(errors)
    within = f"within the time limit of {limit}" if limit else "within the time limit"
    return (
        f"Your shaders did not finish {within} and were stopped. This usually means an endless "
        "or very heavy loop; if your shader has no such loop, tell your TA."
    )


def _line(st: Status, result: CheckResult | None) -> str:
    if st == Status.PASSED:
        return "All assessed checks pass."
    if st == Status.FAILED:
        kinds = {e.kind for e in result.errors} if result is not None else set()
        if "compile-error" in kinds:
            return "Your shaders did not compile (errors below)."
        if "link-error" in kinds:
            return "Your shaders compiled but did not link (errors below)."
        if "binding" in kinds:
            return "The harness could not find the inputs it feeds your shader."
        return "Some checks fail. Start with this one:"
    if st == Status.TIMEOUT:
        return timeout_line(result.errors if result is not None else [])
    if st == Status.CRASHED:
        return f"The grading process crashed: {HARNESS_PROBLEM}."
    return f"{HARNESS_PROBLEM}."
