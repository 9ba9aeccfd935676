"""Run the ``tarmac_remap`` RTL (Verilator + cocotb) on frames and coefficient tables.

:func:`run_remap_rtl` is the ``--backend rtl`` of the remap commands: one image, one table,
one output frame. :func:`remap_tb` gives the declarative testbench of the core
(:class:`tarmac.sim.video_tb.VideoTB`: pixel input ``s_axis``, coefficient input ``s_coef``,
output ``m_axis``, ``status_err`` with ``err_clear``) on which the RTL tests script longer
runs (several frames back to back, size changes, malformed beat sequences).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.remap import check_frame_and_table
from tarmac.sim.axis import pack_rgb
from tarmac.sim.runner import SimulationFailed
from tarmac.sim.video_tb import In, Out, Result, VideoTB

CORE = "remap"
#: ``tarmac_remap`` reads ``cfg_*`` when the start of frame leaves its input slice, not at
#: the port's handshake (issue 7): until that is fixed the harness changes the settings only
#: once every earlier pixel has been taken, and 4 clocks later (cfg_when="idle").
CFG_WHEN, CFG_LEAD = "idle", 4


def fill_word(fill, channels: int) -> int:
    """``cfg_fill`` for an int (every channel) or per-channel values, as the model takes it."""
    vals = np.broadcast_to(np.asarray(fill, dtype=np.int64), (channels,)) if np.ndim(fill) == 0 \
        else np.asarray(fill, dtype=np.int64)
    if vals.shape != (channels,) or vals.min() < 0 or vals.max() > 255:
        raise TarmacError(f"fill must be an int 0..255 or {channels} such values, got {fill!r}")
    return int(sum(int(v) << (8 * c) for c, v in enumerate(vals)))


def to_words(frame: np.ndarray) -> np.ndarray:
    """mono8 H×W or RGB888 H×W×3 uint8 -> H×W int64 stream words."""
    f = np.asarray(frame)
    return pack_rgb(f) if f.ndim == 3 else f.astype(np.int64)


def settings(width: int, height: int, fill, channels: int) -> dict[str, int]:
    """The core's per-frame cfg pins for a frame of this size and fill."""
    return {"cfg_width": int(width), "cfg_height": int(height),
            "cfg_fill": fill_word(fill, channels)}


def remap_tb(params: dict[str, int], *, cfg_when: str = CFG_WHEN,
             cfg_lead: int = CFG_LEAD, cfg_scramble: bool = False) -> VideoTB:
    """The declarative testbench of one remap build (``channels`` from ``DATA_W``).

    Queue pixel frames with ``tb.frame(img, settings(w, h, fill, ch))`` (or raw beats with
    ``tb.beats``), tables with ``tb.frame(table, port="s_coef")``, outputs with
    ``tb.expect(h, w)``; frames come back as uint8 images (H×W or H×W×3).
    ``cfg_when="sof", cfg_lead=1`` (and ``cfg_scramble=True``) give the house rule's
    timing: each frame's settings one clock before its SOF is offered (and complemented
    right after its SOF handshake), see :class:`tarmac.sim.video_tb.In`.
    """
    channels = params["DATA_W"] // 8
    return VideoTB(CORE, params,
                   inputs=[In("s_axis", lanes=channels, bits=8, cfg_when=cfg_when,
                              cfg_lead=cfg_lead, cfg_scramble=cfg_scramble), In("s_coef")],
                   outputs=[Out("m_axis", lanes=channels, bits=8, dtype=np.uint8)],
                   status=["status_err"], clear="err_clear")


def default_timeout(tb: VideoTB, params: dict[str, int]) -> int:
    """40 clocks per pixel of the largest frame plus the line-buffer fill (30 % stalls on
    every stream fit easily)."""
    biggest = max(h * w for _, h, w in tb._exp["m_axis"])
    return 40 * biggest + 64 * params["N_LINES"] * params["MAX_W"] + 10_000


def run_tb(tb: VideoTB, params: dict[str, int], *,
           stalls: Sequence[str] = ("none", "none", "none"), seed: int = 0,
           timeout_cycles: int | None = None) -> Result:
    """Run a remap script with the default per-frame time limit."""
    return tb.run(stalls, seed, timeout_cycles=timeout_cycles or default_timeout(tb, params))


def parameters(channels: int, max_w: int, max_h: int, n_lines: int) -> dict[str, int]:
    """The core's parameters for a configuration (MAX_W rounded up to even, at least 4)."""
    mw = max(4, int(max_w) + (int(max_w) & 1))
    return {"DATA_W": 8 * channels, "MAX_W": mw, "MAX_H": max(1, int(max_h)), "N_LINES": int(n_lines)}


def run_remap_rtl(frame, table, *, n_lines: int = 256, max_w: int | None = None,
                  max_h: int | None = None, fill=0,
                  stalls: Sequence[str] = ("none", "none", "none"), seed: int = 0):
    """Remap one frame on the RTL; the ``--backend rtl`` of the remap commands.

    Parameters
    ----------
    frame : np.ndarray
        uint8 H×W (mono8, ``DATA_W = 8``) or H×W×3 (RGB888, ``DATA_W = 24``).
    table : np.ndarray
        uint32 H×W coefficient words (``tarmac.models.remap.encode_maps``).
    n_lines, max_w, max_h
        Core parameters; ``MAX_W``/``MAX_H`` default to the image size (``MAX_W`` rounded
        up to even). Each parameter set is built once and cached.
    fill
        ``cfg_fill``: an int for every channel, or three values for RGB.
    stalls
        Stall kinds on (pixel input, coefficient input, output).

    Returns
    -------
    out : np.ndarray
        Same shape and dtype as ``frame``.
    info : dict
        ``status_err`` (after the frame), ``reach_error`` (its bit 3, as the model's flag),
        ``cycles`` (first, last output beat), ``n_cycles``,
        ``wall_s``, ``parameters``.

    Raises
    ------
    TarmacError
        Bad image or table (shape, dtype, size beyond the parameters), or a protocol
        violation seen by the stream monitors.
    """
    try:
        f, t, channels = check_frame_and_table(frame, table)
    except ValueError as exc:
        raise TarmacError(f"RTL backend: {exc}") from None
    h, w = f.shape[:2]
    if w > 2047:
        raise TarmacError(f"image width {w} exceeds the core's 2047-column reach")
    params = parameters(channels, max_w if max_w is not None else w,
                        max_h if max_h is not None else h, n_lines)
    if w > params["MAX_W"] or h > params["MAX_H"]:
        raise TarmacError(f"image {w}x{h} is larger than MAX_W x MAX_H = "
                          f"{params['MAX_W']}x{params['MAX_H']}")
    if n_lines < 8 or n_lines > 512 or n_lines & (n_lines - 1):
        raise TarmacError(f"n_lines must be a power of two within 8..512, got {n_lines}")
    tb = remap_tb(params).frame(f, settings(w, h, fill, channels)).frame(t, port="s_coef")
    res = run_tb(tb.expect(h, w), params, stalls=stalls, seed=seed)
    if res.errors:
        raise SimulationFailed(f"RTL stream protocol errors:\n{res.errors}")
    status = int(res.status["status_err"][0])
    info = {
        "status_err": status,
        "reach_error": bool(status & 8),  # as the model's flag of the same name
        "cycles": tuple(int(c) for c in res.cycles["m_axis"][0]),
        "n_cycles": res.n_cycles,
        "wall_s": res.wall_s,
        "parameters": params,
    }
    return res.frames["m_axis"][0], info
