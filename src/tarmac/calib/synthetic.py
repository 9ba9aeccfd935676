"""A synthetic stereo rig with exactly known calibration, for checking the calibration chain.

Two visible cameras (OpenCV pinhole + 5-coefficient distortion, k1 ≈ −0.27 like the
OpenCV stereo sample's cameras) 83 mm apart, slightly rotated against each other, see the
same chessboard at the same instant. The board's geometry comes from the scene
renderer's calibration-rig mode (``tarmac.scene.rig``: a 9 × 6 board with one square of
frame, its coverage of each pixel sampled by ``ss × ss`` exact inverse-distortion rays);
the image is composed here as a camera makes it: reflectance under a lamp's fall-off, a
textured background, the lens's point-spread function (Gaussian, ``psf_sigma`` px), then
photon and read noise, gamma and 8 bits. The rig mode's own composition has no PSF and
3 × 3 rays; its corners then carry a rendering error of 0.075 px (std per axis, measured
with :func:`tarmac.calib.calibrate.find_corners` against the truth) — edges as sharp as
the sub-pixel sampling is coarse. With 4 × 4 rays and σ = 0.8 px it is 0.03 … 0.04 px,
below the ≈ 0.09 px per corner and image that the row offsets of OpenCV's real JPEG
pairs imply (``bench/remap_quality.py``).

Because the images are made from the calibration, whatever a calibration of them gets
wrong is the calibration code's error and the corner detector's noise; nothing is
unknown about the lens.

Units: the board, the poses and the baseline are in millimetres, as
:mod:`tarmac.calib.calibrate` takes them.
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from tarmac.calib.camfile import CameraCalibration
from tarmac.errors import TarmacError
from tarmac.models.remap import FILL_WORD, ONE, unpack_words
from tarmac.scene.cameras import SceneCamera, make_transform
from tarmac.scene.rig import board_coverage, board_object_points, board_outline, board_rotation


@dataclass
class StereoRig:
    """Two cameras and the pose of the right one: ``x_right = R @ x_left + T`` (T in mm)."""

    left: CameraCalibration
    right: CameraCalibration
    R: np.ndarray
    T: np.ndarray

    def scene_cameras(self) -> tuple[SceneCamera, SceneCamera]:
        """The renderer's cameras (the left at the origin of the vehicle frame, metres)."""
        Rt = np.asarray(self.R).T
        T_vehicle_right = make_transform(Rt, -Rt @ (np.asarray(self.T, np.float64).ravel() / 1000.0))
        return (SceneCamera("left", self.left, np.eye(4), "vis"),
                SceneCamera("right", self.right, T_vehicle_right, "vis"))

    def rectified(self, alpha: float = 0.0) -> tuple[CameraCalibration, CameraCalibration]:
        """The true calibrations with the rectification ``cv2.stereoRectify`` makes of the truth."""
        size = self.left.image_size
        R1, R2, P1, P2, _, _, _ = cv2.stereoRectify(
            self.left.camera_matrix, self.left.dist_coeffs, self.right.camera_matrix, self.right.dist_coeffs,
            size, np.asarray(self.R, np.float64), np.asarray(self.T, np.float64).reshape(3, 1),
            flags=cv2.CALIB_ZERO_DISPARITY, alpha=float(alpha),
        )
        return (CameraCalibration(self.left.camera_matrix, self.left.dist_coeffs, size, R=R1, P=P1),
                CameraCalibration(self.right.camera_matrix, self.right.dist_coeffs, size, R=R2, P=P2))


def default_stereo_rig() -> StereoRig:
    """A 640×480 rig like OpenCV's stereo sample: f ≈ 535 px, k1 ≈ −0.27, baseline 83 mm.

    The two cameras differ (focal length, principal point, distortion) and are rotated by
    about 0.8° against each other, so that the rectification has something to correct.
    """
    size = (640, 480)
    left = CameraCalibration([[535.0, 0, 323.4], [0, 534.2, 240.8], [0, 0, 1]],
                             [-0.27, 0.05, 0.0012, -0.0004, 0.05], size)
    right = CameraCalibration([[538.5, 0, 316.2], [0, 537.9, 245.1], [0, 0, 1]],
                              [-0.262, 0.03, -0.0008, 0.0006, 0.08], size)
    R, _ = cv2.Rodrigues(np.array([0.004, -0.012, 0.003]))
    return StereoRig(left, right, R, np.array([-83.0, 0.6, 1.4]))


