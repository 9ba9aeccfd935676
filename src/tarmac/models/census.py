"""Bit-exact golden model of ``tarmac_census``: Census-transform stereo disparity (§2.8, §4.6).

The contract is ``docs/cores/census.md``. In short, for a rectified pair (left L, right R,
8-bit grey, same size) and a :class:`StereoConfig`:

1. **Census code** of every pixel whose ``WIN_W x WIN_H`` window lies inside the image: one
   bit per window pixel except the centre, ``1`` when that pixel is darker than the centre
   (``p < c``), first bit (raster order: top row first, left to right) in the MSB.
   ``NB = WIN_W*WIN_H - 1`` bits (24, 48, 62).
2. **Cost** ``C(x, y, d) = popcount(CL(x, y) ^ CR(x - d, y))``, ``d = 0 … D-1``; a cost whose
   left or right code is missing (window off the image) is ``NB``, the worst match.
3. **Aggregation** (option): ``none`` (the thesis's core); ``box``: sum over a
   ``(2b+1)²`` box; ``sgm``: semi-global path costs (Hirschmüller's recurrence, integer P1, P2)
   along 1 … 4 *causal* paths (left→right, top→bottom, top-left→bottom-right,
   top-right→bottom-left: the ones a raster stream can follow) summed.
4. **Winner-take-all** ``dL = argmin_d S(d)`` (ties: the smallest d).
5. **Invalid** (output 0) at the left border ``x < rx + b + D - 1`` (the full range cannot be
   searched), where the window or box leaves the image, when the **uniqueness** test fails
   (``100 * S2 <= (100 + U) * S(dL)``, ``S2`` the best cost with ``|d - dL| > 1``), or when the
   **left-right check** fails: the right image's own winner ``dR(xr) = argmin_d S(xr + d, d)``
   (over the columns that exist) at ``xr = x - dL`` differs from ``dL`` by more than ``LR``.
6. **Sub-pixel**: parabola through ``S(dL-1), S(dL), S(dL+1)``, the offset in 1/16 px rounded
   half away from zero: ``q = (16|m-p| + den) // (2 den)``, ``den = m + p - 2 S(dL)``
   (``q = 0`` when ``den = 0`` or dL is 0 or D-1); output ``16 dL ± q``, and at least 1 so
   that 0 keeps meaning invalid (OpenCV's ×16 convention, ``uint16``).
7. **Median** (option): 3×3 median of the ×16 map (invalid zeros included), 0 on the map's
   one-pixel frame.
8. The last ``shift_y`` rows and ``shift_x`` columns are 0: the core never outputs them
   (with the left-right check ``shift_y`` is one more: the core delays its map by a row).

:func:`stereo_model` returns the map aligned with the left image. The RTL streams the same
map delayed by ``(shift_x, shift_y)`` pixels (its windows are anchored at the newest pixel, so
it never waits for rows after the frame): :func:`to_stream` gives that frame.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

#: Census windows the core supports (width, height).
WINDOWS = ((5, 5), (7, 7), (9, 7))
AGGREGATIONS = ("none", "box", "sgm")
#: SGM paths in the order they are added (``paths = k`` uses the first k).
SGM_PATHS = ("left-right", "top-bottom", "topleft-bottomright", "topright-bottomleft")
D_MIN, D_MAX = 16, 128
INVALID = 0


@dataclass(frozen=True)
class StereoConfig:
    """Parameters of the core (RTL parameters and per-frame ``cfg_*`` settings).

    Attributes
    ----------
    disparities : int
        D, disparities searched in parallel: a multiple of 8 in 16 … 128 (RTL ``D``).
    window : tuple
        Census window (width, height), one of :data:`WINDOWS` (RTL ``WIN_W``, ``WIN_H``).
    aggregation : str
        ``none``, ``box`` or ``sgm`` (RTL ``AGG``).
    box_radius : int
        b of the ``(2b+1)²`` box, 1 … 3 (``box`` only).
    paths : int
        SGM paths 1 … 4 (``sgm`` only), see :data:`SGM_PATHS`.
    p1, p2 : int
        SGM penalties for a disparity step of 1 and of more than 1, 0 … 63, ``p1 <= p2``.
    uniqueness : int
        U in percent, 0 … 100; 0 switches the test off.
    lr_max : int
        Largest accepted ``|dL - dR|``, 0 … 3; -1 switches the left-right check off.
    subpixel : bool
        Parabola refinement in 1/16 px (off: ``16 dL``).
    median : bool
        3×3 median post-filter.
    """

    disparities: int = 64
    window: tuple = (9, 7)
    aggregation: str = "none"
    box_radius: int = 2
    paths: int = 2
    p1: int = 4
    p2: int = 24
    uniqueness: int = 0
    lr_max: int = -1
    subpixel: bool = True
    median: bool = True
    _checked: bool = field(default=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "window", tuple(int(v) for v in self.window))
        check_config(self)

    @property
    def bits(self) -> int:
        """NB, bits of a census code (also the cost of a missing match)."""
        return self.window[0] * self.window[1] - 1

    @property
    def agg_radius(self) -> int:
        """b: extra border of the aggregation (box only)."""
        return self.box_radius if self.aggregation == "box" else 0

    @property
    def shift_x(self) -> int:
        """Columns by which the RTL's output stream lags the left image."""
        return self.window[0] // 2 + self.agg_radius + (1 if self.median else 0)

    @property
    def shift_y(self) -> int:
        """Rows by which the RTL's output stream lags the left image (the left-right check
        holds its results for one row: a left pixel's check waits for right winners up to
        D-1 columns to its right, and a row's last D-1 of them end with the row)."""
        return (self.window[1] // 2 + self.agg_radius + (1 if self.median else 0)
                + (1 if self.lr_max >= 0 else 0))

    @property
    def left_border(self) -> int:
        """First column (aligned with the left image) that can hold a valid disparity."""
        return self.window[0] // 2 + self.agg_radius + self.disparities - 1

    def label(self) -> str:
        """Short name of the setting, as the accuracy table prints it."""
        w = f"{self.window[0]}x{self.window[1]}"
        agg = {"none": "", "box": f" box{2 * self.box_radius + 1}",
               "sgm": f" sgm{self.paths}"}[self.aggregation]
        return f"census {w}{agg} D{self.disparities}"


