"""The remap golden model against hand-computed cases and a plain reference loop."""

from __future__ import annotations

import numpy as np
import pytest

from tarmac.models.remap import (
    FILL_WORD,
    encode_maps,
    pack_words,
    reach,
    remap_model,
    unpack_words,
)


def identity_table(h, w):
    yy, xx = np.mgrid[0:h, 0:w]
    return pack_words(xx, 0, 0, 0)


def reference_remap(frame, table, n_lines, fill):
    """The datasheet's four steps, written as directly as possible (slow)."""
    mono = frame.ndim == 2
    img = frame[:, :, None] if mono else frame
    h, w, nc = img.shape
    up, down = n_lines // 2 - 1, n_lines // 2 - 2
    fillv = [fill] * nc if np.ndim(fill) == 0 else list(fill)
    out = np.zeros_like(img)
    reach_hits = 0
    for y in range(h):
        for x in range(w):
            word = int(table[y, x])
            x0 = word >> 21
            dy = (word >> 12) & 0x1FF
            if dy & 0x100:
                dy -= 0x200
            fx = (word >> 6) & 0x3F
            fy = word & 0x3F
            y0 = y + dy
            if not (-up <= dy <= down):
                reach_hits += 1
                out[y, x] = fillv
                continue
            if x0 >= w or y0 < 0 or y0 >= h:
                out[y, x] = fillv
                continue
            if x0 == w - 1:
                fx = 0
            if y0 == h - 1:
                fy = 0
            s = (64 - fx) * (64 - fy)
            t = (64 - fx) * fy
            u = fx * (64 - fy)
            v = fx * fy
            assert s + t + u + v == 4096
            for c in range(nc):
                a = int(img[y0, x0, c])
                b = int(img[min(y0 + 1, h - 1), x0, c])
                cc = int(img[y0, min(x0 + 1, w - 1), c])
                d = int(img[min(y0 + 1, h - 1), min(x0 + 1, w - 1), c])
                out[y, x, c] = (a * s + b * t + cc * u + d * v + 2048) >> 12
    return (out[:, :, 0] if mono else out), reach_hits


# ---------------------------------------------------------------- words


def test_pack_unpack_round_trip():
    rng = np.random.default_rng(1)
    x0 = rng.integers(0, 2048, 1000)
    dy = rng.integers(-256, 256, 1000)
    fx = rng.integers(0, 64, 1000)
    fy = rng.integers(0, 64, 1000)
    words = pack_words(x0, dy, fx, fy)
    assert words.dtype == np.uint32
    for got, want in zip(unpack_words(words), (x0, dy, fx, fy)):
        np.testing.assert_array_equal(got, want)


def test_word_layout_by_hand():
    # x0 = 5 -> bits 31:21, dy = -1 -> 0x1FF in bits 20:12, fx = 3 -> bits 11:6, fy = 9.
    assert int(pack_words(5, -1, 3, 9)) == (5 << 21) | (0x1FF << 12) | (3 << 6) | 9
    assert int(pack_words(2047, 0, 0, 0)) == FILL_WORD
    assert [int(v) for v in unpack_words(np.uint32(FILL_WORD))] == [2047, 0, 0, 0]


@pytest.mark.parametrize(
    "fields", [(2048, 0, 0, 0), (-1, 0, 0, 0), (0, 256, 0, 0), (0, -257, 0, 0), (0, 0, 64, 0), (0, 0, 0, -1)]
)
def test_pack_range_checks(fields):
    with pytest.raises(ValueError, match="out of range"):
        pack_words(*fields)


def test_reach_values():
    assert reach(256) == (127, 126)
    assert reach(8) == (3, 2)
    for bad in (4, 100, 0, 1 << 17):
        with pytest.raises(ValueError, match="power of two"):
            reach(bad)


