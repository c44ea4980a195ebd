"""Hostile inputs of issue 24, items 3, 4 (the batch) and 7: no student merged, renamed or lost;
SIGINT and SIGTERM at different moments; a full disk under --out; control characters and
spreadsheet formulas in names.

``SUBMISSIONS``: names that collide once made safe, look alike, or carry controls and formulas,
each with the student id its row must get (literal: a rerun must give the same ids, --resume
depends on it). Every one is a cheap correct copy of the reference pair, so the corpus batch
stays fast. ``RUNS``: `harness grade` of a small class, stopped by a real signal after some rows
landed, or writing to a real small tmpfs (root only), then resumed.
"""

from __future__ import annotations

import csv
import json
import os
import re
import signal
import sqlite3
import subprocess
import time
import unicodedata
from collections.abc import Callable
from pathlib import Path

import pytest
from hostile_corpus import REF_FRAG, REF_VERT, Hostile, Run, course_zip

# ---------------------------------------------------------------- names (SUBMISSIONS)


def _dir(name: str | bytes) -> Callable[[Path], None]:
    def make(root: Path) -> None:
        d = os.path.join(os.fsencode(root), os.fsencode(name))
        os.mkdir(d)
        for stage, data in ((b"task3.vert", REF_VERT), (b"task3.frag", REF_FRAG)):
            with open(os.path.join(d, stage), "wb") as f:
                f.write(data)

    return make


def _loose(stem: str, frag: str = "frag", vert: str = "vert") -> Callable[[Path], None]:
    def make(root: Path) -> None:
        (root / f"{stem}.{vert}").write_bytes(REF_VERT)
        (root / f"{stem}.{frag}").write_bytes(REF_FRAG)

    return make


def _zip(name: str) -> Callable[[Path], None]:
    def make(root: Path) -> None:
        (root / name).write_bytes(course_zip())

    return make


def _fifo_vert(root: Path) -> None:
    os.mkfifo(root / "bs-fifo.vert")
    (root / "bs-fifo.frag").write_bytes(REF_FRAG)


def _link_vert(root: Path) -> None:
    (root / "bs-link.frag").write_bytes(REF_FRAG)
    os.symlink("bs-link.frag", root / "bs-link.vert")


def _with_cpp(root: Path) -> None:
    _loose("bs-cpp")(root)
    (root / "bs-cpp.cpp").write_text("int main() { return 0; }\n")


def _rar(root: Path) -> None:
    (root / "bs-rar.rar").write_bytes(b"Rar!\x1a\x07\x00" + b"\0" * 64)


