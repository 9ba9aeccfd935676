"""cocotb testbench of ``tarmac_clahe``: a script of 16-bit input segments, 8-bit outputs.

Inputs (flat arrays, see :class:`tarmac.sim.clahe_rtl.ClaheScript`):

* segments ``i``: ``in_kind`` 0 = a well-formed ``in_h`` x ``in_w`` frame, 1 = raw beats
  (``in_len`` beats of data/tuser/tlast); settings ``in_w``, ``in_h``, ``in_clip``,
  ``in_smooth``, ``in_flat``; ``in_gap``: idle clocks (vertical blanking) after every
  earlier beat has been accepted and before this segment is queued (-1: queued back to back,
  settings unchanged); ``in_mid``/``in_mid_clip``: after ``in_mid`` beats of this segment
  have been accepted, ``cfg_clip`` is rewritten to ``in_mid_clip`` (-1: never);
* outputs ``k``: ``out_n`` beats each (a frame when ``out_w`` > 0: checked as one).

Outputs: ``out_data`` (all beats), ``out_user``/``out_last``, ``cycles`` (first/last beat of
each output), ``status`` after each output, ``status_final``, ``busy`` (N x 2: cycle of every
rise and fall of ``status_busy``), ``sof_cycles`` (input start-of-frame handshakes),
``errors``, ``n_cycles``, ``wall_s``.
"""

from __future__ import annotations

import time

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles, RisingEdge

from tarmac.sim.axis import (
    AxisMonitor,
    AxisSink,
    AxisSource,
    _loop_for,
    _reader,
    current_cycle,
    make_stall,
    start_clock_and_reset,
)
from tarmac.sim.runner import sim_inputs, sim_outputs


class _Watch:
    """Per-cycle recorder of status_busy edges and input SOF handshakes."""

    def __init__(self, dut, clk):
        self._busy = _reader(dut.status_busy)
        self._v = _reader(dut.s_axis_tvalid)
        self._r = _reader(dut.s_axis_tready)
        self._u = _reader(dut.s_axis_tuser)
        self._loop = _loop_for(clk)
        self.prev = None
        self.edges: list[tuple[int, int]] = []
        self.sofs: list[int] = []
        self._loop.agents.append(self)

    def sample(self):
        c = self._loop.cycle
        b = self._busy()
        if b != self.prev:
            self.edges.append((c, b))
            self.prev = b
        if self._v() and self._r() and self._u():
            self.sofs.append(c)

    def drive(self):
        pass


async def _feed(dut, src, cfg):
    kinds = np.atleast_1d(cfg["in_kind"])
    for i, kind in enumerate(kinds):
        gap = int(cfg["in_gap"][i])
        if gap >= 0:
            await src.wait_idle()
            if gap:
                await ClockCycles(dut.clk, gap)
            dut.cfg_width.value = int(cfg["in_w"][i])
            dut.cfg_height.value = int(cfg["in_h"][i])
            dut.cfg_clip.value = int(cfg["in_clip"][i])
            dut.cfg_smooth.value = int(cfg["in_smooth"][i])
            dut.cfg_flat_bins.value = int(cfg["in_flat"][i])
        off, n = int(cfg["in_off"][i]), int(cfg["in_len"][i])
        base = src.beats_sent
        if int(kind) == 0:
            h, w = int(cfg["in_h"][i]), int(cfg["in_w"][i])
            src.send_frame(np.asarray(cfg["in_data"][off:off + h * w]).reshape(h, w))
        else:
            src.send_beats(zip(cfg["in_data"][off:off + n].tolist(),
                               cfg["in_user"][off:off + n].tolist(),
                               cfg["in_last"][off:off + n].tolist()))
        mid = int(cfg["in_mid"][i])
        if mid >= 0:
            # beats_sent counts accepted beats; segments before this one are all taken only
            # when gap >= 0, which the script builder enforces for mid-frame changes.
            while src.beats_sent < base + mid:
                await RisingEdge(dut.clk)
            dut.cfg_clip.value = int(cfg["in_mid_clip"][i])


