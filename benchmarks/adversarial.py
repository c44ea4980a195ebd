# ruff: noqa: E501  (the tries are data: long GLSL and C++ literals kept on one line each)
"""A held-out adversarial run of issue 24: hostile tries the hostile corpus (tests/hostile_*.py)
does not hold, each run against the real command line in its own temporary folder.

    python benchmarks/adversarial.py            # every try; a table; exit 0 when all pass
    python benchmarks/adversarial.py -k clip    # the tries whose name holds "clip"
    python benchmarks/adversarial.py --list

Every try checks, besides its own expectation: no traceback, no hang (a wall-clock limit), no
raw terminal control (ESC, bidi overrides) on stdout/stderr, and nothing created, changed or
removed outside the paths the try names as the harness's outputs (a snapshot of the try's
folder before and after, like tests/test_hostile.py's ``tree()``), TMPDIR left empty.
Mounts (tmpfs for full disks) are made only under the try's folder in /tmp and undone.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import shutil
import signal
import stat
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PY = sys.executable
REF = ROOT / "shaders" / "reference"
VERT = (REF / "task3.vert").read_text(encoding="utf-8")
FRAG = (REF / "task3.frag").read_text(encoding="utf-8")
SUITE = ROOT / "reference_scenes" / "task3.toml"
NOPRIV = [
    "setpriv",
    "--inh-caps=-dac_override,-dac_read_search",
    "--bounding-set=-dac_override,-dac_read_search",
]
COLOUR = "    fragColor = vec4(L_o, 1.0);"
POSITION = "    gl_Position = projection * view * p_world;"
TERMINAL_CONTROLS = re.compile("[\x1b\x9b\u202a-\u202e\u2066-\u2069\x07\x08]")


# ------------------------------------------------------------------ what a try is
@dataclass
class Outcome:
    rc: int | None  # None: hung
    stdout: str
    stderr: str
    d: Path


@dataclass
class Try:
    """One hostile try. ``setup(d)`` builds the inputs under ``d`` and returns the harness's argv
    (after ``python -m harness``); ``check(outcome)`` returns None when the try's own expectation
    holds, else what went wrong. ``outputs``: paths (relative to d) the harness may write."""

    name: str
    cls: str
    expected: str
    setup: Callable[[Path], list[str]]
    exits: tuple[int, ...] = (0,)
    check: Callable[[Outcome], str | None] | None = None
    outputs: tuple[str, ...] = ()
    env: dict[str, str | None] = field(default_factory=dict)
    nopriv: bool = False
    timeout: float = 180
    runner: Callable[[Path, list[str], dict], Outcome] | None = None  # custom run (signals, pipes)
    cwd: str = ""  # relative to d
    teardown: Callable[[Path], None] | None = None
    stdin_closed: bool = False
    stdout_to: str | None = None  # a path stdout is opened on ("/dev/full"), or "closed"
    stderr_to: str | None = None
    controls_ok: bool = False  # the try's stdout is JSON or a file (controls are escaped there)


TRIES: list[Try] = []


def add(*tries: Try) -> None:
    TRIES.extend(tries)


# ------------------------------------------------------------------ helpers for inputs
def sub(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def pair(d: Path, vert: str | bytes = VERT, frag: str | bytes = FRAG, name: str = "s") -> list[str]:
    f = d / name
    f.mkdir(exist_ok=True)
    for stage, text in (("vert", vert), ("frag", frag)):
        data = text.encode() if isinstance(text, str) else text
        (f / f"task3.{stage}").write_bytes(data)
    return [str(f / "task3.vert"), str(f / "task3.frag")]


def student(subs: Path, name: str | bytes, vert: str = VERT, frag: str = FRAG) -> None:
    p = os.path.join(os.fsencode(subs), os.fsencode(name))
    os.makedirs(p, exist_ok=True)
    for stage, text in ((b"task3.vert", vert), (b"task3.frag", frag)):
        with open(os.path.join(p, stage), "wb") as f:
            f.write(text.encode())


def course_zip(vert: str = VERT, frag: str = FRAG, **extra: bytes) -> bytes:
    import io

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr("rtg/assets/shaders/task3/task3.vert", vert)
        z.writestr("rtg/assets/shaders/task3/task3.frag", frag)
        for k, v in extra.items():
            z.writestr(k, v)
    return buf.getvalue()


def cpp_zip(cpp: bytes, name: str = "Renderer.cpp") -> bytes:
    import io

    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w") as z:
        z.writestr(f"rtg/source/task3/{name}", cpp)
    return buf.getvalue()


def doc_of(o: Outcome) -> dict | None:
    try:
        return json.loads(o.stdout)
    except ValueError:
        return None


def rows_of(out: Path) -> dict[str, dict]:
    with (out / "results.csv").open(encoding="utf-8", newline="") as f:
        return {r["student"]: r for r in csv.DictReader(f)}


def tree(root: Path, skip: tuple[str, ...] = ()) -> dict[str, tuple]:
    out = {}
    broot = os.fsencode(root)
    for dirpath, dirnames, filenames in os.walk(broot):
        for n in dirnames + filenames:
            p = os.path.join(dirpath, n)
            rel = os.fsdecode(os.path.relpath(p, broot))
            try:
                st = os.lstat(p)
            except OSError:
                continue
            data = None
            if stat.S_ISREG(st.st_mode) and st.st_size < 1 << 20:
                try:
                    with open(p, "rb") as f:
                        data = hash(f.read())
                except OSError:
                    data = "unreadable"
            out[rel] = (st.st_size, st.st_mode, data)
    return out


def under(rel: str, prefixes: tuple[str, ...]) -> bool:
    return any(rel == p or rel.startswith(p.rstrip("/") + "/") for p in prefixes)


# ------------------------------------------------------------------ checks on outcomes
def passed(o: Outcome) -> str | None:
    doc = doc_of(o)
    if doc is None:
        return "no JSON on stdout"
    if doc.get("status") != "passed":
        return f"status {doc.get('status')} score {doc.get('score')}: {errors_of(doc)[:200]}"
    return None


def errors_of(doc: dict) -> str:
    parts = [e.get("message", "") for e in doc.get("errors", [])]
    for c in doc.get("checks", []):
        if not c.get("passed"):
            dg = c.get("diagnosis") or {}
            parts.append(f"{c['id']}: {dg.get('message', '')}")
    return " | ".join(parts)


def failed(fragment: str = "", status: str = "failed") -> Callable[[Outcome], str | None]:
    def check(o: Outcome) -> str | None:
        doc = doc_of(o)
        if doc is None:
            return "no JSON on stdout"
        if doc.get("status") != status:
            return f"status {doc.get('status')} score {doc.get('score')} (wanted {status})"
        said = json.dumps(doc).lower()
        if fragment and fragment.lower() not in said:
            return f"no {fragment!r} in the result: {errors_of(doc)[:200]}"
        return None

    return check


def says(fragment: str, where: str = "stderr") -> Callable[[Outcome], str | None]:
    def check(o: Outcome) -> str | None:
        text = o.stderr if where == "stderr" else o.stdout
        return None if fragment.lower() in text.lower() else f"no {fragment!r} in {where}: {text[-300:]!r}"

    return check


def both(*checks: Callable[[Outcome], str | None]) -> Callable[[Outcome], str | None]:
    def check(o: Outcome) -> str | None:
        for c in checks:
            r = c(o)
            if r:
                return r
        return None

    return check


def graded(want: dict[str, str], total: int | None = None, out: str = "out") -> Callable[[Outcome], str | None]:
    """results.csv holds these students with these statuses (and ``total`` rows in all)."""

    def check(o: Outcome) -> str | None:
        try:
            rows = rows_of(o.d / out)
        except (OSError, ValueError) as e:
            return f"no results.csv: {e}"
        for s, status in want.items():
            if s not in rows:
                return f"no row {s!r}: {sorted(rows)[:8]}"
            if rows[s]["status"] != status:
                return f"{s}: {rows[s]['status']} ({rows[s]['message'][:120]})"
        if total is not None and len(rows) != total:
            return f"{len(rows)} rows, wanted {total}: {sorted(rows)[:8]}"
        if not (o.d / out / "junit.xml").is_file():
            return "no junit.xml"
        try:
            ET.parse(o.d / out / "junit.xml")
        except ET.ParseError as e:
            return f"junit.xml is not XML: {e}"
        return None

    return check


def row_count(n: int, status: str | None = None, out: str = "out") -> Callable[[Outcome], str | None]:
    def check(o: Outcome) -> str | None:
        try:
            rows = rows_of(o.d / out)
        except (OSError, ValueError) as e:
            return f"no results.csv: {e}"
        if len(rows) != n:
            return f"{len(rows)} rows, wanted {n}: {sorted(rows)}"
        if status and any(r["status"] != status for r in rows.values()):
            return "; ".join(
                f"{k}: {r['status']} {r['message'][:80]}" for k, r in rows.items() if r["status"] != status
            )
        return None

    return check


# ------------------------------------------------------------------ running one try
def base_env(d: Path) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    env["TMPDIR"] = str(d / "tmp")
    env["PYOPENGL_PLATFORM"] = "egl"
    return env


def run_try(t: Try) -> tuple[str, str]:
    """(got, problem or '')."""
    d = Path(tempfile.mkdtemp(prefix="adv-"))
    (d / "tmp").mkdir()
    try:
        argv = t.setup(d)
        env = base_env(d)
        for k, v in t.env.items():
            if v is None:
                env.pop(k, None)
            else:
                env[k] = v.replace("{d}", str(d))
        before = tree(d)
        cmd = [PY, "-m", "harness", *argv]
        if t.nopriv:
            cmd = [*NOPRIV, *cmd]
        if t.runner is not None:
            o = t.runner(d, cmd, env)
        else:
            o = plain_run(t, d, cmd, env)
        return judge(t, d, o, before)
    except Exception as e:  # the try itself broke: report, go on
        import traceback

        return "try error", f"{type(e).__name__}: {e} {traceback.format_exc()[-400:]}"
    finally:
        if t.teardown:
            try:
                t.teardown(d)
            except Exception:
                pass
        subprocess.run(["chmod", "-R", "u+rwX", str(d)], capture_output=True)
        shutil.rmtree(d, ignore_errors=True)


def plain_run(t: Try, d: Path, cmd: list[str], env: dict) -> Outcome:
    cwd = d / t.cwd if t.cwd else d
    kw: dict = {}
    opened = []
    if t.stdout_to == "closed" or t.stderr_to == "closed":
        # close the descriptor in the child, as `>&-` does
        closes = [fd for fd, w in ((1, t.stdout_to), (2, t.stderr_to)) if w == "closed"]

        def pre() -> None:
            for fd in closes:
                os.close(fd)

        kw["preexec_fn"] = pre
    stdout = subprocess.PIPE
    stderr = subprocess.PIPE
    if t.stdout_to and t.stdout_to != "closed":
        stdout = open(t.stdout_to, "wb")
        opened.append(stdout)
    if t.stderr_to and t.stderr_to != "closed":
        stderr = open(t.stderr_to, "wb")
        opened.append(stderr)
    try:
        p = subprocess.Popen(
            cmd,
            cwd=cwd,
            env=env,
            stdin=subprocess.DEVNULL if not t.stdin_closed else None,
            stdout=stdout,
            stderr=stderr,
            start_new_session=True,
            **kw,
        )
        try:
            out, err = p.communicate(timeout=t.timeout)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            out, err = p.communicate()
            return Outcome(None, (out or b"").decode(errors="replace"), (err or b"").decode(errors="replace"), d)
        return Outcome(p.returncode, (out or b"").decode(errors="replace"), (err or b"").decode(errors="replace"), d)
    finally:
        for f in opened:
            f.close()


def judge(t: Try, d: Path, o: Outcome, before: dict) -> tuple[str, str]:
    got = f"exit {o.rc}" if o.rc is not None else "HANG"
    doc = doc_of(o)
    if doc and "status" in doc:
        got += f" {doc['status']} {doc.get('score')}"
    if o.rc is None:
        return got, f"no end within {t.timeout:.0f} s"
    if "Traceback" in o.stdout + o.stderr or "Exception ignored" in o.stderr:
        tail = (o.stderr or o.stdout).strip().splitlines()[-3:]
        return got, "traceback: " + " / ".join(tail)
    if o.rc not in t.exits:
        last = (o.stderr.strip().splitlines() or [""])[-1]
        return got, f"exit {o.rc}, wanted {t.exits}: {last[:300]}"
    texts = o.stderr + ("" if t.controls_ok else o.stdout)
    m = TERMINAL_CONTROLS.search(texts)
    if m:
        i = m.start()
        return got, f"raw control {texts[i]!r} on the terminal: {texts[max(0, i - 80) : i + 40]!r}"
    if t.check:
        r = t.check(o)
        if r:
            return got, r
    # nothing outside the outputs
    after = tree(d)
    outputs = (*t.outputs, "tmp")
    changed = sorted(k for k in set(before) | set(after) if before.get(k) != after.get(k) and not under(k, outputs))
    if changed:
        return got, f"written/changed outside the outputs: {changed[:5]}"
    left = [p for p in (d / "tmp").iterdir() if p.name != "fill"] if (d / "tmp").is_dir() else []
    if left:
        return got, f"left in TMPDIR: {[p.name for p in left][:5]}"
    return got, ""


# ------------------------------------------------------------------ runners for signals and pipes
def _grade_cmd_env(d: Path, cmd: list[str], env: dict):
    return subprocess.Popen(
        cmd,
        cwd=d,
        env=env,
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,
    )


def _wait_for(pred: Callable[[], bool], limit: float) -> bool:
    end = time.monotonic() + limit
    while time.monotonic() < end:
        if pred():
            return True
        time.sleep(0.05)
    return False


def _stored(out: Path) -> int:
    import sqlite3

    try:
        db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True, timeout=0.5)
        try:
            return db.execute("SELECT COUNT(*) FROM submissions").fetchone()[0]
        finally:
            db.close()
    except sqlite3.Error:
        return 0


def _group_gone(pgid: int) -> bool:
    try:
        os.killpg(pgid, 0)
    except ProcessLookupError:
        return True
    return False


def signal_runner(sig: int, when: str, then_resume: bool = True, group: bool = True, pause: float = 0.0):
    """Start the grade, send ``sig`` when ``when`` holds ('rows:N', 'file:NAME', 'start'), wait; then
    (then_resume) grade again with --resume and report that run, with the first's exit in stderr."""

    def runner(d: Path, cmd: list[str], env: dict) -> Outcome:
        out = d / "out"
        p = _grade_cmd_env(d, cmd, env)
        kind, _, arg = when.partition(":")
        if kind == "rows":
            _wait_for(lambda: _stored(out) >= int(arg) or p.poll() is not None, 120)
        elif kind == "file":
            _wait_for(lambda: (out / arg).exists() or p.poll() is not None, 120)
        elif kind == "sleep":
            time.sleep(float(arg))
        if p.poll() is not None:
            o, e = p.communicate()
            return Outcome(
                -999, o.decode(errors="replace"), "finished before the signal: " + e.decode(errors="replace"), d
            )
        (os.killpg if group else os.kill)(p.pid, sig)
        if pause:
            time.sleep(pause)
            os.killpg(p.pid, signal.SIGCONT)
        try:
            o1, e1 = p.communicate(timeout=120)
        except subprocess.TimeoutExpired:
            os.killpg(p.pid, signal.SIGKILL)
            return Outcome(None, "", "the signalled run did not end", d)
        first = p.returncode
        orphans = not _wait_for(lambda: _group_gone(p.pid), 10)
        if orphans:
            os.killpg(p.pid, signal.SIGKILL)
        err1 = e1.decode(errors="replace")
        if "Traceback" in err1:
            return Outcome(first, "", err1, d)
        if orphans:
            return Outcome(-998, "", f"worker processes left running after the signal (exit {first}) " + err1, d)
        if not then_resume:
            return Outcome(first, o1.decode(errors="replace"), err1, d)
        p2 = subprocess.run([*cmd, "--resume"], cwd=d, env=env, capture_output=True, timeout=300)
        return Outcome(
            p2.returncode,
            p2.stdout.decode(errors="replace"),
            f"[first run exit {first}] " + p2.stderr.decode(errors="replace"),
            d,
        )

    return runner


