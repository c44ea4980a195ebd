"""Why a submission fails: known mistakes tested as hypotheses against the student's images.

The harness renders, with its own shader (``glsl/hypothesis.*``), the quantities each mistake
would use (world and view positions, untransformed and wrongly transformed normals, per-vertex
Lambert) and the silhouettes of each wrong vertex transform. Lighting hypotheses are then
simple shading models over those buffers, fitted to the student's colours by least squares
(one scale per channel, plus an offset, a specular lobe or an exponent where the mistake has
one). A hypothesis explains the submission when it matches the student's images as closely as
a correct solution matches the reference; the best one is reported, else ``unexplained``.
"""

from __future__ import annotations

import hashlib
import json
import pickle
import re
from collections.abc import Callable
from dataclasses import dataclass, field
from functools import cached_property
from importlib.resources import files
from pathlib import Path

import numpy as np

from harness import __version__
from harness.atomic import atomic_write
from harness.cachedir import MAX_CACHE_FILE, code_hash, references_dir
from harness.judge.compare import dilate, erode, robust_lstsq
from harness.judge.fastnp import dot3 as _dot
from harness.judge.fastnp import max_columns
from harness.judge.fastnp import unit3 as _unit
from harness.judge.rubric_data import LIGHTING_FAMILIES, Catalogue, Rubric, load_catalogue, load_rubric
from harness.program.binding import Binding, assign_roles
from harness.program.introspect import inputs_of
from harness.program.render import Image, Renderer
from harness.result import Diagnosis
from harness.safefile import read_cached
from harness.scene.suite import RenderCase, Suite
from harness.submission.source import ShaderSource

GLSL = Path(str(files("harness.judge") / "glsl"))  # the hypothesis shaders, shipped in the wheel
GEOMETRY_MODES = {
    "matrix-order": 1,
    "matrix-transposed": 2,
    "projection-ignored": 3,
    "view-ignored": 4,
    "model-ignored": 5,
}
QUANTITIES = {
    "world_pos": 0,
    "view_pos": 1,
    "object_normal": 2,
    "model_normal": 3,
    "point_normal": 4,
    "world_normal": 5,
    "vertex_lambert": 6,
}
SPECULAR_EXPONENTS = (4, 8, 16, 32, 64, 128)
GAMMAS = (1 / 2.4, 1 / 2.2, 1 / 2.0, 1 / 1.8, 1.8, 2.2)
# what the bases are made of (besides the driver and the cases): a change to any makes them anew
_KEPT_SOURCES = (
    "judge/diagnosis.py",
    "judge/compare.py",
    "judge/fastnp.py",
    "judge/glsl/hypothesis.vert",
    "judge/glsl/hypothesis.frag",
    "program/binding.py",
    "program/render.py",
    "scene/solids.py",
    "scene/suite.py",
    "scene/transforms.py",
)
_KEPT_FILES = 6  # bases files kept (20 MB each): the plain and unnormalized ones of 3 suites or drivers
FIT_STRIDE = 4  # lighting hypotheses are fitted on every 4th one-face pixel, judged on all
# hypotheses whose first basis column is eq. (7)'s cosine in the harness's units, so that its
# fitted coefficient is the submission's c_d E_L / pi (not: a flat colour, a gamma curve)
_NO_BRIGHTNESS = ("unlit", "gamma")


@dataclass
class Hypothesis:
    code: str
    score: float  # mean over cases of the fraction of pixels it leaves unexplained
    worst_case: str = ""
    worst: float = 0.0
    detail: str = ""
    scores: dict[str, float] = field(default_factory=dict)  # per case
    scale: tuple[float, ...] | None = None  # fitted c_d E_L / pi per channel, where comparable
    pixels: int = 0  # one-face pixels it was judged on
    lit: float = 0.0  # fraction of them its first basis column lights


