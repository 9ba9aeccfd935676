"""Run the ``tarmac_harris`` RTL (Verilator + cocotb): the ``--backend rtl`` of ``tarmac
corners`` and the driver of its tests.

Everything goes through the declarative video testbench (:class:`tarmac.sim.video_tb.VideoTB`):
the grey stream in with its per-frame settings (scrambled right after each start-of-frame
handshake), the response stream out, and the result banks read through the core's side
port one tile per clock for the whole run (:class:`~tarmac.sim.video_tb.Reader`, tagged with
``rd_frame``, the number of the frame published at that read).
"""

from __future__ import annotations

import numpy as np

from tarmac.models import brief as bm
from tarmac.models import harris as hm
from tarmac.models.window import delay_to_stream
from tarmac.sim.video_tb import In, Out, Reader, Result, VideoTB

STATUS = ("res_frame", "res_tiles_x", "res_tiles_y", "err_frame")


def parameters(max_w: int, max_h: int, tile_log2: int = hm.TILE_LOG2, k_num: int = hm.K_NUM,
               k_shift: int = hm.K_SHIFT, nms: int = 0, k_best: int = 1, brief: int = 0) -> dict[str, int]:
    p = {"MAX_W": max_w, "MAX_H": max_h, "TILE_LOG2": tile_log2, "K_NUM": k_num, "K_SHIFT": k_shift,
         "NMS": nms, "K_BEST": k_best}
    if brief:
        p["BRIEF"] = brief
    return p


def coord_bits(max_w: int, max_h: int) -> tuple[int, int]:
    return int(max_w).bit_length(), int(max_h).bit_length()  # $clog2(MAX + 1)


