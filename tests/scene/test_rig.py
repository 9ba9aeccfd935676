"""Calibration rig: rendered chessboards are found, their corners match the truth, and
calibrating on them recovers the cameras' intrinsics and distortion."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.scene.cameras import default_ir_camera, default_vis_camera
from tarmac.scene.render import ir_to_uint8
from tarmac.scene.rig import board_object_points, render_rig_views

BOARD = (9, 6)
N_VIEWS = 12
# Stated tolerances (docs/scene.md, "Calibration rig"): focal lengths 1 %, k1 3 % relative,
# principal point 3 px; the renderer itself puts detected corners within 0.5 px of the truth.
TOL_F = 0.01
TOL_K1 = 0.03
TOL_PP = 3.0
TOL_CORNER = 0.5


def _detect(img):
    g = cv2.cvtColor(img, cv2.COLOR_RGB2GRAY) if img.ndim == 3 else ir_to_uint8(img)
    ok, c = cv2.findChessboardCorners(g, BOARD)  # OpenCV's default flags, as a user would call it
    if not ok:
        return None
    crit = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 50, 1e-4)
    return cv2.cornerSubPix(g, c, (5, 5), (-1, -1), crit).reshape(-1, 2)


@pytest.mark.parametrize("make", [default_vis_camera, default_ir_camera], ids=["vis", "ir"])
def test_calibrating_on_the_rig_recovers_the_camera(make):
    cam = make()
    views = render_rig_views(cam, board=BOARD, n_views=N_VIEWS, seed=0)
    assert len(views) == N_VIEWS
    square = 0.04 if cam.band == "vis" else 0.03
    obj = board_object_points(BOARD, square).astype(np.float32)
    objs, imgs = [], []
    for img, T, truth in views:
        assert img.shape[:2] == (cam.height, cam.width)
        assert img.dtype == (np.uint8 if cam.band == "vis" else np.uint16)
        # the truth is the projection of the board with the returned pose, fully inside the image
        rvec, _ = cv2.Rodrigues(T[:3, :3])
        uv, _ = cv2.projectPoints(obj.astype(np.float64), rvec, T[:3, 3], cam.calib.camera_matrix, cam.calib.dist_coeffs)
        assert np.allclose(uv.reshape(-1, 2), truth)
        assert truth.min() > 0 and truth[:, 0].max() < cam.width - 1 and truth[:, 1].max() < cam.height - 1
        c = _detect(img)
        if c is None:
            continue
        if np.abs(c[::-1] - truth).max() < np.abs(c - truth).max():
            c = c[::-1]  # OpenCV may start from the opposite corner
        err = np.abs(c - truth).max()
        assert err < TOL_CORNER, f"{cam.name}: detected corner {err:.2f} px from the truth"
        objs.append(obj)
        imgs.append(c.astype(np.float32))
    assert len(imgs) >= N_VIEWS - 3, f"{cam.name}: board found in only {len(imgs)} of {N_VIEWS} views"
    rms, K, d, _, _ = cv2.calibrateCamera(objs, imgs, (cam.width, cam.height), None, None, flags=cv2.CALIB_FIX_K3)
    K0, d0 = cam.calib.camera_matrix, cam.calib.dist_coeffs
    assert rms < 0.3
    assert abs(K[0, 0] / K0[0, 0] - 1) < TOL_F and abs(K[1, 1] / K0[1, 1] - 1) < TOL_F, (K, K0)
    assert abs(d.ravel()[0] / d0[0] - 1) < TOL_K1, (d.ravel(), d0)
    assert np.abs(K[:2, 2] - K0[:2, 2]).max() < TOL_PP, (K, K0)


def test_rig_is_deterministic_and_checks_its_input():
    cam = default_vis_camera().scaled(0.5, "vis_rig_small")
    a = render_rig_views(cam, n_views=2, seed=3, ss=2)
    b = render_rig_views(cam, n_views=2, seed=3, ss=2)
    c = render_rig_views(cam, n_views=2, seed=4, ss=2)
    for (ia, ta, ca), (ib, tb, cb) in zip(a, b):
        assert np.array_equal(ia, ib) and np.array_equal(ta, tb) and np.array_equal(ca, cb)
    assert not np.array_equal(a[0][1], c[0][1])
    with pytest.raises(TarmacError, match="inner corners"):
        render_rig_views(cam, board=(1, 6))
    with pytest.raises(TarmacError, match="square size"):
        render_rig_views(cam, square_m=-0.01)
