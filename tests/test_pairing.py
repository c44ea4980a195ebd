"""Choosing the vertex/fragment pair: the same choice and the same errors as sorting every pair,
without building every pair."""

from __future__ import annotations

import random
import time
from pathlib import Path

import pytest

from harness.submission.candidates import FRAGMENT, VERTEX, Candidate, DiscoveryError, Found
from harness.submission.pairing import DEFAULT_PREFERENCE, choose_pair


def _pref_key(path: str, preference: tuple[str, ...]) -> tuple:
    return tuple(0 if p.lower() in path.lower() else 1 for p in preference)


def _reference_key(v: Candidate, f: Candidate, preference: tuple[str, ...]) -> tuple:
    pv, pf = _pref_key(v.path, preference), _pref_key(f.path, preference)
    pref = tuple(a + b for a, b in zip(pv, pf))
    vdir, fdir = v.path.rpartition("/")[0], f.path.rpartition("/")[0]
    vstem, fstem = Path(v.path).stem, Path(f.path).stem
    if v.path == f.path or (vdir == fdir and vstem == fstem):
        together = 0
    elif vdir == fdir:
        together = 1
    else:
        together = 2
    return (pref, max(v.kind_rank, f.kind_rank), together, len(v.path) + len(f.path))


def reference_best(found: Found, preference: tuple[str, ...]):
    """The brute force this module replaced: every pair sorted; (best, ties) or None."""
    verts = [c for c in found.candidates if c.stage == VERTEX]
    frags = [c for c in found.candidates if c.stage == FRAGMENT]
    if not verts or not frags:
        return None
    pairs = sorted(
        ((v, f) for v in verts for f in frags),
        key=lambda p: (_reference_key(p[0], p[1], preference), p[0].path, p[0].first_line, p[1].path, p[1].first_line),
    )
    best, key = pairs[0], _reference_key(*pairs[0], preference)
    ties = [
        p
        for p in pairs[1:]
        if _reference_key(*p, preference) == key and {p[0].path, p[1].path} != {best[0].path, best[1].path}
    ]
    return best, ties


def outcome(found: Found, preference):
    try:
        v, f, notes = choose_pair(found, preference)
    except DiscoveryError as e:
        return ("error", str(e), e.found, e.reason)
    return ("pair", id(v), id(f), notes)


def random_found(r: random.Random, n_max: int = 8) -> Found:
    folders = ["", "a", "a/b", "task3", "c/task3", "b"]
    stems = ["x", "task3", "y", "main", "xx"]
    exts = {VERTEX: [".vert", ".vs", ".glsl", ".cpp", ".h"], FRAGMENT: [".frag", ".fs", ".glsl", ".cpp", ".h"]}
    cands = []
    for stage in (VERTEX, FRAGMENT):
        for _ in range(r.randint(0 if r.random() < 0.05 else 1, n_max)):
            folder, stem = r.choice(folders), r.choice(stems)
            path = (folder + "/" if folder else "") + stem + r.choice(exts[stage])
            cands.append(Candidate(stage, path, "", r.choice([1, 1, 5, 9]), "extension", kind_rank=r.randint(0, 2)))
    r.shuffle(cands)
    return Found(cands)


PREFERENCES = [DEFAULT_PREFERENCE, (), ("a",), ("x", "b"), ("task3", "y"), ("b", "task3", "main")]


@pytest.mark.parametrize("seed", range(4))
def test_choice_matches_brute_force(seed):
    r = random.Random(seed)
    for _ in range(100):
        found = random_found(r)
        preference = r.choice(PREFERENCES)
        ref = reference_best(found, preference)
        got = outcome(found, preference)
        if ref is None:
            assert got[0] == "error" and got[3] == "discovery"
            continue
        (bv, bf), ties = ref
        if not ties:
            assert got[:3] == ("pair", id(bv), id(bf)), (found, preference)
            continue
        options = [f"{bv.path} + {bf.path}"] + [f"{v.path} + {f.path}" for v, f in ties[:5]]
        assert got[0] == "error" and got[3] == "ambiguous", (found, preference)
        assert got[1].startswith(
            "the submission holds several equally likely shader pairs: " + "; ".join(options) + "."
        )
        assert got[2] == [c.describe() for c in found.candidates]