def n_tiles(params: dict[str, int]) -> int:
    """Bank entries of one bank: tiles of the index times the slots per tile."""
    t = 1 << params["TILE_LOG2"]
    return hm.tiles_x_of(params["MAX_W"], params["TILE_LOG2"]) * max(1, -(-(params["MAX_H"] - 2) // t)) \
        * params.get("K_BEST", 1)


def entry_bits(params: dict[str, int]) -> int:
    """Bits of a bank entry {valid, R, x, y} (the descriptor, with BRIEF, above them)."""
    xw, yw = coord_bits(params["MAX_W"], params["MAX_H"])
    return 1 + 32 + xw + yw


def decode_desc(word: int, params: dict[str, int]) -> int:
    """Bank word -> the BRIEF descriptor (bit i = pair i; 0 without BRIEF)."""
    return int(word) >> entry_bits(params)


def model_descriptors(img: np.ndarray, tp: hm.TilePoints, n_bits: int) -> np.ndarray:
    """The model's descriptor of every entry's point as integers (bit i = pair i), object array."""
    desc, ok = bm.describe(img, tp.x, tp.y, n_bits)
    return np.array([int.from_bytes(bytes(d), "little") if o else 0 for d, o in zip(desc, ok)],
                    dtype=object)


def decode_entry(word: int, params: dict[str, int]) -> tuple[bool, int, int, int]:
    """Bank word -> (valid, response, x, y)."""
    xw, yw = coord_bits(params["MAX_W"], params["MAX_H"])
    y = word & ((1 << yw) - 1)
    x = (word >> yw) & ((1 << xw) - 1)
    r = (word >> (xw + yw)) & 0xFFFFFFFF
    r = r - (1 << 32) if r >= 1 << 31 else r
    return bool((word >> (xw + yw + 32)) & 1), r, x, y


def settings(img: np.ndarray, threshold: int = hm.INT32_MIN) -> dict[str, int]:
    """The per-frame settings of a frame (the threshold as the pins' 32-bit pattern)."""
    h, w = np.shape(img)[:2]
    return {"cfg_width": int(w), "cfg_height": int(h), "cfg_threshold": int(threshold) & 0xFFFFFFFF}


def harris_tb(params: dict[str, int], *, scramble: bool = True, read_banks: bool = True,
              build_args: tuple[str, ...] = ()) -> VideoTB:
    """A testbench of the core: settings scrambled after each SOF handshake (``scramble``),
    the banks read every clock (``read_banks``), status pins sampled after each frame;
    ``build_args``: extra Verilator arguments (the fast path's defines)."""
    readers = [Reader(range(n_tiles(params)), tag="rd_frame")] if read_banks else []
    return VideoTB("harris", params, inputs=[In("s_axis", cfg_scramble=scramble)],
                   outputs=[Out("m_axis", bits=32)], status=list(STATUS),
                   pins={"err_clear": 0}, readers=readers, build_args=build_args)


def run(tb: VideoTB, params: dict[str, int], stalls=None, seed: int = 1) -> Result:
    """Simulate; after the last beat the banks are read three more rounds (the last frame's
    results land a few clocks after its last response beat)."""
    return tb.run(stalls=stalls, seed=seed, settle=3 * n_tiles(params) + 40)


def stream_words(img: np.ndarray, params: dict[str, int]) -> np.ndarray:
    """The response stream of a frame as the core emits it (32-bit words, unsigned)."""
    r = hm.response(img, params["K_NUM"], params["K_SHIFT"])
    return delay_to_stream(r.astype(np.int64), hm.RADIUS) & 0xFFFFFFFF


def expected_points(img: np.ndarray, params: dict[str, int], threshold: int = hm.INT32_MIN) -> hm.TilePoints:
    r = hm.response(img, params["K_NUM"], params["K_SHIFT"])
    if params.get("K_BEST", 1) > 1:
        return hm.tile_k_best(r, params["TILE_LOG2"], params["K_BEST"], params["MAX_W"], threshold,
                              bool(params["NMS"]))
    return hm.tile_best(r, params["TILE_LOG2"], params["MAX_W"], threshold, bool(params["NMS"]))


def reads(res: Result) -> np.ndarray:
    """Every bank read of a run: M x 3 (rd_frame, address, word) as Python ints (object)."""
    return np.array(res.reads["rd_data"], dtype=object).reshape(-1, 3)


def bank_mismatches(res: Result, params: dict, expected: list[hm.TilePoints],
                    descriptors: list | None = None) -> list[str]:
    """Check every bank read: frame f's reads show the f-th published frame, exactly.

    ``descriptors``: with BRIEF, per published frame the model's descriptor of every entry
    (:func:`model_descriptors`), checked in the same reads. Returns messages (empty when all
    agree). Reads of frame 0 (nothing published) and of tiles outside the published grid are
    not checked.
    """
    bad = []
    live = [set(e.in_frame().tolist()) for e in expected]
    if params.get("BRIEF", 0) and descriptors is None:
        raise ValueError("a BRIEF build's reads are checked with the model's descriptors")
    for fr, addr, word in res.reads["rd_data"]:
        if fr == 0:
            continue
        if fr > len(expected):
            return [f"read tagged frame {fr}, but only {len(expected)} frames were published"]
        want = expected[fr - 1]
        if addr not in live[fr - 1]:
            continue
        got = decode_entry(int(word), params)
        w = (bool(want.valid[addr]), int(want.response[addr]), int(want.x[addr]), int(want.y[addr]))
        if got != w:
            bad.append(f"published frame {fr}, tile {addr}: rtl (valid, R, x, y) = {got}, model {w}")
        elif descriptors is not None and decode_desc(word, params) != descriptors[fr - 1][addr]:
            bad.append(f"published frame {fr}, tile {addr} (x={w[2]}, y={w[3]}): rtl descriptor "
                       f"{decode_desc(word, params):#x}, model {descriptors[fr - 1][addr]:#x}")
        if len(bad) >= 10:
            break
    return bad


def corners_rtl(img: np.ndarray, tile_log2: int, threshold: int = hm.INT32_MIN,
                nms: bool = False, k: int = 1, brief: int = 0):
    """One image through the RTL: (centred response, tile points read from the bank,
    descriptors: entries x brief/8 uint8 as ``brief.describe`` packs them, or None)."""
    h, w = img.shape
    params = parameters(max(w, 8), max(h, 8), tile_log2, nms=int(nms), k_best=k, brief=brief)
    tb = harris_tb(params, scramble=False).frame(img, settings(img, threshold)).expect(h, w)
    res = run(tb, params)
    if res.errors:
        raise RuntimeError(f"tarmac_harris simulation: {res.errors}")
    word = res.frames["m_axis"][0]
    stream = np.where(word >= 1 << 31, word - (1 << 32), word)
    centred = np.zeros((h, w), np.int32)
    centred[:h - 2, :w - 2] = stream[2:, 2:]
    tp = expected_points(img, params, threshold)   # its shapes and grid; entries replaced below
    got = {int(addr): int(word) for fr, addr, word in res.reads["rd_data"] if fr == 1}
    desc = np.zeros((tp.x.size, brief // 8), np.uint8) if brief else None
    for t in tp.in_frame():
        v, r, x, y = decode_entry(got[int(t)], params)
        tp.valid[t], tp.response[t], tp.x[t], tp.y[t] = v, r, x, y
        if brief:
            desc[t] = np.frombuffer(decode_desc(got[int(t)], params).to_bytes(brief // 8, "little"),
                                    np.uint8)
    return centred, tp, desc
