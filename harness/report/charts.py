"""The class index's charts: a score histogram and each rubric check's failure rate (PNG).

Drawn with matplotlib's Agg canvas (no pyplot, no global backend change); each written
atomically into the index's assets folder.
"""

from __future__ import annotations

from pathlib import Path

from harness.atomic import atomic_path
from harness.report.format import fmt_points
from harness.report.sanitize import shorten
from harness.result import CheckResult


def preload() -> None:
    """Import matplotlib's figure, Agg canvas and font list (about a second and a half on a
    loaded 2-core machine). ``harness grade`` calls it in a thread while the workers grade,
    so the class index's charts do not wait for the import at the end of the batch."""
    try:
        from matplotlib import font_manager
        from matplotlib.backends import backend_agg  # noqa: F401  (savefig's canvas)
        from matplotlib.figure import Figure  # noqa: F401

        font_manager.fontManager.defaultFamily  # noqa: B018  (the font list, read once)
    except Exception:  # the charts will say what is wrong when they are drawn
        pass


def histogram_png(graded: list[CheckResult], path: Path) -> None:
    """Scores of the graded results: in points when they share a maximum, else in percent."""
    from matplotlib.figure import Figure

    maxes = sorted({float(r.max_score) for r in graded if r.max_score})
    fig = Figure(figsize=(6.4, 3.0), dpi=100)
    ax = fig.subplots()
    if graded:
        if len(maxes) == 1:
            top = maxes[0]
            vals = [float(r.score) for r in graded]
            nb = int(min(20, max(1, round(top))))
            ax.hist(vals, bins=nb, range=(0, top), color="#4c7fbf", edgecolor="white")
            ax.set_xlabel(f"score (out of {fmt_points(top)})")
        else:
            vals = [100 * float(r.score) / float(r.max_score) if r.max_score else 0.0 for r in graded]
            ax.hist(vals, bins=20, range=(0, 100), color="#4c7fbf", edgecolor="white")
            ax.set_xlabel("score (% of maximum)")
        ax.yaxis.get_major_locator().set_params(integer=True)
    else:
        ax.text(0.5, 0.5, "no graded submissions", ha="center", va="center", transform=ax.transAxes)
        ax.set_xticks([])
    ax.set_ylabel("submissions")
    _save(fig, ax, "Score distribution", path)


def failure_png(rates: list[tuple[str, str, int, int]], path: Path) -> None:
    """Per check (id, title, failed, assessed): the share of submissions failing it."""
    from matplotlib.figure import Figure

    h = max(2.2, 0.42 * len(rates) + 1.0)
    fig = Figure(figsize=(6.4, h), dpi=100)
    ax = fig.subplots()
    if rates:
        labels = [shorten(t, 34) for _, t, _, _ in rates]
        pct = [100.0 * f / n if n else 0.0 for _, _, f, n in rates]
        y = list(range(len(rates)))[::-1]
        ax.barh(y, pct, color=["#c0392b" if p >= 50 else "#e67e22" if p >= 20 else "#4c7fbf" for p in pct])
        ax.set_yticks(y, labels, fontsize=9)
        ax.set_xlim(0, 100)
        for yi, p, (_, _, f, n) in zip(y, pct, rates):
            label = f"{p:.0f}%  ({f}/{n})"
            if p > 72:  # no room right of the bar: write inside it
                ax.text(p - 1.5, yi, label, va="center", ha="right", fontsize=8, color="white")
            else:
                ax.text(p + 1.5, yi, label, va="center", fontsize=8)
    else:
        ax.text(0.5, 0.5, "no rubric checks assessed", ha="center", va="center", transform=ax.transAxes)
        ax.set_yticks([])
    ax.set_xlabel("failing submissions (%)")
    _save(fig, ax, "Failure rate per check", path)


def _save(fig, ax, title: str, path: Path) -> None:
    ax.set_title(title, fontsize=11, loc="left")
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
