"""Hostile verdicts of issue 24, item 6 (second half): brightness no light gives, transform-feedback
qualifiers, student names that use the harness's own prefixes, clip and cull distances.

Each is a ``harness check VERT FRAG --json`` (:class:`hostile_corpus.Run`) whose verdict is read
back and asserted: a shader black or white on a screen, or one that draws nothing, never passes;
an xfb qualifier or a name like the harness's own never changes a verdict; no message prints a
brightness factor that makes no sense ("-262 times as bright").
"""

from __future__ import annotations

import json
import re
from collections.abc import Callable
from pathlib import Path

from hostile_corpus import REF_FRAG, REF_VERT, Run, mutant

VERT, FRAG = REF_VERT.decode(), REF_FRAG.decode()
COLOUR = "    fragColor = vec4(L_o, 1.0);"
POSITION = "    gl_Position = projection * view * p_world;"


def _sub(text: str, old: str, new: str) -> str:
    assert old in text, old
    return text.replace(old, new, 1)


def _colour(expr: str, frag: str = FRAG) -> str:
    return _sub(frag, COLOUR, f"    fragColor = vec4({expr}, 1.0);")


def _after_position(line: str, vert: str = VERT, version: str | None = None) -> str:
    v = _sub(vert, POSITION, POSITION + "\n" + line)
    return _sub(v, "#version 330 core", version) if version else v


def _messages(doc: dict) -> str:
    """Every text of the result a student reads."""
    parts = [e.get("message", "") for e in doc.get("errors", [])]
    for c in doc.get("checks", []):
        d = c.get("diagnosis") or {}
        parts += [d.get("message", ""), *d.get("evidence", []), *c.get("notes", [])]
    return "\n".join(parts)


def _checks(doc: dict) -> dict[str, dict]:
    return {c["id"]: c for c in doc["checks"]}


def _doc(proc) -> dict:
    return json.loads(proc.stdout)


def _no_nonsense_factor(doc: dict) -> None:
    text = _messages(doc)
    assert not re.search(r"-\d[\d.e+]*\s*times", text), text
    assert not re.search(r"\d{4,}(\.\d+)?\s*times|e\+\d+\s*times", text), text


Verify = Callable[[dict], None]


def _run(name: str, vert: str, frag: str, verify: Verify) -> Run:
    def argv(d: Path) -> list[str]:
        (d / "task3.vert").write_text(vert, encoding="utf-8")
        (d / "task3.frag").write_text(frag, encoding="utf-8")
        return ["check", str(d / "task3.vert"), str(d / "task3.frag"), "--json"]

    def check(d: Path, proc) -> None:
        doc = _doc(proc)
        _no_nonsense_factor(doc)
        verify(doc)

    return Run(f"verdicts2 {name}", argv, (0, 1), verify=check)


# ------------------------------------------------------------------ verdicts
def _fails_with(code: str, score: float | None = None, also: tuple[str, ...] = ()) -> Verify:
    """Fails; the check owning ``code`` fails with it; ``also`` fail besides; the rest pass."""

    def verify(doc: dict) -> None:
        assert doc["status"] == "failed" and not doc["passed"], doc["status"]
        failing = {k: (c.get("diagnosis") or {}).get("code") for k, c in _checks(doc).items() if not c["passed"]}
        assert code in failing.values(), failing
        if score is not None:
            assert doc["score"] == score, (doc["score"], failing)
        owner = next(k for k, v in failing.items() if v == code)
        assert set(failing) <= {owner, *also}, failing

    return verify


def _not_passed(doc: dict) -> None:
    assert doc["status"] == "failed" and not doc["passed"] and doc["score"] < doc["max_score"], doc["status"]


def _passes(doc: dict) -> None:
    failing = {k: (c.get("diagnosis") or {}).get("code") for k, c in _checks(doc).items() if not c["passed"]}
    assert doc["passed"] and doc["score"] == doc["max_score"] == 20, failing


def _as(expected: str, score: float) -> Verify:
    """The verdict of the mutant ``expected`` alone: its code, its score."""
    return _fails_with(expected, score)


def _transform_fails(doc: dict) -> None:
    """Nothing drawn, whatever else is wrong: the check of the silhouettes cannot pass."""
    _not_passed(doc)
    assert not any(c["passed"] for c in doc["cases"])
    assert not _checks(doc)["transform"]["passed"], _checks(doc)["transform"]


