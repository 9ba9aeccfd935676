"""Calibration rig mode: chessboard views with exact truth, for both cameras (Fig. 2.3).

The visible camera sees a printed black/white board; the LWIR camera sees a heated PCB board
(§2.3: a plain print is invisible in LWIR, so copper regions are heated by a resistor): hot
copper (the board frame and the "white" squares) against cooler FR4 substrate in the "black"
squares, so the LWIR image has the polarity of a printed board and ``cv2.findChessboardCorners``
works on its 8-bit stretch (``render.ir_to_uint8``).

Board frame: origin on the first inner corner, ``x`` along the ``board[0]`` corners of a row,
``y`` along the rows, ``z`` into the board (away from the camera when facing it); inner corner
``(i, j)`` is at ``(i * square, j * square, 0)``, the object-point order OpenCV uses. The board
has one square of plain frame around the ``(board[0] + 1) x (board[1] + 1)`` squares.

Images are anti-aliased by supersampling (``ss x ss`` exact rays per pixel, the inverse of the
camera's own distortion model), so the corner truth is the projection of the object points with
``cv2.projectPoints`` and nothing else.
"""

from __future__ import annotations

import zlib

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.scene.cameras import SceneCamera, undistort_normalized
from tarmac.scene.render import IR_GAIN, IR_OFFSET, sensor_fpn, apply_ir_sensor, band_radiance


def board_object_points(board: tuple[int, int], square_m: float) -> np.ndarray:
    """Inner-corner coordinates (N, 3) in the board frame, OpenCV's order (x fastest)."""
    nx, ny = board
    j, i = np.mgrid[0:ny, 0:nx]
    return np.column_stack([i.ravel() * square_m, j.ravel() * square_m, np.zeros(nx * ny)]).astype(np.float64)


