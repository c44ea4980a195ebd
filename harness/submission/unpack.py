"""Unpack a submission safely: a ZIP archive, a folder or a few loose files, copied into a
work folder that nothing can escape.

Submissions are untrusted. An archive entry may name ``../../x``, ``/etc/x`` or ``C:\\x``,
may be a symbolic link (zip entries with the symlink mode bits), may declare small sizes and
inflate to gigabytes, or may be encrypted or corrupt. A submitted folder may hold symbolic
links pointing anywhere. Every such case ends in :class:`UnpackError`, whose message says
what was found and what the student should hand in instead; nothing is ever written outside
the destination folder.
"""

from __future__ import annotations

import bisect
import errno
import os
import re
import stat
import zipfile
import zlib
from dataclasses import dataclass
from pathlib import Path, PurePosixPath

from harness import safefile
from harness.safefile import file_kind

ARCHIVE_SUFFIXES = (".zip", ".tar", ".tgz", ".gz", ".bz2", ".xz", ".7z", ".rar", ".jar")
_CHUNK = 64 * 1024
_NAME_MAX = 255  # bytes in one file name (Linux, macOS, Windows alike)
_PATH_MAX = 1024  # bytes in an archive entry's whole path (the work folder's path comes on top)


class UnpackError(Exception):
    """The submission cannot be unpacked safely; the message is meant for the student."""

    def __init__(self, message: str, reason: str = "unsafe"):
        super().__init__(message)
        self.reason = reason  # unsafe-path, symlink, too-large, too-many-files, encrypted, corrupt, ...


@dataclass(frozen=True)
class Limits:
    max_total: int = 64 * 2**20  # bytes unpacked in all
    max_files: int = 2000
    max_file: int = 16 * 2**20  # bytes per file
    max_ratio: int = 200  # compressed-to-uncompressed ratio above which an entry is a bomb


DEFAULT_LIMITS = Limits()


def special_file_note(name: str, mode: int) -> str | None:
    """The note for something that is neither a regular file, a folder nor a symbolic link (a
    FIFO, a socket, a device), which is skipped and never opened: opening a FIFO waits for a writer
    forever. None for the others."""
    if stat.S_ISREG(mode) or stat.S_ISDIR(mode) or stat.S_ISLNK(mode):
        return None
    return f"{name} is not a regular file ({file_kind(mode)}); skipped"


def open_regular(path: str | Path):
    """A regular file opened for reading (binary), never through a symbolic link. The caller has
    checked with lstat that it is one; this is the fallback for a file swapped for a FIFO or a
    device since, by the rule every file the harness reads follows (:mod:`harness.safefile`):
    O_NONBLOCK so that opening cannot wait, then fstat. OSError otherwise."""
    return safefile.open_regular(path, follow=False)


def _mib(n: int) -> str:
    return f"{n / 2**20:.0f} MiB" if n >= 2**20 else f"{n / 1024:.0f} KiB"


def safe_relpath(name: str) -> PurePosixPath:
    """An archive member name as a relative path inside the destination, or UnpackError."""
    if "\x00" in name:
        raise UnpackError(f"archive entry {name!r} has a NUL byte in its name", "unsafe-path")
    norm = name.replace("\\", "/")
    if norm.startswith("/") or re.match(r"^[A-Za-z]:", norm) or norm.startswith("//"):
        raise UnpackError(
            f"archive entry {name!r} is an absolute path; an archive must hold "
            "relative paths only (zip the folder, not its full path)",
            "unsafe-path",
        )
    parts = [p for p in norm.split("/") if p not in ("", ".")]
    if any(p == ".." for p in parts):
        raise UnpackError(
            f"archive entry {name!r} points outside the archive ('..'); repack the submission without such paths",
            "unsafe-path",
        )
    if any(":" in p for p in parts):  # NTFS streams, drive letters inside paths
        raise UnpackError(f"archive entry {name!r} has ':' in its name", "unsafe-path")
    longest = max((len(p.encode("utf-8", "surrogatepass")) for p in parts), default=0)
    if longest > _NAME_MAX:
        raise UnpackError(
            f"archive entry {_short(name)!r} has a name of {longest} bytes, longer than a file name may be "
            f"({_NAME_MAX}); repack the submission with shorter names",
            "unsafe-path",
        )
    if len(norm.encode("utf-8", "surrogatepass")) > _PATH_MAX:
        raise UnpackError(
            f"archive entry {_short(name)!r} has a path longer than {_PATH_MAX} bytes; repack the submission "
            "with shorter paths",
            "unsafe-path",
        )
    return PurePosixPath(*parts) if parts else PurePosixPath(".")


