"""Ground-plane homographies (thesis §2.9.2, eq. 2.24–2.27; §5.5.1, Tables 5.3–5.4).

Conventions (those of the synthetic sequences, ``docs/scene.md``):

* vehicle frame: ``x`` forward, ``y`` left, ``z`` up, the ground is ``z = 0``;
* camera frame: OpenCV (``x`` right, ``y`` down, ``z`` forward);
* ``T_vehicle_camera`` maps camera points to vehicle points (4×4, metres);
* a homography ``H`` "from view 1 to view 2" maps pixel coordinates of view 1 to those of
  view 2 (``cv2.warpPerspective(img1, H, size)`` then lines up with view 2) — the meaning of
  ``H.txt`` in ``tarmac warp``.

Pixel coordinates are OpenCV's: the centre of pixel ``(u, v)`` is at ``(u, v)``.
"""

from __future__ import annotations

import numpy as np

from tarmac.errors import TarmacError


def _as_h(h, name: str = "H") -> np.ndarray:
    h = np.asarray(h, dtype=np.float64)
    if h.shape != (3, 3) or not np.all(np.isfinite(h)):
        raise TarmacError(f"{name} must be a finite 3x3 matrix, got shape {h.shape}")
    if abs(np.linalg.det(h)) < 1e-300 or np.linalg.cond(h) > 1e15:
        raise TarmacError(f"{name} is singular")
    return h


def normalize(h) -> np.ndarray:
    """Scale ``h`` by a positive factor so that ``|h[2, 2]| = 1`` (unit norm if ``h33 = 0``).

    The sign is kept: it says which side of the horizon is in front (``w > 0``), which the warp
    core and :func:`homography_maps` use to leave the back side unfilled.
    """
    h = np.asarray(h, dtype=np.float64)
    return h / abs(h[2, 2]) if abs(h[2, 2]) > 1e-12 * np.abs(h).max() else h / np.linalg.norm(h)


def apply(h, pts) -> np.ndarray:
    """Map N×2 points through ``h`` (with the projective division)."""
    pts = np.asarray(pts, dtype=np.float64).reshape(-1, 2)
    q = np.c_[pts, np.ones(len(pts))] @ np.asarray(h, dtype=np.float64).T
    return q[:, :2] / q[:, 2:3]


def plane_to_image(camera_matrix, T_vehicle_camera, T_world_vehicle=None) -> np.ndarray:
    """Homography from ground coordinates ``(X, Y, 1)`` (z = 0) to pixel coordinates.

    ``G = K [r1 r2 t]`` with ``[R | t]`` the world→camera transform (eq. 2.22–2.23); the
    ground is the world's ``z = 0`` plane, or the vehicle's when ``T_world_vehicle`` is None.
    """
    K = np.asarray(camera_matrix, dtype=np.float64).reshape(3, 3)
    T_wc = np.asarray(T_vehicle_camera, dtype=np.float64).reshape(4, 4)
    if T_world_vehicle is not None:
        T_wc = np.asarray(T_world_vehicle, dtype=np.float64).reshape(4, 4) @ T_wc
    T_cw = np.linalg.inv(T_wc)
    return K @ np.c_[T_cw[:3, 0], T_cw[:3, 1], T_cw[:3, 3]]


def ground_homography(K1, T_vehicle_camera1, T_world_vehicle1,
                      K2, T_vehicle_camera2, T_world_vehicle2) -> np.ndarray:
    """Ground-plane homography from view 1 to view 2 (eq. 2.25).

    ``T_ipm = K2 [r1 r2 t]_2 ([r1 r2 t]_1)^-1 K1^-1``: a pixel of view 1 that sees a ground
    point goes to the pixel of view 2 that sees the same point. Mono IPM uses one camera at two
    vehicle poses; stereo IPM two cameras at one pose (``T_world_vehicle`` the same, e.g. the
    identity).
    """
    g1 = plane_to_image(K1, T_vehicle_camera1, T_world_vehicle1)
    g2 = plane_to_image(K2, T_vehicle_camera2, T_world_vehicle2)
    return normalize(g2 @ np.linalg.inv(g1))


