"""cocotb testbench of ``tarmac_sdp_ram``: drive per-cycle port values, record rd_data.

Inputs: ``wr_en``, ``wr_addr``, ``wr_data``, ``rd_en``, ``rd_addr`` (int64 arrays, one entry
per clock cycle). Output: ``rd_data`` where ``rd_data[k]`` is the value seen at rising edge
``k`` before that edge takes effect (i.e. the output register during cycle ``k - 1``), the
cycle-``k`` inputs being driven right after edge ``k``.
"""

from __future__ import annotations

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import RisingEdge

from tarmac.sim.runner import sim_inputs, sim_outputs


@cocotb.test()
async def ports(dut):
    """Apply the port sequence cycle by cycle."""
    cfg = sim_inputs()
    seq = [np.asarray(cfg[k], dtype=np.int64).tolist()
           for k in ("wr_en", "wr_addr", "wr_data", "rd_en", "rd_addr")]
    n = len(seq[0])
    for sig in (dut.wr_en, dut.rd_en, dut.wr_addr, dut.rd_addr, dut.wr_data):
        sig.value = 0
    Clock(dut.clk, 10, unit="ns").start()
    edge = RisingEdge(dut.clk)
    await edge
    rd = dut.rd_data
    got = np.full(n + 2, -1, dtype=np.int64)
    for k in range(n + 2):
        await edge
        try:
            got[k] = int(rd.value)
        except ValueError:  # X before the first read (four-state simulators)
            got[k] = -1
        if k < n:
            dut.wr_en.value = seq[0][k]
            dut.wr_addr.value = seq[1][k]
            dut.wr_data.value = seq[2][k]
            dut.rd_en.value = seq[3][k]
            dut.rd_addr.value = seq[4][k]
        else:
            dut.wr_en.value = 0
            dut.rd_en.value = 0
    sim_outputs(rd_data=got)
