"""Renderer: exact geometry (rays, depth, masks, lights), weather physics, determinism, LWIR sensor."""

from __future__ import annotations

from dataclasses import replace

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.scene import render as R
from tarmac.scene.cameras import (VIS_CORNER_DISTORTION, SceneCamera, corner_distortion, default_ir_camera,
                                  default_vis_camera)
from tarmac.scene.weather import KOSCHMIEDER, PRESETS, get_weather
from tarmac.scene.world import (HOLD_X, Airport, Material, Obstacle, Primitive, build_airport, primitive_box_corners,
                                rect)


@pytest.fixture(scope="module")
def airport():
    return build_airport(0)


@pytest.fixture(scope="module")
def vis_small():
    return default_vis_camera().scaled(0.5, "vis_small")


@pytest.fixture(scope="module")
def ir_small():
    return default_ir_camera().scaled(0.5, "ir_small")


def pose(x, y, yaw_deg):
    c, s = np.cos(np.radians(yaw_deg)), np.sin(np.radians(yaw_deg))
    T = np.eye(4)
    T[:2, :2] = [[c, -s], [s, c]]
    T[:2, 3] = [x, y]
    return T


def independent_rays(cam: SceneCamera, u, v):
    """Normalised rays of pixel positions through OpenCV's own iterative undistortion."""
    pts = np.column_stack([u, v]).astype(np.float64).reshape(-1, 1, 2)
    crit = (cv2.TERM_CRITERIA_COUNT | cv2.TERM_CRITERIA_EPS, 200, 1e-14)
    n = cv2.undistortPoints(pts, cam.calib.camera_matrix, cam.calib.dist_coeffs, R=np.eye(3), P=np.eye(3), criteria=crit)
    n = n.reshape(-1, 2)
    return np.column_stack([n, np.ones(len(n))])


# ----------------------------------------------------------------------------- cameras


@pytest.mark.parametrize("make", [default_vis_camera, default_ir_camera])
def test_rays_are_the_exact_inverse_of_projectpoints(make):
    cam = make()
    rays = cam.rays().reshape(-1, 3)
    uv, _ = cv2.projectPoints(rays.reshape(-1, 1, 3), np.zeros(3), np.zeros(3),
                              cam.calib.camera_matrix, cam.calib.dist_coeffs)
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    err = np.abs(uv.reshape(cam.height, cam.width, 2) - np.stack([u, v], axis=-1)).max()
    assert err < 1e-6, f"{cam.name}: ray reprojection error {err:.3g} px"
    # the model is monotone over the whole image (no fold-back inside the field)
    r_img = np.hypot(rays[:, 0], rays[:, 1]).max()
    assert r_img < cam.r_monotone


@pytest.mark.parametrize("make", [default_vis_camera, default_ir_camera])
def test_calibration_file_describes_the_camera_exactly(make, tmp_path):
    """What a sequence stores (``save_calibration``) reproduces the rendering projection."""
    from tarmac.calib.camfile import load_calibration, save_calibration

    cam = make().scaled(0.25)
    save_calibration(tmp_path / "c.yaml", cam.calib)
    back = load_calibration(tmp_path / "c.yaml")
    assert back.image_size == cam.calib.image_size
    uv, _ = cv2.projectPoints(cam.rays().reshape(-1, 1, 3), np.zeros(3), np.zeros(3), back.camera_matrix, back.dist_coeffs)
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    assert np.abs(uv.reshape(cam.height, cam.width, 2) - np.stack([u, v], axis=-1)).max() < 1e-6


def test_vis_camera_matches_the_thesis_camera():
    cam = default_vis_camera()
    assert (cam.width, cam.height) == (960, 720)
    assert abs(corner_distortion(cam) - VIS_CORNER_DISTORTION) < 1e-9
    K = cam.calib.camera_matrix
    x, _ = cam.undistort_pixels(np.array([-0.5, cam.width - 0.5]), np.array([K[1, 2]] * 2))
    _, y = cam.undistort_pixels(np.array([K[0, 2]] * 2), np.array([-0.5, cam.height - 0.5]))
    hfov = np.degrees(np.arctan(-x[0]) + np.arctan(x[1]))
    vfov = np.degrees(np.arctan(-y[0]) + np.arctan(y[1]))
    assert 70 < hfov < 76 and 53 < vfov < 60, (hfov, vfov)  # "about 72 x 57 deg" (§5.9.1.7)
    ir = default_ir_camera()
    assert (ir.width, ir.height) == (1024, 768)
    assert corner_distortion(ir) < 0.5 * VIS_CORNER_DISTORTION
    base = np.linalg.norm(ir.T_vehicle_camera[:3, 3] - cam.T_vehicle_camera[:3, 3])
    assert 0.3 <= base <= 0.5


