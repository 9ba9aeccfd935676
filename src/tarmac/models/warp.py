"""Bit-exact golden model of ``tarmac_warp`` (homography warp with a line cache).

The contract is ``docs/cores/warp.md``. The core maps every output pixel back into the source
(inverse mapping, thesis Fig. 4.13 b) with the projective division of eq. 2.24 done in fixed
point, writes the result as the remap core's 32-bit coefficient word and lets the remap
datapath (line cache of ``N_LINES`` lines, bilinear interpolation, fill) produce the pixel.
So this model is: :func:`warp_words` (the coordinate generator, this file) followed by
:func:`tarmac.models.remap.remap_model` (the shared back end).

Arithmetic per output pixel ``(x, y)`` (all integers; ``>>`` is an arithmetic shift = floor):

1. ``X = n00·x + n01·y + n02``, ``Y = n10·x + n11·y + n12`` (numerators, 2^-28 units, 48-bit),
   ``D = d0·x + d1·y + d2`` (denominator, 2^-36 units, 40-bit). The core adds the
   coefficients incrementally (no multiplier); the sums are exact, so there is no drift.
2. ``D ≤ 0`` (behind the source camera) → fill.
3. ``B = bitlength(D)``; ``Dm = (D·2^23) >> (B−1)`` ∈ [2^23, 2^24) (D normalised to 24 bits);
   ``Xn = (X·2^17) >> (B−1)``, ``Yn`` likewise. ``X`` overflows (→ fill) when
   ``sig(X) > B + 4``, ``sig`` = bits of ``X`` without its sign; then ``|x_s| ≥ 2^12``.
4. Reciprocal ``R ≈ 2^47 / Dm`` by a 1024-entry seed table and one Newton step:
   ``r0 = SEED[(Dm >> 13) & 1023]`` with ``SEED[i] = round(2^25 / (2049 + 2i))``,
   ``δ = (2^37 − Dm·r0) >> 10``, ``R = (r0 << 10) + ((r0·δ) >> 17)``.
5. ``qx = (Xn·R) >> 23`` — the source column in 1/1024 px — and
   ``wx = (qx + 8) >> 4`` in 1/64 px (round half up); the same for the row.
6. Fill when ``wx < 0``, ``wx > 64·(Ws − 1)``, ``wy < 0`` or ``wy > 64·(Hs − 1)``
   (``Ws × Hs`` the source size); else the word ``x0 = wx >> 6``, ``fx = wx & 63``,
   ``fy = wy & 63``, ``dy = (wy >> 6) − y`` saturated to the word's s9 (−256 … 255; a
   saturated ``dy`` is beyond the reach of every core, which then fills and flags it).

The kernel (:func:`_word_row`) evaluates these integer steps in float64 over whole rows, which
is exact (every value is below 2^53) and lets the loops vectorise; :func:`_word_row_int` is the
same steps pixel by pixel in int64, the reference the tests hold it to. :func:`warp_model`
runs both stages fused, one row at a time, without the words (:func:`_warp_frame`, see the
comment above it); the tests hold it to ``remap_model(frame, warp_words_reference(...))``.

The host side (:func:`quantize`) turns ``H`` (``cv2.warpPerspective``'s meaning: source →
output) into the core's coefficients: ``M = H⁻¹``, signed and scaled so that ``D`` is
positive where the source is in front and its largest value over the output frame's corners
is 1, then rounded to the formats above.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np
from llvmlite import ir as llvm_ir
from numba import njit, types
from numba.core import cgutils
from numba.extending import intrinsic

from tarmac.errors import TarmacError
from tarmac.models.bilinear import bilinear_px
from tarmac.models.remap import FILL_WORD, reach

#: Fraction bits of the numerator coefficients (rows 0, 1 of M) and of the denominator (row 2).
FN, FD = 28, 36
#: Register widths (signed) of numerator and denominator coefficients and accumulators.
NW, DW = 48, 40
#: Fraction bits of the division result before the word's rounding to 1/64.
QFRAC = 10
#: Seed table of the reciprocal (datasheet "Projective division").
SEED_BITS = 10
SEED = np.array([((1 << 26) + (2049 + 2 * i)) // (2 * (2049 + 2 * i)) for i in range(1 << SEED_BITS)],
                dtype=np.int64)
SEED_F = SEED.astype(np.float64)
#: Largest source or output dimension (the word's x0 field; column 2047 stays outside).
MAX_DIM_W, MAX_DIM_H = 2047, 4096
# Corner bounds the host guarantees (one bit of headroom below the register range).
_N_LIMIT, _D_LIMIT = 1 << (NW - 2), 1 << (DW - 2)


@dataclass(frozen=True)
class WarpCoefficients:
    """The nine fixed-point coefficients the core loads for one frame.

    ``n`` = rows 0 and 1 of the output → source matrix in 2^-28 units (int64, 2×3), ``d`` =
    row 2 in 2^-36 units (3,); ``out_size`` the output frame and ``src_size`` the source
    image ``(W, H)`` they were made for.
    """

    n: np.ndarray
    d: np.ndarray
    out_size: tuple[int, int]
    src_size: tuple[int, int]

    def registers(self) -> list[int]:
        """``[m00, m01, m02, m10, m11, m12, m20, m21, m22]`` as Python ints (the cfg ports)."""
        return [int(v) for v in self.n.ravel()] + [int(v) for v in self.d]

    def matrix(self) -> np.ndarray:
        """The quantised output → source matrix as floats (what the core really uses)."""
        return np.vstack([self.n.astype(np.float64) / 2.0 ** FN, self.d.astype(np.float64) / 2.0 ** FD])


def _check_size(size, what: str) -> tuple[int, int]:
    try:
        w, h = (int(a) for a in size)
    except (TypeError, ValueError):
        raise TarmacError(f"{what} must be (width, height), got {size!r}") from None
    if not (1 <= w <= MAX_DIM_W and 1 <= h <= MAX_DIM_H):
        raise TarmacError(f"{what} {w}x{h} is out of range (1..{MAX_DIM_W} wide, 1..{MAX_DIM_H} high)")
    return w, h


def quantize(h_src_to_out, out_size, src_size=None) -> WarpCoefficients:
    """Coefficients of the core for homography ``H`` (source → output) and an output size.

    Raises :class:`TarmacError` when ``H`` is not a finite invertible 3×3 matrix, or when it is
    so extreme that the numerators exceed the core's range at the output corners
    (``|x_s·d| ≥ 2^18`` px with ``d`` normalised to ≤ 1).
    """
    w, h = _check_size(out_size, "output size")
    ws, hs = _check_size(src_size if src_size is not None else out_size, "source size")
    H = np.asarray(h_src_to_out, dtype=np.float64)
    if H.shape != (3, 3) or not np.all(np.isfinite(H)):
        raise TarmacError(f"homography must be a finite 3x3 matrix, got shape {H.shape}")
    try:
        M = np.linalg.inv(H)
    except np.linalg.LinAlgError:
        raise TarmacError("homography is singular") from None
    if not np.all(np.isfinite(M)) or np.linalg.cond(H) > 1e14:
        raise TarmacError("homography is singular")
    # The core runs the generator over its whole frame (the output may be a crop of it).
    fw, fh = frame_size((ws, hs), (w, h))
    corners = np.array([[0, 0, 1], [fw - 1, 0, 1], [0, fh - 1, 1], [fw - 1, fh - 1, 1]], dtype=np.float64)
    dc = corners @ M[2]
    if np.all(dc < 0):
        # H and −H are the same map; with the whole frame on one side of the horizon that side
        # is the front. (With the horizon in the frame, H's own sign says which side is.)
        M = -M
        dc = -dc
    dmax = dc.max()
    if not dmax > 0:
        raise TarmacError("homography: no output corner sees the front of the source")
    M = M / dmax
    n = np.round(M[:2] * 2.0 ** FN)
    d = np.round(M[2] * 2.0 ** FD)
    xc = corners @ n.T  # numerators at the corners (exact in float64: < 2^53)
    if np.abs(xc).max() >= _N_LIMIT or np.abs(n).max() >= _N_LIMIT:
        raise TarmacError("homography: source coordinates at the output corners are beyond the core's "
                          f"range (|x_s·d| must stay below 2^{NW - 2 - FN} px)")
    if np.abs(corners @ d).max() >= _D_LIMIT or np.abs(d).max() >= _D_LIMIT:
        raise TarmacError("homography: denominator beyond the core's range")
    return WarpCoefficients(n.astype(np.int64), d.astype(np.int64), (w, h), (ws, hs))


@njit(cache=True, inline="always")
def _bitlength_from(v, b):
    # Bit length of v > 0, starting the search at a guess b: D changes slowly along a row,
    # so the guess of the previous pixel is almost always right (amortised O(1)).
    while b < 63 and v >= (np.int64(1) << b):
        b += 1
    while b > 1 and v < (np.int64(1) << (b - 1)):
        b -= 1
    return b


@njit(cache=True, inline="always")
def _divide(X, Y, D, b, seed):
    """Steps 3-5 for D > 0 with bit length b: (qx, qy, ok), qx/qy in 1/1024 px."""
    lim = np.int64(1) << (b + 4)
    if X >= lim or X < -lim or Y >= lim or Y < -lim:
        return 0, 0, False  # sig(X) > B + 4: |source| >= 2^12 px
    sh = b - 1
    dm = (D << 23) >> sh
    r0 = seed[(dm >> 13) & 1023]
    dl = ((np.int64(1) << 37) - dm * r0) >> 10
    r = (r0 << 10) + ((r0 * dl) >> 17)
    return (((X << 17) >> sh) * r) >> 23, (((Y << 17) >> sh) * r) >> 23, True


@njit(cache=True, nogil=True, boundscheck=False)
def _word_row_int(n, d, y, w, xmax, ymax, seed, out):
    """The generator's words of output row ``y`` (datasheet steps 1-6) into ``out[:w]``: the
    integer reference, pixel by pixel as the datasheet states it (the tests hold
    :func:`_word_row` to it)."""
    X = n[0, 1] * y + n[0, 2]
    Y = n[1, 1] * y + n[1, 2]
    D = d[1] * y + d[2]
    b = 1
    for x in range(w):
        word = np.uint32(FILL_WORD)
        if D > 0:
            b = _bitlength_from(D, b)
            qx, qy, ok = _divide(X, Y, D, b, seed)
            if ok:
                wx = (qx + 8) >> 4
                wy = (qy + 8) >> 4
                if wx >= 0 and wx <= xmax and wy >= 0 and wy <= ymax:
                    dy = (wy >> 6) - y
                    dy = min(max(dy, -256), 255)
                    word = np.uint32(((wx >> 6) << 21) | ((dy & 511) << 12) | ((wx & 63) << 6) | (wy & 63))
        out[x] = word
        X += n[0, 0]
        Y += n[1, 0]
        D += d[0]


class _RowBuffers:
    """Scratch rows of the vectorised generator (one set per call)."""

    def __init__(self, w: int):
        self.xs = np.arange(w, dtype=np.float64)
        self.f = np.empty((5, w), np.float64)
        self.i = np.empty((3, w), np.int32)


@njit(cache=True, inline="always")
def _source_points_row(w, fb):
    """Steps 3 and 5 over a row: Xn = (X·2^17) >> (B−1), wx = (((Xn·R) >> 23) + 8) >> 4 (and
    the same for y) into ``fb[0], fb[1]``; ``fb[2] < 2^22`` exactly where −2^22 ≤ Xn, Yn < 2^22
    and D > 0. |Xn| ≥ 2^22 means sig(X) > B + 4 (no source); the clamp keeps the products exact."""
    Xb, Yb, Db, Pb, Rb = fb[0], fb[1], fb[2], fb[3], fb[4]
    for x in range(w):
        inv = Pb[x]
        xc = np.minimum(np.maximum(np.floor(Xb[x] * inv), -4194305.0), 4194304.0)
        yc = np.minimum(np.maximum(np.floor(Yb[x] * inv), -4194305.0), 4194304.0)
        r = Rb[x]
        Xb[x] = np.floor((xc * r + 67108864.0) * (1.0 / 134217728.0))
        Yb[x] = np.floor((yc * r + 67108864.0) * (1.0 / 134217728.0))
        Db[x] = np.maximum(np.abs(xc + 0.5), np.abs(yc + 0.5)) + 4194304.0 * (inv == 0.0)


@njit(cache=True, nogil=True, boundscheck=False)
def _word_row(n, d, y, w, xmax, ymax, seedf, xs, fb, ib, out):
    """:func:`_word_row_int`'s words, computed in float64 over whole rows so that the loops
    vectorise. Exact: every value below is an integer, or one scaled by a power of two, under
    2^53 in magnitude (|X|, |Y| < 2^47, D < 2^39, x·n00 the difference of two in-range sums,
    Xn·R < 2^47), so each product, sum and floor equals the integer step it stands for; the
    bit length comes from the float's exponent field. ``fb`` (5, ≥ w) float64 and ``ib``
    (3, ≥ w) int32 are scratch; ``xs[x] = x``; ``seedf`` the seed table as float64."""
    Xb, Yb, Db, Pb, Rb = fb[0], fb[1], fb[2], fb[3], fb[4]
    Ki, Kj, Ok = ib[0], ib[1], ib[2]
    X0 = float(n[0, 1] * y + n[0, 2])
    Y0 = float(n[1, 1] * y + n[1, 2])
    D0 = float(d[1] * y + d[2])
    a, c, e = float(n[0, 0]), float(n[1, 0]), float(d[0])
    for x in range(w):  # step 1 (x as a float from xs: AVX2 has no int64 -> double conversion)
        Xb[x] = X0 + xs[x] * a
        Yb[x] = Y0 + xs[x] * c
        Db[x] = D0 + xs[x] * e
    Di = Db.view(np.int64)
    Pi = Pb.view(np.int64)
    for x in range(w):  # step 3: D in [2^(B-1), 2^B) has exponent field B + 1022; 2^(18-B) has 2063 minus it
        Pi[x] = (np.int64(2063) << 52) - (Di[x] & np.int64(0x7FF0000000000000))
    for x in range(w):  # step 2: D <= 0 -> scale 0 (filled below)
        Pb[x] = Pb[x] if Db[x] > 0.0 else 0.0
    for x in range(w):  # Dm = (D·2^23) >> (B-1), and its seed index
        dm = np.floor(Db[x] * Pb[x] * 64.0)
        Db[x] = dm
        Ki[x] = np.int32(dm * (1.0 / 8192.0)) & np.int32(1023)
    for x in range(w):  # step 4: r0
        Rb[x] = seedf[Ki[x]]
    for x in range(w):  # delta = (2^37 - Dm·r0) >> 10, R = (r0 << 10) + ((r0·delta) >> 17)
        r0 = Rb[x]
        dl = np.floor((137438953472.0 - Db[x] * r0) * (1.0 / 1024.0))
        Rb[x] = r0 * 1024.0 + np.floor(r0 * dl * (1.0 / 131072.0))
    _source_points_row(w, fb)
    for x in range(w):
        Ki[x] = np.int32(Xb[x])
        Kj[x] = np.int32(Yb[x])
        Ok[x] = np.int32(Db[x] < 4194304.0)
    yi = np.int32(y)
    for x in range(w):  # step 6: fill tests and the word
        wx = Ki[x]
        wy = Kj[x]
        inside = (Ok[x] != 0) & (wx >= 0) & (wx <= xmax) & (wy >= 0) & (wy <= ymax)
        dy = min(max((wy >> 6) - yi, np.int32(-256)), np.int32(255))
        word = ((np.uint32(wx >> 6) << np.uint32(21)) | (np.uint32(dy & 511) << np.uint32(12))
                | (np.uint32(wx & 63) << np.uint32(6)) | np.uint32(wy & 63))
        out[x] = word if inside else np.uint32(FILL_WORD)


@njit(cache=True, nogil=True, boundscheck=False)
def _words(n, d, w, h, ws, hs, seedf, xs, fb, ib, out):
    # One thread: on a shared machine the threads of a parallel loop cost more than they give.
    for y in range(h):
        _word_row(n, d, y, w, np.int32(64 * (ws - 1)), np.int32(64 * (hs - 1)), seedf, xs, fb, ib, out[y])


@njit(cache=True, nogil=True, boundscheck=False)
def _words_int(n, d, w, h, ws, hs, seed, out):
    for y in range(h):
        _word_row_int(n, d, y, w, 64 * (ws - 1), 64 * (hs - 1), seed, out[y])


# ---------------------------------------------------------------------------------------
# The fused kernel of warp_model: generator, fill tests, reach and bilinear sum per row.
#
# Per output row the exact integers X, Y, D are linear in x, so each of the conditions
# "D > 0", "x_s ≥ c", "x_s ≤ c" (x_s = 256·X / D, the exact source column; likewise y_s) is a
# half-line of x, decided exactly in int64 (_half_line). That splits the row into
#   * pixels that are certainly filled (D ≤ 0, or the exact source point more than 2 px
#     outside the source): not computed at all, since the core's point is within 0.02 px of
#     the exact one (datasheet "Coordinate error"; step 5's rounding included) and fills them;
#   * "clean" pixels, whose exact source point is at least 1 px inside the source with its
#     row within the reach: no fill test, reach flag or border rule can apply, and no
#     overflow (|x_s| < 2^11 < 2^12): steps 1, 3-5 only (_clean_const, _clean_var);
#   * the pixels in between (a few per row, and rows beyond the reach), with every test of
#     steps 2-6 and remap's decode (_edge_const, _edge_var).
# The arithmetic is float64 on values that are integers (or integers times powers of two)
# below 2^53, so every product, sum and floor equals the integer step it stands for, as in
# _word_row; the bit length B (a power of two 2^(18-B) per span) is constant over spans of
# the row computed exactly from D's linear form. The seed of step 4 is computed, not looked
# up: SEED[i] = round(2^25 / m), m = 2049 + 2i, is floor(fl(2^25 / m) + 0.5) (2^25/m + 1/2 is
# at least 1/(2m) > 2^-13 from an integer, the float division's error below 2^-38), which
# keeps the loop free of a table gather so it vectorises (test_reciprocal_exhaustive, every Dm).
#
# The neighbours come straight from the frame (no table of 2x2 quads): two unaligned 16-bit
# loads per pixel, A|C and B|D. The border rule (fx := 0 at x0 = W-1, fy := 0 at y0 = H-1)
# is applied as its equivalent x0 := W-2, fx := 64 (resp. y0 := H-2, fy := 64), which gives
# the same sum and keeps every load inside the frame (frames narrower or lower than 2 are
# padded by replication first); fx and fy are therefore 7-bit in ``frac`` (fx << 7 | fy).

_FILL_FLAG = np.uint32(0x80000000)
_SEED_NUM = float(1 << 25)


def _unaligned_load(bits):
    def load(typingctx, arr, i):
        if not (isinstance(arr, types.Array) and arr.dtype == types.uint8 and arr.layout == "C"
                and isinstance(i, types.Integer)):
            return None

        def codegen(context, builder, signature, args):
            ary = context.make_array(signature.args[0])(context, builder, args[0])
            idx = context.cast(builder, args[1], signature.args[1], types.intp)
            ptr = builder.bitcast(builder.gep(ary.data, [idx]), llvm_ir.IntType(bits).as_pointer())
            return builder.load(ptr, align=1)

        return getattr(types, f"uint{bits}")(arr, i), codegen

    load.__doc__ = (f"``arr[i] | arr[i + 1] << 8 …`` ({bits // 8} bytes of a C-contiguous uint8 array, little "
                    f"endian) as one unaligned {bits}-bit load (the caller keeps them in bounds).")
    return intrinsic(load)


_load_u16 = _unaligned_load(16)
_load_u32 = _unaligned_load(32)


@intrinsic
def _prefetch(typingctx, arr, i):
    """Prefetch the cache line of ``arr[i]`` (llvm.prefetch; no effect on any value)."""
    if not (isinstance(arr, types.Array) and isinstance(i, types.Integer)):
        return None

    def codegen(context, builder, signature, args):
        ary = context.make_array(signature.args[0])(context, builder, args[0])
        idx = context.cast(builder, args[1], signature.args[1], types.intp)
        i8p = llvm_ir.IntType(8).as_pointer()
        i32 = llvm_ir.IntType(32)
        fnty = llvm_ir.FunctionType(llvm_ir.VoidType(), [i8p, i32, i32, i32])
        fn = cgutils.get_or_insert_function(builder.module, fnty, "llvm.prefetch.p0")
        builder.call(fn, [builder.bitcast(builder.gep(ary.data, [idx]), i8p), i32(0), i32(3), i32(1)])
        return context.get_dummy_value()

    return types.none(arr, i), codegen


@njit(cache=True, inline="always")
def _seed_of(dq):
    """SEED[(Dm >> 13) & 1023] from ``dq = Dm / 2^13`` (float), by one division."""
    return np.floor(_SEED_NUM / (np.floor(dq) * 2.0 + 1.0) + 0.5)


@njit(cache=True, inline="always")
def _newton(dq, r0):
    """Step 4's R / 2^27 from ``dq = Dm / 2^13`` and the seed r0 (exact in float64)."""
    dm = np.floor(dq * 8192.0)
    dl = np.floor(134217728.0 - dm * (r0 * (1.0 / 1024.0)))  # (2^37 - Dm·r0) >> 10
    return r0 * (1.0 / 131072.0) + np.floor(r0 * dl * (1.0 / 131072.0)) * (1.0 / 134217728.0)


