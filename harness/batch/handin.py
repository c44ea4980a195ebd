"""Grading a whole hand-in (issue 23): the student's C++ built over the course framework and run
in the sandbox (harness.host), its host checks judged (harness.judge.host), and the shaders AS THE
PROGRAM REALLY COMPILED THEM through today's shader stages; one CheckResult scored by the
hand-in rubric (rubric.toml's ``[handin]``: shader checks re-weighted, host checks added).

Whose fault: a hand-in that does not build costs the ``builds`` check (the compiler's file:line
in ``result.errors``, as a GLSL compile error is) and every host check (nothing ran); a crash or
a hang is the student's failure with the trace; no sandbox (``no-sandbox``) and what the machine
lacks (:class:`~harness.errors.EnvironmentProblem`) are the harness's (status error).

Runs in the batch's isolated grading child; the build scratch is the task's scratch folder, the
framework part the user cache's (harness.host.build), or the scratch where that cannot be written.
"""

from __future__ import annotations

import os
import re
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from harness.result import CheckItem, CheckResult, Diagnosis, ErrorInfo
from harness.status import Status

HOST_STAGE = "host"  # ErrorInfo.stage of the C++ side's errors
BUILD_ERROR = "cpp-build-error"  # the builds check's diagnosis when the C++ does not build
# Not diagnoses of the catalogue (no image shows them, no mutant plants them): the build's and
# the run's own words, beside the compiler's message and the trace.
BUILD_HINT = (
    "Your C++ must build with the course framework as handed out: fix the compiler's error at the line "
    "named (build the task with the course's CMake before you hand in)"
)
RUN_HINT = (
    "Your program must run its frames to the end: fix the crash or the endless loop at the line named "
    "(run it in a debugger on the course framework)"
)
RUN_FAILED = {"crashed": "host-crashed", "timeout": "host-timeout", "killed": "host-killed"}
# The run inside the task: 4 frames take 0.14-0.4 s in the sandbox (harness/host/build.py's
# figures); 10 s is run_program's own default, kept under a quarter of the task's --timeout so
# that a hang leaves time for the build before it and the shader check after it.
RUN_TIMEOUT = 10.0


@dataclass
class Shaders:
    """The pair to grade and where it came from (``origin``: stage -> words for the report)."""

    vertex: Any  # ShaderSource
    fragment: Any
    origin: dict[str, str] = field(default_factory=dict)
    program: int | None = None


def handin_root(root: Path) -> Path | None:
    """The folder that holds ``rtg/`` (the unpacked submission, or its one folder that does)."""
    if (root / "rtg").is_dir():
        return root
    try:
        inner = [d for d in root.iterdir() if d.is_dir() and not d.is_symlink() and (d / "rtg").is_dir()]
    except OSError:
        return None
    return inner[0] if len(inner) == 1 else None


def part_cache(scratch: str | None) -> Path | None:
    """The framework part's cache: the user cache (None: build.py's default) where it can be
    written, else the batch's scratch folder (rebuilt per run, never lost work)."""
    from harness.cachedir import user_cache_dir

    base = user_cache_dir()
    probe = base
    while not probe.exists() and probe != probe.parent:
        probe = probe.parent
    if os.access(probe, os.W_OK | os.X_OK):
        return None
    if scratch:
        return Path(scratch) / "host-cache"
    return None


def program_shaders(rec) -> tuple[int | None, dict[str, Any]]:
    """The CompiledShader of each stage of the program that drew most (the last linked one where
    nothing was drawn), by stage."""
    counts = Counter(d.program for d in rec.draws)
    linked = [p for p in rec.programs if p.linked]
    if counts:
        pid = counts.most_common(1)[0][0]
    elif linked:
        pid = linked[-1].id
    else:
        return None, {}
    prog = next((p for p in reversed(rec.programs) if p.id == pid), None)
    if prog is None:
        return pid, {}
    by_id = {s.id: s for s in rec.shaders}  # a name reused: the last source given under it
    out = {}
    for sid in prog.shaders:
        s = by_id.get(sid)
        if s is not None and s.stage in ("vertex", "fragment"):
            out[s.stage] = s
    return pid, out


def _same(a: str, b: str) -> bool:
    def norm(t: str) -> str:
        return "\n".join(line.rstrip() for line in t.replace("\r\n", "\n").replace("\r", "\n").strip().split("\n"))

    return norm(a) == norm(b)


