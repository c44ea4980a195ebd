"""The parent's handle on one grading child, and the dask task that runs in one.

:class:`WorkerProcess` starts ``python -m harness.batch.child``, which sets its own memory limit
(RLIMIT_AS) before loading GL, then answers tasks sent over a pipe. A task that runs past its
wall-clock timeout gets the child's whole process group killed (SIGKILL), a child that dies
(driver crash, out of memory) is noticed by its pipe closing; either way the verdict is
``timeout`` or ``crashed`` with the reason, and a fresh child is started for the next
submission.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path
from typing import Any

from harness.batch.deadline import TaskClock
from harness.batch.messages import receive, send
from harness.batch.task import DEFAULT_MEMORY_LIMIT, verdict
from harness.cachedir import mesa_cache_dir


class WorkerError(RuntimeError):
    """A worker could not be started: a harness failure (exit 3), not a student's."""


class WorkerProcess:
    """One long-lived grading child, restarted after a timeout or a crash."""

    def __init__(
        self,
        options: dict[str, Any],
        log_path: str | Path | None = None,
        startup_timeout: float = 300.0,
        name: str = "worker",
    ):
        self.options = dict(options)
        self.log_path = Path(log_path) if log_path else None
        self.startup_timeout = startup_timeout
        self.name = name
        self.proc: subprocess.Popen | None = None
        self.starts = 0
        self._log = None
        self._ready = False  # the running child has said "ready"
        self._quitting = False  # ... and has been told to quit
        self._told = False  # ... and has been sent its options
        # kill() and _forget() run in the worker's thread and, when the batch is interrupted, in
        # the main thread at the same time: one at a time, each on the child it found
        self._lock = threading.RLock()

    # -- lifecycle
    def start(self) -> None:
        """A running child that has created its Checker (when options["prewarm"]) and is ready."""
        self.spawn()  # a child not running is started, one not yet told its options is told
        if not self._ready:
            self._await_ready()

    def spawn(self) -> None:
        """Start the child and send it its options, without waiting for it: a caller with work
        of its own (``harness check`` reading the suite) lets the child load GL meanwhile;
        :meth:`start` then waits."""
        if self.proc is None or self.proc.poll() is not None:
            self._popen()
        if not self._told:
            self._told = True
            p = self.proc
            try:
                if p is not None:
                    send(p.stdin.fileno(), {"op": "init", "options": self.options})
            except (OSError, ValueError):
                pass  # the child died (or was killed by another thread): noticed when it is waited for

    def _popen(self, early: bool = False) -> None:
        self.kill()
        self.starts += 1
        self._ready = self._quitting = self._told = False
        if self._log is None:
            self._log = open(self.log_path, "ab") if self.log_path else tempfile.TemporaryFile()
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env.setdefault("PYOPENGL_PLATFORM", "egl")
        env["HARNESS_PARENT_PID"] = str(os.getpid())
        if early:  # its options come later: it imports the Checker's modules meanwhile
            env["HARNESS_CHILD_PRELOAD"] = "1"
        else:
            env.pop("HARNESS_CHILD_PRELOAD", None)
        mesa = _mesa_cache(self.options)
        if mesa:
            env.setdefault("MESA_SHADER_CACHE_DIR", mesa)
        elif "MESA_SHADER_CACHE_DIR" not in env:
            env.setdefault("MESA_SHADER_CACHE_DISABLE", "true")
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "harness.batch.child"],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            stderr=self._log,
            env=env,
            start_new_session=True,
            close_fds=True,
        )

    def _await_ready(self) -> None:
        msg, why = self._recv(time.monotonic() + self.startup_timeout)
        if msg is None or msg.get("op") != "ready":
            detail = msg.get("error") if msg else why
            self.kill()
            if msg and msg.get("environment"):  # one line saying what to install: no driver warnings after it
                raise WorkerError(f"grading worker could not start: {detail}")
            raise WorkerError(f"grading worker could not start: {detail}\n{self._log_tail()}")
        self._ready = True

    def kill(self) -> None:
        with self._lock:
            self._kill()

    def _kill(self) -> None:
        p = self.proc
        if p is None:
            return
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                try:
                    p.kill()
                except ProcessLookupError:
                    pass
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        self._forget()

    def _forget(self) -> None:
        """Close this side's pipes and drop the child (ended, or ending on its own)."""
        with self._lock:
            p, self.proc = self.proc, None
            self._ready = self._quitting = False
        if p is None:  # dropped already (by the other thread)
            return
        for s in (p.stdin, p.stdout):
            try:
                if s is not None:
                    s.close()
            except OSError:
                pass

    def quit(self) -> None:
        """Tell the child to exit, without waiting: it exits (Python's and Mesa's clean-up, about
        0.1 s) while the caller writes its outputs; :meth:`close` then waits for it."""
        p = self.proc
        if p is not None and p.poll() is None and not self._quitting:
            self._quitting = True
            try:
                send(p.stdin.fileno(), {"op": "quit"})
            except (OSError, ValueError):
                pass

    def leave(self) -> None:
        """Like :meth:`close`, for a child told to :meth:`quit`, without waiting for its exit
        (its GL teardown, 40-70 ms of a one-shot ``harness check``): told to quit, it no longer
        dies with this process and ends on its own (:func:`harness.batch.child._quick_exit`)."""
        p = self.proc
        if p is None or p.poll() is not None or not self._quitting:
            self.close()
            return
        self._forget()
        if self._log is not None:
            self._log.close()
            self._log = None

    def close(self) -> None:
        p = self.proc
        if p is not None and p.poll() is None:
            self.quit()
            try:
                p.wait(timeout=5)
            except subprocess.TimeoutExpired:
                pass
        self.kill()
        if self._log is not None:
            self._log.close()
            self._log = None

    # -- one task
    def run(self, student: str, entry: dict[str, Any], timeout: float) -> dict[str, Any]:
        """Grade in the child; timeouts and crashes come back as verdict dicts, never raise.

        Raises WorkerError only when no child can be started at all.
        """
        self.start()
        proc = self.proc  # this child, even if another thread kills and drops it meanwhile
        if proc is None:
            raise WorkerError("grading worker stopped before its task (the batch is ending)")
        log_mark = self._log.tell() if self._log else 0
        t0 = time.monotonic()
        clock = TaskClock(timeout, proc.pid, t0)  # counts the child's own time only (deadline.py)
        try:
            send(proc.stdin.fileno(), {"op": "grade", "student": student, "entry": entry})
        except (OSError, ValueError):
            pass  # the child died (its pipe closed, or closed by a kill): noticed below
        try:
            msg, why = receive(proc.stdout.fileno(), clock)
        except (OSError, ValueError):
            msg, why = None, "exited"
        elapsed = time.monotonic() - t0
        timings = {"total_s": round(elapsed, 4), "pid": proc.pid}
        if msg is not None and msg.get("op") == "result":
            return msg["data"]
        if why == "timeout":
            self.kill()
            if clock.outcome == "busy":
                doc = verdict(
                    "error",
                    "harness",
                    f"the machine was too busy (or the grader stopped) to grade this: in "
                    f"{clock.running():.0f} s the grading used {clock.cpu or 0:.1f} s of CPU, less than "
                    f"the {timeout:g} s time-out, so nothing is the student's; grade it again "
                    "(harness grade --resume, or harness check)",
                    self.options,
                )
            else:
                doc = verdict(
                    "timeout",
                    "timeout",
                    f"grading did not finish within {timeout:g} s and was stopped: a shader that "
                    "runs (or compiles) for too long, e.g. an endless or very heavy loop",
                    self.options,
                )
            return {"student": student, "result": doc, "notes": [], "report_files": None, "timings": timings}
        # the child died
        code = None
        try:
            code = proc.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        tail = self._log_tail(log_mark)
        self.kill()
        if msg is not None and msg.get("op") == "oom":
            reason = (
                f"the grading process ran out of memory (limit "
                f"{self.options.get('memory_limit', DEFAULT_MEMORY_LIMIT) / 2**30:.1f} GiB)"
            )
        elif code is not None and code < 0:
            try:
                signame = signal.Signals(-code).name
            except ValueError:
                signame = f"signal {-code}"
            reason = f"the grading process was killed by {signame}"
            if -code == signal.SIGSEGV:
                reason += " (a driver or compiler crash, or running out of memory)"
        else:
            reason = f"the grading process exited unexpectedly (exit status {code})"
        if tail.strip():
            reason += "; last output: " + tail.strip()[-600:]
        doc = verdict("crashed", "crashed", reason, self.options)
        return {"student": student, "result": doc, "notes": [], "report_files": None, "timings": timings}

    # -- plumbing
    def _recv(self, deadline: float) -> tuple[Any, str]:
        p = self.proc
        if p is None:
            return None, "not running"
        try:
            return receive(p.stdout.fileno(), deadline)
        except (OSError, ValueError):  # its pipe closed by a kill in another thread
            return None, "exited"

    def _log_tail(self, mark: int = 0) -> str:
        if self._log is None:
            return ""
        try:
            self._log.flush()
            self._log.seek(max(mark, 0))
            data = self._log.read()[-4000:]
            self._log.seek(0, os.SEEK_END)
            return data.decode("utf-8", "replace")
        except (OSError, ValueError):
            return ""


