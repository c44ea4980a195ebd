"""`harness check` in the isolated grading child `grade` uses: time-outs, crashes, signals,
the limits both commands share, Mesa's cache, and bounded calibration."""

from __future__ import annotations

import errno
import json
import os
import signal
import sqlite3
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
from pathlib import Path

import pytest
from helpers import ROOT, SHADERS
from test_batch import FAKE_CHECKER, HEAVY_FRAG

pytestmark = pytest.mark.slow

REF_VERT = SHADERS / "reference" / "task3.vert"
REF_FRAG = SHADERS / "reference" / "task3.frag"


def harness(*args: str, env: dict[str, str] | None = None, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "harness", *args],
        capture_output=True,
        text=True,
        cwd=ROOT,
        env={**os.environ, **(env or {})},
        timeout=timeout,
    )


def leftovers(tmpdir: Path) -> list[str]:
    return sorted(p.name for p in tmpdir.glob("harness-*"))


@pytest.fixture
def private_tmp(tmp_path: Path) -> Path:
    d = tmp_path / "tmpdir"
    d.mkdir()
    return d


def _outputs(tmp_path: Path) -> tuple[list[str], Path, Path]:
    gs, junit = tmp_path / "results.json", tmp_path / "junit.xml"
    return ["--json", "--gradescope", str(gs), "--junit", str(junit)], gs, junit


# ---------------------------------------------------------------- time-out and crashes, for real


def test_endless_shader_times_out_as_the_students_failure(tmp_path, private_tmp):
    frag = tmp_path / "endless.frag"
    frag.write_text(HEAVY_FRAG)
    outs, gs, junit = _outputs(tmp_path)
    t0 = time.monotonic()
    p = harness("check", str(REF_VERT), str(frag), "--timeout", "5", *outs, env={"TMPDIR": str(private_tmp)})
    elapsed = time.monotonic() - t0
    assert p.returncode == 1, (p.stdout[-2000:], p.stderr[-2000:])  # a time-out is the student's (status.py)
    assert elapsed < 20
    doc = json.loads(p.stdout)
    assert doc["status"] == "timeout" and "5 s" in doc["errors"][0]["message"]
    assert doc["sources"] == {"vertex": str(REF_VERT), "fragment": str(frag)}
    assert json.loads(gs.read_text())["score"] == 0
    assert ET.parse(junit).getroot().find(".//failure") is not None
    assert leftovers(private_tmp) == []


def _crash_frag(terms: int = 20_000) -> str:
    """The reference with a 20,000-term sum: Mesa's GLSL compiler recurses once per term and
    overflows its stack (SIGSEGV) in about 0.1 s; the file is 60 KB, well inside the limit."""
    ref = REF_FRAG.read_text()
    ref = ref.replace(
        "void main()", "uniform float zq;\nfloat deep() { return " + "+".join(["zq"] * terms) + "; }\nvoid main()", 1
    )
    return ref.replace("fragColor = vec4(L_o, 1.0);", "fragColor = vec4(L_o + deep() * 0.0, 1.0);", 1)


def test_compiler_crash_is_exit_3_with_every_output(tmp_path, private_tmp):
    frag = tmp_path / "crash.frag"
    frag.write_text(_crash_frag())
    outs, gs, junit = _outputs(tmp_path)
    p = harness("check", str(REF_VERT), str(frag), *outs, env={"TMPDIR": str(private_tmp)})
    doc = json.loads(p.stdout)
    if doc["status"] != "crashed":  # another Mesa may compile it; the stand-in test below still holds
        pytest.skip(f"this Mesa does not crash on a 20,000-term sum (status {doc['status']})")
    assert p.returncode == 3, p.stderr[-2000:]
    assert "SIGSEGV" in doc["errors"][0]["message"]
    gsdoc = json.loads(gs.read_text())
    assert gsdoc["score"] == 0 and "not your fault" in gsdoc["output"].lower()
    assert ET.parse(junit).getroot().find(".//error") is not None
    assert leftovers(private_tmp) == []
    text = harness("check", str(REF_VERT), str(frag))
    assert text.returncode == 3 and "GRADER CRASHED" in text.stdout and "SIGSEGV" in text.stdout


