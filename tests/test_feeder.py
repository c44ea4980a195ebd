"""The harness's own vertex shader in place of the student's (harness/program/feeder.py): the
same outputs declared, each written with the exact, correct value of what the vertex stage
identified it as, linked with the student's fragment shader; the probe and the G-buffer."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from helpers import SHADERS, calibrated_capture, pair

from harness.judge.fragment_stage import feed_outputs
from harness.judge.vertex_stage import identify
from harness.program.binding import HARNESS_SCALE, assign_roles
from harness.program.capture import capture
from harness.program.compile import build_program
from harness.program.feeder import PREFIX, FeedOutput, build_feeder, feeder_source, make_probe, surface
from harness.program.introspect import inputs_of
from harness.submission.source import ShaderSource

VARIANTS = sorted(p.name for p in (SHADERS / "variants").iterdir() if p.is_dir())
CORRECT = {
    "position.world",
    "position.view",
    "normal.world",
    "normal.view",
    "light.world",
    "light.view",
    "constant",
    "colour.lambert",
}
# mutant or pair -> {output: (identified key, key the feeder writes instead)}
REPLACED = {
    "mutants/normals-untransformed": {"Normal_worldspace": ("normal.object", "normal.world")},
    "mutants/normal-w": {"v_normal": ("normal.world.w1", "normal.world")},
    "mutants/normal-matrix": {"worldNormal": ("normal.world.M", "normal.world")},
    "mutants/model-ignored": {
        "world_position": ("position.object", "position.world"),
        "world_normal": ("normal.object", "normal.world"),
    },
    "compound/three-untransformed-ambient-specular": {"frag_normal": ("normal.object", "normal.world")},
    "compound/untransformed-normal-gamma": {"v_Normal": ("normal.object", "normal.world")},
    "compound/normal-w-blinn-phong": {"v_normal": ("normal.world.w1", "normal.world")},
}


@pytest.fixture(scope="module")
def identified(renderer, suite, checker):
    """folder -> (vertex, fragment, binding, feeds): the vertex stage over every case, the
    binding calibrated as the checker calibrates it."""
    done = {}

    def run(folder: Path):
        if folder not in done:
            vertex, fragment = pair(folder)
            binding, cap = calibrated_capture(renderer, suite, checker, vertex, fragment)
            done[folder] = (vertex, fragment, binding, feed_outputs(cap, identify(cap)))
        return done[folder]

    return run


def _feeder(renderer, identified, folder: Path):
    vertex, fragment, binding, feeds = identified(folder)
    feeder, why = build_feeder(renderer, vertex, fragment, feeds, binding)
    assert feeder is not None, why
    return feeder


# ------------------------------------------------------------------ the source
def test_reference_source_declares_the_same_outputs(identified):
    vertex, fragment, _, feeds = identified(SHADERS / "reference")
    text, written, space, notes = feeder_source(vertex, fragment, feeds)
    assert text.startswith("#version 330 core\n")
    assert "out vec3 worldPosition;" in text and "out vec3 worldNormal;" in text
    assert "worldPosition = _harness_xw;" in text and "worldNormal = _harness_nw;" in text
    assert f"gl_Position = {PREFIX}probe == 1 ? vec4({PREFIX}screen, 0.0, 1.0) : {PREFIX}clip;" in text
    assert space == "world" and notes == []
    assert {w.name: w.meaning for w in written} == {"worldPosition": "position.world", "worldNormal": "normal.world"}
    # every identifier of the harness's own is prefixed: none can clash with a student's
    declared = set(re.findall(r"\b(?:in|uniform)\s+\w+\s+(\w+);", text))
    assert declared and all(name.startswith(PREFIX) for name in declared)


@pytest.mark.parametrize(
    "folder, expected",
    [
        ("compound/ok-interface-blocks", ["#version 410 core", "out VertexData {", "} vs_out;", "vs_out.normal = "]),
        ("variants/model-to-world-naming", ["out VS_OUT {", "    vec3 vertex;", "} vs_out;", "vs_out.vertex = "]),
        (
            "compound/ok-flat-normal-ubo-450",
            [
                "#version 450 core",
                "layout(location = 0) out vec3 outWorldPos;",
                "layout(location = 1) flat out vec3 outWorldNormal;",
                "outWorldNormal = normalize(_harness_nw);",  # normalized per vertex, as the student does
            ],
        ),
        ("variants/webgl-lessons-legacy-keywords", ["#version 330\n", "out vec4 vPosition;", "vec4(_harness_xv, 1.0)"]),
        ("variants/no-version-directive", ["#version 330 core", "out vec3 p_eye;", "p_eye = _harness_xv;"]),
        ("compound/ok-vec4-outputs", ["out vec4 worldNormal;", "worldNormal = vec4(_harness_nw, 0.0);"]),
        # `#define VARYING out`: read through glslang's preprocessor, not dropped with the # lines
        ("compound/fe-define-varying-gamma", ["out vec3 vNormal;", "vNormal = _harness_nw;", "vPosition ="]),
        ("compound/ok-directions-normalized-per-vertex", ["vToLight = _harness_eye - _harness_xw;"]),
        # the shader's own c_d / π (0.9, 0.55, 0.25) / π, as the vertex stage measured it (to 6 decimals)
        ("mutants/per-vertex", ["vColor = vec3(0.28647", ", 0.17507", ") * max(0.0, dot(normalize(_harness_nw)"]),
    ],
)
def test_declarations_kept_as_the_student_wrote_them(identified, folder, expected):
    vertex, fragment, _, feeds = identified(SHADERS / folder)
    text, *_ = feeder_source(vertex, fragment, feeds)
    for piece in expected:
        assert piece in text, text


def test_qualifiers_and_macro_locations(renderer, suite):
    vs = """#version 410 core
