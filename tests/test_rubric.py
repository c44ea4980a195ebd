"""The rubric and the diagnosis catalogue agree with each other, the suite and the planted
mistakes; a broken rubric stops `harness check` and `harness grade` with exit 2 before any
render, with a message naming the file, the check and the key."""

from __future__ import annotations

import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from helpers import ROOT, SHADERS

SCENES = ROOT / "reference_scenes"
RUBRIC = SCENES / "rubric.toml"
REF = [str(SHADERS / "reference" / "task3.vert"), str(SHADERS / "reference" / "task3.frag")]


@pytest.fixture(scope="module")
def rubric():
    from harness.judge.rubric import load_rubric
    from harness.scene.suite import load_suite

    return load_rubric(load_suite())


@pytest.fixture(scope="module")
def catalogue():
    from harness.judge.rubric_data import load_catalogue

    return load_catalogue()


def mutant_codes() -> dict[str, str]:
    return {
        p.name: tomllib.loads((p / "meta.toml").read_text())["code"]
        for p in sorted((SHADERS / "mutants").iterdir())
        if (p / "meta.toml").is_file()
    }


# ---------------------------------------------------------------------- consistency
def test_every_code_belongs_to_exactly_one_check_or_is_marked_unattached(rubric, catalogue):
    everything = rubric.for_handin()  # the shader checks and the host checks of [handin]
    for code in catalogue:
        owners = [c.id for c in everything.checks if code in c.codes]
        if catalogue[code].unattached:
            assert owners == [], f"{code} is marked unattached but checks {owners} list it"
        else:
            assert len(owners) == 1, f"diagnosis {code} belongs to checks {owners}, not exactly one"
    assert catalogue.unattached == {"unexplained"}
    listed = [code for c in everything.checks for code in c.codes]
    assert sorted(listed) == sorted(set(listed)) and set(listed) <= set(catalogue)


def test_every_code_has_a_mutant_and_every_mutant_is_catalogued(rubric, catalogue):
    from harness.judge.rubric_data import HANDIN_FAMILIES

    planted = set(mutant_codes().values())
    # the host checks' codes are planted in C++ hand-ins (tests/test_host_judge.py), not shaders
    host = {code for c in rubric.for_handin().checks if c.family in HANDIN_FAMILIES for code in c.codes}
    assert planted - set(catalogue) == set(), "mutants whose code has no catalogue entry"
    assert set(catalogue) - planted - host == set(), "catalogue codes with no mutant in shaders/mutants"
    assert not planted & host


def test_rubric_names_only_cases_of_the_suite(rubric, suite):
    names = {c.id for c in suite.cases} | {c.group for c in suite.cases}
    for check in rubric.checks:
        if check.cases != "all":
            assert set(check.cases) <= names, (check.id, set(check.cases) - names)
        assert set(check.metrics) <= set(suite.thresholds), check.id
    assert rubric.diagnosis_cases and set(rubric.diagnosis_cases) <= names


def test_families_cover_the_checks(rubric):
    from harness.judge.rubric_data import FAMILIES, LIGHTING_FAMILIES, SHADED_FAMILIES

    assert all(c.family in FAMILIES for c in rubric.checks)
    assert {c.family for c in rubric.checks} == set(FAMILIES), "a family no check belongs to"
    assert SHADED_FAMILIES <= set(FAMILIES) and LIGHTING_FAMILIES <= SHADED_FAMILIES
    assert [c.id for c in rubric.checks if c.gate] == [c.id for c in rubric.checks if c.family == "build"]
    assert rubric.total == sum(c.points for c in rubric.checks) == 20


def test_families_give_the_sets_the_grading_used_before_them(rubric):
    """The literal sets rubric.py, diagnosis.py and benchmarks/thresholds.py held before."""
    from harness.judge.rubric_data import LIGHTING_FAMILIES, SHADED_FAMILIES

    assert rubric.gate_codes == {"compile-error", "link-error", "binding", "core-profile", "too-slow"}
    assert rubric.ids(*SHADED_FAMILIES) == {"normals", "lambert", "point-light", "model-matrix", "radiometry"}
    assert rubric.ids(*LIGHTING_FAMILIES) == {"normals", "lambert", "point-light", "model-matrix"}
    assert rubric.ids("geometry") == {"transform"}
    assert rubric.codes("radiometry") == {"brightness-scale", "falloff"}


def test_geometry_codes_are_the_geometry_hypotheses(rubric, catalogue):
    from harness.judge.diagnosis import GEOMETRY_MODES

    # and the vertex stage's own: clip distances that clip (stages.clipped_words; no image hypothesis)
    assert rubric.codes("geometry") == set(GEOMETRY_MODES) | {"nothing-drawn", "clip-distance"}
    assert set(GEOMETRY_MODES) <= set(catalogue)


