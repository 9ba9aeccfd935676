"""Layout of the synthetic airport: pavement, markings, lights, signs and obstacles.

Everything is in the world frame (metres, flat ground ``z = 0``, ``z`` up). The route the
scene's trajectory follows (``route_centreline``) is a straight taxiway along +x from (0, 0)
for 150 m, a 90 deg left turn of radius 30 m, then a straight along +y. A runway crosses the
first straight (centreline x = 70 m, 45 m wide); the taxiway holds short of it at x = 30 m with
pattern-A holding-position markings and a red stop bar. Markings follow ICAO Annex 14 Vol. I
§5.2 in spirit (widths, colours, dash patterns) at reduced distances so a short route meets them.

Obstacles are unions of primitives (oriented boxes, vertical cylinders, vertical cones), each
obstacle with a class, an id (> 0, the value of ``object_id`` in rendered ground truth) and a
material: temperature [K] and emissivity for the LWIR band, linear RGB albedo for the visible.
Lights are emissive points (rendered as discs of fixed metric size); they are not geometry.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

TAXIWAY_HALF_WIDTH = 9.0  # edge markings at +-9 m (code-C-like 18 m taxiway)
SHOULDER = 3.5
STRAIGHT1 = 150.0
TURN_RADIUS = 30.0
STRAIGHT2 = 150.0
RUNWAY_X = 70.0
RUNWAY_HALF_WIDTH = 22.5
HOLD_X = 30.0  # holding position, 40 m before the runway centreline


@dataclass(frozen=True)
class Material:
    temperature_K: float
    emissivity: float
    albedo: tuple[float, float, float]  # linear RGB reflectance
    specular: float = 0.0  # mirror-like fraction (wet paint, glass)


@dataclass(frozen=True)
class Primitive:
    """One solid. ``shape`` is "box" (centre xy, yaw, half extents ``hx, hy``, ``z0..z1``),
    "cylinder" (vertical, centre xy, radius ``hx``, ``z0..z1``) or "cone" (vertical, base radius
    ``hx`` at ``z0``, apex at ``z1``)."""

    shape: str
    cx: float
    cy: float
    z0: float
    z1: float
    hx: float
    hy: float = 0.0
    yaw: float = 0.0
    face_pattern: str | None = None  # box only: pattern printed on the local +-x faces (signs)
    dT_K: float = 0.0  # LWIR: this part is warmer than the obstacle's material (an engine)


@dataclass
class Obstacle:
    id: int
    cls: str  # "vehicle", "person", "cone", "aircraft", "wing", "sign"
    material: Material
    primitives: list[Primitive]

    def corners(self) -> np.ndarray:
        """Vertices of the primitives' bounding boxes (M, 3), for projection tests."""
        out = []
        for p in self.primitives:
            out.append(primitive_box_corners(p))
        return np.concatenate(out, axis=0)


@dataclass(frozen=True)
class Light:
    id: int
    kind: str  # "edge" (blue), "centreline" (green), "stopbar" (red), "runway_edge" (white)
    position: tuple[float, float, float]
    color: tuple[float, float, float]  # linear RGB radiance relative to a white 1.0
    intensity: float  # radiance of the disc, in units of a sunlit white surface
    radius_m: float = 0.12
    temperature_K: float = 320.0  # lamp housing, for the IR band


@dataclass(frozen=True)
class Marking:
    kind: str  # "centreline", "edge", "holding_solid", "holding_dash", "runway_edge", "runway_centre", ...
    color: str  # "yellow" | "white"
    polygon: np.ndarray  # (N, 2) world xy, counter-clockwise or not
    landmark: bool = False  # corners usable as landmarks (small rectangles)


@dataclass
class Airport:
    seed: int
    markings: list[Marking]
    pavement: list[np.ndarray]  # polygons (N, 2) of paved surface
    lights: list[Light]
    obstacles: list[Obstacle]
    route: np.ndarray  # (N, 2) centreline of the route, 0.5 m steps
    bounds: tuple[float, float, float, float]  # xmin, ymin, xmax, ymax of everything paved
    cache: dict = field(default_factory=dict, repr=False)  # renderer's static data

    def landmarks(self) -> np.ndarray:
        """Structured array (id, kind, x, y, z): light centres, then corners of small markings.

        Light landmarks have the light's id; marking corners get ids from 100000 up, in the
        order of ``markings`` and of each polygon's vertices.
        """
        dt = np.dtype([("id", "i4"), ("kind", "U24"), ("x", "f8"), ("y", "f8"), ("z", "f8")])
        rows = [(lt.id, f"light_{lt.kind}", *lt.position) for lt in self.lights]
        lid = 100000
        for m in self.markings:
            if not m.landmark:
                continue
            for x, y in m.polygon:
                rows.append((lid, f"corner_{m.kind}", float(x), float(y), 0.0))
                lid += 1
        return np.array(rows, dtype=dt)

    def obstacle_by_id(self, oid: int) -> Obstacle:
        for o in self.obstacles:
            if o.id == oid:
                return o
        raise KeyError(oid)


