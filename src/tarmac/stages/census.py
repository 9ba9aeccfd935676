"""Stage entry point of the census stereo core (§2.8, §4.6, §5.6)."""

from __future__ import annotations

import numpy as np

#: ``left``, ``right``: a rectified pair, uint8 H×W grey (or RGB, converted to grey).
INPUTS = ("left", "right")
#: The fields of :class:`tarmac.models.census.StereoConfig`, with its defaults.
SETTINGS = {"disparities": 64, "window": (9, 7), "aggregation": "none", "box_radius": 2, "paths": 2,
            "p1": 4, "p2": 24, "uniqueness": 0, "lr_max": -1, "subpixel": True, "median": True}


def config(settings):
    from tarmac.models.census import StereoConfig  # noqa: PLC0415

    return StereoConfig(**settings)


def model(inputs, settings):
    """Golden model: disparity ×16 (uint16 H×W, 0 = invalid) aligned with the left image."""
    from tarmac.models.census import stereo_model  # noqa: PLC0415

    return stereo_model(inputs["left"], inputs["right"], config(settings)), {}


def rtl(inputs, settings):
    """tarmac_census under Verilator; ``info`` as :func:`tarmac.sim.census_rtl.run_census_rtl`."""
    from tarmac.sim.census_rtl import run_census_rtl  # noqa: PLC0415

    return run_census_rtl(inputs["left"], inputs["right"], config(settings))


def warm_up(inputs, settings):
    """Load the model's compiled kernels (a 32×32 pair)."""
    from tarmac.models.census import stereo_model  # noqa: PLC0415

    z = np.zeros((32, 32), np.uint8)
    cfg = dict(settings, disparities=16)
    stereo_model(z, z, config(cfg))
