"""Whether a fitted brightness is one a light can give (issue 24).

The compare fits one scale per submission, colour ~ k * shade, k per channel being the
c_d E_L / pi the student's images show. The shape of the shading is judged up to that scale,
so a scale no light can give must be judged on its own: a negative one (``fragColor = -L_o``
matches eq. (7) at k = -c_d E_L / pi, and a screen shows it black), one so small that a
screen's 8-bit framebuffer shows the whole object black, or one so large that it shows it
white. The bounds are the suite's thresholds ``brightness_min`` and ``brightness_max``
(reference_scenes/task3.toml, with what was measured); a scale of exactly 0 (nothing lit in
any compared pixel: nothing drawn, every face turned away) is the shading checks' to judge.

Messages about the brightness print a factor only where it is one a shader can have: never
"-262 times as bright".
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from harness.scene.suite import Suite

CODE = "unphysical-brightness"  # the diagnosis code (diagnoses.toml); rubric.toml says which check owns it
_CHANNELS = ("red", "green", "blue", "alpha")


@dataclass(frozen=True)
class Unphysical:
    """A brightness no light gives, in words a student can act on (no nonsense factor)."""

    kind: str  # "negative", "dark", "bright", "not-finite"
    words: str


def _live(k: np.ndarray) -> np.ndarray:
    """The channels with light enough to judge, as the compare's ``_live`` chooses them."""
    return np.abs(k) > max(1e-3, 0.02 * float(np.abs(k).max(initial=0.0)))


def unphysical(scale: Sequence[float] | None, suite: Suite) -> Unphysical | None:
    """Why the fitted c_d E_L / pi ``scale`` (per channel, in the screen's units) is not a
    brightness a light gives, or None where it is (or where nothing was fitted)."""
    if scale is None or not len(scale):
        return None
    k = np.asarray(scale, np.float64)
    if not np.isfinite(k).all():
        return Unphysical("not-finite", "the brightness fitted to your images is not a finite number")
    if not np.any(k != 0.0):
        return None  # nothing lit: the shading checks say what is wrong
    live = _live(k)
    negative = [_CHANNELS[i] if i < len(_CHANNELS) else str(i) for i in np.flatnonzero(live & (k < 0))]
    if negative:
        return Unphysical(
            "negative",
            f"your images are negative in {', '.join(negative)}: below black, which a screen shows as black; "
            "L_o = c_d / pi * E_L * max(n . l, 0) is never negative (eq. 7)",
        )
    top = float(k.max())
    low, high = suite.threshold("brightness_min"), suite.threshold("brightness_max")
    if top < low:
        return Unphysical(
            "dark",
            f"your images are so dark (c_d E_L / pi below {low:.2g} in every channel) that a screen shows "
            "the whole object black, even where the light falls straight on it",
        )
    if top > high:
        return Unphysical(
            "bright",
            f"your images are so bright (c_d E_L / pi above {high:g}) that a screen shows the object white "
            "wherever the light reaches it: the shading cannot be seen",
        )
    return None


def magnitude_error(scale: Sequence[float], expected: Sequence[float]) -> float:
    """The relative error of the fitted brightness against the harness-set c_d E_L / pi, in size:
    a negative sign is charged on its own (:func:`unphysical`), not once more here."""
    k, e = np.abs(np.asarray(scale, np.float64)), np.asarray(expected, np.float64)
    return float(np.max(np.abs(k / e - 1)))


def times(scale: Sequence[float], expected: Sequence[float], suite: Suite) -> str:
    """How bright the images are against the harness-set brightness, in words: "3.14 times as
    bright", or what is wrong with it where no factor makes sense."""
    found = unphysical(scale, suite)
    if found is not None:
        return found.words
    r = float(np.median(np.asarray(scale, np.float64) / np.asarray(expected, np.float64)))
    return f"your images are {r:.3g} times as bright"