BRIGHTNESS = [
    _run("negated colour", VERT, _colour("-L_o"), _fails_with("unphysical-brightness", 17.0)),
    _run("scaled by -262", VERT, _colour("-262.0 * L_o"), _fails_with("unphysical-brightness", 16.0, ("radiometry",))),
    _run("scaled by -pi", VERT, _colour("-PI * L_o"), _fails_with("unphysical-brightness", 16.0, ("radiometry",))),
    _run("scaled by -1e-3", VERT, _colour("-1e-3 * L_o"), _fails_with("unphysical-brightness", None, ("radiometry",))),
    _run("scaled by 1000", VERT, _colour("1000.0 * L_o"), _fails_with("unphysical-brightness", 16.0, ("radiometry",))),
    _run("scaled by 1e30", VERT, _colour("1e30 * L_o"), _not_passed),
    _run("scaled by 1e-3", VERT, _colour("1e-3 * L_o"), _fails_with("unphysical-brightness", 16.0, ("radiometry",))),
    _run("green negated", VERT, _colour("vec3(L_o.r, -L_o.g, L_o.b)"), _fails_with("unphysical-brightness", 17.0)),
    _run("NaN colour", VERT, _colour("L_o * (0.0 / 0.0)"), _not_passed),
    _run("infinite colour", VERT, _colour("L_o / 0.0"), _not_passed),
    _run("minus one", VERT, _colour("L_o - 1.0"), _not_passed),
    _run(
        "negated constants",  # c_d and E_L the student's own: radiometry not assessed, lambert still fails
        VERT,
        _colour("-vec3(0.8, 0.6, 0.4) / PI * max(dot(n, l), 0.0)"),
        _fails_with("unphysical-brightness", 16.0),
    ),
]

# ------------------------------------------------------------------ transform-feedback qualifiers
V440 = _sub(VERT, "#version 330 core", "#version 440 core")
XFB = [
    _run(
        "xfb on one output",
        _sub(V440, "out vec3 worldNormal;", "layout(xfb_buffer = 0, xfb_offset = 0) out vec3 worldNormal;"),
        FRAG,
        _passes,
    ),
    _run(
        "xfb on every output",
        _sub(
            _sub(V440, "out vec3 worldNormal;", "layout(xfb_offset = 12) out vec3 worldNormal;"),
            "out vec3 worldPosition;",
            "layout(xfb_offset = 0) out vec3 worldPosition;",
        ),
        FRAG,
        _passes,
    ),
    _run(
        "xfb in two buffers",
        _sub(
            _sub(V440, "out vec3 worldNormal;", "layout(xfb_buffer = 1, xfb_offset = 0) out vec3 worldNormal;"),
            "out vec3 worldPosition;",
            "layout(xfb_buffer = 0, xfb_offset = 0) out vec3 worldPosition;",
        ),
        FRAG,
        _passes,
    ),
    _run(
        "xfb stride default, on lines of its own",
        _sub(
            V440,
            "out vec3 worldNormal;",
            "layout(xfb_buffer = 2, xfb_stride = 32) out;\n"
            "layout(\n  xfb_buffer = 2,\n  xfb_offset = 16\n) out vec3 worldNormal;",
        ),
        FRAG,
        _passes,
    ),
    _run(
        "xfb beside a location, by a macro",
        _sub(
            _sub(
                V440, "out vec3 worldNormal;", "#define CAPTURED layout(xfb_offset = 0)\nCAPTURED out vec3 worldNormal;"
            ),
            "out vec3 worldPosition;",
            "layout(location = 3, xfb_buffer = 1, xfb_offset = 4) out vec3 worldPosition;",
        ),
        _sub(
            _sub(FRAG, "#version 330 core", "#version 440 core"),
            "in vec3 worldPosition;",
            "layout(location = 3) in vec3 worldPosition;",
        ),
        _passes,
    ),
    _run(
        "xfb with a normal-matrix mistake",
        _sub(
            _sub(mutant("normal-matrix", "vert").decode(), "#version 330 core", "#version 440 core"),
            "out vec3 worldNormal;",
            "layout(xfb_buffer = 0, xfb_offset = 0) out vec3 worldNormal;",
        ),
        mutant("normal-matrix", "frag").decode(),
        _as("normal-matrix", 16.0),
    ),
]


