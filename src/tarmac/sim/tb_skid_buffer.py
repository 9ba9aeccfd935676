"""cocotb testbench of ``tarmac_skid_buffer`` (and any 1-in/1-out register-slice-like block).

The DUT's ``s_data``/``m_data`` carry ``{tuser, tlast, tdata}`` packed by the test, so
the stream is driven through a thin wrapper naming the ports ``s``/``m``: the agents use
``{prefix}_tdata``; here the prefix maps onto ``s_data``/``s_valid``/``s_ready``.

Inputs (from :func:`tarmac.sim.runner.run_sim`): ``frames`` (N x H x W int64 words to send
as raw beats), ``src_stall``/``snk_stall`` (stall kinds), ``seed``.
Outputs: ``frames`` (received), ``cycles`` (first/last beat cycle per frame),
``errors`` (monitor + sink messages, one string), ``wall_s``/``n_cycles`` (speed).
"""

from __future__ import annotations

import time

import cocotb

from tarmac.sim.axis import (
    AxisMonitor,
    AxisSink,
    AxisSource,
    current_cycle,
    make_stall,
    start_clock_and_reset,
)
from tarmac.sim.runner import sim_inputs, sim_outputs
from tarmac.sim.tb_util import PortAlias, run_frames


@cocotb.test()
async def stream_frames(dut):
    """Send every input frame through the DUT and record what comes out."""
    cfg = sim_inputs()
    await start_clock_and_reset(dut)
    ports = PortAlias(dut, {"s_axis_tdata": "s_data", "s_axis_tvalid": "s_valid",
                            "s_axis_tready": "s_ready", "m_axis_tdata": "m_data",
                            "m_axis_tvalid": "m_valid", "m_axis_tready": "m_ready"})
    src = AxisSource(ports, "s_axis", dut.clk, make_stall(cfg["src_stall"], cfg["seed"]), video=False)
    snk = AxisSink(ports, "m_axis", dut.clk, make_stall(cfg["snk_stall"], cfg["seed"] + 1))
    mon_in = AxisMonitor(ports, "s_axis", dut.clk)
    mon_out = AxisMonitor(ports, "m_axis", dut.clk)
    t0, c0 = time.perf_counter(), current_cycle(dut.clk)
    out = await run_frames(src, snk, cfg["frames"])
    wall, n_cycles = time.perf_counter() - t0, current_cycle(dut.clk) - c0
    sim_outputs(frames=out, cycles=snk.frame_cycles, wall_s=wall, n_cycles=n_cycles,
                errors="\n".join(mon_in.errors + mon_out.errors + snk.errors))
