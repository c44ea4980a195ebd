"""`harness check VERT FRAG` (or `harness check SUBMISSION`): one verdict, in about two seconds.

The check runs in the isolated grading child `harness grade` uses (:mod:`harness.batch.process`),
with the same limits: a wall-clock ``--timeout`` (a shader that runs past it is the student's
time-out, exit 1), a ``--memory-limit``, and a child that dies (a compiler crash, out of memory)
is the verdict ``crashed`` (exit 3) with every requested output still written. This process
reads the options and writes every output (text, JSON, HTML report, JUnit, Gradescope) from
the result document the child sends back; it loads no GL. Every output path is checked before
anything else (harness.errors.check_output_path: never an input, a device or /proc; exit 2),
and each is written on its own: one the file system refuses after the grading (a full disk) is
named, with those that were written, beside the complete verdict (exit 2). Ctrl-C and SIGTERM stop it at once:
the child's process group is killed, the temporary folder removed, a ``--gradescope`` file
written that says grading was interrupted, and the exit status is 130 or 143.

For tests only: ``HARNESS_CHECKER=module:factory`` replaces the Checker in the child by a
stand-in (one that crashes or hangs on cue, as tests/test_batch.py's).
"""

from __future__ import annotations

import argparse
import errno
import json
import os
import shutil
import signal
import sys
import tempfile
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness.atomic import MARKER, replace_dir
from harness.batch.options import (
    FRAMEWORK_ENV,
    add_host_arguments,
    add_limit_arguments,
    check_include_dirs,
    parse_host,
    parse_limits,
    task_options,
)
from harness.cli import EXIT_USAGE
from harness.errors import (
    CONFIGURATION,
    RunInput,
    UsageError,
    check_output_path,
    data_inputs,
    given,
    path_error,
    resolved,
    shown,
)

if TYPE_CHECKING:
    from harness.result import CheckResult

CHECKER_ENV = "HARNESS_CHECKER"  # tests only: "module:factory" of a stand-in Checker


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "paths",
        nargs="+",
        type=given(optional=False),
        metavar="PATH",
        help="VERT FRAG, or one submission (a ZIP archive or a folder) found as `harness grade` finds it",
    )
    p.add_argument("--json", action="store_true", help="print the result as one JSON document on stdout")
    p.add_argument("-v", "--verbose", action="store_true", help="list every case, not only the failing ones")
    p.add_argument(
        "--suite", type=given(), default=None, help="scene suite TOML (default: reference_scenes/task3.toml)"
    )
    p.add_argument(
        "--bindings", type=given(), default=None, help="TOML file with a [bindings] table: input name -> role"
    )
    p.add_argument(
        "--report", type=given("folder"), metavar="DIR", help="write an HTML report (index.html and images) into DIR"
    )
    p.add_argument("--junit", type=given(), metavar="FILE", help="write JUnit XML")
    p.add_argument(
        "--gradescope", type=given(), metavar="FILE", help="write a Gradescope results.json (also when grading fails)"
    )
    p.add_argument(
        "--prefer",
        type=given("a folder name to prefer"),
        default="task3",
        help="folder name preferred when a submission has several shaders",
    )
    p.add_argument(
        "--include-dir",
        action="append",
        type=given("folder"),
        default=[],
        metavar="DIR",
        help="where `#include` files are found besides the submission (the course framework's)",
    )
    add_limit_arguments(p, "for the check")
    add_host_arguments(p)


