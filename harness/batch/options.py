"""What a batch is run with: the TA's options, and what a task receives of them.

``harness check`` and ``harness grade`` share the limits and their parsing here (one
definition): ``--timeout`` and ``--memory-limit`` mean the same in both, and the task options
either builds come from :func:`task_options`, so a shader is held to the same limits by both.
"""

from __future__ import annotations

import argparse
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.batch.task import DEFAULT_MEMORY_LIMIT, read_tree
from harness.errors import UsageError, given
from harness.submission.limits import MAX_SOURCE
from harness.submission.pairing import DEFAULT_PREFERENCE
from harness.submission.unpack import (
    DEFAULT_LIMITS,
    Limits,
)

DEFAULT_TIMEOUT = 60.0  # seconds per submission: the 40 renders of a correct shader take about 1 s


def add_limit_arguments(p: argparse.ArgumentParser, per: str) -> None:
    """``--timeout`` and ``--memory-limit``, as both commands take them (validated by :func:`parse_limits`)."""
    p.add_argument(
        "--timeout",
        type=float,
        default=DEFAULT_TIMEOUT,
        metavar="SECONDS",
        help=f"wall-clock limit {per} (default {DEFAULT_TIMEOUT:g})",
    )
    p.add_argument(
        "--memory-limit",
        type=float,
        default=DEFAULT_MEMORY_LIMIT / 2**30,
        metavar="GIB",
        help=f"address-space limit per grading process in GiB (default {DEFAULT_MEMORY_LIMIT / 2**30:g})",
    )


# The ranges the limits may take (exit 2 outside them), each from a measured need.
#
# --timeout: a time-out is the student's failure (harness.status), so a limit under what a correct
# pair needs fails every student. Measured on the busy 2-core CI machine: a correct pair's task
# 0.3-0.6 s with a warm cache, 2-3 s with a cold one and a suite of its own (its references are
# rendered within the first task); 5 s leaves 1.7 times the worst. At most an hour: the slowest
# shader of the hostile corpus stops after 34 s, and a longer limit lets one endless shader hold
# a worker for hours (the value is most likely milliseconds given for seconds).
MIN_TIMEOUT = 5.0
MAX_TIMEOUT = 3600.0
# --memory-limit (RLIMIT_AS of a grading child, in GiB): the smallest limit under which a pair
# grades, found by bisection with a cold cache (references, lighting bases and G-buffers made in
# the child): the reference pair 0.92 GiB, the specular mutant (the image diagnosis too) 0.98 GiB,
# with llvmpipe on its calling thread (LP_NUM_THREADS=0, the harness's default). With rasterizer
# threads (LP_NUM_THREADS set by the user) address space grows: 4 threads 1.57 GiB, 16 threads
# 2.02 GiB, 32 and 64 pass at 2.5 GiB. The minimum is 1.5 times the need; below it every
# student "crashed" or a libEGL error. At most 1024 GiB: more than any machine's address space
# need, and the option is in GiB (a value in MiB or bytes given by mistake is refused, not taken
# as no limit; past 2**63 bytes setrlimit cannot take it).
MIN_MEMORY_GIB = 1.5
MIN_MEMORY_GIB_THREADED = 3.0
MAX_MEMORY_GIB = 1024.0
# --jobs: each worker is a process of 580-630 MiB peak RSS (benchmarks/README.md, runs 8 and 9),
# so more workers than the machine's memory holds at 640 MiB each are killed for memory (their
# students' rows "crashed") or swap; never more than 256 (a process per worker, started at once).
WORKER_MEMORY = 640 * 2**20
MAX_JOBS = 256


