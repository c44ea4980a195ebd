"""The five platonic solids: centred at the origin, circumradius 1, CCW outward faces.

Meshes are non-indexed triangle lists with flat per-face normals, the layout a student's
vertex shader is fed. Each solid also keeps its face planes, which the analytic reference
intersects exactly.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

import numpy as np

PHI = (1 + 5**0.5) / 2


@dataclass(frozen=True)
class Solid:
    name: str
    vertices: np.ndarray  # (V, 3) unique corners
    faces: tuple[tuple[int, ...], ...]  # polygons, CCW seen from outside
    positions: np.ndarray  # (3T, 3) float32 triangle list
    normals: np.ndarray  # (3T, 3) float32, flat per face
    plane_normals: np.ndarray  # (F, 3) float64 unit outward normals
    plane_offsets: np.ndarray  # (F,) float64: n . x <= d inside


def _corners(name: str) -> np.ndarray:
    p = PHI
    if name == "tetrahedron":
        v = [(1, 1, 1), (1, -1, -1), (-1, 1, -1), (-1, -1, 1)]
    elif name == "cube":
        v = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
    elif name == "octahedron":
        v = [(1, 0, 0), (-1, 0, 0), (0, 1, 0), (0, -1, 0), (0, 0, 1), (0, 0, -1)]
    elif name == "icosahedron":
        v = []
        for a in (-1, 1):
            for b in (-p, p):
                v += [(0, a, b), (a, b, 0), (b, 0, a)]
    elif name == "dodecahedron":
        v = [(x, y, z) for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]
        for a in (-1 / p, 1 / p):
            for b in (-p, p):
                v += [(0, a, b), (a, b, 0), (b, 0, a)]
    else:
        raise KeyError(f"unknown solid {name!r}; known: {', '.join(SOLID_NAMES)}")
    v = np.array(v, dtype=np.float64)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _faces_of_hull(v: np.ndarray) -> list[tuple[int, ...]]:
    """Faces of a convex polytope: planes through corners with all others behind them."""
    n_v = len(v)
    # every triple (i < j < k) in the order of three nested loops, its plane tested at once
    i, j, k = (a.ravel() for a in np.meshgrid(np.arange(n_v), np.arange(n_v), np.arange(n_v), indexing="ij"))
    pick = (i < j) & (j < k)
    i, j, k = i[pick], j[pick], k[pick]
    n = np.cross(v[j] - v[i], v[k] - v[i])
    ln = np.sqrt((n * n).sum(-1))
    ok = ln >= 1e-9
    i, n, ln = i[ok], n[ok], ln[ok]
    n = n / ln[:, None]
    d = (n * v[i]).sum(-1)
    flip = d < 0
    n[flip], d[flip] = -n[flip], -d[flip]
    s_all = n @ v.T - d[:, None]
    seen: dict[tuple, tuple[int, ...]] = {}
    for t in np.flatnonzero(np.all(s_all <= 1e-9, axis=1)):
        key = tuple(np.round(n[t], 6))
        if key not in seen:
            seen[key] = tuple(int(x) for x in np.nonzero(np.abs(s_all[t]) <= 1e-9)[0])
    faces = []
    for key, idx in seen.items():
        n = np.array(key)
        c = v[list(idx)].mean(axis=0)
        a = v[idx[0]] - c
        b = np.cross(n, a)
        ang = [np.arctan2((v[i] - c) @ b, (v[i] - c) @ a) for i in idx]
        faces.append(tuple(i for _, i in sorted(zip(ang, idx))))  # CCW around outward n
    return faces


@cache
def solid(name: str) -> Solid:
    v = _corners(name)
    faces = _faces_of_hull(v)
    pos, nor, pn, po = [], [], [], []
    for f in faces:
        n = np.cross(v[f[1]] - v[f[0]], v[f[2]] - v[f[0]])
        n /= np.linalg.norm(n)
        pn.append(n)
        po.append(n @ v[f[0]])
        for k in range(1, len(f) - 1):  # fan triangulation keeps CCW order
            pos += [v[f[0]], v[f[k]], v[f[k + 1]]]
            nor += [n, n, n]
    return Solid(
        name=name,
        vertices=v,
        faces=tuple(faces),
        positions=np.array(pos, dtype=np.float32),
        normals=np.array(nor, dtype=np.float32),
        plane_normals=np.array(pn),
        plane_offsets=np.array(po),
    )


SOLID_NAMES = ("tetrahedron", "cube", "octahedron", "dodecahedron", "icosahedron")
