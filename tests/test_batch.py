"""Batch grading: isolation, hostile submissions, the store, resume, and dask.

The batch tests use a three-case suite (written to tmp from reference_scenes/task3.toml) so
that each real submission takes about a second.
"""

from __future__ import annotations

import csv
import importlib.util
import json
import os
import re
import shutil
import signal
import sqlite3
import subprocess
import sys
import threading
import time
import tomllib
import zipfile
from pathlib import Path

import pytest
from helpers import zip_bytes

from harness.batch.options import BatchOptions
from harness.batch.process import WorkerProcess
from harness.batch.run import grade_batch
from harness.batch.store import Store
from harness.batch.submissions import content_hash, find_submissions
from harness.scene.suite import DEFAULT_SUITE

pytestmark = pytest.mark.slow

ROOT = Path(__file__).resolve().parent.parent
SHADERS = ROOT / "shaders"
# cube-basic plus the standard suite's calibration cases (a suite must contain those)
MINI_CASES = ("cube-basic", *tomllib.loads(DEFAULT_SUITE.read_text(encoding="utf-8"))["suite"]["calibration"])

# A fragment shader that keeps llvmpipe busy for minutes. llvmpipe ends loops after 65,535
# iterations in all (measured: nesting loops does not multiply the work), so the loop body is
# unrolled 64 times: about 14 s per 1,024 fragments, several minutes per 256x256 case.
_HEAVY_STEP = "        x = sin(x * 1.0001 + float(i)) * cos(x + 0.5) + exp(-x * x) + sqrt(abs(x) + 1.0);\n"
HEAVY_FRAG = (
    """#version 330 core
in vec3 worldPosition;
in vec3 worldNormal;
uniform vec3 lightPosition;
out vec4 fragColor;
void main()
{
    float x = gl_FragCoord.x * 1e-3 + dot(worldNormal, lightPosition) * 1e-6;
    for (int i = 0; i < 60000; i++) {
"""
    + _HEAVY_STEP * 64
    + """    }
    fragColor = vec4(vec3(fract(x)), 1.0);
}
"""
)


def mini_suite(path: Path) -> Path:
    """The standard suite's non-case tables and three of its cases."""
    text = DEFAULT_SUITE.read_text(encoding="utf-8")
    blocks = re.split(r"(?m)^(?=\[)", text)
    keep = []
    for b in blocks:
        head = b.split("\n", 1)[0].strip()
        if head == "[[case]]":
            m = re.search(r'^id\s*=\s*"([^"]+)"', b, re.M)
            if m and m.group(1) in MINI_CASES:
                keep.append(b)
        elif head.startswith("["):
            keep.append(b)
    path.write_text("".join(keep), encoding="utf-8")
    # the rubric is read from beside the suite; it may name only cases the suite has, so each
    # check of the mini rubric judges all three cases
    rubric = (DEFAULT_SUITE.parent / "rubric.toml").read_text(encoding="utf-8")
    rubric = re.sub(r"(?ms)^diagnosis_cases\s*=\s*\[.*?\]", "", rubric)
    rubric = re.sub(r"(?ms)^cases\s*=\s*\[.*?\]", 'cases = "all"', rubric)
    (path.parent / "rubric.toml").write_text(rubric, encoding="utf-8")
    return path


def _examples_module():
    spec = importlib.util.spec_from_file_location("make_examples", SHADERS / "examples" / "make_examples.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def coursezip_bytes(path: Path, vert: bytes, frag: bytes, extra: dict[str, bytes] | None = None) -> Path:
    with zipfile.ZipFile(path, "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("rtg/src/task3/main.cpp", "int main() { return 0; }\n")
        zf.writestr("rtg/assets/shaders/task3/task3.vert", vert)
        zf.writestr("rtg/assets/shaders/task3/task3.frag", frag)
        for k, v in (extra or {}).items():
            zf.writestr(k, v)
    return path


def shader(code: str, stage: str) -> bytes:
    d = SHADERS / "reference" if code == "reference" else SHADERS / "mutants" / code
    return (d / f"task3.{stage}").read_bytes()


def files_under(root: Path, skip: Path | None = None) -> dict[str, int]:
    out = {}
    for p in root.rglob("*"):
        if skip is not None and (p == skip or skip in p.parents):
            continue
        out[p.relative_to(root).as_posix()] = p.lstat().st_size
    return out


def run_cli(*args: str, timeout: float = 300) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "harness", "grade", *args], cwd=ROOT, capture_output=True, text=True, timeout=timeout
    )


