"""Hostile inputs of issue 24 (items 4 and 5): option files that are not regular files, huge or
nested past reason; limits outside their range; cache files replaced by FIFOs, garbage,
truncated, too large; a full or read-only cache; no EGL device; a hand-in that cannot be read.

``USAGE``: exit 2 naming the file or option and what to do, before anything is graded.
``RUNS``: whole command lines; a damaged or full cache must give the same result as a good one
(``verify``), a machine without EGL one line saying what to install (exit 3, "not your fault").
"""

from __future__ import annotations

import atexit
import json
import os
import shutil
import socket
import subprocess
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path

import pytest
from hostile_corpus import REF_ARGS, REF_FRAG, REF_VERT, SHADERS, SUITE, Run, Usage, course_zip

EXAMPLES = SHADERS / "examples"
UNEXPLAINED = [str(SHADERS / "mutants" / "unexplained" / f"task3.{s}") for s in ("vert", "frag")]


# ---------------------------------------------------------------- option files
def _special(d: Path, name: str, kind: str) -> Path:
    """``d/name`` as a FIFO, a socket, a link to /dev/zero, a folder, a link loop, a huge file."""
    p = d / name
    if kind == "fifo":
        os.mkfifo(p)
    elif kind == "socket":
        s = socket.socket(socket.AF_UNIX)
        s.bind(str(p))
        s.close()
    elif kind == "zero":
        os.symlink("/dev/zero", p)
    elif kind == "folder":
        p.mkdir()
    elif kind == "loop":
        os.symlink(p.name, p)
    elif kind == "huge":  # a comment line repeated past every cap (2 MiB)
        p.write_bytes(b"# " + b"x" * 98 + b"\n" + (b"#" + b"x" * 99 + b"\n") * 20_000)
    else:
        raise ValueError(kind)
    return p


def _bindings_special(kind: str, command: str = "check") -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        p = _special(d, "bindings.toml", kind)
        return [*_command(command, d), "--bindings", str(p)]

    return argv


def _bindings_text(data: bytes, command: str = "check") -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        (d / "bindings.toml").write_bytes(data)
        return [*_command(command, d), "--bindings", str(d / "bindings.toml")]

    return argv


def _command(command: str, d: Path) -> list[str]:
    if command == "check":
        return ["check", *REF_ARGS]
    return ["grade", str(EXAMPLES), "--out", str(d / "o")]


def _suite_files(d: Path, suite: bytes | None = None) -> Path:
    for name in ("task3.toml", "rubric.toml", "diagnoses.toml"):
        (d / name).write_bytes((SUITE.parent / name).read_bytes())
    if suite is not None:
        (d / "task3.toml").write_bytes(suite)
    return d / "task3.toml"


def _suite_special(kind: str, command: str = "check") -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        p = _special(d, "task3.toml", kind)
        return [*_command(command, d), "--suite", str(p)]

    return argv


def _suite_text(edit: Callable[[bytes], bytes], command: str = "check") -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        p = _suite_files(d, edit(SUITE.read_bytes()))
        return [*_command(command, d), "--suite", str(p)]

    return argv


def _rubric_special(kind: str, command: str = "check") -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        p = _suite_files(d)
        (d / "rubric.toml").unlink()
        _special(d, "rubric.toml", kind)
        return [*_command(command, d), "--suite", str(p)]

    return argv


def _rubric_text(data: bytes) -> Callable[[Path], list[str]]:
    def argv(d: Path) -> list[str]:
        p = _suite_files(d)
        (d / "rubric.toml").write_bytes(data)
        return ["check", *REF_ARGS, "--suite", str(p)]

    return argv


DEEP_KEY = b"[bindings]\n" + b".".join([b"a"] * 5000) + b" = 'model'\n"
NESTED_ARRAYS = b"[bindings]\nx = " + b"[" * 3000 + b"]" * 3000 + b"\n"
NESTED_TABLES = b"[bindings]\nx = " + b"{a = " * 3000 + b"1" + b"}" * 3000 + b"\n"


