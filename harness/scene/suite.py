"""Scene suites: the data in ``reference_scenes/*.toml`` turned into render cases.

A suite file holds cases (solid, instances with model transforms, camera, viewport) and the
thresholds used to judge them. Animated cases expand into one render case per frame; the
camera stays fixed across frames, so only the model matrix changes.

The file is checked whole when it is loaded, before anything is rendered: every problem is a
:class:`SceneError` (exit 2) naming the file, the ``[[case]]`` (index and id) and the key, and
saying what to write instead; a case whose correct image covers no pixel is refused too
(:func:`draws_something`), since it would judge nothing.
"""

from __future__ import annotations

import hashlib
import json
import math
import pickle
import re
from dataclasses import dataclass, field
from functools import cached_property
from importlib.resources import files
from pathlib import Path
from typing import Any

import numpy as np

from harness.atomic import atomic_write
from harness.cachedir import code_hash, references_dir
from harness.errors import UsageError
from harness.safefile import describe_read_error, read_cached, read_regular, toml_document
from harness.scene import transforms as tf
from harness.scene.solids import SOLID_NAMES

# The course edits the top-level reference_scenes/; harness/data/reference_scenes links to it in
# a checkout and is a copy of it in the wheel, so an installed harness finds the same files.
SCENES_DIR = Path(str(files("harness") / "data" / "reference_scenes")).resolve()
DEFAULT_SUITE = SCENES_DIR / "task3.toml"


class SceneError(UsageError):
    """A suite file that cannot be used; the message names the file and the case."""


def _frozen(a: np.ndarray) -> np.ndarray:
    a.flags.writeable = False
    return a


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

    @cached_property
    def view(self) -> np.ndarray:
        """V of eqs. (5)-(6), made once per case (a case is frozen) and read-only: a check
        reads it some 75 times."""
        return _frozen(self.camera.view())

    @cached_property
    def projection(self) -> np.ndarray:
        return _frozen(self.camera.projection(self.width, self.height))

    @property
    def light_position(self) -> np.ndarray:
        """The assignment's point light sits at the camera (sec. 3.2)."""
        return np.asarray(self.camera.eye, dtype=np.float64)

    def content_hash(self) -> str:
        return self._content_hash

    @cached_property
    def _content_hash(self) -> str:  # a case is frozen (a changed copy is a new case): hashed once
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


# ---------------------------------------------------------------------- what a suite file holds
# The largest side of a viewport, in pixels. The analytic reference holds float64 arrays of
# (height, width, faces) per instance: measured 0.12 GiB and 0.6 s for mixed-instances at
# 256x256, 1.3 GiB and 7.4 s at 1024x1024, growing with the pixel count; 2048 (about 5 GiB)
# would pass the 4 GiB address-space limit of a grading child (harness.batch.task's
# DEFAULT_MEMORY_LIMIT) and 4096 would need about 20 GiB and two minutes per case. The
# assignment's cases are at most 320 pixels a side, so 1024 leaves room for three times that.
MAX_VIEWPORT = 1024
TOP_KEYS = ("suite", "defaults", "case", "thresholds")
SUITE_KEYS = ("name", "calibration", "rubric")
DEFAULTS_KEYS = ("viewport", "camera")
CASE_KEYS = ("id", "purpose", "solid", "viewport", "camera", "instance", "tags")
INSTANCE_KEYS = ("solid", "transform")
CAMERA_KEYS = ("eye", "target", "up", "fov", "near", "far")
THRESHOLD_ENTRY_KEYS = ("value", "reason")
# every threshold the checker, the cross-check of the references and the diagnosis read
REQUIRED_THRESHOLDS = {
    "coverage_mismatch": "silhouette pixels beyond a one-pixel shift, per reference pixel",
    "depth_p99": "99th percentile of the window-depth difference",
    "shading_tolerance": "per-pixel shading error counted as wrong",
    "shading_bad_fraction": "fraction of pixels shaded wrongly",
    "radiometry": "relative error of the brightness c_d E_L / pi",
    "xref_coverage": "coverage disagreement of the two references",
    "xref_depth": "depth disagreement of the two references",
    "xref_shading": "shading disagreement of the two references",
    "explain_geometry": "how well a geometry hypothesis must explain the images",
    "explain_shading": "how well a lighting hypothesis must explain the images",
    "brightness_min": "the fitted c_d E_L / pi below which a screen shows the object black",
    "brightness_max": "the fitted c_d E_L / pi above which a screen shows the object white",
}
_CASE_ID = re.compile(r"[A-Za-z0-9][A-Za-z0-9._+-]*")
_CAMERA_EXAMPLE = "camera = { eye = [0.0, 0.0, 4.0], target = [0.0, 0.0, 0.0], fov = 45.0, near = 1.0, far = 10.0 }"


