"""Bit-exact golden model of ``tarmac_harris`` (Harris response and best point per tile).

Contract: ``docs/cores/harris.md``. Arithmetic (thesis §2.10.1, §4.7.3; every value an
integer, widths are the RTL's):

* gradients, eq. 2.28/2.29 (applied as convolutions: right minus left, bottom minus top)::

      Ix = sum_j I(x+1, y+j) - I(x-1, y+j)    Iy = sum_i I(x+i, y+1) - I(x+i, y-1)   (s11)

* products ``Ix^2``, ``Iy^2`` (u20) and ``Ix*Iy`` (s21);
* Gaussian weight w (eq. 4.3, DESIGN.md's corrected mask ``[10 16 10; 16 26 16; 10 16 10]``,
  sum 130) and the scale of M: ``A = (sum w*Ix^2 + 2^10) >> 11`` i.e. the Gaussian's /128
  and a further /16 that puts the entries of M in 16/17 bits (one 18x18 multiplier each);
  the same for ``C`` (Iy^2) and ``B`` (Ix*Iy, arithmetic shift): A, C u16, B s17;
* response (eq. 2.31-2.33): ``R = A*C - B*B - ((K_NUM * (A+C)^2) >> K_SHIFT)``, int32
  (k = K_NUM / 2^K_SHIFT, default 41/1024 = 0.0400);
* border: R = 0 where the 5x5 neighbourhood of the centre leaves the frame (2 px).

Best point per tile (Algorithm 1): the frame is cut in ``2^TILE_LOG2`` squares (the last
row/column of tiles may be partial), tile index ``ty * TILES_X + tx``; in raster order the first pixel of a tile initialises its point and a
later pixel replaces it only when its response is strictly greater. The tiles cover the
centres 0 ... W-3 x 0 ... H-3 (those the stream visits) and ``TILES_X = ceil((MAX_W-2)/T)``.
Border pixels take part with the response ``INT32_MIN`` (they never win against an inner pixel). A point is valid
when its response is above ``INT32_MIN`` and at least ``threshold``.

Beyond the thesis: 3x3 non-maximum suppression (model and RTL, ``nms``) and the K best points
per tile (model only, ``k_best``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

#: Gaussian mask (eq. 4.3 as corrected in DESIGN.md), applied /128.
GAUSS = np.array([[10, 16, 10], [16, 26, 16], [10, 16, 10]], dtype=np.int64)
#: Right shift from the weighted product sums to the entries of M: 7 (/128) + 4 (scale).
M_SHIFT = 11
#: Default k = 41/1024 = 0.0400 (thesis: k between 0.04 and 0.06).
K_NUM, K_SHIFT = 41, 10
TILE_LOG2 = 7
INT32_MIN = -(1 << 31)
RADIUS = 2  # 5x5 neighbourhood: 3x3 gradient + 3x3 Gaussian


def check_k(k_num: int, k_shift: int) -> None:
    """k must be in (0, 1/8]: above 1/8 the response can leave int32."""
    if not (0 < k_num and 0 <= k_shift <= 24 and k_num * 8 <= (1 << k_shift)):
        raise ValueError(f"k = K_NUM / 2^K_SHIFT must be in (0, 1/8] (got {k_num}/2^{k_shift})")


def check_image(img) -> np.ndarray:
    img = np.asarray(img)
    if img.ndim != 2 or img.dtype != np.uint8:
        raise ValueError(f"expected an H x W uint8 image, got {img.dtype} {img.shape}")
    return img


@njit(cache=True, nogil=True)
def _gradients(img, ix, iy):
    h, w = img.shape
    for y in range(1, h - 1):
        r0 = img[y - 1]
        r1 = img[y]
        r2 = img[y + 1]
        for x in range(1, w - 1):
            ix[y, x] = (np.int32(r0[x + 1]) + r1[x + 1] + r2[x + 1]) - (np.int32(r0[x - 1]) + r1[x - 1] + r2[x - 1])
            iy[y, x] = (np.int32(r2[x - 1]) + r2[x] + r2[x + 1]) - (np.int32(r0[x - 1]) + r0[x] + r0[x + 1])


@njit(cache=True, nogil=True, boundscheck=False)
def _response(img, k_num, k_shift, out):
    h, w = img.shape
    # Ix^2, Iy^2 (u20), Ix*Iy (s21) and their 3x3 weighted sums (< 2^28) all fit int32; only
    # the response's products need 64 bits. One pass over the rows: the gradients of row y
    # (eq. 2.28/2.29) and their products go into a ring of three rows, each computed once;
    # then centre row y-1 gets the three column sums over rows y-2..y and the mask as
    # 10 * box + 6 * plus + 10 * centre.
    half = np.int32(1) << (M_SHIFT - 1)
    pxx = np.zeros((3, w), np.int32)
    pyy = np.zeros((3, w), np.int32)
    pxy = np.zeros((3, w), np.int32)
    vxx = np.zeros(w, np.int32)
    vyy = np.zeros(w, np.int32)
    vxy = np.zeros(w, np.int32)
    for y in range(1, h - 1):
        r0 = img[y - 1]
        r1 = img[y]
        r2 = img[y + 1]
        qxx = pxx[y % 3]
        qyy = pyy[y % 3]
        qxy = pxy[y % 3]
        for x in range(1, w - 1):
            gx = (np.int32(r0[x + 1]) + r1[x + 1] + r2[x + 1]) - (np.int32(r0[x - 1]) + r1[x - 1] + r2[x - 1])
            gy = (np.int32(r2[x - 1]) + r2[x] + r2[x + 1]) - (np.int32(r0[x - 1]) + r0[x] + r0[x + 1])
            qxx[x] = gx * gx
            qyy[x] = gy * gy
            qxy[x] = gx * gy
        yc = y - 1  # the centre row: its 5x5 neighbourhood inside the frame
        if yc < 2 or yc > h - 3:
            continue
        axx, cxx, bxx = pxx[(y - 2) % 3], pxx[yc % 3], qxx
        ayy, cyy, byy = pyy[(y - 2) % 3], pyy[yc % 3], qyy
        axy, cxy, bxy = pxy[(y - 2) % 3], pxy[yc % 3], qxy
        for x in range(1, w - 1):
            vxx[x] = axx[x] + cxx[x] + bxx[x]
            vyy[x] = ayy[x] + cyy[x] + byy[x]
            vxy[x] = axy[x] + cxy[x] + bxy[x]
        oy = out[yc]
        for x in range(2, w - 2):
            sxx = 10 * (vxx[x - 1] + vxx[x] + vxx[x + 1]) + 6 * (vxx[x] + cxx[x - 1] + cxx[x + 1]) + 10 * cxx[x]
            syy = 10 * (vyy[x - 1] + vyy[x] + vyy[x + 1]) + 6 * (vyy[x] + cyy[x - 1] + cyy[x + 1]) + 10 * cyy[x]
            sxy = 10 * (vxy[x - 1] + vxy[x] + vxy[x + 1]) + 6 * (vxy[x] + cxy[x - 1] + cxy[x + 1]) + 10 * cxy[x]
            a = np.int64((sxx + half) >> M_SHIFT)
            c = np.int64((syy + half) >> M_SHIFT)
            b = np.int64((sxy + half) >> M_SHIFT)
            t = a + c
            oy[x] = a * c - b * b - ((k_num * t * t) >> k_shift)


def gradients(img) -> tuple[np.ndarray, np.ndarray]:
    """Ix, Iy (int32, centred; 0 on the 1-pixel border) of an H x W uint8 image."""
    img = check_image(img)
    ix = np.zeros(img.shape, np.int32)
    iy = np.zeros(img.shape, np.int32)
    _gradients(img, ix, iy)
    return ix, iy


def response(img, k_num: int = K_NUM, k_shift: int = K_SHIFT) -> np.ndarray:
    """Harris response R (int32, centred: ``R[y, x]`` is the response of pixel (x, y)).

    Examples
    --------
    >>> img = np.zeros((8, 8), np.uint8); img[4:, 4:] = 200
    >>> divmod(int(response(img).argmax()), 8)  # the corner pixel (4, 4)
    (4, 4)
    """
    check_k(k_num, k_shift)
    img = np.ascontiguousarray(check_image(img))
    out = np.zeros(img.shape, np.int32)
    _response(img, np.int64(k_num), np.int64(k_shift), out)
    return out


@dataclass
class TilePoints:
    """Best point of every tile of a frame (arrays indexed by tile index)."""

    x: np.ndarray          # int64, column of the point (input pixel coordinates)
    y: np.ndarray          # int64
    response: np.ndarray   # int64
    valid: np.ndarray      # bool
    tiles_x: int           # tile columns of the index (ceil((MAX_W - 2) / T))
    grid: tuple[int, int]  # tiles of this frame: (rows, columns)
    k: int = 1             # slots per tile: entry tile * k + slot (best first)

    def in_frame(self) -> np.ndarray:
        """Entry indices of the tiles that exist in this frame, in index order."""
        ty, tx = np.mgrid[0:self.grid[0], 0:self.grid[1]]
        t = (ty * self.tiles_x + tx).ravel()
        return (t[:, None] * self.k + np.arange(self.k)[None, :]).ravel()

    def points(self) -> list[dict]:
        """Valid points as ``{"x", "y", "response", "tile"}`` dicts, tile order."""
        return [{"x": int(self.x[e]), "y": int(self.y[e]), "response": int(self.response[e]),
                 "tile": int(e) // self.k} for e in self.in_frame() if self.valid[e]]


@njit(cache=True, nogil=True, boundscheck=False)
def _tiles(r, cand, use_cand, hh, ww, tile_log2, tiles_x, bx, by, br):
    # Algorithm 1 over the centres 0 ... ww-1 x 0 ... hh-1, a row segment (one row of one
    # tile) at a time, as the RTL does: the segment's best is the first of its strictly
    # greatest responses (its first pixel when nothing beats INT32_MIN: border and, with
    # use_cand, non-candidates count as INT32_MIN), merged into the tile's point when the
    # segment opens the tile or beats it (the earlier rows win ties).
    h, w = r.shape
    t_side = 1 << tile_log2
    rmin = np.int64(-(1 << 31))
    for y in range(hh):
        ty = y >> tile_log2
        row_in = RADIUS <= y < h - RADIUS
        ry = r[y]
        cy = cand[y if use_cand else 0]
        first_row = (y & (t_side - 1)) == 0
        x0 = 0
        while x0 < ww:
            x1 = min(ww, x0 + t_side)
            t = ty * tiles_x + (x0 >> tile_log2)
            sb = rmin
            sx = x0
            if row_in:
                for x in range(max(x0, RADIUS), min(x1, w - RADIUS)):
                    v = np.int64(ry[x])
                    if v > sb and (not use_cand or cy[x]):
                        sb = v
                        sx = x
            if first_row or br[t] < sb:
                br[t] = sb
                bx[t] = sx
                by[t] = y
            x0 = x1


def tiles_x_of(max_w: int, tile_log2: int = TILE_LOG2) -> int:
    """Tile columns of the index for frames up to ``max_w`` (RTL ``TILES_X``)."""
    t = 1 << tile_log2
    return max(1, -(-(max_w - 2) // t))


def local_max(r: np.ndarray) -> np.ndarray:
    """3x3 non-maximum suppression: R > its 4 neighbours before it in raster order and >=
    the 4 after (ties go to the first); False on the 1-px frame edge."""
    r = np.asarray(r, np.int64)
    h, w = r.shape
    keep = np.zeros((h, w), bool)
    if h < 3 or w < 3:
        return keep
    c = r[1:-1, 1:-1]
    k = np.ones(c.shape, bool)
    for dy in (-1, 0, 1):
        for dx in (-1, 0, 1):
            if dy == dx == 0:
                continue
            nb = r[1 + dy:h - 1 + dy, 1 + dx:w - 1 + dx]
            k &= (c > nb) if (dy < 0 or (dy == 0 and dx < 0)) else (c >= nb)
    keep[1:-1, 1:-1] = k
    return keep


def tile_best(r: np.ndarray, tile_log2: int = TILE_LOG2, max_w: int | None = None,
              threshold: int = INT32_MIN, nms: bool = False) -> TilePoints:
    """Algorithm 1 on a centred response image (see the module docstring).

    The tiles cover the centres the stream visits, columns 0 ... W-3 and rows 0 ... H-3 (the
    last two rows and columns are border in any case): ``ceil((W-2)/T)`` x ``ceil((H-2)/T)``
    tiles, none when W or H < 3. With ``nms`` (RTL ``NMS = 1``) only 3x3 local maxima
    (:func:`local_max`) take part, and the centres span 0 ... W-4 x 0 ... H-4 (the NMS window
    lags one more pixel and row): ``ceil((W-3)/T)`` x ``ceil((H-3)/T)`` tiles.
    """
    r = np.asarray(r)
    h, w = r.shape
    t = 1 << tile_log2
    ofs = 3 if nms else 2
    max_w = w if max_w is None else max_w
    tiles_x = tiles_x_of(max_w, tile_log2)
    grid = (max(0, -(-(h - ofs) // t)), max(0, -(-(w - ofs) // t)))
    n = max(1, -(-(max(h, 3) - 2) // t)) * tiles_x
    bx = np.zeros(n, np.int64)
    by = np.zeros(n, np.int64)
    br = np.full(n, INT32_MIN, np.int64)
    if grid[0] and grid[1]:
        # candidates: the centres whose 5x5 neighbourhood is inside the frame (the border,
        # RADIUS px, takes part as INT32_MIN) and, with nms, the 3x3 local maxima
        cand = local_max(r) if nms else np.zeros((1, 1), np.bool_)
        _tiles(np.ascontiguousarray(r), cand, nms, h - ofs, w - ofs, tile_log2, tiles_x, bx, by, br)
    valid = (br > INT32_MIN) & (br >= threshold)
    return TilePoints(bx, by, br, valid, tiles_x, grid)


def k_best(r: np.ndarray, tile_log2: int = TILE_LOG2, k: int = 1, nms: bool = True,
           threshold: int = INT32_MIN, max_w: int | None = None) -> list[dict]:
    """Model-only extension (not in the RTL): the K strongest points of every tile.

    Same tiles and candidates as :func:`tile_best` (with ``nms``: the 3x3 local maxima);
    points below ``threshold`` are dropped; within a tile, best response first, raster order
    on ties. ``k = 1`` gives exactly the valid points of :func:`tile_best`. Returns point
    dicts (``x``, ``y``, ``response``, ``tile``) in tile order.
    """
    from tarmac.models.window import inner_mask

    if k < 1:
        raise ValueError(f"k must be >= 1 (got {k})")
    r = np.asarray(r, dtype=np.int64)
    h, w = r.shape
    ofs = 3 if nms else 2
    if h <= ofs or w <= ofs:
        return []
    cand = inner_mask(h, w, RADIUS) & (r >= threshold)
    if nms:
        cand &= local_max(r)
    cand[h - ofs:, :] = False
    cand[:, w - ofs:] = False
    tiles_x = tiles_x_of(w if max_w is None else max_w, tile_log2)
    ys, xs = np.nonzero(cand)
    tid = (ys >> tile_log2) * tiles_x + (xs >> tile_log2)
    resp = r[ys, xs]
    order = np.lexsort((xs, ys, -resp, tid))  # tile, best first, raster on ties
    out, count = [], {}
    for i in order:
        c = count.get(int(tid[i]), 0)
        if c < k:
            count[int(tid[i])] = c + 1
            out.append({"x": int(xs[i]), "y": int(ys[i]), "response": int(resp[i]), "tile": int(tid[i])})
    return out


#: The thesis's float Gaussian (eq. 4.3, left side).
FLOAT_GAUSS = np.array([[0.0751, 0.1238, 0.0751], [0.1238, 0.2042, 0.1238], [0.0751, 0.1238, 0.0751]])


def tile_k_best(r: np.ndarray, tile_log2: int = TILE_LOG2, k: int = 4, max_w: int | None = None,
                threshold: int = INT32_MIN, nms: bool = False) -> TilePoints:
    """The RTL's K-best banks (``K_BEST = k`` >= 2): per tile the k best candidates (same
    tiles and candidates as :func:`tile_best`), best first, raster order on ties; a slot is
    valid when its response >= ``threshold``; empty slots are (invalid, INT32_MIN, 0, 0)."""
    r = np.asarray(r)
    h, w = r.shape
    base = tile_best(r, tile_log2, max_w, INT32_MIN, nms)
    n = len(base.x)
    x = np.zeros(n * k, np.int64)
    y = np.zeros(n * k, np.int64)
    resp = np.full(n * k, INT32_MIN, np.int64)
    fill = {}
    for p in k_best(r, tile_log2, k, nms, INT32_MIN, max_w):
        e = p["tile"] * k + fill.get(p["tile"], 0)
        fill[p["tile"]] = fill.get(p["tile"], 0) + 1
        x[e], y[e], resp[e] = p["x"], p["y"], p["response"]
    valid = (resp > INT32_MIN) & (resp >= threshold)
    return TilePoints(x, y, resp, valid, base.tiles_x, base.grid, k)


def float_response(img, k: float = K_NUM / 2**K_SHIFT, mask: np.ndarray = FLOAT_GAUSS) -> np.ndarray:
    """Float reference (cv2.cornerHarris-style) with the same kernels.

    Gradients with eq. 2.28/2.29, products, a float Gaussian (default the thesis's float mask
    0.0751 / 0.1238 / 0.2042 of eq. 4.3; ``GAUSS / 128`` isolates the rounding),
    ``R = det - k trace^2``; float64, centred, 0 on the 2-px border. On the fixed-point
    scale R_float ~ 256 * R (the core's M is 16x smaller).
    """
    import cv2

    f = check_image(img).astype(np.float64)
    kx = np.array([[-1, 0, 1]] * 3, np.float64)
    ix = cv2.filter2D(f, -1, kx, borderType=cv2.BORDER_CONSTANT)
    iy = cv2.filter2D(f, -1, kx.T.copy(), borderType=cv2.BORDER_CONSTANT)
    g = np.asarray(mask, np.float64)
    a = cv2.filter2D(ix * ix, -1, g, borderType=cv2.BORDER_CONSTANT)
    c = cv2.filter2D(iy * iy, -1, g, borderType=cv2.BORDER_CONSTANT)
    b = cv2.filter2D(ix * iy, -1, g, borderType=cv2.BORDER_CONSTANT)
    r = a * c - b * b - k * (a + c) ** 2
    from tarmac.models.window import inner_mask

    r[~inner_mask(*r.shape, RADIUS)] = 0.0
    return r


def float_tile_best(rf: np.ndarray, tile_log2: int = TILE_LOG2) -> TilePoints:
    """Per-tile argmax of a float response, same tiles (centres 0 ... W-3) and tie rule as
    :func:`tile_best`; indexed like it with ``max_w = W``."""
    from tarmac.models.window import inner_mask

    h, w = rf.shape
    t = 1 << tile_log2
    gy, gx = max(0, -(-(h - 2) // t)), max(0, -(-(w - 2) // t))
    tiles_x = tiles_x_of(w, tile_log2)
    n = max(1, gy) * tiles_x
    x = np.zeros(n, np.int64)
    y = np.zeros(n, np.int64)
    v = np.full(n, -np.inf)
    m = np.where(inner_mask(h, w, RADIUS), rf, -np.inf)[:h - 2, :w - 2]
    for ty in range(gy):
        for tx in range(gx):
            blk = m[ty * t:(ty + 1) * t, tx * t:(tx + 1) * t]
            k = int(np.argmax(blk))
            yy, xx = divmod(k, blk.shape[1])
            i = ty * tiles_x + tx
            x[i], y[i], v[i] = tx * t + xx, ty * t + yy, blk[yy, xx]
    return TilePoints(x, y, v, np.isfinite(v), tiles_x, (gy, gx))
