"""BRIEF: one pattern for model and RTL, descriptor bits, Hamming matcher, graf matching."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from tarmac.models import brief, harris as hm
from tarmac.paths import RTL_DIR


def test_pattern_is_fixed_and_shared():
    p256 = brief.pattern(256)
    assert p256.shape == (256, 4) and np.abs(p256).max() <= brief.RADIUS
    assert (brief.pattern(128) == p256[:128]).all()
    assert (brief.pattern(256) == p256).all()
    assert not ((p256[:, 0] == p256[:, 2]) & (p256[:, 1] == p256[:, 3])).any()
    with pytest.raises(ValueError):
        brief.pattern(64)


def test_rtl_package_is_up_to_date():
    path = RTL_DIR / "harris" / "tarmac_brief_pattern_pkg.sv"
    text = path.read_text()
    assert text == brief.sv_package(), f"{path} is stale: run python -m tarmac.models.brief --sv {path}"
    # and the RTL's fields decode to the model's pairs
    pat = brief.pattern(256)
    for k, name in enumerate(("DX1", "DY1", "DX2", "DY2")):
        word = int(text.split(f"{name} = 1280'h")[1].split(";")[0], 16)
        got = [((word >> (5 * i)) & 0x1F) - (32 if (word >> (5 * i)) & 0x10 else 0) for i in range(256)]
        assert got == pat[:, k].tolist()


def test_descriptor_bits_by_hand():
    rng = np.random.default_rng(0)
    img = rng.integers(0, 256, (40, 50), dtype=np.uint8)
    s = brief.smooth(img).astype(int)
    d, ok = brief.describe(img, [20, 2, 30], [20, 20, 25], 256)
    assert list(ok) == [True, False, True]
    pat = brief.pattern(256)
    for row, (x, y) in zip(d[[0, 2]], [(20, 20), (30, 25)]):
        for i in (0, 1, 77, 255):
            want = s[y + pat[i, 1], x + pat[i, 0]] < s[y + pat[i, 3], x + pat[i, 2]]
            assert ((row[i // 8] >> (i % 8)) & 1) == want
    assert not d[1].any()
    hexs = brief.to_hex(d[0])
    assert len(hexs) == 64 and int(hexs, 16) & 1 == d[0][0] & 1
    d128, _ = brief.describe(img, [20], [20], 128)
    assert (d128[0] == d[0][:16]).all()


def test_smoothing_is_the_rounded_binomial():
    img = np.random.default_rng(2).integers(0, 256, (20, 20), dtype=np.uint8)
    k = np.outer([1, 4, 6, 4, 1], [1, 4, 6, 4, 1])
    s = brief.smooth(img)
    assert s[7, 9] == ((img[5:10, 7:12].astype(int) * k).sum() + 128) >> 8


def test_hamming_matcher():
    rng = np.random.default_rng(3)
    a = rng.integers(0, 256, (20, 32), dtype=np.uint8)
    b = a[::-1].copy()
    b[0, 0] ^= 0x0F
    dist = brief.hamming(a, b)
    ref = np.unpackbits(a[:, None, :] ^ b[None, :, :], axis=2).sum(axis=2)
    assert (dist == ref).all()
    m = brief.match(a, b)
    assert len(m) == 20 and (m[:, 1] == 19 - m[:, 0]).all()
    assert m[m[:, 0] == 19, 2][0] == 4
    assert len(brief.match(a, b, max_distance=0)) == 19


def test_graf_matching_rate(shared_data):
    """Harris points (4 best per 64x64 tile, NMS) + BRIEF-256 on graf 1 -> 2: the share of
    matches the ground-truth homography confirms (3 px). Measured 0.43 (ORB on the same pair:
    0.90, see bench/results/harris_quality.md); the floor guards against a broken descriptor
    (random matching gives about 0.01)."""
    from tarmac.models.brief_eval import match_pair

    d = shared_data("homography_oxford_graf/graf")
    res = match_pair(cv2.imread(str(d / "img1.png"), 0), cv2.imread(str(d / "img2.png"), 0),
                     np.loadtxt(d / "H1to2p"))
    assert res["matches"] > 100
    assert res["precision"] >= 0.35, res
