"""Hostile inputs of issue 24, item 2 (and the output side of items 4 and 5): outputs only where
the harness may write.

Every output path of ``harness check`` (--report, --junit, --gradescope) and ``harness grade``
(--out) aimed at something that is not the harness's to write: an input of the run (the
student's own file, by its name, a hard link, a symbolic link or a path with ``..``; the
bindings, the suite and its rubric; an include folder), a place inside the submissions, a
device, FIFO or socket, /proc or /sys; parents that do not exist; a full disk (a real 64 KiB
tmpfs, mounted in a private mount namespace); stdout closed, full or ASCII-only; paths of 5000
bytes; a missing --include-dir. Each "must not overwrite" case checks afterwards that its
victim is unchanged: the same kind of inode, the same device numbers, the same bytes.
"""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import socket
import stat
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path

import pytest
from hostile_corpus import REF_FRAG, REF_VERT, SUITE, Run, Usage, course_zip

LONG = "x" * 5000  # one 5000-byte name: ENAMETOOLONG wherever it is looked up

# ---------------------------------------------------------------- victims


def _state(p: Path) -> tuple:
    """What must not change: the kind of inode, its device numbers, its content."""
    st = os.lstat(p)
    content = None
    if stat.S_ISREG(st.st_mode):
        content = hashlib.sha256(p.read_bytes()).hexdigest()
    elif stat.S_ISLNK(st.st_mode):
        content = os.readlink(p)
    elif stat.S_ISDIR(st.st_mode):
        content = sorted(os.listdir(p))
    return (stat.S_IFMT(st.st_mode), st.st_rdev if stat.S_ISCHR(st.st_mode) or stat.S_ISBLK(st.st_mode) else 0, content)


_VICTIMS: dict[str, dict[str, tuple]] = {}  # test folder -> {victim path: its state before the run}


def _keep(d: Path, *victims: Path) -> None:
    _VICTIMS.setdefault(str(d), {}).update({str(v): _state(v) for v in victims})


def _unchanged(d: Path, proc: object) -> None:
    for path, before in _VICTIMS.pop(str(d), {}).items():
        assert _state(Path(path)) == before, f"{path} was changed by the run"


def _and(*checks: Callable[[Path, object], None]) -> Callable[[Path, object], None]:
    def verify(d: Path, proc: object) -> None:
        for c in checks:
            c(d, proc)

    return verify


def _absent(*rels: str) -> Callable[[Path, object], None]:
    def verify(d: Path, proc: object) -> None:
        for rel in rels:
            assert not os.path.lexists(d / rel), f"{rel} was written"

    return verify


def _pair(d: Path, folder: Path | None = None) -> list[str]:
    """A correct pair of the student's (in ``folder``, default the test's own), kept as a victim."""
    folder = folder or d
    (folder / "A.vert").write_bytes(REF_VERT)
    (folder / "A.frag").write_bytes(REF_FRAG)
    _keep(d, folder / "A.vert", folder / "A.frag")
    return [str(folder / "A.vert"), str(folder / "A.frag")]


def _zip(d: Path) -> str:
    (d / "x.zip").write_bytes(course_zip())
    _keep(d, d / "x.zip")
    return str(d / "x.zip")


def _folder(d: Path, parent: Path | None = None, name: str = "sub") -> Path:
    """A student's folder with a correct pair (in ``parent``, default the test's own), kept as a victim."""
    f = (parent or d) / name
    f.mkdir(parents=True, exist_ok=True)
    (f / "task3.vert").write_bytes(REF_VERT)
    (f / "task3.frag").write_bytes(REF_FRAG)
    _keep(d, f, f / "task3.vert", f / "task3.frag")
    return f


def _suite_copy(d: Path, parent: Path | None = None) -> Path:
    """The default suite with its rubric and catalogue, in a folder of the test's own."""
    s = (parent or d) / "scenes"
    s.mkdir(parents=True)
    for name in ("task3.toml", "rubric.toml", "diagnoses.toml"):
        shutil.copy(SUITE.parent / name, s / name)
    _keep(d, *(s / n for n in ("task3.toml", "rubric.toml", "diagnoses.toml")))
    return s / "task3.toml"


def _fifo(p: Path) -> Path:
    os.mkfifo(p)
    _keep(p.parent, p)
    return p


