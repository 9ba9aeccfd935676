"""Drive ``tarmac_sart_top`` (Verilator + cocotb) with frame pairs, tables and register writes.

:func:`sart_tb` is the declarative testbench of the top (:class:`tarmac.sim.video_tb.VideoTB`):
the IR camera ``s_ir_axis`` (16-bit) carries each frame's register words, written through the
AXI4-Lite port ``s_axil`` while the camera is idle before that frame's start of frame; the
visible camera ``s_vis_axis`` (RGB888), the two table streams ``s_ir_coef`` / ``s_vis_coef``,
the active search requests ``s_req_axis`` and results ``m_res_axis``, the display ``m_axis``, the points ``m_pts_axis`` and the display's Sobel contours ``m_cnt_axis``; the previous bird's-eye grid ``s_prev_axis``, the current one ``m_fb_axis`` and the obstacle map ``m_obs_axis``. :func:`queue_frames` adds frames with
the expectations the model pipeline (:class:`tarmac.models.sart.SartModel`) gives.
"""

from __future__ import annotations

import numpy as np

from tarmac.models.sart import SartModel, SartSettings
from tarmac.sart.regs import axil_name
from tarmac.sim.video_tb import In, Out, VideoTB

CORE = "sart"
IR, VIS, IRC, VISC, OUT, PTS = "s_ir_axis", "s_vis_axis", "s_ir_coef", "s_vis_coef", "m_axis", "m_pts_axis"
CNT, REQ, RES = "m_cnt_axis", "s_req_axis", "m_res_axis"
PREV, FB, OBS = "s_prev_axis", "m_fb_axis", "m_obs_axis"
#: Clocks with the IR camera idle before each frame, in which its register writes complete
#: (six AXI4-Lite writes of at most 5 clocks each in cocotbext-axi's master).
LEAD = 64
#: Registers sampled after each display frame and at the end.
STATUS = ["status_err", axil_name("STATUS"), axil_name("FRAMES"), axil_name("POINTS")]


def sart_tb(config: str | dict = "small", lead: int = LEAD) -> VideoTB:
    return VideoTB(CORE, config,
                   inputs=[In(IR, bits=16, cfg_lead=lead), In(VIS, lanes=3), In(IRC), In(VISC),
                           In(REQ, bits=32, video=False), In(PREV)],
                   outputs=[Out(OUT, lanes=3, dtype=np.uint8), Out(PTS), Out(CNT, dtype=np.uint8),
                            Out(RES, bits=32), Out(FB, dtype=np.uint8), Out(OBS, dtype=np.uint8)],
                   status=STATUS, axil="s_axil")


def to_model_params(tb: VideoTB) -> dict:
    return {k: int(v) for k, v in tb.parameters.items()}


def queue_frames(tb: VideoTB, model: SartModel, irs, viss, settings=None, requests=None, prevs=None) -> list:
    """Queue frame pairs (and a table pair per frame) with the model's expectations.

    An IPM frame (``SartSettings.ipm``) also streams its previous grid on ``s_prev_axis``
    (``prevs[k]`` if given, else the model's: the last IPM frame's grid, as the frame buffer
    would hold it) and expects its grid on ``m_fb_axis`` and its obstacle map on ``m_obs_axis``.

    ``requests``: one active search request set per frame (all frames: the sets go out back
    to back on ``s_req_axis``, each taken before its frame reaches the search core), or None.

    Returns the model's :class:`~tarmac.models.sart.SartFrame` list (display, points, ...).
    """
    out = []
    per = list(settings) if isinstance(settings, (list, tuple)) else [settings or SartSettings()] * len(irs)
    from tarmac.models.active_search import request_beats  # noqa: PLC0415

    sets = list(requests) if requests is not None else [None] * len(irs)
    prevs = list(prevs) if prevs is not None else [None] * len(irs)
    for ir, vis, s, reqs, prev in zip(irs, viss, per, sets, prevs):
        h, w = ir.shape
        f = model.frame(ir, vis, s, reqs, prev)
        if reqs:
            tb.beats(request_beats(reqs), port=REQ)
            tb.expect_beats(len(f.results), port=RES)
        tb.frame(ir, s.registers(w, h), port=IR)
        tb.frame(vis, port=VIS)
        tb.frame(model.ir_table, port=IRC)
        tb.frame(model.vis_table, port=VISC)
        tb.expect(h, w, port=OUT)
        tb.expect_beats(len(f.points), port=PTS)
        tb.expect(h, w, port=CNT)
        if s.ipm:
            tb.frame(f.prev, port=PREV)
            tb.expect(h, w, port=FB)
            tb.expect(h, w, port=OBS)
        out.append(f)
    return out
