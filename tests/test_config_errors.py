"""Configuration mistakes are the user's to fix, never a student's failure nor a traceback:
`check`, `render`, `reference` and `scenes` exit 2 naming the file, key or option and what to
write, before anything is graded; what shows only once a program is linked (a bindings file
that does not fit it, unnamed matrices calibration cannot tell apart) is the status "error"
with an error of kind "configuration", and `check` exits 2 with the message."""

from __future__ import annotations

import json
import shutil

import pytest
from helpers import SHADERS, pair

from harness.cli import main
from harness.errors import CONFIGURATION, UsageError, check_output_path
from harness.scene.suite import DEFAULT_SUITE

pytestmark = pytest.mark.slow

REF = [str(SHADERS / "reference" / "task3.vert"), str(SHADERS / "reference" / "task3.frag")]
ABC = SHADERS / "variants" / "unnamed-matrices-abc"


@pytest.fixture(autouse=True)
def _cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "refcache"))


def _suite(tmp_path, old: str, new: str):
    text = DEFAULT_SUITE.read_text(encoding="utf-8")
    assert old in text, old
    path = tmp_path / "task3.toml"
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    shutil.copy(DEFAULT_SUITE.parent / "rubric.toml", tmp_path / "rubric.toml")
    return path


def _bindings(tmp_path, text: str | bytes):
    p = tmp_path / "b.toml"
    p.write_bytes(text if isinstance(text, bytes) else text.encode())
    return p


def _broken_abc(tmp_path):
    """Unnamed matrices and no perspective divide: no assignment of M, V, P renders the cases."""
    vert = tmp_path / "task3.vert"
    text = (ABC / "task3.vert").read_text()
    old = "gl_Position = matA * matC * world;"
    assert old in text
    vert.write_text(text.replace(old, "gl_Position = vec4((matA * matC * world).xyz, 1.0);"))
    return str(vert), str(ABC / "task3.frag")


def _paths(folder):
    return str(next(folder.glob("*.vert"))), str(next(folder.glob("*.frag")))


def _not_graded(out: str) -> None:
    assert "Verdict" not in out and "Traceback" not in out


# ---------------------------------------------------------------------- the suite
@pytest.mark.parametrize(
    "old, new, fragments",
    [
        ("viewport = [320, 240]", "viewport = [320.5, 240]", ["'landscape-320x240'", "'viewport'", "320.5"]),
        ("fov = 30.0", "fov = 179.9", ["'narrow-fov'", "draws nothing"]),
        ("{ scale = 0.5 }", "{ scale = 0 }", ["'uniform-scale-small'", "'scale'"]),
    ],
)
def test_check_refuses_a_bad_suite_before_grading(tmp_path, capsys, old, new, fragments):
    suite = _suite(tmp_path, old, new)
    gs = tmp_path / "results.json"
    assert main(["check", *REF, "--suite", str(suite), "--gradescope", str(gs)]) == 2
    out, err = capsys.readouterr()
    _not_graded(out + err)
    assert f"harness check: {suite}: [[case]] #" in err
    for f in fragments:
        assert f in err, err
    assert "not your fault" in json.loads(gs.read_text())["output"]


@pytest.mark.parametrize("command", ["scenes", "render", "reference"])
def test_the_other_commands_check_the_suite_the_same_way(tmp_path, capsys, command):
    suite = _suite(tmp_path, "{ translate = [1.0, 2.0, 3.0] }", "{ translate = [1.0] }")
    argv = {
        "scenes": ["scenes"],
        "render": ["render", *REF, "--case", "cube-basic", "-o", str(tmp_path / "x.png")],
        "reference": ["reference", "--case", "cube-basic", "-o", str(tmp_path / "x.png")],
    }[command]
    assert main([*argv, "--suite", str(suite)]) == 2
    err = capsys.readouterr().err
    assert f"harness {command}: {suite}: [[case]] #9 (id 'seed-example'): instance #1: transform step #1" in err
    assert "translate = [1.0, 0.0, 0.0]" in err and not (tmp_path / "x.png").exists()
    assert main([command if command == "scenes" else argv[0], *argv[1:], "--suite", str(tmp_path)]) == 2
    assert "is a folder, not a scene suite file" in capsys.readouterr().err


