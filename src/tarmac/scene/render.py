"""Per-pixel ray-casting renderer of the synthetic airport, visible (RGB) and LWIR (16-bit counts).

Every pixel centre's ray (``SceneCamera.rays``, exact inverse of the OpenCV distortion model)
is intersected with the ground plane and with every obstacle primitive; the nearest hit wins.
Ground truth (``depth``, ``obstacle_mask``, ``ground_mask``, ``object_id``) comes from these
hits, never from the shaded image. Shading, per band:

* visible: Lambertian reflectance under ambient + sun, ground texture from seeded value noise,
  markings from a rasterised coverage map (anti-aliased, 4 cm cells, bilinear), sky by an
  elevation gradient, lights as emissive discs of fixed metric size splatted at their projected
  centres; Koschmieder attenuation ``L = L0 exp(-b d) + L_air (1 - exp(-b d))``; exposure,
  shot + read noise, gamma 1/2.2 to 8 bits.
* LWIR: band radiance (Planck's law integrated over 8-14 um) of ``eps L(T) + (1 - eps) L_refl``,
  the same attenuation with the air's own radiance as airlight, optics blur, linear detector
  response (~30 counts/K at 300 K, 14-bit range in a 16-bit container), fixed-pattern
  non-uniformity (per-pixel gain/offset and column offsets, fixed per camera), dark vignette
  spots in the corners (the lens/window spots of SART, §6.2), temporal noise (NETD), and an
  optional NUC shutter frame every ``nuc_period`` frames.

Units: metres, kelvin, linear radiance relative to a white Lambertian surface under the day's
ambient light (visible), W m^-2 sr^-1 (LWIR band radiance).
"""

from __future__ import annotations

import zlib

import cv2
import numpy as np

from tarmac.errors import TarmacError
from tarmac.scene.cameras import SceneCamera, _distort
from tarmac.scene.weather import Weather
from tarmac.scene.world import Airport, Primitive, primitive_box_corners

SUN_DIR = np.array([np.cos(np.radians(40)) * np.cos(np.radians(-135)),
                    np.cos(np.radians(40)) * np.sin(np.radians(-135)), np.sin(np.radians(40))])
MARK_RES = 0.04  # marking raster cell [m]
MARK_TILE = 200  # cells per tile side (8 m)
PAVE_RES = 0.2

KIND_SKY, KIND_GROUND, KIND_OBSTACLE = 0, 1, 2

# ----------------------------------------------------------------------------- radiometry


def planck_band_radiance(T, lam0_um: float = 8.0, lam1_um: float = 14.0, n: int = 121) -> np.ndarray:
    """Band radiance [W m^-2 sr^-1] of a black body at temperature ``T`` [K] (Planck's law)."""
    h, c, k = 6.62607015e-34, 2.99792458e8, 1.380649e-23
    lam = np.linspace(lam0_um, lam1_um, n) * 1e-6
    T = np.asarray(T, dtype=np.float64)
    spec = 2 * h * c**2 / lam**5 / np.expm1(h * c / (lam * k * T[..., None]))
    return np.trapezoid(spec, lam, axis=-1)


_T_TABLE = np.linspace(180.0, 420.0, 961)
_L_TABLE = planck_band_radiance(_T_TABLE)


def band_radiance(T) -> np.ndarray:
    """Fast table lookup of :func:`planck_band_radiance` (linear interpolation, 0.25 K steps)."""
    return np.interp(np.asarray(T, dtype=np.float64), _T_TABLE, _L_TABLE)


def radiance_to_temperature(L) -> np.ndarray:
    return np.interp(np.asarray(L, dtype=np.float64), _L_TABLE, _T_TABLE)


#: Detector response: counts = IR_OFFSET + IR_GAIN * L, IR_COUNTS_PER_K around 300 K, 300 K -> 8000.
IR_COUNTS_PER_K = 30.0
_dLdT = (band_radiance(300.5) - band_radiance(299.5))
IR_GAIN = float(IR_COUNTS_PER_K / _dLdT)
IR_OFFSET = float(8000.0 - IR_GAIN * band_radiance(300.0))
IR_MAX_COUNT = 16383


def temperature_to_counts(T) -> np.ndarray:
    """Ideal (noise-free, uniform) counts of a black body filling a pixel."""
    return IR_OFFSET + IR_GAIN * band_radiance(T)


# ----------------------------------------------------------------------------- static caches


def _value_lattice(seed: int) -> np.ndarray:
    return np.random.default_rng(np.random.SeedSequence([seed, 0x5EED])).random((256, 256), dtype=np.float64).astype(np.float32)


