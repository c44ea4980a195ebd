"""Runs a built hand-in headless in the sandbox and loads what the recorder wrote.

The program runs a fixed number of frames (the headless layer's run loop: resize(w, h) first,
the harness's resizes before the frames they name, the clock one ``dt`` further each frame), in
bubblewrap with the recording folder its only writable one. Whatever the program does, a
Recording comes back: ``outcome`` "exited" (its own exit status), "crashed" (a signal: the trace
is its backtrace, the student's lines named), "timeout" (a frame that never returned), "killed"
(a resource limit), or "no-sandbox" (none could be made and the course did not allow running
without: the harness's refusal, never the student's failure).
"""

from __future__ import annotations

import json
import os
import re
import signal as _signal
import subprocess
from pathlib import Path

from harness.errors import EnvironmentProblem
from harness.host.build import BuildResult, shown_path
from harness.host.recording import Recording, load
from harness.host.sandbox import BWRAP, NO_SANDBOX, SETTINGS, Limits, available, run_sandboxed

_HARNESS_FAILURE = 97  # headless.cpp's _exit when EGL itself fails: the machine's problem
_FRAME = re.compile(r"^(?P<obj>[^\s(]+)\((?P<sym>[^)]*)\)\s*\[(?P<addr>0x[0-9a-f]+)\]$", re.M)


def _env(
    out: Path, build: BuildResult, frames: int, size: tuple[int, int], resize, dt: float, files: Path
) -> dict[str, str]:
    env = {
        "PATH": os.environ.get("PATH", "/usr/bin:/bin"),
        "HOME": "/tmp",
        "XDG_CACHE_HOME": "/tmp",
        "LANG": "C.UTF-8",
        "HARNESS_OUT": str(out),
        "HARNESS_FRAMES": str(frames),
        "HARNESS_SIZE": f"{size[0]}x{size[1]}",
        "HARNESS_RESIZES": ",".join(f"{f}:{w}x{h}" for f, (w, h) in resize),
        "HARNESS_DT": repr(float(dt)),
        "HARNESS_TREE": str(build.tree),
        "HARNESS_FILES": str(files),
        # llvmpipe whatever the machine has: the frames must not depend on a GPU (the
        # unsandboxed fallback still sees /dev/dri); no shader cache: the root is read-only.
        "LIBGL_ALWAYS_SOFTWARE": "1",
        "GALLIUM_DRIVER": "llvmpipe",
        "MESA_SHADER_CACHE_DISABLE": "true",
        "EGL_PLATFORM": "surfaceless",
    }
    for keep in ("LP_NUM_THREADS",):
        if keep in os.environ:
            env[keep] = os.environ[keep]
    return env


def symbolize(stderr: str, exe: Path, build: BuildResult) -> str:
    """The backtrace's frames in the program, as file:line and function (addr2line)."""
    frames = [(m["obj"], m["sym"]) for m in _FRAME.finditer(stderr) if Path(m["obj"]).name == exe.name]
    offsets = [sym.rsplit("+", 1)[-1] for _, sym in frames if "+0x" in sym and not sym.split("+")[0]]
    if not offsets:
        return ""
    try:
        p = subprocess.run(
            ["addr2line", "-f", "-C", "-e", str(exe), *offsets], capture_output=True, text=True, timeout=20
        )
    except (OSError, subprocess.SubprocessError):
        return ""
    lines = p.stdout.splitlines()
    out = []
    fw = Path(os.path.realpath(build.tree / "source/framework")).parent.parent if build.tree else Path("/")
    for fn, loc in zip(lines[0::2], lines[1::2]):
        if loc.startswith("??"):
            continue
        path, _, line = loc.partition(":")
        shown = shown_path(path, build.tree, fw) if build.tree else path
        out.append(f"  at {shown}:{line.split(' ')[0]} in {fn}")
    return "\n".join(out)


