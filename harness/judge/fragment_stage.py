"""The fragment stage judged on exact inputs: the student's fragment shader rendered with the
harness's feeder (``program.feeder``) in place of the student's vertex shader, compared with
eq. (7) case by case, and its response fitted term by term.

With exact inputs the harness knows at every sampled pixel the normal n, the position (so the
direction l and distance r to the light at the camera, and the view direction v = l), the
fixed view axis d and the c_d and E_L it set. The observed colour is fitted as

    colour = ( k_L · L + k_a · 1 + k_s · lobe(s) ) ^ (1/γ)       (per channel k)

with L one light term (the diffuse cosine max(0, n·l) of eq. 7, or the usual wrong ones: a
directional light, an unnormalized light vector, a 1/r² falloff, n and l from different
spaces, the per-vertex colour passed through, a point light elsewhere, none at all; each also
times |n| where the normal is left unnormalized), an optional ambient
constant, an optional specular lobe (Blinn-Phong (n·h)^s or Phong (r·v)^s over a range of
exponents) and an optional gamma. With exact inputs the right model fits to float precision
and a wrong one does not, so the smallest exact model is the fragment shader's response: each
of its terms is named, sized ("an ambient term of 0.15 c_d∘E_L", "a Blinn-Phong lobe, exponent
about 24") and charged to the rubric check that owns its diagnosis code. Samples come from
every shading case's solids and from the feeder's probe (faces turned away from the light,
distances from 0.5 to 8, directions 55° off the view axis), which separates the light terms
that the light at the camera makes look alike.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from harness.judge.colour_write import ColourWrite, colour_write
from harness.judge.compare import PreparedReference, StudentImage
from harness.judge.rubric_data import Rubric, load_rubric
from harness.program.binding import DIFFUSE, HARNESS_SCALE, IRRADIANCE, TEXCOORD, Binding
from harness.program.budget import RenderTooSlow
from harness.program.feeder import Feeder, FeedOutput, Probe, Written, build_feeder, make_probe, surface
from harness.program.render import Renderer
from harness.program.textures import PATTERN_SIZE, pattern
from harness.reference.image import RefImage
from harness.scene.suite import RenderCase, Suite
from harness.submission.source import ShaderSource

if TYPE_CHECKING:
    from harness.judge.vertex_stage import VertexStage
    from harness.program.capture import Capture

# ------------------------------------------------------------------ tolerances
# Measured on llvmpipe over the reference, every variant, mutant and compound pair: the right
# model fits to at most 2.8e-5 of the brightest colour (RMS 3.7e-6; derivative-normals, whose
# normals come from dFdx; the others 1.5e-5 and 1.3e-6), the nearest wrong one tried (a Blinn-
# Phong lobe for a Phong one) is off by at least 1.7e-3 (RMS 2.6e-4): each limit lies about
# 7 times from both.
EXACT_MAX = 2e-4  # largest |colour - fit| / brightest colour for a model to explain the shader
EXACT_RMS = 3e-5
FRONT = 0.02  # samples with n·l above this are fitted; those below -0.05 (probe only) judge the clamp
BACK = -0.05
SCREEN_SAMPLES = 1500  # samples the model search ranks structures on; the verdict uses all
REFINE_SAMPLES = 2500  # samples an exponent or γ is refined on
LOBE_GRID = np.geomspace(2.0, 512.0, 36)  # exponents ranked before refinement (17 % apart)
GAMMA_GRID = (1.0, 0.45, 0.5, 0.6, 0.8, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6, 2.8, 3.2)
MAX_VERIFIED = 14  # structures refined and checked on every sample
# Ranking scores (relative least-squares residual at the nearest grid exponent and γ) of the right
# structure: at most 0.005 over the mutants and compound pairs; the wrong ones nearest to them 0.09.
SCREEN_LIMIT = 0.04
HOPELESS_START = 0.15  # a light-position start this far off (relative RMS) is not refined: nothing near fits
RATIO_TOL = 2e-3  # channels in proportion to c_d, E_L, ...: their ratios agree this well

# the light terms: how l (and its length) is formed; each also "×|n|" (suffix "|n") where the
# normals are fed unnormalized
LIGHTS = (
    "diffuse",
    "directional",
    "directional-origin",
    "unnormalized",
    "falloff",
    "mixed-view-normal",
    "mixed-world-normal",
    "mixed-view-position",
    "mixed-world-origin",
    "gouraud",
)
NORMAL_LENGTH = "|n|"
LOBES = ("blinn-phong", "phong")

# term -> its diagnosis code (diagnoses.toml); the code's rubric check is looked up in rubric.toml
TERM_CODES: dict[str, str | None] = {
    "diffuse": None,
    "brightness": "brightness-scale",
    "ambient": "ambient",
    "constant": "unlit",
    "blinn-phong": "specular",
    "phong": "specular",
    "gamma": "gamma",
    "unnormalized": "light-unnormalized",
    "directional": "light-directional",
    "directional-origin": "light-directional",
    "mixed-view-normal": "mixed-spaces",
    "mixed-world-normal": "mixed-spaces",
    "mixed-view-position": "mixed-spaces",
    "mixed-world-origin": "mixed-spaces",
    "light-position": "light-position",
    "gouraud": "per-vertex",
    "normal-length": "normalization",
    "falloff": "falloff",  # E_L/r²: the size of the light term, radiometry's (tests/real_pairs' ECSE 446 hand-ins)
    "unclamped": None,  # invisible in the suite: the light at the camera sees no face with n·l < 0
    "residual": "unexplained",
    "negative": "unphysical-brightness",  # a light term below black: judge/brightness.py
    "light-vector-space": "mixed-spaces",  # l from a clip-space position: _light_vector_space
}


@dataclass(frozen=True)
class Term:
    """One term of the fragment shader's response, sized, with the check it is charged to."""

    term: str  # diffuse / ambient / blinn-phong / phong / gamma / directional / ... / residual
    words: str  # "an ambient term of 0.15 c_d∘E_L"
    size: tuple[float, ...] = ()  # coefficient per channel (before any gamma)
    parameter: float | tuple[float, ...] | None = None  # exponent, γ, light position
    code: str | None = None  # diagnosis code (diagnoses.toml); None: no mistake, or none catalogued
    check: str | None = None  # the rubric check that owns the code
    correct: bool | None = None  # True: what eq. (7) asks for
    minor: bool = False  # a deviation that stays invisible in the suite's cases: not charged

    def line(self) -> str:
        mark = {True: " ✓", False: " ✗", None: ""}[self.correct]
        owner = f" [{self.code} → {self.check or 'no check'}]" if self.code else ""
        return f"{self.words}{mark}{owner}{' (minor)' if self.minor else ''}"


@dataclass
class CaseVerdict:
    id: str
    passed: bool
    metrics: dict[str, float]
    failures: list[str] = field(default_factory=list)