def planar_motion(dx: float, dy: float, dyaw: float) -> np.ndarray:
    """3×3 ground-plane transform of a vehicle that moved by ``(dx, dy)`` m and turned ``dyaw``.

    Maps ground coordinates in the *new* vehicle frame to the *old* one (the new pose seen from
    the old): ``p_old = [[c, -s, dx], [s, c, dy], [0, 0, 1]] p_new``.
    """
    c, s = np.cos(dyaw), np.sin(dyaw)
    return np.array([[c, -s, dx], [s, c, dy], [0.0, 0.0, 1.0]])


class PlanarMotionHomography:
    """Yaw-only form of eq. 2.25 (Table 5.4): flat ground, no pitch or roll between frames.

    The camera's plane→image homography ``G`` and its inverse are computed once; each frame
    then costs one sine, one cosine and two 3×3 products (no matrix inversion):
    ``H(prev → cur) = G · M⁻¹ · G⁻¹``, with ``M⁻¹`` the inverse planar motion in closed form.
    """

    def __init__(self, camera_matrix, T_vehicle_camera):
        self.G = plane_to_image(camera_matrix, T_vehicle_camera)
        self.G_inv = np.linalg.inv(self.G)

    def __call__(self, dx: float, dy: float, dyaw: float) -> np.ndarray:
        """Homography from the previous frame's pixels to the current frame's.

        ``(dx, dy, dyaw)``: the current vehicle pose in the previous vehicle frame.
        """
        c, s = np.cos(dyaw), np.sin(dyaw)
        # inverse of planar_motion in closed form: p_new = R^T (p_old - d)
        m_inv = np.array([[c, s, -(c * dx + s * dy)], [-s, c, s * dx - c * dy], [0.0, 0.0, 1.0]])
        return normalize(self.G @ m_inv @ self.G_inv)


def relative_planar_motion(T_world_vehicle_prev, T_world_vehicle_cur) -> tuple[float, float, float]:
    """``(dx, dy, dyaw)`` of the current pose in the previous vehicle frame (planar part)."""
    T = np.linalg.inv(np.asarray(T_world_vehicle_prev, float)) @ np.asarray(T_world_vehicle_cur, float)
    return float(T[0, 3]), float(T[1, 3]), float(np.arctan2(T[1, 0], T[0, 0]))


def odometry_motion(speed, yaw_rate, dt: float) -> tuple[float, float, float]:
    """Planar motion over ``dt`` from forward speed and yaw rate (constant-turn arc)."""
    v, w = float(speed), float(yaw_rate)
    th = w * dt
    if abs(th) < 1e-9:
        return v * dt, 0.0, th
    r = v / w
    return r * np.sin(th), r * (1.0 - np.cos(th)), th


