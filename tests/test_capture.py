"""Transform feedback capture of the student's vertex shader (harness/program/capture.py), on
real GL: the values are what the shader computes for the render's own inputs."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import SHADERS, pair

from harness.program.binding import assign_roles
from harness.program.capture import CaptureProgram, capture
from harness.program.compile import build_program
from harness.program.introspect import inputs_of
from harness.submission.source import ShaderSource

CASES = ["seed-example", "nonuniform-scale-cube", "offaxis-camera", "two-cubes-occlusion", "landscape-320x240"]
PLAIN_FS = "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n"


def _bound(renderer, vertex: ShaderSource, fragment: ShaderSource):
    prog = build_program(renderer.ctx, vertex, fragment)
    return prog, assign_roles(inputs_of(prog))


def _captured(renderer, suite, folder, cases=CASES):
    vertex, fragment = pair(folder)
    prog, binding = _bound(renderer, vertex, fragment)
    try:
        return capture(renderer, vertex, binding, [suite.case(c) for c in cases])
    finally:
        prog.release()


def _vs_only(renderer, suite, text: str, cases=CASES):
    """A synthetic vertex shader, bound through a fragment shader that reads none of its outputs
    (so every other input reaches the capture through a fresh role)."""
    vertex = ShaderSource(text, "synthetic.vert")
    prog, binding = _bound(renderer, vertex, ShaderSource(PLAIN_FS, "plain.frag"))
    try:
        return capture(renderer, vertex, binding, [suite.case(c) for c in cases])
    finally:
        prog.release()


def _expected(cc, inst):
    M, V, P = inst.model, cc.case.view, cc.case.projection
    ph = np.c_[inst.positions, np.ones(len(inst.positions))]
    return M, V, P, ph


def _close(a, b, rel=1e-5):
    scale = max(1.0, float(np.max(np.abs(b))))
    assert np.max(np.abs(a - b)) <= rel * scale, float(np.max(np.abs(a - b)))


def test_reference_outputs_are_the_float64_quantities(renderer, suite):
    cap = _captured(renderer, suite, SHADERS / "reference")
    assert cap.ok, cap.reason
    assert list(cap.outputs) == ["gl_Position", "worldNormal", "worldPosition"]
    assert {n: (o.gl_type, o.components, o.interpolation) for n, o in cap.outputs.items()} == {
        "gl_Position": ("vec4", 4, "smooth"),
        "worldNormal": ("vec3", 3, "smooth"),
        "worldPosition": ("vec3", 3, "smooth"),
    }
    assert list(cap.cases) == CASES
    for cc in cap.cases.values():
        assert len(cc.instances) == len(cc.case.instances)
        for inst, spec in zip(cc.instances, cc.case.instances):
            assert inst.solid == spec.solid and np.array_equal(inst.model, spec.model)
            M, V, P, ph = _expected(cc, inst)
            out = inst.outputs
            assert all(v.dtype == np.float64 and v.shape[0] == len(inst.positions) for v in out.values())
            _close(out["gl_Position"], ph @ (P @ V @ M).T)
            _close(out["worldPosition"], (ph @ M.T)[:, :3])
            _close(out["worldNormal"], inst.normals @ np.linalg.inv(M[:3, :3]))  # (M^-T n)^T = n^T M^-1


def test_fed_positions_and_normals_are_the_solids(renderer, suite):
    from harness.scene.solids import solid

    cap = _captured(renderer, suite, SHADERS / "reference", ["mixed-instances"])
    for inst in cap.cases["mixed-instances"].instances:
        s = solid(inst.solid)
        assert np.array_equal(inst.positions, s.positions.astype(np.float64))
        assert np.array_equal(inst.normals, s.normals.astype(np.float64))
    first, second = cap.cases["mixed-instances"].instances[:2]
    assert first.solid != second.solid  # each instance its own mesh and its own M


@pytest.mark.parametrize(
    "folder",
    [
        "variants/std140-row-major-structs",
        "variants/instance-blocks-mat4x3",
        "variants/ubo-instance-camera-inverse-view",
    ],
)
def test_uniform_blocks_are_fed_as_the_render_feeds_them(renderer, suite, folder):
    """Row-major std140 members, mat4x3, block instances: gl_Position is P V M p only if every
    member was written where the render writes it."""
    cap = _captured(renderer, suite, SHADERS / folder)
    assert cap.ok, cap.reason
    for cc in cap.cases.values():
        for inst in cc.instances:
            M, V, P, ph = _expected(cc, inst)
            _close(inst.outputs["gl_Position"], ph @ (P @ V @ M).T)


def test_interface_block_members_by_block_name(renderer, suite):
    cap = _captured(renderer, suite, SHADERS / "variants" / "model-to-world-naming")
    assert cap.ok, cap.reason
    assert set(cap.outputs) == {"gl_Position", "VS_OUT.normal", "VS_OUT.vertex"}
    cc = cap.cases["seed-example"]
    inst = cc.instances[0]
    M, _, _, ph = _expected(cc, inst)
    _close(inst.outputs["VS_OUT.vertex"], (ph @ M.T)[:, :3])


def test_vec4_normal_attribute_is_fed_w_zero(renderer, suite):
    text = """#version 330 core