def _suite_with_line(line: bytes) -> Callable[[bytes], bytes]:
    return lambda text: line + b"\n" + text  # a top-level key


USAGE: list[Usage] = [
    # --bindings that is not a regular file, or not a bindings file at all
    Usage("bindings FIFO", _bindings_special("fifo"), "is a FIFO"),
    Usage("grade bindings FIFO", _bindings_special("fifo", "grade"), "is a FIFO"),
    Usage("bindings socket", _bindings_special("socket"), "is a socket"),
    Usage("bindings /dev/zero", lambda d: ["check", *REF_ARGS, "--bindings", "/dev/zero"], "character device"),
    Usage("bindings link to /dev/zero", _bindings_special("zero"), "character device"),
    Usage("bindings /dev/null", lambda d: ["check", *REF_ARGS, "--bindings", "/dev/null"], "character device"),
    Usage("bindings link loop", _bindings_special("loop"), "bindings file"),
    Usage("bindings 2 MiB", _bindings_special("huge"), "64 KiB"),
    Usage("bindings 5000-deep dotted key", _bindings_text(DEEP_KEY), "dots on one line"),
    Usage("grade bindings 5000-deep dotted key", _bindings_text(DEEP_KEY, "grade"), "dots on one line"),
    Usage(
        "bindings 200-deep dotted key",
        _bindings_text(b"[bindings]\n" + b".".join([b"a"] * 200) + b" = 'model'\n"),
        "dotted parts",
    ),
    Usage("bindings 3000 nested arrays", _bindings_text(NESTED_ARRAYS), "nested too deeply"),
    Usage("bindings 3000 nested inline tables", _bindings_text(NESTED_TABLES), "nested too deeply"),
    Usage("bindings 3000-deep table header", _bindings_text(b"[" + b".".join([b"b"] * 3000) + b"]\n"), "dots"),
    Usage("bindings key with a BEL", _bindings_text(b'[bindings]\n"a\\u0007b" = "model"\n'), "not a GLSL name"),
    Usage("bindings key with a newline", _bindings_text(b'[bindings]\n"a\\nb" = "model"\n'), "not a GLSL name"),
    Usage("bindings key with an ESC", _bindings_text(b'[bindings]\n"\\u001b[2J" = "model"\n'), "not a GLSL name"),
    Usage("bindings empty key", _bindings_text(b'[bindings]\n"" = "model"\n'), "not a GLSL name"),
    Usage("bindings key of 300 characters", _bindings_text(b"[bindings]\n" + b"u" * 300 + b" = 'model'\n"), "256"),
    Usage("bindings value an array", _bindings_text(b"[bindings]\nmodel = ['model']\n"), "must be a string"),
    Usage("bindings value a date", _bindings_text(b"[bindings]\nmodel = 1979-05-27\n"), "must be a string"),
    Usage("bindings value a boolean", _bindings_text(b"[bindings]\nmodel = true\n"), "must be a string"),
    Usage("bindings value an inline table", _bindings_text(b"[bindings]\nm = { x = 1 }\n"), "must be a string"),
    Usage("bindings table of arrays", _bindings_text(b"[[bindings]]\nmodel = 'model'\n"), "[bindings]"),
    Usage("bindings NUL byte", _bindings_text(b"[bindings]\nmodel = 'model'\0\n"), "not valid TOML"),
    # --suite and the rubric beside it
    Usage("suite FIFO", _suite_special("fifo"), "is a FIFO"),
    Usage("grade suite FIFO", _suite_special("fifo", "grade"), "is a FIFO"),
    Usage("suite socket", _suite_special("socket"), "is a socket"),
    Usage("suite /dev/zero", lambda d: ["check", *REF_ARGS, "--suite", "/dev/zero"], "character device"),
    Usage("grade suite /dev/zero", lambda d: [*_command("grade", d), "--suite", "/dev/zero"], "character device"),
    Usage("suite link to /dev/zero", _suite_special("zero"), "character device"),
    Usage("suite 2 MiB", _suite_special("huge"), "1 MiB"),
    Usage("suite 5000-deep dotted key", _suite_text(_suite_with_line(b".".join([b"k"] * 5000) + b" = 1")), "dots"),
    Usage("suite nested arrays", _suite_text(_suite_with_line(b"x = " + b"[" * 3000 + b"]" * 3000)), "too deeply"),
    Usage("suite key with an ESC", _suite_text(_suite_with_line(b'"\\u001b[2Jx" = 1')), "unknown key"),
    Usage("rubric FIFO", _rubric_special("fifo"), "is a FIFO"),
    Usage("grade rubric FIFO", _rubric_special("fifo", "grade"), "is a FIFO"),
    Usage("rubric link to /dev/zero", _rubric_special("zero"), "character device"),
    Usage("rubric folder", _rubric_special("folder"), "is a folder"),
    Usage("rubric 2 MiB", _rubric_special("huge"), "1 MiB"),
    Usage("rubric nested arrays", _rubric_text(b"x = " + b"[" * 3000 + b"]" * 3000 + b"\n"), "too deeply"),
    Usage("rubric 5000-deep dotted key", _rubric_text(b".".join([b"r"] * 5000) + b" = 1\n"), "dots"),
    # limits outside their range
    *[
        Usage(f"--memory-limit {v}", lambda d, v=v: ["check", *REF_ARGS, "--memory-limit", v], frag)
        for v, frag in (
            ("0.0001", "at least 1.5 GiB"),
            ("0.3", "at least 1.5 GiB"),
            ("1.4", "at least 1.5 GiB"),
            ("1025", "at most 1024 GiB"),
            ("4096", "not MiB or bytes"),
            ("1e12", "at most 1024 GiB"),
            ("1e300", "at most 1024 GiB"),
            ("inf", "positive"),
            ("-4", "positive"),
        )
    ],
    Usage(
        "grade --memory-limit 1e300",
        lambda d: [*_command("grade", d), "--memory-limit", "1e300"],
        "at most 1024 GiB",
    ),
    Usage("grade --memory-limit 0.3", lambda d: [*_command("grade", d), "--memory-limit", "0.3"], "at least"),
    *[
        Usage(f"--timeout {v}", lambda d, v=v: ["check", *REF_ARGS, f"--timeout={v}"], frag)
        for v, frag in (
            ("0.001", "5 to 3600 seconds"),
            ("4.9", "5 to 3600 seconds"),
            ("3601", "5 to 3600 seconds"),
            ("1e300", "not milliseconds"),
            ("-inf", "positive"),
        )
    ],
    Usage("grade --timeout 1e9", lambda d: [*_command("grade", d), "--timeout", "1e9"], "5 to 3600"),
    *[
        Usage(f"grade --jobs {v}", lambda d, v=v: [*_command("grade", d), "--jobs", v], frag)
        for v, frag in (("100000", "at most"), ("257", "at most"), ("0", "at least 1"), ("-3", "at least 1"))
    ],
]


