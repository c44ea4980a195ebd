"""A task's time limit that counts only the time the grading child itself used.

A plain wall-clock deadline (``t0 + timeout`` on ``time.monotonic()``) blames the student for
time nobody used: the grader stopped (Ctrl-Z, SIGSTOP) or a machine so loaded that the child
hardly ran. Measured before this: the batch stopped 8 s with ``--timeout 5`` gave a correct
student ``timeout`` (its result lay in the pipe all along). So a task's time is up only when

* ``timeout`` seconds passed while the parent was running: a wait that comes back much later
  than it asked for (the parent was stopped, or not scheduled) pushes the deadline back by the
  difference; the monotonic clock also stands still while the machine is suspended; and
* the child used ``timeout`` seconds of CPU for the task (its own, its finished children's and
  its live descendants', from ``/proc``): the harness draws on the calling thread
  (``LP_NUM_THREADS=0``), so an endless shader uses one core, 1 s of CPU a second on an idle
  machine, and is stopped at the same moment as before; a correct pair that needs less CPU than
  the timeout can never be blamed, however busy the machine;
* past :data:`CEILING` times the timeout of running wall time without that much CPU the child
  is killed all the same, and the verdict is the harness's (the machine was too busy): never the
  student's, and ``--resume`` grades it again.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

CEILING = 3.0  # a child that got under 1/3 of a core for 3x its timeout: the machine is too busy to say
# a wait may come back this much later than it asked for before the rest counts as a stall: the
# scheduler's latency on a loaded machine is milliseconds; 0.25 s is far above it and far below a stop
STALL_SLACK = 0.25
RECHECK = 0.5  # seconds between CPU readings once the wall-clock time is up
_TICK = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100


def _stat(pid: int | str) -> list[str] | None:
    try:
        with open(f"/proc/{pid}/stat", "rb") as f:
            text = f.read().decode("ascii", "replace")
    except OSError:
        return None
    return text[text.rfind(")") + 2 :].split()  # fields from the 3rd (state) on


def cpu_seconds(pid: int) -> float | None:
    """CPU seconds of ``pid`` (all its threads, and its children it has waited for) and of every
    other live process of its session; None where ``/proc`` cannot say."""
    own = _stat(pid)
    if own is None or len(own) < 15:
        return None
    total = sum(int(v) for v in own[11:15])  # utime stime cutime cstime
    try:
        names = os.listdir("/proc")
    except OSError:
        names = []
    for name in names:
        if not name.isdigit() or int(name) == pid:
            continue
        st = _stat(name)
        if st and len(st) > 12 and st[3] == str(pid):  # a descendant in the child's session
            total += int(st[11]) + int(st[12])
    return total / _TICK


@dataclass
class TaskClock:
    """The time limit of one task given to the child ``pid``; ``left()`` is :func:`receive`'s deadline."""

    timeout: float
    pid: int
    start: float = field(default_factory=time.monotonic)
    stalled: float = 0.0  # seconds the parent itself was not running (stopped, not scheduled)
    outcome: str = ""  # once left() gave 0: "timeout" (the student's) or "busy" (the machine's)
    cpu: float | None = None  # the task's CPU seconds at the last reading
    _cpu0: float | None = None
    _last: float = 0.0
    _asked: float = 0.0

    def __post_init__(self) -> None:
        self._cpu0 = cpu_seconds(self.pid)
        self._last = self.start

    def running(self) -> float:
        """Wall seconds since the start that the parent was running."""
        return time.monotonic() - self.start - self.stalled

    def task_cpu(self) -> float | None:
        now = cpu_seconds(self.pid)
        self.cpu = None if now is None or self._cpu0 is None else max(0.0, now - self._cpu0)
        return self.cpu

    def left(self) -> float:
        """Seconds to wait before asking again; 0 when the task's time is up (see :attr:`outcome`)."""
        now = time.monotonic()
        late = now - self._last - self._asked
        if late > STALL_SLACK:
            self.stalled += late
        self._last = now
        wall_left = self.timeout - self.running()
        if wall_left > 0:
            self._asked = min(wall_left, 1.0)
            return wall_left
        cpu = self.task_cpu()
        if cpu is None or cpu >= self.timeout:  # no /proc: the wall clock alone, as before
            self.outcome = "timeout"
            return 0.0
        if self.running() >= CEILING * self.timeout:
            self.outcome = "busy"
            return 0.0
        self._asked = RECHECK
        return RECHECK
