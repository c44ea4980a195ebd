"""Hostile inputs found by the red-team run (benchmarks/adversarial.py) that still break the
harness: each is a case that fails today and must pass once its fault is fixed.

* empty option values taken as "not given" (an output silently not written, the default suite
  or no bindings used instead of the file asked for);
* a deleted working directory (traceback), an existing output folder the user cannot write
  (traceback), the grader stopped (SIGSTOP/Ctrl-Z) past --timeout (a correct student "timed out");
* a 1000-float output array (the grading child segfaults in the capture: "crashed", exit 3);
* C++ hand-ins: an old shader under ``#if 0`` chosen over the live one, a UTF-16 file (Visual
  Studio's "Unicode" save), a line splice between ``R`` and its quote;
* render/reference on a full disk: exit 2 (a usage problem) and OpenEXR's words, not "no space".
"""

from __future__ import annotations

import json
import os
import shutil
import signal
import sqlite3
import subprocess
import sys
import time
import zipfile
from pathlib import Path

from hostile_corpus import REF_FRAG, REF_VERT, Run, Usage

VERT, FRAG = REF_VERT.decode(), REF_FRAG.decode()
POSITION = "    gl_Position = projection * view * p_world;"
COLOUR = "    fragColor = vec4(L_o, 1.0);"


def _pair(d: Path, vert: str = VERT, frag: str = FRAG) -> list[str]:
    (d / "task3.vert").write_text(vert, encoding="utf-8")
    (d / "task3.frag").write_text(frag, encoding="utf-8")
    return [str(d / "task3.vert"), str(d / "task3.frag")]


def _class(d: Path, n: int = 1) -> Path:
    subs = d / "subs"
    for i in range(n):
        (subs / f"st{i}").mkdir(parents=True)
        (subs / f"st{i}" / "task3.vert").write_bytes(REF_VERT)
        (subs / f"st{i}" / "task3.frag").write_bytes(REF_FRAG)
    return subs


def _grade(d: Path, *extra: str) -> list[str]:
    return ["grade", str(_class(d)), "--out", str(d / "o"), "--no-reports", *extra]


# ------------------------------------------------------------------ empty option values
USAGE: list[Usage] = [
    Usage("redteam: check --junit ''", lambda d: ["check", *_pair(d), "--junit", ""], "--junit"),
    Usage("redteam: check --report ''", lambda d: ["check", *_pair(d), "--report", ""], "--report"),
    Usage("redteam: check --gradescope ''", lambda d: ["check", *_pair(d), "--gradescope", ""], "--gradescope"),
    Usage("redteam: grade --suite ''", lambda d: _grade(d, "--suite", ""), "--suite"),
    Usage("redteam: grade --bindings ''", lambda d: _grade(d, "--bindings", ""), "--bindings"),
    Usage("redteam: grade --dask ''", lambda d: _grade(d, "--dask", ""), "--dask"),
]


# ------------------------------------------------------------------ surroundings
def _in_deleted_cwd(d: Path, cmd: list[str], env: dict[str, str]):
    gone = d / "gone"
    gone.mkdir()
    shell = f"cd '{gone}' && rmdir '{gone}' && exec \"$@\""
    return subprocess.run(["bash", "-c", shell, "bash", *cmd], env=env, capture_output=True, text=True, timeout=300)


def _graded_one(d: Path, p) -> None:
    assert (d / "o" / "results.csv").is_file()
    assert "st0,passed" in (d / "o" / "results.csv").read_text(encoding="utf-8")


NOPRIV = ["setpriv", "--inh-caps=-dac_override,-dac_read_search", "--bounding-set=-dac_override,-dac_read_search"]


def _unwritable_out(d: Path) -> list[str]:
    """A class graded into o/ once; then o/ made read-only (an empty read-only folder is refused
    already; one holding a store gets as far as OUT/.work: a PermissionError traceback)."""
    argv = _grade(d)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    subprocess.run(
        [sys.executable, "-m", "harness", *argv], cwd=d, env=env, capture_output=True, timeout=300, check=True
    )
    os.chmod(d / "o", 0o555)
    return argv


def _without_dac(d: Path, cmd: list[str], env: dict[str, str]):
    try:
        return subprocess.run([*NOPRIV, *cmd], cwd=d, env=env, capture_output=True, text=True, timeout=300)
    finally:
        os.chmod(d / "o", 0o755)