@dataclass
class FragmentStage:
    """The fragment shader on exact inputs: per-case verdicts against eq. (7) and its terms."""

    fed: bool  # rendered with the feeder; False: no feeder could be written (``reason``)
    reason: str = ""
    written: list[Written] = field(default_factory=list)  # what the feeder wrote into each output
    cases: dict[str, CaseVerdict] = field(default_factory=dict)
    terms: list[Term] = field(default_factory=list)
    residual: float = float("inf")  # largest |colour - fit| / brightest colour over the samples
    rms: float = float("inf")
    exact: bool = False  # the terms explain every sample to float precision
    samples: int = 0
    scale: tuple[float, ...] | None = None  # the brightness fitted against eq. (7) (compare.fit_scale)
    expected: tuple[float, ...] | None = None  # c_d E_L / π where the harness sets both
    radiometry_ok: bool | None = None
    notes: list[str] = field(default_factory=list)
    seconds: float = 0.0
    timings: dict[str, float] = field(default_factory=dict)
    # whether the colour changes on the probe when the light moves ("light") and when the cells
    # turn ("normal"): measured on exact inputs; empty where the probe was not drawn
    depends: dict[str, bool] = field(default_factory=dict)
    writer: ColourWrite | None = None  # the statement that last writes the colour output
    # where no model explains the response: the colour's summands each fitted alone (judge.summands)
    summands: Any = None  # a judge.summands.SummandSplit (typed loosely: summands imports this module)

    @property
    def codes(self) -> tuple[str, ...]:
        """The diagnosis codes the fragment stage shows (minor ones left out), in term order."""
        found = []
        for t in self.terms:
            if t.code and not t.minor and t.correct is not True and t.code not in found:
                found.append(t.code)
        return tuple(found)

    @property
    def charged(self) -> dict[str, list[str]]:
        """Rubric check -> the codes charged to it."""
        out: dict[str, list[str]] = {}
        for t in self.terms:
            if t.code and t.check and not t.minor and t.correct is not True:
                out.setdefault(t.check, [])
                if t.code not in out[t.check]:
                    out[t.check].append(t.code)
        return out

    @property
    def passed(self) -> bool:
        return self.fed and all(v.passed for v in self.cases.values())

    def to_json(self) -> dict[str, Any]:
        """``result.stages["fragment"]`` (its ``decides`` and ``fallback`` are the grading's)."""
        off = [c for c, v in self.cases.items() if not v.passed]
        return {
            "fed": self.fed,
            "reason": self.reason,
            "exact": self.exact,
            "residual": _finite(self.residual),
            "samples": self.samples,
            "terms": [
                {
                    "term": t.term,
                    "words": t.words,
                    "size": list(t.size),
                    "parameter": list(t.parameter) if isinstance(t.parameter, tuple) else t.parameter,
                    "code": t.code,
                    "check": t.check,
                    "correct": t.correct,
                    "minor": t.minor,
                    "evidence": _evidence(t, self.samples, self.residual),
                }
                for t in self.terms
            ],
            "cases": {"total": len(self.cases), "passed": len(self.cases) - len(off), "off": off},
            "written": [
                {"name": w.name, "meaning": w.meaning, "replaced": w.replaced, "note": w.note} for w in self.written
            ],
            "notes": list(self.notes),
            "depends": dict(self.depends),
            "colour_written": None
            if self.writer is None
            else {"file": self.writer.file, "line": self.writer.line, "excerpt": self.writer.excerpt},
            "summands": None if self.summands is None else self.summands.to_json(),
            "seconds": round(self.seconds, 4),
            "timings": {k: round(v, 4) for k, v in self.timings.items()},
        }

    def lines(self) -> list[str]:
        if not self.fed:
            return [f"fragment stage not fed exact inputs: {self.reason}"]
        fit = "exact" if self.exact else "not exact"
        head = f"fragment shader on exact inputs: {fit} fit, residual {self.residual:.2g} ({self.samples} samples)"
        failed = [c for c, v in self.cases.items() if not v.passed]
        cases = f"{len(self.cases) - len(failed)}/{len(self.cases)} cases match eq. (7)"
        if failed:
            cases += f" (off: {', '.join(failed[:4])}{' ...' if len(failed) > 4 else ''})"
        unchanged = [w for w, d in self.depends.items() if not d]
        if unchanged:
            cases += "; the colour does not change when " + " or ".join(_UNCHANGED[w] for w in unchanged)
        return [head, *(f"    {t.line()}" for t in self.terms), f"    {cases}", *(f"    {n}" for n in self.notes)]


_UNCHANGED = {"light": "the light moves", "normal": "the normal turns"}


def _evidence(t: Term, samples: int, residual: float) -> list[str]:
    """What the fit gives for one term: its coefficient per channel and its parameter, then the fit."""
    out = []
    if t.size:
        out.append("fitted coefficient per channel (" + ", ".join(f"{x:.4g}" for x in t.size) + ")")
    if isinstance(t.parameter, tuple):
        out.append("fitted at (" + ", ".join(f"{x:.3g}" for x in t.parameter) + ")")
    elif t.parameter is not None:
        out.append(
            f"fitted {'exponent' if t.term in LOBES else 'γ' if t.term == 'gamma' else 'value'} {t.parameter:.4g}"
        )
    return out + [f"one model fitted on exact inputs to {samples} samples, off by at most {residual:.2g}"]


def _finite(x: float) -> float | None:
    return round(float(x), 8) if math.isfinite(x) else None


# ------------------------------------------------------------------ vertex stage -> plain data
def feed_outputs(capture: Capture, stage: VertexStage) -> list[FeedOutput]:
    """What the feeder needs of each captured output: its identified key and how it was handed on."""
    out = []
    for v in stage.outputs:
        o = capture.outputs.get(v.name)
        w = None
        if o is not None and o.components == 4 and v.identified and capture.cases:
            ws = np.concatenate([i.outputs[v.name][:, 3] for cc in capture.cases.values() for i in cc.instances])
            if len(ws) and np.all(np.abs(ws - ws[0]) <= 1e-6 * max(1.0, abs(ws[0]))):
                w = float(ws[0])
        out.append(
            FeedOutput(
                v.name,
                v.gl_type,
                v.quantity if v.identified else None,
                o.interpolation if o is not None else "smooth",
                bool(v.normalized),
                tuple(v.scale) if v.scale is not None else None,
                w,
                v.closest or "",
            )
        )
    return out


def shading_cases(suite: Suite, rubric: Rubric | None = None) -> list[RenderCase]:
    """The cases the shading checks judge (lambert, point-light, model-matrix): where the
    fragment stage decides."""
    rubric = rubric or load_rubric(suite)
    checks = rubric.of_family("shading")
    return [c for c in suite.cases if any(ch.selects(c.id, c.group) for ch in checks)]


# ------------------------------------------------------------------ samples
@dataclass
class _Data:
    o: np.ndarray  # (N, 3) observed colour
    n: np.ndarray  # (N, 3) unit normal, world
    x: np.ndarray  # (N, 3) position, world
    eye: np.ndarray  # (N, 3) the light (= camera)
    target: np.ndarray  # (N, 3) the camera's look-at point
    g: np.ndarray  # (N,) per-vertex Lambert cosine interpolated
    n_length: np.ndarray  # (N,) length of the normal as fed
    probe: np.ndarray  # (N,) bool
    view: np.ndarray  # (N, 3, 4) the upper rows of V: view-space vectors, for the mixed-space terms

    def __post_init__(self):
        to = self.eye - self.x
        self.r = np.linalg.norm(to, axis=1)
        self.c = np.sum(self.n * to, axis=1) / self.r
        d = self.eye - self.target
        self.nd = np.sum(self.n * d, axis=1) / np.linalg.norm(d, axis=1)

    def take(self, rows: np.ndarray) -> _Data:
        fields = (self.o, self.n, self.x, self.eye, self.target, self.g, self.n_length, self.probe, self.view)
        return _Data(*(a[rows] for a in fields))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.maximum(np.linalg.norm(v, axis=-1, keepdims=True), 1e-300)


def _light_cosine(d: _Data, name: str) -> np.ndarray:
    """n·l for a light term, before its clamp (``name`` without the ``|n|`` suffix)."""
    if name in ("diffuse", "unnormalized", "falloff"):
        return d.c
    if name == "directional":  # along the view axis: from the look-at point towards the camera
        return d.nd
    if name == "directional-origin":  # from the world origin towards the camera: normalize(p_camera)
        return np.sum(d.n * _unit(d.eye), axis=1)
    R, T = d.view[:, :, :3], d.view[:, :, 3]
    l = _unit(d.eye - d.x)
    if name == "mixed-view-normal":  # a view-space normal with a world-space l
        return np.einsum("nij,nj,ni->n", R, d.n, l)
    if name == "mixed-world-normal":  # a world-space normal with a view-space l
        return np.einsum("ni,nij,nj->n", d.n, R, l)
    if name == "mixed-view-position":  # view-space n and position, the light at the world-space camera
        x_view = np.einsum("nij,nj->ni", R, d.x) + T
        return np.sum(np.einsum("nij,nj->ni", R, d.n) * _unit(d.eye - x_view), axis=1)
    if name == "mixed-world-origin":  # world-space n and position, the light at the view-space origin
        return np.sum(d.n * _unit(-d.x), axis=1)
    raise KeyError(name)


