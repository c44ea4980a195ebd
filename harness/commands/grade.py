"""`harness grade SUBMISSIONS --out DIR`: grade a folder of submissions.

SUBMISSIONS holds one entry per student: a ZIP archive in the course layout (root folder
``rtg``), a folder, or loose shader files sharing a name (``alice.vert`` + ``alice.frag``,
with an ``alice.cpp`` beside them if any). Each is graded in its own worker process with a
wall-clock timeout and a memory limit; a submission that hangs, crashes the driver, cannot be
unpacked or cannot be read gets a verdict and the batch goes on. Every other entry
(README.txt, a .docx, a lone main.cpp) is named on stderr as skipped; an output folder (one
holding results.sqlite) is never a student, and --out inside a student's entry is refused.

Written to DIR:
  DIR/index.html                        the class index (assets in DIR/index-assets/)
  DIR/results.csv, DIR/junit.xml        one row / test case per student
  DIR/students/<student>/index.html     each student's report
  DIR/gradescope/<student>/results.json each student's Gradescope result
  DIR/results.sqlite                    the store: every student ever graded into DIR

The outputs list every student in the store, not only this run's SUBMISSIONS: grading late
hand-ins (a folder with only those) into the same DIR adds or updates their rows and keeps
the rest of the class as it was. To drop a student, start with a fresh DIR.
``--resume`` keeps a stored row whose content, harness version, suite, rubric and options
(time and memory limits, bindings, --prefer, include folders) are unchanged and whose status
is a pass or a failure; harness errors, crashes and time-outs are graded again. One run at a
time per DIR: a second refuses (exit 2), or waits with ``--wait``.

Exit status (of this run's submissions): 0 every submission graded and passed; 1 some
submission failed (wrong, not compiling, not found, unreadable, timed out); 2 usage problem
(DIR in use by another run included); 3 a harness error or a crashed grading process for some
submission (not the student's fault; see its report), or the batch itself failed.
"""

from __future__ import annotations

import argparse
import csv
import io
import re
import sys
import time
from pathlib import Path

from harness.cli import EXIT_FAIL, EXIT_INTERNAL, EXIT_PASS
from harness.errors import UsageError
from harness.report.sanitize import for_terminal, terminal_lines
from harness.result import CheckResult
from harness.status import Status


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.description = __doc__.split("\n", 1)[1].strip() if __doc__ else None
    p.add_argument("submissions", metavar="SUBMISSIONS", help="folder with one entry per student")
    p.add_argument("--out", required=True, metavar="DIR", help="output folder (reports, results.csv, ...)")
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes (default 1)")
    p.add_argument(
        "--resume",
        action="store_true",
        help="skip submissions already graded with the same content, harness version, suite "
        "and options (after an interruption)",
    )
    p.add_argument(
        "--dask",
        metavar="ADDRESS",
        help="grade on a dask.distributed cluster (e.g. tcp://scheduler:8786); its workers need "
        "this harness version and EGL (submissions, the suite and --include-dir folders "
        "are sent with the tasks)",
    )
    p.add_argument("--suite", metavar="FILE", help="scene suite (default reference_scenes/task3.toml)")
    p.add_argument(
        "--include-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="folder for #include files (the course framework's shaders); repeatable",
    )
    p.add_argument(
        "--prefer",
        action="append",
        default=[],
        metavar="SUBSTRING",
        help="when a submission holds several shader pairs, prefer paths containing this "
        "(repeatable, in order; default: task3)",
    )
    p.add_argument("--no-reports", action="store_true", help="skip the HTML reports")
    p.add_argument(
        "--bindings",
        metavar="FILE",
        help="TOML file with a [bindings] table (input name -> role) applied to every submission, "
        "e.g. for a class whose framework names its matrices matA/matB/matC",
    )
    p.add_argument(
        "--wait",
        action="store_true",
        help="when another run is grading into DIR, wait for it to finish instead of refusing",
    )
    from harness.batch.options import add_limit_arguments

    add_limit_arguments(p, "per submission")  # --timeout, --memory-limit: as `harness check` takes them


