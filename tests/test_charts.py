"""The class index's SVG charts: well-formed, escaped, and drawing the figures they are given."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import pytest

from harness.report.charts import BLUE, ORANGE, RED, failure_svg, histogram_svg, nice_ticks
from harness.result import CheckResult

NS = "{http://www.w3.org/2000/svg}"


def _result(score: float, top: float = 20) -> CheckResult:
    return CheckResult(passed=score == top, status="passed" if score == top else "failed", score=score, max_score=top)


def _bars(svg: str, colours=(BLUE, ORANGE, RED)) -> list[ET.Element]:
    return [r for r in ET.fromstring(svg).iter(f"{NS}rect") if r.get("fill") in colours]


def _texts(svg: str) -> list[str]:
    return [t.text or "" for t in ET.fromstring(svg).iter(f"{NS}text")]


def test_histogram_bars_are_the_counts_of_each_bin():
    scores = [20, 20, 20, 19, 0, 14.5, 16, 16]
    svg = histogram_svg([_result(s) for s in scores])
    bars = sorted(_bars(svg), key=lambda r: float(r.get("x")))
    heights = [float(b.get("height")) for b in bars]
    # bins of one point over 0..20, the last one [19, 20] closed (as numpy's and matplotlib's)
    assert len(bars) == 4
    assert [round(h / heights[0]) for h in heights] == [1, 1, 2, 4]
    assert "score (out of 20)" in _texts(svg)


def test_histogram_in_percent_when_maxima_differ_and_says_when_empty():
    svg = histogram_svg([_result(10, 20), _result(5, 10)])
    assert "score (% of maximum)" in _texts(svg)
    assert len(_bars(svg)) == 1  # both at 50 %
    empty = histogram_svg([])
    assert "no graded submissions" in _texts(empty) and _bars(empty) == []


def test_failure_rates_escape_titles_and_colour_by_share():
    rates = [("a", "Position <script>alert(1)</script> & co", 1, 10), ("b", "Lambert", 3, 10), ("c", "Normals", 9, 10)]
    svg = failure_svg(rates)
    assert "<script" not in svg and "&lt;script&gt;" in svg
    root = ET.fromstring(svg)  # well-formed: the title is text, not markup
    assert not list(root.iter(f"{NS}script"))
    assert [b.get("fill") for b in _bars(svg)] == [BLUE, ORANGE, RED]
    widths = [float(b.get("width")) for b in _bars(svg)]
    assert widths[2] == pytest.approx(9 * widths[0], rel=0.02)
    assert "90%  (9/10)" in _texts(svg)
    assert "no rubric checks assessed" in _texts(failure_svg([]))


@pytest.mark.parametrize(
    "top,integer", [(1, True), (3, True), (7, True), (20, False), (100, False), (0.5, False), (0, True)]
)
def test_ticks_start_at_zero_reach_the_top_in_even_steps(top, integer):
    ticks = nice_ticks(top, integer=integer)
    assert ticks[0] == 0 and ticks[-1] >= top and len(ticks) <= 8
    steps = {round(b - a, 9) for a, b in zip(ticks, ticks[1:])}
    assert len(steps) == 1
    if integer:
        assert all(float(t).is_integer() for t in ticks)
