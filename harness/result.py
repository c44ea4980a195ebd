"""What a check produces: plain dataclasses that serialize to the ``--json`` document.

Every output (terminal table, JSON, HTML report, JUnit, Gradescope, the batch store) is
written from a :class:`CheckResult`, so they cannot disagree.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field, replace
from typing import Any

import numpy as np

from harness.status import Status

PASSED, FAILED, ERROR = Status.PASSED, Status.FAILED, Status.ERROR
TIMEOUT, CRASHED = Status.TIMEOUT, Status.CRASHED


@dataclass
class ErrorInfo:
    kind: str  # compile-error, link-error, binding, usage, harness, timeout, crashed, discovery
    message: str
    file: str | None = None
    line: int | None = None
    stage: str | None = None  # vertex / fragment


@dataclass
class BindingInfo:
    role: str  # position, normal, model, view, projection, light_position, ...
    name: str  # the student's name (block members as Block.member)
    kind: str  # attribute / uniform / block-member / sampler
    gl_type: str
    interpretation: str = ""  # e.g. "inverse transpose of V*M (view-space lighting)"


@dataclass
class Diagnosis:
    code: str
    message: str
    hint: str
    evidence: list[str] = field(default_factory=list)
    score: float | None = None  # how well the hypothesis explains the images (lower is better)
    scale: list[float] | None = None  # c_d E_L / pi per channel the explaining lighting hypothesis fitted
    # the statement of the student's source the finding is about (issue 25): file and line as the
    # student numbers them, the statement on one line
    file: str | None = None
    line: int | None = None
    excerpt: str | None = None


@dataclass
class CaseResult:
    id: str
    purpose: str
    passed: bool
    metrics: dict[str, float]  # against the analytic reference
    failures: list[str] = field(default_factory=list)  # which metrics failed, in words
    group: str = ""
    # against the other references, where the analytic one alone did not pass the case
    by_source: dict[str, dict[str, float]] = field(default_factory=dict)


@dataclass
class CheckItem:
    """One rubric check."""

    id: str
    title: str
    passed: bool
    points: float
    max_points: float
    cases: list[str] = field(default_factory=list)
    diagnosis: Diagnosis | None = None
    assessed: bool = True
    # what the grading found beside a mistake: a minor deviation and its cost (rubric.toml [[minor]])
    notes: list[str] = field(default_factory=list)
    # beside each note, the statement it is about ({file, line, excerpt}), or None
    note_sources: list[dict[str, Any] | None] = field(default_factory=list)


@dataclass
class CaseImages:
    """Float images kept in memory for reports only (never serialized)."""

    student: np.ndarray  # (H, W, 3) float32, rows top-down
    analytic: np.ndarray  # expected colour
    pyrender: np.ndarray | None
    coverage_student: np.ndarray  # (H, W) bool
    coverage_reference: np.ndarray


@dataclass
class FrameImages:
    """One frame of a hand-in's program beside the harness's render of its scene (issue 23),
    kept in memory for reports only (never serialized), as :class:`CaseImages` are."""

    student: np.ndarray  # (H, W, 4) uint8 RGBA, rows top-down: the frame the program presented
    harness: np.ndarray | None  # (H, W) float32 window depth of the harness's render, 1.0 = nothing drawn
    # (H, W) float32 0..1: the student's frame against the harness's render, 1 = at or over the
    # judge's limit (silhouettes differ, or the depth differs by frame_depth_p99 or more)
    difference: np.ndarray | None


@dataclass
class CheckResult:
    passed: bool
    status: Status  # its meaning for every output: harness.status
    renderer: str = ""
    harness_version: str = ""
    suite: dict[str, Any] = field(default_factory=dict)  # name, hash, path
    sources: dict[str, str] = field(default_factory=dict)  # vertex/fragment: path as given
    bindings: list[BindingInfo] = field(default_factory=list)
    interpretation: dict[str, str] = field(default_factory=dict)  # ambiguity -> choice
    fitted_scale: list[float] | None = None  # per channel c_d*E_L/pi found in the images
    expected_scale: list[float] | None = None  # where the harness set c_d and E_L
    cases: list[CaseResult] = field(default_factory=list)
    checks: list[CheckItem] = field(default_factory=list)
    score: float = 0.0
    max_score: float = 0.0
    errors: list[ErrorInfo] = field(default_factory=list)
    not_assessed: list[str] = field(default_factory=list)
    # what each pipeline stage was found to compute, by stage: "vertex" holds ``position`` (the
    # gl_Position verdict), ``outputs`` (each with name, type, meaning, correct, evidence),
    # ``notes``, ``decides`` (the checks it decided) and ``fallback`` (why the images decided)
    stages: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)
    images: dict[str, CaseImages] = field(default_factory=dict, repr=False)
    host_images: dict[int, FrameImages] = field(default_factory=dict, repr=False)  # frame -> pictures

    @property
    def main_diagnosis(self) -> Diagnosis | None:
        for c in self.checks:
            if not c.passed and c.diagnosis:
                return c.diagnosis
        return None

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> CheckResult:
        """A result rebuilt from its ``to_json()`` document (images are not kept)."""
        d = {k: v for k, v in d.items() if k in cls.__dataclass_fields__ and k not in ("images", "host_images")}
        d["status"] = Status.of(d.get("status"))
        d["checks"] = [
            CheckItem(**{**c, "diagnosis": Diagnosis(**c["diagnosis"]) if c.get("diagnosis") else None})
            for c in d.get("checks") or []
        ]
        d["cases"] = [CaseResult(**c) for c in d.get("cases") or []]
        d["errors"] = [ErrorInfo(**e) for e in d.get("errors") or []]
        d["bindings"] = [BindingInfo(**b) for b in d.get("bindings") or []]
        d["stages"] = dict(d.get("stages") or {})
        return cls(**d)

    def to_json(self) -> dict[str, Any]:
        d = asdict(replace(self, images={}, host_images={}))  # asdict would deep-copy every image
        d.pop("images")
        d.pop("host_images")
        return d
