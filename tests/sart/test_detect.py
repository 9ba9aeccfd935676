"""Mono IPM on the display's grid (``tarmac.sart.detect``): the ego-motion convention and the
blob read-out, on a synthetic ground texture seen from two poses."""

import cv2
import numpy as np

from tarmac.geometry.homography import BirdsEye
from tarmac.sart.aircraft import GEAR, envelope_for
from tarmac.sart.detect import BevIpm, obstacles_of, pose_matrix

RES_TEX = 0.05  # m per texture pixel


def _texture(seed=0):
    rng = np.random.default_rng(seed)
    t = cv2.GaussianBlur(rng.normal(128, 60, (1200, 1200)).astype(np.float32), (0, 0), 2.0)
    return np.clip(t, 0, 255).astype(np.float32)


def _grid_view(view, tex, pose):
    """The grid as a camera at ``pose`` (x, y, yaw) sees the flat textured ground (RGB)."""
    h, w = view.height, view.width
    v, u = np.mgrid[0:h, 0:w]
    g = view.ground_of_pixel(np.c_[u.ravel(), v.ravel()])
    T = pose_matrix(*pose)
    wx = T[0, 0] * g[:, 0] + T[0, 1] * g[:, 1] + T[0, 3]
    wy = T[1, 0] * g[:, 0] + T[1, 1] * g[:, 1] + T[1, 3]
    mx = (wx / RES_TEX + 100).reshape(h, w).astype(np.float32)
    my = (wy / RES_TEX + 600).reshape(h, w).astype(np.float32)
    grey = cv2.remap(tex, mx, my, cv2.INTER_LINEAR).astype(np.uint8)
    return np.repeat(grey[..., None], 3, axis=2)


def test_ground_cancels_and_a_standing_thing_is_found():
    view = BirdsEye((2.0, 22.0), (-8.0, 8.0), 0.125)
    valid = np.ones((view.height, view.width), bool)
    tex = _texture()
    env = envelope_for("A320")
    p_prev, p_cur = (0.0, 0.0, 0.0), (1.1, 0.05, np.radians(0.5))
    prev, cur = _grid_view(view, tex, p_prev), _grid_view(view, tex, p_cur)
    # flat ground under the true ego motion: nothing
    ipm = BevIpm(view, valid)
    assert ipm.detect(0, prev, pose_matrix(*p_prev))[0] is None  # frame n - 4 not there yet
    det, info = ipm.detect(4, cur, pose_matrix(*p_cur))
    assert det is not None and det["blobs"] == [], [b["area"] for b in det["blobs"]]
    # photometry matched: close to 1 (the extra bilinear pass of the warp lowers b's spread a little)
    assert 0.95 * 256 < info["ipm_diff"]["gain"] < 1.2 * 256
    # a bright thing 10 m ahead, 1 m left, that does not move with the ground: one blob, there
    px = view.pixel_of_ground([[10.0, 1.0]])[0].astype(int)
    cur2 = cur.copy()
    cur2[px[1] - 4:px[1] + 4, px[0] - 3:px[0] + 3] = 255
    ipm2 = BevIpm(view, valid)
    ipm2.detect(0, prev, pose_matrix(*p_prev))
    det, _ = ipm2.detect(4, cur2, pose_matrix(*p_cur))
    assert len(det["blobs"]) == 1
    obs = obstacles_of(det, env, np.eye(3))
    o = obs[0]
    assert 9.0 < o["x_near"] < 10.0 and o["y_min"] < 1.0 < o["y_max"] + 0.2
    assert o["zone"] == GEAR  # 1 m off the centre line: inside the A320's 7.59 m track
    # the wrong motion sign makes the ground stop cancelling
    ipm3 = BevIpm(view, valid)
    ipm3.detect(0, cur, pose_matrix(*p_cur))
    det, _ = ipm3.detect(4, prev, pose_matrix(*p_cur))  # frames swapped, motion 0
    assert sum(b["area"] for b in det["blobs"]) > 200  # measured 467 px (0 with the right motion)
    # a frame that is not usable (NUC) is not compared
    ipm4 = BevIpm(view, valid)
    ipm4.detect(0, prev, pose_matrix(*p_prev), usable=False)
    det, info = ipm4.detect(4, cur, pose_matrix(*p_cur))
    assert det is None and "not usable" in info["reason"]