@njit(cache=True, inline="always")
def _floor22(v):
    """floor(v) clamped to [-2^22 - 1, 2^22] (keeps step 5's products exact; outside
    [-2^22, 2^22) is overflow)."""
    v = np.floor(v)
    v = v if v > -4194305.0 else -4194305.0
    return v if v < 4194304.0 else 4194304.0


@njit(cache=True, inline="always")
def _edge_pixel(xc, yc, r, x, xmax, ymax, wm1, hm1, yi, up, span, stride, idx, frac):
    """Steps 5-6 and remap's decode for one pixel from Xn, Yn (clamped) and R / 2^27:
    ``idx[x]``, ``frac[x]``; returns 1 for a point inside the source beyond the reach."""
    wx = np.int32(np.floor(xc * r + 0.5))  # ((Xn·R >> 23) + 8) >> 4
    wy = np.int32(np.floor(yc * r + 0.5))
    ax = xc + 0.5
    ax = -ax if ax < 0.0 else ax
    ay = yc + 0.5
    ay = -ay if ay < 0.0 else ay
    am = ax if ax > ay else ay
    inside = (am < 4194304.0) & (wx >= 0) & (wx <= xmax) & (wy >= 0) & (wy <= ymax)
    y0 = wy >> np.int32(6)
    x0 = wx >> np.int32(6)
    # dy = y0 − y needs no s9 clamp here: a clamped dy is beyond every reach anyway
    in_reach = np.uint32(y0 - yi + up) <= span
    bx = x0 >= wm1  # border rule, as x0 - 1 with fx = 64
    by = y0 >= hm1
    fx = np.uint32(64) if bx else np.uint32(wx & np.int32(63))
    fy = np.uint32(64) if by else np.uint32(wy & np.int32(63))
    good = inside & in_reach
    idx[x] = ((y0 - np.int32(by)) * stride + x0 - np.int32(bx)) if good else np.int32(0)
    frac[x] = ((fx << np.uint32(7)) | fy) if good else _FILL_FLAG
    return np.int32(inside & (not in_reach))


