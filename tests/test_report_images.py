"""Report pictures shared by every student of a batch: made once per worker, the same pixels."""

from __future__ import annotations

import gc

import numpy as np

from harness import imagefile
from harness.reference.image import RefImage
from harness.report import images as imaging


def _ref(seed: int = 0) -> RefImage:
    rng = np.random.default_rng(seed)
    shade = rng.random((64, 48), dtype=np.float32)
    shade[:10] = 0.0
    return RefImage(shade, np.where(shade > 0, 0.5, 1.0).astype(np.float32), shade > 0)


def test_expected_colour_is_kept_read_only_for_the_most_asked_and_the_last_scale():
    ref = _ref()
    k = [0.8, 0.6, 0.4]
    a = ref.expected_colour(k)
    assert not a.flags.writeable and a.base is None
    for c in range(3):
        np.testing.assert_array_equal(a[..., c], ref.shade * np.float32(k[c]))
    assert ref.expected_colour(np.array(k)) is a  # the same scale: the same array
    b = ref.expected_colour([0.5, 0.5, 0.5])
    assert b is not a and np.array_equal(b[..., 0], ref.shade * np.float32(0.5))
    c = ref.expected_colour([0.25, 0.5, 0.5])  # the scale asked for once goes, not the one asked twice
    assert ref.expected_colour(k) is a and ref.expected_colour([0.25, 0.5, 0.5]) is c
    d = ref.expected_colour([0.5, 0.5, 0.5])
    assert d is not b  # it was evicted
    np.testing.assert_array_equal(d, b)
    assert ref.expected_colour(k) is a


def test_a_frozen_picture_is_made_once_while_it_lives():
    calls = []

    def make(img):
        calls.append(1)
        return img.sum()

    img = imagefile.frozen(np.ones((4, 4, 3), np.float32))
    assert imagefile.of_frozen(img, "t", make) == imagefile.of_frozen(img, "t", make) == 48
    assert len(calls) == 1
    imagefile.of_frozen(img, "other", make)
    assert len(calls) == 2
    writable = np.ones((4, 4, 3), np.float32)
    imagefile.of_frozen(writable, "t", make)
    imagefile.of_frozen(writable, "t", make)
    assert len(calls) == 4  # an image that can change is never remembered
    view = imagefile.frozen(np.ones((4, 8, 3), np.float32))[:, :4]
    view.flags.writeable = False
    imagefile.of_frozen(view, "t", make)
    imagefile.of_frozen(view, "t", make)
    assert len(calls) == 6  # nor a view (its base might)
    before = len(imagefile._FROZEN)
    del img
    gc.collect()
    assert len(imagefile._FROZEN) == before - 2  # the entries go with the image


def test_thumbnail_and_png_of_a_frozen_picture_are_those_of_a_copy():
    a = _ref(1).expected_colour([0.9, 0.7, 0.2])
    copy = np.array(a)
    assert copy.flags.writeable
    t = imaging.thumbnail(a)
    assert imaging.thumbnail(a) is t and not t.flags.writeable
    np.testing.assert_array_equal(t, imaging.thumbnail(copy))
    assert imagefile.png_bytes(t) == imagefile.png_bytes(np.array(t))


def test_png_is_lossless(tmp_path):
    rng = np.random.default_rng(2)
    img = rng.random((30, 40, 3), dtype=np.float32)
    p = tmp_path / "a.png"
    p.write_bytes(imagefile.png_bytes(img))
    np.testing.assert_array_equal(imagefile.to_uint8(imagefile.read_image(p)), imagefile.to_uint8(img))


def test_pictures_of_an_image_with_nan_and_infinities_are_those_of_its_to_float():
    """Thumbnail, difference and 8-bit conversion scan their result instead of their input for
    NaN and infinities: the same pixels as through to_float (NaN 0, infinities +-1e30), shrunk,
    enlarged or not resized at all."""
    rng = np.random.default_rng(3)
    for shape, long_side in (((64, 48, 3), 36), ((16, 12, 3), 144), ((48, 36, 3), 48)):
        img = rng.random(shape, dtype=np.float32)
        other = rng.random(shape, dtype=np.float32)
        for bad in (np.nan, np.inf, -np.inf):
            a = img.copy()
            a[5, 7, 1] = bad
            clean = imagefile.to_float(a).copy()
            assert np.isfinite(clean).all()
            np.testing.assert_array_equal(imaging.thumbnail(a, long_side), imaging.thumbnail(clean, long_side))
            np.testing.assert_array_equal(imaging.difference(a, other), imaging.difference(clean, other))
            np.testing.assert_array_equal(imaging.difference(other, a), imaging.difference(other, clean))
            expected = (np.clip(clean, 0.0, 1.0) * np.float32(255.0) + np.float32(0.5)).astype(np.uint8)
            np.testing.assert_array_equal(imagefile.to_uint8(a), expected)