@dataclass(frozen=True)
class Given:
    """A vertex stage taken as known (``harness.judge.stages``): the lighting hypotheses are
    fitted on buffers rendered the way the student's vertex shader draws (its own gl_Position,
    its own normal), so that what is left to explain is the fragment shader's."""

    key: tuple  # what the buffers depend on: bases are kept for the latest key only
    buffers: Callable[[RenderCase], dict[str, np.ndarray]]  # as Diagnoser.buffers, for one case
    normal: str = "world_normal"  # the buffer holding the normal the fragment shader receives
    sign: float = 1.0  # -1: that normal points inwards
    normalized: bool = True  # False: the fragment shader is taken to use it as it comes
    shared: bool = False  # its buffers need no student (the harness's own): bases kept on disk


def _lambert(n: np.ndarray, l: np.ndarray) -> np.ndarray:
    return np.maximum(_dot(n, l), 0.0)


def _mismatch(a: np.ndarray, b: np.ndarray) -> float:
    """Symmetric silhouette mismatch tolerant to one-pixel shifts; 0 when both are empty."""
    bad = (a & ~dilate(b)).sum() + (b & ~dilate(a)).sum()
    return float(bad / max(int((a | b).sum()), 1))


class Diagnoser:
    """Hypothesis buffers per case are rendered once and kept: the suite does not change."""

    def __init__(self, renderer: Renderer, suite: Suite):
        self.renderer = renderer
        self.suite = suite
        self.catalogue = load_catalogue()
        chosen = self.rubric.diagnosis_cases
        self.cases = [c for c in suite.cases if c.group in chosen or c.id in chosen] or suite.cases
        self._silhouettes: dict[tuple[str, int], np.ndarray] = {}
        # bases that need no student, plain (key None) or under a shared Given: case id -> bases,
        # read from disk once per key and kept there (_kept_path)
        self._kept: dict[tuple | None, dict[str, _Bases]] = {}
        self._written: dict[tuple | None, int] = {}  # how many cases of a key are on disk
        self._given_cache: dict[tuple, _Bases] = {}  # bases under a Given, its latest key only

    @property
    def rubric(self) -> Rubric:
        """The suite's rubric, validated (read again only when the file changes)."""
        return load_rubric(self.suite, self.catalogue)

    @cached_property
    def _program(self):
        from harness.program.compile import build_program

        self.renderer.make_current()  # made in this context, not in another one current now
        prog = build_program(
            self.renderer.ctx,
            ShaderSource.from_file(GLSL / "hypothesis.vert"),
            ShaderSource.from_file(GLSL / "hypothesis.frag"),
        )
        binding = assign_roles(
            inputs_of(prog), {"eye_world": "camera_position:world", "geometry": "zero", "quantity": "zero"}
        )
        return prog, binding

    def _render(self, case: RenderCase, geometry: int, quantity: int) -> Image:
        prog, binding = self._program
        return self.renderer.render(prog, binding, case, extra={"geometry": geometry, "quantity": quantity})

    def buffers(self, case: RenderCase) -> dict[str, np.ndarray]:
        """Every quantity's image of one case (float64), and its coverage."""
        out = {}
        for name, q in QUANTITIES.items():
            im = self._render(case, 0, q)
            out[name] = im.colour.astype(np.float64)
            out["coverage"] = im.coverage
        return out

    def silhouette(self, case: RenderCase, mode: int) -> np.ndarray:
        if (case.id, mode) not in self._silhouettes:
            self._silhouettes[(case.id, mode)] = self._render(case, mode, 0).coverage
        return self._silhouettes[(case.id, mode)]

    # ------------------------------------------------------------------ geometry
    def geometry(
        self, images: dict[str, Image], binding: Binding, vertex: ShaderSource | None, explain: float
    ) -> list[Hypothesis]:
        hyps = []
        drawn = [images[c.id].coverage for c in self.cases]
        empty = sum(int(d.sum()) for d in drawn) <= 0.0005 * sum(d.size for d in drawn)
        for code, mode in GEOMETRY_MODES.items():
            scores = {c.id: _mismatch(images[c.id].coverage, self.silhouette(c, mode)) for c in self.cases}
            hyps.append(_summarise(code, scores))
        hyps.append(Hypothesis("nothing-drawn", 0.0 if empty else 1.0))
        static = source_evidence(vertex, binding)
        for h in hyps:
            h.detail = static.get(h.code, "")

        def rank(h: Hypothesis):
            # a render that matches and the source agreeing beats either alone; the source
            # alone (an unused matrix, M*V*P written out) beats a render that does not match;
            # among renders that match equally (all empty), nothing-drawn is the plainest
            matches = h.score <= explain
            return (not (matches and h.detail), not h.detail, not matches, h.score, h.code != "nothing-drawn")

        return sorted(hyps, key=rank)

    # ------------------------------------------------------------------ lighting
    def _bases(self, case: RenderCase, given: Given | None = None) -> _Bases:
        """Each hypothesis's shading basis for one case (kept: they need no student), and the
        one-face pixels they are judged on. The bases hold values at those pixels only, in
        image order: ``basis[mask[flat]]`` is the full image's ``basis[mask]`` for a mask
        within ``flat``. The full buffers are not kept (a tenth of a worker's memory).
        Under a ``given`` vertex stage the normal hypotheses are left out: its normal is known."""
        shared = given is None or given.shared
        if shared:
            kept = self._kept_bases(None if given is None else given.key)
            if case.id in kept:
                return kept[case.id]
        else:
            if (given.key, case.id) in self._given_cache:
                return self._given_cache[(given.key, case.id)]
            if any(k[0] != given.key for k in self._given_cache):
                self._given_cache.clear()
        b = self.buffers(case) if given is None else given.buffers(case)
        n_raw = b["world_normal"] if given is None else given.sign * b[given.normal]
        n_full = _unit(n_raw)
        # pixels whose 3x3 neighbourhood stays on one face: a rasterizer and the student's
        # arithmetic may put a face-edge pixel on either side, so those are not judged
        flat = erode(b["coverage"])
        smooth = np.ones_like(flat)
        for axis in (0, 1):
            for shift in (-1, 1):
                smooth &= max_columns(np.abs(np.roll(n_full, shift, axis) - n_full)) < 1e-4
        # judged on a checkerboard of them: every face keeps half its pixels, at half the cost
        checker = (np.add.outer(np.arange(flat.shape[0]), np.arange(flat.shape[1])) % 2) == 0
        flat = flat & smooth & checker
        V = case.view
        n_view = _unit(n_full @ V[:3, :3].T)[flat]
        eye = np.asarray(case.camera.eye, float)
        p = b["world_pos"][flat]
        n = (n_full if given is None or given.normalized else n_raw)[flat]
        to_light = eye - p
        l = _unit(to_light)
        cos = _lambert(n, l)
        bases = {"correct": [cos]}
        if given is None:
            bases["normals-untransformed"] = [_lambert(_unit(b["object_normal"][flat]), l)]
            bases["normal-matrix"] = [_lambert(_unit(b["model_normal"][flat]), l)]
            bases["normal-w"] = [_lambert(_unit(b["point_normal"][flat]), l)]
            bases["normalization"] = [_lambert(b["world_normal"][flat], l)]
        bases |= {
            "light-unnormalized": [_lambert(n, to_light)],
            "light-directional": [_lambert(n, np.broadcast_to(V[2, :3], n.shape))],
            # the direction from the world origin to the camera: normalize(eye) as the light
            "light-directional/origin": [_lambert(n, np.broadcast_to(eye / np.linalg.norm(eye), n.shape))],
            "mixed-spaces": [_lambert(n, _unit(-b["view_pos"][flat]))],
            "mixed-spaces/view-normal": [_lambert(n_view, l)],
            # (a given vertex stage without a colour output is not redrawn lit per vertex)
            **({"per-vertex": [b["vertex_lambert"][..., 0][flat]]} if "vertex_lambert" in b else {}),
            "unlit": [np.ones_like(cos)],
            "ambient": [cos, np.ones_like(cos)],
        }
        for e in SPECULAR_EXPONENTS:
            bases[f"specular/{e}"] = [cos, cos**e]
        for g in GAMMAS:
            bases[f"gamma/{g:.3f}"] = [cos**g]
        found = _Bases(bases, flat, p, n)
        if shared:
            kept[case.id] = found
        else:
            self._given_cache[(given.key, case.id)] = found
        return found

    # ------------------------------------------------------------------ the bases kept on disk
    def _kept_path(self, key: tuple | None) -> Path:
        """The suite's bases on this driver, plain or under a Given whose buffers are the
        harness's own, need no student: kept in the reference cache, made once per machine
        instead of once per process (the plain ones 270 ms, those for a normal left unnormalized
        220 ms, of the first image diagnosis of a process, a student's ``harness check``
        included; 20 MB each, read in 16 ms). The key: the driver, the cases, the Given, and the
        source of everything the bases are made with."""
        doc = [__version__, np.__version__, self.renderer.renderer, [c.content_hash() for c in self.cases]]
        h = hashlib.sha256(json.dumps([doc, code_hash(_KEPT_SOURCES), repr(key)]).encode())
        return references_dir() / "diagnosis" / f"bases-{h.hexdigest()[:24]}.pickle"

    def _kept_bases(self, key: tuple | None) -> dict[str, _Bases]:
        if key not in self._kept:
            try:
                kept = pickle.loads(read_cached(self._kept_path(key), MAX_CACHE_FILE) or b"")
            except Exception:  # absent, damaged, foreign, a FIFO or too large: made again, at the cost of time only
                kept = {}
            if not isinstance(kept, dict) or not all(isinstance(b, _Bases) for b in kept.values()):
                kept = {}
            self._kept[key] = kept
            self._written[key] = len(kept)
        return self._kept[key]

    def _keep(self, key: tuple | None) -> None:
        """Write the bases of ``key`` where cases were made since they were read or written."""
        kept = self._kept.get(key, {})
        if len(kept) <= self._written.get(key, 0):
            return
        if not all(b.flat.any() for b in kept.values()):
            return  # a case with no pixel to judge: the renders failed, nothing to keep
        try:
            path = self._kept_path(key)
            atomic_write(path, pickle.dumps(kept, protocol=pickle.HIGHEST_PROTOCOL), own=True)
            self._written[key] = len(kept)
            # an older harness's, suite's or driver's bases are not deleted by name: the newest few stay
            older = sorted(path.parent.glob("bases-*.pickle"), key=lambda q: q.stat().st_mtime, reverse=True)
            for q in older[_KEPT_FILES:]:
                q.unlink(missing_ok=True)
        except OSError:
            pass  # a cache that cannot be written only costs time

    def lighting(self, images: dict[str, Image], tolerance: float, given: Given | None = None) -> list[Hypothesis]:
        """Fit every lighting hypothesis to the student's colours on one-face pixels (drawn
        as the ``given`` vertex stage draws them, where one is given)."""
        cols, ys, case_of, ids = {}, [], [], []
        for c in self.cases:
            if given is not None and not images[c.id].coverage.any():
                continue  # nothing drawn: no buffers to render for it
            b = self._bases(c, given)
            bases, flat = b.bases, b.flat
            mask = flat & erode(images[c.id].coverage)
            if given is not None:  # black in eq. (7) and in the image: no information, and a
                # robust fit drowns in them where a wrong gl_Position shows mostly unlit faces
                lit = np.zeros(flat.shape, bool)
                lit[flat] = bases["correct"][0] > 0.02
                mask &= lit | (max_columns(images[c.id].colour) > 1e-3)
            if not mask.any():
                continue
            ids.append(c.id)
            ys.append(images[c.id].colour[mask].astype(np.float64))
            case_of.append(np.full(int(mask.sum()), len(ids) - 1))
            sub = mask[flat]  # the mask's pixels among the bases' (one-face) pixels
            for key, fs in bases.items():
                cols.setdefault(key, []).append(np.stack([f[sub] for f in fs], 1))
            for key, f in self._fitted_bases(c, mask, given).items():
                cols.setdefault(key, []).append(f)
        if given is None or given.shared:
            self._keep(None if given is None else given.key)
        if not ids:
            return []
        y = np.concatenate(ys)
        case_of = np.concatenate(case_of)
        counts = np.bincount(case_of, minlength=len(ids))
        norm = np.maximum(np.percentile(y, 95, axis=0), 1e-6)
        live = norm > 0.02 * norm.max()
        every_live = bool(live.all())
        out: dict[str, Hypothesis] = {}
        for key, parts in cols.items():
            if len(parts) != len(ids):
                continue
            A = np.concatenate(parts)
            # fitted on every FIT_STRIDE-th pixel (a fixed sample), judged on all of them
            coef = robust_lstsq(A[::FIT_STRIDE], y[::FIT_STRIDE], tolerance, fast=True)
            if A.shape[1] > 1 and (coef[1][live] <= 0.02 * norm[live]).any():
                continue  # an ambient or specular term must add light to count
            r = A @ coef  # |y - A coef| / norm in place: the same arithmetic without four temporaries
            np.subtract(y, r, out=r)
            np.abs(r, out=r)
            r /= norm
            err = max_columns(r if every_live else r[:, live])
            bad = np.bincount(case_of[err > tolerance], minlength=len(ids)) / counts
            code = key.split("/")[0]
            h = _summarise(code, dict(zip(ids, bad.tolist())))
            h.detail = key if "/" in key else ""
            h.pixels, h.lit = len(y), float(np.mean(A[:, 0] > 0.05))
            if code not in _NO_BRIGHTNESS:
                h.scale = tuple(round(float(x), 6) for x in coef[0])
            if code not in out or h.score < out[code].score:
                out[code] = h
        return sorted(out.values(), key=lambda h: h.score)

    def _fitted_bases(self, case: RenderCase, mask: np.ndarray, given: Given | None = None) -> dict[str, np.ndarray]:
        b = self._bases(case, given)
        sub = mask[b.flat]
        n, p = b.normal[sub], b.position[sub]
        return {
            "light-position": _lambert(n, _unit(self.fitted_light - p))[:, None],
            "light-directional/world": _lambert(n, self.fitted_direction[None])[:, None],
        }

    def fit_lights(self, images: dict[str, Image], given: Given | None = None) -> None:
        """A fixed world light position and a fixed world direction, found by grid search
        on a fixed sample of the student's one-face pixels."""
        rng = np.random.default_rng(0)
        ps, ns, ys = [], [], []
        for c in self.cases:
            if given is not None and not images[c.id].coverage.any():
                continue
            b = self._bases(c, given)
            at = np.flatnonzero(b.flat)  # image pixel of each one-face pixel
            pos = np.flatnonzero(erode(images[c.id].coverage).ravel()[at])
            if not pos.size:
                continue
            pos = rng.choice(pos, size=min(60, pos.size), replace=False)
            ps.append(b.position[pos])
            ns.append(b.normal[pos])
            ys.append(images[c.id].colour.reshape(-1, 3)[at[pos]].astype(np.float64))
        self.fitted_light, self.fitted_direction = np.zeros(3), np.array([0.0, 0.0, 1.0])
        if not ps:
            return
        p, n, y = np.concatenate(ps), np.concatenate(ns), np.concatenate(ys)

        def sse(shade):  # (K, N) candidate shades -> (K,) residual after the best scale
            num = shade @ y
            den = (shade * shade).sum(1, keepdims=True)
            k = num / np.maximum(den, 1e-12)
            out = np.empty(len(shade))
            for i in range(0, len(shade), 64):  # per candidate, so blocks give the same sums
                out[i : i + 64] = ((y[None] - shade[i : i + 64, :, None] * k[i : i + 64, None, :]) ** 2).sum((1, 2))
            return out

        centre, step, reach = np.zeros(3), 2.0, 4  # [-8, 8]^3 in steps of 2, then finer
        for _ in range(6):
            g = np.arange(-reach, reach + 1) * step
            cand = centre + np.stack(np.meshgrid(g, g, g, indexing="ij"), -1).reshape(-1, 3)
            # (K, N, 3) temporaries in blocks of candidates: the same values, in the CPU's cache
            shade = np.concatenate(
                [
                    np.maximum(_dot(n[None], _unit(cand[i : i + 64, None, :] - p[None])), 0)
                    for i in range(0, len(cand), 64)
                ]
            )
            centre = cand[np.argmin(sse(shade))]
            step, reach = step / 2, 2
        k = np.arange(400) + 0.5
        phi, z = np.pi * (1 + 5**0.5) * k, 1 - 2 * k / 400
        dirs = np.stack([np.sqrt(1 - z * z) * np.cos(phi), np.sqrt(1 - z * z) * np.sin(phi), z], 1)
        self.fitted_light = centre
        self.fitted_direction = dirs[np.argmin(sse(np.maximum(n @ dirs.T, 0).T))]


