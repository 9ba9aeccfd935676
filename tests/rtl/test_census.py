"""RTL of ``tarmac_census`` against the golden model ``tarmac.models.census``.

Every output frame is compared whole, bit for bit, with ``to_stream(stereo_model(...))``;
the stream monitors on the three ports must stay silent. Builds are cached per parameter
set; the default run uses two: SMALL (5x5, D = 16, median, no aggregation, 48x24) for random
pairs, stalls, settings, tiny and malformed frames, and CROP (9x7, D = 32, no median, SGM along
the left-to-right path, 112x64) for real Middlebury crops, random pairs under stalls and tiny
frames. Full-size pairs and the PICASSO chain are ``slow``.
"""

from __future__ import annotations

import itertools

import cv2
import numpy as np
import pytest

from tarmac.models.census import StereoConfig, stereo_model, to_stream
from tarmac.sim.axis import STALL_KINDS
from tarmac.sim.census_rtl import CensusScript, frame_beats, parameters, run_census_rtl, run_script

pytestmark = pytest.mark.rtl

W, H = 48, 24
SMALL_CFG = StereoConfig(disparities=16, window=(5, 5), median=True)
SMALL = parameters(SMALL_CFG, W, H)
CROP_CFG = StereoConfig(disparities=32, window=(9, 7), median=False, aggregation="sgm", paths=1)
CROP_W, CROP_H = 112, 64
CROP = parameters(CROP_CFG, CROP_W, CROP_H)
ALL_STALLS = list(itertools.product(STALL_KINDS, repeat=3))
DEFAULT_STALLS = [("none", "none", "none"), ("periodic", "periodic", "periodic"),
                  ("random", "random", "random"), ("random", "none", "periodic"),
                  ("none", "random", "random")]


def first_mismatch(got: np.ndarray, want: np.ndarray, what: str) -> str | None:
    if got.shape != want.shape:
        return f"{what}: shape {got.shape} != {want.shape}"
    bad = np.argwhere(got != want)
    if bad.size == 0:
        return None
    y, x = (int(v) for v in bad[0])
    return f"{what}: {len(bad)} pixels differ; first at x={x}, y={y}: rtl {int(got[y, x])}, model {int(want[y, x])}"


def random_pair(rng, h=H, w=W, shift=5):
    """A random left image and a right image shifted by ``shift`` (plus noise): real matches."""
    left = rng.integers(0, 256, (h, w), dtype=np.uint8)
    right = np.roll(left, -shift, axis=1)
    noise = rng.integers(-6, 7, (h, w))
    return left, np.clip(right.astype(np.int64) + noise, 0, 255).astype(np.uint8)


def cfg_with(base: StereoConfig, uniqueness: int, subpixel: bool, p1: int = 4, p2: int = 24) -> StereoConfig:
    return StereoConfig(disparities=base.disparities, window=base.window, median=base.median,
                        aggregation=base.aggregation, paths=base.paths,
                        uniqueness=uniqueness, subpixel=subpixel, p1=p1, p2=p2)


def check_frames(res, params, frames, base: StereoConfig, skip=()):
    """``frames``: list of (left, right, uniqueness, subpixel[, p1, p2]) sent in order."""
    assert res["errors"] == "", res["errors"]
    out, pos = res["out"], 0
    for k, (left, right, u, sp, *pen) in enumerate(frames):
        h, w = left.shape
        n = h * w
        beats = out[pos:pos + n]
        pos += n
        if k in skip:
            continue
        ref = frame_beats(np.zeros((h, w), np.int64))
        assert np.array_equal(beats[:, 1:], ref[:, 1:]), f"frame {k}: tuser/tlast out of place"
        want = to_stream(stereo_model(left, right, cfg_with(base, u, sp, *pen)), base)
        msg = first_mismatch(beats[:, 0].reshape(h, w), want.astype(np.int64), f"frame {k}")
        assert msg is None, msg
    assert pos == len(out)


@pytest.mark.parametrize("stalls", DEFAULT_STALLS, ids=["-".join(s) for s in DEFAULT_STALLS])
def test_random_pairs_under_stalls(stalls):
    rng = np.random.default_rng(11)
    frames = [random_pair(rng) + (0, True), random_pair(rng, shift=9) + (25, True),
              (rng.integers(0, 256, (H, W), dtype=np.uint8), rng.integers(0, 256, (H, W), dtype=np.uint8), 10, False)]
    script = CensusScript(SMALL["MAX_W"], SMALL["MAX_H"])
    for left, right, u, sp in frames:
        script.frame(left, right, u, sp)
    res = run_script(script, SMALL, stalls=stalls, seed=3)
    check_frames(res, SMALL, frames, SMALL_CFG)
    assert res["status"] == 0


