"""The pictures a hand-in's report shows beside its matrices (issue 23, item 6): each frame the
student's program presented, the harness's render of the student's captured geometry with the
student's own matrices (as the ``draw`` check compares them), and where the two differ.

The grading task calls :func:`frame_images` after the judgement, where reports are written,
and keeps the result in memory (``result.host_images``); the report writes the PNGs through its
own picture folder, as it does for the cases' images. Nothing here enters the JSON.
"""

from __future__ import annotations

import numpy as np

from harness.host.recording import Recording
from harness.judge.compare import dilate
from harness.judge.host import checks
from harness.judge.host.frames import GL_DEPTH_BUFFER_BIT, FrameRenderer, student_coverage
from harness.judge.host.limits import Limits, load_limits
from harness.judge.host.source import Sources
from harness.result import FrameImages

MAX_FRAMES = 8  # a report shows this many frames at most (the run makes 4)
_RENDERERS: dict[int, FrameRenderer] = {}


def _renderer(ctx) -> FrameRenderer:
    key = 0 if ctx is None else id(ctx)
    if key not in _RENDERERS:
        _RENDERERS[key] = FrameRenderer(ctx)
    return _RENDERERS[key]


def frame_images(rec: Recording, *, ctx=None, limits: Limits | None = None) -> dict[int, FrameImages]:
    """Frame index -> its pictures, for the frames that have pixels (at most :data:`MAX_FRAMES`).
    ``ctx``: the moderngl context the judge rendered in (one is made once per process where
    None). A frame whose draws the harness cannot redraw (no camera read, no position
    attribute) gets the student's picture only."""
    limits = limits or load_limits()
    ctx_ = checks.Context(rec, Sources({}), limits)
    by_frame: dict[int, list[checks.DrawReading]] = {}
    for r in ctx_.readings:
        by_frame.setdefault(r.draw.frame, []).append(r)
    # depth decides coverage where the judge's draw check takes it from depth (frames.compare)
    uncleared = any(f.draws and not any(c & GL_DEPTH_BUFFER_BIT for c in f.clears) for f in rec.frames)
    depth_on = bool(ctx_.readings) and all(r.draw.depth_test for r in ctx_.readings)
    from_depth = rec.depth_bits > 0 and depth_on and not uncleared
    out: dict[int, FrameImages] = {}
    for frame in rec.frames[:MAX_FRAMES]:
        if frame.color is None or frame.color.size == 0:
            continue
        rs = by_frame.get(frame.index, [])
        meant = [(r.draw, r.camera.clip, r.position) for r in rs if r.camera.clip is not None and r.position]
        depth = difference = None
        if meant and len(meant) == len(rs):
            cov_ref, depth = _renderer(ctx).render(frame, meant)
            difference = _difference(frame, cov_ref, depth, from_depth, limits.frame_depth_p99)
        out[frame.index] = FrameImages(np.ascontiguousarray(frame.color), depth, difference)
    return out


def _difference(frame, cov_ref: np.ndarray, depth_ref: np.ndarray, from_depth: bool, depth_limit: float) -> np.ndarray:
    """1 where the silhouettes differ beyond a one-pixel shift (the draw check's metric),
    inside both the depth difference in units of the judge's limit (clipped to 1), else 0."""
    cov = student_coverage(frame, from_depth)
    out = np.zeros(cov.shape, np.float32)
    near_ref, near_cov = dilate(cov_ref), dilate(cov)
    out[(cov & ~near_ref) | (cov_ref & ~near_cov)] = 1.0
    if from_depth and frame.depth is not None:
        both = cov & cov_ref
        d = np.abs(frame.depth[both].astype(np.float64) - depth_ref[both]) / depth_limit
        out[both] = np.minimum(np.nan_to_num(d, nan=1.0), 1.0).astype(np.float32)
    return out
