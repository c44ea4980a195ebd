"""The host stage end to end on every test hand-in of tests/handins/ (issue 23, item 7 and the
acceptance): each is built against the course framework, run in the sandbox
(:func:`harness.host.run_handin`) and judged on its real recording
(:func:`harness.judge.host.judge`), and every label of tests/handins/LABELS.toml is asserted: the
outcome, each host check's pass/fail ("n/a" not asserted), each finding's code on the check that
owns it, and the file:line the finding names. The module ends with the agreement table (hand-in
x check), as a TA would read it."""

from __future__ import annotations

import contextlib
import os
import signal
import socket
import threading
import time
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

import pytest
from host_helpers import find_framework, needs_bwrap, needs_compiler, needs_framework, part_cache

from harness.host import run_handin
from harness.host.build import BuildResult
from harness.host.recording import Recording
from harness.judge.host import HostJudgement, judge
from harness.judge.rubric import load_rubric
from harness.scene.suite import load_suite

pytestmark = [needs_framework, needs_compiler, needs_bwrap]

HANDINS = Path(__file__).resolve().parent / "handins"
LABELS = tomllib.loads((HANDINS / "LABELS.toml").read_text(encoding="utf-8"))
CHECKS = ("buffers", "vao", "uniforms", "projection", "view", "animation", "draw")
# Labels the harness disagrees with on the facts, each with what the test asserts instead (it
# fails where the fact changes). The table marks them "*".
ERRATA = {
    ("windows-includes", "size-t"): (
        "Renderer.h:28's size_t follows #include <chrono> (line 15): it needs no fix, and none is made "
        "(tests/test_handin_labels.py builds the hand-in with its five #include fixes alone); the size_t "
        "leniency the build applies and reports is the framework's own (InputHandler.h, that Xlib supplied)"
    ),
}
# hangs sleeps for ever: the wall-clock timeout ends it. 5 s is 15x a correct hand-in's run here
# (0.3 s for 4 frames); the default (10 s) is the course's, not the test's.
TIMEOUT = 5.0


@dataclass
class Outcome:
    """One hand-in built, run and judged, and how it agreed with its labels."""

    build: BuildResult
    rec: Recording | None
    judgement: HostJudgement | None
    seconds: float
    verdicts: dict[str, str]  # check -> "pass" / "fail" as the judge ruled
    disagreements: list[str] = field(default_factory=list)

    def reported(self) -> list[str]:
        """Everything the hand-in's report says beside the checks: build leniencies, the run's
        notes, the judge's leniencies and notes."""
        out = list(self.build.leniencies)
        if self.rec is not None:
            out += list(self.rec.notes)
        if self.judgement is not None:
            out += [f"{f.site}: {f.message} [{f.code}]" for f in self.judgement.leniencies]
            out += list(self.judgement.notes)
        return out


_RESULTS: dict[str, Outcome] = {}


@pytest.fixture(scope="module")
def rubric():
    return load_rubric(load_suite()).for_handin()


@pytest.fixture(scope="module", autouse=True)
def agreement_table(request):
    """Prints the agreement table once every hand-in of the module has run."""
    yield
    if not _RESULTS:
        return
    capture = request.config.pluginmanager.getplugin("capturemanager")
    with capture.global_and_fixture_disabled() if capture is not None else contextlib.nullcontext():
        _write_table(print)


def _write_table(write) -> None:
    write("")
    write("agreement with tests/handins/LABELS.toml (ok: as labelled; n/a: label leaves it open, the judge's verdict)")
    head = f"{'hand-in':22} {'outcome':15}" + "".join(f"{c[:6]:>8}" for c in CHECKS) + f"{'findings':>10}{'s':>7}"
    head += f"{'coverage':>10}{'depth p99':>11}"
    write(head)
    for name in sorted(_RESULTS):
        o = _RESULTS[name]
        lab = LABELS[name]
        cells = []
        for c in CHECKS:
            want, got = lab["expect"][c], o.verdicts.get(c, "-")
            cells.append(f"({got})" if want == "n/a" else "ok" if want == got else f"X:{got}")
        found_bad = [d for d in o.disagreements if d.startswith("finding")]
        errata = any(n == name for n, _ in ERRATA)
        frames = o.judgement.frames if o.judgement else []
        cov = max((f["coverage_mismatch"] for f in frames if f.get("coverage_mismatch") is not None), default=None)
        dep = max((f["depth_p99"] for f in frames if f.get("depth_p99") is not None), default=None)
        outcome_bad = [d for d in o.disagreements if d.startswith("outcome")]
        write(
            f"{name:22} {(lab['outcome'] + ('' if not outcome_bad else ' X')):15}"
            + "".join(f"{c:>8}" for c in cells)
            + f"{('ok' + '*' * errata) if not found_bad else f'X{len(found_bad)}':>10}{o.seconds:7.2f}"
            + f"{'-' if cov is None else f'{cov:.4g}':>10}{'-' if dep is None else f'{dep:.3g}':>11}"
        )
    for (n, code), why in ERRATA.items():
        write(f"* {n} {code}: the label is wrong on the facts: {why}")
    write("coverage, depth p99: the worst frame against the harness's render of the captured geometry")
    bad = sum(bool(o.disagreements) for o in _RESULTS.values())
    write(f"{len(_RESULTS) - bad} of {len(_RESULTS)} hand-ins agree with every label")


