"""cocotb tests that exercise the harness itself (run on tarmac_skid_buffer by tests/sim).

``echo``: returns its inputs (round trip of arrays, scalars, strings).
``fails``: an assertion with a known message.
``sink_timeout``: waits for beats nobody sends; ``recv_frame`` must raise TimeoutError.
``wall_hang``: never returns control to the simulator; only the wall-clock limit ends it.
"""

from __future__ import annotations

import time

import cocotb

from tarmac.sim.axis import AxisSink, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs


@cocotb.test()
async def echo(dut):
    """Return the inputs unchanged, plus the count of them."""
    cfg = sim_inputs()
    sim_outputs(**cfg, n_inputs=len(cfg))


@cocotb.test()
async def fails(dut):
    """Fail with a message the caller can find."""
    cfg = sim_inputs()
    assert cfg["x"] == 1, "selftest-marker: x was not 1"


@cocotb.test()
async def sink_timeout(dut):
    """No source: the sink must time out after the given cycles."""
    await start_clock_and_reset(dut)
    snk = AxisSink(dut, "m_axis", dut.clk)
    await snk.recv_frame(4, 4, timeout_cycles=500)
    sim_outputs(unreachable=1)


@cocotb.test()
async def wall_hang(dut):
    """Block the simulator forever (a hung testbench or DUT model)."""
    while True:
        time.sleep(0.05)
