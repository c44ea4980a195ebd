"""harness.safefile: only a regular file is read, never more than a cap, never waited on."""

from __future__ import annotations

import os
import socket

import pytest

from harness.safefile import (
    FileTooLarge,
    NotRegularFile,
    describe_read_error,
    read_cached,
    read_regular,
    toml_document,
)


def test_a_regular_file_is_read_whole_up_to_its_cap(tmp_path):
    p = tmp_path / "f"
    p.write_bytes(b"x" * 1000)
    assert read_regular(p, 1000) == b"x" * 1000
    with pytest.raises(FileTooLarge) as e:
        read_regular(p, 999)
    assert e.value.size == 1000 and e.value.cap == 999


def test_a_file_whose_size_the_kernel_does_not_tell_is_read_to_the_cap():
    """/proc files say 0 bytes: read in pieces, refused once past the cap."""
    data = read_regular("/proc/self/status", 1 << 20, follow=True)
    assert b"Pid:" in data
    with pytest.raises(FileTooLarge):
        read_regular("/proc/self/status", 10, follow=True)


@pytest.mark.parametrize("kind", ["fifo", "socket", "dev-zero", "dev-null"])
def test_a_special_file_is_refused_without_waiting(tmp_path, kind):
    p = tmp_path / "x"
    if kind == "fifo":
        os.mkfifo(p)  # no writer: a plain open would wait forever
    elif kind == "socket":
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(p))
        s.close()
    else:
        p = f"/dev/{kind.split('-')[1]}"
    with pytest.raises(NotRegularFile) as e:
        read_regular(p, 1 << 20, follow=True)
    assert e.value.kind == {"fifo": "a FIFO", "socket": "a socket"}.get(kind, "a character device")
    assert read_cached(p, 1 << 20) is None
    assert describe_read_error(e.value, "bindings file").startswith(f"is {e.value.kind}, not a bindings file")


def test_a_cache_file_is_never_read_through_a_link(tmp_path):
    (tmp_path / "real").write_bytes(b"data")
    os.symlink("real", tmp_path / "link")
    assert read_regular(tmp_path / "link", 100, follow=True) == b"data"  # an option file may be a link
    assert read_cached(tmp_path / "link", 100) is None  # a cache file the harness wrote is not
    assert read_cached(tmp_path / "real", 100) == b"data"
    assert read_cached(tmp_path / "absent", 100) is None
    assert read_cached(tmp_path, 100) is None  # a folder


class Bad(Exception):
    pass


@pytest.mark.parametrize(
    "data, fragment",
    [
        (b"a = 1\n", None),
        (b"\xff\xfe", "not UTF-8 text"),
        (b"a = [", "not valid TOML"),
        (b".".join([b"k"] * 300) + b" = 1\n", "line 1: 299 dots on one line"),
        (b"x = " + b"[" * 2000 + b"]" * 2000 + b"\n", "nested too deeply"),
        (b"x = [" + b", ".join([b"1.5"] * 200) + b"]\n", None),  # 200 floats on a line: taken
    ],
)
def test_toml_document_names_the_file_and_what_to_fix(data, fragment):
    if fragment is None:
        assert isinstance(toml_document(data, "f.toml", "suite", Bad), dict)
        return
    with pytest.raises(Bad) as e:
        toml_document(data, "f.toml", "suite", Bad)
    assert str(e.value).startswith("f.toml") and fragment in str(e.value), str(e.value)