def _value_noise(lat: np.ndarray, x: np.ndarray, y: np.ndarray, cell: float) -> np.ndarray:
    gx = x / cell
    gy = y / cell
    ix = np.floor(gx)
    iy = np.floor(gy)
    fx = gx - ix
    fy = gy - iy
    fx = fx * fx * (3 - 2 * fx)
    fy = fy * fy * (3 - 2 * fy)
    ix = ix.astype(np.int64) & 255
    iy = iy.astype(np.int64) & 255
    ix1 = (ix + 1) & 255
    iy1 = (iy + 1) & 255
    a = lat[iy, ix]
    b = lat[iy, ix1]
    c = lat[iy1, ix]
    d = lat[iy1, ix1]
    return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy


def _fill(canvas: np.ndarray, poly_px: np.ndarray, shift: int = 4) -> None:
    pts = np.round(poly_px * (1 << shift)).astype(np.int32).reshape(-1, 1, 2)
    cv2.fillPoly(canvas, [pts], 255, lineType=cv2.LINE_AA, shift=shift)


def _densify(poly: np.ndarray, step: float) -> np.ndarray:
    out = []
    closed = np.concatenate([poly, poly[:1]])
    for a, b in zip(closed[:-1], closed[1:]):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        t = np.arange(n)[:, None] / n
        out.append(a + t * (b - a))
    return np.concatenate(out)


class GroundMaps:
    """Static ground data of an airport: pavement coverage, marking coverage tiles, noise lattice."""

    def __init__(self, airport: Airport):
        xmin, ymin, xmax, ymax = airport.bounds
        m = 20.0
        self.x0, self.y0 = xmin - m, ymin - m
        nx = int(np.ceil((xmax - xmin + 2 * m) / PAVE_RES))
        ny = int(np.ceil((ymax - ymin + 2 * m) / PAVE_RES))
        pave = np.zeros((ny, nx), np.uint8)
        for poly in airport.pavement:
            _fill(pave, (poly - [self.x0, self.y0]) / PAVE_RES - 0.5)
        self.pave = pave.astype(np.float32) / 255.0
        # markings: tiles on a global grid anchored at (x0, y0)
        tile_m = MARK_RES * MARK_TILE
        self.ntx = int(np.ceil((xmax - xmin + 2 * m) / tile_m)) + 1
        self.nty = int(np.ceil((ymax - ymin + 2 * m) / tile_m)) + 1
        self.slot = np.zeros((self.nty, self.ntx), np.int32)  # 0 = the empty tile
        tiles: list[np.ndarray] = [np.zeros((2, MARK_TILE, MARK_TILE), np.uint8)]
        for mk in airport.markings:
            ch = 0 if mk.color == "yellow" else 1
            pts = _densify(mk.polygon, tile_m / 4)
            tx = np.floor((pts[:, 0] - self.x0) / tile_m).astype(int)
            ty = np.floor((pts[:, 1] - self.y0) / tile_m).astype(int)
            for (i, j) in set(zip(ty.tolist(), tx.tolist())):
                if not (0 <= i < self.nty and 0 <= j < self.ntx):
                    continue
                if self.slot[i, j] == 0:
                    self.slot[i, j] = len(tiles)
                    tiles.append(np.zeros((2, MARK_TILE, MARK_TILE), np.uint8))
                t = tiles[self.slot[i, j]]
                org = np.array([self.x0 + j * tile_m, self.y0 + i * tile_m])
                canvas = np.ascontiguousarray(t[ch])
                _fill(canvas, (mk.polygon - org) / MARK_RES - 0.5)
                t[ch] = canvas
        self.tiles = np.stack(tiles)  # (n, 2, T, T)
        self.lattice = _value_lattice(airport.seed)

    def pavement(self, x, y):
        gx = (x - self.x0) / PAVE_RES - 0.5
        gy = (y - self.y0) / PAVE_RES - 0.5
        return _bilinear(self.pave, gx, gy)

    def markings(self, x, y):
        """Coverage (yellow, white) in [0, 1] at world points, bilinear on the 4 cm raster."""
        gx = (x - self.x0) / MARK_RES - 0.5
        gy = (y - self.y0) / MARK_RES - 0.5
        ix = np.floor(gx).astype(np.int64)
        iy = np.floor(gy).astype(np.int64)
        fx = (gx - ix).astype(np.float32)
        fy = (gy - iy).astype(np.float32)
        out = np.zeros((2,) + np.shape(x), np.float32)
        for dy, dx, w in ((0, 0, (1 - fx) * (1 - fy)), (0, 1, fx * (1 - fy)), (1, 0, (1 - fx) * fy), (1, 1, fx * fy)):
            cx = ix + dx
            cy = iy + dy
            tx = cx // MARK_TILE
            ty = cy // MARK_TILE
            ok = (tx >= 0) & (tx < self.ntx) & (ty >= 0) & (ty < self.nty)
            s = np.where(ok, self.slot[np.clip(ty, 0, self.nty - 1), np.clip(tx, 0, self.ntx - 1)], 0)
            ly = cy - ty * MARK_TILE
            lx = cx - tx * MARK_TILE
            for ch in (0, 1):
                out[ch] += w * self.tiles[s, ch, ly, lx]
        return out / 255.0


