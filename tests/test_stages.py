"""The vertex stage wired into grading (harness/judge/stages.py): the checks it owns decided by
what the vertex shader hands on, exactly; the shading checks charged only for what is left
under the student's own vertex stage; its evidence in the result and every report."""

from __future__ import annotations

import io
import json
import tomllib

import numpy as np
import pytest
from helpers import SHADERS, pair

from harness.judge.stages import redraw_of
from harness.judge.vertex_stage import OutputVerdict, VertexStage
from harness.result import CheckResult

COMPOUND = SHADERS / "compound"


def _checks(result) -> dict[str, str]:
    return {c.id: ("not-assessed" if not c.assessed else "pass" if c.passed else "fail") for c in result.checks}


def _code(result, check: str) -> str | None:
    item = next(c for c in result.checks if c.id == check)
    return item.diagnosis.code if item.diagnosis is not None and not item.passed else None


@pytest.fixture(scope="module")
def by_images(suite, renderer):
    """check(folder) with the fragment stage not judged on exact inputs: the images and the
    lighting hypotheses under the student's vertex stage decide the shading checks (the path
    taken where no feeder can be written)."""
    from harness.judge.checker import Checker

    checker = Checker(suite, renderer, exact_inputs=False)
    cache = {}

    def check(folder):
        if folder not in cache:
            cache[folder] = checker.check(*pair(folder))
        return cache[folder]

    return check


def _check(result, check: str):
    return next(c for c in result.checks if c.id == check)


# ------------------------------------------------------------------ the first example
def test_matrix_order_keeps_its_normals_lambert_and_point_light_points(checked):
    result = checked(SHADERS / "mutants" / "matrix-order")
    got = _checks(result)
    assert got["transform"] == "fail" and _code(result, "transform") == "matrix-order"
    # M·V·P·p draws nothing, yet the fragment shader on exact inputs is eq. (7): every other check
    # keeps its points, and says why the renders differ
    assert {k for k, v in got.items() if v != "pass"} == {"transform"}
    assert result.score == 14 and result.max_score == 20
    assert "matrix-order" in _check(result, "lambert").notes[0]
    vertex, fragment = result.stages["vertex"], result.stages["fragment"]
    assert vertex["position"]["correct"] is False and "M·V·P·p" in vertex["position"]["meaning"]
    assert vertex["decides"]["normals"]["passed"] is True
    assert fragment["fed"] and fragment["exact"] and [t["term"] for t in fragment["terms"]] == ["diffuse"]
    assert all(fragment["decides"][c]["passed"] for c in ("lambert", "point-light", "radiometry"))
    evidence = _check(result, "transform").diagnosis.evidence
    assert any("transform feedback" in e for e in evidence)


def test_by_the_images_matrix_order_leaves_the_shading_to_the_ta(by_images):
    """Without exact inputs nothing of the shading can be seen: neither charged nor given."""
    result = by_images(SHADERS / "mutants" / "matrix-order")
    got = _checks(result)
    assert got["transform"] == "fail" and got["normals"] == got["model-matrix"] == "pass"
    assert got["lambert"] == got["point-light"] == got["radiometry"] == "not-assessed"
    assert any("Lambertian" in n and "TA" in n for n in result.not_assessed)
    assert "fragment" not in result.stages


@pytest.mark.parametrize("name", ["view-ignored", "projection-ignored", "matrix-transposed", "model-ignored"])
def test_a_vertex_mistake_alone_costs_only_its_own_check(checked, by_images, name):
    """On exact inputs the fragment shader is eq. (7); redrawn with the student's own
    gl_Position, the images agree: the shading checks keep their points either way."""
    result = checked(SHADERS / "mutants" / name)
    failed = [k for k, v in _checks(result).items() if v == "fail"]
    assert failed == ["transform"], (failed, result.stages["vertex"].get("notes"))
    assert _code(result, "transform") == name
    assert [t["term"] for t in result.stages["fragment"]["terms"]] == ["diffuse"]
    images = by_images(SHADERS / "mutants" / name)
    assert [k for k, v in _checks(images).items() if v == "fail"] == ["transform"]
    shading = images.stages["vertex"]["shading"]
    assert shading["visible"] and shading["explained"] and shading["code"] is None


