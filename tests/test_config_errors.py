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


# ---------------------------------------------------------------- issue 24: option files and limits
@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "huge", "deep-key", "nested", "control-key"])
def test_a_hostile_bindings_file_is_exit_2_naming_it(tmp_path, capsys, kind):
    """A FIFO hung, /dev/zero read without bound, a 5,000-deep dotted key was a RecursionError."""
    p = tmp_path / "b.toml"
    if kind == "fifo":
        import os

        os.mkfifo(p)
    elif kind == "dev-zero":
        p = "/dev/zero"
    elif kind == "huge":
        p.write_bytes(b"[bindings]\n" + b"# padding\n" * 20_000)
    elif kind == "deep-key":
        p.write_bytes(b"[bindings]\n" + b".".join([b"a"] * 5000) + b" = 'model'\n")
    elif kind == "nested":
        p.write_bytes(b"[bindings]\nx = " + b"[" * 5000 + b"]" * 5000 + b"\n")
    else:
        p.write_bytes(b'[bindings]\n"uModel\\u001b[2J" = "model"\n')
    assert main(["check", *REF, "--bindings", str(p), "--json"]) == 2
    out, err = capsys.readouterr()
    _not_graded(out)
    expected = {
        "fifo": "is a FIFO",
        "dev-zero": "is a character device",
        "huge": "more than the 64 KiB",
        "deep-key": "dots on one line",
        "nested": "nested too deeply",
        "control-key": "is not a GLSL name",
    }[kind]
    assert err.startswith(f"harness check: {p}") and expected in err, err
    assert "\x1b" not in err  # the key is shown escaped


def _limits(**kw):
    import argparse

    from harness.batch.options import DEFAULT_TIMEOUT

    return argparse.Namespace(**{"timeout": DEFAULT_TIMEOUT, "memory_limit": 4.0, **kw})


@pytest.mark.parametrize(
    "option, value, ok",
    [
        ("memory_limit", 1.5, True),
        ("memory_limit", 1024.0, True),
        ("memory_limit", 1.49, False),
        ("memory_limit", 0.3, False),
        ("memory_limit", 1024.5, False),
        ("memory_limit", 1e300, False),
        ("timeout", 5.0, True),
        ("timeout", 3600.0, True),
        ("timeout", 4.99, False),
        ("timeout", 3600.5, False),
        ("timeout", 1e300, False),
    ],
)
def test_limits_are_taken_in_their_range_only(monkeypatch, option, value, ok):
    from harness.batch.options import parse_limits

    monkeypatch.setenv("LP_NUM_THREADS", "0")
    if ok:
        timeout, memory = parse_limits(_limits(**{option: value}))
        assert (timeout if option == "timeout" else memory / 2**30) == value
    else:
        with pytest.raises(UsageError, match=f"--{option.replace('_', '-')} "):
            parse_limits(_limits(**{option: value}))


def test_rasterizer_threads_need_a_larger_memory_limit(monkeypatch):
    from harness.batch.options import MIN_MEMORY_GIB_THREADED, parse_limits

    monkeypatch.setenv("LP_NUM_THREADS", "16")
    with pytest.raises(UsageError, match="LP_NUM_THREADS"):
        parse_limits(_limits(memory_limit=2.0))
    assert parse_limits(_limits(memory_limit=MIN_MEMORY_GIB_THREADED))[1] == 3 * 2**30


def test_jobs_are_bounded_by_the_machines_memory():
    from harness.batch.options import MAX_JOBS, max_jobs, parse_jobs

    assert 1 <= max_jobs() <= MAX_JOBS
    assert parse_jobs(1) == 1 and parse_jobs(max_jobs()) == max_jobs()
    for bad in (0, -1, max_jobs() + 1, 10**6):
        with pytest.raises(UsageError, match=f"--jobs {bad}"):
            parse_jobs(bad)