def check_config(cfg: StereoConfig) -> None:
    """Raise ValueError naming the first parameter out of its range (one place for all)."""
    d = cfg.disparities
    if not isinstance(d, (int, np.integer)) or d % 8 or not D_MIN <= d <= D_MAX:
        raise ValueError(f"disparities must be a multiple of 8 in {D_MIN} … {D_MAX} (got {d})")
    if tuple(cfg.window) not in WINDOWS:
        raise ValueError(f"window must be one of {', '.join(f'{a}x{b}' for a, b in WINDOWS)} (got {cfg.window})")
    if cfg.aggregation not in AGGREGATIONS:
        raise ValueError(f"aggregation must be one of {', '.join(AGGREGATIONS)} (got '{cfg.aggregation}')")
    if not 1 <= cfg.box_radius <= 3:
        raise ValueError(f"box_radius must be 1 … 3 (got {cfg.box_radius})")
    if not 1 <= cfg.paths <= 4:
        raise ValueError(f"paths must be 1 … 4 (got {cfg.paths})")
    if not (0 <= cfg.p1 <= cfg.p2 <= 63):
        raise ValueError(f"SGM penalties need 0 <= p1 <= p2 <= 63 (got p1={cfg.p1}, p2={cfg.p2})")
    if not 0 <= cfg.uniqueness <= 100:
        raise ValueError(f"uniqueness must be 0 … 100 percent (got {cfg.uniqueness})")
    if not -1 <= cfg.lr_max <= 3:
        raise ValueError(f"lr_max must be -1 (off) or 0 … 3 (got {cfg.lr_max})")


def parse_window(text: str) -> tuple[int, int]:
    """``"7x7"`` -> ``(7, 7)``; ValueError for anything that is not a supported window."""
    try:
        w, h = (int(v) for v in str(text).lower().split("x"))
    except ValueError:
        raise ValueError(f"window must be WxH, one of {', '.join(f'{a}x{b}' for a, b in WINDOWS)} "
                         f"(got '{text}')") from None
    if (w, h) not in WINDOWS:
        raise ValueError(f"window must be one of {', '.join(f'{a}x{b}' for a, b in WINDOWS)} (got '{text}')")
    return w, h


# --------------------------------------------------------------------------- kernels


