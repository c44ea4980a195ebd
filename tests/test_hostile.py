"""Hostile and careless input, for real: one `harness grade` of the whole corpus of
tests/hostile_corpus.py, every usage mistake on the command line, and a 200-submission batch
killed part-way and resumed.

What must hold for every input: no traceback, exit 3 only for the harness's own faults (here:
the Mesa compiler crash), every hand-in a row with its verdict and a message that says why, every
output written, and nothing written outside the output folder (inputs untouched, the scratch
folders empty afterwards).
"""

from __future__ import annotations

import csv
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hostile_all import RUNS, SUBMISSIONS, USAGE, build

pytestmark = [pytest.mark.slow, pytest.mark.permissions]

ROOT = Path(__file__).resolve().parent.parent
TIMEOUT = "20"  # seconds per submission: the endless shader hits it; 200 unnamed uniforms take about 4 s


def tree(root: Path) -> dict[str, tuple[int, int]]:
    """Every entry below root (names as bytes, so undecodable ones count) with its size and mode."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(os.fsencode(root)):
        for n in dirnames + filenames:
            p = os.path.join(dirpath, n)
            st = os.lstat(p)
            out[os.fsdecode(os.path.relpath(p, os.fsencode(root)))] = (st.st_size, st.st_mode)
    return out


def sandbox_env(base: Path) -> dict[str, str]:
    (base / "tmp").mkdir(exist_ok=True)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env.update(PYOPENGL_PLATFORM="egl", TMPDIR=str(base / "tmp"))
    return env


def grade(subs: Path, out: Path, env: dict, *extra: str, popen: bool = False):
    cmd = [
        sys.executable,
        "-m",
        "harness",
        "grade",
        str(subs),
        "--out",
        str(out),
        "--jobs",
        "2",
        "--timeout",
        TIMEOUT,
        "--no-reports",
        *extra,
    ]
    if popen:
        return subprocess.Popen(
            cmd, cwd=out.parent, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True
        )
    return subprocess.run(cmd, cwd=out.parent, env=env, capture_output=True, text=True, timeout=900)


def rows(out: Path) -> dict[str, dict]:
    with (out / "results.csv").open(encoding="utf-8", newline="") as f:
        return {r["student"]: r for r in csv.DictReader(f)}


@pytest.fixture(scope="module")
def corpus_run(tmp_path_factory):
    base = tmp_path_factory.mktemp("hostile")
    subs = build(base / "submissions")
    before = tree(subs)
    env = sandbox_env(base)
    out = base / "out"
    p = subprocess.run(
        [sys.executable, "-m", "harness", "grade", str(subs), "--out", str(out), "--jobs", "2", "--timeout", TIMEOUT],
        cwd=base,
        env=env,
        capture_output=True,
        text=True,
        timeout=900,
    )
    return {"base": base, "subs": subs, "before": before, "proc": p, "out": out, "rows": rows(out)}


def test_the_batch_finishes_without_a_traceback_and_exit_3_only_for_the_crash(corpus_run):
    p = corpus_run["proc"]
    assert "Traceback" not in p.stdout + p.stderr, p.stderr[-3000:]
    statuses = {r["status"] for r in corpus_run["rows"].values()}
    assert p.returncode == (3 if statuses & {"error", "crashed"} else 1), (p.returncode, statuses)
    assert statuses & {"error"} == set(), [s for s, r in corpus_run["rows"].items() if r["status"] == "error"]


@pytest.mark.parametrize("case", SUBMISSIONS, ids=[h.name for h in SUBMISSIONS])
def test_every_hand_in_gets_its_verdict(corpus_run, case):
    if case.student is None:  # not a submission: said, not graded
        assert case.note in corpus_run["proc"].stdout + corpus_run["proc"].stderr
        return
    row = corpus_run["rows"].get(case.student)
    assert row is not None, f"no row for {case.student}: {sorted(corpus_run['rows'])}"
    assert row["status"] == case.status, row
    said = (row["message"] + " " + row["main_diagnosis"]).lower()
    assert case.fragment.lower() in said, row


def test_every_output_is_written(corpus_run):
    out, graded = corpus_run["out"], corpus_run["rows"]
    assert len(graded) == sum(1 for h in SUBMISSIONS if h.student)
    junit = (out / "junit.xml").read_text(encoding="utf-8")
    index = (out / "index.html").read_text(encoding="utf-8")
    for student, row in graded.items():
        doc = json.loads((out / "gradescope" / student / "results.json").read_text(encoding="utf-8"))
        assert "tests" in doc and "score" in doc
        assert f'classname="{student}"' in junit or f'name="{student}"' in junit
        assert student in index
        assert row["report"] and (out / row["report"]).is_file()


def test_nothing_is_written_outside_the_output_folder(corpus_run):
    base = corpus_run["base"]
    assert tree(corpus_run["subs"]) == corpus_run["before"], "the submissions were changed"
    assert not list((base / "tmp").iterdir()), "temporary files were left behind"
    assert sorted(p.name for p in base.iterdir()) == ["out", "submissions", "tmp"]


@pytest.mark.parametrize("case", USAGE, ids=[u.name for u in USAGE])
def test_a_usage_mistake_is_exit_2_with_what_to_fix(tmp_path, case):
    argv = case.argv(tmp_path)
    before = tree(tmp_path)
    env = sandbox_env(tmp_path)
    p = subprocess.run(
        [sys.executable, "-m", "harness", *argv], cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300
    )
    assert p.returncode == 2, (p.returncode, p.stdout[-1500:], p.stderr[-1500:])
    assert "Traceback" not in p.stderr and case.fragment.lower() in p.stderr.lower(), p.stderr[-1500:]
    after = {k: v for k, v in tree(tmp_path).items() if not k.startswith("tmp")}
    new = {k for k in set(after) - set(before) if k != "o" and not k.startswith("o/")}  # grade's own --out
    assert not new, sorted(new)


@pytest.mark.parametrize("case", RUNS, ids=[r.name for r in RUNS])
def test_a_hostile_run_ends_as_it_must(tmp_path, case):
    argv = case.argv(tmp_path)
    env = sandbox_env(tmp_path)
    cmd = [sys.executable, "-m", "harness", *argv]
    if case.run is not None:
        p = case.run(tmp_path, cmd, env)
    else:
        p = subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode in case.exits, (p.returncode, p.stdout[-1500:], p.stderr[-1500:])
    assert "Traceback" not in (p.stdout or "") + (p.stderr or ""), p.stderr[-3000:]
    assert case.fragment.lower() in (p.stderr or "").lower(), p.stderr[-1500:]
    if case.verify is not None:
        case.verify(tmp_path, p)


@pytest.mark.serial
def test_two_hundred_hand_ins_killed_and_resumed_give_the_same_results(tmp_path):
    """Every kind of the corpus, copied until there are 200, graded once whole; then again,
    killed after some rows landed and resumed: results.csv is the same, row for row."""
    base = tmp_path
    one = build(base / "kinds")
    subs = base / "submissions"
    subs.mkdir()
    kinds = sorted(os.listdir(os.fsencode(one)))
    heavy = {b"endless.zip", b"crash.zip", b"cpp-many", b"zip-bomb.zip", b"many-files.zip", b"uniforms.zip"}
    light = [k for k in kinds if k not in heavy and not k.startswith(b"README") and not k.endswith(b".cpp")]
    n = 0
    for k in kinds:
        _copy(one, k, subs, k)
        n += 1
    i = 0
    while n < 200:
        k = light[i % len(light)]
        _copy(one, k, subs, b"copy%03d-" % i + k)
        n, i = n + 1, i + 1
    env = sandbox_env(base)
    whole = base / "whole"
    p = grade(subs, whole, env)
    assert p.returncode in (1, 3) and "Traceback" not in p.stderr, p.stderr[-3000:]
    expected = rows(whole)
    # every hand-in of the corpus is a row (however many entries make one), and so is most of
    # the filling: a copy of one loose file of a pair is a hand-in with one shader, itself a row
    assert len(expected) >= sum(1 for h in SUBMISSIONS if h.student) + i // 2, len(expected)

    killed = base / "killed"
    proc = grade(subs, killed, env, popen=True)
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.5)
        if (killed / "results.sqlite").exists() and _stored(killed) >= 40:
            break
    assert proc.poll() is None, "the batch finished before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait(timeout=30)
    p = grade(subs, killed, env, "--resume")
    assert p.returncode in (1, 3) and "Traceback" not in p.stderr, p.stderr[-3000:]
    resumed = rows(killed)
    assert set(resumed) == set(expected)
    for student, row in expected.items():
        other = resumed[student]
        same = {k: v for k, v in row.items() if k != "source"}
        assert {k: v for k, v in other.items() if k != "source"} == same, student


def _copy(src_root: Path, name: bytes, dst_root: Path, new: bytes) -> None:
    src = os.path.join(os.fsencode(src_root), name)
    dst = os.path.join(os.fsencode(dst_root), new)
    if os.path.islink(src):
        os.symlink(os.readlink(src), dst)
    elif os.path.isdir(src):
        shutil.copytree(src, dst, symlinks=True, copy_function=_copy_file)
    else:
        _copy_file(src, dst)


def _copy_file(src, dst) -> None:
    if stat.S_ISFIFO(os.lstat(src).st_mode):  # copying would block on it: make another
        os.mkfifo(dst)
    else:
        shutil.copy2(src, dst)


def _stored(out: Path) -> int:
    import sqlite3

    try:
        db = sqlite3.connect(out / "results.sqlite", timeout=1)
        try:
            return db.execute("SELECT COUNT(*) FROM submissions").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return 0
