"""Run the ``tarmac_census`` RTL (Verilator + cocotb) on stereo pairs.

The core runs on the declarative video testbench (:class:`tarmac.sim.video_tb.VideoTB`):
the left port ``s_axis_l`` carries each frame's settings (the core captures them at the
joint start-of-frame handshake, when both inputs' first beats are taken), the right port
``s_axis_r`` the matching frames, ``m_axis`` the disparity ×16 stream. :func:`census_tb`
and :func:`add_pair` build scripts for the RTL tests; :func:`run_census_rtl` is the
``--backend rtl`` of ``tarmac stereo`` (``tarmac.stages.run("census", ..., backend="rtl")``).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.census import StereoConfig, check_pair, from_stream
from tarmac.sim.runner import SimulationFailed
from tarmac.sim.video_tb import In, Out, VideoTB

L, R, OUT = "s_axis_l", "s_axis_r", "m_axis"


def rtl_supports(cfg: StereoConfig) -> str | None:
    """Why the RTL cannot run ``cfg`` (None when it can)."""
    if cfg.aggregation == "box" or (cfg.aggregation == "sgm" and cfg.paths != 1):
        what = "box" if cfg.aggregation == "box" else f"sgm with {cfg.paths} paths"
        return f"aggregation {what} is in the model only; the RTL core has none or sgm with 1 path"
    return None


def parameters(cfg: StereoConfig, max_w: int, max_h: int) -> dict[str, int]:
    return {"MAX_W": max(16, int(max_w)), "MAX_H": max(1, int(max_h)), "D": cfg.disparities,
            "WIN_W": cfg.window[0], "WIN_H": cfg.window[1], "MEDIAN": int(cfg.median),
            "AGG": int(cfg.aggregation == "sgm"), "LR": int(cfg.lr_max >= 0)}


def settings(width: int, height: int, uniqueness: int = 0, subpixel: bool = True,
             p1: int = 4, p2: int = 24, lr_max: int = 0) -> dict[str, int]:
    """The ``cfg_*`` pins of one frame (``width``/``height``: the framing the core checks;
    ``lr_max``: the left-right limit of a build with ``LR = 1``, -1 (no check) drives 0)."""
    return {"cfg_width": int(width), "cfg_height": int(height),
            "cfg_uniqueness": int(uniqueness), "cfg_subpixel": int(bool(subpixel)),
            "cfg_p1": int(p1), "cfg_p2": int(p2), "cfg_lr_max": max(0, int(lr_max))}


def census_tb(params: dict[str, int], *, scramble: bool = False, lead: int = 1,
              status_after: str = "each") -> VideoTB:
    """A testbench of one build: settings on the left port, written ``lead`` clocks before
    each start of frame; with ``scramble`` the pins are complemented after each SOF
    handshake (the core must use what it captured). ``status_err`` is sampled and cleared
    after each output frame (``status_after="last"``: only after the last)."""
    return VideoTB("census", params,
                   inputs=[In(L, cfg_lead=int(lead), cfg_scramble=scramble), In(R)],
                   outputs=[Out(OUT, bits=16)],
                   status=["status_err"], clear="err_clear", status_after=status_after)


def add_pair(tb: VideoTB, left: np.ndarray, right: np.ndarray, uniqueness: int = 0,
             subpixel: bool = True, p1: int = 4, p2: int = 24, lr_max: int = 0) -> VideoTB:
    """Queue one well-formed pair with its settings and expect its H×W disparity frame."""
    h, w = np.shape(left)
    tb.frame(left, settings(w, h, uniqueness, subpixel, p1, p2, lr_max), port=L)
    tb.frame(right, port=R)
    return tb.expect(h, w, port=OUT)


def run_census_rtl(left, right, cfg: StereoConfig, *, stalls: Sequence[str] = ("none", "none", "none"),
                   seed: int = 0):
    """Disparity x16 of one rectified pair on the RTL, aligned like :func:`stereo_model`.

    Returns ``(d16, info)``; ``info`` has ``frame`` (the streamed frame as it left the
    core), ``cycles`` (first and last output beat), ``n_cycles``, ``status_err``,
    ``wall_s``, ``parameters``.
    """
    why = rtl_supports(cfg)
    if why:
        raise TarmacError(why)
    try:
        lg, rg = check_pair(left, right)
    except ValueError as exc:
        raise TarmacError(str(exc)) from None
    h, w = lg.shape
    if w < 16 or w > 4096 or h > 4096:
        raise TarmacError(f"image {w}x{h}: the RTL core takes widths 16 … 4096 and heights up to 4096")
    params = parameters(cfg, w, h)
    tb = add_pair(census_tb(params), lg, rg, cfg.uniqueness, cfg.subpixel, cfg.p1, cfg.p2, cfg.lr_max)
    res = tb.run(stalls=list(stalls), seed=seed)
    if res.errors:
        raise SimulationFailed(f"RTL stream protocol errors:\n{res.errors}")
    frame = res.frames[OUT][0].astype(np.uint16)
    info = {"frame": frame, "cycles": tuple(int(c) for c in res.cycles[OUT][0]),
            "n_cycles": res.n_cycles, "status_err": int(res.status["status_err"][0]),
            "wall_s": res.wall_s, "parameters": params}
    return from_stream(frame, cfg), info
