"""Run the ``tarmac_warp`` RTL (Verilator + cocotb) on frames and homographies.

:func:`run_warp_rtl` is the ``--backend rtl`` of ``tarmac warp``. :class:`WarpScript`
describes longer runs (frames back to back, each with its own homography and size,
malformed beat sequences) for the tests; :func:`run_script` simulates one. The testbench is
:mod:`tarmac.sim.tb_warp`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.warp import WarpCoefficients, check_frame, frame_size, quantize
from tarmac.sim.axis import STALL_KINDS, unpack_rgb
from tarmac.sim.remap_rtl import fill_word, to_words
from tarmac.sim.runner import SimulationFailed, core_sources, run_sim
from tarmac.sim.tb_warp import CFG_PORTS

TOPLEVEL = "tarmac_warp"
TB_MODULE = "tarmac.sim.tb_warp"


def sources() -> list:
    """RTL files of the core, dependencies first (from rtl/warp/tarmac_warp.core)."""
    return core_sources("warp")


def parameters(channels: int, max_w: int, max_h: int, n_lines: int) -> dict[str, int]:
    """The core's parameters (MAX_W rounded up to even, at least 4)."""
    mw = max(4, int(max_w) + (int(max_w) & 1))
    return {"DATA_W": 8 * channels, "MAX_W": mw, "MAX_H": max(1, int(max_h)), "N_LINES": int(n_lines)}


class WarpScript:
    """Input segments with their settings, and the expected output frames, of one run."""

    def __init__(self, channels: int = 1) -> None:
        if channels not in (1, 3):
            raise ValueError(f"channels must be 1 or 3, got {channels}")
        self.channels = channels
        self._in: list[tuple[int, int, int, int, int]] = []  # kind, off, len, w, h
        self._cfg: list[list[int]] = []
        self._data: list[np.ndarray] = []
        self._user: list[np.ndarray] = []
        self._last: list[np.ndarray] = []
        self._n = 0
        self._out: list[tuple[int, int]] = []

    def _add(self, kind, data, user, last, w, h, coefs: WarpCoefficients, fill) -> None:
        data = np.asarray(data, dtype=np.int64).ravel()
        sw, sh = coefs.src_size
        self._in.append((kind, self._n, data.size, int(w), int(h)))
        self._cfg.append([int(w), int(h), sw, sh, fill_word(fill, self.channels)] + coefs.registers())
        self._data.append(data)
        self._user.append(np.asarray(user, dtype=np.int64).ravel())
        self._last.append(np.asarray(last, dtype=np.int64).ravel())
        self._n += data.size

    def frame(self, image: np.ndarray, coefs: WarpCoefficients, fill=0) -> WarpScript:
        """A well-formed frame; ``coefs.src_size`` is its size (no padding here)."""
        words = to_words(image)
        h, w = words.shape
        z = np.zeros(words.size, dtype=np.int64)
        self._add(0, words, z, z, w, h, coefs, fill)
        return self

    def beats(self, beats: Iterable[tuple[int, int, int]], width: int, height: int,
              coefs: WarpCoefficients, fill=0) -> WarpScript:
        """Raw beats ``(word, tuser, tlast)`` sent with cfg = ``width`` x ``height``."""
        b = np.asarray(list(beats), dtype=np.int64).reshape(-1, 3)
        self._add(1, b[:, 0], b[:, 1], b[:, 2], width, height, coefs, fill)
        return self

    def expect(self, height: int, width: int) -> WarpScript:
        self._out.append((int(height), int(width)))
        return self

    @property
    def outputs(self) -> list[tuple[int, int]]:
        return list(self._out)

    late_settings = False  #: see tarmac.sim.tb_warp: settings written after the previous SOF

    def inputs(self, stalls: Sequence[str], seed: int, timeout_cycles: int) -> dict[str, Any]:
        if not self._in or not self._out:
            raise ValueError("a script needs at least one input segment and one output frame")
        for k in stalls:
            if k not in STALL_KINDS:
                raise ValueError(f"stall kind {k!r} not in {STALL_KINDS}")
        seg = np.asarray(self._in, dtype=np.int64)
        cat = (lambda xs: np.concatenate(xs) if xs else np.zeros(0, dtype=np.int64))
        cfg = np.asarray(self._cfg, dtype=np.int64).reshape(-1, len(CFG_PORTS))
        return {
            "in_kind": seg[:, 0], "in_off": seg[:, 1], "in_len": seg[:, 2],
            "in_w": seg[:, 3], "in_h": seg[:, 4], "cfg": cfg.ravel(),
            "in_data": cat(self._data), "in_user": cat(self._user), "in_last": cat(self._last),
            "out_h": np.asarray([o[0] for o in self._out], dtype=np.int64),
            "out_w": np.asarray([o[1] for o in self._out], dtype=np.int64),
            "stall_in": stalls[0], "stall_out": stalls[1],
            "seed": int(seed), "timeout_cycles": int(timeout_cycles),
            "late_settings": int(self.late_settings),
        }