def _socket(p: Path) -> Path:
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(p))  # the socket file stays after close
    s.close()
    _keep(p.parent, p)
    return p


def _device(d: Path) -> Path:
    """A character device of the test's own (the null device's numbers) where it may make one
    (root, CAP_MKNOD), else the system's /dev/null itself."""
    p = d / "null-device"
    try:
        os.mknod(p, stat.S_IFCHR | 0o666, os.makedev(1, 3))
    except (PermissionError, OSError):
        p = Path("/dev/null")
    _keep(d, p)
    return p


def _system(d: Path, name: str) -> Path:
    p = Path(name)
    _keep(d, p)
    return p


def _check(d: Path, *extra: str, pair: list[str] | None = None) -> list[str]:
    return ["check", *(pair or _pair(d)), *extra]


# ---------------------------------------------------------------- check: outputs onto inputs


def _onto_vert(option: str) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        p = _pair(d)
        return _check(d, option, p[0], pair=p)

    return argv


def _zip_onto_itself(option: str) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        z = _zip(d)
        return ["check", z, option, z, *(["--gradescope", str(d / "g.json")] if option == "--junit" else [])]

    return argv


def _hard_link(d: Path) -> list[str]:
    p = _pair(d)
    os.link(p[1], d / "linked.xml")
    return _check(d, "--junit", str(d / "linked.xml"), pair=p)


def _sym_link(d: Path) -> list[str]:
    p = _pair(d)
    os.symlink(p[0], d / "link.json")
    _keep(d, d / "link.json")
    return _check(d, "--gradescope", str(d / "link.json"), pair=p)


def _dotdot(d: Path) -> list[str]:
    p = _pair(d)
    (d / "sub").mkdir()
    return _check(d, "--junit", str(d / "sub" / ".." / "A.vert"), pair=p)


def _onto_bindings(d: Path) -> list[str]:
    b = d / "bindings.toml"
    b.write_text("[bindings]\nmodel = 'model'\n")
    _keep(d, b)
    return _check(d, "--bindings", str(b), "--junit", str(b))


def _onto_suite(name: str, option: str) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        suite = _suite_copy(d)
        return _check(d, "--suite", str(suite), option, str(suite.parent / name))

    return argv


def _into_submission(option: str, rel: str) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        f = _folder(d)
        return ["check", str(f), option, str(f / rel)]

    return argv


def _report_over_pair(d: Path) -> list[str]:
    rep = d / "rep"
    rep.mkdir()
    (rep / ".shader-harness-report").write_text("")  # an earlier report: replaced whole on a re-run
    p = _pair(d, rep)
    _keep(d, rep)
    return _check(d, "--report", str(rep), pair=p)


def _into_include(d: Path) -> list[str]:
    inc = d / "framework"
    inc.mkdir()
    (inc / "common.glsl").write_text("// shared\n")
    _keep(d, inc, inc / "common.glsl")
    return _check(d, "--include-dir", str(inc), "--junit", str(inc / "junit.xml"))


def _same_file_twice(d: Path) -> list[str]:
    return _check(d, "--junit", str(d / "out.xml"), "--gradescope", str(d / "out.xml"))


def _not_started(d: Path, proc: object) -> None:
    """The --gradescope file passed its checks, so the student's results.json says the check
    could not start (and why), as for every usage error after it: never a score."""
    doc = json.loads((d / "out.xml").read_text(encoding="utf-8"))
    assert doc["score"] == 0 and "could not start" in doc["output"] and "--junit" in doc["output"], doc


def _inside_report(d: Path) -> list[str]:
    return _check(d, "--report", str(d / "rep"), "--junit", str(d / "rep" / "junit.xml"))


# ---------------------------------------------------------------- check: outputs that are not files


def _onto_special(make: Callable[[Path], Path], option: str) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        return _check(d, option, str(make(d)))

    return argv


def _kernel(option: str, where: str) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        return _check(d, option, where)

    return argv


# ---------------------------------------------------------------- check: parents made, a full disk


def _deep(d: Path) -> list[str]:
    return _check(
        d,
        "--report",
        str(d / "a" / "b" / "c"),
        "--junit",
        str(d / "j" / "k" / "junit.xml"),
        "--gradescope",
        str(d / "g" / "h" / "results.json"),
    )