def test_project_lands_on_the_pixel_whose_ray_it_is(vis_small):
    cam = vis_small
    T = pose(12.0, -3.0, 30.0)
    T_wc = cam.T_world_camera(T)
    rng = np.random.default_rng(1)
    u = rng.uniform(0, cam.width - 1, 200)
    v = rng.uniform(0, cam.height - 1, 200)
    rays = independent_rays(cam, u, v)
    depth = rng.uniform(1.0, 80.0, 200)
    Pw = (rays * depth[:, None]) @ T_wc[:3, :3].T + T_wc[:3, 3]
    uv, z, vis = cam.project(Pw, T)
    assert vis.all()
    assert np.abs(uv - np.column_stack([u, v])).max() < 1e-6
    assert np.abs(z - depth).max() < 1e-9
    # behind the camera, or outside the image: not visible
    behind = (rays * -5.0) @ T_wc[:3, :3].T + T_wc[:3, 3]
    assert not cam.project(behind, T)[2].any()
    wide = np.array([[3.0, 0.0, 1.0]]) @ T_wc[:3, :3].T + T_wc[:3, 3]  # 71.6 deg off axis
    assert not cam.project(wide, T)[2].any()


def test_bad_band_is_refused():
    cam = default_vis_camera()
    with pytest.raises(TarmacError, match="band"):
        SceneCamera("x", cam.calib, cam.T_vehicle_camera, "uv")


# ----------------------------------------------------------------------------- geometry truth


def test_ground_depth_equals_the_analytic_depth(airport, vis_small):
    cam = vis_small
    T = pose(160.0, 5.0, 35.0)  # in the turn, yawed
    out = R.render_frame(airport, T, cam, PRESETS["clear"], rng=np.random.default_rng(0))
    depth, ground = out["depth"], out["ground_mask"].astype(bool)
    v, u = np.nonzero(ground)
    pick = np.random.default_rng(2).choice(len(u), 3000, replace=False)
    u, v = u[pick], v[pick]
    rays = independent_rays(cam, u, v)
    T_wc = cam.T_world_camera(T)
    dw = rays @ T_wc[:3, :3].T
    t = -T_wc[2, 3] / dw[:, 2]
    rel = np.abs(depth[v, u] - t) / t
    assert rel.max() < 1e-5, rel.max()
    # the sky is exactly the set of rays above the horizon, and has infinite depth
    sky = ~ground & (out["obstacle_mask"] == 0)
    rays_all = cam.rays() @ T_wc[:3, :3].T
    assert np.array_equal(sky, rays_all[..., 2] >= -1e-12)
    assert np.isinf(depth[sky]).all() and np.isfinite(depth[~sky]).all()


def _surface_distance(p: Primitive, pts: np.ndarray) -> np.ndarray:
    """Distance-like residual of world points to a primitive's surface (0 on it)."""
    x, y, z = pts[:, 0] - p.cx, pts[:, 1] - p.cy, pts[:, 2]
    zc, hz = 0.5 * (p.z0 + p.z1), 0.5 * (p.z1 - p.z0)
    if p.shape == "box":
        c, s = np.cos(p.yaw), np.sin(p.yaw)
        lx, ly = c * x + s * y, -s * x + c * y
        return np.abs(np.max([np.abs(lx) - p.hx, np.abs(ly) - p.hy, np.abs(z - zc) - hz], axis=0))
    r = np.hypot(x, y)
    if p.shape == "cylinder":
        return np.abs(np.max([r - p.hx, np.abs(z - zc) - hz], axis=0))
    rr = p.hx * (p.z1 - z) / (p.z1 - p.z0)  # cone
    side = np.where((z >= p.z0 - 1e-9) & (z <= p.z1 + 1e-9), np.abs(r - rr), np.inf)
    base = np.where(r <= p.hx + 1e-9, np.abs(z - p.z0), np.inf)
    return np.minimum(side, base)


