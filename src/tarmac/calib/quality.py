"""Measures of correction quality used by the tests and ``bench/remap_quality.py``.

* :func:`bilinear_float` — exact float64 bilinear interpolation (eq. 2.3–2.7 in real
  numbers, border replicated), the reference the core's fixed-point sum approximates;
* :func:`straightness` — how far chessboard corners lie from straight lines (a lens
  with distortion bends them; a correct undistortion straightens them);
* :func:`row_alignment` — vertical offsets of matching chessboard corners in a
  rectified stereo pair (zero for a perfect rectification, §4.6).
"""

from __future__ import annotations

import numpy as np

from tarmac.calib.calibrate import find_corners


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

    The two detections are put in the same corner order first: OpenCV may start a
    view's list at the opposite corner of the board, which shows as the first corner
    lying on opposite sides of the board's centre.
    """
    a, b = find_corners(left, board), find_corners(right, board)
    if a is None or b is None:
        return None
    a, b = a.reshape(-1, 2).astype(np.float64), b.reshape(-1, 2).astype(np.float64)
    if np.dot(a[0] - a.mean(axis=0), b[0] - b.mean(axis=0)) < 0:
        b = b[::-1]
    return a[:, 1] - b[:, 1]