def _deep_written(d: Path, proc: object) -> None:
    assert (d / "a" / "b" / "c" / "index.html").is_file()
    assert "<testsuites" in (d / "j" / "k" / "junit.xml").read_text(encoding="utf-8")
    doc = json.loads((d / "g" / "h" / "results.json").read_text(encoding="utf-8"))
    assert doc["score"] == 20 and "autograder failed" not in json.dumps(doc).lower()


_FULL = "full"  # the tmpfs mount point inside the test folder
_NS: list[list[str]] = []  # how to get a private mount namespace here, found once


def _namespace() -> list[str] | None:
    """``unshare`` arguments that give a private mount namespace (root: ``-m``; anyone where user
    namespaces are allowed: ``-rm``), or None where neither works."""
    if not _NS:
        for args in (["unshare", "-m", "--propagation", "private"], ["unshare", "-rm"]):
            try:
                ok = subprocess.run([*args, "true"], capture_output=True, timeout=30).returncode == 0
            except (OSError, subprocess.TimeoutExpired):
                ok = False
            if ok:
                _NS.append(args)
                break
        else:
            _NS.append([])
    return _NS[0] or None


# In the namespace: a 64 KiB tmpfs on DIR/full, filled to the last block, then the command; what
# it left on the tmpfs is listed (names, sizes) into DIR/listing.json before the namespace ends.
_ON_FULL_DISK = r"""
set -u
mount -t tmpfs -o size=64k tmpfs "$D/full" || exit 97
head -c 1048576 /dev/zero > "$D/full/fill" 2>/dev/null
"$@"
rc=$?
"$PY" - "$D" <<'EOF'
import json, os, sys
d = sys.argv[1]
found = {}
for root, dirs, files in os.walk(os.path.join(d, "full")):
    for n in dirs + files:
        p = os.path.join(root, n)
        found[os.path.relpath(p, d)] = os.lstat(p).st_size
json.dump(found, open(os.path.join(d, "listing.json"), "w"))
EOF
exit $rc
"""


def _full_disk_run(d: Path, cmd: list[str], env: dict[str, str]):
    ns = _namespace()
    if ns is None:  # neither root nor user namespaces: no tmpfs can be mounted here
        pytest.skip("no private mount namespace (unshare -m or -rm) for a real full tmpfs")
    return subprocess.run(
        [*ns, "sh", "-c", _ON_FULL_DISK, "sh", *cmd],
        cwd=d,
        env={**env, "D": str(d), "PY": sys.executable},
        capture_output=True,
        text=True,
        timeout=300,
    )


def _on_full(*options: str, gradescope_beside: bool = True) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        (d / _FULL).mkdir()
        extra: list[str] = []
        for o in options:
            name = {"--report": "rep", "--junit": "junit.xml", "--gradescope": "results.json"}[o]
            extra += [o, str(d / _FULL / name)]
        if gradescope_beside and "--gradescope" not in options:
            extra += ["--gradescope", str(d / "results.json")]
        return _check(d, *extra)

    return argv


def _full_said(*options: str) -> Callable[[Path, object], None]:
    """Each output on the full tmpfs named as not written, nothing half-written left there, and
    the results.json beside it (where asked) the student's full marks."""

    def verify(d: Path, proc: object) -> None:
        err = proc.stderr
        for o in options:
            assert f"{o} " in err and "not written" in err, err
        assert "no space left on device" in err.lower(), err
        left = json.loads((d / "listing.json").read_text())
        assert set(left) == {"full/fill"}, left  # no temporary or half-written file on the full disk
        beside = d / "results.json"
        if beside.exists():
            doc = json.loads(beside.read_text(encoding="utf-8"))
            assert doc["score"] == 20, doc
        assert "Verdict: PASSED" in proc.stdout, proc.stdout[-500:]

    return verify


# ---------------------------------------------------------------- stdout closed, full, ASCII-only


