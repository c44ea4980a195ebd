"""The test hand-ins of issue 23 (tests/handins/) and their labels (tests/handins/LABELS.toml).

The labels are what the host stage's tests assert, so they are checked here first: every hand-in
is labelled, every labelled line exists and holds the C++ the message must quote, the planted
copies are exactly correct-files/ with plant.py's edits, and every hand-in but does-not-build
compiles against the course's framework (g++ -fsyntax-only with the include directories of the
framework's own CMake), does-not-build failing at its labelled line, windows-includes only after
the include fixes a Windows compiler made implicitly.
"""

from __future__ import annotations

import hashlib
import importlib.util
import os
import re
import shutil
import subprocess
import sys
import tomllib
from functools import cache
from pathlib import Path

import pytest
from host_helpers import find_framework

ROOT = Path(__file__).resolve().parent.parent
HANDINS = Path(__file__).resolve().parent / "handins"
LABELS = tomllib.loads((HANDINS / "LABELS.toml").read_text())
TASK = Path("rtg/source/task3")
CHECKS = {"buffers", "vao", "uniforms", "projection", "view", "animation", "draw"}
VERDICTS = {"pass", "fail", "n/a"}
OUTCOMES = {"builds", "does-not-build", "crashes", "timeout"}
SEVERITIES = {"mistake", "minor", "leniency"}
NAMES = sorted(LABELS)


