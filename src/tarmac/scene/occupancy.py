"""Ground-truth occupancy grids: obstacle footprints on the ground, in a vehicle-centred grid.

The grid (:class:`GridSpec`) is a bird's-eye raster of the ground plane ``z = 0`` in the
vehicle frame (``x`` forward, ``y`` left): row 0 is the front edge (``x = x_max``), column 0
the left edge (``y = y_max``), so a picture of it shows the vehicle driving up the page.
Cell ``(r, c)`` covers ``x ∈ [x_max − (r+1)·res, x_max − r·res)``, ``y ∈ [y_max − (c+1)·res,
y_max − c·res)`` and its centre is ``(x_max − (r + ½)·res, y_max − (c + ½)·res)``.

A cell is **occupied** when its centre lies inside the vertical projection of an obstacle
primitive whose bottom is below ``clearance_m`` (default 2 m, the belt's camera height): what
the vehicle would hit. Boxes project to their rotated rectangle, cylinders and cones to their
base disc. The aircraft's wing (bottom 3.3 m) is therefore not in the grid; its gear legs,
nacelle and fuselage (bottom 1.3 m) are. The test is on the exact cell centre (no
anti-aliasing), so the truth is a pure function of the airport and the pose.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
import yaml

from tarmac.errors import TarmacError

#: Obstacles whose bottom is at least this high (m) pass over the vehicle (the wing).
DEFAULT_CLEARANCE_M = 2.0


@dataclass(frozen=True)
class GridSpec:
    """A vehicle-centred (or any planar) grid: ``rows x cols`` cells of ``resolution_m``."""

    resolution_m: float = 0.1
    rows: int = 300
    cols: int = 300
    x_max: float = 15.0
    y_max: float = 15.0

    def __post_init__(self):
        if not (self.resolution_m > 0 and self.rows >= 1 and self.cols >= 1):
            raise TarmacError(f"occupancy grid: bad spec {self}")

    @property
    def shape(self) -> tuple[int, int]:
        return (int(self.rows), int(self.cols))

    def centres(self) -> tuple[np.ndarray, np.ndarray]:
        """``(x, y)`` of every cell centre, each (rows, cols) float64, vehicle frame (m)."""
        r = np.arange(self.rows, dtype=np.float64)
        c = np.arange(self.cols, dtype=np.float64)
        x = self.x_max - (r + 0.5) * self.resolution_m
        y = self.y_max - (c + 0.5) * self.resolution_m
        return np.repeat(x[:, None], self.cols, 1), np.repeat(y[None, :], self.rows, 0)

    def cell_to_metric(self) -> np.ndarray:
        """3x3 affine ``[x, y, 1] = A @ [c, r, 1]`` (cell indices -> metres, centres at integers)."""
        s = self.resolution_m
        return np.array([[0.0, -s, self.x_max - 0.5 * s], [-s, 0.0, self.y_max - 0.5 * s], [0.0, 0.0, 1.0]])

    def as_dict(self) -> dict:
        return {"resolution_m": float(self.resolution_m), "rows": int(self.rows), "cols": int(self.cols),
                "x_max": float(self.x_max), "y_max": float(self.y_max)}

    @staticmethod
    def from_dict(d: dict) -> "GridSpec":
        try:
            return GridSpec(float(d["resolution_m"]), int(d["rows"]), int(d["cols"]), float(d["x_max"]),
                            float(d["y_max"]))
        except (KeyError, TypeError, ValueError) as exc:
            raise TarmacError(f"occupancy grid spec: missing or bad entry ({exc})") from None


def footprint_grid(airport, T_world_vehicle, spec: GridSpec, clearance_m: float = DEFAULT_CLEARANCE_M) -> np.ndarray:
    """Boolean (rows, cols): cells whose centre is under an obstacle (see module docstring)."""
    T = np.asarray(T_world_vehicle, dtype=np.float64)
    xv, yv = spec.centres()
    wx = T[0, 0] * xv + T[0, 1] * yv + T[0, 3]
    wy = T[1, 0] * xv + T[1, 1] * yv + T[1, 3]
    occ = np.zeros(spec.shape, bool)
    reach = np.hypot(spec.rows, spec.cols) * spec.resolution_m / 2 + abs(spec.x_max) + abs(spec.y_max)
    for ob in airport.obstacles:
        for p in ob.primitives:
            if p.z0 >= clearance_m:
                continue
            dx, dy = wx - p.cx, wy - p.cy
            if np.hypot(p.cx - T[0, 3], p.cy - T[1, 3]) > reach + max(p.hx, p.hy) + 1.0:
                continue
            if p.shape == "box":
                c, s = np.cos(p.yaw), np.sin(p.yaw)
                lx, ly = c * dx + s * dy, -s * dx + c * dy
                occ |= (np.abs(lx) <= p.hx) & (np.abs(ly) <= p.hy)
            else:  # cylinder (radius hx) or cone (base radius hx)
                occ |= dx * dx + dy * dy <= p.hx * p.hx
    return occ


def write_grid_spec(path: Path, spec: GridSpec, clearance_m: float) -> None:
    from tarmac.scene.sequence import atomic_write_bytes

    doc = {"grid": spec.as_dict(), "clearance_m": float(clearance_m), "frame": "vehicle",
           "cells": "row 0 = front edge (x = x_max), column 0 = left edge (y = y_max); 255 = occupied"}
    atomic_write_bytes(Path(path), yaml.safe_dump(doc, sort_keys=True).encode())


def read_grid_spec(path: Path) -> GridSpec:
    p = Path(path)
    if not p.is_file():
        raise TarmacError(f"{p} is missing (the occupancy truth's grid description)")
    try:
        doc = yaml.safe_load(p.read_text()) or {}
    except yaml.YAMLError as exc:
        raise TarmacError(f"{p}: not valid YAML ({str(exc).splitlines()[0]})") from None
    if not isinstance(doc, dict) or "grid" not in doc:
        raise TarmacError(f"{p}: expected a 'grid' mapping")
    return GridSpec.from_dict(doc["grid"])