def _short(name: str, n: int = 60) -> str:
    return name if len(name) <= n else name[:n] + "..."


def _inside(dest: Path, rel: PurePosixPath) -> Path:
    target = dest.joinpath(*rel.parts)
    real_dest = os.path.realpath(dest)
    real = os.path.realpath(target)
    if real != real_dest and not real.startswith(real_dest + os.sep):
        raise UnpackError(f"entry {str(rel)!r} would be written outside the work folder", "unsafe-path")
    return target


def _is_nested_archive(name: str) -> bool:
    low = name.lower()
    return low.endswith(ARCHIVE_SUFFIXES)


def _open_new(target: Path):
    target.parent.mkdir(parents=True, exist_ok=True)
    flags = os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0) | getattr(os, "O_BINARY", 0)
    return os.fdopen(os.open(target, flags, 0o644), "wb")


def extract_zip(archive: str | Path | bytes, dest: str | Path, limits: Limits = DEFAULT_LIMITS) -> list[str]:
    """Extract a ZIP archive (path or bytes) into ``dest``; returns notes (what was skipped)."""
    import io

    if isinstance(archive, (bytes, bytearray)):
        return _extract_zip(io.BytesIO(archive), Path(dest), limits)
    name = Path(archive).name
    try:
        st = os.lstat(archive)
    except OSError as e:
        raise UnpackError(f"{name} cannot be read ({e.strerror})", "missing") from None
    if stat.S_ISLNK(st.st_mode):
        raise UnpackError(f"{name} is a symbolic link; hand in the real file", "symlink")
    if (note := special_file_note(name, st.st_mode)) is not None:
        Path(dest).mkdir(parents=True, exist_ok=True)
        return [note]  # never opened: a FIFO would wait for a writer forever
    try:
        f = open_regular(archive)
    except OSError as e:
        raise unreadable(name, e) from None
    with f:
        return _extract_zip(f, Path(dest), limits)


