"""The pixel fetcher's table: every grid cell -> up to two source pixels of the belt's cameras.

For the centre of every cell (a point on the flat ground ``z = 0``, vehicle frame) and every
camera, the point is projected through the camera's calibration (any lens model of
``tarmac.calib.lens``) and extrinsics. A camera *sees* the cell when the point is in front of
it, inside its image and within ``max_range_m`` of the camera (farther, a pixel covers many
cells and the flat-ground assumption is weakest). The cameras that see the cell are ranked by
their distance to it (the nearest has the finest ground sampling); the nearest is the
*primary* source, the second the *secondary*. The source pixel is the nearest pixel centre
(``rint`` of the projection). Cells no camera sees have no source (unknown).

The thesis's table kept only one source per cell (§5.5.2, §7); ``sources=1`` builds that table,
``sources=2`` (default) the combining one (rule: :mod:`tarmac.models.belt`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.belt import VALID_BIT, CAM_SHIFT
from tarmac.scene.occupancy import GridSpec

#: Default reach of a camera on the ground (m).
DEFAULT_MAX_RANGE_M = 14.0


@dataclass
class BeltTable:
    """The table (rows, cols, 2) uint32 and what it was built from."""

    words: np.ndarray
    cameras: tuple[str, ...]
    spec: GridSpec
    image_sizes: dict  # camera -> (W, H)

    @property
    def coverage(self) -> np.ndarray:
        """Cells with at least one source (bool)."""
        return (self.words[..., 0] & VALID_BIT) != 0

    def sources(self) -> np.ndarray:
        """Number of sources per cell (0, 1, 2)."""
        return ((self.words & VALID_BIT) != 0).sum(axis=2)

    def camera_of(self, k: int = 0) -> np.ndarray:
        """Camera index of source ``k`` per cell (-1 = none)."""
        w = self.words[..., k]
        return np.where((w & VALID_BIT) != 0, (w >> CAM_SHIFT) & 3, -1).astype(np.int8)


def build_table(calib: dict, T_vehicle_camera: dict, spec: GridSpec, cameras=None, *,
                max_range_m: float = DEFAULT_MAX_RANGE_M, sources: int = 2) -> BeltTable:
    """The fetcher table of a grid for up to four cameras (see module docstring)."""
    from tarmac.scene.cameras import SceneCamera

    cams = tuple(cameras if cameras is not None else calib)
    if not 1 <= len(cams) <= 4:
        raise TarmacError(f"the belt table takes 1 to 4 cameras (got {len(cams)})")
    if sources not in (1, 2):
        raise TarmacError(f"sources must be 1 or 2 (got {sources})")
    x, y = spec.centres()
    P = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    n = P.shape[0]
    dist = np.full((len(cams), n), np.inf)
    addr = np.zeros((len(cams), n), np.int64)
    for k, name in enumerate(cams):
        cal = calib[name]
        if cal.width * cal.height > (1 << 22):
            raise TarmacError(f"camera {name}: {cal.width}x{cal.height} does not fit the table's 22-bit address")
        cam = SceneCamera(name, cal, T_vehicle_camera[name], "vis")
        uv, _, vis = cam.project(P, np.eye(4))
        o = cam.T_vehicle_camera[:3, 3]
        d = np.linalg.norm(P - o, axis=1)
        iu = np.clip(np.rint(uv[:, 0]), 0, cal.width - 1).astype(np.int64)
        iv = np.clip(np.rint(uv[:, 1]), 0, cal.height - 1).astype(np.int64)
        ok = vis & (d <= max_range_m)
        dist[k, ok] = d[ok]
        addr[k] = iv * cal.width + iu
    order = np.argsort(dist, axis=0, kind="stable")
    words = np.zeros((n, 2), np.uint32)
    idx = np.arange(n)
    for s in range(sources):
        k = order[s]
        ok = np.isfinite(dist[k, idx])
        w = np.uint64(VALID_BIT) | (k.astype(np.uint64) << np.uint64(CAM_SHIFT)) | addr[k, idx].astype(np.uint64)
        words[ok, s] = w[ok].astype(np.uint32)
    return BeltTable(words.reshape(spec.rows, spec.cols, 2), cams, spec,
                     {c: calib[c].image_size for c in cams})
