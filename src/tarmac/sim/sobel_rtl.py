"""Run the ``tarmac_sobel`` RTL (Verilator + cocotb): ``tarmac contours --backend rtl`` and
its tests. Testbench: :mod:`tarmac.sim.tb_windowed`.
"""

from __future__ import annotations

import numpy as np

from tarmac.sim.axis import pack_rgb
from tarmac.sim.harris_rtl import frame_beats
from tarmac.sim.runner import run_sim

TOPLEVEL = "tarmac_sobel"
TB_MODULE = "tarmac.sim.tb_windowed"


def sources() -> list:
    """RTL files of the core, dependencies first (from rtl/sobel/tarmac_sobel.core)."""
    from tarmac.sim.runner import core_sources  # noqa: PLC0415

    return core_sources("sobel")


def as_rgb(img: np.ndarray) -> np.ndarray:
    img = np.asarray(img, np.uint8)
    return np.repeat(img[..., None], 3, axis=2) if img.ndim == 2 else img


def run(frames: list, thresholds: list, max_w: int, max_h: int, *, beats=None, settings=None, n_out=None,
        src_stall="none", snk_stall="none", seed=1, scramble=False, frame_len=0, timeout_s=1800) -> dict:
    """Frames (H x W x 3 RGB or H x W grey) through the core; or raw ``beats`` with ``settings``."""
    if beats is None:
        beats = np.concatenate([frame_beats(pack_rgb(as_rgb(f))) for f in frames])
        settings = [(f.shape[1], f.shape[0], t) for f, t in zip(frames, thresholds)]
        n_out = sum(f.shape[0] * f.shape[1] for f in frames)
    res = run_sim(TOPLEVEL, sources(), {"MAX_W": max_w, "MAX_H": max_h}, TB_MODULE, {
        "beats": np.asarray(beats, np.int64), "setting_names": "cfg_width,cfg_height,cfg_threshold",
        "settings": np.array(settings, np.int64).reshape(-1, 3), "n_out": n_out, "frame_len": frame_len,
        "tiles": np.zeros(0, np.int64), "src_stall": src_stall, "snk_stall": snk_stall, "seed": seed,
        "scramble": int(scramble)}, timeout_s=timeout_s)
    res["words"] = res["out"].reshape(-1, 3)[:, 0]
    return res


def contours_rtl(rgb: np.ndarray, threshold: int) -> np.ndarray:
    """One image through the RTL: the centred packed words (uint32), as ``sobel_words``."""
    rgb = as_rgb(rgb)
    h, w = rgb.shape[:2]
    res = run([rgb], [threshold], max(w, 4), max(h, 4))
    stream = res["words"].reshape(h, w)
    out = np.zeros((h, w), np.uint32)
    out[:h - 1, :w - 1] = stream[1:, 1:]
    # the last row and column leave no word in the stream; their contour byte is 0 (border)
    # and their RGB is the input's
    p = rgb.astype(np.uint32)
    rgbw = (p[..., 2] << 16) | (p[..., 1] << 8) | p[..., 0]
    out[h - 1, :] = rgbw[h - 1, :]
    out[:, w - 1] = rgbw[:, w - 1]
    return out
