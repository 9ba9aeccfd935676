"""tarmac_skid_buffer: bit-exact pass-through under every stall combination, full throughput."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.passthrough import skid_buffer_model
from tarmac.sim.axis import frame_flags
from tarmac.sim.check import SMOKE2, assert_stream
from tarmac.sim.video_tb import VideoTB

pytestmark = pytest.mark.rtl


def packed_frames(data_w: int, n: int, h: int, w: int, seed: int) -> np.ndarray:
    """Random words with {tuser, tlast} packed in the top two bits, as a user of the slice does."""
    rng = np.random.default_rng(seed)
    if data_w <= 2:
        return rng.integers(0, 1 << data_w, size=(n, h, w), dtype=np.int64)
    pix = rng.integers(0, 1 << (data_w - 2), size=(n, h, w), dtype=np.int64)
    user, last = (f.reshape(n, h, w) for f in frame_flags(h, w, n))
    return pix | (last << (data_w - 2)) | (user << (data_w - 1))


def run(data_w: int, frames: np.ndarray, stalls, seed: int):
    # The slice has no tuser/tlast ports: frames are plain word streams.
    tb = VideoTB("common/skid_buffer", {"DATA_W": data_w})
    for f in frames:
        tb.frame(f).expect(*f.shape)
    res = tb.run(stalls, seed, timeout_s=600)
    assert_stream(res, list(skid_buffer_model(frames)), stalls=stalls)


def test_stalls(stalls2):
    run(10, packed_frames(10, 2, 24, 40, seed=11), stalls2, seed=5)


@pytest.mark.parametrize("data_w", [1, 33])
@pytest.mark.parametrize("stalls", SMOKE2, ids="-".join)
def test_widths(data_w, stalls):
    run(data_w, packed_frames(data_w, 1, 16, 32, seed=data_w), stalls, seed=2)


@pytest.mark.slow
@pytest.mark.parametrize("stalls", [("random", "random"), ("periodic", "random")], ids="-".join)
def test_vga_frame(stalls):
    run(10, packed_frames(10, 1, 480, 640, seed=3), stalls, seed=9)
