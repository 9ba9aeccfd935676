"""The ground plane seen by a camera rig: registration homography, rays, footprints.

Shared by ``tarmac run`` (obstacle footprints from truth depth, the bird's-eye envelope) and
available to the warp / IPM work; the IR → visible registration tables are
:mod:`tarmac.geometry.registration`. Conventions are those of
:mod:`tarmac.geometry.homography` (vehicle frame ``x`` forward, ``y`` left, ``z`` up, ground
``z = 0``; OpenCV camera frame; ``T_vehicle_camera`` maps camera points to vehicle points).
"""

from __future__ import annotations

import numpy as np

from tarmac.geometry.homography import apply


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