@njit(cache=True, nogil=True, boundscheck=False, fastmath={"contract"})
def _edge_const(x1, x2, X0, Y0, a, c, inv, r, xs, xmax, ymax, wm1, hm1, yi, up, span, stride, idx, frac):
    """Pixels x1..x2-1 of a row with constant D (scale ``inv`` = 2^(18-B), R / 2^27 = r),
    every test applied; returns the beyond-reach count."""
    k = np.int32(0)
    xs, idx, frac = xs[x1:x2], idx[x1:x2], frac[x1:x2]
    X0, Y0, a, c = X0 * inv, Y0 * inv, a * inv, c * inv
    for x in range(xs.shape[0]):
        xf = xs[x]
        k += _edge_pixel(_floor22(X0 + xf * a), _floor22(Y0 + xf * c), r, x, xmax, ymax, wm1, hm1, yi, up, span,
                         stride, idx, frac)
    return k


@njit(cache=True, nogil=True, boundscheck=False, error_model="numpy", fastmath={"contract"})
def _edge_var(x1, x2, X0, Y0, D0, a, c, e, inv, xs, xmax, ymax, wm1, hm1, yi, up, span, stride, idx, frac):
    """As :func:`_edge_const` with D = D0 + e·x varying (one bit length B over the span)."""
    k = np.int32(0)
    xs, idx, frac = xs[x1:x2], idx[x1:x2], frac[x1:x2]
    X0, Y0, a, c = X0 * inv, Y0 * inv, a * inv, c * inv
    D0, e = D0 * (inv * (64.0 / 8192.0)), e * (inv * (64.0 / 8192.0))
    for x in range(xs.shape[0]):
        xf = xs[x]
        dq = D0 + xf * e  # Dm / 2^13, Dm = (D·2^23) >> (B-1)
        r = _newton(dq, _seed_of(dq))
        k += _edge_pixel(_floor22(X0 + xf * a), _floor22(Y0 + xf * c), r, x, xmax, ymax, wm1, hm1, yi, up, span,
                         stride, idx, frac)
    return k


