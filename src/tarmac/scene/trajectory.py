"""Taxiing trajectory of the synthetic airport sequences: route, speed profile, exact derivatives.

Frames and conventions (shared with the renderer, ``docs/scene.md``):

* world frame: flat ground ``z = 0``, ``z`` up, ``x`` forward along the first taxiway, ``y`` left;
* vehicle frame: ``x`` forward, ``y`` left, ``z`` up, origin on the ground under the vehicle;
* a pose is ``T_world_vehicle`` (4x4): a point ``p_v`` in the vehicle frame is ``T @ p_v`` in the world.

The route starts at the origin heading ``+x`` along the line ``y = 0``, turns 90 degrees to the
LEFT and runs along the line ``x = STRAIGHT_M + TURN_RADIUS_M`` (180 m) towards ``+y`` for ever:
the same two straights as a plain arc of radius :data:`TURN_RADIUS_M` from ``(150, 0)`` to
``(180, 30)`` (the airport's taxiway, ``tarmac.scene.world``).  The turn is a circle of that
radius entered and left through curvature ramps of :data:`TRANSITION_M` metres, so the ramps
start about 6 m before x = 150 and the centreline stays within 0.15 m of the plain arc.

Smoothness. The curvature along the route, ``kappa(s)``, ramps between 0 and ``1/R`` with the
quintic "smootherstep" ``S(u) = 10u^3 - 15u^4 + 6u^5`` (``S' = S'' = 0`` at both ends), so
``kappa`` is C2 in arc length and the heading C3.  The speed ``v(t)`` moves between its set
points with the same quintic, so ``v`` is C2 in time.  Heading, speed, yaw rate and the
acceleration in the vehicle frame are therefore continuous and given in closed form:

* velocity in the vehicle frame ``(v, 0, 0)`` (no side slip, flat ground),
* yaw rate ``omega = kappa(s) * v``,
* acceleration of the vehicle origin, in the vehicle frame, ``(dv/dt, kappa * v^2, 0)``.

Heading is a closed-form polynomial of ``s``; the position is exact on the straights and on the
circular arc, and on the two curvature ramps it is the integral of ``(cos, sin)(heading)``
computed by 48-point Gauss-Legendre quadrature (error far below 1e-9 m: the integrand is a
smooth function of a degree-6 polynomial over less than 0.2 rad).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tarmac.errors import TarmacError

#: Where a plain arc of radius TURN_RADIUS_M would leave the first straight (m); the second
#: straight is the line x = STRAIGHT_M + TURN_RADIUS_M.
STRAIGHT_M = 150.0
#: Radius of the circular part of the 90-degree left turn (m).
TURN_RADIUS_M = 30.0
#: Length of each curvature ramp (clothoid-like transition) at the turn's entry and exit (m).
TRANSITION_M = 12.0
#: Nominal taxiing speeds (m/s): cruise on the straights, slower through the turn.
CRUISE_SPEED = 8.0
TURN_SPEED = 5.0
#: Durations of the speed changes (s): start from rest, slow down before the turn, speed up after.
T_START = 8.0
T_SLOW = 5.0
T_RESUME = 6.0
#: Distance (m) before the turn entry by which the vehicle has slowed down, and after the turn
#: exit before it speeds up again.
TURN_MARGIN_M = 10.0

_GL_X, _GL_W = np.polynomial.legendre.leggauss(48)


def _smooth(u):
    """Smootherstep ``S(u) = 10u^3 - 15u^4 + 6u^5``, clamped to [0, 1]."""
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (10.0 + u * (-15.0 + 6.0 * u))


def _smooth_d1(u):
    """``S'(u) = 30 u^2 (1 - u)^2`` (zero outside [0, 1])."""
    inside = (u > 0.0) & (u < 1.0)
    u = np.clip(u, 0.0, 1.0)
    return np.where(inside, 30.0 * u * u * (1.0 - u) ** 2, 0.0)


def _smooth_int(u):
    """``int_0^u S = u^6 - 3u^5 + 2.5u^4`` for u in [0, 1] (equals 1/2 at u = 1)."""
    u = np.clip(u, 0.0, 1.0)
    return u ** 4 * (2.5 + u * (-3.0 + u))