def test_encode_maps_quantises_and_fills():
    h, w = 4, 5
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    map_x = xx + 0.26  # 0.26·64 = 16.64 -> q frac 17
    map_y = yy + 1.0 - 1 / 128  # exactly half of 1/64 below: rounds up to the next row, frac 0
    map_x[0, 0] = -0.001  # left of the frame
    map_y[1, 1] = np.nan
    map_x[2, 2] = w - 1 + 0.001  # right of the frame
    table, stats = encode_maps(map_x, map_y)
    x0, dy, fx, fy = unpack_words(table)
    assert table[0, 0] == FILL_WORD and table[1, 1] == FILL_WORD and table[2, 2] == FILL_WORD
    # ys > H-1 on the last row: fill too
    assert np.all(table[h - 1] == FILL_WORD)
    keep = table != FILL_WORD
    assert np.all(fx[keep] == 17) and np.all(fy[keep] == 0) and np.all(dy[keep] == 1)
    np.testing.assert_array_equal(x0[keep], xx.astype(int)[keep])
    # 3 marked points + the last row (ys > H-1) + the last column above it (xs = W-1+0.26 > W-1)
    assert stats["filled"] == stats["outside"] == 3 + w + (h - 1)
    assert np.all(table[:, w - 1] == FILL_WORD)
    assert stats["dy_min"] == stats["dy_max"] == 1
    assert stats["beyond_reach"] == 0


def test_encode_maps_round_trip_exact_points():
    rng = np.random.default_rng(2)
    h, w = 30, 40
    qx = rng.integers(0, (w - 1) * 64 + 1, (h, w))
    qy = np.clip(np.arange(h)[:, None] * 64 + rng.integers(-200, 200, (h, w)), 0, (h - 1) * 64)
    table, stats = encode_maps(qx / 64.0, qy / 64.0)
    x0, dy, fx, fy = unpack_words(table)
    np.testing.assert_array_equal(x0 * 64 + fx, qx)
    np.testing.assert_array_equal((dy + np.arange(h)[:, None]) * 64 + fy, qy)
    assert stats["filled"] == 0


def test_encode_maps_reach_stats_and_fill_option():
    h, w = 20, 6
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    map_y = yy.copy()
    map_y[0, :] = 5.0  # dy = +5 > REACH_DOWN(8 lines) = 2
    map_y[19, 0] = 14.5  # dy = -5 < -REACH_UP = -3
    table, stats = encode_maps(xx, map_y, n_lines=8)
    assert stats["beyond_reach"] == w + 1 and stats["filled"] == 0
    assert stats["dy_min"] == -5 and stats["dy_max"] == 5
    table2, stats2 = encode_maps(xx, map_y, n_lines=8, fill_beyond_reach=True)
    assert stats2["filled"] == w + 1
    assert np.all(table2[0] == FILL_WORD) and table2[19, 0] == FILL_WORD
    # The core fills the kept words itself and raises its flag; both tables give the same image.
    img = np.arange(h * w, dtype=np.uint8).reshape(h, w)
    out1, flags1 = remap_model(img, table, n_lines=8, fill=7, return_flags=True)
    out2, flags2 = remap_model(img, table2, n_lines=8, fill=7, return_flags=True)
    np.testing.assert_array_equal(out1, out2)
    assert flags1["reach_error"] and flags1["reach_pixels"] == w + 1 and flags1["first_reach_pixel"] == (0, 0)
    assert not flags2["reach_error"]


def test_encode_maps_rejects_bad_maps():
    with pytest.raises(ValueError, match="same shape"):
        encode_maps(np.zeros((3, 4)), np.zeros((4, 3)))
    with pytest.raises(ValueError, match="2047"):
        encode_maps(np.zeros((2, 2048)), np.zeros((2, 2048)))


# ---------------------------------------------------------------- hand-computed pixels


def test_identity_is_the_input():
    rng = np.random.default_rng(3)
    img = rng.integers(0, 256, (37, 53), dtype=np.uint8)
    np.testing.assert_array_equal(remap_model(img, identity_table(37, 53)), img)