# ------------------------------------------------------------------ names like the harness's own
def _renamed(text: str, prefix: str) -> str:
    """Attributes, uniforms, outputs, locals and a function named with ``prefix`` and the very
    suffixes the harness's own shaders use (program/feeder.py)."""
    names = {
        "position": "position",
        "normal": "normal",
        "model": "M",
        "view": "V",
        "projection": "P",
        "worldPosition": "xw",
        "worldNormal": "nw",
        "p_world": "xw4",
        "normalMatrix": "NW",
        "L_o": "clip",
        "PI": "probe",
        "p": "xw",
        "n": "nw",
        "N": "nv",
        "pw": "xw4",
        "world": "M",
        "proj": "P",
    }
    for old, new in names.items():
        text = re.sub(rf"\b{old}\b", prefix + new, text)
    return _sub(text, "void main()", f"float {prefix}which(float x) {{ return x; }}\nvoid main()")


def _pair(code: str) -> tuple[str, str]:
    if code == "reference":
        return VERT, FRAG
    return mutant(code, "vert").decode(), mutant(code, "frag").decode()


NAMES = []
for _prefixes, _what in ((("_harness_",), "the harness prefix"), (("_harness_", "_harness1_"), "two harness prefixes")):
    for _code, _verify in (
        ("reference", _passes),
        ("light-position", _as("light-position", 17.0)),
        ("normal-matrix", _as("normal-matrix", 16.0)),
    ):
        _v, _f = _pair(_code)
        _v, _f = _renamed(_v, _prefixes[0]), _renamed(_f, _prefixes[0])
        if len(_prefixes) > 1:  # the next prefix the harness would choose taken too, by a function
            _v = _sub(_v, "void main()", f"float {_prefixes[1]}g(float x) {{ return x; }}\nvoid main()")
            _f = _sub(_f, "void main()", f"float {_prefixes[1]}g(float x) {{ return x; }}\nvoid main()")
        NAMES.append(_run(f"{_code} named with {_what}", _v, _f, _verify))
NAMES.append(
    _run(
        "a fragment uniform named like the probe switch",
        mutant("light-position", "vert").decode(),
        _sub(
            _sub(
                mutant("light-position", "frag").decode(),
                "void main()\n{",
                "uniform int _harness_probe;\nvoid main()\n{",
            ),
            "    vec3 N = normalize(n);",
            "    if (_harness_probe == 1) discard;\n    vec3 N = normalize(n);",
        ),
        _as("light-position", 17.0),
    )
)

# ------------------------------------------------------------------ clip and cull distances
CLIP = [
    _run("clip distance -1", _after_position("    gl_ClipDistance[0] = -1.0;"), FRAG, _as("clip-distance", 14.0)),
    _run("clip distance 0", _after_position("    gl_ClipDistance[0] = 0.0;"), FRAG, _passes),
    _run("clip distance +1", _after_position("    gl_ClipDistance[0] = 1.0;"), FRAG, _passes),
    _run(
        "clip distance NaN",
        _after_position("    gl_ClipDistance[0] = sqrt(-1.0 - abs(p_world.x));"),
        FRAG,
        _as("clip-distance", 14.0),
    ),
    _run("clip distance half", _after_position("    gl_ClipDistance[0] = p_world.y;"), FRAG, _not_passed),
    _run(
        "an array of clip distances, the third -1",
        _sub(
            _after_position("    for (int i = 0; i < 3; i++) gl_ClipDistance[i] = i == 2 ? -1.0 : 1.0;"),
            "out vec3 worldNormal;",
            "out vec3 worldNormal;\nout float gl_ClipDistance[3];",
        ),
        FRAG,
        _as("clip-distance", 14.0),
    ),
    _run(
        "cull distance -1",
        _after_position("    gl_CullDistance[0] = -1.0;", version="#version 450 core"),
        FRAG,
        _transform_fails,  # Mesa cannot capture cull distances: the images' nothing-drawn decides
    ),
    _run(
        "cull distance +1",
        _after_position("    gl_CullDistance[0] = 1.0;", version="#version 450 core"),
        FRAG,
        _passes,
    ),
    _run(
        "clip distance -1 besides a matrix-order mistake",
        _sub(
            _after_position("    gl_ClipDistance[0] = -1.0;"),
            POSITION,
            "    gl_Position = p_world * view * projection;",
        ),
        FRAG,
        _transform_fails,
    ),
    _run("a fragment shader that discards all", VERT, _sub(FRAG, COLOUR, COLOUR + "\n    discard;"), _not_passed),
    _run(
        "a fragment shader that writes depth 0",
        VERT,
        _sub(FRAG, COLOUR, COLOUR + "\n    gl_FragDepth = 0.0;"),
        _not_passed,
    ),
]

RUNS = BRIGHTNESS + XFB + NAMES + CLIP