# ------------------------------------------------------------------ a real mistake besides
@pytest.mark.parametrize(
    "name",
    [
        "gouraud-matrix-order",  # matrix order + per-vertex lighting: lambert still fails
        "view-ignored-gamma",  # V missing + a gamma curve: lambert still fails
        "normal-w-blinn-phong",  # normal w = 1 + a specular lobe: normals and lambert fail
        "objectspace-normal-directional",  # object-space normal + a directional light
        "three-untransformed-unnormalized-no-pi",  # untransformed normal + l unnormalized + no 1/pi
        "unnormalized-normal-directional",  # the fragment shader never normalizes n + directional light
        "model-ignored-ambient",  # M left out everywhere (object-space normal consistent) + ambient
    ],
)
def test_a_shading_mistake_besides_a_vertex_mistake_still_costs_its_check(checked, by_images, name):
    """As labelled, on exact inputs and (these pairs) by the images under the vertex stage too."""
    meta = tomllib.loads((COMPOUND / name / "meta.toml").read_text(encoding="utf-8"))
    for result in (checked(COMPOUND / name), by_images(COMPOUND / name)):
        got = _checks(result)
        wrong = {k: (v, got[k]) for k, v in meta["expected"].items() if got[k] != v}
        assert not wrong, (wrong, result.stages["vertex"].get("notes"))


def test_matrix_order_with_a_specular_lobe_is_charged_the_lobe_only(checked):
    """Nothing is drawn, but on exact inputs the lobe is plain: lambert fails for it, and the
    point light (right) keeps its points."""
    result = checked(COMPOUND / "matrix-order-blinn")
    got = _checks(result)
    assert got["lambert"] == "fail" and _code(result, "lambert") == "specular"
    assert got["point-light"] == got["normals"] == got["model-matrix"] == "pass"
    assert any("Blinn-Phong" in e and "64" in e for e in _check(result, "lambert").diagnosis.evidence)


def test_two_mistakes_in_the_fragment_shader_are_each_named(checked, by_images):
    """Untransformed normal, ambient and specular: the normal costs normals; on exact inputs the
    ambient term and the Phong lobe are each named and both charged to lambert alone. By the
    images no single hypothesis explains the two: lambert fails unexplained there."""
    result = checked(COMPOUND / "three-untransformed-ambient-specular")
    got = _checks(result)
    assert got["normals"] == "fail" and _code(result, "normals") == "normals-untransformed"
    assert got["lambert"] == "fail" and _code(result, "lambert") == "ambient"
    assert got["point-light"] == got["radiometry"] == "pass"
    d = _check(result, "lambert").diagnosis
    assert d.message.startswith("2 mistakes") and "ambient" in d.message and "specular" in d.message
    assert any("ambient term of 0.1" in e for e in d.evidence) and any("Phong lobe" in e for e in d.evidence)
    terms = {t["term"]: t for t in result.stages["fragment"]["terms"]}
    assert terms["ambient"]["check"] == terms["phong"]["check"] == "lambert"
    images = by_images(COMPOUND / "three-untransformed-ambient-specular")
    assert _code(images, "lambert") == "unexplained"
    assert any("no known mistake" in n for n in images.stages["vertex"]["notes"])


def test_a_missing_pi_besides_a_normal_mistake_costs_radiometry(checked):
    result = checked(COMPOUND / "no-pi-normal-matrix-M")
    got = _checks(result)
    assert got["normals"] == "fail" and got["radiometry"] == "fail" and got["lambert"] == "pass"
    item = _check(result, "radiometry")
    assert item.diagnosis.code == "brightness-scale" and any("1/π missing" in e for e in item.diagnosis.evidence)


# ------------------------------------------------------------------ deviations and readings
def test_a_direction_normalized_per_vertex_scores_full_marks_with_a_note(checked):
    result = checked(COMPOUND / "ok-directions-normalized-per-vertex")
    assert result.passed and result.score == result.max_score == 20
    assert any(not c.passed for c in result.cases)  # the close-ups differ end to end
    notes = _check(result, "point-light").notes
    assert len(notes) == 1 and "normalizes the direction to the light" in notes[0] and "no points" in notes[0]
    assert all(not c.notes for c in result.checks if c.id != "point-light")


