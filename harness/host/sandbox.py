"""Running the student's program where it can do no harm: bubblewrap and resource limits.

bubblewrap (``bwrap``): every namespace unshared (no network, own PIDs), the root bound
read-only, a fresh /dev without /dev/dri (llvmpipe needs no device), a private /tmp, one
writable folder (the recording), a new session, and death with its parent. Resource limits
(setrlimit in the child before bwrap starts, inherited by the program): address space, CPU
seconds, file size, processes. stdin is /dev/null; a wall-clock timeout kills the whole process
group.

Where user namespaces are missing (a container: Gradescope's included), bwrap cannot run:
:func:`available` says why, and the run is refused unless the course's setting ``sandbox``
names the fallback :data:`NO_SANDBOX` (resource limits and the timeout only).
"""

from __future__ import annotations

import os
import resource
import shutil
import signal
import subprocess
import time
from dataclasses import dataclass
from functools import cache
from pathlib import Path

BWRAP = "bwrap"
NO_SANDBOX = "none-i-accept-the-risk"
SETTINGS = (BWRAP, NO_SANDBOX)
# after the timeout, how long a program asked for its backtrace (SIGABRT) may take to write it
# and die (measured 0.05 s for the hangs hand-in; addr2line runs afterwards, outside)
_BACKTRACE_WAIT = 1.0
_TAIL = 16384  # bytes of stdout/stderr kept: the trace up to a crash is at the end


@dataclass(frozen=True)
class Availability:
    ok: bool
    why: str


@dataclass(frozen=True)
class Limits:
    # llvmpipe maps LLVM and a thread per core: a triangle needs about 600 MiB of address space;
    # 4 GiB leaves room for any hand-in of the task and stops one that allocates without end.
    address_space: int = 4 * 2**30
    cpu_seconds: int = 30
    file_size: int = 256 * 2**20  # the largest file the program may write (a frame is 2 MB)
    processes: int = 256  # threads count: llvmpipe starts one per core


@dataclass(frozen=True)
class Completed:
    returncode: int | None  # None where it was killed for the timeout
    stdout: str
    stderr: str
    timed_out: bool
    wall: float
    sandboxed: bool


@cache
def available() -> Availability:
    """Whether bubblewrap can make a sandbox on this machine (tried once per process)."""
    exe = shutil.which(BWRAP)
    if exe is None:
        return Availability(False, "bubblewrap (bwrap) is not installed: scripts/system-packages.sh --host installs it")
    try:
        p = subprocess.run(
            [exe, "--unshare-all", "--ro-bind", "/", "/", "--dev", "/dev", "--proc", "/proc", "true"],
            capture_output=True, text=True, timeout=20, stdin=subprocess.DEVNULL,
        )  # fmt: skip
    except (OSError, subprocess.SubprocessError) as e:
        return Availability(False, f"bubblewrap cannot run: {e}")
    if p.returncode != 0:
        why = (p.stderr.strip().splitlines() or ["no message"])[-1]
        return Availability(
            False,
            f"bubblewrap cannot make a sandbox here ({why}): user namespaces are missing, as in many containers",
        )
    return Availability(True, "bubblewrap")


def bwrap_argv(argv: list[str], workdir: Path, writable: Path, readable: list[Path]) -> list[str]:
    out = [
        BWRAP, "--unshare-all", "--die-with-parent", "--new-session",
        "--ro-bind", "/", "/", "--dev", "/dev", "--proc", "/proc", "--tmpfs", "/tmp", "--tmpfs", "/dev/shm",
    ]  # fmt: skip
    for p in readable:
        out += ["--ro-bind", str(p), str(p)]
    out += ["--bind", str(writable), str(writable), "--chdir", str(workdir), "--", *argv]
    return out


def _tasks_of_user() -> int:
    """Tasks (threads) this user runs now: RLIMIT_NPROC counts them all, not the sandbox's alone."""
    uid, n = os.getuid(), 0
    for entry in os.scandir("/proc"):
        if entry.name.isdigit():
            try:
                if entry.stat().st_uid == uid:
                    n += len(os.listdir(f"/proc/{entry.name}/task"))
            except OSError:
                continue
    return n


