"""RTL of ``tarmac_harris`` against ``tarmac.models.harris``, bit for bit.

Checked in every case: the response stream (whole frames, first mismatch with coordinates),
every result-bank read made during the run (the reader reads one tile per clock all the time,
so frame N's published results are checked while N+1 is being written: a half-written bank
would show), the published frame count and grid, the stream monitors. Default runs use small
frames (MAX 40x30, 8x8 tiles); full-size real images are `slow`.
"""

from __future__ import annotations

import itertools

import cv2
import numpy as np
import pytest

from tarmac.models import harris as hm
from tarmac.models.window import delay_to_stream
from tarmac.sim.axis import STALL_KINDS
from tarmac.sim.harris_rtl import HarrisRun, bank_mismatches, expected_points, frame_beats, parameters, run

pytestmark = pytest.mark.rtl

SMALL = parameters(40, 30, 3)
SMALL_NMS = parameters(40, 30, 3, nms=1)
SMALL_NMS_K4 = parameters(40, 30, 3, nms=1, k_best=4)
STALL_MIXES = list(itertools.product(STALL_KINDS, repeat=2))
# every stall mix without NMS; with NMS (its own window, same unit) three of them
CASES = [(SMALL, a, b) for a, b in STALL_MIXES] + \
        [(SMALL_NMS, a, b) for a, b in (("none", "none"), ("random", "random"), ("periodic", "random"))] + \
        [(SMALL_NMS_K4, "none", "none"), (SMALL_NMS_K4, "random", "random"), (SMALL_NMS_K4, "random", "periodic")]
REAL = [("homography_oxford_graf/graf/img1.png", 0), ("ir_vis_roadscene/ir/FLIR_00006.jpg", 0),
        ("stereo_middlebury", 1)]


def first_diff(got: np.ndarray, want: np.ndarray, what: str) -> str | None:
    bad = np.argwhere(got != want)
    if bad.size == 0:
        return None
    y, x = (int(v) for v in bad[0])
    return f"{what}: {len(bad)} pixels differ; first at x={x}, y={y}: rtl {got[y, x]}, model {want[y, x]}"


def check_frames(res: dict, imgs: list, params: dict, thresholds: list) -> list:
    """Response stream of each frame == model; returns the expected tile points per frame."""
    assert res["errors"] == "", res["errors"]
    off, expected = 0, []
    for k, (img, thr) in enumerate(zip(imgs, thresholds)):
        h, w = img.shape
        got = res["response"][off:off + img.size].reshape(h, w)
        off += img.size
        r = hm.response(img, params["K_NUM"], params["K_SHIFT"])
        msg = first_diff(got, delay_to_stream(r.astype(np.int64), 2), f"frame {k} response")
        assert msg is None, msg
        expected.append(hm.tile_best(r, params["TILE_LOG2"], params["MAX_W"], thr, bool(params["NMS"])))
    return expected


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


@pytest.mark.parametrize("params,src_stall,snk_stall", CASES,
                         ids=[f"nms{p['NMS']}-k{p['K_BEST']}-{a}-{b}" for p, a, b in CASES])
def test_random_frames(params, src_stall, snk_stall):
    """Three random frames of three sizes with three thresholds, back to back."""
    rng = np.random.default_rng(hash((src_stall, snk_stall)) % 2**32)
    imgs = [rng.integers(0, 256, (30, 40), dtype=np.uint8),
            (rng.random((21, 33)) < 0.5).astype(np.uint8) * 255,   # hard corners everywhere
            rng.integers(0, 256, (17, 40), dtype=np.uint8)]
    # third frame: a threshold at the median of its tiles' best responses
    best = hm.tile_best(hm.response(imgs[2]), 3, 40, nms=bool(params["NMS"]))
    ok = best.response[best.in_frame()]   # (K = 1 points: a threshold some K-best slots pass)
    thr = [hm.INT32_MIN, 0, int(np.median(ok[ok > hm.INT32_MIN]))]
    s = HarrisRun()
    for img, t in zip(imgs, thr):
        s.frame(img, t)
    res = run(s, params, src_stall=src_stall, snk_stall=snk_stall, seed=3, scramble=True,
              frame_len=0)
    expected = check_frames(res, imgs, params, thr)
    if params["K_BEST"] > 1:
        expected = [expected_points(img, params, t) for img, t in zip(imgs, thr)]
    bad = bank_mismatches(res, params, expected)
    assert not bad, "\n".join(bad)
    assert res["res_frame"] == 3
    assert tuple(res["res_tiles"]) == expected[-1].grid[::-1]
    # frame 1's results were read while frame 2 was written and frame 2's while 3 was
    fr = res["reads"][:, 0]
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
    res = run(HarrisRun().frame(imgs[0]).frame(imgs[1]), params, src_stall="random", seed=12)
    expected = check_frames(res, imgs, params, [hm.INT32_MIN] * 2)
    if params["K_BEST"] > 1:
        expected = [expected_points(img, params) for img in imgs]
        assert not bank_mismatches(res, params, expected)
        return
    for e, img in zip(expected, imgs):
        r = hm.response(img)
        t = e.tiles_x + 1                            # an inner tile: (1, 1)
        blk = r[8:16, 8:16]
        assert (blk == blk.max()).sum() > 1          # the tie exists
        assert (e.y[t], e.x[t]) == tuple(int(v) + 8 for v in np.argwhere(blk == blk.max())[0])
    assert not bank_mismatches(res, params, expected)


