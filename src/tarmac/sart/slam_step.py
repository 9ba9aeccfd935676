"""EKF-SLAM one frame at a time, for ``tarmac run`` (thesis §4.7, Fig. 5.32: the LDF's SLAM).

:class:`tarmac.slam.run.Slam` runs a whole sequence in one loop over its own frames. The run
needs a pose per frame from the frames the cores produced, so :class:`SlamStep` drives the same
filter one frame at a time with the same pieces, in the same order as ``Slam.run``'s loop body:
prediction from the motion samples between the frame times (a dropped frame is a longer
prediction), active search by fixed-point ZNCC in the predicted 3-sigma boxes with 1-point RANSAC
(``Slam._observe``), landmark pruning (``Slam._prune``), then new landmarks. Two things differ:

* the image is the visible camera after the remap core (lens corrected onto the run's common
  view, ``K_view``), so the filter's camera is that pinhole, not the raw lens;
* new landmarks come from the Harris core's points (``tarmac.stages`` ``harris``: the best
  point of each tile, strongest first), not from ``tarmac.slam.features`` (OpenCV's Harris).

The filter itself (``tarmac.slam.ekf``) and its settings (``SlamConfig``) are used unchanged.
"""

from __future__ import annotations

import numpy as np

from tarmac.slam import ekf as E
from tarmac.slam import zncc


class SlamStep:
    def __init__(self, seq, K_view, view_size, T_vehicle_camera, *, camera: str = "vis",
                 ground_sigma: float = 0.05, tile: int = 32):
        from tarmac.slam.run import Slam, SlamConfig

        motion = "odometry" if seq.odometry is not None else ("imu" if seq.imu is not None else "none")
        self.cfg = SlamConfig(camera=camera, motion=motion, ground_sigma=ground_sigma, tile=int(tile))
        self.slam = Slam(seq, self.cfg)
        self.slam.cam = E.Camera(np.asarray(K_view, float), tuple(int(v) for v in view_size), T_vehicle_camera)
        self.motion = self.slam.motion
        self.period = float(np.median(np.diff(seq.times))) if len(seq) > 1 else 1 / 30
        self.ekf = None
        self.meta: list[dict] = []
        self.next_id = 0
        self.t_prev = None
        self.z_ground = 0.0

    def step(self, i: int, t: float, img8: np.ndarray, points: np.ndarray, flat: bool = False) -> dict:
        """One frame: ``img8`` the undistorted grey view, ``points`` (k, 2) Harris points
        strongest first. Returns the pose (x, y, yaw), its sigmas and the frame's statistics."""
        cfg, slam = self.cfg, self.slam
        ev = []
        if self.ekf is None:
            r0, P0 = slam.initial_state(t)
            self.ekf = E.EKF(r0, P0)
            self.z_ground = float(r0[2])
        else:
            dtt = t - self.t_prev
            if dtt > 1.5 * self.period:
                ev.append(f"gap{dtt:.3f}s")
            Qa = self.motion.q_add(dtt)
            for u, dt in self.motion.samples(self.t_prev, t):
                self.ekf.predict(self.motion.step, u, dt, self.motion.Qu, Qa * (dt / max(dtt, 1e-9)))
        self.t_prev = t
        ekf = self.ekf
        stat = dict(frame=i, t=t, searched=0, matched=0, inliers=0, rescued=0, new=0, deleted=0)
        tm: dict = {}
        if flat:
            ev.append("flat")
        else:
            slam._observe(ekf, img8, self.meta, stat, ev, tm)
        if cfg.ground_sigma > 0:
            H = np.zeros((1, len(ekf.x)))
            H[0, 2] = 1.0
            ekf.update(H, np.array([self.z_ground - ekf.x[2]]), np.array([[cfg.ground_sigma ** 2]]))
        gone = slam._prune(ekf, self.meta)
        stat["deleted"] = len(gone)
        for j in sorted(gone, reverse=True):
            self.meta.pop(j)
        ekf.remove_landmarks(gone)
        if not flat and ekf.n_landmarks < cfg.max_landmarks:
            self._new_landmarks(img8, points, stat, i)
        stat["landmarks"] = ekf.n_landmarks
        stat["events"] = " ".join(ev)
        x = ekf.x
        R = E.rot(x[3:7])
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        P = ekf.P
        # heading sigma: the yaw of a small rotation about z is 2 x the quaternion's z part (w ~ 1)
        J = np.zeros(4)
        J[3] = 2.0
        sig = (float(np.sqrt(max(P[0, 0], 0))), float(np.sqrt(max(P[1, 1], 0))),
               float(np.sqrt(max(J @ P[3:7, 3:7] @ J, 0))))
        return {"pose": (float(x[0]), float(x[1]), yaw), "sigma": sig, "stat": stat,
                "lost": "lost" in ev}

    def _new_landmarks(self, img, points, stat, frame):
        """``Slam._init_landmarks`` with the Harris core's points: one per free tile."""
        cfg, ekf = self.cfg, self.ekf
        cam = self.slam.cam
        b = zncc.HALF + 8
        pts = [p for p in np.asarray(points, float).reshape(-1, 2)
               if b <= p[0] < cam.w - b and b <= p[1] < cam.h - b]
        if not pts:
            return
        occupied = set()
        L = ekf.landmarks()
        if len(L):
            h, z = E.project(cam, ekf.x[:E.NR], L)
            for (u, v), zz in zip(h, z):
                if zz > 0:
                    occupied.add((int(u) // cfg.tile, int(v) // cfg.tile))
        free = [p for p in pts if (int(p[0]) // cfg.tile, int(p[1]) // cfg.tile) not in occupied]
        room = min(cfg.max_landmarks - ekf.n_landmarks, cfg.new_per_frame)
        r = ekf.x[:E.NR]
        R1 = self.slam.R1
        for x, y in free[:room]:
            xi, yi = int(round(x)), int(round(y))
            sig = img[yi - zncc.HALF:yi + zncc.HALF + 1, xi - zncc.HALF:xi + zncc.HALF + 1].copy()
            if sig.shape != (zncc.PATCH, zncc.PATCH) or sig.std() < 4:
                continue
            uv = np.array([xi, yi], float)
            lm = E.init_landmark(cam, r, uv, cfg.rho0)
            Jr = E.numjac(lambda s: E.init_landmark(cam, s, uv, cfg.rho0), r)
            Jz = E.numjac(lambda q: E.init_landmark(cam, r, q, cfg.rho0), uv)
            ekf.add_landmark(lm, Jr, Jz, R1, cfg.sigma_rho)
            self.meta.append(dict(id=self.next_id, sig=sig, searched=0, matched=0, born=frame))
            self.next_id += 1
            stat["new"] += 1