def _column(d: _Data, name: str, s: float | None = None, position: np.ndarray | None = None) -> np.ndarray:
    if name.endswith(NORMAL_LENGTH):
        return _column(d, name.removesuffix(NORMAL_LENGTH), s, position) * d.n_length
    cos = np.maximum(d.c, 0.0)
    if name == "ambient":
        return np.ones_like(cos)
    if name == "unnormalized":
        return cos * d.r
    if name == "falloff":
        return cos / d.r**2
    if name == "gouraud":
        return d.g
    if name == "blinn-phong":  # (n·h)^s with h = normalize(l + v) = l: the light is at the camera
        return cos**s
    if name == "phong":  # (r·v)^s with r = reflect(-l, n), v = l: r·v = 2 (n·l)² - 1
        return np.maximum(2.0 * d.c**2 - 1.0, 0.0) ** s
    if name == "light-position":
        to = position[None, :] - d.x
        return np.maximum(0.0, np.sum(d.n * to, axis=1) / np.linalg.norm(to, axis=1))
    return np.maximum(_light_cosine(d, name), 0.0)


@dataclass(frozen=True)
class _Structure:
    light: str | None
    ambient: bool
    lobe: str | None
    gamma: bool

    @property
    def complexity(self) -> int:
        return int(self.light is not None) + int(self.ambient) + int(self.lobe is not None) + int(self.gamma)

    def names(self) -> list[str]:
        return [n for n in (self.light, "ambient" if self.ambient else None, self.lobe) if n]


@dataclass
class _Fit:
    structure: _Structure
    coef: np.ndarray  # (k, 3) per column
    s: float | None
    gamma: float
    position: np.ndarray | None
    max_err: float
    rms: float

    @property
    def exact(self) -> bool:
        return self.max_err <= EXACT_MAX and self.rms <= EXACT_RMS


def _evaluate(d: _Data, st: _Structure, s: float | None, gamma: float, position=None) -> _Fit:
    """The structure's least-squares fit (in the linear part, before the gamma) and its residual
    in the colour itself, relative to the brightest colour."""
    names = st.names()
    Y = np.maximum(d.o, 0.0) ** gamma if gamma != 1.0 else d.o
    if names:
        X = np.stack([_column(d, n, s, position) for n in names], axis=1)
        coef = np.linalg.lstsq(X, Y, rcond=None)[0]
        yhat = X @ coef
    else:
        coef, yhat = np.zeros((0, 3)), np.zeros_like(Y)
    ohat = np.maximum(yhat, 0.0) ** (1.0 / gamma) if gamma != 1.0 else yhat
    res = d.o - ohat
    top = max(float(np.max(np.abs(d.o))), 1e-6)
    return _Fit(st, coef, s, gamma, position, float(np.max(np.abs(res))) / top, float(np.sqrt(np.mean(res**2))) / top)


def _rms(d: _Data, st: _Structure, s: float | None, gamma: float) -> float:
    """:func:`_evaluate`'s relative RMS residual by the normal equations: for refining exponents."""
    Y = np.maximum(d.o, 0.0) ** gamma if gamma != 1.0 else d.o
    names = st.names()
    if names:
        X = np.stack([_column(d, n, s) for n in names], axis=1)
        coef = np.linalg.solve(X.T @ X + 1e-14 * np.eye(X.shape[1]), X.T @ Y)
        yhat = X @ coef
    else:  # no term at all (a colour that is never positive, seen through a gamma): as _evaluate
        yhat = np.zeros_like(Y)
    res = d.o - (np.maximum(yhat, 0.0) ** (1.0 / gamma) if gamma != 1.0 else yhat)
    return float(np.sqrt(np.mean(res**2)))


def _golden(f, a: float, b: float, iters: int = 16) -> tuple[float, float]:
    g = (math.sqrt(5.0) - 1.0) / 2.0
    c, e = b - g * (b - a), a + g * (b - a)
    fc, fe = f(c), f(e)
    for _ in range(iters):
        if fc < fe:
            b, e, fe = e, c, fc
            c = b - g * (b - a)
            fc = f(c)
        else:
            a, c, fc = c, e, fe
            e = a + g * (b - a)
            fe = f(e)
    return (c, fc) if fc < fe else (e, fe)


def _refine(d: _Data, sub: _Data, st: _Structure, s0: float | None, g0: float) -> _Fit:
    """The structure's continuous parameters (exponent, γ) refined around the ranked ones on a
    subsample ``sub``, then fitted on every sample ``d``."""
    s, g = s0, g0
    for _ in range(2 if (st.lobe and st.gamma) else 1):
        if st.lobe:
            t, _ = _golden(lambda t, g=g: _rms(sub, st, math.exp(t), g), math.log(s) - 0.14, math.log(s) + 0.14)
            s = math.exp(t)
        if st.gamma:
            g, _ = _golden(lambda t, s=s: _rms(sub, st, s, t), g - 0.12, g + 0.12)
    return _evaluate(d, st, s, g)


