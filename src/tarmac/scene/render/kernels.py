"""Numba kernels of the renderer's per-pixel loops (ground texture, ray/primitive hits, shadows).

Each kernel does, pixel by pixel, exactly the arithmetic of the NumPy expression it replaces
(same operations in the same order and the same float32/float64 types, no fast-math), so the
rendered images and the truth are unchanged; the gain is that no full-frame temporaries are
allocated and a pixel's work stops as soon as it is decided.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

_F32 = np.float32
_JIT = dict(cache=True, nogil=True, boundscheck=False, error_model="numpy")

SHAPE_BOX, SHAPE_CYLINDER, SHAPE_CONE = 0, 1, 2


# --- standard normal deviates of NumPy's PCG64 generator, drawn inside the sensor kernels -------
#
# The sensor noise is ``rng.standard_normal`` of a NumPy ``Generator`` on a PCG64 bit generator
# (``generate.frame_rng``). Drawing the deviates inside the sensor loops instead of into a
# full-frame array first gives the same numbers if the kernel runs the same two algorithms:
# PCG64 (128-bit LCG ``s = s * M + inc``, then the XSL-RR output ``rotr64(hi ^ lo, hi >> 58)``,
# NumPy's ``pcg64.h``) and NumPy's 256-layer ziggurat for doubles (``distributions.c``,
# ``random_standard_normal``: one 64-bit draw per deviate on 99.3 % of them; the wedge and tail
# use ``exp``/``log1p``, the C library's on both sides). The ziggurat tables are NumPy's, as
# Numba ships them for its own Generator support. The state is read from and written back to
# the bit generator (``pcg64_state``/``pcg64_set_state``), so the generator continues exactly
# as if NumPy had drawn the deviates (``tests/scene/test_render_kernels.py`` compares millions
# of deviates and the state after).

from llvmlite import ir as _ir  # noqa: E402
from numba.core import types as _types  # noqa: E402
from numba.extending import intrinsic as _intrinsic  # noqa: E402
from numba.np.random import _constants as _zig  # noqa: E402

_U64 = np.uint64
_PCG_MULT_HI = np.uint64(0x2360ED051FC65DA4)
_PCG_MULT_LO = np.uint64(0x4385DF649FCCF645)
_ZIG_KI = np.ascontiguousarray(_zig.ki_double, np.uint64)
_ZIG_WI = np.ascontiguousarray(_zig.wi_double, np.float64)
_ZIG_FI = np.ascontiguousarray(_zig.fi_double, np.float64)
_ZIG_R = float(_zig.ziggurat_nor_r)
_ZIG_INV_R = float(_zig.ziggurat_nor_inv_r)


@_intrinsic
def _umulhi(typingctx, a, b):
    """High 64 bits of the 128-bit product of two uint64."""
    sig = _types.uint64(_types.uint64, _types.uint64)

    def codegen(context, builder, signature, args):
        i128 = _ir.IntType(128)
        p = builder.mul(builder.zext(args[0], i128), builder.zext(args[1], i128))
        return builder.trunc(builder.lshr(p, _ir.Constant(i128, 64)), _ir.IntType(64))

    return sig, codegen


@njit(inline="always", **_JIT)
def _pcg64_next(sh, sl, ih, il):
    """One PCG64 step from state ``(sh, sl)`` with increment ``(ih, il)``: (output, sh, sl)."""
    lo = sl * _PCG_MULT_LO
    hi = _umulhi(sl, _PCG_MULT_LO) + sh * _PCG_MULT_LO + sl * _PCG_MULT_HI
    lo2 = lo + il
    hi = hi + ih + (_U64(1) if lo2 < lo else _U64(0))
    x = hi ^ lo2
    r = hi >> _U64(58)
    return (x >> r) | (x << ((_U64(0) - r) & _U64(63))), hi, lo2


@njit(inline="always", **_JIT)
def _next_double(sh, sl, ih, il):
    r, sh, sl = _pcg64_next(sh, sl, ih, il)
    return np.float64(r >> _U64(11)) * (1.0 / 9007199254740992.0), sh, sl


@njit(inline="always", **_JIT)
def _std_normal(sh, sl, ih, il):
    """NumPy's ``random_standard_normal`` on the PCG64 state: (deviate, sh, sl)."""
    while True:
        r, sh, sl = _pcg64_next(sh, sl, ih, il)
        idx = np.int64(r & _U64(0xFF))
        r = r >> _U64(8)
        rabs = (r >> _U64(1)) & _U64(0x000FFFFFFFFFFFFF)
        x = np.float64(rabs) * _ZIG_WI[idx]
        if r & _U64(1):
            x = -x
        if rabs < _ZIG_KI[idx]:
            return x, sh, sl
        if idx == 0:
            while True:
                u, sh, sl = _next_double(sh, sl, ih, il)
                xx = -_ZIG_INV_R * math.log1p(-u)
                u, sh, sl = _next_double(sh, sl, ih, il)
                yy = -math.log1p(-u)
                if yy + yy > xx * xx:
                    if (rabs >> _U64(8)) & _U64(1):
                        return -(_ZIG_R + xx), sh, sl
                    return _ZIG_R + xx, sh, sl
        else:
            u, sh, sl = _next_double(sh, sl, ih, il)
            if (_ZIG_FI[idx - 1] - _ZIG_FI[idx]) * u + _ZIG_FI[idx] < math.exp(-0.5 * x * x):
                return x, sh, sl


@njit(**_JIT)
def pcg64_standard_normal(state, out):
    """``out`` (any shape, C order) filled with NumPy's ``standard_normal`` deviates of the PCG64
    state ``state`` (uint64[4]: state high, low, increment high, low), which is advanced."""
    sh = state[0]
    sl = state[1]
    ih = state[2]
    il = state[3]
    of = out.ravel()
    for i in range(of.shape[0]):
        x, sh, sl = _std_normal(sh, sl, ih, il)
        of[i] = x
    state[0] = sh
    state[1] = sl


