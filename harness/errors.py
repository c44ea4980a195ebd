"""Errors that are the user's to fix, shared by every stage (the CLI turns them into exit 2),
and the one policy on where an output of the harness may go (:func:`check_output_path`)."""

from __future__ import annotations

import argparse
import errno
import os
import stat
from collections.abc import Callable, Collection, Iterable
from dataclasses import dataclass
from pathlib import Path

# The kind of an ErrorInfo for a problem in the course's own data (a bindings file that does not
# fit the program, unnamed matrices that need one) that shows only once a program is linked:
# neither a pass nor the student's failure. The check's status is "error" (not the student's
# fault, regraded by `grade --resume`); `harness check` exits 2 with the message.
CONFIGURATION = "configuration"


class UsageError(Exception):
    """Bad input from the user (exit 2): a missing file, a bad option, an unusable data file.

    The message names the file (and the key or line) and says what to do."""


class ConfigurationError(UsageError):
    """A configuration problem found only while checking one program (after linking): the
    checker reports it as an error of kind :data:`CONFIGURATION`, never as the student's failure."""


def shown(path: str | os.PathLike) -> str:
    """A path as a message shows it: at most about 160 characters (a 5000-byte argument is
    named, not printed whole)."""
    text = os.fsdecode(path)
    return text if len(text) <= 160 else text[:100] + "..." + text[-50:]


def path_error(what: str, path: str | os.PathLike, e: OSError) -> UsageError:
    """An OSError met while looking at a path the user gave (too long, not searchable, a loop
    of links) as the usage error that names it."""
    reason = e.strerror or str(e)
    hint = "choose a shorter path" if e.errno == errno.ENAMETOOLONG else "check the path"
    return UsageError(f"{what} {shown(path)}: {reason.lower()}; {hint}".lstrip())


def working_folder() -> str:
    """The current folder, or UsageError where it was removed since the command started (a
    relative path cannot be resolved then; an absolute one needs no current folder)."""
    try:
        return os.getcwd()
    except OSError:
        raise UsageError(
            "the current folder no longer exists; cd to a folder that exists or give absolute paths"
        ) from None


def resolved(path: str | os.PathLike) -> str:
    """``os.path.realpath(path)``, the current folder used only for a relative path: a usage
    error, not a traceback, where that folder was removed (:func:`working_folder`)."""
    text = os.fsdecode(path)
    return os.path.realpath(text if os.path.isabs(text) else os.path.join(working_folder(), text))


def given(what: str = "file", optional: bool = True) -> Callable[[str], str]:
    """An argparse ``type=`` for an option or argument whose value names something (a file, a
    folder, an address, a case): an empty value (``--junit ''``, ``--suite "$UNSET"``) is a usage
    error (exit 2) naming the option, never taken as "not given" (an output silently not
    written, the default suite used instead of the file asked for). ``what``: "file", "folder",
    or the words for what to give; ``optional``: the option may be left out (said as the other way)."""
    name = f"a {what} name" if what in ("file", "folder") else what
    message = f"empty; give {name}" + (", or leave the option out" if optional else "")

    def check(value: str) -> str:
        if value == "":
            raise argparse.ArgumentTypeError(message)
        return value

    check.__name__ = what  # argparse names the type in some of its messages
    return check


class EnvironmentProblem(RuntimeError):
    """The machine the harness runs on lacks what grading needs (a GL device, a system library):
    the harness's environment, never the student's fault (status "error", exit 3). The message is
    one line that says what to install or change."""


# errno values of a full disk: no space left, or the user's quota spent
DISK_FULL = frozenset({errno.ENOSPC, errno.EDQUOT})


def unwritten(option: str, path: str | os.PathLike, e: OSError) -> Exception:
    """The error to raise where an output passed its checks and the file system refused it after
    the work (render's and reference's ``-o``): a full disk (:data:`DISK_FULL`; where the writer
    found no errno, harness.imagefile says ENOSPC from the folder's free space) is the machine's
    problem, :class:`EnvironmentProblem` (exit 3) saying "no space left on DIR"; anything else
    the user's, a UsageError naming the option and the path."""
    label = f"{option} {shown(path)}"
    if e.errno in DISK_FULL:
        folder = os.path.dirname(os.fsdecode(path)) or "."
        return EnvironmentProblem(
            f"{label}: not written: no space left on {shown(folder)} "
            f"({'the disk quota is spent' if e.errno == errno.EDQUOT else 'the disk is full'}); "
            "free some space there or choose another place"
        )
    return UsageError(f"{label}: cannot be written: {e.strerror or e}")


# What a writer adds to a name for its temporary file beside the target (harness.atomic's
# ".{stem}.XXXXXXXX.tmp" and the report's ".{name}.tmp-XXXXXXXX" / ".{name}.old-XXXXXXXX").
_TEMP_EXTRA = 16