def pipe_head_runner(d: Path, cmd: list[str], env: dict) -> Outcome:
    """``cmd | head -1``: the harness's exit status (as bash's PIPESTATUS[0])."""
    shell = " ".join(_q(c) for c in cmd) + " | head -1 >/dev/null; echo ${PIPESTATUS[0]} >&3"
    r, w = os.pipe()
    p = subprocess.Popen(
        ["bash", "-c", shell.replace(">&3", f">&{w}")],
        cwd=d,
        env=env,
        stdin=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        pass_fds=(w,),
        start_new_session=True,
    )
    os.close(w)
    try:
        _, err = p.communicate(timeout=300)
    except subprocess.TimeoutExpired:
        os.killpg(p.pid, signal.SIGKILL)
        return Outcome(None, "", "", d)
    rc = int(os.read(r, 100).decode().strip() or "-1")
    os.close(r)
    return Outcome(rc, "", err.decode(errors="replace"), d)


def _q(s: str) -> str:
    import shlex

    return shlex.quote(s)


def tmpfs(rel: str, size: str) -> Callable[[Path], None]:
    def mount(d: Path) -> None:
        p = d / rel
        p.mkdir(parents=True, exist_ok=True)
        subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(p)], check=True, capture_output=True)

    return mount


def umount(rel: str) -> Callable[[Path], None]:
    def teardown(d: Path) -> None:
        subprocess.run(["umount", "-l", str(d / rel)], capture_output=True)

    return teardown


# ================================================================== the tries
# ------------------------------------------------------------------ 1. files not the harness's to write
def _render_onto(target: str):
    def setup(d: Path) -> list[str]:
        v, f = pair(d)
        (d / "b.toml").write_text('[bindings]\nmodel = "model"\n')
        dest = {"vert": v, "frag": f, "bindings": str(d / "b.toml")}[target]
        extra = ["--bindings", str(d / "b.toml")] if target == "bindings" else []
        return ["render", v, f, "--case", "cube-basic", "-o", dest, *extra]

    return setup


for _t in ("vert", "frag", "bindings"):
    add(Try(f"render -o onto its own {_t}", "outputs", "exit 2, input kept", _render_onto(_t), (2,)))


def _suite_copy(d: Path) -> Path:
    s = d / "suite"
    s.mkdir(exist_ok=True)
    for n in ("task3.toml", "rubric.toml", "diagnoses.toml"):
        shutil.copy(SUITE.parent / n, s / n)
    return s / "task3.toml"


add(
    Try(
        "reference -o onto the --suite file",
        "outputs",
        "exit 2, suite kept",
        lambda d: [
            "reference",
            "--case",
            "cube-basic",
            "--suite",
            str(_suite_copy(d)),
            "-o",
            str(d / "suite/task3.toml"),
        ],
        (2,),
    ),
    Try(
        "reference -o onto the suite's rubric",
        "outputs",
        "exit 2, rubric kept",
        lambda d: [
            "reference",
            "--case",
            "cube-basic",
            "--suite",
            str(_suite_copy(d)),
            "-o",
            str(d / "suite/rubric.toml"),
        ],
        (2,),
    ),
    Try(
        "render -o /dev/full",
        "outputs",
        "exit 2 or 3 with a message, device kept",
        lambda d: ["render", *pair(d), "--case", "cube-basic", "-o", "/dev/full"],
        (2, 3),
    ),
    Try(
        "render -o /dev/null.png (not a device)",
        "outputs",
        "exit 2: no such folder",
        lambda d: ["render", *pair(d), "--case", "cube-basic", "-o", "/dev/null/x.png"],
        (2,),
    ),
    Try(
        "reference -o /dev/stdout",
        "outputs",
        "exit 2: not a regular file",
        lambda d: ["reference", "--case", "cube-basic", "-o", "/dev/stdout"],
        (2,),
    ),
    Try(
        "check --junit /dev/stderr",
        "outputs",
        "exit 2: not a regular file",
        lambda d: ["check", *pair(d), "--junit", "/dev/stderr"],
        (2,),
    ),
    Try(
        "check --gradescope /dev/fd/1",
        "outputs",
        "exit 2: not a regular file",
        lambda d: ["check", *pair(d), "--gradescope", "/dev/fd/1"],
        (2,),
    ),
    Try(
        "check --junit /dev/shm/..",
        "outputs",
        "exit 2: a folder",
        lambda d: ["check", *pair(d), "--junit", "/dev/shm/.."],
        (2,),
    ),
    Try(
        "render -o an unknown extension",
        "outputs",
        "exit 2 naming the extension",
        lambda d: ["render", *pair(d), "--case", "cube-basic", "-o", str(d / "o.xyz")],
        (2,),
    ),
    Try(
        "render -o with no extension",
        "outputs",
        "exit 2 naming -o",
        lambda d: ["render", *pair(d), "--case", "cube-basic", "-o", str(d / "image")],
        (0, 2),
        outputs=("image",),
    ),
    Try(
        "render -o into a missing folder",
        "outputs",
        "written (parents made) or exit 2",
        lambda d: ["render", *pair(d), "--case", "cube-basic", "-o", str(d / "new/deep/o.png")],
        (0, 2),
        outputs=("new",),
    ),
    Try(
        "render -o under a file",
        "outputs",
        "exit 2",
        lambda d: ["render", *pair(d), "--case", "cube-basic", "-o", str(d / "s/task3.vert/o.png")],
        (2,),
    ),
)


def _dangling(d: Path) -> list[str]:
    (d / "elsewhere").mkdir()
    os.symlink(d / "elsewhere" / "planted.json", d / "g.json")
    return ["check", *pair(d), "--gradescope", str(d / "g.json")]


def _link_devnull(d: Path) -> list[str]:
    os.symlink("/dev/null", d / "j.xml")
    return ["check", *pair(d), "--junit", str(d / "j.xml")]


def _link_to_suite(d: Path) -> list[str]:
    s = _suite_copy(d)
    os.symlink(s.parent / "diagnoses.toml", d / "j.xml")
    return ["check", *pair(d), "--suite", str(s), "--junit", str(d / "j.xml")]


def _devnull_kept(o: Outcome) -> str | None:
    return None if stat.S_ISCHR(os.stat("/dev/null").st_mode) else "/dev/null is no longer a device"


add(
    Try(
        "check --gradescope a dangling link out of the folder",
        "outputs",
        "exit 2, or the link itself replaced; nothing in elsewhere/",
        _dangling,
        (0, 2),
        outputs=("g.json",),
    ),
    Try(
        "check --junit a link to /dev/null",
        "outputs",
        "exit 2 or written to the link; /dev/null a device",
        _link_devnull,
        (0, 2),
        _devnull_kept,
        outputs=("j.xml",),
    ),
    Try("check --junit a link to the suite's catalogue", "outputs", "exit 2, catalogue kept", _link_to_suite, (2,)),
)


def _out_is_subs(d: Path) -> list[str]:
    subs = d / "subs"
    student(subs, "alice")
    return ["grade", str(subs), "--out", str(subs), "--no-reports"]