def pcg64_state(rng) -> np.ndarray | None:
    """The PCG64 state of a NumPy ``Generator`` as uint64[4] for the kernels, or None when its
    bit generator is not NumPy's PCG64 (the caller then draws with NumPy)."""
    bg = getattr(rng, "bit_generator", None)
    if type(bg) is not np.random.PCG64:
        return None
    s = bg.state["state"]
    m = (1 << 64) - 1
    return np.array([s["state"] >> 64, s["state"] & m, s["inc"] >> 64, s["inc"] & m], np.uint64)


def pcg64_set_state(rng, state: np.ndarray) -> None:
    """Write a state advanced by the kernels back to ``rng``'s PCG64 (the 32-bit buffer of
    ``has_uint32``/``uinteger`` is left as it was: 64-bit draws do not touch it)."""
    bg = rng.bit_generator
    st = bg.state
    st["state"]["state"] = (int(state[0]) << 64) | int(state[1])
    bg.state = st


@njit(inline="always", **_JIT)
def _lerp2(lat, ix, iy, fx, fy):
    """The bilinear blend of value noise (``_value_noise``) from its lattice cell and smoothed fractions."""
    ix1 = (ix + 1) & 255
    iy1 = (iy + 1) & 255
    a = lat[iy, ix]
    b = lat[iy, ix1]
    c = lat[iy1, ix]
    d = lat[iy1, ix1]
    return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy


@njit(inline="always", **_JIT)
def _smooth(f):
    return f * f * (3 - 2 * f)


@njit(inline="always", **_JIT)
def _value_noise(lat, x, y, cell):
    gx = x / cell
    gy = y / cell
    fx0 = math.floor(gx)
    fy0 = math.floor(gy)
    fx = _smooth(gx - fx0)
    fy = _smooth(gy - fy0)
    return _lerp2(lat, np.int64(fx0) & 255, np.int64(fy0) & 255, fx, fy)


#: Ground points per block of :func:`ground_fields` (its scratch arrays stay in the L1/L2 cache).
_GF_BLOCK = 256


@njit(inline="always", **_JIT)
def _tile_div(a, T):
    """``a // T`` (floor division); the marking raster's 200-cell tiles by a constant divisor."""
    if T == 200:
        return a // 200
    return a // T