def _inside(cal: CameraCalibration, r_monotone: float, pts_cam: np.ndarray) -> bool:
    if np.any(pts_cam[:, 2] < 50.0):
        return False
    r = np.hypot(pts_cam[:, 0], pts_cam[:, 1]) / pts_cam[:, 2]
    if np.any(r >= r_monotone):
        return False
    uv, _ = cv2.projectPoints(pts_cam.reshape(-1, 1, 3), np.zeros(3), np.zeros(3), cal.camera_matrix, cal.dist_coeffs)
    uv = uv.reshape(-1, 2)
    w, h = cal.image_size
    return bool(uv[:, 0].min() >= 2 and uv[:, 1].min() >= 2 and uv[:, 0].max() <= w - 3 and uv[:, 1].max() <= h - 3)


def sample_stereo_poses(rig: StereoRig, n_views: int, rng: np.random.Generator, *, board=(9, 6),
                        square: float = 25.0, max_tilt_deg: float = 35.0, distance=(320.0, 520.0)) -> list[np.ndarray]:
    """``T_left_board`` (4×4, mm) of ``n_views`` boards seen whole by both cameras.

    Tilts uniform within ``max_tilt_deg`` about the board's axes, roll within ±15°, the
    board's centre at ``distance`` mm along a random direction (at 320 … 520 mm the 9 × 6
    board of 25 mm squares spans 35 … 60 % of the width, as in OpenCV's stereo set, with
    corners 20 … 40 px apart); the board, its frame and
    half a square of quiet zone must lie inside both images (and inside both distortion
    models' monotone range).
    """
    if n_views < 1:
        raise TarmacError(f"n_views must be >= 1, got {n_views}")
    cam_l, cam_r = rig.scene_cameras()
    K = rig.left.camera_matrix
    w, h = rig.left.image_size
    centre = np.array([(board[0] - 1) / 2 * square, (board[1] - 1) / 2 * square, 0.0])
    outline = board_outline(board, square, 1.5)  # squares, one square of frame, half a square of quiet zone
    Rlr, Tlr = np.asarray(rig.R, np.float64), np.asarray(rig.T, np.float64).ravel()
    poses: list[np.ndarray] = []
    for _ in range(500 * n_views):
        if len(poses) == n_views:
            break
        ax, ay = np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg, 2))
        az = np.radians(rng.uniform(-15.0, 15.0))
        Rb = board_rotation(ax, ay, az)
        z = rng.uniform(*distance)
        c = np.array([rng.uniform(-0.35, 0.35) * w / K[0, 0] * z, rng.uniform(-0.3, 0.3) * h / K[1, 1] * z, z])
        t = c - Rb @ centre
        pl = outline @ Rb.T + t
        if _inside(rig.left, cam_l.r_monotone, pl) and _inside(rig.right, cam_r.r_monotone, pl @ Rlr.T + Tlr):
            poses.append(make_transform(Rb, t))
    if len(poses) < n_views:
        raise TarmacError(f"could not place {n_views} boards inside both images of the rig")
    return poses


def render_board_view(camera: SceneCamera, T_camera_board: np.ndarray, rng: np.random.Generator, *,
                      board=(9, 6), square: float = 25.0, ss: int = 4, psf_sigma: float = 0.8) -> np.ndarray:
    """One 8-bit grayscale view of the board (``T_camera_board``: board → camera, mm)."""
    # The coverage is unit-free: the pose's translation and the square share one unit.
    dark, onb = board_coverage(camera, T_camera_board, board, square, ss)
    h, w = camera.height, camera.width
    v, u = np.mgrid[0:h, 0:w].astype(np.float32)
    shading = 1.0 - 0.15 * (((u - w / 2) / w) ** 2 + ((v - h / 2) / h) ** 2)  # lamp fall-off
    background = 0.35 + 0.05 * np.sin(u / 37.0) * np.cos(v / 53.0)
    refl = background * (1 - onb) + 0.85 * (onb - dark) + 0.04 * dark  # white 0.85, black 0.04
    irr = refl * shading
    if psf_sigma > 0:
        irr = cv2.GaussianBlur(irr, (0, 0), float(psf_sigma))
    irr = irr + rng.standard_normal((h, w)).astype(np.float32) * np.sqrt(0.003 ** 2 * irr + 0.002 ** 2)
    return np.round(255 * np.clip(irr, 0, 1) ** (1 / 2.2)).astype(np.uint8)


