"""The host checks on Recordings built in Python (tests/host_recordings.py): a correct
program passes all seven; each planted mistake fails exactly the check that owns it, with the
C++ line named; frames are real renders of a GLSL program on moderngl (llvmpipe)."""

from __future__ import annotations

import pytest
from host_recordings import LINES, maker, record, student

from harness.judge.host import judge
from harness.judge.rubric import load_rubric
from harness.judge.rubric_data import HANDIN_FAMILIES
from harness.scene.suite import load_suite

HOST = ("buffers", "vao", "uniforms", "projection", "view", "animation", "draw")


@pytest.fixture(scope="module")
def rubric():
    return load_rubric(load_suite()).for_handin()


def run(rubric, s):
    return judge(record(s), s.sources, rubric=rubric, ctx=maker().ctx)


def failing(j) -> dict[str, str]:
    """Failing checks with a diagnosis of their own -> its code."""
    return {i.id: i.diagnosis.code for i in j.items if not i.passed and i.diagnosis}


def test_a_correct_program_passes_every_host_check(rubric):
    j = run(rubric, student())
    assert [i.id for i in j.items] == list(HOST)
    assert failing(j) == {} and j.findings == []
    assert j.score == sum(i.max_points for i in j.items) == 8
    # the frames are compared, and equal the harness's render
    assert len(j.frames) == 4 and all(f["coverage_mismatch"] == 0 for f in j.frames)
    # P follows the resize to 600x600 (frame 2)
    assert [round(p["aspect"], 4) for p in j.projection] == [1.3333, 1.3333, 1.0, 1.0]
    assert j.view[0]["camera"] == pytest.approx([0.5, 1.5, 4.0], abs=1e-4)


# mistake -> (the check that owns it, its code, the Renderer.cpp line named or None)
MISTAKES = {
    "integer-aspect": (dict(integer_aspect=True), "projection", "integer-aspect", LINES["aspect"]),
    "fov-degrees": (dict(degrees_as_radians=True, fov_deg=45), "projection", "fov-degrees", LINES["fov"]),
    "sign-in-p": (dict(sign_p22=True), "projection", "projection-sign", LINES["projection"]),
    "w-unnormalized": (dict(view="unnormalized"), "view", "view-unnormalized", LINES["w"]),
    "cross-swapped": (dict(view="swapped"), "view", "cross-swapped", LINES["cross"]),
    "no-depth-test": (dict(depth_test=False), "draw", "no-depth-test", LINES["depth"]),
    "zero-depth-bits": (dict(depth_bits=0), "draw", "no-depth-buffer", LINES["depth"]),
    "static-model": (dict(animated=False), "animation", "static-model", None),
    "no-transpose": (dict(transpose=False), "uniforms", "missing-transpose", LINES["proj_upload"]),
    "no-swap": (dict(swap=False), "draw", "no-swap", None),
    "location-minus-1": (dict(model_name="uModel"), "uniforms", "uniform-location", LINES["uniform_location"]),
    "index-overflow": (dict(index_count=48), "draw", "index-overflow", None),
    "fixed-aspect": (dict(), "projection", "projection-not-resized", LINES["aspect"]),
}


@pytest.mark.parametrize("name", list(MISTAKES))
def test_each_mistake_fails_the_check_that_owns_it_and_no_other(rubric, name):
    kw, check, code, line = MISTAKES[name]
    s = student(**kw)
    if name == "fixed-aspect":  # P built once for 800x600 and kept after the resize
        fixed = s.projection(800, 600)
        s.projection = lambda w, h: fixed
    j = run(rubric, s)
    assert failing(j) == {check: code}, [f.message for f in j.findings]
    assert [i.id for i in j.items if not i.passed] == [check]
    item = next(i for i in j.items if i.id == check)
    assert item.points == 0 and item.diagnosis.hint
    if line is not None:
        assert item.diagnosis.message.startswith(f"Renderer.cpp:{line} `"), item.diagnosis.message
    assert [f.code for f in j.findings] == [code]


def test_the_integer_division_message_names_the_line_and_the_aspect(rubric):
    j = run(rubric, student(integer_aspect=True))
    msg = next(i for i in j.items if i.id == "projection").diagnosis.message
    assert msg.startswith(
        "Renderer.cpp:18 `float(viewport_width / viewport_height)`: "
        "integer division, aspect 1 for an 800x600 viewport (eq. 3)"
    )


def test_several_instances_with_different_model_matrices_pass_animation(rubric):
    j = run(rubric, student(animated=False, instances=3))
    assert failing(j) == {}


def test_two_mistakes_give_two_findings(rubric):
    j = run(rubric, student(integer_aspect=True, swap=False))
    assert failing(j) == {"projection": "integer-aspect", "draw": "no-swap"}
    assert [i.id for i in j.items if not i.passed] == ["projection", "draw"]
    assert j.score == 8 - 1.5 - 1


def test_a_missing_transpose_is_named_by_the_frames_too(rubric):
    """The frames as GLSL receives the matrices fit, the matrices the math library means do not."""
    j = run(rubric, student(transpose=False))
    assert all(f["coverage_mismatch"] > 0.5 and f["as_glsl_receives"]["coverage_mismatch"] == 0 for f in j.frames)


def test_a_frame_that_is_not_the_programs_own_geometry_fails_draw(rubric):
    from dataclasses import replace

    s = student()
    rec = record(s)
    other = record(student(view="swapped"))  # what another camera shows, under this recording's matrices
    frames = tuple(replace(f, color=o.color, depth=o.depth) for f, o in zip(rec.frames, other.frames))
    j = judge(replace(rec, frames=frames), s.sources, rubric=rubric, ctx=maker().ctx)
    assert failing(j) == {"draw": "frame-differs"}


def test_objects_created_every_frame_is_a_minor_finding(rubric):
    j = run(rubric, student(new_buffers_each_frame=True))
    assert failing(j) == {}
    buffers = next(i for i in j.items if i.id == "buffers")
    assert buffers.passed and any("every frame" in n for n in buffers.notes)
    assert [m["code"] for m in j.to_json()["minor"]] == ["per-frame-objects"]


def test_nothing_drawn_fails_draw(rubric):
    from dataclasses import replace

    rec = record(student(), with_frames=False)
    empty = replace(rec, frames=tuple(replace(f, draws=()) for f in rec.frames))
    j = judge(empty, {}, rubric=rubric, frames=False)
    assert failing(j) == {"draw": "no-draw"}
    assert not any(i.passed for i in j.items) and j.score == 0


def test_to_json_is_plain_data(rubric):
    import json

    j = run(rubric, student(integer_aspect=True))
    doc = json.loads(json.dumps(j.to_json()))
    assert doc["checks"]["projection"] == "failed" and doc["findings"][0]["line"] == 18
    assert {"fov_deg", "aspect", "near", "far"} <= set(doc["projection"][0])


def test_the_hand_in_rubric_adds_the_host_checks_and_keeps_the_shader_only_one():
    shader = load_rubric(load_suite())
    handin = shader.for_handin()
    assert shader.total == handin.total == 20
    assert [c.id for c in shader.checks if c.family in HANDIN_FAMILIES] == []
    assert [c.id for c in handin.checks if c.family in HANDIN_FAMILIES] == list(HOST)
    assert sum(c.points for c in handin.checks) == 20
    assert shader.not_assessed and not handin.not_assessed
