"""RTL of ``tarmac_clahe`` against the golden model ``tarmac.models.clahe.ClaheModel``.

Every output frame is compared whole, bit for bit, with the model run on the same frames,
settings and blanking; the stream monitors must stay silent. The default run uses the
small configuration (MAX 64x48, 16x16 tiles: the thesis's 4x3 tile grid at 1/16 scale);
the full-resolution CSQ sequence (1024x768, 256x256 tiles) runs once without stalls by
default and under the other stall mixes with ``-m slow``.
"""

from __future__ import annotations

import itertools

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
from tarmac.sim.axis import STALL_KINDS
from tarmac.sim.clahe_rtl import ClaheScript, min_gap, parameters, reset_wait, run_script

pytestmark = pytest.mark.rtl

SMALL = parameters(64, 48, 16, 16)
BIG = parameters(1024, 768, 256, 256)
STALLS = list(itertools.product(STALL_KINDS, repeat=2))
CSQ = [f"thermal_raw16/thermimage_csq1024_frame0000{i}.png" for i in (1, 2, 3)]


# --------------------------------------------------------------------------- helpers


def first_diff(got, want, what):
    if got.shape != want.shape:
        return f"{what}: shape {got.shape} != {want.shape}"
    bad = np.argwhere(got != want)
    if bad.size == 0:
        return None
    y, x = (int(v) for v in bad[0])
    return f"{what}: {len(bad)} pixels differ; first at x={x}, y={y}: rtl {got[y, x]}, model {want[y, x]}"


def assert_outputs(res, expected, skip=()):
    assert res["errors"] == "", f"stream monitor/sink errors:\n{res['errors']}"
    assert len(res["outputs"]) == len(expected)
    for k, (got, want) in enumerate(zip(res["outputs"], expected)):
        if k in skip or want is None:
            continue
        msg = first_diff(got, want, f"frame {k}")
        assert msg is None, msg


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


@pytest.mark.parametrize("stalls", STALLS, ids=["-".join(s) for s in STALLS])
def test_random_hdr_sequence(stalls):
    """Five random HDR frames: sizes on and off the tile grid, a grid change, smoothing."""
    idx = STALLS.index(stalls)
    rng = np.random.default_rng(100 + idx)
    sizes = [(48, 64), (48, 64), (37, 50), (24, 40), (24, 40)]
    clips = [clip_factor(50, 8), clip_factor(100, 32), clip_factor(20, 4), 256, clip_factor(100, 64)]
    smooth = [0, 2, 1, 0, 3]
    script, model, expected = ClaheScript(), model_for(SMALL), []
    for k, ((h, w), c, s) in enumerate(zip(sizes, clips, smooth)):
        f = hdr_frame(rng, h, w)
        gap = reset_wait(SMALL) if k == 0 else min_gap(SMALL, *sizes[k - 1][::-1])
        script.frame(f, clip=c, smooth=s, flat_bins=0, gap=gap)
        expected.append(model.frame(f, clip=c, smooth=s, flat_bins=0))
    res = run_script(script, SMALL, stalls=stalls, seed=idx)
    assert_outputs(res, expected)
    assert res["status_final"] == 0
    assert res["lut_valid"] == 1


def test_one_pixel_per_clock():
    """Without stalls every frame streams at exactly 1.00 pixel per clock."""
    rng = np.random.default_rng(7)
    script, model, expected = ClaheScript(), model_for(SMALL), []
    for k in range(3):
        f = hdr_frame(rng, 48, 64)
        script.frame(f, clip=clip_factor(50, 16), gap=reset_wait(SMALL) if k == 0 else min_gap(SMALL, 64, 48))
        expected.append(model.frame(f, clip=clip_factor(50, 16), flat_bins=0))
    res = run_script(script, SMALL)
    assert_outputs(res, expected)
    for k, (first, last) in enumerate(res["cycles"]):
        assert (last - first + 1) == 48 * 64, f"frame {k}: {last - first + 1} clocks for {48 * 64} pixels"
    # latency: input SOF handshake to output SOF beat
    lat = res["cycles"][:, 0] - res["sof_cycles"]
    assert list(lat) == [9, 9, 9]


# --------------------------------------------------------------------------- blanking


