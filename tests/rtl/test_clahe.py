"""RTL of ``tarmac_clahe`` against the golden model ``tarmac.models.clahe.ClaheModel``.

Through the declarative testbench (``tarmac.sim.clahe_rtl.clahe_tb`` on ``VideoTB``): every
output frame is compared whole, bit for bit, with the model run on the same frames,
settings and blanking (``assert_stream``: monitors silent, no stray beat, 1.00 pixel per
clock wherever nothing stalls). The default run uses the
small configuration (MAX 64x48, 16x16 tiles: the thesis's 4x3 tile grid at 1/16 scale);
the full-resolution CSQ sequence (1024x768, 256x256 tiles) runs once without stalls by
default and under the other stall mixes with ``-m slow``.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models.clahe import (
    FLAG_FLAT,
    FLAG_MALFORMED,
    FLAG_SHORT_BLANK,
    ClaheModel,
    build_clocks,
    clear_clocks,
    clip_factor,
    grid,
)
from tarmac.sim.check import STALLS2, assert_stream, mismatch, stall_id
from tarmac.sim.clahe_rtl import clahe_tb, min_gap, parameters, reset_wait, run_tb, settings

pytestmark = pytest.mark.rtl

SMALL = parameters(64, 48, 16, 16)
BIG = parameters(1024, 768, 256, 256)
NONE = ("none", "none")
CSQ = [f"thermal_raw16/thermimage_csq1024_frame0000{i}.png" for i in (1, 2, 3)]


# --------------------------------------------------------------------------- helpers


def add(tb, f, *, clip, smooth=0, flat_bins=0, blank=None, writes=()):
    """Queue a well-formed frame (announced at its own size) and expect it back."""
    h, w = f.shape
    tb.frame(f, settings(w, h, clip, smooth, flat_bins), blank=blank, writes=writes)
    tb.expect(h, w)
    return tb


def add_beats(tb, beats, *, width, height, clip, blank=None, expect_beats=0):
    """Queue raw beats announced as ``width`` x ``height``; ``expect_beats`` raw outputs."""
    tb.beats(beats, settings(width, height, clip), blank=blank)
    if expect_beats:
        tb.expect_beats(expect_beats)
    return tb


def outputs(res):
    return res.frames["m_axis"]


def err(res):
    return res.status["status_err"]


def hdr_frame(rng, h, w):
    """Random HDR thermal-like frame: an offset, a smooth scene, noise, hot/dead pixels."""
    base = int(rng.integers(0, 40000))
    span = int(rng.choice([300, 3000, 20000]))
    yy, xx = np.mgrid[0:h, 0:w]
    scene = np.sin(xx / rng.uniform(3, 12) + rng.uniform(0, 6)) * np.cos(yy / rng.uniform(3, 12))
    img = base + span * (scene + 1) / 2 + rng.normal(0, span * 0.05, (h, w))
    hot = rng.random((h, w)) < 0.01
    img[hot] = rng.integers(0, 65536, hot.sum())
    return np.clip(img, 0, 65535).astype(np.uint16)


def csq_crops(shared_data, h=48, w=64):
    """The three CSQ frames, each cut to the same h x w window (the hand and the object)."""
    frames = [cv2.imread(str(shared_data(p)), cv2.IMREAD_UNCHANGED) for p in CSQ]
    assert all(f is not None and f.dtype == np.uint16 for f in frames)
    return [np.ascontiguousarray(f[300:300 + h * 4:4, 400:400 + w * 4:4]) for f in frames]


def model_for(params):
    return ClaheModel(params["TILE_W"], params["TILE_H"], params["MAX_W"], params["MAX_H"])


# --------------------------------------------------------------------------- random HDR


def test_random_hdr_sequence(stalls2):
    """Five random HDR frames: sizes on and off the tile grid, a grid change, smoothing."""
    stalls = stalls2
    idx = STALLS2.index(stalls)
    rng = np.random.default_rng(100 + idx)
    sizes = [(48, 64), (48, 64), (37, 50), (24, 40), (24, 40)]
    clips = [clip_factor(50, 8), clip_factor(100, 32), clip_factor(20, 4), 256, clip_factor(100, 64)]
    smooth = [0, 2, 1, 0, 3]
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    for k, ((h, w), c, s) in enumerate(zip(sizes, clips, smooth)):
        f = hdr_frame(rng, h, w)
        blank = reset_wait(SMALL) if k == 0 else min_gap(SMALL, *sizes[k - 1][::-1])
        add(tb, f, clip=c, smooth=s, blank=blank)
        expected.append(model.frame(f, clip=c, smooth=s, flat_bins=0))
    res = run_tb(tb, SMALL, stalls=stalls, seed=idx)
    assert_stream(res, expected, stalls=stalls)
    assert res.final["status_err"] == 0
    assert res.final["status_lut_valid"] == 1 and res.final["status_busy"] == 0


def test_one_pixel_per_clock():
    """Without stalls every frame streams at exactly 1.00 pixel per clock."""
    rng = np.random.default_rng(7)
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    for k in range(3):
        f = hdr_frame(rng, 48, 64)
        add(tb, f, clip=clip_factor(50, 16), blank=reset_wait(SMALL) if k == 0 else min_gap(SMALL, 64, 48))
        expected.append(model.frame(f, clip=clip_factor(50, 16), flat_bins=0))
    res = run_tb(tb, SMALL)
    assert_stream(res, expected, stalls=NONE)  # exactly 48*64 clocks per frame
    for k, (first, last) in enumerate(res.cycles["m_axis"]):
        assert (last - first + 1) == 48 * 64, f"frame {k}: {last - first + 1} clocks for {48 * 64} pixels"
    # latency: input SOF handshake to output SOF beat
    lat = res.cycles["m_axis"][:, 0] - res.sof_cycles["s_axis"]
    assert list(lat) == [10, 10, 10]


# --------------------------------------------------------------------------- blanking


def test_build_clocks_and_blanking_boundary():
    """Busy time equals the formula; blanking of exactly the build time is enough, one less is not.

    After the short one: flag, previous LUTs kept, the next frame's histograms are dirty (no
    commit), and two frames later the core is back to normal.
    """
    rng = np.random.default_rng(11)
    frames = [hdr_frame(rng, 48, 64) for _ in range(6)]
    b12 = build_clocks(12)
    # blank b: exactly b idle input clocks between the last pixel and the next SOF
    blanks = [reset_wait(SMALL), b12, b12 - 1, b12 + 11, b12 + 11, b12 + 11]
    ok = [True, True, False, True, True, True]
    c = clip_factor(80, 16)
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    for f, b, o in zip(frames, blanks, ok):
        add(tb, f, clip=c, blank=b)
        expected.append(model.frame(f, clip=c, flat_bins=0, blank_ok=o))
    res = run_tb(tb, SMALL)
    assert_stream(res, expected, stalls=NONE)
    sof = res.sof_cycles["s_axis"]
    idle = sof[1:] - (sof[:-1] + 64 * 48 - 1) - 1
    assert idle[0] == b12 and idle[1] == b12 - 1, f"idle clocks {idle}"
    edges = res.watch["status_busy"]
    rises = edges[edges[:, 1] == 1, 0]
    falls = edges[edges[:, 1] == 0, 0]
    # first record is the reset clear (busy already high when recording starts)
    mt = grid(64, 48, 16, 16)
    assert falls[0] - 1 <= clear_clocks(mt[0] * mt[1]) <= falls[0] + 8
    durations = falls[1:] - rises[1:len(falls)]
    assert durations[0] == b12, f"build of frame 0 took {durations[0]} clocks, formula {b12}"
    assert err(res)[1] == 0 and err(res)[2] & FLAG_SHORT_BLANK
    assert model.flags & FLAG_SHORT_BLANK


def test_short_blanking_under_stalls():
    """Blanking far too short under random stalls: no hang, flag, LUTs kept, then recovery."""
    rng = np.random.default_rng(12)
    frames = [hdr_frame(rng, 24, 40) for _ in range(7)]
    b6 = build_clocks(6)
    blanks = [reset_wait(SMALL), b6 + 201, 11, None, b6 + 401, b6 + 401, b6 + 401]  # None: back to back
    ok = [True, True, False, False, True, True, True]
    c = clip_factor(60, 16)
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    for f, b, o in zip(frames, blanks, ok):
        add(tb, f, clip=c, blank=b)
        expected.append(model.frame(f, clip=c, flat_bins=0, blank_ok=o))
    res = run_tb(tb, SMALL, stalls=("random", "random"), seed=5)
    assert_stream(res, expected)
    assert res.final["status_err"] & FLAG_SHORT_BLANK
    assert res.final["status_lut_valid"] == 1


# --------------------------------------------------------------------------- settings


def test_clip_change_mid_frame():
    """cfg_clip rewritten in the middle of frame 1 is captured at frame 2's SOF, not before."""
    rng = np.random.default_rng(13)
    frames = [hdr_frame(rng, 48, 64) for _ in range(4)]
    lo, hi = clip_factor(0, 1), clip_factor(100, 64)
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    clips_seen = [lo, lo, hi, hi]  # what each frame's SOF captures
    for k, f in enumerate(frames):
        blank = reset_wait(SMALL) if k == 0 else min_gap(SMALL, 64, 48)
        if k == 1:  # cfg_clip := hi once 24 of its 48 rows have been accepted
            add(tb, f, clip=lo, blank=blank, writes=[(64 * 24, {"cfg_clip": hi})])
        else:  # frames 2, 3: cfg_clip already hi (not rewritten: the pins hold it)
            add(tb, f, clip=lo if k == 0 else hi, blank=blank)
        expected.append(model.frame(f, clip=clips_seen[k], flat_bins=0))
    res = run_tb(tb, SMALL)
    assert_stream(res, expected, stalls=NONE)
    # the change matters: a model that took it mid-frame 1 disagrees on frame 2
    other = model_for(SMALL)
    alt = [other.frame(f, clip=c, flat_bins=0) for f, c in zip(frames, [lo, hi, hi, hi])]
    assert (alt[2] != expected[2]).any()


