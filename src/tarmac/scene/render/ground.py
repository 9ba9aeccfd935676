"""Static ground textures of an airport (pavement, markings, value noise), cached per airport."""

from __future__ import annotations


import cv2
import numpy as np

from tarmac.scene.world import Airport


SUN_DIR = np.array([np.cos(np.radians(40)) * np.cos(np.radians(-135)),
                    np.cos(np.radians(40)) * np.sin(np.radians(-135)), np.sin(np.radians(40))])
MARK_RES = 0.04  # marking raster cell [m]
MARK_TILE = 200  # cells per tile side (8 m)
PAVE_RES = 0.2


def _value_lattice(seed: int) -> np.ndarray:
    return np.random.default_rng(np.random.SeedSequence([seed, 0x5EED])).random((256, 256), dtype=np.float64).astype(np.float32)


def value_noise(lat: np.ndarray, x: np.ndarray, y: np.ndarray, cell: float) -> np.ndarray:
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