def _subpixel_rays(camera: SceneCamera, ss: int) -> np.ndarray:
    """(ss*ss, H, W, 2) float32 normalised rays of sub-pixel sample points, cached."""
    key = f"_rig_rays_{ss}"
    r = camera.__dict__.get(key)
    if r is not None:
        return r
    H, W = camera.height, camera.width
    offs = (np.arange(ss) + 0.5) / ss - 0.5
    K = camera.calib.camera_matrix
    out = np.empty((ss * ss, H, W, 2), np.float32)
    u = np.arange(W, dtype=np.float64)
    rows = max(1, 200000 // W)
    k = 0
    for dv in offs:
        for du in offs:
            for v0 in range(0, H, rows):
                v = np.arange(v0, min(H, v0 + rows), dtype=np.float64)
                uu, vv = np.meshgrid(u + du, v + dv)
                x, y = undistort_normalized((uu - K[0, 2]) / K[0, 0], (vv - K[1, 2]) / K[1, 1], camera.calib.dist_coeffs)
                out[k, v0:v0 + len(v), :, 0] = x
                out[k, v0:v0 + len(v), :, 1] = y
            k += 1
    camera.__dict__[key] = out
    return out


def board_rotation(ax: float, ay: float, az: float) -> np.ndarray:
    """Board tilt: ``Rz(az) @ Ry(ay) @ Rx(ax)`` (radians)."""
    R, _ = cv2.Rodrigues(np.array([ax, 0.0, 0.0]))
    Ry, _ = cv2.Rodrigues(np.array([0.0, ay, 0.0]))
    Rz, _ = cv2.Rodrigues(np.array([0.0, 0.0, az]))
    return Rz @ Ry @ R


def board_outline(board, square_m, margin_sq: float) -> np.ndarray:
    """36 points (board frame, z = 0) on a rectangle one square beyond the outer inner
    corners (the edge of the outer squares) plus ``margin_sq`` squares."""
    nx, ny = board
    a = -(1.0 + margin_sq) * square_m
    bx = (nx + margin_sq) * square_m
    by = (ny + margin_sq) * square_m
    s = np.linspace(0, 1, 9)
    pts = np.concatenate([np.column_stack([a + (bx - a) * s, np.full_like(s, a)]),
                          np.column_stack([np.full_like(s, bx), a + (by - a) * s]),
                          np.column_stack([bx - (bx - a) * s, np.full_like(s, by)]),
                          np.column_stack([np.full_like(s, a), by - (by - a) * s])])
    return np.column_stack([pts, np.zeros(len(pts))])


def sample_board_poses(camera: SceneCamera, board, square_m: float, n_views: int, rng: np.random.Generator,
                       max_tilt_deg: float = 40.0, fill=(0.2, 0.7)) -> list[np.ndarray]:
    """Random ``T_camera_board`` (board -> camera) with the whole board (and its frame, plus half
    a square of quiet zone) inside the image, tilts within ``max_tilt_deg`` about the board's
    axes, and the projected board (with its frame) spanning ``fill`` of the image width."""
    K = camera.calib.camera_matrix
    W, H = camera.width, camera.height
    nx, ny = board
    width_m = (nx + 3) * square_m
    centre = np.array([(nx - 1) / 2 * square_m, (ny - 1) / 2 * square_m, 0.0])
    outline = board_outline(board, square_m, 1.5)
    poses = []
    tries = 0
    while len(poses) < n_views:
        tries += 1
        if tries > 200 * n_views:
            raise TarmacError(f"could not place {n_views} chessboard views inside the {camera.name} image")
        ax, ay = np.radians(rng.uniform(-max_tilt_deg, max_tilt_deg, 2))
        az = np.radians(rng.uniform(-20, 20))
        R = board_rotation(ax, ay, az)
        f_fill = rng.uniform(*fill)
        Z = K[0, 0] * width_m / (f_fill * W)
        # aim the board centre at a random direction; bigger boards stay nearer the centre
        spread = 1.0 - 0.8 * f_fill
        xn = rng.uniform(-spread, spread) * (W / 2) / K[0, 0]
        yn = rng.uniform(-spread, spread) * (H / 2) / K[1, 1]
        c_cam = np.array([xn * Z, yn * Z, Z])
        t = c_cam - R @ centre
        Pc = outline @ R.T + t
        if np.any(Pc[:, 2] < 0.05):
            continue
        rvec, _ = cv2.Rodrigues(R)
        uv, _ = cv2.projectPoints(outline, rvec, t, K, camera.calib.dist_coeffs)
        uv = uv.reshape(-1, 2)
        r = np.hypot(Pc[:, 0], Pc[:, 1]) / Pc[:, 2]
        if np.any(r >= camera.r_monotone):
            continue
        if uv[:, 0].min() < 2 or uv[:, 1].min() < 2 or uv[:, 0].max() > W - 3 or uv[:, 1].max() > H - 3:
            continue
        seen = (uv[:, 0].max() - uv[:, 0].min()) / W  # the board's (frame included) share of the width
        if not fill[0] <= seen <= fill[1]:
            continue
        T = np.eye(4)
        T[:3, :3] = R
        T[:3, 3] = t
        poses.append(T)
    return poses


def board_coverage(camera: SceneCamera, T_cb: np.ndarray, board, square_m: float, ss: int):
    """Per-pixel coverage of (dark squares, board incl. frame), each in [0, 1], by supersampling.

    Only the board's pixel bounding box (its projected outline, padded) is sampled.
    """
    rays = _subpixel_rays(camera, ss)
    R = T_cb[:3, :3]
    t = T_cb[:3, 3]
    n = R[:, 2]
    nx, ny = board
    H, W = camera.height, camera.width
    dark = np.zeros((H, W), np.float32)
    onb = np.zeros_like(dark)
    rvec, _ = cv2.Rodrigues(R)
    uv, _ = cv2.projectPoints(board_outline(board, square_m, 0.0), rvec, t, camera.calib.camera_matrix,
                              camera.calib.dist_coeffs)
    uv = uv.reshape(-1, 2)
    u0, v0 = np.maximum(np.floor(uv.min(axis=0)).astype(int) - 3, 0)
    u1, v1 = np.minimum(np.ceil(uv.max(axis=0)).astype(int) + 4, [W, H])
    sub = (slice(v0, v1), slice(u0, u1))
    for k in range(rays.shape[0]):
        x = rays[k][sub][..., 0].astype(np.float64)
        y = rays[k][sub][..., 1].astype(np.float64)
        denom = n[0] * x + n[1] * y + n[2]
        with np.errstate(divide="ignore", invalid="ignore"):
            lam = (n @ t) / denom
        px, py, pz = lam * x - t[0], lam * y - t[1], lam - t[2]
        bx = R[0, 0] * px + R[1, 0] * py + R[2, 0] * pz
        by = R[0, 1] * px + R[1, 1] * py + R[2, 1] * pz
        valid = lam > 0
        i = np.floor(bx / square_m) + 1
        j = np.floor(by / square_m) + 1
        in_sq = valid & (i >= 0) & (i <= nx) & (j >= 0) & (j <= ny)
        in_board = valid & (i >= -1) & (i <= nx + 1) & (j >= -1) & (j <= ny + 1)
        dark[sub] += in_sq & (np.mod(i + j, 2) == 0)
        onb[sub] += in_board
    return dark / rays.shape[0], onb / rays.shape[0]


def render_rig_view(camera: SceneCamera, T_camera_board: np.ndarray, *, board=(9, 6), square_m: float,
                    rng: np.random.Generator, ss: int = 3) -> np.ndarray:
    """One anti-aliased view of the board (vis: uint8 RGB, ir: uint16 counts)."""
    dark, onb = board_coverage(camera, T_camera_board, board, square_m, ss)
    H, W = camera.height, camera.width
    v, u = np.mgrid[0:H, 0:W].astype(np.float32)
    shading = 1.0 - 0.15 * (((u - W / 2) / W) ** 2 + ((v - H / 2) / H) ** 2)  # lamp falloff
    if camera.band == "vis":
        background = 0.35 + 0.05 * np.sin(u / 37.0) * np.cos(v / 53.0)
        refl = background * (1 - onb) + 0.85 * (onb - dark) + 0.04 * dark
        I = refl * shading
        I = I + rng.standard_normal((H, W)).astype(np.float32) * np.sqrt(0.003 ** 2 * I + 0.002 ** 2)
        g = np.round(255 * np.clip(I, 0, 1) ** (1 / 2.2)).astype(np.uint8)
        return np.repeat(g[..., None], 3, axis=2)
    # heated PCB: copper (frame + light squares) at 325 K, eps 0.6 (tinned); FR4 at 299 K, eps 0.9;
    # shot outdoors against a sunlit wall at 303 K (warmer than the FR4, so the dark squares are
    # darker than the background, as on a printed board); the board reflects a 295 K surround
    room = band_radiance(295.0)
    L_cu = 0.6 * band_radiance(325.0) + 0.4 * room
    L_fr4 = 0.9 * band_radiance(299.0) + 0.1 * room
    L = band_radiance(303.0) * (1 - onb) + L_cu * (onb - dark) + L_fr4 * dark
    L = cv2.GaussianBlur(L.astype(np.float64), (0, 0), 0.9)  # heat spreading in the board + optics
    _, _, vig = sensor_fpn(camera)
    return apply_ir_sensor(camera, IR_OFFSET + IR_GAIN * L * vig, rng, 1.5)


def render_rig_views(camera: SceneCamera, *, board=(9, 6), square_m: float | None = None, n_views: int = 15,
                     seed: int = 0, ss: int = 3):
    """Chessboard views with truth: list of ``(image, T_camera_board, corners_px_truth)``.

    ``square_m`` defaults to 40 mm for the visible camera's printed board and 30 mm for the LWIR
    camera's PCB. ``corners_px_truth`` is (N, 2), OpenCV's object-point order
    (:func:`board_object_points`).
    """
    nx, ny = board
    if nx < 2 or ny < 2:
        raise TarmacError(f"chessboard needs at least 2x2 inner corners, got {board}")
    if square_m is None:
        square_m = 0.04 if camera.band == "vis" else 0.03
    if not square_m > 0:
        raise TarmacError(f"square size must be positive, got {square_m}")
    if n_views < 1:
        raise TarmacError(f"n_views must be >= 1, got {n_views}")
    rng = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(camera.name.encode())]))
    poses = sample_board_poses(camera, board, square_m, n_views, rng)
    obj = board_object_points(board, square_m)
    out = []
    for T in poses:
        img = render_rig_view(camera, T, board=board, square_m=square_m, rng=rng, ss=ss)
        rvec, _ = cv2.Rodrigues(T[:3, :3])
        uv, _ = cv2.projectPoints(obj, rvec, T[:3, 3], camera.calib.camera_matrix, camera.calib.dist_coeffs)
        out.append((img, T, uv.reshape(-1, 2)))
    return out
