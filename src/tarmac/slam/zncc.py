"""Fixed-point zero-mean normalised cross-correlation (ZNCC) of 11x11 patches: the model the
active-search core will implement bit for bit.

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

PATCH = 11
HALF = PATCH // 2
ONE = 1 << 14  # score of a perfect match


def isqrt64(x: np.ndarray) -> np.ndarray:
    """Exact floor(sqrt(x)) of int64 values 0 <= x < 2^62 (float estimate, then integer fix-up)."""
    x = np.asarray(x, dtype=np.int64)
    r = np.floor(np.sqrt(x.astype(np.float64))).astype(np.int64)
    r = np.where(r * r > x, r - 1, r)
    r = np.where(r * r > x, r - 1, r)
    r = np.where((r + 1) * (r + 1) <= x, r + 1, r)
    r = np.where((r + 1) * (r + 1) <= x, r + 1, r)
    return r


def zncc_map(sig: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Q2.14 ZNCC of the 11x11 uint8 signature ``sig`` at every position of ``region`` (uint8,
    H x W >= 11 x 11): ``(H-10) x (W-10)`` int32, entry (y, x) for the window whose top-left is
    (y, x)."""
    sig = np.asarray(sig)
    region = np.asarray(region)
    if sig.shape != (PATCH, PATCH) or sig.dtype != np.uint8 or region.dtype != np.uint8:
        raise ValueError("zncc_map: 11x11 uint8 signature and uint8 region expected")
    n = PATCH * PATCH
    a = sig.astype(np.int64)
    sa, saa = int(a.sum()), int((a * a).sum())
    # box sums from 2-D running sums (exact int64); the cross term as a float64 matrix-vector
    # product, exact because every partial sum is an integer below 2^23 (<< 2^53)
    r = region.astype(np.int64)
    def box(img):
        c = np.zeros((img.shape[0] + 1, img.shape[1] + 1), np.int64)
        c[1:, 1:] = img.cumsum(0).cumsum(1)
        return c[PATCH:, PATCH:] - c[:-PATCH, PATCH:] - c[PATCH:, :-PATCH] + c[:-PATCH, :-PATCH]
    sb, sbb = box(r), box(r * r)
    win = np.lib.stride_tricks.sliding_window_view(region.astype(np.float64), (PATCH, PATCH))
    sab = np.rint(np.tensordot(win, a.astype(np.float64), axes=([2, 3], [0, 1]))).astype(np.int64)
    num = n * sab - sa * sb
    va = n * saa - sa * sa
    vb = n * sbb - sb * sb
    den = isqrt64(va * vb)
    safe = np.where(den == 0, 1, den)
    q = (np.abs(num) << 14) // safe
    return np.where(den == 0, 0, np.sign(num) * q).astype(np.int32)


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
    another implementation of :func:`zncc_map` (the Numba one of ``tarmac.slam.zncc_fast``)."""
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