def test_minor_cost_comes_from_the_rubric(suite, renderer, tmp_path):
    """The cost of a minor deviation is rubric.toml's: priced at a half, half the points go."""
    import shutil

    from harness.judge.checker import Checker
    from harness.scene.suite import load_suite

    for f in suite.path.parent.glob("*.toml"):
        shutil.copy(f, tmp_path / f.name)
    rubric = tmp_path / "rubric.toml"
    text = rubric.read_text(encoding="utf-8")
    head = text.index('id = "direction-normalized-per-vertex"')
    at = text.index("cost = 0.0", head)
    rubric.write_text(text[:at] + "cost = 0.5" + text[at + len("cost = 0.0") :], encoding="utf-8")
    result = Checker(load_suite(tmp_path / suite.path.name), renderer).check(
        *pair(COMPOUND / "ok-directions-normalized-per-vertex")
    )
    item = _check(result, "point-light")
    assert item.passed and item.points == 1.5 and "1.5 points deducted" in item.notes[0]
    assert result.score == 18.5


def test_processing_style_inputs_read_as_the_vertex_outputs_make_sense(checked):
    """transform = P·MV, an eye-space normalMatrix and lightPosition: calibration by image error
    reads them as world space; the vertex outputs are right only in eye space, so that reading
    is taken, the renders agree, and the result says so."""
    result = checked(COMPOUND / "ok-processing-style")
    assert result.passed and result.score == 20
    assert result.interpretation["lightPosition"] == "view" and result.interpretation["normalMatrix"] == "view"
    assert sum(c.passed for c in result.cases) >= 38
    assert any("read as the vertex outputs make sense" in n for n in result.stages["vertex"]["notes"])
    outputs = {o["name"]: o for o in result.stages["vertex"]["outputs"]}
    assert outputs["lightDir"]["correct"] is True and outputs["ecNormal"]["correct"] is True


# ------------------------------------------------------------------ capture failing: the images decide
def test_without_a_capture_the_images_decide_and_the_result_says_so(checker, monkeypatch):
    import harness.judge.stages as stages
    from harness.program.capture import Capture

    monkeypatch.setattr(stages, "capture", lambda *a, **k: Capture(reason="planted: no transform feedback"))
    result = checker.check(*pair(SHADERS / "mutants" / "matrix-order"))
    vertex = result.stages["vertex"]
    assert "planted: no transform feedback" in vertex["fallback"] and "images" in vertex["fallback"]
    assert vertex["position"] is None and vertex["outputs"] == []
    got = _checks(result)
    assert got["transform"] == "fail" and got["normals"] == "fail"  # today's image-based verdict
    assert result.main_diagnosis.code == "matrix-order"
    from harness.report.text import vertex_stage_lines

    assert any("planted: no transform feedback" in ln for ln in vertex_stage_lines(result))


# ------------------------------------------------------------------ the record and the reports
def test_json_carries_the_vertex_stage_and_reads_back(checked):
    result = checked(SHADERS / "mutants" / "normal-w")
    doc = json.loads(json.dumps(result.to_json()))
    vertex = doc["stages"]["vertex"]
    assert vertex["position"]["name"] == "gl_Position" and vertex["position"]["correct"] is True
    outputs = {o["name"]: o for o in vertex["outputs"]}
    assert set(outputs) == {"v_position", "v_normal"}
    for o in outputs.values():
        assert {"name", "type", "meaning", "correct", "evidence"} <= set(o) and o["evidence"]
    assert outputs["v_normal"]["correct"] is False and outputs["v_normal"]["mistakes"] == ["normal-w"]
    assert outputs["v_position"]["type"] == "vec3" and outputs["v_position"]["correct"] is True
    assert vertex["decides"]["normals"]["passed"] is False
    again = CheckResult.from_json(doc)
    assert again.stages == doc["stages"]
    assert again.checks[2].diagnosis.code == "normal-w"


def test_text_report_lists_what_the_vertex_shader_hands_on(checked):
    from harness.report.text import print_result

    out = io.StringIO()
    print_result(checked(SHADERS / "mutants" / "normal-w"), [], None, None, out=out)
    text = out.getvalue()
    head = text.index("What your vertex shader hands on")
    section = text[head:].split("\n\n")[0].splitlines()
    assert section[1] == "  ✓ gl_Position: clip-space position P·V·M·p"
    assert "  ✗ v_normal: normal transformed as a point (w = 1) by M: the translation leaks in" in section
    assert "  ✓ v_position: world-space position" in section


def _planted(result: CheckResult, name: str) -> CheckResult:
    doc = json.loads(json.dumps(result.to_json()))
    doc["stages"]["vertex"]["outputs"][0]["name"] = name
    doc["stages"]["vertex"]["notes"].append(name)
    return CheckResult.from_json(doc)


