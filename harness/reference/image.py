"""Reference images, whichever renderer made them.

A reference holds the Lambert cosine max(n.l, 0) with c_d E_L / pi = 1, so one reference
serves every colour a submission or the harness picks: expected colour = scale * shade.
"""

from __future__ import annotations

import weakref
from dataclasses import dataclass

import numpy as np

BACKGROUND = (0.0, 1.0, False)  # shade, depth, coverage where nothing is drawn


# frozen: data derived from it (the judge's prepared comparison data) stays valid;
# slots: it holds its three fields and nothing else (and a weak reference slot, for the
# expected pictures kept beside it)
@dataclass(frozen=True, eq=False, slots=True, weakref_slot=True)
class RefImage:
    shade: np.ndarray  # (H, W) float32, max(n.l, 0); 0 where uncovered; rows top-down
    depth: np.ndarray  # (H, W) float32 window depth in [0, 1]; 1.0 where uncovered
    coverage: np.ndarray  # (H, W) bool

    def drawn_box(self) -> tuple[int, int, int, int]:
        """(y0, y1, x0, x1) of the pixels that are not background, (0, 0, 0, 0) if none:
        outside it the reference is background, so the cache's pack and the bundle keep only it."""
        drawn = self.coverage | (self.shade != BACKGROUND[0]) | (self.depth != BACKGROUND[1])
        rows, cols = np.flatnonzero(drawn.any(1)), np.flatnonzero(drawn.any(0))
        return (int(rows[0]), int(rows[-1]) + 1, int(cols[0]), int(cols[-1]) + 1) if len(rows) else (0, 0, 0, 0)

    def expected_colour(self, scale) -> np.ndarray:
        """(H, W, 3) expected RGB for a per-channel scale c_d E_L / pi, read-only.

        Two are kept of each reference (beside it, while it lives) and handed out again for the
        same scale: the one asked for most and the latest. In a batch whose c_d and E_L are the
        harness's, every student's report shows the same expected pictures, and being the same
        read-only array each time, the report makes their thumbnails and PNGs once per worker
        (:func:`harness.imagefile.of_frozen`); a student whose colours are their own (a
        hard-coded c_d: 20 of the benchmark's 50) no longer evicts them for the next one."""
        k = np.asarray(scale, dtype=np.float32)
        key = k.tobytes()
        kept = _EXPECTED.get(self)
        if kept is None:
            kept = _EXPECTED[self] = {}
        hit = kept.get(key)
        if hit is not None:
            hit[1] += 1
            return hit[0]
        out = np.empty(self.shade.shape + (len(k),), np.float32)
        for c, kc in enumerate(k):  # a channel at a time: numpy is slow broadcasting a short last axis
            np.multiply(self.shade, kc, out=out[..., c])
        out.flags.writeable = False
        if len(kept) >= _KEPT_SCALES:  # the least asked for goes; of those, the oldest
            del kept[min(kept, key=lambda s: kept[s][1])]
        kept[key] = [out, 1]
        return out


# reference -> {scale as float32 bytes: [its expected colour, times asked for]}
_EXPECTED: weakref.WeakKeyDictionary[RefImage, dict[bytes, list]] = weakref.WeakKeyDictionary()
_KEPT_SCALES = 2