# File systems whose files are the kernel's, not data: a report written there fails after the
# grading (procfs, sysfs) or changes the machine (a cgroup, a debug knob). /proc and /sys are
# refused by name as well: /sys/fs/cgroup is a tmpfs on many machines.
_PSEUDO_FS = frozenset(
    "proc sysfs devtmpfs devpts cgroup cgroup2 debugfs tracefs securityfs configfs pstore bpf "
    "fusectl mqueue efivarfs binfmt_misc autofs hugetlbfs rpc_pipefs nsfs".split()
)
_PSEUDO_TREES = ("/proc", "/sys")

_KINDS = (
    (stat.S_ISCHR, "a character device"),
    (stat.S_ISBLK, "a block device"),
    (stat.S_ISFIFO, "a FIFO (named pipe)"),
    (stat.S_ISSOCK, "a socket"),
    (stat.S_ISLNK, "a symbolic link"),
)


@dataclass(frozen=True)
class RunInput:
    """A file or folder the run reads (a student's file, the suite, an include folder), which
    no output may replace or lie in. ``what`` names it in the message ("the vertex shader",
    "--bindings"). ``holds_outputs``: an output folder may be a direct entry of this folder
    (the submissions folder, where ``grade`` skips its own output folder)."""

    what: str
    path: str | os.PathLike
    holds_outputs: bool = False


def data_inputs(what: str, path: str | os.PathLike) -> list[RunInput]:
    """A data file and the TOML files beside it (a suite names its rubric there, ``[suite]
    rubric = "FILE"``, and the diagnosis catalogue lies there): inputs no output may replace."""
    p = Path(path)
    found = [RunInput(what, p)]
    try:
        found += [RunInput(f"a data file beside {what}", q) for q in sorted(p.parent.glob("*.toml")) if q != p]
    except OSError:  # a folder it may not list: the file alone
        pass
    return found


def _limit(folder: Path, name: str, default: int) -> int:
    try:
        return os.pathconf(folder, name)
    except (OSError, ValueError):
        return default


def _physical(path: str | os.PathLike) -> Path:
    """The absolute path the kernel would reach, symbolic links of the folders on the way
    followed and ``..`` taken after them (``SUBS/./x/../out`` is ``SUBS/out``, also where ``x``
    does not exist yet, never a folder ``SUBS/x`` made on the way); the last name itself is kept
    (a link there is the output's own business: refused for a file, followed for a folder)."""
    text = os.fsdecode(path)
    head, name = os.path.split(text)
    if name in ("", ".", ".."):  # "out/", ".", "a/..": the folder the whole path names
        return Path(os.path.realpath(text or "."))
    return Path(os.path.realpath(head or ".")) / name


