"""The fragment stage on exact inputs (harness/judge/fragment_stage.py): the student's fragment
shader rendered with the harness's feeder, compared with eq. (7) and fitted term by term.

Every variant's fragment stage is exact Lambert; every planted fragment-stage mistake is found as
itself, sized, and charged to the check that owns its code; a vertex-stage mistake (corrected by
the feeder) costs the fragment stage nothing; each pair of shaders/compound/ is found to hold
exactly the mistakes its meta.toml lists that the vertex stage does not already name.

Run with ``-s`` to see the table of every pair's terms and the cost of one pair.
"""

from __future__ import annotations

import math
import time
import tomllib
from pathlib import Path

import numpy as np
import pytest
from helpers import SHADERS, calibrated_capture, pair

from harness.judge.fragment_stage import EXACT_MAX, judge_fragment, shading_cases
from harness.judge.rubric_data import load_rubric
from harness.judge.vertex_stage import identify
from harness.program.binding import DIFFUSE, IRRADIANCE, assign_roles
from harness.program.capture import capture
from harness.program.compile import build_program
from harness.program.introspect import inputs_of
from harness.submission.source import ShaderSource

VARIANTS = sorted(p.name for p in (SHADERS / "variants").iterdir() if p.is_dir())
COMPOUND = sorted(p.name for p in (SHADERS / "compound").iterdir() if p.is_dir())
# the compound pairs the brief names: two or three mistakes, some in each stage
NAMED_COMPOUND = {
    "ambient-specular-phong": {"ambient", "specular"},
    "untransformed-normal-gamma": {"gamma"},  # normals-untransformed: the vertex stage's, corrected by the feeder
    "normal-w-blinn-phong": {"specular"},  # normal-w: the vertex stage's
    "three-untransformed-ambient-specular": {"ambient", "specular"},  # normals-untransformed: the vertex stage's
}
# mutant -> the terms its fragment stage holds
MUTANTS = {
    "ambient": ("diffuse", "ambient"),
    "specular": ("diffuse", "blinn-phong"),
    "gamma": ("diffuse", "gamma"),
    "brightness-scale": ("diffuse", "brightness"),
    "light-directional": ("directional",),
    "light-position": ("light-position",),
    "light-unnormalized": ("unnormalized",),
    "unlit": ("constant",),
    "per-vertex": ("gouraud",),
}
# mutants whose only mistake is in the vertex stage: their fragment stage is exact Lambert
VERTEX_ONLY = (
    "matrix-order",
    "matrix-transposed",
    "normal-matrix",
    "normal-w",
    "normals-untransformed",
    "model-ignored",
)


@pytest.fixture(scope="module")
def judged(renderer, suite, checker):
    """folder -> (VertexStage, FragmentStage), the binding calibrated as the checker does."""
    done = {}

    def run(folder: Path, vertex: ShaderSource | None = None, fragment: ShaderSource | None = None):
        key = (folder, vertex.text if vertex else None, fragment.text if fragment else None)
        if key not in done:
            v, f = pair(folder) if folder else (None, None)
            v, f = vertex or v, fragment or f
            binding, cap = calibrated_capture(renderer, suite, checker, v, f)
            stage = identify(cap)
            done[key] = (
                stage,
                judge_fragment(renderer, v, f, binding, cap, stage, suite, checker.prepared("analytic")),
            )
        return done[key]

    return run


def _terms(fs) -> tuple[str, ...]:
    return tuple(t.term for t in fs.terms)


def _term(fs, name: str):
    return next(t for t in fs.terms if t.term == name)


# ------------------------------------------------------------------ right fragment shaders
@pytest.mark.parametrize("folder", ["reference", *(f"variants/{v}" for v in VARIANTS)])
def test_variants_are_exact_lambert(judged, folder):
    _, fs = judged(SHADERS / folder)
    assert fs.fed, fs.reason
    assert fs.exact and fs.residual < EXACT_MAX, fs.lines()
    assert _terms(fs) == ("diffuse",), fs.lines()
    assert fs.terms[0].correct is True and fs.codes == () and fs.charged == {}
    if fs.expected is not None:  # the harness sets c_d and E_L: the coefficient is c_d E_L / π
        assert fs.radiometry_ok is True
        assert np.allclose(fs.terms[0].size, fs.expected, rtol=1e-3)
        assert "× c_d∘E_L/π (eq. 7)" in fs.terms[0].words
    assert fs.passed, [v for v in fs.cases.values() if not v.passed]


def test_derivative_normals_positions_only(judged):
    """Its vertex shader hands on a view-space position only; the normal comes from dFdx/dFdy."""
    stage, fs = judged(SHADERS / "variants" / "derivative-normals")
    assert [w.meaning for w in fs.written] == ["position.view"]
    assert fs.exact and _terms(fs) == ("diffuse",) and fs.passed


