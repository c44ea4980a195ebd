"""Realistic CheckResults for the report tests (a helper module, not a pytest conftest).

Images are made from numpy arrays: a Lambert-shaded sphere (a disc of shaded colour) lit from
the camera, as the assignment asks, and variants of it that a wrong shader produces.
"""
from __future__ import annotations

import numpy as np

from harness.result import (CRASHED, ERROR, FAILED, PASSED, TIMEOUT, BindingInfo, CaseImages,
                            CaseResult, CheckItem, CheckResult, Diagnosis, ErrorInfo)

XSS_SCRIPT = "<script>window.__pwned=1</script>"
XSS_IMG = '<img src=x onerror="window.__pwned=2">'
XSS = XSS_SCRIPT + XSS_IMG

VERTEX_SRC = """#version 330 core
layout(location = 0) in vec3 aPos;
layout(location = 1) in vec3 aNormal;
uniform mat4 model;
uniform mat4 view;
uniform mat4 projection;
out vec3 vNormal;
out vec3 vPos;
void main() {
    vec4 p = view * model * vec4(aPos, 1.0);
    vPos = p.xyz;
    vNormal = mat3(view * model) * aNormal;
    gl_Position = projection * p;
}
"""

FRAGMENT_SRC = """#version 330 core
in vec3 vNormal;
in vec3 vPos;
uniform vec3 lightColor;
uniform vec3 albedo;
out vec4 fragColor;
void main() {
    vec3 n = normalize(vNormal);
    vec3 l = normalize(-vPos)
    float d = max(dot(n, l), 0.0);
    fragColor = vec4(albedo / 3.14159 * lightColor * d, 1.0);
}
"""


def sphere(h: int = 256, w: int = 256, colour=(0.9, 0.55, 0.25), light=(0.0, 0.0, 1.0),
           radius: float = 0.7, centre=(0.0, 0.0), gain: float = 1.0):
    """A Lambert-shaded sphere seen head-on: (image float32 (H,W,3), coverage bool (H,W))."""
    ys, xs = np.mgrid[0:h, 0:w].astype(np.float32)
    x = (xs + 0.5) / w * 2 - 1 - centre[0]
    y = 1 - (ys + 0.5) / h * 2 - centre[1]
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


def images(kind: str = "good", size: int = 256, pyrender: bool = True) -> CaseImages:
    ref, cov = sphere(size, size)
    if kind == "good":
        stu, scov = ref + np.float32(0.004), cov
        stu[~cov] = 0.0
    elif kind == "dark":  # normals in object space: lit from the side
        stu, scov = sphere(size, size, light=(0.8, 0.3, 0.5))
    elif kind == "bright":  # forgot the 1/pi: exceeds 1
        stu, scov = sphere(size, size, gain=3.14159)
    else:
        stu, scov = sphere(size, size, centre=(0.15, 0.1))
    py = (ref * 0.995).astype(np.float32) if pyrender else None
    return CaseImages(student=stu.astype(np.float32), analytic=ref, pyrender=py,
                      coverage_student=scov, coverage_reference=cov)


def _checks(fail: bool) -> list[CheckItem]:
    diag = Diagnosis(
        code="normals-object-space",
        message="Your normals stay in object space: the shading does not turn with the object.",
        hint="Transform the normal with the inverse transpose of the model-view matrix "
             "(mat3(transpose(inverse(view * model)))) before lighting in view space.",
        evidence=["rotated cases 3/3 fail, unrotated cases pass",
                  "object-space-normal hypothesis explains the images (score 0.012)"],
        score=0.012)
    return [
        CheckItem("compile", "Shaders compile and link", True, 2, 2),
        CheckItem("projection", "Object maps to the screen (MVP)", True, 6, 6,
                  cases=["cube-front", "cube-rotated"]),
        CheckItem("normals", "Normals transformed correctly", not fail, 0 if fail else 6, 6,
                  cases=["sphere-rotated", "cube-rotated"], diagnosis=diag if fail else None),
        CheckItem("lambert", "Lambertian shading, light at the camera", True, 6, 6,
                  cases=["sphere-front"]),
        CheckItem("animation", "Model matrix animates the object", True, 0, 0, assessed=False),
    ]


def _cases(fail: bool) -> list[CaseResult]:
    m_ok = {"rmse": 0.0041, "max_abs": 0.012, "coverage_iou": 0.998, "bad_pixels_pct": 0.1}
    m_bad = {"rmse": 0.183, "max_abs": 0.71, "coverage_iou": 0.997, "bad_pixels_pct": 38.2}
    return [
        CaseResult("sphere-front", "Unit sphere seen head-on: Lambert falloff with the light at the eye",
                   True, dict(m_ok), group="shading"),
        CaseResult("cube-front", "Cube facing the camera: the MVP puts it in the right place", True,
                   dict(m_ok), group="transform"),
        CaseResult("sphere-rotated", "Sphere rotated 60° about y: normals must turn with the model",
                   not fail, dict(m_bad if fail else m_ok),
                   failures=["bad_pixels_pct 38.2 % > 1 % allowed", "rmse 0.183 > 0.02"] if fail else [],
                   group="normals"),
        CaseResult("cube-rotated", "Cube rotated and translated: model matrix and normal matrix",
                   True, dict(m_ok), group="normals"),
    ]


def _base(**kw) -> CheckResult:
    d = dict(renderer="llvmpipe (LLVM 15.0.7, 256 bits) · Mesa 22.3.6", harness_version="0.1.0",
             suite={"name": "assignment-3", "hash": "3f2a9c1d"},
             sources={"vertex": "alice/shader.vert", "fragment": "alice/shader.frag"},
             timings={"compile": 0.021, "render": 1.42, "reference": 0.87, "total": 2.61})
    d.update(kw)
    return CheckResult(**d)


