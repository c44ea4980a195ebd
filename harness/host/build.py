"""Builds a hand-in's task3 over a scratch copy of the course framework, headless, with g++.

Only what task3 needs is compiled: the hand-in's ``rtg/source/task3/*.cpp``, the framework's
BasicRenderer.cpp and DefaultDisplayHandler.cpp, the harness's headless layer (native/headless.cpp:
an EGL pbuffer in place of the framework's X11 window, context and application) and the recorder
(generated from the framework's gl.h by harness/host/recorder.py). The framework part is compiled
once per (framework content, harness native sources, compiler) into the user cache; a hand-in's
build then costs only its own files, compiled in parallel.

Leniencies (a Windows ``#include <GL\\GL.h>``, a header named in another letter case) are fixed in
the scratch copy only, each reported; the student's line numbers never move. Compiler messages
name the student's file as handed in (``Renderer.cpp``), never a scratch path.

Measured on the 2-core machine (g++ 12, -O0 -g1), quiet / shared with other work (load 2.4-4):
the framework part cold 2.1 s / 6.7 s (the recorder's 652 wrappers most of it), cached 0.005 s;
the 2-file fixture hand-in's build 0.8-1.05 s / 2.0-2.3 s (its files compiled in parallel, linked
in 0.12 s), its 4 frames run in the sandbox and loaded 0.14-0.19 s / 0.35-0.4 s (load alone 0.01 s).
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

from harness.cachedir import code_hash, user_cache_dir
from harness.errors import EnvironmentProblem
from harness.host import recorder
from harness.host.framework import GL_H, INCLUDE_DIRS, Framework

# The harness's own C++ (package data), relative to harness/: the cache key hashes each.
NATIVE = (
    "host/native/x11/platform.h",
    "host/native/x11/X11GLContext.h",
    "host/native/x11/X11GLWindow.h",
    "host/native/x11/X11GLApplication.h",
    "host/native/harness_rt.h",
    "host/native/headless.cpp",
    "host/native/recorder_hooks.h",
    "host/native/recorder_hooks.cpp",
    "host/native/sha1.h",
    "host/native/exports.list",
    "host/recorder.py",
    "host/build.py",
)
# Where the headless headers go in the scratch tree: the paths the interface headers include.
REPLACED = {
    "x11/platform.h": "build/dependencies/GL_platform_tools/source/x11/platform.h",
    "x11/X11GLContext.h": "build/dependencies/GL_platform_tools/source/x11/X11GLContext.h",
    "x11/X11GLWindow.h": "build/dependencies/GL_platform_tools/source/x11/X11GLWindow.h",
    "x11/X11GLApplication.h": "build/dependencies/GL_platform_tools/source/x11/X11GLApplication.h",
}
# -O0: a hand-in runs 4 frames, so compile time is all that counts (-O2 doubles it); -g: line
# tables only (-g1: enough for addr2line in run.py to name a crash's line, and cheaper than -g).
CXXFLAGS = ("-O0", "-g1", "-pthread")
# A unit that does not compile under the course's standard (its CMake's -std=c++11) is tried once
# more as Visual C++ would take it, where the 2016 hand-ins were written: a later standard, GNU
# extensions, and -fpermissive (MSVC accepts what g++ calls errors: a temporary bound to a
# non-const reference, a missing typename, narrowing). A build that needs it is reported as a
# leniency ([cxx-standard]), never silent; one that fails both ways reports the strict messages.
LENIENT_STANDARD = "-std=gnu++17"
LENIENT_FLAGS = ("-fpermissive",)
LDFLAGS = ("-pthread", "-static-libstdc++", "-static-libgcc", "-ldl")
TASK = "source/task3"
# [ \t]*, not \s*: a blank line before the #include must not count as its line
_INCLUDE = re.compile(r'^([ \t]*#[ \t]*include[ \t]*)([<"])([^>"\n]+)([>"])', re.M)
_COMPILE_TIMEOUT = 120.0  # a file g++ takes longer on is a pathological template: the build check fails


@dataclass(frozen=True)
class BuildDiagnostic:
    file: str  # as in the hand-in ("Renderer.cpp"), or "framework: <path>" for the course's files
    line: int
    column: int
    severity: str  # "error", "warning", "note", "fatal error"
    message: str


@dataclass
class BuildResult:
    ok: bool
    exe: Path | None
    diagnostics: list[BuildDiagnostic]
    leniencies: list[str]
    sources: dict[str, str]  # the hand-in's task3 C++ as handed in, by path inside task3
    tree: Path | None = None  # the scratch rtg/ (the run's working tree)
    handin_files: tuple[str, ...] = ()  # every hand-in file, relative to the tree (fopen mapping)
    timings: dict[str, float] = field(default_factory=dict)


def compiler() -> str:
    return os.environ.get("CXX", "g++")


def _compiler_id() -> str:
    try:
        out = subprocess.run([compiler(), "--version"], capture_output=True, text=True, timeout=30, check=True)
    except (OSError, subprocess.SubprocessError) as e:
        raise EnvironmentProblem(
            f"no C++ compiler ({compiler()}: {e}); install g++ (scripts/system-packages.sh --host)"
        ) from None
    return out.stdout.splitlines()[0] if out.stdout else compiler()


def _native(rel: str) -> bytes:
    return files("harness").joinpath(*rel.split("/")).read_bytes()


def part_key(framework: Framework, overlay: dict[str, bytes]) -> str:
    h = hashlib.sha256()
    for part in (framework.content_hash, code_hash(NATIVE), _compiler_id(), " ".join(CXXFLAGS), framework.cxx_standard):
        h.update(part.encode() + b"\0")
    for rel in sorted(overlay):
        h.update(rel.encode() + b"\0" + hashlib.sha256(overlay[rel]).digest())
    return h.hexdigest()[:32]


def _run(cmd: list[str], cwd: Path | None = None) -> subprocess.CompletedProcess:
    try:
        return subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, errors="replace", timeout=_COMPILE_TIMEOUT)
    except subprocess.TimeoutExpired:
        return subprocess.CompletedProcess(
            cmd, 124, "", f"{Path(cmd[-1]).name}: the compiler took over {_COMPILE_TIMEOUT:.0f} s"
        )
    except OSError as e:
        raise EnvironmentProblem(
            f"cannot run {cmd[0]} ({e}); install g++ (scripts/system-packages.sh --host)"
        ) from None


def include_flags(tree: Path) -> list[str]:
    return [f"-I{tree / d}" for d in INCLUDE_DIRS]


def framework_part(framework: Framework, cache: Path | None = None, overlay: dict[str, bytes] | None = None) -> Path:
    """The cached folder ``<key>/`` with ``tree/`` (the scratch framework, headless headers in
    place) and ``obj/`` (framework.o, headless.o, recorder.o), made once per key."""
    overlay = overlay or {}
    root = Path(cache) if cache is not None else user_cache_dir() / "host"
    key = part_key(framework, overlay)
    final = root / key
    if (final / "done").is_file():
        return final
    root.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=".part-", dir=root))
    try:
        _make_part(framework, tmp, overlay)
        (tmp / "done").write_text(key)
        try:
            os.rename(tmp, final)
        except OSError:
            if not (final / "done").is_file():  # another worker's partial: replace it
                shutil.rmtree(final, ignore_errors=True)
                os.rename(tmp, final)
    finally:
        if tmp.exists():
            shutil.rmtree(tmp, ignore_errors=True)
    return final


def _make_part(framework: Framework, part: Path, overlay: dict[str, bytes]) -> None:
    tree = part / "tree"
    for rel in framework.files():
        dest = tree / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        dest.write_bytes(framework.read(rel))
    for rel, data in overlay.items():  # the hand-in's own changes to the framework
        (tree / rel).parent.mkdir(parents=True, exist_ok=True)
        (tree / rel).write_bytes(data)
    for src, dest in REPLACED.items():
        (tree / dest).parent.mkdir(parents=True, exist_ok=True)
        (tree / dest).write_bytes(_native(f"host/native/{src}"))
    native = part / "native"
    native.mkdir()
    for rel in NATIVE:
        if rel.startswith("host/native/") and "/x11/" not in rel:
            (native / Path(rel).name).write_bytes(_native(rel))
    functions = recorder.parse_gl_h((tree / GL_H).read_text(encoding="utf-8", errors="replace"))
    (native / "recorder_gen.cpp").write_text(recorder.generate(functions), encoding="utf-8")
    wanted = frozenset(re.findall(r"\bhr_(gl\w+)", (native / "recorder_hooks.cpp").read_text(encoding="utf-8")))
    (native / "recorder_real.h").write_text(recorder.real_header(functions, wanted), encoding="utf-8")
    obj = part / "obj"
    obj.mkdir()
    units = {
        "BasicRenderer": tree / "source/framework/BasicRenderer.cpp",
        "DefaultDisplayHandler": tree / "build/dependencies/GL_platform_tools/source/DefaultDisplayHandler.cpp",
        "headless": native / "headless.cpp",
        "recorder_gen": native / "recorder_gen.cpp",
        "recorder_hooks": native / "recorder_hooks.cpp",
    }
    base = [compiler(), framework.cxx_standard, *CXXFLAGS, *include_flags(tree), f"-I{native}", "-c"]
    with ThreadPoolExecutor(max_workers=max(1, min(2, os.cpu_count() or 1))) as pool:
        done = list(
            pool.map(lambda kv: (kv[0], _run([*base, "-o", str(obj / f"{kv[0]}.o"), str(kv[1])])), units.items())
        )
    for name, proc in done:
        if proc.returncode != 0:
            tail = proc.stderr.strip().splitlines()[-12:]
            raise EnvironmentProblem(
                f"the framework part ({name}) does not build with {compiler()}: "
                + " | ".join(tail)
                + "; is this the 2016 course framework, and are libegl-dev and x11proto-dev installed "
                "(scripts/system-packages.sh --host)?"
            )


# --- the hand-in ---------------------------------------------------------------------------------
def _handin_root(handin: Path) -> Path | None:
    if (handin / "rtg").is_dir():
        return handin / "rtg"
    if (handin / TASK).is_dir():
        return handin
    return None


def _resolve_ci(base: Path, rel: str) -> str | None:
    """``rel`` under ``base`` with each component's letter case as on disk (None if absent)."""
    cur = base
    out = []
    for part in rel.split("/"):
        if part in ("", "."):
            continue
        if part == "..":
            cur = cur.parent
            out.append(part)
            continue
        if (cur / part).exists():
            out.append(part)
            cur = cur / part
            continue
        try:
            match = [e for e in os.listdir(cur) if e.lower() == part.lower()]
        except OSError:
            return None
        if len(match) != 1:
            return None
        out.append(match[0])
        cur = cur / match[0]
    return "/".join(out) if cur.is_file() else None


