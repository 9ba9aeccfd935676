"""Bit-exact golden model of ``tarmac_ipm_diff``: the IPM difference and threshold (eq. 4.1).

Two 8-bit streams ``a`` (the current bird's-eye frame, or the right camera's) and ``b`` (the
previous frame warped by the ego-motion homography, or the left camera's warped onto the same
ground grid) come in pixel by pixel. ``b`` first gets a photometric normalisation (two
different cameras, §4.5.1; identity for mono IPM), then the absolute difference is thresholded:

* ``bn = clamp(((b · cfg_gain + 128) >> 8) + cfg_offset, 0, 255)``; ``cfg_gain`` unsigned
  10 bits in 1/256 (0 … 3.996, 256 = 1.0), ``cfg_offset`` signed 9 bits (−256 … 255);
  the product is at most 18 bits, the shift rounds half up;
* ``d = |a − bn|`` (8 bits);
* ``out = cfg_hi if d >= cfg_thresh else cfg_lo`` (``cfg_thresh`` 0 … 255; 0 marks every pixel).

Settings are captured at the start-of-frame handshake of the joined stream (both inputs
valid). Latency one clock, one pixel per clock (timing: docs/cores/ipm_diff.md).
"""

from __future__ import annotations

import numpy as np
from numba import njit

GAIN_ONE = 256
GAIN_MAX = 1023
OFFSET_RANGE = (-256, 255)


def check_settings(thresh: int, gain: int = GAIN_ONE, offset: int = 0, lo: int = 0, hi: int = 255) -> None:
    """Raise ValueError unless every setting fits its field."""
    for name, v, lo_, hi_ in (("thresh", thresh, 0, 255), ("gain", gain, 0, GAIN_MAX),
                              ("offset", offset, *OFFSET_RANGE), ("lo", lo, 0, 255), ("hi", hi, 0, 255)):
        if not lo_ <= int(v) <= hi_:
            raise ValueError(f"ipm_diff: {name} = {v} outside {lo_} … {hi_}")


def normalise(b, gain: int = GAIN_ONE, offset: int = 0) -> np.ndarray:
    """``clamp(((b · gain + 128) >> 8) + offset, 0, 255)`` as uint8."""
    v = ((np.asarray(b, dtype=np.int32) * int(gain) + 128) >> 8) + int(offset)
    return np.clip(v, 0, 255).astype(np.uint8)


def ipm_diff_model(a, b, thresh: int, gain: int = GAIN_ONE, offset: int = 0,
                   lo: int = 0, hi: int = 255) -> np.ndarray:
    """Threshold of ``|a − normalise(b)|`` for two H x W uint8 frames of the same size."""
    a, b = np.asarray(a), np.asarray(b)
    for name, f in (("a", a), ("b", b)):
        if f.ndim != 2 or f.dtype != np.uint8:
            raise ValueError(f"ipm_diff: {name} must be an H x W uint8 frame, got {f.dtype} {f.shape}")
    if a.shape != b.shape:
        raise ValueError(f"ipm_diff: frames differ in size: {a.shape} and {b.shape}")
    check_settings(thresh, gain, offset, lo, hi)
    out = np.empty(a.shape, np.uint8)
    _diff(np.ascontiguousarray(a).ravel(), np.ascontiguousarray(b).ravel(), int(thresh), int(gain), int(offset),
          int(lo), int(hi), out.ravel())
    return out


@njit(cache=True, nogil=True)
def _diff(a, b, thresh, gain, offset, lo, hi, out):
    # the arithmetic of the docstring, one pixel at a time (Numba: one pass, no temporaries)
    for i in range(a.size):
        bn = ((np.int32(b[i]) * gain + 128) >> 8) + offset
        bn = 0 if bn < 0 else (255 if bn > 255 else bn)
        d = np.int32(a[i]) - bn
        if d < 0:
            d = -d
        out[i] = hi if d >= thresh else lo


def photometric_gain_offset(a, b, valid) -> tuple[int, int]:
    """Gain (1/256) and offset that match ``b``'s mean and spread to ``a``'s over ``valid``
    (host side, once per frame: the two cameras' exposures differ)."""
    m = np.asarray(valid, bool)
    if m.sum() < 16:
        return GAIN_ONE, 0
    # the selected samples, then float64 (the same values as converting the frames first,
    # without two full-frame float64 copies)
    av, bv = np.asarray(a)[m].astype(np.float64), np.asarray(b)[m].astype(np.float64)
    sb = bv.std()
    g = av.std() / sb if sb > 1e-6 else 1.0
    gain = int(np.clip(round(g * GAIN_ONE), 0, GAIN_MAX))
    off = int(np.clip(round(av.mean() - gain / GAIN_ONE * bv.mean()), *OFFSET_RANGE))
    return gain, off
