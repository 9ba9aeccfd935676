"""Coefficient tables for ``tarmac_remap`` from camera calibrations (§4.2.1, §4.6).

A table is a uint32 H×W array of coefficient words (``tarmac.models.remap``), one per
output pixel in raster order — what the core reads from memory. It is saved as ``.npy``
and, for simulation and FPGA memory initialisation, as a ``.hex`` text file with one
8-digit hexadecimal word per line in raster order (``$readmemh``).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tarmac.calib import lens
from tarmac.calib.camfile import CameraCalibration
from tarmac.errors import TarmacError
from tarmac.models.remap import encode_maps

NEW_CAMERA_CHOICES = ("same", "optimal")


def new_camera_matrix(cal: CameraCalibration, new_camera: str = "same", alpha: float = 0.0) -> np.ndarray:
    """The output image's camera matrix.

    ``same`` keeps the input's K (what ``cv2.undistort`` does); ``optimal`` is
    ``cv2.getOptimalNewCameraMatrix`` with ``alpha`` (0: only valid pixels, stretched to
    fill the frame; 1: every source pixel kept, black corners).
    """
    if new_camera == "same":
        return cal.camera_matrix.copy()
    if new_camera == "optimal":
        if not 0.0 <= alpha <= 1.0:
            raise TarmacError(f"--alpha must be between 0 and 1 (got {alpha})")
        return lens.optimal_new_camera(cal.camera_matrix, cal.dist_coeffs, cal.model, cal.image_size, alpha)
    raise TarmacError(f"new camera must be one of {', '.join(NEW_CAMERA_CHOICES)} (got '{new_camera}')")


def undistort_maps(cal: CameraCalibration, *, rectify: bool = False, new_camera: str = "same", alpha: float = 0.0):
    """Float source maps ``(map_x, map_y)`` (float32 H×W, as ``cv2.remap`` takes them).

    With ``rectify`` the calibration's rectification R and projection P are used (a
    stereo file from ``tarmac calibrate --stereo``) and ``new_camera`` is ignored.
    """
    if rectify:
        if cal.R is None or cal.P is None:
            raise TarmacError(
                "rectification needs 'rectification_matrix' and 'projection_matrix' in the calibration file "
                "(write them with tarmac calibrate --stereo)"
            )
        R, newK = cal.R, cal.P
    else:
        R, newK = None, new_camera_matrix(cal, new_camera, alpha)
    return lens.undistort_rectify_map(cal.camera_matrix, cal.dist_coeffs, cal.model, R, newK, cal.image_size)


def undistort_table(
    cal: CameraCalibration,
    *,
    rectify: bool = False,
    new_camera: str = "same",
    alpha: float = 0.0,
    n_lines: int = 256,
    allow_reach_fill: bool = False,
):
    """Coefficient table that undistorts (and optionally rectifies) images of ``cal``.

    Returns
    -------
    table : np.ndarray
        uint32 H×W coefficient words.
    stats : dict
        As :func:`tarmac.models.remap.encode_maps` returns, plus ``fill_fraction``.

    Raises
    ------
    TarmacError
        When some source rows are beyond the reach of a core with ``n_lines`` lines
        (unless ``allow_reach_fill``: those pixels are then written as fill), or the
        image is wider than the word format allows.
    """
    map_x, map_y = undistort_maps(cal, rectify=rectify, new_camera=new_camera, alpha=alpha)
    try:
        table, stats = encode_maps(map_x, map_y, n_lines=n_lines, fill_beyond_reach=allow_reach_fill)
    except ValueError as exc:
        raise TarmacError(str(exc)) from None
    if stats["beyond_reach"] and not allow_reach_fill:
        raise TarmacError(
            f"{stats['beyond_reach']} pixels need source rows beyond the reach of a {n_lines}-line core "
            f"(dy {stats['dy_min']} … {stats['dy_max']}, reach −{stats['reach_up']} … +{stats['reach_down']}); "
            "use more lines (--n-lines) or --allow-reach-fill to write them as fill"
        )
    if stats["beyond_format"] and not allow_reach_fill:
        raise TarmacError(
            f"{stats['beyond_format']} pixels need source rows more than 255 rows away (dy {stats['dy_min']} … "
            f"{stats['dy_max']}), which the coefficient word cannot encode; use --allow-reach-fill to write them as fill"
        )
    stats["fill_fraction"] = stats["filled"] / stats["pixels"]
    return table, stats


def sinusoid_maps(width: int, height: int, amplitude: float = 6.0, period: float = 80.0):
    """Float maps of the sinusoidal test warp of the thesis (§5.1, Fig. 5.4).

    ``xs = x + a·sin(2π·y/period)``, ``ys = y + a·sin(2π·x/period)``: every row is bent
    up and down by up to ``amplitude`` rows, which exercises the line buffer's reach in
    both directions and every fractional phase (a table only, no camera).
    """
    yy, xx = np.mgrid[0:height, 0:width].astype(np.float64)
    map_x = xx + amplitude * np.sin(2 * np.pi * yy / period)
    map_y = yy + amplitude * np.sin(2 * np.pi * xx / period)
    return map_x.astype(np.float32), map_y.astype(np.float32)


def save_table(path: str | Path, table: np.ndarray) -> None:
    """Save a table as ``.npy`` (uint32 H×W)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.save(path, np.ascontiguousarray(table, dtype=np.uint32))


def load_table(path: str | Path) -> np.ndarray:
    """Load a ``.npy`` table, checking it is a 2-D array of 32-bit words."""
    path = Path(path)
    if not path.is_file():
        raise TarmacError(f"table file {path} does not exist")
    try:
        t = np.load(path, allow_pickle=False)
    except (ValueError, OSError) as exc:
        raise TarmacError(f"table file {path} is not a NumPy .npy file: {exc}") from None
    if t.ndim != 2 or t.dtype != np.uint32:
        raise TarmacError(f"table file {path} must hold a uint32 H×W array (got {t.dtype} {t.shape})")
    return t


def write_hex(path: str | Path, table: np.ndarray) -> None:
    """Write one 8-digit lowercase hex word per line, raster order (for ``$readmemh``)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    words = np.ascontiguousarray(table, dtype=np.uint32).ravel()
    with open(path, "w", encoding="ascii") as f:
        f.write("\n".join(f"{int(w):08x}" for w in words.tolist()))
        f.write("\n")


def read_hex(path: str | Path, shape: tuple[int, int]) -> np.ndarray:
    """Read a file written by :func:`write_hex` back into a uint32 array of ``shape``."""
    path = Path(path)
    if not path.is_file():
        raise TarmacError(f"hex file {path} does not exist")
    text = path.read_text(encoding="ascii").split()
    n = int(np.prod(shape))
    if len(text) != n:
        raise TarmacError(f"hex file {path} has {len(text)} words, expected {n} for {shape[1]}x{shape[0]}")
    try:
        vals = np.array([int(t, 16) for t in text], dtype=np.uint64)
    except ValueError as exc:
        raise TarmacError(f"hex file {path}: {exc}") from None
    if vals.size and vals.max() > 0xFFFFFFFF:
        raise TarmacError(f"hex file {path} has a word wider than 32 bits")
    return vals.astype(np.uint32).reshape(shape)