def test_build_clocks_and_blanking_boundary():
    """Busy time equals the formula; blanking of exactly the build time is enough, one less is not.

    After the short one: flag, previous LUTs kept, the next frame's histograms are dirty (no
    commit), and two frames later the core is back to normal.
    """
    rng = np.random.default_rng(11)
    frames = [hdr_frame(rng, 48, 64) for _ in range(6)]
    b12 = build_clocks(12)
    # tb gap g gives g + 1 idle input clocks between the last pixel and the next SOF
    gaps = [reset_wait(SMALL), b12 - 1, b12 - 2, b12 + 10, b12 + 10, b12 + 10]
    ok = [True, True, False, True, True, True]
    c = clip_factor(80, 16)
    script, model, expected = ClaheScript(), model_for(SMALL), []
    for f, g, o in zip(frames, gaps, ok):
        script.frame(f, clip=c, gap=g)
        expected.append(model.frame(f, clip=c, flat_bins=0, blank_ok=o))
    res = run_script(script, SMALL)
    assert_outputs(res, expected)
    sof = res["sof_cycles"]
    idle = sof[1:] - (sof[:-1] + 64 * 48 - 1) - 1
    assert idle[0] == b12 and idle[1] == b12 - 1, f"idle clocks {idle}"
    edges = res["busy"]
    rises = edges[edges[:, 1] == 1, 0]
    falls = edges[edges[:, 1] == 0, 0]
    # first record is the reset clear (busy already high when recording starts)
    mt = grid(64, 48, 16, 16)
    assert falls[0] - 1 <= clear_clocks(mt[0] * mt[1]) <= falls[0] + 8
    durations = falls[1:] - rises[1:len(falls)]
    assert durations[0] == b12, f"build of frame 0 took {durations[0]} clocks, formula {b12}"
    assert res["status"][1] == 0 and res["status"][2] & FLAG_SHORT_BLANK
    assert model.flags & FLAG_SHORT_BLANK


def test_short_blanking_under_stalls():
    """Blanking far too short under random stalls: no hang, flag, LUTs kept, then recovery."""
    rng = np.random.default_rng(12)
    frames = [hdr_frame(rng, 24, 40) for _ in range(7)]
    b6 = build_clocks(6)
    gaps = [reset_wait(SMALL), b6 + 200, 10, -1, b6 + 400, b6 + 400, b6 + 400]
    ok = [True, True, False, False, True, True, True]
    c = clip_factor(60, 16)
    script, model, expected = ClaheScript(), model_for(SMALL), []
    for f, g, o in zip(frames, gaps, ok):
        script.frame(f, clip=c, gap=g)
        expected.append(model.frame(f, clip=c, flat_bins=0, blank_ok=o))
    res = run_script(script, SMALL, stalls=("random", "random"), seed=5)
    assert_outputs(res, expected)
    assert res["status_final"] & FLAG_SHORT_BLANK
    assert res["lut_valid"] == 1


# --------------------------------------------------------------------------- settings


def test_clip_change_mid_frame():
    """cfg_clip rewritten in the middle of frame 1 is captured at frame 2's SOF, not before."""
    rng = np.random.default_rng(13)
    frames = [hdr_frame(rng, 48, 64) for _ in range(4)]
    lo, hi = clip_factor(0, 1), clip_factor(100, 64)
    script, model, expected = ClaheScript(), model_for(SMALL), []
    clips_seen = [lo, lo, hi, hi]  # what each frame's SOF captures
    for k, f in enumerate(frames):
        gap = reset_wait(SMALL) if k == 0 else min_gap(SMALL, 64, 48)
        if k == 1:
            script.frame(f, clip=lo, gap=gap, mid=64 * 24, mid_clip=hi)
        elif k >= 2:
            script.frame(f, clip=hi, gap=gap)  # cfg already hi: rewritten with the same value
        else:
            script.frame(f, clip=lo, gap=gap)
        expected.append(model.frame(f, clip=clips_seen[k], flat_bins=0))
    res = run_script(script, SMALL)
    assert_outputs(res, expected)
    # the change matters: a model that took it mid-frame 1 disagrees on frame 2
    other = model_for(SMALL)
    alt = [other.frame(f, clip=c, flat_bins=0) for f, c in zip(frames, [lo, hi, hi, hi])]
    assert (alt[2] != expected[2]).any()


