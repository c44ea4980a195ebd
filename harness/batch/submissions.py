"""A class's submissions as found on disk: one entry per student (a ZIP, a folder, or loose shader
files sharing a name), its safe id and the hash of what it holds."""

from __future__ import annotations

import hashlib
import os
import re
import stat
import unicodedata
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from harness.atomic import MARKER
from harness.batch.names import readable_name
from harness.errors import UsageError
from harness.submission.discovery import (
    CPP_EXTENSIONS,
    GENERIC_EXTENSIONS,
    STAGE_EXTENSIONS,
)
from harness.submission.unpack import (
    ARCHIVE_SUFFIXES,
    DEFAULT_LIMITS,
    Limits,
    UnpackError,
    open_regular,
    safe_relpath,
    special_file_note,
)


@dataclass
class Submission:
    student: str  # safe for file names: [A-Za-z0-9._~-], never starting with "-" (student_id)
    kind: str  # zip / dir / files / refused
    paths: list[Path]
    problem: str | None = None  # why it is refused before grading (kind == "refused")

    @property
    def source(self) -> str:
        """The paths as a person reads them: bytes that are not UTF-8 escaped (``\\xff``)."""
        return ", ".join(readable_name(str(p)) for p in self.paths)


_UNSAFE = re.compile(r"[^A-Za-z0-9._-]+")
HASH_MARK = "~"  # in an id only where the harness made it: no name kept as it is holds one
_KIND_ORDER = ("dir", "zip", "files", "refused")  # who keeps a shared id: an extracted folder first


def safe_student_id(name: str) -> str:
    """``name`` made [A-Za-z0-9._-] (runs of anything else, undecodable bytes too, one ``_``),
    never starting with ``.``, ``_`` or ``-`` (a folder ``-rf`` under gradescope/ would be an
    option to ``rm *`` there), at most 100 characters. Lossy: see :func:`student_id`."""
    s = _UNSAFE.sub("_", name).strip("._").lstrip("-").lstrip("._") or "student"
    return s[:100]


def student_id(base: str) -> str:
    """The id of the student whose entry is named ``base`` (its stem for a ZIP or loose files),
    a function of the name alone, so a rerun, or a later run with late hand-ins, gives the same
    id. A name that is safe as it is keeps it; any other gets the safe form and a hash of its
    bytes (``a b`` -> ``a_b~3f9c0e12ab``), so two names never share an id: ``a b`` and ``a_b``,
    ``caf\\xff`` and ``caf\\xfe``, ``_alice`` and ``alice`` stay two students."""
    plain = safe_student_id(base)
    if plain == base:
        return plain
    digest = hashlib.sha256(os.fsencode(base)).hexdigest()[:10]
    return f"{plain[:80]}{HASH_MARK}{digest}"


@dataclass
class _Entry:
    base: str  # what the id comes from: a folder's name, a ZIP's or loose files' stem
    tag: str  # what tells it from another entry of the same base: "dir", "zip", "files", "rar", ...
    sub: Submission
    shown: str  # the entry as the notes name it


def _stem(name: str) -> str:
    return name.split(".", 1)[0] if not name.startswith(".") else name


def _rest(name: str, stem: str, default: str) -> str:
    return name[len(stem) + 1 :] if len(name) > len(stem) + 1 else default


OUTPUT_FILES = ("results.sqlite",)  # what marks an output folder of `harness grade` (with MARKER)


def is_output_folder(p: Path) -> bool:
    """Whether a folder is one the harness wrote: a `grade` output folder (it holds the store)
    or a report (`check --report`, marked): never a student's submission."""
    return any(os.path.lexists(p / n) for n in (*OUTPUT_FILES, MARKER))


