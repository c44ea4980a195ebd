"""Grading one submission: the task a grading child (or a dask worker) runs.

:func:`grade_task` is a top-level function of plain data (student id, the submission as a path
or as bytes, options) returning a plain dict, so the same task runs in a local child process
or on a dask.distributed worker. It unpacks and discovers the shaders, runs the
:class:`~harness.judge.checker.Checker` (one per process, reused: its GL context and loaded
references survive between submissions) and renders the per-submission report. Isolation
(time and memory limits, crashes) is :mod:`harness.batch.process`'s.
"""

from __future__ import annotations

import importlib
import os
import tempfile
import time
import traceback
from pathlib import Path
from typing import TYPE_CHECKING, Any

from harness.batch.stop import disk_full

if TYPE_CHECKING:
    from harness.submission.source import ShaderSource

DEFAULT_MEMORY_LIMIT = 4 * 2**30  # RLIMIT_AS of a grading child; llvmpipe/LLVM need address space
DEFAULT_CHECKER = "harness.judge.checker:Checker"

_CHECKERS: dict[tuple, Any] = {}
_SUITES: dict[str, Any] = {}


def _suite_path(options: dict[str, Any]) -> str | None:
    """The suite file; a remote worker without it gets the text shipped in the options."""
    path = options.get("suite")
    if path and not os.path.exists(path) and options.get("suite_text"):
        import hashlib

        text = options["suite_text"]
        d = Path(tempfile.gettempdir()) / "harness-suites"
        d.mkdir(exist_ok=True)
        p = d / f"{hashlib.sha256(text.encode()).hexdigest()[:16]}-{Path(path).name}"
        if not p.exists():
            p.write_text(text, encoding="utf-8")
        return str(p)
    return path


def _include_dirs(options: dict[str, Any]) -> tuple[list[str], dict[str, str]]:
    """The include folders; where one is not on this machine (a dask worker), a copy of the
    files shipped with the task. Also each copy's path -> the folder it stands for."""
    import hashlib
    import shutil

    from harness.submission.unpack import write_files

    dirs, stands_for = [], {}
    shipped = options.get("include_files") or []
    for i, d in enumerate(options.get("include_dirs") or []):
        files = shipped[i] if i < len(shipped) else None
        if os.path.isdir(d) or files is None:
            dirs.append(d)
            continue
        h = hashlib.sha256()
        for name in sorted(files):
            h.update(name.encode() + b"\0" + hashlib.sha256(files[name]).digest())
        local = Path(tempfile.gettempdir()) / "harness-includes" / h.hexdigest()[:16] / (Path(d).name or "include")
        if not local.is_dir():
            local.parent.mkdir(parents=True, exist_ok=True)
            tmp = Path(tempfile.mkdtemp(dir=local.parent))
            write_files(files, tmp)
            try:
                os.rename(tmp, local)
            except OSError:  # another task made the same copy first
                shutil.rmtree(tmp, ignore_errors=True)
        dirs.append(str(local))
        stands_for[str(local)] = d
    return dirs, stands_for


def _as_given(text: str, stands_for: dict[str, str]) -> str:
    for local, given in stands_for.items():
        text = text.replace(local, given)
    return text


def _suite(path: str | None):
    from harness.scene.suite import DEFAULT_SUITE, load_suite

    key = str(path or DEFAULT_SUITE)
    if key not in _SUITES:
        _SUITES[key] = load_suite(key)
    return _SUITES[key]


def get_checker(options: dict[str, Any]):
    """The process's Checker for these options (created once, then reused)."""
    spec = options.get("checker") or DEFAULT_CHECKER
    path = _suite_path(options)
    key = (spec, str(path or ""))
    if key not in _CHECKERS:
        module, _, name = spec.partition(":")
        factory = getattr(importlib.import_module(module), name)
        _CHECKERS[key] = factory(_suite(path))
    return _CHECKERS[key]


def release_checkers() -> None:
    """Release the GL context of every Checker this process made (a stand-in may have none)."""
    for checker in _CHECKERS.values():
        ctx = getattr(getattr(checker, "renderer", None), "ctx", None)
        try:
            if ctx is not None:
                ctx.release()
        except Exception:  # leaving anyway: a context that will not release is the driver's to end
            pass
    _CHECKERS.clear()


