"""cocotb testbench of ``tarmac_remap``: pixel and coefficient streams in, video out.

The run is a *script* of input segments, coefficient frames and expected output frames,
all stored flat (``run_sim`` inputs go through an npz file, so no ragged lists):

* input segments ``i``: ``in_kind[i]`` 0 = a well-formed frame (``in_h[i]`` x ``in_w[i]``
  words from ``in_data[in_off[i]:]``, tuser/tlast set by the source), 1 = raw beats
  (``in_len[i]`` beats: data, tuser, tlast from ``in_data``/``in_user``/``in_last`` at
  ``in_off[i]``), for malformed frames. ``cfg_width``/``cfg_height``/``cfg_fill`` are set to
  ``in_w``/``in_h``/``in_fill`` before a segment is queued. ``in_lead[i]`` says when:
  -1 = when they change, first wait until the previous segments have been taken and a few
  clocks more, otherwise queue back to back (settings stable long before and after every
  start of frame); N >= 1 = wait until the previous segments have been taken, write the
  settings, and offer the segment's first beat N clocks later (the core must capture them
  at that beat's handshake, however long it is then held back);
* ``cfg_scramble``: after every start-of-frame handshake on ``s_axis`` the cfg pins are
  driven with random values until the next segment's settings are written, so a core that
  reads them at any other time than its SOF handshake gets garbage;
* coefficient frames ``j``: ``coef_h[j]`` x ``coef_w[j]`` words from ``coef_data`` at
  ``coef_off[j]``, tuser on word 0, all queued at the start;
* output frames ``k``: ``out_h[k]`` x ``out_w[k]``, received in order.

Stalls: ``stall_in``, ``stall_coef``, ``stall_out`` (kinds from
:data:`tarmac.sim.axis.STALL_KINDS`) with ``seed``; ``timeout_cycles`` bounds each frame.

Outputs: ``out_data`` (the received frames, concatenated), ``cycles`` (K x 2, first and
last beat cycle of each frame), ``status`` (K: ``status_err`` right after each frame),
``status_cleared`` (K: after pulsing ``err_clear`` once), ``status_final`` (after all
traffic has settled, before any further clear), ``errors`` (monitor and sink messages,
one string), ``n_cycles`` and ``wall_s``.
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
    current_cycle,
    make_stall,
    start_clock_and_reset,
)
from tarmac.sim.runner import sim_inputs, sim_outputs


def _read(sig) -> int:
    return int(sig.value)


class _CfgScrambler:
    """Agent on the sources' clock loop: random cfg pins right after each s_axis SOF handshake.

    It samples the handshake in the same phase as :class:`AxisSource` (after the edge,
    before anyone drives), so it sees exactly the handshakes the source counts.
    """

    def __init__(self, dut, seed: int) -> None:
        self.dut = dut
        self.rng = np.random.default_rng(seed)
        self.fire = False
        loop = _loop_for(dut.clk)
        loop.agents.append(self)

    def sample(self) -> None:
        d = self.dut
        self.fire = bool(int(d.s_axis_tvalid.value) and int(d.s_axis_tready.value)
                         and int(d.s_axis_tuser.value))

    def drive(self) -> None:
        if self.fire:
            d = self.dut
            for sig in (d.cfg_width, d.cfg_height, d.cfg_fill):
                sig.value = int(self.rng.integers(0, 1 << len(sig)))


async def _feed_inputs(dut, src: AxisSource, cfg: dict) -> None:
    kinds = np.atleast_1d(cfg["in_kind"])
    leads = np.atleast_1d(cfg["in_lead"]) if "in_lead" in cfg else np.full(len(kinds), -1)
    current = None
    for i, kind in enumerate(kinds):
        want = (int(cfg["in_w"][i]), int(cfg["in_h"][i]), int(cfg["in_fill"][i]))
        lead = int(leads[i])
        if lead >= 1:
            # Settings for this segment only once the previous ones are all taken: they may
            # still sit inside the core, which must already have captured their settings.
            await src.wait_idle()
            dut.cfg_width.value, dut.cfg_height.value, dut.cfg_fill.value = want
            current = want
            if lead > 1:
                await ClockCycles(dut.clk, lead - 1)
        elif want != current:
            if current is not None:
                # The core samples cfg_* when the SOF beat leaves its input slice: let every
                # queued beat go, then a few clocks more.
                await src.wait_idle()
                await ClockCycles(dut.clk, 4)
            dut.cfg_width.value, dut.cfg_height.value, dut.cfg_fill.value = want
            current = want
        # (queued now, the first beat is offered at the next clock edge)
        off = int(cfg["in_off"][i])
        if int(kind) == 0:
            h, w = int(cfg["in_h"][i]), int(cfg["in_w"][i])
            src.send_frame(np.asarray(cfg["in_data"][off:off + h * w]).reshape(h, w))
        else:
            n = int(cfg["in_len"][i])
            src.send_beats(zip(cfg["in_data"][off:off + n].tolist(),
                               cfg["in_user"][off:off + n].tolist(),
                               cfg["in_last"][off:off + n].tolist()))


@cocotb.test()
async def remap_script(dut):
    """Run the input/coefficient/output script and record frames, cycles and flags."""
    cfg = sim_inputs()
    seed = int(cfg["seed"])
    dut.cfg_width.value = int(np.atleast_1d(cfg["in_w"])[0])
    dut.cfg_height.value = int(np.atleast_1d(cfg["in_h"])[0])
    dut.cfg_fill.value = int(np.atleast_1d(cfg["in_fill"])[0])
    dut.err_clear.value = 0
    dut.s_axis_tvalid.value = 0
    dut.s_coef_tvalid.value = 0
    dut.m_axis_tready.value = 0
    await start_clock_and_reset(dut)

    src = AxisSource(dut, "s_axis", dut.clk, make_stall(str(cfg["stall_in"]), seed))
    coef = AxisSource(dut, "s_coef", dut.clk, make_stall(str(cfg["stall_coef"]), seed + 1))
    snk = AxisSink(dut, "m_axis", dut.clk, make_stall(str(cfg["stall_out"]), seed + 2))
    monitors = [AxisMonitor(dut, p, dut.clk) for p in ("s_axis", "s_coef", "m_axis")]
    if int(cfg.get("cfg_scramble", 0)):
        _CfgScrambler(dut, seed + 3)

    coef_h = np.atleast_1d(cfg["coef_h"])
    for j in range(len(coef_h)):
        h, w, off = int(coef_h[j]), int(cfg["coef_w"][j]), int(cfg["coef_off"][j])
        coef.send_frame(np.asarray(cfg["coef_data"][off:off + h * w]).reshape(h, w))

    t0, c0 = time.perf_counter(), current_cycle(dut.clk)
    feeder = cocotb.start_soon(_feed_inputs(dut, src, cfg))

    timeout = int(cfg["timeout_cycles"])
    out_h = np.atleast_1d(cfg["out_h"])
    frames, status, cleared = [], [], []
    for k in range(len(out_h)):
        h, w = int(out_h[k]), int(cfg["out_w"][k])
        try:
            f = await snk.recv_frame(w, h, timeout_cycles=timeout)
        except TimeoutError as exc:
            raise AssertionError(f"output frame {k} ({w}x{h}): {exc}") from None
        frames.append(f.ravel())
        status.append(_read(dut.status_err))
        dut.err_clear.value = 1
        await RisingEdge(dut.clk)
        dut.err_clear.value = 0
        await ClockCycles(dut.clk, 2)
        cleared.append(_read(dut.status_err))

    await feeder
    # Everything queued must be taken, even beats the core drops (never a hang).
    for name, s in (("s_axis", src), ("s_coef", coef)):
        left = timeout
        while not s.idle and left > 0:
            await ClockCycles(dut.clk, 256)
            left -= 256
        assert s.idle, f"{name}: queued beats not accepted within {timeout} cycles"
    await ClockCycles(dut.clk, 64)
    n_cycles, wall = current_cycle(dut.clk) - c0, time.perf_counter() - t0
    extra = snk.beats_received - sum(int(h) * int(w) for h, w in zip(out_h, np.atleast_1d(cfg["out_w"])))
    errors = [m for mon in monitors for m in mon.errors] + list(snk.errors)
    if extra:
        errors.append(f"m_axis: {extra} beats beyond the expected frames")
    sim_outputs(
        out_data=np.concatenate(frames) if frames else np.zeros(0, dtype=np.int64),
        cycles=np.asarray(snk.frame_cycles, dtype=np.int64).reshape(-1, 2),
        status=np.asarray(status, dtype=np.int64),
        status_cleared=np.asarray(cleared, dtype=np.int64),
        status_final=_read(dut.status_err),
        errors="\n".join(errors),
        n_cycles=n_cycles,
        wall_s=wall,
    )
