"""cocotb testbench of ``tarmac_fusion``: IR and visible frames in, fused frames out.

Inputs (from :func:`tarmac.sim.fusion_rtl.run_fusion`): ``ir`` and ``vis`` (N x H x W stream
words), per frame ``mode``, ``weight``, ``k4``, ``height`` (the ``cfg_*`` values) and ``gap``
(clocks of blanking before the frame: the testbench waits until both sources have handed over
every queued beat, then ``gap`` clocks; ``-1``: no wait, the frame is queued as soon as the
previous frame's start of frame has been taken, so frames run back to back). The settings of
frame k are written one clock before its first beat is offered; with ``hold_out`` the output
is held back (tready low) for that clock and the next ``hold_out`` clocks, so the new settings
arrive while the input is blocked. ``raw_ir`` / ``raw_vis`` (M x 3: data, tuser, tlast) are
beats sent BEFORE the frames, with the settings ``raw_cfg`` (mode, weight, k4, height), to
exercise malformed input; the first ``raw_expect`` output beats are received as ``raw_out``
before the ``expect`` output frames. Stalls: ``stall_ir``, ``stall_vis``, ``stall_out`` with ``seed``.

Outputs: ``frames`` (K x H x W words), ``raw_out``, ``cycles`` (per received frame, first and
last beat clock), ``status`` (after the raw beats if any, then after each frame),
``status_final``, ``extra_beats`` (output beats beyond those expected), ``errors`` (monitor and
sink messages).
"""

from __future__ import annotations

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles, RisingEdge

from tarmac.sim.axis import AxisMonitor, AxisSink, AxisSource, make_stall, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs


class _Hold:
    """A sink stall the testbench switches (tready low while ``on``), over a base pattern."""

    def __init__(self, base):
        self.base, self.on = base, False

    def stall(self) -> bool:
        return self.on or self.base.stall()


def _write_cfg(dut, mode, weight, k4, height) -> None:
    dut.cfg_mode.value, dut.cfg_weight.value = int(mode), int(weight)
    dut.cfg_k4.value, dut.cfg_height.value = int(k4), int(height)


async def _feed(dut, ir_src, vis_src, hold, cfg) -> None:
    raw_ir, raw_vis = np.asarray(cfg["raw_ir"]), np.asarray(cfg["raw_vis"])
    if raw_ir.size or raw_vis.size:
        _write_cfg(dut, *np.asarray(cfg["raw_cfg"]).tolist())
        await RisingEdge(dut.clk)
        if raw_ir.size:
            ir_src.send_beats(raw_ir.tolist())
        if raw_vis.size:
            vis_src.send_beats(raw_vis.tolist())
        # The raw frame's settings hold until its start of frame has been taken.
        while (raw_ir.size and ir_src.beats_sent < 1) or (raw_vis.size and vis_src.beats_sent < 1):
            await RisingEdge(dut.clk)
    ir, vis = np.asarray(cfg["ir"]), np.asarray(cfg["vis"])
    n, h, w = ir.shape
    gaps = np.atleast_1d(cfg["gap"])
    hold_out = int(cfg["hold_out"])
    sent_before = len(raw_ir)  # beats queued on the IR source before frame k
    for k in range(n):
        if gaps[k] >= 0:
            await ir_src.wait_idle()
            await vis_src.wait_idle()
            await ClockCycles(dut.clk, int(gaps[k]))
        elif k > 0:
            while ir_src.beats_sent <= sent_before - h * w:  # previous SOF not yet taken
                await RisingEdge(dut.clk)
        if hold_out:
            hold.on = True
        _write_cfg(dut, *(np.atleast_1d(cfg[key])[k] for key in ("mode", "weight", "k4", "height")))
        await RisingEdge(dut.clk)
        ir_src.send_frame(ir[k])
        vis_src.send_frame(vis[k])
        sent_before += h * w
        if hold_out:
            await ClockCycles(dut.clk, hold_out)
            hold.on = False


@cocotb.test()
async def fusion_frames(dut):
    """Stream the frames, record outputs, cycles and flags."""
    cfg = sim_inputs()
    seed = int(cfg["seed"])
    for name in ("cfg_mode", "cfg_weight", "cfg_k4", "cfg_height", "err_clear",
                 "s_ir_axis_tvalid", "s_vis_axis_tvalid", "m_axis_tready"):
        getattr(dut, name).value = 0
    await start_clock_and_reset(dut)
    ir_src = AxisSource(dut, "s_ir_axis", dut.clk, make_stall(str(cfg["stall_ir"]), seed))
    vis_src = AxisSource(dut, "s_vis_axis", dut.clk, make_stall(str(cfg["stall_vis"]), seed + 1))
    hold = _Hold(make_stall(str(cfg["stall_out"]), seed + 2))
    snk = AxisSink(dut, "m_axis", dut.clk, hold)  # type: ignore[arg-type]
    monitors = [AxisMonitor(dut, p, dut.clk) for p in ("s_ir_axis", "s_vis_axis", "m_axis")]
    feeder = cocotb.start_soon(_feed(dut, ir_src, vis_src, hold, cfg))

    ir = np.asarray(cfg["ir"])
    _, h, w = ir.shape
    frames, status = [], []
    timeout = int(cfg["timeout_cycles"])
    raw_out = np.zeros(0, dtype=np.int64)
    if int(cfg["raw_expect"]):
        try:
            raw_out = await snk.recv_beats(int(cfg["raw_expect"]), timeout_cycles=timeout)
        except TimeoutError as exc:
            raise AssertionError(f"raw output beats: {exc}") from None
        status.append(int(dut.status_err.value))
    for k in range(int(cfg["expect"])):
        try:
            frames.append(await snk.recv_frame(w, h, timeout_cycles=timeout))
        except TimeoutError as exc:
            raise AssertionError(f"output frame {k} ({w}x{h}): {exc}") from None
        status.append(int(dut.status_err.value))
    await feeder
    for name, s in (("s_ir_axis", ir_src), ("s_vis_axis", vis_src)):
        left = timeout
        while not s.idle and left > 0:
            await ClockCycles(dut.clk, 64)
            left -= 64
        assert s.idle, f"{name}: queued beats not accepted within {timeout} cycles"
    await ClockCycles(dut.clk, 64)
    errors = [m for mon in monitors for m in mon.errors] + list(snk.errors)
    sim_outputs(
        frames=np.asarray(frames, dtype=np.int64).reshape(-1, h, w),
        cycles=np.asarray(snk.frame_cycles, dtype=np.int64).reshape(-1, 2),
        status=np.asarray(status, dtype=np.int64),
        raw_out=np.asarray(raw_out, dtype=np.int64),
        status_final=int(dut.status_err.value),
        extra_beats=snk.beats_received - int(cfg["expect"]) * h * w - int(cfg["raw_expect"]),
        errors="\n".join(errors),
    )
