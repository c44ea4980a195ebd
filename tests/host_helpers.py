"""Helpers of the host stage's tests (test_host_build, test_host_run, test_sandbox): the course
framework (skipped with the reason where it is absent), one framework-part cache for the whole
session, and hand-ins made from tests/host_fixtures/triangle with one planted change each."""

from __future__ import annotations

import os
import shutil
import tempfile
from pathlib import Path

import pytest

from harness.host.framework import Framework
from harness.host.sandbox import available

ROOT = Path(__file__).resolve().parent.parent


def find_framework() -> Path | None:
    """The course framework the host tests build against (test data, never in the project): env
    RTG_FRAMEWORK, else <parent>/shared/course/rtg-2016 for each parent of the repository."""
    given = os.environ.get("RTG_FRAMEWORK")
    candidates = [Path(given)] if given else [p / "shared" / "course" / "rtg-2016" for p in ROOT.parents]
    return next((c for c in candidates if (c / "source/framework/BasicRenderer.h").is_file()), None)


FRAMEWORK_DIR = find_framework() or ROOT.parent.parent / "shared" / "course" / "rtg-2016"
TRIANGLE = ROOT / "tests" / "host_fixtures" / "triangle"
RENDERER = "rtg/source/task3/Renderer.cpp"

needs_framework = pytest.mark.skipif(
    find_framework() is None,
    reason="the course framework (rtg-2016) is not here: set RTG_FRAMEWORK or put it at ../shared/course/rtg-2016"
    " (test data, never in the project)",
)
needs_compiler = pytest.mark.skipif(
    shutil.which(os.environ.get("CXX", "g++")) is None,
    reason="no C++ compiler (g++): scripts/system-packages.sh --host",
)
needs_bwrap = pytest.mark.skipif(not available().ok, reason=f"no sandbox on this machine: {available().why}")

_CACHE: list[Path] = []


def framework() -> Framework:
    return Framework.open(FRAMEWORK_DIR)


def part_cache() -> Path:
    """One cache folder for every host test of the session: the framework part is built once
    (6 s), as the user cache would keep it, never in the user's own cache."""
    if not _CACHE:
        _CACHE.append(Path(tempfile.mkdtemp(prefix="harness-host-cache-")))
    return _CACHE[0]


def handin(dest: Path, **replace: tuple[str, str]) -> Path:
    """The triangle hand-in copied to ``dest`` with ``old -> new`` replaced in the named file
    (keyword: a path with / as __, e.g. Renderer_cpp for rtg/source/task3/Renderer.cpp)."""
    shutil.copytree(TRIANGLE, dest)
    for key, (old, new) in replace.items():
        path = dest / "rtg/source/task3" / key.replace("_cpp", ".cpp").replace("_h", ".h")
        text = path.read_text(encoding="utf-8")
        assert old in text, f"{old!r} not in {path.name}"
        path.write_text(text.replace(old, new, 1), encoding="utf-8")
    return dest


def line_of(path: Path, needle: str) -> int:
    return next(i for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1) if needle in line)