def test_gate_codes_are_the_error_kinds_that_stop_grading(rubric):
    # compile.py reports compile-error / link-error, the checker binding problems as "binding"
    text = (ROOT / "harness" / "program" / "compile.py").read_text()
    assert '"compile-error"' in text and '"link-error"' in text
    assert 'ErrorInfo("binding"' in (ROOT / "harness" / "judge" / "checker.py").read_text()
    # source_checks.py "core-profile" (compatibility built-ins), checker.py "too-slow" (the draw budget)
    assert '"core-profile"' in (ROOT / "harness" / "program" / "source_checks.py").read_text()
    assert 'ErrorInfo("too-slow"' in (ROOT / "harness" / "judge" / "checker.py").read_text()
    assert {"compile-error", "link-error", "binding", "core-profile", "too-slow"} == rubric.gate_codes


def test_rubric_is_read_once_per_version_of_the_file(tmp_path):
    from harness.judge.rubric import load_rubric
    from harness.scene.suite import load_suite

    suite = write_suite(tmp_path, RUBRIC.read_text())
    first = load_rubric(load_suite(suite))
    assert load_rubric(load_suite(suite)) is first
    (tmp_path / "rubric.toml").write_text(RUBRIC.read_text().replace('title = "Point light', 'title = "A point light'))
    again = load_rubric(load_suite(suite))
    assert again is not first and again.checks[4].title.startswith("A point light")


def test_a_bad_catalogue_names_its_file_and_entry(tmp_path):
    from harness.errors import UsageError
    from harness.judge.rubric_data import RubricError, load_catalogue

    bad = tmp_path / "diagnoses.toml"
    bad.write_text('[unexplained]\nmessage = "m"\nhint = "h"\n\n[normal-w]\nmessage = "m"\n')
    with pytest.raises(RubricError, match=r"diagnoses\.toml: \[normal-w\]: missing key 'hint'") as e:
        load_catalogue(bad)
    assert isinstance(e.value, UsageError)
    bad.write_text('[normal-w]\nmessage = "m"\nhint = "h"\n')
    with pytest.raises(RubricError, match=r"no \[unexplained\] entry"):
        load_catalogue(bad)


# ---------------------------------------------------------------------- broken rubrics
def write_suite(folder: Path, rubric_text: str | None, suite_extra: str = "") -> Path:
    """A copy of task3.toml in `folder`, with `rubric_text` as the rubric.toml beside it."""
    text = (SCENES / "task3.toml").read_text()
    if suite_extra:
        text = text.replace("[suite]\n", "[suite]\n" + suite_extra + "\n", 1)
    (folder / "task3.toml").write_text(text)
    if rubric_text is not None:
        (folder / "rubric.toml").write_text(rubric_text)
    return folder / "task3.toml"


def _edit(old: str, new: str, count: int = 1):
    def edit(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, count)

    return edit


# name -> (edit of the shipped rubric text, or None for no rubric file; what the message must say)
BROKEN = {
    "missing-key": (_edit("points = 4\n", ""), ["[[check]] #3 (id 'normals')", "missing key 'points'"]),
    "missing-id": (_edit('id = "normals"\n', ""), ["[[check]] #3", "missing key 'id'"]),
    "wrong-type": (
        _edit("points = 4\n", 'points = "four"\n'),
        ["(id 'normals')", "key 'points' must be a number", "'four'"],
    ),
    "wrong-type-list": (
        _edit('codes = ["brightness-scale", "falloff"]', 'codes = "brightness-scale"'),
        ["(id 'radiometry')", "key 'codes' must be an array"],
    ),
    "unknown-family": (
        _edit('family = "normals"', 'family = "lighting"'),
        ["(id 'normals')", "key 'family'", "'lighting'", "geometry"],
    ),
    "unknown-case": (_edit('"rotate-x"', '"rotate-q"'), ["(id 'normals')", "key 'cases'", "'rotate-q'"]),
    "unknown-diagnosis-case": (
        _edit(
            '"camera-behind", "close-up-wide",\n  "close-up-tetrahedron"',
            '"camera-behind", "close-up-wide",\n  "close-up-tetrahedra"',
        ),
        ["[rubric]", "key 'diagnosis_cases'", "'close-up-tetrahedra'"],
    ),
    "unknown-metric": (
        _edit(
            'metrics = ["shading_bad_fraction"]\ncodes = ["per-vertex"',
            'metrics = ["shading_bad_fractoin"]\ncodes = ["per-vertex"',
        ),
        ["(id 'lambert')", "key 'metrics'", "'shading_bad_fractoin'", "shading_bad_fraction"],
    ),
    "unknown-key": (
        _edit(
            'metrics = ["shading_bad_fraction"]\ncodes = ["per-vertex"',
            'metric = ["shading_bad_fraction"]\ncodes = ["per-vertex"',
        ),
        ["(id 'lambert')", "unknown key 'metric'"],
    ),
    "points-do-not-add-up": (
        _edit('points = 1\nfamily = "radiometry"', 'points = 2\nfamily = "radiometry"'),
        ["add up to 21", "key 'total'", "20"],
    ),
    "code-without-catalogue-entry": (
        _edit('codes = ["brightness-scale", "falloff"]', 'codes = ["brightness-scale", "falloff", "too-dark"]'),
        ["(id 'radiometry')", "key 'codes'", "'too-dark'", "diagnoses.toml"],
    ),
    "code-in-two-checks": (
        _edit('codes = ["brightness-scale", "falloff"]', 'codes = ["brightness-scale", "falloff", "gamma"]'),
        ["(id 'radiometry')", "key 'codes'", "'gamma'", "'lambert'"],
    ),
    "gate-outside-build": (
        _edit('family = "build"\ngate = true', 'family = "geometry"\ngate = true'),
        ["(id 'builds')", "key 'gate'"],
    ),
    "minor-unknown-id": (
        _edit('id = "unclamped"', 'id = "unclamped-light"'),
        ["[[minor]] #2", "key 'id'", "'unclamped-light'", "direction-normalized-per-vertex"],
    ),
    "minor-cost-over-one": (
        _edit('check = "point-light"\ncost = 0.0', 'check = "point-light"\ncost = 1.5'),
        ["[[minor]] #1", "key 'cost' must be a fraction", "1.5"],
    ),
    "minor-unknown-check": (
        _edit('check = "point-light"\ncost = 0.0', 'check = "point-lights"\ncost = 0.0'),
        ["[[minor]] #1", "key 'check'", "'point-lights'", "lambert"],
    ),
    "minor-missing-note": (
        _edit("[[minor]]\n", '[[minor]]\nid = "unclamped"\ncheck = "lambert"\ncost = 0.0\n\n[[minor]]\n'),
        ["[[minor]] #1", "missing key 'note'"],
    ),
    "invalid-toml": (lambda text: text + "\n[[check]\n", ["not valid TOML"]),
    "missing-file": (None, ["rubric.toml", "not found", "task3.toml"]),
}


