"""The class index: one page listing every submission, with charts.

``out_dir/index.html`` lists each submission's score, verdict, main diagnosis and a link to its
report, sortable by any column (plain JavaScript in ``index-assets/sort.js``, allowed by the
page's Content-Security-Policy as ``script-src 'self'``; no inline script, no inline handlers).
Above the table: counts, a score histogram and the failure rate of each rubric check
(:mod:`harness.report.charts`), each also given as a table. The markup is
``templates/index.html.j2``; this module prepares plain view data for it.

``out_dir`` also holds the submissions' own report folders (``students/<student>/``, where no
student id can take a name the index uses), so the index does not replace the directory: it
writes its assets first and ``index.html`` last, each file atomically. Each entry's ``report``
link is relative to ``out_dir`` (``students/alice/index.html``).
"""

from __future__ import annotations

import os
import statistics
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from harness.atomic import atomic_write
from harness.report.charts import failure_svg, histogram_svg
from harness.report.csp import INDEX_CSP
from harness.report.format import fmt_points
from harness.report.sanitize import clean, shorten
from harness.report.templating import asset_text, render
from harness.report.verdict import Verdict, verdict
from harness.result import CheckResult
from harness.status import Status

ASSETS = "index-assets"
SORT_ORDER = {"pass": 2, "fail": 1, "error": 0}  # the verdict column sorts harness errors lowest


@dataclass
class IndexEntry:
    student: str
    result: CheckResult
    report: str | None  # relative link to the submission's index.html (from the index's folder)


@dataclass
class Stat:
    css: str
    value: str
    label: str


@dataclass
class Row:
    student: str
    verdict: Verdict
    verdict_order: int
    scored: bool  # False: no score to show (a harness problem, or no maximum)
    sort_score: str  # score / max_score for sorting, "-1" where there is none
    score: str
    bar_width: str  # the score bar's width, e.g. "80%"
    diagnosis: str
    href: str | None


def safe_href(link: str | None) -> str | None:
    """A relative link, percent-encoded so it can neither carry a scheme nor leave the page."""
    if not link:
        return None
    s = clean(link).replace("\\", "/")
    while s.startswith("/"):
        s = s[1:]
    href = quote(s, safe="/._-~")
    return href or None


def _graded(r: CheckResult) -> bool:
    """Whether the result counts in the class's scores (a harness problem does not)."""
    return not verdict(r).harness_fault


def _fraction(r: CheckResult) -> float | None:
    if not _graded(r) or not r.max_score:
        return None
    return float(r.score) / float(r.max_score)


def check_failure_rates(entries: list[IndexEntry]) -> list[tuple[str, str, int, int]]:
    """Per rubric check (first-seen order): (id, title, failed, assessed) over graded submissions."""
    stats: dict[str, list] = {}
    for e in entries:
        if not _graded(e.result):
            continue
        for c in e.result.checks:
            if not c.assessed:
                continue
            s = stats.setdefault(c.id, [c.title or c.id, 0, 0])
            s[2] += 1
            s[1] += 0 if c.passed else 1
    return [(cid, t, f, n) for cid, (t, f, n) in stats.items()]


def _diagnosis_text(r: CheckResult) -> str:
    v = verdict(r)
    if v.status not in (Status.PASSED, Status.FAILED):  # the harness's word on what happened
        msg = next((e.message for e in r.errors if e.message), "")
        return v.line + (f" ({shorten(msg.splitlines()[0], 140)})" if msg.strip() else "")
    d = r.main_diagnosis
    if d is not None:
        return d.message
    if r.errors:
        e = r.errors[0]
        where = f"{os.path.basename(str(e.file))}:{e.line}: " if e.file and e.line else ""
        first = clean(e.message).strip().splitlines()
        return f"{e.kind}: {where}{shorten(first[0] if first else '', 160)}"
    failing = [c.title or c.id for c in r.checks if c.assessed and not c.passed]
    if failing:
        return "failing: " + ", ".join(failing)
    return ""


def _row(e: IndexEntry) -> Row:
    r = e.result
    v = verdict(r)
    frac = _fraction(r)
    return Row(
        e.student,
        v,
        SORT_ORDER[v.css],
        frac is not None,
        "-1" if frac is None else f"{frac:.6f}",
        f"{fmt_points(r.score)} / {fmt_points(r.max_score)}",
        "" if frac is None else f"{100 * frac:.0f}%",
        _diagnosis_text(r),
        safe_href(e.report),
    )


def _stats(entries: list[IndexEntry]) -> list[Stat]:
    verdicts = [verdict(e.result) for e in entries]
    n = len(entries)
    n_pass = sum(1 for v in verdicts if v.status == Status.PASSED)
    n_err = sum(1 for v in verdicts if v.harness_fault)
    fr = [f for f in (_fraction(e.result) for e in entries) if f is not None]
    median = f"{100 * statistics.median(fr):.0f}%" if fr else "—"
    return [
        Stat("", str(n), "submissions"),
        Stat("pass", str(n_pass), "passed"),
        Stat("fail", str(n - n_pass - n_err), "failed"),
        Stat("error", str(n_err), "harness errors"),
        Stat("", median, "median score"),
    ]


def _score_counts(graded: list[CheckResult]) -> list[tuple[str, int]]:
    counts: dict[str, int] = {}
    for r in sorted(graded, key=lambda r: float(r.score)):
        k = f"{fmt_points(r.score)} / {fmt_points(r.max_score)}"
        counts[k] = counts.get(k, 0) + 1
    return list(counts.items())


def write_class_index(entries: list[IndexEntry], out_dir: str | Path) -> Path:
    """Write ``out_dir/index.html`` (with ``out_dir/index-assets/``); return the index path."""
    out_dir = Path(out_dir)
    assets = out_dir / ASSETS
    assets.mkdir(parents=True, exist_ok=True)
    atomic_write(assets / "sort.js", asset_text("sort.js").encode())
    graded = [e.result for e in entries if _graded(e.result)]
    atomic_write(assets / "histogram.svg", histogram_svg(graded).encode())
    rates = check_failure_rates(entries)
    atomic_write(assets / "check-failures.svg", failure_svg(rates).encode())
    n_err = len(entries) - len(graded)
    page = render(
        "index.html.j2",
        title="Class results — shader-harness",
        csp=INDEX_CSP,
        script=f"{ASSETS}/sort.js",
        histogram=f"{ASSETS}/histogram.svg",
        failures=f"{ASSETS}/check-failures.svg",
        count=len(entries),
        stats=_stats(entries),
        score_counts=_score_counts(graded),
        rates=[(cid, t, f, n, f"{(100 * f / n if n else 0):.0f}%") for cid, t, f, n in rates],
        error_note=f" {n_err} harness error(s) not counted." if n_err else "",
        rows=[_row(e) for e in entries],
    )
    index = out_dir / "index.html"
    atomic_write(index, page.encode("utf-8"))
    return index
