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


EXIT_INTERRUPTED = 130  # 128 + SIGINT, as a shell reports a command Ctrl-C stopped


def main(argv: list[str] | None = None) -> int:
    """The command line run: its exit status. A Ctrl-C before the command installs its own
    handler (while its modules import, the parser is built or the options are read) is one
    line and exit 130, never a traceback."""
    argv = sys.argv[1:] if argv is None else argv
    try:
        return _start(argv)
    except KeyboardInterrupt:
        _interrupted(_command(argv))
        return EXIT_INTERRUPTED


def _interrupted(chosen: str | None, when: str = " before it began; nothing was done") -> None:
    name = " ".join(filter(None, ("harness", chosen)))
    try:
        print(f"{name}: interrupted (Ctrl-C){when}", file=sys.stderr)
    except (OSError, ValueError, KeyboardInterrupt):  # stderr closed or a second Ctrl-C: the status says it
        pass


def _start(argv: list[str]) -> int:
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
    except KeyboardInterrupt:  # a command without a handler of its own (render, reference, scenes)
        _interrupted(args.command, "")
        return EXIT_INTERRUPTED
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
    """The ``harness`` program (and ``python -m harness``): :func:`main`, then its exit status.

    Its standard streams are made safe first (:func:`_guard_streams`): a closed, full or
    ASCII-only stdout never changes the exit status."""
    argv = sys.argv[1:]
    try:
        _guard_streams()
    except KeyboardInterrupt:
        _interrupted(_command(argv))
        raise SystemExit(EXIT_INTERRUPTED) from None
    code = main(argv)
    for stream in (sys.stdout, sys.stderr):
        stream.flush()  # a _Guarded stream: never raises
    if isinstance(sys.stdout, _Guarded) and sys.stdout.failure:
        name = " ".join(filter(None, ("harness", _command(argv))))
        print(
            f"{name}: the standard output could not be written ({sys.stdout.failure}); "
            f"the exit status ({code}) is the result",
            file=sys.stderr,
        )
        sys.stderr.flush()
    if _command(argv) not in QUICK_EXIT:
        raise SystemExit(code)
    os._exit(code)


class _Guarded:
    """A standard stream that never raises: where the file behind it refuses a write (closed,
    full: ENOSPC from ``>/dev/full``, a broken pipe) the rest is discarded (the descriptor is
    pointed at /dev/null, so that Python's own last flush at exit cannot fail either, which
    would turn the exit status into 120) and :attr:`failure` says why. Characters its encoding
    lacks (``PYTHONIOENCODING=ascii`` and a student's non-ASCII compile message) are written as
    backslash escapes. Everything else is the wrapped stream's."""

    def __init__(self, stream, fd: int):
        self._stream = stream
        self._fd = fd
        self.failure: str | None = None
        try:
            stream.reconfigure(errors="backslashreplace")
        except (AttributeError, ValueError, OSError):  # not a TextIOWrapper: written as it is
            pass

    def write(self, text: str) -> int:
        if self.failure is None:
            try:
                return self._stream.write(text)
            except (OSError, ValueError) as e:
                self._discard(e)
        return len(text)

    def writelines(self, lines) -> None:
        for line in lines:
            self.write(line)

    def flush(self) -> None:
        try:
            self._stream.flush()
        except (OSError, ValueError) as e:
            self._discard(e)
            try:
                self._stream.flush()  # what it still holds, into /dev/null
            except (OSError, ValueError):
                pass

    def _discard(self, e: BaseException) -> None:
        if self.failure is None:
            self.failure = getattr(e, "strerror", None) or str(e) or type(e).__name__
            if isinstance(e, BrokenPipeError):  # `harness ... | head`: the reader has all it wanted
                self.failure = ""
        try:
            null = os.open(os.devnull, os.O_WRONLY)
            os.dup2(null, self._fd)
            os.close(null)
        except OSError:
            pass

    def __getattr__(self, name: str):
        return getattr(self._stream, name)


def _guard_streams() -> None:
    """Descriptors 0-2 open (a closed one is /dev/null: otherwise the next file or pipe the
    harness opens would take its number, and a grading child would write its stdout into the
    parent's messages), and sys.stdout and sys.stderr wrapped in :class:`_Guarded`."""
    import io

    for fd in (0, 1, 2):
        try:
            os.fstat(fd)
        except OSError:
            null = os.open(os.devnull, os.O_RDWR)
            if null != fd:
                os.dup2(null, fd)
                os.close(null)
    for name, fd in (("stdout", 1), ("stderr", 2)):
        stream = getattr(sys, name)
        if stream is None:  # closed when Python started: written to /dev/null
            stream = io.TextIOWrapper(open(fd, "wb", closefd=False), line_buffering=(name == "stderr"))
        if not isinstance(stream, _Guarded):
            setattr(sys, name, _Guarded(stream, fd))


def _error(command: str, message: object) -> None:
    """The message on stderr, every line escaped for the terminal (harness.report.sanitize) and
    starting ``harness COMMAND:``, so a path or a file name in it cannot pass for another line."""
    from harness.report.sanitize import terminal_lines

    for line in terminal_lines(message):
        print(f"harness {command}: {line}", file=sys.stderr)