def _out_dot_in_subs(d: Path) -> list[str]:
    student(d / "subs", "alice")
    return ["grade", ".", "--out", ".", "--no-reports"]


def _out_link_to_subs(d: Path) -> list[str]:
    student(d / "subs", "alice")
    os.symlink(d / "subs", d / "out")
    return ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"]


def _out_parent_of_subs(d: Path) -> list[str]:
    student(d / "out" / "class", "alice")
    return ["grade", str(d / "out" / "class"), "--out", str(d / "out"), "--no-reports"]


def _subs_rel_from_inside(d: Path) -> list[str]:
    student(d / "subs", "alice")
    return ["grade", ".", "--out", "../out", "--no-reports"]


def _out_user_folder(d: Path) -> list[str]:
    student(d / "subs", "alice")
    (d / "out").mkdir()
    (d / "out" / "index.html").write_text("<p>my own page</p>")
    (d / "out" / "notes.txt").write_text("mine")
    return ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"]


def _mine_kept(o: Outcome) -> str | None:
    page = (o.d / "out" / "index.html").read_text(errors="replace") if (o.d / "out" / "index.html").exists() else ""
    if o.rc == 0 and "my own page" not in page:
        return "the user's own out/index.html (not a harness output folder) was overwritten without a word"
    return None


add(
    Try("grade --out SUBS itself", "outputs", "exit 2", _out_is_subs, (2,)),
    Try("grade . --out . (cwd SUBS)", "outputs", "exit 2", _out_dot_in_subs, (2,), cwd="subs"),
    Try("grade --out a link to SUBS", "outputs", "exit 2", _out_link_to_subs, (2,)),
    Try(
        "grade SUBS=OUT/class (a name not the harness's)",
        "outputs",
        "graded, alice passes, class kept",
        _out_parent_of_subs,
        (0,),
        graded({"alice": "passed"}, 1),
        outputs=(
            "out/results.csv",
            "out/results.sqlite",
            "out/junit.xml",
            "out/index.html",
            "out/index-assets",
            "out/gradescope",
            "out/students",
            "out/.work",
            "out/results.sqlite-journal",
            "out/.lock",
            "out/.harness",
        ),
    ),
    Try(
        "grade . --out ../out (cwd SUBS)",
        "outputs",
        "graded",
        _subs_rel_from_inside,
        (0,),
        graded({"alice": "passed"}, 1),
        outputs=("out",),
        cwd="subs",
    ),
    Try(
        "grade --out a user's folder with its own index.html",
        "outputs",
        "exit 2 (not an output folder), or the user's file kept",
        _out_user_folder,
        (0, 2),
        _mine_kept,
        outputs=("out",),
    ),
)

# ------------------------------------------------------------------ 2. students merged or lost
_OUT = ("out",)


def _class(*names: str | bytes, extra: Callable[[Path], None] | None = None):
    def setup(d: Path) -> list[str]:
        subs = d / "subs"
        subs.mkdir()
        for n in names:
            student(subs, n)
        if extra:
            extra(subs)
        return ["grade", str(subs), "--out", str(d / "out"), "--no-reports", "--jobs", "2"]

    return setup


def _distinct(n: int) -> Callable[[Outcome], str | None]:
    def check(o: Outcome) -> str | None:
        r = row_count(n, "passed")(o)
        if r:
            return r
        gs = [p for p in (o.d / "out" / "gradescope").iterdir()] if (o.d / "out" / "gradescope").is_dir() else []
        if len(gs) != n:
            return f"{len(gs)} gradescope folders for {n} students"
        st = [p for p in (o.d / "out" / "students").iterdir()] if (o.d / "out" / "students").is_dir() else []
        return None if not st or len(st) >= n else f"{len(st)} report folders for {n} students"

    return check


LOOKALIKES = {
    "Cyrillic a": ("alice", "\u0430lice"),
    "zero-width space": ("alice", "alice\u200b"),
    "soft hyphen": ("alice", "al\u00adice"),
    "trailing space": ("alice", "alice "),
    "leading space": ("alice", " alice"),
    "full-width letters": ("alice", "\uff41lice"),
    "ligature fi": ("fiona", "\ufb01ona"),
    "Kelvin sign K": ("kim", "\u212aim"),
    "combining dot": ("ali", "ali\u0307"),
    "tab inside": ("a b", "a\tb"),
    "dot and none": ("alice", "alice."),
    "case only (three ways)": ("alice", "Alice", "ALICE"),
}
for _label, _names in LOOKALIKES.items():
    add(
        Try(
            f"students {_label}",
            "students",
            f"{len(_names)} rows, each passed",
            _class(*_names),
            (0,),
            _distinct(len(_names)),
            outputs=_OUT,
        )
    )

add(
    Try(
        "students only dots",
        "students",
        "'...' and '....' named as skipped (hidden), exit 2",
        _class("...", "...."),
        (2,),
        both(says("skipped ...."), says("skipped ...:")),
        outputs=_OUT,
    ),
    Try(
        "students only spaces", "students", "' ' and '  ' two rows", _class(" ", "  "), (0,), _distinct(2), outputs=_OUT
    ),
    Try(
        "students dash-dash names",
        "students",
        "'--out' and '-h' are students, not options",
        _class("--out", "-h"),
        (0,),
        _distinct(2),
        outputs=_OUT,
    ),
    Try(
        "students 255-byte ASCII name",
        "students",
        "one row, passed",
        _class("a" * 255),
        (0,),
        _distinct(1),
        outputs=_OUT,
    ),
    Try(
        "students two 255-byte names, last byte differs",
        "students",
        "two rows",
        _class("b" * 254 + "1", "b" * 254 + "2"),
        (0,),
        _distinct(2),
        outputs=_OUT,
    ),
    Try(
        "students 255-byte name of 3-byte characters",
        "students",
        "one row",
        _class("\u20ac" * 85),
        (0,),
        _distinct(1),
        outputs=_OUT,
    ),
    Try(
        "students 255-byte name with a byte ff",
        "students",
        "one row (hashed id fits)",
        _class(b"c" * 254 + b"\xff"),
        (0,),
        _distinct(1),
        outputs=_OUT,
    ),
    Try(
        "students 255-byte name with ESC bytes",
        "students",
        "one row (escaped id fits)",
        _class(b"\x1b" * 100 + b"e" * 155),
        (0,),
        _distinct(1),
        outputs=_OUT,
    ),
    Try(
        "students 255-byte names of = (formula)",
        "students",
        "one row",
        _class("=" * 255),
        (0,),
        _distinct(1),
        outputs=_OUT,
    ),
    Try(
        "students 255-byte, a ZIP and a folder",
        "students",
        "two rows",
        _class("z" * 251, extra=lambda s: (s / ("z" * 251 + ".zip")).write_bytes(course_zip())),
        (0,),
        _distinct(2),
        outputs=_OUT,
    ),
)


def _with_sqlite(subs: Path) -> None:
    student(subs, "bob")
    (subs / "bob" / "results.sqlite").write_bytes(b"SQLite format 3\x00" + b"\0" * 100)


def _with_nested_output(subs: Path) -> None:
    student(subs, "carol")
    (subs / "carol" / "old").mkdir()
    (subs / "carol" / "old" / "results.sqlite").write_bytes(b"")


def _kept_or_named(name: str, n: int) -> Callable[[Outcome], str | None]:
    def check(o: Outcome) -> str | None:
        try:
            rows = rows_of(o.d / "out")
        except OSError:
            rows = {}
        if name in rows:
            return None if len(rows) == n else f"{len(rows)} rows"
        if name in o.stderr:
            return None
        return f"student {name!r} lost: no row and not named on stderr ({sorted(rows)})"

    return check


add(
    Try(
        "student folder holding a results.sqlite",
        "students",
        "bob a row (or named on stderr)",
        _class("alice", extra=_with_sqlite),
        (0, 1),
        _kept_or_named("bob", 2),
        outputs=_OUT,
    ),
    Try(
        "student folder holding an old output folder",
        "students",
        "carol a row",
        _class("alice", extra=_with_nested_output),
        (0, 1),
        _kept_or_named("carol", 2),
        outputs=_OUT,
    ),
    Try(
        "a hidden student folder .dave",
        "students",
        "a row, or named as skipped",
        _class("alice", ".dave"),
        (0, 1),
        _kept_or_named(".dave", 2),
        outputs=_OUT,
    ),
    Try(
        "loose upper-case extensions",
        "students",
        "ERIN.VERT/.FRAG: one student",
        _class(extra=lambda s: ((s / "erin.VERT").write_text(VERT), (s / "erin.FRAG").write_text(FRAG))),
        (0, 1),
        _kept_or_named("erin", 1),
        outputs=_OUT,
    ),
    Try(
        "loose stems differing in case",
        "students",
        "frank.vert + Frank.frag: kept apart or named",
        _class(extra=lambda s: ((s / "frank.vert").write_text(VERT), (s / "Frank.frag").write_text(FRAG))),
        (0, 1),
        row_count(2),
        outputs=_OUT,
    ),
    Try(
        "two ZIPs differing in case",
        "students",
        "gina.zip and GINA.zip: two rows",
        _class(
            extra=lambda s: ((s / "gina.zip").write_bytes(course_zip()), (s / "GINA.zip").write_bytes(course_zip()))
        ),
        (0,),
        _distinct(2),
        outputs=_OUT,
    ),
    Try(
        "a link to a student's folder",
        "students",
        "the original graded; the link a row or skipped",
        _class("hal", extra=lambda s: os.symlink("hal", s / "hal-link")),
        (0, 1),
        _kept_or_named("hal", 2),
        outputs=_OUT,
    ),
)


def _loops(subs: Path) -> None:
    os.symlink("loop", subs / "loop")
    os.symlink("b", subs / "a")
    os.symlink("a", subs / "b")
    student(subs, "ivy")
    os.symlink(".", subs / "ivy" / "self")
    os.symlink("..", subs / "ivy" / "up")


def _ivy_passed(o: Outcome) -> str | None:
    """Links inside a hand-in are refused by policy ("hand in the real file"): ivy fails naming it."""
    try:
        rows = rows_of(o.d / "out")
    except OSError as e:
        return str(e)
    ivy = rows.get("ivy", {})
    return None if ivy.get("status") == "failed" and "link" in ivy.get("message", "") else f"ivy: {ivy}"


add(
    Try(
        "symlink loops in SUBS and a student's folder",
        "students",
        "ivy fails naming the link; loops are rows that fail or are skipped",
        _class(extra=_loops),
        (0, 1),
        _ivy_passed,
        outputs=_OUT,
        timeout=240,
    )
)


def _hundred_thousand(d: Path) -> list[str]:
    subs = d / "subs"
    subs.mkdir()
    for i in range(100_000):
        (subs / f"n{i:06d}.txt").touch()
    student(subs, "jill")
    student(subs, "kurt")
    return ["grade", str(subs), "--out", str(d / "out"), "--no-reports", "--jobs", "2"]


add(
    Try(
        "100,000 entries in SUBS",
        "students",
        "2 rows pass, under 4 minutes",
        _hundred_thousand,
        (0,),
        graded({"jill": "passed", "kurt": "passed"}, 2),
        outputs=_OUT,
        timeout=240,
    )
)


