"""The judgement of a whole hand-in's C++ side (issue 23, items 5 and 6): what the student's
program really did, from its :class:`~harness.host.recording.Recording`.

Entry point::

    judgement = judge(recording, sources, rubric=load_rubric(suite).for_handin(), ctx=renderer.ctx)
    result.checks += judgement.items          # CheckItems of the host checks, scored
    result.stages["host"] = judgement.to_json()  # plain data: findings, the matrices table, frames

``items`` holds one :class:`~harness.result.CheckItem` per ``[[handin.check]]`` of rubric.toml
(points from it, a failing check's :class:`~harness.result.Diagnosis` with the catalogue's hint),
so a hand-in's CheckResult carries them beside the shader checks.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from harness.host.recording import Recording
from harness.judge.host import checks
from harness.judge.host.checks import Finding
from harness.judge.host.frames import FrameRenderer
from harness.judge.host.leniency import leniencies
from harness.judge.host.limits import Limits, load_limits
from harness.judge.host.source import Sources
from harness.judge.rubric_data import HANDIN_FAMILIES, Catalogue, Rubric, RubricError, load_catalogue
from harness.result import CheckItem, Diagnosis

__all__ = ["Finding", "HostJudgement", "judge"]


@dataclass
class HostJudgement:
    """The host checks, scored, and what showed it (``to_json``: plain data for the report)."""

    items: list[CheckItem]
    findings: list[Finding]
    minor: list[Finding] = field(default_factory=list)
    projection: list[dict] = field(default_factory=list)  # per frame: fov, aspect, near, far against eq. (4)
    view: list[dict] = field(default_factory=list)  # per frame: camera, row lengths, det against eqs. (5)-(6)
    frames: list[dict] = field(default_factory=list)  # per frame: the metrics against the harness's render
    notes: list[str] = field(default_factory=list)
    leniencies: list[Finding] = field(default_factory=list)  # what the run let pass, reported (no cost)

    @property
    def score(self) -> float:
        return sum(i.points for i in self.items)

    def to_json(self) -> dict[str, Any]:
        return {
            "checks": {
                i.id: ("passed" if i.passed else "failed") if i.assessed else "not assessed" for i in self.items
            },
            "findings": [f.to_json() for f in self.findings],
            "minor": [f.to_json() for f in self.minor],
            "projection": self.projection,
            "view": self.view,
            "frames": self.frames,
            "notes": list(self.notes),
            "leniencies": [f.to_json() for f in self.leniencies],
        }


_SHARED: dict[str, FrameRenderer] = {}


def _renderer(ctx) -> FrameRenderer:
    key = "default" if ctx is None else str(id(ctx))
    if key not in _SHARED:
        _SHARED[key] = FrameRenderer(ctx)
    return _SHARED[key]


def judge(
    rec: Recording,
    sources: dict[str, str],
    *,
    rubric: Rubric,
    ctx=None,
    frames: bool = True,
    limits: Limits | None = None,
    catalogue: Catalogue | None = None,
) -> HostJudgement:
    """Judge a recording. ``rubric`` is a hand-in's (``Rubric.for_handin()``); ``ctx`` a
    moderngl context to render the reference frames in (one of the harness's own is made once
    per process where None); ``frames=False`` skips the frame comparison (no GL)."""
    limits = limits or load_limits()
    catalogue = catalogue or load_catalogue()
    host = [c for c in rubric.checks if c.family in HANDIN_FAMILIES]
    if not host:
        raise RubricError(f"{rubric.path}: no host checks; grade a hand-in with Rubric.for_handin()")
    src = Sources(sources)
    ctx_ = checks.Context(rec, src, limits)
    found: list[Finding] = []
    notes: list[str] = []
    table_p: list[dict] = []
    table_v: list[dict] = []
    table_f: list[dict] = []
    minor: list[Finding] = []
    if not ctx_.readings:
        found.append(
            Finding(
                "no-draw",
                f"no draw call in {len(rec.frames)} frames (the program {rec.outcome}"
                + (f", exit status {rec.exit_status}" if rec.exit_status not in (None, 0) else "")
                + ")",
            )
        )
    else:
        found += checks.check_buffers(ctx_)
        found += checks.check_vao(ctx_)
        found += checks.check_uniforms(ctx_)
        p, table_p = checks.check_projection(ctx_)
        v, table_v = checks.check_view(ctx_)
        found += p + v + checks.check_animation(ctx_)
        d, table_f, others = checks.check_draw(ctx_, _renderer(ctx) if frames else None)
        found += d + others
        leak = checks.leaks(ctx_)
        minor += [leak] if leak else []
        if ctx_.unset:
            notes.append(f"not judged: {', '.join(ctx_.unset)} never reached the shader (the uniforms check)")
        for r in ctx_.per_frame()[:1]:
            notes += r.camera.notes
    if rec.outcome in ("crashed", "timeout", "killed"):
        notes.append(_ended(rec, sources))
    items = _items(host, found, minor, rubric, catalogue)
    return HostJudgement(items, found, minor, table_p, table_v, table_f, notes, leniencies(rec, src))


def _ended(rec: Recording, sources: dict[str, str]) -> str:
    """How the run ended early, at the student's own line where the trace names one."""
    how = f"the program {rec.outcome}" + (f" ({rec.signal})" if rec.signal else "")
    where = next(
        (
            line.strip()
            for line in rec.trace.splitlines()
            if line.strip().startswith("at ") and any(f" {name}:" in line for name in sources)
        ),
        None,
    )
    return how + (f" {where}" if where else "") + f" after {len(rec.frames)} frame(s)"


def _items(host, found: list[Finding], minor: list[Finding], rubric: Rubric, catalogue: Catalogue) -> list[CheckItem]:
    by_check: dict[str, list[Finding]] = {}
    for f in found:
        owner = rubric.owner(f.code)
        if owner is None or owner.family not in HANDIN_FAMILIES:
            raise RubricError(
                f"{rubric.path}: the host finding {f.code!r} belongs to no [[handin.check]]; add it to one's codes"
            )
        by_check.setdefault(owner.id, []).append(f)
    items = []
    nothing = any(f.code == "no-draw" for f in found)
    for spec in host:
        mine = by_check.get(spec.id, [])
        item = CheckItem(spec.id, spec.title, not mine, spec.points if not mine else 0.0, spec.points)
        if mine:
            first = mine[0]
            entry = catalogue.get(first.code)
            item.diagnosis = Diagnosis(
                first.code, f"{first.message}. {entry.message}", entry.hint, list(first.evidence)
            )
            item.notes += [f"also: {f.message} ({f.code})" for f in mine[1:]]
        for f in minor:
            m = rubric.minor_deviation(f.code)
            if m is not None and m.check == spec.id:
                if item.passed:
                    item.points = round(spec.points * (1 - m.cost), 6)
                item.notes.append(f"{f.message}. {m.note}")
        if nothing and not mine:  # nothing drawn: no check can see what it judges
            item.passed, item.points = False, 0.0
            item.notes.append("not shown: the program drew nothing (see the draw check)")
        items.append(item)
    return items
