"""tarmac_belt_rigid on the declarative harness: RTL == tarmac.models.belt.rigid_addresses bit for bit.

Rigid maps of the belt (rotations, translations, scale of a robot grid into a world grid)
with per-frame coefficients under stalls (1.00 cell per clock without stalls), tiny frames with
settings changed while held back, beats before the first SOF (sticky err_sof); and the
addresses read back from a grid equal ``rigid_fetch``.
"""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models import belt as bm
from tarmac.sim.check import SMOKE2, assert_stream, frames_to_beats, stall_id
from tarmac.sim.video_tb import In, Out, VideoTB

pytestmark = pytest.mark.rtl


def tb(lead: int = 1) -> VideoTB:
    return VideoTB("belt_rigid", "g12", inputs=[In("s_axis", cfg_lead=lead, cfg_scramble=True)],
                   outputs=[Out("m_axis", bits=25)], status=["err_sof"], clear="err_clear")


def cfg(q, src_shape) -> dict[str, int]:
    q = np.asarray(q, np.int64)
    names = ["cfg_a00", "cfg_a01", "cfg_a02", "cfg_a10", "cfg_a11", "cfg_a12"]
    d = {n: int(v) & 0xFFFFFFFF for n, v in zip(names, q.ravel())}
    d.update(cfg_src_h=int(src_shape[0]), cfg_src_w=int(src_shape[1]))
    return d


def rigid(angle, tx, ty, scale=1.0):
    c, s = np.cos(angle) * scale, np.sin(angle) * scale
    return bm.quantize_rigid([[c, -s, tx], [s, c, ty]])


CASES = [(rigid(0.0, 0.0, 0.0), (12, 20)), (rigid(0.4, 3.3, -2.1), (15, 9)), (rigid(-2.5, 30.7, 12.2), (20, 25)),
         (rigid(np.pi / 2, 18.0, 0.0, 0.5), (9, 40)), (rigid(1.0, -1000.0, 5.0), (10, 10))]


@pytest.mark.parametrize("stalls", SMOKE2 + [("periodic", "random"), ("random", "none")], ids=stall_id)
def test_rigid_maps(stalls):
    t, want = tb(), []
    for k, (h, w) in enumerate([(11, 17), (6, 30), (13, 13)]):
        q, src = CASES[(k + len(stall_id(stalls))) % len(CASES)]
        t.frame(np.zeros((h, w), np.uint8), cfg(q, src)).expect(h, w)
        want.append(bm.rigid_addresses(q, (h, w), src))
    res = t.run(stalls, seed=1)
    assert_stream(res, want, stalls=stalls)
    assert res.final["err_sof"] == 0


def test_addresses_fetch_what_rigid_fetch_reads():
    rng = np.random.default_rng(3)
    src = rng.integers(-127, 128, (30, 40)).astype(np.int8)
    q = rigid(0.7, 12.0, -5.0)
    t = tb()
    t.frame(np.zeros((25, 33), np.uint8), cfg(q, src.shape)).expect(25, 33)
    res = t.run("none", seed=2)
    words = res.frames["m_axis"][0].reshape(25, 33)
    ok = (words >> 24) & 1 == 1
    got = np.where(ok, src[(words >> 12) & 0xFFF, words & 0xFFF], 0).astype(np.int8)
    assert np.array_equal(got, bm.rigid_fetch(src, q, (25, 33))) and ok.mean() > 0.3


def test_tiny_frames_and_before_sof():
    t, want = tb(lead=0), []
    stray = np.array([[0, 0, 0], [0, 0, 1]])
    t.beats(np.concatenate([stray, frames_to_beats(np.zeros((1, 1), np.uint8))]), cfg(*CASES[1]))
    t.expect(1, 1)
    want.append(bm.rigid_addresses(CASES[1][0], (1, 1), CASES[1][1]))
    for k, (h, w) in enumerate([(1, 1), (2, 1), (1, 3), (1, 1)]):
        q, src = CASES[k]
        t.frame(np.zeros((h, w), np.uint8), cfg(q, src)).expect(h, w)
        want.append(bm.rigid_addresses(q, (h, w), src))
    res = t.run(("none", "random"), seed=4)
    assert_stream(res, want)
    assert res.status["err_sof"].tolist() == [1, 0, 0, 0, 0]
