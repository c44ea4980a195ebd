"""The host section of every report (issue 23, item 6): a hand-in's result as the host judge
makes it (tests/host_recordings.py: the student's program as a Recording, frames rendered by
a real GLSL program on moderngl), judged by harness.judge.host.judge, its pictures made by
harness.judge.host_pictures.frame_images, written by the real report writers."""

from __future__ import annotations

import html
import io
import json
import math
import re
import xml.etree.ElementTree as ET

import numpy as np
import pytest
from host_recordings import LINES, maker, record, student
from test_report_browser import Watched, _all_images_loaded, _browser, need  # noqa: F401  (_browser: a fixture)

from harness.judge.host import judge
from harness.judge.host_pictures import frame_images
from harness.judge.rubric import load_rubric
from harness.report.gradescope import build_results
from harness.report.host_view import host_view, split_message
from harness.report.html import write_submission_report
from harness.report.junit import build_junit
from harness.report.text import print_result
from harness.result import CheckResult
from harness.scene.suite import load_suite
from harness.status import Status

HOST = ("buffers", "vao", "uniforms", "projection", "view", "animation", "draw")


@pytest.fixture(scope="module")
def rubric():
    return load_rubric(load_suite()).for_handin()


def graded(rubric, **mistakes) -> tuple[CheckResult, dict[str, tuple[str, str]]]:
    """A hand-in's CheckResult as the grading task makes it: the host checks, the judge's
    to_json in stages["host"], the frames' pictures in memory; and the C++ sources as shown."""
    s = student(**mistakes)
    rec = record(s)
    j = judge(rec, s.sources, rubric=rubric, ctx=maker().ctx)
    items = j.items
    passed = all(i.passed for i in items)
    r = CheckResult(
        passed=passed,
        status=Status.PASSED if passed else Status.FAILED,
        renderer="llvmpipe",
        checks=items,
        score=j.score,
        max_score=sum(i.max_points for i in items),
        stages={"host": j.to_json()},
    )
    r.host_images = frame_images(rec, ctx=maker().ctx)
    return r, {name: (name, text) for name, text in s.sources.items()}


@pytest.fixture(scope="module")
def correct(rubric):
    return graded(rubric)


@pytest.fixture(scope="module")
def failing(rubric):
    # three mistakes, three checks: integer division (projection), a swapped cross product
    # (view), a model matrix that never changes (animation)
    return graded(rubric, integer_aspect=True, view="swapped", animated=False)


def section(page: str) -> str:
    m = re.search(r'<section id="host">(.*?)</section>', page, re.S)
    assert m, "no host section"
    return m.group(1)


def text_of(fragment: str) -> str:
    return " ".join(html.unescape(re.sub(r"<[^>]+>", " ", fragment)).split())


def rows_of(fragment: str, table_class: str) -> list[list[str]]:
    m = re.search(rf'<table class="matrices {table_class}">(.*?)</table>', fragment, re.S)
    assert m, f"no {table_class} table"
    body = m.group(1).split("<tbody>", 1)[1]
    return [
        [text_of(c) for c in re.findall(r"<td[^>]*>(.*?)</td>", tr, re.S)]
        for tr in re.findall(r"<tr[^>]*>(.*?)</tr>", body, re.S)
    ]


def text_report(r: CheckResult) -> str:
    out = io.StringIO()
    print_result(r, [], None, None, out=out)
    return out.getvalue()


# ------------------------------------------------------------------ HTML


def test_a_correct_hand_in_shows_every_check_passed_its_matrices_and_frames(tmp_path, correct):
    r, sources = correct
    index = write_submission_report(r, tmp_path / "alice", sources=sources)
    page = index.read_text(encoding="utf-8")
    host = section(page)
    assert '<a href="#host">' in page
    for cid in HOST:
        row = re.search(rf'<tr class="(\w+)" data-check="{cid}">', host)
        assert row and row.group(1) == "pass", cid
    assert "Renderer.cpp:" not in host  # no finding, no line named
    # P per frame: eq. (4)'s fov, the aspect beside the viewport's, near, far, rebuilt exactly;
    # the resize to 600x600 before frame 2 is followed
    p = rows_of(host, "projection")
    assert [row[1] for row in p] == ["800 × 600", "800 × 600", "600 × 600", "600 × 600"]
    assert [row[2] for row in p] == ["60°"] * 4
    assert [row[3] for row in p] == ["1.333 (viewport 1.333)"] * 2 + ["1 (viewport 1)"] * 2
    assert [(row[4], row[5], row[6], row[7]) for row in p] == [("0.1", "100", "as eq. (4)", "0")] * 4
    # V: the camera at eq. (6)'s p_camera, unit rows at right angles, det +1, the object in front
    v = rows_of(host, "view")
    assert [row[1:6] for row in v] == [["(0.5, 1.5, 4)", "1, 1, 1", "0", "1", "-4.301 (in front)"]] * 4
    assert "Model matrix M: M changes between frames" in text_of(host)
    # each frame: the student's, the harness's render, the difference; the PNGs are there
    frames = re.findall(r'<article class="card case host-frame (\w+)" id="host-frame-(\d)">(.*?)</article>', host, re.S)
    assert [(css, n) for css, n, _ in frames] == [("passed", str(i)) for i in range(4)]
    for _, n, body in frames:
        srcs = re.findall(r'<img src="([^"]+)" alt="([^"]+)"', body)
        assert [a for _, a in srcs] == [
            f"Your frame, frame {n}",
            f"The harness&#39;s render of your scene, frame {n}",
            f"Difference, frame {n}",
        ]
        for src, _ in srcs:
            assert (index.parent / src).stat().st_size > 200
    # the difference of a correct frame is black: the silhouettes are the same and the depths
    # differ by at most 1.8e-7 (host.toml: three 24-bit steps), 1.8e-4 of the limit: under one
    # 8-bit step of the picture
    assert all(float(ims.difference.max()) < 1 / 255 for ims in r.host_images.values())


