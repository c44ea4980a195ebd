"""Length-prefixed pickle messages between the batch parent and a grading child, over pipes.

Both sides read with :func:`receive`: the child blocks, the parent gives a deadline (a task's
time limit), so a child stuck in a shader is noticed without a reader thread."""

from __future__ import annotations

import os
import pickle
import select
import struct
import time
from typing import Any, Protocol

HEADER = struct.Struct("!Q")
MAX_MESSAGE = 1 << 30  # a longer length is a garbled stream, not a message


def send(fd: int, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    view = memoryview(HEADER.pack(len(data)) + data)
    while view:
        view = view[os.write(fd, view) :]


class Clock(Protocol):
    def left(self) -> float: ...


def receive(fd: int, deadline: float | Clock | None = None) -> tuple[Any, str]:
    """(message, "ok"), or (None, why): "timeout" past ``deadline`` (time.monotonic, or a clock
    whose ``left()`` says how long to wait, :class:`harness.batch.deadline.TaskClock`), "exited"
    when the other side closed the pipe, "garbled message". What the pipe holds when the time is
    up is read all the same: a parent that was stopped finds the result that came meanwhile."""
    buf = bytearray()
    need, header_done = HEADER.size, False
    while True:
        if deadline is not None:
            left = deadline - time.monotonic() if isinstance(deadline, (int, float)) else deadline.left()
            if not select.select([fd], [], [], max(0.0, min(left, 1.0)))[0]:
                if left <= 0:
                    return None, "timeout"
                continue
        chunk = os.read(fd, min(need - len(buf), 1 << 20))
        if not chunk:
            return None, "exited"
        buf += chunk
        if not header_done and len(buf) >= HEADER.size:
            (n,) = HEADER.unpack(bytes(buf[: HEADER.size]))
            if n > MAX_MESSAGE:
                return None, "garbled message"
            header_done = True
            del buf[: HEADER.size]
            need = n
        if header_done and len(buf) >= need:
            return pickle.loads(bytes(buf[:need])), "ok"
