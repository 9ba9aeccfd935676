"""Numba kernel of the fixed-point ZNCC of :mod:`tarmac.slam.zncc`, bit for bit the same scores.

The SLAM host's profile (``bench/bench_slam.py``) put the active search first; this is the host
side's fast path (the FPGA core computes the same integers).  Every window's five sums are
formed directly in int64 (exact), the root is the exact integer floor (float estimate, then
fix-up), the division truncates toward zero as the definition says.  ``search`` has the
interface and tie rules of :func:`tarmac.slam.zncc.search`; ``tests/slam/test_slam.py`` checks
both against each other.  Falls back to the NumPy model when Numba is missing.
"""

from __future__ import annotations

import numpy as np

from tarmac.slam import zncc

try:
    import numba
except ImportError:  # pragma: no cover
    numba = None

if numba is not None:
    @numba.njit(cache=True, nogil=True)
    def _isqrt(x):
        r = np.int64(np.sqrt(np.float64(x)))
        while r * r > x:
            r -= 1
        while (r + 1) * (r + 1) <= x:
            r += 1
        return r

    @numba.njit(cache=True, nogil=True)
    def _zncc_map(sig, region):
        P = 11
        n = P * P
        H, W = region.shape[0] - P + 1, region.shape[1] - P + 1
        sa = np.int64(0)
        saa = np.int64(0)
        for i in range(P):
            for j in range(P):
                a = np.int64(sig[i, j])
                sa += a
                saa += a * a
        va = n * saa - sa * sa
        out = np.zeros((H, W), np.int32)
        for y in range(H):
            for x in range(W):
                sb = np.int64(0)
                sbb = np.int64(0)
                sab = np.int64(0)
                for i in range(P):
                    for j in range(P):
                        b = np.int64(region[y + i, x + j])
                        sb += b
                        sbb += b * b
                        sab += b * np.int64(sig[i, j])
                num = n * sab - sa * sb
                vb = n * sbb - sb * sb
                den = _isqrt(va * vb)
                if den == 0:
                    out[y, x] = 0
                else:
                    q = (abs(num) << 14) // den
                    out[y, x] = q if num >= 0 else -q
        return out


def zncc_map(sig: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Same as :func:`tarmac.slam.zncc.zncc_map` (Numba when available)."""
    sig, region = np.asarray(sig), np.asarray(region)
    if sig.shape != (zncc.PATCH, zncc.PATCH) or sig.dtype != np.uint8 or region.dtype != np.uint8:
        raise ValueError("zncc_map: 11x11 uint8 signature and uint8 region expected")
    if numba is None:  # pragma: no cover
        return zncc.zncc_map(sig, region)
    return _zncc_map(np.ascontiguousarray(sig), np.ascontiguousarray(region))


def search(sig, image, x0, y0, x1, y1):
    """:func:`tarmac.slam.zncc.search` on the fast map (same result)."""
    return zncc.search(sig, image, x0, y0, x1, y1, score_map=zncc_map)
