"""tarmac_threshold on the declarative harness: the worked example of docs/harness.md.

RTL == :mod:`tarmac.models.threshold` bit for bit on random frames under every stall mix
(with the 1.00 pixel per clock check), on a real image, on tiny frames whose settings
change one clock before each start of frame while the core holds its input back, and on
pixels before the first start of frame (dropped, sticky flag, resync, clear).
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models.threshold import threshold_model, threshold_stream_model
from tarmac.sim.check import SMOKE2, assert_stream, frames_to_beats, stall_id
from tarmac.sim.video_tb import In, VideoTB

pytestmark = pytest.mark.rtl


def tb(data_w: int = 8, cfg_lead: int = 1, scramble: bool = True) -> VideoTB:
    # cfg_scramble: the pins are complemented right after each SOF handshake, so a core
    # that does not use what it captured there fails.
    return VideoTB("common/threshold", f"w{data_w}",
                   inputs=[In("s_axis", cfg_lead=cfg_lead, cfg_scramble=scramble)],
                   status=["status_err"], clear="err_clear")


def cfg(thresh: int, lo: int, hi: int) -> dict[str, int]:
    return {"cfg_thresh": thresh, "cfg_lo": lo, "cfg_hi": hi}


def test_random_frames(stalls2):
    """Three frames of different sizes, each with its own settings, back to back."""
    rng = np.random.default_rng(stall_id(stalls2).__hash__() % 1000)
    t, want = tb(), []
    for k, (h, w) in enumerate([(12, 33), (5, 7), (12, 33)]):
        img = rng.integers(0, 256, (h, w), dtype=np.uint8)
        s = tuple(int(v) for v in rng.integers(0, 256, 3))
        t.frame(img, cfg(*s)).expect(h, w)
        want.append(threshold_model(img, *s))
    res = t.run(stalls2, seed=1)
    assert_stream(res, want, stalls=stalls2)
    assert res.status["status_err"].tolist() == [0, 0, 0] and res.final["status_err"] == 0


@pytest.mark.parametrize("stalls", SMOKE2, ids=stall_id)
def test_real_image(shared_data, stalls):
    img = cv2.imread(str(shared_data("calib_chessboard_opencv_stereo/images/left01.jpg")),
                     cv2.IMREAD_GRAYSCALE)
    h, w = img.shape
    res = tb().frame(img, cfg(128, 0, 255)).expect(h, w).run(stalls, seed=2)
    # The model against OpenCV's binary threshold (src > 127 -> 255) on the same image.
    _, ocv = cv2.threshold(img, 127, 255, cv2.THRESH_BINARY)
    assert_stream(res, [ocv], stalls=stalls)
    assert (threshold_model(img, 128, 0, 255) == ocv).all()


@pytest.mark.parametrize("scramble", [False, True], ids=["pins-held", "pins-scrambled"])
@pytest.mark.parametrize("lead", [0, 1])
@pytest.mark.parametrize("stalls", [("none", "none"), ("none", "random"), ("none", "periodic")],
                         ids=stall_id)
def test_tiny_frames_settings_per_frame(stalls, lead, scramble):
    """Issue 7's probe on this core: three 1x1 frames then a 2x1 frame, each frame's settings
    written `lead` clocks before its SOF is offered (with output stalls the input is held
    back while they change); every frame must use its own settings, 5 beats out."""
    t, want = tb(cfg_lead=lead, scramble=scramble), []
    for pix, s in [([[10]], (5, 1, 2)), ([[20]], (30, 3, 4)), ([[30]], (30, 5, 6)),
                   ([[40, 50]], (45, 7, 8))]:
        img = np.array(pix, dtype=np.uint8)
        t.frame(img, cfg(*s)).expect(*img.shape)
        want.append(threshold_model(img, *s))
    res = t.run(stalls, seed=3)
    assert_stream(res, want)
    assert [f.tolist() for f in want] == [[[2]], [[3]], [[6]], [[7, 8]]]
    assert res.final["status_err"] == 0


@pytest.mark.parametrize("stalls", SMOKE2, ids=stall_id)
def test_pixels_before_sof(stalls):
    """Beats before the first SOF: dropped, status_err set and cleared, next frame exact."""
    rng = np.random.default_rng(4)
    img = rng.integers(0, 256, (6, 9), dtype=np.int64)
    stray = np.array([[1, 0, 0], [200, 0, 1], [7, 0, 0]], dtype=np.int64)
    beats = np.concatenate([stray, frames_to_beats(img), frames_to_beats(img[::-1])])
    settings = [(100, 11, 22), (50, 33, 44)]
    want, err = threshold_stream_model(beats, settings)
    t = tb()
    t.beats(beats[:3 + img.size], cfg(*settings[0]))
    t.beats(beats[3 + img.size:], cfg(*settings[1]))
    t.expect(6, 9).expect(6, 9)
    res = t.run(stalls, seed=5)
    assert_stream(res, [want[:img.size, 0].reshape(6, 9), want[img.size:, 0].reshape(6, 9)])
    assert err == 1
    assert res.status["status_err"].tolist() == [1, 0]  # raised by the stray beats
    assert res.status_cleared["status_err"].tolist() == [0, 0]
    assert res.final["status_err"] == 0


def test_wide_pixels():
    """DATA_W = 12: full-range settings and pixels."""
    rng = np.random.default_rng(6)
    img = rng.integers(0, 4096, (8, 16), dtype=np.uint16)
    res = tb(12).frame(img, cfg(2048, 4095, 1)).expect(8, 16).run(("random", "random"), seed=6)
    assert_stream(res, [threshold_model(img, 2048, 4095, 1, data_w=12)])
