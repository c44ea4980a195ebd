"""The submission report, the class index and the image helpers, checked on real files.

The results are real: the session's checker checks shader pairs under shaders/ (see
report_fixtures); time-outs, crashes and harness errors are built as harness.batch builds them."""

from __future__ import annotations

import re
import xml.etree.ElementTree as ET
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest
import report_fixtures as rf
from report_fixtures import XSS, XSS_IMG, XSS_SCRIPT, sphere

from harness import imagefile
from harness.atomic import MARKER
from harness.report import images as imaging
from harness.report.class_index import IndexEntry, safe_href, write_class_index
from harness.report.html import write_submission_report
from harness.status import HARNESS_PROBLEM


@pytest.fixture(scope="module")
def real(checker):
    return rf.RealResults(checker)


VOID = {"meta", "img", "br", "hr", "link", "input", "col", "wbr", "source", "area", "base"}


class Page(HTMLParser):
    """Collects elements and checks that the document nests properly."""

    def __init__(self, text: str):
        super().__init__(convert_charrefs=True)
        self.stack: list[str] = []
        self.elements: list[tuple[str, dict[str, str | None]]] = []
        self.problems: list[str] = []
        self.text_parts: list[str] = []
        self.feed(text)
        self.close()
        if self.stack:
            self.problems.append(f"unclosed: {self.stack}")

    def handle_starttag(self, tag, attrs):
        self.elements.append((tag, dict(attrs)))
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if tag in VOID:
            return
        if not self.stack or self.stack[-1] != tag:
            self.problems.append(f"</{tag}> closes {self.stack[-1:] or 'nothing'}")
            if tag in self.stack:
                while self.stack.pop() != tag:
                    pass
        else:
            self.stack.pop()

    def handle_data(self, data):
        self.text_parts.append(data)

    @property
    def text(self) -> str:
        return " ".join(" ".join(self.text_parts).split())

    def all(self, tag: str) -> list[dict[str, str | None]]:
        return [a for t, a in self.elements if t == tag]


def parse(path: Path) -> Page:
    p = Page(path.read_text(encoding="utf-8"))
    assert p.problems == [], p.problems
    return p


def assert_safe(page: Page, raw: str):
    """No script elements, no event-handler attributes, no remote URLs, CSP present."""
    assert page.all("script") == [] or all(s.get("src") == "index-assets/sort.js" for s in page.all("script"))
    for tag, attrs in page.elements:
        for k, v in attrs.items():
            assert not k.lower().startswith("on"), (tag, k, v)
            if k in ("src", "href") and v:
                assert not re.match(r"^\s*(javascript|https?|data|//)", v, re.IGNORECASE) or (
                    k == "src" and v.startswith("data:image/")
                ), (tag, k, v)
    metas = [m for m in page.all("meta") if (m.get("http-equiv") or "").lower() == "content-security-policy"]
    assert len(metas) == 1
    csp = metas[0]["content"]
    assert "default-src 'none'" in csp and "img-src 'self' data:" in csp
    assert "'unsafe-inline'" not in csp.split("script-src")[1].split(";")[0]
    assert XSS_SCRIPT not in raw and XSS_IMG not in raw


# ------------------------------------------------------------------------------ imaging


def test_exr_round_trip_is_exact_and_png_is_clamped(tmp_path):
    img, _ = sphere(64, 48, gain=3.0)  # values above 1
    imagefile.write_image(tmp_path / "a.exr", img)
    back = imagefile.read_image(tmp_path / "a.exr")
    assert back.shape == (64, 48, 3) and back.dtype == np.float32
    assert np.array_equal(back, img)
    imagefile.write_image(tmp_path / "a.png", img)
    png = imagefile.read_image(tmp_path / "a.png")
    assert png.max() <= 1.0 and np.allclose(png, np.round(np.clip(img, 0, 1) * 255) / 255, atol=1e-6)
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []  # no temp files left


