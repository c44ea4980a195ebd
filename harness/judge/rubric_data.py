"""The rubric (``rubric.toml`` beside a suite) and the diagnosis catalogue (``diagnoses.toml``)
as typed, validated data.

Both files are edited by hand by course staff, and a mistake in them used to surface mid-batch
as a ``KeyError`` (exit 3, "harness error"). They are read here once per file version and
checked against the suite before anything is rendered: every problem is a :class:`RubricError`
(a :class:`~harness.errors.UsageError`, exit 2) naming the file, the ``[[check]]`` and the key,
and saying what to write instead.

Grading code never names a check: it asks for the checks of a *family*. The families, and
which of them the grading rules group together, are defined here (:data:`FAMILIES`).
"""

from __future__ import annotations

import math
import os
import stat
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field, replace
from functools import lru_cache
from pathlib import Path
from types import MappingProxyType
from typing import Any, Literal

from harness.errors import UsageError
from harness.safefile import NotRegularFile, describe_read_error, file_kind, read_regular, toml_document
from harness.scene.suite import SCENES_DIR, Suite

DEFAULT_CATALOGUE = SCENES_DIR / "diagnoses.toml"

# What a check judges. `build` is the gate: a submission that does not compile, link or bind
# cannot be judged at all, so it is a family of its own (and its checks carry `gate = true`).
FAMILIES: Mapping[str, str] = MappingProxyType(
    {
        "build": "the program compiles, links and its inputs are found: the gate before any render",
        "geometry": "where the object lands: silhouettes and depth from the vertex transform",
        "normals": "the normals the vertex shader hands on to the shading",
        "shading": "the shaded colour per fragment: the light model, its light and its inputs",
        "radiometry": "the absolute brightness c_d / pi * E_L, where the harness sets c_d and E_L",
    }
)
# The family of the hand-in's own checks (rubric.toml's [handin]): judged from the recording of
# the student's C++ program (harness.judge.host), never by renders of the suite's cases.
HANDIN_FAMILIES: Mapping[str, str] = MappingProxyType(
    {"host": "what the student's C++ program did: buffers, VAO, uniforms, camera, model matrix, draw"}
)
# Families judged by the shaded colour. A wrong normal or light makes all of them fail, so a
# diagnosed mistake in one of them costs its own check only and excuses the others.
SHADED_FAMILIES = frozenset({"normals", "shading", "radiometry"})
# Families whose failure the lighting hypotheses explain. Radiometry is left out: a failing
# brightness alone is explained by the fitted scale, not by a shading model.
LIGHTING_FAMILIES = frozenset({"normals", "shading"})
# `requires` values: what the harness must know of a submission to judge the check at all.
REQUIRES: Mapping[str, str] = MappingProxyType(
    {
        "expected_scale": "the harness set c_d and E_L through the shader's uniforms",
    }
)

CHECK_KEYS = ("id", "title", "bullet", "points", "family", "gate", "cases", "metrics", "codes", "requires")
RUBRIC_KEYS = ("total", "diagnosis_cases")
TOP_KEYS = ("rubric", "check", "minor", "not_assessed", "handin")
HANDIN_KEYS = ("total", "points", "check", "not_assessed")
MINOR_KEYS = ("id", "check", "cost", "note")
# the minor deviations the stages can recognise (harness/judge/stages.py says how)
MINOR_IDS = ("direction-normalized-per-vertex", "unclamped", "per-frame-objects", "extra-term-behind-uniform")
ENTRY_KEYS = ("message", "hint", "unattached")


class RubricError(UsageError):
    """The rubric or the diagnosis catalogue cannot be used; the message names the file, the
    check and the key, and says what to write."""


