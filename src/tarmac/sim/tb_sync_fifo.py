"""cocotb testbench of ``tarmac_sync_fifo``'s capacity (not a video stream, hence its own).

The streaming tests of the FIFO run on the declarative harness (:mod:`tarmac.sim.tb_video`,
with its ``occupancy`` check of ``count``). This one needs what a stream script cannot say:
the sink holds tready low, by test control, while the source offers ``depth + 8`` words; then
it reads how many the FIFO took and its ``count``, and only then opens the sink.

Inputs ``words``, ``depth``. Outputs ``accepted`` (words taken before the sink opened),
``count`` (the DUT's count then) and the words received afterwards (``frames``,
1 x 1 x (depth+8)), ``errors``.
"""

from __future__ import annotations

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles

from tarmac.sim.axis import AxisSink, AxisSource, Stall, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs


class _Hold:
    """Stall pattern under test control: stall while ``hold`` is True."""

    def __init__(self) -> None:
        self.hold = True

    def stall(self) -> bool:
        return self.hold


@cocotb.test()
async def capacity(dut):
    """Fill with the output blocked: exactly depth words must be accepted, then drain."""
    cfg = sim_inputs()
    depth = int(cfg["depth"])
    await start_clock_and_reset(dut)
    src = AxisSource(dut, "s_axis", dut.clk, Stall("none"), video=False)
    hold = _Hold()
    snk = AxisSink(dut, "m_axis", dut.clk, hold)  # type: ignore[arg-type]
    words = np.asarray(cfg["words"], dtype=np.int64)
    src.send_frame(words[None, :])
    await ClockCycles(dut.clk, 4 * depth + 50)
    accepted, count = src.beats_sent, int(dut.count.value)
    hold.hold = False
    got = await snk.recv_frame(len(words), 1)
    sim_outputs(accepted=accepted, count=count, frames=got[None], errors="\n".join(snk.errors))
