"""Image files through OpenImageIO: float32 ``(H, W, C)`` arrays, rows top-down.

Values are nominally 0..1 (lighting may exceed 1). Conversion to 8 bit is a plain clamp to 0..1
and scale to 0..255: no sRGB transfer curve, because the assignment's shaders write linear values
straight to an 8-bit framebuffer and that is what the student sees on screen.
:func:`read_image` / :func:`write_image` pick the format from the file extension (``.png`` is
written as 8 bit, ``.exr`` as float, keeping values above 1).
"""

from __future__ import annotations

import errno
import hashlib
import os
import weakref
from collections.abc import Callable
from pathlib import Path

import numpy as np
import OpenImageIO as oiio

from harness.atomic import atomic_path, atomic_write

_FLOAT_EXT = {".exr", ".hdr", ".tif", ".tiff"}


def as_hwc(img: np.ndarray) -> np.ndarray:
    a = np.asarray(img)
    if a.ndim == 2:
        a = a[:, :, None]
    if a.ndim != 3 or a.shape[0] < 1 or a.shape[1] < 1:
        raise ValueError(f"expected an (H, W) or (H, W, C) image, got shape {a.shape}")
    return a


def to_float(img: np.ndarray) -> np.ndarray:
    """Any image array as float32 ``(H, W, C)``; uint8/uint16 are scaled to 0..1, bool to 0/1.
    A finite float32 image is returned as it is (a view at most), not copied: read it only."""
    a = as_hwc(img)
    if a.dtype == np.uint8:
        return a.astype(np.float32) / 255.0
    if a.dtype == np.uint16:
        return a.astype(np.float32) / 65535.0
    a = a.astype(np.float32, copy=False)
    if np.isfinite(a).all():  # the usual case: nan_to_num would copy and scan three times
        return a
    return np.nan_to_num(a, nan=0.0, posinf=1e30, neginf=-1e30)


def to_uint8(img: np.ndarray) -> np.ndarray:
    """Plain clamp to 0..1, scale to 0..255, round (no sRGB curve). NaN becomes 0."""
    a = as_hwc(img)
    if a.dtype == np.uint8:
        return a
    if a.dtype == np.float32:  # fmax/fmin skip NaN: NaN is 0, +-inf 1 and 0, as through to_float, without its scan
        t = np.fmax(a, 0.0)
        np.fmin(t, 1.0, out=t)
    else:
        t = np.clip(to_float(a), 0.0, 1.0)  # to_float: NaN is 0
    t *= 255.0  # in place: the same float32 arithmetic as clip(a) * 255 + 0.5, without temporaries
    t += 0.5
    return t.astype(np.uint8)


def read_image(path: str | Path) -> np.ndarray:
    """Read any image OpenImageIO knows as float32 ``(H, W, C)``, rows top-down."""
    buf = oiio.ImageBuf(str(path))
    if buf.has_error:
        raise OSError(f"cannot read image {path}: {buf.geterror()}")
    px = buf.get_pixels(oiio.FLOAT)
    if px is None or buf.has_error:
        raise OSError(f"cannot read image {path}: {buf.geterror() or 'no pixels'}")
    return as_hwc(np.asarray(px, dtype=np.float32))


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


def write_spec(path: str | os.PathLike, spec, data: np.ndarray, own: bool = False) -> Path:
    """Write ``data`` as OpenImageIO's ``spec`` says, atomically (format by extension); ``own``
    as :func:`harness.atomic.atomic_path` takes it."""
    path = Path(path)
    with atomic_path(path, suffix=path.suffix, own=own) as tmp:
        out = oiio.ImageOutput.create(str(tmp))
        if out is None:
            raise OSError(f"no OpenImageIO writer for {path.name}: {oiio.geterror()}")
        try:
            ok = out.open(str(tmp), spec) and out.write_image(np.ascontiguousarray(data))
            why = "" if ok else out.geterror()
        finally:
            ok = out.close() and ok  # a full disk may show only when the last block is flushed
        if ok and not own:
            why = _unreadable(tmp, spec)
            ok = not why
        if not ok:
            raise _write_error(path, why or out.geterror(), data.nbytes)
    return path


def _unreadable(path: Path, spec) -> str:
    """Why the file just written does not read back as ``spec`` says ("" where it does): a
    writer may report success for a file the disk cut short (OpenImageIO's PNG writer left a
    0-byte file and said nothing on a full tmpfs). A user's output only: 0.6 ms for a 256x256
    PNG, 4.4 ms for an EXR (measured); a cache file is checked where it is read."""
    inp = oiio.ImageInput.open(str(path))
    if inp is None:
        return oiio.geterror() or "the file written cannot be read back"
    try:
        got = inp.spec()
        px = inp.read_image(0, 0, 0, spec.nchannels, oiio.FLOAT)
        if px is None or (got.width, got.height, got.nchannels) != (spec.width, spec.height, spec.nchannels):
            return inp.geterror() or "the file written is incomplete"
        return ""
    finally:
        inp.close()


