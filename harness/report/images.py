"""Report pictures: thumbnails and difference heatmaps.

* :func:`thumbnail` shrinks an image for the HTML report (long side 144 px by default).
* :func:`diff_heatmap` colours the per-pixel difference of two images with OpenImageIO's
  ``inferno`` colour map on a fixed scale, so heatmaps of different cases compare directly.
"""

from __future__ import annotations

import numpy as np
import OpenImageIO as oiio

from harness.imagefile import as_hwc, to_float

THUMB_LONG_SIDE = 144
HEATMAP_FULL_SCALE = 0.25  # a difference of this much (or more) in any channel is full yellow


def resize(img: np.ndarray, width: int, height: int) -> np.ndarray:
    """Resample a float image to ``width`` x ``height``: area-averaged when shrinking, crisp
    pixels (nearest) when enlarging a tiny render."""
    a = to_float(img)
    h, w, c = a.shape
    if (w, h) == (width, height):
        return a
    if c <= 4:
        import cv2

        shrink = width <= w and height <= h
        out = cv2.resize(
            np.ascontiguousarray(a),
            (int(width), int(height)),
            interpolation=cv2.INTER_AREA if shrink else cv2.INTER_NEAREST_EXACT,
        )
        return as_hwc(out)
    src = oiio.ImageBuf(np.ascontiguousarray(a))
    roi = oiio.ROI(0, int(width), 0, int(height), 0, 1, 0, c)
    if width >= w and height >= h:  # enlarging a tiny render: keep the pixels crisp
        dst = oiio.ImageBufAlgo.resample(src, interpolate=False, roi=roi)
    else:
        dst = oiio.ImageBufAlgo.resize(src, roi=roi)
    if dst.has_error:
        raise RuntimeError(f"resize failed: {dst.geterror()}")
    return as_hwc(np.asarray(dst.get_pixels(oiio.FLOAT), dtype=np.float32))


def thumb_size(width: int, height: int, long_side: int = THUMB_LONG_SIDE) -> tuple[int, int]:
    s = long_side / max(width, height)
    return max(1, round(width * s)), max(1, round(height * s))


def thumbnail(img: np.ndarray, long_side: int = THUMB_LONG_SIDE) -> np.ndarray:
    """The image scaled so its long side is ``long_side`` pixels (float, RGB)."""
    a = to_rgb(to_float(img))
    h, w, _ = a.shape
    tw, th = thumb_size(w, h, long_side)
    return resize(a, tw, th)


def to_rgb(img: np.ndarray) -> np.ndarray:
    a = as_hwc(img)
    c = a.shape[2]
    if c == 3:
        return a
    if c == 1:
        return np.repeat(a, 3, axis=2)
    if c == 2:
        return np.concatenate([a, np.zeros_like(a[:, :, :1])], axis=2)
    return a[:, :, :3]


def difference(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Per-pixel largest absolute channel difference, ``(H, W)`` float32.

    ``b`` is resampled to ``a``'s size when the sizes differ (that is itself reported elsewhere).
    """
    fa = to_rgb(to_float(a))
    fb = to_rgb(to_float(b))
    if fa.shape != fb.shape:
        fb = resize(fb, fa.shape[1], fa.shape[0])
    d = np.abs(fa - fb)
    out = d[:, :, 0].copy()
    for c in range(1, d.shape[2]):  # max over channels (numpy's reduction over a short axis is slow)
        np.maximum(out, d[:, :, c], out=out)
    return out


def colormap(values: np.ndarray, full_scale: float = 1.0, name: str = "inferno") -> np.ndarray:
    """Map an ``(H, W)`` array 0..full_scale through an OpenImageIO colour map: float RGB."""
    v = np.clip(np.nan_to_num(np.asarray(values, np.float32), nan=1.0) / float(full_scale), 0, 1)
    lut = _colormap_lut(name)
    idx = (v * np.float32(len(lut) - 1) + np.float32(0.5)).astype(np.intp)
    return as_hwc(np.take(lut, idx, axis=0))


_LUTS: dict[str, np.ndarray] = {}


def _colormap_lut(name: str, n: int = 16384) -> np.ndarray:
    """OpenImageIO's colour map sampled once at n points (the nearest is used: within 2e-4 of
    color_map itself, a tenth of its cost per image)."""
    if name not in _LUTS:
        ramp = np.linspace(0.0, 1.0, n, dtype=np.float32)[None, :, None]
        out = oiio.ImageBufAlgo.color_map(oiio.ImageBuf(np.ascontiguousarray(ramp)), 0, name)
        if out.has_error:
            raise RuntimeError(f"color_map({name}) failed: {out.geterror()}")
        _LUTS[name] = np.asarray(out.get_pixels(oiio.FLOAT), dtype=np.float32).reshape(n, 3)
    return _LUTS[name]


def diff_heatmap(a: np.ndarray, b: np.ndarray, full_scale: float = HEATMAP_FULL_SCALE) -> np.ndarray:
    """Heatmap of ``|a - b|`` (largest channel): black = equal, yellow >= ``full_scale``."""
    return colormap(difference(a, b), full_scale)


def heatmap_legend(width: int = 144, height: int = 10) -> np.ndarray:
    """A horizontal strip of the heatmap colour scale, 0 on the left, full scale on the right."""
    ramp = np.tile(np.linspace(0.0, 1.0, width, dtype=np.float32), (height, 1))
    return colormap(ramp, 1.0)
