"""The assignment's matrices (eqs. 3-6, sec. 3.1.3) as pure numpy functions.

All matrices are row-major numpy float64 arrays acting on column vectors (``M @ p``),
exactly as written in the assignment. GL wants column-major data, so the GL layer
uploads ``M.T`` (see :func:`gl_bytes`), or the raw rows where a uniform is ``row_major``.
"""

from __future__ import annotations

import math

import numpy as np


class DegenerateCamera(ValueError):
    """A camera or projection whose matrix would be singular or full of NaNs."""


def perspective(fov_y_deg: float, aspect: float, near: float, far: float) -> np.ndarray:
    """Projection matrix P of eq. (4) from the vertical field of view beta in degrees."""
    if not (math.isfinite(aspect) and aspect > 0):
        raise DegenerateCamera(f"aspect ratio must be positive, got {aspect} (zero-size viewport?)")
    if not near > 0:
        raise DegenerateCamera(f"near plane must be > 0, got {near}")
    if not far > near:
        raise DegenerateCamera(f"far plane must be beyond near plane, got near={near} far={far}")
    if not 0 < fov_y_deg < 180:
        raise DegenerateCamera(f"field of view must be in (0, 180) degrees, got {fov_y_deg}")
    t = math.tan(math.radians(fov_y_deg) / 2)
    return np.array(
        [
            [1 / (aspect * t), 0, 0, 0],
            [0, 1 / t, 0, 0],
            [0, 0, -(far + near) / (far - near), -2 * far * near / (far - near)],
            [0, 0, -1, 0],
        ],
        dtype=np.float64,
    )


def aspect_ratio(width: int, height: int) -> float:
    """Eq. (3), in floating point (the assignment warns about integer division)."""
    if width <= 0 or height <= 0:
        raise DegenerateCamera(f"viewport must have positive size, got {width}x{height}")
    return float(width) / float(height)


def look_at(eye, target, up) -> np.ndarray:
    """View matrix V of eqs. (5)-(6)."""
    eye, target, up = (np.asarray(v, dtype=np.float64) for v in (eye, target, up))
    d = eye - target
    n = np.linalg.norm(d)
    if n < 1e-12:
        raise DegenerateCamera("camera position equals the look-at point")
    w = d / n
    c = _cross(up, w)
    cn = np.linalg.norm(c)
    if cn < 1e-9 * max(1.0, np.linalg.norm(up)):
        raise DegenerateCamera("up vector is collinear with the viewing direction (eq. 5 degenerates)")
    u = c / cn
    v = _cross(w, u)
    V = np.eye(4)
    V[0, :3], V[1, :3], V[2, :3] = u, v, w
    V[:3, 3] = [-eye @ u, -eye @ v, -eye @ w]
    return V


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """np.cross of two 3-vectors, the same products and differences without its general
    machinery (ten times slower for one pair; a suite's load computes a hundred)."""
    a0, a1, a2 = a.tolist()
    b0, b1, b2 = b.tolist()
    return np.array([a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0])


def translate(tx: float, ty: float, tz: float) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = [tx, ty, tz]
    return T


def scale(sx: float, sy: float | None = None, sz: float | None = None) -> np.ndarray:
    sy = sx if sy is None else sy
    sz = sx if sz is None else sz
    return np.diag([sx, sy, sz, 1.0])


def _rot(axis: int, angle_rad: float) -> np.ndarray:
    c, s = math.cos(angle_rad), math.sin(angle_rad)
    i, j = [(1, 2), (2, 0), (0, 1)][axis]
    R = np.eye(4)
    R[i, i], R[i, j], R[j, i], R[j, j] = c, -s, s, c
    return R


def rotate_x(angle_rad: float) -> np.ndarray:
    return _rot(0, angle_rad)


def rotate_y(angle_rad: float) -> np.ndarray:
    """R_y of sec. 3.1.3: [[c,0,s],[0,1,0],[-s,0,c]]."""
    return _rot(1, angle_rad)


def rotate_z(angle_rad: float) -> np.ndarray:
    return _rot(2, angle_rad)


def normal_matrix(M: np.ndarray) -> np.ndarray:
    """Upper 3x3 of the inverse transpose of M (sec. 3.1.3, transforming surface normals)."""
    return np.linalg.inv(np.asarray(M, dtype=np.float64)[:3, :3]).T


def gl_bytes(M: np.ndarray, row_major: bool = False, dtype=np.float32) -> bytes:
    """Bytes of M as GL reads a uniform: column-major unless the uniform is row_major."""
    M = np.asarray(M, dtype=dtype)
    return (M if row_major else M.T).tobytes()
