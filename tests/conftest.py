"""Shared fixtures: one real EGL context (Mesa llvmpipe here, a GPU where there is one) and
one Checker for the whole session, as moderngl's own tests do."""

from __future__ import annotations

import os
import signal
from pathlib import Path

import pytest
from helpers import pair

import harness  # noqa: F401  (before any test module imports numpy: it sets one BLAS thread)

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

# pytest-xdist's workers start with SIGINT ignored, and an ignored signal stays ignored in every
# child they start: the tests that press Ctrl-C on a harness command would then see nothing
# happen. A handler (Python's own) is reset to the default at exec, as under a terminal.
if signal.getsignal(signal.SIGINT) == signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)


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


@pytest.fixture(scope="session")
def checked(checker):
    """check(folder) -> CheckResult, each pair checked once per session."""
    cache = {}

    def check(folder: Path):
        if folder not in cache:
            cache[folder] = checker.check(*pair(folder))
        return cache[folder]

    return check
