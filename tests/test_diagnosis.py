"""The image diagnosis's lighting bases that need no student, made once per machine: kept in
the reference cache."""

from __future__ import annotations

import numpy as np
import pytest

from harness.judge.diagnosis import Diagnoser, Given


def _same(a, b) -> None:
    assert a.bases.keys() == b.bases.keys()
    for key in a.bases:
        for x, y in zip(a.bases[key], b.bases[key], strict=True):
            np.testing.assert_array_equal(x, y)
    for field in ("flat", "position", "normal"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))


def _unnormalized(d: Diagnoser) -> Given:
    return Given(("unnormalized",), d.buffers, "world_normal", 1.0, False, shared=True)


def _no_render(case):
    raise AssertionError("the kept bases were not read: a case was rendered")


@pytest.mark.parametrize("under", ["plain", "shared given"])
def test_the_bases_are_kept_and_read_back_the_same(tmp_path, monkeypatch, renderer, suite, under):
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path))
    first = Diagnoser(renderer, suite)
    given = None if under == "plain" else _unnormalized(first)
    key = None if given is None else given.key
    made = {c.id: first._bases(c, given) for c in first.cases}
    first._keep(key)  # as lighting() does after its cases
    kept = list((tmp_path / "diagnosis").glob("bases-*.pickle"))
    assert len(kept) == 1 and kept[0] == first._kept_path(key)

    second = Diagnoser(renderer, suite)
    monkeypatch.setattr(second, "buffers", _no_render)
    given2 = None if under == "plain" else _unnormalized(second)
    for c in second.cases:
        _same(second._bases(c, given2), made[c.id])

    kept[0].write_bytes(b"not a pickle")  # damaged: made again, not an error
    third = Diagnoser(renderer, suite)
    given3 = None if under == "plain" else _unnormalized(third)
    _same(third._bases(third.cases[0], given3), made[third.cases[0].id])


def test_kept_bases_are_keyed_by_driver_cases_and_given(tmp_path, monkeypatch, renderer, suite):
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path))
    d = Diagnoser(renderer, suite)
    paths = {d._kept_path(None), d._kept_path(("unnormalized",))}
    other = Diagnoser(renderer, suite)
    monkeypatch.setattr(other, "renderer", type("R", (), {"renderer": "another driver"})())
    paths.add(other._kept_path(None))
    fewer = Diagnoser(renderer, suite)
    fewer.cases = fewer.cases[1:]
    paths.add(fewer._kept_path(None))
    assert len(paths) == 4


def test_bases_from_failed_renders_are_not_kept(tmp_path, monkeypatch, renderer, suite):
    """A render that drew nothing (say, a program made while another context was current)
    must not be kept for every later process to trust."""
    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path))
    d = Diagnoser(renderer, suite)
    real = d.buffers

    def blank(case):
        out = real(case)
        out["coverage"] = np.zeros_like(out["coverage"])
        return out

    monkeypatch.setattr(d, "buffers", blank)
    for c in d.cases:
        d._bases(c)
    d._keep(None)
    assert not list(tmp_path.rglob("bases-*.pickle"))


def test_a_diagnosis_keeps_what_it_made(tmp_path, monkeypatch, checker, suite):
    """The unexplained mutant's diagnosis fits under the plain and the unnormalized bases: both
    are kept, and a fresh process's diagnosis of it renders no buffer."""
    from helpers import SHADERS, pair

    from harness.judge.checker import Checker

    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path))
    fresh = Checker(suite, checker.renderer)
    first = fresh.check(*pair(SHADERS / "mutants" / "unexplained"))
    assert len(list((tmp_path / "diagnosis").glob("bases-*.pickle"))) == 2
    again = Checker(suite, checker.renderer)
    monkeypatch.setattr(again.diagnoser, "buffers", _no_render)
    second = again.check(*pair(SHADERS / "mutants" / "unexplained"))
    assert [c.diagnosis.code for c in second.checks if c.diagnosis] == [
        c.diagnosis.code for c in first.checks if c.diagnosis
    ]
    assert second.score == first.score


def test_only_the_newest_bases_files_stay(tmp_path, monkeypatch, renderer, suite):
    import os

    from harness.judge import diagnosis

    monkeypatch.setenv("HARNESS_CACHE_DIR", str(tmp_path))
    folder = tmp_path / "diagnosis"
    folder.mkdir()
    for i in range(diagnosis._KEPT_FILES + 2):  # an older harness's files
        old = folder / f"bases-old{i}.pickle"
        old.write_bytes(b"x")
        os.utime(old, (1000 + i, 1000 + i))
    d = Diagnoser(renderer, suite)
    d._bases(d.cases[0])
    d._keep(None)
    left = sorted(q.name for q in folder.iterdir())
    assert len(left) == diagnosis._KEPT_FILES and d._kept_path(None).name in left
    assert "bases-old0.pickle" not in left and "bases-old1.pickle" not in left
