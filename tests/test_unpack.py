"""Safe unpacking: nothing escapes the work folder, bombs and odd archives are refused."""

from __future__ import annotations

import io
import os
import struct
import time
import zipfile
from pathlib import Path

import pytest
from helpers import fifo

from harness.submission.unpack import (
    Limits,
    UnpackError,
    copy_files,
    copy_tree,
    extract_zip,
    safe_relpath,
    unpack,
)


def make_zip(
    entries: list[tuple[str, bytes] | zipfile.ZipInfo | tuple[zipfile.ZipInfo, bytes]], method=zipfile.ZIP_DEFLATED
) -> bytes:
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", method) as zf:
        for e in entries:
            if isinstance(e, tuple) and isinstance(e[0], zipfile.ZipInfo):
                zf.writestr(e[0], e[1])
            else:
                name, data = e
                zf.writestr(name, data)
    return buf.getvalue()


def tree(root: Path) -> set[str]:
    return {p.relative_to(root).as_posix() for p in root.rglob("*")}


def test_plain_zip(tmp_path):
    data = make_zip([("rtg/assets/shaders/task3/task3.vert", b"void main(){}"), ("rtg/README", b"hi")])
    notes = extract_zip(data, tmp_path / "x")
    assert notes == []
    assert (tmp_path / "x/rtg/assets/shaders/task3/task3.vert").read_bytes() == b"void main(){}"


@pytest.mark.parametrize(
    "name",
    [
        "../evil.txt",
        "rtg/../../evil.txt",
        "/tmp/evil.txt",
        "C:/evil.txt",
        "C:evil.txt",
        "..\\evil.txt",
        "\\\\server\\share\\evil.txt",
        "a/b:c",
    ],
)
def test_path_escapes_refused(tmp_path, name):
    data = make_zip([("ok.txt", b"x"), (name, b"pwned")])
    with pytest.raises(UnpackError) as e:
        extract_zip(data, tmp_path / "dest")
    assert e.value.reason == "unsafe-path"
    assert not (tmp_path / "evil.txt").exists()
    assert not list(tmp_path.rglob("evil.txt"))
    # refused before anything was written
    assert not (tmp_path / "dest" / "ok.txt").exists()


def test_safe_relpath():
    assert str(safe_relpath("a/./b//c")) == "a/b/c"
    assert str(safe_relpath("a\\b")) == "a/b"


def test_symlink_entry_in_zip(tmp_path):
    info = zipfile.ZipInfo("rtg/link.frag")
    info.external_attr = 0o120777 << 16
    data = make_zip([(info, b"/etc/passwd")])
    with pytest.raises(UnpackError) as e:
        extract_zip(data, tmp_path / "d")
    assert e.value.reason == "symlink"
    assert not (tmp_path / "d" / "rtg" / "link.frag").exists()


def test_declared_zip_bomb(tmp_path):
    data = make_zip([("bomb.txt", b"\0" * (5 * 2**20))])
    with pytest.raises(UnpackError) as e:
        extract_zip(data, tmp_path / "d", Limits(max_total=2**20, max_file=2**20))
    assert e.value.reason == "too-large"
    assert "MiB" in str(e.value)


def test_many_files(tmp_path):
    data = make_zip([(f"f{i}.txt", b"x") for i in range(30)])
    with pytest.raises(UnpackError) as e:
        extract_zip(data, tmp_path / "d", Limits(max_files=10))
    assert e.value.reason == "too-many-files"


def _patch_sizes(data: bytes, new_size: int) -> bytes:
    """Make every header claim ``new_size`` uncompressed bytes (a lying zip bomb)."""
    b = bytearray(data)
    i = 0
    while (i := b.find(b"PK\x03\x04", i)) >= 0:
        struct.pack_into("<I", b, i + 22, new_size)
        i += 4
    i = 0
    while (i := b.find(b"PK\x01\x02", i)) >= 0:
        struct.pack_into("<I", b, i + 24, new_size)
        i += 4
    return bytes(b)


def test_lying_sizes_counted_while_extracting(tmp_path):
    data = _patch_sizes(make_zip([("big.bin", b"\0" * (3 * 2**20))]), 100)
    with pytest.raises(UnpackError) as e:
        extract_zip(data, tmp_path / "d", Limits(max_total=2**20, max_file=2**20, max_ratio=10**9))
    assert e.value.reason in ("too-large", "corrupt")
    f = tmp_path / "d" / "big.bin"
    assert not f.exists() or f.stat().st_size <= 2**20


