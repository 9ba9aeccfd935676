"""The SLAM loop over a sequence folder: prediction from odometry / IMU / nothing, active search by
fixed-point ZNCC in the predicted 3-sigma boxes, 1-point RANSAC, landmark management, faults.

Faults handled (each logged in the per-frame ``events`` column):

* ``gap``: frame timestamps further apart than 1.5 nominal periods (a dropped frame): the
  prediction integrates every motion sample over the whole gap, search boxes grow with it.
* ``flat``: an image with (almost) no contrast (NUC shutter frame): no search, no new landmark,
  prediction only.
* ``lost``: fewer than 2 landmarks matched: prediction only, the map ages.
* ``gainR``: the raw contrast changed by the factor R (outside 0.75..1.33) since the previous
  frame (a thermal AGC gain switch): no special case, ZNCC is invariant to gain and offset; the
  statistics show the match rate across it.
* ``blur``: the mean x or y gradient fell below 0.6x the recent frames' (motion blur): the search
  goes on, but no new landmark takes its signature from this frame.

Fault injection for tests and the robustness table (``faults``): ``drop:K`` removes frame K,
``flat:K`` replaces frame K by a constant image, ``gain:K:A:B`` maps every frame from K on through
``clip(A * img + B)`` (8-bit).
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.models import active_search as am
from tarmac.slam import ekf as E
from tarmac.slam import features, zncc


@dataclass
class SlamConfig:
    camera: str = "ir"
    motion: str = "odometry"
    max_landmarks: int = 30
    new_per_frame: int = 6
    tile: int = 0                  # tile side for new points (0: image width / 12)
    aperture_max: float = 0.0      # > 1: a landmark's pixel sigma along its signature's weak gradient
                                   # direction grows up to this factor (edge points, _aperture_R)
    clahe_clip: float = 0.0        # > 0: local contrast (CLAHE, 4 x 4 tiles, this clip limit) after the 8-bit stretch
    min_separation: float = 0.0    # > 0: no new point within this many px of a landmark's projection
    corner_quality: float = 0.01   # a tile's corner must exceed this share of the frame's best Harris response
    min_score: float = 0.80        # ZNCC acceptance (x 16384 in the fixed-point score)
    min_margin: float = 0.0        # > 0: also reject a match whose second best (outside the best's 3x3)
                                   # scores within this of the best (an edge: the aperture problem)
    birth_distinct: float = 0.97   # > 0: refuse a new point whose signature matches its own frame at this
                                   # ZNCC or more 2..birth_radius px away (outside the 3x3): an edge point
    birth_radius: int = 4
    flat_field: bool = False       # IR: the two-point flat field of calib/ir_flat_*.png before the 8-bit
                                   # stretch (the lens vignette and fixed pattern are fixed in the image)
    fixed_px: float = 5.0          # > 0: a landmark whose match stays within fixed_tol px of its birth pixel
                                   # while the odometry's rotation alone (no vision) would have moved even a
                                   # point at infinity by fixed_px px or more is fixed in the image (sensor
                                   # pattern, vignette): it leaves the map, its pixel takes no new landmark
    fixed_tol: float = 1.0
    fixed_nsigma: float = 0.0      # > 0: the rotation must also exceed fixed_tol + this many sigmas of the
                                   # motion model's rotation error over the baseline (Motion.yaw_sigma)
    fixed_window: float = 0.0      # > 0: the rotation over the last this many seconds of the track, else since birth
    fixed_hits: int = 1            # consecutive image-fixed matches before the landmark leaves (each is
                                   # kept out of the update; a real point's parallax cancels its rotation
                                   # only for a while)
    fixed_radius: float = 3.0      # no new point within this many px of a pixel found image-fixed
    fixed_keep: int = 512          # the newest this many image-fixed pixels are remembered (a long drive
                                   # must not grow the list, and the birth test's cost, without bound;
                                   # a 60 s drive finds at most 144)
    pixel_sigma: float = 1.0
    box_max: int = 24              # half-size cap of a search box (px)
    box_min: int = 3
    rho0: float = 0.05             # initial inverse depth (1/m) and its sigma
    sigma_rho: float = 0.08
    ransac_hyp: int = 20
    ransac_px: float = 2.0
    ransac_score: str = "msac"     # how a 1-point RANSAC hypothesis is scored (Slam._update):
                                   # "count": most inliers, the first drawn of equal counts wins (the seed decides);
                                   # "tiebreak": most inliers, then the smallest sum of their squared residuals;
                                   # "msac": smallest sum over all matches of min(d^2, ransac_px^2)
    ransac_tiebreak: bool = False  # the old switch: True means ransac_score = "tiebreak"
    ransac_all: int = 64           # up to this many matches every match is a hypothesis, in match order
                                   # (no draw: the seed does not enter); more: ransac_hyp drawn by the seed
    rescue_chi2: float = 5.99      # 95 % for 2 dof
    drop_ratio: float = 0.4        # landmarks matched in less than this share of >= 6 searches go
    ground_sigma: float = 0.0      # > 0: ground vehicle, height held to the start's (m, pseudo-measurement)
    level_sigma: float | None = None  # > 0: roll and pitch held to 0 within this (rad), a vehicle on a flat
                                   # apron; None: 0.005 with odometry (a planar model), else 0
    ground_points: float = 0.0     # > 0: landmarks on the flat ground, held to it within this (m): metric scale
    ground_range: float = 60.0     # ground-plane depth prior only for rays meeting the ground nearer than this
    estimate_bias: bool | None = None  # biases in the state; None: for the IMU yes, for odometry no
                                       # (measured better on the 60 s drives, docs/slam_results.md)
    seed: int = 0
    faults: list = field(default_factory=list)
    backend: str = "model"         # active search: "model" (tarmac.models.active_search) or "rtl" (the core)


def self_match(sig: np.ndarray, img: np.ndarray, x: int, y: int, radius: int) -> int:
    """Best Q2.14 ZNCC of the signature ``sig`` (taken at (x, y) of ``img``) against ``img`` at
    patch centres 2..``radius`` px away (outside the 3x3 around its own place, the core's second
    best): near +1 for a point on a straight edge (the signature matches itself shifted along the
    edge, the aperture problem), lower for a corner; -ONE when no such window fits."""
    res = zncc.search(sig, img, x - radius, y - radius, x + radius, y + radius)
    return -zncc.ONE if res is None else int(res[3])


def to8(img: np.ndarray) -> np.ndarray:
    """8-bit view of a frame: visible BGR -> grey; 16-bit LWIR -> linear 0.5..99.5 % stretch
    (the display AGC)."""
    if img.ndim == 3:
        img = cv2.cvtColor(img, cv2.COLOR_BGR2GRAY)
    if img.dtype == np.uint8:
        return img
    lo, hi = np.percentile(img[::4, ::4], (0.5, 99.5))
    if hi <= lo:
        return np.full(img.shape, 128, np.uint8)
    return np.clip((img.astype(np.float32) - lo) * (255.0 / (hi - lo)), 0, 255).astype(np.uint8)


def parse_faults(items):
    out = []
    for s in items or []:
        p = s.split(":")
        try:
            if p[0] in ("drop", "flat") and len(p) == 2:
                out.append((p[0], int(p[1])))
            elif p[0] == "gain" and len(p) == 4:
                out.append(("gain", int(p[1]), float(p[2]), float(p[3])))
            else:
                raise ValueError
        except ValueError:
            raise TarmacError(f"--fault {s!r}: expected drop:K, flat:K or gain:K:A:B") from None
    return out


class Motion:
    """Motion samples between two frame times for the chosen model, with its noise: input noise
    ``Qu``, additive robot noise :meth:`q_add` and the prior of the bias / scale states
    (:attr:`P_bias`, the diagonal of state 10:17)."""

    def __init__(self, seq, kind, estimate_bias=True):
        self.kind = kind
        meta = getattr(seq, "meta", None) or {}
        self.walk = np.zeros(7)          # random walk (per sqrt s) of b_g, b_a, k
        # the yaw-rate noise of the sequence's model (white per sample, bias per drive), the
        # image-fixed test's bound on how far the dead reckoning's rotation can be off
        n = meta.get("odometry_noise" if kind == "odometry" else "imu_noise") or {}
        if kind == "odometry":   # white: sigma per sample (its variance x the period = rad^2 / s)
            self.yaw_white = float(n.get("yaw_rate_sigma", 5e-3))
            self.yaw_bias = float(n.get("yaw_rate_bias_sigma", 2e-3))
        else:                    # white: the gyro's noise density (rad / s / sqrt(Hz))
            self.yaw_white = float(n.get("gyro_noise_density", 1.7e-4))
            self.yaw_bias = float(n.get("gyro_bias_sigma", 1e-3))
        self.P_bias = np.zeros(7)        # prior variance of b_g, b_a, k (0: not estimated)
        if kind == "odometry":
            if seq.odometry is None:
                raise TarmacError(f"{seq.path}: --motion odometry needs odometry.csv")
            o = seq.odometry
            self.t = np.asarray(o.t, float)
            self.u = np.column_stack([o.speed, o.yaw_rate])
            self.step = E.step_odometry
            self.Qu = np.diag([0.05 ** 2 + (5e-3 * 10) ** 2, (5e-3) ** 2 + (2e-3) ** 2])
            if estimate_bias:   # yaw-rate bias (b_g z) and speed scale (k), constant per drive
                n = meta.get("odometry_noise") or {}
                self.P_bias[2] = float(n.get("yaw_rate_bias_sigma", 2e-3)) ** 2
                self.P_bias[6] = float(n.get("speed_scale_sigma", 5e-3)) ** 2
                self.walk[2], self.walk[6] = 1e-5, 1e-5
                self.Qu = np.diag([0.05 ** 2, 5e-3 ** 2])
        elif kind == "imu":
            if seq.imu is None:
                raise TarmacError(f"{seq.path}: --motion imu needs imu.csv")
            self.t = np.asarray(seq.imu.t, float)
            self.u = np.column_stack([seq.imu.gyro, seq.imu.accel])
            self.step = E.step_imu
            rate = 1.0 / np.median(np.diff(self.t))
            n = meta.get("imu_noise") or {}
            gd, ad = float(n.get("gyro_noise_density", 1.7e-4)), float(n.get("accel_noise_density", 1e-3))
            if estimate_bias:   # biases in the state: turn-on prior, random walk
                g, a = gd * np.sqrt(rate) * 1.5, ad * np.sqrt(rate) * 1.5
                self.P_bias[:3] = float(n.get("gyro_bias_sigma", 1e-3)) ** 2
                self.P_bias[3:6] = float(n.get("accel_bias_sigma", 2e-2)) ** 2
                self.walk[:3] = float(n.get("gyro_bias_walk", 2e-5))
                self.walk[3:6] = float(n.get("accel_bias_walk", 2e-4))
            else:               # biases folded into the white noise (the session-7 model)
                g, a = gd * np.sqrt(rate) + 1e-3, ad * np.sqrt(rate) + 2e-2
            self.Qu = np.diag([g * g] * 3 + [a * a] * 3)
        elif kind == "none":
            self.t, self.u, self.step = None, None, E.step_constant_velocity
            self.Qu = np.zeros((1, 1))
        else:
            raise TarmacError(f"unknown motion model {kind!r}")

    def yaw_sigma(self, dt):
        """Standard deviation (rad) of the rotation this model integrates over ``dt`` s: the
        yaw-rate bias times ``dt`` and the white noise's random walk (per sample period)."""
        if self.t is None or len(self.t) < 2:
            return math.inf
        psd = self.yaw_white ** 2 * (float(np.median(np.diff(self.t))) if self.kind == "odometry" else 1.0)
        return math.sqrt((self.yaw_bias * dt) ** 2 + psd * dt)

    def samples(self, t0, t1):
        """(u, dt) steps covering (t0, t1]."""
        if self.t is None:
            return [(np.zeros(1), t1 - t0)]
        idx = np.nonzero((self.t > t0 + 1e-9) & (self.t <= t1 + 1e-9))[0]
        out, tp = [], t0
        for k in idx:
            # odometry comes at the frame times (5-30 Hz): the interval's mean of its two end
            # samples (trapezoid, as the generator's dead reckoning); the end sample alone
            # overshoots by a dt / 2 each step while the vehicle accelerates
            u = 0.5 * (self.u[k - 1] + self.u[k]) if self.kind == "odometry" and k > 0 else self.u[k]
            out.append((u, self.t[k] - tp))
            tp = self.t[k]
        if t1 - tp > 1e-6:
            out.append((self.u[max(idx[-1] if len(idx) else np.searchsorted(self.t, t0) - 1, 0)], t1 - tp))
        return out

    def q_add(self, dt):
        """Additive robot noise per step: what the model leaves out, and the bias random walks."""
        if self.kind == "odometry":   # height, roll, pitch bumps
            s = np.array([0.02, 0.02, 0.05, 0, 0.003, 0.003, 0.002, 0.1, 0.1, 0.1]) ** 2
        elif self.kind == "imu":
            s = np.array([0.01] * 3 + [0.0] + [1e-3] * 3 + [0.05] * 3) ** 2
        else:                          # constant velocity: acceleration and turn as noise
            s = np.array([0.05] * 3 + [0.0] + [0.02] * 3 + [1.5] * 3) ** 2
        return np.diag(np.concatenate([s, self.walk ** 2]) * dt)


