"""Hostile command lines of the classes the red team found (tests/hostile_redteam.py), one of
each option or command where the red team tried one:

* every option or argument that names something, given empty (``--x ''`` and ``--x=``): exit 2
  naming it, never taken as "not given" (harness.errors.given, the one argparse ``type=``);
* every command from a working folder removed since it started: absolute paths work, a
  relative output is one usage message (harness.errors.working_folder), never a traceback;
* an output folder whose scratch folder, or the folder itself, the user may not write;
* render and reference onto a full disk in every image format (a real 64 KiB tmpfs in a private
  mount namespace): "no space left on DIR", exit 3, nothing left there (OpenImageIO's PNG
  writer said nothing and left a 0-byte file);
* Ctrl-C (a real SIGINT, sent by the process to itself as a module starts importing) before a
  command installs its own handler: one line, exit 130, no traceback.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from hostile_corpus import REF_FRAG, REF_VERT, Run, Usage


def _pair(d: Path) -> list[str]:
    (d / "task3.vert").write_bytes(REF_VERT)
    (d / "task3.frag").write_bytes(REF_FRAG)
    return [str(d / "task3.vert"), str(d / "task3.frag")]


def _subs(d: Path) -> Path:
    (d / "subs" / "st0").mkdir(parents=True, exist_ok=True)
    _pair(d / "subs" / "st0")
    return d / "subs"


def _check(*extra: str):
    return lambda d: ["check", *_pair(d), *extra]


def _grade(*extra: str):
    return lambda d: ["grade", str(_subs(d)), "--out", str(d / "o"), "--no-reports", *extra]


def _render(*extra: str):
    return lambda d: ["render", *_pair(d), "--case", "cube-basic", "-o", str(d / "o.png"), *extra]


def _reference(*extra: str):
    return lambda d: ["reference", "--case", "cube-basic", "-o", str(d / "o.exr"), *extra]


# ------------------------------------------------------------------ empty values
_EMPTY = [
    ("check", _check, ("--suite", "--bindings", "--prefer", "--include-dir", "--framework")),
    ("grade", _grade, ("--include-dir", "--prefer", "--framework", "--suite")),
    ("render", _render, ("--suite", "--bindings")),
    ("reference", _reference, ("--suite",)),
]

USAGE: list[Usage] = [
    Usage(f"fixcli: {cmd} {opt} ''", make(opt, ""), opt) for cmd, make, options in _EMPTY for opt in options
]
USAGE += [
    Usage("fixcli: check --junit= (empty after =)", _check("--junit="), "--junit"),
    Usage("fixcli: check --report= (empty after =)", _check("--report="), "--report"),
    Usage("fixcli: grade --dask= (empty after =)", _grade("--dask="), "--dask"),
    Usage("fixcli: grade --bindings= (empty after =)", _grade("--bindings="), "--bindings"),
    Usage("fixcli: check an empty shader name", lambda d: ["check", "", _pair(d)[1]], "give a file name"),
    Usage("fixcli: check one empty submission", lambda d: ["check", ""], "give a file name"),
    Usage("fixcli: grade an empty SUBMISSIONS", lambda d: ["grade", "", "--out", str(d / "o")], "SUBMISSIONS"),
    Usage("fixcli: grade --out ''", lambda d: ["grade", str(_subs(d)), "--out", ""], "--out"),
    Usage("fixcli: render -o ''", lambda d: ["render", *_pair(d), "--case", "cube-basic", "-o", ""], "-o"),
    Usage("fixcli: render --case ''", lambda d: ["render", *_pair(d), "--case", "", "-o", str(d / "x.png")], "--case"),
    Usage(
        "fixcli: render an empty VERT",
        lambda d: ["render", "", _pair(d)[1], "--case", "cube-basic", "-o", "x.png"],
        "VERT",
    ),
    Usage("fixcli: reference -o ''", lambda d: ["reference", "--case", "cube-basic", "-o", ""], "-o"),
    Usage("fixcli: reference --case ''", lambda d: ["reference", "--case", "", "-o", str(d / "x.exr")], "--case"),
    Usage("fixcli: scenes --suite ''", lambda d: ["scenes", "--suite", ""], "--suite"),
]


# ------------------------------------------------------------------ a removed working folder
def _in_removed_cwd(d: Path, cmd: list[str], env: dict[str, str]):
    gone = d / "gone"
    gone.mkdir()
    shell = f"cd '{gone}' && rmdir '{gone}' && exec \"$@\""
    return subprocess.run(["bash", "-c", shell, "bash", *cmd], env=env, capture_output=True, text=True, timeout=300)


GONE = "the current folder no longer exists"


def _check_outputs_written(d: Path, p) -> None:
    doc = json.loads((d / "g.json").read_text(encoding="utf-8"))
    assert doc["score"] == 20, doc
    assert (d / "j.xml").is_file() and (d / "rep" / "index.html").is_file()


def _file_written(name: str):
    def verify(d: Path, p) -> None:
        assert (d / name).stat().st_size > 0

    return verify


def _graded(d: Path, p) -> None:
    assert "st0,passed" in (d / "o" / "results.csv").read_text(encoding="utf-8")


def _nothing_written(d: Path, p) -> None:
    assert not (d / "o").exists()


_ABS_OUTPUTS = lambda d: [  # noqa: E731
    "check",
    *_pair(d),
    "--junit",
    str(d / "j.xml"),
    "--report",
    str(d / "rep"),
    "--gradescope",
    str(d / "g.json"),
]

RUNS: list[Run] = [
    Run(
        "fixcli: check, every output absolute, from a removed folder",
        _ABS_OUTPUTS,
        (0,),
        "",
        _check_outputs_written,
        _in_removed_cwd,
    ),
    Run(
        "fixcli: check a submission folder from a removed folder",
        lambda d: ["check", str(_subs(d) / "st0")],
        (0,),
        "",
        None,
        _in_removed_cwd,
    ),
    Run(
        "fixcli: check --junit relative from a removed folder",
        _check("--junit", "j.xml"),
        (2,),
        GONE,
        None,
        _in_removed_cwd,
    ),
    Run(
        "fixcli: check --report relative from a removed folder",
        _check("--report", "rep"),
        (2,),
        GONE,
        None,
        _in_removed_cwd,
    ),
    Run(
        "fixcli: check --suite relative from a removed folder",
        _check("--suite", "s.toml"),
        (2,),
        "",
        None,
        _in_removed_cwd,
    ),
    Run(
        "fixcli: grade --out relative from a removed folder",
        lambda d: ["grade", str(_subs(d)), "--out", "o"],
        (2,),
        GONE,
        _nothing_written,
        _in_removed_cwd,
    ),
    Run("fixcli: grade --jobs 2 from a removed folder", _grade("--jobs", "2"), (0,), "", _graded, _in_removed_cwd),
    Run(
        "fixcli: render -o absolute from a removed folder", _render(), (0,), "", _file_written("o.png"), _in_removed_cwd
    ),
    Run(
        "fixcli: render -o relative from a removed folder",
        lambda d: ["render", *_pair(d), "--case", "cube-basic", "-o", "o.png"],
        (2,),
        GONE,
        None,
        _in_removed_cwd,
    ),
    Run(
        "fixcli: reference -o absolute from a removed folder",
        _reference(),
        (0,),
        "",
        _file_written("o.exr"),
        _in_removed_cwd,
    ),
    Run(
        "fixcli: reference -o relative from a removed folder",
        lambda d: ["reference", "--case", "cube-basic", "-o", "o.exr"],
        (2,),
        GONE,
        None,
        _in_removed_cwd,
    ),
    Run("fixcli: scenes from a removed folder", lambda d: ["scenes"], (0,), "", None, _in_removed_cwd),
]


# ------------------------------------------------------------------ output folders it may not write
NOPRIV = ["setpriv", "--inh-caps=-dac_override,-dac_read_search", "--bounding-set=-dac_override,-dac_read_search"]


def _graded_then(lock: str):
    """A class graded into o/ once, then ``lock`` (o/ itself or o/.work, made afresh) read-only."""

    def argv(d: Path) -> list[str]:
        args = _grade()(d)
        env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
        subprocess.run(
            [sys.executable, "-m", "harness", *args], cwd=d, env=env, capture_output=True, timeout=300, check=True
        )
        (d / lock).mkdir(exist_ok=True)
        os.chmod(d / lock, 0o555)
        return [*args, "--resume"]

    return argv


def _without_dac(lock: str):
    def run(d: Path, cmd: list[str], env: dict[str, str]):
        try:
            return subprocess.run([*NOPRIV, *cmd], cwd=d, env=env, capture_output=True, text=True, timeout=300)
        finally:
            os.chmod(d / lock, 0o755)

    return run


def _store_kept(d: Path, p) -> None:
    assert "st0,passed" in (d / "o" / "results.csv").read_text(encoding="utf-8")


RUNS += [
    Run(
        "fixcli: grade --resume into an output folder it may not write",
        _graded_then("o"),
        (2,),
        "--out",
        _store_kept,
        _without_dac("o"),
    ),
    Run(
        "fixcli: grade into an output folder whose .work it may not write",
        _graded_then("o/.work"),
        (2,),
        "--out",
        _store_kept,
        _without_dac("o/.work"),
    ),
]


# ------------------------------------------------------------------ full disks
_NS: list[list[str]] = []


def _namespace() -> list[str] | None:
    """``unshare`` arguments for a private mount namespace (root: ``-m``; elsewhere ``-rm``)."""
    if not _NS:
        for args in (["unshare", "-m", "--propagation", "private"], ["unshare", "-rm"]):
            try:
                if subprocess.run([*args, "true"], capture_output=True, timeout=30).returncode == 0:
                    _NS.append(args)
                    break
            except (OSError, subprocess.TimeoutExpired):
                pass
        else:
            _NS.append([])
    return _NS[0] or None


# a 64 KiB tmpfs on $D/full filled to the last block, the command, then what it left there
_ON_FULL = r"""
mount -t tmpfs -o size=64k tmpfs "$D/full" || exit 97
head -c 1048576 /dev/zero > "$D/full/fill" 2>/dev/null
"$@"
rc=$?
ls -A "$D/full" > "$D/left.txt"
exit $rc
"""


def _on_full_disk(d: Path, cmd: list[str], env: dict[str, str]):
    ns = _namespace()
    if ns is None:
        pytest.skip("no private mount namespace (unshare -m or -rm) for a real full tmpfs")
    (d / "full").mkdir(exist_ok=True)
    return subprocess.run(
        [*ns, "sh", "-c", _ON_FULL, "sh", *cmd],
        cwd=d,
        env={**env, "D": str(d)},
        capture_output=True,
        text=True,
        timeout=300,
    )


def _only_the_filler(d: Path, p) -> None:
    assert (d / "left.txt").read_text().split() == ["fill"]  # no temporary, empty or half-written image
    assert f"no space left on {d / 'full'}" in p.stderr, p.stderr


def _full(cmd: str, ext: str):
    def argv(d: Path) -> list[str]:
        out = str(d / "full" / f"o{ext}")
        if cmd == "render":
            return ["render", *_pair(d), "--case", "cube-basic", "-o", out]
        return ["reference", "--case", "cube-basic", "-o", out]

    return argv


RUNS += [
    Run(
        f"fixcli: {cmd} -o {ext} on a full disk",
        _full(cmd, ext),
        (3,),
        "no space left on",
        _only_the_filler,
        _on_full_disk,
    )
    for cmd in ("render", "reference")
    for ext in (".png", ".exr", ".tif")
]


# ------------------------------------------------------------------ Ctrl-C before a handler
_SIGINT_AT = r"""
import importlib.abc, os, runpy, signal, sys
AT = sys.argv[1]
class AtImport(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path, target=None):
        if name == AT:
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, AtImport())
sys.argv = ["harness", *sys.argv[2:]]
runpy.run_module("harness", run_name="__main__", alter_sys=True)
"""


def _sigint_at(module: str):
    """A real SIGINT, sent by the harness process to itself as ``module`` starts importing."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        args = cmd[cmd.index("harness") + 1 :]
        return subprocess.run(
            [sys.executable, "-c", _SIGINT_AT, module, *args],
            cwd=d,
            env=env,
            capture_output=True,
            text=True,
            timeout=300,
        )

    return run


def _one_line(d: Path, p) -> None:
    assert len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert not (d / "j.xml").exists()


RUNS += [
    Run(f"fixcli: Ctrl-C {when}", argv, (130,), "interrupted (Ctrl-C)", _one_line, _sigint_at(module))
    for when, module, argv in (
        ("as the package imports", "harness.cli", _check("--junit", "j.xml")),
        ("as check's module imports", "harness.commands.check", _check("--junit", "j.xml")),
        ("while check's parser is built", "harness.batch.options", _check("--junit", "j.xml")),
        ("as check starts its grading child", "harness.batch.process", _check("--junit", "j.xml")),
        ("as grade's module imports", "harness.commands.grade", _grade()),
        ("as render's module imports", "harness.commands.render", _render()),
        ("as render loads the checker", "harness.judge.checker", _render()),
        ("as scenes' module imports", "harness.commands.scenes", lambda d: ["scenes"]),
    )
]
