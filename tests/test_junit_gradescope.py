"""JUnit XML (parsed strictly) and Gradescope results.json, from realistic results."""
from __future__ import annotations

import json
import xml.etree.ElementTree as ET

import pytest

from conftest_reports import (XSS, compile_error_result, crashed_result, failed_result,
                              harness_error_result, passing_result, timeout_result, xss_result)
from harness.report.gradescope import write_results_json
from harness.report.junit import write_junit
from harness.result import CaseResult, CheckResult, ErrorInfo

OUTCOMES = ("failure", "error", "skipped")


def _all_results():
    r_cases_only = CheckResult(passed=False, status="failed", max_score=20,
                               cases=[CaseResult("sphere-front", "head-on sphere", True, {"rmse": 0.01}),
                                      CaseResult("cube-front", "cube", False, {"rmse": 0.3},
                                                 failures=["rmse 0.3 > 0.02"])])
    return [("alice", passing_result()), ("bob", compile_error_result()), ("carol", failed_result()),
            ("dave", harness_error_result()), ("erin", timeout_result()), ("frank", crashed_result()),
            ("gina", r_cases_only), (XSS, xss_result())]


def _outcome(tc: ET.Element) -> str:
    kids = [k.tag for k in tc if k.tag in OUTCOMES]
    assert len(kids) <= 1
    return kids[0] if kids else "passed"


def test_junit_structure_and_counts(tmp_path):
    results = _all_results()
    path = write_junit(results, tmp_path / "out" / "junit.xml")
    root = ET.parse(path).getroot()  # strict: raises on malformed XML
    assert root.tag == "testsuites"
    suites = root.findall("testsuite")
    assert [s.get("name") for s in suites] == [n for n, _ in results]
    totals = dict.fromkeys(("tests", "failures", "errors", "skipped"), 0)
    for s, (student, r) in zip(suites, results):
        cases = s.findall("testcase")
        assert cases, student
        outcomes = [_outcome(tc) for tc in cases]
        assert int(s.get("tests")) == len(cases)
        assert int(s.get("failures")) == outcomes.count("failure")
        assert int(s.get("errors")) == outcomes.count("error")
        assert int(s.get("skipped")) == outcomes.count("skipped")
        float(s.get("time"))
        for tc in cases:
            assert tc.get("classname") == student and tc.get("name")
            float(tc.get("time"))
        for k in totals:
            totals[k] += int(s.get(k))
        if r.checks:
            assert len(cases) >= len(r.checks)
    for k, v in totals.items():
        assert int(root.get(k)) == v
    by = {s.get("name"): s for s in suites}

    alice = [_outcome(tc) for tc in by["alice"].findall("testcase")]
    assert alice == ["passed"] * 4 + ["skipped"]  # the animation check is graded by hand

    carol = {tc.get("name"): tc for tc in by["carol"].findall("testcase")}
    normals = carol["normals: Normals transformed correctly"]
    assert _outcome(normals) == "failure"
    out = normals.find("system-out").text
    assert "normals stay in object space" in out and "hint: Transform the normal" in out
    assert normals.find("failure").get("type") == "normals-object-space"

    bob = by["bob"].findall("testcase")
    assert [(tc.get("name"), _outcome(tc)) for tc in bob] == [("compile", "failure")]
    assert "shader.frag:9" in bob[0].find("failure").text

    for student in ("dave", "erin", "frank"):  # harness problems are errors, never failures
        cases = by[student].findall("testcase")
        assert [_outcome(tc) for tc in cases] == ["error"]
        assert "not the submission's fault" in cases[0].find("error").get("message")

    gina = by["gina"].findall("testcase")
    assert [(tc.get("name"), _outcome(tc)) for tc in gina] == [("sphere-front", "passed"),
                                                              ("cube-front", "failure")]
    # the injected strings survive as text, ANSI and NUL from the compiler log are gone
    raw = path.read_text(encoding="utf-8")
    assert "\x1b" not in raw and "\x00" not in raw
    assert XSS in [s.get("name") for s in suites]
    assert [p.name for p in path.parent.iterdir()] == ["junit.xml"]


