"""The LWIR camera's flat-field calibration frames, as a lab records them.

A thermal camera's shutter sits inside the lens (``docs/scene.md``: the NUC shutter frame has no
vignette), so the shutter cannot measure the optics' falloff; the lens-and-sensor flat field is
taken once, in the lab, by filling the view with an extended black body at two temperatures and
averaging a few frames of each. :func:`flat_frames` renders exactly that with the sequence's own
camera model (the same radiometry, vignette, fixed pattern and temporal noise as the scene
frames); ``tarmac scene`` writes them as ``calib/ir_flat_cold.png`` / ``calib/ir_flat_hot.png``
and ``tarmac run`` derives its two-point correction from them (``tarmac.sart.flatfield``).
"""

from __future__ import annotations

import zlib

import numpy as np

#: The two black-body temperatures (K) and the frames averaged at each.
FLAT_TEMPS_K = (293.15, 313.15)
FLAT_FRAMES = 16
FLAT_FILES = ("ir_flat_cold.png", "ir_flat_hot.png")


def flat_frames(camera, seed: int = 0, temps=FLAT_TEMPS_K, n: int = FLAT_FRAMES) -> list[np.ndarray]:
    """``[cold, hot]``: the mean of ``n`` frames of a uniform black body at each temperature seen
    through the lens (vignette, fixed pattern, NETD noise), rounded to uint16 counts."""
    from tarmac.scene.render import IR_GAIN, IR_OFFSET, apply_ir_sensor, band_radiance, sensor_fpn
    from tarmac.scene.render.radiometry import IR_COUNTS_PER_K

    _, _, vig = sensor_fpn(camera)
    rng = np.random.default_rng(np.random.SeedSequence([seed, zlib.crc32(b"flat-field"),
                                                        zlib.crc32(camera.name.encode())]))
    out = []
    for T in temps:
        ideal = IR_OFFSET + IR_GAIN * float(band_radiance(float(T))) * vig
        acc = np.zeros(vig.shape)
        for _ in range(int(n)):
            acc += apply_ir_sensor(camera, ideal, rng, 0.05 * IR_COUNTS_PER_K)  # NETD 50 mK
        out.append(np.rint(acc / n).astype(np.uint16))
    return out