def _mounts() -> list[tuple[str, str]]:
    """(mount point, file system type) of this process's mounts, longest mount point first."""
    found = []
    try:
        with open("/proc/self/mountinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                left, _, right = line.partition(" - ")
                fields, kind = left.split(), right.split()
                if len(fields) >= 5 and kind:
                    point = fields[4].replace("\\040", " ").replace("\\011", "\t").replace("\\134", "\\")
                    found.append((point.replace("\\012", "\n"), kind[0]))
    except OSError:  # no /proc: the names alone decide
        pass
    return sorted(found, key=lambda m: len(m[0]), reverse=True)


def _pseudo(path: Path) -> str | None:
    """The kernel file system ``path`` lies on (its deepest existing folder), if any."""
    text = str(path)
    for tree in _PSEUDO_TREES:
        if text == tree or text.startswith(tree + "/"):
            return tree
    for point, kind in _mounts():
        if text == point or text.startswith(point.rstrip("/") + "/"):
            return f"{point} ({kind})" if kind in _PSEUDO_FS else None
    return None


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def check_output_path(
    path: str | os.PathLike,
    option: str,
    folder: bool = False,
    inputs: Iterable[RunInput] = (),
    owned: Collection[str] | None = None,
) -> Path:
    """Refuse, before any work, an output the harness could not or must not write later, and
    return the path to write (resolved: ``..`` after the folders on the way, see
    :func:`_physical`; absolute where the path given had ``..`` in it, else as given).

    Refused: an empty name; a path or name longer than the system allows; a folder where a file
    is wanted (or a file where a folder is); a path under a file; a folder it may not write in;
    anything under /proc or /sys or on a kernel file system; an existing output that is not a
    regular file (a device such as /dev/null, a FIFO, a socket, a symbolic link) or a file it may
    not write; an existing output folder it may not write in where it writes in it (``owned``
    given); one of the run's ``inputs`` (the same file, also by another name or a hard link),
    or a path inside an input folder; an output folder that holds an input where the harness
    writes (``owned``: the names it writes in the folder; None: the whole folder is replaced).
    Folders on the way that do not exist yet are made by the writer. Raises UsageError naming
    the option, the path and what to do."""
    text = os.fsdecode(path)
    label = f"{option} {shown(text)}"
    what = "folder" if folder else "file"
    if not text:
        raise UsageError(f"{option}: give a {what} name")
    # as given, before any lookup of it; the current folder only for a relative path (it may be gone)
    _check_lengths(Path(text if os.path.isabs(text) else os.path.join(working_folder(), text)), label)
    try:
        p = _physical(text)
    except (OSError, ValueError) as e:  # a loop of links, a NUL byte
        raise UsageError(f"{label}: {getattr(e, 'strerror', None) or e}; choose another path") from None
    _check_lengths(p, label)
    existing = Path(p.anchor)
    for part in p.parts[1:]:  # the deepest folder that exists: where the first write happens
        nxt = existing / part
        try:
            os.lstat(nxt)
        except OSError:  # absent, a name too long to look up, a folder it may not search
            break
        existing = nxt
    if existing == p:
        st = os.lstat(p)
        if folder:
            if not p.is_dir():
                raise UsageError(f"{label}: exists and is not a folder; choose a new or empty folder")
        else:
            if stat.S_ISDIR(st.st_mode):
                raise UsageError(f"{label}: is a folder; give a file name (a file in it, or beside it)")
            for test, kind in _KINDS:
                if test(st.st_mode):
                    raise UsageError(
                        f"{label}: is {kind}, not a regular file; the harness replaces only files it may own: "
                        "give the name of a new or regular file (to skip this output, leave the option out)"
                    )
    kernel = _pseudo(Path(os.path.realpath(existing)))
    if kernel:
        raise UsageError(
            f"{label}: lies in {kernel}, the kernel's own files, not a place for outputs; give a {what} elsewhere"
        )
    # an input of the run where the harness would write is the reason to give, before any permission
    _check_inputs(p, label, folder, list(inputs), owned)
    if existing == p:
        if not folder and not os.access(p, os.W_OK):
            raise UsageError(
                f"{label}: exists and may not be written ({os.strerror(errno.EACCES).lower()}); "
                "choose another file or remove this one"
            )
        base = p.parent
    elif not existing.is_dir():
        raise UsageError(f"{label}: {existing.name} is a file, not a folder, so nothing can be written under it")
    else:
        base = existing
    if folder and owned is not None and existing == p:
        base = p  # an existing folder the harness writes in (grade's --out, a store in it): the folder itself
    if not os.access(base, os.W_OK | os.X_OK):
        raise UsageError(
            f"{label}: cannot write in {shown(base)} ({os.strerror(errno.EACCES).lower()}); "
            "choose a folder you may write in"
        )
    return p if ".." in Path(text).parts else Path(text)


def _check_lengths(absolute: Path, label: str) -> None:
    existing = Path(absolute.anchor)
    for part in absolute.parts[1:]:
        nxt = existing / part
        try:
            if not nxt.is_dir():
                break
        except OSError:
            break
        existing = nxt
    name_max = _limit(existing, "PC_NAME_MAX", 255)
    path_max = _limit(existing, "PC_PATH_MAX", 4096)
    size = len(os.fsencode(absolute))
    if size + _TEMP_EXTRA >= path_max:
        raise UsageError(
            f"{label}: the path is {size} bytes long, longer than the system allows ({path_max}); choose a shorter one"
        )
    parts = absolute.parts[1:]
    for k, part in enumerate(parts):
        room = name_max - (_TEMP_EXTRA if k == len(parts) - 1 else 0)
        if len(os.fsencode(part)) > room:
            raise UsageError(
                f"{label}: the name {part[:40]!r}{'...' if len(part) > 40 else ''} is "
                f"{len(os.fsencode(part))} bytes, longer than the file system allows (at most {room} here); "
                "choose a shorter name"
            )


def _check_inputs(
    target: Path, label: str, folder: bool, inputs: list[RunInput], owned: Collection[str] | None
) -> None:
    """No output replaces an input, lies in an input folder, or is a folder the harness writes
    where an input lies (see :func:`check_output_path`)."""
    real = Path(os.path.realpath(target)) if folder else target  # an output folder may be a link: its target
    try:
        out_st = os.stat(target)
    except OSError:
        out_st = None
    for item in inputs:
        try:
            in_st = os.stat(item.path)
            src = Path(os.path.realpath(item.path))
        except (OSError, ValueError):  # missing or unreadable: the input's own check says so
            continue
        name = f"{item.what} ({shown(item.path)})"
        if out_st is not None and os.path.samestat(out_st, in_st):
            raise UsageError(
                f"{label}: is {name}, an input of this run; the harness never writes over its inputs: "
                f"give another {'folder' if folder else 'file'} for {label.split()[0]}"
            )
        if stat.S_ISDIR(in_st.st_mode) and _inside(real, src):
            if not (item.holds_outputs and real.parent == src):
                where = (
                    "inside an entry of" if item.holds_outputs and real != src else "inside" if real != src else "is"
                )
                raise UsageError(
                    f"{label}: {where} {name}, which this run reads; give an output "
                    f"{'folder' if folder else 'file'} outside it"
                )
        if folder and _inside(src, real) and src != real:
            first = src.relative_to(real).parts[0]
            if owned is None or first in owned:
                place = (
                    " (the harness replaces the folder whole)"
                    if owned is None
                    else f" in {first}, where the harness writes"
                )
                raise UsageError(
                    f"{label}: holds {name}{place}; it is an input of this run that the outputs would replace: "
                    "move the input or give another output folder"
                )
