"""Do two references of the same case agree? (analytic ray cast vs pyrender rasterizer)

Both sample pixel centres (pyrender with multisampling off, see :mod:`harness.reference.pyrender_child`),
so away from edges they agree to float32 rounding. At edges a pixel centre within rounding of
an edge (a rasterizer snaps vertices to 1/256 pixel) may land on the other side, so:

* ``coverage``: fraction of the covered pixels (union of both) that one image covers and the
  other does not cover within one pixel (3x3 dilation, both directions). 1-pixel silhouette
  shifts are allowed; a wrong matrix moves or resizes whole silhouettes.
* ``depth``: largest window-depth difference on *smooth interior* pixels: covered in both
  after a 3x3 erosion, and away (3x3) from any face edge or occlusion edge of either image.
  Edges are found from the depth itself: on one planar face window depth is affine in screen
  coordinates, so its second difference is zero up to rounding; a face kink or a depth jump is
  not.
* ``shading``: Khronos-style fuzzy difference on interior pixels (eroded coverage of both):
  per pixel the smallest |a - b| over the other image's 3x3 neighbourhood, both directions,
  maximum over the image. A pixel on the other side of a face edge finds its own face next door.

Informational: ``coverage_pointwise`` (xor fraction), ``shading_pointwise`` (on smooth interior
pixels), ``interior_pixels``, ``smooth_pixels``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from harness.judge.compare import PreparedReference, dilate, fuzzy_at
from harness.reference.image import RefImage

METRICS = ("coverage", "depth", "shading")
THRESHOLD_KEYS = {"coverage": "xref_coverage", "depth": "xref_depth", "shading": "xref_shading"}
# Second difference of window depth above which a pixel is on a face or occlusion edge.
# Rounding noise: float32 depth near 1 has a 6e-8 step (pyrender's 24-bit depth buffer the same),
# so a planar face's second difference is below 4 steps = 2.4e-7. Face kinks in the suite are
# above 1e-5 (the flattest: loose-planes, n = 0.05 crowds depth towards 1).
EDGE_SECOND_DIFFERENCE = 2e-6


def _edges(depth: np.ndarray, coverage: np.ndarray) -> np.ndarray:
    """Pixels where the depth is not locally affine (face kinks, occlusion edges, silhouettes)."""
    d = np.where(coverage, depth.astype(np.float64), 1.0)
    e = np.zeros(d.shape, bool)
    d2x = np.abs(d[:, :-2] - 2 * d[:, 1:-1] + d[:, 2:]) > EDGE_SECOND_DIFFERENCE
    d2y = np.abs(d[:-2, :] - 2 * d[1:-1, :] + d[2:, :]) > EDGE_SECOND_DIFFERENCE
    e[:, 1:-1] |= d2x
    e[1:-1, :] |= d2y
    return e


def compare_references(a: PreparedReference | RefImage, b: PreparedReference | RefImage) -> dict[str, float]:
    """The metrics above of two references of one case. Pass them prepared where they are kept
    (a :class:`~harness.judge.compare.PreparedReferences`): a plain one is prepared here and
    the preparation dropped."""
    pa, pb = PreparedReference.of(a), PreparedReference.of(b)  # eroded/dilated coverage, 3x3 ranges
    a, b = pa.image, pb.image
    if a.shade.shape != b.shade.shape:
        raise ValueError(f"references differ in size: {a.shade.shape} vs {b.shade.shape}")
    ca, cb = a.coverage.astype(bool), b.coverage.astype(bool)
    union = int(np.count_nonzero(ca | cb))
    beyond = (ca & pb.dilated_not) | (cb & pa.dilated_not)
    interior = pa.eroded & pb.eroded
    smooth = interior & ~dilate(_edges(a.depth, ca) | _edges(b.depth, cb))
    inner, flat = np.flatnonzero(interior), np.flatnonzero(smooth)
    rows, cols = np.divmod(inner, ca.shape[1])
    # the fuzzy difference (float32) of the shades at interior pixels
    fuzzy = fuzzy_at(*pa.shade.at(rows, cols)[:, 0], *pb.shade.at(rows, cols)[:, 0])

    def at(x, idx):
        return np.asarray(x).ravel()[idx]

    def worst(x):
        return float(x.max()) if x.size else 0.0

    def f64(x, idx):
        return at(x, idx).astype(np.float64)

    return {
        "coverage": float(np.count_nonzero(beyond)) / max(union, 1),
        "depth": worst(np.abs(f64(a.depth, flat) - f64(b.depth, flat))),
        "shading": worst(fuzzy),
        "coverage_pointwise": float(np.count_nonzero(ca ^ cb)) / max(union, 1),
        "shading_pointwise": worst(np.abs(f64(a.shade, flat) - f64(b.shade, flat))),
        "interior_pixels": float(inner.size),
        "smooth_pixels": float(flat.size),
    }


def _value(t) -> float:
    return float(getattr(t, "value", t))


def references_agree(metrics: Mapping[str, float], thresholds: Mapping) -> list[str]:
    """Failures in words (empty: the references agree). ``thresholds`` maps either the metric
    names (coverage, depth, shading) or the suite keys (xref_coverage, ...) to floats or to
    :class:`harness.scene.suite.Threshold`; a suite's ``thresholds`` dict works as it is."""
    out = []
    for m in METRICS:
        key = THRESHOLD_KEYS[m]
        if key in thresholds:
            limit = _value(thresholds[key])
        elif m in thresholds:
            limit = _value(thresholds[m])
        else:
            raise KeyError(f"no threshold {key!r} for the reference cross-check")
        v = float(metrics[m])
        if not v <= limit:  # NaN fails too
            what = {
                "coverage": "of covered pixels differ by more than one pixel",
                "depth": "largest window-depth difference on interior pixels",
                "shading": "largest shade difference on interior pixels (3x3 fuzzy)",
            }[m]
            shown = f"{v:.2%}" if m == "coverage" else f"{v:.3g}"
            out.append(
                f"references disagree: {m} {shown} {what}, allowed "
                f"{f'{limit:.2%}' if m == 'coverage' else f'{limit:.3g}'}"
            )
    return out


def disagreements(
    refs_a: Mapping[str, PreparedReference | RefImage],
    refs_b: Mapping[str, PreparedReference | RefImage],
    thresholds: Mapping,
) -> dict[str, list[str]]:
    """Cases (by id) whose two references disagree, with the failures in words; a case in
    this dict is a harness error, not a student's failure. About 5 ms per 256x256 case."""
    out = {}
    for cid, a in refs_a.items():
        if cid in refs_b:
            problems = references_agree(compare_references(a, refs_b[cid]), thresholds)
            if problems:
                out[cid] = problems
    return out
