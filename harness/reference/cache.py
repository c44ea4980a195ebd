"""Reference images computed once per case and kept on disk as OpenEXR files.

Layout: ``<cache>/<source>/<case id>.exr``, the cache being ``$HARNESS_CACHE_DIR`` or
``references/`` in the user's cache folder (:mod:`harness.cachedir`). Each file holds three float32 channels
``shade``, ``depth``, ``coverage`` (0/1) and, in its header, the case id, the case's content
hash, the source and the harness version. A file is used only if all of those match, its size
and channels are the case's and its values are in range; anything else (a changed case, a new
harness version, a truncated or corrupt file, an unreadable one) is recomputed, never trusted.
Files are written to a temporary name and moved into place (``os.replace``), so a reader never
sees half a file.

A whole suite's references are also kept packed in one file, ``<source>/pack-<key>.bin``:
every case's arrays, uncompressed, and a CRC-32 of them, the key hashing the harness version and
every case's id and content hash and each EXR's size, modification time and inode. Reading it
is one read instead of decoding an EXR per case (about 15 ms against 90 ms for the suite); an
EXR rewritten or replaced, a pack of the wrong length or with a wrong CRC, and the pack is not
used but rebuilt from the EXRs.

Where neither holds a case, the package's own bundle may (:mod:`harness.reference.bundle`: the
default suite's references, made by the current code, shipped read-only in the wheel). It
stands in for the user's cache only (``cache_dir`` None), and what it serves is not copied into
the cache: reading it is about as fast as reading a pack.

``source='pyrender'`` renders all missing cases in ONE child process
(``python -m harness.reference.pyrender_child``): pyrender is never imported here, so a warm check (every
reference on disk) stays free of it and of its EGL teardown.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import subprocess
import sys
import tempfile
import zlib
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from harness import __version__
from harness.cachedir import references_dir
from harness.reference import bundle
from harness.reference.exr import BadCacheFile, exr_name, read_reference_exr, write_reference_exr
from harness.reference.image import BACKGROUND, RefImage
from harness.safefile import read_cached, regular_size

PACKAGE_ROOT = Path(__file__).resolve().parents[2]  # the folder that holds `harness`
SOURCES = ("analytic", "pyrender")
CHILD_TIMEOUT_S = 120.0  # plus CHILD_TIMEOUT_PER_CASE_S per case; 40 cases take about 1 s

CHILD_TIMEOUT_PER_CASE_S = 2.0
# A reference EXR of a 256x256 case is about 150 KB (zip-compressed float32, three channels);
# one of the largest viewport (1024x1024) at most 12 MiB uncompressed: a larger file is not one
# the harness wrote. A note (the cross-check's verdict) is a few hundred bytes.
MAX_EXR = 64 * 2**20
MAX_NOTE = 2**20

# References actually rendered (not loaded) by this process, per source; tests count these.
render_count: dict[str, int] = {s: 0 for s in SOURCES}
# References served from the package's bundle (neither rendered nor read from the cache), per source.
bundled_count: dict[str, int] = {s: 0 for s in SOURCES}
# Cache files found unusable and recomputed, with the reason (case id, reason).
rejected: list[tuple[str, str]] = []


class RefCacheError(RuntimeError):
    """A reference could not be computed: a harness error, never a student's failure."""


def total_rendered() -> int:
    return sum(render_count.values())


def resolve_cache_dir(cache_dir: str | os.PathLike | None = None) -> Path:
    if cache_dir is not None:
        return Path(cache_dir)
    return references_dir()


def cache_path(case, source: str, root: str | os.PathLike | None = None) -> Path:
    return resolve_cache_dir(root) / source / exr_name(case)


