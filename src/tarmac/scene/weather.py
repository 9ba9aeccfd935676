"""Weather and illumination presets of the synthetic scenes.

Atmospheric attenuation follows Koschmieder's law (Koschmieder 1924; Middleton, *Vision through
the atmosphere*, 1952): an object at distance ``d`` of intrinsic radiance ``L0`` is seen as

    L = L0 * exp(-beta * d) + L_air * (1 - exp(-beta * d))

with the airlight ``L_air`` equal to the horizon sky radiance, and the meteorological visibility
``V`` (distance at which a black object's contrast falls to the 2 % threshold) gives
``beta_vis = -ln(0.02) / V = 3.912 / V``. In the LWIR band (8-14 um, the thesis's band III, §5.9.1)
fog droplets of radiation fog (radius of a few um) are small against the wavelength, so extinction
is much weaker than in the visible; the issue brief asks for a ratio of 5-20, we take
``beta_ir = beta_vis / 8`` for fog. Rain drops are large against both wavelengths, so rain
attenuates both bands about equally. In clear air LWIR extinction is dominated by water vapour
absorption, of the order of 0.1/km.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from tarmac.errors import TarmacError

KOSCHMIEDER = 3.912  # -ln(0.02)
FOG_IR_RATIO = 8.0  # beta_vis / beta_ir in fog (checked against droplet physics in docs/scene.md)

# Visible illumination at night.  The day presets' diffuse ambient 0.45 stands for the clear
# sky's diffuse horizontal illuminance, about 15 klx.  The route is a taxiway: ICAO Annex 14
# floodlights aprons, not taxiways, whose own lights (edge, centreline) are signals of a few tens
# of candela that light the pavement only within a metre or two.  What lights the scene at night
# is then the sky: a full moon high in the sky gives about 0.25 lx (a clear moonless sky about
# 0.002 lx), so the night's ambient and sky radiance are the day's times 0.25 / 15000 (the full
# moon: the brightest natural night, the case most favourable to the visible camera).
DAY_DIFFUSE_LUX = 15000.0
NIGHT_LUX = 0.25
NIGHT_SCALE = NIGHT_LUX / DAY_DIFFUSE_LUX


@dataclass(frozen=True)
class Weather:
    name: str
    visibility_m: float
    beta_vis: float  # extinction [1/m], visible
    beta_ir: float  # extinction [1/m], LWIR
    sun: bool
    ambient: float  # diffuse illumination, 1.0 = overcast day (linear, relative to a white surface)
    sun_irradiance: float  # direct sun on a surface facing it, same units
    sky_zenith_rgb: tuple[float, float, float]  # linear radiance
    sky_horizon_rgb: tuple[float, float, float]
    air_temp_K: float
    sky_temp_K: float  # effective LWIR sky temperature at the zenith
    ground_temp_K: float  # asphalt
    grass_temp_K: float
    rain: bool = False
    wet_reflectance: float = 0.0  # mirror reflectance of wet ground (lights and sky)
    exposure: float = 1.0  # visible camera gain: linear radiance -> [0, 1] before gamma
    read_noise: float = 0.002  # visible read noise, fraction of full scale
    shot_noise: float = 0.004  # visible shot noise scale: sigma = shot_noise * sqrt(signal)
    ir_netd_K: float = 0.05  # LWIR temporal noise (NETD)
    sun_elevation_deg: float = 40.0  # the sun's direction (shading and shadows, docs/scene.md)
    sun_azimuth_deg: float = -135.0  # world frame, from +x toward +y

    @property
    def sun_dir(self):
        """Unit vector toward the sun (world frame, ``z`` up)."""
        import numpy as np

        e, a = np.radians(self.sun_elevation_deg), np.radians(self.sun_azimuth_deg)
        return np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])


def _beta(vis_m: float) -> float:
    return KOSCHMIEDER / vis_m


def _make(name, vis_m, beta_ir, **kw) -> Weather:
    return Weather(name=name, visibility_m=vis_m, beta_vis=_beta(vis_m), beta_ir=beta_ir, **kw)


_DAY = dict(sun=True, ambient=0.45, sun_irradiance=0.75, sky_zenith_rgb=(0.25, 0.42, 0.85),
            sky_horizon_rgb=(0.72, 0.80, 0.92), air_temp_K=291.0, sky_temp_K=240.0,
            ground_temp_K=301.0, grass_temp_K=295.0, exposure=0.9)
def _night(rgb):
    return tuple(c * NIGHT_SCALE for c in rgb)


_NIGHT = dict(sun=False, ambient=0.45 * NIGHT_SCALE, sun_irradiance=0.0, sky_zenith_rgb=_night(_DAY["sky_zenith_rgb"]),
              sky_horizon_rgb=_night(_DAY["sky_horizon_rgb"]), air_temp_K=283.0, sky_temp_K=235.0,
              ground_temp_K=285.5, grass_temp_K=280.0, exposure=25.0, read_noise=0.006)
_FOG_DAY = dict(_DAY, sun=False, ambient=0.35, sun_irradiance=0.0, sky_zenith_rgb=(0.62, 0.63, 0.65),
                sky_horizon_rgb=(0.62, 0.63, 0.65), sky_temp_K=289.5, ground_temp_K=290.5, grass_temp_K=289.0,
                exposure=1.1)
_FOG_NIGHT = dict(_NIGHT, sky_zenith_rgb=_night(_FOG_DAY["sky_zenith_rgb"]), sky_horizon_rgb=_night(_FOG_DAY["sky_horizon_rgb"]),
                  sky_temp_K=282.5, ground_temp_K=284.0, grass_temp_K=282.5)
_RAIN = dict(_DAY, sun=False, ambient=0.3, sun_irradiance=0.0, sky_zenith_rgb=(0.38, 0.40, 0.44),
             sky_horizon_rgb=(0.5, 0.52, 0.55), air_temp_K=287.0, sky_temp_K=275.0, ground_temp_K=287.5,
             grass_temp_K=286.5, rain=True, wet_reflectance=0.35, exposure=1.5)

PRESETS: dict[str, Weather] = {
    "clear": _make("clear", 20000.0, 1.0e-4, **_DAY),
    "night": _make("night", 15000.0, 1.0e-4, **_NIGHT),
    "fog": _make("fog", 150.0, _beta(150.0) / FOG_IR_RATIO, **_FOG_DAY),
    "night-fog": _make("night-fog", 150.0, _beta(150.0) / FOG_IR_RATIO, **_FOG_NIGHT),
    "rain": _make("rain", 2000.0, _beta(2000.0), **_RAIN),
}


def get_weather(name: str, **overrides) -> Weather:
    """Preset by name, optionally with fields replaced (e.g. ``visibility_m=80``)."""
    if name not in PRESETS:
        raise TarmacError(f"unknown weather '{name}' (choose from {', '.join(PRESETS)})")
    w = PRESETS[name]
    if "visibility_m" in overrides:
        v = float(overrides["visibility_m"])
        if not v > 0:
            raise TarmacError(f"visibility must be positive, got {v}")
        ratio = w.beta_vis / w.beta_ir
        overrides.setdefault("beta_vis", _beta(v))
        overrides.setdefault("beta_ir", _beta(v) / ratio)
    if "sun_elevation_deg" in overrides and not 0 < float(overrides["sun_elevation_deg"]) <= 90:
        raise TarmacError(f"sun elevation must be within (0, 90] degrees, got {overrides['sun_elevation_deg']}")
    return replace(w, **overrides) if overrides else w