def test_tiny_frames_and_held_settings():
    """1x1, 1xN, Nx1 frames; settings changed while the input is held back apply per frame."""
    rng = np.random.default_rng(14)
    shapes = [(1, 1), (1, 1), (1, 17), (1, 17), (13, 1), (13, 1), (3, 2), (3, 2), (1, 1)]
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    for k, (h, w) in enumerate(shapes):
        f = rng.integers(0, 65536, (h, w)).astype(np.uint16)
        c = int(rng.integers(256, 20000))
        s = int(k % 3)
        blank = reset_wait(SMALL) if k == 0 else min_gap(SMALL, *shapes[k - 1][::-1])
        add(tb, f, clip=c, smooth=s, blank=blank)
        expected.append(model.frame(f, clip=c, smooth=s, flat_bins=0))
    res = run_tb(tb, SMALL, stalls=("periodic", "random"), seed=3)
    assert_stream(res, expected)
    assert res.final["status_err"] == 0


# --------------------------------------------------------------------------- NUC flat frame


def test_nuc_flat_frame_keeps_contrast(shared_data):
    """A shutter (flat) frame mid-sequence is flagged; the frame after it keeps its contrast."""
    crops = csq_crops(shared_data)
    rng = np.random.default_rng(15)
    mean = int(np.mean(crops[0]))
    flat = np.clip(mean + rng.normal(0, 4, crops[0].shape), 0, 65535).astype(np.uint16)
    seq = [crops[0], crops[1], flat, crops[2], crops[0]]
    c = clip_factor(50, 64)
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    for k, f in enumerate(seq):
        add(tb, f, clip=c, flat_bins=4, blank=reset_wait(SMALL) if k == 0 else min_gap(SMALL, 64, 48))
        expected.append(model.frame(f, clip=c, flat_bins=4))
    res = run_tb(tb, SMALL, stalls=("random", "none"), seed=2)
    assert_stream(res, expected)
    assert res.final["status_err"] & FLAG_FLAT and model.flags & FLAG_FLAT
    after = outputs(res)[3].astype(float)
    # without detection the frame after the flat one is mapped by the flat frame's LUTs
    naive = model_for(SMALL)
    bad = [naive.frame(f, clip=c, flat_bins=0) for f in seq][3].astype(float)
    assert after.std() > 2 * bad.std(), (after.std(), bad.std())