def _bilinear(img: np.ndarray, gx, gy):
    h, w = img.shape
    gx = np.clip(gx, 0, w - 1.001)
    gy = np.clip(gy, 0, h - 1.001)
    ix = gx.astype(np.int64)
    iy = gy.astype(np.int64)
    fx = gx - ix
    fy = gy - iy
    a = img[iy, ix]
    b = img[iy, ix + 1]
    c = img[iy + 1, ix]
    d = img[iy + 1, ix + 1]
    return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy


def ground_maps(airport: Airport) -> GroundMaps:
    gm = airport.cache.get("ground_maps")
    if gm is None:
        gm = GroundMaps(airport)
        airport.cache["ground_maps"] = gm
    return gm


# ----------------------------------------------------------------------------- ray casting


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
    xd, yd = _distort(bx, by, camera.calib.dist_coeffs)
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


def cast(airport: Airport, camera: SceneCamera, T_world_vehicle: np.ndarray) -> dict:
    """Geometry of one view: nearest hit per pixel.

    Returns a dict with ``t`` (depth along the optical axis, inf = sky), ``kind``
    (0 sky, 1 ground, 2 obstacle), ``object_id``, ``prim`` (global primitive index, -1 = none),
    ``normal`` (world, (H, W, 3)), ``face`` (printed-face coordinates), ``points`` (world hits),
    ``dirs`` (world ray directions with camera-z component 1) and ``origin``.
    """
    T_wc = camera.T_world_camera(T_world_vehicle)
    T_cw = np.linalg.inv(T_wc)
    R = T_wc[:3, :3]
    o = T_wc[:3, 3]
    if o[2] <= 0:
        raise TarmacError(f"camera {camera.name} is at height {o[2]:.3f} m, must be above the ground")
    rays = camera.rays()
    d = rays @ R.T
    H, W = camera.height, camera.width
    with np.errstate(divide="ignore", invalid="ignore"):
        tg = np.where(d[..., 2] < -1e-12, -o[2] / d[..., 2], np.inf)
    t = tg.copy()
    kind = np.where(np.isfinite(tg), KIND_GROUND, KIND_SKY).astype(np.uint8)
    object_id = np.zeros((H, W), np.int32)
    prim_idx = np.full((H, W), -1, np.int32)
    normal = np.zeros((H, W, 3))
    normal[..., 2] = 1.0
    face = np.full((H, W, 2), np.nan)
    gi = 0
    prims = []
    for ob in airport.obstacles:
        for p in ob.primitives:
            prims.append((ob, p))
            win = _pixel_window(camera, T_cw, primitive_box_corners(p))
            if win is not None:
                v0, v1, u0, u1 = win
                tp, n_p, f_p = _intersect(p, o, d[v0:v1, u0:u1])
                sub_t = t[v0:v1, u0:u1]
                better = tp < sub_t
                if np.any(better):
                    sub_t[better] = tp[better]
                    kind[v0:v1, u0:u1][better] = KIND_OBSTACLE
                    object_id[v0:v1, u0:u1][better] = ob.id
                    prim_idx[v0:v1, u0:u1][better] = gi
                    normal[v0:v1, u0:u1][better] = n_p[better]
                    if f_p is not None:
                        face[v0:v1, u0:u1][better] = f_p[better]
                    else:
                        face[v0:v1, u0:u1][better] = np.nan
            gi += 1
    tt = np.where(np.isfinite(t), t, 0.0)
    points = o + tt[..., None] * d
    return dict(t=t, kind=kind, object_id=object_id, prim=prim_idx, prims=prims, normal=normal, face=face,
                points=points, dirs=d, origin=o, T_cw=T_cw, rays=rays)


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
    for _, p in geo["prims"]:
        q = _primitive_samples(p)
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
        x = pts[v0:v1, u0:u1, 0]
        y = pts[v0:v1, u0:u1, 1]
        # convexHull returns the hull in a consistent orientation: inside = same side of every edge
        e0 = hull
        e1 = np.roll(hull, -1, axis=0)
        cross = [(b[0] - a[0]) * (y - a[1]) - (b[1] - a[1]) * (x - a[0]) for a, b in zip(e0, e1)]
        cross = np.stack(cross)
        inside = np.all(cross >= 0, axis=0) | np.all(cross <= 0, axis=0)
        shadow[v0:v1, u0:u1] |= inside & gm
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
    d = geo["dirs"] * [1.0, 1.0, -1.0]
    t = np.full((H, W), np.inf)
    prim = np.full((H, W), -1, np.int32)
    normal = np.zeros((H, W, 3))
    for gi, (_, p) in enumerate(geo["prims"]):
        corners = primitive_box_corners(p) * [1.0, 1.0, -1.0]
        win = _pixel_window(camera, geo["T_cw"], corners)
        if win is None:
            continue
        v0, v1, u0, u1 = win
        sel = select[v0:v1, u0:u1]
        if not sel.any():
            continue
        tp, n_p, _ = _intersect(p, o, d[v0:v1, u0:u1])
        sub_t = t[v0:v1, u0:u1]
        better = sel & (tp < sub_t)
        if better.any():
            sub_t[better] = tp[better]
            prim[v0:v1, u0:u1][better] = gi
            normal[v0:v1, u0:u1][better] = n_p[better]
    return t, prim, normal


