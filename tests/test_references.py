"""Analytic and pyrender references agree on every case; the reference cache is trustworthy.

Real renders: pyrender on EGL (llvmpipe) in a child process, OpenImageIO EXR files on disk.
Measured figures (40 renders of reference_scenes/task3.toml, Mesa llvmpipe, pyrender2 0.2.2):

  metric                          worst        where
  coverage beyond 1 px            0            (all cases)
  coverage pointwise (xor)        3.7e-4       orbit@1 (2 pixels of 5342)
  depth, smooth interior          6.6e-7       tight-planes (float32/24-bit depth step 6e-8)
  shading, 3x3 fuzzy, interior    1.39e-3      offaxis-camera (a face-edge pixel)
  shading pointwise, smooth       4.2e-7       close-up-wide (24-bit fixed point: 6e-8)
"""

from __future__ import annotations

import dataclasses
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import harness
import harness.reference.analytic as analytic
import harness.scene.transforms as tf
from harness.judge import crosscheck
from harness.reference import cache as refcache
from harness.reference import exr
from harness.reference.pyrender_child import camera_pose, window_depth
from harness.scene.suite import load_suite

pytestmark = pytest.mark.pyrender

REPO = Path(__file__).resolve().parent.parent
SUITE = load_suite()
IDS = [c.id for c in SUITE.cases]

# Bounds for the tests, from the measured worst figures above (about 10x margin where the
# figure is rounding noise). The checker's own, looser limits are the suite's xref_* thresholds.
BOUND_COVERAGE_POINTWISE = 2e-3  # measured 3.7e-4
BOUND_DEPTH = 5e-6  # measured 6.6e-7
BOUND_SHADING_FUZZY = 5e-3  # measured 1.39e-3; one-pixel light-direction step up to 9.3e-3
BOUND_SHADING_POINTWISE = 5e-6  # measured 4.2e-7


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("refcache")


@pytest.fixture(scope="module")
def refs(cache):
    """Both sources rendered at once (get_all_references: pyrender's child beside the analytic
    ray cast, as a cold check does), each case once, each source in its own folder."""
    before = dict(refcache.render_count)
    both = refcache.get_all_references(SUITE.cases, ("analytic", "pyrender"), cache)
    a, p = both["analytic"], both["pyrender"]
    assert list(a) == list(p) == IDS
    assert refcache.render_count["analytic"] - before["analytic"] == len(SUITE.cases)
    assert refcache.render_count["pyrender"] - before["pyrender"] == len(SUITE.cases)
    return a, p


@pytest.fixture(scope="module")
def metrics(refs):
    a, p = refs
    return {cid: crosscheck.compare_references(a[cid], p[cid]) for cid in IDS}


# ------------------------------------------------------------------ agreement, case by case
@pytest.mark.parametrize("cid", IDS)
def test_analytic_and_pyrender_agree(cid, metrics, refs):
    m = metrics[cid]
    a, p = refs
    assert a[cid].coverage.sum() > 1000 and m["smooth_pixels"] > 1000, "comparison is not vacuous"
    assert m["coverage"] == 0.0, m  # measured 0 everywhere: only 1-pixel silhouette shifts
    assert m["coverage_pointwise"] <= BOUND_COVERAGE_POINTWISE, m
    assert m["depth"] <= BOUND_DEPTH, m
    assert m["shading"] <= BOUND_SHADING_FUZZY, m
    assert m["shading_pointwise"] <= BOUND_SHADING_POINTWISE, m
    assert crosscheck.references_agree(m, SUITE.thresholds) == []


def test_suite_thresholds_cover_measured_worst(metrics):
    t = SUITE.thresholds
    for metric, key in crosscheck.THRESHOLD_KEYS.items():
        assert key in t and t[key].reason.startswith("measured"), key
        worst = max(m[metric] for m in metrics.values())
        assert worst <= t[key].value, (key, worst)


def test_pyrender_depth_and_shade_are_not_quantized_to_8_bit(refs):
    # 24-bit fixed point shade: values off the 1/255 grid everywhere; depth likewise continuous
    _, p = refs
    s = p["cube-basic"].shade[p["cube-basic"].coverage].astype(np.float64)
    assert np.abs(s * 255 - np.round(s * 255)).max() > 0.1
    assert len(np.unique(s)) > 1000


