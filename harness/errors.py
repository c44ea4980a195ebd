"""Errors that are the user's to fix, shared by every stage (the CLI turns them into exit 2)."""

from __future__ import annotations

import errno
import os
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


class EnvironmentProblem(RuntimeError):
    """The machine the harness runs on lacks what grading needs (a GL device, a system library):
    the harness's environment, never the student's fault (status "error", exit 3). The message is
    one line that says what to install or change."""


# What a writer adds to a name for its temporary file beside the target (harness.atomic's
# ".{stem}.XXXXXXXX.tmp" and the report's ".{name}.tmp-XXXXXXXX" / ".{name}.old-XXXXXXXX").
_TEMP_EXTRA = 16


def _limit(folder: Path, name: str, default: int) -> int:
    try:
        return os.pathconf(folder, name)
    except (OSError, ValueError):
        return default


def check_output_path(path: str | os.PathLike, option: str, folder: bool = False) -> Path:
    """Refuse, before any work, an output the harness could not write later: a folder where a
    file is wanted (or a file where a folder is), a path under a file, in a folder it may not
    write, or longer than the system allows. Folders on the way that do not exist yet are made
    by the writer. Raises UsageError naming the option and the path; returns the path."""
    p = Path(path)
    text = os.fsdecode(path)
    shown = f"{option} {text if len(text) <= 160 else text[:100] + '...' + text[-50:]}"
    what = "folder" if folder else "file"
    if not str(path):
        raise UsageError(f"{option}: give a {what} name")
    absolute = Path(os.path.abspath(p))
    parts = absolute.parts[1:]
    existing = Path(absolute.anchor)
    for k in range(len(parts)):  # the deepest folder that exists: where the first write happens
        nxt = existing / parts[k]
        try:
            if not (nxt.exists() or nxt.is_symlink()):
                break
        except OSError:  # a name too long to look up, or a folder it may not search
            break
        existing = nxt
    base = existing if existing.is_dir() else existing.parent
    name_max = _limit(base, "PC_NAME_MAX", 255)
    path_max = _limit(base, "PC_PATH_MAX", 4096)
    if len(os.fsencode(absolute)) + _TEMP_EXTRA >= path_max:
        raise UsageError(
            f"{shown}: the path is {len(os.fsencode(absolute))} bytes long, longer than the system allows "
            f"({path_max}); choose a shorter one"
        )
    for k, part in enumerate(parts):
        room = name_max - (_TEMP_EXTRA if k == len(parts) - 1 else 0)
        if len(os.fsencode(part)) > room:
            raise UsageError(
                f"{shown}: the name {part[:40]!r}{'...' if len(part) > 40 else ''} is "
                f"{len(os.fsencode(part))} bytes, longer than the file system allows (at most {room} here); "
                "choose a shorter name"
            )
    if existing == absolute:
        if folder and not p.is_dir():
            raise UsageError(f"{shown}: exists and is not a folder; choose a new or empty folder")
        if not folder and p.is_dir():
            raise UsageError(f"{shown}: is a folder; give a file name (a file in it, or beside it)")
        base = absolute.parent
    elif not existing.is_dir():
        raise UsageError(f"{shown}: {existing.name} is a file, not a folder, so nothing can be written under it")
    else:
        base = existing
    if not os.access(base, os.W_OK | os.X_OK):
        raise UsageError(
            f"{shown}: cannot write in {base} ({os.strerror(errno.EACCES).lower()}); choose a folder you may write in"
        )
    return p
