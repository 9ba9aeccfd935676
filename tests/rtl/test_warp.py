"""RTL of ``tarmac_warp`` against the golden model ``tarmac.models.warp.warp_model``.

Through the declarative testbench (``tarmac.sim.warp_rtl.warp_tb`` on ``VideoTB``, each
frame's settings written one clock before its SOF is offered): every output frame is
compared whole, bit for bit (``assert_stream``: monitors silent, no stray beat, 1.00 pixel
per clock wherever nothing stalls); stalls none/periodic/random on the input and the output. Small builds (48x32, N_LINES 16)
carry the random cases, one large build (1024x768, N_LINES 256) the real images.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.geometry import homography as g
from tarmac.models import warp as wm
from tarmac.sim.check import STALLS2, assert_stream, mismatch, stall_id
from tarmac.sim.remap_rtl import to_words
from tarmac.sim.warp_rtl import FIFO_PINS, parameters, run_tb, run_warp_rtl, settings, warp_tb

pytestmark = pytest.mark.rtl

W, H, NL = 48, 32, 16
SMALL = {1: parameters(1, W, H, NL), 3: parameters(3, W, H, NL)}
BIG = parameters(1, 1024, 768, 256)
ALL_STALLS = STALLS2
NONE = ("none", "none")


def add(tb, img, co, fill=0, channels=1):
    """Queue a frame announced at its own size with these coefficients and fill."""
    h, w = img.shape[:2]
    return tb.frame(img, settings(co, fill, channels, size=(w, h)))


def status(res):
    return [int(v) for v in res.status["status_err"]]


def image(rng, channels, h=H, w=W):
    return rng.integers(0, 256, (h, w) if channels == 1 else (h, w, 3), dtype=np.uint8)


def cases(rng, size):
    """One homography of each kind, plus one that reaches beyond the cache."""
    return [g.random_homography(k, size, rng) for k in ("rotation", "perspective", "birdseye", "far")]


RGB_STALLS = [("none", "none"), ("random", "random"), ("periodic", "random")]
RANDOM_CASES = [(1, s) for s in ALL_STALLS] + [(3, s) for s in RGB_STALLS]


@pytest.mark.parametrize("channels, stalls", RANDOM_CASES,
                         ids=[f"{'mono' if c == 1 else 'rgb'}-{'-'.join(s)}" for c, s in RANDOM_CASES])
def test_random_frames(channels, stalls):
    """Four frames back to back, each with its own H (rotation, perspective, bird's eye, beyond
    the cache), then a smaller frame with a source smaller than the frame; flags as the model's."""
    rng = np.random.default_rng(10 * ALL_STALLS.index(stalls) + channels)
    tb, want, flags = warp_tb(SMALL[channels]), [], []
    for k, Hm in enumerate(cases(rng, (W, H))):
        img = image(rng, channels)
        co = wm.quantize(Hm, (W, H))
        fill = int(rng.integers(0, 256))
        out, fl = wm.warp_model(img, co, n_lines=NL, fill=fill, return_flags=True)
        add(tb, img, co, fill, channels).expect(H, W)
        want.append(out)
        flags.append(fl["reach_error"])
    # 40x24 frame whose source is the top-left 30x20 (the rest of the frame is never sampled)
    img = image(rng, channels, 24, 40)
    co = wm.quantize(g.random_homography("perspective", (30, 20), rng), (30, 20), (30, 20))
    co = wm.WarpCoefficients(co.n, co.d, (40, 24), (30, 20))
    src = np.ascontiguousarray(img[:20, :30])
    add(tb, img, co, 5, channels).expect(24, 40)
    want.append(wm.warp_model(src, co, n_lines=NL, fill=5))
    flags.append(None)
    res = run_tb(tb, SMALL[channels], stalls=stalls, seed=3)
    assert_stream(res, want, stalls=stalls)
    assert flags[3], "the 'far' case must reach beyond the 16-line cache"
    st = status(res)
    assert all(v & 7 == 0 for v in st), st
    # status[k] is read after frame k's last beat, when frame k+1's first words may already
    # have been issued: a frame is checked alone where its successor raises nothing.
    for k in range(4):
        if flags[k]:
            assert st[k] & 8, f"frame {k}: model reaches beyond the cache, status_err {st[k]:#x}"
        elif not (k + 1 < 4 and flags[k + 1]):
            assert not st[k] & 8, f"frame {k}: status_err {st[k]:#x}, the model reaches nothing"


