"""Image metrics between a student's render and a reference (OpenCV, float32).

Silhouettes and face edges may shift by one pixel between a rasterizer and a ray caster, so
every comparison is tolerant to that: coverage against the dilated/eroded reference mask,
depth and shading against the 3x3 range of the other image, in both directions (the idea of
Khronos' fuzzy image compare).
"""
from __future__ import annotations

import cv2
import numpy as np

from .reference import RefImage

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
    return (cv2.erode(b, _K3, borderType=cv2.BORDER_REPLICATE),
            cv2.dilate(b, _K3, borderType=cv2.BORDER_REPLICATE))


def _range_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from a to the [min, max] of b's 3x3 neighbourhood, per pixel and channel."""
    lo, hi = range_of(b)
    return np.maximum(np.maximum(lo - a, a - hi), 0.0)


def fuzzy_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-pixel difference tolerant to one-pixel shifts, symmetric in a and b."""
    a = np.ascontiguousarray(a, dtype=np.float32)
    b = np.ascontiguousarray(b, dtype=np.float32)
    return np.maximum(_range_distance(a, b), _range_distance(b, a))


def fuzzy_at(a, a_lo, a_hi, b, b_lo, b_hi) -> np.ndarray:
    """:func:`fuzzy_difference` from values and 3x3 ranges already picked at some pixels."""
    d = np.maximum(b_lo - a, a - b_hi)
    np.maximum(d, a_lo - b, out=d)
    np.maximum(d, b - a_hi, out=d)
    return np.maximum(d, 0.0, out=d)


def max_columns(x: np.ndarray) -> np.ndarray:
    """x.max(axis=-1) for a few columns, without numpy's slow reduction over a short axis."""
    if x.shape[-1] == 1:
        return x[..., 0].copy()
    out = np.maximum(x[..., 0], x[..., 1])
    for c in range(2, x.shape[-1]):
        np.maximum(out, x[..., c], out=out)
    return out


def coverage_mismatch(student: np.ndarray, reference: np.ndarray) -> float:
    """Pixels drawn outside the dilated reference or missing inside the eroded one, per reference pixel."""
    extra = student & ~dilate(reference)
    missing = erode(reference) & ~student
    return float((extra.sum() + missing.sum()) / max(int(reference.sum()), 1))


class _RefPrep:
    """What the comparison needs of a reference, whatever the student: computed once per
    reference (a batch worker keeps its references, so once per process)."""

    __slots__ = ("eroded", "dilated_not", "count", "inner_count", "depth_lo", "depth_hi",
                 "shade_lo", "shade_hi")

    def __init__(self, ref: RefImage):
        cov = ref.coverage
        self.eroded = erode(cov)
        self.dilated_not = ~dilate(cov)
        self.count = int(np.count_nonzero(cov))
        self.inner_count = int(np.count_nonzero(self.eroded))
        self.depth_lo, self.depth_hi = range_of(np.asarray(ref.depth, np.float32))
        self.shade_lo, self.shade_hi = range_of(np.asarray(ref.shade, np.float32))


def _prep(ref: RefImage) -> _RefPrep:
    p = ref.__dict__.get("_compare_prep")
    if p is None or p[0] is not ref.shade or p[1] is not ref.depth or p[2] is not ref.coverage:
        p = (ref.shade, ref.depth, ref.coverage, _RefPrep(ref))
        ref.__dict__["_compare_prep"] = p
    return p[3]


def interior(student_coverage: np.ndarray, reference: RefImage) -> np.ndarray:
    """Pixels well inside both silhouettes: where depth and shading are compared."""
    return erode(student_coverage) & _prep(reference).eroded


