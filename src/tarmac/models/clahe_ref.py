"""Float references for the CLAHE core: textbook Zuiderveld, and OpenCV's ``createCLAHE``.

Both run on the 10-bit pre-histogram image of a frame (``prehist``) with the same tile
grid and clip factor as the core, so that what differs is only how each equalises:

* :func:`zuiderveld` — the algorithm of Zuiderveld (Graphics Gems IV, 1994) in float: clip
  at ``beta = n/1024 · factor`` and redistribute the excess until none is left (water
  filling: every bin below the limit rises by the same amount, none passes the limit, the
  tile's mass is kept), CDF, ``lut = 255 · cdf / n``, bilinear interpolation between tile
  centres with the borders clamped, no rounding until the end;
* :func:`opencv_clahe` — ``cv2.createCLAHE`` on the same values placed in the top 10 bits
  of a uint16 (``v << 6``: OpenCV's 16-bit path has 65536 bins and spreads the excess over
  all of them, so with the values at the bottom nearly all of it would land above the
  image; at the top each used bin owns the 64 bins below it, as a 1024-bin histogram
  would). Its clip limit is scaled by 64 to mean the same count per used bin; the 16-bit
  output is brought to 8 bits by ``>> 8``.

The datasheet's "Quality" section lists the differences and their measured size.
"""

from __future__ import annotations

import cv2
import numpy as np

from tarmac.models.clahe import BINS, grid


def _water_fill(h: np.ndarray, beta: float) -> np.ndarray:
    """Clip at beta and spread the excess over the bins below it until none is left."""
    h = h.astype(np.float64)
    n = h.sum()
    if beta * h.size <= n:  # every bin at the limit cannot hold the mass: all at the limit
        return np.full_like(h, n / h.size)
    # find r with sum(min(h + r, beta)) == n (monotone in r: bisection to float precision)
    excess = np.maximum(h - beta, 0).sum()
    lo, hi = 0.0, excess
    for _ in range(60):
        r = 0.5 * (lo + hi)
        if np.minimum(np.minimum(h, beta) + r, beta).sum() < n:
            lo = r
        else:
            hi = r
    return np.minimum(np.minimum(h, beta) + hi, beta)


def zuiderveld(img10: np.ndarray, *, tile=(256, 256), clip: float) -> np.ndarray:
    """Float CLAHE of a 10-bit image; returns float64 output in 0..255.

    ``clip`` is the factor ``1 + α/100·(Smax − 1)`` of eq. 2.16 (the core's ``cfg_clip/256``).
    """
    v = np.asarray(img10, dtype=np.int64)
    h, w = v.shape
    tw, th = tile
    ntx, nty = grid(w, h, tw, th)
    luts = np.zeros((nty, ntx, BINS))
    for ty in range(nty):
        for tx in range(ntx):
            blk = v[ty * th:(ty + 1) * th, tx * tw:(tx + 1) * tw]
            n = blk.size
            hist = np.bincount(blk.ravel(), minlength=BINS)[:BINS]
            clipped = _water_fill(hist, n / BINS * clip)
            luts[ty, tx] = 255.0 * np.cumsum(clipped) / n
    # tile centres at t*T + (T-1)/2; borders clamped to the outer tiles
    fx = (np.arange(w) - (tw - 1) / 2) / tw
    fy = (np.arange(h) - (th - 1) / 2) / th
    x0 = np.floor(fx).astype(int)
    y0 = np.floor(fy).astype(int)
    wx = fx - x0
    wy = fy - y0
    xa, xb = np.clip(x0, 0, ntx - 1), np.clip(x0 + 1, 0, ntx - 1)
    ya, yb = np.clip(y0, 0, nty - 1), np.clip(y0 + 1, 0, nty - 1)
    yy = np.arange(h)[:, None]
    la = luts[ya[yy], xa[None, :], v]
    lb = luts[ya[yy], xb[None, :], v]
    lc = luts[yb[yy], xa[None, :], v]
    ld = luts[yb[yy], xb[None, :], v]
    wx = wx[None, :]
    wy = wy[:, None]
    return (la * (1 - wx) + lb * wx) * (1 - wy) + (lc * (1 - wx) + ld * wx) * wy


def opencv_clahe(img10: np.ndarray, *, tile=(256, 256), clip: float) -> np.ndarray:
    """``cv2.createCLAHE`` on the 10-bit values (``v << 6`` in uint16), output >> 8 (uint8)."""
    v = (np.asarray(img10, dtype=np.uint16) << 6).astype(np.uint16)
    h, w = v.shape
    ntx, nty = grid(w, h, *tile)
    # OpenCV: limit = clipLimit * tile_pixels / 65536 per bin; ours n / 1024 * clip
    c = cv2.createCLAHE(clipLimit=float(clip) * 65536 / BINS, tileGridSize=(ntx, nty))
    return (c.apply(v) >> 8).astype(np.uint8)


def quality(got: np.ndarray, ref: np.ndarray) -> dict[str, float]:
    """Mean and max absolute error and PSNR (peak 255) of an 8-bit image against a float one."""
    d = got.astype(np.float64) - ref
    mse = float(np.mean(d * d))
    return {
        "mean_abs": float(np.mean(np.abs(d))),
        "max_abs": float(np.max(np.abs(d))),
        "psnr_db": float("inf") if mse == 0 else 10 * np.log10(255.0 ** 2 / mse),
    }