in vec3 position; in vec4 normal;
uniform mat4 model, view, projection;
out vec4 rawNormal;
void main() { rawNormal = normal; gl_Position = projection * view * model * vec4(position, 1.0); }
"""
    cap = _vs_only(renderer, suite, text, ["seed-example"])
    assert cap.ok, cap.reason
    inst = cap.cases["seed-example"].instances[0]
    _close(inst.outputs["rawNormal"], np.c_[inst.normals, np.zeros(len(inst.normals))])


def test_types_flat_matrices_and_arrays(renderer, suite):
    text = """#version 330 core
in vec3 position;
uniform mat4 model, view, projection;
flat out int faceId;
out float height;
out vec2 xy;
out mat3 linear;
noperspective out vec3 screen;
out float weights[2];
struct Pair { vec3 a; float b; };
out Pair pair;
out Extra { flat vec4 q; } extra;
void main() {
    faceId = 7;
    height = position.y;
    xy = position.xy;
    linear = mat3(model);
    screen = position;
    weights[0] = 1.0; weights[1] = 2.0;
    pair.a = position; pair.b = 3.0;
    extra.q = vec4(1.0, 2.0, 3.0, 4.0);
    gl_Position = projection * view * model * vec4(position, 1.0);
}
"""
    cap = _vs_only(renderer, suite, text, ["seed-example", "trs-composition"])
    assert cap.ok, cap.reason
    o = cap.outputs
    assert list(o)[0] == "gl_Position"
    assert (o["faceId"].gl_type, o["faceId"].flat) == ("int", True)
    assert (o["height"].gl_type, o["height"].components) == ("float", 1)
    assert (o["xy"].gl_type, o["xy"].components) == ("vec2", 2)
    assert (o["linear"].gl_type, o["linear"].components) == ("mat3", 9)
    assert o["screen"].interpolation == "noperspective"
    assert o["Extra.q"].flat and not o["pair.a"].flat
    assert "weights" not in o and any(n.startswith("weights: an array output") for n in cap.notes)
    for cc in cap.cases.values():
        inst = cc.instances[0]
        out = inst.outputs
        assert np.all(out["faceId"] == 7.0)
        _close(out["height"][:, 0], inst.positions[:, 1])
        _close(out["xy"], inst.positions[:, :2])
        _close(out["linear"], np.tile(inst.model[:3, :3].T.ravel(), (len(inst.positions), 1)))  # column by column
        _close(out["pair.a"], inst.positions)
        assert np.all(out["pair.b"] == 3.0) and np.all(out["Extra.q"] == [1, 2, 3, 4])


def test_inputs_only_the_vertex_stage_reads_get_a_role_and_a_note(renderer, suite):
    text = """#version 330 core
in vec3 position; in vec3 normal;
uniform mat4 model, view, projection;
uniform vec3 lightColor;
out vec3 tinted;
void main() { tinted = lightColor * normal; gl_Position = projection * view * model * vec4(position, 1.0); }
"""
    cap = _vs_only(renderer, suite, text, ["seed-example"])
    assert cap.ok, cap.reason
    assert any(n.startswith("lightColor: read only for outputs") for n in cap.notes)
    inst = cap.cases["seed-example"].instances[0]
    from harness.program.binding import IRRADIANCE

    _close(inst.outputs["tinted"], inst.normals * IRRADIANCE)


def test_more_outputs_than_one_transform_feedback_takes(renderer, suite):
    """64 interleaved components on llvmpipe: 20 vec4 outputs are captured by two programs."""
    decl = "\n".join(f"out vec4 o{i};" for i in range(20))
    body = "\n".join(f"    o{i} = vec4(position, {i}.0);" for i in range(20))
    text = f"""#version 330 core