def test_throughput_one_pixel_per_clock():
    rng = np.random.default_rng(5)
    imgs = [rng.integers(0, 256, (30, 40), dtype=np.uint8) for _ in range(2)]
    s = HarrisRun()
    for img in imgs:
        s.frame(img)
    res = run(s, SMALL, frame_len=40 * 30)
    check_frames(res, imgs, SMALL, [hm.INT32_MIN] * 2)
    for first, last in res["cycles"]:
        assert (last - first + 1) / (40 * 30) == pytest.approx(1.0, abs=1e-9)


@pytest.mark.parametrize("stall", ["none", "random"])
def test_real_image_crops(shared_data, stall):
    rng = np.random.default_rng(11)
    imgs = [crop(load_grey(shared_data, rel), 30, 40, rng) for rel, _ in REAL]
    s = HarrisRun()
    for img in imgs:
        s.frame(img)
    res = run(s, SMALL, src_stall=stall, snk_stall=stall, seed=4)
    expected = check_frames(res, imgs, SMALL, [hm.INT32_MIN] * 3)
    assert not bank_mismatches(res, SMALL, expected)
    assert res["res_frame"] == 3


@pytest.mark.parametrize("params", [SMALL, SMALL_NMS], ids=["nms0", "nms1"])
def test_tiny_frames_and_borders(params):
    """1x1 ... 5x5 and thin frames: no centre or a single one; settings per frame."""
    rng = np.random.default_rng(2)
    shapes = [(1, 1), (2, 2), (3, 3), (1, 40), (30, 1), (5, 5), (3, 40), (30, 3), (6, 9)]
    imgs = [rng.integers(0, 256, s, dtype=np.uint8) for s in shapes]
    s = HarrisRun()
    for img in imgs:
        s.frame(img, 0)
    res = run(s, params, src_stall="random", snk_stall="random", seed=9, scramble=True)
    expected = check_frames(res, imgs, params, [0] * len(imgs))
    assert not bank_mismatches(res, params, expected)
    assert res["res_frame"] == len(imgs)
    assert tuple(res["res_tiles"]) == (1, 1)  # 6x9: one centre row band, one column band
    assert expected[0].grid == (0, 0) and expected[2].grid == ((1, 1) if not params["NMS"] else (0, 0))


@pytest.mark.parametrize("params", [SMALL, SMALL_NMS, SMALL_NMS_K4], ids=["nms0", "nms1", "nms1-k4"])
def test_malformed_frames_do_not_leak(params):
    """Junk before a SOF, a frame cut by the next SOF, misplaced tlast: flagged, no hang,
    the following frames exact, the cut frame never published."""
    nms = bool(params["NMS"])
    rng = np.random.default_rng(8)
    a, c, d, e = (rng.integers(0, 256, (30, 40), dtype=np.uint8) for _ in range(4))
    b = rng.integers(0, 256, (30, 40), dtype=np.uint8)
    s = HarrisRun().frame(a)
    junk = np.stack([rng.integers(0, 256, 25), np.zeros(25), rng.integers(0, 2, 25)], 1)
    s.raw(junk, 0)                                   # dropped: no frame is open
    cut = frame_beats(b)[:500]                       # 12.5 rows, then frame c starts
    s.raw(cut, 500, [(40, 30, hm.INT32_MIN)])
    s.frame(c)
    bad_last = frame_beats(d)
    bad_last[7, 2] = 1                               # early tlast
    bad_last[39, 2] = 0                              # missing tlast
    s.raw(bad_last, d.size, [(40, 30, hm.INT32_MIN)])
    s.frame(e)
    res = run(s, params, src_stall="random", snk_stall="periodic", seed=6)
    assert res["errors"] == "", res["errors"]
    assert res["err_frame"] == 1
    resp = res["response"]
    # the cut frame's outputs are those of its first 500 pixels (outputs depend on the past only)
    want_b = delay_to_stream(hm.response(b).astype(np.int64), 2).ravel()[:500]
    assert (resp[1200:1700] == want_b).all()
    off, expected = 1700, []
    for k, img in enumerate((c, d, e)):   # d's geometry is kept by counting: same frame
        got = resp[off:off + img.size].reshape(img.shape)
        off += img.size
        r = hm.response(img)
        msg = first_diff(got, delay_to_stream(r.astype(np.int64), 2), f"frame {k}")
        assert msg is None, msg
        expected.append(expected_points(img, params))
    first = expected_points(a, params)
    assert res["res_frame"] == 4                     # a, c, d, e; never b
    assert not bank_mismatches(res, params, [first] + expected)


@pytest.mark.slow
@pytest.mark.parametrize("src_stall,snk_stall", list(itertools.product(STALL_KINDS, repeat=2)))
def test_full_size_real_image(shared_data, src_stall, snk_stall):
    params = parameters(1024, 768)
    img = cv2.resize(load_grey(shared_data, REAL[0][0]), (1024, 768), interpolation=cv2.INTER_AREA)
    res = run(HarrisRun().frame(img), params, src_stall=src_stall, snk_stall=snk_stall, seed=1,
              frame_len=img.size if src_stall == snk_stall == "none" else 0)
    expected = check_frames(res, [img], params, [hm.INT32_MIN])
    assert not bank_mismatches(res, params, expected)
    assert res["res_frame"] == 1 and tuple(res["res_tiles"]) == (8, 6)
    for first, last in res["cycles"]:
        assert (last - first + 1) / img.size == pytest.approx(1.0, abs=1e-9)
