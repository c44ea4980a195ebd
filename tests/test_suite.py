"""The scene suite is checked when it is loaded, before anything is rendered: every mistake in
the file is a SceneError (exit 2) naming the file, the [[case]] and the key, and saying what to
write; a case whose correct image would be empty is refused (it would judge nothing)."""

from __future__ import annotations

import dataclasses
import re
import shutil

import numpy as np
import pytest

from harness.errors import UsageError
from harness.scene import transforms as tf
from harness.scene.suite import (
    DEFAULT_SUITE,
    MAX_VIEWPORT,
    SOLID_NAMES,
    Camera,
    Instance,
    SceneError,
    draws_something,
    load_suite,
)

TEXT = DEFAULT_SUITE.read_text(encoding="utf-8")


def _first(old: str, new: str):
    def edit(text: str) -> str:
        assert old in text, old
        return text.replace(old, new, 1)

    return edit


def _sub(pattern: str, new: str):
    def edit(text: str) -> str:
        out, n = re.subn(pattern, new, text, count=1, flags=re.M | re.S)
        assert n == 1, pattern
        return out

    return edit


def _write(tmp_path, edit) -> object:
    path = tmp_path / "suite.toml"
    path.write_text(edit(TEXT), encoding="utf-8")
    shutil.copy(DEFAULT_SUITE.parent / "rubric.toml", tmp_path / "rubric.toml")
    return path


BAD = [
    # name, edit, fragments the message holds (besides the file)
    ("viewport 0", _first("viewport = [256, 256]", "viewport = [0, 256]"), ["[defaults]", "'viewport'", "[0, 256]"]),
    (
        "viewport negative",
        _first("viewport = [320, 240]", "viewport = [-320, 240]"),
        ["[[case]] #6", "'landscape-320x240'", "'viewport'", "viewport = [320, 240]"],
    ),
    (
        "viewport float is refused, not truncated",
        _first("viewport = [320, 240]", "viewport = [320.5, 240]"),
        ["'landscape-320x240'", "'viewport'", "320.5", "whole numbers"],
    ),
    ("viewport of one value", _first("viewport = [256, 256]", "viewport = [256]"), ["'viewport'", "[256]"]),
    (
        "viewport 100000 square",
        _first("viewport = [256, 256]", "viewport = [100000, 100000]"),
        ["'viewport'", f"1 to {MAX_VIEWPORT}"],
    ),
    (
        "translate of one value",
        _first("{ translate = [1.0, 2.0, 3.0] }", "{ translate = [1.0] }"),
        ["[[case]] #9", "'seed-example'", "transform step #1", "'translate'", "translate = [1.0, 0.0, 0.0]"],
    ),
    (
        "rotate_x not a number",
        _first("{ rotate_x = 50 }", '{ rotate_x = "a" }'),
        ["'rotate-x'", "'rotate_x'", "angle in degrees", "rotate_x = 30"],
    ),
    ("rotate_x nan", _first("{ rotate_x = 50 }", "{ rotate_x = nan }"), ["'rotate-x'", "'rotate_x'"]),
    (
        "scale 0",
        _first("{ scale = 0.5 }", "{ scale = 0 }"),
        ["'uniform-scale-small'", "'scale'", "singular", "scale = 0.5"],
    ),
    (
        "scale with a zero component",
        _first("{ scale = [1.7, 0.55, 1.0] }", "{ scale = [1.7, 0, 1.0] }"),
        ["'nonuniform-scale-cube'", "transform step #2", "'scale'"],
    ),
    (
        "a per-frame scale of zero",
        _first("[1.4, 1.4, 1.4]", "[1.4, 0.0, 1.4]"),
        ["'pulse'", "'scale' (frame 2)"],
    ),
    (
        "frames of different lengths",
        _first("{ rotate_y = [0, 60, 120] }", "{ rotate_y = [0, 60, 120, 180] }"),
        ["'orbit'", "3, 4 frames"],
    ),
    (
        "no thresholds",
        _sub(r"^\[thresholds\].*\Z", ""),
        ["no [thresholds] table", "coverage_mismatch", "explain_shading"],
    ),
    ("one threshold missing", _sub(r"^depth_p99 = .*?\n", ""), ["[thresholds] has no 'depth_p99'", "depth_p99 = {"]),
    (
        "non-numeric threshold",
        _first("coverage_mismatch = { value = 0.01,", 'coverage_mismatch = { value = "x",'),
        ["[thresholds] key 'coverage_mismatch'", "'value' must be a number", "a string 'x'"],
    ),
    (
        "threshold without its reason",
        _sub(r'^(radiometry = \{ value = 0\.02), reason = ".*?" \}$', r"\1 }"),
        ["'radiometry'", "missing 'reason'"],
    ),
    (
        "misspelled key of a case",
        _first("instance = [{ transform = [{ rotate_x = 50 }] }]", "instances = [{ transform = [{ rotate_x = 50 }] }]"),
        ["[[case]] #10", "'rotate-x'", "unknown key 'instances'", "instance"],
    ),
    (
        "misspelled camera key",
        _first("fov = 30.0", "fov_y = 30.0"),
        ["'narrow-fov'", "key 'camera'", "unknown key 'fov_y'"],
    ),
    ("camera fov a boolean", _first("fov = 30.0", "fov = true"), ["'narrow-fov'", "'fov'", "a boolean"]),
    ("misspelled table", _first("[thresholds]", "[threshold]"), ["top level", "unknown key 'threshold'"]),
    ("unknown solid", _first('solid = "octahedron"', 'solid = "sphere"'), ["'octahedron-basic'", "'sphere'", "cube"]),
    (
        "calibration names no case",
        _first('calibration = ["offaxis-camera"', 'calibration = ["off-axis-camera"'),
        ["[suite]", "'calibration'", "'off-axis-camera'", "harness scenes"],
    ),
    (
        "duplicate id",
        _first('id = "rotate-z"', 'id = "rotate-x"'),
        ["[[case]] #11", "'rotate-x'", "already the id of [[case]] #10"],
    ),
    ("id with a space", _first('id = "rotate-z"', 'id = "rotate z"'), ["[[case]] #11", "'id'", "no spaces"]),
]


