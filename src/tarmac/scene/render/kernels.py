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
    ix = np.int64(fx0) & 255
    iy = np.int64(fy0) & 255
    ix1 = (ix + 1) & 255
    iy1 = (iy + 1) & 255
    a = lat[iy, ix]
    b = lat[iy, ix1]
    c = lat[iy1, ix]
    d = lat[iy1, ix1]
    return (a + (b - a) * fx) * (1 - fy) + (c + (d - c) * fx) * fy


@njit(**_JIT)
def ground_fields(x, y, depth, pave_map, pave_x0, pave_y0, pave_res, slot, tiles, mark_x0, mark_y0,
                  mark_res, lat):
    """Pavement coverage, (yellow, white) paint coverage and the texture noise at ground points.

    The same numbers as ``GroundMaps.pavement``, ``GroundMaps.markings`` and the three octaves
    of ``value_noise`` in ``shading._ground_fields``."""
    n = x.shape[0]
    pave = np.empty(n, np.float32)
    paint = np.empty((2, n), np.float32)
    noise = np.empty(n, np.float32)
    ph, pw = pave_map.shape
    nty, ntx = slot.shape
    T = tiles.shape[2]
    one = _F32(1.0)
    for k in range(n):
        xk = x[k]
        yk = y[k]
        # pavement: bilinear on the coverage raster (ground._bilinear)
        gx = min(max((xk - pave_x0) / pave_res - 0.5, 0.0), pw - 1.001)
        gy = min(max((yk - pave_y0) / pave_res - 0.5, 0.0), ph - 1.001)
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
        gx = (xk - mark_x0) / mark_res - 0.5
        gy = (yk - mark_y0) / mark_res - 0.5
        mx = np.int64(math.floor(gx))
        my = np.int64(math.floor(gy))
        wx = _F32(gx - mx)
        wy = _F32(gy - my)
        acc0 = _F32(0.0)
        acc1 = _F32(0.0)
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
            tx = cx // T
            ty = cy // T
            s = 0
            if tx >= 0 and tx < ntx and ty >= 0 and ty < nty:
                s = slot[ty, tx]
            ly = cy - ty * T
            lx = cx - tx * T
            acc0 += w * _F32(tiles[s, 0, ly, lx])
            acc1 += w * _F32(tiles[s, 1, ly, lx])
        paint[0, k] = acc0 / _F32(255.0)
        paint[1, k] = acc1 / _F32(255.0)
        # three octaves of value noise, the finest faded out with distance
        fine = _F32(min(max(1.0 - depth[k] / 40.0, 0.0), 1.0))
        v = (0.5 * _value_noise(lat, xk, yk, 3.1) + 0.3 * _value_noise(lat, xk + 17.3, yk - 5.1, 0.7)
             + (_F32(0.2) * fine) * _value_noise(lat, xk - 3.7, yk + 9.9, 0.13) + _F32(0.1) * (one - fine)) - 0.5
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
