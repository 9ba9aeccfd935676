"""Run the ``tarmac_census`` RTL (Verilator + cocotb) on stereo pairs.

:func:`run_census_rtl` is the ``--backend rtl`` of ``tarmac stereo``. :class:`CensusScript`
describes longer runs (frames back to back, settings changed per frame, malformed beat
sequences) for the RTL tests; :func:`run_script` simulates one. The testbench is
:mod:`tarmac.sim.tb_census`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from tarmac.errors import TarmacError
from tarmac.models.census import StereoConfig, check_pair, framing_model, from_stream
from tarmac.sim.axis import STALL_KINDS
from tarmac.sim.runner import SimulationFailed, core_sources, run_sim

TOPLEVEL = "tarmac_census"
TB_MODULE = "tarmac.sim.tb_census"


def sources() -> list:
    """RTL files of the core, dependencies first (from rtl/census/tarmac_census.core)."""
    return core_sources("census")


def rtl_supports(cfg: StereoConfig) -> str | None:
    """Why the RTL cannot run ``cfg`` (None when it can)."""
    if cfg.aggregation == "box" or (cfg.aggregation == "sgm" and cfg.paths != 1):
        what = "box" if cfg.aggregation == "box" else f"sgm with {cfg.paths} paths"
        return f"aggregation {what} is in the model only; the RTL core has none or sgm with 1 path"
    if cfg.lr_max >= 0:
        return "the left-right check is in the model only (lr_max must be -1 for the RTL)"
    return None


def parameters(cfg: StereoConfig, max_w: int, max_h: int) -> dict[str, int]:
    return {"MAX_W": max(16, int(max_w)), "MAX_H": max(1, int(max_h)), "D": cfg.disparities,
            "WIN_W": cfg.window[0], "WIN_H": cfg.window[1], "MEDIAN": int(cfg.median),
            "AGG": int(cfg.aggregation == "sgm")}


def frame_beats(img: np.ndarray) -> np.ndarray:
    """(H*W, 3) beats (pixel, tuser, tlast) of a well-formed frame."""
    h, w = img.shape
    k = np.arange(h * w)
    return np.stack([np.asarray(img, np.int64).ravel(), (k == 0).astype(np.int64),
                     (k % w == w - 1).astype(np.int64)], axis=1)


class CensusScript:
    """Beat pairs and per-segment settings of one simulation."""

    def __init__(self, max_w: int, max_h: int) -> None:
        self.max_w, self.max_h = max_w, max_h
        self._segs: list[tuple[int, ...]] = []  # off, len, w, h, u, sp, p1, p2
        self._l: list[np.ndarray] = []
        self._r: list[np.ndarray] = []
        self._n = 0

    def beats(self, l_beats, r_beats, width: int, height: int, uniqueness: int = 0,
              subpixel: bool = True, p1: int = 4, p2: int = 24) -> CensusScript:
        lb = np.asarray(l_beats, np.int64).reshape(-1, 3)
        rb = np.asarray(r_beats, np.int64).reshape(-1, 3)
        if lb.shape != rb.shape:
            raise ValueError("left and right segments need the same number of beats")
        self._segs.append((self._n, len(lb), int(width), int(height), int(uniqueness), int(subpixel),
                           int(p1), int(p2)))
        self._l.append(lb)
        self._r.append(rb)
        self._n += len(lb)
        return self

    def frame(self, left: np.ndarray, right: np.ndarray, uniqueness: int = 0,
              subpixel: bool = True, p1: int = 4, p2: int = 24) -> CensusScript:
        h, w = left.shape
        return self.beats(frame_beats(left), frame_beats(right), w, h, uniqueness, subpixel, p1, p2)

    def expected(self) -> tuple[np.ndarray, int]:
        """(passed mask over all beats, status_err) from the framing model."""
        lb, rb = np.concatenate(self._l), np.concatenate(self._r)
        cw = np.concatenate([np.full(s[1], s[2]) for s in self._segs])
        ch = np.concatenate([np.full(s[1], s[3]) for s in self._segs])
        return framing_model(lb, rb, cw, ch, self.max_w, self.max_h)

    def inputs(self, n_out: int, stalls: Sequence[str], seed: int, timeout_cycles: int) -> dict[str, Any]:
        for k in stalls:
            if k not in STALL_KINDS:
                raise ValueError(f"stall kind {k!r} not in {STALL_KINDS}")
        seg = np.asarray(self._segs, np.int64).reshape(-1, 8)
        lb, rb = np.concatenate(self._l), np.concatenate(self._r)
        return {"seg_off": seg[:, 0], "seg_len": seg[:, 1], "seg_w": seg[:, 2], "seg_h": seg[:, 3],
                "seg_u": seg[:, 4], "seg_sp": seg[:, 5], "seg_p1": seg[:, 6], "seg_p2": seg[:, 7],
                "l_data": lb[:, 0], "l_user": lb[:, 1], "l_last": lb[:, 2],
                "r_data": rb[:, 0], "r_user": rb[:, 1], "r_last": rb[:, 2],
                "n_out": int(n_out), "stall_l": stalls[0], "stall_r": stalls[1], "stall_out": stalls[2],
                "seed": int(seed), "timeout_cycles": int(timeout_cycles)}


def run_script(script: CensusScript, params: dict[str, int], *,
               stalls: Sequence[str] = ("none", "none", "none"), seed: int = 0,
               n_out: int | None = None) -> dict[str, Any]:
    """Simulate; ``n_out`` defaults to the beats the framing model passes."""
    if n_out is None:
        n_out = int(script.expected()[0].sum())
    timeout = 40 * max(n_out, 1) + 8 * params["MAX_W"] + 20_000
    res = run_sim(TOPLEVEL, sources(), params, TB_MODULE, script.inputs(n_out, stalls, seed, timeout))
    res["errors"] = str(res["errors"])
    return res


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
    script = CensusScript(params["MAX_W"], params["MAX_H"]).frame(lg, rg, cfg.uniqueness, cfg.subpixel,
                                                                  cfg.p1, cfg.p2)
    res = run_script(script, params, stalls=stalls, seed=seed)
    if res["errors"]:
        raise SimulationFailed(f"RTL stream protocol errors:\n{res['errors']}")
    frame = res["out"][:, 0].reshape(h, w).astype(np.uint16)
    info = {"frame": frame, "cycles": tuple(int(c) for c in res["cycles"]), "n_cycles": int(res["n_cycles"]),
            "status_err": int(res["status"]), "wall_s": float(res["wall_s"]), "parameters": params}
    return from_stream(frame, cfg), info
