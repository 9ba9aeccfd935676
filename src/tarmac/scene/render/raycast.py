"""Ray casting: nearest hit of every pixel ray on the ground plane and the obstacle primitives,
sun shadows on the ground, mirror rays of wet ground."""

from __future__ import annotations


import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.scene.cameras import SceneCamera, distort
from tarmac.scene.world import Airport, Primitive, primitive_box_corners
from tarmac.scene.render.ground import SUN_DIR
from tarmac.scene.render.kernels import (
    SHAPE_BOX, SHAPE_CONE, SHAPE_CYLINDER, ground_plane_hits, hit_points, intersect_window, shadow_window,
)


KIND_SKY, KIND_GROUND, KIND_OBSTACLE = 0, 1, 2


def _ray_bounds(camera: SceneCamera):
    key = "_ray_bounds"
    b = camera.__dict__.get(key)
    if b is None:
        r = camera.rays()
        b = (r[..., 0].min(), r[..., 0].max(), r[..., 1].min(), r[..., 1].max())
        camera.__dict__[key] = b
    return b


def _pixel_window(camera: SceneCamera, T_cw: np.ndarray, corners_world: np.ndarray):
    """Conservative pixel bounding box (v0, v1, u0, u1) of a convex solid given its box corners."""
    H, W = camera.height, camera.width
    Pc = corners_world @ T_cw[:3, :3].T + T_cw[:3, 3]
    if np.any(Pc[:, 2] < 0.05):
        if np.all(Pc[:, 2] < 0.05):
            return None
        return 0, H, 0, W
    xn = Pc[:, 0] / Pc[:, 2]
    yn = Pc[:, 1] / Pc[:, 2]
    bx0, bx1, by0, by1 = _ray_bounds(camera)
    x0, x1 = max(xn.min(), bx0), min(xn.max(), bx1)
    y0, y1 = max(yn.min(), by0), min(yn.max(), by1)
    if x0 > x1 or y0 > y1:
        return None
    # the image of the rectangle is bounded by the image of its boundary (the model is a
    # bijection inside the image); sample it densely and pad.
    s = np.linspace(0.0, 1.0, 33)
    bx = np.concatenate([x0 + (x1 - x0) * s, np.full_like(s, x1), x1 - (x1 - x0) * s, np.full_like(s, x0)])
    by = np.concatenate([np.full_like(s, y0), y0 + (y1 - y0) * s, np.full_like(s, y1), y1 - (y1 - y0) * s])
    xd, yd = distort(bx, by, camera.calib.dist_coeffs)
    K = camera.calib.camera_matrix
    u = K[0, 0] * xd + K[0, 2]
    v = K[1, 1] * yd + K[1, 2]
    u0 = max(0, int(np.floor(u.min())) - 2)
    u1 = min(W, int(np.ceil(u.max())) + 3)
    v0 = max(0, int(np.floor(v.min())) - 2)
    v1 = min(H, int(np.ceil(v.max())) + 3)
    if u0 >= u1 or v0 >= v1:
        return None
    return v0, v1, u0, u1


class ViewGeometry:
    """What a view of a camera computes from its world rotation ``R`` and height ``oz`` alone:
    the world ray directions ``dirs = rays @ R.T`` (read-only), and per-pixel maps of the ground
    plane's view that the shading builds once the same rotation comes back (``maps``: the
    sky-gradient weights, the ground plane's transmittance, the wet ground's Fresnel term, the
    mirrored rays; ``shading``). On flat ground a vehicle driving straight keeps its rotation
    and height exactly, so consecutive frames of a straight stretch reuse all of it; any change
    of ``R`` or ``oz``, bit for bit, starts a new one (:func:`view_geometry`), so the numbers are
    those computed afresh. ``reused``: the camera's previous view had the same rotation and
    height (a view seen once, as every frame in a turn, computes per frame and builds no map)."""

    __slots__ = ("key", "oz", "dirs", "maps", "reused")

    def __init__(self, key: bytes, oz: float, dirs: np.ndarray):
        self.key = key
        self.oz = oz
        self.dirs = dirs
        self.maps: dict = {}
        self.reused = False