# --------------------------------------------------------------------------- malformed


def _beats(frame, *, drop_user=False, early_last_row=None, late_last_row=None, cut=None):
    h, w = frame.shape
    out = []
    for y in range(h):
        for x in range(w):
            u = int(x == 0 and y == 0 and not drop_user)
            last = int(x == w - 1)
            if early_last_row == y and x == w - 3:
                last = 1
            if late_last_row == y and x == w - 1:
                last = 0
            out.append((int(frame[y, x]), u, last))
    return out[:cut] if cut is not None else out


def test_malformed_frames_recover():
    """Missing tuser, early and missing tlast, a frame cut short: no hang, flag, recovery.

    Pixels outside a frame are dropped; a malformed frame never commits; a frame cut short
    by the next SOF leaves that frame's histograms dirty (it does not commit either).
    """
    rng = np.random.default_rng(16)
    h, w = 24, 40
    f = [hdr_frame(rng, h, w) for _ in range(9)]
    c = clip_factor(50, 16)
    gap = min_gap(SMALL, w, h)
    big = clear_clocks(12) + 64
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    add(tb, f[0], clip=c, blank=reset_wait(SMALL))
    expected.append(model.frame(f[0], clip=c, flat_bins=0))
    add(tb, f[1], clip=c, blank=gap)
    expected.append(model.frame(f[1], clip=c, flat_bins=0))
    # 1) a frame without tuser: every beat is dropped
    add_beats(tb, _beats(f[2], drop_user=True), width=w, height=h, clip=c, blank=gap)
    model.flags |= FLAG_MALFORMED
    # 2) early tlast in row 5 (two pixels short): tlast is trusted, so the two pixels left
    # of that source row form a row of their own, the frame's last row is the source's
    # second last, and the source's last row lies outside any frame (dropped). No commit.
    add_beats(tb, _beats(f[3], early_last_row=5), width=w, height=h, clip=c, blank=gap,
              expect_beats=h * w - w)
    model.malformed(completed=True)
    add(tb, f[4], clip=c, blank=big)
    expected += [None, model.frame(f[4], clip=c, flat_bins=0)]
    # 3) missing tlast in row 7 (the core wraps by count), then the real frame
    add_beats(tb, _beats(f[5], late_last_row=7), width=w, height=h, clip=c, blank=gap,
              expect_beats=h * w)
    model.malformed(completed=True)
    add(tb, f[6], clip=c, blank=big)
    expected += [None, model.frame(f[6], clip=c, flat_bins=0)]
    # 4) a frame cut short by the next start of frame (queued back to back)
    add_beats(tb, _beats(f[7], cut=w * 10), width=w, height=h, clip=c, blank=gap,
              expect_beats=w * 10)
    model.malformed(completed=False)
    add(tb, f[8], clip=c, blank=None)
    expected += [None, model.frame(f[8], clip=c, flat_bins=0)]
    add(tb, f[0], clip=c, blank=big)
    expected.append(model.frame(f[0], clip=c, flat_bins=0))
    add(tb, f[1], clip=c, blank=gap)
    expected.append(model.frame(f[1], clip=c, flat_bins=0))
    res = run_tb(tb, SMALL, stalls=("random", "periodic"), seed=9)
    # the malformed outputs: pixels are mapped, their count and the tlast flags are checked
    raw = [o for o in outputs(res) if o.ndim == 2 and o.shape[1] == 3 and o.dtype != np.uint8]
    assert len(raw) == 3 and [len(r) for r in raw] == [h * w - w, h * w, w * 10]
    assert raw[0][5 * w + w - 3, 2] == 1, "early tlast passed through as end of row"
    assert_stream(res, expected)
    assert res.final["status_err"] & FLAG_MALFORMED
    assert res.final["status_lut_valid"] == 1


