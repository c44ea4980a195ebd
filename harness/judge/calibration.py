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
    joint = {n for g in binding.joint for n in g.names}
    names = [n for n in binding.ambiguous() if n not in joint]
    if not names and not binding.joint:
        return []
    # a shader keeps its points (light, camera) in one space: decide them together; unnamed
    # matrices are decided together too, each option an assignment of roles to all of them
    points = [n for n in names if binding.roles[n].role in ("light_position", "camera_position")]
    groups: list[list[str]] = [points] if points else []
    options: list[list[tuple[str, ...]]] = (
        [[(c,) * len(points) for c in binding.roles[points[0]].interpretations]] if points else []
    )
    for g in binding.joint:
        groups.append(list(g.names))
        options.append(list(g.options))
    for n in names:
        if n not in points:
            groups.append([n])
            options.append([(c,) for c in binding.roles[n].interpretations])
    left: list[str] = []
    if len(groups) > MAX_CALIBRATED_GROUPS:
        ranked = sorted(range(len(groups)), key=lambda i: (binding.roles[groups[i][0]].role == "unknown", i))
        kept = sorted(ranked[:MAX_CALIBRATED_GROUPS])  # tried in the program's order, as without a limit
        left = [n for i in ranked[MAX_CALIBRATED_GROUPS:] for n in groups[i]]
        groups, options = [groups[i] for i in kept], [options[i] for i in kept]
        for n in left:
            role = binding.roles[n]
            binding.roles[n] = replace(role, interpretations=role.interpretations[:1], uncalibrated=True)
    memo: dict[tuple, tuple[float, float]] = {}

    def chosen_by(combo: tuple) -> dict[str, str]:
        return {n: c for g, choice in zip(groups, combo) for n, c in zip(g, choice)}

    def scored(combo: tuple) -> tuple[float, float]:
        """(the error summed over the cases, the worst silhouette mismatch of one case)"""
        if combo not in memo:
            chosen = chosen_by(combo)
            comps = [Comparison(render(c, chosen), refs[c.id]) for c in cases]
            k = fit_scale(comps)
            metrics = [case_metrics(cm, k, 0.02) for cm in comps]
            memo[combo] = (
                sum(m["coverage_mismatch"] + m["shading_p99"] + m["shading_bad_fraction"] for m in metrics),
                max((m["coverage_mismatch"] for m in metrics), default=0.0),
            )
        return memo[combo]

    def error(combo: tuple) -> float:
        return scored(combo)[0]

    def better(a: tuple, b: tuple) -> bool:  # ties keep the earlier (default) interpretation
        return error(a) < error(b) - TIE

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
    binding.chosen.update(chosen_by(best))
    for g in binding.joint:  # was the assignment of the unnamed matrices clear?
        if g.names[0] in left:
            continue
        i = groups.index(list(g.names))
        others = [error(best[:i] + (o,) + best[i + 1 :]) for o in options[i] if o != best[i]]
        g.tie = any(e <= error(best) + TIE for e in others)
        g.coverage = scored(best)[1]
    return left


TIE = 1e-6  # calibration errors closer than this are the same: the earlier interpretation is kept


def undecided_matrices(binding: Binding, coverage_limit: float) -> list[str]:
    """Why calibration could not tell which unnamed matrix is which, for a message to the TA:
    another assignment explains the calibration cases as well, or none puts the object where
    the reference has it (the silhouette mismatch above ``coverage_limit``, the suite's
    threshold). Empty where every unnamed matrix was decided."""
    out = []
    for g in binding.joint:
        if not (g.tie or g.coverage > coverage_limit):
            continue
        why = (
            "two assignments of model, view and projection to them render the calibration cases equally well"
            if g.tie
            else f"none of the {len(g.options)} assignments of model, view and projection tried puts the "
            f"object where the reference has it (silhouettes differ by {g.coverage:.0%} at best)"
        )
        example = "\n".join(f'{n} = "{r}"' for n, r in zip(g.names, g.options[0]))
        out.append(
            f"cannot tell which matrix is which: {', '.join(g.names)}; {why}: the check needs a bindings file "
            f"(--bindings FILE) that maps each to its role, e.g.\n[bindings]\n{example}"
        )
    return out


def uncalibrated_note(bindings: Sequence[BindingInfo]) -> str | None:
    """The result's word on inputs calibration left at their default, or None where there are none."""
    n = sum(1 for b in bindings if b.interpretation.endswith(UNCALIBRATED))
    if not n:
        return None
    return (
        f"{n} more unnamed inputs were given their neutral value without calibration "
        f"(at most {MAX_CALIBRATED_GROUPS} ambiguous inputs are calibrated)"
    )