def _extract_zip(src, dest: Path, limits: Limits) -> list[str]:
    dest.mkdir(parents=True, exist_ok=True)
    notes: list[str] = []
    try:
        zf = zipfile.ZipFile(src)
    except zipfile.BadZipFile as e:
        raise UnpackError(
            f"not a readable ZIP archive ({e}); hand in a ZIP file made with a standard tool", "corrupt"
        ) from None
    except (OSError, EOFError, ValueError) as e:
        raise UnpackError(f"the ZIP archive cannot be read ({e})", "corrupt") from None
    with zf:
        infos = zf.infolist()
        # declared sizes first: refuse a bomb before writing anything
        files = [i for i in infos if not i.is_dir()]
        if len(infos) > limits.max_files:
            raise UnpackError(
                f"the archive holds {len(infos)} entries, more than the limit of "
                f"{limits.max_files}; hand in only the sources and shaders",
                "too-many-files",
            )
        declared = sum(i.file_size for i in files)
        if declared > limits.max_total:
            raise UnpackError(
                f"the archive would unpack to {_mib(declared)}, more than the limit of "
                f"{_mib(limits.max_total)} (a zip bomb, or build outputs included); "
                "hand in only the sources and shaders",
                "too-large",
            )
        rels: list[tuple[zipfile.ZipInfo, PurePosixPath]] = []
        for info in infos:
            rel = safe_relpath(info.filename)
            mode = info.external_attr >> 16
            if stat.S_ISLNK(mode):
                raise UnpackError(
                    f"archive entry {info.filename!r} is a symbolic link; links are "
                    "not accepted, put the real file in the archive",
                    "symlink",
                )
            if info.flag_bits & 0x1:
                raise UnpackError(
                    f"archive entry {info.filename!r} is encrypted; hand in an archive without a password", "encrypted"
                )
            if mode and not (stat.S_ISREG(mode) or stat.S_ISDIR(mode)) and stat.S_IFMT(mode):
                raise UnpackError(f"archive entry {info.filename!r} is not a plain file or folder", "unsafe-path")
            if not info.is_dir():
                if info.file_size > limits.max_file:
                    raise UnpackError(
                        f"archive entry {info.filename!r} is {_mib(info.file_size)}, "
                        f"more than the limit of {_mib(limits.max_file)} per file",
                        "too-large",
                    )
                if (
                    info.compress_size
                    and info.file_size > 1 << 20
                    and info.file_size / info.compress_size > limits.max_ratio
                ):
                    raise UnpackError(
                        f"archive entry {info.filename!r} compresses "
                        f"{info.file_size / info.compress_size:.0f}:1 (a zip bomb?)",
                        "too-large",
                    )
            rels.append((info, rel))
        last, copies = _one_thing_per_name(rels)

        total = 0
        for n, (info, rel) in enumerate(rels):
            if str(rel) == ".":
                continue
            target = _inside(dest, rel)
            if info.is_dir():
                _mkdir_entry(target, info)
                continue
            if _is_nested_archive(rel.name):
                notes.append(
                    f"nested archive {rel} was not unpacked (archives inside the "
                    "submission are not opened; hand in one ZIP)"
                )
                continue
            key = str(rel).lower()
            if last[key] != n:
                continue  # an older copy of a name the archive holds again later
            if copies[key] > 1:
                notes.append(
                    f"archive entry {rel} is in the archive {copies[key]} times; the last copy is used (as unzip does)"
                )
            written = 0
            try:
                with zf.open(info) as fin, _open_new(target) as fout:
                    while True:
                        chunk = fin.read(_CHUNK)
                        if not chunk:
                            break
                        written += len(chunk)
                        total += len(chunk)
                        # sizes in the headers can lie: count what really comes out
                        if written > limits.max_file or written > info.file_size:
                            raise UnpackError(
                                f"archive entry {info.filename!r} unpacks to more than it "
                                "declares or than the per-file limit (a zip bomb?)",
                                "too-large",
                            )
                        if total > limits.max_total:
                            raise UnpackError(
                                f"the archive unpacks to more than {_mib(limits.max_total)} (a zip bomb?)", "too-large"
                            )
                        fout.write(chunk)
            except FileExistsError:
                notes.append(f"duplicate archive entry {rel} skipped")
            except (NotADirectoryError, IsADirectoryError) as e:  # checked above; the fallback
                raise UnpackError(
                    f"archive entry {info.filename!r} cannot be written ({e.strerror}); make the ZIP again", "corrupt"
                ) from None
            except OSError as e:
                if e.errno not in (errno.ENAMETOOLONG, errno.EILSEQ, errno.EINVAL):
                    raise
                raise UnpackError(
                    f"archive entry {_short(info.filename)!r} cannot be written ({e.strerror}); make the ZIP again",
                    "unsafe-path",
                ) from None
            except RuntimeError as e:  # zipfile: "File ... is encrypted, password required"
                raise UnpackError(f"archive entry {info.filename!r} cannot be read: {e}", "encrypted") from None
            except NotImplementedError as e:
                raise UnpackError(
                    f"archive entry {info.filename!r} uses an unsupported compression "
                    f"({e}); make the ZIP with standard (deflate) compression",
                    "corrupt",
                ) from None
            except (zipfile.BadZipFile, zlib.error, EOFError, ValueError) as e:
                raise UnpackError(
                    f"archive entry {info.filename!r} is corrupt ({e}); make the ZIP again", "corrupt"
                ) from None
    return notes


