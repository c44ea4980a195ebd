"""The HTML report of one submission: ``out_dir/index.html`` with its pictures in ``out_dir/img``.

The content is :mod:`harness.report.submission_view`'s, the markup ``templates/report.html.j2``.
The page works offline (no network, CSS inline, no script at all), everything that came from a
submission is escaped by the templates' autoescape, and a Content-Security-Policy forbids
remote loads and scripts. The report is written into a temporary directory beside ``out_dir``
and renamed into place, so a half-written report never sits under the final name.
"""

from __future__ import annotations

import os
import shutil
import tempfile
from collections.abc import Mapping
from pathlib import Path

import numpy as np

from harness.atomic import MARKER, replace_dir
from harness.imagefile import png_bytes
from harness.report.csp import CSP
from harness.report.submission_view import build_view
from harness.report.templating import render
from harness.result import CheckResult
from harness.safefile import open_regular

MAX_SOURCE_CHARS = 200_000


def write_submission_report(
    result: CheckResult,
    out_dir: str | Path,
    sources: dict[str, tuple[str, str]] | None = None,
    title: str | None = None,
    limits: Mapping[str, object] | None = None,
) -> Path:
    """Write ``out_dir/index.html`` (and ``out_dir/img/*.png``); return the index path.

    ``sources`` maps a stage (``vertex``/``fragment``) to ``(path, text)`` of the student's
    source, used to show compile errors beside their lines. When omitted, the files named in
    ``result.sources`` are read if they exist. ``limits`` (metric name -> limit, or a suite's
    ``thresholds``) marks the metrics of failing cases that are over their limit; without it,
    thresholds the result records in ``result.suite["thresholds"]`` are used. An existing
    report at ``out_dir`` is replaced; a non-empty directory that is not a report raises
    :class:`FileExistsError`.
    """
    out_dir = Path(out_dir).absolute()
    out_dir.parent.mkdir(parents=True, exist_ok=True)
    tmp = Path(tempfile.mkdtemp(prefix=f".{out_dir.name}.tmp-", dir=out_dir.parent))
    try:
        (tmp / "img").mkdir()
        view = build_view(result, _load_sources(result, sources), _PictureFolder(tmp / "img"), title, limits)
        page = render("report.html.j2", title=view.title, csp=CSP, r=view)
        (tmp / "index.html").write_text(page, encoding="utf-8")
        (tmp / MARKER).write_text("written by shader-harness; this directory is replaced on re-run\n")
        os.chmod(tmp, 0o755)
        replace_dir(tmp, out_dir)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out_dir / "index.html"


class _PictureFolder:
    """Saves the report's pictures as numbered PNGs in its own new folder."""

    def __init__(self, img_dir: Path):
        self.img_dir = img_dir
        self.n = 0

    def __call__(self, img: np.ndarray, kind: str) -> str:
        self.n += 1
        name = f"{self.n:03d}-{kind}.png"
        (self.img_dir / name).write_bytes(png_bytes(img))
        return f"img/{name}"


def _load_sources(result: CheckResult, sources: dict[str, tuple[str, str]] | None) -> dict[str, tuple[str, str]]:
    if sources is not None:
        return {str(k): (str(p), str(t)[:MAX_SOURCE_CHARS]) for k, (p, t) in sources.items()}
    out: dict[str, tuple[str, str]] = {}
    for stage, p in (result.sources or {}).items():
        try:  # a regular file only: a FIFO named as a source would wait for a writer forever
            with open_regular(p, follow=True) as f:
                out[stage] = (str(p), f.read(4 * MAX_SOURCE_CHARS).decode("utf-8", "replace")[:MAX_SOURCE_CHARS])
        except (OSError, TypeError, ValueError):
            continue
    return out
