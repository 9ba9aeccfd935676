"""Helpers shared by the cocotb testbenches (imported only inside a simulation)."""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from tarmac.sim.axis import (
    AxisMonitor,
    AxisSink,
    AxisSource,
    current_cycle,
    make_stall,
    start_clock_and_reset,
)

async def run_frames(src: Any, snk: Any, frames: np.ndarray) -> np.ndarray:
    """Send N frames (N x H x W) through ``src`` and receive as many from ``snk``.

    Sending and receiving overlap (the source is fed up front). Returns N x H x W int64.
    """
    frames = np.asarray(frames)
    if frames.ndim == 2:
        frames = frames[None]
    n, h, w = frames.shape
    for f in frames:
        src.send_frame(f)
    out = np.zeros((n, h, w), dtype=np.int64)
    for i in range(n):
        out[i] = await snk.recv_frame(w, h)
    await src.wait_idle()
    return out


async def stream_plain(dut: Any, cfg: dict[str, Any], extra_agents: Any = None) -> dict[str, Any]:
    """Stream ``cfg["frames"]`` through a 1-in/1-out block with a packed payload (skid buffer, FIFO).

    ``cfg``: ``frames`` (N x H x W words, sent as raw beats: sideband is packed in the word by
    the caller), ``src_stall``, ``snk_stall``, ``seed``. ``extra_agents(ports, mon_in,
    mon_out)`` may create further agents *before* the monitors (so they sample first).
    Returns the outputs dict for :func:`tarmac.sim.runner.sim_outputs`.
    """
    await start_clock_and_reset(dut)
    ports = dut
    holder: dict[str, Any] = {}
    extra = extra_agents(ports, holder) if extra_agents is not None else None
    src = AxisSource(ports, "s_axis", dut.clk, make_stall(cfg["src_stall"], cfg["seed"]),
                     video=False)
    snk = AxisSink(ports, "m_axis", dut.clk, make_stall(cfg["snk_stall"], cfg["seed"] + 1))
    holder["mon_in"] = AxisMonitor(ports, "s_axis", dut.clk)
    holder["mon_out"] = AxisMonitor(ports, "m_axis", dut.clk)
    t0, p0, c0 = time.perf_counter(), time.process_time(), current_cycle(dut.clk)
    out = await run_frames(src, snk, cfg["frames"])
    wall, cpu = time.perf_counter() - t0, time.process_time() - p0
    n_cycles = current_cycle(dut.clk) - c0
    errors = holder["mon_in"].errors + holder["mon_out"].errors + snk.errors
    if extra is not None:
        errors += extra.errors
    return {"frames": out, "cycles": np.array(snk.frame_cycles, dtype=np.int64),
            "wall_s": wall, "cpu_s": cpu, "n_cycles": n_cycles, "errors": "\n".join(errors)}
