"""IR → visible registration by the ground plane: one remap table per camera (thesis §2.7, §4.4).

The common output grid is the **visible camera's undistorted view**, scaled to the larger of
the two frame sizes (``K_out = s·K_vis``, ``s`` = that size over the visible one): the remap
core's output frame has its input frame's size, so both cores run at one size, and the
smaller camera's frames are read from memory padded to it (its table never reads the pad).
With the scene rig (IR 1024×768, visible 960×720, the same 4:3) ``s = 16/15``. Each camera
gets one coefficient table for the remap core:

* visible: plain distortion correction onto ``K_vis``;
* infrared: for an output pixel ``p``, the ground point it sees is carried into the IR
  camera by the ground-plane homography ``H`` (eq. 2.25, IR undistorted → visible
  undistorted, at one vehicle pose), then through the IR lens into the *raw* IR image —
  distortion correction, registration and the change of scale in one table (Fig. 5.16), so
  the remap core registers both streams with no new logic.

Ground pixels line up to a fraction of a pixel (the table's 1/64-px fractions and the remap
core's rounding); anything above the ground does not: with a baseline ``b`` between the
cameras, a point at height ``h`` lands where the ground point on its ray would, a *ghost*
offset that :func:`ghost_offset` measures (§2.7: "phantom effects").
"""

from __future__ import annotations

from dataclasses import dataclass

import cv2
import numpy as np

from tarmac.calib.camfile import CameraCalibration
from tarmac.errors import TarmacError
from tarmac.geometry.homography import ground_homography, homography_maps
from tarmac.models.remap import encode_maps


@dataclass
class Registration:
    """The two tables and what they were made from."""

    ir_table: np.ndarray  # uint32 H x W (output grid)
    vis_table: np.ndarray
    out_size: tuple[int, int]  # (W, H) of the output grid = the larger camera frame
    K_out: np.ndarray  # 3x3: the visible camera's matrix scaled to the output grid
    H_ir_to_vis: np.ndarray  # ground homography, undistorted IR px -> undistorted visible px
    n_lines: int
    stats: dict  # per table: encode_maps statistics


def _lens_maps(cal: CameraCalibration, K_out: np.ndarray, size):
    return cv2.initUndistortRectifyMap(cal.camera_matrix, cal.dist_coeffs, None, K_out,
                                       tuple(size), cv2.CV_32FC1)


def registration_tables(cal_ir: CameraCalibration, T_vehicle_ir, cal_vis: CameraCalibration,
                        T_vehicle_vis, *, n_lines: int = 256) -> Registration:
    """Tables that register the IR camera onto the visible camera's undistorted view.

    Raises
    ------
    TarmacError
        A lens model other than plumb_bob (the homography maps take that one), or source
        rows beyond the reach of an ``n_lines`` core.
    """
    for name, cal in (("IR", cal_ir), ("visible", cal_vis)):
        if cal.model != "plumb_bob":
            raise TarmacError(f"registration supports the plumb_bob lens model ({name} camera is {cal.model})")
    size = (max(cal_ir.width, cal_vis.width), max(cal_ir.height, cal_vis.height))
    scale = min(size[0] / cal_vis.width, size[1] / cal_vis.height)
    K_out = cal_vis.camera_matrix.copy()
    K_out[:2] *= scale
    K_out[:2, 2] = (cal_vis.camera_matrix[:2, 2] + 0.5) * scale - 0.5  # pixel centres scale too
    H = ground_homography(cal_ir.camera_matrix, T_vehicle_ir, None,
                          K_out, T_vehicle_vis, None)
    mx, my = homography_maps(H, size, camera_matrix=cal_ir.camera_matrix, dist_coeffs=cal_ir.dist_coeffs)
    # Output pixels above the horizon see no ground: their ground point is behind the IR camera
    # or at infinity, so they are filled rather than sampled from a folded-back lens.
    ir_table, ir_stats = encode_maps(mx, my, n_lines=n_lines, fill_beyond_reach=True)
    vx, vy = _lens_maps(cal_vis, K_out, size)
    vis_table, vis_stats = encode_maps(vx, vy, n_lines=n_lines, fill_beyond_reach=True)
    for name, st in (("IR", ir_stats), ("visible", vis_stats)):
        inside = st["pixels"] - st["outside"]
        if st["beyond_reach"] > 0.01 * max(inside, 1):
            raise TarmacError(f"{name} registration table: {st['beyond_reach']} pixels need rows beyond "
                              f"the reach of a {n_lines}-line core; use more lines")
    return Registration(ir_table, vis_table, tuple(size), K_out, H, n_lines,
                        {"ir": ir_stats, "vis": vis_stats})


def pad_to(frame: np.ndarray, size: tuple[int, int]) -> np.ndarray:
    """A frame read into the output grid's size: the image top-left, zeros beyond (what a
    frame-buffer reader gives the remap core; the tables never read the pad)."""
    w, h = size
    fh, fw = frame.shape[:2]
    if fw > w or fh > h:
        raise TarmacError(f"frame {fw}x{fh} is larger than the registration grid {w}x{h}")
    out = np.zeros((h, w) + frame.shape[2:], dtype=frame.dtype)
    out[:fh, :fw] = frame
    return out