def test_high_ratio_refused(tmp_path):
    data = make_zip([("zeros.bin", b"\0" * (4 * 2**20))])
    with pytest.raises(UnpackError) as e:
        extract_zip(data, tmp_path / "d", Limits(max_ratio=100))
    assert e.value.reason == "too-large"


def test_encrypted_flag(tmp_path):
    b = bytearray(make_zip([("task3.frag", b"void main(){}")], zipfile.ZIP_STORED))
    for sig, off in ((b"PK\x03\x04", 6), (b"PK\x01\x02", 8)):
        i = b.find(sig)
        flags = struct.unpack_from("<H", b, i + off)[0]
        struct.pack_into("<H", b, i + off, flags | 1)
    with pytest.raises(UnpackError) as e:
        extract_zip(bytes(b), tmp_path / "d")
    assert e.value.reason == "encrypted"
    assert "password" in str(e.value)


@pytest.mark.parametrize("data", [b"", b"PK\x03\x04garbage", os.urandom(4096)])
def test_corrupt_archive(tmp_path, data):
    p = tmp_path / "sub.zip"
    p.write_bytes(data)
    with pytest.raises(UnpackError) as e:
        unpack(p, tmp_path / "d")
    assert e.value.reason == "corrupt"


def test_crc_error(tmp_path):
    b = bytearray(make_zip([("task3.frag", b"void main(){ }" * 10)], zipfile.ZIP_STORED))
    i = b.find(b"void main")
    b[i] = ord("V")
    with pytest.raises(UnpackError) as e:
        extract_zip(bytes(b), tmp_path / "d")
    assert e.value.reason == "corrupt"


def test_nested_archive_not_opened(tmp_path):
    inner = make_zip([("task3.vert", b"x")])
    notes = extract_zip(make_zip([("rtg/inner.zip", inner), ("rtg/a.txt", b"a")]), tmp_path / "d")
    assert any("nested archive" in n for n in notes)
    assert tree(tmp_path / "d") == {"rtg", "rtg/a.txt"}


def test_duplicate_entries(tmp_path):
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        data = make_zip([("a.txt", b"first"), ("a.txt", b"second")])
    notes = extract_zip(data, tmp_path / "d")
    # the last copy, as unzip and Python's zipfile keep (an archive added to holds the old one first)
    assert (tmp_path / "d/a.txt").read_bytes() == b"second"
    assert notes == ["archive entry a.txt is in the archive 2 times; the last copy is used (as unzip does)"]


def test_duplicate_entries_differing_in_case(tmp_path):
    data = make_zip([("s/Task3.frag", b"old"), ("s/b.vert", b"v"), ("S/task3.FRAG", b"new")])
    notes = extract_zip(data, tmp_path / "d")
    assert tree(tmp_path / "d") == {"s", "s/b.vert", "S", "S/task3.FRAG"}
    assert (tmp_path / "d/S/task3.FRAG").read_bytes() == b"new"
    assert any("2 times; the last copy is used" in n for n in notes)


def test_folder_with_symlink_refused(tmp_path):
    src = tmp_path / "alice"
    (src / "shaders").mkdir(parents=True)
    (src / "shaders" / "task3.vert").write_text("void main(){}")
    secret = tmp_path / "secret.txt"
    secret.write_text("secret")
    os.symlink(secret, src / "shaders" / "task3.frag")
    with pytest.raises(UnpackError) as e:
        copy_tree(src, tmp_path / "d")
    assert e.value.reason == "symlink"
    assert not (tmp_path / "d" / "shaders" / "task3.frag").exists()


def test_folder_symlinked_dir_refused(tmp_path):
    src = tmp_path / "bob"
    src.mkdir()
    os.symlink("/etc", src / "etc")
    with pytest.raises(UnpackError):
        unpack(src, tmp_path / "d")
    os.symlink(src, tmp_path / "link-to-bob")
    with pytest.raises(UnpackError):
        unpack(tmp_path / "link-to-bob", tmp_path / "d2")


def test_folder_caps(tmp_path):
    src = tmp_path / "carol"
    src.mkdir()
    (src / "big.bin").write_bytes(b"\0" * 2**20)
    with pytest.raises(UnpackError) as e:
        copy_tree(src, tmp_path / "d", Limits(max_file=2**19))
    assert e.value.reason == "too-large"


