"""Score a checked submission against the rubric data (``reference_scenes/rubric.toml``).

Checks are judged by their cases' metrics; a diagnosis that explains the images moves the
deduction to the check its mistake belongs to, so one mistake costs one check's points.
"""

from __future__ import annotations

import math

from harness.judge.rubric_data import SHADED_FAMILIES, Rubric, RubricCheck, RubricError, load_rubric, rubric_path
from harness.result import CaseResult, CheckItem, CheckResult, Diagnosis
from harness.scene.suite import Suite

__all__ = ["RubricError", "cases_of", "grade", "load_rubric", "rubric_path"]


def _case_ok(case: CaseResult, keys: list[str], limits: dict[str, float]) -> bool:
    """A case passes a check's metrics against some reference (analytic or pyrender)."""
    return any(all(m.get(k, math.inf) <= limits[k] for k in keys) for m in [case.metrics, *case.by_source.values()])


def cases_of(check: RubricCheck, result: CheckResult) -> list[CaseResult]:
    """The result's cases a check judges, in the result's order."""
    return [c for c in result.cases if check.selects(c.id, c.group)]


def grade(result: CheckResult, suite: Suite, diagnosis: Diagnosis | None = None, explained: bool = False) -> None:
    rubric = load_rubric(suite)
    result.not_assessed = list(rubric.not_assessed)
    gate_error = next((e for e in result.errors if e.kind in rubric.gate_codes), None)
    items: list[CheckItem] = []
    limits = {k: t.value for k, t in suite.thresholds.items()}
    for spec in rubric.checks:
        item = CheckItem(spec.id, spec.title, True, spec.points, spec.points)
        if gate_error is not None:  # nothing else can be judged: every check scores 0
            item.passed = False
            if spec.gate:
                item.diagnosis = diagnosis
        elif spec.requires == "expected_scale":
            if result.expected_scale is None:
                # the shader's colours are its own constants: the TA judges this by reading it
                item.assessed = False
                result.not_assessed.append(
                    f"{spec.title}: your shader's colours are constants, "
                    "so the harness cannot see c_d, E_L and the 1/pi"
                )
            else:
                item.passed = not any(e.kind == "radiometry" for e in result.errors)
        elif spec.metrics:
            cases = cases_of(spec, result)
            item.cases = [c.id for c in cases]
            failing = [c.id for c in cases if not _case_ok(c, list(spec.metrics), limits)]
            item.passed = not failing
            item.cases = failing or item.cases
        items.append(item)
    if gate_error is None and diagnosis is not None:
        _attribute(items, rubric, diagnosis, explained)
    for item in items:
        if not item.passed or not item.assessed:
            item.points = 0.0
    result.checks = items
    # checks the harness cannot judge are left to the TA: out of the automatic total
    result.max_score = float(sum(i.max_points for i in items if i.assessed))
    result.score = float(sum(i.points for i in items))
    result.passed = gate_error is None and all(i.passed for i in items if i.assessed)
    if result.status != "error":
        result.status = "passed" if result.passed else "failed"


def _attribute(items: list[CheckItem], rubric: Rubric, diagnosis: Diagnosis, explained: bool) -> None:
    owner_check = rubric.owner(diagnosis.code)
    owner = owner_check.id if owner_check is not None else None
    shaded = rubric.ids(*SHADED_FAMILIES)
    for item in items:
        if item.id == owner and explained:
            item.passed = False
        if item.passed:
            continue
        if explained and owner in shaded and item.id in shaded and item.id != owner:
            # only shading differs, and the diagnosed mistake accounts for it
            item.passed = True
            continue
        item.diagnosis = diagnosis
