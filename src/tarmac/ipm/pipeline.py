"""Mono and stereo IPM on a sequence, every pixel step through a core's stage (model or RTL).

Everything happens on one ground grid (a :class:`~tarmac.geometry.homography.BirdsEye` view
in the *current* vehicle frame), so both IPM variants end with the same difference:

* **mono** (eq. 4.1, Fig. 5.13): the previous frame's bird's-eye view, warped by the
  ego-motion homography of the ground plane, against the current bird's-eye view. Between
  two bird's-eye grids the ground moves rigidly: ``H = A⁻¹ M⁻¹ A`` (``A`` the grid's pixel →
  ground matrix, ``M`` the planar motion of Table 5.4, new → old vehicle frame), which the
  warp core applies;
* **stereo** (Fig. 5.16): the left and right cameras, each through one remap table that
  corrects its lens and projects it onto the grid, with a photometric gain / offset on the
  left view (the cameras' exposures differ).

Then ``|a − b| ≥ threshold`` (``ipm_diff``), AND the grid pixels both views really see (a
geometric mask, fixed per camera: a ROM or a window in hardware), erosion then dilation
(``morph``, the thesis's future work) and connected components (host). Anything that is not
on the ground plane differs between the two views; flat paint and texture do not.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from numba import njit

from tarmac import stages
from tarmac.errors import TarmacError
from tarmac.geometry.birdseye import birdseye_table, render_birdseye
from tarmac.geometry.homography import BirdsEye, homography_maps, planar_motion, relative_planar_motion


@njit(cache=True, nogil=True, boundscheck=False)
def _label_stats(lab, n):
    # per label: left, top, width, height, area (OpenCV's CC_STAT_* columns) from one pass
    st = np.zeros((n, 5), np.int32)
    x1 = np.full(n, -1, np.int32)
    y1 = np.full(n, -1, np.int32)
    for k in range(n):
        st[k, 0] = lab.shape[1]
        st[k, 1] = lab.shape[0]
    for y in range(lab.shape[0]):
        row = lab[y]
        for x in range(lab.shape[1]):
            k = row[x]
            if k == 0:
                continue
            if x < st[k, 0]:
                st[k, 0] = x
            if x > x1[k]:
                x1[k] = x
            if y < st[k, 1]:
                st[k, 1] = y
            y1[k] = y
            st[k, 4] += 1
    for k in range(1, n):
        st[k, 2] = x1[k] - st[k, 0] + 1
        st[k, 3] = y1[k] - st[k, 1] + 1
    return st


def components(m: np.ndarray, min_area: int):
    """The 8-connected components of ``m > 0`` with at least ``min_area`` pixels, in label order
    (the blobs of an IPM mask; also ``tarmac.sart.detect``): ``(mask, [(area, (x0, y0, w, h), sel)])``
    with ``mask`` 255 on every kept component and ``sel`` a component's pixels in its box.

    The labels are ``cv2.connectedComponents``' (the same labelling as
    ``connectedComponentsWithStats``, whose statistics pass cost 1.2 ms a 384x480 grid even
    when empty); the boxes and areas come from one Numba pass over them (tested equal)."""
    import cv2

    n, lab = cv2.connectedComponents((m > 0).astype(np.uint8), connectivity=8, ltype=cv2.CV_32S)
    mask = np.zeros_like(m)
    out = []
    if n <= 1:
        return mask, out
    st = _label_stats(lab, n)
    for k in range(1, n):
        if st[k, 4] < min_area:
            continue
        x0, y0, w, h = (int(v) for v in st[k, :4])
        sel = lab[y0:y0 + h, x0:x0 + w] == k
        mask[y0:y0 + h, x0:x0 + w][sel] = 255
        out.append((int(st[k, 4]), (x0, y0, w, h), sel))
    return mask, out

@dataclass(frozen=True)
class IpmSettings:
    """What ``tarmac ipm`` takes (defaults tuned on the clear scene, docs/cores/ipm.md)."""

    mode: str = "mono"                      # "mono" | "stereo"
    range_m: tuple = (4.0, 30.0, -8.0, 8.0)  # x_min x_max y_min y_max of the ground grid
    resolution_m: float = 0.1
    thresh: int = 16                        # |a - b| >= thresh is a candidate pixel
    erode: int = 3                          # 0 skips
    dilate: int = 5                         # 0 skips
    min_area: int = 12                      # blobs smaller than this (grid pixels) are dropped
    step: int = 4                           # mono: frame n against frame n - step
    motion: str = "truth"                   # mono: "truth" poses or "odometry" (dead reckoning)
    motion_error: tuple = (0.0, 0.0, 0.0)   # mono: added to (dx m, dy m, dyaw deg): a failure probe
    backend: str = "model"
    n_lines: int = 256

    def check(self) -> None:
        if self.mode not in ("mono", "stereo"):
            raise TarmacError(f"ipm: mode must be mono or stereo (got {self.mode!r})")
        if not 0 <= self.thresh <= 255:
            raise TarmacError(f"ipm: threshold must be 0 … 255 (got {self.thresh})")
        for name, k in (("erode", self.erode), ("dilate", self.dilate)):
            if k not in (0, 3, 5, 7):
                raise TarmacError(f"ipm: --{name} must be 0, 3, 5 or 7 (got {k})")
        if self.step < 1:
            raise TarmacError(f"ipm: --step must be >= 1 (got {self.step})")
        if self.motion not in ("truth", "odometry"):
            raise TarmacError(f"ipm: --motion must be truth or odometry (got {self.motion!r})")
        if self.min_area < 1:
            raise TarmacError(f"ipm: --min-area must be >= 1 (got {self.min_area})")


def luma(img: np.ndarray) -> np.ndarray:
    """8-bit grey of a stored frame: BGR → ``(29 B + 150 G + 77 R + 128) >> 8``; grey as is."""
    a = np.asarray(img)
    if a.ndim == 2:
        if a.dtype != np.uint8:
            raise TarmacError(f"ipm: visible frames must be 8-bit, got {a.dtype}")
        return a
    if a.ndim != 3 or a.shape[2] != 3 or a.dtype != np.uint8:
        raise TarmacError(f"ipm: expected an 8-bit BGR or grey frame, got {a.dtype} {a.shape}")
    b, g, r = (a[..., k].astype(np.uint16) for k in range(3))
    return ((29 * b + 150 * g + 77 * r + 128) >> 8).astype(np.uint8)


def morph_aligned(mask: np.ndarray, size: int, op: str, backend: str = "model") -> np.ndarray:
    """Centred erosion / dilation through the stream core: the frame goes in with ``r`` extra
    rows and columns of the neutral value (the flush a streaming window needs), the core's
    output is cropped ``r`` down and right. Equals ``cv2.erode`` / ``cv2.dilate``."""
    from tarmac.models.morph import neutral

    r = size // 2
    h, w = mask.shape
    p = np.full((h + r, w + r), neutral(op), np.uint8)
    p[:h, :w] = mask
    out, _ = stages.run("morph", {"frame": p}, {"size": size, "op": op}, backend=backend)
    return np.ascontiguousarray(out[r:, r:])


@dataclass
class Blob:
    """One detected obstacle on the grid: area (grid px), bounding box, nearest point (m)."""

    area: int
    bbox: tuple[int, int, int, int]   # x, y, w, h in grid pixels
    near_xy_m: tuple[float, float]    # the blob's point nearest the vehicle (its foot, if any)


@dataclass
class Detection:
    frame: int
    a: np.ndarray          # current (mono) / right (stereo) grid view, uint8
    b: np.ndarray          # warped previous (mono) / normalised-left input (stereo), uint8
    valid: np.ndarray      # bool: both views see this grid pixel
    raw: np.ndarray        # thresholded difference AND valid, 0/255
    mask: np.ndarray       # after erosion / dilation and the area filter, 0/255
    blobs: list[Blob] = field(default_factory=list)
    gain: int = 256
    offset: int = 0
    motion: tuple = (0.0, 0.0, 0.0)


class Ipm:
    """IPM on one sequence: the grid, the cameras' tables and validity masks."""

    def __init__(self, seq, settings: IpmSettings):
        settings.check()
        self.seq, self.s = seq, settings
        need = ["vis"] + (["vis_right"] if settings.mode == "stereo" else [])
        for cam in need:
            if cam not in seq.cameras:
                raise TarmacError(f"{seq.path}: {settings.mode} IPM needs a {cam}/ camera "
                                  f"(has {', '.join(seq.cameras)}; render one with `tarmac scene --stereo`)")
        if settings.mode == "mono":
            if len(seq) <= settings.step:
                raise TarmacError(f"{seq.path}: mono IPM needs more than {settings.step} frames (has {len(seq)})")
            if settings.motion == "truth" and seq.poses is None:
                raise TarmacError(f"{seq.path}: no groundtruth.csv; use --motion odometry")
            if settings.motion == "odometry" and (seq.odometry is None or seq.odometry.x is None):
                raise TarmacError(f"{seq.path}: no dead-reckoned pose in odometry.csv; use --motion truth")
        x0, x1, y0, y1 = settings.range_m
        self.view = BirdsEye((x0, x1), (y0, y1), settings.resolution_m)
        self.cams = need
        self.tables, self.valid, self.maps = {}, {}, {}
        for cam in need:
            cal = seq.calib[cam]
            T = seq.T_vehicle_camera[cam]
            bt = birdseye_table(self.view, cal.camera_matrix, cal.dist_coeffs, T, cal.image_size, settings.n_lines)
            self.tables[cam] = bt
            white = np.full((cal.height, cal.width), 255, np.uint8)
            # strict: a grid pixel counts only when all four of its bilinear taps are in the image
            self.valid[cam] = render_birdseye(white, bt, n_lines=settings.n_lines) == 255
            H = self.view.homography(cal.camera_matrix, T)
            self.maps[cam] = homography_maps(H, self.view.size, camera_matrix=cal.camera_matrix,
                                             dist_coeffs=cal.dist_coeffs)

    # ------------------------------------------------------------------ views
    def grid_view(self, cam: str, i: int) -> np.ndarray:
        img = np.ascontiguousarray(luma(self.seq.image(cam, i)))
        return render_birdseye(img, self.tables[cam], backend=self.s.backend, n_lines=self.s.n_lines)

    def motion(self, i_prev: int, i_cur: int) -> tuple[float, float, float]:
        """(dx, dy, dyaw) of the current vehicle pose in the previous one, plus the probe error."""
        if self.s.motion == "truth":
            dx, dy, dyaw = relative_planar_motion(self.seq.poses[i_prev], self.seq.poses[i_cur])
        else:
            od = self.seq.odometry
            T = []
            for k in (i_prev, i_cur):
                c, s = np.cos(od.yaw[k]), np.sin(od.yaw[k])
                T.append(np.array([[c, -s, 0, od.x[k]], [s, c, 0, od.y[k]], [0, 0, 1, 0], [0, 0, 0, 1.0]]))
            dx, dy, dyaw = relative_planar_motion(*T)
        ex, ey, eyaw = self.s.motion_error
        return dx + ex, dy + ey, dyaw + np.radians(eyaw)

    def grid_motion(self, dx: float, dy: float, dyaw: float) -> np.ndarray:
        """Homography from the previous grid view to the current one: ``A⁻¹ M⁻¹ A``."""
        A = self.view.A
        return np.linalg.inv(A) @ np.linalg.inv(planar_motion(dx, dy, dyaw)) @ A

    def frames(self) -> range:
        """Frames that get a detection (mono: those with a frame ``step`` before)."""
        return range(self.s.step, len(self.seq)) if self.s.mode == "mono" else range(len(self.seq))

    # ------------------------------------------------------------------ detection
    def detect(self, i: int) -> Detection:
        s = self.s
        gain, offset, mot = 256, 0, (0.0, 0.0, 0.0)
        if s.mode == "mono":
            a = self.grid_view("vis", i)
            prev = self.grid_view("vis", i - s.step)
            mot = self.motion(i - s.step, i)
            H = self.grid_motion(*mot)
            wset = {"size": None, "n_lines": s.n_lines, "fill": 0}
            b, _ = stages.run("warp", {"frame": prev, "homography": H}, wset, backend=s.backend)
            vprev, _ = stages.run("warp", {"frame": self.valid["vis"].astype(np.uint8) * 255, "homography": H},
                                  wset, backend="model")
            valid = self.valid["vis"] & (vprev == 255)
        else:
            from tarmac.models.ipm_diff import photometric_gain_offset

            a = self.grid_view("vis_right", i)
            b = self.grid_view("vis", i)
            valid = self.valid["vis"] & self.valid["vis_right"]
            gain, offset = photometric_gain_offset(a, b, valid)
        raw, _ = stages.run("ipm_diff", {"a": a, "b": b}, {"thresh": s.thresh, "gain": gain, "offset": offset},
                            backend=s.backend)
        raw = np.where(valid, raw, 0).astype(np.uint8)
        m = raw
        if s.erode:
            m = morph_aligned(m, s.erode, "erode", s.backend)
        if s.dilate:
            m = morph_aligned(m, s.dilate, "dilate", s.backend)
        mask, blobs = self.blobs(m)
        return Detection(i, a, b, valid, raw, mask, blobs, gain, offset, mot)

    def blobs(self, m: np.ndarray) -> tuple[np.ndarray, list[Blob]]:
        mask, comps = components(m, self.s.min_area)
        out = []
        for area, (x0, y0, w, h), sel in comps:
            ys, xs = np.nonzero(sel)
            j = int(np.argmax(ys))  # bottom row = nearest the vehicle
            gx, gy = self.view.ground_of_pixel([[xs[j] + x0, ys[j] + y0]])[0]
            out.append(Blob(area, (x0, y0, w, h), (float(gx), float(gy))))
        return mask, out