def test_folder_copy(tmp_path):
    src = tmp_path / "dave"
    (src / "a" / "b").mkdir(parents=True)
    (src / "a" / "b" / "task3.frag").write_text("x")
    (src / "top.vert").write_text("y")
    copy_tree(src, tmp_path / "d")
    assert tree(tmp_path / "d") == {"a", "a/b", "a/b/task3.frag", "top.vert"}


# ---------------------------------------------------------------- malformed archives


@pytest.mark.parametrize(
    "entries",
    [
        [("x", b"file"), ("x/y/", b"")],  # a file, then a folder under it
        [("x", b"file"), ("x/y", b"file under a file")],
        [("x/", b""), ("x", b"a file where a folder is")],
        [("x/y/z.txt", b"z"), ("x/y", b"a file where a folder is")],
        [("Shaders", b"file"), ("shaders/task3.vert", b"v")],  # the same on Windows and macOS
    ],
    ids=["file-then-dir", "file-then-file-under-it", "dir-then-file", "implied-dir-then-file", "case"],
)
def test_file_and_folder_of_one_name_refused(tmp_path, entries):
    with pytest.raises(UnpackError) as e:
        extract_zip(make_zip([("ok.txt", b"ok")] + entries), tmp_path / "d")
    assert e.value.reason == "corrupt" and "both a file and a folder" in str(e.value)
    assert not (tmp_path / "d" / "ok.txt").exists()  # refused before anything was written


def test_entry_name_longer_than_a_file_name_refused(tmp_path):
    with pytest.raises(UnpackError) as e:
        extract_zip(make_zip([("ok.txt", b"ok"), ("s/" + "a" * 300 + ".vert", b"v")]), tmp_path / "d")
    assert e.value.reason == "unsafe-path" and "305 bytes" in str(e.value) and "255" in str(e.value)
    assert len(str(e.value)) < 400  # the name is shortened in the message
    assert not (tmp_path / "d" / "ok.txt").exists()


def test_entry_path_too_long_refused(tmp_path):
    with pytest.raises(UnpackError) as e:
        extract_zip(make_zip([("/".join(["abcdefgh"] * 200) + "/x.vert", b"v")]), tmp_path / "d")
    assert e.value.reason == "unsafe-path" and "longer than 1024 bytes" in str(e.value)


def test_long_but_valid_names_unpack(tmp_path):
    name = "s/" + "a" * 250 + ".vert"
    extract_zip(make_zip([(name, b"v")]), tmp_path / "d")
    assert (tmp_path / "d" / name).read_bytes() == b"v"


# ---------------------------------------------------------------- special files


def test_fifo_named_zip_is_not_opened(tmp_path):
    with fifo(tmp_path / "alice.zip") as p:
        t0 = time.perf_counter()
        notes = unpack(p, tmp_path / "d")
        notes2 = extract_zip(p, tmp_path / "d2")
        dt = time.perf_counter() - t0
    print(f"unpack of a FIFO named alice.zip: {dt:.2f} s")
    assert notes == notes2 == ["alice.zip is not a regular file (a FIFO); skipped"]
    assert tree(tmp_path / "d") == set()


def test_fifo_in_a_folder_is_skipped(tmp_path):
    src = tmp_path / "bob"
    (src / "shaders").mkdir(parents=True)
    (src / "shaders" / "task3.frag").write_text("f")
    with fifo(src / "shaders" / "task3.vert"):
        notes = copy_tree(src, tmp_path / "d")
    assert notes == ["shaders/task3.vert is not a regular file (a FIFO); skipped"]
    assert tree(tmp_path / "d") == {"shaders", "shaders/task3.frag"}


def test_fifo_among_loose_files_is_skipped(tmp_path):
    (tmp_path / "s.frag").write_text("f")
    with fifo(tmp_path / "s.vert") as p:
        notes = copy_files([p, tmp_path / "s.frag"], tmp_path / "d")
        notes2 = unpack(p, tmp_path / "d2")
    assert notes == notes2 == ["s.vert is not a regular file (a FIFO); skipped"]
    assert tree(tmp_path / "d") == {"s.frag"}


def test_socket_in_a_folder_is_skipped(tmp_path):
    import socket

    src = tmp_path / "s"
    src.mkdir()
    (src / "a.vert").write_text("v")
    with socket.socket(socket.AF_UNIX) as sock:
        sock.bind(str(src / "b.frag"))
        notes = copy_tree(src, tmp_path / "d")
    assert notes == ["b.frag is not a regular file (a socket); skipped"]
    assert tree(tmp_path / "d") == {"a.vert"}
