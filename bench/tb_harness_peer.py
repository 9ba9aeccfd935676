"""Peer for bench/harness_speed.py: the same skid-buffer stream through cocotbext-axi.

cocotbext-axi's AxiStreamSource/Sink (one coroutine each, per-beat objects) carry the same
number of beats as the tarmac agents do in ``tarmac.sim.tb_video``; the benchmark
compares simulated cycles per wall-clock second. No stalls (cocotbext's pause generators
are not used), so the comparison is against tarmac's no-stall run.
"""

from __future__ import annotations

import time

import cocotb
from cocotb.triggers import RisingEdge
from cocotbext.axi import AxiStreamBus, AxiStreamSink, AxiStreamSource

from tarmac.sim.axis import start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs


@cocotb.test()
async def stream_bytes(dut):
    """Send ``n_beats`` bytes as one AXI-Stream frame and receive them back."""
    cfg = sim_inputs()
    await start_clock_and_reset(dut)
    ports = dut
    src = AxiStreamSource(AxiStreamBus.from_prefix(ports, "s_axis"), dut.clk, dut.rst)
    snk = AxiStreamSink(AxiStreamBus.from_prefix(ports, "m_axis"), dut.clk, dut.rst)
    payload = bytes(cfg["data"].astype("uint8").tolist())
    cycles = 0

    async def count():
        nonlocal cycles
        while True:
            await RisingEdge(dut.clk)
            cycles += 1

    cocotb.start_soon(count())
    t0, p0 = time.perf_counter(), time.process_time()
    await src.send(payload)
    # No tlast on the skid buffer: every beat is a frame of its own to the sink; read()
    # collects bytes across frames.
    got = bytearray()
    while len(got) < len(payload):
        got += bytes(await snk.read())
    wall, cpu = time.perf_counter() - t0, time.process_time() - p0
    assert bytes(got) == payload, "cocotbext-axi peer: data mismatch"
    sim_outputs(wall_s=wall, cpu_s=cpu, n_cycles=cycles)
