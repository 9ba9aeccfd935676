"""The belt's integer grid stages (tarmac.models.belt) against plain references."""

import numpy as np
import pytest

from tarmac.errors import TarmacError
from tarmac.models import belt as bm


def _ref_fetch(words, planes, l_occ=bm.L_OCC, l_free=bm.L_FREE):
    out = np.zeros(words.shape[:2], np.int64)
    for r in range(words.shape[0]):
        for c in range(words.shape[1]):
            for k in range(2):
                w = int(words[r, c, k])
                if not w >> 31:
                    continue
                cam, a = (w >> 28) & 3, w & ((1 << 22) - 1)
                p = planes[cam]
                if p is None or a >= p.size:
                    continue
                out[r, c] += l_occ if p.ravel()[a] else l_free
    return out


def test_fetch_combine_matches_reference():
    rng = np.random.default_rng(1)
    planes = [rng.integers(0, 2, (12, 16), dtype=np.uint8), rng.integers(0, 2, (10, 8), dtype=np.uint8),
              None, (rng.random((12, 16)) < 0.1).astype(np.uint8) * 255]
    cam = rng.integers(0, 4, (20, 30, 2))
    addr = rng.integers(0, 200, (20, 30, 2))  # some beyond the smaller images: no source
    valid = rng.random((20, 30, 2)) < 0.8
    words = np.where(valid, (1 << 31) | (cam << 28) | addr, rng.integers(0, 1 << 31, (20, 30, 2))).astype(np.uint32)
    got = bm.fetch_combine(words, planes)
    assert got.dtype == np.int8
    assert np.array_equal(got, _ref_fetch(words, planes))
    # the combining rule: disagreement -> obstacle, two agreeing views count twice
    assert set(np.unique(got)) <= {0, -6, 14, -12, 8, 28}


def test_fetch_core_is_fetch_combine_on_what_the_core_stores():
    """The core's model (flattened image beats, enable mask, store size) against the plain
    reference: packed images equal fetch_combine; a store smaller than the image keeps its
    first pix_n pixels; a disabled camera is no source."""
    rng = np.random.default_rng(2)
    planes = [(rng.random((9, 11)) < 0.3).astype(np.uint8) * np.uint8(rng.integers(1, 256)) for _ in range(4)]
    planes[1] = None
    words = np.where(rng.random((15, 13, 2)) < 0.8, 1 << 31, 0) | (rng.integers(0, 4, (15, 13, 2)) << 28) \
        | rng.integers(0, 110, (15, 13, 2))
    words = words.astype(np.uint32)
    packed, en = bm.pack_classified(planes)
    assert en == 0b1101 and packed.shape == (9, 11)
    got = bm.fetch_core(words.reshape(-1, 2), packed.ravel(), en, 99).reshape(15, 13)
    assert np.array_equal(got, bm.fetch_combine(words, planes))
    assert np.array_equal(got, _ref_fetch(words, planes))
    small = bm.fetch_core(words.reshape(-1, 2), packed.ravel(), en, 40).reshape(15, 13)
    cut = [None if p is None else p.ravel()[:40] for p in planes]
    assert np.array_equal(small, _ref_fetch(words, cut))
    none = bm.fetch_core(words.reshape(-1, 2), packed.ravel(), 0, 99)
    assert not none.any()
    with pytest.raises(TarmacError, match="one size"):
        bm.pack_classified([planes[0], np.zeros((3, 3), np.uint8)])


def test_one_source_table_is_the_thesis_fetcher():
    img = np.array([[0, 1], [1, 0]], np.uint8)
    words = np.zeros((1, 4, 2), np.uint32)
    for k in range(4):
        words[0, k, 0] = bm.source_word(0, k)
    assert bm.fetch_combine(words, [img]).tolist() == [[bm.L_FREE, bm.L_OCC, bm.L_OCC, bm.L_FREE]]


def _ref_rigid(src, q, shape, fill):
    rows, cols = shape
    r, c = np.mgrid[0:rows, 0:cols].astype(np.int64)
    X = q[0, 0] * c + q[0, 1] * r + q[0, 2]
    Y = q[1, 0] * c + q[1, 1] * r + q[1, 2]
    sc, sr = (X + 32768) // 65536, (Y + 32768) // 65536
    ok = (sc >= 0) & (sc < src.shape[1]) & (sr >= 0) & (sr < src.shape[0])
    out = np.full(shape, fill, src.dtype)
    out[ok] = src[sr[ok], sc[ok]]
    return out


@pytest.mark.parametrize("angle", [0.0, 0.3, -1.2, np.pi / 2, 2.9])
def test_rigid_fetch_matches_reference(angle):
    rng = np.random.default_rng(2)
    src = rng.integers(-127, 128, (37, 53)).astype(np.int8)
    c, s = np.cos(angle), np.sin(angle)
    M = np.array([[c, -s, 20.3], [s, c, -7.6]])
    q = bm.quantize_rigid(M)
    got = bm.rigid_fetch(src, q, (41, 47), fill=0)
    assert np.array_equal(got, _ref_rigid(src, q, (41, 47), 0))


def test_rigid_fetch_geometry():
    src = np.arange(6 * 5, dtype=np.int8).reshape(6, 5)
    assert np.array_equal(bm.rigid_fetch(src, bm.quantize_rigid([[1, 0, 0], [0, 1, 0]]), src.shape), src)
    shifted = bm.rigid_fetch(src, bm.quantize_rigid([[1, 0, 2], [0, 1, 1]]), src.shape)
    assert np.array_equal(shifted[:5, :3], src[1:, 2:]) and not shifted[5:].any() and not shifted[:, 3:].any()
    # output (c, r) reads source column 4 - r, row c: a quarter turn
    q = bm.quantize_rigid([[0, -1, 4], [1, 0, 0]])
    assert np.array_equal(bm.rigid_fetch(src, q, (5, 6)), np.rot90(src, 1))
    with pytest.raises(TarmacError):
        bm.quantize_rigid([[1, 0, 1e6], [0, 1, 0]])


def test_accumulate_saturates():
    a = np.array([120, -120, 0, 5], np.int8)
    m = np.array([14, -12, -6, 8], np.int8)
    assert bm.accumulate(a, m).tolist() == [127, -127, -6, 13]
    assert bm.accumulate(a, m, l_max=100).tolist() == [100, -100, -6, 13]


def test_rigid_addresses_are_what_rigid_fetch_reads():
    rng = np.random.default_rng(4)
    src = rng.integers(-127, 128, (30, 40)).astype(np.int8)
    q = bm.quantize_rigid([[np.cos(0.7), -np.sin(0.7), 12.0], [np.sin(0.7), np.cos(0.7), -5.0]])
    words = bm.rigid_addresses(q, (25, 33), src.shape)
    ok = (words & bm.ADDR_VALID) != 0
    got = np.where(ok, src[(words >> 12) & 0xFFF, words & 0xFFF], 0).astype(np.int8)
    assert np.array_equal(got, bm.rigid_fetch(src, q, (25, 33))) and 0.3 < ok.mean() < 1
