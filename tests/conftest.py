"""Shared fixtures: one real EGL context (Mesa llvmpipe here, a GPU where there is one) and
one Checker for the whole session, as moderngl's own tests do."""
from __future__ import annotations

import io
import os
import zipfile
from pathlib import Path

import pytest

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "shaders"


@pytest.fixture(scope="session")
def suite():
    from harness.scene.suite import load_suite

    return load_suite()


@pytest.fixture(scope="session")
def renderer():
    from harness.program.render import Renderer

    return Renderer()


@pytest.fixture(scope="session")
def checker(suite, renderer):
    from harness.judge.checker import Checker

    return Checker(suite, renderer)


def pair(folder: Path):
    from harness.submission.source import ShaderSource

    return (ShaderSource.from_file(next(folder.glob("*.vert"))),
            ShaderSource.from_file(next(folder.glob("*.frag"))))


@pytest.fixture(scope="session")
def checked(checker):
    """check(folder) -> CheckResult, each pair checked once per session."""
    cache = {}

    def check(folder: Path):
        if folder not in cache:
            cache[folder] = checker.check(*pair(folder))
        return cache[folder]

    return check


def zip_bytes(files: dict[str, str | bytes]) -> bytes:
    """A ZIP archive in memory: archive name -> content."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buf.getvalue()
