"""References shipped inside the package, so that a first check on a new machine renders nothing.

``harness/data/references/`` holds, per source, ``<source>.bin``: every case of the default
suite, each with its id and content hash, and the cross-check's verdict on them,
``notes/<key>.json``. Rendering them costs a cold check 5 to 6 s (the analytic ray cast beside
the pyrender child); reading one source's 40 cases costs 30 to 80 ms (measured on a busy 2-core
machine, the first read of a process the slowest), so they are read each time and never copied
into the user's cache. They are read-only: ``python -m harness.make_references`` (``make
references``) renders them afresh and rewrites the folder.

Never stale, never trusted blindly: each file's header records the format and a hash of the
source text of the code that makes references (:data:`CODE_FILES`), and a file made by other
code is not used at all, nor is a note made by other code; a case is used only where its id,
content hash and size match; a file of the wrong length, with a wrong CRC-32 or an undecodable case raises
:class:`BadBundle`, and the caller renders instead. ``$HARNESS_NO_BUNDLE`` (any non-empty value)
turns the bundle off, for tests of rendering and of the user's cache.

Layout of ``<source>.bin``: ``MAGIC``, a 4-byte little-endian length and that many bytes of
JSON header (format, source, code hash, and per case its id, content hash, size, box of drawn
pixels and its compressed bytes' offset and length), the cases' compressed bytes, and a CRC-32
of everything before it. Per case only the box of drawn pixels is kept (outside it the picture
is background, as in the user cache's pack), zlib-compressed: shade and depth as float32 bit
patterns differenced along each row (wrapping uint32) with their four byte planes apart (smooth
surfaces then compress to about a seventh), coverage bit-packed.
"""

from __future__ import annotations

import json
import os
import zlib
from importlib.resources import files
from pathlib import Path

import numpy as np

from harness import cachedir
from harness.reference.image import BACKGROUND, RefImage
from harness.safefile import read_regular

FORMAT = 1
MAGIC = b"HARNESS-REFS\n"
# the source text whose change can change a reference (package-relative paths)
CODE_FILES = (
    "reference/analytic.py",
    "reference/pyrender_child.py",
    "reference/image.py",
    "scene/solids.py",
    "scene/transforms.py",
)
BUNDLE_DIR = Path(str(files("harness") / "data" / "references"))


class BadBundle(Exception):
    """A bundled file that cannot be read as it was written: ignored, the references rendered."""


def enabled() -> bool:
    """False where ``$HARNESS_NO_BUNDLE`` is set: every reference then comes from the cache or a render."""
    return not os.environ.get("HARNESS_NO_BUNDLE")


def code_hash() -> str:
    """Hash of the reference-making code as installed (read as package files, wheel or checkout)."""
    return cachedir.code_hash(CODE_FILES)[:20]


def path_of(source: str, folder: Path | None = None) -> Path:
    return (folder or BUNDLE_DIR) / f"{source}.bin"


# ------------------------------------------------------------------ one case's bytes
def _encode(ref: RefImage) -> tuple[tuple[int, int, int, int], bytes]:
    y0, y1, x0, x1 = box = ref.drawn_box()
    parts = []
    for a in (ref.shade, ref.depth):
        bits = np.ascontiguousarray(a[y0:y1, x0:x1], np.float32).view(np.uint32)
        diff = np.diff(bits, axis=1, prepend=np.zeros((y1 - y0, 1), np.uint32))
        parts.append(diff.view(np.uint8).reshape(-1, 4).T.tobytes())  # byte planes
    parts.append(np.packbits(ref.coverage[y0:y1, x0:x1]).tobytes())
    return box, zlib.compress(b"".join(parts), 9)


def _decode(data: bytes, box, height: int, width: int) -> RefImage:
    y0, y1, x0, x1 = box
    h, w = y1 - y0, x1 - x0
    n = h * w
    size = 8 * n + (n + 7) // 8
    try:
        raw = zlib.decompress(data, bufsize=max(size, 1))  # its size known: no growing and copying
    except zlib.error as e:
        raise BadBundle(f"a case does not decompress: {e}") from None
    if len(raw) != size:
        raise BadBundle(f"a case holds {len(raw)} bytes, its box {h}x{w} needs {size}")
    out = []
    for i, fill in enumerate(BACKGROUND[:2]):
        planes = np.frombuffer(raw, np.uint8, 4 * n, 4 * n * i).reshape(4, n)
        joined = np.empty((n, 4), np.uint8)
        for k in range(4):  # a plane at a time: four times faster than copying planes.T
            joined[:, k] = planes[k]
        full = np.zeros((height, width), np.float32)  # calloc: pages of zeros cost nothing
        if fill:
            full.fill(fill)
        np.cumsum(joined.view(np.uint32).reshape(h, w), axis=1, dtype=np.uint32, out=full[y0:y1, x0:x1].view(np.uint32))
        out.append(full)
    coverage = np.zeros((height, width), bool)
    coverage[y0:y1, x0:x1] = np.unpackbits(np.frombuffer(raw, np.uint8, offset=8 * n), count=n).reshape(h, w)
    return RefImage(out[0], out[1], coverage)