def homography_dlt(src, dst, *, weights=None) -> np.ndarray:
    """Homography from ≥ 4 point correspondences by least squares with ``h33 = 1`` (eq. 2.27).

    Each pair ``(x, y) → (u, v)`` gives two rows of the 8-unknown system
    ``[x y 1 0 0 0 −ux −uy] h = u``, ``[0 0 0 x y 1 −vx −vy] h = v``. The points are first
    shifted and scaled (Hartley's normalisation) so the system is well conditioned; the
    constraint ``h33 = 1`` is applied in the normalised frame, as eq. 2.27 does in pixels.
    """
    src = np.asarray(src, dtype=np.float64).reshape(-1, 2)
    dst = np.asarray(dst, dtype=np.float64).reshape(-1, 2)
    if len(src) != len(dst):
        raise TarmacError(f"homography: {len(src)} source points but {len(dst)} destination points")
    if len(src) < 4:
        raise TarmacError(f"homography: need at least 4 correspondences, got {len(src)}")
    if not (np.all(np.isfinite(src)) and np.all(np.isfinite(dst))):
        raise TarmacError("homography: non-finite point coordinates")

    def norm_t(p):
        c = p.mean(axis=0)
        d = np.sqrt(((p - c) ** 2).sum(axis=1)).mean()
        s = np.sqrt(2.0) / d if d > 0 else 1.0
        return np.array([[s, 0, -s * c[0]], [0, s, -s * c[1]], [0, 0, 1.0]])

    ts, td = norm_t(src), norm_t(dst)
    ps, pd = apply(ts, src), apply(td, dst)
    x, y, u, v = ps[:, 0], ps[:, 1], pd[:, 0], pd[:, 1]
    n = len(x)
    a = np.zeros((2 * n, 8))
    a[0::2, 0], a[0::2, 1], a[0::2, 2] = x, y, 1.0
    a[0::2, 6], a[0::2, 7] = -u * x, -u * y
    a[1::2, 3], a[1::2, 4], a[1::2, 5] = x, y, 1.0
    a[1::2, 6], a[1::2, 7] = -v * x, -v * y
    b = np.empty(2 * n)
    b[0::2], b[1::2] = u, v
    if weights is not None:
        w = np.repeat(np.sqrt(np.asarray(weights, dtype=np.float64).ravel()), 2)
        a, b = a * w[:, None], b * w
    if np.linalg.matrix_rank(a) < 8:
        raise TarmacError("homography: degenerate correspondences (collinear points?)")
    h, *_ = np.linalg.lstsq(a, b, rcond=None)
    hn = np.append(h, 1.0).reshape(3, 3)
    return normalize(np.linalg.inv(td) @ hn @ ts)


def transfer_error(h, src, dst) -> np.ndarray:
    """Per-point distance ``|H·src − dst|`` in pixels."""
    return np.linalg.norm(apply(h, src) - np.asarray(dst, float).reshape(-1, 2), axis=1)


class BirdsEye:
    """Bird's-eye view of a ground rectangle in the vehicle frame at a metric resolution.

    The output image looks down on ``x_range = (x_min, x_max)`` metres ahead and
    ``y_range = (y_min, y_max)`` metres to the left of the vehicle origin: the top row is the
    farthest (``x_max``), the left column the leftmost (``y_max``), one pixel is
    ``resolution`` metres square, and the centre of output pixel ``(u, v)`` is the ground point
    ``(x_max − (v + ½)·r, y_max − (u + ½)·r)``.
    """

    def __init__(self, x_range=(2.0, 42.0), y_range=(-10.0, 10.0), resolution: float = 0.05):
        x_min, x_max = (float(a) for a in x_range)
        y_min, y_max = (float(a) for a in y_range)
        r = float(resolution)
        if not (r > 0 and x_max > x_min and y_max > y_min):
            raise TarmacError(f"bird's eye: need x_min < x_max, y_min < y_max, resolution > 0 "
                              f"(got x {x_range}, y {y_range}, r {resolution})")
        self.x_range, self.y_range, self.resolution = (x_min, x_max), (y_min, y_max), r
        self.width = int(round((y_max - y_min) / r))
        self.height = int(round((x_max - x_min) / r))
        if self.width < 1 or self.height < 1 or self.width > 2047 or self.height > 4096:
            raise TarmacError(f"bird's eye: output {self.width}x{self.height} px is out of range "
                              "(1..2047 wide, 1..4096 high)")
        # output pixel (u, v, 1) -> ground (X, Y, 1)
        self.A = np.array([[0.0, -r, x_max - 0.5 * r], [-r, 0.0, y_max - 0.5 * r], [0.0, 0.0, 1.0]])

    @property
    def size(self) -> tuple[int, int]:
        """Output ``(width, height)`` in pixels."""
        return self.width, self.height

    def ground_of_pixel(self, uv) -> np.ndarray:
        """Ground ``(X, Y)`` in metres of output pixel coordinates (N×2)."""
        return apply(self.A, uv)

    def pixel_of_ground(self, xy) -> np.ndarray:
        """Output pixel coordinates of ground points ``(X, Y)`` (N×2)."""
        inv = self.__dict__.get("_A_inv")
        if inv is None or inv[0] is not self.A:  # the inverse once (the display asks every frame)
            inv = self.__dict__["_A_inv"] = (self.A, np.linalg.inv(self.A))
        return apply(inv[1], xy)

    def homography(self, camera_matrix, T_vehicle_camera) -> np.ndarray:
        """Source (undistorted camera) → bird's-eye homography, ``cv2.warpPerspective``'s meaning."""
        out_to_src = plane_to_image(camera_matrix, T_vehicle_camera) @ self.A
        return normalize(np.linalg.inv(out_to_src))

    def visible(self, camera_matrix, T_vehicle_camera, image_size) -> np.ndarray:
        """Boolean H×W mask of output pixels whose ground point is in front of the camera
        and inside its (undistorted) image."""
        w, h = image_size
        u, v = np.meshgrid(np.arange(self.width, dtype=np.float64), np.arange(self.height, dtype=np.float64))
        m = plane_to_image(camera_matrix, T_vehicle_camera) @ self.A
        q = np.stack([u.ravel(), v.ravel(), np.ones(u.size)]) .T @ m.T
        ok = q[:, 2] > 1e-9
        with np.errstate(divide="ignore", invalid="ignore"):
            xs, ys = q[:, 0] / q[:, 2], q[:, 1] / q[:, 2]
        ok &= (xs >= 0) & (xs <= w - 1) & (ys >= 0) & (ys <= h - 1)
        return ok.reshape(self.height, self.width)