def test_half_pixel_shift_in_x():
    img = np.array([[10, 21, 255], [0, 3, 100]], dtype=np.uint8)
    yy, xx = np.mgrid[0:2, 0:3]
    out = remap_model(img, pack_words(xx, 0, 32, 0))
    # S = U = 32·64 = 2048: (2048·(A+C) + 2048) >> 12 = (A+C+1) >> 1; last column replicated.
    np.testing.assert_array_equal(out, [[16, 138, 255], [2, 52, 100]])


def test_half_pixel_shift_both_axes_and_quarter():
    img = np.array([[0, 1, 2], [3, 9, 200], [40, 41, 42]], dtype=np.uint8)
    yy, xx = np.mgrid[0:3, 0:3]
    out = remap_model(img, pack_words(xx, 0, 32, 32))
    # All four weights 1024: (sum + 2) >> 2. Row 0: (0+1+3+9+2)>>2 = 3, (1+2+9+200+2)>>2 = 53,
    # col 2 border: fx=0 -> (2·2048 + 200·2048 + 2048)>>12 = (2+200+1)>>1 = 101.
    # Row 2 border: fy=0 -> (40+41+1)>>1 = 41, (41+42+1)>>1 = 42; corner = 42.
    # Row 1: (3+9+40+41+2)>>2 = 23, (9+200+41+42+2)>>2 = 73, (200+42+1)>>1 = 121.
    np.testing.assert_array_equal(out, [[3, 53, 101], [23, 73, 121], [41, 42, 42]])
    q = remap_model(img, pack_words(xx, 0, 16, 0))
    # fx = 16: S = 48·64, U = 16·64 -> (3A + C + 2) >> 2 ; (3·9 + 200 + 2) >> 2 = 57.
    assert q[1, 1] == 57 and q[0, 0] == 0 and q[2, 0] == (3 * 40 + 41 + 2) >> 2


def test_round_half_up():
    # A = 0, C = 1 at fx = 32 -> exactly 0.5 -> rounds up to 1; A = 1, C = 2 -> 1.5 -> 2.
    img = np.array([[0, 1, 2]], dtype=np.uint8)
    out = remap_model(img, pack_words([[0, 1, 2]], 0, 32, 0))
    np.testing.assert_array_equal(out, [[1, 2, 2]])


def test_bottom_border_replicates():
    img = np.array([[10, 20], [30, 50]], dtype=np.uint8)
    # Row 1 sampling its own row with fy = 40: y0 = H-1, so fy is taken as 0.
    table = pack_words([[0, 0], [0, 0]], [[0, 0], [0, 0]], [[0, 32], [0, 32]], [[40, 40], [40, 40]])
    out = remap_model(img, table)
    # (1,0): x0 = 0, fx = 32 -> (30+50+1)>>1 = 40 ; (0,0): fx=0 fy=40 -> (10·24 + 30·40 + 32)>>6 = 23
    assert out[1, 0] == 30 and out[1, 1] == 40
    assert out[0, 0] == (10 * 24 * 64 + 30 * 40 * 64 + 2048) >> 12 == 23


def test_fill_conditions_and_rgb_fill():
    h, w = 4, 4
    img = np.full((h, w), 100, dtype=np.uint8)
    x0 = np.zeros((h, w), int)
    dy = np.zeros((h, w), int)
    x0[0, 0] = w  # x0 >= W
    dy[0, 1] = -1  # y0 = -1
    dy[3, 2] = 1  # y0 = H
    table = pack_words(x0, dy, 0, 0)
    table[2, 2] = FILL_WORD
    out, flags = remap_model(img, table, fill=9, return_flags=True)
    filled = out == 9
    assert filled[0, 0] and filled[0, 1] and filled[3, 2] and filled[2, 2]
    assert filled.sum() == 4 and np.all(out[~filled] == 100)
    assert not flags["reach_error"]  # fill because of the frame, not the reach
    rgb = np.dstack([img, img + 1, img + 2])
    out3 = remap_model(rgb, table, fill=(1, 2, 3))
    np.testing.assert_array_equal(out3[0, 0], [1, 2, 3])
    np.testing.assert_array_equal(out3[1, 1], [100, 101, 102])


