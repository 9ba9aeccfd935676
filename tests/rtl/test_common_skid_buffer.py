"""tarmac_skid_buffer: bit-exact pass-through under every stall combination, full throughput."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.sim.axis import STALL_KINDS, cycles_per_beat, first_mismatch
from tarmac.sim.runner import core_sources, run_sim

SOURCES = core_sources("common/skid_buffer")


def skid_model(frames: np.ndarray) -> np.ndarray:
    """A register slice changes nothing: the output stream is the input stream."""
    return np.array(frames, dtype=np.int64, copy=True)


def packed_frames(data_w: int, n: int, h: int, w: int, seed: int) -> np.ndarray:
    """Random words with {tuser, tlast} packed in the top two bits, as a user of the slice does."""
    rng = np.random.default_rng(seed)
    if data_w <= 2:
        return rng.integers(0, 1 << data_w, size=(n, h, w), dtype=np.int64)
    pix = rng.integers(0, 1 << (data_w - 2), size=(n, h, w), dtype=np.int64)
    last = np.zeros((n, h, w), dtype=np.int64)
    last[:, :, -1] = 1
    user = np.zeros((n, h, w), dtype=np.int64)
    user[:, 0, 0] = 1
    return pix | (last << (data_w - 2)) | (user << (data_w - 1))


def check(out: dict, frames: np.ndarray, stalls: tuple[str, str]) -> None:
    assert out["errors"] == "", out["errors"]
    msg = first_mismatch(out["frames"], skid_model(frames))
    assert msg is None, f"stalls {stalls}: {msg}"
    if stalls == ("none", "none"):
        rates = cycles_per_beat(out["cycles"], frames[0].size)
        assert rates and all(r == 1.0 for r in rates), f"expected exactly 1.00 cycle per beat, got {rates}"


@pytest.mark.rtl
@pytest.mark.parametrize("snk_stall", STALL_KINDS)
@pytest.mark.parametrize("src_stall", STALL_KINDS)
def test_stalls(src_stall, snk_stall):
    frames = packed_frames(10, 2, 24, 40, seed=11)
    out = run_sim("tarmac_skid_buffer", SOURCES, {"DATA_W": 10}, "tarmac.sim.tb_skid_buffer",
                  {"frames": frames, "src_stall": src_stall, "snk_stall": snk_stall, "seed": 5},
                  timeout_s=300)
    check(out, frames, (src_stall, snk_stall))


@pytest.mark.rtl
@pytest.mark.parametrize("data_w", [1, 33])
@pytest.mark.parametrize("stalls", [("none", "none"), ("random", "random")])
def test_widths(data_w, stalls):
    frames = packed_frames(data_w, 1, 16, 32, seed=data_w)
    out = run_sim("tarmac_skid_buffer", SOURCES, {"DATA_W": data_w}, "tarmac.sim.tb_skid_buffer",
                  {"frames": frames, "src_stall": stalls[0], "snk_stall": stalls[1], "seed": 2},
                  timeout_s=300)
    check(out, frames, stalls)


@pytest.mark.rtl
@pytest.mark.slow
@pytest.mark.parametrize("stalls", [("random", "random"), ("periodic", "random")])
def test_vga_frame(stalls):
    frames = packed_frames(10, 1, 480, 640, seed=3)
    out = run_sim("tarmac_skid_buffer", SOURCES, {"DATA_W": 10}, "tarmac.sim.tb_skid_buffer",
                  {"frames": frames, "src_stall": stalls[0], "snk_stall": stalls[1], "seed": 9},
                  timeout_s=600)
    check(out, frames, stalls)