def test_uint8_conversion_is_a_plain_clamp():
    a = np.array([[[-0.5, 0.0, 0.5], [1.0, 2.0, np.nan]]], np.float32)
    assert imagefile.to_uint8(a).tolist() == [[[0, 0, 128], [255, 255, 0]]]


def test_thumbnail_long_side_and_orientation():
    img = np.zeros((200, 100, 3), np.float32)
    img[:20] = 1.0  # a white band at the top stays at the top
    t = imaging.thumbnail(img, 144)
    assert t.shape == (144, 72, 3)
    assert t[:10].mean() > 0.9 and t[-10:].mean() < 0.01
    small = imaging.thumbnail(np.ones((16, 16, 1), np.float32), 144)
    assert small.shape == (144, 144, 3)


def test_heatmap_black_where_equal_and_bright_where_different():
    a, _ = sphere(64, 64)
    b = a.copy()
    b[:, 32:] += 0.5
    h = imaging.diff_heatmap(a, b)
    assert h.shape == (64, 64, 3)
    assert h[:, :32].max() < 0.01  # inferno(0) is (nearly) black
    assert h[:, 40:].mean(axis=(0, 1))[0] > 0.9  # inferno(1) is bright yellow
    u8 = imagefile.to_uint8(h)
    assert u8.dtype == np.uint8


def test_heatmap_in_the_box_of_what_is_drawn_is_the_whole_heatmap():
    a, cov_a = sphere(64, 64)
    b = np.zeros_like(a)
    cov_b = np.zeros((64, 64), bool)
    cov_b[20:50, 5:30] = True
    b[cov_b] = 0.7
    drawn = cov_a | cov_b
    np.testing.assert_array_equal(imaging.diff_heatmap(a, b, drawn=drawn), imaging.diff_heatmap(a, b))
    zero = np.zeros_like(a)
    empty = imaging.diff_heatmap(zero, zero, drawn=np.zeros((64, 64), bool))
    np.testing.assert_array_equal(empty, imaging.diff_heatmap(zero, zero))


# ------------------------------------------------------------------------------ submission report


def _images_ok(out: Path, page: Page):
    srcs = [a["src"] for a in page.all("img")]
    assert srcs
    for s in srcs:
        assert s.startswith("img/") and (out / s).is_file(), s
        im = imagefile.read_image(out / s)
        assert max(im.shape[:2]) <= 160
    return srcs


def _articles(raw: str) -> list[str]:
    """Each case's <article> markup, in page order."""
    return re.findall(r"<article .*?</article>", raw, re.DOTALL)


def _metric_rows(article: str) -> list[tuple[bool, str, str]]:
    """(marked bad, metric, value) for each row of a case's metrics table."""
    return [
        (cls is not None and "bad" in cls, name, value)
        for cls, name, value in re.findall(
            r'<tr(?: class="([^"]*)")?><td class="mono">([^<]*)</td><td class="num">([^<]*)</td></tr>', article
        )
    ]


def test_passing_report(tmp_path, real):
    r = real.passing()
    index = write_submission_report(r, tmp_path / "alice")
    assert index == tmp_path / "alice" / "index.html"
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert_safe(page, raw)
    assert "PASSED" in page.text and "20 / 20 points" in page.text
    assert "All assessed checks pass." in page.text
    srcs = _images_ok(index.parent, page)
    assert len(srcs) == 4 * len(r.cases) + 1  # four pictures per case and the colour scale
    assert r.renderer and r.renderer in page.text and "llvmpipe" in page.text
    assert r.harness_version in page.text and "Time taken" in page.text
    for b in r.bindings:
        assert b.name in page.text and b.role in page.text
    assert f"Scene suite: {r.suite['name']}" in page.text
    assert r.not_assessed[0] in page.text  # the C++ side, graded by the TA
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # temp dir renamed away


