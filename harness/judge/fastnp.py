"""Plain numpy formulas, written out where numpy's general code is slow for the harness's shapes.

The comparison and the diagnosis work on tens of thousands of pixels with 1 to 3 values each:
numpy's reductions over such a short last axis run an inner loop of length 3 per pixel, and
its general-purpose ``percentile`` and ``lstsq`` do work these inputs do not need (see
benchmarks/README.md, "Changes (1)" and "(3)"). Each function here names the numpy formula it
equals and how exactly; ``tests/test_fastnp.py`` checks every claim against that formula.
Speed-ups quoted are single-call timings on the 2-core benchmark machine (numpy 2.4).
"""

from __future__ import annotations

import numpy as np


def max_columns(x: np.ndarray) -> np.ndarray:
    """``np.max(x, axis=-1)``, exactly (NaN propagates the same way): the maximum across the
    columns of each row, as one ``np.maximum`` per column. About 10x faster for 3 columns
    ((38,000, 3) float64: 0.26 ms against 3.2 ms). Needs at least one column."""
    if x.shape[-1] == 1:
        return x[..., 0].copy()
    out = np.maximum(x[..., 0], x[..., 1])
    for c in range(2, x.shape[-1]):
        np.maximum(out, x[..., c], out=out)
    return out


def column_abs_max(y: np.ndarray) -> np.ndarray:
    """``np.abs(y).max(axis=0)``, the same values (a column of zeros may give -0.0 for 0.0):
    each column's largest magnitude, from its max and min, without the ``abs`` temporary and
    with a long inner loop. About 6x faster on (38,000, 3) float64. Other than a non-empty 2-D
    float array goes to the numpy formula itself."""
    if y.ndim != 2 or not len(y):
        return np.abs(y).max(axis=0)
    return np.array([max(y[:, j].max(), -y[:, j].min()) for j in range(y.shape[1])], dtype=y.dtype)


def percentile(x: np.ndarray, q: float) -> float:
    """``float(np.percentile(x, q))`` (linear interpolation) of a 1-D array, through one
    partition and without numpy's general-purpose steps: 1.7x faster on 10,000 values.

    Equal to within 4 units in the last place of ``x``'s dtype of the larger of the two values
    interpolated (exactly equal at q = 0, q = 100, a single value, ties and wherever the
    interpolated values are equal): numpy rounds the index as ``(n - 1) * (q / 100)``,
    interpolates from the upper value when the fraction is 0.5 or more, and in ``x``'s dtype
    (float32 for the harness's errors); here the index is ``(n - 1) * q / 100`` and the
    interpolation is from the lower value in float64. Empty arrays and arrays with NaN go to
    ``np.percentile`` itself (NaN; an empty array raises its IndexError)."""
    n = x.size
    if n == 0 or np.isnan(x).any():
        return float(np.percentile(x, q))
    h = (n - 1) * q / 100
    lo = int(h)
    if lo + 1 >= n:
        return float(np.partition(x, lo)[lo])
    part = np.partition(x, (lo, lo + 1))
    a, b = float(part[lo]), float(part[lo + 1])
    return a + (b - a) * (h - lo)


def lstsq(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``np.linalg.lstsq(A, y, rcond=None)[0]``, through the normal equations where A is
    narrow (at most 4 columns), tall (more than 4 rows per column) and well conditioned (its
    condition number below 1e4: the normal matrix's eigenvalues within 1e8 of each other), else
    numpy's SVD solver itself (then exactly its result). Where the normal equations are used,
    the coefficients agree with the SVD solution to about cond(A)^2 * 2.2e-16 <= 2.2e-8 of
    their size. About 3.5x faster for A (38,000, 2) and y (38,000, 3)."""
    if A.shape[1] <= 4 and len(A) > 4 * A.shape[1]:
        with np.errstate(over="ignore", invalid="ignore"):  # an overflow falls back below
            AtA = A.T @ A
        if np.isfinite(AtA).all():
            w = np.linalg.eigvalsh(AtA)
            if w[0] > 1e-8 * w[-1] > 0:
                return np.linalg.solve(AtA, A.T @ y)
    return np.linalg.lstsq(A, y, rcond=None)[0]


def dot3(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """``(a * b).sum(-1)`` for 3-vectors (broadcast), exactly: the same products summed in the
    same order, without numpy's reduction over a 3-long last axis (about 2.7x faster on
    (65,536, 3))."""
    out = a[..., 0] * b[..., 0]
    out += a[..., 1] * b[..., 1]
    out += a[..., 2] * b[..., 2]
    return out


def unit3(v: np.ndarray) -> np.ndarray:
    """``v / np.linalg.norm(v, axis=-1, keepdims=True)`` for 3-vectors, exactly where
    ``v . v >= 1e-24`` (``|v| >= 1e-12``); shorter vectors are divided by sqrt(1e-24) instead
    (zero stays zero, not NaN). Its speed is :func:`dot3`'s (about 1.6x faster on (65,536, 3))."""
    return v / np.sqrt(np.maximum(dot3(v, v), 1e-24))[..., None]
