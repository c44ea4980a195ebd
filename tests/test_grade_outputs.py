"""`harness grade` loses nothing: hostile names, unreadable files, concurrent runs, --resume's
options, and outputs built from the whole store (issue 14, items 1-6).

Grading is done by a stand-in checker (``fake_grading.FakeChecker``) in the real isolated
children, so each batch takes a second or two: the batch's own machinery is what is tested.
Command-line behaviour is tested through ``harness.cli.main`` in this process, with the
stand-in put into the task options.
"""

from __future__ import annotations

import builtins
import csv
import errno
import json
import os
import subprocess
import sys
import time
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

import pytest
from helpers import NO_PERMISSIONS, PERMISSIONS_APPLY

from harness.batch.options import BatchOptions
from harness.batch.run import grade_batch, options_hash
from harness.batch.store import Store
from harness.batch.submissions import find_submissions, student_id
from harness.cli import main
from harness.errors import UsageError
from harness.status import Status

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
CHECKER = "fake_grading:FakeChecker"
FAKE = """
import json, re, time
from harness.result import CheckResult

class FakeChecker:
    def __init__(self, suite):
        self.suite = suite

    def check(self, vertex, fragment, bindings=None, keep_images=False, class_bindings=False):
        m = re.search(r"WORK ([0-9.]+)", fragment.text)
        if m:  # a check that takes this many seconds of CPU, as a heavy shader's (a time-out counts CPU)
            end = time.process_time() + float(m.group(1))
            while time.process_time() < end:
                pass
        ok = "WRONG" not in fragment.text
        r = CheckResult(
            passed=ok,
            status="passed" if ok else "failed",
            score=20.0 if ok else 5.0,
            max_score=20.0,
            sources={"vertex": vertex.path, "fragment": fragment.path},
        )
        r.interpretation["bindings"] = json.dumps(bindings, sort_keys=True)
        return r
"""
VERT = "#version 330 core\nin vec3 p;\nvoid main() { gl_Position = vec4(p, 1.0); }\n"


def frag(marker: str = "ok") -> str:
    return f"#version 330 core\n// {marker}\nout vec4 c;\nvoid main() {{ c = vec4(1.0); }}\n"


@pytest.fixture
def fake(tmp_path, monkeypatch):
    """The stand-in checker, for grade_batch and for `harness grade` run in this process."""
    mod = tmp_path / "fakemod"
    mod.mkdir()
    (mod / "fake_grading.py").write_text(FAKE)
    monkeypatch.setenv("PYTHONPATH", str(mod))
    original = BatchOptions.task_options

    def task_options(self, scratch):
        opts = original(self, scratch)
        opts["checker"] = opts.get("checker") or CHECKER
        return opts

    monkeypatch.setattr(BatchOptions, "task_options", task_options)


def student(root: Path, name: str | bytes, marker: str = "ok") -> Path:
    """A folder submission a.vert + a.frag (``name`` may be bytes: a non-UTF-8 name)."""
    d = Path(os.fsdecode(os.path.join(os.fsencode(root), os.fsencode(name))))
    d.mkdir(parents=True)
    (d / "a.vert").write_text(VERT)
    (d / "a.frag").write_text(frag(marker))
    return d


def student_zip(path: Path, marker: str = "ok") -> Path:
    with zipfile.ZipFile(path, "w") as zf:
        zf.writestr("a.vert", VERT)
        zf.writestr("a.frag", frag(marker))
    return path


def grade(root: Path, out: Path, **kw):
    kw.setdefault("timeout", 30)
    return {o.student: o for o in grade_batch(find_submissions(root), BatchOptions(out_dir=out, **kw))}


def cli(capsys, *args) -> tuple[int, str, str]:
    rc = main(["grade", *map(str, args)])
    c = capsys.readouterr()
    return rc, c.out, c.err


def csv_rows(out: Path) -> dict[str, dict]:
    with open(out / "results.csv", newline="", encoding="utf-8") as f:
        return {r["student"]: r for r in csv.DictReader(f)}


def junit_names(out: Path) -> list[str]:
    return sorted(tc.get("name") or "" for tc in ET.parse(out / "junit.xml").iter("testcase"))


def junit_classnames(out: Path) -> set[str]:
    return {tc.get("classname") or "" for tc in ET.parse(out / "junit.xml").iter("testcase")}