@njit(cache=True)
def _popcount64(v):
    # SWAR popcount; LLVM turns this idiom into the CPU's popcnt instruction.
    v = v - ((v >> np.uint64(1)) & np.uint64(0x5555555555555555))
    v = (v & np.uint64(0x3333333333333333)) + ((v >> np.uint64(2)) & np.uint64(0x3333333333333333))
    v = (v + (v >> np.uint64(4))) & np.uint64(0x0F0F0F0F0F0F0F0F)
    return (v * np.uint64(0x0101010101010101)) >> np.uint64(56)


@njit(cache=True)
def _census(img, ww, wh):
    """Census codes (uint64 H×W); 0 where the window leaves the image."""
    h, w = img.shape
    rx, ry = ww // 2, wh // 2
    n = w - 2 * rx
    out = np.zeros((h, w), np.uint64)
    if n <= 0:
        return out
    acc = np.zeros(n, np.uint64)
    byte = np.zeros(n, np.uint8)
    # Loops over slices from 0: Numba then knows no index is negative (no wrap-around code)
    # and LLVM vectorises them, one window offset at a time over the whole row. The bits
    # are gathered eight at a time in bytes (64 lanes per AVX-512 operation, against 8 for
    # 64-bit words) and only whole bytes are shifted into the 64-bit codes.
    for y in range(ry, h - ry):
        c = img[y, rx:w - rx]
        for x in range(n):
            acc[x] = 0
        k = 0
        for j in range(-ry, ry + 1):
            for i in range(-rx, rx + 1):
                if i == 0 and j == 0:
                    continue
                src = img[y + j, rx + i:rx + i + n]
                for x in range(n):
                    byte[x] = (byte[x] << np.uint8(1)) | np.uint8(src[x] < c[x])
                k += 1
                if k == 8:
                    for x in range(n):
                        acc[x] = (acc[x] << np.uint64(8)) | np.uint64(byte[x])
                        byte[x] = 0
                    k = 0
        if k:
            for x in range(n):
                acc[x] = (acc[x] << np.uint64(k)) | np.uint64(byte[x])
                byte[x] = 0
        o = out[y, rx:w - rx]
        for x in range(n):
            o[x] = acc[x]
    return out


@njit(cache=True)
def _cost_row(cl, cr, y, rx, w, dmax, nb, out):
    """out[x, d] = C(x, y, d) for every column (NB where a code is missing)."""
    ref = cr[y]
    for x in range(w):
        o = out[x]
        top = 0
        if rx <= x <= w - 1 - rx:
            top = min(dmax, x - rx + 1)  # right codes exist down to column rx
            a = cl[y, x]
            r = ref[x - top + 1:x + 1][::-1]   # r[d] = CR(x - d), indices from 0 (vectorises)
            for d in range(top):
                o[d] = _popcount64(a ^ r[d])
        for d in range(top, dmax):
            o[d] = nb


@njit(cache=True)
def _sgm_step(c_row, prev, pmin, p1, p2, dmax, out):
    """One SGM path step for one pixel: out[d] from its predecessor's costs ``prev``.

    Written as whole-vector passes over slices from 0 (they vectorise; see :func:`_census`).
    """
    cap = pmin + p2
    for d in range(dmax):
        out[d] = min(prev[d], cap)
    up = out[1:dmax]          # d >= 1 takes prev[d - 1] + P1
    lo = prev[0:dmax - 1]
    for d in range(dmax - 1):
        up[d] = min(up[d], lo[d] + p1)
    dn = out[0:dmax - 1]      # d <= D - 2 takes prev[d + 1] + P1
    hi = prev[1:dmax]
    for d in range(dmax - 1):
        dn[d] = min(dn[d], hi[d] + p1)
    for d in range(dmax):
        out[d] = c_row[d] + out[d] - pmin


@njit(cache=True)
def _rowmin(a, dmax):
    m = a[0]
    for d in range(1, dmax):
        m = min(m, a[d])
    return m


@njit(cache=True)
def _cost_row_t(cl, cr, y, rx, w, dmax, nb, out):
    """Transposed :func:`_cost_row`: out[d, x] (the loop over x vectorises)."""
    for d in range(dmax):
        o = out[d]
        lo = min(rx + d, w)             # first column whose right code x - d exists
        hi = max(lo, w - rx)
        for x in range(lo):
            o[x] = nb
        a = cl[y, lo:hi]
        r = cr[y, lo - d:hi - d]
        oo = o[lo:hi]
        for x in range(hi - lo):
            oo[x] = _popcount64(a[x] ^ r[x])
        for x in range(hi, w):
            o[x] = nb