@pytest.mark.parametrize("name, edit, fragments", BAD, ids=[b[0] for b in BAD])
def test_a_bad_suite_is_refused_at_load_naming_file_case_and_key(tmp_path, name, edit, fragments):
    path = _write(tmp_path, edit)
    with pytest.raises(SceneError) as e:
        load_suite(path)
    msg = str(e.value)
    assert isinstance(e.value, UsageError)  # exit 2, never a traceback
    assert msg.startswith(f"{path}:"), msg
    for f in fragments:
        assert f in msg, (f, msg)


EMPTY = [
    ("field of view 179.9", _first("fov = 30.0", "fov = 179.9"), "'narrow-fov'"),
    (
        "moved off-screen",
        _first("{ rotate_x = 50 }", "{ translate = [50.0, 0.0, 0.0] }, { rotate_x = 50 }"),
        "'rotate-x'",
    ),
    (
        "behind the camera",
        _first("{ rotate_x = 50 }", "{ translate = [0.0, 0.0, 20.0] }, { rotate_x = 50 }"),
        "'rotate-x'",
    ),
    ("beyond the far plane", _first("{ rotate_x = 50 }", "{ translate = [0.0, 0.0, -20.0] }"), "'rotate-x'"),
    (
        "a calibration case",
        _first(
            "{ rotate_x = 20 }, { scale = [1.7", "{ translate = [0.0, 9.0, 0.0] }, { rotate_x = 20 }, { scale = [1.7"
        ),
        "'nonuniform-scale-cube'",
    ),
    ("one frame of an animation", _first("[1.2, 0.0, 0.3]", "[60.0, 0.0, 0.3]"), "(id 'orbit'), frame 2"),
]


@pytest.mark.parametrize("name, edit, case", EMPTY, ids=[e[0] for e in EMPTY])
def test_a_case_whose_reference_draws_nothing_is_refused_at_load(tmp_path, name, edit, case):
    """Today's references pass such a case for every shader, even one that draws nothing: the
    case judges nothing and is the suite's mistake, never a student's."""
    path = _write(tmp_path, edit)
    with pytest.raises(SceneError) as e:
        load_suite(path)
    msg = str(e.value)
    assert msg.startswith(f"{path}:") and case in msg and "draws nothing" in msg, msg
    assert "Move the object into view or change the camera" in msg


def test_the_default_field_of_view_at_179_9_names_every_empty_case(tmp_path):
    path = _write(tmp_path, _first("fov = 45.0", "fov = 179.9"))  # [defaults] camera
    with pytest.raises(SceneError, match=r"\[\[case\]\] #1 \(id 'cube-basic'\) \(and \d+ more: tetrahedron-basic"):
        load_suite(path)