def test_duplicates_of_one_place_keep_the_first():
    """Two candidates at the same path and line: the one listed first is chosen, as a stable sort
    of every pair chose it."""
    a = Candidate(VERTEX, "s/x.cpp", "a", 3, "raw string", kind_rank=2)
    b = Candidate(VERTEX, "s/x.cpp", "b", 3, "string literals", kind_rank=2)
    f1 = Candidate(FRAGMENT, "s/x.cpp", "f1", 9, "raw string", kind_rank=2)
    f2 = Candidate(FRAGMENT, "s/x.cpp", "f2", 9, "raw string", kind_rank=2)
    v, f, _ = choose_pair(Found([b, a, f2, f1]))
    assert v is b and f is f2


def _many(files: int, per_file: int, unique: str | None = None) -> Found:
    cands = []
    for i in range(files):
        path = unique if (unique and i == files // 2) else f"src/f{i}.cpp"
        for j in range(per_file // 2):
            cands.append(Candidate(VERTEX, path, "", 10 * j + 1, "raw string", kind_rank=2))
            cands.append(Candidate(FRAGMENT, path, "", 10 * j + 5, "raw string", kind_rank=2))
    return Found(cands)


def test_medium_input_matches_brute_force():
    for unique in (None, "src/task3.cpp"):
        found = _many(12, 16, unique)
        (bv, bf), ties = reference_best(found, DEFAULT_PREFERENCE)
        got = outcome(found, DEFAULT_PREFERENCE)
        if ties:
            options = [f"{bv.path} + {bf.path}"] + [f"{v.path} + {f.path}" for v, f in ties[:5]]
            assert got[0] == "error" and "; ".join(options) in got[1]
        else:
            assert got[:3] == ("pair", id(bv), id(bf))


def test_large_input_is_quick(monkeypatch):
    """400 C++ files with 16 shaders each (6,400 candidates, 10 million pairs): sorting every
    pair took minutes (100 files: 21 s). The work is a few steps per candidate, not per pair."""
    from harness.submission import pairing

    calls = []
    real_bucket = pairing._bucket
    monkeypatch.setattr(pairing, "_bucket", lambda path, together: calls.append(1) or real_bucket(path, together))
    found = _many(400, 16)
    t0 = time.perf_counter()
    with pytest.raises(DiscoveryError) as e:
        choose_pair(found)
    dt = time.perf_counter() - t0
    print(f"choose_pair, 6,400 candidates, ambiguous: {dt:.2f} s")
    # the shortest names tie: f0 ... f9, each paired within its own file, listed in order
    assert e.value.reason == "ambiguous"
    assert "pairs: src/f0.cpp + src/f0.cpp; " + "; ".join(["src/f1.cpp + src/f1.cpp"] * 5) + ". " in str(e.value)
    assert len(calls) <= 4 * len(found.candidates)

    found = _many(400, 16, unique="src/task3/f.cpp")
    t0 = time.perf_counter()
    v, f, notes = choose_pair(found)
    dt = time.perf_counter() - t0
    print(f"choose_pair, 6,400 candidates, one preferred: {dt:.2f} s")
    assert v.path == f.path == "src/task3/f.cpp" and (v.first_line, f.first_line) == (1, 5)
    assert any("chosen over 3199 other candidate(s)" in n for n in notes)

    # all vertices in one file, all fragments in another: 10 million pairs of the same two files
    cands = [Candidate(VERTEX, "a/v.glsl", "", k + 1, "section") for k in range(3200)]
    cands += [Candidate(FRAGMENT, "a/f.glsl", "", k + 1, "section") for k in range(3200)]
    t0 = time.perf_counter()
    v, f, _ = choose_pair(Found(cands))
    dt = time.perf_counter() - t0
    print(f"choose_pair, 6,400 candidates in two files: {dt:.2f} s")
    assert (v.path, v.first_line, f.path, f.first_line) == ("a/v.glsl", 1, "a/f.glsl", 1)