# ---------------------------------------------------------------------- bindings files
@pytest.mark.parametrize(
    "content, fragment",
    [
        (b'[bindings]\nmodel = "\xff\xfe"\n', "not UTF-8 text"),
        (b"[bindings]\nlightPosition = 'light_position:mars'\n", "'mars' is not an interpretation"),
    ],
)
def test_a_bindings_file_that_cannot_be_used_is_exit_2_before_grading(tmp_path, capsys, content, fragment):
    b = _bindings(tmp_path, content)
    assert main(["check", *REF, "--bindings", str(b)]) == 2
    out, err = capsys.readouterr()
    _not_graded(out + err)
    assert f"harness check: {b}: " in err and fragment in err


def test_a_bindings_file_that_is_a_folder(tmp_path, capsys):
    assert main(["check", *REF, "--bindings", str(tmp_path)]) == 2
    assert "is a folder, not a bindings file" in capsys.readouterr().err


def test_a_bindings_file_naming_what_the_program_lacks_is_the_tas_mistake(tmp_path, capsys):
    b = _bindings(tmp_path, '[bindings]\nnoSuchUniform = "model"\n')
    gs = tmp_path / "results.json"
    assert main(["check", *REF, "--bindings", str(b), "--json", "--gradescope", str(gs)]) == 2
    out, err = capsys.readouterr()
    assert f"harness check: {b}: the bindings file names 'noSuchUniform', which the program does not have" in err
    assert "its inputs are position (vec3 attribute)" in err
    doc = json.loads(out)
    assert doc["status"] == "error" and not doc["passed"]  # not FAIL 0/20: not the student's
    assert [e["kind"] for e in doc["errors"]] == [CONFIGURATION]
    assert "not your fault" in json.loads(gs.read_text())["output"]


def test_a_bindings_role_of_the_wrong_shape_is_exit_2(tmp_path, capsys):
    b = _bindings(tmp_path, '[bindings]\nmodel = "light_position"\n')
    assert main(["check", *REF, "--bindings", str(b), "--json"]) == 2
    err = capsys.readouterr().err
    assert "maps 'model' (mat4 uniform) to 'light_position'" in err and "is not a matrix" in err


def test_checker_reports_bindings_that_do_not_fit_as_a_configuration_error(checker):
    result = checker.check(*pair(SHADERS / "reference"), {"noSuchUniform": "model"})
    assert result.status == "error" and not result.passed and result.score == 0 and not result.checks
    assert result.errors[0].kind == CONFIGURATION and "noSuchUniform" in result.errors[0].message
    # one bindings file for a class: a name this student's program lacks is skipped and said
    classwide = checker.check(*pair(SHADERS / "reference"), {"noSuchUniform": "model"}, class_bindings=True)
    assert classwide.passed and "noSuchUniform" in classwide.interpretation["bindings"]


# ---------------------------------------------------------------------- unnamed matrices
def test_unnamed_matrices_are_calibrated_to_full_marks(checked):
    result = checked(ABC)
    assert result.passed and result.score == result.max_score == 20
    assert {k: v for k, v in result.interpretation.items() if k.startswith("mat")} == {
        "matA": "projection",
        "matB": "model",
        "matC": "view",
    }
    assert {b.name: b.role for b in result.bindings if b.name.startswith("mat")} == {
        "matA": "projection",
        "matB": "model",
        "matC": "view",
    }


def test_unnamed_matrices_calibration_cannot_decide_need_a_bindings_file(tmp_path, checker, capsys):
    from harness.submission.source import ShaderSource

    vert, frag = _broken_abc(tmp_path)
    result = checker.check(ShaderSource.from_file(vert), ShaderSource.from_file(frag))
    assert result.status == "error" and not result.passed and not result.checks  # not 0/20
    (e,) = result.errors
    assert e.kind == CONFIGURATION and "cannot tell which matrix is which: matA, matB, matC" in e.message
    assert "needs a bindings file" in e.message and 'matA = "model"' in e.message
    assert main(["check", vert, frag, "--json"]) == 2  # --json: print_result binds sys.stdout at import
    out, err = capsys.readouterr()
    assert "needs a bindings file" in err and json.loads(out)["status"] == "error"
    # with the TA's bindings file it is graded: the missing divide is the student's failure
    b = _bindings(tmp_path, '[bindings]\nmatA = "projection"\nmatB = "model"\nmatC = "view"\n')
    assert main(["check", vert, frag, "--bindings", str(b), "--json"]) == 1
    assert json.loads(capsys.readouterr().out)["status"] == "failed"