def suite_info(options: dict[str, Any]) -> dict[str, Any]:
    s = _suite(_suite_path(options))
    return {"name": s.name, "hash": s.content_hash(), "path": str(s.path)}


def verdict(
    status: str,
    kind: str,
    message: str,
    options: dict[str, Any] | None = None,
    file: str | None = None,
    line: int | None = None,
    stage: str | None = None,
    suite: dict[str, Any] | None = None,
) -> dict[str, Any]:
    """A CheckResult document for a submission that was not (fully) checked."""
    from harness import __version__
    from harness.result import CheckResult, ErrorInfo

    if suite is None and options is not None:
        try:
            suite = suite_info(options)
        except Exception:
            suite = {}
    r = CheckResult(
        passed=False,
        status=status,
        harness_version=__version__,
        suite=suite or {},
        errors=[ErrorInfo(kind, message, file, line, stage)],
    )
    return r.to_json()


class _NoPair(Exception):
    """A hand-in with no shader files discovery accepts: graded whole all the same."""


def _pair(
    entry: dict[str, Any], max_source: int, include_dirs: list[str] | None = None
) -> tuple[ShaderSource, ShaderSource, dict[str, str]]:
    """The two files ``harness check VERT FRAG`` names (no discovery), held to the limits
    discovery holds every stage to: size and text; their ``#include`` lines expanded as ``grade``
    expands them (beside the file, then the ``--include-dir`` folders). Returns (vertex,
    fragment, each stage's own text as the student wrote it)."""
    from harness.safefile import open_regular
    from harness.submission.candidates import DiscoveryError, is_binary
    from harness.submission.includes import inline_includes
    from harness.submission.source import ShaderSource, decode

    out = []
    own: dict[str, str] = {}
    for stage in ("vertex", "fragment"):
        path = str(entry[stage])
        with open_regular(path, follow=True) as f:  # never a FIFO: `check` found a regular file
            data = f.read(max_source + 1)
        if len(data) > max_source:
            size = os.path.getsize(path)
            raise DiscoveryError(
                f"the {stage} shader {path} is {size // 1024} KiB ({size} bytes), more than the "
                f"limit of {max_source // 1024} KiB per stage; hand in the shader source only",
                file=path,
                stage=stage,
                reason="source-size",
            )
        if is_binary(data):
            raise DiscoveryError(
                f"the {stage} shader {path} is not text (binary data); hand in the GLSL source file",
                file=path,
                stage=stage,
                reason="binary",
            )
        text = decode(data)
        own[stage] = text
        real = Path(os.path.realpath(path))
        lines, origin = inline_includes(
            text, path, Path(path), real.parent, [Path(d) for d in include_dirs or []], 1, stage, (real,),
            max_source=max_source,
        )  # fmt: skip
        identity = all(o == (path, n + 1) for n, o in enumerate(origin))
        out.append(ShaderSource("\n".join(lines), path, None if identity else origin))
    return out[0], out[1], own


def _materialize(entry: dict[str, Any], dest: Path, limits) -> tuple[Path, list[str]]:
    """Put the submission's files under ``dest``; returns the folder to search and notes."""
    from harness.submission.unpack import (
        UnpackError,
        copy_files,
        extract_zip,
        unpack,
        write_files,
    )

    kind = entry["kind"]
    if kind == "refused":
        raise UnpackError(entry["message"], entry.get("reason", "unsafe"))
    if kind == "path":
        return dest, unpack(entry["path"], dest, limits)
    if kind == "files":
        return dest, copy_files(entry["paths"], dest, limits)
    if kind == "zip-bytes":
        return dest, extract_zip(entry["data"], dest, limits)
    if kind == "file-bytes":
        return dest, write_files(entry["files"], dest, limits)
    raise ValueError(f"unknown submission entry kind {kind!r}")


def read_tree(root: Path) -> dict[str, bytes]:
    """A folder's files as {relative path: bytes} (links skipped), to send where the disk is not shared."""
    out = {}
    for p in sorted(root.rglob("*")):
        if p.is_file() and not p.is_symlink():
            out[p.relative_to(root).as_posix()] = p.read_bytes()
    return out


