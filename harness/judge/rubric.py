"""Score a checked submission against the rubric data (``reference_scenes/rubric.toml``).

Checks are judged by their cases' metrics; a diagnosis that explains the images moves the
deduction to the check its mistake belongs to, so one mistake costs one check's points.
"""
from __future__ import annotations

import math
import tomllib
from functools import lru_cache
from pathlib import Path

from harness.result import CaseResult, CheckItem, CheckResult, Diagnosis
from harness.scene.suite import Suite

GATE_KINDS = ("compile-error", "link-error", "binding")
SHADING_CHECKS = {"normals", "lambert", "point-light", "model-matrix", "radiometry"}


@lru_cache(maxsize=8)
def _load(path: str) -> dict:
    return tomllib.loads(Path(path).read_text(encoding="utf-8"))


def rubric_path(suite: Suite) -> Path:
    name = suite.raw.get("suite", {}).get("rubric", "rubric.toml")
    return suite.path.parent / name


def load_rubric(suite: Suite) -> dict:
    doc = _load(str(rubric_path(suite)))
    total = sum(c["points"] for c in doc.get("check", []))
    declared = doc.get("rubric", {}).get("total", total)
    if not math.isclose(total, declared):
        raise ValueError(f"{rubric_path(suite)}: check points add up to {total}, not {declared}")
    return doc


def _case_ok(case: CaseResult, keys: list[str], limits: dict[str, float]) -> bool:
    """A case passes a check's metrics against some reference (analytic or pyrender)."""
    return any(all(m.get(k, math.inf) <= limits[k] for k in keys) for m in [case.metrics, *case.by_source.values()])


def cases_of(check: dict, result: CheckResult) -> list:
    wanted = check.get("cases", [])
    if wanted == "all":
        return result.cases
    return [c for c in result.cases if c.id in wanted or c.group in wanted]


def grade(result: CheckResult, suite: Suite, diagnosis: Diagnosis | None = None,
          explained: bool = False) -> None:
    doc = load_rubric(suite)
    result.not_assessed = list(doc.get("not_assessed", {}).get("items", []))
    checks = doc.get("check", [])
    gate_error = next((e for e in result.errors if e.kind in GATE_KINDS), None)
    items: list[CheckItem] = []
    limits = {k: t.value for k, t in suite.thresholds.items()}
    for spec in checks:
        item = CheckItem(spec["id"], spec["title"], True, float(spec["points"]), float(spec["points"]))
        if gate_error is not None:  # nothing else can be judged: every check scores 0
            item.passed = False
            if spec.get("gate"):
                item.diagnosis = diagnosis
        elif spec.get("requires") == "expected_scale":
            if result.expected_scale is None:
                # the shader's colours are its own constants: the TA judges this by reading it
                item.assessed = False
                result.not_assessed.append(f"{spec['title']}: your shader's colours are constants, "
                                           "so the harness cannot see c_d, E_L and the 1/pi")
            else:
                item.passed = not any(e.kind == "radiometry" for e in result.errors)
        elif "metrics" in spec:
            cases = cases_of(spec, result)
            item.cases = [c.id for c in cases]
            failing = [c.id for c in cases if not _case_ok(c, spec["metrics"], limits)]
            item.passed = not failing
            item.cases = failing or item.cases
        items.append(item)
    if gate_error is None and diagnosis is not None:
        _attribute(items, checks, diagnosis, explained)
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


def _attribute(items: list[CheckItem], specs: list[dict], diagnosis: Diagnosis, explained: bool) -> None:
    owner = next((s["id"] for s in specs if diagnosis.code in s.get("codes", [])), None)
    for item in items:
        if item.id == owner and explained:
            item.passed = False
        if item.passed:
            continue
        if explained and owner in SHADING_CHECKS and item.id in SHADING_CHECKS and item.id != owner:
            # only shading differs, and the diagnosed mistake accounts for it
            item.passed = True
            continue
        item.diagnosis = diagnosis
