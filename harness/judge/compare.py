"""Image metrics between a student's render and a reference (OpenCV, float32).

Silhouettes and face edges may shift by one pixel between a rasterizer and a ray caster, so
every comparison is tolerant to that: coverage against the dilated/eroded reference mask,
depth and shading against the 3x3 range of the other image, in both directions (the idea of
Khronos' fuzzy image compare).

What a comparison needs of a reference (:class:`PreparedReference`) is computed once per
reference by whoever keeps the references (:class:`PreparedReferences`), of a render
(:class:`StudentImage`) once per render, and of the pair (:class:`Comparison`) once, for the
scale fit and for the metrics at any scale.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping

import cv2
import numpy as np

from harness.judge.fastnp import column_abs_max, lstsq, max_columns, percentile
from harness.reference.image import RefImage

_K3 = np.ones((3, 3), np.uint8)


def _morph(op, mask: np.ndarray, **kw) -> np.ndarray:
    mask = np.asarray(mask)
    if mask.dtype == bool:  # 0/1 bytes: no conversions either way
        return op(np.ascontiguousarray(mask).view(np.uint8), _K3, **kw).view(bool)
    return op(mask.astype(np.uint8), _K3, **kw).astype(bool)


def erode(mask: np.ndarray) -> np.ndarray:
    return _morph(cv2.erode, mask, borderType=cv2.BORDER_CONSTANT, borderValue=0)


def dilate(mask: np.ndarray) -> np.ndarray:
    return _morph(cv2.dilate, mask)


def range_of(b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The [min, max] of each pixel's 3x3 neighbourhood (edges replicated)."""
    b = np.ascontiguousarray(b)
    return (cv2.erode(b, _K3, borderType=cv2.BORDER_REPLICATE), cv2.dilate(b, _K3, borderType=cv2.BORDER_REPLICATE))


def fuzzy_at(a, a_lo, a_hi, b, b_lo, b_hi) -> np.ndarray:
    """The fuzzy difference of a and b from their values and 3x3 ranges at some pixels: the
    distance from each to the other's range, the larger of the two (symmetric)."""
    d = np.maximum(b_lo - a, a - b_hi)
    np.maximum(d, a_lo - b, out=d)
    np.maximum(d, b - a_hi, out=d)
    return np.maximum(d, 0.0, out=d)


class Window:
    """An image's values and 3x3 ranges inside the box of a mask, grown by one pixel. They are
    read only at the mask's pixels, whose neighbourhoods lie in the box, and an object covers
    about a fifth of a case's image: this is a fraction of the whole image's work."""

    def __init__(self, image: np.ndarray, mask: np.ndarray):
        H, W = mask.shape
        x, y, w, h = cv2.boundingRect(np.ascontiguousarray(mask).view(np.uint8))
        self.y0, self.x0 = max(y - 1, 0), max(x - 1, 0)
        self.y1, self.x1 = (min(y + h + 1, H), min(x + w + 1, W)) if w else (self.y0, self.x0)
        self.width = self.x1 - self.x0
        crop = np.ascontiguousarray(image[self.y0 : self.y1, self.x0 : self.x1], np.float32)
        self.channels = 1 if crop.ndim == 2 else crop.shape[2]
        parts = (crop, *range_of(crop)) if w else (crop, crop, crop)
        # (3, channels, pixels), C-contiguous (np.stack of transposed views is not): numpy is
        # slow on a short last axis, fast along a long one
        self.planes = np.empty((3, self.channels, crop.shape[0] * crop.shape[1]), np.float32)
        for plane, part in zip(self.planes, parts):
            if self.channels > 1 and plane.size:  # de-interleaved by OpenCV: a third of numpy's transposed copy
                cv2.split(part, mv=[row.reshape(part.shape[:2]) for row in plane])
            else:
                plane[...] = part.reshape(-1, self.channels).T

    def index(self, pixels: np.ndarray) -> np.ndarray:
        """Where the True pixels of ``pixels`` (a mask of the whole image, False outside the
        window) are in the window, in the image's row-major order."""
        return np.flatnonzero(pixels[self.y0 : self.y1, self.x0 : self.x1])

    def take(self, index: np.ndarray) -> np.ndarray:
        """(3, channels, n): values, 3x3 minima and 3x3 maxima at the window's ``index`` (from
        :meth:`index`: in range by construction, so not checked, which is 20 % faster)."""
        return self.planes.take(index, axis=2, mode="clip")

    def at(self, rows: np.ndarray, cols: np.ndarray) -> np.ndarray:
        """:meth:`take` at pixels of the mask given by their rows and columns in the image."""
        return self.planes.take((rows - self.y0) * self.width + (cols - self.x0), axis=2)