def parse_limits(args: argparse.Namespace) -> tuple[float, int]:
    """(timeout in seconds, memory limit in bytes) from the parsed options, or UsageError.

    nan, inf, zero and negative values are refused (each would silently mean "no limit": a nan
    deadline never passes, a zero RLIMIT_AS is taken as none), and so is a value outside the
    range above, with the reason."""
    timeout = _positive(args.timeout, "--timeout", "seconds")
    if not MIN_TIMEOUT <= timeout <= MAX_TIMEOUT:
        raise UsageError(
            f"--timeout {args.timeout:g}: give {MIN_TIMEOUT:g} to {MAX_TIMEOUT:g} seconds per submission "
            f"(default {DEFAULT_TIMEOUT:g}): "
            + (
                "a correct pair takes up to 3 s (references made in its first task), and a time-out is the "
                "student's failure"
                if timeout < MIN_TIMEOUT
                else "the slowest shader stops within a minute; the value is in seconds, not milliseconds"
            )
        )
    gib = _positive(args.memory_limit, "--memory-limit", "GiB")
    least = min_memory_gib()
    if gib < least:
        threads = "" if least == MIN_MEMORY_GIB else " with llvmpipe's rasterizer threads (LP_NUM_THREADS)"
        raise UsageError(
            f"--memory-limit {args.memory_limit:g}: at least {least:g} GiB{threads}: grading one pair needs "
            f"about {least / 1.5:g} GiB of address space (llvmpipe, numpy, OpenCV), and under less every "
            f"student's check fails; give e.g. --memory-limit {DEFAULT_MEMORY_LIMIT / 2**30:g} (the default)"
        )
    if gib > MAX_MEMORY_GIB:
        raise UsageError(
            f"--memory-limit {args.memory_limit:g}: at most {MAX_MEMORY_GIB:g} GiB; the limit is in GiB "
            f"(e.g. --memory-limit {DEFAULT_MEMORY_LIMIT / 2**30:g}, the default), not MiB or bytes"
        )
    return timeout, int(gib * 2**30)


def min_memory_gib() -> float:
    """The smallest --memory-limit, in GiB: more where llvmpipe runs rasterizer threads."""
    value = os.environ.get("LP_NUM_THREADS", "0").strip()
    try:
        threads = int(value)
    except ValueError:
        threads = 1  # not a number: Mesa's own default, a thread per core
    return MIN_MEMORY_GIB if threads <= 0 else MIN_MEMORY_GIB_THREADED


