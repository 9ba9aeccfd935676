"""tarmac_sync_fifo: exact FIFO order, count, capacity, full throughput, under every stall mix."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.sim.axis import STALL_KINDS, cycles_per_beat, first_mismatch
from tarmac.sim.runner import core_sources, run_sim

SOURCES = core_sources("common/sync_fifo")
DATA_W = 12


def fifo_model(frames: np.ndarray) -> np.ndarray:
    """A FIFO delivers exactly the words it was given, in order."""
    return np.array(frames, dtype=np.int64, copy=True)


def run(depth: int, frames: np.ndarray, src: str, snk: str, **kw) -> dict:
    return run_sim("tarmac_sync_fifo", SOURCES, {"DATA_W": DATA_W, "DEPTH": depth},
                   "tarmac.sim.tb_sync_fifo",
                   {"frames": frames, "src_stall": src, "snk_stall": snk, "seed": 4,
                    "depth": depth},
                   testcase="stream_frames", timeout_s=300, **kw)


def check(out: dict, frames: np.ndarray, depth: int, stalls: tuple[str, str]) -> None:
    assert out["errors"] == "", out["errors"]
    msg = first_mismatch(out["frames"], fifo_model(frames))
    assert msg is None, f"depth {depth}, stalls {stalls}: {msg}"
    assert out["max_count"] <= depth
    if stalls == ("none", "none"):
        rates = cycles_per_beat(out["cycles"], frames[0].size)
        assert rates and all(r == 1.0 for r in rates), f"expected exactly 1.00 cycle per beat, got {rates}"


@pytest.mark.rtl
@pytest.mark.parametrize("snk_stall", STALL_KINDS)
@pytest.mark.parametrize("src_stall", STALL_KINDS)
@pytest.mark.parametrize("depth", [4, 64])
def test_stalls(depth, src_stall, snk_stall):
    rng = np.random.default_rng(depth)
    frames = rng.integers(0, 1 << DATA_W, size=(2, 20, 50), dtype=np.int64)
    out = run(depth, frames, src_stall, snk_stall)
    check(out, frames, depth, (src_stall, snk_stall))


@pytest.mark.rtl
@pytest.mark.parametrize("depth", [4, 5, 64, 1024])
def test_capacity(depth):
    """With the output blocked exactly DEPTH words go in; all come out in order afterwards."""
    words = np.arange(depth + 8, dtype=np.int64) * 37 % (1 << DATA_W)
    out = run_sim("tarmac_sync_fifo", SOURCES, {"DATA_W": DATA_W, "DEPTH": depth},
                  "tarmac.sim.tb_sync_fifo", {"words": words, "depth": depth},
                  testcase="capacity", timeout_s=300)
    assert out["errors"] == "", out["errors"]
    assert out["accepted"] == depth
    assert out["count"] == depth
    msg = first_mismatch(out["frames"][0, 0], words)
    assert msg is None, msg


@pytest.mark.rtl
@pytest.mark.slow
def test_vga_frame_random():
    rng = np.random.default_rng(1)
    frames = rng.integers(0, 1 << DATA_W, size=(1, 480, 640), dtype=np.int64)
    out = run(1024, frames, "random", "random")
    check(out, frames, 1024, ("random", "random"))