def find_submissions(
    root: str | Path,
    skipped: list[str] | None = None,
    notes: list[str] | None = None,
    out: str | Path | None = None,
) -> list[Submission]:
    """The submissions folder's entries, one per student, sorted by student id.

    Other entries get no row: their names go to ``skipped`` and a line saying why to ``notes``
    ("skipped README.txt: not a submission ..."), so that every entry is accounted for. An
    output folder (``out``, or any folder holding a store or a report marker) is never a
    student. ``out`` inside a student's entry is a UsageError: its files would be graded as
    the student's, or the student dropped. Paths are kept as found (to open them); what is
    shown of them (``source``, notes, messages) is :func:`readable_name`'s escaped form.

    One entry is one student, and two entries are never one: loose files sharing a stem are
    one entry whatever they are (a FIFO ``alice.vert`` beside ``alice.frag`` makes the entry
    refused, not two rows); ids come from :func:`student_id`, distinct for distinct names; two
    entries of one stem (``alice.zip`` beside a folder ``alice``) are graded apart, the folder
    keeping the id and the other marked by its kind (``alice~zip``), with a note; names that
    look alike when shown (equal but for case, Unicode normalisation or escaped bytes) get a
    note too. Ids depend only on the names in the folder: a rerun gives the same ones.
    """
    root = Path(root)
    if not root.is_dir():
        raise FileNotFoundError(f"{root} is not a folder of submissions")
    out_abs = Path(out).resolve() if out is not None else None
    entries: list[_Entry] = []
    loose: dict[str, list[Path]] = {}  # raw stem -> its shader files, whatever kind of file each is
    problems: dict[str, str] = {}  # raw stem -> why its loose files cannot be graded
    cpp: dict[str, list[Path]] = {}

    def add(base: str, tag: str, sub: Submission, shown: str) -> None:
        entries.append(_Entry(base, tag, sub, shown))

    def skip(name: str, why: str) -> None:
        if skipped is not None:
            skipped.append(name)
        if notes is not None:
            notes.append(f"skipped {readable_name(name)}: {why}")

    if out_abs is not None and out_abs == root.resolve():
        raise UsageError(
            f"--out {readable_name(str(out))} is the submissions folder itself; give an output folder outside it"
        )
    for p in sorted(root.iterdir(), key=lambda x: os.fsencode(x.name)):
        name = p.name
        shown = readable_name(name)
        try:
            st = p.lstat()
        except OSError as e:
            skip(name, f"cannot be read: {e.strerror}")
            continue
        if out_abs is not None and stat.S_ISDIR(st.st_mode):
            here = p.resolve()
            if here == out_abs:
                skip(name, "the output folder (--out)")
                continue
            if here in out_abs.parents:
                raise UsageError(
                    f"--out {readable_name(str(out))} is inside the submission {shown} of "
                    f"{readable_name(str(root))}: its reports would be graded as that student's. "
                    "Give an output folder outside the students' entries"
                )
        if name.startswith(".") or name in ("__MACOSX", "Thumbs.db", "desktop.ini"):
            skip(name, "a hidden or system file, not a submission")
            continue
        suffix = p.suffix.lower()
        stem = _stem(name)
        shader = suffix in STAGE_EXTENSIONS or suffix in GENERIC_EXTENSIONS
        if not stat.S_ISDIR(st.st_mode) and (shader or suffix in CPP_EXTENSIONS):
            (loose if shader else cpp).setdefault(stem, []).append(p)
            if stat.S_ISLNK(st.st_mode):
                problems.setdefault(stem, f"{shown} is a symbolic link; hand in the real file or folder")
            elif (note := special_file_note(shown, st.st_mode)) is not None:
                problems.setdefault(stem, f"{note.removesuffix('; skipped')}; hand in a ZIP archive or a folder")
        elif stat.S_ISLNK(st.st_mode):
            why = f"{shown} is a symbolic link; hand in the real file or folder"
            add(stem, _rest(name, stem, "link"), Submission("", "refused", [p], why), shown)
        elif stat.S_ISDIR(st.st_mode):
            if is_output_folder(p):
                skip(name, "an output folder of shader-harness (it holds results.sqlite or a report), not a student")
                continue
            add(name, "dir", Submission("", "dir", [p]), shown + "/")
        elif (note := special_file_note(shown, st.st_mode)) is not None:
            why = f"{note.removesuffix('; skipped')}; hand in a ZIP archive or a folder"
            add(stem, _rest(name, stem, "special"), Submission("", "refused", [p], why), shown)
        elif name.lower().endswith(".zip"):
            add(name[:-4], name[-3:], Submission("", "zip", [p]), shown)
        elif name.lower().endswith(ARCHIVE_SUFFIXES):
            why = f"{shown}: this archive format is not accepted; hand in a ZIP archive"
            add(stem, _rest(name, stem, "archive"), Submission("", "refused", [p], why), shown)
        else:
            skip(name, "not a submission (a ZIP archive, a folder or shader files)")
    for stem, files in cpp.items():  # alice.cpp beside alice.vert is alice's; main.cpp alone is no one's
        if stem in loose:
            loose[stem] += files
        else:
            for p in files:
                skip(p.name, "a C++ file on its own is not a submission; put it in the student's folder or ZIP")
    for stem, files in loose.items():
        files = sorted(files, key=lambda q: os.fsencode(q.name))
        shown = readable_name(stem) + ".*"
        if stem in problems:
            add(stem, "files", Submission("", "refused", files, problems[stem]), shown)
        else:
            add(stem, "files", Submission("", "files", files), shown)
    return _assign_ids(entries, notes)


