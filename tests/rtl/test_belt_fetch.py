"""tarmac_belt_fetch on the declarative harness: RTL == tarmac.models.belt.fetch_core bit for bit.

Image frames (four cameras' classified pixels, one beat per pixel position) and table frames
(two source words per cell) alternate; the core holds the table port back while it loads an
image and the image port while it fetches. Random images, tables (valid / invalid words,
addresses beyond the image and beyond the store, all four cameras, cameras disabled) and
evidence values per frame under stalls on all three ports (1.00 cell per clock and 1.00 pixel
per clock without stalls); malformed frames (beats before a SOF, a SOF inside a frame on each
port, an image larger than the store); tiny frames with settings changed while held back.
"""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models import belt as bm
from tarmac.sim.check import SMOKE3, assert_stream, frames_to_beats, stall_id
from tarmac.sim.video_tb import In, Out, VideoTB, unpack_lanes

pytestmark = pytest.mark.rtl

PIX_N = 19200  # the test_p19200 store (the belt fixture's 160 x 120 cameras: one build with
               # tarmac belt --backend rtl in tests/belt)
LATENCY = 5  # clocks, datasheet


def tb(lead: int = 1, config="p19200", status_after: str = "each") -> VideoTB:
    return VideoTB("belt_fetch", config,
                   inputs=[In("s_img_axis", lanes=4, bits=8, cfg_lead=lead, cfg_scramble=True),
                           In("s_tab_axis", lanes=2, bits=32, cfg_lead=lead, cfg_scramble=True)],
                   outputs=[Out("m_axis")], status=["err_sof", "err_ovf"], clear="err_clear",
                   watch=["fetch_phase"], status_after=status_after)


def image(rng, h, w, p=0.4):
    """H x W x 4 classified pixels (any nonzero byte is an obstacle)."""
    obst = rng.random((h, w, 4)) < p
    return np.where(obst, rng.integers(1, 256, (h, w, 4)), 0).astype(np.int64)


def table(rng, h, w, reach):
    """H x W x 2 source words: valid or not, any camera, addresses mostly below ``reach``."""
    valid = rng.random((h, w, 2)) < 0.85
    cam = rng.integers(0, 4, (h, w, 2))
    addr = np.where(rng.random((h, w, 2)) < 0.9, rng.integers(0, reach, (h, w, 2)),
                    rng.integers(0, 1 << 22, (h, w, 2)))
    junk = rng.integers(0, 1 << 31, (h, w, 2)) & 0x4FC00000   # bits 30, 27:22: ignored
    return ((valid.astype(np.int64) << 31) | (cam << 28) | addr | junk).astype(np.int64)


def img_cfg(h, en=0xF):
    return {"cfg_img_h": h, "cfg_cam_en": en}


def tab_cfg(h, occ=bm.L_OCC, free=bm.L_FREE):
    return {"cfg_grid_h": h, "cfg_l_occ": occ, "cfg_l_free": free & 0x7F}


def pixels(img):
    return (np.asarray(img) << (8 * np.arange(4))).sum(axis=-1).ravel()


def model(tab, img_beats, en, occ=bm.L_OCC, free=bm.L_FREE, pix_n=PIX_N):
    words = np.asarray(tab, np.int64).reshape(-1, 2).astype(np.uint32)
    out = bm.fetch_core(words, img_beats, en, pix_n, occ, free)
    return out.view(np.uint8).reshape(np.asarray(tab).shape[:2]).astype(np.int64)


EVIDENCE = [(bm.L_OCC, bm.L_FREE), (63, -64), (6, -14), (0, 0), (1, -1)]
EN = [0xF, 0x5, 0xE, 0x0, 0x9]


