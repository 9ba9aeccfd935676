"""Mono IPM obstacles on the run's bird's-eye view (thesis eq. 4.1, §4.5.1, Fig. 5.13), and their
scoring against the renderer's truth.

The display's bird's-eye view (the ``warp`` core on the fused frame) is the ground grid of
``tarmac ipm --mode mono`` (``tarmac.ipm.pipeline``): the grid view of frame ``n - step`` is
warped by the ego-motion homography ``A⁻¹ M⁻¹ A`` (``warp`` core) onto frame ``n``'s, then
``|a − b| ≥ thresh`` (``ipm_diff`` core), AND the grid pixels both views see, erosion and
dilation (``morph`` core ×2) and connected components (host). The ego motion is the
dead-reckoned odometry between the two frames when the sequence has it (Table 5.4), else the
SLAM poses. Working on the *fused* view means a warm person or engine that the visible camera
barely shows at night still differs from the ground.

Each blob becomes an obstacle: its ground points (the grid pixels' ground coordinates), its
nearest point, its zone in the aircraft's envelope (from the blob's foot: the grid points
within :data:`FOOT_M` of its nearest point, since the rest is the obstacle's "shadow" stretched
away from the camera), and its outline on the fused view (the blob's contour through the
inverse bird's-eye homography: a blob in the grid *is* the obstacle's pixels in the view).
"""

from __future__ import annotations

import cv2
import numpy as np
from numba import njit

from tarmac import stages
from tarmac.geometry.homography import planar_motion, relative_planar_motion
from tarmac.ipm.pipeline import IpmSettings, components, morph_aligned
from tarmac.models.ipm_diff import photometric_gain_offset

#: The part of a blob that counts for its zone: grid points up to this far beyond its nearest.
FOOT_M = 1.5
#: Detection settings: ``tarmac ipm``'s defaults (docs/cores/ipm.md) on the display's grid.
SETTINGS = IpmSettings(mode="mono", thresh=16, erode=3, dilate=5, min_area=12, step=4, motion="odometry")


def pose_matrix(x, y, yaw) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0, x], [s, c, 0, y], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def grey(rgb: np.ndarray) -> np.ndarray:
    """``(29 B + 150 G + 77 R + 128) >> 8`` of an RGB frame (``tarmac.ipm.pipeline.luma``'s weights)."""
    rgb = np.ascontiguousarray(rgb)
    out = np.empty(rgb.shape[:2], np.uint8)
    _grey(rgb.reshape(-1), out.reshape(-1))
    return out


@njit(cache=True, nogil=True, boundscheck=False)
def _grey(rgb, out):
    # one pass (the NumPy form made six full-frame uint16 temporaries: 3.5 ms at 1024x768);
    # unsigned 32-bit sums (< 2^17) on the flat samples vectorise: 1.0 -> 0.2 ms
    for i in range(out.shape[0]):
        out[i] = (np.uint32(29) * rgb[3 * i + 2] + np.uint32(150) * rgb[3 * i + 1] + np.uint32(77) * rgb[3 * i]
                  + np.uint32(128)) >> np.uint32(8)


class BevIpm:
    """Mono IPM on a bird's-eye grid ``bev`` (:class:`~tarmac.geometry.homography.BirdsEye`)
    whose pixels ``valid`` (bool) the camera sees."""

    def __init__(self, bev, valid: np.ndarray, settings: IpmSettings = SETTINGS, backend: str = "model"):
        settings.check()
        self.view, self.s, self.backend = bev, settings, backend
        # strict: a grid pixel next to the seen region's border mixes fill into its taps
        self.valid = cv2.erode(valid.astype(np.uint8), np.ones((3, 3), np.uint8)) > 0
        self.history: dict[int, tuple[np.ndarray, np.ndarray]] = {}  # frame -> (grid grey, pose 4x4)
        self._mask255 = self.valid.astype(np.uint8) * 255
        #: the warp's three-plane input: the previous grid view, then the seen mask twice
        self._planes = np.dstack([np.zeros_like(self._mask255), self._mask255, self._mask255])

    def grid_motion(self, dx, dy, dyaw) -> np.ndarray:
        A = self.view.A
        return np.linalg.inv(A) @ np.linalg.inv(planar_motion(dx, dy, dyaw)) @ A

    def detect(self, i: int, bev_rgb: np.ndarray, pose_T: np.ndarray | None, usable: bool = True):
        """Blobs of frame ``i`` (None while frame ``i - step`` is not there or either frame is
        not ``usable``), with the core flags. ``pose_T``: the vehicle's 4x4 pose for the ego
        motion. ``usable`` False: the frame's view is not the scene of its instant (an IR NUC
        frame holds the last scene frame's IR; the CLAHE core's first frame has no table yet)."""
        a = grey(bev_rgb)
        self.history[i] = (a, pose_T, usable)
        for k in [k for k in self.history if k < i - self.s.step]:
            del self.history[k]
        prev = self.history.get(i - self.s.step)
        if prev is None or pose_T is None or prev[1] is None:
            return None, {"reason": "no frame n-%d yet" % self.s.step}
        if not (usable and prev[2]):
            return None, {"reason": "frame n or n-%d not usable (NUC / CLAHE start)" % self.s.step}
        mot = relative_planar_motion(prev[1], pose_T)
        H = self.grid_motion(*mot)
        wset = {"size": None, "n_lines": self.s.n_lines, "fill": 0}
        mask = self._mask255
        if self.backend == "model":
            # frame and mask as two planes of one RGB888 frame: the warp interpolates each plane
            # alone with the same words, so these are the two mono8 warps' pixels and flags, for
            # one coefficient generation instead of two (the mask planes are fixed: only the
            # frame's plane is written each time; detect runs for one frame at a time)
            self._planes[..., 0] = prev[0]
            both, winfo = stages.run("warp", {"frame": self._planes, "homography": H}, wset)
            b, vprev = np.ascontiguousarray(both[..., 0]), both[..., 1]
        else:
            b, winfo = stages.run("warp", {"frame": prev[0], "homography": H}, wset, backend=self.backend)
            vprev, _ = stages.run("warp", {"frame": mask, "homography": H}, wset, backend="model")
        valid = self.valid & (vprev == 255)
        # the two instants' photometry matched (CLAHE's tables and the cameras' gains move)
        gain, offset = photometric_gain_offset(a, b, valid)
        raw, dinfo = stages.run("ipm_diff", {"a": a, "b": b}, {"thresh": self.s.thresh, "gain": gain, "offset": offset},
                                backend=self.backend)
        dinfo = {**dinfo, "gain": gain, "offset": offset}
        m = np.where(valid, raw, 0).astype(np.uint8)
        if self.s.erode:
            m = morph_aligned(m, self.s.erode, "erode", self.backend)
        if self.s.dilate:
            m = morph_aligned(m, self.s.dilate, "dilate", self.backend)
        mask, comps = components(m, self.s.min_area)
        blobs = []
        for area, (x0, y0, w, h), sel in comps:
            ys, xs = np.nonzero(sel)
            g = self.view.ground_of_pixel(np.c_[xs + x0, ys + y0])
            cs, _ = cv2.findContours(sel.astype(np.uint8), cv2.RETR_EXTERNAL, cv2.CHAIN_APPROX_SIMPLE,
                                     offset=(x0, y0))
            blobs.append({"area": area, "bbox_grid": [x0, y0, w, h], "ground": g,
                          "contours": [c.reshape(-1, 2).astype(np.float64) for c in cs]})
        det = {"frame": i, "mask": mask, "valid": valid, "blobs": blobs, "motion": mot}
        return det, {"warp": winfo, "ipm_diff": dinfo}


