"""Reference images as float32 OpenEXR files: channels shade, depth, coverage, and the case's
identity (id, content hash, harness version, source) in the header, so a stale file is known."""

from __future__ import annotations

import os
import re
import stat
from pathlib import Path

import numpy as np

from harness import __version__
from harness.reference.image import RefImage

CHANNELS = ("shade", "depth", "coverage")


def exr_name(case) -> str:
    """A file name for the case's reference: its id with anything unsafe replaced."""
    return re.sub(r"[^A-Za-z0-9_.@-]", "_", case.id) + ".exr"


def _oiio():
    import OpenImageIO as oiio

    return oiio


def write_reference_exr(
    path: str | os.PathLike,
    ref: RefImage,
    case=None,
    source: str = "",
    extra: dict[str, str] | None = None,
    own: bool = False,
) -> Path:
    """float32 EXR with channels shade, depth, coverage and the case's identity in the header;
    written atomically (temp file beside it, then os.replace)."""
    oiio = _oiio()
    path = Path(path)
    h, w = ref.shade.shape
    data = np.ascontiguousarray(
        np.stack([ref.shade.astype(np.float32), ref.depth.astype(np.float32), ref.coverage.astype(np.float32)], axis=-1)
    )
    spec = oiio.ImageSpec(w, h, 3, oiio.FLOAT)
    spec.channelnames = CHANNELS
    spec.attribute("compression", "zip")
    meta = {"harness:version": __version__, "harness:source": source}
    if case is not None:
        meta.update({"harness:case_id": case.id, "harness:case_hash": case.content_hash()})
    meta.update(extra or {})
    for k, v in meta.items():
        spec.attribute(k, str(v))
    from harness.imagefile import write_spec  # OpenImageIO only where an EXR is written

    return write_spec(path, spec, data, own=own)


class BadCacheFile(Exception):
    pass


def read_reference_exr(path: str | os.PathLike) -> tuple[RefImage, dict[str, str]]:
    """Read a reference EXR; raises BadCacheFile on any read error or malformed content."""
    oiio = _oiio()
    path = str(path)
    try:  # OpenImageIO would wait on a FIFO or read /dev/zero without end: regular files only
        regular = stat.S_ISREG(os.stat(path).st_mode)
    except OSError as e:
        raise BadCacheFile(f"cannot open: {e.strerror}") from None
    if not regular:
        raise BadCacheFile("not a regular file")
    inp = oiio.ImageInput.open(path)
    if inp is None:
        raise BadCacheFile(f"cannot open: {oiio.geterror()}")
    try:
        spec = inp.spec()
        names = list(spec.channelnames)
        if sorted(names) != sorted(CHANNELS) or spec.nchannels != 3:
            raise BadCacheFile(f"channels {names}, expected {list(CHANNELS)}")
        if spec.depth != 1 or spec.format != oiio.FLOAT:
            raise BadCacheFile(f"pixel format {spec.format}, expected float")
        meta = {a.name: str(a.value) for a in spec.extra_attribs if a.name.startswith("harness:")}
        px = inp.read_image(0, 0, 0, 3, oiio.FLOAT)
        err = inp.geterror()
        if px is None or err:
            raise BadCacheFile(f"cannot read pixels: {err or oiio.geterror() or 'no data'}")
    finally:
        inp.close()
    px = np.asarray(px, dtype=np.float32).reshape(spec.height, spec.width, 3)
    ch = {n: px[..., names.index(n)] for n in CHANNELS}
    cov = ch["coverage"]
    if not (
        np.all(np.isfinite(px))
        and np.all((cov == 0) | (cov == 1))
        and ch["shade"].min() >= 0
        and ch["shade"].max() <= 1
        and ch["depth"].min() >= 0
        and ch["depth"].max() <= 1
    ):
        raise BadCacheFile("values out of range (not a reference)")
    ref = RefImage(np.ascontiguousarray(ch["shade"]), np.ascontiguousarray(ch["depth"]), cov == 1)
    return ref, meta