def _limit(limits: Limits):
    nproc = limits.processes + (_tasks_of_user() if os.getuid() != 0 else 0)

    def apply() -> None:
        for what, value in (
            (resource.RLIMIT_AS, limits.address_space),
            (resource.RLIMIT_CPU, limits.cpu_seconds),
            (resource.RLIMIT_FSIZE, limits.file_size),
            (resource.RLIMIT_NPROC, nproc),
            (resource.RLIMIT_CORE, 0),
        ):
            soft, hard = resource.getrlimit(what)
            v = value if hard == resource.RLIM_INFINITY else min(value, hard)
            resource.setrlimit(what, (v, v))

    return apply


def _tail(path: Path) -> str:
    with open(path, "rb") as f:
        f.seek(0, os.SEEK_END)
        size = f.tell()
        f.seek(max(0, size - _TAIL))
        return f.read().decode("utf-8", errors="replace")


def run_sandboxed(
    argv: list[str],
    workdir: Path,
    writable: Path,
    limits: Limits | None = None,
    timeout: float = 10.0,
    *,
    env: dict[str, str] | None = None,
    readable: list[Path] = (),
    setting: str = BWRAP,
) -> Completed:
    """Runs ``argv`` with ``workdir`` as its folder and ``writable`` its only writable one.
    ``setting`` is the course's: :data:`BWRAP` (refused with RuntimeError where unavailable: the
    caller checks :func:`available` first) or :data:`NO_SANDBOX`."""
    limits = limits or Limits()
    sandboxed = setting != NO_SANDBOX
    if sandboxed:
        if not available().ok:
            raise RuntimeError(available().why)
        cmd = bwrap_argv(argv, Path(workdir), Path(writable), list(readable))
    else:
        cmd = list(argv)
    logs = Path(writable).parent
    out_path, err_path = logs / "stdout.txt", logs / "stderr.txt"
    t0 = time.perf_counter()
    with open(out_path, "wb") as out, open(err_path, "wb") as err:
        proc = subprocess.Popen(
            cmd, cwd=workdir, stdin=subprocess.DEVNULL, stdout=out, stderr=err, env=env,
            start_new_session=True, preexec_fn=_limit(limits),
        )  # fmt: skip
        timed_out = False
        try:
            proc.wait(timeout=timeout)
        except subprocess.TimeoutExpired:
            timed_out = True
            if _backtrace(Path(argv[0])):  # the trace up to the frame that never returned
                try:
                    proc.wait(timeout=_BACKTRACE_WAIT)
                except subprocess.TimeoutExpired:
                    pass
        finally:
            try:
                os.killpg(proc.pid, signal.SIGKILL)  # its group: whatever it started goes with it
            except ProcessLookupError:
                pass
            proc.wait()
        _wait_gone(Path(argv[0]))
    return Completed(
        None if timed_out else proc.returncode,
        _tail(out_path),
        _tail(err_path),
        timed_out,
        time.perf_counter() - t0,
        sandboxed,
    )


def _running(exe: Path) -> list[int]:
    """Live processes (not zombies) whose executable is ``exe``: the program's own forks."""
    want = os.path.realpath(exe)
    out = []
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            if os.readlink(p / "exe") != want:
                continue
            state = (p / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if state not in ("Z", "X"):
            out.append(int(p.name))
    return out


def _wait_gone(exe: Path, grace: float = 2.0) -> None:
    """The run ends when the program's last fork has: the PID namespace's end kills them, but
    the kernel takes its time (up to 0.25 s measured for 256 sleeping forks on 2 cores, 190 of
    them still alive as bwrap returned); what is left after ``grace`` seconds (a fork outside any
    namespace, the fallback without a sandbox) is killed here."""
    deadline = time.monotonic() + grace
    left = _running(exe)
    while left and time.monotonic() < deadline:
        time.sleep(0.02)
        left = _running(exe)
    for pid in left:
        try:
            os.kill(pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass


def _backtrace(exe: Path) -> bool:
    """SIGABRT to the main thread of the program that timed out (the oldest process running
    ``exe``; a process-directed signal may land in a driver thread): the harness's headless
    layer prints its backtrace on it. False where there is none to ask."""
    running = sorted(_running(exe))
    if not running:
        return False
    try:
        import ctypes

        tgkill = ctypes.CDLL(None, use_errno=True).tgkill
    except (OSError, AttributeError):
        return False
    return tgkill(running[0], running[0], signal.SIGABRT) == 0
