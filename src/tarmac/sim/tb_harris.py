"""cocotb testbench of ``tarmac_harris``.

Inputs: ``beats`` (N x 3: pixel, tuser, tlast; whole frames or a malformed sequence),
``settings`` (S x 3: cfg_width, cfg_height, cfg_threshold per start of frame, in order),
``n_out`` (output beats expected), ``frame_len`` (beats per output frame for the cycle
count, 0 = none), ``tiles`` (tile addresses the bank reader cycles through), ``src_stall``,
``snk_stall``, ``seed``, ``scramble`` (1: garbage on cfg_* for a clock after each SOF).

Outputs: ``out`` (n_out x 3: response word, tuser, tlast), ``cycles`` (first/last output
beat of each frame_len block), ``reads`` (M x 3: rd_frame, addr, rd_data), ``res_frame``,
``res_tiles`` (x, y), ``err_frame``, ``errors``.
"""

from __future__ import annotations

import numpy as np

import cocotb
from cocotb.triggers import RisingEdge

from tarmac.sim.axis import AxisMonitor, AxisSink, AxisSource, make_stall, start_clock_and_reset
from tarmac.sim.runner import sim_inputs, sim_outputs
from tarmac.sim.tb_frames import BankReader, FrameSettings


@cocotb.test()
async def stream(dut):
    cfg = sim_inputs()
    settings = [{"cfg_width": int(w), "cfg_height": int(h), "cfg_threshold": int(t) & 0xFFFFFFFF}
                for w, h, t in np.asarray(cfg["settings"]).reshape(-1, 3)]
    dut.err_clear.value = 0
    dut.rd_en.value = 0
    dut.rd_addr.value = 0
    await start_clock_and_reset(dut)
    FrameSettings(dut, "s_axis", settings, scramble=cfg["seed"] if int(cfg["scramble"]) else None)
    reader = BankReader(dut, [int(a) for a in np.atleast_1d(cfg["tiles"])])
    src = AxisSource(dut, "s_axis", dut.clk, make_stall(cfg["src_stall"], cfg["seed"]))
    snk = AxisSink(dut, "m_axis", dut.clk, make_stall(cfg["snk_stall"], cfg["seed"] + 1))
    mons = [AxisMonitor(dut, p, dut.clk) for p in ("s_axis", "m_axis")]
    beats = np.asarray(cfg["beats"], dtype=np.int64).reshape(-1, 3)
    src.send_beats(beats.tolist())
    n_out, flen = int(cfg["n_out"]), int(cfg["frame_len"])
    out = await snk.recv_beats(n_out, timeout_cycles=64 * max(n_out, 1) + 20000)
    cycles = []
    if flen:
        cyc = np.asarray(snk._cycles[:n_out], dtype=np.int64)  # noqa: SLF001 - per-beat cycles
        cycles = [(int(cyc[i]), int(cyc[i + flen - 1])) for i in range(0, n_out - flen + 1, flen)]
    await src.wait_idle()
    # let the last results land in the bank and be read a few times
    for _ in range(3 * max(1, len(np.atleast_1d(cfg["tiles"]))) + 40):
        await RisingEdge(dut.clk)
    extra = snk.beats_received - n_out
    errors = snk.errors + sum((m.errors for m in mons), [])
    if extra:
        errors.append(f"{extra} output beats more than expected")
    rec = np.array(reader.records, dtype=np.int64).reshape(-1, 3)
    sim_outputs(out=out, cycles=np.array(cycles, dtype=np.int64).reshape(-1, 2), reads=rec,
                res_frame=int(dut.res_frame.value),
                res_tiles=np.array([int(dut.res_tiles_x.value), int(dut.res_tiles_y.value)]),
                err_frame=int(dut.err_frame.value), errors="\n".join(errors))
