"""The host stage (issue 23): the student's C++ built over the course's framework, run headless
in a sandbox, and recorded (what it drew, with which uniforms, buffers and state).

    framework   open and validate a framework folder (the course's, never the project's)
    recorder    the GL recorder's C++, generated from the framework's own GL/gl.h
    build       the hand-in's task3 over a scratch copy; the framework part cached
    sandbox     bubblewrap + resource limits + a wall-clock timeout
    run         run_program(build) -> Recording
    recording   the Recording dataclasses and load(folder), what the judge reads

:func:`run_handin` is the one entry the command line uses: build, then run.
"""

from __future__ import annotations

from pathlib import Path

from harness.host.build import BuildResult, build
from harness.host.framework import Framework
from harness.host.recording import Recording
from harness.host.run import run_program


def run_handin(
    handin_dir: Path,
    framework_dir: Path,
    work: Path,
    *,
    cache: Path | None = None,
    sandbox: str = "bwrap",
    **run_options,
) -> tuple[BuildResult, Recording | None]:
    """Builds the hand-in (an unpacked folder whose root holds ``rtg/``) over the framework and,
    where it built, runs it. The Recording is None only where it did not build. ``work`` is a
    fresh folder of the caller's (the scratch tree, the executable and the recording ``out/``)."""
    framework = Framework.open(framework_dir)
    result = build(Path(handin_dir), framework, Path(work), cache)
    if not result.ok:
        return result, None
    return result, run_program(result, Path(work) / "out", sandbox=sandbox, **run_options)