@pytest.mark.parametrize("name", VERTEX_ONLY)
def test_a_vertex_stage_mistake_costs_the_fragment_stage_nothing(judged, name):
    stage, fs = judged(SHADERS / "mutants" / name)
    assert stage.transform_correct is False or any(v.correct is False for v in stage.outputs)
    assert fs.exact and _terms(fs) == ("diffuse",) and fs.codes == (), fs.lines()
    assert fs.passed


# ------------------------------------------------------------------ planted mistakes
@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_mutants_found_as_their_mistake(judged, suite, name):
    folder = SHADERS / "mutants" / name
    code = tomllib.loads((folder / "meta.toml").read_text())["code"]
    _, fs = judged(folder)
    assert fs.fed and fs.exact, fs.lines()
    assert _terms(fs) == MUTANTS[name], fs.lines()
    assert fs.codes == (code,), fs.lines()
    owner = load_rubric(suite).owner(code).id  # the check rubric.toml gives the code to
    assert fs.charged == {owner: [code]}


def test_sizes_in_the_assignments_words(judged):
    def fs(name):
        return judged(SHADERS / "mutants" / name)[1]

    assert _term(fs("ambient"), "ambient").words == "an ambient term of 0.15 c_d∘E_L"
    lobe = _term(fs("specular"), "blinn-phong")
    assert lobe.words == "a Blinn-Phong lobe (n·h)^s, exponent about 32, × 0.5 E_L"
    assert math.isclose(lobe.parameter, 32.0, rel_tol=1e-3)
    assert math.isclose(_term(fs("gamma"), "gamma").parameter, 2.2, rel_tol=1e-3)
    brightness = _term(fs("brightness-scale"), "brightness")
    assert "the 1/π missing" in brightness.words and np.allclose(brightness.size, math.pi, rtol=1e-3)
    assert _term(fs("brightness-scale"), "diffuse").correct is False
    assert fs("brightness-scale").radiometry_ok is False
    assert np.allclose(_term(fs("light-position"), "light-position").parameter, (2.0, 3.0, 5.0), atol=1e-3)
    assert np.allclose(_term(fs("light-directional"), "directional").size, DIFFUSE / math.pi, rtol=1e-3)  # E_L = 1
    assert _term(fs("unlit"), "constant").words.startswith("a constant colour c_d: no light term")


def test_gouraud_shows_no_lambert_per_fragment(judged):
    """per-vertex: the fragment shader outputs its colour input; fed the exact per-vertex Lambert
    colour, it shows the interpolated colour as it came: one term, ``gouraud``, code per-vertex
    (the mistake the vertex stage names too, charged once to lambert), and the close-ups, where
    per-vertex and per-fragment Lambert differ, fail eq. (7)."""
    stage, fs = judged(SHADERS / "mutants" / "per-vertex")
    assert [v.quantity for v in stage.outputs] == ["colour.lambert"]
    (term,) = fs.terms
    assert term.term == "gouraud" and term.code == "per-vertex" and term.check == "lambert"
    assert "passed through" in term.words and "unchanged" in term.words and "no shading per fragment" in term.words
    failing = {c for c, v in fs.cases.items() if not v.passed}
    # judged at exact samples, without the images' 3x3 fuzz: loose-planes (end to end p99 0.017
    # against the 0.02 tolerance, measured) is just over too
    assert (
        {"close-up-wide", "close-up-tetrahedron"}
        <= failing
        <= {"close-up-wide", "close-up-tetrahedron", "loose-planes"}
    )


# ------------------------------------------------------------------ two or three mistakes
def _vertex_codes(stage) -> set[str]:
    return {m for v in stage.verdicts for m in v.mistakes}


# fits no model whole: its summands, split by fragment_evidence (judge/summands.py), decide its
# checks; tests/test_summands.py asserts what they find
SPLIT_COMPOUND = {"fsub-view-lobe-ambient"}