class PreparedReference:
    """A reference with what every comparison against it needs, whatever the student: its
    eroded and dilated coverage and the 3x3 ranges of its depth and shade. Built once per
    reference by whoever keeps the references (a batch worker's :class:`Checker
    <harness.judge.checker.Checker>`, so once per process); the reference itself is ``image``."""

    __slots__ = ("count", "depth", "dilated_not", "eroded", "image", "inner_count", "shade")

    def __init__(self, ref: RefImage):
        self.image = ref
        cov = ref.coverage
        self.eroded = erode(cov)
        self.dilated_not = ~dilate(cov)
        self.count = int(np.count_nonzero(cov))
        self.inner_count = int(np.count_nonzero(self.eroded))
        self.depth = Window(ref.depth, self.eroded)
        self.shade = Window(ref.shade, self.eroded)

    @classmethod
    def of(cls, ref: RefImage | PreparedReference) -> PreparedReference:
        """``ref`` prepared: as it is if it already is (for callers holding either)."""
        return ref if isinstance(ref, PreparedReference) else cls(ref)


class PreparedReferences(Mapping[str, PreparedReference]):
    """``{case_id: PreparedReference}`` over a ``{case_id: RefImage}``, each prepared when first
    asked for: a case compared only against its first reference never pays for its second."""

    def __init__(self, refs: Mapping[str, RefImage]):
        self.images = refs
        self._prepared: dict[str, PreparedReference] = {}

    def __getitem__(self, case_id: str) -> PreparedReference:
        p = self._prepared.get(case_id)
        if p is None:
            p = self._prepared[case_id] = PreparedReference(self.images[case_id])
        return p

    def __iter__(self) -> Iterator[str]:
        return iter(self.images)

    def __len__(self) -> int:
        return len(self.images)


def _live(scale: np.ndarray) -> np.ndarray:
    """Channels with light enough to compare: the others are dropped, not divided by ~0."""
    return np.abs(scale) > max(1e-3, 0.02 * float(np.abs(scale).max(initial=0.0)))