# ----------------------------------------------------------------------------- shading helpers


def _sky_vis(weather: Weather, elev: np.ndarray) -> np.ndarray:
    zen = np.array(weather.sky_zenith_rgb)
    hor = np.array(weather.sky_horizon_rgb)
    w = 1.0 - np.exp(-np.maximum(elev, 0.0) / 0.25)
    return hor + (zen - hor) * w[..., None]


def _sky_temp(weather: Weather, elev: np.ndarray) -> np.ndarray:
    w = 1.0 - np.exp(-np.maximum(elev, 0.0) / 0.2)
    return weather.air_temp_K - (weather.air_temp_K - weather.sky_temp_K) * w


def _elevation(d: np.ndarray) -> np.ndarray:
    return np.arcsin(np.clip(d[..., 2] / np.linalg.norm(d, axis=-1), -1.0, 1.0))


_PATTERN_FG = {"mandatory": (0.8, 0.8, 0.78), "location": (0.6, 0.45, 0.05), "direction": (0.02, 0.02, 0.02)}


def _face_glyphs(fy: np.ndarray, fz: np.ndarray, p: Primitive) -> np.ndarray:
    """Procedural inscription on a sign face: a row of block 'letters' with a border."""
    zc = 0.5 * (p.z0 + p.z1)
    hz = 0.5 * (p.z1 - p.z0)
    border = (np.abs(fy) > p.hy - 0.05) | (np.abs(fz - zc) > hz - 0.05)
    letters = (np.abs(fz - zc) < 0.5 * hz) & (np.abs(fy) < 0.8 * p.hy) & (np.mod(fy + 10.0, 0.22) < 0.14)
    return border | letters


def _splat(img: np.ndarray, u: float, v: float, sigma_u: float, sigma_v: float, amp) -> None:
    """Add an anisotropic Gaussian of peak ``amp`` (scalar or per-channel) centred at (u, v)."""
    H, W = img.shape[:2]
    ru, rv = 4.0 * sigma_u + 1, 4.0 * sigma_v + 1
    u0, u1 = max(0, int(np.floor(u - ru))), min(W, int(np.ceil(u + ru)) + 1)
    v0, v1 = max(0, int(np.floor(v - rv))), min(H, int(np.ceil(v + rv)) + 1)
    if u0 >= u1 or v0 >= v1:
        return
    gu = np.exp(-0.5 * ((np.arange(u0, u1) - u) / sigma_u) ** 2)
    gv = np.exp(-0.5 * ((np.arange(v0, v1) - v) / sigma_v) ** 2)
    g = gv[:, None] * gu[None, :]
    if img.ndim == 3:
        img[v0:v1, u0:u1] += g[..., None] * np.asarray(amp)[None, None, :]
    else:
        img[v0:v1, u0:u1] += g * amp


def _disc(img: np.ndarray, u: float, v: float, r: float, amp) -> None:
    """Add an anti-aliased disc of radius ``r`` px and radiance ``amp`` centred at (u, v)."""
    H, W = img.shape[:2]
    u0, u1 = max(0, int(np.floor(u - r - 1))), min(W, int(np.ceil(u + r + 1)) + 1)
    v0, v1 = max(0, int(np.floor(v - r - 1))), min(H, int(np.ceil(v + r + 1)) + 1)
    if u0 >= u1 or v0 >= v1:
        return
    gv, gu = np.mgrid[v0:v1, u0:u1]
    cov = np.clip(r + 0.5 - np.hypot(gu - u, gv - v), 0.0, 1.0)
    if img.ndim == 3:
        img[v0:v1, u0:u1] += cov[..., None] * np.asarray(amp)[None, None, :]
    else:
        img[v0:v1, u0:u1] += cov * amp


