"""Per-pixel ray-casting renderer of the synthetic airport, visible (RGB) and LWIR (16-bit counts).

Every pixel centre's ray (``SceneCamera.rays``, exact inverse of the OpenCV distortion model)
is intersected with the ground plane and with every obstacle primitive; the nearest hit wins.
Ground truth (``depth``, ``obstacle_mask``, ``ground_mask``, ``object_id``) comes from these
hits, never from the shaded image. Shading, per band:

* visible: Lambertian reflectance under ambient + sun, ground texture from seeded value noise,
  markings from a rasterised coverage map (anti-aliased, 4 cm cells, bilinear), sky by an
  elevation gradient, lights as emissive discs of fixed metric size splatted at their projected
  centres; Koschmieder attenuation ``L = L0 exp(-b d) + L_air (1 - exp(-b d))``; exposure,
  shot + read noise, gamma 1/2.2 to 8 bits.
* LWIR: band radiance (Planck's law integrated over 8-14 um) of ``eps L(T) + (1 - eps) L_refl``,
  the same attenuation with the air's own radiance as airlight, optics blur, linear detector
  response (~30 counts/K at 300 K, 14-bit range in a 16-bit container), fixed-pattern
  non-uniformity (per-pixel gain/offset and column offsets, fixed per camera), dark vignette
  spots in the corners (the lens/window spots of SART, §6.2), temporal noise (NETD), and an
  optional NUC shutter frame every ``nuc_period`` frames.

Units: metres, kelvin, linear radiance relative to a white Lambertian surface under the day's
ambient light (visible), W m^-2 sr^-1 (LWIR band radiance).
"""

from __future__ import annotations

import zlib

import numpy as np

from tarmac.errors import TarmacError
from tarmac.scene.cameras import SceneCamera
from tarmac.scene.weather import Weather
from tarmac.scene.world import Airport
from tarmac.scene.render.radiometry import (
    IR_COUNTS_PER_K, IR_GAIN, IR_MAX_COUNT, IR_OFFSET, band_radiance, planck_band_radiance,
    radiance_to_temperature, temperature_to_counts,
)
from tarmac.scene.render.ground import GroundMaps, SUN_DIR, ground_maps
from tarmac.scene.render.raycast import (
    KIND_GROUND, KIND_OBSTACLE, KIND_SKY, cast, ground_shadow, mirror_cast,
)
from tarmac.scene.render.shading import apply_ir_sensor, ir_to_uint8, sensor_fpn, shade_ir, shade_vis

__all__ = [
    "GroundMaps", "IR_COUNTS_PER_K", "IR_GAIN", "IR_MAX_COUNT", "IR_OFFSET", "KIND_GROUND",
    "KIND_OBSTACLE", "KIND_SKY", "SUN_DIR", "apply_ir_sensor", "band_radiance", "cast", "ego_corners",
    "ground_maps", "ground_shadow", "ir_to_uint8", "mirror_cast", "planck_band_radiance",
    "radiance_to_temperature", "render_frame", "sensor_fpn", "temperature_to_counts",
]


def render_frame(airport: Airport, T_world_vehicle, camera: SceneCamera, weather: Weather, *,
                 frame_index: int = 0, rng: np.random.Generator | None = None, nuc_period: int = 0,
                 ego_body=None) -> dict:
    """Render one frame of ``camera`` at vehicle pose ``T_world_vehicle``.

    Parameters
    ----------
    rng
        Source of the temporal noise (sensor noise, rain streaks). ``None`` uses a generator
        seeded from ``frame_index`` and the camera name, so output is always reproducible.
    nuc_period
        LWIR only: every ``nuc_period``-th frame (``frame_index % nuc_period == nuc_period - 1``)
        is a NUC shutter frame (uniform shutter at air temperature + 4 K seen through the FPN).
        0 disables it.
    ego_body
        ``(x0, x1, y0, y1, height)`` m: a box in the vehicle frame (``x`` forward, ``y`` left,
        from the ground up to ``height``) that casts the vehicle's own sun shadow on the ground.
        It casts a shadow only: the cameras do not see the body and the truth masks do not
        include it. None (default): no ego vehicle.

    Returns
    -------
    dict with ``image`` (vis: (H, W, 3) uint8 RGB; ir: (H, W) uint16 counts), ``depth``
    (float32 metres along the camera z axis, inf for sky), ``obstacle_mask``, ``ground_mask``
    (uint8 0/1), ``object_id`` (int32, 0 = none) and ``nuc_frame`` (bool).
    """
    T_world_vehicle = np.asarray(T_world_vehicle, dtype=np.float64)
    if T_world_vehicle.shape != (4, 4):
        raise TarmacError(f"T_world_vehicle must be 4x4, got shape {T_world_vehicle.shape}")
    if nuc_period < 0:
        raise TarmacError(f"nuc_period must be >= 0, got {nuc_period}")
    if rng is None:
        rng = np.random.default_rng(np.random.SeedSequence([int(frame_index), zlib.crc32(camera.name.encode())]))
    geo = cast(airport, camera, T_world_vehicle)
    if ego_body is not None:
        geo["ego_corners"] = ego_corners(ego_body, T_world_vehicle)
    if camera.band == "vis":
        image = shade_vis(airport, camera, T_world_vehicle, weather, geo, rng)
        nuc = False
    else:
        nuc = nuc_period > 0 and frame_index % nuc_period == nuc_period - 1
        image = shade_ir(airport, camera, T_world_vehicle, weather, geo, rng, nuc)
    kind = geo["kind"]
    return dict(image=image, depth=geo["t"].astype(np.float32),
                obstacle_mask=(kind == KIND_OBSTACLE).astype(np.uint8),
                ground_mask=(kind == KIND_GROUND).astype(np.uint8),
                object_id=geo["object_id"], nuc_frame=nuc)


def ego_corners(ego_body, T_world_vehicle) -> np.ndarray:
    """World coordinates (8, 3) of the ego body's box corners (see :func:`render_frame`)."""
    x0, x1, y0, y1, h = (float(v) for v in ego_body)
    if not (x0 < x1 and y0 < y1 and h > 0):
        raise TarmacError(f"ego body must be x0 < x1, y0 < y1, height > 0 (got {tuple(ego_body)})")
    c = np.array([[x, y, z, 1.0] for x in (x0, x1) for y in (y0, y1) for z in (0.0, h)])
    return (c @ np.asarray(T_world_vehicle, np.float64).T)[:, :3]
