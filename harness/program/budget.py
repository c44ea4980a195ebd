"""A time budget per draw, relative to the harness's own reference shader drawn the same way.

llvmpipe stops every loop after 65535 iterations, so a shader that loops for ever (``for(;;)``,
``while (true)``, a loop whose exit never comes) still finishes here, some 1,000 times slower
than the reference: on a GPU the same program hangs the machine. The renderer times each draw
(a case's instances drawn and read back, or captured by transform feedback) in CPU seconds of
this process: llvmpipe draws on the calling thread (``LP_NUM_THREADS=0``), so the figure is the
draw's own work, not the time another process held the CPU (a busy 2-core machine slows the
wall clock, not this). A draw over ``factor`` times the reference's draw of the same case and
kind raises :class:`RenderTooSlow`, and the check stops drawing. The judge supplies the
reference's timing and the factors (:mod:`harness.judge.budget`, with the measured margins).
"""

from __future__ import annotations

import time
import weakref
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import TypeVar

from harness.scene.suite import RenderCase

T = TypeVar("T")
RENDER, VERTEX = "render", "vertex"  # a case drawn and read back; its vertices captured alone

# A draw under this much CPU time is never too slow: it is not compared, so no reference is drawn
# (a cost saving only: the verdict is relative). llvmpipe is slower than any GPU, so what it
# draws this fast cannot hang one. On the 2-core CI machine a correct pair's renders take
# 0.3-1.0 ms and its captures 0.04-0.09 ms; an endless loop's renders 700-2,000 ms (fragment)
# and its captures 0.6-7 ms (vertex): a machine several times faster still charges them.
GATES = {RENDER: 1e-3, VERTEX: 2.5e-4}


class RenderTooSlow(Exception):
    """A draw of the student's program took more than its budget: the student's failure."""

    def __init__(self, kind: str, case_id: str, seconds: float, reference: float, factor: float):
        self.kind, self.case_id, self.seconds, self.reference, self.factor = kind, case_id, seconds, reference, factor
        super().__init__(
            f"{'the vertex shader alone' if kind == VERTEX else 'a render'} of case {case_id} took "
            f"{seconds * 1e3:.0f} ms, {seconds / reference:.0f} times as long as the assignment's reference "
            f"shader ({reference * 1e3:.2f} ms; allowed {factor:g} times)"
        )


@dataclass
class RenderBudget:
    """``reference(kind, case)``: the reference shader's CPU seconds for that draw, asked once per
    (kind, case) and only for a draw over its kind's :data:`GATES`. ``factors``: the allowed multiple per kind.
    The first draw of each program is not charged: it includes the program's compilation (LLVM
    compiles at the first draw, 10-30 ms), which the reference's measured draws do not."""

    reference: Callable[[str, RenderCase], float]
    factors: dict[str, float]
    _measured: dict[tuple[str, str], float] = field(default_factory=dict)
    _drawn: weakref.WeakSet = field(default_factory=weakref.WeakSet)
    _measuring: bool = False

    def over(self, kind: str, program, case: RenderCase, seconds: float) -> bool:
        """Whether ``seconds`` is over this draw's budget (the first draw of a program never is)."""
        if self._measuring or program not in self._drawn or seconds <= GATES[kind]:
            return False
        key = (kind, case.id)
        if key not in self._measured:
            self._measuring = True  # the reference's own draws go through the same renderer
            try:
                self._measured[key] = max(self.reference(kind, case), 1e-6)
            finally:
                self._measuring = False
        return seconds > self.factors[kind] * self._measured[key]

    def charge(self, kind: str, program, case: RenderCase, seconds: float) -> None:
        """Raise :class:`RenderTooSlow` where ``seconds`` is over the budget of this draw."""
        if self._measuring:
            return
        if self.over(kind, program, case, seconds):
            reference = self._measured[(kind, case.id)]
            raise RenderTooSlow(kind, case.id, seconds, reference, self.factors[kind])
        self._drawn.add(program)


# Draws again of a draw over budget, the least time charged. A correct capture takes 0.04-0.09 ms,
# and on a loaded machine one such draw was measured at 11 times that (a cache or page-fault
# spike, not the shader). A correct render once crossed 100 times the reference's in CI (the
# `projection-ignored` mutant, 2,290 tests into one pytest process on a fresh 2-core machine;
# never reproduced here, where its slowest render is 1.7-4.6 times: a garbage collection or an
# llvmpipe shader variant compiled inside the timed draw, both one-off). A spike does not come
# back, a loop does: one more render costs an endless fragment loop's check about a second.
_REDRAWS = {VERTEX: 2, RENDER: 1}


def charged(budget: RenderBudget | None, kind: str, program, case: RenderCase, draw: Callable[[], T]) -> T:
    """``draw()`` (a draw and its read-back), its CPU time charged to ``budget``; a draw over
    budget is drawn :data:`_REDRAWS` times more and the least time charged."""
    if budget is None:
        return draw()
    t = time.process_time()
    out = draw()
    seconds = time.process_time() - t
    for _ in range(_REDRAWS[kind] if budget.over(kind, program, case, seconds) else 0):
        t = time.process_time()
        out = draw()
        seconds = min(seconds, time.process_time() - t)
    budget.charge(kind, program, case, seconds)
    return out
