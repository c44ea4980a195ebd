"""The host stage's run and recording (harness/host/run.py, recording.py, native/) on the 2016
course framework: what a correct hand-in did, read back; frames byte-identical with and without
the recorder; the program's own glGetError unchanged; a crash, a hang and exit(-1) each the
student's outcome with the trace up to it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from harness.host import run_handin
from harness.host.build import build
from harness.host.run import run_program
from tests.host_helpers import (
    FRAMEWORK_DIR,
    RENDERER,
    framework,
    handin,
    line_of,
    needs_bwrap,
    needs_framework,
    part_cache,
)

pytestmark = [needs_framework, needs_bwrap]
GL_COLOR_DEPTH = 0x4000 | 0x0100
GL_INVALID_ENUM = 0x0500


@pytest.fixture(scope="module")
def correct(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("correct")
    result, rec = run_handin(handin(tmp / "h"), FRAMEWORK_DIR, tmp / "work", cache=part_cache())
    assert result.ok, result.diagnostics
    return result, rec, tmp / "work"


def test_a_correct_handin_runs_its_frames_with_the_resize_between(correct):
    _, rec, _ = correct
    assert (rec.outcome, rec.exit_status, rec.signal) == ("exited", 0, None)
    assert rec.context_version == (3, 3) and rec.depth_bits == 24
    assert rec.resizes == ((0, 800, 600), (2, 600, 600))
    assert [(f.index, f.width, f.height, f.presented) for f in rec.frames] == [
        (0, 800, 600, True), (1, 800, 600, True), (2, 600, 600, True), (3, 600, 600, True)
    ]  # fmt: skip
    clear = np.array([0.1, 0.2, 0.3, 1.0]) * 255
    for f in rec.frames:
        assert f.clears == (GL_COLOR_DEPTH,) and len(f.draws) == 1
        assert f.color.shape == (f.height, f.width, 4) and f.depth is not None and f.depth.shape == (f.height, f.width)
        drawn = np.abs(f.color[..., :3].astype(float) - clear[:3]).max(axis=-1) > 2
        assert 0.05 < drawn.mean() < 0.6  # the triangle covers part of the frame, not all of it
        assert f.depth[drawn].max() < 1.0 and f.depth[~drawn].min() == 1.0
        # top-down: the triangle's apex is up, its base down
        rows = np.nonzero(drawn.any(axis=1))[0]
        near_top, near_bottom = rows[len(rows) // 10], rows[len(rows) * 9 // 10]
        assert drawn[near_bottom].sum() > 5 * drawn[near_top].sum()


def test_each_draw_records_program_uniforms_as_glsl_sees_them_buffers_and_state(correct):
    _, rec, _ = correct
    d0, d1 = rec.draws[0], rec.draws[1]
    assert d0.call == "glDrawElements" and d0.count == 3 and d0.index_type == 0x1403 and d0.element_buffer
    assert d0.depth_test and d0.depth_mask and not d0.cull_face and d0.viewport == (0, 0, 800, 600)
    assert rec.draws[2].viewport == (0, 0, 600, 600)
    assert set(d0.uniforms) == {"model", "view", "projection"}
    assert [(a.name, a.location, a.components, a.enabled) for a in d0.attributes] == [("v_position", 0, 3, True)]
    np.testing.assert_allclose(d0.vertices("v_position"), [[-0.8, -0.6, 0], [0.8, -0.6, 0], [0, 0.8, 0]], atol=1e-7)
    assert d0.indices().tolist() == [0, 1, 2]
    # uploaded row-major with transpose=GL_TRUE; GLSL holds the matrix column-major
    up = next(u for u in rec.uploads if u.location == d0.uniforms["projection"].location and u.frame == 0)
    assert up.function == "glUniformMatrix4fv" and up.transpose and up.count == 1
    np.testing.assert_array_equal(
        np.array(d0.uniforms["projection"].value).reshape(4, 4), np.array(up.value).reshape(4, 4).T
    )
    assert up.value[0] == pytest.approx(1 / math.tan(math.pi / 6) / (800 / 600), rel=1e-6)
    # the clock advances one step a frame: the model matrix's angle is 2 t
    assert rec.time_step == pytest.approx(1 / 60)
    assert d0.uniforms["model"].value[0] == 1.0
    assert d1.uniforms["model"].value[0] == pytest.approx(math.cos(2 / 60), abs=1e-6)
    assert rec.uniform_locations == tuple(
        (d0.program, n, d0.uniforms[n].location) for n in ("model", "view", "projection")
    )
    assert sorted(rec.buffer_sizes.values()) == [6, 36]
    assert [(s.stage, s.compiled) for s in rec.shaders] == [("vertex", True), ("fragment", True)]
    assert "uniform mat4 projection;" in rec.shaders[0].source
    assert [(p.linked, len(p.shaders)) for p in rec.programs] == [(True, 2)]


def test_windows_paths_given_to_fopen_are_mapped_and_reported(correct):
    _, rec, _ = correct
    assert 'fopen(".\\shaders\\task3\\triangle.vert") opened assets/shaders/task3/Triangle.vert' in rec.notes


def test_the_programs_own_gl_errors_come_back_to_it_unchanged(correct):
    _, rec, work = correct
    # the probe raises GL_INVALID_ENUM once and reads glGetError twice
    assert "probe 500 0" in (work / "stdout.txt").read_text()
    assert rec.gl_errors == ((0, "glEnable", GL_INVALID_ENUM),)


def test_frames_are_byte_identical_without_the_recorder(correct, tmp_path):
    _, rec, work = correct
    plain = build(handin(tmp_path / "h"), framework(), tmp_path / "work", part_cache(), record=False)
    assert plain.ok, plain.diagnostics
    bare = run_program(plain, tmp_path / "work" / "out")
    assert bare.outcome == "exited" and bare.draws == () and len(bare.frames) == len(rec.frames) == 4
    for a, b in zip(rec.frames, bare.frames):
        assert a.color.tobytes() == b.color.tobytes() and a.depth.tobytes() == b.depth.tobytes()
    assert (tmp_path / "work/stdout.txt").read_text() == (work / "stdout.txt").read_text()


def test_a_crash_is_the_students_with_the_trace_naming_the_line(tmp_path):
    h = handin(
        tmp_path / "h",
        Renderer_cpp=(
            "\tswapBuffers();\n}",
            "\tswapBuffers();\n\tif (t > 0.0f)\n\t\t*static_cast<volatile int*>(nullptr) = 1;\n}",
        ),
    )
    result, rec = run_handin(h, FRAMEWORK_DIR, tmp_path / "work", cache=part_cache())
    assert result.ok
    assert (rec.outcome, rec.signal, rec.exit_status) == ("crashed", "SIGSEGV", None)
    assert f"Renderer.cpp:{line_of(h / RENDERER, 'nullptr) = 1')}" in rec.trace and "Renderer::render" in rec.trace
    assert [f.index for f in rec.frames] == [0, 1]  # everything up to the crash is kept


def test_a_frame_that_never_returns_is_a_timeout(tmp_path):
    h = handin(
        tmp_path / "h",
        Renderer_cpp=("\tswapBuffers();\n}", "\tswapBuffers();\n\tfor (volatile int i = 0; t > 0.0f; )\n\t\ti = 0;\n}"),
    )
    result, rec = run_handin(h, FRAMEWORK_DIR, tmp_path / "work", cache=part_cache(), timeout=3.0)
    assert result.ok
    assert rec.outcome == "timeout" and rec.exit_status is None
    assert "no answer within 3 s" in rec.trace and [f.index for f in rec.frames] == [0, 1]


def test_exit_minus_one_is_the_programs_own_exit(tmp_path):
    h = handin(
        tmp_path / "h", Renderer_cpp=("\tswapBuffers();\n}", "\tswapBuffers();\n\tif (t > 0.0f)\n\t\tstd::exit(-1);\n}")
    )
    _, rec = run_handin(h, FRAMEWORK_DIR, tmp_path / "work", cache=part_cache())
    assert (rec.outcome, rec.exit_status) == ("exited", 255) and len(rec.frames) == 2