def _toml_type(value: Any) -> str:
    names = {bool: "a boolean", int: "an integer", float: "a float", str: "a string", list: "an array", dict: "a table"}
    shown = repr(value)
    return f"{names.get(type(value), type(value).__name__)} {shown if len(shown) <= 40 else shown[:37] + '...'}"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def _is_triple(v: Any) -> bool:
    return isinstance(v, list) and len(v) == 3 and all(_is_number(x) for x in v)


def _known_keys(table: dict, allowed: tuple[str, ...], where: str) -> None:
    extra = [k for k in table if k not in allowed]
    if extra:
        raise SceneError(
            f"{where}: unknown key {extra[0]!r}; fix its spelling or remove it (the keys here are {', '.join(allowed)})"
        )


def _table(value: Any, where: str, example: str) -> dict:
    if not isinstance(value, dict):
        raise SceneError(f"{where} must be a table, not {_toml_type(value)}; write it as e.g. {example}")
    return value


# ---------------------------------------------------------------------- transforms
_OPS = {
    "translate": lambda v: tf.translate(*v),
    "scale": lambda v: tf.scale(*v) if isinstance(v, (list, tuple)) else tf.scale(v),
    "rotate_x": lambda a: tf.rotate_x(math.radians(a)),
    "rotate_y": lambda a: tf.rotate_y(math.radians(a)),
    "rotate_z": lambda a: tf.rotate_z(math.radians(a)),
}
_OP_FORMS = {
    "translate": ("three numbers [x, y, z]", "translate = [1.0, 0.0, 0.0]"),
    "scale": ("a non-zero number or three non-zero numbers [sx, sy, sz]", "scale = 0.5 or scale = [1.5, 0.5, 1.0]"),
    "rotate_x": ("an angle in degrees", "rotate_x = 30"),
    "rotate_y": ("an angle in degrees", "rotate_y = 30"),
    "rotate_z": ("an angle in degrees", "rotate_z = 30"),
}


def _is_per_frame(name: str, value) -> bool:
    """An op value that lists one value per frame (scalars for rotations, vectors otherwise)."""
    if not isinstance(value, list):
        return False
    if name.startswith("rotate"):
        return True
    return bool(value) and isinstance(value[0], list)


def _op_ok(name: str, v: Any) -> bool:
    if name == "translate":
        return _is_triple(v)
    if name == "scale":
        return _is_number(v) or _is_triple(v)
    return _is_number(v)


def _steps(ops: Any, where: str) -> list[tuple[str, list, bool]]:
    """A ``transform`` array checked: (op, its values, whether one value per frame) per step."""
    if not isinstance(ops, list):
        raise SceneError(
            f"{where}: key 'transform' must be an array of steps, not {_toml_type(ops)}; "
            "write it as e.g. transform = [{ translate = [1.0, 0.0, 0.0] }, { rotate_y = 30 }]"
        )
    out = []
    for k, op in enumerate(ops):
        at = f"{where}: transform step #{k + 1}"
        if not isinstance(op, dict) or len(op) != 1:
            raise SceneError(
                f"{at}: each step is a table with one key, e.g. {{ rotate_y = 30 }}, not {_toml_type(op)}; "
                "write several steps as several tables in order"
            )
        ((name, value),) = op.items()
        if name not in _OPS:
            raise SceneError(f"{at}: unknown transform {name!r}; use one of {', '.join(_OPS)}")
        what, example = _OP_FORMS[name]
        per_frame = _is_per_frame(name, value)
        values = value if per_frame else [value]
        if not values:
            raise SceneError(f"{at}: key {name!r} is an empty list; give {what}, or one per frame, e.g. {example}")
        for f, v in enumerate(values):
            frame = f" (frame {f})" if per_frame else ""
            if not _op_ok(name, v):
                raise SceneError(
                    f"{at}: key {name!r}{frame} must be {what} (or a list of them, one per frame), "
                    f"not {_toml_type(v)}; write it as e.g. {example}"
                )
            if name == "scale" and any(x == 0 for x in (v if isinstance(v, list) else [v])):
                raise SceneError(
                    f"{at}: key 'scale'{frame} is {v}: a zero factor flattens the solid and makes M "
                    "singular (normals use its inverse transpose, sec. 3.1.3); use non-zero factors, "
                    f"e.g. {example}"
                )
        out.append((name, values, per_frame))
    return out


