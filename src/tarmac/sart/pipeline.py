"""The LDF frame loop of ``tarmac run`` (thesis Fig. 5.32, 5.37): a list of stages per frame.

Each stage is a named step with a kind:

* ``core`` — a Tarmac core applied through :func:`tarmac.stages.run` with the run's backend
  (``model`` or ``rtl``), so the frames are exactly what the cores' tests check;
* ``host`` — software the thesis runs beside the FPGA (truth read-out, envelope, pose, HMI);
* ``placeholder`` — stands in for a core that has not landed (said in ``run.json``).

The parts of the LDF in :data:`PLUGGABLE` (CLAHE, Harris/BRIEF, Sobel, IPM, SLAM) run when their
cores are in ``tarmac.stages`` and the sequence allows them (SLAM needs frame times, IPM an ego
motion); otherwise they are listed as *absent* in ``run.json`` and the loop falls back (percentile
stretch, odometry pose, truth obstacles labelled as such).
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from tarmac import stages
from tarmac.errors import TarmacError
from tarmac.sart import hmi
from tarmac.sart.aircraft import CLEAR, ZONE_NAMES, Envelope

#: Cores of the SART LDF that plug into the loop once their stage exists on main, and where.
PLUGGABLE = {
    "clahe": "IR 16 -> 8 bit (pre-histogram + CLAHE), replaces the percentile-stretch placeholder",
    "harris": "points on the undistorted visible frame, after remap_vis (-> SLAM)",
    "brief": "descriptors of the Harris points (active search for SLAM)",
    "sobel": "contours of the fused view, drawn on the display",
    "ipm": "obstacle mask from |H[I_n] - I_n-1| on the bird's-eye view (-> detection rate)",
    "slam": "EKF-SLAM pose (-> replaces the odometry / ground-truth pose on the display)",
}
#: The display's bird's-eye view: 48 m wide (an A320's 35.8 m span with margins), 2..62 m ahead.
BEV_X, BEV_Y, BEV_RES = (2.0, 62.0), (-24.0, 24.0), 0.125
#: A NUC shutter frame is flat: its 1..99 % spread falls below this share of the last scene frames'.
NUC_SPREAD_RATIO = 0.25
#: The warp core's largest cache (``tarmac.models.warp``).
WARP_MAX_LINES = 512
#: The order of the cores' status flags on the display and in ``run.json``.
CORE_FLAG_ORDER = ("clahe", "remap_ir", "remap_vis", "fusion", "harris", "slam", "sobel", "warp", "ipm")
#: Sobel contours drawn on the display: magnitude |Gx| + |Gy| at or above this.
SOBEL_THRESHOLD = 96
#: A frame-time gap above this many nominal periods means frames were dropped.
GAP_FACTOR = 1.5


@dataclass
class StageInfo:
    name: str
    kind: str  # core | host | placeholder
    core: str | None
    note: str


@dataclass
class PaddedRGB:
    """A visible frame already in the remap core's input form: RGB, the view's size, the
    camera image top-left and zeros beyond (what ``pad_to`` of the RGB frame gives)."""

    rgb: np.ndarray


@dataclass
class FrameResult:
    """Everything one frame produced (arrays are dropped before ``run.json``)."""

    index: int
    time: float | None
    flags: int = 0
    frames_lost_before: int = 0
    zone: int = CLEAR
    pose: tuple | None = None  # (x, y, yaw) from the pose source
    pose_truth: tuple | None = None
    obstacles: list = field(default_factory=list)
    core_flags: dict = field(default_factory=dict)
    times_ms: dict = field(default_factory=dict)
    truth_obstacle_pixels: int | None = None
    truth_obstacles: list = field(default_factory=list)  # metrics only
    truth_zone: int | None = None
    score: dict | None = None  # IPM detections against the truth (tarmac.ipm.truth)
    slam: dict | None = None  # the filter's statistics and pose sigmas
    cpu_ms: dict = field(default_factory=dict)  # thread CPU time per stage
    arrays: dict = field(default_factory=dict)


def _yaw(T) -> float:
    return float(np.arctan2(T[1, 0], T[0, 0]))


def ir_spread(ir16: np.ndarray) -> float:
    lo, hi = np.percentile(ir16[::4, ::4], (1.0, 99.0))
    return float(hi - lo)


def nuc_frames(ir16s) -> list[bool]:
    """Which frames of a run from its first frame are NUC shutter frames (the rule of
    :meth:`Pipeline._nuc_check`: the spread below ``NUC_SPREAD_RATIO`` of the median of the
    last eight scene frames')."""
    spreads, out = [], []
    for ir in ir16s:
        s = ir_spread(ir)
        ref = float(np.median(spreads[-8:])) if spreads else None
        nuc = ref is not None and s < NUC_SPREAD_RATIO * ref
        if not nuc:
            spreads.append(s)
        out.append(bool(nuc))
    return out


def frame_gaps(times) -> np.ndarray:
    """Frames lost before each frame (0 for the first), from the frame times."""
    if times is None or len(times) < 2:
        return np.zeros(0 if times is None else len(times), np.int64)
    dt = np.diff(np.asarray(times, dtype=np.float64))
    nominal = float(np.median(dt))
    lost = np.where(dt > GAP_FACTOR * nominal, np.rint(dt / nominal) - 1, 0).astype(np.int64)
    return np.r_[0, lost]


def bev_cache_lines(h_src_to_out, out_size, src_size) -> int:
    """The warp core's cache (a power of two from 256 to the core's 512 lines) that reaches
    every source row the bird's-eye view reads: a view that looks far ahead compresses many
    source rows into few output rows, so the rows it reads run ahead of the rows it writes.
    Past 512 lines the rows out of reach are filled and the core's reach flag says so."""
    from tarmac.geometry.homography import homography_maps
    from tarmac.models.remap import reach

    mx, my = homography_maps(h_src_to_out, out_size)
    ws, hs = src_size
    ok = (mx >= 0) & (mx <= ws - 1) & (my >= 0) & (my <= hs - 1)
    dy = np.floor(my) - np.arange(out_size[1])[:, None]
    dy = dy[ok]
    n = 256
    while dy.size and n < WARP_MAX_LINES:
        up, down = reach(n)
        if dy.min() >= -up and dy.max() <= down:
            break
        n *= 2
    return n


def registration_error(seq, reg, frame: int = 0, step: int = 2) -> dict:
    """Where the IR table sends ground pixels vs where the IR camera really sees them.

    From the renderer's truth (visible ground mask and depth), each ground pixel of the
    registration's output grid (the visible camera's undistorted view, ``reg.K_out``) (every ``step``-th) is lifted to 3-D, moved into the IR
    camera by the extrinsics and projected through the IR lens; the error is the distance
    from that pixel to the source point the table's coefficient word encodes. Independent of
    the homography: it uses depth, not the plane.
    """
    from tarmac.geometry.registration import table_source_points

    cal_ir, cal_vis = seq.calib["ir"], seq.calib["vis"]
    truth = seq.truth(frame, "vis")
    if truth.depth is None or truth.ground is None:
        raise TarmacError("registration error needs the visible camera's depth and ground truth")
    wv, hv = reg.out_size
    vx, vy = cv2.initUndistortRectifyMap(cal_vis.camera_matrix, cal_vis.dist_coeffs, None, reg.K_out,
                                         (wv, hv), cv2.CV_32FC1)
    depth = cv2.remap(truth.depth.astype(np.float32), vx, vy, cv2.INTER_LINEAR, borderValue=0)
    # only where the four source pixels of the interpolation are all ground
    ground = cv2.erode(truth.ground.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
    gmask = cv2.remap(ground.astype(np.uint8), vx, vy, cv2.INTER_NEAREST, borderValue=0) > 0
    sel = np.zeros((hv, wv), bool)
    sel[::step, ::step] = True
    sel &= gmask & (depth > 0)
    xs, ys, valid = table_source_points(reg.ir_table)
    sel &= valid
    v, u = np.nonzero(sel)
    K = reg.K_out
    d = depth[v, u].astype(np.float64)
    p_vis = np.stack([(u - K[0, 2]) / K[0, 0] * d, (v - K[1, 2]) / K[1, 1] * d, d], axis=1)
    T = np.linalg.inv(seq.T_vehicle_camera["ir"]) @ seq.T_vehicle_camera["vis"]
    p_ir = p_vis @ T[:3, :3].T + T[:3, 3]
    ahead = p_ir[:, 2] > 0.1
    r, _ = cv2.projectPoints(p_ir[ahead], np.zeros(3), np.zeros(3), cal_ir.camera_matrix, cal_ir.dist_coeffs)
    r = r.reshape(-1, 2)
    err = np.hypot(xs[v[ahead], u[ahead]] - r[:, 0], ys[v[ahead], u[ahead]] - r[:, 1])
    inside = (r[:, 0] >= 0) & (r[:, 0] <= cal_ir.width - 1) & (r[:, 1] >= 0) & (r[:, 1] <= cal_ir.height - 1)
    err = err[inside]
    if err.size == 0:
        raise TarmacError("registration error: no ground pixel seen by both cameras")
    return {"frame": frame, "pixels": int(err.size), "mean_px": float(err.mean()),
            "p95_px": float(np.percentile(err, 95)), "max_px": float(err.max())}


class Pipeline:
    """The per-frame LDF of one sequence (both cameras ``ir`` and ``vis`` required)."""

    def __init__(self, seq, envelope: Envelope, *, backend: str = "model", fusion_mode: str = "max",
                 threads: int = 2, metrics: bool = True, flat_field: bool = True):
        for cam in ("ir", "vis"):
            if cam not in seq.cameras:
                raise TarmacError(f"{seq.path}: tarmac run needs the ir/ and vis/ cameras "
                                  f"(this sequence has {', '.join(seq.cameras)})")
        self.seq, self.envelope, self.backend, self.fusion_mode = seq, envelope, backend, fusion_mode
        #: False: no truth stages (what a camera link runs; the benchmark)
        self.metrics = bool(metrics)
        from tarmac.geometry.registration import registration_for_sequence

        self.cal_vis = seq.calib["vis"]
        self.T_vis = seq.T_vehicle_camera["vis"]
        self.reg = registration_for_sequence(seq)
        #: the common view every stage after the remaps works in (size and camera matrix)
        self.view_size, self.K_view = self.reg.out_size, self.reg.K_out
        st = self.reg.stats
        self.table_info = {"view": list(self.view_size),
                           **{f"{c}_{k}": int(st[c][k]) for c in ("ir", "vis") for k in ("outside", "beyond_reach")}}
        self.has_truth = seq.has_truth("vis") and self.metrics
        self.rays = None
        if self.has_truth:
            from tarmac.geometry.ground import pixel_rays
            self.rays = pixel_rays(self.cal_vis)
        self.available = stages.list_stages()
        #: the IR camera's two-point flat field (lens vignette + residual fixed pattern) from the
        #: sequence's calib/ir_flat_*.png, before CLAHE (tarmac.sart.flatfield); None: not applied
        self.flat = None
        self.flat_note = "off (flat_field=False)" if not flat_field else "the sequence has no calib/ir_flat_*.png"
        if flat_field:
            frames = seq.ir_flat()
            if frames is not None:
                from tarmac.sart.flatfield import FlatField
                self.flat = FlatField(*frames)
                lo, hi = self.flat.gain_range
                self.flat_note = f"from calib/ir_flat_cold.png, ir_flat_hot.png: gains {lo:.3f} .. {hi:.3f}"
        self.table_info["ir_flat"] = self.flat_note
        self.gaps = frame_gaps(seq.times)
        from tarmac.geometry.homography import BirdsEye
        self.bev = BirdsEye(BEV_X, BEV_Y, BEV_RES)
        self.bev_h = self.bev.homography(self.K_view, self.T_vis)
        self._place_birdseye()
        # SLAM on the visible view after the remap core, new landmarks from the Harris core
        self.slam = None
        w = self.view_size[0]
        self.harris_tile_log2 = int(np.clip(round(np.log2(max(w, 16) / 12)), 4, 7))
        if "harris" in self.available and seq.times is not None and len(seq) > 1:
            from tarmac.sart.slam_step import SlamStep
            self.slam = SlamStep(seq, self.K_view, self.view_size, self.T_vis, tile=1 << self.harris_tile_log2)
        self.pose_source = self._pose_source()
        #: --backend rtl: the stages the SART top covers run on the compiled top
        #: (tarmac.sart.frontend), the others on their per-core RTL
        self.top = None
        if backend == "rtl":
            from tarmac.sart.frontend import TopFrontEnd
            self.top = TopFrontEnd(self, len(seq))
        # mono IPM on the bird's-eye view, ego motion from dead reckoning (else the SLAM pose)
        self.ipm = None
        self.ipm_motion = "none"
        if {"warp", "ipm_diff", "morph"} <= set(self.available):
            from tarmac.sart.detect import BevIpm
            od = seq.odometry
            self.ipm_motion = "odometry" if od is not None and od.x is not None else (
                "slam" if self.slam is not None else "none")
            if self.ipm_motion != "none":
                self.ipm = BevIpm(self.bev, self._bev_valid(), backend="model" if backend == "model" else backend)
        self.scorer = None
        from tarmac.sart.detect import TruthCache
        self.truth_seq = TruthCache(seq)
        if self.ipm is not None and self.has_truth and seq.poses is not None:
            from tarmac.sart.detect import truth_scorer
            self.scorer = truth_scorer(self.truth_seq, self.bev, self.ipm.s.step)
        #: 2: the stages on two worker threads, each as soon as the stages it reads are done
        #: (IR and visible front ends side by side, frame n + 1 beside frame n's back end:
        #: :meth:`run_frames`); 1: in order on the calling thread
        self.threads = int(threads)
        # one BLAS thread: the filter's matrices are ~200 x 200, and OpenBLAS's worker threads
        # only spin against the two lanes on a 2-core machine (measured: SLAM 26 -> 17 ms CPU of
        # its thread, the process 150 -> 129 ms per full-size frame); restored by close()
        from threadpoolctl import threadpool_limits

        self._blas_limit = threadpool_limits(1, user_api="blas")
        self.stages = self._stage_list()
        self._spreads: list[float] = []
        self._ir_prev: np.ndarray | None = None

    # -- the stage list ------------------------------------------------------------------------
    def _pose_source(self) -> str:
        if self.slam is not None:
            return "slam"
        od = self.seq.odometry
        if od is not None and od.x is not None:
            return "odometry"
        if self.seq.poses is not None:
            return "ground truth"
        return "none"

    def plan(self, frames: int) -> None:
        """The number of frames the run takes from frame 0 (the top runs them in one go)."""
        if self.top is not None:
            from tarmac.sart.frontend import TopFrontEnd
            self.top = TopFrontEnd(self, int(frames))

    def _stage_list(self):
        s = []
        # with the top, its front end applies the flat field to the frames it streams
        if self.flat is not None and self.top is None:
            s.append((StageInfo("ir_flat", "host", None,
                                "two-point flat field of the IR counts (lens vignette, residual fixed pattern; "
                                "Q2.14 gain + offset per pixel, tarmac.sart.flatfield): " + self.flat_note),
                      self._ir_flat))
        if self.top is not None:
            s.append((StageInfo("sart_top", "core", "sart",
                                "tarmac_sart_top on the compiled Verilator fast path (tarmac.sart.host): "
                                "pre-histogram + CLAHE -> remap IR, remap visible, fusion "
                                f"(mode {self.fusion_mode}), the sequence streamed from reset"), self._sart_top))
        elif "clahe" in self.available:
            s.append((StageInfo("ir_8bit", "core", "clahe", "pre-histogram + CLAHE (16 -> 8 bit)"), self._ir_clahe))
        else:
            s.append((StageInfo("ir_8bit", "placeholder", None,
                                "percentile stretch 1..99 % -> 0..255 (tarmac.scene.render.ir_to_uint8; stands in for prehist + CLAHE)"),
                      self._ir_stretch))
        if self.top is None:
            s.append((StageInfo("remap_ir", "core", "remap", "IR lens + ground registration onto the visible view"),
                      self._remap_ir))
            s.append((StageInfo("remap_vis", "core", "remap", "visible lens correction"), self._remap_vis))
            s.append((StageInfo("fusion", "core", "fusion", f"mode {self.fusion_mode}"), self._fusion))
        if "warp" in self.available:
            s.append((StageInfo("birdseye", "core", "warp", "bird's-eye view of the fused frame"), self._birdseye))
        if self.slam is not None:
            s.append((StageInfo("harris", "core", "harris",
                                f"Harris points (tile {1 << self.harris_tile_log2} px) + BRIEF-256 on the visible view"),
                      self._harris))
            s.append((StageInfo("slam", "host", None,
                                "EKF-SLAM (tarmac.slam): active search by ZNCC, new landmarks from the Harris points"),
                      self._slam))
        if self.top is None:  # with the top: its contour stream (m_cnt_axis), in _sart_top
            s.append((StageInfo("sobel", "core", "sobel", f"contours of the fused view (threshold {SOBEL_THRESHOLD})"),
                      self._sobel))
        if self.ipm is not None:
            s.append((StageInfo("ipm", "core", "warp+ipm_diff+morph",
                                f"mono IPM on the bird's-eye view: frame n against n-{self.ipm.s.step} "
                                f"(ego motion from {self.ipm_motion}), |a-b| >= {self.ipm.s.thresh}, "
                                f"erode {self.ipm.s.erode} / dilate {self.ipm.s.dilate}, blobs >= {self.ipm.s.min_area} px"),
                      self._ipm))
        if self.has_truth:
            s.append((StageInfo("truth_read", "host", None, "read the visible camera's truth files (masks, depth): metrics only"),
                      self._truth_read))
            s.append((StageInfo("truth_obstacles", "host", None,
                                "ground-truth obstacles (outlines, footprints, zone): metrics only, not displayed"),
                      self._truth_obstacles))
            if self.ipm is not None and self.seq.poses is not None:
                s.append((StageInfo("truth_score", "host", None,
                                    "IPM detections against the truth on the grid (tarmac.ipm.truth): metrics only"),
                          self._truth_score))
        s.append((StageInfo("envelope", "host", None,
                            f"{self.envelope.aircraft} wing/gear corridor, {self.envelope.lookahead:g} m ahead"),
                  self._envelope))
        s.append((StageInfo("pose", "host", None, f"pose from {self.pose_source}"), self._pose))
        s.append((StageInfo("hmi", "host", None, "1152x864 display frame with 30 result lines"), self._hmi))
        return s

    def _place_birdseye(self):
        """Where the bird's-eye view sits in the warp core's frame: shifted down so that a
        256-line cache reaches its source rows (``cache_row_offset``, the warp work's), else
        at the top with the smallest cache that reaches them."""
        from tarmac.geometry.homography import cache_row_offset

        h2, size, offset, fits = cache_row_offset(self.bev_h, self.bev.size, self.view_size, 256)
        if fits:
            self.bev_core_h, self.bev_frame, self.bev_offset, self.bev_n_lines = h2, size, offset, 256
        else:
            self.bev_core_h, self.bev_frame, self.bev_offset = self.bev_h, self.bev.size, 0
            self.bev_n_lines = bev_cache_lines(self.bev_h, self.bev.size, self.view_size)
        self.table_info["birdseye"] = {"n_lines": self.bev_n_lines, "row_offset": int(self.bev_offset),
                                       "frame": [int(v) for v in self.bev_frame]}

    def _runs(self, part: str) -> bool:
        """Whether a part of the LDF runs in this loop (its cores exist and the sequence allows it)."""
        if part in ("harris", "brief", "slam"):
            return self.slam is not None
        if part == "ipm":
            return self.ipm is not None
        return part in self.available

    def stage_report(self) -> dict:
        rep = {"ran": [vars(i) for i, _ in self.stages],
               "absent": {k: v for k, v in PLUGGABLE.items() if not self._runs(k)},
               "available_on_this_checkout": self.available}
        if self.top is not None:
            rep["rtl_top"] = dict(self.top.report, notes=list(self.top.notes))
        return rep

    def warm_up(self):
        """Compile the model kernels once so the first frame's stage times are not compile times."""
        if self.backend != "model":
            return
        stages.warm_up("remap", {"frame": np.zeros((2, 2), np.uint8), "table": np.zeros((2, 2), np.uint32)})
        stages.warm_up("remap", {"frame": np.zeros((2, 2, 3), np.uint8), "table": np.zeros((2, 2), np.uint32)})
        stages.run("fusion", {"irs": [np.zeros((2, 2), np.uint8)], "viss": [np.zeros((2, 2, 3), np.uint8)]},
                   {"mode": self.fusion_mode})
        if "warp" in self.available:
            stages.warm_up("warp", {"frame": np.zeros((4, 4, 3), np.uint8), "homography": np.eye(3)})
            stages.warm_up("warp", {"frame": np.zeros((4, 4), np.uint8), "homography": np.eye(3)})
        if "clahe" in self.available:
            stages.warm_up("clahe", {"frames": [np.zeros((2, 2), np.uint16)]})
        z = np.zeros((64, 64), np.uint8)
        if self.slam is not None:
            stages.run("harris", {"image": z}, {"tile_log2": 4, "brief": 256})
        stages.run("sobel", {"rgb": np.zeros((8, 8, 3), np.uint8)}, {"threshold": SOBEL_THRESHOLD})
        # the PNG rows written into a window of the padded visible frame (_load_vis: a strided
        # destination, its own compiled form of the unfilter)
        from tarmac.png import _unfilter

        _unfilter(np.zeros(8, np.uint8), 2, 3, 3, np.zeros((2, 6), np.uint8)[:, :3])
        if self.ipm is not None:
            from tarmac.ipm.pipeline import components

            components(np.eye(4, dtype=np.uint8), 1)
            stages.run("ipm_diff", {"a": z, "b": z}, {"thresh": 16})
            for k in (self.ipm.s.erode, self.ipm.s.dilate):
                if k:
                    stages.run("morph", {"frame": z}, {"size": k, "op": "erode"})

    # -- stages --------------------------------------------------------------------------------
    def _nuc_check(self, f) -> bool:
        spread = ir_spread(f["ir16"])
        ref = float(np.median(self._spreads[-8:])) if self._spreads else None
        if ref is not None and spread < NUC_SPREAD_RATIO * ref:
            f["flags"] |= hmi.FLAG_NUC
            return True
        self._spreads.append(spread)
        return False

    def _ir_flat(self, f):
        f["ir16_flat"] = self.flat.apply(f["ir16"])

    def _hold_or(self, f, make):
        if self._nuc_check(f):  # on the raw counts: the shutter is inside the lens (no vignette)
            # the shutter frame carries no scene: the display keeps the last scene frame
            f["ir8"] = self._ir_prev if self._ir_prev is not None else np.zeros_like(f["ir16"], np.uint8)
            return
        f["ir8"] = make(f.get("ir16_flat", f["ir16"]))
        self._ir_prev = f["ir8"]

    def _ir_stretch(self, f):
        from tarmac.scene.render import ir_to_uint8  # the renderer's display mapping, as tarmac fuse

        f["flags"] |= hmi.FLAG_IR_PLACEHOLDER
        self._hold_or(f, ir_to_uint8)

    def _ir_clahe(self, f):
        # CLAHE applies frame N's LUTs to frame N+1, so the core's state must live across the
        # sequence: one ClaheModel (the bit-exact model of tarmac.stages.clahe) for the run.
        # With --backend rtl too: the CLAHE RTL is simulated on whole sequences
        # (tarmac enhance --sequence --backend rtl, tests/rtl/test_clahe.py), not frame by frame.
        from tarmac.models.clahe import ClaheModel
        from tarmac.stages.clahe import SETTINGS as CLAHE_SETTINGS

        if getattr(self, "_clahe", None) is None:
            h, w = f["ir16"].shape
            t = CLAHE_SETTINGS["tile"]
            self._clahe = ClaheModel(t, t, w, h)
        cs = CLAHE_SETTINGS
        # no table yet (the first frames after reset): the core's linear mapping, not the scene's
        # equalised view (IPM skips such frames)
        f["ir_first"] = self._clahe.lut is None
        self._hold_or(f, lambda ir: self._clahe.frame(ir, clip=cs["clip"], smooth=cs["smooth"],
                                                       flat_bins=cs["flat_bins"]))

    def _sart_top(self, f):
        # one run of the whole planned sequence on the top (its state lives across frames);
        # this frame's views and flags from it
        t = self.top.frame(f["index"])
        if t["nuc"]:
            f["flags"] |= hmi.FLAG_NUC
        f["ir_first"] = f["index"] == 0
        f["ir8"], f["ir_reg"], f["vis_u"], f["fused"] = t["ir8"], t["ir_reg"], t["vis_u"], t["fused"]
        f["contour"] = t["contour"]
        f["core_flags"].update(t["flags"])

    def _table(self, cam: str):
        """The registration's remap table of ``cam``, decoded once for the run (the remap
        model's :class:`~tarmac.models.remap.DecodedTable`: the same words, the same output)."""
        from tarmac.models.remap import DecodedTable
        from tarmac.stages.remap import SETTINGS as REMAP_SETTINGS

        cache = self.__dict__.setdefault("_tables", {})
        if cam not in cache:
            cache[cam] = DecodedTable(getattr(self.reg, f"{cam}_table"), REMAP_SETTINGS["n_lines"])
        return cache[cam]

    def _remap_ir(self, f):
        from tarmac.geometry.registration import pad_to

        out, info = stages.run("remap", {"frame": pad_to(f["ir8"], self.view_size), "table": self._table("ir")},
                               {"fill": 0}, backend=self.backend)
        f["ir_reg"] = out
        f["core_flags"]["remap_ir"] = _flags(info)

    def _remap_vis(self, f):
        vis = f["vis"]
        if isinstance(vis, PaddedRGB):  # decoded into the core's frame by the load (_load_vis)
            out, info = stages.run("remap", {"frame": vis.rgb, "table": self._table("vis")},
                                   {"fill": 0}, backend=self.backend)
            f["vis_u"] = out
            f["core_flags"]["remap_vis"] = _flags(info)
            return
        w, h = self.view_size
        fh, fw = vis.shape[:2]
        if fw > w or fh > h:
            raise TarmacError(f"frame {fw}x{fh} is larger than the registration grid {w}x{h}")
        # pad_to's frame (the image top-left, zeros beyond), the colour conversion written
        # straight into it (one pass, no intermediate frame)
        rgb = np.zeros((h, w, 3), np.uint8)
        got = cv2.cvtColor(vis, cv2.COLOR_BGR2RGB if vis.ndim == 3 else cv2.COLOR_GRAY2RGB, dst=rgb[:fh, :fw])
        if not np.shares_memory(got, rgb):  # OpenCV made a new array (it could not write there)
            rgb[:fh, :fw] = got
        out, info = stages.run("remap", {"frame": rgb, "table": self._table("vis")},
                               {"fill": 0}, backend=self.backend)
        f["vis_u"] = out
        f["core_flags"]["remap_vis"] = _flags(info)

    def _fusion(self, f):
        out, info = stages.run("fusion", {"irs": [f["ir_reg"]], "viss": [f["vis_u"]]},
                               {"mode": self.fusion_mode}, backend=self.backend)
        f["fused"] = out[0]
        f["core_flags"]["fusion"] = _flags(info)

    def _birdseye(self, f):
        out, info = stages.run("warp", {"frame": f["fused"], "homography": self.bev_core_h},
                               {"size": tuple(self.bev_frame), "n_lines": self.bev_n_lines}, backend=self.backend)
        w, h = self.bev.size
        f["bev"] = np.ascontiguousarray(out[self.bev_offset:self.bev_offset + h, :w])
        f["core_flags"]["warp"] = _flags(info)

    def _bev_valid(self) -> np.ndarray:
        """Grid pixels of the bird's-eye view that the visible camera fills (its remap table
        onto the view, then the warp onto the grid, both models: a fixed ROM in hardware)."""
        from tarmac.geometry.registration import pad_to

        seen = []
        for cam, table in (("vis", self.reg.vis_table), ("ir", self.reg.ir_table)):
            cal = self.seq.calib[cam]
            white = np.full((cal.height, cal.width), 255, np.uint8)
            out, _ = stages.run("remap", {"frame": pad_to(white, self.view_size), "table": table}, {"fill": 0})
            seen.append(out)
        # both cameras: the fused view changes character at the IR image's border, which is fixed
        # in the vehicle frame and so moves against the ground between two frames
        both = np.where((seen[0] == 255) & (seen[1] == 255), 255, 0).astype(np.uint8)
        out, _ = stages.run("warp", {"frame": np.repeat(both[..., None], 3, axis=2), "homography": self.bev_core_h},
                            {"size": tuple(self.bev_frame), "n_lines": self.bev_n_lines, "fill": 0})
        bw, bh = self.bev.size
        return out[self.bev_offset:self.bev_offset + bh, :bw, 0] == 255

    def _harris(self, f):
        from tarmac.sart.detect import grey

        g = grey(f["vis_u"])
        f["grey"] = g
        tp, info = stages.run("harris", {"image": g}, {"tile_log2": self.harris_tile_log2, "brief": 256},
                              backend=self.backend)
        e = tp.in_frame()
        e = e[tp.valid[e]]
        resp = tp.response[e]
        # the tiles' best points above 1 % of the frame's best (tarmac.slam.features' rule), strongest first
        keep = resp > max(0, 0.01 * float(resp.max())) if len(resp) else np.zeros(0, bool)
        order = np.argsort(-resp[keep], kind="stable")
        ee = e[keep][order]
        f["points"] = np.c_[tp.x[ee], tp.y[ee]].astype(np.float64)
        described = np.asarray(info.get("described", np.zeros(0, bool)))
        f["core_flags"]["harris"] = {"points": int(len(ee)),
                                     "brief_described": int(described[ee].sum()) if described.size else 0}

    def _slam(self, f):
        flat = bool(f["grey"][::4, ::4].std() < 1.0)  # a visible frame without contrast: prediction only
        r = self.slam.step(f["index"], f["time"], f["grey"], f["points"], flat)
        f["slam"] = r
        f["pose"] = r["pose"]
        st = r["stat"]
        f["core_flags"]["slam"] = {"landmarks": int(st["landmarks"]), "matched": int(st["matched"]),
                                   "inliers": int(st["inliers"]), "new": int(st["new"])}
        if r["lost"] or flat:
            f["slam_lost"] = True  # merged into the flags by the other lane (no shared read-modify-write)

    def _sobel(self, f):
        words, _ = stages.run("sobel", {"rgb": f["fused"]}, {"threshold": SOBEL_THRESHOLD}, backend=self.backend)
        f["contour"] = (words >> 24).astype(np.uint8)
        f["core_flags"]["sobel"] = {"contour_px": int(np.count_nonzero(f["contour"]))}

    def _ego_pose(self, f):
        i = f["index"]
        if self.ipm_motion == "odometry":
            od = self.seq.odometry
            return float(od.x[i]), float(od.y[i]), float(od.yaw[i])
        return f.get("pose")

    def _ipm(self, f):
        from tarmac.sart.detect import obstacles_of, pose_matrix

        p = self._ego_pose(f)
        usable = not (f["flags"] & hmi.FLAG_NUC) and not f.get("ir_first")
        det, infos = self.ipm.detect(f["index"], f["bev"], None if p is None else pose_matrix(*p), usable)
        f["ipm"] = det
        if det is None:
            # the display keeps the last detection through a frame IPM cannot compare (no flicker
            # of the warning across a NUC frame); it is not scored
            held = getattr(self, "_last_obstacles", None)
            f["core_flags"]["ipm"] = {"primed": 0, "held": int(held is not None), "reason": infos.get("reason", "")}
            f["obstacles"] = list(held or [])
            return
        f["core_flags"]["ipm"] = {"primed": 1, "blobs": len(det["blobs"]), "gain": infos["ipm_diff"]["gain"],
                                  "offset": infos["ipm_diff"]["offset"], **_flags(infos.get("warp"))}
        # the grid pixel -> view pixel map: the bird's-eye homography inverted
        g2v = np.linalg.inv(self.bev_h)
        f["obstacles"] = obstacles_of(det, self.envelope, g2v)
        self._last_obstacles = f["obstacles"]

    def _truth_score(self, f):
        det = f.get("ipm")
        if det is None:
            return
        from tarmac.sart.detect import _Det

        fs, objs = self.scorer.score(_Det(det))
        f["score"] = {"objects": fs.objects, "detected": fs.detected, "blobs": fs.blobs,
                      "false_alarms": fs.false_alarms, "fp_px": fs.fp_px, "free_px": fs.free_px, "iou": fs.iou,
                      "per_object": [{"id": o.id, "cls": o.cls, "range_m": o.range_m, "detected": bool(o.detected),
                                      "scored": bool(o.scored)} for o in objs]}

    def _truth_read(self, f):
        t = f.pop("truth_pre", None)
        if t is None:
            t = self.seq.truth(f["index"], "vis")
        self.truth_seq.put(f["index"], "vis", t)
        f["truth"] = t

    def _truth_obstacles(self, f):
        truth = f["truth"]
        obs = []
        if truth.obstacle is None or truth.object_id is None or truth.depth is None:
            f["truth_obstacles"] = obs
            return
        mask = truth.obstacle
        f["truth_obstacle_pixels"] = int(mask.sum())
        K = self.K_view
        from tarmac.geometry.ground import undistort_pixels

        # every obstacle pixel once (not one full-frame pass per object): lift to the vehicle frame
        ys, xs = np.nonzero(mask & (truth.depth > 0))
        ids = truth.object_id[ys, xs]
        T = np.asarray(self.T_vis, dtype=np.float64)
        pv = (self.rays[ys, xs] * truth.depth[ys, xs, None].astype(np.float64)) @ T[:3, :3].T + T[:3, 3]
        order = np.argsort(ids, kind="stable")
        uids, starts = np.unique(ids[order], return_index=True)
        for oid, lo, hi in zip(uids, starts, np.r_[starts[1:], len(order)]):
            sel = order[lo:hi]
            pts = pv[sel]
            low = pts[pts[:, 2] <= self.envelope.max_height]
            y0, y1, x0, x1 = ys[sel].min(), ys[sel].max() + 1, xs[sel].min(), xs[sel].max() + 1
            crop = (mask[y0:y1, x0:x1] & (truth.object_id[y0:y1, x0:x1] == oid)).astype(np.uint8)
            cs, _ = cv2.findContours(crop, cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE, offset=(int(x0), int(y0)))
            outlines = []
            for c in cs:
                n = undistort_pixels(self.cal_vis, c.reshape(-1, 2))
                outlines.append(n * [K[0, 0], K[1, 1]] + [K[0, 2], K[1, 2]])
            allp = np.concatenate(outlines) if outlines else np.zeros((0, 2))
            obs.append({
                "id": int(oid), "source": "truth", "pixels": int(hi - lo),
                "zone": int(self.envelope.zone_of_points(low)),
                "x_near": float(low[:, 0].min()) if len(low) else float("nan"),
                "x_far": float(low[:, 0].max()) if len(low) else float("nan"),
                "y_min": float(low[:, 1].min()) if len(low) else float("nan"),
                "y_max": float(low[:, 1].max()) if len(low) else float("nan"),
                "bbox": [float(allp[:, 0].min()), float(allp[:, 1].min()),
                         float(allp[:, 0].max()), float(allp[:, 1].max())] if len(allp) else [0, 0, 0, 0],
                "_outlines": outlines, "_ground": low[:, :2][:: max(1, len(low) // 400)],
            })
        f["truth_obstacles"] = obs

    def _envelope(self, f):
        if self.ipm is None and "truth_obstacles" in f:
            # no detector on this checkout: the display shows the truth, labelled so
            f["obstacles"] = f["truth_obstacles"]
            f["flags"] |= hmi.FLAG_TRUTH_OBSTACLES
        if "truth_obstacles" in f:
            f["truth_zone"] = max([o["zone"] for o in f["truth_obstacles"]], default=CLEAR)
        f["zone"] = max([o["zone"] for o in f.get("obstacles", [])], default=CLEAR)
        if f["zone"] != CLEAR:
            f["flags"] |= hmi.FLAG_WARNING

    def _pose(self, f):
        i = f["index"]
        if self.pose_source != "slam":
            f["flags"] |= hmi.FLAG_POSE_NOT_SLAM
        if f.get("slam_lost"):
            f["flags"] |= hmi.FLAG_SLAM_LOST
        if self.seq.poses is not None:
            T = self.seq.poses[i]
            f["pose_truth"] = (float(T[0, 3]), float(T[1, 3]), _yaw(T))
        od = self.seq.odometry
        if self.pose_source == "odometry":
            f["pose"] = (float(od.x[i]), float(od.y[i]), float(od.yaw[i]))
        elif self.pose_source == "ground truth":
            f["pose"] = f["pose_truth"]

    def _hmi(self, f):
        # one order for the cores' flags whatever lane finished first (the display and run.json
        # are the same with one thread or two)
        rank = {k: n for n, k in enumerate(CORE_FLAG_ORDER)}
        f["core_flags"] = dict(sorted(f["core_flags"].items(), key=lambda kv: (rank.get(kv[0], len(rank)), kv[0])))
        f["display"] = hmi.compose(f, self)

    # -- the loop ------------------------------------------------------------------------------
    #: Frames in flight in :meth:`run_frames` with two threads: frame n + 1's stages start
    #: while frame n's back end (bird's-eye view, IPM, display) runs.
    IN_FLIGHT = 2
    #: The interpreter's GIL switch interval (s) while the two threads run (restored after;
    #: None: leave it). A thread back from a kernel that released the GIL waits for the other
    #: thread's Python (the filter, the display) to let it go, up to this long: with Python's
    #: 5 ms a core can stand idle that long at each such hand-over. ``bench/bench_run.py``
    #: measures the lanes' wait for the GIL (``bench/results/run.md``: the evidence so far is
    #: from a loaded machine); the outputs do not depend on it (tested).
    SWITCH_INTERVAL = 0.001

    def _deps(self) -> dict:
        """Stage -> the stages of the same frame whose results it reads (``"*"``: all before it).

        Every stage also runs after the same stage of the previous frame (the filters' state:
        CLAHE's tables, the NUC test's spreads, SLAM, the IPM history, the display's track)."""
        names = [info.name for info, _ in self.stages]
        d = {"ir_8bit": ("ir_flat",), "remap_ir": ("ir_8bit",), "fusion": ("remap_ir", "remap_vis"),
             "birdseye": ("fusion",), "sobel": ("fusion",), "harris": ("remap_vis",), "slam": ("harris",),
             "ipm": ("birdseye",), "truth_obstacles": ("truth_read",), "truth_score": ("ipm", "truth_read"),
             "envelope": "*", "pose": "*", "hmi": "*"}
        if self.top is not None:
            # the top gives the fused view (and both remapped views, the NUC flag)
            d.update({"birdseye": ("sart_top",), "sobel": ("sart_top",), "harris": ("sart_top",)})
        if self.ipm_motion == "slam":
            d["ipm"] = d["ipm"] + ("slam",)
        out = {}
        for k, n in enumerate(names):
            w = d.get(n, ())
            out[n] = tuple(names[:k]) if w == "*" else tuple(m for m in w if m in names)
        return out

    def _load(self, i):
        return self.seq.ir(i), self._load_vis(i), (self.seq.truth(i, "vis") if self.has_truth else None)

    def _load_vis(self, i):
        """The visible frame decoded straight into the remap core's padded RGB frame (the image
        top-left, zeros beyond: ``pad_to``'s frame) when the file allows it (a colour PNG of
        the plain kind, not larger than the view): a :class:`PaddedRGB`. Otherwise the frame
        as stored (BGR or grey), which :meth:`_remap_vis` converts."""
        cal = self.seq.calib["vis"]
        w, h = self.view_size
        if cal.width > w or cal.height > h:
            return self.seq.vis(i)  # _remap_vis says what is wrong
        rgb = np.zeros((h, w, 3), np.uint8)
        win = rgb[:cal.height, :cal.width]
        img = self.seq.image("vis", i, rgb=True, out=win)
        if img is win:
            return PaddedRGB(rgb)
        # another kind of file (grey, OpenCV's decoder): as stored, in BGR as seq.vis gives it
        return img if img.ndim == 2 else cv2.cvtColor(img, cv2.COLOR_RGB2BGR)

    def close(self):
        if self._blas_limit is not None:
            self._blas_limit.restore_original_limits()
            self._blas_limit = None

    def _frame_state(self, i: int, loaded) -> dict:
        ir16, vis, truth = loaded
        f = {"index": i, "flags": 0, "core_flags": {}, "obstacles": [],
             "time": None if self.seq.times is None else float(self.seq.times[i]),
             "ir16": ir16, "vis": vis}
        if truth is not None:
            f["truth_pre"] = truth
        lost = int(self.gaps[i]) if len(self.gaps) else 0
        if lost:
            f["flags"] |= hmi.FLAG_GAP
        f["lost"] = lost
        return f

    def _result(self, f, times, cpu, keep_arrays) -> FrameResult:
        r = FrameResult(index=f["index"], time=f["time"], flags=f["flags"], frames_lost_before=f["lost"],
                        zone=f.get("zone", CLEAR), pose=f.get("pose"), pose_truth=f.get("pose_truth"),
                        obstacles=f["obstacles"], core_flags=f["core_flags"], times_ms=times,
                        truth_obstacle_pixels=f.get("truth_obstacle_pixels"),
                        truth_obstacles=f.get("truth_obstacles", []), truth_zone=f.get("truth_zone"),
                        score=f.get("score"),
                        slam=None if "slam" not in f else {"sigma": f["slam"]["sigma"], **{
                            k: v for k, v in f["slam"]["stat"].items() if k not in ("frame", "t")}})
        r.cpu_ms = cpu
        r.arrays["display"] = f["display"]
        if keep_arrays:
            for k in ("ir8", "ir_reg", "vis_u", "fused", "bev", "contour", "points"):
                if k in f:
                    r.arrays[k] = f[k]
        return r

    def run_frame(self, i: int, keep_arrays: bool = False) -> FrameResult:
        """One frame (the filters' state moves on: call it for frames in order)."""
        return next(self.run_frames([i], keep_arrays=keep_arrays))

    def run_frames(self, indices, keep_arrays: bool = False):
        """The frames ``indices`` (in order), yielded as :class:`FrameResult` as each finishes.

        One thread: every stage in order. Two (``threads=2``): a scheduler on two worker
        threads reads the next frame's files as soon as it may and runs any stage whose inputs
        are ready, earliest frame first, with up to
        :data:`IN_FLIGHT` frames in flight (frame n + 1 is read and its IR / visible front end
        runs beside frame n's back end); the dependencies (:meth:`_deps`) and the order of each
        stage across frames make its results those of the one-thread run (tested). The
        model kernels release the GIL (Numba ``nogil``, OpenCV), so the two threads use the
        two cores.

        ``times_ms`` per stage: wall time; ``times_ms["frame"]``: from the previous frame's
        result to this one's (the frame period of the run; the first: from the call);
        ``times_ms["load"]``: reading the frame's files. ``cpu_ms``: the CPU time of the thread
        that ran each stage and the load (``time.thread_time``).
        """
        indices = list(indices)
        if self.threads <= 1:
            for i in indices:
                t0, c0 = time.perf_counter(), time.thread_time()
                f = self._frame_state(i, self._load(i))
                times = {"load": (time.perf_counter() - t0) * 1e3}
                # CPU time of the thread that ran each stage (a loaded machine's wall time is not the work)
                cpu = {"load": (time.thread_time() - c0) * 1e3}
                for info, fn in self.stages:
                    t, c = time.perf_counter(), time.thread_time()
                    fn(f)
                    times[info.name] = (time.perf_counter() - t) * 1e3
                    cpu[info.name] = (time.thread_time() - c) * 1e3
                times["frame"] = (time.perf_counter() - t0) * 1e3
                yield self._result(f, times, cpu, keep_arrays)
            return
        yield from _Scheduler(self, indices, keep_arrays).run()


class _Scheduler:
    """The two-thread frame loop of :meth:`Pipeline.run_frames`: tasks ``(frame, stage)`` and
    a ``load`` task per frame; a task is ready when the stages it reads are done for its
    frame and the same task is done for the previous frame of the run."""

    def __init__(self, pipe: Pipeline, indices, keep_arrays: bool, workers: int = 2):
        import threading

        self.p, self.idx, self.keep, self.workers = pipe, indices, keep_arrays, workers
        self.fns = {info.name: fn for info, fn in pipe.stages}
        self.order = ["load"] + [info.name for info, _ in pipe.stages]
        deps = pipe._deps()
        self.deps = {"load": (), **{n: ("load",) + deps[n] for n in self.order[1:]}}
        self.cond = threading.Condition()
        self.done: list[set] = [set() for _ in indices]  # per position in the run
        self.started: list[set] = [set() for _ in indices]
        self.frames: list = [None] * len(indices)  # the frame state dicts
        self.times: list = [{} for _ in indices]
        self.cpu: list = [{} for _ in indices]
        self.admitted = 0  # positions 0 .. admitted-1 may run
        self.error: BaseException | None = None
        self.stop = False

    def _ready(self):
        # the next admitted frame's files first (the read-ahead: its whole frame waits for
        # them), then the earliest frame's first ready stage (the caller holds the lock)
        for k in range(self.admitted):
            if "load" not in self.started[k] and (k == 0 or "load" in self.done[k - 1]):
                return k, "load"
        for k in range(self.admitted):
            done, started = self.done[k], self.started[k]
            if len(done) == len(self.order):
                continue
            for n in self.order:
                if n in started:
                    continue
                if k > 0 and n not in self.done[k - 1]:
                    continue
                if all(d in done for d in self.deps[n]):
                    return k, n
        return None

    def _work(self):
        while True:
            with self.cond:
                task = None
                while not self.stop and (task := self._ready()) is None:
                    self.cond.wait()
                if self.stop:
                    return
                k, n = task
                self.started[k].add(n)
            try:
                t, c = time.perf_counter(), time.thread_time()
                if n == "load":
                    i = self.idx[k]
                    self.frames[k] = self.p._frame_state(i, self.p._load(i))
                else:
                    self.fns[n](self.frames[k])
                self.times[k][n] = (time.perf_counter() - t) * 1e3
                self.cpu[k][n] = (time.thread_time() - c) * 1e3
            except BaseException as exc:  # noqa: BLE001 - handed to the caller's thread
                with self.cond:
                    self.error, self.stop = exc, True
                    self.cond.notify_all()
                return
            with self.cond:
                self.done[k].add(n)
                self.cond.notify_all()

    def run(self):
        import threading

        threads = [threading.Thread(target=self._work, name=f"tarmac-run-{w}", daemon=True)
                   for w in range(self.workers)]
        t_prev = time.perf_counter()
        interval = sys.getswitchinterval()
        try:
            if self.p.SWITCH_INTERVAL is not None:
                sys.setswitchinterval(self.p.SWITCH_INTERVAL)
            with self.cond:
                self.admitted = min(len(self.idx), self.p.IN_FLIGHT)
            for t in threads:
                t.start()
            for k in range(len(self.idx)):
                with self.cond:
                    while self.error is None and len(self.done[k]) < len(self.order):
                        self.cond.wait()
                    if self.error is not None:
                        raise self.error
                    self.admitted = min(len(self.idx), k + 1 + self.p.IN_FLIGHT)
                    self.cond.notify_all()
                    f, times, cpu = self.frames[k], self.times[k], self.cpu[k]
                    self.frames[k] = None
                now = time.perf_counter()
                times["frame"] = (now - t_prev) * 1e3
                t_prev = now
                yield self.p._result(f, times, cpu, self.keep)
        finally:
            with self.cond:
                self.stop = True
                self.cond.notify_all()
            for t in threads:
                t.join()
            sys.setswitchinterval(interval)


def _flags(info: dict) -> dict:
    """The status flags a stage reported, as plain JSON values (arrays summarised)."""
    out = {}
    for k, v in (info or {}).items():
        if isinstance(v, (bool, np.bool_)):
            out[k] = bool(v)
        elif isinstance(v, (int, np.integer)):
            out[k] = int(v)
        elif isinstance(v, (float, np.floating)):
            out[k] = float(v)
        elif isinstance(v, str):
            out[k] = v
    return out


def zone_name(z: int) -> str:
    return ZONE_NAMES[int(z)]
