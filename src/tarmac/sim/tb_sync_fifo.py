"""cocotb testbench of ``tarmac_sync_fifo``.

``stream_frames``: as the skid-buffer bench (inputs ``frames``, ``src_stall``, ``snk_stall``,
``seed``), plus a check every cycle that ``count`` equals the words accepted minus the words
delivered and never exceeds ``depth`` (input). Outputs as the skid-buffer bench plus
``max_count``.

``capacity``: the sink holds tready low while the source offers ``depth + 8`` words; outputs
``accepted`` (words taken before the sink opened), ``count`` (the DUT's count then) and the
words received afterwards (``frames``, 1 x 1 x (depth+8)).
"""

from __future__ import annotations

from typing import Any

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles

from tarmac.sim.axis import AxisSink, AxisSource, Stall, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs
from tarmac.sim.tb_util import stream_plain


class _CountChecker:
    """Agent: count (pre-edge) == handshakes counted by the monitors before this edge."""

    def __init__(self, dut: Any, depth: int, holder: dict[str, Any]) -> None:
        from tarmac.sim.axis import _loop_for  # noqa: PLC0415 - same clock loop as the agents

        self._count = dut.count
        self._depth = depth
        self._holder = holder
        self.errors: list[str] = []
        self.max_count = 0
        self._loop = _loop_for(dut.clk)
        self._loop.agents.append(self)

    def sample(self) -> None:
        mi, mo = self._holder.get("mon_in"), self._holder.get("mon_out")
        if mi is None or mo is None:
            return
        c = int(self._count.value)
        self.max_count = max(self.max_count, c)
        want = mi.beats - mo.beats
        if (c != want or c > self._depth) and len(self.errors) < 20:
            self.errors.append(f"cycle {self._loop.cycle}: count={c}, expected {want} "
                               f"(depth {self._depth})")

    def drive(self) -> None:
        pass


@cocotb.test()
async def stream_frames(dut):
    """Stream frames through the FIFO, checking count every cycle."""
    cfg = sim_inputs()
    checker: list[_CountChecker] = []

    def make(ports: Any, holder: dict[str, Any]) -> _CountChecker:
        checker.append(_CountChecker(dut, int(cfg["depth"]), holder))
        return checker[0]

    out = await stream_plain(dut, cfg, make)
    sim_outputs(**out, max_count=checker[0].max_count)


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
    ports = dut
    src = AxisSource(ports, "s_axis", dut.clk, Stall("none"), video=False)
    hold = _Hold()
    snk = AxisSink(ports, "m_axis", dut.clk, hold)  # type: ignore[arg-type]
    words = np.asarray(cfg["words"], dtype=np.int64)
    src.send_frame(words[None, :])
    await ClockCycles(dut.clk, 4 * depth + 50)
    accepted, count = src.beats_sent, int(dut.count.value)
    hold.hold = False
    got = await snk.recv_frame(len(words), 1)
    sim_outputs(accepted=accepted, count=count, frames=got[None], errors="\n".join(snk.errors))
