"""Cameras of the synthetic scene: OpenCV pinhole + 5-coefficient distortion (or the fisheye model
for the camera belt, 4 coefficients), mounted on the vehicle.

Frames (see ``docs/scene.md``, section *Renderer*):

* world: flat ground ``z = 0``, ``z`` up, right-handed;
* vehicle: ``x`` forward, ``y`` left, ``z`` up, origin on the ground under the vehicle;
  a pose is ``T_world_vehicle`` (4x4, vehicle -> world);
* camera: OpenCV (``x`` right, ``y`` down, ``z`` forward); ``T_vehicle_camera`` maps camera -> vehicle.

Projection is exactly ``cv2.projectPoints`` with the camera's ``CameraCalibration`` (eq. 2.2 and the
sixth-order radial + tangential model of §2.3), so a calibration file written with
``save_calibration`` describes the rendered images exactly. The renderer needs the inverse
mapping, one ray per pixel centre; :meth:`SceneCamera.rays` undistorts every pixel centre by
Newton iterations to better than 1e-6 px and caches the result.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

from tarmac.calib import lens
from tarmac.calib.camfile import CameraCalibration
from tarmac.errors import TarmacError

#: Barrel distortion of the visible camera at the image corner (the thesis's camera, §5.9.1.7):
#: ``D = 1 - r_d / r_u`` where ``r_d`` is the normalised distorted radius of the outer image
#: corner (pixel coordinate (-0.5, -0.5) in OpenCV's pixel-centre convention) and ``r_u`` the
#: pinhole radius of the ray that lands there.
VIS_CORNER_DISTORTION = 0.28


def _fisheye_theta_d(theta, d):
    k1, k2, k3, k4 = d
    t2 = theta * theta
    return theta * (1.0 + t2 * (k1 + t2 * (k2 + t2 * (k3 + t2 * k4))))


def distort(x, y, d):
    """The lens model on normalised pinhole coordinates: OpenCV's 5-coefficient model (same
    formula as ``cv2.projectPoints``), or, for 4 coefficients, OpenCV's fisheye model (same
    formula as ``cv2.fisheye.projectPoints``: ``θ = atan(r)``, ``r_d = θ_d``)."""
    if len(d) == 4:
        x = np.asarray(x, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        r = np.hypot(x, y)
        theta = np.arctan(r)
        with np.errstate(divide="ignore", invalid="ignore"):
            s = np.where(r > 1e-12, _fisheye_theta_d(theta, d) / r, 1.0)
        return x * s, y * s
    k1, k2, p1, p2, k3 = d
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    xd = x * radial + 2.0 * p1 * x * y + p2 * (r2 + 2.0 * x * x)
    yd = y * radial + p1 * (r2 + 2.0 * y * y) + 2.0 * p2 * x * y
    return xd, yd


def _distort_jacobian(x, y, d):
    k1, k2, p1, p2, k3 = d
    r2 = x * x + y * y
    radial = 1.0 + r2 * (k1 + r2 * (k2 + r2 * k3))
    dradial_dr2 = k1 + r2 * (2.0 * k2 + 3.0 * r2 * k3)
    dxx = radial + 2.0 * x * x * dradial_dr2 + 2.0 * p1 * y + 6.0 * p2 * x
    dxy = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y
    dyx = 2.0 * x * y * dradial_dr2 + 2.0 * p1 * x + 2.0 * p2 * y
    dyy = radial + 2.0 * y * y * dradial_dr2 + 6.0 * p1 * y + 2.0 * p2 * x
    return dxx, dxy, dyx, dyy


def undistort_normalized(xd: np.ndarray, yd: np.ndarray, dist: np.ndarray, *, tol: float = 1e-10, max_iter: int = 50):
    """Invert the distortion model by Newton's method on normalised coordinates.

    ``tol`` is in normalised units (1e-10 x focal ~ 1e-7 px). The start point is the distorted
    point itself, which converges for any monotone radial model inside its monotone range.
    """
    xd = np.asarray(xd, dtype=np.float64)
    yd = np.asarray(yd, dtype=np.float64)
    if len(dist) == 4:
        return _undistort_fisheye(xd, yd, dist, tol, max_iter)
    x = xd.copy()
    y = yd.copy()
    for _ in range(max_iter):
        fx, fy = distort(x, y, dist)
        ex = fx - xd
        ey = fy - yd
        if np.max(np.abs(ex), initial=0.0) < tol and np.max(np.abs(ey), initial=0.0) < tol:
            break
        a, b, c, e = _distort_jacobian(x, y, dist)
        det = a * e - b * c
        x = x - (e * ex - b * ey) / det
        y = y - (a * ey - c * ex) / det
    return x, y


def _undistort_fisheye(xd, yd, d, tol, max_iter):
    """Fisheye inverse: Newton on ``θ_d(θ) = r_d`` (radial only), then ``r = tan θ``."""
    rd = np.hypot(xd, yd)
    th = rd.copy()
    k1, k2, k3, k4 = d
    for _ in range(max_iter):
        e = _fisheye_theta_d(th, d) - rd
        if np.max(np.abs(e), initial=0.0) < tol:
            break
        t2 = th * th
        de = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)))
        th = th - e / de
    th = np.clip(th, 0.0, np.radians(89.9))
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(rd > 1e-12, np.tan(th) / rd, 1.0)
    return xd * s, yd * s


def monotone_radius(dist: np.ndarray, r_search: float = 4.0) -> float:
    """Largest pinhole radius up to which ``r -> r * radial(r)`` is increasing.

    Points projecting beyond it fold back into the image under the polynomial model (a
    property of the model, not of a lens); :meth:`SceneCamera.project` reports them invisible.
    """
    if len(dist) == 4:  # fisheye: θ_d increasing, and θ below 89° (rays stored with z = 1)
        th = np.linspace(0.0, np.radians(89.0), 40001)
        k1, k2, k3, k4 = dist
        t2 = th * th
        deriv = 1.0 + t2 * (3.0 * k1 + t2 * (5.0 * k2 + t2 * (7.0 * k3 + t2 * 9.0 * k4)))
        bad = np.nonzero(deriv <= 0.0)[0]
        return float(np.tan(th[bad[0] - 1] if bad.size else th[-1]))
    k1, k2, _, _, k3 = dist
    r = np.linspace(0.0, r_search, 40001)
    r2 = r * r
    deriv = 1.0 + 3.0 * k1 * r2 + 5.0 * k2 * r2 * r2 + 7.0 * k3 * r2 * r2 * r2
    bad = np.nonzero(deriv <= 0.0)[0]
    return float(r[bad[0] - 1]) if bad.size else float(r_search)


def look_rotation(forward_vehicle, down_hint=(0.0, 0.0, -1.0)) -> np.ndarray:
    """Rotation camera -> vehicle for a camera whose optical axis points along ``forward_vehicle``."""
    z = np.asarray(forward_vehicle, dtype=np.float64)
    z = z / np.linalg.norm(z)
    down = np.asarray(down_hint, dtype=np.float64)
    y = down - np.dot(down, z) * z
    y /= np.linalg.norm(y)
    x = np.cross(y, z)
    return np.column_stack([x, y, z])


def make_transform(R: np.ndarray, t) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = R
    T[:3, 3] = np.asarray(t, dtype=np.float64)
    return T


@dataclass
class SceneCamera:
    """One camera of the rig: intrinsics, mount and spectral band ("vis" or "ir")."""

    name: str
    calib: CameraCalibration
    T_vehicle_camera: np.ndarray
    band: str
    _rays: np.ndarray | None = field(default=None, init=False, repr=False, compare=False)

    def __post_init__(self):
        if self.band not in ("vis", "ir"):
            raise TarmacError(f"camera {self.name}: band must be 'vis' or 'ir', got {self.band!r}")
        self.T_vehicle_camera = np.asarray(self.T_vehicle_camera, dtype=np.float64).reshape(4, 4)
        self.r_monotone = monotone_radius(self.calib.dist_coeffs)

    @property
    def width(self) -> int:
        return self.calib.width

    @property
    def height(self) -> int:
        return self.calib.height

    def scaled(self, factor: float, name: str | None = None) -> "SceneCamera":
        """The same lens and mount on a sensor ``factor`` times smaller/larger (for lean tests).

        Pixel coordinates scale about the outer image corner, so ``(u + 0.5) * factor - 0.5``.
        """
        K = self.calib.camera_matrix.copy()
        K[0, 0] *= factor
        K[1, 1] *= factor
        K[0, 2] = (K[0, 2] + 0.5) * factor - 0.5
        K[1, 2] = (K[1, 2] + 0.5) * factor - 0.5
        size = (int(round(self.width * factor)), int(round(self.height * factor)))
        cal = CameraCalibration(K, self.calib.dist_coeffs.copy(), size, model=self.calib.model)
        return SceneCamera(name or self.name, cal, self.T_vehicle_camera.copy(), self.band)

    def T_world_camera(self, T_world_vehicle: np.ndarray) -> np.ndarray:
        return np.asarray(T_world_vehicle, dtype=np.float64) @ self.T_vehicle_camera

    def project(self, points_world, T_world_vehicle):
        """Project world points; returns ``(uv (N,2), depth_z (N,), visible_mask (N,))``.

        ``uv`` is what ``cv2.projectPoints`` returns for the same pose and calibration;
        ``depth_z`` is the camera-frame ``z``; ``visible_mask`` is true for points in front of
        the camera (z > 1 cm), inside the model's monotone radius and inside the image
        (pixel centres at integer coordinates, the image spans [-0.5, W-0.5) x [-0.5, H-0.5)).
        """
        P = np.asarray(points_world, dtype=np.float64).reshape(-1, 3)
        T_cw = np.linalg.inv(self.T_world_camera(T_world_vehicle))
        Pc = P @ T_cw[:3, :3].T + T_cw[:3, 3]
        z = Pc[:, 2]
        if P.shape[0] == 0:
            return np.zeros((0, 2)), np.zeros(0), np.zeros(0, dtype=bool)
        rvec, _ = cv2.Rodrigues(T_cw[:3, :3])
        uv = lens.project_points(P, rvec, np.ascontiguousarray(T_cw[:3, 3]), self.calib.camera_matrix,
                                 self.calib.dist_coeffs, self.calib.model)
        with np.errstate(divide="ignore", invalid="ignore"):
            r = np.hypot(Pc[:, 0], Pc[:, 1]) / z
        vis = (z > 0.01) & (r < self.r_monotone)
        vis &= (uv[:, 0] >= -0.5) & (uv[:, 0] < self.width - 0.5)
        vis &= (uv[:, 1] >= -0.5) & (uv[:, 1] < self.height - 0.5)
        return uv, z, vis

    def undistort_pixels(self, u, v):
        """Normalised pinhole coordinates ``(x, y)`` (ray ``(x, y, 1)``) of pixel positions ``(u, v)``."""
        K = self.calib.camera_matrix
        xd = (np.asarray(u, dtype=np.float64) - K[0, 2]) / K[0, 0]
        yd = (np.asarray(v, dtype=np.float64) - K[1, 2]) / K[1, 1]
        return undistort_normalized(xd, yd, self.calib.dist_coeffs)

    def rays(self) -> np.ndarray:
        """Camera-frame ray of every pixel centre, (H, W, 3) float64 with ``z = 1``.

        With ``z = 1`` the ray parameter of a hit is its depth along the optical axis.
        Computed once per camera and cached.
        """
        if self._rays is None:
            v, u = np.mgrid[0:self.height, 0:self.width].astype(np.float64)
            x, y = self.undistort_pixels(u, v)
            r = np.empty((self.height, self.width, 3))
            r[..., 0] = x
            r[..., 1] = y
            r[..., 2] = 1.0
            self._rays = r
        return self._rays


def _vis_intrinsics():
    w, h, f = 960, 720, 740.0
    cx, cy = (w - 1) / 2.0, (h - 1) / 2.0
    k1 = -0.248
    # k2 chosen so that the corner distortion is exactly VIS_CORNER_DISTORTION (definition above):
    # radial(r_u) = r_d / r_u = 1 - D at r_u = r_d / (1 - D).
    r_d = np.hypot(w / 2.0, h / 2.0) / f
    r_u = r_d / (1.0 - VIS_CORNER_DISTORTION)
    k2 = ((1.0 - VIS_CORNER_DISTORTION) - 1.0 - k1 * r_u**2) / r_u**4
    K = np.array([[f, 0, cx], [0, f, cy], [0, 0, 1.0]])
    return CameraCalibration(K, [k1, k2, 0.0, 0.0, 0.0], (w, h))


def default_vis_camera() -> SceneCamera:
    """NIT-like 960x720 visible camera: ~73x55 deg field, 28 % barrel distortion at the corner.

    Mounted 1.6 m above the ground, 1.5 m ahead of the vehicle origin, pitched 6 deg down.
    """
    pitch = np.radians(6.0)
    R = look_rotation([np.cos(pitch), 0.0, -np.sin(pitch)])
    return SceneCamera("vis", _vis_intrinsics(), make_transform(R, [1.5, 0.0, 1.6]), "vis")


#: Default baseline (m) of the optional right visible camera: the thesis's stereo rigs (§4.6)
#: use a few decimetres; 0.3 m gives 7 px of disparity at 30 m with f = 740 px.
DEFAULT_VIS_BASELINE = 0.3


def default_vis_right_camera(baseline: float = DEFAULT_VIS_BASELINE) -> SceneCamera:
    """Second visible camera for stereo: the visible camera's twin (same lens, same pitch),
    ``baseline`` metres to its right (vehicle ``−y``), optical axes parallel."""
    if not 0.01 <= float(baseline) <= 5.0:
        raise TarmacError(f"stereo baseline must be within 0.01 .. 5 m (got {baseline})")
    left = default_vis_camera()
    T = left.T_vehicle_camera.copy()
    T[1, 3] -= float(baseline)
    return SceneCamera("vis_right", _vis_intrinsics(), T, "vis")


def default_ir_camera() -> SceneCamera:
    """FLIR-ATS-like 1024x768 LWIR camera (12 mm lens, 17 um pitch -> f = 706 px, §5.9.1.7).

    Milder distortion than the visible camera, principal point off-centre; mounted 0.4 m to
    the right of and 0.15 m above the visible camera, pitched 5 deg down with 0.5 deg of yaw
    toward the centre, so the rig has a real baseline (fusion ghosts off the ground, §2.7).
    """
    K = np.array([[706.0, 0, 515.3], [0, 706.0, 380.8], [0, 0, 1.0]])
    cal = CameraCalibration(K, [-0.085, 0.012, 0.0, 0.0, 0.0], (1024, 768))
    pitch = np.radians(5.0)
    yaw = np.radians(0.5)
    fwd = [np.cos(pitch) * np.cos(yaw), np.cos(pitch) * np.sin(yaw), -np.sin(pitch)]
    R = look_rotation(fwd)
    return SceneCamera("ir", cal, make_transform(R, [1.5, -0.4, 1.75]), "ir")


def corner_distortion(camera: SceneCamera) -> float:
    """Measured ``D = 1 - r_d / r_u`` at the outer image corner (-0.5, -0.5) (see module constant)."""
    K = camera.calib.camera_matrix
    x, y = camera.undistort_pixels(np.array([-0.5]), np.array([-0.5]))
    xd = (-0.5 - K[0, 2]) / K[0, 0]
    yd = (-0.5 - K[1, 2]) / K[1, 1]
    return float(1.0 - np.hypot(xd, yd) / np.hypot(x[0], y[0]))


# --------------------------------------------------------------------------- camera belt

#: The four cameras of the camera belt (§4.5.2, Fig. 5.19), in their sequence folder names.
BELT_CAMERAS = ("belt_front", "belt_rear", "belt_left", "belt_right")
#: Belt mount: height of the cameras above the ground (m), their pitch below the horizon (deg),
#: and the half length / half width of the vehicle body they sit on (m).
BELT_HEIGHT, BELT_PITCH_DEG, BELT_HALF_LENGTH, BELT_HALF_WIDTH = 2.0, 35.0, 2.0, 1.0


def _belt_intrinsics():
    # 640 x 480, fisheye (equidistant + small higher-order terms): 136 deg x 102 deg field,
    # the image corner 83 deg off axis (inside the 89 deg a z = 1 ray can hold)
    w, h, f = 640, 480, 270.0
    K = np.array([[f, 0, (w - 1) / 2.0], [0, f, (h - 1) / 2.0], [0, 0, 1.0]])
    return CameraCalibration(K, [0.015, -0.004, 0.0008, -0.0001], (w, h), model="fisheye")


def default_belt_camera(name: str) -> SceneCamera:
    """One camera of the belt: 640x480 visible, fisheye lens, ``BELT_HEIGHT`` m up on the
    middle of one side of a ``2 BELT_HALF_LENGTH x 2 BELT_HALF_WIDTH`` m body, looking out
    (front +x, rear -x, left +y, right -y) and ``BELT_PITCH_DEG`` down."""
    dirs = {"belt_front": ((1.0, 0.0), (BELT_HALF_LENGTH, 0.0)), "belt_rear": ((-1.0, 0.0), (-BELT_HALF_LENGTH, 0.0)),
            "belt_left": ((0.0, 1.0), (0.0, BELT_HALF_WIDTH)), "belt_right": ((0.0, -1.0), (0.0, -BELT_HALF_WIDTH))}
    if name not in dirs:
        raise TarmacError(f"unknown belt camera {name!r} (choose from {', '.join(BELT_CAMERAS)})")
    (dx, dy), (px, py) = dirs[name]
    p = np.radians(BELT_PITCH_DEG)
    R = look_rotation([np.cos(p) * dx, np.cos(p) * dy, -np.sin(p)])
    return SceneCamera(name, _belt_intrinsics(), make_transform(R, [px, py, BELT_HEIGHT]), "vis")
