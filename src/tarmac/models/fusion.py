"""Bit-exact model of ``tarmac_fusion``: an aligned IR and visible pair in, one RGB888 image out.

Inputs per pixel: ``ir`` (8 bits, the CLAHE output), ``vis`` (RGB888, channel c in bits 8c+7:8c
of the stream word, as everywhere in Tarmac). Output: RGB888. One pixel per clock, no
neighbourhood: every mode is a function of the two pixels at the same position, plus (inlay)
statistics of the previous IR frame. Settings (:class:`FusionSettings`) are captured at the
start-of-frame handshake of the IR port and hold for that frame.

Arithmetic (all integers; ``>>`` is an arithmetic shift, i.e. floor; ``sat`` clamps to 0..255):

* visible luma, BT.601 weights in 1/256: ``Y = (77 R + 150 G + 29 B + 128) >> 8`` (0..255).
* ``ycbcr`` (thesis §4.4, "the channel Y is mixed with the infrared"): ``Yf = (w IR + (256 − w) Y
  + 128) >> 8`` with ``w = weight`` (0..256); chroma is kept by adding the luma change to every
  channel, ``out_c = sat(c + Yf − Y)`` (exact for BT.601 Y'CbCr, whose inverse is
  ``c = Y + a_c Cb + b_c Cr``; no CbCr round trip, so no rounding of the chroma).
* ``hsv`` (thesis §4.4, "the channel H is mixed with the infrared"): integer hexcone HSV with
  ``V = max``, ``S = (Δ · R16[max] + 128) >> 8`` (0..256, ``Δ = max − min``) and hue
  ``H = 256·sector + ((num · R16[Δ] + 128) >> 8)`` in 0..1535 (6 sectors of 256), where
  ``R16[d] = round(65536 / d)`` is a 256-entry reciprocal table (``R16[0] = 0``); the IR level
  is a hue ``6·IR`` (cold red → hot magenta) mixed as ``H' = (w·6·IR + (256 − w)·H + 128) >> 8``
  (no wrap-around), then HSV → RGB with ``p = V(256 − S) >> 8``,
  ``q = V(256 − (S f >> 8)) >> 8``, ``t = V(256 − (S (256 − f) >> 8)) >> 8``,
  ``f = H' & 255``. As the thesis found, colour carries the IR, brightness does not: it reads
  at day and fails at night.
* ``inlay`` (thesis §4.4: pixels above mean + k·σ are inlaid): statistics of IR frame N decide
  frame N+1. At the end of frame N: ``m16 = floor(16 ΣIR / n)``, ``q256 = floor(256 ΣIR² / n)``,
  ``σ16 = isqrt(max(q256 − m16², 0))`` (mean and deviation with 4 fraction bits). For frame N+1
  with ``k = k4 / 4`` (``k4`` 0..15) a pixel is hot when ``16 IR > m16 + ((k4 σ16) >> 2)``;
  hot pixels become ``(max(R, IR), G (256 − w) >> 8, B (256 − w) >> 8)``, the others stay
  visible. The first frame, and a frame after a statistics failure (see the datasheet), have no
  statistics: nothing is hot.
* ``max`` (beyond the thesis; chosen by measurement, ``docs/cores/fusion.md``): ``Yf = max(IR,
  Y)``, ``out_c = sat(c + Yf − Y)``: every pixel takes the brighter of the two luminances, so a
  warm body in the dark and a lit marking by day both survive, at no cost (no neighbourhood,
  one comparator).

Latency of the RTL: see the datasheet; the model has none (frame in, frame out).
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

from tarmac.errors import TarmacError

#: Mode name -> the core's ``cfg_mode`` code.
MODES = {"ycbcr": 0, "hsv": 1, "inlay": 2, "max": 3}

#: 256-entry reciprocal table of the HSV mode: round(65536 / d), 0 for d = 0 (17 bits wide).
R16 = np.array([0] + [(65536 + d // 2) // d for d in range(1, 256)], dtype=np.int64)
R16_32 = R16.astype(np.int32)  # products stay below 2^31 (|num| <= 255, R16 <= 65536)


@dataclass(frozen=True)
class FusionSettings:
    """Run-time settings of one frame (``cfg_mode``, ``cfg_weight``, ``cfg_k``)."""

    mode: str = "max"
    weight: int = 128  # 0..256: IR share (ycbcr, hsv) or inlay strength
    k4: int = 6  # inlay threshold k in quarter sigmas (0..15; 6 = 1.5 sigma)

    def __post_init__(self):
        if self.mode not in MODES:
            raise TarmacError(f"unknown fusion mode {self.mode!r} (choose from {', '.join(MODES)})")
        if not 0 <= int(self.weight) <= 256:
            raise TarmacError(f"fusion weight must be 0..256 (got {self.weight})")
        if not 0 <= int(self.k4) <= 15:
            raise TarmacError(f"inlay k4 (quarter sigmas) must be 0..15 (got {self.k4})")


@dataclass(frozen=True)
class IrStats:
    """Statistics of one IR frame, as the core keeps them for the next frame."""

    m16: int  # floor(16 * mean)
    sigma16: int  # isqrt(max(floor(256 * mean of squares) - m16^2, 0))


def _check_pair(ir: np.ndarray, vis: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ir = np.asarray(ir)
    vis = np.asarray(vis)
    if ir.dtype != np.uint8 or ir.ndim != 2:
        raise TarmacError(f"IR must be an 8-bit single-channel image (got {ir.dtype} {ir.shape})")
    if vis.dtype != np.uint8 or vis.ndim != 3 or vis.shape[2] != 3:
        raise TarmacError(f"visible must be an 8-bit RGB image (got {vis.dtype} {vis.shape})")
    if vis.shape[:2] != ir.shape:
        raise TarmacError(f"IR is {ir.shape[1]}x{ir.shape[0]} but visible is "
                          f"{vis.shape[1]}x{vis.shape[0]}: fusion needs aligned images of one size")
    return ir, vis


def luma(vis: np.ndarray) -> np.ndarray:
    """BT.601 luma in 1/256 weights, rounded: (77 R + 150 G + 29 B + 128) >> 8."""
    v = vis.astype(np.int32)
    return (77 * v[..., 0] + 150 * v[..., 1] + 29 * v[..., 2] + 128) >> 8


def _isqrt(x: np.ndarray) -> np.ndarray:
    """floor(sqrt(x)) for non-negative integers (exact, as the core's bit-serial root)."""
    x = np.asarray(x, dtype=np.int64)
    r = np.floor(np.sqrt(x.astype(np.float64))).astype(np.int64)
    r -= (r * r > x)  # float rounding can land one above
    r += ((r + 1) * (r + 1) <= x)
    return r


def ir_stats(ir: np.ndarray) -> IrStats:
    """The statistics the core computes at the end of an IR frame."""
    a = np.asarray(ir, dtype=np.int64)
    n = a.size
    s1, s2 = int(a.sum()), int((a * a).sum())
    m16 = (16 * s1) // n
    q256 = (256 * s2) // n
    return IrStats(m16, int(_isqrt(np.array(max(q256 - m16 * m16, 0)))))


def hot_mask(ir: np.ndarray, stats: IrStats | None, k4: int) -> np.ndarray:
    """Pixels the inlay mode inlays: 16 IR > m16 + ((k4 sigma16) >> 2); none without stats."""
    return 16 * np.asarray(ir, dtype=np.int64) > threshold16(stats, k4)


# One compiled loop per mode (the mode holds for a frame), each the core's arithmetic of the
# module docstring on flat pixel arrays.
@numba.njit(cache=True, nogil=True)
def _luma_kernel(ir, vis, use_max, w, out):  # pragma: no cover - compiled
    for k in range(ir.size):
        i = np.int32(ir[k])
        r, g, b = np.int32(vis[3 * k]), np.int32(vis[3 * k + 1]), np.int32(vis[3 * k + 2])
        y = (77 * r + 150 * g + 29 * b + 128) >> 8
        if use_max:
            yf = i if i > y else y
        else:
            yf = (w * i + (256 - w) * y + 128) >> 8
        d = yf - y
        out[3 * k] = min(max(r + d, 0), 255)
        out[3 * k + 1] = min(max(g + d, 0), 255)
        out[3 * k + 2] = min(max(b + d, 0), 255)


@numba.njit(cache=True, nogil=True)
def _inlay_kernel(ir, vis, w, thr, out):  # pragma: no cover - compiled
    for k in range(ir.size):
        i = np.int32(ir[k])
        r, g, b = np.int32(vis[3 * k]), np.int32(vis[3 * k + 1]), np.int32(vis[3 * k + 2])
        if 16 * i > thr:
            out[3 * k] = i if i > r else r
            out[3 * k + 1] = (g * (256 - w)) >> 8
            out[3 * k + 2] = (b * (256 - w)) >> 8
        else:
            out[3 * k], out[3 * k + 1], out[3 * k + 2] = r, g, b


@numba.njit(cache=True, nogil=True)
def _hsv_kernel(ir, vis, w, recip, out):  # pragma: no cover - compiled
    for k in range(ir.size):
        i = np.int32(ir[k])
        r, g, b = np.int32(vis[3 * k]), np.int32(vis[3 * k + 1]), np.int32(vis[3 * k + 2])
        mx = max(r, max(g, b))
        dl = mx - min(r, min(g, b))
        s = (dl * recip[mx] + 128) >> 8
        hue = np.int32(0)
        if dl != 0:
            if mx == r:
                base, num = 0, g - b
            elif mx == g:
                base, num = 512, b - r
            else:
                base, num = 1024, r - g
            hue = base + ((num * recip[dl] + 128) >> 8)
            if hue < 0:
                hue += 1536
        h2 = (w * 6 * i + (256 - w) * hue + 128) >> 8
        sector, f = h2 >> 8, h2 & 255
        p = (mx * (256 - s)) >> 8
        q = (mx * (256 - ((s * f) >> 8))) >> 8
        t = (mx * (256 - ((s * (256 - f)) >> 8))) >> 8
        if sector == 0:
            cr, cg, cb = mx, t, p
        elif sector == 1:
            cr, cg, cb = q, mx, p
        elif sector == 2:
            cr, cg, cb = p, mx, t
        elif sector == 3:
            cr, cg, cb = p, q, mx
        elif sector == 4:
            cr, cg, cb = t, p, mx
        else:
            cr, cg, cb = mx, p, q
        out[3 * k], out[3 * k + 1], out[3 * k + 2] = cr, cg, cb


#: Threshold the inlay mode compares 16 IR with when there are no statistics (never exceeded).
NO_STATS_THRESHOLD = 0xFFFF


def threshold16(stats: IrStats | None, k4: int) -> int:
    """The inlay threshold of a frame: m16 + ((k4 sigma16) >> 2), or never without stats."""
    return NO_STATS_THRESHOLD if stats is None else stats.m16 + ((int(k4) * stats.sigma16) >> 2)


def fuse_frame(ir: np.ndarray, vis: np.ndarray, settings: FusionSettings = FusionSettings(),
               stats: IrStats | None = None) -> np.ndarray:
    """Fuse one aligned pair (IR H×W uint8, visible H×W×3 uint8 RGB) -> H×W×3 uint8 RGB.

    ``stats`` are the previous IR frame's (:func:`ir_stats`), used by the inlay mode only.

    Examples
    --------
    >>> ir = np.full((2, 2), 200, np.uint8); vis = np.zeros((2, 2, 3), np.uint8)
    >>> fuse_frame(ir, vis, FusionSettings("max"))[0, 0].tolist()
    [200, 200, 200]
    """
    ir, vis = _check_pair(ir, vis)
    out = np.empty_like(vis)
    i, v, o = np.ascontiguousarray(ir).ravel(), np.ascontiguousarray(vis).ravel(), out.reshape(-1)
    w = int(settings.weight)
    if settings.mode in ("ycbcr", "max"):
        _luma_kernel(i, v, settings.mode == "max", w, o)
    elif settings.mode == "inlay":
        _inlay_kernel(i, v, w, threshold16(stats, settings.k4), o)
    else:
        _hsv_kernel(i, v, w, R16_32, o)
    return out


def fuse_sequence(irs, viss, settings, stats_from=None) -> list[np.ndarray]:
    """Fuse frames in order as the core does, IR statistics handed from frame to frame.

    ``settings`` is one :class:`FusionSettings` for all frames or a list, one per frame.
    ``stats_from[k]`` is the index of the frame whose statistics frame ``k`` uses (``None``:
    none yet); by default the previous frame's, which is what the core does when every
    vertical blanking is at least the statistics engine's latency (the datasheet's minimum).
    With shorter blanking the core keeps older statistics; the RTL tests give the index.
    """
    irs, viss = list(irs), list(viss)
    if len(irs) != len(viss):
        raise TarmacError(f"{len(irs)} IR frames but {len(viss)} visible frames")
    per = list(settings) if isinstance(settings, (list, tuple)) else [settings] * len(irs)
    if len(per) != len(irs):
        raise TarmacError(f"{len(per)} settings for {len(irs)} frames")
    src = list(stats_from) if stats_from is not None else [None] + list(range(len(irs) - 1))
    if len(src) != len(irs) or any(j is not None and not 0 <= j < k for k, j in enumerate(src)):
        raise TarmacError(f"stats_from must name an earlier frame for each frame (got {src})")
    # only the inlay mode reads statistics: the frames it reads them from (two full-frame
    # int64 passes each, most of the max mode's time when computed for every frame)
    need = {j for s, j in zip(per, src) if j is not None and s.mode == "inlay"}
    stats = {j: ir_stats(irs[j]) for j in sorted(need)}
    return [fuse_frame(ir, vis, s, stats.get(j)) for ir, vis, s, j in zip(irs, viss, per, src)]