def comparable(result: dict) -> dict:
    """The parts of a result that must not change between runs (no timings, pids or paths)."""
    return {
        "status": result["status"],
        "passed": result["passed"],
        "score": result["score"],
        "max_score": result["max_score"],
        "checks": [
            (c["id"], c["passed"], c["points"], (c.get("diagnosis") or {}).get("code"))
            for c in result.get("checks") or []
        ],
        "cases": [(c["id"], c["passed"], c["failures"]) for c in result.get("cases") or []],
        "errors": [(e["kind"], e.get("file"), e.get("line")) for e in result.get("errors") or []],
    }


def rows(out: Path) -> dict[str, dict]:
    db = sqlite3.connect(out / "results.sqlite")
    try:
        cur = db.execute(
            "SELECT student, status, score, result_json, attempts, graded_at, content_hash "
            "FROM submissions ORDER BY student"
        )
        return {
            r[0]: {
                "status": r[1],
                "score": r[2],
                "result": json.loads(r[3]),
                "attempts": r[4],
                "graded_at": r[5],
                "hash": r[6],
            }
            for r in cur.fetchall()
        }
    finally:
        db.close()


# ---------------------------------------------------------------- isolation with a stand-in checker

FAKE_CHECKER = """
import os, signal, time
from harness.result import CheckResult

class FakeChecker:
    def __init__(self, suite):
        self.suite = suite
        self.n = 0

    def check(self, vertex, fragment, bindings=None, keep_images=False, class_bindings=False):
        self.n += 1
        t = fragment.text
        if "SEGV" in t:
            os.kill(os.getpid(), signal.SIGSEGV)
        if "EATMEM" in t:
            hog = bytearray(64 * 2**30)
        if "SLEEP" in t:  # blocked without using the CPU: the machine's trouble, not a shader's
            time.sleep(600)
        if "SPIN" in t:  # an endless shader: llvmpipe draws on the calling thread, one core busy
            while True:
                pass
        if "NAP" in t:  # a check that needs 1.5 s of wall time and little CPU
            time.sleep(1.5)
        if "RAISE" in t:
            raise RuntimeError("a bug in the checker")
        r = CheckResult(passed=True, status="passed", sources={"vertex": vertex.path, "fragment": fragment.path})
        r.timings["checks_in_this_process"] = self.n
        return r
"""

VERT_TXT = "#version 330 core\nin vec3 p;\nvoid main() { gl_Position = vec4(p, 1.0); }\n"


def _frag(marker: str) -> str:
    return f"#version 330 core\n// {marker}\nout vec4 c;\nvoid main() {{ c = vec4(1.0); }}\n"


def test_worker_timeout_crash_oom_and_reuse(tmp_path, monkeypatch):
    (tmp_path / "fake_checker.py").write_text(FAKE_CHECKER)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    opts = {"checker": "fake_checker:FakeChecker", "reports": False, "memory_limit": 2**30, "scratch": str(tmp_path)}

    def entry(marker: str) -> dict:
        return {"kind": "file-bytes", "files": {"a.vert": VERT_TXT.encode(), "a.frag": _frag(marker).encode()}}

    wp = WorkerProcess(opts, tmp_path / "w.log")
    try:
        r1 = wp.run("s1", entry("ok"), 30)
        r2 = wp.run("s2", entry("ok"), 30)
        assert r1["result"]["status"] == r2["result"]["status"] == "passed"
        assert r2["result"]["timings"]["checks_in_this_process"] == 2  # the same Checker, reused
        pid = r1["timings"]["pid"]

        t0 = time.monotonic()
        r = wp.run("endless", entry("SPIN"), 2)
        assert time.monotonic() - t0 < 10
        assert r["result"]["status"] == "timeout" and r["result"]["errors"][0]["kind"] == "timeout"
        assert "2 s" in r["result"]["errors"][0]["message"]
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)  # the hung child is gone

        r = wp.run("after", entry("ok"), 30)  # a fresh child goes on
        assert r["result"]["status"] == "passed" and r["timings"]["pid"] != pid

        r = wp.run("segv", entry("SEGV"), 30)
        assert r["result"]["status"] == "crashed" and "SIGSEGV" in r["result"]["errors"][0]["message"]

        r = wp.run("hog", entry("EATMEM"), 30)
        assert r["result"]["status"] == "crashed" and "memory" in r["result"]["errors"][0]["message"]

        r = wp.run("bug", entry("RAISE"), 30)
        assert r["result"]["status"] == "error" and "a bug in the checker" in r["result"]["errors"][0]["message"]

        r = wp.run("traversal", {"kind": "zip-bytes", "data": zip_bytes({"../x.vert": VERT_TXT})}, 30)
        assert r["result"]["status"] == "failed" and r["result"]["errors"][0]["kind"] == "discovery"
        assert wp.starts == 4
    finally:
        wp.close()


