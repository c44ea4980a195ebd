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


def erode(mask: np.ndarray) -> np.ndarray:
    return cv2.erode(mask.astype(np.uint8), _K3, borderType=cv2.BORDER_CONSTANT, borderValue=0).astype(bool)


def dilate(mask: np.ndarray) -> np.ndarray:
    return cv2.dilate(mask.astype(np.uint8), _K3).astype(bool)


def _range_distance(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from a to the [min, max] of b's 3x3 neighbourhood, per pixel and channel."""
    lo = cv2.erode(b, _K3, borderType=cv2.BORDER_REPLICATE)
    hi = cv2.dilate(b, _K3, borderType=cv2.BORDER_REPLICATE)
    return np.maximum(np.maximum(lo - a, a - hi), 0.0)


def fuzzy_difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-pixel difference tolerant to one-pixel shifts, symmetric in a and b."""
    a = np.ascontiguousarray(a, dtype=np.float32)
    b = np.ascontiguousarray(b, dtype=np.float32)
    return np.maximum(_range_distance(a, b), _range_distance(b, a))


def coverage_mismatch(student: np.ndarray, reference: np.ndarray) -> float:
    """Pixels drawn outside the dilated reference or missing inside the eroded one, per reference pixel."""
    extra = student & ~dilate(reference)
    missing = erode(reference) & ~student
    return float((extra.sum() + missing.sum()) / max(int(reference.sum()), 1))


def interior(student_coverage: np.ndarray, reference: RefImage) -> np.ndarray:
    """Pixels well inside both silhouettes: where depth and shading are compared."""
    return erode(student_coverage) & erode(reference.coverage)


def normalised(colour: np.ndarray, scale: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Colour divided by the per-channel scale; channels with (almost) no light are dropped."""
    scale = np.asarray(scale, dtype=np.float64)
    live = np.abs(scale) > max(1e-3, 0.02 * float(np.abs(scale).max(initial=0.0)))
    if not live.any():
        return np.zeros(colour.shape[:2] + (0,), np.float32), live
    return (colour[..., live] / scale[live]).astype(np.float32), live


def robust_lstsq(A: np.ndarray, y: np.ndarray, tolerance: float) -> np.ndarray:
    """Least squares that a minority of wrong pixels cannot bias (a non-uniform scale the
    student gets wrong must not shift the scale of the cases they get right): refit on the
    better half, then on every pixel that fit explains to within ``tolerance`` of the
    brightest colour."""
    coef, *_ = np.linalg.lstsq(A, y, rcond=None)
    norm = np.maximum(np.abs(y).max(axis=0), 1e-9)

    def residual(c):
        return (np.abs(y - A @ c) / norm).max(axis=1)

    r = residual(coef)
    half = r <= np.median(r)
    if half.sum() >= A.shape[1]:
        coef, *_ = np.linalg.lstsq(A[half], y[half], rcond=None)
    keep = residual(coef) <= tolerance
    if keep.sum() >= max(A.shape[1], 0.3 * len(y)):
        coef, *_ = np.linalg.lstsq(A[keep], y[keep], rcond=None)
    return coef


def fit_scale(pairs: list[tuple[np.ndarray, np.ndarray, np.ndarray]], tolerance: float = 0.02) -> np.ndarray:
    """Per-channel k with colour ~ k * shade over (colour, shade, mask) triples, robustly."""
    shade = np.concatenate([s[m] for _, s, m in pairs]).astype(np.float64)
    colour = np.concatenate([c[m] for c, _, m in pairs]).astype(np.float64)
    if not (shade > 0).any():
        return np.zeros(3)
    return robust_lstsq(shade[:, None], colour, tolerance)[0]


def case_metrics(colour: np.ndarray, depth: np.ndarray, coverage: np.ndarray, ref: RefImage,
                 scale: np.ndarray, shading_tolerance: float) -> dict[str, float]:
    inner = interior(coverage, ref)
    m: dict[str, float] = {"coverage_mismatch": coverage_mismatch(coverage, ref.coverage)}
    ref_inner = int(erode(ref.coverage).sum())
    if not inner.any():
        m.update(depth_p99=1.0 if ref_inner else 0.0, shading_bad_fraction=1.0 if ref_inner else 0.0,
                 shading_p99=1.0 if ref_inner else 0.0, brightness_ratio=0.0 if ref_inner else 1.0)
        return m
    dd = fuzzy_difference(depth, ref.depth)[inner]
    m["depth_p99"] = float(np.percentile(dd, 99))
    norm, live = normalised(colour, scale)
    if norm.shape[-1] == 0:  # nothing lit in any channel
        m.update(shading_bad_fraction=1.0, shading_p99=1.0, brightness_ratio=0.0)
        return m
    shade = np.repeat(ref.shade[..., None], norm.shape[-1], axis=-1)
    err = fuzzy_difference(norm, shade).max(axis=-1)[inner]
    m["shading_bad_fraction"] = float((err > shading_tolerance).mean())
    m["shading_p99"] = float(np.percentile(err, 99))
    r = ref.shade[inner].astype(np.float64)
    s = norm[inner].mean(axis=-1).astype(np.float64)
    m["brightness_ratio"] = float((s * r).sum() / max((r * r).sum(), 1e-12))
    return m
