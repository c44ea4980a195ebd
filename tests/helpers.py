"""Plain helpers shared by the tests (fixtures live in conftest.py)."""

from __future__ import annotations

import io
import os
import threading
import zipfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "shaders"


def pair(folder: Path):
    """The (vertex, fragment) ShaderSources of a shader pair folder."""
    from harness.submission.source import ShaderSource

    return (ShaderSource.from_file(next(folder.glob("*.vert"))), ShaderSource.from_file(next(folder.glob("*.frag"))))


def zip_bytes(files: dict[str, str | bytes]) -> bytes:
    """A ZIP archive in memory: archive name -> content."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as zf:
        for name, data in files.items():
            zf.writestr(name, data)
    return buf.getvalue()


@contextmanager
def fifo(path: Path) -> Iterator[Path]:
    """A FIFO at ``path``; a reader stuck opening it (the bug tested for) is let go after a few
    seconds with an end of file, so that a failing test fails instead of hanging the run."""
    path.parent.mkdir(parents=True, exist_ok=True)
    os.mkfifo(path)
    done = threading.Event()

    def unblock():
        while not done.wait(3):
            try:
                os.close(os.open(path, os.O_WRONLY | os.O_NONBLOCK))
            except OSError:
                pass  # no reader waiting

    t = threading.Thread(target=unblock, daemon=True)
    t.start()
    try:
        yield path
    finally:
        done.set()
        t.join()


def calibrated_capture(renderer, suite, checker, vertex, fragment, cases=None):
    """(binding, Capture) of a pair: roles assigned and ambiguous ones calibrated as the checker
    does, then the vertex stage captured over ``cases`` (default: every case of the suite)."""
    from harness.judge.calibration import calibrate
    from harness.judge.compare import StudentImage
    from harness.program.binding import assign_roles
    from harness.program.capture import capture
    from harness.program.compile import build_program
    from harness.program.introspect import inputs_of

    prog = build_program(renderer.ctx, vertex, fragment)
    try:
        binding = assign_roles(inputs_of(prog))
        if binding.ambiguous():

            def render(case, chosen):
                im = renderer.render(prog, binding, case, chosen)
                return StudentImage(im.colour, im.depth, im.coverage)

            calibrate(render, binding, [suite.case(c) for c in suite.calibration], checker.prepared("analytic"))
        return binding, capture(renderer, vertex, binding, suite.cases if cases is None else cases)
    finally:
        prog.release()
