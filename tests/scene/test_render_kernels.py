"""The renderer's Numba kernels against the NumPy expressions they replace: bit-identical."""

from __future__ import annotations

import math

import numpy as np
import pytest

from tarmac.scene.render import ground as G
from tarmac.scene.render import kernels as K
from tarmac.scene.render import raycast as RC
from tarmac.scene.world import Primitive, build_airport


@pytest.fixture(scope="module")
def airport():
    return build_airport(0)


PRIMS = [
    Primitive("box", 3.0, -1.0, 0.0, 2.5, 1.5, 0.8, yaw=0.4, face_pattern="mandatory"),
    Primitive("box", -2.0, 4.0, 0.5, 1.2, 0.3, 2.0, yaw=-1.1),
    Primitive("cylinder", 1.0, 2.0, 0.0, 1.8, 0.35),
    Primitive("cylinder", 0.5, -3.0, 2.0, 3.0, 1.2),  # raised: seen from below and the side
    Primitive("cone", -1.5, -1.5, 0.0, 1.4, 0.9),
]


@pytest.mark.parametrize("p", PRIMS, ids=lambda p: f"{p.shape}-{p.z0}")
def test_intersect_kernel_equals_numpy(p):
    rng = np.random.default_rng(7)
    o = np.array([p.cx - 9.0, p.cy + 1.5, 1.7])
    # rays towards points around the primitive: about half hit it
    target = np.stack([p.cx + rng.uniform(-2.5, 2.5, (40, 50)), p.cy + rng.uniform(-2.5, 2.5, (40, 50)),
                       rng.uniform(p.z0 - 1.0, p.z1 + 1.0, (40, 50))], axis=-1)
    d = target - o
    d[3, 4] = [1.0, 0.0, 0.0]  # axis-parallel rays: the slab test's guarded divisions
    d[5, 6] = [0.0, 1.0, 0.0]
    t_ref, n_ref, f_ref = RC._intersect(p, o, d)
    H, W = d.shape[:2]
    t = np.full((H, W), np.inf)
    kind = np.zeros((H, W), np.uint8)
    oid = np.zeros((H, W), np.int32)
    prim = np.full((H, W), -1, np.int32)
    normal = np.zeros((H, W, 3))
    face = np.full((H, W, 2), -5.0)
    n = RC._intersect_into(p, o, d, (0, H, 0, W), t, kind, oid, prim, normal, face, 9, 3)
    hit = np.isfinite(t_ref)
    assert 50 < n == hit.sum() < H * W - 50  # many rays hit, many miss
    assert np.array_equal(t, t_ref)
    assert np.array_equal(normal[hit], n_ref[hit])
    assert np.all(kind[hit] == RC.KIND_OBSTACLE) and np.all(oid[hit] == 9) and np.all(prim[hit] == 3)
    assert np.all(kind[~hit] == 0) and np.all(prim[~hit] == -1) and np.all(face[~hit] == -5.0)
    if f_ref is not None:
        assert np.array_equal(face[hit], f_ref[hit], equal_nan=True)
        assert np.isfinite(face[hit][:, 0]).any() and np.isnan(face[hit][:, 0]).any()
    else:
        assert np.all(np.isnan(face[hit]))


def test_ground_fields_kernel_equals_numpy(airport):
    gm = G.ground_maps(airport)
    rng = np.random.default_rng(3)
    # points along the route (markings, pavement edges) and scattered over the airport
    x = np.concatenate([rng.uniform(-5, 200, 20000), rng.uniform(-30, 30, 5000) + 30.0])
    y = np.concatenate([rng.uniform(-40, 60, 20000), rng.uniform(-12, 12, 5000)])
    depth = rng.uniform(1.0, 90.0, x.size)
    pave, paint, nz = K.ground_fields(x, y, depth, gm.pave, gm.x0, gm.y0, G.PAVE_RES, gm.slot, gm.tiles,
                                      gm.x0, gm.y0, G.MARK_RES, gm.lattice)
    assert np.array_equal(pave, gm.pavement(x, y).astype(np.float32))
    ref_paint = gm.markings(x, y)
    assert np.array_equal(paint, ref_paint) and (ref_paint > 0.5).any()
    lat = gm.lattice
    fine = np.clip(1.0 - depth / 40.0, 0.0, 1.0).astype(np.float32)
    ref = (0.5 * G.value_noise(lat, x, y, 3.1) + 0.3 * G.value_noise(lat, x + 17.3, y - 5.1, 0.7)
           + 0.2 * fine * G.value_noise(lat, x - 3.7, y + 9.9, 0.13) + 0.1 * (1 - fine)) - 0.5
    assert np.array_equal(nz, ref.astype(np.float32))


