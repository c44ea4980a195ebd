"""Calibration: choose interpretations for inputs whose names cannot say what they mean.

A normal matrix for world- or view-space lighting, a light position in world or view space, a
matrix called ``transform``: each interpretation is rendered on the suite's calibration cases,
and the one whose renders match eq. (7) best is kept.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping

from harness.judge.compare import (
    Comparison,
    PreparedReference,
    StudentImage,
    case_metrics,
    fit_scale,
)
from harness.program.binding import Binding
from harness.scene.suite import RenderCase

MAX_CALIBRATION_COMBINATIONS = 64


def calibrate(
    render: Callable[[RenderCase, dict[str, str]], StudentImage],
    binding: Binding,
    cases: list[RenderCase],
    refs: Mapping[str, PreparedReference],
) -> None:
    """Set ``binding.chosen`` for its ambiguous roles to the renders that match eq. (7) best,
    against the cases' prepared references ``refs`` (by case id; kept by the caller).

    Few combinations are tried exhaustively; many (an unnamed matrix besides two ambiguous
    points) by coordinate descent, one group at a time, until nothing improves."""
    names = binding.ambiguous()
    if not names:
        return
    # a shader keeps its points (light, camera) in one space: decide them together
    points = [n for n in names if binding.roles[n].role in ("light_position", "camera_position")]
    groups = [points] if points else []
    groups += [[n] for n in names if n not in points]
    options = [binding.roles[g[0]].interpretations for g in groups]
    memo: dict[tuple, float] = {}

    def error(combo: tuple) -> float:
        if combo not in memo:
            chosen = {n: choice for g, choice in zip(groups, combo) for n in g}
            comps = [Comparison(render(c, chosen), refs[c.id]) for c in cases]
            k = fit_scale(comps)
            memo[combo] = sum(
                m["coverage_mismatch"] + m["shading_p99"] + m["shading_bad_fraction"]
                for m in (case_metrics(cm, k, 0.02) for cm in comps)
            )
        return memo[combo]

    def better(a: tuple, b: tuple) -> bool:  # ties keep the earlier (default) interpretation
        return error(a) < error(b) - 1e-6

    best = tuple(o[0] for o in options)
    if math.prod(len(o) for o in options) <= MAX_CALIBRATION_COMBINATIONS // 4:
        for combo in itertools.product(*options):
            if better(combo, best):
                best = combo
    else:
        improved = True
        while improved:
            improved = False
            for i, opts in enumerate(options):
                for choice in opts:
                    trial = best[:i] + (choice,) + best[i + 1 :]
                    if better(trial, best):
                        best, improved = trial, True
    binding.chosen.update({n: choice for g, choice in zip(groups, best) for n in g})