def test_junit_error_status_with_partial_checks(tmp_path):
    r = failed_result()
    r.status = "error"
    r.errors = [ErrorInfo("harness", "pyrender: OffscreenRenderer failed")]
    root = ET.parse(write_junit([("hal", r)], tmp_path / "j.xml")).getroot()
    outcomes = [_outcome(tc) for tc in root.iter("testcase")]
    assert "failure" not in outcomes and "error" in outcomes
    assert int(root.get("failures")) == 0 and int(root.get("errors")) == outcomes.count("error")


def test_junit_empty(tmp_path):
    root = ET.parse(write_junit([], tmp_path / "j.xml")).getroot()
    assert root.tag == "testsuites" and root.get("tests") == "0" and len(root) == 0


# ------------------------------------------------------------------------------ Gradescope

TOP = {"score", "execution_time", "output", "visibility", "stdout_visibility", "tests"}
TEST = {"name", "score", "max_score", "status", "output", "tags", "visibility"}


def _load(path):
    doc = json.loads(path.read_text(encoding="utf-8"),
                     parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}"))
    assert TOP <= set(doc)
    assert isinstance(doc["tests"], list) and doc["tests"]
    for t in doc["tests"]:
        assert TEST <= set(t), t
        assert t["status"] in ("passed", "failed")
        assert isinstance(t["tags"], list) and isinstance(t["output"], str)
        assert 0 <= t["score"] <= max(t["max_score"], 0) + 1e-9
    assert doc["score"] == pytest.approx(sum(t["score"] for t in doc["tests"]))
    assert doc["visibility"] in ("visible", "hidden", "after_due_date", "after_published")
    return doc


def test_gradescope_failed_result(tmp_path):
    r = failed_result()
    doc = _load(write_results_json(r, tmp_path / "results.json"))
    assert doc["score"] == pytest.approx(r.score) == 14
    assert doc["execution_time"] == pytest.approx(2.61)
    names = [t["name"] for t in doc["tests"]]
    assert "Model matrix animates the object" not in names  # not assessed: listed in output
    assert "Not assessed automatically" in doc["output"] and "animation" in doc["output"]
    normals = next(t for t in doc["tests"] if t["tags"] == ["normals"])
    assert normals["status"] == "failed" and normals["score"] == 0 and normals["max_score"] == 6
    assert "Hint: Transform the normal" in normals["output"]
    assert sum(t["max_score"] for t in doc["tests"]) == 20


def test_gradescope_passing_and_compile_error(tmp_path):
    doc = _load(write_results_json(passing_result(), tmp_path / "a.json"))
    assert doc["score"] == 20 and all(t["status"] == "passed" for t in doc["tests"])
    doc = _load(write_results_json(compile_error_result(), tmp_path / "b.json"))
    assert doc["score"] == 0
    assert doc["tests"][0]["status"] == "failed" and doc["tests"][0]["max_score"] == 20
    assert "syntax error" in doc["tests"][0]["output"]


@pytest.mark.parametrize("make", [None, harness_error_result, timeout_result, crashed_result])
def test_gradescope_written_when_grading_fails(tmp_path, make):
    r = make() if make else None
    path = write_results_json(r, tmp_path / "results.json", error="worker died: MemoryError" if not make else None)
    doc = _load(path)
    assert doc["score"] == 0
    assert "harness error — not your fault, tell your TA" in doc["output"]
    assert all(t["max_score"] == 0 for t in doc["tests"])  # nothing the student can lose
    if make is None:
        assert "MemoryError" in doc["output"]
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_gradescope_survives_a_malformed_result(tmp_path):
    r = failed_result()
    r.checks[0].points = "lots"  # nonsense from a harness bug must still give a file
    r.timings = {"total": float("nan")}
    doc = _load(write_results_json(r, tmp_path / "results.json"))
    assert doc["execution_time"] == 0
