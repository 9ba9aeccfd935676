"""Bit-exact golden model of ``tarmac_clahe``: 16→10-bit pre-histogram, then CLAHE to 8 bits.

The contract is ``docs/cores/clahe.md``; the algorithm is the thesis's (§2.6.1, §4.2.2,
eq. 2.14–2.16) with every width and rounding fixed here and in the RTL alike.

Per frame k the core (and :class:`ClaheModel`) does, with settings captured at frame k's
start of frame:

* **output** (frame k, one pixel per clock): ``v = min(p >> lut_shift, 1023)`` with the
  shift the current LUTs were built with, then bilinear interpolation of the four
  neighbouring tile LUTs (centres on the ``TILE_W × TILE_H`` grid, border tiles clamped),
  weights in ``1/(2·TILE)``, one rounding (half up) at the end. Before any LUT exists, or
  when the frame's tile grid differs from the LUTs', the output is ``v >> 2``;
* **histograms** (frame k): bin ``min(p >> hist_shift, 1023)`` per tile, 1024 bins;
  ``hist_shift = max(msb(max of the last committed frame) − 9, 0)`` (6 after reset);
* **LUT build** (blanking after frame k), per tile of ``n`` pixels:
  ``beta = max(1, (n·clip) >> 18)`` (``clip`` Q8.8, eq. 2.16 as ``n/1024·(1+α/100·(Smax−1))``),
  excess ``E = Σ max(h−beta, 0)``, ``nb = #{h < beta}``, ``incr = E // nb`` (0 if nb = 0),
  ``h' = beta`` where ``h ≥ beta`` else ``min(h + incr, beta)`` (second excess dropped),
  inclusive CDF ``c``, ``R = (255·2²⁴) // n``, ``lut = (c·R + 2²³) >> 24`` (cdf_min = 0;
  for ``n = 2¹⁶`` this is ``round(255·c/2¹⁶)``, the thesis's shift);
  smoothing ``k > 0`` when the old LUTs have the same grid and shift: each entry moves
  from ``old`` towards ``lut`` by ``max(1, (|lut − old| + 2ᵏ⁻¹) >> k)`` (never past it),
  so a still scene converges to its own LUTs exactly;
* **commit** when the build completed before frame k+1's start of frame, frame k's
  histograms were clean and the frame was well formed and not flat
  (``max over tiles of #{bins with h > n >> 12} < flat_bins``): the LUTs are used from frame
  k+1 on, ``lut_shift = hist_shift``, and ``hist_shift`` follows frame k's maximum.

The fast engine is three Numba kernels (histogram, build, apply); :class:`ClaheModel` keeps
the state between frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

BINS = 1024  #: histogram bins (10-bit pre-histogram output, §4.2.2.1)
IN_BITS = 16
RESET_SHIFT = 6  #: pre-histogram shift after reset: the top 10 of 16 bits
R_FRAC = 24  #: fraction bits of the LUT normalisation reciprocal
CLIP_FRAC = 8  #: cfg_clip is Q8.8
FLAG_MALFORMED, FLAG_SHORT_BLANK, FLAG_FLAT = 1, 2, 4

#: Default settings: α = 50, Smax = 64 (clip 32.5 × the uniform bin: the MSB scope leaves
#: most of the 1024 bins empty on thermal data, see the datasheet), smoothing off,
#: flat-frame detection below 4 significant bins.
DEFAULT_ALPHA, DEFAULT_SMAX, DEFAULT_FLAT_BINS = 50.0, 64.0, 4


def clip_factor(alpha: float, smax: float) -> int:
    """``cfg_clip`` (Q8.8) of eq. 2.16: ``round(256·(1 + α/100·(Smax − 1)))``.

    Raises
    ------
    ValueError
        α outside 0…100, Smax below 1, or a factor that does not fit 16 bits.
    """
    if not 0.0 <= alpha <= 100.0:
        raise ValueError(f"alpha must be within 0..100 (eq. 2.16), got {alpha}")
    if smax < 1.0:
        raise ValueError(f"smax must be >= 1, got {smax}")
    c = int(np.floor(256.0 * (1.0 + alpha / 100.0 * (smax - 1.0)) + 0.5))
    if c > 0xFFFF:
        raise ValueError(f"clip factor 1 + alpha/100*(smax-1) = {c / 256:.2f} exceeds 255.99 (Q8.8)")
    return c


def msb_shift(max_value: int) -> int:
    """Pre-histogram shift that keeps the 10 bits from the most significant set bit."""
    m = int(max_value)
    return max(m.bit_length() - 10, 0) if m > 0 else -1


def grid(width: int, height: int, tile_w: int, tile_h: int) -> tuple[int, int]:
    """Tiles per row and column: ``ceil(W / TILE_W)``, ``ceil(H / TILE_H)``."""
    return -(-int(width) // tile_w), -(-int(height) // tile_h)


def check_tile(tile_w: int, tile_h: int) -> None:
    for name, t in (("tile_w", tile_w), ("tile_h", tile_h)):
        if t < 2 or t > 256 or t & (t - 1):
            raise ValueError(f"{name} must be a power of two within 2..256, got {t}")


#: Clocks per tile of a normal build (RTL FSM ``tarmac_clahe_build``): set-up 4, pass A
#: 1024 reads + 4 tail (3 of read latency, 1 of registered shares), divider hand-over
#: 1 + 33, drain check 1, pass B 1024 reads + 12 pipeline, next-tile 1.
TILE_CLOCKS = 4 + BINS + 4 + 1 + 33 + 1 + BINS + 12 + 1
#: Fixed clocks around a build: start pulse 1, pre-wait 3 (last histogram writes land), finish 1.
BUILD_OVERHEAD = 5


def build_clocks(n_tiles: int) -> int:
    """Clocks ``status_busy`` stays high for the LUT build of ``n_tiles`` tiles.

    This is the minimum vertical blanking: idle input clocks between the last pixel of a
    frame and the next start of frame. Checked on the RTL by
    ``tests/rtl/test_clahe.py::test_build_clocks_and_blanking_boundary``.
    """
    return BUILD_OVERHEAD + n_tiles * TILE_CLOCKS


def clear_clocks(max_tiles: int) -> int:
    """Clocks of the clear-only sweep (after reset, a malformed or a dirty frame)."""
    return BUILD_OVERHEAD + max_tiles * BINS


def smooth_step(old: np.ndarray, new: np.ndarray, k: int) -> np.ndarray:
    """Temporal LUT smoothing: move ``old`` towards ``new`` by about ``2^-k`` of the gap.

    The step is ``max(1, (|d| + 2^(k-1)) >> k)`` with ``d = new - old`` (0 when d = 0): a
    plain ``(old·(2^k − 1) + new) >> k`` would stall up to 2^(k−1) levels short.
    """
    d = np.asarray(new, dtype=np.int64) - np.asarray(old, dtype=np.int64)
    mag = np.abs(d)
    step = np.maximum((mag + (1 << (k - 1))) >> k, (mag > 0).astype(np.int64))
    return np.asarray(old, dtype=np.int64) + np.sign(d) * step


# --------------------------------------------------------------------------- kernels


@njit(cache=True, nogil=True, boundscheck=False)
def _histograms(frame, shift, tw_log, th_log, ntx, nty):
    h, w = frame.shape
    hist = np.zeros((nty, ntx, BINS), dtype=np.int64)
    mx = 0
    for y in range(h):
        ty = y >> th_log
        for x in range(w):
            p = np.int64(frame[y, x])
            if p > mx:
                mx = p
            v = p >> shift
            if v > BINS - 1:
                v = BINS - 1
            hist[ty, x >> tw_log, v] += 1
    return hist, mx


@njit(cache=True, nogil=True, boundscheck=False)
def _build(hist, width, height, tile_w, tile_h, clip):
    nty, ntx, _ = hist.shape
    lut = np.zeros((nty, ntx, BINS), dtype=np.int64)
    spread = 0
    for ty in range(nty):
        ht = tile_h if ty < nty - 1 else height - (nty - 1) * tile_h
        for tx in range(ntx):
            wt = tile_w if tx < ntx - 1 else width - (ntx - 1) * tile_w
            n = wt * ht
            beta = (n * clip) >> 18
            if beta < 1:
                beta = 1
            thr = n >> 12
            e = 0
            nb = 0
            s = 0
            for v in range(BINS):
                c = hist[ty, tx, v]
                if c > beta:
                    e += c - beta
                if c < beta:
                    nb += 1
                if c > thr:
                    s += 1
            if s > spread:
                spread = s
            incr = e // nb if nb > 0 else 0
            r = (255 << R_FRAC) // n
            cdf = 0
            for v in range(BINS):
                c = hist[ty, tx, v]
                if c >= beta:
                    c = beta
                else:
                    c += incr
                    if c > beta:
                        c = beta
                cdf += c
                lut[ty, tx, v] = (cdf * r + (1 << (R_FRAC - 1))) >> R_FRAC
    return lut, spread


@njit(cache=True, nogil=True, boundscheck=False)
def _axis_table(n, tile, ntiles):
    """Per column (or row): left/top tile, right/bottom tile (clamped), weight of the second."""
    fb = 0
    while (1 << fb) < 2 * tile:
        fb += 1
    a = np.empty(n, dtype=np.int64)
    b = np.empty(n, dtype=np.int64)
    f = np.empty(n, dtype=np.int64)
    for i in range(n):
        d = 2 * i + 1 - tile
        t0 = d >> fb  # arithmetic: −1 in the first half tile
        f[i] = d & ((1 << fb) - 1)
        a[i] = t0 if t0 >= 0 else 0
        t1 = t0 + 1
        b[i] = t1 if t1 < ntiles else ntiles - 1
    return a, b, f, fb


@njit(cache=True, nogil=True, boundscheck=False)
def _apply(frame, lut, shift, tile_w, tile_h, out):
    # Per row, the two tile rows' LUTs are blended along y once (``r[t, v] = la[t, v]·(1 − wy)
    # + lb[t, v]·wy``, ntx·1024 entries, a loop that vectorises); each pixel then reads two
    # entries instead of four. The integers are the same: ``r[a]·(1 − wx) + r[b]·wx`` is the
    # interpolation's ``top·(1 − wy) + bot·wy`` regrouped (exact, no rounding before the end).
    h, w = frame.shape
    nty, ntx, nb = lut.shape
    xa, xb, fx, fbx = _axis_table(w, tile_w, ntx)
    ya, yb, fy, fby = _axis_table(h, tile_h, nty)
    one_x = np.int64(1) << fbx
    one_y = np.int64(1) << fby
    half = np.int64(1) << (fbx + fby - 1)
    sh = fbx + fby
    # entries <= 255, weights <= 2^9 (tiles <= 256): a blended entry < 2^17 fits int32
    lut32 = lut.astype(np.int32)
    gx = np.empty(w, np.int64)
    for x in range(w):
        gx[x] = one_x - fx[x]
    r = np.empty((ntx, nb), np.int32)
    for y in range(h):
        la = lut32[ya[y]]
        lb = lut32[yb[y]]
        wy = np.int32(fy[y])
        gy = np.int32(one_y) - wy
        for t in range(ntx):
            for k in range(nb):
                r[t, k] = la[t, k] * gy + lb[t, k] * wy
        row = frame[y]
        o = out[y]
        for x in range(w):
            v = np.int64(row[x]) >> shift
            if v > BINS - 1:
                v = BINS - 1
            o[x] = (r[xa[x], v] * gx[x] + r[xb[x], v] * fx[x] + half) >> sh


@njit(cache=True, nogil=True, boundscheck=False)
def _linear(frame, shift, out):
    h, w = frame.shape
    for y in range(h):
        for x in range(w):
            v = np.int64(frame[y, x]) >> shift
            if v > BINS - 1:
                v = BINS - 1
            out[y, x] = v >> 2


# --------------------------------------------------------------------------- state machine


@dataclass
class ClaheModel:
    """Frame-by-frame model of the core, state and all (one instance = one core after reset).

    Parameters mirror the RTL's ``TILE_W``, ``TILE_H``, ``MAX_W``, ``MAX_H``.
    """

    tile_w: int = 256
    tile_h: int = 256
    max_w: int = 1024
    max_h: int = 768
    lut: np.ndarray | None = None  # nty × ntx × 1024 committed LUTs
    lut_shift: int = RESET_SHIFT
    hist_shift: int = RESET_SHIFT
    hist_dirty: bool = False  # after reset the clear sweep is assumed done (see blank_ok)
    flags: int = 0  # sticky status (FLAG_*)
    _pending: dict | None = field(default=None, repr=False)  # build of the last frame

    def __post_init__(self) -> None:
        check_tile(self.tile_w, self.tile_h)
        self._twl = self.tile_w.bit_length() - 1
        self._thl = self.tile_h.bit_length() - 1

    def check_frame(self, frame) -> np.ndarray:
        f = np.asarray(frame)
        if f.ndim != 2:
            raise ValueError(f"frame must be 2-D (grayscale), got shape {f.shape}")
        if f.dtype != np.uint16:
            raise ValueError(f"frame must be uint16 (16-bit samples), got {f.dtype}")
        h, w = f.shape
        if not (1 <= w <= self.max_w and 1 <= h <= self.max_h):
            raise ValueError(f"frame {w}x{h} outside 1x1 .. {self.max_w}x{self.max_h} (MAX_W x MAX_H)")
        return np.ascontiguousarray(f)

    def _start_of_frame(self, blank_ok: bool) -> None:
        """Settle the previous frame's build at this frame's SOF."""
        p, self._pending = self._pending, None
        if not blank_ok:
            self.flags |= FLAG_SHORT_BLANK
            # An aborted build leaves the histograms half cleared; after reset the same
            # holds for the initial clear sweep.
            self.hist_dirty = True
            return
        if p is None:
            return
        self.hist_dirty = p["dirty_after"]
        if p["commit"] is None:
            return
        c = p["commit"]
        self.lut, self.lut_shift = c["lut"], c["shift"]
        if c["max"] > 0:
            self.hist_shift = msb_shift(c["max"])

    def frame(self, frame, *, clip: int, smooth: int = 0, flat_bins: int = DEFAULT_FLAT_BINS,
              blank_ok: bool = True) -> np.ndarray:
        """Process one well-formed frame; return its 8-bit output.

        ``blank_ok``: the build of the previous frame (or the clear sweep after reset)
        finished before this frame's start of frame. Settings are this frame's ``cfg_*``.
        """
        f = self.check_frame(frame)
        if not 0 <= clip <= 0xFFFF or not 0 <= smooth <= 7 or not 0 <= flat_bins <= 2047:
            raise ValueError(f"settings out of range: clip {clip} (0..65535), smooth {smooth} (0..7), "
                             f"flat_bins {flat_bins} (0..2047)")
        self._start_of_frame(blank_ok)
        h, w = f.shape
        ntx, nty = grid(w, h, self.tile_w, self.tile_h)
        out = np.empty((h, w), dtype=np.uint8)
        if self.lut is not None and self.lut.shape[:2] == (nty, ntx):
            _apply(f, self.lut, self.lut_shift, self.tile_w, self.tile_h, out)
        else:
            _linear(f, self.lut_shift, out)
        hs = self.hist_shift
        dirty = self.hist_dirty
        hist, mx = _histograms(f, hs, self._twl, self._thl, ntx, nty)
        commit = None
        if not dirty:
            raw, spread = _build(hist, w, h, self.tile_w, self.tile_h, int(clip))
            if flat_bins and spread < flat_bins:
                self.flags |= FLAG_FLAT
            else:
                new = raw
                if smooth and self.lut is not None and self.lut.shape == raw.shape and self.lut_shift == hs:
                    new = smooth_step(self.lut, raw, int(smooth))
                commit = {"lut": new, "shift": hs, "max": int(mx)}
        self._pending = {"commit": commit, "dirty_after": False}
        return out

    def malformed(self, *, completed: bool) -> None:
        """A malformed frame went through: it never commits.

        ``completed``: the frame reached its last row (its build clears the histograms);
        otherwise it was cut short by the next SOF and that frame's histograms are dirty.
        """
        self._start_of_frame(True)
        self.flags |= FLAG_MALFORMED
        self._pending = {"commit": None, "dirty_after": False} if completed else None
        if not completed:
            self.hist_dirty = True


def clahe_sequence(frames, *, tile=(256, 256), clip=None, smooth=0, flat_bins=DEFAULT_FLAT_BINS,
                   blank_ok=None, max_size=None):
    """Run a sequence of uint16 frames through a fresh core; return (outputs, flags).

    ``clip``, ``smooth``, ``flat_bins`` and ``blank_ok`` are scalars or per-frame lists.
    The first frame gets the linear mapping ``min(p >> 6, 1023) >> 2`` (no LUT yet).
    """
    frames = list(frames)
    n = len(frames)
    if clip is None:
        clip = clip_factor(DEFAULT_ALPHA, DEFAULT_SMAX)

    def per(v):
        return list(v) if isinstance(v, (list, tuple, np.ndarray)) else [v] * n

    clips, smooths, flats, oks = per(clip), per(smooth), per(flat_bins), per(True if blank_ok is None else blank_ok)
    if max_size is None:
        max_size = (max(f.shape[1] for f in frames), max(f.shape[0] for f in frames))
    m = ClaheModel(tile[0], tile[1], max_size[0], max_size[1])
    outs = [m.frame(f, clip=int(c), smooth=int(s), flat_bins=int(fb), blank_ok=bool(ok))
            for f, c, s, fb, ok in zip(frames, clips, smooths, flats, oks)]
    return outs, m.flags


def clahe_image(frame, *, tile=(256, 256), clip=None, smooth=0):
    """Enhance a single frame: it is sent three times and the third output returned.

    The LUTs of a frame apply to the next, and the pre-histogram scope measured on a
    frame applies to the next one's histograms: frame 0 is mapped linearly, frame 1 with
    LUTs built at the reset scope (top 10 of 16 bits), frame 2 with the frame's own scope.
    """
    outs, _ = clahe_sequence([frame] * 3, tile=tile, clip=clip, smooth=smooth, flat_bins=0)
    return outs[2]


def prehist(frame, shift: int) -> np.ndarray:
    """The 10-bit pre-histogram values of a frame at a given shift (uint16)."""
    return np.minimum(np.asarray(frame, dtype=np.int64) >> shift, BINS - 1).astype(np.uint16)
