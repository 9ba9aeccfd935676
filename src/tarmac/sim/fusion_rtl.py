"""Run the ``tarmac_fusion`` RTL (Verilator + cocotb) on IR / visible frame sequences.

:func:`run_fusion` puts a sequence through the declarative video testbench
(:class:`tarmac.sim.video_tb.VideoTB`): the IR port carries each frame's settings (written
``lead`` clocks before its start of frame: the vertical blanking), the visible port the
matching frames. It is both the ``--backend rtl`` of ``tarmac fuse`` and the engine of
``tests/rtl/test_fusion.py``.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.fusion import MODES, FusionSettings
from tarmac.sim.video_tb import In, Out, Result, VideoTB

IR, VIS, OUT = "s_ir_axis", "s_vis_axis", "m_axis"


def _cfg(s: FusionSettings, height: int) -> dict[str, int]:
    return {"cfg_mode": MODES[s.mode], "cfg_weight": int(s.weight), "cfg_k4": int(s.k4),
            "cfg_height": int(height)}


def fusion_tb(max_w: int, max_h: int, lead: int = 64, scramble: bool = True) -> VideoTB:
    """A testbench of the core at ``MAX_W`` x ``MAX_H``: settings on the IR port, ``lead``
    clocks of blanking before each frame, settings pins scrambled after each SOF handshake."""
    return VideoTB("fusion", {"MAX_W": int(max_w), "MAX_H": int(max_h)},
                   inputs=[In(IR, cfg_lead=int(lead), cfg_scramble=scramble), In(VIS, lanes=3)],
                   outputs=[Out(OUT, lanes=3, dtype=np.uint8)],
                   status=["status_err"], clear=None)


def run_fusion(irs: Sequence[np.ndarray], viss: Sequence[np.ndarray], settings, *,
               max_w: int = 64, max_h: int = 48, lead: int = 64, heights=None,
               stalls=("none", "none", "none"), seed: int = 1, raw_ir=None, raw_vis=None,
               raw_settings: FusionSettings | None = None, raw_height: int = 0,
               raw_expect: int = 0, scramble: bool = True) -> Result:
    """Simulate frames through the core; ``frames[OUT]`` of the result are H×W×3 uint8.

    ``settings``: one :class:`FusionSettings` or one per frame. ``lead``: blanking (clocks
    with the IR input idle before each start of frame; 0: back to back). ``raw_ir`` /
    ``raw_vis``: ``(data, tuser, tlast)`` beats sent before the frames with ``raw_settings``
    and ``raw_height`` (malformed input); ``raw_expect`` output beats then come first.
    """
    irs = [np.asarray(f, dtype=np.uint8) for f in irs]
    viss = [np.asarray(f, dtype=np.uint8) for f in viss]
    if not irs or len(irs) != len(viss):
        raise TarmacError(f"need as many IR as visible frames, at least one (got {len(irs)}, {len(viss)})")
    for ir, vis in zip(irs, viss):
        if vis.shape[:2] != ir.shape or ir.shape[1] > max_w or ir.shape[0] > max_h:
            raise TarmacError(f"frame pair {ir.shape}/{vis.shape} does not fit the build {max_w}x{max_h}")
    per = list(settings) if isinstance(settings, (list, tuple)) else [settings] * len(irs)
    heights = list(heights) if heights is not None else [f.shape[0] for f in irs]
    tb = fusion_tb(max_w, max_h, lead, scramble)
    if raw_ir is not None or raw_vis is not None:
        tb.beats(raw_ir, _cfg(raw_settings or per[0], raw_height or heights[0]), port=IR)
        tb.beats(raw_vis, port=VIS)
        tb.expect_beats(int(raw_expect), port=OUT)
    for ir, vis, s, h in zip(irs, viss, per, heights):
        tb.frame(ir, _cfg(s, h), port=IR)
        tb.frame(vis, port=VIS)
        tb.expect(*ir.shape, port=OUT)
    return tb.run(stalls=list(stalls), seed=seed)