def choose_shaders(rec, discovered: dict[str, Any] | None, shown: dict[str, tuple[str, str]] | None) -> Shaders | None:
    """The pair as the program compiled it: a discovered file whose text is what the program
    passed to glShaderSource keeps its name and line map; other text is graded as compiled
    (named after the stage); without a recorded pair, the discovered files."""
    from harness.submission.source import ShaderSource

    pid, compiled = program_shaders(rec) if rec is not None else (None, {})
    if not ("vertex" in compiled and "fragment" in compiled):
        if discovered is None:
            return None
        why = "the program compiled no shader pair" if rec is not None else "the program did not run"
        return Shaders(
            discovered["vertex"],
            discovered["fragment"],
            {s: f"{discovered[s].path} (found in the hand-in: {why})" for s in ("vertex", "fragment")},
        )
    picked, origin = {}, {}
    for stage in ("vertex", "fragment"):
        text = compiled[stage].source
        d = (discovered or {}).get(stage)
        raw = (shown or {}).get(stage, (None, None))[1]
        if d is not None and (_same(text, d.text) or (raw is not None and _same(text, raw))):
            picked[stage] = d
            origin[stage] = f"{d.path} (as the program compiled it)"
        else:
            others = [s for s in (discovered or {}).values() if _same(text, s.text)]
            if others:
                picked[stage], origin[stage] = others[0], f"{others[0].path} (as the program compiled it)"
            else:
                name = f"{stage} shader {compiled[stage].id} as compiled by the program"
                picked[stage] = ShaderSource(text, name)
                origin[stage] = name + " (no file of the hand-in holds this text)"
    return Shaders(picked["vertex"], picked["fragment"], origin, pid)


def student_uniforms(rec, program: int | None) -> dict[str, dict[str, Any]]:
    """The program's uniforms as GLSL saw them at its first draw: the student's own values."""
    draw = next((d for d in rec.draws if program is None or d.program == program), None) if rec else None
    if draw is None:
        return {}
    return {
        name: {"location": u.location, "gl_type": u.gl_type, "size": u.size, "value": [round(v, 7) for v in u.value]}
        for name, u in sorted(draw.uniforms.items())
    }


def build_errors(build) -> list[ErrorInfo]:
    """The compiler's and linker's errors as ErrorInfo, naming the student's file and line."""
    out = []
    for d in build.diagnostics:
        if d.severity not in ("error", "fatal error"):
            continue
        where = "" if d.file and d.line else (f"{d.file}: " if d.file else "")  # file:line shown beside it
        out.append(ErrorInfo(BUILD_ERROR, f"{where}{d.message}", d.file or None, d.line or None, HOST_STAGE))
    return out or [ErrorInfo(BUILD_ERROR, "the C++ did not build (no message)", None, None, HOST_STAGE)]


def combine(
    shader: CheckResult | None,
    host_items: list[CheckItem],
    rubric,
    catalogue,
    *,
    build_failed: list[ErrorInfo] | None = None,
    run_failure: ErrorInfo | None = None,
    not_run_note: str | None = None,
) -> CheckResult:
    """One result scored by the hand-in rubric: each shader check at its [handin] points (its
    share of today's points kept), then the host checks; the total is the rubric's."""
    result = shader if shader is not None else CheckResult(passed=False, status=Status.FAILED)
    handin_points = {c.id: c.points for c in rubric.checks}
    items: list[CheckItem] = []
    for item in result.checks:
        if item.id not in handin_points:
            continue
        new = handin_points[item.id]
        share = item.points / item.max_points if item.max_points else (1.0 if item.passed else 0.0)
        item.points, item.max_points = round(new * share, 6), new
        items.append(item)
    if shader is None:  # no shader pair at all: every shader check unearned
        for spec in rubric.checks:
            if spec.family not in ("host",):
                items.append(CheckItem(spec.id, spec.title, False, 0.0, spec.points, notes=["no shader pair to grade"]))
    if build_failed:
        first = build_failed[0]
        entry = catalogue.entries.get(BUILD_ERROR) if catalogue is not None else None
        hint = entry.hint if entry is not None else BUILD_HINT
        for item in items:
            if item.id == "builds":
                item.passed, item.points = False, 0.0
                at = f"{first.file}:{first.line}: " if first.file and first.line else ""
                item.diagnosis = Diagnosis(
                    BUILD_ERROR,
                    f"the C++ does not build: {at}{first.message}",
                    hint,
                    [e.message for e in build_failed[:8]],
                )
        result.errors = list(build_failed) + list(result.errors)
    if run_failure is not None:
        result.errors = [run_failure] + list(result.errors)
    for item in host_items:
        if not_run_note:
            item.passed, item.points = False, 0.0
            item.notes.append(not_run_note)
        if run_failure is not None and item.id == "draw" and item.passed:  # its frames were not all displayed
            item.passed, item.points = False, 0.0
            item.diagnosis = Diagnosis(
                run_failure.kind,
                run_failure.message,
                RUN_HINT,
                [],
            )
        items.append(item)
    result.checks = items
    result.score = round(sum(i.points for i in items), 6)
    result.max_score = float(rubric.total)
    result.not_assessed = list(rubric.not_assessed) + [
        n for n in result.not_assessed if n.lower().startswith("radiometry")
    ]
    failing = [i for i in items if not i.passed and i.assessed]
    if result.status in (Status.PASSED, Status.FAILED):
        result.passed = not failing and not build_failed and run_failure is None
        result.status = Status.PASSED if result.passed else Status.FAILED
    else:
        result.passed = False
    return result