@dataclass
class _Bases:
    bases: dict[str, list[np.ndarray]]  # hypothesis -> its basis columns at the one-face pixels
    flat: np.ndarray  # (H, W) bool: the one-face pixels (a checkerboard of them)
    position: np.ndarray  # (n, 3) world position at those pixels
    normal: np.ndarray  # (n, 3) unit world normal there


def _summarise(code: str, scores: dict[str, float]) -> Hypothesis:
    worst = max(scores, key=scores.get) if scores else ""
    return Hypothesis(
        code, float(np.mean(list(scores.values()))) if scores else 1.0, worst, scores.get(worst, 0.0), scores=scores
    )


def source_evidence(vertex: ShaderSource | None, binding: Binding) -> dict[str, str]:
    """Facts from the vertex shader's text and active inputs that point at a geometry mistake."""
    facts: dict[str, str] = {}
    active = {r.role.removeprefix("inverse_") for r in binding.roles.values()}
    chosen = {binding.interpretation(n) for n, r in binding.roles.items() if r.role == "matrix"}
    active |= chosen
    if not active & {"projection", "viewprojection", "mvp"}:
        facts["projection-ignored"] = "no projection matrix is used: the uniform is inactive (the compiler removed it)"
    if not active & {"view", "modelview", "viewprojection", "mvp"}:
        facts["view-ignored"] = "no view matrix is used: the uniform is inactive (the compiler removed it)"
    if not active & {"model", "modelview", "mvp"}:
        facts["model-ignored"] = "no model matrix is used: the uniform is inactive (the compiler removed it)"
    if vertex is None:
        return facts
    names = {}
    for inp in binding.inputs:
        role = binding.roles[inp.name].role
        if role in ("model", "view", "projection"):
            names[role] = re.escape(inp.name.split(".")[-1])
    code = re.sub(r"//[^\n]*|/\*.*?\*/", "", vertex.text, flags=re.S)

    def find(pattern: str) -> str | None:
        m = re.search(pattern, code)
        if not m:
            return None
        line = code.count("\n", 0, m.start()) + 1
        return f"{vertex.path}:{line}: {' '.join(m.group(0).split())}"

    if len(names) == 3:
        q = r"(?:\w+\.)?"
        hit = find(rf"\b{q}{names['model']}\s*\*\s*{q}{names['view']}\s*\*\s*{q}{names['projection']}\b")
        if hit:
            facts["matrix-order"] = hit
    hit = find(r"vec4\s*\([^;()]*(?:\([^;()]*\))?[^;()]*\)\s*\*\s*[A-Za-z_]\w*")
    if hit and any(re.search(rf"\*\s*(?:\w+\.)?{n}\b", hit) for n in names.values() or [r"\w+"]):
        facts["matrix-transposed"] = hit
    return facts