def obstacles_of(det, envelope, view_of_grid: np.ndarray) -> list[dict]:
    """Display obstacles of an IPM detection: ids by blob order, zone from the foot, outline on
    the view through ``view_of_grid`` (3x3, grid pixel -> view pixel)."""
    out = []
    for k, b in enumerate(det["blobs"]):
        g = b["ground"]
        near = float(g[:, 0].min())
        foot = g[g[:, 0] <= near + FOOT_M]
        outlines = []
        for c in b["contours"]:
            p = cv2.perspectiveTransform(c.reshape(-1, 1, 2), view_of_grid).reshape(-1, 2)
            outlines.append(p)
        allp = np.concatenate(outlines) if outlines else np.zeros((0, 2))
        out.append({"id": k + 1, "source": "detector", "pixels": b["area"], "zone": int(envelope.zone_of_points(foot)),
                    "x_near": near, "x_far": float(g[:, 0].max()),
                    "y_min": float(foot[:, 1].min()), "y_max": float(foot[:, 1].max()),
                    "bbox": [float(allp[:, 0].min()), float(allp[:, 1].min()), float(allp[:, 0].max()),
                             float(allp[:, 1].max())] if len(allp) else [0.0, 0.0, 0.0, 0.0],
                    "_outlines": outlines, "_ground": g[:: max(1, len(g) // 400)]})
    return out


class TruthCache:
    """The sequence with its last few truth reads kept (the scoring reads frame ``n`` and
    ``n - step`` again; reading the truth files is the costly part)."""

    def __init__(self, seq, keep: int = 8):
        self._seq, self._keep, self._memo = seq, keep, {}

    def __getattr__(self, name):
        return getattr(self._seq, name)

    def put(self, i, cam, t):
        self._memo[(i, cam)] = t
        while len(self._memo) > self._keep:
            self._memo.pop(next(iter(self._memo)))

    def truth(self, i, cam="vis"):
        t = self._memo.get((i, cam))
        if t is None:
            t = self._seq.truth(i, cam)
            self.put(i, cam, t)
        return t


class _Grid:
    """What :class:`tarmac.ipm.truth.GridTruth` reads of an ``Ipm``: the grid, the mono
    step, the visible camera's lens + homography maps onto the grid."""

    def __init__(self, seq, bev, step):
        from tarmac.geometry.homography import homography_maps

        self.seq, self.view, self.cams = seq, bev, ["vis"]
        self.s = IpmSettings(mode="mono", step=step)
        cal = seq.calib["vis"]
        H = bev.homography(cal.camera_matrix, seq.T_vehicle_camera["vis"])
        self.maps = {"vis": homography_maps(H, bev.size, camera_matrix=cal.camera_matrix,
                                            dist_coeffs=cal.dist_coeffs)}

    def grid_motion(self, dx, dy, dyaw):
        A = self.view.A
        return np.linalg.inv(A) @ np.linalg.inv(planar_motion(dx, dy, dyaw)) @ A


def truth_scorer(seq, bev, step):
    """A ``GridTruth`` on the run's grid (the scoring of ``tarmac ipm``, ``tarmac.ipm.truth``);
    ``seq`` a :class:`TruthCache` to share its reads."""
    from tarmac.ipm.truth import GridTruth

    return GridTruth(_Grid(seq, bev, step))


class _Det:
    def __init__(self, det):
        self.frame, self.valid, self.mask = det["frame"], det["valid"], det["mask"]