def primitive_box_corners(p: Primitive) -> np.ndarray:
    if p.shape == "box":
        hx, hy = p.hx, p.hy
    else:
        hx = hy = p.hx
    c, s = np.cos(p.yaw), np.sin(p.yaw)
    pts = []
    for z in (p.z0, p.z1):
        for sx in (-1, 1):
            for sy in (-1, 1):
                lx, ly = sx * hx, sy * hy
                pts.append((p.cx + c * lx - s * ly, p.cy + s * lx + c * ly, z))
    return np.array(pts)


def route_centreline(step: float = 0.5, start: float = -20.0) -> np.ndarray:
    """Centreline of the route: straight +x, 90 deg left turn of radius 30 m, straight +y."""
    a = np.arange(start, STRAIGHT1, step)
    p1 = np.column_stack([a, np.zeros_like(a)])
    n_arc = int(np.ceil(0.5 * np.pi * TURN_RADIUS / step))
    phi = np.linspace(0.0, 0.5 * np.pi, n_arc, endpoint=False)
    p2 = np.column_stack([STRAIGHT1 + TURN_RADIUS * np.sin(phi), TURN_RADIUS - TURN_RADIUS * np.cos(phi)])
    b = np.arange(TURN_RADIUS, TURN_RADIUS + STRAIGHT2 + step / 2, step)
    p3 = np.column_stack([np.full_like(b, STRAIGHT1 + TURN_RADIUS), b])
    return np.concatenate([p1, p2, p3])


def _normals(poly: np.ndarray) -> np.ndarray:
    d = np.gradient(poly, axis=0)
    d /= np.linalg.norm(d, axis=1, keepdims=True)
    return np.column_stack([-d[:, 1], d[:, 0]])  # left normal


def offset_line(poly: np.ndarray, offset: float) -> np.ndarray:
    return poly + offset * _normals(poly)


def strip_polygon(poly: np.ndarray, width: float) -> np.ndarray:
    """Polygon of a line strip of the given width (left offset, then right offset reversed)."""
    n = _normals(poly)
    left = poly + 0.5 * width * n
    right = poly - 0.5 * width * n
    return np.concatenate([left, right[::-1]])


def rect(x0, y0, x1, y1) -> np.ndarray:
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def _split_runs(poly: np.ndarray, keep: np.ndarray, min_len: int = 3) -> list[np.ndarray]:
    runs, cur = [], []
    for p, k in zip(poly, keep):
        if k:
            cur.append(p)
        elif cur:
            runs.append(np.array(cur))
            cur = []
    if cur:
        runs.append(np.array(cur))
    return [r for r in runs if len(r) >= min_len]


def _on_runway(xy: np.ndarray, margin: float) -> np.ndarray:
    return np.abs(xy[:, 0] - RUNWAY_X) < RUNWAY_HALF_WIDTH + margin


YELLOW = "yellow"
WHITE = "white"


