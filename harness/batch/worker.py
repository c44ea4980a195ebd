"""Grading one submission, and the long-lived child process that does it in isolation.

:func:`grade_task` is the per-submission task: a top-level function of plain data (student
id, the submission as a path or as bytes, options) returning a plain dict, so the same task
runs in a local worker process or on a dask.distributed worker. It unpacks and discovers the
shaders, runs the :class:`~harness.judge.checker.Checker` (one per process, reused: its GL context
and loaded references survive between submissions) and renders the per-submission report.

:class:`WorkerProcess` is the parent's handle on one child (``python -m harness.batch.worker``):
the child sets its own memory limit (RLIMIT_AS) before loading GL, then answers tasks sent
over a pipe. A task that runs past its wall-clock timeout gets the child's whole process
group killed (SIGKILL), a child that dies (driver crash, out of memory) is noticed by its
pipe closing; either way the verdict is ``timeout`` or ``crashed`` with the reason, and a
fresh child is started for the next submission.
"""
from __future__ import annotations

import importlib
import os
import pickle
import select
import signal
import struct
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from pathlib import Path
from typing import Any

DEFAULT_MEMORY_LIMIT = 4 * 2**30  # RLIMIT_AS of a grading child; llvmpipe/LLVM need address space
DEFAULT_CHECKER = "harness.judge.checker:Checker"
_HEADER = struct.Struct("!Q")
_MAX_MESSAGE = 1 << 30

_CHECKERS: dict[tuple, Any] = {}
_SUITES: dict[str, Any] = {}


# ---------------------------------------------------------------- the task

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


def suite_info(options: dict[str, Any]) -> dict[str, Any]:
    s = _suite(_suite_path(options))
    return {"name": s.name, "hash": s.content_hash(), "path": str(s.path)}


def verdict(status: str, kind: str, message: str, options: dict[str, Any] | None = None,
            file: str | None = None, line: int | None = None, stage: str | None = None,
            suite: dict[str, Any] | None = None) -> dict[str, Any]:
    """A CheckResult document for a submission that was not (fully) checked."""
    from harness import __version__
    from harness.result import CheckResult, ErrorInfo

    if suite is None and options is not None:
        try:
            suite = suite_info(options)
        except Exception:
            suite = {}
    r = CheckResult(passed=False, status=status, harness_version=__version__, suite=suite or {},
                    errors=[ErrorInfo(kind, message, file, line, stage)])
    return r.to_json()


