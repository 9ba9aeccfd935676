"""Stage entry point of the Sobel core (RGB888 -> contour byte beside RGB; §4.8)."""

from __future__ import annotations

#: ``rgb``: uint8 H x W x 3 (R, G, B) or H x W grey.
INPUTS = ("rgb",)
#: ``threshold``: 0 = magnitude, 1 ... 255 = binary contours.
SETTINGS = {"threshold": 0}


def model(inputs, settings):
    """Golden model: the centred 32-bit words (contour << 24 | B << 16 | G << 8 | R)."""
    from tarmac.models.sobel import sobel_words  # noqa: PLC0415

    return sobel_words(inputs["rgb"], settings["threshold"]), {}


def rtl(inputs, settings):
    """tarmac_sobel under Verilator, same words."""
    from tarmac.sim.sobel_rtl import contours_rtl  # noqa: PLC0415

    return contours_rtl(inputs["rgb"], settings["threshold"]), {}
