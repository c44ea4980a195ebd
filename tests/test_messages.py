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