def normalised(colour: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Colour divided by the per-channel scale; channels with (almost) no light are dropped."""
    scale = np.asarray(scale, dtype=np.float64)
    live = np.abs(scale) > max(1e-3, 0.02 * float(np.abs(scale).max(initial=0.0)))
    if not live.any():
        return np.zeros(colour.shape[:2] + (0,), np.float32), live
    return (colour[..., live] / scale[live]).astype(np.float32), live


def _lstsq(A: np.ndarray, y: np.ndarray, fast: bool) -> np.ndarray:
    """Least squares; ``fast``: through the normal equations when A is narrow and well
    conditioned (its condition number below 1e4, so the coefficients agree with the SVD
    solution to about 1e-8), else numpy's SVD solver."""
    if fast and A.shape[1] <= 4 and len(A) > 4 * A.shape[1]:
        AtA = A.T @ A
        if np.isfinite(AtA).all():
            w = np.linalg.eigvalsh(AtA)
            if w[0] > 1e-8 * w[-1] > 0:
                return np.linalg.solve(AtA, A.T @ y)
    return np.linalg.lstsq(A, y, rcond=None)[0]


def _median(x: np.ndarray) -> float:
    """np.median of a 1-D array (the same value), through one partition instead of numpy's
    several (about 7x faster on 150,000 residuals)."""
    n = x.size
    if n == 0 or np.isnan(x).any():
        return np.median(x)
    k = n // 2
    if n % 2:
        return np.partition(x, k)[k]
    part = np.partition(x, (k - 1, k))
    return (part[k - 1] + part[k]) / 2


def _abs_max_columns(y: np.ndarray) -> np.ndarray:
    """np.abs(y).max(axis=0) of an (N, k) array, column by column (the same values)."""
    if y.ndim != 2 or not len(y):
        return np.abs(y).max(axis=0)
    return np.array([max(y[:, j].max(), -y[:, j].min()) for j in range(y.shape[1])], dtype=y.dtype)


def robust_lstsq(A: np.ndarray, y: np.ndarray, tolerance: float, fast: bool = False) -> np.ndarray:
    """Least squares that a minority of wrong pixels cannot bias (a non-uniform scale the
    student gets wrong must not shift the scale of the cases they get right): refit on the
    better half, then on every pixel that fit explains to within ``tolerance`` of the
    brightest colour. ``fast`` solves the normal equations where that is accurate (see
    :func:`_lstsq`): for ranking hypotheses, not for the verdict's scale."""
    coef = _lstsq(A, y, fast)
    norm = np.maximum(_abs_max_columns(y), 1e-9)
    buf = np.empty(np.broadcast_shapes(y.shape, (len(A), coef.shape[-1]) if coef.ndim > 1 else (len(A),)),
                   np.result_type(A, y, coef))

    def residual(c):
        r = np.subtract(y, A @ c, out=buf)
        np.abs(r, out=r)
        r /= norm
        return max_columns(r) if r.ndim > 1 else r.copy()

    r = residual(coef)
    half = r <= _median(r)
    if half.sum() >= A.shape[1]:
        coef = _lstsq(A[half], y[half], fast)
    keep = residual(coef) <= tolerance
    if keep.sum() >= max(A.shape[1], 0.3 * len(y)):
        coef = _lstsq(A[keep], y[keep], fast)
    return coef


def fit_scale(pairs: list[tuple[np.ndarray, np.ndarray, np.ndarray]], tolerance: float = 0.02) -> np.ndarray:
    """Per-channel k with colour ~ k * shade over (colour, shade, mask) triples, robustly."""
    shade = np.concatenate([s[m] for _, s, m in pairs]).astype(np.float64)
    colour = np.concatenate([c[m] for c, _, m in pairs]).astype(np.float64)
    if not (shade > 0).any():
        return np.zeros(3)
    return robust_lstsq(shade[:, None], colour, tolerance, fast=True)[0]


class StudentImage:
    """One render of the student's, with what every comparison of it needs computed once:
    its eroded coverage, the 3x3 range of its depth and of each colour channel. Comparing it
    with several references (or at several scales) shares that work, and the colour is
    normalised only at the pixels compared: x -> float32(x / k) is monotonic, so the 3x3
    range of the normalised colour is the normalised 3x3 range (bounds swapped for k < 0)."""

    def __init__(self, colour: np.ndarray, depth: np.ndarray, coverage: np.ndarray):
        self.colour, self.depth, self.coverage = colour, np.asarray(depth, np.float32), coverage
        self._eroded = None
        self._depth_range = None
        self._channels = None

    @property
    def eroded(self) -> np.ndarray:
        if self._eroded is None:
            self._eroded = erode(self.coverage)
        return self._eroded

    @property
    def depth_range(self):
        if self._depth_range is None:
            self._depth_range = tuple(x.ravel() for x in range_of(self.depth))
        return self._depth_range

    @property
    def channels(self) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        """(values, 3x3 min, 3x3 max) of each colour channel, flattened."""
        if self._channels is None:
            col = np.ascontiguousarray(self.colour, dtype=np.float32)
            lo, hi = range_of(col)
            n = col.shape[-1]
            self._channels = [(np.ascontiguousarray(col[..., c]).ravel(), np.ascontiguousarray(lo[..., c]).ravel(),
                               np.ascontiguousarray(hi[..., c]).ravel()) for c in range(n)]
        return self._channels


def _normalise_at(x: np.ndarray, k: np.float64) -> np.ndarray:
    """float32(x / k) computed in float64, as :func:`normalised` does."""
    return np.true_divide(x, k, dtype=np.float64).astype(np.float32)


def case_metrics(colour: np.ndarray, depth: np.ndarray, coverage: np.ndarray, ref: RefImage,
                 scale: np.ndarray, shading_tolerance: float,
                 student: StudentImage | None = None) -> dict[str, float]:
    """Coverage, depth and shading metrics of one render against one reference. Pass the
    same ``student`` (a :class:`StudentImage` of colour, depth, coverage) to compare one
    render with several references without repeating the work that does not depend on them."""
    st = student if student is not None else StudentImage(colour, depth, coverage)
    rp = _prep(ref)
    cov = st.coverage
    mismatch = np.count_nonzero(cov & rp.dilated_not) + np.count_nonzero(rp.eroded & ~cov)
    m: dict[str, float] = {"coverage_mismatch": float(mismatch / max(rp.count, 1))}
    ref_inner = rp.inner_count
    inner = st.eroded & rp.eroded
    if not inner.any():
        m.update(depth_p99=1.0 if ref_inner else 0.0, shading_bad_fraction=1.0 if ref_inner else 0.0,
                 shading_p99=1.0 if ref_inner else 0.0, brightness_ratio=0.0 if ref_inner else 1.0)
        return m
    idx = np.flatnonzero(inner)
    d_lo, d_hi = st.depth_range
    ref_depth = np.asarray(ref.depth, np.float32).ravel()
    dd = fuzzy_at(st.depth.ravel()[idx], d_lo[idx], d_hi[idx],
                  ref_depth[idx], rp.depth_lo.ravel()[idx], rp.depth_hi.ravel()[idx])
    m["depth_p99"] = float(np.percentile(dd, 99))
    scale = np.asarray(scale, dtype=np.float64)
    live = np.abs(scale) > max(1e-3, 0.02 * float(np.abs(scale).max(initial=0.0)))  # as normalised()
    if not live.any():  # nothing lit in any channel
        m.update(shading_bad_fraction=1.0, shading_p99=1.0, brightness_ratio=0.0)
        return m
    shade = np.asarray(ref.shade, np.float32).ravel()[idx]
    s_lo, s_hi = rp.shade_lo.ravel()[idx], rp.shade_hi.ravel()[idx]
    err = total = None
    for c in np.flatnonzero(live):
        k = scale[c]
        values, lo, hi = st.channels[c]
        if k < 0:
            lo, hi = hi, lo
        a = _normalise_at(values[idx], k)
        e = fuzzy_at(a, _normalise_at(lo[idx], k), _normalise_at(hi[idx], k), shade, s_lo, s_hi)
        err = e if err is None else np.maximum(err, e, out=err)
        total = a if total is None else total + a
    m["shading_bad_fraction"] = float(np.count_nonzero(err > shading_tolerance) / err.size)
    m["shading_p99"] = float(np.percentile(err, 99))
    r = ref.shade.ravel()[idx].astype(np.float64)
    s = (total / np.float32(np.count_nonzero(live))).astype(np.float64)  # the channels' mean
    m["brightness_ratio"] = float((s * r).sum() / max((r * r).sum(), 1e-12))
    return m
