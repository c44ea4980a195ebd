"""`harness check` as a user runs it: exit codes, JSON, messages naming file and line."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from helpers import ROOT, SHADERS

pytestmark = pytest.mark.slow

REF = [str(SHADERS / "reference" / "task3.vert"), str(SHADERS / "reference" / "task3.frag")]


def harness(*args, env=None, cwd=ROOT):
    return subprocess.run(
        [sys.executable, "-m", "harness", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, **(env or {})},
        timeout=300,
    )


def test_reference_exits_0_with_json_document():
    p = harness("check", *REF, "--json")
    assert p.returncode == 0, p.stderr
    doc = json.loads(p.stdout)
    assert doc["passed"] is True and doc["status"] == "passed"
    assert doc["renderer"] and doc["score"] == doc["max_score"] == 20
    roles = {b["role"]: b for b in doc["bindings"]}
    assert roles["model"]["name"] == "model" and roles["light_position"]["interpretation"]
    assert {"id", "passed", "metrics"} <= set(doc["cases"][0]) and len(doc["cases"]) >= 30
    assert doc["errors"] == []
    check = doc["checks"][0]
    assert {"id", "title", "passed", "points", "max_points", "diagnosis"} <= set(check)


def test_compile_error_exits_1_naming_the_students_line(tmp_path):
    frag = (SHADERS / "reference" / "task3.frag").read_text().splitlines()
    line = next(i for i, t in enumerate(frag) if "fragColor =" in t)
    frag[line] = frag[line].rstrip().rstrip(";")  # drop the semicolon
    bad = tmp_path / "broken.frag"
    bad.write_text("\n".join(frag) + "\n")
    p = harness("check", REF[0], str(bad), "--json")
    assert p.returncode == 1
    doc = json.loads(p.stdout)
    err = doc["errors"][0]
    assert err["kind"] == "compile-error" and err["file"].endswith("broken.frag")
    assert err["line"] in (line + 1, line + 2)  # the line itself, or the next where the parser notices
    text = harness("check", REF[0], str(bad)).stdout
    assert f"broken.frag:{err['line']}" in text and "compile-error" in text and "hint:" in text


def _as_cpp_literals(name: str, glsl: str) -> str:
    body = "\n".join('    "' + ln.replace("\\", "\\\\").replace('"', '\\"') + '\\n"' for ln in glsl.split("\n"))
    return f"const char* {name} =\n{body};\n"


def test_shaders_in_cpp_string_literals_are_graded_and_errors_name_the_cpp_line(tmp_path):
    vert = (SHADERS / "reference" / "task3.vert").read_text()
    frag = (SHADERS / "reference" / "task3.frag").read_text()
    good = tmp_path / "good"
    good.mkdir()
    (good / "main.cpp").write_text(_as_cpp_literals("vs", vert) + _as_cpp_literals("fs", frag))
    p = harness("check", str(good), "--json")
    assert p.returncode == 0, p.stdout + p.stderr
    assert json.loads(p.stdout)["score"] == 20
    broken = frag.replace("fragColor =", "fragColor = undeclaredName +", 1)
    bad = tmp_path / "bad"
    bad.mkdir()
    cpp = _as_cpp_literals("vs", vert) + _as_cpp_literals("fs", broken)
    (bad / "main.cpp").write_text(cpp)
    p = harness("check", str(bad), "--json")
    assert p.returncode == 1, p.stdout + p.stderr
    err = json.loads(p.stdout)["errors"][0]
    assert err["kind"] == "compile-error" and err["file"] == "main.cpp"
    assert "undeclaredName" in cpp.split("\n")[err["line"] - 1]


def test_mutant_exits_1_with_diagnosis_and_hint_in_text():
    m = SHADERS / "mutants" / "light-directional"
    p = harness("check", str(m / "task3.vert"), str(m / "task3.frag"))
    assert p.returncode == 1
    assert "[light-directional]" in p.stdout and "hint:" in p.stdout and "Verdict: FAIL" in p.stdout


@pytest.mark.parametrize(
    "args, message",
    [
        (["check", "no-such.vert", REF[1]], "no such file"),
        (["check", *REF, "--suite", "missing.toml"], "scene file not found"),
        (["check", *REF, "--frobnicate"], "unrecognized arguments"),
        (["check", *REF, "--bindings", str(SHADERS / "reference" / "task3.frag")], "not valid TOML"),
    ],
)
def test_usage_problems_exit_2(args, message, tmp_path):
    gs = tmp_path / "results.json"
    p = harness(*args, "--gradescope", str(gs)) if "--frobnicate" not in args else harness(*args)
    assert p.returncode == 2, (p.stdout, p.stderr)
    assert message in p.stderr
    if "--frobnicate" not in args:  # Gradescope still gets a results.json that blames the harness
        doc = json.loads(gs.read_text())
        assert doc["score"] == 0 and "not your fault" in doc["output"].lower()


def test_unreadable_scene_file_names_file_and_case(tmp_path):
    bad = tmp_path / "suite.toml"
    bad.write_text(
        (ROOT / "reference_scenes" / "task3.toml")
        .read_text()
        .replace(
            'solid = "tetrahedron"\ninstance = [{ transform = [{ rotate_y = 20 }',
            'solid = "sphere"\ninstance = [{ transform = [{ rotate_y = 20 }',
            1,
        )
    )
    p = harness("check", *REF, "--suite", str(bad))
    assert p.returncode == 2
    assert "suite.toml" in p.stderr and "tetrahedron-basic" in p.stderr and "sphere" in p.stderr


def test_harness_failure_is_exit_3_not_a_student_failure(tmp_path):
    # no EGL device (glvnd's vendor files looked for in an empty folder): the harness's
    # environment; a cache that cannot be made is no longer one (it costs time only, issue 24)
    (tmp_path / "empty").mkdir()
    p = harness("check", *REF, "--json", env={"__EGL_VENDOR_LIBRARY_DIRS": str(tmp_path / "empty")})
    assert p.returncode == 3, (p.stdout[-2000:], p.stderr[-2000:])
    doc = json.loads(p.stdout)
    assert doc["status"] == "error" and "libegl-mesa0" in doc["errors"][0]["message"]
    assert "Traceback" not in doc["errors"][0]["message"] and "\n" not in doc["errors"][0]["message"]


def test_a_cache_that_cannot_be_made_costs_time_only(tmp_path):
    blocker = tmp_path / "cache"
    blocker.write_text("a file where the reference cache folder should be")
    # the references must be rendered (not read from the package's bundle) into a cache that cannot be made
    p = harness("check", *REF, "--json", env={"HARNESS_CACHE_DIR": str(blocker), "HARNESS_NO_BUNDLE": "1"})
    assert p.returncode == 0, (p.stdout[-2000:], p.stderr[-2000:])
    assert json.loads(p.stdout)["status"] == "passed"
    assert blocker.read_text() == "a file where the reference cache folder should be"


def test_bindings_file_overrides_names(tmp_path):
    m = SHADERS / "variants" / "unnamed-matrices-lowercase"
    bindings = tmp_path / "b.toml"
    bindings.write_text('[bindings]\na = "model"\nb = "view"\nc = "projection"\n')
    plain = harness("check", str(m / "task3.vert"), str(m / "task3.frag"), "--json")
    assert plain.returncode == 0, plain.stdout[-3000:]  # calibration tells which matrix is which
    assert {k: v for k, v in json.loads(plain.stdout)["interpretation"].items() if k in "abc"} == {
        "a": "model",
        "b": "view",
        "c": "projection",
    }
    fixed = harness("check", str(m / "task3.vert"), str(m / "task3.frag"), "--bindings", str(bindings), "--json")
    assert fixed.returncode == 0, fixed.stdout[-3000:]
    doc = json.loads(fixed.stdout)
    assert {b["name"]: b["role"] for b in doc["bindings"]}["c"] == "projection"


def test_second_check_reuses_the_reference_cache_and_a_corrupt_file_is_redone(tmp_path):
    env = {"HARNESS_CACHE_DIR": str(tmp_path / "cache"), "HARNESS_NO_BUNDLE": "1"}  # rendered, not the package's
    assert harness("check", *REF, env=env).returncode == 0
    files = sorted((tmp_path / "cache").rglob("*.exr"))
    assert len(files) == 2 * 40  # analytic and pyrender, every render of the suite
    stamps = {f: f.stat().st_mtime_ns for f in files}
    assert harness("check", *REF, env=env).returncode == 0
    assert {f: f.stat().st_mtime_ns for f in files} == stamps  # nothing rendered again
    victim = files[3]
    victim.write_bytes(victim.read_bytes()[:200])  # truncated
    assert harness("check", *REF, env=env).returncode == 0
    changed = [f for f in files if f.stat().st_mtime_ns != stamps[f]]
    assert changed == [victim]


_SIGINT_AT = r"""
import importlib.abc, os, runpy, signal, sys
AT = sys.argv[1]
class AtImport(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == AT:
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, AtImport())
sys.argv = ["harness", *sys.argv[2:]]
runpy.run_module("harness", run_name="__main__", alter_sys=True)
"""


@pytest.mark.parametrize("module", ["harness.cli", "harness.commands.check", "harness.batch.options"])
def test_ctrl_c_before_the_command_handles_it_is_one_line_and_exit_130(module, tmp_path):
    # a real SIGINT, sent by the process to itself as the module starts importing
    p = subprocess.run(
        [sys.executable, "-c", _SIGINT_AT, module, "check", *REF, "--junit", str(tmp_path / "j.xml")],
        capture_output=True,
        text=True,
        cwd=ROOT,
        timeout=300,
    )
    assert p.returncode == 130, (p.stdout[-1000:], p.stderr[-2000:])
    assert p.stderr.strip().splitlines() == [
        ("harness" if module == "harness.cli" else "harness check")
        + ": interrupted (Ctrl-C) before it began; nothing was done"
    ]
    assert not (tmp_path / "j.xml").exists()


def test_every_command_from_a_removed_working_folder(tmp_path):
    gone = tmp_path / "gone"
    shell = f"mkdir '{gone}' && cd '{gone}' && rmdir '{gone}' && exec \"$@\""

    def run(*args):
        cmd = ["bash", "-c", shell, "bash", sys.executable, "-m", "harness", *args]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=300)

    p = run("check", *REF, "--junit", str(tmp_path / "j.xml"))
    assert p.returncode == 0 and (tmp_path / "j.xml").is_file(), p.stderr[-2000:]
    for args in (["check", *REF, "--junit", "j.xml"], ["reference", "--case", "cube-basic", "-o", "r.exr"]):
        p = run(*args)
        assert p.returncode == 2 and "Traceback" not in p.stderr, p.stderr[-2000:]
        assert "the current folder no longer exists; cd to a folder that exists or give absolute paths" in p.stderr
