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
import os
import re
import sys
import time
from pathlib import Path

from harness.batch.stop import DiskFull, Interrupted, deferred, disk_full, stop_on_signals
from harness.cli import EXIT_FAIL, EXIT_INTERNAL, EXIT_PASS
from harness.errors import RunInput, UsageError, check_output_path, data_inputs, given, path_error, shown
from harness.report.sanitize import for_terminal, terminal_lines
from harness.result import CheckResult
from harness.status import Status


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.formatter_class = argparse.RawDescriptionHelpFormatter
    p.description = __doc__.split("\n", 1)[1].strip() if __doc__ else None
    p.add_argument(
        "submissions",
        type=given("folder", optional=False),
        metavar="SUBMISSIONS",
        help="folder with one entry per student",
    )
    p.add_argument(
        "--out",
        type=given("folder", optional=False),
        required=True,
        metavar="DIR",
        help="output folder (reports, results.csv, ...)",
    )
    p.add_argument("--jobs", type=int, default=1, metavar="N", help="worker processes (default 1)")
    p.add_argument(
        "--resume",
        action="store_true",
        help="skip submissions already graded with the same content, harness version, suite "
        "and options (after an interruption)",
    )
    p.add_argument(
        "--dask",
        type=given("the scheduler's address (e.g. tcp://scheduler:8786)"),
        metavar="ADDRESS",
        help="grade on a dask.distributed cluster (e.g. tcp://scheduler:8786); its workers need "
        "this harness version and EGL (submissions, the suite and --include-dir folders "
        "are sent with the tasks)",
    )
    p.add_argument("--suite", type=given(), metavar="FILE", help="scene suite (default reference_scenes/task3.toml)")
    p.add_argument(
        "--include-dir",
        action="append",
        type=given("folder"),
        default=[],
        metavar="DIR",
        help="folder for #include files (the course framework's shaders); repeatable",
    )
    p.add_argument(
        "--prefer",
        action="append",
        type=given("a part of the path to prefer (e.g. task3)"),
        default=[],
        metavar="SUBSTRING",
        help="when a submission holds several shader pairs, prefer paths containing this "
        "(repeatable, in order; default: task3)",
    )
    p.add_argument("--no-reports", action="store_true", help="skip the HTML reports")
    p.add_argument(
        "--bindings",
        type=given(),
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
    from harness.batch.options import add_host_arguments

    add_host_arguments(p)  # --framework, --sandbox: the whole hand-in, its C++ built and run


def _summary_line(text: str | None, n: int = 60) -> str:
    """One cell of the summary: runs of spaces, tabs and line breaks as one space, every other control escaped."""
    text = for_terminal(re.sub(r"[ \t\r\n]+", " ", text or "").strip())
    return text if len(text) <= n else text[: n - 1] + "…"


def run(args: argparse.Namespace) -> int:
    """The command, with SIGINT and SIGTERM one mechanism (harness.batch.stop): exit 130 or 143,
    the outputs written from the rows that landed; a full disk one message, exit 3."""
    with stop_on_signals():
        try:
            return _run(args)
        except Interrupted as e:  # before the batch began (reading the suite, the submissions)
            _say(f"stopped by {e.name}; nothing was graded")
            return 128 + e.signum
        except DiskFull as e:  # before the batch began (the output folder, its lock)
            _say(
                f"the disk of the output folder is full: {e.where} could not be written ({e.detail}); "
                "nothing was graded. Free some space there and run again (not the students' fault)"
            )
            return EXIT_INTERNAL


def _run(args: argparse.Namespace) -> int:
    from harness.batch.options import (
        BatchError,
        BatchOptions,
        check_include_dirs,
        parse_host,
        parse_jobs,
        parse_limits,
    )
    from harness.batch.run import grade_batch, lock_output
    from harness.batch.submissions import find_submissions
    from harness.scene.suite import load_suite
    from harness.submission.pairing import DEFAULT_PREFERENCE

    root = Path(args.submissions)
    try:
        os.stat(root)
    except OSError as e:  # absent, a 5000-byte name, a folder it may not search
        raise path_error("SUBMISSIONS", root, e) from None
    if not root.is_dir():
        raise UsageError(f"{shown(root)} is not a folder; give the folder that holds the submissions")
    parse_jobs(args.jobs)
    timeout, memory_limit = parse_limits(args)
    check_include_dirs(args.include_dir)
    host = parse_host(args)
    if host and args.dask is not None:
        raise UsageError(
            "--dask with --framework: the workers would need the framework and a sandbox of their own; "
            "grade hand-ins with a framework on this machine (--jobs N)"
        )
    args.framework = host.get("framework")
    args.out = str(_check_out(args, root))
    bindings = None
    if args.bindings is not None:
        from harness.program.binding import load_bindings_file

        bindings = load_bindings_file(args.bindings)
    from harness.judge.rubric import load_rubric

    # a bad suite or rubric is a usage error (exit 2) before any submission is graded
    load_rubric(load_suite(args.suite) if args.suite is not None else load_suite())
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
        host=host,
        wait=args.wait,
    )
    reports = not args.no_reports
    landed: list = []  # this run's rows, as they land: what an interruption keeps
    with lock_output(out, args.wait):  # the batch and the outputs: no other run in between
        bar = None
        try:
            from tqdm import tqdm

            bar = tqdm(total=len(subs), file=sys.stderr, unit="sub", desc="grading", disable=not sys.stderr.isatty())
        except ImportError:  # pragma: no cover
            pass

        def done(o) -> None:
            landed.append(o)
            if bar is not None:
                bar.update(1)
                bar.set_postfix_str(f"{for_terminal(o.student)}: {for_terminal(o.row.status)}", refresh=False)

        t0 = time.monotonic()
        written: list[str] = []
        try:
            try:
                outcomes = grade_batch(subs, opts, on_done=done)
            finally:
                if bar is not None:
                    bar.close()
        except BatchError as e:
            for line in terminal_lines(e):  # a worker's log tail may follow: each line escaped and marked
                print(f"harness grade: {line}", file=sys.stderr)
            with deferred():
                write_outputs(out, reports=reports, written=written)  # the rows that did land are not lost
            return EXIT_INTERNAL
        except Interrupted as e:  # SIGINT or SIGTERM: the rows that landed are the outputs
            with deferred():
                write_outputs(out, reports=reports, written=written)
            print_summary(landed, time.monotonic() - t0, out)
            _say(
                f"stopped by {e.name}: {_kept(landed, len(subs), out)}; every output lists the rows stored. "
                "Run the same command with --resume to grade the rest"
            )
            return 128 + e.signum  # 130 for SIGINT, 143 for SIGTERM, as a shell reports them
        except DiskFull as e:
            _disk_full(e, out, reports, landed, len(subs), written)
            return EXIT_INTERNAL
        elapsed = time.monotonic() - t0
        try:
            with deferred():  # a signal now waits for every output
                stored = write_outputs(out, reports=reports, written=written)
        except DiskFull as e:
            _disk_full(e, out, reports, landed, len(subs), written, tried=True)
            return EXIT_INTERNAL
        except Interrupted as e:
            _say(f"stopped by {e.name} after every submission was graded and every output written")
            return 128 + e.signum
    graded = {o.student for o in outcomes}
    print_summary(outcomes, elapsed, out, others=sum(1 for r in stored if r.student not in graded))

    # the worst of this run's exit codes: 3 where the harness failed, 1 where a student did
    return max(
        (Status.of(o.row.status).policy.exit_code or (EXIT_PASS if o.row.passed else EXIT_FAIL) for o in outcomes),
        default=EXIT_PASS,
    )


