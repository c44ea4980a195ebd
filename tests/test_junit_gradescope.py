"""JUnit XML (parsed strictly) and Gradescope results.json, from real results; and the one
status policy (harness.status) as every output applies it."""

from __future__ import annotations

import io
import json
import re
import xml.etree.ElementTree as ET

import pytest
import report_fixtures as rf
from report_fixtures import XSS

from harness.report.gradescope import write_results_json
from harness.report.html import write_submission_report
from harness.report.junit import write_junit
from harness.report.text import print_result
from harness.report.verdict import verdict
from harness.result import ErrorInfo
from harness.status import HARNESS_PROBLEM, Status

OUTCOMES = ("failure", "error", "skipped")


@pytest.fixture(scope="module")
def real(checker):
    return rf.RealResults(checker)


def _cases_only(real):
    """A real failing result without its rubric: JUnit then has one testcase per case."""
    r = real.failing()
    r.checks = []
    return r


def _all_results(real):
    return [
        ("alice", real.unassessed()),
        ("bob", real.compile_error()),
        ("carol", real.failing()),
        ("dave", rf.harness_error_result()),
        ("erin", rf.timeout_result(6)),
        ("frank", rf.crashed_result()),
        ("gina", _cases_only(real)),
        (XSS, rf.xss_result(real.failing())),
    ]


def _outcome(tc: ET.Element) -> str:
    kids = [k.tag for k in tc if k.tag in OUTCOMES]
    assert len(kids) <= 1
    return kids[0] if kids else "passed"


def test_junit_structure_and_counts(tmp_path, real):
    results = _all_results(real)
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
    res = dict(results)

    alice = [_outcome(tc) for tc in by["alice"].findall("testcase")]
    assert alice == ["passed"] * 6 + ["skipped"]  # radiometry: constant colours, graded by hand

    carol = {tc.get("name"): tc for tc in by["carol"].findall("testcase")}
    normals = next(c for c in res["carol"].checks if c.id == "normals")
    tc = carol[f"normals: {normals.title}"]
    assert _outcome(tc) == "failure"
    out = tc.find("system-out").text
    assert normals.diagnosis.message in out and f"hint: {normals.diagnosis.hint}" in out
    assert tc.find("failure").get("type") == "normal-matrix"
    assert [_outcome(t) for t in carol.values()].count("failure") == 1

    bob = by["bob"].findall("testcase")  # did not compile: every check fails, the compiler says where
    assert {_outcome(tc) for tc in bob} == {"failure"} and len(bob) == len(res["bob"].checks)
    assert "task3.frag:20" in bob[0].find("failure").text

    for student in ("dave", "frank"):  # harness problems are errors, never failures
        cases = by[student].findall("testcase")
        assert [_outcome(tc) for tc in cases] == ["error"]
        assert "not the submission's fault" in cases[0].find("error").get("message")

    erin = by["erin"].findall("testcase")  # a time-out is the student's failure, with its limit
    assert [(tc.get("name"), _outcome(tc)) for tc in erin] == [("timeout", "failure")]
    assert "6 s" in erin[0].find("failure").get("message")

    gina = by["gina"].findall("testcase")
    assert [(tc.get("name"), _outcome(tc)) for tc in gina] == [
        (c.id, "passed" if c.passed else "failure") for c in res["gina"].cases
    ]
    # the injected strings survive as text, ANSI and NUL from the compiler log are gone
    raw = path.read_text(encoding="utf-8")
    assert "\x1b" not in raw and "\x00" not in raw
    assert XSS in [s.get("name") for s in suites]
    assert [p.name for p in path.parent.iterdir()] == ["junit.xml"]


def test_junit_error_status_with_partial_checks(tmp_path, real):
    r = real.failing()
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
    doc = json.loads(
        path.read_text(encoding="utf-8"), parse_constant=lambda c: pytest.fail(f"non-standard JSON constant {c}")
    )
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


def test_gradescope_failed_result(tmp_path, real):
    r = real.failing()
    doc = _load(write_results_json(r, tmp_path / "results.json"))
    assert doc["score"] == pytest.approx(r.score) == 16
    assert doc["execution_time"] == pytest.approx(r.timings["total"], abs=1e-4)
    assert "Not assessed automatically" in doc["output"] and r.not_assessed[0] in doc["output"]
    normals = next(t for t in doc["tests"] if t["tags"] == ["normals"])
    assert normals["status"] == "failed" and normals["score"] == 0 and normals["max_score"] == 4
    assert f"Hint: {r.main_diagnosis.hint}" in normals["output"]
    assert sum(t["max_score"] for t in doc["tests"]) == 20


def test_gradescope_leaves_out_a_check_graded_by_hand(tmp_path, real):
    r = real.unassessed()
    doc = _load(write_results_json(r, tmp_path / "results.json"))
    hand = next(c for c in r.checks if not c.assessed)
    assert hand.title not in [t["name"] for t in doc["tests"]]  # listed in the output instead
    assert "Not assessed automatically" in doc["output"] and hand.title in doc["output"]
    assert doc["score"] == sum(t["max_score"] for t in doc["tests"]) == r.max_score


def test_gradescope_passing_and_compile_error(tmp_path, real):
    doc = _load(write_results_json(real.passing(), tmp_path / "a.json"))
    assert doc["score"] == 20 and all(t["status"] == "passed" for t in doc["tests"])
    doc = _load(write_results_json(real.compile_error(), tmp_path / "b.json"))
    assert doc["score"] == 0 and all(t["status"] == "failed" for t in doc["tests"])
    assert sum(t["max_score"] for t in doc["tests"]) == 20
    assert "syntax error" in doc["output"] and "A shader does not compile." in doc["output"]