def run_script(script: WarpScript, params: dict[str, int], *,
               stalls: Sequence[str] = ("none", "none"), seed: int = 0,
               timeout_cycles: int | None = None) -> dict[str, Any]:
    """Simulate a script; return the testbench outputs plus ``frames`` (images, in order)."""
    if timeout_cycles is None:
        biggest = max(h * w for h, w in script.outputs)
        timeout_cycles = 40 * biggest + 64 * params["N_LINES"] * params["MAX_W"] + 10_000
    res = run_sim(TOPLEVEL, sources(), params, TB_MODULE, script.inputs(stalls, seed, timeout_cycles))
    frames, pos = [], 0
    data = np.asarray(res["out_data"], dtype=np.int64)
    for h, w in script.outputs:
        words = data[pos:pos + h * w].reshape(h, w)
        pos += h * w
        frames.append(unpack_rgb(words) if script.channels == 3 else words.astype(np.uint8))
    res["frames"] = frames
    res["errors"] = str(res["errors"])
    return res


def run_warp_rtl(frame, h_src_to_out, *, size=None, n_lines: int = 256, fill=0,
                 max_w: int | None = None, max_h: int | None = None,
                 stalls: Sequence[str] = ("none", "none"), seed: int = 0):
    """Warp one frame on the RTL; the ``--backend rtl`` of ``tarmac warp``.

    The core's output frame has its input frame's size: an output smaller than the source is
    a crop of it, a larger one is made by sending the source padded to the output size with
    ``cfg_src_width/height`` = the source size (padded pixels are never sampled). Returns
    ``(out, info)`` like :func:`tarmac.sim.remap_rtl.run_remap_rtl`.
    """
    f, channels = check_frame(frame)
    src = (f.shape[1], f.shape[0])
    coefs = h_src_to_out if isinstance(h_src_to_out, WarpCoefficients) else \
        quantize(h_src_to_out, size if size is not None else src, src)
    out_w, out_h = coefs.out_size
    fw, fh = frame_size(src, coefs.out_size)
    if fw > 2046:
        raise TarmacError(f"frame width {fw} exceeds the core's 2046 columns")
    if n_lines < 8 or n_lines > 512 or n_lines & (n_lines - 1):
        raise TarmacError(f"n_lines must be a power of two within 8..512, got {n_lines}")
    params = parameters(channels, max_w if max_w is not None else fw, max_h if max_h is not None else fh, n_lines)
    if fw > params["MAX_W"] or fh > params["MAX_H"]:
        raise TarmacError(f"frame {fw}x{fh} is larger than MAX_W x MAX_H = {params['MAX_W']}x{params['MAX_H']}")
    if (fw, fh) != src:
        pad = np.zeros((fh, fw) + f.shape[2:], np.uint8)
        pad[: src[1], : src[0]] = f
        f = pad
    frame_coefs = WarpCoefficients(coefs.n, coefs.d, (fw, fh), src)
    script = WarpScript(channels).frame(f, frame_coefs, fill).expect(fh, fw)
    res = run_script(script, params, stalls=stalls, seed=seed)
    if res["errors"]:
        raise SimulationFailed(f"RTL stream protocol errors:\n{res['errors']}")
    status = int(res["status"][0])
    info = {
        "status_err": status,
        "reach_error": bool(status & 8),
        "cycles": tuple(int(c) for c in res["cycles"][0]),
        "n_cycles": int(res["n_cycles"]),
        "wall_s": float(res["wall_s"]),
        "parameters": params,
    }
    return np.ascontiguousarray(res["frames"][0][:out_h, :out_w]), info