def host_items_unjudged(rubric, note: str) -> list[CheckItem]:
    return [CheckItem(c.id, c.title, False, 0.0, c.points, notes=[note]) for c in rubric.checks if c.family == "host"]


def grade_handin(
    checker,
    root: Path,
    discovered: dict[str, Any] | None,
    shown: dict[str, tuple[str, str]] | None,
    discovery_error: ErrorInfo | None,
    work: Path,
    options: dict[str, Any],
) -> CheckResult:
    """The whole hand-in at ``root`` (its unpacked folder), graded. ``discovered``: the shader
    pair discovery found (None where it found none: ``discovery_error`` says why)."""
    from harness.errors import EnvironmentProblem, UsageError
    from harness.host import run_handin
    from harness.host.build import NATIVE
    from harness.judge.host import judge
    from harness.judge.rubric import load_rubric
    from harness.judge.rubric_data import load_catalogue

    t0 = time.perf_counter()
    rubric = load_rubric(checker.suite).for_handin()
    catalogue = load_catalogue()
    stage: dict[str, Any] = {"framework": options.get("framework"), "sandbox": options.get("sandbox")}
    base = handin_root(root)
    if base is None:
        err = ErrorInfo(
            BUILD_ERROR,
            "the hand-in has no rtg/ folder (rtg/source/task3 with the C++): nothing to build; "
            "hand in the files you changed or added under rtg/",
            None,
            None,
            HOST_STAGE,
        )
        shader = _check_shaders(checker, discovered and Shaders(discovered["vertex"], discovered["fragment"]), options)
        r = combine(shader, host_items_unjudged(rubric, "not shown: nothing was built"), rubric, catalogue,
                    build_failed=[err])  # fmt: skip
        r.stages["handin"] = stage
        return r
    try:
        build, rec = run_handin(
            base,
            Path(options["framework"]),
            work,
            cache=part_cache(options.get("scratch")),
            sandbox=options.get("sandbox") or "bwrap",
            timeout=float(options.get("host_timeout") or RUN_TIMEOUT),
        )
    except (EnvironmentProblem, UsageError) as e:  # the machine or the course setting: never the student
        changed = _changed_framework_files(base)
        if isinstance(e, EnvironmentProblem) and changed and "framework part" in str(e):
            # the framework does not build with the hand-in's own copies of its files: the student's
            err = ErrorInfo(
                BUILD_ERROR,
                f"the framework does not build with the hand-in's changed framework files ({', '.join(changed[:3])}): "
                + str(e).split(": ", 1)[-1].split("; is this the 2016", 1)[0],
                changed[0],
                None,
                HOST_STAGE,
            )
            shader = _check_shaders(checker, choose_shaders(None, discovered, shown), options)
            r = combine(shader, host_items_unjudged(rubric, "not shown: the C++ did not build"), rubric, catalogue,
                        build_failed=[err])  # fmt: skip
            r.stages["handin"] = stage
            return r
        return _harness_error(checker, f"the host stage could not run (not the student's fault): {e}", stage)
    stage["build"] = {
        "ok": build.ok,
        "leniencies": list(build.leniencies),
        "diagnostics": [
            {"file": d.file, "line": d.line, "column": d.column, "severity": d.severity, "message": d.message}
            for d in build.diagnostics[:50]
        ],
        "timings": {k: round(v, 4) for k, v in build.timings.items()},
    }
    stage["native_hash"] = options.get("native_hash") or _native_hash(NATIVE)
    t_run = time.perf_counter()
    if not build.ok:
        picked = choose_shaders(None, discovered, shown)
        shader = _check_shaders(checker, picked, options)
        r = combine(shader, host_items_unjudged(rubric, "not shown: the C++ did not build"), rubric, catalogue,
                    build_failed=build_errors(build))  # fmt: skip
        if picked is not None:
            stage["shaders"] = picked.origin
        stage["timings"] = {"build_s": round(t_run - t0, 4)}
        r.stages["handin"] = stage
        return r
    assert rec is not None
    stage["run"] = {
        "outcome": rec.outcome,
        "exit_status": rec.exit_status,
        "signal": rec.signal,
        "frames": len(rec.frames),
        "context_version": list(rec.context_version),
        "depth_bits": rec.depth_bits,
        "notes": list(rec.notes),
        # what the program said on stderr (the sandbox's refusals of an escape attempt among it), for the TA
        "stderr": rec.trace.strip()[-2000:],
    }
    if rec.outcome == "no-sandbox":
        return _harness_error(checker, f"the hand-in was not run: no sandbox could be made: {rec.trace.strip()}", stage)
    run_failure = None
    if rec.outcome in RUN_FAILED:
        run_failure = run_error(rec, set(build.sources))
        stage["run"]["trace"] = rec.trace.strip()[-8000:]
    judgement = judge(rec, build.sources, rubric=rubric, ctx=checker.renderer.ctx)
    t_judge = time.perf_counter()
    picked = choose_shaders(rec, discovered, shown)
    shader = _check_shaders(checker, picked, options)
    if picked is not None:
        stage["shaders"] = picked.origin
        stage["program"] = picked.program
    stage["uniforms"] = student_uniforms(rec, picked.program if picked else None)
    if picked is None and discovery_error is not None:
        stage["shaders"] = {"error": discovery_error.message}
    r = combine(shader, list(judgement.items), rubric, catalogue, run_failure=run_failure)
    if picked is None and discovery_error is not None:
        r.errors.append(discovery_error)
    r.stages["host"] = judgement.to_json()
    if options.get("reports", True):  # the student's frames beside the harness's render, for the report
        from harness.judge.host_pictures import frame_images

        r.host_images = frame_images(rec, ctx=checker.renderer.ctx)
        if shown is not None:  # the report quotes the C++ lines around each finding
            shown.update({name: (name, text) for name, text in build.sources.items()})
    stage["timings"] = {
        "build_s": round(t_run - t0, 4),
        "judge_s": round(t_judge - t_run, 4),
        "shaders_s": round(time.perf_counter() - t_judge, 4),
    }
    r.stages["handin"] = stage
    r.timings["handin"] = round(time.perf_counter() - t0, 4)
    return r