_P = "passed"
# (what, how it is made, the id its row gets, status, message fragment)
_NAMES: list[tuple[str, Callable[[Path], None], str, str, str]] = [
    ("loose files with a space", _loose("bs a b"), "bs_a_b~94bf29251d", _P, ""),
    ("loose files, the underscore twin", _loose("bs_a_b"), "bs_a_b", _P, ""),
    ("a leading underscore", _dir("_bs-under"), "bs-under~633a15b4c8", _P, ""),
    ("the name without it", _dir("bs-under"), "bs-under", _P, ""),
    ("a folder -rf", _dir("-bs-rf"), "bs-rf~bc6950b1a6", _P, ""),
    ("a formula =", _dir("=bs(1+1)"), "bs_1_1~1a094102e4", _P, ""),
    ("a formula +", _dir("+bs-cmd"), "bs-cmd~2c9445296d", _P, ""),
    ("a formula @", _dir("@bs-sum"), "bs-sum~6a77089ebd", _P, ""),
    ("a formula by tab", _dir("\tbs-tab"), "bs-tab~c85e74fea5", _P, ""),
    ("a formula by CR", _dir("\rbs-cr"), "bs-cr~b2aab9b349", _P, ""),
    ("HYPERLINK formula", _dir('=HYPERLINK("bs.example")'), "HYPERLINK_bs.example~e043613eb0", _P, ""),
    ("a full-width =", _dir("\uff1dbs-wide"), "bs-wide~980002fc30", _P, ""),
    ("a raw ESC", _dir("bs-esc\x1b[31m"), "bs-esc_31m~eb94044b6a", _P, ""),
    ("a right-to-left override", _dir("bs-rlo\u202egpj.exe"), "bs-rlo_gpj.exe~4af00829ba", _P, ""),
    ("a C1 control", _dir("bs-c1\x9b"), "bs-c1~6c0da9cd8c", _P, ""),
    ("a bidi isolate", _dir("bs-bidi\u2066x\u2069"), "bs-bidi_x~f66e84b9f5", _P, ""),
    ("a line separator", _dir("bs-lsep\u2028x"), "bs-lsep_x~e683bcae34", _P, ""),
    ("a line feed forging a verdict", _dir("bs-lf\nVerdict: PASS"), "bs-lf_Verdict_PASS~1bd982b9f8", _P, ""),
    ("byte ff", _dir(b"bs-caf\xff"), "bs-caf~a977f1846f", _P, ""),
    ("byte fe, the same once escaped lossily", _dir(b"bs-caf\xfe"), "bs-caf~d69a023b42", _P, ""),
    ("a backslash-x-ff that reads as byte ff", _dir("bs-caf\\xff"), "bs-caf_xff~426a0aa93b", _P, ""),
    ("upper case", _dir("BS-Case"), "BS-Case", _P, ""),
    ("lower case", _dir("bs-case"), "bs-case", _P, ""),
    ("é composed (NFC)", _dir(unicodedata.normalize("NFC", "bs-\u00e9")), "bs-~186b1ecb21", _P, ""),
    ("é decomposed (NFD)", _dir(unicodedata.normalize("NFD", "bs-\u00e9")), "bs-e~29403bd63d", _P, ""),
    (
        "over 100 characters, one",
        _dir("bs-long-" + "x" * 150 + "1"),
        "bs-long-" + "x" * 72 + "~449c9e3e21",
        _P,
        "",
    ),
    (
        "over 100 characters, the same but its end",
        _dir("bs-long-" + "x" * 150 + "2"),
        "bs-long-" + "x" * 72 + "~d4d5bbc80b",
        _P,
        "",
    ),
    ("a trailing dot", _dir("bs-dot."), "bs-dot~054bf29307", _P, ""),
    ("an emoji", _dir("bs-\U0001f600"), "bs-~053e2a2ab1", _P, ""),
    ("200 characters", _dir("bs-" + "y" * 200), "bs-" + "y" * 77 + "~8b9b4e0d31", _P, ""),
    ("a double quote", _dir('bs-dquote"x'), "bs-dquote_x~55b650e6e0", _P, ""),
    ("CSV separators", _dir("bs;semi,comma"), "bs_semi_comma~ea668cad34", _P, ""),
    ("a byte and an override", _dir(b"bs-mix\xff\xe2\x80\xae"), "bs-mix~61fb314a70", _P, ""),
    # one stem, several entries: graded apart, the folder keeps the id
    ("a folder", _dir("bs-dup"), "bs-dup", _P, ""),
    ("a ZIP beside the folder", _zip("bs-dup.zip"), "bs-dup~zip", _P, ""),
    ("loose files beside both", _loose("bs-dup"), "bs-dup~files", _P, ""),
    ("a folder named like a ZIP", _dir("bs-y.zip"), "bs-y.zip", _P, ""),
    ("a ZIP of that name", _zip("bs-y.zip.zip"), "bs-y.zip~zip", _P, ""),
    ("a ZIP in capitals beside a folder", _zip("bs-up.ZIP"), "bs-up~ZIP", _P, ""),
    ("... and the folder", _dir("bs-up"), "bs-up", _P, ""),
    ("a RAR beside a folder", _rar, "bs-rar~rar", "failed", "not accepted"),
    ("... and the folder", _dir("bs-rar"), "bs-rar", _P, ""),
    # loose files: one row per stem, whatever kind of file each is
    ("a FIFO .vert beside a regular .frag", _fifo_vert, "bs-fifo", "failed", "not a regular file"),
    ("a symbolic link .vert beside its .frag", _link_vert, "bs-link", "failed", "symbolic link"),
    ("a .cpp beside the pair", _with_cpp, "bs-cpp", _P, ""),
    ("stems with a second dot", _loose("bs-multi", vert="v2.vert"), "bs-multi", _P, ""),
    ("generic .glsl names", _loose("bs-glsl", vert="vert.glsl", frag="frag.glsl"), "bs-glsl", _P, ""),
]

SUBMISSIONS: list[Hostile] = [
    Hostile(f"batchsafe name: {what}", make, sid, status, fragment) for what, make, sid, status, fragment in _NAMES
]


# ---------------------------------------------------------------- signals and full disks (RUNS)

CLASS = 12  # students of a run's class: a signal after 1-3 rows leaves most still to grade


def _class(d: Path, n: int = CLASS) -> Path:
    subs = d / "subs"
    subs.mkdir(exist_ok=True)
    for i in range(n):
        (subs / f"s{i:02d}.vert").write_bytes(REF_VERT)
        (subs / f"s{i:02d}.frag").write_bytes(REF_FRAG)
    return subs


