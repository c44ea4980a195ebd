"""The class index: one page listing every submission, with charts.

``out_dir/index.html`` lists each submission's score, verdict, main diagnosis and a link to its
report, sortable by any column (plain JavaScript in ``index-assets/sort.js``, allowed by the
page's Content-Security-Policy as ``script-src 'self'``; no inline script, no inline handlers).
Above the table: counts, a score histogram and the failure rate of each rubric check, drawn with
matplotlib's Agg backend, each also given as a table.

``out_dir`` usually also holds the submissions' own report folders, so the index does not
replace the directory: it writes its assets first and ``index.html`` last, each file atomically.
"""
from __future__ import annotations

import os
import statistics
from dataclasses import dataclass
from pathlib import Path
from urllib.parse import quote

from harness.atomic import atomic_path, atomic_write
from harness.report.html import (BASE_CSS, CSP, clean, esc, fmt_points, is_harness_problem, page,
                          verdict)
from harness.result import CheckResult

ASSETS = "index-assets"
INDEX_CSP = CSP.replace("script-src 'none'", "script-src 'self'")


@dataclass
class IndexEntry:
    student: str
    result: CheckResult
    report: str | None  # relative link to the submission's index.html (from the index's folder)


SORT_JS = r"""// shader-harness class index: sort the table by a column (click or Enter/Space on a header).
(function () {
  "use strict";
  var table = document.getElementById("submissions");
  if (!table) { return; }
  var tbody = table.tBodies[0];
  var heads = table.tHead.rows[0].cells;
  function key(row, col, numeric) {
    var cell = row.cells[col];
    var v = cell.getAttribute("data-sort");
    if (v === null) { v = cell.textContent.trim(); }
    if (numeric) { var f = parseFloat(v); return isNaN(f) ? -Infinity : f; }
    return v.toLowerCase();
  }
  function sortBy(col) {
    var th = heads[col];
    var numeric = th.getAttribute("data-type") === "number";
    var asc = th.getAttribute("aria-sort") !== "ascending";
    var rows = Array.prototype.slice.call(tbody.rows);
    rows.forEach(function (r, i) { r.setAttribute("data-pos", String(i)); });
    rows.sort(function (a, b) {
      var x = key(a, col, numeric), y = key(b, col, numeric);
      if (x < y) { return asc ? -1 : 1; }
      if (x > y) { return asc ? 1 : -1; }
      return parseInt(a.getAttribute("data-pos"), 10) - parseInt(b.getAttribute("data-pos"), 10);
    });
    rows.forEach(function (r) { tbody.appendChild(r); });
    for (var i = 0; i < heads.length; i++) { heads[i].removeAttribute("aria-sort"); }
    th.setAttribute("aria-sort", asc ? "ascending" : "descending");
  }
  Array.prototype.forEach.call(heads, function (th, col) {
    var b = th.querySelector("button");
    if (b) { b.addEventListener("click", function () { sortBy(col); }); }
  });
  document.documentElement.classList.add("js");
})();
"""

INDEX_CSS = BASE_CSS + """
main { max-width: 1240px; }
.lead { color: var(--muted); margin: 0 0 14px; }
.stats { display:flex; gap: 12px; flex-wrap: wrap; margin: 14px 0; }
.stat { background: var(--card); border: 1px solid var(--line); border-radius: 8px; padding: 10px 16px;
  min-width: 120px; }
.stat .n { font-size: 1.5rem; font-weight: 700; font-variant-numeric: tabular-nums; }
.stat .l { font-size: .8rem; color: var(--muted); text-transform: uppercase; letter-spacing: .03em; }
.stat.pass .n { color: var(--pass); } .stat.fail .n { color: var(--fail); } .stat.error .n { color: var(--err); }
.charts { display:flex; gap: 16px; flex-wrap: wrap; }
.charts figure { margin: 0; flex: 1 1 420px; background: var(--card); border: 1px solid var(--line);
  border-radius: 8px; padding: 10px; }
.charts img { width: 100%; height: auto; display: block; }
.charts figcaption { font-size: .85rem; color: var(--muted); margin-top: 4px; }
details { margin-top: 6px; font-size: .88rem; }
details table { font-size: .85rem; }
th button { all: unset; cursor: pointer; display: inline-flex; gap: 4px; align-items: center; }
th button:focus-visible { outline: 2px solid #0b5cad; outline-offset: 2px; }
th button::after { content: "↕"; opacity: .35; font-size: .9em; }
th[aria-sort="ascending"] button::after { content: "▲"; opacity: .9; }
th[aria-sort="descending"] button::after { content: "▼"; opacity: .9; }
#submissions td.student { font-weight: 600; overflow-wrap: anywhere; }
#submissions td.diag { max-width: 560px; overflow-wrap: anywhere; }
#submissions tbody tr:hover td { background: #f2f6fb; }
#submissions tr.error td { background: #fffaeb; }
.bar { display:inline-block; height: 8px; border-radius: 4px; background: var(--line); width: 70px;
  vertical-align: middle; margin-left: 8px; overflow: hidden; }
.bar > span { display:block; height: 100%; background: #4c7fbf; }
footer { margin-top: 28px; font-size: .85rem; color: var(--muted); }
"""