def grade_task(student: str, entry: dict[str, Any], options: dict[str, Any]) -> dict[str, Any]:
    """Grade one submission; a plain dict: result (CheckResult JSON), notes, the report
    (report_dir: a folder under ``options["scratch"]`` for the parent to move into place, or,
    without scratch, as in a dask cluster, report_files: its files' bytes), timings.

    ``entry`` is ``{"kind": "path", "path": ...}`` (ZIP, folder or file), ``{"kind": "files",
    "paths": [...]}``, ``{"kind": "zip-bytes", "data": b"..."}``, ``{"kind": "file-bytes",
    "files": {name: bytes}}``, ``{"kind": "pair", "vertex": path, "fragment": path}`` (exactly
    these two files, no discovery: ``harness check VERT FRAG``) or ``{"kind": "refused",
    "message": ...}``. Options: suite, include_dirs, preference, max_source, limits (dict of
    unpack.Limits), reports, checker, bindings (name -> role, as a bindings file gives them).
    The dict also carries ``sources``: stage -> (path, text) of the student's own files, for
    error excerpts in the terminal. A submission's own failure is in the result; a harness
    failure gives status "error".
    """
    from harness.result import CheckResult, ErrorInfo
    from harness.submission import discovery
    from harness.submission.limits import MAX_SOURCE
    from harness.submission.pairing import DEFAULT_PREFERENCE
    from harness.submission.source import decode
    from harness.submission.unpack import Limits, UnpackError

    t0, cpu0 = time.monotonic(), time.process_time()
    notes: list[str] = []
    report_files: dict[str, bytes] | None = None
    report_dir: str | None = None
    limits = Limits(**options.get("limits", {}))
    full: str | None = None
    with tempfile.TemporaryDirectory(prefix="harness-", dir=options.get("scratch")) as tmp:
        tmp = Path(tmp)
        sources = None
        shown = None
        stands_for: dict[str, str] = {}
        handin_root: Path | None = None  # with a framework: the unpacked hand-in, graded whole
        handin_error = None  # with a framework: why discovery found no pair (the program's may serve)
        result_doc = None
        try:
            if entry["kind"] == "pair":
                include_dirs, stands_for = _include_dirs(options)
                vs, fs, own = _pair(entry, options.get("max_source", MAX_SOURCE), include_dirs)
                for src in (vs, fs):  # messages name the include folder the user gave, not a copy
                    if stands_for and src.line_map:
                        src.line_map = [(_as_given(f, stands_for), n) for f, n in src.line_map]
                sources = {"vertex": vs, "fragment": fs}
                shown = {stage: (src.path, own[stage]) for stage, src in sources.items()}
            else:
                include_dirs, stands_for = _include_dirs(options)
                root, notes = _materialize(entry, tmp / "sub", limits)
                handin_root = root if options.get("framework") else None
                try:
                    vs, fs, more = discovery.discover(
                        root,
                        options.get("preference") or DEFAULT_PREFERENCE,
                        include_dirs,
                        options.get("max_source", MAX_SOURCE),
                        notes,
                    )
                except discovery.DiscoveryError as e:
                    if handin_root is None:
                        raise
                    # a hand-in: the program's own compiled shaders may still be graded
                    handin_error = ErrorInfo(
                        "discovery", _as_given(str(e), stands_for), e.file and _as_given(e.file, stands_for),
                        e.line, e.stage,
                    )  # fmt: skip
                    raise _NoPair() from None
                for src in (vs, fs):  # messages name the include folder the user gave, not a copy
                    if stands_for and src.line_map:
                        src.line_map = [(_as_given(f, stands_for), n) for f, n in src.line_map]
                notes += more
                sources = {"vertex": vs, "fragment": fs}
                shown = {}  # the student's own files, whose lines the errors name
                for stage, src in sources.items():
                    try:
                        shown[stage] = (src.path, decode((root / src.path).read_bytes()[:400_000]))
                    except OSError:
                        shown[stage] = (src.path, src.text)
        except _NoPair:
            pass
        except UnpackError as e:
            said = str(e) if e.reason == "unreadable" else f"the submission cannot be unpacked: {e}"
            result_doc = verdict("failed", "discovery", said, options)
        except discovery.DiscoveryError as e:
            result_doc = verdict(
                "failed",
                "discovery",
                _as_given(str(e), stands_for),
                options,
                e.file and _as_given(e.file, stands_for),
                e.line,
                e.stage,
            )
        except MemoryError:
            raise
        except Exception as e:  # the harness's fault, never the student's
            result_doc = verdict(
                "error",
                "harness",
                f"unpacking or discovery failed inside the harness: {type(e).__name__}: {e}",
                options,
            )
            notes.append(traceback.format_exc())
            if disk_full(e):  # the batch stops: this row is not stored (harness.batch.stop)
                full = f"unpacking {student}'s submission in the scratch folder"
        t_disc = time.monotonic() - t0
        result = None
        if handin_root is not None and result_doc is None:
            try:
                from harness.batch.handin import grade_handin

                checker = get_checker(options)
                result = grade_handin(checker, handin_root, sources, shown, handin_error, tmp / "host", options)
                if notes:
                    result.interpretation["submission"] = "; ".join(notes)
                result_doc = result.to_json()
            except MemoryError:
                raise
            except Exception as e:
                result_doc = verdict(
                    "error",
                    "harness",
                    f"grading the hand-in failed inside the harness (not the student's fault): {type(e).__name__}: {e}",
                    options,
                )
                notes.append(traceback.format_exc())
                result = None
        elif sources is not None:
            try:
                checker = get_checker(options)
                result = checker.check(
                    sources["vertex"],
                    sources["fragment"],
                    options.get("bindings"),
                    keep_images=bool(options.get("reports", True)),
                    **({"class_bindings": True} if options.get("class_bindings") else {}),
                )
                for n in notes:
                    if n.startswith(("vertex shader:", "fragment shader:")):
                        stage, _, text = n.partition(":")
                        result.interpretation[stage] = text.strip()
                other = [n for n in notes if not n.startswith(("vertex shader:", "fragment shader:"))]
                if other:
                    result.interpretation["submission"] = "; ".join(other)
                result_doc = result.to_json()
                if result.interpretation.get("version"):  # the #version supplied: in text too, as in JSON and HTML
                    notes.append(result.interpretation["version"])
            except MemoryError:
                raise
            except Exception as e:
                result_doc = verdict(
                    "error",
                    "harness",
                    f"the checker failed (not the submission's fault): {type(e).__name__}: {e}",
                    options,
                )
                notes.append(traceback.format_exc())
                result = None
        t_check = time.monotonic() - t0 - t_disc
        report_name = None
        if options.get("reports", True):
            try:
                from harness.report.html import write_submission_report

                scratch = options.get("scratch")  # beside the parent: the folder is handed over
                rdir = (Path(tempfile.mkdtemp(prefix="report-", dir=scratch)) if scratch else tmp) / "report"
                obj = result if result is not None else CheckResult.from_json(result_doc)
                path = write_submission_report(obj, rdir, sources=shown, title=student)
                if scratch:
                    report_dir = str(rdir)
                else:
                    report_files = read_tree(rdir)
                report_name = Path(path).relative_to(rdir).as_posix() if path else None
            except MemoryError:
                raise
            except Exception as e:
                notes.append(f"report failed: {type(e).__name__}: {e}")
                report_files = None
                if disk_full(e):
                    full = f"{student}'s report in the scratch folder"
    timings = {
        "discovery_s": round(t_disc, 4),
        "check_s": round(t_check, 4),
        "total_s": round(time.monotonic() - t0, 4),
        "cpu_s": round(time.process_time() - cpu0, 4),  # the worker's, llvmpipe's threads included
        "pid": os.getpid(),
        "maxrss_kb": _maxrss_kb(),
    }
    return {
        "student": student,
        "result": result_doc,
        "sources": shown,
        "notes": notes,
        "report_files": report_files,
        "report_dir": report_dir,
        "report_name": report_name,
        "timings": timings,
        "disk_full": full,  # what could not be written for want of space, or None
    }


def _maxrss_kb() -> int | None:
    """This process's peak resident memory so far (KiB), for the batch store's timings."""
    try:
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    except (ImportError, OSError):
        return None