def fix_includes(text: str, name: str, own_dir: Path, tree: Path) -> tuple[str, list[str]]:
    """Windows spellings in ``#include`` lines read as Linux needs them, each reported; the
    line count never changes."""
    notes = []

    def fix(m: re.Match) -> str:
        path = m[3]
        new = path.replace("\\", "/")
        dirs = ([own_dir] if m[2] == '"' else []) + [tree / d for d in INCLUDE_DIRS]
        if not any((d / new).is_file() for d in dirs):
            for d in dirs:
                found = _resolve_ci(d, new)
                if found is not None:
                    new = found
                    break
        if new == path:
            return m[0]
        line = text.count("\n", 0, m.start()) + 1
        codes = ["[include-backslash]"] if "\\" in path else []
        codes += ["[include-case]"] if new != path.replace("\\", "/") else []
        was, now = f"{m[2]}{path}{m[4]}", f"{m[2]}{new}{m[4]}"
        notes.append(f"{name}:{line}: #include {was} read as {now} (a Windows spelling) {''.join(codes)}")
        return f"{m[1]}{m[2]}{new}{m[4]}"

    return _INCLUDE.sub(fix, text), notes


def build(
    handin_dir: Path, framework: Framework, work: Path, cache: Path | None = None, *, record: bool = True
) -> BuildResult:
    """The hand-in's task3 built into ``work/task3`` (the executable). ``record=False`` links the
    driver's libOpenGL instead of the recorder (the test that frames are the same without it)."""
    t0 = time.perf_counter()
    work = Path(work)
    root = _handin_root(Path(handin_dir))
    if root is None:
        return BuildResult(
            False,
            None,
            [BuildDiagnostic("", 0, 0, "error", f"the hand-in has no rtg/{TASK} folder: nothing to build")],
            [],
            {},
        )
    handin = sorted(p.relative_to(root).as_posix() for p in root.rglob("*") if p.is_file() and not p.is_symlink())
    overlay = {rel: (root / rel).read_bytes() for rel in handin if rel.startswith(("source/framework/", "build/"))}
    sources_rel = [
        rel
        for rel in handin
        if rel.startswith(TASK + "/") and rel.endswith((".cpp", ".h", ".hpp", ".cc", ".cxx", ".inl"))
    ]
    units = [rel for rel in sources_rel if rel.endswith((".cpp", ".cc", ".cxx"))]
    leniencies = [
        f"{rel}: the hand-in changes the course framework's file; built with it [framework-changed]" for rel in overlay
    ]
    leniencies.append("framework: InputHandler.h's size_t supplied by <cstddef> (Xlib supplied it) [size-t]")
    if not units:
        return BuildResult(
            False,
            None,
            [BuildDiagnostic("", 0, 0, "error", f"no .cpp file in rtg/{TASK}: nothing to build")],
            leniencies,
            {},
        )
    part = framework_part(framework, cache, overlay)
    t_part = time.perf_counter()
    tree = work / "rtg"
    (tree / "source").mkdir(parents=True, exist_ok=True)
    for top in ("source/framework", "build"):  # the framework (with any overlay), read-only from the cache
        (tree / top).parent.mkdir(parents=True, exist_ok=True)
        (tree / top).symlink_to(part / "tree" / top, target_is_directory=True)
    for rel in handin:
        if rel.startswith(("source/framework/", "build/")):
            continue  # in the part's tree already
        dest = tree / rel
        dest.parent.mkdir(parents=True, exist_ok=True)
        shutil.copyfile(root / rel, dest)
    sources: dict[str, str] = {}
    for rel in sources_rel:
        text = (root / rel).read_bytes().decode("utf-8", errors="replace")
        name = rel[len(TASK) + 1 :]
        sources[name] = text
        fixed, notes = fix_includes(text, name, (tree / rel).parent, part / "tree")
        leniencies += notes
        if fixed != text:
            (tree / rel).write_text(fixed, encoding="utf-8")
    objdir = work / "obj"
    objdir.mkdir(exist_ok=True)
    base = [
        compiler(),
        framework.cxx_standard,
        *CXXFLAGS,
        "-fdiagnostics-format=json",
        *include_flags(part / "tree"),
        "-c",
    ]

    def compile_one(rel: str) -> tuple[str, subprocess.CompletedProcess, subprocess.CompletedProcess | None]:
        out = objdir / (rel[len(TASK) + 1 :].replace("/", "__") + ".o")
        strict = _run([*base, "-o", str(out), str(tree / rel)])
        if strict.returncode == 0:
            return rel, strict, None
        lenient = [LENIENT_STANDARD if a == framework.cxx_standard else a for a in base]
        return rel, strict, _run([*lenient, *LENIENT_FLAGS, "-o", str(out), str(tree / rel)])

    with ThreadPoolExecutor(max_workers=max(1, min(2, os.cpu_count() or 1, len(units)))) as pool:
        compiled = list(pool.map(compile_one, units))
    t_compile = time.perf_counter()
    diagnostics: list[BuildDiagnostic] = []
    ok = True
    for rel, strict, lenient in compiled:
        found = _diagnostics(strict.stderr, tree, part / "tree", rel)
        if lenient is not None and lenient.returncode == 0:  # MSVC-isms: built, and said
            first = next((d for d in found if d.severity in ("error", "fatal error")), None)
            where = f" (first error: {first.file}:{first.line}: {first.message})" if first else ""
            leniencies.append(
                f"{rel[len(TASK) + 1 :]}: does not compile as the course's {framework.cxx_standard}{where}; "
                f"compiled as {LENIENT_STANDARD} {' '.join(LENIENT_FLAGS)}, as Visual C++ accepts it [cxx-standard]"
            )
            continue
        diagnostics += found  # the course's standard's messages, not the lenient retry's
        ok = ok and strict.returncode == 0
    timings = {"framework_part": t_part - t0, "compile": t_compile - t_part}
    result = BuildResult(ok, None, diagnostics, leniencies, sources, tree, tuple(handin), timings)
    if not ok:
        if not any(d.severity in ("error", "fatal error") for d in diagnostics):
            diagnostics.append(BuildDiagnostic("", 0, 0, "error", "the compiler failed without a message"))
        return result
    exe = work / ("task3" if record else "task3-plain")
    objs = [str(objdir / (rel[len(TASK) + 1 :].replace("/", "__") + ".o")) for rel in units]
    fw = ["BasicRenderer", "DefaultDisplayHandler", "headless"] + (["recorder_gen", "recorder_hooks"] if record else [])
    link = [
        compiler(),
        "-o",
        str(exe),
        *objs,
        *(str(part / "obj" / f"{n}.o") for n in fw),
        f"-Wl,--dynamic-list={part / 'native' / 'exports.list'}",
        "-lEGL",
        *([] if record else ["-lOpenGL"]),
        *LDFLAGS,
    ]
    proc = _run(link)
    timings["link"] = time.perf_counter() - t_compile
    if proc.returncode != 0:
        result.ok = False
        result.diagnostics += _link_diagnostics(proc.stderr, tree, part / "tree", objdir)
        return result
    result.exe = exe
    return result


