"""Issue 25, item 7 (the fragment side): a colour that no model explains, split into the summands
of the statement that writes it, each drawn alone on exact inputs and fitted alone. The diffuse
summand decides the point light; the others are charged to lambert, named with their statement
(judge/summands.py; the real gl4d-api8-hello16 and -advmod11 of tests/real_pairs are this shape)."""

from __future__ import annotations

from pathlib import Path

from harness.submission.source import ShaderSource
from harness.submission.statements import colour_sum, with_one_summand

SHADERS = Path(__file__).resolve().parent.parent / "shaders"
FIXTURE = SHADERS / "compound" / "fsub-view-lobe-ambient"

HEAD = "#version 330 core\nin vec3 n;\nuniform vec3 c;\nout vec4 fragColor;\n"


def _source(body: str) -> ShaderSource:
    return ShaderSource(HEAD + "void main() {\n" + body + "\n}\n", "f.frag")


def test_the_colour_is_followed_back_to_its_sum():
    found = colour_sum(
        _source(
            "  float d = max(dot(n, n), 0.0);\n"
            "  vec3 tmp = 0.2 * c + d * c - vec3(0.1);\n"
            "  vec3 colour = tmp;\n"
            "  fragColor = vec4(colour, 1.0);"
        )
    )
    assert found is not None
    assert found.summands == ("0.2 * c", "d * c", "-(vec3(0.1))")
    assert (found.span.line, found.gl_type) == (7, "vec3")
    assert "max" in found.calls[1] and "max" not in found.calls[0]  # d followed back to what sets it


def test_no_sum_where_the_colour_is_not_one():
    assert colour_sum(_source("  fragColor = vec4(c * max(dot(n, n), 0.0), 1.0);")) is None
    assert colour_sum(_source("  fragColor = vec4(0.0);\n  fragColor.rgb = c + c;")) is None  # a swizzle
    five = " + ".join(["c"] * 5)
    assert colour_sum(_source(f"  vec3 t = {five};\n  fragColor = vec4(t, 1.0);")) is None  # over MAX_SUMMANDS


def test_one_program_draws_each_summand_alone(renderer):
    """The rewrite compiles, and the selector picks each summand in turn."""
    src = _source("  vec3 t = 0.25 * c + 0.5 * c;\n  fragColor = vec4(t, 1.0);")
    text = with_one_summand(src, colour_sum(src), "harness_sm_which")
    assert "harness_sm_which == 0 ? vec3(0.25 * c) : vec3(0.5 * c)" in text
    renderer.make_current()
    vert = "#version 330 core\nin vec3 p;\nout vec3 n;\nvoid main() { n = p; gl_Position = vec4(p, 1.0); }\n"
    prog = renderer.ctx.program(vertex_shader=vert, fragment_shader=text)
    try:
        assert "harness_sm_which" in prog and "c" in prog
    finally:
        prog.release()


def test_the_diffuse_summand_decides_point_light_and_the_others_are_lambert(checked):
    result = checked(FIXTURE)
    checks = {c.id: c for c in result.checks}
    assert checks["point-light"].passed and checks["radiometry"].passed
    lambert = checks["lambert"]
    assert not lambert.passed and lambert.diagnosis.code == "ambient"
    assert "2 mistakes" in lambert.diagnosis.message and "specular" in lambert.diagnosis.message
    assert lambert.diagnosis.evidence[0].endswith(
        "task3.frag:24 `ambientColour` is an ambient term; `0.3 * highlight * lightColor` a specular lobe"
    )
    assert lambert.diagnosis.line == 24
    split = result.stages["fragment"]["summands"]
    kinds = {s["text"]: s["kind"] for s in split["summands"]}
    assert kinds == {
        "diffuseColor / PI * lightColor * diffuse": "light",
        "ambientColour": "ambient",
        "0.3 * highlight * lightColor": "specular",
    }
    assert not result.stages["fragment"]["exact"]  # the whole fits no model: the split is what decided


def test_an_exact_fit_is_not_split(checked):
    """Cheap: a response a model explains is never split (no extra program, no probe renders)."""
    result = checked(SHADERS / "compound" / "ambient-specular-phong")
    fragment = result.stages.get("fragment") or {}
    assert fragment.get("exact") and fragment.get("summands") is None
