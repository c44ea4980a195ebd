"""A check's status and its policy, in one place for every output.

The terminal, the JSON, the HTML report and class index, JUnit, Gradescope, results.csv and the
batch store all ask this module what a status means, so they cannot disagree:

* whose fault it is: a harness error or a crashed grader is never the student's failure nor a
  pass; a time-out is the student's (a shader that runs or compiles past the limit, as an
  endless loop does), said with the limit so a student on a loaded machine knows to ask;
* whether ``grade --resume`` grades it again: harness problems and time-outs are regraded
  (the cause may have gone: a fixed harness, a less loaded machine), passes and failures kept;
* the exit code of ``harness check`` and the JUnit element it becomes.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Status(StrEnum):
    PASSED = "passed"
    FAILED = "failed"
    ERROR = "error"  # the harness failed (references, an internal error): not the student
    TIMEOUT = "timeout"  # stopped at the time limit by batch isolation
    CRASHED = "crashed"  # the grading process died (a compiler crash, the memory limit)

    @property
    def policy(self) -> Policy:
        return POLICIES[self]

    @property
    def harness_fault(self) -> bool:
        return self.policy.harness_fault

    @classmethod
    def of(cls, value: object) -> Status:
        """A stored or received status; anything unknown is a harness problem, never a pass."""
        try:
            return cls(str(value))
        except ValueError:
            return cls.ERROR


@dataclass(frozen=True)
class Policy:
    harness_fault: bool  # not the student's doing: no points lost, "not your fault, tell your TA"
    regrade_on_resume: bool
    exit_code: int  # of `harness check`: 0 pass, 1 the student's failure, 3 a harness problem
    junit: str  # "" (a pass), "failure" (the student's) or "error" (the harness's)
    label: str  # short, upper case, for badges and the terminal's verdict line


POLICIES: dict[Status, Policy] = {
    Status.PASSED: Policy(False, False, 0, "", "PASSED"),
    Status.FAILED: Policy(False, False, 1, "failure", "FAILED"),
    Status.TIMEOUT: Policy(False, True, 1, "failure", "TIMED OUT"),
    Status.ERROR: Policy(True, True, 3, "error", "HARNESS ERROR"),
    Status.CRASHED: Policy(True, True, 3, "error", "GRADER CRASHED"),
}

HARNESS_PROBLEM = "harness error — not your fault, tell your TA"
