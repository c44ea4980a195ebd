"""The student's frames against the harness's own render of the student's captured geometry
with the student's own matrices (the ``draw`` check).

The harness draws each draw's positions (as the shader read them from the student's buffers,
indices applied) mapped by a given object-to-clip matrix, in its own moderngl context
(:func:`harness.program.render.create_context`), with the draw's viewport, and compares the
silhouette and depth with the student's frame by the metrics of :mod:`harness.judge.compare`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from harness.host.recording import Draw, Frame
from harness.judge.compare import dilate, erode

_VS = """#version 330
in vec4 clip;
void main() { gl_Position = clip; }
"""
_FS = """#version 330
out vec4 colour;
void main() { colour = vec4(1.0); }
"""
# GL primitive modes moderngl draws (GL_TRIANGLES, GL_TRIANGLE_STRIP, GL_TRIANGLE_FAN)
_MODES = {4: "TRIANGLES", 5: "TRIANGLE_STRIP", 6: "TRIANGLE_FAN"}
GL_DEPTH_BUFFER_BIT = 0x100


@dataclass(frozen=True)
class FrameMetrics:
    coverage_mismatch: float
    depth_p99: float | None  # None where the student's frame has no depth to compare

    def within(self, coverage: float, depth: float) -> bool:
        return self.coverage_mismatch <= coverage and (self.depth_p99 is None or self.depth_p99 <= depth)


class FrameRenderer:
    """A pass-through program in one GL context, kept for every frame of a judgement."""

    def __init__(self, ctx=None):
        if ctx is None:
            from harness.program.render import create_context

            ctx = create_context()
        self.ctx = ctx
        self.prog = ctx.program(vertex_shader=_VS, fragment_shader=_FS)

    def render(self, frame: Frame, draws: list[tuple[Draw, np.ndarray, str]]) -> tuple[np.ndarray, np.ndarray]:
        """Coverage (bool) and window depth (float32), top-down, of ``draws``: (draw, object-to-
        clip matrix, position attribute) each, into a frame of the student's frame's size."""
        import moderngl

        ctx = self.ctx
        ctx.__enter__()  # current: another context (the checker's Renderer) may be
        w, h = frame.width, frame.height
        colour = ctx.renderbuffer((w, h), components=4)
        depth = ctx.depth_renderbuffer((w, h))
        fbo = ctx.framebuffer([colour], depth)
        keep = [colour, depth, fbo]
        try:
            fbo.use()
            fbo.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            ctx.enable(moderngl.DEPTH_TEST)
            ctx.disable(moderngl.CULL_FACE | moderngl.BLEND)
            ctx.depth_func = "<"
            for draw, clip_matrix, position in draws:
                p = draw.vertices(position)
                if not len(p) or draw.mode not in _MODES:
                    continue
                hom = np.ones((len(p), 4))
                hom[:, : min(p.shape[1], 4)] = p[:, :4]
                if p.shape[1] < 3:
                    hom[:, 2] = 0.0
                clip = (hom @ np.asarray(clip_matrix, np.float64).T).astype(np.float32)
                if not np.all(np.isfinite(clip)):
                    clip = np.nan_to_num(clip, nan=0.0, posinf=0.0, neginf=0.0)
                buf = ctx.buffer(clip.tobytes())
                vao = ctx.vertex_array(self.prog, [(buf, "4f", "clip")], mode=getattr(moderngl, _MODES[draw.mode]))
                keep += [buf, vao]
                ctx.viewport = tuple(int(x) for x in draw.viewport)
                vao.render(vertices=len(clip))
            ctx.viewport = (0, 0, w, h)
            d = np.frombuffer(fbo.read(components=1, attachment=-1, dtype="f4"), np.float32).reshape(h, w)[::-1]
            return d < 1.0, d.copy()
        finally:
            for obj in reversed(keep):
                obj.release()


def student_coverage(frame: Frame, from_depth: bool) -> np.ndarray:
    """Where the student's frame shows the object: its depth where the depth test wrote one,
    else every pixel whose colour differs from the background (the most common border colour)."""
    if from_depth and frame.depth is not None:
        return frame.depth < 1.0
    rgb = frame.color[..., :3].astype(np.int16)
    border = np.concatenate([rgb[0], rgb[-1], rgb[:, 0], rgb[:, -1]])
    values, counts = np.unique(border, axis=0, return_counts=True)
    background = values[np.argmax(counts)]
    # 3 of 255: llvmpipe writes the clear colour exactly; a lit face at the light's camera is
    # brighter than 3/255 but at grazing angles (cos < 0.01)
    return np.max(np.abs(rgb - background), axis=-1) > 3


def compare(frame: Frame, reference: tuple[np.ndarray, np.ndarray], from_depth: bool) -> FrameMetrics:
    """compare.py's silhouette metric (pixels beyond a one-pixel shift, per reference pixel)
    and the 99th percentile of the depth difference inside both silhouettes."""
    ref_cov, ref_depth = reference
    cov = student_coverage(frame, from_depth)
    ref_count = int(np.count_nonzero(ref_cov))
    eroded = erode(ref_cov)
    mismatch = (np.count_nonzero(cov & ~dilate(ref_cov)) + np.count_nonzero(eroded & ~cov)) / max(ref_count, 1)
    depth = None
    if from_depth and frame.depth is not None:
        inside = eroded & erode(cov)
        diff = np.abs(frame.depth[inside].astype(np.float64) - ref_depth[inside])
        depth = float(np.percentile(diff, 99)) if diff.size else (1.0 if ref_count else 0.0)
    return FrameMetrics(float(mismatch), depth if depth is None or math.isfinite(depth) else 1.0)
