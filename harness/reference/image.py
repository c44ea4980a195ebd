"""Reference images, whichever renderer made them.

A reference holds the Lambert cosine max(n.l, 0) with c_d E_L / pi = 1, so one reference
serves every colour a submission or the harness picks: expected colour = scale * shade.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


# frozen: data derived from it (the judge's prepared comparison data) stays valid;
# slots: it holds its three fields and nothing else
@dataclass(frozen=True, eq=False, slots=True)
class RefImage:
    shade: np.ndarray  # (H, W) float32, max(n.l, 0); 0 where uncovered; rows top-down
    depth: np.ndarray  # (H, W) float32 window depth in [0, 1]; 1.0 where uncovered
    coverage: np.ndarray  # (H, W) bool

    def expected_colour(self, scale) -> np.ndarray:
        """(H, W, 3) expected RGB for a per-channel scale c_d E_L / pi."""
        k = np.asarray(scale, dtype=np.float32)
        out = np.empty(self.shade.shape + (len(k),), np.float32)
        for c, kc in enumerate(k):  # a channel at a time: numpy is slow broadcasting a short last axis
            np.multiply(self.shade, kc, out=out[..., c])
        return out