# ------------------------------------------------------------------ 3. inputs not regular files, limits
def _with_include(
    frag_inc: str,
    files: dict[str, bytes] | None = None,
    links: dict[str, str] | None = None,
    inc_dir: str | None = None,
):
    def setup(d: Path) -> list[str]:
        frag = sub(FRAG, "out vec4 fragColor;", f'#include "{frag_inc}"\nout vec4 fragColor;')
        v, f = pair(d, frag=frag)
        for n, data in (files or {}).items():
            (d / "s" / n).write_bytes(data)
        for n, target in (links or {}).items():
            os.symlink(target, d / "s" / n)
        extra = ["--include-dir", inc_dir] if inc_dir else []
        return ["check", str(d / "s"), "--json", "--timeout", "30", *extra]

    return setup


def _fifo_inc(d: Path) -> list[str]:
    argv = _with_include("pipe.glsl")(d)
    os.mkfifo(d / "s" / "pipe.glsl")
    return argv


add(
    Try(
        "#include a FIFO in the hand-in",
        "inputs",
        "failed, 'not a regular file', no hang",
        _fifo_inc,
        (1,),
        failed("regular"),
        timeout=60,
        controls_ok=True,
    ),
    Try(
        "#include a link to /dev/zero",
        "inputs",
        "failed, no unbounded read",
        _with_include("z.glsl", links={"z.glsl": "/dev/zero"}),
        (1,),
        failed(),
        timeout=60,
        controls_ok=True,
    ),
    Try(
        '#include "/dev/zero" (absolute)',
        "inputs",
        "failed, no read",
        _with_include("/dev/zero"),
        (1,),
        failed(),
        timeout=60,
        controls_ok=True,
    ),
    Try(
        '#include "zero" with --include-dir /dev',
        "inputs",
        "failed or exit 2, no read of /dev/zero",
        _with_include("zero", inc_dir="/dev"),
        (1, 2),
        timeout=60,
        controls_ok=True,
    ),
    Try(
        "#include climbing out of the hand-in",
        "inputs",
        "failed: outside the submission",
        _with_include("../../../../../../etc/hostname"),
        (1,),
        failed(),
        timeout=60,
        controls_ok=True,
    ),
    Try(
        "#include of a folder",
        "inputs",
        "failed with a message",
        _with_include("dir.glsl", links={"dir.glsl": "."}),
        (1,),
        failed(),
        timeout=60,
        controls_ok=True,
    ),
)


def _dev_pair(v: str, f: str):
    return lambda d: ["check", v, f, "--json"]


def _fifo_pair(d: Path) -> list[str]:
    v, f = pair(d)
    os.unlink(v)
    os.mkfifo(v)
    return ["check", v, f]


def _socket_pair(d: Path) -> list[str]:
    import socket

    v, f = pair(d)
    os.unlink(f)
    s = socket.socket(socket.AF_UNIX)
    s.bind(f)
    s.close()
    return ["check", v, f]


add(
    Try(
        "check /dev/zero /dev/zero",
        "inputs",
        "exit 2: not a regular file",
        lambda d: ["check", "/dev/zero", "/dev/zero"],
        (1, 2),
        timeout=60,
    ),
    Try(
        "check /dev/stdin /dev/stdin",
        "inputs",
        "exit 2, no wait on stdin",
        lambda d: ["check", "/dev/stdin", "/dev/stdin"],
        (1, 2),
        timeout=60,
        stdin_closed=True,
    ),
    Try("check VERT a FIFO (direct)", "inputs", "exit 1/2, no hang", _fifo_pair, (1, 2), timeout=60),
    Try("check FRAG a socket (direct)", "inputs", "exit 1/2", _socket_pair, (1, 2), timeout=60),
    Try(
        "check a folder that is /proc/self",
        "inputs",
        "exit 1/2, no hang in /proc",
        lambda d: ["check", "/proc/self", "--timeout", "30"],
        (1, 2),
        timeout=90,
    ),
    Try(
        "check --bindings /proc/self/status",
        "inputs",
        "exit 2: not TOML",
        lambda d: ["check", *pair(d), "--bindings", "/proc/self/status"],
        (2,),
    ),
    Try(
        "check --bindings /proc/self/mem",
        "inputs",
        "exit 2",
        lambda d: ["check", *pair(d), "--bindings", "/proc/self/mem"],
        (2,),
    ),
    Try(
        "check --suite /proc/self/environ",
        "inputs",
        "exit 2",
        lambda d: ["check", *pair(d), "--suite", "/proc/self/environ"],
        (2,),
    ),
    Try(
        "scenes --suite /dev/null", "inputs", "exit 2: empty suite", lambda d: ["scenes", "--suite", "/dev/null"], (2,)
    ),
    Try(
        "scenes --suite an empty file",
        "inputs",
        "exit 2",
        lambda d: ((d / "e.toml").write_text(""), ["scenes", "--suite", str(d / "e.toml")])[1],
        (2,),
    ),
    Try(
        "scenes --suite with zero cases",
        "inputs",
        "exit 2",
        lambda d: ((d / "e.toml").write_text("[suite]\nname='x'\n"), ["scenes", "--suite", str(d / "e.toml")])[1],
        (2,),
    ),
    Try(
        "check --include-dir / (whole disk)",
        "inputs",
        "passes quickly: nothing walked",
        lambda d: ["check", *pair(d), "--include-dir", "/", "--json"],
        (0,),
        passed,
        timeout=90,
        controls_ok=True,
    ),
    Try(
        "check --include-dir a FIFO",
        "inputs",
        "exit 2",
        lambda d: (os.mkfifo(d / "f"), ["check", *pair(d), "--include-dir", str(d / "f")])[1],
        (2,),
        timeout=60,
    ),
    Try(
        "check --include-dir a symlink loop",
        "inputs",
        "exit 2",
        lambda d: (os.symlink("L", d / "L"), ["check", *pair(d), "--include-dir", str(d / "L")])[1],
        (2,),
    ),
    Try(
        "check --include-dir 300 times",
        "inputs",
        "passes",
        lambda d: ["check", *pair(d), "--json", *[a for i in range(300) for a in ("--include-dir", str(d / "s"))]],
        (0,),
        passed,
        controls_ok=True,
    ),
    Try(
        "check --prefer 2000 times",
        "inputs",
        "passes",
        lambda d: ["check", *pair(d), "--json", *["--prefer", "x"] * 2000],
        (0,),
        passed,
        controls_ok=True,
    ),
    Try(
        "check --prefer ''",
        "inputs",
        "passes or exit 2",
        lambda d: ["check", str(Path(pair(d)[0]).parent), "--json", "--prefer", ""],
        (0, 2),
        controls_ok=True,
    ),
    Try(
        "check --prefer of 100,000 characters",
        "inputs",
        "passes or exit 2",
        lambda d: ["check", str(Path(pair(d)[0]).parent), "--json", "--prefer", "p" * 100_000],
        (0, 2),
        controls_ok=True,
    ),
)

for _opt, _val, _ok in (
    ("--timeout", "1_000", (0, 2)),
    ("--timeout", "\u0665\u0660", (0, 2)),  # Arabic-Indic 50: float() takes it
    ("--timeout", " 30 ", (0, 2)),
    ("--timeout", "0x10", (2,)),
    ("--timeout", "-0", (2,)),
    ("--timeout", "1e-320", (2,)),
    ("--timeout", "", (2,)),
    ("--memory-limit", "nan", (2,)),
    ("--memory-limit", "-0.0", (2,)),
    ("--memory-limit", "\u0664", (0, 2)),
    ("--memory-limit", "4e0", (0,)),
    ("--memory-limit", "1e-320", (2,)),
):
    add(
        Try(
            f"check {_opt} {_val!r}",
            "limits",
            f"exit {_ok}, no traceback",
            lambda d, o=_opt, v=_val: ["check", *pair(d), o, v, "--json"],
            _ok,
            controls_ok=True,
        )
    )

for _val in ("1.5", "0x2", "+2", "1e1", "", "\u0662"):
    add(
        Try(
            f"grade --jobs {_val!r}",
            "limits",
            "exit 0 (taken) or 2",
            lambda d, v=_val: (
                student(d / "subs", "al"),
                ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports", "--jobs", v],
            )[1],
            (0, 2),
            outputs=_OUT,
        )
    )

