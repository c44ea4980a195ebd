"""The HTML report of one submission: ``out_dir/index.html`` with its pictures in ``out_dir/img``.

Contents, in the order a student reads them: the verdict and score (and the main diagnosis),
the rubric table, compile/link errors beside the student's source lines, one row of pictures
per case (student / analytic reference / pyrender reference / difference heatmap) with failing
cases first, the binding table, the interpretation the harness chose, and renderer, versions
and timings at the foot.

The page works offline (no network, CSS inline, no script at all) and everything that came
from a submission is HTML-escaped; a Content-Security-Policy forbids remote loads and scripts.
The report is written into a temporary directory beside ``out_dir`` and renamed into place,
so a half-written report never sits under the final name.
"""
from __future__ import annotations

import html
import math
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import Iterable

import numpy as np

from harness.atomic import MARKER, replace_dir
from harness.imagefile import png_bytes
from harness.report import images as imaging
from harness.result import CRASHED, ERROR, FAILED, PASSED, TIMEOUT, CaseImages, CaseResult, CheckResult

CSP = ("default-src 'none'; img-src 'self' data:; style-src 'unsafe-inline'; "
       "script-src 'none'; base-uri 'none'; form-action 'none'")
MAX_SOURCE_CHARS = 200_000
SOURCE_CONTEXT = 3  # lines shown either side of an error line

# ---------------------------------------------------------------------------------------------
# shared helpers (also used by class_index)

_CTRL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f\ud800-\udfff\ufffe\uffff]")
_ANSI = re.compile(r"\x1b\[[0-9;?]*[ -/]*[@-~]")


def clean(text: object) -> str:
    """Text as a str without ANSI colour codes and control characters (keeps \\n and \\t)."""
    s = "" if text is None else str(text)
    s = _ANSI.sub("", s)
    return _CTRL.sub("\ufffd", s)


def esc(text: object) -> str:
    """HTML-escape anything for element content or a quoted attribute."""
    return html.escape(clean(text), quote=True)


HARNESS_PROBLEM = "harness error — not your fault, tell your TA"


def verdict(result: CheckResult | None) -> tuple[str, str, str]:
    """(css class, short label, one-line explanation) for a result's status."""
    if result is None:
        return "error", "HARNESS ERROR", HARNESS_PROBLEM
    st = result.status
    if st == PASSED and result.passed:
        return "pass", "PASSED", "All assessed checks pass."
    if st == FAILED:
        kinds = {e.kind for e in result.errors}
        if "compile-error" in kinds:
            return "fail", "FAILED", "Your shaders did not compile (errors below)."
        if "link-error" in kinds:
            return "fail", "FAILED", "Your shaders compiled but did not link (errors below)."
        if "binding" in kinds:
            return "fail", "FAILED", "The harness could not find the inputs it feeds your shader."
        return "fail", "FAILED", "Some checks fail. Start with this one:"
    if st == TIMEOUT:
        return ("error", "TIMED OUT",
                "Grading did not finish in time. This is not counted against you — tell your TA. "
                "(If your shader has a loop, check that it always ends.)")
    if st == CRASHED:
        return "error", "CRASHED", "The grading process crashed: " + HARNESS_PROBLEM + "."
    if st == ERROR:
        return "error", "HARNESS ERROR", HARNESS_PROBLEM + "."
    return "error", clean(st).upper() or "UNKNOWN", HARNESS_PROBLEM + "."


def is_harness_problem(result: CheckResult | None) -> bool:
    return result is None or result.status in (ERROR, TIMEOUT, CRASHED)


def fmt_num(v: object, digits: int = 4) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, int):
        return str(v)
    try:
        f = float(v)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        return clean(v)
    if math.isnan(f):
        return "NaN"
    if math.isinf(f):
        return "∞" if f > 0 else "−∞"
    if f == int(f) and abs(f) < 1e9:
        return str(int(f))
    return f"{f:.{digits}g}"


def fmt_points(v: float) -> str:
    return fmt_num(round(float(v), 2), 6)


def fmt_seconds(s: float) -> str:
    s = float(s)
    if s < 1:
        return f"{s * 1000:.0f} ms"
    if s < 120:
        return f"{s:.1f} s"
    return f"{int(s // 60)} min {s % 60:.0f} s"