@dataclass(frozen=True)
class RubricCheck:
    """One ``[[check]]``: one bullet of the assignment, worth ``points``."""

    id: str
    title: str
    bullet: str
    points: float
    family: str
    gate: bool = False
    cases: Literal["all"] | tuple[str, ...] = ()  # case ids or groups (an animation's id covers its frames)
    metrics: tuple[str, ...] = ()  # per-case metrics that must stay within the suite's thresholds
    codes: tuple[str, ...] = ()  # the diagnoses that belong to this check
    requires: str | None = None  # a REQUIRES key, or None

    def selects(self, case_id: str, group: str) -> bool:
        """Whether a case (or frame of an animation) is one this check judges."""
        return self.cases == "all" or case_id in self.cases or group in self.cases


@dataclass(frozen=True)
class MinorDeviation:
    """One ``[[minor]]``: a harmless deviation the stages recognise, what it costs its check
    (a fraction of its points) and the note the student reads."""

    id: str
    check: str
    cost: float
    note: str


@dataclass(frozen=True)
class Rubric:
    path: Path
    total: float
    diagnosis_cases: tuple[str, ...]  # ids or groups; empty: every case of the suite
    checks: tuple[RubricCheck, ...]
    not_assessed: tuple[str, ...]  # bullets listed in every report for the TA
    minor: tuple[MinorDeviation, ...] = ()
    handin: Handin | None = None  # the whole hand-in's points, where a framework is given

    def for_handin(self) -> Rubric:
        """The rubric of a whole hand-in (C++ over the course's framework): the shader checks at
        their [handin] points, then the host checks; the shader-only rubric is ``self``."""
        if self.handin is None:
            raise RubricError(f"{self.path}: no [handin] section; a hand-in with a framework needs one")
        h = self.handin
        checks = tuple(replace(c, points=h.points[c.id]) for c in self.checks) + h.checks
        return Rubric(self.path, h.total, self.diagnosis_cases, checks, h.not_assessed, self.minor, None)

    def minor_deviation(self, deviation: str) -> MinorDeviation | None:
        return next((m for m in self.minor if m.id == deviation), None)

    def of_family(self, *families: str) -> tuple[RubricCheck, ...]:
        return tuple(c for c in self.checks if c.family in families)

    def ids(self, *families: str) -> frozenset[str]:
        return frozenset(c.id for c in self.of_family(*families))

    def codes(self, *families: str) -> frozenset[str]:
        return frozenset(code for c in self.of_family(*families) for code in c.codes)

    @property
    def gate_codes(self) -> frozenset[str]:
        """The error kinds that stop grading (compile-error, link-error, binding)."""
        return frozenset(code for c in self.checks if c.gate for code in c.codes)

    def owner(self, code: str) -> RubricCheck | None:
        """The check a diagnosis belongs to (at most one: validated), or None."""
        return next((c for c in self.checks if code in c.codes), None)


@dataclass(frozen=True)
class Handin:
    """rubric.toml's ``[handin]``: the points of a whole hand-in (shader checks re-weighted,
    host checks added) and what its report still leaves to the TA."""

    total: float
    points: Mapping[str, float]  # shader check id -> its points in a hand-in
    checks: tuple[RubricCheck, ...]  # family "host"
    not_assessed: tuple[str, ...]


@dataclass(frozen=True)
class CatalogueEntry:
    code: str
    message: str  # what the harness found
    hint: str  # where in the assignment to look
    unattached: bool = False  # belongs to no rubric check (``unexplained``)


@dataclass(frozen=True, eq=False)
class Catalogue:
    """The named mistakes a diagnosis can report, by code (stable: outputs key on them)."""

    path: Path
    entries: Mapping[str, CatalogueEntry] = field(repr=False)

    def __getitem__(self, code: str) -> CatalogueEntry:
        return self.entries[code]

    def __contains__(self, code: object) -> bool:
        return code in self.entries

    def __iter__(self):
        return iter(self.entries)

    def get(self, code: str) -> CatalogueEntry:
        """The entry of a code, or ``unexplained``'s for a code the catalogue lacks."""
        return self.entries.get(code) or self.entries["unexplained"]

    @property
    def unattached(self) -> frozenset[str]:
        return frozenset(c for c, e in self.entries.items() if e.unattached)