def _screen(d: _Data, lights: Sequence[str]) -> dict[_Structure, tuple[float, float, float | None]]:
    """Every structure ranked on a subsample by its least-squares residual at the best grid
    exponent and γ, from the normal equations of all columns and all γ at once (every base of
    light and ambient columns in one batch): structure -> (score, γ, exponent)."""
    cols = [_column(d, n) for n in (*lights, "ambient")]
    cols += [_column(d, lobe, s) for lobe in LOBES for s in LOBE_GRID]
    X = np.stack(cols, axis=1)
    norm = np.sqrt(np.mean(X**2, axis=0))
    X = X / np.where(norm > 0, norm, 1.0)
    G = X.T @ X
    gammas = np.asarray(GAMMA_GRID)
    ng, nl, nlobe = len(gammas), len(lights), len(LOBE_GRID)
    o = np.maximum(d.o, 0.0)
    Y = np.stack([d.o if g == 1.0 else o**g for g in gammas], axis=1).reshape(len(d.o), ng * 3)
    B = X.T @ Y  # (K, ng * 3)
    yy = np.sum(Y * Y, axis=0)
    total = np.maximum(yy.reshape(ng, 3).sum(axis=1), 1e-30)  # (ng,)
    amb, J = nl, slice(nl + 1, X.shape[1])
    g_jj, B_J = np.diagonal(G)[J], B[J]

    def batch(S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Residuals of the bases S (m, k) alone (m, C) and with each lobe added (m, lobes, C)."""
        if S.shape[1] == 0:
            rss0 = yy[None, :]
            num, den = B_J[None], g_jj[None]
        else:
            A_inv = np.linalg.pinv(G[S[:, :, None], S[:, None, :]])  # (m, k, k)
            BS = B[S]  # (m, k, C)
            rss0 = yy[None, :] - np.sum(BS * (A_inv @ BS), axis=1)
            a_j = G[S][:, :, J]  # (m, k, lobes)
            q = A_inv @ a_j
            den = g_jj[None, :] - np.sum(a_j * q, axis=1)
            num = B_J[None] - np.einsum("mkj,mkc->mjc", q, BS)
        with np.errstate(divide="ignore", invalid="ignore"):
            gain = np.where(den[..., None] > 1e-12, num**2 / den[..., None], 0.0)
        return rss0, rss0[:, None, :] - gain

    def scores(rss: np.ndarray) -> np.ndarray:  # (..., ng * 3) -> (..., ng)
        return np.sqrt(np.maximum(rss.reshape(*rss.shape[:-1], ng, 3).sum(axis=-1), 0.0) / total)

    found: dict[_Structure, tuple[float, float, float | None]] = {}
    lights_of = np.arange(nl)[:, None]
    bases = [
        (lights_of, list(lights), False),
        (np.c_[lights_of, np.full(nl, amb)], list(lights), True),
        (np.array([[amb]]), [None], True),
        (np.zeros((1, 0), int), [None], False),
    ]
    for S, names, with_amb in bases:
        rss0, rss = batch(S)
        base, lobe = scores(rss0), scores(rss).reshape(len(names), len(LOBES), nlobe, ng)
        for m, light in enumerate(names):
            for with_gamma, gs in ((False, slice(0, 1)), (True, slice(1, ng))):
                off = 0 if not with_gamma else 1
                gi = int(np.argmin(base[m, gs])) + off
                found[_Structure(light, with_amb, None, with_gamma)] = (float(base[m, gi]), float(gammas[gi]), None)
                for f, name in enumerate(LOBES):
                    block = lobe[m, f, :, gs]
                    j, gj = np.unravel_index(int(np.argmin(block)), block.shape)
                    value = (float(block[j, gj]), float(gammas[gj + off]), float(LOBE_GRID[j]))
                    found[_Structure(light, with_amb, name, with_gamma)] = value
    return found


def _residuals(d: _Data, st: _Structure, position: np.ndarray, gamma: float = 1.0) -> np.ndarray:
    """The fit's residual in the colour (all channels) for a trial light position and γ, its
    coefficients solved for them (variable projection)."""
    X = np.stack([_column(d, n, None, position) for n in st.names()], axis=1)
    Y = np.maximum(d.o, 0.0) ** gamma if gamma != 1.0 else d.o
    coef = np.linalg.solve(X.T @ X + 1e-14 * np.eye(X.shape[1]), X.T @ Y)
    yhat = X @ coef
    return (d.o - (np.maximum(yhat, 0.0) ** (1.0 / gamma) if gamma != 1.0 else yhat)).ravel()


def _light_position(d: _Data, gamma: float | None) -> _Fit:
    """A point light fixed somewhere else (with an ambient term, and a γ where ``gamma`` starts
    one): its position by Levenberg-Marquardt (numeric derivatives, the coefficients solved at
    every trial) from the best of a grid of starts."""
    st = _Structure("light-position", True, None, gamma is not None)
    starts = [
        np.array([a, b, c], float) * dist
        for a in (-1, 0, 1)
        for b in (-1, 0, 1)
        for c in (-1, 0, 1)
        if (a, b, c) != (0, 0, 0)
        for dist in (1.5, 4.0, 10.0)
    ]
    g0 = 1.0 if gamma is None else gamma
    starts = [np.append(p, g0) for p in starts] if gamma is not None else starts
    sub = _spread(d, 1200)

    def resid(q: np.ndarray) -> np.ndarray:
        return _residuals(sub, st, q[:3], float(q[3]) if len(q) > 3 else 1.0)

    cost = {i: float(np.sum(resid(q) ** 2)) for i, q in enumerate(starts)}
    top = max(float(np.max(np.abs(sub.o))), 1e-6)
    first = min(cost, key=cost.get)
    if math.sqrt(cost[first] / sub.o.size) / top > HOPELESS_START:  # nothing near fits: not searched
        q = starts[first]
        return _evaluate(d, st, None, float(q[3]) if len(q) > 3 else 1.0, q[:3])
    best_q, best_cost = None, np.inf
    good = (EXACT_RMS / 100 * top) ** 2 * sub.o.size
    for i in sorted(cost, key=cost.get)[:2]:
        q, c, lam = starts[i].copy(), cost[i], 1e-3
        for _ in range(30):
            if c <= good:
                break
            r = resid(q)
            J = np.stack([(resid(q + h) - r) / 1e-5 for h in np.eye(len(q)) * 1e-5], axis=1)
            JtJ, Jtr = J.T @ J, J.T @ r
            while True:
                step = np.linalg.solve(JtJ + lam * np.diag(np.diag(JtJ) + 1e-12), -Jtr)
                trial = q + step
                tc = float(np.sum(resid(trial) ** 2))
                if tc < c:
                    q, c, lam = trial, tc, max(lam / 3, 1e-9)
                    break
                lam *= 4
                if lam > 1e8:
                    break
            if lam > 1e8 or np.linalg.norm(step) < 1e-7 * (1 + np.linalg.norm(q)):
                break
        if c < best_cost:
            best_q, best_cost = q, c
        if best_cost <= good:
            break
    return _evaluate(d, st, None, float(best_q[3]) if len(best_q) > 3 else 1.0, best_q[:3])


def _spread(d: _Data, count: int) -> _Data:
    """``count`` samples spread evenly over all of them (every case and the probe)."""
    return d.take(np.unique(np.linspace(0, len(d.o) - 1, min(len(d.o), count)).round().astype(int)))


def _search(d: _Data, lights: Sequence[str]) -> tuple[_Fit, list[_Fit]]:
    """The smallest structure that fits exactly; else the best one found, and what was tried."""
    screened = _screen(_spread(d, SCREEN_SAMPLES), lights)
    sub = _spread(d, REFINE_SAMPLES)
    by_level: dict[int, list[tuple[float, _Structure]]] = {}
    for st, (score, _, _) in screened.items():
        by_level.setdefault(st.complexity, []).append((score, st))
    tried: list[_Fit] = []
    exact: list[_Fit] = []
    for level in sorted(by_level):
        # a structure that fits exactly ranks below SCREEN_LIMIT even at the nearest grid exponent and γ
        first_exact = None  # the ranking score of this level's first exact structure
        for score, st in sorted(by_level[level], key=lambda t: t[0]):
            if score > SCREEN_LIMIT or len(tried) >= MAX_VERIFIED:
                break
            if first_exact is not None and score > 2.0 * first_exact:
                break  # ranked well below an exact one: it cannot fit better
            _, g, s = screened[st]
            fit = _refine(d, sub, st, s, g)
            tried.append(fit)
            if fit.exact:
                exact.append(fit)
                first_exact = score if first_exact is None else first_exact
        if exact or len(tried) >= MAX_VERIFIED:
            break
    if exact:  # equals in size: a light term before none, no lobe before a lobe ((c^1.45)^(1/3.2) = c^(1/2.2))
        return min(exact, key=lambda f: (f.structure.light is None, f.structure.lobe is not None, f.rms)), tried
    # a light somewhere else than at the camera: searched with an ambient term (and a γ where the
    # ranking saw one), each kept where it is needed
    gammas = [None]
    g_best = screened.get(_Structure("diffuse", False, None, True))
    if g_best:
        gammas.append(g_best[1])
    for gamma in gammas:
        fit = _light_position(d, gamma)
        tried.append(fit)
        if fit.exact:
            for ambient, with_gamma in ((False, False), (True, False), (False, True)):
                if with_gamma and not fit.structure.gamma:
                    continue
                st = _Structure("light-position", ambient, None, with_gamma)
                smaller = _evaluate(d, st, None, fit.gamma if with_gamma else 1.0, fit.position)
                if smaller.exact:
                    return smaller, tried
            return fit, tried
    # nothing exact: the best compromise (of the best ranked, too), the simpler unless the other is clearly better
    for st in sorted((st for st, v in screened.items() if v[0] > SCREEN_LIMIT), key=lambda st: screened[st][0])[:3]:
        _, g, s = screened[st]
        tried.append(_evaluate(d, st, s, g))  # a hint only: not refined
    tried.sort(key=lambda f: (f.rms, f.structure.complexity))
    best = tried[0]
    for f in tried[1:]:
        if f.structure.complexity < best.structure.complexity and f.rms <= 1.5 * best.rms:
            best = f
    return best, tried


# ------------------------------------------------------------------ sizes in words
def _nice(f: float) -> str:
    return f"{f:.3g}"


def _in_terms(k: np.ndarray, known: set[str]) -> str:
    """A coefficient per channel in the harness's quantities where it is in proportion to one:
    "0.15 c_d∘E_L", "0.5 E_L"; else the numbers."""
    k = np.asarray(k, float)
    options = [("c_d∘E_L/π", HARNESS_SCALE, {"c_d", "E_L"}), ("c_d∘E_L", DIFFUSE * IRRADIANCE, {"c_d", "E_L"})]
    options += [("c_d", DIFFUSE, {"c_d"}), ("E_L", IRRADIANCE, {"E_L"}), ("c_d/π", DIFFUSE / math.pi, {"c_d"})]
    options += [("E_L/π", IRRADIANCE / math.pi, {"E_L"})]
    best = None
    for words, q, needs in options:
        if not needs <= known:
            continue
        ratio = k / q
        f = float(np.mean(ratio))
        if abs(f) < 1e-9 or np.max(np.abs(ratio / f - 1.0)) > RATIO_TOL:
            continue
        roundness = abs(f - float(f"{f:.2g}")) / abs(f)  # 0.15 beats 0.0477
        if best is None or roundness < best[0] - 1e-9:
            best = (roundness, f"{_nice(f)} {words}" if abs(f - 1) > 1e-3 else words)
    if best:
        return best[1]
    if np.max(np.abs(k - k.mean())) <= RATIO_TOL * max(abs(k.mean()), 1e-9):
        return _nice(float(k.mean()))
    return "(" + ", ".join(_nice(float(x)) for x in k) + ")"


_BRIGHTNESS = (
    ("the 1/π missing", lambda: np.full(3, math.pi)),
    ("divided by π twice", lambda: np.full(3, 1 / math.pi)),
    ("E_L missing", lambda: 1.0 / IRRADIANCE),
    ("the 1/π and E_L missing", lambda: math.pi / IRRADIANCE),
    ("c_d missing", lambda: 1.0 / DIFFUSE),
    ("the 1/π and c_d missing", lambda: math.pi / DIFFUSE),
)


def _brightness_words(ratio: np.ndarray, tol: float) -> str:
    for words, value in _BRIGHTNESS:
        if np.max(np.abs(ratio / value() - 1.0)) <= tol:
            return words
    return "not c_d∘E_L/π"


def _exponent(s: float) -> str:
    r = round(s)
    return str(r) if abs(s - r) <= 0.02 * s else f"{s:.2g}"


# ------------------------------------------------------------------ terms
# light term -> (what it is, with its formula; what it does)
_LIGHT_WORDS = {
    "diffuse": ("diffuse cosine max(0, n·l)", ""),
    "directional": ("a directional light: max(0, n·d), d the view axis", "not a point light at the camera"),
    "directional-origin": (
        "a directional light: max(0, n·normalize(p_camera)), from the world origin to the camera",
        "not a point light at the camera",
    ),
    "unnormalized": (
        "the light vector not normalized: max(0, n·(p_light - p)) = r·max(0, n·l)",
        "brighter with the distance",
    ),
    "falloff": ("a 1/r² falloff: max(0, n·l)/r²", "darker with the distance; E_L is the irradiance itself"),
    "mixed-view-normal": ("a view-space normal with a world-space light direction: max(0, n_view·l_world)", ""),
    "mixed-world-normal": ("a world-space normal with a view-space light direction: max(0, n_world·l_view)", ""),
    "mixed-view-position": (
        "view-space n and position with the light at the world-space camera position: "
        "max(0, n_view·normalize(p_camera,world - p_view))",
        "",
    ),
    "mixed-world-origin": (
        "world-space n and position with the light at the view-space origin: max(0, n·normalize(-p_world))",
        "",
    ),
    "gouraud": (
        "the colour input passed through: per-vertex Lambert, interpolated (Gouraud)",
        "no shading per fragment",
    ),
}


def _terms(
    fit: _Fit,
    expected: np.ndarray | None,
    known: set[str],
    rubric: Rubric,
    radiometry_tol: float,
    feeds: Sequence[FeedOutput],
) -> tuple[list[Term], bool | None]:
    """The fit in words: each term sized and mapped to its diagnosis code and rubric check."""

    def owner(code: str | None) -> str | None:
        check = rubric.owner(code) if code else None
        return check.id if check else None

    def term(name, words, size=(), parameter=None, correct=False, minor=False):
        code = TERM_CODES.get(name)
        return Term(name, words, tuple(round(float(x), 6) for x in size), parameter, code, owner(code), correct, minor)

    st = fit.structure
    terms: list[Term] = []
    radiometry_ok = None
    coef = dict(zip(st.names(), fit.coef))
    light = st.light
    base = light.removesuffix(NORMAL_LENGTH) if light else None
    if light is None:
        if st.ambient:
            k = coef["ambient"]
            words = f"a constant colour {_in_terms(k, known)}: no light term (no max(0, n·l))"
            terms.append(term("constant", words, k))
        elif not st.lobe:
            terms.append(term("constant", "black: no light term and no colour", ()))
    elif base == "light-position":
        k = coef[light]
        p = tuple(round(float(x), 3) + 0.0 for x in fit.position)
        words = f"a point light fixed at {p} (world): max(0, n·l') × {_in_terms(k, known)}, not at the camera"
        terms.append(term("light-position", words, k, p))
        radiometry_ok = _radiometry(terms, k, expected, radiometry_tol, term)
    else:
        k = coef[light]
        what, remark = _LIGHT_WORDS[base]
        words = f"{what} × {_in_terms(k, known)}{', ' + remark if remark else ''}"
        if base == "diffuse":
            ok = expected is None or np.max(np.abs(k / expected - 1)) <= radiometry_tol
            terms.append(
                term("diffuse", words + (" (eq. 7)" if ok else ""), k, correct=True if expected is None else None)
            )
        elif base == "gouraud":
            factors = [
                np.asarray(f.scale, float) * (HARNESS_SCALE if f.meaning == "colour.lambert" else 1.0)
                for f in feeds
                if f.meaning in ("colour.lambert", "cosine.lambert") and f.scale
            ]
            if factors and np.max(np.abs(k / factors[0] - 1)) <= 1e-3:
                words = f"{what}, unchanged: {remark}"
            terms.append(term("gouraud", words, k))
        else:
            minor = False
            if base == "unnormalized" and any(
                f.meaning and f.meaning.startswith("light.") and f.normalized for f in feeds
            ):
                minor = True
                words += (
                    "; the vertex shader normalizes it per vertex, so in the student's pipeline only the "
                    "interpolation shortens it"
                )
            terms.append(term(base, words, k, minor=minor))
        # a Gouraud colour's constants are the vertex shader's, passed through: judged all the same
        radiometry_ok = _radiometry(terms, k, expected, radiometry_tol, term)
    if light and light.endswith(NORMAL_LENGTH):
        words = "the normal not normalized: × |n|, brighter or darker with the object's scale"
        terms.append(term("normal-length", words))
    if st.ambient and light is not None:
        k = coef["ambient"]
        terms.append(term("ambient", f"an ambient term of {_in_terms(k, known)}", k))
    if st.lobe:
        k = coef[st.lobe]
        form = "(n·h)^s" if st.lobe == "blinn-phong" else "(r·v)^s"
        name = "a Blinn-Phong lobe" if st.lobe == "blinn-phong" else "a Phong lobe"
        words = f"{name} {form}, exponent about {_exponent(fit.s)}, × {_in_terms(k, known)}"
        terms.append(term(st.lobe, words, k, round(fit.s, 3)))
    if st.gamma:
        words = f"a gamma exponent: output = (…)^(1/{fit.gamma:.3g})"
        terms.append(term("gamma", words, (), round(fit.gamma, 4)))
    return terms, radiometry_ok


def _radiometry(terms: list[Term], k: np.ndarray, expected, tol: float, term) -> bool | None:
    """The light term's coefficient against c_d E_L / π, where the harness sets both: a term
    ``brightness`` where it is off; the diffuse term marked right or wrong."""
    live = np.abs(k) > max(1e-3, 0.02 * float(np.max(np.abs(k), initial=0.0)))
    if (live & (k < 0)).any():  # below black: charged on its own, and radiometry judges the size
        if terms[-1].term == "diffuse":
            terms[-1] = replace(terms[-1], correct=False)
        words = "negative light: below black, which a screen shows as black (eq. 7 is never negative)"
        terms.append(term("negative", words, k))
        k = np.abs(k)
    if expected is None:
        return None
    ratio = k / expected
    ok = bool(np.max(np.abs(ratio - 1.0)) <= tol)
    if terms[-1].term == "diffuse":
        terms[-1] = replace(terms[-1], correct=ok)
    if not ok:
        words = f"brightness off: {_brightness_words(ratio, 2 * tol)} (× {_in_terms(ratio, set())} of c_d∘E_L/π)"
        terms.append(term("brightness", words, ratio))
    return ok


def _back_side(d: _Data, fit: _Fit) -> tuple[Term | None, str]:
    """Faces turned away from the light (probe only): clamped as eq. (7) says, or not."""
    back = d.probe & (d.c < BACK)
    if not back.any() or fit.structure.light is None:
        return None, ""
    b = d.take(np.flatnonzero(back))
    st = fit.structure
    X = np.stack([_column(b, n, fit.s, fit.position) for n in st.names()], axis=1)
    yhat = X @ fit.coef
    base = st.light.removesuffix(NORMAL_LENGTH)
    unclamp = {"diffuse": b.c, "unnormalized": b.c * b.r, "falloff": b.c / b.r**2}
    if base in unclamp and st.light.endswith(NORMAL_LENGTH):
        unclamp[base] = unclamp[base] * b.n_length
    top = max(float(np.max(np.abs(d.o))), 1e-6)

    def err(y):
        o = np.maximum(y, 0.0) ** (1 / fit.gamma) if fit.gamma != 1.0 else y
        return float(np.max(np.abs(b.o - o))) / top

    options = {"clamped": err(yhat)}
    if st.lobe == "phong":
        options["clamped, the lobe only where n·l > 0"] = err(yhat - X[:, -1:] * fit.coef[-1:])
    if base in unclamp:
        k = fit.coef[0]
        options["unclamped"] = err(yhat + unclamp[base][:, None] * k[None, :])
    best = min(options, key=options.get)
    if options[best] > 50 * EXACT_MAX:
        return None, (
            f"faces turned away from the light (the probe only; none is visible with the light at the camera) "
            f"are not shaded as the terms predict: off by {options['clamped']:.2g}"
        )
    if best == "unclamped" and options["unclamped"] < options["clamped"]:
        words = "max(0, n·l) missing: negative light where n·l < 0 (invisible with the light at the camera)"
        return Term("unclamped", words, (), None, None, None, False, True), ""
    return None, ""


# ------------------------------------------------------------------ the stage
def judge_fragment(
    renderer: Renderer,
    vertex: ShaderSource,
    fragment: ShaderSource,
    binding: Binding,
    capture: Capture,
    stage: VertexStage,
    suite: Suite,
    references: Mapping[str, RefImage | PreparedReference],
    cases: Sequence[RenderCase] | None = None,
    probe: bool = True,
    rubric: Rubric | None = None,
) -> FragmentStage:
    """The student's fragment shader on exact inputs over ``cases`` (default: the shading
    checks' cases), compared with eq. (7) (``references``: the analytic reference by case id)
    and fitted term by term. ``binding`` is the student's program's (roles and calibrated
    choices of the fragment shader's inputs). Never raises for a student's shader: where no
    feeder can be written the result says why (``fed`` False) and the caller keeps the
    student's own renders."""
    t0 = time.perf_counter()
    rubric = rubric or load_rubric(suite)
    cases = list(cases) if cases is not None else shading_cases(suite, rubric)
    if capture.cases is None:
        return FragmentStage(
            False, f"the vertex stage was not captured: {capture.reason}", seconds=time.perf_counter() - t0
        )
    try:
        feeds = feed_outputs(capture, stage)
        feeder, why = build_feeder(renderer, vertex, fragment, feeds, binding)
    except Exception as e:  # a driver or binding surprise must not take the check down
        feeder, why = None, f"the feeder failed: {type(e).__name__}: {' '.join(str(e).split())[:300]}"
    if feeder is None:
        return FragmentStage(False, why, seconds=time.perf_counter() - t0)
    result = FragmentStage(True, written=list(feeder.written), notes=list(feeder.notes), writer=colour_write(fragment))
    try:
        if stage.transform_correct is False or any(w.replaced for w in feeder.written):
            _recalibrate(feeder, binding, suite, references, result.notes)
        _run(result, feeder, feeds, binding, suite, cases, probe, rubric)
        if not result.exact:
            alt = (renderer, vertex, fragment, feeds, binding, suite, cases, probe, rubric)
            result = _light_vector_space(result, *alt)
    except RenderTooSlow:  # the student's fragment shader over its draw budget: the check stops
        raise
    except Exception as e:
        result = FragmentStage(
            False, f"the fragment stage failed: {type(e).__name__}: {' '.join(str(e).split())[:300]}"
        )
    finally:
        feeder.release()
    result.seconds = time.perf_counter() - t0
    return result


# ------------------------------------------------------------------ a light vector from a position in another space
# positions a vertex stage can hand on that no lighting uses (clip, NDC), and the spaces tried
# in their place: where the fragment shader computes eq. (7) with one of them, the per-fragment
# cosine is right and only the light vector is wrong (point light's mistake, not lambert's)
_POSITION_SPACES = {"position.clip": "clip-space", "position.ndc": "normalized device"}
_TRIED_SPACES = ("position.world", "position.view")


def _light_vector_space(
    result: FragmentStage,
    renderer: Renderer,
    vertex: ShaderSource,
    fragment: ShaderSource,
    feeds: Sequence[FeedOutput],
    binding: Binding,
    suite: Suite,
    cases: Sequence[RenderCase],
    probe: bool,
    rubric: Rubric,
) -> FragmentStage:
    """Where no model explains the response and the fragment shader reads a clip-space (or NDC)
    position, that position fed in world and then view space instead: the first under which
    the response is eq. (7) exactly is adopted, with a term charged to the light vector's check
    (mixed-spaces). Else ``result`` as it was. Costs a feeder and a fragment stage per space
    tried, only for a response that no model explained."""
    read = {w.name for w in result.written}
    odd = [f for f in feeds if f.meaning in _POSITION_SPACES and f.name in read]
    if not odd:
        return result
    for space in _TRIED_SPACES:
        alt_feeds = [replace(f, meaning=space, w=1.0) if f in odd else f for f in feeds]
        feeder, _ = build_feeder(renderer, vertex, fragment, alt_feeds, binding)
        if feeder is None:
            continue
        alt = FragmentStage(True, written=list(feeder.written), notes=list(feeder.notes), writer=result.writer)
        try:
            _run(alt, feeder, alt_feeds, binding, suite, cases, probe, rubric)
        finally:
            feeder.release()
        if not (alt.exact and any(t.term == "diffuse" for t in alt.terms)):
            continue
        where = space.split(".")[1]
        names = ", ".join(f.name for f in odd)
        what = " and ".join(dict.fromkeys(_POSITION_SPACES[f.meaning] for f in odd))
        words = (
            f"the light vector formed from {names}, the {what} position your vertex shader hands on: with the "
            f"{where}-space position in its place your fragment shader computes eq. (7), so the cosine per "
            "fragment is right and the direction to the light is not"
        )
        code = TERM_CODES["light-vector-space"]
        owner = rubric.owner(code)
        alt.terms.append(Term("light-vector-space", words, (), None, code, owner.id if owner else None, False))
        alt.notes.insert(0, f"{names}: the {what} position in your pipeline; fed the {where}-space position instead")
        alt.notes.append(f"first fed as handed on: {result.lines()[0]}")
        alt.timings = {k: v + result.timings.get(k, 0.0) for k, v in alt.timings.items()}
        return alt
    return result


def _recalibrate(
    feeder: Feeder, binding: Binding, suite: Suite, references: Mapping[str, RefImage | PreparedReference], notes
) -> None:
    """The fragment shader's ambiguous inputs (a light position in world or view space, an
    unnamed factor) chosen again on exact inputs: calibrated on the student's own vertex shader,
    a wrong vertex stage can make the wrong interpretation look best (only then is it redone)."""
    if not feeder.binding.ambiguous():
        return
    from harness.judge.calibration import calibrate
    from harness.reference.analytic import render_analytic

    cases = [suite.case(c) for c in suite.calibration]
    refs = {c.id: PreparedReference.of(references.get(c.id) or render_analytic(c)) for c in cases}
    own = feeder.binding
    before = dict(own.chosen)
    own.chosen.clear()

    def render(case, chosen):
        im = feeder.renderer.render(feeder.program, own, case, chosen)
        return StudentImage(im.colour, im.depth, im.coverage)

    calibrate(render, own, cases, refs)
    for name in own.ambiguous():
        was = before.get(name, binding.roles[name].interpretations[0] if name in binding.roles else None)
        now = own.interpretation(name)
        if was is not None and was != now:
            notes.append(f"{name}: taken as {now} on exact inputs (calibrated on the student's vertex shader: {was})")


# ------------------------------------------------------------------ a response on the probe alone, in words
_EXTRA_TERMS = ("ambient", "constant", "blinn-phong", "phong")  # terms beside the light term


def probe_terms(colour: np.ndarray, probe: Probe) -> tuple[str, list[str]]:
    """The fragment shader's response at the probe's samples (``colour``, as drawn there) in
    words: the fitted terms beside the light term ("an ambient term of 8 c_d∘E_L; a Blinn-Phong
    lobe ..."), and their diagnosis codes (``ambient``, ``specular``), for judge.extra_terms."""
    fit = _probe_fit(colour, probe)
    if not fit.exact:
        return f"a change no catalogued term explains (off by up to {fit.max_err:.2g} of the brightest colour)", []
    terms, _ = _terms(fit, None, {"c_d", "E_L"}, _NoOwners(), 0.0, ())
    extra = [t for t in terms if t.term in _EXTRA_TERMS]
    found = [t.words.split(": no light term")[0] for t in extra]
    codes = list(dict.fromkeys(t.code for t in extra if t.code))
    return "; ".join(found) or "a change in the light term's size", codes


def _probe_fields(colour: np.ndarray, probe: Probe) -> tuple[np.ndarray, ...]:
    """:class:`_Data`'s fields for the probe's samples, ``colour`` as drawn there."""
    n = len(probe.rows)
    return (
        np.asarray(colour, np.float64),
        probe.n,
        probe.x,
        np.tile(probe.eye, (n, 1)),
        np.tile(probe.target, (n, 1)),
        probe.gouraud,
        np.ones(n),
        np.ones(n, bool),
        np.broadcast_to(probe.case.view[:3], (n, 3, 4)),
    )


def _probe_fit(colour: np.ndarray, probe: Probe) -> _Fit:
    """The term fit of the fragment shader's colour at the probe's lit samples."""
    data = _Data(*_probe_fields(colour, probe))
    front = data.take(np.flatnonzero(data.c > FRONT))
    fit, _ = _search(front, [x for x in LIGHTS if x != "gouraud"])
    return fit


@dataclass(frozen=True)
class ProbeResponse:
    """A response on the probe alone as the term fit reads it (judge.summands): its structure,
    whether it fits exactly, and its terms in words."""

    light: str | None  # the light term of the fit (diffuse, directional, ...), None: none
    ambient: bool
    lobe: str | None
    gamma: bool
    exact: bool
    residual: float
    words: str
    radiometry_ok: bool | None = None  # the light term's size against ``expected`` (None: not judged)


def probe_response(
    colour: np.ndarray, probe: Probe, expected: np.ndarray | None = None, tol: float = 0.0
) -> ProbeResponse:
    """The term fit of a colour drawn at the probe: what a summand of the colour is (its light
    term's size judged against ``expected``, c_d E_L / π, where the harness sets both)."""
    fit = _probe_fit(colour, probe)
    terms, ok = _terms(fit, expected, {"c_d", "E_L"}, _NoOwners(), tol, ())
    st = fit.structure
    words = "; ".join(t.words for t in terms if t.term != "brightness")
    return ProbeResponse(
        st.light, st.ambient, st.lobe, st.gamma, fit.exact, fit.max_err, words, ok if fit.exact else None
    )


class _NoOwners:
    """probe_terms' rubric: its words name no check (the finding's check is its [[minor]]'s)."""

    def owner(self, code: str | None) -> None:
        return None


# ------------------------------------------------------------------ dependence before credit
# the light moved for the dependence probe: 2.9 units from the probe's eye, off to the other side
MOVED_EYE = (-1.5, 1.6, 2.2)
TURN = math.radians(35.0)  # each probe cell turned about its own edge
# a colour "changes" where some sample moves by more than this fraction of the brightest colour:
# a constant is unchanged to the bit (0), and eq. (7) changes by up to 1 at some probe cells
CHANGE_MIN = 1e-3


def _moved_light(probe: Probe) -> Probe:
    """The probe with the camera, and so the light, moved: positions and normals as they were."""
    cam = probe.case.camera
    return replace(probe, case=replace(probe.case, camera=replace(cam, eye=MOVED_EYE)))


def _turned(probe: Probe) -> Probe:
    """The probe with every cell turned by TURN about its first edge (through its first corner):
    normals and positions turn together, so a normal rebuilt from dFdx turns too."""
    key = next(k for k in probe.arrays if k.endswith("position"))
    nkey = next(k for k in probe.arrays if k.endswith("normal"))
    pos = probe.arrays[key].astype(np.float64).reshape(-1, 6, 3)
    nrm = probe.arrays[nkey].astype(np.float64).reshape(-1, 6, 3)
    pivot = pos[:, :1, :]
    axis = pos[:, 1, :] - pos[:, 0, :]
    axis /= np.linalg.norm(axis, axis=1, keepdims=True)

    def turn(v: np.ndarray) -> np.ndarray:  # Rodrigues, per cell
        k = axis[:, None, :]
        return (
            v * math.cos(TURN)
            + np.cross(k, v) * math.sin(TURN)
            + k * np.sum(k * v, axis=2, keepdims=True) * (1 - math.cos(TURN))
        )

    arrays = dict(probe.arrays)
    arrays[key] = (pivot + turn(pos - pivot)).reshape(-1, 3).astype(np.float32)
    arrays[nkey] = turn(nrm).reshape(-1, 3).astype(np.float32)
    return replace(probe, arrays=arrays)


_VARIANTS: dict[int, tuple[Probe, Probe, Probe]] = {}


def _dependence(feeder: Feeder, probe: Probe, base: np.ndarray) -> dict[str, bool]:
    """Whether the fragment shader's colour changes on exact inputs when the light moves and
    when the normal turns (two renders of the probe): Lambert and the point light earn credit
    only for a colour that depends on them."""
    top = max(float(np.max(np.abs(base))), 1e-6)
    out = {}
    held = _VARIANTS.get(id(probe))
    if held is None or held[0] is not probe:  # made once per probe (make_probe keeps one per process)
        held = _VARIANTS[id(probe)] = (probe, _moved_light(probe), _turned(probe))
    for what, p in (("light", held[1]), ("normal", held[2])):
        colour = feeder.render_probe(p).colour
        out[what] = bool(np.max(np.abs(colour.astype(np.float64) - base)) > CHANGE_MIN * top)
    return out


def _texture_coordinates(feeder: Feeder, probe: Probe, base: np.ndarray, samplers: list[str]) -> str:
    """Which coordinates the fragment shader samples its textures at, from the probe drawn with
    the pattern texture: its colour over the uniform texel's, times c_d, is (s, t, 1)."""
    with pattern(feeder.renderer.ctx):
        colour = feeder.render_probe(probe).colour.astype(np.float64)
    live = np.all(np.abs(base) > 1e-4 * max(float(np.max(np.abs(base))), 1e-6), axis=1)
    names = ", ".join(samplers)
    if not live.any():
        return f"{names}: sampled where the colour is black: which coordinates are used is not seen"
    ratio = colour[live] / base[live]
    if np.max(np.abs(ratio[:, 2] - 1.0)) > 1e-3:  # the third channel is c_d's own: not a plain texel times light
        return f"{names}: the texel is not used as a factor of the colour; which coordinates are used is not read"
    st = ratio[:, :2]
    lo, hi = st.min(axis=0), st.max(axis=0)
    fed = np.asarray(TEXCOORD[:2])
    if np.all(hi - lo <= 1.0 / PATTERN_SIZE) and np.all(np.abs(st.mean(axis=0) - fed) <= 1.0 / PATTERN_SIZE):
        return f"{names}: sampled at ({fed[0]:g}, {fed[1]:g}), the texture coordinates the harness feeds"
    span = f"from ({lo[0]:.2f}, {lo[1]:.2f}) to ({hi[0]:.2f}, {hi[1]:.2f})"
    return f"{names}: sampled at coordinates of the shader's own, {span}, not the ({fed[0]:g}, {fed[1]:g}) fed"


def _case_verdicts(
    result: FragmentStage,
    data: _Data,
    cases: Sequence[RenderCase],
    counts: Sequence[int],
    missing: Sequence[int],
    binding: Binding,
    suite: Suite,
) -> None:
    """Each case against eq. (7) at its samples, in units of the fitted brightness, as the checker
    judges shading (shading_tolerance, shading_bad_fraction): with exact inputs the silhouette and
    depth are the harness's own, so only the colour (and a discarded sample) can be off."""
    tol, limit = suite.threshold("shading_tolerance"), suite.threshold("shading_bad_fraction")
    lit = ~data.probe & (data.c > 0.3)
    k = np.median(data.o[lit] / data.c[lit, None], axis=0) if lit.any() else np.zeros(3)
    live = np.abs(k) > 1e-6
    if live.any():
        err = np.max(np.abs(data.o[:, live] / k[live] - np.maximum(data.c, 0.0)[:, None]), axis=1)
    else:  # black: nothing of eq. (7) is there
        err = np.full(len(data.o), np.inf)
    expected = binding.expected_scale
    result.scale = tuple(round(float(x), 6) for x in k)
    result.expected = None if expected is None else tuple(round(float(x), 6) for x in expected)
    start = 0
    for c, n, lost in zip(cases, counts, missing):
        e = err[start : start + n]
        start += n
        bad = (np.count_nonzero(e > tol) + lost) / max(n + lost, 1)
        # an infinite error (a black sample) is a sample, not arithmetic: no interpolation past it (inf - inf)
        how = "linear" if np.isfinite(e).all() else "higher"
        m = {"shading_bad_fraction": float(bad), "shading_p99": float(np.percentile(e, 99, method=how)) if n else 0.0}
        failures = [f"shading_bad_fraction {bad:.3g} > {limit:.3g}"] if bad > limit else []
        result.cases[c.id] = CaseVerdict(c.id, not failures, m, failures)


def _run(
    result: FragmentStage,
    feeder: Feeder,
    feeds: Sequence[FeedOutput],
    binding: Binding,
    suite: Suite,
    cases: Sequence[RenderCase],
    probe: bool,
    rubric: Rubric,
) -> None:
    t = time.perf_counter()
    surfaces = {c.id: surface(feeder.renderer, c) for c in cases}
    # read at the samples only: every case's inner pixels, and the probe's
    images = {c.id: feeder.render_at(c, surfaces[c.id].rows, surfaces[c.id].cols) for c in cases}
    pr: Probe | None = make_probe() if probe else None
    probe_image = feeder.render_probe(pr) if pr is not None else None
    if pr is not None:
        result.depends = _dependence(feeder, pr, probe_image.colour)
        samplers = [i.name for i in feeder.binding.inputs if i.kind == "sampler" and i.gl_type == "sampler2D"]
        if samplers:
            result.notes.append(_texture_coordinates(feeder, pr, probe_image.colour, samplers))
    result.timings["render"] = time.perf_counter() - t
    t = time.perf_counter()
    parts, missing = [], []
    for c in cases:
        s = surfaces[c.id]
        im = images[c.id]
        ok = im.covered
        n = int(ok.sum())
        missing.append(len(ok) - n)  # samples the fragment shader discarded
        parts.append(
            (
                im.colour[ok].astype(np.float64),
                s.n[ok],
                s.x[ok],
                np.tile(np.asarray(c.camera.eye, float), (n, 1)),
                np.tile(np.asarray(c.camera.target, float), (n, 1)),
                s.gouraud[ok],
                s.n_length[ok] if not feeder.normals_unit else np.ones(n),
                np.zeros(n, bool),
                np.broadcast_to(c.view[:3], (n, 3, 4)),
            )
        )
    if pr is not None:
        parts.append(_probe_fields(probe_image.colour, pr))
    data = _Data(*(np.concatenate(a) for a in zip(*parts)))
    result.timings["samples"] = time.perf_counter() - t
    t = time.perf_counter()
    _case_verdicts(result, data, cases, [len(p[0]) for p in parts], missing, binding, suite)
    result.timings["compare"] = time.perf_counter() - t
    t = time.perf_counter()
    front = data.take(np.flatnonzero(data.c > FRONT))
    gouraud = any(f.meaning in ("colour.lambert", "cosine.lambert") for f in feeds)
    lights = [x for x in LIGHTS if x != "gouraud" or gouraud]
    if np.ptp(front.n_length) > 1e-3:  # normals fed unnormalized: each light term also × |n|
        lights += [x + NORMAL_LENGTH for x in lights if x != "gouraud"]
    fit, _ = _search(front, lights)
    known = set()
    if any(binding.has(r) for r in ("diffuse_colour", "colour_attribute", "brdf", "texture")):
        known.add("c_d")
    if binding.has("light_colour"):
        known.add("E_L")
    radiometry_tol = suite.threshold("radiometry")
    terms, radiometry_ok = _terms(fit, binding.expected_scale, known, rubric, radiometry_tol, feeds)
    result.residual, result.rms, result.exact = fit.max_err, fit.rms, fit.exact
    if fit.exact:
        result.radiometry_ok = radiometry_ok
        back, note = _back_side(data, fit)
        if back is not None:
            terms.append(back)
        if note:
            result.notes.append(note)
    else:  # no model explains it: nothing is charged but the remainder; the closest model is a hint
        closest = "; ".join(t.words for t in terms) or "nothing"
        result.notes.append(f"closest model (off by {fit.max_err:.2g}, not charged): {closest}")
        words = f"a response no catalogued term explains: off by up to {fit.max_err:.2g} of the brightest colour"
        code = TERM_CODES["residual"]
        check = rubric.owner(code)
        terms = [Term("residual", words, (round(fit.max_err, 6),), None, code, check.id if check else None, False)]
    result.terms = terms
    result.samples = len(front.o)
    result.timings["fit"] = time.perf_counter() - t