def _random_frames(stalls, seed):
    rng = np.random.default_rng(seed)
    t, want, loads = tb(), [], []
    for k, ((ih, iw), (gh, gw)) in enumerate([((6, 8), (7, 9)), ((8, 8), (3, 20)), ((4, 5), (10, 4))]):
        img = image(rng, ih, iw)
        tab = table(rng, gh, gw, ih * iw + 8)
        occ, free = EVIDENCE[(k + seed) % len(EVIDENCE)]
        en = EN[(k + seed) % len(EN)] if k else 0xF
        t.frame(img, img_cfg(ih, en), port="s_img_axis")
        t.frame(tab, tab_cfg(gh, occ, free), port="s_tab_axis").expect(gh, gw)
        want.append(model(tab, pixels(img), en, occ, free))
        loads.append(ih * iw)
    res = t.run(stalls, seed=seed)
    assert_stream(res, want, stalls=stalls)
    assert res.final["err_sof"] == 0 and res.final["err_ovf"] == 0
    if stalls[0] == "none":
        # one pixel per clock while loading: the phase turns to FETCH right after the last pixel
        ph = res.watch["fetch_phase"]
        rises = ph[ph[:, 1] == 1, 0]
        assert (rises - res.sof_cycles["s_img_axis"] == np.array(loads)).all(), (rises, res.sof_cycles)
    if all(s == "none" for s in stalls):
        # latency: table SOF handshake to its output beat
        lat = res.cycles["m_axis"][:, 0] - res.sof_cycles["s_tab_axis"]
        assert (lat == LATENCY).all(), lat


MIXES = SMOKE3 + [("none", "random", "periodic"), ("random", "none", "random")]


@pytest.mark.parametrize("stalls", MIXES, ids=stall_id)
def test_random_frames(stalls):
    _random_frames(stalls, seed=len(stall_id(stalls)))


@pytest.mark.slow
def test_random_frames_every_stall_mix(stalls3):
    _random_frames(stalls3, seed=7)


@pytest.mark.parametrize("stalls", [("none", "none", "none"), ("random", "random", "random")], ids=stall_id)
def test_malformed_frames(stalls):
    rng = np.random.default_rng(11)
    t, want = tb(), []
    # 0: stray beats before the image's SOF and before the table's
    img, tab = image(rng, 4, 4), table(rng, 3, 5, 20)
    t.beats(np.concatenate([[[5, 0, 0], [0, 0, 1], [9, 0, 0]], frames_to_beats(pixels(img).reshape(4, 4))]),
            img_cfg(4), port="s_img_axis")
    stray = np.array([[int(v), 0, 0] for v in table(rng, 1, 2, 16).ravel()[:2]])
    t.beats(np.concatenate([stray, frames_to_beats(pack(tab))]), tab_cfg(3), port="s_tab_axis").expect(3, 5)
    want.append(model(tab, pixels(img), 0xF))
    # 1: an image of 121 x 160 = 19 360 pixels into the 19 200-pixel store (the last 160 are not
    #    stored), the table reading around the store's end
    img, tab = image(rng, 121, 160), table(rng, 6, 8, 16)
    tab = (tab & ~0x3FFFFF) | rng.integers(PIX_N - 100, PIX_N + 160, tab.shape)
    t.frame(img, img_cfg(121), port="s_img_axis").frame(tab, tab_cfg(6), port="s_tab_axis").expect(6, 8)
    want.append(model(tab, pixels(img), 0xF))
    # 2: an image restarted by a SOF after 3 of its 5 lines: the second one counts
    part, img, tab = image(rng, 3, 8), image(rng, 5, 8), table(rng, 5, 6, 44)
    t.beats(frames_to_beats(pixels(part).reshape(3, 8)), img_cfg(5, 0x3), port="s_img_axis")
    t.frame(img, img_cfg(5, 0xD), port="s_img_axis").frame(tab, tab_cfg(5), port="s_tab_axis").expect(5, 6)
    want.append(model(tab, pixels(img), 0xD))
    # 3: a table restarted by a SOF after its first line (settings captured again at it); the
    #    cut frame's line leaves as it came, beat for beat (blank: the restart comes after
    #    the cut line's status sample)
    img, part, tab = image(rng, 6, 6), table(rng, 1, 5, 40), table(rng, 3, 5, 40)
    t.frame(img, img_cfg(6), port="s_img_axis")
    b = frames_to_beats(pack(part))
    t.beats(b, tab_cfg(3, 20, -3), port="s_tab_axis").expect_beats(len(b))
    t.frame(tab, tab_cfg(3, 9, -12), port="s_tab_axis", blank=40).expect(3, 5)
    m = model(part, pixels(img), 0xF, 20, -3)
    want.append(np.stack([m.ravel(), b[:, 1], b[:, 2]], axis=1))
    want.append(model(tab, pixels(img), 0xF, 9, -12))
    # 4: clean again
    img, tab = image(rng, 2, 8), table(rng, 2, 2, 16)
    t.frame(img, img_cfg(2), port="s_img_axis").frame(tab, tab_cfg(2), port="s_tab_axis").expect(2, 2)
    want.append(model(tab, pixels(img), 0xF))
    res = t.run(stalls, seed=12)
    assert_stream(res, want)
    assert res.status["err_sof"].tolist() == [1, 0, 1, 0, 1, 0]
    assert res.status["err_ovf"].tolist() == [0, 1, 0, 0, 0, 0]
    assert res.status_cleared["err_sof"].tolist() == [0] * 6


