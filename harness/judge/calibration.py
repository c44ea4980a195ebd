"""Calibration: choose interpretations for inputs whose names cannot say what they mean.

A normal matrix for world- or view-space lighting, a light position in world or view space, a
matrix called ``transform``: each interpretation is rendered on the suite's calibration cases,
and the one whose renders match eq. (7) best is kept.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace

from harness.judge.compare import (
    Comparison,
    PreparedReference,
    StudentImage,
    case_metrics,
    fit_scale,
)
from harness.program.binding import UNCALIBRATED, Binding
from harness.result import BindingInfo
from harness.scene.suite import RenderCase

MAX_CALIBRATION_COMBINATIONS = 64
# Ambiguous groups calibrated at most (the light and camera positions count as one group). Every
# shader in shaders/variants/ and shaders/mutants/ has at most 4 (unnamed-factor-switch-offset:
# the points, a factor, a switch and an offset; camera-matrix-unnamed-normal: 3), so 8 leaves
# twice that. Unbounded, the cost grows with the square of the inputs (coordinate descent renders
# every group's choices, each render setting every input): 300 unnamed floats took 43 s of
# calibration, 3000 over 180 s; with the limit 2.9 s and 22 s (27 renders; llvmpipe).
MAX_CALIBRATED_GROUPS = 8


def calibrate(
    render: Callable[[RenderCase, dict[str, str]], StudentImage],
    binding: Binding,
    cases: list[RenderCase],
    refs: Mapping[str, PreparedReference],
) -> list[str]:
    """Set ``binding.chosen`` for its ambiguous roles to the renders that match eq. (7) best,
    against the cases' prepared references ``refs`` (by case id; kept by the caller).

    Few combinations are tried exhaustively; many (an unnamed matrix besides two ambiguous
    points) by coordinate descent, one group at a time, until nothing improves. Beyond
    MAX_CALIBRATED_GROUPS groups, the named ones (points, normal matrix, matrix) and then the
    unnamed ones in the program's order are calibrated; the rest keep their default (for an
    unnamed input 1, neutral in a product) and are marked ``uncalibrated``. Returns their names."""
    names = binding.ambiguous()
    if not names:
        return []
    # a shader keeps its points (light, camera) in one space: decide them together
    points = [n for n in names if binding.roles[n].role in ("light_position", "camera_position")]
    groups = [points] if points else []
    groups += [[n] for n in names if n not in points]
    left: list[str] = []
    if len(groups) > MAX_CALIBRATED_GROUPS:
        ranked = sorted(range(len(groups)), key=lambda i: (binding.roles[groups[i][0]].role == "unknown", i))
        kept = sorted(ranked[:MAX_CALIBRATED_GROUPS])  # tried in the program's order, as without a limit
        left = [n for i in ranked[MAX_CALIBRATED_GROUPS:] for n in groups[i]]
        groups = [groups[i] for i in kept]
        for n in left:
            role = binding.roles[n]
            binding.roles[n] = replace(role, interpretations=role.interpretations[:1], uncalibrated=True)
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
    return left


def uncalibrated_note(bindings: Sequence[BindingInfo]) -> str | None:
    """The result's word on inputs calibration left at their default, or None where there are none."""
    n = sum(1 for b in bindings if b.interpretation.endswith(UNCALIBRATED))
    if not n:
        return None
    return (
        f"{n} more unnamed inputs were given their neutral value without calibration "
        f"(at most {MAX_CALIBRATED_GROUPS} ambiguous inputs are calibrated)"
    )