_early: list[WorkerProcess] = []


def start_early(options: dict[str, Any], name: str = "check", count: int = 1) -> None:
    """Start ``count`` grading children before the caller knows its options (``harness check``
    and ``harness grade``, before they read their command line): each imports numpy, OpenCV
    and moderngl meanwhile, which it does before it reads its options, and waits for them only
    to set its memory limit and load GL. ``options`` are those the child's environment depends
    on (``scratch``, where Mesa's cache goes if the user's cannot be written). Starting it after
    the command line was read put about 90 ms more before a check's first step, 0.1-0.2 s before
    a batch's. The caller takes them with :func:`take_early` or ends them with
    :func:`discard_early`."""
    discard_early()
    for _ in range(count):
        wp = WorkerProcess(options, name=name)
        wp._popen(early=True)
        _early.append(wp)


def take_early(options: dict[str, Any]) -> WorkerProcess | None:
    """A child :func:`start_early` started, to be sent ``options`` by its ``spawn()``; None if
    there is none left, or if its environment is not what these options make (then none is)."""
    if _early and _mesa_cache(_early[0].options) != _mesa_cache(options):
        discard_early()
    if not _early:
        return None
    wp = _early.pop(0)
    wp.options = dict(options)
    return wp


def discard_early() -> None:
    """End the children :func:`start_early` started that nobody took (a usage error, ``--help``,
    fewer submissions than jobs)."""
    while _early:
        wp = _early.pop()
        wp.kill()
        wp.close()


