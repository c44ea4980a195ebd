"""Hostile inputs of two classes the red team found (issue 24):

* the grader stopped (SIGSTOP, Ctrl-Z), alone or with its grading children, for several lengths
  past ``--timeout``: the time nobody used is never the student's (harness/batch/deadline.py);
* vertex outputs past what a vertex shader may hand on (GL_MAX_VARYING_COMPONENTS, 128): arrays
  of several sizes and types, many scalars, interface blocks holding arrays: the student's link
  error, never a crash of the capture's separable link (Mesa crashes past 256 packed components,
  harness/program/capture.py); outputs within the limit pass.
"""

from __future__ import annotations

import csv
import json
import os
import signal
import subprocess
import time
from pathlib import Path

from hostile_corpus import Run
from hostile_redteam import COLOUR, FRAG, POSITION, VERT, _check_json, _none_timed_out, _stored, _three


# ------------------------------------------------------------------ stopped runs
def _children(pid: int) -> list[int]:
    """The grading children of the batch ``pid`` (each in its own session)."""
    found = []
    for name in os.listdir("/proc"):
        if name.isdigit():
            try:
                with open(f"/proc/{name}/stat", "rb") as f:
                    text = f.read().decode("ascii", "replace")
            except OSError:
                continue
            if text[text.rfind(")") + 2 :].split()[1] == str(pid):
                found.append(int(name))
    return found


def _stopped(seconds: float, with_children: bool):
    """The run stopped once a row landed and continued ``seconds`` later; ``with_children``: its
    grading children too (a suspended or frozen machine), else the batch alone (Ctrl-Z stops the
    terminal's process group; the children run in their own sessions)."""

    def run(d: Path, cmd: list[str], env: dict[str, str]):
        p = subprocess.Popen(
            cmd, cwd=d, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, start_new_session=True
        )
        deadline = time.monotonic() + 240
        while time.monotonic() < deadline and p.poll() is None and _stored(d / "o") < 1:
            time.sleep(0.05)
        assert p.poll() is None, "the batch ended before it could be stopped"
        kids = _children(p.pid) if with_children else []
        os.killpg(p.pid, signal.SIGSTOP)
        for k in kids:
            os.kill(k, signal.SIGSTOP)
        time.sleep(seconds)
        for k in kids:
            os.kill(k, signal.SIGCONT)
        os.killpg(p.pid, signal.SIGCONT)
        out, err = p.communicate(timeout=240)
        return subprocess.CompletedProcess(cmd, p.returncode, out, err)

    return run


def _all_passed(d: Path, p) -> None:
    _none_timed_out(d, p)
    with open(d / "o" / "results.csv", encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["status"] for r in rows] == ["passed"] * 3, rows


RUNS: list[Run] = [
    Run(f"fixrun: grade stopped {s} s past --timeout 5{who}", _three, (0,), "", _all_passed, _stopped(s, kids))
    # past 3 times the time-out (the harness's ceiling) once, with the children stopped too: 20 s of wall time
    for s, kids, who in ((6, False, ""), (7, True, ", children too"), (20, True, ", children too"))
]


# ------------------------------------------------------------------ vertex outputs
def _with_output(decl: str, write: str, read_decl: str = "", read: str = "0.0"):
    """The reference pair with one more vertex output ``decl`` (written by ``write``), which the
    fragment shader declares (``read_decl``) and reads (``read``, times zero) where given."""
    vert = VERT.replace("out vec3 worldPosition;", f"{decl}\nout vec3 worldPosition;", 1).replace(
        POSITION, f"{POSITION}\n    {write}", 1
    )
    frag = FRAG.replace("in vec3 worldPosition;", f"in vec3 worldPosition;\n{read_decl}", 1).replace(
        COLOUR, f"    fragColor = vec4(L_o + ({read}) * 0.0, 1.0);", 1
    )
    return _check_json(vert, frag)


