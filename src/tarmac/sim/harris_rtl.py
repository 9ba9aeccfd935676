"""Run the ``tarmac_harris`` RTL (Verilator + cocotb): the ``--backend rtl`` of ``tarmac
corners`` and the driver of its tests. Testbench: :mod:`tarmac.sim.tb_windowed`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from tarmac.models import harris as hm
from tarmac.sim.runner import run_sim

TOPLEVEL = "tarmac_harris"
TB_MODULE = "tarmac.sim.tb_windowed"


def sources() -> list:
    """RTL files of the core, dependencies first (from rtl/harris/tarmac_harris.core)."""
    from tarmac.sim.runner import core_sources  # noqa: PLC0415

    return core_sources("harris")


def parameters(max_w: int, max_h: int, tile_log2: int = hm.TILE_LOG2, k_num: int = hm.K_NUM,
               k_shift: int = hm.K_SHIFT, nms: int = 0, k_best: int = 1) -> dict[str, int]:
    return {"MAX_W": max_w, "MAX_H": max_h, "TILE_LOG2": tile_log2, "K_NUM": k_num, "K_SHIFT": k_shift,
            "NMS": nms, "K_BEST": k_best}


def coord_bits(max_w: int, max_h: int) -> tuple[int, int]:
    return int(max_w).bit_length(), int(max_h).bit_length()  # $clog2(MAX + 1)


def n_tiles(params: dict[str, int]) -> int:
    t = 1 << params["TILE_LOG2"]
    return hm.tiles_x_of(params["MAX_W"], params["TILE_LOG2"]) * max(1, -(-(params["MAX_H"] - 2) // t)) \
        * params.get("K_BEST", 1)


def decode_entry(word: int, params: dict[str, int]) -> tuple[bool, int, int, int]:
    """Bank word -> (valid, response, x, y)."""
    xw, yw = coord_bits(params["MAX_W"], params["MAX_H"])
    y = word & ((1 << yw) - 1)
    x = (word >> yw) & ((1 << xw) - 1)
    r = (word >> (xw + yw)) & 0xFFFFFFFF
    r = r - (1 << 32) if r >= 1 << 31 else r
    return bool((word >> (xw + yw + 32)) & 1), r, x, y


def frame_beats(frame: np.ndarray) -> np.ndarray:
    """A well-formed frame as N x 3 beats (pixel, tuser, tlast)."""
    h, w = frame.shape
    k = np.arange(h * w)
    return np.stack([frame.ravel().astype(np.int64), (k == 0), (k % w == w - 1)], axis=1).astype(np.int64)


@dataclass
class HarrisRun:
    beats: list = field(default_factory=list)
    settings: list = field(default_factory=list)
    n_out: int = 0

    def frame(self, img: np.ndarray, threshold: int = hm.INT32_MIN) -> "HarrisRun":
        img = np.asarray(img, np.uint8)
        self.beats.append(frame_beats(img))
        self.settings.append((img.shape[1], img.shape[0], threshold))
        self.n_out += img.size
        return self

    def raw(self, beats: np.ndarray, n_out: int, settings: list | None = None) -> "HarrisRun":
        """Beats as given (malformed); ``n_out`` output beats they make; settings per tuser."""
        self.beats.append(np.asarray(beats, np.int64).reshape(-1, 3))
        self.settings.extend(settings or [])
        self.n_out += n_out
        return self


def run(script: HarrisRun, params: dict[str, int], *, src_stall="none", snk_stall="none", seed=1,
        scramble=False, read_tiles=True, frame_len=0, timeout_s=1800) -> dict:
    tiles = list(range(n_tiles(params))) if read_tiles else []
    res = run_sim(TOPLEVEL, sources(), params, TB_MODULE, {
        "beats": np.concatenate(script.beats), "setting_names": "cfg_width,cfg_height,cfg_threshold",
        "settings": np.array(script.settings, np.int64).reshape(-1, 3),
        "n_out": script.n_out, "frame_len": frame_len, "tiles": np.array(tiles, np.int64),
        "src_stall": src_stall, "snk_stall": snk_stall, "seed": seed, "scramble": int(scramble),
    }, timeout_s=timeout_s)
    out = res["out"].reshape(-1, 3)
    word = out[:, 0] & 0xFFFFFFFF
    res["response"] = np.where(word >= 1 << 31, word - (1 << 32), word)
    return res


def expected_points(img: np.ndarray, params: dict[str, int], threshold: int = hm.INT32_MIN) -> hm.TilePoints:
    r = hm.response(img, params["K_NUM"], params["K_SHIFT"])
    if params.get("K_BEST", 1) > 1:
        return hm.tile_k_best(r, params["TILE_LOG2"], params["K_BEST"], params["MAX_W"], threshold,
                              bool(params["NMS"]))
    return hm.tile_best(r, params["TILE_LOG2"], params["MAX_W"], threshold, bool(params["NMS"]))


def bank_mismatches(res: dict, params: dict, expected: list[hm.TilePoints]) -> list[str]:
    """Check every bank read: frame f's reads show the f-th published frame, exactly.

    Returns messages (empty when all agree). Reads of frame 0 (nothing published) and of
    tiles outside the published grid are not checked.
    """
    bad = []
    for fr, addr, word in res["reads"]:
        if fr == 0:
            continue
        want = expected[fr - 1]
        if addr not in set(want.in_frame().tolist()):
            continue
        v, r, x, y = decode_entry(int(word), params)
        w = (bool(want.valid[addr]), int(want.response[addr]), int(want.x[addr]), int(want.y[addr]))
        if (v, r, x, y) != w:
            bad.append(f"published frame {fr}, tile {addr}: rtl (valid, R, x, y) = {(v, r, x, y)}, model {w}")
            if len(bad) >= 10:
                break
    return bad


def corners_rtl(img: np.ndarray, tile_log2: int, threshold: int = hm.INT32_MIN,
                nms: bool = False, k: int = 1) -> tuple[np.ndarray, hm.TilePoints]:
    """One image through the RTL: (centred response, tile points read from the bank)."""
    h, w = img.shape
    params = parameters(max(w, 8), max(h, 8), tile_log2, nms=int(nms), k_best=k)
    res = run(HarrisRun().frame(img, threshold), params)
    stream = res["response"].reshape(h, w)
    centred = np.zeros((h, w), np.int32)
    centred[:h - 2, :w - 2] = stream[2:, 2:]
    tp = expected_points(img, params, threshold)   # its shapes and grid; entries replaced below
    got = {}
    for fr, addr, word in res["reads"]:
        if fr == 1:
            got[int(addr)] = decode_entry(int(word), params)
    for t in tp.in_frame():
        v, r, x, y = got[int(t)]
        tp.valid[t], tp.response[t], tp.x[t], tp.y[t] = v, r, x, y
    return centred, tp