def _assign_ids(entries: list[_Entry], notes: list[str] | None) -> list[Submission]:
    """Each entry's id (:func:`student_id`); entries that share one (two of one stem) graded apart."""
    by_id: dict[str, list[_Entry]] = {}
    for e in entries:
        by_id.setdefault(student_id(e.base), []).append(e)
    taken = set(by_id)
    subs: list[Submission] = []
    for sid, group in by_id.items():
        group.sort(key=lambda e: (_KIND_ORDER.index(e.sub.kind), os.fsencode(e.tag), os.fsencode(e.shown)))
        group[0].sub.student = sid
        for e in group[1:]:
            new = f"{sid}{HASH_MARK}{safe_student_id(e.tag)}"
            n = 2
            while new in taken:  # the same tag twice (a hash collision): numbered, in name order
                new = f"{sid}{HASH_MARK}{safe_student_id(e.tag)}{HASH_MARK}{n}"
                n += 1
            taken.add(new)
            e.sub.student = new
        if len(group) > 1 and notes is not None:
            names = ", ".join(e.shown for e in group)
            ids = ", ".join(e.sub.student for e in group)
            notes.append(
                f"{names}: {len(group)} entries of one name, graded apart as {ids}; "
                "if they are one student's hand-in, keep one of them"
            )
        subs += [e.sub for e in group]
    if notes is not None:
        looks: dict[str, list[_Entry]] = {}
        for e in entries:
            group = looks.setdefault(unicodedata.normalize("NFKC", readable_name(e.base)).casefold(), [])
            if all(o.base != e.base for o in group):  # one entry per name: the others are noted above
                group.append(e)
        for group in looks.values():
            if len(group) > 1:
                pairs = ", ".join(f"{e.shown} as {e.sub.student}" for e in group)
                notes.append(
                    f"names that look alike (they differ only in case, accents' encoding or bytes that "
                    f"do not show) are kept apart: {pairs}"
                )
    return sorted(subs, key=lambda s: s.student)


class UnreadableSubmission(Exception):
    """A file of the submission cannot be read (permissions, a file that vanished): the
    student's to fix, never a reason to stop the batch. ``file``: the file, as shown."""

    def __init__(self, message: str, file: str):
        super().__init__(message)
        self.file = file


def content_hash(sub: Submission, limits: Limits = DEFAULT_LIMITS) -> str:
    """A hash of what the submission holds (names and bytes; links by their target).

    Raises :class:`UnreadableSubmission` naming the file (relative to the submissions folder)
    when one cannot be read. Only regular files are opened (O_NONBLOCK: a FIFO never blocks)."""
    h = hashlib.sha256(sub.kind.encode())
    budget = [limits.max_total * 4]

    def shown(p: Path) -> str:
        base = sub.paths[0].parent if sub.paths else p.parent
        try:
            return readable_name(p.relative_to(base).as_posix())
        except ValueError:
            return readable_name(p.name)

    def unreadable(p: Path, e: OSError) -> UnreadableSubmission:
        why = e.strerror or type(e).__name__
        return UnreadableSubmission(
            f"{shown(p)} cannot be read: {why}; hand in files that can be read (check their permissions)", shown(p)
        )

    def file(p: Path, rel: str) -> None:
        h.update(b"\0F" + rel.encode("utf-8", "surrogateescape") + b"\0")
        try:
            with open_regular(p) as f:
                while chunk := f.read(1 << 20):
                    h.update(chunk)
                    budget[0] -= len(chunk)
                    if budget[0] < 0:  # hashing a giant folder is pointless: its size will refuse it
                        h.update(str(os.fstat(f.fileno()).st_size).encode())
                        return
        except OSError as e:
            raise unreadable(p, e) from None

    def walk_error(e: OSError) -> None:
        raise unreadable(Path(e.filename) if e.filename else sub.paths[0], e)

    for p in sub.paths:
        try:
            st = p.lstat()
        except OSError as e:
            raise unreadable(p, e) from None
        if stat.S_ISLNK(st.st_mode):
            h.update(
                b"\0L" + p.name.encode("utf-8", "surrogateescape") + os.readlink(p).encode("utf-8", "surrogateescape")
            )
        elif stat.S_ISDIR(st.st_mode):
            for dirpath, dirnames, filenames in os.walk(p, onerror=walk_error, followlinks=False):
                dirnames.sort()
                for n in sorted(filenames + [d for d in dirnames if os.path.islink(os.path.join(dirpath, d))]):
                    q = Path(dirpath) / n
                    rel = q.relative_to(p).as_posix()
                    try:
                        st = q.lstat()
                    except OSError as e:
                        raise unreadable(q, e) from None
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
        elif stat.S_ISREG(st.st_mode):
            file(p, p.name)
        else:
            h.update(b"\0S" + p.name.encode("utf-8", "surrogateescape"))
    return h.hexdigest()[:32]


def refused(sub: Submission, problem: str) -> Submission:
    """The submission, refused before grading with ``problem`` (the student's to fix)."""
    return Submission(sub.student, "refused", sub.paths, problem)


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
    except OSError as e:  # unreadable since it was hashed: the student's, as in content_hash
        name = readable_name(Path(e.filename).name) if e.filename else sub.student
        return {"kind": "refused", "message": f"{name} cannot be read: {e.strerror}", "reason": "missing"}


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
