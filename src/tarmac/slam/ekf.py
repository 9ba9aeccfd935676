"""EKF-SLAM state, motion models and measurement model (RT-SLAM style, thesis §2.12, §4.7).

State ``x``: robot ``[p (3), q (4: w x y z, vehicle -> world), v (3, world), b_g (3), b_a (3), k (1)]``
(:data:`NR` = 17: gyro and accelerometer biases, random walks, used by the IMU model; the
odometry model uses ``b_g[2]`` as the yaw-rate bias of its gyro/wheel yaw rate and ``k`` as the
speed-scale error of its wheel speed) then, per landmark,
an anchored inverse-depth point ``[x0 (3), az, el, rho]``: the world point is
``x0 + m(az, el) / rho`` with ``m = [cos el cos az, cos el sin az, sin el]`` (world z up), x0 the
camera centre when the point was first seen.  The covariance ``P`` is full; the map is bounded
(``max_landmarks``) so the cost per frame stays constant.  Jacobians are central differences,
vectorised over landmarks (a landmark's projection depends only on the robot and itself).
"""

from __future__ import annotations

import math

import numpy as np

NR = 17   # robot state size: p 0:3, q 3:7, v 7:10, b_g 10:13, b_a 13:16, k 16
NPOSE = 7  # the projection depends on p and q only
NL = 6    # landmark state size
GRAVITY = np.array([0.0, 0.0, -9.80665])  # the generator's (tarmac.scene.imu)


# The small helpers below work on Python floats (IEEE double, the same operations as NumPy's
# float64 scalars, without their per-operation overhead); a norm stays NumPy's dot (its
# summation order), so every result is bit for bit that of the former NumPy-scalar code
# (tests/slam/test_slam.py::test_fast_helpers_bit_exact).

def _norm(v):
    """``np.linalg.norm(v)`` of a 1-D float array (the same dot, the same square root)."""
    v = np.asarray(v, float)
    return math.sqrt(float(v.dot(v)))


def _qmul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return (w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2)


def quat_mul(a, b):
    return np.array(_qmul(np.asarray(a, float).tolist(), np.asarray(b, float).tolist()))


def _qexp(v):
    """quat_exp of a 3-vector given as floats (the norm as NumPy's)."""
    a = _norm(np.array(v, float))
    if a < 1e-12:
        return (1.0, 0.5 * v[0], 0.5 * v[1], 0.5 * v[2])
    s = float(np.sin(0.5 * a)) / a       # NumPy's sin and cos (its own kernels), not libm's
    return (float(np.cos(0.5 * a)), s * v[0], s * v[1], s * v[2])


def quat_exp(v):
    return np.array(_qexp(np.asarray(v, float).tolist()))


def _rot(q):
    """Rows of :func:`rot` as float tuples."""
    q = np.asarray(q, float)
    n = _norm(q)
    w, x, y, z = (c / n for c in q.tolist())
    return ((1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)),
            (2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)),
            (2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)))


def rot(q):
    """Rotation matrix of a (not necessarily unit) quaternion w x y z: normalised first, so that
    numerical Jacobians see the constraint."""
    return np.array(_rot(q))


def direction(az, el):
    ce = np.cos(el)
    return np.stack([ce * np.cos(az), ce * np.sin(az), np.sin(el)], axis=-1)


def quat_from_rot(R):
    from tarmac.scene.sequence import quat_from_matrix
    x, y, z, w = quat_from_matrix(R[None])[0]
    return np.array([w, x, y, z])


def direction(az, el):
    ce = np.cos(el)
    return np.stack([ce * np.cos(az), ce * np.sin(az), np.sin(el)], axis=-1)


class Camera:
    """Pinhole camera (undistorted images) mounted on the vehicle."""

    def __init__(self, K, size, T_vehicle_camera):
        self.K = np.asarray(K, float)
        self.fx, self.fy, self.cx, self.cy = self.K[0, 0], self.K[1, 1], self.K[0, 2], self.K[1, 2]
        self.f2, self.c2 = np.array([self.fx, self.fy]), np.array([self.cx, self.cy])
        self.w, self.h = int(size[0]), int(size[1])
        self.R_vc = np.asarray(T_vehicle_camera, float)[:3, :3]
        self.t_vc = np.asarray(T_vehicle_camera, float)[:3, 3]

    def world_pose(self, r):
        """(R_wc, t_wc) of the camera for robot state r."""
        R_wv = rot(r[3:7])
        return R_wv @ self.R_vc, r[:3] + R_wv @ self.t_vc


def project(cam: Camera, r, L):
    """Pixels (N, 2) and camera depth sign (N,) of landmarks L (N, 6) seen from robot state r."""
    R_wc, t_wc = cam.world_pose(r)
    return _project_pose(cam, R_wc, t_wc, L)