#define LOC_N 3
layout(location = 0) in vec3 position;
layout(location = 1) in vec3 normal;
uniform mat4 model, view, projection;
layout(location = 2) noperspective out vec3 p;
layout(location = LOC_N) flat out vec3 n;
void main() {
    vec4 w = model * vec4(position, 1.0);
    p = w.xyz;
    n = transpose(inverse(mat3(model))) * normal;
    gl_Position = projection * view * w;
}
"""
    fs = """#version 410 core
layout(location = 2) noperspective in vec3 p;
layout(location = 3) flat in vec3 n;
out vec4 c;
void main() { c = vec4(normalize(n) * 0.5 + p * 0.0, 1.0); }
"""
    feeds = [
        FeedOutput("p", "vec3", "position.world", "noperspective"),
        FeedOutput("n", "vec3", "normal.world", "flat"),
    ]
    text, *_ = feeder_source(ShaderSource(vs, "q.vert"), ShaderSource(fs, "q.frag"), feeds)
    assert "layout(location = 2) noperspective out vec3 p;" in text
    assert "layout(location = 3) flat out vec3 n;" in text
    feeder, why = build_feeder(
        renderer, ShaderSource(vs, "q.vert"), ShaderSource(fs, "q.frag"), feeds, assign_roles([])
    )
    assert feeder is not None, why
    feeder.release()


# ------------------------------------------------------------------ every pair gets one
@pytest.mark.parametrize(
    "folder",
    ["reference"]
    + [f"variants/{v}" for v in VARIANTS]
    + [
        "mutants/ambient",
        "mutants/specular",
        "mutants/gamma",
        "mutants/brightness-scale",
        "mutants/light-directional",
        "mutants/light-position",
        "mutants/light-unnormalized",
        "mutants/unlit",
        "mutants/per-vertex",
        *sorted(REPLACED),
    ],
)
def test_every_pair_gets_a_feeder_writing_right_values(renderer, identified, folder):
    feeder = _feeder(renderer, identified, SHADERS / folder)
    try:
        for w in feeder.written:
            assert w.meaning in CORRECT, w
            assert (w.replaced is not None) == (w.name in REPLACED.get(folder, {})), w
        for name, (was, now) in REPLACED.get(folder, {}).items():
            w = next(w for w in feeder.written if w.name == name)
            assert (w.replaced, w.meaning) == (was, now)
        if folder == "variants/derivative-normals":  # positions only: the normal is rebuilt from dFdx
            assert [w.meaning for w in feeder.written] == ["position.view"]
    finally:
        feeder.release()


# ------------------------------------------------------------------ exact values
def _eq7(points: np.ndarray, normals: np.ndarray, eye: np.ndarray, scale=HARNESS_SCALE) -> np.ndarray:
    l = eye - points
    l /= np.linalg.norm(l, axis=1, keepdims=True)
    return np.asarray(scale) * np.maximum(np.sum(normals * l, axis=1), 0.0)[:, None]


@pytest.mark.parametrize("folder", ["reference", "variants/derivative-normals", "mutants/normals-untransformed"])
def test_renders_are_eq7_exactly(renderer, suite, identified, folder):
    """The reference's fragment shader (and derivative-normals', whose normals come from dFdx,
    and that of a mutant whose normal the feeder corrected) on the feeder's inputs: eq. (7) at
    every sampled pixel to float32 precision, in the solids and in the probe."""
    feeder = _feeder(renderer, identified, SHADERS / folder)
    probe = make_probe()
    # the mutant's E_L is its own constant 1: c_d / π
    scale = HARNESS_SCALE if folder != "mutants/normals-untransformed" else np.array([0.8, 0.6, 0.4]) / np.pi
    try:
        worst = 0.0
        for cid in ("cube-basic", "close-up-wide", "offaxis-camera", "nonuniform-scale-icosahedron"):
            case = suite.case(cid)
            s = surface(renderer, case)
            im = feeder.render(case)
            assert np.array_equal(im.coverage, s.coverage)  # the same rasterization as the G-buffer's
            got = im.colour[s.rows, s.cols]
            worst = max(worst, float(np.max(np.abs(got - _eq7(s.x, s.n, np.asarray(case.camera.eye), scale)))))
        im = feeder.render_probe(probe)
        expected = _eq7(probe.x, probe.n, probe.eye, scale)
        probe_worst = float(np.max(np.abs(im.colour - expected)))  # read at the probe's pixels
    finally:
        feeder.release()
    limit = 2e-5 if folder == "variants/derivative-normals" else 2e-6
    assert worst < limit and probe_worst < limit, (worst, probe_worst)


def test_probe_inputs_are_what_the_probe_says(renderer):
    """A fragment shader that shows its inputs: position and normal at each sampled pixel are
    the probe's, and a normal rebuilt from dFdx/dFdy is the cell's normal."""
    vs = SHADERS / "reference" / "task3.vert"
    fs = """#version 330 core
