"""RTL of ``tarmac_sobel`` against ``tarmac.models.sobel``, bit for bit (packed words)."""

from __future__ import annotations

import itertools

import cv2
import numpy as np
import pytest

from tarmac.models import sobel as sm
from tarmac.sim.axis import STALL_KINDS, pack_rgb
from tarmac.sim.harris_rtl import frame_beats
from tarmac.sim.sobel_rtl import run

pytestmark = pytest.mark.rtl

MW, MH = 40, 30


def check(res: dict, imgs: list, thresholds: list) -> None:
    assert res["errors"] == "", res["errors"]
    off = 0
    for k, (img, t) in enumerate(zip(imgs, thresholds)):
        h, w = img.shape[:2]
        got = res["words"][off:off + h * w].reshape(h, w)
        off += h * w
        want = sm.stream_words(img, t)
        bad = np.argwhere(got != want)
        assert bad.size == 0, (f"frame {k}: {len(bad)} words differ; first at x={bad[0][1]}, "
                               f"y={bad[0][0]}: rtl {got[tuple(bad[0])]:#x}, model {want[tuple(bad[0])]:#x}")


@pytest.mark.parametrize("src_stall,snk_stall", list(itertools.product(STALL_KINDS, repeat=2)))
def test_random_frames(src_stall, snk_stall):
    rng = np.random.default_rng(hash((src_stall, snk_stall, 1)) % 2**32)
    imgs = [rng.integers(0, 256, (30, 40, 3), dtype=np.uint8),
            (rng.random((13, 27, 3)) < 0.5).astype(np.uint8) * 255,
            rng.integers(0, 256, (30, 40, 3), dtype=np.uint8)]
    thr = [0, 200, 60]
    res = run(imgs, thr, MW, MH, src_stall=src_stall, snk_stall=snk_stall, seed=2, scramble=True)
    check(res, imgs, thr)


def test_throughput_and_tiny_frames():
    rng = np.random.default_rng(3)
    imgs = [rng.integers(0, 256, s + (3,), dtype=np.uint8) for s in [(30, 40), (30, 40)]]
    res = run(imgs, [0, 0], MW, MH, frame_len=1200)
    check(res, imgs, [0, 0])
    for first, last in res["cycles"]:
        assert (last - first + 1) / 1200 == pytest.approx(1.0, abs=1e-9)
    tiny = [rng.integers(0, 256, s + (3,), dtype=np.uint8) for s in [(1, 1), (2, 2), (3, 3), (1, 40), (30, 1)]]
    res = run(tiny, [0, 1, 2, 3, 4], MW, MH, src_stall="random", snk_stall="random", scramble=True)
    check(res, tiny, [0, 1, 2, 3, 4])


def test_real_images(shared_data):
    rng = np.random.default_rng(4)
    imgs = []
    for rel in ("homography_oxford_graf/graf/img2.png", "ir_vis_roadscene/vis/FLIR_00006.jpg"):
        img = cv2.imread(str(shared_data(rel)), cv2.IMREAD_COLOR)[..., ::-1]  # RGB
        y, x = rng.integers(0, img.shape[0] - 30), rng.integers(0, img.shape[1] - 40)
        imgs.append(np.ascontiguousarray(img[y:y + 30, x:x + 40]))
    res = run(imgs, [0, 48], MW, MH, src_stall="random", snk_stall="random", seed=5)
    check(res, imgs, [0, 48])


def test_malformed_frames():
    rng = np.random.default_rng(6)
    a, b, c = (rng.integers(0, 256, (30, 40, 3), dtype=np.uint8) for _ in range(3))
    beats = [frame_beats(pack_rgb(a)),
             np.stack([rng.integers(0, 1 << 24, 9), np.zeros(9), np.ones(9)], 1).astype(np.int64),
             frame_beats(pack_rgb(b))[:300], frame_beats(pack_rgb(c))]
    res = run(None, None, MW, MH, beats=np.concatenate(beats), settings=[(40, 30, 0)] * 3,
              n_out=1200 + 300 + 1200, src_stall="random", snk_stall="random", seed=7)
    assert res["errors"] == "" and res["err_frame"] == 1
    w = res["words"]
    assert (w[:1200] == sm.stream_words(a).ravel()).all()
    assert (w[1200:1500] == sm.stream_words(b).ravel()[:300]).all()
    assert (w[1500:] == sm.stream_words(c).ravel()).all()


@pytest.mark.slow
@pytest.mark.parametrize("stall", STALL_KINDS)
def test_full_size(shared_data, stall):
    img = cv2.imread(str(shared_data("homography_oxford_graf/graf/img1.png")), cv2.IMREAD_COLOR)[..., ::-1]
    img = np.ascontiguousarray(cv2.resize(img, (1024, 768)))
    res = run([img], [40], 1024, 768, src_stall=stall, snk_stall=stall,
              frame_len=img.shape[0] * img.shape[1] if stall == "none" else 0)
    check(res, [img], [40])
    for first, last in res["cycles"]:
        assert (last - first + 1) / (1024 * 768) == pytest.approx(1.0, abs=1e-9)