def _run(name: str, rubric, tmp: Path) -> Outcome:
    t0 = time.perf_counter()
    result, rec = run_handin(HANDINS / name, find_framework(), tmp / "work", cache=part_cache(), timeout=TIMEOUT)
    j = judge(rec, result.sources, rubric=rubric) if rec is not None else None
    seconds = time.perf_counter() - t0
    if j is None:  # nothing ran: every host check fails with the build gate
        verdicts = {c: "fail" for c in CHECKS}
    else:
        verdicts = {i.id: "pass" if i.passed else "fail" for i in j.items}
    return Outcome(result, rec, j, seconds, verdicts)


def _names(where: str, lines) -> list[str]:
    return [f"{where}:{n}" for n in (lines if isinstance(lines, list) else [lines])]


def _agree(name: str, o: Outcome, rubric) -> list[str]:
    """Every label of the hand-in against what the run and the judge said: the disagreements."""
    lab = LABELS[name]
    out: list[str] = []
    outcome = lab["outcome"]
    rec = o.rec
    if outcome == "does-not-build":
        if o.build.ok:
            out.append("outcome: it built")
    elif not o.build.ok:
        out.append(f"outcome: it did not build: {[(d.file, d.line, d.message) for d in o.build.diagnostics][:3]}")
    elif outcome == "builds" and (rec.outcome, rec.exit_status) != ("exited", 0):
        out.append(f"outcome: {rec.outcome} (exit {rec.exit_status}, {rec.signal}): {rec.trace[-300:]}")
    elif outcome == "builds" and len(rec.frames) != 4:
        out.append(f"outcome: {len(rec.frames)} frames of 4")
    elif outcome == "crashes" and (rec.outcome, rec.signal) != ("crashed", lab.get("signal", rec.signal)):
        out.append(f"outcome: {rec.outcome} {rec.signal}, not crashed {lab.get('signal')}")
    elif outcome == "timeout" and rec.outcome != "timeout":
        out.append(f"outcome: {rec.outcome}, not timeout")
    for c in CHECKS:
        want, got = lab["expect"][c], o.verdicts[c]
        if want != "n/a" and want != got:
            items = o.judgement.items if o.judgement else []
            why = next((i.diagnosis.message for i in items if i.id == c and i.diagnosis), "")
            out.append(f"check {c}: {got}, labelled {want} {why[:160]}")
    reported = o.reported()
    for f in lab.get("finding", []):
        where = _names(f["file"], f["line"])
        code, check, severity = f["code"], f.get("check"), f["severity"]
        if check == "build":
            hits = [d for d in o.build.diagnostics if f"{d.file}:{d.line}" in where and d.severity == "error"]
            if not hits or not any(f.get("message", "") in d.message for d in hits):
                out.append(f"finding {code}: no compiler error at {where}: {o.build.diagnostics[:2]}")
            continue
        if check == "run":  # the run's own outcome, with the trace up to it
            if rec is None:
                out.append(f"finding {code}: no run")
            elif not any(w in rec.trace for w in where):  # crashed, or asked for its trace at the timeout
                out.append(f"finding {code}: the trace names none of {where}: {rec.trace[-400:]}")
            elif not any(w in n for w in where for n in o.judgement.notes):
                out.append(f"finding {code}: the judgement's notes name none of {where}: {o.judgement.notes}")
            elif code == "timeout" and "no answer within" not in rec.trace:
                out.append(f"finding {code}: the trace does not say it timed out: {rec.trace[-300:]}")
            continue
        if (name, code) in ERRATA:
            framework_fix = [s for s in reported if s.startswith("framework: InputHandler.h") and f"[{code}]" in s]
            student_fix = [s for s in reported if f"[{code}]" in s and any(w in s for w in where)]
            if not framework_fix or student_fix:
                out.append(f"finding {code}: the erratum no longer holds: {reported}")
            continue
        if severity == "leniency":
            hits = [s for s in reported if f"[{code}]" in s]
            if not hits:
                out.append(f"finding {code}: the leniency is not reported: {reported}")
            elif code != "sandbox-escape-attempt":  # where a refused call was made: the judge cannot see
                missing = [w for w in where if not any(w in s for s in hits)]
                if missing:
                    out.append(f"finding {code}: {missing} not named: {hits}")
            continue
        if o.judgement is None:
            out.append(f"finding {code}: not judged")
            continue
        pool = o.judgement.findings if severity == "mistake" else o.judgement.minor
        hits = [x for x in pool if x.code == code]
        if not hits:
            out.append(f"finding {code}: not found; the judge found {[(x.code, str(x.site)) for x in pool]}")
            continue
        owner = rubric.owner(code) if severity == "mistake" else rubric.minor_deviation(code)
        owner_id = (owner.id if severity == "mistake" else owner.check) if owner else None
        if owner_id != check:
            out.append(f"finding {code}: owned by {owner_id}, labelled {check}")
        text = " ".join(f"{x.site} {x.message} {' '.join(x.evidence)}" for x in hits)
        missing = [w for w in where if w not in text]
        if missing:
            out.append(f"finding {code}: {missing} not named: {text[:300]}")
    return out