def render_stereo_views(rig: StereoRig, n_views: int = 15, *, seed: int = 0, board=(9, 6), square: float = 25.0,
                        ss: int = 4, psf_sigma: float = 0.8, poses: list[np.ndarray] | None = None):
    """Rendered pairs: ``(left images, right images, T_left_board list, left truth, right truth)``.

    Images are 8-bit grayscale (:func:`render_board_view`). The truth is each view's inner
    corners (N×2 px, OpenCV's object-point order) projected with ``cv2.projectPoints``
    through the true calibration. ``poses`` (``T_left_board``, mm) replaces the random
    ones of :func:`sample_stereo_poses`.
    """
    rng = np.random.default_rng(seed)
    if poses is None:
        poses = sample_stereo_poses(rig, n_views, rng, board=board, square=square)
    cam_l, cam_r = rig.scene_cameras()
    T_rl = make_transform(np.asarray(rig.R, np.float64), np.asarray(rig.T, np.float64).ravel())
    obj = board_object_points(board, square)
    left, right, truth_l, truth_r = [], [], [], []
    for T_lb in poses:
        for cam, T_cb, imgs, truth in ((cam_l, T_lb, left, truth_l), (cam_r, T_rl @ T_lb, right, truth_r)):
            imgs.append(render_board_view(cam, T_cb, rng, board=board, square=square, ss=ss, psf_sigma=psf_sigma))
            rvec, _ = cv2.Rodrigues(T_cb[:3, :3])
            uv, _ = cv2.projectPoints(obj, rvec, T_cb[:3, 3], cam.calib.camera_matrix, cam.calib.dist_coeffs)
            truth.append(uv.reshape(-1, 2))
    return left, right, list(poses), truth_l, truth_r


def table_positions(table: np.ndarray, points: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Where source points land in the output of a coefficient table (N×2 px, NaN if nowhere).

    The table gives each output pixel ``o`` its source point ``s(o)`` as the core reads
    it (1/64 px, ``tarmac.models.remap``); a feature at source point ``p`` shows in the
    output where ``s(o) = p``, with ``s`` interpolated bilinearly between pixels. Solved
    by Newton's method from ``guess`` (e.g. ``cv2.undistortPoints`` of the float
    calibration). This follows a point through the fixed-point table exactly, without a
    corner detector in the way.
    """
    x0, dy, fx, fy = unpack_words(table)
    h, w = table.shape
    sx = x0 + fx / ONE
    sy = np.arange(h)[:, None] + dy + fy / ONE
    bad = np.asarray(table) == FILL_WORD
    sx, sy = np.where(bad, np.nan, sx), np.where(bad, np.nan, sy)
    out = np.full((len(points), 2), np.nan)
    for k, (p, o) in enumerate(zip(np.asarray(points, np.float64), np.asarray(guess, np.float64).copy())):
        for _ in range(8):
            i, j = int(np.floor(o[0])), int(np.floor(o[1]))
            if not (0 <= i < w - 1 and 0 <= j < h - 1):
                break
            a, b = o[0] - i, o[1] - j
            cx, cy = sx[j:j + 2, i:i + 2], sy[j:j + 2, i:i + 2]
            wts = np.array([[(1 - a) * (1 - b), a * (1 - b)], [(1 - a) * b, a * b]])
            s = np.array([(wts * cx).sum(), (wts * cy).sum()])
            jac = np.array([[(cx[:, 1] - cx[:, 0]) @ [1 - b, b], (cx[1] - cx[0]) @ [1 - a, a]],
                            [(cy[:, 1] - cy[:, 0]) @ [1 - b, b], (cy[1] - cy[0]) @ [1 - a, a]]])
            if not np.all(np.isfinite(jac)):
                break
            step = np.linalg.solve(jac, s - p)
            o = o - step
            if np.abs(step).max() < 1e-6:
                out[k] = o
                break
    return out


def rectification_figures(rig: StereoRig, left, right, truth_l, truth_r,
                          cal_l: CameraCalibration, cal_r: CameraCalibration, board=(9, 6)):
    """|Δy| (px) of every corner of rendered pairs rectified with a calibration of them.

    Returns three flat arrays:

    * end to end: corners re-detected in the pair rectified by the bit-exact model;
    * chain: the true corners followed through the fixed-point tables
      (:func:`table_positions`: calibration + table, no detector);
    * detector: corners found in the raw images, rectified with the true calibration
      (the detector alone).
    """
    from tarmac.calib.calibrate import find_corners
    from tarmac.calib.quality import match_order, rectified_points, row_alignment
    from tarmac.calib.tables import undistort_table
    from tarmac.models.remap import remap_model

    tl, _ = undistort_table(cal_l, rectify=True)
    tr, _ = undistort_table(cal_r, rectify=True)
    true_l, true_r = rig.rectified()
    end, chain, detector = [], [], []
    for a, b, ta, tb in zip(left, right, truth_l, truth_r):
        d = row_alignment(remap_model(a, tl), remap_model(b, tr), board)
        if d is None:
            raise TarmacError("the board was not found in a rectified rendered pair")
        end.append(d)
        pa = table_positions(tl, ta, rectified_points(ta, cal_l))
        pb = table_positions(tr, tb, rectified_points(tb, cal_r))
        chain.append(pa[:, 1] - pb[:, 1])
        fa, fb = match_order(find_corners(a, board), ta), match_order(find_corners(b, board), tb)
        detector.append(rectified_points(fa, true_l)[:, 1] - rectified_points(fb, true_r)[:, 1])
    return tuple(np.abs(np.concatenate(v)) for v in (end, chain, detector))