def test_tiny_frames_and_held_settings():
    """1x1, 1xN, Nx1 frames; settings changed while the input is held back apply per frame."""
    rng = np.random.default_rng(14)
    shapes = [(1, 1), (1, 1), (1, 17), (1, 17), (13, 1), (13, 1), (3, 2), (3, 2), (1, 1)]
    script, model, expected = ClaheScript(), model_for(SMALL), []
    for k, (h, w) in enumerate(shapes):
        f = rng.integers(0, 65536, (h, w)).astype(np.uint16)
        c = int(rng.integers(256, 20000))
        s = int(k % 3)
        gap = reset_wait(SMALL) if k == 0 else min_gap(SMALL, *shapes[k - 1][::-1])
        script.frame(f, clip=c, smooth=s, gap=gap)
        expected.append(model.frame(f, clip=c, smooth=s, flat_bins=0))
    res = run_script(script, SMALL, stalls=("periodic", "random"), seed=3)
    assert_outputs(res, expected)
    assert res["status_final"] == 0


# --------------------------------------------------------------------------- NUC flat frame


def test_nuc_flat_frame_keeps_contrast(shared_data):
    """A shutter (flat) frame mid-sequence is flagged; the frame after it keeps its contrast."""
    crops = csq_crops(shared_data)
    rng = np.random.default_rng(15)
    mean = int(np.mean(crops[0]))
    flat = np.clip(mean + rng.normal(0, 4, crops[0].shape), 0, 65535).astype(np.uint16)
    seq = [crops[0], crops[1], flat, crops[2], crops[0]]
    c = clip_factor(50, 64)
    script, model, expected = ClaheScript(), model_for(SMALL), []
    for k, f in enumerate(seq):
        script.frame(f, clip=c, flat_bins=4, gap=reset_wait(SMALL) if k == 0 else min_gap(SMALL, 64, 48))
        expected.append(model.frame(f, clip=c, flat_bins=4))
    res = run_script(script, SMALL, stalls=("random", "none"), seed=2)
    assert_outputs(res, expected)
    assert res["status_final"] & FLAG_FLAT and model.flags & FLAG_FLAT
    after = res["outputs"][3].astype(float)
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
    script, model, expected = ClaheScript(), model_for(SMALL), []
    script.frame(f[0], clip=c, gap=reset_wait(SMALL))
    expected.append(model.frame(f[0], clip=c, flat_bins=0))
    script.frame(f[1], clip=c, gap=gap)
    expected.append(model.frame(f[1], clip=c, flat_bins=0))
    # 1) a frame without tuser: every beat is dropped
    script.beats(_beats(f[2], drop_user=True), width=w, height=h, clip=c, gap=gap)
    model.flags |= FLAG_MALFORMED
    # 2) early tlast in row 5 (two pixels short): tlast is trusted, so the two pixels left
    # of that source row form a row of their own, the frame's last row is the source's
    # second last, and the source's last row lies outside any frame (dropped). No commit.
    script.beats(_beats(f[3], early_last_row=5), width=w, height=h, clip=c, gap=gap,
                 expect_beats=h * w - w)
    model.malformed(completed=True)
    script.frame(f[4], clip=c, gap=big)
    expected += [None, model.frame(f[4], clip=c, flat_bins=0)]
    # 3) missing tlast in row 7 (the core wraps by count), then the real frame
    script.beats(_beats(f[5], late_last_row=7), width=w, height=h, clip=c, gap=gap, expect_beats=h * w)
    model.malformed(completed=True)
    script.frame(f[6], clip=c, gap=big)
    expected += [None, model.frame(f[6], clip=c, flat_bins=0)]
    # 4) a frame cut short by the next start of frame
    script.beats(_beats(f[7], cut=w * 10), width=w, height=h, clip=c, gap=gap, expect_beats=w * 10)
    model.malformed(completed=False)
    script.frame(f[8], clip=c, gap=-1)
    expected += [None, model.frame(f[8], clip=c, flat_bins=0)]
    script.frame(f[0], clip=c, gap=big)
    expected.append(model.frame(f[0], clip=c, flat_bins=0))
    script.frame(f[1], clip=c, gap=gap)
    expected.append(model.frame(f[1], clip=c, flat_bins=0))
    res = run_script(script, SMALL, stalls=("random", "periodic"), seed=9)
    # the malformed outputs: pixels are mapped, their count and the tlast flags are checked
    raw = [o for o in res["outputs"] if o.ndim == 2 and o.shape[1] == 3 and o.dtype != np.uint8]
    assert len(raw) == 3
    assert raw[0][5 * w + w - 3, 2] == 1, "early tlast passed through as end of row"
    assert_outputs(res, expected)
    assert res["status_final"] & FLAG_MALFORMED
    assert res["lut_valid"] == 1


