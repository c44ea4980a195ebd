"""The submission report's content as plain view data; ``report.html.j2`` does the markup.

In the order a student reads it: the verdict and score (and the main diagnosis), the rubric,
compile/link errors beside the source lines, one row of pictures per case with failing cases
first, the bindings, the interpretation the harness chose, and renderer, versions and timings.
Every string here is plain text (the template escapes it); pictures are saved through the
``save`` callback, which returns their relative URL.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

from harness.report import images as imaging
from harness.report.excerpt import SourceRow, source_rows, where
from harness.report.format import (
    charged_to,
    exact_brightness,
    exact_cases_line,
    fmt_num,
    fmt_points,
    fmt_seconds,
    listed,
    source_where,
    total_time,
)
from harness.report.host_view import HostView, host_view, stage_of
from harness.report.sanitize import first_line
from harness.report.verdict import Verdict, kind_is_harness_fault, verdict
from harness.result import CaseImages, CaseResult, CheckItem, CheckResult, ErrorInfo
from harness.status import Status

Save = Callable[[np.ndarray, str], str]  # (image, kind) -> relative URL of the saved PNG


@dataclass
class Badge:
    css: str  # pass / fail / error / na
    label: str


@dataclass
class CaseLink:
    id: str
    href: str | None  # None: a case the result does not hold


@dataclass
class Summary:
    """The one thing to read first, under the verdict."""

    css: str
    line: str
    check: str = ""  # the check the main diagnosis is about, with its points
    check_points: str = ""
    message: str = ""
    hint: str = ""
    error_message: str = ""  # a harness problem or time-out: what the harness said
    failing: str = ""  # failing checks without a diagnosis
    first_error: str = ""  # a failure before grading (compile, link, binding): its first line
    not_assessed: str = ""


@dataclass
class RubricRow:
    title: str
    id: str
    points: str
    badge: Badge
    css: str  # "" / failrow / narow
    message: str = ""
    hint: str = ""
    evidence: list[str] = field(default_factory=list)
    ta_graded: bool = False
    cases: list[CaseLink] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)  # the check's own notes, passed or not
    where: str = ""  # file:line of the statement the diagnosis is about
    excerpt: str = ""  # that statement


@dataclass
class SourceBlock:
    stage: str
    path: str
    kinds: str
    rows: list[SourceRow]


@dataclass
class LooseError:
    badge: Badge  # css error: the harness's, fail: the student's
    where: str
    message: str


@dataclass
class Figure:
    caption: str
    src: str | None  # None: ``missing`` says why there is no picture
    missing: str = ""


@dataclass
class MetricRow:
    name: str
    value: str
    bad: bool  # over its limit in a failing case


@dataclass
class CaseBlock:
    anchor: str
    passed: bool
    id: str
    group: str
    purpose: str
    figures: list[Figure] | None  # None: no images kept for this case
    failures: list[str]
    metrics: list[MetricRow]


@dataclass
class VertexRow:
    css: str  # pass / fail / na
    mark: str  # ✓ / ✗ / ·
    name: str  # the student's output name (gl_Position first)
    type: str
    meaning: str
    evidence: list[str] = field(default_factory=list)
    where: str = ""  # file:line of the statement that writes it


@dataclass
class VertexView:
    """What the vertex shader hands on, as the transform feedback capture identified it."""

    rows: list[VertexRow]
    notes: list[str]
    fallback: str  # why there is nothing to show: the images decided every check
    cases: int = 0  # how many cases were captured


@dataclass
class FragmentRow:
    css: str  # pass / fail / na
    mark: str  # ✓ / ✗ / ·
    words: str  # the term in the assignment's words
    check: str = ""  # the rubric check it is charged to ("" where none is)
    minor: bool = False  # a harmless deviation, not charged
    evidence: list[str] = field(default_factory=list)


@dataclass
class FragmentView:
    """What the fragment shader computes, term by term, on inputs the harness wrote exactly."""

    rows: list[FragmentRow]
    notes: list[str]
    fallback: str  # why the images decided the fragment checks instead
    reason: str = ""  # why the shader was not fed exact inputs
    cases: str = ""  # "N of M cases match eq. (7) on exact inputs" ("" where not recorded)
    evidence: list[str] = field(default_factory=list)  # what every term's evidence says, shown once
    where: str = ""  # file:line of the statement that writes the colour
    excerpt: str = ""


@dataclass
class ReportView:
    title: str
    files: list[tuple[str, str]]  # (stage, path)
    suite_name: str
    verdict: Verdict
    score: str
    summary: Summary
    toc: list[tuple[str, str]]  # (href, label)
    rubric: list[RubricRow]
    source_blocks: list[SourceBlock]
    loose_errors: list[LooseError]
    cases: list[CaseBlock]
    failing_cases: int
    legend_src: str
    heatmap_full: str
    bindings: list[tuple[str, str, str, str, str]]  # role, name, kind, type, interpretation
    interpretation: list[tuple[str, str]]
    scale: tuple[str, str] | None  # (found, expected) brightness scale per channel
    about: list[tuple[str, str]]
    vertex: VertexView | None = None  # result.stages["vertex"], where the check captured it
    fragment: FragmentView | None = None  # result.stages["fragment"], where the check fed it
    host: HostView | None = None  # result.stages["host"]: a hand-in graded with its framework
    scale_label: str = "found in your images"  # or: of the fragment shader on exact inputs


def metric_limits(limits: Mapping[str, object] | None) -> dict[str, float]:
    """Metric name -> the largest value that passes, from floats or a suite's thresholds
    (objects with ``.value``); entries that are neither are left out."""
    out: dict[str, float] = {}
    for k, v in (limits or {}).items():
        try:
            out[str(k)] = float(getattr(v, "value", v))  # type: ignore[arg-type]
        except (TypeError, ValueError):
            continue
    return out


def default_title(result: CheckResult) -> str:
    names = [os.path.basename(str(p)) for p in (result.sources or {}).values() if p]
    return "Shader check — " + (" + ".join(names) if names else "submission")


def build_view(
    result: CheckResult,
    sources: dict[str, tuple[str, str]],
    save: Save,
    title: str | None = None,
    limits: Mapping[str, object] | None = None,
) -> ReportView:
    """The whole report of ``result``; ``limits`` marks metrics over them (metric -> limit)."""
    r = result
    v = verdict(r)
    anchors = {c.id: f"case-{i}" for i, c in enumerate(r.cases)}
    source_blocks, loose = _errors(r.errors, sources)
    order = sorted(range(len(r.cases)), key=lambda i: (r.cases[i].passed, i))  # failing first
    legend_src = save(imaging.heatmap_legend(), "legend") if r.cases else ""
    lim = metric_limits(limits if limits is not None else (r.suite or {}).get("thresholds"))
    cases = [_case(r.cases[i], anchors[r.cases[i].id], r.images.get(r.cases[i].id), lim, save) for i in order]
    scale = None
    if r.fitted_scale is not None or r.expected_scale is not None:
        exact = exact_brightness(r)
        scale = (_vector(exact if exact is not None else r.fitted_scale), _vector(r.expected_scale))
    return ReportView(
        title=title or default_title(r),
        files=[(str(k), str(p)) for k, p in (r.sources or {}).items()],
        suite_name=str((r.suite or {}).get("name") or ""),
        verdict=v,
        score=(
            "score not available" if v.harness_fault else f"{fmt_points(r.score)} / {fmt_points(r.max_score)} points"
        ),
        summary=_summary(r, v),
        toc=_toc(r),
        rubric=[_rubric_row(c, anchors) for c in r.checks],
        source_blocks=source_blocks,
        loose_errors=loose,
        cases=cases,
        failing_cases=sum(1 for c in r.cases if not c.passed),
        legend_src=legend_src,
        heatmap_full=fmt_num(imaging.HEATMAP_FULL_SCALE),
        bindings=[(b.role, b.name, b.kind, b.gl_type, b.interpretation) for b in r.bindings],
        interpretation=[(str(k), str(x)) for k, x in (r.interpretation or {}).items()],
        scale=scale,
        about=_about(r),
        vertex=_vertex(r),
        fragment=_fragment(r),
        host=host_view(r, sources, save),
        scale_label=_scale_label(r),
    )


_MARK = {True: ("pass", "✓"), False: ("fail", "✗"), None: ("na", "·")}


def _vertex(r: CheckResult) -> VertexView | None:
    stage = (r.stages or {}).get("vertex")
    if not isinstance(stage, dict):
        return None
    outputs = ([stage["position"]] if isinstance(stage.get("position"), dict) else []) + [
        o for o in listed(stage.get("outputs")) if isinstance(o, dict)
    ]
    rows = []
    for o in outputs:
        correct = o.get("correct")
        css, mark = _MARK[correct if correct is True or correct is False else None]
        evidence = [str(e) for e in listed(o.get("evidence"))]
        row = VertexRow(css, mark, *(str(o.get(k) or "") for k in ("name", "type", "meaning")), evidence)
        row.where = source_where(o.get("source"))
        rows.append(row)
    notes = [str(n) for n in listed(stage.get("notes"))]
    fallback = str(stage.get("fallback") or "")
    cases = len(listed(stage.get("cases")))
    return VertexView(rows, notes, fallback, cases) if rows or fallback else None


def _fragment(r: CheckResult) -> FragmentView | None:
    stage = (r.stages or {}).get("fragment")
    if not isinstance(stage, dict):
        return None
    terms = [term for term in listed(stage.get("terms")) if isinstance(term, dict)]
    said = [[str(e) for e in listed(term.get("evidence"))] for term in terms]
    shared = [e for e in said[0] if all(e in other for other in said[1:])] if len(said) > 1 else []
    rows = []
    for term, evidence in zip(terms, said, strict=True):
        correct = term.get("correct")
        css, mark = _MARK[correct if correct is True or correct is False else None]
        words = str(term.get("words") or term.get("term") or "?")
        own = [e for e in evidence if e not in shared]
        rows.append(FragmentRow(css, mark, words, charged_to(term), term.get("minor") is True, own))
    notes = [str(n) for n in listed(stage.get("notes"))]
    fallback = str(stage.get("fallback") or "")
    reason = str(stage.get("reason") or "")
    view = FragmentView(rows, notes, fallback, "" if reason == fallback else reason, exact_cases_line(stage), shared)
    source = next((term.get("source") for term in terms if isinstance(term.get("source"), dict)), None)
    if source_where(source):
        view.where, view.excerpt = source_where(source), str(source.get("excerpt") or "")
    return view if rows or notes or fallback or view.reason or view.cases else None


def _scale_label(r: CheckResult) -> str:
    if exact_brightness(r) is not None:
        return "of your fragment shader on exact inputs"
    return "found in your images"


def _toc(r: CheckResult) -> list[tuple[str, str]]:
    links = [("#rubric", "Rubric")] if r.checks else []
    links += [("#host", "Your program")] if stage_of(r) is not None else []
    links += [("#vertex-stage", "Vertex stage")] if _vertex(r) is not None else []
    links += [("#fragment-stage", "Fragment stage")] if _fragment(r) is not None else []
    links += [("#errors", "Errors")] if r.errors else []
    links += [("#cases", "Cases")] if r.cases else []
    links += [("#bindings", "Bindings")] if r.bindings else []
    return links + [("#about", "About this run")]


def _summary(r: CheckResult, v: Verdict) -> Summary:
    s = Summary(v.css, v.line)
    d = r.main_diagnosis
    told = v.status not in (Status.PASSED, Status.FAILED)  # the harness's word on what happened
    if d is not None and not told:
        chk = next(c for c in r.checks if not c.passed and c.diagnosis is d)
        s.check = chk.title or chk.id
        s.check_points = f"{fmt_points(chk.points)} / {fmt_points(chk.max_points)}"
        s.message, s.hint = d.message, d.hint
    elif told:
        s.error_message = next((e.message for e in r.errors if e.message), "")
    elif v.status == Status.FAILED and any(not c.passed and c.assessed for c in r.checks):
        s.failing = ", ".join(c.title or c.id for c in r.checks if not c.passed and c.assessed)
    elif v.status == Status.FAILED and r.errors:
        s.first_error = where(r.errors[0]) + first_line(r.errors[0].message)
    s.not_assessed = ", ".join(r.not_assessed)
    return s


def _rubric_row(c: CheckItem, anchors: dict[str, str]) -> RubricRow:
    if not c.assessed:
        badge, css = Badge("na", "NOT ASSESSED"), "narow"
    elif c.passed:
        badge, css = Badge("pass", "PASS"), ""
    else:
        badge, css = Badge("fail", "FAIL"), "failrow"
    row = RubricRow(
        c.title or c.id,
        c.id,
        "—" if not c.assessed else f"{fmt_points(c.points)} / {fmt_points(c.max_points)}",
        badge,
        css,
        ta_graded=not c.assessed,
        cases=[CaseLink(cid, f"#{anchors[cid]}" if cid in anchors else None) for cid in c.cases],
        notes=_notes(c),
    )
    if c.diagnosis is not None and not c.passed:
        row.message, row.hint, row.evidence = c.diagnosis.message, c.diagnosis.hint, list(c.diagnosis.evidence)
        if c.diagnosis.file and c.diagnosis.line:
            row.where, row.excerpt = f"{c.diagnosis.file}:{c.diagnosis.line}", c.diagnosis.excerpt or ""
        row.ta_graded = False
    return row


def _notes(c: CheckItem) -> list[str]:
    """The check's notes, each with the file:line of the statement it is about."""
    sources = listed(getattr(c, "note_sources", None))
    out = []
    for i, n in enumerate(listed(getattr(c, "notes", None))):
        where = source_where(sources[i]) if i < len(sources) else ""
        out.append(f"{n} ({where})" if where else str(n))
    return out


