"""cocotb testbench of ``tarmac_warp``: video in, homography settings per segment, video out.

A run is a script of input segments and expected output frames (flat arrays through the
runner's npz file; see :class:`tarmac.sim.warp_rtl.WarpScript`):

* segment ``i``: ``in_kind[i]`` 0 = a well-formed frame (``in_h[i]`` x ``in_w[i]`` words from
  ``in_data[in_off[i]:]``), 1 = raw beats (``in_len[i]`` beats with ``in_user``/``in_last``),
  for malformed frames. Its settings ``cfg[i]`` (width, height, source width, source height,
  fill, m00 … m22) are written before the segment is queued; when they change, the testbench
  first lets the previous segments be taken, then waits a few clocks (the remap back end samples
  the frame size when the SOF beat leaves its input slice);
* output frame ``k``: ``out_h[k]`` x ``out_w[k]``.

With ``late_settings`` = 1 (every segment a well-formed frame of the same size and fill) the
homography ports carry frame i's matrix only while frame i's SOF beat is on offer, random values
in every other clock: the core must take each frame's homography at its SOF handshake.

Stalls ``stall_in``, ``stall_out`` with ``seed``; ``timeout_cycles`` bounds each frame.
Outputs as :mod:`tarmac.sim.tb_remap`: ``out_data``, ``cycles``, ``status``,
``status_cleared``, ``status_final``, ``errors``, ``n_cycles``, ``wall_s``.
"""

from __future__ import annotations

import time

import numpy as np

import cocotb
from cocotb.triggers import ClockCycles, RisingEdge

from tarmac.sim.axis import AxisMonitor, AxisSink, AxisSource, current_cycle, make_stall, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs

CFG_PORTS = ("cfg_width", "cfg_height", "cfg_src_width", "cfg_src_height", "cfg_fill",
             "cfg_m00", "cfg_m01", "cfg_m02", "cfg_m10", "cfg_m11", "cfg_m12",
             "cfg_m20", "cfg_m21", "cfg_m22")
_WIDTHS = {"cfg_m00": 48, "cfg_m01": 48, "cfg_m02": 48, "cfg_m10": 48, "cfg_m11": 48,
           "cfg_m12": 48, "cfg_m20": 40, "cfg_m21": 40, "cfg_m22": 40}


def _set_cfg(dut, values) -> None:
    for name, v in zip(CFG_PORTS, values):
        v = int(v)
        if name in _WIDTHS:
            v &= (1 << _WIDTHS[name]) - 1  # two's complement on the signed ports
        getattr(dut, name).value = v


async def _feed(dut, src: AxisSource, cfg: dict) -> None:
    kinds = np.atleast_1d(cfg["in_kind"])
    settings = np.asarray(cfg["cfg"]).reshape(len(kinds), len(CFG_PORTS))
    current = None
    for i, kind in enumerate(kinds):
        want = tuple(int(v) for v in settings[i])
        if want != current:
            if current is not None:
                await src.wait_idle()
                await ClockCycles(dut.clk, 4)
            _set_cfg(dut, want)
            current = want
        off = int(cfg["in_off"][i])
        if int(kind) == 0:
            h, w = int(cfg["in_h"][i]), int(cfg["in_w"][i])
            src.send_frame(np.asarray(cfg["in_data"][off:off + h * w]).reshape(h, w))
        else:
            n = int(cfg["in_len"][i])
            src.send_beats(zip(cfg["in_data"][off:off + n].tolist(), cfg["in_user"][off:off + n].tolist(),
                               cfg["in_last"][off:off + n].tolist()))


class _LateSettings:
    """Clock-loop agent: the homography ports hold frame i's matrix only while frame i's SOF
    beat is on offer, and random values in every other clock (so a capture one clock early or
    late takes garbage). Size and fill stay constant (the remap back end samples those)."""

    def __init__(self, dut, src: AxisSource, cfg: dict, rng: np.random.Generator) -> None:
        self.dut, self.src, self.rng = dut, src, rng
        kinds = np.atleast_1d(cfg["in_kind"])
        self.settings = np.asarray(cfg["cfg"]).reshape(len(kinds), len(CFG_PORTS))
        frames = []
        for i in range(len(kinds)):
            assert int(kinds[i]) == 0, "late_settings takes well-formed frames only"
            off, h, w = int(cfg["in_off"][i]), int(cfg["in_h"][i]), int(cfg["in_w"][i])
            frames.append(np.asarray(cfg["in_data"][off:off + h * w]).reshape(h, w))
        assert len({tuple(r[:5]) for r in self.settings.tolist()}) == 1, "late_settings: one size and fill"
        self.sof_at = {int(b): j for j, b in enumerate(np.cumsum([0] + [f.size for f in frames])[:-1])}
        for f in frames:
            src.send_frame(f)
        self.done = False

    def sample(self) -> None:
        pass

    def drive(self) -> None:
        # runs after the source's drive: it knows which beat is on offer in the coming clock
        j = self.sof_at.get(self.src.beats_sent) if self.src._valid else None
        if j is not None:
            _set_cfg(self.dut, self.settings[j])
        else:
            _set_cfg(self.dut, list(self.settings[0][:5]) + [int(v) for v in self.rng.integers(-2**39, 2**39, 9)])
        self.done = self.src.idle


@cocotb.test()
async def warp_script(dut):
    """Run the script; record frames, cycles and flags."""
    cfg = sim_inputs()
    seed = int(cfg["seed"])
    kinds = np.atleast_1d(cfg["in_kind"])
    _set_cfg(dut, np.asarray(cfg["cfg"]).reshape(len(kinds), len(CFG_PORTS))[0])
    dut.err_clear.value = 0
    dut.s_axis_tvalid.value = 0
    dut.m_axis_tready.value = 0
    await start_clock_and_reset(dut)

    src = AxisSource(dut, "s_axis", dut.clk, make_stall(str(cfg["stall_in"]), seed))
    snk = AxisSink(dut, "m_axis", dut.clk, make_stall(str(cfg["stall_out"]), seed + 2))
    monitors = [AxisMonitor(dut, p, dut.clk) for p in ("s_axis", "m_axis")]
    t0, c0 = time.perf_counter(), current_cycle(dut.clk)
    if int(cfg.get("late_settings", 0)):
        late = _LateSettings(dut, src, cfg, np.random.default_rng(seed + 7))
        src._loop.agents.append(late)

        async def _wait_late():
            while not late.done:
                await RisingEdge(dut.clk)

        feeder = cocotb.start_soon(_wait_late())
    else:
        feeder = cocotb.start_soon(_feed(dut, src, cfg))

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
        status.append(int(dut.status_err.value))
        dut.err_clear.value = 1
        await RisingEdge(dut.clk)
        dut.err_clear.value = 0
        await ClockCycles(dut.clk, 2)
        cleared.append(int(dut.status_err.value))

    await feeder
    left = timeout
    while not src.idle and left > 0:
        await ClockCycles(dut.clk, 256)
        left -= 256
    assert src.idle, f"s_axis: queued beats not accepted within {timeout} cycles"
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
        status_final=int(dut.status_err.value),
        errors="\n".join(errors),
        n_cycles=n_cycles,
        wall_s=wall,
    )