def test_reach_limit():
    h, w = 12, 3
    img = np.arange(h * w, dtype=np.uint8).reshape(h, w)
    yy, xx = np.mgrid[0:h, 0:w]
    for d, inside in ((-3, True), (-4, False), (2, True), (3, False)):
        dy = np.full((h, w), d)
        ok = ((yy + d) >= 0) & ((yy + d) < h)
        table = pack_words(xx, dy, 0, 0)
        out, flags = remap_model(img, table, n_lines=8, fill=255, return_flags=True)
        if inside:
            np.testing.assert_array_equal(out[ok], img[np.clip(yy + d, 0, h - 1), xx][ok])
            assert not flags["reach_error"]
        else:
            assert np.all(out == 255)  # even rows whose y0 would be in the frame
            assert flags["reach_error"] and flags["reach_pixels"] == h * w
    # The default 256-line core reaches -127 … +126.
    table = pack_words(xx, np.full((h, w), 127), 0, 0)
    assert remap_model(img, table, return_flags=True)[1]["reach_error"] is True


def test_rgb_is_per_channel_mono():
    rng = np.random.default_rng(4)
    rgb = rng.integers(0, 256, (20, 24, 3), dtype=np.uint8)
    table = random_table(rng, 20, 24, 8)
    out = remap_model(rgb, table, n_lines=8, fill=(5, 6, 7))
    for c in range(3):
        np.testing.assert_array_equal(out[:, :, c], remap_model(np.ascontiguousarray(rgb[:, :, c]), table, n_lines=8, fill=5 + c))


# ---------------------------------------------------------------- fast model == reference loop


def random_table(rng, h, w, n_lines):
    up, down = reach(n_lines)
    x0 = rng.integers(0, w + 2, (h, w))  # some x0 >= W, many at W-1
    x0[rng.random((h, w)) < 0.1] = w - 1
    dy = rng.integers(-up - 2, down + 3, (h, w))  # some beyond the reach, some off the frame
    fx = rng.integers(0, 64, (h, w))
    fy = rng.integers(0, 64, (h, w))
    table = pack_words(x0, dy, fx, fy)
    table[rng.random((h, w)) < 0.05] = FILL_WORD
    return table


@pytest.mark.parametrize(
    "shape,n_lines",
    [((17, 23), 8), ((31, 9), 16), ((40, 40), 256), ((1, 7), 8), ((6, 1), 8), ((5, 64, 3), 8), ((12, 15, 3), 32), ((1, 1, 3), 8)],
)
def test_fast_model_equals_reference_loop(shape, n_lines):
    rng = np.random.default_rng(sum(shape) + n_lines)
    img = rng.integers(0, 256, shape, dtype=np.uint8)
    h, w = shape[:2]
    table = random_table(rng, h, w, n_lines)
    fill = 77 if len(shape) == 2 else (1, 128, 250)
    want, hits = reference_remap(img, table, n_lines, fill)
    got, flags = remap_model(img, table, n_lines=n_lines, fill=fill, return_flags=True)
    assert got.dtype == np.uint8 and got.shape == img.shape
    np.testing.assert_array_equal(got, want)
    assert flags["reach_pixels"] == hits and flags["reach_error"] == (hits > 0)


def test_extreme_values_do_not_overflow():
    img = np.full((6, 6), 255, dtype=np.uint8)
    rng = np.random.default_rng(5)
    table = pack_words(rng.integers(0, 6, (6, 6)), 0, rng.integers(0, 64, (6, 6)), rng.integers(0, 64, (6, 6)))
    np.testing.assert_array_equal(remap_model(img, table), img)


# ---------------------------------------------------------------- input validation