@njit(cache=True, nogil=True, boundscheck=False, fastmath={"contract"})
def _clean_const(x1, x2, X0, Y0, a, c, inv, r, xs, stride, idx, frac):
    """Clean pixels x1..x2-1 of a row with constant D: the point, no test (all > 0, so the
    float to int conversion's truncation is the floor)."""
    xs, idx, frac = xs[x1:x2], idx[x1:x2], frac[x1:x2]
    X0, Y0, a, c = X0 * inv, Y0 * inv, a * inv, c * inv
    for x in range(xs.shape[0]):
        xf = xs[x]
        wx = np.int32(np.floor(X0 + xf * a) * r + 0.5)
        wy = np.int32(np.floor(Y0 + xf * c) * r + 0.5)
        idx[x] = (wy >> np.int32(6)) * stride + (wx >> np.int32(6))
        frac[x] = (np.uint32(wx & np.int32(63)) << np.uint32(7)) | np.uint32(wy & np.int32(63))


@njit(cache=True, nogil=True, boundscheck=False, error_model="numpy", fastmath={"contract"})
def _clean_var(x1, x2, X0, Y0, D0, a, c, e, inv, xs, stride, idx, frac):
    """As :func:`_clean_const` with D varying (one bit length over the span)."""
    xs, idx, frac = xs[x1:x2], idx[x1:x2], frac[x1:x2]
    X0, Y0, a, c = X0 * inv, Y0 * inv, a * inv, c * inv
    D0, e = D0 * (inv * (64.0 / 8192.0)), e * (inv * (64.0 / 8192.0))
    for x in range(xs.shape[0]):
        xf = xs[x]
        dq = D0 + xf * e
        r = _newton(dq, _seed_of(dq))
        wx = np.int32(np.floor(X0 + xf * a) * r + 0.5)
        wy = np.int32(np.floor(Y0 + xf * c) * r + 0.5)
        idx[x] = (wy >> np.int32(6)) * stride + (wx >> np.int32(6))
        frac[x] = (np.uint32(wx & np.int32(63)) << np.uint32(7)) | np.uint32(wy & np.int32(63))