# ---------------------------------------------------------------------- reading files
# The rubric is 9 KB, the catalogue 6 KB; 1 MiB bounds what a hostile file costs to read and
# parse (harness.safefile's MAX_DOTS: under a second).
MAX_RUBRIC_FILE = 2**20


def _stamp(path: Path, what: str, fix: str) -> tuple[int, int]:
    """(mtime, size): the cache key of a file's version; a missing file, or one that is not a
    regular file (a FIFO would wait forever), is the user's to fix."""
    try:
        st = os.stat(path)
    except FileNotFoundError:
        raise RubricError(f"{path}: {what} not found; {fix}") from None
    except OSError as e:
        raise RubricError(f"{path}: cannot read the {what}: {e.strerror}; {fix}") from None
    if not stat.S_ISREG(st.st_mode):
        raise RubricError(
            f"{path}: {describe_read_error(NotRegularFile(path, file_kind(st.st_mode)), what + ' file')}"
            if not stat.S_ISDIR(st.st_mode)
            else f"{path}: is a folder, not the {what} file; {fix}"
        )
    return st.st_mtime_ns, st.st_size


def _read_toml(path: Path, what: str) -> dict:
    try:
        data = read_regular(path, MAX_RUBRIC_FILE, follow=True)
    except FileNotFoundError:
        raise RubricError(f"{path}: {what} not found") from None
    except OSError as e:
        raise RubricError(f"{path}: {describe_read_error(e, what + ' file')}") from None
    return toml_document(data, path, what, RubricError)


# ---------------------------------------------------------------------- typed keys
def _toml_type(value: Any) -> str:
    names = {bool: "a boolean", int: "an integer", float: "a float", str: "a string", list: "an array", dict: "a table"}
    shown = repr(value)
    return f"{names.get(type(value), type(value).__name__)} {shown if len(shown) <= 40 else shown[:37] + '...'}"


def _is_text(v: Any) -> bool:
    return isinstance(v, str) and bool(v.strip())


def _is_points(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) and v >= 0


def _is_names(v: Any) -> bool:
    return isinstance(v, list) and all(_is_text(x) for x in v)


# key -> (test, what it must be, an example to write)
_KINDS: dict[str, tuple[Callable[[Any], bool], str, str]] = {
    "id": (_is_text, "a non-empty string", 'id = "normals"'),
    "title": (_is_text, "a non-empty string", 'title = "Normals transformed with ..."'),
    "bullet": (_is_text, "a non-empty string (the assignment's words)", 'bullet = "outputs suitable normal ..."'),
    "points": (_is_points, "a number >= 0", "points = 4"),
    "family": (_is_text, "a string", 'family = "shading"'),
    "gate": (lambda v: isinstance(v, bool), "true or false", "gate = true"),
    "cases": (
        lambda v: v == "all" or (_is_names(v) and bool(v)),
        '"all" or a non-empty array of case ids',
        'cases = ["cube-basic", "spin"]',
    ),
    "metrics": (
        lambda v: _is_names(v) and bool(v),
        "a non-empty array of metric names",
        'metrics = ["shading_bad_fraction"]',
    ),
    "codes": (_is_names, "an array of diagnosis codes (may be empty)", 'codes = ["normal-matrix"]'),
    "requires": (_is_text, "a string", 'requires = "expected_scale"'),
    "total": (_is_points, "a number >= 0", "total = 20"),
    "diagnosis_cases": (_is_names, "an array of case ids", 'diagnosis_cases = ["cube-basic"]'),
    "items": (_is_names, "an array of strings", 'items = ["Store the vertex data ... (C++ side)"]'),
    "message": (_is_text, "a non-empty string", 'message = "Normals are ..."'),
    "hint": (_is_text, "a non-empty string", 'hint = "Use the upper 3x3 of ..."'),
    "unattached": (lambda v: isinstance(v, bool), "true or false", "unattached = true"),
    "check": (_is_text, "a check id", 'check = "point-light"'),
    "cost": (lambda v: _is_points(v) and v <= 1, "a fraction of the check's points, from 0 to 1", "cost = 0.0"),
    "note": (_is_text, "a non-empty string (what the student reads)", 'note = "Your vertex shader ..."'),
}
_NO_DEFAULT = object()