@pytest.mark.slow
@pytest.mark.parametrize("stalls", ALL_STALLS, ids=["-".join(s) for s in ALL_STALLS])
def test_random_pairs_every_stall_mix(stalls):
    rng = np.random.default_rng(12)
    frames = [random_pair(rng, shift=s) + (u, sp) for s, u, sp in ((3, 0, True), (12, 15, True), (7, 40, False))]
    script = CensusScript(SMALL["MAX_W"], SMALL["MAX_H"])
    for left, right, u, sp in frames:
        script.frame(left, right, u, sp)
    res = run_script(script, SMALL, stalls=stalls, seed=5)
    check_frames(res, SMALL, frames, SMALL_CFG)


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
    script = CensusScript(CROP["MAX_W"], CROP["MAX_H"])
    for f in frames:
        script.frame(*f)
    res = run_script(script, CROP, stalls=stalls, seed=6)
    check_frames(res, CROP, frames, CROP_CFG)


def test_one_pixel_per_clock():
    """Without stalls the output frame takes exactly W*H clocks from first to last beat."""
    rng = np.random.default_rng(2)
    left, right = random_pair(rng)
    d16, info = run_census_rtl(left, right, SMALL_CFG)
    first, last = info["cycles"]
    assert last - first + 1 == W * H, f"{W * H} beats in {last - first + 1} clocks"
    assert np.array_equal(d16, stereo_model(left, right, SMALL_CFG))


def test_tiny_frames_get_their_own_settings():
    """1x1, 1xN, Nx1 and 2x2 frames back to back, each with other settings, then a full frame."""
    rng = np.random.default_rng(4)
    frames = []
    for (h, w), u in zip(((1, 1), (1, 7), (5, 1), (2, 2), (1, 1)), (0, 30, 0, 60, 5)):
        frames.append((rng.integers(0, 256, (h, w), dtype=np.uint8),
                       rng.integers(0, 256, (h, w), dtype=np.uint8), u, bool(u % 2)))
    frames.append(random_pair(rng) + (20, True))
    script = CensusScript(SMALL["MAX_W"], SMALL["MAX_H"])
    for left, right, u, sp in frames:
        script.frame(left, right, u, sp)
    res = run_script(script, SMALL, stalls=("random", "random", "random"), seed=9)
    check_frames(res, SMALL, frames, SMALL_CFG)


def test_settings_travel_with_their_frame():
    """Uniqueness and sub-pixel change every frame; each output frame uses its own."""
    rng = np.random.default_rng(6)
    left, right = random_pair(rng, shift=4)
    frames = [(left, right, u, sp) for u, sp in ((0, True), (50, False), (0, False), (100, True))]
    script = CensusScript(SMALL["MAX_W"], SMALL["MAX_H"])
    for f in frames:
        script.frame(*f)
    res = run_script(script, SMALL, stalls=("periodic", "random", "none"), seed=1)
    check_frames(res, SMALL, frames, SMALL_CFG)
    outs = [res["out"][k * W * H:(k + 1) * W * H, 0] for k in range(4)]
    assert not np.array_equal(outs[0], outs[1]) and not np.array_equal(outs[0], outs[2])


MALFORMED = ("early_tlast", "late_tlast", "missing_sof", "lr_mismatch", "early_sof")


@pytest.mark.parametrize("kind", MALFORMED)
def test_malformed_frame_sets_flag_and_resyncs(kind):
    rng = np.random.default_rng(8)
    good1, good2 = random_pair(rng), random_pair(rng, shift=7)
    bad_l, bad_r = random_pair(rng)
    lb, rb = frame_beats(bad_l), frame_beats(bad_r)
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
    script = CensusScript(SMALL["MAX_W"], SMALL["MAX_H"]).frame(good1[0], good1[1])
    script.beats(lb, rb, W, H).frame(good2[0], good2[1], 10, True)
    passed, err = script.expected()
    res = run_script(script, SMALL, stalls=("random", "random", "random"), seed=2)
    assert res["errors"] == "", res["errors"]
    bit = {"early_tlast": 1, "late_tlast": 1, "missing_sof": 2, "lr_mismatch": 4, "early_sof": 2}[kind]
    assert res["status"] & bit, f"status_err {res['status']:#x}, expected bit {bit:#x}"
    assert res["status"] == err, f"status_err {res['status']:#x}, framing model {err:#x}"
    assert res["status_cleared"] == 0
    n1 = W * H
    out = res["out"]
    assert len(out) == passed.sum()
    # the good frames around the bad one are exact: the first, and the last W*H beats
    want1 = to_stream(stereo_model(*good1, SMALL_CFG), SMALL_CFG)
    assert first_mismatch(out[:n1, 0].reshape(H, W), want1.astype(np.int64), "frame before") is None
    want2 = to_stream(stereo_model(*good2, cfg_with(SMALL_CFG, 10, True)), SMALL_CFG)
    msg = first_mismatch(out[-n1:, 0].reshape(H, W), want2.astype(np.int64), "frame after")
    assert msg is None, msg
    assert out[-n1, 1] == 1