def _one_thing_per_name(rels: list[tuple[zipfile.ZipInfo, PurePosixPath]]) -> tuple[dict[str, int], dict[str, int]]:
    """For each file name (lower case), the index in ``rels`` of its last entry and how many
    entries give it; UnpackError when a name is both a file and a folder (``x``, then ``x/y/``).

    Of a name given more than once the last copy is kept, as unzip and Python's zipfile do (an
    archive added to keeps the older copy first; the student saw the last one when unpacking).
    Names compare ignoring case, as on the file systems of Windows and macOS, where a submission
    with ``Task3.frag`` and ``task3.frag`` unpacks to one file.
    """
    last: dict[str, int] = {}
    copies: dict[str, int] = {}
    folders: set[str] = set()
    for n, (info, rel) in enumerate(rels):
        if str(rel) == ".":
            continue
        key = str(rel).lower()
        if info.is_dir():
            folders.add(key)
        else:
            last[key] = n
            copies[key] = copies.get(key, 0) + 1
    # a file x is a folder too where it is named as one or where a name starts with x/ (every
    # such name sorts from x/ up to the first name starting x0, '0' being the character after '/')
    names = sorted(folders | last.keys())
    for key, n in last.items():
        i = bisect.bisect_left(names, key + "/")
        if key in folders or (i < len(names) and names[i].startswith(key + "/")):
            raise UnpackError(
                f"archive entry {_short(rels[n][0].filename)!r} is both a file and a folder in the archive "
                "(a corrupt or hand-made ZIP); make the ZIP again with a standard tool",
                "corrupt",
            )
    return last, copies


def _mkdir_entry(target: Path, info: zipfile.ZipInfo) -> None:
    try:
        target.mkdir(parents=True, exist_ok=True)
    except OSError as e:  # a file in the way: refused above already, this is the fallback
        raise UnpackError(
            f"archive entry {_short(info.filename)!r} cannot be made a folder ({e.strerror}); make the ZIP again",
            "corrupt",
        ) from None


def copy_tree(src: str | Path, dest: str | Path, limits: Limits = DEFAULT_LIMITS) -> list[str]:
    """Copy a submitted folder into ``dest`` without following any symbolic link."""
    src, dest = Path(src), Path(dest)
    if src.is_symlink():
        raise UnpackError(f"{src.name} is a symbolic link; hand in the real folder", "symlink")
    dest.mkdir(parents=True, exist_ok=True)
    notes: list[str] = []
    count = total = 0
    stack = [PurePosixPath(".")]
    while stack:
        rel_dir = stack.pop()
        try:
            with os.scandir(src.joinpath(*rel_dir.parts)) as it:
                entries = sorted(it, key=lambda e: e.name)
        except OSError as e:  # a folder the student's permissions keep closed: theirs to fix
            raise unreadable(PurePosixPath(src.name) / rel_dir, e) from None
        for e in entries:
            rel = rel_dir / e.name if str(rel_dir) != "." else PurePosixPath(e.name)
            count += 1
            if count > limits.max_files:
                raise UnpackError(
                    f"the folder holds more than {limits.max_files} files; hand in only the sources and shaders",
                    "too-many-files",
                )
            if e.is_symlink():
                raise UnpackError(
                    f"{rel} is a symbolic link (to {os.readlink(e.path)!r}); links are "
                    "not accepted, hand in the real file",
                    "symlink",
                )
            st = e.stat(follow_symlinks=False)
            if stat.S_ISDIR(st.st_mode):
                _inside(dest, rel).mkdir(parents=True, exist_ok=True)
                stack.append(rel)
                continue
            if (note := special_file_note(str(rel), st.st_mode)) is not None:
                notes.append(note)  # never opened: a FIFO would wait for a writer forever
                continue
            if _is_nested_archive(e.name):
                notes.append(f"nested archive {rel} was not unpacked (hand in the shaders as files)")
                continue
            if st.st_size > limits.max_file:
                raise UnpackError(
                    f"{rel} is {_mib(st.st_size)}, more than the limit of {_mib(limits.max_file)} per file", "too-large"
                )
            total += st.st_size
            if total > limits.max_total:
                raise UnpackError(
                    f"the folder holds more than {_mib(limits.max_total)}; hand in only the sources and shaders",
                    "too-large",
                )
            _copy_file(Path(e.path), _inside(dest, rel), limits, PurePosixPath(src.name) / rel)
    return notes


