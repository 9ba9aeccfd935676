"""Golden model of ``tarmac_threshold`` (rtl/common): a per-frame pixel threshold.

Arithmetic: ``out = cfg_hi if pixel >= cfg_thresh else cfg_lo``, all unsigned ``DATA_W``-bit
integers; no rounding, no border (a pixel operator). The comparison is ``>=``: OpenCV's
``THRESH_BINARY`` (``src > thresh``) is the same operator at ``cfg_thresh = thresh + 1``.
Settings belong to a frame: they are captured at its start-of-frame handshake. Latency
one clock, one pixel per clock (timing, not modelled).

:func:`threshold_model` is the frame form (vectorised, the CPU engine);
:func:`threshold_stream_model` follows a raw beat stream as the RTL does, for the
malformed-input tests (pixels before the first start of frame are dropped and flagged).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np


def check_settings(thresh: int, lo: int, hi: int, data_w: int = 8) -> None:
    """Raise ValueError unless every setting fits ``data_w`` unsigned bits."""
    top = (1 << data_w) - 1
    for name, v in (("thresh", thresh), ("lo", lo), ("hi", hi)):
        if not 0 <= int(v) <= top:
            raise ValueError(f"{name} = {v} does not fit {data_w} unsigned bits (0..{top})")


def threshold_model(frame: np.ndarray, thresh: int, lo: int = 0, hi: int = 255,
                    data_w: int = 8) -> np.ndarray:
    """Threshold one H x W frame of unsigned ``data_w``-bit pixels (same shape and dtype).

    Examples
    --------
    >>> threshold_model(np.array([[9, 10, 11]], dtype=np.uint8), 10, lo=1, hi=7)
    array([[1, 7, 7]], dtype=uint8)
    """
    f = np.asarray(frame)
    if f.ndim != 2 or f.dtype.kind not in "ui":
        raise ValueError(f"need an H x W integer frame, got {f.dtype} {f.shape}")
    check_settings(thresh, lo, hi, data_w)
    if f.size and (int(f.min()) < 0 or int(f.max()) >> data_w):
        raise ValueError(f"pixels must be unsigned {data_w}-bit values")
    return np.where(f >= thresh, hi, lo).astype(f.dtype)


def threshold_stream_model(beats: np.ndarray, settings: Sequence[tuple[int, int, int]],
                           data_w: int = 8) -> tuple[np.ndarray, int]:
    """The RTL on any beat stream: ``beats`` (N x 3 data, tuser, tlast), ``settings`` the
    (thresh, lo, hi) standing at each start of frame in order.

    Returns the output beats (M x 3) and the sticky ``status_err`` after the stream (1 when
    pixels came before the first start of frame; they are not in the output).
    """
    b = np.asarray(beats, dtype=np.int64).reshape(-1, 3)
    sof = np.flatnonzero(b[:, 1] & 1)
    if len(sof) != len(settings):
        raise ValueError(f"{len(sof)} starts of frame but {len(settings)} settings")
    if len(sof) == 0:
        return b[:0].copy(), int(len(b) > 0)
    frame_of = np.cumsum(b[:, 1] & 1) - 1            # which frame's settings each beat uses
    kept = frame_of >= 0
    cfg = np.asarray(settings, dtype=np.int64).reshape(-1, 3)
    for t, lo, hi in cfg:
        check_settings(t, lo, hi, data_w)
    idx = frame_of[kept]
    out = b[kept].copy()
    out[:, 0] = np.where(out[:, 0] >= cfg[idx, 0], cfg[idx, 2], cfg[idx, 1])
    return out, int(not kept.all())