def _light(img: np.ndarray, u: float, v: float, r_px: float, radiance) -> None:
    """A light of projected radius ``r_px``: an anti-aliased disc when it spans pixels, else a
    0.7 px Gaussian carrying the disc's flux (pi r^2 radiance)."""
    if r_px >= 1.0:
        _disc(img, u, v, r_px, radiance)
    else:
        sig = 0.7
        _splat(img, u, v, sig, sig, np.asarray(radiance) * r_px ** 2 / (2 * sig ** 2))


def _visible_lights(airport: Airport, camera: SceneCamera, T_world_vehicle, geo: dict, mirror: bool = False):
    """Projected lights not hidden by geometry: list of (light, u, v, depth_z, distance)."""
    if not airport.lights:
        return []
    P = np.array([lt.position for lt in airport.lights])
    if mirror:
        P = P * [1.0, 1.0, -1.0]
    uv, z, vis = camera.project(P, T_world_vehicle)
    out = []
    t = geo["t"]
    kind = geo["kind"]
    o = geo["origin"]
    for i in np.nonzero(vis)[0]:
        u, v = uv[i]
        iu = int(np.clip(np.rint(u), 0, camera.width - 1))
        iv = int(np.clip(np.rint(v), 0, camera.height - 1))
        lt = airport.lights[i]
        if mirror:
            if kind[iv, iu] != KIND_GROUND:
                continue
        elif t[iv, iu] < z[i] - max(0.25, 0.01 * z[i]) and kind[iv, iu] == KIND_OBSTACLE:
            continue
        dist = float(np.linalg.norm(P[i] - o))
        out.append((lt, float(u), float(v), float(z[i]), dist))
    return out


def _sensor_fpn(camera: SceneCamera):
    """Fixed-pattern non-uniformity and vignette of an LWIR camera, fixed per camera name."""
    key = "_ir_fpn"
    f = camera.__dict__.get(key)
    if f is None:
        H, W = camera.height, camera.width
        rng = np.random.default_rng(np.random.SeedSequence([zlib.crc32(camera.name.encode()), W, H]))
        gain = 1.0 + 0.02 * rng.standard_normal((H, W))
        offset = 4.0 * rng.standard_normal((H, W)) + 6.0 * rng.standard_normal(W)[None, :]
        offset += 8.0 * np.sin(np.linspace(0, 3 * np.pi, W))[None, :]
        v, u = np.mgrid[0:H, 0:W].astype(np.float64)
        vig = np.ones((H, W))
        s = 0.075 * np.hypot(W, H)
        for cu, cv in ((0, 0), (W - 1, 0), (0, H - 1), (W - 1, H - 1)):
            depth = 0.15 + 0.07 * rng.random()
            vig -= depth * np.exp(-((u - cu) ** 2 + (v - cv) ** 2) / (2 * s * s))
        f = (gain, offset, vig)
        camera.__dict__[key] = f
    return f


# ----------------------------------------------------------------------------- public API


def render_frame(airport: Airport, T_world_vehicle, camera: SceneCamera, weather: Weather, *,
                 frame_index: int = 0, rng: np.random.Generator | None = None, nuc_period: int = 0) -> dict:
    """Render one frame of ``camera`` at vehicle pose ``T_world_vehicle``.

    Parameters
    ----------
    rng
        Source of the temporal noise (sensor noise, rain streaks). ``None`` uses a generator
        seeded from ``frame_index`` and the camera name, so output is always reproducible.
    nuc_period
        LWIR only: every ``nuc_period``-th frame (``frame_index % nuc_period == nuc_period - 1``)
        is a NUC shutter frame (uniform shutter at air temperature + 4 K seen through the FPN).
        0 disables it.

    Returns
    -------
    dict with ``image`` (vis: (H, W, 3) uint8 RGB; ir: (H, W) uint16 counts), ``depth``
    (float32 metres along the camera z axis, inf for sky), ``obstacle_mask``, ``ground_mask``
    (uint8 0/1), ``object_id`` (int32, 0 = none) and ``nuc_frame`` (bool).
    """
    T_world_vehicle = np.asarray(T_world_vehicle, dtype=np.float64)
    if T_world_vehicle.shape != (4, 4):
        raise TarmacError(f"T_world_vehicle must be 4x4, got shape {T_world_vehicle.shape}")
    if nuc_period < 0:
        raise TarmacError(f"nuc_period must be >= 0, got {nuc_period}")
    if rng is None:
        rng = np.random.default_rng(np.random.SeedSequence([int(frame_index), zlib.crc32(camera.name.encode())]))
    geo = cast(airport, camera, T_world_vehicle)
    if camera.band == "vis":
        image = _shade_vis(airport, camera, T_world_vehicle, weather, geo, rng)
        nuc = False
    else:
        nuc = nuc_period > 0 and frame_index % nuc_period == nuc_period - 1
        image = _shade_ir(airport, camera, T_world_vehicle, weather, geo, rng, nuc)
    kind = geo["kind"]
    return dict(image=image, depth=geo["t"].astype(np.float32),
                obstacle_mask=(kind == KIND_OBSTACLE).astype(np.uint8),
                ground_mask=(kind == KIND_GROUND).astype(np.uint8),
                object_id=geo["object_id"], nuc_frame=nuc)