@pytest.mark.parametrize("where", [(0.0, 0.0, 0.0), (118.0, 2.0, -10.0), (178.0, 55.0, 90.0)])
def test_obstacle_pixels_back_project_onto_their_obstacle(airport, vis_small, where):
    cam = vis_small
    T = pose(*where)
    out = R.render_frame(airport, T, cam, PRESETS["clear"], rng=np.random.default_rng(0))
    ids = out["object_id"]
    assert np.array_equal(ids > 0, out["obstacle_mask"] == 1)
    assert not (out["obstacle_mask"] & out["ground_mask"]).any()
    v, u = np.nonzero(ids)
    assert len(u) > 200, "the view should contain obstacles"
    T_wc = cam.T_world_camera(T)
    rays = independent_rays(cam, u, v)
    pts = (rays * out["depth"][v, u].astype(np.float64)[:, None]) @ T_wc[:3, :3].T + T_wc[:3, 3]
    tol = 1e-6 * out["depth"][v, u] + 1e-6  # depth is float32
    for oid in np.unique(ids[v, u]):
        sel = ids[v, u] == oid
        ob = airport.obstacle_by_id(int(oid))
        res = np.min([_surface_distance(p, pts[sel]) for p in ob.primitives], axis=0)
        bad = res > 10 * tol[sel]
        assert not bad.any(), f"obstacle {oid} ({ob.cls}): {bad.sum()} pixels off its surface, max {res.max():.3g} m"


def test_obstacle_mask_is_the_projected_silhouette(airport, vis_small):
    """An unoccluded box's mask is exactly the set of pixels whose ray falls inside the convex
    hull of its projected corners (pinhole plane): mismatches only on the hull boundary."""
    cam = vis_small
    T = pose(0.0, 0.0, 0.0)
    out = R.render_frame(airport, T, cam, PRESETS["clear"], rng=np.random.default_rng(0))
    tug = airport.obstacles[0]
    assert tug.cls == "vehicle"
    T_cw = np.linalg.inv(cam.T_world_camera(T))
    Pc = primitive_box_corners(tug.primitives[0]) @ T_cw[:3, :3].T + T_cw[:3, 3]
    hull = cv2.convexHull((Pc[:, :2] / Pc[:, 2:]).astype(np.float32))
    rays = cam.rays()
    v, u = np.mgrid[0:cam.height, 0:cam.width]
    f = cam.calib.camera_matrix[0, 0]
    sd = np.array([cv2.pointPolygonTest(hull, (float(a), float(b)), True)
                   for a, b in zip(rays[..., 0].ravel(), rays[..., 1].ravel())]).reshape(v.shape) * f
    expected = sd > 0
    got = out["object_id"] == tug.id
    occluded = (out["object_id"] > 0) & ~got
    wrong = (expected != got) & ~occluded
    assert expected.sum() > 500
    assert np.abs(sd[wrong]).max(initial=0.0) < 0.01, \
        f"{wrong.sum()} pixels differ away from the silhouette edge"


def _light_centroids(airport, cam, T, weather, min_peak=10.0):
    """Centroid of each visible light's blob: (rendered - rendered without lights), same noise."""
    dark = Airport(airport.seed, airport.markings, airport.pavement, [], airport.obstacles, airport.route,
                   airport.bounds, airport.cache)
    a = R.render_frame(airport, T, cam, weather, rng=np.random.default_rng(3))
    b = R.render_frame(dark, T, cam, weather, rng=np.random.default_rng(3))
    ia, ib = a["image"].astype(np.float64), b["image"].astype(np.float64)
    diff = ia.sum(axis=2) - ib.sum(axis=2) if ia.ndim == 3 else ia - ib
    P = np.array([lt.position for lt in airport.lights])
    uv, z, vis = cam.project(P, T)
    res = []
    for i in np.nonzero(vis & (z < 60.0))[0]:
        others = np.sort(np.hypot(*(uv[vis] - uv[i]).T))
        if len(others) > 1 and others[1] < 8.0:
            continue  # another light too close to separate
        iu, iv = int(round(uv[i, 0])), int(round(uv[i, 1]))
        if a["depth"][iv, iu] < z[i] - 0.3:
            continue  # hidden behind an obstacle
        r = 5 + int(np.ceil(cam.calib.camera_matrix[0, 0] * airport.lights[i].radius_m / z[i]))  # whole disc
        if not (r <= iu < cam.width - r and r <= iv < cam.height - r):
            continue
        win = np.clip(diff[iv - r:iv + r + 1, iu - r:iu + r + 1], 0, None)
        if win.max() < min_peak:
            res.append((i, None, uv[i]))
            continue
        w = np.where(win > 0.1 * win.max(), win, 0.0)
        gv, gu = np.mgrid[iv - r:iv + r + 1, iu - r:iu + r + 1]
        res.append((i, np.array([(w * gu).sum() / w.sum(), (w * gv).sum() / w.sum()]), uv[i]))
    return res


