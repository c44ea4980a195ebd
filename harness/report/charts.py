"""The class index's charts: a score histogram and each rubric check's failure rate, as SVG.

Plain SVG text (bars, axes, labels), shown with ``<img>``, where it can run nothing and load
nothing. matplotlib drew them as PNG before: importing and drawing it took 0.7 s of CPU in every
``harness grade``, 0.3 s of it after the last submission with one core idle (issue 15); these
take a millisecond. The geometry is pure functions of the figures; the browser sets the text.
"""

from __future__ import annotations

import math
from html import escape

import numpy as np

from harness.report.format import fmt_points
from harness.report.sanitize import shorten
from harness.result import CheckResult

WIDTH = 640
BLUE, ORANGE, RED = "#4c7fbf", "#e67e22", "#c0392b"
_FONT = "font-family:system-ui,-apple-system,'Segoe UI',Roboto,sans-serif"


def histogram_svg(graded: list[CheckResult]) -> str:
    """Scores of the graded results: in points when they share a maximum, else in percent."""
    maxes = sorted({float(r.max_score) for r in graded if r.max_score})
    if len(maxes) == 1:
        top = maxes[0]
        values = [float(r.score) for r in graded]
        bins, label = int(min(20, max(1, round(top)))), f"score (out of {fmt_points(top)})"
    else:
        top = 100.0
        values = [100 * float(r.score) / float(r.max_score) if r.max_score else 0.0 for r in graded]
        bins, label = 20, "score (% of maximum)"
    counts = np.histogram(values, bins=bins, range=(0, top))[0].tolist() if graded else []
    height, left, right, up, down = 300, 56, 16, 40, 48
    plot_w, plot_h = WIDTH - left - right, height - up - down
    parts = [_title("Score distribution")]
    if not graded:
        parts.append(_text(WIDTH / 2, up + plot_h / 2, "no graded submissions", anchor="middle"))
    else:
        y_ticks = nice_ticks(max(counts), integer=True)
        y_top = y_ticks[-1]
        for i, n in enumerate(counts):  # bar i covers [i, i + 1) of the bins, the last one closed
            if n:
                x0, bar_h = left + plot_w * i / bins, plot_h * n / y_top
                parts.append(_rect(x0 + 0.5, up + plot_h - bar_h, plot_w / bins - 1, bar_h, BLUE))
        for t in y_ticks:
            y = up + plot_h - plot_h * t / y_top
            parts.append(_line(left - 4, y, left, y))
            parts.append(_text(left - 7, y + 4, str(int(t)), anchor="end"))
        for t in nice_ticks(top):
            x = left + plot_w * t / top
            parts.append(_line(x, up + plot_h, x, up + plot_h + 4))
            parts.append(_text(x, up + plot_h + 17, _number(t), anchor="middle"))
        parts.append(_axes(left, up, plot_w, plot_h))
    parts.append(_text(left + plot_w / 2, height - 8, label, anchor="middle"))
    parts.append(_text(14, up + plot_h / 2, "submissions", anchor="middle", rotate=True))
    return _svg(height, "Histogram of scores", parts)


def failure_svg(rates: list[tuple[str, str, int, int]]) -> str:
    """Per check (id, title, failed, assessed): the share of submissions failing it."""
    row = 42
    height = max(220, row * len(rates) + 100)
    left, right, up, down = 250, 24, 40, 48
    plot_w, plot_h = WIDTH - left - right, height - up - down
    parts = [_title("Failure rate per check")]
    if not rates:
        parts.append(_text(left + plot_w / 2, up + plot_h / 2, "no rubric checks assessed", anchor="middle"))
    else:
        step = plot_h / len(rates)
        for i, (_, title, failed, assessed) in enumerate(rates):
            pct = 100.0 * failed / assessed if assessed else 0.0
            mid = up + step * (i + 0.5)
            bar_w = plot_w * pct / 100
            colour = RED if pct >= 50 else ORANGE if pct >= 20 else BLUE
            parts.append(_rect(left, mid - 0.4 * step, bar_w, 0.8 * step, colour))
            parts.append(_text(left - 8, mid + 4, shorten(title, 34), anchor="end", size=12))
            figure = f"{pct:.0f}%  ({failed}/{assessed})"
            if pct > 72:  # no room right of the bar: inside it
                parts.append(_text(left + bar_w - 6, mid + 4, figure, anchor="end", size=11, fill="#fff"))
            else:
                parts.append(_text(left + bar_w + 6, mid + 4, figure, size=11))
        for t in range(0, 101, 20):
            x = left + plot_w * t / 100
            parts.append(_line(x, up + plot_h, x, up + plot_h + 4))
            parts.append(_text(x, up + plot_h + 17, str(t), anchor="middle"))
        parts.append(_axes(left, up, plot_w, plot_h))
    parts.append(_text(left + plot_w / 2, height - 8, "failing submissions (%)", anchor="middle"))
    return _svg(height, "Failure rate of each rubric check", parts)


def nice_ticks(top: float, integer: bool = False, most: int = 6) -> list[float]:
    """0, step, 2 step, ... up to the first tick at or above ``top``: a step of 1, 2, 2.5 or
    5 times a power of ten (whole numbers only with ``integer``), at most ``most`` + 1 ticks."""
    if top <= 0:
        return [0.0, 1.0]
    raw = top / most
    power = 10.0 ** math.floor(math.log10(raw))
    factors = (1, 2, 5, 10) if integer else (1, 2, 2.5, 5, 10)
    step = next(f * power for f in factors if f * power >= raw)
    if integer:
        step = max(1.0, round(step))
    n = math.ceil(top / step - 1e-9)
    return [round(i * step, 10) for i in range(n + 1)]


def _number(v: float) -> str:
    return str(int(v)) if float(v).is_integer() else f"{v:g}"


def _svg(height: int, label: str, parts: list[str]) -> str:
    return (
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{WIDTH}" height="{height}" '
        f'viewBox="0 0 {WIDTH} {height}" role="img" aria-label="{escape(label)}" style="{_FONT}">\n'
        f"<title>{escape(label)}</title>\n"
        f'<rect width="{WIDTH}" height="{height}" fill="#fff"/>\n' + "\n".join(parts) + "\n</svg>\n"
    )


def _title(text: str) -> str:
    return _text(8, 22, text, size=15, weight="600")


def _text(
    x: float,
    y: float,
    text: str,
    anchor: str = "start",
    size: int = 12,
    fill: str = "#222",
    weight: str = "normal",
    rotate: bool = False,
) -> str:
    turn = f' transform="rotate(-90 {x:.1f} {y:.1f})"' if rotate else ""
    return (
        f'<text x="{x:.1f}" y="{y:.1f}" font-size="{size}" fill="{fill}" font-weight="{weight}" '
        f'text-anchor="{anchor}"{turn}>{escape(text)}</text>'
    )


def _rect(x: float, y: float, w: float, h: float, fill: str) -> str:
    return f'<rect x="{x:.1f}" y="{y:.1f}" width="{max(w, 0):.1f}" height="{max(h, 0):.1f}" fill="{fill}"/>'


def _line(x0: float, y0: float, x1: float, y1: float) -> str:
    return f'<line x1="{x0:.1f}" y1="{y0:.1f}" x2="{x1:.1f}" y2="{y1:.1f}" stroke="#444"/>'


def _axes(left: float, up: float, w: float, h: float) -> str:
    """The left and bottom spines (no box: the top and right ones are left out)."""
    return f'<path d="M{left:.1f} {up:.1f}V{up + h:.1f}H{left + w:.1f}" fill="none" stroke="#444"/>'