def test_norm3_equals_numpy():
    a = np.random.default_rng(1).standard_normal((30, 20, 3))
    assert np.array_equal(K.norm3(a), np.linalg.norm(a, axis=-1))


def test_band_radiance_kernel_equals_np_interp():
    from tarmac.scene.render import radiometry as R

    rng = np.random.default_rng(3)
    x = np.concatenate([rng.uniform(150.0, 450.0, 200_000), R._T_TABLE, np.nextafter(R._T_TABLE, 0.0),
                        np.nextafter(R._T_TABLE, 1e9), [np.nan, -np.inf, np.inf, 0.0]])
    out = np.empty_like(x)
    K.interp_table(x, R._T_TABLE, R._L_TABLE, R._SLOPES, R._INV_STEP, out)
    ref = np.interp(x, R._T_TABLE, R._L_TABLE)
    assert np.array_equal(out, ref, equal_nan=True)
    assert np.array_equal(R.band_radiance(x[:200_000].reshape(400, 500)), ref[:200_000].reshape(400, 500))


def test_gamma_thresholds_give_numpy_codes():
    """The 8-bit gamma by thresholds (kernels.vis_sensor) equals rint(255 power(I, 1/2.2)): the code
    is non-decreasing across each threshold (2^11 doubles either side of each), and on random I."""
    from tarmac.scene.render import shading as S

    thr = S.gamma_thresholds()
    assert thr.shape == (255,) and np.all(np.diff(thr) > 0) and 0.0 < thr[0] and thr[-1] <= 1.0
    bits = thr.view(np.int64)[:, None] + np.arange(-(1 << 11), 1 << 11)[None, :]
    near = np.clip(bits, 0, np.array(1.0).view(np.int64)).view(np.float64)
    I = np.concatenate([near.ravel(), np.random.default_rng(5).random(300_000), [0.0, 1.0]])
    ref = S._gamma_codes(I).astype(np.uint8)
    # through the kernel: L = I, exposure 1, no streaks, no noise
    L = I.reshape(-1, 1, 1).repeat(3, axis=2)
    out = np.empty(L.shape, np.uint8)
    K.vis_sensor(L, 1.0, np.zeros((1, 1), np.float32), np.zeros(L.shape), 0.0, 0.0, *S.gamma_tables(), out,
                np.zeros(0, np.uint64))
    assert np.array_equal(out[:, 0, 0], ref)
    assert np.array_equal(np.searchsorted(thr, I, side="right"), ref)


def _libm(f, x):
    """f of the C library (Python's math module calls it, as the Numba kernels do), element by
    element: NumPy's own float64 exp/arcsin/power differ from it by an ulp on CPUs where NumPy
    takes its AVX-512 code paths, so they cannot be the reference of a bit-exact test."""
    return np.vectorize(f, otypes=[np.float64])(x)


