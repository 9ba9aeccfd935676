"""cocotb testbench for small clocked blocks: per-cycle pin values in, per-cycle pins out.

Why not the declarative video testbench (:mod:`tarmac.sim.video_tb`): the blocks tested
here (``tarmac_delay``, ``tarmac_bilinear_weights``, ``tarmac_bilinear``) are pipeline
stages with a shared enable ``en``, not streams: they have no valid/ready handshake, no
frames and no tuser/tlast, and their contract is a value per clock (``q`` is ``d`` of
``DEPTH`` enabled clocks earlier), so the test states every pin in every clock and compares
every clock, which a stream harness (beats, not clocks) cannot express.

Inputs: ``in_names`` / ``out_names`` (comma-separated pin names) and, per input pin,
``in_<pin>``: an int64 array of shape (n,) or (n, limbs) of 32-bit limbs, least significant
first (pins wider than 63 bits). Outputs: ``out_<pin>`` (int64, n + 1 entries): entry ``k`` is
the pin's value sampled at rising edge ``k`` before that edge takes effect, i.e. during
cycle ``k - 1``; the cycle-``k`` inputs are driven right after edge ``k``. Entry 0 precedes
every input.
"""

from __future__ import annotations

import numpy as np

import cocotb
from cocotb.clock import Clock
from cocotb.triggers import RisingEdge

from tarmac.sim.runner import sim_inputs, sim_outputs


def _value(row) -> int:
    if np.ndim(row) == 0:
        return int(row)
    return sum(int(v) << (32 * i) for i, v in enumerate(row))


@cocotb.test()
async def vectors(dut):
    """Apply the pin sequence cycle by cycle and record the outputs."""
    cfg = sim_inputs()
    ins = [p for p in str(cfg["in_names"]).split(",") if p]
    outs = [p for p in str(cfg["out_names"]).split(",") if p]
    seq = {p: [_value(r) for r in np.asarray(cfg[f"in_{p}"], dtype=np.int64)] for p in ins}
    n = len(seq[ins[0]])
    for p in ins:
        getattr(dut, p).value = 0
    Clock(dut.clk, 10, unit="ns").start()
    edge = RisingEdge(dut.clk)
    got = {p: np.zeros(n + 1, dtype=np.int64) for p in outs}
    for k in range(n + 1):
        await edge
        for p in outs:
            try:
                got[p][k] = int(getattr(dut, p).value)
            except ValueError:  # X (four-state simulators)
                got[p][k] = -1
        if k < n:
            for p in ins:
                getattr(dut, p).value = seq[p][k]
    sim_outputs(**{f"out_{p}": v for p, v in got.items()})