def test_throughput_back_to_back():
    """No stall: every frame takes exactly W·H clocks from its first to its last beat."""
    rng = np.random.default_rng(9)
    tb, want = warp_tb(SMALL[1]), []
    for Hm in cases(rng, (W, H))[:3]:
        img = image(rng, 1)
        co = wm.quantize(Hm, (W, H))
        add(tb, img, co).expect(H, W)
        want.append(wm.warp_model(img, co, n_lines=NL))
    res = run_tb(tb, SMALL[1])
    assert_stream(res, want, stalls=NONE)
    cyc = res.cycles["m_axis"]
    per_frame = (cyc[:, 1] - cyc[:, 0] + 1).tolist()
    total = int(cyc[-1, 1] - cyc[0, 0] + 1)
    print(f"\nwarp throughput: {per_frame} clocks per {W * H}-pixel frame; 3 frames in {total} clocks")
    assert per_frame == [W * H] * 3


def test_tiny_frames_each_with_its_own_settings():
    """1x1, 2x1, 1x3, 3x2 frames back to back, each with a different H and fill."""
    rng = np.random.default_rng(12)
    tb, want = warp_tb(SMALL[1]), []
    for (w, h) in [(1, 1), (2, 1), (1, 3), (3, 2), (1, 1)]:
        img = image(rng, 1, h, w)
        Hm = g.rotation_about(((w - 1) / 2, (h - 1) / 2), rng.uniform(-0.5, 0.5), 1.0, rng.uniform(-1, 1, 2))
        co = wm.quantize(Hm, (w, h))
        fill = int(rng.integers(0, 256))
        add(tb, img, co, fill).expect(h, w)
        want.append(wm.warp_model(img, co, n_lines=NL, fill=fill))
    for stalls in [NONE, ("random", "random")]:
        assert_stream(run_tb(tb, SMALL[1], stalls=stalls, seed=1), want)


MALFORMED = ["short_line", "missing_tlast", "missing_sof", "sof_mid_frame"]


def _beats(words):
    h, w = words.shape
    return [[int(v), int(i == 0), int(i % w == w - 1)] for i, v in enumerate(words.ravel())]


@pytest.mark.parametrize("stalls", [("none", "none"), ("random", "random")], ids=["none", "random"])
@pytest.mark.parametrize("case", MALFORMED)
def test_malformed(case, stalls):
    """A bad frame, then a good one: no hang, good frame exact, the flag set and cleared."""
    rng = np.random.default_rng(MALFORMED.index(case))
    co = wm.quantize(g.random_homography("rotation", (W, H), rng), (W, H))
    img = image(rng, 1)
    beats = _beats(to_words(image(rng, 1)))
    if case == "short_line":
        del beats[5 * W + 30:6 * W]
        beats[5 * W + 29][2] = 1
        bit, bad_output = 1, True
    elif case == "missing_tlast":
        beats[7 * W + W - 1][2] = 0
        extra = [[int(v), 0, 0] for v in rng.integers(0, 256, 5)]
        extra[-1][2] = 1
        beats[8 * W:8 * W] = extra
        bit, bad_output = 1, True
    elif case == "missing_sof":
        beats[0][1] = 0
        bit, bad_output = 2, False
    else:
        del beats[10 * W:]
        bit, bad_output = 2, True
    tb = warp_tb(SMALL[1]).beats(beats, settings(co, 0, 1, size=(W, H)))
    if bad_output:
        tb.expect(H, W)
    add(tb, img, co).expect(H, W)
    res = run_tb(tb, SMALL[1], stalls=stalls, seed=11)
    good = len(res.frames["m_axis"]) - 1
    assert_stream(res, ([None] if bad_output else []) + [wm.warp_model(img, co, n_lines=NL)],
                  stalls=stalls)
    st, cleared = status(res), res.status_cleared["status_err"].tolist()
    assert st[0] == bit, f"status_err after frame 0: {st[0]:#x}, want {bit:#x}"
    assert cleared[0] == 0
    assert st[good] == (bit if good == 0 else 0)
    assert res.final["status_err"] == 0


def _real_cases(shared_data):
    graf = shared_data("homography_oxford_graf/graf")
    chess = shared_data("calib_chessboard_opencv_stereo/images/left01.jpg")
    fish = shared_data("fisheye_ocamcalib/test_fisheye.jpg")
    g1 = cv2.imread(str(graf / "img1.png"), cv2.IMREAD_GRAYSCALE)
    H12 = np.loadtxt(graf / "H1to2p")
    c = cv2.imread(str(chess), cv2.IMREAD_GRAYSCALE)
    f = cv2.imread(str(fish), cv2.IMREAD_GRAYSCALE)
    return {
        "graf_H1to2p": (g1, H12),
        "chessboard_birdseye": (c, g.tilt((c.shape[1], c.shape[0]), np.radians(-30), f=700)),
        "fisheye_rotation": (f, g.rotation_about((f.shape[1] / 2, f.shape[0] / 2), np.radians(7), 1.05)),
    }


REAL = ["graf_H1to2p", "chessboard_birdseye", "fisheye_rotation"]
REAL_STALLS = [("none", "none"), ("random", "random"), ("periodic", "periodic"), ("none", "random"), ("random", "none")]