in vec3 worldPosition;
in vec3 worldNormal;
uniform int which;
out vec4 c;
void main() {
    vec3 d = normalize(cross(dFdx(worldPosition), dFdy(worldPosition)));
    c = vec4(which == 0 ? worldPosition : which == 1 ? normalize(worldNormal) : d, 1.0);
}
"""
    feeds = [FeedOutput("worldPosition", "vec3", "position.world"), FeedOutput("worldNormal", "vec3", "normal.world")]
    feeder, why = build_feeder(
        renderer, ShaderSource.from_file(vs), ShaderSource(fs, "show.frag"), feeds, assign_roles([])
    )
    assert feeder is not None, why
    probe = make_probe()
    try:
        got = []
        for k in range(3):
            im = renderer.render_arrays(
                feeder.program, feeder.binding, probe.case, probe.arrays, extra={f"{PREFIX}probe": 1, "which": k}
            )
            got.append(im.colour[probe.rows, probe.cols].astype(np.float64))
    finally:
        feeder.release()
    # llvmpipe interpolates in float32 from the triangle's plane equations: a few ulp of the corners
    assert np.max(np.abs(got[0] - probe.x) / np.maximum(1.0, np.abs(probe.x))) < 1e-5
    assert np.max(np.abs(got[1] - probe.n)) < 1e-6
    assert np.max(np.abs(got[2] - probe.n)) < 1e-3  # float32 derivatives over one pixel


def test_surface_knows_each_pixel(renderer, suite):
    case = suite.case("close-up-wide")
    s = surface(renderer, case)
    assert 0 < len(s.rows) <= 400 and s.coverage[s.rows, s.cols].all()
    assert np.allclose(np.linalg.norm(s.n, axis=1), 1.0)
    cos = np.sum(s.n * (np.asarray(case.camera.eye) - s.x), axis=1) / np.linalg.norm(case.camera.eye - s.x, axis=1)
    # the per-vertex cosine interpolated: the same on average, not per pixel, close up
    assert np.all(s.gouraud <= 1.0 + 1e-6) and np.max(np.abs(s.gouraud - cos)) > 0.01
    assert surface(renderer, case) is s  # once per renderer and case


# ------------------------------------------------------------------ where there is no feeder
NOISE_VS = """#version 330 core
in vec3 position;
in vec3 normal;
uniform mat4 model, view, projection;
out vec3 worldPosition;
out vec3 worldNormal;
out vec3 noise;
void main() {
    vec4 w = model * vec4(position, 1.0);
    worldPosition = w.xyz;
    worldNormal = transpose(inverse(mat3(model))) * normal;
    noise = sin(position * 37.0 + w.xyz);
    gl_Position = projection * view * w;
}
"""


@pytest.mark.parametrize("reads_noise", [True, False])
def test_an_unidentified_output_the_fragment_shader_reads_means_no_feeder(renderer, suite, reads_noise):
    fs = (SHADERS / "reference" / "task3.frag").read_text()
    if reads_noise:
        fs = fs.replace("in vec3 worldNormal;", "in vec3 worldNormal;\nin vec3 noise;").replace(
            "fragColor = vec4(L_o, 1.0);", "fragColor = vec4(L_o + 0.001 * noise, 1.0);"
        )
    vertex, fragment = ShaderSource(NOISE_VS, "n.vert"), ShaderSource(fs, "n.frag")
    prog = build_program(renderer.ctx, vertex, fragment)
    try:
        binding = assign_roles(inputs_of(prog))
        cap = capture(renderer, vertex, binding, suite.cases[:8])
        feeds = feed_outputs(cap, identify(cap))
    finally:
        prog.release()
    assert [f.meaning for f in feeds if f.name == "noise"] == [None]
    feeder, why = build_feeder(renderer, vertex, fragment, feeds, binding)
    if reads_noise:
        assert feeder is None and why.startswith("noise was not identified (closest: ") and "reads it" in why
    else:
        assert feeder is not None, why
        assert "noise: not read by the fragment shader; left unwritten" in feeder.notes
        feeder.release()


def test_render_arrays_leaves_render_as_it_was(renderer, suite, identified):
    """Renderer.render_arrays is an addition: a render before and after it is bit-identical."""
    vertex, fragment = pair(SHADERS / "reference")
    prog = build_program(renderer.ctx, vertex, fragment)
    feeder = _feeder(renderer, identified, SHADERS / "reference")
    try:
        binding = assign_roles(inputs_of(prog))
        case = suite.case("seed-example")
        before = renderer.render(prog, binding, case)
        feeder.render_probe(make_probe())
        after = renderer.render(prog, binding, case)
    finally:
        feeder.release()
        prog.release()
    assert np.array_equal(before.colour, after.colour) and np.array_equal(before.depth, after.depth)


def test_reads_at_pixels_are_the_render_at_those_pixels(renderer, suite, identified):
    """Renderer.render_at and the probe read at their pixels give exactly what the whole image
    holds there: colour (NaN and infinities mapped alike), coverage (discards included)."""
    vs = (SHADERS / "reference" / "task3.vert").read_text()
    fs = """#version 330 core