def _frames_of_steps(steps: list[tuple[str, list, bool]]) -> set[int]:
    return {len(values) for _, values, per_frame in steps if per_frame}


def _matrix_of(steps: list[tuple[str, list, bool]], frame: int) -> np.ndarray:
    M = np.eye(4)
    for name, values, per_frame in steps:
        M = M @ _OPS[name](values[frame] if per_frame and len(values) > 1 else values[0])
    return M


def model_matrix(ops: list[dict], frame: int = 0, where: str = "") -> np.ndarray:
    """M = op_1 @ op_2 @ ... as written, e.g. [{translate=[1,2,3]}, {rotate_y=30}] is T R_y."""
    return _matrix_of(_steps(ops, where), frame)


# ---------------------------------------------------------------------- cases
def _camera(layers: list[tuple[dict, str]], where: str) -> Camera:
    """The camera of a case: its own keys over [defaults] camera; each layer names its table."""
    merged: dict[str, tuple[Any, str]] = {}
    for d, at in layers:
        _known_keys(d, CAMERA_KEYS, at)
        merged.update({k: (v, at) for k, v in d.items()})

    def vec(key: str, default: tuple[float, float, float]) -> tuple[float, ...]:
        if key not in merged:
            return default
        v, at = merged[key]
        if not _is_triple(v):
            raise SceneError(
                f"{at}: camera key {key!r} must be three numbers [x, y, z], not {_toml_type(v)}; "
                f"write it as e.g. {key} = {list(default) if key != 'eye' else [0.0, 0.0, 4.0]}"
            )
        return tuple(float(x) for x in v)

    def num(key: str, example: str) -> float:
        if key not in merged:
            raise SceneError(
                f"{where}: the camera has no {key!r}; add it to the case's camera or to [defaults] "
                f"camera, e.g. {_CAMERA_EXAMPLE}"
            )
        v, at = merged[key]
        if not _is_number(v):
            raise SceneError(
                f"{at}: camera key {key!r} must be a number, not {_toml_type(v)}; write it as e.g. {example}"
            )
        return float(v)

    if "eye" not in merged:
        raise SceneError(
            f"{where}: the camera has no 'eye'; add it to the case's camera or to [defaults] camera, "
            f"e.g. {_CAMERA_EXAMPLE}"
        )
    cam = Camera(
        vec("eye", (0.0, 0.0, 4.0)),
        vec("target", (0.0, 0.0, 0.0)),
        vec("up", (0.0, 1.0, 0.0)),
        num("fov", "fov = 45.0"),
        num("near", "near = 1.0"),
        num("far", "far = 10.0"),
    )
    try:
        cam.view()
        cam.projection(1, 1)
    except tf.DegenerateCamera as e:
        raise SceneError(
            f"{where}: the camera cannot be used: {e}; change its eye, target, up, fov, near or far"
        ) from None
    return cam


def _viewport(value: Any, where: str) -> tuple[int, int]:
    ok = (
        isinstance(value, list)
        and len(value) == 2
        and all(isinstance(x, int) and not isinstance(x, bool) and 1 <= x <= MAX_VIEWPORT for x in value)
    )
    if not ok:
        raise SceneError(
            f"{where}: key 'viewport' must be [width, height], two whole numbers of pixels from 1 to "
            f"{MAX_VIEWPORT}, not {_toml_type(value)}; write it as e.g. viewport = [320, 240]"
        )
    return value[0], value[1]