@pytest.mark.parametrize(
    "marker, status, code",
    [("SEGV", "crashed", 3), ("EATMEM", "crashed", 3), ("RAISE", "error", 3), ("ok", "passed", 0)],
)
def test_stand_in_checker_crashes_and_bugs(tmp_path, private_tmp, marker, status, code):
    """HARNESS_CHECKER (tests only) puts test_batch's stand-in Checker into the child."""
    (tmp_path / "fake_checker.py").write_text(FAKE_CHECKER)
    frag = tmp_path / "a.frag"
    frag.write_text(f"#version 330 core\n// {marker}\nout vec4 c;\nvoid main() {{ c = vec4(1.0); }}\n")
    outs, gs, junit = _outputs(tmp_path)
    env = {
        "TMPDIR": str(private_tmp),
        "PYTHONPATH": str(tmp_path),
        "HARNESS_CHECKER": "fake_checker:FakeChecker",
    }
    p = harness("check", str(REF_VERT), str(frag), *outs, "--memory-limit", "1.5", env=env)
    assert p.returncode == code, p.stderr[-2000:]
    doc = json.loads(p.stdout)
    assert doc["status"] == status
    assert gs.is_file() and junit.is_file()
    if marker == "EATMEM":
        assert "memory" in doc["errors"][0]["message"] and "1.5 GiB" in doc["errors"][0]["message"]
    if marker == "RAISE":  # the traceback is for the TA, on stderr; not a note for the student
        assert "a bug in the checker" in doc["errors"][0]["message"]
        assert "Traceback" in p.stderr and not any("Traceback" in n for n in doc["notes"])
    assert leftovers(private_tmp) == []


# ---------------------------------------------------------------- signals


