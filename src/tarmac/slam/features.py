"""Landmark initialisation points: the strongest corner of each image tile.

Adapter: uses ``tarmac.models.harris`` (the Harris core's bit-exact model, issue 13) when it is
importable, otherwise OpenCV's Harris response (``cv2.goodFeaturesToTrack`` with
``useHarrisDetector``) under the same rule, one best point per tile.  :data:`BACKEND` says which
one ran; the SLAM statistics record it.
"""

from __future__ import annotations

import cv2
import numpy as np

try:  # pragma: no cover - depends on the harris branch having landed
    from tarmac.models import harris as _harris  # noqa: F401
    BACKEND = "tarmac.models.harris"
except ImportError:
    _harris = None
    BACKEND = "cv2.goodFeaturesToTrack(harris)"


def detect(img8: np.ndarray, tile: int = 64, border: int = 12, quality: float = 0.01) -> np.ndarray:
    """(k, 3) float array of (x, y, response rank) , at most one point per ``tile`` x ``tile``
    tile: the tile's best Harris corner, if any exceeds ``quality`` x the frame's best.
    ``border`` keeps points where an 11x11 patch and a search margin fit."""
    if _harris is not None and hasattr(_harris, "tile_points"):  # pragma: no cover
        return np.asarray(_harris.tile_points(img8, tile=tile), dtype=np.float64)
    h, w = img8.shape
    mask = np.zeros_like(img8)
    mask[border:h - border, border:w - border] = 255
    pts = cv2.goodFeaturesToTrack(img8, maxCorners=2000, qualityLevel=quality, minDistance=3,
                                  mask=mask, blockSize=3, useHarrisDetector=True, k=0.04)
    if pts is None:
        return np.zeros((0, 3))
    pts = pts.reshape(-1, 2)  # sorted by decreasing response
    seen, out = set(), []
    for rank, (x, y) in enumerate(pts):
        key = (int(x) // tile, int(y) // tile)
        if key not in seen:
            seen.add(key)
            out.append((float(x), float(y), float(rank)))
    return np.asarray(out, dtype=np.float64).reshape(-1, 3)
