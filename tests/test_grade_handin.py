"""`harness grade SUBMISSIONS --framework DIR` (issue 23): a class of hand-ins, each built and run
in its own grading child and sandbox; every output written, nothing outside the output folder,
resumable (the framework's and the native code's hashes in the options hash)."""

from __future__ import annotations

import csv
import json
import os
import shutil
from pathlib import Path

import pytest
from handin_cli import HANDINS, LABELS, framework_args, harness
from host_helpers import needs_bwrap, needs_framework

from harness.batch.run import options_hash

CLASS = ("correct-files", "cross-swapped", "does-not-build", "escapes")


def _tree(top: Path) -> dict[str, int]:
    return {str(p.relative_to(top)): p.stat().st_size for p in top.rglob("*") if p.is_file()}


@pytest.mark.slow
@needs_framework
@needs_bwrap
def test_class_of_four_every_output_isolated_and_resumable(tmp_path):
    subs = tmp_path / "subs"
    for name in CLASS:
        shutil.copytree(HANDINS / name, subs / name)
    before = _tree(tmp_path)
    home_pwned = Path(os.path.expanduser("~/pwned"))
    out = tmp_path / "out"
    p = harness("grade", subs, "--out", out, "--jobs", "2", *framework_args())
    assert p.returncode == 1, p.stderr  # some failed
    assert "Traceback" not in p.stderr
    # nothing outside the output folder: the submissions untouched, the escape's files nowhere
    assert _tree(tmp_path) == before | {k: v for k, v in _tree(tmp_path).items() if k.startswith("out/")}
    for where in LABELS["escapes"]["must_not_exist"]:
        path = Path(where.replace("<rtg>", str(subs / "escapes" / "rtg")).replace("~", str(Path.home())))
        assert not path.exists(), where
    assert not home_pwned.exists() and not (out / ".work").exists()
    rows = {r["student"]: r for r in csv.DictReader((out / "results.csv").open(encoding="utf-8"))}
    assert set(rows) == set(CLASS)
    assert rows["correct-files"]["status"] == "passed" and rows["correct-files"]["score"] == "20"
    assert rows["escapes"]["status"] == "passed"  # its escape attempts failed; its cube is drawn
    assert rows["cross-swapped"]["status"] == "failed" and "cross-swapped" in rows["cross-swapped"]["main_diagnosis"]
    assert rows["does-not-build"]["main_diagnosis"] == "cpp-build-error"
    for name in CLASS:
        doc = json.loads((out / "gradescope" / name / "results.json").read_text(encoding="utf-8"))
        assert doc["tests"] and "score" in doc
        assert (out / "students" / name / "index.html").is_file()
    assert (out / "junit.xml").is_file() and (out / "index.html").is_file()
    # the escape attempt is reported: each try in the program's own words, in the result; the writes
    # outside its tree meet a read-only root, the connection its own empty network (/tmp/pwned
    # "succeeds" in the sandbox's private /tmp, thrown away: asserted absent above)
    again = harness("check", subs / "escapes", *framework_args(), "--json")
    said = json.loads(again.stdout)["stages"]["handin"]["run"]["stderr"]
    assert "write ../pwned: Read-only file system" in said
    assert "connect 127.0.0.1:47823: Connection refused" in said
    stored = {n: json.loads((out / "gradescope" / n / "results.json").read_text(encoding="utf-8")) for n in CLASS}
    p = harness("grade", subs, "--out", out, "--jobs", "2", *framework_args(), "--resume")
    assert p.returncode == 1, p.stderr
    assert p.stdout.count("(kept)") == len(CLASS), p.stdout
    for n in CLASS:
        assert json.loads((out / "gradescope" / n / "results.json").read_text(encoding="utf-8")) == stored[n]


def test_options_hash_learns_the_framework_and_the_native_code():
    plain = {"memory_limit": 1, "preference": ["task3"]}
    handin = {**plain, "framework": "/fw", "framework_hash": "a" * 64, "native_hash": "b" * 16, "sandbox": "bwrap"}
    assert options_hash(plain, 60) == options_hash({**plain, "framework": None}, 60)  # as before without one
    assert options_hash(handin, 60) != options_hash(plain, 60)
    assert options_hash({**handin, "framework_hash": "c" * 64}, 60) != options_hash(handin, 60)
    assert options_hash({**handin, "native_hash": "d" * 16}, 60) != options_hash(handin, 60)
    assert options_hash({**handin, "framework": "/elsewhere"}, 60) == options_hash(handin, 60)  # content, not path