def view_geometry(camera: SceneCamera, R: np.ndarray, oz: float) -> ViewGeometry:
    """The camera's :class:`ViewGeometry` for world rotation ``R`` and height ``oz``: the one of
    its previous view when both are bit-identical (then ``reused``), else a new one (kept for
    the next view)."""
    key = np.ascontiguousarray(R, np.float64).tobytes() + np.float64(oz).tobytes()
    g = camera.__dict__.get("_view_geometry")
    if g is None or g.key != key:
        d = camera.rays() @ R.T
        d.setflags(write=False)
        g = ViewGeometry(key, float(oz), d)
        camera.__dict__["_view_geometry"] = g
    else:
        g.reused = True
    return g


def _intersect(p: Primitive, o: np.ndarray, d: np.ndarray):
    """Nearest positive hit of rays ``o + t d`` (d: (..., 3)) with a primitive.

    Returns ``t`` (inf where missed), world normals (..., 3) and face coordinates (..., 2)
    (box +-x faces: lateral, height) for printed faces."""
    dx, dy, dz = d[..., 0], d[..., 1], d[..., 2]
    ox, oy, oz = o[0] - p.cx, o[1] - p.cy, o[2]
    inf = np.inf
    face = None
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        if p.shape == "box":
            c, s = np.cos(p.yaw), np.sin(p.yaw)
            lox, loy = c * ox + s * oy, -s * ox + c * oy
            ldx, ldy = c * dx + s * dy, -s * dx + c * dy
            lo = (np.array([-p.hx, -p.hy, p.z0]), np.array([p.hx, p.hy, p.z1]))
            tmins, tmaxs = [], []
            for oo, dd, a, b in ((lox, ldx, lo[0][0], lo[1][0]), (loy, ldy, lo[0][1], lo[1][1]),
                                 (oz, dz, lo[0][2], lo[1][2])):
                dd = np.where(np.abs(dd) < 1e-12, 1e-12, dd)
                t1 = (a - oo) / dd
                t2 = (b - oo) / dd
                tmins.append(np.minimum(t1, t2))
                tmaxs.append(np.maximum(t1, t2))
            tmin_all = np.stack(tmins)
            tn = tmin_all.max(axis=0)
            tf = np.minimum(np.minimum(tmaxs[0], tmaxs[1]), tmaxs[2])
            hit = (tn <= tf) & (tn > 1e-6)
            t = np.where(hit, tn, inf)
            axis = tmin_all.argmax(axis=0)
            ln = np.zeros(d.shape)
            ln[..., 0] = np.where(axis == 0, -np.sign(ldx), 0.0)
            ln[..., 1] = np.where(axis == 1, -np.sign(ldy), 0.0)
            ln[..., 2] = np.where(axis == 2, -np.sign(dz), 0.0)
            n = np.empty_like(ln)
            n[..., 0] = c * ln[..., 0] - s * ln[..., 1]
            n[..., 1] = s * ln[..., 0] + c * ln[..., 1]
            n[..., 2] = ln[..., 2]
            if p.face_pattern is not None:
                tt = np.where(hit, tn, 0.0)
                fy = loy + tt * ldy
                fz = oz + tt * dz
                face = np.stack([np.where(axis == 0, fy, np.nan), fz], axis=-1)
        elif p.shape == "cylinder":
            r = p.hx
            a = dx * dx + dy * dy
            b = 2 * (ox * dx + oy * dy)
            cc = ox * ox + oy * oy - r * r
            disc = b * b - 4 * a * cc
            sq = np.sqrt(np.maximum(disc, 0.0))
            ts = (-b - sq) / (2 * a)
            zs = oz + ts * dz
            side = (disc >= 0) & (ts > 1e-6) & (zs >= p.z0) & (zs <= p.z1) & (a > 1e-18)
            t = np.where(side, ts, inf)
            n = np.zeros(d.shape)
            n[..., 0] = (ox + ts * dx) / r
            n[..., 1] = (oy + ts * dy) / r
            for zc, nz in ((p.z1, 1.0), (p.z0, -1.0)):
                tc = (zc - oz) / dz
                px = ox + tc * dx
                py = oy + tc * dy
                cap = (tc > 1e-6) & (px * px + py * py <= r * r) & (tc < t)
                t = np.where(cap, tc, t)
                for k, val in ((0, 0.0), (1, 0.0), (2, nz)):
                    n[..., k] = np.where(cap, val, n[..., k])
        elif p.shape == "cone":
            kk = (p.hx / (p.z1 - p.z0)) ** 2
            w = p.z1 - oz
            a = dx * dx + dy * dy - kk * dz * dz
            b = 2 * (ox * dx + oy * dy + kk * w * dz)
            cc = ox * ox + oy * oy - kk * w * w
            disc = b * b - 4 * a * cc
            sq = np.sqrt(np.maximum(disc, 0.0))
            t = np.full(dx.shape, inf)
            for root in ((-b - sq) / (2 * a), (-b + sq) / (2 * a)):
                z = oz + root * dz
                ok = (disc >= 0) & (root > 1e-6) & (z >= p.z0) & (z <= p.z1) & (root < t)
                t = np.where(ok, root, t)
            tt = np.where(np.isfinite(t), t, 0.0)
            px, py = ox + tt * dx, oy + tt * dy
            # gradient of x^2 + y^2 - k^2 (z1 - z)^2, using r = k (z1 - z) on the surface
            n = np.stack([px, py, np.sqrt(kk) * np.sqrt(px * px + py * py)], axis=-1)
            n /= np.maximum(np.linalg.norm(n, axis=-1, keepdims=True), 1e-12)
        else:
            raise TarmacError(f"unknown primitive shape {p.shape!r}")
    return t, n, face


