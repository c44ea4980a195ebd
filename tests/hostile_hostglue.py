"""Hostile inputs of issue 23's new option (``--framework``, ``--sandbox`` and the course setting
``$HARNESS_FRAMEWORK``/``$HARNESS_SANDBOX``): not a folder, a device, a FIFO, a loop of links, a name
past the limit, a framework with a part missing or a part that is no file, an output inside the
framework; hand-ins with a framework that are no C++ hand-in or change the framework's own files.

``USAGE``: exit 2 naming the option (or variable) and what to give, before anything is graded.
``RUNS``: a whole `harness check` with a framework: the student's failure (exit 1), never a traceback.
"""

from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

from host_helpers import find_framework
from hostile_corpus import REF_ARGS, Run, Usage

ROOT = Path(__file__).resolve().parent.parent
# the course framework (test data beside the repository, found as every host test finds it); the
# cases that need it skip where it is absent
FRAMEWORK = find_framework() or ROOT.parent / "shared" / "course" / "rtg-2016"
CORRECT = ROOT / "tests" / "handins" / "correct-files"
HANDIN = str(CORRECT)


def _fw(make) -> callable:
    """argv of `check HANDIN --framework <what make(d) returns>`."""

    def argv(d: Path) -> list[str]:
        return ["check", HANDIN, "--framework", str(make(d))]

    return argv


def _fifo(d: Path) -> Path:
    os.mkfifo(d / "fw")
    return d / "fw"


def _loop(d: Path) -> Path:
    (d / "a").symlink_to(d / "b")
    (d / "b").symlink_to(d / "a")
    return d / "a"


def _partial(drop: str, fifo: bool = False):
    """A framework folder of links into the real one, with ``drop`` absent (or a FIFO)."""

    def make(d: Path) -> Path:
        top = d / "fw"
        for sub in ("source", "build"):
            shutil.copytree(FRAMEWORK / sub, top / sub, symlinks=True, copy_function=os.symlink)
        for folder, _, _ in os.walk(top):  # copytree copies the folders' modes: a read-only framework's too
            os.chmod(folder, 0o755)
        (top / drop).unlink()
        if fifo:
            os.mkfifo(top / drop)
        return top

    return make


def _env(**env):
    return lambda d, cmd, base: __import__("subprocess").run(
        cmd, cwd=d, env={**base, **env}, capture_output=True, text=True, timeout=300
    )


USAGE: list[Usage] = [
    Usage("framework absent", _fw(lambda d: d / "absent"), "no such folder"),
    Usage(
        "framework a file", _fw(lambda d: (d / "fw.zip").write_bytes(b"PK") and d / "fw.zip"), "a file, not a folder"
    ),
    Usage("framework /dev/null", _fw(lambda d: "/dev/null"), "not a folder"),
    Usage("framework FIFO", _fw(_fifo), "not a folder"),
    Usage("framework link loop", _fw(_loop), "--framework"),
    Usage("framework name too long", _fw(lambda d: d / ("x" * 5000)), "choose a shorter path"),
    Usage("framework NUL byte", lambda d: ["check", HANDIN, "--framework", "fw\x01x"], "no such folder"),
    Usage("framework empty folder", _fw(lambda d: d), "missing; give the course framework's root"),
    Usage("framework of another course", _fw(lambda d: (d / "source").mkdir() or d), "BasicRenderer.h"),
    Usage(
        "framework without gl.h",
        _fw(_partial("build/dependencies/GL_platform_tools/source/x11/include/GL/gl.h")),
        "gl.h missing",
    ),  # fmt: skip
    Usage(
        "framework BasicRenderer.h a FIFO",
        _fw(_partial("source/framework/BasicRenderer.h", fifo=True)),
        "BasicRenderer.h missing",
    ),  # fmt: skip
    Usage("framework the hand-in itself", _fw(lambda d: CORRECT), "missing"),
    Usage(
        "grade framework absent",
        lambda d: ["grade", str(CORRECT.parent), "--out", str(d / "o"), "--framework", str(d / "absent")],
        "no such folder",
    ),  # fmt: skip
    Usage(
        "grade --out inside the framework",
        lambda d: ["grade", str(CORRECT.parent), "--out", str(FRAMEWORK / "out"), "--framework", str(FRAMEWORK)],
        "--framework",
    ),  # fmt: skip
    Usage(
        "grade --framework with --dask",
        lambda d: [
            "grade",
            str(CORRECT.parent),
            "--out",
            str(d / "o"),
            "--framework",
            str(FRAMEWORK),
            "--dask",
            "tcp://127.0.0.1:1",
        ],
        "--dask with --framework",
    ),  # fmt: skip
    Usage(
        "sandbox not a setting",
        lambda d: ["check", HANDIN, "--framework", str(FRAMEWORK), "--sandbox", "docker"],
        "invalid choice",
    ),  # fmt: skip
    Usage(
        "check --report inside the framework",
        lambda d: ["check", HANDIN, "--framework", str(FRAMEWORK), "--report", str(FRAMEWORK / "report")],
        "--framework",
    ),  # fmt: skip
]


def _stdout_json(check):
    def verify(d: Path, p) -> None:
        check(json.loads(p.stdout))

    return verify


def _no_rtg(d: Path) -> list[str]:
    sub = d / "only-shaders"
    sub.mkdir()
    for f in REF_ARGS:
        shutil.copy(f, sub)
    return ["check", str(sub), "--framework", str(FRAMEWORK), "--json"]


def _changes_framework(d: Path) -> list[str]:
    sub = d / "h"
    shutil.copytree(CORRECT, sub)
    header = sub / "rtg/source/framework/BasicRenderer.h"
    header.parent.mkdir(parents=True)
    header.write_text("#error this framework file was replaced by the hand-in\n")
    return ["check", str(sub), "--framework", str(FRAMEWORK), "--json"]


def _builds_failed(doc: dict) -> None:
    builds = next(c for c in doc["checks"] if c["id"] == "builds")
    assert doc["status"] == "failed" and not builds["passed"], doc["errors"]
    assert builds["diagnosis"]["code"] == "cpp-build-error"


RUNS: list[Run] = [
    Run("framework: a hand-in of shaders only, no rtg/", _no_rtg, (1,), verify=_stdout_json(_builds_failed)),
    Run(
        "framework: a hand-in replacing the framework's header",
        _changes_framework,
        (1,),
        verify=_stdout_json(_builds_failed),
    ),  # fmt: skip
    Run(
        "framework: the course setting names an absent folder",
        lambda d: ["check", HANDIN],
        (2,),
        "$HARNESS_FRAMEWORK",
        run=_env(HARNESS_FRAMEWORK="/nonexistent/rtg"),
    ),  # fmt: skip
    Run(
        "framework: a plain pair under the course setting is graded as today",
        lambda d: ["check", *REF_ARGS, "--json"],
        (0,),
        verify=_stdout_json(lambda doc: doc["max_score"] == 20 and "host" not in doc["stages"]),
        run=_env(HARNESS_FRAMEWORK=str(FRAMEWORK)),
    ),  # fmt: skip
]

if find_framework() is None:  # every case above needs the course framework: one skipped case says why

    def _absent(d: Path) -> list[str]:
        import pytest

        pytest.skip(
            "the course framework (rtg-2016) is not here: set RTG_FRAMEWORK or put it at ../shared/course/rtg-2016"
        )

    USAGE, RUNS = [], [Run("framework: the course framework is absent", _absent, (0,))]
