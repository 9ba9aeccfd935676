"""Model of ``tarmac_window``: an N x N neighbourhood per pixel, in the stream's timing.

The window unit emits one window per input pixel. The window that leaves with input pixel
``(x, y)`` has that pixel in its bottom-right corner, so its centre is ``(x - r, y - r)``
with ``r = (N - 1) // 2``. A windowed core on it therefore produces, at stream position
``(x, y)``, its result for centre ``(x - r_core, y - r_core)``: its output frame is its
"centred" result image delayed by ``r_core`` rows and ``r_core`` pixels
(:func:`delay_to_stream`). Centres whose neighbourhood leaves the frame are the core's
border: every Tarmac windowed core defines its result there (zero), so nothing of the
window's out-of-frame slices (previous row, previous frame) ever reaches a result.

``m_full`` (the window lies wholly inside the current frame) is ``x >= N-1 and y >= N-1``.
"""

from __future__ import annotations

import numpy as np


def full_mask(h: int, w: int, size: int) -> np.ndarray:
    """Stream positions whose ``size`` x ``size`` window lies inside the frame (``m_full``)."""
    y, x = np.mgrid[0:h, 0:w]
    return (x >= size - 1) & (y >= size - 1)


def inner_mask(h: int, w: int, radius: int) -> np.ndarray:
    """Centres whose ``(2 radius + 1)``-square neighbourhood lies inside an ``h`` x ``w`` frame."""
    m = np.zeros((h, w), dtype=bool)
    if h > 2 * radius and w > 2 * radius:
        m[radius:h - radius, radius:w - radius] = True
    return m


def delay_to_stream(centred: np.ndarray, radius: int, fill: int = 0) -> np.ndarray:
    """Shift a centred result image into stream timing: ``out[y, x] = centred[y - r, x - r]``.

    Stream positions with ``x < r`` or ``y < r`` (no centre in the frame) get ``fill``. The
    last ``r`` rows and columns of ``centred`` do not appear: a windowed core's border.
    """
    out = np.full_like(centred, fill)
    h, w = centred.shape[:2]
    if radius == 0:
        return centred.copy()
    if h > radius and w > radius:
        out[radius:, radius:] = centred[:h - radius, :w - radius]
    return out


def stream_windows(img: np.ndarray, size: int) -> np.ndarray:
    """The windows of a frame as the unit emits them: ``out[y, x] = img[y-N+1 : y+1, x-N+1 : x+1]``.

    Returns an ``H x W x N x N`` array (a copy); slices outside the frame are zero (in the
    RTL they hold the previous row's or frame's pixels, which no core uses).
    """
    img = np.asarray(img)
    h, w = img.shape[:2]
    pad = np.zeros((h + size - 1, w + size - 1) + img.shape[2:], dtype=img.dtype)
    pad[size - 1:, size - 1:] = img
    v = np.lib.stride_tricks.sliding_window_view(pad, (size, size), axis=(0, 1))
    return np.ascontiguousarray(v)
