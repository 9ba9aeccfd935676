"""Stage entry point of the warp core (homography, bird's-eye view; §4.3, eq. 2.24)."""

from __future__ import annotations

import numpy as np

#: ``frame``: uint8 H×W (mono8) or H×W×3 (RGB888); ``homography``: 3×3 source → output
#: (``cv2.warpPerspective``'s meaning) or a ``tarmac.models.warp.WarpCoefficients``.
INPUTS = ("frame", "homography")
#: ``size``: output (W, H) or None for the input's; ``n_lines``: the cache; ``fill``.
SETTINGS = {"size": None, "n_lines": 256, "fill": 0}


def model(inputs, settings):
    """Golden model; ``info`` holds the remap back end's flags (``reach_error``, ...)."""
    from tarmac.models.warp import warp_model  # noqa: PLC0415

    return warp_model(inputs["frame"], inputs["homography"], size=settings["size"],
                      n_lines=settings["n_lines"], fill=settings["fill"], return_flags=True)


def rtl(inputs, settings):
    """tarmac_warp under Verilator; ``info`` as :func:`tarmac.sim.warp_rtl.run_warp_rtl`."""
    from tarmac.sim.warp_rtl import run_warp_rtl  # noqa: PLC0415

    return run_warp_rtl(inputs["frame"], inputs["homography"], size=settings["size"],
                        n_lines=settings["n_lines"], fill=settings["fill"])


def warm_up(inputs, settings):
    """Compile the model's kernels for this image kind on a 4×4 frame."""
    from tarmac.models.warp import warp_model  # noqa: PLC0415

    warp_model(np.zeros((4, 4) + np.shape(inputs["frame"])[2:], np.uint8), np.eye(3))