def _summary_line(text: str | None, n: int = 60) -> str:
    """One cell of the summary: runs of spaces, tabs and line breaks as one space, every other control escaped."""
    text = for_terminal(re.sub(r"[ \t\r\n]+", " ", text or "").strip())
    return text if len(text) <= n else text[: n - 1] + "…"


def run(args: argparse.Namespace) -> int:
    from harness.batch.options import BatchError, BatchOptions, parse_jobs, parse_limits
    from harness.batch.run import grade_batch, lock_output
    from harness.batch.submissions import find_submissions
    from harness.scene.suite import load_suite
    from harness.submission.pairing import DEFAULT_PREFERENCE

    root = Path(args.submissions)
    if not root.is_dir():
        raise UsageError(f"{root} is not a folder; give the folder that holds the submissions")
    parse_jobs(args.jobs)
    timeout, memory_limit = parse_limits(args)
    for d in args.include_dir:
        if not Path(d).is_dir():
            raise UsageError(f"--include-dir {d}: not a folder")
    bindings = None
    if args.bindings:
        from harness.program.binding import load_bindings_file

        bindings = load_bindings_file(args.bindings)
    from harness.judge.rubric import load_rubric

    # a bad suite or rubric is a usage error (exit 2) before any submission is graded
    load_rubric(load_suite(args.suite) if args.suite else load_suite())
    out = Path(args.out)
    notes: list[str] = []
    try:
        subs = find_submissions(root, notes=notes, out=out)
    except OSError as e:
        raise UsageError(f"{root}: cannot read the submissions folder ({e.strerror})") from None
    for note in notes:  # every entry is a row or a line here
        print(f"harness grade: {for_terminal(note)}", file=sys.stderr)
    if not subs:
        raise UsageError(f"{root} holds no submissions (ZIP archives, folders or shader files)")

    opts = BatchOptions(
        out_dir=out,
        jobs=args.jobs,
        timeout=timeout,
        resume=args.resume,
        dask=args.dask,
        suite=args.suite,
        include_dirs=list(args.include_dir),
        preference=tuple(args.prefer) or DEFAULT_PREFERENCE,
        reports=not args.no_reports,
        memory_limit=memory_limit,
        bindings=bindings,
        wait=args.wait,
    )
    with lock_output(out, args.wait):  # the batch and the outputs: no other run in between
        bar = None
        try:
            from tqdm import tqdm

            bar = tqdm(total=len(subs), file=sys.stderr, unit="sub", desc="grading", disable=not sys.stderr.isatty())
        except ImportError:  # pragma: no cover
            pass

        def done(o) -> None:
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"{for_terminal(o.student)}: {for_terminal(o.row.status)}", refresh=False)

        t0 = time.monotonic()
        try:
            outcomes = grade_batch(subs, opts, on_done=done)
        except BatchError as e:
            if bar is not None:
                bar.close()
            for line in terminal_lines(e):  # a worker's log tail may follow: each line escaped and marked
                print(f"harness grade: {line}", file=sys.stderr)
            write_outputs(out, reports=not args.no_reports)  # the rows that did land are not lost
            return EXIT_INTERNAL
        finally:
            if bar is not None:
                bar.close()
        elapsed = time.monotonic() - t0
        stored = write_outputs(out, reports=not args.no_reports)
    graded = {o.student for o in outcomes}
    print_summary(outcomes, elapsed, out, others=sum(1 for r in stored if r.student not in graded))

    # the worst of this run's exit codes: 3 where the harness failed, 1 where a student did
    return max(
        (Status.of(o.row.status).policy.exit_code or (EXIT_PASS if o.row.passed else EXIT_FAIL) for o in outcomes),
        default=EXIT_PASS,
    )


