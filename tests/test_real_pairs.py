"""The real corpus (issue 25, item 10): 34 vertex+fragment pairs from public course and student
repositories (tests/real_pairs/, provenance in each SOURCE.toml and README.md), each labelled check
by check as a TA grades it (tests/real_pairs/LABELS.toml, made by reading the code before the
harness was run). The installed check grades every pair the way tests/test_check.py grades the
compound pairs (the session's Checker, with the pair's bindings.toml where a TA would write one),
and the test prints the agreement: per pair the checks that agree and the harness's total beside
the TA's, and overall the checks that agree, the pairs off by more than one point and the false
passes (checks labelled fail that the harness passes).

Every label is asserted: a check the harness judges otherwise than its label must be listed in
tests/real_pairs/DISAGREEMENTS.toml (pair, check, label, harness, why), and the set of
disagreements must be exactly that list. So a fix elsewhere that makes the harness agree with a
label fails this test until its entry is removed from DISAGREEMENTS.toml (the list is what
remains to be fixed, and it may only shrink by a fix); no false pass may exist outside the list.
"""

from __future__ import annotations

import re
import tomllib
from pathlib import Path

import pytest

from harness.submission.source import ShaderSource

CORPUS = Path(__file__).resolve().parent / "real_pairs"
CHECKS = ("builds", "transform", "normals", "lambert", "point-light", "model-matrix", "radiometry")
VALUES = ("pass", "fail", "not-assessed")
PAIRS = [n for n in (CORPUS / "COLLECTED").read_text(encoding="utf-8").split() if n]


def _toml(name: str) -> dict:
    return tomllib.loads((CORPUS / name).read_text(encoding="utf-8"))


def pair_sources(folder: Path) -> tuple[ShaderSource, ShaderSource]:
    """The pair's two stages as its SOURCE.toml names them (the file names are the repository's own)."""
    src = tomllib.loads((folder / "SOURCE.toml").read_text(encoding="utf-8"))
    return (
        ShaderSource.from_file(folder / src["vertex"]["file"]),
        ShaderSource.from_file(folder / src["fragment"]["file"]),
    )


def pair_bindings(folder: Path) -> dict[str, str] | None:
    """The pair's bindings file, read as `check --bindings` reads it, or None."""
    from harness.program.binding import load_bindings_file

    path = folder / "bindings.toml"
    return load_bindings_file(path) if path.is_file() else None


def verdicts(result) -> dict[str, str]:
    """Check id -> pass / fail / not-assessed, as benchmarks/compound.py reads a result."""
    return {c.id: "not-assessed" if not c.assessed else "pass" if c.passed else "fail" for c in result.checks}


@pytest.fixture(scope="module")
def graded(checker):
    """pair -> (CheckResult, verdicts): each pair checked once."""
    out = {}
    for name in PAIRS:
        folder = CORPUS / name
        result = checker.check(*pair_sources(folder), bindings=pair_bindings(folder))
        out[name] = (result, verdicts(result))
    return out


def test_every_pair_names_its_source():
    """Provenance: repository, a 40-hex commit and a path for each stage, the files as stored."""
    assert len(PAIRS) >= 30 and len(set(PAIRS)) == len(PAIRS)
    assert sorted(PAIRS) == sorted(p.name for p in CORPUS.iterdir() if p.is_dir())
    repos = {}
    for name in PAIRS:
        src = _toml(f"{name}/SOURCE.toml")
        assert src["repository"].startswith("https://github.com/"), name
        assert src["what"] and src["course"], name
        for stage in ("vertex", "fragment"):
            entry = src[stage]
            assert re.fullmatch(r"[0-9a-f]{40}", entry["commit"]), (name, stage)
            assert entry["path"] and (CORPUS / name / entry["file"]).is_file(), (name, stage)
        repos.setdefault(src["repository"], []).append(name)
    assert max(len(v) for v in repos.values()) <= 4, repos  # no more than 4 pairs from one repository
    assert len(repos) >= 20


def test_every_pair_is_labelled_check_by_check():
    labels = _toml("LABELS.toml")
    points = {c["id"]: c["points"] for c in tomllib.loads(_rubric_text())["check"]}
    assert set(points) == set(CHECKS)
    assert sorted(labels) == sorted(PAIRS)
    for name, lab in labels.items():
        assert all(lab[c] in VALUES for c in CHECKS), name
        assert set(lab) <= set(CHECKS) | {"total", "why"}, name
        for c in CHECKS:  # every fail says why
            assert lab[c] != "fail" or lab.get("why", {}).get(c), (name, c)
        assert lab["total"] == sum(points[c] for c in CHECKS if lab[c] == "pass"), name


def _rubric_text() -> str:
    return (Path(__file__).resolve().parent.parent / "reference_scenes" / "rubric.toml").read_text(encoding="utf-8")


def agreement_table(labels: dict, graded: dict) -> tuple[str, set, set, int]:
    """The printed table, the disagreements {(pair, check, label, harness)}, the false passes and
    the number of pairs whose totals differ by more than one point."""
    rows, found, false_passes, off = [], set(), set(), 0
    agree_all = 0
    width = max(len(n) for n in labels)
    rows.append(f"{'pair':<{width}}  agree  harness  TA  disagreeing checks (label->harness)")
    for name in sorted(labels):
        lab = labels[name]
        result, got = graded[name]
        bad = [(c, lab[c], got.get(c, "missing")) for c in CHECKS if got.get(c, "missing") != lab[c]]
        for c, want, have in bad:
            found.add((name, c, want, have))
            if want == "fail" and have == "pass":
                false_passes.add((name, c))
        agree = len(CHECKS) - len(bad)
        agree_all += agree
        diff = abs(result.score - lab["total"])
        off += diff > 1
        shown = ", ".join(f"{c} {w}->{h}" for c, w, h in bad) or "-"
        rows.append(f"{name:<{width}}  {agree}/{len(CHECKS)}    {result.score:5.1f}  {lab['total']:>2}  {shown}")
    total = len(CHECKS) * len(labels)
    rows.append(
        f"checks agreeing: {agree_all}/{total}; pairs off by more than one point: {off}/{len(labels)}; "
        f"false passes: {len(false_passes)}"
    )
    return "\n".join(rows), found, false_passes, off


def test_every_label_is_judged_as_labelled_or_listed(graded):
    """The harness agrees with every TA label except the listed disagreements, and the listed ones
    are exactly those it gets wrong today (see the module docstring)."""
    labels = _toml("LABELS.toml")
    listed_doc = _toml("DISAGREEMENTS.toml").get("disagreement", [])
    listed = {(d["pair"], d["check"], d["label"], d["harness"]) for d in listed_doc}
    assert len(listed) == len(listed_doc), "a disagreement is listed twice"
    for d in listed_doc:
        assert d["why"] and d["label"] == labels[d["pair"]][d["check"]], d
    table, found, false_passes, _ = agreement_table(labels, graded)
    print("\n" + table)
    for name, (result, _) in graded.items():  # a harness failure is never a verdict
        assert str(result.status) != "error" or any(p == name for p, *_ in listed), (name, result.errors)
    outside = {fp for fp in false_passes if not any(fp == (p, c) for p, c, *_ in listed)}
    assert not outside, f"false passes outside DISAGREEMENTS.toml: {sorted(outside)}"
    assert found == listed, (
        f"newly disagreeing: {sorted(found - listed)}; no longer disagreeing (remove from "
        f"DISAGREEMENTS.toml): {sorted(listed - found)}"
    )