def test_a_failing_hand_in_names_the_cpp_line_and_code_of_every_finding(tmp_path, failing):
    r, sources = failing
    page = write_submission_report(r, tmp_path / "bob", sources=sources).read_text(encoding="utf-8")
    host = section(page)
    found = r.stages["host"]["findings"]
    assert {f["code"] for f in found} == {"integer-aspect", "cross-swapped", "static-model"}
    for f in found:
        assert f["file"] == "Renderer.cpp" and isinstance(f["line"], int)
        excerpt, _ = split_message(f["message"], f["file"], f["line"])
        assert excerpt, f  # the judge quoted the code at the line
        shown = f'<span class="mono loc">{f["file"]}:{f["line"]}</span> <code>{html.escape(excerpt)}</code>'
        assert shown in host, shown
        # the student's own line, highlighted, with the finding under it
        line = sources["Renderer.cpp"][1].splitlines()[f["line"] - 1].strip()
        hit = re.search(rf'<tr class="hit"><td class="ln">{f["line"]}</td><td>(.*?)</td></tr>', host)
        assert hit and html.unescape(hit.group(1)).strip() == line
    assert [f["line"] for f in found] == [LINES["aspect"], LINES["cross"], 35]
    for cid, css in [("projection", "fail"), ("view", "fail"), ("animation", "fail"), ("draw", "pass")]:
        assert re.search(rf'<tr class="{css}" data-check="{cid}">', host), cid
    # the integer division: P's aspect 1 at 800x600 where the viewport's is 1.333, marked
    p = rows_of(host, "projection")
    assert p[0][3] == "1 (viewport 1.333)" and p[0][7] == "not rebuilt: see the finding"
    assert re.search(r'<tr class="bad"><td>0</td><td>800 × 600</td><td>60°</td><td class="bad">1 \(viewport', host)
    assert p[2][3] == "1 (viewport 1)" and p[2][7] == "0"  # at 600x600 integer division happens to be right
    words = text_of(host)
    assert "Renderer.cpp:18: integer division, aspect 1 for an 800x600 viewport (eq. 3)" in words
    assert "Model matrix M: Renderer.cpp:35: the model matrix is the same in all 4 frames" in words


def test_the_frames_show_where_the_student_differs_from_the_harness(tmp_path, rubric):
    """A missing transpose: the frames are drawn with the matrices GLSL receives, not those the
    math library means; the difference picture is yellow where the silhouettes differ."""
    r, sources = graded(rubric, transpose=False)
    host = section(write_submission_report(r, tmp_path / "carol", sources=sources).read_text(encoding="utf-8"))
    assert "drawn with your matrices as GLSL receives them" in text_of(host)
    assert re.findall(r'<article class="card case host-frame (\w+)"', host) == ["failed"] * 4
    diff = r.host_images[0].difference
    assert float(np.mean(diff == 1.0)) > 0.01  # the judge measured a coverage mismatch of 0.975
    assert r.stages["host"]["frames"][0]["coverage_mismatch"] > 0.5


def test_a_report_from_the_stored_json_has_the_tables_and_says_the_pictures_are_missing(tmp_path, failing):
    r, _ = failing
    doc = json.loads(json.dumps(r.to_json()))
    assert "host_images" not in doc and doc["stages"]["host"]["findings"]
    back = CheckResult.from_json(doc)
    assert back.host_images == {}
    host = section(write_submission_report(back, tmp_path / "dave").read_text(encoding="utf-8"))
    assert host.count("No pictures of this frame") == 4
    assert "Renderer.cpp:18</span> <code>float(viewport_width / viewport_height)</code>" in host
    assert rows_of(host, "projection")[0][3] == "1 (viewport 1.333)"


def test_without_a_host_stage_there_is_no_host_section_anywhere(tmp_path, failing):
    r, _ = failing
    plain = CheckResult.from_json({**r.to_json(), "stages": {}})
    assert host_view(plain) is None
    page = write_submission_report(plain, tmp_path / "erin").read_text(encoding="utf-8")
    assert 'id="host"' not in page and 'href="#host"' not in page
    assert "What your program did" not in text_report(plain)
    assert "Your projection matrix" not in ET.tostring(build_junit([("erin", plain)]), encoding="unicode")
    assert all("Your projection matrix" not in t["output"] for t in build_results(plain)["tests"])


