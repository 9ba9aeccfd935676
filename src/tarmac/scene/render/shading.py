"""Shading per band (visible RGB, LWIR counts), lights, and the sensor models."""

from __future__ import annotations

import zlib

import cv2
import numpy as np

from tarmac.scene.cameras import SceneCamera
from tarmac.scene.weather import Weather
from tarmac.scene.world import Airport, Primitive
from tarmac.scene.render.radiometry import (
    IR_COUNTS_PER_K, IR_GAIN, IR_MAX_COUNT, IR_OFFSET, band_radiance, temperature_to_counts,
)
from tarmac.scene.render.ground import MARK_RES, PAVE_RES, ground_maps
from tarmac.scene.render.kernels import (
    fresnel_map, ground_fields, ir_counts, ir_radiance, ir_temperatures, mirror_hits, norm3, pcg64_set_state,
    pcg64_state, shade_vis_surfaces, sky_fields, sky_fields_mapped, sky_maps, vis_sensor, wet_ground,
    wet_ground_mapped,
)
from tarmac.scene.render.raycast import (
    KIND_GROUND, KIND_OBSTACLE, KIND_SKY, ground_shadow, mirror_cast,
)


#: Elevation scale (rad) of the sky gradient, visible and LWIR.
SKY_SCALE_VIS, SKY_SCALE_IR = 0.25, 0.2


def _sky_vis(weather: Weather, elev: np.ndarray) -> np.ndarray:
    return _sky_vis_w(weather, 1.0 - np.exp(-np.maximum(elev, 0.0) / SKY_SCALE_VIS))


def _sky_vis_w(weather: Weather, w: np.ndarray) -> np.ndarray:
    """Sky colour from the gradient weight ``w = 1 - exp(-max(elev, 0) / 0.25)``."""
    zen = np.array(weather.sky_zenith_rgb)
    hor = np.array(weather.sky_horizon_rgb)
    return hor + (zen - hor) * w[..., None]


def _sky_temp(weather: Weather, elev: np.ndarray) -> np.ndarray:
    return _sky_temp_w(weather, 1.0 - np.exp(-np.maximum(elev, 0.0) / SKY_SCALE_IR))


def _sky_temp_w(weather: Weather, w: np.ndarray) -> np.ndarray:
    """Sky temperature from the gradient weight ``w = 1 - exp(-max(elev, 0) / 0.2)``."""
    return weather.air_temp_K - (weather.air_temp_K - weather.sky_temp_K) * w


def _elevation(d: np.ndarray) -> np.ndarray:
    return np.arcsin(np.clip(d[..., 2] / norm3(d), -1.0, 1.0))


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


def sensor_fpn(camera: SceneCamera):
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


def _ground_fields(airport: Airport, geo: dict, weather: Weather):
    """Per-ground-pixel texture: pavement coverage, (yellow, white) paint coverage, noise."""
    gm = ground_maps(airport)
    sel = geo["kind"] == KIND_GROUND
    x, y, depth = geo["ground_xyt"]  # (the ground pixels' geo["points"][sel] and geo["t"][sel])
    # pavement (bilinear), paint (bilinear on the 4 cm raster) and
    # n = 0.5 noise(3.1 m) + 0.3 noise(0.7 m) + 0.2 fine noise(0.13 m) + 0.1 (1 - fine) - 0.5,
    # fine = clip(1 - depth / 40 m, 0, 1): one Numba pass (kernels.ground_fields)
    pave, paint, n = ground_fields(x, y, depth, gm.pave, gm.x0, gm.y0, PAVE_RES, gm.slot, gm.tiles, gm.x0, gm.y0,
                                   MARK_RES, gm.lattice)
    return sel, x, y, pave, paint, n


def _ray_len(camera: SceneCamera) -> np.ndarray:
    """Length of every pixel's camera-frame ray (x, y, 1), cached per camera."""
    r = camera.__dict__.get("_ray_len")
    if r is None:
        r = norm3(camera.rays())
        camera.__dict__["_ray_len"] = r
    return r