def safe_href(link: str | None) -> str | None:
    """A relative link, percent-encoded so it can neither carry a scheme nor leave the page."""
    if not link:
        return None
    s = clean(link).replace("\\", "/")
    while s.startswith("/"):
        s = s[1:]
    href = quote(s, safe="/._-~")
    return href or None


def _fraction(r: CheckResult) -> float | None:
    if is_harness_problem(r) or not r.max_score:
        return None
    return float(r.score) / float(r.max_score)


def _histogram_png(entries: list[IndexEntry], path: Path) -> str:
    from matplotlib.figure import Figure  # no pyplot: Agg canvas, no global backend change

    graded = [e.result for e in entries if not is_harness_problem(e.result)]
    maxes = sorted({float(r.max_score) for r in graded if r.max_score})
    same_max = len(maxes) == 1
    fig = Figure(figsize=(6.4, 3.0), dpi=100)
    ax = fig.subplots()
    if graded:
        if same_max:
            top = maxes[0]
            vals = [float(r.score) for r in graded]
            nb = int(min(20, max(1, round(top))))
            ax.hist(vals, bins=nb, range=(0, top), color="#4c7fbf", edgecolor="white")
            ax.set_xlabel(f"score (out of {fmt_points(top)})")
        else:
            vals = [100 * (_fraction(r) or 0.0) for r in graded]
            ax.hist(vals, bins=20, range=(0, 100), color="#4c7fbf", edgecolor="white")
            ax.set_xlabel("score (% of maximum)")
        ax.yaxis.get_major_locator().set_params(integer=True)
    else:
        ax.text(0.5, 0.5, "no graded submissions", ha="center", va="center", transform=ax.transAxes)
        ax.set_xticks([])
    ax.set_ylabel("submissions")
    return _save_chart(fig, ax, "Score distribution", path)


def check_failure_rates(entries: list[IndexEntry]) -> list[tuple[str, str, int, int]]:
    """Per rubric check (first-seen order): (id, title, failed, assessed) over graded submissions."""
    stats: dict[str, list] = {}
    for e in entries:
        if is_harness_problem(e.result):
            continue
        for c in e.result.checks:
            if not c.assessed:
                continue
            s = stats.setdefault(c.id, [c.title or c.id, 0, 0])
            s[2] += 1
            s[1] += 0 if c.passed else 1
    return [(cid, t, f, n) for cid, (t, f, n) in stats.items()]


def _failure_png(rates: list[tuple[str, str, int, int]], path: Path) -> str:
    from matplotlib.figure import Figure  # no pyplot: Agg canvas, no global backend change

    h = max(2.2, 0.42 * len(rates) + 1.0)
    fig = Figure(figsize=(6.4, h), dpi=100)
    ax = fig.subplots()
    if rates:
        labels = [_short(t, 34) for _, t, _, _ in rates]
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
    return _save_chart(fig, ax, "Failure rate per check", path)


def _save_chart(fig, ax, title: str, path: Path) -> str:
    ax.set_title(title, fontsize=11, loc="left")
    for side in ("top", "right"):
        ax.spines[side].set_visible(False)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp, format="png")
    return f"{ASSETS}/{path.name}"


def _short(s: str, n: int) -> str:
    s = clean(s)
    return s if len(s) <= n else s[: n - 1] + "…"


def _diagnosis_text(r: CheckResult) -> str:
    if is_harness_problem(r):
        msg = next((e.message for e in r.errors if e.message), "")
        _, _, line = verdict(r)
        return line + (f" ({_short(msg.splitlines()[0], 140)})" if msg.strip() else "")
    d = r.main_diagnosis
    if d is not None:
        return d.message
    if r.errors:
        e = r.errors[0]
        where = f"{os.path.basename(str(e.file))}:{e.line}: " if e.file and e.line else ""
        first = clean(e.message).strip().splitlines()
        return f"{e.kind}: {where}{_short(first[0] if first else '', 160)}"
    failing = [c.title or c.id for c in r.checks if c.assessed and not c.passed]
    if failing:
        return "failing: " + ", ".join(failing)
    return ""


