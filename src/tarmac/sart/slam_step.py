"""EKF-SLAM one frame at a time, for ``tarmac run`` (thesis §4.7, Fig. 5.32: the LDF's SLAM).

The run needs a pose per frame from the frames the cores produced, so :class:`SlamStep` feeds
them to :meth:`tarmac.slam.run.Slam.step`, the per-frame step ``Slam.run`` loops over
(prediction from the motion samples between the frame times, active search by fixed-point
ZNCC with 1-point RANSAC, landmark pruning, new landmarks). Two things differ from
``tarmac slam``:

* the image is the visible camera after the remap core (lens corrected onto the run's common
  view, ``K_view``), so the filter's camera is that pinhole, not the raw lens;
* new landmarks come from the Harris core's points (``tarmac.stages`` ``harris``: the best
  point of each tile, strongest first), not from ``tarmac.slam.features`` (OpenCV's Harris);
  a flat frame is told by the pipeline (no NUC / gain / blur tests on the visible view).

The filter itself (``tarmac.slam.ekf``) and its settings (``SlamConfig``) are used unchanged.
"""

from __future__ import annotations

import numpy as np

from tarmac.slam import ekf as E


class SlamStep:
    def __init__(self, seq, K_view, view_size, T_vehicle_camera, *, camera: str = "vis",
                 ground_sigma: float = 0.05, tile: int = 32):
        from tarmac.slam.run import Slam, SlamConfig

        motion = "odometry" if seq.odometry is not None else ("imu" if seq.imu is not None else "none")
        self.cfg = SlamConfig(camera=camera, motion=motion, ground_sigma=ground_sigma, tile=int(tile))
        self.slam = Slam(seq, self.cfg)
        self.slam.cam = E.Camera(np.asarray(K_view, float), tuple(int(v) for v in view_size), T_vehicle_camera)

    def step(self, i: int, t: float, img8: np.ndarray, points: np.ndarray, flat: bool = False) -> dict:
        """One frame: ``img8`` the undistorted grey view, ``points`` (k, 2) Harris points
        strongest first. Returns the pose (x, y, yaw), its sigmas and the frame's statistics."""
        stat = self.slam.step(i, t, img8, flat=bool(flat), points=points)
        for k in [k for k in stat if k.startswith("ms_")]:
            del stat[k]                    # the pipeline times its stages itself
        x, P = self.slam.ekf.x, self.slam.ekf.P
        R = E.rot(x[3:7])
        yaw = float(np.arctan2(R[1, 0], R[0, 0]))
        # heading sigma: the yaw of a small rotation about z is 2 x the quaternion's z part (w ~ 1)
        J = np.zeros(4)
        J[3] = 2.0
        sig = (float(np.sqrt(max(P[0, 0], 0))), float(np.sqrt(max(P[1, 1], 0))),
               float(np.sqrt(max(J @ P[3:7, 3:7] @ J, 0))))
        return {"pose": (float(x[0]), float(x[1]), yaw), "sigma": sig, "stat": stat,
                "lost": "lost" in stat["events"].split()}
