"""Chessboard calibration of one camera or a stereo pair (OpenCV), as the thesis's §2.3 / §4.6.

The lens model is OpenCV's 5-coefficient one (k1, k2, p1, p2, k3), which is the
thesis's "6th-order" radial + tangential model (§2.3). Board size is given as the
number of *inner* corners (cols × rows), the square size in millimetres, so the
translation vectors and the stereo baseline come out in millimetres.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from tarmac.calib import lens
from tarmac.calib.camfile import CameraCalibration
from tarmac.images import decode_image
from tarmac.errors import TarmacError

#: Fewest boards accepted for a calibration. Zhang's method needs 3 views for the 5
#: intrinsics plus distortion to be determined at all; fewer gives a meaningless fit.
MIN_BOARDS = 3

_SUBPIX_CRITERIA = (cv2.TERM_CRITERIA_EPS + cv2.TERM_CRITERIA_MAX_ITER, 30, 1e-3)


@dataclass
class CalibrationReport:
    """What a calibration found, per image and overall."""

    rms: float
    names: list[str]  # every image given, in order
    found: list[bool]  # board found in that image
    per_image_rms: dict[str, float]  # reprojection RMS (px) of each image used
    image_size: tuple[int, int]
    extra: dict = field(default_factory=dict)

    @property
    def not_found(self) -> list[str]:
        return [n for n, f in zip(self.names, self.found) if not f]

    @property
    def n_used(self) -> int:
        return sum(self.found)


def parse_board(text: str) -> tuple[int, int]:
    """Parse ``COLSxROWS`` (inner corners), e.g. ``9x6``."""
    parts = str(text).lower().replace("×", "x").split("x")
    try:
        cols, rows = (int(p) for p in parts)
    except ValueError:
        raise TarmacError(f"board must be COLSxROWS inner corners, e.g. 9x6 (got '{text}')") from None
    if cols < 2 or rows < 2:
        raise TarmacError(f"board needs at least 2x2 inner corners (got {cols}x{rows})")
    return cols, rows


def read_gray_images(paths) -> tuple[list[np.ndarray], list[str]]:
    """Read images as 8-bit grayscale; a missing or unreadable file is a TarmacError."""
    images, names = [], []
    for p in paths:
        p = Path(p)
        images.append(decode_image(p, cv2.IMREAD_GRAYSCALE))
        names.append(str(p))
    return images, names


def board_points(board: tuple[int, int], square: float) -> np.ndarray:
    """The board's inner corners in its own plane (z = 0), in the order OpenCV finds them."""
    cols, rows = board
    obj = np.zeros((rows * cols, 3), np.float32)
    obj[:, :2] = np.mgrid[0:cols, 0:rows].T.reshape(-1, 2) * float(square)
    return obj


def find_corners(gray: np.ndarray, board: tuple[int, int]) -> np.ndarray | None:
    """Inner corners (N×1×2 float32, sub-pixel) of the chessboard, or None if not found."""
    if gray.ndim == 3:
        gray = cv2.cvtColor(gray, cv2.COLOR_BGR2GRAY)
    flags = cv2.CALIB_CB_ADAPTIVE_THRESH | cv2.CALIB_CB_NORMALIZE_IMAGE
    ok, corners = cv2.findChessboardCorners(gray, board, flags=flags)
    if not ok:
        return None
    half = subpix_half_window(corners, board)
    cv2.cornerSubPix(gray, corners, (half, half), (-1, -1), _SUBPIX_CRITERIA)
    return corners


def subpix_half_window(corners: np.ndarray, board: tuple[int, int]) -> int:
    """Half size (px) of the ``cornerSubPix`` window for a board seen with these corners.

    ``cornerSubPix`` takes every gradient in the window as evidence for the corner, so
    the window must hold only the four squares around it. The outermost squares of a
    printed board are often cut short: in OpenCV's stereo set (view right05) the board's
    edge lies less than half a square beyond the outer inner corners, and a window of
    half 0.4 × the spacing along the board's rows (11 px there) reached that edge and
    pulled three corners off by 2.1, 2.6 and 3.8 px.
    A third of the smallest spacing between neighbouring corners, measured along both
    board directions (a tilted board is foreshortened along one of them), keeps the
    window clear of such an edge with room for the edge's blur; between 2 px (the least
    that still averages a few gradients) and OpenCV's customary 11.
    """
    grid = corners.reshape(board[1], board[0], 2).astype(np.float64)
    d = min(np.linalg.norm(np.diff(grid, axis=1), axis=2).min(), np.linalg.norm(np.diff(grid, axis=0), axis=2).min())
    return int(max(2, min(11, d / 3.0)))


