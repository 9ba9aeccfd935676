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

import cv2
import numpy as np
from numba import njit

from tarmac.models.bilinear import bilinear_px

#: Fraction bits per axis, fixed by the word format (datasheet "Coefficient word").
FRAC_BITS = 6
ONE = 1 << FRAC_BITS  # 64: the "1" of eq. 2.4–2.7
#: Canonical fill word: x0 = 2047, dy = 0, fx = fy = 0 (outside every frame ≤ 2047 wide).
FILL_WORD = 0xFFE00000

#: The coefficient word's fields: name -> (lsb, width, signed). The one description of the
#: format: pack/unpack and the limits below use it, and tests/rtl/test_remap_params.py
#: checks the RTL's slices against it.
WORD_FIELDS = {"x0": (21, 11, False), "dy": (12, 9, True), "fx": (6, 6, False), "fy": (0, 6, False)}

X0_MAX = (1 << WORD_FIELDS["x0"][1]) - 1  # 2047
DY_MIN, DY_MAX = -(1 << (WORD_FIELDS["dy"][1] - 1)), (1 << (WORD_FIELDS["dy"][1] - 1)) - 1  # −256 … 255
F_MAX = ONE - 1  # 63


class ParamSpec:
    """Range of one core parameter: ``lo .. hi``, optionally a power of two or a multiple."""

    def __init__(self, lo: int, hi: int, *, pow2: bool = False, multiple: int = 1,
                 meaning: str = "") -> None:
        self.lo, self.hi, self.pow2, self.multiple, self.meaning = lo, hi, pow2, multiple, meaning

    def ok(self, v: int) -> bool:
        return (self.lo <= v <= self.hi and v % self.multiple == 0
                and (not self.pow2 or v & (v - 1) == 0))

    def describe(self) -> str:
        kind = "a power of two" if self.pow2 else (
            f"a multiple of {self.multiple}" if self.multiple > 1 else "an integer")
        return f"{kind} within {self.lo}..{self.hi}"


#: The core's parameter ranges: what tarmac_remap.sv supports (its $fatal checks say the
#: same; tests/rtl/test_remap_params.py elaborates both sides of every bound, and checks
#: the datasheet's table). N_LINES stops at 512 because the word's s9 dy cannot ask for
#: more (REACH_UP = 255 at 512 lines).
PARAMS = {
    "DATA_W": ParamSpec(8, 32, multiple=8, meaning="pixel width: 8 = mono8, 24 = RGB888"),
    "MAX_W": ParamSpec(4, 2048, multiple=2, meaning="largest run-time width"),
    "MAX_H": ParamSpec(1, 4096, meaning="largest run-time height"),
    "N_LINES": ParamSpec(8, 512, pow2=True, meaning="lines in the circular buffer"),
}


def check_params(**params: int) -> dict[str, int]:
    """Validate core parameters against :data:`PARAMS`; return them as ints.

    >>> check_params(N_LINES=256)
    {'N_LINES': 256}

    Raises
    ------
    ValueError
        Naming the parameter out of range, its value and the range.
    """
    out = {}
    for name, v in params.items():
        if name not in PARAMS:
            raise ValueError(f"unknown remap parameter {name!r} (known: {', '.join(PARAMS)})")
        spec = PARAMS[name]
        if isinstance(v, bool) or int(v) != v or not spec.ok(int(v)):
            raise ValueError(f"{name} must be {spec.describe()}, got {v!r}")
        out[name] = int(v)
    return out


def reach(n_lines: int) -> tuple[int, int]:
    """Return ``(REACH_UP, REACH_DOWN)`` of a core with ``n_lines`` buffer lines.

    ``REACH_UP = N_LINES/2 − 1``, ``REACH_DOWN = N_LINES/2 − 2`` (datasheet "Parameters");
    ``n_lines`` is checked against :data:`PARAMS` (a power of two within 8..512).
    """
    n = check_params(N_LINES=n_lines)["N_LINES"]
    return n // 2 - 1, n // 2 - 2