@pytest.mark.parametrize("band", ["vis", "ir"])
def test_lights_render_at_their_projected_centres(airport, vis_small, ir_small, band):
    """Visible: the lamps' emission; LWIR: their warm housings (320 K)."""
    T = pose(3.0, 0.5, 2.0)
    cam = vis_small if band == "vis" else ir_small
    res = _light_centroids(airport, cam, T, PRESETS["night" if band == "ir" else "clear"])
    found = [(c, p) for _, c, p in res if c is not None]
    assert len(found) >= 5 and len(found) == len(res), "every visible light must show"
    err = max(np.hypot(*(c - p)) for c, p in found)
    assert err < 0.5, f"light centroid {err:.2f} px from its projection"


def test_marking_corners_land_on_their_pixels(airport, vis_small):
    """Holding-position dashes: the raster's coverage crosses 1/2 on the polygon's edges, and the
    projected dash centres are painted yellow in the image."""
    gm = R.ground_maps(airport)
    dashes = [m for m in airport.markings if m.kind == "holding_dash" and m.landmark]
    assert len(dashes) >= 10
    for m in dashes:
        c = m.polygon.mean(axis=0)
        for corner in m.polygon:
            inward = corner + 0.03 * (c - corner) / np.linalg.norm(c - corner)
            outward = corner - 0.03 * (c - corner) / np.linalg.norm(c - corner)
            cin = gm.markings(inward[:1], inward[1:])[0, 0]
            cout = gm.markings(outward[:1], outward[1:])[0, 0]
            assert cin > 0.5 > cout, (corner, cin, cout)
    lm = airport.landmarks()
    corners = lm[lm["kind"] == "corner_holding_dash"]
    assert len(corners) == 4 * len(dashes)
    T = pose(HOLD_X - 9.0, 0.0, 0.0)
    cam = vis_small
    out = R.render_frame(airport, T, cam, PRESETS["clear"], rng=np.random.default_rng(0))
    img = out["image"].astype(int)
    centres = np.array([np.r_[m.polygon.mean(axis=0), 0.0] for m in dashes])
    uv, _, vis = cam.project(centres, T)
    assert vis.sum() >= 8
    for (u, v) in uv[vis]:
        px = img[int(round(v)), int(round(u))]
        assert px[0] - px[2] > 40, f"dash centre at ({u:.1f}, {v:.1f}) is not yellow: {px}"


# ----------------------------------------------------------------------------- weather


def test_presets_follow_koschmieder():
    for w in PRESETS.values():
        assert abs(w.beta_vis - KOSCHMIEDER / w.visibility_m) < 1e-12
    for name in ("fog", "night-fog"):
        ratio = PRESETS[name].beta_vis / PRESETS[name].beta_ir
        assert 5 <= ratio <= 20
    with pytest.raises(TarmacError, match="unknown weather"):
        get_weather("snow")


def _contrast_scene():
    """Plain asphalt with one 2.5 m box 100 m ahead of the origin."""
    box = Obstacle(1, "vehicle", Material(312.0, 0.95, (0.6, 0.6, 0.6)), [Primitive("box", 101.5, 0.0, 0.0, 2.5, 1.25, 1.25)])
    return Airport(0, [], [rect(-50, -500, 600, 500)], [], [box], np.zeros((2, 2)), (-50.0, -500.0, 600.0, 500.0))


def _obstacle_contrast(out, linear):
    img = out["image"].astype(np.float64)
    if linear:
        img = ((img / 255.0) ** 2.2).mean(axis=2)
    m = out["obstacle_mask"].astype(np.uint8)
    ring = cv2.dilate(m, np.ones((9, 9), np.uint8)) & ~m.astype(bool)
    return abs(img[m == 1].mean() - img[ring.astype(bool)].mean())


