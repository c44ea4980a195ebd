"""The references shipped in the package (harness/data/references/, harness.reference.bundle):
current, equal to a fresh render, enough for a cold check, and never trusted beyond what they
were made for (another case, other code, a damaged file)."""

from __future__ import annotations

import dataclasses
import shutil

import numpy as np
import pytest
from helpers import assert_same_reference

from harness.reference import bundle
from harness.reference import cache as refcache
from harness.reference.analytic import render_analytic
from harness.scene.suite import load_suite

SUITE = load_suite()
REBUILD = "the shipped references are out of date: run `make references` (python -m harness.make_references)"
# cheap cases for renders in tests; mixed-instances has several solids
FEW = [SUITE.case(c) for c in ("small-192x144", "pulse@0", "rotate-x", "mixed-instances")]
FIELDS = ("shade", "depth", "coverage")


@pytest.fixture
def empty_cache(tmp_path, monkeypatch):
    """The user's cache, empty: HARNESS_CACHE_DIR at a new folder, the bundle on."""
    d = tmp_path / "cache"
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(d))
    monkeypatch.delenv("HARNESS_NO_BUNDLE", raising=False)
    return d


def _same(a, b) -> bool:
    pairs = [(getattr(a, f), getattr(b, f)) for f in FIELDS]
    return all(x.dtype == y.dtype and np.array_equal(x, y) for x, y in pairs)


@pytest.mark.parametrize("source", refcache.SOURCES)
def test_shipped_bundle_is_current(source):
    head = bundle.header(source)
    assert head is not None, f"{bundle.path_of(source)} is missing; {REBUILD}"
    changed = f"one of {', '.join(bundle.CODE_FILES)} changed"
    assert head["code"] == bundle.code_hash(), (
        f"{bundle.path_of(source).name}: made by other code ({changed}); {REBUILD}"
    )
    held = {e["id"]: e["hash"] for e in head["cases"]}
    stale = [c.id for c in SUITE.cases if held.get(c.id) != c.content_hash()]
    assert not stale, f"{bundle.path_of(source).name} lacks or holds changed cases {stale[:5]}; {REBUILD}"
    assert len(bundle.references(SUITE.cases, source)) == len(SUITE.cases), REBUILD


def test_shipped_crosscheck_note_is_current(renderer):
    from harness.judge.checker import Checker

    key = Checker(SUITE, renderer)._crosscheck_key()
    assert bundle.load_note(key) == {}, f"no current cross-check note {key} in {bundle.BUNDLE_DIR}; {REBUILD}"


def test_a_fresh_analytic_render_equals_the_bundled_one():
    # bit-identical where it was built and on the machines measured so far, but numpy's float64
    # functions take other SIMD paths on other CPUs: within the measured tolerance, as pyrender's
    bundled = bundle.references(FEW, "analytic")
    for case in FEW:
        assert_same_reference(render_analytic(case), bundled[case.id], case.id)


def test_a_cold_cache_renders_nothing_and_writes_nothing(empty_cache, renderer):
    from harness.judge.checker import Checker

    rendered, served = refcache.total_rendered(), dict(refcache.bundled_count)
    refs = {s: refcache.get_references(SUITE.cases, s, pack=True) for s in refcache.SOURCES}
    assert refcache.total_rendered() == rendered
    for s in refcache.SOURCES:
        assert list(refs[s]) == [c.id for c in SUITE.cases]
        assert refcache.bundled_count[s] - served[s] == len(SUITE.cases)
    checker = Checker(SUITE, renderer)  # a cold check's path: the note, then the references it needs
    assert checker.disagreements() == {} and checker.references("analytic")
    assert refcache.load_note(checker._crosscheck_key()) == {}
    assert refcache.total_rendered() == rendered
    assert not empty_cache.exists() or not any(empty_cache.rglob("*")), "a bundled reference was copied"


