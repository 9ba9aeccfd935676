"""Fixed-point zero-mean normalised cross-correlation (ZNCC) of 11x11 patches: the score the
active-search core implements bit for bit (``rtl/active_search``; the definition lives in its
model :mod:`tarmac.models.active_search`, imported here).

Definition (all integer, 8-bit pixels a = signature, b = image window, n = 121):

    Sa = sum a, Sb = sum b, Saa = sum a^2, Sbb = sum b^2, Sab = sum a*b       (exact, < 2^23)
    num = n*Sab - Sa*Sb                                                      (signed, |num| < 2^30)
    va  = n*Saa - Sa^2,  vb = n*Sbb - Sb^2                                   (>= 0, < 2^28)
    den = isqrt(va * vb)      floor of the exact square root of a < 2^56 product
    score = 0                                if den == 0 (flat patch or flat window)
          = sign(num) * ((|num| << 14) // den)   otherwise (truncation toward zero)

so ``score`` is ZNCC in Q2.14: -16384 .. 16384 (+1.0 = 16384).  Gain and offset changes of the
window leave it unchanged up to rounding (the thermal camera's gain jumps), a flat NUC frame
gives 0 everywhere (no false match).  Sub-pixel offset: parabola through the best score and its
4-neighbours, float, on the host (the core reports the three scores per axis).
"""

from __future__ import annotations

import numpy as np

from tarmac.models.active_search import ONE, isqrt64  # noqa: F401  (re-exported)
from tarmac.models.active_search import zncc_map as _core_zncc_map

PATCH = 11
HALF = PATCH // 2


def zncc_map(sig: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Q2.14 ZNCC of the 11x11 uint8 signature ``sig`` at every position of ``region`` (uint8,
    H x W >= 11 x 11): ``(H-10) x (W-10)`` int32, entry (y, x) for the window whose top-left is
    (y, x).  The definition is the active-search core's (:mod:`tarmac.models.active_search`)."""
    sig = np.asarray(sig)
    region = np.asarray(region)
    if sig.shape != (PATCH, PATCH) or sig.dtype != np.uint8 or region.dtype != np.uint8:
        raise ValueError("zncc_map: 11x11 uint8 signature and uint8 region expected")
    return _core_zncc_map(sig, region)


def zncc_reference(sig: np.ndarray, win: np.ndarray) -> float:
    """Float ZNCC of two equal patches (for tests of the fixed-point one)."""
    a = sig.astype(np.float64).ravel()
    b = win.astype(np.float64).ravel()
    a -= a.mean()
    b -= b.mean()
    d = np.sqrt((a * a).sum() * (b * b).sum())
    return 0.0 if d == 0 else float((a * b).sum() / d)


def search(sig: np.ndarray, image: np.ndarray, x0: int, y0: int, x1: int, y1: int, score_map=None):
    """Best match of ``sig`` for patch centres in the rectangle [x0, x1] x [y0, y1] (inclusive,
    clipped to the image): ``(x, y, score, second, dx, dy)`` with (x, y) the integer centre, the
    best and second-best Q2.14 scores (second best outside the best's 3x3 neighbourhood) and the
    parabolic sub-pixel offset; None when the rectangle holds no complete patch.  ``score_map``:
    another implementation of :func:`zncc_map` (a test's reference, say)."""
    h, w = image.shape
    x0, y0 = max(int(x0), HALF), max(int(y0), HALF)
    x1, y1 = min(int(x1), w - 1 - HALF), min(int(y1), h - 1 - HALF)
    if x1 < x0 or y1 < y0:
        return None
    region = image[y0 - HALF:y1 + HALF + 1, x0 - HALF:x1 + HALF + 1]
    s = (score_map or zncc_map)(sig, region)
    iy, ix = np.unravel_index(int(np.argmax(s)), s.shape)  # first maximum in raster order
    best = int(s[iy, ix])
    masked = s.copy()
    masked[max(iy - 1, 0):iy + 2, max(ix - 1, 0):ix + 2] = -ONE - 1
    second = int(masked.max()) if masked.size > 9 or (masked > -ONE - 1).any() else -ONE

    def parab(m, c, p):
        d = m - 2 * c + p
        return 0.0 if d >= 0 else float(np.clip(0.5 * (m - p) / d, -0.5, 0.5))

    dx = parab(s[iy, ix - 1], best, s[iy, ix + 1]) if 0 < ix < s.shape[1] - 1 else 0.0
    dy = parab(s[iy - 1, ix], best, s[iy + 1, ix]) if 0 < iy < s.shape[0] - 1 else 0.0
    return x0 + ix, y0 + iy, best, second, dx, dy