def _make(
    catalogue: Catalogue, code: str, evidence: list[str], score: float | None = None, message: str | None = None
) -> Diagnosis:
    entry = catalogue.get(code)
    return Diagnosis(code, message or entry.message, entry.hint, [e for e in evidence if e], score)


def gate_diagnosis(catalogue: Catalogue, errors, rubric: Rubric) -> Diagnosis:
    """The diagnosis of a submission the gate stops: its first gate error's kind is the code."""
    first = next(e for e in errors if e.kind in rubric.gate_codes)
    where = f"{first.file}:{first.line}: " if first.file and first.line else ""
    evidence = [f"{where}{e.message}" for e in errors if e.kind == first.kind][:5]
    return _make(catalogue, first.kind, evidence)


def diagnose(
    diagnoser: Diagnoser, result, binding: Binding, images: dict[str, Image], vertex: ShaderSource | None
) -> tuple[Diagnosis, bool]:
    """The best explanation of a failing submission, and whether it explains it fully."""
    suite = diagnoser.suite
    cat = diagnoser.catalogue
    rubric = diagnoser.rubric
    failing = {c.id: c for c in result.cases if not c.passed}
    geometry = rubric.ids("geometry")
    if any(c.id in geometry and not c.passed for c in result.checks):
        explain = suite.threshold("explain_geometry")
        hyps = diagnoser.geometry(images, binding, vertex, explain)
        best = hyps[0]
        if best.score <= explain or best.detail:
            ev = [best.detail] if best.detail else []
            if best.code == "nothing-drawn":
                ev.append("your images are empty in every case")
            elif best.score <= explain:
                ev.append(
                    f"the harness's render of this mistake matches your silhouettes: mismatch "
                    f"{best.score:.3f} on average, worst {best.worst:.3f} in {best.worst_case}"
                )
            # explained by the source alone: no render figure to report
            return _make(cat, best.code, ev, best.score if best.score <= explain else None), True
        return _make(
            cat,
            "unexplained",
            [f"silhouettes differ in {len(failing)} cases, e.g. " + ", ".join(list(failing)[:4])],
            best.score,
        ), False
    lit = rubric.ids(*LIGHTING_FAMILIES)
    shading_failed = any(c.id in lit and not c.passed for c in result.checks)
    if shading_failed:
        explain = suite.threshold("explain_shading")
        diagnoser.fit_lights(images)
        hyps = diagnoser.lighting(images, suite.threshold("shading_tolerance"))
        correct = next((h for h in hyps if h.code == "correct"), None)
        wrong = [h for h in hyps if h.code != "correct"]
        if wrong and wrong[0].score <= explain and (correct is None or wrong[0].score < correct.score):
            best = wrong[0]
            ev = [
                f"a render with this mistake leaves {best.score:.2%} of pixels unexplained "
                f"(eq. 7 as written: {correct.score:.2%})"
                if correct
                else ""
            ]
            if correct:
                clearest = sorted(correct.scores, key=correct.scores.get, reverse=True)[:3]
                ev.append(
                    "clearest in "
                    + ", ".join(
                        f"{c} ({correct.scores[c]:.0%} of pixels off)" for c in clearest if correct.scores[c] > 0
                    )
                )
            if best.code == "light-position":
                ev.append(
                    "best-fitting fixed light position: "
                    + np.array2string(diagnoser.fitted_light, precision=1, separator=", ")
                )
            found = _make(cat, best.code, ev, best.score)
            found.scale = list(best.scale) if best.scale is not None else None
            return found, True
        best = wrong[0] if wrong else None
        return _make(
            cat,
            "unexplained",
            [
                f"shading differs from eq. (7) in {len(failing)} cases, e.g. {', '.join(list(failing)[:4])}",
                f"closest known mistake: {best.code} ({best.score:.2%} of pixels unexplained)" if best else "",
            ],
            best.score if best else None,
        ), False
    radiometry = next((e for e in result.errors if e.kind == "radiometry"), None)
    if radiometry is not None:
        ratio = np.asarray(result.fitted_scale) / np.asarray(result.expected_scale)
        r = float(np.median(ratio))
        known = {
            "missing 1/pi": np.pi,
            "divided by pi twice": 1 / np.pi,
            "E_L left out": 1 / float(np.mean(np.asarray(result.expected_scale) * np.pi / np.array([0.8, 0.6, 0.4]))),
        }
        what = next((k for k, v in known.items() if abs(r / v - 1) < 0.03), None)
        msg = cat["brightness-scale"].message + (
            f" Your images are {r:.3g} times as bright" + (f": {what}." if what else ".")
        )
        return _make(cat, "brightness-scale", [radiometry.message], abs(r - 1), msg), True
    return _make(cat, "unexplained", ["failing cases: " + ", ".join(list(failing)[:6])]), False
