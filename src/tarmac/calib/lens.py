"""Lens distortion models: one place that knows each model's coefficients and OpenCV calls.

Three models, named as the calibration file's optional ``distortion_model`` entry says them
(absent means ``plumb_bob``, the files written before the entry existed):

``plumb_bob``
    OpenCV's 5-coefficient radial-tangential model ``k1 k2 p1 p2 k3`` (the thesis's
    "6th-order" model, §2.3, eq. 2.5-2.7). Four coefficients are read as ``k3 = 0``.
``rational``
    OpenCV's rational model, 8 coefficients ``k1 k2 p1 p2 k3 k4 k5 k6``: the radial factor
    is ``(1 + k1 r² + k2 r⁴ + k3 r⁶) / (1 + k4 r² + k5 r⁴ + k6 r⁶)``, which follows wide-angle
    lenses further out than a polynomial. OpenCV's 12- and 14-coefficient extensions (thin
    prism, tilt) are read and kept as they are.
``fisheye``
    OpenCV's ``cv2.fisheye`` model (Kannala-Brandt equidistant), 4 coefficients ``k1 … k4``:
    a ray at angle θ from the optical axis lands at radius ``f·θ_d`` with
    ``θ_d = θ (1 + k1 θ² + k2 θ⁴ + k3 θ⁶ + k4 θ⁸)``; it holds fields of view near 180°,
    where any pinhole-based model diverges.

The remap core is indifferent to all of this: it reads a table, and the table is built from
the maps these functions return. :func:`fisheye_from_ocam` converts a published OCamCalib
(Scaramuzza) calibration into the fisheye model by least squares.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import cv2
import numpy as np

from tarmac.errors import TarmacError

#: Model name -> accepted coefficient counts (the first is what calibration writes).
MODELS: dict[str, tuple[int, ...]] = {
    "plumb_bob": (5, 4),
    "rational": (8, 12, 14),
    "fisheye": (4,),
}
#: Other names in use for the same models (ROS camera_info, Kalibr).
ALIASES = {"radtan": "plumb_bob", "rational_polynomial": "rational",
           "equidistant": "fisheye", "kannala_brandt": "fisheye"}
DEFAULT_MODEL = "plumb_bob"


def model_name(name: str | None) -> str:
    """The canonical model name of ``name`` (``None`` -> the default)."""
    if name is None or name == "":
        return DEFAULT_MODEL
    key = str(name).strip().lower()
    key = ALIASES.get(key, key)
    if key not in MODELS:
        known = ", ".join(list(MODELS) + list(ALIASES))
        raise TarmacError(f"unknown distortion model {name!r} (known: {known})")
    return key


def guess_model(n_coeffs: int) -> str:
    """The model a file without ``distortion_model`` means by its coefficient count."""
    return "rational" if n_coeffs in (8, 12, 14) else DEFAULT_MODEL


def check_coeffs(model: str, coeffs) -> np.ndarray:
    """Coefficients of ``model`` as float64, padded where OpenCV pads (4 -> 5 for plumb_bob)."""
    d = np.asarray(coeffs, dtype=np.float64).ravel()
    counts = MODELS[model_name(model)]
    if d.size not in counts:
        want = " or ".join(str(c) for c in counts)
        raise TarmacError(f"the {model} distortion model has {want} coefficients (got {d.size})")
    if not np.all(np.isfinite(d)):
        raise TarmacError("distortion coefficients must be finite")
    if model == "plumb_bob" and d.size == 4:
        d = np.concatenate([d, [0.0]])
    return d


def undistort_rectify_map(K, D, model: str, R, P, size: tuple[int, int]):
    """Float32 source maps ``(map_x, map_y)`` as ``cv2.initUndistortRectifyMap`` gives them."""
    K = np.asarray(K, dtype=np.float64)
    R = np.eye(3) if R is None else np.asarray(R, dtype=np.float64)
    P = np.asarray(P, dtype=np.float64)
    if model == "fisheye":
        return cv2.fisheye.initUndistortRectifyMap(K, np.asarray(D, np.float64).reshape(4, 1), R,
                                                   P, tuple(size), cv2.CV_32FC1)
    return cv2.initUndistortRectifyMap(K, D, R, P, tuple(size), cv2.CV_32FC1)


def optimal_new_camera(K, D, model: str, size: tuple[int, int], alpha: float) -> np.ndarray:
    """A new camera matrix for the undistorted view: ``alpha`` 0 keeps only valid pixels,
    1 keeps every source pixel (for fisheye: ``balance`` of
    ``cv2.fisheye.estimateNewCameraMatrixForUndistortRectify``)."""
    if model == "fisheye":
        return cv2.fisheye.estimateNewCameraMatrixForUndistortRectify(
            np.asarray(K, np.float64), np.asarray(D, np.float64).reshape(4, 1), tuple(size),
            np.eye(3), balance=float(alpha))
    newK, _ = cv2.getOptimalNewCameraMatrix(K, D, tuple(size), float(alpha), tuple(size))
    return newK


def project_points(points, rvec, tvec, K, D, model: str) -> np.ndarray:
    """Pixel positions (N x 2) of 3-D points through the lens model."""
    pts = np.asarray(points, dtype=np.float64).reshape(-1, 1, 3)
    if model == "fisheye":
        out, _ = cv2.fisheye.projectPoints(pts, np.ascontiguousarray(rvec, np.float64).reshape(3, 1),
                                           np.ascontiguousarray(tvec, np.float64).reshape(3, 1),
                                           np.asarray(K, np.float64),
                                           np.asarray(D, np.float64).reshape(4, 1))
    else:
        out, _ = cv2.projectPoints(pts, rvec, tvec, K, D)
    return out.reshape(-1, 2)


# --------------------------------------------------------------------------- OCamCalib


@dataclass(frozen=True)
class OcamModel:
    """Scaramuzza's omnidirectional model as OCamCalib's ``calib_results.txt`` gives it."""

    ss: np.ndarray  # direct polynomial a0, a1, ... (pixel radius -> z)
    invpol: np.ndarray  # inverse polynomial (angle -> radius), unused here
    center_row: float
    center_col: float
    c: float
    d: float
    e: float
    size: tuple[int, int]  # (width, height)

    def rays(self, col: np.ndarray, row: np.ndarray) -> np.ndarray:
        """Unit rays (N x 3, OpenCV camera frame: x right, y down, z forward) of pixels."""
        det = self.c - self.d * self.e
        dr, dc = np.asarray(row, np.float64) - self.center_row, np.asarray(col, np.float64) - self.center_col
        xp = (dr - self.d * dc) / det  # along rows
        yp = (-self.e * dr + self.c * dc) / det  # along columns
        rho = np.hypot(xp, yp)
        zp = np.polyval(self.ss[::-1], rho)
        v = np.stack([yp, xp, -zp], axis=-1)  # OCam's z points out of the lens, backwards
        return v / np.linalg.norm(v, axis=-1, keepdims=True)


def load_ocamcalib(path: str | Path) -> OcamModel:
    """Read an OCamCalib ``calib_results.txt`` (comment lines start with ``#``)."""
    path = Path(path)
    if not path.is_file():
        raise TarmacError(f"OCamCalib file {path} does not exist")
    rows = [ln.split() for ln in path.read_text(errors="replace").splitlines()
            if ln.strip() and not ln.lstrip().startswith("#")]
    try:
        ss = np.array(rows[0][1:1 + int(rows[0][0])], dtype=np.float64)
        inv = np.array(rows[1][1:1 + int(rows[1][0])], dtype=np.float64)
        cr, cc = (float(x) for x in rows[2][:2])
        c, d, e = (float(x) for x in rows[3][:3])
        h, w = (int(x) for x in rows[4][:2])
    except (IndexError, ValueError) as exc:
        raise TarmacError(f"OCamCalib file {path} is not in calib_results.txt form ({exc})") from None
    if ss.size < 2 or w < 1 or h < 1 or abs(c - d * e) < 1e-12:
        raise TarmacError(f"OCamCalib file {path} has an unusable model")
    return OcamModel(ss, inv, cr, cc, c, d, e, (w, h))


def fisheye_from_ocam(ocam: OcamModel, max_angle_deg: float = 85.0, samples: int = 400):
    """Fit OpenCV's fisheye model to an OCamCalib model along the radius.

    The fisheye model's radius ``r = f θ + f k1 θ³ + f k2 θ⁵ + f k3 θ⁷ + f k4 θ⁹`` is linear in
    ``(f, f k1, …, f k4)``, so a least-squares fit over radii up to ``max_angle_deg`` from the
    axis gives it directly; the centre is OCamCalib's and ``fx = fy`` (OCamCalib's affine part
    is taken as the identity, which the published files have).

    Returns
    -------
    K : (3, 3), D : (4,), max_err_px : float
        The largest disagreement, in pixels, between the two models over the fitted radii.
    """
    if abs(ocam.c - 1.0) > 1e-6 or abs(ocam.d) > 1e-6 or abs(ocam.e) > 1e-6:
        raise TarmacError("fisheye_from_ocam needs OCamCalib's affine part to be the identity")
    w, h = ocam.size
    r_max = np.hypot(max(ocam.center_col, w - ocam.center_col), max(ocam.center_row, h - ocam.center_row))
    rho = np.linspace(0.0, r_max, samples)
    rays = ocam.rays(ocam.center_col + rho, np.full_like(rho, ocam.center_row))
    theta = np.arctan2(np.hypot(rays[:, 0], rays[:, 1]), rays[:, 2])
    keep = theta <= np.radians(max_angle_deg)
    th, r = theta[keep], rho[keep]
    A = np.stack([th, th ** 3, th ** 5, th ** 7, th ** 9], axis=1)
    coef, *_ = np.linalg.lstsq(A, r, rcond=None)
    f = float(coef[0])
    K = np.array([[f, 0.0, ocam.center_col], [0.0, f, ocam.center_row], [0.0, 0.0, 1.0]])
    D = coef[1:] / f
    err = float(np.max(np.abs(A @ coef - r)))
    return K, D, err
