"""Taxi trajectory, IMU and odometry: smoothness, speeds, and consistency between them."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.scene.imu import (GRAVITY, IMU_PERFECT, ODOMETRY_PERFECT, ImuNoise, dead_reckon,
                              simulate_imu, simulate_odometry)
from tarmac.scene.trajectory import (STRAIGHT_M, TURN_RADIUS_M, TaxiRoute, taxi_profile,
                                     taxi_trajectory)

T_END = 60.0  # s: past the turn (which ends ~43 s in for every seed)


def test_route_geometry():
    r = TaxiRoute()
    s = np.linspace(0.0, r.s3 + 100.0, 200001)
    xy = r.position(s)
    th = r.heading(s)
    # starts at the origin heading +x, ends on the line x = 180 heading +y
    assert np.allclose(xy[0], 0) and th[0] == 0
    assert abs(th[-1] - np.pi / 2) < 1e-12
    assert abs(xy[-1, 0] - (STRAIGHT_M + TURN_RADIUS_M)) < 1e-9
    assert np.allclose(xy[s <= r.s0, 1], 0.0)
    # the position's derivative is the heading's unit vector everywhere (quadrature vs closed form)
    d = np.gradient(xy, s, axis=0)[1:-1]
    assert np.abs(d - np.column_stack([np.cos(th), np.sin(th)])[1:-1]).max() < 1e-6
    # heading's derivative is the curvature, which is continuous and peaks at 1/R
    k = r.curvature(s)
    assert np.abs(np.gradient(th, s)[1:-1] - k[1:-1]).max() < 1e-6
    assert abs(k.max() - 1 / TURN_RADIUS_M) < 1e-12 and k.min() == 0.0
    assert np.abs(np.diff(k)).max() < 1e-5  # no jump (ds = 1.5 mm)
    dk = r.curvature_d1(s)
    assert np.abs(np.gradient(k, s)[1:-1] - dk[1:-1]).max() < 1e-6


def test_speeds_and_smoothness():
    tr = taxi_trajectory(int(T_END * 30), seed=0)
    assert tr.times[1] - tr.times[0] == pytest.approx(1 / 30)
    assert tr.speed[0] == 0.0 and np.allclose(tr.position[0], 0.0)
    assert 7.2 <= tr.speed.max() <= 8.8  # taxiing cruise
    in_turn = tr.yaw_rate > 1e-6
    assert in_turn.any() and 4.4 <= tr.speed[in_turn].min() <= tr.speed[in_turn].max() <= 5.6
    assert np.all(tr.speed >= 0)
    assert np.abs(tr.accel_vehicle[:, 0]).max() < 2.5  # gentle longitudinal acceleration
    assert np.abs(tr.accel_vehicle[:, 1]).max() < 1.2  # lateral: v^2/R ~ 0.8 m/s^2
    assert tr.yaw[-1] == pytest.approx(np.pi / 2)
    # C2: acceleration is continuous; sampled at 1 ms it changes by less than 1e-2 m/s^2 a step
    fine = taxi_profile(0).sample(np.arange(0.0, T_END, 1e-3))
    assert np.abs(np.diff(fine.accel_vehicle, axis=0)).max() < 1e-2
    # poses are rigid ground poses consistent with position/yaw
    R = tr.poses[:, :3, :3]
    assert np.allclose(R @ R.transpose(0, 2, 1), np.eye(3), atol=1e-12)
    assert np.allclose(tr.poses[:, :3, 3], tr.position)
    assert np.allclose(np.arctan2(R[:, 1, 0], R[:, 0, 0]), tr.yaw)


def test_derivatives_are_consistent():
    """Closed-form velocity, yaw rate and vehicle-frame acceleration vs finite differences of
    the sampled positions and headings."""
    h = 1e-4
    t = np.linspace(0.5, T_END, 400)
    prof = taxi_profile(3)
    a, b, c = prof.sample(t - h), prof.sample(t), prof.sample(t + h)
    vel = (c.position - a.position) / (2 * h)
    assert np.abs(vel - b.velocity).max() < 1e-5
    assert np.abs((c.yaw - a.yaw) / (2 * h) - b.yaw_rate).max() < 1e-6
    acc_world = (c.position - 2 * b.position + a.position) / h**2
    acc_vehicle = np.einsum("nji,nj->ni", b.poses[:, :3, :3], acc_world)
    assert np.abs(acc_vehicle - b.accel_vehicle).max() < 2e-3
    assert np.abs((c.yaw_rate - a.yaw_rate) / (2 * h) - prof.yaw_accel(t)).max() < 1e-6


def test_seed_changes_speed_not_route():
    a, b = taxi_trajectory(900, seed=1), taxi_trajectory(900, seed=2)
    a2 = taxi_trajectory(900, seed=1)
    assert np.array_equal(a.poses, a2.poses)
    assert not np.allclose(a.speed, b.speed)
    r = TaxiRoute()
    for tr in (a, b):  # both on the same centreline
        assert np.allclose(r.position(tr.arclength), tr.position[:, :2])


def test_bad_arguments():
    with pytest.raises(TarmacError, match="at least 1"):
        taxi_trajectory(0)
    with pytest.raises(TarmacError, match="frame rate"):
        taxi_trajectory(5, fps=0)


def test_noise_free_imu_integrates_to_the_trajectory():
    prof = taxi_profile(0)
    imu = simulate_imu(prof, 0.0, T_END, noise=IMU_PERFECT)
    assert imu.t[1] - imu.t[0] == pytest.approx(1 / 200) and imu.t[-1] == pytest.approx(T_END)
    gt = prof.sample(imu.t)
    # at rest the accelerometer reads +1 g up, no rotation
    assert np.allclose(imu.accel[0], [0, 0, GRAVITY]) and np.allclose(imu.gyro[0], 0)
    # gyro z integrated (trapezoid) gives the true heading
    dt = np.diff(imu.t)
    yaw = np.concatenate([[0.0], np.cumsum(0.5 * (imu.gyro[1:, 2] + imu.gyro[:-1, 2]) * dt)])
    assert np.abs(yaw - gt.yaw).max() < 1e-5
    # accelerometer minus gravity, rotated by the integrated heading and integrated twice, gives
    # the true positions (which come from the route's quadrature, not from the accelerations)
    f = imu.accel.copy()
    f[:, 2] -= GRAVITY
    assert np.abs(f[:, 2]).max() < 1e-12
    c, s = np.cos(yaw), np.sin(yaw)
    aw = np.column_stack([c * f[:, 0] - s * f[:, 1], s * f[:, 0] + c * f[:, 1]])
    v = np.concatenate([[[0.0, 0.0]], np.cumsum(0.5 * (aw[1:] + aw[:-1]) * dt[:, None], axis=0)])
    p = np.concatenate([[[0.0, 0.0]], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt[:, None], axis=0)])
    assert np.abs(v - gt.velocity[:, :2]).max() < 1e-4
    assert np.abs(p - gt.position[:, :2]).max() < 1e-3  # over ~290 m of route


def test_imu_noise_statistics_and_seeding():
    prof = taxi_profile(0)
    noise = ImuNoise()
    imu = simulate_imu(prof, 0.0, T_END, noise=noise, seed=5)
    ref = simulate_imu(prof, 0.0, T_END, noise=IMU_PERFECT)
    white_g = imu.gyro - ref.gyro - imu.gyro_bias
    white_a = imu.accel - ref.accel - imu.accel_bias
    assert np.std(white_g) == pytest.approx(noise.gyro_noise_density * np.sqrt(200), rel=0.03)
    assert np.std(white_a) == pytest.approx(noise.accel_noise_density * np.sqrt(200), rel=0.03)
    steps = np.diff(imu.gyro_bias, axis=0)
    assert np.std(steps) == pytest.approx(noise.gyro_bias_walk * np.sqrt(1 / 200), rel=0.03)
    again = simulate_imu(prof, 0.0, T_END, noise=noise, seed=5)
    other = simulate_imu(prof, 0.0, T_END, noise=noise, seed=6)
    assert np.array_equal(imu.gyro, again.gyro) and np.array_equal(imu.accel, again.accel)
    assert not np.allclose(imu.gyro_bias[0], other.gyro_bias[0])
    # the sample grid is anchored at t = 0 whatever the start
    late = simulate_imu(prof, 1.0012, 2.0, noise=IMU_PERFECT)
    assert late.t[0] == pytest.approx(1.005) and np.allclose(late.t * 200, np.round(late.t * 200))


def test_odometry():
    prof = taxi_profile(0)
    t = np.arange(int(T_END * 30)) / 30.0
    gt = prof.sample(t)
    perfect = simulate_odometry(prof, t, noise=ODOMETRY_PERFECT)
    assert np.array_equal(perfect.speed, gt.speed) and np.array_equal(perfect.yaw_rate, gt.yaw_rate)
    # dead reckoning of exact samples (trapezoid per frame interval) follows the route closely
    assert np.hypot(perfect.x - gt.position[:, 0], perfect.y - gt.position[:, 1]).max() < 5e-3
    assert np.abs(perfect.yaw - gt.yaw).max() < 1e-3
    noisy = simulate_odometry(prof, t, seed=1)
    assert noisy.speed[0] == 0.0 and noisy.yaw_rate[0] == 0.0  # encoders read zero at rest
    err = np.hypot(noisy.x - gt.position[:, 0], noisy.y - gt.position[:, 1])
    assert 0.0 < err[-1] < 20.0  # drifts, but stays an odometer
    x, y, yaw = dead_reckon(t, noisy.speed, noisy.yaw_rate)
    assert np.allclose(x, noisy.x) and np.allclose(yaw, noisy.yaw)


def test_route_follows_the_airport_taxiway():
    """The vehicle's centreline stays within 0.15 m of the centreline the airport is laid along
    (a plain arc; ours has curvature ramps), all the way along the route."""
    from tarmac.scene.world import route_centreline

    ref = route_centreline(step=0.05, start=0.0)
    r = TaxiRoute()
    length = r.s3 + (ref[:, 1].max() - r.position(np.array([r.s3]))[0, 1])  # to the end of the taxiway
    pts = r.position(np.arange(0.0, length, 0.25))
    d = np.sqrt(((pts[:, None, :] - ref[None, :, :]) ** 2).sum(axis=2)).min(axis=1)
    assert d.max() < 0.15
