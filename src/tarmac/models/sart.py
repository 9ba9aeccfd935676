"""Bit-exact model of ``tarmac_sart_top``: the core models composed exactly as the top wires them.

Per frame (thesis §5.10, Fig. 5.37):

* IR: ``ClaheModel.frame`` (pre-histogram 16→10 and CLAHE 10→8; frame N is equalised with the
  LUTs built from frame N−1) → ``remap_model`` with the IR table and ``N_LINES``;
* visible (RGB888, R in bits 7:0): ``remap_model`` with the visible table;
* display: ``fuse_frame`` of the two remapped frames, the IR statistics of the previous frame
  (inlay mode) as ``fuse_sequence`` hands them on;
* search results (``m_res_axis``): ``tarmac.models.active_search.search_frame`` of the frame's
  request set on the grey level of the remapped visible frame (``tarmac.sart.detect.grey``,
  the view SLAM tracks in), the 8-word result packets in request order; a frame without a
  set gives none;
* contours (``m_cnt_axis``): the contour byte of ``tarmac.models.sobel.stream_words`` of the
  display with the SOBEL threshold, as the core emits it (position (x, y) carries display
  pixel (x-1, y-1)'s contour, 0 in row 0, column 0);
* points: ``harris.response`` + ``tile_best`` (Algorithm 1, ``TILE_LOG2 = HARRIS_TILE``,
  ``K_BEST = 1``, no NMS) of the remapped IR frame, as the packet ``tarmac_sart_points``
  sends: a header ``tiles_x | tiles_y << 16 | frame << 32`` (frame: published frames since
  reset, from 1) and one word per tile of the frame's grid in raster order,
  ``R & 0xFFFFFFFF | x << 32 | y << 47 | valid << 62``, each followed by ``BRIEF / 64``
  words of the point's BRIEF descriptor (``tarmac.models.brief.describe`` on the remapped IR
  frame; bit i = pair i, word k holds bits 64k ... 64k + 63; all 0 where the point is too
  near the border to have one);
* bird's-eye grid and mono IPM (thesis eq. 4.1, §4.5.1), for a frame with ``SartSettings.ipm``:
  the grid ``bev`` (``m_fb_axis``) is ``tarmac.models.warp.warp_model`` of the display's grey
  level (``tarmac.sart.detect.grey``) with the BEV coefficients, ``BEV_LINES`` and the BEV
  fill, output = source = the frame size; the previous grid streamed in (``s_prev_axis``) is
  warped the same way with the EGO coefficients and ``EGO_LINES``; then
  ``tarmac.models.ipm_diff.ipm_diff_model`` (current grid a, warped previous b, threshold,
  gain, offset, 0 / 255) and ``tarmac.models.morph.morph_stream_model`` erosion
  (``MORPH_ERODE``) then dilation (``MORPH_DILATE``), as the streaming cores emit them
  (``m_obs_axis``). A warp's reach flag (a source row beyond its cache) is its
  ``status_err`` bit 3 (top bits 22 and 26): :attr:`SartFrame.status`.

Settings are one :class:`SartSettings` per frame, the values the registers hold when the
frame's IR start of frame is accepted. The top holds that SOF while CLAHE builds its LUTs,
so the model's "blanking long enough" (``blank_ok``) always holds. Inlay mode in the model
uses the previous frame's statistics, which the fusion core has only when the blanking at
its input covers its statistics latency (docs/cores/fusion.md); the other modes have no
such condition.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models import harris as hm
from tarmac.models.clahe import ClaheModel
from tarmac.models.fusion import FusionSettings, fuse_frame, ir_stats
from tarmac.models.remap import remap_model
from tarmac.models.sobel import stream_words

#: Parameters of the top (``rtl/sart/tarmac_sart.core``), full size.
PARAMS = {"MAX_W": 1024, "MAX_H": 768, "CLAHE_TILE": 256, "N_LINES": 256, "HARRIS_TILE": 7,
          "BRIEF": 256, "PTS_DEPTH": 512, "CFG_DEPTH": 4, "AS_PW": 11, "AS_PH": 11, "AS_NREQ": 16,
          "AS_CAP_AW": 11, "AS_POS_AW": 10, "BEV_LINES": 256, "EGO_LINES": 32, "MORPH_ERODE": 3,
          "MORPH_DILATE": 5}
#: The warps' register words of the identity (m00 = m11 = 2^28, m22 = 2^36: their reset).
WARP_IDENTITY = (1 << 28, 0, 0, 0, 1 << 28, 0, 0, 0, 1 << 36)
#: status_err bits of the two warps' reach flags (bit 3 of each warp's flags).
BEV_REACH_BIT, EGO_REACH_BIT = 19 + 3, 23 + 3


@dataclass(frozen=True)
class SartSettings:
    """One frame's register values (``tarmac_sart_regs.rdl``)."""

    clip: int = 8320
    smooth: int = 0
    flat_bins: int = 4
    fill_ir: int = 0
    fill_vis: int = 0          # RGB888 word, R in bits 7:0
    mode: str = "max"
    weight: int = 128
    k4: int = 8
    threshold: int = hm.INT32_MIN
    sobel: int = 96            # Sobel contour threshold (0: magnitude)
    ipm: bool = False          # IPM.enable: bird's-eye grid, mono IPM, morphology
    ipm_thresh: int = 16
    ipm_gain: int = 256        # 1/256
    ipm_offset: int = 0
    fill_bev: int = 0
    fill_ego: int = 0
    bev: tuple = WARP_IDENTITY  # the bird's-eye warp's nine coefficients (WarpCoefficients.registers())
    ego: tuple = WARP_IDENTITY  # the ego-motion warp's

    def registers(self, width: int, height: int) -> dict[str, int]:
        """The register words (``{"axil@0x08": word}``) for a frame of this size."""
        from tarmac.sart.regs import frame_settings  # noqa: PLC0415

        return frame_settings(width, height, clip=self.clip, smooth=self.smooth,
                              flat_bins=self.flat_bins, fill_ir=self.fill_ir,
                              fill_vis=self.fill_vis, mode=self.mode, weight=self.weight,
                              k4=self.k4, threshold=self.threshold, sobel=self.sobel,
                              ipm=self.ipm, ipm_thresh=self.ipm_thresh, ipm_gain=self.ipm_gain,
                              ipm_offset=self.ipm_offset, fill_bev=self.fill_bev,
                              fill_ego=self.fill_ego, bev=self.bev, ego=self.ego)

    def coefficients(self, which: str, size):
        """The ``"bev"`` or ``"ego"`` warp's :class:`~tarmac.models.warp.WarpCoefficients` for a
        ``(W, H)`` frame (source = output = the frame)."""
        from tarmac.models.warp import WarpCoefficients  # noqa: PLC0415

        r = [int(v) for v in getattr(self, which)]
        if len(r) != 9:
            raise TarmacError(f"{which}: nine coefficients, got {len(r)}")
        size = (int(size[0]), int(size[1]))
        return WarpCoefficients(np.array(r[:6], np.int64).reshape(2, 3), np.array(r[6:], np.int64), size, size)