def _stdout_run(mode: str) -> Callable[[Path, list[str], dict[str, str]], object]:
    def run(d: Path, cmd: list[str], env: dict[str, str]):
        if mode == "closed":
            return subprocess.run(
                ["sh", "-c", 'exec "$@" >&-', "sh", *cmd], cwd=d, env=env, capture_output=True, text=True, timeout=300
            )
        if mode == "full":
            with open("/dev/full", "w") as full:
                p = subprocess.run(cmd, cwd=d, env=env, stdout=full, stderr=subprocess.PIPE, text=True, timeout=300)
            p.stdout = ""
            return p
        return subprocess.run(
            cmd, cwd=d, env={**env, "PYTHONIOENCODING": "ascii"}, capture_output=True, text=True, timeout=300
        )

    return run


def _non_ascii_error(d: Path) -> list[str]:
    """A compile error on a line with non-ASCII characters (a student's German identifier)."""
    frag = REF_FRAG.decode().replace("fragColor = vec4(L_o, 1.0);", "fragColor = vec4(L_o, 1.0) + Größe;", 1)
    assert "Größe" in frag
    (d / "A.vert").write_bytes(REF_VERT)
    (d / "A.frag").write_text(frag, encoding="utf-8")
    return ["check", str(d / "A.vert"), str(d / "A.frag")]


def _failing_pair(d: Path) -> list[str]:
    from hostile_corpus import mutant

    (d / "A.vert").write_bytes(mutant("matrix-order", "vert"))
    (d / "A.frag").write_bytes(mutant("matrix-order", "frag"))
    return ["check", str(d / "A.vert"), str(d / "A.frag")]


def _escaped(d: Path, proc: object) -> None:
    assert "Gr\\xf6\\xdfe" in proc.stdout, proc.stdout[-800:]


def _said_stdout(d: Path, proc: object) -> None:
    assert "standard output could not be written" in proc.stderr, proc.stderr


def _one_student(d: Path) -> Path:
    subs = d / "subs"
    _folder(d, subs, "alice")
    return subs


def _grade_one(d: Path) -> list[str]:
    return ["grade", str(_one_student(d)), "--out", str(d / "out"), "--no-reports"]


def _graded(d: Path, proc: object) -> None:
    assert "alice,passed" in (d / "out" / "results.csv").read_text(encoding="utf-8")


# ---------------------------------------------------------------- grade: --out


def _subs_in_out(name: str) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        out = d / "out"
        subs = out / name
        _folder(d, subs, "alice")
        _folder(d, subs, "123-bob")  # under OUT/.work, a name the scratch cleaner would take for a dead run's
        return ["grade", str(subs), "--out", str(out), "--no-reports"]

    return argv


def _normalized(d: Path) -> list[str]:
    subs = _one_student(d)
    return ["grade", str(subs), "--out", f"{subs}/./x/../out2", "--no-reports"]


def _normalized_ok(d: Path, proc: object) -> None:
    subs = d / "subs"
    assert sorted(os.listdir(subs)) == ["alice", "out2"], os.listdir(subs)  # no phantom student x
    rows = (subs / "out2" / "results.csv").read_text(encoding="utf-8").splitlines()
    assert len(rows) == 2 and rows[1].startswith("alice,passed"), rows


def _out_in_new_entry(d: Path) -> list[str]:
    subs = _one_student(d)
    return ["grade", str(subs), "--out", str(subs / "new" / "out"), "--no-reports"]


def _out_through_link(d: Path) -> list[str]:
    subs = _one_student(d)
    os.symlink(subs / "alice", d / "alice-link")
    return ["grade", str(subs), "--out", str(d / "alice-link" / "graded"), "--no-reports"]


def _out_special(make: Callable[[Path], Path]) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        return ["grade", str(_one_student(d)), "--out", str(make(d)), "--no-reports"]

    return argv


def _out_in_include(d: Path) -> list[str]:
    inc = d / "framework"
    inc.mkdir()
    (inc / "common.glsl").write_text("// shared\n")
    _keep(d, inc)
    return ["grade", str(_one_student(d)), "--include-dir", str(inc), "--out", str(inc / "out"), "--no-reports"]


def _suite_in_out(d: Path) -> list[str]:
    out = d / "out"
    suite = _suite_copy(d, out / "students")
    return ["grade", str(_one_student(d)), "--suite", str(suite), "--out", str(out), "--no-reports"]


