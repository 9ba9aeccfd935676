"""tarmac_sync_fifo: exact FIFO order, count, capacity, full throughput, under every stall mix."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.passthrough import sync_fifo_model
from tarmac.sim.check import STALLS2, assert_stream, mismatch, stall_id
from tarmac.sim.runner import core_sources, run_sim
from tarmac.sim.video_tb import VideoTB

pytestmark = pytest.mark.rtl
DATA_W = 12


def run(depth: int, frames: np.ndarray, stalls) -> None:
    # `count` is checked every clock: words accepted minus words delivered, never > depth.
    tb = VideoTB("common/sync_fifo", {"DATA_W": DATA_W, "DEPTH": depth},
                 occupancy={"count": ("s_axis", "m_axis")})
    for f in frames:
        tb.frame(f).expect(*f.shape)
    res = tb.run(stalls, seed=4, timeout_s=300)
    assert_stream(res, list(sync_fifo_model(frames)), stalls=stalls)
    assert res.max_occupancy["count"] <= depth


@pytest.mark.parametrize("stalls", STALLS2, ids=stall_id)
@pytest.mark.parametrize("depth", [4, 64])
def test_stalls(depth, stalls):
    rng = np.random.default_rng(depth)
    run(depth, rng.integers(0, 1 << DATA_W, size=(2, 20, 50), dtype=np.int64), stalls)


@pytest.mark.parametrize("depth", [4, 5, 64, 1024])
def test_capacity(depth):
    """With the output blocked exactly DEPTH words go in; all come out in order afterwards."""
    words = np.arange(depth + 8, dtype=np.int64) * 37 % (1 << DATA_W)
    out = run_sim("tarmac_sync_fifo", core_sources("common/sync_fifo"),
                  {"DATA_W": DATA_W, "DEPTH": depth}, "tarmac.sim.tb_sync_fifo",
                  {"words": words, "depth": depth}, testcase="capacity", timeout_s=300)
    assert out["errors"] == "", out["errors"]
    assert out["accepted"] == depth
    assert out["count"] == depth
    msg = mismatch(out["frames"][0, 0], words, "drained words")
    assert msg is None, msg


@pytest.mark.slow
def test_vga_frame_random():
    rng = np.random.default_rng(1)
    run(1024, rng.integers(0, 1 << DATA_W, size=(1, 480, 640), dtype=np.int64),
        ("random", "random"))
