"""cocotb testbench of ``tarmac_sdp_ram`` and ``tarmac_sdp_ram_oreg``: drive per-cycle port
values, record rd_data.

Inputs: ``wr_en``, ``wr_addr``, ``wr_data``, ``rd_en``, ``rd_addr`` and, for the
output-registered RAM, ``out_en`` (int64 arrays, one entry per clock cycle). Output:
``rd_data`` where ``rd_data[k]`` is the value seen at rising edge ``k`` before that edge
takes effect (i.e. the output register during cycle ``k - 1``), the cycle-``k`` inputs being
driven right after edge ``k``.
"""

from __future__ import annotations

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import RisingEdge

from tarmac.sim.runner import sim_inputs, sim_outputs

PORTS = ("wr_en", "wr_addr", "wr_data", "rd_en", "rd_addr", "out_en")
ENABLES = ("wr_en", "rd_en", "out_en")
TAIL = 3  # edges sampled after the last input cycle: the deepest read latency + 1


@cocotb.test()
async def ports(dut):
    """Apply the port sequence cycle by cycle."""
    cfg = sim_inputs()
    names = [p for p in PORTS if p in cfg]
    seq = {p: np.asarray(cfg[p], dtype=np.int64).tolist() for p in names}
    sigs = {p: getattr(dut, p) for p in names}
    n = len(seq["wr_en"])
    for s in sigs.values():
        s.value = 0
    Clock(dut.clk, 10, unit="ns").start()
    edge = RisingEdge(dut.clk)
    await edge
    rd = dut.rd_data
    got = np.full(n + TAIL, -1, dtype=np.int64)
    for k in range(n + TAIL):
        await edge
        try:
            got[k] = int(rd.value)
        except ValueError:  # X before the first read (four-state simulators)
            got[k] = -1
        for p in names:
            if k < n:
                sigs[p].value = seq[p][k]
            elif p in ENABLES:
                sigs[p].value = 0
    sim_outputs(rd_data=got)