def homography_maps(h_src_to_out, out_size, *, camera_matrix=None, dist_coeffs=None):
    """Float remap maps (as ``cv2.remap`` takes them) of a homography, optionally through a lens.

    For output pixel ``p`` the undistorted source point is ``q = H⁻¹ p``; with
    ``camera_matrix`` and ``dist_coeffs`` the point is then pushed through the lens model
    (OpenCV's 5-coefficient model, the scene renderer's) into the *raw, distorted* source
    image. So one table both undistorts and warps: stereo IPM's left image (Fig. 5.16) costs
    one remap pass. Points behind the camera (``w ≤ 0``) get −1 (fill).

    Returns ``map_x, map_y`` float32 of shape ``(H, W)`` for ``out_size = (W, H)``.
    """
    h = _as_h(h_src_to_out)
    w_out, h_out = (int(a) for a in out_size)
    m = np.linalg.inv(h)
    u, v = np.meshgrid(np.arange(w_out, dtype=np.float64), np.arange(h_out, dtype=np.float64))
    qx = m[0, 0] * u + m[0, 1] * v + m[0, 2]
    qy = m[1, 0] * u + m[1, 1] * v + m[1, 2]
    qw = m[2, 0] * u + m[2, 1] * v + m[2, 2]
    bad = qw <= 1e-12
    qw = np.where(bad, 1.0, qw)
    xs, ys = qx / qw, qy / qw
    if camera_matrix is not None:
        K = np.asarray(camera_matrix, dtype=np.float64).reshape(3, 3)
        d = np.zeros(5) if dist_coeffs is None else np.asarray(dist_coeffs, dtype=np.float64).ravel()
        d = np.r_[d, np.zeros(max(0, 5 - d.size))][:5]
        k1, k2, p1, p2, k3 = d
        xn = (xs - K[0, 2]) / K[0, 0]
        yn = (ys - K[1, 2]) / K[1, 1]
        # keep the lens polynomial where it is meaningful (far outside the field it folds back)
        r2 = xn * xn + yn * yn
        radial = 1 + k1 * r2 + k2 * r2 * r2 + k3 * r2 ** 3
        xd = xn * radial + 2 * p1 * xn * yn + p2 * (r2 + 2 * xn * xn)
        yd = yn * radial + p1 * (r2 + 2 * yn * yn) + 2 * p2 * xn * yn
        xs = K[0, 0] * xd + K[0, 1] * yd + K[0, 2]
        ys = K[1, 1] * yd + K[1, 2]
        bad |= radial <= 0
    xs = np.where(bad, -1.0, xs)
    ys = np.where(bad, -1.0, ys)
    return xs.astype(np.float32), ys.astype(np.float32)