in vec3 worldPosition;
in vec3 worldNormal;
out vec4 c;
void main() {
    if (worldPosition.x > 0.3) discard;
    float z = worldPosition.y - worldPosition.y;  // 0, but not known to the compiler
    c = vec4(worldPosition.z > 0.2 ? z / z : worldNormal.x / z, worldNormal.y, 1.0 / z, 1.0);
}
"""
    prog = renderer.ctx.program(vertex_shader=vs, fragment_shader=fs)
    feeder = _feeder(renderer, identified, SHADERS / "reference")
    try:
        binding = assign_roles(inputs_of(prog))
        case = suite.case("cube-basic")
        rows, cols = np.divmod(np.arange(0, case.width * case.height, 7), case.width)
        whole = renderer.render(prog, binding, case)
        got = renderer.render_at(prog, binding, case, rows, cols)
        probe = make_probe()
        probe_switch = {f"{PREFIX}probe": 1}
        full = renderer.render_arrays(feeder.program, feeder.binding, probe.case, probe.arrays, extra=probe_switch)
        at = feeder.render_probe(probe)
    finally:
        feeder.release()
        prog.release()
    assert not np.isnan(whole.colour).any() and (whole.colour == 1e3).any()  # the mapping was exercised
    assert 0 < whole.coverage[rows, cols].sum() < len(rows)  # and so were discards
    assert np.array_equal(got.colour, whole.colour[rows, cols])
    assert np.array_equal(got.covered, whole.coverage[rows, cols])
    assert np.array_equal(at.colour, full.colour[probe.rows, probe.cols])
    assert np.array_equal(at.covered, full.coverage[probe.rows, probe.cols])


def test_glsl_120_gets_attribute_and_varying(renderer, suite):
    vs = """#version 120