@njit(cache=True, inline="always")
def _half_line(alpha, beta, lo, hi):
    """[lo, hi] narrowed to the x with alpha + beta·x ≥ 0 (exact int64; empty: hi < lo)."""
    if beta == 0:
        return (lo, hi) if alpha >= 0 else (lo, lo - 1)
    if beta > 0:
        return max(lo, -(alpha // beta)), hi  # x ≥ ceil(-alpha / beta)
    return lo, min(hi, alpha // (-beta))  # x ≤ floor(alpha / -beta)


@njit(cache=True, inline="always")
def _within(Xy, Yy, Dy, a, c, e, xl, xh, yl, yh, lo, hi):
    """[lo, hi] narrowed to D ≥ 1, xl ≤ x_s ≤ xh, yl ≤ y_s ≤ yh (exact: x_s = 256·X/D)."""
    lo, hi = _half_line(Dy - 1, e, lo, hi)
    lo, hi = _half_line(256 * Xy - xl * Dy, 256 * a - xl * e, lo, hi)
    lo, hi = _half_line(xh * Dy - 256 * Xy, xh * e - 256 * a, lo, hi)
    lo, hi = _half_line(256 * Yy - yl * Dy, 256 * c - yl * e, lo, hi)
    return _half_line(yh * Dy - 256 * Yy, yh * e - 256 * c, lo, hi)


@njit(cache=True, nogil=True, boundscheck=False)
def _row_points(n, d, y, w, ws, hs, pw, ph, up, down, seed, xs, idx, frac):
    """Output row y's decoded source points (``idx``: index into the planes, row stride
    ``pw``; ``frac``: fx << 7 | fy or the fill flag) over [x1, x2); every other pixel of the
    row is filled. Returns (x1, x2, how many points are inside the source beyond the reach)."""
    Xy = n[0, 1] * y + n[0, 2]
    Yy = n[1, 1] * y + n[1, 2]
    Dy = d[1] * y + d[2]
    a, c, e = n[0, 0], n[1, 0], d[0]
    lo, hi = _within(Xy, Yy, Dy, a, c, e, -2, ws + 1, -2, hs + 1, 0, w - 1)
    if hi < lo:
        return 0, 0, 0
    lo2, hi2 = _within(Xy, Yy, Dy, a, c, e, 1, ws - 2, max(1, y - up + 1), min(hs - 2, y + down), lo, hi)
    xmax, ymax = np.int32(64 * (ws - 1)), np.int32(64 * (hs - 1))
    wm1, hm1 = np.int32(pw - 1), np.int32(ph - 1)
    yi, upi, span, stride = np.int32(y), np.int32(up), np.uint32(up + down), np.int32(pw)
    X0, Y0, D0, af, cf, ef = float(Xy), float(Yy), float(Dy), float(a), float(c), float(e)
    inv, r = 0.0, 0.0
    if e == 0:  # D constant along the row: its reciprocal once (integer steps 3-4)
        b = _bitlength_from(Dy, 1)
        dm = (Dy << 23) >> (b - 1)
        r0 = seed[(dm >> 13) & 1023]
        dl = ((np.int64(1) << 37) - dm * r0) >> 10
        r = float((r0 << 10) + ((r0 * dl) >> 17)) * (1.0 / 134217728.0)
        inv = 2.0 ** (18 - b)
    k = 0
    x = lo
    while x <= hi:
        xe = hi + 1
        if e != 0:  # the span of x over which D keeps its bit length b
            b = _bitlength_from(Dy + e * x, 1)
            inv = 2.0 ** (18 - b)
            if e > 0:  # first x with D ≥ 2^b
                xe = min(xe, -(((Dy - (np.int64(1) << b))) // e))
            else:  # first x with D < 2^(b-1)
                xe = min(xe, (Dy - (np.int64(1) << (b - 1))) // (-e) + 1)
        clean = lo2 <= x <= hi2
        xe = min(xe, lo2) if x < lo2 else (min(xe, hi2 + 1) if clean else xe)
        if clean and e == 0:
            _clean_const(x, xe, X0, Y0, af, cf, inv, r, xs, stride, idx, frac)
        elif clean:
            _clean_var(x, xe, X0, Y0, D0, af, cf, ef, inv, xs, stride, idx, frac)
        elif e == 0:
            k += _edge_const(x, xe, X0, Y0, af, cf, inv, r, xs, xmax, ymax, wm1, hm1, yi, upi, span, stride, idx,
                             frac)
        else:
            k += _edge_var(x, xe, X0, Y0, D0, af, cf, ef, inv, xs, xmax, ymax, wm1, hm1, yi, upi, span, stride, idx,
                           frac)
        x = xe
    return lo, hi + 1, k


@njit(cache=True, nogil=True, boundscheck=False)
def _interpolate(planes, stride, idx, frac, x1, x2, fill, outs, y, out_w, g):
    """Output row y of every plane: fill outside [x1, x2), there the gather (A|C, B|D by two
    16-bit loads) and the bilinear sum (``bilinear_px``, remap's arithmetic; vectorises)."""
    x2 = min(x2, out_w)
    x1 = min(x1, x2)
    idx, frac, g = idx[x1:x2], frac[x1:x2], g[x1:x2]
    for ch in range(len(planes)):
        p = planes[ch]
        orow = outs[ch][y]
        fc = fill[ch]
        orow[:x1] = fc
        orow[x2:out_w] = fc
        orow = orow[x1:x2]
        for x in range(idx.shape[0]):
            i = idx[x]
            g[x] = np.uint32(_load_u16(p, i)) | (np.uint32(_load_u16(p, i + stride)) << np.uint32(16))
        for x in range(idx.shape[0]):
            v = g[x]
            fr = frac[x]
            px = np.uint8(bilinear_px(np.int32(v & np.uint32(255)), np.int32((v >> np.uint32(16)) & np.uint32(255)),
                                      np.int32((v >> np.uint32(8)) & np.uint32(255)), np.int32(v >> np.uint32(24)),
                                      np.int32((fr >> np.uint32(7)) & np.uint32(127)), np.int32(fr & np.uint32(127))))
            orow[x] = px if fr < _FILL_FLAG else fc


@njit(cache=True, nogil=True, boundscheck=False)
def _interpolate_rgb(frame, stride, idx, frac, x1, x2, fill, outs, y, out_w, g):
    """:func:`_interpolate` for RGB888 straight from the interleaved frame (no split into
    planes): per pixel A, C of the three channels in one 32- and one 16-bit load (bytes 0-3:
    A_r A_g A_b C_r; 4-5: C_g C_b), the same for B, D; ``g`` 4 scratch rows."""
    x2 = min(x2, out_w)
    x1 = min(x1, x2)
    idx, frac = idx[x1:x2], frac[x1:x2]
    la, lb, ha, hb = g[0][x1:x2], g[1][x1:x2], g[2][x1:x2], g[3][x1:x2]
    s3 = 3 * stride
    for x in range(idx.shape[0]):
        j = 3 * idx[x]
        la[x] = _load_u32(frame, j)
        lb[x] = np.uint32(_load_u16(frame, j + 4))
        ha[x] = _load_u32(frame, j + s3)
        hb[x] = np.uint32(_load_u16(frame, j + s3 + 4))
    for ch in range(3):
        orow = outs[ch][y]
        orow[:x1] = fill[ch]
        orow[x2:out_w] = fill[ch]
    m = np.uint32(255)
    r_row, g_row, b_row = outs[0][y][x1:x2], outs[1][y][x1:x2], outs[2][y][x1:x2]
    for x in range(idx.shape[0]):
        # red: A, C in la (bytes 0, 3), B, D in ha; green: A in la byte 1, C in lb byte 0;
        # blue: A in la byte 2, C in lb byte 1
        a, b, c, d, fr = la[x], ha[x], lb[x], hb[x], frac[x]
        r_row[x] = _bilinear_or_fill(a & m, b & m, a >> np.uint32(24), b >> np.uint32(24), fr, fill[0])
        g_row[x] = _bilinear_or_fill((a >> np.uint32(8)) & m, (b >> np.uint32(8)) & m, c & m, d & m, fr, fill[1])
        b_row[x] = _bilinear_or_fill((a >> np.uint32(16)) & m, (b >> np.uint32(16)) & m, c >> np.uint32(8),
                                     d >> np.uint32(8), fr, fill[2])


@njit(cache=True, inline="always")
def _bilinear_or_fill(a, b, c, d, fr, fc):
    # one pixel from its neighbours (uint32 0..255) and frac (fx << 7 | fy, or the fill flag)
    px = np.uint8(bilinear_px(np.int32(a), np.int32(b), np.int32(c), np.int32(d),
                              np.int32((fr >> np.uint32(7)) & np.uint32(127)), np.int32(fr & np.uint32(127))))
    return px if fr < _FILL_FLAG else fc


@njit(cache=True, nogil=True, boundscheck=False)
def _warp_frame(planes, pw, ph, n, d, w, h, ws, hs, seed, xs, outs, reach_up, reach_down, fill, out_w, out_h):
    """The whole frame (w × h words, the core's stream): the out_w × out_h pixels kept into
    ``outs``; ``planes`` flat uint8 frames pw × ph (≥ 2 × 2). Returns (reach count, first
    reach index). Row y + 1's points are computed before row y is interpolated, so that the
    source lines row y + 1 reads can be prefetched a row ahead (a rotation reads a slanted
    line of the source: short runs of many rows, which the hardware prefetcher misses)."""
    idx = np.empty((2, w), np.int32)
    frac = np.empty((2, w), np.uint32)
    ends = np.zeros((2, 2), np.int64)
    g = (np.empty(w, np.uint32), np.empty(w, np.uint32), np.empty(w, np.uint32), np.empty(w, np.uint32))
    words = np.empty(w, np.uint32)
    span = np.uint32(reach_up + reach_down)
    nb = 3 if len(outs) == 3 else 1  # bytes per pixel of planes[0]
    count, first = 0, -1
    for y in range(h + 1):
        if y < h:  # points of row y into buffer y & 1
            b = y & 1
            x1, x2, k = _row_points(n, d, y, w, ws, hs, pw, ph, reach_up, reach_down, seed, xs, idx[b], frac[b])
            ends[b, 0], ends[b, 1] = x1, min(x2, out_w)
            if k:
                count += k
                if first < 0:  # the first word beyond the reach: the row's words again (rare)
                    _word_row_int(n, d, y, w, 64 * (ws - 1), 64 * (hs - 1), seed, words)
                    for x in range(w):
                        dy = (np.int32(((words[x] >> np.uint32(12)) & np.uint32(0x1FF)) ^ np.uint32(0x100))
                              - np.int32(0x100))
                        if np.uint32(dy + np.int32(reach_up)) > span:
                            first = y * w + x
                            break
            if y < out_h:
                ib = idx[b]
                for x in range(ends[b, 0], ends[b, 1], 8):
                    _prefetch(planes[0], nb * ib[x])
                    _prefetch(planes[0], nb * (ib[x] + pw))
        if 1 <= y <= out_h:  # interpolate row y - 1
            b = (y - 1) & 1
            if nb == 3:
                _interpolate_rgb(planes[0], pw, idx[b], frac[b], ends[b, 0], ends[b, 1], fill, outs, y - 1, out_w, g)
            else:
                _interpolate(planes, pw, idx[b], frac[b], ends[b, 0], ends[b, 1], fill, outs, y - 1, out_w, g[0])
    return count, first


@njit(cache=True, nogil=True, boundscheck=False)
def _points(n, d, w, h, seed, qx_out, qy_out, ok_out):
    # Direct products instead of the running sums: the same integers (a check of the
    # incremental form), used for the error figures.
    for y in range(h):
        for x in range(w):
            X = n[0, 0] * x + n[0, 1] * y + n[0, 2]
            Y = n[1, 0] * x + n[1, 1] * y + n[1, 2]
            D = d[0] * x + d[1] * y + d[2]
            ok_out[y, x] = False
            if D > 0:
                qx, qy, ok = _divide(X, Y, D, _bitlength_from(D, 1), seed)
                qx_out[y, x], qy_out[y, x], ok_out[y, x] = qx, qy, ok


def warp_words(coefs: WarpCoefficients) -> np.ndarray:
    """The coefficient words the core's generator emits for one frame (uint32, H×W)."""
    w, h = coefs.out_size
    ws, hs = coefs.src_size
    out = np.empty((h, w), dtype=np.uint32)
    b = _RowBuffers(w)
    _words(np.ascontiguousarray(coefs.n), np.ascontiguousarray(coefs.d), w, h, ws, hs, SEED_F, b.xs, b.f, b.i, out)
    return out


def warp_words_reference(coefs: WarpCoefficients) -> np.ndarray:
    """:func:`warp_words` by the integer reference kernel (pixel by pixel, the datasheet's
    steps as written); the tests hold the vectorised kernel to it."""
    w, h = coefs.out_size
    ws, hs = coefs.src_size
    out = np.empty((h, w), dtype=np.uint32)
    _words_int(np.ascontiguousarray(coefs.n), np.ascontiguousarray(coefs.d), w, h, ws, hs, SEED, out)
    return out


def source_points(coefs: WarpCoefficients):
    """The division's result before the word's rounding: ``(xs, ys, ok)``, xs/ys in pixels
    (multiples of 1/1024), ``ok`` False where the core fills for D ≤ 0 or overflow."""
    w, h = coefs.out_size
    qx = np.zeros((h, w), np.int64)
    qy = np.zeros((h, w), np.int64)
    ok = np.zeros((h, w), np.bool_)
    _points(np.ascontiguousarray(coefs.n), np.ascontiguousarray(coefs.d), w, h, SEED, qx, qy, ok)
    return qx / 2.0 ** QFRAC, qy / 2.0 ** QFRAC, ok


def exact_points(h_src_to_out, out_size):
    """Float64 source point of every output pixel (``cv2.warpPerspective``'s mapping) and
    the in-front mask ``D > 0`` with the sign convention of :func:`quantize`."""
    w, h = out_size
    M = np.linalg.inv(np.asarray(h_src_to_out, dtype=np.float64))
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    X = M[0, 0] * u + M[0, 1] * v + M[0, 2]
    Y = M[1, 0] * u + M[1, 1] * v + M[1, 2]
    D = M[2, 0] * u + M[2, 1] * v + M[2, 2]
    with np.errstate(divide="ignore", invalid="ignore"):
        return X / D, Y / D, D


def check_frame(frame) -> tuple[np.ndarray, int]:
    """mono8 H×W or RGB888 H×W×3 uint8, else TarmacError; returns ``(frame, channels)``."""
    f = np.asarray(frame)
    if f.dtype != np.uint8:
        raise TarmacError(f"warp: image must be 8-bit (mono8 or RGB888), got dtype {f.dtype}")
    if f.ndim == 2:
        nc = 1
    elif f.ndim == 3 and f.shape[2] == 3:
        nc = 3
    else:
        raise TarmacError(f"warp: image must be H×W (mono8) or H×W×3 (RGB888), got shape {f.shape}")
    _check_size((f.shape[1], f.shape[0]), "image size")
    return f, nc


def frame_size(src_size, out_size) -> tuple[int, int]:
    """The core's frame (``cfg_width × cfg_height``) for a source and an output size: the
    output is a crop of a frame at least as large as the source (datasheet "Sizes")."""
    return max(src_size[0], out_size[0]), max(src_size[1], out_size[1])


def warp_model(frame, h_src_to_out, *, size=None, n_lines: int = 256, fill=0, return_flags: bool = False):
    """Warp ``frame`` by homography ``H`` (source → output) as the core does.

    Parameters
    ----------
    frame : np.ndarray
        uint8 H×W (mono8) or H×W×3 (RGB888).
    h_src_to_out : array_like, 3×3
        ``cv2.warpPerspective``'s matrix (source pixel → output pixel), or a
        :class:`WarpCoefficients` already quantised for this frame.
    size : (W, H), optional
        Output size (default: the input's).
    n_lines : int
        The core's line cache (reach ``−(N/2 − 1) … N/2 − 2`` rows around the output row).
    fill : int or 3 ints
        ``cfg_fill`` for pixels with no source: outside the image, behind the camera, or
        beyond the cache's reach (those also raise ``reach_error``).

    Returns
    -------
    out : np.ndarray
        uint8, ``size`` (H×W or H×W×3).
    flags : dict, with ``return_flags``
        The remap back end's flags (``reach_error``, ``reach_pixels``, ``first_reach_pixel``).

    Examples
    --------
    >>> import numpy as np
    >>> img = (np.arange(64 * 48) % 251).astype(np.uint8).reshape(48, 64)
    >>> warp_model(img, np.eye(3)).tolist() == img.tolist()
    True
    """
    f, nc = check_frame(frame)
    src = (f.shape[1], f.shape[0])
    if isinstance(h_src_to_out, WarpCoefficients):
        coefs = h_src_to_out
        if coefs.src_size != src:
            raise TarmacError(f"warp: coefficients were made for a {coefs.src_size} source, image is {src}")
    else:
        coefs = quantize(h_src_to_out, size if size is not None else src, src)
    out_w, out_h = coefs.out_size
    fw, fh = frame_size(src, coefs.out_size)
    up, down = reach(n_lines)
    fill_arr = np.broadcast_to(np.asarray(fill, dtype=np.int64), (nc,)) if np.ndim(fill) == 0 else np.asarray(fill, dtype=np.int64)
    if fill_arr.shape != (nc,) or fill_arr.min() < 0 or fill_arr.max() > 255:
        raise TarmacError(f"warp: fill must be an int 0..255 or {nc} such values, got {fill!r}")
    if (fw, fh) != src:
        pad = np.zeros((fh, fw) + f.shape[2:], np.uint8)
        pad[: src[1], : src[0]] = f
        f = pad
    if fw < 2 or fh < 2:  # the kernel reads 2 × 2 neighbours: replicate the one column / row
        f = np.pad(f, ((0, max(0, 2 - fh)), (0, max(0, 2 - fw))) + ((0, 0),) * (f.ndim - 2), mode="edge")
    ph, pw = f.shape[:2]
    planes = (np.ascontiguousarray(f).reshape(-1),)  # mono8, or RGB888 interleaved
    outs = tuple(np.empty((out_h, out_w), np.uint8) for _ in range(nc))
    count, first = _warp_frame(planes, pw, ph, np.ascontiguousarray(coefs.n), np.ascontiguousarray(coefs.d), fw, fh,
                               src[0], src[1], SEED, np.arange(fw, dtype=np.float64), outs, up, down,
                               np.ascontiguousarray(fill_arr, dtype=np.uint8), out_w, out_h)
    out = outs[0] if nc == 1 else cv2.merge(outs)
    flags = {"reach_error": bool(count > 0), "reach_pixels": int(count),
             "first_reach_pixel": (int(first % fw), int(first // fw)) if count else None}
    return (out, flags) if return_flags else out