def test_sky_fields_kernel_equals_numpy():
    """kernels.sky_fields against the expressions it replaced, with the C library's arcsin and
    exp (see docs/scene.md)."""
    from tarmac.scene.render import shading as S

    rng = np.random.default_rng(11)
    d = rng.standard_normal((40, 50, 3))
    t = rng.uniform(0.5, 500.0, (40, 50))
    t[rng.random(t.shape) < 0.2] = np.inf
    kind = rng.integers(0, 3, t.shape).astype(np.uint8)
    ray_len = K.norm3(d)
    w_sky, w_ground, trans = K.sky_fields(d, t, ray_len, kind, -0.003, 0.25, 0, 1, True)
    elev = _libm(math.asin, np.clip(d[..., 2] / K.norm3(d), -1.0, 1.0))
    assert np.array_equal(w_sky, 1.0 - _libm(math.exp, -np.maximum(elev[kind == 0], 0.0) / 0.25))
    assert np.array_equal(w_ground, 1.0 - _libm(math.exp, -np.maximum(-elev[kind == 1], 0.0) / 0.25))
    assert np.array_equal(trans, _libm(math.exp, -0.003 * np.where(np.isfinite(t), t * ray_len, np.inf)))
    assert K.sky_fields(d, t, ray_len, kind, -0.003, 0.25, 0, 1, False)[1].shape == (0,)
    # no attenuation (beta = 0): NaN where the distance is infinite, as NumPy's -0.0 * inf
    trans0 = K.sky_fields(d, t, ray_len, kind, -0.0, 0.25, 0, 1, False)[2]
    with np.errstate(invalid="ignore"):
        ref0 = np.exp(-0.0 * np.where(np.isfinite(t), t * ray_len, np.inf))
    assert np.isnan(ref0).any() and np.array_equal(trans0, ref0, equal_nan=True)


def test_wet_ground_kernel_equals_numpy():
    rng = np.random.default_rng(13)
    d = rng.standard_normal((30, 40, 3))
    kind = rng.integers(0, 3, (30, 40)).astype(np.uint8)
    sel = kind == 1
    pave = rng.random(int(sel.sum())).astype(np.float32)
    w = rng.random(pave.shape)
    zen, hor = np.array([0.3, 0.4, 0.6]), np.array([0.5, 0.55, 0.6])
    refl, mirrored = K.wet_ground(d, kind, 1, pave, w, 0.6, zen, hor)
    cos_i = np.abs(d[sel][:, 2]) / np.linalg.norm(d[sel], axis=-1)
    fres = 0.02 + 0.98 * _libm(lambda c: (1 - c) ** 5, cos_i)
    assert np.array_equal(refl, 0.6 * np.clip(fres * 4.0, 0.05, 1.0) * pave)
    assert np.array_equal(mirrored, hor + (zen - hor) * w[..., None])


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_pcg64_normals_equal_numpy(seed):
    """kernels.pcg64_standard_normal draws NumPy's standard_normal deviates of a PCG64 generator
    (3 million: ~20 000 take the ziggurat's wedge or tail path) and leaves the generator where
    NumPy would (the next draws of every kind agree)."""
    mine = np.random.default_rng(np.random.SeedSequence([seed, 99]))
    ref = np.random.default_rng(np.random.SeedSequence([seed, 99]))
    mine.integers(0, 10, 3), ref.integers(0, 10, 3)  # (a 32-bit buffered draw before: kept as NumPy keeps it)
    st = K.pcg64_state(mine)
    out = np.empty((1000, 1000, 3))
    K.pcg64_standard_normal(st, out)
    K.pcg64_set_state(mine, st)
    want = ref.standard_normal(out.shape)
    assert np.array_equal(out, want)
    assert np.abs(want).max() > 4.5  # (the tail was drawn)
    assert mine.bit_generator.state == ref.bit_generator.state
    assert np.array_equal(mine.random(5), ref.random(5)) and np.array_equal(mine.integers(0, 1 << 40, 5),
                                                                           ref.integers(0, 1 << 40, 5))
    assert K.pcg64_state(np.random.Generator(np.random.MT19937(seed))) is None