def _plant_module():
    spec = importlib.util.spec_from_file_location("handins_plant", HANDINS / "plant.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up while the class is made
    spec.loader.exec_module(module)
    return module


PLANT = _plant_module()


def _lines(finding: dict) -> list[int]:
    line = finding["line"]
    return line if isinstance(line, list) else [line]


def test_every_handin_is_labelled_and_every_label_has_a_handin():
    on_disk = {p.name for p in HANDINS.iterdir() if (p / TASK).is_dir()}
    assert on_disk == set(LABELS)
    assert {"correct-files", "correct-raw-strings", "does-not-build", "crashes", "hangs", "escapes"} <= on_disk


@pytest.mark.parametrize("name", NAMES)
def test_label_is_complete(name):
    label = LABELS[name]
    assert label["outcome"] in OUTCOMES
    assert set(label["expect"]) == CHECKS, f"{name}: expect must give a verdict for each host check"
    assert set(label["expect"].values()) <= VERDICTS
    assert label["why"].strip()
    findings = label.get("finding", [])
    if name.startswith("correct-"):
        assert findings == [] and set(label["expect"].values()) == {"pass"}
        return
    assert findings, f"{name}: a hand-in other than the correct ones names what the report must say"
    for finding in findings:
        assert finding["severity"] in SEVERITIES
        assert finding["code"] and finding["file"] and finding["expr"]
        check = finding.get("check")
        if finding["severity"] == "mistake":
            # a mistake fails the check that owns it (build and run failures own every check)
            assert check in CHECKS | {"build", "run"}
            if check in CHECKS:
                assert label["expect"][check] == "fail", f"{name}: {finding['code']} must fail {check}"
        elif finding["severity"] == "minor":
            assert label["expect"][check] == "pass", f"{name}: a minor deviation costs no check"


@pytest.mark.parametrize("name", NAMES)
def test_labelled_lines_hold_their_expressions(name):
    for finding in LABELS[name].get("finding", []):
        path = HANDINS / name / TASK / finding["file"]
        assert path.is_file(), f"{name}: {finding['file']} is not in the hand-in"
        lines = path.read_text().split("\n")
        for number in _lines(finding):
            assert 1 <= number <= len(lines), f"{name}: {finding['file']} has no line {number}"
            assert finding["expr"] in lines[number - 1], (
                f"{name}: {finding['file']}:{number} is {lines[number - 1].strip()!r}, "
                f"not the labelled {finding['expr']!r} (run tests/handins/plant.py? then fix LABELS.toml)"
            )


@pytest.mark.parametrize("name", sorted(PLANT.HANDINS))
def test_planted_handin_is_correct_files_with_its_edits(name, tmp_path, monkeypatch):
    # plant.py writes next to itself: let it write a scratch copy and compare the trees byte for byte
    scratch = tmp_path / "handins"
    shutil.copytree(PLANT.BASE, scratch / "correct-files")
    monkeypatch.setattr(PLANT, "HERE", scratch)
    monkeypatch.setattr(PLANT, "BASE", scratch / "correct-files")
    PLANT.plant(name, PLANT.HANDINS[name])
    made = _tree(scratch / name)
    kept = _tree(HANDINS / name)
    assert made == kept, f"{name} differs from correct-files + plant.py's edits: run tests/handins/plant.py"
    assert made != _tree(HANDINS / "correct-files"), f"{name}: nothing was planted"


def _tree(root: Path) -> dict[str, bytes]:
    return {str(p.relative_to(root)): p.read_bytes() for p in sorted(root.rglob("*")) if p.is_file()}


# --- compiling against the course's framework -------------------------------------------------


FRAMEWORK = find_framework()
needs_framework = pytest.mark.skipif(
    FRAMEWORK is None,
    reason="the course framework (rtg-2016) is not here: set RTG_FRAMEWORK or put it at ../shared/course/rtg-2016",
)


def _include_dirs(framework: Path) -> list[Path]:
    # as build/cmake/framework and GL_platform_tools/build/cmake set them for a non-WIN32 build
    tools = framework / "build/dependencies/GL_platform_tools"
    return [
        framework / "source/framework",
        framework / "source",
        tools / "include",
        tools / "source/x11/include",
        tools / "source",
    ]


@cache
def _compiler_problem() -> str | None:
    """Why the framework cannot be compiled here (no g++, no X11/GLX headers), or None."""
    if shutil.which("g++") is None:
        return "no g++ (scripts/system-packages.sh installs it)"
    probe = subprocess.run(
        ["g++", "-std=c++11", "-fsyntax-only", "-x", "c++", "-"],
        input="#include <X11/Xlib.h>\n#include <GL/glx.h>\n",
        capture_output=True,
        text=True,
    )
    if probe.returncode != 0:
        return "the framework's x11 layer needs X11 and GLX headers (libx11-dev, libgl-dev): " + probe.stderr[:200]
    return None


@cache
def _syntax_check(source_dir: str, name: str, digest: str) -> subprocess.CompletedProcess:
    """g++ -fsyntax-only of one source file, once per content of the folder it reads (digest)."""
    del digest  # the key only: equal folders (most hand-ins share main.cpp and Renderer.h) compile once
    args = ["g++", "-std=c++11", "-fsyntax-only", *[f"-I{d}" for d in _include_dirs(FRAMEWORK)], name]
    return subprocess.run(args, cwd=source_dir, capture_output=True, text=True)


def _compile(task: Path) -> list[tuple[str, subprocess.CompletedProcess]]:
    digest = hashlib.sha1()
    for path in sorted(task.iterdir()):
        digest.update(path.name.encode() + b"\0" + path.read_bytes() + b"\0")
    results = []
    for source in sorted(task.glob("*.cpp")):
        key = digest.copy()
        key.update(source.name.encode())
        results.append((source.name, _syntax_check(str(task), source.name, key.hexdigest())))
    return results


def _skip_without_compiler():
    problem = _compiler_problem()
    if problem:
        pytest.skip(problem)


COMPILING = [n for n in NAMES if LABELS[n]["outcome"] != "does-not-build" and n != "windows-includes"]


@needs_framework
@pytest.mark.parametrize("name", COMPILING)
def test_handin_compiles_against_the_framework(name):
    _skip_without_compiler()
    results = _compile(HANDINS / name / TASK)
    assert [n for n, _ in results] and all(n.endswith(".cpp") for n, _ in results)
    for source, result in results:
        assert result.returncode == 0, f"{name}/{source}:\n{result.stderr[-2000:]}"


@needs_framework
def test_does_not_build_fails_at_its_labelled_line():
    _skip_without_compiler()
    label = LABELS["does-not-build"]
    (finding,) = label["finding"]
    failed = {source: result for source, result in _compile(HANDINS / "does-not-build" / TASK) if result.returncode}
    assert set(failed) == {finding["file"]}
    first = re.search(r"^(\S+?):(\d+):(\d+): error: (.*)$", failed[finding["file"]].stderr, re.MULTILINE)
    assert first, failed[finding["file"]].stderr
    assert (first.group(1), int(first.group(2))) == (finding["file"], finding["line"])
    assert finding["message"] in first.group(4)


def _case_insensitive(base: Path, relative: str) -> Path | None:
    """The file `relative` names under `base` on a case-insensitive file system (Windows), if any."""
    here = base
    for part in relative.split("/"):
        if part in ("", "."):
            continue
        if part == "..":
            here = here.parent
            continue
        if not here.is_dir():
            return None
        match = [p for p in here.iterdir() if p.name.lower() == part.lower()]
        if not match:
            return None
        here = match[0]
    return here if here.is_file() else None


def _fix_windows_includes(task: Path, include_dirs: list[Path]) -> int:
    """Rewrite each `#include` as a Linux compiler needs it: `/` for `\\`, the letter case on disk.

    The test's own minimal version of the fixes the harness must make and report; returns how many.
    """
    fixes = 0
    pattern = re.compile(r'^(\s*#\s*include\s*)([<"])([^>"]+)([>"])', re.MULTILINE)
    for path in task.iterdir():
        text = path.read_text()

        def fix(match: re.Match, path=path) -> str:
            nonlocal fixes
            name = match.group(3).replace("\\", "/")
            bases = ([path.parent] if match.group(2) == '"' else []) + include_dirs
            if not any((base / name).is_file() for base in bases):
                found = next((f for b in bases if (f := _case_insensitive(b, name))), None)
                if found is not None:
                    base = next(b for b in bases if _case_insensitive(b, name) == found)
                    name = os.path.relpath(found, base)
            if name == match.group(3):
                return match.group(0)
            fixes += 1
            return f"{match.group(1)}{match.group(2)}{name}{match.group(4)}"

        path.write_text(pattern.sub(fix, text))
    return fixes


@needs_framework
def test_windows_includes_builds_only_with_the_include_fixes(tmp_path):
    _skip_without_compiler()
    task = HANDINS / "windows-includes" / TASK
    as_written = dict(_compile(task))
    assert as_written["main.cpp"].returncode != 0 and as_written["Renderer.cpp"].returncode != 0
    assert "No such file or directory" in as_written["Renderer.cpp"].stderr
    # the labelled findings name exactly the include lines that need a fix
    include_findings = [f for f in LABELS["windows-includes"]["finding"] if f["code"].startswith("include-")]
    labelled = sum(len(_lines(f)) for f in include_findings)
    fixed = tmp_path / "rtg/source/task3"
    shutil.copytree(HANDINS / "windows-includes" / "rtg", tmp_path / "rtg")
    assert _fix_windows_includes(fixed, _include_dirs(FRAMEWORK)) == labelled
    for source, result in _compile(fixed):
        assert result.returncode == 0, f"windows-includes/{source} after the include fixes:\n{result.stderr[-2000:]}"