# --------------------------------------------------------------------------- real frames


@pytest.mark.parametrize("stalls", [("periodic", "random"), ("none", "none")], ids=["periodic-random", "none-none"])
def test_csq_crops_sequence(shared_data, stalls):
    """The three CSQ frames (64x48 windows) twice over: the LUT hand-over on real data."""
    crops = csq_crops(shared_data)
    seq = crops + crops
    c = clip_factor(50, 64)
    model = model_for(SMALL)
    expected = [model.frame(f, clip=c, flat_bins=4) for f in seq]
    res = run_script(_with_flat(seq, c), SMALL, stalls=stalls, seed=4)
    assert_outputs(res, expected)
    assert res["status_final"] == 0
    assert np.ptp(res["outputs"][-1]) > 150  # equalised, not the linear start-up mapping


def _with_flat(seq, c, params=SMALL, flat_bins=4):
    script = ClaheScript()
    for k, f in enumerate(seq):
        h, w = f.shape
        script.frame(f, clip=c, flat_bins=flat_bins, gap=reset_wait(params) if k == 0 else min_gap(params, w, h))
    return script


def _full_res(shared_data, stalls):
    frames = [cv2.imread(str(shared_data(p)), cv2.IMREAD_UNCHANGED) for p in CSQ]
    c = clip_factor(50, 64)
    model = model_for(BIG)
    expected = [model.frame(f, clip=c, flat_bins=4) for f in frames]
    res = run_script(_with_flat(frames, c, BIG), BIG, stalls=stalls, seed=1)
    assert_outputs(res, expected)
    assert res["status_final"] == 0
    if stalls == ("none", "none"):
        for first, last in res["cycles"]:
            assert last - first + 1 == 1024 * 768


def test_csq_full_resolution(shared_data):
    """1024x768 CSQ frames, 256x256 tiles (4x3, thesis §4.2.2.2), three frames, no stalls."""
    _full_res(shared_data, ("none", "none"))


@pytest.mark.slow
@pytest.mark.parametrize("stalls", [s for s in STALLS if s != ("none", "none")],
                         ids=["-".join(s) for s in STALLS if s != ("none", "none")])
def test_csq_full_resolution_stalls(shared_data, stalls):
    _full_res(shared_data, stalls)


def test_stage_rtl_backend_equals_model(shared_data):
    """``tarmac.stages.run("clahe", ...)`` (what ``tarmac enhance --backend rtl`` runs)."""
    from tarmac import stages

    crops = csq_crops(shared_data)
    settings = {"clip": clip_factor(50, 64), "smooth": 1, "flat_bins": 4, "tile": 16}
    want, info_m = stages.run("clahe", {"frames": crops}, settings, backend="model")
    got, info_r = stages.run("clahe", {"frames": crops}, settings, backend="rtl")
    for k, (g, w) in enumerate(zip(got, want)):
        assert (msg := first_diff(g, w, f"frame {k}")) is None, msg
    assert info_r["flags"] == info_m["flags"] == 0


def test_size_out_of_range_is_clamped_and_flagged():
    """cfg_width beyond MAX_W (and a zero height) : clamped, flagged, no commit, no hang."""
    rng = np.random.default_rng(17)
    f = [hdr_frame(rng, 24, 40) for _ in range(3)]
    c = clip_factor(50, 16)
    big = clear_clocks(12) + 64
    script, model, expected = ClaheScript(), model_for(SMALL), []
    script.frame(f[0], clip=c, gap=reset_wait(SMALL))
    expected.append(model.frame(f[0], clip=c, flat_bins=0))
    # 24 rows of 40 with tlast, announced as 100 wide (MAX_W is 64): every row ends early
    script.beats(_beats(f[1]), width=100, height=24, clip=c, gap=min_gap(SMALL, 40, 24),
                 expect_beats=24 * 40)
    model.malformed(completed=True)
    # a zero height is one row: 40 beats, then the rest lies outside any frame
    script.beats(_beats(f[1])[:80], width=40, height=0, clip=c, gap=big, expect_beats=40)
    model.malformed(completed=True)
    script.frame(f[2], clip=c, gap=big)
    expected += [None, None, model.frame(f[2], clip=c, flat_bins=0)]
    res = run_script(script, SMALL, stalls=("random", "random"), seed=8)
    assert_outputs(res, expected)
    assert res["status"][1] & FLAG_MALFORMED
