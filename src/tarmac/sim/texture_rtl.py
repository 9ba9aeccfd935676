"""Run the ``tarmac_texture`` RTL (Verilator + cocotb) on the declarative video testbench
(:class:`tarmac.sim.video_tb.VideoTB`): RGB888 in with the frame size captured at each
start-of-frame handshake (scrambled after it), one class byte per pixel out. The stumps are
a build parameter (``STUMPS``): a model other than the built-in default is its own build;
a model reading shade or prominence (features 8, 9) builds with ``CLUSTER = 1``.
"""

from __future__ import annotations

import numpy as np

from tarmac.models import texture as tm
from tarmac.sim.video_tb import In, Out, Result, VideoTB


def settings(img: np.ndarray) -> dict[str, int]:
    h, w = np.shape(img)[:2]
    return {"cfg_width": int(w), "cfg_height": int(h)}


def params(max_w: int, max_h: int, model: tm.Model | None = None) -> dict:
    p = {"MAX_W": int(max_w), "MAX_H": int(max_h)}
    if model is not None:
        p["STUMPS"] = f"{64 * tm.MAX_STUMPS}'h{model.param():x}"
        if model.cluster:
            p["CLUSTER"] = 1
    return p


def texture_tb(max_w: int, max_h: int, model: tm.Model | None = None, *, scramble: bool = True) -> VideoTB:
    """A testbench of the core at ``MAX_W`` x ``MAX_H`` (``model`` None: the built-in stumps)."""
    return VideoTB("texture", params(max_w, max_h, model),
                   inputs=[In("s_axis", lanes=3, bits=8, cfg_scramble=scramble)],
                   outputs=[Out("m_axis", bits=8)], status=["err_frame"], pins={"err_clear": 0})


def run_frames(frames: list, max_w: int, max_h: int, model: tm.Model | None = None, *, stalls=None,
               seed: int = 1, scramble: bool = True) -> Result:
    """RGB frames through the core, one output frame each."""
    tb = texture_tb(max_w, max_h, model, scramble=scramble)
    for f in frames:
        tb.frame(f, settings(f)).expect(*f.shape[:2])
    return tb.run(stalls=stalls, seed=seed)


def classify_rtl(rgb: np.ndarray, model: tm.Model | None = None) -> np.ndarray:
    """One image through the RTL: the centred mask (uint8), as ``tarmac.models.texture.classify``."""
    h, w = rgb.shape[:2]
    res = run_frames([np.ascontiguousarray(rgb)], max(w, 4), max(h, 4), model, scramble=False)
    if res.errors:
        raise RuntimeError(f"tarmac_texture simulation: {res.errors}")
    st = res.frames["m_axis"][0].astype(np.uint8)
    out = np.zeros((h, w), np.uint8)
    r = tm.RADIUS
    if h > r and w > r:
        out[:h - r, :w - r] = st[r:, r:]
    return out