def max_jobs() -> int:
    """How many workers this machine's memory holds (at least 1, at most MAX_JOBS)."""
    try:
        memory = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (AttributeError, OSError, ValueError):
        return MAX_JOBS
    return max(1, min(MAX_JOBS, memory // WORKER_MEMORY))


def parse_jobs(jobs: int) -> int:
    """--jobs, from 1 to what the machine holds (UsageError otherwise)."""
    if jobs < 1:
        raise UsageError(f"--jobs {jobs}: must be at least 1")
    most = max_jobs()
    if jobs > most:
        raise UsageError(
            f"--jobs {jobs}: at most {most} on this machine: each worker needs about "
            f"{WORKER_MEMORY // 2**20} MiB of memory"
            + (f" and this machine has {_memory_gib():.0f} GiB" if most < MAX_JOBS else "")
            + f"; give e.g. --jobs {min(most, os.cpu_count() or 1)} (one per core)"
        )
    return jobs


def _memory_gib() -> float:
    try:
        return os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE") / 2**30
    except (AttributeError, OSError, ValueError):
        return 0.0


def check_include_dirs(dirs: list[str]) -> None:
    """Every ``--include-dir`` an existing folder, or UsageError (exit 2) before any grading:
    ``check`` and ``grade`` refuse a missing one alike (a misspelt folder would otherwise fail
    every student who includes the framework's files, as "#include not found")."""
    from harness.errors import path_error, shown

    for d in dirs:
        if not os.path.isdir(d):
            try:
                os.stat(d)
            except (OSError, ValueError) as e:  # absent, a name too long, a folder not searchable
                if isinstance(e, OSError):
                    raise path_error("--include-dir", d, e) from None
            raise UsageError(f"--include-dir {shown(d)}: not a folder; give the folder that holds the #include files")


FRAMEWORK_ENV = "HARNESS_FRAMEWORK"  # the course setting: the framework folder (Gradescope, CI)
SANDBOX_ENV = "HARNESS_SANDBOX"  # the course setting: "bwrap" (default) or the fallback it names
# harness.host.sandbox.SETTINGS, spelt here so that reading the command line imports no host stage
# (numpy); parse_host checks they agree
SANDBOX_SETTINGS = ("bwrap", "none-i-accept-the-risk")


def add_host_arguments(p: argparse.ArgumentParser) -> None:
    """``--framework`` and ``--sandbox``, as both commands take them (defaults: the course
    setting in the environment, :data:`FRAMEWORK_ENV` and :data:`SANDBOX_ENV`)."""
    p.add_argument(
        "--framework",
        type=given("folder"),
        metavar="DIR",
        default=None,
        help="the course framework's root (source/, build/): grade the whole hand-in, its C++ built "
        f"over it and run (default: ${FRAMEWORK_ENV}; without one, the shaders only)",
    )
    p.add_argument(
        "--sandbox",
        default=None,
        choices=SANDBOX_SETTINGS,
        help=f"how the student's program is run (default: ${SANDBOX_ENV}, else bwrap); "
        f"{SANDBOX_SETTINGS[1]} runs it without a sandbox where none can be made (a container)",
    )


def parse_host(args: argparse.Namespace) -> dict[str, Any]:
    """The host options of a task from ``--framework``/``--sandbox`` or the course setting:
    {} without a framework (shaders only, as before); UsageError (exit 2) naming the option or
    variable and what to give where the folder is missing, a file or not a framework."""
    from harness.errors import path_error, shown

    given, where = args.framework, "--framework"
    if given is None and os.environ.get(FRAMEWORK_ENV, "").strip():
        given, where = os.environ[FRAMEWORK_ENV].strip(), f"${FRAMEWORK_ENV}"
    sandbox = args.sandbox
    if sandbox is None:
        sandbox = os.environ.get(SANDBOX_ENV, "").strip() or SANDBOX_SETTINGS[0]
        if sandbox not in SANDBOX_SETTINGS:
            raise UsageError(f"${SANDBOX_ENV}={sandbox}: give one of {', '.join(SANDBOX_SETTINGS)}")
    if given is None:
        return {}  # the shaders only: no host stage imported (numpy stays out of `check`'s parent)
    from harness.host.build import NATIVE
    from harness.host.framework import Framework
    from harness.host.sandbox import SETTINGS

    assert SETTINGS == SANDBOX_SETTINGS, "harness.host.sandbox.SETTINGS changed: update SANDBOX_SETTINGS"
    try:
        os.stat(given)
    except FileNotFoundError:
        raise UsageError(
            f"{where} {shown(given)}: no such folder; give the course framework's root (the folder with "
            "source/framework and build/dependencies/GL_platform_tools)"
        ) from None
    except (OSError, ValueError) as e:
        if isinstance(e, OSError):
            raise path_error(where, given, e) from None
        raise UsageError(f"{where} {shown(given)}: {e}") from None
    if not os.path.isdir(given):
        raise UsageError(
            f"{where} {shown(given)}: a file, not a folder; give the course framework's root folder (it holds "
            "source/ and build/), not an archive or a file in it"
        )
    try:
        fw = Framework.open(given)
        content = fw.content_hash
    except UsageError as e:
        text = str(e)  # "framework PATH: ..." named by the option or variable it came from
        named = text.replace("framework ", f"{where} ", 1) if text.startswith("framework ") else text
        raise UsageError(named) from None
    except OSError as e:
        raise path_error(where, given, e) from None
    from harness.cachedir import code_hash

    return {
        "framework": str(fw.root),
        "framework_hash": content,
        "native_hash": code_hash(NATIVE)[:16],
        "sandbox": sandbox,
    }


def host_timeout(timeout: float) -> float:
    """The program's own wall-clock limit inside the task's: a quarter of --timeout, at most
    10 s (harness.batch.handin.RUN_TIMEOUT) and at least 1 s, so that a hang still leaves the
    task time to build before it and grade the shaders after it."""
    from harness.batch.handin import RUN_TIMEOUT

    return max(1.0, min(RUN_TIMEOUT, timeout / 4))


def _positive(value: float, option: str, unit: str) -> float:
    if not math.isfinite(value) or value <= 0:
        raise UsageError(f"{option} {value:g}: must be a positive number of {unit}")
    return float(value)


def task_options(
    *,
    suite: str | None,
    include_dirs: list[str],
    preference: list[str],
    reports: bool,
    memory_limit: int,
    scratch: str | None,
    max_source: int = MAX_SOURCE,
    limits: Limits = DEFAULT_LIMITS,
    checker: str | None = None,
    bindings: dict[str, str] | None = None,
    host: dict[str, Any] | None = None,
    timeout: float = DEFAULT_TIMEOUT,
) -> dict[str, Any]:
    """The options a task receives (plain data), for a batch and for a single check alike
    (``suite`` None: the default suite, found by the child). ``host``: :func:`parse_host`'s
    (a framework: the whole hand-in is graded), absent for the shaders only."""
    extra = {**host, "host_timeout": host_timeout(timeout)} if host else {}
    return {
        **extra,
        "suite": suite,
        "include_dirs": list(include_dirs),
        "preference": list(preference),
        "reports": reports,
        "memory_limit": memory_limit,
        "max_source": max_source,
        "limits": {k: getattr(limits, k) for k in Limits.__dataclass_fields__},
        "checker": checker,
        "bindings": bindings,
        "scratch": scratch,  # also for Mesa's cache where the harness's user cache cannot be written
    }


@dataclass
class BatchOptions:
    out_dir: Path
    jobs: int = 1
    timeout: float = DEFAULT_TIMEOUT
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
    bindings: dict[str, str] | None = None  # input name -> role for the whole class (--bindings)
    host: dict[str, Any] = field(default_factory=dict)  # parse_host(): the framework, the sandbox
    wait: bool = False  # another run holds the output folder: wait for it (--wait) instead of refusing
    progress: bool | None = None  # None: when stderr is a terminal

    def task_options(self, scratch: str | None) -> dict[str, Any]:
        from harness.scene.suite import DEFAULT_SUITE

        suite = str(Path(DEFAULT_SUITE if self.suite is None else self.suite).resolve())
        include = [Path(d).resolve() for d in self.include_dirs]
        opts = task_options(
            suite=suite,
            include_dirs=[str(d) for d in include],
            preference=list(self.preference),
            reports=self.reports,
            memory_limit=self.memory_limit,
            scratch=scratch,
            max_source=self.max_source,
            limits=self.limits,
            checker=self.checker,
            bindings=dict(self.bindings) if self.bindings else None,
            host=dict(self.host) or None,
            timeout=self.timeout,
        )
        if self.bindings:
            opts["class_bindings"] = True  # one file for a whole class: names a hand-in lacks are skipped
        opts["suite_text"] = Path(suite).read_text(encoding="utf-8") if self.dask is not None else None
        opts["include_files"] = [_include_files(d) for d in include] if self.dask is not None else None
        return opts


class BatchError(RuntimeError):
    """The batch itself failed (no worker could start, the cluster is unreachable)."""


MAX_SHIPPED_INCLUDES = 8 * 2**20  # bytes of include folders sent to dask workers with every task


def _include_files(folder: Path) -> dict[str, bytes]:
    """An include folder's files, for dask workers that cannot read this machine's disk."""
    if not folder.is_dir():
        return {}
    if sum(q.stat().st_size for q in folder.rglob("*") if q.is_file() and not q.is_symlink()) > MAX_SHIPPED_INCLUDES:
        raise BatchError(
            f"include folder {folder} holds more than {MAX_SHIPPED_INCLUDES // 2**20} MiB; "
            "dask workers receive it with every task: point --include-dir at the "
            "framework's shader folder only"
        )
    return read_tree(folder)