def test_a_changed_case_is_rendered_not_served(empty_cache):
    case, other = FEW[0], FEW[1]
    moved = dataclasses.replace(case, camera=dataclasses.replace(case.camera, fov_y=50.0))
    assert moved.id == case.id and moved.content_hash() != case.content_hash()
    before, served = refcache.render_count["analytic"], refcache.bundled_count["analytic"]
    got = refcache.get_references([moved, other], "analytic", pack=True)
    assert refcache.render_count["analytic"] - before == 1  # the changed one
    assert refcache.bundled_count["analytic"] - served == 1  # the unchanged one
    assert _same(got[case.id], render_analytic(moved))
    assert not _same(got[case.id], bundle.references([case], "analytic")[case.id])
    assert sorted(p.name for p in (empty_cache / "analytic").iterdir()) == [f"{case.id}.exr"]  # no pack


def _damaged_copy(tmp_path, monkeypatch, damage) -> None:
    folder = tmp_path / "bundle"
    shutil.copytree(bundle.BUNDLE_DIR, folder)
    victim = bundle.path_of("analytic", folder)
    victim.write_bytes(damage(victim.read_bytes()))
    monkeypatch.setattr(bundle, "BUNDLE_DIR", folder)


DAMAGES = {
    "truncated": lambda b: b[: len(b) // 2],
    "last-byte-lost": lambda b: b[:-1],
    "bit-flipped": lambda b: b[: len(b) // 2] + bytes([b[len(b) // 2] ^ 1]) + b[len(b) // 2 + 1 :],
    "empty": lambda b: b"",
    "not-a-bundle": lambda b: b"P5\n1 1\n255\n\x00",
}


@pytest.mark.parametrize("damage", DAMAGES)
def test_a_damaged_bundle_is_not_trusted(empty_cache, tmp_path, monkeypatch, damage):
    _damaged_copy(tmp_path, monkeypatch, DAMAGES[damage])
    with pytest.raises(bundle.BadBundle):
        bundle.references(FEW[:2], "analytic")
    before, nrej = refcache.render_count["analytic"], len(refcache.rejected)
    got = refcache.get_references(FEW[:2], "analytic")
    assert refcache.render_count["analytic"] - before == 2
    assert refcache.rejected[nrej:] and refcache.rejected[-1][0] == "bundle"
    for case in FEW[:2]:
        assert _same(got[case.id], render_analytic(case))


def test_a_bundle_made_by_other_code_is_unused(empty_cache, monkeypatch, renderer):
    from harness.judge.checker import Checker

    key = Checker(SUITE, renderer)._crosscheck_key()
    monkeypatch.setattr(bundle, "code_hash", lambda: "another-code")
    assert bundle.references(FEW, "analytic") == {} and refcache.load_note(key) is None
    before = refcache.render_count["analytic"]
    refcache.get_references(FEW[:1], "analytic")
    assert refcache.render_count["analytic"] - before == 1


def test_the_bundle_can_be_turned_off_and_a_named_cache_does_not_use_it(empty_cache, tmp_path, monkeypatch):
    before = refcache.render_count["analytic"]
    refcache.get_references(FEW[:1], "analytic", tmp_path / "own")  # a cache of its own: rendered into it
    assert refcache.render_count["analytic"] - before == 1
    monkeypatch.setenv("HARNESS_NO_BUNDLE", "1")
    refcache.get_references(FEW[1:2], "analytic")
    assert refcache.render_count["analytic"] - before == 2


def test_write_and_read_round_trip_is_exact(tmp_path):
    refs = {c.id: render_analytic(c) for c in FEW}
    blank = dataclasses.replace(
        refs[FEW[0].id],
        shade=np.zeros_like(refs[FEW[0].id].shade),
        depth=np.ones_like(refs[FEW[0].id].depth),
        coverage=np.zeros_like(refs[FEW[0].id].coverage),
    )
    refs[FEW[0].id] = blank  # an empty box too
    bundle.write(tmp_path, "analytic", FEW, refs)
    back = bundle.references(FEW, "analytic", tmp_path)
    assert list(back) == [c.id for c in FEW]
    for cid, r in refs.items():
        assert _same(back[cid], r), cid
    assert bundle.references(FEW, "pyrender", tmp_path) == {}  # no file of that source