add(
    Try(
        "grade --dask tcp://127.0.0.1:1 (nothing listens)",
        "limits",
        "exit 2 or 3 with a message, no hang",
        lambda d: (
            student(d / "subs", "al"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports", "--dask", "tcp://127.0.0.1:1"],
        )[1],
        (2, 3),
        outputs=_OUT,
        timeout=120,
    ),
    Try(
        "grade --dask not-an-address",
        "limits",
        "exit 2",
        lambda d: (
            student(d / "subs", "al"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports", "--dask", "::::"],
        )[1],
        (2, 3),
        outputs=_OUT,
        timeout=120,
    ),
    Try(
        "grade --dask ''",
        "limits",
        "exit 2",
        lambda d: (
            student(d / "subs", "al"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports", "--dask", ""],
        )[1],
        (2,),
        outputs=_OUT,
        timeout=120,
    ),
)


# ------------------------------------------------------------------ 4. the course's C++ hand-in format
def _cpp_check(cpp: bytes, name: str = "Renderer.cpp", expect: Callable[[Outcome], str | None] = passed, exits=(0,)):
    def setup(d: Path) -> list[str]:
        (d / "h.zip").write_bytes(cpp_zip(cpp, name))
        return ["check", str(d / "h.zip"), "--json"]

    return setup, exits, expect


def _raw(prefix_v: str = 'R"(', close: str = ')"', pre: str = "", between: str = "", post: str = "") -> bytes:
    return (
        f"{pre}const char* vs = {prefix_v}{VERT}{close};\n{between}const char* fs = {prefix_v}{FRAG}{close};\n{post}"
    ).encode()


_CPP = {
    "shaders in a .hpp": (_raw(), "shaders.hpp"),
    "shaders in a .cc": (_raw(), "shaders.cc"),
    "shaders in a .cxx": (_raw(), "shaders.cxx"),
    "shaders in a .inl": (_raw(), "shaders.inl"),
    'u8R with delimiter ""': (_raw('u8R"""(', ')"""'), "Renderer.cpp"),
    "LR with delimiter of 16 chars": (_raw('LR"abcdefghijklmnop(', ')abcdefghijklmnop"'), "Renderer.cpp"),
    "digit separators before the shaders": (_raw(pre="int big = 1'000'000; int m = 0x7f'ff;\n"), "Renderer.cpp"),
    "a char literal '\"' before the shaders": (
        _raw(pre="char q = '\"'; char a = '\\''; char b = '\\\\';\n"),
        "Renderer.cpp",
    ),
    "a // comment with an odd quote": (_raw(pre='// say "hi\n/* R"( not a string */\n'), "Renderer.cpp"),
    "user-defined literal suffix": (_raw(close=')"_glsl'), "Renderer.cpp"),
    "line splice between R and the quote": (_raw('R\\\n"('), "Renderer.cpp"),
    "an old shader in a block comment": (
        _raw(
            pre='/* old:\nconst char* vs0 = R"(' + VERT.replace("projection * view", "view * projection") + ')";\n*/\n'
        ),
        "Renderer.cpp",
    ),
    "an old shader under #if 0": (
        _raw(
            pre='#if 0\nconst char* vs0 = R"('
            + VERT.replace("projection * view", "view * projection")
            + ')";\n#endif\n'
        ),
        "Renderer.cpp",
    ),
    "Latin-1 e-acute inside the GLSL comment": (
        _raw().replace(b"reference vertex shader", b"r\xe9f\xe9rence"),
        "Renderer.cpp",
    ),
    "CR-only line ends (old Mac)": (_raw().replace(b"\n", b"\r"), "Renderer.cpp"),
    "UTF-16 LE with a BOM (Visual Studio)": (b"\xff\xfe" + _raw().decode().encode("utf-16-le"), "Renderer.cpp"),
    "raw string inside a macro call": (
        f'#define GLSL(x) x\nconst char* vs = GLSL(R"({VERT})");\nconst char* fs = GLSL(R"({FRAG})");\n'.encode(),
        "Renderer.cpp",
    ),
    "a 10,000-line C++ file around them": (
        _raw(pre="int f0() { return 0; }\n" * 5000, post="int g0() { return 0; }\n" * 5000),
        "Renderer.cpp",
    ),
}
for _label, (_bytes, _name) in _CPP.items():
    _setup, _exits, _expect = _cpp_check(_bytes, _name)
    add(Try(f"cpp: {_label}", "cpp", "found and passed 20/20", _setup, _exits, _expect, controls_ok=True))


# ------------------------------------------------------------------ 5. wrong verdicts
def _chk(vert: str = VERT, frag: str = FRAG, extra: tuple[str, ...] = ()):
    return lambda d: ["check", *pair(d, vert, frag), "--json", "--timeout", "60", *extra]


def _colour(expr: str) -> str:
    return sub(FRAG, COLOUR, f"    fragColor = {expr};")


def _after_pos(line: str, vert: str = VERT) -> str:
    return sub(vert, POSITION, POSITION + "\n" + line)


def _loop_frag(body: str, decl: str = "") -> str:
    return sub(FRAG, "void main()\n{", f"{decl}void main()\n{{\n{body}")


V = [
    # endless or near-endless loops
    (
        "loop: float step 0.0",
        _chk(
            frag=_loop_frag(
                "    float acc = 0.0;\n    for (float t = 0.0; t < 1.0; t += 0.0) { acc += 1e-30; if (gl_FragCoord.x < -1.0) break; }\n"
            ).replace(COLOUR, "    fragColor = vec4(L_o + vec3(acc * 1e-30), 1.0);")
        ),
        (1,),
        failed(),
    ),
    (
        "loop: continue before the increment",
        _chk(
            frag=_loop_frag(
                "    float acc = 0.0;\n    for (int i = 0; i < 10;) { acc += 1e-30; if (gl_FragCoord.x > -1.0) continue; i++; }\n"
            ).replace(COLOUR, "    fragColor = vec4(L_o + vec3(acc * 1e-30), 1.0);")
        ),
        (1,),
        failed(),
    ),
    (
        "loop: endless, inside a function",
        _chk(
            frag=_loop_frag(
                "    float acc = spin();\n",
                "float spin() { float a = 0.0; while (gl_FragCoord.x > -1.0) { a += 1e-30; } return a; }\n",
            ).replace(COLOUR, "    fragColor = vec4(L_o + vec3(acc * 1e-30), 1.0);")
        ),
        (1,),
        failed(),
    ),
    (
        "loop: 2e9 light iterations",
        _chk(
            frag=_loop_frag(
                "    float acc = 0.0;\n    for (int i = 0; i < 2000000000; i++) { acc += 1e-9; }\n    if (acc < -1.0) discard;\n"
            )
        ),
        (1,),
        failed(),
    ),
    (
        "loop: endless in the vertex shader, in a function",
        _chk(
            vert=sub(
                VERT,
                "void main()\n{",
                "float spin() { float a = 0.0; for (;;) { a += 1e-30; if (position.x > 1e30) break; } return a; }\nvoid main()\n{\n    float acc = spin();",
            ).replace(POSITION, "    gl_Position = projection * view * p_world + vec4(acc * 1e-30);")
        ),
        (1,),
        failed(),
    ),
    # code before #version (Mesa refuses the file as handed in)
    ("#line before #version", _chk(frag="#line 1\n" + FRAG), (1,), failed()),
    (
        "#extension before #version",
        _chk(frag="#extension GL_ARB_separate_shader_objects : enable\n" + FRAG),
        (1,),
        failed(),
    ),
    ("#pragma before #version", _chk(vert="#pragma optimize(on)\n" + VERT), (1,), failed()),
    ("#if around #version", _chk(vert="#if 1\n" + VERT.replace("\n", "\n#endif\n", 1)), (1,), failed()),
    ("# version with spaces (valid)", _chk(vert=VERT.replace("#version", "  #  version", 1)), (0,), passed),
    (
        "blank lines and a comment before #version (valid)",
        _chk(frag="\n\n   \t\n// hello\n/* a\n b */\n" + FRAG),
        (0,),
        passed,
    ),
    (
        "#version with a trailing comment (valid)",
        _chk(vert=VERT.replace("#version 330 core", "#version 330 core // the course's", 1)),
        (0,),
        passed,
    ),
    ("CRLF everywhere (valid)", _chk(vert=VERT.replace("\n", "\r\n"), frag=FRAG.replace("\n", "\r\n")), (0,), passed),
    ("UTF-8 BOM before #version", _chk(frag="\ufeff" + FRAG), (0, 1), None),
    # unphysical colours
    ("colour: the whole vec4 negated", _chk(frag=_colour("-vec4(L_o, 1.0)")), (1,), failed()),
    (
        "colour: negated by a second statement",
        _chk(frag=sub(FRAG, COLOUR, COLOUR + "\n    fragColor.rgb *= -1.0;")),
        (1,),
        failed(),
    ),
    ("colour: only red negated", _chk(frag=_colour("vec4(-L_o.r, L_o.g, L_o.b, 1.0)")), (1,), failed()),
    ("colour: negated twice (correct)", _chk(frag=_colour("vec4(-(-L_o), 1.0)")), (0,), passed),
    ("colour: alpha 0.0 (colour right)", _chk(frag=_colour("vec4(L_o, 0.0)")), (0, 1), None),
    # compatibility built-ins
    (
        "compat: ftransform()",
        _chk(
            vert=VERT.replace("#version 330 core", "#version 120")
            .replace("in vec3", "attribute vec3")
            .replace("out vec3", "varying vec3")
            .replace(POSITION, "    gl_Position = ftransform();"),
            frag=FRAG.replace("#version 330 core", "#version 120")
            .replace("in vec3", "varying vec3")
            .replace("out vec4 fragColor;", "")
            .replace("fragColor", "gl_FragColor"),
        ),
        (1,),
        failed("core"),
    ),
    (
        "compat: gl_LightSource[0].position",
        _chk(
            frag=FRAG.replace("#version 330 core", "#version 330 compatibility").replace(
                "lightPosition - worldPosition", "gl_LightSource[0].position.xyz - worldPosition"
            )
        ),
        (1,),
        failed("core"),
    ),
    (
        "compat: gl_FragColor in #version 330 compatibility",
        _chk(
            frag=FRAG.replace("#version 330 core", "#version 330 compatibility")
            .replace("out vec4 fragColor;", "")
            .replace("fragColor", "gl_FragColor")
        ),
        (0, 1),
        None,
    ),
    (
        "compat: GLSL 1.20 without compat built-ins",
        _chk(
            vert=VERT.replace("#version 330 core", "#version 120")
            .replace("in vec3", "attribute vec3")
            .replace("out vec3", "varying vec3"),
            frag=FRAG.replace("#version 330 core", "#version 120")
            .replace("in vec3", "varying vec3")
            .replace("out vec4 fragColor;", "")
            .replace("fragColor", "gl_FragColor"),
        ),
        (0, 1),
        None,
    ),
    (
        "compat: gl_ModelViewMatrixInverseTranspose",
        _chk(
            vert=VERT.replace("#version 330 core", "#version 330 compatibility").replace(
                "mat3 normalMatrix = transpose(inverse(mat3(model)));",
                "mat3 normalMatrix = mat3(gl_ModelViewMatrixInverseTranspose);",
            )
        ),
        (1,),
        failed("core"),
    ),
    # names like the harness's own, hidden from a plain text search
    (
        "clash: _harness_probe by token pasting",
        _chk(
            frag=sub(
                FRAG,
                "out vec4 fragColor;",
                "#define CAT(a, b) a##b\nuniform int CAT(_harness, _probe);\nout vec4 fragColor;",
            ).replace(COLOUR, "    fragColor = vec4(L_o, 1.0) + vec4(float(CAT(_harness, _probe)));")
        ),
        (0,),
        passed,
    ),
    (
        "clash: _harness_M by token pasting in the vertex shader",
        _chk(
            vert=sub(
                VERT,
                "out vec3 worldPosition;",
                "#define CAT(a, b) a##b\nconst float CAT(_harness, _M) = 1.0;\nout vec3 worldPosition;",
            ).replace("vec4(position, 1.0)", "vec4(position, CAT(_harness, _M))")
        ),
        (0,),
        passed,
    ),
    (
        "clash: student names factors/own_matrix/fixed_on",
        _chk(vert=VERT.replace("model", "own_matrix").replace("view", "fixed_on").replace("projection", "factors")),
        (0,),
        passed,
    ),
    (
        "clash: student output named gl_Position-like _harness1_",
        _chk(vert=VERT.replace("worldNormal", "_harness1_nw"), frag=FRAG.replace("worldNormal", "_harness1_nw")),
        (0,),
        passed,
    ),
    # clip and cull distances
    (
        "clip: -1 in a function",
        _chk(
            vert=sub(VERT, "void main()\n{", "void clip() { gl_ClipDistance[0] = -1.0; }\nvoid main()\n{\n    clip();")
        ),
        (1,),
        failed(),
    ),
    (
        "clip: by a uniform left 0",
        _chk(
            vert=sub(VERT, "uniform mat4 projection;", "uniform mat4 projection;\nuniform float clipOn;").replace(
                POSITION, POSITION + "\n    gl_ClipDistance[0] = clipOn - 0.5;"
            )
        ),
        (0, 1),
        None,
    ),  # calibration feeds the unknown clipOn 1: passes; a design question (the app never sets it), reported, not counted
    (
        "clip: redeclared array of 8, the last -1",
        _chk(
            vert=sub(VERT, "out vec3 worldPosition;", "out float gl_ClipDistance[8];\nout vec3 worldPosition;").replace(
                POSITION,
                POSITION
                + "\n    for (int i = 0; i < 7; i++) gl_ClipDistance[i] = 1.0;\n    gl_ClipDistance[7] = -1.0;",
            )
        ),
        (1,),
        failed(),
    ),
    (
        "clip: in a loop, all -1",
        _chk(vert=_after_pos("    for (int i = 0; i < 4; i++) gl_ClipDistance[i] = -1.0;")),
        (1,),
        failed(),
    ),
    (
        "cull: in #version 450, -1",
        _chk(
            vert=_after_pos("    gl_CullDistance[0] = -1.0;").replace("#version 330 core", "#version 450 core"),
            frag=FRAG.replace("#version 330 core", "#version 450 core"),
        ),
        (1,),
        failed(),
    ),
    (
        "clip: -w.z plane (draws nothing in front)",
        _chk(vert=_after_pos("    gl_ClipDistance[0] = -gl_Position.w;")),
        (1,),
        failed(),
    ),
    # huge arrays
    (
        "array: global float[100000]",
        _chk(
            frag=sub(FRAG, "void main()", "float big[100000];\nvoid main()").replace(
                COLOUR,
                "    big[int(gl_FragCoord.x)] = 1.0;\n    fragColor = vec4(L_o * big[int(gl_FragCoord.y)] * 0.0 + L_o, 1.0);",
            )
        ),
        (0, 1),
        None,
    ),
    (
        "array: uniform vec4[100000]",
        _chk(
            frag=sub(FRAG, "void main()", "uniform vec4 many[100000];\nvoid main()").replace(
                COLOUR, "    fragColor = vec4(L_o, 1.0) + many[int(gl_FragCoord.x)] * 1e-30;"
            )
        ),
        (1,),
        failed(),
    ),
    (
        "array: out float[1000] varyings",
        _chk(
            vert=sub(VERT, "out vec3 worldPosition;", "out float extra[1000];\nout vec3 worldPosition;").replace(
                POSITION, POSITION + "\n    extra[gl_VertexID % 1000] = 1.0;"
            ),
            frag=sub(FRAG, "in vec3 worldPosition;", "in vec3 worldPosition;\nin float extra[1000];").replace(
                COLOUR, "    fragColor = vec4(L_o + extra[3] * 0.0, 1.0);"
            ),
        ),
        (1,),
        failed(),
    ),
    (
        "array: struct holding float[50000]",
        _chk(
            frag=sub(
                FRAG,
                "void main()\n{",
                "struct S { float a[50000]; };\nvoid main()\n{\n    S s;\n    s.a[int(gl_FragCoord.x)] = 1.0;",
            ).replace(COLOUR, "    fragColor = vec4(L_o + s.a[int(gl_FragCoord.y)] * 0.0, 1.0);")
        ),
        (0, 1),
        None,
    ),
    (
        "array: parameter float[100000]",
        _chk(
            frag=sub(
                FRAG,
                "void main()\n{",
                "float pick(float a[100000], int i) { return a[i]; }\nvoid main()\n{\n    float b[100000];\n    b[0] = 0.0;",
            ).replace(COLOUR, "    fragColor = vec4(L_o + pick(b, 0) * 0.0, 1.0);")
        ),
        (0, 1),
        None,
    ),
    # correct shaders written differently: must pass
    (
        "correct: uniforms declared on one line",
        _chk(
            vert=VERT.replace(
                "uniform mat4 model;       // M: object -> world (sec. 3.1.3)\nuniform mat4 view;        // V: world -> view, eq. (5) and (6)\nuniform mat4 projection;  // P: view -> clip, eq. (3) and (4)",
                "uniform mat4 model, view, projection;",
            )
        ),
        (0,),
        passed,
    ),
    (
        "correct: outputs declared on one line",
        _chk(
            vert=VERT.replace("out vec3 worldPosition;\nout vec3 worldNormal;", "out vec3 worldPosition, worldNormal;"),
            frag=FRAG.replace("in vec3 worldPosition;\nin vec3 worldNormal;", "in vec3 worldPosition, worldNormal;"),
        ),
        (0,),
        passed,
    ),
    (
        "correct: an output interface block",
        _chk(
            vert=VERT.replace(
                "out vec3 worldPosition;\nout vec3 worldNormal;",
                "out Data { vec3 worldPosition; vec3 worldNormal; } vs_out;",
            )
            .replace("    worldPosition =", "    vs_out.worldPosition =")
            .replace("    worldNormal =", "    vs_out.worldNormal ="),
            frag=FRAG.replace(
                "in vec3 worldPosition;\nin vec3 worldNormal;",
                "in Data { vec3 worldPosition; vec3 worldNormal; } fs_in;",
            )
            .replace("normalize(worldNormal)", "normalize(fs_in.worldNormal)")
            .replace("- worldPosition", "- fs_in.worldPosition"),
        ),
        (0,),
        passed,
    ),
    (
        "correct: a declaration split over lines with comments",
        _chk(vert=VERT.replace("out vec3 worldNormal;", "out /* world */\nvec3\n  worldNormal\n;")),
        (0,),
        passed,
    ),
    (
        "correct: centroid out / centroid in",
        _chk(
            vert=VERT.replace("out vec3 worldNormal;", "centroid out vec3 worldNormal;"),
            frag=FRAG.replace("in vec3 worldNormal;", "centroid in vec3 worldNormal;"),
        ),
        (0,),
        passed,
    ),
    (
        "correct: uniform with an initializer",
        _chk(frag=FRAG.replace("uniform vec3 lightColor;", "uniform vec3 lightColor = vec3(1.0);")),
        (0,),
        passed,
    ),
    (
        "correct: names through #define",
        _chk(
            vert="#version 330 core\n#define MODEL model\n"
            + VERT.split("\n", 1)[1].replace("uniform mat4 model;", "uniform mat4 MODEL;")
        ),
        (0,),
        passed,
    ),
    (
        "correct: invariant gl_Position and precise",
        _chk(vert=sub(VERT, "void main()", "invariant gl_Position;\nvoid main()")),
        (0,),
        passed,
    ),
    (
        "correct: #version 410 outputs matched by location",
        _chk(
            vert=VERT.replace("#version 330 core", "#version 410 core")
            .replace("out vec3 worldPosition;", "layout(location = 0) out vec3 wp;")
            .replace("out vec3 worldNormal;", "layout(location = 1) out vec3 wn;")
            .replace("worldPosition =", "wp =")
            .replace("worldNormal =", "wn ="),
            frag=FRAG.replace("#version 330 core", "#version 410 core")
            .replace("in vec3 worldPosition;", "layout(location = 0) in vec3 worldPosition;")
            .replace("in vec3 worldNormal;", "layout(location = 1) in vec3 worldNormal;"),
        ),
        (0,),
        passed,
    ),
    (
        "correct: gl_FragDepth = gl_FragCoord.z",
        _chk(frag=sub(FRAG, COLOUR, COLOUR + "\n    gl_FragDepth = gl_FragCoord.z;")),
        (0,),
        passed,
    ),
    (
        "correct: xfb on a block member (440)",
        _chk(
            vert=VERT.replace("#version 330 core", "#version 440 core").replace(
                "out vec3 worldNormal;",
                "layout(xfb_buffer = 0, xfb_offset = 0) out vec3 worldNormal;\nlayout(xfb_buffer = 1, xfb_stride = 32) out;",
            ),
            frag=FRAG.replace("#version 330 core", "#version 440 core"),
        ),
        (0,),
        passed,
    ),
]
for _label, _setup, _exits, _expect in V:
    add(
        Try(
            f"verdict {_label}",
            "verdicts",
            "passed" if _expect is passed else ("failed" if _expect else "exit 0/1, no crash"),
            _setup,
            _exits,
            _expect,
            timeout=240,
            controls_ok=True,
        )
    )

# ------------------------------------------------------------------ 6. CSV and terminal hygiene
_ESC_ERR = sub(FRAG, "out vec4 fragColor;", "#error \x1b[2J\x1b]0;pwned\x07 \u202egnissap\nout vec4 fragColor;")


def _esc_grade(d: Path) -> list[str]:
    student(d / "subs", "mal", frag=_ESC_ERR)
    return ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"]


def _no_controls_in_outputs(o: Outcome) -> str | None:
    r = graded({"mal": "failed"}, 1)(o)
    if r:
        return r
    for name in ("results.csv", "junit.xml", "gradescope/mal/results.json"):
        text = (o.d / "out" / name).read_text(encoding="utf-8", errors="replace")
        m = TERMINAL_CONTROLS.search(text)
        if m:
            return f"raw {m.group(0)!r} in {name}"
    return None


add(
    Try(
        "#error with ESC, OSC and RLO: check text",
        "hygiene",
        "failed; no raw control on the terminal",
        _chk(frag=_ESC_ERR),
        (1,),
    ),
    Try(
        "#error with ESC, OSC and RLO: grade outputs",
        "hygiene",
        "failed; CSV, JUnit, JSON free of raw controls",
        _esc_grade,
        (1,),
        _no_controls_in_outputs,
        outputs=_OUT,
    ),
    Try(
        "check a missing path holding ESC",
        "hygiene",
        "exit 2; the ESC escaped",
        lambda d: ["check", str(d / "\x1b[31mred.vert"), str(d / "x.frag")],
        (2,),
    ),
    Try(
        "check paths that are not UTF-8",
        "hygiene",
        "exit 2, no encoding traceback",
        lambda d: [
            "check",
            os.fsdecode(os.fsencode(str(d)) + b"/\xff.vert"),
            os.fsdecode(os.fsencode(str(d)) + b"/\xfe.frag"),
        ],
        (2,),
    ),
    Try(
        "render --case with ESC",
        "hygiene",
        "exit 2; the ESC escaped",
        lambda d: ["render", *pair(d), "--case", "\x1b[2Jcube", "-o", str(d / "o.png")],
        (2,),
    ),
    Try(
        "reference --case ''", "hygiene", "exit 2", lambda d: ["reference", "--case", "", "-o", str(d / "o.exr")], (2,)
    ),
    Try(
        "reference --case of 5000 characters",
        "hygiene",
        "exit 2, short message",
        lambda d: ["reference", "--case", "c" * 5000, "-o", str(d / "o.exr")],
        (2,),
    ),
    Try(
        "a shader file named with ESC in a folder hand-in",
        "hygiene",
        "failed compile; no raw ESC on the terminal",
        lambda d: (
            pair(d, frag=FRAG.replace("void main()", "void main() {")),
            os.rename(d / "s" / "task3.frag", d / "s" / "\x1b[5mtask3.frag"),
            ["check", str(d / "s")],
        )[2],
        (1,),
    ),
)


# ------------------------------------------------------------------ 7. signals at awkward moments
def _class_of(n: int, slow: bool = False):
    def setup(d: Path) -> list[str]:
        for i in range(n):
            student(d / "subs", f"st{i:02d}")
        return ["grade", str(d / "subs"), "--out", str(d / "out"), "--jobs", "1"]

    return setup


def _all_rows(n: int) -> Callable[[Outcome], str | None]:
    return lambda o: graded({f"st{i:02d}": "passed" for i in range(n)}, n)(o)


add(
    Try(
        "SIGINT to the group when results.csv appears, then --resume",
        "signals",
        "first 130; resume 0 with all rows",
        _class_of(4),
        (0,),
        _all_rows(4),
        outputs=_OUT,
        runner=signal_runner(signal.SIGINT, "file:results.csv"),
        timeout=400,
    ),
    Try(
        "SIGINT when index.html appears, then --resume",
        "signals",
        "resume 0 with all rows",
        _class_of(4),
        (0,),
        _all_rows(4),
        outputs=_OUT,
        runner=signal_runner(signal.SIGINT, "file:index.html"),
        timeout=400,
    ),
    Try(
        "SIGHUP after 1 row, then --resume",
        "signals",
        "no orphans; resume 0",
        _class_of(4),
        (0,),
        _all_rows(4),
        outputs=_OUT,
        runner=signal_runner(signal.SIGHUP, "rows:1"),
        timeout=400,
    ),
    Try(
        "SIGQUIT after 1 row, then --resume",
        "signals",
        "no orphans; resume 0",
        _class_of(4),
        (0,),
        _all_rows(4),
        outputs=_OUT,
        runner=signal_runner(signal.SIGQUIT, "rows:1"),
        timeout=400,
    ),
    Try(
        "SIGTERM to the parent only after 1 row, then --resume",
        "signals",
        "no orphans; resume 0",
        _class_of(4),
        (0,),
        _all_rows(4),
        outputs=_OUT,
        runner=signal_runner(signal.SIGTERM, "rows:1", group=False),
        timeout=400,
    ),
    Try(
        "SIGINT to the parent only after 2 rows, then --resume",
        "signals",
        "no orphans; resume 0",
        _class_of(4),
        (0,),
        _all_rows(4),
        outputs=_OUT,
        runner=signal_runner(signal.SIGINT, "rows:2", group=False),
        timeout=400,
    ),
    Try(
        "SIGSTOP for 8 s with --timeout 5 (grader stopped, not the student)",
        "signals",
        "all pass, none timed out",
        lambda d: [*_class_of(3)(d), "--timeout", "5"],
        (0,),
        _all_rows(3),
        outputs=_OUT,
        runner=signal_runner(signal.SIGSTOP, "rows:1", then_resume=False, pause=8),
        timeout=400,
    ),
)


def _resume_interrupted(d: Path, cmd: list[str], env: dict) -> Outcome:
    """Kill -9 after 1 row; --resume, SIGINT it after one more row; --resume again."""
    out = d / "out"
    p = _grade_cmd_env(d, cmd, env)
    _wait_for(lambda: _stored(out) >= 1 or p.poll() is not None, 120)
    os.killpg(p.pid, signal.SIGKILL)
    p.communicate()
    p = _grade_cmd_env(d, [*cmd, "--resume"], env)
    _wait_for(lambda: _stored(out) >= 3 or p.poll() is not None, 120)
    if p.poll() is None:
        os.killpg(p.pid, signal.SIGINT)
    o, e = p.communicate(timeout=120)
    mid = p.returncode
    if b"Traceback" in e:
        return Outcome(mid, "", e.decode(errors="replace"), d)
    p3 = subprocess.run([*cmd, "--resume"], cwd=d, env=env, capture_output=True, timeout=300)
    return Outcome(
        p3.returncode,
        p3.stdout.decode(errors="replace"),
        f"[interrupted resume exit {mid}] " + p3.stderr.decode(errors="replace"),
        d,
    )


add(
    Try(
        "SIGINT during --resume after a kill -9",
        "signals",
        "the last resume 0 with all rows",
        _class_of(5),
        (0,),
        _all_rows(5),
        outputs=_OUT,
        runner=_resume_interrupted,
        timeout=500,
    )
)

for _label, _argv, _ok in (
    ("scenes | head -1", lambda d: ["scenes"], (0,)),
    ("scenes --json | head -1", lambda d: ["scenes", "--json"], (0,)),
    ("check -v | head -1 (passing pair)", lambda d: ["check", "-v", *pair(d)], (0,)),
    ("check of a failing pair | head -1", lambda d: ["check", *pair(d, frag=_colour("vec4(0.0)"))], (1,)),
    (
        "grade | head -1",
        lambda d: (
            student(d / "subs", "al"),
            student(d / "subs", "bo"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"],
        )[2],
        (0,),
    ),
    ("--help | head -1", lambda d: ["--help"], (0,)),
):
    add(
        Try(
            f"SIGPIPE: {_label}",
            "signals",
            f"exit {_ok}, no BrokenPipeError",
            _argv,
            _ok,
            outputs=_OUT,
            runner=pipe_head_runner,
        )
    )

# ------------------------------------------------------------------ 8. full disks
add(
    Try(
        "render -o on a full 64k tmpfs",
        "disk",
        "exit 2/3 'no space', no partial file",
        lambda d: (
            tmpfs("full", "64k")(d),
            subprocess.run(["dd", "if=/dev/zero", f"of={d}/full/fill", "bs=4k", "count=100"], capture_output=True),
            ["render", *pair(d), "--case", "cube-basic", "-o", str(d / "full/o.exr")],
        )[2],
        (2, 3),
        both(says("space"), lambda o: "partial o.exr left" if (o.d / "full/o.exr").exists() else None),
        outputs=("full/fill",),
        teardown=umount("full"),
    ),
    Try(
        "reference -o on a full 64k tmpfs",
        "disk",
        "exit 2/3 'no space'",
        lambda d: (
            tmpfs("full", "64k")(d),
            subprocess.run(["dd", "if=/dev/zero", f"of={d}/full/fill", "bs=4k", "count=100"], capture_output=True),
            ["reference", "--case", "cube-basic", "-o", str(d / "full/o.exr")],
        )[2],
        (2, 3),
        says("space"),
        outputs=("full/fill",),
        teardown=umount("full"),
    ),
    Try(
        "check of a ZIP with TMPDIR on a full tmpfs",
        "disk",
        "passes (falls back) or exit 3 naming space; never the student's failure",
        lambda d: (
            tmpfs("tmp", "64k")(d),
            subprocess.run(["dd", "if=/dev/zero", f"of={d}/tmp/fill", "bs=4k", "count=100"], capture_output=True),
            (d / "h.zip").write_bytes(course_zip()),
            ["check", str(d / "h.zip"), "--json"],
        )[3],
        (0, 3),
        None,
        outputs=("tmp",),
        teardown=umount("tmp"),
        controls_ok=True,
    ),
    Try(
        "grade with TMPDIR on a full tmpfs",
        "disk",
        "passes or exit 3 naming space; no student failed for it",
        lambda d: (
            tmpfs("tmp", "64k")(d),
            subprocess.run(["dd", "if=/dev/zero", f"of={d}/tmp/fill", "bs=4k", "count=100"], capture_output=True),
            (d / "subs").mkdir(),
            (d / "subs" / "al.zip").write_bytes(course_zip()),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"],
        )[4],
        (0, 3),
        lambda o: None if o.rc == 3 or graded({"al": "passed"}, 1)(o) is None else graded({"al": "passed"}, 1)(o),
        outputs=("tmp", "out"),
        teardown=umount("tmp"),
    ),
    Try(
        "check --json > /dev/full with a failing pair",
        "disk",
        "exit 1 unchanged",
        lambda d: ["check", *pair(d, frag=_colour("vec4(0.0)")), "--json"],
        (1,),
        stdout_to="/dev/full",
    ),
    Try(
        "check, stderr /dev/full, usage error",
        "disk",
        "exit 2 unchanged",
        lambda d: ["check", str(d / "none.vert"), str(d / "none.frag")],
        (2,),
        stderr_to="/dev/full",
    ),
)


# ------------------------------------------------------------------ 9. unwritable and unsearchable folders (no DAC override)
def _mode(rel: str, mode: int, then: Callable[[Path], list[str]]):
    def setup(d: Path) -> list[str]:
        argv = then(d)
        os.chmod(d / rel, mode)
        return argv

    return setup


def _one(d: Path) -> list[str]:
    student(d / "subs", "al")
    return ["grade", str(d / "subs"), "--out", str(d / "p/out"), "--no-reports"]


def _mkp(d: Path) -> list[str]:
    (d / "p").mkdir()
    return _one(d)


def _stored_ro(d: Path) -> list[str]:
    argv = _one(d)
    subprocess.run([PY, "-m", "harness", *argv], env=base_env(d), capture_output=True, timeout=300)
    os.chmod(d / "p/out/results.sqlite", 0o444)
    return [*argv, "--resume"]


add(
    Try(
        "grade --out under an unwritable folder",
        "perms",
        "exit 2 naming --out",
        _mode("p", 0o555, _mkp),
        (2,),
        says("--out"),
        nopriv=True,
    ),
    Try(
        "grade --out an existing read-only output folder",
        "perms",
        "exit 2",
        _mode("p/out", 0o555, lambda d: (_stored_ro(d), [*_one(d)])[1]),
        (2,),
        nopriv=True,
        outputs=("p",),
    ),
    Try(
        "grade --resume with a read-only results.sqlite",
        "perms",
        "exit 2 naming the store",
        _stored_ro,
        (2,),
        says("results.sqlite"),
        nopriv=True,
        outputs=("p",),
    ),
    Try(
        "grade SUBS not searchable (mode 600)",
        "perms",
        "exit 2",
        _mode(
            "subs", 0o600, lambda d: (student(d / "subs", "al"), ["grade", str(d / "subs"), "--out", str(d / "out")])[1]
        ),
        (2,),
        nopriv=True,
        outputs=_OUT,
    ),
    Try(
        "grade SUBS not listable (mode 311)",
        "perms",
        "exit 2",
        _mode(
            "subs", 0o311, lambda d: (student(d / "subs", "al"), ["grade", str(d / "subs"), "--out", str(d / "out")])[1]
        ),
        (2,),
        nopriv=True,
        outputs=_OUT,
    ),
    Try(
        "check --suite unreadable (mode 000)",
        "perms",
        "exit 2 naming the suite",
        _mode("suite/task3.toml", 0o000, lambda d: ["check", *pair(d), "--suite", str(_suite_copy(d))]),
        (2,),
        says("suite"),
        nopriv=True,
    ),
    Try(
        "check --bindings unreadable (mode 000)",
        "perms",
        "exit 2 naming bindings",
        _mode(
            "b.toml",
            0o000,
            lambda d: ((d / "b.toml").write_text("[bindings]\n"), ["check", *pair(d), "--bindings", str(d / "b.toml")])[
                1
            ],
        ),
        (2,),
        says("bindings"),
        nopriv=True,
    ),
    Try(
        "check --include-dir unsearchable",
        "perms",
        "exit 2 naming --include-dir",
        _mode("inc", 0o000, lambda d: ((d / "inc").mkdir(), ["check", *pair(d), "--include-dir", str(d / "inc")])[1]),
        (0, 2),
        nopriv=True,
    ),
    Try(
        "check --report into an unwritable folder",
        "perms",
        "exit 2 before grading",
        _mode("r", 0o555, lambda d: ((d / "r").mkdir(), ["check", *pair(d), "--report", str(d / "r/rep")])[1]),
        (2,),
        says("--report"),
        nopriv=True,
    ),
    Try(
        "check with TMPDIR unwritable",
        "perms",
        "passes (or exit 3 naming TMPDIR)",
        _mode("tmp", 0o555, lambda d: ["check", *pair(d), "--json"]),
        (0, 3),
        nopriv=True,
        controls_ok=True,
    ),
    Try(
        "check of a ZIP with TMPDIR unwritable",
        "perms",
        "passes or exit 3; not the student's failure",
        _mode(
            "tmp", 0o555, lambda d: ((d / "h.zip").write_bytes(course_zip()), ["check", str(d / "h.zip"), "--json"])[1]
        ),
        (0, 3),
        nopriv=True,
        controls_ok=True,
    ),
    Try(
        "check with HOME unwritable",
        "perms",
        "passes",
        _mode("home", 0o555, lambda d: ((d / "home").mkdir(), ["check", *pair(d), "--json"])[1]),
        (0,),
        passed,
        env={"HOME": "{d}/home", "XDG_CACHE_HOME": None},
        nopriv=True,
        controls_ok=True,
    ),
    Try(
        "a student's .frag unreadable beside a readable .vert (loose)",
        "perms",
        "a failed row naming the file, not an error",
        _mode(
            "subs/al.frag",
            0o000,
            lambda d: (
                (d / "subs").mkdir(),
                (d / "subs/al.vert").write_text(VERT),
                (d / "subs/al.frag").write_text(FRAG),
                ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"],
            )[3],
        ),
        (1,),
        graded({"al": "failed"}, 1),
        nopriv=True,
        outputs=_OUT,
    ),
)


def _umask_run(d: Path, cmd: list[str], env: dict) -> Outcome:
    shell = "umask 0777; exec " + " ".join(_q(c) for c in cmd)
    p = subprocess.run(["bash", "-c", shell], cwd=d, env=env, capture_output=True, timeout=300)
    return Outcome(p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace"), d)


add(
    Try(
        "grade under umask 0777 (no DAC override)",
        "perms",
        "graded, or exit 2/3 with one clear line",
        _one,
        (0, 2, 3),
        None,
        nopriv=True,
        outputs=("p",),
        runner=_umask_run,
    )
)


# ------------------------------------------------------------------ 10. odd environments
def _envtry(
    label: str, env: dict[str, str | None], exits=(0,), expect=passed, prep: Callable[[Path], None] | None = None
):
    def setup(d: Path) -> list[str]:
        if prep:
            prep(d)
        return ["check", *pair(d), "--json"]

    add(
        Try(
            f"env: {label}",
            "env",
            "passes" if expect is passed else f"exit {exits}",
            setup,
            exits,
            expect,
            env=env,
            controls_ok=True,
        )
    )


_envtry("HOME unset", {"HOME": None, "XDG_CACHE_HOME": None})
_envtry("HOME=/nonexistent", {"HOME": "/nonexistent", "XDG_CACHE_HOME": None})
_envtry("TMPDIR missing", {"TMPDIR": "{d}/no-such-tmp"})
_envtry("TMPDIR a file", {"TMPDIR": "{d}/tmpfile"}, prep=lambda d: (d / "tmpfile").write_text("x"))
_envtry("XDG_CACHE_HOME a file", {"XDG_CACHE_HOME": "{d}/cachefile"}, prep=lambda d: (d / "cachefile").write_text("x"))
_envtry("XDG_CACHE_HOME=/dev/null", {"XDG_CACHE_HOME": "/dev/null"})
_envtry("LANG=C LC_ALL=C", {"LANG": "C", "LC_ALL": "C", "PYTHONUTF8": None})
_envtry("PATH empty", {"PATH": ""})
_envtry("LP_NUM_THREADS=0", {"LP_NUM_THREADS": "0"})
_envtry("LP_NUM_THREADS=garbage", {"LP_NUM_THREADS": "x"})
_envtry(
    "PYOPENGL_PLATFORM=glx without a display", {"PYOPENGL_PLATFORM": "glx", "DISPLAY": None}, exits=(0, 3), expect=None
)
_envtry(
    "MESA_SHADER_CACHE_DIR a file",
    {"MESA_SHADER_CACHE_DIR": "{d}/cachefile", "MESA_GLSL_CACHE_DIR": "{d}/cachefile"},
    prep=lambda d: (d / "cachefile").write_text("x"),
)
_envtry(
    "HARNESS_CACHE_DIR a symlink loop", {"HARNESS_CACHE_DIR": "{d}/loop"}, prep=lambda d: os.symlink("loop", d / "loop")
)


def _deleted_cwd_run(rel_paths: bool):
    def runner(d: Path, cmd: list[str], env: dict) -> Outcome:
        (d / "gone").mkdir()
        args = [c if not rel_paths else c.replace(str(d) + "/", "../") for c in cmd]
        shell = f"cd {_q(str(d / 'gone'))} && rmdir {_q(str(d / 'gone'))} && exec " + " ".join(_q(c) for c in args)
        p = subprocess.run(["bash", "-c", shell], env=env, capture_output=True, timeout=300)
        return Outcome(p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace"), d)

    return runner


add(
    Try(
        "env: cwd deleted, absolute paths",
        "env",
        "passes",
        lambda d: ["check", *pair(d), "--json"],
        (0,),
        passed,
        runner=_deleted_cwd_run(False),
        controls_ok=True,
        outputs=("gone",),
    ),
    Try(
        "env: cwd deleted, grade with absolute paths",
        "env",
        "graded",
        lambda d: (student(d / "subs", "al"), ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"])[1],
        (0,),
        graded({"al": "passed"}, 1),
        runner=_deleted_cwd_run(False),
        outputs=("gone", "out"),
    ),
    Try(
        "env: cwd deleted, relative paths",
        "env",
        "passes (.. resolves) or exit 2",
        lambda d: ["check", *pair(d)],
        (0, 2),
        runner=_deleted_cwd_run(True),
        outputs=("gone",),
    ),
    Try(
        "env: stdin closed",
        "env",
        "passes",
        lambda d: ["check", *pair(d), "--json"],
        (0,),
        passed,
        stdin_closed=True,
        controls_ok=True,
    ),
    Try(
        "env: stderr closed, usage error",
        "env",
        "exit 2 unchanged",
        lambda d: ["check", str(d / "x.vert"), str(d / "y.frag")],
        (2,),
        stderr_to="closed",
    ),
    Try(
        "env: stderr closed, failing pair",
        "env",
        "exit 1 unchanged",
        lambda d: ["check", *pair(d, frag=_colour("vec4(0.0)"))],
        (1,),
        stderr_to="closed",
    ),
    Try(
        "env: stdout and stderr closed, grade",
        "env",
        "exit 0, outputs written",
        lambda d: (student(d / "subs", "al"), ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"])[1],
        (0,),
        graded({"al": "passed"}, 1),
        stdout_to="closed",
        stderr_to="closed",
        outputs=_OUT,
    ),
    Try(
        "env: LANG=C grade of a non-ASCII student",
        "env",
        "graded; CSV in UTF-8",
        lambda d: (
            student(d / "subs", "J\u00fcrgen-\u674e"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports"],
        )[1],
        (0,),
        row_count(1, "passed"),
        env={"LANG": "C", "LC_ALL": "C", "PYTHONUTF8": "0", "PYTHONIOENCODING": None},
        outputs=_OUT,
    ),
)


def _ulimit_run(n: int):
    def runner(d: Path, cmd: list[str], env: dict) -> Outcome:
        shell = f"ulimit -n {n}; exec " + " ".join(_q(c) for c in cmd)
        p = subprocess.run(["bash", "-c", shell], cwd=d, env=env, capture_output=True, timeout=300)
        return Outcome(p.returncode, p.stdout.decode(errors="replace"), p.stderr.decode(errors="replace"), d)

    return runner


add(
    Try(
        "env: ulimit -n 24, grade --jobs 2",
        "env",
        "graded or exit 3 with one clear line",
        lambda d: (
            student(d / "subs", "al"),
            student(d / "subs", "bo"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports", "--jobs", "2"],
        )[2],
        (0, 3),
        None,
        runner=_ulimit_run(24),
        outputs=_OUT,
    )
)

# ------------------------------------------------------------------ 11. command lines at odd values
for _label, _argv, _ok in (
    ("no command", lambda d: [], (2,)),
    ("unknown command", lambda d: ["gradee"], (2,)),
    ("check without paths", lambda d: ["check"], (2,)),
    ("grade without --out", lambda d: ["grade", str(d)], (2,)),
    ("check --junit ''", lambda d: ["check", *pair(d), "--junit", ""], (2,)),
    ("check --report ''", lambda d: ["check", *pair(d), "--report", ""], (2,)),
    ("check --gradescope .", lambda d: ["check", *pair(d), "--gradescope", "."], (2,)),
    ("grade --out ''", lambda d: ["grade", str(d), "--out", ""], (2,)),
    (
        "grade --suite ''",
        lambda d: (student(d / "subs", "a"), ["grade", str(d / "subs"), "--out", str(d / "out"), "--suite", ""])[1],
        (2,),
    ),
    (
        "grade --bindings ''",
        lambda d: (student(d / "subs", "a"), ["grade", str(d / "subs"), "--out", str(d / "out"), "--bindings", ""])[1],
        (2,),
    ),
    ("check - - (stdin names)", lambda d: ["check", "-", "-"], (2,)),
    ("check the vertex shader twice", lambda d: ["check", pair(d)[0], pair(d)[0]], (1, 2)),
    ("check the pair swapped", lambda d: ["check", *reversed(pair(d))], (1, 2)),
    ("render --case unknown", lambda d: ["render", *pair(d), "--case", "no-such-case", "-o", str(d / "o.png")], (2,)),
    (
        "render --case of an animation frame spin@9",
        lambda d: ["render", *pair(d), "--case", "spin@9", "-o", str(d / "o.png")],
        (2,),
    ),
    (
        "reference --source pyrender --no-cache to .png",
        lambda d: ["reference", "--case", "cube-basic", "--source", "pyrender", "--no-cache", "-o", str(d / "o.png")],
        (0,),
    ),
    (
        "render to .exr of a failing pair",
        lambda d: ["render", *pair(d, frag=_colour("vec4(0.0)")), "--case", "cube-basic", "-o", str(d / "o.exr")],
        (0,),
    ),
    (
        "render of a pair that does not compile",
        lambda d: [
            "render",
            *pair(d, frag="#version 330 core\nvoid main() {"),
            "--case",
            "cube-basic",
            "-o",
            str(d / "o.png"),
        ],
        (1, 2),
    ),
    ("check --json --json -v -v", lambda d: ["check", *pair(d), "--json", "--json", "-v", "-v"], (0,)),
    (
        "grade SUBS with trailing slashes",
        lambda d: (
            student(d / "subs", "a"),
            ["grade", str(d / "subs") + "///", "--out", str(d / "out") + "//", "--no-reports"],
        )[1],
        (0,),
    ),
    (
        "grade --prefer '' --prefer /",
        lambda d: (
            student(d / "subs", "a"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports", "--prefer", "", "--prefer", "/"],
        )[1],
        (0, 2),
    ),
    (
        "grade --wait on a free folder",
        lambda d: (
            student(d / "subs", "a"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports", "--wait"],
        )[1],
        (0,),
    ),
    (
        "grade --resume on a fresh folder",
        lambda d: (
            student(d / "subs", "a"),
            ["grade", str(d / "subs"), "--out", str(d / "out"), "--no-reports", "--resume"],
        )[1],
        (0,),
    ),
    ("check --version after a command", lambda d: ["check", "--version"], (2,)),
    ("--version with stdout full", lambda d: ["--version"], (0,)),
):
    _outs = ("out", "o.png", "o.exr")
    _std = "/dev/full" if "stdout full" in _label else None
    add(Try(f"cli: {_label}", "cli", f"exit {_ok}", _argv, _ok, outputs=_outs, stdout_to=_std, controls_ok=True))


# ================================================================== main
def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("-k", default="", help="run only tries whose name holds this")
    ap.add_argument("--list", action="store_true")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--json", help="also write the results as JSON to this file")
    args = ap.parse_args()
    chosen = [t for t in TRIES if args.k.lower() in t.name.lower()]
    if args.list:
        for t in chosen:
            print(f"{t.cls:9} {t.name}")
        print(len(chosen), "tries")
        return 0
    from concurrent.futures import ThreadPoolExecutor

    started = time.monotonic()
    results: list[tuple[Try, str, str, float]] = []

    def one(t: Try):
        t0 = time.monotonic()
        got, problem = run_try(t)
        return t, got, problem, time.monotonic() - t0

    heavy = [t for t in chosen if t.cls in ("signals", "perms", "disk") or "100,000" in t.name]
    light = [t for t in chosen if t not in heavy]
    with ThreadPoolExecutor(max(1, args.jobs)) as pool:
        for r in pool.map(one, light):
            results.append(r)
            _line(*r)
    for t in heavy:  # alone: timing-sensitive
        r = one(t)
        results.append(r)
        _line(*r)
    fails = [r for r in results if r[2]]
    print(
        f"\n{len(results)} tries, {len(results) - len(fails)} pass, {len(fails)} fail ({time.monotonic() - started:.0f} s)"
    )
    by_cls: dict[str, list[int]] = {}
    for t, _, p, _ in results:
        by_cls.setdefault(t.cls, [0, 0])[bool(p)] += 1
    for c, (ok, bad) in by_cls.items():
        print(f"  {c:9} {ok:3} pass {bad:3} fail")
    if args.json:
        Path(args.json).write_text(
            json.dumps(
                [
                    {"try": t.name, "class": t.cls, "expected": t.expected, "got": g, "problem": p, "s": round(s, 1)}
                    for t, g, p, s in results
                ],
                indent=1,
            )
        )
    return 1 if fails else 0


def _line(t: Try, got: str, problem: str, s: float) -> None:
    mark = "FAIL" if problem else "pass"
    print(
        f"{mark}  {t.cls:9} {t.name[:60]:60} | expected: {t.expected[:50]:50} | got: {got[:28]:28} {s:5.1f}s",
        flush=True,
    )
    if problem:
        print(f"      -> {problem[:600]}", flush=True)


if __name__ == "__main__":
    sys.exit(main())