# ---------------------------------------------------------------- caches
def _normal(doc):
    """A result without what differs between two runs of the same check: the timings."""
    if isinstance(doc, dict):
        return {k: _normal(v) for k, v in doc.items() if k != "timings" and not k.endswith(("seconds", "_s", "_ms"))}
    if isinstance(doc, list):
        return [_normal(v) for v in doc]
    return doc


_WARM: dict[str, tuple[Path, dict]] = {}


def _cache_env(env: dict[str, str], root: Path, no_bundle: bool) -> dict[str, str]:
    env = dict(env, HARNESS_CACHE_DIR=str(root / "refs"), XDG_CACHE_HOME=str(root / "xdg"))
    if no_bundle:
        env["HARNESS_NO_BUNDLE"] = "1"
    else:
        env.pop("HARNESS_NO_BUNDLE", None)
    return env


def _check(args: list[str], env: dict[str, str], cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "harness", "check", *args, "--json"],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def _warm(no_bundle: bool) -> tuple[Path, dict]:
    """A cache filled by one check of the unexplained mutant (references and their packs of
    both sources where the bundle is off, the kept suite, the cross-check note, the image
    diagnosis's lighting bases, the fragment stage's G-buffers), and that check's result;
    made once per session."""
    key = "own" if no_bundle else "bundle"
    if key not in _WARM:
        root = Path(tempfile.mkdtemp(prefix=f"hostile-cache-{key}-"))
        atexit.register(shutil.rmtree, root, True)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        p = _check(UNEXPLAINED, _cache_env(env, root, no_bundle), root)
        assert p.returncode == 1, p.stderr[-2000:]
        kinds = {q.parent.name for q in (root / "refs").rglob("*") if q.is_file()}
        want = {"suites", "surfaces", "diagnosis"} | ({"analytic", "pyrender", "notes"} if no_bundle else set())
        assert want <= kinds, kinds
        _WARM[key] = (root, json.loads(p.stdout))
    return _WARM[key]