def _bindings_in_out(d: Path) -> list[str]:
    out = d / "out"
    out.mkdir()
    b = out / "results.csv"
    b.write_text("[bindings]\nmodel = 'model'\n")
    _keep(d, b)
    return ["grade", str(_one_student(d)), "--bindings", str(b), "--out", str(out), "--no-reports"]


def _out_via_link(d: Path) -> list[str]:
    (d / "real-out").mkdir()
    os.symlink(d / "real-out", d / "out")
    return _grade_one(d)


def _graded_via_link(d: Path, proc: object) -> None:
    assert "alice,passed" in (d / "real-out" / "results.csv").read_text(encoding="utf-8")


NOT_INPUT = "input of this run"

RUNS: list[Run] = [
    # check: an output onto one of the run's inputs
    Run("check --junit onto the vertex shader", _onto_vert("--junit"), (2,), NOT_INPUT, _unchanged),
    Run("check --gradescope onto the vertex shader", _onto_vert("--gradescope"), (2,), NOT_INPUT, _unchanged),
    Run(
        "check --junit onto the fragment shader",
        lambda d: _check(d, "--junit", str(d / "A.frag")),
        (2,),
        NOT_INPUT,
        _unchanged,
    ),
    Run("check x.zip --gradescope x.zip", _zip_onto_itself("--gradescope"), (2,), NOT_INPUT, _unchanged),
    Run("check x.zip --junit x.zip", _zip_onto_itself("--junit"), (2,), NOT_INPUT, _unchanged),
    Run("check x.zip --report x.zip", _zip_onto_itself("--report"), (2,), "--report", _unchanged),
    Run("check --junit a hard link of the fragment shader", _hard_link, (2,), NOT_INPUT, _unchanged),
    Run("check --gradescope a symbolic link to the vertex shader", _sym_link, (2,), "symbolic link", _unchanged),
    Run("check --junit sub/../A.vert", _dotdot, (2,), NOT_INPUT, _unchanged),
    Run("check --junit onto --bindings", _onto_bindings, (2,), NOT_INPUT, _unchanged),
    Run("check --gradescope onto --suite", _onto_suite("task3.toml", "--gradescope"), (2,), NOT_INPUT, _unchanged),
    Run("check --junit onto the suite's rubric", _onto_suite("rubric.toml", "--junit"), (2,), NOT_INPUT, _unchanged),
    Run(
        "check --gradescope onto the suite's catalogue",
        _onto_suite("diagnoses.toml", "--gradescope"),
        (2,),
        NOT_INPUT,
        _unchanged,
    ),
    Run(
        "check --junit inside the submission folder",
        _into_submission("--junit", "junit.xml"),
        (2,),
        "inside",
        _and(_unchanged, _absent("sub/junit.xml")),
    ),
    Run(
        "check --report inside the submission folder",
        _into_submission("--report", "rep"),
        (2,),
        "inside",
        _and(_unchanged, _absent("sub/rep")),
    ),
    Run(
        "check --gradescope onto the submission's own shader",
        _into_submission("--gradescope", "task3.frag"),
        (2,),
        "--gradescope",
        _unchanged,
    ),
    Run("check --report over a folder holding the pair", _report_over_pair, (2,), NOT_INPUT, _unchanged),
    Run(
        "check --junit inside an include folder",
        _into_include,
        (2,),
        "inside",
        _and(_unchanged, _absent("framework/junit.xml")),
    ),
    Run(
        "check --junit and --gradescope on one file",
        _same_file_twice,
        (2,),
        "its own file",
        _and(_unchanged, _not_started),
    ),
    Run(
        "check --junit inside the --report folder",
        _inside_report,
        (2,),
        "--report folder",
        _and(_unchanged, _absent("rep")),
    ),
    # check: outputs that are not regular files
    Run(
        "check --junit /dev/null",
        _onto_special(lambda d: _system(d, "/dev/null"), "--junit"),
        (2,),
        "character device",
        _unchanged,
    ),
    Run(
        "check --gradescope /dev/full",
        _onto_special(lambda d: _system(d, "/dev/full"), "--gradescope"),
        (2,),
        "character device",
        _unchanged,
    ),
    Run("check --junit a device node", _onto_special(_device, "--junit"), (2,), "character device", _unchanged),
    Run(
        "check --gradescope a device node",
        _onto_special(_device, "--gradescope"),
        (2,),
        "character device",
        _unchanged,
    ),
    Run("check --report a device node", _onto_special(_device, "--report"), (2,), "--report", _unchanged),
    Run("check --junit a FIFO", _onto_special(lambda d: _fifo(d / "j.xml"), "--junit"), (2,), "FIFO", _unchanged),
    Run(
        "check --gradescope a FIFO",
        _onto_special(lambda d: _fifo(d / "r.json"), "--gradescope"),
        (2,),
        "FIFO",
        _unchanged,
    ),
    Run("check --junit a socket", _onto_special(lambda d: _socket(d / "s"), "--junit"), (2,), "socket", _unchanged),
    Run("check --report /proc/x", _kernel("--report", "/proc/x"), (2,), "/proc"),
    Run("check --junit under /proc", _kernel("--junit", "/proc/self/harness-junit.xml"), (2,), "/proc"),
    Run("check --gradescope under /sys", _kernel("--gradescope", "/sys/harness.json"), (2,), "/sys"),
    Run("check --report under /sys", _kernel("--report", "/sys/harness-rep"), (2,), "/sys"),
    # check: folders on the way made; a full disk said once, with what was written
    Run("check outputs whose folders do not exist", _deep, (0,), "", _deep_written),
    Run(
        "check --report on a full disk",
        _on_full("--report"),
        (2,),
        "not written",
        _full_said("--report"),
        _full_disk_run,
    ),
    Run(
        "check --junit on a full disk",
        _on_full("--junit"),
        (2,),
        "not written",
        _full_said("--junit"),
        _full_disk_run,
    ),
    Run(
        "check --gradescope on a full disk",
        _on_full("--gradescope"),
        (2,),
        "not written",
        _full_said("--gradescope"),
        _full_disk_run,
    ),
    Run(
        "check every output on a full disk",
        _on_full("--report", "--junit", "--gradescope"),
        (2,),
        "no output file was written",
        _full_said("--report", "--junit", "--gradescope"),
        _full_disk_run,
    ),
    # stdout closed, full, ASCII-only: the exit status is the verdict's
    Run("check, stdout closed", lambda d: _check(d), (0,), "", None, _stdout_run("closed")),
    Run("check --json, stdout closed", lambda d: _check(d, "--json"), (0,), "", None, _stdout_run("closed")),
    Run("check of a failing pair, stdout closed", _failing_pair, (1,), "", None, _stdout_run("closed")),
    Run("check, stdout full", lambda d: _check(d), (0,), "standard output", _said_stdout, _stdout_run("full")),
    Run(
        "check -v --json, stdout full",
        lambda d: _check(d, "-v", "--json"),
        (0,),
        "standard output",
        _said_stdout,
        _stdout_run("full"),
    ),
    Run("check of a failing pair, stdout full", _failing_pair, (1,), "standard output", None, _stdout_run("full")),
    Run("check, stdout ASCII-only", lambda d: _check(d), (0,), "", None, _stdout_run("ascii")),
    Run(
        "check of a non-ASCII compile error, stdout ASCII-only",
        _non_ascii_error,
        (1,),
        "",
        _escaped,
        _stdout_run("ascii"),
    ),
    Run(
        "check --json of a non-ASCII compile error, stdout ASCII-only",
        lambda d: [*_non_ascii_error(d), "--json"],
        (1,),
        "",
        None,
        _stdout_run("ascii"),
    ),
    Run("grade, stdout closed", _grade_one, (0,), "", _graded, _stdout_run("closed")),
    Run("grade, stdout full", _grade_one, (0,), "standard output", _graded, _stdout_run("full")),
    # grade: --out
    *[
        Run(
            f"grade SUBMISSIONS in OUT/{name}",
            _subs_in_out(name),
            (2,),
            "where the harness writes",
            _and(_unchanged, _absent("out/results.sqlite", "out/results.csv")),
        )
        for name in ("students", ".work", "gradescope", "index-assets")
    ],
    Run("grade --out SUBS/./x/../out2", _normalized, (0,), "", _and(_unchanged, _normalized_ok)),
    Run(
        "grade --out in an entry not made yet",
        _out_in_new_entry,
        (2,),
        "inside an entry",
        _and(_unchanged, _absent("subs/new")),
    ),
    Run(
        "grade --out through a link into a student's folder",
        _out_through_link,
        (2,),
        "inside an entry",
        _and(_unchanged, _absent("subs/alice/graded")),
    ),
    Run(
        "grade --out /dev/null",
        _out_special(lambda d: _system(d, "/dev/null")),
        (2,),
        "--out",
        _unchanged,
    ),
    Run("grade --out a FIFO", _out_special(lambda d: _fifo(d / "o")), (2,), "--out", _unchanged),
    Run("grade --out /proc/x", lambda d: ["grade", str(_one_student(d)), "--out", "/proc/x"], (2,), "/proc"),
    Run(
        "grade --out inside an include folder",
        _out_in_include,
        (2,),
        "inside",
        _and(_unchanged, _absent("framework/out")),
    ),
    Run(
        "grade --out holding the suite where it writes",
        _suite_in_out,
        (2,),
        "where the harness writes",
        _and(_unchanged, _absent("out/results.sqlite")),
    ),
    Run(
        "grade --bindings named OUT/results.csv",
        _bindings_in_out,
        (2,),
        "where the harness writes",
        _and(_unchanged, _absent("out/results.sqlite")),
    ),
    Run("grade --out a link to a folder", _out_via_link, (0,), "", _graded_via_link),
]