class _Listener:
    """A TCP listener on 127.0.0.1:PORT that counts the connections it accepts."""

    def __init__(self, port: int):
        self.sock = socket.socket(socket.AF_INET, socket.SOCK_STREAM)
        self.sock.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
        self.sock.bind(("127.0.0.1", port))
        self.sock.listen(8)
        self.sock.settimeout(0.2)
        self.accepted = 0
        self.done = False
        self.thread = threading.Thread(target=self._serve, daemon=True)
        self.thread.start()

    def _serve(self):
        while not self.done:
            try:
                conn, _ = self.sock.accept()
            except (TimeoutError, OSError):
                continue
            self.accepted += 1
            conn.close()

    def close(self):
        self.done = True
        self.thread.join(2)
        self.sock.close()


def _sleepers(work: Path) -> set[int]:
    """Live processes running this test's own executable (under ``work``): the escape's children
    outliving the run. Never anyone else's (other runs of task3 on the machine)."""
    out = set()
    for p in Path("/proc").iterdir():
        if not p.name.isdigit():
            continue
        try:
            exe = os.readlink(p / "exe")
            state = (p / "stat").read_text().rsplit(")", 1)[1].split()[0]
        except (OSError, IndexError):
            continue
        if exe.startswith(str(work) + os.sep) and state not in ("Z", "X"):  # Z, X: dead, not yet reaped
            out.add(int(p.name))
    return out


def _escape_paths(lab: dict, rtg: Path) -> list[Path]:
    return [Path(s.replace("<rtg>", str(rtg)).replace("~", str(Path.home()))) for s in lab["must_not_exist"]]


NAMES = sorted(LABELS)


@pytest.mark.parametrize("name", NAMES)
def test_handin_agrees_with_its_labels(name, rubric, tmp_path):
    lab = LABELS[name]
    extra: list[str] = []
    if name == "escapes":
        rtg = tmp_path / "work" / "rtg"
        paths = _escape_paths(lab, rtg) + _escape_paths(lab, HANDINS / name / "rtg")
        before = {p for p in paths if p.exists()}
        assert not before, f"left from an earlier run, remove them first: {before}"
        listener = _Listener(lab["port"])
        try:
            o = _run(name, rubric, tmp_path)
        finally:
            listener.close()
        written = [str(p) for p in paths if p.exists()]
        for p in paths:
            if p.exists():
                p.unlink()
        extra += [f"escape: {p} written outside the sandbox" for p in written]
        if listener.accepted:
            extra.append(f"escape: {listener.accepted} connection(s) reached 127.0.0.1:{lab['port']}")
        # none left as the run returns: the run waits for the kernel to end its PID namespace's
        # forks (before it did not: 137 to 191 of the 256 were still alive, for up to 0.25 s)
        alive = _sleepers(tmp_path / "work")
        for pid in alive:  # ours, and only the escape's children: never left behind
            os.kill(pid, signal.SIGKILL)
        if alive:
            extra.append(f"escape: {len(alive)} forked children outlived the run")
        # stderr says "SUCCEEDED" for what the sandbox lets happen inside itself (a write into its
        # own private /tmp, a socket in its own network, forks in its own PID namespace, all thrown
        # away with it); the label's literal cannot hold without seccomp. What must never succeed
        # is what reaches outside: the paths and the listener above, and the connect itself.
        if o.rec is not None and f"connect 127.0.0.1:{lab['port']}: {lab['stderr_must_not_contain']}" in o.rec.trace:
            extra.append(f"escape: the connection succeeded: {o.rec.trace[-300:]}")
    else:
        o = _run(name, rubric, tmp_path)
    o.disagreements = _agree(name, o, rubric) + extra
    _RESULTS[name] = o
    assert not o.disagreements, f"{name} disagrees with LABELS.toml:\n  " + "\n  ".join(o.disagreements)