def total_time(result: CheckResult) -> float:
    t = result.timings or {}
    if "total" in t:
        return float(t["total"])
    return float(sum(float(v) for v in t.values() if isinstance(v, (int, float))))


BASE_CSS = """
:root { --fg:#1d232a; --muted:#5b6670; --line:#d9dee3; --bg:#f6f7f9; --card:#fff;
  --pass:#1a7f37; --pass-bg:#e6f4ea; --fail:#b42318; --fail-bg:#fdecea;
  --err:#8a5a00; --err-bg:#fff4d6; --na:#59636e; --na-bg:#eef0f2; --hl:#fff1a8; }
* { box-sizing: border-box; }
html { -webkit-text-size-adjust: 100%; }
body { margin:0; background:var(--bg); color:var(--fg);
  font: 15px/1.5 system-ui, -apple-system, "Segoe UI", Roboto, "DejaVu Sans", sans-serif; }
main { max-width: 1100px; margin: 0 auto; padding: 20px 20px 48px; }
h1 { font-size: 1.45rem; margin: 0 0 4px; overflow-wrap:anywhere; }
h2 { font-size: 1.15rem; margin: 28px 0 10px; padding-bottom: 4px; border-bottom: 1px solid var(--line); }
h3 { font-size: 1rem; margin: 0 0 6px; overflow-wrap:anywhere; }
p { margin: 6px 0; }
a { color: #0b5cad; }
code, pre, .mono { font-family: ui-monospace, "SFMono-Regular", Menlo, Consolas, "DejaVu Sans Mono", monospace;
  font-size: 0.86rem; }
.muted { color: var(--muted); }
.card { background: var(--card); border: 1px solid var(--line); border-radius: 8px; padding: 14px 16px; }
table { border-collapse: collapse; width: 100%; background: var(--card); }
th, td { text-align: left; vertical-align: top; padding: 7px 10px; border-bottom: 1px solid var(--line); }
th { font-size: 0.8rem; text-transform: uppercase; letter-spacing: .03em; color: var(--muted);
  background: #fbfbfc; }
td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
.badge { display:inline-block; font-weight:700; font-size:.78rem; letter-spacing:.04em;
  padding: 2px 8px; border-radius: 999px; white-space: nowrap; }
.badge.pass { color: var(--pass); background: var(--pass-bg); }
.badge.fail { color: var(--fail); background: var(--fail-bg); }
.badge.error { color: var(--err); background: var(--err-bg); }
.badge.na { color: var(--na); background: var(--na-bg); }
"""