# ------------------------------------------------------------------ text, JUnit, Gradescope


def test_terminal_text_names_every_finding_and_prints_the_tables(correct, failing):
    ok = text_report(correct[0])
    assert "What your program did (C++, eqs. (3)-(6))" in ok
    assert all(f"  ✓ {cid}:" in ok for cid in HOST)
    assert "    2      600 × 600  60°              1 (viewport 1)" in ok
    out = text_report(failing[0])
    for f in failing[0].stages["host"]["findings"]:
        excerpt, words = split_message(f["message"], f["file"], f["line"])
        assert f"      {f['file']}:{f['line']} `{excerpt}`: {words}" in out
    assert "  ✗ 0      800 × 600  60°              1 (viewport 1.333)" in out
    assert "  ✗ projection:" in out and "  ✓ draw:" in out


def test_junit_and_gradescope_carry_the_findings_and_the_matrices(failing):
    r, _ = failing
    xml = ET.tostring(build_junit([("bob", r)]), encoding="unicode")
    results = build_results(r)
    by_tag = {t["tags"][0]: t for t in results["tests"]}
    for text in (xml, by_tag["projection"]["output"]):
        assert "Renderer.cpp:18 `float(viewport_width / viewport_height)`" in text
        assert "Your projection matrix P against eq. (4):" in text
        assert "✗ 0      800 × 600  60°              1 (viewport 1.333)" in text
    assert "Your view matrix V against eqs. (5)-(6):" in by_tag["view"]["output"]
    assert "Renderer.cpp:26 `cross(up, w)`" in by_tag["view"]["output"]
    assert "Model matrix M: Renderer.cpp:35" in by_tag["animation"]["output"]
    assert "frame 3 (600 × 600): silhouette mismatch 0" in by_tag["draw"]["output"]
    assert results["score"] == r.score == 4.0


def test_matrix_table_values_follow_the_students_mistakes(rubric):
    """fov in degrees passed as radians, and w left unnormalized: the table shows the student
    the numbers their own matrices give."""
    r, _ = graded(rubric, degrees_as_radians=True, fov_deg=45, view="unnormalized")
    v = host_view(r)
    assert v is not None and v.projection is not None and v.view is not None
    # 45 taken as radians: 1 / P[1][1] = tan(22.5 rad) = 0.558, read by eq. (4) as tan(beta / 2)
    assert math.degrees(2 * math.atan(abs(math.tan(45 / 2)))) == pytest.approx(58.31, abs=0.01)
    assert v.projection.rows[0].cells[2].text == "58.31°"
    assert v.projection.rows[0].bad
    lengths = v.view.rows[0].cells[2]
    # |w| = |p_camera - p_lookat| = 4.301, and v = w x u as long
    assert lengths.text == "1, 4.301, 4.301" and lengths.bad
    assert all(f.where.startswith("Renderer.cpp:") for f in v.findings)


def test_no_host_pictures_without_a_picture_folder(failing):
    v = host_view(failing[0])
    assert v is not None and all(f.pictures is None for f in v.frames) and v.legend_src == ""


# ------------------------------------------------------------------ in a real browser


@pytest.mark.browser
def test_host_section_in_chromium(_browser, tmp_path, failing):  # noqa: F811  (the imported fixture)
    """The host section of a failing hand-in's report in headless Chromium: it renders, every
    picture loads, the C++ line of each finding is on screen, the P table's bad cell stands out."""
    browser = need(_browser)
    r, sources = failing
    index = write_submission_report(r, tmp_path / "bob", sources=sources)
    w = Watched(browser)
    page = w.open(index)
    assert _all_images_loaded(page) == []
    host = page.locator("#host")
    assert host.is_visible()
    pictures = host.locator("article.host-frame img")
    assert pictures.count() == 12  # 4 frames: yours, the harness's, the difference
    for i in range(pictures.count()):
        assert pictures.nth(i).evaluate("e => e.naturalWidth") == 240
        box = pictures.nth(i).bounding_box()
        assert max(box["width"], box["height"]) >= 180  # shown in its 240 x 180 frame, not a thumbnail
    for f in r.stages["host"]["findings"]:
        assert host.locator(".finding .loc", has_text=f"{f['file']}:{f['line']}").first.is_visible()
    bad = host.locator("table.matrices.projection td.bad").first
    normal = host.locator("table.matrices.projection tr:not(.bad) td").nth(3)
    assert bad.inner_text().startswith("1 (viewport 1.333)")
    assert bad.evaluate("e => getComputedStyle(e).color") != normal.evaluate("e => getComputedStyle(e).color")
    # the source excerpt does not push the page sideways: the section fits the window
    assert page.evaluate("document.documentElement.scrollWidth") <= 1200
    host.screenshot(path=str(tmp_path / "host-section.png"))
    assert (tmp_path / "host-section.png").stat().st_size > 20_000
    assert w.problems == [] and w.remote == []
    w.close()
