"""RTL of ``tarmac_harris`` against ``tarmac.models.harris``, bit for bit.

Checked in every case: the response stream (whole frames, first mismatch with coordinates),
every result-bank read made during the run (the reader reads one tile per clock all the time,
so frame N's published results are checked while N+1 is being written: a half-written bank
would show), the published frame count and grid, the stream monitors. Default runs use small
frames (MAX 40x30, 8x8 tiles); full-size real images are `slow`.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models import harris as hm
from tarmac.sim.check import STALLS2, assert_stream, frames_to_beats
from tarmac.sim.harris_rtl import (
    bank_mismatches,
    expected_points,
    harris_tb,
    model_descriptors,
    parameters,
    run,
    settings,
    stream_words,
)

pytestmark = pytest.mark.rtl

SMALL = parameters(40, 30, 3)
SMALL_NMS = parameters(40, 30, 3, nms=1)
SMALL_NMS_K4 = parameters(40, 30, 3, nms=1, k_best=4)
# every stall mix without NMS; with NMS (its own window, same unit) three of them
CASES = [(SMALL, s) for s in STALLS2] + \
        [(SMALL_NMS, s) for s in (("none", "none"), ("random", "random"), ("periodic", "random"))] + \
        [(SMALL_NMS_K4, s) for s in (("none", "none"), ("random", "random"), ("random", "periodic"))]
REAL = [("homography_oxford_graf/graf/img1.png", 0), ("ir_vis_roadscene/ir/FLIR_00006.jpg", 0),
        ("stereo_middlebury", 1)]


def script(params, imgs, thresholds=None, scramble=True, build_args=()):
    """A testbench with the frames queued and their response streams expected."""
    tb = harris_tb(params, scramble=scramble, build_args=build_args)
    for k, img in enumerate(imgs):
        tb.frame(img, settings(img, hm.INT32_MIN if thresholds is None else thresholds[k]))
        tb.expect(*img.shape)
    return tb


def check_frames(res, imgs: list, params: dict, thresholds: list, stalls=None) -> list:
    """Response stream of each frame == model (and 1.00 beat/clock without stalls);
    returns the expected tile points per frame."""
    assert_stream(res, [stream_words(img, params) for img in imgs], "m_axis", stalls=stalls)
    return [expected_points(img, params, t) for img, t in zip(imgs, thresholds)]


def crop(img: np.ndarray, h: int, w: int, rng) -> np.ndarray:
    y = int(rng.integers(0, img.shape[0] - h + 1))
    x = int(rng.integers(0, img.shape[1] - w + 1))
    return np.ascontiguousarray(img[y:y + h, x:x + w])


def load_grey(shared_data, rel: str) -> np.ndarray:
    p = shared_data(rel)
    if p.is_dir():
        p = sorted(q for q in p.rglob("*.png"))[0]
    img = cv2.imread(str(p), cv2.IMREAD_GRAYSCALE)
    assert img is not None, p
    return img


def final(res, pin):
    return res.final[pin]


@pytest.mark.parametrize("params,stalls", CASES,
                         ids=[f"nms{p['NMS']}-k{p['K_BEST']}-{'-'.join(s)}" for p, s in CASES])
def test_random_frames(params, stalls):
    """Three random frames of three sizes with three thresholds, back to back."""
    rng = np.random.default_rng(hash(stalls) % 2**32)
    imgs = [rng.integers(0, 256, (30, 40), dtype=np.uint8),
            (rng.random((21, 33)) < 0.5).astype(np.uint8) * 255,   # hard corners everywhere
            rng.integers(0, 256, (17, 40), dtype=np.uint8)]
    # third frame: a threshold at the median of its tiles' best responses
    best = hm.tile_best(hm.response(imgs[2]), 3, 40, nms=bool(params["NMS"]))
    ok = best.response[best.in_frame()]   # (K = 1 points: a threshold some K-best slots pass)
    thr = [hm.INT32_MIN, 0, int(np.median(ok[ok > hm.INT32_MIN]))]
    res = run(script(params, imgs, thr), params, stalls=stalls, seed=3)
    expected = check_frames(res, imgs, params, thr)
    bad = bank_mismatches(res, params, expected)
    assert not bad, "\n".join(bad)
    assert final(res, "res_frame") == 3
    assert (final(res, "res_tiles_y"), final(res, "res_tiles_x")) == expected[-1].grid
    assert final(res, "err_frame") == 0
    # frame 1's results were read while frame 2 was written and frame 2's while 3 was
    fr = np.array([r[0] for r in res.reads["rd_data"]])
    assert (fr == 1).sum() > 100 and (fr == 2).sum() > 100
    if params["K_BEST"] > 1:   # some tiles hold fewer than K candidates after NMS
        assert any(0 < e.valid[e.in_frame()].sum() < e.in_frame().size for e in expected)
    assert any(e.valid.any() and not e.valid[e.in_frame()].all() for e in expected[2:]), \
        "the threshold case should keep some tiles and drop others"


def checkerboard(h: int, w: int, period: int) -> np.ndarray:
    y, x = np.mgrid[0:h, 0:w]
    return ((((y // period) + (x // period)) % 2) * 200 + 20).astype(np.uint8)


@pytest.mark.parametrize("params", [SMALL, SMALL_NMS_K4], ids=["k1", "nms1-k4"])
def test_ties_go_to_the_first_pixel(params):
    """A periodic pattern repeats the same response along rows and down columns: Algorithm 1
    keeps the first in raster order, inside a row segment and across the tile's rows (and
    the K-best lists order equal responses the same way)."""
    imgs = [checkerboard(30, 40, 3), checkerboard(30, 40, 2)]
    res = run(script(params, imgs), params, stalls=("random", "none"), seed=12)
    expected = check_frames(res, imgs, params, [hm.INT32_MIN] * 2)
    assert not bank_mismatches(res, params, expected)
    if params["K_BEST"] > 1:
        return
    for e, img in zip(expected, imgs):
        r = hm.response(img)
        t = e.tiles_x + 1                            # an inner tile: (1, 1)
        blk = r[8:16, 8:16]
        assert (blk == blk.max()).sum() > 1          # the tie exists
        assert (e.y[t], e.x[t]) == tuple(int(v) + 8 for v in np.argwhere(blk == blk.max())[0])


@pytest.mark.parametrize("params", [SMALL, SMALL_NMS_K4], ids=["k1", "nms1-k4"])
def test_throughput_one_pixel_per_clock(params):
    """Without stalls every frame takes exactly one clock per beat, first to last beat."""
    rng = np.random.default_rng(5)
    imgs = [rng.integers(0, 256, (30, 40), dtype=np.uint8) for _ in range(2)]
    res = run(script(params, imgs, scramble=False), params)
    expected = check_frames(res, imgs, params, [hm.INT32_MIN] * 2, stalls=("none", "none"))
    assert not bank_mismatches(res, params, expected)


@pytest.mark.parametrize("stalls", [("none", "none"), ("random", "random")], ids="-".join)
def test_real_image_crops(shared_data, stalls):
    rng = np.random.default_rng(11)
    imgs = [crop(load_grey(shared_data, rel), 30, 40, rng) for rel, _ in REAL]
    res = run(script(SMALL, imgs), SMALL, stalls=stalls, seed=4)
    expected = check_frames(res, imgs, SMALL, [hm.INT32_MIN] * 3, stalls=stalls)
    assert not bank_mismatches(res, SMALL, expected)
    assert final(res, "res_frame") == 3


@pytest.mark.parametrize("params", [SMALL, SMALL_NMS], ids=["nms0", "nms1"])
def test_tiny_frames_and_borders(params):
    """1x1 ... 5x5 and thin frames: no centre or a single one; settings per frame."""
    rng = np.random.default_rng(2)
    shapes = [(1, 1), (2, 2), (3, 3), (1, 40), (30, 1), (5, 5), (3, 40), (30, 3), (6, 9)]
    imgs = [rng.integers(0, 256, s, dtype=np.uint8) for s in shapes]
    res = run(script(params, imgs, [0] * len(imgs)), params, stalls=("random", "random"), seed=9)
    expected = check_frames(res, imgs, params, [0] * len(imgs))
    assert not bank_mismatches(res, params, expected)
    assert final(res, "res_frame") == len(imgs)
    # 6x9: one centre row band, one column band
    assert (final(res, "res_tiles_x"), final(res, "res_tiles_y")) == (1, 1)
    assert expected[0].grid == (0, 0) and expected[2].grid == ((1, 1) if not params["NMS"] else (0, 0))


@pytest.mark.parametrize("params", [SMALL, SMALL_NMS, SMALL_NMS_K4], ids=["nms0", "nms1", "nms1-k4"])
def test_malformed_frames_do_not_leak(params):
    """Junk before a SOF, a frame cut by the next SOF, misplaced tlast: flagged, no hang,
    the following frames exact, the cut frame never published."""
    rng = np.random.default_rng(8)
    a, c, d, e = (rng.integers(0, 256, (30, 40), dtype=np.uint8) for _ in range(4))
    b = rng.integers(0, 256, (30, 40), dtype=np.uint8)
    tb = harris_tb(params)
    tb.frame(a, settings(a)).expect(30, 40)
    junk = np.stack([rng.integers(0, 256, 25), np.zeros(25), rng.integers(0, 2, 25)], 1)
    tb.beats(junk)                                   # dropped: no frame is open
    tb.beats(frames_to_beats(b)[:500], settings(b))  # 12.5 rows, then frame c starts
    tb.expect_beats(500)
    tb.frame(c, settings(c)).expect(30, 40)
    bad_last = frames_to_beats(d)
    bad_last[7, 2] = 1                               # early tlast
    bad_last[39, 2] = 0                              # missing tlast
    tb.beats(bad_last, settings(d))                  # geometry kept by counting: a frame out
    tb.expect(30, 40)
    tb.frame(e, settings(e)).expect(30, 40)
    res = run(tb, params, stalls=("random", "periodic"), seed=6)
    # the cut frame's outputs are those of its first 500 pixels (outputs depend on the past only)
    cut = stream_words(b, params).ravel()[:500]
    want = [stream_words(x, params) for x in (a, c, d, e)]
    assert_stream(res, [want[0], None] + want[1:], "m_axis")
    assert (res.frames["m_axis"][1][:, 0] == cut).all()
    assert final(res, "err_frame") == 1
    assert final(res, "res_frame") == 4              # a, c, d, e; never b
    assert not bank_mismatches(res, params, [expected_points(x, params) for x in (a, c, d, e)])


@pytest.mark.slow
@pytest.mark.parametrize("stalls", STALLS2, ids="-".join)
def test_full_size_real_image(shared_data, stalls):
    params = parameters(1024, 768)
    img = cv2.resize(load_grey(shared_data, REAL[0][0]), (1024, 768), interpolation=cv2.INTER_AREA)
    res = run(script(params, [img], scramble=False), params, stalls=stalls, seed=1)
    expected = check_frames(res, [img], params, [hm.INT32_MIN], stalls=stalls)
    assert not bank_mismatches(res, params, expected)
    assert final(res, "res_frame") == 1
    assert (final(res, "res_tiles_x"), final(res, "res_tiles_y")) == (8, 6)


# ---- BRIEF in the stream (BRIEF = 256 / 128: the descriptor of every tile's point in its
# bank word, checked in every read against tarmac.models.brief.describe at the model's point)

BRIEF256 = parameters(64, 48, 3, brief=256)
BRIEF128 = parameters(64, 48, 3, brief=128)


def brief_frames(shared_data, rng):
    """Real crops (graf, FLIR) and random frames of several sizes, a tiny one among them."""
    graf = load_grey(shared_data, REAL[0][0])
    flir = load_grey(shared_data, REAL[1][0])
    return [crop(graf, 48, 64, rng), crop(flir, 48, 64, rng), crop(graf, 37, 51, rng),
            rng.integers(0, 256, (3, 5), dtype=np.uint8), rng.integers(0, 256, (48, 64), dtype=np.uint8),
            crop(graf, 30, 29, rng)]


def check_brief(res, imgs, params, thresholds=None):
    thr = thresholds or [hm.INT32_MIN] * len(imgs)
    expected = [expected_points(img, params, t) for img, t in zip(imgs, thr)]
    desc = [model_descriptors(img, e, params["BRIEF"]) for img, e in zip(imgs, expected)]
    bad = bank_mismatches(res, params, expected, desc)
    assert not bad, "\n".join(bad)
    # the check has teeth: described and undescribed tile points in the published frames
    seen = {(fr, addr) for fr, addr, _ in res.reads["rd_data"] if fr}
    live = [d[a] for f, (e, d) in enumerate(zip(expected, desc)) for a in e.in_frame()
            if (f + 1, a) in seen]
    assert sum(1 for v in live if v) >= 10 and sum(1 for v in live if not v) >= 10
    return expected


@pytest.mark.parametrize("stalls", [("none", "none"), ("random", "random"),
                                    pytest.param(("periodic", "random"), marks=pytest.mark.slow),
                                    pytest.param(("random", "periodic"), marks=pytest.mark.slow)],
                         ids="-".join)
def test_brief_descriptors_in_the_stream(shared_data, stalls):
    """Descriptors of the published points == the model's, bit for bit, read while the next
    frame streams (every read checked against the frame it claims)."""
    rng = np.random.default_rng(21)
    imgs = brief_frames(shared_data, rng)
    thr = [hm.INT32_MIN, 0, hm.INT32_MIN, 0, 1000, hm.INT32_MIN]
    res = run(script(BRIEF256, imgs, thr), BRIEF256, stalls=stalls, seed=5)
    check_frames(res, imgs, BRIEF256, thr, stalls=stalls)
    check_brief(res, imgs, BRIEF256, thr)
    assert final(res, "res_frame") == len(imgs)


#: the fast path's defines that change this core (tarmac.sart.host.BUILD_FLAGS): BRIEF compares
#: only in capture clocks and reads single pixels through the window's pix(), the windows
#: packed, the 25x25 patch a ring of columns
FAST = ("-DTARMAC_FAST_BRIEF", "-DTARMAC_FAST_WINDOW")


def test_brief_fast_path_build(shared_data):
    """The fast path's build of the core (its two simulation-only defines) under random
    stalls: response stream and descriptors == the model, as the plain build's."""
    rng = np.random.default_rng(23)
    imgs = brief_frames(shared_data, rng)[:3]
    res = run(script(BRIEF256, imgs, build_args=FAST), BRIEF256, stalls=("random", "random"), seed=7)
    check_frames(res, imgs, BRIEF256, [hm.INT32_MIN] * 3, stalls=("random", "random"))
    check_brief(res, imgs, BRIEF256)


