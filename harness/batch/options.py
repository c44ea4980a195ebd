"""What a batch is run with: the TA's options, and what a task receives of them."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.batch.task import DEFAULT_MEMORY_LIMIT, read_tree
from harness.submission.limits import MAX_SOURCE
from harness.submission.pairing import DEFAULT_PREFERENCE
from harness.submission.unpack import (
    DEFAULT_LIMITS,
    Limits,
)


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
        return {
            "suite": suite,
            "suite_text": Path(suite).read_text(encoding="utf-8") if self.dask else None,
            "include_dirs": [str(d) for d in include],
            "include_files": [_include_files(d) for d in include] if self.dask else None,
            "preference": list(self.preference),
            "reports": self.reports,
            "memory_limit": self.memory_limit,
            "max_source": self.max_source,
            "limits": {k: getattr(self.limits, k) for k in Limits.__dataclass_fields__},
            "checker": self.checker,
            "scratch": scratch,
        }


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
