"""Results for the report tests (a helper module, imported by name; not a conftest).

The reports are tested on real CheckResults: the session's ``checker`` checks the shader pairs
under shaders/ (the correct reference, the normal-matrix mistake, a compile error) once per
session, and every test gets its own copy to change. What a check never produces itself, a
time-out, a crashed grader or a harness error, is built as ``harness.batch`` builds it (one
ErrorInfo and its message, through the JSON round trip the batch store makes). Injection tests
start from a real failing result and plant script in every string a submission controls.
"""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np

from harness.result import CheckResult, ErrorInfo
from harness.submission.source import ShaderSource

SHADERS = Path(__file__).resolve().parent.parent / "shaders"
REFERENCE = SHADERS / "reference"
HARDCODED = SHADERS / "variants" / "world-viewpos-hardcoded"  # passes; radiometry not assessed
FAILING = SHADERS / "mutants" / "normal-matrix"  # fails the normals check on 2 of 40 cases
COMPILE_ERROR = SHADERS / "mutants" / "compile-error"  # Mesa reports fragment line 20

XSS_SCRIPT = "<script>window.__pwned=1</script>"
XSS_IMG = '<img src=x onerror="window.__pwned=2">'
XSS = XSS_SCRIPT + XSS_IMG

_checked: dict[tuple[Path, bool], CheckResult] = {}


def sources_of(folder: Path) -> tuple[ShaderSource, ShaderSource]:
    return (ShaderSource.from_file(next(folder.glob("*.vert"))), ShaderSource.from_file(next(folder.glob("*.frag"))))


def shown_sources(folder: Path) -> dict[str, tuple[str, str]]:
    """The ``sources`` a report is given for the pair in ``folder``: stage -> (path, text)."""
    v, f = sources_of(folder)
    return {"vertex": (v.path, v.text), "fragment": (f.path, f.text)}


def copy_of(result: CheckResult) -> CheckResult:
    """A copy a test may change; the image arrays (large, never written to) are shared."""
    images = result.images
    result.images = {}
    try:
        out = copy.deepcopy(result)
    finally:
        result.images = images
    out.images = {k: dataclasses.replace(v) for k, v in images.items()}
    return out


class RealResults:
    """The checker's results for shader pairs, each pair checked once per session."""

    def __init__(self, checker):
        self.checker = checker

    def of(self, folder: Path, images: bool = False) -> CheckResult:
        key = (folder, images)
        if key not in _checked:
            _checked[key] = self.checker.check(*sources_of(folder), keep_images=images)
        return copy_of(_checked[key])

    def passing(self, images: bool = True) -> CheckResult:
        r = self.of(REFERENCE, images)
        assert r.passed, r.status
        return r

    def unassessed(self) -> CheckResult:
        """A pass with a check the harness cannot assess (its colours are constants)."""
        r = self.of(HARDCODED)
        assert r.passed and any(not c.assessed for c in r.checks)
        return r

    def failing(self, images: bool = True) -> CheckResult:
        r = self.of(FAILING, images)
        assert r.status == "failed" and r.cases and any(not c.passed for c in r.cases)
        return r

    def compile_error(self) -> CheckResult:
        r = self.of(COMPILE_ERROR)
        assert [e.kind for e in r.errors] == ["compile-error"]
        return r


def batch_verdict(status: str, kind: str, message: str) -> CheckResult:
    """A result for a submission that was not (fully) checked, as harness.batch writes one."""
    from harness import __version__

    doc = CheckResult(
        passed=False,
        status=status,
        harness_version=__version__,
        suite={"name": "task3", "hash": "3f2a9c1d"},
        errors=[ErrorInfo(kind, message)],
    ).to_json()
    return CheckResult.from_json(doc)


def timeout_result(seconds: float = 6) -> CheckResult:
    return batch_verdict(
        "timeout",
        "timeout",
        f"grading did not finish within {seconds:g} s and was stopped: a shader that "
        "runs (or compiles) for too long, e.g. an endless or very heavy loop",
    )


def crashed_result() -> CheckResult:
    return batch_verdict("crashed", "crashed", "the grading process died with signal 11 (SIGSEGV)")


def harness_error_result() -> CheckResult:
    return batch_verdict(
        "error",
        "harness",
        "the checker failed (not the submission's fault): RuntimeError: eglInitialize failed (EGL_NOT_INITIALIZED)",
    )


def xss_result(failing: CheckResult) -> CheckResult:
    """``failing`` (a real failing result) with script in its file names, compiler log, binding
    names, interpretation, diagnosis evidence, a case's failures and a metric's name."""
    r = copy_of(failing)
    vp, fp = f"evil/{XSS}.vert", f"evil/{XSS}.frag"
    r.sources = {"vertex": vp, "fragment": fp}
    r.errors = [
        ErrorInfo("compile-error", f"0:3(1): error: {XSS}", file=fp, line=3, stage="fragment"),
        ErrorInfo("link-error", f"link: {XSS}\x1b[31m red \x00 nul"),
    ]
    r.bindings[0].name = XSS
    r.bindings[0].interpretation = XSS
    r.interpretation = {XSS: XSS}
    next(c for c in r.checks if c.diagnosis).diagnosis.evidence.append(XSS)
    r.cases[0].failures.append(XSS)
    r.cases[0].metrics[XSS] = 1.0
    return r


