"""The vertex stage judged on what it computes: each captured output named by the per-vertex
quantity it equals, ``gl_Position`` by the matrix product it equals.

A TA reads a vertex shader bullet by bullet; the rendered image mixes every stage. Here each
output of :func:`harness.program.capture.capture` is compared, vertex by vertex and over all
captured cases at once, with a float64 catalogue of what a vertex shader of this assignment
can hand on: positions in each space, normals transformed right and in the usual wrong ways,
the direction to the light (at the camera), a per-vertex Lambert colour, constants. Positions
must match exactly (to float32 precision), directions up to a positive factor per vertex
(interpolation and ``normalize`` make the length irrelevant), colours up to one factor per
channel (the shader's own c_d and E_L). The cases decide: a wrong normal matrix equals the
right one up to scale unless the model has a non-uniform scale, ``w = 1`` leaks only a
translation, view and world space differ only for a rotated camera; so the cases given should
include those (the suite's do). Pure numpy: no GL here.
"""

from __future__ import annotations

import itertools
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property, lru_cache
from typing import TYPE_CHECKING

import numpy as np

from harness.program.binding import DIFFUSE, HARNESS_SCALE

if TYPE_CHECKING:
    from harness.program.capture import Capture, CaseCapture

# Tolerances, relative. Measured on llvmpipe over the 40 suite cases (test_print_table_and_residuals
# prints them): the float32 outputs of the reference and every variant differ from the float64
# catalogue by at most 2.3e-7 (positions, clip coordinates) and 8.4e-8 (unit directions); the
# planted mistakes are off the right quantity by 0.75 (M instead of its inverse transpose) to
# 4.6 (M ignored) at their worst vertex. Each limit leaves both margins wide.
POINT_TOL = 1e-4  # |out - q| / |q| per vertex (floored at 1 % of the quantity's RMS size)
DIRECTION_TOL = 1e-3  # |out/|out| - q/|q|| per vertex: about 0.06 degrees
COLOUR_TOL = 1e-3  # |out - k q| / max|out|, k one factor per channel for all cases
CONSTANT_TOL = 1e-5  # |out - mean| / max(|mean|, 1)
UNIT_TOL = 1e-3  # a direction is "normalized" where | |out| - 1 | stays below this everywhere

POINT, DIRECTION, COLOUR, CONSTANT = "point", "direction", "colour", "constant"
_LIMIT = {POINT: POINT_TOL, DIRECTION: DIRECTION_TOL, COLOUR: COLOUR_TOL, CONSTANT: CONSTANT_TOL}
_PRIORITY = {CONSTANT: 0, POINT: 1, DIRECTION: 2, COLOUR: 3}  # when several match: the most exact


@dataclass(frozen=True)
class Entry:
    """One catalogued per-vertex quantity: what it is, and how to compute it."""

    key: str  # "normal.world", "normal.world.M", ...
    words: str  # "normal in world space, inverse transpose of M"
    kind: str  # point / direction / colour
    compute: Callable[[_Basis], np.ndarray] = field(repr=False)  # (N, d) float64
    correct: bool | None = None  # None: not something the assignment judges
    space: str | None = None  # object / world / view / clip
    mistake: str | None = None  # the diagnosis code (diagnoses.toml) this quantity is the sign of


@dataclass(frozen=True)
class Quantity:
    """A catalogue entry evaluated on the captured vertices."""

    entry: Entry
    values: np.ndarray = field(repr=False)  # (N, d)

    @property
    def key(self) -> str:
        return self.entry.key

    @property
    def words(self) -> str:
        return self.entry.words


@dataclass
class OutputVerdict:
    """What one output holds, in words, and whether that is right."""

    name: str
    gl_type: str
    identified: bool
    meaning: str  # "normal in world space, inverse transpose of M"
    correct: bool | None  # None: identified as something the assignment does not judge, or unidentified
    residual: float  # of the best (or closest) match, in units of its kind's comparison
    quantity: str | None = None  # key of the matching quantity; None where unidentified
    closest: str | None = None  # words of the closest quantity, where unidentified
    mistakes: tuple[str, ...] = ()  # diagnosis codes the output shows
    normalized: bool | None = None  # directions: unit length at every vertex
    scale: tuple[float, ...] | None = None  # colours: factor per channel; constants: the value
    also: tuple[str, ...] = ()  # other quantities these cases cannot tell from the match
    cases_off: tuple[str, ...] = ()  # cases where the closest quantity does not match
    space: str | None = None
    # gl_Position as a fixed matrix of its own: that (4, 4) matrix K, gl_Position = K x
    fixed: np.ndarray | None = field(default=None, repr=False, compare=False)

    def line(self) -> str:
        """``vWorldN: normal in world space, inverse transpose of M ✓``."""
        if not self.identified:
            where = f"; off in {', '.join(self.cases_off[:3])}" if self.cases_off else ""
            more = f" and {len(self.cases_off) - 3} more" if len(self.cases_off) > 3 else ""
            return f"{self.name}: unidentified (closest: {self.closest}, off by {self.residual:.2g}{where}{more})"
        mark = {True: " ✓", False: " ✗", None: ""}[self.correct]
        return f"{self.name}: {self.meaning}{mark}"