def test_validation_errors():
    img = np.zeros((4, 5), np.uint8)
    t = identity_table(4, 5)
    with pytest.raises(ValueError, match="uint8"):
        remap_model(img.astype(np.uint16), t)
    with pytest.raises(ValueError, match=r"table shape \(5, 4\) does not match"):
        remap_model(img, identity_table(5, 4))
    with pytest.raises(ValueError, match="uint32"):
        remap_model(img, t.astype(np.int64))
    with pytest.raises(ValueError, match="H×W×3"):
        remap_model(np.zeros((4, 5, 4), np.uint8), t)
    with pytest.raises(ValueError, match="fill"):
        remap_model(img, t, fill=300)
    with pytest.raises(ValueError, match="fill"):
        remap_model(np.zeros((4, 5, 3), np.uint8), t, fill=(1, 2))
    with pytest.raises(ValueError, match="power of two"):
        remap_model(img, t, n_lines=100)


def test_non_contiguous_input():
    rng = np.random.default_rng(6)
    big = rng.integers(0, 256, (20, 30), dtype=np.uint8)
    view = big[::2, ::3]
    np.testing.assert_array_equal(remap_model(view, identity_table(*view.shape)), view)


def test_encode_maps_dy_beyond_the_word():
    h, w = 600, 4
    yy, xx = np.mgrid[0:h, 0:w].astype(np.float64)
    map_y = yy.copy()
    map_y[0, 0] = 300.0  # dy = +300: no s9 field holds it
    map_y[599, 1] = 599.0 - 256  # dy = −256: the s9 minimum, fits
    table, stats = encode_maps(xx, map_y, n_lines=512)
    assert table[0, 0] == FILL_WORD and stats["beyond_format"] == 1 and stats["filled"] == 1
    # the largest core (512 lines) reaches −255 … +254: both words are beyond it, only the
    # one the word cannot hold is filled without fill_beyond_reach
    assert stats["beyond_reach"] == 2
    assert [int(v) for v in unpack_words(table[599, 1])] == [1, -256, 0, 0]


def _planar_engine(img, table, n_lines, fill):
    """The engine remap_model had before the decoded tables (quads, per-row decode and gather)."""
    from tarmac.models.remap import _remap_planes

    up, down = reach(n_lines)
    nc = 1 if img.ndim == 2 else 3
    fills = np.ascontiguousarray(np.broadcast_to(np.asarray(fill, np.int64), (nc,)), dtype=np.uint8)
    planes = (img,) if img.ndim == 2 else tuple(np.ascontiguousarray(img[..., c]) for c in range(3))
    outs = tuple(np.empty(img.shape[:2], np.uint8) for _ in planes)
    count, first = _remap_planes(planes, table, outs, up, down, fills)
    return (outs[0] if img.ndim == 2 else np.dstack(outs)), count, first


@pytest.mark.parametrize("shape,n_lines", [((23, 31), 8), ((40, 40), 16), ((9, 50, 3), 8), ((1, 5, 3), 8), ((7, 1), 8)])
def test_decoded_table_equals_words_and_the_planar_engine(shape, n_lines):
    from tarmac.models.remap import DecodedTable

    rng = np.random.default_rng(3 * sum(shape) + n_lines)
    h, w = shape[:2]
    table = random_table(rng, h, w, n_lines)
    dec = DecodedTable(table, n_lines)
    fill = 9 if len(shape) == 2 else (3, 200, 17)
    for _ in range(2):  # one decoded table, several frames
        img = rng.integers(0, 256, shape, dtype=np.uint8)
        want, count, first = _planar_engine(img, table, n_lines, fill)
        for tab in (table, dec):
            got, flags = remap_model(img, tab, n_lines=n_lines, fill=fill, return_flags=True)
            np.testing.assert_array_equal(got, want)
            assert flags["reach_pixels"] == count
            assert flags["first_reach_pixel"] == (None if count == 0 else (first % w, first // w))
    with pytest.raises(ValueError, match="decoded for n_lines"):
        remap_model(img, dec, n_lines=2 * n_lines)
