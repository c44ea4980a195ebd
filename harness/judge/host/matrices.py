"""The student's P and V taken apart and rebuilt by the assignment's eqs. (3)-(6): pure numpy.

Matrices here are row-major numpy arrays acting on column vectors (``M @ p``), as the assignment
writes them and as :mod:`harness.scene.transforms` builds them. What GLSL sees of a ``mat4``
(glGetUniformfv: 16 floats, column-major) becomes one by :func:`glsl_matrix`.

The tolerances are in ``reference_scenes/host.toml`` (their measured reasons beside them); the
functions take them as arguments, so this module reads no file.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from harness.scene import transforms

# ------------------------------------------------------------------ what GLSL sees


def glsl_matrix(value: tuple[float, ...] | np.ndarray, n: int = 4) -> np.ndarray:
    """The n x n matrix GLSL sees, from glGetUniformfv's column-major values (m[col][row])."""
    v = np.asarray(value, dtype=np.float64)[: n * n]
    return v.reshape(n, n).T.copy()


def uploaded_matrix(value: tuple[float, ...], transpose: bool, n: int = 4) -> np.ndarray:
    """What glUniformMatrix*fv(..., transpose, value) makes GLSL see."""
    v = np.asarray(value, dtype=np.float64)[: n * n].reshape(n, n)
    return v.copy() if transpose else v.T.copy()


# ------------------------------------------------------------------ orientation


def _is_affine(m: np.ndarray, tol: float) -> bool:
    """Bottom row [0 0 0 1] (a model or view matrix as eqs. (5)-(6) and sec. 3.1.3 write them)."""
    return bool(np.all(np.abs(m[3] - [0, 0, 0, 1]) <= tol))


def _has_translation(m: np.ndarray, tol: float) -> bool:
    return bool(np.any(np.abs(m[:3, 3]) > tol))


def orientation(g: np.ndarray, kind: str, tol: float) -> str:
    """Whether GLSL sees the matrix the math library means ("right"), its transpose
    ("transposed"), or cannot tell ("unknown": a pure rotation is its own inverse's transpose).

    ``kind``: "projection" (eq. 4: the -1 of the w row sits at [3, 2]), "affine" (model, view,
    model-view: bottom row [0 0 0 1], translation in the last column) or "projective" (P V or
    P V M: the w row is minus the camera's w axis, a unit vector)."""
    if not np.all(np.isfinite(g)):
        return "unknown"
    if kind == "projection":
        at_w, at_z = abs(abs(g[3, 2]) - 1) <= tol, abs(abs(g[2, 3]) - 1) <= tol
        zeros_right = abs(g[3, 3]) <= tol and np.all(np.abs(g[3, :2]) <= tol)
        zeros_transposed = abs(g[3, 3]) <= tol and np.all(np.abs(g[:2, 3]) <= tol)
        if at_w and zeros_right and not (at_z and zeros_transposed):
            return "right"
        if at_z and zeros_transposed and not (at_w and zeros_right):
            return "transposed"
        return "unknown"
    if kind == "affine":
        right = _is_affine(g, tol) and _has_translation(g, tol)
        transposed = _is_affine(g.T, tol) and _has_translation(g.T, tol)
        if right != transposed:
            return "right" if right else "transposed"
        return "unknown"
    # projective: the split by eq. (4)'s shape fits one orientation only
    a, b = split_projection(g), split_projection(g.T)
    ra = a.residual if a is not None else math.inf
    rb = b.residual if b is not None else math.inf
    if ra <= tol < rb:
        return "right"
    if rb <= tol < ra:
        return "transposed"
    return "unknown"


# ------------------------------------------------------------------ P, eq. (4)


@dataclass(frozen=True)
class Projection:
    """What P of eq. (4) says: the field of view beta (radians), the aspect a (eq. 3), the near
    and far planes; ``shape_error`` is the largest entry eq. (4) wants zero (relative to P's
    largest entry), ``signs`` the entries whose sign is not eq. (4)'s."""

    matrix: np.ndarray
    fov: float
    aspect: float
    near: float
    far: float
    shape_error: float
    signs: tuple[str, ...] = ()

    def to_json(self) -> dict:
        return {
            "fov_deg": number(math.degrees(self.fov)),
            "aspect": number(self.aspect),
            "near": number(self.near),
            "far": number(self.far),
            "wrong_signs": list(self.signs),
        }


_P_ENTRIES = ((0, 0), (1, 1), (2, 2), (2, 3), (3, 2))
# eq. (4)'s sign of each non-zero entry, and how a message names it
P_SIGNS = {
    (0, 0): (1, "P[0][0] = 1 / (a tan(beta/2))"),
    (1, 1): (1, "P[1][1] = 1 / tan(beta/2)"),
    (2, 2): (-1, "P[2][2] = -(z_f + z_n) / (z_f - z_n)"),
    (2, 3): (-1, "P[2][3] = -2 z_f z_n / (z_f - z_n)"),
    (3, 2): (-1, "P[3][2] = -1"),
}