def registration_for_sequence(seq, *, n_lines: int = 256) -> Registration:
    """:func:`registration_tables` from a loaded sequence's ``calib`` and extrinsics."""
    for cam in ("ir", "vis"):
        if cam not in seq.cameras:
            raise TarmacError(f"sequence {seq.path} has no {cam}/ camera: fusion needs both")
    return registration_tables(seq.calib["ir"], seq.T_vehicle_camera["ir"], seq.calib["vis"],
                               seq.T_vehicle_camera["vis"], n_lines=n_lines)


def table_source_points(table: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Source coordinates the remap core reads for each output pixel (x, y, valid), from the
    words' fields: ``x0 + fx/64``, ``y + dy + fy/64``."""
    from tarmac.models.remap import FILL_WORD, unpack_words  # noqa: PLC0415

    x0, dy, fx, fy = unpack_words(table)
    h, w = table.shape
    y = np.arange(h)[:, None]
    valid = table != np.uint32(FILL_WORD)
    return x0 + fx / 64.0, y + dy + fy / 64.0, valid


def ground_point(K, T_vehicle_camera, u, v) -> np.ndarray:
    """Vehicle-frame ground points (N x 3) seen by undistorted pixels (u, v); NaN above the
    horizon."""
    K = np.asarray(K, float)
    T = np.asarray(T_vehicle_camera, float)
    rays = np.linalg.solve(K, np.vstack([u, v, np.ones_like(u)]).astype(float))
    d = T[:3, :3] @ rays
    o = T[:3, 3][:, None]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = -o[2] / d[2]
    t = np.where(t > 0, t, np.nan)
    return (o + d * t).T


def project(cal: CameraCalibration, T_vehicle_camera, pts_vehicle) -> np.ndarray:
    """Raw (distorted) pixels of vehicle-frame points in a camera (N x 2)."""
    T_cv = np.linalg.inv(np.asarray(T_vehicle_camera, float))
    rvec, _ = cv2.Rodrigues(T_cv[:3, :3])
    px, _ = cv2.projectPoints(np.asarray(pts_vehicle, float).reshape(-1, 1, 3), rvec, T_cv[:3, 3],
                              cal.camera_matrix, cal.dist_coeffs)
    return px.reshape(-1, 2)


def ground_error(reg: Registration, cal_ir, T_vehicle_ir, T_vehicle_vis, ground_mask) -> np.ndarray:
    """Registration error (IR pixels) of every output pixel whose visible ray meets the ground
    (``ground_mask``: the visible truth mask, in the undistorted output grid): the distance
    between where the IR table reads and where the ground point truly projects in the raw IR
    image."""
    sx, sy, valid = table_source_points(reg.ir_table)
    v, u = np.nonzero(ground_mask & valid)
    pts = ground_point(reg.K_out, T_vehicle_vis, u.astype(float), v.astype(float))
    ok = np.isfinite(pts).all(axis=1)
    truth = project(cal_ir, T_vehicle_ir, pts[ok])
    return np.hypot(sx[v[ok], u[ok]] - truth[:, 0], sy[v[ok], u[ok]] - truth[:, 1])


def ghost_offset(reg: Registration, cal_ir, T_vehicle_ir, cal_vis, T_vehicle_vis,
                 heights, distances, lateral: float = 0.0) -> np.ndarray:
    """Ghost of points above the ground: offset (visible px) between where a point at height
    ``h`` and forward distance ``d`` appears in the visible view and where its IR image lands
    after registration (the IR pixel carried by the ground homography). Returns len(heights)
    x len(distances); NaN where the point is outside either view."""
    K_ir = cal_ir.camera_matrix
    out = np.full((len(heights), len(distances)), np.nan)
    for i, hgt in enumerate(heights):
        pts = np.array([[d, lateral, hgt] for d in distances], float)
        # visible, undistorted output grid: project with the visible K and no distortion
        T_cv = np.linalg.inv(np.asarray(T_vehicle_vis, float))
        pc = (T_cv[:3, :3] @ pts.T + T_cv[:3, 3:4])
        vis_px = (reg.K_out @ pc)[:2] / pc[2]
        T_ci = np.linalg.inv(np.asarray(T_vehicle_ir, float))
        qc = (T_ci[:3, :3] @ pts.T + T_ci[:3, 3:4])
        ir_px = (K_ir @ qc)[:2] / qc[2]  # undistorted IR pixel
        g = reg.H_ir_to_vis @ np.vstack([ir_px, np.ones(len(distances))])
        reg_px = g[:2] / g[2]
        w, h = reg.out_size
        inside = (pc[2] > 0) & (qc[2] > 0) & (vis_px[0] >= 0) & (vis_px[0] < w) & (vis_px[1] >= 0) & (vis_px[1] < h)
        out[i] = np.where(inside, np.hypot(*(reg_px - vis_px)), np.nan)
    return out