class _Interrupted(BaseException):
    """SIGINT or SIGTERM. Raised by the handler, so that the parent's select() in
    :func:`harness.batch.messages.receive` stops at once (PEP 475 retries it only when a handler
    returns); a BaseException, so that no ``except Exception`` on the way swallows it."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


@contextmanager
def _stop_on_signals() -> Iterator[None]:
    """SIGINT and SIGTERM raise :class:`_Interrupted` once; a second signal while cleaning up is ignored."""
    if threading.current_thread() is not threading.main_thread():  # signals reach only the main thread
        yield
        return
    fired: list[int] = []

    def handler(signum: int, frame: object) -> None:
        if fired:
            return
        fired.append(signum)
        raise _Interrupted(signum)

    old = {s: signal.signal(s, handler) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def run(args: argparse.Namespace) -> int:
    with _stop_on_signals():
        try:
            return _run(args)
        except _Interrupted as e:
            name = signal.Signals(e.signum).name
            print(f"harness check: stopped by {name}; nothing was graded", file=sys.stderr)
            _gradescope_on_failure(args, None, f"grading was interrupted ({name}) before it finished")
            return 128 + e.signum  # 130 for SIGINT, 143 for SIGTERM, as a shell reports them
        except UsageError as e:
            _gradescope_on_failure(args, None, f"harness check could not start: {e}")
            raise
        except Exception as e:
            _gradescope_on_failure(args, None, f"internal harness error: {type(e).__name__}: {e}")
            raise


def _gradescope_on_failure(args: argparse.Namespace, result: CheckResult | None, error: str) -> None:
    """A results.json that says grading failed, unless the result's own was written already
    (a later failure, such as the JUnit file, must not turn a graded student into a failed run),
    and only once the --gradescope path itself passed its checks (never over an input or a device)."""
    if getattr(args, "gradescope_checked", False) and not getattr(args, "gradescope_written", False):
        from harness.report.gradescope import write_results_json

        try:
            write_results_json(result, args.gradescope, error=error)
        except OSError:  # the --gradescope path itself is the problem the message names
            pass


def _entry(paths: list[str]) -> dict[str, Any]:
    """The task's submission: exactly the two files given, or one submission found as grade finds it."""
    for p in paths:
        try:
            os.stat(p)
        except FileNotFoundError:
            raise UsageError(f"{shown(p)}: no such file or folder") from None
        except OSError as e:  # a 5000-byte name, a folder it may not search, a loop of links
            raise path_error("", p, e) from None
        except ValueError as e:  # a NUL byte
            raise UsageError(f"{shown(p)}: {e}") from None
    if len(paths) == 2 and all(Path(p).is_file() for p in paths):
        for p in paths:
            if not os.access(p, os.R_OK):
                raise UsageError(f"{shown(p)}: cannot be read (permission denied)")
        return {"kind": "pair", "vertex": paths[0], "fragment": paths[1]}
    if len(paths) == 1:
        return {"kind": "path", "path": paths[0]}
    raise UsageError("give a vertex and a fragment shader (VERT FRAG), or one submission (a ZIP or a folder)")


_STAGES = ("the vertex shader", "the fragment shader")


def _inputs(args: argparse.Namespace) -> list[RunInput]:
    """What this check reads, which no output may replace: the student's files, the bindings,
    the suite with the data files beside it (its rubric, the diagnoses), the include folders."""
    from harness.scene.suite import DEFAULT_SUITE

    found = [RunInput("the submission" if len(args.paths) == 1 else stage, p) for stage, p in zip(_STAGES, args.paths)]
    if args.bindings is not None:
        found.append(RunInput("--bindings", args.bindings))
    found += data_inputs("the suite", DEFAULT_SUITE if args.suite is None else args.suite)
    found += [RunInput("--include-dir", d) for d in args.include_dir]
    framework = args.framework if args.framework is not None else os.environ.get(FRAMEWORK_ENV, "").strip()
    if framework:
        found.append(RunInput("--framework", framework))
    return found


def _check_outputs(args: argparse.Namespace) -> None:
    """Every output path checked before anything else (exit 2 naming the option), so that none
    fails after a student was graded and none replaces an input or another output; ``..`` in
    one is resolved here, once (harness.errors.check_output_path). --gradescope first: once it
    passed, any later failure is said in the student's results.json (:func:`run`)."""
    inputs = _inputs(args)
    chosen: list[tuple[str, str, Path]] = []
    for option in ("--gradescope", "--junit"):
        value = getattr(args, option[2:])
        if value is None:  # an empty name is check_output_path's usage error, never "not given"
            continue
        path = check_output_path(value, option, inputs=inputs)
        real = Path(os.path.realpath(path))
        for other, _, where in chosen:
            if real == where:
                raise UsageError(f"{option} {shown(value)}: is also the {other} file; give each output its own file")
        setattr(args, option[2:], str(path))
        chosen.append((option, value, real))
        if option == "--gradescope":
            args.gradescope_checked = True
    if args.report is not None:
        args.report = str(check_output_path(args.report, "--report", folder=True, inputs=inputs))
        _check_report_target(args.report)
        folder = Path(os.path.realpath(args.report))
        for option, value, real in chosen:
            if folder == real or folder in real.parents:
                raise UsageError(
                    f"{option} {shown(value)}: lies inside the --report folder, which the report replaces whole; "
                    "write it beside the report folder"
                )