def xss_sources() -> dict[str, tuple[str, str]]:
    return {
        "vertex": (f"evil/{XSS}.vert", "#version 330 core\nvoid main() {}\n"),
        "fragment": (f"evil/{XSS}.frag", f"// {XSS}\n#version 330\n{XSS}\nvoid main(){{}}\n"),
    }


# the line every term's evidence ends with, as the judge writes it
FITTED = "one model fitted on exact inputs to 16766 samples, off by at most 1.4e-05"


def fragment_stage_doc(note: str = "vToLight: normalized per vertex by the student") -> dict:
    """A ``result.stages["fragment"]`` as the checker records it: an ambient term and a Phong
    lobe besides eq. (7)'s diffuse term, each charged to lambert, a missing clamp (minor), and
    ``note`` among the notes; every term's evidence begins with :data:`FITTED`."""
    return {
        "fed": True,
        "reason": "",
        "exact": True,
        "residual": 1.4e-05,
        "samples": 16766,
        "terms": [
            {
                "term": "diffuse",
                "words": "diffuse cosine max(0, n·l) × c_d∘E_L/π (eq. 7)",
                "size": [0.61, 0.52, 0.38],
                "parameter": None,
                "code": None,
                "check": None,
                "correct": True,
                "minor": False,
                "evidence": [FITTED],
            },
            {
                "term": "ambient",
                "words": "an ambient term of 0.1 c_d∘E_L",
                "size": [0.1, 0.1, 0.1],
                "parameter": None,
                "code": "ambient",
                "check": "lambert",
                "correct": False,
                "minor": False,
                "evidence": [FITTED, "0.1 c_d∘E_L where n·l < 0"],
            },
            {
                "term": "phong",
                "words": "a Phong lobe (r·v)^s, exponent about 32, × 0.5 E_L",
                "size": [0.5, 0.5, 0.5],
                "parameter": 32.0,
                "code": "specular",
                "check": "lambert",
                "correct": False,
                "minor": False,
                "evidence": [FITTED],
            },
            {
                "term": "unclamped",
                "words": "n·l not clamped at 0 where it cannot be seen",
                "size": [0.0, 0.0, 0.0],
                "parameter": None,
                "code": "missing-clamp",
                "check": "lambert",
                "correct": False,
                "minor": True,
                "evidence": [FITTED],
            },
            {
                "term": "constant",
                "words": "a constant 0.01",
                "size": None,
                "parameter": None,
                "code": None,
                "check": None,
                "correct": None,
                "minor": False,
                "evidence": [FITTED],
            },
        ],
        "cases": {"total": 33, "passed": 0, "off": ["cube-basic", "sphere-basic"]},
        "notes": [note, "vToLight: written unnormalized, so that interpolation is exact"],
        "decides": {
            "lambert": {"passed": False, "why": "ambient, specular"},
            "point-light": {"passed": True, "why": ""},
        },
        "fallback": "",
        "seconds": 0.33,
    }


def fragment_result(stage: dict | None = None, check_notes: list[str] | None = None) -> CheckResult:
    """A failing result read back from its JSON document (as ``--json`` and the batch store give
    it), with ``stage`` as its ``stages["fragment"]`` (none where None) and ``check_notes`` as
    the notes of its lambert check (``CheckItem.notes``)."""
    doc = CheckResult(
        passed=False,
        status="failed",
        renderer="llvmpipe",
        suite={"name": "task3", "hash": "3f2a9c1d"},
        sources={"vertex": "s/shader.vert", "fragment": "s/shader.frag"},
        score=4.0,
        max_score=6.0,
    ).to_json()
    doc["checks"] = [
        {"id": "builds", "title": "Builds", "passed": True, "points": 2.0, "max_points": 2.0, "notes": []},
        {
            "id": "lambert",
            "title": "Lambertian shading",
            "passed": False,
            "points": 0.0,
            "max_points": 2.0,
            "notes": list(check_notes or []),
            "diagnosis": {
                "code": "ambient",
                "message": "An ambient term is added.",
                "hint": "Eq. (7) has none.",
                "evidence": ["first", "second", "third"],
            },
        },
        {"id": "point-light", "title": "Point light", "passed": True, "points": 2.0, "max_points": 2.0, "notes": []},
    ]
    if stage is not None:
        doc["stages"] = {"fragment": stage}
    return CheckResult.from_json(doc)


def sphere(
    h: int = 256, w: int = 256, colour=(0.9, 0.55, 0.25), light=(0.0, 0.0, 1.0), radius: float = 0.7, gain: float = 1.0
):
    """A Lambert-shaded sphere seen head-on, for the image helpers: (float32 (H,W,3), bool (H,W))."""
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    x = (xs + 0.5) / w * 2 - 1
    y = 1 - (ys + 0.5) / h * 2
    r2 = (x * x + y * y) / (radius * radius)
    cov = r2 < 1.0
    z = np.sqrt(np.clip(1.0 - r2, 0.0, 1.0))
    n = np.stack([x / radius, y / radius, z], axis=-1)
    lv = np.asarray(light, np.float32)
    lv = lv / np.linalg.norm(lv)
    d = np.clip(n @ lv, 0.0, None) * gain
    img = d[..., None] * np.asarray(colour, np.float32)[None, None, :]
    img[~cov] = 0.0
    return img.astype(np.float32), cov