def _check_sizes(images, names, what="image"):
    if not images:
        raise TarmacError(f"no {what}s given")
    sizes = {(im.shape[1], im.shape[0]) for im in images}
    if len(sizes) > 1:
        first = (images[0].shape[1], images[0].shape[0])
        for im, n in zip(images, names):
            if (im.shape[1], im.shape[0]) != first:
                raise TarmacError(
                    f"{what}s have different sizes: {names[0]} is {first[0]}x{first[1]}, "
                    f"{n} is {im.shape[1]}x{im.shape[0]}"
                )
    return (images[0].shape[1], images[0].shape[0])


def detect_all(images, names, board, progress=False, desc="corners"):
    """Corners of every image (None where the board was not found)."""
    it = zip(images, names)
    if progress:
        from tqdm import tqdm

        it = tqdm(list(it), desc=desc, unit="img", leave=False)
    return [find_corners(im, board) for im, _ in it]


def _per_view_rms(obj, img_pts, K, D, rvecs, tvecs, model="plumb_bob"):
    errs = []
    for o, p, r, t in zip(obj, img_pts, rvecs, tvecs):
        proj = lens.project_points(o, r, t, K, D, model)
        errs.append(float(np.sqrt(np.mean(np.sum((proj.reshape(-1, 2) - p.reshape(-1, 2)) ** 2, axis=1)))))
    return errs


def calibrate_camera(
    images: list[np.ndarray],
    board: tuple[int, int] = (9, 6),
    square: float = 25.0,
    *,
    names: list[str] | None = None,
    progress: bool = False,
    corners: list | None = None,
    model: str = "plumb_bob",
) -> tuple[CameraCalibration, CalibrationReport]:
    """Calibrate one camera from chessboard views.

    Parameters
    ----------
    images : list of np.ndarray
        8-bit views (grayscale or BGR), all the same size.
    board : (cols, rows)
        Inner corners per row and per column.
    square : float
        Square side in millimetres.
    names : list of str, optional
        Labels for the report (default ``image0``, ``image1`` …).
    progress : bool
        Show a tqdm bar during corner detection.
    corners : list, optional
        Pre-detected corners (as :func:`detect_all` returns), to skip detection.
    model : str
        Lens model (:mod:`tarmac.calib.lens`): ``plumb_bob`` (``cv2.calibrateCamera``),
        ``rational`` (``CALIB_RATIONAL_MODEL``) or ``fisheye`` (``cv2.fisheye.calibrate``
        with the extrinsics recomputed at each step and no skew).

    Returns
    -------
    (CameraCalibration, CalibrationReport)

    Raises
    ------
    TarmacError
        No images, mixed sizes, or fewer than :data:`MIN_BOARDS` boards found.
    """
    names = list(names) if names is not None else [f"image{i}" for i in range(len(images))]
    size = _check_sizes(images, names)
    if corners is None:
        corners = detect_all(images, names, board, progress)
    found = [c is not None for c in corners]
    if sum(found) < MIN_BOARDS:
        raise TarmacError(
            f"a {board[0]}x{board[1]} board was found in {sum(found)} of {len(images)} images; "
            f"at least {MIN_BOARDS} are needed"
        )
    objp = board_points(board, square)
    obj = [objp for f in found if f]
    pts = [c for c in corners if c is not None]
    model = lens.model_name(model)
    try:
        if model == "fisheye":
            flags = cv2.fisheye.CALIB_RECOMPUTE_EXTRINSIC | cv2.fisheye.CALIB_FIX_SKEW
            rms, K, D, rvecs, tvecs = cv2.fisheye.calibrate(
                [o.reshape(-1, 1, 3).astype(np.float64) for o in obj],
                [p.reshape(-1, 1, 2).astype(np.float64) for p in pts], size, None, None,
                flags=flags, criteria=_FISHEYE_CRITERIA)
            D = D.ravel()[:4]
        else:
            flags = cv2.CALIB_RATIONAL_MODEL if model == "rational" else 0
            rms, K, D, rvecs, tvecs = cv2.calibrateCamera(obj, pts, size, None, None, flags=flags)
            D = D.ravel()[:lens.MODELS[model][0]]
    except cv2.error as exc:
        raise TarmacError(f"the {model} calibration did not converge: {exc.msg.strip()}") from None
    used = [n for n, f in zip(names, found) if f]
    per = dict(zip(used, _per_view_rms(obj, pts, K, D, rvecs, tvecs, model)))
    cal = CameraCalibration(K, D, size, rms=float(rms), model=model)
    report = CalibrationReport(float(rms), names, found, per, size)
    return cal, report