@cocotb.test()
async def clahe_script(dut):
    """Run the script; record outputs, status and build timing."""
    cfg = sim_inputs()
    seed = int(cfg["seed"])
    dut.cfg_width.value = int(np.atleast_1d(cfg["in_w"])[0])
    dut.cfg_height.value = int(np.atleast_1d(cfg["in_h"])[0])
    dut.cfg_clip.value = int(np.atleast_1d(cfg["in_clip"])[0])
    dut.cfg_smooth.value = int(np.atleast_1d(cfg["in_smooth"])[0])
    dut.cfg_flat_bins.value = int(np.atleast_1d(cfg["in_flat"])[0])
    dut.err_clear.value = 0
    dut.s_axis_tvalid.value = 0
    dut.m_axis_tready.value = 0
    await start_clock_and_reset(dut)

    watch = _Watch(dut, dut.clk)
    src = AxisSource(dut, "s_axis", dut.clk, make_stall(str(cfg["stall_in"]), seed))
    snk = AxisSink(dut, "m_axis", dut.clk, make_stall(str(cfg["stall_out"]), seed + 1))
    monitors = [AxisMonitor(dut, p, dut.clk) for p in ("s_axis", "m_axis")]

    t0, c0 = time.perf_counter(), current_cycle(dut.clk)
    feeder = cocotb.start_soon(_feed(dut, src, cfg))
    timeout = int(cfg["timeout_cycles"])
    out_n = np.atleast_1d(cfg["out_n"])
    data, user, last, status, cycles = [], [], [], [], []
    for k in range(len(out_n)):
        n, w = int(out_n[k]), int(cfg["out_w"][k])
        try:
            if w > 0:
                f = await snk.recv_frame(w, n // w, timeout_cycles=timeout)
                data.append(f.ravel())
                user.append(np.zeros(n, dtype=np.int64))
                last.append(np.zeros(n, dtype=np.int64))
                cycles.append(snk.frame_cycles[-1])
            else:
                b = await snk.recv_beats(n, timeout_cycles=timeout)
                data.append(b[:, 0])
                user.append(b[:, 1])
                last.append(b[:, 2])
                cycles.append(snk.last_cycles or (0, 0))
        except TimeoutError as exc:
            raise AssertionError(
                f"output {k} ({n} beats): {exc}; input beats accepted {src.beats_sent}, "
                f"status_busy edges {watch.edges[-6:]}, SOFs at {watch.sofs[-4:]}, "
                f"status_err {int(dut.status_err.value)}") from None
        status.append(int(dut.status_err.value))

    await feeder
    left = timeout
    while not src.idle and left > 0:
        await ClockCycles(dut.clk, 256)
        left -= 256
    assert src.idle, f"s_axis: queued beats not accepted within {timeout} cycles"
    # let the last build finish (never a hang: it is bounded)
    left = int(cfg["settle_cycles"])
    while int(dut.status_busy.value) and left > 0:
        await ClockCycles(dut.clk, 64)
        left -= 64
    await ClockCycles(dut.clk, 16)
    n_cycles, wall = current_cycle(dut.clk) - c0, time.perf_counter() - t0
    extra = snk.beats_received - int(np.sum(out_n))
    errors = [m for mon in monitors for m in mon.errors] + list(snk.errors)
    if extra:
        errors.append(f"m_axis: {extra} beats beyond the expected outputs")
    cat = (lambda xs: np.concatenate(xs) if xs else np.zeros(0, dtype=np.int64))
    sim_outputs(
        out_data=cat(data), out_user=cat(user), out_last=cat(last),
        cycles=np.asarray(cycles, dtype=np.int64).reshape(-1, 2),
        status=np.asarray(status, dtype=np.int64),
        status_final=int(dut.status_err.value),
        busy_final=int(dut.status_busy.value),
        lut_valid=int(dut.status_lut_valid.value),
        busy=np.asarray(watch.edges, dtype=np.int64).reshape(-1, 2),
        sof_cycles=np.asarray(watch.sofs, dtype=np.int64),
        errors="\n".join(errors),
        n_cycles=n_cycles,
        wall_s=wall,
    )