@pytest.mark.parametrize("name", COMPOUND)
def test_compound_pairs_each_mistake_in_its_stage(judged, name):
    """The fragment stage finds exactly the labelled mistakes the vertex stage does not name
    (the vertex stage's are corrected by the feeder), nothing else, and charges only checks the
    TA fails. Both stages name only the Gouraud mistake (its colour output and its pass-through)."""
    folder = SHADERS / "compound" / name
    meta = tomllib.loads((folder / "meta.toml").read_text())
    stage, fs = judged(folder)
    unknown = [v.name for v in stage.outputs if not v.identified]
    if unknown:  # fed as its use allows by the checker (test_check's cascade tests), not here
        assert not fs.fed and unknown[0] in fs.reason, fs.reason
        return
    assert fs.fed, fs.reason
    if name in SPLIT_COMPOUND:
        assert not fs.exact and set(fs.codes) == {"unexplained"}, fs.lines()
        return
    mistakes, vertex = set(meta["mistakes"]), _vertex_codes(stage)
    if stage.position.correct and any(v.quantity == "position.object" for v in stage.outputs):
        vertex.add("mixed-spaces")  # an object-space position beside P V M p: the vertex stage's (stages.py)
    if "extra-term-behind-uniform" in meta.get("minor", []):  # terms fed 0 here: seen by judge.extra_terms
        assert _terms(fs) == ("diffuse",) and fs.passed, fs.lines()
        return
    found = set(fs.codes)
    assert found <= mistakes, fs.lines()
    assert mistakes - vertex <= found, (fs.lines(), vertex)
    assert found & vertex <= {"per-vertex"}
    for check in fs.charged:
        assert meta["expected"][check] == "fail", (check, fs.lines())
    if name in NAMED_COMPOUND:
        assert found == NAMED_COMPOUND[name] and fs.exact, fs.lines()
    if not mistakes:
        assert _terms(fs) == ("diffuse",) and fs.passed


def test_named_compound_terms(judged):
    def terms(name):
        return {t.term: t for t in judged(SHADERS / "compound" / name)[1].terms}

    t = terms("ambient-specular-phong")
    assert set(t) == {"diffuse", "ambient", "phong"} and t["diffuse"].correct is True
    assert t["ambient"].words == "an ambient term of 0.1 c_d∘E_L"
    assert t["phong"].words == "a Phong lobe (r·v)^s, exponent about 32, × 0.5 E_L"
    t = terms("three-untransformed-ambient-specular")
    assert t["phong"].words == "a Phong lobe (r·v)^s, exponent about 20, × 0.4 E_L"
    t = terms("normal-w-blinn-phong")
    assert t["blinn-phong"].words == "a Blinn-Phong lobe (n·h)^s, exponent about 16, × 0.25 E_L"
    t = terms("untransformed-normal-gamma")
    assert set(t) == {"diffuse", "gamma"} and math.isclose(t["gamma"].parameter, 2.2, rel_tol=1e-3)


# ------------------------------------------------------------------ terms only the probe shows
REFERENCE_VS = ShaderSource.from_file(SHADERS / "reference" / "task3.vert")


def _fragment(body: str) -> ShaderSource:
    text = (SHADERS / "reference" / "task3.frag").read_text()
    return ShaderSource(text[: text.index("void main()")] + "void main()\n{\n" + body + "\n}\n", "synthetic.frag")


def test_missing_clamp_is_found_and_minor(judged):
    """Without max(0, ·) the light is negative on faces turned away: no face the suite shows
    (the light is at the camera), only the probe's: a minor term, charged to nothing."""
    body = """    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPosition - worldPosition);
    fragColor = vec4(diffuseColor / PI * lightColor * dot(n, l), 1.0);"""
    _, fs = judged(None, REFERENCE_VS, _fragment(body))
    assert _terms(fs) == ("diffuse", "unclamped"), fs.lines()
    assert _term(fs, "unclamped").minor and fs.codes == () and fs.passed


def test_falloff_is_radiometrys_mistake(judged):
    """E_L/r²: the light term's size, not its shape (tests/real_pairs' ECSE 446 hand-ins)."""
    body = """    vec3 d = lightPosition - worldPosition;
    float r2 = dot(d, d);
    vec3 n = normalize(worldNormal);
    fragColor = vec4(diffuseColor / PI * lightColor * max(dot(n, normalize(d)), 0.0) / r2, 1.0);"""
    _, fs = judged(None, REFERENCE_VS, _fragment(body))
    assert _terms(fs) == ("falloff",) and fs.exact, fs.lines()
    assert (_term(fs, "falloff").code, _term(fs, "falloff").check) == ("falloff", "radiometry")
    assert not fs.passed


def test_phong_and_blinn_phong_told_apart(judged):
    """With the light at the camera v = l: (r·v) = 2(n·l)² - 1 and (n·h) = n·l, still different
    functions of n·l; the probe's normals within 15° of the light tell them apart."""
    lobe = {
        "phong": "pow(max(dot(reflect(-l, n), l), 0.0), 12.0)",
        "blinn-phong": "pow(max(dot(n, normalize(l + l)), 0.0), 48.0)",
    }
    for name, expr in lobe.items():
        body = f"""    vec3 n = normalize(worldNormal);
    vec3 l = normalize(lightPosition - worldPosition);
    vec3 d = diffuseColor / PI * lightColor * max(dot(n, l), 0.0);
    fragColor = vec4(d + 0.3 * lightColor * {expr}, 1.0);"""
        _, fs = judged(None, REFERENCE_VS, _fragment(body))
        assert _terms(fs) == ("diffuse", name), fs.lines()
        assert math.isclose(_term(fs, name).parameter, 12.0 if name == "phong" else 48.0, rel_tol=2e-3)
        assert "× 0.3 E_L" in _term(fs, name).words


