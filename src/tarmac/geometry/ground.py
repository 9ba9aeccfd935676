"""The ground plane seen by a camera rig: registration homography, rays, footprints.

Shared by ``tarmac run`` (IR → visible registration, obstacle footprints, the bird's-eye
envelope) and available to the warp / IPM work. Conventions are those of
:mod:`tarmac.geometry.homography` (vehicle frame ``x`` forward, ``y`` left, ``z`` up, ground
``z = 0``; OpenCV camera frame; ``T_vehicle_camera`` maps camera points to vehicle points).
"""

from __future__ import annotations

import numpy as np

from tarmac.errors import TarmacError
from tarmac.geometry.homography import apply, ground_homography


def registration_homography(K_src, T_vehicle_src, K_dst, T_vehicle_dst) -> np.ndarray:
    """Homography from the *undistorted* source view to the *undistorted* destination view
    that lines up the ground plane (eq. 2.25 with both cameras at one vehicle pose).

    Exact for points on the ground; a point at height ``z`` is off by its parallax, which
    grows with the baseline between the cameras and shrinks with distance (§2.7).
    """
    return ground_homography(K_src, T_vehicle_src, None, K_dst, T_vehicle_dst, None)


def registration_maps(cal_src, T_vehicle_src, cal_dst, T_vehicle_dst):
    """Float maps (``cv2.remap``'s) from the destination camera's undistorted grid to the
    source camera's raw (distorted) pixels through the ground plane: one table both corrects
    the source lens and registers it (§5.5, Fig. 5.16).

    Returns ``map_x, map_y`` float32 of the destination's ``(H, W)``; −1 where the ground
    point is behind the source camera.
    """
    from tarmac.geometry.homography import homography_maps

    if cal_src.model != "plumb_bob":
        raise TarmacError(f"ground registration supports the 5-coefficient lens model only "
                          f"(the source camera is {cal_src.model})")
    h = registration_homography(cal_src.camera_matrix, T_vehicle_src, cal_dst.camera_matrix, T_vehicle_dst)
    return homography_maps(h, cal_dst.image_size, camera_matrix=cal_src.camera_matrix,
                           dist_coeffs=cal_src.dist_coeffs)


def pixel_rays(cal) -> np.ndarray:
    """Normalised rays ``(x, y, 1)`` of every raw pixel of ``cal`` (H×W×3, float64): the
    lens model inverted, so ``depth · ray`` is the camera point a pixel sees (depth along z)."""
    import cv2

    w, h = cal.image_size
    u, v = np.meshgrid(np.arange(w, dtype=np.float64), np.arange(h, dtype=np.float64))
    pts = np.stack([u.ravel(), v.ravel()], axis=1).reshape(-1, 1, 2)
    rays = np.ones((h, w, 3))
    rays[..., :2] = undistort_pixels(cal, pts.reshape(-1, 2)).reshape(h, w, 2)
    return rays


def undistort_pixels(cal, uv) -> np.ndarray:
    """Normalised undistorted coordinates (N×2) of raw pixels ``uv`` (N×2) of ``cal``.

    The 5-coefficient model is inverted by Newton's method to 1e-10 (OpenCV's own
    ``undistortPoints`` stops after a few fixed-point steps, off by ~0.1 px at the corners of
    a strongly distorted lens).
    """
    import cv2

    uv = np.asarray(uv, dtype=np.float64).reshape(-1, 2)
    K = cal.camera_matrix
    if cal.model == "plumb_bob":
        from tarmac.scene.cameras import undistort_normalized

        yd = (uv[:, 1] - K[1, 2]) / K[1, 1]
        xd = (uv[:, 0] - K[0, 2] - K[0, 1] * yd) / K[0, 0]
        x, y = undistort_normalized(xd, yd, cal.dist_coeffs)
        return np.stack([x, y], axis=1)
    if cal.model == "fisheye":
        return cv2.fisheye.undistortPoints(uv.reshape(-1, 1, 2), K, cal.dist_coeffs).reshape(-1, 2)
    return cv2.undistortPoints(uv.reshape(-1, 1, 2), K, cal.dist_coeffs).reshape(-1, 2)


def vehicle_points(rays, depth, mask, T_vehicle_camera) -> np.ndarray:
    """Vehicle-frame points (N×3) of the pixels in ``mask`` with a positive ``depth``."""
    sel = mask & (depth > 0)
    p_cam = rays[sel] * depth[sel][:, None]
    T = np.asarray(T_vehicle_camera, dtype=np.float64)
    return p_cam @ T[:3, :3].T + T[:3, 3]


def ground_to_pixel(K, T_vehicle_camera, xy) -> np.ndarray:
    """Undistorted pixel coordinates of vehicle ground points ``(x, y)`` (N×2)."""
    from tarmac.geometry.homography import plane_to_image

    return apply(plane_to_image(K, T_vehicle_camera), xy)