def _check_shaders(checker, picked: Shaders | None, options: dict[str, Any]) -> CheckResult | None:
    if picked is None:
        return None
    return checker.check(
        picked.vertex,
        picked.fragment,
        options.get("bindings"),
        keep_images=bool(options.get("reports", True)),
        **({"class_bindings": True} if options.get("class_bindings") else {}),
    )


def _changed_framework_files(base: Path) -> list[str]:
    """The course framework's files the hand-in brings its own copy of (build.py builds with them)."""
    out = []
    for top in ("source/framework", "build"):
        d = base / "rtg" / top
        if d.is_dir() and not d.is_symlink():
            out += sorted(p.relative_to(base).as_posix() for p in d.rglob("*") if p.is_file() and not p.is_symlink())
    return out


def _harness_error(checker, message: str, stage: dict[str, Any]) -> CheckResult:
    from harness import __version__

    r = CheckResult(
        passed=False,
        status=Status.ERROR,
        harness_version=__version__,
        suite={"name": checker.suite.name, "hash": checker.suite.content_hash(), "path": str(checker.suite.path)},
        errors=[ErrorInfo("harness", message, None, None, HOST_STAGE)],
    )
    r.stages["handin"] = stage
    return r


_AT = re.compile(r"^\s*at (?P<file>[^\s:]+):(?P<line>\d+)(?: in (?P<fn>.*))?$", re.M)


def run_error(rec, own_files) -> ErrorInfo:
    """A crash, a hang or a resource limit as the student's error: what happened, in which
    frame, and the first line of the student's own files in the backtrace (the whole trace is in
    ``stages["handin"]["run"]["trace"]``)."""
    what = {
        "crashed": f"crashed ({rec.signal})",
        "timeout": "never returned from a frame (stopped at the time limit)",
        "killed": f"was stopped by a resource limit ({rec.signal}: memory, CPU time or file size)",
    }[rec.outcome]
    own = [m for m in _AT.finditer(rec.trace) if m["file"] in own_files]  # the student's task3 files only
    where = ""
    if own:
        m = own[0]
        where = f" at {m['file']}:{m['line']}" + (f" in {m['fn'].strip()}" if m["fn"] else "")
    shown = len(rec.frames)
    message = f"the program {what} after {shown} frame{'s' if shown != 1 else ''}{where}"
    if not own:
        tail = [line for line in rec.trace.strip().splitlines() if line.strip()][-3:]
        if tail:
            message += ": " + " | ".join(t.strip() for t in tail)[-600:]
    file, line = (own[0]["file"], int(own[0]["line"])) if own else (None, None)
    return ErrorInfo(RUN_FAILED[rec.outcome], message, file, line, HOST_STAGE)


def _native_hash(paths) -> str:
    from harness.cachedir import code_hash

    return code_hash(paths)[:16]