def _argv(*extra: str, n: int = CLASS) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        return ["grade", str(_class(d, n)), "--out", str(d / "out"), "--timeout", "60", *extra]

    return argv


def stored(out: Path) -> dict[str, tuple[str, int]]:
    """student -> (status, attempts) of every row in OUT's store."""
    try:
        db = sqlite3.connect(f"file:{out / 'results.sqlite'}?mode=ro", uri=True, timeout=5)
        try:
            return {s: (st, a) for s, st, a in db.execute("SELECT student, status, attempts FROM submissions")}
        finally:
            db.close()
    except sqlite3.Error:
        return {}


def csv_rows(out: Path) -> dict[str, dict]:
    with (out / "results.csv").open(encoding="utf-8", newline="") as f:
        return {r["student"]: r for r in csv.DictReader(f)}


def _signal(sig: int, rows: int, twice: bool = False, delay: float = 0.0):
    """Run the command, send ``sig`` to its process group (as a terminal's Ctrl-C does) once
    ``rows`` rows are stored (or after ``delay`` s with rows 0), a second one at once with ``twice``."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        out = d / "out"
        p = subprocess.Popen(
            cmd, cwd=d, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
        deadline = time.monotonic() + 240
        if rows == 0:  # once the run holds its output folder: its workers are starting
            while time.monotonic() < deadline and p.poll() is None and not (out / ".lock").exists():
                time.sleep(0.02)
            time.sleep(delay)
        else:
            while time.monotonic() < deadline and p.poll() is None and len(stored(out)) < rows:
                time.sleep(0.05)
        assert p.poll() is None, "the batch ended before the signal"
        before = len(stored(out))
        os.killpg(p.pid, sig)
        if twice:
            time.sleep(0.05)
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                pass
        stdout, stderr = p.communicate(timeout=120)
        done = subprocess.CompletedProcess(cmd, p.returncode, stdout, stderr)
        done.rows_at_signal = before  # type: ignore[attr-defined]
        done.env = env  # type: ignore[attr-defined]
        return done

    return run


def _resumes(d: Path, p, n: int = CLASS, reports: bool = True) -> None:
    """The outputs list the rows that landed, and --resume completes the class without
    regrading them."""
    out = d / "out"
    kept = stored(out)
    assert kept and len(kept) < n, kept
    assert len(kept) >= getattr(p, "rows_at_signal", 0)
    table = csv_rows(out)
    assert set(table) == set(kept), (sorted(table), sorted(kept))
    assert {tc for tc in re.findall(r'classname="([^"]+)"', (out / "junit.xml").read_text())} == set(kept)
    assert {q.name for q in (out / "gradescope").iterdir()} == set(kept)
    if reports:
        assert all(s in (out / "index.html").read_text(encoding="utf-8") for s in kept)
    assert not (out / ".work").exists() or not any((out / ".work").iterdir()), "scratch left behind"
    again = subprocess.run(
        [*p.args, "--resume"], cwd=d, capture_output=True, text=True, timeout=600, env=getattr(p, "env", None)
    )
    assert again.returncode == 0 and "Traceback" not in again.stderr, again.stderr[-2000:]
    after = stored(out)
    assert len(after) == n and all(st == "passed" for st, _ in after.values()), after
    assert all(after[s][1] == a for s, (st, a) in kept.items() if st == "passed"), "a kept row was graded again"
    assert len(csv_rows(out)) == n


def _interrupted(code: int, n: int = CLASS, reports: bool = True):
    def verify(d: Path, p) -> None:
        assert "stopped by" in p.stderr and "--resume" in p.stderr, p.stderr
        _resumes(d, p, n, reports)

    return verify


def _before_any_row(d: Path, p) -> None:
    assert "stopped by SIGINT" in p.stderr, p.stderr
    assert len(stored(d / "out")) < CLASS


RUNS: list[Run] = [
    Run(
        "batchsafe: SIGINT after 1 row",
        _argv(),
        (130,),
        "stopped by SIGINT",
        _interrupted(130),
        _signal(signal.SIGINT, 1),
    ),
    Run(
        "batchsafe: SIGINT after 3 rows",
        _argv(),
        (130,),
        "stopped by SIGINT",
        _interrupted(130),
        _signal(signal.SIGINT, 3),
    ),
    Run(
        "batchsafe: SIGTERM after 1 row",
        _argv(),
        (143,),
        "stopped by SIGTERM",
        _interrupted(143),
        _signal(signal.SIGTERM, 1),
    ),
    Run(
        "batchsafe: SIGTERM after 3 rows",
        _argv(),
        (143,),
        "stopped by SIGTERM",
        _interrupted(143),
        _signal(signal.SIGTERM, 3),
    ),
    Run(
        "batchsafe: Ctrl-C twice",
        _argv(),
        (130,),
        "stopped by SIGINT",
        _interrupted(130),
        _signal(signal.SIGINT, 2, twice=True),
    ),
    Run(
        "batchsafe: SIGINT with two workers",
        _argv("--jobs", "2"),
        (130,),
        "stopped by SIGINT",
        _interrupted(130),
        _signal(signal.SIGINT, 2),
    ),
    Run(
        "batchsafe: SIGINT without reports",
        _argv("--no-reports"),
        (130,),
        "stopped by SIGINT",
        _interrupted(130, reports=False),
        _signal(signal.SIGINT, 2),
    ),
    Run(
        "batchsafe: SIGINT while starting",
        _argv(),
        (130,),
        "stopped by SIGINT",
        _before_any_row,
        _signal(signal.SIGINT, 0),
    ),
]


def _fill(folder: Path) -> None:
    """Write into ``folder`` until its disk is full."""
    fd = os.open(folder / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        while True:
            os.write(fd, b"\0" * 4096)
    except OSError:
        pass
    finally:
        os.close(fd)


def _full_disk(size: str, fill: bool = False):
    """Run the command with OUT a real tmpfs of ``size`` (``fill``: filled before the start),
    then give it room and run it again with --resume; the mount is undone whatever happens."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        out = d / "out"
        out.mkdir()
        m = subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(out)], capture_output=True)
        if m.returncode:
            pytest.skip(f"a tmpfs cannot be mounted here (root only): {m.stderr.decode().strip()}")
        try:
            if fill:
                _fill(out)
            p = subprocess.run(cmd, cwd=d, env=env, capture_output=True, text=True, timeout=600)
            p.kept = stored(out)  # type: ignore[attr-defined]
            if fill:
                (out / "filler").unlink()
            subprocess.run(["mount", "-o", "remount,size=32m", str(out)], check=True)
            p.resumed = subprocess.run(  # type: ignore[attr-defined]
                [*cmd, "--resume"], cwd=d, env=env, capture_output=True, text=True, timeout=600
            )
            p.after = stored(out)  # type: ignore[attr-defined]
            p.table = csv_rows(out)  # type: ignore[attr-defined]
        finally:
            subprocess.run(["umount", "-l", str(out)], capture_output=True)
        return p

    return run