def test_fog_lowers_visible_contrast_much_more_than_ir():
    ap = _contrast_scene()
    vis = default_vis_camera().scaled(0.5, "vis_c")
    ir = default_ir_camera().scaled(0.5, "ir_c")
    fog = PRESETS["fog"]
    no_fog = replace(fog, beta_vis=PRESETS["clear"].beta_vis, beta_ir=PRESETS["clear"].beta_ir)
    ratio = {}
    for cam in (vis, ir):
        c = [_obstacle_contrast(R.render_frame(ap, np.eye(4), cam, w, rng=np.random.default_rng(0)), cam.band == "vis")
             for w in (no_fog, fog)]
        assert c[0] > 0
        ratio[cam.band] = c[1] / c[0]
    # Koschmieder at 100 m: vis exp(-3.912/150 * 100) = 0.07, LWIR exp(-0.0033 * 100) = 0.72
    assert ratio["vis"] < 0.15, ratio
    assert ratio["ir"] > 0.55, ratio
    assert ratio["ir"] > 5 * ratio["vis"], ratio


def test_night_keeps_lights_visible(airport, vis_small):
    T = pose(3.0, 0.5, 2.0)
    for name, peak_min in (("night", 200), ("night-fog", 60)):
        out = R.render_frame(airport, T, vis_small, PRESETS[name], rng=np.random.default_rng(0))
        gray = out["image"].astype(np.float64).mean(axis=2)
        bg = np.median(gray)
        # moonlit (docs/scene.md, Night illumination): only the read noise and the lights' halos
        # off the lights; measured 10.3 (night) / 13.0 (night-fog); the old ~130 lx night gave
        # 36.3 / 45.7 here (20/255 is 0.1 % of full scale in linear light)
        assert bg < 20, (name, bg)
        P = np.array([lt.position for lt in airport.lights])
        uv, z, vis = vis_small.project(P, T)
        near = np.nonzero(vis & (z < (60.0 if name == "night" else 40.0)))[0]
        assert len(near) >= 4
        for i in near:
            iu, iv = int(round(uv[i, 0])), int(round(uv[i, 1]))
            if out["depth"][iv, iu] < z[i] - 0.3:
                continue
            peak = gray[max(0, iv - 1):iv + 2, max(0, iu - 1):iu + 2].max()
            assert peak > peak_min and peak > 4 * bg, (name, airport.lights[i].kind, z[i], peak, bg)


def test_rain_mirrors_lights_in_the_wet_ground(airport, vis_small):
    T = pose(3.0, 0.5, 2.0)
    wet = PRESETS["rain"]
    dry = replace(wet, wet_reflectance=0.0)
    a = R.render_frame(airport, T, vis_small, wet, rng=np.random.default_rng(0))
    b = R.render_frame(airport, T, vis_small, dry, rng=np.random.default_rng(0))
    P = np.array([lt.position for lt in airport.lights]) * [1, 1, -1]
    uv, z, vis = vis_small.project(P, T)
    gains = []
    for i in np.nonzero(vis & (z < 40))[0]:
        iu, iv = int(round(uv[i, 0])), int(round(uv[i, 1]))
        if a["ground_mask"][iv, iu]:
            gains.append(a["image"][iv, iu].astype(int).sum() - b["image"][iv, iu].astype(int).sum())
    assert len(gains) >= 3 and np.median(gains) > 60, gains


# ----------------------------------------------------------------------------- determinism, LWIR sensor


def test_rain_mirrors_obstacles_but_not_the_truth(airport, vis_small):
    """Wet pavement shows the tug's mirror image below it; the truth there stays 'ground'."""
    T = pose(3.0, 0.5, 2.0)
    wet = PRESETS["rain"]
    a = R.render_frame(airport, T, vis_small, wet, rng=np.random.default_rng(0))
    b = R.render_frame(airport, T, vis_small, replace(wet, wet_reflectance=0.0), rng=np.random.default_rng(0))
    geo = R.cast(airport, vis_small, T)
    tm, pm, _ = R.mirror_cast(vis_small, geo, geo["kind"] == R.KIND_GROUND)
    tug = airport.obstacles[0]
    tug_prims = [gi for gi, (ob, _) in enumerate(geo["prims"]) if ob.id == tug.id]
    m = np.isin(pm, tug_prims)
    assert m.sum() > 100
    assert (a["ground_mask"][m] == 1).all() and (a["object_id"][m] == 0).all()
    # the mirrored ray really meets the tug: its hit point lies on the tug's surface
    P = geo["origin"] * [1, 1, -1] + tm[m][:, None] * (geo["dirs"][m] * [1, 1, -1])
    assert _surface_distance(tug.primitives[0], P).max() < 1e-6
    yellow = lambda img: (img[..., 0].astype(float) - img[..., 2].astype(float))[m].mean()  # noqa: E731
    assert yellow(a["image"]) > yellow(b["image"]) + 10


