"""Grade a folder of submissions: one isolated task per student, results stored as they land.

A submissions folder holds one entry per student: a ZIP archive (``alice.zip``), a folder
(``alice/``) or loose shader files sharing a name (``alice.vert`` + ``alice.frag``). Entries
are graded in sorted order by a pool of long-lived worker processes (one Checker each, GL
context reused) or, with a dask address, by the same task on a dask.distributed cluster.
Each finished submission is written to the SQLite store at once; ``resume`` skips those
whose content, harness version, suite and options are unchanged.
"""
from __future__ import annotations

import hashlib
import json
import os
import queue
import re
import shutil
import stat
import threading
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Iterable

from harness import __version__
from harness.atomic import replace_dir
from harness.result import CheckResult
from harness.submission.discovery import DEFAULT_PREFERENCE, MAX_SOURCE, STAGE_EXTENSIONS, GENERIC_EXTENSIONS
from harness.batch.store import Row, Store
from harness.submission.unpack import ARCHIVE_SUFFIXES, DEFAULT_LIMITS, Limits, UnpackError, safe_relpath
from harness.batch.worker import DEFAULT_MEMORY_LIMIT, WorkerError, WorkerProcess, read_tree, run_isolated_task, verdict

WORK_DIR = ".work"  # scratch space inside the output folder, removed at the end


@dataclass
class Submission:
    student: str  # safe for file names: [A-Za-z0-9._-]
    kind: str  # zip / dir / files / refused
    paths: list[Path]
    problem: str | None = None  # why it is refused before grading (kind == "refused")

    @property
    def source(self) -> str:
        return ", ".join(str(p) for p in self.paths)


@dataclass
class Outcome:
    student: str
    row: Row
    reused: bool = False


