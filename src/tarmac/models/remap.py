"""Bit-exact golden model of ``tarmac_remap`` (table-driven bilinear remap).

The contract is ``docs/cores/remap.md``; the arithmetic is the thesis's bilinear
interpolation (§2.3, eq. 2.3–2.8) with weights in 1/64 pixel.

Coefficient word (32 bits, one per output pixel, raster order)::

     31          21 20        12 11      6 5       0
    +--------------+------------+---------+---------+
    |  x0 (u11)    |  dy (s9)   | fx (u6) | fy (u6) |
    +--------------+------------+---------+---------+

Output pixel (x, y) comes from ``xs = x0 + fx/64``, ``ys = (y + dy) + fy/64``.

The fast engine is a Numba kernel (integer arithmetic only, exactly as the RTL);
:func:`remap_model` validates its inputs and calls it.
"""

from __future__ import annotations

import numpy as np
from numba import njit

#: Fraction bits per axis, fixed by the word format (datasheet "Coefficient word").
FRAC_BITS = 6
ONE = 1 << FRAC_BITS  # 64: the "1" of eq. 2.4–2.7
#: Canonical fill word: x0 = 2047, dy = 0, fx = fy = 0 (outside every frame ≤ 2047 wide).
FILL_WORD = 0xFFE00000

X0_MAX = (1 << 11) - 1  # 2047
DY_MIN, DY_MAX = -(1 << 8), (1 << 8) - 1  # s9: −256 … 255
F_MAX = ONE - 1  # 63


def reach(n_lines: int) -> tuple[int, int]:
    """Return ``(REACH_UP, REACH_DOWN)`` of a core with ``n_lines`` buffer lines.

    ``REACH_UP = N_LINES/2 − 1``, ``REACH_DOWN = N_LINES/2 − 2`` (datasheet "Parameters").
    """
    n_lines = int(n_lines)
    if n_lines < 8 or n_lines & (n_lines - 1):
        raise ValueError(f"n_lines must be a power of two >= 8, got {n_lines}")
    return n_lines // 2 - 1, n_lines // 2 - 2


def pack_words(x0, dy, fx, fy) -> np.ndarray:
    """Pack fields into coefficient words (uint32, broadcast shape of the inputs).

    Raises
    ------
    ValueError
        If a field is outside its range: x0 0…2047, dy −256…255, fx/fy 0…63.
    """
    x0, dy, fx, fy = (np.asarray(a, dtype=np.int64) for a in (x0, dy, fx, fy))
    for name, a, lo, hi in (("x0", x0, 0, X0_MAX), ("dy", dy, DY_MIN, DY_MAX), ("fx", fx, 0, F_MAX), ("fy", fy, 0, F_MAX)):
        if a.size and (a.min() < lo or a.max() > hi):
            raise ValueError(f"{name} out of range {lo}..{hi} (got {a.min()}..{a.max()})")
    w = (x0 << 21) | ((dy & 0x1FF) << 12) | (fx << 6) | fy
    return w.astype(np.uint32)