def _load_valid(path: Path, case, source: str) -> RefImage | None:
    """The cached reference if it is exactly this case's, else None (reason in `rejected`).
    OpenImageIO opens the file itself: it is handed only a regular file (not a link, a FIFO,
    which it would wait on forever, or a device) of at most :data:`MAX_EXR` bytes."""
    if not os.path.lexists(path):
        return None
    size = regular_size(path)
    if size is None or size > MAX_EXR:
        rejected.append((case.id, f"{path.name}: {'not a regular file' if size is None else 'too large'}"))
        return None
    try:
        ref, meta = read_reference_exr(path)
    except BadCacheFile as e:
        rejected.append((case.id, f"{path.name}: {e}"))
        return None
    want = {
        "harness:version": __version__,
        "harness:source": source,
        "harness:case_id": case.id,
        "harness:case_hash": case.content_hash(),
    }
    stale = [k for k, v in want.items() if meta.get(k) != v]
    if stale:
        rejected.append((case.id, f"{path.name}: stale {', '.join(stale)}"))
        return None
    if ref.shade.shape != (case.height, case.width):
        rejected.append((case.id, f"{path.name}: size {ref.shade.shape[::-1]}, case is {case.width}x{case.height}"))
        return None
    return ref


# ------------------------------------------------------------------ computing references
def _render_analytic(cases) -> list[RefImage]:
    from harness.reference.analytic import render_analytic

    return [render_analytic(c) for c in cases]


