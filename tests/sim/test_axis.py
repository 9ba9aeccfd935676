"""Pure parts of tarmac.sim.axis: stall patterns, RGB packing, mismatch reports (no simulator)."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.sim.axis import STALL_KINDS, Stall, first_mismatch, make_stall, pack_rgb, unpack_rgb


def draw(s: Stall, n: int) -> np.ndarray:
    return np.array([s.stall() for _ in range(n)])


def test_none_never_stalls():
    assert not draw(Stall("none"), 70_000).any()


def test_periodic_pattern_is_exact_across_chunks():
    s = Stall("periodic", period=7, duty=3)
    got = draw(s, 140_000)  # crosses the 65536-cycle refill twice
    want = np.tile(np.arange(7) < 3, 20_000)
    np.testing.assert_array_equal(got, want)
    assert s.mean_rate == pytest.approx(4 / 7)


def test_random_rate_and_seed():
    a = draw(Stall("random", seed=4, prob=0.3), 100_000)
    b = draw(Stall("random", seed=4, prob=0.3), 100_000)
    c = draw(Stall("random", seed=5, prob=0.3), 100_000)
    np.testing.assert_array_equal(a, b)
    assert (a != c).any()
    assert abs(a.mean() - 0.3) < 0.01


@pytest.mark.parametrize("seed", range(10))
def test_make_stall_defaults_really_stall(seed):
    for kind in STALL_KINDS:
        frac = draw(make_stall(kind, seed), 10_000).mean()
        if kind == "none":
            assert frac == 0
        else:
            assert 0.2 <= frac <= 0.6, (kind, seed, frac)


def test_bad_stall_arguments():
    with pytest.raises(ValueError):
        Stall("sometimes")
    with pytest.raises(ValueError):
        Stall("periodic", period=3, duty=3)
    with pytest.raises(ValueError):
        Stall("random", prob=1.0)


def test_pack_unpack_rgb():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, size=(5, 7, 3), dtype=np.uint8)
    words = pack_rgb(img)
    assert words.dtype == np.int64 and words.shape == (5, 7)
    assert words[2, 3] == int(img[2, 3, 0]) | (int(img[2, 3, 1]) << 8) | (int(img[2, 3, 2]) << 16)
    np.testing.assert_array_equal(unpack_rgb(words), img)
    with pytest.raises(ValueError):
        pack_rgb(img[..., :2])


def test_first_mismatch_reports_position_and_values():
    a = np.zeros((4, 5), dtype=np.int64)
    b = a.copy()
    assert first_mismatch(a, b) is None
    b[2, 3], b[3, 0] = 9, 1
    assert first_mismatch(a, b) == "2 mismatches; first at (y=2, x=3): got 0, expected 9"
    assert "shape" in first_mismatch(a, b[:3])
