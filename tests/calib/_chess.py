"""Shared helpers for the chessboard tests: the data set, cached calibrations, line fits."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

import numpy as np

from tarmac.calib.calibrate import calibrate_camera, calibrate_stereo, find_corners, read_gray_images

SET = "calib_chessboard_opencv_stereo"
BOARD = (9, 6)
SQUARE_MM = 25.0


def image_paths(folder: Path, side: str) -> list[Path]:
    return sorted((folder / "images").glob(f"{side}*.jpg"))


@lru_cache(maxsize=None)
def _mono(folder: str):
    images, names = read_gray_images(image_paths(Path(folder), "left"))
    cal, rep = calibrate_camera(images, BOARD, SQUARE_MM, names=names)
    return images, names, cal, rep


@lru_cache(maxsize=None)
def _stereo(folder: str):
    left, ln = read_gray_images(image_paths(Path(folder), "left"))
    right, rn = read_gray_images(image_paths(Path(folder), "right"))
    cal_l, cal_r, rep = calibrate_stereo(left, right, BOARD, SQUARE_MM, left_names=ln, right_names=rn)
    return left, right, cal_l, cal_r, rep


def mono_calibration(shared_data):
    """(left images, names, CameraCalibration, report), computed once per session."""
    return _mono(str(shared_data(SET)))


def stereo_calibration(shared_data):
    """(left images, right images, left cal, right cal, report), computed once per session."""
    return _stereo(str(shared_data(SET)))


def straightness(gray: np.ndarray) -> float | None:
    """RMS distance (px) of the board's corners from the best-fit line of their row / column."""
    c = find_corners(gray, BOARD)
    if c is None:
        return None
    grid = c.reshape(BOARD[1], BOARD[0], 2)
    residuals = []
    for lines in (grid, grid.transpose(1, 0, 2)):
        for line in lines:
            q = line - line.mean(axis=0)
            _, _, vt = np.linalg.svd(q)
            residuals.append(q @ vt[1])  # distance along the normal of the total-least-squares line
    return float(np.sqrt(np.mean(np.concatenate(residuals) ** 2)))