def pack(tab):
    """H x W x 2 words -> the H x W 64-bit beats of the table port."""
    t = np.asarray(tab, np.int64)
    return t[..., 0] | (t[..., 1] << 32)


@pytest.mark.parametrize("stalls,lead", [(("none", "none", "none"), 0), (("random", "periodic", "random"), 1)],
                         ids=lambda v: str(v))
def test_tiny_frames_settings_per_frame(stalls, lead):
    rng = np.random.default_rng(21)
    t, want = tb(lead=lead), []
    for k, ((ih, iw), (gh, gw)) in enumerate([((1, 1), (1, 1)), ((1, 2), (2, 1)), ((2, 1), (1, 3)),
                                              ((1, 1), (1, 1)), ((1, 3), (1, 2))]):
        img = image(rng, ih, iw, p=0.5)
        tab = table(rng, gh, gw, ih * iw + 1)
        occ, free = EVIDENCE[k]
        t.frame(img, img_cfg(ih, EN[k] | 1), port="s_img_axis")
        t.frame(tab, tab_cfg(gh, occ, free), port="s_tab_axis").expect(gh, gw)
        want.append(model(tab, pixels(img), EN[k] | 1, occ, free))
    res = t.run(stalls, seed=22)
    assert_stream(res, want, stalls=stalls)


def test_equals_fetch_combine_on_a_belt_like_table():
    """The core's model on packed images is the host's fetch_combine (same kernel, same rule)."""
    rng = np.random.default_rng(31)
    cams = [(rng.random((6, 10)) < 0.3).astype(np.uint8) for _ in range(4)]
    cams[2] = None
    words, en = bm.pack_classified(cams)
    tab = table(rng, 8, 7, 66)
    t = tb()
    t.frame(unpack_lanes(words, 4, 8), img_cfg(6, en), port="s_img_axis")
    t.frame(tab, tab_cfg(8), port="s_tab_axis").expect(8, 7)
    res = t.run("none", seed=32)
    want = bm.fetch_combine(tab.astype(np.uint32), cams)
    assert_stream(res, [want.view(np.uint8).astype(np.int64)])
    assert en == 0b1011


@pytest.mark.slow
def test_full_size_frames(stalls3):
    """Two 120 x 160 images (four cameras) and 100 x 100 tables."""
    rng = np.random.default_rng(41)
    t, want = tb(), []
    for k in range(2):
        img, tab = image(rng, 120, 160, p=0.2), table(rng, 100, 100, 19300)
        t.frame(img, img_cfg(120, EN[k]), port="s_img_axis")
        t.frame(tab, tab_cfg(100), port="s_tab_axis").expect(100, 100)
        want.append(model(tab, pixels(img), EN[k], pix_n=19200))
    res = t.run(stalls3, seed=42)
    assert_stream(res, want, stalls=stalls3)