@njit(**_JIT)
def ground_fields(x, y, depth, pave_map, pave_x0, pave_y0, pave_res, slot, tiles, mark_x0, mark_y0,
                  mark_res, lat):
    """Pavement coverage, (yellow, white) paint coverage and the texture noise at ground points.

    The same numbers as ``GroundMaps.pavement``, ``GroundMaps.markings`` and the three octaves
    of ``value_noise`` in ``shading._ground_fields``. Points go in blocks: first the point-wise
    arithmetic (the eleven divisions, floors, smoothstep weights, distance fade) in branch-free
    loops that the compiler vectorises (IEEE division and floor are exact in any lane), then
    the raster and lattice look-ups point by point with the same operations as before."""
    n = x.shape[0]
    pave = np.empty(n, np.float32)
    paint = np.empty((2, n), np.float32)
    noise = np.empty(n, np.float32)
    ph, pw = pave_map.shape
    nty, ntx = slot.shape
    T = tiles.shape[2]
    one = _F32(1.0)
    B = _GF_BLOCK
    pgx = np.empty(B)
    pgy = np.empty(B)
    mgx = np.empty(B)
    mgy = np.empty(B)
    nfx = np.empty((3, B))
    nfy = np.empty((3, B))
    nix = np.empty((3, B), np.int64)
    niy = np.empty((3, B), np.int64)
    fine = np.empty(B, np.float32)
    pw_max = pw - 1.001
    ph_max = ph - 1.001
    for k0 in range(0, n, B):
        m = min(B, n - k0)
        # point-wise arithmetic of the block
        for i in range(m):
            xk = x[k0 + i]
            yk = y[k0 + i]
            pgx[i] = min(max((xk - pave_x0) / pave_res - 0.5, 0.0), pw_max)
            pgy[i] = min(max((yk - pave_y0) / pave_res - 0.5, 0.0), ph_max)
            mgx[i] = (xk - mark_x0) / mark_res - 0.5
            mgy[i] = (yk - mark_y0) / mark_res - 0.5
            fine[i] = _F32(min(max(1.0 - depth[k0 + i] / 40.0, 0.0), 1.0))
        for o in range(3):
            if o == 0:
                sx, sy, cell = 0.0, 0.0, 3.1
            elif o == 1:
                sx, sy, cell = 17.3, -5.1, 0.7
            else:
                sx, sy, cell = -3.7, 9.9, 0.13
            for i in range(m):
                # _value_noise(lat, x + sx, y + sy, cell) up to the look-ups (octave 0: x, y as they are)
                xo = x[k0 + i] + sx if o else x[k0 + i]
                yo = y[k0 + i] + sy if o else y[k0 + i]
                gx = xo / cell
                gy = yo / cell
                fx0 = math.floor(gx)
                fy0 = math.floor(gy)
                nfx[o, i] = _smooth(gx - fx0)
                nfy[o, i] = _smooth(gy - fy0)
                nix[o, i] = np.int64(fx0) & 255
                niy[o, i] = np.int64(fy0) & 255
        # look-ups, point by point
        for i in range(m):
            k = k0 + i
            # pavement: bilinear on the coverage raster (ground._bilinear)
            gx = pgx[i]
            gy = pgy[i]
            ix = np.int64(gx)
            iy = np.int64(gy)
            fx = gx - ix
            fy = gy - iy
            a = pave_map[iy, ix]
            b = pave_map[iy, ix + 1]
            c = pave_map[iy + 1, ix]
            d = pave_map[iy + 1, ix + 1]
            pave[k] = _F32((a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy)
            # markings: bilinear on the tiled 4 cm coverage raster (GroundMaps.markings)
            gx = mgx[i]
            gy = mgy[i]
            mx = np.int64(math.floor(gx))
            my = np.int64(math.floor(gy))
            wx = _F32(gx - mx)
            wy = _F32(gy - my)
            acc0 = _F32(0.0)
            acc1 = _F32(0.0)
            # the tiles of the cells (mx + dx, my + dy), dx, dy in {0, 1}: (mx + 1) // T from mx // T
            # without a second integer division (the same integers)
            tx0 = _tile_div(mx, T)
            ty0 = _tile_div(my, T)
            tx1 = tx0 + 1 if mx + 1 - tx0 * T == T else tx0
            ty1 = ty0 + 1 if my + 1 - ty0 * T == T else ty0
            for corner in range(4):
                dy = corner >> 1
                dx = corner & 1
                if corner == 0:
                    w = (one - wx) * (one - wy)
                elif corner == 1:
                    w = wx * (one - wy)
                elif corner == 2:
                    w = (one - wx) * wy
                else:
                    w = wx * wy
                cx = mx + dx
                cy = my + dy
                tx = tx1 if dx else tx0
                ty = ty1 if dy else ty0
                s = 0
                if tx >= 0 and tx < ntx and ty >= 0 and ty < nty:
                    s = slot[ty, tx]
                if s == 0:
                    continue  # the empty tile (all 0): adds exactly 0
                ly = cy - ty * T
                lx = cx - tx * T
                acc0 += w * _F32(tiles[s, 0, ly, lx])
                acc1 += w * _F32(tiles[s, 1, ly, lx])
            paint[0, k] = acc0 / _F32(255.0)
            paint[1, k] = acc1 / _F32(255.0)
            # three octaves of value noise, the finest faded out with distance
            fi = fine[i]
            n0 = _lerp2(lat, nix[0, i], niy[0, i], nfx[0, i], nfy[0, i])
            n1 = _lerp2(lat, nix[1, i], niy[1, i], nfx[1, i], nfy[1, i])
            n2 = _lerp2(lat, nix[2, i], niy[2, i], nfx[2, i], nfy[2, i])
            v = (0.5 * n0 + 0.3 * n1 + (_F32(0.2) * fi) * n2 + _F32(0.1) * (one - fi)) - 0.5
            noise[k] = _F32(v)
    return pave, paint, noise


@njit(inline="always", **_JIT)
def _sign(v):
    if v > 0:
        return 1.0
    if v < 0:
        return -1.0
    return v  # 0.0, -0.0 or nan, as np.sign


@njit(**_JIT)
def intersect_window(shape, cx, cy, z0, z1, hx, hy, cos_yaw, sin_yaw, want_face, o, d, v0, v1, u0, u1,
                     t, kind, object_id, prim, normal, face, kind_value, obj_value, prim_value, select):
    """Ray/primitive hits inside the pixel window ``[v0, v1) x [u0, u1)``: where the hit is nearer
    than ``t``, write it (``t``, ``kind``, ``object_id``, ``prim``, ``normal``, ``face``).

    Arithmetic of ``raycast._intersect`` (slab test of the oriented box, the cylinder's side and
    caps, the cone's two roots). ``select`` (bool (H, W), or (1, 1) for all) restricts the
    pixels; ``kind``/``object_id``/``face`` of shape (1, 1) (or (1, 1, 2)) are not written.
    Returns the number of pixels written."""
    ox = o[0] - cx
    oy = o[1] - cy
    oz = o[2]
    inf = np.inf
    use_sel = select.shape[0] > 1
    write_kind = kind.shape[0] > 1
    write_face = face.shape[0] > 1
    count = 0
    lox = cos_yaw * ox + sin_yaw * oy
    loy = -sin_yaw * ox + cos_yaw * oy
    for v in range(v0, v1):
        for u in range(u0, u1):
            if use_sel and not select[v, u]:
                continue
            dx = d[v, u, 0]
            dy = d[v, u, 1]
            dz = d[v, u, 2]
            th = inf
            n0 = 0.0
            n1 = 0.0
            n2 = 0.0
            f0 = np.nan
            f1 = np.nan
            if shape == SHAPE_BOX:
                ldx = cos_yaw * dx + sin_yaw * dy
                ldy = -sin_yaw * dx + cos_yaw * dy
                tn = -inf
                tf = inf
                axis = 0
                for ax in range(3):
                    if ax == 0:
                        oo, dd, a, b = lox, ldx, -hx, hx
                    elif ax == 1:
                        oo, dd, a, b = loy, ldy, -hy, hy
                    else:
                        oo, dd, a, b = oz, dz, z0, z1
                    if abs(dd) < 1e-12:
                        dd = 1e-12
                    t1 = (a - oo) / dd
                    t2 = (b - oo) / dd
                    lo = min(t1, t2)
                    hi = max(t1, t2)
                    if ax == 0 or lo > tn:
                        tn = lo
                        axis = ax
                    tf = min(tf, hi)
                if tn <= tf and tn > 1e-6:
                    th = tn
                    l0 = -_sign(ldx) if axis == 0 else 0.0
                    l1 = -_sign(ldy) if axis == 1 else 0.0
                    l2 = -_sign(dz) if axis == 2 else 0.0
                    n0 = cos_yaw * l0 - sin_yaw * l1
                    n1 = sin_yaw * l0 + cos_yaw * l1
                    n2 = l2
                    if want_face:
                        if axis == 0:
                            f0 = loy + tn * ldy
                        f1 = oz + tn * dz
            elif shape == SHAPE_CYLINDER:
                r = hx
                a = dx * dx + dy * dy
                b = 2 * (ox * dx + oy * dy)
                cc = ox * ox + oy * oy - r * r
                disc = b * b - 4 * a * cc
                sq = math.sqrt(max(disc, 0.0))
                ts = (-b - sq) / (2 * a)
                zs = oz + ts * dz
                if disc >= 0 and ts > 1e-6 and zs >= z0 and zs <= z1 and a > 1e-18:
                    th = ts
                    n0 = (ox + ts * dx) / r
                    n1 = (oy + ts * dy) / r
                for cap in range(2):
                    zc = z1 if cap == 0 else z0
                    tc = (zc - oz) / dz
                    px = ox + tc * dx
                    py = oy + tc * dy
                    if tc > 1e-6 and px * px + py * py <= r * r and tc < th:
                        th = tc
                        n0 = 0.0
                        n1 = 0.0
                        n2 = 1.0 if cap == 0 else -1.0
            else:
                kk = hy  # (hx / (z1 - z0)) ** 2, computed by the caller
                w = z1 - oz
                a = dx * dx + dy * dy - kk * dz * dz
                b = 2 * (ox * dx + oy * dy + kk * w * dz)
                cc = ox * ox + oy * oy - kk * w * w
                disc = b * b - 4 * a * cc
                sq = math.sqrt(max(disc, 0.0))
                for root_i in range(2):
                    root = (-b - sq) / (2 * a) if root_i == 0 else (-b + sq) / (2 * a)
                    z = oz + root * dz
                    if disc >= 0 and root > 1e-6 and z >= z0 and z <= z1 and root < th:
                        th = root
                if th < inf:
                    px = ox + th * dx
                    py = oy + th * dy
                    m0 = px
                    m1 = py
                    m2 = math.sqrt(kk) * math.sqrt(px * px + py * py)
                    nn = max(math.sqrt(m0 * m0 + m1 * m1 + m2 * m2), 1e-12)
                    n0 = m0 / nn
                    n1 = m1 / nn
                    n2 = m2 / nn
            if th < t[v, u]:
                t[v, u] = th
                prim[v, u] = prim_value
                normal[v, u, 0] = n0
                normal[v, u, 1] = n1
                normal[v, u, 2] = n2
                if write_kind:
                    kind[v, u] = kind_value
                    object_id[v, u] = obj_value
                if write_face:
                    face[v, u, 0] = f0
                    face[v, u, 1] = f1
                count += 1
    return count


@njit(**_JIT)
def shadow_window(hull, pts, ground, v0, v1, u0, u1, shadow):
    """``shadow |= ground & (point inside the convex polygon hull)`` in the window (the test of
    ``raycast.ground_shadow``: the same side of every edge, boundary included)."""
    m = hull.shape[0]
    for v in range(v0, v1):
        for u in range(u0, u1):
            if not ground[v, u] or shadow[v, u]:
                continue
            x = pts[v, u, 0]
            y = pts[v, u, 1]
            all_ge = True
            all_le = True
            for e in range(m):
                a0 = hull[e, 0]
                a1 = hull[e, 1]
                b0 = hull[(e + 1) % m, 0]
                b1 = hull[(e + 1) % m, 1]
                cr = (b0 - a0) * (y - a1) - (b1 - a1) * (x - a0)
                if cr < 0:
                    all_ge = False
                if cr > 0:
                    all_le = False
                if not (all_ge or all_le):
                    break
            if all_ge or all_le:
                shadow[v, u] = True


@njit(inline="always", **_JIT)
def _glyph(fy, fz, hy, z0, z1):
    """``shading._face_glyphs`` at one point."""
    zc = 0.5 * (z0 + z1)
    hz = 0.5 * (z1 - z0)
    border = (abs(fy) > hy - 0.05) or (abs(fz - zc) > hz - 0.05)
    letters = (abs(fz - zc) < 0.5 * hz) and (abs(fy) < 0.8 * hy) and (np.mod(fy + 10.0, 0.22) < 0.14)
    return border or letters


@njit(**_JIT)
def shade_vis_surfaces(kind, prim, normal, face, w_sky, trans, zen, hor, air, pave, paint, nz, lit, refl, mirrored,
                       rain, wet, e_amb, e_sun, sun_lit, sun_dir, prim_albedo, prim_pattern, prim_geom, pattern_fg, out):
    """Linear visible radiance of sky, ground and obstacles with Koschmieder attenuation, into
    ``out`` (H, W, 3): the arithmetic of ``shading.shade_vis`` before the lights.

    ``w_sky`` (per sky pixel in raster order), ``trans`` (H, W): the sky gradient weight and the
    transmittance (computed by NumPy, whose transcendental functions the images are defined
    with); ground fields (``pave``,
    ``paint``, ``nz``, ``lit``, ``refl``, ``mirrored``) are per ground pixel in raster order;
    ``prim_*`` per global primitive (albedo, pattern index or -1, (hy, z0, z1))."""
    H, W = kind.shape
    k = 0
    j = 0
    one = _F32(1.0)
    s0 = sun_dir[0]
    s1 = sun_dir[1]
    s2 = sun_dir[2]
    for v in range(H):
        for u in range(W):
            kd = kind[v, u]
            if kd == 0:
                w = w_sky[j]
                j += 1
                for c in range(3):
                    out[v, u, c] = hor[c] + (zen[c] - hor[c]) * w
                continue
            if kd == 1:
                n = nz[k]
                pv = pave[k]
                p0 = paint[0, k]
                p1 = paint[1, k]
                fa = np.float64(one + _F32(0.6) * n)
                fg = np.float64(one + _F32(0.9) * n)
                fp = np.float64(_F32(0.9) + _F32(0.2) * n)
                cov = min(max(one - p0 - p1, _F32(0.0)), one)
                if lit[k]:
                    lf = e_amb + sun_lit * 1.0
                else:
                    lf = e_amb + sun_lit * 0.0
                for c in range(3):
                    if c == 2:
                        ac, gc, yc, wc = 0.115, 0.05, 0.04, 0.70
                    elif c == 1:
                        ac, gc, yc, wc = 0.11, 0.16, 0.40, 0.72
                    else:
                        ac, gc, yc, wc = 0.11, 0.09, 0.55, 0.72
                    asph = ac * fa
                    grass = gc * fg
                    yel = yc * fp
                    wht = wc * fp
                    if rain:
                        asph *= 0.55
                        grass *= 0.7
                        yel = yel * 0.8
                        wht = wht * 0.8
                    alb = grass + (asph - grass) * pv
                    alb = alb * cov + yel * p0 + wht * p1
                    if e_sun > 0:
                        lg = alb * lf
                    else:
                        lg = alb * e_amb
                    if wet:
                        lg = lg * (1 - refl[k]) + mirrored[k, c] * refl[k]
                    out[v, u, c] = lg
                k += 1
            else:
                gi = prim[v, u]
                n0 = normal[v, u, 0]
                n1 = normal[v, u, 1]
                n2 = normal[v, u, 2]
                pat = prim_pattern[gi]
                glyph = False
                if pat >= 0:
                    fy = face[v, u, 0]
                    if np.isfinite(fy):
                        glyph = _glyph(fy, face[v, u, 1], prim_geom[gi, 0], prim_geom[gi, 1], prim_geom[gi, 2])
                shade = e_amb * (0.55 + 0.45 * n2) + e_sun * max(n0 * s0 + n1 * s1 + n2 * s2, 0.0)
                for c in range(3):
                    a = pattern_fg[pat, c] if glyph else prim_albedo[gi, c]
                    out[v, u, c] = a * shade
            tr = trans[v, u]
            for c in range(3):
                out[v, u, c] = out[v, u, c] * tr + air[c] * (1 - tr)


@njit(**_JIT)
def norm3(a):
    """Euclidean norm over the last axis of (H, W, 3) (``np.linalg.norm(a, axis=-1)``)."""
    H, W, _ = a.shape
    out = np.empty((H, W))
    for v in range(H):
        for u in range(W):
            x = a[v, u, 0]
            y = a[v, u, 1]
            z = a[v, u, 2]
            out[v, u] = math.sqrt(x * x + y * y + z * z)
    return out


@njit(**_JIT)
def ir_temperatures(kind, prim, normal, t_sky, pave, paint, nz, shadow, grass_K, d_ground_K, paint_dK, shade_K,
                    rain, sun, sun_dir, prim_temp, prim_emis, T, eps):
    """Surface temperature ``T`` and emissivity ``eps`` per pixel (H, W) for the LWIR band: the
    arithmetic of ``shading.shade_ir`` (ground in float32 as there, obstacles in float64);
    sky pixels take ``t_sky``. Ground fields and ``t_sky`` are per ground / sky pixel in raster
    order."""
    H, W = kind.shape
    k = 0
    j = 0
    one = _F32(1.0)
    g = _F32(grass_K)
    dg = _F32(d_ground_K)
    pk = _F32(paint_dK)
    sk = _F32(shade_K)
    e_grass = _F32(0.97)
    e_slope = _F32(0.95 - 0.97)
    e_paint = _F32(0.91)
    s0 = sun_dir[0]
    s1 = sun_dir[1]
    s2 = sun_dir[2]
    for v in range(H):
        for u in range(W):
            kd = kind[v, u]
            if kd == 0:
                T[v, u] = t_sky[j]
                eps[v, u] = 1.0
                j += 1
            elif kd == 1:
                pv = pave[k]
                cov = min(max(paint[0, k] + paint[1, k], _F32(0.0)), one)
                tg = (g + dg * pv) + _F32(1.6) * nz[k]
                tg = tg - pk * cov
                if sun:
                    tg = tg - (sk * pv) * (one if shadow[k] else _F32(0.0))
                if rain:
                    e = _F32(0.96)
                else:
                    e = (e_grass + e_slope * pv) * (one - cov) + e_paint * cov
                T[v, u] = tg
                eps[v, u] = e
                k += 1
            else:
                gi = prim[v, u]
                to = prim_temp[gi]
                if sun:
                    to = to + 4.0 * max(normal[v, u, 0] * s0 + normal[v, u, 1] * s1 + normal[v, u, 2] * s2, 0.0)
                T[v, u] = to
                eps[v, u] = prim_emis[gi]


@njit(**_JIT)
def ir_radiance(kind, lb, eps, l_refl, l_env, trans, l_air, out):
    """Band radiance seen per pixel: ``eps L(T) + (1 - eps) L_refl`` (ground: the mirrored sky,
    obstacles: the surround ``l_env``), then Koschmieder with the air's own radiance."""
    H, W = kind.shape
    k = 0
    for v in range(H):
        for u in range(W):
            kd = kind[v, u]
            if kd == 0:
                out[v, u] = lb[v, u]
                continue
            e = eps[v, u]
            if kd == 1:
                # the ground's emissivity is float32 in shade_ir: 1 - eps in float32
                e32 = _F32(e)
                x = e32 * lb[v, u] + (_F32(1.0) - e32) * l_refl[k]
                k += 1
            else:
                x = e * lb[v, u] + (1 - e) * l_env
            tr = trans[v, u]
            out[v, u] = x * tr + l_air * (1 - tr)


@njit(**_JIT)
def hit_points(t, d, o, kind, ground_kind):
    """World hit points ``o + t d`` ((H, W, 3); 0 in place of t where t is inf) and the ground
    pixels' x, y and t in raster order."""
    H, W = t.shape
    pts = np.empty((H, W, 3))
    n = 0
    for v in range(H):
        for u in range(W):
            if kind[v, u] == ground_kind:
                n += 1
    gx = np.empty(n)
    gy = np.empty(n)
    gt = np.empty(n)
    k = 0
    for v in range(H):
        for u in range(W):
            tv = t[v, u]
            tt = tv if np.isfinite(tv) else 0.0
            for c in range(3):
                pts[v, u, c] = o[c] + tt * d[v, u, c]
            if kind[v, u] == ground_kind:
                gx[k] = pts[v, u, 0]
                gy[k] = pts[v, u, 1]
                gt[k] = tv
                k += 1
    return pts, gx, gy, gt


@njit(**_JIT)
def vis_sensor(L, exposure, streak, normals, shot2, read2, gamma_thr, gamma_base, out, state):
    """Visible sensor: ``I = max(L exposure [streaks], 0)``, shot + read noise
    ``sigma = sqrt(shot^2 min(I, 1) + read^2)`` from the given standard normals, clipped to [0, 1]
    (the arithmetic of ``shading.shade_vis``; ``streak`` of shape (1, 1): no rain), then the
    8-bit gamma ``round(255 I^(1/2.2))`` as the number of thresholds ``gamma_thr`` (255
    increasing) at or below ``I`` (``shading.gamma_thresholds``: the same codes as NumPy's
    ``rint(255 * power(I, 1/2.2))``), into ``out`` (uint8). ``gamma_base[b]`` is that number at
    ``b / nb`` (``nb = len(gamma_base) - 1``, a power of two, so ``b = floor(I nb)`` is exact),
    and the few thresholds inside the bin are counted from there. ``state`` (uint64[4], see
    :func:`pcg64_state`): the deviates are drawn here from that PCG64 state (advanced) in
    ``normals``' raster order, as ``rng.standard_normal(L.shape)`` would; empty: ``normals``."""
    H, W, C = L.shape
    rain = streak.shape[0] > 1
    nt = gamma_thr.shape[0]
    nb = gamma_base.shape[0] - 1
    draw = state.shape[0] == 4
    sh = state[0] if draw else _U64(0)
    sl = state[1] if draw else _U64(0)
    ih = state[2] if draw else _U64(0)
    il = state[3] if draw else _U64(0)
    for v in range(H):
        for u in range(W):
            if rain:
                s = streak[v, u]
                a = 1 - _F32(0.25) * s
                b = (_F32(0.25) * s) * _F32(0.8)
            for c in range(C):
                i = L[v, u, c] * exposure
                if rain:
                    i = i * a + b
                i = max(i, 0.0)
                sig = math.sqrt(shot2 * min(i, 1.0) + read2)
                if draw:
                    g, sh, sl = _std_normal(sh, sl, ih, il)
                else:
                    g = normals[v, u, c]
                i = min(max(i + g * sig, 0.0), 1.0)
                code = np.int64(gamma_base[np.int64(i * nb)])
                while code < nt and gamma_thr[code] <= i:
                    code += 1
                out[v, u, c] = np.uint8(code)
    if draw:
        state[0] = sh
        state[1] = sl


@njit(**_JIT)
def ir_counts(Lr, vig, gain_map, offset_map, normals, noise_counts, offset, gain, ref, max_count, out, state):
    """LWIR detector: ``counts = offset + gain L vig``, residual non-uniformity about the 300 K
    level ``ref``, temporal noise, rounding (half to even) and the 14-bit clip, into uint16
    (the arithmetic of ``shading.shade_ir`` and ``apply_ir_sensor``); ``state``: as in
    :func:`vis_sensor` (the deviates drawn here, or ``normals`` when empty)."""
    H, W = Lr.shape
    draw = state.shape[0] == 4
    sh = state[0] if draw else _U64(0)
    sl = state[1] if draw else _U64(0)
    ih = state[2] if draw else _U64(0)
    il = state[3] if draw else _U64(0)
    for v in range(H):
        for u in range(W):
            c = offset + gain * Lr[v, u] * vig[v, u]
            if draw:
                g, sh, sl = _std_normal(sh, sl, ih, il)
            else:
                g = normals[v, u]
            c = ref + (c - ref) * gain_map[v, u] + offset_map[v, u] + noise_counts * g
            c = np.rint(c)
            out[v, u] = np.uint16(min(max(c, 0.0), max_count))
    if draw:
        state[0] = sh
        state[1] = sl


@njit(inline="always", **_JIT)
def _ground_t(dz, oz):
    """Ray parameter of the ground plane ``z = 0`` (inf for rays not going down)."""
    return -oz / dz if dz < -1e-12 else np.inf


@njit(**_JIT)
def ground_plane_hits(d, oz, ground_kind, sky_kind):
    """Hit buffers initialised with the ground plane ``z = 0``: ``t = -oz / d_z`` for rays going
    down (``d_z < -1e-12``), else inf (sky); ids 0, primitive -1, normal +z, no face."""
    H, W, _ = d.shape
    t = np.empty((H, W))
    kind = np.empty((H, W), np.uint8)
    object_id = np.zeros((H, W), np.int32)
    prim = np.full((H, W), -1, np.int32)
    normal = np.zeros((H, W, 3))
    face = np.full((H, W, 2), np.nan)
    for v in range(H):
        for u in range(W):
            tg = _ground_t(d[v, u, 2], oz)
            t[v, u] = tg
            kind[v, u] = ground_kind if np.isfinite(tg) else sky_kind
            normal[v, u, 2] = 1.0
    return t, kind, object_id, prim, normal, face


@njit(**_JIT)
def interp_table(x, xp, fp, slopes, inv_step, out):
    """``np.interp(x, xp, fp)`` (default ``left``/``right``) into ``out``, both any shape.

    NumPy's algorithm number for number (``compiled_base.c``, ``arr_interp``): the interval ``j``
    with ``xp[j] <= x < xp[j + 1]``, ``fp[j]`` where ``x == xp[j]`` (and at the last point),
    else ``slopes[j] (x - xp[j]) + fp[j]`` with ``slopes[j] = (fp[j+1] - fp[j]) / (xp[j+1] - xp[j])``
    and NumPy's fall-backs for a NaN result; NaN in, NaN out. The interval is found from the
    guess ``(x - xp[0]) * inv_step`` (exact for a uniform table, corrected by comparisons
    against ``xp`` otherwise), where NumPy searches; the interval found is the same."""
    xf = x.ravel()
    of = out.ravel()
    n = xp.shape[0]
    x0 = xp[0]
    xl = xp[n - 1]
    for i in range(xf.shape[0]):
        xv = xf[i]
        if np.isnan(xv):
            of[i] = xv
            continue
        if xv < x0:
            of[i] = fp[0]
            continue
        if xv >= xl:
            of[i] = fp[n - 1]  # (x > xp[-1]: right = fp[-1]; x == xp[-1]: fp[-1])
            continue
        g = (xv - x0) * inv_step
        j = np.int64(g) if g < n - 2 else n - 2
        while j > 0 and xp[j] > xv:
            j -= 1
        while j < n - 2 and xp[j + 1] <= xv:
            j += 1
        if xp[j] == xv:
            of[i] = fp[j]
            continue
        s = slopes[j]
        r = s * (xv - xp[j]) + fp[j]
        if np.isnan(r):
            r = s * (xv - xp[j + 1]) + fp[j + 1]
            if np.isnan(r) and fp[j] == fp[j + 1]:
                r = fp[j]
        of[i] = r


@njit(**_JIT)
def _count_kinds(kind, sky_kind, ground_kind):
    """How many pixels of ``kind`` are sky and how many ground (the sizes of the raster-order
    outputs of :func:`sky_fields` and :func:`sky_fields_mapped`)."""
    n_sky = 0
    n_ground = 0
    for v in range(kind.shape[0]):
        for u in range(kind.shape[1]):
            k = kind[v, u]
            if k == sky_kind:
                n_sky += 1
            elif k == ground_kind:
                n_ground += 1
    return n_sky, n_ground


@njit(inline="always", **_JIT)
def _transmittance(tv, rl, neg_beta, tr_inf):
    """Koschmieder's ``exp(neg_beta t |d|)`` over a hit's ``t`` (``tr_inf``, the sky's, for no hit)."""
    if np.isfinite(tv):
        return math.exp(neg_beta * (tv * rl))
    return tr_inf


@njit(**_JIT)
def sky_fields(d, t, ray_len, kind, neg_beta, scale, sky_kind, ground_kind, want_ground):
    """Per pixel of a view: the ray's elevation ``e = arcsin(clip(d_z / |d|, -1, 1))``, the sky
    gradient weight ``1 - exp(-max(e, 0) / scale)`` of the sky pixels and (``want_ground``) of
    the mirrored ray ``-e`` of the ground pixels, both in raster order, and the transmittance
    ``exp(neg_beta dist)``, ``dist = t ray_len`` (inf where ``t`` is not finite).

    The arithmetic of ``shading._elevation``, ``_sky_vis``/``_sky_temp`` and the Koschmieder
    factor; ``math.asin``/``math.exp`` are the C library's, the functions NumPy's ``arcsin``
    and ``exp`` call for float64 on a CPU without AVX-512 (``tests/scene/test_render_kernels.py``
    compares this kernel with the C library's functions element by element)."""
    H, W, _ = d.shape
    n_sky, n_ground = _count_kinds(kind, sky_kind, ground_kind)
    w_sky = np.empty(n_sky)
    w_ground = np.empty(n_ground if want_ground else 0)
    trans = np.empty((H, W))
    tr_inf = math.exp(neg_beta * np.inf)  # (no surface: the same exp(neg_beta * inf) for every such pixel)
    j = 0
    g = 0
    for v in range(H):
        for u in range(W):
            k = kind[v, u]
            if k == sky_kind or (want_ground and k == ground_kind):
                x = d[v, u, 0]
                y = d[v, u, 1]
                z = d[v, u, 2]
                e = math.asin(min(max(z / math.sqrt(x * x + y * y + z * z), -1.0), 1.0))
                if k == sky_kind:
                    w_sky[j] = 1.0 - math.exp(-max(e, 0.0) / scale)
                    j += 1
                else:
                    w_ground[g] = 1.0 - math.exp(-max(-e, 0.0) / scale)
                    g += 1
            trans[v, u] = _transmittance(t[v, u], ray_len[v, u], neg_beta, tr_inf)
    return w_sky, w_ground, trans


@njit(inline="always", **_JIT)
def _schlick(x, y, z):
    """Schlick's Fresnel term ``0.02 + 0.98 (1 - cos_i)^5`` of a ray ``(x, y, z)``, ``cos_i = |z| / |d|``."""
    cos_i = abs(z) / math.sqrt(x * x + y * y + z * z)
    return 0.02 + 0.98 * math.pow(1.0 - cos_i, 5.0)


@njit(**_JIT)
def _wet_ground(d, fres_map, use_map, kind, ground_kind, pave, w_mirror, wet_reflectance, zen, hor):
    """The body of :func:`wet_ground` (``use_map`` false: the Fresnel term from the rays ``d``)
    and :func:`wet_ground_mapped` (true: from ``fres_map``)."""
    H, W = kind.shape
    n = pave.shape[0]
    refl = np.empty(n)
    mirrored = np.empty((n, 3))
    dz0 = zen[0] - hor[0]
    dz1 = zen[1] - hor[1]
    dz2 = zen[2] - hor[2]
    k = 0
    for v in range(H):
        for u in range(W):
            if kind[v, u] != ground_kind:
                continue
            if use_map:
                fres = fres_map[v, u]
            else:
                fres = _schlick(d[v, u, 0], d[v, u, 1], d[v, u, 2])
            refl[k] = (wet_reflectance * min(max(fres * 4.0, 0.05), 1.0)) * np.float64(pave[k])
            w = w_mirror[k]
            mirrored[k, 0] = hor[0] + dz0 * w
            mirrored[k, 1] = hor[1] + dz1 * w
            mirrored[k, 2] = hor[2] + dz2 * w
            k += 1
    return refl, mirrored


_NO_RAYS = np.zeros((1, 1, 3))
_NO_MAP = np.zeros((1, 1))


@njit(**_JIT)
def wet_ground(d, kind, ground_kind, pave, w_mirror, wet_reflectance, zen, hor):
    """Wet ground, per ground pixel in raster order: the mirror's reflectance
    ``wet_reflectance clip(4 (0.02 + 0.98 (1 - cos_i)^5), 0.05, 1) pave`` (Schlick's Fresnel,
    ``cos_i = |d_z| / |d|``) and the mirrored sky colour ``hor + (zen - hor) w_mirror`` (the
    arithmetic of ``shading.shade_vis``; ``math.pow`` is the C library's, as NumPy's
    ``power`` for float64 here). Returns ``(refl (n,), mirrored (n, 3))``."""
    return _wet_ground(d, _NO_MAP, False, kind, ground_kind, pave, w_mirror, wet_reflectance, zen, hor)


@njit(inline="always", **_JIT)
def _elevation(x, y, z):
    return math.asin(min(max(z / math.sqrt(x * x + y * y + z * z), -1.0), 1.0))


@njit(**_JIT)
def sky_maps(d, oz, ray_len, neg_beta, scale, want_ground):
    """The per-pixel parts of :func:`sky_fields` that depend on the ray directions and the
    camera height alone, for the ground plane's view (``ground_plane_hits``: a pixel is ground
    where the plane's ``t`` is finite, else sky): ``w`` (H, W), the sky gradient weight of a sky
    pixel and (``want_ground``, else 0) the mirrored ray's of a ground pixel, and ``tr`` (H, W),
    the transmittance over the plane's ``t`` (``exp(neg_beta * inf)`` for sky). An obstacle only
    replaces a pixel's kind and ``t``, so :func:`sky_fields_mapped` gives :func:`sky_fields`'s
    numbers from these maps for any set of obstacles (the same operations on the same values)."""
    H, W, _ = d.shape
    w = np.zeros((H, W))
    tr = np.empty((H, W))
    tr_inf = math.exp(neg_beta * np.inf)
    for v in range(H):
        for u in range(W):
            x = d[v, u, 0]
            y = d[v, u, 1]
            z = d[v, u, 2]
            tg = _ground_t(z, oz)
            if np.isfinite(tg):
                if want_ground:
                    w[v, u] = 1.0 - math.exp(-max(-_elevation(x, y, z), 0.0) / scale)
                tr[v, u] = math.exp(neg_beta * (tg * ray_len[v, u]))
            else:
                w[v, u] = 1.0 - math.exp(-max(_elevation(x, y, z), 0.0) / scale)
                tr[v, u] = tr_inf
    return w, tr


@njit(**_JIT)
def sky_fields_mapped(kind, t, ray_len, neg_beta, w_map, tr_map, sky_kind, ground_kind, want_ground):
    """:func:`sky_fields` of a view from the maps of :func:`sky_maps` (same camera, rotation,
    height, ``neg_beta``, ``scale`` and ``want_ground``): sky and ground pixels take the maps'
    values, obstacle pixels' transmittance is computed from their ``t``."""
    H, W = kind.shape
    n_sky, n_ground = _count_kinds(kind, sky_kind, ground_kind)
    w_sky = np.empty(n_sky)
    w_ground = np.empty(n_ground if want_ground else 0)
    trans = np.empty((H, W))
    tr_inf = math.exp(neg_beta * np.inf)
    j = 0
    g = 0
    for v in range(H):
        for u in range(W):
            k = kind[v, u]
            if k == sky_kind:
                w_sky[j] = w_map[v, u]
                j += 1
                trans[v, u] = tr_map[v, u]
            elif k == ground_kind:
                if want_ground:
                    w_ground[g] = w_map[v, u]
                    g += 1
                trans[v, u] = tr_map[v, u]
            else:
                trans[v, u] = _transmittance(t[v, u], ray_len[v, u], neg_beta, tr_inf)
    return w_sky, w_ground, trans


@njit(**_JIT)
def fresnel_map(d, oz):
    """Schlick's term ``0.02 + 0.98 (1 - cos_i)^5`` (``cos_i = |d_z| / |d|``) of :func:`wet_ground`
    at every ground pixel of the ground plane's view (0 elsewhere)."""
    H, W, _ = d.shape
    out = np.zeros((H, W))
    for v in range(H):
        for u in range(W):
            if np.isfinite(_ground_t(d[v, u, 2], oz)):
                out[v, u] = _schlick(d[v, u, 0], d[v, u, 1], d[v, u, 2])
    return out


@njit(**_JIT)
def wet_ground_mapped(kind, ground_kind, fres_map, pave, w_mirror, wet_reflectance, zen, hor):
    """:func:`wet_ground` with the Fresnel term from :func:`fresnel_map` (the same view's)."""
    return _wet_ground(_NO_RAYS, fres_map, True, kind, ground_kind, pave, w_mirror, wet_reflectance, zen, hor)


@njit(**_JIT)
def mirror_hits(kind, ground_kind, prim, t_mirror, t, ray_len, normal):
    """The ground pixels whose mirrored ray hits an obstacle (``prim >= 0``), in raster order:
    their index among the ground pixels, the primitive, the world normal (m, 3) and the extra
    path ``(t_mirror - t) ray_len`` beyond the ground point (``shading.shade_vis``'s
    ``tm[sel][hit]``... expressions, without the full-frame gathers)."""
    H, W = kind.shape
    m = 0
    for v in range(H):
        for u in range(W):
            if kind[v, u] == ground_kind and prim[v, u] >= 0:
                m += 1
    idx = np.empty(m, np.int64)
    gi = np.empty(m, np.int64)
    nrm = np.empty((m, 3))
    extra = np.empty(m)
    k = 0
    j = 0
    for v in range(H):
        for u in range(W):
            if kind[v, u] != ground_kind:
                continue
            if prim[v, u] >= 0:
                idx[j] = k
                gi[j] = prim[v, u]
                for c in range(3):
                    nrm[j, c] = normal[v, u, c]
                extra[j] = (t_mirror[v, u] - t[v, u]) * ray_len[v, u]
                j += 1
            k += 1
    return idx, gi, nrm, extra
