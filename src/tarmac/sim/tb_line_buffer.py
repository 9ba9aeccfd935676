"""cocotb testbench of ``tarmac_line_buffer``.

Inputs: ``beats`` (N x 3 int64: pixel, tuser, tlast — well-formed frames or not),
``width``/``height`` (> 0: the stream is that many whole frames and the sink checks framing
with ``recv_frame``; 0: raw beats via ``recv_beats``), ``src_stall``, ``snk_stall``, ``seed``.

Outputs: ``out`` (N x 4: column word, tuser, tlast, rows_valid), ``cycles`` (first/last
output beat per frame, or of the whole stream), ``err_long_line`` (flag at the end),
``errors`` (monitor/sink messages).
"""

from __future__ import annotations

import numpy as np

import cocotb

from tarmac.sim.axis import AxisMonitor, AxisSink, AxisSource, make_stall, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs


@cocotb.test()
async def stream(dut):
    """Send the beats, collect one output column per input pixel."""
    cfg = sim_inputs()
    dut.err_clear.value = 0
    await start_clock_and_reset(dut)
    src = AxisSource(dut, "s_axis", dut.clk, make_stall(cfg["src_stall"], cfg["seed"]))
    snk = AxisSink(dut, "m_axis", dut.clk, make_stall(cfg["snk_stall"], cfg["seed"] + 1),
                   sideband=("m_rows_valid",))
    mons = [AxisMonitor(dut, p, dut.clk) for p in ("s_axis", "m_axis")]
    beats = np.asarray(cfg["beats"], dtype=np.int64).reshape(-1, 3)
    src.send_beats(beats.tolist())
    w, h = int(cfg["width"]), int(cfg["height"])
    parts, cycles = [], []
    if w > 0:
        n_frames = len(beats) // (w * h)
        for _ in range(n_frames):
            f = await snk.recv_frame(w, h)
            k = np.arange(w * h)
            parts.append(np.stack([f.ravel(), (k == 0).astype(np.int64),
                                   (k % w == w - 1).astype(np.int64),
                                   snk.last_sideband["m_rows_valid"].ravel()], axis=1))
        cycles = snk.frame_cycles
    else:
        raw = await snk.recv_beats(len(beats))
        parts.append(np.concatenate([raw, snk.last_sideband["m_rows_valid"][:, None]], axis=1))
        cycles = [snk.last_cycles]
    await src.wait_idle()
    # One more beat must not appear: wait a little and look.
    for _ in range(8):
        await cocotb.triggers.RisingEdge(dut.clk)
    extra = snk.beats_received - len(beats)
    errors = snk.errors + sum((m.errors for m in mons), [])
    if extra:
        errors.append(f"{extra} output beats more than input beats")
    sim_outputs(out=np.concatenate(parts, axis=0), cycles=np.array(cycles, dtype=np.int64),
                err_long_line=int(dut.err_long_line.value), errors="\n".join(errors))