def _full_then_resumed(d: Path, p) -> None:
    assert "graded, their rows kept in" in p.stderr and "--resume" in p.stderr, p.stderr
    m = re.search(r"(\d+) of this run's (\d+) submissions graded", p.stderr)
    assert m and int(m.group(1)) == len(p.kept) <= int(m.group(2)) == CLASS, (p.stderr, p.kept)
    r = p.resumed
    assert r.returncode == 0 and "Traceback" not in r.stderr, r.stderr[-2000:]
    assert len(p.after) == CLASS and all(st == "passed" for st, _ in p.after.values()), p.after
    assert all(p.after[s][1] == 1 for s in p.kept), "a row kept on the full disk was graded again"
    assert sorted(p.table) == sorted(p.after)


RUNS += [
    Run(
        f"batchsafe: full disk, {size} tmpfs {' '.join(extra)}{', full at the start' if fill else ''}".strip(),
        _argv(*extra),
        (3,),
        "the disk of the output folder is full",
        _full_then_resumed,
        _full_disk(size, fill),
    )
    for size, extra, fill in [
        ("256k", (), False),
        ("256k", ("--no-reports",), False),
        ("128k", ("--no-reports",), False),
        ("512k", ("--no-reports", "--jobs", "2"), False),
        ("1m", (), False),
        ("256k", ("--no-reports",), True),
        ("64k", (), False),
    ]
]


# ---------------------------------------------------------------- damaged rows in the store


def _damage(how: str) -> Callable[[Path], None]:
    def damage(out: Path) -> None:
        db = sqlite3.connect(out / "results.sqlite")
        with db:
            if how == "score":
                db.execute("UPDATE submissions SET score = 'abc' WHERE student = 's00'")
            elif how == "blob":
                db.execute("UPDATE submissions SET result_json = ? WHERE student = 's00'", (b"\xff\xfe{",))
            else:
                db.execute("UPDATE submissions SET result_json = ? WHERE student = 's00'", (how,))
        db.close()

    return damage


