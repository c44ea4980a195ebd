"""Reading a file the harness did not write just now (an option file, a cache file, a student's
file) without waiting or filling memory: only a regular file is read, and never more than a cap.

Opening a FIFO for reading waits for a writer forever, and ``/dev/zero`` or ``/dev/urandom``
never end; a file of the user's cache replaced by either would hang every later check. So a file
is opened with ``O_NONBLOCK`` (opening cannot wait), checked with ``fstat`` on the open
descriptor (no race with a rename in between) and refused unless it is a regular file; then at
most ``cap + 1`` bytes are read. Cache files are opened with ``O_NOFOLLOW`` too: the harness
writes them as plain files, and a link there is not its own. The same rule serves the student's
files (:mod:`harness.submission.unpack` and discovery use :func:`open_regular`).

Every refusal is an :class:`OSError` (:class:`NotRegularFile`, :class:`FileTooLarge`,
``IsADirectoryError`` for a folder), so a cache reader that skips an unreadable file skips these
too, and an option reader words each one for the user.
"""

from __future__ import annotations

import errno
import os
import stat
from typing import BinaryIO

_CHUNK = 1 << 20


class NotRegularFile(OSError):
    """A FIFO, socket or device where a file was wanted; ``kind`` says which ("a FIFO")."""

    def __init__(self, path: str | os.PathLike, kind: str):
        super().__init__(errno.EINVAL, f"not a regular file ({kind})", os.fsdecode(path))
        self.kind = kind


class FileTooLarge(OSError):
    """A file over the reader's cap; ``size`` is what fstat said (or the bytes seen), ``cap`` the cap."""

    def __init__(self, path: str | os.PathLike, size: int, cap: int):
        super().__init__(errno.EFBIG, f"larger than {cap} bytes", os.fsdecode(path))
        self.size, self.cap = size, cap


def file_kind(mode: int) -> str:
    """What a file is, for messages: "a regular file", "a folder", "a FIFO", ..."""
    if stat.S_ISREG(mode):
        return "a regular file"
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISLNK(mode):
        return "a symbolic link"
    if stat.S_ISFIFO(mode):
        return "a FIFO"
    if stat.S_ISSOCK(mode):
        return "a socket"
    if stat.S_ISCHR(mode):
        return "a character device"
    if stat.S_ISBLK(mode):
        return "a block device"
    return "a special file"


def open_regular(path: str | os.PathLike, follow: bool = False) -> BinaryIO:
    """A regular file opened for reading (binary). ``follow`` False: never through a symbolic
    link (ELOOP). A folder is IsADirectoryError, anything else not regular NotRegularFile."""
    flags = os.O_RDONLY | getattr(os, "O_NONBLOCK", 0) | getattr(os, "O_CLOEXEC", 0) | getattr(os, "O_BINARY", 0)
    if not follow:
        flags |= getattr(os, "O_NOFOLLOW", 0)
    try:
        fd = os.open(path, flags)
    except OSError as e:
        if e.errno not in (errno.ENXIO, errno.ENODEV, errno.EOPNOTSUPP):
            raise
        try:  # a socket (ENXIO) or a device without a driver: said as what it is
            mode = (os.stat if follow else os.lstat)(path).st_mode
        except OSError:
            raise e from None
        raise NotRegularFile(path, file_kind(mode)) from None
    try:
        mode = os.fstat(fd).st_mode
        if stat.S_ISDIR(mode):
            raise IsADirectoryError(errno.EISDIR, os.strerror(errno.EISDIR), os.fsdecode(path))
        if not stat.S_ISREG(mode):
            raise NotRegularFile(path, file_kind(mode))
        return os.fdopen(fd, "rb")
    except BaseException:
        os.close(fd)
        raise


def read_regular(path: str | os.PathLike, cap: int, follow: bool = False) -> bytes:
    """The bytes of a regular file of at most ``cap`` bytes; FileTooLarge past it (seen by fstat,
    or by reading: a file that grows, or one whose size the kernel does not tell, as in /proc)."""
    with open_regular(path, follow) as f:
        size = os.fstat(f.fileno()).st_size
        if size > cap:
            raise FileTooLarge(path, size, cap)
        data = f.read(size + 1)  # one read where the size is right: no growing buffer
        if len(data) > size:
            parts = [data]
            total = len(data)
            while total <= cap and (chunk := f.read(min(_CHUNK, cap + 1 - total))):
                parts.append(chunk)
                total += len(chunk)
            data = b"".join(parts)
        if len(data) > cap:
            raise FileTooLarge(path, len(data), cap)
        return data


