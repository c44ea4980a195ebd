"""Grade a folder of submissions: one isolated task per student, results stored as they land.

A submissions folder holds one entry per student: a ZIP archive (``alice.zip``), a folder
(``alice/``) or loose shader files sharing a name (``alice.vert`` + ``alice.frag``). Entries
are graded in sorted order by a pool of long-lived worker processes (one Checker each, GL
context reused) or, with a dask address, by the same task on a dask.distributed cluster.
Each finished submission is written to the SQLite store at once; ``resume`` skips those
whose content, harness version, suite and options are unchanged (:func:`options_hash` says
which options) and whose status the policy keeps (harness problems and time-outs are graded
again, :mod:`harness.status`).

The output folder belongs to one run at a time: :func:`lock_output` holds ``OUT/.lock``
(``fcntl.flock``) for the whole run, and a second run on the same folder refuses at once
(exit 2, naming the folder and the other run's pid) or, with ``wait``, waits for it. Each run's
scratch space is its own (``OUT/.work/<pid>-<random>/``), removed by that run only.

Per-student problems never stop the batch: a file that cannot be read is that student's row
(status failed, "X cannot be read: Permission denied"), a report that cannot be written is a
note on the row, a bug while hashing one submission a harness error for that one. Students'
reports go to ``OUT/students/<student>/``, so no student id can take a name the harness writes.
"""

from __future__ import annotations

import errno
import fcntl
import hashlib
import json
import os
import shutil
import stat
import sys
import tempfile
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness import __version__
from harness.atomic import replace_dir
from harness.batch.cluster import run_dask
from harness.batch.local import run_local
from harness.batch.names import readable_name
from harness.batch.options import BatchOptions
from harness.batch.stop import DiskFull, deferred, disk_full
from harness.batch.store import DB_NAME, Row, Store
from harness.batch.submissions import Submission, UnreadableSubmission, content_hash, refused
from harness.batch.task import DEFAULT_CHECKER, verdict
from harness.errors import UsageError, shown
from harness.result import CheckResult
from harness.submission.limits import MAX_SOURCE
from harness.submission.pairing import DEFAULT_PREFERENCE
from harness.submission.unpack import (
    safe_relpath,
)

WORK_DIR = ".work"  # scratch space inside the output folder: one folder per run, removed at its end
LOCK_NAME = ".lock"  # flock'ed by the run that owns the output folder; holds its pid
STUDENTS_DIR = "students"  # OUT/students/<student>/index.html: the students' reports
GRADESCOPE_DIR = "gradescope"  # OUT/gradescope/<student>/results.json
OUTPUT_FILES = ("results.csv", "junit.xml", "index.html", DB_NAME)  # the harness's own files in OUT


@dataclass
class Outcome:
    student: str
    row: Row
    reused: bool = False


def options_hash(options: dict[str, Any], timeout: float | None = None) -> str:
    """What, besides the submission, harness and suite (its own hash: cases, rubric and
    diagnoses), changes a grade: the time and memory limits (a shader near the limit passes or
    times out), the bindings, the pair preference, the include folders' files, the size limits,
    the checker. Paths of scratch space and caches are not part of it."""
    doc = {
        "timeout": None if timeout is None else float(timeout),
        "memory_limit": options.get("memory_limit"),
        "bindings": sorted((options.get("bindings") or {}).items()),
        "preference": list(options.get("preference") or DEFAULT_PREFERENCE),
        "max_source": options.get("max_source", MAX_SOURCE),
        "limits": options.get("limits", {}),
        "checker": options.get("checker") or DEFAULT_CHECKER,
        "include": [],
    }
    if options.get("framework"):  # a hand-in's grade also depends on the framework and the native code
        doc["host"] = {k: options.get(k) for k in ("framework_hash", "native_hash", "sandbox")}
    cap = options.get("max_source", MAX_SOURCE)
    for d in options.get("include_dirs") or []:
        d = Path(d)
        files = sorted(q for q in d.rglob("*") if q.is_file()) if d.is_dir() else []
        listed = []
        for q in files:
            try:
                digest = _include_digest(q, cap)
            except OSError as e:
                raise UsageError(f"--include-dir {d}: {q} cannot be read ({e.strerror})") from None
            listed.append([readable_name(q.relative_to(d).as_posix()), digest])
        doc["include"].append([readable_name(str(d)), listed])
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def _include_digest(path: Path, cap: int) -> str:
    """One include folder file's part of the options hash, reading at most ``cap`` + 1 bytes.

    A file over the cap is hashed as "over the cap", not read: discovery refuses to include any
    file over it whatever it holds (submission/includes.py reads cap + 1 bytes and says "is over
    N KiB"), so its content cannot change a grade, while shrinking it under the cap changes the
    digest. A 3 GiB file in an include folder cost 11 s of hashing before; now one fstat."""
    fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0))
    with os.fdopen(fd, "rb") as f:
        st = os.fstat(f.fileno())
        if not stat.S_ISREG(st.st_mode):  # swapped for a FIFO or a device since the listing
            return "not a regular file"
        data = b"" if st.st_size > cap else f.read(cap + 1)
    if st.st_size > cap or len(data) > cap:
        return "over the cap"
    return hashlib.sha256(data).hexdigest()


