"""Why a batch stops before its end, and how it stops: a signal (Ctrl-C, ``kill``) or a full disk.

Both end the batch the same way: the rows that landed stay in the store, every output is
written from them where the disk allows, and ``--resume`` grades the rest. SIGINT and SIGTERM
are one mechanism (:func:`stop_on_signals`): the first raises :class:`Interrupted` in the main
thread, except inside :func:`deferred` blocks (a row being stored, the outputs being written),
which finish first and raise it at their end; a second signal while the batch cleans up is
ignored, so a second Ctrl-C cannot leave the outputs half-written. A full disk anywhere (the
store, a report, the CSV) is :class:`DiskFull`, raised by whoever meets it.
"""

from __future__ import annotations

import errno
import signal
import sqlite3
import threading
from collections.abc import Iterator
from contextlib import contextmanager

SIGNALS = (signal.SIGINT, signal.SIGTERM)
_FULL = (errno.ENOSPC, getattr(errno, "EDQUOT", errno.ENOSPC))
_SQLITE_FULL = 13  # SQLITE_FULL: "database or disk is full"


class Interrupted(BaseException):
    """SIGINT or SIGTERM. A BaseException, so that no ``except Exception`` on the way swallows it."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum

    @property
    def name(self) -> str:
        return signal.Signals(self.signum).name


class DiskFull(Exception):
    """The disk holding the output folder is full (or the user's quota spent): the environment's
    fault, never a student's. ``where``: what could not be written."""

    def __init__(self, where: str, detail: str = "No space left on device"):
        super().__init__(f"{where}: {detail}")
        self.where = where
        self.detail = detail


def disk_full(e: BaseException) -> bool:
    """Whether ``e`` says the disk is full: ENOSPC or EDQUOT, or SQLite's SQLITE_FULL."""
    if isinstance(e, DiskFull):
        return True
    if isinstance(e, OSError):
        return e.errno in _FULL
    if isinstance(e, sqlite3.Error):
        code = getattr(e, "sqlite_errorcode", None)
        return (code is not None and code & 0xFF == _SQLITE_FULL) or "disk is full" in str(e)
    return False


class _Guard:
    """The state of :func:`stop_on_signals` in this process (signals reach the main thread only)."""

    def __init__(self) -> None:
        self.fired: int | None = None  # the first signal caught
        self.raised = False  # Interrupted was raised for it
        self.depth = 0  # deferred() blocks open

    def handler(self, signum: int, frame: object) -> None:
        if self.fired is not None:
            return  # a second signal while the first one's clean-up runs: ignored
        self.fired = signum
        if self.depth == 0:
            self.raised = True
            raise Interrupted(signum)


_guard: _Guard | None = None


@contextmanager
def stop_on_signals() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`Interrupted` once, in the main thread (outside a
    :func:`deferred` block; at its end inside one). Elsewhere than in the main thread: nothing."""
    global _guard
    if threading.current_thread() is not threading.main_thread() or _guard is not None:
        yield
        return
    guard = _guard = _Guard()
    old = {s: signal.signal(s, guard.handler) for s in SIGNALS}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        _guard = None


def fired() -> int | None:
    """The signal caught so far (whether or not it was raised yet), or None."""
    return _guard.fired if _guard is not None else None


@contextmanager
def deferred() -> Iterator[None]:
    """A block a signal does not cut short (storing a row, writing the outputs): a signal caught
    inside it is raised as :class:`Interrupted` when the outermost block ends, unless it was
    raised already (the clean-up after an interruption runs in such a block too)."""
    guard = _guard
    if guard is None:
        yield
        return
    guard.depth += 1
    try:
        yield
    finally:
        guard.depth -= 1
    if guard.depth == 0 and guard.fired is not None and not guard.raised:
        guard.raised = True
        raise Interrupted(guard.fired)
