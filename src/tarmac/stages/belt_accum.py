"""Stage entry point of the camera belt's accumulation core (docs/cores/belt_accum.md)."""

from __future__ import annotations

import numpy as np

#: ``grid``: the stored log-odds grid, ``meas``: this frame's measurement; H×W int8, same size.
INPUTS = ("grid", "meas")
SETTINGS = {"l_max": 127}


def _check(inputs, settings):
    g, m = np.asarray(inputs["grid"]), np.asarray(inputs["meas"])
    if g.shape != m.shape or g.ndim != 2 or g.dtype != np.int8 or m.dtype != np.int8:
        raise ValueError(f"belt_accum: grid and meas must be H x W int8 of one size, got {g.dtype} {g.shape}, "
                         f"{m.dtype} {m.shape}")
    if not 1 <= int(settings["l_max"]) <= 127:
        raise ValueError(f"belt_accum: l_max = {settings['l_max']} outside 1 … 127")
    return g, m


def model(inputs, settings):
    from tarmac.models.belt import accumulate  # noqa: PLC0415

    g, m = _check(inputs, settings)
    return accumulate(g, m, int(settings["l_max"])), {}


def rtl(inputs, settings):
    """tarmac_belt_accum under Verilator (one grid pair through the declarative testbench)."""
    from tarmac.sim.video_tb import In, VideoTB  # noqa: PLC0415

    g, m = _check(inputs, settings)
    tb = VideoTB("belt_accum", {}, inputs=[In("s_g_axis"), In("s_m_axis")], status=["err_sync"], clear="err_clear")
    tb.frame(np.ascontiguousarray(g).view(np.uint8), {"cfg_lmax": int(settings["l_max"])}, port="s_g_axis")
    tb.frame(np.ascontiguousarray(m).view(np.uint8), port="s_m_axis").expect(*g.shape)
    res = tb.run()
    if res.errors:
        raise RuntimeError(res.errors.splitlines()[0])
    return res.frames["m_axis"][0].astype(np.uint8).view(np.int8), {"err_sync": res.final["err_sync"]}