# ---------------------------------------------------------------- the output folder

_HELD: dict[str, list] = {}  # resolved output folder -> [lock file, depth]: this process's locks


def _say(message: str) -> None:
    print(f"harness grade: {message}", file=sys.stderr, flush=True)


@contextmanager
def lock_output(out: str | Path, wait: bool = False, on_wait: Callable[[str], None] | None = _say) -> Iterator[Path]:
    """Hold the output folder for this run (created if need be): ``OUT/.lock``, flock'ed.

    Another run holding it: UsageError (exit 2) naming the folder and its pid, or with
    ``wait`` a message to ``on_wait`` and a wait until it ends. Re-entrant in one process (the
    command holds it around the batch and the outputs). The lock file stays: removing it would
    let a waiting run and a new one lock two different files."""
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        if disk_full(e):
            raise DiskFull(f"the output folder {readable_name(str(out))}") from None
        raise UsageError(
            f"--out {out}: cannot create the output folder ({e.strerror}); give a folder you can write"
        ) from None
    if not out.is_dir():
        raise UsageError(f"--out {out}: not a folder; give an output folder")
    key = str(out.resolve())
    held = _HELD.get(key)
    if held is not None:
        held[1] += 1
        try:
            yield out
        finally:
            held[1] -= 1
        return
    path = out / LOCK_NAME
    try:
        fd = os.open(path, os.O_RDWR | os.O_CREAT | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_CLOEXEC", 0), 0o644)
    except OSError as e:
        if disk_full(e):
            raise DiskFull(f"{readable_name(str(path))}") from None
        raise UsageError(
            f"--out {out}: cannot write in the output folder ({e.strerror}); give a folder you can write"
        ) from None
    f = os.fdopen(fd, "r+", encoding="utf-8")
    try:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            other = _holder(f)
            if not wait:
                raise UsageError(
                    f"{out} is in use by another `harness grade` run ({other}); wait for it to finish, "
                    "run again with --wait to wait for it, or give another --out"
                ) from None
            if on_wait is not None:
                on_wait(f"waiting for the other `harness grade` run ({other}) on {out} to finish")
            fcntl.flock(f, fcntl.LOCK_EX)
        try:  # the pid is for the other run's message only: a full disk does not stop this one here
            f.seek(0)
            f.truncate()
            f.write(f"{os.getpid()}\n")
            f.flush()
        except OSError:
            pass
        _HELD[key] = [f, 1]
        try:
            yield out
        finally:
            del _HELD[key]
    finally:
        try:
            f.close()  # releases the lock
        except OSError:  # the pid that did not fit (a full disk) is flushed here: dropped, the lock released
            pass


def _holder(f) -> str:
    try:
        f.seek(0)
        pid = f.read(32).strip()
    except (OSError, ValueError):
        pid = ""
    return f"pid {pid}" if pid.isdigit() else "pid unknown"


def check_output_folder(out: Path) -> None:
    """UsageError (before any grading) where a name the harness writes in OUT is taken by
    something else, e.g. a folder an earlier version wrote for a student named results.csv."""
    from harness.report.class_index import ASSETS

    for name in OUTPUT_FILES:
        p = out / name
        if p.is_symlink() or (p.exists() and not p.is_file()):
            raise UsageError(
                f"{p} is not a file (an earlier version's report folder for a student named {name}?); "
                f"move it away: the harness writes its {name} there"
            )
    for name in (STUDENTS_DIR, GRADESCOPE_DIR, ASSETS, WORK_DIR):
        p = out / name
        if p.is_symlink() or (p.exists() and not p.is_dir()):
            raise UsageError(f"{p} is not a folder; move it away: the harness writes its {name}/ there")


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def _make_scratch(out: Path) -> Path:
    """This run's own scratch folder, ``OUT/.work/<pid>-<random>``. A folder there whose run
    has died (killed before it could clean up) is removed: the lock says no other run is here."""
    work = out / WORK_DIR
    try:
        work.mkdir(exist_ok=True)
        for d in work.iterdir():
            pid = d.name.partition("-")[0]
            if pid.isdigit() and int(pid) != os.getpid() and not _alive(int(pid)):
                shutil.rmtree(d, ignore_errors=True)
        return Path(tempfile.mkdtemp(prefix=f"{os.getpid()}-", dir=work))
    except OSError as e:
        if disk_full(e):
            raise DiskFull(f"the scratch folder {WORK_DIR}/") from None
        if e.errno in (errno.EACCES, errno.EPERM, errno.EROFS):  # made unwritable since --out was checked
            raise UsageError(
                f"--out {shown(out)}: cannot write in {shown(work)} ({(e.strerror or str(e)).lower()}); "
                "choose a folder you may write in"
            ) from None
        raise


# ---------------------------------------------------------------- the batch


def _suite_hash(suite: str | None) -> str:
    """The suite's content hash, extended by the data files grading reads beside it (the
    rubric and the diagnosis catalogue), so that a changed rubric regrades on --resume."""
    from harness.scene.suite import DEFAULT_SUITE, SCENES_DIR, load_suite

    s = load_suite(DEFAULT_SUITE if suite is None else suite)
    h = hashlib.sha256(s.content_hash().encode())
    extra = [SCENES_DIR / "diagnoses.toml"]
    try:
        from harness.judge.rubric import rubric_path

        extra.append(rubric_path(s))
    except Exception:
        pass
    for p in extra:
        if p.is_file():
            h.update(p.name.encode() + b"\0" + p.read_bytes())
    return h.hexdigest()[:16]


def _report_present(out: Path, row: Row) -> bool:
    return (
        bool(row.report_path) and row.report_path.startswith(f"{STUDENTS_DIR}/") and (out / row.report_path).is_file()
    )


def grade_batch(
    subs: list[Submission], opts: BatchOptions, on_done: Callable[[Outcome], None] | None = None
) -> list[Outcome]:
    """Grade every submission (sorted), writing each row to ``OUT/results.sqlite`` as it lands.

    Holds the output folder's lock throughout (UsageError when another run holds it)."""
    out = Path(opts.out_dir)
    with lock_output(out, opts.wait):
        check_output_folder(out)
        scratch = _make_scratch(out)
        try:
            return _grade(subs, opts, out, scratch, on_done)
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
            try:
                (out / WORK_DIR).rmdir()  # only when no other scratch is left in it
            except OSError:
                pass


def _grade(
    subs: list[Submission], opts: BatchOptions, out: Path, scratch: Path, on_done: Callable[[Outcome], None] | None
) -> list[Outcome]:
    task_opts = opts.task_options(str(scratch.resolve()) if opts.dask is None else None)
    s_hash = _suite_hash(opts.suite)
    o_hash = options_hash(task_opts, opts.timeout)
    subs = sorted(subs, key=lambda s: s.student)
    outcomes: dict[str, Outcome] = {}
    todo: list[tuple[Submission, str]] = []
    direct: list[tuple[Submission, str, dict[str, Any]]] = []  # verdicts the parent gives itself
    store = Store(out)

    def record(sub: Submission, h: str, res: dict[str, Any]) -> None:
        with deferred():  # a signal waits until the row is stored (or not at all): never half a row
            _record(sub, h, res)

    def _record(sub: Submission, h: str, res: dict[str, Any]) -> None:
        if res.get("disk_full"):  # the child could not write: the batch stops, this row is not stored
            raise DiskFull(res["disk_full"])
        notes = list(res.get("notes") or [])
        report_path = None
        if opts.reports:
            try:
                report_path = _write_report_files(out, scratch, sub.student, res)
            except Exception as e:  # one report never stops the batch: the row says why it is missing
                if disk_full(e):  # ... but a full disk stops it: every later one would fail too
                    raise DiskFull(f"{sub.student}'s report in {STUDENTS_DIR}/") from None
                notes.append(f"the report could not be written: {type(e).__name__}: {e}")
        row = store.put(
            sub.student,
            sub.source,
            h,
            __version__,
            s_hash,
            o_hash,
            res["result"],
            notes,
            res.get("timings") or {},
            report_path,
        )
        outcomes[sub.student] = Outcome(sub.student, row)
        if on_done:
            on_done(outcomes[sub.student])

    try:
        for sub in subs:
            try:
                h = content_hash(sub, opts.limits)
            except UnreadableSubmission as e:  # the student's to fix: a row, and the batch goes on
                sub, h = refused(sub, str(e)), _problem_hash(str(e))
                doc = verdict("failed", "discovery", str(e), task_opts, file=e.file)
            except Exception as e:  # a harness bug with this one submission: its row says so
                h = _problem_hash(f"{type(e).__name__}: {e}")
                doc = verdict("error", "harness", f"hashing the submission failed: {type(e).__name__}: {e}", task_opts)
            else:
                doc = None
            row = store.is_current(sub.student, h, __version__, s_hash, o_hash) if opts.resume else None
            if row is not None and opts.reports and not _report_present(out, row):
                row = None  # graded without a report (--no-reports) or its report is gone: again
            if row is not None:
                outcomes[sub.student] = Outcome(sub.student, row, reused=True)
                if on_done:
                    on_done(outcomes[sub.student])
            elif doc is not None:
                direct.append((sub, h, {"result": doc, "notes": [], "report_files": None, "timings": {}}))
            else:
                todo.append((sub, h))

        for sub, h, res in direct:
            record(sub, h, res)
        if todo:
            if opts.dask is not None:  # an empty address is a usage error (argparse), never "no cluster"
                run_dask(todo, opts, task_opts, record)
            else:
                run_local(todo, opts, task_opts, record, scratch)
    finally:
        store.close()
    return [outcomes[s.student] for s in subs if s.student in outcomes]


def _problem_hash(message: str) -> str:
    """The content hash of a submission that could not be hashed: the same while the problem
    is, so --resume keeps its row; any readable content differs, so a fix is graded."""
    return "unreadable-" + hashlib.sha256(message.encode("utf-8", "backslashreplace")).hexdigest()[:21]


def _write_report_files(out: Path, scratch: Path, student: str, res: dict[str, Any]) -> str | None:
    """Move (or write) the student's report to ``OUT/students/<student>/``; its path relative
    to OUT, or None where none could be placed there."""
    files = res.get("report_files")
    (out / STUDENTS_DIR).mkdir(exist_ok=True)
    target = out / STUDENTS_DIR / student
    rel = f"{STUDENTS_DIR}/{student}"
    name = res.get("report_name") or "index.html"
    handed = Path(res["report_dir"]).resolve() if res.get("report_dir") else None
    if handed is not None and handed.parent.parent == scratch.resolve():  # a local worker's folder
        try:
            replace_dir(handed, target)
        except FileExistsError:
            return None
        finally:
            shutil.rmtree(handed.parent, ignore_errors=True)
        return f"{rel}/{name}"
    if not files:
        # timeouts, crashes, unreadable files: the parent writes the report from the verdict
        from harness.report.html import write_submission_report

        write_submission_report(CheckResult.from_json(res["result"]), target, title=student)
        return f"{rel}/index.html"
    tmp = scratch / f"report-{student}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for name_, data in files.items():
        p = tmp.joinpath(*safe_relpath(name_).parts)  # the names come from our own report module
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)

    try:
        replace_dir(tmp, target)
    except FileExistsError:
        shutil.rmtree(tmp, ignore_errors=True)
        return None
    return f"{rel}/{name}"
