"""The reports in a real browser: headless Chromium through Playwright (no network).

Chromium is required, not optional: without it these tests FAIL and say how to install it
(``.ci/run`` installs it). Playwright drives the system Chromium; ``playwright install`` is never
needed.
"""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import pytest
import report_fixtures as rf
from report_fixtures import XSS

from harness.report.class_index import IndexEntry, write_class_index
from harness.report.html import write_submission_report

pytestmark = pytest.mark.browser

CHROMIUM_ARGS = [
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-dev-shm-usage",
]
INSTALL = (
    "Chromium is needed for the report browser tests. Install it with "
    "`apt-get update && apt-get install -y --no-install-recommends chromium` "
    "(Debian/Ubuntu, as root; .ci/run does this), or set CHROMIUM=/path/to/chromium. "
    "The Python package `playwright` must be installed too (pip install -e '.[test]'); "
    "`playwright install` is not needed."
)


def _chromium_path() -> str | None:
    for c in (
        os.environ.get("CHROMIUM"),
        "/usr/bin/chromium",
        shutil.which("chromium"),
        shutil.which("chromium-browser"),
    ):
        if c and os.path.isfile(c) and os.access(c, os.X_OK):
            return c
    return None


@pytest.fixture(scope="module")
def real(checker):
    return rf.RealResults(checker)


@pytest.fixture(scope="module")
def _browser(tmp_path_factory):
    exe = _chromium_path()
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        exe = None
    if exe is None:  # each test then FAILS (not errors, not skips) with the install hint
        yield None
        return
    profile = tmp_path_factory.mktemp("chromium-profile")
    with sync_playwright() as p:
        ctx = p.chromium.launch_persistent_context(
            str(profile),
            executable_path=exe,
            headless=True,
            args=CHROMIUM_ARGS,
            viewport={"width": 1200, "height": 900},
            offline=True,
        )
        try:
            yield ctx
        finally:
            ctx.close()


def need(ctx):
    """Called first in each test body, so a missing Chromium is a test FAILURE (not an error)."""
    if ctx is None:
        pytest.fail(INSTALL, pytrace=False)
    return ctx


class Watched:
    """A page with its console errors, page errors and failed requests recorded."""

    def __init__(self, ctx):
        self.page = ctx.new_page()
        self.problems: list[str] = []
        self.page.on(
            "console",
            lambda m: self.problems.append(f"console.{m.type}: {m.text}") if m.type in ("error", "warning") else None,
        )
        self.page.on("pageerror", lambda e: self.problems.append(f"pageerror: {e}"))
        self.page.on("requestfailed", lambda r: self.problems.append(f"requestfailed: {r.url}"))
        self.remote: list[str] = []
        self.page.on(
            "request", lambda r: self.remote.append(r.url) if not r.url.startswith(("file:", "data:")) else None
        )

    def open(self, path: Path):
        self.page.goto(path.resolve().as_uri())
        self.page.wait_for_load_state("load")
        return self.page

    def close(self):
        self.page.close()


def _all_images_loaded(page) -> list[str]:
    return page.evaluate("""() => Array.from(document.images)
        .filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src'))""")


def test_failed_report_in_chromium(_browser, tmp_path, real, suite):
    browser = need(_browser)
    r = real.failing()
    first_failing = next(c.id for c in r.cases if not c.passed)
    index = write_submission_report(r, tmp_path / "carol", limits=suite.thresholds)
    w = Watched(browser)
    page = w.open(index)
    assert page.evaluate("document.images.length") >= 10
    assert _all_images_loaded(page) == []
    first = page.locator("article.case").first
    assert first.get_attribute("data-passed") == "false"
    assert first_failing in first.locator("h3").inner_text()
    assert "FAIL" in first.inner_text()
    # the metric over its limit stands out in the failing case's table
    bad = first.locator(".metrics tr.bad td").first
    assert bad.inner_text() == "shading_bad_fraction"
    normal = first.locator(".metrics tr:not(.bad) td").first
    assert bad.evaluate("e => getComputedStyle(e).color") != normal.evaluate("e => getComputedStyle(e).color")
    # the failing case is also the first one on screen, above every passing one
    boxes = [b["y"] for b in (a.bounding_box() for a in page.locator("article.case").all())]
    assert boxes == sorted(boxes)
    assert page.locator(".verdict .label").inner_text().strip() == "FAILED"
    page.screenshot(path=str(tmp_path / "failed-report.png"), full_page=True)
    assert (tmp_path / "failed-report.png").stat().st_size > 10_000
    assert w.problems == [] and w.remote == []
    w.close()