def _key(table: dict, key: str, where: str, default: Any = _NO_DEFAULT) -> Any:
    test, what, example = _KINDS[key]
    if key not in table:
        if default is _NO_DEFAULT:
            raise RubricError(f"{where}: missing key {key!r}; add it, e.g. {example}")
        return default
    value = table[key]
    if not test(value):
        raise RubricError(f"{where}: key {key!r} must be {what}, not {_toml_type(value)}; write it as e.g. {example}")
    return value


def _known_keys(table: dict, allowed: tuple[str, ...], where: str) -> None:
    extra = [k for k in table if k not in allowed]
    if extra:
        raise RubricError(
            f"{where}: unknown key {extra[0]!r}; fix its spelling or remove it (the keys here are {', '.join(allowed)})"
        )


def _table(doc: dict, key: str, where: str) -> dict:
    value = doc.get(key, {})
    if not isinstance(value, dict):
        raise RubricError(f"{where}: [{key}] must be a table, not {_toml_type(value)}")
    return value


# ---------------------------------------------------------------------- the catalogue
def parse_catalogue(doc: dict, path: Path) -> Catalogue:
    entries = {}
    for code, entry in doc.items():
        where = f"{path}: [{code}]"
        if not isinstance(entry, dict):
            raise RubricError(
                f"{where}: must be a table with message and hint, not {_toml_type(entry)}; "
                f'write [{code}] then message = "..." and hint = "..."'
            )
        _known_keys(entry, ENTRY_KEYS, where)
        entries[code] = CatalogueEntry(
            code, _key(entry, "message", where), _key(entry, "hint", where), _key(entry, "unattached", where, False)
        )
    if "unexplained" not in entries:
        raise RubricError(
            f"{path}: no [unexplained] entry; add one with message and hint: a diagnosis "
            "reports it when none of the known mistakes explains the images"
        )
    return Catalogue(path, MappingProxyType(entries))


@lru_cache(maxsize=8)
def _catalogue(path: str, stamp: tuple[int, int]) -> Catalogue:
    return parse_catalogue(_read_toml(Path(path), "diagnosis catalogue"), Path(path))


def load_catalogue(path: Path = DEFAULT_CATALOGUE) -> Catalogue:
    """The catalogue, read once per version of the file."""
    path = Path(path)
    stamp = _stamp(path, "diagnosis catalogue", "it ships with the harness in reference_scenes/: restore it")
    return _catalogue(str(path), stamp)


# ---------------------------------------------------------------------- the rubric
@dataclass(frozen=True)
class SuiteNames:
    """What a rubric may name in its suite: case ids, groups (animations) and threshold keys.

    The names come from the suite file as well as from the Suite's cases: a Suite narrowed to a
    few cases in memory (a test, a benchmark) still grades with the file's rubric."""

    path: Path
    cases: frozenset[str]
    thresholds: frozenset[str]

    @classmethod
    def of(cls, suite: Suite) -> SuiteNames:
        raw = suite.raw.get("case", [])
        written = (
            {d["id"] for d in raw if isinstance(d, dict) and isinstance(d.get("id"), str)}
            if isinstance(raw, list)
            else set()
        )
        loaded = {c.id for c in suite.cases} | {c.group for c in suite.cases}
        return cls(Path(suite.path), frozenset(written | loaded), frozenset(suite.thresholds))