def bindings() -> list[BindingInfo]:
    return [
        BindingInfo("position", "aPos", "attribute", "vec3", "object-space position, location 0"),
        BindingInfo("normal", "aNormal", "attribute", "vec3", "object-space normal, location 1"),
        BindingInfo("model", "model", "uniform", "mat4", "model matrix M"),
        BindingInfo("view", "view", "uniform", "mat4", "view matrix V"),
        BindingInfo("projection", "projection", "uniform", "mat4", "projection matrix P"),
        BindingInfo("light_colour", "lightColor", "uniform", "vec3", "E_L"),
        BindingInfo("albedo", "albedo", "uniform", "vec3", "c_d"),
    ]


def passing_result() -> CheckResult:
    cases = _cases(False)
    checks = _checks(False)
    return _base(passed=True, status=PASSED, bindings=bindings(), cases=cases, checks=checks,
                 score=sum(c.points for c in checks), max_score=sum(c.max_points for c in checks),
                 interpretation={"light position": "camera at the origin of view space"},
                 fitted_scale=[0.286, 0.175, 0.080], expected_scale=[0.286, 0.175, 0.080],
                 not_assessed=["animation"],
                 images={c.id: images("good") for c in cases})


def failed_result() -> CheckResult:
    cases = _cases(True)
    checks = _checks(True)
    ims = {c.id: images("dark" if not c.passed else "good", pyrender=(c.id != "cube-front"))
           for c in cases}
    del ims["cube-rotated"]  # a case without images
    return _base(passed=False, status=FAILED, bindings=bindings(), cases=cases, checks=checks,
                 score=sum(c.points for c in checks), max_score=sum(c.max_points for c in checks),
                 interpretation={"normal matrix": "none found: normals used as given"},
                 fitted_scale=[0.29, 0.17, 0.08], expected_scale=[0.286, 0.175, 0.080],
                 not_assessed=["animation"], images=ims)


def compile_error_result(vertex_path="bob/shader.vert", fragment_path="bob/shader.frag",
                         log_extra: str = "") -> CheckResult:
    errs = [ErrorInfo("compile-error", "0:9(5): error: syntax error, unexpected FLOAT_TOK, "
                      "expecting ',' or ';'" + log_extra, file=fragment_path, line=9, stage="fragment"),
            ErrorInfo("compile-error", "0:10(13): error: `l' undeclared", file=fragment_path,
                      line=10, stage="fragment")]
    return _base(passed=False, status=FAILED, errors=errs, max_score=20,
                 sources={"vertex": vertex_path, "fragment": fragment_path},
                 timings={"compile": 0.015, "total": 0.02})


def compile_sources(vertex_path="bob/shader.vert", fragment_path="bob/shader.frag"):
    return {"vertex": (vertex_path, VERTEX_SRC), "fragment": (fragment_path, FRAGMENT_SRC)}


def harness_error_result() -> CheckResult:
    return _base(passed=False, status=ERROR, max_score=20,
                 errors=[ErrorInfo("harness", "EGL: eglInitialize failed (EGL_NOT_INITIALIZED); "
                                   "no llvmpipe device found")],
                 timings={"total": 0.4})


def timeout_result() -> CheckResult:
    return _base(passed=False, status=TIMEOUT, max_score=20,
                 errors=[ErrorInfo("timeout", "worker killed after 60 s")], timings={"total": 60.0})


def crashed_result() -> CheckResult:
    return _base(passed=False, status=CRASHED, max_score=20,
                 errors=[ErrorInfo("crashed", "worker exited with signal 11 (SIGSEGV)")])


def xss_result() -> CheckResult:
    """A submission whose file names, compiler log and binding names carry script injections."""
    vp, fp = f"evil/{XSS}.vert", f"evil/{XSS}.frag"
    r = failed_result()
    r.sources = {"vertex": vp, "fragment": fp}
    r.errors = [ErrorInfo("compile-error", f"0:3(1): error: {XSS}", file=fp, line=3, stage="fragment"),
                ErrorInfo("link-error", f"link: {XSS}\x1b[31m red \x00 nul")]
    r.bindings = [BindingInfo("position", XSS, "attribute", "vec3", XSS)]
    r.interpretation = {XSS: XSS}
    r.checks[2].diagnosis.evidence.append(XSS)
    r.cases[0].failures.append(XSS)
    r.cases[0].metrics[XSS] = 1.0
    return r


def xss_sources() -> dict[str, tuple[str, str]]:
    return {"vertex": (f"evil/{XSS}.vert", VERTEX_SRC),
            "fragment": (f"evil/{XSS}.frag", f"// {XSS}\n#version 330\n{XSS}\nvoid main(){{}}\n")}


def big_suite_result(n: int = 40, size: int = 256) -> CheckResult:
    """A 40-case result with images for every case (for the size budget)."""
    cases, ims = [], {}
    for i in range(n):
        ok = i % 3 != 0
        cid = f"case-{i:02d}"
        cases.append(CaseResult(cid, f"case number {i}", ok, {"rmse": 0.01 * i}))
        ims[cid] = images("good" if ok else ["dark", "bright", "shift"][i % 3], size)
    checks = [CheckItem("all", "All cases", False, 10, 20, cases=[c.id for c in cases])]
    return _base(passed=False, status=FAILED, cases=cases, checks=checks, score=10, max_score=20,
                 images=ims)
