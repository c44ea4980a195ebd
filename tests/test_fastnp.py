"""Each helper of harness.judge.fastnp equals the plain numpy formula its docstring names, on
random inputs and on the edge cases (one column, ties, zeros, NaN, empty where allowed)."""

from __future__ import annotations

import numpy as np
import pytest

from harness.judge import fastnp

RNG = np.random.default_rng(20261215)
EPS64 = np.finfo(np.float64).eps


def _arrays(last: int) -> list[np.ndarray]:
    """Random, tied, zero, negative and one-row arrays ending in an axis of ``last``."""
    return [
        RNG.standard_normal((1000, last)),
        RNG.standard_normal((1000, last)).astype(np.float32),
        RNG.standard_normal((4, 5, last)),
        RNG.integers(-2, 3, (500, last)).astype(np.float64),  # many ties
        np.zeros((10, last)),
        -np.ones((7, last)),
        RNG.standard_normal((1, last)),
        np.zeros((0, last)),
        np.asfortranarray(RNG.standard_normal((300, last))),  # strided columns
        RNG.standard_normal((last, 200)).T,
    ]  # a transposed view, as the comparison's planes


@pytest.mark.parametrize("last", [1, 2, 3, 5])
def test_max_columns_is_np_max_over_the_last_axis(last):
    for x in _arrays(last):
        got = fastnp.max_columns(x)
        assert got.dtype == x.dtype and got.shape == x.shape[:-1]
        np.testing.assert_array_equal(got, np.max(x, axis=-1))


def test_max_columns_propagates_nan_as_np_max():
    x = RNG.standard_normal((50, 3))
    x[3, 0] = x[7, 2] = x[9, 1] = np.nan
    np.testing.assert_array_equal(fastnp.max_columns(x), np.max(x, axis=-1))  # NaN == NaN here


def test_max_columns_returns_a_copy_for_one_column():
    x = RNG.standard_normal((5, 1))
    fastnp.max_columns(x)[:] = 7.0
    assert not (x == 7.0).any()


@pytest.mark.parametrize("last", [1, 2, 3, 5])
def test_column_abs_max_is_np_abs_max_over_axis_0(last):
    for x in _arrays(last):
        x = x.reshape(-1, last)
        if not len(x):  # no rows: see the edge cases
            continue
        got = fastnp.column_abs_max(x)
        assert got.dtype == x.dtype and got.shape == (last,)
        np.testing.assert_array_equal(got, np.abs(x).max(axis=0))


def test_column_abs_max_edge_cases():
    with pytest.raises(ValueError):  # no rows: numpy's formula itself, which raises
        fastnp.column_abs_max(np.zeros((0, 3)))
    v = RNG.standard_normal(40)  # 1-D: numpy's formula, a scalar
    assert fastnp.column_abs_max(v) == np.abs(v).max(axis=0)
    z = np.array([[-0.0, 0.0], [-0.0, -0.0]])  # zeros of either sign: the same value (0 == -0)
    np.testing.assert_array_equal(fastnp.column_abs_max(z), np.abs(z).max(axis=0))
    x = RNG.standard_normal((20, 3))
    x[4, 1] = np.nan
    np.testing.assert_array_equal(fastnp.column_abs_max(x), np.abs(x).max(axis=0))


def _percentile_tolerance(x: np.ndarray, q: float) -> float:
    """The docstring's bound: 4 ulp (x's dtype) of the larger interpolated value, plus the
    index's rounding, 2 n eps64 of the gap between the two values."""
    n = x.size
    s = np.sort(x).astype(np.float64)
    lo = int((n - 1) * q / 100)
    a, b = s[lo], s[min(lo + 1, n - 1)]
    return 4 * np.finfo(x.dtype).eps * max(abs(a), abs(b)) + 2 * n * EPS64 * (b - a)


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_percentile_is_np_percentile_within_its_rounding(dtype):
    worst = 0.0
    for _ in range(100):  # random sizes and scales; 100 draws take 0.25 s
        n = int(RNG.integers(2, 5000))
        x = (RNG.standard_normal(n) * 10.0 ** RNG.integers(-3, 4)).astype(dtype)
        for q in (RNG.uniform(0, 100), 1, 25, 50, 95, 99, 99.9):
            got, want = fastnp.percentile(x, q), float(np.percentile(x, q))
            assert isinstance(got, float)
            tol = _percentile_tolerance(x, q)
            assert abs(got - want) <= tol, (n, q, got, want, tol)
            worst = max(worst, abs(got - want) / tol if tol else 0.0)
    assert worst < 1


@pytest.mark.parametrize("dtype", [np.float32, np.float64])
def test_percentile_exact_cases(dtype):
    x = RNG.standard_normal(999).astype(dtype)
    for q in (0, 100):  # the end values: no interpolation
        assert fastnp.percentile(x, q) == float(np.percentile(x, q))
    for n in (1, 2, 3):
        y = RNG.standard_normal(n).astype(dtype)
        for q in (0, 50, 99, 100):
            assert abs(fastnp.percentile(y, q) - float(np.percentile(y, q))) <= _percentile_tolerance(y, q)
    ties = np.repeat(RNG.standard_normal(5), 40).astype(dtype)  # interpolating between equal values
    for q in (10, 50, 99):
        assert fastnp.percentile(ties, q) == float(np.percentile(ties, q))
    assert fastnp.percentile(np.full(7, 3.5, dtype), 99) == 3.5
    assert fastnp.percentile(np.zeros(100, dtype), 50) == 0.0