# ------------------------------------------------------------------ conventions, directly
@pytest.mark.parametrize("cid", ["offaxis-camera", "camera-above", "tilted-up", "camera-behind"])
def test_pyrender_camera_pose_is_inverse_view(cid):
    c = SUITE.case(cid)
    pose = camera_pose(c.camera.eye, c.camera.target, c.camera.up)
    np.testing.assert_allclose(pose @ c.view, np.eye(4), atol=1e-12)


def test_window_depth_formula():
    n, f = 0.5, 20.0
    z = np.array([0.0, n, 2.0, f])  # 0 = background in pyrender's linear depth
    P = tf.perspective(45.0, 1.0, n, f)
    clip = P @ np.stack([np.zeros(3), np.zeros(3), -z[1:], np.ones(3)])
    expect = clip[2] / clip[3] * 0.5 + 0.5
    np.testing.assert_allclose(window_depth(z, n, f), [1.0, *expect], atol=1e-15)


# ------------------------------------------------------------------ a broken harness is caught
def _swapped_aspect(orig):
    return lambda fov, aspect, n, f: orig(fov, 1.0 / aspect, n, f)


def _half_depth_offset(orig):
    def p(fov, aspect, n, f):
        M = orig(fov, aspect, n, f)
        M[2, 3] /= 2  # the classic missing factor 2 of -2fn/(f-n)
        return M

    return p


def _transposed_rotation(orig):
    def v(eye, target, up):
        V = orig(eye, target, up)
        R = V[:3, :3].T.copy()
        out = np.eye(4)
        out[:3, :3], out[:3, 3] = R, -R @ np.asarray(eye, dtype=np.float64)
        return out

    return v


@pytest.mark.parametrize(
    "attr, breaker, cid, failing",
    [
        # measured: coverage 0.42, depth 0.039, shading 0.57
        ("perspective", _swapped_aspect, "landscape-320x240", {"coverage", "depth", "shading"}),
        ("perspective", _swapped_aspect, "portrait-240x320", {"coverage", "depth", "shading"}),
        # measured: depth 0.18 with coverage and shading intact
        ("perspective", _half_depth_offset, "cube-basic", {"depth"}),
        # measured: coverage 1.0 (the object leaves the picture)
        ("look_at", _transposed_rotation, "offaxis-camera", {"coverage"}),
        ("look_at", _transposed_rotation, "seed-example", {"coverage"}),
    ],
)
def test_broken_harness_matrix_makes_references_disagree(monkeypatch, refs, attr, breaker, cid, failing):
    _, p = refs
    monkeypatch.setattr(tf, attr, breaker(getattr(tf, attr)))
    # a fresh copy of the case: a case makes its matrices once, so SUITE's may predate the patch
    broken = analytic.render_analytic(dataclasses.replace(SUITE.case(cid)))  # the reference uses them
    m = crosscheck.compare_references(broken, p[cid])
    problems = crosscheck.references_agree(m, SUITE.thresholds)
    named = {metric for metric in crosscheck.METRICS if any(f" {metric} " in x for x in problems)}
    assert named == failing, (m, problems)
    assert all(x.startswith("references disagree") for x in problems)


def test_broken_normal_matrix_shows_in_shading(monkeypatch, refs):
    _, p = refs
    monkeypatch.setattr(analytic, "normal_matrix", lambda M: np.asarray(M)[:3, :3])  # M, not M^-T
    m = crosscheck.compare_references(
        analytic.render_analytic(SUITE.case("nonuniform-scale-cube")), p["nonuniform-scale-cube"]
    )
    assert m["shading"] > 0.1 and m["coverage"] == 0  # measured 0.44
    assert [x for x in crosscheck.references_agree(m, SUITE.thresholds) if " shading " in x]


def test_references_agree_accepts_plain_floats_and_reports_nan():
    ok = {"coverage": 0.0, "depth": 1e-7, "shading": 1e-3}
    assert crosscheck.references_agree(ok, {"coverage": 0.002, "depth": 1e-5, "shading": 0.01}) == []
    bad = dict(ok, depth=float("nan"))
    assert (
        len(crosscheck.references_agree(bad, {"xref_coverage": 0.002, "xref_depth": 1e-5, "xref_shading": 0.01})) == 1
    )
    with pytest.raises(KeyError):
        crosscheck.references_agree(ok, {"coverage": 1.0})