def unpack_words(table) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Split coefficient words into ``(x0, dy, fx, fy)`` int64 arrays (dy sign-extended).

    Raises
    ------
    ValueError
        If ``table`` holds values that are not 32-bit unsigned words.
    """
    t = np.asarray(table)
    if t.dtype != np.uint32:
        if not np.issubdtype(t.dtype, np.integer):
            raise ValueError(f"coefficient table must be integer words, got dtype {t.dtype}")
        if t.size and (t.min() < 0 or t.max() > 0xFFFFFFFF):
            raise ValueError("coefficient words must be in 0 .. 0xFFFFFFFF")
    w = t.astype(np.int64)
    x0 = (w >> 21) & 0x7FF
    dy = (w >> 12) & 0x1FF
    dy = np.where(dy >= 256, dy - 512, dy)
    fx = (w >> 6) & 0x3F
    fy = w & 0x3F
    return x0, dy, fx, fy


def encode_maps(map_x, map_y, *, n_lines: int = 256, fill_beyond_reach: bool = False):
    """Encode float source maps (as ``cv2.remap`` takes them) into coefficient words.

    ``map_x[y, x]``, ``map_y[y, x]`` are the source point of output pixel (x, y); the
    output has the maps' shape, and so does the input image the core reads.

    Per axis ``q = round(s · 64)`` (``s ≥ 0`` wherever it matters, so half-up rounding),
    integer part ``q >> 6``, fraction ``q & 63``; ``dy = (q_y >> 6) − y``. A point with
    ``xs < 0``, ``ys < 0``, ``xs > W − 1``, ``ys > H − 1`` or a non-finite coordinate is
    written as :data:`FILL_WORD`. So is a point whose ``dy`` does not fit the word's s9
    field (±255), and — when ``fill_beyond_reach`` — one whose ``dy`` is beyond the reach
    of a core with ``n_lines`` buffer lines (otherwise such words are kept: the core fills
    them and raises its reach flag).

    Returns
    -------
    table : np.ndarray
        uint32, H×W.
    stats : dict
        ``filled`` (pixels written as fill, any reason), ``outside`` (source outside the
        frame), ``beyond_reach`` (in-frame sources whose dy exceeds the core's reach,
        whether or not they were filled), ``dy_min``/``dy_max`` (over the in-frame sources,
        None if there are none), ``reach_up``/``reach_down``, ``pixels``.
    """
    mx = np.asarray(map_x, dtype=np.float64)
    my = np.asarray(map_y, dtype=np.float64)
    if mx.ndim != 2 or mx.shape != my.shape:
        raise ValueError(f"map_x and map_y must be 2-D of the same shape (got {mx.shape} and {my.shape})")
    h, w = mx.shape
    if w > X0_MAX:
        raise ValueError(f"width {w} exceeds {X0_MAX}: the fill word's column 2047 must lie outside the frame")
    up, down = reach(n_lines)
    with np.errstate(invalid="ignore"):
        outside = ~(np.isfinite(mx) & np.isfinite(my) & (mx >= 0) & (my >= 0) & (mx <= w - 1) & (my <= h - 1))
    qx = np.floor(np.where(outside, 0.0, mx) * ONE + 0.5).astype(np.int64)
    qy = np.floor(np.where(outside, 0.0, my) * ONE + 0.5).astype(np.int64)
    x0 = qx >> FRAC_BITS
    fx = qx & F_MAX
    y0 = qy >> FRAC_BITS
    fy = qy & F_MAX
    dy = y0 - np.arange(h, dtype=np.int64)[:, None]
    inside = ~outside
    beyond = inside & ((dy < -up) | (dy > down))
    unrepresentable = inside & ((dy < DY_MIN) | (dy > DY_MAX))
    fill = outside | unrepresentable | (beyond if fill_beyond_reach else False)
    table = pack_words(np.where(fill, X0_MAX, x0), np.where(fill, 0, dy), np.where(fill, 0, fx), np.where(fill, 0, fy))
    dys = dy[inside]
    stats = {
        "pixels": int(h * w),
        "filled": int(fill.sum()),
        "outside": int(outside.sum()),
        "beyond_reach": int(beyond.sum()),
        "dy_min": int(dys.min()) if dys.size else None,
        "dy_max": int(dys.max()) if dys.size else None,
        "reach_up": up,
        "reach_down": down,
    }
    return table, stats


@njit(cache=True, nogil=True, boundscheck=False)
def _decode(word, y, w, h, reach_up, span):
    # -> (status, x0, y0, x1, y1, fx, fy); status 0 = interpolate, 1 = fill, 2 = fill + reach flag.
    # Unsigned compares fold the two-sided tests (dy in reach, 0 <= y0 < H) into one each.
    x0 = np.intp(word >> np.uint32(21))
    dy = np.intp(((word >> np.uint32(12)) & np.uint32(0x1FF)) ^ np.uint32(0x100)) - 0x100
    fx = np.int32((word >> np.uint32(6)) & np.uint32(63))
    fy = np.int32(word & np.uint32(63))
    y0 = y + dy
    if np.uint32(dy + reach_up) > span:
        return 2, 0, 0, 0, 0, 0, 0
    if x0 >= w or np.uint32(y0) >= np.uint32(h):
        return 1, 0, 0, 0, 0, 0, 0
    # Border rule: the last column/row has no right/lower neighbour (replicate).
    x1 = x0 + 1
    if x0 == w - 1:
        fx = 0
        x1 = x0
    y1 = y0 + 1
    if y0 == h - 1:
        fy = 0
        y1 = y0
    return 0, x0, y0, x1, y1, fx, fy


@njit(cache=True, nogil=True, boundscheck=False)
def _remap_mono(src, table, out, reach_up, reach_down, fill):
    h, w = src.shape
    span = np.uint32(reach_up + reach_down)
    count = 0
    first = -1
    for y in range(h):
        trow = table[y]
        orow = out[y]
        for x in range(w):
            st, x0, y0, x1, y1, fx, fy = _decode(trow[x], y, w, h, reach_up, span)
            if st != 0:
                if st == 2:
                    if count == 0:
                        first = y * w + x
                    count += 1
                orow[x] = fill[0]
                continue
            gx = np.int32(64) - fx
            gy = np.int32(64) - fy
            r0 = src[y0]
            r1 = src[y1]
            # A·S + B·T + C·U + D·V regrouped per row: exact in integers, same sum.
            top = np.int32(r0[x0]) * gx + np.int32(r0[x1]) * fx
            bot = np.int32(r1[x0]) * gx + np.int32(r1[x1]) * fx
            orow[x] = np.uint8((top * gy + bot * fy + np.int32(2048)) >> np.int32(12))
    return count, first


@njit(cache=True, nogil=True, boundscheck=False)
def _remap_rgb(src, table, out, reach_up, reach_down, fill):
    h, w, nc = src.shape
    span = np.uint32(reach_up + reach_down)
    count = 0
    first = -1
    for y in range(h):
        trow = table[y]
        orow = out[y]
        for x in range(w):
            st, x0, y0, x1, y1, fx, fy = _decode(trow[x], y, w, h, reach_up, span)
            if st != 0:
                if st == 2:
                    if count == 0:
                        first = y * w + x
                    count += 1
                for c in range(nc):
                    orow[x, c] = fill[c]
                continue
            gx = np.int32(64) - fx
            gy = np.int32(64) - fy
            r0 = src[y0]
            r1 = src[y1]
            for c in range(nc):
                top = np.int32(r0[x0, c]) * gx + np.int32(r0[x1, c]) * fx
                bot = np.int32(r1[x0, c]) * gx + np.int32(r1[x1, c]) * fx
                orow[x, c] = np.uint8((top * gy + bot * fy + np.int32(2048)) >> np.int32(12))
    return count, first


def remap_model(frame, table, *, n_lines: int = 256, fill=0, return_flags: bool = False):
    """Run the remap core's arithmetic on one frame.

    Parameters
    ----------
    frame : np.ndarray
        uint8, H×W (mono8, ``DATA_W = 8``) or H×W×3 (RGB888, ``DATA_W = 24``; each
        channel interpolated alone).
    table : np.ndarray
        uint32 coefficient words, H×W (the output has the input's size).
    n_lines : int
        The core's ``N_LINES``; sets the reach ``−(N_LINES/2 − 1) ≤ dy ≤ N_LINES/2 − 2``.
    fill : int or sequence of 3 ints
        ``cfg_fill``: the value written where a pixel is filled (per channel for RGB; an
        int is used for all three channels).
    return_flags : bool
        Also return a dict of flags.

    Returns
    -------
    out : np.ndarray
        Same shape and dtype as ``frame``.
    flags : dict, only with ``return_flags``
        ``reach_error`` (bool, the core's ``status_err[3]``), ``reach_pixels`` (count),
        ``first_reach_pixel`` ((x, y) or None).

    Notes
    -----
    Per output pixel (x, y) with word fields x0 (u11), dy (s9), fx, fy (u6), y0 = y + dy:

    1. Fill (``cfg_fill``) when ``dy < −REACH_UP`` or ``dy > REACH_DOWN`` (also sets the
       reach flag — whatever the other fields say), ``x0 ≥ W``, ``y0 < 0`` or ``y0 ≥ H``.
    2. Borders: ``fx := 0`` when ``x0 = W − 1``, ``fy := 0`` when ``y0 = H − 1``
       (= replicating the last column/row).
    3. Weights (eq. 2.4–2.7, 1 = 64): S = (64−fx)(64−fy), T = (64−fx)fy, U = fx(64−fy),
       V = fx·fy; S+T+U+V = 4096 (13 bits each).
    4. ``P = (A·S + B·T + C·U + D·V + 2048) >> 12`` (eq. 2.3; round half up, always 0…255)
       with A = I[y0][x0], B = I[y0+1][x0], C = I[y0][x0+1], D = I[y0+1][x0+1].

    The model has no latency: the RTL's line delay (≈ REACH_DOWN + 2 lines) and its
    stall behaviour do not change the pixel values, only when they appear.
    """
    frame = np.asarray(frame)
    table = np.asarray(table)
    if frame.dtype != np.uint8:
        raise ValueError(f"frame must be uint8 (mono8 or RGB888), got dtype {frame.dtype}")
    if frame.ndim == 2:
        src = frame[:, :, None]
    elif frame.ndim == 3 and frame.shape[2] == 3:
        src = frame
    else:
        raise ValueError(f"frame must be H×W (mono8) or H×W×3 (RGB888), got shape {frame.shape}")
    h, w = frame.shape[:2]
    if h < 1 or w < 1:
        raise ValueError(f"frame must not be empty, got shape {frame.shape}")
    if table.dtype != np.uint32:
        raise ValueError(f"table must be uint32 coefficient words, got dtype {table.dtype}")
    if table.shape != (h, w):
        raise ValueError(f"table shape {table.shape} does not match the image size (H, W) = {(h, w)}")
    up, down = reach(n_lines)
    nc = src.shape[2]
    fill_arr = np.broadcast_to(np.asarray(fill, dtype=np.int64), (nc,)) if np.ndim(fill) == 0 else np.asarray(fill, dtype=np.int64)
    if fill_arr.shape != (nc,) or fill_arr.min() < 0 or fill_arr.max() > 255:
        raise ValueError(f"fill must be an int 0..255 or {nc} such values, got {fill!r}")
    fill_u8 = np.ascontiguousarray(fill_arr, dtype=np.uint8)
    src = np.ascontiguousarray(src)
    tab = np.ascontiguousarray(table)
    if frame.ndim == 2:
        src = np.ascontiguousarray(frame)
        out = np.empty_like(src)
        count, first = _remap_mono(src, tab, out, up, down, fill_u8)
    else:
        out = np.empty_like(src)
        count, first = _remap_rgb(src, tab, out, up, down, fill_u8)
    if not return_flags:
        return out
    flags = {
        "reach_error": bool(count > 0),
        "reach_pixels": int(count),
        "first_reach_pixel": (int(first % w), int(first // w)) if count else None,
    }
    return out, flags
