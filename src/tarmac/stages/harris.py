"""Stage entry point of the Harris core (grey frame -> best points per tile; §4.7.3)."""

from __future__ import annotations

#: ``image``: uint8 H x W grey frame.
INPUTS = ("image",)
#: ``tile_log2`` (tile side 2^n), ``threshold`` (int32; None: keep every tile's point),
#: ``nms`` (3x3 non-maximum suppression), ``k`` (points per tile: 1 or a power of two).
SETTINGS = {"tile_log2": 7, "threshold": None, "nms": False, "k": 1}


def _thr(settings):
    from tarmac.models.harris import INT32_MIN  # noqa: PLC0415

    return INT32_MIN if settings["threshold"] is None else int(settings["threshold"])


def model(inputs, settings):
    """Golden model: ``TilePoints`` (bank contents) and the centred response in ``info``."""
    from tarmac.models import harris as hm  # noqa: PLC0415

    img = hm.check_image(inputs["image"])
    r = hm.response(img)
    w = img.shape[1]
    if settings["k"] > 1:
        tp = hm.tile_k_best(r, settings["tile_log2"], settings["k"], w, _thr(settings), settings["nms"])
    else:
        tp = hm.tile_best(r, settings["tile_log2"], w, _thr(settings), settings["nms"])
    return tp, {"response": r}


def rtl(inputs, settings):
    """tarmac_harris under Verilator: the bank read back after the frame, and the response."""
    from tarmac.sim.harris_rtl import corners_rtl  # noqa: PLC0415

    r, tp = corners_rtl(inputs["image"], settings["tile_log2"], _thr(settings), settings["nms"], settings["k"])
    return tp, {"response": r}
