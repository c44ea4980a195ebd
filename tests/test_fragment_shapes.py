"""Real shapes of fragment shaders the stage analysis got wrong (issue 25): a colour that does
not depend on the light, c_d from a texture, a light vector from the clip-space position, and
extra terms behind zero-fed uniforms. End to end on llvmpipe, each fixture of shaders/compound/fr-*."""

from __future__ import annotations

from helpers import SHADERS

COMPOUND = SHADERS / "compound"


def _check(result, cid):
    return next(c for c in result.checks if c.id == cid)


def test_an_overwritten_colour_earns_neither_lambert_nor_point_light(checked):
    result = checked(COMPOUND / "fr-colour-overwritten")
    point = _check(result, "point-light")
    assert not point.passed and point.points == 0
    # the statement that last writes the colour, named with its file and line
    assert "task3.frag:20 `color = vec4(0.3, 0.3, 0.3, 1.0);` overwrites it" in point.diagnosis.message
    assert not _check(result, "lambert").passed
    assert any("overwrites the colour output" in e for e in _check(result, "lambert").diagnosis.evidence)
    fragment = result.stages["fragment"]
    assert fragment["depends"] == {"light": False, "normal": False}
    assert fragment["colour_written"]["line"] == 20
    # no passing check says the fragment shader is right without naming what the renders owe
    for c in result.checks:
        assert not any("though each stage on its own" in n for n in c.notes), c


def test_a_colour_that_changes_with_the_light_keeps_its_credit(checked):
    result = checked(SHADERS / "mutants" / "brightness-scale")  # eq. (7) without its 1/pi
    assert result.stages["fragment"]["depends"] == {"light": True, "normal": True}
    assert _check(result, "lambert").passed and _check(result, "point-light").passed
    # a light fixed in the world does not follow the camera: its own mistake is charged, not "unlit"
    fixed = checked(SHADERS / "mutants" / "light-position")
    assert fixed.stages["fragment"]["depends"] == {"light": False, "normal": True}
    assert _check(fixed, "lambert").passed
    assert _check(fixed, "point-light").diagnosis.code == "light-position"


def test_a_sampler_is_bound_to_the_harness_texture_and_listed(checked):
    result = checked(COMPOUND / "fr-texture-lambert")
    roles = {b.name: (b.role, b.interpretation) for b in result.bindings}
    assert roles["faceTex"][0] == "texture" and "c_d" in roles["faceTex"][1]
    assert roles["texCoord"][0] == "texcoord" and "(0.5, 0.5)" in roles["texCoord"][1]
    # judged as for a uniform c_d, radiometry from the texel
    assert result.passed and result.score == result.max_score == 20
    assert result.expected_scale is not None


def test_a_texture_alone_is_a_constant_c_d_without_light(checked):
    result = checked(COMPOUND / "fr-texture-only")
    words = [t["words"] for t in result.stages["fragment"]["terms"]]
    assert any("constant colour c_d" in w for w in words), words
    point = _check(result, "point-light")
    assert not point.passed and "task3.frag:15" in point.diagnosis.message
    # the pattern texture shows which coordinates it samples at: the ones fed
    assert "tex: sampled at (0.5, 0.5), the texture coordinates the harness feeds" in result.stages["fragment"]["notes"]


def test_the_pattern_texture_reads_coordinates_of_the_shaders_own(checker, tmp_path):
    from helpers import pair

    from harness.submission.source import ShaderSource

    vertex, fragment = pair(COMPOUND / "fr-texture-only")
    own = fragment.text.replace("texture(tex, uv)", "texture(tex, worldPos.xy * 0.1 + 0.5)")
    result = checker.check(vertex, ShaderSource(own, "task3.frag"))
    notes = result.stages["fragment"]["notes"]
    assert any(n.startswith("tex: sampled at coordinates of the shader's own, from (") for n in notes), notes


def test_a_light_vector_from_the_clip_position_costs_point_light_only(checked):
    result = checked(COMPOUND / "fr-clip-light-vector")
    failed = [c.id for c in result.checks if not c.passed]
    assert failed == ["point-light"], failed
    assert _check(result, "point-light").diagnosis.code == "mixed-spaces"
    fragment = result.stages["fragment"]
    assert fragment["exact"] and any(t["term"] == "light-vector-space" for t in fragment["terms"])
    assert any("pos: the clip-space position" in n for n in fragment["notes"])


def test_terms_behind_zero_fed_uniforms_are_priced_as_their_minor_entry(checked, suite):
    from harness.judge.rubric_data import load_rubric

    minor = load_rubric(suite).minor_deviation("extra-term-behind-uniform")
    result = checked(COMPOUND / "fr-terms-behind-uniforms")
    lambert = _check(result, minor.check)
    if minor.cost < 1:
        assert lambert.passed and lambert.points == round(lambert.max_points * (1 - minor.cost), 6) < lambert.max_points
        note = next(n for n in lambert.notes if "behind uniforms" in n)
    else:  # the course prices it at the whole check (the default): the check's mistake, as found
        d = lambert.diagnosis
        assert not lambert.passed and lambert.points == 0 and d.code == "ambient" and d.line == 21
        note = " ".join([d.message, *d.evidence])
        assert sum(c.max_points - c.points for c in result.checks) == lambert.max_points  # that check alone
    assert "ambientStrength" in note and "an ambient term of 8 c_d∘E_L" in note and "Blinn-Phong" in note
    assert "task3.frag:21" in note and "task3.frag:24" in note
    found = result.stages["extra_terms"]
    assert [w["line"] for w in found["where"]] == [21, 24] and found["uniforms"][0] == "ambientStrength"
    # the reference feeds no uniform 0: nothing found, nothing deducted
    reference = checked(SHADERS / "reference")
    assert reference.score == 20 and not any("behind uniforms" in n for c in reference.checks for n in c.notes)


def test_the_colour_write_is_the_last_statement_that_writes_the_output():
    from harness.judge.colour_write import colour_write, first_use
    from harness.submission.source import ShaderSource

    text = (
        "#version 330 core\nout vec4 c;\nuniform float k;\nvoid main() {\n"
        "    c = vec4(1.0); // c = vec4(0.0);\n    c.rgb *= k;\n    /* c = vec4(2.0); */\n}\n"
    )
    w = colour_write(ShaderSource(text, "f.frag"))
    assert (w.line, w.excerpt, w.overwrites) == (6, "c.rgb *= k;", False)  # comments are not statements
    again = colour_write(ShaderSource(text.replace("c.rgb *= k;", "c = vec4(0.3);"), "f.frag"))
    assert again.overwrites and again.where() == "f.frag:6 `c = vec4(0.3);`"
    legacy = colour_write(ShaderSource("void main() {\n gl_FragColor = vec4(1.0);\n}\n", "old.frag"))
    assert legacy.line == 2
    assert first_use(ShaderSource(text, "f.frag"), "k").line == 6  # its declaration (line 3) left out


def test_only_a_sampler_takes_the_texture_role():
    from harness.program.binding import shape_problem
    from harness.program.introspect import Input

    sampler, colour = Input("tex", "sampler", "sampler2D"), Input("kd", "uniform", "vec3")
    assert shape_problem("texture", "", sampler) is None
    assert shape_problem("diffuse_colour", "", sampler) and shape_problem("texture", "", colour)