def safe_student_id(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "student"
    return s[:100]


def _stem(name: str) -> str:
    return name.split(".", 1)[0] if not name.startswith(".") else name


def find_submissions(root: str | Path, skipped: list[str] | None = None) -> list[Submission]:
    """The submissions folder's entries, one per student, sorted by student id.

    Other files (a README, a script) are not submissions; their names go to ``skipped``.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root} is not a folder of submissions")
    subs: dict[str, Submission] = {}
    loose: dict[str, list[Path]] = {}

    def add(sid: str, sub: Submission) -> None:
        base, n = sid, 2
        while sid in subs:
            sid = f"{base}-{n}"
            n += 1
        sub.student = sid
        subs[sid] = sub

    for p in sorted(root.iterdir(), key=lambda x: x.name):
        name = p.name
        if name.startswith(".") or name in ("__MACOSX", "Thumbs.db", "desktop.ini"):
            continue
        if p.is_symlink():
            add(safe_student_id(_stem(name)), Submission("", "refused", [p],
                f"{name} is a symbolic link; hand in the real file or folder"))
        elif p.is_dir():
            add(safe_student_id(name), Submission("", "dir", [p]))
        elif name.lower().endswith(".zip"):
            add(safe_student_id(name[:-4]), Submission("", "zip", [p]))
        elif p.suffix.lower() in STAGE_EXTENSIONS or p.suffix.lower() in GENERIC_EXTENSIONS:
            loose.setdefault(safe_student_id(_stem(name)), []).append(p)
        elif name.lower().endswith(ARCHIVE_SUFFIXES):
            add(safe_student_id(_stem(name)), Submission("", "refused", [p],
                f"{name}: this archive format is not accepted; hand in a ZIP archive"))
        elif skipped is not None:
            skipped.append(name)
    for sid, files in sorted(loose.items()):
        add(sid, Submission("", "files", sorted(files)))
    return [subs[k] for k in sorted(subs)]


def content_hash(sub: Submission, limits: Limits = DEFAULT_LIMITS) -> str:
    """A hash of what the submission holds (names and bytes; links by their target)."""
    h = hashlib.sha256(sub.kind.encode())
    budget = [limits.max_total * 4]

    def file(p: Path, rel: str) -> None:
        h.update(b"\0F" + rel.encode("utf-8", "surrogateescape") + b"\0")
        with open(p, "rb") as f:
            while chunk := f.read(1 << 20):
                h.update(chunk)
                budget[0] -= len(chunk)
                if budget[0] < 0:  # hashing a giant folder is pointless: its size will refuse it
                    h.update(str(p.stat().st_size).encode())
                    return

    for p in sub.paths:
        if p.is_symlink():
            h.update(b"\0L" + p.name.encode("utf-8", "surrogateescape") + os.readlink(p).encode("utf-8", "surrogateescape"))
        elif p.is_dir():
            for dirpath, dirnames, filenames in os.walk(p, followlinks=False):
                dirnames.sort()
                for n in sorted(filenames + [d for d in dirnames if os.path.islink(os.path.join(dirpath, d))]):
                    q = Path(dirpath) / n
                    rel = q.relative_to(p).as_posix()
                    st = q.lstat()
                    if stat.S_ISLNK(st.st_mode):
                        h.update(b"\0L" + rel.encode("utf-8", "surrogateescape") + os.readlink(q).encode("utf-8", "surrogateescape"))
                    elif stat.S_ISREG(st.st_mode):
                        file(q, rel)
                    else:
                        h.update(b"\0S" + rel.encode("utf-8", "surrogateescape"))
        elif p.is_file():
            file(p, p.name)
    return h.hexdigest()[:32]


def options_hash(options: dict[str, Any]) -> str:
    """What, besides the submission, harness and suite, changes a grade."""
    doc = {"preference": list(options.get("preference") or DEFAULT_PREFERENCE),
           "max_source": options.get("max_source", MAX_SOURCE), "limits": options.get("limits", {}),
           "include": []}
    for d in options.get("include_dirs") or []:
        d = Path(d)
        files = sorted(q for q in d.rglob("*") if q.is_file()) if d.is_dir() else []
        doc["include"].append([str(d), [[q.relative_to(d).as_posix(), hashlib.sha256(q.read_bytes()).hexdigest()]
                                        for q in files]])
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


def entry_for(sub: Submission, for_network: bool = False, limits: Limits = DEFAULT_LIMITS) -> dict[str, Any]:
    """The plain-data description of a submission a task receives."""
    if sub.kind == "refused":
        return {"kind": "refused", "message": sub.problem or "refused", "reason": "unsafe"}
    if not for_network:
        if sub.kind == "files":
            return {"kind": "files", "paths": [str(p) for p in sub.paths]}
        return {"kind": "path", "path": str(sub.paths[0])}
    # a remote worker cannot read our disk: send the bytes (within the same size limits)
    try:
        if sub.kind == "zip":
            p = sub.paths[0]
            if p.stat().st_size > limits.max_total:
                raise UnpackError(f"{p.name} is larger than {limits.max_total // 2**20} MiB", "too-large")
            return {"kind": "zip-bytes", "data": p.read_bytes()}
        files: dict[str, bytes] = {}
        total = 0
        roots = [(sub.paths[0], None)] if sub.kind == "dir" else [(p, p.name) for p in sub.paths]
        for base, single in roots:
            items = [(base, single)] if single else _walk(base, limits)
            for path, rel in items:
                data = path.read_bytes()
                total += len(data)
                if len(data) > limits.max_file or total > limits.max_total:
                    raise UnpackError(f"{rel} makes the submission larger than the limits", "too-large")
                files[str(safe_relpath(rel))] = data
        return {"kind": "file-bytes", "files": files}
    except UnpackError as e:
        return {"kind": "refused", "message": str(e), "reason": e.reason}


def _walk(base: Path, limits: Limits) -> Iterable[tuple[Path, str]]:
    count = 0
    for dirpath, dirnames, filenames in os.walk(base, followlinks=False):
        dirnames.sort()
        for n in sorted(dirnames):
            if os.path.islink(os.path.join(dirpath, n)):
                raise UnpackError(f"{n} is a symbolic link; links are not accepted", "symlink")
        for n in sorted(filenames):
            q = Path(dirpath) / n
            st = q.lstat()
            if stat.S_ISLNK(st.st_mode):
                raise UnpackError(f"{q.relative_to(base)} is a symbolic link; links are not accepted", "symlink")
            if not stat.S_ISREG(st.st_mode):
                raise UnpackError(f"{q.relative_to(base)} is not a plain file", "unsafe-path")
            count += 1
            if count > limits.max_files:
                raise UnpackError(f"more than {limits.max_files} files", "too-many-files")
            yield q, q.relative_to(base).as_posix()


# ---------------------------------------------------------------- the batch

@dataclass
class BatchOptions:
    out_dir: Path
    jobs: int = 1
    timeout: float = 60.0
    resume: bool = False
    dask: str | None = None
    suite: str | None = None
    include_dirs: list[str] = field(default_factory=list)
    preference: tuple[str, ...] = DEFAULT_PREFERENCE
    reports: bool = True
    memory_limit: int = DEFAULT_MEMORY_LIMIT
    max_source: int = MAX_SOURCE
    limits: Limits = DEFAULT_LIMITS
    checker: str | None = None  # "module:factory" for the Checker (tests use stand-ins)
    progress: bool | None = None  # None: when stderr is a terminal

    def task_options(self, scratch: str | None) -> dict[str, Any]:
        from harness.scene.suite import DEFAULT_SUITE

        suite = str(Path(self.suite or DEFAULT_SUITE).resolve())
        include = [Path(d).resolve() for d in self.include_dirs]
        return {"suite": suite, "suite_text": Path(suite).read_text(encoding="utf-8") if self.dask else None,
                "include_dirs": [str(d) for d in include],
                "include_files": [_include_files(d) for d in include] if self.dask else None,
                "preference": list(self.preference), "reports": self.reports,
                "memory_limit": self.memory_limit, "max_source": self.max_source,
                "limits": {k: getattr(self.limits, k) for k in Limits.__dataclass_fields__},
                "checker": self.checker, "scratch": scratch}


class BatchError(RuntimeError):
    """The batch itself failed (no worker could start, the cluster is unreachable)."""


MAX_SHIPPED_INCLUDES = 8 * 2**20  # bytes of include folders sent to dask workers with every task


def _include_files(folder: Path) -> dict[str, bytes]:
    """An include folder's files, for dask workers that cannot read this machine's disk."""
    if not folder.is_dir():
        return {}
    if sum(q.stat().st_size for q in folder.rglob("*") if q.is_file() and not q.is_symlink()) > MAX_SHIPPED_INCLUDES:
        raise BatchError(f"include folder {folder} holds more than {MAX_SHIPPED_INCLUDES // 2**20} MiB; "
                         "dask workers receive it with every task: point --include-dir at the "
                         "framework's shader folder only")
    return read_tree(folder)


def _suite_hash(suite: str | None) -> str:
    """The suite's content hash, extended by the data files grading reads beside it (the
    rubric and the diagnosis catalogue), so that a changed rubric regrades on --resume."""
    from harness.scene.suite import DEFAULT_SUITE, SCENES_DIR, load_suite

    s = load_suite(suite or DEFAULT_SUITE)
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


def grade_batch(subs: list[Submission], opts: BatchOptions,
                on_done: Callable[[Outcome], None] | None = None) -> list[Outcome]:
    """Grade every submission (sorted), writing each row to ``OUT/results.sqlite`` as it lands."""
    out = Path(opts.out_dir)
    out.mkdir(parents=True, exist_ok=True)
    scratch = out / WORK_DIR
    scratch.mkdir(exist_ok=True)
    task_opts = opts.task_options(str(scratch.resolve()) if not opts.dask else None)
    s_hash = _suite_hash(opts.suite)
    o_hash = options_hash(task_opts)
    subs = sorted(subs, key=lambda s: s.student)
    outcomes: dict[str, Outcome] = {}
    todo: list[tuple[Submission, str]] = []
    store = Store(out)
    try:
        for sub in subs:
            h = content_hash(sub, opts.limits)
            row = store.is_current(sub.student, h, __version__, s_hash, o_hash) if opts.resume else None
            if row is not None:
                outcomes[sub.student] = Outcome(sub.student, row, reused=True)
                if on_done:
                    on_done(outcomes[sub.student])
            else:
                todo.append((sub, h))

        def record(sub: Submission, h: str, res: dict[str, Any]) -> None:
            report_path = _write_report_files(out, sub.student, res) if opts.reports else None
            row = store.put(sub.student, sub.source, h, __version__, s_hash, o_hash, res["result"],
                            res.get("notes") or [], res.get("timings") or {}, report_path)
            outcomes[sub.student] = Outcome(sub.student, row)
            if on_done:
                on_done(outcomes[sub.student])

        if todo:
            if opts.dask:
                _run_dask(todo, opts, task_opts, record)
            else:
                _run_local(todo, opts, task_opts, record, scratch)
    finally:
        store.close()
        shutil.rmtree(scratch, ignore_errors=True)
    return [outcomes[s.student] for s in subs if s.student in outcomes]


def _write_report_files(out: Path, student: str, res: dict[str, Any]) -> str | None:
    files = res.get("report_files")
    target = out / student
    name = res.get("report_name") or "index.html"
    handed = Path(res["report_dir"]).resolve() if res.get("report_dir") else None
    if handed is not None and handed.parent.parent == (out / WORK_DIR).resolve():  # a local worker's folder

        try:
            replace_dir(handed, target)
        except FileExistsError:
            return None
        finally:
            shutil.rmtree(handed.parent, ignore_errors=True)
        return f"{student}/{name}"
    if not files:
        # timeouts, crashes: the parent writes the report from the verdict
        try:
            from harness.report.html import write_submission_report

            write_submission_report(CheckResult.from_json(res["result"]), target, title=student)
            return f"{student}/index.html"
        except Exception:
            return None
    tmp = out / WORK_DIR / f"report-{student}"
    shutil.rmtree(tmp, ignore_errors=True)
    tmp.mkdir(parents=True)
    for rel, data in files.items():
        p = tmp.joinpath(*safe_relpath(rel).parts)  # the names come from our own report module
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_bytes(data)

    try:
        replace_dir(tmp, target)
    except FileExistsError:
        shutil.rmtree(tmp, ignore_errors=True)
        return None
    return f"{student}/{name}"


def _run_local(todo, opts: BatchOptions, task_opts, record, scratch: Path) -> None:
    jobs = max(1, min(opts.jobs, len(todo)))
    tasks: queue.Queue = queue.Queue()
    for t in todo:
        tasks.put(t)
    results: queue.Queue = queue.Queue()
    workers = [WorkerProcess(task_opts, scratch / f"worker-{i}.log", name=f"worker-{i}") for i in range(jobs)]
    stop = threading.Event()

    def loop(wp: WorkerProcess) -> None:
        failures = 0
        while not stop.is_set():
            try:
                sub, h = tasks.get_nowait()
            except queue.Empty:
                return
            try:
                entry = entry_for(sub, False, opts.limits)
                res = wp.run(sub.student, entry, opts.timeout)
                failures = 0
            except Exception as e:
                if not isinstance(e, WorkerError):  # a harness bug: a verdict, never a lost row
                    res = {"student": sub.student, "notes": [], "report_files": None, "timings": {},
                           "result": verdict("error", "harness", f"{type(e).__name__}: {e}", task_opts)}
                    results.put(("done", sub, h, res))
                    continue
                failures += 1
                res = {"student": sub.student, "notes": [], "report_files": None, "timings": {},
                       "result": verdict("error", "harness", str(e), task_opts)}
                if failures >= 2:  # the harness cannot start a worker: stop instead of failing everyone
                    results.put(("fatal", sub, h, res))
                    stop.set()
                    return
            results.put(("done", sub, h, res))

    threads = [threading.Thread(target=loop, args=(w,), daemon=True) for w in workers]
    for t in threads:
        t.start()
    fatal = None
    try:
        pending = len(todo)
        while pending:
            try:
                what, sub, h, res = results.get(timeout=0.5)
            except queue.Empty:
                if not any(t.is_alive() for t in threads) and results.empty():
                    break
                continue
            pending -= 1
            record(sub, h, res)
            if what == "fatal":
                fatal = res["result"]["errors"][0]["message"]
    finally:
        stop.set()
        for w in workers:
            if any(t.is_alive() for t in threads):
                w.kill()  # interrupted: end the children at once
        for t in threads:
            t.join(timeout=30)
        for w in workers:
            w.close()
    if fatal:
        raise BatchError(fatal)


def _run_dask(todo, opts: BatchOptions, task_opts, record) -> None:
    try:
        from distributed import Client, as_completed
    except ImportError as e:  # pragma: no cover
        raise BatchError(f"--dask needs the 'distributed' package: {e}") from None
    try:
        client = Client(opts.dask, timeout=30)
    except Exception as e:
        raise BatchError(f"cannot reach the dask scheduler at {opts.dask}: {e}") from None
    try:
        futures = {}
        for sub, h in todo:
            entry = entry_for(sub, True, opts.limits)
            f = client.submit(run_isolated_task, sub.student, entry, task_opts, opts.timeout,
                              key=f"grade-{sub.student}-{h[:12]}", pure=False)
            futures[f] = (sub, h)
        for f in as_completed(list(futures)):
            sub, h = futures[f]
            try:
                res = f.result()
            except Exception as e:  # the dask worker died or the task raised
                res = {"student": sub.student, "notes": [], "report_files": None, "timings": {},
                       "result": verdict("crashed", "crashed", f"the dask task failed: {type(e).__name__}: {e}",
                                         task_opts)}
            record(sub, h, res)
    finally:
        client.close()