def _link_error(d: Path, p) -> None:
    doc = json.loads(p.stdout)
    assert doc["status"] == "failed", doc["status"]
    errors = [e for e in doc["errors"] if e["kind"] == "link-error"]
    assert errors and "GL_MAX_VARYING_COMPONENTS" in errors[0]["message"], doc["errors"]


def _passes(d: Path, p) -> None:
    doc = json.loads(p.stdout)
    assert doc["status"] == "passed" and doc["score"] == doc["max_score"], (doc["status"], doc["errors"])


_SCALARS = 200
_MANY = "\n".join(f"out float s{i};" for i in range(_SCALARS))
_MANY_WRITE = " ".join(f"s{i} = 1.0;" for i in range(_SCALARS))
_FEW = "\n".join(f"out float s{i};" for i in range(20))
_FEW_WRITE = " ".join(f"s{i} = float({i});" for i in range(20))

RUNS += [
    Run(
        f"fixrun: out {t}[{n}] read in the fragment shader",
        _with_output(
            f"{q}out {t} e[{n}];", f"e[gl_VertexID % {n}] = {t}(1.0);", f"{q}in {t} e[{n}];", f"float(e[1]{pick})"
        ),
        (1,),
        "",
        _link_error,
    )
    for q, t, n, pick in (
        ("", "float", 129, ""),
        ("", "float", 257, ""),  # the first size that crashed Mesa's separable link
        ("", "vec2", 129, ".x"),  # 258 packed components: crashed
        ("", "vec3", 300, ".x"),
        ("", "vec4", 256, ".x"),
        ("", "mat4", 64, "[0].x"),
        ("flat ", "int", 1000, ""),
    )
]
RUNS += [
    Run(
        "fixrun: out float[1000] the fragment shader never reads",
        _with_output("out float e[1000];", "e[gl_VertexID % 1000] = 1.0;"),
        (1,),
        "",
        _link_error,
    ),
    Run(
        "fixrun: two arrays of 200 and 57 floats (257 together)",
        _with_output(
            "out float a[200];\nout float b[57];",
            "a[gl_VertexID % 200] = 1.0; b[gl_VertexID % 57] = 1.0;",
            "in float a[200];\nin float b[57];",
            "a[0] + b[0]",
        ),
        (1,),
        "",
        _link_error,
    ),
    Run(
        "fixrun: an interface block holding float[300]",
        _with_output(
            "out Extra { float e[300]; } ex;",
            "ex.e[gl_VertexID % 300] = 1.0;",
            "in Extra { float e[300]; } ex;",
            "ex.e[2]",
        ),
        (1,),
        "",
        _link_error,
    ),
    Run(
        "fixrun: an array of interface blocks holding vec4[20]",
        _with_output("out Extra { vec4 e[20]; } ex[2];", "ex[1].e[gl_VertexID % 20] = vec4(1.0);"),
        (1,),
        "",
        _link_error,
    ),
    Run(
        f"fixrun: {_SCALARS} scalar outputs",
        _with_output(_MANY, _MANY_WRITE, "in float s7;", "s7"),
        (1,),
        "",
        _link_error,
    ),
    Run(
        "fixrun: #define'd size of a 500-float output",
        _with_output("#define N 500\nout float e[N];", "e[gl_VertexID % N] = 1.0;"),
        (1,),
        "",
        _link_error,
    ),
    # within the limit: graded like the reference (arrays are not captured, a note says so)
    Run(
        "fixrun: out float[16] read at one element",
        _with_output("out float e[16];", "e[gl_VertexID % 16] = 1.0;", "in float e[16];", "e[3]"),
        (0,),
        "",
        _passes,
    ),
    Run("fixrun: 20 scalar outputs", _with_output(_FEW, _FEW_WRITE, "in float s19;", "s19"), (0,), "", _passes),
    Run(
        "fixrun: an interface block holding vec4[8]",
        _with_output(
            "out Extra { vec4 e[8]; } ex;",
            "ex.e[gl_VertexID % 8] = vec4(1.0);",
            "in Extra { vec4 e[8]; } ex;",
            "ex.e[2].y",
        ),
        (0,),
        "",
        _passes,
    ),
]