def _text(d: dict, key: str, where: str, example: str) -> str:
    if key not in d:
        raise SceneError(f"{where}: missing key {key!r}; every case needs one, e.g. {example}")
    v = d[key]
    if not isinstance(v, str) or not v.strip():
        raise SceneError(
            f"{where}: key {key!r} must be a non-empty string, not {_toml_type(v)}; write it as e.g. {example}"
        )
    return v


def _expand(d: Any, defaults: dict, where: str) -> list[RenderCase]:
    d = _table(d, where, '[[case]] then id = "cube-basic", purpose = "...", solid = "cube"')
    if isinstance(d.get("id"), str) and d["id"]:
        where += f" (id {d['id']!r})"
    _known_keys(d, CASE_KEYS, where)
    cid = _text(d, "id", where, 'id = "cube-basic"')
    if not _CASE_ID.fullmatch(cid):
        raise SceneError(
            f"{where}: key 'id' is {cid!r}; a case id names files and report rows: use letters, "
            "digits and . _ + - only (no spaces, no '@': it marks an animation's frames), e.g. id = \"cube-basic\""
        )
    purpose = _text(d, "purpose", where, 'purpose = "what this case checks"')
    width, height = _viewport(d["viewport"], where) if "viewport" in d else defaults["viewport"]
    layers = [(c, at) for c, at in defaults["camera"]]
    if "camera" in d:
        layers.append((_table(d["camera"], f"{where}: key 'camera'", _CAMERA_EXAMPLE), f"{where}: key 'camera'"))
    camera = _camera(layers, where)
    tags = d.get("tags", [])
    if not isinstance(tags, list) or not all(isinstance(x, str) for x in tags):
        raise SceneError(f"{where}: key 'tags' must be an array of strings, not {_toml_type(tags)}")
    insts = d.get("instance", [{}])
    if not isinstance(insts, list) or not insts:
        raise SceneError(
            f"{where}: key 'instance' must be a non-empty array of tables, not {_toml_type(insts)}; "
            "write it as e.g. instance = [{ transform = [{ rotate_y = 30 }] }]"
        )
    solid_default = d.get("solid")
    parsed = []
    for k, inst in enumerate(insts):
        at = f"{where}: instance #{k + 1}"
        inst = _table(inst, at, "{ transform = [{ rotate_y = 30 }] }")
        _known_keys(inst, INSTANCE_KEYS, at)
        name = inst.get("solid", solid_default)
        if name is None:
            raise SceneError(f'{at}: no solid; add solid = "cube" to the case or to the instance')
        if name not in SOLID_NAMES:
            key_at = at if "solid" in inst else where
            raise SceneError(f"{key_at}: key 'solid' is {name!r}, not one of {', '.join(SOLID_NAMES)}; use one of them")
        steps = _steps(inst.get("transform", []), at)
        parsed.append((name, steps, tuple(json.dumps(o) for o in inst.get("transform", []))))
    counts = {n for _, steps, _ in parsed for n in _frames_of_steps(steps)} - {1}
    if len(counts) > 1:
        raise SceneError(
            f"{where}: the per-frame transform lists differ in length ({', '.join(map(str, sorted(counts)))} "
            "frames); give every animated step one value per frame, the same number of frames throughout"
        )
    frames = counts.pop() if counts else 1
    out = []
    for f in range(frames):
        instances = tuple(Instance(name, _matrix_of(steps, f), ops) for name, steps, ops in parsed)
        out.append(
            RenderCase(
                cid if frames == 1 else f"{cid}@{f}",
                purpose,
                cid,
                f,
                width,
                height,
                camera,
                instances,
                tuple(tags),
            )
        )
    return out


# ---------------------------------------------------------------------- does a case draw anything?
# a clip-space point x is inside the view volume where plane . x >= 0 for all six planes
_CLIP_PLANES = np.array(
    [[1, 0, 0, 1], [-1, 0, 0, 1], [0, 1, 0, 1], [0, -1, 0, 1], [0, 0, 1, 1], [0, 0, -1, 1]], dtype=np.float64
)


