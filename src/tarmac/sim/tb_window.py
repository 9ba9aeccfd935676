"""cocotb testbench of ``tarmac_window`` (narrow pixels, so a window fits an int64).

Inputs: ``beats`` (N x 3), ``settings`` (S x 3: cfg_width, cfg_height, s_cfg per SOF),
``n_out``, ``src_stall``, ``snk_stall``, ``seed``, ``scramble``.
Outputs: ``out`` (n_out x 8: window word, tuser, tlast, m_x, m_y, m_full, m_eof, m_cfg),
``cycles`` (first/last output beat), ``err_frame``, ``errors``.
"""

from __future__ import annotations

import numpy as np

import cocotb
from cocotb.triggers import RisingEdge

from tarmac.sim.axis import AxisMonitor, AxisSink, AxisSource, make_stall, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs
from tarmac.sim.tb_frames import FrameSettings

SIDE = ("m_x", "m_y", "m_full", "m_eof", "m_cfg")


@cocotb.test()
async def stream(dut):
    cfg = sim_inputs()
    settings = [{"cfg_width": int(w), "cfg_height": int(h), "s_cfg": int(c)}
                for w, h, c in np.asarray(cfg["settings"]).reshape(-1, 3)]
    dut.err_clear.value = 0
    await start_clock_and_reset(dut)
    FrameSettings(dut, "s_axis", settings, scramble=cfg["seed"] if int(cfg["scramble"]) else None)
    src = AxisSource(dut, "s_axis", dut.clk, make_stall(cfg["src_stall"], cfg["seed"]))
    snk = AxisSink(dut, "m_axis", dut.clk, make_stall(cfg["snk_stall"], cfg["seed"] + 1), sideband=SIDE)
    mons = [AxisMonitor(dut, p, dut.clk) for p in ("s_axis", "m_axis")]
    src.send_beats(np.asarray(cfg["beats"], dtype=np.int64).reshape(-1, 3).tolist())
    n = int(cfg["n_out"])
    raw = await snk.recv_beats(n)
    await src.wait_idle()
    for _ in range(20):
        await RisingEdge(dut.clk)
    errors = snk.errors + sum((m.errors for m in mons), [])
    if snk.beats_received != n:
        errors.append(f"{snk.beats_received - n} output beats more than expected")
    side = np.stack([snk.last_sideband[s] for s in SIDE], axis=1)
    sim_outputs(out=np.concatenate([raw, side], axis=1), cycles=np.array(snk.last_cycles, np.int64),
                err_frame=int(dut.err_frame.value), errors="\n".join(errors))
