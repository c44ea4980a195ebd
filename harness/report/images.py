"""Report pictures: thumbnails and difference heatmaps.

* :func:`thumbnail` shrinks an image for the HTML report (long side 144 px by default).
* :func:`diff_heatmap` colours the per-pixel difference of two images with OpenImageIO's
  ``inferno`` colour map on a fixed scale, so heatmaps of different cases compare directly.
"""

from __future__ import annotations

import functools

import numpy as np
import OpenImageIO as oiio

from harness.imagefile import as_hwc, frozen, is_frozen, of_frozen, to_float

THUMB_LONG_SIDE = 144
HEATMAP_FULL_SCALE = 0.25  # a difference of this much (or more) in any channel is full yellow


def resize(img: np.ndarray, width: int, height: int) -> np.ndarray:
    """Resample a float image to ``width`` x ``height``: area-averaged when shrinking, crisp
    pixels (nearest) when enlarging a tiny render."""
    return _resize(to_float(img), width, height)


def _resize(a: np.ndarray, width: int, height: int) -> np.ndarray:
    """:func:`resize` of a float32 image without NaN or infinity (:func:`to_float`'s)."""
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
    """The image scaled so its long side is ``long_side`` pixels (float, RGB). A frozen image
    (a reference's expected picture, shown to every student alike) gets one thumbnail, frozen
    too, while it lives (:func:`harness.imagefile.of_frozen`)."""
    return of_frozen(img, f"thumbnail-{int(long_side)}", lambda a: _thumbnail(a, long_side))  # type: ignore[return-value]


def _thumbnail(img: np.ndarray, long_side: int) -> np.ndarray:
    a = to_rgb(as_hwc(img))
    h, w, _ = a.shape
    tw, th = thumb_size(w, h, long_side)
    out = _resize(a, tw, th) if a.dtype == np.float32 and (w, h) != (tw, th) else None
    # every pixel of a float image reaches the thumbnail when it shrinks (an area average; an
    # enlarged one's pixels are copied or not shown): finite there, finite everywhere it shows,
    # so the full image's scan in to_float is done on the thumbnail, a third of its size
    if out is None or not np.isfinite(out).all():
        out = _resize(to_rgb(to_float(img)), tw, th)
    if not is_frozen(img) or is_frozen(out):
        return out
    return frozen(out if out.base is None else out.copy())  # the thumbnail of a frozen image is frozen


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
    fa, fb = to_rgb(as_hwc(a)), to_rgb(as_hwc(b))
    if fa.dtype == fb.dtype == np.float32 and fa.shape == fb.shape:
        out = _max_abs_difference(fa, fb)
        if np.isfinite(out).all():  # a NaN or infinity in either image would be here too
            return out  # to_float's scans of both, a channel each, done on the difference
    fa = to_rgb(to_float(a))
    fb = to_rgb(to_float(b))
    if fa.shape != fb.shape:
        fb = _resize(fb, fa.shape[1], fa.shape[0])
    return _max_abs_difference(fa, fb)


def _max_abs_difference(fa: np.ndarray, fb: np.ndarray) -> np.ndarray:
    # a channel at a time (numpy's arithmetic and reductions over a short last axis are slow)
    out = np.abs(fa[:, :, 0] - fb[:, :, 0])
    for c in range(1, fa.shape[2]):
        np.maximum(out, np.abs(fa[:, :, c] - fb[:, :, c]), out=out)
    return out


def colormap(values: np.ndarray, full_scale: float = 1.0, name: str = "inferno") -> np.ndarray:
    """Map an ``(H, W)`` array 0..full_scale through an OpenImageIO colour map: float RGB."""
    v = np.asarray(values, np.float32)
    if not np.isfinite(v).all():  # a difference of finite images is finite: no copy then
        v = np.nan_to_num(v, nan=1.0)
    v = np.clip(v / float(full_scale), 0, 1)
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


def diff_heatmap(
    a: np.ndarray, b: np.ndarray, full_scale: float = HEATMAP_FULL_SCALE, drawn: np.ndarray | None = None
) -> np.ndarray:
    """Heatmap of ``|a - b|`` (largest channel): black = equal, yellow >= ``full_scale``.

    ``drawn``: an ``(H, W)`` mask outside which both images are zero (a render's clear colour,
    a reference's background): the difference is computed in its box only, a quarter of a case's
    image or less, and the rest is the colour of 0. The same pixels as without it."""
    if drawn is None or a.shape[:2] != b.shape[:2] or drawn.shape != a.shape[:2]:
        return colormap(difference(a, b), full_scale)
    import cv2

    x, y, w, h = cv2.boundingRect(np.ascontiguousarray(drawn, dtype=bool).view(np.uint8))
    H, W = drawn.shape
    out = np.empty((H, W * 3), np.float32)
    # the colour of 0 row by row: broadcast over a (H, W, 3) array it took 15 times as long
    out[:] = np.tile(colormap(np.zeros((1, 1), np.float32), full_scale)[0, 0], W)
    out = out.reshape(H, W, 3)
    if w:
        out[y : y + h, x : x + w] = colormap(difference(a[y : y + h, x : x + w], b[y : y + h, x : x + w]), full_scale)
    return out


@functools.lru_cache(maxsize=4)
def heatmap_legend(width: int = 144, height: int = 10) -> np.ndarray:
    """A horizontal strip of the heatmap colour scale, 0 on the left, full scale on the right
    (frozen: every report shows the same one)."""
    ramp = np.tile(np.linspace(0.0, 1.0, width, dtype=np.float32), (height, 1))
    return frozen(np.array(colormap(ramp, 1.0)))