def test_worker_time_limit_counts_only_the_childs_own_time(tmp_path, monkeypatch):
    """The child stopped (SIGSTOP, as a suspended or overloaded machine leaves it) past its
    timeout is not timed out: its time limit counts the CPU it used; one stopped (or blocked)
    past 3x its timeout is killed and the verdict is the harness's error, never the student's."""
    (tmp_path / "fake_checker.py").write_text(FAKE_CHECKER)
    monkeypatch.setenv("PYTHONPATH", str(tmp_path))
    opts = {"checker": "fake_checker:FakeChecker", "reports": False, "memory_limit": 2**30, "scratch": str(tmp_path)}

    def entry(marker: str) -> dict:
        return {"kind": "file-bytes", "files": {"a.vert": VERT_TXT.encode(), "a.frag": _frag(marker).encode()}}

    wp = WorkerProcess(opts, tmp_path / "w.log")
    try:
        wp.start()
        pid = wp.proc.pid
        os.kill(pid, signal.SIGSTOP)
        threading.Timer(2.5, os.kill, (pid, signal.SIGCONT)).start()  # stopped 2.5 s of a 2 s limit
        r = wp.run("stopped", entry("NAP"), 2)
        assert r["result"]["status"] == "passed", r["result"]
        assert wp.proc is not None and wp.proc.pid == pid  # not killed

        t0 = time.monotonic()
        r = wp.run("blocked", entry("SLEEP"), 1)
        waited = time.monotonic() - t0
        err = r["result"]["errors"][0]
        assert r["result"]["status"] == "error" and err["kind"] == "harness", r["result"]
        assert "too busy" in err["message"] and "--resume" in err["message"]
        assert 3 <= waited < 10  # killed at the ceiling (3x the timeout), not at the timeout
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    finally:
        wp.close()


def test_find_submissions_and_hash(tmp_path):
    (tmp_path / "b.zip").write_bytes(zip_bytes({"x.vert": VERT_TXT}))
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "s.vert").write_text(VERT_TXT)
    (tmp_path / "c.vert").write_text(VERT_TXT)
    (tmp_path / "c.frag").write_text(_frag("x"))
    (tmp_path / "d.rar").write_bytes(b"Rar!")
    (tmp_path / "notes.md").write_text("not a submission")
    os.symlink("/etc", tmp_path / "e")
    skipped: list[str] = []
    subs = find_submissions(tmp_path, skipped)
    assert [(s.student, s.kind) for s in subs] == [
        ("a", "dir"),
        ("b", "zip"),
        ("c", "files"),
        ("d", "refused"),
        ("e", "refused"),
    ]
    assert skipped == ["notes.md"]
    h = content_hash(subs[0])
    assert h == content_hash(subs[0])
    (tmp_path / "a" / "s.vert").write_text(VERT_TXT + "\n")
    assert content_hash(subs[0]) != h


def test_store_roundtrip(tmp_path):
    with Store(tmp_path) as st:
        r = st.put(
            "alice",
            "a.zip",
            "h1",
            "0.1",
            "s1",
            "o1",
            {
                "status": "failed",
                "passed": False,
                "score": 3,
                "max_score": 20,
                "errors": [{"kind": "compile-error", "message": "x"}],
            },
            ["n"],
            {"total_s": 1},
            "alice/index.html",
        )
        assert r.attempts == 1 and r.main_diagnosis == "compile-error"
        r = st.put(
            "alice",
            "a.zip",
            "h1",
            "0.1",
            "s1",
            "o1",
            {"status": "passed", "passed": True, "score": 20, "max_score": 20},
            [],
            {},
            None,
        )
        assert r.attempts == 2 and r.status == "passed"
        assert st.is_current("alice", "h1", "0.1", "s1", "o1")
        assert not st.is_current("alice", "h2", "0.1", "s1", "o1")
        assert not st.is_current("alice", "h1", "0.2", "s1", "o1")
        assert not st.is_current("alice", "h1", "0.1", "s2", "o1")
    db = sqlite3.connect(tmp_path / "results.sqlite")
    assert db.execute("PRAGMA journal_mode").fetchone()[0] == "wal"


