"""Golden model of the Harris core: the documented arithmetic, Algorithm 1, float reference."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models import harris as hm
from tarmac.models.window import delay_to_stream, inner_mask, stream_windows


def reference_response(img: np.ndarray, k_num=hm.K_NUM, k_shift=hm.K_SHIFT) -> np.ndarray:
    """The datasheet's arithmetic written out again, window by window (slow, obvious)."""
    f = img.astype(np.int64)
    h, w = f.shape
    kx = np.array([[-1, 0, 1]] * 3)
    out = np.zeros((h, w), np.int64)
    for y in range(2, h - 2):
        for x in range(2, w - 2):
            ix = np.zeros((3, 3), np.int64)
            iy = np.zeros((3, 3), np.int64)
            for j in range(3):
                for i in range(3):
                    p = f[y + j - 2:y + j + 1, x + i - 2:x + i + 1]
                    ix[j, i] = (p * kx).sum()
                    iy[j, i] = (p * kx.T).sum()
            a = ((hm.GAUSS * ix * ix).sum() + 1024) >> 11
            c = ((hm.GAUSS * iy * iy).sum() + 1024) >> 11
            b = ((hm.GAUSS * ix * iy).sum() + 1024) >> 11
            out[y, x] = a * c - b * b - ((k_num * (a + c) ** 2) >> k_shift)
    return out


@pytest.mark.parametrize("seed", [0, 1])
def test_response_matches_the_written_out_arithmetic(seed):
    rng = np.random.default_rng(seed)
    img = rng.integers(0, 256, (14, 17), dtype=np.uint8)
    img[3:8, 4:9] = 255  # a saturated block: the widest gradients
    np.testing.assert_array_equal(hm.response(img), reference_response(img))
    np.testing.assert_array_equal(hm.response(img, 3, 6), reference_response(img, 3, 6))


def test_widths_hold_at_the_extremes():
    """A black/white checkerboard of 1-px squares drives every product to its maximum."""
    y, x = np.mgrid[0:12, 0:12]
    for img in (((x + y) % 2 * 255).astype(np.uint8), (x % 2 * 255).astype(np.uint8),
                ((x >= 6) * 255).astype(np.uint8)):
        r = hm.response(img, 1, 3)  # k = 1/8, the largest allowed
        ref = reference_response(img, 1, 3)
        np.testing.assert_array_equal(r, ref)
        assert ref.min() >= -(2**31) and ref.max() < 2**31
        ix, iy = hm.gradients(img)
        assert np.abs(ix).max() <= 765 and np.abs(iy).max() <= 765


def test_border_is_zero_and_window_model():
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (9, 11), dtype=np.uint8)
    r = hm.response(img)
    assert (r[~inner_mask(9, 11, 2)] == 0).all() and (r[inner_mask(9, 11, 2)] != 0).any()
    win = stream_windows(img, 5)
    assert (win[6, 7] == img[2:7, 3:8]).all()        # bottom-right corner is the pixel
    d = delay_to_stream(r, 2)
    assert d[6, 7] == r[4, 5] and (d[:2] == 0).all() and (d[:, :2] == 0).all()


def test_bad_parameters():
    with pytest.raises(ValueError, match="1/8"):
        hm.response(np.zeros((8, 8), np.uint8), 3, 4)
    with pytest.raises(ValueError, match="uint8"):
        hm.response(np.zeros((8, 8), np.uint16))