def test_size_out_of_range_is_dropped():
    rng = np.random.default_rng(3)
    left, right = random_pair(rng)
    script = CensusScript(SMALL["MAX_W"], SMALL["MAX_H"])
    script.beats(frame_beats(left), frame_beats(right), 0, H)  # cfg_width = 0
    good = random_pair(rng)
    script.frame(*good)
    res = run_script(script, SMALL, stalls=("none", "none", "none"), seed=0)
    assert res["status"] & 8
    assert len(res["out"]) == W * H
    want = to_stream(stereo_model(*good, SMALL_CFG), SMALL_CFG)
    assert first_mismatch(res["out"][:, 0].reshape(H, W), want.astype(np.int64), "frame") is None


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
    script = CensusScript(CROP["MAX_W"], CROP["MAX_H"])
    for fr in frames:
        script.frame(*fr)
    res = run_script(script, CROP, stalls=stalls, seed=4)
    check_frames(res, CROP, frames, CROP_CFG)
    valid = (res["out"][:, 0] > 0).mean()
    assert valid > 0.3, f"only {valid:.0%} valid disparities on a real crop"


@pytest.mark.slow
@pytest.mark.parametrize("window,median", [((5, 5), True), ((7, 7), False)])
def test_middlebury_full_size(shared_data, window, median):
    d = shared_data("stereo_middlebury/cones_2003_quarter")
    left = cv2.imread(str(d / "im2.png"), cv2.IMREAD_GRAYSCALE)
    right = cv2.imread(str(d / "im6.png"), cv2.IMREAD_GRAYSCALE)
    cfg = StereoConfig(disparities=64, window=window, median=median)
    d16, info = run_census_rtl(left, right, cfg, stalls=("random", "random", "random"), seed=7)
    msg = first_mismatch(d16.astype(np.int64), stereo_model(left, right, cfg).astype(np.int64), "cones")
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
    cfg = StereoConfig(disparities=64)
    ml, mr = rectify_pair(left, right, cl, cr, "model")
    rl, rr = rectify_pair(left, right, cl, cr, "rtl")
    assert np.array_equal(ml, rl) and np.array_equal(mr, rr)
    want = stereo_model(ml, mr, cfg)
    got, info = run_census_rtl(rl, rr, cfg)
    msg = first_mismatch(got.astype(np.int64), want.astype(np.int64), "picasso")
    assert msg is None, msg
    assert (want > 0).mean() > 0.2


def test_stereo_command_rtl_backend(tmp_path):
    """``tarmac stereo --backend rtl`` writes the model's map (the SMALL build, 48x24)."""
    from tarmac.cli import main

    rng = np.random.default_rng(30)
    left, right = random_pair(rng)
    cv2.imwrite(str(tmp_path / "l.png"), left)
    cv2.imwrite(str(tmp_path / "r.png"), right)
    for backend in ("rtl", "model"):
        assert main(["stereo", str(tmp_path / "l.png"), str(tmp_path / "r.png"), str(tmp_path / f"{backend}.png"),
                     "-D", "16", "--uniqueness", "10", "--backend", backend]) == 0
    got = cv2.imread(str(tmp_path / "rtl.png"), cv2.IMREAD_UNCHANGED)
    want = cv2.imread(str(tmp_path / "model.png"), cv2.IMREAD_UNCHANGED)
    assert np.array_equal(got, want) and (want > 0).any()


@pytest.mark.slow
@pytest.mark.parametrize("agg", [0, 1])
def test_128_disparities(agg):
    """D = 128 (a 192x20 random pair with a 70-pixel shift), with and without the SGM path."""
    rng = np.random.default_rng(40)
    left, right = random_pair(rng, 20, 192, 70)
    cfg = StereoConfig(disparities=128, aggregation="sgm" if agg else "none", paths=1, uniqueness=5)
    d16, info = run_census_rtl(left, right, cfg, stalls=("random", "random", "random"), seed=3)
    want = stereo_model(left, right, cfg)
    msg = first_mismatch(d16.astype(np.int64), want.astype(np.int64), "D=128")
    assert msg is None, msg
    assert np.mean(np.abs(want[want > 0] / 16.0 - 70) <= 1) > 0.8