def test_unexplained_charges_nothing_but_the_remainder(judged):
    _, fs = judged(SHADERS / "mutants" / "unexplained")
    assert not fs.exact and fs.codes == ("unexplained",) and fs.charged == {}
    assert any(n.startswith("closest model") for n in fs.notes)


def test_no_feeder_no_verdict(judged, renderer, suite, checker):
    """An output the fragment shader reads but the vertex stage cannot name: the caller keeps
    the student's own vertex shader, and is told why."""
    vs = REFERENCE_VS.text.replace("out vec3 worldNormal;", "out vec3 worldNormal;\nout vec3 noise;").replace(
        "gl_Position =", "noise = sin(position * 37.0 + p_world.xyz);\n    gl_Position ="
    )
    body = """    vec3 n = normalize(worldNormal + 0.001 * noise);
    vec3 l = normalize(lightPosition - worldPosition);
    fragColor = vec4(diffuseColor / PI * lightColor * max(dot(n, l), 0.0), 1.0);"""
    fragment = _fragment(body)
    fragment = ShaderSource(fragment.text.replace("in vec3 worldNormal;", "in vec3 worldNormal;\nin vec3 noise;"), "x")
    _, fs = judged(None, ShaderSource(vs, "noise.vert"), fragment)
    assert not fs.fed and "noise was not identified" in fs.reason and fs.terms == [] and fs.cases == {}
    assert fs.lines() == [f"fragment stage not fed exact inputs: {fs.reason}"]


# ------------------------------------------------------------------ table and cost
def test_print_table(judged):
    """What each pair's fragment stage holds (run with -s)."""
    folders = (
        [SHADERS / "reference"]
        + [SHADERS / "variants" / v for v in VARIANTS]
        + [SHADERS / "mutants" / m for m in sorted(MUTANTS)]
        + [SHADERS / "compound" / c for c in COMPOUND]
    )
    print()
    worst_right = 0.0
    for folder in folders:
        _, fs = judged(folder)
        print(f"{folder.parent.name}/{folder.name}")
        for line in fs.lines():
            print(f"    {line}")
        if _terms(fs) == ("diffuse",):
            worst_right = max(worst_right, fs.residual)
    print(f"largest residual of an exact Lambert fragment stage: {worst_right:.2g} (limit {EXACT_MAX:g})")
    assert worst_right < EXACT_MAX / 5


@pytest.mark.parametrize("folder", ["reference", "compound/ambient-specular-phong"])
def test_cost_of_one_pair(renderer, suite, checker, folder):
    """The fragment stage of one pair (feeder, every shading case rendered and compared, probe,
    fit) against a whole check of the same pair on the same machine: best of three, printed with -s."""
    vertex, fragment = pair(SHADERS / folder)
    refs = checker.prepared("analytic")
    prog = build_program(renderer.ctx, vertex, fragment)
    try:
        binding = assign_roles(inputs_of(prog))
        cap = capture(renderer, vertex, binding, suite.cases)
        stage = identify(cap)
        judge_fragment(renderer, vertex, fragment, binding, cap, stage, suite, refs)  # G-buffers, references
        best, parts = None, None
        for _ in range(3):
            t0 = time.perf_counter()
            fs = judge_fragment(renderer, vertex, fragment, binding, cap, stage, suite, refs)
            spent = time.perf_counter() - t0
            if best is None or spent < best:
                best, parts = spent, fs.timings
    finally:
        prog.release()
    checker.check(vertex, fragment)
    check = min(_timed(lambda: checker.check(vertex, fragment)) for _ in range(3))
    cases = len(shading_cases(suite))
    detail = ", ".join(f"{k} {v * 1e3:.0f}" for k, v in parts.items())
    print(f"\n{folder}: fragment stage {best * 1e3:.0f} ms ({cases} cases + probe: {detail})")
    print(f"{folder}: whole check {check * 1e3:.0f} ms, the same machine, now")
    assert fs.fed and set(parts) == {"render", "samples", "compare", "fit"}  # the figures are benchmarks/run.py's


def _timed(fn) -> float:
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def test_known_quantities_stay_the_harness_constants():
    # the sizes above are in these units: c_d = (0.8, 0.6, 0.4), E_L = (2.4, 2.7, 3.0)
    assert np.allclose(DIFFUSE, [0.8, 0.6, 0.4]) and np.allclose(IRRADIANCE, [2.4, 2.7, 3.0])
