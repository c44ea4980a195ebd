"""The vertex stage identified from its captured outputs (harness/judge/vertex_stage.py): every
variant's outputs named and right, every planted vertex-stage mistake named as itself.

Run with ``-s`` to see the table of what each pair's outputs were identified as, and the cost.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import pytest
from helpers import SHADERS, calibrated_capture, pair

from harness.judge.vertex_stage import CATALOGUE, PRODUCTS, catalogue, identify
from harness.program.binding import assign_roles
from harness.program.capture import capture
from harness.program.compile import build_program
from harness.program.introspect import inputs_of
from harness.submission.source import ShaderSource

VARIANTS = sorted(p.name for p in (SHADERS / "variants").iterdir() if p.is_dir())
PLAIN_FS = "#version 330 core\nout vec4 c;\nvoid main() { c = vec4(1.0); }\n"
# mutant -> (gl_Position's mistakes, {output: catalogue key}) for the outputs that show the mistake
MUTANTS = {
    "matrix-order": (("matrix-order",), {"FragPos": "position.world", "Normal": "normal.world"}),
    "matrix-transposed": (("matrix-transposed",), {"fragPos": "position.world", "fragNormal": "normal.world"}),
    "projection-ignored": (("projection-ignored",), {"fPos": "position.view", "fNormal": "normal.view"}),
    "view-ignored": (("view-ignored",), {"v_worldPos": "position.world", "v_worldNormal": "normal.world"}),
    "model-ignored": (("model-ignored",), {"world_position": "position.object", "world_normal": "normal.object"}),
    "normals-untransformed": ((), {"Position_worldspace": "position.world", "Normal_worldspace": "normal.object"}),
    "normal-matrix": ((), {"worldPosition": "position.world", "worldNormal": "normal.world.M"}),
    "normal-w": ((), {"v_position": "position.world", "v_normal": "normal.world.w1"}),
    "per-vertex": ((), {"vColor": "colour.lambert"}),
    "mixed-spaces": ((), {"posView": "position.view", "normalWorld": "normal.world"}),
}
# the diagnosis codes each mutant's wrong outputs carry (gl_Position's are in MUTANTS); each
# output's own: model-ignored's normal is untransformed too, and the rubric decides what to charge
OUTPUT_MISTAKES = {
    "model-ignored": {"world_position": ("model-ignored",), "world_normal": ("normals-untransformed",)},
    "normals-untransformed": {"Normal_worldspace": ("normals-untransformed",)},
    "normal-matrix": {"worldNormal": ("normal-matrix",)},
    "normal-w": {"v_normal": ("normal-w",)},
    "per-vertex": {"vColor": ("per-vertex",)},
}


@pytest.fixture(scope="module")
def stage_of(renderer, suite, checker):
    """folder -> (Capture, VertexStage) over every case of the suite, with the binding
    calibrated as the checker calibrates it (a normal matrix's space, an unnamed matrix)."""
    done = {}

    def run(folder: Path, case_ids: tuple[str, ...] | None = None):
        key = (folder, case_ids)
        if key not in done:
            cases = None if case_ids is None else [suite.case(c) for c in case_ids]
            _, cap = calibrated_capture(renderer, suite, checker, *pair(folder), cases)
            done[key] = (cap, identify(cap))
        return done[key]

    return run


def _synthetic(renderer, suite, text: str, case_ids=None):
    vertex = ShaderSource(text, "synthetic.vert")
    prog = build_program(renderer.ctx, vertex, ShaderSource(PLAIN_FS, "plain.frag"))
    try:
        binding = assign_roles(inputs_of(prog))
        cases = suite.cases if case_ids is None else [suite.case(c) for c in case_ids]
        return identify(capture(renderer, vertex, binding, cases))
    finally:
        prog.release()


def _by_name(stage):
    return {v.name: v for v in stage.outputs}


# ------------------------------------------------------------------ real pairs
def test_reference(stage_of):
    cap, stage = stage_of(SHADERS / "reference")
    assert cap.ok, cap.reason
    assert stage.transform_correct is True
    assert [v.line() for v in stage.verdicts] == [
        "gl_Position: clip-space position P·V·M·p ✓",
        "worldNormal: normal in world space, inverse transpose of M ✓",
        "worldPosition: world-space position ✓",
    ]
    assert stage.notes == []
    assert len(stage.cases) == len(cap.cases)


@pytest.mark.parametrize("name", VARIANTS)
def test_variants_every_output_identified_and_right(stage_of, name):
    cap, stage = stage_of(SHADERS / "variants" / name)
    assert cap.ok, cap.reason
    assert stage.position.correct is True, stage.position.line()
    for v in stage.outputs:
        assert v.identified and v.correct is True, v.line()
    normals = stage.normals
    if name == "derivative-normals":  # rebuilt from dFdx/dFdy in the fragment shader: nothing to judge here
        assert normals == []
    else:
        assert len(normals) == 1 and normals[0].quantity in ("normal.world", "normal.view"), stage.lines()
        positions = [v for v in stage.outputs if v.quantity and v.quantity.startswith("position.")]
        assert {v.space for v in positions} == {normals[0].space}, stage.lines()  # one space throughout
    assert not [n for n in stage.notes if "different spaces" in n]


@pytest.mark.parametrize("name", sorted(MUTANTS))
def test_mutants_identified_as_their_mistake(stage_of, name):
    position_mistakes, outputs = MUTANTS[name]
    cap, stage = stage_of(SHADERS / "mutants" / name)
    assert cap.ok, cap.reason
    assert stage.position.identified, stage.position.line()
    assert stage.position.mistakes == position_mistakes, stage.position.line()
    assert stage.transform_correct is (not position_mistakes)
    found = _by_name(stage)
    assert set(found) == set(outputs), stage.lines()
    for out, key in outputs.items():
        assert found[out].quantity == key, found[out].line()
    wrong = {v.name: v.mistakes for v in stage.outputs if v.correct is not True}
    # where nothing is listed the outputs are right: only gl_Position (or nothing) is wrong
    assert wrong == OUTPUT_MISTAKES.get(name, {}), stage.lines()
    if name == "mixed-spaces":
        assert any("different spaces" in n and "normalWorld" in n and "posView" in n for n in stage.notes)


def test_matrix_order_keeps_its_normals(stage_of):
    """The issue's first example: only gl_Position is wrong, the normals are right."""
    _, stage = stage_of(SHADERS / "mutants" / "matrix-order")
    assert stage.position.line() == "gl_Position: M·V·P·p: matrices multiplied in the wrong order ✗"
    assert [v.line() for v in stage.normals] == ["Normal: normal in world space, inverse transpose of M ✓"]


def test_gouraud_colour_with_its_own_constants(stage_of):
    _, stage = stage_of(SHADERS / "mutants" / "per-vertex")
    colour = _by_name(stage)["vColor"]
    # c_d = (0.9, 0.55, 0.25), E_L = 1 in the shader, against the harness's c_d E_L
    from harness.program.binding import HARNESS_SCALE

    expected = np.array([0.9, 0.55, 0.25]) / np.pi / HARNESS_SCALE
    assert np.allclose(colour.scale, expected, rtol=1e-4)
    assert "its own constants" in colour.meaning


# ------------------------------------------------------------------ the cases decide
def test_a_wrong_normal_matrix_shows_only_under_non_uniform_scale(stage_of):
    folder = SHADERS / "mutants" / "normal-matrix"
    _, uniform = stage_of(folder, ("cube-basic", "seed-example", "uniform-scale-small", "offaxis-camera"))
    normal = _by_name(uniform)["worldNormal"]
    assert normal.quantity == "normal.world" and normal.correct is True  # the benefit of the doubt
    assert any("through M itself" in w for w in normal.also)  # ... and the report says so
    _, scaled = stage_of(folder, ("cube-basic", "nonuniform-scale-cube"))
    assert _by_name(scaled)["worldNormal"].quantity == "normal.world.M"


def test_normal_w_shows_only_with_a_translation(stage_of):
    folder = SHADERS / "mutants" / "normal-w"
    _, untranslated = stage_of(folder, ("cube-basic", "nonuniform-scale-cube", "rotate-z"))
    assert _by_name(untranslated)["v_normal"].quantity == "normal.world.M"  # w = 1 adds nothing
    _, translated = stage_of(folder, ("cube-basic", "translate-corner"))
    assert _by_name(translated)["v_normal"].quantity == "normal.world.w1"


def test_view_space_shows_only_with_a_rotated_camera(stage_of):
    folder = SHADERS / "variants" / "view-space-origin-light"
    _, on_axis = stage_of(folder, ("cube-basic", "nonuniform-scale-cube"))  # V is a translation only
    normal = _by_name(on_axis)["normalView"]
    assert normal.quantity == "normal.world" and "normal in view space, inverse transpose of V·M" in normal.also
    _, rotated = stage_of(folder, ("cube-basic", "offaxis-camera"))
    assert _by_name(rotated)["normalView"].quantity == "normal.view"


# ------------------------------------------------------------------ the rest of the catalogue
CATALOGUE_VS = """#version 330 core
in vec3 position;
in vec3 normal;
uniform mat4 model, view, projection;
uniform vec3 cameraPos;
out vec3 toLightW;
out vec3 toLightV;
out vec3 negN;
out vec3 nViewVM;
out vec4 clipCopy;
out vec3 ndc;
out float dist;
out float cosL;
out vec3 konst;
out vec3 noise;
out vec3 mixed;
void main() {
    vec4 w = model * vec4(position, 1.0);
    vec4 v = view * w;
    vec4 c = projection * v;
    vec3 nW = transpose(inverse(mat3(model))) * normal;
    toLightW = normalize(cameraPos - w.xyz);
    toLightV = -v.xyz * 3.0;
    negN = -nW;
    nViewVM = mat3(view * model) * normal;
    clipCopy = c;
    ndc = c.xyz / c.w;
    dist = length(cameraPos - w.xyz);
    cosL = max(0.0, dot(normalize(nW), toLightW));
    konst = vec3(0.25, 0.5, 0.75);
    noise = sin(position * 37.0 + w.xyz);
    mixed = cameraPos - v.xyz;
    gl_Position = c;
}
"""


def test_catalogue_quantities_on_a_synthetic_shader(renderer, suite):
    stage = _synthetic(renderer, suite, CATALOGUE_VS)
    found = _by_name(stage)
    expected = {
        "toLightW": "light.world",
        "toLightV": "light.view",
        "negN": "normal.world.negated",
        "nViewVM": "normal.view.VM",
        "clipCopy": "position.clip",
        "ndc": "position.ndc",
        "dist": "distance.light",
        "cosL": "cosine.lambert",
        "konst": "constant",
        "mixed": "light.mixed.world-minus-view",
    }
    for name, key in expected.items():
        assert found[name].quantity == key, found[name].line()
    assert found["toLightW"].normalized is True and found["toLightV"].normalized is False
    assert found["toLightW"].line().endswith("normalized per vertex ✓")
    assert found["konst"].scale == (0.25, 0.5, 0.75) and found["konst"].correct is None
    assert found["negN"].mistakes == ("normal-negated",)
    assert found["mixed"].mistakes == ("mixed-spaces",)
    assert np.allclose(found["cosL"].scale, [1.0])
    noise = found["noise"]
    assert not noise.identified and noise.quantity is None and noise.closest
    assert noise.line().startswith("noise: unidentified (closest: ")
    assert noise.cases_off  # which cases it is off in


@pytest.mark.parametrize(
    "expr, correct, words",
    [
        ("2.0 * projection * view * model * p", True, "times 2 (the same image)"),
        ("vec4(c.xyz / c.w, 1.0)", False, "scaled per vertex"),
        ("transpose(projection * view * model) * p", False, "Mᵀ·Vᵀ·Pᵀ·p: matrices transposed"),
        ("projection * model * view * p", False, "P·M·V·p: matrices multiplied in the wrong order"),
        ("view * model * p", False, "V·M·p: P missing"),
        ("model * p", False, "M·p: P missing, V missing"),
        ("vec4(c.x, c.y, -c.z, c.w)", False, "unidentified (closest: "),
    ],
)
def test_gl_position_products(renderer, suite, expr, correct, words):
    text = f"""#version 330 core
in vec3 position;
uniform mat4 model, view, projection;
void main() {{
    vec4 p = vec4(position, 1.0);
    vec4 c = projection * view * model * p;
    gl_Position = {expr};
}}
"""
    stage = _synthetic(renderer, suite, text)
    assert stage.position.correct is correct, stage.position.line()
    assert words in stage.position.line()
    if not stage.position.identified:
        assert "right in x, y, w only" in stage.position.line()


def test_products_and_catalogue_are_complete():
    formulas = [f for _, f, _ in PRODUCTS]
    assert formulas[0] == "P·V·M·p" and len(set(formulas)) == len(formulas) == 79
    codes = {m for _, _, ms in PRODUCTS for m in ms}
    assert codes == {"matrix-order", "matrix-transposed", "projection-ignored", "view-ignored", "model-ignored"}
    keys = [e.key for e in CATALOGUE]
    assert len(set(keys)) == len(keys)


def test_catalogue_on_captured_cases(stage_of):
    cap, _ = stage_of(SHADERS / "reference")
    quantities = {q.key: q for q in catalogue(list(cap.cases.values()))}
    world = quantities["position.world"].values
    n = sum(len(i.positions) for cc in cap.cases.values() for i in cc.instances)
    assert world.shape == (n, 3) and quantities["position.clip"].values.shape == (n, 4)
    assert np.allclose(np.linalg.norm(quantities["normal.object"].values, axis=1), 1.0)


def test_broken_outputs_are_unidentified_not_errors(stage_of):
    """NaN, infinity and zero vectors (normalize(vec3(0)) in a shader) must not raise or match."""
    from dataclasses import replace

    cap, _ = stage_of(SHADERS / "reference")
    cases = []
    for cc in list(cap.cases.values())[:6]:
        insts = []
        for inst in cc.instances:
            n = len(inst.positions)
            bad = {
                "nan": np.full((n, 3), np.nan),
                "inf": np.c_[np.full(n, np.inf), inst.positions[:, 1:]],
                "zero_then_normal": np.where(np.arange(n)[:, None] % 2 == 0, 0.0, inst.outputs["worldNormal"]),
            }
            insts.append(replace(inst, outputs={**inst.outputs, **bad}))
        cases.append(replace(cc, instances=insts))
    stage = identify(cases)  # plain CaseCaptures work too
    found = _by_name(stage)
    assert stage.position.correct is True and found["worldNormal"].quantity == "normal.world"
    for name in ("nan", "inf", "zero_then_normal"):
        assert not found[name].identified, found[name].line()
    first = cases[0].instances[0]
    broken_position = {**first.outputs, "gl_Position": first.outputs["gl_Position"] * np.nan}
    cases[0] = replace(cases[0], instances=[replace(first, outputs=broken_position), *cases[0].instances[1:]])
    position = identify(cases).position
    assert not position.identified and position.correct is False and "NaN or infinite" in position.line()
    assert position.cases_off == (cases[0].case.id,)


def test_no_capture_no_verdict(renderer, suite):
    cap = capture(renderer, ShaderSource("#version 330 core\nvoid main() {}\n", "x.vert"), assign_roles([]), [])
    stage = identify(cap)
    assert stage.position is None and stage.transform_correct is None and stage.reason == cap.reason


# ------------------------------------------------------------------ table and cost
def test_print_table_and_residuals(stage_of):
    """What each pair hands on (run with -s); the residuals behind the tolerances."""
    folders = (
        [SHADERS / "reference"]
        + [SHADERS / "variants" / v for v in VARIANTS]
        + [SHADERS / "mutants" / m for m in sorted(MUTANTS)]
    )
    worst = {"point": 0.0, "direction": 0.0}
    print()
    for folder in folders:
        _, stage = stage_of(folder)
        print(f"{folder.parent.name}/{folder.name}")
        for line in stage.lines():
            print(f"    {line}")
        for v in stage.verdicts:
            if v.identified and v.correct and v.quantity and v.quantity != "constant":
                kind = "direction" if v.quantity.startswith(("normal.", "light.")) else "point"
                worst[kind] = max(worst[kind], v.residual)
    print(f"largest residual of a right output: points {worst['point']:.2g}, directions {worst['direction']:.2g}")
    from harness.judge.vertex_stage import DIRECTION_TOL, POINT_TOL

    assert worst["point"] < POINT_TOL / 10 and worst["direction"] < DIRECTION_TOL / 10


@pytest.mark.parametrize("folder", ["reference", "mutants/projection-ignored"])
def test_cost_of_capture_and_identification(renderer, suite, folder):
    """Capture plus identification of one pair over every case of the suite (the whole check
    takes about 130 ms): best of three, printed with -s."""
    vertex, fragment = pair(SHADERS / folder)
    prog = build_program(renderer.ctx, vertex, fragment)
    try:
        binding = assign_roles(inputs_of(prog))
        capture(renderer, vertex, binding, suite.cases)  # the first draw of a program compiles it (LLVM)
        best = None
        for _ in range(3):
            t0 = time.perf_counter()
            cap = capture(renderer, vertex, binding, suite.cases)
            t1 = time.perf_counter()
            stage = identify(cap)
            t2 = time.perf_counter()
            if best is None or t2 - t0 < best[0] + best[1]:
                best = (t1 - t0, t2 - t1)
        print(f"\n{folder}: {len(suite.cases)} cases: capture {best[0] * 1e3:.1f} ms + identify {best[1] * 1e3:.1f} ms")
        assert stage.position is not None
        assert sum(best) < 2.0  # a loose bound: shared CI cores; the printed numbers are the measurement
    finally:
        prog.release()