_NO_SELECT = np.ones((1, 1), bool)
_NO_KIND = np.zeros((1, 1), np.uint8)
_NO_ID = np.zeros((1, 1), np.int32)
_NO_FACE = np.zeros((1, 1, 2))
_SHAPES = {"box": SHAPE_BOX, "cylinder": SHAPE_CYLINDER, "cone": SHAPE_CONE}


def _intersect_into(p: Primitive, o, d, win, t, kind, object_id, prim, normal, face, obj_id: int, gi: int,
                    select=None) -> int:
    """:func:`_intersect` inside the pixel window ``win``, written into the hit buffers where
    nearer than ``t`` (the Numba kernel ``kernels.intersect_window``, same arithmetic;
    ``kind``/``object_id``/``face`` None: not written; ``select``: only these pixels)."""
    shape = _SHAPES.get(p.shape)
    if shape is None:
        raise TarmacError(f"unknown primitive shape {p.shape!r}")
    v0, v1, u0, u1 = win
    hy = (p.hx / (p.z1 - p.z0)) ** 2 if shape == SHAPE_CONE else p.hy
    c, s = (np.cos(p.yaw), np.sin(p.yaw)) if shape == SHAPE_BOX else (1.0, 0.0)
    return intersect_window(shape, float(p.cx), float(p.cy), float(p.z0), float(p.z1), float(p.hx), float(hy),
                            float(c), float(s), p.face_pattern is not None, np.asarray(o, np.float64), d,
                            v0, v1, u0, u1, t, _NO_KIND if kind is None else kind,
                            _NO_ID if object_id is None else object_id, prim, normal,
                            _NO_FACE if face is None else face, KIND_OBSTACLE, int(obj_id), int(gi),
                            _NO_SELECT if select is None else select)


def cast(airport: Airport, camera: SceneCamera, T_world_vehicle: np.ndarray) -> dict:
    """Geometry of one view: nearest hit per pixel.

    Returns a dict with ``t`` (depth along the optical axis, inf = sky), ``kind``
    (0 sky, 1 ground, 2 obstacle), ``object_id``, ``prim`` (global primitive index, -1 = none),
    ``normal`` (world, (H, W, 3)), ``face`` (printed-face coordinates), ``points`` (world hits),
    ``dirs`` (world ray directions with camera-z component 1, read-only), ``origin`` and ``view``
    (the :class:`ViewGeometry` of the camera's rotation and height).
    """
    T_wc = camera.T_world_camera(T_world_vehicle)
    T_cw = np.linalg.inv(T_wc)
    R = T_wc[:3, :3]
    o = T_wc[:3, 3]
    if o[2] <= 0:
        raise TarmacError(f"camera {camera.name} is at height {o[2]:.3f} m, must be above the ground")
    rays = camera.rays()
    view = view_geometry(camera, R, float(o[2]))  # (d = rays @ R.T, kept while R and o_z stay the same)
    d = view.dirs
    # the ground plane z = 0 first (t = -o_z / d_z for rays going down, else sky), then the obstacles
    t, kind, object_id, prim_idx, normal, face = ground_plane_hits(d, float(o[2]), KIND_GROUND, KIND_SKY)
    prims = []
    for ob in airport.obstacles:
        for p in ob.primitives:
            gi = len(prims)
            prims.append((ob, p))
            win = _pixel_window(camera, T_cw, primitive_box_corners(p))
            if win is not None:
                _intersect_into(p, o, d, win, t, kind, object_id, prim_idx, normal, face, ob.id, gi)
    # points = o + t d (0 for t = inf), and the ground pixels' (x, y, t) in raster order
    points, gx, gy, gt = hit_points(t, d, np.asarray(o, np.float64), kind, KIND_GROUND)
    return dict(t=t, kind=kind, object_id=object_id, prim=prim_idx, prims=prims, normal=normal, face=face,
                points=points, dirs=d, origin=o, T_cw=T_cw, rays=rays, ground_xyt=(gx, gy, gt), view=view)