def _view_map(geo: dict, key: tuple, build, *args):
    """A per-pixel map of the view's ray directions, ``build(dirs, *args)``, kept on the view's
    ``ViewGeometry`` (``raycast.view_geometry``) for the next frames with the same camera
    rotation and height; ``key`` names the map and its parameters."""
    maps = geo["view"].maps
    m = maps.get(key)
    if m is None:
        if len(maps) >= 8:  # (parameters changing under a fixed rotation: keep the memory bounded)
            maps.clear()
        m = build(geo["view"].dirs, *args)
        maps[key] = m
    return m


def _sky_fields(geo: dict, ray_len: np.ndarray, neg_beta: float, scale: float, want_ground: bool):
    """``kernels.sky_fields`` of the view (sky gradient weights of the sky pixels and, with
    ``want_ground``, of the ground pixels' mirrored rays, in raster order; the transmittance).
    A view whose rotation came back (``ViewGeometry.reused``: a straight stretch) takes the
    direction-only parts from maps kept for it (``kernels.sky_maps``, ``sky_fields_mapped``:
    the same numbers); a view seen for the first time computes them directly."""
    view = geo["view"]
    if not view.reused:
        return sky_fields(view.dirs, geo["t"], ray_len, geo["kind"], float(neg_beta), float(scale), KIND_SKY,
                          KIND_GROUND, bool(want_ground))
    key = ("sky", float(neg_beta).hex(), float(scale).hex(), bool(want_ground))
    w_map, tr_map = _view_map(geo, key, sky_maps, view.oz, ray_len, float(neg_beta), float(scale), bool(want_ground))
    return sky_fields_mapped(geo["kind"], geo["t"], ray_len, float(neg_beta), w_map, tr_map, KIND_SKY, KIND_GROUND,
                             bool(want_ground))


def _wet_ground(geo: dict, pave, w_mirror, weather: Weather):
    """``kernels.wet_ground`` of the view (the wet pavement's reflectance and mirrored sky per
    ground pixel), the Fresnel term from a map kept for a view whose rotation came back."""
    zen = np.array(weather.sky_zenith_rgb, np.float64)
    hor = np.array(weather.sky_horizon_rgb, np.float64)
    view = geo["view"]
    if not view.reused:
        return wet_ground(view.dirs, geo["kind"], KIND_GROUND, pave, w_mirror, float(weather.wet_reflectance), zen, hor)
    fres = _view_map(geo, ("fresnel",), fresnel_map, view.oz)
    return wet_ground_mapped(geo["kind"], KIND_GROUND, fres, pave, w_mirror, float(weather.wet_reflectance), zen, hor)


def _prim_tables(geo: dict):
    """Per global primitive: albedo (P, 3), printed-face pattern index (-1 = none), (hy, z0, z1)."""
    prims = geo["prims"]
    alb = np.array([ob.material.albedo for ob, _ in prims], np.float64).reshape(-1, 3)
    pat = np.array([-1 if p.face_pattern is None else list(_PATTERN_FG).index(p.face_pattern) for _, p in prims],
                   np.int64)
    gm = np.array([(p.hy, p.z0, p.z1) for _, p in prims], np.float64).reshape(-1, 3)
    return alb, pat, gm


_PATTERN_FG_TABLE = np.array(list(_PATTERN_FG.values()), np.float64)