def _svd_lstsq(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """numpy's SVD least squares: what the verdict's fits use, whatever the conditioning."""
    return np.linalg.lstsq(A, y, rcond=None)[0]


def robust_lstsq(A: np.ndarray, y: np.ndarray, tolerance: float, fast: bool = False) -> np.ndarray:
    """Least squares that a minority of wrong pixels cannot bias (a non-uniform scale the
    student gets wrong must not shift the scale of the cases they get right): refit on the
    better half, then on every pixel that fit explains to within ``tolerance`` of the
    brightest colour. ``fast`` solves the normal equations where that is accurate (see
    :func:`harness.judge.fastnp.lstsq`): for ranking hypotheses, not for the verdict's scale."""
    solve = lstsq if fast else _svd_lstsq
    coef = solve(A, y)
    norm = np.maximum(column_abs_max(y), 1e-9)
    buf = np.empty(
        np.broadcast_shapes(y.shape, (len(A), coef.shape[-1]) if coef.ndim > 1 else (len(A),)),
        np.result_type(A, y, coef),
    )

    def residual(c):
        r = np.subtract(y, A @ c, out=buf)
        np.abs(r, out=r)
        r /= norm
        return max_columns(r) if r.ndim > 1 else r.copy()

    r = residual(coef)
    half = r <= percentile(r, 50)
    if half.sum() >= A.shape[1]:
        coef = solve(A[half], y[half])
    keep = residual(coef) <= tolerance
    if keep.sum() >= max(A.shape[1], 0.3 * len(y)):
        coef = solve(A[keep], y[keep])
    return coef


_BLOCK = 32768  # float64 values: 256 KiB a buffer


def _robust_scale(s: np.ndarray, channels: list[np.ndarray], tolerance: float) -> np.ndarray:
    """:func:`robust_lstsq` of channel ~ k * s in closed form, k = (s.y) / (s.s), one channel
    at a time: the pixels a refit leaves out get weight 0 instead of being copied out."""
    norm = [max(float(y.max()), -float(y.min()), 1e-9) for y in channels]
    worst, block = np.empty_like(s), np.empty(min(len(s), _BLOCK))  # reused buffers

    def fit(w: np.ndarray | None) -> np.ndarray:
        sw = s if w is None else s * w
        ss = float(sw @ s)
        return np.array([float(sw @ y) / ss if ss > 0 else 0.0 for y in channels])

    def residual(k: np.ndarray) -> np.ndarray:  # max over channels of |y - k s| / norm
        # a block at a time, the same arithmetic: its 15 passes stay in the CPU's cache (a
        # submission's 380,000 pixels: 3.4 against 2.5 ms alone)
        for a in range(0, len(s), _BLOCK):
            w = worst[a : a + _BLOCK]
            t, sb = block[: len(w)], s[a : a + _BLOCK]
            for j, (y, kj, nj) in enumerate(zip(channels, k, norm)):
                np.multiply(sb, kj, out=t)
                np.subtract(y[a : a + _BLOCK], t, out=t)
                np.abs(t, out=t)
                np.divide(t, nj, out=t)
                if j:
                    np.maximum(w, t, out=w)
                else:
                    w[:] = t
        return worst

    k = fit(None)
    r = residual(k)
    half = r <= percentile(r, 50)
    if half.any():
        k = fit(half)
    keep = residual(k) <= tolerance
    if np.count_nonzero(keep) >= max(1, 0.3 * len(s)):
        k = fit(keep)
    return k


def fit_scale(comparisons: list[Comparison], tolerance: float = 0.02) -> np.ndarray:
    """Per-channel k with colour ~ k * shade over the compared pixels of every case, robustly."""
    # concatenated straight into float64 (the same values): one pass over some 400,000 pixels, not two
    shade = np.concatenate([c.shade[0] for c in comparisons], dtype=np.float64)
    if not (shade > 0).any():
        return np.zeros(3)
    channels = [
        np.concatenate([c.colour[0, j] for c in comparisons], dtype=np.float64)
        for j in range(comparisons[0].colour.shape[1])
    ]
    return _robust_scale(shade, channels, tolerance)


class StudentImage:
    """One render of the student's, with what every comparison of it needs computed once:
    its eroded coverage and the 3x3 ranges of its depth and colour."""

    def __init__(self, colour: np.ndarray, depth: np.ndarray, coverage: np.ndarray):
        self.colour, self.depth, self.coverage = colour, depth, coverage
        self.eroded = erode(coverage)
        self.depth_window = Window(depth, self.eroded)
        self.colour_window = Window(colour, self.eroded)


class Comparison:
    """A student's image against one prepared reference: the silhouette and depth metrics,
    and the colour and shade (with their 3x3 ranges) at the compared pixels, well inside both
    silhouettes, gathered once for the scale fit and for the shading metrics at any scale."""

    def __init__(self, st: StudentImage, rp: PreparedReference):
        cov = st.coverage
        self.coverage_mismatch = float(
            (np.count_nonzero(cov & rp.dilated_not) + np.count_nonzero(rp.eroded & ~cov)) / max(rp.count, 1)
        )
        self.reference_inner = rp.inner_count
        both = st.eroded & rp.eroded  # inside both windows: each is indexed in its own
        mine, theirs = st.colour_window.index(both), rp.shade.index(both)
        self.colour = st.colour_window.take(mine)  # (3, channels, n): values, 3x3 min, max
        self.shade = rp.shade.take(theirs)[:, 0]  # (3, n)
        self.depth_p99 = (
            percentile(fuzzy_at(*st.depth_window.take(mine)[:, 0], *rp.depth.take(theirs)[:, 0]), 99)
            if len(mine)
            else 0.0
        )


def case_metrics(cmp: Comparison, scale: np.ndarray, shading_tolerance: float) -> dict[str, float]:
    """Coverage, depth and shading metrics of one render against one reference, the colour
    in units of the shade (divided by the per-channel ``scale``). The colour is divided only at
    the pixels compared: x -> float32(x / k) is monotonic, so the 3x3 range of the divided
    colour is the divided 3x3 range (bounds swapped for k < 0)."""
    m: dict[str, float] = {"coverage_mismatch": cmp.coverage_mismatch}
    ref_inner = cmp.reference_inner
    if not cmp.shade.shape[1]:
        m.update(
            depth_p99=1.0 if ref_inner else 0.0,
            shading_bad_fraction=1.0 if ref_inner else 0.0,
            shading_p99=1.0 if ref_inner else 0.0,
            brightness_ratio=0.0 if ref_inner else 1.0,
        )
        return m
    m["depth_p99"] = cmp.depth_p99
    scale = np.asarray(scale, dtype=np.float64)
    live = np.flatnonzero(_live(scale))
    if not live.size:  # nothing lit in any channel
        m.update(shading_bad_fraction=1.0, shading_p99=1.0, brightness_ratio=0.0)
        return m
    k = scale[live].astype(np.float32)
    a, a_lo, a_hi = (cmp.colour if len(live) == cmp.colour.shape[1] else cmp.colour[:, live]) / k[:, None]
    if (k < 0).any():  # dividing by k < 0 swaps the bounds
        a_lo, a_hi = np.minimum(a_lo, a_hi), np.maximum(a_lo, a_hi)
    shade, s_lo, s_hi = cmp.shade
    err = np.max(fuzzy_at(a, a_lo, a_hi, shade, s_lo, s_hi), axis=0)  # the worst channel
    m["shading_bad_fraction"] = float(np.count_nonzero(err > shading_tolerance) / err.size)
    m["shading_p99"] = percentile(err, 99)
    s = (a.sum(axis=0) / np.float32(len(a))).astype(np.float64)  # the channels' mean
    r = shade.astype(np.float64)
    m["brightness_ratio"] = float((s * r).sum() / max((r * r).sum(), 1e-12))
    return m