def _clip(poly: np.ndarray) -> np.ndarray:
    """A convex polygon of homogeneous clip-space points cut to the view volume (Sutherland-Hodgman)."""
    for plane in _CLIP_PLANES:
        d = poly @ plane
        if (d >= 0).all():
            continue
        out = []
        for k in range(len(poly)):
            a, b, da, db = poly[k], poly[(k + 1) % len(poly)], d[k], d[(k + 1) % len(poly)]
            if da >= 0:
                out.append(a)
            if (da >= 0) != (db >= 0):
                out.append(a + da / (da - db) * (b - a))
        if len(out) < 3:
            return np.empty((0, 4))
        poly = np.array(out)
    return poly


def _covers_a_pixel_centre(xy: np.ndarray, width: int, height: int) -> bool:
    """Whether a convex polygon in window coordinates (inside [0, W] x [0, H]) holds a pixel
    centre (i + 0.5, j + 0.5): row by row, the polygon's span at the centre's height."""
    lo_y, hi_y = xy[:, 1].min(), xy[:, 1].max()
    ys = np.arange(max(0, math.ceil(lo_y - 0.5)), min(height - 1, math.floor(hi_y - 0.5)) + 1) + 0.5
    if ys.size == 0:
        return False
    a, b = xy, np.roll(xy, -1, axis=0)
    dy = b[:, 1] - a[:, 1]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (ys[None, :] - a[:, 1:2]) / dy[:, None]
    crosses = (dy != 0)[:, None] & (t >= 0) & (t <= 1)
    x = a[:, 0:1] + t * (b[:, 0] - a[:, 0])[:, None]
    left = np.where(crosses, x, np.inf).min(axis=0)
    right = np.where(crosses, x, -np.inf).max(axis=0)
    first = np.maximum(np.ceil(left - 0.5), 0)
    last = np.minimum(np.floor(right - 0.5), width - 1)
    return bool(np.any(first <= last))


def draws_something(case: RenderCase) -> bool:
    """Whether the correct image of a case covers at least one pixel centre.

    Pure geometry, in the analytic reference's terms: the faces of each solid that face the
    camera (its outward normals through the inverse transpose of M), projected with P V M,
    clipped to the view volume (near to far, inside the viewport), tested for a pixel centre."""
    from harness.scene.solids import solid

    PV = case.projection @ case.view
    eye = np.asarray(case.camera.eye, dtype=np.float64)
    for inst in case.instances:
        s = solid(inst.solid)
        pos = s.positions.astype(np.float64).reshape(-1, 3, 3)
        homo = np.concatenate([pos, np.ones(pos.shape[:2] + (1,))], axis=-1)
        world = homo @ inst.model.T
        normals = s.normals.astype(np.float64).reshape(-1, 3, 3)[:, 0] @ tf.normal_matrix(inst.model).T
        facing = np.einsum("ij,ij->i", normals, eye - world[:, 0, :3]) > 0
        clip = world @ PV.T
        for tri in clip[facing]:
            poly = _clip(tri)
            if len(poly) < 3:
                continue
            w = poly[:, 3:4]
            if not (w > 0).all():
                continue
            ndc = poly[:, :2] / w
            xy = np.column_stack([(ndc[:, 0] + 1) / 2 * case.width, (ndc[:, 1] + 1) / 2 * case.height])
            if _covers_a_pixel_centre(xy, case.width, case.height):
                return True
    return False


# ---------------------------------------------------------------------- the file
# The default suite is 14 KB for 40 renders; 1 MiB holds some 2,800 cases, and bounds what a
# hostile file costs to read and parse (harness.safefile's MAX_DOTS: under a second).
MAX_SUITE_FILE = 2**20
# A checked suite kept in the cache is about three times its file (43 KB for the default suite's
# 14 KB), so a few MiB for the largest suite file; a kept file over 64 MiB is not the harness's
# own and is not read.
MAX_KEPT_SUITE = 64 * 2**20