def _case_names(names: list[str], suite: SuiteNames, where: str, key: str) -> None:
    for n in names:
        if n not in suite.cases:
            raise RubricError(
                f"{where}: key {key!r} names {n!r}, which is not a case id or group of the "
                f"suite {suite.path}; use an id `harness scenes --suite {suite.path}` lists"
                + (', or "all"' if key == "cases" else "")
            )


def _check(
    raw: Any, index: int, path: Path, catalogue: Catalogue, suite: SuiteNames, section: str = "check"
) -> RubricCheck:
    where = f"{path}: [[{section}]] #{index + 1}"
    families = HANDIN_FAMILIES if section == "handin.check" else FAMILIES
    if not isinstance(raw, dict):
        raise RubricError(f"{where}: must be a table, not {_toml_type(raw)}")
    if isinstance(raw.get("id"), str) and raw["id"]:
        where += f" (id {raw['id']!r})"
    _known_keys(raw, CHECK_KEYS, where)
    check_id = _key(raw, "id", where)
    family = _key(raw, "family", where)
    if family not in families:
        raise RubricError(
            f"{where}: key 'family' is {family!r}, not one of {', '.join(families)}; "
            "choose the one this check judges (they are described at the top of the harness's "
            "reference_scenes/rubric.toml)"
        )
    gate = _key(raw, "gate", where, False)
    if gate != (family == "build"):
        raise RubricError(
            f"{where}: key 'gate' is {str(gate).lower()} but the family is {family!r}; the checks "
            'of family "build", and only they, are the gate: set gate = true with family = "build"'
        )
    cases = _key(raw, "cases", where, ())
    metrics = _key(raw, "metrics", where, ())
    if bool(cases) != bool(metrics):
        has, lacks = ("cases", "metrics") if cases else ("metrics", "cases")
        raise RubricError(
            f"{where}: key {has!r} without key {lacks!r}; a check judged by renders needs both "
            "(the cases, and the metrics they must pass), or neither"
        )
    if cases != "all":
        _case_names(list(cases), suite, where, "cases")
    for m in metrics:
        if m not in suite.thresholds:
            raise RubricError(
                f"{where}: key 'metrics' names {m!r}, which has no threshold in the suite "
                f"{suite.path}; use one of {', '.join(sorted(suite.thresholds))}"
            )
    codes = _key(raw, "codes", where, [])
    for code in codes:
        if code not in catalogue:
            raise RubricError(
                f"{where}: key 'codes' names {code!r}, which has no entry in {catalogue.path}; "
                f"add [{code}] with message and hint there, or remove the code"
            )
        if catalogue[code].unattached:
            raise RubricError(
                f"{where}: key 'codes' names {code!r}, which {catalogue.path} marks "
                "unattached (it belongs to no check); remove it from the check"
            )
    requires = _key(raw, "requires", where, None)
    if requires is not None and requires not in REQUIRES:
        raise RubricError(
            f"{where}: key 'requires' is {requires!r}, not one of {', '.join(REQUIRES)}; "
            "use one of them or remove the key"
        )
    if requires is not None and metrics:
        raise RubricError(
            f"{where}: key 'requires' and key 'metrics' both given; a check is judged "
            "by its metrics or by what it requires, not both: remove one"
        )
    return RubricCheck(
        check_id,
        _key(raw, "title", where),
        _key(raw, "bullet", where),
        float(_key(raw, "points", where)),
        family,
        gate,
        "all" if cases == "all" else tuple(cases),
        tuple(metrics),
        tuple(codes),
        requires,
    )


