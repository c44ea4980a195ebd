"""The host checks' tolerances, from ``reference_scenes/host.toml`` (each with its measured
reason there), typed and validated once per version of the file."""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, fields
from functools import lru_cache
from pathlib import Path

from harness.errors import UsageError
from harness.safefile import describe_read_error, read_regular, toml_document
from harness.scene.suite import SCENES_DIR

DEFAULT_LIMITS = SCENES_DIR / "host.toml"
MAX_FILE = 2**16  # the file is 4 KB


class LimitsError(UsageError):
    """host.toml cannot be used; the message names the file and the key."""


@dataclass(frozen=True)
class Limits:
    matrix_zero: float
    aspect: float
    degrees_match: float
    fov_whole_degree: float
    projection_rebuild: float
    orthonormal: float
    model_change: float
    frame_coverage: float
    frame_depth_p99: float
    solid_extent: float


def parse_limits(doc: dict, path: Path) -> Limits:
    table = doc.get("thresholds")
    if not isinstance(table, dict):
        raise LimitsError(f"{path}: no [thresholds] table; restore the file shipped in reference_scenes/")
    names = [f.name for f in fields(Limits)]
    extra = sorted(set(table) - set(names))
    if extra:
        raise LimitsError(f"{path}: [thresholds] unknown key {extra[0]!r}; the keys are {', '.join(names)}")
    values = {}
    for name in names:
        entry = table.get(name)
        if not isinstance(entry, dict) or "value" not in entry or not isinstance(entry.get("reason"), str):
            raise LimitsError(
                f'{path}: [thresholds] key {name!r} must be {{ value = NUMBER, reason = "why, measured" }}'
            )
        v = entry["value"]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v) or v <= 0:
            raise LimitsError(f"{path}: [thresholds] {name}.value must be a number > 0, not {v!r}")
        values[name] = float(v)
    return Limits(**values)


@lru_cache(maxsize=4)
def _limits(path: str, stamp: tuple[int, int]) -> Limits:
    try:
        data = read_regular(path, MAX_FILE, follow=True)
    except OSError as e:
        raise LimitsError(f"{path}: {describe_read_error(e, 'host thresholds file')}") from None
    return parse_limits(toml_document(data, path, "host thresholds", LimitsError), Path(path))


def load_limits(path: Path = DEFAULT_LIMITS) -> Limits:
    try:
        st = os.stat(path)
    except OSError as e:
        raise LimitsError(f"{path}: cannot read the host thresholds ({e.strerror}); restore it") from None
    return _limits(str(path), (st.st_mtime_ns, st.st_size))
