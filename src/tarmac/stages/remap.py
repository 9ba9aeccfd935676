"""Stage entry point of the remap core (distortion correction, rectification; §4.2.1)."""

from __future__ import annotations

import numpy as np

#: ``frame``: uint8 H×W (mono8) or H×W×3 (RGB888); ``table``: uint32 H×W coefficient words
#: (or a :class:`tarmac.models.remap.DecodedTable` of them: decoded once per sequence).
INPUTS = ("frame", "table")
#: ``n_lines``: the core's N_LINES (its reach); ``fill``: value of pixels with no source.
SETTINGS = {"n_lines": 256, "fill": 0}


def model(inputs, settings):
    """Golden model; ``info`` holds its flags (``reach_error``, ...)."""
    from tarmac.models.remap import remap_model  # noqa: PLC0415

    return remap_model(inputs["frame"], inputs["table"], n_lines=settings["n_lines"],
                       fill=settings["fill"], return_flags=True)


def rtl(inputs, settings):
    """tarmac_remap under Verilator; ``info`` as :func:`tarmac.sim.remap_rtl.run_remap_rtl`."""
    from tarmac.sim.remap_rtl import run_remap_rtl  # noqa: PLC0415

    table = inputs["table"]
    return run_remap_rtl(inputs["frame"], getattr(table, "words", table), n_lines=settings["n_lines"],
                         fill=settings["fill"])


def warm_up(inputs, settings):
    """Compile the model's kernel for this image kind (mono or RGB) on a 2×2 frame."""
    from tarmac.models.remap import pack_words, remap_model  # noqa: PLC0415

    tiny = np.zeros((2, 2) + np.shape(inputs["frame"])[2:], np.uint8)
    remap_model(tiny, pack_words([[0, 1], [0, 1]], 0, 0, 0))
