"""RTL of ``tarmac_census`` against the golden model ``tarmac.models.census``.

Every output frame is compared whole, bit for bit, with ``to_stream(stereo_model(...))``
through :func:`tarmac.sim.check.assert_stream` (first mismatch with its coordinates, the
1.00 pixel per clock check on runs without stalls, the stream monitors of the three ports
and the sink's framing check). The core runs on the declarative testbench
(:func:`tarmac.sim.census_rtl.census_tb`): settings on the left port, written one clock
before each start of frame and, where the frames are well formed, complemented right after
each SOF handshake. Builds are cached per parameter set; the default run uses three: SMALL
(5x5, D = 16, median, no aggregation, 48x24) for random pairs, stalls, settings, tiny and
malformed frames, LR_SMALL (the same with the left-right check, LR = 1), and CROP (9x7,
D = 32, no median, SGM along the left-to-right path, 112x64) for real Middlebury crops,
random pairs under stalls and tiny frames. Full-size pairs, the PICASSO chain and the
left-right check with the SGM path are ``slow``.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac import stages
from tarmac.models.census import StereoConfig, framing_model, stereo_model, to_stream
from tarmac.sim.census_rtl import L, OUT, R, add_pair, census_tb, parameters, run_census_rtl, settings
from tarmac.sim.check import STALLS3, assert_stream, frames_to_beats, mismatch, stall_id

pytestmark = pytest.mark.rtl

W, H = 48, 24
SMALL_CFG = StereoConfig(disparities=16, window=(5, 5), median=True)
SMALL = parameters(SMALL_CFG, W, H)
CROP_CFG = StereoConfig(disparities=32, window=(9, 7), median=False, aggregation="sgm", paths=1)
CROP_W, CROP_H = 112, 64
CROP = parameters(CROP_CFG, CROP_W, CROP_H)
DEFAULT_STALLS = [("none", "none", "none"), ("periodic", "periodic", "periodic"),
                  ("random", "random", "random"), ("random", "none", "periodic"),
                  ("none", "random", "random")]


def random_pair(rng, h=H, w=W, shift=5):
    """A random left image and a right image shifted by ``shift`` (plus noise): real matches."""
    left = rng.integers(0, 256, (h, w), dtype=np.uint8)
    right = np.roll(left, -shift, axis=1)
    noise = rng.integers(-6, 7, (h, w))
    return left, np.clip(right.astype(np.int64) + noise, 0, 255).astype(np.uint8)


def cfg_with(base: StereoConfig, uniqueness: int, subpixel: bool, p1: int = 4, p2: int = 24,
             lr_max: int | None = None) -> StereoConfig:
    return StereoConfig(disparities=base.disparities, window=base.window, median=base.median,
                        aggregation=base.aggregation, paths=base.paths,
                        uniqueness=uniqueness, subpixel=subpixel, p1=p1, p2=p2,
                        lr_max=base.lr_max if lr_max is None else lr_max)


def run_frames(params, frames, base: StereoConfig, stalls, seed: int):
    """``frames``: (left, right, uniqueness, subpixel[, p1, p2[, lr_max]]) sent in order,
    settings scrambled after each SOF; every output frame exact, status_err 0 after each."""
    tb = census_tb(params, scramble=True)
    want = []
    for left, right, u, sp, *pen in frames:
        pen = list(pen) + [4, 24, base.lr_max][len(pen):]
        add_pair(tb, left, right, u, sp, *pen)
        want.append(to_stream(stereo_model(left, right, cfg_with(base, u, sp, *pen)), base)
                    .astype(np.int64))
    res = tb.run(stalls, seed=seed)
    assert_stream(res, want, stalls=stalls)
    assert res.status["status_err"].tolist() == [0] * len(frames) and res.final["status_err"] == 0
    return res


@pytest.mark.parametrize("stalls", DEFAULT_STALLS, ids=stall_id)
def test_random_pairs_under_stalls(stalls):
    rng = np.random.default_rng(11)
    frames = [random_pair(rng) + (0, True), random_pair(rng, shift=9) + (25, True),
              (rng.integers(0, 256, (H, W), dtype=np.uint8), rng.integers(0, 256, (H, W), dtype=np.uint8), 10, False)]
    run_frames(SMALL, frames, SMALL_CFG, stalls, seed=3)


@pytest.mark.slow
@pytest.mark.parametrize("stalls", STALLS3, ids=stall_id)
def test_random_pairs_every_stall_mix(stalls):
    rng = np.random.default_rng(12)
    frames = [random_pair(rng, shift=s) + (u, sp) for s, u, sp in ((3, 0, True), (12, 15, True), (7, 40, False))]
    run_frames(SMALL, frames, SMALL_CFG, stalls, seed=5)


@pytest.mark.parametrize("stalls", [("none", "none", "none"), ("random", "periodic", "random")],
                         ids=["none", "random-periodic-random"])
def test_sgm_path_random_pairs(stalls):
    """AGG = 1: the left-to-right SGM path, penalties changed per frame, tiny frames between."""
    rng = np.random.default_rng(21)
    frames = [random_pair(rng, CROP_H, CROP_W, 13) + (0, True, 4, 24),
              (rng.integers(0, 256, (1, 1), dtype=np.uint8), rng.integers(0, 256, (1, 1), dtype=np.uint8),
               0, True, 1, 2),
              random_pair(rng, CROP_H, CROP_W, 3) + (10, True, 8, 40),
              (rng.integers(0, 256, (9, 17), dtype=np.uint8), rng.integers(0, 256, (9, 17), dtype=np.uint8),
               0, False, 0, 63),
              random_pair(rng, CROP_H, CROP_W, 20) + (0, False, 2, 16)]
    run_frames(CROP, frames, CROP_CFG, stalls, seed=6)


LR_CFG = StereoConfig(disparities=16, window=(5, 5), median=True, lr_max=0)
LR_SMALL = parameters(LR_CFG, W, H)


def occluded_pair(rng, h=H, w=W, shift=5):
    """A random pair whose right image has a foreground band at another disparity: the band
    occludes background in one view, so the left-right check has something to reject."""
    left, right = random_pair(rng, h, w, shift)
    band = rng.integers(0, 256, (h, 10), dtype=np.uint8)
    left[:, 30:40] = band
    right[:, 30 - 2 * shift:40 - 2 * shift] = band
    return left, right


@pytest.mark.parametrize("stalls", [("none", "none", "none"), ("random", "periodic", "random")],
                         ids=["none", "random-periodic-random"])
def test_left_right_check(stalls):
    """LR = 1: lr_max 0 … 3 changed per frame, with uniqueness and sub-pixel, a tiny frame
    and a frame narrower than D + 2 between; every frame exact and the check rejects pixels
    the same settings without it keep."""
    rng = np.random.default_rng(50)
    frames = [occluded_pair(rng) + (0, True, 4, 24, 0),
              (rng.integers(0, 256, (1, 1), dtype=np.uint8), rng.integers(0, 256, (1, 1), dtype=np.uint8),
               0, True, 4, 24, 2),
              occluded_pair(rng, shift=3) + (10, False, 4, 24, 1),
              random_pair(rng, 6, 17, 2) + (0, True, 4, 24, 3),
              (rng.integers(0, 256, (H, W), dtype=np.uint8), rng.integers(0, 256, (H, W), dtype=np.uint8),
               0, True, 4, 24, 0)]
    res = run_frames(LR_SMALL, frames, LR_CFG, stalls, seed=8)
    for k in (0, 4):
        left, right = frames[k][:2]
        without = stereo_model(left, right, cfg_with(LR_CFG, frames[k][2], frames[k][3], lr_max=-1))
        with_lr = stereo_model(left, right, cfg_with(LR_CFG, frames[k][2], frames[k][3], lr_max=0))
        assert ((without > 0) & (with_lr == 0)).any(), f"frame {k}: the check rejected nothing"
        assert (with_lr > 0).any() or k == 4
    assert (res.frames[OUT][0] > 0).mean() > 0.2


@pytest.mark.slow
def test_left_right_check_sgm_crops(shared_data):
    """LR = 1 with the SGM path (9x7, D = 32) on the Middlebury crops under random stalls."""
    cfg = StereoConfig(disparities=32, window=(9, 7), median=False, aggregation="sgm", paths=1, lr_max=1)
    frames = []
    for name, folder, lf, rf, f, y0, x0 in CROPS:
        left, right = middlebury_crop(shared_data, name, folder, lf, rf, f, y0, x0, CROP_H, CROP_W)
        frames.append((left, right, 10, True, 4, 24, 1))
    run_frames(parameters(cfg, CROP_W, CROP_H), frames, cfg, ("random", "random", "random"), seed=4)


def test_one_pixel_per_clock_through_the_stage():
    """``tarmac.stages.run("census", backend="rtl")``: the model's map, and without stalls
    the output frame takes exactly W*H clocks from first to last beat."""
    rng = np.random.default_rng(2)
    left, right = random_pair(rng)
    d16, info = stages.run("census", {"left": left, "right": right}, {"disparities": 16, "window": (5, 5)},
                           backend="rtl")
    first, last = info["cycles"]
    assert last - first + 1 == W * H, f"{W * H} beats in {last - first + 1} clocks"
    assert info["parameters"] == SMALL and info["status_err"] == 0
    assert np.array_equal(d16, stereo_model(left, right, SMALL_CFG))


def test_tiny_frames_get_their_own_settings():
    """1x1, 1xN, Nx1 and 2x2 frames back to back, each with other settings, then a full frame."""
    rng = np.random.default_rng(4)
    frames = []
    for (h, w), u in zip(((1, 1), (1, 7), (5, 1), (2, 2), (1, 1)), (0, 30, 0, 60, 5)):
        frames.append((rng.integers(0, 256, (h, w), dtype=np.uint8),
                       rng.integers(0, 256, (h, w), dtype=np.uint8), u, bool(u % 2)))
    frames.append(random_pair(rng) + (20, True))
    run_frames(SMALL, frames, SMALL_CFG, ("random", "random", "random"), seed=9)


def test_settings_travel_with_their_frame():
    """Uniqueness and sub-pixel change every frame; each output frame uses its own."""
    rng = np.random.default_rng(6)
    left, right = random_pair(rng, shift=4)
    frames = [(left, right, u, sp) for u, sp in ((0, True), (50, False), (0, False), (100, True))]
    res = run_frames(SMALL, frames, SMALL_CFG, ("periodic", "random", "none"), seed=1)
    outs = res.frames[OUT]
    assert not np.array_equal(outs[0], outs[1]) and not np.array_equal(outs[0], outs[2])


MALFORMED = ("early_tlast", "late_tlast", "missing_sof", "lr_mismatch", "early_sof")


def expected_framing(segments):
    """(passed beats, status_err) of ``segments`` [(l_beats, r_beats, cfg_width, cfg_height)]."""
    lb = np.concatenate([s[0] for s in segments])
    rb = np.concatenate([s[1] for s in segments])
    cw = np.concatenate([np.full(len(s[0]), s[2]) for s in segments])
    ch = np.concatenate([np.full(len(s[0]), s[3]) for s in segments])
    passed, err = framing_model(lb, rb, cw, ch, SMALL["MAX_W"], SMALL["MAX_H"])
    return int(passed.sum()), err


@pytest.mark.parametrize("kind", MALFORMED)
def test_malformed_frame_sets_flag_and_resyncs(kind):
    rng = np.random.default_rng(8)
    good1, good2 = random_pair(rng), random_pair(rng, shift=7)
    bad_l, bad_r = random_pair(rng)
    lb, rb = frames_to_beats(bad_l), frames_to_beats(bad_r)
    if kind == "early_tlast":
        lb[10, 2] = rb[10, 2] = 1
    elif kind == "late_tlast":
        lb[W - 1, 2] = rb[W - 1, 2] = 0
    elif kind == "missing_sof":
        lb[0, 1] = rb[0, 1] = 0
    elif kind == "lr_mismatch":
        rb[3 * W - 1, 2] = 0
    else:  # a start of frame in the middle of the frame, then the rest of it
        lb[5 * W + 3, 1] = rb[5 * W + 3, 1] = 1
    n1 = W * H
    passed, err = expected_framing([(frames_to_beats(good1[0]), frames_to_beats(good1[1]), W, H),
                                    (lb, rb, W, H),
                                    (frames_to_beats(good2[0]), frames_to_beats(good2[1]), W, H)])
    # Pins held between frames (no scramble: a start of frame inside the bad frame takes the
    # pins as they are); status_err sampled once, after the last frame, then cleared.
    tb = census_tb(SMALL, status_after="last")
    add_pair(tb, *good1)
    tb.beats(lb, settings(W, H), port=L).beats(rb, port=R)
    if passed > 2 * n1:
        tb.expect_beats(passed - 2 * n1, port=OUT)  # what the bad frame let through: not compared
    add_pair(tb, *good2, 10, True)
    res = tb.run(("random", "random", "random"), seed=2)
    want = [to_stream(stereo_model(*good1, SMALL_CFG), SMALL_CFG).astype(np.int64)]
    want += [None] * (passed > 2 * n1)
    want.append(to_stream(stereo_model(*good2, cfg_with(SMALL_CFG, 10, True)), SMALL_CFG).astype(np.int64))
    assert_stream(res, want)  # the frames around the bad one exact and framed, nothing more
    status = int(res.status["status_err"][0])
    bit = {"early_tlast": 1, "late_tlast": 1, "missing_sof": 2, "lr_mismatch": 4, "early_sof": 2}[kind]
    assert status & bit, f"status_err {status:#x}, expected bit {bit:#x}"
    assert status == err, f"status_err {status:#x}, framing model {err:#x}"
    assert res.status_cleared["status_err"][0] == 0 and res.final["status_err"] == 0


def test_size_out_of_range_is_dropped():
    rng = np.random.default_rng(3)
    left, right = random_pair(rng)
    good = random_pair(rng)
    tb = census_tb(SMALL)
    tb.frame(left, settings(0, H), port=L).frame(right, port=R)  # cfg_width = 0: all dropped
    add_pair(tb, *good)
    res = tb.run(("none", "none", "none"), seed=0)
    assert_stream(res, [to_stream(stereo_model(*good, SMALL_CFG), SMALL_CFG).astype(np.int64)],
                  stalls=("none", "none", "none"))
    assert res.status["status_err"][0] & 8
    assert res.status_cleared["status_err"][0] == 0


def middlebury_crop(shared_data, name, folder, lf, rf, factor, y0, x0, h, w):
    d = shared_data(f"stereo_middlebury/{folder}")
    left = cv2.imread(str(d / lf), cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(str(d / rf), cv2.IMREAD_GRAYSCALE)
    if factor > 1:
        size = (left.shape[1] // factor, left.shape[0] // factor)
        left = cv2.resize(left, size, interpolation=cv2.INTER_AREA)
        right = cv2.resize(right, size, interpolation=cv2.INTER_AREA)
    return left[y0:y0 + h, x0:x0 + w].copy(), right[y0:y0 + h, x0:x0 + w].copy()


CROPS = [("cones", "cones_2003_quarter", "im2.png", "im6.png", 2, 40, 40),
         ("reindeer", "reindeer_2005_half", "view1.png", "view5.png", 4, 30, 20)]


@pytest.mark.parametrize("stalls", [("none", "none", "none"), ("random", "random", "random")],
                         ids=["none", "random"])
def test_middlebury_crops(shared_data, stalls):
    frames = []
    for name, folder, lf, rf, f, y0, x0 in CROPS:
        left, right = middlebury_crop(shared_data, name, folder, lf, rf, f, y0, x0, CROP_H, CROP_W)
        frames.append((left, right, 10, True))
    res = run_frames(CROP, frames, CROP_CFG, stalls, seed=4)
    valid = np.mean([(f > 0).mean() for f in res.frames[OUT]])
    assert valid > 0.3, f"only {valid:.0%} valid disparities on a real crop"


@pytest.mark.slow
@pytest.mark.parametrize("window,median", [((5, 5), True), ((7, 7), False)])
def test_middlebury_full_size(shared_data, window, median):
    d = shared_data("stereo_middlebury/cones_2003_quarter")
    left = cv2.imread(str(d / "im2.png"), cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(str(d / "im6.png"), cv2.IMREAD_GRAYSCALE)
    cfg = StereoConfig(disparities=64, window=window, median=median)
    d16, info = run_census_rtl(left, right, cfg, stalls=("random", "random", "random"), seed=7)
    msg = mismatch(d16.astype(np.int64), stereo_model(left, right, cfg).astype(np.int64), "cones")
    assert msg is None, msg


@pytest.mark.slow
def test_picasso_chain(shared_data, tmp_path):
    """Unrectified pair -> calibrate --stereo -> remap L/R (rectify) -> census; RTL == model."""
    from tarmac.cli import main
    from tarmac.commands.stereo import rectify_pair

    d = shared_data("calib_chessboard_opencv_stereo/images")
    lefts = sorted(str(p) for p in d.glob("left*.jpg"))
    rights = sorted(str(p) for p in d.glob("right*.jpg"))
    assert main(["calibrate", "--stereo", "--left", *lefts, "--right", *rights, "--board", "9x6",
                 "--square", "25", "-o", str(tmp_path / "st")]) == 0
    cl, cr = tmp_path / "st_left.yaml", tmp_path / "st_right.yaml"
    left = cv2.imread(lefts[0], cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(rights[0], cv2.IMREAD_GRAYSCALE)
    cfg = StereoConfig(disparities=64, window=(5, 5))
    ml, mr = rectify_pair(left, right, cl, cr, "model")
    rl, rr = rectify_pair(left, right, cl, cr, "rtl")
    assert np.array_equal(ml, rl) and np.array_equal(mr, rr)
    want = stereo_model(ml, mr, cfg)
    got, info = run_census_rtl(rl, rr, cfg)
    msg = mismatch(got.astype(np.int64), want.astype(np.int64), "picasso")
    assert msg is None, msg
    assert (want > 0).mean() > 0.2


@pytest.mark.parametrize("lr", [[], ["--lr-check", "1"]], ids=["plain", "lr-check"])
def test_stereo_command_rtl_backend(tmp_path, lr):
    """``tarmac stereo --backend rtl`` writes the model's map (the SMALL build, 48x24; with
    ``--lr-check`` the LR = 1 build of ``test_left_right_check``)."""
    from tarmac.cli import main

    rng = np.random.default_rng(30)
    left, right = occluded_pair(rng) if lr else random_pair(rng)
    cv2.imwrite(str(tmp_path / "l.png"), left)
    cv2.imwrite(str(tmp_path / "r.png"), right)
    for backend in ("rtl", "model"):
        assert main(["stereo", str(tmp_path / "l.png"), str(tmp_path / "r.png"), str(tmp_path / f"{backend}.png"),
                     "-D", "16", "--window", "5x5", "--uniqueness", "10", *lr, "--backend", backend]) == 0
    got = cv2.imread(str(tmp_path / "rtl.png"), cv2.IMREAD_UNCHANGED)
    want = cv2.imread(str(tmp_path / "model.png"), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(got, want) and (want > 0).any()


@pytest.mark.slow
@pytest.mark.parametrize("agg", [0, 1])
def test_128_disparities(agg):
    """D = 128 (a 192x20 random pair with a 70-pixel shift), with and without the SGM path."""
    rng = np.random.default_rng(40)
    left, right = random_pair(rng, 20, 192, 70)
    cfg = StereoConfig(disparities=128, window=(5, 5), aggregation="sgm" if agg else "none", paths=1,
                       uniqueness=5)
    d16, info = run_census_rtl(left, right, cfg, stalls=("random", "random", "random"), seed=3)
    want = stereo_model(left, right, cfg)
    msg = mismatch(d16.astype(np.int64), want.astype(np.int64), "D=128")
    assert msg is None, msg
    assert np.mean(np.abs(want[want > 0] / 16.0 - 70) <= 1) > 0.8