def _check_report_target(path: str) -> None:
    """An existing folder that is not a report is refused before grading, not replaced after."""
    p = Path(path)
    if p.is_symlink() or (p.exists() and not p.is_dir()):
        raise UsageError(f"{shown(p)} exists and is not a report directory; choose an empty or new folder for --report")
    try:
        foreign = p.is_dir() and any(p.iterdir()) and not (p / MARKER).exists()
    except OSError as e:  # a folder it may not list
        raise path_error("--report", p, e) from None
    if foreign:
        raise UsageError(
            f"{shown(p)} is not empty and was not written by shader-harness; choose an empty or new folder for --report"
        )


def _run(args: argparse.Namespace) -> int:
    from harness.batch.process import WorkerError, WorkerProcess, take_early
    from harness.batch.task import verdict

    _check_outputs(args)
    timeout, memory = parse_limits(args)
    entry = _entry(args.paths)
    check_include_dirs(args.include_dir)
    host = parse_host(args) if entry["kind"] != "pair" else {}  # a plain shader pair: as without one
    student = Path(args.paths[0]).stem
    bindings = None
    if args.bindings is not None:
        from harness.program.binding import load_bindings_file

        bindings = load_bindings_file(args.bindings)
    with tempfile.TemporaryDirectory(prefix="harness-check-") as scratch:
        options = task_options(
            suite=resolved(args.suite) if args.suite is not None else None,  # None: the child's default
            include_dirs=list(args.include_dir),
            preference=[args.prefer],
            reports=args.report is not None,
            memory_limit=memory,
            scratch=scratch,
            checker=os.environ.get(CHECKER_ENV) or None,
            bindings=bindings,
            host=host,
            timeout=timeout,
        )
        wp = take_early(options) or WorkerProcess(options, name="check")  # the one the command line started
        done = False
        try:
            wp.spawn()  # the child loads GL and the Checker while this process reads the suite
            _validate_suite(args)
            _preload_outputs()
            try:
                res = wp.run(student, entry, timeout)
                wp.quit()  # it exits while this process writes the outputs
            except WorkerError as e:  # no child could start: the harness's failure, every output written
                res = {"result": verdict("error", "harness", str(e), options), "notes": [], "sources": None}
            from harness.result import CheckResult

            result = CheckResult.from_json(res["result"])
            if not result.sources:  # a time-out or a crash names no files: the ones given
                result.sources = (
                    {"vertex": entry["vertex"], "fragment": entry["fragment"]}
                    if entry["kind"] == "pair"
                    else {"submission": args.paths[0]}
                )
            unwritten = _write_outputs(args, res, result, student)
            notes = _notes(res.get("notes") or [])
            report = args.report if args.report is not None and "--report" not in unwritten else None
            _print(args, result, notes, res.get("sources") or {}, report)
            done = True
        finally:
            if done:
                try:
                    wp.leave()  # it finishes its clean exit (Mesa's shader cache) on its own
                except _Interrupted:
                    wp.kill()  # every output is written: a signal now only hurries the child
            else:
                wp.kill()  # interrupted or failed: the child's whole process group, at once
                wp.close()
    from harness.report.verdict import verdict as verdict_of

    if unwritten:
        _say_unwritten(args, unwritten)
        return EXIT_USAGE  # the verdict is printed; the file system refused an output: the user's to fix
    if _configuration_problems(args, result):
        return EXIT_USAGE  # the course's bindings do not fit this program: the user's to fix, not the student's
    return verdict_of(result).policy.exit_code  # 0 pass, 1 the student's failure, 3 a harness problem


def _configuration_problems(args: argparse.Namespace, result: CheckResult) -> bool:
    """Configuration problems found only once the program linked (a bindings file naming an input
    the program lacks, unnamed matrices that need one): said on stderr as a usage error is."""
    from harness.report.sanitize import terminal_lines

    found = [e.message for e in result.errors if e.kind == CONFIGURATION]
    for message in found:
        where = f"{args.bindings}: " if args.bindings is not None else ""
        for line in terminal_lines(where + message):
            print(f"harness check: {line}", file=sys.stderr)
    return bool(found)


def _validate_suite(args: argparse.Namespace) -> None:
    """A bad suite or rubric is a usage error (exit 2) before anything is graded."""
    from harness.judge.rubric import load_rubric
    from harness.scene.suite import DEFAULT_SUITE, load_suite

    load_rubric(load_suite(DEFAULT_SUITE if args.suite is None else args.suite))


def _preload_outputs() -> None:
    """What writes the child's result, imported while the child grades (on the other core),
    not after it answers (about 25 ms of a 1.5 s check)."""
    import harness.report.text  # noqa: F401
    import harness.report.verdict  # noqa: F401
    import harness.result  # noqa: F401
    import harness.submission.source  # noqa: F401


