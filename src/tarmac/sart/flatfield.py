"""Two-point flat-field correction of the LWIR frames, before CLAHE (``tarmac run``'s ``ir_flat``).

The problem it solves: the IR lens's vignette (four dark corner spots, ``docs/scene.md``) is fixed
in the image, so on the bird's-eye grid it moves by the distance driven between frames n - 4 and
n and the mono-IPM difference (eq. 4.1) finds it as a blob in the gear track on every frame. The
camera's NUC shutter sits inside the lens and cannot see it; the lab flat field can
(``tarmac.scene.flat``: an extended black body at two temperatures through the lens,
``calib/ir_flat_cold.png`` / ``calib/ir_flat_hot.png``).

From those two frames ``F_c``, ``F_h`` (counts, 14 bit), per pixel ``p``:

    O[p] = F_c[p]                                     (u14)
    G[p] = round(2^14 · mean(F_h − F_c) / (F_h[p] − F_c[p]))   (u16, Q2.14: gains 0 .. 4)
    out  = clip(C + (((x − O[p]) · G[p] + 2^13) >> 14), 0, 16383),   C = LEVEL (4096)

(``>>`` an arithmetic shift: floor). One multiply, one add and a shift per pixel with two words of
ROM per pixel: the arithmetic an LWIR core (or a camera's own NUC table) streams at one pixel per
clock; here it is a host stage (no Tarmac core does it yet). It removes the vignette, and the
residual per-pixel gain / offset pattern with it, for every scene temperature (the sensor is linear
in radiance).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from tarmac.errors import TarmacError

SHIFT = 14
MAX_COUNT = 16383
#: The corrected frame's level of the cold (20 °C) black body: the sensor's dark pedestal
#: (~7 800 counts) is dropped, so the frame's maximum, which sets the CLAHE core's histogram
#: bin width (``msb(max) - 9``), falls from 2^13.. to 2^11..: 4-count bins instead of 16
#: (``docs/hmi.md``: the operating point this chooses). 2048 counts ≈ 68 K below 20 °C.
LEVEL = 4096


@njit(cache=True, nogil=True)
def _apply(x, off, gain, c, out):
    h, w = x.shape
    half = 1 << (SHIFT - 1)
    for i in range(h):
        for j in range(w):
            v = c + (((np.int64(x[i, j]) - np.int64(off[i, j])) * np.int64(gain[i, j]) + half) >> SHIFT)
            if v < 0:
                v = 0
            elif v > MAX_COUNT:
                v = MAX_COUNT
            out[i, j] = v
    return out


class FlatField:
    """The integer two-point correction of one IR camera (tables from its flat-field frames)."""

    def __init__(self, cold: np.ndarray, hot: np.ndarray, level: int | None = LEVEL):
        cold = np.asarray(cold)
        hot = np.asarray(hot)
        if cold.shape != hot.shape or cold.ndim != 2:
            raise TarmacError(f"flat field: two frames of one size expected (got {cold.shape}, {hot.shape})")
        d = hot.astype(np.int64) - cold.astype(np.int64)
        if (d <= 0).mean() > 0.01:
            raise TarmacError("flat field: the hot frame is not above the cold one on more than 1 % of the pixels")
        d = np.maximum(d, 1)
        dm = float(d.mean())
        self.offset = cold.astype(np.uint16)
        self.gain = np.clip(np.rint((1 << SHIFT) * dm / d), 0, 65535).astype(np.uint16)
        self.level = int(round(float(cold.mean()))) if level is None else int(level)
        #: the spread of the gains (1 = none): min, max
        self.gain_range = (float(self.gain.min()) / (1 << SHIFT), float(self.gain.max()) / (1 << SHIFT))

    def apply(self, ir16: np.ndarray) -> np.ndarray:
        if ir16.shape != self.offset.shape:
            raise TarmacError(f"flat field: frame {ir16.shape[1]}x{ir16.shape[0]}, tables "
                              f"{self.offset.shape[1]}x{self.offset.shape[0]}")
        return _apply(np.ascontiguousarray(ir16), self.offset, self.gain, np.int64(self.level),
                      np.empty(ir16.shape, np.uint16))


def flat_field_reference(ir16, offset, gain, level) -> np.ndarray:
    """The same arithmetic in plain NumPy (the test's reference)."""
    v = level + (((ir16.astype(np.int64) - offset.astype(np.int64)) * gain.astype(np.int64) + (1 << (SHIFT - 1)))
                 >> SHIFT)
    return np.clip(v, 0, MAX_COUNT).astype(np.uint16)
