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


# ------------------------------------------------------------------ the first example
def test_matrix_order_keeps_its_normals_and_model_matrix_points(checked):
    result = checked(SHADERS / "mutants" / "matrix-order")
    got = _checks(result)
    assert got["transform"] == "fail" and _code(result, "transform") == "matrix-order"
    assert got["normals"] == got["model-matrix"] == got["builds"] == "pass"
    # M·V·P·p draws nothing in any case: the shading cannot be seen, so it is neither charged
    # nor given: left to the TA, and said so
    assert got["lambert"] == got["point-light"] == got["radiometry"] == "not-assessed"
    assert any("Lambertian" in n and "TA" in n for n in result.not_assessed)
    assert result.score == 7 and result.max_score == 13
    vertex = result.stages["vertex"]
    assert vertex["position"]["correct"] is False and "M·V·P·p" in vertex["position"]["meaning"]
    assert vertex["decides"]["normals"]["passed"] is True
    evidence = next(c for c in result.checks if c.id == "transform").diagnosis.evidence
    assert any("transform feedback" in e for e in evidence)


@pytest.mark.parametrize("name", ["view-ignored", "projection-ignored", "matrix-transposed", "model-ignored"])
def test_a_vertex_mistake_alone_costs_only_its_own_check(checked, name):
    """Redrawn with the student's own gl_Position, eq. (7) explains the shading: the shading
    checks failed in the images only as a consequence, and keep their points."""
    result = checked(SHADERS / "mutants" / name)
    failed = [k for k, v in _checks(result).items() if v == "fail"]
    assert failed == ["transform"], (failed, result.stages["vertex"].get("notes"))
    assert _code(result, "transform") == name
    shading = result.stages["vertex"]["shading"]
    assert shading["visible"] and shading["explained"] and shading["code"] is None


# ------------------------------------------------------------------ conservative: a real mistake besides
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
def test_a_shading_mistake_besides_a_vertex_mistake_still_costs_its_check(checked, name):
    meta = tomllib.loads((COMPOUND / name / "meta.toml").read_text(encoding="utf-8"))
    result = checked(COMPOUND / name)
    got = _checks(result)
    wrong = {k: (v, got[k]) for k, v in meta["expected"].items() if got[k] != v}
    assert not wrong, (wrong, result.stages["vertex"].get("notes"))


def test_matrix_order_with_a_specular_lobe_is_not_forgiven(checked):
    """Nothing is drawn, so the specular lobe cannot be seen: lambert is not given away."""
    got = _checks(checked(COMPOUND / "matrix-order-blinn"))
    assert got["lambert"] != "pass" and got["normals"] == got["model-matrix"] == "pass"


def test_two_mistakes_in_the_fragment_shader_keep_todays_verdict(checked):
    """Untransformed normal, ambient and specular: under the vertex stage two fragment
    mistakes remain, which no single hypothesis explains: the shading checks stay failed."""
    result = checked(COMPOUND / "three-untransformed-ambient-specular")
    got = _checks(result)
    assert got["normals"] == "fail" and _code(result, "normals") == "normals-untransformed"
    assert got["lambert"] == "fail" and _code(result, "lambert") == "unexplained"
    assert any("no known mistake" in n for n in result.stages["vertex"]["notes"])


def test_a_missing_pi_besides_a_normal_mistake_costs_radiometry(checked):
    result = checked(COMPOUND / "no-pi-normal-matrix-M")
    got = _checks(result)
    assert got["normals"] == "fail" and got["radiometry"] == "fail" and got["lambert"] == "pass"
    item = next(c for c in result.checks if c.id == "radiometry")
    assert item.diagnosis.code == "brightness-scale" and "missing 1/pi" in item.diagnosis.message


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