# ------------------------------------------------------------------ reading
def _read(path: Path, source: str) -> tuple[dict, memoryview] | None:
    """(header, body) of a sound file; None where there is none; BadBundle where it is damaged."""
    try:
        data = read_regular(path, cachedir.MAX_CACHE_FILE, follow=True)  # never a FIFO, never unbounded
    except FileNotFoundError:
        return None
    except OSError as e:
        raise BadBundle(f"{path.name}: unreadable: {e}") from None
    head = len(MAGIC) + 4
    if len(data) < head + 4 or not data.startswith(MAGIC):
        raise BadBundle(f"{path.name}: not a reference bundle")
    if zlib.crc32(memoryview(data)[:-4]) != int.from_bytes(data[-4:], "little"):
        raise BadBundle(f"{path.name}: CRC mismatch (truncated or damaged)")
    size = int.from_bytes(data[len(MAGIC) : head], "little")
    try:
        doc = json.loads(data[head : head + size])
        made = (doc["format"], doc["source"])
    except (ValueError, KeyError, TypeError) as e:
        raise BadBundle(f"{path.name}: bad header: {e!r}") from None
    if made != (FORMAT, source):
        raise BadBundle(f"{path.name}: format {made[0]} of {made[1]!r}, wanted format {FORMAT} of {source!r}")
    return doc, memoryview(data)[head + size : -4]


def header(source: str, folder: Path | None = None) -> dict | None:
    """The bundle file's header (format, source, code, cases), whatever code made it; None where
    there is no file; BadBundle where it is damaged."""
    found = _read(path_of(source, folder), source)
    return None if found is None else found[0]


def references(cases, source: str, folder: Path | None = None) -> dict[str, RefImage]:
    """The bundled references of those ``cases`` the bundle holds exactly (id, content hash and
    size), by case id; {} where the bundle is missing or made by other code. Raises
    :class:`BadBundle` on a damaged file: none of it is used then."""
    path = path_of(source, folder)
    found = _read(path, source)
    if found is None or found[0].get("code") != code_hash():
        return {}  # none, or made by other code: not used (`make references` makes it anew)
    head, body = found
    try:
        index = {e["id"]: e for e in head["cases"]}
        out = {}
        for case in cases:
            e = index.get(case.id)
            if e is None or e["hash"] != case.content_hash() or e["size"] != [case.width, case.height]:
                continue
            y0, y1, x0, x1 = box = e["box"]
            at, length = e["at"], e["bytes"]
            if not (
                0 <= y0 <= y1 <= case.height and 0 <= x0 <= x1 <= case.width and 0 <= at <= at + length <= len(body)
            ):
                raise BadBundle(f"{case.id}: box or bytes out of range")
            out[case.id] = _decode(body[at : at + length], box, case.height, case.width)
    except (KeyError, TypeError, ValueError) as e:
        raise BadBundle(f"{path.name}: bad header: {e!r}") from None
    except BadBundle as e:
        raise BadBundle(f"{path.name}: {e}") from None
    return out


def load_note(key: str, folder: Path | None = None):
    """The bundled cross-check note of that key, if the current code made it (else None)."""
    try:
        doc = json.loads(read_regular((folder or BUNDLE_DIR) / "notes" / f"{key}.json", 2**20, follow=True))
        if doc["format"] == FORMAT and doc["code"] == code_hash():
            return doc["value"]
    except (OSError, ValueError, KeyError, TypeError):
        pass
    return None


# ------------------------------------------------------------------ writing (make references)
def write(folder: Path, source: str, cases, refs: dict[str, RefImage]) -> Path:
    """``<folder>/<source>.bin`` holding ``refs`` of every case, written atomically."""
    from harness.atomic import atomic_write

    entries, chunks, at = [], [], 0
    for case in cases:
        box, data = _encode(refs[case.id])
        entries.append(
            {
                "id": case.id,
                "hash": case.content_hash(),
                "size": [case.width, case.height],
                "box": list(box),
                "at": at,
                "bytes": len(data),
            }
        )
        chunks.append(data)
        at += len(data)
    meta = json.dumps({"format": FORMAT, "source": source, "code": code_hash(), "cases": entries}).encode()
    data = MAGIC + len(meta).to_bytes(4, "little") + meta + b"".join(chunks)
    path = path_of(source, folder)
    atomic_write(path, data + zlib.crc32(data).to_bytes(4, "little"))
    return path


def write_note(folder: Path, key: str, value) -> Path:
    """``<folder>/notes/<key>.json``, the only note there (one suite's verdict is shipped)."""
    from harness.atomic import atomic_write

    path = folder / "notes" / f"{key}.json"
    atomic_write(path, json.dumps({"format": FORMAT, "code": code_hash(), "value": value}, indent=1).encode())
    for old in path.parent.glob("*.json"):
        if old != path:
            old.unlink()
    return path


# ------------------------------------------------------------------ python -m harness.reference.bundle
def main() -> int:
    """Says whether the shipped bundle serves the default suite, and how long reading it takes."""
    import time

    from harness.scene.suite import load_suite

    cases = load_suite().cases
    stale = 0
    for source in ("analytic", "pyrender"):
        t0 = time.perf_counter()
        try:
            found = references(cases, source)
        except BadBundle as e:
            found, why = {}, f"damaged: {e}"
        else:
            why = "" if found else "missing or made by other code"
        ms = (time.perf_counter() - t0) * 1000
        print(f"{path_of(source)}: {len(found)} of {len(cases)} cases in {ms:.0f} ms {why}".rstrip())
        stale += len(found) < len(cases)
    if stale:
        print("rebuild it with `make references` (python -m harness.make_references)")
    return 1 if stale else 0


if __name__ == "__main__":
    raise SystemExit(main())
