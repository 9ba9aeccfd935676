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

import numpy as np

from tarmac.errors import TarmacError

#: Mode name -> the core's ``cfg_mode`` code.
MODES = {"ycbcr": 0, "hsv": 1, "inlay": 2, "max": 3}

#: 256-entry reciprocal table of the HSV mode: round(65536 / d), 0 for d = 0 (17 bits wide).
R16 = np.array([0] + [(65536 + d // 2) // d for d in range(1, 256)], dtype=np.int64)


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


def _add_luma(vis: np.ndarray, delta: np.ndarray) -> np.ndarray:
    return np.clip(vis.astype(np.int32) + delta[..., None], 0, 255).astype(np.uint8)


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
    if stats is None:
        return np.zeros(np.shape(ir), dtype=bool)
    return 16 * np.asarray(ir, dtype=np.int64) > stats.m16 + ((k4 * stats.sigma16) >> 2)


def _rgb_to_hsv(vis: np.ndarray):
    v = vis.astype(np.int64)
    r, g, b = v[..., 0], v[..., 1], v[..., 2]
    mx = np.maximum(np.maximum(r, g), b)
    mn = np.minimum(np.minimum(r, g), b)
    delta = mx - mn
    s = (delta * R16[mx] + 128) >> 8
    # Sector base and signed numerator of the hexcone, the first maximum in R, G, B order.
    is_r = mx == r
    is_g = ~is_r & (mx == g)
    base = np.where(is_r, 0, np.where(is_g, 512, 1024))
    num = np.where(is_r, g - b, np.where(is_g, b - r, r - g))
    frac = (num * R16[delta] + 128) >> 8  # -256..256
    h = np.where(delta == 0, 0, (base + frac) % 1536)
    return h, s, mx


def _hsv_to_rgb(h, s, v) -> np.ndarray:
    sector = h >> 8
    f = h & 255
    p = (v * (256 - s)) >> 8
    q = (v * (256 - ((s * f) >> 8))) >> 8
    t = (v * (256 - ((s * (256 - f)) >> 8))) >> 8
    choices = [(v, t, p), (q, v, p), (p, v, t), (p, q, v), (t, p, v), (v, p, q)]
    out = np.zeros(h.shape + (3,), dtype=np.int64)
    for k, (cr, cg, cb) in enumerate(choices):
        sel = sector == k
        out[..., 0] = np.where(sel, cr, out[..., 0])
        out[..., 1] = np.where(sel, cg, out[..., 1])
        out[..., 2] = np.where(sel, cb, out[..., 2])
    return out.astype(np.uint8)


def fuse_frame(ir: np.ndarray, vis: np.ndarray, settings: FusionSettings = FusionSettings(),
               stats: IrStats | None = None) -> np.ndarray:
    """Fuse one aligned pair (IR H×W uint8, visible H×W×3 uint8 RGB) -> H×W×3 uint8 RGB.

    ``stats`` are the previous IR frame's (:func:`ir_stats`), used by the inlay mode only.
    """
    ir, vis = _check_pair(ir, vis)
    w = int(settings.weight)
    mode = settings.mode
    if mode in ("ycbcr", "max"):
        y = luma(vis)
        i = ir.astype(np.int32)
        yf = (w * i + (256 - w) * y + 128) >> 8 if mode == "ycbcr" else np.maximum(i, y)
        return _add_luma(vis, yf - y)
    if mode == "hsv":
        h, s, v = _rgb_to_hsv(vis)
        h2 = (w * 6 * ir.astype(np.int64) + (256 - w) * h + 128) >> 8
        return _hsv_to_rgb(h2, s, v)
    # inlay
    hot = hot_mask(ir, stats, settings.k4)
    out = vis.copy()
    keep = 256 - w
    out[..., 0] = np.where(hot, np.maximum(vis[..., 0], ir), vis[..., 0])
    out[..., 1] = np.where(hot, (vis[..., 1].astype(np.int32) * keep) >> 8, vis[..., 1])
    out[..., 2] = np.where(hot, (vis[..., 2].astype(np.int32) * keep) >> 8, vis[..., 2])
    return out


def fuse_sequence(irs, viss, settings) -> list[np.ndarray]:
    """Fuse frames in order as the core does, IR statistics handed from each frame to the next.

    ``settings`` is one :class:`FusionSettings` for all frames or a list, one per frame.
    """
    irs, viss = list(irs), list(viss)
    if len(irs) != len(viss):
        raise TarmacError(f"{len(irs)} IR frames but {len(viss)} visible frames")
    per = list(settings) if isinstance(settings, (list, tuple)) else [settings] * len(irs)
    if len(per) != len(irs):
        raise TarmacError(f"{len(per)} settings for {len(irs)} frames")
    out, stats = [], None
    for ir, vis, s in zip(irs, viss, per):
        out.append(fuse_frame(ir, vis, s, stats))
        stats = ir_stats(ir)
    return out
