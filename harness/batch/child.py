"""The grading child (``python -m harness.batch.child``): it sets its memory limit, then grades the
tasks the parent sends until told to quit."""

from __future__ import annotations

import os
import signal
import sys
import traceback

from harness.batch.messages import receive, send
from harness.batch.task import DEFAULT_MEMORY_LIMIT, get_checker, grade_task, release_checkers


def set_memory_limit(limit: int | None) -> None:
    if not limit:
        return
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard if hard != resource.RLIM_INFINITY else limit))


def _die_with_parent() -> None:
    """Linux: SIGKILL this child when the parent dies (a killed batch leaves no hung shader)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    expected = os.environ.get("HARNESS_PARENT_PID")
    if expected and os.getppid() != int(expected):  # the parent died before prctl
        os._exit(1)


def _quick_exit() -> None:
    """Release the GL contexts (Mesa finishes writing its shader cache), then end without
    Python's teardown of numpy, OpenCV and GL modules: about 0.1 s the parent would wait for."""
    release_checkers()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)


def child_main() -> int:
    """``python -m harness.batch.child``: answer tasks from the parent until told to quit."""
    _die_with_parent()
    out_fd = os.dup(1)
    os.dup2(2, 1)  # stray prints (libraries, drivers) go to stderr, not into the protocol
    sys.stdout = os.fdopen(1, "w", buffering=1)
    in_fd = 0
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
    except BaseException:
        send(out_fd, {"op": "init-error", "error": traceback.format_exc()})
        return 1
    while True:
        msg, _ = receive(in_fd)
        if msg is None or msg.get("op") == "quit":
            _quick_exit()
        try:
            res = grade_task(msg["student"], msg["entry"], options)
            send(out_fd, {"op": "result", "data": res})
        except MemoryError:
            send(out_fd, {"op": "oom"})
            return 1  # the process may be in a bad state: let the parent start a fresh one


if __name__ == "__main__":
    raise SystemExit(child_main())