def _notes(notes: list[str]) -> list[str]:
    """The task's notes for the student; a harness traceback goes to stderr instead."""
    from harness.report.sanitize import terminal_lines

    kept = []
    for n in notes:
        if n.startswith("Traceback (most recent call last)"):
            for line in terminal_lines(n):
                print(f"harness check: {line}", file=sys.stderr)
        else:
            kept.append(n)
    return kept


def _place_report(args: argparse.Namespace, res: dict[str, Any], result: CheckResult, student: str) -> None:
    """Move the report the child wrote into ``--report DIR``; without one (a time-out, a crash),
    write it here from the verdict."""
    target = Path(args.report)
    handed = res.get("report_dir")
    if handed and Path(handed).is_dir():
        _move_dir(Path(handed), target)
    else:
        from harness.report.html import write_submission_report

        write_submission_report(result, target, title=student)


def _move_dir(src: Path, target: Path) -> None:
    """replace_dir, also across file systems (the scratch folder is in $TMPDIR): a copy beside
    the target first, so that the report still appears whole or not at all."""
    try:
        replace_dir(src, target)
        return
    except OSError as e:
        if isinstance(e, FileExistsError) or e.errno != errno.EXDEV:
            raise
    target.absolute().parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{target.name}.tmp-", dir=target.absolute().parent))
    try:
        shutil.copytree(src, tmp, dirs_exist_ok=True)
        os.chmod(tmp, 0o755)
        replace_dir(tmp, target)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise


def _write_outputs(args: argparse.Namespace, res: dict[str, Any], result: CheckResult, student: str) -> dict[str, str]:
    """Every requested output, each on its own: one the file system refuses (a full disk, a
    folder removed since the checks) does not keep the others from being written. The student's
    results.json first, so that nothing written after it can make it say grading failed.
    Returns {option: why} of those not written."""
    unwritten: dict[str, str] = {}

    def attempt(option: str, write) -> bool:
        try:
            write()
            return True
        except OSError as e:  # FileExistsError: a folder that is not a report appeared since the checks
            unwritten[option] = _reason(e)
            return False

    if args.gradescope is not None:
        from harness.report.gradescope import write_results_json

        args.gradescope_written = attempt("--gradescope", lambda: write_results_json(result, args.gradescope))
    if args.junit is not None:
        from harness.report.junit import write_junit

        attempt("--junit", lambda: write_junit([(student, result)], args.junit))
    if args.report is not None:
        attempt("--report", lambda: _place_report(args, res, result, student))
    return unwritten


def _reason(e: OSError) -> str:
    if isinstance(e, shutil.Error) and e.args and isinstance(e.args[0], list) and e.args[0]:
        why = str(e.args[0][0][-1])  # copytree: (source, destination, str(error)) of each file it could not copy
        return why.partition("] ")[2].partition(": ")[0] or why if why.startswith("[Errno") else why
    if e.strerror:
        return e.strerror
    return str(e)


def _say_unwritten(args: argparse.Namespace, unwritten: dict[str, str]) -> None:
    """One message: which outputs the file system refused and why, which were written."""
    from harness.report.sanitize import terminal_lines

    asked = [(o, v) for o in ("--gradescope", "--junit", "--report") if (v := getattr(args, o[2:])) is not None]
    lines = [f"{o} {shown(v)}: not written: {unwritten[o]}" for o, v in asked if o in unwritten]
    kept = [f"{o} {shown(v)}" for o, v in asked if o not in unwritten]
    lines.append(
        "the verdict above is complete; "
        + (f"written: {', '.join(kept)}" if kept else "no output file was written")
        + "; make room (or choose another place) and run the check again for the rest"
    )
    for line in lines:
        for part in terminal_lines(line):
            print(f"harness check: {part}", file=sys.stderr)


def _print(
    args: argparse.Namespace,
    result: CheckResult,
    notes: list[str],
    sources: dict[str, tuple[str, str]],
    report: str | None,
) -> None:
    if args.json:
        doc = result.to_json()
        doc["notes"] = notes
        json.dump(doc, sys.stdout, indent=2)
        sys.stdout.write("\n")
        return
    from harness.report.text import print_result
    from harness.submission.source import ShaderSource

    shown = {stage: ShaderSource(text, path) for stage, (path, text) in sources.items()}
    print_result(result, notes, shown.get("vertex"), shown.get("fragment"), verbose=args.verbose, report=report)
