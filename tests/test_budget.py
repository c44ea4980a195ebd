"""The draw budget (harness/program/budget.py, harness/judge/budget.py), on real llvmpipe draws:
a loop that never ends fails the check as "too-slow" and the check stops drawing; a correct pair
that works hard passes. Which loops and which heavy shaders: tests/budget_shaders.py."""

from __future__ import annotations

import pytest
from budget_shaders import ENDLESS_FRAG, ENDLESS_VERT, PAIRS

from harness.program.budget import GATES, RENDER, VERTEX, RenderBudget, RenderTooSlow, charged
from harness.submission.source import ShaderSource


def _check(checker, name: str):
    vert, frag = PAIRS[name]
    return checker.check(ShaderSource(vert, f"{name}.vert"), ShaderSource(frag, f"{name}.frag"))


def test_a_correct_pair_that_works_hard_passes_within_the_budget(checker):
    result = _check(checker, "heavy-correct")
    assert result.passed and result.score == result.max_score, [e.message for e in result.errors]


# one loop of each stage in the quick set; the corpus (tests/hostile_verdicts1.py) grades every form
@pytest.mark.parametrize("name, stage", [("for-ever-frag", "fragment"), ("do-while-vert", "vertex")])
def test_an_endless_loop_fails_as_too_slow_and_stops_drawing(checker, name, stage):
    result = _check(checker, name)
    assert result.status == "failed" and not result.passed and result.score == 0
    assert result.main_diagnosis.code == "too-slow" and "loop" in result.main_diagnosis.hint
    err = result.errors[0]
    assert (err.kind, err.stage, err.file) == ("too-slow", stage, f"{name}.{stage[:4]}")
    assert "times as long as the assignment's reference shader" in err.message
    # stopped before the suite's 40 renders were made, and no image was compared
    assert "render" not in result.timings and result.cases == []
    assert checker.renderer.budget is None  # the budget is a check's only


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(set(ENDLESS_FRAG) | set(ENDLESS_VERT)))
def test_every_endless_loop_form_fails_as_too_slow(checker, name):
    result = _check(checker, name)
    assert result.status == "failed" and result.main_diagnosis.code == "too-slow", [e.message for e in result.errors]


class _Case:
    def __init__(self, cid: str):
        self.id = cid


class _Program:  # stands for a moderngl program: the budget only keys on it (weakly)
    pass


def test_the_budget_spares_a_programs_first_draw_and_draws_under_the_gate():
    asked = []
    budget = RenderBudget(lambda kind, case: asked.append((kind, case.id)) or 1e-4, {RENDER: 10.0, VERTEX: 10.0})
    prog, case = _Program(), _Case("a")
    budget.charge(RENDER, prog, case, 5.0)  # the first draw compiles: never charged
    budget.charge(RENDER, prog, case, GATES[RENDER])  # at the gate: not compared, nothing measured
    assert asked == []
    with pytest.raises(RenderTooSlow) as e:
        budget.charge(RENDER, prog, case, 0.5)
    assert asked == [(RENDER, "a")] and e.value.seconds == 0.5 and e.value.reference == 1e-4
    budget.charge(RENDER, _Program(), case, 0.5)  # another program: its first draw again


@pytest.mark.parametrize("kind, draws", [(VERTEX, 3), (RENDER, 2)])
def test_a_draw_over_budget_is_drawn_again_and_the_least_time_charged(kind, draws):
    """A one-off spike (a garbage collection, a shader variant compiled) is no loop: a correct
    render once failed as too slow in CI that way."""
    budget = RenderBudget(lambda kind, case: 1e-4, {RENDER: 10.0, VERTEX: 10.0})
    prog, case = _Program(), _Case("a")
    budget.charge(kind, prog, case, 0.0)  # its first draw
    costs = iter([GATES[kind] + 2e-3, 0.0, 0.0])  # a spike, then ordinary draws
    seen = []

    def draw():
        import time

        t = time.process_time() + next(costs)
        while time.process_time() < t:
            pass
        seen.append(1)
        return "raw"

    assert charged(budget, kind, prog, case, draw) == "raw" and len(seen) == draws
    costs = iter([GATES[kind] + 2e-3] * draws)  # slow every time: a loop
    with pytest.raises(RenderTooSlow):
        charged(budget, kind, prog, case, draw)


def test_the_budgets_reference_pair_is_the_assignments_reference():
    from helpers import ROOT, SHADERS

    glsl = ROOT / "harness" / "judge" / "glsl"
    for stage in ("vert", "frag"):
        assert (glsl / f"reference.{stage}").read_bytes() == (SHADERS / "reference" / f"task3.{stage}").read_bytes()