def _file_bytes(path: Path) -> bytes:
    """The suite file's bytes, only from a regular file of at most MAX_SUITE_FILE bytes (a FIFO
    would wait for a writer forever, /dev/zero never end); SceneError saying what to give."""
    what = "scene suite"
    try:
        return read_regular(path, MAX_SUITE_FILE, follow=True)
    except FileNotFoundError:
        raise SceneError(
            f"{path}: scene file not found; give the suite's .toml file (default {DEFAULT_SUITE})"
        ) from None
    except IsADirectoryError:
        inside = sorted(
            p.name for p in path.glob("*.toml") if p.name not in ("rubric.toml", "diagnoses.toml", "host.toml")
        )
        hint = f" such as {path / inside[0]}" if inside else ""
        raise SceneError(f"{path}: is a folder, not a {what} file; give the suite's .toml file{hint}") from None
    except OSError as e:
        raise SceneError(f"{path}: {describe_read_error(e, what + ' file')}") from None


def _read(path: Path, data: bytes) -> dict:
    return toml_document(data, path, "scene suite", SceneError)


def _thresholds(raw: dict, path: Path) -> dict[str, Threshold]:
    if "thresholds" not in raw:
        raise SceneError(
            f"{path}: no [thresholds] table; add one with {', '.join(REQUIRED_THRESHOLDS)}, each as "
            'key = { value = ..., reason = "what was measured" } (the harness\'s reference_scenes/task3.toml '
            "lists them with their measured values)"
        )
    table = _table(
        raw["thresholds"], f"{path}: [thresholds]", "[thresholds] then key = { value = 0.01, reason = '...' }"
    )
    out = {}
    for k, v in table.items():
        where = f"{path}: [thresholds] key {k!r}"
        example = f'{k} = {{ value = 0.01, reason = "what was measured" }}'
        if not isinstance(v, dict):
            raise SceneError(
                f"{where} must be a table with a value and the measured reason, not {_toml_type(v)}; "
                f"write it as e.g. {example}"
            )
        _known_keys(v, THRESHOLD_ENTRY_KEYS, where)
        for key in THRESHOLD_ENTRY_KEYS:
            if key not in v:
                raise SceneError(
                    f"{where}: missing {key!r}; every threshold needs a value and the measured reason "
                    f"for it, e.g. {example}"
                )
        value, reason = v["value"], v["reason"]
        if not _is_number(value) or value < 0:
            raise SceneError(
                f"{where}: 'value' must be a number >= 0, not {_toml_type(value)}; write it as e.g. {example}"
            )
        if not isinstance(reason, str) or not reason.strip():
            raise SceneError(
                f"{where}: 'reason' must say what was measured, not {_toml_type(reason)}; write it as e.g. {example}"
            )
        out[k] = Threshold(float(value), reason)
    missing = [k for k in REQUIRED_THRESHOLDS if k not in out]
    if missing:
        k = missing[0]
        raise SceneError(
            f"{path}: [thresholds] has no {', '.join(repr(m) for m in missing)}; add "
            f'{k} = {{ value = ..., reason = "what was measured" }} ({REQUIRED_THRESHOLDS[k]}; the '
            "harness's reference_scenes/task3.toml has the measured value)"
        )
    return out


def load_suite(path: str | Path = DEFAULT_SUITE) -> Suite:
    """The suite file, checked before anything is rendered: every problem is a SceneError
    (exit 2) naming the file, the [[case]] and the key, and saying what to write instead.

    A suite that loaded once is kept, checked, in the reference cache (``suites/``), keyed by the
    file's bytes and the code that reads it: reading and checking it costs 50-90 ms, and
    `harness check` reads it in both its processes (its child then waits for it)."""
    path = Path(path)
    data = _file_bytes(path)
    kept = _kept_path(data)
    try:
        suite = pickle.loads(read_cached(kept, MAX_KEPT_SUITE) or b"")
        if isinstance(suite, Suite):
            suite.path = path
            for case in suite.cases:  # pickle does not keep the matrices read-only
                for m in ("view", "projection"):
                    if m in case.__dict__:
                        _frozen(case.__dict__[m])
            return suite
    except Exception:  # absent, unreadable, not a regular file or from other code: read the file
        pass
    suite = _load(path, data)
    try:
        atomic_write(kept, pickle.dumps(suite, protocol=pickle.HIGHEST_PROTOCOL), own=True)
    except OSError:
        pass  # a cache that cannot be written only costs time
    return suite


def _kept_path(data: bytes) -> Path:
    h = hashlib.sha256(data)
    h.update(code_hash(("scene/suite.py", "scene/transforms.py", "scene/solids.py")).encode())  # what reads them
    return references_dir() / "suites" / f"{h.hexdigest()[:24]}.pickle"