@pytest.mark.parametrize("band", ["vis", "ir"])
def test_same_seed_gives_identical_frames(airport, vis_small, ir_small, band):
    cam = vis_small if band == "vis" else ir_small
    T = pose(40.0, 1.0, 5.0)
    w = PRESETS["rain"]
    a = R.render_frame(airport, T, cam, w, frame_index=4, rng=np.random.default_rng(11))
    b = R.render_frame(build_airport(0), T, cam, w, frame_index=4, rng=np.random.default_rng(11))
    c = R.render_frame(airport, T, cam, w, frame_index=4, rng=np.random.default_rng(12))
    for k in ("image", "depth", "obstacle_mask", "ground_mask", "object_id"):
        assert np.array_equal(a[k], b[k]), k
    assert not np.array_equal(a["image"], c["image"])  # the noise differs ...
    assert np.array_equal(a["depth"], c["depth"])  # ... the truth does not
    assert a["image"].dtype == (np.uint8 if band == "vis" else np.uint16)
    assert a["image"].shape == ((cam.height, cam.width, 3) if band == "vis" else (cam.height, cam.width))


def test_ir_radiometry_and_sensor(airport, ir_small):
    T_grid = np.linspace(230, 350, 200)
    c = R.temperature_to_counts(T_grid)
    assert np.all(np.diff(c) > 0)
    slope = np.gradient(c, T_grid)[np.argmin(np.abs(T_grid - 300))]
    assert 25 < slope < 35  # ~30 counts/K at 300 K
    assert R.radiance_to_temperature(R.band_radiance(287.3)) == pytest.approx(287.3, abs=1e-3)
    # people are warmer than the night-time asphalt around them
    T = pose(0.0, 0.0, 0.0)
    out = R.render_frame(airport, T, ir_small, PRESETS["night"], frame_index=0, rng=np.random.default_rng(0))
    img = out["image"].astype(np.float64)
    person = next(o for o in airport.obstacles if o.cls == "person")
    m = out["object_id"] == person.id
    assert m.sum() > 20
    assert img[m].mean() > np.median(img[out["ground_mask"] == 1]) + 100
    assert img.max() <= R.IR_MAX_COUNT
    # dark corner spots: a uniform scene (the NUC shutter is not behind the lens) vs the corners
    _, _, vig = R.sensor_fpn(ir_small)
    h, w = vig.shape
    assert vig[:8, :8].mean() < 0.9 < vig[h // 2 - 4:h // 2 + 4, w // 2 - 4:w // 2 + 4].mean()
    # NUC shutter frames: the last frame of every period, uniform up to the fixed pattern
    frames = [R.render_frame(airport, T, ir_small, PRESETS["night"], frame_index=k, rng=np.random.default_rng(k),
                             nuc_period=3) for k in range(3)]
    assert [f["nuc_frame"] for f in frames] == [False, False, True]
    assert frames[2]["image"].astype(float).std() < 20 < frames[0]["image"].astype(float).std()
    # the fixed pattern is fixed: two shutter frames differ by temporal noise only
    other = R.render_frame(airport, T, ir_small, PRESETS["night"], frame_index=5, rng=np.random.default_rng(9),
                           nuc_period=3)["image"].astype(float)
    assert (other - frames[2]["image"]).std() < 0.5 * frames[2]["image"].astype(float).std() + 3


def test_camera_below_ground_is_refused(airport, vis_small):
    T = pose(0, 0, 0)
    T[2, 3] = -5.0
    with pytest.raises(TarmacError, match="above the ground"):
        R.render_frame(airport, T, vis_small, PRESETS["clear"])


def _inside(p: Primitive, q: np.ndarray) -> np.ndarray:
    x, y, z = q[..., 0] - p.cx, q[..., 1] - p.cy, q[..., 2]
    inz = (z >= p.z0) & (z <= p.z1)
    if p.shape == "box":
        c, s = np.cos(p.yaw), np.sin(p.yaw)
        return inz & (np.abs(c * x + s * y) <= p.hx) & (np.abs(-s * x + c * y) <= p.hy)
    r = np.hypot(x, y)
    if p.shape == "cylinder":
        return inz & (r <= p.hx)
    return inz & (r <= p.hx * (p.z1 - z) / (p.z1 - p.z0))


def test_sun_shadows_are_where_the_sun_is_blocked(airport, vis_small):
    T = pose(0.0, 0.0, 0.0)
    geo = R.cast(airport, vis_small, T)
    sh = R.ground_shadow(airport, vis_small, geo)
    assert sh.sum() > 200
    assert not (sh & (geo["kind"] != R.KIND_GROUND)).any()
    pts_sh = geo["points"][sh]
    lo, hi = pts_sh.min(axis=0) - 1.0, pts_sh.max(axis=0) + 1.0
    lit = (geo["kind"] == R.KIND_GROUND) & ~sh & np.all((geo["points"] >= lo) & (geo["points"] <= hi), axis=-1)
    rng = np.random.default_rng(0)
    steps = np.linspace(0.0, 15.0, 3001)[None, :, None] * R.SUN_DIR

    def blocked(pts):
        q = pts[:, None, :] + steps
        hit = np.zeros(len(pts), bool)
        for ob in airport.obstacles:
            for p in ob.primitives:
                hit |= _inside(p, q).any(axis=1)
        return hit

    a = pts_sh[rng.choice(len(pts_sh), min(400, len(pts_sh)), replace=False)]
    pl = geo["points"][lit]
    b = pl[rng.choice(len(pl), min(400, len(pl)), replace=False)]
    assert blocked(a).mean() > 0.98  # (round solids' shadows are 48-gons: a sliver may differ)
    assert blocked(b).mean() < 0.02
    # shadowed asphalt is darker in the image
    out = R.render_frame(airport, T, vis_small, PRESETS["clear"], rng=np.random.default_rng(0))
    g = out["image"].astype(float).mean(axis=2)
    assert g[sh].mean() < 0.8 * g[lit].mean()


def test_ego_shadow_is_the_vehicle_box_projected_along_the_sun(airport, vis_small):
    """render_frame(ego_body=...): the vehicle's own shadow is exactly the ground points whose
    ray toward the sun meets the body box; it darkens the asphalt, leaves the truth masks alone,
    moves with the vehicle, and the default sun is the old constant (existing scenes unchanged)."""
    assert np.allclose(PRESETS["clear"].sun_dir, R.SUN_DIR, rtol=0, atol=0)
    w = get_weather("clear", sun_elevation_deg=30.0, sun_azimuth_deg=180.0)
    body = (-2.5, 1.6, -1.0, 1.0, 3.0)
    for T in (pose(0.0, 0.0, 0.0), pose(40.0, 1.0, 5.0)):
        geo = R.cast(airport, vis_small, T)
        base = R.ground_shadow(airport, vis_small, geo, w.sun_dir)
        geo["ego_corners"] = R.ego_corners(body, T)
        sh = R.ground_shadow(airport, vis_small, geo, w.sun_dir) & ~base
        assert sh.sum() > 500
        # slab test of the ray g + t s (vehicle frame), 0 <= t <= h / s_z, against the box
        gv = (geo["points"][geo["kind"] == R.KIND_GROUND] - T[:3, 3]) @ T[:3, :3]
        sv = w.sun_dir @ T[:3, :3]
        x0, x1, y0, y1, h = body
        lo, hi = np.zeros(len(gv)), np.full(len(gv), h / sv[2])
        for k, (a0, a1) in enumerate(((x0, x1), (y0, y1))):
            if abs(sv[k]) < 1e-12:
                inside = (gv[:, k] >= a0) & (gv[:, k] <= a1)
                hi = np.where(inside, hi, -1.0)
                continue
            ta, tb = (a0 - gv[:, k]) / sv[k], (a1 - gv[:, k]) / sv[k]
            lo, hi = np.maximum(lo, np.minimum(ta, tb)), np.minimum(hi, np.maximum(ta, tb))
        hit = lo <= hi
        got = sh[geo["kind"] == R.KIND_GROUND]
        assert (got != hit).sum() <= 2  # (a point on the hull's boundary may round either way)
        a = R.render_frame(airport, T, vis_small, w, rng=np.random.default_rng(0), ego_body=body)
        b = R.render_frame(airport, T, vis_small, w, rng=np.random.default_rng(0))
        ga, gb = (x["image"].astype(float).mean(axis=2) for x in (a, b))
        assert ga[sh].mean() < 0.85 * gb[sh].mean()
        assert np.array_equal(ga[~sh & ~base], gb[~sh & ~base])
        for k in ("obstacle_mask", "ground_mask", "object_id", "depth"):
            assert np.array_equal(a[k], b[k])
    with pytest.raises(TarmacError, match="ego body"):
        R.ego_corners((1.0, 0.0, -1.0, 1.0, 2.0), np.eye(4))
    with pytest.raises(TarmacError, match="sun elevation"):
        get_weather("clear", sun_elevation_deg=-5.0)


def test_the_wing_is_an_elevated_obstacle(airport, vis_small):
    """The parked aircraft's wing hangs 3.3-3.7 m above the taxiway, above the cameras: its
    pixels are above the horizon yet at finite depth, which no flat-ground reading explains."""
    cam = vis_small
    T = pose(118.0, 2.0, -10.0)
    out = R.render_frame(airport, T, cam, PRESETS["clear"], rng=np.random.default_rng(0))
    wing = next(o for o in airport.obstacles if o.cls == "wing")
    v, u = np.nonzero(out["object_id"] == wing.id)
    assert len(u) > 300
    T_wc = cam.T_world_camera(T)
    d = independent_rays(cam, u, v)
    pts = (d * out["depth"][v, u].astype(np.float64)[:, None]) @ T_wc[:3, :3].T + T_wc[:3, 3]
    assert pts[:, 2].min() > 3.3 - 1e-4 and pts[:, 2].max() < 3.7 + 1e-4
    assert ((d @ T_wc[:3, :3].T)[:, 2] > 0).all() and np.isfinite(out["depth"][v, u]).all()
    # part of it overhangs the taxiway (|y| < 9 m)
    assert (np.abs(pts[:, 1]) < 9.0).sum() > 50


@pytest.mark.parametrize("seed", [0, 1, 2, 3])
def test_obstacles_leave_the_route_free_but_crowd_it(seed):
    """Ground obstacles come within 3 m of the route (detection has work to do) but none is
    within 1.2 m of it (the camera vehicle never drives through one)."""
    ap = build_airport(seed)
    c = ap.route
    near = []
    for ob in ap.obstacles:
        for p in ob.primitives:
            if p.z0 > 2.0:
                continue  # the wing passes overhead
            if p.shape == "box":
                q = primitive_box_corners(p)[:4, :2]
                g = np.linspace(0.0, 1.0, 41)[:, None]
                edge = np.concatenate([q[i] + (q[(i + 1) % 4] - q[i]) * g for i in range(4)])
                d = np.min(np.hypot(c[None, :, 0] - edge[:, None, 0], c[None, :, 1] - edge[:, None, 1]))
            else:
                d = np.min(np.hypot(c[:, 0] - p.cx, c[:, 1] - p.cy)) - p.hx
            assert d > 1.2, (ob.id, ob.cls, d)
            assert not _inside(p, np.column_stack([c, np.full(len(c), 0.5 * (p.z0 + p.z1))])).any()
            near.append(d < 3.0)
    assert sum(near) >= 3


@pytest.mark.slow
@pytest.mark.parametrize("make", [default_vis_camera, default_ir_camera])
def test_full_size_geometry(airport, make):
    """The lean tests' checks on the full-size sensors: obstacle pixels on their surfaces,
    ground depth analytic, lights at their projections."""
    cam = make()
    for where in ((0.0, 0.0, 0.0), (118.0, 2.0, -10.0), (178.0, 55.0, 90.0)):
        T = pose(*where)
        out = R.render_frame(airport, T, cam, PRESETS["clear"], rng=np.random.default_rng(0))
        T_wc = cam.T_world_camera(T)
        v, u = np.nonzero(out["object_id"])
        pts = (independent_rays(cam, u, v) * out["depth"][v, u].astype(np.float64)[:, None]) @ T_wc[:3, :3].T + T_wc[:3, 3]
        for oid in np.unique(out["object_id"][v, u]):
            sel = out["object_id"][v, u] == oid
            res = np.min([_surface_distance(p, pts[sel]) for p in airport.obstacle_by_id(int(oid)).primitives], axis=0)
            assert (res <= 1e-5 * out["depth"][v, u][sel] + 1e-5).all(), oid
        vg, ug = np.nonzero(out["ground_mask"])
        k = np.random.default_rng(1).choice(len(ug), 5000, replace=False)
        dw = independent_rays(cam, ug[k], vg[k]) @ T_wc[:3, :3].T
        t = -T_wc[2, 3] / dw[:, 2]
        assert (np.abs(out["depth"][vg[k], ug[k]] - t) / t).max() < 1e-5
    res = _light_centroids(airport, cam, pose(3.0, 0.5, 2.0), PRESETS["clear" if cam.band == "vis" else "night"])
    found = [(c, p) for _, c, p in res if c is not None]
    assert len(found) >= 5 and len(found) == len(res)
    assert max(np.hypot(*(c - p)) for c, p in found) < 0.5