@njit(cache=True)
def _decide_row(st, yc, ax0, ax1, dmax, uniq, lr, subpix, out, rbest, best, c2):
    """Steps 4–6 for one row of aggregated costs ``st`` (D×W int32) into ``out[yc]``.

    ``rbest``, ``best``, ``c2`` are W-long int32 scratch rows. Hot loops run over slices
    from 0 so that they vectorise (see :func:`_census`).
    """
    big = np.int32(0x7FFFFFFF)
    xl = ax0 + dmax - 1
    if xl > ax1:
        return
    n = ax1 + 1 - xl
    bs = best[xl:ax1 + 1]
    cs = c2[xl:ax1 + 1]
    for x in range(n):
        bs[x] = big
        cs[x] = big
    for d in range(dmax):
        row = st[d, xl:ax1 + 1]
        for x in range(n):
            bs[x] = min(bs[x], (row[x] << 8) | d)   # ties: the smallest d
    if uniq > 0:
        for d in range(dmax):
            row = st[d, xl:ax1 + 1]
            for x in range(n):
                dl = bs[x] & 255
                v = row[x] if (d < dl - 1 or d > dl + 1) else big
                cs[x] = min(cs[x], v)
    if lr >= 0:
        # right image's winners: right pixel xr gathers S(xr + d, d) over columns that exist
        for xr in range(ax0, ax1 + 1):
            rbest[xr] = big
        for d in range(dmax):
            nr = ax1 + 1 - d - ax0
            if nr <= 0:
                break
            row = st[d, ax0 + d:ax1 + 1]
            rb = rbest[ax0:ax0 + nr]
            for x in range(nr):
                rb[x] = min(rb[x], (row[x] << 8) | d)
    o = out[yc, xl:ax1 + 1]
    # Branch-free over a slice so that it vectorises. The rounding division is done in
    # float64: both operands are below 2**26, so floor(a / b) is exact.
    for x in range(n):
        dl = bs[x] & 255
        cbest = bs[x] >> 8
        ok = True
        if uniq > 0:
            ok = 100 * np.int64(cs[x]) > (100 + uniq) * np.int64(cbest)
        if lr >= 0:
            ok = ok and abs((rbest[x + xl - dl] & 255) - dl) <= lr
        val = 16 * dl
        if subpix:
            inner = dl > 0 and dl < dmax - 1
            dm = dl - 1 if inner else dl
            dp = dl + 1 if inner else dl
            m = st[dm, x + xl]
            p = st[dp, x + xl]
            den = m + p - 2 * cbest
            num = m - p
            q = np.int32(np.floor((16.0 * abs(num) + den) / (2.0 * max(den, 1))))
            q = q if den > 0 else 0
            val = val + q if num > 0 else val - q
        o[x] = max(val, 1) if ok else 0


