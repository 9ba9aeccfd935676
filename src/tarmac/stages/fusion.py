"""Stage entry point of the fusion core (IR + visible -> RGB888; §4.4)."""

from __future__ import annotations

#: ``irs``: list of uint8 H×W IR frames; ``viss``: list of uint8 H×W×3 RGB frames (aligned).
INPUTS = ("irs", "viss")
#: Per-sequence settings of every frame (:class:`tarmac.models.fusion.FusionSettings`);
#: ``stats_from`` as :func:`tarmac.models.fusion.fuse_sequence` (default: previous frame).
SETTINGS = {"mode": "max", "weight": 128, "k4": 6, "stats_from": None}


def _settings(settings):
    from tarmac.models.fusion import FusionSettings  # noqa: PLC0415

    return FusionSettings(settings["mode"], settings["weight"], settings["k4"])


def model(inputs, settings):
    """Golden model: the fused frames, in order (the inlay mode hands statistics on)."""
    from tarmac.models.fusion import fuse_sequence  # noqa: PLC0415

    out = fuse_sequence(inputs["irs"], inputs["viss"], _settings(settings), settings["stats_from"])
    return out, {}


def rtl(inputs, settings):
    """tarmac_fusion under Verilator (blanking above the statistics engine's latency)."""
    from tarmac.sim.fusion_rtl import OUT, run_fusion  # noqa: PLC0415

    irs = list(inputs["irs"])
    h, w = irs[0].shape
    res = run_fusion(irs, list(inputs["viss"]), _settings(settings), max_w=max(w, 1),
                     max_h=max(h, 1))
    return res.frames[OUT], {"status": res.final["status_err"], "cycles": res.cycles[OUT]}