def _source_for(e: ErrorInfo, sources: dict[str, tuple[str, str]]) -> tuple[str, str] | None:
    if e.stage and e.stage in sources:
        return sources[e.stage]
    if e.file:
        base = os.path.basename(str(e.file))
        for p, t in sources.values():
            if str(p) == str(e.file) or os.path.basename(p) == base:
                return (p, t)
    if len(sources) == 1 and e.line:
        return next(iter(sources.values()))
    return None


def _errors(errors: list[ErrorInfo], sources: dict[str, tuple[str, str]]) -> tuple[list[SourceBlock], list[LooseError]]:
    """Errors with a line grouped by source (each excerpt shown once), and the others."""
    by_src: dict[str, tuple[str, str, list[ErrorInfo]]] = {}
    loose: list[LooseError] = []
    for e in errors:
        src = _source_for(e, sources) if e.line else None
        if src is not None:
            by_src.setdefault(src[0], (src[0], src[1], []))[2].append(e)
        else:
            css = "error" if kind_is_harness_fault(e.kind) else "fail"
            loose.append(LooseError(Badge(css, e.kind), where(e), e.message))
    blocks = []
    for path, text, errs in by_src.values():
        stage = next((e.stage for e in errs if e.stage), None) or ""
        blocks.append(SourceBlock(stage, path, ", ".join(sorted({e.kind for e in errs})), source_rows(text, errs)))
    return blocks, loose