def _materialize(entry: dict[str, Any], dest: Path, limits) -> tuple[Path, list[str]]:
    """Put the submission's files under ``dest``; returns the folder to search and notes."""
    from harness.submission.unpack import UnpackError, copy_files, extract_zip, unpack, write_files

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
    "files": {name: bytes}}`` or ``{"kind": "refused", "message": ...}``. Options: suite,
    include_dirs, preference, max_source, limits (dict of unpack.Limits), reports, checker.
    A submission's own failure is in the result; a harness failure gives status "error".
    """
    from harness.result import CheckResult
    from harness.submission import discovery
    from harness.submission.source import decode
    from harness.submission.unpack import Limits, UnpackError

    t0 = time.monotonic()
    notes: list[str] = []
    report_files: dict[str, bytes] | None = None
    report_dir: str | None = None
    limits = Limits(**options.get("limits", {}))
    with tempfile.TemporaryDirectory(prefix="harness-", dir=options.get("scratch")) as tmp:
        tmp = Path(tmp)
        sources = None
        shown = None
        stands_for: dict[str, str] = {}
        try:
            include_dirs, stands_for = _include_dirs(options)
            root, notes = _materialize(entry, tmp / "sub", limits)
            vs, fs, more = discovery.discover(root, options.get("preference") or discovery.DEFAULT_PREFERENCE,
                                              include_dirs, options.get("max_source", discovery.MAX_SOURCE), notes)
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
        except UnpackError as e:
            result_doc = verdict("failed", "discovery", f"the submission cannot be unpacked: {e}", options)
        except discovery.DiscoveryError as e:
            result_doc = verdict("failed", "discovery", _as_given(str(e), stands_for), options,
                                 e.file and _as_given(e.file, stands_for), e.line, e.stage)
        except MemoryError:
            raise
        except Exception as e:  # the harness's fault, never the student's
            result_doc = verdict("error", "harness", f"unpacking or discovery failed inside the harness: "
                                 f"{type(e).__name__}: {e}", options)
            notes.append(traceback.format_exc())
        t_disc = time.monotonic() - t0
        result = None
        if sources is not None:
            try:
                checker = get_checker(options)
                result = checker.check(sources["vertex"], sources["fragment"], None,
                                       keep_images=bool(options.get("reports", True)))
                for n in notes:
                    if n.startswith(("vertex shader:", "fragment shader:")):
                        stage, _, text = n.partition(":")
                        result.interpretation[stage] = text.strip()
                other = [n for n in notes if not n.startswith(("vertex shader:", "fragment shader:"))]
                if other:
                    result.interpretation["submission"] = "; ".join(other)
                result_doc = result.to_json()
            except MemoryError:
                raise
            except Exception as e:
                result_doc = verdict("error", "harness", f"the checker failed (not the submission's fault): "
                                     f"{type(e).__name__}: {e}", options)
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
    timings = {"discovery_s": round(t_disc, 4), "check_s": round(t_check, 4),
               "total_s": round(time.monotonic() - t0, 4), "pid": os.getpid(),
               "maxrss_kb": _maxrss_kb()}
    return {"student": student, "result": result_doc, "notes": notes, "report_files": report_files,
            "report_dir": report_dir, "report_name": report_name, "timings": timings}


def _maxrss_kb() -> int | None:
    """This process's peak resident memory so far (KiB), for the batch store's timings."""
    try:
        import resource

        return int(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
    except (ImportError, OSError):
        return None


# ---------------------------------------------------------------- the child process

def _send(fd: int, obj: Any) -> None:
    data = pickle.dumps(obj, protocol=pickle.HIGHEST_PROTOCOL)
    data = _HEADER.pack(len(data)) + data
    view = memoryview(data)
    while view:
        n = os.write(fd, view)
        view = view[n:]


def _recv_blocking(fd: int) -> Any:
    head = _read_exact(fd, _HEADER.size)
    if head is None:
        return None
    (n,) = _HEADER.unpack(head)
    body = _read_exact(fd, n)
    return None if body is None else pickle.loads(body)


def _read_exact(fd: int, n: int) -> bytes | None:
    buf = bytearray()
    while len(buf) < n:
        chunk = os.read(fd, min(n - len(buf), 1 << 20))
        if not chunk:
            return None
        buf += chunk
    return bytes(buf)


def set_memory_limit(limit: int | None) -> None:
    if not limit:
        return
    import resource

    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard if hard != resource.RLIM_INFINITY else limit))


def _die_with_parent() -> None:
    """Linux: SIGKILL this child when the parent dies (a killed batch leaves no hung shader)."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, signal.SIGKILL, 0, 0, 0)  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    expected = os.environ.get("HARNESS_PARENT_PID")
    if expected and os.getppid() != int(expected):  # the parent died before prctl
        os._exit(1)


