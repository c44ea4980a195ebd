"""What the student's program did, as the recorder saw it (HOST_CONTRACT.md, "The Python API of
a recording"). The judge (harness.judge.host) reads only this API.

This is host-judge's copy of the contract's dataclasses, for building recordings in tests; the
integrator keeps host-native's file (the recorder's reader). ``Draw.contents`` (buffer name ->
bytes at the draw) is how this copy keeps what ``Draw.buffer`` returns.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

# GLenums the readers below need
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
    t = _DTYPES.get(gl_type)
    return np.dtype(t) if t is not None else None


@dataclass(frozen=True)
class UniformValue:
    name: str
    location: int
    gl_type: int
    size: int
    value: tuple[float, ...]  # glGetUniformfv: matrices column-major as GLSL sees them (m[col][row])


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
    contents: Mapping[int, bytes] = field(default_factory=dict, repr=False, compare=False)

    def buffer(self, name: int) -> bytes:
        """Contents of a buffer at this draw (b"" for one not recorded)."""
        return self.contents.get(name, b"")

    def indices(self) -> np.ndarray | None:
        """The element indices the draw reads (as many as the buffer holds of them), or None
        for a draw without an element buffer."""
        if not self.element_buffer or self.index_type is None:
            return None
        dt = gl_dtype(self.index_type)
        if dt is None:
            return None
        data = self.buffer(self.element_buffer)[self.index_offset :]
        n = min(self.count, len(data) // dt.itemsize)
        return np.frombuffer(data, dt, n).astype(np.int64)

    def vertex_ids(self) -> np.ndarray:
        ind = self.indices()
        return ind if ind is not None else np.arange(self.first, self.first + self.count, dtype=np.int64)

    def vertices(self, attribute: str) -> np.ndarray:
        """(n, components) float64 as the shader reads them, indices applied; vertices past
        the end of the buffer are left out."""
        a = next((x for x in self.attributes if x.name == attribute), None)
        if a is None or not a.buffer:
            return np.zeros((0, a.components if a else 4))
        dt = gl_dtype(a.gl_type)
        if dt is None:
            return np.zeros((0, a.components))
        data = self.buffer(a.buffer)
        size = a.components * dt.itemsize
        stride = a.stride or size
        ids = self.vertex_ids()
        starts = a.offset + ids * stride
        ids = ids[(starts >= 0) & (starts + size <= len(data))]
        raw = np.frombuffer(data, np.uint8)
        rows = [raw[s : s + size].view(dt) for s in (a.offset + ids * stride).tolist()]
        out = np.array(rows, dtype=np.float64).reshape(len(rows), a.components)
        if a.normalized and dt.kind in "iu":
            out = out / float(np.iinfo(dt).max)
        return out


@dataclass(frozen=True)
class Frame:
    index: int
    width: int
    height: int
    presented: bool
    clears: tuple[int, ...]
    color: np.ndarray  # (h, w, 4) uint8, top-down
    depth: np.ndarray | None  # (h, w) float32 top-down, None without depth bits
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
    outcome: str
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


def load(folder: Path) -> Recording:
    """Read a recorder's folder: host-native's (this worktree holds the dataclasses only)."""
    raise NotImplementedError("harness.host.recording.load is host-native's; merge that branch")