@dataclass
class VertexStage:
    """Every output of one vertex shader, identified over the captured cases."""

    position: OutputVerdict | None  # gl_Position; None where nothing was captured
    outputs: list[OutputVerdict]  # the other outputs, in capture order
    cases: tuple[str, ...]  # the case ids the verdicts rest on
    notes: list[str] = field(default_factory=list)
    reason: str = ""  # why there is nothing to judge (capture failed)
    seconds: float = 0.0

    @property
    def verdicts(self) -> list[OutputVerdict]:
        return ([self.position] if self.position else []) + self.outputs

    @property
    def transform_correct(self) -> bool | None:
        """The transform check, decided exactly: None where there was no capture."""
        return None if self.position is None else bool(self.position.correct)

    @property
    def normals(self) -> list[OutputVerdict]:
        """Outputs identified as normals, rightly or wrongly transformed."""
        return [v for v in self.outputs if v.quantity and v.quantity.startswith("normal.")]

    def lines(self) -> list[str]:
        return [v.line() for v in self.verdicts] + self.notes


# ------------------------------------------------------------------ all vertices in one stack
@dataclass
class _Stack:
    case_ids: list[str]
    seg_case: np.ndarray  # (S,) index into case_ids of each (case, instance) segment
    starts: np.ndarray  # (S,) first vertex of each segment
    counts: np.ndarray  # (S,)
    p: np.ndarray  # (N, 3) object-space positions fed
    n: np.ndarray  # (N, 3) object-space normals fed
    M: np.ndarray  # (S, 4, 4)
    V: np.ndarray
    P: np.ndarray
    eye: np.ndarray  # (S, 3) world-space camera (= light) position
    target: np.ndarray
    outputs: dict[str, np.ndarray]  # name -> (N, c)

    def per_vertex(self, a: np.ndarray) -> np.ndarray:
        return np.repeat(a, self.counts, axis=0)

    def case_max(self, err: np.ndarray) -> np.ndarray:
        """(cases,) the largest per-vertex error in each case."""
        seg = np.maximum.reduceat(err, self.starts) if len(err) else np.zeros(len(self.starts))
        out = np.zeros(len(self.case_ids))
        np.maximum.at(out, self.seg_case, seg)
        return out

    def sample(self, per_segment: int) -> _Stack:
        """A few vertices of every instance, spread over it: enough to rule most quantities out."""
        t = np.linspace(0.0, 1.0, per_segment)
        rows = (self.starts[:, None] + np.round(t[None, :] * (self.counts[:, None] - 1))).astype(int).ravel()
        counts = np.full(len(self.starts), per_segment)
        return _Stack(
            self.case_ids,
            self.seg_case,
            np.arange(len(self.starts)) * per_segment,
            counts,
            self.p[rows],
            self.n[rows],
            self.M,
            self.V,
            self.P,
            self.eye,
            self.target,
            {k: v[rows] for k, v in self.outputs.items()},
        )


@lru_cache(maxsize=512)
def _camera_matrices(camera, width: int, height: int) -> tuple[np.ndarray, np.ndarray]:
    """V and P of a case; cached, since a worker meets the same cases for every submission and
    ``Camera.view`` (eqs. 5-6) costs about 0.2 ms each time."""
    return camera.view(), camera.projection(width, height)