def number(x: float) -> float | None:
    return round(float(x), 6) if math.isfinite(x) else None


def recover_projection(p: np.ndarray) -> Projection:
    """fov, aspect, near and far read from P by eq. (4), each from its entry's magnitude (a
    wrong sign is listed in ``signs``, not folded into the values)."""
    p = np.asarray(p, dtype=np.float64)
    with np.errstate(all="ignore"):
        scale = float(np.max(np.abs(p))) if np.all(np.isfinite(p)) else math.inf
        mask = np.ones((4, 4), bool)
        for ij in _P_ENTRIES:
            mask[ij] = False
        shape = float(np.max(np.abs(p[mask])) / scale) if math.isfinite(scale) and scale > 0 else math.inf
        w = abs(p[3, 2]) or math.nan
        sx, sy, a, b = abs(p[0, 0]) / w, abs(p[1, 1]) / w, -abs(p[2, 2]) / w, -abs(p[2, 3]) / w
        fov = 2 * math.atan(1 / sy) if sy > 0 and math.isfinite(sy) else math.nan
        aspect = sy / sx if sx > 0 else math.inf
        near = b / (a - 1) if a != 1 else math.nan
        far = b / (a + 1) if a != -1 else math.inf
    signs = tuple(what for ij, (sign, what) in P_SIGNS.items() if p[ij] * sign < 0)
    return Projection(p, fov, aspect, near, far, shape, signs)


def rebuild_projection(pr: Projection, aspect: float) -> np.ndarray | None:
    """Eq. (4) from P's own fov, near and far with the viewport's aspect (eq. 3); None where
    they make no projection (transforms.DegenerateCamera)."""
    try:
        return transforms.perspective(math.degrees(pr.fov), aspect, pr.near, pr.far)
    except (transforms.DegenerateCamera, ValueError, OverflowError):
        return None


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest entry of |a - b| relative to b's largest entry (inf where either is not finite)."""
    with np.errstate(all="ignore"):
        d = float(np.max(np.abs(np.asarray(a, float) - np.asarray(b, float))) / max(float(np.max(np.abs(b))), 1e-30))
    return d if math.isfinite(d) else math.inf


def degrees_as_radians(p11: float, tol: float) -> float | None:
    """The field of view in degrees a student passed where eq. (4) takes radians, if P[1][1] is
    1 / tan(d / 2) for a whole or half degree d in [1, 179] read as radians, else None."""
    if not math.isfinite(p11) or p11 == 0:
        return None
    t = 1 / p11
    for d in np.arange(1.0, 179.5, 0.5):
        if abs(math.tan(d / 2) - t) <= tol * max(1.0, abs(t)):
            return float(d)
    return None


def nice_degrees(fov: float, tol_deg: float) -> bool:
    """A field of view that is a whole or half degree (as students write them: 45, 60, 67.5)."""
    d = math.degrees(fov) * 2
    return math.isfinite(d) and abs(d - round(d)) <= tol_deg * 2


def integer_aspect(aspect: float, width: int, height: int, tol: float) -> bool:
    """Eq. (3) computed in integers: the aspect is floor(w / h) where w / h is not whole."""
    if width <= 0 or height <= 0 or width % height == 0:
        return False
    whole = width // height
    if whole == 0:
        return not math.isfinite(aspect) or aspect == 0
    return abs(aspect - whole) <= tol * whole


# ------------------------------------------------------------------ V, eqs. (5)-(6)


@dataclass(frozen=True)
class View:
    """What V says: its rows u, v, w (eq. 6), their lengths and how far from orthogonal they
    are, det R, and the camera position -R^T t."""

    matrix: np.ndarray
    row_norms: tuple[float, float, float]
    orthogonality: float  # largest |<r_i, r_j>| / (|r_i| |r_j|), i != j
    det: float
    camera: np.ndarray
    affine_error: float  # largest deviation of the bottom row from [0 0 0 1]

    @property
    def u(self) -> np.ndarray:
        return self.matrix[0, :3]

    @property
    def v(self) -> np.ndarray:
        return self.matrix[1, :3]

    @property
    def w(self) -> np.ndarray:
        return self.matrix[2, :3]

    def to_json(self) -> dict:
        return {
            "camera": [number(x) for x in self.camera],
            "row_lengths": [number(x) for x in self.row_norms],
            "orthogonality": number(self.orthogonality),
            "det": number(self.det),
        }