def child_main() -> int:
    """``python -m harness.batch.worker``: answer tasks from the parent until told to quit."""
    _die_with_parent()
    out_fd = os.dup(1)
    os.dup2(2, 1)  # stray prints (libraries, drivers) go to stderr, not into the protocol
    sys.stdout = os.fdopen(1, "w", buffering=1)
    in_fd = 0
    init = _recv_blocking(in_fd)
    if not init:
        return 0
    options = init["options"]
    set_memory_limit(options.get("memory_limit", DEFAULT_MEMORY_LIMIT))
    try:
        if options.get("prewarm", True):
            get_checker(options)
        _send(out_fd, {"op": "ready", "pid": os.getpid()})
    except MemoryError:
        _send(out_fd, {"op": "init-error", "error": "out of memory while creating the checker "
                       f"(memory limit {options.get('memory_limit')} bytes)"})
        return 1
    except BaseException:
        _send(out_fd, {"op": "init-error", "error": traceback.format_exc()})
        return 1
    while True:
        msg = _recv_blocking(in_fd)
        if msg is None or msg.get("op") == "quit":
            return 0
        try:
            res = grade_task(msg["student"], msg["entry"], options)
            _send(out_fd, {"op": "result", "data": res})
        except MemoryError:
            _send(out_fd, {"op": "oom"})
            return 1  # the process may be in a bad state: let the parent start a fresh one


class WorkerError(RuntimeError):
    """A worker could not be started: a harness failure (exit 3), not a student's."""


