"""Analytic Lambert reference: exact ray casting against the solids, eq. (7), float64.

No rasterizer is involved: for every pixel centre the ray through it is intersected with each
convex solid as an intersection of half-spaces (in object space, through M^-1), and the nearest
entry point is shaded with the point light at the camera.
"""

from __future__ import annotations

import numpy as np

from harness.reference.image import RefImage
from harness.scene.solids import solid
from harness.scene.suite import RenderCase
from harness.scene.transforms import normal_matrix


def pixel_rays(case: RenderCase) -> tuple[np.ndarray, np.ndarray]:
    """World-space origins and directions of the rays through every pixel centre (top-down)."""
    W, H = case.width, case.height
    x = (np.arange(W) + 0.5) / W * 2 - 1
    y = 1 - (np.arange(H) + 0.5) / H * 2  # top row first
    X, Y = np.meshgrid(x, y)
    inv = np.linalg.inv(case.projection @ case.view)

    def unproject(z):
        p = np.stack([X, Y, np.full_like(X, z), np.ones_like(X)], axis=-1) @ inv.T
        return p[..., :3] / p[..., 3:]

    near, far = unproject(-1.0), unproject(1.0)
    d = far - near
    return near, d  # point = near + t d, t in [0, 1] spans the frustum


def render_analytic(case: RenderCase) -> RefImage:
    origin, direction = pixel_rays(case)
    H, W = case.height, case.width
    best_t = np.full((H, W), np.inf)
    best_n = np.zeros((H, W, 3))
    for inst in case.instances:
        s = solid(inst.solid)
        Minv = np.linalg.inv(inst.model)
        o = origin @ Minv[:3, :3].T + Minv[:3, 3]
        d = direction @ Minv[:3, :3].T  # affine: t is the same parameter in both spaces
        num = s.plane_offsets[None, None, :] - o @ s.plane_normals.T  # d_f - n.o
        den = d @ s.plane_normals.T  # n.d
        with np.errstate(divide="ignore", invalid="ignore"):
            t = num / den
        entering = den < 0
        t_in = np.where(entering, t, -np.inf)
        t_out = np.where(den > 0, t, np.inf)
        # rays parallel to a face plane and outside it miss
        outside_parallel = np.any((den == 0) & (num < 0), axis=-1)
        enter_face = np.argmax(t_in, axis=-1)
        t0 = np.take_along_axis(t_in, enter_face[..., None], -1)[..., 0]
        t1 = t_out.min(axis=-1)
        hit = (t0 <= t1) & (t0 >= 0) & (t0 <= 1) & ~outside_parallel
        closer = hit & (t0 < best_t)
        n_world = s.plane_normals[enter_face] @ normal_matrix(inst.model).T
        best_t = np.where(closer, t0, best_t)
        best_n = np.where(closer[..., None], n_world, best_n)
    coverage = np.isfinite(best_t)
    t = np.where(coverage, best_t, 0.0)
    p = origin + t[..., None] * direction
    n = best_n / np.maximum(np.linalg.norm(best_n, axis=-1, keepdims=True), 1e-300)
    light = case.light_position - p
    light /= np.maximum(np.linalg.norm(light, axis=-1, keepdims=True), 1e-300)
    shade = np.where(coverage, np.maximum((n * light).sum(-1), 0.0), 0.0)
    clip = np.concatenate([p, np.ones((H, W, 1))], -1) @ (case.projection @ case.view).T
    depth = np.where(coverage, (clip[..., 2] / clip[..., 3]) * 0.5 + 0.5, 1.0)
    return RefImage(shade.astype(np.float32), depth.astype(np.float32), coverage)