class TaxiRoute:
    """Centreline of the taxi route as a function of arc length ``s`` (m).

    Pieces (arc-length breakpoints ``s0 < s1 < s2 < s3``): straight ``[0, s0]`` along +x, entry
    ramp ``[s0, s1]`` (curvature 0 -> 1/R), circular arc ``[s1, s2]``, exit ramp ``[s2, s3]``
    (1/R -> 0), then straight along +y.  The total heading change is exactly pi/2: each ramp
    turns ``L/(2R)`` and the arc ``(s2 - s1)/R``.
    """

    def __init__(self, straight=STRAIGHT_M, radius=TURN_RADIUS_M, transition=TRANSITION_M):
        self.radius = float(radius)
        self.transition = float(transition)
        self.kappa_max = 1.0 / self.radius
        arc = np.pi / 2 * self.radius - self.transition
        if arc <= 0:
            raise ValueError("route: the curvature ramps are longer than the whole turn")
        # Entry ramp start: the turn (ramps + arc) spans D along x from it, D > R; put it so the
        # second straight is the line x = straight + radius.
        self._build(0.0, arc)
        self.corner_x = float(straight) + self.radius
        s0 = self.corner_x - self._p3[0]
        if s0 < 0:
            raise ValueError("route: first straight too short for the turn")
        self._build(s0, arc)

    def _build(self, s0, arc):
        self.s0 = float(s0)
        self.s1 = self.s0 + self.transition
        self.s2 = self.s1 + arc
        self.s3 = self.s2 + self.transition
        # Positions at the breakpoints, by integrating piece after piece.
        self._p0 = np.array([self.s0, 0.0])
        self._th1 = self.kappa_max * self.transition / 2
        self._p1 = self._p0 + self._ramp_integral(np.array([self.s1]), self.s0, entry=True)[0]
        self._th2 = self._th1 + self.kappa_max * arc
        self._p2 = self._p1 + self.radius * np.array(
            [np.sin(self._th2) - np.sin(self._th1), np.cos(self._th1) - np.cos(self._th2)]
        )
        self._p3 = self._p2 + self._ramp_integral(np.array([self.s3]), self.s2, entry=False)[0]

    # -- curvature and heading ------------------------------------------------------------
    def curvature(self, s):
        """Curvature ``kappa(s)`` (1/m, positive = turning left)."""
        s = np.asarray(s, dtype=np.float64)
        L = self.transition
        k = np.where(s < self.s1, _smooth((s - self.s0) / L), 1.0)
        k = np.where(s >= self.s2, 1.0 - _smooth((s - self.s2) / L), k)
        return self.kappa_max * k

    def curvature_d1(self, s):
        """``d kappa / d s`` (1/m^2)."""
        s = np.asarray(s, dtype=np.float64)
        L = self.transition
        d = np.where(s < self.s1, _smooth_d1((s - self.s0) / L), 0.0)
        d = np.where(s >= self.s2, -_smooth_d1((s - self.s2) / L), d)
        return self.kappa_max * d / L

    def heading(self, s):
        """Heading ``theta(s)`` (rad, from +x towards +y); 0 on the first straight, pi/2 after."""
        s = np.asarray(s, dtype=np.float64)
        L, km = self.transition, self.kappa_max
        th = km * L * _smooth_int((s - self.s0) / L)  # 0 before s0, th1 at s1
        th = np.where(s >= self.s1, self._th1 + km * (np.minimum(s, self.s2) - self.s1), th)
        u = (s - self.s2) / L
        th = np.where(s >= self.s2, self._th2 + km * L * (np.clip(u, 0, 1) - _smooth_int(u)), th)
        return th

    # -- position ---------------------------------------------------------------------------
    def _ramp_integral(self, s, a, entry):
        """``int_a^s (cos, sin)(theta(u)) du`` on one ramp, by Gauss-Legendre (shape (n, 2))."""
        s = np.asarray(s, dtype=np.float64).reshape(-1)
        half = (s - a) / 2.0
        u = a + half[:, None] * (_GL_X[None, :] + 1.0)
        L, km = self.transition, self.kappa_max
        if entry:
            th = km * L * _smooth_int((u - self.s0) / L)
        else:
            v = (u - self.s2) / L
            th = self._th2 + km * L * (v - _smooth_int(v))
        c = (np.cos(th) * _GL_W).sum(axis=1) * half
        sn = (np.sin(th) * _GL_W).sum(axis=1) * half
        return np.stack([c, sn], axis=1)

    def position(self, s):
        """Centreline point ``(x, y)`` at arc length ``s`` (shape ``s.shape + (2,)``)."""
        s = np.asarray(s, dtype=np.float64)
        flat = s.reshape(-1)
        out = np.empty((flat.size, 2))
        m = flat <= self.s0
        out[m, 0], out[m, 1] = flat[m], 0.0
        m = (flat > self.s0) & (flat < self.s1)
        if m.any():
            out[m] = self._p0 + self._ramp_integral(flat[m], self.s0, entry=True)
        m = (flat >= self.s1) & (flat <= self.s2)
        if m.any():
            th = self.heading(flat[m])
            out[m, 0] = self._p1[0] + self.radius * (np.sin(th) - np.sin(self._th1))
            out[m, 1] = self._p1[1] + self.radius * (np.cos(self._th1) - np.cos(th))
        m = (flat > self.s2) & (flat < self.s3)
        if m.any():
            out[m] = self._p2 + self._ramp_integral(flat[m], self.s2, entry=False)
        m = flat >= self.s3
        out[m, 0], out[m, 1] = self._p3[0], self._p3[1] + (flat[m] - self.s3)
        return out.reshape(s.shape + (2,))

    def centerline(self, length, step=1.0):
        """Points ``(x, y, heading)`` every ``step`` metres from 0 to ``length`` (for laying out the
        taxiway).  Shape (n, 3)."""
        s = np.arange(0.0, float(length) + 1e-9, float(step))
        xy = self.position(s)
        return np.column_stack([xy, self.heading(s)])


