"""A class's submissions as found on disk: one entry per student (a ZIP, a folder, or loose shader
files sharing a name), its safe id and the hash of what it holds."""

from __future__ import annotations

import hashlib
import os
import re
import stat
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.submission.discovery import (
    GENERIC_EXTENSIONS,
    STAGE_EXTENSIONS,
)
from harness.submission.unpack import (
    ARCHIVE_SUFFIXES,
    DEFAULT_LIMITS,
    Limits,
    UnpackError,
    safe_relpath,
)


@dataclass
class Submission:
    student: str  # safe for file names: [A-Za-z0-9._-]
    kind: str  # zip / dir / files / refused
    paths: list[Path]
    problem: str | None = None  # why it is refused before grading (kind == "refused")

    @property
    def source(self) -> str:
        return ", ".join(str(p) for p in self.paths)


def safe_student_id(name: str) -> str:
    s = re.sub(r"[^A-Za-z0-9._-]+", "_", name).strip("._") or "student"
    return s[:100]


def _stem(name: str) -> str:
    return name.split(".", 1)[0] if not name.startswith(".") else name


def find_submissions(root: str | Path, skipped: list[str] | None = None) -> list[Submission]:
    """The submissions folder's entries, one per student, sorted by student id.

    Other files (a README, a script) are not submissions; their names go to ``skipped``.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root} is not a folder of submissions")
    subs: dict[str, Submission] = {}
    loose: dict[str, list[Path]] = {}

    def add(sid: str, sub: Submission) -> None:
        base, n = sid, 2
        while sid in subs:
            sid = f"{base}-{n}"
            n += 1
        sub.student = sid
        subs[sid] = sub

    for p in sorted(root.iterdir(), key=lambda x: x.name):
        name = p.name
        if name.startswith(".") or name in ("__MACOSX", "Thumbs.db", "desktop.ini"):
            continue
        if p.is_symlink():
            add(
                safe_student_id(_stem(name)),
                Submission("", "refused", [p], f"{name} is a symbolic link; hand in the real file or folder"),
            )
        elif p.is_dir():
            add(safe_student_id(name), Submission("", "dir", [p]))
        elif name.lower().endswith(".zip"):
            add(safe_student_id(name[:-4]), Submission("", "zip", [p]))
        elif p.suffix.lower() in STAGE_EXTENSIONS or p.suffix.lower() in GENERIC_EXTENSIONS:
            loose.setdefault(safe_student_id(_stem(name)), []).append(p)
        elif name.lower().endswith(ARCHIVE_SUFFIXES):
            add(
                safe_student_id(_stem(name)),
                Submission("", "refused", [p], f"{name}: this archive format is not accepted; hand in a ZIP archive"),
            )
        elif skipped is not None:
            skipped.append(name)
    for sid, files in sorted(loose.items()):
        add(sid, Submission("", "files", sorted(files)))
    return [subs[k] for k in sorted(subs)]


def content_hash(sub: Submission, limits: Limits = DEFAULT_LIMITS) -> str:
    """A hash of what the submission holds (names and bytes; links by their target)."""
    h = hashlib.sha256(sub.kind.encode())
    budget = [limits.max_total * 4]

    def file(p: Path, rel: str) -> None:
        h.update(b"\0F" + rel.encode("utf-8", "surrogateescape") + b"\0")
        with open(p, "rb") as f:
            while chunk := f.read(1 << 20):
                h.update(chunk)
                budget[0] -= len(chunk)
                if budget[0] < 0:  # hashing a giant folder is pointless: its size will refuse it
                    h.update(str(p.stat().st_size).encode())
                    return

    for p in sub.paths:
        if p.is_symlink():
            h.update(
                b"\0L" + p.name.encode("utf-8", "surrogateescape") + os.readlink(p).encode("utf-8", "surrogateescape")
            )
        elif p.is_dir():
            for dirpath, dirnames, filenames in os.walk(p, followlinks=False):
                dirnames.sort()
                for n in sorted(filenames + [d for d in dirnames if os.path.islink(os.path.join(dirpath, d))]):
                    q = Path(dirpath) / n
                    rel = q.relative_to(p).as_posix()
                    st = q.lstat()
                    if stat.S_ISLNK(st.st_mode):
                        h.update(
                            b"\0L"
                            + rel.encode("utf-8", "surrogateescape")
                            + os.readlink(q).encode("utf-8", "surrogateescape")
                        )
                    elif stat.S_ISREG(st.st_mode):
                        file(q, rel)
                    else:
                        h.update(b"\0S" + rel.encode("utf-8", "surrogateescape"))
        elif p.is_file():
            file(p, p.name)
    return h.hexdigest()[:32]


def entry_for(sub: Submission, for_network: bool = False, limits: Limits = DEFAULT_LIMITS) -> dict[str, Any]:
    """The plain-data description of a submission a task receives."""
    if sub.kind == "refused":
        return {"kind": "refused", "message": sub.problem or "refused", "reason": "unsafe"}
    if not for_network:
        if sub.kind == "files":
            return {"kind": "files", "paths": [str(p) for p in sub.paths]}
        return {"kind": "path", "path": str(sub.paths[0])}
    # a remote worker cannot read our disk: send the bytes (within the same size limits)
    try:
        if sub.kind == "zip":
            p = sub.paths[0]
            if p.stat().st_size > limits.max_total:
                raise UnpackError(f"{p.name} is larger than {limits.max_total // 2**20} MiB", "too-large")
            return {"kind": "zip-bytes", "data": p.read_bytes()}
        files: dict[str, bytes] = {}
        total = 0
        roots = [(sub.paths[0], None)] if sub.kind == "dir" else [(p, p.name) for p in sub.paths]
        for base, single in roots:
            items = [(base, single)] if single else _walk(base, limits)
            for path, rel in items:
                data = path.read_bytes()
                total += len(data)
                if len(data) > limits.max_file or total > limits.max_total:
                    raise UnpackError(f"{rel} makes the submission larger than the limits", "too-large")
                files[str(safe_relpath(rel))] = data
        return {"kind": "file-bytes", "files": files}
    except UnpackError as e:
        return {"kind": "refused", "message": str(e), "reason": e.reason}


def _walk(base: Path, limits: Limits) -> Iterable[tuple[Path, str]]:
    count = 0
    for dirpath, dirnames, filenames in os.walk(base, followlinks=False):
        dirnames.sort()
        for n in sorted(dirnames):
            if os.path.islink(os.path.join(dirpath, n)):
                raise UnpackError(f"{n} is a symbolic link; links are not accepted", "symlink")
        for n in sorted(filenames):
            q = Path(dirpath) / n
            st = q.lstat()
            if stat.S_ISLNK(st.st_mode):
                raise UnpackError(f"{q.relative_to(base)} is a symbolic link; links are not accepted", "symlink")
            if not stat.S_ISREG(st.st_mode):
                raise UnpackError(f"{q.relative_to(base)} is not a plain file", "unsafe-path")
            count += 1
            if count > limits.max_files:
                raise UnpackError(f"more than {limits.max_files} files", "too-many-files")
            yield q, q.relative_to(base).as_posix()