def _ground_fields(airport: Airport, geo: dict, weather: Weather):
    """Per-ground-pixel texture: pavement coverage, (yellow, white) paint coverage, noise."""
    gm = ground_maps(airport)
    sel = geo["kind"] == KIND_GROUND
    pts = geo["points"][sel]
    x, y = pts[:, 0], pts[:, 1]
    pave = gm.pavement(x, y).astype(np.float32)
    paint = gm.markings(x, y)
    lat = gm.lattice
    depth = geo["t"][sel]
    fine = np.clip(1.0 - depth / 40.0, 0.0, 1.0).astype(np.float32)
    n = (0.5 * _value_noise(lat, x, y, 3.1) + 0.3 * _value_noise(lat, x + 17.3, y - 5.1, 0.7)
         + 0.2 * fine * _value_noise(lat, x - 3.7, y + 9.9, 0.13) + 0.1 * (1 - fine)) - 0.5
    return sel, x, y, pave, paint, n.astype(np.float32)


def _shade_vis(airport, camera, T_wv, weather: Weather, geo, rng) -> np.ndarray:
    H, W = camera.height, camera.width
    L = np.zeros((H, W, 3))
    kind = geo["kind"]
    d = geo["dirs"]
    ray_len = np.linalg.norm(geo["rays"], axis=-1)
    elev = _elevation(d)
    E_amb = weather.ambient
    E_sun = weather.sun_irradiance if weather.sun else 0.0
    # sky
    sky = kind == KIND_SKY
    L[sky] = _sky_vis(weather, elev[sky])
    # ground
    sel, x, y, pave, paint, nz = _ground_fields(airport, geo, weather)
    asphalt = np.array([0.11, 0.11, 0.115]) * (1.0 + 0.6 * nz[:, None])
    grass = np.array([0.09, 0.16, 0.05]) * (1.0 + 0.9 * nz[:, None])
    if weather.rain:
        asphalt *= 0.55
        grass *= 0.7
    alb = grass + (asphalt - grass) * pave[:, None]
    yellow = np.array([0.55, 0.40, 0.04]) * (0.9 + 0.2 * nz[:, None])
    white = np.array([0.72, 0.72, 0.70]) * (0.9 + 0.2 * nz[:, None])
    if weather.rain:
        yellow = yellow * 0.8
        white = white * 0.8
    alb = alb * (1 - paint[0] - paint[1]).clip(0, 1)[:, None] + yellow * paint[0][:, None] + white * paint[1][:, None]
    if E_sun > 0:
        lit = ~ground_shadow(airport, camera, geo)[sel]
        Lg = alb * (E_amb + E_sun * max(SUN_DIR[2], 0.0) * lit)[:, None]
    else:
        Lg = alb * E_amb
    if weather.rain and weather.wet_reflectance > 0:
        cos_i = np.abs(d[sel][:, 2]) / np.linalg.norm(d[sel], axis=-1)
        fres = 0.02 + 0.98 * (1 - cos_i) ** 5
        refl = weather.wet_reflectance * np.clip(fres * 4.0, 0.05, 1.0) * pave
        mirrored = _sky_vis(weather, -elev[sel])
        # obstacles mirrored by the wet pavement (what disturbs IPM in rain, §5.5.1)
        tm, pm, nm = mirror_cast(camera, geo, sel & np.isfinite(geo["t"]) & (kind == KIND_GROUND))
        hit = pm[sel] >= 0
        if hit.any():
            albm = np.array([geo["prims"][gi][0].material.albedo for gi in range(len(geo["prims"]))])[pm[sel][hit]]
            nmh = nm[sel][hit]
            Lm = albm * (E_amb * (0.55 + 0.45 * nmh[:, 2]) + E_sun * np.clip(nmh @ SUN_DIR, 0.0, None))[:, None]
            # the reflected path beyond the ground point is attenuated like any other
            extra = (tm[sel][hit] - geo["t"][sel][hit]) * ray_len[sel][hit]
            tr_m = np.exp(-weather.beta_vis * extra)[:, None]
            mirrored[hit] = Lm * tr_m + np.array(weather.sky_horizon_rgb) * (1 - tr_m)
        Lg = Lg * (1 - refl[:, None]) + mirrored * refl[:, None]
    L[sel] = Lg
    # obstacles
    obs = np.nonzero(kind == KIND_OBSTACLE)
    if obs[0].size:
        pidx = geo["prim"][obs]
        nrm = geo["normal"][obs]
        albo = np.zeros((pidx.size, 3))
        for gi in np.unique(pidx):
            ob, p = geo["prims"][gi]
            m = pidx == gi
            albo[m] = ob.material.albedo
            if p.face_pattern is not None:
                f = geo["face"][obs][m]
                on_face = np.isfinite(f[:, 0])
                gl = np.zeros(on_face.shape, bool)
                gl[on_face] = _face_glyphs(f[on_face, 0], f[on_face, 1], p)
                sub = albo[m]
                sub[gl] = _PATTERN_FG[p.face_pattern]
                albo[m] = sub
        shade = E_amb * (0.55 + 0.45 * nrm[:, 2]) + E_sun * np.clip(nrm @ SUN_DIR, 0.0, None)
        L[obs] = albo * shade[:, None]
    # Koschmieder (per pixel, Euclidean distance along the ray)
    dist = np.where(np.isfinite(geo["t"]), geo["t"] * ray_len, np.inf)
    trans = np.exp(-weather.beta_vis * dist)
    air = np.array(weather.sky_horizon_rgb)
    nsky = ~sky
    L[nsky] = L[nsky] * trans[nsky][:, None] + air * (1 - trans[nsky][:, None])
    # lights (emissive discs of fixed metric size), their halo in fog, their wet mirror image
    f = camera.calib.camera_matrix[0, 0]
    for lt, u, v, z, dl in _visible_lights(airport, camera, T_wv, geo):
        tr = np.exp(-weather.beta_vis * dl)
        r_px = f * lt.radius_m / z
        _light(L, u, v, r_px, lt.intensity * np.array(lt.color) * tr)
        # lens bloom: a faint halo that keeps a saturated light's colour visible at night
        hs = max(1.5, 1.5 * r_px)
        _splat(L, u, v, hs, hs, 0.01 * lt.intensity * np.array(lt.color) * tr)
        if weather.beta_vis * 50 > 0.5:  # forward-scattering glow around lights in fog
            gs = max(2.0, f * 0.6 / z)
            _splat(L, u, v, gs, gs, 0.01 * lt.intensity * np.array(lt.color) * tr * (1 - tr))
    if weather.rain and weather.wet_reflectance > 0:
        for lt, u, v, z, dl in _visible_lights(airport, camera, T_wv, geo, mirror=True):
            tr = np.exp(-weather.beta_vis * dl)
            sig = max(0.8, f * lt.radius_m / z / 1.5)
            _splat(L, u, v, sig, 3.5 * sig, weather.wet_reflectance * 0.5 * lt.intensity * np.array(lt.color) * tr)
    # sensor: exposure, noise, gamma
    I = L * weather.exposure
    if weather.rain:
        streak = np.zeros((H, W), np.float32)
        scale = W / 960.0
        for _ in range(int(rng.integers(25, 45))):
            x0, y0 = rng.uniform(0, W), rng.uniform(0, H)
            ln = rng.uniform(15, 45) * scale
            cv2.line(streak, (int(x0), int(y0)), (int(x0 + 0.15 * ln), int(y0 + ln)), 1.0, 1, cv2.LINE_AA)
        I = I * (1 - 0.25 * streak[..., None]) + 0.25 * streak[..., None] * 0.8
    I = np.clip(I, 0.0, None)
    noise = rng.standard_normal((H, W, 3)) * np.sqrt(weather.shot_noise ** 2 * np.minimum(I, 1.0) + weather.read_noise ** 2)
    I = np.clip(I + noise, 0.0, 1.0)
    return np.round(255.0 * I ** (1 / 2.2)).astype(np.uint8)