attribute vec3 position;
attribute vec3 normal;
uniform mat4 model, view, projection;
varying vec3 worldPosition;
varying vec3 worldNormal;
void main() {
    vec4 w = model * vec4(position, 1.0);
    worldPosition = w.xyz;
    worldNormal = mat3(model) * normal;
    gl_Position = projection * view * w;
}
"""
    fs = """#version 120
varying vec3 worldPosition;
varying vec3 worldNormal;
uniform vec3 lightPosition;
void main() {
    vec3 l = normalize(lightPosition - worldPosition);
    gl_FragColor = vec4(vec3(max(dot(normalize(worldNormal), l), 0.0)), 1.0);
}
"""
    feeds = [FeedOutput("worldPosition", "vec3", "position.world"), FeedOutput("worldNormal", "vec3", "normal.world.M")]
    vertex, fragment = ShaderSource(vs, "old.vert"), ShaderSource(fs, "old.frag")
    text, written, *_ = feeder_source(vertex, fragment, feeds)
    assert text.startswith("#version 120\n") and f"attribute vec3 {PREFIX}position;" in text
    assert "varying vec3 worldNormal;" in text and written[1].replaced == "normal.world.M"
    prog = build_program(renderer.ctx, vertex, fragment)
    try:
        binding = assign_roles(inputs_of(prog))
    finally:
        prog.release()
    feeder, why = build_feeder(renderer, vertex, fragment, feeds, binding)
    assert feeder is not None, why
    try:
        case = suite.case("nonuniform-scale-cube")
        s = surface(renderer, case)
        got = feeder.render(case).colour[s.rows, s.cols]
    finally:
        feeder.release()
    assert np.max(np.abs(got - _eq7(s.x, s.n, np.asarray(case.camera.eye), np.ones(3)))) < 2e-6


def test_g_buffers_are_kept_on_disk_and_a_damaged_file_is_made_again(renderer, suite, tmp_path, monkeypatch):
    """The harness's G-buffer of a case is the same for every student: a later process reads it
    from the cache folder instead of rendering it; a damaged file is rendered again."""
    import dataclasses
    import weakref

    from harness.program import feeder

    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path))
    case = suite.case("seed-example")
    monkeypatch.setattr(feeder, "_SURFACES", weakref.WeakKeyDictionary())
    made = feeder.surface(renderer, case)
    (stored,) = (tmp_path / "surfaces").glob("*.npz")
    monkeypatch.setattr(feeder, "_SURFACES", weakref.WeakKeyDictionary())  # a new process
    with monkeypatch.context() as m:
        m.setattr(feeder, "_surface_program", lambda r: pytest.fail("rendered although it was on disk"))
        read = feeder.surface(renderer, case)
    for f in dataclasses.fields(feeder.Surface):
        np.testing.assert_array_equal(getattr(made, f.name), getattr(read, f.name))
    stored.write_bytes(b"not an npz")
    monkeypatch.setattr(feeder, "_SURFACES", weakref.WeakKeyDictionary())
    again = feeder.surface(renderer, case)
    np.testing.assert_array_equal(again.n, made.n)
    assert np.load(stored)["rows"].shape == made.rows.shape  # written whole again


# ------------------------------------------------------------------ issue 24: names like the harness's own
def test_the_harness_prefix_is_one_no_student_source_holds():
    from harness.program.feeder import own_prefix

    assert own_prefix("uniform mat4 model;", "out vec4 c;") == PREFIX
    assert own_prefix("uniform mat4 _harness_M;", "") == "_harness1_"
    assert own_prefix("float _harness1_g;", "vec3 _harness_xw;") == "_harness2_"
    taken = " ".join(f"_harness{n}_x" for n in range(1, 40)) + " _harness_y"
    assert own_prefix(taken) == "_harness40_"


def test_a_student_using_the_harness_prefix_gets_a_feeder_of_another(renderer, suite, checker, tmp_path):
    """The student's outputs, uniforms and a function named like the harness's own locals and
    inputs: the feeder writes its own with the next prefix, links, and feeds the probe switch
    to its own uniform, never to the student's."""
    import re as _re

    src = SHADERS / "mutants" / "light-position"
    names = {"p": "_harness_xw", "n": "_harness_nw", "pw": "_harness_xw4", "world": "_harness_M"}
    own = "uniform int _harness_probe;\nfloat _harness_eye() { return 1.0; }\nvoid main()\n{\n"
    for stage, use in (
        ("vert", "    gl_PointSize = _harness_eye();\n"),
        ("frag", "    if (_harness_probe == 1) discard;\n"),
    ):
        text = (src / f"task3.{stage}").read_text()
        for old, new in names.items():
            text = _re.sub(rf"\b{old}\b", new, text)
        text = text.replace("void main()\n{\n", own + use, 1)
        (tmp_path / f"task3.{stage}").write_text(text)
    vertex, fragment = pair(tmp_path)
    binding, cap = calibrated_capture(renderer, suite, checker, vertex, fragment)
    feeds = feed_outputs(cap, identify(cap))
    text, *_ = feeder_source(vertex, fragment, feeds)
    assert "uniform mat4 _harness1_M;" in text and "_harness_nw = _harness1_nw;" in text, text
    feeder, why = build_feeder(renderer, vertex, fragment, feeds, binding)
    assert feeder is not None, why
    try:
        assert feeder.prefix == "_harness1_"
        inputs = {i.name for i in feeder.binding.inputs}
        assert {"_harness1_position", "_harness1_M", "_harness_probe"} <= inputs, inputs
        assert feeder.binding.roles["_harness1_M"].role == "model"
        assert feeder.binding.roles["_harness_probe"].note != "1 while the probe is drawn"  # the student's own
        samples = feeder.render_probe(make_probe())
        assert samples.covered.mean() > 0.9  # the probe drawn by the harness's own switch
    finally:
        feeder.release()
