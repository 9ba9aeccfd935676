"""Shared helpers for the chessboard tests: the data set and cached calibrations."""

from __future__ import annotations

from functools import lru_cache
from pathlib import Path

from tarmac.calib.calibrate import calibrate_camera, calibrate_stereo, read_gray_images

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
    """(left images, names, CameraCalibration, report), computed once per session.

    Callers must not modify the returned objects (they are shared)."""
    return _mono(str(shared_data(SET)))


def stereo_calibration(shared_data):
    """(left images, right images, left cal, right cal, report), computed once per session.

    Callers must not modify the returned objects (they are shared)."""
    return _stereo(str(shared_data(SET)))
