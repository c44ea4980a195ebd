"""Where the harness may write (issue 24, item 2): the one output-path policy both commands use
(harness.errors.check_output_path), the last guard in harness.atomic, the standard streams of
the ``harness`` program (harness.cli._Guarded), and the options hash's bounded reads of include
folders. The command lines themselves are in tests/hostile_outputs.py."""

from __future__ import annotations

import io
import os
import socket
import stat
from pathlib import Path

import pytest

from harness.atomic import NotReplaced, atomic_write, replace_dir
from harness.errors import RunInput, UsageError, check_output_path, data_inputs, shown


def _file(p: Path, text: str = "x") -> Path:
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)
    return p


# ---------------------------------------------------------------- check_output_path


def test_an_output_onto_an_input_is_refused_by_name_hard_link_and_dotdot(tmp_path):
    vert = _file(tmp_path / "A.vert", "void main() {}")
    os.link(vert, tmp_path / "hard.xml")
    (tmp_path / "sub").mkdir()
    inputs = [RunInput("the vertex shader", vert)]
    for given in (vert, tmp_path / "hard.xml", tmp_path / "sub" / ".." / "A.vert"):
        with pytest.raises(UsageError, match=r"^--junit .*: is the vertex shader \(.*A\.vert\), an input of this run"):
            check_output_path(given, "--junit", inputs=inputs)
    assert vert.read_text() == "void main() {}"
    assert check_output_path(tmp_path / "other.xml", "--junit", inputs=inputs) == tmp_path / "other.xml"


def test_an_output_inside_an_input_folder_is_refused(tmp_path):
    sub = tmp_path / "sub"
    sub.mkdir()
    with pytest.raises(UsageError, match=r"inside the submission"):
        check_output_path(sub / "junit.xml", "--junit", inputs=[RunInput("the submission", sub)])
    with pytest.raises(UsageError, match=r"inside the submission"):
        check_output_path(sub / "rep", "--report", folder=True, inputs=[RunInput("the submission", sub)])


def test_the_submissions_folder_may_hold_the_output_folder_as_a_direct_entry_only(tmp_path):
    subs = tmp_path / "subs"
    (subs / "alice").mkdir(parents=True)
    given = [RunInput("SUBMISSIONS", subs, holds_outputs=True)]
    assert check_output_path(subs / "out", "--out", folder=True, inputs=given) == subs / "out"
    for deeper in (subs / "alice" / "out", subs / "new" / "out"):  # a student's entry, or one it would make
        with pytest.raises(UsageError, match=r"^--out .*: inside an entry of SUBMISSIONS"):
            check_output_path(deeper, "--out", folder=True, inputs=given)
    with pytest.raises(UsageError, match=r"is SUBMISSIONS"):
        check_output_path(subs, "--out", folder=True, inputs=given)
    assert not (subs / "new").exists()


def test_dotdot_is_resolved_without_making_the_folders_on_the_way(tmp_path):
    subs = tmp_path / "subs"
    subs.mkdir()
    given = f"{subs}/./x/../out2"
    got = check_output_path(given, "--out", folder=True, inputs=[RunInput("SUBMISSIONS", subs, holds_outputs=True)])
    assert got == subs / "out2" and not (subs / "x").exists()
    (tmp_path / "deep" / "inner").mkdir(parents=True)
    os.symlink(tmp_path / "deep" / "inner", tmp_path / "link")  # link/.. is deep, as the kernel resolves it
    assert check_output_path(tmp_path / "link" / ".." / "o.xml", "--junit") == tmp_path / "deep" / "o.xml"
    assert check_output_path("rel.xml", "--junit") == Path("rel.xml")  # no "..": kept as given


def test_an_output_folder_holding_an_input_where_it_writes_is_refused(tmp_path):
    out = tmp_path / "out"
    owned = {"students", "gradescope", ".work", "results.csv"}
    for name in ("students", "gradescope", ".work"):
        subs = out / name / "class"
        subs.mkdir(parents=True)
        with pytest.raises(UsageError, match=rf"holds SUBMISSIONS .* in {name}, where the harness writes"):
            check_output_path(out, "--out", folder=True, inputs=[RunInput("SUBMISSIONS", subs)], owned=owned)
    bindings = _file(out / "results.csv")
    with pytest.raises(UsageError, match=r"holds --bindings"):
        check_output_path(out, "--out", folder=True, inputs=[RunInput("--bindings", bindings)], owned=owned)
    elsewhere = out / "hand-ins"  # a folder of OUT the harness never writes: allowed
    elsewhere.mkdir()
    assert check_output_path(out, "--out", folder=True, inputs=[RunInput("SUBMISSIONS", elsewhere)], owned=owned)
    with pytest.raises(UsageError, match=r"replaces the folder whole"):  # --report: all of it is replaced
        check_output_path(out, "--report", folder=True, inputs=[RunInput("SUBMISSIONS", elsewhere)])


