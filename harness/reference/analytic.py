"""Analytic Lambert reference: exact ray casting against the solids, eq. (7), float64.

No rasterizer is involved: for every pixel centre the ray through it is intersected with each
convex solid as an intersection of half-spaces (in object space, through M^-1), and the nearest
entry point is shaded with the point light at the camera.

Each instance is ray-cast only over the pixels it can cover: the bounding box of its projected
corners, grown by two pixels (a convex solid projects inside the hull of its projected corners;
the margin absorbs rounding). Inside the box the arithmetic per pixel is the same as over the
whole image; outside it nothing is hit. The box is not used (the whole image is) when a corner
lies behind the eye (clip w <= 0, where the projection folds over) or the box is degenerate.
The rays and the shading are computed over the union of the instances' boxes only. Measured on
the 40 cases of task3.toml: 5.2 s over whole images, 1.6 s over the boxes, and bit-identical
shade, depth and coverage.
"""

from __future__ import annotations

import numpy as np

from harness.reference.image import RefImage
from harness.scene.solids import solid
from harness.scene.suite import RenderCase
from harness.scene.transforms import normal_matrix


def pixel_rays(case: RenderCase, rows: slice = slice(None), cols: slice = slice(None)) -> tuple[np.ndarray, np.ndarray]:
    """World-space origins and directions of the rays through the pixel centres of ``rows`` x
    ``cols`` (default: every pixel; top row first)."""
    W, H = case.width, case.height
    x = ((np.arange(W) + 0.5) / W * 2 - 1)[cols]
    y = (1 - (np.arange(H) + 0.5) / H * 2)[rows]  # top row first
    X, Y = np.meshgrid(x, y)
    inv = np.linalg.inv(case.projection @ case.view)

    def unproject(z):
        p = np.stack([X, Y, np.full_like(X, z), np.ones_like(X)], axis=-1) @ inv.T
        return p[..., :3] / p[..., 3:]

    near, far = unproject(-1.0), unproject(1.0)
    d = far - near
    return near, d  # point = near + t d, t in [0, 1] spans the frustum


BOX_MARGIN = 2  # pixels around an instance's projected corners


def pixel_box(case: RenderCase, inst) -> tuple[slice, slice]:
    """Rows and columns of the pixel centres the instance can cover: its projected corners'
    bounding box grown by BOX_MARGIN and clipped to the image; the whole image where a
    corner is behind the eye (w <= 0) or the box is degenerate (not finite, or empty)."""
    H, W = case.height, case.width
    whole = (slice(0, H), slice(0, W))
    corners = solid(inst.solid).vertices
    clip = np.concatenate([corners, np.ones((len(corners), 1))], -1) @ (case.projection @ case.view @ inst.model).T
    w = clip[:, 3]
    if not np.all(w > 0):
        return whole
    # pixel (column i, row j) has its centre at ndc x = (i + 0.5) / W * 2 - 1, y = 1 - (j + 0.5) / H * 2
    px = (clip[:, 0] / w + 1) / 2 * W - 0.5
    py = (1 - clip[:, 1] / w) / 2 * H - 0.5
    if not (np.all(np.isfinite(px)) and np.all(np.isfinite(py))):
        return whole
    x0 = max(int(np.floor(px.min())) - BOX_MARGIN, 0)
    x1 = min(int(np.ceil(px.max())) + BOX_MARGIN + 1, W)
    y0 = max(int(np.floor(py.min())) - BOX_MARGIN, 0)
    y1 = min(int(np.ceil(py.max())) + BOX_MARGIN + 1, H)
    if x0 >= x1 or y0 >= y1:
        return whole
    return slice(y0, y1), slice(x0, x1)


def render_analytic(case: RenderCase) -> RefImage:
    H, W = case.height, case.width
    boxes = [pixel_box(case, inst) for inst in case.instances] or [(slice(0, 0), slice(0, 0))]
    # every array below spans the union of the boxes; outside it nothing is hit (background)
    y0, y1 = min(b[0].start for b in boxes), max(b[0].stop for b in boxes)
    x0, x1 = min(b[1].start for b in boxes), max(b[1].stop for b in boxes)
    origin, direction = pixel_rays(case, slice(y0, y1), slice(x0, x1))
    h, w = y1 - y0, x1 - x0
    best_t = np.full((h, w), np.inf)
    best_n = np.zeros((h, w, 3))
    for inst, (rows, cols) in zip(case.instances, boxes):
        s = solid(inst.solid)
        box = (slice(rows.start - y0, rows.stop - y0), slice(cols.start - x0, cols.stop - x0))
        Minv = np.linalg.inv(inst.model)
        o = origin[box] @ Minv[:3, :3].T + Minv[:3, 3]
        d = direction[box] @ Minv[:3, :3].T  # affine: t is the same parameter in both spaces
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
        closer = hit & (t0 < best_t[box])
        n_world = s.plane_normals[enter_face] @ normal_matrix(inst.model).T
        best_t[box] = np.where(closer, t0, best_t[box])
        best_n[box] = np.where(closer[..., None], n_world, best_n[box])
    coverage = np.isfinite(best_t)
    t = np.where(coverage, best_t, 0.0)
    p = origin + t[..., None] * direction
    n = best_n / np.maximum(np.linalg.norm(best_n, axis=-1, keepdims=True), 1e-300)
    light = case.light_position - p
    light /= np.maximum(np.linalg.norm(light, axis=-1, keepdims=True), 1e-300)
    shade = np.where(coverage, np.maximum((n * light).sum(-1), 0.0), 0.0)
    clip = np.concatenate([p, np.ones((h, w, 1))], -1) @ (case.projection @ case.view).T
    depth = np.where(coverage, (clip[..., 2] / clip[..., 3]) * 0.5 + 0.5, 1.0)
    out = RefImage(np.zeros((H, W), np.float32), np.ones((H, W), np.float32), np.zeros((H, W), bool))
    out.shade[y0:y1, x0:x1], out.depth[y0:y1, x0:x1], out.coverage[y0:y1, x0:x1] = shade, depth, coverage
    return out