def _project_pose(cam: Camera, R_wc, t_wc, L, m=None):
    """``m``: ``direction(L[:, 3], L[:, 4])`` when the caller has it (the numerical Jacobians
    reuse it for every column that does not move az or el)."""
    if m is None:
        m = direction(L[:, 3], L[:, 4])
    hc = (L[:, 5:6] * (L[:, :3] - t_wc) + m) @ R_wc  # = R_cw (rho (x0 - t) + m), rows
    z = hc[:, 2]
    zs = np.where(np.abs(z) < 1e-9, 1e-9, z)
    # u = fx hc_x / z + cx, v = fy hc_y / z + cy: the same three operations per element
    return hc[:, :2] * cam.f2 / zs[:, None] + cam.c2, z


def project_jac(cam: Camera, r, L, eps=1e-6):
    """h (N,2), depth (N,), dh/dr (N,2,NR), dh/dL (N,2,6) by central differences (over p and q
    only: the projection does not depend on velocity, biases or scale)."""
    r = _robot(r)
    m = direction(L[:, 3], L[:, 4])
    R_wc, t_wc = cam.world_pose(r)
    h, z = _project_pose(cam, R_wc, t_wc, L, m)
    n = len(L)
    Hr = np.zeros((n, 2, NR))
    d = np.zeros(NR)
    for k in range(NPOSE):
        d[k] = eps
        Rp, tp = cam.world_pose(r + d)
        Rm, tm = cam.world_pose(r - d)
        Hr[:, :, k] = (_project_pose(cam, Rp, tp, L, m)[0] - _project_pose(cam, Rm, tm, L, m)[0]) / (2 * eps)
        d[k] = 0.0
    Hl = np.empty((n, 2, NL))
    dl = np.zeros(NL)
    for k in range(NL):   # the landmark columns do not move the camera; only az, el move m
        dl[k] = eps
        mk = None if k in (3, 4) else m
        Hl[:, :, k] = (_project_pose(cam, R_wc, t_wc, L + dl, mk)[0] - _project_pose(cam, R_wc, t_wc, L - dl, mk)[0]) / (2 * eps)
        dl[k] = 0.0
    return h, z, Hr, Hl


def init_landmark(cam: Camera, r, uv, rho):
    """Landmark parameters from robot state r, pixel uv and inverse depth rho."""
    R_wc, t_wc = cam.world_pose(r)
    d = R_wc @ np.array([(uv[0] - cam.cx) / cam.fx, (uv[1] - cam.cy) / cam.fy, 1.0])
    return np.array([t_wc[0], t_wc[1], t_wc[2], np.arctan2(d[1], d[0]), np.arctan2(d[2], np.hypot(d[0], d[1])), rho])


def numjac(f, x0, eps=1e-6, cols=None, copy=()):
    """Central-difference Jacobian of ``f`` at ``x0``.  ``cols``: the only columns ``f`` depends
    on (the others are exactly 0, as the differences would give); ``copy``: columns whose input
    ``f`` only passes through to the same output index (their one entry is the difference
    quotient of the identity, computed as the full difference would).  Both only skip calls
    whose result is known bit for bit."""
    y0 = f(x0)
    n = len(x0)
    J = np.zeros((len(y0), n))
    d = np.zeros(n)
    for k in (range(n) if cols is None else cols):
        d[k] = eps
        J[:, k] = (f(x0 + d) - f(x0 - d)) / (2 * eps)
        d[k] = 0.0
    for k in copy:
        if cols is not None and k in cols:
            continue
        d[k] = eps
        J[k, k] = ((x0 + d)[k] - (x0 - d)[k]) / (2 * eps)
        d[k] = 0.0
    return J


# ---------------------------------------------------------------- motion models

def _robot(r):
    """Pad a pose-velocity state (10) with zero biases and scale (legacy callers)."""
    r = np.asarray(r, float)
    return r if len(r) >= NR else np.concatenate([r, np.zeros(NR - len(r))])


def step_odometry(r, u, dt):
    """Wheel odometry u = (speed, yaw_rate) over dt: forward along the vehicle x axis at
    ``speed (1 + k)``, yaw about its z axis at ``yaw_rate - b_g[2]`` (planar unicycle in the
    vehicle frame; the chord follows the mid-step heading, so a constant turn is integrated
    without the forward-Euler bias).  Biases and scale are constant (their random walk is in the
    additive noise)."""
    r = _robot(r)
    qa = r[3:7]
    n = _norm(qa)
    q = tuple(c / n for c in qa.tolist())
    sp, w = float(u[0]) * (1.0 + float(r[16])), float(u[1]) - float(r[12])
    # R @ (a, 0, 0) is a * R's first column (the zero products add exactly nothing)
    R = _rot(np.array(_qmul(q, _qexp([0.0, 0.0, 0.5 * w * dt]))))
    a = sp * dt
    q2 = _qmul(q, _qexp([0.0, 0.0, w * dt]))
    R2 = _rot(np.array(q2))
    out = np.empty(NR)
    out[0:3] = (float(r[0]) + R[0][0] * a, float(r[1]) + R[1][0] * a, float(r[2]) + R[2][0] * a)
    out[3:7] = q2
    out[7:10] = (R2[0][0] * sp, R2[1][0] * sp, R2[2][0] * sp)
    out[10:NR] = r[10:NR]
    return out


