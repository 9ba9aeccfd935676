"""cocotb testbench of ``tarmac_census``: two pixel streams in, one disparity stream out.

Inputs (flat arrays, see :class:`tarmac.sim.census_rtl.CensusScript`): segments ``i`` with
``seg_off``/``seg_len`` into the beat arrays ``l_data``, ``l_user``, ``l_last``, ``r_data``,
``r_user``, ``r_last`` and the settings ``seg_w``, ``seg_h``, ``seg_u``, ``seg_sp``, ``seg_p1``, ``seg_p2`` put on
``cfg_*`` before the segment is queued (when they change, the testbench first lets every
queued beat go: the core samples them at the start of frame). ``n_out`` output beats are
expected; ``stall_l``, ``stall_r``, ``stall_out``, ``seed``, ``timeout_cycles``.

Outputs: ``out`` (n_out x 3: data, tuser, tlast), ``out_cycle`` (cycle of each beat),
``status`` (``status_err`` after the traffic), ``status_cleared`` (after one ``err_clear``
pulse), ``errors`` (monitor messages and extra beats), ``n_cycles``, ``wall_s``.
"""

from __future__ import annotations

import time

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles, RisingEdge

from tarmac.sim.axis import AxisMonitor, AxisSink, AxisSource, current_cycle, make_stall, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs


async def _feed(dut, srcs, cfg) -> None:
    current = None
    offs, lens = np.atleast_1d(cfg["seg_off"]), np.atleast_1d(cfg["seg_len"])
    for i in range(len(offs)):
        want = tuple(int(np.atleast_1d(cfg[k])[i]) for k in ("seg_w", "seg_h", "seg_u", "seg_sp", "seg_p1", "seg_p2"))
        if want != current:
            if current is not None:
                for s in srcs:
                    await s.wait_idle()
                await ClockCycles(dut.clk, 4)
            (dut.cfg_width.value, dut.cfg_height.value, dut.cfg_uniqueness.value, dut.cfg_subpixel.value,
             dut.cfg_p1.value, dut.cfg_p2.value) = want
            current = want
        a, n = int(offs[i]), int(lens[i])
        for s, side in zip(srcs, "lr"):
            s.send_beats(zip(np.asarray(cfg[f"{side}_data"][a:a + n]).tolist(),
                             np.asarray(cfg[f"{side}_user"][a:a + n]).tolist(),
                             np.asarray(cfg[f"{side}_last"][a:a + n]).tolist()))


@cocotb.test()
async def census_script(dut):
    """Queue the segments on both inputs, receive n_out beats, check nothing more comes."""
    cfg = sim_inputs()
    seed = int(cfg["seed"])
    dut.cfg_width.value = int(np.atleast_1d(cfg["seg_w"])[0])
    dut.cfg_height.value = int(np.atleast_1d(cfg["seg_h"])[0])
    dut.cfg_uniqueness.value = 0
    dut.cfg_subpixel.value = 1
    dut.cfg_p1.value = 4
    dut.cfg_p2.value = 24
    dut.err_clear.value = 0
    dut.s_axis_l_tvalid.value = 0
    dut.s_axis_r_tvalid.value = 0
    dut.m_axis_tready.value = 0
    await start_clock_and_reset(dut)

    srcs = [AxisSource(dut, "s_axis_l", dut.clk, make_stall(str(cfg["stall_l"]), seed)),
            AxisSource(dut, "s_axis_r", dut.clk, make_stall(str(cfg["stall_r"]), seed + 1))]
    snk = AxisSink(dut, "m_axis", dut.clk, make_stall(str(cfg["stall_out"]), seed + 2))
    monitors = [AxisMonitor(dut, p, dut.clk) for p in ("s_axis_l", "s_axis_r", "m_axis")]

    t0, c0 = time.perf_counter(), current_cycle(dut.clk)
    feeder = cocotb.start_soon(_feed(dut, srcs, cfg))
    n_out = int(cfg["n_out"])
    timeout = int(cfg["timeout_cycles"])
    try:
        beats = await snk.recv_beats(n_out, timeout_cycles=timeout) if n_out else np.zeros((0, 3), np.int64)
    except TimeoutError as exc:
        raise AssertionError(f"{snk.beats_received} of {n_out} output beats: {exc}") from None
    cycles = snk.last_cycles
    await feeder
    for s, name in zip(srcs, ("s_axis_l", "s_axis_r")):
        left = timeout
        while not s.idle and left > 0:
            await ClockCycles(dut.clk, 256)
            left -= 256
        assert s.idle, f"{name}: queued beats not accepted within {timeout} cycles"
    await ClockCycles(dut.clk, 64)
    status = int(dut.status_err.value)
    dut.err_clear.value = 1
    await RisingEdge(dut.clk)
    dut.err_clear.value = 0
    await ClockCycles(dut.clk, 2)
    cleared = int(dut.status_err.value)
    errors = [m for mon in monitors for m in mon.errors]
    extra = snk.beats_received - n_out
    if extra:
        errors.append(f"m_axis: {extra} beats beyond the {n_out} expected")
    sim_outputs(out=np.asarray(beats, dtype=np.int64).reshape(-1, 3),
                cycles=np.asarray(cycles if cycles else (0, 0), dtype=np.int64),
                status=status, status_cleared=cleared, errors="\n".join(errors),
                n_cycles=current_cycle(dut.clk) - c0, wall_s=time.perf_counter() - t0)