def unreadable(name: PurePosixPath | str, e: OSError) -> UnpackError:
    """A file or folder of the hand-in that cannot be read (its permissions, gone since it was
    listed): the student's to fix, as ``grade`` says it (batch.submissions)."""
    why = e.strerror or str(e)
    return UnpackError(
        f"{name} cannot be read: {why}; hand in files and folders that can be read (check their permissions)",
        "unreadable",
    )


def _copy_file(src: Path, target: Path, limits: Limits, shown: PurePosixPath | str | None = None) -> None:
    try:
        fin = open_regular(src)
    except OSError as e:
        raise unreadable(shown or src.name, e) from None
    written = 0
    with fin, _open_new(target) as fout:
        while chunk := fin.read(_CHUNK):
            written += len(chunk)
            if written > limits.max_file:  # the file grew while being copied
                raise UnpackError(f"{src.name} is more than {_mib(limits.max_file)}", "too-large")
            fout.write(chunk)


def copy_files(files: list[str | Path], dest: str | Path, limits: Limits = DEFAULT_LIMITS) -> list[str]:
    """Copy loose files (e.g. a ``student.vert``/``student.frag`` pair) into ``dest``."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    notes: list[str] = []
    total = 0
    for f in sorted(Path(x) for x in files):
        try:
            st = os.lstat(f)
        except OSError as e:
            raise UnpackError(f"{f.name} cannot be read ({e.strerror})", "missing") from None
        if stat.S_ISLNK(st.st_mode):
            raise UnpackError(f"{f.name} is a symbolic link; hand in the real file", "symlink")
        if stat.S_ISDIR(st.st_mode):
            raise UnpackError(f"{f.name} is a folder, not a file", "unsafe-path")
        if (note := special_file_note(f.name, st.st_mode)) is not None:
            notes.append(note)  # never opened: a FIFO would wait for a writer forever
            continue
        size = st.st_size
        if size > limits.max_file:
            raise UnpackError(f"{f.name} is {_mib(size)}, more than the limit of {_mib(limits.max_file)}", "too-large")
        total += size
        if total > limits.max_total:
            raise UnpackError(f"the files hold more than {_mib(limits.max_total)}", "too-large")
        _copy_file(f, _inside(dest, safe_relpath(f.name)), limits)
    return notes


def write_files(files: dict[str, bytes], dest: str | Path, limits: Limits = DEFAULT_LIMITS) -> list[str]:
    """Write files given as ``{name: bytes}`` (a submission sent over the network) into ``dest``."""
    dest = Path(dest)
    dest.mkdir(parents=True, exist_ok=True)
    if len(files) > limits.max_files:
        raise UnpackError(f"more than {limits.max_files} files", "too-many-files")
    total = 0
    for name, data in sorted(files.items()):
        if len(data) > limits.max_file:
            raise UnpackError(
                f"{name} is {_mib(len(data))}, more than the limit of {_mib(limits.max_file)}", "too-large"
            )
        total += len(data)
        if total > limits.max_total:
            raise UnpackError(f"the files hold more than {_mib(limits.max_total)}", "too-large")
        with _open_new(_inside(dest, safe_relpath(name))) as f:
            f.write(data)
    return []


def unpack(path: str | Path, dest: str | Path, limits: Limits = DEFAULT_LIMITS) -> list[str]:
    """A submission given as a path: ZIP archive, folder or single file."""
    p = Path(path)
    try:
        st = os.lstat(p)
    except OSError:
        raise UnpackError(f"{p} does not exist", "missing") from None
    if stat.S_ISLNK(st.st_mode):
        raise UnpackError(f"{p.name} is a symbolic link; hand in the real file or folder", "symlink")
    if stat.S_ISDIR(st.st_mode):
        return copy_tree(p, dest, limits)
    if (note := special_file_note(p.name, st.st_mode)) is not None:
        Path(dest).mkdir(parents=True, exist_ok=True)
        return [note]  # never opened: a FIFO named x.zip would wait for a writer forever
    if p.suffix.lower() == ".zip":
        return extract_zip(p, dest, limits)
    if _is_nested_archive(p.name):
        raise UnpackError(f"{p.name}: this archive format is not accepted; hand in a ZIP archive", "unsupported")
    return copy_files([p], dest, limits)