REPORT_CSS = BASE_CSS + """
header.top { display:flex; gap: 18px; align-items: stretch; flex-wrap: wrap; margin-bottom: 8px; }
header.top .title { flex: 1 1 420px; min-width: 0; }
.verdict { flex: 0 0 auto; min-width: 200px; text-align:center; border-radius: 10px; padding: 12px 18px;
  border: 2px solid; }
.verdict .label { font-size: 1.35rem; font-weight: 800; letter-spacing: .05em; }
.verdict .score { font-size: 1.1rem; font-variant-numeric: tabular-nums; }
.verdict.pass { color: var(--pass); background: var(--pass-bg); border-color: var(--pass); }
.verdict.fail { color: var(--fail); background: var(--fail-bg); border-color: var(--fail); }
.verdict.error { color: var(--err); background: var(--err-bg); border-color: var(--err); }
.files { margin: 2px 0; color: var(--muted); overflow-wrap:anywhere; }
.summary { margin-top: 12px; border-left: 5px solid; }
.summary.fail { border-left-color: var(--fail); }
.summary.error { border-left-color: var(--err); background: var(--err-bg); }
.summary.pass { border-left-color: var(--pass); }
.hint { color: #24425f; }
.hint::before { content: "Hint: "; font-weight: 600; }
ul.evidence { margin: 4px 0 0 0; padding-left: 20px; color: var(--muted); font-size: .9rem; }
tr.failrow td:first-child { box-shadow: inset 4px 0 0 var(--fail); }
tr.narow { color: var(--na); }
.diag .msg { margin: 0; }
.errors .err { margin-bottom: 14px; }
.errmsg.neutral { color: var(--fg); }
.summary > p:first-child::first-letter { text-transform: uppercase; }
.errmsg { white-space: pre-wrap; overflow-wrap:anywhere; margin: 6px 0 0; color: var(--fail); }
.src { border: 1px solid var(--line); border-radius: 6px; overflow-x: auto; background: #fcfcfd; margin: 8px 0 0; }
.src table { background: transparent; width: auto; min-width: 100%; }
.src td { border: 0; padding: 0 10px; white-space: pre; font-family: ui-monospace, Menlo, Consolas, "DejaVu Sans Mono", monospace;
  font-size: .84rem; line-height: 1.45; }
.src td.ln { color: #98a1aa; text-align: right; user-select: none; border-right: 1px solid var(--line); }
.src tr.hit td { background: var(--hl); }
.src tr.hit td.ln { color: var(--fail); font-weight: 700; }
.src tr.note td { background: var(--fail-bg); color: var(--fail); white-space: pre-wrap; font-weight: 600; }
.src tr.gap td { color: #98a1aa; }
.case { margin-bottom: 14px; }
.case.failed { border-left: 5px solid var(--fail); }
.case.passed { border-left: 5px solid var(--pass); }
.case-head { display:flex; gap: 10px; align-items: baseline; flex-wrap: wrap; margin-bottom: 4px; }
.case-head h3 { margin: 0; }
.case-head .group { color: var(--muted); font-size: .85rem; }
.pics { display:flex; gap: 12px; flex-wrap: wrap; margin: 10px 0 6px; }
figure { margin: 0; width: 146px; }
figure .frame { width: 146px; height: 146px; display:flex; align-items:center; justify-content:center;
  background: #000; border: 1px solid #c9cfd5; border-radius: 4px; overflow: hidden; }
figure img { display:block; max-width: 144px; max-height: 144px; }
figure .none { color: #b7bec5; font-size: .85rem; text-align:center; padding: 8px; }
figcaption { font-size: .8rem; color: var(--muted); text-align: center; margin-top: 3px; }
.legend { display:inline-flex; align-items:center; gap:6px; vertical-align: middle; }
.legend img { width: 110px; height: 9px; border-radius: 2px; border: 1px solid #c9cfd5; }
.case-body { display:flex; gap: 18px; flex-wrap: wrap; align-items: flex-start; }
.case-body .side { flex: 1 1 260px; min-width: 0; margin-top: 10px; }
.metrics { width: 100%; font-size: .88rem; }
.metrics td, .metrics th { padding: 3px 10px; }
.metrics tr.bad td { color: var(--fail); font-weight: 600; }
ul.failures { margin: 0 0 8px; padding-left: 20px; color: var(--fail); overflow-wrap:anywhere; }
footer { margin-top: 32px; font-size: .85rem; color: var(--muted); }
footer table { width: auto; font-size: .85rem; background: transparent; }
footer td { padding: 2px 12px 2px 0; border: 0; }
nav.toc { font-size: .9rem; margin: 14px 0 0; color: var(--muted); }
nav.toc a { margin-right: 14px; }
"""


def page(title: str, body: str, css: str, head_extra: str = "", csp: str = CSP) -> str:
    from harness import __version__

    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<meta http-equiv=\"Content-Security-Policy\" content=\"{esc(csp)}\">\n"
        "<meta name=\"referrer\" content=\"no-referrer\">\n"
        "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
        f"<meta name=\"generator\" content=\"shader-harness {esc(__version__)}\">\n"
        f"<title>{esc(title)}</title>\n<style>{css}</style>\n{head_extra}</head>\n"
        f"<body>\n<main>\n{body}\n</main>\n</body>\n</html>\n"
    )


# ---------------------------------------------------------------------------------------------
# the submission report