#: A stereo pair whose per-view reprojection RMS (either camera) exceeds both this multiple
#: of the median over all views and :data:`OUTLIER_VIEW_MIN_PX` is dropped, and the rig
#: calibrated again without it. Views of a sound set scatter up to about 1.7× the median
#: (OpenCV's stereo set: 0.16 … 0.30 px around 0.18 px); a view far beyond has corners that
#: are not where the board put them (a mis-refined corner, motion blur, a pair not taken at
#: the same instant), and one such view tilts R and T for all the others. Right05 of the
#: OpenCV set, refined with a window reaching the board's edge, stood at 0.65 px (3.3×).
OUTLIER_VIEW_FACTOR = 2.5

#: The absolute floor of the outlier test (px): with very clean corners (the synthetic rig,
#: median 0.035 px) views scatter by a larger factor (up to 2.6×), and a view at 0.1 px is
#: no outlier. The floor keeps the test to views that are poor in absolute terms too:
#: 0.3 px is the top of what the OpenCV set's sound views show (0.16 … 0.30 px).
OUTLIER_VIEW_MIN_PX = 0.3

_FISHEYE_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 200, 1e-10)
_STEREO_CRITERIA = (cv2.TERM_CRITERIA_COUNT + cv2.TERM_CRITERIA_EPS, 100, 1e-6)


def _stereo_fit(objp, cl, cr, pairs, cal_l, cal_r, size):
    """Joint refinement of both cameras' intrinsics and the extrinsics R, T on ``pairs``."""
    res = cv2.stereoCalibrateExtended(
        [objp] * len(pairs),
        [cl[i] for i in pairs],
        [cr[i] for i in pairs],
        cal_l.camera_matrix.copy(),
        cal_l.dist_coeffs.reshape(1, -1).copy(),
        cal_r.camera_matrix.copy(),
        cal_r.dist_coeffs.reshape(1, -1).copy(),
        size,
        None,
        None,
        flags=cv2.CALIB_USE_INTRINSIC_GUESS,
        criteria=_STEREO_CRITERIA,
    )
    srms, K1, D1, K2, D2, R, T, E, F = res[:9]
    per_view = np.asarray(res[-1], np.float64).reshape(len(pairs), 2)
    return float(srms), K1, D1.ravel()[:5], K2, D2.ravel()[:5], R, T, E, F, per_view


