"""Image I/O and report pictures, through OpenImageIO.

Images in the harness are float32 ``(H, W, C)`` arrays, rows top-down, values nominally 0..1
(lighting may exceed 1). Conversion to 8 bit is a plain clamp to 0..1 and scale to 0..255: no
sRGB transfer curve, because the assignment's shaders write linear values straight to an 8-bit
framebuffer and that is what the student sees on screen.

* :func:`read_image` / :func:`write_image` pick the format from the file extension (``.png`` is
  written as 8 bit, ``.exr`` as float, keeping values above 1).
* :func:`thumbnail` shrinks an image for the HTML report (long side 144 px by default).
* :func:`diff_heatmap` colours the per-pixel difference of two images with OpenImageIO's
  ``inferno`` colour map on a fixed scale, so heatmaps of different cases compare directly.
"""
from __future__ import annotations

import hashlib
import os
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from harness.atomic import atomic_path, atomic_write

THUMB_LONG_SIDE = 144
HEATMAP_FULL_SCALE = 0.25  # a difference of this much (or more) in any channel is full yellow
_FLOAT_EXT = {".exr", ".hdr", ".tif", ".tiff"}


def _as_hwc(img: np.ndarray) -> np.ndarray:
    a = np.asarray(img)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"expected an (H, W) or (H, W, C) image, got shape {a.shape}")
    return a


def to_float(img: np.ndarray) -> np.ndarray:
    """Any image array as float32 ``(H, W, C)``; uint8/uint16 are scaled to 0..1, bool to 0/1."""
    a = _as_hwc(img)
    if a.dtype == np.uint8:
        return a.astype(np.float32) / 255.0
    if a.dtype == np.uint16:
        return a.astype(np.float32) / 65535.0
    a = a.astype(np.float32)
    if np.isfinite(a).all():  # the usual case: nan_to_num would copy and scan three times
        return a
    return np.nan_to_num(a, nan=0.0, posinf=1e30, neginf=-1e30)


def to_uint8(img: np.ndarray) -> np.ndarray:
    """Plain clamp to 0..1, scale to 0..255, round (no sRGB curve). NaN becomes 0."""
    a = _as_hwc(img)
    if a.dtype == np.uint8:
        return a
    return (np.clip(to_float(a), 0.0, 1.0) * 255.0 + 0.5).astype(np.uint8)  # to_float: NaN is 0


def read_image(path: str | Path) -> np.ndarray:
    """Read any image OpenImageIO knows as float32 ``(H, W, C)``, rows top-down."""
    buf = oiio.ImageBuf(str(path))
    if buf.has_error:
        raise OSError(f"cannot read image {path}: {buf.geterror()}")
    px = buf.get_pixels(oiio.FLOAT)
    if px is None or buf.has_error:
        raise OSError(f"cannot read image {path}: {buf.geterror() or 'no pixels'}")
    return _as_hwc(np.asarray(px, dtype=np.float32))


def write_image(path: str | Path, img: np.ndarray, metadata: dict[str, str] | None = None) -> Path:
    """Write an image, format by extension; atomic (temp file beside it, then rename).

    ``.png``/``.jpg``: 8 bit by plain clamp. ``.exr``/``.tif``/``.hdr``: float, values kept.
    """
    path = Path(path)
    ext = path.suffix.lower()
    if ext in _FLOAT_EXT:
        data = to_float(img)
        fmt = oiio.FLOAT
    else:
        data = to_uint8(img)
        fmt = oiio.UINT8
    h, w, c = data.shape
    if ext == ".png" and not metadata and c in (1, 3, 4):
        atomic_write(path, png_bytes(data))
        return path
    spec = oiio.ImageSpec(w, h, c, fmt)
    if ext == ".png":
        spec.attribute("png:compressionLevel", 9)
    for k, v in (metadata or {}).items():
        spec.attribute(str(k), str(v))
    return write_spec(path, spec, data)


def write_spec(path: str | os.PathLike, spec, data: np.ndarray) -> Path:
    """Write ``data`` as OpenImageIO's ``spec`` says, atomically (format by extension)."""
    path = Path(path)
    with atomic_path(path, suffix=path.suffix) as tmp:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None:
            raise OSError(f"no OpenImageIO writer for {path.name}: {oiio.geterror()}")
        try:
            if not out.open(str(tmp), spec) or not out.write_image(np.ascontiguousarray(data)):
                raise OSError(f"cannot write {path}: {out.geterror()}")
        finally:
            out.close()
    return path


_PNG_CACHE: dict[tuple, bytes] = {}  # pixels -> PNG bytes, most recently used last
_PNG_CACHE_SIZE = 400


def png_bytes(img: np.ndarray) -> bytes:
    """An 8-bit PNG (1, 3 or 4 channels) through OpenCV's encoder: a report writes hundreds,
    and OpenImageIO's PNG writer at compression level 9 took 4 ms each."""
    import cv2

    data = np.ascontiguousarray(to_uint8(img))
    key = (data.shape, hashlib.blake2b(data.data, digest_size=16).digest())
    encoded = _PNG_CACHE.pop(key, None)  # a report repeats images (references at the same scale)
    if encoded is None:
        c = data.shape[2]
        if c not in (1, 3, 4):
            raise ValueError(f"a PNG has 1, 3 or 4 channels, not {c}")
        bgr = data[:, :, 0] if c == 1 else cv2.cvtColor(data, cv2.COLOR_RGB2BGR if c == 3 else cv2.COLOR_RGBA2BGRA)
        ok, buf = cv2.imencode(".png", np.ascontiguousarray(bgr), [cv2.IMWRITE_PNG_COMPRESSION, 3])
        if not ok:
            raise OSError("OpenCV cannot encode this image as PNG")
        encoded = buf.tobytes()
    _PNG_CACHE[key] = encoded
    while len(_PNG_CACHE) > _PNG_CACHE_SIZE:
        _PNG_CACHE.pop(next(iter(_PNG_CACHE)))
    return encoded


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
        out = cv2.resize(np.ascontiguousarray(a), (int(width), int(height)),
                         interpolation=cv2.INTER_AREA if shrink else cv2.INTER_NEAREST_EXACT)
        return _as_hwc(out)
    src = oiio.ImageBuf(np.ascontiguousarray(a))
    roi = oiio.ROI(0, int(width), 0, int(height), 0, 1, 0, c)
    if width >= w and height >= h:  # enlarging a tiny render: keep the pixels crisp
        dst = oiio.ImageBufAlgo.resample(src, interpolate=False, roi=roi)
    else:
        dst = oiio.ImageBufAlgo.resize(src, roi=roi)
    if dst.has_error:
        raise RuntimeError(f"resize failed: {dst.geterror()}")
    return _as_hwc(np.asarray(dst.get_pixels(oiio.FLOAT), dtype=np.float32))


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
    a = _as_hwc(img)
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
    return _as_hwc(np.take(lut, idx, axis=0))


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
