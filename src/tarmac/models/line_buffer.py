"""Model of ``tarmac_line_buffer``: the vertical window column of LINES rows at each pixel.

For input pixel (x, y) the block emits ``column[i] = pixel (x, y - i)``, i = 0 ... LINES-1
(slice 0 is the pixel itself) with the pixel's tuser/tlast, and ``rows_valid`` bit i set when
row y - i belongs to the current frame (i <= y). Slices whose bit is 0 hold rows of the
previous frame or power-up garbage; border handling is the windowed core's choice (see
:func:`tarmac.models.window.windows`). Latency (three clocks) and throughput (one pixel per
clock) are timing, not data, and do not appear here.

Two faces:

* :func:`line_buffer_model` follows any beat stream, malformed ones included, exactly as the
  RTL's counters do (a Python loop: for tests of the block itself);
* :func:`line_buffer_columns` is the vectorised NumPy form for well-formed frames, what a
  windowed core's model builds on.
"""

from __future__ import annotations

import numpy as np


def line_buffer_model(beats: np.ndarray, lines: int, max_w: int):
    """Bit-exact model of ``tarmac_line_buffer`` on any beat stream.

    Parameters
    ----------
    beats : (N, 3) int array of (pixel, tuser, tlast).
    lines, max_w : the block's LINES and MAX_W.

    Returns
    -------
    cols : (N, lines) int64, cols[k, i] = pixel (x, y - i) for beat k, or -1 where the RAM
        word was never written since reset (the hardware's value is then undefined).
    flags : (N, 3) int64, (tuser, tlast, rows_valid) of each output beat.
    err : int, the sticky long-line flag after the stream.

    The column address follows the stream: 0 at tuser, +1 per pixel, back to 0 after tlast,
    held at max_w - 1 (and err set) when a line runs longer; the row counter restarts at
    tuser and counts lines (saturating at lines - 1); rows_valid bit i = (i <= row).
    """
    ram: dict[int, list[int]] = {}
    x = row = err = 0
    cols = np.full((len(beats), lines), -1, dtype=np.int64)
    flags = np.zeros((len(beats), 3), dtype=np.int64)
    for k, (d, u, last) in enumerate(np.asarray(beats, dtype=np.int64).tolist()):
        px, prow = (0, 0) if u else (x, row)
        word = ram.get(px, [-1] * (lines - 1))
        cols[k] = [d] + word
        flags[k] = (u, last, sum(1 << i for i in range(lines) if i <= prow))
        ram[px] = [d] + word[:-1]
        if last:
            x, row = 0, min(prow + 1, lines - 1)
        else:
            row = prow
            if px == max_w - 1:
                err = 1
            else:
                x = px + 1
    return cols, flags, err


def line_buffer_columns(frame: np.ndarray, lines: int) -> tuple[np.ndarray, np.ndarray]:
    """Columns and row validity of one well-formed H x W frame (vectorised).

    Returns ``cols`` (H x W x lines, same dtype as ``frame``; ``cols[y, x, i]`` = pixel
    (x, y - i), 0 where ``y - i < 0``: the hardware holds an older frame there) and
    ``rows_valid`` (H x W int64 bit masks, bit i = (i <= y)).
    """
    f = np.asarray(frame)
    if f.ndim != 2 or lines < 2:
        raise ValueError(f"need an H x W frame and lines >= 2, got {f.shape}, {lines}")
    h, w = f.shape
    cols = np.zeros((h, w, lines), dtype=f.dtype)
    for i in range(lines):
        cols[i:, :, i] = f[:h - i] if i < h else f[:0]
    y = np.arange(h)[:, None]
    valid = (1 << (np.minimum(y, lines - 1) + 1)) - 1
    return cols, np.broadcast_to(valid, (h, w)).astype(np.int64)