def _stored(out: Path) -> int:
    try:
        db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True, timeout=0.5)
        try:
            return db.execute("SELECT COUNT(*) FROM submissions").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def _stopped_for(seconds: float):
    """The whole run stopped (Ctrl-Z, SIGSTOP) once a row landed, continued ``seconds`` later:
    the time it was stopped is nobody's, certainly not the student's."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        p = subprocess.Popen(
            cmd, cwd=d, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and p.poll() is None and _stored(d / "o") < 1:
            time.sleep(0.05)
        assert p.poll() is None, "the batch ended before it could be stopped"
        os.killpg(p.pid, signal.SIGSTOP)
        time.sleep(seconds)
        os.killpg(p.pid, signal.SIGCONT)
        out, err = p.communicate(timeout=240)
        return subprocess.CompletedProcess(cmd, p.returncode, out, err)

    return run


def _three(d: Path) -> list[str]:
    return ["grade", str(_class(d, 3)), "--out", str(d / "o"), "--no-reports", "--timeout", "5"]


def _none_timed_out(d: Path, p) -> None:
    text = (d / "o" / "results.csv").read_text(encoding="utf-8")
    assert "timeout" not in text, text


# ------------------------------------------------------------------ verdicts and the C++ format
def _check_json(vert: str = VERT, frag: str = FRAG):
    return lambda d: ["check", *_pair(d, vert, frag), "--json"]


def _fails_not_crashes(d: Path, p) -> None:
    doc = json.loads(p.stdout)
    assert doc["status"] == "failed", doc["status"]


def _passes(d: Path, p) -> None:
    doc = json.loads(p.stdout)
    assert doc["status"] == "passed" and doc["score"] == doc["max_score"], (doc["status"], doc["score"])


_VARYINGS = (
    VERT.replace("out vec3 worldPosition;", "out float extra[1000];\nout vec3 worldPosition;", 1).replace(
        POSITION, POSITION + "\n    extra[gl_VertexID % 1000] = 1.0;", 1
    ),
    FRAG.replace("in vec3 worldPosition;", "in vec3 worldPosition;\nin float extra[1000];", 1).replace(
        COLOUR, "    fragColor = vec4(L_o + extra[3] * 0.0, 1.0);", 1
    ),
)


def _cpp(cpp: bytes):
    def argv(d: Path) -> list[str]:
        with zipfile.ZipFile(d / "handin.zip", "w") as z:
            z.writestr("rtg/source/task3/Renderer.cpp", cpp)
        return ["check", str(d / "handin.zip"), "--json"]

    return argv


def _raw_pair(opener: str = 'R"(', pre: str = "") -> bytes:
    return f'{pre}const char* vs = {opener}{VERT})";\nconst char* fs = {opener}{FRAG})";\n'.encode()


_OLD = VERT.replace("projection * view * p_world", "view * projection * p_world")
_IF0 = _raw_pair(pre=f'#if 0\nconst char* vs_old = R"({_OLD})";\n#endif\n')
_UTF16 = b"\xff\xfe" + _raw_pair().decode().encode("utf-16-le")
_SPLICE = _raw_pair('R\\\n"(')


# ------------------------------------------------------------------ full disks
def _full_tmpfs(d: Path) -> Path:
    full = d / "full"
    full.mkdir()
    subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(full)], check=True, capture_output=True)
    with open(full / "fill", "wb") as f:
        try:
            f.write(b"\0" * (1 << 20))
        except OSError:
            pass
    return full


def _then_umount(d: Path, cmd: list[str], env: dict[str, str]):
    try:
        return subprocess.run(cmd, cwd=d, env=env, capture_output=True, text=True, timeout=300)
    finally:
        subprocess.run(["umount", "-l", str(d / "full")], capture_output=True)
        shutil.rmtree(d / "full", ignore_errors=True)


def _no_partial(d: Path, p) -> None:
    assert not (d / "full").exists() or not [n for n in os.listdir(d / "full") if n != "fill"]


RUNS: list[Run] = [
    Run("redteam: grade from a deleted working folder", _grade, (0,), "", _graded_one, _in_deleted_cwd),
    Run(
        "redteam: grade --out an existing folder the user cannot write",
        _unwritable_out,
        (2,),
        "--out",
        None,
        _without_dac,
    ),
    Run("redteam: grade stopped 8 s past --timeout 5", _three, (0,), "", _none_timed_out, _stopped_for(8)),
    Run("redteam: a 1000-float output array", _check_json(*_VARYINGS), (1,), "", _fails_not_crashes),
    Run("redteam: cpp an old shader under #if 0", _cpp(_IF0), (0,), "", _passes),
    Run("redteam: cpp UTF-16 LE with a BOM", _cpp(_UTF16), (0,), "", _passes),
    Run("redteam: cpp a line splice between R and its quote", _cpp(_SPLICE), (0,), "", _passes),
    Run(
        "redteam: render -o on a full disk",
        lambda d: ["render", *_pair(d), "--case", "cube-basic", "-o", str(_full_tmpfs(d) / "o.exr")],
        (3,),
        "no space",
        _no_partial,
        _then_umount,
    ),
    Run(
        "redteam: reference -o on a full disk",
        lambda d: ["reference", "--case", "cube-basic", "-o", str(_full_tmpfs(d) / "o.exr")],
        (3,),
        "no space",
        _no_partial,
        _then_umount,
    ),
]
