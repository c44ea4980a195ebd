"""The submission report, the class index and the image helpers, checked on real files."""
from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import numpy as np
import pytest

from conftest_reports import (XSS, XSS_IMG, XSS_SCRIPT, big_suite_result, compile_error_result,
                              compile_sources, crashed_result, failed_result, harness_error_result,
                              passing_result, sphere, timeout_result, xss_result, xss_sources)
from harness import imagefile
from harness.report import images as imaging
from harness.report.class_index import IndexEntry, safe_href, write_class_index
from harness.atomic import MARKER
from harness.report.html import write_submission_report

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
                assert not re.match(r"^\s*(javascript|https?|data|//)", v, re.I) or \
                    (k == "src" and v.startswith("data:image/")), (tag, k, v)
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


# ------------------------------------------------------------------------------ submission report

def _images_ok(out: Path, page: Page):
    srcs = [a["src"] for a in page.all("img")]
    assert srcs
    for s in srcs:
        assert s.startswith("img/") and (out / s).is_file(), s
        im = imagefile.read_image(out / s)
        assert max(im.shape[:2]) <= 160
    return srcs


def test_passing_report(tmp_path):
    r = passing_result()
    index = write_submission_report(r, tmp_path / "alice")
    assert index == tmp_path / "alice" / "index.html"
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert_safe(page, raw)
    assert "PASSED" in page.text and "20 / 20 points" in page.text
    _images_ok(index.parent, page)
    assert "llvmpipe" in page.text and "0.1.0" in page.text and "2.6 s" in page.text
    assert "aNormal" in page.text and "object-space normal, location 1" in page.text
    assert "NOT ASSESSED" in page.text
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # temp dir renamed away


def test_failed_report_puts_failing_case_first_and_explains(tmp_path):
    r = failed_result()
    index = write_submission_report(r, tmp_path / "carol", title="carol — Assignment 3")
    page = parse(index)
    text = page.text
    assert "FAILED" in text and "14 / 20 points" in text
    d = r.main_diagnosis
    assert d.message in text and d.hint in text
    articles = [a for a in page.all("article")]
    assert [a["data-passed"] for a in articles] == ["false", "true", "true", "true"]
    assert articles[0]["id"] == "case-2"  # sphere-rotated, the failing one
    assert text.index("sphere-rotated") < text.index("Sphere rotated")  # heading then purpose
    assert "not rendered" in text  # cube-front has no pyrender image
    assert "No images for this case." in text  # cube-rotated has none
    assert "bad_pixels_pct 38.2 % > 1 % allowed" in text
    srcs = _images_ok(index.parent, page)
    assert sum(1 for s in srcs if s.endswith("-diff.png")) == 3
    # the rubric row links to the case
    assert any(a.get("href") == "#case-2" for a in page.all("a"))
    assert "<title>carol — Assignment 3</title>" in index.read_text(encoding="utf-8")


def test_compile_error_shown_under_its_source_line(tmp_path):
    r = compile_error_result()
    index = write_submission_report(r, tmp_path / "bob", sources=compile_sources())
    raw = index.read_text(encoding="utf-8")
    parse(index)
    # line 9 of the fragment shader is highlighted, its message right under it
    m = re.search(r'<tr class="hit"><td class="ln">9</td><td>(.*?)</td></tr>'
                  r'<tr class="note"><td class="ln">▲</td><td>(.*?)</td></tr>', raw)
    assert m, raw
    assert "vec3 l = normalize(-vPos)" in m.group(1)
    assert "syntax error, unexpected FLOAT_TOK" in m.group(2)
    assert '<td class="ln">10</td>' in raw and "`l&#x27; undeclared" in raw
    assert "did not compile" in raw


def test_compile_error_reads_sources_from_result_paths(tmp_path):
    vp, fp = tmp_path / "s.vert", tmp_path / "s.frag"
    src = compile_sources(str(vp), str(fp))
    vp.write_text(src["vertex"][1])
    fp.write_text(src["fragment"][1])
    index = write_submission_report(compile_error_result(str(vp), str(fp)), tmp_path / "rep")
    assert '<tr class="hit"><td class="ln">9</td>' in index.read_text(encoding="utf-8")