def build_airport(seed: int = 0) -> Airport:
    """The default airport. ``seed`` jitters obstacle positions/temperatures slightly (the
    layout stays the same), so different seeds give different but comparable scenes."""
    rng = np.random.default_rng(seed)
    route = route_centreline()
    markings: list[Marking] = []

    # --- taxiway markings: yellow centreline 15 cm, double yellow edge lines (2 x 15 cm, 15 cm gap)
    markings.append(Marking("centreline", YELLOW, strip_polygon(route, 0.15)))
    for side in (-1.0, 1.0):
        for off in (TAXIWAY_HALF_WIDTH - 0.075, TAXIWAY_HALF_WIDTH - 0.375):
            line = offset_line(route, side * off)
            keep = ~_on_runway(line, 8.0) & ~((side < 0) & (np.abs(line[:, 0] - 137.0) < 25.0) & (line[:, 1] < 0))
            for run in _split_runs(line, keep):
                markings.append(Marking("edge", YELLOW, strip_polygon(run, 0.15)))

    # --- pattern-A holding position: two solid then two dashed lines (15 cm, 15 cm apart),
    # solid on the holding side; dashes 0.9 m long with 0.9 m gaps (Annex 14 Fig. 5-6).
    hy = TAXIWAY_HALF_WIDTH
    x = HOLD_X
    for k in range(2):
        x0 = x + 0.3 * k
        markings.append(Marking("holding_solid", YELLOW, rect(x0, -hy, x0 + 0.15, hy)))
    for k in range(2):
        x0 = x + 0.6 + 0.3 * k
        y = -hy
        while y + 0.9 <= hy + 1e-9:
            clear_of_centreline = y > 0.2 or y + 0.9 < -0.2  # corners on the centreline are ambiguous
            markings.append(Marking("holding_dash", YELLOW, rect(x0, y, x0 + 0.15, y + 0.9),
                                    landmark=clear_of_centreline))
            y += 1.8

    # --- runway: white side stripes 0.9 m, dashed centreline 30 m / 20 m gaps, 0.9 m wide
    for side in (-1.0, 1.0):
        xe = RUNWAY_X + side * (RUNWAY_HALF_WIDTH - 0.45)
        for y0, y1 in ((-250.0, -TAXIWAY_HALF_WIDTH - 6.0), (TAXIWAY_HALF_WIDTH + 6.0, 250.0)):
            markings.append(Marking("runway_edge", WHITE, rect(xe - 0.45, y0, xe + 0.45, y1)))
    y = -245.0
    while y + 30.0 <= 245.0:
        if not (y < 8.0 and y + 30.0 > -8.0):  # no dash under the taxiway crossing
            markings.append(Marking("runway_centre", WHITE, rect(RUNWAY_X - 0.45, y, RUNWAY_X + 0.45, y + 30.0),
                                    landmark=True))
        y += 50.0

    # --- pavement: taxiway + shoulders, runway + shoulders, apron under the parked aircraft
    pavement = [strip_polygon(route_centreline(start=-60.0), 2 * (TAXIWAY_HALF_WIDTH + SHOULDER)),
                rect(RUNWAY_X - RUNWAY_HALF_WIDTH - 7.5, -260.0, RUNWAY_X + RUNWAY_HALF_WIDTH + 7.5, 260.0),
                rect(112.0, -62.0, 168.0, -9.0)]

    # --- lights
    lights: list[Light] = []
    lid = 1

    def add(kind, pos, color, intensity, radius=0.12, temp=320.0):
        nonlocal lid
        lights.append(Light(lid, kind, tuple(float(v) for v in pos), color, intensity, radius, temp))
        lid += 1

    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(route, axis=0), axis=1))])
    blue, green, red, white = (0.03, 0.25, 1.0), (0.03, 1.0, 0.3), (1.0, 0.03, 0.01), (1.0, 0.95, 0.85)
    for side in (-1.0, 1.0):
        edge = offset_line(route, side * (TAXIWAY_HALF_WIDTH + 1.5))
        on_curve = (route[:, 0] > STRAIGHT1) & (route[:, 1] < TURN_RADIUS)
        next_s = 0.0
        for i in range(len(route)):
            if s[i] + 1e-9 < next_s:
                continue
            if not _on_runway(edge[i:i + 1], 10.0)[0]:
                add("edge", (edge[i, 0], edge[i, 1], 0.3), blue, 4.0)
            next_s = s[i] + (10.0 if on_curve[i] else 30.0)
    for i in range(0, len(route), 30):  # green centreline lights every 15 m, inset (z = 2 cm)
        add("centreline", (route[i, 0], route[i, 1], 0.02), green, 4.0, 0.1)
    for yy in np.arange(-hy + 1.5, hy - 1.0, 3.0):  # in-pavement stop bar 0.5 m before the hold line
        add("stopbar", (HOLD_X - 0.5, yy, 0.03), red, 6.0, 0.1)
    for yy in (-(hy + 2.0), hy + 2.0):  # elevated stop bar lights
        add("stopbar", (HOLD_X - 0.5, yy, 0.6), red, 6.0, 0.14)
    for side in (-1.0, 1.0):
        for yy in np.arange(-240.0, 241.0, 60.0):
            if abs(yy) > 15.0:
                add("runway_edge", (RUNWAY_X + side * (RUNWAY_HALF_WIDTH + 1.0), yy, 0.35), white, 4.0)

    # --- obstacles
    obstacles: list[Obstacle] = []
    oid = 1

    def jit(v, a):
        return float(v + rng.uniform(-a, a))

    def add_obs(cls, mat, prims):
        nonlocal oid
        obstacles.append(Obstacle(oid, cls, mat, prims))
        oid += 1

    paint_yellow = (0.55, 0.42, 0.05)
    paint_white = (0.7, 0.7, 0.68)
    hivis = (0.8, 0.3, 0.03)
    # service vehicles (tugs, a fuel truck, a van); warm engines. Obstacles "on the path" leave
    # the route's +-1.2 m swept by the camera vehicle free, so a sequence never drives through one.

    for (x, y, L, W, H, yaw, col, T) in (
            (18.0, 2.8, 3.6, 1.9, 1.6, 0.15, paint_yellow, 312.0),   # tug half on the path, before the hold
            (45.0, -14.0, 8.0, 2.5, 3.0, 0.0, paint_white, 303.0),   # fuel truck on the runway shoulder
            (182.9, 85.0, 4.5, 2.0, 1.9, 1.5, paint_white, 315.0),   # van half on the path, second straight
            (193.5, 130.0, 6.0, 2.4, 2.6, 1.57, paint_yellow, 306.0)):
        add_obs("vehicle", Material(jit(T, 2.0), 0.92, col),
                [Primitive("box", jit(x, 0.3), jit(y, 0.3), 0.0, H, L / 2, W / 2, jit(yaw, 0.05))])
    # people (cylinders), hi-vis clothing, ~306 K skin/clothing surface
    for (x, y) in ((24.0, -3.5), (128.0, 4.0), (178.0, 110.0), (160.0, 12.0)):
        add_obs("person", Material(jit(305.5, 1.0), 0.98, hivis),
                [Primitive("cylinder", jit(x, 0.2), jit(y, 0.2), 0.0, jit(1.78, 0.08), 0.22)])
    # traffic cones 0.75 m, base radius 0.18 m
    for (x, y) in ((12.0, -4.0), (12.0, 4.5), (52.0, 1.6), (110.0, -2.0), (183.0, 60.0), (176.5, 140.0)):
        add_obs("cone", Material(jit(296.0, 1.5), 0.95, (0.85, 0.2, 0.03)),
                [Primitive("cone", jit(x, 0.1), jit(y, 0.1), 0.0, 0.75, 0.18)])
    # parked aircraft south of the first straight: fuselage along x, left wing overhanging the taxiway
    fus_y = -27.0
    skin = Material(jit(289.0, 0.5), 0.88, (0.75, 0.76, 0.78))
    add_obs("aircraft", skin, [
        Primitive("box", 138.0, fus_y, 1.3, 5.3, 18.0, 2.0),                  # fuselage
        Primitive("box", 138.5, fus_y + 2.5, 0.0, 3.3, 0.2, 0.2),             # main gear legs
        Primitive("box", 138.5, fus_y - 2.5, 0.0, 3.3, 0.2, 0.2),
        Primitive("box", 122.0, fus_y, 0.0, 1.3, 0.15, 0.15),                 # nose gear
        Primitive("cylinder", 136.0, fus_y + 10.0, 1.2, 3.3, 1.2, dT_K=25.0),  # engine nacelle, still warm
    ])
    add_obs("wing", Material(jit(287.5, 0.5), 0.88, (0.75, 0.76, 0.78)), [
        Primitive("box", 139.0, fus_y + 12.5, 3.3, 3.7, 3.0, 10.5),          # root y=-24.5 .. tip y=-3.5
    ])
    # signs: mandatory (red, white inscription) at the hold, location/direction (black/yellow)
    add_obs("sign", Material(jit(294.0, 1.0), 0.9, (0.6, 0.05, 0.04)),
            [Primitive("box", HOLD_X - 1.0, hy + 4.0, 0.3, 1.2, 0.15, 1.4, 0.0, "mandatory")])
    add_obs("sign", Material(jit(294.0, 1.0), 0.9, (0.6, 0.05, 0.04)),
            [Primitive("box", HOLD_X - 1.0, -(hy + 4.0), 0.3, 1.2, 0.15, 1.4, 0.0, "mandatory")])
    add_obs("sign", Material(jit(294.0, 1.0), 0.9, (0.02, 0.02, 0.02)),
            [Primitive("box", 140.0, hy + 5.0, 0.3, 1.2, 0.15, 1.2, 0.0, "location")])
    add_obs("sign", Material(jit(294.0, 1.0), 0.9, (0.6, 0.45, 0.05)),
            [Primitive("box", 180.0 - hy - 5.0, 45.0, 0.3, 1.2, 0.15, 1.2, np.pi / 2, "direction")])

    allpts = np.concatenate(pavement)
    bounds = (float(allpts[:, 0].min()), float(allpts[:, 1].min()), float(allpts[:, 0].max()), float(allpts[:, 1].max()))
    return Airport(seed, markings, pavement, lights, obstacles, route, bounds)