@njit(cache=True)
def _stereo_plain(cl, cr, ww, wh, dmax, uniq, lr, subpix, nb):
    """No aggregation: row by row in blocks (the rows are independent)."""
    h, w = cl.shape
    rx, ry = ww // 2, wh // 2
    out = np.zeros((h, w), np.uint16)
    y0, y1, x0, x1 = ry, h - 1 - ry, rx, w - 1 - rx
    if y1 < y0 or x1 < x0:
        return out
    n = y1 - y0 + 1
    nchunk = min(n, 16)
    for c in range(nchunk):
        crow = np.zeros((dmax, w), np.int32)
        rbest = np.zeros(w, np.int32)
        best = np.zeros(w, np.int32)
        c2 = np.zeros(w, np.int32)
        for y in range(y0 + c * n // nchunk, y0 + (c + 1) * n // nchunk):
            _cost_row_t(cl, cr, y, rx, w, dmax, nb, crow)
            _decide_row(crow, y, x0, x1, dmax, uniq, lr, subpix, out, rbest, best, c2)
    return out


@njit(cache=True)
def _transpose(a, out):
    """out[d, x] = a[x, d], in 16x16 tiles (cache-friendly both ways)."""
    n, m = a.shape
    for x0 in range(0, n, 16):
        x1 = min(n, x0 + 16)
        for d0 in range(0, m, 16):
            d1 = min(m, d0 + 16)
            for x in range(x0, x1):
                for d in range(d0, d1):
                    out[d, x] = a[x, d]


@njit(cache=True)
def _stereo_agg(cl, cr, ww, wh, dmax, agg, b, paths, p1, p2, uniq, lr, subpix, nb):
    """Box (agg 1) or SGM (agg 2) aggregation, rows in raster order as the core runs them."""
    h, w = cl.shape
    rx, ry = ww // 2, wh // 2
    out = np.zeros((h, w), np.uint16)
    y0, y1 = ry, h - 1 - ry          # rows with census codes
    x0, x1 = rx, w - 1 - rx          # columns with left codes
    if y1 < y0 or x1 < x0:
        return out
    # aggregated region (box: the box must lie on coded pixels)
    ay0, ay1, ax0, ax1 = y0 + b, y1 - b, x0 + b, x1 - b
    if ay1 < ay0 or ax1 < ax0:
        return out
    crow = np.zeros((w, dmax), np.int32)
    s = np.zeros((w, dmax), np.int32)
    st = np.zeros((dmax, w), np.int32)          # s transposed for the decision
    rbest = np.zeros(w, np.int32)
    best = np.zeros(w, np.int32)
    c2 = np.zeros(w, np.int32)
    k = 2 * b + 1
    ring = np.zeros((k, w, dmax), np.int32)     # box: the last 2b+1 cost rows
    colsum = np.zeros((w, dmax), np.int32)      # box: their column sums
    lprev = np.zeros((4, w, dmax), np.int32)    # sgm: path costs of the previous row
    lcur = np.zeros((4, w, dmax), np.int32)
    pm_prev = np.zeros((4, w), np.int32)        # sgm: their minima over d
    for y in range(y0, y1 + 1):
        _cost_row(cl, cr, y, rx, w, dmax, nb, crow)
        if agg == 1:
            slot = (y - y0) % k
            for x in range(w):
                for d in range(dmax):
                    colsum[x, d] += crow[x, d] - ring[slot, x, d]
                    ring[slot, x, d] = crow[x, d]
            if y - y0 < 2 * b:
                continue
            yc = y - b
            for x in range(ax0, ax1 + 1):
                for d in range(dmax):
                    s[x, d] = 0
                for i in range(-b, b + 1):
                    for d in range(dmax):
                        s[x, d] += colsum[x + i, d]
        else:
            yc = y
            first_row = y == y0
            for x in range(x0, x1 + 1):
                for d in range(dmax):
                    s[x, d] = 0
                for p in range(paths):
                    if p == 0:
                        has, px = x > x0, x - 1
                    elif p == 1:
                        has, px = not first_row, x
                    elif p == 2:
                        has, px = (not first_row) and x > x0, x - 1
                    else:
                        has, px = (not first_row) and x < x1, x + 1
                    if not has:
                        for d in range(dmax):
                            lcur[p, x, d] = crow[x, d]
                    elif p == 0:
                        _sgm_step(crow[x], lcur[0, px], pm_prev[0, px], p1, p2, dmax, lcur[0, x])
                    else:
                        _sgm_step(crow[x], lprev[p, px], pm_prev[p, px], p1, p2, dmax, lcur[p, x])
                    for d in range(dmax):
                        s[x, d] += lcur[p, x, d]
                # the left path's minimum is needed by the next pixel of this row
                pm_prev[0, x] = _rowmin(lcur[0, x], dmax)
            # the top paths' minima and costs by the next row
            for p in range(1, paths):
                for x in range(x0, x1 + 1):
                    pm_prev[p, x] = _rowmin(lcur[p, x], dmax)
                    for d in range(dmax):
                        lprev[p, x, d] = lcur[p, x, d]
        if ay0 <= yc <= ay1:
            _transpose(s, st)
            _decide_row(st, yc, ax0, ax1, dmax, uniq, lr, subpix, out, rbest, best, c2)
    return out


@njit(cache=True)
def _sort2(a, b):
    return min(a, b), max(a, b)


@njit(cache=True)
def _median3(img):
    """3×3 median by Paeth's 19-exchange network, row by row (the loop over x vectorises)."""
    h, w = img.shape
    out = np.zeros((h, w), np.uint16)
    if h < 3 or w < 3:
        return out
    n = w - 2
    for y in range(1, h - 1):
        a0, a1, a2 = img[y - 1, 0:n], img[y - 1, 1:n + 1], img[y - 1, 2:n + 2]
        b0, b1, b2 = img[y, 0:n], img[y, 1:n + 1], img[y, 2:n + 2]
        c0, c1, c2 = img[y + 1, 0:n], img[y + 1, 1:n + 1], img[y + 1, 2:n + 2]
        o = out[y, 1:n + 1]
        for x in range(n):
            p0, p1, p2 = a0[x], a1[x], a2[x]
            p3, p4, p5 = b0[x], b1[x], b2[x]
            p6, p7, p8 = c0[x], c1[x], c2[x]
            p1, p2 = _sort2(p1, p2)
            p4, p5 = _sort2(p4, p5)
            p7, p8 = _sort2(p7, p8)
            p0, p1 = _sort2(p0, p1)
            p3, p4 = _sort2(p3, p4)
            p6, p7 = _sort2(p6, p7)
            p1, p2 = _sort2(p1, p2)
            p4, p5 = _sort2(p4, p5)
            p7, p8 = _sort2(p7, p8)
            p0, p3 = _sort2(p0, p3)
            p5, p8 = _sort2(p5, p8)
            p4, p7 = _sort2(p4, p7)
            p3, p6 = _sort2(p3, p6)
            p1, p4 = _sort2(p1, p4)
            p2, p5 = _sort2(p2, p5)
            p4, p7 = _sort2(p4, p7)
            p4, p2 = _sort2(p4, p2)
            p6, p4 = _sort2(p6, p4)
            p4, p2 = _sort2(p4, p2)
            o[x] = p4
    return out


# --------------------------------------------------------------------------- public API


def to_grey(img: np.ndarray) -> np.ndarray:
    """uint8 grey from grey or RGB (ITU-R BT.601 weights, as ``cv2.cvtColor`` RGB2GRAY)."""
    import cv2

    a = np.asarray(img)
    if a.dtype != np.uint8:
        raise ValueError(f"images must be 8-bit (got {a.dtype})")
    if a.ndim == 3 and a.shape[2] == 3:
        return cv2.cvtColor(a, cv2.COLOR_RGB2GRAY)
    if a.ndim != 2:
        raise ValueError(f"images must be H×W grey or H×W×3 RGB (got shape {a.shape})")
    return np.ascontiguousarray(a)


def check_pair(left, right) -> tuple[np.ndarray, np.ndarray]:
    """Grey uint8 copies of a pair; ValueError when the sizes differ or the images are empty."""
    lg, rg = to_grey(left), to_grey(right)
    if lg.shape != rg.shape:
        raise ValueError(f"left image is {lg.shape[1]}x{lg.shape[0]} but right image is "
                         f"{rg.shape[1]}x{rg.shape[0]}: a stereo pair must have one size")
    if lg.size == 0:
        raise ValueError("the images are empty")
    return lg, rg


def census_transform(img: np.ndarray, window=(5, 5)) -> np.ndarray:
    """Census codes (uint64 H×W, 0 where the window leaves the image), step 1 above."""
    w, h = tuple(window)
    if (w, h) not in WINDOWS:
        raise ValueError(f"window must be one of {WINDOWS} (got {window})")
    return _census(to_grey(img), w, h)


def stereo_model(left, right, cfg: StereoConfig | None = None) -> np.ndarray:
    """Disparity ×16 (uint16 H×W, 0 = invalid) of a rectified pair, aligned with the left image.

    Parameters
    ----------
    left, right : np.ndarray
        uint8 H×W grey or H×W×3 RGB (converted to grey), the same size.
    cfg : StereoConfig
        Core settings (default: 5×5, D = 64, no aggregation, uniqueness 10 %, LR 1,
        sub-pixel, median).

    Examples
    --------
    >>> d16 = stereo_model(left, right, StereoConfig(disparities=64))
    >>> disparity_px = d16 / 16.0   # where d16 > 0
    """
    cfg = cfg or StereoConfig()
    lg, rg = check_pair(left, right)
    ww, wh = cfg.window
    cl, cr = _census(lg, ww, wh), _census(rg, ww, wh)
    agg = AGGREGATIONS.index(cfg.aggregation)
    if agg == 0:
        d16 = _stereo_plain(cl, cr, ww, wh, cfg.disparities, cfg.uniqueness, cfg.lr_max,
                            cfg.subpixel, cfg.bits)
    else:
        d16 = _stereo_agg(cl, cr, ww, wh, cfg.disparities, agg, cfg.agg_radius, cfg.paths,
                          cfg.p1, cfg.p2, cfg.uniqueness, cfg.lr_max, cfg.subpixel, cfg.bits)
    if cfg.median:
        d16 = _median3(d16)
    # The core's windows end at the newest pixel, so its stream never reaches the last
    # shift_y rows and shift_x columns of the map (only the median could fill one of them).
    d16[d16.shape[0] - cfg.shift_y:, :] = 0
    d16[:, d16.shape[1] - cfg.shift_x:] = 0
    return d16


def to_stream(d16: np.ndarray, cfg: StereoConfig) -> np.ndarray:
    """The frame the RTL streams out: the aligned map delayed by (shift_y, shift_x), zeros in."""
    out = np.zeros_like(d16)
    sy, sx = cfg.shift_y, cfg.shift_x
    h, w = d16.shape
    if sy < h and sx < w:
        out[sy:, sx:] = d16[:h - sy, :w - sx]
    return out


def from_stream(frame: np.ndarray, cfg: StereoConfig) -> np.ndarray:
    """Inverse of :func:`to_stream` (the columns and rows the stream never carries are 0)."""
    out = np.zeros_like(frame)
    sy, sx = cfg.shift_y, cfg.shift_x
    h, w = frame.shape
    if sy < h and sx < w:
        out[:h - sy, :w - sx] = frame[sy:, sx:]
    return out


def colorize(d16: np.ndarray, disparities: int) -> np.ndarray:
    """RGB picture of a ×16 map: turbo colour map over 0 … D px, invalid pixels black."""
    import cv2

    v = np.clip(d16.astype(np.float32) * (255.0 / (16.0 * disparities)), 0, 255).astype(np.uint8)
    pic = cv2.applyColorMap(v, cv2.COLORMAP_TURBO)[:, :, ::-1].copy()
    pic[d16 == INVALID] = 0
    return pic


def framing_model(l_beats, r_beats, cfg_w, cfg_h, max_w: int, max_h: int):
    """Which input beats the core passes on, and its sticky error bits (datasheet "Framing").

    Parameters
    ----------
    l_beats, r_beats : (N, 3) int arrays of (pixel, tuser, tlast), the joined beat pairs.
    cfg_w, cfg_h : (N,) ints, ``cfg_width``/``cfg_height`` seen by each beat.
    max_w, max_h : the core's MAX_W, MAX_H.

    Returns
    -------
    passed : (N,) bool, the beats that enter the core (one output beat each).
    err : int, ``status_err`` (bit 0 line length, 1 start of frame, 2 left/right framing,
        3 size out of range).

    A start of frame opens a frame of the current cfg size; a beat that disagrees with it
    (tlast early or late, the right stream's tuser/tlast different from the left's, a size
    of 0 or beyond MAX) is dropped with its error bit set, and so is everything up to the
    next start of frame. A non-SOF beat where a frame should start is dropped (bit 1), and
    a start of frame inside a frame cuts that frame short (bit 1).
    """
    lb = np.asarray(l_beats, dtype=np.int64).reshape(-1, 3)
    rb = np.asarray(r_beats, dtype=np.int64).reshape(-1, 3)
    passed = np.zeros(len(lb), dtype=bool)
    sync, cx, cy, w, h, err = False, 0, 0, 1, 1, 0
    for k in range(len(lb)):
        sof, last = int(lb[k, 1]), int(lb[k, 2])
        at_start = cx == 0 and cy == 0
        cw, ch = int(cfg_w[k]), int(cfg_h[k])
        fw, fh = (cw, ch) if sof else (w, h)
        exp_last = (cw == 1) if sof else (cx == w - 1)
        e = 0
        inframe = sof or (sync and not at_start)
        if sof:
            if sync and not at_start:
                e |= 2
            if not (1 <= cw <= max_w and 1 <= ch <= max_h):
                e |= 8
        elif sync and at_start:
            e |= 2
        if inframe and (int(rb[k, 1]) != sof or int(rb[k, 2]) != last):
            e |= 4
        elif inframe and last != int(exp_last):
            e |= 1
        err |= e
        if e:
            sync, cx, cy = False, 0, 0
        elif inframe:
            passed[k] = True
            sync, w, h = True, fw, fh
            y = 0 if sof else cy
            x = 0 if sof else cx
            if exp_last:
                cx, cy = 0, (0 if y == fh - 1 else y + 1)
            else:
                cx, cy = x + 1, y
    return passed, err