def shade_vis(airport, camera, T_wv, weather: Weather, geo, rng) -> np.ndarray:
    H, W = camera.height, camera.width
    kind = geo["kind"]
    ray_len = _ray_len(camera)
    E_amb = weather.ambient
    E_sun = weather.sun_irradiance if weather.sun else 0.0
    wet = bool(weather.rain and weather.wet_reflectance > 0)
    # sky gradient weight (sky pixels; the mirrored sky of wet ground pixels) and Koschmieder
    # transmittance (Euclidean distance along the ray): one Numba pass (kernels.sky_fields)
    w_sky, w_mirror, trans = _sky_fields(geo, ray_len, -weather.beta_vis, SKY_SCALE_VIS, wet)
    # ground texture fields, per ground pixel in raster order
    sel, x, y, pave, paint, nz = _ground_fields(airport, geo, weather)
    lit = ~ground_shadow(airport, camera, geo, weather.sun_dir)[sel] if E_sun > 0 else np.ones(pave.shape, bool)
    refl = np.zeros(1)
    mirrored = np.zeros((1, 3))
    if wet:
        # Fresnel reflectance of the wet pavement, cos_i = |d_z| / |d|, and the mirrored sky
        # (_sky_vis of -elev), per ground pixel: one Numba pass (kernels.wet_ground)
        refl, mirrored = _wet_ground(geo, pave, w_mirror, weather)
        # obstacles mirrored by the wet pavement (what disturbs IPM in rain, §5.5.1)
        # (the ground pixels: their t is finite, as the ground plane's hits are)
        tm, pm, nm = mirror_cast(camera, geo, sel)
        # the ground pixels (raster order) whose mirrored ray meets an obstacle (kernels.mirror_hits)
        hit, pmh, nmh, extra = mirror_hits(kind, KIND_GROUND, pm, tm, geo["t"], ray_len, nm)
        if hit.size:
            albm = np.array([geo["prims"][gi][0].material.albedo for gi in range(len(geo["prims"]))])[pmh]
            Lm = albm * (E_amb * (0.55 + 0.45 * nmh[:, 2]) + E_sun * np.clip(nmh @ weather.sun_dir, 0.0, None))[:, None]
            # the reflected path beyond the ground point (extra) is attenuated like any other
            tr_m = np.exp(-weather.beta_vis * extra)[:, None]
            mirrored[hit] = Lm * tr_m + np.array(weather.sky_horizon_rgb) * (1 - tr_m)
    # sky, ground (albedo of grass / asphalt / paint, ambient + sun outside shadows, wet mirror),
    # obstacles (material albedo or printed glyphs; ambient by the normal's z, sun by n . s),
    # then L = L0 t + L_air (1 - t): one Numba pass (kernels.shade_vis_surfaces)
    L = np.empty((H, W, 3))
    alb, pat, gm = _prim_tables(geo)
    shade_vis_surfaces(kind, geo["prim"], geo["normal"], geo["face"], w_sky, trans,
                       np.array(weather.sky_zenith_rgb, np.float64), np.array(weather.sky_horizon_rgb, np.float64),
                       np.array(weather.sky_horizon_rgb, np.float64), pave, paint, nz, lit,
                       np.ascontiguousarray(refl, np.float64), np.ascontiguousarray(mirrored, np.float64),
                       bool(weather.rain), bool(weather.rain and weather.wet_reflectance > 0), float(E_amb), float(E_sun),
                       float(E_sun * max(weather.sun_dir[2], 0.0)), weather.sun_dir, alb, pat, gm, _PATTERN_FG_TABLE, L)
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
    # sensor: exposure, rain streaks on the lens, shot + read noise, gamma to 8 bits (kernels.vis_sensor)
    streak = np.zeros((1, 1), np.float32)
    if weather.rain:
        streak = np.zeros((H, W), np.float32)
        scale = W / 960.0
        for _ in range(int(rng.integers(25, 45))):
            x0, y0 = rng.uniform(0, W), rng.uniform(0, H)
            ln = rng.uniform(15, 45) * scale
            cv2.line(streak, (int(x0), int(y0)), (int(x0 + 0.15 * ln), int(y0 + ln)), 1.0, 1, cv2.LINE_AA)
    out = np.empty((H, W, 3), np.uint8)
    st, normals = _sensor_normals(rng, (H, W, 3))
    vis_sensor(L, float(weather.exposure), streak, normals, float(weather.shot_noise ** 2),
               float(weather.read_noise ** 2), *gamma_tables(), out, st)
    _sensor_normals_done(rng, st)
    return out


_NO_STATE = np.zeros(0, np.uint64)


