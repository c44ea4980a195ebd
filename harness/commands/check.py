"""`harness check VERT FRAG` (or `harness check SUBMISSION`): one verdict, in about a second."""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

from harness.errors import UsageError
from harness.result import FAILED, CheckResult, ErrorInfo
from harness.submission.source import ShaderSource

MAX_SHADER_BYTES = 1 << 20


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument(
        "paths",
        nargs="+",
        metavar="PATH",
        help="VERT FRAG, or one submission (a ZIP archive or a folder) found as `harness grade` finds it",
    )
    p.add_argument("--json", action="store_true", help="print the result as one JSON document on stdout")
    p.add_argument("-v", "--verbose", action="store_true", help="list every case, not only the failing ones")
    p.add_argument("--suite", default=None, help="scene suite TOML (default: reference_scenes/task3.toml)")
    p.add_argument("--bindings", default=None, help="TOML file with a [bindings] table: input name -> role")
    p.add_argument("--report", metavar="DIR", help="write an HTML report (index.html and images) into DIR")
    p.add_argument("--junit", metavar="FILE", help="write JUnit XML")
    p.add_argument("--gradescope", metavar="FILE", help="write a Gradescope results.json (also when grading fails)")
    p.add_argument("--prefer", default="task3", help="folder name preferred when a submission has several shaders")
    p.add_argument(
        "--include-dir",
        action="append",
        default=[],
        metavar="DIR",
        help="where `#include` files are found besides the submission (the course framework's)",
    )


class _NotFound(Exception):
    """The submission holds no usable pair: the student's failure, with what was found."""


def _sources(args, workdir: Path) -> tuple[ShaderSource, ShaderSource, list[str]]:
    paths = [Path(p) for p in args.paths]
    for p in paths:
        if not p.exists():
            raise UsageError(f"{p}: no such file or folder")
    if len(paths) == 2 and all(p.is_file() for p in paths):
        for p in paths:
            if p.stat().st_size > MAX_SHADER_BYTES:
                raise UsageError(f"{p}: larger than 1 MiB; give the shader source file")
        return ShaderSource.from_file(paths[0]), ShaderSource.from_file(paths[1]), []
    if len(paths) == 1:
        from harness.submission.discovery import DiscoveryError, load_submission

        try:
            return load_submission(paths[0], workdir, preference=(args.prefer,), include_dirs=args.include_dir or None)
        except DiscoveryError as e:
            raise _NotFound(str(e)) from None
    raise UsageError("give a vertex and a fragment shader (VERT FRAG), or one submission (a ZIP or a folder)")


def run(args) -> int:
    try:
        return _run(args)
    except UsageError as e:
        _gradescope_on_failure(args, None, f"harness check could not start: {e}")
        raise
    except Exception as e:
        _gradescope_on_failure(args, None, f"internal harness error: {type(e).__name__}: {e}")
        raise


def _gradescope_on_failure(args, result, error: str) -> None:
    if getattr(args, "gradescope", None):
        from harness.report.gradescope import write_results_json

        write_results_json(result, args.gradescope, error=error)


def _run(args) -> int:
    from harness.judge.rubric import load_rubric
    from harness.scene.suite import DEFAULT_SUITE, load_suite

    suite = load_suite(args.suite or DEFAULT_SUITE)
    load_rubric(suite)  # a bad rubric is a usage error (exit 2) before anything is rendered
    bindings = None
    if args.bindings:
        from harness.program.binding import load_bindings_file

        bindings = load_bindings_file(args.bindings)
    notes: list[str] = []
    vertex = fragment = None
    with tempfile.TemporaryDirectory(prefix="harness-check-") as tmp:
        try:
            vertex, fragment, notes = _sources(args, Path(tmp))
        except _NotFound as e:
            result = CheckResult(passed=False, status=FAILED, sources={"submission": args.paths[0]})
            result.errors.append(ErrorInfo("discovery", str(e), args.paths[0]))
        else:
            from harness.judge.checker import Checker

            result = Checker(suite).check(vertex, fragment, bindings, keep_images=bool(args.report))
    _write_outputs(args, result, vertex, fragment)
    if args.json:
        doc = result.to_json()
        doc["notes"] = notes
        json.dump(doc, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        from harness.report.text import print_result

        print_result(result, notes, vertex, fragment, verbose=args.verbose, report=args.report)
    from harness.report.verdict import verdict

    return verdict(result).policy.exit_code  # EXIT_PASS, EXIT_FAIL or EXIT_INTERNAL, as status.py says


def _write_outputs(args, result: CheckResult, vertex, fragment) -> None:
    student = Path(args.paths[0]).stem
    if args.report:
        from harness.report.html import write_submission_report

        sources = {s: (src.path, src.text) for s, src in (("vertex", vertex), ("fragment", fragment)) if src}
        try:
            write_submission_report(result, args.report, sources=sources, title=student)
        except FileExistsError as e:
            raise UsageError(f"{args.report}: {e}; choose an empty or new folder for --report") from None
    if args.junit:
        from harness.report.junit import write_junit

        write_junit([(student, result)], args.junit)
    if args.gradescope:
        from harness.report.gradescope import write_results_json

        write_results_json(result, args.gradescope)
