"""Calibration on OpenCV's stereo chessboard set against OpenCV's published result."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from _chess import BOARD, SET, SQUARE_MM, mono_calibration, stereo_calibration
from tarmac.calib.calibrate import calibrate_camera, parse_board, read_gray_images
from tarmac.calib.camfile import load_calibration
from tarmac.calib.tables import undistort_maps
from tarmac.errors import TarmacError


def test_left_intrinsics_match_published(shared_data):
    images, names, cal, rep = mono_calibration(shared_data)
    pub = load_calibration(shared_data(f"{SET}/published/left_intrinsics.yml"))
    assert cal.image_size == pub.image_size == (640, 480)
    K, Kp = cal.camera_matrix, pub.camera_matrix
    # The published run fixed fx = fy (flags = 2) and used other corner refinement, so the
    # two fits differ within their own uncertainty: 1 % on the focal length, 3 px on the
    # principal point (the published RMS is 0.39 px with one view at 1.18 px).
    assert K[0, 0] == pytest.approx(Kp[0, 0], rel=0.01)
    assert K[1, 1] == pytest.approx(Kp[1, 1], rel=0.01)
    assert abs(K[0, 2] - Kp[0, 2]) < 3 and abs(K[1, 2] - Kp[1, 2]) < 3
    assert cal.dist_coeffs[0] == pytest.approx(pub.dist_coeffs[0], abs=0.03)  # k1 ≈ −0.27
    # The coefficients trade off against each other; what matters is the correction they
    # make. Both undistortion maps (same output camera) agree within 1.5 px everywhere
    # inside the image the board covered.
    mx, my = undistort_maps(cal)
    pub.camera_matrix = K  # same output camera: compare only the distortion models
    px, py = undistort_maps(pub)
    d = np.hypot(mx - px, my - py)[40:-40, 40:-40]
    assert d.max() < 1.5, d.max()
    assert rep.rms < 0.4  # the published calibration reports 0.39 px
    assert rep.n_used == 13 and not rep.not_found
    assert set(rep.per_image_rms) == set(names) and max(rep.per_image_rms.values()) < 1.0


def test_stereo_calibration(shared_data):
    left, right, cal_l, cal_r, rep = stereo_calibration(shared_data)
    assert len(rep["pairs"]) == 13 and rep["dropped"] == []
    assert rep["stereo_rms"] < 0.25  # measured 0.196 px
    assert set(rep["per_pair_rms"]) == set(rep["pairs"]) and max(max(v) for v in rep["per_pair_rms"].values()) < 0.35
    # The files hold the jointly refined intrinsics, and their RMS in the stereo fit.
    assert cal_l.rms == pytest.approx(rep["stereo_rms"], rel=0.1) and cal_r.rms == pytest.approx(rep["stereo_rms"], rel=0.1)
    # The cameras of this rig are side by side: T mostly along x, baseline in mm.
    T = cal_l.extra["stereo_T"].ravel()
    assert abs(T[0]) > 10 * max(abs(T[1]), abs(T[2]))
    assert 50 < rep["baseline_mm"] < 150
    # Rectified projections share the focal length and the row of the principal point.
    assert cal_l.P[1, 1] == pytest.approx(cal_r.P[1, 1])
    assert cal_l.P[1, 2] == pytest.approx(cal_r.P[1, 2])
    assert cal_r.P[0, 3] == pytest.approx(T[0] * cal_r.P[0, 0], rel=0.01)
    for R in (cal_l.R, cal_r.R):
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-9)


def test_corners_clear_of_cut_outer_squares(shared_data):
    """The board's outer squares are cut short; right05 shows it most (board edge less than
    half a square beyond the outer corners). An 11 px refinement window reached that edge
    and pulled three corners 2.1 … 3.8 px off (view RMS 0.64 px, 3.3× the median)."""
    from tarmac.calib.calibrate import board_points, find_corners

    _, right, _, _, rep = stereo_calibration(shared_data)
    corners = [find_corners(img, BOARD) for img in right]
    obj = [board_points(BOARD, SQUARE_MM)] * len(right)
    _, K, D, rvecs, tvecs = cv2.calibrateCamera(obj, corners, (640, 480), None, None)
    worst = []
    for o, c, r, t in zip(obj, corners, rvecs, tvecs):
        p, _ = cv2.projectPoints(o, r, t, K, D)
        worst.append(np.linalg.norm(p.reshape(-1, 2) - c.reshape(-1, 2), axis=1).max())
    assert max(worst) < 0.6  # measured 0.48 px (right05: 0.33; was 3.19)
    assert max(rep["right"].per_image_rms.values()) < 0.3 and rep["dropped"] == []


def test_subpix_window_from_both_board_directions():
    from tarmac.calib.calibrate import subpix_half_window

    def grid(dx, dy):
        x, y = np.meshgrid(np.arange(9) * dx, np.arange(6) * dy)
        return np.dstack([x, y]).reshape(-1, 1, 2).astype(np.float32)

    assert subpix_half_window(grid(30, 18), BOARD) == 6  # the shorter spacing, across the rows
    assert subpix_half_window(grid(18, 30), BOARD) == 6
    assert subpix_half_window(grid(100, 90), BOARD) == 11
    assert subpix_half_window(grid(4, 4), BOARD) == 2


def test_too_few_boards(shared_data):
    folder = shared_data(SET)
    images, names = read_gray_images(sorted((folder / "images").glob("left0[12].jpg")))
    with pytest.raises(TarmacError, match="found in 2 of 2 images; at least 3"):
        calibrate_camera(images, BOARD, SQUARE_MM, names=names)


def test_board_not_found_is_listed(shared_data):
    folder = shared_data(SET)
    images, names = read_gray_images(sorted((folder / "images").glob("left0[1-4].jpg")))
    blank = np.full_like(images[0], 128)
    cal, rep = calibrate_camera(images + [blank], BOARD, SQUARE_MM, names=names + ["blank"])
    assert rep.not_found == ["blank"] and rep.n_used == 4


def test_input_errors():
    with pytest.raises(TarmacError, match="no images"):
        calibrate_camera([], BOARD, SQUARE_MM)
    a, b = np.zeros((480, 640), np.uint8), np.zeros((240, 320), np.uint8)
    with pytest.raises(TarmacError, match="different sizes: a is 640x480, b is 320x240"):
        calibrate_camera([a, b], BOARD, SQUARE_MM, names=["a", "b"])
    for bad in ("9", "9x", "axb", "1x6"):
        with pytest.raises(TarmacError, match="board"):
            parse_board(bad)
    assert parse_board("9x6") == (9, 6)