def _write_error(path: Path, why: str, needed: int) -> OSError:
    """The OSError for a write OpenImageIO refused. Its message carries no errno, so a full disk
    is found from the folder's free space, measured while the partial file is still there: less
    than the uncompressed pixels (an upper bound of what the file needs, less a few header bytes)
    is ENOSPC (strerror "No space left on device", filename the folder), as a write() would say."""
    folder = path.parent
    full = "no space left" in why.lower() or "quota exceeded" in why.lower()
    if not full:
        try:
            st = os.statvfs(folder)
            full = st.f_bavail * st.f_frsize < needed + 4096
        except OSError:  # the folder went away: OpenImageIO's words are all there is
            pass
    if full:
        return OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(folder))
    return OSError(f"cannot write {path}: {why or 'OpenImageIO gave no reason'}")


_PNG_CACHE: dict[tuple, bytes] = {}  # pixels -> PNG bytes, most recently used last
_PNG_CACHE_SIZE = 400


def png_bytes(img: np.ndarray) -> bytes:
    """An 8-bit PNG (1, 3 or 4 channels) through OpenCV's encoder: a report writes hundreds,
    and OpenImageIO's PNG writer at compression level 9 took 4 ms each. A frozen image
    (:func:`of_frozen`) is encoded once while it lives."""
    return of_frozen(img, "png", _png_bytes)


def _png_bytes(img: np.ndarray) -> bytes:
    import cv2

    data = np.ascontiguousarray(to_uint8(img))
    # SHA-1 of the pixels: a cache key (not a signature), twice as fast as BLAKE2b where the CPU has SHA instructions
    key = (data.shape, hashlib.sha1(data.data, usedforsecurity=False).digest())
    encoded = _PNG_CACHE.pop(key, None)  # a report repeats images (references at the same scale)
    if encoded is None:
        c = data.shape[2]
        if c not in (1, 3, 4):
            raise ValueError(f"a PNG has 1, 3 or 4 channels, not {c}")
        bgr = data[:, :, 0] if c == 1 else cv2.cvtColor(data, cv2.COLOR_RGB2BGR if c == 3 else cv2.COLOR_RGBA2BGRA)
        ok, buf = cv2.imencode(".png", np.ascontiguousarray(bgr), _png_params(cv2))
        if not ok:
            raise OSError("OpenCV cannot encode this image as PNG")
        encoded = buf.tobytes()
    _PNG_CACHE[key] = encoded
    while len(_PNG_CACHE) > _PNG_CACHE_SIZE:
        _PNG_CACHE.pop(next(iter(_PNG_CACHE)))
    return encoded


def _png_params(cv2) -> list[int]:
    """Compression level 3 with one PNG filter ("sub") for every row, where this OpenCV can
    choose it: libpng's adaptive choice tries all five filters on each row, and on renders and
    heatmaps over a flat background "sub" compresses as well (within a few percent, often
    smaller) three to five times faster. Lossless either way: the same pixels."""
    params = [cv2.IMWRITE_PNG_COMPRESSION, 3]
    if hasattr(cv2, "IMWRITE_PNG_FILTER"):  # OpenCV >= 4.10
        params += [cv2.IMWRITE_PNG_FILTER, cv2.IMWRITE_PNG_FILTER_SUB]
    return params


_FROZEN: dict[tuple[int, str], tuple[weakref.ref, object]] = {}


def of_frozen(img: np.ndarray, what: str, make: Callable[[np.ndarray], object]) -> object:
    """``make(img)``, made once per image and ``what`` while the image lives, where the image is
    frozen: a read-only array that owns its pixels (no writable base can change them), such as a
    reference's expected picture (:meth:`harness.reference.image.RefImage.expected_colour`),
    which every student of a batch whose c_d and E_L are the harness's is shown. Any other
    image: ``make(img)`` each time. Nothing here keeps an image alive."""
    if not is_frozen(img):
        return make(img)
    key = (id(img), what)
    hit = _FROZEN.get(key)
    if hit is not None and hit[0]() is img:
        return hit[1]
    value = make(img)
    # the entry goes with the image: its id may be reused only after the image is gone
    # (the table bound as a default: at interpreter exit the module's globals are gone before the images)
    _FROZEN[key] = (weakref.ref(img, lambda _, key=key, table=_FROZEN: table.pop(key, None)), value)
    return value


def is_frozen(img: object) -> bool:
    """A read-only array that owns its pixels (:func:`of_frozen`)."""
    return isinstance(img, np.ndarray) and img.base is None and not img.flags.writeable


def frozen(img: np.ndarray) -> np.ndarray:
    """``img`` made read-only, for :func:`of_frozen` (an array that owns its pixels)."""
    img.flags.writeable = False
    return img