# ---------------------------------------------------------------- 1. names the harness uses


def test_students_named_like_the_harness_outputs(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    names = ["results.csv", "index.html", "gradescope", "index-assets", "students", "alice"]
    for n in names:
        student(subs, n)
    student_zip(subs / "junit.xml.zip")
    ids = sorted(names + ["junit.xml"])
    out = tmp_path / "out"
    rc, stdout, err = cli(capsys, subs, "--out", out)
    assert rc == 0, stdout + err
    # the harness's own files are files, its folders hold only its own things
    for f in ("results.csv", "junit.xml", "index.html", "results.sqlite"):
        assert (out / f).is_file(), f
    assert set(os.listdir(out)) <= {
        "results.csv",
        "junit.xml",
        "index.html",
        "index-assets",
        "results.sqlite",
        "results.sqlite-wal",
        "results.sqlite-shm",
        "students",
        "gradescope",
        ".lock",
    }, os.listdir(out)
    assert set(os.listdir(out / "index-assets")) <= {"sort.js", "histogram.svg", "check-failures.svg"}
    assert sorted(os.listdir(out / "gradescope")) == ids
    assert sorted(os.listdir(out / "students")) == ids
    table = csv_rows(out)
    assert sorted(table) == ids
    index = (out / "index.html").read_text(encoding="utf-8")
    for i in ids:
        assert table[i]["status"] == "passed"
        assert table[i]["report"] == f"students/{i}/index.html"
        assert (out / "students" / i / "index.html").is_file(), i
        assert json.loads((out / "gradescope" / i / "results.json").read_text())["score"] == 20
        assert f'href="students/{i}/index.html"' in index, i
    assert len(junit_names(out)) + len(junit_classnames(out)) >= len(ids)


# ---------------------------------------------------------------- 2. unreadable files


def _unreadable(monkeypatch, target: Path) -> None:
    """Opening ``target`` fails with EACCES in this process (the tests run as root, where chmod
    000 does not stop a read); the grading children, which are not patched, could read it."""
    real_open, real_os_open = builtins.open, os.open

    def denied(path) -> bool:
        try:
            return os.path.abspath(os.fsdecode(path)) == str(target)
        except TypeError:  # a file descriptor
            return False

    def fake_open(file, *a, **k):
        if denied(file):
            raise PermissionError(errno.EACCES, "Permission denied", str(file))
        return real_open(file, *a, **k)

    def fake_os_open(path, *a, **k):
        if denied(path):
            raise PermissionError(errno.EACCES, "Permission denied", str(path))
        return real_os_open(path, *a, **k)

    monkeypatch.setattr(builtins, "open", fake_open)
    monkeypatch.setattr(os, "open", fake_os_open)


@pytest.mark.parametrize("which", ["bob.zip", "carol/a.frag"])
def test_an_unreadable_file_fails_that_student_only(fake, tmp_path, monkeypatch, which):
    subs = tmp_path / "subs"
    student(subs, "alice")
    student_zip(subs / "bob.zip")
    student(subs, "carol")
    student(subs, "dave")
    _unreadable(monkeypatch, subs / which)
    got = grade(subs, tmp_path / "out")
    assert sorted(got) == ["alice", "bob", "carol", "dave"]
    owner = which.split("/")[0].removesuffix(".zip")
    for s, o in got.items():
        if s != owner:
            assert o.row.status == "passed", (s, o.row.result.get("errors"))
    row = got[owner].row
    err = row.result["errors"][0]
    assert row.status == "failed" and err["kind"] == "discovery", row.result["errors"]
    assert f"{which} cannot be read: Permission denied" in err["message"], err["message"]
    assert not Status.of(row.status).harness_fault  # the student's to fix


@pytest.mark.permissions
@pytest.mark.skipif(not PERMISSIONS_APPLY, reason=NO_PERMISSIONS)
def test_a_chmod_000_zip_fails_that_student_only(fake, tmp_path):
    subs = tmp_path / "subs"
    student(subs, "alice")
    student_zip(subs / "bob.zip").chmod(0)
    got = grade(subs, tmp_path / "out")
    assert got["alice"].row.status == "passed"
    assert "bob.zip cannot be read: Permission denied" in got["bob"].row.result["errors"][0]["message"]


# ---------------------------------------------------------------- 3. names that are not UTF-8


def test_a_folder_name_that_is_not_utf8(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    student(subs, "alice")
    student(subs, b"caf\xff\xfe")  # a folder name no UTF-8 decoder reads
    bob = subs / "bob"
    bob.mkdir()
    (bob / "a.vert").write_text(VERT)
    with open(os.path.join(os.fsencode(bob), b"\xfeshader.frag"), "w") as f:  # a file inside, too
        f.write(frag())
    out = tmp_path / "out"
    rc, stdout, err = cli(capsys, subs, "--out", out)
    assert rc == 0, stdout + err
    table = csv_rows(out)  # read as UTF-8: the escaped form
    caf = student_id(os.fsdecode(b"caf\xff\xfe"))  # the safe form and a hash of the bytes
    assert caf.startswith("caf~") and len(caf) == len("caf~") + 10, caf
    assert sorted(table) == ["alice", "bob", caf], table
    assert table[caf]["source"].endswith("subs/caf\\xff\\xfe"), table[caf]["source"]
    assert all(r["status"] == "passed" for r in table.values())
    with Store(out) as st:
        assert st.get(caf).source == table[caf]["source"]
        assert "\\xfeshader.frag" in json.dumps(st.get("bob").result)
    for s in table:
        assert (out / "gradescope" / s / "results.json").is_file()
        assert (out / "students" / s / "index.html").is_file()
    assert f"{caf} " in stdout and "3 submissions: 3 passed" in stdout


# ---------------------------------------------------------------- 4. two runs on one --out


def _hold_lock(out: Path, seconds: float | None = None) -> subprocess.Popen:
    """Another `grade` run's hold on ``out`` (the harness's own lock), until its stdin closes
    (or ``seconds`` pass)."""
    code = (
        "import sys, time\n"
        "from harness.batch.run import lock_output\n"
        "with lock_output(sys.argv[1]):\n"
        "    print('locked', flush=True)\n"
        "    time.sleep(float(sys.argv[2])) if len(sys.argv) > 2 else sys.stdin.read()\n"
    )
    args = [sys.executable, "-c", code, str(out)] + ([str(seconds)] if seconds else [])
    p = subprocess.Popen(args, cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "locked"
    return p


def test_a_second_run_on_the_same_out_refuses(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    student(subs, "alice")
    out = tmp_path / "out"
    other = _hold_lock(out)
    try:
        t0 = time.monotonic()
        rc, stdout, err = cli(capsys, subs, "--out", out)
        assert rc == 2 and time.monotonic() - t0 < 20, stdout + err
        assert str(out) in err and f"pid {other.pid}" in err and "--wait" in err, err
        assert not (out / "results.csv").exists() and not (out / "results.sqlite").exists()
        with pytest.raises(UsageError, match=f"pid {other.pid}"):
            grade(subs, out)
    finally:
        other.stdin.close()
        other.wait(timeout=30)
    rc, stdout, err = cli(capsys, subs, "--out", out)
    assert rc == 0, stdout + err


def test_wait_for_the_other_run(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    student(subs, "alice")
    out = tmp_path / "out"
    other = _hold_lock(out, seconds=1.5)
    t0 = time.monotonic()
    rc, stdout, err = cli(capsys, subs, "--out", out, "--wait")
    assert rc == 0 and time.monotonic() - t0 >= 1.0, stdout + err
    assert f"pid {other.pid}" in err and "waiting" in err, err
    other.wait(timeout=30)


def test_each_run_has_its_own_scratch(fake, tmp_path):
    subs = tmp_path / "subs"
    student(subs, "alice")
    student(subs, "bob")
    out = tmp_path / "out"
    foreign = out / ".work" / f"{os.getppid()}-other-run"  # a live process's scratch
    foreign.mkdir(parents=True)
    (foreign / "worker-0.log").write_text("the other run's log")
    seen: list[list[str]] = []
    grade_batch(
        find_submissions(subs),
        BatchOptions(out_dir=out, timeout=30),
        on_done=lambda o: seen.append(sorted(os.listdir(out / ".work"))),
    )
    assert (foreign / "worker-0.log").read_text() == "the other run's log"
    mine = {n for names in seen for n in names if n.startswith(f"{os.getpid()}-")}
    assert len(mine) == 1, seen
    assert sorted(os.listdir(out / ".work")) == [foreign.name]  # mine is gone, theirs is kept


# ---------------------------------------------------------------- 5. what --resume compares


def test_resume_regrades_when_the_timeout_changes(fake, tmp_path):
    subs = tmp_path / "subs"
    student(subs, "alice", "WORK 1.5")
    student(subs, "bob")
    out = tmp_path / "out"
    got = grade(subs, out, timeout=30)
    assert got["alice"].row.status == "passed"
    got = grade(subs, out, timeout=0.5, resume=True)
    assert not got["alice"].reused and got["alice"].row.status == "timeout"
    assert not got["bob"].reused  # a changed limit can change any result
    got = grade(subs, out, timeout=30, resume=True)
    assert not got["alice"].reused and got["alice"].row.status == "passed"
    assert got["bob"].reused is False  # graded with 0.5 s before: regraded with 30 s
    got = grade(subs, out, timeout=30, resume=True)
    assert got["alice"].reused and got["bob"].reused
    got = grade(subs, out, timeout=30, memory_limit=3 * 2**30, resume=True)
    assert not got["alice"].reused and not got["bob"].reused


def test_resume_regrades_a_timeout_and_a_crash_with_the_same_options(tmp_path):
    """The status policy: harness problems and time-outs are graded again by --resume."""
    key = ("h", "v", "s", "o")
    with Store(tmp_path) as st:
        for status in ("timeout", "crashed", "error", "passed", "failed"):
            st.put(status, "x", *key, {"status": status, "passed": status == "passed"}, [], {}, None)
        assert {s: st.is_current(s, *key) is not None for s in ("timeout", "crashed", "error", "passed", "failed")} == {
            "timeout": False,
            "crashed": False,
            "error": False,
            "passed": True,
            "failed": True,
        }


def test_the_options_hash_covers_every_option_that_changes_a_result(tmp_path):
    inc = tmp_path / "inc"
    inc.mkdir()
    (inc / "common.glsl").write_text("float f();\n")

    def h(timeout: float = 60.0, **kw) -> str:
        kw.setdefault("include_dirs", [str(inc)])
        return options_hash(BatchOptions(out_dir=tmp_path / "out", **kw).task_options(None), timeout)

    from harness.submission.unpack import Limits

    base = h()
    assert h() == base
    variants = {
        "timeout": h(timeout=30.0),
        "memory_limit": h(memory_limit=2 * 2**30),
        "bindings": h(bindings={"uObj": "model"}),
        "preference": h(preference=("task4",)),
        "max_source": h(max_source=1000),
        "limits": h(limits=Limits(max_files=10)),
        "checker": h(checker="other:Checker"),
        "include_dirs": h(include_dirs=[]),
    }
    (inc / "common.glsl").write_text("float g();\n")
    variants["include file content"] = h()
    for name, value in variants.items():
        assert value != base, name
    assert len(set(variants.values())) == len(variants)


def test_bindings_reach_the_checker_and_the_hash(fake, tmp_path):
    subs = tmp_path / "subs"
    student(subs, "alice")
    out = tmp_path / "out"
    got = grade(subs, out, bindings={"matA": "model", "matB": "view", "matC": "projection"})
    seen = json.loads(got["alice"].row.result["interpretation"]["bindings"])
    assert seen == {"matA": "model", "matB": "view", "matC": "projection"}
    got = grade(subs, out, bindings={"matA": "view", "matB": "model", "matC": "projection"}, resume=True)
    assert not got["alice"].reused
    assert json.loads(got["alice"].row.result["interpretation"]["bindings"])["matA"] == "view"


def test_grade_bindings_option(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    student(subs, "alice")
    bindings = tmp_path / "class.toml"
    bindings.write_text('[bindings]\nmatA = "model"\nmatB = "view"\nmatC = "projection"\n')
    out = tmp_path / "out"
    rc, stdout, err = cli(capsys, subs, "--out", out, "--bindings", bindings)
    assert rc == 0, stdout + err
    with Store(out) as st:
        seen = json.loads(st.get("alice").result["interpretation"]["bindings"])
    assert seen == {"matA": "model", "matB": "view", "matC": "projection"}
    rc, stdout, err = cli(capsys, subs, "--out", tmp_path / "out2", "--bindings", tmp_path / "missing.toml")
    assert rc == 2 and "missing.toml" in err and not (tmp_path / "out2").exists(), err


# ---------------------------------------------------------------- 6. the whole class, every entry


def test_a_subset_graded_into_the_same_out_keeps_the_class(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    student(subs, "alice")
    student(subs, "bob")
    student(subs, "carol", "WRONG")
    out = tmp_path / "out"
    rc, stdout, err = cli(capsys, subs, "--out", out)
    assert rc == 1, stdout + err
    before = csv_rows(out)
    late = tmp_path / "late"
    student(late, "dave")
    rc, stdout, err = cli(capsys, late, "--out", out)
    assert rc == 0, stdout + err  # this run's hand-ins decide the exit status
    table = csv_rows(out)
    assert sorted(table) == ["alice", "bob", "carol", "dave"]
    for s in ("alice", "bob", "carol"):
        assert table[s] == before[s], s  # kept as they were
    assert table["dave"]["status"] == "passed" and table["carol"]["status"] == "failed"
    assert len(ET.parse(out / "junit.xml").getroot().findall(".//testsuite")) >= 1
    junit = (out / "junit.xml").read_text(encoding="utf-8")
    assert all(s in junit for s in table)
    assert sorted(os.listdir(out / "gradescope")) == sorted(table)
    index = (out / "index.html").read_text(encoding="utf-8")
    assert all(f"students/{s}/index.html" in index for s in table)
    assert "1 submissions: 1 passed" in stdout and "3 other students" in stdout, stdout


def test_every_entry_gets_a_row_or_a_note(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    student(subs, "alice")
    (subs / "README.txt").write_text("hand in by Friday")
    (subs / "grades.docx").write_bytes(b"PK\x03\x04 not really")
    (subs / "main.cpp").write_text("int main() { return 0; }\n")
    (subs / ".DS_Store").write_bytes(b"\0\0")
    rc, stdout, err = cli(capsys, subs, "--out", tmp_path / "out")
    table = csv_rows(tmp_path / "out")
    assert "skipped README.txt: not a submission" in err, err
    assert "skipped grades.docx: not a submission" in err, err
    assert "skipped .DS_Store" in err, err
    assert "skipped main.cpp: a C++ file on its own is not a submission" in err, err
    assert sorted(table) == ["alice"] and rc == 0


def test_out_inside_a_students_folder_is_refused(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    student(subs, "alice")
    student(subs, "bob")
    out = subs / "alice" / "graded"
    rc, stdout, err = cli(capsys, subs, "--out", out)
    assert rc == 2 and "alice" in err and "--out" in err, stdout + err
    assert not out.exists()
    rc, stdout, err = cli(capsys, subs, "--out", subs)
    assert rc == 2 and "--out" in err, stdout + err


def test_an_output_folder_is_never_a_student(fake, tmp_path, capsys):
    subs = tmp_path / "subs"
    student(subs, "alice")
    for _ in range(2):  # OUT is (from the second run on, once it exists) an entry of SUBMISSIONS
        rc, stdout, err = cli(capsys, subs, "--out", subs / "graded")
        assert rc == 0, stdout + err
        assert sorted(csv_rows(subs / "graded")) == ["alice"]
    assert "skipped graded: the output folder" in err, err
    report = subs / "checked"  # `harness check --report` writes a marked folder
    report.mkdir()
    (report / ".shader-harness-report").write_text("")
    (report / "a.vert").write_text(VERT)
    rc, stdout, err = cli(capsys, subs, "--out", tmp_path / "elsewhere")  # the earlier OUT is no student
    assert rc == 0, stdout + err
    assert sorted(csv_rows(tmp_path / "elsewhere")) == ["alice"]
    assert "skipped graded" in err and "skipped checked" in err, err


def test_a_harness_name_taken_in_out_is_refused_before_grading(fake, tmp_path, capsys):
    """An earlier version wrote a student named results.csv to OUT/results.csv/: said at once
    (exit 2, naming it), not after an hour of grading; an --out that is a file likewise."""
    subs = tmp_path / "subs"
    student(subs, "alice")
    out = tmp_path / "out"
    (out / "results.csv").mkdir(parents=True)
    rc, stdout, err = cli(capsys, subs, "--out", out)
    assert rc == 2 and str(out / "results.csv") in err and "Traceback" not in err, err
    assert not (out / "results.sqlite").exists()
    (tmp_path / "file").write_text("")
    rc, stdout, err = cli(capsys, subs, "--out", tmp_path / "file")
    assert rc == 2 and "--out" in err and "Traceback" not in err, err