def test_compile_error_and_harness_error_reports_render(_browser, tmp_path, real):
    browser = need(_browser)
    w = Watched(browser)
    for name, r, src in [
        ("bob", real.compile_error(), rf.shown_sources(rf.COMPILE_ERROR)),
        ("dave", rf.harness_error_result(), None),
        ("alice", real.passing(), None),
    ]:
        page = w.open(write_submission_report(r, tmp_path / name, sources=src))
        assert _all_images_loaded(page) == []
        if name == "bob":
            hit = page.locator(".src tr.hit").first
            assert "vec3 f_r = diffuseColor / PI;" in hit.inner_text()
            assert hit.evaluate("e => getComputedStyle(e.cells[1]).backgroundColor") != "rgba(0, 0, 0, 0)"
        if name == "dave":
            assert "not your fault, tell your TA" in page.locator(".summary").inner_text()
        page.screenshot(path=str(tmp_path / f"{name}.png"), full_page=True)
    assert w.problems == [] and w.remote == []
    w.close()


def test_injection_does_not_execute(_browser, tmp_path, real):
    """File names, student id, compiler log and bindings carrying <script> and onerror."""
    browser = need(_browser)
    r = rf.xss_result(real.failing())
    sub = tmp_path / "evil"
    index = write_submission_report(r, sub, sources=rf.xss_sources())
    cls = write_class_index(
        [IndexEntry(XSS, r, "evil/index.html"), IndexEntry("bob", real.compile_error(), None)], tmp_path
    )
    w = Watched(browser)
    for path in (index, cls):
        page = w.open(path)
        page.wait_for_timeout(300)  # give a broken <img onerror> time to fire
        assert page.evaluate("typeof window.__pwned") == "undefined", path
        # the strings are on the page, as text
        assert "<script>window.__pwned=1</script>" in page.inner_text("body")
        assert page.evaluate("document.querySelectorAll('script:not([src])').length") == 0
        assert _all_images_loaded(page) == []
    # following the link from the index reaches the report
    page = w.open(cls)
    page.locator("a", has_text="report").first.click()
    page.wait_for_load_state("load")
    assert page.url.endswith("evil/index.html")
    assert page.evaluate("typeof window.__pwned") == "undefined"
    assert w.problems == [] and w.remote == []
    w.close()


def test_class_index_sorts_on_header_click(_browser, tmp_path, real):
    browser = need(_browser)
    entries = []
    for name, r in [
        ("mallory", real.failing()),
        ("alice", real.passing()),
        ("dave", rf.harness_error_result()),
        ("bob", real.compile_error()),
    ]:
        write_submission_report(r, tmp_path / name)
        entries.append(IndexEntry(name, r, f"{name}/index.html"))
    w = Watched(browser)
    page = w.open(write_class_index(entries, tmp_path))
    assert _all_images_loaded(page) == []

    def students():
        return page.locator("#submissions tbody td.student").all_inner_texts()

    assert students() == ["mallory", "alice", "dave", "bob"]  # as given
    page.locator("#submissions th button", has_text="Student").click()
    assert students() == ["alice", "bob", "dave", "mallory"]
    assert page.locator("#submissions th").nth(0).get_attribute("aria-sort") == "ascending"
    page.locator("#submissions th button", has_text="Student").click()
    assert students() == ["mallory", "dave", "bob", "alice"]
    page.locator("#submissions th button", has_text="Score").click()
    assert students() == ["dave", "bob", "mallory", "alice"]  # harness error (no score) lowest
    page.locator("#submissions th button", has_text="Score").click()
    assert students() == ["alice", "mallory", "bob", "dave"]
    page.keyboard.press("Tab")  # headers are real buttons: reachable by keyboard
    page.screenshot(path=str(tmp_path / "class-index.png"), full_page=True)
    assert w.problems == [] and w.remote == []
    w.close()