def step_imu(r, u, dt):
    """Strapdown step with u = (gyro 3, accel 3) in the vehicle frame, corrected by the state's
    biases: ``w = gyro - b_g``, ``f = accel - b_a``."""
    r = _robot(r)
    q = r[3:7] / np.linalg.norm(r[3:7])
    a_w = rot(q) @ (u[3:6] - r[13:16]) + GRAVITY
    v = r[7:10] + a_w * dt
    p = r[:3] + r[7:10] * dt + 0.5 * a_w * dt * dt
    q = quat_mul(q, quat_exp((u[:3] - r[10:13]) * dt))
    return np.concatenate([p, q, v, r[10:NR]])


def step_constant_velocity(r, u, dt):
    """No motion sensor: constant velocity, constant orientation (u unused)."""
    r = _robot(r)
    return np.concatenate([r[:3] + r[7:10] * dt, r[3:7], r[7:NR]])


# Which robot-state columns each motion model reads (numjac skips the rest: exactly 0) and
# which it passes through unchanged (biases, scale; velocity and orientation for constant
# velocity): the Jacobian is the full central difference, bit for bit, in fewer calls.
step_odometry.jac_cols = ((0, 1, 2, 3, 4, 5, 6, 12, 16), tuple(range(10, NR)))
step_imu.jac_cols = (tuple(range(16)), tuple(range(10, NR)))
step_constant_velocity.jac_cols = ((0, 1, 2, 7, 8, 9), tuple(range(3, NR)))


def ground_height(L):
    """World height of landmarks L (N, 6): ``x0_z + sin(el) / rho``, with its Jacobian (N, 6)."""
    rho = np.where(np.abs(L[:, 5]) < 1e-9, 1e-9, L[:, 5])
    se, ce = np.sin(L[:, 4]), np.cos(L[:, 4])
    z = L[:, 2] + se / rho
    J = np.zeros((len(L), NL))
    J[:, 2] = 1.0
    J[:, 4] = ce / rho
    J[:, 5] = -se / rho ** 2
    return z, J


class EKF:
    """Robot + landmark state with a full covariance."""

    def __init__(self, r0, P0):
        self.x = np.asarray(r0, float).copy()
        self.P = np.asarray(P0, float).copy()

    @property
    def n_landmarks(self):
        return (len(self.x) - NR) // NL

    def landmarks(self):
        return self.x[NR:].reshape(-1, NL)

    def lm_slice(self, i):
        return slice(NR + NL * i, NR + NL * (i + 1))

    def predict(self, step, u, dt, Qu, Qadd):
        """Propagate the robot through ``step(r, u, dt)``; Qu: input noise covariance,
        Qadd: additive robot noise (10x10) for what the model ignores (bumps, roll, pitch)."""
        r = self.x[:NR]
        cols, copy = getattr(step, "jac_cols", (None, ()))
        F = numjac(lambda s: step(s, u, dt), r, cols=cols, copy=copy)
        G = numjac(lambda uu: step(r, uu, dt), np.asarray(u, float))
        self.x[:NR] = step(r, u, dt)
        P = self.P
        P[:NR, :] = F @ P[:NR, :]
        P[:, :NR] = P[:, :NR] @ F.T
        P[:NR, :NR] += G @ Qu @ G.T + Qadd
        self.normalise()

    def normalise(self):
        self.x[3:7] /= np.linalg.norm(self.x[3:7])

    def add_landmark(self, lm, Jr, Jz, R, sigma_rho):
        """Append landmark ``lm`` with Jacobians to the robot (6x10) and pixel (6x2); the inverse
        depth has its own prior ``sigma_rho``."""
        n = len(self.x)
        Prr = self.P[:NR, :NR]
        Pll = Jr @ Prr @ Jr.T + Jz @ R @ Jz.T
        Pll[5, 5] += sigma_rho ** 2
        Plx = Jr @ self.P[:NR, :]
        P = np.zeros((n + NL, n + NL))
        P[:n, :n] = self.P
        P[n:, :n] = Plx
        P[:n, n:] = Plx.T
        P[n:, n:] = Pll
        self.P = P
        self.x = np.concatenate([self.x, lm])

    def remove_landmarks(self, idx):
        if not len(idx):
            return
        keep = np.ones(len(self.x), bool)
        for i in idx:
            keep[self.lm_slice(i)] = False
        self.x = self.x[keep]
        self.P = self.P[np.ix_(keep, keep)]

    def dense_H(self, rows, Hr, Hl):
        """Stack per-landmark Jacobians into a (2k, n) matrix."""
        H = np.zeros((2 * len(rows), len(self.x)))
        for j, i in enumerate(rows):
            H[2 * j:2 * j + 2, :NR] = Hr[j]
            H[2 * j:2 * j + 2, self.lm_slice(i)] = Hl[j]
        return H

    def update(self, H, y, R):
        """EKF update with innovation y: P <- P - K S K^T, symmetrised (the Joseph form costs two
        more n^3 products for no measured gain at this map size)."""
        PHt = self.P @ H.T
        S = H @ PHt + R
        K = np.linalg.solve(S, PHt.T).T
        self.x = self.x + K @ y
        self.P = self.P - K @ PHt.T
        self.P = 0.5 * (self.P + self.P.T)
        self.normalise()
        return S
