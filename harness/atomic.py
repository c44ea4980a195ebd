"""Files that appear whole or not at all: a reader never sees half a report or cache file."""

from __future__ import annotations

import os
import shutil
import stat
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

MARKER = ".shader-harness-report"  # marks a folder the harness wrote and may replace


class NotReplaced(FileExistsError):
    """The target exists and is not a regular file (a device node, a FIFO, a socket, a link, a
    folder): an atomic rename would put a regular file in its place (as root, ``/dev/null``
    machine-wide), so the harness leaves it as it is."""


def _replaceable(path: Path) -> None:
    """NotReplaced unless ``path`` is absent or a regular file. Checked just before the rename:
    the commands refuse such outputs before grading (harness.errors.check_output_path); this is
    the last guard for every writer (caches included), narrow but not atomic with the rename."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if not stat.S_ISREG(mode):
        kind = "a folder" if stat.S_ISDIR(mode) else "a symbolic link" if stat.S_ISLNK(mode) else "not a regular file"
        raise NotReplaced(f"{path} is {kind}; not replacing it with a file")


def _clear_own(path: Path) -> None:
    """In a folder of the harness's own (a cache): what stands at ``path`` that is neither a
    regular file nor a folder (a FIFO, a socket, a link someone put there) is removed, so that the
    harness's file takes its place; there it is no one's device, only a name in the cache."""
    try:
        mode = os.lstat(path).st_mode
    except FileNotFoundError:
        return
    if not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)):
        path.unlink(missing_ok=True)


@contextmanager
def atomic_path(path: str | os.PathLike, suffix: str = ".tmp", own: bool = False) -> Iterator[Path]:
    """A temporary name beside ``path``; moved onto ``path`` when the block succeeds. ``own``:
    ``path`` is in the harness's own cache, where a special file in the way is replaced."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.stem}.", suffix=suffix, dir=path.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.chmod(tmp, 0o644)  # mkstemp makes it 0600; reports and caches are shared
        if own:
            _clear_own(path)
        _replaceable(path)
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write(path: str | os.PathLike, data: bytes, own: bool = False) -> None:
    with atomic_path(path, own=own) as tmp:
        tmp.write_bytes(data)


def replace_dir(tmp: Path, out_dir: Path) -> None:
    """Move the finished ``tmp`` directory to ``out_dir``, replacing an earlier report there
    (folders on the way to it made first)."""
    out_dir.absolute().parent.mkdir(parents=True, exist_ok=True)
    if out_dir.exists() or out_dir.is_symlink():
        if out_dir.is_symlink() or not out_dir.is_dir():
            raise FileExistsError(f"{out_dir} exists and is not a report directory; not replacing it")
        if any(out_dir.iterdir()) and not (out_dir / MARKER).exists():
            raise FileExistsError(
                f"{out_dir} is not empty and was not written by shader-harness; "
                "choose another report directory (it would be replaced)"
            )
        old = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.old-", dir=out_dir.parent))
        old.rmdir()
        os.rename(out_dir, old)
        try:
            os.rename(tmp, out_dir)
        except BaseException:
            os.rename(old, out_dir)
            raise
        shutil.rmtree(old, ignore_errors=True)
    else:
        os.rename(tmp, out_dir)