# ---------------------------------------------------------------- real batches


def build_hostile(subs: Path) -> dict[str, str]:
    """Submissions of every kind; returns student -> expected status."""
    subs.mkdir()
    ex = _examples_module()
    ex.build("good", SHADERS / "reference", subs)
    wrong = subs / "wrong" / "rtg" / "assets" / "shaders" / "task3"
    wrong.mkdir(parents=True)
    for stage in ("vert", "frag"):
        (wrong / f"task3.{stage}").write_bytes(shader("matrix-order", stage))
        (subs / f"broken.{stage}").write_bytes(shader("compile-error", stage))
    ref_v = shader("reference", "vert")
    coursezip_bytes(subs / "endless.zip", ref_v, HEAVY_FRAG.encode())
    coursezip_bytes(subs / "huge.zip", ref_v, shader("reference", "frag") + b"// " + b"x" * 300_000 + b"\n")
    (subs / "garbage.zip").write_bytes(os.urandom(20_000))
    noise = subs / "noise" / "rtg" / "assets" / "shaders" / "task3"
    noise.mkdir(parents=True)
    (noise / "task3.vert").write_bytes(ref_v)
    (noise / "task3.frag").write_bytes(os.urandom(5000))
    coursezip_bytes(
        subs / "traversal.zip",
        ref_v,
        shader("reference", "frag"),
        {"../../escaped.txt": b"pwned", "rtg/../../../escaped2.txt": b"pwned"},
    )
    with zipfile.ZipFile(subs / "bomb.zip", "w", zipfile.ZIP_DEFLATED) as zf:
        zf.writestr("rtg/assets/shaders/task3/task3.vert", ref_v)
        zf.writestr("rtg/filler.bin", b"\0" * (100 * 2**20))
    with zipfile.ZipFile(subs / "ziplink.zip", "w") as zf:
        zf.writestr("rtg/assets/shaders/task3/task3.vert", ref_v)
        info = zipfile.ZipInfo("rtg/assets/shaders/task3/task3.frag")
        info.external_attr = 0o120777 << 16
        zf.writestr(info, "/etc/passwd")
    linked = subs / "dirlink" / "shaders"
    linked.mkdir(parents=True)
    (linked / "task3.vert").write_bytes(ref_v)
    os.symlink("/etc/passwd", linked / "task3.frag")
    return {
        "good": "passed",
        "wrong": "failed",
        "broken": "failed",
        "endless": "timeout",
        "huge": "failed",
        "garbage": "failed",
        "noise": "failed",
        "traversal": "failed",
        "bomb": "failed",
        "ziplink": "failed",
        "dirlink": "failed",
    }


def test_hostile_batch(tmp_path):
    suite = mini_suite(tmp_path / "mini.toml")
    expected = build_hostile(tmp_path / "subs")
    out = tmp_path / "out"
    before = files_under(tmp_path)
    t0 = time.monotonic()
    p = run_cli(str(tmp_path / "subs"), "--out", str(out), "--jobs", "2", "--timeout", "6", "--suite", str(suite))
    elapsed = time.monotonic() - t0
    assert p.returncode == 1, p.stdout + p.stderr  # failures and a timeout, no harness error
    got = rows(out)
    assert {s: r["status"] for s, r in got.items()} == expected, p.stdout
    kinds = {s: [e["kind"] for e in r["result"]["errors"]] for s, r in got.items()}
    assert kinds["broken"] == ["compile-error"] or "compile-error" in kinds["broken"]
    for s in ("huge", "garbage", "noise", "traversal", "bomb", "ziplink", "dirlink"):
        assert kinds[s] == ["discovery"], (s, got[s]["result"]["errors"])
    msg = {s: r["result"]["errors"][0]["message"] for s, r in got.items() if r["result"]["errors"]}
    assert "256 KiB" in msg["huge"]
    assert "symbolic link" in msg["ziplink"] and "symbolic link" in msg["dirlink"]
    assert "outside" in msg["traversal"] and "MiB" in msg["bomb"] and "binary" in msg["noise"]
    assert "ZIP" in msg["garbage"]
    assert "6 s" in msg["endless"]
    # nothing written outside the output folder; its scratch space is gone
    after = files_under(tmp_path, skip=out)
    assert after == before
    assert not list(tmp_path.parent.glob("escaped*.txt")) and not list(tmp_path.rglob("escaped*.txt"))
    assert not (out / ".work").exists()
    # outputs
    pictures = 0
    for s in expected:
        assert (out / "gradescope" / s / "results.json").is_file()
        assert (out / "students" / s / "index.html").is_file(), s
        shown = set(re.findall(r'src="(img/[^"]+)"', (out / "students" / s / "index.html").read_text()))
        assert all((out / "students" / s / name).is_file() for name in shown), s  # handed over whole
        pictures += len(shown)
    assert pictures, "no report shows a picture"
    assert (out / "index.html").is_file() and (out / "junit.xml").is_file()
    with open(out / "results.csv", newline="") as f:
        table = list(csv.DictReader(f))
    assert [r["student"] for r in table] == sorted(expected)
    assert {r["student"]: r["status"] for r in table} == expected
    # summary on the terminal
    lines = p.stdout.splitlines()
    for s, status in expected.items():
        assert any(re.match(rf"{s}\s+{status}\b", ln) for ln in lines), (s, p.stdout)
    assert "11 submissions: 1 passed, 9 failed, 1 timeout" in p.stdout
    assert elapsed < 120