def _say(message: str) -> None:
    for line in terminal_lines(message):
        print(f"harness grade: {line}", file=sys.stderr)


def _kept(landed: list, total: int, out: Path) -> str:
    return f"{len(landed)} of this run's {total} submissions graded, their rows kept in {out / 'results.sqlite'}"


def _disk_full(e, out: Path, reports: bool, landed: list, total: int, written: list[str], tried: bool = False) -> None:
    """The one message of a full disk: what could not be written, what was kept, what to do.
    The outputs are tried from the rows that landed (some may fit) unless that was the failure."""
    if not tried:
        try:
            with deferred():
                write_outputs(out, reports=reports, written=written)
        except DiskFull:
            pass
        except OSError as again:
            if not disk_full(again):
                raise
    outputs = ["results.csv", "junit.xml", "gradescope/"] + (["index.html"] if reports else [])
    missing = [o for o in outputs if o not in written]
    _say(
        f"the disk of the output folder is full: {e.where} could not be written ({e.detail}). "
        f"{_kept(landed, total, out)}"
        + (f"; written from the rows stored: {', '.join(written)}" if written else "")
        + (f"; not written (older ones may be left): {', '.join(missing)}" if missing else "")
        + ". Free some space there and run the same command with --resume: it keeps those rows and "
        + ("writes the outputs" if len(landed) == total else "grades the rest")
        + " (not the students' fault)"
    )


