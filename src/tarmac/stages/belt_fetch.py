"""Stage entry point of the camera belt's pixel fetcher / combiner core (docs/cores/belt_fetch.md)."""

from __future__ import annotations

import numpy as np

#: ``table``: (rows, cols, 2) uint32 source words; ``classified``: up to four (H, W) uint8
#: images of one size (0 ground, else obstacle), None for a missing camera.
INPUTS = ("table", "classified")
SETTINGS = {"l_occ": 14, "l_free": -6}


def _check(inputs, settings):
    """The model's own checks (TarmacError, which ``stages.run`` passes on) before a build."""
    from tarmac.models import belt as bm  # noqa: PLC0415

    t = bm.check_table(inputs["table"])
    occ, free = int(settings["l_occ"]), int(settings["l_free"])
    bm.check_log_odds(occ, free)
    words, en = bm.pack_classified(list(inputs["classified"]))
    return t, words, en, occ, free


def model(inputs, settings):
    from tarmac.models.belt import fetch_combine  # noqa: PLC0415

    return fetch_combine(inputs["table"], list(inputs["classified"]), int(settings["l_occ"]),
                         int(settings["l_free"])), {}


def rtl(inputs, settings):
    """tarmac_belt_fetch under Verilator: one image load and one table frame, the image store
    sized to the cameras (``PIX_N`` = H·W; one build per camera size, cached)."""
    from tarmac.sim.video_tb import In, VideoTB, unpack_lanes  # noqa: PLC0415

    t, words, en, occ, free = _check(inputs, settings)
    h, w = words.shape
    tb = VideoTB("belt_fetch", {"PIX_N": max(h * w, 2)},
                 inputs=[In("s_img_axis", lanes=4, bits=8), In("s_tab_axis", lanes=2, bits=32)],
                 status=["err_sof", "err_ovf"], clear="err_clear")
    tb.frame(unpack_lanes(words, 4, 8), {"cfg_img_h": h, "cfg_cam_en": en}, port="s_img_axis")
    tb.frame(t.astype(np.int64), {"cfg_grid_h": t.shape[0], "cfg_l_occ": occ, "cfg_l_free": free & 0x7F},
             port="s_tab_axis").expect(*t.shape[:2])
    res = tb.run()
    if res.errors:
        raise RuntimeError(res.errors.splitlines()[0])
    out = res.frames["m_axis"][0].astype(np.uint8).view(np.int8)
    return out, {"err_sof": res.final["err_sof"], "err_ovf": res.final["err_ovf"], "cycles": res.n_cycles}