def _stack(cases: Sequence[CaseCapture]) -> _Stack:
    ids, seg_case, counts, ps, ns, Ms, Vs, Ps, eyes, targets = [], [], [], [], [], [], [], [], [], []
    outputs: dict[str, list[np.ndarray]] = {}
    for ci, cc in enumerate(cases):
        ids.append(cc.case.id)
        V, P = _camera_matrices(cc.case.camera, cc.case.width, cc.case.height)
        for inst in cc.instances:
            seg_case.append(ci)
            counts.append(len(inst.positions))
            ps.append(inst.positions)
            ns.append(inst.normals)
            Ms.append(inst.model)
            Vs.append(V)
            Ps.append(P)
            eyes.append(np.asarray(cc.case.camera.eye, float))
            targets.append(np.asarray(cc.case.camera.target, float))
            for name, values in inst.outputs.items():
                outputs.setdefault(name, []).append(values)
    counts_a = np.asarray(counts, int)
    return _Stack(
        ids,
        np.asarray(seg_case, int),
        np.concatenate([[0], np.cumsum(counts_a)[:-1]]).astype(int),
        counts_a,
        np.concatenate(ps),
        np.concatenate(ns),
        np.asarray(Ms, float),
        np.asarray(Vs, float),
        np.asarray(Ps, float),
        np.asarray(eyes),
        np.asarray(targets),
        {k: np.concatenate(v) for k, v in outputs.items()},
    )


def _norm(x: np.ndarray) -> np.ndarray:
    return np.sqrt(np.einsum("...i,...i->...", x, x))


def _unit_rows(x: np.ndarray) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return x / _norm(x)[..., None]


def _homogeneous(x: np.ndarray, w: float = 1.0) -> np.ndarray:
    return np.concatenate([x, np.full((len(x), 1), w)], axis=1)