def _cache_files(refs: Path) -> list[Path]:
    return sorted(q for q in refs.rglob("*") if q.is_file() and not q.is_symlink())


def _damage(how: str) -> Callable[[Path], None]:
    def damage(q: Path) -> None:
        data = q.read_bytes()
        if how == "fifo":
            q.unlink()
            os.mkfifo(q)
        elif how == "garbage":
            q.write_bytes(os.urandom(min(len(data), 4096)) * max(1, len(data) // 4096))
        elif how == "truncated":
            q.write_bytes(data[: len(data) // 2])
        elif how == "empty":
            q.write_bytes(b"")
        elif how == "zero":
            q.unlink()
            os.symlink("/dev/zero", q)
        elif how == "folder":
            q.unlink()
            q.mkdir()
        elif how == "huge":  # sparse: no disk used, but over every cap
            with q.open("r+b") as f:
                f.truncate(300 * 2**20)
        elif how == "flipped":
            b = bytearray(data)
            for i in range(0, len(b), 97):
                b[i] ^= 0x55
            q.write_bytes(bytes(b))
        else:
            raise ValueError(how)

    return damage


def _damaged_cache_run(how: str, no_bundle: bool) -> Run:
    """Every file of a warm cache damaged ``how``: the same result as with the good cache."""

    def argv(d: Path) -> list[str]:
        root, _ = _warm(no_bundle)
        shutil.copytree(root / "refs", d / "cache" / "refs", symlinks=True)
        files = _cache_files(d / "cache" / "refs")
        assert len(files) >= (100 if no_bundle else 30), len(files)  # 119 and 36 files
        for q in files:
            _damage(how)(q)
        return list(UNEXPLAINED)

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        return _check(UNEXPLAINED, _cache_env(env, d / "cache", no_bundle), d)

    def verify(d: Path, p) -> None:
        assert _normal(json.loads(p.stdout)) == _normal(_warm(no_bundle)[1]), p.stdout[:2000]

    kind = "own references" if no_bundle else "the bundle's suite"
    return Run(f"every cache file {how} ({kind})", argv, (1,), verify=verify, run=run)


def _mount_tmpfs(folder: Path, options: str = "size=64k") -> None:
    folder.mkdir(parents=True, exist_ok=True)
    p = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(folder)], capture_output=True, text=True)
    if p.returncode != 0:
        pytest.skip(f"a full cache needs a small tmpfs, and mount says: {p.stderr.strip()}")


def _umount(folder: Path) -> None:
    subprocess.run(["umount", "-l", str(folder)], capture_output=True)


def _fill(folder: Path) -> None:
    """Nothing more fits in ``folder``'s file system."""
    fd = os.open(folder / "filler", os.O_WRONLY | os.O_CREAT, 0o644)
    try:
        while os.write(fd, b"\0" * 4096):
            pass
    except OSError:
        pass
    finally:
        os.close(fd)
    assert os.statvfs(folder).f_bavail == 0


def _full_cache_run(name: str, where: str, no_bundle: bool, args: list[str], filled: bool = False) -> Run:
    """The cache (``where``: refs, xdg or both) on a 64 KiB tmpfs (``filled``: already full): the
    same result as with a good cache, exit 1 for the unexplained mutant, 0 for the reference."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        _, good = _warm(no_bundle) if args == UNEXPLAINED else (None, None)
        full = d / "full"
        _mount_tmpfs(full, "size=64k" if where != "ro" else "size=64k,ro")
        try:
            if filled:
                _fill(full)
            cache = d / "cache"
            cache.mkdir()
            env = _cache_env(env, cache, no_bundle)
            if where in ("refs", "both", "ro"):
                env["HARNESS_CACHE_DIR"] = str(full / "refs")
            if where in ("xdg", "both"):
                env["XDG_CACHE_HOME"] = str(full / "xdg")
            p = _check(args, env, d)
            p.good = good
            return p
        finally:
            _umount(full)

    def verify(d: Path, p) -> None:
        doc = json.loads(p.stdout)
        if p.good is not None:
            assert _normal(doc) == _normal(p.good), p.stdout[:2000]
        else:
            assert doc["status"] == "passed" and doc["score"] == doc["max_score"], p.stdout[:2000]

    return Run(name, lambda d: list(args), (1,) if args == UNEXPLAINED else (0,), verify=verify, run=run)


def _cache_not_a_folder(kind: str) -> Run:
    def run(d: Path, cmd: list[str], env: dict[str, str]):
        _, good = _warm(False)
        target = "/dev/null" if kind == "device" else str(d / "a-file")
        if kind == "file":
            (d / "a-file").write_text("not a folder")
        p = _check(UNEXPLAINED, dict(_cache_env(env, d, False), HARNESS_CACHE_DIR=target), d)
        p.good = good
        return p

    def verify(d: Path, p) -> None:
        assert _normal(json.loads(p.stdout)) == _normal(p.good), p.stdout[:2000]

    return Run(f"HARNESS_CACHE_DIR is {kind}", lambda d: list(UNEXPLAINED), (1,), verify=verify, run=run)


def _grade_full_cache() -> Run:
    """A class graded with its cache on a full disk: the same rows as with a good one."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        subs = d / "subs"
        subs.mkdir()
        (subs / "good.zip").write_bytes(course_zip())
        for s in ("vert", "frag"):
            (subs / f"mutant.{s}").write_bytes(Path(UNEXPLAINED[0 if s == "vert" else 1]).read_bytes())
        base = [sys.executable, "-m", "harness", "grade", str(subs), "--no-reports", "--jobs", "1"]
        good = subprocess.run(
            [*base, "--out", str(d / "good")],
            env=_cache_env(env, d / "cache", False),
            capture_output=True,
            text=True,
            timeout=300,
        )
        assert good.returncode == 1, good.stderr[-2000:]
        full = d / "full"
        _mount_tmpfs(full)
        try:
            e = dict(_cache_env(env, d / "cache2", False), HARNESS_CACHE_DIR=str(full / "refs"))
            e["XDG_CACHE_HOME"] = str(full / "xdg")
            return subprocess.run([*base, "--out", str(d / "o")], env=e, capture_output=True, text=True, timeout=300)
        finally:
            _umount(full)

    def verify(d: Path, p) -> None:
        def rows(out: Path) -> list[dict]:
            import csv

            with (out / "results.csv").open(encoding="utf-8", newline="") as f:
                return [{k: v for k, v in r.items() if k != "source"} for r in csv.DictReader(f)]

        assert rows(d / "o") == rows(d / "good")
        assert {r["status"] for r in rows(d / "o")} == {"passed", "failed"}

    return Run("grade with its cache on a full disk", lambda d: [], (1,), verify=verify, run=run)


# ---------------------------------------------------------------- no EGL device
def _no_gl(variable: str, value: str | None, command: str = "check") -> Run:
    """EGL finds no device: one line saying what to install, exit 3, every output "not your fault"."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        (d / "empty").mkdir(exist_ok=True)
        env = dict(env, **{variable: value or str(d / "empty")})
        return subprocess.run(cmd, cwd=d, env=env, capture_output=True, text=True, timeout=300)

    def argv(d: Path) -> list[str]:
        if command == "check":
            return ["check", *REF_ARGS, "--gradescope", str(d / "gs.json"), "--junit", str(d / "junit.xml")]
        subs = d / "subs"
        subs.mkdir()
        for n in ("a", "b", "c"):
            (subs / f"{n}.zip").write_bytes(course_zip())
        return ["grade", str(subs), "--out", str(d / "o"), "--no-reports", "--jobs", "1"]

    def verify(d: Path, p) -> None:
        said = p.stdout + p.stderr
        lines = [ln for ln in said.splitlines() if "libegl-mesa0" in ln]
        assert lines and all("libegl1" in ln and "libgl1-mesa-dri" in ln and variable in ln for ln in lines), said
        if command == "check":
            assert "not your fault" in json.loads((d / "gs.json").read_text())["output"]
            assert 'errors="1"' in (d / "junit.xml").read_text()
            assert "HARNESS ERROR" in p.stdout and "not your fault" in p.stdout
        else:
            import csv

            with (d / "o" / "results.csv").open(encoding="utf-8", newline="") as f:
                got = list(csv.DictReader(f))
            assert got and all(r["status"] == "error" and "libegl-mesa0" in r["message"] for r in got), got
            for r in got:
                doc = json.loads((d / "o" / "gradescope" / r["student"] / "results.json").read_text())
                assert "not your fault" in doc["output"]

    fragment = "libegl-mesa0" if command == "grade" else ""
    return Run(
        f"{command} with {variable}={value or 'an empty folder'}",
        argv,
        (3,),
        fragment,
        verify=verify,
        run=run,
    )


# ---------------------------------------------------------------- hand-ins that cannot be read
def _closed(p: Path) -> bool:
    """Whether this process cannot read ``p`` once its permissions are 000 (root reads anyway,
    unless its file-read capabilities are dropped: setpriv, as CI runs these too)."""
    return not os.access(p, os.R_OK)


def _unreadable_handin(kind: str) -> Run:
    def argv(d: Path) -> list[str]:
        sub = d / "alice"
        sub.mkdir()
        (sub / "task3.vert").write_bytes(REF_VERT)
        (sub / "task3.frag").write_bytes(REF_FRAG)
        if kind == "folder":
            (sub / "private").mkdir()
            (sub / "private" / "notes.txt").write_text("x")
            closed = sub / "private"
        elif kind == "file":
            closed = sub / "helper.glsl"
            closed.write_text("// helper\n")
        else:  # a ZIP
            closed = d / "alice.zip"
            closed.write_bytes(course_zip())
        closed.chmod(0)
        return ["check", str(closed if kind == "zip" else sub), "--json", "--junit", str(d / "junit.xml")]

    def verify(d: Path, p) -> None:
        closed = {"folder": d / "alice" / "private", "file": d / "alice" / "helper.glsl", "zip": d / "alice.zip"}[kind]
        doc = json.loads(p.stdout)
        if _closed(closed):
            shown = {"folder": "alice/private", "file": "alice/helper.glsl", "zip": "alice.zip"}[kind]
            assert p.returncode == 1 and doc["status"] == "failed", p.stdout[:1500]
            msg = doc["errors"][0]["message"]
            assert f"{shown} cannot be read" in msg and "harness" not in doc["errors"][0]["kind"], msg
        else:  # root with its capabilities: the files are read, and the pair passes
            assert p.returncode == 0 and doc["status"] == "passed", p.stdout[:1500]
        for q in (d / "alice", closed):
            if q.exists():
                q.chmod(0o755)  # so that pytest can remove it

    return Run(f"check of a hand-in with an unreadable {kind}", argv, (0, 1), verify=verify)


def _unreadable_class() -> Run:
    def argv(d: Path) -> list[str]:
        subs = d / "subs"
        for name, closed in (("alice", "private"), ("bob", "helper.glsl")):
            (subs / name).mkdir(parents=True)
            (subs / name / "task3.vert").write_bytes(REF_VERT)
            (subs / name / "task3.frag").write_bytes(REF_FRAG)
            q = subs / name / closed
            q.mkdir() if "." not in closed else q.write_text("// x\n")
            q.chmod(0)
        return ["grade", str(subs), "--out", str(d / "o"), "--no-reports"]

    def verify(d: Path, p) -> None:
        import csv

        with (d / "o" / "results.csv").open(encoding="utf-8", newline="") as f:
            got = {r["student"]: r for r in csv.DictReader(f)}
        for name, closed in (("alice", "private"), ("bob", "helper.glsl")):
            q = d / "subs" / name / closed
            if _closed(q):
                assert got[name]["status"] == "failed" and f"{name}/{closed} cannot be read" in got[name]["message"]
            else:
                assert got[name]["status"] == "passed", got[name]
            q.chmod(0o755)

    return Run("grade of hand-ins with an unreadable folder and file", argv, (0, 1), verify=verify)


# ---------------------------------------------------------------- limits at their range
def _limit_ok(option: str, value: str, exits: tuple[int, ...] = (0,)) -> Run:
    def verify(d: Path, p) -> None:
        assert option not in p.stderr, p.stderr[-1500:]
        assert json.loads(p.stdout)["status"] in ("passed", "timeout")

    return Run(
        f"{option} {value} is taken", lambda d: ["check", *REF_ARGS, option, value, "--json"], exits, verify=verify
    )


RUNS: list[Run] = [
    *[_damaged_cache_run(how, True) for how in ("fifo", "garbage", "truncated", "empty", "zero", "folder", "huge")],
    *[_damaged_cache_run(how, False) for how in ("fifo", "flipped")],
    _full_cache_run("cache on a full disk (own references)", "refs", True, UNEXPLAINED),
    _full_cache_run("cache on a disk already full (own references)", "refs", True, UNEXPLAINED, filled=True),
    _full_cache_run("user cache and Mesa's on a full disk", "both", False, UNEXPLAINED),
    _full_cache_run("user cache and Mesa's on a disk already full", "both", False, REF_ARGS, filled=True),
    _full_cache_run("Mesa's cache on a full disk", "xdg", True, REF_ARGS),
    _full_cache_run("cache on a read-only file system", "ro", True, UNEXPLAINED),
    _cache_not_a_folder("file"),
    _cache_not_a_folder("device"),
    _grade_full_cache(),
    _no_gl("__EGL_VENDOR_LIBRARY_DIRS", None),
    _no_gl("__EGL_VENDOR_LIBRARY_FILENAMES", "/nonexistent"),
    _no_gl("LIBGL_DRIVERS_PATH", "/nonexistent"),
    _no_gl("GALLIUM_DRIVER", "nonexistent"),
    _no_gl("__EGL_VENDOR_LIBRARY_DIRS", None, "grade"),
    _unreadable_handin("folder"),
    _unreadable_handin("file"),
    _unreadable_handin("zip"),
    _unreadable_class(),
    _limit_ok("--memory-limit", "1.5"),
    _limit_ok("--memory-limit", "1024"),
    _limit_ok("--timeout", "3600"),
    _limit_ok("--timeout", "5", (0, 1)),
]

# names must be unique (they are the tests' ids)
assert len({r.name for r in RUNS}) == len(RUNS), sorted(r.name for r in RUNS)
assert len({u.name for u in USAGE}) == len(USAGE)