def test_brief_128_bits(shared_data):
    rng = np.random.default_rng(22)
    imgs = brief_frames(shared_data, rng)[:3]
    res = run(script(BRIEF128, imgs), BRIEF128, stalls=("random", "random"), seed=6)
    check_frames(res, imgs, BRIEF128, [hm.INT32_MIN] * 3)
    check_brief(res, imgs, BRIEF128)


def test_brief_malformed_frames_do_not_leak(shared_data):
    """A frame cut after 30 rows (its captures stamped with its own frame) is never
    published, and the next frame's descriptors are exact; early/missing tlast kept by
    counting."""
    rng = np.random.default_rng(23)
    graf = load_grey(shared_data, REAL[0][0])
    a, b, c, d = (crop(graf, 48, 64, rng) for _ in range(4))
    c[:] = b    # the same scene after the cut: stale captures would match coordinates
    tb = harris_tb(BRIEF256)
    tb.frame(a, settings(a)).expect(48, 64)
    tb.beats(frames_to_beats(b)[:64 * 30], settings(b)).expect_beats(64 * 30)
    tb.frame(c, settings(c)).expect(48, 64)
    bad_last = frames_to_beats(d)
    bad_last[9, 2] = 1
    bad_last[63, 2] = 0
    tb.beats(bad_last, settings(d)).expect(48, 64)
    res = run(tb, BRIEF256, stalls=("random", "random"), seed=7)
    want = [stream_words(x, BRIEF256) for x in (a, c, d)]
    assert_stream(res, [want[0], None, want[1], want[2]], "m_axis")
    assert final(res, "res_frame") == 3 and final(res, "err_frame") == 1
    check_brief(res, [a, c, d], BRIEF256)


def test_brief_one_pixel_per_clock(shared_data):
    rng = np.random.default_rng(24)
    imgs = brief_frames(shared_data, rng)[:2]
    res = run(script(BRIEF256, imgs, scramble=False), BRIEF256)
    check_frames(res, imgs, BRIEF256, [hm.INT32_MIN] * 2, stalls=("none", "none"))
    check_brief(res, imgs, BRIEF256)