class _Basis:
    """The building blocks of the catalogue for one stack, each computed when first asked for."""

    def __init__(self, s: _Stack):
        self.s = s

    def apply(self, A: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Per-segment matrices A (S, r, c) applied to the vertices x (N, c) of each segment."""
        return np.einsum("nij,nj->ni", self.s.per_vertex(A), x)

    @cached_property
    def ph(self) -> np.ndarray:
        return _homogeneous(self.s.p)

    @cached_property
    def VM(self) -> np.ndarray:
        return self.s.V @ self.s.M

    @cached_property
    def world(self) -> np.ndarray:
        return self.apply(self.s.M[:, :3], self.ph)

    @cached_property
    def view(self) -> np.ndarray:
        return self.apply(self.VM[:, :3], self.ph)

    @cached_property
    def clip(self) -> np.ndarray:
        return self.apply(self.s.P @ self.VM, self.ph)

    def normal(self, A3: np.ndarray) -> np.ndarray:
        return self.apply(A3, self.s.n)

    @cached_property
    def n_world(self) -> np.ndarray:
        return self.normal(np.swapaxes(np.linalg.inv(self.s.M[:, :3, :3]), 1, 2))

    @cached_property
    def n_view(self) -> np.ndarray:
        return self.normal(np.swapaxes(np.linalg.inv(self.VM[:, :3, :3]), 1, 2))

    @cached_property
    def to_light(self) -> np.ndarray:
        return self.s.per_vertex(self.s.eye) - self.world

    @cached_property
    def towards(self) -> np.ndarray:
        """A directional light: from the look-at point towards the camera, the same for every vertex."""
        return self.s.per_vertex(self.s.eye - self.s.target)

    @cached_property
    def cosine(self) -> np.ndarray:
        c = np.sum(_unit_rows(self.n_world) * _unit_rows(self.to_light), axis=1, keepdims=True)
        return np.maximum(0.0, c)


def _ndc(b: _Basis) -> np.ndarray:
    with np.errstate(invalid="ignore", divide="ignore"):
        return b.clip[:, :3] / b.clip[:, 3:]


def _w1(b: _Basis, A: np.ndarray) -> np.ndarray:
    """A normal fed as vec4(n, 1): the matrix's translation is added to it."""
    return b.apply(A[:, :3], _homogeneous(b.s.n))


# ------------------------------------------------------------------ the catalogue
E = Entry
# in order of preference among equals: the right one first, so that where the cases cannot tell
# two apart (a rotation-only M: inverse transpose and M itself agree) the output gets the benefit
CATALOGUE: tuple[Entry, ...] = (
    # positions
    E("position.world", "world-space position", POINT, lambda b: b.world, True, "world"),
    E("position.view", "view-space position", POINT, lambda b: b.view, True, "view"),
    E(
        "position.object",
        "object-space position, M not applied",
        POINT,
        lambda b: b.s.p,
        False,
        "object",
        "model-ignored",
    ),
    E("position.clip", "clip-space position P·V·M·p", POINT, lambda b: b.clip, None, "clip"),
    E("position.ndc", "normalized device coordinates (P·V·M·p divided by w)", POINT, _ndc, None, "clip"),
    E("distance.light", "distance to the light (at the camera)", POINT, lambda b: _norm(b.to_light)[:, None]),
    E("depth.view", "view-space depth -z", POINT, lambda b: -b.view[:, 2:3], None, "view"),
    # normals
    E("normal.world", "normal in world space, inverse transpose of M", DIRECTION, lambda b: b.n_world, True, "world"),
    E("normal.view", "normal in view space, inverse transpose of V·M", DIRECTION, lambda b: b.n_view, True, "view"),
    E(
        "normal.object",
        "object-space normal, not transformed",
        DIRECTION,
        lambda b: b.s.n,
        False,
        "object",
        "normals-untransformed",
    ),
    E(
        "normal.world.M",
        "normal through M itself, not its inverse transpose (sec. 3.1.3)",
        DIRECTION,
        lambda b: b.normal(b.s.M[:, :3, :3]),
        False,
        "world",
        "normal-matrix",
    ),
    E(
        "normal.view.VM",
        "normal through V·M itself, not its inverse transpose (sec. 3.1.3)",
        DIRECTION,
        lambda b: b.normal(b.VM[:, :3, :3]),
        False,
        "view",
        "normal-matrix",
    ),
    E(
        "normal.world.w1",
        "normal transformed as a point (w = 1) by M: the translation leaks in",
        DIRECTION,
        lambda b: _w1(b, b.s.M),
        False,
        "world",
        "normal-w",
    ),
    E(
        "normal.view.w1",
        "normal transformed as a point (w = 1) by V·M: the translation leaks in",
        DIRECTION,
        lambda b: _w1(b, b.VM),
        False,
        "view",
        "normal-w",
    ),
    E(
        "normal.world.inverse",
        "normal through the inverse of M, not transposed",
        DIRECTION,
        lambda b: b.normal(np.linalg.inv(b.s.M[:, :3, :3])),
        False,
        "world",
        "normal-matrix",
    ),
    E(
        "normal.world.transpose",
        "normal through the transpose of M, not inverted",
        DIRECTION,
        lambda b: b.normal(np.swapaxes(b.s.M[:, :3, :3], 1, 2)),
        False,
        "world",
        "normal-matrix",
    ),
    E(
        "normal.view.inverse",
        "normal through the inverse of V·M, not transposed",
        DIRECTION,
        lambda b: b.normal(np.linalg.inv(b.VM[:, :3, :3])),
        False,
        "view",
        "normal-matrix",
    ),
    E(
        "normal.view.noM",
        "object-space normal through V only (M missing)",
        DIRECTION,
        lambda b: b.normal(b.s.V[:, :3, :3]),
        False,
        "view",
        "normals-untransformed",
    ),
    E(
        "normal.world.negated",
        "normal in world space, negated (points inwards)",
        DIRECTION,
        lambda b: -b.n_world,
        False,
        "world",
        "normal-negated",
    ),
    E(
        "normal.view.negated",
        "normal in view space, negated (points inwards)",
        DIRECTION,
        lambda b: -b.n_view,
        False,
        "view",
        "normal-negated",
    ),
    # the light sits at the camera (sec. 3.2): the direction to either is the same
    E(
        "light.world",
        "direction to the light (at the camera) in world space",
        DIRECTION,
        lambda b: b.to_light,
        True,
        "world",
    ),
    E("light.view", "direction to the light (at the camera) in view space", DIRECTION, lambda b: -b.view, True, "view"),
    E(
        "light.world.negated",
        "direction from the light to the vertex, world space",
        DIRECTION,
        lambda b: -b.to_light,
        None,
        "world",
    ),
    E(
        "light.view.negated",
        "direction from the light to the vertex, view space",
        DIRECTION,
        lambda b: b.view,
        None,
        "view",
    ),
    E(
        "light.mixed.world-minus-view",
        "world-space camera position minus a view-space position (spaces mixed)",
        DIRECTION,
        lambda b: b.s.per_vertex(b.s.eye) - b.view,
        False,
        None,
        "mixed-spaces",
    ),
    E(
        "light.mixed.view-minus-world",
        "view-space origin minus a world-space position (spaces mixed)",
        DIRECTION,
        lambda b: -b.world,
        False,
        None,
        "mixed-spaces",
    ),
    E(
        "light.directional.world",
        "a fixed direction towards the camera, world space (a directional light)",
        DIRECTION,
        lambda b: b.towards,
        False,
        "world",
        "light-directional",
    ),
    E(
        "light.directional.view",
        "a fixed direction towards the camera, view space (a directional light)",
        DIRECTION,
        lambda b: b.apply(b.s.V[:, :3, :3], b.towards),
        False,
        "view",
        "light-directional",
    ),
    # shading done per vertex
    E(
        "colour.lambert",
        "per-vertex Lambert colour c_d/π·E_L·max(0, n·l) (Gouraud): eq. (7) belongs in the fragment shader",
        COLOUR,
        lambda b: HARNESS_SCALE * b.cosine,
        False,
        None,
        "per-vertex",
    ),
    E(
        "cosine.lambert",
        "per-vertex Lambert cosine max(0, n·l) (Gouraud): eq. (7) belongs in the fragment shader",
        COLOUR,
        lambda b: b.cosine,
        False,
        None,
        "per-vertex",
    ),
)
del E
_WIDTH = {
    "distance.light": 1,
    "depth.view": 1,
    "cosine.lambert": 1,
    "position.clip": 4,
}  # the rest are 3-vectors


def catalogue(cases: Sequence[CaseCapture]) -> list[Quantity]:
    """Every catalogue quantity on the captured vertices of ``cases`` (for inspection; the
    identification computes only the ones it needs)."""
    b = _Basis(_stack(cases))
    return [Quantity(e, e.compute(b)) for e in CATALOGUE]


# ------------------------------------------------------------------ comparisons
def _errors(kind: str, x: np.ndarray, q: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """(Q, N) per-vertex errors of output ``x`` (N, d) against quantities ``q`` (Q, N, d), in
    units of the kind's tolerance; for colours also the (Q, d) factors fitted per channel."""
    if kind == POINT:
        size = _norm(q)
        floor = np.maximum(0.01 * np.sqrt(np.mean(size**2, axis=1, keepdims=True)), 1e-12)
        return _norm(q - x[None]) / np.maximum(size, floor) / POINT_TOL, None
    if kind == DIRECTION:
        err = _norm(_unit_rows(q) - _unit_rows(x)[None])
        return np.where(np.isfinite(err), err, 2.0) / DIRECTION_TOL, None
    # colour: one factor per channel for every vertex of every case, positive
    q = np.broadcast_to(q, q.shape[:2] + x.shape[1:])
    denom = np.sum(q * q, axis=1)
    k = np.sum(x[None] * q, axis=1) / np.where(denom > 0, denom, 1.0)
    size = float(np.max(np.abs(x))) if x.size else 0.0
    err = np.max(np.abs(x[None] - k[:, None, :] * q), axis=2) / max(size, 1e-30) / COLOUR_TOL
    err[~np.all(k > 0, axis=1) | (size <= 0)] = np.inf
    return err, k


def _worst(err: np.ndarray) -> np.ndarray:
    """The largest error along the last axis, NaN counting as infinitely wrong."""
    if err.shape[-1] == 0:
        return np.zeros(err.shape[:-1])
    return np.max(np.where(np.isnan(err), np.inf, err), axis=-1)


def _w_words(w: np.ndarray) -> str:
    if len(w) and np.all(np.abs(w - w[0]) <= 1e-6 * max(1.0, abs(w[0]))):
        return f"w = {w[0]:.3g}"
    return "w varies"


SAMPLE_PER_INSTANCE = 6  # vertices per instance that rule quantities out before the full comparison


@dataclass
class _Trial:
    entry: Entry
    order: int
    xyz: bool  # a vec4 output compared on xyz
    ratio: float = float("inf")  # worst error / tolerance
    err: np.ndarray | None = None  # (N,) on the full stack, once compared there
    k: np.ndarray | None = None


def _compare(trials: list[_Trial], basis: _Basis, out: np.ndarray) -> None:
    """Each trial's worst ratio on ``basis``'s vertices, quantities of one kind compared at once."""
    by_kind: dict[tuple[str, bool, int], list[_Trial]] = {}
    for t in trials:
        by_kind.setdefault((t.entry.kind, t.xyz, _WIDTH.get(t.entry.key, 3)), []).append(t)
    for (kind, xyz, _), ts in by_kind.items():
        x = out[:, :3] if xyz else out
        err, k = _errors(kind, x, np.stack([t.entry.compute(basis) for t in ts]))
        worst = _worst(err)
        for i, t in enumerate(ts):
            t.ratio, t.err, t.k = float(worst[i]), err[i], None if k is None else k[i]


def _identify_output(name: str, gl_type: str, out: np.ndarray, full: _Basis, sample: _Basis) -> OutputVerdict:
    s = full.s
    c = out.shape[1]
    mean = np.mean(out, axis=0) if len(out) else np.zeros(c)
    const_err = float(_worst(np.max(np.abs(out - mean), axis=1) / max(float(np.max(np.abs(mean))), 1.0)))
    if const_err <= CONSTANT_TOL:
        value = tuple(round(float(x), 6) for x in mean)
        words = f"constant {value if c > 1 else value[0]}"
        if c >= 3 and np.allclose(mean[:3], DIFFUSE, atol=1e-6):
            words += ": the harness's c_d (a colour input passed through)"
        return OutputVerdict(name, gl_type, True, words, None, const_err, "constant", scale=value)
    trials = []
    for order, e in enumerate(CATALOGUE):
        d = _WIDTH.get(e.key, 3)
        if d == c or (d == 3 and c == 4):
            trials.append(_Trial(e, order, d != c))
    if not trials:
        return OutputVerdict(name, gl_type, False, "", None, float("inf"), closest="nothing of this type catalogued")
    # rule out on a sample (a quantity off at a sampled vertex is off), then decide on every vertex
    _compare(trials, sample, sample.s.outputs[name])
    kept = [t for t in trials if t.ratio <= 1.0]
    if not kept:  # the closest few, for the report
        kept = sorted(trials, key=lambda t: t.ratio)[:3]
    _compare(kept, full, out)
    matches = sorted((t for t in kept if t.ratio <= 1.0), key=lambda t: (_PRIORITY[t.entry.kind], t.order))
    if not matches:
        t = min(kept, key=lambda t: t.ratio)
        per_case = s.case_max(np.where(np.isnan(t.err), np.inf, t.err))
        off = tuple(cid for cid, e in zip(s.case_ids, per_case) if not e <= 1.0)
        return OutputVerdict(
            name,
            gl_type,
            False,
            "",
            None,
            t.ratio * _LIMIT[t.entry.kind],
            closest=t.entry.words,
            cases_off=off,
            space=t.entry.space,
        )
    t = matches[0]
    e = t.entry
    meaning = e.words
    normalized = None
    scale = None
    if e.kind == DIRECTION:
        length = _norm(out[:, :3] if t.xyz else out)
        normalized = bool(np.all(np.abs(length - 1.0) <= UNIT_TOL))
        if normalized:
            meaning += ", normalized per vertex"
    if e.kind == COLOUR and t.k is not None:
        scale = tuple(round(float(x), 6) for x in t.k)
        if np.allclose(t.k, 1.0, rtol=1e-3):
            meaning += ", with the harness's c_d and E_L"
        else:
            meaning += f", its own constants (× {', '.join(f'{x:.3g}' for x in t.k)} of the harness's)"
    if t.xyz:
        meaning += f" ({_w_words(out[:, 3])})"
    return OutputVerdict(
        name,
        gl_type,
        True,
        meaning,
        e.correct,
        t.ratio * _LIMIT[e.kind],
        e.key,
        mistakes=(e.mistake,) if e.mistake else (),
        normalized=normalized,
        scale=scale,
        also=tuple(m.entry.words for m in matches[1:] if m.entry.kind == e.kind),
        space=e.space,
    )


# ------------------------------------------------------------------ gl_Position
_MISTAKE_OF_MISSING = {"P": "projection-ignored", "V": "view-ignored", "M": "model-ignored"}


def _products() -> list[tuple[tuple[tuple[str, bool], ...], str, tuple[str, ...]]]:
    """Every product of P, V, M (each at most once, any order, each transposed or not):
    (factors, formula, mistake codes), the right one first, then by how far each strays."""
    found = []
    for k in range(3, -1, -1):
        for perm in itertools.permutations("PVM", k):
            for flags in itertools.product((False, True), repeat=k):
                factors = tuple(zip(perm, flags))
                mistakes = [_MISTAKE_OF_MISSING[x] for x in "PVM" if x not in perm]
                present = [x for x in "PVM" if x in perm]
                in_order = list(perm) == present
                if all(flags) and k > 1:  # Xᵀ Yᵀ Zᵀ = (Z Y X)ᵀ: the row-vector convention
                    in_order = in_order or list(reversed(perm)) == present
                if not in_order:
                    mistakes.insert(0, "matrix-order")
                if any(flags):
                    mistakes.insert(0 if in_order else 1, "matrix-transposed")
                formula = "·".join(x + ("ᵀ" if t else "") for x, t in factors) + ("·p" if k else "p")
                found.append((factors, formula, tuple(mistakes)))
    found.sort(key=lambda f: (len(f[2]), f[2] != ("matrix-transposed",)))
    return found


PRODUCTS = _products()

_WORDS = {
    "matrix-order": "matrices multiplied in the wrong order",
    "matrix-transposed": "matrices transposed",
    "projection-ignored": "P missing",
    "view-ignored": "V missing",
    "model-ignored": "M missing",
}


def _products_of(s: _Stack, products) -> np.ndarray:
    """(C, S, 4, 4): each product for every segment, all at once."""
    M, V, P = s.M, s.V, s.P
    T = lambda m: np.swapaxes(m, 1, 2)  # noqa: E731
    basis = np.stack([np.broadcast_to(np.eye(4), M.shape), P, T(P), V, T(V), M, T(M)])
    slot = {("P", False): 1, ("P", True): 2, ("V", False): 3, ("V", True): 4, ("M", False): 5, ("M", True): 6}
    index = np.array([[slot[f] for f in factors] + [0] * (3 - len(factors)) for factors, _, _ in products])
    return basis[index[:, 0]] @ basis[index[:, 1]] @ basis[index[:, 2]]


def _clip_of(s: _Stack, A: np.ndarray, ph: np.ndarray) -> np.ndarray:
    """(C, N, 4) clip coordinates of every vertex for C per-segment products A (C, S, 4, 4)."""
    seg = np.repeat(np.arange(len(s.counts)), s.counts)
    return np.einsum("cnij,nj->cni", A[:, seg], ph)


def _point_errors(out: np.ndarray, ref: np.ndarray) -> np.ndarray:
    """(..., N) relative errors of points, as the catalogue's POINT comparison (not yet / tolerance)."""
    size = _norm(ref)
    floor = np.maximum(0.01 * np.sqrt(np.mean(size**2, axis=-1, keepdims=True)), 1e-12)
    return _norm(ref - out) / np.maximum(size, floor)


def _position_verdict(full: _Basis, sample: _Basis, gl_type: str) -> OutputVerdict:
    s = full.s
    out = s.outputs["gl_Position"]
    name = "gl_Position"
    ref = full.clip  # P·V·M·p
    err0 = _point_errors(out, ref)
    r0 = float(_worst(err0))
    if r0 <= POINT_TOL:
        return OutputVerdict(name, gl_type, True, "clip-space position P·V·M·p", True, r0, "position.clip")
    bad = int(np.sum(~np.isfinite(out).all(axis=1)))
    if bad:  # NaN or infinity: no product gives it, and no fit can be made
        per_case = s.case_max(np.where(np.isnan(err0), np.inf, err0)) / POINT_TOL
        off = tuple(cid for cid, e in zip(s.case_ids, per_case) if not e <= 1.0)
        closest = f"P·V·M·p, but NaN or infinite at {bad} vertices"
        return OutputVerdict(name, gl_type, False, "", False, float("inf"), closest=closest, cases_off=off)
    # every other product: ruled out on the sample, the survivors decided on every vertex
    others = PRODUCTS[1:]
    clips = _clip_of(sample.s, _products_of(s, others), sample.ph)
    worst = _worst(_point_errors(sample.s.outputs[name][None], clips))
    for i in np.argsort(worst, kind="stable"):
        if worst[i] > POINT_TOL:
            break
        _, formula, mistakes = others[i]
        r = float(_worst(_point_errors(out, _clip_of(s, _products_of(s, [others[i]]), full.ph)[0])))
        if r <= POINT_TOL:
            words = f"{formula}: {', '.join(_WORDS[m] for m in mistakes)}"
            return OutputVerdict(name, gl_type, True, words, False, r, f"product:{formula}", mistakes=mistakes)
    # the right points on screen, but scaled: one positive factor is harmless, one per vertex is not
    u_err = float(_worst(_norm(_unit_rows(out) - _unit_rows(ref))))
    if u_err <= DIRECTION_TOL:
        f = _norm(out) / _norm(ref)
        if np.max(f) / np.min(f) - 1 <= POINT_TOL:
            words = f"clip-space position P·V·M·p times {np.mean(f):.3g} (the same image)"
            return OutputVerdict(name, gl_type, True, words, True, u_err, "position.clip")
        words = (
            "P·V·M·p scaled per vertex (divided by w in the shader?): "
            "the same points, but not the same interpolation and clipping"
        )
        return OutputVerdict(name, gl_type, True, words, False, u_err, "position.clip.scaled")
    # a fixed matrix of its own on view, world or object positions (a hard-coded projection)
    for x, of, words, mistakes in (
        (
            _homogeneous(full.view),
            "V·M·p",
            "a fixed projection of its own applied to V·M·p, instead of P (eq. 4)",
            ("projection-ignored",),
        ),
        (
            _homogeneous(full.world),
            "M·p",
            "a fixed matrix of its own applied to M·p: V and P missing",
            ("projection-ignored", "view-ignored"),
        ),
        (
            full.ph,
            "p",
            "a fixed matrix of its own applied to p: M, V and P missing",
            ("projection-ignored", "model-ignored"),
        ),
    ):
        K, *_ = np.linalg.lstsq(x, out, rcond=None)
        r = float(_worst(_point_errors(out, x @ K)))
        if r <= POINT_TOL:
            return OutputVerdict(
                name, gl_type, True, words, False, r, f"product:K·{of}", mistakes=mistakes, fixed=K.T.copy()
            )
    # which components are right: x, y and w but not z is the depth row of P
    comp = np.abs(out - ref) / np.maximum(np.abs(ref), 0.01 * np.sqrt(np.mean(ref**2, axis=0)))
    good = [a for a, col in zip("xyzw", comp.T) if _worst(col) <= POINT_TOL]
    per_case = s.case_max(np.where(np.isnan(err0), np.inf, err0)) / POINT_TOL
    off = tuple(cid for cid, e in zip(s.case_ids, per_case) if not e <= 1.0)
    i = int(np.argmin(worst))
    closest, r = (PRODUCTS[0][1], r0) if r0 <= worst[i] else (others[i][1], float(worst[i]))
    if good and len(good) < 4:
        closest += f" (P·V·M·p right in {', '.join(good)} only)"
    return OutputVerdict(name, gl_type, False, "", False, r, closest=closest, cases_off=off)


# ------------------------------------------------------------------ the stage
def identify(capture: Capture | Sequence[CaseCapture]) -> VertexStage:
    """Name every captured output (and gl_Position's product) over all the captured cases."""
    t0 = time.perf_counter()
    if hasattr(capture, "cases") and not isinstance(capture, Sequence):
        if capture.cases is None:
            return VertexStage(None, [], (), list(capture.notes), capture.reason)
        cases = list(capture.cases.values())
        types = {n: o.gl_type for n, o in capture.outputs.items()}
        notes = list(capture.notes)
    else:
        cases = list(capture)
        types = {}
        notes = []
    if not cases:
        return VertexStage(None, [], (), notes, "no cases captured")
    s = _stack(cases)
    names = list(s.outputs)
    if "gl_Position" not in s.outputs:
        return VertexStage(None, [], tuple(s.case_ids), notes, "gl_Position was not captured")
    full, sample = _Basis(s), _Basis(s.sample(SAMPLE_PER_INSTANCE))
    with np.errstate(all="ignore"):  # a student's NaN or infinity is a finding, not a warning
        position = _position_verdict(full, sample, types.get("gl_Position", "vec4"))
        outputs = [
            _identify_output(n, types.get(n, f"{s.outputs[n].shape[1]} components"), s.outputs[n], full, sample)
            for n in names
            if n != "gl_Position"
        ]
    notes += _space_notes(outputs)
    return VertexStage(position, outputs, tuple(s.case_ids), notes, seconds=time.perf_counter() - t0)


def _space_notes(outputs: list[OutputVerdict]) -> list[str]:
    """A shading computation needs its vectors in one space: say where the outputs mix them."""
    spaces: dict[str, list[str]] = {}
    for v in outputs:
        if v.identified and v.space in ("object", "world", "view") and v.quantity != "constant":
            spaces.setdefault(v.space, []).append(v.name)
    if len(spaces) <= 1:
        return []
    parts = "; ".join(f"{space}: {', '.join(names)}" for space, names in spaces.items())
    return [f"outputs in different spaces ({parts}): the fragment shader must not combine them as they are"]