@pytest.fixture(scope="module")
def small_batch(tmp_path_factory):
    """Five submissions and an uninterrupted run of them (the baseline)."""
    base = tmp_path_factory.mktemp("small")
    suite = mini_suite(base / "mini.toml")
    subs = base / "subs"
    subs.mkdir()
    for name, code in (
        ("s1-ref", "reference"),
        ("s2-matrix", "matrix-order"),
        ("s3-broken", "compile-error"),
        ("s4-normals", "normals-untransformed"),
        ("s5-ref", "reference"),
    ):
        coursezip_bytes(subs / f"{name}.zip", shader(code, "vert"), shader(code, "frag"))
    out = base / "baseline"
    p = run_cli(str(subs), "--out", str(out), "--suite", str(suite), "--timeout", "60")
    assert p.returncode == 1, p.stdout + p.stderr
    return {"subs": subs, "suite": suite, "baseline": out, "base": base, "stdout": p.stdout}


def test_resume_after_kill(small_batch):
    subs, suite, base = small_batch["subs"], small_batch["suite"], small_batch["base"]
    out = base / "killed"
    proc = subprocess.Popen(
        [sys.executable, "-m", "harness", "grade", str(subs), "--out", str(out), "--suite", str(suite), "--no-reports"],
        cwd=ROOT,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
        start_new_session=True,
    )
    try:
        deadline = time.monotonic() + 120
        done_before: dict[str, dict] = {}
        while time.monotonic() < deadline:
            if (out / "results.sqlite").exists():
                try:
                    done_before = rows(out)
                except sqlite3.OperationalError:
                    done_before = {}
                if done_before:
                    break
            if proc.poll() is not None:
                break
            time.sleep(0.05)
        assert proc.poll() is None, "the batch finished before it could be killed"
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    done_before = rows(out)
    assert 1 <= len(done_before) < 5
    p = run_cli(str(subs), "--out", str(out), "--suite", str(suite), "--resume", "--no-reports")
    assert p.returncode == 1, p.stdout + p.stderr
    resumed = rows(out)
    baseline = rows(small_batch["baseline"])
    assert set(resumed) == set(baseline)
    for s in baseline:
        assert comparable(resumed[s]["result"]) == comparable(baseline[s]["result"]), s
        assert resumed[s]["attempts"] == 1, f"{s} was graded again"
    for s, r in done_before.items():
        assert resumed[s]["graded_at"] == r["graded_at"]
    assert f"{len(done_before)} kept from an earlier run" in p.stdout


def test_resume_of_complete_run_regrades_nothing(small_batch, tmp_path):
    out = tmp_path / "copy"
    shutil.copytree(small_batch["baseline"], out)
    before = rows(out)
    p = run_cli(str(small_batch["subs"]), "--out", str(out), "--suite", str(small_batch["suite"]), "--resume")
    assert p.returncode == 1, p.stdout + p.stderr
    assert rows(out) == before
    assert "5 kept from an earlier run" in p.stdout
    # a full rerun grades everything again and gives identical results
    p = run_cli(str(small_batch["subs"]), "--out", str(out), "--suite", str(small_batch["suite"]))
    again = rows(out)
    assert all(r["attempts"] == 2 for r in again.values())
    assert {s: comparable(r["result"]) for s, r in again.items()} == {
        s: comparable(r["result"]) for s, r in before.items()
    }