def parse_rubric(doc: dict, path: Path, catalogue: Catalogue, suite: SuiteNames) -> Rubric:
    """A rubric from its parsed TOML, checked against the catalogue and the suite."""
    _known_keys(doc, TOP_KEYS, f"{path}: top level")
    if "rubric" not in doc:
        raise RubricError(f"{path}: no [rubric] table; add [rubric] with total = the points of the checks")
    head = _table(doc, "rubric", str(path))
    where = f"{path}: [rubric]"
    _known_keys(head, RUBRIC_KEYS, where)
    total = float(_key(head, "total", where))
    diagnosis_cases = _key(head, "diagnosis_cases", where, [])
    _case_names(diagnosis_cases, suite, where, "diagnosis_cases")
    raw_checks = doc.get("check", [])
    if isinstance(raw_checks, dict):
        raise RubricError(f"{path}: [check] is one table; write each check as [[check]] (an array of tables)")
    if not isinstance(raw_checks, list) or not raw_checks:
        raise RubricError(f"{path}: no [[check]] entries; add one [[check]] table per bullet of the assignment")
    checks = [_check(raw, i, path, catalogue, suite) for i, raw in enumerate(raw_checks)]
    seen_ids: dict[str, int] = {}
    owners: dict[str, str] = {}
    for i, c in enumerate(checks):
        if c.id in seen_ids:
            raise RubricError(
                f"{path}: [[check]] #{i + 1}: key 'id' is {c.id!r}, already the id of "
                f"[[check]] #{seen_ids[c.id] + 1}; give every check its own id"
            )
        seen_ids[c.id] = i
        for code in c.codes:
            if code in owners:
                raise RubricError(
                    f"{path}: [[check]] #{i + 1} (id {c.id!r}): key 'codes' names {code!r}, which "
                    f"check {owners[code]!r} already lists; a diagnosis belongs to one check: "
                    "remove it from one of them"
                )
            owners[code] = c.id
    points = sum(c.points for c in checks)
    if not math.isclose(points, total):
        raise RubricError(
            f"{path}: the [[check]] points add up to {points:g}, but [rubric] key 'total' is "
            f"{total:g}; make the checks' points add up to the total"
        )
    not_assessed = _table(doc, "not_assessed", str(path))
    _known_keys(not_assessed, ("items",), f"{path}: [not_assessed]")
    items = _key(not_assessed, "items", f"{path}: [not_assessed]", [])
    handin = _handin(doc, path, catalogue, suite, checks, owners) if "handin" in doc else None
    check_ids = set(seen_ids) | ({c.id for c in handin.checks} if handin else set())
    minor = _minor(doc.get("minor", []), path, check_ids)
    return Rubric(path, total, tuple(diagnosis_cases), tuple(checks), tuple(items), minor, handin)


def _handin(
    doc: dict, path: Path, catalogue: Catalogue, suite: SuiteNames, shader: list[RubricCheck], owners: dict[str, str]
) -> Handin:
    where = f"{path}: [handin]"
    head = _table(doc, "handin", str(path))
    _known_keys(head, HANDIN_KEYS, where)
    total = float(_key(head, "total", where))
    points = head.get("points", {})
    if not isinstance(points, dict):
        raise RubricError(
            f"{where}: key 'points' must be a table of shader check id = points, not {_toml_type(points)}"
        )
    ids = [c.id for c in shader]
    missing = [i for i in ids if i not in points]
    extra = [k for k in points if k not in ids]
    if missing or extra:
        raise RubricError(
            f"{where}: key 'points' must give every shader check its points in a hand-in, and only them: "
            + (f"add {missing[0]} = N" if missing else f"{extra[0]!r} is not a [[check]] id ({', '.join(ids)})")
        )
    for k, v in points.items():
        if not _is_points(v):
            raise RubricError(f"{where}: points.{k} must be a number >= 0, not {_toml_type(v)}")
    raw = head.get("check", [])
    if not isinstance(raw, list) or not raw:
        raise RubricError(f"{where}: no [[handin.check]] entries; add one per C++ bullet of the assignment")
    checks = [_check(r, i, path, catalogue, suite, "handin.check") for i, r in enumerate(raw)]
    for i, c in enumerate(checks):
        if c.id in ids or c.id in [x.id for x in checks[:i]]:
            raise RubricError(f"{path}: [[handin.check]] #{i + 1}: key 'id' {c.id!r} is already a check's id")
        if c.cases:
            raise RubricError(
                f"{path}: [[handin.check]] #{i + 1} (id {c.id!r}): a host check is judged from the program's "
                "recording, not by cases: remove 'cases' and 'metrics'"
            )
        for code in c.codes:
            if code in owners:
                raise RubricError(
                    f"{path}: [[handin.check]] #{i + 1} (id {c.id!r}): key 'codes' names {code!r}, which "
                    f"check {owners[code]!r} already lists; a diagnosis belongs to one check"
                )
            owners[code] = c.id
    got = sum(float(v) for v in points.values()) + sum(c.points for c in checks)
    if not math.isclose(got, total):
        raise RubricError(
            f"{where}: the hand-in's points (points + [[handin.check]]) add up to {got:g}, but key "
            f"'total' is {total:g}; make them add up"
        )
    raw_na = head.get("not_assessed", [])
    if not _is_names(raw_na):
        raise RubricError(f"{where}: key 'not_assessed' must be an array of strings")
    return Handin(total, MappingProxyType({k: float(v) for k, v in points.items()}), tuple(checks), tuple(raw_na))