# ------------------------------------------------------------------ the cache
def test_second_call_renders_nothing(refs, cache):
    a, p = refs
    before = refcache.total_rendered()
    a2 = refcache.get_references(SUITE.cases, "analytic", cache)
    p2 = refcache.get_references(SUITE.cases, "pyrender", cache)
    assert refcache.total_rendered() == before
    for cid in IDS:  # EXR float32 round trip is exact
        assert np.array_equal(a2[cid].shade, a[cid].shade) and np.array_equal(a2[cid].depth, a[cid].depth)
        assert np.array_equal(p2[cid].coverage, p[cid].coverage)


def test_warm_path_does_not_import_pyrender(refs, cache):
    code = (
        "import sys; from harness.scene.suite import load_suite; from harness.reference import cache as refcache\n"
        "s = load_suite()\n"
        "for src in ('analytic', 'pyrender'): refcache.get_references(s.cases, src)\n"
        "print(refcache.total_rendered(), 'pyrender' in sys.modules)\n"
    )
    env = dict(os.environ, HARNESS_CACHE_DIR=str(cache), PYTHONPATH=str(REPO))
    out = subprocess.run([sys.executable, "-c", code], env=env, cwd=REPO, capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    assert out.stdout.split() == ["0", "False"]


CHEAP = [SUITE.case("small-192x144"), SUITE.case("pulse@0"), SUITE.case("rotate-x")]


@pytest.mark.parametrize(
    "damage", ["truncate-half", "truncate-1-byte", "flip-bytes", "empty", "not-exr", "wrong-values"]
)
def test_corrupt_cache_file_is_recomputed(tmp_path, damage):
    good = refcache.get_references(CHEAP, "analytic", tmp_path)
    victim = refcache.cache_path(CHEAP[1], "analytic", tmp_path)
    data = victim.read_bytes()
    mid = len(data) // 2
    if damage == "truncate-half":
        victim.write_bytes(data[:mid])
    elif damage == "truncate-1-byte":
        victim.write_bytes(data[:-1])
    elif damage == "flip-bytes":
        victim.write_bytes(data[:mid] + bytes(b ^ 0xFF for b in data[mid : mid + 500]) + data[mid + 500 :])
    elif damage == "empty":
        victim.write_bytes(b"")
    elif damage == "not-exr":
        victim.write_bytes(b"P5\n1 1\n255\n\x00")
    else:  # a valid EXR with the right header, but not a reference (shade out of range)
        ref = good[CHEAP[1].id]
        bogus = dataclasses.replace(ref, shade=ref.shade + 2.0)
        exr.write_reference_exr(victim, bogus, CHEAP[1], "analytic")
    before, nrej = refcache.total_rendered(), len(refcache.rejected)
    again = refcache.get_references(CHEAP, "analytic", tmp_path)
    assert refcache.total_rendered() - before == 1  # only the damaged one
    assert refcache.rejected[nrej:] and refcache.rejected[-1][0] == CHEAP[1].id
    for c in CHEAP:
        assert np.array_equal(again[c.id].shade, good[c.id].shade)
    exr.read_reference_exr(victim)  # rewritten whole
    assert refcache.total_rendered() - before == 1


@pytest.mark.parametrize("kind", ["fifo", "dev-zero", "folder", "sparse-huge"])
def test_a_cache_file_that_is_not_a_regular_file_is_skipped_and_made_again(tmp_path, kind):
    """A FIFO would make OpenImageIO (and any plain read) wait forever, /dev/zero never end: a
    reference EXR, the pack and a note replaced by one are made again, never waited on."""
    good = refcache.get_references(CHEAP, "analytic", tmp_path, pack=True)
    refcache.save_note("n", {"a": 1}, tmp_path)
    (pack,) = (tmp_path / "analytic").glob("pack-*.bin")
    victims = [refcache.cache_path(CHEAP[1], "analytic", tmp_path), pack, tmp_path / "notes" / "n.json"]
    for v in victims:
        v.unlink()
        if kind == "fifo":
            os.mkfifo(v)
        elif kind == "dev-zero":
            os.symlink("/dev/zero", v)
        elif kind == "folder":
            v.mkdir()
        else:  # sparse: no disk, but over every cap
            with open(v, "wb") as f:
                f.truncate(300 * 2**20)
    before, nrej = refcache.total_rendered(), len(refcache.rejected)
    again = refcache.get_references(CHEAP, "analytic", tmp_path, pack=True)
    assert refcache.total_rendered() - before == 1  # the EXR only; the pack is rebuilt from the EXRs
    assert refcache.rejected[nrej:] and refcache.rejected[-1][0] == CHEAP[1].id
    for c in CHEAP:
        assert np.array_equal(again[c.id].shade, good[c.id].shade)
    assert refcache.load_note("n", tmp_path) is None  # not waited on: absent, as far as the cache goes
    if kind != "folder":  # a folder in the way stays; the others are replaced by the harness's own files
        exr.read_reference_exr(victims[0])


def test_a_cache_that_cannot_be_written_costs_time_only(tmp_path):
    """A cache whose folder is a file (ENOTDIR), as a full or read-only one (ENOSPC, EROFS, tested
    on a real tmpfs in hostile_inputs): every reference is made, the same, and nothing raised."""
    good = refcache.get_references(CHEAP, "analytic", tmp_path / "good", pack=True)
    blocked = tmp_path / "a-file"
    blocked.write_text("not a folder")
    before = refcache.total_rendered()
    got = refcache.get_references(CHEAP, "analytic", blocked, pack=True)
    assert refcache.total_rendered() - before == len(CHEAP)
    for c in CHEAP:
        for field in ("shade", "depth", "coverage"):
            assert np.array_equal(getattr(got[c.id], field), getattr(good[c.id], field))
    refcache.save_note("n", {"a": 1}, blocked)  # skipped, not raised
    assert blocked.read_text() == "not a folder"


@pytest.mark.pyrender
def test_pyrender_references_on_a_cache_that_cannot_be_written(tmp_path):
    """pyrender's child renders into the cache's folder where it can, elsewhere where it cannot."""
    blocked = tmp_path / "a-file"
    blocked.write_text("not a folder")
    got = refcache.get_references(CHEAP[:1], "pyrender", blocked)
    good = refcache.get_references(CHEAP[:1], "pyrender", tmp_path / "good")
    assert np.array_equal(got[CHEAP[0].id].shade, good[CHEAP[0].id].shade)


def _no_exr_decoding(monkeypatch):
    def refuse(path):
        raise AssertionError(f"decoded {path}: the pack should have served it")

    monkeypatch.setattr(refcache, "read_reference_exr", refuse)


def test_suite_pack_serves_a_warm_read_and_follows_its_exrs(tmp_path, monkeypatch):
    good = refcache.get_references(CHEAP, "analytic", tmp_path, pack=True)
    (_,) = (tmp_path / "analytic").glob("pack-*.bin")  # one pack
    with monkeypatch.context() as m:  # warm: one read of the pack, no EXR decoded
        _no_exr_decoding(m)
        warm = refcache.get_references(CHEAP, "analytic", tmp_path, pack=True)
    for c in CHEAP:
        for field in ("shade", "depth", "coverage"):
            assert np.array_equal(getattr(warm[c.id], field), getattr(good[c.id], field))
            assert getattr(warm[c.id], field).dtype == getattr(good[c.id], field).dtype

    # an EXR damaged in place, same size: the pack no longer matches, the EXR is recomputed
    victim = refcache.cache_path(CHEAP[1], "analytic", tmp_path)
    data = bytearray(victim.read_bytes())
    data[len(data) // 2 : len(data) // 2 + 200] = bytes(200)
    victim.write_bytes(bytes(data))
    before = refcache.total_rendered()
    again = refcache.get_references(CHEAP, "analytic", tmp_path, pack=True)
    assert refcache.total_rendered() - before == 1
    assert np.array_equal(again[CHEAP[1].id].shade, good[CHEAP[1].id].shade)
    (new_pack,) = (tmp_path / "analytic").glob("pack-*.bin")  # the EXR is rewritten as it was

    # a damaged pack is not trusted: the EXRs serve, nothing is rendered, the pack is rebuilt
    for damage in (lambda b: b[:-1], lambda b: b[:100] + bytes([b[100] ^ 1]) + b[101:]):
        new_pack.write_bytes(damage(new_pack.read_bytes()))
        before = refcache.total_rendered()
        again = refcache.get_references(CHEAP, "analytic", tmp_path, pack=True)
        assert refcache.total_rendered() == before
        for c in CHEAP:
            assert np.array_equal(again[c.id].shade, good[c.id].shade)
        with monkeypatch.context() as m:
            _no_exr_decoding(m)
            refcache.get_references(CHEAP, "analytic", tmp_path, pack=True)

    refcache.get_references(CHEAP[:2], "analytic", tmp_path, pack=True)  # another suite: its own pack
    (other,) = (tmp_path / "analytic").glob("pack-*.bin")
    assert other != new_pack


def test_changed_case_or_version_recomputes(tmp_path, monkeypatch):
    case = CHEAP[0]
    refcache.get_references([case], "analytic", tmp_path)
    moved = dataclasses.replace(case, camera=dataclasses.replace(case.camera, fov_y=50.0))
    assert moved.id == case.id and moved.content_hash() != case.content_hash()
    before = refcache.total_rendered()
    new = refcache.get_references([moved], "analytic", tmp_path)[case.id]
    assert refcache.total_rendered() - before == 1
    _, meta = exr.read_reference_exr(refcache.cache_path(case, "analytic", tmp_path))
    assert meta["harness:case_hash"] == moved.content_hash()
    assert new.coverage.sum() < refcache.get_references([case], "analytic", tmp_path)[case.id].coverage.sum()
    assert refcache.total_rendered() - before == 2  # the original case is recomputed in turn
    refcache.get_references([case], "analytic", tmp_path)
    assert refcache.total_rendered() - before == 2
    monkeypatch.setattr(refcache, "__version__", harness.__version__ + ".post1")
    refcache.get_references([case], "analytic", tmp_path)
    assert refcache.total_rendered() - before == 3
    assert "stale harness:version" in refcache.rejected[-1][1]


def test_header_metadata_and_source_separation(refs, cache):
    case = SUITE.case("seed-example")
    for source in ("analytic", "pyrender"):
        ref, meta = exr.read_reference_exr(refcache.cache_path(case, source, cache))
        assert meta == {
            "harness:version": harness.__version__,
            "harness:source": source,
            "harness:case_id": case.id,
            "harness:case_hash": case.content_hash(),
        }
        assert ref.shade.dtype == np.float32 and ref.shade.shape == (case.height, case.width)


def test_pyrender_child_beside_a_live_moderngl_context(tmp_path):
    moderngl = pytest.importorskip("moderngl")
    ctx = moderngl.create_standalone_context(backend="egl")
    try:
        ref = refcache.get_references([CHEAP[0]], "pyrender", tmp_path)[CHEAP[0].id]
        assert ref.coverage.any()
        fbo = ctx.simple_framebuffer((4, 4))  # our context survives pyrender's teardown
        fbo.use()
        fbo.clear(1.0, 0.0, 1.0, 1.0)
        assert fbo.read(components=3)[:3] == bytes([255, 0, 255])
    finally:
        ctx.release()


def test_pyrender_child_failure_is_a_harness_error(tmp_path):
    inst = dataclasses.replace(CHEAP[0].instances[0], solid="sphere")
    bad = dataclasses.replace(CHEAP[0], id="no-such-solid", instances=(inst,))
    with pytest.raises(refcache.RefCacheError, match="pyrender reference renderer failed"):
        refcache.get_references([bad], "pyrender", tmp_path)
    assert not list((tmp_path / "pyrender").glob("*.exr"))


def test_disagreements_lists_only_bad_cases(refs):
    a, p = refs
    assert crosscheck.disagreements(a, p, SUITE.thresholds) == {}
    shifted = dict(a)
    r = a["cube-basic"]
    shifted["cube-basic"] = dataclasses.replace(
        r, coverage=np.roll(r.coverage, 3, axis=1), shade=np.roll(r.shade, 3, axis=1)
    )
    bad = crosscheck.disagreements(shifted, p, SUITE.thresholds)
    assert list(bad) == ["cube-basic"] and any(" coverage " in x for x in bad["cube-basic"])


@pytest.mark.parametrize("note", [7, "x", [1], {"case": "not a list"}, {"case": [3]}])
def test_a_crosscheck_note_that_parses_but_has_another_shape_is_made_again(
    suite, renderer, tmp_path, monkeypatch, note
):
    """A damaged note can still be JSON (two random bytes b"7 " are): it is not a note, and the
    cross-check is made again, as for an absent one (the hostile run 'every cache file garbage')."""
    from harness.judge.checker import Checker

    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path / "cache"))
    checker = Checker(suite, renderer)
    refcache.save_note(checker._crosscheck_key(), note)
    found = checker.disagreements()
    assert isinstance(found, dict) and all(isinstance(v, list) for v in found.values())
