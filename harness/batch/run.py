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
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness import __version__
from harness.atomic import replace_dir
from harness.batch.cluster import run_dask
from harness.batch.local import run_local
from harness.batch.options import BatchOptions
from harness.batch.store import Row, Store
from harness.batch.submissions import Submission, content_hash
from harness.result import CheckResult
from harness.submission.limits import MAX_SOURCE
from harness.submission.pairing import DEFAULT_PREFERENCE
from harness.submission.unpack import (
    safe_relpath,
)

WORK_DIR = ".work"  # scratch space inside the output folder, removed at the end


@dataclass
class Outcome:
    student: str
    row: Row
    reused: bool = False


def options_hash(options: dict[str, Any]) -> str:
    """What, besides the submission, harness and suite, changes a grade."""
    doc = {
        "preference": list(options.get("preference") or DEFAULT_PREFERENCE),
        "max_source": options.get("max_source", MAX_SOURCE),
        "limits": options.get("limits", {}),
        "include": [],
    }
    for d in options.get("include_dirs") or []:
        d = Path(d)
        files = sorted(q for q in d.rglob("*") if q.is_file()) if d.is_dir() else []
        doc["include"].append(
            [str(d), [[q.relative_to(d).as_posix(), hashlib.sha256(q.read_bytes()).hexdigest()] for q in files]]
        )
    return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


# ---------------------------------------------------------------- the batch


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


def grade_batch(
    subs: list[Submission], opts: BatchOptions, on_done: Callable[[Outcome], None] | None = None
) -> list[Outcome]:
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
            row = store.put(
                sub.student,
                sub.source,
                h,
                __version__,
                s_hash,
                o_hash,
                res["result"],
                res.get("notes") or [],
                res.get("timings") or {},
                report_path,
            )
            outcomes[sub.student] = Outcome(sub.student, row)
            if on_done:
                on_done(outcomes[sub.student])

        if todo:
            if opts.dask:
                run_dask(todo, opts, task_opts, record)
            else:
                run_local(todo, opts, task_opts, record, scratch)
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
