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
from harness.errors import UsageError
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


def parse_limits(args: argparse.Namespace) -> tuple[float, int]:
    """(timeout in seconds, memory limit in bytes) from the parsed options, or UsageError.

    nan, inf, zero and negative values are refused: each would silently mean "no limit" (a
    nan deadline never passes, a zero RLIMIT_AS is taken as none)."""
    timeout = _positive(args.timeout, "--timeout", "SECONDS")
    gib = _positive(args.memory_limit, "--memory-limit", "GiB")
    memory = int(gib * 2**30)
    if memory < 1:
        raise UsageError(f"--memory-limit {args.memory_limit:g}: too small; give GiB, e.g. --memory-limit 4")
    return timeout, memory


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
) -> dict[str, Any]:
    """The options a task receives (plain data), for a batch and for a single check alike
    (``suite`` None: the default suite, found by the child)."""
    return {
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
    wait: bool = False  # another run holds the output folder: wait for it (--wait) instead of refusing
    progress: bool | None = None  # None: when stderr is a terminal

    def task_options(self, scratch: str | None) -> dict[str, Any]:
        from harness.scene.suite import DEFAULT_SUITE

        suite = str(Path(self.suite or DEFAULT_SUITE).resolve())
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
        )
        if self.bindings:
            opts["class_bindings"] = True  # one file for a whole class: names a hand-in lacks are skipped
        opts["suite_text"] = Path(suite).read_text(encoding="utf-8") if self.dask else None
        opts["include_files"] = [_include_files(d) for d in include] if self.dask else None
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
