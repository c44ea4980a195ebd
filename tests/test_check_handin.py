"""`harness check HANDIN --framework DIR` as a user runs it (issue 23): the whole hand-in, its C++
built over the course framework and run in the sandbox, its shaders as the program compiled them;
exit 0 / 1 / 2 as for a shader pair."""

from __future__ import annotations

import json
import re

import pytest
from handin_cli import HANDINS, framework_args, harness, mistake, user_cache
from helpers import SHADERS
from host_helpers import FRAMEWORK_DIR, needs_bwrap, needs_framework

pytestmark = [pytest.mark.slow, needs_framework, needs_bwrap]

HOST = ("buffers", "vao", "uniforms", "projection", "view", "animation", "draw")


def _json(name: str, *more: str) -> tuple[int, dict]:
    p = harness("check", HANDINS / name, *framework_args(), "--json", *more)
    assert p.stdout.strip(), p.stderr
    return p.returncode, json.loads(p.stdout)


def test_correct_files_passes_every_check_with_exit_0():
    rc, doc = _json("correct-files")
    assert rc == 0, doc["errors"]
    assert doc["status"] == "passed" and doc["score"] == doc["max_score"] == 20
    ids = [c["id"] for c in doc["checks"]]
    assert set(HOST) <= set(ids) and "builds" in ids and "transform" in ids
    assert all(c["passed"] for c in doc["checks"])
    assert doc["stages"]["host"]["checks"] == dict.fromkeys(HOST, "passed")
    handin = doc["stages"]["handin"]
    # the shaders graded are those the program compiled, matched to the hand-in's own files
    assert handin["shaders"]["vertex"].startswith("rtg/assets/shaders/task3/task3.vert (as the program compiled it)")
    assert handin["run"]["outcome"] == "exited" and handin["run"]["frames"] == 4
    assert handin["uniforms"]["projection"]["value"] and len(handin["uniforms"]["projection"]["value"]) == 16
    assert handin["build"]["ok"] and not doc["not_assessed"]
    assert (user_cache() / "shader-harness" / "host").is_dir()  # the framework part, in the user cache


def test_raw_strings_graded_as_the_program_compiled_them():
    rc, doc = _json("correct-raw-strings")
    assert doc["stages"]["host"]["checks"] == dict.fromkeys(HOST, "passed")
    assert "as the program compiled it" in doc["stages"]["handin"]["shaders"]["fragment"]
    assert rc == 0 and doc["status"] == "passed"


@pytest.mark.parametrize("name", ["cross-swapped", "missing-transpose"])
def test_planted_mistake_exits_1_naming_the_check_and_the_cpp_line(name):
    want = mistake(name)
    p = harness("check", HANDINS / name, *framework_args())
    assert p.returncode == 1, p.stderr
    lines = want["line"] if isinstance(want["line"], list) else [want["line"]]
    named = {int(n) for n in re.findall(rf"\[{want['code']}\] {re.escape(want['file'])}:(\d+)", p.stdout)}
    assert named & set(lines), p.stdout[-3000:]
    rc, doc = _json(name)
    failing = {c["id"] for c in doc["checks"] if not c["passed"]}
    assert failing == {want["check"]}, failing  # only the check that owns it


def test_does_not_build_exits_1_with_the_compiler_line():
    p = harness("check", HANDINS / "does-not-build", *framework_args())
    assert p.returncode == 1, p.stderr
    assert "Renderer.cpp:234" in p.stdout and "glBindVertexArary" in p.stdout
    assert "/tmp" not in p.stdout and "harness-" not in p.stdout  # never a scratch path
    rc, doc = _json("does-not-build")
    builds = next(c for c in doc["checks"] if c["id"] == "builds")
    assert not builds["passed"] and builds["diagnosis"]["code"] == "cpp-build-error"
    err = doc["errors"][0]
    assert (err["file"], err["line"], err["stage"]) == ("Renderer.cpp", 234, "host")
    assert all(not c["passed"] for c in doc["checks"] if c["id"] in HOST)


def test_crash_is_the_students_failure_with_the_line():
    rc, doc = _json("crashes")
    assert rc == 1 and doc["status"] == "failed"
    err = next(e for e in doc["errors"] if e["kind"] == "host-crashed")
    assert "SIGSEGV" in err["message"] and err["file"] == "Renderer.cpp" and err["line"]
    draw = next(c for c in doc["checks"] if c["id"] == "draw")
    assert not draw["passed"] and draw["diagnosis"]["code"] == "host-crashed"


def test_plain_pair_with_a_framework_is_graded_as_today():
    ref = [SHADERS / "reference" / "task3.vert", SHADERS / "reference" / "task3.frag"]
    p = harness("check", *ref, *framework_args(), "--json")
    doc = json.loads(p.stdout)
    assert p.returncode == 0 and "host" not in doc["stages"] and "handin" not in doc["stages"]
    assert [c["id"] for c in doc["checks"]][-1] == "radiometry" and doc["max_score"] == 20


def test_no_sandbox_setting_is_a_harness_error_never_the_students(tmp_path):
    # a PATH without bwrap (the compiler's tools only): harness.host.sandbox.available() says why
    import shutil

    bin_dir = tmp_path / "bin"
    bin_dir.mkdir()
    for tool in ("g++", "addr2line", "ld", "as"):
        found = shutil.which(tool)
        if found:
            (bin_dir / tool).symlink_to(found)
    p = harness("check", HANDINS / "correct-files", *framework_args(), "--json", env={"PATH": str(bin_dir)})
    doc = json.loads(p.stdout)
    assert p.returncode == 3 and doc["status"] == "error", doc["errors"]
    assert "sandbox" in doc["errors"][0]["message"] and "none-i-accept-the-risk" in doc["errors"][0]["message"]


@pytest.mark.parametrize(
    "given, fragment",
    [
        ("missing", "no such folder"),
        ("file", "a file, not a folder"),
        ("empty", "missing; give the course framework's root"),
    ],
)
def test_bad_framework_exits_2_saying_what_to_fix(tmp_path, given, fragment):
    path = {"missing": tmp_path / "nope", "file": tmp_path / "fw.zip", "empty": tmp_path}[given]
    if given == "file":
        path.write_bytes(b"PK\x05\x06" + bytes(18))
    for command in (["check", HANDINS / "correct-files"], ["grade", HANDINS, "--out", tmp_path / "out"]):
        p = harness(*command, "--framework", path)
        assert p.returncode == 2, (command, p.stderr)
        assert "--framework" in p.stderr and fragment in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "out").exists()


def test_course_setting_in_the_environment(tmp_path):
    p = harness("check", HANDINS / "correct-files", "--json", env={"HARNESS_FRAMEWORK": str(FRAMEWORK_DIR)})
    doc = json.loads(p.stdout)
    assert p.returncode == 0 and doc["stages"]["host"]["checks"]["projection"] == "passed"
    p = harness("check", HANDINS / "correct-files", env={"HARNESS_FRAMEWORK": str(tmp_path / "nope")})
    assert p.returncode == 2 and "$HARNESS_FRAMEWORK" in p.stderr and "no such folder" in p.stderr
    p = harness("check", HANDINS / "correct-files", env={"HARNESS_SANDBOX": "docker"})
    assert p.returncode == 2 and "$HARNESS_SANDBOX=docker" in p.stderr