def header_word(tiles_x: int, tiles_y: int, frame: int) -> int:
    return int(tiles_x) | int(tiles_y) << 16 | (int(frame) & 0xFFFF) << 32


def point_word(valid: bool, response: int, x: int, y: int) -> int:
    return (int(response) & 0xFFFFFFFF) | int(x) << 32 | int(y) << 47 | int(bool(valid)) << 62


def decode_points(beats: np.ndarray, brief: int = PARAMS["BRIEF"]) -> list[dict]:
    """A points packet (n×3 data, tuser, tlast) of a build with ``BRIEF`` bits -> valid points
    ``{"x","y","response","tile","descriptor"}`` (descriptor: an int, bit i = pair i)."""
    b = np.asarray(beats, dtype=np.int64)
    step = 1 + int(brief) // 64
    words = [int(w) & (2**64 - 1) for w in b[1:, 0].tolist()]
    if len(words) % step:
        raise TarmacError(f"a points packet of {len(words)} words after its header is not whole "
                          f"tiles of {step} words (BRIEF = {brief})")
    out = []
    for k in range(len(words) // step):
        w = words[k * step]
        r = w & 0xFFFFFFFF
        r = r - (1 << 32) if r >= 1 << 31 else r
        if (w >> 62) & 1:
            d = sum(v << (64 * j) for j, v in enumerate(words[k * step + 1:(k + 1) * step]))
            out.append({"x": (w >> 32) & 0x7FFF, "y": (w >> 47) & 0x7FFF, "response": r,
                        "tile": k, "descriptor": d})
    return out


def descriptor_words(img: np.ndarray, tp: hm.TilePoints, brief: int) -> np.ndarray:
    """Per bank entry the ``brief / 64`` descriptor words of its point (uint64, E × brief/64)."""
    from tarmac.models import brief as bm  # noqa: PLC0415

    n = int(brief) // 64
    if n == 0:
        return np.zeros((len(tp.x), 0), np.uint64)
    desc, ok = bm.describe(img, tp.x, tp.y, int(brief))
    desc[~ok] = 0
    return np.ascontiguousarray(desc).view("<u8").reshape(len(tp.x), n)


@dataclass
class SartFrame:
    display: np.ndarray   # H×W×3 uint8 RGB
    points: np.ndarray    # n×3 int64 beats (data, tuser, tlast) of the points packet
    ir8: np.ndarray       # CLAHE output
    ir_reg: np.ndarray    # remapped IR (fusion and Harris input)
    vis_reg: np.ndarray   # remapped visible
    contour: np.ndarray   # H×W uint8 contour stream (m_cnt_axis)
    results: np.ndarray   # n×3 int64 beats (data, 0, tlast) of the search results (m_res_axis)
    bev: np.ndarray | None = None    # H×W uint8 bird's-eye grid (m_fb_axis), IPM frames only
    prev: np.ndarray | None = None   # the previous grid the frame was given (s_prev_axis)
    diff: np.ndarray | None = None   # ipm_diff's mask, before the morphology
    obs: np.ndarray | None = None    # H×W uint8 obstacle map (m_obs_axis)
    status: int = 0                  # the status_err bits the frame raises (the warps' reach flags)


@dataclass
class SartModel:
    """One accelerator after reset, frame by frame (state: CLAHE LUTs, fusion statistics,
    the published-frame count of the points)."""

    ir_table: np.ndarray
    vis_table: np.ndarray
    params: dict = field(default_factory=lambda: dict(PARAMS))
    _clahe: ClaheModel | None = field(default=None, repr=False)
    _stats: object = field(default=None, repr=False)
    _published: int = 0
    _prev_bev: np.ndarray | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        p = {**PARAMS, **self.params}
        self.params = p
        t = p["CLAHE_TILE"]
        self._clahe = ClaheModel(t, t, p["MAX_W"], p["MAX_H"])
        self.ir_table = np.asarray(self.ir_table, dtype=np.uint32)
        self.vis_table = np.asarray(self.vis_table, dtype=np.uint32)
        if self.ir_table.shape != self.vis_table.shape:
            raise TarmacError(f"IR table {self.ir_table.shape} and visible table "
                              f"{self.vis_table.shape} differ: both cameras share one frame size")

    def frame(self, ir16: np.ndarray, vis_rgb: np.ndarray, s: SartSettings = SartSettings(),
              requests=None, prev: np.ndarray | None = None) -> SartFrame:
        """One frame pair through the model (IR uint16 H×W, visible uint8 H×W×3 RGB), with the
        active search request set (``tarmac.models.active_search.Request`` list) of the frame.

        ``prev``: the previous grid streamed on ``s_prev_axis`` for an IPM frame (H×W uint8);
        default the grid of the model's last IPM frame (what the frame buffer holds), zeros
        for the first."""
        p = self.params
        ir16 = np.asarray(ir16)
        vis = np.asarray(vis_rgb)
        h, w = ir16.shape if ir16.ndim == 2 else (0, 0)
        if ir16.dtype != np.uint16 or ir16.ndim != 2:
            raise TarmacError(f"IR frames are 2-D uint16, got {ir16.dtype} {ir16.shape}")
        if vis.dtype != np.uint8 or vis.shape != (h, w, 3):
            raise TarmacError(f"visible frames are {h}x{w}x3 uint8 RGB, got {vis.dtype} {vis.shape}")
        if self.ir_table.shape != (h, w):
            raise TarmacError(f"frame {w}x{h} does not match the tables {self.ir_table.shape[::-1]}")
        if w > p["MAX_W"] or h > p["MAX_H"]:
            raise TarmacError(f"frame {w}x{h} beyond MAX_W x MAX_H = {p['MAX_W']}x{p['MAX_H']}")
        ir8 = self._clahe.frame(ir16, clip=s.clip, smooth=s.smooth, flat_bins=s.flat_bins)
        ir_reg = remap_model(ir8, self.ir_table, n_lines=p["N_LINES"], fill=s.fill_ir)
        fv = [(s.fill_vis >> (8 * c)) & 0xFF for c in range(3)]
        vis_reg = remap_model(vis, self.vis_table, n_lines=p["N_LINES"], fill=fv)
        display = fuse_frame(ir_reg, vis_reg, FusionSettings(s.mode, s.weight, s.k4), self._stats)
        contour = (stream_words(display, s.sobel) >> 24).astype(np.uint8)
        results = self.search(vis_reg, requests or [])
        self._stats = ir_stats(ir_reg)
        self._published += 1
        tp = hm.tile_best(hm.response(ir_reg), p["HARRIS_TILE"], p["MAX_W"], s.threshold)
        rows, cols = tp.grid
        dw = descriptor_words(ir_reg, tp, p["BRIEF"])
        words = [header_word(cols, rows, self._published)]
        for e in tp.in_frame():
            words.append(point_word(tp.valid[e], tp.response[e], tp.x[e], tp.y[e]))
            words += [int(v) for v in dw[e]]
        n = len(words)
        beats = np.zeros((n, 3), dtype=np.int64)
        beats[:, 0] = [v - (1 << 64) if v >= 1 << 63 else v for v in words]  # the same 64 bits
        beats[0, 1] = 1
        beats[-1, 2] = 1
        out = SartFrame(display, beats, ir8, ir_reg, vis_reg, contour, results)
        if s.ipm:
            self.ipm(out, display, s, prev)
        return out

    def ipm(self, out: SartFrame, display: np.ndarray, s: SartSettings, prev=None) -> None:
        """The bird's-eye grid and the mono IPM chain of one frame, into ``out``."""
        from tarmac.models.ipm_diff import ipm_diff_model  # noqa: PLC0415
        from tarmac.models.morph import morph_stream_model  # noqa: PLC0415
        from tarmac.models.warp import warp_model  # noqa: PLC0415
        from tarmac.sart.detect import grey  # noqa: PLC0415

        p = self.params
        h, w = display.shape[:2]
        if prev is None:
            prev = self._prev_bev if self._prev_bev is not None else np.zeros((h, w), np.uint8)
        prev = np.asarray(prev)
        if prev.dtype != np.uint8 or prev.shape != (h, w):
            raise TarmacError(f"previous grid must be {h}x{w} uint8, got {prev.dtype} {prev.shape}")
        bev, fb = warp_model(grey(display), s.coefficients("bev", (w, h)), n_lines=p["BEV_LINES"],
                             fill=s.fill_bev, return_flags=True)
        eg, fe = warp_model(prev, s.coefficients("ego", (w, h)), n_lines=p["EGO_LINES"],
                            fill=s.fill_ego, return_flags=True)
        d = ipm_diff_model(bev, eg, s.ipm_thresh, s.ipm_gain, s.ipm_offset)
        obs = morph_stream_model(morph_stream_model(d, p["MORPH_ERODE"], "erode"), p["MORPH_DILATE"], "dilate")
        out.bev, out.prev, out.diff, out.obs = bev, prev, d, obs
        out.status |= (int(fb["reach_error"]) << BEV_REACH_BIT) | (int(fe["reach_error"]) << EGO_REACH_BIT)
        self._prev_bev = bev

    def search(self, vis_reg: np.ndarray, requests) -> np.ndarray:
        """The result beats of one request set on a remapped visible frame."""
        from tarmac.models import active_search as am  # noqa: PLC0415
        from tarmac.sart.detect import grey  # noqa: PLC0415

        p = self.params
        g = grey(vis_reg)
        for r in requests:
            am.check_request(r, g.shape, p["AS_PW"], p["AS_PH"], 1 << p["AS_CAP_AW"], 1 << p["AS_POS_AW"])
        if len(requests) > p["AS_NREQ"]:
            raise TarmacError(f"{len(requests)} requests, the top takes {p['AS_NREQ']} per frame")
        words = [w for r in am.search_frame(g, requests) for w in am.result_words(r)]
        beats = np.zeros((len(words), 3), np.int64)
        beats[:, 0] = words
        beats[am.RESULT_WORDS - 1::am.RESULT_WORDS, 2] = 1
        return beats
