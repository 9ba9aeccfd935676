"""cocotb testbench of the windowed video cores ``tarmac_harris`` and ``tarmac_sobel``.

(Written before the kit's declarative :mod:`tarmac.sim.tb_video` landed; it should move onto
it. It adds what that one lacks here: a result-bank reader checked every clock.)

Inputs: ``beats`` (N x 3: pixel, tuser, tlast; whole frames or a malformed sequence),
``setting_names`` (comma-separated cfg_* ports), ``settings`` (S x len(names) values per
start of frame, in order),
``n_out`` (output beats expected), ``frame_len`` (beats per output frame for the cycle
count, 0 = none), ``tiles`` (tile addresses the bank reader cycles through; empty: no
reader, e.g. Sobel), ``src_stall``,
``snk_stall``, ``seed``, ``scramble`` (1: garbage on cfg_* for a clock after each SOF).

Outputs: ``out`` (n_out x 3: response word, tuser, tlast), ``cycles`` (first/last output
beat of each frame_len block), ``reads`` (M x 3: rd_frame, addr, rd_data), ``res_frame``,
``res_tiles`` (x, y) (Harris only), ``err_frame``, ``errors``.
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
    names = str(cfg["setting_names"]).split(",")
    settings = [{n: int(v) & 0xFFFFFFFF for n, v in zip(names, row)}
                for row in np.asarray(cfg["settings"]).reshape(-1, len(names))]
    tiles = [int(a) for a in np.atleast_1d(cfg["tiles"])]
    dut.err_clear.value = 0
    if tiles:
        dut.rd_en.value = 0
        dut.rd_addr.value = 0
    await start_clock_and_reset(dut)
    FrameSettings(dut, "s_axis", settings, scramble=cfg["seed"] if int(cfg["scramble"]) else None)
    reader = BankReader(dut, tiles) if tiles else None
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
    for _ in range(3 * len(tiles) + 40):
        await RisingEdge(dut.clk)
    extra = snk.beats_received - n_out
    errors = snk.errors + sum((m.errors for m in mons), [])
    if extra:
        errors.append(f"{extra} output beats more than expected")
    extra_out = {}
    if reader is not None:
        extra_out = {"reads": np.array(reader.records, dtype=np.int64).reshape(-1, 3),
                     "res_frame": int(dut.res_frame.value),
                     "res_tiles": np.array([int(dut.res_tiles_x.value), int(dut.res_tiles_y.value)])}
    sim_outputs(out=out, cycles=np.array(cycles, dtype=np.int64).reshape(-1, 2),
                err_frame=int(dut.err_frame.value), errors="\n".join(errors), **extra_out)
