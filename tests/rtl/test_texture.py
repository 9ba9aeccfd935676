"""RTL of ``tarmac_texture`` against ``tarmac.models.texture``, bit for bit (class bytes).

Through the declarative testbench (``tarmac.sim.texture_rtl`` on ``VideoTB``): whole frames
compared with the model's stream (``stream_mask``), framing and handshakes checked by the
monitors, frame size scrambled right after each start-of-frame handshake, 1.00 pixel per
clock without stalls. Small builds (MAX 48x32) with the built-in (trained) stumps and with a
model whose thresholds sit on the features of the test frames (so that every stump flips
inside a frame); the cluster variant (CLUSTER = 1, shade and prominence) on real crops and
synthetic frames with stumps on all ten features; full size ``slow``.
"""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models import texture as tm
from tarmac.sim.axis import STALL_KINDS, pack_rgb
from tarmac.sim.check import assert_stream, frames_to_beats
from tarmac.sim.texture_rtl import run_frames, settings, texture_tb

pytestmark = pytest.mark.rtl

MW, MH = 48, 32


def _textured(rng, h, w):
    """Blocks of flat colour and of noise: both classes and every feature range."""
    img = rng.integers(0, 256, (h, w, 3), dtype=np.uint8)
    for _ in range(4):
        y, x = rng.integers(0, h), rng.integers(0, w)
        img[y:y + rng.integers(4, 16), x:x + rng.integers(4, 24)] = rng.integers(0, 256, 3)
    return img


def _busy_model(imgs, seed=0, cluster=False):
    """Stumps with thresholds at feature quantiles of these frames, random weights
    (``cluster``: over the 10 features of the cluster variant)."""
    rng = np.random.default_rng(seed)
    fv = np.concatenate([f[full] for f, full in (tm.stream_features(i, cluster) for i in imgs)])
    k = np.arange(tm.MAX_STUMPS) % (tm.N_CLUSTER if cluster else tm.N_FEATURES)
    thr = [int(np.quantile(fv[:, kk], rng.uniform(0.2, 0.8))) for kk in k]
    le, gt = rng.integers(-3000, 3000, tm.MAX_STUMPS), rng.integers(-3000, 3000, tm.MAX_STUMPS)
    if cluster:  # the median score folded into stump 0: both classes about equally often
        b = int(np.median(tm.score(fv, tm.Model(k, thr, le, gt, {}))))
        le[0] -= b
        gt[0] -= b
    return tm.Model(k, thr, le, gt, {})


def _frames(seed):
    rng = np.random.default_rng(seed)
    return [_textured(rng, 32, 48), cv2.GaussianBlur(_textured(rng, 20, 33), (5, 5), 0), _textured(rng, 32, 48)]


BUSY = _busy_model(_frames(100))


def test_random_frames(stalls2):
    imgs = _frames(hash((stalls2, 1)) % 2**32)
    res = run_frames(imgs, MW, MH, BUSY, stalls=stalls2, seed=2)
    want = [tm.stream_mask(i, BUSY) for i in imgs]
    assert any(w.any() and (w == 0).sum() > w.size // 2 for w in want)  # both classes present
    assert_stream(res, want, stalls=stalls2)
    assert res.final["err_frame"] == 0


def test_default_model_and_tiny_frames():
    rng = np.random.default_rng(3)
    imgs = [_textured(rng, 32, 48), _textured(rng, 32, 48)]
    res = run_frames(imgs, MW, MH, scramble=False)
    assert_stream(res, [tm.stream_mask(i, tm.default_model()) for i in imgs], stalls=("none", "none"))
    tiny = [rng.integers(0, 256, s + (3,), dtype=np.uint8)
            for s in [(1, 1), (2, 2), (8, 9), (7, 9), (8, 8), (1, 48), (32, 1), (9, 10)]]
    res = run_frames(tiny, MW, MH, BUSY, stalls=("random", "random"))
    assert_stream(res, [tm.stream_mask(i, BUSY) for i in tiny])


def test_real_images_and_cluster_variant(shared_data):
    """Real crops and synthetic frames through the CLUSTER = 1 build (shade, prominence as
    features 8, 9) == the model's cluster variant, with stumps on all ten features flipping
    inside the frames (features 0 ... 7 are the default build's datapath), under random
    stalls and without (1.00 pixel per clock). One build for both."""
    rng = np.random.default_rng(4)
    imgs = []
    for rel in ("homography_oxford_graf/graf/img2.png", "ir_vis_roadscene/vis/FLIR_00006.jpg"):
        img = cv2.imread(str(shared_data(rel)), cv2.IMREAD_COLOR)[..., ::-1]
        y, x = rng.integers(0, img.shape[0] - 32), rng.integers(0, img.shape[1] - 48)
        imgs.append(np.ascontiguousarray(img[y:y + 32, x:x + 48]))
    imgs += _frames(9)
    model = _busy_model(imgs, 5, cluster=True)
    assert model.cluster and {8, 9} <= set(model.feature.tolist())
    want = [tm.stream_mask(i, model) for i in imgs]
    # the two attributes decide: without the stumps on them the classes differ
    off = model.feature >= 8
    base = tm.Model(model.feature, model.threshold, np.where(off, 0, model.le), np.where(off, 0, model.gt), {})
    assert sum(int((tm.stream_mask(i, base) != w).sum()) for i, w in zip(imgs, want)) > 100
    for stalls, seed in ((("random", "random"), 5), (("none", "none"), 11)):
        res = run_frames(imgs, MW, MH, model, stalls=stalls, seed=seed)
        assert_stream(res, want, stalls=stalls)
        assert res.final["err_frame"] == 0


def test_malformed_frames():
    """Junk without a SOF (dropped), a frame cut by the next SOF (its classes so far), then an
    exact frame; the sticky flag is set."""
    rng = np.random.default_rng(6)
    a, b, c = (_textured(rng, 32, 48) for _ in range(3))
    tb = texture_tb(MW, MH, BUSY)
    tb.frame(a, settings(a)).expect(32, 48)
    tb.beats(np.stack([rng.integers(0, 1 << 24, 9), np.zeros(9), np.ones(9)], 1))
    tb.beats(frames_to_beats(pack_rgb(b))[:700], settings(b)).expect_beats(700)
    tb.frame(c, settings(c)).expect(32, 48)
    res = tb.run(stalls=("random", "random"), seed=7)
    assert_stream(res, [tm.stream_mask(a, BUSY), None, tm.stream_mask(c, BUSY)])
    assert (res.frames["m_axis"][1][:, 0] == tm.stream_mask(b, BUSY).ravel()[:700]).all()
    assert res.final["err_frame"] == 1


@pytest.mark.slow
@pytest.mark.parametrize("stall", STALL_KINDS)
def test_full_size(shared_data, stall):
    img = cv2.imread(str(shared_data("homography_oxford_graf/graf/img1.png")), cv2.IMREAD_COLOR)[..., ::-1]
    img = np.ascontiguousarray(cv2.resize(img, (1024, 768)))
    stalls = (stall, stall)
    res = run_frames([img], 1024, 768, stalls=stalls, scramble=stall != "none")
    assert_stream(res, [tm.stream_mask(img, tm.default_model())], stalls=stalls)