def read_cached(path: str | os.PathLike, cap: int) -> bytes | None:
    """A cache file's bytes, or None where there is none to use: absent, unreadable, not a
    regular file (a FIFO, a device, a link), or over ``cap``. Such a file costs only time: what
    it held is made again."""
    try:
        return read_regular(path, cap, follow=False)
    except OSError:
        return None


def regular_size(path: str | os.PathLike, follow: bool = False) -> int | None:
    """The size of a regular file, None for anything else (for a reader that opens the file
    itself, such as OpenImageIO: checked just before, it cannot be handed a FIFO by mistake)."""
    try:
        st = os.stat(path) if follow else os.lstat(path)
    except (OSError, ValueError):
        return None
    return st.st_size if stat.S_ISREG(st.st_mode) else None


def size_text(n: int) -> str:
    """Bytes as a person reads them: 64 KiB, 3.2 MiB."""
    for unit, scale in (("GiB", 2**30), ("MiB", 2**20), ("KiB", 2**10)):
        if n >= scale:
            value = n / scale
            return f"{value:.0f} {unit}" if value >= 10 or value == int(value) else f"{value:.1f} {unit}"
    return f"{n} bytes"


def describe_read_error(e: OSError, what: str) -> str:
    """Why a user's file cannot be read, and what to do, for a message that names the file first
    ("PATH: " + this); ``what`` names the file's kind ("bindings file", "scene suite file")."""
    if isinstance(e, NotRegularFile):
        return (
            f"is {e.kind}, not a {what}; give a regular file (a FIFO or a device is never read: "
            "reading it could wait forever or never end)"
        )
    if isinstance(e, FileTooLarge):
        return (
            f"the {what} is {size_text(e.size)}, more than the {size_text(e.cap)} a {what} may be; "
            f"give the {what} itself (the course's is a few KiB)"
        )
    if isinstance(e, IsADirectoryError):
        return f"is a folder, not a {what}"
    if isinstance(e, FileNotFoundError):
        return f"{what} not found"
    if e.errno == errno.ELOOP:
        return f"cannot read the {what}: a loop of symbolic links"
    return f"cannot read the {what}: {(e.strerror or str(e)).lower()}"


# ---------------------------------------------------------------------- TOML option files
# tomllib checks a dotted key (a.b.c = 1) against every prefix of it: time grows with the square
# of its parts (measured: 5,000 parts 0.41 s, 10,000 1.4 s, 20,000 4.0 s, one line of 40 KB).
# At most MAX_DOTS dots a line bound a whole file's cost by MAX_DOTS times the dots it holds:
# for a 1 MiB file under a second. The course's files have lines of at most 350 characters.
MAX_DOTS = 256


def toml_document(data: bytes, path: str | os.PathLike, what: str, error: type[Exception]) -> dict:
    """``data`` (a file's bytes) parsed as TOML, or ``error`` naming the file (and the line) and
    what to fix: not UTF-8, a line too deep in dotted keys, nesting too deep for the parser,
    invalid syntax."""
    import tomllib

    shown = os.fsdecode(path)
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise error(f"{shown}: the {what} is not UTF-8 text ({e.reason} at byte {e.start}); save it as UTF-8") from None
    if text.count(".") > MAX_DOTS:
        for n, line in enumerate(text.splitlines(), 1):
            if line.count(".") > MAX_DOTS:
                raise error(
                    f"{shown} line {n}: {line.count('.')} dots on one line, more than {MAX_DOTS}; a key of "
                    f"that many dotted parts is not one of the {what}'s: write it as a [table] header and short "
                    "keys (and split a long array over lines)"
                )
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise error(f"{shown}: not valid TOML: {e}; fix the syntax there") from None
    except RecursionError:
        raise error(
            f"{shown}: arrays or inline tables nested too deeply for the TOML reader; a {what} needs "
            "at most a few levels: write nested tables as [a.b] headers"
        ) from None


__all__ = [
    "FileTooLarge",
    "NotRegularFile",
    "describe_read_error",
    "file_kind",
    "open_regular",
    "read_cached",
    "read_regular",
    "regular_size",
    "size_text",
    "toml_document",
]
