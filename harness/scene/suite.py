"""Scene suites: the data in ``reference_scenes/*.toml`` turned into render cases.

A suite file holds cases (solid, instances with model transforms, camera, viewport) and the
thresholds used to judge them. Animated cases expand into one render case per frame; the
camera stays fixed across frames, so only the model matrix changes.
"""

from __future__ import annotations

import hashlib
import json
import math
import tomllib
from dataclasses import dataclass, field
from importlib.resources import files
from pathlib import Path

import numpy as np

from harness.errors import UsageError
from harness.scene import transforms as tf
from harness.scene.solids import SOLID_NAMES

# The course edits the top-level reference_scenes/; harness/data/reference_scenes links to it in
# a checkout and is a copy of it in the wheel, so an installed harness finds the same files.
SCENES_DIR = Path(str(files("harness") / "data" / "reference_scenes")).resolve()
DEFAULT_SUITE = SCENES_DIR / "task3.toml"


class SceneError(UsageError):
    """A suite file that cannot be used; the message names the file and the case."""


@dataclass(frozen=True)
class Camera:
    eye: tuple[float, float, float]
    target: tuple[float, float, float]
    up: tuple[float, float, float]
    fov_y: float  # degrees
    near: float
    far: float

    def view(self) -> np.ndarray:
        return tf.look_at(self.eye, self.target, self.up)

    def projection(self, width: int, height: int) -> np.ndarray:
        return tf.perspective(self.fov_y, tf.aspect_ratio(width, height), self.near, self.far)


@dataclass(frozen=True)
class Instance:
    solid: str
    model: np.ndarray = field(compare=False)  # 4x4 row-major
    ops: tuple = ()  # the transform as written, for reports


@dataclass(frozen=True)
class RenderCase:
    """One image to render: what every renderer and reference consumes."""

    id: str
    purpose: str
    group: str  # the suite case this frame belongs to (== id unless animated)
    frame: int
    width: int
    height: int
    camera: Camera
    instances: tuple[Instance, ...]
    tags: tuple[str, ...] = ()

    @property
    def view(self) -> np.ndarray:
        return self.camera.view()

    @property
    def projection(self) -> np.ndarray:
        return self.camera.projection(self.width, self.height)

    @property
    def light_position(self) -> np.ndarray:
        """The assignment's point light sits at the camera (sec. 3.2)."""
        return np.asarray(self.camera.eye, dtype=np.float64)

    def content_hash(self) -> str:
        doc = {
            "size": [self.width, self.height],
            "camera": [
                self.camera.eye,
                self.camera.target,
                self.camera.up,
                self.camera.fov_y,
                self.camera.near,
                self.camera.far,
            ],
            "instances": [[i.solid, np.round(i.model, 12).tolist()] for i in self.instances],
        }
        return hashlib.sha256(json.dumps(doc, sort_keys=True).encode()).hexdigest()[:16]


@dataclass(frozen=True)
class Threshold:
    value: float
    reason: str


@dataclass
class Suite:
    name: str
    path: Path
    cases: list[RenderCase]
    thresholds: dict[str, Threshold]
    calibration: list[str]  # case ids used to resolve ambiguous bindings
    raw: dict  # the parsed TOML, for sibling data such as the rubric

    def case(self, case_id: str) -> RenderCase:
        for c in self.cases:
            if c.id == case_id:
                return c
        raise KeyError(f"no case {case_id!r} in {self.path.name}; see `harness scenes`")

    def threshold(self, key: str) -> float:
        return self.thresholds[key].value

    def content_hash(self) -> str:
        h = hashlib.sha256()
        for c in self.cases:
            h.update(c.id.encode() + c.content_hash().encode())
        h.update(json.dumps({k: t.value for k, t in sorted(self.thresholds.items())}).encode())
        return h.hexdigest()[:16]


_OPS = {
    "translate": lambda v: tf.translate(*v),
    "scale": lambda v: tf.scale(*v) if isinstance(v, (list, tuple)) else tf.scale(v),
    "rotate_x": lambda a: tf.rotate_x(math.radians(a)),
    "rotate_y": lambda a: tf.rotate_y(math.radians(a)),
    "rotate_z": lambda a: tf.rotate_z(math.radians(a)),
}


def _is_per_frame(name: str, value) -> bool:
    """An op value that lists one value per frame (scalars for rotations, vectors otherwise)."""
    if not isinstance(value, list):
        return False
    if name.startswith("rotate"):
        return True
    return bool(value) and isinstance(value[0], list)


def model_matrix(ops: list[dict], frame: int = 0, where: str = "") -> np.ndarray:
    """M = op_1 @ op_2 @ ... as written, e.g. [{translate=[1,2,3]}, {rotate_y=30}] is T R_y."""
    M = np.eye(4)
    for op in ops:
        if len(op) != 1:
            raise SceneError(f"{where}: each transform step has one key, got {op}")
        ((name, value),) = op.items()
        if name not in _OPS:
            raise SceneError(f"{where}: unknown transform {name!r}; use one of {sorted(_OPS)}")
        if _is_per_frame(name, value):
            value = value[frame]
        M = M @ _OPS[name](value)
    return M


