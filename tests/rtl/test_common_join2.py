"""tarmac_join2 on the declarative harness: the two-stream join of ipm_diff and belt_accum.

Two random streams joined under stalls of both inputs and the output: every output beat is
the pair {b, a} with a's framing and carries its frame's settings word (captured at the
joined SOF handshake; the pins are scrambled right after it), one pair per clock without
stalls. A frame of a joined with two shorter frames of b (out of step) and pairs before the
first SOF set the sticky err_sync, keep a's framing, and the run ends (no hang). Copies of
the block with the settings capture or the framing compare removed fail the checks.
"""

from __future__ import annotations

import numpy as np
import pytest

from tarmac import paths
from tarmac.sim.check import assert_stream, frames_to_beats, stall_id
from tarmac.sim.video_tb import In, Out, VideoTB

pytestmark = pytest.mark.rtl


def tb(lead: int = 1, sources=None) -> VideoTB:
    return VideoTB("common/join2", "a8b8c8",
                   inputs=[In("s_a_axis", cfg_lead=lead, cfg_scramble=True), In("s_b_axis")],
                   outputs=[Out("m_axis", lanes=2, bits=8, sideband=("m_cfg",))],
                   status=["err_sync"], clear="err_clear", sources=sources)


def broken_copy(tmp_path, old: str, new: str) -> list:
    """A copy of tarmac_join2.sv with one line changed (to show a test can fail)."""
    src = (paths.RTL_DIR / "common" / "tarmac_join2.sv").read_text()
    assert src.count(old) == 1, old
    out = tmp_path / "tarmac_join2.sv"
    out.write_text(src.replace(old, new))
    return [out]


def pairs(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The joined frame as the harness unpacks it: lane 0 = a, lane 1 = b."""
    return np.stack([a, b], axis=-1).astype(np.int64)


MIXES = [("none", "none", "none"), ("periodic", "periodic", "periodic"),
         ("random", "random", "random"), ("random", "none", "periodic"),
         ("none", "periodic", "random")]


def _pairs_and_settings(stalls, sources=None):
    """Frames of several sizes (1x1 and 2x1 among them), each with its own settings word."""
    rng = np.random.default_rng(sum(map(ord, stall_id(stalls))))
    t, want, words = tb(sources=sources), [], []
    for h, w in [(9, 31), (1, 1), (1, 1), (2, 1), (4, 5)]:
        a, b = (rng.integers(0, 256, (h, w), dtype=np.uint8) for _ in range(2))
        word = int(rng.integers(0, 256))
        t.frame(a, {"cfg_frame": word}, port="s_a_axis").frame(b, port="s_b_axis").expect(h, w)
        want.append(pairs(a, b))
        words.append(word)
    res = t.run(stalls, seed=11)
    assert_stream(res, want, stalls=stalls)
    for k, word in enumerate(words):
        got = res.sideband["m_axis"]["m_cfg"][k]
        assert (got == word).all(), f"frame {k}: m_cfg {np.unique(got).tolist()} != {word}"
    assert res.status["err_sync"].tolist() == [0] * len(words)
    assert res.final["err_sync"] == 0


@pytest.mark.parametrize("stalls", MIXES, ids=stall_id)
def test_pairs_and_settings(stalls):
    _pairs_and_settings(stalls)


def test_a_copy_reading_the_pins_live_fails(tmp_path):
    """The settings check can fail: a join whose m_cfg is the pins on every beat (no capture)
    gives the scrambled pins on the beats after each SOF."""
    srcs = broken_copy(tmp_path, "assign m_cfg = sof ? cfg_frame : cfg_q;", "assign m_cfg = cfg_frame;")
    with pytest.raises(AssertionError, match="m_cfg"):
        _pairs_and_settings(("none", "none", "none"), srcs)


def _mismatched(stalls, sources=None):
    """Two stray pairs before the first SOF (dropped) and a good 3x6 pair of frames; then a
    6x8 frame of a against two 3x8 frames of b (b's second SOF comes at a's beat 24); then a
    good pair again. Every pair leaves with a's framing; err_sync is raised by the stray pairs
    (first frame) and by the out-of-step pair (second), cleared after each, clear at the end."""
    rng = np.random.default_rng(12)
    a0, b0, a2, b2 = (rng.integers(0, 256, (3, 6), dtype=np.uint8) for _ in range(4))
    a1, b1 = (rng.integers(0, 256, (6, 8), dtype=np.uint8) for _ in range(2))
    stray = np.array([[1, 0, 0], [2, 0, 1]])
    ba = frames_to_beats(a1)
    bb = np.concatenate([frames_to_beats(b1[:3]), frames_to_beats(b1[3:])])
    assert bb[24, 1] == 1 and ba[24, 1] == 0           # b's second SOF against a mid-frame beat
    t = tb(sources=sources)
    t.beats(np.concatenate([stray, frames_to_beats(a0)]), {"cfg_frame": 0x5A}, port="s_a_axis")
    t.beats(np.concatenate([stray, frames_to_beats(b0)]), port="s_b_axis")
    t.beats(ba, {"cfg_frame": 0x3C}, port="s_a_axis").beats(bb, port="s_b_axis")
    t.frame(a2, {"cfg_frame": 0xC3}, port="s_a_axis").frame(b2, port="s_b_axis")
    t.expect(3, 6).expect(6, 8).expect(3, 6)
    res = t.run(stalls, seed=13, timeout_cycles=20000)
    return res, [pairs(a0, b0), pairs(a1, b1), pairs(a2, b2)]


@pytest.mark.parametrize("stalls", [("none", "none", "none"), ("random", "random", "random")],
                         ids=stall_id)
def test_mismatched_pair_sets_flag(stalls):
    res, want = _mismatched(stalls)
    assert_stream(res, want)
    for k, word in enumerate([0x5A, 0x3C, 0xC3]):
        assert (res.sideband["m_axis"]["m_cfg"][k] == word).all(), k
    assert res.status["err_sync"].tolist() == [1, 1, 0]
    assert res.status_cleared["err_sync"].tolist() == [0, 0, 0]
    assert res.final["err_sync"] == 0


@pytest.mark.slow
def test_a_copy_blind_to_b_framing_fails(tmp_path):
    """The flag check can fail: a join that flags only pairs before the first SOF misses the
    out-of-step pair (the pairs themselves still pass)."""
    srcs = broken_copy(tmp_path, "|| (acc && (!keep || s_a_axis_tuser != s_b_axis_tuser",
                       "|| (acc && (!keep || 1'b0")
    res, want = _mismatched(("none", "none", "none"), srcs)
    assert_stream(res, want)
    assert res.status["err_sync"].tolist() == [1, 0, 0]  # the stray pairs still raise it