def test_a_check_graded_by_hand_is_shown_as_not_assessed(tmp_path, real):
    r = real.unassessed()
    page = parse(write_submission_report(r, tmp_path / "hardcoded"))
    assert "NOT ASSESSED" in page.text and "Graded by your TA." in page.text
    assert "your shader's colours are constants" in page.text
    assert f"{r.score:g} / {r.max_score:g} points" in page.text


def test_failed_report_puts_failing_case_first_and_explains(tmp_path, real):
    r = real.failing()
    failing = [c.id for c in r.cases if not c.passed]
    passing = [c.id for c in r.cases if c.passed]
    r.images[passing[0]].pyrender = None  # a case without the pyrender picture
    del r.images[passing[1]]  # a case without pictures
    index = write_submission_report(r, tmp_path / "carol", title="carol — Assignment 3")
    page = parse(index)
    text = page.text
    assert "FAILED" in text and "16 / 20 points" in text
    d = r.main_diagnosis
    assert d.message in text and d.hint in text
    articles = page.all("article")
    assert [a["data-passed"] for a in articles] == ["false"] * len(failing) + ["true"] * len(passing)
    anchors = {c.id: f"case-{i}" for i, c in enumerate(r.cases)}
    assert [a["id"] for a in articles[: len(failing)]] == [anchors[c] for c in failing]
    first = next(c for c in r.cases if c.id == failing[0])
    article = _articles(index.read_text(encoding="utf-8"))[0]
    assert article.index(f"<h3>{first.id}</h3>") < article.index(first.purpose)  # heading, then purpose
    assert "not rendered" in text
    assert "No images for this case." in text
    for c in r.cases:
        for f in c.failures:
            assert f in text
    srcs = _images_ok(index.parent, page)
    assert sum(1 for s in srcs if s.endswith("-diff.png")) == len(r.cases) - 1
    # the failing rubric row links to its cases
    hrefs = {a.get("href") for a in page.all("a")}
    assert {f"#{anchors[c]}" for c in next(c for c in r.checks if not c.passed).cases} <= hrefs
    assert "<title>carol — Assignment 3</title>" in index.read_text(encoding="utf-8")


def test_a_metric_over_its_limit_is_marked_on_a_real_failing_report(tmp_path, real, suite):
    r = real.failing()
    limits = {k: t.value for k, t in suite.thresholds.items()}
    raw = write_submission_report(r, tmp_path / "marked", limits=suite.thresholds).read_text(encoding="utf-8")
    articles = _articles(raw)
    bad_rows = []
    for case, article in zip(sorted(r.cases, key=lambda c: c.passed), articles):
        assert f"<h3>{case.id}</h3>" in article
        for bad, name, _ in _metric_rows(article):
            over = name in limits and case.metrics[name] > limits[name]
            assert bad == (over and not case.passed), (case.id, name)
            bad_rows += [(case.id, name)] if bad else []
    assert bad_rows and {n for _, n in bad_rows} == {"shading_bad_fraction"}, bad_rows
    assert '<tr class="bad"><td class="mono">shading_bad_fraction</td>' in raw
    # the limits may also come with the result (as recorded thresholds), never from metric names
    r.suite["thresholds"] = limits
    recorded = write_submission_report(r, tmp_path / "recorded").read_text(encoding="utf-8")
    assert recorded.count('<tr class="bad">') == len(bad_rows)
    del r.suite["thresholds"]
    unmarked = write_submission_report(r, tmp_path / "unmarked").read_text(encoding="utf-8")
    assert '<tr class="bad">' not in unmarked


