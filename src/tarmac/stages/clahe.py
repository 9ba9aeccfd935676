"""Stage entry point of the CLAHE core (IR front-end: pre-histogram + CLAHE; §4.2.2)."""

from __future__ import annotations

#: ``frames``: a sequence of uint16 H×W thermal frames, run through one core from reset.
INPUTS = ("frames",)
#: ``clip``: cfg_clip (Q8.8, :func:`tarmac.models.clahe.clip_factor`); ``smooth``: 0..7;
#: ``flat_bins``: 0..2047 (0 = no flat-frame detection); ``tile``: tile size (power of two).
SETTINGS = {"clip": 8320, "smooth": 0, "flat_bins": 4, "tile": 256}


def _size(frames):
    return max(f.shape[1] for f in frames), max(f.shape[0] for f in frames)


def model(inputs, settings):
    """Golden model; returns (list of uint8 outputs, info with the sticky ``flags``)."""
    from tarmac.models.clahe import ClaheModel  # noqa: PLC0415

    frames = list(inputs["frames"])
    w, h = _size(frames)
    m = ClaheModel(settings["tile"], settings["tile"], w, h)
    outs = [m.frame(f, clip=settings["clip"], smooth=settings["smooth"], flat_bins=settings["flat_bins"])
            for f in frames]
    return outs, {"flags": m.flags}


def rtl(inputs, settings):
    """tarmac_clahe under Verilator; same outputs bit for bit, ``flags`` = status_err."""
    from tarmac.sim.clahe_rtl import run_clahe_rtl  # noqa: PLC0415

    frames = list(inputs["frames"])
    outs, info = run_clahe_rtl(frames, clip=settings["clip"], smooth=settings["smooth"],
                               flat_bins=settings["flat_bins"], tile=(settings["tile"],) * 2,
                               max_size=_size(frames))
    info["flags"] = info["status_err"]
    return outs, info


def warm_up(inputs, settings):
    """Compile the model's kernels on a tiny frame."""
    import numpy as np  # noqa: PLC0415

    from tarmac.models.clahe import ClaheModel  # noqa: PLC0415

    m = ClaheModel(2, 2, 2, 2)
    for _ in range(2):
        m.frame(np.zeros((2, 2), np.uint16), clip=256)
