"""Noisy IMU and wheel odometry derived from a :class:`~tarmac.scene.trajectory.TaxiProfile`.

IMU (default 200 Hz), in the IMU frame, which is the vehicle frame (x forward, y left, z up):

* gyroscope ``w_m = w + b_g + n_g`` (rad/s), true ``w = (0, 0, yaw_rate)`` on flat ground;
* accelerometer ``f_m = f + b_a + n_a`` (m/s^2), specific force ``f = R^T (a - g)`` with
  ``g = (0, 0, -9.80665)``, i.e. ``(dv/dt, kappa v^2, +9.80665)`` for a vehicle on flat ground
  (at rest it reads +1 g upwards).

Biases are a constant turn-on part drawn once per sequence plus a random walk; ``n`` is white.
Discrete standard deviations at rate ``f_s``: white ``density * sqrt(f_s)``, random-walk step
``walk * sqrt(1 / f_s)``.  Default densities (:class:`ImuNoise`) are typical of an automotive MEMS
unit (the thesis's SART system used an SBG unit, §5.9.1.6 / Fig. 5.41, without noise figures):

============================  ===============  =======================
gyro white noise              1.7e-4 rad/s/√Hz  (0.01 °/s/√Hz)
gyro turn-on bias (1 σ)       1.0e-3 rad/s      (0.06 °/s)
gyro bias random walk         2.0e-5 rad/s²/√Hz
accelerometer white noise     1.0e-3 m/s²/√Hz   (≈100 µg/√Hz)
accelerometer turn-on bias    2.0e-2 m/s²       (≈2 mg)
accelerometer bias walk       2.0e-4 m/s³/√Hz
============================  ===============  =======================

Wheel odometry (at the frame times): measured forward speed and yaw rate, and the pose
dead-reckoned from them (see :func:`simulate_odometry`).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from tarmac.errors import TarmacError
from tarmac.scene.trajectory import TaxiProfile

GRAVITY = 9.80665


@dataclass(frozen=True)
class ImuNoise:
    """IMU error model (continuous-time densities, see module docstring)."""

    gyro_noise_density: float = 1.7e-4
    gyro_bias_sigma: float = 1.0e-3
    gyro_bias_walk: float = 2.0e-5
    accel_noise_density: float = 1.0e-3
    accel_bias_sigma: float = 2.0e-2
    accel_bias_walk: float = 2.0e-4

    def as_dict(self):
        return asdict(self)


#: An error-free IMU (for consistency checks).
IMU_PERFECT = ImuNoise(0.0, 0.0, 0.0, 0.0, 0.0, 0.0)


@dataclass(frozen=True)
class OdometryNoise:
    """Wheel-odometry error model.

    ``speed_m = v (1 + scale) + gate(v) * n_v`` and ``yaw_rate_m = w + gate(v) * (b_w + n_w)``, with
    ``scale ~ N(0, speed_scale_sigma)`` and ``b_w ~ N(0, yaw_rate_bias_sigma)`` drawn once,
    ``n_v ~ N(0, speed_sigma)``, ``n_w ~ N(0, yaw_rate_sigma)`` white per sample, and
    ``gate(v) = min(1, |v| / 1 m/s)``: encoders read exactly zero at rest.
    """

    speed_scale_sigma: float = 5e-3
    speed_sigma: float = 0.05
    yaw_rate_bias_sigma: float = 2e-3
    yaw_rate_sigma: float = 5e-3

    def as_dict(self):
        return asdict(self)


ODOMETRY_PERFECT = OdometryNoise(0.0, 0.0, 0.0, 0.0)


@dataclass
class ImuData:
    """IMU samples: ``t`` (n,), ``gyro`` (n, 3) rad/s, ``accel`` (n, 3) m/s^2 (measured);
    ``gyro_bias``/``accel_bias`` (n, 3) the true biases (synthetic only, may be None)."""

    t: np.ndarray
    gyro: np.ndarray
    accel: np.ndarray
    gyro_bias: np.ndarray | None = None
    accel_bias: np.ndarray | None = None

    def __len__(self):
        return int(self.t.size)


@dataclass
class OdometryData:
    """Wheel odometry at the frame times: ``t``, ``speed`` (m/s), ``yaw_rate`` (rad/s) and the
    dead-reckoned pose ``x``, ``y`` (m), ``yaw`` (rad) in the world frame (``None`` if absent)."""

    t: np.ndarray
    speed: np.ndarray
    yaw_rate: np.ndarray
    x: np.ndarray | None = None
    y: np.ndarray | None = None
    yaw: np.ndarray | None = None

    def __len__(self):
        return int(self.t.size)


def _bias(rng, n, sigma, walk, rate):
    b0 = rng.normal(0.0, sigma, 3)
    steps = rng.normal(0.0, walk * np.sqrt(1.0 / rate), (n, 3))
    steps[0] = 0.0
    return b0 + np.cumsum(steps, axis=0)


def simulate_imu(profile: TaxiProfile, t_start: float, t_end: float, *, rate: float = 200.0,
                 noise: ImuNoise = ImuNoise(), seed: int = 0) -> ImuData:
    """IMU samples at ``k / rate`` for every ``k`` with ``t_start <= k/rate <= t_end``.

    Sample times are on a fixed grid anchored at t = 0 (not at ``t_start``) so the IMU clock does
    not depend on where a sequence starts.
    """
    if not rate > 0:
        raise TarmacError(f"IMU rate must be positive (got {rate})")
    k0 = int(np.ceil(t_start * rate - 1e-9))
    k1 = int(np.floor(t_end * rate + 1e-9))
    t = np.arange(k0, max(k1, k0) + 1) / rate
    st = profile.sample(t)
    n = t.size
    gyro_true = np.zeros((n, 3))
    gyro_true[:, 2] = st.yaw_rate
    accel_true = st.accel_vehicle.copy()
    accel_true[:, 2] += GRAVITY  # specific force: minus gravity (which points down)
    rng = np.random.default_rng([int(seed), 0x1A0])
    bg = _bias(rng, n, noise.gyro_bias_sigma, noise.gyro_bias_walk, rate)
    ba = _bias(rng, n, noise.accel_bias_sigma, noise.accel_bias_walk, rate)
    ng = rng.normal(0.0, noise.gyro_noise_density * np.sqrt(rate), (n, 3))
    na = rng.normal(0.0, noise.accel_noise_density * np.sqrt(rate), (n, 3))
    return ImuData(t=t, gyro=gyro_true + bg + ng, accel=accel_true + ba + na, gyro_bias=bg, accel_bias=ba)


def dead_reckon(t, speed, yaw_rate, x0=0.0, y0=0.0, yaw0=0.0):
    """Integrate (speed, yaw rate) over each interval ``[t_k, t_k+1]`` using the mean of the two
    end samples, as an exact arc (straight when the yaw rate is ~0).  Returns x, y, yaw at
    every ``t``."""
    t = np.asarray(t, dtype=np.float64)
    n = t.size
    x, y, yaw = np.empty(n), np.empty(n), np.empty(n)
    x[0], y[0], yaw[0] = x0, y0, yaw0
    for k in range(n - 1):
        dt = t[k + 1] - t[k]
        v = 0.5 * (speed[k] + speed[k + 1])
        w = 0.5 * (yaw_rate[k] + yaw_rate[k + 1])
        dth = w * dt
        if abs(dth) < 1e-9:
            dx = v * dt * np.cos(yaw[k] + dth / 2)
            dy = v * dt * np.sin(yaw[k] + dth / 2)
        else:
            r = v / w
            dx = r * (np.sin(yaw[k] + dth) - np.sin(yaw[k]))
            dy = r * (np.cos(yaw[k]) - np.cos(yaw[k] + dth))
        x[k + 1], y[k + 1], yaw[k + 1] = x[k] + dx, y[k] + dy, yaw[k] + dth
    return x, y, yaw


def simulate_odometry(profile: TaxiProfile, times, *, noise: OdometryNoise = OdometryNoise(),
                      seed: int = 0) -> OdometryData:
    """Wheel odometry at ``times`` (the frame times).

    The dead-reckoned pose starts at the true pose at ``times[0]`` and integrates the *measured*
    speed and yaw rate (:func:`dead_reckon`), so it drifts like a real odometer.
    """
    st = profile.sample(times)
    rng = np.random.default_rng([int(seed), 0x0D0])
    scale = rng.normal(0.0, noise.speed_scale_sigma)
    bw = rng.normal(0.0, noise.yaw_rate_bias_sigma)
    n = st.times.size
    gate = np.minimum(1.0, np.abs(st.speed) / 1.0)
    speed = st.speed * (1.0 + scale) + gate * rng.normal(0.0, noise.speed_sigma, n)
    yaw_rate = st.yaw_rate + gate * (bw + rng.normal(0.0, noise.yaw_rate_sigma, n))
    x, y, yaw = dead_reckon(st.times, speed, yaw_rate, st.position[0, 0], st.position[0, 1], st.yaw[0])
    return OdometryData(t=st.times, speed=speed, yaw_rate=yaw_rate, x=x, y=y, yaw=yaw)