def test_an_output_that_is_not_a_regular_file_is_refused_and_left_alone(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    sock = socket.socket(socket.AF_UNIX)
    sock.bind(str(tmp_path / "sock"))
    sock.close()
    _file(tmp_path / "target")
    os.symlink(tmp_path / "target", tmp_path / "link")
    for name, kind in (("fifo", "FIFO"), ("sock", "socket"), ("link", "symbolic link")):
        with pytest.raises(UsageError, match=rf"is a {kind}.*not a regular file"):
            check_output_path(tmp_path / name, "--junit")
    for device in ("/dev/null", "/dev/full"):  # only looked at
        with pytest.raises(UsageError, match=r"is a character device"):
            check_output_path(device, "--gradescope")
        assert stat.S_ISCHR(os.lstat(device).st_mode)
    assert stat.S_ISFIFO(os.lstat(tmp_path / "fifo").st_mode) and stat.S_ISLNK(os.lstat(tmp_path / "link").st_mode)


@pytest.mark.parametrize(
    "where", ["/proc/x", "/proc/self/status", "/proc/self/x/y.xml", "/sys/x", "/sys/fs/cgroup/harness-report"]
)
def test_nothing_is_written_under_proc_or_sys(where):
    with pytest.raises(UsageError, match=r"the kernel's own files"):
        check_output_path(where, "--report" if where.endswith("report") else "--junit")


def test_a_kernel_file_system_mounted_elsewhere_is_refused_by_its_type(tmp_path, monkeypatch):
    import harness.errors

    monkeypatch.setattr(harness.errors, "_mounts", lambda: [(str(tmp_path), "cgroup2"), ("/", "ext4")])
    with pytest.raises(UsageError, match=r"cgroup2"):
        check_output_path(tmp_path / "rep", "--report", folder=True)
    monkeypatch.setattr(harness.errors, "_mounts", lambda: [(str(tmp_path), "tmpfs"), ("/", "ext4")])
    assert check_output_path(tmp_path / "rep", "--report", folder=True) == tmp_path / "rep"


def test_the_mount_table_is_read(tmp_path):
    from harness.errors import _mounts

    kinds = dict(_mounts())
    assert kinds.get("/proc") == "proc" and "/" in kinds


def test_a_file_it_may_not_write_is_refused(tmp_path, monkeypatch):
    import harness.errors

    _file(tmp_path / "ro.xml")
    real = os.access
    monkeypatch.setattr(harness.errors.os, "access", lambda p, m: False if str(p).endswith("ro.xml") else real(p, m))
    with pytest.raises(UsageError, match=r"exists and may not be written"):
        check_output_path(tmp_path / "ro.xml", "--junit")


def test_a_long_path_is_said_shortened():
    with pytest.raises(UsageError) as e:
        check_output_path("/tmp/" + "x" * 5000, "--junit")
    assert "longer than the system allows" in str(e.value) and len(str(e.value)) < 400
    assert len(shown("y" * 5000)) < 200


def test_data_inputs_name_the_files_beside_a_suite(tmp_path):
    suite = _file(tmp_path / "task3.toml")
    _file(tmp_path / "rubric.toml")
    _file(tmp_path / "notes.txt")
    assert [Path(i.path).name for i in data_inputs("--suite", suite)] == ["task3.toml", "rubric.toml"]


# ---------------------------------------------------------------- harness.atomic


def test_atomic_write_never_replaces_a_fifo_a_link_or_a_folder(tmp_path):
    os.mkfifo(tmp_path / "fifo")
    _file(tmp_path / "target", "kept")
    os.symlink(tmp_path / "target", tmp_path / "link")
    (tmp_path / "dir").mkdir()
    for name in ("fifo", "link", "dir"):
        with pytest.raises(NotReplaced):
            atomic_write(tmp_path / name, b"new")
    assert stat.S_ISFIFO(os.lstat(tmp_path / "fifo").st_mode) and os.readlink(tmp_path / "link")
    assert (tmp_path / "target").read_text() == "kept"
    assert sorted(os.listdir(tmp_path)) == ["dir", "fifo", "link", "target"]  # no temporary file left
    atomic_write(tmp_path / "target", b"new")
    assert (tmp_path / "target").read_bytes() == b"new"


def test_replace_dir_makes_the_folders_on_the_way(tmp_path):
    src = tmp_path / "src"
    _file(src / "index.html")
    replace_dir(src, tmp_path / "a" / "b" / "c")
    assert (tmp_path / "a" / "b" / "c" / "index.html").is_file()


def test_a_full_disk_leaves_no_temporary_file(tmp_path, monkeypatch):
    def full(self, data):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(Path, "write_bytes", full)
    with pytest.raises(OSError, match="No space"):
        atomic_write(tmp_path / "r.json", b"{}")
    assert os.listdir(tmp_path) == []


# ---------------------------------------------------------------- the program's standard streams


def _guarded(raw, fd: int, encoding: str = "utf-8"):
    from harness.cli import _Guarded

    return _Guarded(io.TextIOWrapper(raw, encoding=encoding), fd)


def test_a_full_stdout_is_discarded_once_and_said():
    fd = os.open("/dev/full", os.O_WRONLY)
    try:
        out = _guarded(open(fd, "wb", closefd=False), fd)
        out.write("Verdict: PASSED\n" * 2000)
        out.flush()
        out.write("more\n")
        out.flush()
        assert out.failure == "No space left on device"
        assert os.path.samestat(os.fstat(fd), os.stat(os.devnull))  # the descriptor now goes nowhere
    finally:
        os.close(fd)


def test_a_closed_pipe_is_no_failure_to_report():
    r, w = os.pipe()
    os.close(r)
    try:
        out = _guarded(open(w, "wb", closefd=False), w)
        out.write("x" * 100_000)
        out.flush()
        assert out.failure == ""  # `harness ... | head`: said by no one
    finally:
        os.close(w)


def test_characters_the_encoding_lacks_are_escaped(tmp_path):
    path = tmp_path / "out.txt"
    with open(path, "wb") as raw:
        out = _guarded(raw, raw.fileno(), encoding="ascii")
        out.write("fragColor = Größe ✓\n")
        out.flush()
        assert out.failure is None
    assert path.read_text() == "fragColor = Gr\\xf6\\xdfe \\u2713\n"


# ---------------------------------------------------------------- include folders


def test_the_options_hash_never_reads_an_include_over_the_cap(tmp_path, monkeypatch):
    import hashlib
    import types

    import harness.batch.run
    from harness.batch.run import _include_digest, options_hash
    from harness.submission.limits import MAX_SOURCE

    inc = tmp_path / "inc"
    _file(inc / "common.glsl", "// a\n")
    with open(inc / "huge.glsl", "wb") as f:
        f.truncate(64 * 2**20)  # sparse; 3 GiB took 11-14 s when it was read whole
    hashed: list[int] = []

    def sha256(data=b""):
        hashed.append(len(data))
        return hashlib.sha256(data)

    monkeypatch.setattr(harness.batch.run, "hashlib", types.SimpleNamespace(sha256=sha256))
    first = options_hash({"include_dirs": [str(inc)]})
    assert max(hashed) < MAX_SOURCE, hashed  # the small file and the document, never the big one
    assert _include_digest(inc / "huge.glsl", MAX_SOURCE) == "over the cap"
    with open(inc / "huge.glsl", "r+b") as f:  # other bytes, still over the cap: the same grade, the same hash
        f.write(b"junk")
    assert options_hash({"include_dirs": [str(inc)]}) == first
    (inc / "common.glsl").write_text("// b\n")  # a file under the cap: its content counts
    assert options_hash({"include_dirs": [str(inc)]}) != first


def test_a_missing_include_folder_is_refused_as_grade_refuses_it(tmp_path):
    from harness.batch.options import check_include_dirs

    with pytest.raises(UsageError, match=r"^--include-dir .*missing: no such file"):
        check_include_dirs([str(tmp_path / "missing")])
    with pytest.raises(UsageError, match=r"not a folder"):
        check_include_dirs([str(_file(tmp_path / "f"))])
    with pytest.raises(UsageError, match=r"too long"):
        check_include_dirs([str(tmp_path / ("x" * 5000))])
    check_include_dirs([str(tmp_path)])


# ---------------------------------------------------------------- empty values, a removed folder, a full disk


@pytest.mark.parametrize(
    "argv, option",
    [
        (["check", "a", "b", "--junit", ""], "--junit"),
        (["check", "a", "b", "--report="], "--report"),
        (["check", "a", "b", "--gradescope", ""], "--gradescope"),
        (["check", "a", "b", "--suite", ""], "--suite"),
        (["check", "a", "b", "--bindings", ""], "--bindings"),
        (["check", "a", "b", "--include-dir", ""], "--include-dir"),
        (["check", "a", "b", "--prefer", ""], "--prefer"),
        (["check", "a", "b", "--framework", ""], "--framework"),
        (["grade", "s", "--out", "o", "--dask", ""], "--dask"),
        (["grade", "s", "--out", "o", "--suite", ""], "--suite"),
        (["grade", "s", "--out", "o", "--bindings", ""], "--bindings"),
        (["grade", "s", "--out", ""], "--out"),
        (["render", "a", "b", "--case", "c", "-o", ""], "-o"),
        (["reference", "--case", "", "-o", "x.exr"], "--case"),
        (["scenes", "--suite", ""], "--suite"),
    ],
)
def test_an_empty_value_is_a_usage_error_naming_the_option(argv, option, capsys):
    from harness.cli import main

    assert main(argv) == 2
    err = capsys.readouterr().err
    assert f"argument {option}" in err and "empty; give" in err, err


def test_a_value_is_kept_as_given():
    from harness.errors import given

    assert given()("x.xml") == "x.xml" and given("folder")(" ") == " "
    with pytest.raises(Exception, match="give a folder name, or leave the option out"):
        given("folder")("")


def test_a_removed_working_folder_is_a_usage_error_for_relative_paths_only(tmp_path, monkeypatch):
    from harness.errors import resolved

    gone = tmp_path / "gone"
    gone.mkdir()
    monkeypatch.chdir(gone)
    gone.rmdir()
    for call in (lambda: check_output_path("j.xml", "--junit"), lambda: resolved("s.toml")):
        with pytest.raises(UsageError, match="the current folder no longer exists; cd to a folder that exists"):
            call()
    assert check_output_path(tmp_path / "j.xml", "--junit") == tmp_path / "j.xml"
    assert resolved(tmp_path / "s.toml") == str(tmp_path / "s.toml")


def test_an_existing_output_folder_it_writes_in_must_be_writable(tmp_path, monkeypatch):
    import harness.errors

    out = tmp_path / "o"
    out.mkdir()
    (out / "results.sqlite").write_bytes(b"")
    os.chmod(out, 0o555)
    try:
        if os.access(out, os.W_OK):  # root with CAP_DAC_OVERRIDE: the kernel's answer as an unprivileged user
            real = os.access
            monkeypatch.setattr(harness.errors.os, "access", lambda p, m: False if Path(p) == out else real(p, m))
        with pytest.raises(UsageError, match=r"^--out .*: cannot write in .*o \(permission denied\)"):
            check_output_path(out, "--out", folder=True, owned={"results.csv"})
        check_output_path(out, "--report", folder=True)  # replaced whole: its parent is what is written
    finally:
        os.chmod(out, 0o755)


def test_a_full_disk_is_the_machines_problem_naming_the_folder(tmp_path):
    import errno

    from harness.errors import EnvironmentProblem, unwritten

    e = unwritten("-o", tmp_path / "o.exr", OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(tmp_path)))
    assert isinstance(e, EnvironmentProblem) and f"no space left on {tmp_path} (the disk is full)" in str(e)
    e = unwritten("-o", tmp_path / "o.exr", OSError(errno.EDQUOT, os.strerror(errno.EDQUOT)))
    assert isinstance(e, EnvironmentProblem) and "quota" in str(e)
    e = unwritten("-o", tmp_path / "o.exr", OSError(errno.EACCES, os.strerror(errno.EACCES)))
    assert isinstance(e, UsageError) and "cannot be written: Permission denied" in str(e)


def test_an_image_that_does_not_read_back_is_not_written(tmp_path):
    """A writer that reports success for a file the disk cut short (OpenImageIO's PNG writer on a
    full tmpfs) is caught by reading the file back: an empty or truncated file is refused."""
    import numpy as np
    import OpenImageIO as oiio

    from harness.imagefile import _unreadable, write_image

    spec = oiio.ImageSpec(8, 8, 3, oiio.UINT8)
    write_image(tmp_path / "ok.png", np.zeros((8, 8, 3), np.float32), {"k": "v"})
    (tmp_path / "empty.png").write_bytes(b"")
    (tmp_path / "cut.png").write_bytes((tmp_path / "ok.png").read_bytes()[:60])
    assert _unreadable(tmp_path / "empty.png", spec) and _unreadable(tmp_path / "cut.png", spec)
    assert _unreadable(tmp_path / "ok.png", spec) == ""
