"""Per-camera ground/obstacle detectors of the belt: each returns a uint8 (H, W) image,
1 = obstacle, 0 = ground, or None when it has nothing for this frame.

* ``truth``: the renderer's obstacle mask (an oracle: the grid stages' upper bound);
* ``texture``: the colour/texture classifier, :mod:`tarmac.models.texture` (``load_model``,
  ``classify(rgb, model)``), imported only when asked for;
* ``ipm``: mono inverse perspective mapping per camera (eq. 4.1, §4.5.1) with the flat-ground
  motion between two frames: every pixel's ground point (vehicle frame, from its ray) is moved
  by the odometry motion to where it was ``step`` frames earlier and projected into that
  earlier image (bilinear, ``cv2.remap``); the ``ipm_diff`` model thresholds
  ``|now − before|``, pixels whose ray misses the ground or reaches beyond ``range_m``
  (8 m: farther, thin paint lines alias at 320 x 240 and differ between the views) are
  ground, and the ``morph`` model opens the mask (erode then dilate). Anything not on the
  ground plane moves differently from it and differs; paint and texture do not. The first
  ``step`` frames have no earlier frame: no measurement.
"""

from __future__ import annotations

import cv2
import numpy as np

from tarmac.errors import TarmacError


class TruthDetector:
    name = "truth"

    def __init__(self, seq):
        if not all(seq.has_truth(c) for c in seq.cameras):
            raise TarmacError(f"{seq.path}: --detector truth needs truth/<camera>/ for every belt camera")
        self.seq = seq

    def __call__(self, i, cam, bgr):
        return self.seq.truth(i, cam).obstacle.astype(np.uint8)


class TextureDetector:
    name = "texture"

    def __init__(self, seq, model_path):
        try:
            from tarmac.models import texture
        except ImportError as exc:
            raise TarmacError(f"--detector texture needs the texture classifier (tarmac.models.texture), "
                              f"which is not installed in this tree ({exc})") from None
        from pathlib import Path

        if model_path is not None and not Path(model_path).is_file():
            raise TarmacError(f"texture model {model_path} does not exist (train one with tarmac train-ground)")
        self.texture = texture
        # No --model: the belt's stumps (texture_belt.json: trained on belt sequences for the
        # grid, `tarmac train-ground --weight cells`), not the RTL's built-in front-camera ones.
        self.model = texture.belt_model() if model_path is None else texture.load_model(model_path)

    def __call__(self, i, cam, bgr):
        rgb = cv2.cvtColor(bgr, cv2.COLOR_BGR2RGB) if bgr.ndim == 3 else np.repeat(bgr[..., None], 3, 2)
        if self.model.meta.get("colour_norm"):   # trained on normalised frames (train-ground --colour-norm)
            rgb = self.texture.normalise_colour(np.ascontiguousarray(rgb))
        return (np.asarray(self.texture.classify(rgb, self.model)) != 0).astype(np.uint8)


class IpmDetector:
    name = "ipm"

    def __init__(self, seq, poses, *, step: int = 4, thresh: int = 8, range_m: float = 8.0, opening: int = 3):
        from tarmac.scene.cameras import SceneCamera

        self.seq, self.poses, self.step, self.thresh, self.opening = seq, poses, int(step), int(thresh), int(opening)
        self.cams, self.ground, self.valid = {}, {}, {}
        for c in seq.cameras:
            cam = SceneCamera(c, seq.calib[c], seq.T_vehicle_camera[c], "vis")
            d = cam.rays() @ cam.T_vehicle_camera[:3, :3].T
            o = cam.T_vehicle_camera[:3, 3]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = np.where(d[..., 2] < -1e-9, -o[2] / d[..., 2], np.inf)
            g = o + np.where(np.isfinite(t), t, 0.0)[..., None] * d
            self.valid[c] = np.isfinite(t) & (np.hypot(g[..., 0] - o[0], g[..., 1] - o[1]) <= range_m)
            self.cams[c], self.ground[c] = cam, g

    def __call__(self, i, cam, bgr):
        from tarmac.models.ipm_diff import ipm_diff_model
        from tarmac.models.morph import opening

        j = i - self.step
        if j < 0:
            return None
        rel = np.linalg.inv(self.poses[j]) @ self.poses[i]  # vehicle_i -> vehicle_j
        g = self.ground[cam]
        P = _affine(g.reshape(-1, 3), rel[:3, :3], rel[:3, 3])
        c = self.cams[cam]
        uv, vis = _project_vehicle(c, P)
        H, W = c.height, c.width
        mx = np.where(vis, uv[:, 0], -10.0).reshape(H, W).astype(np.float32)
        my = np.where(vis, uv[:, 1], -10.0).reshape(H, W).astype(np.float32)
        prev = cv2.cvtColor(self.seq.image(cam, j), cv2.COLOR_BGR2GRAY)
        now = cv2.cvtColor(bgr, cv2.COLOR_BGR2GRAY)
        before = cv2.remap(prev, mx, my, cv2.INTER_LINEAR, borderMode=cv2.BORDER_REPLICATE)
        d = ipm_diff_model(now, before, self.thresh, lo=0, hi=1)
        d &= (self.valid[cam] & vis.reshape(H, W)).astype(np.uint8)
        if self.opening > 1:
            d = opening(d, self.opening, self.opening)
        return d.astype(np.uint8)


def _affine(P, R, t):
    """``P @ R.T + t`` for (N, 3) points by columns (a BLAS call on N x 3 is slow on a loaded
    machine: its threads compete with everything else)."""
    out = np.empty_like(P)
    for k in range(3):
        out[:, k] = P[:, 0] * R[k, 0] + P[:, 1] * R[k, 1] + P[:, 2] * R[k, 2] + t[k]
    return out


def _project_vehicle(cam, P):
    """Pixels of vehicle-frame points (N, 3) and the in-front-and-inside mask: the lens model's
    own formula (``tarmac.scene.cameras.distort``, no Jacobians), ``cam.project`` for others."""
    from tarmac.scene.cameras import distort

    d = cam.calib.dist_coeffs
    if len(d) not in (4, 5):
        uv, _, vis = cam.project(P, np.eye(4))
        return uv, vis
    T = cam.T_vehicle_camera
    Pc = _affine(P, T[:3, :3].T, -T[:3, :3].T @ T[:3, 3])
    z = Pc[:, 2]
    zs = np.where(z > 0.01, z, 1.0)
    xd, yd = distort(Pc[:, 0] / zs, Pc[:, 1] / zs, d)
    K = cam.calib.camera_matrix
    u = K[0, 0] * xd + K[0, 1] * yd + K[0, 2]
    v = K[1, 1] * yd + K[1, 2]
    r = np.hypot(Pc[:, 0], Pc[:, 1]) / zs
    vis = (z > 0.01) & (r < cam.r_monotone) & (u >= -0.5) & (u < cam.width - 0.5) & (v >= -0.5) & (v < cam.height - 0.5)
    return np.column_stack([u, v]), vis


def make_detector(name: str, seq, poses, *, model_path=None, ipm_step: int = 4, ipm_thresh: int = 8,
                  ipm_range_m: float = 8.0):
    if name == "truth":
        return TruthDetector(seq)
    if name == "texture":
        return TextureDetector(seq, model_path)
    if name == "ipm":
        return IpmDetector(seq, poses, step=ipm_step, thresh=ipm_thresh, range_m=ipm_range_m)
    raise TarmacError(f"unknown detector {name!r} (choose texture, ipm or truth)")