def pack_words(x0, dy, fx, fy) -> np.ndarray:
    """Pack fields into coefficient words (uint32, broadcast shape of the inputs).

    Raises
    ------
    ValueError
        If a field is outside its range: x0 0…2047, dy −256…255, fx/fy 0…63.
    """
    vals = {"x0": x0, "dy": dy, "fx": fx, "fy": fy}
    w = np.zeros(np.broadcast(*(np.asarray(v) for v in vals.values())).shape, dtype=np.int64)
    for name, (lsb, width, signed) in WORD_FIELDS.items():
        a = np.asarray(vals[name], dtype=np.int64)
        lo, hi = (-(1 << (width - 1)), (1 << (width - 1)) - 1) if signed else (0, (1 << width) - 1)
        if a.size and (a.min() < lo or a.max() > hi):
            raise ValueError(f"{name} out of range {lo}..{hi} (got {a.min()}..{a.max()})")
        w = w | ((a & ((1 << width) - 1)) << lsb)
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
    out = []
    for lsb, width, signed in WORD_FIELDS.values():
        f = (w >> lsb) & ((1 << width) - 1)
        out.append(np.where(f >= (1 << (width - 1)), f - (1 << width), f) if signed else f)
    x0, dy, fx, fy = out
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
        whether or not they were filled), ``beyond_format`` (in-frame sources whose dy
        does not fit s9, always filled), ``dy_min``/``dy_max`` (over the in-frame sources,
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
        "beyond_format": int(unrepresentable.sum()),
        "dy_min": int(dys.min()) if dys.size else None,
        "dy_max": int(dys.max()) if dys.size else None,
        "reach_up": up,
        "reach_down": down,
    }
    return table, stats


# The engine works a row at a time in three loops, so that two of them vectorise (SIMD):
#   1. decode the row's words into a flat source index (−1 = fill) and the two
#      fractions, with the fill tests and the border rule applied (branch-free);
#   2. gather one 32-bit "quad" per pixel — the four neighbours A, C, B, D packed
#      into one word by _quads beforehand — the only scalar loop;
#   3. weights and sum (eq. 2.3–2.7), regrouped per row as
#      ((A·(64−fx) + C·fx)·(64−fy) + (B·(64−fx) + D·fx)·fy + 2048) >> 12,
#      which is exactly the datasheet's A·S + B·T + C·U + D·V in integers.
# At the last column/row the quad repeats A (resp. A, C): the border rule has already
# made the weight of the missing neighbour zero, so its value never counts.


@njit(cache=True, nogil=True, boundscheck=False)
def _quads(plane, q):
    # plane: H×W uint8; q: H×W uint32 = A | C<<8 | B<<16 | D<<24 (the four neighbours).
    h, w = plane.shape
    for y in range(h):
        y1 = y + 1 if y < h - 1 else y
        r0 = plane[y]
        r1 = plane[y1]
        qr = q[y]
        for x in range(w - 1):
            qr[x] = (np.uint32(r0[x]) | (np.uint32(r0[x + 1]) << np.uint32(8))
                     | (np.uint32(r1[x]) << np.uint32(16)) | (np.uint32(r1[x + 1]) << np.uint32(24)))
        x = w - 1
        qr[x] = (np.uint32(r0[x]) | (np.uint32(r0[x]) << np.uint32(8))
                 | (np.uint32(r1[x]) << np.uint32(16)) | (np.uint32(r1[x]) << np.uint32(24)))