def _shade_ir(airport, camera, T_wv, weather: Weather, geo, rng, nuc: bool) -> np.ndarray:
    H, W = camera.height, camera.width
    _, _, vig = _sensor_fpn(camera)
    netd_counts = weather.ir_netd_K * IR_COUNTS_PER_K
    if nuc:
        counts = np.full((H, W), float(temperature_to_counts(weather.air_temp_K + 4.0)))
    else:
        kind = geo["kind"]
        d = geo["dirs"]
        elev = _elevation(d)
        Lr = np.zeros((H, W))
        sky = kind == KIND_SKY
        Lr[sky] = band_radiance(_sky_temp(weather, elev[sky]))
        sel, x, y, pave, paint, nz = _ground_fields(airport, geo, weather)
        Tg = weather.grass_temp_K + (weather.ground_temp_K - weather.grass_temp_K) * pave + 1.6 * nz
        paint_cov = np.clip(paint[0] + paint[1], 0, 1)
        Tg = Tg - (1.2 if weather.sun else 0.3) * paint_cov
        if weather.sun:  # shaded asphalt lags the sunlit one by a few kelvin
            Tg = Tg - 3.0 * pave * ground_shadow(airport, camera, geo)[sel]
        eps = (0.97 + (0.95 - 0.97) * pave) * (1 - paint_cov) + 0.91 * paint_cov
        if weather.rain:
            eps = np.full_like(eps, 0.96)
        L_refl = band_radiance(_sky_temp(weather, -elev[sel]))
        Lr[sel] = eps * band_radiance(Tg) + (1 - eps) * L_refl
        obs = np.nonzero(kind == KIND_OBSTACLE)
        if obs[0].size:
            pidx = geo["prim"][obs]
            nrm = geo["normal"][obs]
            To = np.zeros(pidx.size)
            eo = np.zeros(pidx.size)
            for gi in np.unique(pidx):
                ob, p = geo["prims"][gi]
                m = pidx == gi
                To[m] = ob.material.temperature_K + p.dT_K
                eo[m] = ob.material.emissivity
            if weather.sun:
                To = To + 4.0 * np.clip(nrm @ SUN_DIR, 0.0, None)
            # reflected surround: half sky (at 17 deg elevation), half ground/air temperature
            T_env = 0.5 * _sky_temp(weather, np.full(pidx.size, 0.3)) + 0.5 * weather.air_temp_K
            L_env = band_radiance(T_env)
            Lr[obs] = eo * band_radiance(To) + (1 - eo) * L_env
        ray_len = np.linalg.norm(geo["rays"], axis=-1)
        dist = np.where(np.isfinite(geo["t"]), geo["t"] * ray_len, np.inf)
        trans = np.exp(-weather.beta_ir * dist)
        L_air = float(band_radiance(weather.air_temp_K))
        nsky = ~sky
        Lr[nsky] = Lr[nsky] * trans[nsky] + L_air * (1 - trans[nsky])
        f = camera.calib.camera_matrix[0, 0]
        for lt, u, v, z, dl in _visible_lights(airport, camera, T_wv, geo):
            tr = np.exp(-weather.beta_ir * dl)
            r_px = f * lt.radius_m / z
            iu, iv = int(np.clip(round(u), 0, W - 1)), int(np.clip(round(v), 0, H - 1))
            dL = (band_radiance(lt.temperature_K) - Lr[iv, iu]) * tr
            _light(Lr, u, v, r_px, max(dL, 0.0))
        Lr = cv2.GaussianBlur(Lr, (0, 0), 0.7)
        counts = IR_OFFSET + IR_GAIN * Lr * vig
    return apply_ir_sensor(camera, counts, rng, netd_counts)