def _signal_of(code: int | None, sandboxed: bool) -> int | None:
    """The signal that ended the program: Popen's negative code, or bwrap's 128 + signal (it
    hands on its child's death so; an exit(139) of the program's own reads the same)."""
    if code is None:
        return None
    if code < 0:
        return -code
    if sandboxed and code > 128 and (code - 128) in _signal.Signals._value2member_map_:
        return code - 128
    return None


def run_program(
    build: BuildResult,
    out: Path,
    *,
    frames: int = 4,
    size: tuple[int, int] = (800, 600),
    # to ANOTHER aspect (4:3 -> 1:1): a P that keeps the first window's aspect only shows so (the
    # stale-projection hand-in); 640x480 kept 4:3 and could not tell it from a right P
    resize: tuple[tuple[int, tuple[int, int]], ...] = ((2, (600, 600)),),
    dt: float = 1 / 60,
    timeout: float = 10.0,
    limits: Limits | None = None,
    sandbox: str = BWRAP,
) -> Recording:
    """The built program run once into the fresh folder ``out``; never raises for the student's
    faults. ``sandbox`` is the course's setting (:data:`harness.host.sandbox.SETTINGS`)."""
    if sandbox not in SETTINGS:
        raise ValueError(f"sandbox setting {sandbox!r}: use one of {', '.join(SETTINGS)}")
    if not build.ok or build.exe is None or build.tree is None:
        raise ValueError("run_program needs a hand-in that built")
    limits = limits or Limits()
    out = Path(out)
    out.mkdir(parents=True, exist_ok=False)
    if sandbox == BWRAP and not available().ok:
        why = available().why + f'; the course may allow running without one: sandbox = "{NO_SANDBOX}"'
        (out / "run.json").write_text(json.dumps({"outcome": "no-sandbox", "trace": why, "time_step": dt}))
        return load(out)
    work = build.exe.parent
    files = work / "files.txt"
    files.write_text("".join(f"{f}\n" for f in build.handin_files), encoding="utf-8")
    # the rtg root: hand-ins name their files from it ("assets/shaders/task3/task3.vert", as
    # they are run under the framework's own x11 layer); any other spelling fopen maps, reported
    cwd = build.tree
    done = run_sandboxed(
        [str(build.exe)], cwd, out, limits, timeout,
        env=_env(out, build, frames, size, resize, dt, files), readable=[work], setting=sandbox,
    )  # fmt: skip
    run: dict = {"time_step": dt, "stdout": done.stdout[-4000:], "wall": round(done.wall, 3)}
    trace = done.stderr
    code = done.returncode
    if sandbox == NO_SANDBOX:
        run["notes"] = ["ran without a sandbox, as the course's setting allows"]
    if done.timed_out:
        run.update(outcome="timeout", exit_status=None, signal=None)
        where = symbolize(done.stderr, build.exe, build)  # the backtrace it was asked for
        trace += (
            "\n" + where if where else ""
        ) + f"\n*** harness: no answer within {timeout:g} s (a frame that never returns?)"
    elif code is not None and code == _HARNESS_FAILURE and "harness:" in done.stderr:
        raise EnvironmentProblem("the headless GL layer failed: " + done.stderr.strip().splitlines()[-1])
    else:
        sig = _signal_of(code, done.sandboxed)
        if sig is not None:
            name = _signal.Signals(sig).name if sig in _signal.Signals._value2member_map_ else str(sig)
            killed = sig in (_signal.SIGKILL, _signal.SIGXCPU, _signal.SIGXFSZ)
            run.update(outcome="killed" if killed else "crashed", exit_status=None, signal=name)
            where = symbolize(done.stderr, build.exe, build)
            if where:
                trace += "\n" + where
            if killed:
                trace += f"\n*** harness: stopped by {name} (a resource limit: memory, CPU time or file size)"
        else:
            run.update(outcome="exited", exit_status=code, signal=None)
    run["trace"] = trace[-8000:]
    (out / "run.json").write_text(json.dumps(run))
    return load(out)