@njit(cache=True, nogil=True, boundscheck=False)
def _decode_row(trow, y, w, h, stride, reach_up, span, idx, frac):
    # Fill tests (datasheet step 1) and border rule (step 2) for one output row.
    # idx[x] = y0·stride + x0, or −1 for fill; frac[x] = fx << 6 | fy after the border rule.
    # Returns how many words have dy beyond the reach.
    count = np.int32(0)
    for x in range(w):
        word = trow[x]
        x0 = np.int32(word >> np.uint32(21))
        dy = np.int32(((word >> np.uint32(12)) & np.uint32(0x1FF)) ^ np.uint32(0x100)) - np.int32(0x100)
        fx = word & np.uint32(0xFC0)
        fy = word & np.uint32(0x3F)
        y0 = np.int32(y) + dy
        # Unsigned compares fold the two-sided tests (−REACH_UP ≤ dy ≤ REACH_DOWN, 0 ≤ y0 < H).
        in_reach = np.uint32(dy + np.int32(reach_up)) <= span
        ok = in_reach & (x0 < np.int32(w)) & (np.uint32(y0) < np.uint32(h))
        count += np.int32(not in_reach)
        fx = fx if x0 < np.int32(w - 1) else np.uint32(0)
        fy = fy if y0 < np.int32(h - 1) else np.uint32(0)
        idx[x] = (y0 * np.int32(stride) + x0) if ok else np.int32(-1)
        frac[x] = fx | fy
    return count


@njit(cache=True, nogil=True, boundscheck=False)
def _gather(qf, idx, g):
    for x in range(idx.shape[0]):
        i = idx[x]
        g[x] = qf[i] if i >= 0 else np.uint32(0)


@njit(cache=True, nogil=True, boundscheck=False)
def _first_reach(table, reach_up, span):
    h, w = table.shape
    for y in range(h):
        for x in range(w):
            dy = np.int32(((table[y, x] >> np.uint32(12)) & np.uint32(0x1FF)) ^ np.uint32(0x100)) - np.int32(0x100)
            if np.uint32(dy + np.int32(reach_up)) > span:
                return y * w + x
    return -1


@njit(cache=True, nogil=True, boundscheck=False)
def _combine(g, frac, idx, fill, orow):
    # Weights and sum (datasheet steps 3–4) for one row, by the shared bilinear model
    # (tarmac.models.bilinear: the arithmetic of rtl/common/tarmac_bilinear.sv); vectorises.
    for x in range(orow.shape[0]):
        v = g[x]
        fx = np.int32(frac[x] >> np.uint32(6))
        fy = np.int32(frac[x] & np.uint32(63))
        p = np.uint8(bilinear_px(np.int32(v & np.uint32(255)), np.int32((v >> np.uint32(16)) & np.uint32(255)),
                                 np.int32((v >> np.uint32(8)) & np.uint32(255)), np.int32(v >> np.uint32(24)),
                                 fx, fy))
        orow[x] = p if idx[x] >= 0 else fill


@njit(cache=True, nogil=True, boundscheck=False)
def _plane_quads(planes):
    # The 2×2 quads of every plane, (planes, H·W) words: what the interpolation reads.
    h, w = planes[0].shape
    q = np.empty((len(planes), h * w), np.uint32)
    for c in range(len(planes)):
        _quads(planes[c], q[c].reshape(h, w))
    return q


@njit(cache=True, nogil=True, boundscheck=False)
def _interpolate_row(q, idx, frac, g, fill, outs, y, w):
    # Pixels 0..w-1 of output row y of every plane from their decoded source indices and
    # fractions (the warp interpolates only the part of the row its caller keeps).
    for c in range(q.shape[0]):
        _gather(q[c], idx[:w], g[:w])
        _combine(g[:w], frac[:w], idx[:w], fill[c], outs[c][y][:w])


@njit(cache=True, nogil=True, boundscheck=False)
def _remap_planes(planes, table, outs, reach_up, reach_down, fill):
    # planes, outs: tuples of H×W uint8 planes (1 for mono8, 3 for RGB888: each channel
    # is interpolated alone, with the same words). Returns (reach count, first index).
    h, w = planes[0].shape
    span = np.uint32(reach_up + reach_down)
    q = _plane_quads(planes)
    idx = np.empty(w, np.int32)
    frac = np.empty(w, np.uint32)
    g = np.empty(w, np.uint32)
    count = 0
    for y in range(h):
        count += _decode_row(table[y], y, w, h, w, reach_up, span, idx, frac)
        _interpolate_row(q, idx, frac, g, fill, outs, y, w)
    first = _first_reach(table, reach_up, span) if count else -1
    return count, first