def apply_ir_sensor(camera: SceneCamera, counts: np.ndarray, rng: np.random.Generator, noise_counts: float) -> np.ndarray:
    """Residual non-uniformity (after the core's factory NUC), temporal noise, 14-bit clip.

    The per-pixel gain error acts on the deviation from the 300 K reference level, which is
    where a factory two-point correction leaves it small; the offsets (per pixel and per
    column, the readout's column amplifiers) are fixed per camera.
    """
    gain_map, offset_map, _ = _sensor_fpn(camera)
    ref = float(temperature_to_counts(300.0))
    counts = ref + (counts - ref) * gain_map + offset_map + noise_counts * rng.standard_normal(counts.shape)
    return np.clip(np.round(counts), 0, IR_MAX_COUNT).astype(np.uint16)


def ir_to_uint8(counts: np.ndarray, lo_pct: float = 1.0, hi_pct: float = 99.0) -> np.ndarray:
    """Percentile stretch of LWIR counts to 8 bits, for display and 8-bit detectors."""
    c = np.asarray(counts, dtype=np.float64)
    lo, hi = np.percentile(c, [lo_pct, hi_pct])
    if hi <= lo:
        hi = lo + 1.0
    return np.clip(np.round(255.0 * (c - lo) / (hi - lo)), 0, 255).astype(np.uint8)