def _sensor_normals(rng, shape):
    """The sensor noise's standard normals for ``kernels.vis_sensor``/``ir_counts``:
    ``(state, dummy)`` to draw them inside the kernel from ``rng``'s PCG64 state (the same
    deviates as ``rng.standard_normal(shape)``, without the full-frame array), or
    ``(empty, rng.standard_normal(shape))`` for another bit generator."""
    st = pcg64_state(rng)
    if st is None:
        return _NO_STATE, rng.standard_normal(shape)
    return st, np.zeros((1,) * len(shape))


def _sensor_normals_done(rng, st) -> None:
    """Advance ``rng`` past the deviates a kernel drew (:func:`_sensor_normals`)."""
    if st.shape[0]:
        pcg64_set_state(rng, st)


def _gamma_codes(I: np.ndarray) -> np.ndarray:
    """The visible camera's 8-bit code of linear values ``I`` in [0, 1]: ``round(255 I^(1/2.2))``
    (NumPy's ``power`` and ``rint``, the definition the frames are made with)."""
    return np.rint(np.multiply(255.0, np.power(I, 1 / 2.2)))


_GAMMA_THR = None
_GAMMA_BASE = None
#: Bins of ``gamma_tables``' base table over [0, 1] (a power of two).
GAMMA_BINS = 1 << 16


def gamma_tables():
    """``(thresholds, base)`` for ``kernels.vis_sensor``: :func:`gamma_thresholds` and, per bin
    ``b`` of ``GAMMA_BINS`` over [0, 1] (and ``b = GAMMA_BINS`` for ``I = 1``), the code at the
    bin's lower edge ``b / GAMMA_BINS`` (uint8)."""
    global _GAMMA_BASE
    thr = gamma_thresholds()
    if _GAMMA_BASE is None:
        edges = np.arange(GAMMA_BINS + 1, dtype=np.float64) / GAMMA_BINS
        _GAMMA_BASE = np.searchsorted(thr, edges, side="right").astype(np.uint8)
    return thr, _GAMMA_BASE


def gamma_thresholds() -> np.ndarray:
    """``thr[k - 1]``, k = 1..255: the smallest float64 ``I`` in [0, 1] whose 8-bit code
    (:func:`_gamma_codes`) is at least ``k``, found by bisection on the bit patterns of the
    doubles (ordered like their values for ``I >= 0``) with NumPy's own ``power`` and ``rint``.
    The code of any ``I`` is then the number of thresholds at or below it (``kernels.vis_sensor``),
    the same as computing the power: the code is non-decreasing in ``I``
    (``tests/scene/test_render_kernels.py`` checks it around every threshold)."""
    global _GAMMA_THR
    if _GAMMA_THR is None:
        k = np.arange(1, 256, dtype=np.float64)
        lo = np.zeros(255, np.int64)  # bits of 0.0: code 0 < k
        hi = np.full(255, np.array(1.0).view(np.int64))  # bits of 1.0: code 255 >= k
        while np.any(hi - lo > 1):
            mid = lo + (hi - lo) // 2
            ok = _gamma_codes(mid.view(np.float64)) >= k
            hi = np.where(ok, mid, hi)
            lo = np.where(ok, lo, mid)
        _GAMMA_THR = hi.view(np.float64).copy()
    return _GAMMA_THR