def test_sensor_kernels_draw_the_normals_numpy_draws():
    """vis_sensor / ir_counts drawing their deviates from the PCG64 state give the images of the
    same kernels fed with rng.standard_normal, and advance the generator alike."""
    from tarmac.scene.render import shading as S

    rng = np.random.default_rng(4)
    L = rng.random((60, 70, 3)) * 1.2
    streak = rng.random((60, 70)).astype(np.float32)
    a, b = np.empty(L.shape, np.uint8), np.empty(L.shape, np.uint8)
    r1, r2 = np.random.default_rng(11), np.random.default_rng(11)
    K.vis_sensor(L, 0.9, streak, r1.standard_normal(L.shape), 0.01, 0.0004, *S.gamma_tables(), a,
                 np.zeros(0, np.uint64))
    st, dummy = S._sensor_normals(r2, L.shape)
    K.vis_sensor(L, 0.9, streak, dummy, 0.01, 0.0004, *S.gamma_tables(), b, st)
    S._sensor_normals_done(r2, st)
    assert np.array_equal(a, b) and r1.bit_generator.state == r2.bit_generator.state
    Lr = 30.0 + rng.random((50, 40))
    ones = np.ones(Lr.shape)
    c, d = np.empty(Lr.shape, np.uint16), np.empty(Lr.shape, np.uint16)
    K.ir_counts(Lr, ones, ones, ones, r1.standard_normal(Lr.shape), 3.0, 100.0, 200.0, 8000.0, 16383.0, c,
                np.zeros(0, np.uint64))
    st, dummy = S._sensor_normals(r2, Lr.shape)
    K.ir_counts(Lr, ones, ones, ones, dummy, 3.0, 100.0, 200.0, 8000.0, 16383.0, d, st)
    S._sensor_normals_done(r2, st)
    assert np.array_equal(c, d) and r1.bit_generator.state == r2.bit_generator.state


def test_view_maps_give_the_per_frame_kernels_numbers(airport):
    """The sky weights, transmittance and wet-ground terms of a view (computed directly on its
    first frame, then from the maps kept per camera rotation, kernels.sky_maps / fresnel_map,
    while the rotation and height stay bit-identical) equal kernels.sky_fields / wet_ground
    computed afresh, on views with obstacles in front."""
    from tarmac.scene.generate import scene_cameras
    from tarmac.scene.render import shading as S
    from tarmac.scene.trajectory import taxi_trajectory

    cams = scene_cameras(0.25)
    traj = taxi_trajectory(40, seed=0, t0=20.0)
    for cam in cams.values():
        views, reused = [], []
        for i in (3, 31, 3):  # straight: the same rotation (maps built on its second view and kept)
            geo = RC.cast(airport, cam, traj.poses[i])
            views.append(geo["view"])
            reused.append(geo["view"].reused)
            assert (geo["kind"] == RC.KIND_OBSTACLE).any()
            ray_len = S._ray_len(cam)
            for beta, scale, want in ((-1.956e-3, 0.25, True), (-0.0, 0.2, False)):
                got = S._sky_fields(geo, ray_len, beta, scale, want)
                ref = K.sky_fields(geo["dirs"], geo["t"], ray_len, geo["kind"], beta, scale, RC.KIND_SKY,
                                   RC.KIND_GROUND, want)
                assert all(np.array_equal(a, b, equal_nan=True) for a, b in zip(got, ref))  # (beta 0: NaN for sky)
            n = int((geo["kind"] == RC.KIND_GROUND).sum())
            pave = np.random.default_rng(i).random(n).astype(np.float32)
            w = got[1] if got[1].size else np.random.default_rng(0).random(n)
            zen, hor = np.array([0.2, 0.3, 0.5]), np.array([0.6, 0.6, 0.65])
            fres = S._view_map(geo, ("fresnel",), K.fresnel_map, geo["view"].oz)
            got = K.wet_ground_mapped(geo["kind"], RC.KIND_GROUND, fres, pave, w, 0.35, zen, hor)
            ref = K.wet_ground(geo["dirs"], geo["kind"], RC.KIND_GROUND, pave, w, 0.35, zen, hor)
            assert all(np.array_equal(a, b) for a, b in zip(got, ref))
        assert views[0] is views[1] is views[2] and not views[0].dirs.flags.writeable
        assert reused == [False, True, True] and views[0].maps
    turn = RC.cast(airport, cams["vis"], taxi_trajectory(2, seed=0, t0=30.0).poses[0])["view"]
    assert turn is not views[0] and cams["vis"].__dict__["_view_geometry"] is turn