def test_a_suite_that_is_a_folder_names_the_file_to_give(tmp_path):
    _write(tmp_path, lambda t: t)
    with pytest.raises(SceneError) as e:
        load_suite(tmp_path)
    assert str(e.value) == (
        f"{tmp_path}: is a folder, not a scene suite file; "
        f"give the suite's .toml file such as {tmp_path / 'suite.toml'}"
    )


def test_a_suite_that_is_not_utf8_or_not_found(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_bytes(b'[suite]\nname = "\xff"\n')
    with pytest.raises(SceneError, match="not UTF-8 text.*save it as UTF-8"):
        load_suite(bad)
    with pytest.raises(SceneError, match="scene file not found"):
        load_suite(tmp_path / "none.toml")


def test_a_suite_outside_reference_scenes_without_its_rubric_says_what_to_do(tmp_path):
    from harness.judge.rubric import load_rubric

    path = _write(tmp_path, lambda t: t)
    (tmp_path / "rubric.toml").unlink()
    suite = load_suite(path)  # the suite itself is fine
    with pytest.raises(UsageError) as e:
        load_rubric(suite)
    msg = str(e.value)
    assert str(tmp_path / "rubric.toml") in msg and "not found" in msg
    assert "create it or point [suite] rubric at it" in msg


def test_the_standard_suite_loads_unchanged():
    # the hash covers the thresholds: brightness_min/max (issue 24) gave f0f93ee0a895cb91
    suite = load_suite()
    assert len(suite.cases) == 40 and suite.content_hash() == "f0f93ee0a895cb91"  # the caches' key
    assert suite.case("landscape-320x240").width == 320 and suite.case("orbit@2").frame == 2
    assert all(draws_something(c) for c in suite.cases)


def test_draws_something_agrees_with_the_analytic_reference():
    """Pure geometry in the scene stage (the scene may not import the reference) against the
    ray cast: random small viewports, cameras, fields of view up to 179.9 degrees and models,
    many of them empty or a few pixels large."""
    from harness.reference.analytic import render_analytic

    base = load_suite().case("cube-basic")
    rng = np.random.default_rng(7)
    seen = {"empty": 0, "tiny": 0, "drawn": 0}
    for _ in range(300):
        w, h = (int(x) for x in rng.integers(4, 40, 2))
        d = rng.normal(size=3)
        eye = tuple(d / np.linalg.norm(d) * rng.uniform(1.5, 8))
        fov = float(rng.choice([30, 45, 100, 170, 179.5, 179.9]))
        cam = Camera(eye, (0.0, 0.0, 0.0), (0.0, 1.0, 0.0), fov, float(rng.uniform(0.1, 3)), float(rng.uniform(4, 12)))
        try:
            cam.view()
        except tf.DegenerateCamera:
            continue
        model = (
            tf.translate(*rng.normal(0, 1.5, 3)) @ tf.rotate_y(rng.uniform(0, 6)) @ tf.scale(*rng.uniform(0.01, 1.2, 3))
        )
        case = dataclasses.replace(
            base, width=w, height=h, camera=cam, instances=(Instance(str(rng.choice(SOLID_NAMES)), model),)
        )
        covered = int(render_analytic(case).coverage.sum())
        seen["empty" if covered == 0 else "tiny" if covered < 4 else "drawn"] += 1
        assert draws_something(case) == (covered > 0), (case, covered)
    assert min(seen.values()) >= 10, seen


def test_a_loaded_suite_is_kept_and_a_changed_or_damaged_one_read_again(tmp_path, monkeypatch):
    """load_suite keeps a checked suite in the cache (suites/), keyed by the file's bytes: the
    second load reads it from there, a file changed by one byte is read and checked afresh (its
    mistake still refused), and a damaged kept copy is read again from the file."""
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path / "cache"))
    path = _write(tmp_path, lambda t: t)
    first = load_suite(path)
    kept = list((tmp_path / "cache" / "suites").glob("*.pickle"))
    assert len(kept) == 1
    again = load_suite(path)
    assert again is not first and again.path == path and again.content_hash() == first.content_hash()
    assert [c.id for c in again.cases] == [c.id for c in first.cases] and again.raw == first.raw
    assert not again.cases[0].view.flags.writeable  # read-only, as when made
    kept[0].write_bytes(b"not a pickle")
    assert load_suite(path).content_hash() == first.content_hash()
    path.write_text(_first("viewport = [256, 256]", "viewport = [0, 256]")(TEXT), encoding="utf-8")
    with pytest.raises(SceneError, match="viewport"):
        load_suite(path)