def _long(where: str) -> Callable[[Path], list[str]]:
    """A command line with a 5000-byte path in one place."""

    def argv(d: Path) -> list[str]:
        vert, frag = d / "A.vert", d / "A.frag"
        vert.write_bytes(REF_VERT)
        frag.write_bytes(REF_FRAG)
        long = str(d / LONG)
        subs = d / "subs"
        (subs / "alice").mkdir(parents=True)
        (subs / "alice" / "task3.vert").write_bytes(REF_VERT)
        (subs / "alice" / "task3.frag").write_bytes(REF_FRAG)
        check = ["check", str(vert), str(frag)]
        grade = ["grade", str(subs), "--out", str(d / "o")]
        return {
            "check VERT": ["check", long, str(frag)],
            "check FRAG": ["check", str(vert), long],
            "check SUBMISSION": ["check", long],
            "check --junit": [*check, "--junit", long],
            "check --gradescope": [*check, "--gradescope", long],
            "check --report": [*check, "--report", long],
            "check --bindings": [*check, "--bindings", long],
            "check --suite": [*check, "--suite", long],
            "check --include-dir": [*check, "--include-dir", long],
            "grade SUBMISSIONS": ["grade", long, "--out", str(d / "o")],
            "grade --out": ["grade", str(subs), "--out", long],
            "grade --bindings": [*grade, "--bindings", long],
            "grade --suite": [*grade, "--suite", long],
            "grade --include-dir": [*grade, "--include-dir", long],
        }[where]

    return argv