def harness(*args):
    return subprocess.run(
        [sys.executable, "-m", "harness", *args], check=False, capture_output=True, text=True, cwd=ROOT, timeout=120
    )


@pytest.mark.parametrize("kind", BROKEN, ids=list(BROKEN))
def test_a_broken_rubric_exits_2_naming_file_check_and_key(tmp_path, capsys, kind):
    """In process (the command line's own main), to spare an interpreter start per kind; the
    next test runs the real command."""
    from harness.cli import main

    edit, wanted = BROKEN[kind]
    suite = write_suite(tmp_path, None if edit is None else edit(RUBRIC.read_text()))
    rc = main(["check", *REF, "--suite", str(suite)])
    out, message = capsys.readouterr()
    assert rc == 2, (rc, out, message)
    assert "Traceback" not in message and out == ""
    assert message.startswith("harness check: ") and str(tmp_path / "rubric.toml") in message, message
    for w in wanted:
        assert w in message, (w, message)


def test_a_rubric_the_suite_names_is_the_one_read(tmp_path):
    suite = write_suite(tmp_path, None, 'rubric = "marks.toml"')
    (tmp_path / "marks.toml").write_text(RUBRIC.read_text().replace("points = 6\n", 'points = "six"\n'))
    p = harness("check", *REF, "--suite", str(suite))
    assert p.returncode == 2 and "Traceback" not in p.stderr
    assert str(tmp_path / "marks.toml") in p.stderr and "(id 'transform')" in p.stderr
    suite = write_suite(tmp_path, None, "rubric = 3")
    p = harness("check", *REF, "--suite", str(suite))
    assert p.returncode == 2 and "[suite] key 'rubric'" in p.stderr and "Traceback" not in p.stderr


def _no_render(monkeypatch):
    """Fail the test if grading gets as far as building a checker or a batch."""
    import harness.batch.run
    import harness.judge.checker

    def boom(*a, **k):
        raise AssertionError("rendered before the rubric was checked")

    monkeypatch.setattr(harness.judge.checker.Checker, "__init__", boom)
    monkeypatch.setattr(harness.batch.run, "grade_batch", boom)


def test_check_and_grade_stop_before_rendering(tmp_path, monkeypatch, capsys):
    from harness.cli import main

    _no_render(monkeypatch)
    suite = write_suite(tmp_path, RUBRIC.read_text().replace('family = "shading"', 'family = "shade"', 1))
    assert main(["check", *REF, "--suite", str(suite)]) == 2
    err = capsys.readouterr().err
    assert "(id 'lambert')" in err and "key 'family'" in err
    subs = tmp_path / "subs"
    subs.mkdir()
    for ext in ("vert", "frag"):
        shutil.copy(SHADERS / "reference" / f"task3.{ext}", subs / f"alice.{ext}")
    assert main(["grade", str(subs), "--out", str(tmp_path / "out"), "--suite", str(suite)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("harness grade: ") and str(tmp_path / "rubric.toml") in err and "key 'family'" in err
    assert not (tmp_path / "out").exists()