def _render_pyrender(cases, workdir: Path) -> list[tuple[Path, RefImage]]:
    """All cases in one child process; returns the child's (validated) files and images."""
    from harness.scene.suite import case_to_json

    workdir.mkdir(parents=True, exist_ok=True)
    spec = workdir / "cases.json"
    spec.write_text(json.dumps([case_to_json(c) for c in cases]))
    env = dict(os.environ, PYOPENGL_PLATFORM="egl")
    env["PYTHONPATH"] = os.pathsep.join(
        [str(PACKAGE_ROOT)] + [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    )
    cmd = [sys.executable, "-m", "harness.reference.pyrender_child", "--cases", str(spec), "--out", str(workdir)]
    timeout = CHILD_TIMEOUT_S + CHILD_TIMEOUT_PER_CASE_S * len(cases)
    try:
        proc = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        raise RefCacheError(f"pyrender reference renderer timed out after {timeout:.0f} s") from None
    if proc.returncode != 0:
        tail = (proc.stderr or proc.stdout or "").strip().splitlines()[-15:]
        raise RefCacheError(f"pyrender reference renderer failed (exit {proc.returncode}):\n" + "\n".join(tail))
    out = []
    for i, case in enumerate(cases):
        f = workdir / f"{i}.exr"
        ref = _load_valid(f, case, "pyrender")
        if ref is None:
            raise RefCacheError(
                f"pyrender child wrote no valid reference for {case.id}: "
                f"{rejected[-1][1] if rejected else 'missing file'}"
            )
        out.append((f, ref))
    return out


def _pack_path(cases, source: str, root: Path) -> Path | None:
    """The pack's name for exactly these cases and EXR files (None if an EXR is missing). An EXR
    is known by its size, modification time (ns) and inode, as Python knows a .pyc's source: a
    file rewritten in any way, or replaced, makes another name. (Hashing the 8 MB of EXRs, as
    before, cost 20-25 ms of every check's first read.)"""
    h = hashlib.sha256(json.dumps([__version__, source, [[c.id, c.content_hash()] for c in cases]]).encode())
    for case in cases:
        try:
            st = cache_path(case, source, root).stat()
        except OSError:
            return None
        h.update(f"{st.st_size} {st.st_mtime_ns} {st.st_ino};".encode())
    return root / source / f"pack-{h.hexdigest()[:20]}.bin"


def _read_pack(path: Path, cases) -> dict[str, RefImage] | None:
    """Layout: a (cases, 4) int32 table of boxes (y0, y1, x0, x1), then per case the box's
    shade and depth (float32) and coverage (bytes), then a CRC-32 of all of it. Outside its
    box a reference is background, so a pack is about a quarter of the raw arrays."""
    head = 16 * len(cases)
    data = read_cached(path, head + 9 * sum(c.width * c.height for c in cases) + 4)  # the most it can hold
    if data is None:
        return None
    if len(data) < head + 4:
        return None
    boxes = np.frombuffer(data, np.int32, 4 * len(cases)).reshape(-1, 4)
    if any(
        not (0 <= y0 <= y1 <= c.height and 0 <= x0 <= x1 <= c.width)
        for c, (y0, y1, x0, x1) in zip(cases, boxes.tolist())
    ):
        return None
    areas = (boxes[:, 1] - boxes[:, 0]) * (boxes[:, 3] - boxes[:, 2])
    if len(data) != head + 9 * int(areas.sum()) + 4 or zlib.crc32(memoryview(data)[:-4]) != int.from_bytes(
        data[-4:], "little"
    ):
        return None
    out, at = {}, head
    for c, (y0, y1, x0, x1), n in zip(cases, boxes.tolist(), areas.tolist()):
        arrays = []
        for dtype, size, fill in zip((np.float32, np.float32, np.bool_), (4, 4, 1), BACKGROUND):
            full = np.zeros((c.height, c.width), dtype)  # calloc: pages of zeros cost nothing
            if fill:
                full.fill(fill)
            full[y0:y1, x0:x1] = np.frombuffer(data, dtype, n, at).reshape(y1 - y0, x1 - x0)
            arrays.append(full)
            at += size * n
        out[c.id] = RefImage(*arrays)
    return out


def _write_pack(path: Path, cases, refs: dict[str, RefImage]) -> None:
    from harness.atomic import atomic_path

    boxes, body = [], []
    for c in cases:
        r = refs[c.id]
        y0, y1, x0, x1 = box = r.drawn_box()
        boxes.append(box)
        body += [
            np.ascontiguousarray(a[y0:y1, x0:x1], dt).tobytes()
            for a, dt in ((r.shade, np.float32), (r.depth, np.float32), (r.coverage, np.bool_))
        ]
    data = np.asarray(boxes, np.int32).tobytes() + b"".join(body)
    try:
        with atomic_path(path, own=True) as tmp:
            tmp.write_bytes(data + zlib.crc32(data).to_bytes(4, "little"))
        for old in path.parent.glob("pack-*.bin"):  # one suite's pack per source
            if old != path:
                old.unlink(missing_ok=True)
    except OSError:
        pass  # a cache that cannot be written only costs time


def _keep(write, *args) -> bool:
    """``write(*args)``, a cache write; False where the cache cannot take it (read-only, full, over
    quota, not a folder): what it would have kept is made again next time, and grading goes on
    the same."""
    try:
        write(*args)
        return True
    except OSError:
        return False


def _move(f: Path, target: Path) -> None:
    """The pyrender child's file into the cache: a rename where both are on one file system,
    else a copy that appears whole (harness.atomic)."""
    try:
        os.replace(f, target)
    except OSError as e:
        if e.errno != errno.EXDEV:
            raise
        from harness.atomic import atomic_write

        atomic_write(target, f.read_bytes(), own=True)


def _rendered_by_pyrender(cases, folder: Path) -> Iterator[tuple[Path, RefImage]]:
    """The pyrender child's references, rendered into a folder of the cache where it can hold
    them (a rename puts each in place), else in the system's temporary folder: a cache that is
    read-only or full costs the copy, never the references. The files live until the caller's
    loop over the list is done (the temporary folder goes with the last reference)."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
        tmp = tempfile.TemporaryDirectory(prefix=".render-", dir=folder)
    except OSError:
        tmp = None
    if tmp is not None:
        try:
            with tmp:
                yield from _render_pyrender(cases, Path(tmp.name))
            return
        except RefCacheError:
            if not _cache_trouble(folder):
                raise
        except OSError:
            pass  # the cache's folder went wrong while rendering into it: again, elsewhere
    with tempfile.TemporaryDirectory(prefix="harness-render-") as other:
        yield from _render_pyrender(cases, Path(other))


def _cache_trouble(folder: Path) -> bool:
    """Whether a failed render may be the cache folder's doing (full, read-only): a small file
    cannot be written there."""
    try:
        with tempfile.NamedTemporaryFile(dir=folder, prefix=".probe-") as f:
            f.write(b"\0" * 65536)
            f.flush()
            os.fsync(f.fileno())
        return False
    except OSError:
        return True


def get_references(cases, source: str = "analytic", cache_dir=None, pack: bool = False) -> dict[str, RefImage]:
    """References for all cases, from the cache where valid, else (``cache_dir`` None: the
    user's cache) from the package's bundle; missing ones computed in one batch (for pyrender:
    one child process) and stored. Keys are case ids. ``pack``: these cases are a whole suite,
    read (and kept) as one pack. A named ``cache_dir`` is a cache of its own: what it lacks is
    rendered into it (``harness reference --no-cache``, tests, ``make references``)."""
    if source not in SOURCES:
        raise ValueError(f"reference source must be one of {SOURCES}, got {source!r}")
    use_bundle = cache_dir is None and bundle.enabled()
    root = resolve_cache_dir(cache_dir)
    packed = _pack_path(cases, source, root) if pack else None
    if packed is not None and (found := _read_pack(packed, cases)) is not None:
        return found
    result: dict[str, RefImage] = {}
    missing, served = [], {}
    for case in cases:
        ref = _load_valid(cache_path(case, source, root), case, source)
        if ref is None:
            missing.append(case)
        else:
            result[case.id] = ref
    if missing and use_bundle:
        try:
            served = bundle.references(missing, source)
        except bundle.BadBundle as e:  # damaged: not trusted, the cases are rendered
            rejected.append(("bundle", str(e)))
            served = {}
        result.update(served)
        bundled_count[source] += len(served)
        missing = [c for c in missing if c.id not in served]
    kept = True  # every reference made here was written into the cache
    if missing and source == "analytic":
        for case, ref in zip(missing, _render_analytic(missing)):
            kept &= _keep(write_reference_exr, cache_path(case, source, root), ref, case, source, None, True)
            result[case.id] = ref
            render_count[source] += 1
    elif missing:
        for case, (f, ref) in zip(missing, _rendered_by_pyrender(missing, root / source)):
            kept &= _keep(_move, f, cache_path(case, source, root))
            result[case.id] = ref
            render_count[source] += 1
    if pack and missing:  # the EXRs just written change the pack's name
        packed = _pack_path(cases, source, root) if kept else None
    if served:  # a pack holds what the cache's EXRs hold, never the bundle's references
        packed = None
    if packed is not None:
        _write_pack(packed, cases, result)
    return {c.id: result[c.id] for c in cases}


def get_all_references(cases, sources, cache_dir=None, pack: bool = False) -> dict[str, dict[str, RefImage]]:
    """:func:`get_references` of every source at once: pyrender's child renders in its own
    process while this one ray-casts the analytic references (a cold cache on 2 cores: about
    half the time of one after the other)."""
    from concurrent.futures import ThreadPoolExecutor

    sources = list(sources)
    if len(sources) < 2:
        return {s: get_references(cases, s, cache_dir, pack) for s in sources}
    with ThreadPoolExecutor(len(sources) - 1) as pool:  # the others wait on their child processes
        others = {s: pool.submit(get_references, cases, s, cache_dir, pack) for s in sources[1:]}
        first = get_references(cases, sources[0], cache_dir, pack)
        return {sources[0]: first, **{s: f.result() for s, f in others.items()}}


def load_note(key: str, cache_dir=None):
    """A small JSON result kept beside the references (None if absent or unreadable); for the
    user's cache (``cache_dir`` None), the bundle's note of that key where the cache has none."""
    path = resolve_cache_dir(cache_dir) / "notes" / f"{key}.json"
    data = read_cached(path, MAX_NOTE)
    if data is not None:
        try:
            return json.loads(data)
        except (ValueError, RecursionError):
            pass
    return bundle.load_note(key) if cache_dir is None and bundle.enabled() else None


def save_note(key: str, value, cache_dir=None) -> None:
    from harness.atomic import atomic_write

    try:
        atomic_write(resolve_cache_dir(cache_dir) / "notes" / f"{key}.json", json.dumps(value).encode(), own=True)
    except OSError:
        pass  # a cache that cannot be written only costs time