def _frames_of(ops: list[dict]) -> int:
    counts = {len(v) for op in ops for k, v in op.items() if _is_per_frame(k, v)}
    if len(counts) > 1:
        raise SceneError(f"per-frame transform lists differ in length: {sorted(counts)}")
    return counts.pop() if counts else 1


def _camera(d: dict, where: str) -> Camera:
    try:
        cam = Camera(
            tuple(d["eye"]),
            tuple(d.get("target", (0, 0, 0))),
            tuple(d.get("up", (0, 1, 0))),
            float(d["fov"]),
            float(d["near"]),
            float(d["far"]),
        )
    except KeyError as e:
        raise SceneError(f"{where}: camera needs {e.args[0]!r}") from None
    try:
        cam.view(), cam.projection(1, 1)
    except tf.DegenerateCamera as e:
        raise SceneError(f"{where}: {e}") from None
    return cam


def _expand(d: dict, defaults: dict, where: str) -> list[RenderCase]:
    for key in ("id", "purpose"):
        if key not in d:
            raise SceneError(f"{where}: every case needs {key!r}")
    where = f"{where} (case {d['id']!r})"
    width, height = d.get("viewport", defaults.get("viewport", [256, 256]))
    camera = _camera({**defaults.get("camera", {}), **d.get("camera", {})}, where)
    insts = d.get("instance") or [{}]
    solid_default = d.get("solid")
    frames = max(_frames_of(i.get("transform", [])) for i in insts)
    out = []
    for f in range(frames):
        instances = []
        for inst in insts:
            name = inst.get("solid", solid_default)
            if name not in SOLID_NAMES:
                raise SceneError(f"{where}: solid {name!r} is not one of {', '.join(SOLID_NAMES)}")
            ops = inst.get("transform", [])
            instances.append(
                Instance(
                    name, model_matrix(ops, f if _frames_of(ops) > 1 else 0, where), tuple(json.dumps(o) for o in ops)
                )
            )
        cid = d["id"] if frames == 1 else f"{d['id']}@{f}"
        out.append(
            RenderCase(
                cid,
                d["purpose"],
                d["id"],
                f,
                int(width),
                int(height),
                camera,
                tuple(instances),
                tuple(d.get("tags", ())),
            )
        )
    return out


def load_suite(path: str | Path = DEFAULT_SUITE) -> Suite:
    path = Path(path)
    try:
        raw = tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise SceneError(f"{path}: scene file not found") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as e:
        raise SceneError(f"{path}: not valid TOML: {e}") from None
    defaults = raw.get("defaults", {})
    cases: list[RenderCase] = []
    for i, d in enumerate(raw.get("case", [])):
        cases.extend(_expand(d, defaults, f"{path}: case #{i + 1}"))
    if not cases:
        raise SceneError(f"{path}: no [[case]] entries")
    ids = [c.id for c in cases]
    dup = {x for x in ids if ids.count(x) > 1}
    if dup:
        raise SceneError(f"{path}: duplicate case ids {sorted(dup)}")
    thresholds = {}
    for k, v in raw.get("thresholds", {}).items():
        if not isinstance(v, dict) or "value" not in v or "reason" not in v:
            raise SceneError(f"{path}: threshold {k!r} needs a value and the measured reason for it")
        thresholds[k] = Threshold(float(v["value"]), str(v["reason"]))
    calibration = list(raw.get("suite", {}).get("calibration", ids[:3]))
    for c in calibration:
        if c not in ids:
            raise SceneError(f"{path}: calibration case {c!r} is not a case id")
    return Suite(raw.get("suite", {}).get("name", path.stem), path, cases, thresholds, calibration, raw)


# a case as plain data: the pyrender child process gets its cases this way
def case_to_json(case) -> dict:
    c = case.camera
    return {
        "id": case.id,
        "purpose": case.purpose,
        "group": case.group,
        "frame": case.frame,
        "width": case.width,
        "height": case.height,
        "camera": {
            "eye": list(c.eye),
            "target": list(c.target),
            "up": list(c.up),
            "fov_y": c.fov_y,
            "near": c.near,
            "far": c.far,
        },
        "instances": [{"solid": i.solid, "model": np.asarray(i.model).tolist()} for i in case.instances],
    }


def case_from_json(d: dict):
    c = d["camera"]
    cam = Camera(
        tuple(c["eye"]), tuple(c["target"]), tuple(c["up"]), float(c["fov_y"]), float(c["near"]), float(c["far"])
    )
    insts = tuple(Instance(i["solid"], np.array(i["model"], dtype=np.float64)) for i in d["instances"])
    return RenderCase(
        d["id"],
        d.get("purpose", ""),
        d.get("group", d["id"]),
        d.get("frame", 0),
        int(d["width"]),
        int(d["height"]),
        cam,
        insts,
    )
