"""Measures of correction quality used by the tests and ``bench/remap_quality.py``.

* :func:`bilinear_float` — exact float64 bilinear interpolation (eq. 2.3–2.7 in real
  numbers, border replicated), the reference the core's fixed-point sum approximates;
* :func:`straightness` — how far chessboard corners lie from straight lines (a lens
  with distortion bends them; a correct undistortion straightens them);
* :func:`row_alignment` — vertical offsets of matching chessboard corners in a
  rectified stereo pair (zero for a perfect rectification, §4.6);
* :func:`rectified_points` — points of a raw image moved through a calibration's
  rectification (no remap, no re-detection);
* :func:`match_order` — one detection's corners put in another's order.
"""

from __future__ import annotations

import cv2
import numpy as np

from tarmac.calib.calibrate import find_corners
from tarmac.calib.camfile import CameraCalibration


def match_order(points: np.ndarray, reference: np.ndarray) -> np.ndarray:
    """``points`` (N×2) in the corner order of ``reference`` (N×2), as float64.

    OpenCV may start a view's corner list at the opposite corner of the board; that
    shows as the first corners lying on opposite sides of their boards' centres.
    """
    p = np.asarray(points, np.float64).reshape(-1, 2)
    r = np.asarray(reference, np.float64).reshape(-1, 2)
    return p[::-1] if np.dot(p[0] - p.mean(axis=0), r[0] - r.mean(axis=0)) < 0 else p


def rectified_points(points: np.ndarray, cal: CameraCalibration) -> np.ndarray:
    """Pixel points (N×2) of the raw image where the rectified image shows them
    (``cv2.undistortPoints`` with the calibration's R and P)."""
    p = np.asarray(points, np.float64).reshape(-1, 1, 2)
    return cv2.undistortPoints(p, cal.camera_matrix, cal.dist_coeffs, R=cal.R, P=cal.P).reshape(-1, 2)


def bilinear_float(img: np.ndarray, map_x: np.ndarray, map_y: np.ndarray) -> np.ndarray:
    """Float64 bilinear sample of ``img`` (H×W or H×W×C) at the maps' points.

    Points are clamped to the frame, which equals replicating the border.
    """
    h, w = img.shape[:2]
    x = np.clip(np.asarray(map_x, np.float64), 0, w - 1)
    y = np.clip(np.asarray(map_y, np.float64), 0, h - 1)
    x0 = np.minimum(np.floor(x).astype(np.intp), max(w - 2, 0))
    y0 = np.minimum(np.floor(y).astype(np.intp), max(h - 2, 0))
    x1 = np.minimum(x0 + 1, w - 1)
    y1 = np.minimum(y0 + 1, h - 1)
    fx, fy = x - x0, y - y0
    if img.ndim == 3:
        fx, fy = fx[..., None], fy[..., None]
    f = img.astype(np.float64)
    return (f[y0, x0] * (1 - fx) * (1 - fy) + f[y1, x0] * (1 - fx) * fy
            + f[y0, x1] * fx * (1 - fy) + f[y1, x1] * fx * fy)


def straightness(gray: np.ndarray, board: tuple[int, int]) -> float | None:
    """RMS distance (px) of the board's inner corners from the total-least-squares line
    through each board row and each board column; None if the board is not found."""
    c = find_corners(gray, board)
    if c is None:
        return None
    grid = c.reshape(board[1], board[0], 2).astype(np.float64)
    residuals = []
    for lines in (grid, grid.transpose(1, 0, 2)):
        for line in lines:
            q = line - line.mean(axis=0)
            _, _, vt = np.linalg.svd(q)
            residuals.append(q @ vt[1])  # signed distance along the line's normal
    return float(np.sqrt(np.mean(np.concatenate(residuals) ** 2)))


def row_alignment(left: np.ndarray, right: np.ndarray, board: tuple[int, int]) -> np.ndarray | None:
    """``y_left − y_right`` (px) of each matching inner corner; None if a board is missing.

    The two detections are put in the same corner order first (:func:`match_order`).
    """
    a, b = find_corners(left, board), find_corners(right, board)
    if a is None or b is None:
        return None
    a = np.asarray(a, np.float64).reshape(-1, 2)
    b = match_order(b, a)
    return a[:, 1] - b[:, 1]