def _minor(raw: Any, path: Path, check_ids: set[str]) -> tuple[MinorDeviation, ...]:
    if not isinstance(raw, list):
        raise RubricError(f"{path}: [minor] must be written [[minor]] (an array of tables), not {_toml_type(raw)}")
    out: dict[str, MinorDeviation] = {}
    for i, entry in enumerate(raw):
        where = f"{path}: [[minor]] #{i + 1}"
        if not isinstance(entry, dict):
            raise RubricError(f"{where}: must be a table, not {_toml_type(entry)}")
        _known_keys(entry, MINOR_KEYS, where)
        m = MinorDeviation(
            _key(entry, "id", where),
            _key(entry, "check", where),
            float(_key(entry, "cost", where)),
            _key(entry, "note", where),
        )
        if m.id not in MINOR_IDS:
            raise RubricError(
                f"{where}: key 'id' is {m.id!r}, not a deviation the harness recognises ({', '.join(MINOR_IDS)})"
            )
        if m.id in out:
            raise RubricError(f"{where}: key 'id' {m.id!r} is given twice; keep one")
        if m.check not in check_ids:
            raise RubricError(
                f"{where}: key 'check' is {m.check!r}, not a [[check]] id ({', '.join(sorted(check_ids))})"
            )
        out[m.id] = m
    return tuple(out.values())


def rubric_path(suite: Suite) -> Path:
    """The suite's rubric: ``[suite] rubric = "FILE"`` (relative to the suite), else rubric.toml beside it."""
    head = suite.raw.get("suite", {})
    name = head.get("rubric", "rubric.toml") if isinstance(head, dict) else "rubric.toml"
    if not _is_text(name):
        raise RubricError(
            f"{suite.path}: [suite] key 'rubric' must be a file name, not {_toml_type(name)}; "
            'write it as e.g. rubric = "rubric.toml"'
        )
    return Path(suite.path).parent / name


@lru_cache(maxsize=8)
def _rubric(path: str, stamp: tuple[int, int], catalogue: Catalogue, suite: SuiteNames) -> Rubric:
    return parse_rubric(_read_toml(Path(path), "rubric"), Path(path), catalogue, suite)


def load_rubric(suite: Suite, catalogue: Catalogue | None = None) -> Rubric:
    """The suite's rubric, validated against the suite and the catalogue; read once per version
    of the files (grading asks for it twice per submission)."""
    path = rubric_path(suite)
    stamp = _stamp(
        path,
        "rubric",
        f"the suite {suite.path} reads it ([suite] rubric, default rubric.toml "
        "beside the suite): create it or point [suite] rubric at it",
    )
    return _rubric(str(path), stamp, catalogue if catalogue is not None else load_catalogue(), SuiteNames.of(suite))