class SpeedProfile:
    """Speed ``v(t)`` through set points ``(t_k, v_k)``, joined by the smootherstep quintic and
    held constant after the last one.  ``v`` is C2; distance ``s(t)`` is its exact integral."""

    def __init__(self, knots_t, knots_v):
        self.t = np.asarray(knots_t, dtype=np.float64)
        self.v = np.asarray(knots_v, dtype=np.float64)
        if self.t.ndim != 1 or self.t.size != self.v.size or np.any(np.diff(self.t) <= 0):
            raise ValueError("speed profile: knot times must increase strictly")
        dt = np.diff(self.t)
        self._s = np.concatenate([[0.0], np.cumsum(dt * (self.v[:-1] + self.v[1:]) / 2)])

    def _segment(self, t):
        t = np.asarray(t, dtype=np.float64)
        k = np.clip(np.searchsorted(self.t, t, side="right") - 1, 0, self.t.size - 2)
        d = self.t[k + 1] - self.t[k]
        u = (t - self.t[k]) / d
        return t, k, d, u

    def speed(self, t):
        t, k, d, u = self._segment(t)
        v = self.v[k] + (self.v[k + 1] - self.v[k]) * _smooth(u)
        return np.where(t < self.t[0], self.v[0], v)

    def accel(self, t):
        t, k, d, u = self._segment(t)
        a = (self.v[k + 1] - self.v[k]) * _smooth_d1(u) / d
        return np.where((t < self.t[0]) | (t > self.t[-1]), 0.0, a)

    def distance(self, t):
        t, k, d, u = self._segment(t)
        uc = np.clip(u, 0.0, 1.0)
        s = self._s[k] + d * (self.v[k] * uc + (self.v[k + 1] - self.v[k]) * _smooth_int(u))
        after = t > self.t[-1]
        s = np.where(after, self._s[-1] + self.v[-1] * (t - self.t[-1]), s)
        return np.where(t < self.t[0], self.v[0] * (t - self.t[0]), s)


@dataclass
class Trajectory:
    """Vehicle states at ``times`` (all arrays have ``len(times)`` rows).

    Attributes
    ----------
    times : (n,) s
    poses : (n, 4, 4) ``T_world_vehicle``
    position : (n, 3) m, world frame (z = 0)
    yaw : (n,) rad, heading from +x towards +y
    arclength : (n,) m travelled along the route
    speed : (n,) m/s, forward speed
    velocity : (n, 3) m/s, world frame
    yaw_rate : (n,) rad/s
    accel_vehicle : (n, 3) m/s^2, acceleration of the vehicle origin expressed in the vehicle
        frame (gravity not included): ``(dv/dt, kappa v^2, 0)``
    profile : the :class:`TaxiProfile` the states were sampled from (to sample other times, e.g. IMU)
    """

    times: np.ndarray
    poses: np.ndarray
    position: np.ndarray
    yaw: np.ndarray
    arclength: np.ndarray
    speed: np.ndarray
    velocity: np.ndarray
    yaw_rate: np.ndarray
    accel_vehicle: np.ndarray
    profile: "TaxiProfile" = field(repr=False, default=None)

    def __len__(self):
        return int(self.times.size)


