"""Helpers of the hand-in command-line tests (test_check_handin, test_grade_handin, the hostile
hand-in runs): the real CLI in a subprocess, with a user cache of the session's own (the
framework part is built there once, as a user's cache would keep it, never in the user's)."""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import tomllib
from pathlib import Path

from host_helpers import FRAMEWORK_DIR

ROOT = Path(__file__).resolve().parent.parent
HANDINS = ROOT / "tests" / "handins"
LABELS = tomllib.loads((HANDINS / "LABELS.toml").read_text(encoding="utf-8"))
_CACHE: list[Path] = []


def user_cache() -> Path:
    if not _CACHE:
        _CACHE.append(Path(tempfile.mkdtemp(prefix="harness-handin-cache-")))
    return _CACHE[0]


def harness(*args, cwd=ROOT, env=None, timeout=300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "harness", *map(str, args)],
        capture_output=True,
        text=True,
        cwd=cwd,
        env={**os.environ, "XDG_CACHE_HOME": str(user_cache()), **(env or {})},
        timeout=timeout,
    )


def framework_args() -> list[str]:
    return ["--framework", str(FRAMEWORK_DIR)]


def mistake(name: str) -> dict:
    """The one mistake a planted hand-in's labels name (check, code, file, line(s))."""
    (found,) = [f for f in LABELS[name]["finding"] if f.get("severity") == "mistake"]
    return found