class WorkerProcess:
    """One long-lived grading child, restarted after a timeout or a crash."""

    def __init__(self, options: dict[str, Any], log_path: str | Path | None = None,
                 startup_timeout: float = 300.0, name: str = "worker"):
        self.options = dict(options)
        self.log_path = Path(log_path) if log_path else None
        self.startup_timeout = startup_timeout
        self.name = name
        self.proc: subprocess.Popen | None = None
        self.starts = 0
        self._log = None

    # -- lifecycle
    def start(self) -> None:
        if self.proc is not None and self.proc.poll() is None:
            return
        self.starts += 1
        if self._log is None:
            self._log = open(self.log_path, "ab") if self.log_path else tempfile.TemporaryFile()
        env = dict(os.environ)
        root = str(Path(__file__).resolve().parents[2])
        env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
        env.setdefault("PYOPENGL_PLATFORM", "egl")
        env["HARNESS_PARENT_PID"] = str(os.getpid())
        if self.options.get("scratch"):  # Mesa's shader cache stays inside the output folder too
            env.setdefault("MESA_SHADER_CACHE_DIR", str(Path(self.options["scratch"]) / "mesa-shader-cache"))
        self.proc = subprocess.Popen([sys.executable, "-m", "harness.batch.worker"], stdin=subprocess.PIPE,
                                     stdout=subprocess.PIPE, stderr=self._log, env=env,
                                     start_new_session=True, close_fds=True)
        try:
            _send(self.proc.stdin.fileno(), {"op": "init", "options": self.options})
        except OSError:
            pass
        msg, why = self._recv(time.monotonic() + self.startup_timeout)
        if msg is None or msg.get("op") != "ready":
            detail = msg.get("error") if msg else why
            self.kill()
            raise WorkerError(f"grading worker could not start: {detail}\n{self._log_tail()}")

    def kill(self) -> None:
        p = self.proc
        if p is None:
            return
        if p.poll() is None:
            try:
                os.killpg(p.pid, signal.SIGKILL)
            except (ProcessLookupError, PermissionError):
                try:
                    p.kill()
                except ProcessLookupError:
                    pass
        try:
            p.wait(timeout=10)
        except subprocess.TimeoutExpired:
            pass
        for s in (p.stdin, p.stdout):
            try:
                s.close()
            except OSError:
                pass
        self.proc = None

    def close(self) -> None:
        p = self.proc
        if p is not None and p.poll() is None:
            try:
                _send(p.stdin.fileno(), {"op": "quit"})
                p.wait(timeout=5)
            except (OSError, subprocess.TimeoutExpired):
                pass
        self.kill()
        if self._log is not None:
            self._log.close()
            self._log = None

    # -- one task
    def run(self, student: str, entry: dict[str, Any], timeout: float) -> dict[str, Any]:
        """Grade in the child; timeouts and crashes come back as verdict dicts, never raise.

        Raises WorkerError only when no child can be started at all.
        """
        self.start()
        assert self.proc is not None
        log_mark = self._log.tell() if self._log else 0
        t0 = time.monotonic()
        try:
            _send(self.proc.stdin.fileno(), {"op": "grade", "student": student, "entry": entry})
        except OSError:
            pass  # the child died: noticed below
        msg, why = self._recv(t0 + timeout)
        elapsed = time.monotonic() - t0
        timings = {"total_s": round(elapsed, 4), "pid": self.proc.pid if self.proc else None}
        if msg is not None and msg.get("op") == "result":
            return msg["data"]
        if why == "timeout":
            self.kill()
            doc = verdict("timeout", "timeout",
                          f"grading did not finish within {timeout:g} s and was stopped: a shader that runs "
                          "(or compiles) for too long, e.g. an endless or very heavy loop", self.options)
            return {"student": student, "result": doc, "notes": [], "report_files": None, "timings": timings}
        # the child died
        code = None
        if self.proc is not None:
            try:
                code = self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                pass
        tail = self._log_tail(log_mark)
        self.kill()
        if msg is not None and msg.get("op") == "oom":
            reason = (f"the grading process ran out of memory (limit "
                      f"{self.options.get('memory_limit', DEFAULT_MEMORY_LIMIT) / 2**30:.1f} GiB)")
        elif code is not None and code < 0:
            try:
                signame = signal.Signals(-code).name
            except ValueError:
                signame = f"signal {-code}"
            reason = f"the grading process was killed by {signame}"
            if -code == signal.SIGSEGV:
                reason += " (a driver or compiler crash, or running out of memory)"
        else:
            reason = f"the grading process exited unexpectedly (exit status {code})"
        if tail.strip():
            reason += "; last output: " + tail.strip()[-600:]
        doc = verdict("crashed", "crashed", reason, self.options)
        return {"student": student, "result": doc, "notes": [], "report_files": None, "timings": timings}

    # -- plumbing
    def _recv(self, deadline: float) -> tuple[Any, str]:
        p = self.proc
        if p is None:
            return None, "not running"
        fd = p.stdout.fileno()
        buf = bytearray()
        need = _HEADER.size
        header_done = False
        while True:
            left = deadline - time.monotonic()
            if left <= 0:
                return None, "timeout"
            r, _, _ = select.select([fd], [], [], min(left, 1.0))
            if not r:
                continue
            chunk = os.read(fd, min(need - len(buf), 1 << 20))
            if not chunk:
                return None, "exited"
            buf += chunk
            if not header_done and len(buf) >= _HEADER.size:
                (n,) = _HEADER.unpack(bytes(buf[:_HEADER.size]))
                if n > _MAX_MESSAGE:
                    return None, "garbled message"
                header_done = True
                del buf[:_HEADER.size]
                need = n
            if header_done and len(buf) >= need:
                return pickle.loads(bytes(buf[:need])), "ok"

    def _log_tail(self, mark: int = 0) -> str:
        if self._log is None:
            return ""
        try:
            self._log.flush()
            self._log.seek(max(mark, 0))
            data = self._log.read()[-4000:]
            self._log.seek(0, os.SEEK_END)
            return data.decode("utf-8", "replace")
        except (OSError, ValueError):
            return ""


# ---------------------------------------------------------------- for dask workers

_LOCAL = threading.local()


def run_isolated_task(student: str, entry: dict[str, Any], options: dict[str, Any],
                      timeout: float) -> dict[str, Any]:
    """:func:`grade_task` in a long-lived child of this process, with the same timeout,
    memory limit and crash handling as a local batch: the task a dask worker runs."""
    # one child per thread: a child dies with the thread that started it (PR_SET_PDEATHSIG)
    key = repr(sorted((k, repr(v)) for k, v in options.items()))
    children = getattr(_LOCAL, "children", None)
    if children is None:
        children = _LOCAL.children = {}
    wp = children.get(key)
    if wp is None:
        for old in children.values():
            old.close()
        children.clear()
        wp = children[key] = WorkerProcess(options, name="dask-child")
    return wp.run(student, entry, timeout)


if __name__ == "__main__":
    raise SystemExit(child_main())