def _message(row) -> str:
    r = row.result
    for c in r.get("checks") or []:
        if not c.get("passed") and c.get("diagnosis"):
            d = c["diagnosis"]
            return f"{d.get('code')}: {d.get('message')}"
    for c in r.get("checks") or []:
        if not c.get("passed"):
            return f"failed check {c.get('id')}: {c.get('title')}"
    errs = r.get("errors") or []
    if errs:
        e = errs[0]
        where = f" ({e['file']}:{e['line']})" if e.get("file") and e.get("line") else ""
        return f"{e.get('kind')}: {e.get('message')}{where}"
    bad = [c["id"] for c in r.get("cases") or [] if not c.get("passed")]
    if bad:
        return (
            f"{len(bad)} of {len(r['cases'])} cases differ: " + ", ".join(bad[:4]) + (", ..." if len(bad) > 4 else "")
        )
    return ""


def write_outputs(out: Path, reports: bool = True) -> list:
    """results.csv, junit.xml, the Gradescope files and (with ``reports``) the class index, each
    from every row of the store: the whole class, however many runs graded it. Returns the rows."""
    from harness.atomic import atomic_write
    from harness.batch.run import GRADESCOPE_DIR
    from harness.batch.store import Store
    from harness.report.gradescope import write_results_json
    from harness.report.junit import write_junit

    with Store(out) as store:
        rows = store.all()  # sorted by student
    results = [(r.student, CheckResult.from_json(r.result)) for r in rows]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(
        [
            "student",
            "status",
            "passed",
            "score",
            "max_score",
            "main_diagnosis",
            "message",
            "source",
            "content_hash",
            "harness_version",
            "suite_hash",
            "report",
            "attempts",
        ]
    )
    for r in rows:
        w.writerow(
            [
                r.student,
                r.status,
                int(r.passed),
                f"{r.score:g}",
                f"{r.max_score:g}",
                r.main_diagnosis or "",
                _message(r),
                r.source,
                r.content_hash,
                r.harness_version,
                r.suite_hash,
                r.report_path or "",
                r.attempts,
            ]
        )
    atomic_write(out / "results.csv", buf.getvalue().encode("utf-8", "backslashreplace"))
    write_junit(results, out / "junit.xml")
    for student, res in results:
        write_results_json(res, out / GRADESCOPE_DIR / student / "results.json")
    if reports:
        from harness.report.class_index import IndexEntry, write_class_index

        write_class_index([IndexEntry(r.student, res, r.report_path) for r, (_, res) in zip(rows, results)], out)
    return rows


def print_summary(outcomes, elapsed: float, out: Path, file=None, others: int = 0) -> None:
    """The table on the terminal, of this run's submissions: every student id and message escaped
    (harness.report.sanitize). ``others``: students in the store this run did not grade."""
    t = for_terminal
    file = file or sys.stdout
    rows = sorted(outcomes, key=lambda o: o.student)
    w_student = max([7] + [len(t(o.student)) for o in rows])
    print(f"{'student':<{w_student}}  {'verdict':<8}  {'score':>11}  main diagnosis", file=file)
    for o in rows:
        r = o.row
        score = f"{r.score:g}/{r.max_score:g}"
        mark = " (kept)" if o.reused else ""
        print(
            f"{t(o.student):<{w_student}}  {t(r.status):<8}  {score:>11}  {_summary_line(_message(o.row))}{mark}",
            file=file,
        )
    counts: dict[str, int] = {}
    for o in rows:
        counts[o.row.status] = counts.get(o.row.status, 0) + 1
    order = list(Status)
    parts = [f"{counts[k]} {k}" for k in order if counts.get(k)]
    parts += [f"{v} {t(k)}" for k, v in sorted(counts.items()) if k not in order]
    kept = sum(1 for o in rows if o.reused)
    print(
        f"{len(rows)} submissions: "
        + ", ".join(parts)
        + (f"; {kept} kept from an earlier run" if kept else "")
        + f"; {elapsed:.1f} s",
        file=file,
    )
    if others:
        print(
            f"{others} other students in {t(out / 'results.sqlite')} kept as they were (not in this run's "
            "SUBMISSIONS); every output lists the whole class",
            file=file,
        )
    if any(Status.of(s).harness_fault for s in counts):
        print("harness errors or crashed graders: these are not the students' fault; see their reports", file=file)
    print(f"reports: {t(out / 'index.html')}  results: {t(out / 'results.csv')}", file=file)