def test_include_folder_shipped_to_a_worker_without_it(tmp_path):
    """A dask worker cannot read the TA's disk: the include folder travels with the task
    (BatchOptions.task_options), and messages still name the folder the TA gave."""
    framework = tmp_path / "framework"
    framework.mkdir()
    (framework / "lambert.glsl").write_text(
        "const float PI = 3.14159265358979;\nfloat lambert(vec3 n, vec3 l) { return max(dot(n, l), 0.0); }\n"
    )
    opts = BatchOptions(
        out_dir=tmp_path / "out", dask="tcp://unused:0", include_dirs=[str(framework)], reports=False
    ).task_options(None)
    given = opts["include_dirs"][0]
    shutil.rmtree(framework)  # as on the worker's machine
    frag = (SHADERS / "reference" / "task3.frag").read_text()
    frag = frag.replace("const float PI = 3.14159265358979;", '#include "lambert.glsl"')
    frag = frag.replace("max(dot(n, l), 0.0)", "lambert(n, l)")
    vert = (SHADERS / "reference" / "task3.vert").read_bytes()

    def entry(fragment: str) -> dict:
        return {"kind": "file-bytes", "files": {"task3.vert": vert, "task3.frag": fragment.encode()}}

    wp = WorkerProcess(opts, tmp_path / "w.log")
    try:
        good = wp.run("good", entry(frag), 120)["result"]
        assert good["status"] == "passed" and good["score"] == 20, good["errors"]
        missing = wp.run("missing", entry(frag.replace("lambert.glsl", "phong.glsl")), 120)["result"]
        err = missing["errors"][0]
        assert err["kind"] == "discovery" and "phong.glsl" in err["message"] and given in err["message"]
        assert "harness-includes" not in err["message"]
    finally:
        wp.close()


def test_dask_local_cluster_same_results(small_batch, tmp_path):
    distributed = pytest.importorskip("distributed")
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, dashboard_address=None) as cluster:
        subs = find_submissions(small_batch["subs"])
        outcomes = grade_batch(
            subs,
            BatchOptions(
                out_dir=tmp_path / "dask", dask=cluster.scheduler_address, suite=str(small_batch["suite"]), timeout=60
            ),
        )
    baseline = rows(small_batch["baseline"])
    got = rows(tmp_path / "dask")
    assert [o.student for o in outcomes] == sorted(baseline)
    assert {s: comparable(r["result"]) for s, r in got.items()} == {
        s: comparable(r["result"]) for s, r in baseline.items()
    }
    assert {s: r["hash"] for s, r in got.items()} == {s: r["hash"] for s, r in baseline.items()}
    assert (tmp_path / "dask" / "students" / "s1-ref" / "index.html").is_file()  # reports come back from the workers


def test_task_clock_pushes_back_a_stall_and_tells_cpu_from_wall(tmp_path):
    """TaskClock on real processes: a wait that came back late (the parent stopped) is not
    counted; past the timeout a spinning child is the student's, a sleeping one the machine's."""
    from harness.batch.deadline import CEILING, TaskClock

    sleeper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)"], start_new_session=True)
    spinner = subprocess.Popen([sys.executable, "-c", "while True: pass"], start_new_session=True)
    try:
        clock = TaskClock(5.0, sleeper.pid)
        assert 4.5 < clock.left() <= 5.0
        time.sleep(3.0)  # asked to wait 1 s at most: 2 s of it the parent "was stopped"
        left = clock.left()
        assert clock.stalled >= 1.5 and left > 3.0, (clock.stalled, left)

        def until_up(c: TaskClock) -> float:
            t0 = time.monotonic()
            while (wait := c.left()) > 0:
                time.sleep(min(wait, 1.0))
            return time.monotonic() - t0

        busy = TaskClock(0.5, sleeper.pid)
        waited = until_up(busy)
        assert busy.outcome == "busy" and waited >= CEILING * 0.5 - 0.1 and busy.cpu < 0.5
        student = TaskClock(0.5, spinner.pid)
        until_up(student)
        assert student.outcome == "timeout" and student.cpu >= 0.5
    finally:
        for p in (sleeper, spinner):
            p.kill()
            p.wait()
