"""No report says two things that cannot both be true (issue 25, item 8): every fixture's
terminal report and JSON document read for the pairs of tests/contradictions.toml."""

from __future__ import annotations

import io
import json
import re
import tomllib
from pathlib import Path

import pytest
from helpers import SHADERS, pair

PAIRS = tomllib.loads((Path(__file__).parent / "contradictions.toml").read_text())["pair"]
FOLDERS = sorted(
    p for kind in ("variants", "compound", "mutants") for p in (SHADERS / kind).iterdir() if any(p.glob("*.vert"))
)


def contradictions(text: str) -> list[str]:
    """The pairs of :data:`PAIRS` that both hold in ``text``, with what matched."""
    found = []
    for p in PAIRS:
        a = [m for m in re.finditer(p["a"], text)]
        b = [m for m in re.finditer(p["b"], text)]
        if not a or not b:
            continue
        if "factor_a" in p:
            a = list(re.finditer(p["factor_a"], text)) or a
        ga = {k for m in a for k in m.groupdict()}
        gb = {k for m in b for k in m.groupdict()}
        if "name" in ga & gb:
            same = {m["name"] for m in a} & {m["name"] for m in b}
            if same:
                found.append(f"{p['why']}: {sorted(same)}")
        elif "factor" in ga & gb:
            fa, fb = {float(m["factor"]) for m in a}, {float(m["factor"]) for m in b}
            if any(abs(x - y) > p.get("rel", 0.0) * max(abs(x), abs(y)) for x in fa for y in fb):
                found.append(f"{p['why']}: {sorted(fa)} against {sorted(fb)}")
        else:
            found.append(f"{p['why']}: {a[0].group(0)!r} beside {b[0].group(0)!r}")
    return found


def test_the_pairs_are_found_where_they_are():
    """Each pair of the data, planted in a text of its own, is found; the harmless forms are not."""
    said = (
        "  normal_matrix <- nm (uniform mat4) taken as X (chosen by calibration)\n"
        "  note: your inputs read as the vertex outputs make sense: nm as view (calibration: world)\n"
    )
    assert contradictions(said)
    assert not contradictions(said.replace("nm as view", "other as view"))
    assert contradictions("your fragment shader is right here ... a constant colour: no light term")
    assert contradictions("brightness is [3.142, 3.142] ... brightness off (× 1.57 of c_d∘E_L/π)")
    assert not contradictions("brightness is [3.142, 3.142] ... brightness off (× 3.14 of c_d∘E_L/π)")
    assert contradictions("[unexplained] The images ... closest known mistake: gamma")


@pytest.mark.parametrize("folder", FOLDERS, ids=[f"{p.parent.name}/{p.name}" for p in FOLDERS])
def test_no_report_contradicts_itself(checked, folder):
    from harness.report.text import print_result

    result = checked(folder)
    vertex, fragment = pair(folder)
    out = io.StringIO()
    print_result(result, [], vertex, fragment, out=out, verbose=True)
    document = json.dumps(result.to_json(), ensure_ascii=False)
    assert not contradictions(out.getvalue()), out.getvalue()
    assert not contradictions(document)


@pytest.mark.parametrize("folder", FOLDERS, ids=[f"{p.parent.name}/{p.name}" for p in FOLDERS])
def test_every_runtime_finding_names_its_statement(checked, folder):
    """Issue 25, item 7: each failing check's diagnosis, each note and each vertex output carry the
    file and line of the statement they are about (a build failure's: its error's line, if any)."""
    result = checked(folder)
    doc = result.to_json()
    if result.status == "failed" and not any(e.kind in ("compile-error", "link-error") for e in result.errors):
        gate = result.checks[0].diagnosis if result.checks and not result.checks[0].passed else None
        for c in doc["checks"]:
            d = c["diagnosis"]
            if d is not None and not c["passed"] and gate is None:
                assert d["file"] and d["line"] and d["excerpt"], (c["id"], d)
            assert len(c["note_sources"]) == len(c["notes"])
            assert all(s is None or (s["file"] and s["line"]) for s in c["note_sources"])
    vertex = (doc["stages"] or {}).get("vertex") or {}
    for o in [vertex.get("position"), *(vertex.get("outputs") or [])]:
        if isinstance(o, dict):
            assert o["source"] and o["source"]["line"], o


def test_references_are_drawn_at_the_harness_brightness_where_the_students_is_black(checker, tmp_path):
    """A shader with constants of its own so dim that a screen shows the object black: the
    pictures show the harness's c_d E_L / pi, not black references beside "100% shaded differently"."""
    import numpy as np

    from harness.program.binding import HARNESS_SCALE
    from harness.submission.source import ShaderSource

    frag = (SHADERS / "reference" / "task3.frag").read_text(encoding="utf-8")
    dim = frag.replace("vec3 f_r = diffuseColor / PI;", "vec3 f_r = vec3(0.8, 0.6, 0.4) * 1e-4;")
    dim = dim.replace("f_r * lightColor *", "f_r *")
    assert dim != frag
    vertex = ShaderSource.from_file(SHADERS / "reference" / "task3.vert")
    result = checker.check(vertex, ShaderSource(dim, "dim.frag"), keep_images=True)
    assert result.expected_scale is None and max(result.fitted_scale) < 1e-3
    cid, case = next(iter(result.images.items()))
    drawn = checker.references("analytic")[cid].expected_colour(np.asarray(HARNESS_SCALE, float))
    assert np.array_equal(case.analytic, drawn) and float(case.analytic.max()) > 0.1  # at its own, < 1e-4
    assert "reference pictures" in result.interpretation
