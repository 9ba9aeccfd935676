"""Bit-exact golden model of ``tarmac_sobel`` (Sobel contours packed beside RGB, §4.8).

Contract: ``docs/cores/sobel.md``. Per pixel (all integers):

* grey level of the RGB888 input (BT.601, weights summing to 256):
  ``Y = (77 R + 150 G + 29 B + 128) >> 8`` (u8; R = G = B = v gives Y = v);
* gradients eq. 2.34/2.35 on Y (correlation: right minus left, bottom minus top), s11;
* magnitude ``|Gx| + |Gy|`` (eq. 4.4 as corrected in DESIGN.md), u11, saturated to 255;
* contour byte: the magnitude when ``threshold == 0``, else 255 where magnitude >= threshold
  and 0 elsewhere;
* border: magnitude 0 where the 3x3 neighbourhood leaves the frame (1 px);
* output word (u32): ``contour << 24 | B << 16 | G << 8 | R`` (channel c of the input in bits
  8c+7:8c, as ``tarmac.sim.axis.pack_rgb``), centred.

In the stream the core emits the word of centre (x-1, y-1) at position (x, y)
(``tarmac.models.window.delay_to_stream(words, 1)``).
"""

from __future__ import annotations

import numpy as np
from numba import njit

RADIUS = 1


def grey(rgb: np.ndarray) -> np.ndarray:
    """BT.601 grey level of an H x W x 3 uint8 image (channels R, G, B), uint8."""
    c = rgb.astype(np.int32)
    return ((77 * c[..., 0] + 150 * c[..., 1] + 29 * c[..., 2] + 128) >> 8).astype(np.uint8)


@njit(cache=True, nogil=True, boundscheck=False)
def _magnitude(y, out):
    # separable, as eq. 2.34/2.35 factor: per row the vertical [1 2 1] sum s and the vertical
    # difference d of every column (int16 row buffers), then Gx = s(i+1) - s(i-1) and
    # Gy = d(i-1) + 2 d(i) + d(i+1); the loops vectorise (|Gx|, |Gy| <= 1020)
    h, w = y.shape
    s = np.empty(w, np.int16)
    d = np.empty(w, np.int16)
    for j in range(1, h - 1):
        r0 = y[j - 1]
        r1 = y[j]
        r2 = y[j + 1]
        oj = out[j]
        for i in range(w):
            a = np.int16(r0[i])
            b = np.int16(r1[i])
            c = np.int16(r2[i])
            s[i] = a + b + b + c
            d[i] = c - a
        for i in range(1, w - 1):
            gx = s[i + 1] - s[i - 1]
            gy = d[i - 1] + d[i] + d[i] + d[i + 1]
            m = (gx if gx >= 0 else -gx) + (gy if gy >= 0 else -gy)
            oj[i] = np.uint8(m if m < 255 else 255)


def magnitude(y: np.ndarray) -> np.ndarray:
    """``min(|Gx| + |Gy|, 255)`` of an H x W uint8 grey image (uint8, centred, 0 on the border)."""
    y = np.asarray(y)
    if y.ndim != 2 or y.dtype != np.uint8:
        raise ValueError(f"expected an H x W uint8 image, got {y.dtype} {y.shape}")
    out = np.zeros(y.shape, np.uint8)
    _magnitude(y, out)
    return out


@njit(cache=True, nogil=True)
def _contour(mag, threshold, out):
    h, w = mag.shape
    for j in range(h):
        for i in range(w):
            out[j, i] = 255 if mag[j, i] >= threshold else 0


def contour(mag: np.ndarray, threshold: int = 0) -> np.ndarray:
    """Contour byte from the magnitude: itself (threshold 0) or 0/255 at ``mag >= threshold``."""
    if not 0 <= threshold <= 255:
        raise ValueError(f"threshold must be 0 ... 255 (got {threshold})")
    if threshold == 0:
        return mag.copy()
    out = np.empty(mag.shape, np.uint8)
    _contour(np.ascontiguousarray(mag), np.uint8(threshold), out)
    return out


@njit(cache=True, nogil=True, boundscheck=False)
def _words(flat, w, threshold, out):
    # flat: the image as H x 3W bytes. Pass 1: grey level (int16 plane) and the RGB bytes of
    # every word; pass 2: gradient, threshold and the contour byte of the inner pixels (the
    # 1-px border keeps contour 0). Row views, unsigned arithmetic in pass 1 and no bounds
    # checks let LLVM vectorise both loops: about 10x faster than indexing the 3-D array.
    # Without the GIL: tarmac run's other thread runs its Python (SLAM, display) meanwhile.
    h = flat.shape[0]
    y = np.empty((h, w), np.int16)
    for j in range(h):
        rj = flat[j]
        yj = y[j]
        oj = out[j]
        for i in range(w):
            r = np.uint32(rj[3 * i])
            g = np.uint32(rj[3 * i + 1])
            b = np.uint32(rj[3 * i + 2])
            yj[i] = np.int16((77 * r + 150 * g + 29 * b + 128) >> 8)
            oj[i] = (b << 16) | (g << 8) | r
    s = np.empty(w, np.int16)
    d = np.empty(w, np.int16)
    for j in range(1, h - 1):
        y0 = y[j - 1]
        y1 = y[j]
        y2 = y[j + 1]
        oj = out[j]
        for i in range(w):  # separable, as in _magnitude
            s[i] = y0[i] + y1[i] + y1[i] + y2[i]
            d[i] = y2[i] - y0[i]
        for i in range(1, w - 1):
            gx = s[i + 1] - s[i - 1]
            gy = d[i - 1] + d[i] + d[i] + d[i + 1]
            a = (gx if gx >= 0 else -gx) + (gy if gy >= 0 else -gy)
            m = np.uint32(255 if a > 255 else a)
            if threshold != 0:
                m = np.uint32(255) if m >= threshold else np.uint32(0)
            oj[i] |= m << 24


def sobel_words(rgb: np.ndarray, threshold: int = 0) -> np.ndarray:
    """Packed 32-bit words (uint32, centred) of an H x W x 3 uint8 image: contour | B | G | R."""
    rgb = np.asarray(rgb)
    if rgb.ndim == 2:
        rgb = np.repeat(rgb[..., None], 3, axis=2)
    if rgb.ndim != 3 or rgb.shape[2] != 3 or rgb.dtype != np.uint8:
        raise ValueError(f"expected an H x W x 3 uint8 image, got {rgb.dtype} {rgb.shape}")
    if not 0 <= threshold <= 255:
        raise ValueError(f"threshold must be 0 ... 255 (got {threshold})")
    h, w = rgb.shape[:2]
    out = np.empty((h, w), np.uint32)
    _words(np.ascontiguousarray(rgb).reshape(h, w * 3), w, np.uint32(threshold), out)
    return out


def stream_words(rgb: np.ndarray, threshold: int = 0) -> np.ndarray:
    """What the core emits, position by position (int64): the centred words delayed by (1, 1)."""
    from tarmac.models.window import delay_to_stream

    return delay_to_stream(sobel_words(rgb, threshold).astype(np.int64), RADIUS)
