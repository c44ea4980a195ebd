"""The grading child (``python -m harness.batch.child``): it sets its memory limit, then grades the
tasks the parent sends until told to quit."""

from __future__ import annotations

import importlib
import os
import signal
import sys
import traceback

from harness.batch.messages import receive, send
from harness.batch.stop import disk_full
from harness.batch.task import (
    DEFAULT_CHECKER,
    DEFAULT_MEMORY_LIMIT,
    get_checker,
    grade_task,
    release_checkers,
    verdict,
)
from harness.errors import EnvironmentProblem


def set_memory_limit(limit: int | None) -> None:
    if not limit:
        return
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard if hard != resource.RLIM_INFINITY else limit))


def _die_with_parent(signal_number: int = signal.SIGKILL) -> None:
    """Linux: SIGKILL this child when the parent dies (a killed batch leaves no hung shader);
    ``signal_number`` 0: no longer."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal_number, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if not signal_number:
        return
    expected = os.environ.get("HARNESS_PARENT_PID")
    if expected and os.getppid() != int(expected):  # the parent died before prctl
        os._exit(1)


def _quick_exit() -> None:
    """Release the GL contexts (Mesa finishes writing its shader cache), then end without
    Python's teardown of numpy, OpenCV and GL modules: about 0.1 s the parent would wait for.
    Told to quit, the child no longer dies with its parent, which need not wait for this
    (:meth:`harness.batch.process.WorkerProcess.leave`); an alarm ends it should the driver hang."""
    _die_with_parent(signal_number=0)
    signal.alarm(30)
    release_checkers()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def _preload() -> None:
    """Import the Checker's modules (numpy, OpenCV, moderngl; no GL is loaded) before the
    options arrive, in a child started before its parent read its own command line
    (``$HARNESS_CHILD_PRELOAD``, :func:`harness.batch.process.start_early`). A failure here is
    met again, and reported, when the Checker is made."""
    if not os.environ.get("HARNESS_CHILD_PRELOAD"):
        return
    try:
        importlib.import_module(DEFAULT_CHECKER.partition(":")[0])
    except Exception:
        pass


def child_main() -> int:
    """``python -m harness.batch.child``: answer tasks from the parent until told to quit."""
    _die_with_parent()
    out_fd = os.dup(1)
    os.dup2(2, 1)  # stray prints (libraries, drivers) go to stderr, not into the protocol
    sys.stdout = os.fdopen(1, "w", buffering=1)
    in_fd = 0
    _preload()
    init, _ = receive(in_fd)
    if not init:
        return 0
    options = init["options"]
    set_memory_limit(options.get("memory_limit", DEFAULT_MEMORY_LIMIT))
    try:
        if options.get("prewarm", True):
            get_checker(options)
        send(out_fd, {"op": "ready", "pid": os.getpid()})
    except MemoryError:
        send(
            out_fd,
            {
                "op": "init-error",
                "error": f"out of memory while creating the checker (memory limit {options.get('memory_limit')} bytes)",
            },
        )
        return 1
    except EnvironmentProblem as e:  # what the machine lacks, in one line: no traceback
        send(out_fd, {"op": "init-error", "error": str(e), "environment": True})
        return 1
    except BaseException:
        send(out_fd, {"op": "init-error", "error": traceback.format_exc()})
        return 1
    while True:
        msg, _ = receive(in_fd)
        if msg is None or msg.get("op") == "quit":
            _quick_exit()
        try:
            res = grade_task(msg["student"], msg["entry"], options)
        except MemoryError:
            send(out_fd, {"op": "oom"})
            return 1  # the process may be in a bad state: let the parent start a fresh one
        except Exception as e:  # its scratch folder could not be made (a full disk): a verdict
            why = f"{type(e).__name__}: {e}"
            res = {
                "student": msg["student"],
                "result": verdict("error", "harness", f"the grading process failed: {why}", options),
                "notes": [traceback.format_exc()],
                "report_files": None,
                "timings": {},
                "disk_full": f"the scratch folder for {msg['student']}" if disk_full(e) else None,
            }
        send(out_fd, {"op": "result", "data": res})


if __name__ == "__main__":
    raise SystemExit(child_main())
