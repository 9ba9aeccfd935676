"""Run the ``tarmac_clahe`` RTL (Verilator + cocotb) on sequences of 16-bit frames.

:class:`ClaheScript` describes a run (frames with their settings and the blanking before
each, raw malformed beats, mid-frame setting changes); :func:`run_script` simulates it;
:func:`run_clahe_rtl` is the ``--backend rtl`` of ``tarmac enhance``. The testbench is
:mod:`tarmac.sim.tb_clahe`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from typing import Any

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.clahe import BINS, build_clocks, clear_clocks, grid
from tarmac.sim.axis import STALL_KINDS
from tarmac.sim.runner import SimulationFailed, core_sources, run_sim

TOPLEVEL = "tarmac_clahe"
TB_MODULE = "tarmac.sim.tb_clahe"


def sources() -> list:
    """RTL files of the core, dependencies first (from ``rtl/clahe/tarmac_clahe.core``)."""
    return core_sources("clahe")


def parameters(max_w: int, max_h: int, tile_w: int, tile_h: int) -> dict[str, int]:
    return {"MAX_W": int(max_w), "MAX_H": int(max_h), "TILE_W": int(tile_w), "TILE_H": int(tile_h)}


def min_gap(params: dict[str, int], width: int, height: int) -> int:
    """Blanking (idle clocks at the input) that certainly lets a build of this frame finish."""
    ntx, nty = grid(width, height, params["TILE_W"], params["TILE_H"])
    return build_clocks(ntx * nty) + 64


def reset_wait(params: dict[str, int]) -> int:
    """Clocks after reset before the first frame may start (the histogram clear sweep)."""
    mt = grid(params["MAX_W"], params["MAX_H"], params["TILE_W"], params["TILE_H"])
    return clear_clocks(mt[0] * mt[1]) + 16


class ClaheScript:
    """Input segments and expected outputs of one simulation."""

    def __init__(self) -> None:
        self._seg: list[tuple[int, ...]] = []  # kind, off, len, w, h, clip, smooth, flat, gap, mid, mid_clip
        self._data: list[np.ndarray] = []
        self._user: list[np.ndarray] = []
        self._last: list[np.ndarray] = []
        self._n = 0
        self._out: list[tuple[int, int]] = []  # beats, width (0: raw beats)

    def _add(self, kind, data, user, last, w, h, clip, smooth, flat, gap, mid, mid_clip):
        data = np.asarray(data, dtype=np.int64).ravel()
        if mid >= 0 and gap < 0:
            raise ValueError("a mid-frame change needs gap >= 0 (the segment must start alone)")
        self._seg.append((kind, self._n, data.size, int(w), int(h), int(clip), int(smooth), int(flat),
                          int(gap), int(mid), int(mid_clip)))
        self._data.append(data)
        self._user.append(np.asarray(user, dtype=np.int64).ravel())
        self._last.append(np.asarray(last, dtype=np.int64).ravel())
        self._n += data.size

    def frame(self, frame: np.ndarray, *, clip: int, smooth: int = 0, flat_bins: int = 0,
              gap: int = 0, mid: int = -1, mid_clip: int = 0, expect: bool = True) -> ClaheScript:
        """A well-formed frame queued after ``gap`` idle clocks (-1: back to back)."""
        f = np.asarray(frame)
        if f.ndim != 2 or f.dtype != np.uint16:
            raise ValueError(f"frames are 2-D uint16, got {f.dtype} {f.shape}")
        h, w = f.shape
        z = np.zeros(f.size, dtype=np.int64)
        self._add(0, f, z, z, w, h, clip, smooth, flat_bins, gap, mid, mid_clip)
        if expect:
            self._out.append((h * w, w))
        return self

    def beats(self, beats: Iterable[tuple[int, int, int]], *, width: int, height: int, clip: int,
              gap: int = 0, expect_beats: int | None = None) -> ClaheScript:
        """Raw beats ``(data, tuser, tlast)``; ``expect_beats`` output beats (raw) follow."""
        b = np.asarray(list(beats), dtype=np.int64).reshape(-1, 3)
        self._add(1, b[:, 0], b[:, 1], b[:, 2], width, height, clip, 0, 0, gap, -1, 0)
        if expect_beats:
            self._out.append((int(expect_beats), 0))
        return self

    @property
    def outputs(self) -> list[tuple[int, int]]:
        return list(self._out)

    def inputs(self, stalls: Sequence[str], seed: int, timeout_cycles: int,
               settle_cycles: int) -> dict[str, Any]:
        if not self._seg or not self._out:
            raise ValueError("a script needs at least one input segment and one output")
        for k in stalls:
            if k not in STALL_KINDS:
                raise ValueError(f"stall kind {k!r} not in {STALL_KINDS}")
        s = np.asarray(self._seg, dtype=np.int64)
        names = ["in_kind", "in_off", "in_len", "in_w", "in_h", "in_clip", "in_smooth", "in_flat",
                 "in_gap", "in_mid", "in_mid_clip"]
        d = {n: s[:, i] for i, n in enumerate(names)}
        d.update({
            "in_data": np.concatenate(self._data), "in_user": np.concatenate(self._user),
            "in_last": np.concatenate(self._last),
            "out_n": np.asarray([o[0] for o in self._out], dtype=np.int64),
            "out_w": np.asarray([o[1] for o in self._out], dtype=np.int64),
            "stall_in": stalls[0], "stall_out": stalls[1], "seed": int(seed),
            "timeout_cycles": int(timeout_cycles), "settle_cycles": int(settle_cycles),
        })
        return d


def run_script(script: ClaheScript, params: dict[str, int], *,
               stalls: Sequence[str] = ("none", "none"), seed: int = 0,
               timeout_cycles: int | None = None) -> dict[str, Any]:
    """Simulate a script; return the testbench outputs plus ``outputs`` (arrays, in order).

    Frames come back as uint8 H x W arrays, raw outputs as n x 3 (data, tuser, tlast).
    """
    mt = grid(params["MAX_W"], params["MAX_H"], params["TILE_W"], params["TILE_H"])
    settle = clear_clocks(mt[0] * mt[1]) + build_clocks(mt[0] * mt[1]) + 1000
    if timeout_cycles is None:
        biggest = max(n for n, _ in script.outputs)
        timeout_cycles = 40 * biggest + settle + 20_000
    res = run_sim(TOPLEVEL, sources(), params, TB_MODULE,
                  script.inputs(stalls, seed, timeout_cycles, settle))
    outs, pos = [], 0
    data = np.asarray(res["out_data"], dtype=np.int64)
    for n, w in script.outputs:
        if w > 0:
            outs.append(data[pos:pos + n].reshape(n // w, w).astype(np.uint8))
        else:
            outs.append(np.stack([data[pos:pos + n], res["out_user"][pos:pos + n],
                                  res["out_last"][pos:pos + n]], axis=1))
        pos += n
    res["outputs"] = outs
    res["errors"] = str(res["errors"])
    return res


def run_clahe_rtl(frames: Sequence[np.ndarray], *, clip: int, smooth: int = 0, flat_bins: int = 0,
                  tile: tuple[int, int] = (256, 256), max_size: tuple[int, int] | None = None,
                  stalls: Sequence[str] = ("none", "none"), seed: int = 0):
    """Enhance a sequence of 16-bit frames on the simulated RTL (``--backend rtl``).

    Each frame follows the previous one after a blanking long enough for the LUT build, the
    first one after the reset clear sweep. Returns (outputs, info) with ``status_err``,
    ``n_cycles``, ``wall_s`` and ``parameters``.
    """
    frames = [np.asarray(f) for f in frames]
    if not frames:
        raise TarmacError("no frames to enhance")
    if max_size is None:
        max_size = (max(f.shape[1] for f in frames), max(f.shape[0] for f in frames))
    params = parameters(max_size[0], max_size[1], tile[0], tile[1])
    script = ClaheScript()
    for k, f in enumerate(frames):
        h, w = f.shape
        gap = reset_wait(params) if k == 0 else min_gap(params, w, h)
        script.frame(f.astype(np.uint16), clip=clip, smooth=smooth, flat_bins=flat_bins, gap=gap)
    res = run_script(script, params, stalls=stalls, seed=seed)
    if res["errors"]:
        raise SimulationFailed(f"RTL stream protocol errors:\n{res['errors']}")
    info = {"status_err": int(res["status_final"]), "n_cycles": int(res["n_cycles"]),
            "wall_s": float(res["wall_s"]), "parameters": params}
    return res["outputs"], info


__all__ = ["BINS", "ClaheScript", "min_gap", "parameters", "reset_wait", "run_clahe_rtl", "run_script"]