def _damaged_row(damage: Callable[[Path], None], late: bool):
    """Grade a class of 4, damage s00's stored row, then grade again: the whole class (--resume)
    or, ``late``, a folder of one late hand-in, so the damaged row is one this run does not grade."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        out = d / "out"
        first = subprocess.run(cmd, cwd=d, env=env, capture_output=True, text=True, timeout=600)
        assert first.returncode == 0, first.stderr[-2000:]
        damage(out)
        again = list(cmd)
        if late:
            late_dir = d / "late"
            late_dir.mkdir()
            (late_dir / "s03.vert").write_bytes(REF_VERT)
            (late_dir / "s03.frag").write_bytes(REF_FRAG)
            again[again.index(str(d / "subs"))] = str(late_dir)
        p = subprocess.run([*again, "--resume"], cwd=d, env=env, capture_output=True, text=True, timeout=600)
        return p

    return run


def _damaged_verify(late: bool):
    def verify(d: Path, p) -> None:
        out = d / "out"
        table = csv_rows(out)
        assert sorted(table) == ["s00", "s01", "s02", "s03"], table
        junit = (out / "junit.xml").read_text(encoding="utf-8")
        assert all(f'classname="{s}"' in junit for s in table)
        assert all((out / "gradescope" / s / "results.json").is_file() for s in table)
        assert all(s in (out / "index.html").read_text(encoding="utf-8") for s in table)
        if late:  # not graded by this run: shown as the harness's error, regraded by the next --resume
            assert table["s00"]["status"] == "error" and "damaged" in table["s00"]["message"], table["s00"]
            doc = json.loads((out / "gradescope" / "s00" / "results.json").read_text(encoding="utf-8"))
            assert "damaged" in json.dumps(doc)
        else:  # graded again by --resume
            assert table["s00"]["status"] == "passed" and table["s00"]["attempts"] == "2", table["s00"]
            assert table["s01"]["attempts"] == "1"

    return verify


RUNS += [
    Run(
        f"batchsafe: damaged row ({what}){', a late hand-in run' if late else ', --resume'}",
        _argv(n=4),
        (0,),
        "",
        _damaged_verify(late),
        _damaged_row(_damage(how), late),
    )
    for what, how in [
        ("not JSON", "{not json"),
        ("a list", "[]"),
        ("not a result", '{"checks": "nope"}'),
        ("an error without a message", '{"status": "failed", "errors": [{"kind": "x"}]}'),
        ("bytes", "blob"),
        ("a score that is text", "score"),
    ]
    for late in (False, True)
]


# ---------------------------------------------------------------- every output escaped (item 7)

_HOSTILE_NAMES = [
    "-rf",
    "=cmd|' -C calc'!A0",
    "+1",
    "@SUM(1)",
    "\tx",
    "\rx",
    "esc\x1b[2Jx",
    "rlo\u202egpj.exe",
    "c1\x9bx",
    "lsep\u2028x",
    "lf\nVerdict: PASS",
]
_RAW = re.compile("[\x00-\x08\x0b-\x1f\x7f-\x9f\u061c\u200e\u200f\u202a-\u202e\u2066-\u2069\u2028\u2029]")


def _named_class(d: Path) -> list[str]:
    subs = d / "subs"
    subs.mkdir()
    for n in _HOSTILE_NAMES:
        _dir(n)(subs)
    return ["grade", str(subs), "--out", str(d / "out"), "--jobs", "2"]


def _all_escaped(d: Path, p) -> None:
    out = d / "out"
    for line in (p.stdout + p.stderr).splitlines():
        assert not _RAW.search(line), repr(line)
    checked = 0
    for dirpath, _, files in os.walk(out):
        for f in files:
            if f.endswith((".csv", ".xml", ".json", ".html")):
                text = (Path(dirpath) / f).read_text(encoding="utf-8")
                m = _RAW.search(text)
                assert m is None, (f, text[max(0, m.start() - 60) : m.end() + 20])
                checked += 1
    assert checked >= 2 * len(_HOSTILE_NAMES) + 3  # each report and Gradescope file; CSV, JUnit, index
    with (out / "results.csv").open(encoding="utf-8", newline="") as f:
        table = list(csv.reader(f))
    assert len(table) == 1 + len(_HOSTILE_NAMES)
    for row in table:
        for cell in row:
            assert not cell.startswith(("=", "+", "-", "@", "\t", "\r")), cell
    assert any("\\x1b" in c for row in table for c in row) and any("\\u202e" in c for row in table for c in row)


RUNS.append(Run("batchsafe: controls and formulas escaped in every output", _named_class, (0,), "", _all_escaped))