def calibrate_stereo(
    left: list[np.ndarray],
    right: list[np.ndarray],
    board: tuple[int, int] = (9, 6),
    square: float = 25.0,
    *,
    left_names: list[str] | None = None,
    right_names: list[str] | None = None,
    alpha: float = 0.0,
    progress: bool = False,
    reject_outliers: bool = True,
) -> tuple[CameraCalibration, CameraCalibration, dict]:
    """Calibrate a stereo pair and compute its rectification (§4.6).

    Each camera is first calibrated alone (:func:`calibrate_camera`, every view where
    its board was found); then ``cv2.stereoCalibrate`` refines both cameras' intrinsics
    together with the rotation R and translation T (mm) of the right camera relative to
    the left (``CALIB_USE_INTRINSIC_GUESS``: one least-squares fit of all parameters to
    all corners of the pairs, rather than R, T fitted to intrinsics each camera guessed
    alone). A pair whose per-view RMS in either camera exceeds
    :data:`OUTLIER_VIEW_FACTOR` × the median and :data:`OUTLIER_VIEW_MIN_PX` is then
    dropped (``reject_outliers``) and
    the whole calibration, single-camera fits included, is done again without it, once.
    ``cv2.stereoRectify`` (``CALIB_ZERO_DISPARITY``, ``alpha``: 0 keeps only valid
    pixels, 1 keeps all source pixels) finally gives each camera's rectification R1/R2
    and projection P1/P2.

    The calibrations hold the jointly refined intrinsics, and as ``rms`` each camera's
    RMS reprojection error in the stereo fit. The left calibration's ``extra`` holds
    ``stereo_R``, ``stereo_T``, ``stereo_E``, ``stereo_F``, ``disparity_to_depth_Q`` and
    ``stereo_rms_reprojection_error``.

    Returns
    -------
    (left CameraCalibration, right CameraCalibration, report dict)
        The report has ``left`` and ``right`` (:class:`CalibrationReport` of the
        single-camera fits the stereo fit started from), ``pairs`` (pairs used: board
        found in both views and not dropped), ``per_pair_rms`` ((left, right) px of each
        pair used), ``dropped`` (list of ``(left name, right name, left px, right px)``:
        the pairs rejected as outliers, with their RMS in the first fit), ``stereo_rms``,
        ``baseline_mm``.
    """
    if len(left) != len(right):
        raise TarmacError(f"stereo needs as many left images as right ones (got {len(left)} and {len(right)})")
    left_names = list(left_names) if left_names is not None else [f"left{i}" for i in range(len(left))]
    right_names = list(right_names) if right_names is not None else [f"right{i}" for i in range(len(right))]
    size_l = _check_sizes(left, left_names, "left image")
    size_r = _check_sizes(right, right_names, "right image")
    if size_l != size_r:
        raise TarmacError(f"left images are {size_l[0]}x{size_l[1]} but right images are {size_r[0]}x{size_r[1]}")
    cl = detect_all(left, left_names, board, progress, "left corners")
    cr = detect_all(right, right_names, board, progress, "right corners")
    both = [i for i in range(len(left)) if cl[i] is not None and cr[i] is not None]
    if len(both) < MIN_BOARDS:
        raise TarmacError(f"the board was found in both views of only {len(both)} pairs; at least {MIN_BOARDS} are needed")
    objp = board_points(board, square)
    dropped_idx: list[int] = []
    dropped: list[tuple[str, str, float, float]] = []
    for _ in range(2):  # the first fit, and at most one more without the outliers
        keep_l = [c if i not in dropped_idx else None for i, c in enumerate(cl)]
        keep_r = [c if i not in dropped_idx else None for i, c in enumerate(cr)]
        cal_l, rep_l = calibrate_camera(left, board, square, names=left_names, corners=keep_l)
        cal_r, rep_r = calibrate_camera(right, board, square, names=right_names, corners=keep_r)
        pairs = [i for i in both if i not in dropped_idx]
        srms, K1, D1, K2, D2, R, T, E, F, per_view = _stereo_fit(objp, cl, cr, pairs, cal_l, cal_r, size_l)
        if dropped_idx or not reject_outliers:
            break
        limit = max(OUTLIER_VIEW_FACTOR * float(np.median(per_view)), OUTLIER_VIEW_MIN_PX)
        bad = [k for k in range(len(pairs)) if per_view[k].max() > limit]
        if not bad or len(pairs) - len(bad) < MIN_BOARDS:
            break
        dropped_idx = [pairs[k] for k in bad]
        dropped = [(left_names[pairs[k]], right_names[pairs[k]], float(per_view[k, 0]), float(per_view[k, 1]))
                   for k in bad]
    cal_l.camera_matrix, cal_l.dist_coeffs = K1, D1
    cal_r.camera_matrix, cal_r.dist_coeffs = K2, D2
    cal_l.rms = float(np.sqrt(np.mean(per_view[:, 0] ** 2)))
    cal_r.rms = float(np.sqrt(np.mean(per_view[:, 1] ** 2)))
    R1, R2, P1, P2, Q, _, _ = cv2.stereoRectify(
        K1, D1, K2, D2, size_l, R, T, flags=cv2.CALIB_ZERO_DISPARITY, alpha=float(alpha),
    )
    cal_l.R, cal_l.P = R1, P1
    cal_r.R, cal_r.P = R2, P2
    cal_l.extra = {
        "stereo_R": R,
        "stereo_T": T.reshape(3, 1),
        "stereo_E": E,
        "stereo_F": F,
        "disparity_to_depth_Q": Q,
        "stereo_rms_reprojection_error": float(srms),
    }
    report = {
        "left": rep_l,
        "right": rep_r,
        "pairs": [(left_names[i], right_names[i]) for i in pairs],
        "per_pair_rms": {(left_names[i], right_names[i]): (float(a), float(b)) for i, (a, b) in zip(pairs, per_view)},
        "dropped": dropped,
        "stereo_rms": float(srms),
        "baseline_mm": float(np.linalg.norm(T)),
    }
    return cal_l, cal_r, report
