"""Run the ``tarmac_fusion`` RTL (Verilator + cocotb) on IR / visible frame sequences.

:func:`run_fusion` simulates a sequence with per-frame settings and blanking; it is both the
``--backend rtl`` of ``tarmac fuse`` and the engine of ``tests/rtl/test_fusion.py``. The
testbench is :mod:`tarmac.sim.tb_fusion`.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.fusion import MODES, FusionSettings
from tarmac.sim.axis import pack_rgb, unpack_rgb
from tarmac.sim.runner import run_core

TB_MODULE = "tarmac.sim.tb_fusion"


def run_fusion(irs: Sequence[np.ndarray], viss: Sequence[np.ndarray], settings, *,
               max_w: int = 64, max_h: int = 48, gaps=None, heights=None, hold_out: int = 0,
               stalls=("none", "none", "none"), seed: int = 1, raw_ir=None, raw_vis=None,
               raw_settings: FusionSettings | None = None, raw_height: int = 0, raw_expect: int = 0,
               expect: int | None = None, timeout_cycles: int | None = None) -> dict:
    """Simulate frames through the core; returns frames as H×W×3 uint8 plus the TB's outputs.

    ``settings``: one :class:`FusionSettings` or one per frame. ``gaps``: blanking clocks before
    each frame (``-1``: back to back; default 64, above the statistics engine's latency).
    ``raw_ir`` / ``raw_vis``: ``(data, tuser, tlast)`` beats sent before the frames with
    ``raw_settings`` and ``raw_height`` (malformed input); ``raw_expect`` output beats are
    then received first, as ``raw_out``.
    """
    irs = [np.asarray(f, dtype=np.uint8) for f in irs]
    viss = [np.asarray(f, dtype=np.uint8) for f in viss]
    if not irs or len(irs) != len(viss):
        raise TarmacError(f"need as many IR as visible frames, at least one (got {len(irs)}, {len(viss)})")
    shapes = {f.shape for f in irs} | {f.shape[:2] for f in viss}
    if len(shapes) != 1:
        raise TarmacError(f"all frames must have one size for one simulation (got {sorted(shapes)})")
    h, w = irs[0].shape
    if w > max_w or h > max_h:
        raise TarmacError(f"frames are {w}x{h}, larger than the build's MAX_W x MAX_H {max_w}x{max_h}")
    per = list(settings) if isinstance(settings, (list, tuple)) else [settings] * len(irs)
    per = [s if isinstance(s, FusionSettings) else FusionSettings(**s) for s in per]
    n = len(irs)
    inputs = dict(
        ir=np.stack(irs).astype(np.int64),
        vis=np.stack([pack_rgb(v) for v in viss]),
        mode=np.array([MODES[s.mode] for s in per]), weight=np.array([s.weight for s in per]),
        k4=np.array([s.k4 for s in per]),
        height=np.array(heights if heights is not None else [h] * n),
        gap=np.array(gaps if gaps is not None else [64] * n),
        hold_out=int(hold_out),
        raw_ir=np.asarray(raw_ir if raw_ir is not None else np.zeros((0, 3)), dtype=np.int64),
        raw_vis=np.asarray(raw_vis if raw_vis is not None else np.zeros((0, 3)), dtype=np.int64),
        raw_cfg=np.array([MODES[(raw_settings or per[0]).mode], (raw_settings or per[0]).weight,
                          (raw_settings or per[0]).k4, raw_height or h]),
        raw_expect=int(raw_expect),
        expect=int(n if expect is None else expect),
        stall_ir=stalls[0], stall_vis=stalls[1], stall_out=stalls[2], seed=int(seed),
        timeout_cycles=int(timeout_cycles or 20 * (w * h + 200) + 2000),
    )
    res = run_core("fusion", {"MAX_W": max_w, "MAX_H": max_h}, TB_MODULE, inputs, seed=seed)
    res["rgb"] = [unpack_rgb(f) for f in np.asarray(res["frames"]).reshape(-1, h, w)]
    return res
