"""Camera calibration files: OpenCV FileStorage YAML, read and written with cv2.

One file describes one camera::

    image_width, image_height       int
    camera_matrix                   3x3 (K, eq. 2.2)
    distortion_coefficients         1xN, N from the model (plumb_bob: k1, k2, p1, p2, k3, the
                                    thesis's 6th-order model, §2.3; rational: 8; fisheye: 4)
    distortion_model                string (optional): plumb_bob (absent), rational or fisheye;
                                    see :mod:`tarmac.calib.lens`
    rectification_matrix            3x3 R (optional, stereo)
    projection_matrix               3x4 P (optional, stereo)
    rms_reprojection_error          float (optional)

These are the node names OpenCV's own calibration samples use, so files interoperate.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import cv2
import numpy as np

from tarmac.calib import lens
from tarmac.errors import TarmacError


@dataclass
class CameraCalibration:
    """Intrinsics (and optional stereo rectification) of one camera."""

    camera_matrix: np.ndarray
    dist_coeffs: np.ndarray
    image_size: tuple[int, int]  # (width, height)
    R: np.ndarray | None = None
    P: np.ndarray | None = None
    rms: float | None = None
    extra: dict = field(default_factory=dict)  # other matrices/scalars kept verbatim
    #: Lens model of ``dist_coeffs`` (:mod:`tarmac.calib.lens`); None: from their count.
    model: str | None = None

    def __post_init__(self):
        self.camera_matrix = np.asarray(self.camera_matrix, dtype=np.float64).reshape(3, 3)
        d = np.asarray(self.dist_coeffs, dtype=np.float64).ravel()
        if self.model is None:
            self.model = lens.guess_model(d.size)
            if self.model == "plumb_bob" and d.size < 5:  # the old files' short forms
                d = np.concatenate([d, np.zeros(5 - d.size)])
        self.model = lens.model_name(self.model)
        self.dist_coeffs = lens.check_coeffs(self.model, d)
        self.image_size = (int(self.image_size[0]), int(self.image_size[1]))
        if self.R is not None:
            self.R = np.asarray(self.R, dtype=np.float64).reshape(3, 3)
        if self.P is not None:
            self.P = np.asarray(self.P, dtype=np.float64).reshape(3, 4)

    @property
    def width(self) -> int:
        return self.image_size[0]

    @property
    def height(self) -> int:
        return self.image_size[1]


def save_calibration(path: str | Path, cal: CameraCalibration) -> None:
    """Write ``cal`` as OpenCV FileStorage YAML."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_WRITE)
    try:
        fs.write("image_width", cal.width)
        fs.write("image_height", cal.height)
        fs.write("camera_matrix", cal.camera_matrix)
        fs.write("distortion_coefficients", cal.dist_coeffs.reshape(1, -1))
        if cal.model != lens.DEFAULT_MODEL:  # absent means plumb_bob: old readers still work
            fs.write("distortion_model", cal.model)
        if cal.R is not None:
            fs.write("rectification_matrix", cal.R)
        if cal.P is not None:
            fs.write("projection_matrix", cal.P)
        if cal.rms is not None:
            fs.write("rms_reprojection_error", float(cal.rms))
        for key, value in cal.extra.items():
            fs.write(key, np.asarray(value, dtype=np.float64) if not np.isscalar(value) else value)
    finally:
        fs.release()


def load_calibration(path: str | Path) -> CameraCalibration:
    """Read a camera file written by :func:`save_calibration` or by OpenCV's samples.

    Raises
    ------
    TarmacError
        If the file is missing, is not FileStorage YAML/XML, or lacks a required node
        or has one of the wrong shape; the message names the file and the node.
    """
    path = Path(path)
    if not path.is_file():
        raise TarmacError(f"calibration file {path} does not exist")
    try:
        fs = cv2.FileStorage(str(path), cv2.FILE_STORAGE_READ)
    except cv2.error as exc:
        raise TarmacError(f"calibration file {path} is not OpenCV FileStorage YAML/XML: {exc.msg.strip()}") from None
    except SystemError as exc:
        # cv2's binding reports some parser failures (e.g. binary garbage) as SystemError
        # wrapping the cv2.error.
        cause = exc.__cause__ or exc.__context__
        why = cause.msg.strip() if isinstance(cause, cv2.error) else "parse error"
        raise TarmacError(f"calibration file {path} is not OpenCV FileStorage YAML/XML: {why}") from None
    if not fs.isOpened():
        raise TarmacError(f"calibration file {path} could not be opened as OpenCV FileStorage")
    try:
        def mat(name, shape, required=True):
            node = fs.getNode(name)
            if node.empty():
                if required:
                    raise TarmacError(f"calibration file {path}: node '{name}' is missing")
                return None
            try:
                m = node.mat()
            except cv2.error:
                m = None
            if m is None:
                raise TarmacError(f"calibration file {path}: node '{name}' is not a matrix")
            m = np.asarray(m, dtype=np.float64)
            if shape is not None and m.size != int(np.prod(shape)):
                raise TarmacError(
                    f"calibration file {path}: node '{name}' has {m.size} values, expected {int(np.prod(shape))}"
                )
            if not np.all(np.isfinite(m)):
                raise TarmacError(f"calibration file {path}: node '{name}' has non-finite values")
            return m.reshape(shape) if shape is not None else m

        def scalar(name, required=True):
            node = fs.getNode(name)
            if node.empty():
                if required:
                    raise TarmacError(f"calibration file {path}: node '{name}' is missing")
                return None
            if not node.isReal() and not node.isInt():
                raise TarmacError(f"calibration file {path}: node '{name}' is not a number")
            return node.real()

        K = mat("camera_matrix", (3, 3))
        dist_node = fs.getNode("distortion_coefficients")
        if dist_node.empty():
            raise TarmacError(f"calibration file {path}: node 'distortion_coefficients' is missing")
        try:
            d = dist_node.mat()
        except cv2.error:
            d = None
        if d is None:
            raise TarmacError(f"calibration file {path}: node 'distortion_coefficients' is not a matrix")
        d = np.asarray(d, dtype=np.float64).ravel()
        if d.size not in (4, 5, 8, 12, 14):
            raise TarmacError(f"calibration file {path}: 'distortion_coefficients' has {d.size} values (expected 4, 5, 8, 12 or 14)")
        model_node = fs.getNode("distortion_model")
        model = None
        if not model_node.empty():
            if not model_node.isString():
                raise TarmacError(f"calibration file {path}: node 'distortion_model' is not a string")
            model = model_node.string()
        try:
            model = lens.model_name(model) if model is not None else None
            if model is not None:
                d = lens.check_coeffs(model, d)
        except TarmacError as exc:
            raise TarmacError(f"calibration file {path}: {exc}") from None
        w = scalar("image_width")
        h = scalar("image_height")
        if not (w >= 1 and h >= 1 and w == int(w) and h == int(h)):
            raise TarmacError(f"calibration file {path}: image_width/image_height must be positive integers (got {w}, {h})")
        if K[0, 0] <= 0 or K[1, 1] <= 0:
            raise TarmacError(f"calibration file {path}: camera_matrix has non-positive focal lengths")
        R = mat("rectification_matrix", (3, 3), required=False)
        P = mat("projection_matrix", (3, 4), required=False)
        rms = scalar("rms_reprojection_error", required=False)
    finally:
        fs.release()
    return CameraCalibration(K, d, (int(w), int(h)), R=R, P=P, rms=rms, model=model)