_LONG_AT = {
    "check VERT": "too long",
    "check FRAG": "too long",
    "check SUBMISSION": "too long",
    "check --junit": "--junit",
    "check --gradescope": "--gradescope",
    "check --report": "--report",
    "check --bindings": "too long",
    "check --suite": "too long",
    "check --include-dir": "--include-dir",
    "grade SUBMISSIONS": "too long",
    "grade --out": "--out",
    "grade --bindings": "too long",
    "grade --suite": "too long",
    "grade --include-dir": "--include-dir",
}


def _include(kind: str, command: str) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        (d / "A.vert").write_bytes(REF_VERT)
        (d / "A.frag").write_bytes(REF_FRAG)
        (d / "a-file").write_text("x")
        target = str(d / ("missing" if kind == "missing" else "a-file"))
        if command == "check":
            return ["check", str(d / "A.vert"), str(d / "A.frag"), "--include-dir", target]
        (d / "subs" / "alice").mkdir(parents=True)
        return ["grade", str(d / "subs"), "--out", str(d / "o"), "--include-dir", target]

    return argv


USAGE: list[Usage] = [
    *[Usage(f"5000-byte path: {where}", _long(where), fragment) for where, fragment in _LONG_AT.items()],
    Usage("check --include-dir missing", _include("missing", "check"), "--include-dir"),
    Usage("check --include-dir a file", _include("file", "check"), "not a folder"),
    Usage("grade --include-dir missing", _include("missing", "grade"), "--include-dir"),
]