def shade_ir(airport, camera, T_wv, weather: Weather, geo, rng, nuc: bool) -> np.ndarray:
    H, W = camera.height, camera.width
    _, _, vig = sensor_fpn(camera)
    netd_counts = weather.ir_netd_K * IR_COUNTS_PER_K
    if nuc:
        counts = np.full((H, W), float(temperature_to_counts(weather.air_temp_K + 4.0)))
    else:
        kind = geo["kind"]
        # sky gradient weights (sky pixels; mirrored rays of ground pixels) and transmittance
        w_sky, w_mirror, trans = _sky_fields(geo, _ray_len(camera), -weather.beta_ir, SKY_SCALE_IR, True)
        sel, x, y, pave, paint, nz = _ground_fields(airport, geo, weather)
        shadow = ground_shadow(airport, camera, geo, weather.sun_dir)[sel] if weather.sun else np.zeros(1, bool)
        # surface temperature and emissivity per pixel (kernels.ir_temperatures):
        #   ground: T = T_grass + (T_asphalt - T_grass) pave + 1.6 noise - (1.2 K sun | 0.3 K) paint
        #           - 3 K pave in shadow (shaded asphalt lags the sunlit one by a few kelvin),
        #           eps = (0.97 + (0.95 - 0.97) pave) (1 - paint) + 0.91 paint (0.96 wet),
        #   obstacles: the material's + the part's dT (+ 4 K max(n . s, 0) in sun),
        #   sky: the sky temperature of the elevation
        T = np.empty((H, W))
        eps = np.empty((H, W))
        prims = geo["prims"]
        prim_temp = np.array([ob.material.temperature_K + p.dT_K for ob, p in prims], np.float64)
        prim_emis = np.array([ob.material.emissivity for ob, _ in prims], np.float64)
        ir_temperatures(kind, geo["prim"], geo["normal"], _sky_temp_w(weather, w_sky), pave, paint,
                        nz, shadow, float(weather.grass_temp_K), float(weather.ground_temp_K - weather.grass_temp_K),
                        1.2 if weather.sun else 0.3, 3.0, bool(weather.rain), bool(weather.sun), weather.sun_dir,
                        prim_temp, prim_emis, T, eps)
        # Planck band radiance of all temperatures at once (table lookup), reflected sky of the
        # ground, reflected surround of obstacles: half sky (at 17 deg elevation), half air
        LB = band_radiance(T)  # (kernels.interp_table: np.interp's numbers)
        L_refl = band_radiance(_sky_temp_w(weather, w_mirror))  # (_sky_temp of -elev)
        T_env = 0.5 * _sky_temp(weather, np.full(1, 0.3)) + 0.5 * weather.air_temp_K
        L_env = float(band_radiance(T_env)[0])
        L_air = float(band_radiance(weather.air_temp_K))
        Lr = np.empty((H, W))
        ir_radiance(kind, LB, eps, L_refl, L_env, trans, L_air, Lr)
        f = camera.calib.camera_matrix[0, 0]
        for lt, u, v, z, dl in _visible_lights(airport, camera, T_wv, geo):
            tr = np.exp(-weather.beta_ir * dl)
            r_px = f * lt.radius_m / z
            iu, iv = int(np.clip(round(u), 0, W - 1)), int(np.clip(round(v), 0, H - 1))
            dL = (band_radiance(lt.temperature_K) - Lr[iv, iu]) * tr
            _light(Lr, u, v, r_px, max(dL, 0.0))
        Lr = cv2.GaussianBlur(Lr, (0, 0), 0.7)
        # counts = IR_OFFSET + IR_GAIN L vig, then apply_ir_sensor's arithmetic (kernels.ir_counts)
        gain_map, offset_map, _ = sensor_fpn(camera)
        out = np.empty((H, W), np.uint16)
        st, normals = _sensor_normals(rng, (H, W))
        ir_counts(Lr, vig, gain_map, offset_map, normals, float(netd_counts), IR_OFFSET, IR_GAIN,
                  float(temperature_to_counts(300.0)), float(IR_MAX_COUNT), out, st)
        _sensor_normals_done(rng, st)
        return out
    return apply_ir_sensor(camera, counts, rng, netd_counts)


def apply_ir_sensor(camera: SceneCamera, counts: np.ndarray, rng: np.random.Generator, noise_counts: float) -> np.ndarray:
    """Residual non-uniformity (after the core's factory NUC), temporal noise, 14-bit clip.

    The per-pixel gain error acts on the deviation from the 300 K reference level, which is
    where a factory two-point correction leaves it small; the offsets (per pixel and per
    column, the readout's column amplifiers) are fixed per camera.
    """
    gain_map, offset_map, _ = sensor_fpn(camera)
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
