"""tarmac_belt_accum on the declarative harness: RTL == tarmac.models.belt.accumulate bit for bit.

Random grid/measurement pairs (signed 8-bit cells) with per-frame saturation limits under every
stall mix of the two inputs and the output (1.00 cell per clock without stalls), saturation at
both ends, tiny frames with settings changed while the input is held back, beats before the
first SOF and inputs out of step (sticky err_sync, output keeps g's framing).
"""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.belt import accumulate, L_FREE, L_OCC
from tarmac.sim.check import SMOKE3, assert_stream, frames_to_beats, stall_id
from tarmac.sim.video_tb import In, VideoTB

pytestmark = pytest.mark.rtl


def tb(lead: int = 1, scramble: bool = True) -> VideoTB:
    return VideoTB("belt_accum", "s8",
                   inputs=[In("s_g_axis", cfg_lead=lead, cfg_scramble=scramble), In("s_m_axis")],
                   status=["err_sync"], clear="err_clear")


def u8(a):
    return np.asarray(a, np.int8).view(np.uint8)


def model(g, m, lmax):
    return u8(accumulate(g, m, lmax))


def pair(rng, h, w):
    g = rng.integers(-127, 128, (h, w)).astype(np.int8)
    m = rng.choice(np.array([0, L_FREE, L_OCC, 2 * L_FREE, L_OCC + L_FREE, 2 * L_OCC, -128, 127]), (h, w)).astype(np.int8)
    return g, m


LMAX = [127, 100, 1, 64, 3]


def _random_pairs(stalls3):
    rng = np.random.default_rng(hash(stall_id(stalls3)) % 1000)
    t, want = tb(), []
    for k, (h, w) in enumerate([(9, 31), (4, 5), (16, 20)]):
        g, m = pair(rng, h, w)
        lmax = LMAX[(k + len(stalls3[0])) % len(LMAX)]
        t.frame(u8(g), {"cfg_lmax": lmax}, port="s_g_axis").frame(u8(m), port="s_m_axis").expect(h, w)
        want.append(model(g, m, lmax))
    res = t.run(stalls3, seed=1)
    assert_stream(res, want, stalls=stalls3)
    assert res.final["err_sync"] == 0


MIXES = SMOKE3 + [("periodic", "random", "none"), ("none", "periodic", "random"), ("random", "none", "periodic")]


@pytest.mark.parametrize("stalls", MIXES, ids=stall_id)
def test_random_pairs(stalls):
    """Five stall mixes in the default run (each input stalled alone, all, none)."""
    _random_pairs(stalls)


@pytest.mark.slow
def test_random_pairs_every_stall_mix(stalls3):
    """All 27 mixes of the two inputs and the output."""
    _random_pairs(stalls3)


def test_saturation_ends():
    g = np.array([[127, -127, 120, -120, 0, -128, 127, 5]], np.int8)
    m = np.array([[127, -128, 14, -12, 0, -128, -1, -6]], np.int8)
    t, want = tb(), []
    for lmax in (127, 10):
        t.frame(u8(g), {"cfg_lmax": lmax}, port="s_g_axis").frame(u8(m), port="s_m_axis").expect(1, 8)
        want.append(model(g, m, lmax))
    res = t.run("none", seed=3)
    assert_stream(res, want)
    assert want[0].view(np.int8).tolist() == [[127, -127, 127, -127, 0, -127, 126, -1]]


@pytest.mark.parametrize("stalls,lead", [(("none", "none", "none"), 0), (("none", "none", "random"), 1),
                                         (("random", "none", "periodic"), 1)], ids=lambda v: str(v))
def test_tiny_frames_settings_per_frame(stalls, lead):
    rng = np.random.default_rng(3)
    t, want = tb(lead=lead), []
    for k, (h, w) in enumerate([(1, 1), (1, 1), (2, 1), (1, 3), (1, 1)]):
        g, m = pair(rng, h, w)
        t.frame(u8(g), {"cfg_lmax": LMAX[k]}, port="s_g_axis").frame(u8(m), port="s_m_axis").expect(h, w)
        want.append(model(g, m, LMAX[k]))
    res = t.run(stalls, seed=4)
    assert_stream(res, want)


@pytest.mark.parametrize("stalls", SMOKE3, ids=stall_id)
def test_before_sof_and_out_of_step(stalls):
    rng = np.random.default_rng(5)
    (g1, m1), (g2, m2) = pair(rng, 6, 8), pair(rng, 6, 8)
    stray = np.array([[1, 0, 0], [2, 0, 1]])
    bg, bm_ = frames_to_beats(u8(g1)), frames_to_beats(u8(m1))
    bm_[10, 2] = 1                                    # m says end of line in mid-line
    t = tb()
    t.beats(np.concatenate([stray, bg]), {"cfg_lmax": 50}, port="s_g_axis")
    t.beats(np.concatenate([stray, bm_]), port="s_m_axis")
    t.frame(u8(g2), {"cfg_lmax": 127}, port="s_g_axis").frame(u8(m2), port="s_m_axis")
    t.expect(6, 8).expect(6, 8)
    res = t.run(stalls, seed=6)
    assert_stream(res, [model(g1, m1, 50), model(g2, m2, 127)])
    assert res.status["err_sync"].tolist() == [1, 0]
    assert res.status_cleared["err_sync"].tolist() == [0, 0]


@pytest.mark.slow
def test_full_grid_frames(stalls3):
    """Two 300x300 grids (the belt's robot grid) from a real accumulation sequence."""
    rng = np.random.default_rng(9)
    g = np.zeros((300, 300), np.int8)
    t, want = tb(), []
    for _ in range(2):
        _, m = pair(rng, 300, 300)
        t.frame(u8(g), {"cfg_lmax": 127}, port="s_g_axis").frame(u8(m), port="s_m_axis").expect(300, 300)
        nxt = accumulate(g, m, 127)
        want.append(u8(nxt))
        g = nxt
    res = t.run(stalls3, seed=7)
    assert_stream(res, want, stalls=stalls3)