def test_compile_error_shown_under_its_source_line(tmp_path, real):
    r = real.compile_error()
    err = r.errors[0]
    assert err.line == 20 and err.stage == "fragment"
    index = write_submission_report(r, tmp_path / "bob", sources=rf.shown_sources(rf.COMPILE_ERROR))
    raw = index.read_text(encoding="utf-8")
    parse(index)
    # line 20 of the fragment shader is highlighted, the compiler's message right under it
    m = re.search(
        r'<tr class="hit"><td class="ln">20</td><td>(.*?)</td></tr>'
        r'<tr class="note"><td class="ln">▲</td><td>(.*?)</td></tr>',
        raw,
    )
    assert m, raw
    assert "vec3 f_r = diffuseColor / PI;" in m.group(1)
    assert "syntax error" in m.group(2)
    assert '<td class="ln">19</td><td>    vec3 l = normalize(lightPosition - worldPosition)</td>' in raw
    assert "did not compile" in raw
    assert "FAILED" in raw and "0 / 20 points" in raw


def test_compile_error_reads_sources_from_result_paths(tmp_path, real):
    r = real.compile_error()
    assert Path(r.sources["fragment"]).is_file()
    index = write_submission_report(r, tmp_path / "rep")
    assert '<tr class="hit"><td class="ln">20</td>' in index.read_text(encoding="utf-8")


@pytest.mark.parametrize(
    "make,label", [(rf.harness_error_result, "HARNESS ERROR"), (rf.crashed_result, "GRADER CRASHED")]
)
def test_harness_problems_are_never_the_students_fault(tmp_path, make, label):
    r = make()
    index = write_submission_report(r, tmp_path / "dave")
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert label in page.text
    assert '<div class="verdict error" role="status">' in raw
    assert "score not available" in page.text and "points" not in page.text
    assert HARNESS_PROBLEM in page.text
    assert r.errors[0].message in page.text  # what the harness said, for the TA


def test_a_timeout_is_the_students_failure_with_the_time_limit(tmp_path):
    index = write_submission_report(rf.timeout_result(6), tmp_path / "erin")
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert "TIMED OUT" in page.text
    assert '<div class="verdict fail" role="status">' in raw and "score not available" not in page.text
    summary = raw.split('<section class="card summary fail">')[1].split("</section>")[0]
    assert "within the time limit of 6 s" in summary and "endless or very heavy loop" in summary
    assert "if your shader has no such loop, tell your TA" in summary
    assert "not your fault" not in page.text and "not counted against you" not in page.text


def test_report_replaces_an_earlier_one_atomically(tmp_path, real):
    out = tmp_path / "rep"
    write_submission_report(real.failing(), out)
    stale = out / "img" / "999-stale.png"
    stale.write_bytes(b"old")
    index = write_submission_report(real.passing(), out)
    assert "PASSED" in index.read_text(encoding="utf-8")
    assert not stale.exists() and (out / MARKER).exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # no temp or old dirs left


