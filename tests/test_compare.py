"""The comparison's data: a reference is prepared explicitly (PreparedReference), once, by
whoever keeps it, and nothing is kept on the RefImage itself. No GL: analytic references."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from harness.judge import compare, crosscheck
from harness.judge.compare import (
    Comparison,
    PreparedReference,
    PreparedReferences,
    StudentImage,
    Window,
    case_metrics,
    dilate,
    erode,
    fit_scale,
    range_of,
)
from harness.reference import analytic
from harness.reference.image import RefImage
from harness.scene.suite import load_suite

SUITE = load_suite()
IDS = ("cube-basic", "seed-example", "nonuniform-scale-cube")
SCALE = np.array([0.8, 0.6, 0.4]) / np.pi


@pytest.fixture(scope="module")
def refs() -> dict[str, RefImage]:
    return {cid: analytic.render_analytic(SUITE.case(cid)) for cid in IDS}


def _student_of(ref: RefImage, scale=SCALE) -> StudentImage:
    """A render that is exactly the reference's expected image."""
    return StudentImage(ref.expected_colour(scale), ref.depth, ref.coverage)


def test_ref_image_is_a_plain_frozen_dataclass(refs):
    ref = refs["cube-basic"]
    PreparedReference(ref)
    Comparison(_student_of(ref), PreparedReference(ref))
    assert not hasattr(ref, "__dict__")  # slots: no room for hidden state
    assert [f.name for f in dataclasses.fields(RefImage)] == ["shade", "depth", "coverage"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        ref.shade = ref.shade  # type: ignore[misc]


def test_prepared_reference_holds_what_the_comparison_needs(refs):
    ref = refs["seed-example"]
    p = PreparedReference(ref)
    assert p.image is ref
    np.testing.assert_array_equal(p.eroded, erode(ref.coverage))
    np.testing.assert_array_equal(p.dilated_not, ~dilate(ref.coverage))
    assert p.count == int(ref.coverage.sum()) and p.inner_count == int(p.eroded.sum())
    assert PreparedReference.of(p) is p
    assert PreparedReference.of(ref).image is ref


@pytest.mark.parametrize("cid", IDS)
def test_window_is_the_whole_images_3x3_range_at_the_masks_pixels(refs, cid):
    """The box-cropped ranges are the full image's at every pixel of the mask."""
    ref = refs[cid]
    mask = erode(ref.coverage)
    rows, cols = np.nonzero(mask)
    for image in (ref.shade, ref.depth, ref.expected_colour(SCALE)):
        at = Window(image, mask).at(rows, cols)
        lo, hi = range_of(np.ascontiguousarray(image, np.float32))
        for got, full in zip(at, (image, lo, hi)):
            want = full[rows, cols].reshape(len(rows), -1).T
            np.testing.assert_array_equal(got, want)


def test_prepared_references_prepare_each_case_once_when_first_asked(refs, monkeypatch):
    made = []

    class Counted(PreparedReference):
        __slots__ = ()

        def __init__(self, ref: RefImage):
            made.append(ref)
            super().__init__(ref)

    monkeypatch.setattr(compare, "PreparedReference", Counted)
    prepared = PreparedReferences(refs)
    assert list(prepared) == list(refs) and len(prepared) == len(refs) and not made
    first = prepared["cube-basic"]
    assert prepared["cube-basic"] is first and first.image is refs["cube-basic"]
    assert made == [refs["cube-basic"]]  # the others are not prepared yet
    with pytest.raises(KeyError):
        prepared["no-such-case"]
    assert dict(prepared.items()).keys() == refs.keys() and len(made) == len(refs)


def test_a_render_equal_to_the_reference_scores_zero(refs):
    prepared = PreparedReferences(refs)
    comps = [Comparison(_student_of(refs[cid]), prepared[cid]) for cid in IDS]
    k = fit_scale(comps)
    np.testing.assert_allclose(k, SCALE, rtol=1e-6)
    for cm in comps:
        m = case_metrics(cm, k, 0.02)
        assert m["coverage_mismatch"] == 0.0 and m["depth_p99"] == 0.0
        assert m["shading_bad_fraction"] == 0.0 and m["shading_p99"] < 1e-6
        assert m["brightness_ratio"] == pytest.approx(1.0, abs=1e-6)


def test_a_shifted_render_is_seen(refs):
    ref = refs["cube-basic"]
    shifted = StudentImage(
        np.roll(ref.expected_colour(SCALE), 6, axis=1), np.roll(ref.depth, 6, axis=1), np.roll(ref.coverage, 6, axis=1)
    )
    m = case_metrics(Comparison(shifted, PreparedReference(ref)), SCALE, 0.02)
    assert m["coverage_mismatch"] > 0.05 and m["shading_bad_fraction"] > 0.01


def test_comparison_is_the_same_whichever_preparation(refs):
    """Two preparations of one reference give the same metrics, bit for bit."""
    ref = refs["nonuniform-scale-cube"]
    st = _student_of(ref, [0.3, 0.2, 0.1])
    a, b = Comparison(st, PreparedReference(ref)), Comparison(st, PreparedReferences(refs)["nonuniform-scale-cube"])
    assert case_metrics(a, [0.3, 0.2, 0.1], 0.02) == case_metrics(b, [0.3, 0.2, 0.1], 0.02)


def test_crosscheck_takes_references_prepared_or_plain(refs):
    a = refs["seed-example"]
    b = RefImage(a.shade.copy(), a.depth.copy(), a.coverage.copy())
    plain = crosscheck.compare_references(a, b)
    assert plain == crosscheck.compare_references(PreparedReference(a), PreparedReference(b))
    assert plain["coverage"] == 0.0 and plain["depth"] == 0.0 and plain["shading"] == 0.0
    prepared = PreparedReferences(refs)
    assert crosscheck.disagreements(prepared, PreparedReferences(dict(refs)), SUITE.thresholds) == {}
    with pytest.raises(ValueError):
        crosscheck.compare_references(a, RefImage(a.shade[:10], a.depth[:10], a.coverage[:10]))


def test_robust_scale_in_blocks_is_the_whole_arrays_arithmetic():
    """The scale fit's residuals are computed a block at a time: the same k, bit for bit, as
    the formula over whole arrays, over several blocks and a partial last one, outliers included."""
    rng = np.random.default_rng(7)
    n = 3 * compare._BLOCK + 1234
    s = rng.random(n)
    k_true = np.array([0.61, 0.52, 0.38])
    channels = [kj * s + rng.normal(0, 0.003, n) for kj in k_true]
    channels[1][: n // 5] += 0.3  # a fifth of the pixels wrong in one channel: the refits drop them

    def whole(tolerance=0.02):
        norm = [max(float(y.max()), -float(y.min()), 1e-9) for y in channels]

        def fit(w):
            sw = s if w is None else s * w
            ss = float(sw @ s)
            return np.array([float(sw @ y) / ss for y in channels])

        def residual(k):
            return np.max([np.abs(y - s * kj) / nj for y, kj, nj in zip(channels, k, norm)], axis=0)

        k = fit(None)
        r = residual(k)
        k = fit(r <= compare.percentile(r, 50))
        keep = residual(k) <= tolerance
        return fit(keep) if np.count_nonzero(keep) >= 0.3 * n else k

    got = compare._robust_scale(s, channels, 0.02)
    assert np.array_equal(got, whole()), (got, whole())
    np.testing.assert_allclose(got, k_true, rtol=2e-3)