def _mesa_cache(options: dict[str, Any]) -> str | None:
    """Where the child's Mesa keeps compiled shaders, never ~/.cache/mesa_shader_cache: the
    harness's own cache on the machine the child runs on (:func:`~harness.cachedir.mesa_cache_dir`,
    shared by ``check`` and ``grade``), else, where that cannot be written, inside
    ``options["scratch"]`` (the batch's output folder).

    llvmpipe compiles each program at its first draw: a check draws 6 programs (8 failing: the
    fragment stage's probes), about 40 ms of CPU per submission without a cache (80-100 ms with
    LLVM's optimization passes). A batch rerun, a resumed one and a student's check of what a TA
    grades meet those programs again; inside scratch they were compiled afresh by every run."""
    if _writable_dir(mesa_cache_dir()):
        return str(mesa_cache_dir())
    if options.get("scratch"):
        scratch = Path(options["scratch"]) / "mesa-shader-cache"
        if _writable_dir(scratch.parent) and _has_room(scratch.parent):
            return str(scratch)
    return None  # no room anywhere: the child runs with Mesa's cache off (MESA_SHADER_CACHE_DISABLE)


# Mesa maps its cache's index (1.3 MB) into memory and grows it as it writes: on a file system
# with no room left a write through the mapping is SIGBUS, and the grading child (or the
# pyrender child it starts) dies, a correct pair "crashed". Measured on a full 64 KiB tmpfs as
# the cache: the pyrender child killed by SIGBUS. A check adds a few MB of compiled programs at
# most; 64 MiB free is room for them and the index many times over.
MESA_CACHE_ROOM = 64 * 2**20


def _writable_dir(path: Path) -> bool:
    """Mesa makes only the last folder of the path, and caches nothing where it cannot write;
    a folder on a (nearly) full file system is not used either (:data:`MESA_CACHE_ROOM`)."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError:
        return False
    return os.access(path, os.W_OK | os.X_OK) and _has_room(path)


def _has_room(path: Path) -> bool:
    try:
        st = os.statvfs(path)
    except (OSError, AttributeError):
        return True  # cannot tell: as before
    return st.f_bavail * st.f_frsize >= MESA_CACHE_ROOM


_LOCAL = threading.local()


def run_isolated_task(student: str, entry: dict[str, Any], options: dict[str, Any], timeout: float) -> dict[str, Any]:
    """:func:`grade_task` in a long-lived child of this process, with the same timeout,
    memory limit and crash handling as a local batch: the task a dask worker runs."""
    # one child per thread: a child dies with the thread that started it (PR_SET_PDEATHSIG)
    key = repr(sorted((k, repr(v)) for k, v in options.items()))
    children = getattr(_LOCAL, "children", None)
    if children is None:
        children = _LOCAL.children = {}
    wp = children.get(key)
    if wp is None:
        for old in children.values():
            old.close()
        children.clear()
        wp = children[key] = WorkerProcess(options, name="dask-child")
    return wp.run(student, entry, timeout)