class Slam:
    def __init__(self, seq, cfg: SlamConfig):
        if cfg.camera not in seq.cameras:
            raise TarmacError(f"{seq.path}: no {cfg.camera}/ camera in this sequence (has {', '.join(seq.cameras)})")
        if seq.times is None:
            raise TarmacError(f"{seq.path}: no frame times (groundtruth.csv or meta fps)")
        if cfg.ransac_score not in ("msac", "tiebreak", "count"):
            raise TarmacError(f"unknown RANSAC score '{cfg.ransac_score}' (msac, tiebreak or count)")
        self.seq, self.cfg = seq, cfg
        cal = seq.calib[cfg.camera]
        K = np.asarray(cal.camera_matrix, float)
        size = tuple(int(s) for s in cal.image_size)
        dist = np.asarray(cal.dist_coeffs, float).ravel()
        self.maps = cv2.initUndistortRectifyMap(K, dist, None, K, size, cv2.CV_16SC2)
        # features fixed in the image (not in the world) are read as points at infinity, which hold
        # the heading still while the vehicle turns: the IR lens vignette (dark corners) and the
        # column fixed pattern; the lab flat field removes both (tarmac.sart.flatfield)
        self.clahe = cv2.createCLAHE(clipLimit=cfg.clahe_clip, tileGridSize=(4, 4)) if cfg.clahe_clip > 0 else None
        self.flat = None
        if cfg.flat_field and cfg.camera == "ir":
            frames = seq.ir_flat()
            if frames is not None:
                from tarmac.sart.flatfield import FlatField
                self.flat = FlatField(*frames)
        self.cam = E.Camera(K, size, seq.T_vehicle_camera[cfg.camera])
        if cfg.estimate_bias is None:
            cfg.estimate_bias = cfg.motion == "imu"
        if cfg.level_sigma is None:
            cfg.level_sigma = 0.005 if cfg.motion == "odometry" else 0.0
        self.motion = Motion(seq, cfg.motion, cfg.estimate_bias)
        self.rng = np.random.default_rng(cfg.seed)
        self.R1 = np.eye(2) * cfg.pixel_sigma ** 2
        self.faults = cfg.faults
        self._S_idx = {}        # landmark index -> state indices of the robot and that landmark
        if cfg.backend == "model":
            self.searcher = am.search_frame
        elif cfg.backend == "rtl":
            from tarmac.sim.active_search_rtl import slam_searcher
            self.searcher = slam_searcher()
        else:
            raise TarmacError(f"backend must be model or rtl (got {cfg.backend!r})")
        import os
        self.debug = [] if os.environ.get("TARMAC_SLAM_DEBUG") else None   # matches, for diagnosis
        self._frame = 0
        self.debug_used = set()
        if not cfg.tile:
            cfg.tile = max(16, int(round(size[0] / 12)))
        self.period = float(np.median(np.diff(seq.times))) if len(seq) > 1 else 1 / 30
        self.start()

    # ------------------------------------------------------------ frames
    def frames(self):
        """(index, time, 8-bit undistorted image, injected-fault tags)."""
        drop = {f[1] for f in self.faults if f[0] == "drop"}
        flat = {f[1] for f in self.faults if f[0] == "flat"}
        gains = [f for f in self.faults if f[0] == "gain"]
        for i in range(len(self.seq)):
            if i in drop:
                continue
            raw = self.seq.image(self.cfg.camera, i)
            if raw.ndim == 3:
                raw = cv2.cvtColor(raw, cv2.COLOR_BGR2GRAY)
            tags = []
            if i in flat:
                raw = np.full_like(raw, int(raw.mean()))
            # the fault tests read the raw contrast (a NUC shutter frame has no vignette, so its
            # raw spread collapses; the flat-fielded scene's spread swings with the hot objects)
            lo, hi = np.percentile(raw[::4, ::4], (0.5, 99.5))
            spread = float(hi - lo)
            if self.flat is not None and raw.dtype == np.uint16:
                raw = self.flat.apply(raw)
            img = to8(raw)
            if self.clahe is not None and i not in flat:
                img = self.clahe.apply(img)
            if i in flat:
                tags.append("inject-flat")
            for _, k, a, b in gains:
                if i >= k:
                    img = np.clip(a * img.astype(np.float32) + b, 0, 255).astype(np.uint8)
                    if i == k:
                        tags.append(f"inject-gain{a:g}")
            img = cv2.remap(img, *self.maps, cv2.INTER_LINEAR)
            yield i, float(self.seq.times[i]), img, tags, spread

    def initial_state(self, t0):
        T = self.seq.poses[0] if self.seq.poses is not None else np.eye(4)
        q = E.quat_from_rot(T[:3, :3])
        v = np.zeros(3)
        if self.seq.odometry is not None:
            k = int(np.argmin(np.abs(np.asarray(self.seq.odometry.t) - t0)))
            v = T[:3, :3] @ np.array([self.seq.odometry.speed[k], 0.0, 0.0])
        r0 = np.concatenate([T[:3, 3], q, v, np.zeros(7)])
        P0 = np.diag(np.concatenate([[1e-6] * 7, [0.1 ** 2] * 3, self.motion.P_bias]))
        return r0, P0

    # ------------------------------------------------------------ run
    def start(self):
        """Forget the filter: the next :meth:`step` starts it again from the sequence's first pose."""
        self.ekf = None
        self.dr_x = None        # dead reckoning: the motion model alone
        self.meta = []          # per landmark: dict(id, sig, searched, matched, born, uv, ground)
        self.lm_log = {}        # landmark id -> its record when it left the map
        self.next_id = 0
        self.t_prev = None
        self.z_ground = 0.0
        self._spread_ref = self._spread_prev = self._sharp_ref = None
        self.fixed_pixels = np.zeros((0, 2))   # pixels where image-fixed landmarks were found
        self.n_fixed = 0

    def run(self, progress=False):
        """The whole sequence, one :meth:`step` a frame: ``(trajectory, dead reckoning, per-frame
        statistics, landmark log)``."""
        from tqdm import tqdm

        self.start()
        traj, dr, rows = [], [], []
        it = self.frames()
        for i, t, img, tags, spread in tqdm(it, total=len(self.seq), desc="tarmac slam", unit="frame", disable=not progress):
            rows.append(self.step(i, t, img, tags=tags, spread=spread))
            traj.append((t, self.ekf.x[:E.NR].copy()))
            dr.append((t, self.dr_x.copy()))
        if self.ekf is None:
            raise TarmacError(f"{self.seq.path}: no frames to process")
        for j, m in enumerate(self.meta):
            self.lm_log[m["id"]] = dict(m, state=self.ekf.landmarks()[j].copy())
        return traj, dr, rows, self.lm_log

    def step(self, i, t, img, *, tags=(), spread=None, flat=None, points=None) -> dict:
        """One frame through the filter: prediction from the motion samples since the previous
        frame (a dropped frame is a longer prediction), active search with 1-point RANSAC,
        the ground constraints, landmark pruning, new landmarks.  Returns the frame's
        statistics row (``frames.csv``); the state is :attr:`ekf`, :attr:`meta`.

        ``img``: the 8-bit undistorted image of the filter's camera (:attr:`cam`).  ``flat``
        None: the frame's faults are told from the data (``spread`` the raw contrast of
        :meth:`frames`: NUC shutter, gain switch, motion blur); a bool: the caller has told
        whether the frame is flat (no search, no new landmark) and no other test is made.
        ``points``: (k, 2) candidate points for new landmarks, strongest first (e.g. the Harris
        core's); None: :func:`tarmac.slam.features.detect` on ``img``.  ``tags``: events the
        caller logs first (injected faults)."""
        cfg = self.cfg
        ev = list(tags)
        tm = {}
        self._frame = i
        c0 = time.process_time()
        if self.ekf is None:
            r0, P0 = self.initial_state(t)
            self.ekf, self.dr_x = E.EKF(r0, P0), r0.copy()
            self.z_ground = float(r0[2])      # the vehicle frame's origin is on the ground
        else:
            dtt = t - self.t_prev
            if dtt > 1.5 * self.period:
                ev.append(f"gap{dtt:.3f}s")
            Qa = self.motion.q_add(dtt)
            for u, dt in self.motion.samples(self.t_prev, t):
                self.ekf.predict(self.motion.step, u, dt, self.motion.Qu, Qa * (dt / max(dtt, 1e-9)))
                self.dr_x = self.motion.step(self.dr_x, u, dt)
        self.t_prev = t
        ekf, meta, z_ground = self.ekf, self.meta, self.z_ground
        c1 = time.process_time()
        tm["predict"] = c1 - c0
        stat = dict(frame=i, t=t, searched=0, matched=0, inliers=0, rescued=0, new=0, deleted=0)
        if flat is None:
            flat, blurred = self._image_faults(img, spread, ev)
        else:
            blurred = False
            if flat:
                ev.append("flat")
        if not flat:
            self._observe(ekf, img, meta, stat, ev, tm)
        if cfg.ground_points > 0 and not flat:
            stat["ground"] = self._ground_points(ekf, meta, z_ground)
        if cfg.ground_sigma > 0 or cfg.level_sigma > 0:
            # a taxiing aircraft stays on the (flat) apron: its height is a measurement too
            # (cfg.ground_sigma), and (cfg.level_sigma) so is its level attitude: q = (cos, 0, 0, sin)
            # of the yaw alone, i.e. q_x = q_y = 0 (roll / pitch / 2); either one alone or both
            rows_, y_, r_ = [], [], []
            if cfg.ground_sigma > 0:
                rows_.append(2); y_.append(z_ground - ekf.x[2]); r_.append(cfg.ground_sigma ** 2)
            if cfg.level_sigma > 0:
                for k in (4, 5):
                    rows_.append(k); y_.append(-ekf.x[k]); r_.append((0.5 * cfg.level_sigma) ** 2)
            H = np.zeros((len(rows_), len(ekf.x)))
            H[np.arange(len(rows_)), rows_] = 1.0
            ekf.update(H, np.array(y_), np.diag(r_))
        c2 = time.process_time()
        # landmark management: out of view / unreliable go, free slots get new points
        gone = self._prune(ekf, meta)
        stat["deleted"] = len(gone)
        for j in sorted(gone, reverse=True):
            m = meta.pop(j)
            self.lm_log[m["id"]] = dict(m, state=ekf.landmarks()[j].copy())
        ekf.remove_landmarks(gone)
        if not flat and not blurred and ekf.n_landmarks < cfg.max_landmarks:
            self._init_landmarks(ekf, img, meta, stat, i, points)
        tm["manage"] = time.process_time() - c2
        stat["landmarks"] = ekf.n_landmarks
        stat["events"] = " ".join(ev)
        stat.update({f"ms_{k}": 1e3 * v for k, v in tm.items()})
        return stat

    def _image_faults(self, img, spread, ev):
        """``(flat, blurred)`` of a frame told from its data, the events logged in ``ev``."""
        # flat = NUC shutter frame: raw contrast collapses against the recent frames' (the
        # 8-bit stretch would blow its noise up to full range)
        flat = self._spread_ref is not None and spread < 0.3 * self._spread_ref or spread == 0
        if flat:
            ev.append("flat")
            return True, False
        self._spread_ref = spread if self._spread_ref is None else 0.8 * self._spread_ref + 0.2 * spread
        # thermal AGC gain switch: the raw contrast jumps between consecutive frames (ZNCC
        # is gain / offset invariant, so the search goes on; logged)
        if self._spread_prev and not 0.75 < spread / self._spread_prev < 1.33:
            ev.append(f"gain{spread / self._spread_prev:.2f}")
        self._spread_prev = spread
        # motion blur: the mean gradient along x or y collapses against the recent frames'
        # (search goes on at the same threshold; no signature is taken from such a frame)
        gx = float(np.abs(cv2.Sobel(img, cv2.CV_16S, 1, 0)).mean())
        gy = float(np.abs(cv2.Sobel(img, cv2.CV_16S, 0, 1)).mean())
        ref = self._sharp_ref
        blurred = ref is not None and min(gx / max(ref[0], 1e-6), gy / max(ref[1], 1e-6)) < 0.6
        if blurred:
            ev.append("blur")
        else:
            self._sharp_ref = (gx, gy) if ref is None else (0.8 * ref[0] + 0.2 * gx, 0.8 * ref[1] + 0.2 * gy)
        return False, blurred

    # ------------------------------------------------------------ steps
    def _predict_all(self, ekf):
        L = ekf.landmarks()
        if not len(L):
            return None
        h, z, Hr, Hl = E.project_jac(self.cam, ekf.x[:E.NR], L)
        return h, z, Hr, Hl

    def _visible(self, h, z, margin=6):
        return (z > 1e-3) & (h[:, 0] > margin) & (h[:, 0] < self.cam.w - 1 - margin) & \
               (h[:, 1] > margin) & (h[:, 1] < self.cam.h - 1 - margin)

    def _S(self, ekf, i, Hr, Hl):
        H = np.hstack([Hr, Hl])
        idx = self._S_idx.get(i)
        if idx is None:
            sl = ekf.lm_slice(i)
            idx = self._S_idx[i] = np.concatenate([np.arange(E.NR), np.arange(sl.start, sl.stop)])
        return H @ ekf.P[idx[:, None], idx] @ H.T + self.meta[i].get("R", self.R1)

    def _aperture_R(self, sig):
        """Measurement covariance of a signature from its structure tensor (the aperture problem):
        ``pixel_sigma^2`` across its strongest gradient direction, and along the weakest
        ``pixel_sigma^2 * min(l1 / l2, aperture_max^2)`` (an edge's match slides along it, a
        corner's does not).  Used in the search box, the update and the rescue; the 1-point RANSAC
        consensus keeps its isotropic ``ransac_px``."""
        f = sig.astype(np.float64)
        gx = 0.5 * (f[1:-1, 2:] - f[1:-1, :-2])
        gy = 0.5 * (f[2:, 1:-1] - f[:-2, 1:-1])
        T = np.array([[np.sum(gx * gx), np.sum(gx * gy)], [np.sum(gx * gy), np.sum(gy * gy)]])
        lam, V = np.linalg.eigh(T)            # ascending
        l2, l1 = max(lam[0], 1e-9), max(lam[1], 1e-9)
        a = min(l1 / l2, self.cfg.aperture_max ** 2)
        s2 = self.cfg.pixel_sigma ** 2
        return s2 * (V @ np.diag([a, 1.0]) @ V.T)

    def _R_blocks(self, rows):
        """Block-diagonal measurement covariance of the landmarks ``rows`` (2 x 2 each)."""
        R = np.zeros((2 * len(rows), 2 * len(rows)))
        for j, i in enumerate(rows):
            R[2 * j:2 * j + 2, 2 * j:2 * j + 2] = self.meta[i].get("R", self.R1)
        return R

    def _observe(self, ekf, img, meta, stat, ev, tm):
        cfg = self.cfg
        c0 = time.process_time()
        pr = self._predict_all(ekf)
        if pr is None:
            return
        h, z, Hr, Hl = pr
        vis = self._visible(h, z)
        obs = []   # (landmark index, measured uv)
        thr = int(round(cfg.min_score * zncc.ONE))
        # one request per visible landmark: the 3-sigma box of patch centres, clipped so that
        # every window lies in the image, as the core's top-left positions (all boxes come from
        # the predicted state, so the frame's searches go to the core as one set)
        hh_img, hw_img = img.shape
        H2 = zncc.HALF
        reqs, owner = [], []
        for i in np.nonzero(vis)[0]:
            S = self._S(ekf, i, Hr[i], Hl[i])
            hw = min(max(math.ceil(3 * math.sqrt(S[0, 0])), cfg.box_min), cfg.box_max)
            hh = min(max(math.ceil(3 * math.sqrt(S[1, 1])), cfg.box_min), cfg.box_max)
            cx, cy = int(round(h[i, 0])), int(round(h[i, 1]))
            meta[i]["searched"] += 1
            stat["searched"] += 1
            x0, y0 = max(cx - hw, H2), max(cy - hh, H2)
            x1, y1 = min(cx + hw, hw_img - 1 - H2), min(cy + hh, hh_img - 1 - H2)
            if x1 < x0 or y1 < y0:
                continue
            reqs.append(am.Request(am.ZNCC, x0 - H2, y0 - H2, x1 - x0 + 1, y1 - y0 + 1, meta[i]["sig"]))
            owner.append(i)
        margin = int(round(cfg.min_margin * zncc.ONE))
        for i, res in zip(owner, self.searcher(img, reqs)):
            if res.score >= thr and not (margin > 0 and res.second is not None and res.score - res.second < margin):
                dx, dy = am.subpixel(res)
                x, y = res.x + H2, res.y + H2
                obs.append((i, np.array([x + dx, y + dy])))
                if self.debug is not None:
                    self.debug.append((self._frame, meta[i]["id"], x + dx, y + dy, h[i, 0], h[i, 1]))
        if cfg.fixed_px > 0 and obs:
            obs = self._drop_image_fixed(obs, meta, stat, ev)
        stat["matched"] = len(obs)
        c1 = time.process_time()
        tm["search"] = c1 - c0
        if len(obs) < 2:
            ev.append("lost")
            tm["update"] = 0.0
            return
        # 1-point RANSAC (Civera et al.): a state from one match, consensus of the others
        idx = np.array([o[0] for o in obs])
        zs = np.array([o[1] for o in obs])
        best_in = None
        r = ekf.x[:E.NR]
        L = ekf.landmarks()
        if len(obs) <= cfg.ransac_all:
            hyps = range(len(obs))
        else:
            hyps = self.rng.permutation(len(obs))[:cfg.ransac_hyp]
        mode = "tiebreak" if cfg.ransac_tiebreak else cfg.ransac_score
        t2 = cfg.ransac_px ** 2
        for k in hyps:
            i = idx[k]
            sl = ekf.lm_slice(i)
            PHt = ekf.P[:, :E.NR] @ Hr[i].T + ekf.P[:, sl] @ Hl[i].T   # only H's non-zero columns
            S = Hr[i] @ PHt[:E.NR] + Hl[i] @ PHt[sl] + meta[i].get("R", self.R1)
            K = np.linalg.solve(S, PHt.T).T
            xs = ekf.x + K @ (zs[k] - h[i])
            rs, Ls = xs[:E.NR], xs[E.NR:].reshape(-1, E.NL)
            hp, _ = E.project(self.cam, rs, Ls[idx])
            dist = np.linalg.norm(hp - zs, axis=1)
            inl = np.nonzero(dist < cfg.ransac_px)[0]
            if mode == "msac":
                # truncated quadratic (MSAC, Torr & Zisserman 2000): an inlier costs its squared
                # residual, an outlier the threshold's; a strict "<" keeps the first of equal costs
                score = (-float(np.sum(np.minimum(dist * dist, t2))),)
            elif mode == "tiebreak":
                # equal consensus sizes are common: the one whose inliers fit best
                score = (len(inl), -float(np.sum(dist[inl] ** 2)))
            else:
                score = (len(inl),)
            if best_in is None or score > best_score:
                best_in, best_score = inl, score
        rows = list(idx[best_in])
        H = ekf.dense_H(rows, Hr[idx[best_in]], Hl[idx[best_in]])
        y = (zs[best_in] - h[idx[best_in]]).ravel()
        ekf.update(H, y, self._R_blocks(rows))
        stat["inliers"] = len(rows)
        for i in rows:
            meta[i]["matched"] += 1
            if self.debug is not None:
                self.debug_used.add((self._frame, meta[i]["id"]))
        # rescue the high-innovation matches that the updated state now explains
        rest = [k for k in range(len(obs)) if k not in set(best_in)]
        if rest:
            h2, z2, Hr2, Hl2 = E.project_jac(self.cam, ekf.x[:E.NR], ekf.landmarks()[idx[rest]])
            ok = []
            for j, k in enumerate(rest):
                S = self._S(ekf, idx[k], Hr2[j], Hl2[j])
                e = zs[k] - h2[j]
                if e @ np.linalg.solve(S, e) < cfg.rescue_chi2:
                    ok.append(j)
            if ok:
                rr = [idx[rest[j]] for j in ok]
                H = ekf.dense_H(rr, Hr2[ok], Hl2[ok])
                y = np.concatenate([zs[rest[j]] - h2[j] for j in ok])
                ekf.update(H, y, self._R_blocks(rr))
                for i in rr:
                    meta[i]["matched"] += 1
                    if self.debug is not None:
                        self.debug_used.add((self._frame, meta[i]["id"]))
                stat["rescued"] = len(ok)
        tm["update"] = time.process_time() - c1

    def _ray_dr(self, uv):
        """World direction of pixel ``uv`` from the dead-reckoning pose (the motion model alone)."""
        R_wc, _ = self.cam.world_pose(self.dr_x)
        d = R_wc @ np.array([(uv[0] - self.cam.cx) / self.cam.fx, (uv[1] - self.cam.cy) / self.cam.fy, 1.0])
        return d / np.linalg.norm(d)

    def _mark_fixed(self, uv):
        """Remember an image-fixed pixel (births near it are refused), the newest ``fixed_keep``."""
        keep = max(int(self.cfg.fixed_keep), 1)
        self.fixed_pixels = np.vstack([self.fixed_pixels, np.asarray(uv, float)[None]])[-keep:]
        self.n_fixed += 1

    def _drop_image_fixed(self, obs, meta, stat, ev):
        """The parallax test of the image-fixed features: a point of the world at any depth moves in
        the image at least as the camera's rotation moves a point at infinity (less only when
        translation parallax cancels it); a feature of the sensor (fixed pattern, vignette) does
        not move at all.  The rotation is the dead reckoning's (wheel odometry, no vision: the
        filter's own heading is what these points corrupt), over the last ``fixed_window`` s of
        the landmark's track (0: since its birth; the odometry's yaw-rate bias makes the dead
        reckoning's rotation drift, ~0.1 deg/s on the 60 s drives, which a long baseline adds
        to what the threshold must exceed).  A match within ``fixed_tol`` px of the reference pixel while that rotation
        moves the reference ray by ``fixed_px`` px or more is left out of the update; after
        ``fixed_hits`` in a row the landmark leaves the map (``_prune``) and its pixel refuses new
        points."""
        cfg = self.cfg
        R_wc, _ = self.cam.world_pose(self.dr_x)
        t = self.t_prev
        keep = []
        for i, z in obs:
            m = meta[i]
            tr = m.get("track")
            if not tr:
                keep.append((i, z))
                continue
            if cfg.fixed_window > 0:
                while len(tr) > 1 and tr[1][0] <= t - cfg.fixed_window + 1e-9:
                    tr.pop(0)
            t0, uv0, d = tr[0]
            need = cfg.fixed_px
            if cfg.fixed_nsigma > 0:
                need = max(need, cfg.fixed_tol + cfg.fixed_nsigma * self.cam.fx * self.motion.yaw_sigma(t - t0))
            if cfg.fixed_window > 0:   # since birth only the first entry is ever used
                tr.append((t, np.asarray(z, float), self._ray_dr(z)))
            hc = d @ R_wc
            if hc[2] <= 1e-6:
                keep.append((i, z))
                continue
            inf = hc[:2] * self.cam.f2 / hc[2] + self.cam.c2
            if np.linalg.norm(inf - uv0) >= need and np.linalg.norm(z - uv0) < cfg.fixed_tol:
                m["fixed_hits"] = m.get("fixed_hits", 0) + 1
                if m["fixed_hits"] >= cfg.fixed_hits:
                    m["fixed"] = True
                    self._mark_fixed(uv0)
                continue
            m["fixed_hits"] = 0
            keep.append((i, z))
        if len(keep) < len(obs):
            ev.append(f"fixed{len(obs) - len(keep)}")
        return keep

    def _ground_points(self, ekf, meta, z_ground):
        """Hold tracked landmarks that lie on the flat ground to it: the camera's height above the
        ground is known (extrinsics), so this makes the metric scale observable to the camera
        alone (the odometry's speed-scale error then shows).  A candidate (initialised on the
        ground, :meth:`_init_landmarks`) is confirmed once it has been matched
        4 times, vision alone knows its height within 0.3 m (1 sigma), and
        that height agrees with the ground at chi^2 < 3.84 (1 dof); then one pseudo-measurement
        ``rho (z0 - z_g) + sin(el) = 0`` (linear in rho) with sigma ``ground_points * rho``.
        Points above the ground (cones, boxes, lights on masts) fail the test and stay free."""
        cfg = self.cfg
        done = 0
        for j, m in enumerate(meta):
            if m.get("ground") != "candidate" or m["matched"] < 4:
                continue
            sl = ekf.lm_slice(j)
            L = ekf.x[sl]
            zc, J = E.ground_height(L[None])
            Pll = ekf.P[sl, sl]
            var = float(J[0] @ Pll @ J[0])
            if var > 0.3 ** 2:
                continue                      # too uncertain to tell ground from obstacle yet
            e = z_ground - float(zc[0])
            if e * e / (var + cfg.ground_points ** 2) > 3.84:
                m["ground"] = "rejected"
                continue
            rho = L[5]
            h = rho * (L[2] - z_ground) + np.sin(L[4])
            H = np.zeros((1, len(ekf.x)))
            H[0, sl.start + 2] = rho
            H[0, sl.start + 4] = np.cos(L[4])
            H[0, sl.start + 5] = L[2] - z_ground
            ekf.update(H, np.array([-h]), np.array([[(cfg.ground_points * rho) ** 2]]))
            m["ground"] = "ground"
            done += 1
        return done

    def _prune(self, ekf, meta):
        L = ekf.landmarks()
        if not len(L):
            return []
        h, z = E.project(self.cam, ekf.x[:E.NR], L)
        vis = self._visible(h, z)
        gone = []
        for j, m in enumerate(meta):
            bad = m["searched"] >= 6 and m["matched"] < self.cfg.drop_ratio * m["searched"]
            if not vis[j] or bad or L[j, 5] < -0.02 or m.get("fixed"):
                gone.append(j)
        return gone

    def _init_landmarks(self, ekf, img, meta, stat, frame, points=None):
        """New landmarks in the tiles no landmark projects into, from ``points`` (strongest
        first, those inside the border) or from :func:`tarmac.slam.features.detect`."""
        cfg = self.cfg
        b = zncc.HALF + 8
        if points is None:
            pts = features.detect(img, tile=cfg.tile, border=b, quality=cfg.corner_quality)
        else:
            pts = [p for p in np.asarray(points, float).reshape(-1, 2)
                   if b <= p[0] < self.cam.w - b and b <= p[1] < self.cam.h - b]
        if not len(pts):
            return
        occupied = set()
        L = ekf.landmarks()
        near = np.zeros((0, 2))
        if len(L):
            h, z = E.project(self.cam, ekf.x[:E.NR], L)
            for (u, v), zz in zip(h, z):
                if zz > 0:
                    occupied.add((int(u) // cfg.tile, int(v) // cfg.tile))
            near = h[z > 0]
        free = [p for p in pts if (int(p[0]) // cfg.tile, int(p[1]) // cfg.tile) not in occupied]
        if len(self.fixed_pixels):
            r2 = cfg.fixed_radius ** 2
            free = [p for p in free if np.min(np.sum((self.fixed_pixels - np.asarray(p[:2], float)) ** 2, axis=1)) >= r2]
        if cfg.min_separation > 0:
            # the tile test alone lets a corner on a tile border be born again every frame next to
            # its own landmark (projected a fraction of a pixel into the neighbouring tile): the
            # same image point then enters the update several times as if independent
            keep = []
            for p in free:
                q = np.asarray(p[:2], float)
                if len(near) and np.min(np.sum((near - q) ** 2, axis=1)) < cfg.min_separation ** 2:
                    continue
                keep.append(p)
                near = np.vstack([near, q[None]])
            free = keep
        room = min(cfg.max_landmarks - ekf.n_landmarks, cfg.new_per_frame)
        r = ekf.x[:E.NR]
        R_wc, t_wc = self.cam.world_pose(r)
        for p in free[:room]:
            xi, yi = int(round(p[0])), int(round(p[1]))
            sig = img[yi - zncc.HALF:yi + zncc.HALF + 1, xi - zncc.HALF:xi + zncc.HALF + 1].copy()
            if sig.shape != (zncc.PATCH, zncc.PATCH) or sig.std() < 4:
                continue
            if cfg.birth_distinct > 0:
                # the aperture test at birth: the signature against its own frame around the point;
                # on an edge it matches itself shifted along the edge (the second best, outside the
                # 3x3, as the core reports it), and such a point later slides along that edge
                if self_match(sig, img, xi, yi, cfg.birth_radius) >= cfg.birth_distinct * zncc.ONE:
                    continue
            uv = np.array([xi, yi], float)
            rho0, ground = cfg.rho0, False
            if cfg.ground_points > 0:
                # a ray below the horizon that meets the ground plane near enough: start the point
                # there (a point above the ground is nearer, i.e. larger rho, and the filter
                # moves it; only confirmed points get the ground constraint, _ground_points)
                d = R_wc @ np.array([(xi - self.cam.cx) / self.cam.fx, (yi - self.cam.cy) / self.cam.fy, 1.0])
                d /= np.linalg.norm(d)
                if d[2] < -1e-3:
                    dist = (self.z_ground - t_wc[2]) / d[2]
                    if 0 < dist < cfg.ground_range:
                        rho0, ground = 1.0 / dist, True
            lm = E.init_landmark(self.cam, r, uv, rho0)
            Jr = E.numjac(lambda s: E.init_landmark(self.cam, s, uv, rho0), r, cols=range(E.NPOSE))  # p, q only
            Jz = E.numjac(lambda q: E.init_landmark(self.cam, r, q, rho0), uv)
            ekf.add_landmark(lm, Jr, Jz, self.R1, cfg.sigma_rho)
            rec = dict(id=self.next_id, sig=sig, searched=0, matched=0, born=frame, uv=(xi, yi),
                       ground="candidate" if ground else "")
            if cfg.aperture_max > 1:
                rec["R"] = self._aperture_R(sig)
            if cfg.fixed_px > 0:
                rec["track"] = [(self.t_prev, uv, self._ray_dr(uv))]
            meta.append(rec)
            self.next_id += 1
            stat["new"] += 1