@pytest.mark.parametrize("make,label", [(harness_error_result, "HARNESS ERROR"),
                                        (timeout_result, "TIMED OUT"), (crashed_result, "CRASHED")])
def test_harness_problems_are_never_the_students_fault(tmp_path, make, label):
    index = write_submission_report(make(), tmp_path / "dave")
    page = parse(index)
    assert label in page.text
    assert "score not available" in page.text and "0 / 20" not in page.text
    if make is timeout_result:
        assert "not counted against you" in page.text
    else:
        assert "harness error — not your fault, tell your TA" in page.text


def test_report_replaces_an_earlier_one_atomically(tmp_path):
    out = tmp_path / "rep"
    write_submission_report(failed_result(), out)
    stale = out / "img" / "999-stale.png"
    stale.write_bytes(b"old")
    index = write_submission_report(passing_result(), out)
    assert "PASSED" in index.read_text(encoding="utf-8")
    assert not stale.exists() and (out / MARKER).exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["rep"]  # no temp or old dirs left


def test_report_refuses_to_replace_a_foreign_directory(tmp_path):
    out = tmp_path / "homework"
    out.mkdir()
    (out / "precious.txt").write_text("keep me")
    with pytest.raises(FileExistsError):
        write_submission_report(passing_result(), out)
    assert (out / "precious.txt").read_text() == "keep me"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["homework"]
    empty = tmp_path / "empty"
    empty.mkdir()
    assert write_submission_report(passing_result(), empty).is_file()


def test_forty_case_report_stays_small(tmp_path):
    index = write_submission_report(big_suite_result(40, 256), tmp_path / "big")
    total = sum(f.stat().st_size for f in index.parent.rglob("*") if f.is_file())
    assert total < 3_000_000, total
    page = parse(index)
    passed = [a["data-passed"] for a in page.all("article")]
    assert passed == sorted(passed)  # every failing case before every passing one
    assert len(page.all("img")) == 40 * 4 + 1  # + the colour-scale legend


def test_everything_from_the_submission_is_escaped(tmp_path):
    index = write_submission_report(xss_result(), tmp_path / "evil", sources=xss_sources())
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert_safe(page, raw)
    assert "&lt;script&gt;window.__pwned=1&lt;/script&gt;" in raw
    assert XSS in page.text.replace("\ufffd", "")  # shown, as text
    assert "\x1b" not in raw and "\x00" not in raw


# ------------------------------------------------------------------------------ class index

def _entries(tmp_path: Path) -> list[IndexEntry]:
    made = [("alice", passing_result(), None), ("bob", compile_error_result(), compile_sources()),
            ("carol", failed_result(), None), ("dave", harness_error_result(), None),
            ("erin", timeout_result(), None)]
    out = []
    for name, r, src in made:
        write_submission_report(r, tmp_path / name, sources=src)
        out.append(IndexEntry(name, r, f"{name}/index.html"))
    out.append(IndexEntry(XSS, xss_result(), None))
    return out


def test_class_index(tmp_path):
    entries = _entries(tmp_path)
    index = write_class_index(entries, tmp_path)
    raw = index.read_text(encoding="utf-8")
    page = parse(index)
    assert_safe(page, raw)
    rows = raw.split("<tbody>")[-1]
    assert rows.count("<tr") == len(entries)
    hrefs = [a["href"] for a in page.all("a")]
    assert hrefs == ["alice/index.html", "bob/index.html", "carol/index.html", "dave/index.html",
                     "erin/index.html"]
    for h in hrefs:
        assert (tmp_path / h).is_file()
    for img in page.all("img"):
        assert (tmp_path / img["src"]).is_file()
        assert imagefile.read_image(tmp_path / img["src"]).shape[1] > 300
    assert (tmp_path / "index-assets" / "sort.js").is_file()
    text = page.text
    assert failed_result().main_diagnosis.message in text
    assert "harness error — not your fault, tell your TA" in text
    assert "syntax error, unexpected FLOAT_TOK" in text
    # per-check failure rates: the normals check fails for carol and the XSS submission
    assert re.search(r"Normals transformed correctly normals 2/3 67%", text), text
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
