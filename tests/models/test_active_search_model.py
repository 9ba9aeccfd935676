"""The active-search model against independent references: OpenCV's matchTemplate
(TM_CCOEFF_NORMED is float ZNCC; TM_SQDIFF's peer for SAD is a brute-force loop), the
second-best and neighbour rules on hand-made score maps, the packet layouts."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models import active_search as am


@pytest.mark.parametrize("shape", [(11, 11), (8, 16)])
def test_zncc_map_matches_opencv(shape):
    rng = np.random.default_rng(1)
    img = cv2.GaussianBlur(rng.integers(0, 256, (60, 80), dtype=np.uint8), (5, 5), 1.5)
    ph, pw = shape
    sig = img[20:20 + ph, 30:30 + pw].copy()
    s = am.zncc_map(sig, img)
    ref = cv2.matchTemplate(img.astype(np.float32), sig.astype(np.float32), cv2.TM_CCOEFF_NORMED)
    assert s.shape == ref.shape
    assert np.abs(s / am.ONE - ref).max() < 3e-3            # float32 peer; Q2.14 truncation
    assert s[20, 30] == am.ONE and s.max() == am.ONE and s.min() >= -am.ONE


def test_sad_map_brute_force_and_flat_zncc():
    rng = np.random.default_rng(2)
    img = rng.integers(0, 256, (20, 25), dtype=np.uint8)
    sig = rng.integers(0, 256, (8, 16), dtype=np.uint8)
    s = am.sad_map(sig, img)
    for y, x in [(0, 0), (5, 7), (12, 9)]:
        assert s[y, x] == np.abs(img[y:y + 8, x:x + 16].astype(int) - sig).sum()
    assert (am.zncc_map(np.full((8, 16), 9, np.uint8), img) == 0).all()   # flat signature
    assert (am.zncc_map(sig, np.full((20, 25), 200, np.uint8)) == 0).all()  # flat frame


def test_best_second_neighbours_and_ties():
    flat = np.full((30, 30), 50, np.uint8)
    r = am.search(flat, am.Request(am.SAD, 4, 5, 6, 3, np.full((11, 11), 50, np.uint8)))
    assert (r.x, r.y, r.score) == (4, 5, 0)                  # ties: the first in raster order
    assert r.second == 0 and r.left is None and r.up is None and r.right == 0 and r.down == 0
    r = am.search(flat, am.Request(am.SAD, 4, 5, 2, 2, np.full((11, 11), 50, np.uint8)))
    assert r.second is None                                  # all positions within the 3x3
    assert am.subpixel(r) == (0.0, 0.0)


def test_subpixel_on_a_shifted_peak():
    x = np.arange(40, dtype=float)
    g = np.exp(-((x[None, :] - 20.3) ** 2 + (x[:, None] - 17.8) ** 2) / 18.0)
    img = np.clip(g * 255, 0, 255).astype(np.uint8)
    yy, xx = np.mgrid[0:11, 0:11]
    sig = np.clip(np.exp(-((xx - 5.0) ** 2 + (yy - 5.0) ** 2) / 18.0) * 255, 0, 255).astype(np.uint8)
    r = am.search(img, am.Request(am.ZNCC, 10, 8, 10, 10, sig))
    dx, dy = am.subpixel(r)
    assert abs(r.x + 5 + dx - 20.3) < 0.25 and abs(r.y + 5 + dy - 17.8) < 0.25


def test_requests_checked():
    img = np.zeros((30, 40), np.uint8)
    sig = np.zeros((11, 11), np.uint8)
    am.check_request(am.Request(0, 0, 0, 30, 20, sig), img.shape, 11, 11, 2048, 1024)
    with pytest.raises(ValueError):
        am.check_request(am.Request(0, 0, 0, 31, 20, sig), img.shape, 11, 11, 2048, 1024)
    with pytest.raises(ValueError):
        am.check_request(am.Request(0, 0, 0, 30, 20, sig), img.shape, 11, 11, 1024, 1024)


def test_slam_host_search_agrees_with_the_core_model():
    """``tarmac.slam.zncc.search`` (patch centres, inclusive box) and the core model (top-left
    positions) give the same best position, score, second best and sub-pixel offset."""
    from tarmac.slam import zncc
    rng = np.random.default_rng(7)
    img = cv2.GaussianBlur(rng.integers(0, 256, (80, 100), dtype=np.uint8), (5, 5), 1.2)
    for _ in range(20):
        cx, cy = int(rng.integers(10, 90)), int(rng.integers(10, 70))
        sig = img[cy - 5:cy + 6, cx - 5:cx + 6].copy()
        x0, y0 = cx - int(rng.integers(1, 6)), cy - int(rng.integers(1, 6))
        x1, y1 = x0 + int(rng.integers(3, 9)), y0 + int(rng.integers(3, 9))
        host = zncc.search(sig, img, x0, y0, x1, y1)
        hx0, hy0 = max(x0, 5), max(y0, 5)
        hx1, hy1 = min(x1, 94), min(y1, 74)
        r = am.search(img, am.Request(am.ZNCC, hx0 - 5, hy0 - 5, hx1 - hx0 + 1, hy1 - hy0 + 1, sig))
        assert (host[0], host[1], host[2]) == (r.x + 5, r.y + 5, r.score)
        if r.second is not None:
            assert host[3] == r.second
        assert np.allclose(host[4:], am.subpixel(r))


def test_brief_mode_brute_force_and_true_match():
    """BRIEF mode: the points are the Harris pattern's first 128 pairs scaled onto the patch;
    brief_map equals the Hamming distance of patch_descriptor at every window (brute force);
    the window the descriptor came from scores 0 and wins; a host descriptor is sent as given."""
    from tarmac.models import brief

    pts = am.brief_points(11, 11)
    pat = brief.pattern(256)[:128]
    assert am.brief_bits(11, 11) == 128 and am.brief_bits(2, 2) == 32 and pts.shape == (256, 2)
    assert pts[:, 0].max() <= 10 and pts[:, 1].max() <= 10 and pts.min() >= 0
    assert pts[0].tolist() == [(pat[0, 1] + 12) * 11 // 25, (pat[0, 0] + 12) * 11 // 25]
    rng = np.random.default_rng(5)
    img = rng.integers(0, 256, (28, 36), dtype=np.uint8)
    sig = img[9:20, 13:24].copy()
    req = am.Request(am.BRIEF, 8, 5, 12, 10, sig)
    region = img[5:5 + 10 + 10, 8:8 + 12 + 10]
    got = am.brief_map(am.patch_descriptor(sig), region, 11, 11)
    want = np.array([[int((am.patch_descriptor(region[y:y + 11, x:x + 11])
                           != am.patch_descriptor(sig)).sum()) for x in range(12)]
                     for y in range(10)])
    assert np.array_equal(got, want)
    r = am.search(img, req)
    assert (r.x, r.y, r.score, r.mode) == (13, 9, 0, am.BRIEF) and r.second > 0
    desc = rng.random(128) < 0.5
    words = am.request_words(am.Request(am.BRIEF, 8, 5, 12, 10, sig, desc), last=False)
    bits = [(words[3 + i // 32] >> (i % 32)) & 1 for i in range(128)]
    assert bits == desc.astype(int).tolist() and not any(words[7:])
    with pytest.raises(ValueError):
        am.check_request(am.Request(am.BRIEF, 0, 0, 1, 1, sig, desc[:64]), img.shape, 11, 11,
                         512, 64)