def homography_table(h_src_to_out, out_size, *, camera_matrix=None, dist_coeffs=None,
                     n_lines: int = 256, fill_beyond_reach: bool = False) -> np.ndarray:
    """Remap-core coefficient table (``tarmac.models.remap.encode_maps``) of
    :func:`homography_maps`: distortion correction and homography in one table."""
    from tarmac.models.remap import encode_maps

    mx, my = homography_maps(h_src_to_out, out_size, camera_matrix=camera_matrix, dist_coeffs=dist_coeffs)
    return encode_maps(mx, my, n_lines=n_lines, fill_beyond_reach=fill_beyond_reach)


def load_homography(path) -> np.ndarray:
    """Read a 3×3 text matrix (whitespace or comma separated; ``#`` comments)."""
    from pathlib import Path

    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise TarmacError(f"{p}: cannot read homography ({exc.strerror})") from None
    rows = []
    for line in text.splitlines():
        line = line.split("#", 1)[0].replace(",", " ").strip()
        if line:
            try:
                rows.append([float(a) for a in line.split()])
            except ValueError:
                raise TarmacError(f"{p}: not a number in line {line!r}") from None
    try:
        h = np.array(rows, dtype=np.float64)
    except ValueError:
        raise TarmacError(f"{p}: rows of different lengths") from None
    if h.shape != (3, 3):
        raise TarmacError(f"{p}: expected a 3x3 matrix, got {h.shape}")
    return _as_h(h, str(p))


def save_homography(path, h) -> None:
    """Write a 3×3 matrix as text (``load_homography`` reads it back exactly)."""
    np.savetxt(path, _as_h(h), fmt="%.17g")


def rotation_about(center, angle_rad: float, scale: float = 1.0, shift=(0.0, 0.0)) -> np.ndarray:
    """Similarity that rotates by ``angle_rad`` about ``center`` (pixels), scales and shifts."""
    cx, cy = center
    c, s = scale * np.cos(angle_rad), scale * np.sin(angle_rad)
    return np.array([[c, -s, cx - c * cx + s * cy + shift[0]], [s, c, cy - s * cx - c * cy + shift[1]], [0, 0, 1.0]])


def tilt(size, pitch_rad: float, yaw_rad: float = 0.0, f: float | None = None) -> np.ndarray:
    """Perspective of an image seen by a camera rotated by pitch/yaw about its centre
    (``H = K R K⁻¹``), shifted so the image centre stays in place: the keystone of a tilted
    view."""
    w, h = size
    f = float(f if f is not None else max(w, h))
    K = np.array([[f, 0, (w - 1) / 2], [0, f, (h - 1) / 2], [0, 0, 1.0]])
    cp, sp, cy, sy = np.cos(pitch_rad), np.sin(pitch_rad), np.cos(yaw_rad), np.sin(yaw_rad)
    R = np.array([[1, 0, 0], [0, cp, -sp], [0, sp, cp]]) @ np.array([[cy, 0, sy], [0, 1, 0], [-sy, 0, cy]])
    h_rot = K @ R @ np.linalg.inv(K)
    c = apply(h_rot, [[(w - 1) / 2, (h - 1) / 2]])[0]
    back = np.array([[1, 0, (w - 1) / 2 - c[0]], [0, 1, (h - 1) / 2 - c[1]], [0, 0, 1.0]])
    return normalize(back @ h_rot)