#: Bit 31 of a decoded pixel's ``frac`` word: the pixel is filled (no source).
_FILL_FLAG = np.uint32(0x80000000)


@njit(cache=True, nogil=True, boundscheck=False)
def _decode_table(table, reach_up, reach_down, idx, frac):
    # Steps 1-2 of every word (_decode_row, row by row), kept for the whole frame: a fill
    # pixel gets source index 0 (a valid address: the gather needs no test) and the fill flag
    # in frac. Returns (reach count, first index).
    h, w = table.shape
    span = np.uint32(reach_up + reach_down)
    count = 0
    first = -1
    for y in range(h):
        irow = idx[y]
        frow = frac[y]
        k = _decode_row(table[y], y, w, h, w, reach_up, span, irow, frow)
        if k and first < 0:
            first = y * w + _first_reach(table[y:y + 1], reach_up, span)
        count += k
        for x in range(w):
            f = irow[x] < 0
            frow[x] = _FILL_FLAG if f else frow[x]
            irow[x] = 0 if f else irow[x]
    return count, first


@njit(cache=True, nogil=True, boundscheck=False)
def _remap_decoded(planes, idx, frac, outs, fill):
    # Steps 3-4 from a decoded table (_decode_table): per row and plane, the branch-free
    # gather of the 2x2 quads (vectorises) and the weights and sum of _combine.
    h, w = planes[0].shape
    q = _plane_quads(planes)
    nc = q.shape[0]
    gs = np.empty((nc, w), np.uint32)
    for y in range(h):
        irow = idx[y]
        frow = frac[y]
        if nc == 3:
            # the three planes' quads in one loop: each index read once, three loads in
            # flight (RGB 1024x768: the gathers 4.9 -> 3.0 ms)
            q0, q1, q2 = q[0], q[1], q[2]
            g0, g1, g2 = gs[0], gs[1], gs[2]
            for x in range(w):
                i = irow[x]
                g0[x] = q0[i]
                g1[x] = q1[i]
                g2[x] = q2[i]
        else:
            for c in range(nc):
                qc = q[c]
                gc = gs[c]
                for x in range(w):
                    gc[x] = qc[irow[x]]
        for c in range(nc):
            g = gs[c]
            orow = outs[c][y]
            fc = fill[c]
            for x in range(w):
                v = g[x]
                fr = frow[x]
                p = np.uint8(bilinear_px(np.int32(v & np.uint32(255)), np.int32((v >> np.uint32(16)) & np.uint32(255)),
                                         np.int32((v >> np.uint32(8)) & np.uint32(255)), np.int32(v >> np.uint32(24)),
                                         np.int32((fr >> np.uint32(6)) & np.uint32(63)), np.int32(fr & np.uint32(63))))
                orow[x] = p if fr < _FILL_FLAG else fc


class DecodedTable:
    """A coefficient table with every word's fill tests and border rule done once (steps 1-2
    of :func:`remap_model`) for a core with ``n_lines`` lines: pass it to :func:`remap_model`
    instead of the words when the same table remaps every frame of a sequence (the
    registration's tables in ``tarmac run``). ``words`` is the table itself (what the RTL
    reads); the decoded form is 8 bytes per pixel."""

    def __init__(self, table, n_lines: int = 256):
        t = np.asarray(table)
        if t.dtype != np.uint32 or t.ndim != 2:
            raise ValueError(f"table must be uint32 coefficient words H×W, got {t.dtype} {t.shape}")
        self.words = np.ascontiguousarray(t)
        self.n_lines = int(n_lines)
        up, down = reach(self.n_lines)
        h, w = t.shape
        self.idx = np.empty((h, w), np.int32)
        self.frac = np.empty((h, w), np.uint32)
        self.reach_pixels, self.first_reach = _decode_table(self.words, up, down, self.idx, self.frac)

    @property
    def shape(self):
        return self.words.shape