def _case(c: CaseResult, anchor: str, ims: CaseImages | None, limits: dict[str, float], save: Save) -> CaseBlock:
    metrics = []
    for k, value in c.metrics.items():
        limit = limits.get(str(k))
        bad = not c.passed and limit is not None and _over(value, limit)
        metrics.append(MetricRow(str(k), fmt_num(value), bad))
    return CaseBlock(
        anchor,
        c.passed,
        c.id,
        c.group,
        c.purpose,
        None if ims is None else _figures(ims, save),
        list(c.failures),
        metrics,
    )


def _over(value: object, limit: float) -> bool:
    try:
        return float(value) > limit  # type: ignore[arg-type]  # as the judge decides
    except (TypeError, ValueError):
        return False


def _figures(ims: CaseImages, save: Save) -> list[Figure]:
    heat = None
    if ims.student is not None and ims.analytic is not None:
        try:
            # outside both silhouettes both are 0: the framebuffer is cleared to 0 and written only
            # where a fragment passes the depth test (coverage); a reference's shade is 0 there
            drawn = None
            if ims.coverage_student is not None and ims.coverage_reference is not None:
                drawn = ims.coverage_student | ims.coverage_reference
            heat = imaging.diff_heatmap(ims.student, ims.analytic, drawn=drawn)
        except Exception:
            heat = None
    return [
        _figure(ims.student, "student", "Your render", "no image", save),
        _figure(ims.analytic, "analytic", "Analytic reference", "no image", save),
        _figure(ims.pyrender, "pyrender", "pyrender reference", "not rendered", save),
        _figure(heat, "diff", "Difference", "no image", save),
    ]


def _figure(img: np.ndarray | None, kind: str, caption: str, missing: str, save: Save) -> Figure:
    if img is None:
        return Figure(caption, None, missing)
    try:
        return Figure(caption, save(imaging.thumbnail(img), kind))
    except Exception as ex:  # a broken image must not lose the whole report
        return Figure(caption, None, f"image unavailable ({type(ex).__name__})")


def _vector(v: list[float] | None) -> str:
    return "—" if v is None else "(" + ", ".join(fmt_num(x, 3) for x in v) + ")"


def _about(r: CheckResult) -> list[tuple[str, str]]:
    from harness import __version__

    rows = [("Renderer", r.renderer or "—"), ("Harness version", r.harness_version or __version__)]
    suite = r.suite or {}
    if suite:
        rows.append(("Suite", " ".join(str(suite.get(k, "")) for k in ("name", "hash") if suite.get(k))))
    if r.timings:
        rows.append(("Time taken", fmt_seconds(total_time(r))))
        detail = ", ".join(
            f"{k} {fmt_seconds(t)}" for k, t in r.timings.items() if k != "total" and isinstance(t, (int, float))
        )
        if detail:
            rows.append(("Time by step", detail))
    return rows
