"""cocotb testbench of ``tarmac_skid_buffer``.

Inputs (from :func:`tarmac.sim.runner.run_sim`): ``frames`` (N x H x W words sent as raw
beats; the test packs tuser/tlast into the word), ``src_stall``/``snk_stall`` (stall kinds),
``seed``. Outputs: ``frames`` (received), ``cycles`` (first/last beat cycle per frame),
``errors`` (monitor + sink messages, one string), ``wall_s``/``n_cycles`` (speed).
"""

from __future__ import annotations

import cocotb

from tarmac.sim.runner import sim_inputs, sim_outputs
from tarmac.sim.tb_util import stream_plain


@cocotb.test()
async def stream_frames(dut):
    """Send every input frame through the DUT and record what comes out."""
    sim_outputs(**await stream_plain(dut, sim_inputs()))