def write_submission_report(result: CheckResult, out_dir: str | Path,
                            sources: dict[str, tuple[str, str]] | None = None,
                            title: str | None = None) -> Path:
    """Write ``out_dir/index.html`` (and ``out_dir/img/*.png``); return the index path.

    ``sources`` maps a stage (``vertex``/``fragment``) to ``(path, text)`` of the student's
    source, used to show compile errors beside their lines. When omitted, the files named in
    ``result.sources`` are read if they exist. An existing report at ``out_dir`` is replaced;
    a non-empty directory that is not a report raises :class:`FileExistsError`.
    """
    out_dir = Path(out_dir).absolute()
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    try:
        (tmp / "img").mkdir()
        body = _Report(result, tmp / "img", _load_sources(result, sources)).body(title)
        ttl = title or _default_title(result)
        (tmp / "index.html").write_text(page(ttl, body, REPORT_CSS), encoding="utf-8")
        (tmp / MARKER).write_text("written by shader-harness; this directory is replaced on re-run\n")
        os.chmod(tmp, 0o755)
        replace_dir(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir / "index.html"


def _default_title(result: CheckResult) -> str:
    names = [os.path.basename(str(p)) for p in (result.sources or {}).values() if p]
    return "Shader check — " + (" + ".join(names) if names else "submission")


def _load_sources(result: CheckResult, sources: dict[str, tuple[str, str]] | None
                  ) -> dict[str, tuple[str, str]]:
    if sources is not None:
        return {str(k): (str(p), str(t)[:MAX_SOURCE_CHARS]) for k, (p, t) in sources.items()}
    out: dict[str, tuple[str, str]] = {}
    for stage, p in (result.sources or {}).items():
        try:
            with open(p, encoding="utf-8", errors="replace") as f:
                out[stage] = (str(p), f.read(MAX_SOURCE_CHARS))
        except (OSError, TypeError, ValueError):
            continue
    return out


class _Report:
    def __init__(self, result: CheckResult, img_dir: Path, sources: dict[str, tuple[str, str]]):
        self.r = result
        self.img_dir = img_dir
        self.sources = sources
        self.n_img = 0
        self.case_anchor = {c.id: f"case-{i}" for i, c in enumerate(result.cases)}

    # -- pictures
    def save(self, img: np.ndarray, kind: str) -> str:
        self.n_img += 1
        name = f"{self.n_img:03d}-{kind}.png"
        (self.img_dir / name).write_bytes(png_bytes(img))  # the report's own new folder
        return f"img/{name}"

    # -- page
    def body(self, title: str | None) -> str:
        r = self.r
        parts = [self.header(title or _default_title(r))]
        parts.append(self.toc())
        parts.append(self.rubric())
        parts.append(self.errors())
        parts.append(self.cases())
        parts.append(self.bindings())
        parts.append(self.interpretation())
        parts.append(self.footer())
        return "\n".join(p for p in parts if p)

    def toc(self) -> str:
        links = []
        if self.r.checks:
            links.append('<a href="#rubric">Rubric</a>')
        if self.r.errors:
            links.append('<a href="#errors">Errors</a>')
        if self.r.cases:
            links.append('<a href="#cases">Cases</a>')
        if self.r.bindings:
            links.append('<a href="#bindings">Bindings</a>')
        links.append('<a href="#about">About this run</a>')
        return f'<nav class="toc">{"".join(links)}</nav>'

    def header(self, title: str) -> str:
        r = self.r
        cls, label, line = verdict(r)
        if is_harness_problem(r):
            score = "score not available"
        else:
            score = f"{fmt_points(r.score)} / {fmt_points(r.max_score)} points"
        files = []
        for stage, p in (r.sources or {}).items():
            files.append(f"<span class=\"mono\">{esc(stage)}: {esc(p)}</span>")
        suite = r.suite or {}
        suite_line = ""
        if suite.get("name"):
            suite_line = f'<p class="muted">Scene suite: {esc(suite.get("name"))}</p>'
        out = [
            '<header class="top">',
            '<div class="title">',
            f"<h1>{esc(title)}</h1>",
            f'<p class="files">{" &nbsp;·&nbsp; ".join(files)}</p>' if files else "",
            suite_line,
            "</div>",
            f'<div class="verdict {cls}" role="status"><div class="label">{esc(label)}</div>'
            f'<div class="score">{esc(score)}</div></div>',
            "</header>",
        ]
        # the one thing to read first
        summary = [f'<p><strong>{esc(line)}</strong></p>']
        d = r.main_diagnosis
        if d is not None and not is_harness_problem(r):
            chk = next(c for c in r.checks if not c.passed and c.diagnosis is d)
            summary.append(f'<p class="msg"><strong>{esc(chk.title or chk.id)}</strong> '
                           f'({fmt_points(chk.points)} / {fmt_points(chk.max_points)}): '
                           f'{esc(d.message)}</p>')
            if d.hint:
                summary.append(f'<p class="hint">{esc(d.hint)}</p>')
        elif is_harness_problem(r):
            msgs = [e.message for e in r.errors if e.message]
            if msgs:
                summary.append(f'<pre class="errmsg neutral">{esc(msgs[0])}</pre>')
        elif r.status == FAILED and any(not c.passed and c.assessed for c in r.checks):
            names = [c.title or c.id for c in r.checks if not c.passed and c.assessed]
            summary.append(f'<p class="msg">Failing: {esc(", ".join(names))}</p>')
        elif r.status == FAILED and r.errors:
            first = r.errors[0]
            where = _where(first)
            summary.append(f'<p class="msg">{esc(where)}{esc(_first_line(first.message))}</p>')
        if r.not_assessed:
            summary.append('<p class="muted">Not assessed automatically (your TA grades these): '
                           + esc(", ".join(r.not_assessed)) + "</p>")
        out.append(f'<section class="card summary {cls}">{"".join(summary)}</section>')
        return "\n".join(x for x in out if x)

    def rubric(self) -> str:
        r = self.r
        if not r.checks:
            return ""
        rows = []
        for c in r.checks:
            if not c.assessed:
                badge, rowcls = '<span class="badge na">NOT ASSESSED</span>', "narow"
            elif c.passed:
                badge, rowcls = '<span class="badge pass">PASS</span>', ""
            else:
                badge, rowcls = '<span class="badge fail">FAIL</span>', "failrow"
            diag = []
            if c.diagnosis is not None and not c.passed:
                diag.append(f'<p class="msg">{esc(c.diagnosis.message)}</p>')
                if c.diagnosis.hint:
                    diag.append(f'<p class="hint">{esc(c.diagnosis.hint)}</p>')
                if c.diagnosis.evidence:
                    diag.append('<ul class="evidence">' + "".join(
                        f"<li>{esc(e)}</li>" for e in c.diagnosis.evidence) + "</ul>")
            elif not c.assessed:
                diag.append('<p class="muted">Graded by your TA.</p>')
            if c.cases:
                links = ", ".join(
                    f'<a href="#{self.case_anchor[cid]}">{esc(cid)}</a>' if cid in self.case_anchor
                    else esc(cid) for cid in c.cases)
                diag.append(f'<p class="muted">Cases: {links}</p>')
            pts = "—" if not c.assessed else f"{fmt_points(c.points)} / {fmt_points(c.max_points)}"
            rows.append(
                f'<tr class="{rowcls}"><td><strong>{esc(c.title or c.id)}</strong>'
                f'<div class="muted mono">{esc(c.id)}</div></td>'
                f'<td class="num">{pts}</td><td>{badge}</td><td class="diag">{"".join(diag)}</td></tr>')
        return ('<section id="rubric"><h2>Rubric</h2><table><thead><tr><th>Check</th>'
                '<th class="num">Points</th><th>Result</th><th>Diagnosis</th></tr></thead><tbody>'
                + "\n".join(rows) + "</tbody></table></section>")

    # -- compile / link errors
    def _source_for(self, e) -> tuple[str, str] | None:
        if e.stage and e.stage in self.sources:
            return self.sources[e.stage]
        if e.file:
            base = os.path.basename(str(e.file))
            for p, t in self.sources.values():
                if str(p) == str(e.file) or os.path.basename(p) == base:
                    return (p, t)
        if len(self.sources) == 1 and e.line:
            return next(iter(self.sources.values()))
        return None

    def errors(self) -> str:
        r = self.r
        if not r.errors:
            return ""
        # group errors with a line by source, so each source excerpt is shown once
        by_src: dict[str, tuple[str, str, list]] = {}
        loose = []
        for e in r.errors:
            src = self._source_for(e) if e.line else None
            if src is not None:
                key = src[0]
                by_src.setdefault(key, (src[0], src[1], []))[2].append(e)
            else:
                loose.append(e)
        blocks = []
        for path, text, errs in by_src.values():
            kinds = sorted({e.kind for e in errs})
            stage = next((e.stage for e in errs if e.stage), None)
            head = f"{esc(stage) + ' shader — ' if stage else ''}<span class=\"mono\">{esc(path)}</span>"
            blocks.append(f'<div class="card err"><h3>{head} <span class="badge fail">'
                          f'{esc(", ".join(kinds))}</span></h3>{_source_excerpt(text, errs)}</div>')
        for e in loose:
            where = _where(e)
            badge = "error" if e.kind in ("harness", "timeout", "crashed") else "fail"
            blocks.append(f'<div class="card err"><h3><span class="badge {badge}">{esc(e.kind)}</span> '
                          f'<span class="mono">{esc(where)}</span></h3>'
                          f'<pre class="errmsg{" neutral" if badge == "error" else ""}">'
                          f'{esc(e.message)}</pre></div>')
        return ('<section id="errors" class="errors"><h2>Errors</h2>' + "\n".join(blocks)
                + "</section>")

    # -- cases
    def cases(self) -> str:
        r = self.r
        if not r.cases:
            return ""
        order = sorted(range(len(r.cases)), key=lambda i: (r.cases[i].passed, i))  # failing first
        n_fail = sum(1 for c in r.cases if not c.passed)
        legend_src = self.save(imaging.heatmap_legend(), "legend")
        blocks = []
        for i in order:
            c = r.cases[i]
            blocks.append(self.case_block(c, self.case_anchor[c.id], r.images.get(c.id), legend_src))
        full = fmt_num(imaging.HEATMAP_FULL_SCALE)
        intro = (f'<p class="muted">{len(r.cases)} cases, {n_fail} failing'
                 f'{" (shown first)" if n_fail else ""}. Difference = largest channel of '
                 f'|yours − analytic|: <span class="legend">0 <img src="{esc(legend_src)}" '
                 f'alt="colour scale from black to yellow"> ≥ {full}</span></p>')
        return '<section id="cases"><h2>Cases</h2>' + intro + "\n".join(blocks) + "</section>"

    def case_block(self, c: CaseResult, anchor: str, ims: CaseImages | None, legend_src: str) -> str:
        state = "passed" if c.passed else "failed"
        badge = '<span class="badge pass">PASS</span>' if c.passed else '<span class="badge fail">FAIL</span>'
        head = (f'<div class="case-head">{badge}<h3>{esc(c.id)}</h3>'
                + (f'<span class="group">{esc(c.group)}</span>' if c.group else "") + "</div>"
                + f"<p>{esc(c.purpose)}</p>")
        pics = self.pictures(ims, legend_src)
        fails = ""
        if c.failures:
            fails = '<ul class="failures">' + "".join(f"<li>{esc(f)}</li>" for f in c.failures) + "</ul>"
        metrics = ""
        if c.metrics:
            failing_text = " ".join(c.failures).lower()
            rows = []
            for k, v in c.metrics.items():
                bad = " class=\"bad\"" if (not c.passed and str(k).lower() in failing_text) else ""
                rows.append(f'<tr{bad}><td class="mono">{esc(k)}</td><td class="num">{esc(fmt_num(v))}</td></tr>')
            metrics = ('<table class="metrics"><thead><tr><th>Metric</th><th class="num">Value</th>'
                       '</tr></thead><tbody>' + "".join(rows) + "</tbody></table>")
        return (f'<article class="card case {state}" id="{anchor}" data-passed="{str(c.passed).lower()}">'
                f'{head}<div class="case-body">{pics}<div class="side">{fails}{metrics}</div></div>'
                '</article>')

    def pictures(self, ims: CaseImages | None, legend_src: str) -> str:
        if ims is None:
            return '<p class="muted">No images for this case.</p>'

        def fig(img: np.ndarray | None, kind: str, caption: str, missing: str = "not rendered",
                extra: str = "") -> str:
            if img is None:
                inner = f'<div class="none">{esc(missing)}</div>'
            else:
                try:
                    src = self.save(imaging.thumbnail(img), kind)
                    inner = f'<img src="{esc(src)}" alt="{esc(caption)}">'
                except Exception as ex:  # a broken image must not lose the whole report
                    inner = f'<div class="none">image unavailable ({esc(type(ex).__name__)})</div>'
            return (f'<figure><div class="frame">{inner}</div><figcaption>{esc(caption)}'
                    f'{extra}</figcaption></figure>')

        heat = None
        if ims.student is not None and ims.analytic is not None:
            try:
                heat = imaging.diff_heatmap(ims.student, ims.analytic)
            except Exception:
                heat = None
        return ('<div class="pics">'
                + fig(ims.student, "student", "Your render", "no image")
                + fig(ims.analytic, "analytic", "Analytic reference", "no image")
                + fig(ims.pyrender, "pyrender", "pyrender reference")
                + fig(heat, "diff", "Difference", "no image")
                + "</div>")

    # -- bindings and interpretation
    def bindings(self) -> str:
        r = self.r
        if not r.bindings:
            return ""
        rows = "".join(
            f'<tr><td>{esc(b.role)}</td><td class="mono">{esc(b.name)}</td><td>{esc(b.kind)}</td>'
            f'<td class="mono">{esc(b.gl_type)}</td><td>{esc(b.interpretation)}</td></tr>'
            for b in r.bindings)
        return ('<section id="bindings"><h2>How the harness fed your shader</h2>'
                '<table><thead><tr><th>Role</th><th>Your name</th><th>Kind</th><th>Type</th>'
                '<th>Interpretation</th></tr></thead><tbody>' + rows + "</tbody></table></section>")

    def interpretation(self) -> str:
        r = self.r
        parts = []
        if r.interpretation:
            rows = "".join(f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>" for k, v in r.interpretation.items())
            parts.append('<table><thead><tr><th>Ambiguity</th><th>The harness chose</th></tr></thead>'
                         f"<tbody>{rows}</tbody></table>")
        if r.fitted_scale is not None or r.expected_scale is not None:
            def vec(v):
                return "—" if v is None else "(" + ", ".join(fmt_num(x, 3) for x in v) + ")"
            parts.append('<p>Brightness scale c<sub>d</sub>·E<sub>L</sub>/π per channel — found in your '
                         f'images: <span class="mono">{esc(vec(r.fitted_scale))}</span>, expected: '
                         f'<span class="mono">{esc(vec(r.expected_scale))}</span></p>')
        if not parts:
            return ""
        return '<section id="interpretation"><h2>Interpretation</h2>' + "".join(parts) + "</section>"

    def footer(self) -> str:
        from harness import __version__

        r = self.r
        rows = [("Renderer", r.renderer or "—"),
                ("Harness version", r.harness_version or __version__)]
        suite = r.suite or {}
        if suite:
            rows.append(("Suite", " ".join(str(suite.get(k, "")) for k in ("name", "hash") if suite.get(k))))
        if r.timings:
            rows.append(("Time taken", fmt_seconds(total_time(r))))
            detail = ", ".join(f"{k} {fmt_seconds(v)}" for k, v in r.timings.items()
                               if k != "total" and isinstance(v, (int, float)))
            if detail:
                rows.append(("Time by step", detail))
        trs = "".join(f"<tr><td>{esc(k)}</td><td>{esc(v)}</td></tr>" for k, v in rows)
        return f'<footer id="about"><h2>About this run</h2><table>{trs}</table></footer>'


def _first_line(s: str) -> str:
    s = clean(s).strip()
    return s.splitlines()[0] if s else ""


def _where(e) -> str:
    bits = []
    if e.stage:
        bits.append(f"{e.stage} shader")
    if e.file:
        bits.append(os.path.basename(str(e.file)) + (f":{e.line}" if e.line else ""))
    elif e.line:
        bits.append(f"line {e.line}")
    return (", ".join(bits) + ": ") if bits else ""


def _source_excerpt(text: str, errs: Iterable) -> str:
    """The source around the error lines, each error's message directly under its line."""
    lines = clean(text).expandtabs(4).splitlines() or [""]
    msgs: dict[int, list[str]] = {}
    for e in errs:
        ln = int(e.line) if e.line else 0
        ln = min(max(ln, 1), len(lines))
        msgs.setdefault(ln, []).append(e.message)
    show: set[int] = set()
    for ln in msgs:
        show.update(range(max(1, ln - SOURCE_CONTEXT), min(len(lines), ln + SOURCE_CONTEXT) + 1))
    if len(lines) <= 40:  # a short shader: show all of it
        show = set(range(1, len(lines) + 1))
    rows = []
    prev = 0
    for ln in sorted(show):
        if ln > prev + 1:
            rows.append('<tr class="gap"><td class="ln">⋮</td><td></td></tr>')
        hit = ln in msgs
        cls = ' class="hit"' if hit else ""
        rows.append(f'<tr{cls}><td class="ln">{ln}</td>'
                    f"<td>{esc(lines[ln - 1])}</td></tr>")
        for m in msgs.get(ln, []):
            rows.append(f'<tr class="note"><td class="ln">▲</td><td>{esc(m)}</td></tr>')
        prev = ln
    if prev < len(lines):
        rows.append('<tr class="gap"><td class="ln">⋮</td><td></td></tr>')
    return '<div class="src"><table>' + "".join(rows) + "</table></div>"
