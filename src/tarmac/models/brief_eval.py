"""What the BRIEF descriptor is worth: matching an image pair with a known homography.

:func:`match_pair` detects points with the Harris model (K best per tile after 3x3 NMS),
describes them with :mod:`tarmac.models.brief`, matches them by Hamming distance (cross
check) and counts the matches the ground-truth homography confirms within ``px`` pixels.
:func:`orb_pair` does the same with OpenCV's ORB (detector + oriented descriptor) as the
reference point.
"""

from __future__ import annotations

import numpy as np

from tarmac.models import brief, harris as hm


def _confirmed(h: np.ndarray, p1: np.ndarray, p2: np.ndarray, px: float) -> np.ndarray:
    q = h @ np.vstack([p1.T, np.ones(len(p1))])
    q = q[:2] / q[2]
    return np.hypot(q[0] - p2[:, 0], q[1] - p2[:, 1]) <= px


def harris_points(img: np.ndarray, tile_log2: int = 6, k: int = 4) -> np.ndarray:
    pts = hm.k_best(hm.response(img), tile_log2, k=k, nms=True)
    return np.array([(p["x"], p["y"]) for p in pts], np.int64).reshape(-1, 2)


def match_pair(img1, img2, h, n_bits: int = 256, tile_log2: int = 6, k: int = 4, px: float = 3.0,
               max_distance: int | None = None) -> dict:
    p1, p2 = harris_points(img1, tile_log2, k), harris_points(img2, tile_log2, k)
    d1, ok1 = brief.describe(img1, p1[:, 0], p1[:, 1], n_bits)
    d2, ok2 = brief.describe(img2, p2[:, 0], p2[:, 1], n_bits)
    p1, d1, p2, d2 = p1[ok1], d1[ok1], p2[ok2], d2[ok2]
    m = brief.match(d1, d2, max_distance)
    good = _confirmed(np.asarray(h, float), p1[m[:, 0]].astype(float), p2[m[:, 1]].astype(float), px)
    return {"points": (len(p1), len(p2)), "matches": len(m), "correct": int(good.sum()),
            "precision": float(good.mean()) if len(m) else 0.0}


def orb_pair(img1, img2, h, n_features: int = 500, px: float = 3.0) -> dict:
    import cv2

    orb = cv2.ORB_create(n_features)
    k1, e1 = orb.detectAndCompute(img1, None)
    k2, e2 = orb.detectAndCompute(img2, None)
    ms = cv2.BFMatcher(cv2.NORM_HAMMING, crossCheck=True).match(e1, e2)
    a = np.array([k1[m.queryIdx].pt for m in ms]).reshape(-1, 2)
    b = np.array([k2[m.trainIdx].pt for m in ms]).reshape(-1, 2)
    good = _confirmed(np.asarray(h, float), a, b, px)
    return {"points": (len(k1), len(k2)), "matches": len(ms), "correct": int(good.sum()),
            "precision": float(good.mean()) if len(ms) else 0.0}