def _check_out(args: argparse.Namespace, root: Path) -> Path:
    """--out checked before any grading (harness.errors.check_output_path, the policy ``check``
    uses): resolved (``SUBS/./x/../out`` is ``SUBS/out``, never a phantom student ``x``), not a
    device, FIFO or kernel file, not inside a student's entry (a direct entry of SUBMISSIONS is
    skipped as the output folder), and no input (SUBMISSIONS, the suite and its data, the
    bindings, include folders) where the harness writes in it (``OUT/students``, ``OUT/.work``,
    ``OUT/gradescope``, ...). Returns the path to use."""
    from harness.batch.run import GRADESCOPE_DIR, LOCK_NAME, OUTPUT_FILES, STUDENTS_DIR, WORK_DIR
    from harness.report.class_index import ASSETS
    from harness.scene.suite import DEFAULT_SUITE

    suite = Path(args.suite) if args.suite is not None else DEFAULT_SUITE
    inputs = [RunInput("SUBMISSIONS", root, holds_outputs=True), *data_inputs("the suite", suite)]
    if args.bindings is not None:
        inputs.append(RunInput("--bindings", args.bindings))
    inputs += [RunInput("--include-dir", d) for d in args.include_dir]
    if getattr(args, "framework", None) is not None:
        inputs.append(RunInput("--framework", args.framework))
    owned = {*OUTPUT_FILES, LOCK_NAME, STUDENTS_DIR, GRADESCOPE_DIR, WORK_DIR, ASSETS}
    return check_output_path(args.out, "--out", folder=True, inputs=inputs, owned=owned)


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


def write_outputs(out: Path, reports: bool = True, written: list[str] | None = None) -> list:
    """results.csv, junit.xml, the Gradescope files and (with ``reports``) the class index, each
    from every row of the store: the whole class, however many runs graded it. Returns the rows.

    Every text cell of results.csv is escaped and kept from being a formula
    (:func:`~harness.report.sanitize.spreadsheet_cell`); the other writers escape their own.
    ``written`` gets each output's name as it is in place; a full disk is
    :class:`~harness.batch.stop.DiskFull` naming the output that did not fit."""
    from harness.atomic import atomic_write
    from harness.batch.run import GRADESCOPE_DIR
    from harness.batch.store import Store
    from harness.report.gradescope import write_results_json
    from harness.report.junit import write_junit
    from harness.report.sanitize import spreadsheet_cell as cell

    written = [] if written is None else written
    with Store(out) as store:
        rows = store.all()  # sorted by student; a damaged row is that student's error row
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
                cell(r.student),
                cell(r.status),
                int(r.passed),
                f"{r.score:g}",
                f"{r.max_score:g}",
                cell(r.main_diagnosis or ""),
                cell(_message(r)),
                cell(r.source),
                cell(r.content_hash),
                cell(r.harness_version),
                cell(r.suite_hash),
                cell(r.report_path or ""),
                r.attempts,
            ]
        )

    def step(name: str, write) -> None:
        try:
            write()
        except OSError as e:
            if disk_full(e):
                raise DiskFull(name, e.strerror or "No space left on device") from None
            raise
        written.append(name)

    step("results.csv", lambda: atomic_write(out / "results.csv", buf.getvalue().encode("utf-8", "backslashreplace")))
    step("junit.xml", lambda: write_junit(results, out / "junit.xml"))

    def gradescope() -> None:
        for student, res in results:
            write_results_json(res, out / GRADESCOPE_DIR / student / "results.json")

    step("gradescope/", gradescope)
    if reports:
        from harness.report.class_index import IndexEntry, write_class_index

        entries = [IndexEntry(r.student, res, r.report_path) for r, (_, res) in zip(rows, results)]
        step("index.html", lambda: write_class_index(entries, out))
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