@pytest.mark.parametrize("make", [None, rf.harness_error_result, rf.crashed_result])
def test_gradescope_written_when_grading_fails(tmp_path, make):
    r = make() if make else None
    path = write_results_json(r, tmp_path / "results.json", error="worker died: MemoryError" if not make else None)
    doc = _load(path)
    assert doc["score"] == 0
    assert HARNESS_PROBLEM in doc["output"]
    assert all(t["max_score"] == 0 for t in doc["tests"])  # nothing the student can lose
    if make is None:
        assert "MemoryError" in doc["output"]
    assert [p.name for p in tmp_path.iterdir()] == ["results.json"]


def test_gradescope_timeout_scores_nothing_and_names_the_limit(tmp_path, real):
    doc = _load(write_results_json(rf.timeout_result(6), tmp_path / "a.json"))
    assert doc["score"] == 0 and [t["status"] for t in doc["tests"]] == ["failed"]
    for text in (doc["output"], doc["tests"][0]["output"]):
        assert "within the time limit of 6 s" in text and "endless or very heavy loop" in text
        assert "tell your TA" in text and "not your fault" not in text
    r = real.failing()  # a time-out after the rubric was known: every check scores 0 of its points
    r.status = "timeout"
    r.errors = [ErrorInfo("timeout", "grading did not finish within 60 s and was stopped")]
    doc = _load(write_results_json(r, tmp_path / "b.json"))
    assert doc["score"] == 0 and {t["status"] for t in doc["tests"]} == {"failed"}
    assert sum(t["max_score"] for t in doc["tests"]) == r.max_score == 20
    assert "within the time limit of 60 s" in doc["output"]


def test_gradescope_survives_a_malformed_result(tmp_path, real):
    r = real.failing()
    r.checks[0].points = "lots"  # nonsense from a harness bug must still give a file
    r.timings = {"total": float("nan")}
    doc = _load(write_results_json(r, tmp_path / "results.json"))
    assert doc["execution_time"] == 0


# ------------------------------------------------------------------------------ one policy


def _per_status(real):
    """A result of each status: real where a check gives it, as harness.batch writes it otherwise."""
    return {
        Status.PASSED: real.passing(),
        Status.FAILED: real.failing(),
        Status.TIMEOUT: rf.timeout_result(6),
        Status.ERROR: rf.harness_error_result(),
        Status.CRASHED: rf.crashed_result(),
    }


@pytest.mark.parametrize("status", list(Status))
def test_every_output_applies_the_status_policy(tmp_path, real, status):
    r = _per_status(real)[status]
    assert Status.of(r.status) == status
    policy = status.policy
    v = verdict(r)
    assert v.policy == policy and v.label == policy.label

    # the terminal: the policy's label, whose fault it is, and no score for a harness problem
    buf = io.StringIO()
    print_result(r, [], None, None, out=buf)
    text = buf.getvalue()
    assert f"\nVerdict: {policy.label} (" in text
    assert (HARNESS_PROBLEM in text) == policy.harness_fault
    if policy.harness_fault:
        assert "score" not in text.split("Verdict:")[1]

    # the HTML report: the same label, in the colour of whose fault it is
    raw = write_submission_report(r, tmp_path / "report").read_text(encoding="utf-8")
    css, label, score = re.search(
        r'<div class="verdict (\w+)" role="status"><div class="label">(.*?)</div>'
        r'<div class="score">(.*?)</div>',
        raw,
    ).groups()
    assert label == policy.label
    assert css == ("error" if policy.harness_fault else "fail" if policy.junit else "pass")
    assert (score == "score not available") == policy.harness_fault
    assert (HARNESS_PROBLEM in raw) == policy.harness_fault

    # JUnit: the policy's element for whatever is not passed, and only that one
    root = ET.parse(write_junit([("s", r)], tmp_path / "j.xml")).getroot()
    elements = {_outcome(tc) for tc in root.iter("testcase")} - {"passed", "skipped"}
    assert elements == ({policy.junit} if policy.junit else set())

    # Gradescope: a harness problem costs nothing; a time-out or failure scores what it earned
    doc = _load(write_results_json(r, tmp_path / "results.json"))
    if policy.harness_fault:
        assert doc["score"] == 0 and all(t["max_score"] == 0 for t in doc["tests"])
        assert HARNESS_PROBLEM in doc["output"]
    else:
        assert doc["score"] == (0 if status == Status.TIMEOUT else r.score)
        assert HARNESS_PROBLEM not in doc["output"]
    assert all(t["status"] == "passed" for t in doc["tests"]) == (status == Status.PASSED)

    # and `harness check` exits with the policy's code
    assert v.policy.exit_code == policy.exit_code


def test_gradescope_shows_a_checks_notes(tmp_path, real):
    """A minor deviation's note (and its cost) reaches the student on Gradescope too."""
    r = real.of(rf.SHADERS / "compound" / "ok-directions-normalized-per-vertex")
    doc = _load(write_results_json(r, tmp_path / "results.json"))
    light = next(t for t in doc["tests"] if t["tags"] == ["point-light"])
    assert light["status"] == "passed" and light["score"] == light["max_score"] == 3
    assert "Note: Your vertex shader normalizes the direction to the light" in light["output"]
    assert "no points deducted" in light["output"]