def _primitive_samples(p: Primitive) -> np.ndarray:
    """Points whose convex hull is the primitive (box) or encloses it within 1 % (round solids)."""
    if p.shape == "box":
        return primitive_box_corners(p)
    a = np.linspace(0.0, 2 * np.pi, 48, endpoint=False)
    r = p.hx / np.cos(np.pi / 48)  # circumscribed polygon
    ring = np.column_stack([p.cx + r * np.cos(a), p.cy + r * np.sin(a)])
    base = np.column_stack([ring, np.full(len(a), p.z0)])
    if p.shape == "cone":
        return np.vstack([base, [[p.cx, p.cy, p.z1]]])
    return np.vstack([base, np.column_stack([ring, np.full(len(a), p.z1)])])


def ground_shadow(airport: Airport, camera: SceneCamera, geo: dict, sun_dir: np.ndarray = SUN_DIR) -> np.ndarray:
    """(H, W) bool: ground pixels in an obstacle's shadow (sun as a directional source).

    Each primitive's shadow on ``z = 0`` is the convex hull of its points projected along the sun
    direction (exact for boxes, a 48-gon for round solids); ground hit points are tested against
    it inside the hull's pixel window.
    """
    H, W = camera.height, camera.width
    shadow = np.zeros((H, W), bool)
    if sun_dir[2] <= 0:
        return shadow
    ground = geo["kind"] == KIND_GROUND
    pts = geo["points"]
    # the primitives' sample points, then the ego vehicle's body (shadow only, render_frame's ego_body)
    solids = [_primitive_samples(p) for _, p in geo["prims"]]
    if geo.get("ego_corners") is not None:
        solids.append(geo["ego_corners"])
    for q in solids:
        g = q[:, :2] - (q[:, 2:3] / sun_dir[2]) * sun_dir[:2]
        hull = cv2.convexHull(g.astype(np.float64).astype(np.float32)).reshape(-1, 2).astype(np.float64)
        if len(hull) < 3:
            continue
        win = _pixel_window(camera, geo["T_cw"], np.column_stack([hull, np.zeros(len(hull))]))
        if win is None:
            continue
        v0, v1, u0, u1 = win
        gm = ground[v0:v1, u0:u1]
        if not gm.any():
            continue
        # convexHull returns the hull in a consistent orientation: inside = same side of every edge
        shadow_window(np.ascontiguousarray(hull), pts, ground, v0, v1, u0, u1, shadow)
    return shadow


def mirror_cast(camera: SceneCamera, geo: dict, select: np.ndarray):
    """Obstacles seen in the ground mirror: for the ground pixels ``select``, the reflected ray
    (direction with ``z`` negated, from the ground hit) is the ray of the camera mirrored in
    ``z = 0``, so every primitive is intersected with that ray, inside the pixel window of the
    primitive's mirror image seen by the real camera.

    Returns ``(t, prim, normal)``: ray parameter of the mirrored hit (inf = the sky is
    reflected), global primitive index (-1), world normal at the hit.
    """
    H, W = camera.height, camera.width
    o = geo["origin"] * [1.0, 1.0, -1.0]
    view = geo.get("view")
    d = None if view is None else view.maps.get("mirror_dirs")
    if d is None:
        d = geo["dirs"] * [1.0, 1.0, -1.0]
        if view is not None and view.reused:  # (the same for every frame of this camera rotation)
            d.setflags(write=False)
            view.maps["mirror_dirs"] = d
    t = np.full((H, W), np.inf)
    prim = np.full((H, W), -1, np.int32)
    normal = np.zeros((H, W, 3))
    for gi, (_, p) in enumerate(geo["prims"]):
        corners = primitive_box_corners(p) * [1.0, 1.0, -1.0]
        win = _pixel_window(camera, geo["T_cw"], corners)
        if win is None:
            continue
        v0, v1, u0, u1 = win
        if not select[v0:v1, u0:u1].any():
            continue
        _intersect_into(p, o, d, win, t, None, None, prim, normal, None, 0, gi, select=select)
    return t, prim, normal
