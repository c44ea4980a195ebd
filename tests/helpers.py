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

# A reference made on another machine (the bundle shipped in harness/data/references/, made where
# `make references` ran) against one rendered here: llvmpipe's code, and with it pyrender's float32
# values, depends on the CPU. Measured on an AMD EPYC (AVX-512) against the bundle of d24d1cb, all
# 40 renders, llvmpipe at 128 and 256 bits alike: pyrender's shade differs by at most 4.8e-7 (4 ulp
# of 1.0) on 8 % of the pixels, its depth by at most 1.2e-6, its coverage nowhere; the analytic ray
# cast (float64, one BLAS thread) not at all. The tolerance is 4x the largest difference, still
# 10,000x below the 0.02 shade threshold of a case (reference_scenes/task3.toml), so any change of
# the code that makes references fails it. Coverage must be equal: llvmpipe rasterizes in fixed point.
REFERENCE_ATOL = {"shade": 2e-6, "depth": 5e-6}


def _permissions_apply() -> bool:
    """Whether this process is refused a file it may not read: not as root with its capabilities
    (CI runs the permission tests again under setpriv without them: Makefile's DROP_CAPS)."""
    import tempfile

    with tempfile.NamedTemporaryFile() as f:
        os.chmod(f.name, 0)
        try:
            open(f.name, "rb").close()
        except PermissionError:
            return True
        return False


PERMISSIONS_APPLY = _permissions_apply()
NO_PERMISSIONS = "this process reads a chmod 000 file (root with CAP_DAC_OVERRIDE): `make test` runs it under setpriv"


def assert_same_reference(fresh, shipped, what: str = "") -> None:
    """A reference rendered here equals one made elsewhere within :data:`REFERENCE_ATOL`."""
    import numpy as np

    assert np.array_equal(fresh.coverage, shipped.coverage), f"{what}: coverage differs"
    for field, atol in REFERENCE_ATOL.items():
        a, b = getattr(fresh, field), getattr(shipped, field)
        assert a.dtype == b.dtype and a.shape == b.shape, (what, field, a.dtype, b.dtype, a.shape, b.shape)
        np.testing.assert_allclose(a, b, rtol=0, atol=atol, err_msg=f"{what}: {field}")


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
