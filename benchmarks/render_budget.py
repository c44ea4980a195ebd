"""The margins behind the draw budget (harness/judge/budget.py): each pair's slowest draw of the
suite relative to the reference's draw of the same case, in CPU seconds, for renders and for the
vertex shader captured alone.

    python benchmarks/render_budget.py [PAIR_DIR ...]   # default: shaders/variants, the ok- compound
                                                        # pairs, and tests/budget_shaders.py's pairs

Draws under harness.program.budget.GATES[VERTEX] are left out of the vertex figure (never compared).
Run it once more with a second CPU-bound process beside it (``python -c "while 1: pass" &``) to
see the figures under load.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import harness  # noqa: F401  (the environment: LP_NUM_THREADS, GALLIVM_PERF)
from harness.judge.budget import ReferenceTimer
from harness.program.binding import assign_roles
from harness.program.budget import GATES, RENDER, VERTEX
from harness.program.capture import CaptureError, CaptureProgram
from harness.program.compile import BuildError, build_program
from harness.program.introspect import inputs_of
from harness.program.render import Renderer
from harness.scene.suite import DEFAULT_SUITE, load_suite
from harness.submission.source import ShaderSource

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT / "tests"))


def _least(draw, repeats: int = 2) -> float:
    best = float("inf")
    for _ in range(repeats):
        t = time.process_time()
        draw()
        best = min(best, time.process_time() - t)
    return best


def ratios(r: Renderer, ref: ReferenceTimer, suite, vert: ShaderSource, frag: ShaderSource) -> tuple[float, float]:
    """The pair's slowest render and capture over the suite, each as a multiple of the reference's."""
    prog = build_program(r.ctx, vert, frag)
    try:
        b = assign_roles(inputs_of(prog), None, "ignore")
        r.render(prog, b, suite.cases[0])  # the first draw compiles: never charged
        worst_r = max(_least(lambda c=c: r.render(prog, b, c), 1) / ref(RENDER, c) for c in suite.cases)
        worst_v = float("nan")
        try:
            cap = CaptureProgram(r, vert, b)
        except CaptureError:
            return worst_r, worst_v
        try:
            cap.capture(suite.cases[0])
            seen = []
            for c in suite.cases:
                s = _least(lambda c=c: cap.capture(c), 3)  # as a capture over budget is charged
                if s > GATES[VERTEX]:
                    seen.append(s / ref(VERTEX, c))
            worst_v = max(seen, default=0.0)
        finally:
            cap.release()
        return worst_r, worst_v
    finally:
        prog.release()


def pairs(args: list[str]) -> list[tuple[str, ShaderSource, ShaderSource]]:
    if args:
        dirs = [Path(a) for a in args]
    else:
        dirs = sorted((ROOT / "shaders" / "variants").iterdir()) + sorted((ROOT / "shaders" / "compound").glob("ok-*"))
    out = [(d.name, ShaderSource.from_file(d / "task3.vert"), ShaderSource.from_file(d / "task3.frag")) for d in dirs]
    if not args:
        import budget_shaders

        for name, (v, f) in budget_shaders.PAIRS.items():
            out.append((name, ShaderSource(v, f"{name}.vert"), ShaderSource(f, f"{name}.frag")))
    return out


def main() -> None:
    suite = load_suite(DEFAULT_SUITE)
    r = Renderer()
    ref = ReferenceTimer(r)
    print(f"{'pair':45s} {'render':>9s} {'vertex':>9s}  (slowest draw / the reference's)")
    for name, v, f in pairs(sys.argv[1:]):
        try:
            worst_r, worst_v = ratios(r, ref, suite, v, f)
        except BuildError as e:
            print(f"{name:45s} does not build: {e}")
            continue
        print(f"{name:45s} {worst_r:9.1f} {worst_v:9.1f}", flush=True)


if __name__ == "__main__":
    main()