@pytest.mark.parametrize("signum, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_signal_stops_check_at_once_and_cleans_up(tmp_path, private_tmp, signum, code):
    frag = tmp_path / "endless.frag"
    frag.write_text(HEAVY_FRAG)
    gs = tmp_path / "results.json"
    proc = subprocess.Popen(
        [sys.executable, "-m", "harness", "check", str(REF_VERT), str(frag), "--gradescope", str(gs)],
        cwd=ROOT,
        env={**os.environ, "TMPDIR": str(private_tmp)},
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    try:
        deadline = time.monotonic() + 120
        # the child has begun the task once its folder is inside the check's scratch folder
        while not list(private_tmp.glob("harness-check-*/harness-*")):
            assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
            time.sleep(0.05)
        time.sleep(1.0)  # inside the endless render by now
        t0 = time.monotonic()
        proc.send_signal(signum)
        out, err = proc.communicate(timeout=10)
        elapsed = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == code, err
    assert elapsed < 2.0
    assert signal.Signals(signum).name in err and out == ""
    assert leftovers(private_tmp) == []
    doc = json.loads(gs.read_text())
    assert doc["score"] == 0 and "grading was interrupted" in doc["output"] and "not your fault" in doc["output"]


# ---------------------------------------------------------------- options and limits


@pytest.mark.parametrize("value", ["nan", "inf", "0", "-1"])
def test_timeout_must_be_a_positive_finite_number(tmp_path, value):
    p = harness("check", str(REF_VERT), str(REF_FRAG), "--timeout", value, "--gradescope", str(tmp_path / "gs.json"))
    assert p.returncode == 2 and f"--timeout {value}" in p.stderr and "positive" in p.stderr, p.stderr
    assert "not your fault" in json.loads((tmp_path / "gs.json").read_text())["output"].lower()
    subs = tmp_path / "subs"
    subs.mkdir()
    (subs / "a.vert").write_bytes(REF_VERT.read_bytes())
    (subs / "a.frag").write_bytes(REF_FRAG.read_bytes())
    p = harness("grade", str(subs), "--out", str(tmp_path / "out"), "--timeout", value)
    assert p.returncode == 2 and f"--timeout {value}" in p.stderr, p.stderr
    p = harness("check", str(REF_VERT), str(REF_FRAG), "--memory-limit", value)
    assert p.returncode == 2 and "--memory-limit" in p.stderr, p.stderr


def test_one_size_limit_for_check_and_grade(tmp_path):
    """A 297 KB shader: over grade's 256 KiB per stage, so check refuses it too, saying both sizes."""
    big = tmp_path / "big.frag"
    big.write_bytes(REF_FRAG.read_bytes() + b"// " + b"x" * 297_000 + b"\n")
    p = harness("check", str(REF_VERT), str(big), "--json")
    assert p.returncode == 1, p.stderr[-2000:]
    err = json.loads(p.stdout)["errors"][0]
    assert err["kind"] == "discovery" and err["stage"] == "fragment"
    size = big.stat().st_size
    assert f"{size // 1024} KiB ({size} bytes)" in err["message"] and "limit of 256 KiB" in err["message"]
    sub = tmp_path / "sub"
    sub.mkdir()
    (sub / "task3.vert").write_bytes(REF_VERT.read_bytes())
    (sub / "task3.frag").write_bytes(big.read_bytes())
    p = harness("check", str(sub), "--json")  # the same through discovery, as grade finds it
    assert p.returncode == 1
    assert "256 KiB" in json.loads(p.stdout)["errors"][0]["message"]


def test_pair_is_taken_as_given_and_submission_by_preference(tmp_path):
    """VERT FRAG: those two files, even in a folder holding other shaders; SUBMISSION: discovery
    with --prefer."""
    sub = tmp_path / "sub"
    for task in ("task2", "task3"):
        (sub / task).mkdir(parents=True)
        (sub / task / "s.vert").write_bytes(REF_VERT.read_bytes())
    (sub / "task3" / "s.frag").write_bytes(REF_FRAG.read_bytes())
    m = SHADERS / "mutants" / "light-directional" / "task3.frag"
    (sub / "task2" / "s.frag").write_bytes(m.read_bytes())
    p = harness("check", str(sub / "task3" / "s.vert"), str(sub / "task2" / "s.frag"), "--json")
    assert p.returncode == 1 and json.loads(p.stdout)["sources"]["fragment"] == str(sub / "task2" / "s.frag")
    p = harness("check", str(sub), "--json")
    assert p.returncode == 0 and json.loads(p.stdout)["sources"]["fragment"] == "task3/s.frag"
    p = harness("check", str(sub), "--json", "--prefer", "task2")
    doc = json.loads(p.stdout)
    assert p.returncode == 1 and doc["sources"]["fragment"] == "task2/s.frag"
    assert any("task2" in n for n in doc["notes"])  # the choice is said


def test_report_comes_from_the_child_and_a_foreign_folder_is_refused(tmp_path):
    report = tmp_path / "report"
    p = harness("check", str(REF_VERT), str(REF_FRAG), "--report", str(report))
    assert p.returncode == 0, p.stderr[-2000:]
    assert (report / "index.html").is_file() and list((report / "img").glob("*.png"))
    assert f"{report}/index.html" in p.stdout
    again = harness("check", str(REF_VERT), str(REF_FRAG), "--report", str(report))  # a report is replaced
    assert again.returncode == 0
    foreign = tmp_path / "mine"
    foreign.mkdir()
    (foreign / "notes.txt").write_text("mine")
    gs = tmp_path / "gs.json"
    t0 = time.monotonic()
    p = harness("check", str(REF_VERT), str(REF_FRAG), "--report", str(foreign), "--gradescope", str(gs))
    assert p.returncode == 2 and "not written by shader-harness" in p.stderr
    assert time.monotonic() - t0 < 10 and gs.is_file()  # refused before grading
    assert (foreign / "notes.txt").read_text() == "mine"


def test_report_moves_across_file_systems(tmp_path, monkeypatch):
    """The scratch folder lies in $TMPDIR, the report anywhere: a rename that fails with EXDEV
    becomes a copy beside the target, still moved into place whole."""
    import harness.commands.check as check

    src = tmp_path / "scratch" / "report"
    src.mkdir(parents=True)
    (src / "index.html").write_text("<html></html>")
    real = check.replace_dir
    calls = []

    def replace_dir(a: Path, b: Path) -> None:
        calls.append(a)
        if len(calls) == 1:
            raise OSError(errno.EXDEV, "Invalid cross-device link")
        real(a, b)

    monkeypatch.setattr(check, "replace_dir", replace_dir)
    target = tmp_path / "elsewhere" / "report"
    check._move_dir(src, target)
    assert (target / "index.html").read_text() == "<html></html>"
    assert calls[1].parent == target.parent and not calls[1].exists()  # the copy was moved, not left


def _in_own_home(tmp_path: Path, *args: str) -> None:
    """`python -m harness ARGS` with a home and a cache folder of its own: it passes, and Mesa
    compiled into the harness's folder, never into ~/.cache/mesa_shader_cache."""
    from harness.cachedir import references_dir

    home, xdg = tmp_path / "home", tmp_path / "xdg"
    home.mkdir()
    env = {"HOME": str(home), "XDG_CACHE_HOME": str(xdg), "HARNESS_CACHE_DIR": str(references_dir().resolve())}
    env_clean = {k: v for k, v in os.environ.items() if k != "MESA_SHADER_CACHE_DIR"}
    p = subprocess.run(
        [sys.executable, "-m", "harness", *args],
        cwd=ROOT,
        capture_output=True,
        text=True,
        env={**env_clean, **env},
        timeout=300,
    )
    assert p.returncode == 0, p.stderr[-2000:]
    assert not (home / ".cache" / "mesa_shader_cache").exists() and not (xdg / "mesa_shader_cache").exists()
    mesa = xdg / "shader-harness" / "mesa"
    assert mesa.is_dir() and any(q.is_file() for q in mesa.rglob("*")), "Mesa cached nothing in the harness's folder"


def _one_submission(tmp_path: Path) -> Path:
    """A class folder holding one student, alice, who handed in the reference pair."""
    subs = tmp_path / "subs"
    (subs / "alice").mkdir(parents=True)
    for n in ("task3.vert", "task3.frag"):
        (subs / "alice" / n).write_bytes((REF_VERT.parent / n).read_bytes())
    return subs


def test_check_keeps_mesa_cache_out_of_home(tmp_path):
    _in_own_home(tmp_path, "check", str(REF_VERT), str(REF_FRAG))


def test_grade_keeps_mesa_cache_with_check_and_falls_back_to_scratch(tmp_path, monkeypatch):
    """A batch compiles into the harness's own Mesa cache, the one `check` uses (a rerun compiles
    nothing again); where that cannot be written, into the run's scratch folder, never into
    ~/.cache/mesa_shader_cache."""
    from harness.batch import process

    _in_own_home(tmp_path, "grade", str(_one_submission(tmp_path)), "--out", str(tmp_path / "out"), "--no-reports")

    blocked = tmp_path / "not-a-folder"
    blocked.write_text("a file where the cache folder would be")
    monkeypatch.setenv("XDG_CACHE_HOME", str(blocked))
    assert process._mesa_cache({"scratch": str(tmp_path / "scratch")}) == str(
        tmp_path / "scratch" / "mesa-shader-cache"
    )
    assert process._mesa_cache({}) is None


# ---------------------------------------------------------------- bounded calibration


def _many_unnamed(n: int) -> str:
    """The reference fragment shader with ``n`` unnamed float uniforms multiplying its colour
    (1, their neutral value, keeps it correct)."""
    ref = REF_FRAG.read_text()
    decl = "".join(f"uniform float zz{i};\n" for i in range(n))
    prod = " * ".join(f"zz{i}" for i in range(n))
    ref = ref.replace("out vec4 fragColor;", decl + "out vec4 fragColor;", 1)
    return ref.replace("fragColor = vec4(L_o, 1.0);", f"fragColor = vec4(L_o * ({prod}), 1.0);", 1)


def test_calibration_is_bounded_for_hundreds_of_unnamed_inputs(tmp_path, checker, monkeypatch):
    """300 unnamed float uniforms: 8 groups calibrated (the light position and 7 of them), the
    other 293 fed 1 and said so; measured: a 4.7 s check, 27 calibration renders (3 cases x 9)."""
    import harness.batch.task as task
    import harness.judge.checker as checker_module
    from harness.judge.calibration import MAX_CALIBRATED_GROUPS, calibrate

    renders = []

    def counting(render, binding, cases, refs):
        return calibrate(lambda case, chosen: renders.append(case.id) or render(case, chosen), binding, cases, refs)

    monkeypatch.setattr(checker_module, "calibrate", counting)
    monkeypatch.setattr(task, "get_checker", lambda options: checker)
    frag = tmp_path / "many.frag"
    frag.write_text(_many_unnamed(300))
    res = task.grade_task(
        "many",
        {"kind": "pair", "vertex": str(REF_VERT), "fragment": str(frag)},
        {"reports": False, "scratch": str(tmp_path)},
    )
    doc = res["result"]
    assert doc["status"] == "passed", doc["errors"]
    left = 300 - (MAX_CALIBRATED_GROUPS - 1)  # the light position is one of the groups
    assert doc["interpretation"]["calibration"].startswith(f"{left} more unnamed inputs were given their neutral")
    calibrated = [k for k in doc["interpretation"] if k.startswith("zz")]
    assert calibrated == [f"zz{i}" for i in range(MAX_CALIBRATED_GROUPS - 1)]  # the first, in the program's order
    n_cases = len(checker.suite.calibration)
    # coordinate descent over 8 two-way groups: one render per case for each combination tried,
    # fewer than one per unnamed input (unbounded, the first pass alone would be 300 x 3)
    assert len(renders) % n_cases == 0 and len(renders) <= n_cases * (1 + 2 * MAX_CALIBRATED_GROUPS)
    fed = {b["name"]: b["interpretation"] for b in doc["bindings"]}
    assert "not calibrated" in fed["zz299"] and "chosen by calibration" in fed["zz0"]
    assert res["sources"]["fragment"][0] == str(frag)


# ---------------------------------------------------------------- the child started before the options


def _spy_early(monkeypatch) -> list:
    """The processes of every child start_early starts from now on, in order."""
    from harness.batch import process

    started, start = [], process.start_early

    def spy_start(options, name="check", count=1):
        start(options, name, count)
        started.extend(wp.proc for wp in process._early)

    monkeypatch.setattr(process, "start_early", spy_start)
    return started


def test_the_child_started_with_the_command_line_grades_or_is_ended(tmp_path, monkeypatch, capsys):
    """`harness check` starts its grading child before it reads its options (start_early); the
    check then grades in that child (take_early hands it over), and a usage error ends it."""
    from harness import cli
    from harness.batch import process

    started, taken = _spy_early(monkeypatch), []
    take = process.take_early
    monkeypatch.setattr(process, "take_early", lambda options: taken.append(take(options)) or taken[-1])
    assert cli.main(["check", str(REF_VERT), str(REF_FRAG), "--json"]) == 0
    assert json.loads(capsys.readouterr().out)["status"] == "passed"
    assert len(started) == 1 and taken[0] is not None and taken[0].starts == 1  # no second child
    assert started[0].wait(timeout=30) == 0  # told to quit, it ends on its own

    assert cli.main(["check", str(tmp_path / "missing.vert"), str(REF_FRAG)]) == 2
    assert len(started) == 2 and started[1].wait(timeout=30) is not None  # ended: nobody took it
    assert not process._early


def test_grade_takes_the_children_started_with_the_command_line(tmp_path, monkeypatch, capsys):
    """`harness grade --jobs 2` starts two children before it reads its options; a batch of one
    submission takes one (its first grading is in it: no other child started) and ends the other."""
    from harness import cli
    from harness.batch import process

    started = _spy_early(monkeypatch)
    subs = _one_submission(tmp_path)
    out = tmp_path / "out"
    assert cli.main(["grade", str(subs), "--out", str(out), "--jobs", "2", "--no-reports"]) == 0
    assert len(started) == 2
    graded_by = {
        json.loads(t)["pid"]
        for (t,) in sqlite3.connect(out / "results.sqlite").execute("SELECT timings_json FROM submissions")
    }
    assert graded_by <= {p.pid for p in started}, "the submission was graded in a child started early"
    assert all(p.wait(timeout=30) is not None for p in started)  # one told to quit, one ended
    assert not process._early
    assert cli._early_children("grade", ["grade", "x", "--dask", "tcp://s:8786", "--jobs", "4"]) == 0
    assert cli._early_children("grade", ["grade", "x", "--jobs=1"]) == 1
    assert cli._early_children("grade", ["grade", "x", "--jobs", "many"]) == 0
