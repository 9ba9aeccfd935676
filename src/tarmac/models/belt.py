"""Bit-exact integer model of the camera belt's grid stages (thesis §4.5.2, Fig. 4.25).

Three stages, all integer, as a hardware pipeline runs them (datasheet: ``docs/belt.md``):

1. **Pixel fetcher / combiner** (:func:`fetch_combine`). A table holds, for every grid cell,
   two 32-bit source words (primary, secondary); a word is
   ``valid[31] | camera[29:28] | address[21:0]`` with ``address = row · W + col`` in that
   camera's classified image (1 = obstacle, 0 = ground). The cell's measurement is the sum
   of the evidence of its valid sources, in log-odds units (1 LSB = 1/16 nat):
   ``+L_OCC`` (14 ≈ 16·ln(0.7/0.3)) for an obstacle pixel, ``L_FREE`` (−6 ≈ 16·ln(0.4/0.6))
   for a ground pixel, 0 for no source. So a cell seen by two cameras that disagree gets
   ``14 − 6 = +8``: obstacle wins (the safe side), and two agreeing views count twice.
   The thesis's table chose one pixel per cell (§7, future work: read both); a table with
   only primary words is exactly that.
2. **Rigid frame change** (:func:`rigid_fetch`): the output cell ``(c, r)`` reads the source
   cell ``(sc, sr)`` with ``X = a00·c + a01·r + a02``, ``Y = a10·c + a11·r + a12`` (coefficients
   in 2^-16 cell units, signed 32-bit; ``X``, ``Y`` exact 48-bit sums that the hardware adds
   incrementally along a row, as the warp core does with its numerators, eq. 2.24 with
   ``D = 1``: a rotation + translation on the flat ground has no projective part),
   ``sc = (X + 2^15) >> 16`` (nearest cell, round half up; ``>>`` is floor),
   ``sr = (Y + 2^15) >> 16``; outside the source grid the cell reads ``fill`` (0 = unknown).
3. **Accumulation** (:func:`accumulate`): ``L ← clamp(L + m, −L_MAX, L_MAX)`` per cell, int8
   storage (``L_MAX`` = 127, ±7.9 nat); a cell is *occupied* when ``L > 0``, *free* when
   ``L < 0``, *unknown* at 0.

The host side (``tarmac.belt``) builds the table from calibration + extrinsics and turns
odometry poses into the rigid coefficients (:func:`quantize_rigid`).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tarmac.errors import TarmacError

L_OCC, L_FREE, L_MAX = 14, -6, 127
#: Fraction bits of the rigid coefficients.
RIGID_FRAC = 16
#: Coefficient range (signed 32-bit) and accumulator range (signed 48-bit) of the rigid stage.
COEF_LIMIT, ACC_LIMIT = 1 << 31, 1 << 47
VALID_BIT, CAM_SHIFT, ADDR_MASK = 1 << 31, 28, (1 << 22) - 1


def source_word(cam: int, address: int) -> int:
    """One table word: valid, camera index (0..3), pixel address (row · W + col)."""
    if not (0 <= cam < 4 and 0 <= address <= ADDR_MASK):
        raise TarmacError(f"belt table: camera {cam} / address {address} out of range")
    return VALID_BIT | (cam << CAM_SHIFT) | address


def check_table(table: np.ndarray) -> np.ndarray:
    t = np.asarray(table)
    if t.ndim != 3 or t.shape[2] != 2 or t.dtype != np.uint32:
        raise TarmacError(f"belt table must be (rows, cols, 2) uint32, got {t.dtype} {t.shape}")
    return t


def check_log_odds(l_occ: int, l_free: int) -> None:
    """The log-odds steps the combiner (model and core) takes: two sources must fit in int8."""
    if not (-64 <= l_free <= 0 <= l_occ <= 63):
        raise TarmacError("belt: L_OCC must be in 0..63 and L_FREE in -64..0 (two sources fit in int8)")


@njit(cache=True, nogil=True)
def _fetch_combine(words, planes, sizes, l_occ, l_free, out):
    n = words.shape[0]
    for i in range(n):
        acc = 0
        for k in range(2):
            w = words[i, k]
            if w & 0x80000000:
                cam = (w >> 28) & 3
                a = w & 0x3FFFFF
                if a < sizes[cam]:
                    acc += l_occ if planes[cam, a] != 0 else l_free
        out[i] = acc


def fetch_combine(table: np.ndarray, classified, l_occ: int = L_OCC, l_free: int = L_FREE) -> np.ndarray:
    """The measurement grid (rows, cols) int8 from the table and four classified images.

    ``classified``: a sequence of up to four uint8 (H, W) images (0 ground, else obstacle),
    in the table's camera order; a missing camera (None) reads as no source.
    """
    t = check_table(table)
    check_log_odds(l_occ, l_free)
    sizes = np.zeros(4, np.int64)
    n_max = max((np.asarray(c).size for c in classified if c is not None), default=1)
    planes = np.zeros((4, n_max), np.uint8)
    for k, c in enumerate(classified):
        if c is None:
            continue
        c = np.asarray(c)
        if c.ndim != 2 or c.dtype != np.uint8:
            raise TarmacError(f"belt: classified image {k} must be (H, W) uint8, got {c.dtype} {c.shape}")
        planes[k, :c.size] = c.ravel()
        sizes[k] = c.size
    out = np.empty(t.shape[0] * t.shape[1], np.int8)
    _fetch_combine(t.reshape(-1, 2), planes, sizes, int(l_occ), int(l_free), out)
    return out.reshape(t.shape[:2])


def quantize_rigid(M) -> np.ndarray:
    """2x3 int64 coefficients (2^-16 cell units) of a float 2x3 map output cell -> source cell
    (``[sc, sr] = M @ [c, r, 1]``)."""
    M = np.asarray(M, dtype=np.float64)
    if M.shape != (2, 3) or not np.all(np.isfinite(M)):
        raise TarmacError(f"rigid map must be a finite 2x3 matrix, got {M.shape}")
    q = np.round(M * (1 << RIGID_FRAC)).astype(np.int64)
    if np.any(np.abs(q) >= COEF_LIMIT):
        raise TarmacError("rigid map out of the coefficient range (translation beyond 2^15 cells)")
    return q


@njit(cache=True, nogil=True)
def _rigid(src, q, rows, cols, fill, out):
    sh, sw = src.shape
    half = 1 << 15
    for r in range(rows):
        X = q[0, 1] * r + q[0, 2]  # the row's start, then + a00 per column (exact sums)
        Y = q[1, 1] * r + q[1, 2]
        for c in range(cols):
            sc = (X + half) >> 16
            sr = (Y + half) >> 16
            if 0 <= sc < sw and 0 <= sr < sh:
                out[r, c] = src[sr, sc]
            else:
                out[r, c] = fill
            X += q[0, 0]
            Y += q[1, 0]


def rigid_fetch(src: np.ndarray, q: np.ndarray, out_shape, fill: int = 0) -> np.ndarray:
    """Stage 2: every output cell reads its nearest source cell through ``q`` (see module)."""
    src = np.ascontiguousarray(src)
    if src.ndim != 2:
        raise TarmacError(f"rigid_fetch: source must be 2-D, got {src.shape}")
    q = np.asarray(q, dtype=np.int64)
    rows, cols = (int(v) for v in out_shape)
    corners = np.array([[0, 0], [cols - 1, 0], [0, rows - 1], [cols - 1, rows - 1]], np.int64)
    acc = corners @ q[:, :2].T + q[:, 2]
    if np.any(np.abs(acc) >= ACC_LIMIT):
        raise TarmacError("rigid_fetch: accumulator out of range")
    out = np.empty((rows, cols), src.dtype)
    _rigid(src, q, rows, cols, src.dtype.type(fill), out)
    return out


def accumulate(acc: np.ndarray, m: np.ndarray, l_max: int = L_MAX) -> np.ndarray:
    """Stage 3: ``clamp(acc + m, −l_max, l_max)`` as int8."""
    if not 1 <= l_max <= 127:
        raise TarmacError("belt: L_MAX must be in 1..127")
    s = np.asarray(acc, np.int16) + np.asarray(m, np.int16)
    return np.clip(s, -l_max, l_max).astype(np.int8)


#: Address word of the rigid address generator (``tarmac_belt_rigid``):
#: ``valid[24] | row[23:12] | col[11:0]`` of the source cell, 0 when outside the source grid.
ADDR_VALID = 1 << 24


def rigid_addresses(q: np.ndarray, out_shape, src_shape) -> np.ndarray:
    """The source cell of every output cell as the address generator emits it, (rows, cols)
    int64 words (see :data:`ADDR_VALID`); the same arithmetic as :func:`rigid_fetch`."""
    q = np.asarray(q, dtype=np.int64)
    rows, cols = (int(v) for v in out_shape)
    sh, sw = (int(v) for v in src_shape)
    if not (1 <= sw <= 4095 and 1 <= sh <= 4095):
        raise TarmacError(f"rigid_addresses: source grid {sw}x{sh} beyond 4095 cells")
    r, c = np.mgrid[0:rows, 0:cols].astype(np.int64)
    X = q[0, 0] * c + q[0, 1] * r + q[0, 2]
    Y = q[1, 0] * c + q[1, 1] * r + q[1, 2]
    sc, sr = (X + (1 << 15)) >> 16, (Y + (1 << 15)) >> 16
    ok = (sc >= 0) & (sc < sw) & (sr >= 0) & (sr < sh)
    return np.where(ok, ADDR_VALID | (sr << 12) | sc, 0).astype(np.int64)


#: Camera-enable mask of the fetcher/combiner core: bit k set when camera k has an image.
CAM_ALL = 0xF


def pack_classified(classified) -> tuple[np.ndarray, int]:
    """The four classified images as the fetcher core's image stream takes them: one (H, W)
    word per pixel position, bit k = camera k's pixel is an obstacle (``!= 0``), and the
    camera-enable mask (bit k clear for a missing camera, None). The cameras present must
    share one size (the belt's do; the core stores them side by side)."""
    present = [np.asarray(c) for c in classified if c is not None]
    if not present or len(classified) > 4:
        raise TarmacError("belt fetch: one to four classified images, at least one present")
    shape = present[0].shape
    if any(c.ndim != 2 or c.shape != shape or c.dtype != np.uint8 for c in present):
        raise TarmacError("belt fetch: the classified images must be uint8 (H, W) of one size")
    lanes = np.zeros((*shape, 4), np.uint8)
    en = 0
    for k, c in enumerate(classified):
        if c is not None:
            np.not_equal(c, 0, out=lanes[..., k], casting="unsafe")
            en |= 1 << k
    return lanes.view("<u4")[..., 0].astype(np.int64), en


def fetch_core(table_words: np.ndarray, pixels: np.ndarray, cam_en: int, pix_n: int,
               l_occ: int = L_OCC, l_free: int = L_FREE) -> np.ndarray:
    """Golden model of the fetcher/combiner core ``tarmac_belt_fetch`` on what its ports see.

    ``table_words``: (N, 2) uint32, the table beats of one grid frame (primary, secondary);
    ``pixels``: (M,) int, the image beats of the frame loaded before it in arrival order, lane
    k (bits ``8k+7:8k``) camera k's pixel (nonzero = obstacle); ``cam_en``: the mask captured
    at that image's SOF; ``pix_n``: the core's image store (``PIX_N`` pixels per camera):
    beats beyond it are not stored. The arithmetic is :func:`fetch_combine`'s (the same
    kernel): every enabled camera holds the first ``min(M, pix_n)`` pixels, a disabled one
    none, so a source reads as no source unless its camera is enabled and its address is
    below the stored count. Returns (N,) int8.
    """
    w = np.ascontiguousarray(table_words, np.uint32).reshape(-1, 2)
    check_log_odds(l_occ, l_free)
    p = np.asarray(pixels).ravel()[:pix_n]
    lanes = np.ascontiguousarray(p.astype("<u4")).view(np.uint8).reshape(-1, 4)  # lane k = camera k
    planes = np.zeros((4, max(p.size, 1)), np.uint8)
    planes[:, :p.size] = lanes.T != 0
    sizes = np.array([p.size if cam_en >> k & 1 else 0 for k in range(4)], np.int64)
    out = np.empty(w.shape[0], np.int8)
    _fetch_combine(w, planes, sizes, int(l_occ), int(l_free), out)
    return out