def brute_tiles(r: np.ndarray, tile_log2: int, thr: int):
    t = 1 << tile_log2
    h, w = r.shape
    m = np.where(inner_mask(h, w, 2), r.astype(np.int64), hm.INT32_MIN)[:h - 2, :w - 2]
    out = {}
    for ty in range(-(-(h - 2) // t)):
        for tx in range(-(-(w - 2) // t)):
            blk = m[ty * t:(ty + 1) * t, tx * t:(tx + 1) * t]
            k = int(np.argmax(blk))        # first maximum in raster order
            yy, xx = divmod(k, blk.shape[1])
            v = int(blk[yy, xx])
            out[(ty, tx)] = (tx * t + xx, ty * t + yy, v, v > hm.INT32_MIN and v >= thr)
    return out


@pytest.mark.parametrize("shape,tile_log2", [((30, 40), 3), ((37, 70), 4), ((6, 9), 3), ((130, 131), 7)])
def test_tile_best_is_the_first_maximum(shape, tile_log2):
    rng = np.random.default_rng(shape[0])
    img = rng.integers(0, 256, shape, dtype=np.uint8)
    r = hm.response(img)
    thr = int(np.median(r))
    tp = hm.tile_best(r, tile_log2, threshold=thr)
    want = brute_tiles(r, tile_log2, thr)
    assert tp.grid == (max(k[0] for k in want) + 1, max(k[1] for k in want) + 1)
    for (ty, tx), (x, y, v, ok) in want.items():
        t = ty * tp.tiles_x + tx
        assert (tp.x[t], tp.y[t], tp.response[t], tp.valid[t]) == (x, y, v, ok)


@pytest.mark.parametrize("nms", [False, True])
def test_k_best_and_nms(nms):
    rng = np.random.default_rng(4)
    img = cv2.GaussianBlur(rng.integers(0, 256, (64, 70), dtype=np.uint8), (5, 5), 1.5)
    r = hm.response(img)
    thr = int(np.percentile(r, 80))
    # K = 1 is Algorithm 1 (with the same candidates)
    assert hm.k_best(r, 4, 1, nms, thr) == hm.tile_best(r, 4, threshold=thr, nms=nms).points()
    pts = hm.k_best(r, 5, k=3, nms=nms)
    per_tile = {}
    for p in pts:
        per_tile.setdefault(p["tile"], []).append(p["response"])
        y, x = p["y"], p["x"]
        if nms:
            assert r[y, x] == r[y - 1:y + 2, x - 1:x + 2].max()   # a local maximum
    assert all(v == sorted(v, reverse=True) and len(v) <= 3 for v in per_tile.values())
    assert hm.local_max(r)[2:-2, 2:-2].sum() < r[2:-2, 2:-2].size / 4


def graf(shared_data, n: int) -> np.ndarray:
    return cv2.imread(str(shared_data(f"homography_oxford_graf/graf/img{n}.png")), cv2.IMREAD_GRAYSCALE)


def test_float_reference_agreement(shared_data):
    """Fixed point vs float (same kernels): tile points within 1 px, response error small."""
    same, total, errs = 0, 0, []
    for n in (1, 2, 3):
        img = graf(shared_data, n)
        r = hm.response(img)
        rf = hm.float_response(img)
        rf128 = hm.float_response(img, mask=hm.GAUSS / 128.0)
        a = hm.tile_best(r, 7)
        b = hm.float_tile_best(rf128, 7)
        idx = a.in_frame()
        ok = (np.abs(a.x[idx] - b.x[idx]) <= 1) & (np.abs(a.y[idx] - b.y[idx]) <= 1)
        same += int(ok.sum())
        total += ok.size
        inner = inner_mask(*r.shape, 2)
        errs.append(np.abs(r[inner] * 256.0 - rf128[inner]).max() / np.abs(rf128).max())
        # with the thesis's float mask (sum 0.9998) the integer mask's gain 130/128 shows: ~3 %
        assert np.abs(r[inner] * 256.0 - rf[inner]).max() / np.abs(rf).max() < 0.06
    assert same / total >= 0.95, f"{same}/{total} tiles agree within 1 px"
    assert max(errs) < 2e-3, errs


def test_model_speed_is_benchmarked_not_asserted():
    # the model must simply run on a full XGA frame (speed: bench/bench_harris.py)
    r = hm.response(np.zeros((768, 1024), np.uint8))
    assert r.shape == (768, 1024) and not r.any()