def pose_matrix(x, y, yaw):
    """``T_world_vehicle`` for ground poses (n, 4, 4)."""
    x, y, yaw = (np.asarray(a, dtype=np.float64).reshape(-1) for a in (x, y, yaw))
    T = np.zeros((x.size, 4, 4))
    c, s = np.cos(yaw), np.sin(yaw)
    T[:, 0, 0], T[:, 0, 1], T[:, 1, 0], T[:, 1, 1] = c, -s, s, c
    T[:, 2, 2] = T[:, 3, 3] = 1.0
    T[:, 0, 3], T[:, 1, 3] = x, y
    return T


class TaxiProfile:
    """Route + speed profile: the continuous-time motion that frames, IMU and odometry sample."""

    def __init__(self, route: TaxiRoute, speed: SpeedProfile):
        self.route = route
        self.speed_profile = speed

    def sample(self, times) -> Trajectory:
        t = np.asarray(times, dtype=np.float64).reshape(-1)
        s = self.speed_profile.distance(t)
        v = self.speed_profile.speed(t)
        a = self.speed_profile.accel(t)
        kappa = self.route.curvature(s)
        yaw = self.route.heading(s)
        xy = self.route.position(s)
        pos = np.column_stack([xy, np.zeros_like(t)])
        vel = np.column_stack([v * np.cos(yaw), v * np.sin(yaw), np.zeros_like(t)])
        acc = np.column_stack([a, kappa * v * v, np.zeros_like(t)])
        return Trajectory(
            times=t, poses=pose_matrix(xy[:, 0], xy[:, 1], yaw), position=pos, yaw=yaw,
            arclength=s, speed=v, velocity=vel, yaw_rate=kappa * v, accel_vehicle=acc, profile=self,
        )

    def yaw_accel(self, times):
        """``d omega / dt = kappa'(s) v^2 + kappa(s) dv/dt`` (rad/s^2)."""
        t = np.asarray(times, dtype=np.float64)
        s = self.speed_profile.distance(t)
        v = self.speed_profile.speed(t)
        return self.route.curvature_d1(s) * v * v + self.route.curvature(s) * self.speed_profile.accel(t)


def taxi_profile(seed: int = 0, route: TaxiRoute | None = None) -> TaxiProfile:
    """The continuous motion for ``seed``: the route is fixed (the airport is laid along it); the
    seed sets the cruise speed (``8 +- 0.75`` m/s) and the turn speed (``5 +- 0.5`` m/s)."""
    rng = np.random.default_rng([int(seed), 0x7A1])
    route = route or TaxiRoute()
    vc = CRUISE_SPEED + rng.uniform(-0.75, 0.75)
    vt = TURN_SPEED + rng.uniform(-0.5, 0.5)
    # Start from rest, cruise, have slowed to vt TURN_MARGIN_M before the entry ramp, hold vt until
    # TURN_MARGIN_M after the exit ramp, then speed up to cruise again.
    d_start = vc * T_START / 2
    d_slow = (vc + vt) / 2 * T_SLOW
    t_slow = T_START + (route.s0 - TURN_MARGIN_M - d_start - d_slow) / vc
    if t_slow <= T_START:
        raise ValueError("route: first straight too short for the speed profile")
    t_turn = t_slow + T_SLOW
    t_resume = t_turn + (route.s3 + TURN_MARGIN_M - (route.s0 - TURN_MARGIN_M)) / vt
    knots_t = [0.0, T_START, t_slow, t_turn, t_resume, t_resume + T_RESUME]
    knots_v = [0.0, vc, vc, vt, vt, vc]
    return TaxiProfile(route, SpeedProfile(knots_t, knots_v))


def taxi_trajectory(n_frames: int, *, fps: float = 30.0, seed: int = 0, t0: float = 0.0) -> Trajectory:
    """Vehicle states at the frame times ``t0 + i / fps``, ``i = 0 .. n_frames-1``.

    At ``t0 = 0`` the vehicle is at rest at the origin heading +x; it reaches cruise speed after
    :data:`T_START` s, enters the turn 23-25 s in and leaves it heading +y 34-38 s in (seed-dependent).
    """
    if int(n_frames) < 1:
        raise TarmacError(f"the number of frames must be at least 1 (got {n_frames})")
    if not (fps > 0 and np.isfinite(fps)):
        raise TarmacError(f"frame rate must be positive (got {fps})")
    if t0 < 0:
        raise TarmacError(f"start time must be >= 0 s (got {t0})")
    times = float(t0) + np.arange(int(n_frames)) / float(fps)
    return taxi_profile(seed).sample(times)