def _load(path: Path, data: bytes) -> Suite:
    raw = _read(path, data)
    _known_keys(raw, TOP_KEYS, f"{path}: top level")
    head = _table(raw.get("suite", {}), f"{path}: [suite]", '[suite] then name = "task3"')
    _known_keys(head, SUITE_KEYS, f"{path}: [suite]")
    name = head.get("name", path.stem)
    if not isinstance(name, str) or not name.strip():
        raise SceneError(
            f"{path}: [suite] key 'name' must be a non-empty string, not {_toml_type(name)}; e.g. name = \"task3\""
        )
    dflt = _table(raw.get("defaults", {}), f"{path}: [defaults]", "[defaults] then viewport = [256, 256]")
    _known_keys(dflt, DEFAULTS_KEYS, f"{path}: [defaults]")
    defaults = {
        "viewport": _viewport(dflt["viewport"], f"{path}: [defaults]") if "viewport" in dflt else (256, 256),
        "camera": [],
    }
    if "camera" in dflt:
        at = f"{path}: [defaults] key 'camera'"
        defaults["camera"].append((_table(dflt["camera"], at, _CAMERA_EXAMPLE), at))
    raw_cases = raw.get("case", [])
    if isinstance(raw_cases, dict):
        raise SceneError(f"{path}: [case] is one table; write each case as [[case]] (an array of tables)")
    if not isinstance(raw_cases, list) or not raw_cases:
        raise SceneError(f"{path}: no [[case]] entries; add one [[case]] table per render, with id, purpose and solid")
    cases: list[RenderCase] = []
    where_of: dict[str, str] = {}
    first_of: dict[str, int] = {}
    for i, d in enumerate(raw_cases):
        where = f"{path}: [[case]] #{i + 1}"
        expanded = _expand(d, defaults, where)
        group = expanded[0].group
        if group in first_of:
            raise SceneError(
                f"{where}: key 'id' is {group!r}, already the id of [[case]] #{first_of[group] + 1}; "
                "give every case its own id"
            )
        first_of[group] = i
        for c in expanded:
            where_of[c.id] = f"{where} (id {group!r})" + (f", frame {c.frame}" if c.id != group else "")
        cases.extend(expanded)
    ids = [c.id for c in cases]
    dup = sorted({x for x in ids if ids.count(x) > 1})
    if dup:
        raise SceneError(f"{path}: duplicate case ids {dup} (an animation's frames are ID@0, ID@1, ...); rename one")
    thresholds = _thresholds(raw, path)
    calibration = head.get("calibration", ids[:3])
    if not isinstance(calibration, list) or not calibration or not all(isinstance(c, str) for c in calibration):
        raise SceneError(
            f"{path}: [suite] key 'calibration' must be a non-empty array of case ids, not "
            f'{_toml_type(calibration)}; write it as e.g. calibration = ["{ids[0]}"]'
        )
    for c in calibration:
        if c not in ids:
            raise SceneError(
                f"{path}: [suite] key 'calibration' names {c!r}, which is not a case id; use an id "
                f"`harness scenes --suite {path}` lists (an animation's frames as ID@0, ID@1, ...)"
            )
    empty = [c for c in cases if not draws_something(c)]
    if empty:
        c = empty[0]
        more = f" (and {len(empty) - 1} more: {', '.join(e.id for e in empty[1:6])})" if len(empty) > 1 else ""
        cam = c.camera
        raise SceneError(
            f"{where_of[c.id]}{more}: the correct image draws nothing: no pixel centre of the "
            f"{c.width}x{c.height} viewport is covered by the {'+'.join(i.solid for i in c.instances)} "
            f"seen from eye {list(cam.eye)} with fov {cam.fov_y:g}, near {cam.near:g}, far {cam.far:g}. "
            "The object is off-screen, behind the camera, outside near..far, or too small to cover a "
            "pixel; such a case judges nothing (a shader that draws nothing would pass it). Move the "
            "object into view or change the camera (a field of view of 30 to 100 degrees, the object "
            "between near and far)"
        )
    return Suite(name, path, cases, thresholds, list(calibration), raw)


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
