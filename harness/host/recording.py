"""What the student's program did, as the recorder wrote it (the contract's Python API).

On disk (the sandbox's one writable folder): ``events.jsonl`` (one JSON object a line, field
``ev``: start, window, context, resize, frame_begin, shader, program, uniform_location, uniform,
buffer_data, clear, draw, swap, gl_error, note, end, harness_error), ``buffers/<sha1>.bin`` (a
buffer's whole contents at a draw), ``frames/<n>.rgba`` (RGBA8, rows bottom-up as glReadPixels
gives them) and ``frames/<n>.depth`` (float32) where the window has depth bits, and ``run.json``
(written by harness/host/run.py: outcome, exit status, signal, trace, time step).

A draw's ``uniforms`` are read with glGetUniformfv at the draw: matrices column-major as GLSL sees
them; an array's name loses the ``[0]`` GL gives it ("lights[0].pos" keeps its inner one).
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from harness.safefile import read_cached

GL_BYTE, GL_UNSIGNED_BYTE, GL_SHORT, GL_UNSIGNED_SHORT = 0x1400, 0x1401, 0x1402, 0x1403
GL_INT, GL_UNSIGNED_INT, GL_FLOAT, GL_DOUBLE, GL_HALF_FLOAT = 0x1404, 0x1405, 0x1406, 0x140A, 0x140B
_DTYPES = {
    GL_BYTE: np.int8,
    GL_UNSIGNED_BYTE: np.uint8,
    GL_SHORT: np.int16,
    GL_UNSIGNED_SHORT: np.uint16,
    GL_INT: np.int32,
    GL_UNSIGNED_INT: np.uint32,
    GL_FLOAT: np.float32,
    GL_DOUBLE: np.float64,
    GL_HALF_FLOAT: np.float16,
}


def gl_dtype(gl_type: int) -> np.dtype | None:
    """The numpy type of a GL component type, None for one this reader does not know."""
    found = _DTYPES.get(gl_type)
    return np.dtype(found) if found is not None else None


# A recording's files are the student program's output: each read with a cap (harness.safefile).
# 64 MiB is the recorder's own cap on a buffer (native/recorder_hooks.cpp); a frame is w*h*4.
_MAX_FILE = 64 * 2**20 + 1
_MAX_EVENTS = 256 * 2**20


@dataclass(frozen=True)
class UniformValue:
    name: str
    location: int
    gl_type: int
    size: int
    value: tuple[float, ...]


@dataclass(frozen=True)
class UniformUpload:
    frame: int
    program: int
    location: int
    function: str
    transpose: bool
    count: int
    value: tuple[float, ...]


@dataclass(frozen=True)
class VertexAttrib:
    name: str | None
    location: int
    enabled: bool
    components: int
    gl_type: int
    normalized: bool
    stride: int
    offset: int
    buffer: int
    divisor: int


@dataclass(frozen=True)
class Draw:
    frame: int
    index: int
    call: str
    mode: int
    first: int
    count: int
    instances: int
    index_type: int | None
    index_offset: int
    program: int
    vao: int
    uniforms: dict[str, UniformValue]
    attributes: tuple[VertexAttrib, ...]
    element_buffer: int
    depth_test: bool
    depth_func: int
    depth_mask: bool
    cull_face: bool
    viewport: tuple[int, int, int, int]
    # buffer name -> its bytes at this draw (not in the contract's fields: read with buffer())
    contents: Mapping[int, bytes] = field(default_factory=dict, repr=False, compare=False)

    def buffer(self, name: int) -> bytes:
        """The buffer's contents at this draw (b"" if it was not recorded)."""
        return self.contents.get(name, b"")

    def indices(self) -> np.ndarray | None:
        """The element indices the draw read (int64), None for a non-indexed draw. Where the
        element buffer is shorter than ``count`` asks, only the indices it holds: compare
        ``len(draw.indices())`` with ``draw.count``."""
        if self.index_type is None:
            return None
        dtype = np.dtype(_DTYPES.get(self.index_type, np.uint32))
        data = self.buffer(self.element_buffer)
        start = min(self.index_offset, len(data))
        n = max(0, min(self.count, (len(data) - start) // dtype.itemsize))
        return np.frombuffer(data, dtype=dtype, count=n, offset=start).astype(np.int64)

    def vertex_ids(self) -> np.ndarray:
        """The vertex numbers the draw reads, in order: its indices, or first .. first + count."""
        ind = self.indices()
        return ind if ind is not None else np.arange(self.first, self.first + max(self.count, 0), dtype=np.int64)

    def vertices(self, attribute: str) -> np.ndarray:
        """(n, components) float64 as the shader reads the attribute: the draw's vertices in order
        (indices applied; an instanced attribute per instance). Normalized integers scaled as GL
        does. Rows beyond the buffer's end are left out."""
        attr = next((a for a in self.attributes if a.name == attribute), None)
        if attr is None:
            raise KeyError(f"no active attribute {attribute!r} in the draw's program")
        dtype = np.dtype(_DTYPES.get(attr.gl_type, np.float32))
        data = self.buffer(attr.buffer)
        size = dtype.itemsize * attr.components
        stride = attr.stride or size
        if attr.divisor:
            rows = np.arange((max(self.instances, 1) + attr.divisor - 1) // attr.divisor)
        elif self.index_type is not None:
            rows = self.indices()
        else:
            rows = np.arange(self.first, self.first + max(self.count, 0))
        starts = attr.offset + rows * stride
        rows = rows[(starts >= 0) & (starts + size <= len(data))]
        if not len(data) or not len(rows):
            return np.zeros((0, attr.components))
        raw = np.frombuffer(data, dtype=np.uint8)
        idx = (attr.offset + rows * stride)[:, None] + np.arange(size)[None, :]
        out = raw[idx].copy().view(dtype).reshape(len(rows), attr.components).astype(np.float64)
        if attr.normalized and dtype.kind in "iu":
            info = np.iinfo(dtype)
            out = out / info.max if dtype.kind == "u" else np.maximum(out / info.max, -1.0)
        return out


@dataclass(frozen=True)
class Frame:
    index: int
    width: int
    height: int
    presented: bool
    clears: tuple[int, ...]
    color: np.ndarray
    depth: np.ndarray | None
    draws: tuple[Draw, ...]


@dataclass(frozen=True)
class CompiledShader:
    id: int
    stage: str
    source: str
    compiled: bool
    log: str


@dataclass(frozen=True)
class LinkedProgram:
    id: int
    shaders: tuple[int, ...]
    linked: bool
    log: str


@dataclass(frozen=True)
class Recording:
    outcome: str  # "exited", "crashed", "timeout", "killed", "no-sandbox"
    exit_status: int | None
    signal: str | None
    trace: str
    depth_bits: int
    context_version: tuple[int, int]
    frames: tuple[Frame, ...]
    resizes: tuple[tuple[int, int, int], ...]
    shaders: tuple[CompiledShader, ...]
    programs: tuple[LinkedProgram, ...]
    uniform_locations: tuple[tuple[int, str, int], ...]
    uploads: tuple[UniformUpload, ...]
    buffer_sizes: dict[int, int]
    gl_errors: tuple[tuple[int, str, int], ...]
    time_step: float
    notes: tuple[str, ...]

    @property
    def draws(self) -> tuple[Draw, ...]:
        return tuple(d for f in self.frames for d in f.draws)


def _events(folder: Path) -> list[dict]:
    path = folder / "events.jsonl"
    if not path.is_file():
        return []
    text = read_cached(path, _MAX_EVENTS)
    out = []
    for line in (text or b"").decode("utf-8", errors="replace").splitlines():
        try:
            ev = json.loads(line)
        except json.JSONDecodeError:
            continue  # the last line of a program killed while writing it
        if isinstance(ev, dict):
            out.append(ev)
    return out


def _draw(ev: dict, blobs: dict[str, bytes], folder: Path) -> Draw:
    buffers = {}
    for name, sha in (ev.get("buffers") or {}).items():
        if sha not in blobs:
            blobs[sha] = read_cached(folder / "buffers" / f"{sha}.bin", _MAX_FILE) or b""
        buffers[int(name)] = blobs[sha]
    uniforms = {
        u["name"]: UniformValue(u["name"], u["location"], u["type"], u["size"], tuple(float(x) for x in u["value"]))
        for u in ev.get("uniforms", [])
    }
    attributes = tuple(
        VertexAttrib(
            a["name"],
            a["location"],
            a["enabled"],
            a["components"],
            a["type"],
            a["normalized"],
            a["stride"],
            a["offset"],
            a["buffer"],
            a["divisor"],
        )
        for a in ev.get("attributes", [])
    )
    return Draw(
        ev["frame"], ev["index"], ev["call"], ev["mode"], ev["first"], ev["count"], ev["instances"], ev["index_type"],
        ev["index_offset"], ev["program"], ev["vao"], uniforms, attributes, ev["element_buffer"], ev["depth_test"],
        ev["depth_func"], ev["depth_mask"], ev["cull_face"], tuple(ev["viewport"]), buffers,
    )  # fmt: skip


def _image(path: Path, width: int, height: int, dtype, channels: int) -> np.ndarray | None:
    want = width * height * channels * np.dtype(dtype).itemsize
    data = read_cached(path, max(want, 1) + 1) if path.is_file() else None
    if data is None or len(data) != want:
        return None
    shape = (height, width, channels) if channels > 1 else (height, width)
    return np.frombuffer(data, dtype=dtype).reshape(shape)[::-1].copy()  # top-down


def load(folder: Path) -> Recording:
    """The recording in ``folder`` (what the recorder and run.py wrote)."""
    folder = Path(folder)
    run = {}
    if (folder / "run.json").is_file():
        run = json.loads((read_cached(folder / "run.json", 2**20) or b"{}").decode("utf-8", errors="replace"))
    events = _events(folder)
    blobs: dict[str, bytes] = {}
    depth_bits, version = 0, (0, 0)
    frame_draws: dict[int, list[Draw]] = {}
    clears: dict[int, list[int]] = {}
    swaps: dict[int, dict] = {}
    resizes, shaders, programs, locations, uploads, errors, notes = [], [], [], [], [], [], []
    sizes: dict[int, int] = {}
    began: list[int] = []
    time_step = float(run.get("time_step", 0.0))
    for ev in events:
        kind = ev.get("ev")
        try:
            if kind == "start":
                time_step = float(ev.get("dt", time_step))
            elif kind == "context" and ev.get("ok"):
                version = (ev["major"], ev["minor"])
                depth_bits = ev.get("depth_bits", 0)
            elif kind == "frame_begin":
                began.append(ev["frame"])
            elif kind == "resize":
                resizes.append((ev["frame"], ev["width"], ev["height"]))
            elif kind == "shader":
                shaders.append(CompiledShader(ev["id"], ev["stage"], ev["source"], ev["compiled"], ev["log"]))
            elif kind == "program":
                programs.append(LinkedProgram(ev["id"], tuple(ev["shaders"]), ev["linked"], ev["log"]))
            elif kind == "uniform_location":
                locations.append((ev["program"], ev["name"], ev["location"]))
            elif kind == "uniform":
                uploads.append(
                    UniformUpload(
                        ev["frame"],
                        ev["program"],
                        ev["location"],
                        ev["function"],
                        ev["transpose"],
                        ev["count"],
                        tuple(float(x) for x in ev["value"]),
                    )
                )
            elif kind == "buffer_data":
                sizes[ev["buffer"]] = ev["size"]
            elif kind == "clear":
                clears.setdefault(ev["frame"], []).append(ev["mask"])
            elif kind == "draw":
                frame_draws.setdefault(ev["frame"], []).append(_draw(ev, blobs, folder))
            elif kind == "swap":
                swaps[ev["frame"]] = ev
            elif kind == "gl_error":
                errors.append((ev["frame"], ev["call"], ev["error"]))
            elif kind == "note":
                notes.append(ev["text"])
            elif kind == "harness_error":
                notes.append("harness: " + ev.get("message", ""))
        except (KeyError, TypeError, ValueError):
            notes.append(f"harness: a damaged {kind} event was left out")
    frames = []
    for n in sorted(set(began) | set(swaps)):
        sw = swaps.get(n)
        if sw is None:
            continue  # the program died in this frame before it was read back
        w, h = sw["width"], sw["height"]
        color = _image(folder / "frames" / f"{n}.rgba", w, h, np.uint8, 4)
        if color is None:
            color = np.zeros((h, w, 4), np.uint8)
            notes.append(f"harness: frame {n}'s colour was not written")
        depth = _image(folder / "frames" / f"{n}.depth", w, h, np.float32, 1) if sw.get("depth_bits", 0) > 0 else None
        frames.append(
            Frame(n, w, h, bool(sw["presented"]), tuple(clears.get(n, ())), color, depth, tuple(frame_draws.get(n, ())))
        )
    return Recording(
        outcome=run.get("outcome", "exited"),
        exit_status=run.get("exit_status"),
        signal=run.get("signal"),
        trace=run.get("trace", ""),
        depth_bits=depth_bits,
        context_version=tuple(version),
        frames=tuple(frames),
        resizes=tuple(resizes),
        shaders=tuple(shaders),
        programs=tuple(programs),
        uniform_locations=tuple(locations),
        uploads=tuple(uploads),
        buffer_sizes=sizes,
        gl_errors=tuple(errors),
        time_step=time_step,
        notes=tuple(notes) + tuple(run.get("notes", ())),
    )
