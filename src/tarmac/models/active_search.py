"""Active search (thesis §2.12, §4.7.3): bit-exact model of ``rtl/active_search``.

The host sends, for each frame, a set of *requests*: a landmark signature (a PH x PW patch of
8-bit pixels: 8 x 16 as the thesis, 11 x 11 as RT-SLAM) and a rectangle of candidate
positions (the bounding box of the landmark's predicted uncertainty ellipse).  The core
scores the signature at every position of the rectangle in that frame and returns, per
request, the best position, its score, the second-best score and the four neighbour scores
the host needs for a sub-pixel offset.

Positions are the *top-left corner* of the patch in frame coordinates: request
``(x0, y0, nx, ny)`` scores the windows ``frame[y:y+PH, x:x+PW]`` for ``x0 <= x < x0+nx``,
``y0 <= y < y0+ny``; every such window must lie inside the frame (the host clips).

Scores (all integers, a = signature, b = window, n = PW*PH):

* **SAD** (mode 0): ``sum |a - b|`` (0 .. 255 n); lower is better.
* **ZNCC** (mode 1), Q2.14 (+1.0 = 16384)::

      Sa = sum a, Sb = sum b, Saa = sum a^2, Sbb = sum b^2, Sab = sum a*b      (exact)
      num = n*Sab - Sa*Sb,  va = n*Saa - Sa^2,  vb = n*Sbb - Sb^2
      den = isqrt(va * vb)                                (floor of the exact square root)
      score = 0 if den == 0 else sign(num) * ((|num| << 14) // den)

  |score| <= 16384 because |num| <= den (Cauchy-Schwarz); higher is better.  A flat
  signature or window scores 0.  This is the definition :mod:`tarmac.slam.zncc` uses (it
  imports it from here).
* **BRIEF** (mode 2): Hamming distance (0 .. NB) between the NB-bit descriptor the request
  carries and the candidate window's, bit i = ``b[p(2i)] < b[p(2i+1)]`` on the unsmoothed
  pixels, the points :func:`brief_points` (the Harris BRIEF pairs scaled onto the patch),
  NB = :func:`brief_bits` (128 for 11 x 11 and 16 x 8); lower is better.

Ranking key: ``-SAD``, ZNCC or ``-distance``; best = largest key, the first in raster order (y, then x) on
ties.  Second best = largest key among positions outside the best's 3 x 3 neighbourhood
(``max(|x-bx|, |y-by|) >= 2``); absent (flag 0, value 0) when there is none.  Neighbours:
scores at (bx-1, by), (bx+1, by), (bx, by-1), (bx, by+1), each with a valid flag (absent
outside the rectangle).  Host sub-pixel formula (:func:`subpixel`): parabola through
(left, best, right) in key units, ``d = 0.5 (l - r) / (l - 2 c + r)``, clipped to
[-0.5, 0.5], 0 when a neighbour is absent or the curvature is not negative.

Packets (AXI4-Stream, 32-bit words, tlast on each packet's last word):

request (3 + ceil(PW*PH/4) words)::

    w0  [1:0] mode (0 SAD, 1 ZNCC, 2 BRIEF)   [31] last request of the set
    w1  [15:0] x0   [31:16] y0
    w2  [15:0] nx   [31:16] ny       (>= 1 each)
    w3. signature bytes in raster order, byte k in bits 8*(k%4) of word 3 + k//4 (pad 0);
        BRIEF: descriptor bit i in bit i%32 of word 3 + i//32, the other words 0

result (8 words, in request order)::

    w0  [7:0] request index  [9:8] mode  [16] second valid  [17] left [18] right
        [19] up  [20] down valid
    w1  [15:0] best x  [31:16] best y   (top-left of the best window, frame coordinates)
    w2  best score      w3 second-best score
    w4  left   w5 right   w6 up   w7 down      (scores, two's complement 32-bit; 0 if absent)
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

SAD, ZNCC, BRIEF = 0, 1, 2
MODES = (SAD, ZNCC, BRIEF)
ONE = 1 << 14  # ZNCC score of a perfect match
BRIEF_MAX_BITS = 128
RESULT_WORDS = 8
LAST_FLAG = 1 << 31
MAX_PATCH_PIXELS = 400  # PW*PH above this, va*vb can leave int64 (n^4 * 127.5^4 < 2^63)


@numba.njit(cache=True, nogil=True)
def _isqrt(x):
    """Exact floor(sqrt(x)) of one int64 0 <= x < 2^63 (float estimate, integer fix-up)."""
    r = np.int64(np.sqrt(np.float64(x)))
    while r * r > x:
        r -= 1
    while (r + 1) * (r + 1) <= x:
        r += 1
    return r


@numba.njit(cache=True, nogil=True)
def _isqrt_all(x):
    out = np.empty_like(x)
    for k in range(x.size):
        out[k] = _isqrt(x[k])
    return out


def isqrt64(x: np.ndarray) -> np.ndarray:
    """Exact floor(sqrt(x)) of int64 values 0 <= x < 2^63, element by element (the kernel's root)."""
    x = np.asarray(x, dtype=np.int64)
    return _isqrt_all(np.ascontiguousarray(x).ravel()).reshape(x.shape)


@numba.njit(cache=True, nogil=True)
def _zncc_kernel(sig, region):
    ph, pw = sig.shape
    n = np.int64(ph * pw)
    sa = np.int64(0)
    saa = np.int64(0)
    for i in range(ph):
        for j in range(pw):
            a = np.int64(sig[i, j])
            sa += a
            saa += a * a
    va = n * saa - sa * sa
    h, w = region.shape[0] - ph + 1, region.shape[1] - pw + 1
    out = np.zeros((h, w), np.int32)
    for y in range(h):
        for x in range(w):
            sb = np.int64(0)
            sbb = np.int64(0)
            sab = np.int64(0)
            for i in range(ph):
                for j in range(pw):
                    b = np.int64(region[y + i, x + j])
                    sb += b
                    sbb += b * b
                    sab += b * np.int64(sig[i, j])
            num = n * sab - sa * sb
            den = _isqrt(va * (n * sbb - sb * sb))
            if den != 0:
                q = (abs(num) << 14) // den
                out[y, x] = q if num >= 0 else -q
    return out


def zncc_map(sig: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Q2.14 ZNCC of the PH x PW uint8 signature at every window of ``region`` (uint8):
    ``(H-PH+1) x (W-PW+1)`` int32, entry (y, x) for the window whose top-left is (y, x).

    The one engine of the definition above (Numba; the host's active search in
    :mod:`tarmac.slam.zncc` runs it too): every window's five sums formed directly in int64
    (exact), the root the exact integer floor, the division truncated toward zero."""
    sig, region = np.asarray(sig), np.asarray(region)
    if sig.dtype != np.uint8 or region.dtype != np.uint8 or sig.ndim != 2 or region.ndim != 2:
        raise ValueError("zncc_map: 2-D uint8 signature and region expected")
    ph, pw = sig.shape
    if region.shape[0] < ph or region.shape[1] < pw:
        raise ValueError("zncc_map: region smaller than the signature")
    if ph * pw > MAX_PATCH_PIXELS:
        raise ValueError(f"zncc_map: at most {MAX_PATCH_PIXELS} signature pixels (int64 sums)")
    return _zncc_kernel(np.ascontiguousarray(sig), np.ascontiguousarray(region))


def sad_map(sig: np.ndarray, region: np.ndarray) -> np.ndarray:
    """Sum of absolute differences at every window of ``region`` (same layout as zncc_map)."""
    sig, region = np.asarray(sig), np.asarray(region)
    ph, pw = sig.shape
    win = np.lib.stride_tricks.sliding_window_view(region.astype(np.int32), (ph, pw))
    return np.abs(win - sig.astype(np.int32)).sum(axis=(2, 3)).astype(np.int32)


# ---- BRIEF Hamming mode -------------------------------------------------------------------

def brief_bits(pw: int, ph: int) -> int:
    """Descriptor length of the BRIEF mode: 128 bits, fewer when the request's signature words
    (ceil(PW*PH/4) of 32 bits) cannot carry them."""
    return min(BRIEF_MAX_BITS, 32 * ((pw * ph + 3) // 4))


def brief_points(pw: int, ph: int) -> np.ndarray:
    """The BRIEF mode's test points in the PH x PW patch, ``2*NB x 2`` int64 (row, column):
    point 2i and 2i+1 are pair i. They are the first NB pairs of the Harris BRIEF pattern
    (:func:`tarmac.models.brief.pattern`, offsets -12..12 in a 25 x 25 patch) scaled onto the
    patch: column ``(dx + 12) * PW // 25``, row ``(dy + 12) * PH // 25``. A pair whose two
    points fall on one pixel (small patches) is a constant 0 bit."""
    from tarmac.models import brief as _brief   # noqa: PLC0415

    nb = brief_bits(pw, ph)
    pat = _brief.pattern(256)[:nb]
    r = _brief.RADIUS
    pts = np.empty((2 * nb, 2), np.int64)
    pts[0::2, 0] = (pat[:, 1] + r) * ph // _brief.PATCH
    pts[0::2, 1] = (pat[:, 0] + r) * pw // _brief.PATCH
    pts[1::2, 0] = (pat[:, 3] + r) * ph // _brief.PATCH
    pts[1::2, 1] = (pat[:, 2] + r) * pw // _brief.PATCH
    return pts


def patch_descriptor(patch: np.ndarray) -> np.ndarray:
    """BRIEF descriptor of one PH x PW uint8 patch (the request's and the candidate's),
    NB bools: bit i = patch[p(2i)] < patch[p(2i+1)] on the unsmoothed pixels."""
    patch = np.asarray(patch)
    ph, pw = patch.shape
    pts = brief_points(pw, ph)
    v = patch[pts[:, 0], pts[:, 1]].astype(np.int32)
    return v[0::2] < v[1::2]


def brief_map(desc: np.ndarray, region: np.ndarray, pw: int, ph: int) -> np.ndarray:
    """Hamming distance between ``desc`` (NB bools) and the descriptor of every PH x PW
    window of ``region`` (same layout as zncc_map)."""
    pts = brief_points(pw, ph)
    win = np.lib.stride_tricks.sliding_window_view(np.asarray(region), (ph, pw))
    v = win[:, :, pts[:, 0], pts[:, 1]].astype(np.int32)
    bits = v[..., 0::2] < v[..., 1::2]
    return (bits != np.asarray(desc, bool)).sum(axis=2).astype(np.int32)


def request_descriptor(req) -> np.ndarray:
    """The descriptor a BRIEF request carries: ``req.desc``, else that of ``req.sig``."""
    return patch_descriptor(req.sig) if req.desc is None else np.asarray(req.desc, bool)


def score_map(mode: int, sig: np.ndarray, region: np.ndarray, desc=None) -> np.ndarray:
    """Scores (SAD, ZNCC or BRIEF Hamming distance) of every window of ``region``."""
    if mode == SAD:
        return sad_map(sig, region)
    if mode == ZNCC:
        return zncc_map(sig, region)
    if mode == BRIEF:
        ph, pw = np.asarray(sig).shape
        return brief_map(patch_descriptor(sig) if desc is None else desc, region, pw, ph)
    raise ValueError(f"unknown mode {mode}")


@dataclass(frozen=True)
class Request:
    """One search: ``sig`` PH x PW uint8, positions x0 <= x < x0+nx, y0 <= y < y0+ny.
    BRIEF requests carry ``desc`` (NB bools) when given, else the descriptor of ``sig``."""

    mode: int
    x0: int
    y0: int
    nx: int
    ny: int
    sig: np.ndarray
    desc: np.ndarray | None = None


@dataclass(frozen=True)
class Result:
    """What the core returns for one request (scores in score units: SAD or Q2.14 ZNCC)."""

    index: int
    mode: int
    x: int
    y: int
    score: int
    second: int | None
    left: int | None
    right: int | None
    up: int | None
    down: int | None


def check_request(req: Request, shape, pw: int, ph: int, cap_bytes: int, max_pos: int) -> None:
    """Raise ValueError when the core cannot take ``req`` for a frame of ``shape``."""
    h, w = shape[:2]
    if req.sig.shape != (ph, pw) or req.sig.dtype != np.uint8:
        raise ValueError(f"signature must be {ph}x{pw} uint8")
    if req.mode not in MODES or req.nx < 1 or req.ny < 1:
        raise ValueError("bad mode or empty rectangle")
    if req.desc is not None and np.asarray(req.desc).shape != (brief_bits(pw, ph),):
        raise ValueError(f"descriptor must have {brief_bits(pw, ph)} bits")
    if req.x0 < 0 or req.y0 < 0 or req.x0 + req.nx + pw - 1 > w or req.y0 + req.ny + ph - 1 > h:
        raise ValueError("search windows leave the frame (the host clips)")
    if (req.nx + pw - 1) * (req.ny + ph - 1) > cap_bytes or req.nx * req.ny > max_pos:
        raise ValueError("rectangle exceeds the core's capture memory or position count")


def search(frame: np.ndarray, req: Request, index: int = 0) -> Result:
    """The core's answer to one request on one frame."""
    ph, pw = req.sig.shape
    region = frame[req.y0:req.y0 + req.ny + ph - 1, req.x0:req.x0 + req.nx + pw - 1]
    desc = request_descriptor(req) if req.mode == BRIEF else None
    s = score_map(req.mode, req.sig, region, desc).astype(np.int64)
    key = s if req.mode == ZNCC else -s
    iy, ix = np.unravel_index(int(np.argmax(key)), key.shape)  # first maximum, raster order
    far = np.ones(key.shape, bool)                           # max(|y-iy|, |x-ix|) >= 2
    far[max(iy - 1, 0):iy + 2, max(ix - 1, 0):ix + 2] = False
    second = int(s[far][np.argmax(key[far])]) if far.any() else None

    def at(y, x):
        return int(s[y, x]) if 0 <= y < s.shape[0] and 0 <= x < s.shape[1] else None

    return Result(index, req.mode, req.x0 + int(ix), req.y0 + int(iy), int(s[iy, ix]), second,
                  at(iy, ix - 1), at(iy, ix + 1), at(iy - 1, ix), at(iy + 1, ix))


def search_frame(frame: np.ndarray, reqs) -> list[Result]:
    """All results of one frame, in request order."""
    return [search(frame, r, i) for i, r in enumerate(reqs)]


def subpixel(res: Result) -> tuple[float, float]:
    """Host formula: parabolic sub-pixel offset (dx, dy) of the best position, in pixels."""
    sgn = 1 if res.mode == ZNCC else -1

    def parab(m, p):
        if m is None or p is None:
            return 0.0
        c = sgn * res.score
        m, p = sgn * m, sgn * p
        d = m - 2 * c + p
        return 0.0 if d >= 0 else min(max(0.5 * (m - p) / d, -0.5), 0.5)   # d < 0: no NaN

    return parab(res.left, res.right), parab(res.up, res.down)


# ---- packets ---------------------------------------------------------------------------

def request_words(req: Request, last: bool) -> list[int]:
    """The 32-bit words of one request packet (BRIEF: the descriptor's bit i in bit i % 32 of
    word 3 + i // 32, the rest of the signature words 0)."""
    flat = req.sig.astype(np.int64).ravel()
    flat = np.concatenate([flat, np.zeros((-len(flat)) % 4, np.int64)])
    sigw = (flat[0::4] | flat[1::4] << 8 | flat[2::4] << 16 | flat[3::4] << 24).tolist()
    if req.mode == BRIEF:
        bits = request_descriptor(req)
        sigw = [0] * len(sigw)
        for i in np.nonzero(bits)[0]:
            sigw[i // 32] |= 1 << (i % 32)
    return [req.mode | (LAST_FLAG if last else 0), req.x0 | req.y0 << 16,
            req.nx | req.ny << 16] + [int(v) for v in sigw]


def request_beats(reqs) -> list[tuple[int, int, int]]:
    """A request set as AXI4-Stream beats (data, tuser=0, tlast)."""
    beats = []
    for i, r in enumerate(reqs):
        words = request_words(r, i == len(reqs) - 1)
        beats += [(w, 0, int(k == len(words) - 1)) for k, w in enumerate(words)]
    return beats


def _u32(v: int | None) -> int:
    return 0 if v is None else int(v) & 0xFFFFFFFF


def result_words(res: Result) -> list[int]:
    """The 8 words of one result packet."""
    flags = 0
    for bit, v in zip(range(16, 21), (res.second, res.left, res.right, res.up, res.down)):
        flags |= (v is not None) << bit
    return [res.index | res.mode << 8 | flags, res.x | res.y << 16, _u32(res.score),
            _u32(res.second), _u32(res.left), _u32(res.right), _u32(res.up), _u32(res.down)]


def parse_result(words) -> Result:
    """Inverse of :func:`result_words`."""
    w = [int(v) & 0xFFFFFFFF for v in words]

    def s32(v):
        return v - (1 << 32) if v & (1 << 31) else v

    def opt(bit, v):
        return s32(v) if w[0] >> bit & 1 else None

    return Result(w[0] & 0xFF, w[0] >> 8 & 3, w[1] & 0xFFFF, w[1] >> 16, s32(w[2]),
                  opt(16, w[3]), opt(17, w[4]), opt(18, w[5]), opt(19, w[6]), opt(20, w[7]))


def engine_cycles(req: Request) -> int:
    """Clocks the core's engine spends on one request once its rectangle has been captured
    (measured on the RTL, 1 pixel operation per clock): PW*PH + 5 per position (issue and
    pipeline drain; the ZNCC post unit, SW + 2 VW + 21 clocks, runs beside the next
    position), one clock per position for the score pass, and a tail (the last position's
    post unit, state changes, the 8-word packet) of 106 clocks for ZNCC, 16 for SAD."""
    ph, pw = req.sig.shape
    n = req.nx * req.ny
    if req.mode == BRIEF:   # 2 NB point reads, 3 clocks of address pipeline, PH row offsets
        return n * (2 * brief_bits(pw, ph) + 8) + n + 16 + ph
    return n * (pw * ph + 5) + n + (106 if req.mode == ZNCC else 16)