def check_frame_and_table(frame, table) -> tuple[np.ndarray, np.ndarray, int]:
    """Check an image and its coefficient table as the core takes them (model and RTL alike).

    Returns ``(frame, table, channels)`` as arrays; raises ValueError naming what is wrong.
    """
    frame = np.asarray(frame)
    table = np.asarray(table)
    if frame.dtype != np.uint8:
        raise ValueError(f"frame must be uint8 (mono8 or RGB888), got dtype {frame.dtype}")
    if frame.ndim == 2:
        nc = 1
    elif frame.ndim == 3 and frame.shape[2] == 3:
        nc = 3
    else:
        raise ValueError(f"frame must be H×W (mono8) or H×W×3 (RGB888), got shape {frame.shape}")
    h, w = frame.shape[:2]
    if h < 1 or w < 1:
        raise ValueError(f"frame must not be empty, got shape {frame.shape}")
    if table.dtype != np.uint32:
        raise ValueError(f"table must be uint32 coefficient words, got dtype {table.dtype}")
    if table.shape != (h, w):
        raise ValueError(f"table shape {table.shape} does not match the image size (H, W) = {(h, w)}: "
                         "the table must have the image's size")
    return frame, table, nc


def remap_model(frame, table, *, n_lines: int = 256, fill=0, return_flags: bool = False):
    """Run the remap core's arithmetic on one frame.

    Parameters
    ----------
    frame : np.ndarray
        uint8, H×W (mono8, ``DATA_W = 8``) or H×W×3 (RGB888, ``DATA_W = 24``; each
        channel interpolated alone).
    table : np.ndarray or DecodedTable
        uint32 coefficient words, H×W (the output has the input's size), or the same words
        decoded once by :class:`DecodedTable` (for ``n_lines``; the same output and flags).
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
    decoded = table if isinstance(table, DecodedTable) else None
    frame, table, nc = check_frame_and_table(frame, table if decoded is None else decoded.words)
    h, w = frame.shape[:2]
    up, down = reach(n_lines)
    if decoded is not None and decoded.n_lines != n_lines:
        raise ValueError(f"the table was decoded for n_lines = {decoded.n_lines}, not {n_lines}")
    fill_arr = np.broadcast_to(np.asarray(fill, dtype=np.int64), (nc,)) if np.ndim(fill) == 0 else np.asarray(fill, dtype=np.int64)
    if fill_arr.shape != (nc,) or fill_arr.min() < 0 or fill_arr.max() > 255:
        raise ValueError(f"fill must be an int 0..255 or {nc} such values, got {fill!r}")
    fill_u8 = np.ascontiguousarray(fill_arr, dtype=np.uint8)
    if decoded is None:
        decoded = DecodedTable(table, n_lines)
    count, first = decoded.reach_pixels, decoded.first_reach
    if frame.ndim == 2:
        out = np.empty((h, w), np.uint8)
        _remap_decoded((np.ascontiguousarray(frame),), decoded.idx, decoded.frac, (out,), fill_u8)
    else:
        # Planar in the kernel: cv2.split/merge are SIMD copies, and the planes let the
        # arithmetic loop vectorise.
        planes = tuple(np.ascontiguousarray(p) for p in cv2.split(np.ascontiguousarray(frame)))
        outs = tuple(np.empty((h, w), np.uint8) for _ in range(3))
        _remap_decoded(planes, decoded.idx, decoded.frac, outs, fill_u8)
        out = cv2.merge(outs)
    if not return_flags:
        return out
    flags = {
        "reach_error": bool(count > 0),
        "reach_pixels": int(count),
        "first_reach_pixel": (int(first % w), int(first // w)) if count else None,
    }
    return out, flags