def test_render_calibrates_unnamed_matrices_and_says_when_it_cannot(tmp_path, capsys):
    out = tmp_path / "abc.png"
    assert main(["render", *_paths(ABC), "--case", "cube-basic", "-o", str(out)]) == 0 and out.is_file()
    vert, frag = _broken_abc(tmp_path)
    assert main(["render", vert, frag, "--case", "cube-basic", "-o", str(tmp_path / "x.png")]) == 2
    assert "needs a bindings file" in capsys.readouterr().err
    b = _bindings(tmp_path, '[bindings]\nnoSuchUniform = "model"\n')
    assert main(["render", *REF, "--case", "cube-basic", "-o", str(tmp_path / "y.png"), "--bindings", str(b)]) == 2
    assert f"harness render: {b}: the bindings file names 'noSuchUniform'" in capsys.readouterr().err


# ---------------------------------------------------------------------- output paths
def _a_file(tmp_path):
    f = tmp_path / "a-file"
    f.write_text("x")
    return f


@pytest.mark.parametrize(
    "option, target",
    [
        ("--junit", lambda d: d),
        ("--gradescope", lambda d: d),
        ("--junit", lambda d: _a_file(d) / "junit.xml"),
        ("--gradescope", lambda d: _a_file(d) / "results.json"),
        ("--report", lambda d: _a_file(d) / "rep"),
        ("--report", lambda d: d / ("r" * 300)),
        ("--junit", lambda d: d / ("j" * 250 + ".xml")),
        ("--report", lambda d: d.joinpath(*["d" * 200] * 25)),
    ],
    ids=[
        "junit-dir",
        "gradescope-dir",
        "junit-under-file",
        "gs-under-file",
        "report-under-file",
        "report-300",
        "junit-name",
        "report-path-max",
    ],
)
def test_an_output_that_cannot_be_written_is_exit_2_before_grading(tmp_path, capsys, option, target):
    path = target(tmp_path)
    before = sorted(tmp_path.iterdir())
    assert main(["check", *REF, option, str(path)]) == 2
    out, err = capsys.readouterr()
    _not_graded(out + err)
    assert f"harness check: {option} {str(path)[:60]}" in err, err
    assert sorted(tmp_path.iterdir()) == before  # nothing written


def test_an_unwritable_folder_is_refused_naming_the_option(tmp_path, monkeypatch):
    import harness.errors

    monkeypatch.setattr(harness.errors.os, "access", lambda p, mode: False)  # as a non-root user sees chmod 555
    with pytest.raises(UsageError, match=r"^--junit .*junit\.xml: cannot write in .*permission denied"):
        check_output_path(tmp_path / "junit.xml", "--junit")
    with pytest.raises(UsageError, match=r"^--report .*rep: cannot write in"):
        check_output_path(tmp_path / "sub" / "rep", "--report", folder=True)


def test_a_passing_students_results_json_never_says_the_autograder_failed(tmp_path, capsys, monkeypatch):
    """The JUnit file failing after grading (the disk, a race) is the user's exit 2; the results.json
    written before it keeps the student's full marks."""
    import harness.report.junit

    def refuse(*args, **kwargs):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(harness.report.junit, "write_junit", refuse)
    gs = tmp_path / "results.json"
    assert main(["check", *REF, "--junit", str(tmp_path / "j.xml"), "--gradescope", str(gs), "--json"]) == 2
    assert "harness check: --junit " in capsys.readouterr().err
    doc = json.loads(gs.read_text())
    assert doc["score"] == 20 and "autograder failed" not in json.dumps(doc).lower()


@pytest.mark.parametrize("command", ["render", "reference"])
def test_render_and_reference_check_their_output_first(tmp_path, capsys, command):
    head = ["render", *REF] if command == "render" else ["reference"]
    assert main([*head, "--case", "cube-basic", "-o", str(_a_file(tmp_path) / "x.png")]) == 2
    assert "harness " + command + ": -o " in capsys.readouterr().err
    (tmp_path / "d.png").mkdir()
    assert main([*head, "--case", "cube-basic", "-o", str(tmp_path / "d.png")]) == 2
    assert "is a folder; give a file name" in capsys.readouterr().err
