"""`harness` command line: one module per subcommand under ``harness/commands``.

Exit codes: 0 all checks pass; 1 the submission fails a check (a compile error included);
2 usage problem (missing file, bad option, unreadable scene file); 3 internal harness error.
Subcommand modules are imported only when chosen, so a quick command stays quick.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys
import traceback

from harness.errors import EnvironmentProblem, UsageError

os.environ.setdefault("PYOPENGL_PLATFORM", "egl")

EXIT_PASS, EXIT_FAIL, EXIT_USAGE, EXIT_INTERNAL = 0, 1, 2, 3

# subcommand -> (module under harness.commands, one-line help)
COMMANDS = {
    "check": ("check", "check one shader pair (or one submission) against the scene suite"),
    "grade": ("grade", "grade a folder of submissions: reports, results.csv, JUnit, Gradescope"),
    "scenes": ("scenes", "list the suite's cases with their purposes"),
    "render": ("render", "write the student's image of one case"),
    "reference": ("reference", "write a reference image of one case"),
}


def _parser(chosen: str | None) -> argparse.ArgumentParser:
    from harness import __version__

    p = argparse.ArgumentParser(prog="harness", description=__doc__.splitlines()[0])
    p.add_argument("--version", action="version", version=f"shader-harness {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_) in COMMANDS.items():
        sp = sub.add_parser(name, help=help_, description=help_)
        if name == chosen:
            importlib.import_module(f"harness.commands.{module}").add_arguments(sp)
    return p


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    chosen = _command(argv)
    early = _early_children(chosen, argv)
    if early:  # grading children start now, while this process reads its options
        from harness.batch.process import discard_early, start_early

        start_early({}, name=chosen, count=early)  # Mesa's cache: the harness's own (process._mesa_cache)
        try:
            return _main(argv, chosen)
        finally:
            discard_early()  # those the command did not take
    return _main(argv, chosen)


def _early_children(chosen: str | None, argv: list[str]) -> int:
    """How many grading children to start before the command line is parsed: one for
    ``check``; ``--jobs`` for ``grade`` grading here (none with ``--dask``). A guess from the
    words alone: a child the command does not take is ended."""
    if chosen == "check":
        return 1
    if chosen != "grade" or "--dask" in argv or any(a.startswith("--dask=") for a in argv):
        return 0
    jobs = "1"
    for i, a in enumerate(argv):
        if a == "--jobs" and i + 1 < len(argv):
            jobs = argv[i + 1]
        elif a.startswith("--jobs="):
            jobs = a.partition("=")[2]
    try:
        return min(max(int(jobs), 1), os.cpu_count() or 1, 16)
    except ValueError:
        return 0  # parsing will say what is wrong


def _command(argv: list[str]) -> str | None:
    """The subcommand named on the command line (its first word not an option), if it is one."""
    word = next((a for a in argv if not a.startswith("-")), None)
    return word if word in COMMANDS else None


def _main(argv: list[str], chosen: str | None) -> int:
    parser = _parser(chosen)
    try:
        args = parser.parse_args(argv)
    except SystemExit as e:  # argparse: 0 for --help, 2 for bad usage
        return int(e.code or 0)
    if not args.command:
        parser.print_help()
        return EXIT_USAGE
    module = importlib.import_module(f"harness.commands.{COMMANDS[args.command][0]}")
    try:
        return module.run(args)
    except UsageError as e:  # its message may name a path or a student's file: escaped, line by line
        _error(args.command, e)
        return EXIT_USAGE
    except EnvironmentProblem as e:  # the machine lacks a library or device: one line, exit 3
        _error(args.command, f"{e} (not the submission's fault)")
        return EXIT_INTERNAL
    except KeyboardInterrupt:
        return 130
    except BrokenPipeError:  # output piped into `head`: not an error
        sys.stderr.close()
        return EXIT_PASS
    except Exception:  # a harness bug: never a student's failure, never a pass
        print(f"harness {args.command}: internal error (not the submission's fault); please report:", file=sys.stderr)
        _error(args.command, traceback.format_exc())
        return EXIT_INTERNAL


# Commands whose every output is written, every child ended and no GL context open when main()
# returns: the `harness` program then exits without Python's teardown of numpy, OpenCV and the
# rest, 40-50 ms of a `harness check` of 1.5 s (measured on a 2-core machine).
QUICK_EXIT = {"check", "scenes"}  # not render or reference: their GL context is this process's


def entry() -> None:
    """The ``harness`` program (and ``python -m harness``): :func:`main`, then its exit status."""
    argv = sys.argv[1:]
    code = main(argv)
    if _command(argv) not in QUICK_EXIT:
        raise SystemExit(code)
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError):  # a closed stream or a broken pipe: nothing more to say
            pass
    os._exit(code)


def _error(command: str, message: object) -> None:
    """The message on stderr, every line escaped for the terminal (harness.report.sanitize) and
    starting ``harness COMMAND:``, so a path or a file name in it cannot pass for another line."""
    from harness.report.sanitize import terminal_lines

    for line in terminal_lines(message):
        print(f"harness {command}: {line}", file=sys.stderr)