# --------------------------------------------------------------------------- real frames


@pytest.mark.parametrize("stalls", [("periodic", "random"), NONE], ids=stall_id)
def test_csq_crops_sequence(shared_data, stalls):
    """The three CSQ frames (64x48 windows) twice over: the LUT hand-over on real data."""
    crops = csq_crops(shared_data)
    seq = crops + crops
    c = clip_factor(50, 64)
    model = model_for(SMALL)
    expected = [model.frame(f, clip=c, flat_bins=4) for f in seq]
    res = run_tb(_with_flat(seq, c), SMALL, stalls=stalls, seed=4)
    assert_stream(res, expected, stalls=stalls)
    assert res.final["status_err"] == 0
    assert np.ptp(outputs(res)[-1]) > 150  # equalised, not the linear start-up mapping


def _with_flat(seq, c, params=SMALL, flat_bins=4):
    tb = clahe_tb(params)
    for k, f in enumerate(seq):
        h, w = f.shape
        add(tb, f, clip=c, flat_bins=flat_bins, blank=reset_wait(params) if k == 0 else min_gap(params, w, h))
    return tb


def _full_res(shared_data, stalls):
    frames = [cv2.imread(str(shared_data(p)), cv2.IMREAD_UNCHANGED) for p in CSQ]
    c = clip_factor(50, 64)
    model = model_for(BIG)
    expected = [model.frame(f, clip=c, flat_bins=4) for f in frames]
    res = run_tb(_with_flat(frames, c, BIG), BIG, stalls=stalls, seed=1)
    assert_stream(res, expected, stalls=stalls)  # no stall: exactly 1024*768 clocks a frame
    assert res.final["status_err"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("stalls", STALLS2, ids=[stall_id(s) for s in STALLS2])
def test_csq_full_resolution(shared_data, stalls):
    """1024x768 CSQ frames, 256x256 tiles (4x3, thesis §4.2.2.2), three frames (a build of its own:
    slow; the default run has the CSQ frames in 64x48 windows)."""
    _full_res(shared_data, stalls)


def test_stage_rtl_backend_equals_model(shared_data):
    """``tarmac.stages.run("clahe", ...)`` (what ``tarmac enhance --backend rtl`` runs)."""
    from tarmac import stages

    crops = csq_crops(shared_data)
    settings = {"clip": clip_factor(50, 64), "smooth": 1, "flat_bins": 4, "tile": 16}
    want, info_m = stages.run("clahe", {"frames": crops}, settings, backend="model")
    got, info_r = stages.run("clahe", {"frames": crops}, settings, backend="rtl")
    for k, (g, w) in enumerate(zip(got, want)):
        assert (msg := mismatch(g, w, f"frame {k}")) is None, msg
    assert info_r["flags"] == info_m["flags"] == 0


def test_size_out_of_range_is_clamped_and_flagged():
    """cfg_width beyond MAX_W (and a zero height) : clamped, flagged, no commit, no hang."""
    rng = np.random.default_rng(17)
    f = [hdr_frame(rng, 24, 40) for _ in range(3)]
    c = clip_factor(50, 16)
    big = clear_clocks(12) + 64
    tb, model, expected = clahe_tb(SMALL), model_for(SMALL), []
    add(tb, f[0], clip=c, blank=reset_wait(SMALL))
    expected.append(model.frame(f[0], clip=c, flat_bins=0))
    # 24 rows of 40 with tlast, announced as 100 wide (MAX_W is 64): every row ends early
    add_beats(tb, _beats(f[1]), width=100, height=24, clip=c, blank=min_gap(SMALL, 40, 24),
              expect_beats=24 * 40)
    model.malformed(completed=True)
    # a zero height is one row: 40 beats, then the rest lies outside any frame
    add_beats(tb, _beats(f[1])[:80], width=40, height=0, clip=c, blank=big, expect_beats=40)
    model.malformed(completed=True)
    add(tb, f[2], clip=c, blank=big)
    expected += [None, None, model.frame(f[2], clip=c, flat_bins=0)]
    res = run_tb(tb, SMALL, stalls=("random", "random"), seed=8)
    assert_stream(res, expected)
    assert err(res)[1] & FLAG_MALFORMED