def test_percentile_leaves_its_input_alone_and_defers_nan_and_empty_to_numpy():
    x = RNG.standard_normal(100)
    before = x.copy()
    fastnp.percentile(x, 99)
    np.testing.assert_array_equal(x, before)
    x[10] = np.nan
    assert np.isnan(fastnp.percentile(x, 50)) and np.isnan(np.percentile(x, 50))
    with pytest.raises(IndexError):  # numpy's own error for an empty array
        np.percentile(np.zeros(0), 50)
    with pytest.raises(IndexError):
        fastnp.percentile(np.zeros(0), 50)


def _svd(A, y):
    return np.linalg.lstsq(A, y, rcond=None)[0]


def _fast_only(monkeypatch, A, y):
    """fastnp.lstsq(A, y), failing if it fell back to the SVD solver."""

    def svd_called(*args, **kwargs):
        raise AssertionError("took numpy's SVD solver")

    with monkeypatch.context() as m:
        m.setattr(np.linalg, "lstsq", svd_called)
        return fastnp.lstsq(A, y)


@pytest.mark.parametrize("k", [1, 2, 3, 4])
@pytest.mark.parametrize("ycols", [None, 1, 3])
def test_lstsq_agrees_with_numpy_where_well_conditioned(k, ycols, monkeypatch):
    for _ in range(20):
        n = int(RNG.integers(4 * k + 1, 5000))
        A = RNG.random((n, k)) + np.eye(n, k)
        y = RNG.standard_normal(n if ycols is None else (n, ycols)) + A @ RNG.standard_normal(
            k if ycols is None else (k, ycols)
        )
        got, want = _fast_only(monkeypatch, A, y), _svd(A, y)
        assert got.shape == want.shape
        # the normal equations lose about cond(A)^2 eps of the solution's size (the docstring's
        # bound), besides a few ulp of summation order over the n rows either way
        cond = np.linalg.cond(A)
        assert np.abs(got - want).max() <= (8 * cond**2 + 64) * EPS64 * max(np.abs(want).max(), 1.0)


def test_lstsq_near_its_conditioning_limit(monkeypatch):
    """cond(A) = 5e3 (just inside the fast path's 1e4): the normal equations' error bound
    cond^2 eps = 5.5e-9 of the solution holds."""
    n = 3000
    U, _ = np.linalg.qr(RNG.standard_normal((n, 2)))
    A = U @ np.diag([1.0, 2e-4])  # singular values 1 and 2e-4
    y = A @ np.array([1.0, 3.0]) + 1e-6 * RNG.standard_normal(n)
    got, want = _fast_only(monkeypatch, A, y), _svd(A, y)
    assert 1e3 < np.linalg.cond(A) < 1e4
    assert np.abs(got - want).max() <= 1e8 * EPS64 * np.abs(want).max()


def test_lstsq_is_numpy_exactly_where_it_falls_back():
    cases = []
    U, _ = np.linalg.qr(RNG.standard_normal((2000, 2)))
    cases.append((U @ np.diag([1.0, 1e-6]), RNG.standard_normal(2000)))  # cond 1e6: ill conditioned
    cases.append((RNG.random((2000, 5)), RNG.standard_normal((2000, 3))))  # 5 columns: too wide
    cases.append((RNG.random((12, 3)), RNG.standard_normal(12)))  # 4 rows per column: too short
    cases.append((np.zeros((100, 2)), RNG.standard_normal(100)))  # singular
    cases.append((np.full((100, 2), 1e200), RNG.standard_normal(100)))  # A^T A overflows
    col = RNG.random(100)
    cases.append((np.stack([col, col], 1), RNG.standard_normal(100)))  # repeated column
    for A, y in cases:
        np.testing.assert_array_equal(fastnp.lstsq(A, y), _svd(A, y))


def _vectors() -> list[tuple[np.ndarray, np.ndarray]]:
    return [
        (RNG.standard_normal((1000, 3)), RNG.standard_normal((1000, 3))),
        (RNG.standard_normal((1000, 3)).astype(np.float32), RNG.standard_normal((1000, 3)).astype(np.float32)),
        (RNG.standard_normal(3), RNG.standard_normal(3)),
        (RNG.standard_normal((1, 50, 3)), RNG.standard_normal((8, 50, 3))),  # broadcast, as the light search
        (RNG.standard_normal((50, 3)), np.broadcast_to(RNG.standard_normal(3), (50, 3))),
        (RNG.standard_normal((3, 300)).T, RNG.standard_normal((300, 3))),  # strided
        (np.zeros((4, 3)), RNG.standard_normal((4, 3))),
        (np.zeros((0, 3)), np.zeros((0, 3))),
    ]


def test_dot3_is_the_sum_of_products_exactly():
    for a, b in _vectors():
        got = fastnp.dot3(a, b)
        want = (a * b).sum(-1)
        assert got.shape == want.shape and got.dtype == want.dtype
        np.testing.assert_array_equal(got, want)


def test_unit3_is_v_over_its_norm_exactly():
    for v, _ in _vectors():
        v = v[np.linalg.norm(v, axis=-1) >= 1e-12] if v.ndim > 1 else v
        np.testing.assert_array_equal(fastnp.unit3(v), v / np.linalg.norm(v, axis=-1, keepdims=True))


def test_unit3_keeps_zero_vectors_zero():
    v = np.array([[0.0, 0.0, 0.0], [3.0, 0.0, 4.0], [1e-30, 0.0, 0.0]])
    out = fastnp.unit3(v)
    assert np.isfinite(out).all()
    np.testing.assert_array_equal(out[0], 0.0)
    np.testing.assert_array_equal(out[1], [0.6, 0.0, 0.8])
    np.testing.assert_allclose(out[2], [1e-18, 0.0, 0.0], rtol=1e-12)  # divided by 1e-12, not its length