def test_report_refuses_to_replace_a_foreign_directory(tmp_path, real):
    out = tmp_path / "homework"
    out.mkdir()
    (out / "precious.txt").write_text("keep me")
    with pytest.raises(FileExistsError):
        write_submission_report(real.compile_error(), out)
    assert (out / "precious.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["homework"]
    empty = tmp_path / "empty"
    empty.mkdir()
    assert write_submission_report(real.compile_error(), empty).is_file()


def test_forty_case_report_stays_small(tmp_path, real):
    r = real.failing()
    assert len(r.cases) == len(r.images) == 40
    index = write_submission_report(r, tmp_path / "big")
    total = sum(f.stat().st_size for f in index.parent.rglob("*") if f.is_file())
    assert total < 3_000_000, total
    page = parse(index)
    passed = [a["data-passed"] for a in page.all("article")]
    assert passed == sorted(passed)  # every failing case before every passing one
    assert len(page.all("img")) == 40 * 4 + 1  # + the colour-scale legend


def test_everything_from_the_submission_is_escaped(tmp_path, real):
    index = write_submission_report(rf.xss_result(real.failing()), tmp_path / "evil", sources=rf.xss_sources())
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert_safe(page, raw)
    assert "&lt;script&gt;window.__pwned=1&lt;/script&gt;" in raw
    assert XSS in page.text.replace("\ufffd", "")  # shown, as text
    assert "\x1b" not in raw and "\x00" not in raw


# ------------------------------------------------------------------------------ class index


def _entries(tmp_path: Path, real) -> list[IndexEntry]:
    made = [
        ("alice", real.passing(), None),
        ("bob", real.compile_error(), rf.shown_sources(rf.COMPILE_ERROR)),
        ("carol", real.failing(), None),
        ("dave", rf.harness_error_result(), None),
        ("erin", rf.timeout_result(), None),
    ]
    out = []
    for name, r, src in made:
        write_submission_report(r, tmp_path / name, sources=src)
        out.append(IndexEntry(name, r, f"{name}/index.html"))
    out.append(IndexEntry(XSS, rf.xss_result(real.failing()), None))
    return out


def test_class_index(tmp_path, real):
    entries = _entries(tmp_path, real)
    index = write_class_index(entries, tmp_path)
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert_safe(page, raw)
    rows = raw.split("<tbody>")[-1]
    assert rows.count("<tr") == len(entries)
    hrefs = [a["href"] for a in page.all("a")]
    assert hrefs == ["alice/index.html", "bob/index.html", "carol/index.html", "dave/index.html", "erin/index.html"]
    for h in hrefs:
        assert (tmp_path / h).is_file()
    for img in page.all("img"):  # the charts: SVG that draws and neither runs nor loads anything
        svg = ET.parse(tmp_path / img["src"]).getroot()
        assert svg.tag == "{http://www.w3.org/2000/svg}svg" and int(svg.get("width")) > 300
        assert not [e for e in svg.iter() if e.tag.endswith(("script", "image", "foreignObject", "a"))]
        assert not [k for e in svg.iter() for k in e.attrib if k.endswith("href") or k.startswith("on")]
    assert (tmp_path / "index-assets" / "sort.js").is_file()
    text = page.text
    assert entries[2].result.main_diagnosis.message in text
    assert entries[1].result.main_diagnosis.message in text  # "A shader does not compile."
    assert HARNESS_PROBLEM in text
    assert "within the time limit of 6 s" in text  # erin's time-out, her own failure
    stats = {label: n for n, label in re.findall(r'<div class="n">([^<]*)</div><div class="l">([^<]*)</div>', raw)}
    assert stats == {
        "submissions": "6",
        "passed": "1",
        "failed": "4",
        "harness errors": "1",
        "median score": "80%",
    }  # the time-out counts as failed
    # per-check failure rates over the graded submissions with checks: the normals check fails
    # for bob (did not compile), carol and the XSS submission, and passes for alice
    normals = next(c for c in entries[0].result.checks if c.id == "normals")
    assert re.search(rf"{re.escape(normals.title)} normals 3/4 75%", text), text
    # rewriting keeps the submissions' own reports
    write_class_index(entries[:2], tmp_path)
    assert (tmp_path / "carol" / "index.html").is_file()


def test_safe_href_cannot_escape_to_a_scheme_or_host():
    assert safe_href("javascript:alert(1)") == "javascript%3Aalert%281%29"
    assert safe_href("//evil.example/x") == "evil.example/x"
    assert safe_href('a"><script>/index.html') == "a%22%3E%3Cscript%3E/index.html"
    assert safe_href(None) is None and safe_href("") is None


def test_class_index_with_no_entries(tmp_path):
    index = write_class_index([], tmp_path / "empty")
    page = parse(index)
    assert "0 submission(s)" in page.text


# ------------------------------------------------------------------------------ the fragment stage (issue 12)


def _section(raw: str, anchor: str) -> str:
    start = raw.index(f'id="{anchor}"')
    return raw[start : raw.index("</section>", start)]


def test_report_shows_what_the_fragment_shader_computes(tmp_path):
    r = rf.fragment_result(rf.fragment_stage_doc(), check_notes=["ambient: charged to this check"])
    r.stages["vertex"] = {
        "position": {"name": "gl_Position", "type": "vec4", "meaning": "clip-space position P·V·M·p", "correct": True}
    }
    index = write_submission_report(r, tmp_path / "r")
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert_safe(page, raw)
    assert raw.index('id="vertex-stage"') < raw.index('id="fragment-stage"')
    hrefs = [a.get("href") for a in page.all("a")]
    assert hrefs.index("#vertex-stage") + 1 == hrefs.index("#fragment-stage")
    section = _section(raw, "fragment-stage")
    assert "What your fragment shader computes" in section
    assert section.count('<tr class="pass">') == 1 and section.count('<tr class="fail">') == 2
    assert section.count('<tr class="fail minor">') == 1 and section.count('<tr class="na">') == 1
    for term in rf.fragment_stage_doc()["terms"]:
        assert term["words"] in section
    assert section.count("→ lambert") == 2  # the ambient term and the Phong lobe; the minor one is not charged
    assert section.count("(minor)") == 1 and "✓" in section and "✗" in section and "·" in section
    assert "0.1 c_d∘E_L where n·l &lt; 0" in section  # a term's own evidence, under it
    assert section.count(rf.FITTED) == 1  # what every term's evidence says, once
    assert "0 of 33 cases match eq. (7) on exact inputs" in section
    assert "vToLight: normalized per vertex by the student" in section
    assert "vToLight: written unnormalized, so that interpolation is exact" in section
    # the rubric row of lambert carries its notes under its title, muted
    rubric = _section(raw, "rubric")
    row = rubric[rubric.index("Lambertian shading") : rubric.index("Point light")]
    assert '<div class="muted note">ambient: charged to this check</div>' in row
    assert 'class="muted note"' not in rubric[: rubric.index("Lambertian shading")]


def test_fragment_stage_fallback_and_reason_shown(tmp_path):
    stage = {"fed": False, "reason": "no feeder: gl_FragCoord read", "fallback": "the images decided"}
    raw = write_submission_report(rf.fragment_result(stage), tmp_path / "r").read_text(encoding="utf-8")
    section = _section(raw, "fragment-stage")
    assert '<p class="muted">the images decided</p>' in section
    assert '<p class="muted">no feeder: gl_FragCoord read</p>' in section
    assert "<table" not in section and "cases match" not in section


def test_fragment_stage_and_check_notes_are_escaped(tmp_path):
    stage = rf.fragment_stage_doc(note=XSS + "\x1b[31m\x07")
    stage["terms"][1]["words"] = XSS
    stage["terms"][1]["check"] = XSS
    stage["terms"][1]["evidence"] = [XSS]
    stage["fallback"] = XSS
    index = write_submission_report(rf.fragment_result(stage, check_notes=[XSS]), tmp_path / "r")
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert_safe(page, raw)
    section = _section(raw, "fragment-stage")
    assert section.count("&lt;script&gt;window.__pwned=1&lt;/script&gt;") == 5  # words, check, evidence, note, fallback
    assert "\x1b" not in section and "\x07" not in section
    assert "window.__pwned=2&#34;&gt;\ufffd</li>" in section  # the note's colour code dropped, its BEL replaced
    assert "→ &lt;script&gt;" in section
    assert "&lt;script&gt;window.__pwned=1&lt;/script&gt;" in _section(raw, "rubric")
    assert "\x1b" not in raw


@pytest.mark.parametrize("stage", [None, "fragment", {}, {"terms": "x", "notes": 3, "cases": [1], "fallback": None}])
def test_no_fragment_stage_no_section(tmp_path, stage):
    raw = write_submission_report(rf.fragment_result(stage), tmp_path / "r").read_text(encoding="utf-8")
    assert 'id="fragment-stage"' not in raw and "#fragment-stage" not in raw
    assert "fragment shader computes" not in raw and 'class="muted note"' not in raw