in vec3 position;
uniform mat4 model, view, projection;
{decl}
void main() {{
{body}
    gl_Position = projection * view * model * vec4(position, 1.0);
}}
"""
    cap = _vs_only(renderer, suite, text, ["seed-example"])
    assert cap.ok, cap.reason
    assert len(cap.outputs) == 21
    inst = cap.cases["seed-example"].instances[0]
    for i in range(20):
        _close(inst.outputs[f"o{i}"], np.c_[inst.positions, np.full(len(inst.positions), float(i))])


@pytest.mark.parametrize(
    "text, reason",
    [
        ("#version 330 core\nin vec3 position;\nout vec3 p;\nvoid main() { p = position; }\n", "gl_Position"),
        ("#version 330 core\nin vec3 position;\nvoid main() { gl_Position = vec4(position, 1.0) }\n", "compile"),
    ],
)
def test_failure_is_a_reason_not_an_exception(renderer, suite, text, reason):
    binding = assign_roles([])
    cap = capture(renderer, ShaderSource(text, "broken.vert"), binding, [suite.case("cube-basic")])
    assert not cap.ok and cap.cases is None
    assert reason in cap.reason
    assert renderer.ctx.error == "GL_NO_ERROR"


def test_captures_and_renders_follow_each_other(renderer, suite):
    """The trap of ANCHORS.md and its cousin: a capture needs a bound framebuffer, and one it
    released while bound made the next framebuffer's creation fail. Renders and captures in
    any order keep working and keep the context free of errors."""
    vertex, fragment = pair(SHADERS / "reference")
    prog, binding = _bound(renderer, vertex, fragment)
    case = suite.case("seed-example")
    try:
        before = renderer.render(prog, binding, case).colour
        caps = [capture(renderer, vertex, binding, [case]) for _ in range(3)]
        assert all(c.ok for c in caps), [c.reason for c in caps]
        after = renderer.render(prog, binding, case).colour
        assert np.array_equal(before, after)
        assert renderer.ctx.error == "GL_NO_ERROR"
        a, b = (c.cases[case.id].instances[0].outputs["gl_Position"] for c in caps[:2])
        assert np.array_equal(a, b)
    finally:
        prog.release()


def test_capture_program_is_reused_across_cases(renderer, suite):
    vertex, fragment = pair(SHADERS / "reference")
    prog, binding = _bound(renderer, vertex, fragment)
    program = CaptureProgram(renderer, vertex, binding)
    try:
        one = program.capture(suite.case("pulse@0"))
        two = program.capture(suite.case("pulse@2"))  # the same solid scaled 0.6 and 1.4
        p0 = one.instances[0].outputs["worldPosition"]
        p2 = two.instances[0].outputs["worldPosition"]
        _close(p2, p0 * (1.4 / 0.6), rel=1e-5)
    finally:
        program.release()
        prog.release()


def test_a_second_context_in_the_process_does_not_take_this_ones_calls(renderer, suite, checker):
    """A command run in-process (``harness render``) makes a Renderer of its own, whose context
    becomes current: the session's renderer must make its own current again, or its captures
    and renders go to a context that knows none of its names (GL_INVALID_OPERATION)."""
    from harness.program.render import Renderer

    assert _captured(renderer, suite, SHADERS / "reference").ok  # the session's buffers made in its context
    assert checker.check(*pair(SHADERS / "reference")).passed
    other = Renderer()
    try:
        prog, binding = _bound(other, *pair(SHADERS / "reference"))
        assert other.render(prog, binding, suite.case("cube-basic")).coverage.any()  # the other one is current now
        cap = _captured(renderer, suite, SHADERS / "reference")
        assert cap.ok, cap.reason
        result = checker.check(*pair(SHADERS / "reference"))
        assert result.passed and result.score == 20
    finally:
        other.ctx.release()


# ------------------------------------------------------------------ issue 24: xfb qualifiers, clip distances
@pytest.mark.parametrize(
    ("text", "expected"),
    [
        ("layout(xfb_buffer = 0, xfb_offset = 0) out vec3 n;", "out vec3 n;"),
        ("layout(location = 1, xfb_offset = 12) out vec3 n;", "layout(location = 1) out vec3 n;"),
        ("layout(xfb_buffer = 1, xfb_stride = 32) out;\nout vec3 a;", "out vec3 a;"),
        ("layout(\n xfb_buffer = 0,\n XFB_OFFSET = 0\n) out vec3 n;", "out vec3 n;"),
        ("#define X layout(xfb_offset = 0)\nX out vec3 n;", "X out vec3 n;"),
        ("layout(std140) uniform B { mat4 m; };", "layout(std140) uniform B { mat4 m; };"),
        ("layout(xfb_offset=0, location=2) out vec3 n; // \u00e9\nout vec3 m;", "layout(location=2) out vec3 n;"),
    ],
)
def test_xfb_qualifiers_are_stripped_line_for_line(text, expected):
    from harness.program.capture import without_xfb

    out = without_xfb(text)
    assert "xfb" not in out.lower() and expected in out
    assert out.count("\n") == text.count("\n")  # the student's line numbers are kept


def test_xfb_in_a_comment_is_not_rewritten():
    from harness.program.capture import without_xfb

    text = "// layout(xfb_offset = 0) out vec3 n;\n/* layout(xfb_buffer = 1) */ out vec3 n;"
    assert without_xfb(text) == text  # the parse reads no layout in a comment


def test_a_shader_with_its_own_xfb_layout_is_captured_as_without(renderer, suite):
    vertex, fragment = pair(SHADERS / "reference")
    plain = _captured(renderer, suite, SHADERS / "reference", CASES[:2])
    text = vertex.text.replace("#version 330 core", "#version 440 core").replace(
        "out vec3 worldNormal;", "layout(xfb_buffer = 1, xfb_offset = 0) out vec3 worldNormal;"
    )
    xfb = ShaderSource(text, "xfb.vert")
    prog, binding = _bound(renderer, xfb, fragment)
    try:
        cap = capture(renderer, xfb, binding, [suite.case(c) for c in CASES[:2]])
    finally:
        prog.release()
    assert cap.ok, cap.reason
    for cid in CASES[:2]:
        for a, b in zip(cap.cases[cid].instances, plain.cases[cid].instances):
            for name in ("gl_Position", "worldNormal", "worldPosition"):
                assert np.isfinite(a.outputs[name]).all()  # before: NaN at 926 vertices (the student's layout)
                np.testing.assert_array_equal(a.outputs[name], b.outputs[name])


CLIP_VS = """#version 450 core
in vec3 position;
uniform mat4 model, view, projection;
out float gl_ClipDistance[3];
void main() {
    vec4 w = model * vec4(position, 1.0);
    gl_Position = projection * view * w;
    gl_ClipDistance[0] = 1.0;
    gl_ClipDistance[1] = w.y;
    gl_ClipDistance[2] = -1.0;
}
"""


def test_clip_and_cull_distances_are_captured_apart_from_the_outputs(renderer, suite):
    cap = _vs_only(renderer, suite, CLIP_VS, CASES[:1])
    assert cap.ok, cap.reason
    assert list(cap.outputs) == ["gl_Position"]  # not an output the vertex stage identifies
    inst = cap.cases[CASES[0]].instances[0]
    clip = inst.distances["gl_ClipDistance"]
    assert clip.shape == (len(inst.positions), 3)
    world = (np.c_[inst.positions, np.ones(len(inst.positions))] @ inst.model.T)[:, 1]
    np.testing.assert_allclose(clip[:, 1], world, rtol=1e-6, atol=1e-6)
    assert (clip[:, 0] == 1.0).all() and (clip[:, 2] == -1.0).all()
    # Mesa's transform feedback cannot capture gl_CullDistance ("undeclared"; it packs it behind
    # the clip distances): a shader that writes one is captured without it, never refused
    cull = CLIP_VS.replace("= -1.0;", "= -1.0;\n    gl_CullDistance[0] = 0.5;")
    cap = _vs_only(renderer, suite, cull, CASES[:1])
    assert cap.ok, cap.reason
    assert set(cap.cases[CASES[0]].instances[0].distances) <= {"gl_ClipDistance", "gl_CullDistance"}


@pytest.mark.parametrize(
    ("value", "drawn"), [("-1.0", False), ("0.0", True), ("1.0", True), ("sqrt(-1.0 - abs(p.x))", False)]
)
def test_llvmpipe_clips_by_a_written_clip_distance_though_none_is_enabled(renderer, value, drawn):
    """What stages.clipped_words relies on: GL_CLIP_DISTANCE0 is disabled (the framework's state,
    and the render's), yet llvmpipe clips by the value written; NaN clips too, 0 keeps."""
    import ctypes

    from harness.program import glcalls

    renderer.make_current()
    ctx = renderer.ctx
    is_enabled = glcalls.function("glIsEnabled", ctypes.c_ubyte, ctypes.c_uint)
    vs = f"#version 330 core\nin vec2 p;\nvoid main() {{ gl_Position = vec4(p, 0, 1); gl_ClipDistance[0] = {value}; }}"
    prog = ctx.program(vertex_shader=vs, fragment_shader=PLAIN_FS)
    vbo = ctx.buffer(np.array([-1, -1, 3, -1, -1, 3], "f4").tobytes())
    vao = ctx.vertex_array(prog, [(vbo, "2f", "p")])
    fbo = ctx.simple_framebuffer((8, 8))
    try:
        fbo.use()
        fbo.clear(0.0, 0.0, 0.0, 0.0)
        vao.render()
        lit = int(np.count_nonzero(np.frombuffer(fbo.read(components=4), np.uint8)[::4]))
        assert is_enabled(0x3000) == 0  # GL_CLIP_DISTANCE0: the harness enables no clip plane
        if renderer.renderer.startswith("llvmpipe"):
            assert lit == (64 if drawn else 0), lit
    finally:
        for o in (vao, vbo, prog, fbo):
            o.release()


_BIG_OUTPUT_VS = """#version 330 core
in vec3 position;
uniform mat4 model, view, projection;
{decl}
void main() {{
    {write}
    gl_Position = projection * view * model * vec4(position, 1.0);
}}
"""


@pytest.mark.parametrize(
    "decl, write, reason",
    [
        # Mesa 22.3.6's separable link crashed (SIGSEGV) on each of these, in this process
        ("out float e[1000];", "e[gl_VertexID % 1000] = 1.0;", "take 1000 components"),
        ("out float e[257];", "e[gl_VertexID % 257] = 1.0;", "take 257 components"),
        ("out vec2 e[129];", "e[gl_VertexID % 129] = vec2(1.0);", "take 258 components"),
        ("out float a[200];\nout float b[57];", "a[gl_VertexID % 200] = 1.0; b[gl_VertexID % 57] = 1.0;", "257"),
        ("out B { float e[300]; } vb;", "vb.e[gl_VertexID % 300] = 1.0;", "take 300 components"),
        ("out B { float e[150]; } vb[2];", "vb[1].e[gl_VertexID % 150] = 1.0;", "take 300 components"),
        # a size from constants is evaluated by the front end; one it cannot evaluate is not linked either
        ("const int K = 2;\nout float e[K * 200];", "e[gl_VertexID % 400] = 1.0;", "take 400 components"),
        ("out float e[int(400.0)];", "e[gl_VertexID % 400] = 1.0;", "cannot tell the size"),
    ],
)
def test_outputs_past_the_limit_are_a_reason_not_a_crash(renderer, suite, decl, write, reason):
    text = _BIG_OUTPUT_VS.format(decl=decl, write=write)
    cap = capture(renderer, ShaderSource(text, "big.vert"), assign_roles([]), [suite.case("cube-basic")])
    assert not cap.ok and reason in cap.reason, cap.reason
    assert renderer.ctx.error == "GL_NO_ERROR"


def test_an_output_array_within_the_limit_is_noted_and_the_rest_captured(renderer, suite):
    text = _BIG_OUTPUT_VS.format(
        decl="out float e[100];\nout vec3 n;", write="e[gl_VertexID % 100] = 1.0; n = position;"
    )
    cap = capture(renderer, ShaderSource(text, "array.vert"), assign_roles([]), [suite.case("cube-basic")])
    assert cap.ok, cap.reason
    assert set(cap.outputs) == {"gl_Position", "n"}
    assert any("e: an array output (100 elements)" in n for n in cap.notes), cap.notes


@pytest.mark.parametrize(
    "text, expected",
    [
        ("out float extra[1000];\nout vec3 p;", [("extra", 1000, 1000), ("p", 1, 3)]),
        ("#define N 8\nflat out int a, b[N];", [("a", 1, 1), ("b", 8, 8)]),
        ("layout(location = 1) out mat4 m[64];", [("m", 64, 1024)]),
        ("out VS { vec3 n; float w[3]; } vs[2];", [("VS.n", 2, 6), ("VS.w", 6, 6)]),
        ("out gl_PerVertex { vec4 gl_Position; };\nout float gl_ClipDistance[2];", []),
        ("// out float c[999];\n/* out vec4 d[9]; */ out vec4 x = vec4(1.0);", [("x", 1, 4)]),
        ("out float e[SIZE];", [("e", None, None)]),
        ("const int K = 2;\nconst int M = (K + 1) * 4;\nout vec2 e[M][K];", [("e", 24, 48)]),
        ("#if 0\nout vec4 hidden[99];\n#endif\n#define VARYING out\nVARYING vec3 q[2];", [("q", 2, 6)]),
        ("varying float v[3];", [("v", 3, 3)]),
    ],
)
def test_declared_outputs_counts_arrays_at_full_size(text, expected):
    from harness.program.source_checks import declared_outputs
    from harness.submission.glsl import parse

    g = parse(ShaderSource(text, "outputs.vert"), "vertex")
    assert [(d.name, d.size, d.components) for d in declared_outputs(g)] == expected