def write_class_index(entries: list[IndexEntry], out_dir: str | Path) -> Path:
    """Write ``out_dir/index.html`` (with ``out_dir/index-assets/``); return the index path."""
    from harness import __version__

    out_dir = Path(out_dir)
    assets = out_dir / ASSETS
    assets.mkdir(parents=True, exist_ok=True)
    atomic_write(assets / "sort.js", SORT_JS.encode())
    hist = _histogram_png(entries, assets / "histogram.png")
    rates = check_failure_rates(entries)
    fails = _failure_png(rates, assets / "check-failures.png")

    n = len(entries)
    n_pass = sum(1 for e in entries if e.result.status == "passed" and e.result.passed)
    n_err = sum(1 for e in entries if is_harness_problem(e.result))
    n_fail = n - n_pass - n_err
    fr = [f for f in (_fraction(e.result) for e in entries) if f is not None]
    median = f"{100 * statistics.median(fr):.0f}%" if fr else "—"

    stats = "".join(
        f'<div class="stat {c}"><div class="n">{esc(v)}</div><div class="l">{esc(l)}</div></div>'
        for c, v, l in [("", n, "submissions"), ("pass", n_pass, "passed"), ("fail", n_fail, "failed"),
                        ("error", n_err, "harness errors"), ("", median, "median score")])

    counts: dict[str, int] = {}
    for e in sorted((e for e in entries if not is_harness_problem(e.result)),
                    key=lambda e: float(e.result.score)):
        k = f"{fmt_points(e.result.score)} / {fmt_points(e.result.max_score)}"
        counts[k] = counts.get(k, 0) + 1
    hist_rows = "".join(f'<tr><td>{esc(k)}</td><td class="num">{v}</td></tr>' for k, v in counts.items())
    rate_rows = "".join(
        f'<tr><td>{esc(t)} <span class="muted mono">{esc(cid)}</span></td>'
        f'<td class="num">{f}/{nn}</td><td class="num">{(100 * f / nn if nn else 0):.0f}%</td></tr>'
        for cid, t, f, nn in rates)
    err_note = f" {n_err} harness error(s) not counted." if n_err else ""
    charts = (
        '<section class="charts">'
        f'<figure><img src="{esc(hist)}" alt="Histogram of scores">'
        f'<figcaption>Scores of graded submissions.{esc(err_note)}</figcaption>'
        f'<details><summary>as a table</summary><table><thead><tr><th>Score</th><th class="num">Submissions</th>'
        f'</tr></thead><tbody>{hist_rows}</tbody></table></details></figure>'
        f'<figure><img src="{esc(fails)}" alt="Failure rate of each rubric check">'
        f'<figcaption>Share of graded submissions failing each check.{esc(err_note)}</figcaption>'
        f'<details><summary>as a table</summary><table><thead><tr><th>Check</th><th class="num">Failed</th>'
        f'<th class="num">Rate</th></tr></thead><tbody>{rate_rows}</tbody></table></details></figure>'
        "</section>")

    rows = []
    for e in entries:
        r = e.result
        cls, label, _ = verdict(r)
        frac = _fraction(r)
        if frac is None:
            score_cell = '<td class="num" data-sort="-1">—</td>'
        else:
            score_cell = (f'<td class="num" data-sort="{frac:.6f}">{fmt_points(r.score)} / '
                          f'{fmt_points(r.max_score)}<span class="bar"><span style="width:{100 * frac:.0f}%">'
                          "</span></span></td>")
        order = {"pass": 2, "fail": 1, "error": 0}[cls]
        href = safe_href(e.report)
        link = f'<a href="{esc(href)}">report</a>' if href else '<span class="muted">none</span>'
        rows.append(
            f'<tr class="{cls}"><td class="student">{esc(e.student)}</td>{score_cell}'
            f'<td data-sort="{order}"><span class="badge {cls}">{esc(label)}</span></td>'
            f'<td class="diag">{esc(_diagnosis_text(r))}</td><td>{link}</td></tr>')

    table = (
        '<table id="submissions"><thead><tr>'
        '<th data-type="text"><button type="button">Student</button></th>'
        '<th class="num" data-type="number"><button type="button">Score</button></th>'
        '<th data-type="number"><button type="button">Verdict</button></th>'
        '<th data-type="text"><button type="button">Main diagnosis</button></th>'
        '<th>Report</th></tr></thead><tbody>' + "\n".join(rows) + "</tbody></table>")

    body = (
        "<h1>Assignment 3 — class results</h1>"
        f'<p class="lead">{n} submission(s). Click a column header to sort. '
        "Harness errors are not the student's fault: rerun them or check the harness.</p>"
        f'<section class="stats">{stats}</section>{charts}'
        f"<h2>Submissions</h2>{table}"
        f"<footer>shader-harness {esc(__version__)}</footer>")
    head_extra = f'<script src="{ASSETS}/sort.js" defer></script>\n'
    html_text = page("Class results — shader-harness", body, INDEX_CSS, head_extra, csp=INDEX_CSP)
    index = out_dir / "index.html"
    atomic_write(index, html_text.encode("utf-8"))
    return index