def shown_path(path: str, tree: Path, fw_tree: Path) -> str:
    """A compiler's path as the student knows it: task3's files by their name in the hand-in,
    the course's by ``framework: <path>``."""
    p = os.path.normpath(path)
    for base, prefix in (
        (str(tree / TASK), ""),
        (str(tree), "rtg/"),
        (str(fw_tree), "framework: "),
        (os.path.realpath(fw_tree), "framework: "),
    ):
        if p == base or p.startswith(base + os.sep):
            return prefix + os.path.relpath(p, base)
    return p if not p.startswith(("/tmp", str(tree.parent))) else os.path.basename(p)


def _diagnostics(stderr: str, tree: Path, fw_tree: Path, unit: str) -> list[BuildDiagnostic]:
    start = stderr.find("[")
    try:
        items = json.loads(stderr[start:]) if start >= 0 else []
    except json.JSONDecodeError:
        items = None
    if items is None or (not items and stderr.strip() and start < 0):
        text = _scrub(stderr, tree, fw_tree)
        return [BuildDiagnostic(unit[len(TASK) + 1 :], 0, 0, "error", text.strip()[-2000:])] if text.strip() else []
    out = []
    for d in items:
        loc = (d.get("locations") or [{}])[0].get("caret", {})
        out.append(
            BuildDiagnostic(
                shown_path(loc.get("file", unit), tree, fw_tree) if loc else unit[len(TASK) + 1 :],
                int(loc.get("line", 0)),
                int(loc.get("column", 0)),
                d.get("kind", "error"),
                _scrub(d.get("message", ""), tree, fw_tree),
            )
        )
        for child in d.get("children", []):
            cloc = (child.get("locations") or [{}])[0].get("caret", {})
            if cloc:
                out.append(
                    BuildDiagnostic(
                        shown_path(cloc.get("file", ""), tree, fw_tree),
                        int(cloc.get("line", 0)),
                        int(cloc.get("column", 0)),
                        child.get("kind", "note"),
                        _scrub(child.get("message", ""), tree, fw_tree),
                    )
                )
    return out


_LINK_LOC = re.compile(r"^(?P<file>/[^:\n]+):(?P<line>\d+):(?:\s*\(.*?\))?\s*(?P<msg>.*)$", re.M)


def _link_diagnostics(stderr: str, tree: Path, fw_tree: Path, objdir: Path) -> list[BuildDiagnostic]:
    out = []
    for m in _LINK_LOC.finditer(stderr):
        out.append(
            BuildDiagnostic(
                shown_path(m["file"], tree, fw_tree), int(m["line"]), 0, "error", _scrub(m["msg"], tree, fw_tree)
            )
        )
    if not out:
        out.append(
            BuildDiagnostic("", 0, 0, "error", "linking failed: " + _scrub(stderr, tree, fw_tree).strip()[-2000:])
        )
    return out


def _scrub(text: str, tree: Path, fw_tree: Path) -> str:
    """Scratch paths out of a message."""
    for base, shown in (
        (str(tree / TASK) + "/", ""),
        (str(tree) + "/", "rtg/"),
        (str(fw_tree) + "/", "framework: "),
        (str(tree.parent) + "/", ""),
    ):
        text = text.replace(base, shown)
    return text