def random_homography(kind: str, size, rng: np.random.Generator) -> np.ndarray:
    """A random test homography for an image of ``size = (W, H)``.

    ``kind``: ``"rotation"`` (±8°, scale 0.9–1.1, shift a few pixels), ``"perspective"`` (a
    random 4-corner perturbation of up to 12 % of the size), ``"birdseye"`` (strong keystone:
    a 25–40° pitch, the top of the output stretched), ``"far"`` (a vertical shift of 60–90 %
    of the height: rows beyond any small cache's reach).
    """
    w, h = size
    c = ((w - 1) / 2, (h - 1) / 2)
    if kind == "rotation":
        return rotation_about(c, np.radians(rng.uniform(-8, 8)), rng.uniform(0.9, 1.1), rng.uniform(-3, 3, 2))
    if kind == "perspective":
        src = np.array([[0, 0], [w - 1, 0], [w - 1, h - 1], [0, h - 1]], dtype=np.float64)
        dst = src + rng.uniform(-0.12, 0.12, (4, 2)) * [w, h]
        return homography_dlt(src, dst)
    if kind == "birdseye":
        return tilt(size, np.radians(rng.uniform(25, 40)) * rng.choice([-1, 1]), np.radians(rng.uniform(-5, 5)),
                    f=max(w, h) * rng.uniform(0.8, 1.2))
    if kind == "far":
        return rotation_about(c, np.radians(rng.uniform(-2, 2)), 1.0, (rng.uniform(-2, 2), rng.choice([-1, 1]) * rng.uniform(0.6, 0.9) * h))
    raise ValueError(f"unknown kind {kind!r}")


def cache_row_offset(h_src_to_out, out_size, src_size, n_lines: int = 256):
    """Place an output image lower in the warp core's frame so its rows reach their sources.

    The warp core serves output row ``y`` from source rows ``y − REACH_UP … y + REACH_DOWN``
    (``N_LINES/2 − 1``, ``N_LINES/2 − 2``). A bird's-eye view reads source rows far below its
    own row numbers (a forward camera's ground fills the lower half of the image), so most of it
    would be filled. Shifting the output down by ``offset`` rows (``H' = T(0, offset) · H``,
    frame ``W × (offset + H_out)``, then cropping rows ``offset …``) centres the needed rows on
    the cache. Returns ``(H', frame_size, offset, fits)``; ``fits`` is False when the spread of
    source rows over the output exceeds the cache (then a larger ``n_lines`` is needed).
    """
    h = _as_h(h_src_to_out)
    w_out, h_out = (int(a) for a in out_size)
    ws, hs = (int(a) for a in src_size)
    up, down = n_lines // 2 - 1, n_lines // 2 - 2
    m = np.linalg.inv(h)
    u, v = np.meshgrid(np.arange(w_out, dtype=np.float64), np.arange(h_out, dtype=np.float64))
    q = np.stack([u, v, np.ones_like(u)], -1) @ m.T
    front = q[..., 2] > 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        xs, ys = q[..., 0] / q[..., 2], q[..., 1] / q[..., 2]
    ok = front & (xs >= 0) & (xs <= ws - 1) & (ys >= 0) & (ys <= hs - 1)
    if not ok.any():
        return h, (w_out, h_out), 0, True
    dy = np.floor(ys[ok]) - v[ok]
    lo, hi = dy.min(), dy.max()
    # smallest offset that brings the largest dy within REACH_DOWN (never negative: the frame
    # only grows), then centred if there is room
    offset = int(max(0, np.ceil(hi - down)))
    fits = (hi - offset) <= down and (lo - offset) >= -up
    shift = np.array([[1.0, 0, 0], [0, 1.0, offset], [0, 0, 1.0]])
    return shift @ h, (w_out, h_out + offset), offset, bool(fits)