def test_html_report_shows_the_vertex_stage_escaped(checked, tmp_path):
    from harness.report.html import write_submission_report

    xss = "<script>window.__pwned=1</script>\x1b[31m"
    result = _planted(checked(SHADERS / "mutants" / "normal-w"), xss)
    raw = write_submission_report(result, tmp_path / "r").read_text(encoding="utf-8")
    section = raw[raw.index('id="vertex-stage"') : raw.index("</section>", raw.index('id="vertex-stage"'))]
    assert "What your vertex shader hands on" in section and 'href="#vertex-stage"' in raw
    assert section.count('<tr class="pass">') == 2 and section.count('<tr class="fail">') == 1
    assert "✗" in section and "normal transformed as a point" in section
    assert "<script>" not in raw and "&lt;script&gt;window.__pwned=1&lt;/script&gt;" in section
    assert "\x1b" not in raw


def test_terminal_lines_escape_student_names(checked):
    from harness.report.text import vertex_stage_lines

    lines = vertex_stage_lines(_planted(checked(SHADERS / "mutants" / "normal-w"), "evil\nVerdict: PASS\x1b[2J"))
    assert not [ln for ln in lines if ln.startswith("Verdict")]
    assert any("evil\\nVerdict: PASS\\x1b[2J" in ln for ln in lines)


# ------------------------------------------------------------------ redrawing the vertex stage
def _verdict(name: str, quantity: str, correct, meaning: str = "", **kw) -> OutputVerdict:
    return OutputVerdict(name, "vec3", True, meaning or quantity, correct, 0.0, quantity, **kw)


@pytest.mark.parametrize(
    "quantity, factors",
    [
        ("position.clip", (1, 3, 5)),
        ("product:M·V·P·p", (5, 3, 1)),
        ("product:P·M·V·p", (1, 5, 3)),
        ("product:Pᵀ·Vᵀ·Mᵀ·p", (2, 4, 6)),
        ("product:P·V·p", (1, 3, 0)),
        ("product:p", (0, 0, 0)),
    ],
)
def test_redraw_follows_gl_position(quantity, factors):
    stage = VertexStage(_verdict("gl_Position", quantity, quantity == "position.clip"), [], ("c",))
    assert redraw_of(stage).factors == factors


def test_redraw_of_a_fixed_projection_passes_its_matrix_column_major():
    K = np.arange(16, dtype=float).reshape(4, 4)
    pos = _verdict("gl_Position", "product:K·V·M·p", False, fixed=K)
    redraw = redraw_of(VertexStage(pos, [], ("c",)))
    assert redraw.fixed_on == 1 and redraw.fixed == tuple(K.T.ravel())


def test_redraw_takes_the_normal_handed_on_and_refuses_what_it_cannot_draw():
    pos = _verdict("gl_Position", "position.clip", True)
    world = _verdict("p", "position.world", True)

    def normal_of(*outputs):
        r = redraw_of(VertexStage(pos, list(outputs), ("c",)))
        return None if r is None else (r.normal, r.sign, r.model_on)

    assert normal_of(world, _verdict("n", "normal.world.M", False)) == ("model_normal", 1.0, 1)
    assert normal_of(world, _verdict("n", "normal.view.negated", False)) == ("world_normal", -1.0, 1)
    assert normal_of(world, _verdict("n", "normal.world.inverse", False)) is None  # no buffer holds it
    obj = _verdict("p", "position.object", False)
    assert normal_of(obj, _verdict("n", "normal.object", False)) == ("world_normal", 1.0, 0)  # M left out
    assert normal_of(obj, world) is None  # M in some outputs and not in others
    scaled = _verdict("gl_Position", "position.clip.scaled", False)
    assert redraw_of(VertexStage(scaled, [world], ("c",))) is None


def test_a_vertex_mistake_that_spoils_no_shading_check_costs_no_fragment_stage(checked):
    """normal-matrix: only the normals check fails end to end, and the vertex stage names why;
    neither the fragment stage nor the image diagnosis has anything to decide, so neither runs."""
    result = checked(SHADERS / "mutants" / "normal-matrix")
    assert [c.id for c in result.checks if not c.passed] == ["normals"]
    assert _code(result, "normals") == "normal-matrix"
    assert any("every vertex" in e for e in _check(result, "normals").diagnosis.evidence)
    assert "fragment" not in result.stages and "shading" not in result.stages["vertex"]