def recover_view(v: np.ndarray) -> View:
    v = np.asarray(v, dtype=np.float64)
    r, t = v[:3, :3], v[:3, 3]
    norms = np.linalg.norm(r, axis=1)
    with np.errstate(all="ignore"):
        unit = r / np.where(norms > 0, norms, 1)[:, None]
        gram = unit @ unit.T
        ortho = float(np.max(np.abs(gram - np.diag(np.diag(gram)))))
        det = float(np.linalg.det(unit)) if np.all(np.isfinite(unit)) else math.nan
        # -R^T t where R is orthonormal; rows scaled by their length (an unnormalized w) are
        # undone first: eq. (6)'s translation is -<p_camera, row>
        camera = -(unit.T @ (t / np.where(norms > 0, norms, 1))) if np.all(np.isfinite(unit)) else np.full(3, np.nan)
    affine = float(np.max(np.abs(v[3] - [0, 0, 0, 1])))
    return View(v, tuple(float(n) for n in norms), ortho, det, camera, affine)


def rebuild_view(view: View, look_at: np.ndarray, up: np.ndarray) -> np.ndarray | None:
    """Eqs. (5)-(6) from the camera position V says, a look-at point and an up vector."""
    try:
        return transforms.look_at(view.camera, look_at, up)
    except (transforms.DegenerateCamera, ValueError):
        return None


def upright_axis(w: np.ndarray) -> np.ndarray:
    """The up vector a camera looking along -w is taken to have: world +y, the framework's up,
    unless it looks (almost) straight up or down, then +z."""
    return np.array([0.0, 0.0, 1.0]) if abs(w[1]) > 0.99 * max(np.linalg.norm(w), 1e-30) else np.array([0.0, 1.0, 0.0])


# ------------------------------------------------------------------ P V split


@dataclass(frozen=True)
class Split:
    """P and V from their product P V (or P V M for a model matrix that is a similarity), by
    eq. (4)'s shape: row 3 of P V is -w, rows 0 and 1 are u and v scaled by P's entries."""

    projection: np.ndarray
    view: np.ndarray
    residual: float  # how far the rebuilt P V is from the product, relative
    scale: float  # the uniform scale folded into V (1 for P V)


def split_projection(pv: np.ndarray) -> Split | None:
    pv = np.asarray(pv, dtype=np.float64)
    if not np.all(np.isfinite(pv)):
        return None
    w = -pv[3]
    s = float(np.linalg.norm(w[:3]))
    if s < 1e-12:
        return None
    w = w / s
    rows = pv / s
    sx, sy = float(np.linalg.norm(rows[0, :3])), float(np.linalg.norm(rows[1, :3]))
    if sx < 1e-12 or sy < 1e-12:
        return None
    u, v = rows[0] / sx, rows[1] / sy
    a = float(rows[2, :3] @ w[:3])
    b = float(rows[2, 3] - a * w[3])
    view = np.vstack([u, v, w, [0, 0, 0, 1]])
    proj = np.array([[sx, 0, 0, 0], [0, sy, 0, 0], [0, 0, a, b], [0, 0, -1, 0]], dtype=np.float64)
    return Split(proj, view, relative_difference(proj @ view, rows), s)


@dataclass
class CameraReading:
    """P and V as the judge reads them from one draw's uniforms, and how it got them."""

    projection: np.ndarray | None = None
    view: np.ndarray | None = None
    model: np.ndarray | None = None
    clip: np.ndarray | None = None  # the matrix from object to clip space, P V M
    how: str = ""
    notes: list[str] = field(default_factory=list)


def read_camera(mats: dict[str, np.ndarray]) -> CameraReading:
    """P, V, M and P V M from whichever of model, view, projection, modelview, viewprojection
    and mvp a shader takes (roles as :mod:`harness.program.binding` names them)."""
    m, v, p = mats.get("model"), mats.get("view"), mats.get("projection")
    mv, vp, mvp = mats.get("modelview"), mats.get("viewprojection"), mats.get("mvp")
    out = CameraReading(model=m)

    def inv(x):
        try:
            return np.linalg.inv(x)
        except np.linalg.LinAlgError:
            return None

    if p is not None and v is not None:
        out.projection, out.view, out.how = p, v, "projection and view"
    elif p is not None and mv is not None and m is not None and inv(m) is not None:
        out.projection, out.view, out.how = p, mv @ inv(m), "projection, and view = (modelview) M^-1"
    elif p is not None and mv is not None:
        out.projection, out.how = p, "projection (the view is inside modelview)"
    elif vp is not None:
        s = split_projection(vp)
        if s is not None:
            out.projection, out.view, out.how = s.projection, s.view, "split of viewprojection by eq. (4)'s shape"
    elif mvp is not None:
        pv = mvp @ inv(m) if m is not None and inv(m) is not None else mvp
        s = split_projection(pv)
        if s is not None:
            out.projection, out.how = s.projection, "split of mvp by eq. (4)'s shape"
            if m is not None:
                out.view = s.view
            else:
                out.notes.append("the view is read with the model matrix inside it (the shader takes only mvp)")
    if out.projection is not None and out.view is not None and m is not None:
        out.clip = out.projection @ out.view @ m
    elif mvp is not None:
        out.clip = mvp
    elif p is not None and mv is not None:
        out.clip = p @ mv
    elif vp is not None and m is not None:
        out.clip = vp @ m
    return out