# default: one real image without stalls (W·H clocks); the real images under stalls are slow (the
# default run has the 9 stall mixes on random H)
DEFAULT_REAL = {("chessboard_birdseye", NONE)}
REAL_CASES = [pytest.param(n, s, id=f"{n}-{stall_id(s)}",
                           marks=() if (n, s) in DEFAULT_REAL else pytest.mark.slow)
              for n in REAL for s in REAL_STALLS]


@pytest.mark.parametrize("name, stalls", REAL_CASES)
def test_real_image(shared_data, name, stalls):
    """Real images at full size on the 1024x768 build; no stall: exactly W·H clocks."""
    img, Hm = _real_cases(shared_data)[name]
    want, flags = wm.warp_model(img, Hm, n_lines=256, fill=0, return_flags=True)
    got, info = run_warp_rtl(img, Hm, n_lines=256, max_w=BIG["MAX_W"], max_h=BIG["MAX_H"], stalls=stalls, seed=5)
    msg = mismatch(got, want, name)
    assert msg is None, msg
    assert info["reach_error"] == flags["reach_error"]
    if stalls == NONE:
        assert info["cycles"][1] - info["cycles"][0] + 1 == img.size


def test_run_warp_rtl_sizes_and_errors():
    rng = np.random.default_rng(3)
    img = image(rng, 1, 20, 30)
    Hm = g.rotation_about((15, 10), 0.2, 1.2, (4, 2))
    for size in [(40, 24), (20, 12)]:  # larger output (padded source), smaller (crop)
        got, _ = run_warp_rtl(img, Hm, size=size, n_lines=16, max_w=W, max_h=H)
        np.testing.assert_array_equal(got, wm.warp_model(img, Hm, size=size, n_lines=16))
    with pytest.raises(TarmacError, match="8-bit"):
        run_warp_rtl(img.astype(np.uint16), Hm)
    with pytest.raises(TarmacError, match="larger than"):
        run_warp_rtl(img, Hm, size=(60, 20), max_w=W, max_h=H, n_lines=16)


@pytest.mark.parametrize("stalls", [NONE, ("random", "random")], ids=["none", "random"])
@pytest.mark.parametrize("shape", [(H, W), (1, 1), (2, 3)], ids=["48x32", "1x1", "3x2"])
def test_homography_taken_at_its_own_sof(shape, stalls):
    """The homography and source-size pins hold frame i's values only while its SOF beat is
    on offer, random values in every other clock (``cfg_scramble="noise"``): every frame
    still gets its own H (a capture one clock early or late fails). Size and fill go with
    every beat through remap's input skid buffer (see ``FIFO_PINS``): written as usual."""
    rng = np.random.default_rng(31 + shape[0])
    h, w = shape
    tb, want = warp_tb(SMALL[1], cfg_scramble="noise", cfg_scramble_pins=FIFO_PINS), []
    for k in range(6):
        img = image(rng, 1, h, w)
        Hm = g.rotation_about(((w - 1) / 2, (h - 1) / 2), rng.uniform(-0.6, 0.6), rng.uniform(0.8, 1.2), rng.uniform(-2, 2, 2))
        if h > 1 and k % 2:
            Hm = g.random_homography(("perspective", "birdseye")[k % 4 // 2], (w, h), rng)
        if h == 1:  # a one-pixel source: either the pixel itself or nothing (fill)
            Hm = np.eye(3) if k % 2 == 0 else g.rotation_about((0, 0), 0.0, 1.0, (5, 0))
        co = wm.quantize(Hm, (w, h))
        add(tb, img, co, 3).expect(h, w)
        want.append(wm.warp_model(img, co, n_lines=NL, fill=3))
    assert len({tuple(x.ravel()) for x in want}) > 1
    # (no rate check: a frame whose H reads rows ahead of the input waits for them)
    assert_stream(run_tb(tb, SMALL[1], stalls=stalls, seed=2), want)


def test_stage_rtl_backend_equals_model():
    """``tarmac.stages.run("warp", ..., backend="rtl")`` (what ``tarmac warp --backend rtl``
    runs) equals the model stage, image and reach flag; a 48x32 frame reuses the small build."""
    from tarmac import stages

    rng = np.random.default_rng(41)
    img = image(rng, 1)
    Hm = g.random_homography("perspective", (W, H), rng)
    inputs, settings_ = {"frame": img, "homography": Hm}, {"size": None, "n_lines": NL, "fill": 7}
    want, flags = stages.run("warp", inputs, settings_, backend="model")
    got, info = stages.run("warp", inputs, settings_, backend="rtl")
    assert (msg := mismatch(got, want, "stage warp")) is None, msg
    assert info["reach_error"] == flags["reach_error"] and info["parameters"] == SMALL[1]
