"""The draw budget's reference and factors: the assignment's own reference pair
(``glsl/reference.vert|frag``, a copy of ``shaders/reference/``) drawn the same way on the same
renderer, once per (kind, case) and process, where a student's draw is slow enough to ask.

Measured on the 2-core CI machine (``python benchmarks/render_budget.py``): each pair's slowest
draw over the suite in CPU seconds, as a multiple of the reference's draw of the same case
(renders drawn once, as charged; captures the least of 3, as charged; captures under the
0.25 ms gate are never compared and count 0). Idle / with a second CPU-bound process running:

=======================================  ================  ==================
pair                                     render            vertex (capture)
=======================================  ================  ==================
the 24 correct variants and the 7 ok-    at most 4.2 / 4.6 never over the gate
compound pairs                                             (both)
a correct loop over 16 lights per        2.1 / 1.6         never over the gate
fragment, four mat4 inverses per vertex
7 endless loops in the fragment shader   at least 2,396 /  (no vertex work)
(for(;;), while(true), do-while, i--,    2,150
nested, a uniform-bounded 10^6 loop)
3 endless loops in the vertex shader     15 to 25          87 to 140 (idle)
=======================================  ================  ==================

A render is too slow beyond 100 times the reference's: 22 times the slowest correct pair's
4.6, and 21 times below the endless fragment loops' 2,150. The vertex shader alone is too slow
beyond 30 times the reference's capture: no correct capture even reaches the gate (a correct
one takes 0.04-0.09 ms; the least of 2 under load once reached 11 times the reference's, hence
3 draws), and the endless vertex loops' slowest captures are 2.9 times over it. Renders cannot
catch a vertex loop (60 vertices of 65535 iterations cost 15 to 25 renders' worth, beside a
correct pair's 4.6); the capture draws only the vertices, so there it stands out. A local array
of 65,535 floats (256 KB per pixel) renders at 274 times the reference's: too slow as well.
"""

from __future__ import annotations

import time
from pathlib import Path

from harness.program.binding import Binding, assign_roles
from harness.program.budget import RENDER, VERTEX, RenderBudget
from harness.program.compile import build_program
from harness.program.introspect import inputs_of
from harness.program.render import Renderer
from harness.scene.suite import RenderCase
from harness.submission.source import ShaderSource

GLSL = Path(__file__).resolve().parent / "glsl"
FACTORS = {RENDER: 100.0, VERTEX: 30.0}  # the measured margins: the module's docstring
_REPEATS = 3  # the reference's draw timed 3 times after one untimed (its compilation): the least


class ReferenceTimer:
    """The reference pair on one renderer, built at its first use and kept."""

    def __init__(self, renderer: Renderer):
        self.renderer = renderer
        self._program = None
        self._binding: Binding | None = None
        self._capture = None

    def _pair(self) -> tuple[ShaderSource, ShaderSource]:
        return ShaderSource.from_file(GLSL / "reference.vert"), ShaderSource.from_file(GLSL / "reference.frag")

    def __call__(self, kind: str, case: RenderCase) -> float:
        """The reference's least CPU seconds for this draw; infinite (no budget) where the
        harness's own pair cannot be drawn here: the harness's failure is never the student's."""
        try:
            return self._measure(kind, case)
        except Exception:
            return float("inf")

    def _measure(self, kind: str, case: RenderCase) -> float:
        r = self.renderer
        r.make_current()
        if self._program is None:
            vert, frag = self._pair()
            self._program = build_program(r.ctx, vert, frag)
            self._binding = assign_roles(inputs_of(self._program))
        if kind == VERTEX:
            if self._capture is None:
                from harness.program.capture import CaptureProgram

                self._capture = CaptureProgram(r, self._pair()[0], self._binding)

            def draw():
                self._capture.capture(case)
        else:

            def draw():
                r.render(self._program, self._binding, case)

        draw()
        best = float("inf")
        for _ in range(_REPEATS):
            t = time.process_time()
            draw()
            best = min(best, time.process_time() - t)
        return best


def render_budget(renderer: Renderer) -> RenderBudget:
    """A budget for ``renderer``'s draws of a student's programs (kept across checks)."""
    return RenderBudget(ReferenceTimer(renderer), dict(FACTORS))
